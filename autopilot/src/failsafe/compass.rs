//! Compass loss in the hover: a mode that holds or flies to a point needs the heading to turn
//! its position loop's output into tilt; on the gyros alone the heading drifts and the loop
//! spirals out (the "toilet bowl"), so the vehicle lands where it is while the heading is
//! still close. In forward flight the heading comes from the GPS course instead
//! (`estimation::Estimator`), so nothing changes there; a hover after it (the back transition
//! of RTL) lands at once.

use super::{Action, Situation};
use crate::estimation::Health;
use crate::texts;
use crate::types::FlightMode;

/// The action while hovering in a position mode with a compass that was there and is not
/// healthy now (an aircraft without a compass never had one to lose).
pub fn check(s: &Situation) -> Option<Action> {
    let holds_position = matches!(
        s.mode,
        FlightMode::QLoiter
            | FlightMode::QRtl
            | FlightMode::Guided
            | FlightMode::Auto
            | FlightMode::Rtl
    );
    let lost = s.health.has(Health::MAG_PRESENT) && !s.health.has(Health::MAG);
    if s.flying && !s.fixed_wing && !s.landing && holds_position && lost {
        return Some(Action::Switch { mode: FlightMode::QLand, text: texts::COMPASS_LOST_QLAND });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::failsafe::situation;

    #[test]
    fn the_hover_lands_and_the_wing_flies_on() {
        let h = |bits| Health(Health::HORIZ_POS | Health::VERT_POS | bits);
        let lost = |m| Situation { health: h(Health::MAG_PRESENT), ..situation(m) };
        assert!(check(&lost(FlightMode::QLoiter)).is_some());
        assert!(check(&Situation { fixed_wing: false, ..lost(FlightMode::Guided) }).is_some());
        assert_eq!(check(&Situation { fixed_wing: true, ..lost(FlightMode::Guided) }), None);
        assert_eq!(check(&lost(FlightMode::QHover)), None, "holds height only");
        assert_eq!(check(&lost(FlightMode::QLand)), None, "landing already");
        let healthy =
            Situation { health: h(Health::MAG_PRESENT | Health::MAG), ..lost(FlightMode::QLoiter) };
        assert_eq!(check(&healthy), None);
        let never = Situation { health: h(0), ..lost(FlightMode::QLoiter) };
        assert_eq!(check(&never), None, "no compass fitted");
    }
}
