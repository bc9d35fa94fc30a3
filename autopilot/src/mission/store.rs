//! A stored list (the mission, the fence or the rally points) in non-volatile storage, read
//! item by item (never held in RAM: on the ATmega2560 a 100-item mission would be 3.2 KB of the
//! 8 KB SRAM).
//!
//! Each list has its own region of storage ([`Region`]); the regions are laid out by
//! `crate::autopilot::region`. Layout of a region:
//!
//! | bytes | content |
//! |---|---|
//! | 0..2 | magic: `b"PM"` mission, `b"PF"` fence, `b"PR"` rally |
//! | 2 | layout version (1) |
//! | 3..5 | item count, `u16` LE (mission: item 0 = home) |
//! | 5..7 | first slot of the list, `u16` LE |
//! | 7 | check byte: XOR of bytes 0..7 with 0xA5 |
//! | 8.. | slots: 32 bytes per mission item; 16 per fence or rally item, which keep only the
//! |     | fields those items use (command, frame, x, y and param1 or z) |
//!
//! An upload is written into slots that do not overlap the stored list whenever both fit
//! (new lists go to the start or the end of the region) and only then committed by rewriting
//! the 8-byte header (all-or-nothing, through the storage journal,
//! [`crate::storage::write_atomic`]), so a failed, abandoned or cut-short upload leaves the old
//! list intact. Fence and
//! rally lists accept at most half their slots, so this always holds for them; a mission that
//! does not fit beside the old one invalidates the old one first.

use crate::mavlink::consts::cmd;
use crate::storage::{write_atomic, Storage, StorageError};
use crate::types::mission_item::MissionItem;

/// Bytes per stored mission item.
pub const ITEM_BYTES: usize = 32;
/// Bytes per stored fence or rally item.
pub const COMPACT_ITEM_BYTES: usize = 16;
/// Bytes of a region's header.
pub const HEADER_BYTES: usize = 8;
const LAYOUT_VERSION: u8 = 1;

/// Which list (`MAV_MISSION_TYPE`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ListKind {
    Mission = 0,
    Fence = 1,
    Rally = 2,
}

impl ListKind {
    /// From `MAV_MISSION_TYPE` (`None` for ALL or unknown types).
    pub fn from_mission_type(t: u8) -> Option<ListKind> {
        use crate::mavlink::consts::mission_type as mt;
        match t {
            mt::MISSION => Some(ListKind::Mission),
            mt::FENCE => Some(ListKind::Fence),
            mt::RALLY => Some(ListKind::Rally),
            _ => None,
        }
    }

    /// `MAV_MISSION_TYPE`.
    pub fn mission_type(self) -> u8 {
        self as u8
    }

    /// Bytes per stored item.
    pub const fn item_bytes(self) -> usize {
        match self {
            ListKind::Mission => ITEM_BYTES,
            _ => COMPACT_ITEM_BYTES,
        }
    }

    fn magic(self) -> [u8; 2] {
        match self {
            ListKind::Mission => *b"PM",
            ListKind::Fence => *b"PF",
            ListKind::Rally => *b"PR",
        }
    }
}

/// A list's place in storage: `len` bytes from `offset`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    pub kind: ListKind,
    pub offset: usize,
    pub len: usize,
}

impl Region {
    /// The region that holds `items` fence or rally items (twice that many slots, so an upload
    /// never has to invalidate the stored list).
    pub const fn for_items(kind: ListKind, offset: usize, items: usize) -> Region {
        Region { kind, offset, len: HEADER_BYTES + 2 * items * kind.item_bytes() }
    }
}

/// Where a list lives in storage and how long it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MissionStore {
    offset: usize,
    kind: ListKind,
    /// Slots in the region.
    slots: u16,
    /// Most items an upload may have.
    capacity: u16,
    count: u16,
    first_slot: u16,
}

/// Slots reserved for an upload in progress (see [`MissionStore::begin_write`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteSlots {
    pub first_slot: u16,
    pub count: u16,
}

/// Why an upload cannot be stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StoreError {
    /// More items than the storage holds.
    NoSpace,
    Storage(StorageError),
}

impl core::fmt::Display for StoreError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            StoreError::NoSpace => f.write_str("list too large for storage"),
            StoreError::Storage(e) => write!(f, "list not stored: {e}"),
        }
    }
}

impl From<StorageError> for StoreError {
    fn from(e: StorageError) -> Self {
        StoreError::Storage(e)
    }
}

