//! Telemetry stream scheduling per link: which message is due when.
//!
//! Each streamable message has a slot with an interval; `REQUEST_DATA_STREAM` sets the
//! intervals of a whole ArduPilot stream group (ArduPlane's `SRn_*` groups, restricted to the
//! messages this autopilot has), `SET_MESSAGE_INTERVAL` sets one. Intervals are kept in
//! milliseconds as `u16` (0 = off; at most 65.5 s) and due times as wrapping `u32`
//! microseconds (the low half of [`Micros`]: no division on the AVR, where a 64-bit one costs
//! about 1500 cycles, and the 71-minute wrap is far beyond the longest interval): 6 bytes per
//! slot.

use crate::mavlink::consts::data_stream as ds;
use crate::types::time::Micros;

/// The streamable messages, in the order they are sent when several are due at once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Stream {
    Heartbeat,
    SysStatus,
    ExtendedSysState,
    Attitude,
    GlobalPositionInt,
    LocalPositionNed,
    VfrHud,
    GpsRawInt,
    NavControllerOutput,
    MissionCurrent,
    ServoOutputRaw,
    RcChannels,
    BatteryStatus,
    SystemTime,
    HomePosition,
    FenceStatus,
    Wind,
    Vibration,
}

pub const STREAM_COUNT: usize = 18;

impl Stream {
    pub const ALL: [Stream; STREAM_COUNT] = [
        Stream::Heartbeat,
        Stream::SysStatus,
        Stream::ExtendedSysState,
        Stream::Attitude,
        Stream::GlobalPositionInt,
        Stream::LocalPositionNed,
        Stream::VfrHud,
        Stream::GpsRawInt,
        Stream::NavControllerOutput,
        Stream::MissionCurrent,
        Stream::ServoOutputRaw,
        Stream::RcChannels,
        Stream::BatteryStatus,
        Stream::SystemTime,
        Stream::HomePosition,
        Stream::FenceStatus,
        Stream::Wind,
        Stream::Vibration,
    ];

    /// The MAVLink message id.
    pub const fn message_id(self) -> u32 {
        match self {
            Stream::Heartbeat => 0,
            Stream::SysStatus => 1,
            Stream::SystemTime => 2,
            Stream::GpsRawInt => 24,
            Stream::Attitude => 30,
            Stream::LocalPositionNed => 32,
            Stream::GlobalPositionInt => 33,
            Stream::ServoOutputRaw => 36,
            Stream::MissionCurrent => 42,
            Stream::NavControllerOutput => 62,
            Stream::RcChannels => 65,
            Stream::VfrHud => 74,
            Stream::BatteryStatus => 147,
            Stream::HomePosition => 242,
            Stream::ExtendedSysState => 245,
            Stream::FenceStatus => 162,
            Stream::Wind => 168,
            Stream::Vibration => 241,
        }
    }

    pub fn from_message_id(id: u32) -> Option<Stream> {
        Stream::ALL.iter().copied().find(|s| s.message_id() == id)
    }

    /// The ArduPlane stream group (`MAV_DATA_STREAM`), as in ArduPlane's GCS_Mavlink.cpp
    /// stream tables; HEARTBEAT belongs to none (always 1 Hz).
    pub const fn group(self) -> Option<u8> {
        match self {
            Stream::Heartbeat => None,
            Stream::SysStatus
            | Stream::ExtendedSysState
            | Stream::GpsRawInt
            | Stream::NavControllerOutput
            | Stream::MissionCurrent
            | Stream::FenceStatus => Some(ds::EXTENDED_STATUS),
            Stream::GlobalPositionInt | Stream::LocalPositionNed => Some(ds::POSITION),
            Stream::ServoOutputRaw | Stream::RcChannels => Some(ds::RC_CHANNELS),
            Stream::Attitude => Some(ds::EXTRA1),
            Stream::VfrHud => Some(ds::EXTRA2),
            Stream::BatteryStatus
            | Stream::SystemTime
            | Stream::HomePosition
            | Stream::Wind
            | Stream::Vibration => Some(ds::EXTRA3),
        }
    }

    /// Interval before any request, ms (assumed: a useful picture for a ground station that
    /// requests nothing, about 1 KB/s, well inside a 57600-baud telemetry radio).
    pub const fn default_interval_ms(self) -> u16 {
        match self {
            Stream::Attitude => 250,
            Stream::GlobalPositionInt | Stream::LocalPositionNed | Stream::VfrHud => 500,
            Stream::SystemTime | Stream::HomePosition => 5000,
            _ => 1000,
        }
    }
}

