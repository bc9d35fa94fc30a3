//! The hover at the end of its authority: the motors cannot give the thrust the hover loops
//! ask for, for most of several seconds. In a cross wind beyond what the hover can hold
//! (about 12 m/s for this airframe: the rear motor saturates holding the yaw and the pitch
//! against the weathervaning fuselage) a VTOL climb stalls at a few tenths of a metre per
//! second and the vehicle drifts downwind for as long as it tries (vtol-mission in 12 m/s from
//! the east: 1.2 km in ten minutes). Then the vehicle says so and lands where it is, which is
//! the shortest time in the wind. (ArduCopter only warns of a "potential thrust loss"; a
//! QuadPlane that cannot hold its hover has nowhere to go but down.)

use super::{Action, Situation};
use crate::texts;
use crate::types::FlightMode;

/// Time constant of the saturated share, s, and the share above which the hover is at its
/// limit: 90 % of the last half-minute or so (69 s of saturation from none). Tuned on the survey
/// (vtol-mission) in steady wind from 8 directions: at 10 m/s the VTOL climb saturates in long
/// bursts and still makes it (a 5 s or 15 s time constant landed some of those, or a 12 m/s
/// climb into the wind that completes the mission); in 12-14 m/s across the wind the climb
/// stalls and this lands within 30 m of home.
const TAU_S: f32 = 30.0;
const LIMIT_SHARE: f32 = 0.9;

/// The low-passed share of time with the thrust at its upper limit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HoverLimit {
    saturated_share: f32,
}

impl HoverLimit {
    /// One medium step: `thrust_saturated` from the hover mixer's last step, `in_hover` the
    /// VTOL state (not a transition: its braking may saturate for a while).
    pub fn check(
        &mut self,
        thrust_saturated: bool,
        in_hover: bool,
        dt_s: f32,
        s: &Situation,
    ) -> Option<Action> {
        let hovering = s.flying && in_hover;
        let x = if hovering && thrust_saturated { 1.0 } else { 0.0 };
        self.saturated_share += (x - self.saturated_share) * (dt_s / TAU_S).min(1.0);
        if !hovering || s.landing || s.mode == FlightMode::QLand {
            return None;
        }
        if self.saturated_share > LIMIT_SHARE {
            self.saturated_share = 0.0;
            return Some(Action::Switch {
                mode: FlightMode::QLand,
                text: texts::HOVER_LIMIT_QLAND,
            });
        }
        None
    }

    pub fn saturated_share(&self) -> f32 {
        self.saturated_share
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::failsafe::situation;

    #[test]
    fn lands_after_most_of_a_while_saturated_not_on_gusts() {
        let s = situation(FlightMode::Guided);
        let hover = s;
        let mut h = HoverLimit::default();
        // Saturated 4 s of every 10: the survey in 10 m/s of wind.
        for _ in 0..30 {
            for i in 0..100 {
                assert_eq!(h.check(i < 40, true, 0.1, &hover), None);
            }
        }
        // Then saturated all the time: from the bursts' 40 % share, TAU_S ln(6) = 54 s.
        let mut landed_after = None;
        for i in 1..=1000 {
            if h.check(true, true, 0.1, &hover).is_some() {
                landed_after = Some(i as f32 * 0.1);
                break;
            }
        }
        let t = landed_after.expect("lands");
        assert!((50.0..60.0).contains(&t), "{t}");
        // Not on the wing or in a transition, not while landing.
        let mut h = HoverLimit::default();
        for _ in 0..300 {
            assert_eq!(h.check(true, false, 0.1, &s), None);
            assert_eq!(h.check(true, true, 0.1, &situation(FlightMode::QLand)), None);
        }
    }
}
