//! Gyro bias jumps (a knock, a temperature step): a bias the attitude filter has not learnt
//! tilts the estimate until the accelerometer's correction balances it (bias / kp: 10 deg for
//! 3 deg/s at AHRS_RP_P 0.3), and the nominal integral takes 15-20 s to learn it. ArduPilot's
//! EKF re-learns a bias that its innovations show quickly; here the filter's own tilt
//! correction is the innovation, judged only where nothing else moves it.
//!
//! Manoeuvres move it too: the GPS-derived acceleration the gravity reference is corrected
//! with lags the real one by its latency and low-pass, so turns, transitions and climbs read
//! a few degrees for a second or two. The check therefore judges only a steady hover: on the
//! rotors, with GPS, the reference under 1 m/s/s (the filter's own bias-learning gate), for
//! `STEADY_S`. (Not the body rates: a hover's attitude loop moves them by 10-20 deg/s all
//! the time, which does not disturb the reference.) There the correction, low-passed, above `JUMP_RAD`
//! is a bias jump: the gains are raised by `BOOST` (kp) and its square (ki, which keeps the
//! loop's damping and makes it `BOOST` times faster) until the correction has been back under
//! half the threshold for `SETTLED_S`.

// Without `imu_checks` only the empty stand-ins below are used.
#![cfg_attr(not(feature = "imu_checks"), allow(dead_code, unused_imports))]

use super::attitude::AttitudeGains;
use super::Estimator;
use super::Health;
use crate::math::Vec3;

/// Time the hover must be steady before the correction is judged, s (assumed: the reference
/// lag of a manoeuvre's end, 0.6 s, several times over).
const STEADY_S: f32 = 2.0;
/// Fastest hover judged, m/s over the ground: the rotors' drag (their H-force, about 0.03-0.1
/// m/s/s per m/s in the plant) and the wing's read as a tilt the accelerometer sees and the
/// GPS acceleration does not (2 m/s: under about 1 deg).
const SLOW_M_S: f32 = 2.0;
/// Fastest climb or descent judged, m/s: the plant's hover reads 2-4 deg of disagreement
/// climbing at 2 m/s and descending at 1.5 (the air through the wing and the rotors).
const SLOW_VERTICAL_M_S: f32 = 0.5;
/// Lowest height above home judged, m (clear of the gear's contact and the ground effect;
/// a touchdown leaves 3-4 deg for a few seconds).
const MIN_ALT_M: f32 = 3.0;
/// Time constant of the correction's low-pass, s: long enough to average out the hover's
/// wobble (5-7 deg at about 0.5 Hz in the plant's turbulence-free hover, which the lagging
/// GPS reference reads as 2-4 deg of disagreement in alternating directions), which a bias
/// does not do.
const ERR_TAU_S: f32 = 2.0;
/// Low-passed correction (sine of the tilt disagreement) that is a bias jump: 3 deg, a bias
/// of 1.6 deg/s held at kp 0.3. Judged as above, normal flights read up to 1.6 deg (the
/// hover of vtol-baro-jump before its fault; vtol-mission, vtol-stabilize and the
/// transitions less: tests/tests/sensor_faults.rs).
const JUMP_RAD: f32 = 0.052;
/// Gain factor while re-learning (assumed: 4 made the hover's attitude follow the lagging
/// GPS reference into a divergent wobble in the plant; 2 does not).
const BOOST: f32 = 2.0;
/// Time under half the threshold that ends the re-learning, s.
const SETTLED_S: f32 = 3.0;
/// Longest re-learning, s (assumed: a boosted loop settles in about 5 s; the hover may stop
/// being steady, which leaves the boost on only this long).
const MAX_S: f32 = 20.0;

#[cfg(feature = "imu_checks")]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GyroCheck {
    err_lp: Vec3,
    steady_s: f32,
    /// Re-learning for this long, s (0: not).
    relearn_s: f32,
    settled_s: f32,
    /// The largest low-passed correction judged, rad (for the scenarios' figures).
    peak_judged: f32,
    /// The bias step to apply once, from the correction at the detection (rad/s per rad of
    /// correction: the caller's kp).
    seed: Option<Vec3>,
}

