//! The UDP end of the plant: MAVLink frames in datagrams, one peer, counters.
//!
//! The peer is whoever last sent a valid `HIL_ACTUATOR_CONTROLS` (the pattern of ArduPilot's
//! JSON physics back-end): garbage or other messages from a new address do not steal the link.

use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use mavlink::dialects::common::{MavMessage, HIL_ACTUATOR_CONTROLS_DATA};
use mavlink::{MavHeader, MavlinkVersion, Message, MessageData};

/// The plant's MAVLink system id: the same vehicle as the autopilot it simulates.
pub const PLANT_SYSTEM_ID: u8 = 1;
/// The plant's component id: `MAV_COMP_ID_IMU` (200), a sensor source, not component 1, so an
/// autopilot that ignores its own id as loop-back still hears the plant.
pub const PLANT_COMPONENT_ID: u8 = 200;

/// Largest UDP payload; a bigger datagram cannot exist.
const MAX_DATAGRAM: usize = 65_536;

/// Counters of everything that came in or failed to go out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkStats {
    pub datagrams: u64,
    /// Valid `HIL_ACTUATOR_CONTROLS` messages.
    pub actuator_msgs: u64,
    /// Valid MAVLink messages of any other type (ignored).
    pub ignored_msgs: u64,
    /// Datagrams that held no valid frame at all (random bytes, truncated, bad CRC, unknown id).
    pub bad_datagrams: u64,
    /// Frames with a good CRC whose payload did not decode.
    pub parse_errors: u64,
    pub send_errors: u64,
    /// Times the peer moved to a new address.
    pub peer_changes: u64,
}

/// What one datagram held.
#[derive(Debug, Default)]
pub struct Decoded {
    pub messages: Vec<(MavHeader, MavMessage)>,
    pub parse_errors: u32,
}

/// Decode every MAVLink 1 or 2 frame in `bytes`; bytes that are not a CRC-valid frame of the
/// common dialect are skipped (the decoder re-synchronises on the next start byte). The
/// checksum is computed here, not by `mavlink::MavlinkReader` (see [`append_frame`]).
pub fn decode_datagram(bytes: &[u8]) -> Decoded {
    let mut out = Decoded::default();
    let mut at = 0;
    while at < bytes.len() {
        let rest = &bytes[at..];
        let (version, header_len) = match rest[0] {
            0xFD => (MavlinkVersion::V2, 10),
            0xFE => (MavlinkVersion::V1, 6),
            _ => {
                at += 1;
                continue;
            }
        };
        let Some(&len) = rest.get(1) else { break };
        let len = len as usize;
        let signed = version == MavlinkVersion::V2 && rest.get(2).is_some_and(|f| f & 0x01 != 0);
        let frame_len = header_len + len + 2 + if signed { 13 } else { 0 };
        if rest.len() < frame_len {
            // Truncated, or a stray start byte: look for a frame after it.
            at += 1;
            continue;
        }
        let (seq, sys, comp, id) = if version == MavlinkVersion::V2 {
            (rest[4], rest[5], rest[6], u32::from_le_bytes([rest[7], rest[8], rest[9], 0]))
        } else {
            (rest[2], rest[3], rest[4], rest[5] as u32)
        };
        let crc_end = header_len + len;
        let want = u16::from_le_bytes([rest[crc_end], rest[crc_end + 1]]);
        if x25_crc(&rest[1..crc_end], MavMessage::extra_crc(id)) != want {
            at += 1;
            continue;
        }
        match MavMessage::parse(version, id, &rest[header_len..crc_end]) {
            Ok(m) => {
                let h = MavHeader { system_id: sys.into(), component_id: comp, sequence: seq };
                out.messages.push((h, m));
            }
            Err(_) => out.parse_errors += 1,
        }
        at += frame_len;
    }
    out
}

/// Whether a timed `recv` error only means that nothing came: the timeout expired (reported as
/// `WouldBlock` or `TimedOut` depending on the platform) or a signal interrupted the wait.
pub fn wait_ended_empty(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}