/// One link's schedule.
#[derive(Clone, Debug)]
pub struct Schedule {
    interval_ms: [u16; STREAM_COUNT],
    /// When each is next due, wrapping microseconds ([`wrapping_us`]).
    next_us: [u32; STREAM_COUNT],
}

impl Default for Schedule {
    fn default() -> Self {
        Self::new()
    }
}

impl Schedule {
    pub fn new() -> Self {
        let mut interval_ms = [0; STREAM_COUNT];
        for s in Stream::ALL {
            interval_ms[s as usize] = s.default_interval_ms();
        }
        Schedule { interval_ms, next_us: [0; STREAM_COUNT] }
    }

    /// The interval of `s` in microseconds (`None` when off).
    pub fn interval_us(&self, s: Stream) -> Option<u32> {
        match self.interval_ms[s as usize] {
            0 => None,
            ms => Some(ms as u32 * 1000),
        }
    }

    /// `SET_MESSAGE_INTERVAL` semantics: -1 off, 0 default, otherwise the interval in us.
    /// HEARTBEAT cannot be switched off (ground stations drop links without it).
    pub fn set_interval_us(&mut self, now: Micros, s: Stream, interval_us: i64) {
        let ms = match interval_us {
            0 => s.default_interval_ms(),
            i if i < 0 => 0,
            // At least 1 ms; beyond 65.5 s clamp. A 32-bit division below the clamp: the AVR
            // has no 64-bit divider but compiler_builtins' 2.8 KB one.
            i if i >= u16::MAX as i64 * 1000 => u16::MAX,
            i => (i as u32 / 1000).max(1) as u16,
        };
        let ms = if s == Stream::Heartbeat && ms == 0 { 1000 } else { ms };
        self.interval_ms[s as usize] = ms;
        self.next_us[s as usize] = wrapping_us(now);
    }

    /// `REQUEST_DATA_STREAM`: every message of `group` (or all groups for `ALL`) at `rate_hz`,
    /// or off when `start` is false or the rate is 0.
    pub fn set_group_rate(&mut self, now: Micros, group: u8, rate_hz: u16, start: bool) {
        for s in Stream::ALL {
            let Some(g) = s.group() else { continue };
            if group == ds::ALL || g == group {
                let us = if start && rate_hz > 0 { 1_000_000 / rate_hz as i64 } else { -1 };
                self.set_interval_us(now, s, us);
            }
        }
    }

    /// The first stream due at `now`, in [`Stream::ALL`] order; marks it sent. A slot that has
    /// fallen behind by more than one interval skips ahead rather than bursting.
    pub fn take_due(&mut self, now: Micros) -> Option<Stream> {
        let now_us = wrapping_us(now);
        for s in Stream::ALL {
            let i = s as usize;
            let ms = self.interval_ms[i];
            if ms == 0 || !reached(now_us, self.next_us[i]) {
                continue;
            }
            let interval_us = u32::from(ms) * 1000;
            let next = self.next_us[i].wrapping_add(interval_us);
            self.next_us[i] =
                if reached(now_us, next) { now_us.wrapping_add(interval_us) } else { next };
            return Some(s);
        }
        None
    }

    /// True if a stream is due at `now` (without taking it).
    pub fn any_due(&self, now: Micros) -> bool {
        let now_us = wrapping_us(now);
        (0..STREAM_COUNT).any(|i| self.interval_ms[i] != 0 && reached(now_us, self.next_us[i]))
    }

    /// True if a stream fell due after `after` and by `now`.
    pub fn fell_due(&self, after: Micros, now: Micros) -> bool {
        let (after_us, now_us) = (wrapping_us(after), wrapping_us(now));
        if cfg!(target_arch = "avr") {
            // Stops at the first false test: fewer 32-bit compares on the 8-bit CPU.
            (0..STREAM_COUNT).any(|i| {
                let due = self.next_us[i];
                self.interval_ms[i] != 0 && reached(now_us, due) && !reached(after_us, due)
            })
        } else {
            // Every slot without branches (`&`, `|`): the answer is nearly always false, so
            // the whole table is read anyway, and the host compares it in vector registers
            // (it runs at every update; 6.5 % of a hover flight's instructions
            // went to the loop with branches).
            let mut fell = false;
            for i in 0..STREAM_COUNT {
                let due = self.next_us[i];
                fell |= (self.interval_ms[i] != 0) & reached(now_us, due) & !reached(after_us, due);
            }
            fell
        }
    }

