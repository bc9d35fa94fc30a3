//! Low battery: the action for a new failsafe level of the battery monitor (`crate::battery`
//! measures and latches the level), BATT_FS_LOW_ACT / BATT_FS_CRT_ACT as ArduPlane's
//! `handle_battery_failsafe`: nothing on the ground or while already landing; RTL flies home
//! (QRTL in hover; RTL, else QRTL, in cruise), falling back to QLAND; LAND, QLAND and
//! LOITER_TO_QLAND land vertically here. TERMINATE and PARACHUTE are not fitted on this
//! airframe: QLAND instead.

use super::{Action, Situation};
use crate::battery::Level;
use crate::params::{ParamId as P, Params};
use crate::types::FlightMode;

/// BATT_FS_LOW_ACT / BATT_FS_CRT_ACT values (ArduPlane numbering).
pub mod action {
    pub const NONE: u8 = 0;
    pub const RTL: u8 = 1;
    pub const LAND: u8 = 2;
    pub const TERMINATE: u8 = 3;
    pub const QLAND: u8 = 4;
    pub const PARACHUTE: u8 = 5;
    pub const LOITER_TO_QLAND: u8 = 6;
}

/// The action for failsafe level `level`, just latched by the monitor.
pub fn on_level(level: Level, p: &Params, s: &Situation) -> Option<Action> {
    let act = match level {
        Level::None => return None,
        Level::Low => p.get(P::BATT_FS_LOW_ACT) as u8,
        Level::Critical => p.get(P::BATT_FS_CRT_ACT) as u8,
    };
    if act == action::NONE || !s.flying || s.landing {
        return None;
    }
    if act == action::RTL {
        if s.mode == FlightMode::QRtl || s.mode == FlightMode::Rtl {
            return None;
        }
        let first = if s.mode.is_vtol() { FlightMode::QRtl } else { FlightMode::Rtl };
        return Some(Action::Return { first });
    }
    Some(Action::Land)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::failsafe::situation;

    #[test]
    fn rtl_returns_in_the_flight_state_others_land() {
        let mut p = Params::defaults();
        p.set(P::BATT_FS_LOW_ACT, action::RTL as f32).unwrap();
        p.set(P::BATT_FS_CRT_ACT, action::QLAND as f32).unwrap();
        let hover = situation(FlightMode::QLoiter);
        let cruise = situation(FlightMode::Fbwa);
        assert_eq!(
            on_level(Level::Low, &p, &hover),
            Some(Action::Return { first: FlightMode::QRtl })
        );
        assert_eq!(
            on_level(Level::Low, &p, &cruise),
            Some(Action::Return { first: FlightMode::Rtl })
        );
        assert_eq!(on_level(Level::Low, &p, &situation(FlightMode::QRtl)), None);
        assert_eq!(on_level(Level::Critical, &p, &hover), Some(Action::Land));
        assert_eq!(on_level(Level::Critical, &p, &situation(FlightMode::QLand)), None);
        assert_eq!(on_level(Level::None, &p, &hover), None);
        let ground = Situation { flying: false, ..hover };
        assert_eq!(on_level(Level::Critical, &p, &ground), None);
    }
}