/// Poll `sock` without sleeping until a datagram (or an error, such as a port-unreachable
/// from an earlier send) waits in it, for at most `spin`: true if one does, and the next
/// receive then returns at once. A process that sleeps in `recv` costs its peer's `send` a
/// wake-up (on a VM an inter-processor interrupt, the largest part of a lockstep step's
/// system time, perf) and itself a switch back in; one that polls costs neither, but keeps
/// a CPU busy meanwhile, so this pays only where the two ends run on different CPUs.
pub fn poll_readable(sock: &UdpSocket, spin: Duration) -> bool {
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        let start = std::time::Instant::now();
        let mut byte = 0u8;
        loop {
            // SAFETY: a one-byte buffer that outlives the call; the fd is `sock`'s, open.
            let n = unsafe {
                libc::recv(
                    sock.as_raw_fd(),
                    (&mut byte as *mut u8).cast(),
                    1,
                    libc::MSG_DONTWAIT | libc::MSG_PEEK,
                )
            };
            if n >= 0 || io::Error::last_os_error().kind() != io::ErrorKind::WouldBlock {
                return true;
            }
            if start.elapsed() >= spin {
                return false;
            }
            std::hint::spin_loop();
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (sock, spin);
        false
    }
}

/// Longest run of waits [`BusyPoll`] skips after polls that found nothing in time (at the
/// fastest some 30 ms of steps between two tries). Assumed.
const BUSY_POLL_MAX_BACKOFF: u32 = 1024;

/// When to [`poll_readable`] before a blocking wait: always while polls find the peer's
/// datagram within `spin`; after one that does not (the peer was slow, or one of the two
/// processes lost its CPU to other work: on a loaded machine polling only burns the CPU that
/// the peer needs, and a process that sleeps is scheduled sooner), not for the next 1, 2, 4,
/// ... waits, up to [`BUSY_POLL_MAX_BACKOFF`], then it tries again.
#[derive(Clone, Debug, Default)]
pub struct BusyPoll {
    spin: Duration,
    skip: u32,
    backoff: u32,
    /// Polls that found a datagram in time, and those that did not.
    pub hits: u64,
    pub misses: u64,
}

impl BusyPoll {
    /// Polls of up to `spin` (zero: never poll).
    pub fn new(spin: Duration) -> Self {
        Self { spin, ..Self::default() }
    }

    pub fn spin(&self) -> Duration {
        self.spin
    }

    /// Before a blocking wait on `sock`: poll it, if polling pays at the moment.
    pub fn before_wait(&mut self, sock: &UdpSocket) {
        if self.spin.is_zero() {
            return;
        }
        if self.skip > 0 {
            self.skip -= 1;
            return;
        }
        let start = std::time::Instant::now();
        // Ready, but after more than the spin: this process was descheduled while polling.
        if poll_readable(sock, self.spin) && start.elapsed() <= self.spin {
            self.hits += 1;
            self.backoff = 0;
        } else {
            self.misses += 1;
            self.backoff = (self.backoff * 2).clamp(1, BUSY_POLL_MAX_BACKOFF);
            self.skip = self.backoff;
        }
    }
}

/// Serialize `msg` as one MAVLink 2 frame into `buf` (cleared first).
pub fn encode_frame(buf: &mut Vec<u8>, header: MavHeader, msg: &MavMessage) {
    buf.clear();
    append_frame(buf, header, msg);
}

/// Append `msg` as one MAVLink 2 frame to `buf`: the bytes `mavlink::write_v2_msg` writes
/// (payload with its trailing zeros cut, no signature), with the checksum computed here:
/// the crate's goes through crc_any's general-purpose digest, which was about 5 % of the
/// plant process's time in a lockstep flight (perf, `--speedup max`).
pub fn append_frame(buf: &mut Vec<u8>, header: MavHeader, msg: &MavMessage) {
    let id = msg.message_id();
    append_with(buf, header, id, MavMessage::extra_crc(id), |p| msg.ser(MavlinkVersion::V2, p));
}

