//! The accelerometer's level calibration, ArduPilot's "simple" one (PREFLIGHT_CALIBRATION
//! param5 = 4): with the vehicle level and still, whatever the accelerometer reads beyond
//! gravity, (0, 0, -g) in the body frame, is its offset (INS_ACCOFFS_*). One position, so the
//! scale errors stay (ArduPilot's six-position calibration also finds those; it is not built).
//!
//! The mean is kept while disarmed at the outer rate (a few operations per step) so that the
//! command is answered at once from the last seconds at rest, instead of holding a reply open.

use crate::math::{Vec3, GRAVITY_M_S2};
use crate::texts;

/// The mean's time constant, s: the MPU-6000's 0.004 g RMS noise averages to under 0.01 m/s^2.
const MEAN_TAU_S: f32 = 1.0;
/// At rest for at least this long (s) before the mean is taken: three time constants.
const STILL_FOR_S: f32 = 3.0 * MEAN_TAU_S;
/// Still: each outer step's specific force within this of the mean (m/s^2) and the body rate
/// below `STILL_RATE_RAD_S` (a hand holding the aircraft moves it by more).
const STILL_ACCEL_M_S2: f32 = 0.3;
const STILL_RATE_RAD_S: f32 = 0.05;
/// ArduPilot's limit on an accelerometer offset (INS_ACCOFFS_* range), m/s^2.
pub const MAX_OFFSET_M_S2: f32 = 3.5;

/// Why the calibration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelCalError {
    /// Not at rest for `STILL_FOR_S` yet.
    NotStill,
    /// An offset past `MAX_OFFSET_M_S2`: not level, or a broken sensor.
    TooLarge,
    /// Armed: calibrating changes the attitude estimate.
    Armed,
}

impl core::fmt::Display for AccelCalError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let t = match self {
            AccelCalError::NotStill => texts::ACCEL_CAL_NOT_STILL,
            AccelCalError::TooLarge => texts::ACCEL_CAL_TOO_LARGE,
            AccelCalError::Armed => texts::ACCEL_CAL_ARMED,
        };
        t.fmt(f)
    }
}

/// The raw specific force's mean while the vehicle is still.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestAccel {
    mean_m_s2: Vec3,
    still_s: f32,
}

impl RestAccel {
    pub const fn new() -> Self {
        RestAccel { mean_m_s2: Vec3::ZERO, still_s: 0.0 }
    }

    /// One outer step: the mean raw specific force over it (before the offsets are taken off)
    /// and the body rate.
    pub fn update(&mut self, raw_m_s2: Vec3, rate_rad_s: Vec3, dt_s: f32) {
        let still = self.still_s > 0.0
            && (raw_m_s2 - self.mean_m_s2).norm_sq() < STILL_ACCEL_M_S2 * STILL_ACCEL_M_S2
            && rate_rad_s.norm_sq() < STILL_RATE_RAD_S * STILL_RATE_RAD_S;
        if still {
            let k = (dt_s * (1.0 / MEAN_TAU_S)).min(1.0);
            self.mean_m_s2 += (raw_m_s2 - self.mean_m_s2) * k;
            self.still_s += dt_s;
        } else {
            // Moved (or the first step): start again from here.
            self.mean_m_s2 = raw_m_s2;
            self.still_s = f32::MIN_POSITIVE;
        }
    }

    /// Forget the mean (armed: not kept).
    pub fn reset(&mut self) {
        self.still_s = 0.0;
    }

    /// The offsets that make the mean read level, (0, 0, -g).
    pub fn level_offsets(&self) -> Result<Vec3, AccelCalError> {
        if self.still_s < STILL_FOR_S {
            return Err(AccelCalError::NotStill);
        }
        let o = self.mean_m_s2 + Vec3::new(0.0, 0.0, GRAVITY_M_S2);
        let within = |v: f32| v.abs() <= MAX_OFFSET_M_S2;
        if within(o.x) && within(o.y) && within(o.z) {
            Ok(o)
        } else {
            Err(AccelCalError::TooLarge)
        }
    }
}

impl Default for RestAccel {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STILL_RATE: Vec3 = Vec3::ZERO;

    fn run(r: &mut RestAccel, raw: Vec3, rate: Vec3, seconds: f32) {
        for _ in 0..(seconds * 10.0) as u32 {
            r.update(raw, rate, 0.1);
        }
    }

    #[test]
    fn a_level_board_with_offsets_gives_them_back() {
        let mut r = RestAccel::new();
        let offsets = Vec3::new(0.3, -0.2, 0.5);
        run(&mut r, Vec3::new(0.0, 0.0, -GRAVITY_M_S2) + offsets, STILL_RATE, 4.0);
        let got = r.level_offsets().unwrap();
        assert!((got - offsets).norm() < 1e-4, "{got:?}");
    }

    #[test]
    fn it_waits_for_three_seconds_at_rest_and_starts_again_when_moved() {
        let mut r = RestAccel::new();
        let level = Vec3::new(0.0, 0.0, -GRAVITY_M_S2);
        run(&mut r, level, STILL_RATE, 2.0);
        assert_eq!(r.level_offsets(), Err(AccelCalError::NotStill));
        run(&mut r, level, STILL_RATE, 1.5);
        assert!(r.level_offsets().is_ok());
        // Picked up and turned: not still, and the wait starts again.
        run(&mut r, level, Vec3::new(0.3, 0.0, 0.0), 0.5);
        assert_eq!(r.level_offsets(), Err(AccelCalError::NotStill));
        run(&mut r, level + Vec3::new(1.0, 0.0, 0.0), STILL_RATE, 0.1);
        run(&mut r, level, STILL_RATE, 2.0);
        assert_eq!(r.level_offsets(), Err(AccelCalError::NotStill));
    }

    #[test]
    fn a_tilted_board_is_refused() {
        let mut r = RestAccel::new();
        // 25 deg of roll: 4.1 m/s^2 on y, beyond the 3.5 m/s^2 an offset may be.
        let a = 25f32.to_radians();
        let raw = Vec3::new(0.0, GRAVITY_M_S2 * a.sin(), -GRAVITY_M_S2 * a.cos());
        run(&mut r, raw, STILL_RATE, 4.0);
        assert_eq!(r.level_offsets(), Err(AccelCalError::TooLarge));
    }
}
