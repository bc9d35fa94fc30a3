//! Horizontal wind from the GPS ground velocity and the pitot's true airspeed along the
//! heading, learnt in forward flight; and the synthetic airspeed it gives back when the pitot
//! cannot be used (ArduPilot's "airspeed estimate" without a sensor: ground velocity minus wind).
//!
//! The air velocity is taken along the heading, level part only (sideslip assumed zero; the
//! vertical wind zero, so the climb rate is all air-relative): a 3 deg heading error at
//! 18 m/s is about 0.9 m/s of wind error, which the consistency check's gate
//! (`airspeed_check::GATE_M_S`) leaves room for.

use crate::math::{f, Vec3};

/// Time constant of the wind low-pass, s (assumed: long against a turn, 12 s for a 180 deg
/// turn at 30 deg bank and 18 m/s, so a heading error averages out instead of being learnt).
const TAU_S: f32 = 10.0;
/// Below this true airspeed the aircraft is not in wing-borne flight and the pitot's reading
/// along the heading says little (hover, transitions), m/s (assumed: under the 13 m/s stall).
pub const MIN_TAS_M_S: f32 = 10.0;
/// Learning time before the estimate is used, s (assumed: half a time constant of averaging
/// after the first sample, long enough to average over a gust or two).
const VALID_AFTER_S: f32 = 5.0;

/// 16 bytes of state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindEstimator {
    wind_ne_m_s: [f32; 2],
    learnt_s: f32,
}

impl WindEstimator {
    pub const fn new() -> Self {
        WindEstimator { wind_ne_m_s: [0.0; 2], learnt_s: 0.0 }
    }

    /// One outer step with a trusted pitot: ground velocity (NED), true airspeed and heading.
    pub fn learn(&mut self, vel_ned_m_s: Vec3, tas_m_s: f32, yaw_rad: f32, dt_s: f32) {
        if tas_m_s < MIN_TAS_M_S || dt_s <= 0.0 || dt_s.is_nan() {
            return;
        }
        let level = f::sqrtf((tas_m_s * tas_m_s - vel_ned_m_s.z * vel_ned_m_s.z).max(0.0));
        let (s, c) = f::sincosf(yaw_rad);
        let meas = [vel_ned_m_s.x - level * c, vel_ned_m_s.y - level * s];
        // The first sample starts the filter where the wind is, so "valid" after
        // `VALID_AFTER_S` means that long an average, not 40 % of the way up from zero.
        let k = if self.learnt_s == 0.0 { 1.0 } else { (dt_s / TAU_S).min(1.0) };
        for (w, m) in self.wind_ne_m_s.iter_mut().zip(meas) {
            *w += k * (m - *w);
        }
        self.learnt_s = (self.learnt_s + dt_s).min(VALID_AFTER_S);
    }

    pub fn valid(&self) -> bool {
        self.learnt_s >= VALID_AFTER_S
    }

    /// The wind (velocity of the air, north and east), m/s; zero until it is learnt.
    pub fn wind_ne_m_s(&self) -> [f32; 2] {
        if self.valid() {
            self.wind_ne_m_s
        } else {
            [0.0; 2]
        }
    }

    /// True airspeed the ground velocity gives with this wind, m/s.
    pub fn synthetic_tas_m_s(&self, vel_ned_m_s: Vec3) -> f32 {
        let [wn, we] = self.wind_ne_m_s();
        Vec3::new(vel_ned_m_s.x - wn, vel_ned_m_s.y - we, vel_ned_m_s.z).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Flying east at 18 m/s through the air in a 5 m/s wind from the north (air moving
    /// south): the ground velocity is (-5, 18); the wind comes out, and the synthetic airspeed
    /// is the flown one on any heading.
    #[test]
    fn learns_the_wind_and_gives_the_airspeed_back() {
        let mut w = WindEstimator::new();
        assert_eq!(w.synthetic_tas_m_s(Vec3::new(3.0, 4.0, 0.0)), 5.0);
        let yaw = core::f32::consts::FRAC_PI_2;
        for _ in 0..(60.0 / 0.02) as usize {
            w.learn(Vec3::new(-5.0, 18.0, 0.0), 18.0, yaw, 0.02);
        }
        assert!(w.valid());
        let [wn, we] = w.wind_ne_m_s();
        assert!((wn + 5.0).abs() < 0.05 && we.abs() < 0.05, "{wn} {we}");
        // Valid as soon as it says so: the first sample started it at the wind.
        let mut fresh = WindEstimator::new();
        for _ in 0..(VALID_AFTER_S / 0.02) as usize + 1 {
            fresh.learn(Vec3::new(-5.0, 18.0, 0.0), 18.0, yaw, 0.02);
        }
        assert!(fresh.valid());
        assert!((fresh.wind_ne_m_s()[0] + 5.0).abs() < 0.05, "{:?}", fresh.wind_ne_m_s());
        // Now flying north at 18 m/s air: ground (13, 0).
        let tas = w.synthetic_tas_m_s(Vec3::new(13.0, 0.0, 0.0));
        assert!((tas - 18.0).abs() < 0.05, "{tas}");
    }

    #[test]
    fn nothing_learnt_in_the_hover_or_before_it_is_valid() {
        let mut w = WindEstimator::new();
        for _ in 0..1000 {
            w.learn(Vec3::new(-5.0, 0.0, 0.0), 4.0, 0.0, 0.02);
        }
        assert!(!w.valid());
        for _ in 0..10 {
            w.learn(Vec3::new(-5.0, 18.0, 0.0), 18.0, 1.57, 0.02);
        }
        assert!(!w.valid());
        assert_eq!(w.wind_ne_m_s(), [0.0; 2]);
    }
}
