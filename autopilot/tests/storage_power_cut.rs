//! Power cut at every byte of a parameter save and of a mission upload, then a restart on the
//! same storage: the core must load the complete old or the complete new state, never a mix
//! and never garbage, and what it acknowledged must be stored.
//!
//! The storage stops at a chosen byte of the operation's writes (the byte itself left as it
//! was, or torn to a garbage value: a brown-out in the middle of an EEPROM byte) and fails
//! every later write, as a board whose power is gone. Every byte offset of the operation is
//! tried, so no cut point is left to chance.

#![allow(deprecated)]

use pacflyer_autopilot::autopilot::{region, Autopilot, JOURNAL_OFFSET};
use pacflyer_autopilot::mavlink::consts::mission_result as mr;
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::mission::store::ListKind;
use pacflyer_autopilot::mission::MissionStore;
use pacflyer_autopilot::params::{ParamId, COUNT};
use pacflyer_autopilot::storage::{RamStorage, Storage, StorageError, JOURNAL_BYTES};
use pacflyer_autopilot::time::Micros;
use pacflyer_testkit::payloads;
use pacflyer_testkit::station::{waypoint, Station};

const CAP: usize = 4096;
type Bytes = [u8; CAP];

/// How the byte at the cut is left.
#[derive(Clone, Copy, Debug)]
enum Tear {
    /// Not written (the reset came between two bytes: a watchdog reset lets the byte finish).
    Clean,
    /// Written with this value instead (a brown-out while the byte was programmed).
    Garbage(u8),
    /// Written with the complement of the value meant.
    Inverted,
}

const TEARS: [Tear; 4] = [Tear::Clean, Tear::Inverted, Tear::Garbage(0x00), Tear::Garbage(0x5A)];

/// RAM storage that loses power after `budget` bytes have been written.
struct CutStorage {
    ram: RamStorage<CAP>,
    budget: usize,
    written: usize,
    tear: Tear,
}

impl CutStorage {
    fn new(bytes: Bytes, budget: usize, tear: Tear) -> Self {
        CutStorage { ram: RamStorage { bytes }, budget, written: 0, tear }
    }
}

impl Storage for CutStorage {
    fn capacity(&self) -> usize {
        CAP
    }
    fn read(&mut self, offset: usize, buf: &mut [u8]) -> Result<(), StorageError> {
        self.ram.read(offset, buf)
    }
    fn write(&mut self, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        if offset + data.len() > CAP {
            return Err(StorageError::OutOfRange);
        }
        for (i, &b) in data.iter().enumerate() {
            if self.written == self.budget {
                let at = &mut self.ram.bytes[offset + i];
                match self.tear {
                    Tear::Clean => {}
                    Tear::Garbage(g) => *at = g,
                    Tear::Inverted => *at = !b,
                }
                // Powered off: this and every later write is lost.
                self.written = usize::MAX;
                return Err(StorageError::Io);
            }
            if self.written == usize::MAX {
                return Err(StorageError::Io);
            }
            self.ram.bytes[offset + i] = b;
            self.written += 1;
        }
        Ok(())
    }
}

/// The core booted on `bytes` (finishing or dropping a cut-short write), and its storage after.
fn reboot(bytes: Bytes) -> (Autopilot<RamStorage<CAP>>, Bytes) {
    let ap = Autopilot::new(RamStorage { bytes }, Micros(0));
    let after = ap.storage().bytes;
    (ap, after)
}

fn values(ap: &Autopilot<impl Storage>) -> Vec<f32> {
    (0..COUNT).map(|i| ap.params().get_index(i).unwrap()).collect()
}

/// Bytes `op` writes into `start` with the power on throughout.
fn bytes_written(start: Bytes, op: &mut dyn FnMut(&mut Autopilot<CutStorage>) -> bool) -> usize {
    let mut ap = Autopilot::new(CutStorage::new(start, usize::MAX - 1, Tear::Clean), Micros(0));
    // The boot writes nothing on a storage whose journal is erased, so the cut points count
    // from the operation's first byte.
    assert_eq!(ap.storage().written, 0);
    assert!(op(&mut ap), "the operation succeeds with the power on");
    ap.storage().written
}

