//! MAVLink FTP (FILE_TRANSFER_PROTOCOL, <https://mavlink.io/en/services/ftp.html>) as
//! ArduPilot's `GCS_FTP` serves it, over a read-only virtual file system:
//!
//! ```text
//! /                  D@PARAM
//! @PARAM/            Fparam.pck<TAB>size
//! @PARAM/param.pck   the parameter table in ArduPilot's packed format (param_pck.rs),
//!                    with `?withdefaults=1`, `start=N`, `count=C` as ArduPilot takes them
//! ```
//!
//! Payload (251 bytes): `u16` seq_number, session, opcode, size, req_opcode, burst_complete,
//! a pad byte, `u32` offset, then `size` data bytes (at most [`DATA_LEN`]). A reply carries
//! the request's seq_number + 1, its session and its opcode as `req_opcode`; the packets of a
//! burst count on from there.
//!
//! - Sessions: the client picks the session number (MAVProxy a random one per transfer); a
//!   session is the (link, system, component, session number) that opened a file, at most
//!   [`SESSIONS`] at once. As on ArduPilot a new open takes a free slot, else the slot idle
//!   longest if idle for 3 s, else NAKs NoSessionsAvailable; a session idle for 20 s is free.
//!   TerminateSession closes one (ACKed even when unknown: clients send it blindly at the end of
//!   every operation), ResetSessions all of the sender's on that link.
//! - ReadFile / BurstReadFile on no open session: NAK InvalidSession. A read past the end:
//!   NAK EOF. A burst sends packets of the requested size (239 when 0) from the offset until
//!   the end (the short last packet has burst_complete set, then a NAK EOF at the end offset,
//!   as ArduPilot), at most 2000 packets per request. It is paced when the shell gave the link's
//!   bandwidth ([`FtpServer::set_link_bandwidth`]): ArduPilot's rule, one packet per three
//!   packet times, so a burst takes at most a third of a link without flow control.
//! - A repeated OpenFileRO (same seq_number, the ACK was lost) gets the ACK again.
//! - Writes, removes, renames, directories: NAK FileProtected (the file system is read-only);
//!   unknown opcodes: NAK UnknownCommand; a size over 239 or a name not ending within it:
//!   NAK InvalidDataSize; an unknown path: NAK FileNotFound.
//!
//! Memory is fixed: [`SESSIONS`] sessions and [`PENDING`] queued replies, each a few bytes.
//! Replies are rendered when the shell polls (file bytes are generated then, from the live
//! parameter table), never stored as 251-byte payloads.

use crate::flash::Decimal;
use crate::mavlink::messages::FILE_TRANSFER_PROTOCOL_DATA;
use crate::params::Params;
use crate::types::time::Micros;

use super::link::LinkId;
use super::param_pck::{self, PckOptions};
use super::reply::Peer;
use super::MAX_LINKS;

/// `MAV_FTP_OPCODE`.
pub mod op {
    pub const NONE: u8 = 0;
    pub const TERMINATE_SESSION: u8 = 1;
    pub const RESET_SESSIONS: u8 = 2;
    pub const LIST_DIRECTORY: u8 = 3;
    pub const OPEN_FILE_RO: u8 = 4;
    pub const READ_FILE: u8 = 5;
    pub const CREATE_FILE: u8 = 6;
    pub const WRITE_FILE: u8 = 7;
    pub const REMOVE_FILE: u8 = 8;
    pub const CREATE_DIRECTORY: u8 = 9;
    pub const REMOVE_DIRECTORY: u8 = 10;
    pub const OPEN_FILE_WO: u8 = 11;
    pub const TRUNCATE_FILE: u8 = 12;
    pub const RENAME: u8 = 13;
    pub const CALC_FILE_CRC32: u8 = 14;
    pub const BURST_READ_FILE: u8 = 15;
    pub const ACK: u8 = 128;
    pub const NAK: u8 = 129;
}

/// `MAV_FTP_ERR` (first data byte of a NAK).
pub mod err {
    pub const FAIL: u8 = 1;
    pub const FAIL_ERRNO: u8 = 2;
    pub const INVALID_DATA_SIZE: u8 = 3;
    pub const INVALID_SESSION: u8 = 4;
    pub const NO_SESSIONS_AVAILABLE: u8 = 5;
    pub const EOF: u8 = 6;
    pub const UNKNOWN_COMMAND: u8 = 7;
    pub const FILE_PROTECTED: u8 = 9;
    pub const FILE_NOT_FOUND: u8 = 10;
}

