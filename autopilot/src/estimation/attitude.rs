//! Attitude: a Mahony-class complementary filter on the quaternion (gyro integration, corrected
//! towards the accelerometer's gravity direction and the magnetometer's heading, with gyro
//! bias estimation). Chosen over an EKF because its fast-loop cost (about 120 float operations,
//! no square root, no division) fits the ATmega2560's 100 Hz budget.
//!
//! - Gravity: the estimated body "down" vector is turned towards the measured one
//!   (`omega += kp * (d_meas x d_est)`), only while the specific force is near 1 g. A hovering
//!   multicopter's accelerometer reads the thrust direction, not gravity, whenever it
//!   accelerates horizontally, so the reference is aided (as ArduPilot's DCM does): the caller
//!   supplies the kinematic acceleration (from GPS velocity; in forward flight the turn's
//!   centripetal part from the airspeed and the yaw rate, see `Estimator::turn_model`) and the
//!   reference becomes the direction of (g - a) instead of g.
//! - Heading: each magnetometer sample gives the yaw error of the estimate (one atan2 at the
//!   magnetometer rate); the fast loop applies it about the earth's vertical, so the mag never
//!   tilts the attitude.
//! - Bias: both corrections feed an integrator that is the gyro bias estimate.
//! - Start: aligned from the first accelerometer and magnetometer samples, then several times
//!   the nominal gains for `BOOST_S` so a poor start converges quickly.
//! - After an IMU gap (the IMU failsafe): `restart_convergence`, raised gains from the held
//!   estimate, the heading on the gyro alone for those seconds.
//! - Rate: the gyro is integrated every fast step; the corrections are worked out every
//!   `CORRECTION_PERIOD_S` (every 4th step at 100 Hz) from the accelerometer's mean over
//!   those steps, and held as a rate until the next. Their loops are slow (AHRS_RP_P 0.3 1/s,
//!   a 0.05 Hz corner), so 25 Hz changes nothing a flight can see, and the fast step on the
//!   ATmega2560 saves about 40 of its soft-float multiplications in three steps of four
//!   (firmware/README.md, "Where the CPU goes"). The quaternion is renormalised at the same
//!   steps.

use crate::math::f;

use crate::math::{wrap_pi, Quat, Vec3, GRAVITY_M_S2};
use crate::types::time::Micros;

/// Seconds after alignment with boosted gains (on the ground, before flight).
const BOOST_S: f32 = 3.0;
/// Gain multiplier during the boost (assumed: converges a 30 deg error in about 2 s).
const BOOST_GAIN: f32 = 5.0;
/// The corrections are worked out once at least this much time has passed since the last
/// (4 steps at 100 Hz with their jitter, 2 at 50 Hz), s. Gains stay per second: the
/// correction is a rate applied at every step, the bias moves by the time since the last.
const CORRECTION_PERIOD_S: f32 = 0.035;
/// A magnetometer heading error older than this is no longer applied, us.
const MAG_STALE_US: u64 = 500_000;
/// Accelerometer use band: |f|^2 within these fractions of g^2 (rejects manoeuvres, free fall).
const ACC_BAND_LO: f32 = 0.64;
const ACC_BAND_HI: f32 = 1.44;
/// The upper band while converging again after an IMU gap: the climb out of the fall reads
/// up to 1.5 g (the rotors' full thrust for the airframe's weight).
const REGAIN_BAND_HI: f32 = 2.25;
/// Gain multiplier while converging again after an IMU gap, for `BOOST_S` (assumed; over
/// vtol-imu-loss seeds 1-40: 1 left the hover again after up to 13.8 s, 2.5 after 8.4 s; the
/// start-up's 5 follows the lagging GPS acceleration reference into errors of its own).
const REGAIN_GAIN: f32 = 2.5;
/// Tilt disagreement (rad, filtered) under which the attitude first counts as converged
/// (about 3 deg: still on the ground, the accelerometer sees only gravity).
const CONVERGED_RAD: f32 = 0.05;
/// Once converged, the attitude stays healthy until the filtered disagreement passes this
/// (0.5 rad, ArduPilot DCM's `healthy()` bound on its roll-pitch error). Manoeuvres in
/// cruise (turn entries, the GPS-derived acceleration reference lagging by its latency) reach
/// 10-20 deg for a moment without the estimate being wrong; a single threshold made the
/// health bit, and the ground station's "attitude converged" text, flap in every turn.
const UNHEALTHY_RAD: f32 = 0.5;
/// The tilt correction still learns gyro bias only while the kinematic-acceleration
/// reference is below this fraction of g (about 1 m/s^2). A large reference carries the
/// errors of its sources (the turn model's sideslip and airspeed error, the GPS part's lag in
/// along-track and vertical acceleration): when the reference was the lagging GPS difference
/// alone, learning from it in turns left 0.6 deg/s of pitch bias after one loiter (true bias
/// 0.1 deg/s RMS), which then tilts a gyro-held hover after a GPS loss by 5 deg in 10 s.
const BIAS_REF_MAX: f32 = 0.1;

