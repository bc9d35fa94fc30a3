//! PPM-sum decoding: the ATmega32U2 on the APM 2.5 encodes the receiver's channels as one pulse
//! train on the ATmega2560's input-capture pin. A channel is the time between two successive
//! rising edges; a gap longer than any channel separates frames.
//!
//! Frames are checked whole: a frame is delivered only if it has [`MIN_CHANNELS`] to
//! [`MAX_CHANNELS`] channels and every one is within [`CHANNEL_MIN_US`]..=[`CHANNEL_MAX_US`].
//! A glitch (an extra or a lost edge) makes intervals that are too short or too long, so the
//! frame it falls into is rejected rather than delivered with shifted channels. With eight
//! channels the frame is delivered at the eighth; a shorter frame at the sync gap after it.

/// Input-capture timer ticks per microsecond (clk/8 at 16 MHz).
pub const TICKS_PER_US: u16 = 2;
/// The capture timer's period in ticks (Timer5 counts 0..=39999: 20 ms).
pub const TIMER_PERIOD_TICKS: u16 = 40_000;
/// An interval longer than this is a frame gap (ArduPilot's APM2 driver: 4 ms; with eight
/// 2000 us channels a 20 ms frame leaves exactly 4 ms, so the threshold sits lower).
pub const SYNC_MIN_US: u16 = 2_700;
pub const CHANNEL_MIN_US: u16 = 800;
pub const CHANNEL_MAX_US: u16 = 2_200;
/// Fewest channels a frame may have (ArduPilot's AVR RC input used 5).
pub const MIN_CHANNELS: u8 = 5;
/// The 32U2 sends eight; more are ignored.
pub const MAX_CHANNELS: usize = 8;

/// One accepted frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Frame {
    pub channels_us: [u16; MAX_CHANNELS],
    pub count: u8,
}

/// The time since the previous rising edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interval {
    Ticks(u16),
    /// At least one whole capture-timer period: no signal for a while.
    Long,
}

/// An interval longer than this (timed by the free-running clock, ticks) is silence: close
/// to a whole capture-timer period, where the capture difference would become ambiguous.
pub const LONG_TICKS: u32 = TIMER_PERIOD_TICKS as u32 - 1_000;

/// Interval between two captures of a timer that counts `0..TIMER_PERIOD_TICKS`, given the
/// coarse time between the two capture interrupts (`elapsed_ticks`, from the clock): the
/// capture difference is exact while less than one timer period has passed. `elapsed_ticks`
/// may be a wrapping 32-bit difference (cheap in an interrupt handler on the AVR).
pub fn interval(prev: u16, now: u16, elapsed_ticks: u32) -> Interval {
    if elapsed_ticks >= LONG_TICKS {
        return Interval::Long;
    }
    let d = if now >= prev { now - prev } else { now + (TIMER_PERIOD_TICKS - prev) };
    Interval::Ticks(d)
}

/// Counters of what the decoder did with the pulse train.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PpmStats {
    pub frames: u16,
    /// Frames rejected: a channel out of range or too few channels.
    pub rejected: u16,
}

#[derive(Clone, Copy, Debug, Default)]
pub struct PpmDecoder {
    channels_us: [u16; MAX_CHANNELS],
    count: u8,
    /// A frame gap has been seen and this frame is still being collected.
    in_frame: bool,
    /// A channel of this frame was out of range.
    bad: bool,
    stats: PpmStats,
}

impl PpmDecoder {
    pub const fn new() -> Self {
        PpmDecoder {
            channels_us: [0; MAX_CHANNELS],
            count: 0,
            in_frame: false,
            bad: false,
            stats: PpmStats { frames: 0, rejected: 0 },
        }
    }

    pub fn stats(&self) -> PpmStats {
        self.stats
    }

    /// A rising edge `dt` after the previous one; the frame it completed, if any.
    pub fn edge(&mut self, dt: Interval) -> Option<Frame> {
        let us = match dt {
            Interval::Ticks(t) => (t + TICKS_PER_US / 2) / TICKS_PER_US,
            Interval::Long => u16::MAX,
        };
        if us > SYNC_MIN_US {
            // A frame gap. A frame with fewer than eight channels ends here; after a long
            // silence the frame in progress is stale and dropped.
            let done = if self.in_frame && self.count > 0 && dt != Interval::Long {
                self.finish()
            } else {
                None
            };
            self.in_frame = true;
            self.count = 0;
            self.bad = false;
            return done;
        }
        if !self.in_frame {
            return None;
        }
        if !(CHANNEL_MIN_US..=CHANNEL_MAX_US).contains(&us) {
            self.bad = true;
        }
        self.channels_us[usize::from(self.count)] = us;
        self.count += 1;
        if usize::from(self.count) == MAX_CHANNELS {
            // Further edges before the next gap are ignored.
            self.in_frame = false;
            return self.finish();
        }
        None
    }