/// Runs `op` on `start` with the power cut at every byte it writes, in each tear model;
/// `check(acknowledged, state after the restart)`.
fn at_every_cut(
    start: Bytes,
    mut op: impl FnMut(&mut Autopilot<CutStorage>) -> bool,
    mut check: impl FnMut(bool, &mut Autopilot<RamStorage<CAP>>, &str),
) -> usize {
    let n = bytes_written(start, &mut op);
    assert!(n > 0);
    for k in 0..=n {
        for tear in TEARS {
            let mut ap = Autopilot::new(CutStorage::new(start, k, tear), Micros(0));
            let acked = op(&mut ap);
            let (mut back, after) = reboot(ap.storage().ram.bytes);
            let what = format!("cut at byte {k} of {n}, {tear:?}");
            assert_eq!(after[JOURNAL_OFFSET + JOURNAL_BYTES - 1], 0xFF, "{what}: journal left");
            check(acked, &mut back, &what);
            // A second restart finds the same state (the recovery is finished and stable).
            let (again, _) = reboot(after);
            assert_eq!(values(&again), values(&back), "{what}: second restart");
        }
    }
    println!("{} cut points ({n} bytes written, {} ways each)", (n + 1) * TEARS.len(), TEARS.len());
    n
}

/// Every parameter holds its value before the set or, for `index` only, the value set; an
/// acknowledged set is stored.
fn old_or_new(
    before: &[f32],
    index: usize,
    value: f32,
) -> impl FnMut(bool, &mut Autopilot<RamStorage<CAP>>, &str) + '_ {
    move |acked, ap, what| {
        let now = values(ap);
        for (i, (&b, &v)) in before.iter().zip(&now).enumerate() {
            let ok = v == b || (i == index && v == value);
            assert!(ok, "{what}: parameter {i} is {v}, was {b} (set {index} to {value})");
        }
        if acked {
            assert_eq!(now[index], value, "{what}: acknowledged but not stored");
        }
    }
}

fn tuned() -> Bytes {
    let mut ap = Autopilot::new(RamStorage::<CAP>::new(), Micros(0));
    ap.set_param(ParamId::Q_A_RAT_RLL_P as usize, 0.31).unwrap();
    ap.set_param(ParamId::SYSID_THISMAV as usize, 3.0).unwrap();
    ap.storage().bytes
}

#[test]
fn a_parameter_set_cut_at_any_byte_leaves_the_old_or_the_new_value() {
    let start = tuned();
    let (ap, _) = reboot(start);
    assert_eq!(ap.loaded_params(), COUNT);
    let before = values(&ap);
    // A value whose every byte differs from the stored one, so each cut point mixes them.
    let i = ParamId::Q_A_RAT_RLL_P as usize;
    let value = 0.77; // 0x3F451EB8 against 0.31's 0x3E9EB852
    let n = at_every_cut(start, |ap| ap.set_param(i, value).is_ok(), old_or_new(&before, i, value));
    // Journal record, commit, the record in place, commit cleared (bytes that hold their value
    // already are still counted: RamStorage writes them all).
    assert_eq!(n, 13 + 1 + 6 + 1);
}

#[test]
fn the_first_save_on_empty_storage_cut_at_any_byte_leaves_defaults_or_the_new_block() {
    let start = [0xFF; CAP];
    let before = values(&reboot(start).0);
    let i = ParamId::SYSID_THISMAV as usize;
    at_every_cut(start, |ap| ap.set_param(i, 9.0).is_ok(), old_or_new(&before, i, 9.0));
}

#[test]
fn a_save_over_an_older_table_cut_at_any_byte_leaves_old_or_new_values() {
    // The block of a table with one parameter less (an older firmware): its header counts one
    // record fewer, the last record is erased. The core loads all but one and rewrites the
    // block at the next set.
    let mut start = tuned();
    let count = (COUNT as u16 - 1).to_le_bytes();
    start[4..6].copy_from_slice(&count);
    let last = 6 + (COUNT - 1) * 6;
    start[last..last + 6].fill(0xFF);
    let (ap, _) = reboot(start);
    assert_eq!(ap.loaded_params(), COUNT - 1);
    let before = values(&ap);
    let i = ParamId::Q_A_RAT_RLL_P as usize;
    at_every_cut(start, |ap| ap.set_param(i, 0.5).is_ok(), old_or_new(&before, i, 0.5));
}

/// `n` waypoints, told apart from another mission's by `tag` in every item.
fn mission(n: u16, tag: i32) -> Vec<MISSION_ITEM_INT_DATA> {
    (0..n).map(|i| waypoint(i, 473_977_420 + 1000 * i as i32 + tag, 30.0 + tag as f32)).collect()
}

