//! Horizontal velocity without GPS, for a few seconds: seeded from the airspeed along the
//! heading while the pitot can be trusted (no wind known, so "ground" velocity is the air
//! velocity), then integrated from the accelerometer rotated to NED.
//!
//! Why: after a back transition without GPS the brake ends at Q_LOIT_SPEED and the hover has
//! no velocity to stop on; holding level let the aircraft coast on at 5 m/s (drag alone brakes
//! it) and touch down at 7-12 m/s. With this velocity the hover loops brake to rest first.
//! It is only trusted for `DR_MAX_S` after the last seed: the accelerometer bias (0.05 m/s^2,
//! the plant's assumed 1 sigma, plant/airframes/pacflyer.toml) and a 0.5 deg tilt error (0.09 m/s^2) give about 1 m/s after 8 s.
//!
//! In the hover a rotor-drag velocity ([`DeadReckoning::correct`], from the estimator's drag
//! model) corrects it for as long as it lasts: a complementary filter, the accelerometer's
//! integral for the fast part and the drag velocity for the slow one, with an integral term
//! that learns the constant part of the acceleration error (a tilt error of the estimate, the
//! residual accelerometer bias), so that it leaves no steady velocity error.

use crate::math::Vec3;

/// How long the integrated velocity is trusted after the last airspeed seed, s (error budget
/// above: 0.14 m/s^2 for 8 s is about 1 m/s; the brake from Q_LOIT_SPEED takes 3-5 s).
pub const DR_MAX_S: f32 = 8.0;

/// Gain of the drag velocity on the estimate, 1/s, and of its integral on the learnt
/// acceleration error, 1/s^2 (assumed: a critically damped pair at about 0.3 rad/s, slower
/// than the hover's velocity loop, so the drag velocity's noise, 0.7 m/s per outer step from
/// the accelerometer's 0.02 m/s^2, averages to about 0.05 m/s).
const DRAG_K: f32 = 0.6;
const DRAG_KI: f32 = 0.09;
/// Fastest velocity at which the integral learns, m/s (assumed: in a brake from 5 m/s the
/// drag model, fitted in the steady hover, is off by a few tenths of a m/s, and an
/// acceleration error learnt then stays for the rest of the descent).
const DRAG_KI_MAX_M_S: f32 = 1.5;

/// 20 bytes of state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DeadReckoning {
    vel_ne_m_s: [f32; 2],
    /// Earth-frame acceleration error learnt from the drag velocity, m/s^2 (added to the
    /// prediction).
    accel_corr_ne: [f32; 2],
    /// Seconds since the last seed; `DR_MAX_S` or more: not valid.
    age_s: f32,
}

impl DeadReckoning {
    pub const fn new() -> Self {
        DeadReckoning { vel_ne_m_s: [0.0; 2], accel_corr_ne: [0.0; 2], age_s: DR_MAX_S }
    }

    /// Seed from the airspeed along the heading (cos/sin of yaw).
    pub fn seed(&mut self, airspeed_m_s: f32, cos_yaw: f32, sin_yaw: f32) {
        self.seed_ne(airspeed_m_s * cos_yaw, airspeed_m_s * sin_yaw);
    }

    /// Seed from a known velocity (the GPS-aided estimate while it lasts).
    pub fn seed_ne(&mut self, north_m_s: f32, east_m_s: f32) {
        self.vel_ne_m_s = [north_m_s, east_m_s];
        self.accel_corr_ne = [0.0; 2];
        self.age_s = 0.0;
    }

    /// One outer step's correction toward a measured velocity (the rotor-drag one), which
    /// keeps the estimate valid; seeds it when it was not.
    pub fn correct(&mut self, meas_ne_m_s: [f32; 2], dt_s: f32) {
        if !self.valid() {
            self.seed_ne(meas_ne_m_s[0], meas_ne_m_s[1]);
            return;
        }
        let [n, e] = self.vel_ne_m_s;
        let ki = if n * n + e * e < DRAG_KI_MAX_M_S * DRAG_KI_MAX_M_S { DRAG_KI } else { 0.0 };
        for (i, m) in meas_ne_m_s.iter().enumerate() {
            let e = m - self.vel_ne_m_s[i];
            self.vel_ne_m_s[i] += DRAG_K * e * dt_s;
            self.accel_corr_ne[i] += ki * e * dt_s;
        }
        self.age_s = 0.0;
    }

    /// One outer step with the earth-frame kinematic acceleration (specific force rotated to
    /// NED plus gravity).
    pub fn predict(&mut self, accel_ned_m_s2: Vec3, dt_s: f32) {
        if !self.valid() {
            return;
        }
        self.vel_ne_m_s[0] += (accel_ned_m_s2.x + self.accel_corr_ne[0]) * dt_s;
        self.vel_ne_m_s[1] += (accel_ned_m_s2.y + self.accel_corr_ne[1]) * dt_s;
        self.age_s += dt_s;
    }

    /// Forget it (the GPS is back, or the attitude was reset).
    pub fn clear(&mut self) {
        self.age_s = DR_MAX_S;
    }

    pub fn valid(&self) -> bool {
        self.age_s < DR_MAX_S
    }

    pub fn vel_ne_m_s(&self) -> [f32; 2] {
        self.vel_ne_m_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeded_integrates_then_expires() {
        let mut d = DeadReckoning::new();
        assert!(!d.valid());
        d.seed(5.0, 0.0, 1.0);
        assert!(d.valid());
        assert!((d.vel_ne_m_s()[1] - 5.0).abs() < 1e-6);
        // Braking at 1 m/s^2 east for 2 s.
        for _ in 0..100 {
            d.predict(Vec3::new(0.0, -1.0, 0.0), 0.02);
        }
        assert!((d.vel_ne_m_s()[1] - 3.0).abs() < 1e-3);
        for _ in 0..((DR_MAX_S - 2.0) / 0.02) as usize + 2 {
            d.predict(Vec3::ZERO, 0.02);
        }
        assert!(!d.valid());
    }

    #[test]
    fn drag_corrections_learn_a_constant_acceleration_error_and_keep_it_valid() {
        let mut d = DeadReckoning::new();
        d.seed_ne(1.0, 0.0);
        // At rest in truth (the drag reads 0), the accelerometer's NED reading 0.17 m/s^2 off
        // (1 deg of tilt error): the integral learns it, the velocity error goes.
        for _ in 0..(60.0 / 0.02) as usize {
            d.predict(Vec3::new(0.17, -0.05, 0.0), 0.02);
            d.correct([0.0, 0.0], 0.02);
        }
        assert!(d.valid());
        let [n, e] = d.vel_ne_m_s();
        assert!(n.abs() < 0.01 && e.abs() < 0.01, "{n} {e}");
        // Invalid before: the first correction seeds it.
        let mut d = DeadReckoning::new();
        d.correct([2.0, -1.0], 0.02);
        assert!(d.valid() && d.vel_ne_m_s() == [2.0, -1.0]);
    }
}
