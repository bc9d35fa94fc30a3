//! Position loss: a mode that holds or flies to a point without a horizontal position
//! estimate lands vertically where it is.

use super::{Action, Situation};
use crate::estimation::Health;
use crate::texts;
use crate::types::FlightMode;

/// The action while flying a position mode without a horizontal position.
pub fn check(s: &Situation) -> Option<Action> {
    let needs_pos = matches!(
        s.mode,
        FlightMode::QLoiter
            | FlightMode::Guided
            | FlightMode::QRtl
            | FlightMode::Auto
            | FlightMode::Rtl
            | FlightMode::Loiter
            | FlightMode::Thermal
            | FlightMode::Cruise
    );
    if s.flying && needs_pos && !s.health.has(Health::HORIZ_POS) {
        return Some(Action::Switch { mode: FlightMode::QLand, text: texts::POSITION_LOST_QLAND });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::failsafe::situation;

    #[test]
    fn position_modes_land_without_a_position() {
        let lost = |m| Situation { health: Health(Health::VERT_POS), ..situation(m) };
        assert!(check(&lost(FlightMode::QLoiter)).is_some());
        assert!(check(&lost(FlightMode::Auto)).is_some());
        assert_eq!(check(&lost(FlightMode::QHover)), None, "holds height only");
        assert_eq!(check(&situation(FlightMode::QLoiter)), None);
    }
}
