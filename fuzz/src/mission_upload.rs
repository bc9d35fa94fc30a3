//! The mission protocol's upload state machine (`autopilot/src/gcs/mission_transfer.rs`,
//! `autopilot/src/mission/store.rs`) through the ground links: MISSION_COUNT, items (in order, out of
//! order, duplicated, legacy MISSION_ITEM, answers to the vehicle's own requests), clears,
//! downloads and time steps, from three stations on four links, for the mission, fence and
//! rally lists.
//!
//! Invariants: the stored mission is never partial. After every step it is the mission it
//! was before, or empty after a clear, a MISSION_COUNT of 0 or a MISSION_COUNT that does not
//! fit beside the old mission (the store empties it first, `autopilot/src/mission/store.rs`), or
//! exactly the list one station uploaded: as many items as its last MISSION_COUNT said, each
//! one it sent with that sequence number since, the change made by its last item. A
//! MISSION_ACK ACCEPTED for a mission upload comes with such a list. Every stored item passes
//! the vehicle's own item check, and the links' frames are well-formed (`wire::Drain`).

// MISSION_ITEM and MISSION_REQUEST are deprecated in MAVLink; ground stations still send them.
#![allow(deprecated)]

use std::collections::HashMap;

use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::mission::validate::validate;
use pacflyer_autopilot::mission_item::MissionItem;
use pacflyer_autopilot::storage::RamStorage;
use pacflyer_autopilot::time::Micros;

use crate::wire::{self, Ap, Drain, LINKS, STATIONS, US};
use crate::Ops;

pub mod op {
    /// link, station, aimed, count (u8), mission type (u8)
    pub const COUNT: u8 = 0;
    /// link, station, aimed, seq (u8), mission type, legacy, item
    pub const ITEM: u8 = 1;
    /// station, legacy, item: answers the last request the vehicle sent the station
    pub const ANSWER: u8 = 2;
    /// link, station, aimed, mission type
    pub const CLEAR: u8 = 3;
    /// link, station, mission type: MISSION_REQUEST_LIST
    pub const REQUEST_LIST: u8 = 4;
    /// link, station, mission type, seq (u8): MISSION_REQUEST_INT
    pub const REQUEST: u8 = 5;
    /// milliseconds (u16, up to 10 s)
    pub const TICK: u8 = 6;
    pub const COUNT_OPS: u8 = 7;
}

/// Mission types the ops pick from: mission, fence, rally, all, and one that does not exist.
pub const TYPES: [u8; 5] = [0, 1, 2, 255, 7];

/// One of [`TYPES`], from the next byte.
fn mission_type(ops: &mut Ops) -> u8 {
    TYPES[ops.u8() as usize % TYPES.len()]
}

/// Commands the items pick from (an index past the table reads a raw u16).
pub const COMMANDS: [u16; 12] = [16, 22, 21, 84, 85, 17, 19, 20, 177, 178, 3000, 5003];
/// Frames the items pick from (past the table: the index itself).
pub const FRAMES: [u8; 4] = [0, 3, 6, 2];
/// A latitude and longitude near which items are placed (1e-7 deg).
pub const HOME_E7: (i32, i32) = (473_977_419, 85_455_938);

/// A mission item from the input: command and frame index, x and y (a bool: near home as an
/// i16 offset in 1e-5 deg, else raw), z and param1-4 as `Ops::f32`, current, autocontinue.
pub fn item(ops: &mut Ops, seq: u16) -> MissionItem {
    let c = ops.u8() as usize;
    let command = COMMANDS.get(c).copied().unwrap_or_else(|| ops.u16());
    let f = ops.u8();
    let frame = FRAMES.get(f as usize).copied().unwrap_or(f);
    let mut xy = |home: i32| {
        if ops.bool() {
            home.wrapping_add(ops.u16() as i16 as i32 * 100)
        } else {
            ops.i32()
        }
    };
    let (x, y) = (xy(HOME_E7.0), xy(HOME_E7.1));
    MissionItem {
        seq,
        frame,
        command,
        x,
        y,
        z: ops.f32(),
        param1: ops.f32(),
        param2: ops.f32(),
        param3: ops.f32(),
        param4: ops.f32(),
        current: ops.bool(),
        autocontinue: ops.bool(),
    }
}

fn item_message(it: &MissionItem, to: (u8, u8), mission_type: u8, legacy: bool) -> MavMessage {
    // The two messages carry the same fields but for x and y's type.
    macro_rules! item {
        ($data:ident, $x:expr, $y:expr) => {
            $data {
                param1: it.param1,
                param2: it.param2,
                param3: it.param3,
                param4: it.param4,
                x: $x,
                y: $y,
                z: it.z,
                seq: it.seq,
                command: it.command,
                target_system: to.0,
                target_component: to.1,
                frame: it.frame,
                current: it.current as u8,
                autocontinue: it.autocontinue as u8,
                mission_type,
            }
        };
    }
    if legacy {
        let deg = |e7: i32| (e7 as f64 * 1e-7) as f32;
        MavMessage::MISSION_ITEM(item!(MISSION_ITEM_DATA, deg(it.x), deg(it.y)))
    } else {
        MavMessage::MISSION_ITEM_INT(item!(MISSION_ITEM_INT_DATA, it.x, it.y))
    }
}