/// EINVAL, the errno ArduPilot sends with FailErrno for a bad `param.pck` query.
const EINVAL: u8 = 22;

/// Header bytes of the payload before the data.
pub const HEADER_LEN: usize = 12;
/// Data bytes per packet (251 - 12).
pub const DATA_LEN: usize = 239;
/// Sessions open at once (ArduPilot serves 5; MAVProxy runs one per transfer, and its
/// parameter download needs one).
/// On the board 2: a session left open by an aborted transfer then blocks no new one.
pub const SESSIONS: usize = if cfg!(feature = "std") { 4 } else { 2 };
/// Replies waiting to be polled (a client waits for each answer before the next request,
/// except bursts, which are not queued here; more clients or links need more).
pub const PENDING: usize = if cfg!(feature = "std") { 8 } else { 2 };
/// A session idle this long may be taken over by a new open when all are in use (ArduPilot).
const SESSION_REUSE_US: u64 = 3_000_000;
/// A session idle this long is closed (ArduPilot).
const SESSION_EXPIRE_US: u64 = 20_000_000;
/// Packets of one BurstReadFile at most (ArduPilot's transfer size).
const BURST_PACKETS: u16 = 2000;
/// Bytes of a FILE_TRANSFER_PROTOCOL frame around its data: v2 header 10, CRC 2, targets 3,
/// FTP header 12 (trailing zeros are cut, so a packet is about this plus its data).
const FRAME_OVERHEAD: u32 = 27;

/// A directory of the virtual file system.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dir {
    Root,
    Param,
}

/// What a path names.
enum Path {
    Dir(Dir),
    ParamPck(Option<PckOptions>),
    Unknown,
}

/// `name` as the client sent it: `@PARAM/param.pck?...`, with or without a leading `/`.
fn resolve(name: &[u8]) -> Path {
    let mut n = name;
    if n.len() > 1 && n.last() == Some(&b'/') {
        n = &n[..n.len() - 1];
    }
    if matches!(n, b"" | b"/" | b".") {
        return Path::Dir(Dir::Root);
    }
    let n = n.strip_prefix(b"/").unwrap_or(n);
    if n == b"@PARAM" {
        return Path::Dir(Dir::Param);
    }
    match n.strip_prefix(b"@PARAM/param.pck") {
        Some(query) if query.is_empty() || query[0] == b'?' => {
            Path::ParamPck(PckOptions::parse(query))
        }
        _ => Path::Unknown,
    }
}

/// The file name in a request's data: the bytes up to `size` (and a NUL before it), as
/// ArduPilot's `check_name_len` accepts them.
fn name_of(size: u8, data: &[u8]) -> Option<&[u8]> {
    let size = size as usize;
    if size == 0 || size > DATA_LEN {
        return None;
    }
    let d = &data[..size];
    let len = d.iter().position(|&b| b == 0).unwrap_or(size);
    (len == size || len + 1 == size).then_some(&d[..len])
}

/// The body of a queued reply, rendered at poll time.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Body {
    Ack,
    /// ACK with a `u32` (file size of an open, CRC).
    AckU32(u32),
    /// NAK with an error code and, for FailErrno, the errno.
    Nak(u8, u8),
    /// File bytes of a ReadFile.
    Read {
        opts: PckOptions,
        block: u8,
        offset: u32,
        size: u8,
    },
    List {
        dir: Dir,
        offset: u32,
    },
}

/// A queued reply.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pending {
    link: LinkId,
    to: Peer,
    session: u8,
    seq: u16,
    req_opcode: u8,
    body: Body,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Burst {
    offset: u32,
    size: u8,
    seq: u16,
    left: u16,
    next_at: Micros,
    /// The EOF NAK went out: the burst is over.
    done: bool,
}

/// An open file.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Session {
    link: LinkId,
    peer: Peer,
    id: u8,
    opts: PckOptions,
    /// The first read's size: the padding of `param.pck` follows it (ArduPilot), so that a
    /// re-read of a lost packet gets the same bytes.
    block: u8,
    /// seq_number of the OpenFileRO that opened it (a repeat gets its ACK again).
    open_seq: u16,
    last_active: Micros,
    burst: Option<Burst>,
}

/// The FTP server of all links.
pub struct FtpServer {
    sessions: [Option<Session>; SESSIONS],
    pending: [Option<Pending>; PENDING],
    /// Link bandwidth in bytes/s for burst pacing (0: not paced, e.g. UDP).
    bandwidth: [u32; MAX_LINKS],
    /// Replies dropped because the queue was full (the client retries).
    pub dropped: u16,
}

