//! MAVLink frame boundaries in a byte stream, without decoding.
//!
//! The shell never interprets ground-link traffic (the core does), but it needs frame
//! boundaries for two jobs: the `.tlog` records whole, CRC-checked frames, and several TCP
//! clients can share one core link only if their bytes reach the core in whole frames (so two
//! clients' half frames never interleave). [`FrameSplitter`] cuts a stream into [`Chunk`]s that
//! are either one candidate frame or bytes that cannot start one.
//!
//! No-panic contract: any byte sequence may be pushed; the buffer never holds more than one
//! maximum-size frame.

/// MAVLink 1 start byte.
pub const STX_V1: u8 = 0xFE;
/// MAVLink 2 start byte.
pub const STX_V2: u8 = 0xFD;
/// MAVLink 2 incompatibility flag: the frame carries a 13-byte signature.
const IFLAG_SIGNED: u8 = 0x01;
/// MAVLink 2 signature trailer length (link id, 6-byte timestamp, 6-byte signature).
const SIGNATURE_LEN: usize = 13;
/// Largest frame: MAVLink 2, 255-byte payload, signed.
pub const MAX_FRAME_LEN: usize = 10 + 255 + 2 + SIGNATURE_LEN;

/// One piece of the stream, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Chunk<'a> {
    /// A whole frame with a known message id and a matching CRC.
    Frame(&'a [u8]),
    /// Bytes that start no frame: noise, a candidate whose CRC failed or whose id is unknown
    /// (as the core's parser does, only its start byte is dropped, so a real frame hidden
    /// behind a false start is still found), or a partial frame given up by `flush`.
    Junk(&'a [u8]),
}

/// The CRC_EXTRA byte of a message id, `None` if the id is unknown.
pub type CrcExtraFn = fn(u32) -> Option<u8>;

/// CRC_EXTRA from the `common` dialect of the `mavlink` crate (a superset of the core's set).
pub fn common_crc_extra(id: u32) -> Option<u8> {
    use ::mavlink::Message;
    ::mavlink::dialects::common::MavMessage::default_message_from_id(id)
        .map(|_| ::mavlink::dialects::common::MavMessage::extra_crc(id))
}

/// X.25 / MCRF4XX CRC as MAVLink defines it, over `data` then `extra`: the core's.
pub use pacflyer_autopilot::mavlink::frame::crc_frame as mavlink_crc;

/// Message id of a whole frame (as cut by the splitter).
pub fn message_id(frame: &[u8]) -> Option<u32> {
    match *frame.first()? {
        STX_V1 => frame.get(5).map(|&b| b as u32),
        STX_V2 => {
            let b = frame.get(7..10)?;
            Some(u32::from_le_bytes([b[0], b[1], b[2], 0]))
        }
        _ => None,
    }
}

/// Incremental splitter; one per byte stream.
pub struct FrameSplitter {
    buf: Vec<u8>,
    crc_extra: CrcExtraFn,
}

enum Step {
    /// `n` leading bytes are junk.
    Junk(usize),
    /// A frame of `n` bytes starts the buffer.
    Frame(usize),
    /// The buffer holds the start of a frame; more bytes needed.
    NeedMore,
}

impl FrameSplitter {
    pub fn new(crc_extra: CrcExtraFn) -> Self {
        Self { buf: Vec::with_capacity(2 * MAX_FRAME_LEN), crc_extra }
    }

    /// Append `bytes` and hand every chunk that is now complete to `out`, in stream order.
    pub fn push(&mut self, mut bytes: &[u8], out: &mut dyn FnMut(Chunk<'_>)) {
        while !bytes.is_empty() {
            // Feed at most one frame's worth at a time so the buffer stays bounded.
            let room = (2 * MAX_FRAME_LEN).saturating_sub(self.buf.len()).max(1);
            let take = room.min(bytes.len());
            self.buf.extend_from_slice(&bytes[..take]);
            bytes = &bytes[take..];
            self.drain(out);
        }
    }

    /// Give up on a partial frame at the end of the buffer (e.g. at the end of a UDP datagram,
    /// which carries whole frames): it goes out as junk.
    pub fn flush(&mut self, out: &mut dyn FnMut(Chunk<'_>)) {
        if !self.buf.is_empty() {
            out(Chunk::Junk(&self.buf));
            self.buf.clear();
        }
    }

    /// Bytes held back waiting for the rest of a frame.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    fn drain(&mut self, out: &mut dyn FnMut(Chunk<'_>)) {
        let mut start = 0;
        loop {
            match self.step(&self.buf[start..]) {
                Step::Junk(n) => {
                    out(Chunk::Junk(&self.buf[start..start + n]));
                    start += n;
                }
                Step::Frame(n) => {
                    out(Chunk::Frame(&self.buf[start..start + n]));
                    start += n;
                }
                Step::NeedMore => break,
            }
        }
        self.buf.drain(..start);
    }

    fn step(&self, b: &[u8]) -> Step {
        let Some(&first) = b.first() else { return Step::NeedMore };
        if first != STX_V1 && first != STX_V2 {
            let n = b.iter().position(|&x| x == STX_V1 || x == STX_V2).unwrap_or(b.len());
            return Step::Junk(n);
        }
        let (len, crc_start, id) = if first == STX_V1 {
            if b.len() < 6 {
                return Step::NeedMore;
            }
            (8 + b[1] as usize, 1, b[5] as u32)
        } else {
            if b.len() < 10 {
                return Step::NeedMore;
            }
            let signed = if b[2] & IFLAG_SIGNED != 0 { SIGNATURE_LEN } else { 0 };
            (12 + b[1] as usize + signed, 1, u32::from_le_bytes([b[7], b[8], b[9], 0]))
        };
        if b.len() < len {
            return Step::NeedMore;
        }
        let header_len = if first == STX_V1 { 6 } else { 10 };
        let crc_end = header_len + b[1] as usize;
        let want = u16::from_le_bytes([b[crc_end], b[crc_end + 1]]);
        match (self.crc_extra)(id) {
            Some(extra) if mavlink_crc(&b[crc_start..crc_end], extra) == want => Step::Frame(len),
            // Not a frame after all: skip the start byte and resynchronise.
            _ => Step::Junk(1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ::mavlink::dialects::common::{MavMessage, HEARTBEAT_DATA};
    use mavlink::{MavHeader, MavlinkVersion};

    fn heartbeat(version: MavlinkVersion, seq: u8) -> Vec<u8> {
        let mut v = Vec::new();
        let header = MavHeader { system_id: 1, component_id: 1, sequence: seq };
        let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        mavlink::write_versioned_msg(&mut v, version, header, &msg).unwrap();
        v
    }

    fn split_all(s: &mut FrameSplitter, bytes: &[u8]) -> Vec<(bool, Vec<u8>)> {
        let mut v = Vec::new();
        s.push(bytes, &mut |c| match c {
            Chunk::Frame(f) => v.push((true, f.to_vec())),
            Chunk::Junk(j) => v.push((false, j.to_vec())),
        });
        v
    }

    #[test]
    fn crc_matches_the_mavlink_crate() {
        let f = heartbeat(MavlinkVersion::V2, 3);
        let n = f.len();
        let crc = mavlink_crc(&f[1..n - 2], common_crc_extra(0).unwrap());
        assert_eq!(crc.to_le_bytes(), [f[n - 2], f[n - 1]]);
    }

    #[test]
    fn frames_survive_noise_and_byte_at_a_time_delivery() {
        let a = heartbeat(MavlinkVersion::V2, 1);
        let b = heartbeat(MavlinkVersion::V1, 2);
        let mut stream = vec![0x00, 0xFD, 0x01, 0x02]; // noise incl. a false start byte
        stream.extend(&a);
        stream.extend([0x55, 0xAA]);
        stream.extend(&b);
        let mut s = FrameSplitter::new(common_crc_extra);
        let mut frames = Vec::new();
        for byte in &stream {
            for (valid, c) in split_all(&mut s, core::slice::from_ref(byte)) {
                if valid {
                    frames.push(c);
                }
            }
        }
        assert_eq!(frames, vec![a, b]);
        assert_eq!(s.pending(), 0);
    }

    #[test]
    fn bad_crc_is_junk_and_the_next_frame_is_found() {
        let mut bad = heartbeat(MavlinkVersion::V2, 1);
        bad[12] ^= 0x40; // a payload byte: the CRC no longer matches
        let good = heartbeat(MavlinkVersion::V2, 2);
        let mut s = FrameSplitter::new(common_crc_extra);
        let mut stream = bad.clone();
        stream.extend(&good);
        let chunks = split_all(&mut s, &stream);
        let valid: Vec<_> = chunks.iter().filter(|c| c.0).map(|c| c.1.clone()).collect();
        assert_eq!(valid, vec![good]);
        let total: usize = chunks.iter().map(|c| c.1.len()).sum();
        assert_eq!(total, stream.len(), "every byte is accounted for");
    }

    #[test]
    fn truncated_frame_waits_then_flushes_as_junk() {
        let f = heartbeat(MavlinkVersion::V2, 1);
        let mut s = FrameSplitter::new(common_crc_extra);
        assert!(split_all(&mut s, &f[..7]).is_empty());
        assert_eq!(s.pending(), 7);
        let mut junk = Vec::new();
        s.flush(&mut |c| {
            if let Chunk::Junk(j) = c {
                junk.extend_from_slice(j)
            }
        });
        assert_eq!(junk, &f[..7]);
        assert_eq!(s.pending(), 0);
    }

    #[test]
    fn random_bytes_never_panic_and_stay_bounded() {
        let mut s = FrameSplitter::new(common_crc_extra);
        let mut x: u32 = 0x1234_5678;
        let mut bytes = vec![0u8; 100_000];
        for b in bytes.iter_mut() {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            // Bias towards start bytes so the frame paths are exercised.
            *b = if x % 7 == 0 { STX_V2 } else { x as u8 };
        }
        let mut seen = 0;
        s.push(&bytes, &mut |c| {
            seen += match c {
                Chunk::Frame(f) | Chunk::Junk(f) => f.len(),
            }
        });
        assert!(s.pending() <= MAX_FRAME_LEN);
        assert_eq!(seen + s.pending(), bytes.len());
    }

    #[test]
    fn message_id_of_v1_and_v2() {
        assert_eq!(message_id(&heartbeat(MavlinkVersion::V1, 0)), Some(0));
        assert_eq!(message_id(&heartbeat(MavlinkVersion::V2, 0)), Some(0));
        assert_eq!(message_id(&[1, 2]), None);
    }
}