/// One fast-loop step of IMU data: the mean of the samples since the last step.
/// (Inputs travel in small structs by reference: the AVR backend mis-reads stack-passed
/// arguments beyond 18 bytes, see the firmware notes.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuStep {
    pub gyro_rad_s: Vec3,
    pub accel_m_s2: Vec3,
    pub dt_s: f32,
}

/// Filter gains (from AHRS_RP_P, AHRS_YAW_P, AHRS_GYRO_KI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeGains {
    pub kp_tilt: f32,
    pub kp_yaw: f32,
    pub ki_bias: f32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AttitudeFilter {
    q: Quat,
    gyro_bias: Vec3,
    /// Bias-corrected body rate of the last step.
    rate: Vec3,
    yaw_err_rad: f32,
    yaw_err_at: Option<Micros>,
    aligned: bool,
    since_align_s: f32,
    /// Low-passed squared tilt disagreement between accelerometer and estimate (sin^2 of
    /// the angle, ~rad^2).
    tilt_err_lp: f32,
    /// Converged once, and not since disagreeing by more than `UNHEALTHY_RAD`.
    healthy: bool,
    /// Earth-frame direction the accelerometer should read as "down": (g - a) / g.
    down_ref_ned: Vec3,
    /// The reference is near plain gravity (`BIAS_REF_MAX`): the gyro bias may learn from it.
    bias_learn: bool,
    /// No tilt reference at all (dead reckoning without GPS): the tilt follows the gyros.
    gyro_only: bool,
    /// The last correction's tilt error (measured down x reference down, body frame), `None`
    /// when the accelerometer was not used.
    tilt_err: Option<Vec3>,
    /// The correction rate (tilt and heading, body frame, rad/s) worked out at the last
    /// correction step, added to the gyro at every step until the next.
    corr_rad_s: Vec3,
    /// Accelerometer sum, step count and time since the last correction.
    accel_sum: Vec3,
    accel_steps: u8,
    since_corr_s: f32,
    /// Converging again after an IMU gap (`restart_convergence`), for `BOOST_S`: the tilt
    /// with the boost, the heading on the gyro alone.
    regaining: bool,
}

impl AttitudeFilter {
    pub const fn new() -> Self {
        AttitudeFilter {
            q: Quat::IDENTITY,
            gyro_bias: Vec3::ZERO,
            rate: Vec3::ZERO,
            yaw_err_rad: 0.0,
            yaw_err_at: None,
            aligned: false,
            since_align_s: 0.0,
            tilt_err_lp: 1.0,
            healthy: false,
            down_ref_ned: Vec3::new(0.0, 0.0, 1.0),
            bias_learn: true,
            gyro_only: false,
            tilt_err: None,
            corr_rad_s: Vec3::ZERO,
            accel_sum: Vec3::ZERO,
            accel_steps: 0,
            since_corr_s: 0.0,
            regaining: false,
        }
    }

    /// The kinematic acceleration of the vehicle (NED, m/s^2, from GPS velocity), or zero
    /// when unknown: the accelerometer then reads (g - a) rotated into the body.
    pub fn set_kinematic_accel(&mut self, accel_ned_m_s2: Vec3) {
        let k = 1.0 / GRAVITY_M_S2;
        self.down_ref_ned =
            Vec3::new(-accel_ned_m_s2.x * k, -accel_ned_m_s2.y * k, 1.0 - accel_ned_m_s2.z * k);
        self.bias_learn = accel_ned_m_s2.norm_sq() * (k * k) < BIAS_REF_MAX * BIAS_REF_MAX;
    }