/// What the check reads each fast step.
pub struct GyroCheckInput {
    /// The filter's tilt correction of the step (`None`: the accelerometer was not used).
    pub tilt_err: Option<Vec3>,
    /// On the rotors with GPS and a reference near gravity.
    pub hover_ref_ok: bool,
    pub dt_s: f32,
}

#[cfg(feature = "imu_checks")]
impl GyroCheck {
    pub const fn new() -> Self {
        GyroCheck {
            err_lp: Vec3::ZERO,
            steady_s: 0.0,
            relearn_s: 0.0,
            settled_s: 0.0,
            peak_judged: 0.0,
            seed: None,
        }
    }

    /// One fast step.
    pub fn update(&mut self, i: &GyroCheckInput) {
        let err = match i.tilt_err {
            Some(e) if i.hover_ref_ok => e,
            _ => {
                self.steady_s = 0.0;
                self.err_lp = Vec3::ZERO;
                self.tick_relearn(i.dt_s, false);
                return;
            }
        };
        self.steady_s += i.dt_s;
        self.err_lp += (err - self.err_lp) * (i.dt_s / (ERR_TAU_S + i.dt_s));
        if self.steady_s < STEADY_S {
            self.tick_relearn(i.dt_s, false);
            return;
        }
        let e2 = self.err_lp.norm_sq();
        if self.relearn_s == 0.0 {
            self.peak_judged = self.peak_judged.max(e2);
            if e2 > JUMP_RAD * JUMP_RAD {
                self.relearn_s = i.dt_s;
                self.settled_s = 0.0;
                self.seed = Some(self.err_lp);
                return;
            }
        }
        self.tick_relearn(i.dt_s, e2 < 0.25 * JUMP_RAD * JUMP_RAD);
    }

    fn tick_relearn(&mut self, dt_s: f32, settled: bool) {
        if self.relearn_s == 0.0 {
            return;
        }
        self.relearn_s += dt_s;
        self.settled_s = if settled { self.settled_s + dt_s } else { 0.0 };
        if self.settled_s >= SETTLED_S || self.relearn_s >= MAX_S {
            self.relearn_s = 0.0;
        }
    }

    /// The low-passed correction at a detection not yet taken: held against the bias the
    /// correction balances (kp times it is the unlearnt bias once the tilt has settled, less
    /// before), it is applied once.
    pub fn take_seed(&mut self) -> Option<Vec3> {
        self.seed.take()
    }

    /// A bias jump was seen and the filter is re-learning it.
    pub fn relearning(&self) -> bool {
        self.relearn_s > 0.0
    }

    /// The gain factors (kp, ki) to apply now.
    pub fn gain_factors(&self) -> (f32, f32) {
        if self.relearning() {
            (BOOST, BOOST * BOOST)
        } else {
            (1.0, 1.0)
        }
    }

    /// The largest low-passed correction judged outside a re-learning, rad (the sine of the
    /// disagreement): how near normal flight came to the threshold.
    pub fn peak_judged_rad(&self) -> f32 {
        crate::math::f::sqrtf(self.peak_judged)
    }
}

/// Without the `imu_checks` feature (the board): never judged, never re-learning.
#[cfg(not(feature = "imu_checks"))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GyroCheck;

#[cfg(not(feature = "imu_checks"))]
impl GyroCheck {
    pub const fn new() -> Self {
        GyroCheck
    }
    pub fn relearning(&self) -> bool {
        false
    }
    pub fn peak_judged_rad(&self) -> f32 {
        0.0
    }
}

#[cfg(not(feature = "imu_checks"))]
impl Estimator {
    pub(super) fn check_gyro(&mut self, gains: AttitudeGains, _dt_s: f32) -> AttitudeGains {
        gains
    }
}