impl Default for FtpServer {
    fn default() -> Self {
        Self::new()
    }
}

/// Who sent a request, and when (one argument: see `param_pck::EntryArgs`).
struct Client {
    now: Micros,
    link: LinkId,
    peer: Peer,
}

/// Request header fields.
struct Request<'a> {
    seq: u16,
    session: u8,
    opcode: u8,
    size: u8,
    offset: u32,
    data: &'a [u8],
}

impl Request<'_> {
    fn parse(p: &[u8; 251]) -> Request<'_> {
        Request {
            seq: u16::from_le_bytes([p[0], p[1]]),
            session: p[2],
            opcode: p[3],
            size: p[4],
            offset: u32::from_le_bytes([p[8], p[9], p[10], p[11]]),
            data: &p[HEADER_LEN..],
        }
    }
}

impl FtpServer {
    pub const fn new() -> Self {
        FtpServer {
            sessions: [None; SESSIONS],
            pending: [None; PENDING],
            bandwidth: [0; MAX_LINKS],
            dropped: 0,
        }
    }

    /// Paces bursts on `link` for a line of `bytes_per_s` (a UART's baud / 10; 0: no pacing).
    pub fn set_link_bandwidth(&mut self, link: LinkId, bytes_per_s: u32) {
        if let Some(b) = self.bandwidth.get_mut(link as usize) {
            *b = bytes_per_s;
        }
    }

    fn find(&self, link: LinkId, peer: Peer, id: u8, now: Micros) -> Option<usize> {
        self.sessions.iter().position(|s| {
            s.is_some_and(|s| {
                s.link == link
                    && s.peer == peer
                    && s.id == id
                    && now.since(s.last_active) < SESSION_EXPIRE_US
            })
        })
    }

    fn push(&mut self, p: Pending) {
        match self.pending.iter_mut().find(|q| q.is_none()) {
            Some(slot) => *slot = Some(p),
            None => self.dropped = self.dropped.saturating_add(1),
        }
    }

    /// Handles one FILE_TRANSFER_PROTOCOL request from `from` on `link`.
    pub fn handle(
        &mut self,
        now: Micros,
        link: LinkId,
        from: Peer,
        m: &FILE_TRANSFER_PROTOCOL_DATA,
        params: &Params,
    ) {
        if link as usize >= MAX_LINKS {
            return;
        }
        let r = Request::parse(&m.payload);
        let reply = |body| Pending {
            link,
            to: from,
            session: r.session,
            seq: r.seq.wrapping_add(1),
            req_opcode: r.opcode,
            body,
        };
        let nak = |e| reply(Body::Nak(e, 0));
        if r.opcode == op::ACK || r.opcode == op::NAK {
            // Replies of another server echoed to us: never answered (ArduPilot).
            return;
        }
        if r.size as usize > DATA_LEN {
            self.push(nak(err::INVALID_DATA_SIZE));
            return;
        }
        let session = self.find(link, from, r.session, now);
        if let Some(s) = session.and_then(|i| self.sessions[i].as_mut()) {
            s.last_active = now;
        }
        let p = match r.opcode {
            op::NONE => reply(Body::Ack),
            op::RESET_SESSIONS => {
                for s in &mut self.sessions {
                    if s.is_some_and(|s| s.link == link && s.peer == from) {
                        *s = None;
                    }
                }
                reply(Body::Ack)
            }
            op::TERMINATE_SESSION => {
                if let Some(i) = session {
                    self.sessions[i] = None;
                }
                reply(Body::Ack)
            }
            op::LIST_DIRECTORY => match name_of(r.size, r.data).map(resolve) {
                None => nak(err::INVALID_DATA_SIZE),
                Some(Path::Dir(dir)) => reply(Body::List { dir, offset: r.offset }),
                Some(_) => nak(err::FILE_NOT_FOUND),
            },
            op::OPEN_FILE_RO => match name_of(r.size, r.data).map(resolve) {
                None => nak(err::INVALID_DATA_SIZE),
                Some(Path::ParamPck(Some(opts))) => {
                    let c = Client { now, link, peer: from };
                    self.open(&c, &r, &opts, session.map(|i| i as u8))
                }
                Some(Path::ParamPck(None)) => reply(Body::Nak(err::FAIL_ERRNO, EINVAL)),
                Some(_) => nak(err::FILE_NOT_FOUND),
            },
            op::READ_FILE => match session.and_then(|i| self.sessions[i].as_mut()) {
                None => nak(err::INVALID_SESSION),
                Some(s) => {
                    let block = *s.block_for(r.size);
                    reply(Body::Read { opts: s.opts, block, offset: r.offset, size: r.size })
                }
            },
            op::BURST_READ_FILE => match session.and_then(|i| self.sessions[i].as_mut()) {
                None => nak(err::INVALID_SESSION),
                Some(s) => {
                    let size = if r.size == 0 { DATA_LEN as u8 } else { r.size };
                    s.block_for(size);
                    s.burst = Some(Burst {
                        offset: r.offset,
                        size,
                        seq: r.seq.wrapping_add(1),
                        left: BURST_PACKETS,
                        next_at: now,
                        done: false,
                    });
                    // The packets go out as the shell polls.
                    return;
                }
            },
            op::CALC_FILE_CRC32 => match name_of(r.size, r.data).map(resolve) {
                None => nak(err::INVALID_DATA_SIZE),
                Some(Path::ParamPck(Some(opts))) => {
                    reply(Body::AckU32(param_pck::file_crc32(params, opts, DATA_LEN as u32)))
                }
                Some(Path::ParamPck(None)) => reply(Body::Nak(err::FAIL_ERRNO, EINVAL)),
                Some(_) => nak(err::FILE_NOT_FOUND),
            },
            op::CREATE_FILE
            | op::WRITE_FILE
            | op::REMOVE_FILE
            | op::CREATE_DIRECTORY
            | op::REMOVE_DIRECTORY
            | op::OPEN_FILE_WO
            | op::TRUNCATE_FILE
            | op::RENAME => nak(err::FILE_PROTECTED),
            _ => nak(err::UNKNOWN_COMMAND),
        };
        self.push(p);
    }

