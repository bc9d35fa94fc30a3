//! Which RC channel is which stick (RCMAP_ROLL/PITCH/THROTTLE/YAW) and each channel's pulse
//! range from a radio calibration (RCn_MIN/MAX/TRIM/REVERSED for the first eight channels),
//! as ArduPilot names and reads them. A ground station's radio calibration writes these
//! parameters; the defaults (1000/1500/2000 us, channels 1-4 in the order roll, pitch,
//! throttle, yaw) are the simulated receivers' ranges.
//!
//! Sticks are read from the calibrated range: roll, pitch and yaw -1..1 about the trim (each
//! side scaled on its own, ArduPilot's `pwm_to_angle`), throttle 0..1 from MIN to MAX, and
//! the throttle as a climb demand -1..1 about the middle of its range.

use crate::params::{ParamId as P, Params};

/// Channels with calibration parameters (the board's PPM frame has eight).
pub const CALIBRATED_CHANNELS: usize = 8;

/// Parameters per channel in the table: MIN, MAX, TRIM, REVERSED.
const PER_CHANNEL: usize = 4;
const _: () = assert!(
    P::RC8_REVERSED as usize == P::RC1_MIN as usize + CALIBRATED_CHANNELS * PER_CHANNEL - 1
        && P::RC2_MIN as usize == P::RC1_MIN as usize + PER_CHANNEL
        && P::RC1_MAX as usize == P::RC1_MIN as usize + 1
        && P::RC1_TRIM as usize == P::RC1_MIN as usize + 2
        && P::RC1_REVERSED as usize == P::RC1_MIN as usize + 3,
    "RCn_* rows must be in channel order, MIN, MAX, TRIM, REVERSED"
);

/// Smallest pulse span a side of a channel may have, us (keeps a bad calibration from
/// dividing by zero; the pre-arm check reports it).
const MIN_SPAN_US: f32 = 50.0;

/// One channel's calibration (the default, all zero, is implausible).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChannelCal {
    pub min_us: f32,
    pub trim_us: f32,
    pub max_us: f32,
    pub reversed: bool,
}

impl ChannelCal {
    /// Channel `index` (0 = channel 1; below [`CALIBRATED_CHANNELS`]).
    #[inline(always)]
    pub fn of(p: &Params, index: usize) -> Self {
        let base = P::RC1_MIN as usize + index.min(CALIBRATED_CHANNELS - 1) * PER_CHANNEL;
        // By index, not through `ParamId::ALL`: indexing that array at run time would put a
        // copy of it in SRAM on the AVR.
        let get = |k: usize| p.get_index(base + k).unwrap_or(0.0);
        ChannelCal { min_us: get(0), max_us: get(1), trim_us: get(2), reversed: get(3) >= 0.5 }
    }

    /// MIN < TRIM < MAX with room between them (ArduPilot's RC calibration pre-arm check
    /// asks the same of the stick channels).
    pub fn is_plausible(&self) -> bool {
        self.min_us + MIN_SPAN_US <= self.trim_us && self.trim_us + MIN_SPAN_US <= self.max_us
    }

    /// -1..1 about the trim, each side over its own span; `dead_zone` a fraction of full
    /// travel about the centre, the rest rescaled to reach 1 at the end.
    pub fn bipolar(&self, us: u16, dead_zone: f32) -> f32 {
        let d = us as f32 - self.trim_us;
        let span = if d >= 0.0 { self.max_us - self.trim_us } else { self.trim_us - self.min_us };
        let v = (d / span.max(MIN_SPAN_US)).clamp(-1.0, 1.0);
        with_dead_zone(if self.reversed { -v } else { v }, dead_zone)
    }

    /// 0..1 from MIN to MAX (MAX to MIN reversed).
    pub fn unipolar(&self, us: u16) -> f32 {
        let v = ((us as f32 - self.min_us) / (self.max_us - self.min_us).max(MIN_SPAN_US))
            .clamp(0.0, 1.0);
        if self.reversed {
            1.0 - v
        } else {
            v
        }
    }

    /// -1..1 about the middle of MIN..MAX, with the dead zone (the throttle as a climb rate).
    pub fn centred(&self, us: u16, dead_zone: f32) -> f32 {
        with_dead_zone(2.0 * self.unipolar(us) - 1.0, dead_zone)
    }

    /// The pulse for a 0..1 position from MIN to MAX (MAVLink MANUAL_CONTROL's throttle).
    pub fn pulse_of_unipolar(&self, v: f32) -> u16 {
        let v = if self.reversed { 1.0 - v } else { v }.clamp(0.0, 1.0);
        (self.min_us + v * (self.max_us - self.min_us) + 0.5) as u16
    }

    /// The pulse for a -1..1 position about the trim (MANUAL_CONTROL's roll, pitch, yaw).
    pub fn pulse_of_bipolar(&self, v: f32) -> u16 {
        let v = if self.reversed { -v } else { v }.clamp(-1.0, 1.0);
        let span = if v >= 0.0 { self.max_us - self.trim_us } else { self.trim_us - self.min_us };
        (self.trim_us + v * span + 0.5) as u16
    }
}

fn with_dead_zone(v: f32, dead_zone: f32) -> f32 {
    if v.abs() <= dead_zone {
        0.0
    } else if v > 0.0 {
        (v - dead_zone) / (1.0 - dead_zone)
    } else {
        (v + dead_zone) / (1.0 - dead_zone)
    }
}

