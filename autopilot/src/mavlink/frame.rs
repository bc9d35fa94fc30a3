//! MAVLink wire framing, sans-IO: bytes in, `(Header, MavMessage)` out, and back.
//!
//! # No-panic contract
//!
//! [`FrameParser::parse`] accepts any byte sequence, in chunks of any size (including empty),
//! and never panics; it uses a fixed buffer of [`MAX_FRAME_LEN`] bytes and does a bounded
//! amount of work per input byte. Every byte either becomes part of a returned frame or is
//! counted in [`ParserStats`]. [`serialize`] never panics either: it returns `None` when
//! `out` is shorter than [`MIN_SERIALIZE_BUF`]. `proptest` tests in this file and
//! `autopilot/tests/gcs_fuzz.rs` hold the code to this.
//!
//! # Resynchronisation
//!
//! A candidate frame starts at an STX byte (0xFE for v1, 0xFD for v2). If the candidate fails
//! (bad CRC, unknown message id, unsupported incompatibility flag, undecodable payload), only
//! its first byte is dropped and the search restarts right after it, so a real frame hidden in
//! the bytes of a false candidate (garbage that happened to contain an STX) is still found.
//!
//! # Signing
//!
//! A signed v2 frame (incompatibility flag 0x01) is parsed like any other; with a key
//! ([`FrameParser::parse_keyed`]) its signature is checked against it, and
//! [`FrameParser::last_signature`] tells the caller what the frame's signature block said.
//! Whether to act on the frame is the caller's decision (`gcs/signing.rs`). [`sign`] turns a
//! serialized frame into a signed one.

#[cfg(target_endian = "big")]
use mavlink_core::{MavlinkVersion, Message};

use super::messages::MavMessage;
use super::signing::{self, FrameSignature, SecretKey, IFLAG_SIGNED, SIGNATURE_BLOCK_LEN};

/// v1 start-of-frame marker.
pub const STX_V1: u8 = 0xFE;
/// v2 start-of-frame marker.
pub const STX_V2: u8 = 0xFD;
const V1_HEADER_LEN: usize = 6;
const V2_HEADER_LEN: usize = 10;
const CRC_LEN: usize = 2;
const SIGNATURE_LEN: usize = SIGNATURE_BLOCK_LEN;
/// Largest frame on the wire: v2 header, 255 payload bytes, CRC, signature.
pub const MAX_FRAME_LEN: usize = V2_HEADER_LEN + 255 + CRC_LEN + SIGNATURE_LEN;
/// The smallest `out` buffer [`serialize`] accepts: a signed v2 frame of maximum payload, so
/// that [`sign`] always has room for the signature block.
pub const MIN_SERIALIZE_BUF: usize = MAX_FRAME_LEN;

/// MAVLink protocol version of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    V1,
    V2,
}

/// The routing part of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    pub version: Version,
    pub sequence: u8,
    pub system_id: u8,
    pub component_id: u8,
    pub message_id: u32,
}

/// Counters of everything the parser threw away (for SYS_STATUS `errors_comm` and tests).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ParserStats {
    /// Frames decoded and returned.
    pub frames: u32,
    /// Candidates with a known message id whose CRC did not match.
    pub crc_errors: u32,
    /// Candidates with a message id outside the PacFlyer message set (cannot be CRC-checked).
    pub unknown_ids: u32,
    /// Candidates whose payload did not decode, or with unknown v2 incompatibility flags.
    pub bad_frames: u32,
    /// Bytes skipped while looking for a start-of-frame marker.
    pub bytes_skipped: u32,
}

/// Why a candidate frame was dropped (internal: the counters in [`ParserStats`] report it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParseError {
    Crc,
    UnknownId,
    BadFrame,
}

impl core::fmt::Display for ParseError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ParseError::Crc => "checksum mismatch",
            ParseError::UnknownId => "unknown message id",
            ParseError::BadFrame => "malformed frame",
        })
    }
}

/// Incremental frame parser for one link. 292 bytes of state.
pub struct FrameParser {
    buf: [u8; MAX_FRAME_LEN],
    len: u16,
    stats: ParserStats,
    /// The signature block of the frame `parse` returned last (`None`: it was unsigned).
    signature: Option<FrameSignature>,
}

impl Default for FrameParser {
    fn default() -> Self {
        Self::new()
    }
}

enum Step {
    /// A whole frame of this length starts at `buf[0]`, a message of the set with this tag
    /// and row whose payload is `buf[payload_at..]` (decoded by the caller, straight into
    /// what it returns).
    Frame { header: Header, tag: u8, row: MessageRow, payload_at: u8, frame_len: u16 },
    /// At least this many more bytes are needed.
    Need(usize),
    /// The candidate at `buf[0]` is not a frame.
    Drop(ParseError),
}

