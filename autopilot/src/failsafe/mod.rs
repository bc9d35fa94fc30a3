//! Failsafes. Each is a small decision over what it watches (RC link, ground-station
//! heartbeats, the position estimate, the compass, the battery monitor, the wind) and the [`Situation`] the flight
//! state machine is in, returning an [`Action`]; none of them changes the vehicle. The flight
//! state machine applies the action (`Flight::apply_failsafe`), so every mode change a
//! failsafe causes goes through one place.
//!
//! ArduPlane QuadPlane behaviour throughout: a fixed-wing mode (or GUIDED in FW) returns home
//! (RTL, which lands vertically there), a hover mode lands (QLAND) or returns in hover
//! (QRTL); AUTO continues its mission on RC or GCS loss, as ArduPlane's defaults do.

pub mod battery;
pub mod compass;
pub mod gcs;
pub mod hover_limit;
pub mod position;
pub mod rc;
pub mod wind_limit;

use crate::estimation::Health;
use crate::flash::FlashStr;
use crate::texts;
use crate::types::FlightMode;

/// What every failsafe decision looks at, taken by the flight state machine just before it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Situation {
    pub mode: FlightMode,
    /// Armed and off the ground.
    pub flying: bool,
    /// In fixed-wing flight or transitioning to it.
    pub fixed_wing: bool,
    pub home_set: bool,
    pub health: Health,
    /// Landing vertically: QLAND, or AUTO on a landing item.
    pub landing: bool,
}

impl Situation {
    /// Position and height estimated, home known: a return home can be flown.
    pub(crate) fn can_return(&self) -> bool {
        self.home_set && self.health.has(Health::HORIZ_POS | Health::VERT_POS)
    }

    /// Link loss returns home from here: the fixed-wing modes, and GUIDED in FW (ArduPlane
    /// FS_LONG_ACTN / FS_GCS: RTL).
    fn link_loss_returns(&self) -> bool {
        match self.mode {
            m if m.is_wing_only() => true,
            // TAKEOFF: in the climb as the hover modes, on the wing as LOITER.
            FlightMode::Guided | FlightMode::Takeoff => self.fixed_wing,
            _ => false,
        }
    }
}

/// What a failsafe asks the flight state machine to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Enter `mode` at once (the failsafe checked what the mode needs) and report `text` as
    /// CRITICAL.
    Switch { mode: FlightMode, text: FlashStr },
    /// Return home through the ordinary mode requests: `first`, else QRTL, else QLAND.
    Return { first: FlightMode },
    /// QLAND through the ordinary mode request (always accepted).
    Land,
}

/// RTL with home and position, else QLAND (the back transition comes with the mode change).
fn return_or_land(s: &Situation, text: FlashStr) -> Action {
    if s.can_return() {
        Action::Switch { mode: FlightMode::Rtl, text }
    } else {
        Action::Switch { mode: FlightMode::QLand, text: texts::FAILSAFE_QLAND }
    }
}

#[cfg(test)]
pub(crate) fn situation(mode: FlightMode) -> Situation {
    Situation {
        mode,
        flying: true,
        fixed_wing: !mode.is_vtol(),
        home_set: true,
        health: Health(Health::HORIZ_POS | Health::VERT_POS),
        landing: mode == FlightMode::QLand,
    }
}