/// The stick channels, 0-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RcMap {
    pub roll: usize,
    pub pitch: usize,
    pub throttle: usize,
    pub yaw: usize,
}

impl RcMap {
    #[inline(always)]
    pub fn of(p: &Params) -> Self {
        let ch = |id: P| (p.get(id) as usize).clamp(1, CALIBRATED_CHANNELS) - 1;
        RcMap {
            roll: ch(P::RCMAP_ROLL),
            pitch: ch(P::RCMAP_PITCH),
            throttle: ch(P::RCMAP_THROTTLE),
            yaw: ch(P::RCMAP_YAW),
        }
    }

    /// The four stick channels.
    pub fn sticks(&self) -> [usize; 4] {
        [self.roll, self.pitch, self.throttle, self.yaw]
    }
}

/// The throttle stick's channel and calibration, kept by the vehicle between parameter
/// changes (the throttle-low checks run where the parameter table is not at hand).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ThrottleStick {
    pub channel: usize,
    pub cal: ChannelCal,
}

impl ThrottleStick {
    #[inline(always)]
    pub fn of(p: &Params) -> Self {
        let channel = RcMap::of(p).throttle;
        ThrottleStick { channel, cal: ChannelCal::of(p, channel) }
    }
}

/// All four stick channels have a plausible calibration (ArduPilot's RC pre-arm check).
pub fn sticks_calibrated(p: &Params) -> bool {
    RcMap::of(p).sticks().iter().all(|&i| ChannelCal::of(p, i).is_plausible())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cal(min: f32, trim: f32, max: f32, reversed: bool) -> ChannelCal {
        ChannelCal { min_us: min, trim_us: trim, max_us: max, reversed }
    }

    #[test]
    fn defaults_read_as_the_fixed_1000_to_2000_us_range() {
        let p = Params::defaults();
        let c = ChannelCal::of(&p, 0);
        assert_eq!(c, cal(1000.0, 1500.0, 2000.0, false));
        assert_eq!(
            (c.bipolar(2000, 0.0), c.bipolar(1000, 0.0), c.bipolar(1500, 0.05)),
            (1.0, -1.0, 0.0)
        );
        assert_eq!((c.unipolar(1000), c.unipolar(1500), c.unipolar(2100)), (0.0, 0.5, 1.0));
        assert_eq!(RcMap::of(&p), RcMap { roll: 0, pitch: 1, throttle: 2, yaw: 3 });
    }

    #[test]
    fn a_calibrated_range_scales_each_side_on_its_own_and_reverses() {
        // A radio with 1100..1900 and its trim off centre at 1520.
        let c = cal(1100.0, 1520.0, 1900.0, false);
        assert_eq!(c.bipolar(1900, 0.0), 1.0);
        assert_eq!(c.bipolar(1100, 0.0), -1.0);
        assert!((c.bipolar(1710, 0.0) - 0.5).abs() < 1e-6);
        assert!((c.bipolar(1310, 0.0) + 0.5).abs() < 1e-6);
        assert_eq!(c.unipolar(1100), 0.0);
        assert_eq!(c.unipolar(1900), 1.0);
        assert_eq!(c.centred(1500, 0.05), 0.0);
        let r = ChannelCal { reversed: true, ..c };
        assert_eq!(r.bipolar(1900, 0.0), -1.0);
        assert_eq!(r.unipolar(1900), 0.0);
        // The pulses for positions invert the readings.
        for v in [-1.0, -0.4, 0.0, 0.7, 1.0] {
            assert!((c.bipolar(c.pulse_of_bipolar(v), 0.0) - v).abs() < 0.003, "{v}");
            assert!((r.bipolar(r.pulse_of_bipolar(v), 0.0) - v).abs() < 0.003, "{v}");
        }
        for v in [0.0, 0.3, 1.0] {
            assert!((r.unipolar(r.pulse_of_unipolar(v)) - v).abs() < 0.003, "{v}");
        }
    }

    #[test]
    fn a_broken_calibration_is_implausible_and_still_reads_finite() {
        let c = cal(1600.0, 1500.0, 1550.0, false);
        assert!(!c.is_plausible());
        assert!(c.bipolar(1800, 0.0).is_finite() && c.unipolar(1000).is_finite());
        assert!(cal(1000.0, 1500.0, 2000.0, false).is_plausible());
        let mut p = Params::defaults();
        assert!(sticks_calibrated(&p));
        p.set(P::RC2_TRIM, 1990.0).unwrap();
        assert!(!sticks_calibrated(&p));
        p.set(P::RCMAP_PITCH, 5.0).unwrap();
        assert!(sticks_calibrated(&p), "channel 2 is no longer a stick");
    }

    #[test]
    fn rcmap_moves_the_sticks_and_stays_inside_the_calibrated_channels() {
        let mut p = Params::defaults();
        p.set(P::RCMAP_ROLL, 2.0).unwrap();
        p.set(P::RCMAP_PITCH, 1.0).unwrap();
        assert_eq!(RcMap::of(&p).sticks(), [1, 0, 2, 3]);
        assert!(p.set(P::RCMAP_YAW, 9.0).is_err(), "channel 9 has no calibration");
    }
}