impl FrameParser {
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_FRAME_LEN],
            len: 0,
            stats: ParserStats {
                frames: 0,
                crc_errors: 0,
                unknown_ids: 0,
                bad_frames: 0,
                bytes_skipped: 0,
            },
            signature: None,
        }
    }

    pub fn stats(&self) -> ParserStats {
        self.stats
    }

    /// Consumes bytes from the front of `input` until a frame is complete and returns it;
    /// `None` once `input` is exhausted (a partial frame stays buffered for the next call).
    /// Call in a loop: `while let Some((h, m)) = p.parse(&mut rest) { .. }`. Signatures are
    /// not checked ([`parse_keyed`](Self::parse_keyed) checks them).
    pub fn parse(&mut self, input: &mut &[u8]) -> Option<(Header, MavMessage)> {
        self.parse_keyed(input, None)
    }

    /// The signature block of the frame the last `parse` returned: `None` if it was unsigned,
    /// else its link id, timestamp and whether the signature matched the key.
    pub fn last_signature(&self) -> Option<FrameSignature> {
        self.signature
    }

    /// [`parse`](Self::parse), checking the signature of a signed frame against `key`.
    ///
    /// Never inlined: its decode buffers then leave the stack before the caller handles the
    /// message (on the AVR, inlined, they sat under every handler: hundreds of bytes).
    #[inline(never)]
    pub fn parse_keyed(
        &mut self,
        input: &mut &[u8],
        key: Option<&SecretKey>,
    ) -> Option<(Header, MavMessage)> {
        loop {
            let len = self.len as usize;
            // Skip to the next start marker.
            if len > 0 && !is_stx(self.buf[0]) {
                let next = self.buf[1..len].iter().position(|&b| is_stx(b)).map_or(len, |p| p + 1);
                self.stats.bytes_skipped = self.stats.bytes_skipped.saturating_add(next as u32);
                self.consume(next);
                continue;
            }
            if len == 0 {
                // Fast path: skip garbage in the input without copying it.
                let skip = input.iter().position(|&b| is_stx(b)).unwrap_or(input.len());
                self.stats.bytes_skipped = self.stats.bytes_skipped.saturating_add(skip as u32);
                *input = &input[skip..];
                if input.is_empty() {
                    return None;
                }
            }
            match self.step() {
                Step::Frame { header, tag, row, payload_at, frame_len } => {
                    let at = usize::from(payload_at);
                    let payload = &self.buf[at..at + usize::from(self.buf[1])];
                    let msg = decode_row(tag, row, payload);
                    let frame_len = usize::from(frame_len);
                    self.signature = self.signature_of(key, frame_len);
                    self.consume(frame_len);
                    self.stats.frames = self.stats.frames.saturating_add(1);
                    return Some((header, msg));
                }
                Step::Drop(err) => {
                    match err {
                        ParseError::Crc => {
                            self.stats.crc_errors = self.stats.crc_errors.saturating_add(1)
                        }
                        ParseError::UnknownId => {
                            self.stats.unknown_ids = self.stats.unknown_ids.saturating_add(1)
                        }
                        ParseError::BadFrame => {
                            self.stats.bad_frames = self.stats.bad_frames.saturating_add(1)
                        }
                    }
                    self.consume(1);
                }
                Step::Need(n) => {
                    if input.is_empty() {
                        return None;
                    }
                    let take = n.min(input.len()).min(MAX_FRAME_LEN - self.len as usize);
                    let start = self.len as usize;
                    self.buf[start..start + take].copy_from_slice(&input[..take]);
                    self.len += take as u16;
                    *input = &input[take..];
                }
            }
        }
    }

    /// Examines the candidate at `buf[0]` (an STX byte, or an empty buffer).
    fn step(&self) -> Step {
        let have = self.len as usize;
        let buf = &self.buf[..have];
        if have < 3 {
            return Step::Need(3 - have);
        }
        let payload_len = buf[1] as usize;
        let v2 = buf[0] == STX_V2;
        let (header_len, trailer) = if v2 {
            let signed = buf[2] & IFLAG_SIGNED != 0;
            (V2_HEADER_LEN, CRC_LEN + if signed { SIGNATURE_LEN } else { 0 })
        } else {
            (V1_HEADER_LEN, CRC_LEN)
        };
        let frame_len = header_len + payload_len + trailer;
        if have < frame_len {
            return Step::Need(frame_len - have);
        }
        if v2 && buf[2] & !IFLAG_SIGNED != 0 {
            return Step::Drop(ParseError::BadFrame);
        }
        let header = if v2 {
            Header {
                version: Version::V2,
                sequence: buf[4],
                system_id: buf[5],
                component_id: buf[6],
                message_id: u32::from_le_bytes([buf[7], buf[8], buf[9], 0]),
            }
        } else {
            Header {
                version: Version::V1,
                sequence: buf[2],
                system_id: buf[3],
                component_id: buf[4],
                message_id: buf[5] as u32,
            }
        };
        let body_end = header_len + payload_len;
        let known = lookup(header.message_id);
        // An id outside the set is checked with CRC_EXTRA 0 (as `MavMessage::extra_crc`).
        let extra = known.map_or(0, |(_, row)| row.extra_crc);
        let crc = crc_frame(&buf[1..body_end], extra);
        if crc.to_le_bytes() != [buf[body_end], buf[body_end + 1]] {
            let unknown = known.is_none();
            return Step::Drop(if unknown { ParseError::UnknownId } else { ParseError::Crc });
        }
        match known {
            Some((tag, row)) => Step::Frame {
                header,
                tag,
                row,
                payload_at: header_len as u8,
                frame_len: frame_len as u16,
            },
            None => Step::Drop(ParseError::BadFrame),
        }
    }

    /// The signature block of the frame of `frame_len` bytes at `buf[0]`, checked with `key`.
    fn signature_of(&self, key: Option<&SecretKey>, frame_len: usize) -> Option<FrameSignature> {
        let buf = &self.buf[..frame_len];
        if buf[0] != STX_V2 || buf[2] & IFLAG_SIGNED == 0 {
            return None;
        }
        let (signed, block) = buf.split_at(frame_len - SIGNATURE_LEN);
        Some(signing::check(key, signed, block.try_into().ok()?))
    }

    /// Drops the first `n` buffered bytes.
    fn consume(&mut self, n: usize) {
        let len = self.len as usize;
        let n = n.min(len);
        self.buf.copy_within(n..len, 0);
        self.len = (len - n) as u16;
    }
}