/// Uploads `items` over MAVLink as a ground station does; true when MISSION_ACK ACCEPTED came.
fn upload<S: Storage>(ap: Autopilot<S>, items: &[MISSION_ITEM_INT_DATA]) -> (Autopilot<S>, bool) {
    let mut st = Station::new(ap, Micros(1_000_000));
    st.send(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: items.len() as u16,
        target_system: 1,
        target_component: 1,
        mission_type: 0,
        opaque_id: 0,
    }));
    let mut accepted = false;
    for _ in 0..=items.len() {
        let a = st.answers(20);
        accepted |=
            payloads!(&a, MavMessage::MISSION_ACK).iter().any(|a| a.mavtype == mr::ACCEPTED);
        let next = a.iter().find_map(|m| match m {
            MavMessage::MISSION_REQUEST_INT(r) => Some(r.seq),
            _ => None,
        });
        match next {
            Some(seq) => st.send(MavMessage::MISSION_ITEM_INT(items[seq as usize].clone())),
            None => break,
        }
    }
    (st.target, accepted)
}

/// The stored mission as (lat, alt) per item.
fn stored_mission(bytes: &Bytes) -> Vec<(i32, f32)> {
    let mut s = RamStorage { bytes: *bytes };
    let store = MissionStore::load(&mut s, region(ListKind::Mission, CAP));
    (0..store.count()).map(|i| store.read(&mut s, i).unwrap()).map(|it| (it.x, it.z)).collect()
}

fn as_stored(items: &[MISSION_ITEM_INT_DATA]) -> Vec<(i32, f32)> {
    items.iter().map(|it| (it.x, it.z)).collect()
}

/// Uploads `new` over a stored `old` with the power cut at every byte; the mission after the
/// restart is `old` or `new` whole (or, when `may_be_empty`, none).
fn mission_upload_cut_everywhere(old_n: u16, new_n: u16, may_be_empty: bool, tears: &[Tear]) {
    let (ap, _) = upload(Autopilot::new(RamStorage::<CAP>::new(), Micros(0)), &mission(old_n, 0));
    let start = ap.storage().bytes;
    let (old, new) = (mission(old_n, 0), mission(new_n, 7));
    assert_eq!(stored_mission(&start), as_stored(&old));
    let op = |ap: Autopilot<CutStorage>| upload(ap, &new);
    let full = {
        let ap = Autopilot::new(CutStorage::new(start, usize::MAX - 1, Tear::Clean), Micros(0));
        let (ap, acked) = op(ap);
        assert!(acked);
        ap.storage().written
    };
    let (mut seen_old, mut seen_new, mut seen_empty) = (0, 0, 0);
    for k in 0..=full {
        for &tear in tears {
            let (ap, acked) = op(Autopilot::new(CutStorage::new(start, k, tear), Micros(0)));
            let (_, after) = reboot(ap.storage().ram.bytes);
            let got = stored_mission(&after);
            let what = format!("cut at byte {k} of {full}, {tear:?}");
            if got == as_stored(&new) {
                seen_new += 1;
            } else if acked {
                panic!("{what}: upload acknowledged, stored {got:?}");
            } else if got == as_stored(&old) {
                seen_old += 1;
            } else if may_be_empty && got.is_empty() {
                seen_empty += 1;
            } else {
                panic!("{what}: neither the old nor the new mission: {got:?}");
            }
        }
    }
    println!(
        "{} cut points: {seen_old} old, {seen_new} new, {seen_empty} empty",
        (full + 1) * tears.len()
    );
    // Both outcomes occur: the cut points span the commit.
    assert!(seen_new > 0 && seen_old + seen_empty > 0, "{seen_old} {seen_new} {seen_empty}");
    assert_eq!(seen_empty > 0, may_be_empty);
}

#[test]
fn a_mission_upload_cut_at_any_byte_leaves_the_old_or_the_new_mission() {
    mission_upload_cut_everywhere(4, 6, false, &TEARS);
}

#[test]
fn a_mission_too_big_to_sit_beside_the_old_one_cut_at_any_byte_is_old_new_or_none() {
    // 40 + 30 items exceed the board's 57 slots: the old mission is cleared before the upload
    // overwrites its slots, so a cut in between leaves no mission (never a mix of the two).
    mission_upload_cut_everywhere(40, 30, true, &[Tear::Clean, Tear::Inverted]);
}
