//! Per-link state: every ground link has its own parser, sequence numbers, stream rates,
//! reply queue, STATUSTEXT cursor and parameter-list cursor.

use crate::mavlink::FrameParser;
use crate::types::time::Micros;

use super::reply::{Peer, ReplyQueue};
use super::streams::Schedule;

/// Pacing of a PARAM_REQUEST_LIST answer: one PARAM_VALUE per this interval, with bursts of up
/// to [`PARAM_BURST_US`] of backlog (assumed: 1000 values/s is far below what UDP carries;
/// on a UART the shell polls only when its transmit buffer has room, which paces it anyway).
pub const PARAM_INTERVAL_US: u64 = 1_000;
pub const PARAM_BURST_US: u64 = 20_000;

/// Link number, `0..MAX_LINKS` (the shell's choice: SITL uses 0 = UDP 14550, 1 = UDP 14540,
/// 2 = TCP 5760; the board uses 0 = USART0).
pub type LinkId = u8;

pub struct Link {
    pub(crate) parser: FrameParser,
    pub(crate) tx_seq: u8,
    pub(crate) schedule: Schedule,
    pub(crate) queue: ReplyQueue,
    pub(crate) text_cursor: u16,
    /// Next parameter index of a list in progress.
    pub(crate) param_cursor: Option<u16>,
    pub(crate) param_next: Micros,
    /// Last frame received on this link.
    pub(crate) last_rx: Option<Micros>,
    /// When a ground station's HEARTBEAT (MAV_TYPE_GCS) last arrived on this link.
    pub(crate) last_gcs_heartbeat: Option<Micros>,
    /// Frames sent.
    pub(crate) tx_frames: u32,
    /// A TIMESYNC request to answer: its `ts1` and sender (the newest one wins).
    pub(crate) timesync: Option<(i64, Peer)>,
}

impl Default for Link {
    fn default() -> Self {
        Self::new()
    }
}

impl Link {
    pub fn new() -> Self {
        Link {
            parser: FrameParser::new(),
            tx_seq: 0,
            schedule: Schedule::new(),
            queue: ReplyQueue::new(),
            text_cursor: 0,
            param_cursor: None,
            param_next: Micros::ZERO,
            last_rx: None,
            last_gcs_heartbeat: None,
            tx_frames: 0,
            timesync: None,
        }
    }

    /// Starts (or restarts) streaming the whole parameter table.
    pub(crate) fn start_param_list(&mut self, now: Micros) {
        self.param_cursor = Some(0);
        self.param_next = now;
    }

    /// The next parameter index of a list, if one is due at `now`.
    pub(crate) fn take_param(&mut self, now: Micros, count: usize) -> Option<u16> {
        let i = self.param_cursor?;
        if i as usize >= count {
            self.param_cursor = None;
            return None;
        }
        if now < self.param_next {
            return None;
        }
        let floor = Micros(now.0.saturating_sub(PARAM_BURST_US));
        self.param_next = self.param_next.max(floor).plus_us(PARAM_INTERVAL_US);
        self.param_cursor = Some(i + 1);
        Some(i)
    }

    /// Counters for tests and SYS_STATUS.
    pub fn stats(&self) -> LinkStats {
        let p = self.parser.stats();
        LinkStats {
            rx_frames: p.frames,
            rx_errors: p.crc_errors.saturating_add(p.bad_frames),
            rx_unknown: p.unknown_ids,
            rx_bytes_skipped: p.bytes_skipped,
            tx_frames: self.tx_frames,
            replies_dropped: self.queue.dropped,
        }
    }
}

/// What happened on one link so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkStats {
    pub rx_frames: u32,
    /// Frames dropped for a bad CRC, undecodable payload or unknown incompatibility flags.
    pub rx_errors: u32,
    /// Frames of messages outside the PacFlyer set (ignored).
    pub rx_unknown: u32,
    pub rx_bytes_skipped: u32,
    pub tx_frames: u32,
    pub replies_dropped: u16,
}