/// [`append_frame`] for one message type, without the dialect's enum: what the plant's step
/// sends (the enum's `ser` and `extra_crc` are a `match` over some 200 messages each).
pub fn append_data<T: MessageData>(buf: &mut Vec<u8>, header: MavHeader, data: &T) {
    append_with(buf, header, T::ID, T::EXTRA_CRC, |p| data.ser(MavlinkVersion::V2, p));
}

/// Header, the payload `ser` writes into the buffer's tail, checksum.
fn append_with(
    buf: &mut Vec<u8>,
    header: MavHeader,
    id: u32,
    extra: u8,
    ser: impl FnOnce(&mut [u8]) -> usize,
) {
    let start = buf.len();
    buf.extend_from_slice(&[
        0xFD,
        0, // payload length, below
        0, // incompat flags
        0, // compat flags
        header.sequence,
        header.system_id as u8,
        header.component_id,
        id as u8,
        (id >> 8) as u8,
        (id >> 16) as u8,
    ]);
    // Serialized in place (the generated `ser` writes every byte it counts).
    let body = start + 10;
    buf.resize(body + 255, 0);
    let len = ser(&mut buf[body..]);
    buf.truncate(body + len);
    buf[start + 1] = len as u8;
    let crc = x25_crc(&buf[start + 1..], extra);
    buf.extend_from_slice(&crc.to_le_bytes());
}

/// CRC-16/MCRF4XX of every byte value, for [`x25_crc`]'s byte-at-a-time loop.
const CRC_TABLE: [u16; 256] = {
    let mut t = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut crc = i as u16;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0x8408 } else { crc >> 1 };
            bit += 1;
        }
        t[i] = crc;
        i += 1;
    }
    t
};

/// MAVLink's checksum (CRC-16/MCRF4XX, the reference `crc_accumulate`) over `data` and then
/// the message's CRC extra byte; by table, a third of the bitwise loop's time over the
/// 200-odd bytes of a step's answer.
pub fn x25_crc(data: &[u8], extra: u8) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in data.iter().chain(core::iter::once(&extra)) {
        crc = (crc >> 8) ^ CRC_TABLE[((crc ^ b as u16) & 0xFF) as usize];
    }
    crc
}

/// The one frame of a datagram that is exactly one unsigned MAVLink 2 `T` frame with a good
/// checksum, decoded; `None` for anything else (which then goes through [`decode_datagram`]).
/// Returns the header's sequence, system and component ids beside the message.
pub fn decode_single<T: MessageData>(bytes: &[u8]) -> Option<(MavHeader, T)> {
    let (&len, head) = (bytes.get(1)?, bytes.get(..10)?);
    let crc_end = 10 + len as usize;
    if head[0] != 0xFD
        || head[2] != 0
        || bytes.len() != crc_end + 2
        || u32::from_le_bytes([head[7], head[8], head[9], 0]) != T::ID
        || x25_crc(&bytes[1..crc_end], T::EXTRA_CRC)
            != u16::from_le_bytes([bytes[crc_end], bytes[crc_end + 1]])
    {
        return None;
    }
    let msg = T::deser(MavlinkVersion::V2, &bytes[10..crc_end]).ok()?;
    Some((MavHeader { system_id: head[5].into(), component_id: head[6], sequence: head[4] }, msg))
}

/// The bound socket, the current peer and the counters.
pub struct Link {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    sequence: u8,
    timeout: Option<Duration>,
    /// Whether and how long [`Link::recv`] polls before it blocks.
    pub busy_poll: BusyPoll,
    rx: Vec<u8>,
    tx: Vec<u8>,
    pub stats: LinkStats,
}

