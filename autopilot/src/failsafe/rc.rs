//! RC loss: the long failsafe's rising edge (FS_LONG_TIMEOUT without valid RC; the RC state
//! itself is `flight::rc`).

use super::{return_or_land, Action, Situation};
use crate::types::FlightMode;

/// The action at the long failsafe's rising edge: a fixed-wing mode returns home, a hover
/// mode other than QLAND lands; AUTO and the landing modes continue.
pub fn on_long_loss(s: &Situation) -> Option<Action> {
    if !s.flying {
        return None;
    }
    if s.link_loss_returns() {
        return Some(return_or_land(s, "RC failsafe: RTL"));
    }
    if s.mode.is_vtol() && s.mode != FlightMode::QLand {
        return Some(Action::Switch { mode: FlightMode::QLand, text: "RC failsafe: QLAND" });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::failsafe::situation;

    #[test]
    fn fixed_wing_returns_hover_lands_auto_continues() {
        let fbwa = situation(FlightMode::Fbwa);
        assert_eq!(
            on_long_loss(&fbwa),
            Some(Action::Switch { mode: FlightMode::Rtl, text: "RC failsafe: RTL" })
        );
        let no_home = Situation { home_set: false, ..fbwa };
        assert!(matches!(
            on_long_loss(&no_home),
            Some(Action::Switch { mode: FlightMode::QLand, .. })
        ));
        assert!(matches!(
            on_long_loss(&situation(FlightMode::QLoiter)),
            Some(Action::Switch { mode: FlightMode::QLand, .. })
        ));
        assert_eq!(on_long_loss(&situation(FlightMode::Auto)), None);
        assert_eq!(on_long_loss(&situation(FlightMode::QLand)), None);
        let ground = Situation { flying: false, ..situation(FlightMode::QLoiter) };
        assert_eq!(on_long_loss(&ground), None);
    }
}
