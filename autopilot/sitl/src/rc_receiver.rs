//! The simulated RC receiver, as ArduPilot's SITL has one (`AP_RCProtocol_UDP`): a radio that
//! is always on, its channels at their trims (sticks centred, throttle at its minimum,
//! channels 5 and 8 high) until a source moves them, delivering a frame to the core at 50 Hz
//! of simulated time. On the board the same core input is the PPM decoder's frame
//! (`firmware/src/rc_in.rs`); the ground station's RC_CHANNELS_OVERRIDE / MANUAL_CONTROL are
//! merged over it per channel in the core (`autopilot/src/flight/rc.rs`), on the board too.
//!
//! Source: UDP datagrams of 8 or 16 little-endian u16 pulse widths in microseconds (ArduPilot
//! SITL's RC input, default 127.0.0.1:5501; the board simulator `pacflyer-boardsim` takes the
//! same datagrams). A pulse width of 0 leaves that channel as it is; values stay until the
//! next datagram changes them (the transmitter holds its sticks). `--no-rc`: no receiver, no
//! frames, RC loss from boot (ArduPilot's SIM_RC_FAIL 1).

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, TrySendError};
use std::sync::Arc;
use std::time::Duration;

use pacflyer_autopilot::sensors::RcInput;

/// ArduPilot SITL's idle channels (`AP_RCProtocol_UDP::set_default_pwm_input_values`); the
/// channels above 8, which it leaves unset, at their centre (assumed).
pub const IDLE_US: [u16; 16] = [
    1500, 1500, 1000, 1500, 1800, 1000, 1000, 1800, 1500, 1500, 1500, 1500, 1500, 1500, 1500, 1500,
];
/// Frame interval: ArduPilot SITL simulates RC input at 50 Hz.
pub const FRAME_INTERVAL_US: u64 = 20_000;

/// The pulse widths of one datagram: 8 or 16 little-endian u16; `None` for any other length.
pub fn parse_datagram(d: &[u8]) -> Option<([u16; 16], u8)> {
    if d.len() != 16 && d.len() != 32 {
        return None;
    }
    let mut ch = [0u16; 16];
    for (c, b) in ch.iter_mut().zip(d.chunks_exact(2)) {
        *c = u16::from_le_bytes([b[0], b[1]]);
    }
    Some((ch, (d.len() / 2) as u8))
}

pub struct SimReceiver {
    input: Option<Input>,
    channels_us: [u16; 16],
    count: u8,
    next_frame_us: u64,
    pub packets: u64,
    pub bad_packets: u64,
}

/// Longest datagram kept whole (a longer one is cut to this and then counted as bad).
const MAX_DATAGRAM: usize = 64;
/// Datagrams the reader thread holds for the control loop; more are dropped, as the socket's
/// buffer would drop them. Assumed: a source sends one datagram per frame or fewer.
const QUEUE: usize = 64;
/// How often the reader thread looks whether its receiver is gone.
const READER_POLL: Duration = Duration::from_millis(100);

/// The UDP input, read by a thread of its own: the control loop then takes the datagrams
/// from a queue in memory, with no system call (a socket read that finds nothing costs about
/// as much as the control loop's fast task, and at `--speedup max` it ran every other step).
struct Input {
    addr: Option<SocketAddr>,
    rx: Receiver<([u8; MAX_DATAGRAM], usize)>,
    stop: Arc<AtomicBool>,
}

impl Input {
    fn start(sock: UdpSocket) -> std::io::Result<Self> {
        let addr = sock.local_addr().ok();
        sock.set_nonblocking(false)?;
        sock.set_read_timeout(Some(READER_POLL))?;
        let (tx, rx) = sync_channel(QUEUE);
        let stop = Arc::new(AtomicBool::new(false));
        let stopped = stop.clone();
        std::thread::Builder::new().name("rc-receiver".into()).spawn(move || {
            let mut buf = [0u8; MAX_DATAGRAM];
            while !stopped.load(Ordering::Relaxed) {
                if let Ok((n, _)) = sock.recv_from(&mut buf) {
                    if let Err(TrySendError::Disconnected(_)) = tx.try_send((buf, n)) {
                        return;
                    }
                }
            }
        })?;
        Ok(Self { addr, rx, stop })
    }
}

