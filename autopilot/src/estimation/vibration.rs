//! Vibration level of the accelerometer, as ArduPilot's VIBE reports it: per axis, the RMS of
//! the specific force about a 5 Hz low-pass of itself (the "floor"), the square smoothed at
//! 2 Hz (AP_InertialSensor's vibration filters). ArduPilot's documentation calls levels under
//! 30 m/s/s normal and above 60 a problem for the position and altitude hold; above
//! `HIGH_M_S2` held for `HIGH_S` this calls the vibration high. Samples beyond 15.5 g count
//! as clipping (ArduPilot's clipping threshold).
//!
//! The board sums the IMU between fast steps, so the level is made of two parts that add up
//! to ArduPilot's per-sample one: the spread of the samples within a step (their sum of
//! squares, one multiply-add per axis and sample) and the step means' distance from the
//! floor (one 5 Hz and one 2 Hz low-pass per axis and fast step). With one sample per step
//! (the board) the first part is zero and the level sees what the step means show.
//!
//! While it is high the position filter's acceleration process noise is raised to what the
//! vibration puts on the integrated specific force, so the baro and the GPS carry the height
//! and the position (ArduPilot's "Vibration compensation ON": its vertical estimate and
//! controller stop trusting the accelerometer).

// Without `imu_checks` only the empty stand-ins below are used.
#![cfg_attr(not(feature = "imu_checks"), allow(dead_code, unused_imports))]

use crate::math::Vec3;
use crate::math::{f, GRAVITY_M_S2};

/// ArduPilot's vibration floor and smoothing filters, Hz.
const FLOOR_HZ: f32 = 5.0;
const SMOOTH_HZ: f32 = 2.0;
/// The level, m/s/s, above which the vibration is high: under ArduPilot's 30 by the 2 Hz
/// smoothing's spread (white vibration of 30 m/s/s reads 30 +- 5, so a threshold of 30 would
/// see it above only half the time and never for a whole second).
pub const HIGH_M_S2: f32 = 25.0;
/// Time above `HIGH_M_S2` before the vibration counts as high, s.
const HIGH_S: f32 = 1.0;
/// Time under it before it counts as over, s (assumed: bursts come and go; several times the
/// onset so one quiet second in a burst does not hand the height back to the accelerometer).
const CLEAR_S: f32 = 5.0;
/// Clipping threshold, m/s/s (ArduPilot's: the MPU-6000 reads 16 g full scale).
const CLIP_M_S2: f32 = 15.5 * GRAVITY_M_S2;
/// The raised process noise as a multiple of what white vibration of the measured level adds.
/// Measured: 2 made the SITL's hover (one IMU sample per fast step there) sink to the ground
/// through the scenario's burst, where 0 and 1 lose 15 m; 6 brought the in-process hover
/// down on every seed; 1 and 2 fly the in-process scenario alike.
const NOISE_MARGIN: f32 = 1.0;

#[cfg(feature = "imu_checks")]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vibration {
    /// Squares of the samples since the last fast step, per axis.
    sq_sum: Vec3,
    /// 5 Hz low-pass of the fast-step means; `None` before the first step.
    floor: Option<Vec3>,
    /// 2 Hz low-pass of the squared distance from the floor, (m/s/s)^2 per axis.
    level_sq: Vec3,
    /// Samples beyond `CLIP_M_S2` on any axis.
    clipping: u32,
    /// Seconds the level has stayed above (positive) or below (negative) `HIGH_M_S2`.
    run_s: f32,
    high: bool,
    /// The sampling period of the last step (its duration over its samples), s.
    sample_dt_s: f32,
}

#[cfg(feature = "imu_checks")]
impl Vibration {
    pub const fn new() -> Self {
        Vibration {
            sq_sum: Vec3::ZERO,
            floor: None,
            level_sq: Vec3::ZERO,
            clipping: 0,
            run_s: 0.0,
            high: false,
            sample_dt_s: 0.0,
        }
    }

    /// One accelerometer sample (body, m/s/s).
    pub fn add_sample(&mut self, a: Vec3) {
        self.sq_sum += a.hadamard(a);
        if a.x.abs() > CLIP_M_S2 || a.y.abs() > CLIP_M_S2 || a.z.abs() > CLIP_M_S2 {
            self.clipping = self.clipping.saturating_add(1);
        }
    }

    /// One fast step: `mean` of its `n` samples over `dt_s`.
    pub fn step(&mut self, mean: Vec3, n: u16, dt_s: f32) {
        let inv = 1.0 / n.max(1) as f32;
        let spread = self.sq_sum * inv - mean.hadamard(mean);
        self.sq_sum = Vec3::ZERO;
        if dt_s <= 0.0 {
            return;
        }
        self.sample_dt_s = dt_s * inv;
        // About the floor before this step: at the 100 Hz fast rate a 5 Hz floor that already
        // holds the step would take a quarter of it out of the distance.
        let floor = self.floor.get_or_insert(mean);
        let d = mean - *floor;
        *floor += d * lpf_weight(FLOOR_HZ, dt_s);
        let pos = |x: f32| x.max(0.0);
        let x = d.hadamard(d) + Vec3::new(pos(spread.x), pos(spread.y), pos(spread.z));
        self.level_sq += (x - self.level_sq) * lpf_weight(SMOOTH_HZ, dt_s);
        let l = self.level_sq;
        let above = l.x.max(l.y).max(l.z) > HIGH_M_S2 * HIGH_M_S2;
        self.run_s = match (above, self.run_s > 0.0) {
            (true, true) | (false, false) => self.run_s + if above { dt_s } else { -dt_s },
            (true, false) => dt_s,
            (false, true) => -dt_s,
        };
        if self.run_s >= HIGH_S {
            self.high = true;
        } else if self.run_s <= -CLEAR_S {
            self.high = false;
        }
    }

