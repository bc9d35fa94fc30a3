//! The MAVLink frame parser (`autopilot/src/mavlink/frame.rs`) on raw bytes.
//!
//! Invariants, beyond "no panic":
//! - chunking does not matter: the bytes parsed whole and in pieces of pseudo-random sizes
//!   give the same frames, signatures and counters;
//! - every frame found re-serializes to the bytes it came from: the same header fields and
//!   the same payload up to the zeros MAVLink 2 truncates (byte for byte when the sender
//!   truncated them too and left the compatibility flags 0), and the serialized frame parses
//!   back to itself;
//! - signing the re-serialized frame with a key gives a frame whose signature checks.

use mavlink_core::{MavlinkVersion, Message};
use pacflyer_autopilot::mavlink::frame::{serialize, sign, FrameParser, Header, Version};
use pacflyer_autopilot::mavlink::frame::{ParserStats, STX_V1, STX_V2};
use pacflyer_autopilot::mavlink::messages::MavMessage;
use pacflyer_autopilot::mavlink::signing::{FrameSignature, SecretKey};
use pacflyer_autopilot::mavlink::MIN_SERIALIZE_BUF;

/// The key the target checks signatures against (the signed seeds use it).
pub const KEY: SecretKey = [0x5A; 32];

type Found = (Header, Vec<u8>, Option<FrameSignature>);

pub fn run(data: &[u8]) {
    let whole = parse(data, None);
    let chunked = parse(data, Some(data.len() as u32 | 1));
    assert_eq!(whole, chunked, "chunking changed the result");
    let (found, _) = whole;
    for (h, canonical, sig) in &found {
        check_frame(data, h, canonical, sig.as_ref());
    }
}

/// Parses `data` with [`KEY`], whole or (`chunks`: a seed) in pieces of 1-64 bytes.
fn parse(data: &[u8], chunks: Option<u32>) -> (Vec<Found>, ParserStats) {
    let mut p = FrameParser::new();
    let mut found = Vec::new();
    let mut rest = data;
    let mut x = chunks.unwrap_or(0);
    while !rest.is_empty() {
        let take = match chunks {
            None => rest.len(),
            Some(_) => {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                (x % 64 + 1) as usize
            }
        };
        let (mut piece, after) = rest.split_at(take.min(rest.len()));
        rest = after;
        while let Some((h, m)) = p.parse_keyed(&mut piece, Some(&KEY)) {
            found.push((h, serialized(&h, &m), p.last_signature()));
        }
        assert!(piece.is_empty(), "parse returned None before the input was used up");
    }
    (found, p.stats())
}

/// The frame `msg` re-serialized with the header `h`.
fn serialized(h: &Header, msg: &MavMessage) -> Vec<u8> {
    let mut out = [0u8; MIN_SERIALIZE_BUF];
    let n = serialize(h.version, h.sequence, h.system_id, h.component_id, msg, &mut out)
        .unwrap_or_else(|| panic!("a parsed frame does not serialize: {h:?} {msg:?}"));
    out[..n].to_vec()
}

fn header_len(v: Version) -> usize {
    match v {
        Version::V1 => 6,
        Version::V2 => 10,
    }
}

/// Payload length of message `id` in `v` without truncation (a payload of all 0xFF bytes
/// decoded and encoded again: no field is zero, so nothing is cut).
fn full_len(v: Version, id: u32) -> usize {
    let wire = match v {
        Version::V1 => MavlinkVersion::V1,
        Version::V2 => MavlinkVersion::V2,
    };
    let m = MavMessage::parse(wire, id, &[0xFF; 255]).expect("a known id");
    m.ser(wire, &mut [0u8; 255])
}