impl MissionStore {
    /// Reads the header of `region`; empty, foreign or damaged storage gives an empty list.
    /// A region reaching past the end of `storage` is cut to it.
    pub fn load(storage: &mut dyn Storage, region: Region) -> MissionStore {
        let Region { kind, offset, len } = region;
        let end = (offset + len).min(storage.capacity());
        let slots = end.saturating_sub(offset + HEADER_BYTES) / kind.item_bytes();
        let slots = slots.min(u16::MAX as usize) as u16;
        let capacity = if kind == ListKind::Mission { slots } else { slots / 2 };
        let mut store = MissionStore { offset, kind, slots, capacity, count: 0, first_slot: 0 };
        let mut h = [0u8; HEADER_BYTES];
        if storage.read(offset, &mut h).is_err() {
            store.capacity = 0;
            store.slots = 0;
            return store;
        }
        let check = h[..7].iter().fold(0xA5u8, |a, b| a ^ b);
        if h[..2] != kind.magic() || h[2] != LAYOUT_VERSION || h[7] != check {
            return store;
        }
        let count = u16::from_le_bytes([h[3], h[4]]);
        let first = u16::from_le_bytes([h[5], h[6]]);
        if count <= store.capacity && count as u32 + first as u32 <= store.slots as u32 {
            store.count = count;
            store.first_slot = first;
        }
        store
    }

    /// Stored items (a mission's home, item 0, included); 0 for an empty list.
    pub fn count(&self) -> u16 {
        self.count
    }

    /// Which list this is.
    pub fn kind(&self) -> ListKind {
        self.kind
    }

    /// Most items an upload may have.
    pub fn capacity(&self) -> u16 {
        self.capacity
    }

    /// Item `seq` (`seq < count()`); its `seq` field is set to `seq`.
    pub fn read(&self, storage: &mut dyn Storage, seq: u16) -> Result<MissionItem, StorageError> {
        if seq >= self.count {
            return Err(StorageError::OutOfRange);
        }
        self.read_slot(storage, self.first_slot + seq, seq)
    }

    fn slot_offset(&self, slot: u16) -> usize {
        self.offset + HEADER_BYTES + slot as usize * self.kind.item_bytes()
    }

    fn read_slot(
        &self,
        storage: &mut dyn Storage,
        slot: u16,
        seq: u16,
    ) -> Result<MissionItem, StorageError> {
        let mut b = [0u8; ITEM_BYTES];
        let b = &mut b[..self.kind.item_bytes()];
        storage.read(self.slot_offset(slot), b)?;
        Ok(decode(b, seq))
    }

    /// Reserves `count` slots for an upload. Prefers slots that leave the stored list
    /// readable (the start of the region, else its end); otherwise invalidates it (writes an
    /// empty header) and uses slot 0.
    pub fn begin_write(
        &mut self,
        storage: &mut dyn Storage,
        count: u16,
    ) -> Result<WriteSlots, StoreError> {
        if count > self.capacity {
            return Err(StoreError::NoSpace);
        }
        let (old_first, old_end) = (self.first_slot, self.first_slot + self.count);
        let first = if self.count == 0 || count <= old_first {
            0
        } else if old_end as u32 + count as u32 <= self.slots as u32 {
            self.slots - count
        } else {
            self.write_header(storage, 0, 0)?;
            0
        };
        Ok(WriteSlots { first_slot: first, count })
    }

    /// Writes item `seq` of an upload into its reserved slot.
    pub fn write_item(
        &self,
        storage: &mut dyn Storage,
        slots: &WriteSlots,
        seq: u16,
        item: &MissionItem,
    ) -> Result<(), StorageError> {
        if seq >= slots.count {
            return Err(StorageError::OutOfRange);
        }
        let mut b = [0u8; ITEM_BYTES];
        let b = &mut b[..self.kind.item_bytes()];
        encode(item, b);
        storage.write(self.slot_offset(slots.first_slot + seq), b)
    }

    /// Makes a finished upload the stored mission.
    pub fn commit(
        &mut self,
        storage: &mut dyn Storage,
        slots: WriteSlots,
    ) -> Result<(), StorageError> {
        self.write_header(storage, slots.count, slots.first_slot)?;
        storage.flush()
    }

    /// Removes the mission.
    pub fn clear(&mut self, storage: &mut dyn Storage) -> Result<(), StorageError> {
        self.write_header(storage, 0, 0)?;
        storage.flush()
    }

