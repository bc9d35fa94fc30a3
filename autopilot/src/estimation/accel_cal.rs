//! The calibrations taken at rest, from the means of the raw accelerometer and gyro over
//! the last seconds the vehicle was still (PREFLIGHT_CALIBRATION):
//! - the accelerometer's level calibration, ArduPilot's "simple" one (param5 = 4): with the
//!   vehicle level and still, whatever the accelerometer reads beyond gravity, (0, 0, -g) in
//!   the body frame, is its offset (INS_ACCOFFS_*). One position, so the scale errors stay
//!   (the six-position calibration, `accel_six`, also finds those);
//! - the gyro calibration (param1 = 1): the gyro's mean at rest is its bias;
//! - the board-level trim (param5 = 2): the attitude the corrected accelerometer reads at rest
//!   is how the board sits in the airframe (AHRS_TRIM_X/Y).
//!
//! The means are kept while disarmed at the outer rate (a few operations per step) so that a
//! command is answered at once from the last seconds at rest, instead of holding a reply open.

use crate::math::{f, Vec3, GRAVITY_M_S2};
use crate::texts;

/// The mean's time constant, s: the MPU-6000's 0.004 g RMS noise averages to under 0.01 m/s^2.
const MEAN_TAU_S: f32 = 1.0;
/// At rest for at least this long (s) before the mean is taken: three time constants.
const STILL_FOR_S: f32 = 3.0 * MEAN_TAU_S;
/// Still: each outer step's specific force within this of the mean (m/s^2) and the raw gyro
/// within `STILL_RATE_RAD_S` of its mean (a hand holding the aircraft moves it by more). The
/// gyro's change, not its reading, because an uncalibrated gyro reads its bias at rest (an
/// MPU-6000 up to 20 deg/s); a steady turn about the vertical alone (a turntable) would pass.
const STILL_ACCEL_M_S2: f32 = 0.3;
const STILL_RATE_RAD_S: f32 = 0.05;
/// ArduPilot's limit on an accelerometer offset (INS_ACCOFFS_* range), m/s^2.
pub const MAX_OFFSET_M_S2: f32 = 3.5;
/// The MPU-6000's initial zero-rate tolerance, 20 deg/s, rad/s: a larger gyro bias is a
/// broken sensor or a vehicle that turned steadily.
pub const MAX_GYRO_BIAS_RAD_S: f32 = 0.35;
/// ArduPilot's limit on the board-level trim (AHRS_TRIM_* range, HAL_INS_TRIM_LIMIT_DEG 10), rad.
pub const MAX_TRIM_RAD: f32 = 0.1745;

/// Why a calibration was refused (the calibration in force is kept).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelCalError {
    /// Not at rest for `STILL_FOR_S` yet (too few samples at rest).
    NotStill,
    /// An offset past `MAX_OFFSET_M_S2`: not level, or a broken sensor.
    TooLarge,
    /// Armed: calibrating changes the attitude estimate.
    Armed,
    /// The gyro calibration: not at rest for `STILL_FOR_S` yet.
    GyroNotStill,
    /// A gyro bias past `MAX_GYRO_BIAS_RAD_S`.
    GyroTooLarge,
    /// A board-level trim past `MAX_TRIM_RAD`.
    TrimTooLarge,
}

impl AccelCalError {
    /// Moved or not yet still: try again (MAV_RESULT_TEMPORARILY_REJECTED); the others are
    /// FAILED.
    pub fn temporary(self) -> bool {
        matches!(self, AccelCalError::NotStill | AccelCalError::GyroNotStill)
    }
}

impl core::fmt::Display for AccelCalError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let t = match self {
            AccelCalError::NotStill => texts::ACCEL_CAL_NOT_STILL,
            AccelCalError::TooLarge => texts::ACCEL_CAL_TOO_LARGE,
            AccelCalError::Armed => texts::CAL_ARMED,
            AccelCalError::GyroNotStill => texts::GYRO_CAL_NOT_STILL,
            AccelCalError::GyroTooLarge => texts::GYRO_CAL_TOO_LARGE,
            AccelCalError::TrimTooLarge => texts::TRIM_TOO_LARGE,
        };
        t.fmt(f)
    }
}

