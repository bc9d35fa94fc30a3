//! The parameter protocol (`autopilot/src/gcs/params_proto.rs`, `autopilot/src/params.rs`) through the
//! ground links: PARAM_SET of real names (aimed at us or not) and of arbitrary names, with
//! values at and past the bounds, reads, list requests, time steps and restarts from the
//! same storage.
//!
//! Invariants: the parameters change only through a valid PARAM_SET (a model table applies
//! each set addressed to us with the table's own bounds check); a PARAM_SET of a known name
//! is answered on every link with the value now in force; after a restart the vehicle loads
//! exactly the values in force before it; the links' frames are well-formed.

use mavlink_core::types::CharArray;
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::params::{self, Params, COUNT};
use pacflyer_autopilot::storage::RamStorage;
use pacflyer_autopilot::time::Micros;

use crate::wire::{self, Ap, Drain, LINKS, STATIONS};
use crate::Ops;

pub mod op {
    /// link, station, target (u8: 0 us, 1 broadcast, 2 another system, else our id with
    /// component 0), parameter index (u16, modulo the table), value (`Ops::f32`)
    pub const SET: u8 = 0;
    /// link, station, 16 name bytes, value: PARAM_SET of any name
    pub const SET_NAME: u8 = 1;
    /// link, station, index (u16 as i16; negative: by the name of the index in the next u16)
    pub const READ: u8 = 2;
    /// link, station: PARAM_REQUEST_LIST
    pub const LIST: u8 = 3;
    /// milliseconds (u16, up to 10 s)
    pub const TICK: u8 = 4;
    /// a restart: a new core on the same storage
    pub const RESTART: u8 = 5;
    pub const COUNT: u8 = 6;
}

fn values(p: &Params) -> Vec<u32> {
    (0..COUNT).map(|i| p.get_index(i).expect("in the table").to_bits()).collect()
}

/// What a PARAM_SET must do: for us (target system 0 or our id, component 0 or 1), a known
/// name (up to the first NUL), whatever `Params::set_index` allows.
fn apply(model: &mut Params, sysid: u8, m: &PARAM_SET_DATA) -> Option<usize> {
    let for_us = (m.target_system == 0 || m.target_system == sysid)
        && (m.target_component == 0 || m.target_component == 1);
    let id: &[u8] = &m.param_id[..];
    let end = id.iter().position(|&b| b == 0).unwrap_or(id.len());
    let i = core::str::from_utf8(&id[..end]).ok().and_then(Params::find)?;
    if for_us {
        let _ = model.set_index(i, m.param_value);
        return Some(i);
    }
    None
}

pub fn run(data: &[u8]) {
    sets(data);
}

/// [`run`], returning the parameters at the end.
pub fn sets(data: &[u8]) -> Params {
    let mut ops = Ops::new(data);
    let mut ap: Ap = Autopilot::new(RamStorage::new(), Micros(0));
    let mut model = ap.params().clone();
    let mut now = Micros(1_000);
    let mut drain = Drain::default();
    let mut seq = 0u8;
    while !ops.is_empty() {
        let tag = ops.u8() % op::COUNT;
        let (link, station) =
            (ops.u8() % (LINKS + 1), STATIONS[ops.u8() as usize % STATIONS.len()]);
        let sysid = ap.gcs().system_id();
        let msg = match tag {
            op::SET | op::SET_NAME => {
                let (target, name) = if tag == op::SET {
                    let target = match ops.u8() % 4 {
                        0 => (sysid, 1),
                        1 => (0, 0),
                        2 => (sysid.wrapping_add(1), 1),
                        _ => (sysid, 0),
                    };
                    let i = ops.u16() as usize % COUNT;
                    (target, params::def(i).expect("in the table").name.wire())
                } else {
                    let mut name = [0u8; 16];
                    let b = ops.bytes(16);
                    name[..b.len()].copy_from_slice(b);
                    ((sysid, 1), name)
                };
                Some(MavMessage::PARAM_SET(PARAM_SET_DATA {
                    param_value: ops.f32(),
                    target_system: target.0,
                    target_component: target.1,
                    param_id: CharArray::new(name),
                    param_type: 9,
                }))
            }
            op::READ => {
                let index = ops.u16() as i16;
                let name = if index < 0 {
                    params::def(ops.u16() as usize % COUNT).expect("in the table").name.wire()
                } else {
                    [0; 16]
                };
                Some(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                    param_index: index,
                    target_system: sysid,
                    target_component: 1,
                    param_id: CharArray::new(name),
                }))
            }
            op::LIST => Some(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
                target_system: sysid,
                target_component: 1,
            })),
            op::TICK => {
                now = now.plus_us(ops.u16() as u64 % 10_001 * 1000);
                None
            }
            _ => {
                let bytes = ap.storage().bytes;
                ap = Autopilot::new(RamStorage { bytes }, now);
                drain = Drain::default();
                assert_eq!(values(ap.params()), values(&model), "the restart loaded other values");
                None
            }
        };
        let mut answer = None;
        if let Some(m) = &msg {
            seq = seq.wrapping_add(1);
            ap.handle_link_bytes(now, link, &wire::frame(m, seq, station));
            if let MavMessage::PARAM_SET(s) = m {
                // Link 4 does not exist: nothing it sends may change a parameter.
                if link < LINKS {
                    answer = apply(&mut model, sysid, s);
                }
            }
        }
        ap.update(now);
        let dropped: Vec<u16> =
            (0..LINKS).map(|l| ap.gcs().link_stats(l).map_or(0, |s| s.replies_dropped)).collect();
        let out = drain.drain(&mut ap);
        assert_eq!(values(ap.params()), values(&model), "after {msg:?}");
        if let (Some(i), Some(MavMessage::PARAM_SET(s))) = (answer, &msg) {
            let value = model.get_index(i).expect("in the table");
            for l in 0..LINKS {
                if dropped[l as usize] > 0 {
                    continue;
                }
                let told = out.iter().any(|(ol, _, m)| {
                    *ol == l
                        && matches!(m, MavMessage::PARAM_VALUE(v) if v.param_index as usize == i
                            && v.param_value.to_bits() == value.to_bits())
                });
                assert!(
                    told,
                    "link {l} not told the value of {:?} after {s:?}",
                    params::def(i).map(|d| d.name)
                );
            }
        }
    }
    model
}
