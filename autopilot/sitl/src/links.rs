//! Ground links: sockets that move bytes between ground software and the core's MAVLink
//! links. The shell never decodes these bytes (the core does); it only knows where they go.
//!
//! - UDP "client" outputs (ArduPilot's `udpclient`, PX4's 14540): send to a fixed address;
//!   once someone sends to us, reply to whoever spoke last (so a GCS on another port or host
//!   that talks first is answered).
//! - TCP server (ArduPilot SITL's SERIAL0 on 5760): several clients share one core link. Their
//!   bytes reach the core in whole frames (see [`crate::framing`]) so two clients' frames never
//!   interleave; everything the core sends on the link goes to every client.
//!
//! Sends never block the control loop: UDP sockets are non-blocking (a full buffer drops the
//! datagram), TCP clients have a bounded queue each, and a full queue drops frames (counted)
//! like a saturated radio would. The loop packs the frames of one step into datagrams of up
//! to [`MAX_PACKED_DATAGRAM`] bytes, whole frames each (MAVLink over UDP allows several frames
//! per datagram; pymavlink, MAVProxy and MAVSDK read them so in the end-to-end tests).

use std::net::SocketAddr;
use std::sync::Arc;

use tokio::io::unix::AsyncFd;
use tokio::io::{AsyncReadExt, AsyncWriteExt, Interest};
use tokio::net::TcpListener;
use tokio::sync::mpsc;

use crate::framing::{common_crc_extra, Chunk, FrameSplitter};

/// Where a link's bytes go.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LinkSpec {
    /// Send to this address, reply to the last sender.
    UdpOut(SocketAddr),
    /// Listen for TCP clients on this address.
    TcpServer(SocketAddr),
}

impl std::fmt::Display for LinkSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LinkSpec::UdpOut(a) => write!(f, "udp out {a}"),
            LinkSpec::TcpServer(a) => write!(f, "tcp server {a}"),
        }
    }
}

/// Events from the link tasks to the control loop.
#[derive(Debug)]
pub enum LinkEvent {
    /// Bytes for core link `link`: one UDP datagram, or whole frames / junk from one TCP client
    /// (never half a frame, so clients sharing the link cannot interleave inside a frame).
    Bytes {
        link: usize,
        bytes: Vec<u8>,
        from: SocketAddr,
    },
    TcpConnected {
        link: usize,
        client: u64,
        from: SocketAddr,
        tx: mpsc::Sender<Vec<u8>>,
    },
    TcpClosed {
        link: usize,
        client: u64,
    },
}

/// Largest datagram the loop packs a step's frames into: whole frames only, and under an
/// Ethernet MTU so a ground station on another host gets no IP fragments.
pub const MAX_PACKED_DATAGRAM: usize = 1400;

/// Frames queued per TCP client before frames are dropped (about 1 s of full telemetry).
const TCP_CLIENT_QUEUE: usize = 512;

/// A ground UDP socket: received by its task, sent on by the control loop. Registered with the
/// runtime for reading only: a socket registered for writing too (as `tokio::net::UdpSocket`
/// is) wakes the runtime's worker each time a sent datagram leaves its buffer, thousands of
/// times a second at `--speedup max`, on the CPU the plant needs.
pub type GroundUdp = AsyncFd<std::net::UdpSocket>;

/// The loop's handle on one link.
pub enum LinkOut {
    Udp { sock: Arc<GroundUdp>, dest: SocketAddr },
    Tcp { clients: Vec<(u64, mpsc::Sender<Vec<u8>>)> },
}

/// Counters per link, for the stats log.
#[derive(Clone, Copy, Debug, Default)]
pub struct LinkCounters {
    pub frames_out: u64,
    pub frames_dropped: u64,
    pub bytes_in: u64,
}

pub struct Link {
    pub spec: LinkSpec,
    pub out: LinkOut,
    pub counters: LinkCounters,
}

impl Link {
    /// Send one frame; never blocks.
    pub fn send(&mut self, frame: &[u8]) {
        self.send_frames(frame, 1);
    }