    /// OpenFileRO of `param.pck` with `opts`; `session`: the sender's session slot, if open.
    fn open(
        &mut self,
        c: &Client,
        r: &Request<'_>,
        opts: &PckOptions,
        session: Option<u8>,
    ) -> Pending {
        let (now, link, from, opts) = (c.now, c.link, c.peer, *opts);
        let session = session.map(usize::from);
        let mut reply = Pending {
            link,
            to: from,
            session: r.session,
            seq: r.seq.wrapping_add(1),
            req_opcode: r.opcode,
            body: Body::AckU32(param_pck::len(opts, DATA_LEN as u32)),
        };
        if let Some(i) = session {
            let s = self.sessions[i].as_ref().expect("found above");
            if s.open_seq == r.seq && s.opts == opts {
                // The ACK was lost: the same answer again.
                return reply;
            }
            // One file per session (ArduPilot); `find` only returns sessions in use.
            reply.body = Body::Nak(err::FAIL, 0);
            return reply;
        }
        let free = self
            .sessions
            .iter()
            .position(|s| s.is_none_or(|s| now.since(s.last_active) >= SESSION_EXPIRE_US));
        let idle = || {
            (0..SESSIONS)
                .filter_map(|i| self.sessions[i].map(|s| (i, now.since(s.last_active))))
                .filter(|&(_, idle)| idle >= SESSION_REUSE_US)
                .max_by_key(|&(_, idle)| idle)
                .map(|(i, _)| i)
        };
        let Some(i) = free.or_else(idle) else {
            reply.body = Body::Nak(err::NO_SESSIONS_AVAILABLE, 0);
            return reply;
        };
        self.sessions[i] = Some(Session {
            link,
            peer: from,
            id: r.session,
            opts,
            block: 0,
            open_seq: r.seq,
            last_active: now,
            burst: None,
        });
        reply
    }

    /// Some reply or burst packet is due on any link at `now`.
    pub fn has_output(&self, now: Micros) -> bool {
        self.pending.iter().any(Option::is_some) || self.next_burst_at().is_some_and(|t| t <= now)
    }

    /// When the next burst packet falls due (for the shell's sleep).
    pub fn next_burst_at(&self) -> Option<Micros> {
        self.sessions.iter().flatten().filter_map(|s| s.burst.map(|b| b.next_at)).min()
    }

