//! The autopilot's end of the plant link: one UDP socket, HIL frames out, decoded samples in.
//!
//! Contract with the plant process (lockstep): for every `HIL_ACTUATOR_CONTROLS` it receives,
//! the plant advances one step and answers with `HIL_SENSOR` (always), `HIL_GPS` (when a fix
//! is due), `HIL_STATE_QUATERNION` and optionally `HIL_RC_INPUTS_RAW`, all stamped with the
//! plant's `time_usec` after the step. That time is the autopilot's clock. A `HIL_SENSOR`
//! marks a completed step. The `pacflyer-plant` process sends a step's answer as one
//! datagram; the decoder takes any number of frames per datagram.

use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use crate::hil::{HilDecoder, HilEncoder, PlantMsg};
use pacflyer_autopilot::actuators::ActuatorCommands;
use pacflyer_plant::server::link::{wait_ended_empty, BusyPoll};

/// A blocking socket, not the runtime's: the control loop waits for the plant's answer in
/// `recvfrom` itself, which costs two system calls per step (send, receive) where the
/// runtime's readiness loop costs four (send, a receive that would block, `epoll_wait`,
/// receive) and a pass through the task scheduler.
pub struct PlantLink {
    sock: UdpSocket,
    /// Where the plant listens.
    pub peer: SocketAddr,
    decoder: HilDecoder,
    encoder: HilEncoder,
    buf: Vec<u8>,
    tx: Vec<u8>,
    /// The read timeout set on the socket (set again only when it changes: a system call).
    timeout: Option<Duration>,
    /// Whether and how long a wait polls before it blocks.
    pub busy_poll: BusyPoll,
    /// The last wait ended in an ICMP port-unreachable: the plant is not (or no longer)
    /// listening, so the last message was lost.
    pub refused: bool,
}

impl PlantLink {
    /// Bound to `local` and connected to the plant's `peer`: the kernel then drops datagrams
    /// from anyone else and reports a send nobody received (see [`PlantLink::refused`]).
    pub fn bind(local: SocketAddr, peer: SocketAddr, sysid: u8, compid: u8) -> io::Result<Self> {
        let sock = UdpSocket::bind(local)?;
        sock.connect(peer)?;
        Ok(Self {
            sock,
            peer,
            decoder: HilDecoder::default(),
            encoder: HilEncoder::new(sysid, compid),
            buf: vec![0u8; 65_536],
            tx: Vec::with_capacity(128),
            timeout: None,
            busy_poll: BusyPoll::default(),
            refused: false,
        })
    }

    /// Poll for up to `spin` before the blocking waits (zero: never; see [`BusyPoll`]).
    pub fn set_busy_poll(&mut self, spin: Duration) {
        self.busy_poll = BusyPoll::new(spin);
    }

    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.sock.local_addr()
    }

    /// Send the actuator answer for core time `time_us`.
    pub fn send_actuators(
        &mut self,
        time_us: u64,
        cmds: &ActuatorCommands,
        armed: bool,
        lockstep: bool,
    ) -> io::Result<()> {
        self.encoder.actuators(time_us, cmds, armed, lockstep, &mut self.tx);
        match self.sock.send(&self.tx) {
            Ok(_) => Ok(()),
            // The plant is not listening (yet, or any more): the caller's timeout decides.
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(e),
        }
    }

    /// Wait up to `timeout` (at least 1 ms) for one datagram from the plant and decode it
    /// into `out`: true if one came, false if none did in time.
    pub fn recv_timeout(
        &mut self,
        timeout: Duration,
        out: &mut Vec<(u64, PlantMsg)>,
    ) -> io::Result<bool> {
        // A zero timeout would mean "for ever" to the OS.
        let timeout = timeout.max(Duration::from_millis(1));
        if self.timeout != Some(timeout) {
            self.sock.set_read_timeout(Some(timeout))?;
            self.timeout = Some(timeout);
        }
        self.refused = false;
        self.busy_poll.before_wait(&self.sock);
        match self.sock.recv(&mut self.buf) {
            Ok(n) => {
                self.decoder.decode(&self.buf[..n], out);
                Ok(true)
            }
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => {
                self.refused = true;
                Ok(false)
            }
            Err(e) if wait_ended_empty(&e) => Ok(false),
            Err(e) => Err(e),
        }
    }

    /// Frames from the plant that could not be used.
    pub fn rejected(&self) -> u64 {
        self.decoder.rejected
    }
}

/// A free UDP port on 127.0.0.1 for the plant to bind (tiny race with other processes, but
/// the plant fails loudly if it is taken, and the SITL reports that).
pub fn free_udp_port() -> std::io::Result<u16> {
    let s = std::net::UdpSocket::bind("127.0.0.1:0")?;
    Ok(s.local_addr()?.port())
}