    fn write_header(
        &mut self,
        storage: &mut dyn Storage,
        count: u16,
        first: u16,
    ) -> Result<(), StorageError> {
        let c = count.to_le_bytes();
        let f = first.to_le_bytes();
        let m = self.kind.magic();
        let mut h = [m[0], m[1], LAYOUT_VERSION, c[0], c[1], f[0], f[1], 0];
        h[7] = h[..7].iter().fold(0xA5u8, |a, b| a ^ b);
        // Through the journal: a header cut short would pair one list's count with another's
        // first slot.
        write_atomic(storage, self.offset, &h)?;
        self.count = count;
        self.first_slot = first;
        Ok(())
    }
}

/// Fence items keep param1 (a polygon's vertex count, a circle's radius), the return point
/// and rally points their altitude: the one value each uses besides x/y.
fn compact_value_is_z(command: u16) -> bool {
    command == cmd::NAV_FENCE_RETURN_POINT || command == cmd::NAV_RALLY_POINT
}

/// `it` into `b` (`ITEM_BYTES` for a mission item, `COMPACT_ITEM_BYTES` for the others).
fn encode(it: &MissionItem, b: &mut [u8]) {
    b[0] = it.frame;
    b[1] = it.current as u8 | (it.autocontinue as u8) << 1;
    b[2..4].copy_from_slice(&it.command.to_le_bytes());
    if b.len() == COMPACT_ITEM_BYTES {
        let v = if compact_value_is_z(it.command) { it.z } else { it.param1 };
        b[4..8].copy_from_slice(&v.to_le_bytes());
        b[8..12].copy_from_slice(&it.x.to_le_bytes());
        b[12..16].copy_from_slice(&it.y.to_le_bytes());
        return;
    }
    for (i, p) in [it.param1, it.param2, it.param3, it.param4].iter().enumerate() {
        b[4 + 4 * i..8 + 4 * i].copy_from_slice(&p.to_le_bytes());
    }
    b[20..24].copy_from_slice(&it.x.to_le_bytes());
    b[24..28].copy_from_slice(&it.y.to_le_bytes());
    b[28..32].copy_from_slice(&it.z.to_le_bytes());
}