    fn finish(&mut self) -> Option<Frame> {
        if self.bad || self.count < MIN_CHANNELS {
            self.stats.rejected = self.stats.rejected.saturating_add(1);
            return None;
        }
        self.stats.frames = self.stats.frames.saturating_add(1);
        Some(Frame { channels_us: self.channels_us, count: self.count })
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    /// Rising-edge times (ticks since start) of `frames` frames of `channels`, each frame
    /// `period_us` long, starting at tick 1234.
    fn captures(channels: &[u16], frames: usize, period_us: u32) -> Vec<u64> {
        let mut t: u64 = 1234;
        let mut out = Vec::new();
        for _ in 0..frames {
            let start = t;
            out.push(t);
            for &c in channels {
                t += u64::from(c) * 2;
                out.push(t);
            }
            t = start + u64::from(period_us) * 2;
        }
        out
    }

    /// Feed edges at `times` as the capture interrupt does: the capture register (the time
    /// modulo the timer period) and the clock's coarse interval.
    fn run(d: &mut PpmDecoder, times: &[u64]) -> Vec<Frame> {
        let period = u64::from(TIMER_PERIOD_TICKS);
        let mut prev: Option<u64> = None;
        let mut frames = Vec::new();
        for &t in times {
            if let Some(p) = prev {
                let elapsed = u32::try_from(t - p).unwrap_or(u32::MAX);
                frames.extend(d.edge(interval((p % period) as u16, (t % period) as u16, elapsed)));
            }
            prev = Some(t);
        }
        frames
    }

    const STICKS: [u16; 8] = [1500, 1510, 1100, 1490, 1900, 1000, 2000, 1234];

    #[test]
    fn eight_channel_frames_decode_at_20_and_22_5_ms() {
        for period in [20_000, 22_500] {
            let mut d = PpmDecoder::new();
            let frames = run(&mut d, &captures(&STICKS, 10, period));
            // The first frame's start is not preceded by a gap the decoder saw.
            assert_eq!(frames.len(), 9, "period {period}");
            for f in &frames {
                assert_eq!(f.count, 8);
                assert_eq!(f.channels_us, STICKS);
            }
            assert_eq!(d.stats(), PpmStats { frames: 9, rejected: 0 });
        }
    }

    #[test]
    fn a_six_channel_frame_ends_at_the_gap() {
        let mut d = PpmDecoder::new();
        // Frames 1-3 end at the gaps after them; frame 0 began before the decoder saw a gap
        // and frame 4 has no gap after it yet.
        let frames = run(&mut d, &captures(&STICKS[..6], 5, 20_000));
        assert_eq!(frames.len(), 3);
        assert_eq!(frames[0].count, 6);
        assert_eq!(&frames[0].channels_us[..6], &STICKS[..6]);
    }

    #[test]
    fn too_few_channels_are_rejected() {
        let mut d = PpmDecoder::new();
        assert!(run(&mut d, &captures(&STICKS[..4], 5, 20_000)).is_empty());
        assert_eq!(d.stats().rejected, 3);
    }

    #[test]
    fn a_glitch_rejects_only_its_frame() {
        let mut caps = captures(&STICKS, 6, 20_000);
        // An extra edge 150 us into channel 3 of the third frame: two short intervals.
        let i = 2 * 9 + 3;
        caps.insert(i + 1, caps[i] + 300);
        let mut d = PpmDecoder::new();
        let frames = run(&mut d, &caps);
        assert_eq!(frames.len(), 4);
        assert!(frames.iter().all(|f| f.channels_us == STICKS));
        assert_eq!(d.stats().rejected, 1);
    }

    #[test]
    fn a_lost_edge_rejects_its_frame() {
        let mut caps = captures(&STICKS, 6, 20_000);
        // Channels 5 and 6 of frame 2 merge into 3000 us, which reads as a gap: the four
        // channels before it and the two after it are each too few for a frame.
        caps.remove(2 * 9 + 5);
        let mut d = PpmDecoder::new();
        let frames = run(&mut d, &caps);
        assert!(frames.iter().all(|f| f.channels_us == STICKS));
        assert_eq!(frames.len(), 4);
        assert_eq!(d.stats().rejected, 2);
    }

    #[test]
    fn out_of_range_channel_rejects_the_frame() {
        let mut sticks = STICKS;
        sticks[4] = 2300;
        let mut d = PpmDecoder::new();
        assert!(run(&mut d, &captures(&sticks, 4, 22_500)).is_empty());
        assert_eq!(d.stats().rejected, 3);
    }

    #[test]
    fn interval_handles_the_timer_wrap_and_long_silence() {
        assert_eq!(interval(100, 3100, 3000), Interval::Ticks(3000));
        assert_eq!(interval(39_000, 2000, 3000), Interval::Ticks(3000));
        // 43 000 ticks: the captures alone would say 3000.
        assert_eq!(interval(39_000, 2000, 43_000), Interval::Long);
        assert_eq!(interval(100, 3100, 83_000), Interval::Long);
    }

    #[test]
    fn a_signal_cut_mid_frame_and_resumed_does_not_mix_frames() {
        // Frames 0-2, then the signal stops after channel 3 of frame 3 and comes back with
        // whole frames 21.5 ms later (the capture difference alone would read 1.5 ms).
        let mut t = captures(&STICKS, 3, 20_000);
        let cut = *t.last().unwrap() + 2 * 4766;
        t.extend([cut, cut + 3000, cut + 6020, cut + 8220]);
        let resume = *t.last().unwrap() + 43_000;
        t.extend(captures(&STICKS, 3, 20_000).iter().map(|x| x - 1234 + resume));
        let mut d = PpmDecoder::new();
        let frames = run(&mut d, &t);
        assert!(frames.iter().all(|f| f.channels_us == STICKS), "{frames:?}");
        // Frames 1 and 2 before the cut; the cut frame is dropped; the silence counts as a
        // frame gap, so all three resumed frames decode.
        assert_eq!(frames.len(), 5);
        assert_eq!(d.stats().rejected, 0);
    }

    #[test]
    fn a_frame_cut_by_silence_is_dropped() {
        let mut d = PpmDecoder::new();
        // A gap, then four channels of a six-channel frame, then a long silence.
        assert_eq!(d.edge(Interval::Ticks(12_000)), None);
        for _ in 0..4 {
            assert_eq!(d.edge(Interval::Ticks(3000)), None);
        }
        assert_eq!(d.edge(Interval::Long), None);
        assert_eq!(d.stats(), PpmStats { frames: 0, rejected: 0 });
    }
}