/// The item the vehicle makes of a message (legacy x/y: degrees as f32, converted in f32).
fn as_received(m: &MavMessage) -> Option<MissionItem> {
    let (x, y, c) = match m {
        MavMessage::MISSION_ITEM_INT(m) => (m.x, m.y, (m.seq, m.frame, m.command, m.current)),
        MavMessage::MISSION_ITEM(m) => {
            ((m.x * 1e7) as i32, (m.y * 1e7) as i32, (m.seq, m.frame, m.command, m.current))
        }
        _ => return None,
    };
    let (p, z, auto) = match m {
        MavMessage::MISSION_ITEM_INT(m) => {
            ([m.param1, m.param2, m.param3, m.param4], m.z, m.autocontinue)
        }
        MavMessage::MISSION_ITEM(m) => {
            ([m.param1, m.param2, m.param3, m.param4], m.z, m.autocontinue)
        }
        _ => return None,
    };
    Some(MissionItem {
        seq: c.0,
        frame: c.1,
        command: c.2,
        current: c.3 != 0,
        autocontinue: auto != 0,
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        x,
        y,
        z,
    })
}

/// Bit for bit (the store keeps the bits it was given).
fn same(a: &MissionItem, b: &MissionItem) -> bool {
    let f = |i: &MissionItem| [i.param1, i.param2, i.param3, i.param4, i.z].map(f32::to_bits);
    (a.seq, a.frame, a.command, a.current, a.autocontinue, a.x, a.y, f(a))
        == (b.seq, b.frame, b.command, b.current, b.autocontinue, b.x, b.y, f(b))
}

/// What a station sent since its last mission-type MISSION_COUNT on a link.
#[derive(Default)]
struct Sent {
    count: u16,
    items: Vec<Vec<MissionItem>>,
}

fn stored(ap: &mut Ap) -> Vec<MissionItem> {
    let store = *ap.mission();
    (0..store.count())
        .map(|seq| store.read(ap.storage_mut(), seq).expect("a stored item reads"))
        .collect()
}

pub fn run(data: &[u8]) {
    upload(data);
}

/// [`run`], returning the stored mission at the end.
pub fn upload(data: &[u8]) -> Vec<MissionItem> {
    let mut ops = Ops::new(data);
    let mut ap: Ap = Autopilot::new(RamStorage::new(), Micros(0));
    let mut now = Micros(1_000);
    let mut drain = Drain::default();
    let mut sent: HashMap<(u8, usize), Sent> = HashMap::new();
    // The last MISSION_REQUEST(_INT) each station got: link, seq, mission type, int.
    let mut requested: HashMap<(u8, u8), (u8, u16, u8)> = HashMap::new();
    let mut seq = 0u8;
    let mut before = stored(&mut ap);
    while !ops.is_empty() {
        let tag = ops.u8() % op::COUNT_OPS;
        let (mut link, mut station) = (ops.u8() % (LINKS + 1), ops.u8() as usize % STATIONS.len());
        let aimed = tag == op::ANSWER || ops.u8() % 8 != 0;
        let to = if aimed { US } else { (7, 0) };
        let mut msg = None;
        match tag {
            op::COUNT => {
                let count = ops.u8() as u16;
                let mission_type = mission_type(&mut ops);
                msg = Some(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                    count,
                    target_system: to.0,
                    target_component: to.1,
                    mission_type,
                    ..MISSION_COUNT_DATA::DEFAULT
                }));
            }
            op::ITEM | op::ANSWER => {
                let (s, mission_type) = if tag == op::ITEM {
                    (ops.u8() as u16, mission_type(&mut ops))
                } else {
                    let from = STATIONS[station];
                    let Some(&(l, s, t)) = requested.get(&from) else { continue };
                    link = l;
                    (s, t)
                };
                let legacy = ops.bool();
                let it = item(&mut ops, s);
                msg = Some(item_message(&it, to, mission_type, legacy));
            }
            op::CLEAR | op::REQUEST_LIST => {
                let (target_system, target_component) = to;
                let mission_type = mission_type(&mut ops);
                msg = Some(if tag == op::CLEAR {
                    MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
                        target_system,
                        target_component,
                        mission_type,
                    })
                } else {
                    MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
                        target_system,
                        target_component,
                        mission_type,
                    })
                });
            }
            op::REQUEST => {
                let mission_type = mission_type(&mut ops);
                msg = Some(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                    seq: ops.u8() as u16,
                    target_system: to.0,
                    target_component: to.1,
                    mission_type,
                }));
            }
            _ => {
                now = now.plus_us(ops.u16() as u64 % 10_001 * 1000);
                station = usize::MAX;
                link = u8::MAX;
            }
        }
        if let Some(m) = &msg {
            seq = seq.wrapping_add(1);
            ap.handle_link_bytes(now, link, &wire::frame(m, seq, STATIONS[station]));
            // The model: what each station sent for the mission list.
            match m {
                MavMessage::MISSION_COUNT(c) if aimed && c.mission_type == 0 => {
                    let s = sent.entry((link, station)).or_default();
                    s.count = c.count;
                    s.items = vec![Vec::new(); c.count as usize];
                }
                _ => {}
            }
            if aimed {
                if let Some(it) = as_received(m) {
                    let s = sent.entry((link, station)).or_default();
                    let is_mission = matches!(m, MavMessage::MISSION_ITEM_INT(d) if d.mission_type == 0)
                        || matches!(m, MavMessage::MISSION_ITEM(d) if d.mission_type == 0);
                    if let (true, Some(v)) = (is_mission, s.items.get_mut(it.seq as usize)) {
                        v.push(it);
                    }
                }
            }
        }
        ap.update(now);
        let out = drain.drain(&mut ap);
        let mut accepted = false;
        for (l, _, m) in &out {
            match m {
                MavMessage::MISSION_REQUEST_INT(r) => {
                    requested
                        .insert((r.target_system, r.target_component), (*l, r.seq, r.mission_type));
                }
                MavMessage::MISSION_REQUEST(r) => {
                    requested
                        .insert((r.target_system, r.target_component), (*l, r.seq, r.mission_type));
                }
                MavMessage::MISSION_ACK(a) if a.mission_type == 0 && a.mavtype == 0 => {
                    accepted |= *l == link
                        && (a.target_system, a.target_component)
                            == STATIONS.get(station).copied().unwrap_or((0, 0));
                }
                _ => {}
            }
        }
        let after = stored(&mut ap);
        for (i, it) in after.iter().enumerate() {
            assert_eq!(it.seq as usize, i);
            assert_eq!(
                validate(it, after.len() as u16),
                Ok(()),
                "a stored item fails the check: {it:?}"
            );
        }
        let changed =
            after.len() != before.len() || after.iter().zip(&before).any(|(a, b)| !same(a, b));
        let completes = matches!(&msg, Some(m) if as_received(m).is_some()) && accepted;
        if changed || completes {
            check_transition(&msg, aimed, &after, sent.get(&(link, station)));
        }
        before = after;
    }
    before
}