    /// Hold the tilt on the gyros alone (true) or use the accelerometer against the
    /// kinematic-acceleration reference (false). A hover without GPS that is braking or
    /// drifting reads the thrust axis as "down", not gravity (see the module notes).
    pub fn set_gyro_only(&mut self, on: bool) {
        self.gyro_only = on;
    }

    pub fn attitude(&self) -> Quat {
        self.q
    }

    pub fn rate_rad_s(&self) -> Vec3 {
        self.rate
    }

    pub fn gyro_bias(&self) -> Vec3 {
        self.gyro_bias
    }

    /// The last correction's tilt error (sine of the disagreement about each body axis), or
    /// `None` if the accelerometer was outside its band or not used. Held between the
    /// correction steps (`CORRECTION_PERIOD_S`).
    pub fn tilt_error(&self) -> Option<Vec3> {
        self.tilt_err
    }

    /// The earth-frame direction the accelerometer is taken to read as "down", (g - a) / g.
    pub fn down_reference(&self) -> Vec3 {
        self.down_ref_ned
    }

    /// The kinematic-acceleration reference is near plain gravity (`BIAS_REF_MAX`).
    pub fn reference_near_gravity(&self) -> bool {
        self.bias_learn
    }

    /// Move the gyro bias estimate by `delta`, rad/s (a bias jump seen by
    /// [`super::gyro_check`]).
    pub fn adjust_gyro_bias(&mut self, delta: Vec3) {
        self.gyro_bias += delta;
    }

    pub fn aligned(&self) -> bool {
        self.aligned
    }

    /// True once aligned, past the start-up boost's first seconds and agreeing with gravity
    /// within `CONVERGED_RAD`; from then on until the disagreement passes `UNHEALTHY_RAD`.
    pub fn converged(&self) -> bool {
        self.healthy
    }

    /// Align from one accelerometer sample (roll, pitch) and optionally the magnetometer (yaw).
    pub fn align(&mut self, accel_m_s2: Vec3, mag_body: Option<Vec3>, declination_rad: f32) {
        let f = accel_m_s2;
        let roll = f::atan2f(-f.y, -f.z);
        let pitch = f::atan2f(f.x, f::sqrtf(f.y * f.y + f.z * f.z));
        let level = Quat::from_euler(roll, pitch, 0.0);
        let yaw = match mag_body {
            Some(m) => {
                let h = level.rotate(m);
                f::atan2f(-h.y, h.x) + declination_rad
            }
            None => 0.0,
        };
        self.set_attitude(Quat::from_euler(roll, pitch, wrap_pi(yaw)));
    }

    /// Force the attitude (tests start from a wrong one; a shell could restore one).
    pub fn set_attitude(&mut self, q: Quat) {
        self.q = q.normalized();
        self.aligned = true;
        self.tilt_err_lp = 1.0;
        self.healthy = false;
        self.restart_correction();
    }

    /// The correction starts again from nothing, as just aligned.
    fn restart_correction(&mut self) {
        self.since_align_s = 0.0;
        self.corr_rad_s = Vec3::ZERO;
        self.accel_sum = Vec3::ZERO;
        self.accel_steps = 0;
        self.since_corr_s = 0.0;
    }

    /// The IMU is back after a gap: the attitude was not integrated meanwhile and is off by
    /// whatever the vehicle turned. Converge again, from the held estimate, with the gains
    /// raised (`REGAIN_GAIN` for `BOOST_S`): the accelerometer of a vehicle falling with its
    /// motors off reads drag, not gravity, so it cannot align the tilt at once; the raised
    /// correction does it once the rotors carry the weight again, against a reference whose
    /// vertical part comes from the measured magnitude (see `correct`). The compass is left out
    /// meanwhile: its heading is worked out through the estimated tilt, and with the earth
    /// field about 64 deg below the horizontal a 20 deg tilt error reads as tens of degrees
    /// of heading error (vtol-imu-loss seed 6: the heading pulled 30 deg the wrong way); the
    /// gyro holds the heading for those seconds.
    pub fn restart_convergence(&mut self) {
        if self.aligned {
            self.regaining = true;
            self.restart_correction();
        }
    }