    /// The next FILE_TRANSFER_PROTOCOL message for `link`: queued replies first, then one due
    /// burst packet.
    pub fn poll(
        &mut self,
        now: Micros,
        link: LinkId,
        params: &Params,
    ) -> Option<FILE_TRANSFER_PROTOCOL_DATA> {
        if let Some(i) = self.pending.iter().position(|p| p.is_some_and(|p| p.link == link)) {
            let p = self.pending[i].take()?;
            // Keep the order of the rest.
            self.pending[i..].rotate_left(1);
            return Some(render(&p, params));
        }
        let bw = self.bandwidth.get(link as usize).copied().unwrap_or(0);
        let s = self
            .sessions
            .iter_mut()
            .flatten()
            .find(|s| s.link == link && s.burst.is_some_and(|b| b.next_at <= now))?;
        let b = s.burst.as_mut()?;
        let mut m = message(s.peer, s.id, b.seq, op::BURST_READ_FILE);
        let n = param_pck::read(
            params,
            s.opts,
            s.block as u32,
            b.offset,
            &mut m.payload[HEADER_LEN..HEADER_LEN + b.size as usize],
        );
        if n == 0 {
            nak_into(&mut m, err::EOF, 0);
            b.done = true;
        } else {
            m.payload[3] = op::ACK;
            m.payload[4] = n as u8;
            b.left -= 1;
            m.payload[6] = (n < b.size as usize || b.left == 0) as u8;
        }
        m.payload[8..12].copy_from_slice(&b.offset.to_le_bytes());
        b.offset = b.offset.saturating_add(n as u32);
        b.seq = b.seq.wrapping_add(1);
        // One packet per three packet times of the line (ArduPilot's burst delay).
        if bw > 0 {
            let bytes = FRAME_OVERHEAD + n as u32;
            b.next_at = now.plus_us(3_000_000 * bytes as u64 / bw as u64);
        }
        s.last_active = now;
        if b.done || b.left == 0 {
            s.burst = None;
        }
        Some(m)
    }
}

impl Session {
    /// The padding block, set by the first read.
    fn block_for(&mut self, size: u8) -> &u8 {
        if self.block == 0 {
            self.block = if size == 0 { DATA_LEN as u8 } else { size };
        }
        &self.block
    }
}

/// A reply message with its header (opcode NAK until filled in).
fn message(to: Peer, session: u8, seq: u16, req_opcode: u8) -> FILE_TRANSFER_PROTOCOL_DATA {
    let mut m = FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: to.system_id,
        target_component: to.component_id,
        payload: [0; 251],
    };
    m.payload[..2].copy_from_slice(&seq.to_le_bytes());
    m.payload[2] = session;
    m.payload[3] = op::NAK;
    m.payload[5] = req_opcode;
    m
}

fn nak_into(m: &mut FILE_TRANSFER_PROTOCOL_DATA, code: u8, errno: u8) {
    m.payload[3] = op::NAK;
    m.payload[HEADER_LEN] = code;
    if code == err::FAIL_ERRNO {
        m.payload[HEADER_LEN + 1] = errno;
        m.payload[4] = 2;
    } else {
        m.payload[4] = 1;
    }
}

fn render(p: &Pending, params: &Params) -> FILE_TRANSFER_PROTOCOL_DATA {
    let mut m = message(p.to, p.session, p.seq, p.req_opcode);
    let data = HEADER_LEN;
    match p.body {
        Body::Ack => m.payload[3] = op::ACK,
        Body::AckU32(v) => {
            m.payload[3] = op::ACK;
            m.payload[4] = 4;
            m.payload[data..data + 4].copy_from_slice(&v.to_le_bytes());
        }
        Body::Nak(code, errno) => nak_into(&mut m, code, errno),
        Body::Read { opts, block, offset, size } => {
            let size = (size as usize).min(DATA_LEN);
            let out = &mut m.payload[data..data + size];
            let n = param_pck::read(params, opts, block as u32, offset, out);
            m.payload[8..12].copy_from_slice(&offset.to_le_bytes());
            if n == 0 {
                nak_into(&mut m, err::EOF, 0);
            } else {
                m.payload[3] = op::ACK;
                m.payload[4] = n as u8;
            }
        }
        Body::List { dir, offset } => {
            m.payload[8..12].copy_from_slice(&offset.to_le_bytes());
            let n = list(dir, offset, &mut m.payload[data..]);
            if n == 0 {
                nak_into(&mut m, err::EOF, 0);
            } else {
                m.payload[3] = op::ACK;
                m.payload[4] = n as u8;
            }
        }
    }
    m
}

