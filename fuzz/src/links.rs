//! The core's ground side through `Autopilot::handle_link_bytes`: sequences of messages,
//! garbage, broken frames, signed frames and time steps, over four links (and a fifth, out
//! of range).
//!
//! Invariants, beyond "no panic": every frame the vehicle sends is one whole, CRC-valid v2
//! frame from its system id and component 1, with per-link sequence numbers counting up by
//! one (`wire::Drain`); a poll round ends; the actuator outputs stay finite; and afterwards
//! every link still answers a parameter read.

use mavlink_core::types::CharArray;
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::mavlink::frame::sign;
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::mavlink::MIN_SERIALIZE_BUF;
use pacflyer_autopilot::storage::RamStorage;
use pacflyer_autopilot::time::Micros;

use crate::wire::{self, Ap, Drain, IDS, LINKS, STATIONS, US};
use crate::Ops;

/// The key a SETUP_SIGNING op sets, and signed ops sign with.
pub const KEY: [u8; 32] = [0x42; 32];

/// Operation tags (the first byte of each operation, modulo their number).
pub mod op {
    /// link, blob: raw bytes.
    pub const BYTES: u8 = 0;
    /// link, station, id index (u8: into `wire::IDS`, else a raw u16 id follows), aimed
    /// (bool), blob payload: one well-formed frame.
    pub const MESSAGE: u8 = 1;
    /// milliseconds (u16, up to 10 s): the clock runs and `update` is called.
    pub const TICK: u8 = 2;
    /// like MESSAGE, then cut (u8) and flip (u8; 0 none): a frame cut short or damaged.
    pub const BROKEN: u8 = 3;
    /// drain every link now.
    pub const DRAIN: u8 = 4;
    /// link, initial timestamp (u32): SETUP_SIGNING with [`KEY`](super::KEY).
    pub const SETUP_SIGNING: u8 = 5;
    /// like MESSAGE, signed with [`KEY`](super::KEY) at the next timestamp of the station.
    pub const SIGNED: u8 = 6;
    pub const COUNT: u8 = 7;
}

struct Gen {
    seq: u8,
    ts: u64,
}

impl Gen {
    /// A MESSAGE-style operation's frame: `None` for an id outside the set.
    fn message(&mut self, ops: &mut Ops, sysid: u8) -> Option<Vec<u8>> {
        let station = STATIONS[ops.u8() as usize % STATIONS.len()];
        let i = ops.u8() as usize;
        let id = if i < IDS.len() { IDS[i] } else { ops.u16() as u32 };
        let aimed = ops.bool();
        let payload = ops.blob(80);
        let msg = wire::message(id, payload, aimed.then_some((sysid, US.1)))?;
        self.seq = self.seq.wrapping_add(1);
        Some(wire::frame(&msg, self.seq, station))
    }
}

pub fn run(data: &[u8]) {
    let mut ops = Ops::new(data);
    let mut ap: Ap = Autopilot::new(RamStorage::new(), Micros(0));
    let mut now = Micros(1_000);
    let mut drain = Drain::default();
    let mut g = Gen { seq: 0, ts: 1_000_000 };
    while !ops.is_empty() {
        let tag = ops.u8() % op::COUNT;
        let link = ops.u8() % (LINKS + 1);
        let sysid = ap.gcs().system_id();
        match tag {
            op::BYTES => {
                let b = ops.blob(255);
                ap.handle_link_bytes(now, link, b);
            }
            op::MESSAGE => {
                if let Some(f) = g.message(&mut ops, sysid) {
                    ap.handle_link_bytes(now, link, &f);
                }
            }
            op::TICK => {
                now = now.plus_us(ops.u16() as u64 % 10_001 * 1000);
                ap.update(now);
            }
            op::BROKEN => {
                if let Some(mut f) = g.message(&mut ops, sysid) {
                    let cut = ops.u8() as usize;
                    let flip = ops.u8() as usize;
                    if flip > 0 {
                        let i = flip % f.len();
                        f[i] ^= 0x5A;
                    }
                    f.truncate(cut.max(1).min(f.len()));
                    ap.handle_link_bytes(now, link, &f);
                }
            }
            op::DRAIN => {
                drain.drain(&mut ap);
            }
            op::SETUP_SIGNING => {
                let ts = ops.u32() as u64;
                let m = MavMessage::SETUP_SIGNING(SETUP_SIGNING_DATA {
                    initial_timestamp: ts,
                    target_system: sysid,
                    target_component: US.1,
                    secret_key: KEY,
                });
                g.seq = g.seq.wrapping_add(1);
                ap.handle_link_bytes(now, link, &wire::frame(&m, g.seq, STATIONS[0]));
            }
            _ => {
                if let Some(f) = g.message(&mut ops, sysid) {
                    let mut out = [0u8; MIN_SERIALIZE_BUF];
                    out[..f.len()].copy_from_slice(&f);
                    g.ts += 1 + ops.u8() as u64 * 100_000;
                    let n = sign(&mut out, f.len(), &KEY, link, g.ts).expect("room");
                    ap.handle_link_bytes(now, link, &out[..n]);
                }
            }
        }
        assert!(ap.actuators().0.iter().all(|x| x.is_finite()), "{:?}", ap.actuators());
    }
    ap.update(now);
    drain.drain(&mut ap);
    still_answers(&mut ap, now, &mut drain);
}

/// A parameter read on each link is answered there (a signing key the input set is lifted
/// for the probe: the link is marked unsigned, as a trusted local port).
pub(crate) fn still_answers(ap: &mut Ap, mut now: Micros, drain: &mut Drain) {
    for link in 0..LINKS {
        ap.set_link_unsigned(link, true);
        // Zeros first: they complete (and fail) whatever partial frame the link holds.
        ap.handle_link_bytes(now, link, &[0u8; 300]);
        let probe = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: 0,
            target_system: 0,
            target_component: 0,
            param_id: CharArray::new([0; 16]),
        });
        ap.handle_link_bytes(now, link, &wire::frame(&probe, 0, STATIONS[0]));
        now = now.plus_us(1000);
        ap.update(now);
        let answered = drain.drain(ap).iter().any(|(l, _, m)| {
            *l == link && matches!(m, MavMessage::PARAM_VALUE(p) if p.param_index == 0)
        });
        assert!(answered, "link {link} no longer answers");
    }
}