    /// Send `frames` whole frames in one datagram (UDP) or one write (TCP); never blocks.
    pub fn send_frames(&mut self, bytes: &[u8], frames: u64) {
        let ok = match &mut self.out {
            // Non-blocking: a full socket buffer drops the datagram.
            LinkOut::Udp { sock, dest } => sock.get_ref().send_to(bytes, *dest).is_ok(),
            LinkOut::Tcp { clients } => {
                let mut all = true;
                for (_, tx) in clients.iter() {
                    all &= tx.try_send(bytes.to_vec()).is_ok();
                }
                all
            }
        };
        if ok {
            self.counters.frames_out += frames;
        } else {
            self.counters.frames_dropped += frames;
        }
    }

    /// Apply a link event that concerns this link's plumbing; returns the bytes for the core.
    pub fn on_event(&mut self, ev: LinkEvent) -> Option<Vec<u8>> {
        match (ev, &mut self.out) {
            (LinkEvent::Bytes { bytes, from, .. }, out) => {
                if let LinkOut::Udp { dest, .. } = out {
                    if *dest != from {
                        tracing::info!(link = %self.spec, peer = %from, "ground station talks from here; replying to it");
                        *dest = from;
                    }
                }
                self.counters.bytes_in += bytes.len() as u64;
                Some(bytes)
            }
            (LinkEvent::TcpConnected { client, from, tx, .. }, LinkOut::Tcp { clients }) => {
                tracing::info!(link = %self.spec, peer = %from, "TCP client connected");
                clients.push((client, tx));
                None
            }
            (LinkEvent::TcpClosed { client, .. }, LinkOut::Tcp { clients }) => {
                tracing::info!(link = %self.spec, client, "TCP client disconnected");
                clients.retain(|(c, _)| *c != client);
                None
            }
            _ => None,
        }
    }
}

/// Bind every link and start its receive task; events arrive on the returned channel.
pub async fn open(specs: &[LinkSpec]) -> std::io::Result<(Vec<Link>, mpsc::Receiver<LinkEvent>)> {
    // Bounded: a flood on a link back-pressures that link's socket, not the loop's memory.
    let (tx, rx) = mpsc::channel(1024);
    let mut links = Vec::new();
    for (i, spec) in specs.iter().enumerate() {
        let out = match spec {
            LinkSpec::UdpOut(dest) => {
                let bind: SocketAddr =
                    if dest.is_ipv4() { "0.0.0.0:0" } else { "[::]:0" }.parse().unwrap();
                let std_sock = std::net::UdpSocket::bind(bind)?;
                std_sock.set_nonblocking(true)?;
                // SAFETY: the socket owns its descriptor, which stays open and the same
                // for as long as the AsyncFd owns the socket.
                let sock = unsafe { AsyncFd::register_with_interest(std_sock, Interest::READABLE) };
                let sock = Arc::new(sock?);
                tokio::spawn(udp_rx(i, sock.clone(), tx.clone()));
                LinkOut::Udp { sock, dest: *dest }
            }
            LinkSpec::TcpServer(addr) => {
                let listener = TcpListener::bind(addr)
                    .await
                    .map_err(|e| std::io::Error::new(e.kind(), format!("TCP {addr}: {e}")))?;
                tokio::spawn(tcp_accept(i, listener, tx.clone()));
                LinkOut::Tcp { clients: Vec::new() }
            }
        };
        links.push(Link { spec: spec.clone(), out, counters: LinkCounters::default() });
    }
    Ok((links, rx))
}

async fn udp_rx(link: usize, sock: Arc<GroundUdp>, tx: mpsc::Sender<LinkEvent>) {
    let mut buf = vec![0u8; 65_536];
    loop {
        let got = match sock.readable().await {
            Ok(mut ready) => match ready.try_io(|s| s.get_ref().recv_from(&mut buf)) {
                Ok(r) => r,
                // Not readable after all: wait again.
                Err(_would_block) => continue,
            },
            Err(e) => Err(e),
        };
        match got {
            Ok((n, from)) => {
                let ev = LinkEvent::Bytes { link, bytes: buf[..n].to_vec(), from };
                if tx.send(ev).await.is_err() {
                    return;
                }
            }
            // ICMP errors from an earlier send (nobody listening yet) are not fatal.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
            Err(e) => {
                tracing::warn!(link, error = %e, "UDP receive failed; link closed");
                return;
            }
        }
    }
}