/// Writes the entries of `dir` from entry `offset` on as ArduPilot lists them (`D<name>\0`,
/// `F<name>\t<size>\0`, as many as fit); returns the bytes written, 0 past the last entry.
fn list(dir: Dir, offset: u32, out: &mut [u8]) -> usize {
    let mut entry = [0u8; 32];
    let mut n = 0;
    let mut index = 0u32;
    let mut add = |bytes: &[u8], out: &mut [u8]| {
        let skip = index < offset;
        index += 1;
        // ArduPilot: an entry goes in while it and the bytes before it stay under 239.
        if skip || n + bytes.len() >= DATA_LEN {
            return;
        }
        out[n..n + bytes.len()].copy_from_slice(bytes);
        n += bytes.len() + 1; // the NUL after it (`out` is zeroed)
    };
    match dir {
        Dir::Root => add(b"D@PARAM", out),
        Dir::Param => {
            let name = b"Fparam.pck\t";
            entry[..name.len()].copy_from_slice(name);
            let size = param_pck::len(PckOptions::default(), DATA_LEN as u32);
            let (digits, at) = Decimal(size).digits();
            let d = &digits[at..];
            entry[name.len()..name.len() + d.len()].copy_from_slice(d);
            add(&entry[..name.len() + d.len()], out);
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const NAMES: [&[u8]; 6] = [
        b"@PARAM/param.pck",
        b"@PARAM/param.pck?withdefaults=1&start=5&count=3",
        b"/",
        b"@PARAM/",
        b"@SYS",
        b"@PARAM/param.pck?count=",
    ];

    fn request(
        opcode: u8,
        session: u8,
        size: u8,
        offset: u32,
        data: &[u8],
    ) -> FILE_TRANSFER_PROTOCOL_DATA {
        let mut payload = [0u8; 251];
        payload[2] = session;
        payload[3] = opcode;
        payload[4] = size;
        payload[8..12].copy_from_slice(&offset.to_le_bytes());
        let n = data.len().min(DATA_LEN);
        payload[HEADER_LEN..HEADER_LEN + n].copy_from_slice(&data[..n]);
        FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload,
        }
    }

    proptest! {
        /// Arbitrary requests (opcodes, sizes, offsets, sessions, names or random bytes) on
        /// two links, polled at arbitrary times: no panic, every reply well formed, memory
        /// bounded, and every burst ends.
        #[test]
        fn random_requests_get_well_formed_replies(
            reqs in proptest::collection::vec(
                (
                    prop_oneof![0u8..20, Just(op::ACK), Just(op::NAK), any::<u8>()],
                    0u8..4,
                    any::<u8>(),
                    prop_oneof![0u32..4000, any::<u32>()],
                    prop_oneof![
                        (0..NAMES.len()).prop_map(|i| NAMES[i].to_vec()),
                        proptest::collection::vec(any::<u8>(), 0..251),
                    ],
                    0u8..2,
                    0u64..5_000_000,
                    any::<bool>(),
                ),
                1..60,
            )
        ) {
            let params = Params::defaults();
            let mut s = FtpServer::new();
            s.set_link_bandwidth(1, 5760);
            let mut now = Micros(1_000_000);
            for (opcode, session, size, offset, data, link, dt, named) in reqs {
                let size = if named && !data.is_empty() { data.len().min(255) as u8 } else { size };
                now = now.plus_us(dt);
                let from = Peer { system_id: 255, component_id: 190 };
                s.handle(now, link, from, &request(opcode, session, size, offset, &data), &params);
                for _ in 0..3000 {
                    let Some(m) = s.poll(now, link, &params) else { break };
                    let p = &m.payload;
                    prop_assert!(p[3] == op::ACK || p[3] == op::NAK);
                    prop_assert!(p[4] as usize <= DATA_LEN);
                    if p[3] == op::NAK {
                        prop_assert!(p[4] == 1 || p[4] == 2);
                        prop_assert!(p[HEADER_LEN] != 0);
                    }
                    prop_assert_eq!((m.target_system, m.target_component), (255, 190));
                }
                prop_assert!(s.sessions.iter().flatten().count() <= SESSIONS);
            }
            // Every burst runs out: at most 2000 packets, paced ones by time.
            for _ in 0..5000 {
                now = now.plus_us(200_000);
                let a = s.poll(now, 0, &params).is_some();
                let b = s.poll(now, 1, &params).is_some();
                if !a && !b && s.next_burst_at().is_none() {
                    break;
                }
            }
            prop_assert!(s.next_burst_at().is_none());
        }
    }
}
