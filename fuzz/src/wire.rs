//! What the autopilot-side targets share: ground stations, frames to the vehicle, and the
//! checks on every frame the vehicle sends.

use mavlink_core::{MavlinkVersion, Message};
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::mavlink::frame::{serialize, FrameParser, Header, Version};
use pacflyer_autopilot::mavlink::messages::MavMessage;
use pacflyer_autopilot::mavlink::MIN_SERIALIZE_BUF;
use pacflyer_autopilot::storage::RamStorage;

pub type Ap = Autopilot<RamStorage<4096>>;

/// Ground links the core has on the host; index 4 is out of range on purpose.
pub const LINKS: u8 = 4;

/// Senders: two ground stations and a companion computer (system, component).
pub const STATIONS: [(u8, u8); 3] = [(255, 190), (254, 190), (255, 1)];

/// The vehicle's (system, component) as a message target.
pub const US: (u8, u8) = (1, 1);

/// `msg` as an unsigned MAVLink 2 frame from `from`.
pub fn frame(msg: &MavMessage, seq: u8, from: (u8, u8)) -> Vec<u8> {
    let mut out = [0u8; MIN_SERIALIZE_BUF];
    let n = serialize(Version::V2, seq, from.0, from.1, msg, &mut out).expect("buffer is large");
    out[..n].to_vec()
}

/// A message of `id` decoded from `payload` (zero-extended), its targets set to `target`
/// where it has them. `None` for an id outside the set.
pub fn message(id: u32, payload: &[u8], target: Option<(u8, u8)>) -> Option<MavMessage> {
    let mut msg = MavMessage::parse(MavlinkVersion::V2, id, payload).ok()?;
    if let Some((s, c)) = target {
        if let Some(t) = msg.target_system_id_mut() {
            *t = s;
        }
        if let Some(t) = msg.target_component_id_mut() {
            *t = c;
        }
    }
    Some(msg)
}

/// Polls every link dry and checks each frame the vehicle sends: one whole, CRC-valid v2
/// frame per poll, from our system id and component 1, sequence numbers counting up by one
/// per link; a bounded number per poll round.
#[derive(Default)]
pub struct Drain {
    next_seq: [Option<u8>; LINKS as usize],
}

impl Drain {
    pub fn drain(&mut self, ap: &mut Ap) -> Vec<(u8, Header, MavMessage)> {
        let mut got = Vec::new();
        let mut out = [0u8; MIN_SERIALIZE_BUF];
        for link in 0..LINKS {
            let mut polls = 0;
            while let Some(n) = ap.poll_link_bytes(link, &mut out) {
                polls += 1;
                assert!(polls < 10_000, "link {link}: the poll never ends");
                assert!(n <= out.len(), "length {n} past the buffer");
                let mut p = FrameParser::new();
                let mut rest = &out[..n];
                let (h, m) = p.parse(&mut rest).unwrap_or_else(|| {
                    panic!("link {link}: sent bytes that are no frame: {:02x?}", &out[..n])
                });
                assert!(rest.is_empty(), "link {link}: {} bytes after the frame", rest.len());
                let s = p.stats();
                assert_eq!((s.crc_errors, s.bad_frames, s.bytes_skipped), (0, 0, 0), "{s:?}");
                assert_eq!(h.version, Version::V2);
                assert_eq!((h.system_id, h.component_id), (ap.gcs().system_id(), 1), "{m:?}");
                let want = self.next_seq[link as usize].unwrap_or(h.sequence);
                assert_eq!(h.sequence, want, "link {link}: sequence jumps ({m:?})");
                self.next_seq[link as usize] = Some(h.sequence.wrapping_add(1));
                got.push((link, h, m));
            }
        }
        got
    }
}

/// Every message id of the PacFlyer set (`autopilot/mavlink/pacflyer.xml`).
pub const IDS: [u32; 57] = [
    0, 1, 2, 11, 20, 21, 22, 23, 24, 30, 32, 33, 36, 39, 40, 41, 42, 43, 44, 45, 46, 47, 51, 62,
    65, 66, 69, 70, 73, 74, 75, 76, 77, 92, 93, 107, 109, 110, 111, 113, 115, 117, 118, 119, 120,
    121, 122, 147, 148, 162, 168, 242, 243, 244, 245, 253, 256,
];