/// The raw specific force's and the raw gyro's means while the vehicle is still.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestAccel {
    /// Specific force x, y, z (m/s^2), then gyro x, y, z (rad/s): one array so that the
    /// update is one loop (on the AVR each unrolled soft-float operation costs its call).
    mean: [f32; 6],
    still_s: f32,
}

impl RestAccel {
    pub const fn new() -> Self {
        RestAccel { mean: [0.0; 6], still_s: 0.0 }
    }

    /// One outer step: the mean raw specific force over it (before the offsets are taken off)
    /// and the raw gyro (before the bias is taken off).
    #[inline(never)]
    pub fn update(&mut self, raw_m_s2: Vec3, gyro_rad_s: Vec3, dt_s: f32) {
        let x = [raw_m_s2.x, raw_m_s2.y, raw_m_s2.z, gyro_rad_s.x, gyro_rad_s.y, gyro_rad_s.z];
        let mut dev = [0.0f32; 2];
        for (i, (&x, &m)) in x.iter().zip(&self.mean).enumerate() {
            dev[i / 3] += (x - m) * (x - m);
        }
        let still = self.still_s > 0.0
            && dev[0] < STILL_ACCEL_M_S2 * STILL_ACCEL_M_S2
            && dev[1] < STILL_RATE_RAD_S * STILL_RATE_RAD_S;
        let k = (dt_s * (1.0 / MEAN_TAU_S)).min(1.0);
        for (m, &x) in self.mean.iter_mut().zip(&x) {
            // Moved (or the first step): start again from here.
            *m = if still { *m + (x - *m) * k } else { x };
        }
        self.still_s = if still { self.still_s + dt_s } else { f32::MIN_POSITIVE };
    }

    /// How long the vehicle has been still, s.
    pub fn still_s(&self) -> f32 {
        self.still_s
    }

    /// At rest for `STILL_FOR_S`: the means are settled.
    pub fn settled(&self) -> bool {
        self.still_s >= STILL_FOR_S
    }

    /// The raw specific force's mean at rest, m/s^2 (`settled` first).
    pub fn accel_mean(&self) -> Vec3 {
        Vec3::new(self.mean[0], self.mean[1], self.mean[2])
    }

    /// The gyro's bias: its mean at rest, rad/s.
    pub fn gyro_bias(&self) -> Result<Vec3, AccelCalError> {
        if !self.settled() {
            return Err(AccelCalError::GyroNotStill);
        }
        let b = Vec3::new(self.mean[3], self.mean[4], self.mean[5]);
        let within = |v: f32| v.abs() <= MAX_GYRO_BIAS_RAD_S;
        if within(b.x) && within(b.y) && within(b.z) {
            Ok(b)
        } else {
            Err(AccelCalError::GyroTooLarge)
        }
    }

    /// Forget the mean (armed: not kept).
    pub fn reset(&mut self) {
        self.still_s = 0.0;
    }