#[cfg(feature = "imu_checks")]
impl Estimator {
    /// The check's step before the attitude filter's (it judges the last step's
    /// correction); `gains` raised while re-learning.
    pub(super) fn check_gyro(&mut self, gains: AttitudeGains, dt_s: f32) -> AttitudeGains {
        let v = self.est.vel_ned_m_s;
        let hover_ref_ok = !self.forward_flight
            && self.est.health.has(Health::GPS)
            && v.x * v.x + v.y * v.y < SLOW_M_S * SLOW_M_S
            && v.z.abs() < SLOW_VERTICAL_M_S
            && self.est.alt_rel_m > MIN_ALT_M
            && self.att.reference_near_gravity()
            && !self.vibration.high();
        self.gyro_check.update(&GyroCheckInput {
            tilt_err: self.att.tilt_error(),
            hover_ref_ok,
            dt_s,
        });
        if let Some(e) = self.gyro_check.take_seed() {
            // The integrator moves the bias against the correction (attitude.rs).
            self.att.adjust_gyro_bias(e * -gains.kp_tilt);
        }
        let (kp, ki) = self.gyro_check.gain_factors();
        // Both proportional gains: the integral serves the heading too, whose loop would
        // otherwise be left with a quarter of its damping.
        AttitudeGains {
            kp_tilt: gains.kp_tilt * kp,
            kp_yaw: gains.kp_yaw * kp,
            ki_bias: gains.ki_bias * ki,
        }
    }
}

#[cfg(all(test, feature = "imu_checks"))]
mod tests {
    use super::*;

    fn step(c: &mut GyroCheck, err_rad: f32, ok: bool) {
        c.update(&GyroCheckInput {
            tilt_err: Some(Vec3::new(err_rad, 0.0, 0.0)),
            hover_ref_ok: ok,
            dt_s: 0.01,
        });
    }

    #[test]
    fn a_held_disagreement_in_a_steady_hover_starts_a_relearning_that_ends_when_settled() {
        let mut c = GyroCheck::new();
        // 1 deg for a while: normal.
        for _ in 0..1500 {
            step(&mut c, 0.017, true);
        }
        assert!(!c.relearning());
        assert!((c.peak_judged_rad() - 0.017).abs() < 0.001, "{}", c.peak_judged_rad());
        // 11 deg, but manoeuvring (the reference far from gravity) every other second.
        for i in 0..1100 {
            step(&mut c, 0.2, i % 200 >= 100);
        }
        assert!(!c.relearning());
        // 11 deg in a steady hover: judged once steady for STEADY_S.
        for _ in 0..190 {
            step(&mut c, 0.2, true);
        }
        assert!(!c.relearning(), "not steady long enough yet");
        for _ in 0..20 {
            step(&mut c, 0.2, true);
        }
        assert!(c.relearning());
        assert_eq!(c.gain_factors(), (BOOST, BOOST * BOOST));
        let seed = c.take_seed().expect("a bias step to apply");
        assert!(seed.x > JUMP_RAD && c.take_seed().is_none(), "{seed:?}");
        // Back to agreement: ends SETTLED_S after the low-pass has decayed under half the
        // threshold (about 3.2 s from 0.13 rad with 2 s).
        for _ in 0..500 {
            step(&mut c, 0.0, true);
        }
        assert!(c.relearning());
        for _ in 0..200 {
            step(&mut c, 0.0, true);
        }
        assert!(!c.relearning());
        assert_eq!(c.gain_factors(), (1.0, 1.0));
    }

    #[test]
    fn relearning_stops_after_max_s_even_if_the_hover_stops_being_steady() {
        let mut c = GyroCheck::new();
        for _ in 0..300 {
            step(&mut c, 0.2, true);
        }
        assert!(c.relearning());
        for _ in 0..(MAX_S * 100.0) as u32 {
            step(&mut c, 0.2, false);
        }
        assert!(!c.relearning());
    }
}
