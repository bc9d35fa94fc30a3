//! The autopilot's end of the plant link: one UDP socket, HIL frames out, decoded samples in.
//!
//! Contract with the plant process (lockstep): for every `HIL_ACTUATOR_CONTROLS` it receives,
//! the plant advances one step and answers with `HIL_SENSOR` (always), `HIL_GPS` (when a fix
//! is due), `HIL_STATE_QUATERNION` and optionally `HIL_RC_INPUTS_RAW`, all stamped with the
//! plant's `time_usec` after the step. That time is the autopilot's clock. A `HIL_SENSOR`
//! marks a completed step.

use std::net::SocketAddr;

use tokio::net::UdpSocket;

use crate::hil::{HilDecoder, HilEncoder, PlantMsg};
use pacflyer_autopilot::actuators::ActuatorCommands;

pub struct PlantLink {
    pub sock: UdpSocket,
    /// Where the plant listens.
    pub peer: SocketAddr,
    decoder: HilDecoder,
    encoder: HilEncoder,
    buf: Vec<u8>,
    /// Datagrams from other addresses than the plant (ignored).
    pub strangers: u64,
}

impl PlantLink {
    pub async fn bind(
        local: SocketAddr,
        peer: SocketAddr,
        sysid: u8,
        compid: u8,
    ) -> std::io::Result<Self> {
        Ok(Self {
            sock: UdpSocket::bind(local).await?,
            peer,
            decoder: HilDecoder::default(),
            encoder: HilEncoder::new(sysid, compid),
            buf: vec![0u8; 65_536],
            strangers: 0,
        })
    }

    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.sock.local_addr()
    }

    /// Send the actuator answer for core time `time_us`.
    pub async fn send_actuators(
        &mut self,
        time_us: u64,
        cmds: &ActuatorCommands,
        armed: bool,
        lockstep: bool,
    ) -> std::io::Result<()> {
        let frame = self.encoder.actuators(time_us, cmds, armed, lockstep);
        match self.sock.send_to(&frame, self.peer).await {
            Ok(_) => Ok(()),
            // The plant is not listening (yet, or any more): the caller's timeout decides.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(e),
        }
    }

    /// Wait for one datagram from the plant and decode it into `out`. Cancel-safe.
    pub async fn recv(&mut self, out: &mut Vec<(u64, PlantMsg)>) -> std::io::Result<()> {
        loop {
            match self.sock.recv_from(&mut self.buf).await {
                Ok((n, from)) => {
                    if from != self.peer {
                        self.strangers += 1;
                        continue;
                    }
                    self.decoder.decode(&self.buf[..n], out);
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
                Err(e) => return Err(e),
            }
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