/// One message of the set for the codec (`messages::CODEC_MESSAGES`, generated by build.rs).
#[derive(Clone, Copy)]
pub(crate) struct MessageRow {
    pub id: u16,
    pub extra_crc: u8,
    /// Payload length with the extension fields (MAVLink 2).
    pub len: u8,
    /// Payload length without them (MAVLink 1).
    pub base_len: u8,
    /// Its first row in `messages::CODEC_FIELDS`.
    pub first: u16,
    pub fields: u8,
    /// The bytes of the `MavMessage` its variant covers (tag, padding and payload struct).
    pub size: u8,
}

impl MessageRow {
    /// `size` for the payload type `D`: in a `#[repr(u8)]` enum it follows the tag at
    /// `align_of::<D>()` (as in [`FieldRow::at`]).
    pub(crate) const fn size_of<D>() -> u8 {
        let size = core::mem::align_of::<D>() + core::mem::size_of::<D>();
        assert!(size <= core::mem::size_of::<MavMessage>() && size <= 255);
        size as u8
    }
}

/// One field of a message in wire order (`messages::CODEC_FIELDS`): its bytes at `at` in the
/// `MavMessage` (tag at 0, so 0 means a char array, handled by `set_chars`/`chars_of`), `len`
/// bytes on the wire.
#[derive(Clone, Copy)]
pub(crate) struct FieldRow {
    at: u8,
    len: u8,
}

impl FieldRow {
    /// A char array of `len` bytes.
    #[allow(non_snake_case)]
    pub(crate) const fn CHARS(len: usize) -> Self {
        assert!(len <= 255);
        FieldRow { at: 0, len: len as u8 }
    }

    /// The field at `offset` in `D`, `len` bytes: in a `#[repr(u8)]` enum the payload `D`
    /// follows the tag at `align_of::<D>()` (the variant is a `repr(C)` struct of the tag
    /// and `D`).
    pub(crate) const fn at<D>(offset: usize, len: usize) -> Self {
        let at = core::mem::align_of::<D>() + offset;
        assert!(at + len <= core::mem::size_of::<MavMessage>(), "field inside the message");
        assert!(at <= 255 && len <= 255);
        FieldRow { at: at as u8, len: len as u8 }
    }
}

impl FieldRow {
    /// Whether `next` continues this field in memory as it does on the wire.
    const fn continued_by(&self, next: &FieldRow) -> bool {
        self.at != 0 && next.at != 0 && next.at as usize == self.at as usize + self.len as usize
    }
}

/// How many runs the fields of `messages` make when the fields that follow each other both
/// on the wire and in the message's memory are merged (for [`merge_runs`]).
pub(crate) const fn run_count<const N: usize, const M: usize>(
    messages: &[MessageRow; N],
    fields: &[FieldRow; M],
) -> usize {
    let (mut runs, mut m) = (0, 0);
    while m < N {
        let (first, count) = (messages[m].first as usize, messages[m].fields as usize);
        let mut i = 0;
        while i < count {
            if i == 0 || !fields[first + i - 1].continued_by(&fields[first + i]) {
                runs += 1;
            }
            i += 1;
        }
        m += 1;
    }
    runs
}

/// `messages` and `fields` with each message's fields merged into runs of bytes that are
/// contiguous both on the wire and in memory (a message whose field order in memory is its
/// wire order is one copy); `R` from [`run_count`]. At compile time, for the generated tables.
pub(crate) const fn merge_runs<const N: usize, const M: usize, const R: usize>(
    mut messages: [MessageRow; N],
    fields: &[FieldRow; M],
) -> ([MessageRow; N], [FieldRow; R]) {
    let mut runs = [FieldRow { at: 0, len: 0 }; R];
    let (mut r, mut m) = (0, 0);
    while m < N {
        let (first, count) = (messages[m].first as usize, messages[m].fields as usize);
        let start = r;
        let mut i = 0;
        while i < count {
            let f = fields[first + i];
            if i > 0 && fields[first + i - 1].continued_by(&f) {
                let len = runs[r - 1].len as usize + f.len as usize;
                assert!(len <= 255);
                runs[r - 1].len = len as u8;
            } else {
                runs[r] = f;
                r += 1;
            }
            i += 1;
        }
        messages[m].first = start as u16;
        messages[m].fields = (r - start) as u8;
        m += 1;
    }
    assert!(r == R, "run count");
    (messages, runs)
}