    /// Heading error from one magnetometer sample (body frame, any units).
    pub fn handle_mag(&mut self, now: Micros, mag_body: Vec3, declination_rad: f32) {
        if !self.aligned {
            return;
        }
        let h = self.q.rotate(mag_body);
        if h.x * h.x + h.y * h.y < 1e-12 {
            return;
        }
        // Estimate yawed too far by d puts the earth-frame field at (declination + d).
        self.yaw_err_rad = wrap_pi(f::atan2f(h.y, h.x) - declination_rad);
        self.yaw_err_at = Some(now);
    }

    /// Heading error from a heading measured another way (the GPS course in forward flight
    /// when the compass is out), rad.
    pub fn handle_heading(&mut self, now: Micros, yaw_rad: f32) {
        if !self.aligned {
            return;
        }
        self.yaw_err_rad = wrap_pi(self.q.to_euler().z - yaw_rad);
        self.yaw_err_at = Some(now);
    }

    /// One fast-loop step with the IMU average over the step: the gyro integrated, and every
    /// `CORRECTION_PERIOD_S` the corrections worked out anew.
    pub fn update(&mut self, now: Micros, s: &ImuStep, g: &AttitudeGains) {
        let (gyro, dt_s) = (s.gyro_rad_s, s.dt_s);
        if !self.aligned || dt_s <= 0.0 {
            return;
        }
        self.since_align_s += dt_s;
        self.accel_sum += s.accel_m_s2;
        self.accel_steps = self.accel_steps.saturating_add(1);
        self.since_corr_s += dt_s;
        if self.since_corr_s >= CORRECTION_PERIOD_S {
            self.q = self.q.renormalized();
            self.correct(now, g);
        }
        self.rate = gyro - self.gyro_bias;
        self.q = self.q.integrate_unnormalized(self.rate + self.corr_rad_s, dt_s);
    }

