//! The flight envelope's low-speed edge: the stall speed from the airframe parameters and the
//! airspeed floor every fixed-wing limit keeps above it.
//!
//! Stall: the wing's lift at CL_max carries the weight, `m g = rho V^2 S CL_max / 2`, so
//! `V_stall = sqrt(2 m g / (rho S CL_max))`. In equivalent airspeed (rho = rho0, the sea-level
//! density the airspeed is referred to, [`crate::estimation::airspeed`]) it is the same at any
//! altitude; in true airspeed it is that times the EAS-to-TAS factor. The airspeed limits and
//! targets are equivalent airspeeds (as ArduPilot's), so one number per limit holds at every
//! field elevation: the transition hand-off, the lowest fixed-wing airspeed target and the
//! braking target are all at least [`STALL_MARGIN`] x the stall speed ([`min_airspeed_m_s`]).

use crate::estimation::airspeed::RHO_SEA_LEVEL_KG_M3;
use crate::math::{f, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};

/// Least ratio of any fixed-wing airspeed limit to the stall speed: ArduPlane's advice for
/// its minimum airspeed (ARSPD_FBW_MIN "20 % above the level-flight stall speed"), and the
/// usual 1.2 V_s of an approach.
pub const STALL_MARGIN: f32 = 1.2;

/// Level-flight (1 g) stall speed, equivalent airspeed, m/s: sqrt(2 m g / (rho0 S CL_max)).
pub fn stall_eas_m_s(p: &Params) -> f32 {
    let lift_per_q = RHO_SEA_LEVEL_KG_M3 * p.get(P::AF_WING_AREA) * p.get(P::AF_CL_MAX);
    f::sqrtf(2.0 * p.get(P::AF_MASS) * GRAVITY_M_S2 / lift_per_q)
}

/// Level-flight stall speed in true airspeed at the density the EAS-to-TAS factor `eas2tas`
/// (sqrt(rho0 / rho)) stands for, m/s: sqrt(2 m g / (rho S CL_max)).
pub fn stall_tas_m_s(p: &Params, eas2tas: &f32) -> f32 {
    stall_eas_m_s(p) * *eas2tas
}

/// The lowest airspeed any fixed-wing limit may use, equivalent airspeed, m/s: AIRSPEED_MIN,
/// but never below [`STALL_MARGIN`] x the stall speed.
pub fn min_airspeed_m_s(p: &Params) -> f32 {
    min_airspeed_above(p, stall_eas_m_s(p))
}

fn min_airspeed_above(p: &Params, stall_eas_m_s: f32) -> f32 {
    p.get(P::AIRSPEED_MIN).max(STALL_MARGIN * stall_eas_m_s)
}

/// [`stall_eas_m_s`] and [`min_airspeed_m_s`] kept for the parameters they were worked out
/// from, and worked out again only when a parameter changed ([`Params::revision`]): a
/// division and a square root, 0.1 ms on the AVR, that a transition's outer step needed five
/// times.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Envelope {
    revision: Option<u16>,
    stall_eas_m_s: f32,
    min_airspeed_m_s: f32,
}

impl Envelope {
    pub const fn new() -> Self {
        Envelope { revision: None, stall_eas_m_s: 0.0, min_airspeed_m_s: 0.0 }
    }

    /// Brought up to date with `p`.
    pub fn update(&mut self, p: &Params) -> Self {
        if self.revision != Some(p.revision()) {
            self.stall_eas_m_s = stall_eas_m_s(p);
            self.min_airspeed_m_s = min_airspeed_above(p, self.stall_eas_m_s);
            self.revision = Some(p.revision());
        }
        *self
    }

    /// Level-flight stall speed, equivalent airspeed, m/s ([`stall_eas_m_s`]).
    pub fn stall_eas_m_s(&self) -> f32 {
        self.stall_eas_m_s
    }

    /// The lowest fixed-wing airspeed, equivalent airspeed, m/s ([`min_airspeed_m_s`]).
    pub fn min_airspeed_m_s(&self) -> f32 {
        self.min_airspeed_m_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The derived stall speed is first principles' sqrt(2 m g / (rho S CL_max)) at sea level and
    /// at the plant's 588 m field (ISA rho 1.1573), and the defaults keep the hand-off (AIRSPEED_MIN)
    /// at least 1.2 x stall, in true airspeed at the field too.
    #[test]
    fn stall_speed_from_first_principles_and_the_margin_of_the_limits() {
        let p = Params::defaults();
        let (m, s, cl) = (p.get(P::AF_MASS), p.get(P::AF_WING_AREA), p.get(P::AF_CL_MAX));
        for rho in [1.225f32, 1.1573] {
            let first_principles = (2.0 * m * 9.80665 / (rho * s * cl)).sqrt();
            let eas2tas = (1.225 / rho).sqrt();
            let derived = stall_tas_m_s(&p, &eas2tas);
            assert!((derived - first_principles).abs() < 1e-3, "{derived} vs {first_principles}");
            let handoff_tas = min_airspeed_m_s(&p) * eas2tas;
            assert!(handoff_tas >= STALL_MARGIN * derived, "{handoff_tas} vs stall {derived}");
        }
        assert!(p.get(P::AIRSPEED_MIN) >= STALL_MARGIN * stall_eas_m_s(&p));
        // A lighter limit than the margin allows is raised to it.
        let mut low = Params::defaults();
        low.set(P::AIRSPEED_MIN, 10.0).unwrap();
        assert!((min_airspeed_m_s(&low) - STALL_MARGIN * stall_eas_m_s(&low)).abs() < 1e-6);
    }

    #[test]
    fn the_envelope_follows_a_parameter_change() {
        let mut p = Params::defaults();
        let mut env = Envelope::new();
        let e = env.update(&p);
        assert_eq!(e.stall_eas_m_s(), stall_eas_m_s(&p));
        assert_eq!(e.min_airspeed_m_s(), min_airspeed_m_s(&p));
        p.set(P::AF_MASS, p.get(P::AF_MASS) * 1.5).unwrap();
        let e = env.update(&p);
        assert_eq!(e.stall_eas_m_s(), stall_eas_m_s(&p));
        assert_eq!(e.min_airspeed_m_s(), min_airspeed_m_s(&p));
        assert!(e.stall_eas_m_s() > stall_eas_m_s(&Params::defaults()));
    }
}