/// The tag of message `id` and its row, `None` outside the set: a binary search of the ids.
fn lookup(id: u32) -> Option<(u8, MessageRow)> {
    let table = &super::messages::CODEC_IDS;
    let (mut lo, mut hi) = (0, table.len());
    while lo < hi {
        let mid = (lo + hi) / 2;
        let (key, tag) = table.get(mid)?;
        let key = u32::from(key);
        if key == id {
            return Some((tag, super::messages::CODEC_MESSAGES.get(usize::from(tag))?));
        }
        if key < id {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    None
}

/// The tag of `msg` (its first byte: `MavMessage` is `#[repr(u8)]`).
fn tag_of(msg: &MavMessage) -> u8 {
    // SAFETY: a `#[repr(u8)]` enum starts with its tag byte.
    unsafe { *(msg as *const MavMessage).cast::<u8>() }
}

/// Message `id` decoded from `payload` as the generated `MavMessage::parse` decodes it (of
/// either version, which does not change the decoding: a short payload is zero padded, bytes
/// past the message's length are ignored); `None` for an id outside the set.
///
/// Table driven: one loop copies each field's little-endian wire bytes into the message (on
/// a little-endian machine they are its bytes in memory), instead of a decoder per message.
#[cfg(all(test, target_endian = "little"))]
fn decode(id: u32, payload: &[u8]) -> Option<MavMessage> {
    let (tag, row) = lookup(id)?;
    Some(decode_row(tag, row, payload))
}

/// [`decode`] of the message with `tag` and its `row`.
#[cfg(target_endian = "little")]
fn decode_row(tag: u8, row: MessageRow, payload: &[u8]) -> MavMessage {
    let mut msg = core::mem::MaybeUninit::<MavMessage>::uninit();
    let base = msg.as_mut_ptr().cast::<u8>();
    // SAFETY: `tag` is a variant's tag (the generated tables number the variants in order);
    // with the bytes its variant covers zero (`row.size`, inside the message: checked at
    // compile time) the message is that variant with every field 0 (integers, floats, and
    // char arrays of no text); the bytes past them are no part of this variant (padding),
    // so they may stay uninitialised. Each row's `at..at + len` is a field of that variant,
    // inside the message (checked at compile time), of integer or float type or an array of
    // them, for which any bytes are a valid value.
    let mut msg = unsafe {
        core::ptr::write_bytes(base, 0, usize::from(row.size));
        base.write(tag);
        let mut wire = 0usize;
        for i in 0..usize::from(row.fields) {
            let Some(f) = super::messages::CODEC_FIELDS.get(usize::from(row.first) + i) else {
                break;
            };
            let len = usize::from(f.len);
            if f.at != 0 && wire < payload.len() {
                let n = len.min(payload.len() - wire);
                core::ptr::copy_nonoverlapping(
                    payload.as_ptr().add(wire),
                    base.add(usize::from(f.at)),
                    n,
                );
            }
            wire += len;
        }
        msg.assume_init()
    };
    super::messages::set_chars(&mut msg, payload);
    msg
}

#[cfg(all(test, target_endian = "big"))]
fn decode(id: u32, payload: &[u8]) -> Option<MavMessage> {
    MavMessage::parse(MavlinkVersion::V2, id, payload).ok()
}

#[cfg(target_endian = "big")]
fn decode_row(_tag: u8, row: MessageRow, payload: &[u8]) -> MavMessage {
    MavMessage::parse(MavlinkVersion::V2, u32::from(row.id), payload).expect("an id of the set")
}

/// `msg`'s payload written into `out` (at least 255 bytes) as the generated `ser` writes it:
/// MAVLink 1 without the extension fields, MAVLink 2 with them and its trailing zeros cut
/// (one byte stays). Returns its length. Table driven, as [`decode`].
#[cfg(target_endian = "little")]
fn encode(msg: &MavMessage, row: MessageRow, version: Version, out: &mut [u8]) -> usize {
    let end = usize::from(if version == Version::V1 { row.base_len } else { row.len });
    let base = (msg as *const MavMessage).cast::<u8>();
    let mut wire = 0usize;
    for i in 0..usize::from(row.fields) {
        let Some(f) = super::messages::CODEC_FIELDS.get(usize::from(row.first) + i) else {
            break;
        };
        // A run may reach into the extension fields, which MAVLink 1 leaves out.
        let len = usize::from(f.len).min(end.saturating_sub(wire));
        if len == 0 || wire + len > out.len() {
            break;
        }
        let dst = &mut out[wire..wire + len];
        if f.at == 0 {
            let chars = super::messages::chars_of(msg);
            if chars.len() < len {
                break;
            }
            dst.copy_from_slice(&chars[..len]);
        } else {
            // SAFETY: `at..at + len` is a field of `msg`'s variant (the row is its tag's),
            // inside the message: initialised bytes.
            let src = unsafe { core::slice::from_raw_parts(base.add(usize::from(f.at)), len) };
            dst.copy_from_slice(src);
        }
        wire += len;
    }
    if version == Version::V2 {
        while wire > 1 && out[wire - 1] == 0 {
            wire -= 1;
        }
    }
    wire
}

#[cfg(target_endian = "big")]
fn encode(msg: &MavMessage, _row: MessageRow, version: Version, out: &mut [u8]) -> usize {
    let wire = match version {
        Version::V1 => MavlinkVersion::V1,
        Version::V2 => MavlinkVersion::V2,
    };
    msg.ser(wire, out)
}

/// The codec's row of `msg`.
fn row_of(msg: &MavMessage) -> MessageRow {
    // Every tag has its row (the generated tables list every variant).
    super::messages::CODEC_MESSAGES.get(usize::from(tag_of(msg))).unwrap_or(MessageRow {
        id: 0,
        extra_crc: 0,
        len: 0,
        base_len: 0,
        first: 0,
        fields: 0,
        size: 0,
    })
}

/// The MAVLink id of `msg` (as the generated `message_id`, from the codec's table).
pub fn message_id(msg: &MavMessage) -> u32 {
    u32::from(row_of(msg).id)
}

/// `payload[at..at + N]`, zero padded past its end (a char-array field, for `set_chars`).
pub(crate) fn wire_array<const N: usize>(payload: &[u8], at: usize) -> [u8; N] {
    let mut out = [0u8; N];
    if let Some(src) = payload.get(at..) {
        let n = src.len().min(N);
        out[..n].copy_from_slice(&src[..n]);
    }
    out
}

/// CRC_EXTRA of message `id`, 0 for an id outside the set (as `MavMessage::extra_crc`).
pub fn extra_crc(id: u32) -> u8 {
    lookup(id).map_or(0, |(_, row)| row.extra_crc)
}

/// `rows` sorted by their first element, for `CODEC_IDS` (a `const fn`: the table is built
/// at compile time; ids are unique, a duplicate fails the build).
pub(crate) const fn sorted_by_id<const N: usize>(mut rows: [(u16, u8); N]) -> [(u16, u8); N] {
    let mut i = 1;
    while i < N {
        let mut j = i;
        while j > 0 && rows[j - 1].0 > rows[j].0 {
            let t = rows[j - 1];
            rows[j - 1] = rows[j];
            rows[j] = t;
            j -= 1;
        }
        i += 1;
    }
    let mut k = 1;
    while k < N {
        assert!(rows[k - 1].0 < rows[k].0, "message id twice");
        k += 1;
    }
    rows
}

#[inline]
fn is_stx(b: u8) -> bool {
    b == STX_V1 || b == STX_V2
}

/// CRC-16/MCRF4XX (X.25) step, as MAVLink's `crc_accumulate`. Bitwise, without a lookup table:
/// a 512-byte table would sit in the AVR's 8 KB SRAM.
#[inline]
pub fn crc_accumulate(byte: u8, crc: u16) -> u16 {
    let mut tmp = byte ^ (crc as u8);
    tmp ^= tmp << 4;
    let tmp = tmp as u16;
    (crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)
}

/// CRC of a frame: the bytes after STX up to the end of the payload, then CRC_EXTRA.
pub fn crc_frame(bytes: &[u8], extra: u8) -> u16 {
    let mut crc = 0xFFFF;
    for &b in bytes {
        crc = crc_accumulate(b, crc);
    }
    crc_accumulate(extra, crc)
}

/// Writes `msg` as an unsigned MAVLink frame of `version` into `out`; returns its length. A v2
/// frame's payload has its trailing zeros truncated, as the standard requires; a v1 frame
/// carries the full payload without extensions. `None` if `out` is shorter than
/// [`MIN_SERIALIZE_BUF`], or for v1 if the message id does not fit (> 255).
pub fn serialize(
    version: Version,
    sequence: u8,
    system_id: u8,
    component_id: u8,
    msg: &MavMessage,
    out: &mut [u8],
) -> Option<usize> {
    let row = row_of(msg);
    let id = u32::from(row.id);
    if out.len() < MIN_SERIALIZE_BUF || (version == Version::V1 && id > 255) {
        return None;
    }
    let header_len = match version {
        Version::V1 => V1_HEADER_LEN,
        Version::V2 => V2_HEADER_LEN,
    };
    let payload_len = encode(msg, row, version, &mut out[header_len..header_len + 255]);
    let [id0, id1, id2, _] = id.to_le_bytes();
    let len = payload_len as u8;
    match version {
        Version::V1 => out[..V1_HEADER_LEN].copy_from_slice(&[
            STX_V1,
            len,
            sequence,
            system_id,
            component_id,
            id0,
        ]),
        // Incompatibility and compatibility flags 0: unsigned.
        Version::V2 => out[..V2_HEADER_LEN].copy_from_slice(&[
            STX_V2,
            len,
            0,
            0,
            sequence,
            system_id,
            component_id,
            id0,
            id1,
            id2,
        ]),
    }
    let body_end = header_len + payload_len;
    let crc = crc_frame(&out[1..body_end], row.extra_crc);
    out[body_end..body_end + CRC_LEN].copy_from_slice(&crc.to_le_bytes());
    Some(body_end + CRC_LEN)
}

#[cfg(feature = "signing")]
/// Signs the unsigned v2 frame `out[..len]` (as [`serialize`] wrote it): sets the signed flag,
/// renews the CRC and appends the signature block of `link_id` and `timestamp_10us`. Returns
/// the new length; `None` if `out[..len]` is not a v2 frame or `out` has no room for the block.
pub fn sign(
    out: &mut [u8],
    len: usize,
    key: &SecretKey,
    link_id: u8,
    timestamp_10us: u64,
) -> Option<usize> {
    if len < V2_HEADER_LEN + CRC_LEN
        || out.len() < len + SIGNATURE_LEN
        || out[0] != STX_V2
        || len != V2_HEADER_LEN + out[1] as usize + CRC_LEN
    {
        return None;
    }
    out[2] |= IFLAG_SIGNED;
    let id = u32::from_le_bytes([out[7], out[8], out[9], 0]);
    let body_end = len - CRC_LEN;
    let crc = crc_frame(&out[1..body_end], extra_crc(id));
    out[body_end..len].copy_from_slice(&crc.to_le_bytes());
    out[len] = link_id;
    out[len + 1..len + 7].copy_from_slice(&timestamp_10us.to_le_bytes()[..6]);
    let sig = signing::signature(key, &out[..len], link_id, timestamp_10us);
    out[len + 7..len + SIGNATURE_LEN].copy_from_slice(&sig);
    Some(len + SIGNATURE_LEN)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mavlink::messages::*;
    use mavlink_core::{MavlinkVersion, Message};
    use proptest::prelude::*;

    fn heartbeat() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 19,
            mavtype: 21,
            autopilot: 3,
            base_mode: 129,
            system_status: 4,
            mavlink_version: 3,
        })
    }

    fn frame(msg: &MavMessage, seq: u8) -> Vec<u8> {
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = serialize(Version::V2, seq, 1, 1, msg, &mut out).unwrap();
        out[..n].to_vec()
    }

    fn parse_all(p: &mut FrameParser, mut bytes: &[u8]) -> Vec<(Header, MavMessage)> {
        let mut v = Vec::new();
        while let Some(f) = p.parse(&mut bytes) {
            v.push(f);
        }
        v
    }

    /// A HEARTBEAT v2 frame as pymavlink 2.4.50 writes it (`MAVLink(None, 1, 1)` with
    /// `heartbeat_encode(21, 3, 129, 19, 4)`, WIRE_PROTOCOL 2.0): pins CRC and CRC_EXTRA.
    const PYMAVLINK_HEARTBEAT: [u8; 21] = [
        0xfd, 0x09, 0x00, 0x00, 0x07, 0x01, 0x01, 0x00, 0x00, 0x00, 0x13, 0x00, 0x00, 0x00, 0x15,
        0x03, 0x81, 0x04, 0x03, 0x86, 0xac,
    ];

    #[test]
    fn matches_pymavlink_bytes() {
        let mut p = FrameParser::new();
        let got = parse_all(&mut p, &PYMAVLINK_HEARTBEAT);
        assert_eq!(got.len(), 1, "{:?}", p.stats());
        assert_eq!(got[0].1, heartbeat());
        assert_eq!(got[0].0.sequence, 7);
        assert_eq!(frame(&heartbeat(), 7), PYMAVLINK_HEARTBEAT.to_vec());
    }

    /// CRC_EXTRA of every message in the set equals pymavlink 2.4.50's `common` (id, crc_extra):
    /// the subset's field lists are the standard ones.
    #[test]
    fn crc_extra_matches_pymavlink_common() {
        const PYMAVLINK: [(u32, u8); 50] = [
            (0, 50),
            (1, 124),
            (2, 137),
            (11, 89),
            (20, 214),
            (21, 159),
            (22, 220),
            (23, 168),
            (24, 24),
            (30, 39),
            (32, 185),
            (33, 104),
            (36, 222),
            (39, 254),
            (40, 230),
            (41, 28),
            (42, 28),
            (43, 132),
            (44, 221),
            (45, 232),
            (46, 11),
            (47, 153),
            (51, 196),
            (62, 183),
            (65, 118),
            (66, 148),
            (69, 243),
            (70, 124),
            (73, 38),
            (74, 20),
            (75, 158),
            (76, 152),
            (77, 143),
            (92, 54),
            (93, 47),
            (107, 108),
            (109, 185),
            (111, 34),
            (113, 124),
            (115, 4),
            (147, 154),
            (148, 178),
            (162, 189),
            // WIND (ardupilotmega.xml).
            (168, 1),
            (242, 104),
            (243, 85),
            (244, 95),
            (245, 130),
            (253, 83),
            (256, 71),
        ];
        // VIBRATION with the IMU fault checks.
        #[cfg(feature = "imu_checks")]
        assert_eq!(MavMessage::extra_crc(241), 90, "CRC_EXTRA of VIBRATION");
        for (id, extra) in PYMAVLINK {
            assert!(MavMessage::default_message_from_id(id).is_some(), "message {id} missing");
            assert_eq!(MavMessage::extra_crc(id), extra, "CRC_EXTRA of message {id}");
        }
        // The log protocol's (LOG_REQUEST_LIST, LOG_ENTRY always; the rest with `logs`).
        const LOGS: [(u32, u8); 6] =
            [(117, 128), (118, 56), (119, 116), (120, 134), (121, 237), (122, 203)];
        let n = if cfg!(feature = "logs") { 6 } else { 2 };
        for (id, extra) in &LOGS[..n] {
            assert_eq!(MavMessage::extra_crc(*id), *extra, "CRC_EXTRA of message {id}");
        }
    }

    /// The flash table's lookup the framing uses gives the generated `extra_crc` for every id
    /// (0 outside the set, ids above 16 bits too).
    #[test]
    fn extra_crc_table_equals_the_generated_match() {
        for id in (0..70_000u32).chain([1 << 24, u32::MAX]) {
            assert_eq!(extra_crc(id), MavMessage::extra_crc(id), "message {id}");
        }
        assert!(extra_crc(0) != 0 && extra_crc(256) != 0, "HEARTBEAT and SETUP_SIGNING");
    }

    /// The table-driven codec decodes every id exactly as the generated `MavMessage::parse`
    /// (short, exact and over-long payloads, both versions; ids outside the set refused
    /// alike), encodes each decoded message exactly as the generated `ser` (both versions)
    /// and gives its generated `message_id`. Decodings compared as `Debug` text, so that NaN
    /// fields compare equal.
    #[test]
    fn table_codec_equals_the_generated_code() {
        let mut seed = 0x1234_5678u32;
        let mut payload = [0u8; 255];
        let mut known = 0;
        for id in 0..1024u32 {
            known += usize::from(MavMessage::default_message_from_id(id).is_some());
            for len in [0, 1, 3, 20, 40, 80, 255] {
                for (i, b) in payload.iter_mut().enumerate() {
                    seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                    // Some zero bytes, so that truncation and empty texts occur.
                    *b = if i % 7 == (seed as usize >> 8) % 7 { 0 } else { (seed >> 16) as u8 };
                }
                for v in [MavlinkVersion::V1, MavlinkVersion::V2] {
                    let ours = decode(id, &payload[..len]);
                    let theirs = MavMessage::parse(v, id, &payload[..len]);
                    assert_eq!(
                        format!("{ours:?}"),
                        format!("{:?}", theirs.ok()),
                        "id {id}, {len} B"
                    );
                    let Some(msg) = ours else { continue };
                    assert_eq!(message_id(&msg), msg.message_id(), "id {id}");
                    let version = if v == MavlinkVersion::V1 { Version::V1 } else { Version::V2 };
                    let (mut a, mut b) = ([0u8; 255], [0xAAu8; 255]);
                    let n = encode(&msg, row_of(&msg), version, &mut a);
                    let m = msg.ser(v, &mut b);
                    assert_eq!(a[..n], b[..m], "id {id}, {len} B, {v:?}");
                }
            }
        }
        // FILE_TRANSFER_PROTOCOL is in the set only with the `ftp` feature, LOG_REQUEST_DATA,
        // LOG_DATA, LOG_ERASE and LOG_REQUEST_END only with `logs` (build.rs).
        let set = 52
            + usize::from(cfg!(feature = "imu_checks"))
            + usize::from(cfg!(feature = "ftp"))
            + 4 * usize::from(cfg!(feature = "logs"));
        assert_eq!(known, set, "every message of the set was compared");
    }

    /// Messages built field by field (not decoded) encode as the generated `ser` writes them,
    /// texts too: the char arrays' bytes come from the typed field.
    #[test]
    fn built_messages_encode_as_the_generated_ser() {
        let msgs = [
            heartbeat(),
            MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity: 4,
                text: "PreArm: hello".into(),
                id: 7,
                chunk_seq: 0,
            }),
            MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
                param_value: -2.5,
                param_count: 248,
                param_index: 3,
                param_id: "Q_ASSIST_SPEED".into(),
                param_type: 9,
            }),
            crate::mavlink::command_long((1, 1), 400, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, f32::NAN]),
        ];
        for msg in &msgs {
            for (version, v) in
                [(Version::V1, MavlinkVersion::V1), (Version::V2, MavlinkVersion::V2)]
            {
                let (mut a, mut b) = ([0u8; 255], [0u8; 255]);
                let n = encode(msg, row_of(msg), version, &mut a);
                let m = msg.ser(v, &mut b);
                assert_eq!(a[..n], b[..m], "{msg:?} {v:?}");
            }
        }
    }

    #[test]
    fn v1_round_trip() {
        let mut out = [0u8; MAX_FRAME_LEN];
        let msg = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        });
        let n = serialize(Version::V1, 3, 255, 190, &msg, &mut out).unwrap();
        let mut p = FrameParser::new();
        let got = parse_all(&mut p, &out[..n]);
        assert_eq!(
            got,
            vec![(
                Header {
                    version: Version::V1,
                    sequence: 3,
                    system_id: 255,
                    component_id: 190,
                    message_id: 21
                },
                msg
            )]
        );
    }

    #[test]
    fn bad_crc_dropped_and_counted_then_resync() {
        let mut bytes = frame(&heartbeat(), 1);
        let last = bytes.len() - 1;
        bytes[last] ^= 0xFF;
        bytes.extend(frame(&heartbeat(), 2));
        let mut p = FrameParser::new();
        let got = parse_all(&mut p, &bytes);
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].0.sequence, 2);
        assert_eq!(p.stats().crc_errors, 1);
    }

    #[test]
    fn frame_hidden_in_false_candidate_is_found() {
        // An STX with a long length field swallows the real frame behind it.
        let mut bytes = vec![STX_V2, 200, 0];
        bytes.extend(frame(&heartbeat(), 9));
        bytes.extend([0u8; 250]);
        let mut p = FrameParser::new();
        let got = parse_all(&mut p, &bytes);
        assert_eq!(got.len(), 1, "{:?}", p.stats());
        assert_eq!(got[0].0.sequence, 9);
    }

    #[test]
    fn byte_at_a_time_equals_whole() {
        let mut bytes = frame(&heartbeat(), 1);
        bytes.extend(frame(
            &MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 0,
            }),
            2,
        ));
        let mut p = FrameParser::new();
        let mut got = Vec::new();
        for b in &bytes {
            got.extend(parse_all(&mut p, core::slice::from_ref(b)));
        }
        assert_eq!(got, parse_all(&mut FrameParser::new(), &bytes));
        assert_eq!(got.len(), 2);
    }

    #[test]
    fn unknown_id_counted() {
        // RAW_IMU (27) is not in the set.
        let mut bytes = vec![STX_V2, 1, 0, 0, 0, 1, 1, 27, 0, 0, 5];
        let crc = crc_frame(&bytes[1..], 144);
        bytes.extend(crc.to_le_bytes());
        let mut p = FrameParser::new();
        assert!(parse_all(&mut p, &bytes).is_empty());
        assert_eq!(p.stats().unknown_ids, 1);
    }

    #[test]
    fn signed_frame_accepted() {
        let mut bytes = frame(&heartbeat(), 4);
        bytes[2] = IFLAG_SIGNED;
        let n = bytes.len();
        let crc = crc_frame(&bytes[1..n - 2], 50);
        bytes[n - 2..].copy_from_slice(&crc.to_le_bytes());
        bytes.extend([0xAA; SIGNATURE_LEN]);
        let got = parse_all(&mut FrameParser::new(), &bytes);
        assert_eq!(got.len(), 1);
    }

    /// A HEARTBEAT signed by pymavlink 2.4.50: `MAVLink(None, 1, 1)` with
    /// the signing state of `mavutil`'s `setup_signing(bytes(range(32)),
    /// initial_timestamp=123456789, link_id=7)` and `heartbeat_encode(21, 3, 129, 19, 4)` packed
    /// with `seq` 7. Pins the
    /// signature (key, header, payload, CRC, link id, timestamp) against the reference.
    #[cfg(feature = "signing")]
    const PYMAVLINK_SIGNED_HEARTBEAT: [u8; 34] = [
        0xfd, 0x09, 0x01, 0x00, 0x07, 0x01, 0x01, 0x00, 0x00, 0x00, 0x13, 0x00, 0x00, 0x00, 0x15,
        0x03, 0x81, 0x04, 0x03, 0x61, 0x54, 0x07, 0x15, 0xcd, 0x5b, 0x07, 0x00, 0x00, 0x75, 0xf1,
        0xbb, 0x8f, 0x36, 0x76,
    ];

    #[cfg(feature = "signing")]
    fn test_key() -> SecretKey {
        core::array::from_fn(|i| i as u8)
    }

    #[cfg(feature = "signing")]
    #[test]
    fn signature_matches_pymavlink() {
        let mut p = FrameParser::new();
        let mut rest: &[u8] = &PYMAVLINK_SIGNED_HEARTBEAT;
        let (h, m) = p.parse_keyed(&mut rest, Some(&test_key())).expect("frame");
        assert_eq!((h.sequence, m), (7, heartbeat()));
        let sig = p.last_signature().expect("signed");
        assert_eq!(sig, FrameSignature { link_id: 7, timestamp_10us: 123_456_789, valid: true });
        // And our signer writes the same bytes.
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = serialize(Version::V2, 7, 1, 1, &heartbeat(), &mut out).unwrap();
        let n = sign(&mut out, n, &test_key(), 7, 123_456_789).unwrap();
        assert_eq!(out[..n], PYMAVLINK_SIGNED_HEARTBEAT);
    }

    #[cfg(feature = "signing")]
    #[test]
    fn wrong_key_or_changed_bytes_make_the_signature_invalid() {
        let mut other = test_key();
        other[31] ^= 1;
        let mut p = FrameParser::new();
        let mut rest: &[u8] = &PYMAVLINK_SIGNED_HEARTBEAT;
        assert!(p.parse_keyed(&mut rest, Some(&other)).is_some());
        assert!(!p.last_signature().unwrap().valid, "wrong key");
        // A changed timestamp (the CRC does not cover the block, the signature does).
        let mut bytes = PYMAVLINK_SIGNED_HEARTBEAT;
        bytes[23] ^= 0x01;
        let mut rest: &[u8] = &bytes;
        assert!(p.parse_keyed(&mut rest, Some(&test_key())).is_some());
        assert!(!p.last_signature().unwrap().valid, "changed timestamp");
        // Without a key: parsed, reported as signed, not valid.
        let mut rest: &[u8] = &PYMAVLINK_SIGNED_HEARTBEAT;
        assert!(p.parse(&mut rest).is_some());
        assert!(!p.last_signature().unwrap().valid);
        // An unsigned frame after it reports no signature.
        let f = frame(&heartbeat(), 3);
        let mut rest: &[u8] = &f;
        assert!(p.parse_keyed(&mut rest, Some(&test_key())).is_some());
        assert_eq!(p.last_signature(), None);
    }

    #[cfg(feature = "signing")]
    #[test]
    fn sign_refuses_what_it_cannot_sign() {
        let mut out = [0u8; MAX_FRAME_LEN];
        let n = serialize(Version::V1, 0, 1, 1, &heartbeat(), &mut out).unwrap();
        assert_eq!(sign(&mut out, n, &test_key(), 0, 1), None, "v1 frame");
        let n = serialize(Version::V2, 0, 1, 1, &heartbeat(), &mut out).unwrap();
        assert_eq!(sign(&mut out[..n + 12], n, &test_key(), 0, 1), None, "no room");
        assert_eq!(sign(&mut out, n - 1, &test_key(), 0, 1), None, "wrong length");
    }

    #[test]
    fn short_buffer_is_none_not_panic() {
        let mut out = [0u8; 100];
        assert_eq!(serialize(Version::V2, 0, 1, 1, &heartbeat(), &mut out), None);
    }

    proptest! {
        /// No input panics; valid traffic after arbitrary garbage is still parsed.
        #[test]
        fn garbage_then_valid(garbage in proptest::collection::vec(any::<u8>(), 0..600), split in 0usize..700) {
            let mut bytes = garbage.clone();
            // A garbage STX near the end may legitimately swallow a later frame whole; three
            // frames after a 280-byte gap always leave at least one intact frame to find.
            bytes.extend([0u8; MAX_FRAME_LEN]);
            for s in 0..3u8 {
                bytes.extend(frame(&heartbeat(), 100 + s));
            }
            let split = split.min(bytes.len());
            let mut p = FrameParser::new();
            let mut got = parse_all(&mut p, &bytes[..split]);
            got.extend(parse_all(&mut p, &bytes[split..]));
            let ours: Vec<_> = got.iter().filter(|(h, _)| h.sequence >= 100 && h.system_id == 1).collect();
            prop_assert!(ours.len() == 3, "found {} of 3, stats {:?}", ours.len(), p.stats());
        }

        /// Every frame survives truncation of a preceding frame and arbitrary chunking.
        #[test]
        fn truncated_frame_then_valid(cut in 1usize..20, chunks in proptest::collection::vec(1usize..40, 1..30)) {
            let whole = frame(&heartbeat(), 1);
            let mut bytes = whole[..cut.min(whole.len() - 1)].to_vec();
            bytes.extend([0u8; MAX_FRAME_LEN]);
            bytes.extend(frame(&heartbeat(), 2));
            let mut p = FrameParser::new();
            let mut got = Vec::new();
            let mut rest: &[u8] = &bytes;
            for c in chunks.iter().cycle() {
                if rest.is_empty() { break; }
                let (a, b) = rest.split_at((*c).min(rest.len()));
                got.extend(parse_all(&mut p, a));
                rest = b;
            }
            prop_assert!(got.iter().any(|(h, _)| h.sequence == 2));
        }

        /// Random bytes after an STX of each version never panic, with or without a key to
        /// check signatures against (the signed flag set or not).
        #[test]
        fn random_candidates(v2 in any::<bool>(), keyed in any::<bool>(), body in proptest::collection::vec(any::<u8>(), 0..300)) {
            let mut bytes = vec![if v2 { STX_V2 } else { STX_V1 }];
            bytes.extend(body);
            let mut p = FrameParser::new();
            let key = [3u8; 32];
            let mut rest: &[u8] = &bytes;
            while p.parse_keyed(&mut rest, keyed.then_some(&key)).is_some() {
                // Without the `signing` feature nothing can match.
                prop_assert!(cfg!(feature = "signing") || !p.last_signature().is_some_and(|s| s.valid));
            }
        }
    }
}