    /// The tilt and heading corrections from the accelerometer's mean since the last
    /// correction and the latest heading error; the gyro bias moved by them over that time.
    fn correct(&mut self, now: Micros, g: &AttitudeGains) {
        let n = self.accel_steps;
        let span_s = self.since_corr_s;
        let accel = self.accel_sum.mean_of(u16::from(n));
        self.accel_sum = Vec3::ZERO;
        self.accel_steps = 0;
        self.since_corr_s = 0.0;
        let boost = if self.since_align_s >= BOOST_S {
            1.0
        } else if self.regaining {
            REGAIN_GAIN
        } else {
            BOOST_GAIN
        };
        let g2 = GRAVITY_M_S2 * GRAVITY_M_S2;
        let f2 = accel.norm_sq();
        let regaining = self.regaining;
        let mut down_ref = self.down_ref_ned;
        let mut band_hi = ACC_BAND_HI;
        if regaining {
            self.regaining = self.since_align_s < BOOST_S;
            // Out of the fall the vertical part of the GPS-derived reference lags by most of
            // a g (a reference of (0, 0, 0.2) with 1 m/s/s sideways reads as a 30 deg tilt),
            // and the climb reads 1.1-1.5 g: the reference's vertical part is taken from the
            // measured magnitude instead, its horizontal part from the GPS as usual.
            let h2 = down_ref.x * down_ref.x + down_ref.y * down_ref.y;
            down_ref.z = f::sqrtf((f2 * (1.0 / g2) - h2).max(0.0));
            band_hi = REGAIN_BAND_HI;
        }
        let (d_ref, d_est) = self.q.to_body_with_down(down_ref);
        let mut corr = Vec3::ZERO;
        let mut bias_err = Vec3::ZERO;
        #[cfg(feature = "imu_checks")]
        {
            self.tilt_err = None;
        }

        if !self.gyro_only && f2 > ACC_BAND_LO * g2 && f2 < band_hi * g2 {
            // Measured down = -f / g (a division-free normalisation, good inside the band).
            let d_meas = accel * (-1.0 / GRAVITY_M_S2);
            let e = d_meas.cross(d_ref);
            #[cfg(feature = "imu_checks")]
            {
                self.tilt_err = Some(e);
            }
            corr += e * (g.kp_tilt * boost);
            if self.bias_learn {
                bias_err += e;
            }
            let e_mag = e.norm_sq();
            // Filtered |e|^2 ~ sin^2(tilt error): cheap convergence monitor, 0.02 a fast step.
            let w = if n == 4 { 0.08 } else { 0.02 * n as f32 };
            self.tilt_err_lp += w * (e_mag - self.tilt_err_lp);
            self.healthy = if self.healthy {
                self.tilt_err_lp < UNHEALTHY_RAD * UNHEALTHY_RAD
            } else {
                self.since_align_s > 2.0 && self.tilt_err_lp < CONVERGED_RAD * CONVERGED_RAD
            };
        }
        if regaining {
            // The heading stays on the gyro (`restart_convergence`).
        } else if let Some(at) = self.yaw_err_at {
            if now.since(at) < MAG_STALE_US {
                let e = d_est * (-self.yaw_err_rad);
                corr += e * (g.kp_yaw * boost);
                bias_err += e;
            }
        }
        self.gyro_bias -= bias_err * (g.ki_bias * span_s);
        self.corr_rad_s = corr;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::DEG_TO_RAD;

    const G: AttitudeGains = AttitudeGains { kp_tilt: 0.3, kp_yaw: 0.3, ki_bias: 0.02 };

    /// Sensor readings of a stationary vehicle at `truth`, earth field pointing north and down.
    fn readings(truth: Quat) -> (Vec3, Vec3) {
        let accel = truth.rotate_inv(Vec3::new(0.0, 0.0, -GRAVITY_M_S2));
        let mag = truth.rotate_inv(Vec3::new(0.21, 0.0, 0.43));
        (accel, mag)
    }

    fn angle_between(a: Quat, b: Quat) -> f32 {
        a.error_to(b).norm()
    }

    #[test]
    fn align_recovers_attitude_from_accel_and_mag() {
        let truth = Quat::from_euler(0.2, -0.3, 2.0);
        let (a, m) = readings(truth);
        let mut f = AttitudeFilter::new();
        f.align(a, Some(m), 0.0);
        assert!(angle_between(f.attitude(), truth) < 1e-3);
    }

    #[test]
    fn converges_from_a_wrong_attitude_and_learns_gyro_bias() {
        let truth = Quat::from_euler(5.0 * DEG_TO_RAD, -3.0 * DEG_TO_RAD, 1.0);
        let (a, m) = readings(truth);
        let bias = Vec3::new(0.01, -0.02, 0.015);
        let mut f = AttitudeFilter::new();
        // 40 deg off in roll and 60 deg off in yaw.
        f.set_attitude(Quat::from_euler(45.0 * DEG_TO_RAD, -3.0 * DEG_TO_RAD, 2.0));
        let mut t = Micros(0);
        for _ in 0..(60 * 100) {
            t = t.plus_us(10_000);
            f.handle_mag(t, m, 0.0);
            f.update(t, &ImuStep { gyro_rad_s: bias, accel_m_s2: a, dt_s: 0.01 }, &G);
        }
        let err = angle_between(f.attitude(), truth);
        assert!(err < 1.0 * DEG_TO_RAD, "attitude error {} deg", err / DEG_TO_RAD);
        assert!((f.gyro_bias() - bias).norm() < 0.003, "bias {:?}", f.gyro_bias());
        assert!(f.converged());
    }

    /// Feed `secs` of stationary readings as if the vehicle were at `truth`.
    fn feed(f: &mut AttitudeFilter, t: &mut Micros, truth: Quat, secs: u32, g: &AttitudeGains) {
        let (a, _) = readings(truth);
        for _ in 0..secs * 100 {
            *t = t.plus_us(10_000);
            f.update(*t, &ImuStep { gyro_rad_s: Vec3::ZERO, accel_m_s2: a, dt_s: 0.01 }, g);
        }
    }

    #[test]
    fn health_has_hysteresis_so_manoeuvres_do_not_flap_it() {
        let level = Quat::IDENTITY;
        let mut f = AttitudeFilter::new();
        let mut t = Micros(0);
        f.set_attitude(Quat::from_euler(8.0 * DEG_TO_RAD, 0.0, 0.0));
        // No correction: the disagreement stays what the readings say.
        let frozen = AttitudeGains { kp_tilt: 0.0, kp_yaw: 0.0, ki_bias: 0.0 };
        feed(&mut f, &mut t, level, 5, &frozen);
        assert!(!f.converged(), "8 deg off is not converged (3 deg bound)");
        feed(&mut f, &mut t, level, 20, &G);
        assert!(f.converged(), "converges with the tilt gain on");
        // A 15 deg disagreement (a turn entry with a lagging reference) keeps it healthy.
        let banked = Quat::from_euler(15.0 * DEG_TO_RAD, 0.0, 0.0);
        feed(&mut f, &mut t, banked, 3, &frozen);
        assert!(f.converged(), "15 deg for 3 s must not clear the health bit");
        // 40 deg held (a wrong estimate) clears it; agreement again brings it back.
        let far = Quat::from_euler(40.0 * DEG_TO_RAD, 0.0, 0.0);
        feed(&mut f, &mut t, far, 3, &frozen);
        assert!(!f.converged(), "40 deg off for 3 s is unhealthy");
        let now_estimated = f.attitude();
        feed(&mut f, &mut t, now_estimated, 3, &frozen);
        assert!(f.converged(), "healthy again once the readings agree within 3 deg");
    }

    #[test]
    fn after_an_imu_gap_the_tilt_converges_again_in_the_climb_and_the_compass_waits() {
        // Climbing out at 1.3 g, rolled 20 deg during a gap the filter did not see.
        let truth = Quat::from_euler(20.0 * DEG_TO_RAD, 0.0, 0.0);
        let (a, m) = readings(truth);
        let climb = ImuStep { gyro_rad_s: Vec3::ZERO, accel_m_s2: a * 1.3, dt_s: 0.01 };
        let run = |restart: bool| {
            let mut f = AttitudeFilter::new();
            let mut t = Micros(0);
            f.set_attitude(Quat::IDENTITY);
            feed(&mut f, &mut t, Quat::IDENTITY, 5, &G);
            if restart {
                f.restart_convergence();
            }
            let mut yaw_max: f32 = 0.0;
            for _ in 0..250 {
                t = t.plus_us(10_000);
                f.handle_mag(t, m, 0.0);
                f.update(t, &climb, &G);
                yaw_max = yaw_max.max(f.attitude().to_euler().z.abs());
            }
            (angle_between(f.attitude(), truth), yaw_max)
        };
        let (err, yaw_max) = run(true);
        assert!(err < 3.0 * DEG_TO_RAD, "regained to {} deg", err / DEG_TO_RAD);
        // The heading through the wrong tilt would be pulled; it stays on the gyro.
        assert!(yaw_max < 0.1 * DEG_TO_RAD, "heading moved {} deg", yaw_max / DEG_TO_RAD);
        // Without the restart 1.3 g is outside the band: the error stays.
        let (err, _) = run(false);
        assert!(err > 15.0 * DEG_TO_RAD, "{} deg", err / DEG_TO_RAD);
    }

    #[test]
    fn gyro_only_ignores_the_accelerometer_and_a_large_reference_stops_bias_learning() {
        let mut f = AttitudeFilter::new();
        let mut t = Micros(0);
        f.set_attitude(Quat::IDENTITY);
        feed(&mut f, &mut t, Quat::IDENTITY, 5, &G);
        // Braking without GPS: the accelerometer reads a 10 deg pitch that is not gravity.
        let brake = Quat::from_euler(0.0, 10.0 * DEG_TO_RAD, 0.0);
        f.set_gyro_only(true);
        feed(&mut f, &mut t, brake, 3, &G);
        assert!(angle_between(f.attitude(), Quat::IDENTITY) < 1e-4, "held on the gyros");
        f.set_gyro_only(false);
        // A 2 m/s^2 reference (a fixed-wing turn) that disagrees: the tilt moves, the bias not.
        f.set_kinematic_accel(Vec3::new(2.0, 0.0, 0.0));
        let b0 = f.gyro_bias();
        feed(&mut f, &mut t, brake, 3, &G);
        assert!(angle_between(f.attitude(), Quat::IDENTITY) > 0.3 * DEG_TO_RAD);
        assert!((f.gyro_bias() - b0).norm() < 1e-6, "bias {:?}", f.gyro_bias());
        // Back to plain gravity: it learns again.
        f.set_kinematic_accel(Vec3::ZERO);
        feed(&mut f, &mut t, brake, 3, &G);
        assert!((f.gyro_bias() - b0).norm() > 1e-4);
    }
}