    /// The offsets that make the mean read level, (0, 0, -g), with the z scale factor
    /// `scale_z` in force (INS_ACCSCAL_Z).
    pub fn level_offsets(&self, scale_z: f32) -> Result<Vec3, AccelCalError> {
        if !self.settled() {
            return Err(AccelCalError::NotStill);
        }
        let o = self.accel_mean() + Vec3::new(0.0, 0.0, GRAVITY_M_S2 / scale_z);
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

/// The board-level trim (AHRS_TRIM_X, AHRS_TRIM_Y, rad) from the corrected specific force at
/// rest: the roll and pitch the board reads, which become the airframe's level (ArduPilot's
/// `_calculate_trim`, the same formulas and limit).
pub fn level_trim(a_m_s2: Vec3) -> Result<(f32, f32), AccelCalError> {
    let roll = f::atan2f(-a_m_s2.y, -a_m_s2.z);
    let pitch = f::atan2f(a_m_s2.x, f::sqrtf(a_m_s2.y * a_m_s2.y + a_m_s2.z * a_m_s2.z));
    if roll.abs() <= MAX_TRIM_RAD && pitch.abs() <= MAX_TRIM_RAD {
        Ok((roll, pitch))
    } else {
        Err(AccelCalError::TrimTooLarge)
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
        let got = r.level_offsets(1.0).unwrap();
        assert!((got - offsets).norm() < 1e-4, "{got:?}");
    }

    #[test]
    fn it_waits_for_three_seconds_at_rest_and_starts_again_when_moved() {
        let mut r = RestAccel::new();
        let level = Vec3::new(0.0, 0.0, -GRAVITY_M_S2);
        run(&mut r, level, STILL_RATE, 2.0);
        assert_eq!(r.level_offsets(1.0), Err(AccelCalError::NotStill));
        run(&mut r, level, STILL_RATE, 1.5);
        assert!(r.level_offsets(1.0).is_ok());
        // Picked up and turned: not still, and the wait starts again.
        run(&mut r, level, Vec3::new(0.3, 0.0, 0.0), 0.5);
        assert_eq!(r.level_offsets(1.0), Err(AccelCalError::NotStill));
        run(&mut r, level + Vec3::new(1.0, 0.0, 0.0), STILL_RATE, 0.1);
        run(&mut r, level, STILL_RATE, 2.0);
        assert_eq!(r.level_offsets(1.0), Err(AccelCalError::NotStill));
    }

    #[test]
    fn the_gyro_mean_at_rest_is_its_bias_and_a_turn_restarts_it() {
        let mut r = RestAccel::new();
        let level = Vec3::new(0.0, 0.0, -GRAVITY_M_S2);
        let bias = Vec3::new(0.02, -0.3, 0.01);
        run(&mut r, level, bias, 2.0);
        assert_eq!(r.gyro_bias(), Err(AccelCalError::GyroNotStill));
        run(&mut r, level, bias, 1.5);
        assert!((r.gyro_bias().unwrap() - bias).norm() < 1e-5);
        run(&mut r, level, bias + Vec3::new(0.0, 0.0, 0.2), 0.1);
        assert_eq!(r.gyro_bias(), Err(AccelCalError::GyroNotStill));
        run(&mut r, level, Vec3::new(0.5, 0.0, 0.0), 4.0);
        assert_eq!(r.gyro_bias(), Err(AccelCalError::GyroTooLarge));
    }

    #[test]
    fn the_trim_is_the_boards_roll_and_pitch_within_ten_degrees() {
        let (roll, pitch) = (4f32.to_radians(), -6f32.to_radians());
        let g = GRAVITY_M_S2;
        let a = |roll: f32, pitch: f32| {
            Vec3::new(g * pitch.sin(), -g * roll.sin() * pitch.cos(), -g * roll.cos() * pitch.cos())
        };
        let (x, y) = level_trim(a(roll, pitch)).unwrap();
        assert!((x - roll).abs() < 1e-5 && (y - pitch).abs() < 1e-5, "{x} {y}");
        assert_eq!(level_trim(a(0.0, 11f32.to_radians())), Err(AccelCalError::TrimTooLarge));
        assert_eq!(level_trim(a(-11f32.to_radians(), 0.0)), Err(AccelCalError::TrimTooLarge));
    }

    #[test]
    fn a_tilted_board_is_refused() {
        let mut r = RestAccel::new();
        // 25 deg of roll: 4.1 m/s^2 on y, beyond the 3.5 m/s^2 an offset may be.
        let a = 25f32.to_radians();
        let raw = Vec3::new(0.0, GRAVITY_M_S2 * a.sin(), -GRAVITY_M_S2 * a.cos());
        run(&mut r, raw, STILL_RATE, 4.0);
        assert_eq!(r.level_offsets(1.0), Err(AccelCalError::TooLarge));
    }
}