async fn tcp_accept(link: usize, listener: TcpListener, tx: mpsc::Sender<LinkEvent>) {
    let mut next_client = 0u64;
    loop {
        let (stream, from) = match listener.accept().await {
            Ok(x) => x,
            Err(e) => {
                tracing::warn!(link, error = %e, "TCP accept failed");
                tokio::time::sleep(std::time::Duration::from_millis(100)).await;
                continue;
            }
        };
        let _ = stream.set_nodelay(true);
        let client = next_client;
        next_client += 1;
        let (mut rd, mut wr) = stream.into_split();
        let (out_tx, mut out_rx) = mpsc::channel::<Vec<u8>>(TCP_CLIENT_QUEUE);
        if tx.send(LinkEvent::TcpConnected { link, client, from, tx: out_tx }).await.is_err() {
            return;
        }
        tokio::spawn(async move {
            while let Some(frame) = out_rx.recv().await {
                if wr.write_all(&frame).await.is_err() {
                    break;
                }
            }
        });
        let tx = tx.clone();
        tokio::spawn(async move {
            let mut splitter = FrameSplitter::new(common_crc_extra);
            let mut buf = vec![0u8; 4096];
            loop {
                let n = match rd.read(&mut buf).await {
                    Ok(0) | Err(_) => break,
                    Ok(n) => n,
                };
                let mut chunks: Vec<u8> = Vec::new();
                splitter.push(&buf[..n], &mut |c| match c {
                    Chunk::Frame(b) | Chunk::Junk(b) => chunks.extend_from_slice(b),
                });
                if !chunks.is_empty()
                    && tx.send(LinkEvent::Bytes { link, bytes: chunks, from }).await.is_err()
                {
                    return;
                }
            }
            let _ = tx.send(LinkEvent::TcpClosed { link, client }).await;
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ::mavlink::dialects::common::{MavMessage, PARAM_REQUEST_LIST_DATA};
    use ::mavlink::{MavHeader, MavlinkVersion};
    use tokio::io::AsyncWriteExt;
    use tokio::net::TcpStream;

    fn frame(sysid: u8) -> Vec<u8> {
        let mut v = Vec::new();
        let h = MavHeader { system_id: sysid as u32, component_id: 190, sequence: 0 };
        let m = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA::default());
        ::mavlink::write_versioned_msg(&mut v, MavlinkVersion::V2, h, &m).unwrap();
        v
    }

    async fn next_bytes(rx: &mut mpsc::Receiver<LinkEvent>) -> Vec<u8> {
        loop {
            let ev = tokio::time::timeout(std::time::Duration::from_secs(5), rx.recv()).await;
            if let LinkEvent::Bytes { bytes, .. } = ev.unwrap().unwrap() {
                return bytes;
            }
        }
    }

    /// Two TCP clients send their frames in interleaved halves: the core still gets each
    /// frame whole, and everything it sends reaches both clients.
    #[tokio::test(flavor = "current_thread")]
    async fn tcp_clients_share_a_link_frame_by_frame() {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let addr: SocketAddr = ([127, 0, 0, 1], port).into();
        let (mut links, mut rx) = open(&[LinkSpec::TcpServer(addr)]).await.unwrap();
        let mut a = TcpStream::connect(addr).await.unwrap();
        let mut b = TcpStream::connect(addr).await.unwrap();
        for _ in 0..2 {
            let ev = rx.recv().await.unwrap();
            assert!(matches!(ev, LinkEvent::TcpConnected { .. }));
            links[0].on_event(ev);
        }
        let (fa, fb) = (frame(250), frame(251));
        let (ha, hb) = (fa.len() / 2, fb.len() / 2);
        a.write_all(&fa[..ha]).await.unwrap();
        b.write_all(&fb[..hb]).await.unwrap();
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        a.write_all(&fa[ha..]).await.unwrap();
        b.write_all(&fb[hb..]).await.unwrap();
        let mut got = vec![next_bytes(&mut rx).await, next_bytes(&mut rx).await];
        got.sort();
        let mut want = vec![fa.clone(), fb.clone()];
        want.sort();
        assert_eq!(got, want, "each client's frame arrives whole");
        links[0].send(b"TELEMETRY");
        for s in [&mut a, &mut b] {
            let mut buf = [0u8; 9];
            tokio::time::timeout(std::time::Duration::from_secs(5), s.read_exact(&mut buf))
                .await
                .unwrap()
                .unwrap();
            assert_eq!(&buf, b"TELEMETRY");
        }
        assert_eq!(links[0].counters.frames_out, 1);
    }
}