fn check_frame(data: &[u8], h: &Header, c: &[u8], sig: Option<&FrameSignature>) {
    // The serialized frame parses back to itself, unsigned.
    let mut p = FrameParser::new();
    let mut rest = c;
    let (h2, m2) = p.parse(&mut rest).expect("the serialized frame parses");
    assert!(rest.is_empty() && p.stats().frames == 1);
    assert_eq!((&h2, serialized(&h2, &m2).as_slice()), (h, c), "not idempotent");
    assert_eq!(p.last_signature(), None);

    // The bytes it came from.
    let hl = header_len(h.version);
    let stx = if h.version == Version::V2 { STX_V2 } else { STX_V1 };
    let wire = (0..data.len()).find_map(|s| {
        let w = &data[s..];
        if w[0] != stx || w.len() < hl + 2 {
            return None;
        }
        let signed = h.version == Version::V2 && w[2] & 1 != 0;
        let len = hl + w[1] as usize + 2 + if signed { 13 } else { 0 };
        let w = w.get(..len)?;
        let mut p = FrameParser::new();
        let mut r = w;
        let (hw, mw) = p.parse(&mut r)?;
        // The frame starts at `s` (nothing dropped before it) and ends at its end.
        let clean = p.stats() == ParserStats { frames: 1, ..ParserStats::default() };
        (clean && r.is_empty() && hw == *h && serialized(&hw, &mw) == c).then_some((w, signed))
    });
    let (w, signed) = wire.expect("a frame that is not in the input");
    assert_eq!(signed, sig.is_some(), "signature reported for an unsigned frame or not");
    let payload = &w[hl..hl + w[1] as usize];
    let q = &c[hl..c.len() - 2];
    let full = full_len(h.version, h.message_id);
    let pad = |b: &[u8]| {
        let mut v = b[..b.len().min(full)].to_vec();
        v.resize(full, 0);
        v
    };
    assert_eq!(pad(payload), pad(q), "payload changed in the round trip");
    let want_len = match h.version {
        Version::V1 => full,
        Version::V2 => pad(payload).iter().rposition(|&b| b != 0).map_or(0, |i| i + 1),
    };
    assert_eq!(q.len(), want_len, "payload length");
    if h.version == Version::V2 {
        assert_eq!(c[4..10], w[4..10], "header");
    } else {
        assert_eq!(c[2..6], w[2..6], "header");
    }
    if !signed && payload.len() == q.len() && (h.version == Version::V1 || w[3] == 0) {
        assert_eq!(c, w, "the frame does not re-serialize to the same bytes");
    }

    // Signing the canonical v2 frame: the signature checks with the key, not without it.
    if h.version == Version::V2 {
        let (link_id, ts) = sig.map_or((3, 1_000_000), |s| (s.link_id, s.timestamp_10us));
        let mut out = [0u8; MIN_SERIALIZE_BUF];
        out[..c.len()].copy_from_slice(c);
        let n = sign(&mut out, c.len(), &KEY, link_id, ts).expect("room for the signature");
        let mut p = FrameParser::new();
        let mut rest = &out[..n];
        assert!(p.parse_keyed(&mut rest, Some(&KEY)).is_some() && rest.is_empty());
        let want = FrameSignature { link_id, timestamp_10us: ts, valid: true };
        assert_eq!(p.last_signature(), Some(want));
        let mut rest = &out[..n];
        assert!(p.parse(&mut rest).is_some());
        assert!(!p.last_signature().expect("signed").valid, "valid without a key");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pacflyer_autopilot::mavlink::messages::HEARTBEAT_DATA;

    fn heartbeat() -> Vec<u8> {
        let msg =
            MavMessage::HEARTBEAT(HEARTBEAT_DATA { custom_mode: 5, ..HEARTBEAT_DATA::DEFAULT });
        let mut out = [0u8; MIN_SERIALIZE_BUF];
        let n = serialize(Version::V2, 1, 255, 190, &msg, &mut out).unwrap();
        out[..n].to_vec()
    }

    /// The header `heartbeat()` is sent with.
    fn heartbeat_header() -> Header {
        Header {
            version: Version::V2,
            sequence: 1,
            system_id: 255,
            component_id: 190,
            message_id: 0,
        }
    }

    #[test]
    fn a_frame_and_its_wire_bytes_pass() {
        let f = heartbeat();
        let h = heartbeat_header();
        check_frame(&f, &h, &f, None);
    }

    #[test]
    #[should_panic(expected = "not in the input")]
    fn a_serializer_that_changed_a_field_is_caught() {
        let h = heartbeat_header();
        let other =
            MavMessage::HEARTBEAT(HEARTBEAT_DATA { custom_mode: 6, ..HEARTBEAT_DATA::DEFAULT });
        check_frame(&heartbeat(), &h, &serialized(&h, &other), None);
    }
}