    /// Microseconds until the next stream falls due, leaving out those already due (they
    /// wait for the line, see [`any_due`](Self::any_due)); `None` if none is ahead.
    pub fn us_until_next_due(&self, now: Micros) -> Option<u32> {
        let now_us = wrapping_us(now);
        (0..STREAM_COUNT)
            .filter(|&i| self.interval_ms[i] != 0 && !reached(now_us, self.next_us[i]))
            .map(|i| self.next_us[i].wrapping_sub(now_us))
            .min()
    }
}

/// The low 32 bits of `t`: the schedule's wrapping clock.
#[inline]
fn wrapping_us(t: Micros) -> u32 {
    t.0 as u32
}

/// `now` is at or after `due` on the wrapping microsecond clock.
#[inline]
fn reached(now_us: u32, due_us: u32) -> bool {
    now_us.wrapping_sub(due_us) < 0x8000_0000
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count_in(s: &mut Schedule, stream: Stream, from_ms: u64, to_ms: u64) -> usize {
        let mut n = 0;
        for ms in from_ms..to_ms {
            while let Some(x) = s.take_due(Micros(ms * 1000)) {
                if x == stream {
                    n += 1;
                }
            }
        }
        n
    }

    #[test]
    fn defaults_and_rate_changes() {
        let mut s = Schedule::new();
        assert_eq!(count_in(&mut s, Stream::Heartbeat, 0, 10_000), 10);
        assert_eq!(count_in(&mut s, Stream::Attitude, 10_000, 20_000), 40);
        s.set_group_rate(Micros(20_000_000), ds::EXTRA1, 10, true);
        assert_eq!(count_in(&mut s, Stream::Attitude, 20_000, 30_000), 100);
        s.set_group_rate(Micros(30_000_000), ds::ALL, 0, false);
        assert_eq!(count_in(&mut s, Stream::Attitude, 30_000, 40_000), 0);
        // Heartbeat survives "all off".
        assert_eq!(count_in(&mut s, Stream::Heartbeat, 40_000, 45_000), 5);
        s.set_interval_us(Micros(45_000_000), Stream::Attitude, 20_000);
        assert_eq!(count_in(&mut s, Stream::Attitude, 45_000, 46_000), 50);
        s.set_interval_us(Micros(46_000_000), Stream::Attitude, 0);
        assert_eq!(s.interval_us(Stream::Attitude), Some(250_000));
    }

    #[test]
    fn no_burst_after_a_gap() {
        let mut s = Schedule::new();
        let _ = count_in(&mut s, Stream::Heartbeat, 0, 10);
        // 60 s without polling, then one poll: one heartbeat, not sixty.
        let mut n = 0;
        while let Some(x) = s.take_due(Micros(60_000_000)) {
            n += (x == Stream::Heartbeat) as usize;
        }
        assert_eq!(n, 1);
    }

    #[test]
    fn rates_hold_across_the_wrap_of_the_microsecond_clock() {
        // 2^32 us (71.6 min) after boot the schedule's clock wraps; heartbeats stay at 1 Hz.
        let wrap_ms = (1u64 << 32) / 1000;
        let mut s = Schedule::new();
        // As if polled since boot: the slot's due time is the recent past.
        s.set_interval_us(Micros((wrap_ms - 5_000) * 1000), Stream::Heartbeat, 0);
        let _ = count_in(&mut s, Stream::Heartbeat, wrap_ms - 5_000, wrap_ms - 4_000);
        assert_eq!(count_in(&mut s, Stream::Heartbeat, wrap_ms - 4_000, wrap_ms + 6_000), 10);
        assert_eq!(
            s.us_until_next_due(Micros((wrap_ms + 6_000) * 1000)).map(|us| us <= 1_000_000),
            Some(true)
        );
    }

    #[test]
    fn fell_due_counts_each_due_time_once() {
        let mut s = Schedule::new();
        s.set_group_rate(Micros(0), ds::ALL, 0, false); // heartbeat only, due at 0
        assert!(!s.fell_due(Micros(0), Micros(0)), "due at 0 was seen at 0");
        assert_eq!(s.take_due(Micros(0)), Some(Stream::Heartbeat));
        assert!(!s.fell_due(Micros(0), Micros(999_999)));
        assert!(s.fell_due(Micros(999_999), Micros(1_000_000)));
        // Not sent (the line is full): still due, but seen already.
        assert!(!s.fell_due(Micros(1_000_000), Micros(1_500_000)));
        assert!(s.any_due(Micros(1_500_000)));
    }

    #[test]
    fn groups_match_ids() {
        for st in Stream::ALL {
            assert_eq!(Stream::from_message_id(st.message_id()), Some(st));
        }
        assert_eq!(Stream::from_message_id(148), None);
    }
}