impl Link {
    pub fn bind(addr: SocketAddr) -> io::Result<Link> {
        let socket = UdpSocket::bind(addr)?;
        Ok(Link {
            socket,
            peer: None,
            sequence: 0,
            timeout: None,
            busy_poll: BusyPoll::default(),
            rx: vec![0; MAX_DATAGRAM],
            tx: Vec::with_capacity(512),
            stats: LinkStats::default(),
        })
    }

    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Poll for up to `spin` before the blocking waits of [`Link::recv`] (zero: never; see
    /// [`BusyPoll`]).
    pub fn set_busy_poll(&mut self, spin: Duration) {
        self.busy_poll = BusyPoll::new(spin);
    }

    /// The address replies go to, once anyone has sent actuator commands.
    pub fn peer(&self) -> Option<SocketAddr> {
        self.peer
    }

    /// Wait up to `timeout` for one datagram and append its `HIL_ACTUATOR_CONTROLS` to `out`.
    /// Returns false on timeout (or a signal interrupting the wait).
    pub fn recv(
        &mut self,
        timeout: Duration,
        out: &mut Vec<HIL_ACTUATOR_CONTROLS_DATA>,
    ) -> io::Result<bool> {
        if self.peer.is_some() {
            self.busy_poll.before_wait(&self.socket);
        }
        // A zero timeout means "block for ever" to the OS; keep a small floor.
        let timeout = timeout.max(Duration::from_micros(100));
        if self.timeout != Some(timeout) {
            self.socket.set_read_timeout(Some(timeout))?;
            self.timeout = Some(timeout);
        }
        let (n, from) = match self.socket.recv_from(&mut self.rx) {
            Ok(r) => r,
            Err(e) if wait_ended_empty(&e) => return Ok(false),
            // An ICMP port-unreachable from an earlier send to a peer that went away shows up
            // here on Linux; it is not a reason to stop.
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => return Ok(false),
            Err(e) => return Err(e),
        };
        self.stats.datagrams += 1;
        // What the autopilot sends every step: one actuator frame, decoded without the generic
        // path's frame search and allocation.
        if let Some((_, data)) = decode_single::<HIL_ACTUATOR_CONTROLS_DATA>(&self.rx[..n]) {
            self.stats.actuator_msgs += 1;
            out.push(data);
            self.follow(from);
            return Ok(true);
        }
        let decoded = decode_datagram(&self.rx[..n]);
        self.stats.parse_errors += u64::from(decoded.parse_errors);
        if decoded.messages.is_empty() {
            self.stats.bad_datagrams += 1;
            tracing::debug!(%from, bytes = n, "datagram without a valid MAVLink frame");
        }
        let before = out.len();
        for (_, msg) in decoded.messages {
            match msg {
                MavMessage::HIL_ACTUATOR_CONTROLS(data) => {
                    self.stats.actuator_msgs += 1;
                    out.push(data);
                }
                other => {
                    self.stats.ignored_msgs += 1;
                    tracing::trace!(%from, id = other.message_id(), "ignored message");
                }
            }
        }
        if out.len() > before {
            self.follow(from);
        }
        Ok(true)
    }

    /// A valid actuator message came from `from`: replies go there from now on.
    fn follow(&mut self, from: SocketAddr) {
        if self.peer == Some(from) {
            return;
        }
        match self.peer {
            None => tracing::info!(peer = %from, "autopilot connected"),
            Some(old) => {
                self.stats.peer_changes += 1;
                tracing::info!(old = %old, new = %from, "autopilot moved to a new address; following it");
            }
        }
        self.peer = Some(from);
    }

    /// Append `msg` as one frame to the datagram [`Link::flush`] sends (nothing is queued
    /// before there is a peer).
    pub fn queue(&mut self, msg: &MavMessage) {
        if let Some(header) = self.next_header() {
            append_frame(&mut self.tx, header, msg);
        }
    }

    /// [`Link::queue`] for one message type (the step's answer: no dialect-wide `match`).
    pub fn queue_data<T: MessageData>(&mut self, data: &T) {
        if let Some(header) = self.next_header() {
            append_data(&mut self.tx, header, data);
        }
    }

    /// The next frame's header; `None` while there is no peer.
    fn next_header(&mut self) -> Option<MavHeader> {
        self.peer?;
        let header = MavHeader {
            system_id: PLANT_SYSTEM_ID.into(),
            component_id: PLANT_COMPONENT_ID,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        Some(header)
    }

    /// Send the queued frames to the peer as one datagram: one system call and one wake-up
    /// of the autopilot per step instead of one per message.
    pub fn flush(&mut self) {
        let Some(peer) = self.peer else { return };
        if self.tx.is_empty() {
            return;
        }
        if let Err(e) = self.socket.send_to(&self.tx, peer) {
            self.stats.send_errors += 1;
            tracing::debug!(%peer, error = %e, "send failed");
        }
        self.tx.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::HEARTBEAT_DATA;

    fn frame(msg: &MavMessage) -> Vec<u8> {
        let mut v = Vec::new();
        let h = MavHeader { system_id: 1, component_id: 1, sequence: 7 };
        encode_frame(&mut v, h, msg);
        v
    }

    fn controls(x: f32) -> MavMessage {
        let mut d = HIL_ACTUATOR_CONTROLS_DATA::default();
        d.controls[0] = x;
        MavMessage::HIL_ACTUATOR_CONTROLS(d)
    }

    #[test]
    fn frames_are_the_mavlink_crates_bytes() {
        let sensor = mavlink::dialects::common::HIL_SENSOR_DATA {
            time_usec: 123_456_789,
            zacc: -9.81,
            abs_pressure: 1013.25,
            ..Default::default()
        };
        let msgs = [
            controls(0.25),
            controls(0.0), // all-zero payload tail: MAVLink 2 cuts it
            MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
            MavMessage::HIL_SENSOR(sensor),
        ];
        for (i, m) in msgs.iter().enumerate() {
            let h = MavHeader { system_id: 1, component_id: 200, sequence: 250 + i as u8 };
            let mut want = Vec::new();
            mavlink::write_v2_msg(&mut want, h, m).unwrap();
            let mut got = vec![0xAA];
            append_frame(&mut got, h, m);
            assert_eq!(&got[1..], &want[..], "message {}", m.message_id());
        }
    }

    #[test]
    fn typed_frames_are_the_enums_and_a_lone_one_decodes_directly() {
        let d = HIL_ACTUATOR_CONTROLS_DATA { time_usec: 42, ..Default::default() };
        let h = MavHeader { system_id: 1, component_id: 1, sequence: 9 };
        let (mut typed, mut general) = (Vec::new(), Vec::new());
        append_data(&mut typed, h, &d);
        append_frame(&mut general, h, &MavMessage::HIL_ACTUATOR_CONTROLS(d.clone()));
        assert_eq!(typed, general);
        let (got_h, got) = decode_single::<HIL_ACTUATOR_CONTROLS_DATA>(&typed).unwrap();
        assert_eq!((got_h, got), (h, d));
        // Two frames, a cut frame, a bad checksum or another type: the general decoder's.
        let mut two = typed.clone();
        two.extend_from_slice(&typed);
        assert!(decode_single::<HIL_ACTUATOR_CONTROLS_DATA>(&two).is_none());
        assert!(decode_single::<HIL_ACTUATOR_CONTROLS_DATA>(&typed[..typed.len() - 1]).is_none());
        let mut bad = typed.clone();
        bad[12] ^= 1;
        assert!(decode_single::<HIL_ACTUATOR_CONTROLS_DATA>(&bad).is_none());
        let hb = frame(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        assert!(decode_single::<HIL_ACTUATOR_CONTROLS_DATA>(&hb).is_none());
    }

    #[test]
    fn busy_poll_finds_a_waiting_datagram_and_backs_off_after_a_miss() {
        let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        let spin = Duration::from_millis(2);
        assert!(!poll_readable(&rx, spin), "nothing sent");
        tx.send_to(&[1, 2, 3], rx.local_addr().unwrap()).unwrap();
        let t = std::time::Instant::now();
        while !poll_readable(&rx, spin) {
            assert!(t.elapsed() < Duration::from_secs(2), "the datagram never showed");
        }
        // Peeked, not taken: the receive that follows gets it.
        let mut buf = [0u8; 8];
        assert_eq!(rx.recv(&mut buf).unwrap(), 3);
        let mut bp = BusyPoll::new(spin);
        bp.before_wait(&rx); // a miss: the next wait does not poll, then two do not
        assert_eq!((bp.hits, bp.misses, bp.skip), (0, 1, 1));
        bp.before_wait(&rx);
        assert_eq!(bp.misses, 1, "skipped");
        bp.before_wait(&rx);
        assert_eq!((bp.misses, bp.skip), (2, 2));
        tx.send_to(&[4], rx.local_addr().unwrap()).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        bp.before_wait(&rx);
        bp.before_wait(&rx);
        bp.before_wait(&rx);
        assert_eq!((bp.hits, bp.misses, bp.backoff), (1, 2, 0), "a hit ends the back-off");
        assert!(BusyPoll::default().spin().is_zero());
    }

    #[test]
    fn several_frames_and_junk_in_one_datagram() {
        let mut bytes = vec![0x55, 0xfd, 0x01];
        bytes.extend(frame(&controls(0.25)));
        bytes.extend([0xde, 0xad, 0xbe, 0xef]);
        bytes.extend(frame(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())));
        bytes.extend(frame(&controls(0.5)));
        let d = decode_datagram(&bytes);
        let ids: Vec<u32> = d.messages.iter().map(|(_, m)| m.message_id()).collect();
        assert_eq!(ids, vec![93, 0, 93]);
        assert_eq!(d.messages[0].0.sequence, 7);
        // The same through the mavlink crate's reader.
        let mut reader = mavlink::MavlinkReader::new(&bytes[..]);
        let mut theirs = Vec::new();
        while let Ok((h, m)) = reader.read_any_message::<MavMessage>() {
            theirs.push((h, m));
        }
        assert_eq!(d.messages, theirs);
    }

    #[test]
    fn truncated_and_corrupted_frames_yield_nothing() {
        let good = frame(&controls(0.25));
        assert_eq!(decode_datagram(&good).messages.len(), 1);
        assert!(decode_datagram(&good[..good.len() - 1]).messages.is_empty());
        let mut bad_crc = good.clone();
        let last = bad_crc.len() - 1;
        bad_crc[last] ^= 0x5a;
        assert!(decode_datagram(&bad_crc).messages.is_empty());
        let mut bad_payload = good.clone();
        bad_payload[12] ^= 0x01;
        assert!(decode_datagram(&bad_payload).messages.is_empty());
        assert!(decode_datagram(&[]).messages.is_empty());
    }

    #[test]
    fn peer_follows_the_newest_actuator_sender_only() {
        let mut link = Link::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        let addr = link.local_addr().unwrap();
        let a = UdpSocket::bind("127.0.0.1:0").unwrap();
        let b = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut got = Vec::new();
        let wait = Duration::from_secs(2);
        a.send_to(&frame(&controls(0.1)), addr).unwrap();
        assert!(link.recv(wait, &mut got).unwrap());
        assert_eq!(link.peer(), Some(a.local_addr().unwrap()));
        // Garbage and a heartbeat from b do not move the peer.
        b.send_to(&[1, 2, 3, 4, 5], addr).unwrap();
        assert!(link.recv(wait, &mut got).unwrap());
        b.send_to(&frame(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())), addr).unwrap();
        assert!(link.recv(wait, &mut got).unwrap());
        assert_eq!(link.peer(), Some(a.local_addr().unwrap()));
        b.send_to(&frame(&controls(0.2)), addr).unwrap();
        assert!(link.recv(wait, &mut got).unwrap());
        assert_eq!(link.peer(), Some(b.local_addr().unwrap()));
        assert_eq!(got.len(), 2);
        assert_eq!(got[1].controls[0], 0.2);
        let s = link.stats;
        assert_eq!((s.datagrams, s.actuator_msgs, s.ignored_msgs, s.bad_datagrams), (4, 2, 1, 1));
        assert_eq!(s.peer_changes, 1);
        // Nothing more: a timeout, not an error.
        assert!(!link.recv(Duration::from_millis(20), &mut got).unwrap());
    }
}
