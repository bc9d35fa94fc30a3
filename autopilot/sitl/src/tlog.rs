//! `.tlog` writer: every ground-link frame, both directions, as MAVProxy records them.
//!
//! Format (what pymavlink's `mavlogdump.py`, MAVExplorer and UAV Log Viewer read): for each
//! frame an 8-byte big-endian timestamp in microseconds since the Unix epoch, then the raw
//! frame bytes. The timestamp is `start_unix_us + core time`, i.e. it advances with simulated
//! time: a lockstep flight that ran 50x faster than real time still plots on its own clock.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use crate::framing::{common_crc_extra, Chunk, FrameSplitter};

/// Records frames; inbound bytes go through a splitter per link so only whole, CRC-checked
/// frames are written (a noise burst on a link never corrupts the log).
pub struct TlogWriter {
    out: BufWriter<File>,
    path: PathBuf,
    start_unix_us: u64,
    inbound: Vec<FrameSplitter>,
    frames: u64,
}

/// Microseconds since the Unix epoch, now.
pub fn unix_now_us() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_micros() as u64).unwrap_or(0)
}

impl TlogWriter {
    /// Create (truncate) `path`, for `links` ground links.
    pub fn create(path: &Path, links: usize) -> io::Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        Ok(Self {
            out: BufWriter::with_capacity(64 * 1024, File::create(path)?),
            path: path.to_path_buf(),
            start_unix_us: unix_now_us(),
            inbound: (0..links).map(|_| FrameSplitter::new(common_crc_extra)).collect(),
            frames: 0,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Record one whole frame the vehicle sent, at core time `now_us`.
    pub fn record_outbound(&mut self, now_us: u64, frame: &[u8]) -> io::Result<()> {
        self.write_frame(self.start_unix_us + now_us, frame)
    }

    /// Record the bytes received on `link` (any fragmentation); `datagram_end` drops a partial
    /// frame left at the end (UDP datagrams carry whole frames).
    pub fn record_inbound(
        &mut self,
        now_us: u64,
        link: usize,
        bytes: &[u8],
        datagram_end: bool,
    ) -> io::Result<()> {
        let stamp = self.start_unix_us + now_us;
        let Some(splitter) = self.inbound.get_mut(link) else { return Ok(()) };
        let mut frames: Vec<Vec<u8>> = Vec::new();
        let mut take = |c: Chunk<'_>| {
            if let Chunk::Frame(f) = c {
                frames.push(f.to_vec());
            }
        };
        splitter.push(bytes, &mut take);
        if datagram_end {
            splitter.flush(&mut take);
        }
        for f in frames {
            self.write_frame(stamp, &f)?;
        }
        Ok(())
    }

    fn write_frame(&mut self, stamp_us: u64, frame: &[u8]) -> io::Result<()> {
        self.out.write_all(&stamp_us.to_be_bytes())?;
        self.out.write_all(frame)?;
        self.frames += 1;
        Ok(())
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

impl Drop for TlogWriter {
    fn drop(&mut self) {
        let _ = self.out.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ::mavlink::dialects::common::{MavMessage, HEARTBEAT_DATA};
    use mavlink::{MavHeader, MavlinkVersion};

    #[test]
    fn records_timestamped_frames_and_drops_noise() {
        let dir = std::env::temp_dir().join(format!("pacflyer-tlog-{}", std::process::id()));
        let path = dir.join("t.tlog");
        let mut frame = Vec::new();
        let header = MavHeader { system_id: 1, component_id: 1, sequence: 0 };
        let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        mavlink::write_versioned_msg(&mut frame, MavlinkVersion::V2, header, &msg).unwrap();
        {
            let mut t = TlogWriter::create(&path, 2).unwrap();
            t.record_outbound(1_000, &frame).unwrap();
            let mut noisy = vec![1, 2, 3];
            noisy.extend(&frame);
            noisy.extend(&frame[..5]);
            t.record_inbound(2_000, 1, &noisy, true).unwrap();
            assert_eq!(t.frames(), 2);
        }
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes.len(), 2 * (8 + frame.len()));
        let t0 = u64::from_be_bytes(bytes[..8].try_into().unwrap());
        let t1 = u64::from_be_bytes(bytes[8 + frame.len()..16 + frame.len()].try_into().unwrap());
        assert_eq!(t1 - t0, 1_000);
        assert_eq!(&bytes[8..8 + frame.len()], &frame[..]);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
