//! Is the barometer measuring the height? Two faults are looked for, as ArduPilot's EKF3 does
//! with its height innovation gate:
//! - a jump: the altitude far outside what the position filter predicts from the
//!   accelerometer and the GPS vertical speed (the innovation beyond its gate);
//! - a freeze: the same pressure sample after sample while the GPS says the aircraft climbed
//!   or sank by more than `FREEZE_CLIMB_M` (a real MS5611's noise and 0.012 mbar steps change
//!   the reading over such a height; a stopped driver or a blocked static port do not).
//!
//! A failed baro is not fused; the vertical then follows the GPS altitude (estimation/mod.rs).
//! It is taken back after `GOOD_TO_RECOVER` consistent, changing samples in a row.

/// Smallest innovation gate, m (assumed: ArduPilot's 5-sigma gate on its default 2 m baro
/// noise is 10 m; the filter's own sigma here, about 0.35 m, would reject ground effect and
/// the gusts' static-pressure errors).
pub const GATE_MIN_M: f32 = 5.0;
/// Gate in innovation standard deviations (EK3_HGT_I_GATE's default 5).
pub const GATE_SIGMA: f32 = 5.0;
/// Height change by the GPS vertical speed without any change of the pressure that makes the
/// baro frozen, m (assumed: 10 steps of an MS5611 at its finest resolution).
const FREEZE_CLIMB_M: f32 = 1.0;
/// Bad samples that fail the baro, and consistent ones that bring it back (at 50 Hz: 0.5 s
/// and 5 s, as the compass check).
const BAD_TO_FAIL: u16 = 25;
const GOOD_TO_RECOVER: u16 = 250;

/// 12 bytes of state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaroCheck {
    last_pa: f32,
    /// Height change by the GPS vertical speed since the pressure last changed, m.
    unchanged_climb_m: f32,
    run: u16,
    failed: bool,
}

impl BaroCheck {
    pub const fn new() -> Self {
        BaroCheck { last_pa: 0.0, unchanged_climb_m: 0.0, run: 0, failed: false }
    }

    /// One sample: its pressure, whether its innovation against the filter is beyond the gate,
    /// and the height change by the GPS vertical speed since the last sample (down, m; zero
    /// without GPS). True if the sample may be fused. (Few, small arguments: the AVR backend
    /// mis-reads stack-passed ones beyond 18 bytes.)
    pub fn update(&mut self, pressure_pa: f32, outside_gate: bool, gps_climb_m: f32) -> bool {
        let repeat = pressure_pa == self.last_pa;
        self.last_pa = pressure_pa;
        self.unchanged_climb_m = if repeat { self.unchanged_climb_m + gps_climb_m } else { 0.0 };
        let bad = outside_gate || self.unchanged_climb_m.abs() > FREEZE_CLIMB_M;
        // A repeat within the gate is neither: a still aircraft may read the same pressure.
        let good = !bad && !repeat;
        let (counts, resets) = if self.failed { (good, bad) } else { (bad, good) };
        if counts {
            self.run += 1;
            if self.run >= if self.failed { GOOD_TO_RECOVER } else { BAD_TO_FAIL } {
                self.failed = !self.failed;
                self.run = 0;
            }
        } else if resets {
            self.run = 0;
        }
        !bad && !self.failed
    }

    pub fn failed(&self) -> bool {
        self.failed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f32 = 0.02;

    #[test]
    fn a_jump_fails_in_half_a_second_and_recovers_after_five() {
        let mut c = BaroCheck::new();
        let mut pa = 95_000.0;
        let mut step = |c: &mut BaroCheck, innovation: f32| {
            pa += 0.7;
            c.update(pa, innovation > GATE_MIN_M, 0.0)
        };
        for _ in 0..100 {
            assert!(step(&mut c, 0.3));
        }
        let failed_after = (1..=100).find(|_| {
            assert!(!step(&mut c, 20.0));
            c.failed()
        });
        assert_eq!(failed_after, Some(BAD_TO_FAIL as i32));
        // A single spike and a still, unchanging reading do not bring it back early.
        let back_after = (1..=400).find(|&i| {
            step(&mut c, if i == 100 { 20.0 } else { 0.2 });
            !c.failed()
        });
        assert_eq!(back_after, Some(100 + GOOD_TO_RECOVER as i32));
    }

    #[test]
    fn a_frozen_reading_fails_only_once_the_gps_says_it_moved() {
        let mut c = BaroCheck::new();
        // Still: the same pressure for a minute is no fault.
        for _ in 0..3000 {
            assert!(c.update(95_000.0, false, 0.0));
        }
        assert!(!c.failed());
        // Climbing at 1.25 m/s on the same pressure: 1 m after 0.8 s, failed 0.5 s later.
        let failed_after = (1..=200).find(|_| {
            c.update(95_000.0, false, -1.25 * DT);
            c.failed()
        });
        let n = failed_after.unwrap_or(0) - BAD_TO_FAIL as i32;
        assert!((40..=41).contains(&n), "{failed_after:?}");
        // Changing again and consistent: back after 5 s.
        let mut pa = 95_000.0;
        let back_after = (1..=400).find(|_| {
            pa -= 0.5;
            c.update(pa, false, -2.0 * DT);
            !c.failed()
        });
        assert_eq!(back_after, Some(GOOD_TO_RECOVER as i32));
    }
}