/// A change of the stored mission (or an upload reported complete) must be one of the
/// allowed transitions.
fn check_transition(
    msg: &Option<MavMessage>,
    aimed: bool,
    after: &[MissionItem],
    sent: Option<&Sent>,
) {
    let m =
        msg.as_ref().unwrap_or_else(|| panic!("the mission changed without a message: {after:?}"));
    assert!(aimed, "a message not for us changed the mission: {m:?}");
    if after.is_empty() {
        let ok = match m {
            MavMessage::MISSION_CLEAR_ALL(c) => c.mission_type == 0 || c.mission_type == 255,
            MavMessage::MISSION_COUNT(c) => c.mission_type == 0,
            _ => false,
        };
        assert!(ok, "the mission emptied by {m:?}");
        return;
    }
    let it = as_received(m).unwrap_or_else(|| panic!("the mission changed by {m:?}"));
    let s = sent.unwrap_or_else(|| panic!("an upload completed without a MISSION_COUNT: {m:?}"));
    assert_eq!(
        after.len(),
        s.count as usize,
        "stored {} items, the MISSION_COUNT said {}",
        after.len(),
        s.count
    );
    assert_eq!(it.seq + 1, s.count, "the mission changed on item {} of {}", it.seq, s.count);
    for (i, a) in after.iter().enumerate() {
        assert!(s.items[i].iter().any(|b| same(a, b)), "stored item {i} was never sent: {a:?}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn items(n: u16) -> Vec<MissionItem> {
        (0..n).map(|seq| MissionItem { seq, command: 16, ..MissionItem::default() }).collect()
    }

    fn sent(n: u16) -> Sent {
        Sent { count: n, items: items(n).into_iter().map(|i| vec![i]).collect() }
    }

    fn last_item(seq: u16) -> Option<MavMessage> {
        Some(item_message(&items(seq + 1)[seq as usize], US, 0, false))
    }

    #[test]
    fn a_complete_upload_passes() {
        check_transition(&last_item(2), true, &items(3), Some(&sent(3)));
    }

    #[test]
    #[should_panic(expected = "stored 2 items")]
    fn a_partial_mission_is_caught() {
        check_transition(&last_item(2), true, &items(2), Some(&sent(3)));
    }

    #[test]
    #[should_panic(expected = "never sent")]
    fn an_item_never_sent_is_caught() {
        let mut after = items(3);
        after[1].x = 5;
        check_transition(&last_item(2), true, &after, Some(&sent(3)));
    }

    #[test]
    #[should_panic(expected = "the mission changed by")]
    fn a_change_by_another_message_is_caught() {
        let list = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA::DEFAULT);
        check_transition(&Some(list), true, &items(3), Some(&sent(3)));
    }
}