fn decode(b: &[u8], seq: u16) -> MissionItem {
    let f = |i: usize| f32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    let n = |i: usize| i32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    let command = u16::from_le_bytes([b[2], b[3]]);
    let base = MissionItem {
        seq,
        frame: b[0],
        command,
        current: b[1] & 1 != 0,
        autocontinue: b[1] & 2 != 0,
        ..Default::default()
    };
    if b.len() == COMPACT_ITEM_BYTES {
        let (x, y) = (n(8), n(12));
        return if compact_value_is_z(command) {
            MissionItem { x, y, z: f(4), ..base }
        } else {
            MissionItem { x, y, param1: f(4), ..base }
        };
    }
    MissionItem {
        param1: f(4),
        param2: f(8),
        param3: f(12),
        param4: f(16),
        x: n(20),
        y: n(24),
        z: f(28),
        ..base
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::{JOURNAL_OFFSET, MISSION_OFFSET as AT};
    use crate::storage::{RamStorage, JOURNAL_BYTES};

    fn mission_at(offset: usize) -> Region {
        Region { kind: ListKind::Mission, offset, len: usize::MAX / 2 }
    }

    fn item(seq: u16) -> MissionItem {
        MissionItem {
            seq,
            frame: 3,
            command: 16,
            current: seq == 0,
            autocontinue: true,
            param1: 1.5,
            param2: f32::NAN,
            param3: -2.0,
            param4: 0.25,
            x: 473_977_420 + seq as i32,
            y: 85_455_940,
            z: 20.0 + seq as f32,
        }
    }

    fn upload(store: &mut MissionStore, s: &mut dyn Storage, n: u16) {
        let slots = store.begin_write(s, n).unwrap();
        for i in 0..n {
            store.write_item(s, &slots, i, &item(i)).unwrap();
        }
        store.commit(s, slots).unwrap();
    }

    #[test]
    fn round_trip_survives_reload() {
        let mut s = RamStorage::<{ AT + 1024 }>::new();
        let mut store = MissionStore::load(&mut s, mission_at(AT + 100));
        assert_eq!((store.count(), store.capacity()), (0, (1024 - 108) / 32));
        upload(&mut store, &mut s, 5);
        let again = MissionStore::load(&mut s, mission_at(AT + 100));
        assert_eq!(again.count(), 5);
        for i in 0..5 {
            let got = again.read(&mut s, i).unwrap();
            let want = item(i);
            assert_eq!(got.x, want.x);
            assert!(got.param2.is_nan());
            assert_eq!((got.frame, got.command, got.current, got.z), (3, 16, i == 0, want.z));
        }
        assert!(again.read(&mut s, 5).is_err());
    }

    #[test]
    fn abandoned_upload_keeps_old_mission() {
        let mut s = RamStorage::<{ AT + 1024 }>::new();
        let mut store = MissionStore::load(&mut s, mission_at(AT));
        upload(&mut store, &mut s, 4);
        let slots = store.begin_write(&mut s, 6).unwrap();
        store.write_item(&mut s, &slots, 0, &item(9)).unwrap();
        // Never committed: the old mission is intact, also after a restart.
        let reloaded = MissionStore::load(&mut s, mission_at(AT));
        assert_eq!(reloaded.count(), 4);
        assert_eq!(reloaded.read(&mut s, 3).unwrap().x, item(3).x);
    }

    #[test]
    fn no_space_and_overlap() {
        let mut s = RamStorage::<{ AT + 8 + 10 * 32 }>::new();
        let mut store = MissionStore::load(&mut s, mission_at(AT));
        assert_eq!(store.capacity(), 10);
        assert_eq!(store.begin_write(&mut s, 11), Err(StoreError::NoSpace));
        upload(&mut store, &mut s, 6);
        // 6 + 6 > 10: the old mission is invalidated first.
        let slots = store.begin_write(&mut s, 6).unwrap();
        assert_eq!(store.count(), 0);
        assert_eq!(slots.first_slot, 0);
    }

    #[test]
    fn damaged_header_is_empty() {
        let mut s = RamStorage::<{ AT + 512 }>::new();
        let mut store = MissionStore::load(&mut s, mission_at(AT));
        upload(&mut store, &mut s, 3);
        s.bytes[AT + 3] ^= 1;
        assert_eq!(MissionStore::load(&mut s, mission_at(AT)).count(), 0);
    }

    #[test]
    fn fence_list_is_compact_and_never_invalidated_by_an_upload() {
        let mut s = RamStorage::<{ AT + 1024 }>::new();
        let region = Region::for_items(ListKind::Fence, AT + 200, 6);
        assert_eq!(region.len, 8 + 12 * 16);
        let mut store = MissionStore::load(&mut s, region);
        assert_eq!(store.capacity(), 6);
        let vertex = |seq: u16| MissionItem {
            seq,
            frame: 5,
            command: cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            autocontinue: true,
            param1: 6.0,
            x: 473_977_420 + seq as i32,
            y: -85_455_940,
            ..Default::default()
        };
        let ret =
            MissionItem { command: cmd::NAV_FENCE_RETURN_POINT, z: 35.5, param1: 0.0, ..vertex(0) };
        // Every pair of sizes, several times over: the stored list is readable after each
        // reservation, and the written items come back as uploaded.
        for len in [6u16, 1, 6, 6, 3, 5, 6, 1, 5, 2, 6] {
            let old = store.count();
            let slots = store.begin_write(&mut s, len).unwrap();
            assert_eq!(MissionStore::load(&mut s, region).count(), old, "writing {len}");
            {
                for i in 0..len {
                    let it = if i == 0 { ret } else { vertex(i) };
                    store.write_item(&mut s, &slots, i, &it).unwrap();
                }
                store.commit(&mut s, slots).unwrap();
                let after = MissionStore::load(&mut s, region);
                assert_eq!(after.count(), len);
                assert_eq!(after.read(&mut s, 0).unwrap(), MissionItem { seq: 0, ..ret });
                if len > 1 {
                    let got = after.read(&mut s, len - 1).unwrap();
                    assert_eq!(got, vertex(len - 1));
                }
            }
        }
        // Nothing outside the region was written, but for the journal (erased again).
        let journal = JOURNAL_OFFSET..JOURNAL_OFFSET + JOURNAL_BYTES;
        assert_eq!(s.bytes[journal.end - 1], 0xFF);
        let outside = (0..s.bytes.len()).filter(|i| !journal.contains(i));
        assert!(outside
            .filter(|&i| !(AT + 200..AT + 200 + region.len).contains(&i))
            .all(|i| s.bytes[i] == 0xFF));
        // A mission header is not a fence header.
        assert_eq!(
            MissionStore::load(&mut s, Region { kind: ListKind::Rally, ..region }).count(),
            0
        );
    }
}