    /// Vibration per axis (body x, y, z), m/s/s.
    pub fn level_m_s2(&self) -> [f32; 3] {
        let l = self.level_sq;
        [f::sqrtf(l.x), f::sqrtf(l.y), f::sqrtf(l.z)]
    }

    pub fn clipping(&self) -> u32 {
        self.clipping
    }

    /// Above `HIGH_M_S2` for `HIGH_S`, and not yet under it for `CLEAR_S`.
    pub fn high(&self) -> bool {
        self.high
    }

    /// The position filter's acceleration process noise while the vibration is high, m/s/s
    /// per sqrt(Hz): white noise of the largest axis's level at the sampling rate (sigma
    /// times the root of the sampling period), with `NOISE_MARGIN`; 0 (no floor) otherwise.
    pub fn accel_noise_floor(&self) -> f32 {
        if !self.high {
            return 0.0;
        }
        let l = self.level_sq;
        NOISE_MARGIN * f::sqrtf(l.x.max(l.y).max(l.z) * self.sample_dt_s)
    }
}

/// Without the `imu_checks` feature (the board): nothing measured, never high.
#[cfg(not(feature = "imu_checks"))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vibration;

#[cfg(not(feature = "imu_checks"))]
impl Vibration {
    pub const fn new() -> Self {
        Vibration
    }
    pub fn add_sample(&mut self, _a: Vec3) {}
    pub fn step(&mut self, _mean: Vec3, _n: u16, _dt_s: f32) {}
    pub fn level_m_s2(&self) -> [f32; 3] {
        [0.0; 3]
    }
    pub fn clipping(&self) -> u32 {
        0
    }
    pub fn high(&self) -> bool {
        false
    }
    pub fn accel_noise_floor(&self) -> f32 {
        0.0
    }
}

/// Weight of one step of a first-order low-pass with corner `hz` stepped every `dt_s`.
#[cfg(feature = "imu_checks")]
fn lpf_weight(hz: f32, dt_s: f32) -> f32 {
    let rc = 1.0 / (2.0 * core::f32::consts::PI * hz);
    dt_s / (dt_s + rc)
}

#[cfg(all(test, feature = "imu_checks"))]
mod tests {
    use super::*;

    /// A cheap deterministic noise in -1..1 (uniform: RMS 1/sqrt(3)).
    fn noise(i: &mut u32) -> f32 {
        *i = i.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (*i >> 8) as f32 / (1u32 << 23) as f32 - 1.0
    }

    /// `secs` of 400 Hz samples in 100 Hz steps, gravity plus uniform noise of `amp` on x.
    fn run(v: &mut Vibration, amp: f32, secs: f32, seed: &mut u32) {
        for _ in 0..(secs * 100.0) as u32 {
            let mut sum = Vec3::ZERO;
            for _ in 0..4 {
                let a = Vec3::new(amp * noise(seed), 0.1, -GRAVITY_M_S2);
                v.add_sample(a);
                sum += a;
            }
            v.step(sum * 0.25, 4, 0.01);
        }
    }

    #[test]
    fn level_is_the_rms_about_the_floor_and_high_needs_a_second_above_30() {
        let mut v = Vibration::new();
        let mut seed = 1;
        run(&mut v, 3.0, 5.0, &mut seed);
        let [x, y, z] = v.level_m_s2();
        // Uniform noise of 3: RMS 1.73 (the floor takes a little of it).
        assert!((x - 1.73).abs() < 0.3, "x {x}");
        assert!(y < 0.01 && z < 0.01, "y {y} z {z}");
        assert!(!v.high() && v.accel_noise_floor() == 0.0);
        // RMS 46 m/s/s: high after about a second (the 2 Hz smoothing, then HIGH_S).
        run(&mut v, 80.0, 0.9, &mut seed);
        assert!(!v.high(), "not yet");
        run(&mut v, 80.0, 1.0, &mut seed);
        assert!(v.high(), "level {:?}", v.level_m_s2());
        // 46 m/s/s at 400 Hz: 46 * sqrt(1/400) = 2.3.
        assert!((v.accel_noise_floor() - 2.3).abs() < 0.4, "{}", v.accel_noise_floor());
        // 80 m/s/s is under the clipping level; 16 g is not.
        assert_eq!(v.clipping(), 0);
        v.add_sample(Vec3::new(0.0, 0.0, -16.0 * GRAVITY_M_S2));
        assert_eq!(v.clipping(), 1);
        // Quiet again: still high for CLEAR_S, then over.
        run(&mut v, 0.5, 4.0, &mut seed);
        assert!(v.high());
        run(&mut v, 0.5, 2.0, &mut seed);
        assert!(!v.high());
    }

    #[test]
    fn one_sample_per_step_sees_the_step_means() {
        let mut v = Vibration::new();
        let mut seed = 7;
        for _ in 0..500 {
            let a = Vec3::new(0.0, 60.0 * noise(&mut seed), -GRAVITY_M_S2);
            v.add_sample(a);
            v.step(a, 1, 0.01);
        }
        // Uniform of 60: RMS 34.6 (and the floor's own 7 % on top), above the high level.
        let y = v.level_m_s2()[1];
        assert!(y > 28.0 && y < 44.0, "y {y}");
        assert!(v.high());
    }
}