impl Drop for Input {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

impl SimReceiver {
    /// A receiver at its idle channels, taking datagrams on `addr`. A port that cannot be
    /// bound (another SITL has it) is logged; the receiver then stays at its idle channels.
    pub fn bind(addr: SocketAddr) -> Self {
        let sock = UdpSocket::bind(addr);
        let sock = match sock {
            Ok(s) => {
                tracing::info!(%addr, "RC receiver: UDP input (8 or 16 x u16 us)");
                Some(s)
            }
            Err(e) => {
                tracing::warn!(%addr, "RC receiver: cannot bind the UDP input ({e}); channels stay at their idle values");
                None
            }
        };
        Self::with_socket(sock)
    }

    /// A receiver reading `sock` (blocking or not: its reader thread sets what it needs).
    pub fn with_socket(sock: Option<UdpSocket>) -> Self {
        let input = sock.and_then(|s| match Input::start(s) {
            Ok(i) => Some(i),
            Err(e) => {
                tracing::warn!("RC receiver: cannot start its reader ({e}); channels stay at their idle values");
                None
            }
        });
        Self { input, channels_us: IDLE_US, count: 8, next_frame_us: 0, packets: 0, bad_packets: 0 }
    }

    pub fn local_addr(&self) -> Option<SocketAddr> {
        self.input.as_ref().and_then(|i| i.addr)
    }

    /// Apply one datagram: each non-zero pulse width replaces its channel.
    pub fn apply(&mut self, d: &[u8]) {
        let Some((ch, n)) = parse_datagram(d) else {
            self.bad_packets += 1;
            if self.bad_packets == 1 {
                tracing::warn!(bytes = d.len(), "RC receiver: datagram not 8 or 16 x u16, ignored");
            }
            return;
        };
        self.packets += 1;
        for (slot, &v) in self.channels_us.iter_mut().zip(&ch[..n as usize]) {
            if v != 0 {
                *slot = v;
            }
        }
        self.count = n;
    }

    /// The frame due at `now_us`, if one is (50 Hz), with the datagrams that arrived before
    /// it. The queue is read only when a frame is due: the channels reach the core only in
    /// frames.
    pub fn poll(&mut self, now_us: u64) -> Option<RcInput> {
        if now_us < self.next_frame_us {
            return None;
        }
        while let Some(Ok((buf, n))) = self.input.as_ref().map(|i| i.rx.try_recv()) {
            self.apply(&buf[..n]);
        }
        self.next_frame_us = now_us + FRAME_INTERVAL_US;
        Some(RcInput { channels_us: self.channels_us, count: self.count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn datagram(ch: &[u16]) -> Vec<u8> {
        ch.iter().flat_map(|c| c.to_le_bytes()).collect()
    }

    #[test]
    fn idle_frames_at_50_hz_then_the_sources_values_which_stay() {
        let mut r = SimReceiver::with_socket(None);
        let f = r.poll(0).unwrap();
        assert_eq!(f.count, 8);
        assert_eq!(&f.channels_us[..8], &[1500, 1500, 1000, 1500, 1800, 1000, 1000, 1800]);
        assert!(r.poll(10_000).is_none());
        assert!(r.poll(20_000).is_some());
        // 0 leaves a channel as it is.
        r.apply(&datagram(&[1600, 0, 1800, 0, 0, 0, 0, 1200]));
        let f = r.poll(40_000).unwrap();
        assert_eq!(&f.channels_us[..8], &[1600, 1500, 1800, 1500, 1800, 1000, 1000, 1200]);
        // 16 channels; then a malformed datagram changes nothing.
        let mut sixteen = [1500u16; 16];
        sixteen[15] = 1900;
        r.apply(&datagram(&sixteen));
        r.apply(&[1, 2, 3]);
        let f = r.poll(60_000).unwrap();
        assert_eq!((f.count, f.channels_us[15], f.channels_us[2]), (16, 1900, 1500));
        assert_eq!((r.packets, r.bad_packets), (2, 1));
        // No datagram for a long time: the values stay (the transmitter holds its sticks).
        assert_eq!(r.poll(60_000_000).unwrap().channels_us[15], 1900);
    }

    #[test]
    fn datagrams_arrive_over_udp() {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut r = SimReceiver::with_socket(Some(sock));
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        tx.send_to(
            &datagram(&[1500, 1500, 1700, 1500, 1800, 1000, 1000, 1800]),
            r.local_addr().unwrap(),
        )
        .unwrap();
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(2);
        let mut now_us = 0;
        let mut frame = None;
        while r.packets == 0 && std::time::Instant::now() < deadline {
            frame = r.poll(now_us);
            now_us += FRAME_INTERVAL_US;
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        assert_eq!(frame.unwrap().channels_us[2], 1700, "the frame carries the new datagram");
        // Between frames nothing is delivered.
        assert!(r.poll(now_us - FRAME_INTERVAL_US + 1).is_none());
    }
}
