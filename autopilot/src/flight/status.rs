//! Value types the vehicle reports and the errors its requests return.

use super::arming::PreArmFailures;
use crate::control::navigation::TargetBearing;
use crate::estimation::Health;
use crate::flash::FlashStr;
use crate::texts;
use crate::types::modes::FlightMode;
pub use crate::types::{LandedState, VtolState};
use core::fmt::Display;

/// The home location (ArduPilot: set on arming unless the GCS set it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Home {
    pub lat_e7: i32,
    pub lon_e7: i32,
    pub alt_msl_m: f32,
}

/// Battery state, when a battery monitor exists (none on the simulated sensor set yet).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryStatus {
    pub voltage_v: f32,
    pub current_a: f32,
    pub remaining_pct: i8,
}

/// Navigation errors as NAV_CONTROLLER_OUTPUT reports them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NavStatus {
    pub nav_roll_rad: f32,
    pub nav_pitch_rad: f32,
    /// Bearing to the horizontal target.
    pub target_bearing: TargetBearing,
    /// Distance to the horizontal target, m.
    pub wp_dist_m: f32,
    /// Target altitude minus current altitude, m.
    pub alt_error_m: f32,
    /// Cross-track error of a fixed-wing leg, m (right positive; 0 in hover).
    pub xtrack_m: f32,
}

/// A snapshot for SYS_STATUS, HEARTBEAT, EXTENDED_SYS_STATE, VFR_HUD and friends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleStatus {
    pub mode: FlightMode,
    pub armed: bool,
    pub landed: LandedState,
    pub vtol: VtolState,
    pub prearm_ok: bool,
    pub prearm_failures: PreArmFailures,
    pub health: Health,
    pub battery: Option<BatteryStatus>,
    pub nav: NavStatus,
    /// Mean hover-motor command, 0..1.
    pub throttle: f32,
    /// RC lost (short failsafe and beyond).
    pub rc_failsafe: bool,
}

/// Why a mode change was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeError {
    /// The mode exists in the numbering but is not flown by this build yet (cruise modes).
    NotImplemented(FlightMode),
    /// The mode holds position: needs a horizontal position estimate.
    NeedsPosition,
    /// The mode holds altitude: needs an altitude estimate.
    NeedsAltitude,
    /// The mode needs a home location.
    NeedsHome,
    /// AUTO needs a stored mission (more than the home item).
    NeedsMission,
    /// A fixed-wing mode was asked for while armed on the ground (VTOL take-off first).
    OnGround,
}

fn mode_change_failed(f: &mut core::fmt::Formatter<'_>, why: FlashStr) -> core::fmt::Result {
    texts::MODE_CHANGE_FAILED.fmt(f)?;
    why.fmt(f)
}

impl core::fmt::Display for ModeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ModeError::NotImplemented(m) => {
                texts::MODE_NOT_IMPLEMENTED.fmt(f)?;
                m.name().fmt(f)
            }
            ModeError::NeedsPosition => mode_change_failed(f, texts::REQUIRES_POSITION),
            ModeError::NeedsAltitude => mode_change_failed(f, texts::REQUIRES_ALTITUDE),
            ModeError::NeedsHome => mode_change_failed(f, texts::HOME_NOT_SET),
            ModeError::NeedsMission => mode_change_failed(f, texts::NO_MISSION),
            ModeError::OnGround => mode_change_failed(f, texts::ON_GROUND),
        }
    }
}

/// Why a command (take-off, land, RTL) was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommandError {
    NotArmed,
    /// Take-off needs GUIDED, QLOITER or QHOVER.
    WrongMode,
    /// Take-off needs to be on the ground.
    AlreadyFlying,
    /// Altitude out of range (0.5 .. 500 m).
    BadAltitude,
    /// A transition or reposition needs to be flying.
    OnGround,
    /// A transition is in progress.
    InTransition,
    /// The attitude estimate is not healthy (no transition on it).
    NoAttitude,
    Mode(ModeError),
}

impl core::fmt::Display for CommandError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let why = match self {
            CommandError::Mode(e) => return e.fmt(f),
            CommandError::NotArmed => texts::NOT_ARMED,
            CommandError::WrongMode => texts::WRONG_MODE,
            CommandError::AlreadyFlying => texts::ALREADY_FLYING,
            CommandError::BadAltitude => texts::BAD_ALTITUDE,
            CommandError::OnGround => texts::ON_GROUND,
            CommandError::InTransition => texts::IN_TRANSITION,
            CommandError::NoAttitude => texts::NO_ATTITUDE,
        };
        texts::COMMAND_REFUSED.fmt(f)?;
        why.fmt(f)
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    /// The refusal texts ground stations show, byte for byte.
    #[test]
    fn every_refusal_reads_as_before() {
        let modes = [
            (ModeError::NotImplemented(FlightMode::Fbwa), "Mode not implemented: FBWA"),
            (ModeError::NeedsPosition, "Mode change failed: requires position"),
            (ModeError::NeedsAltitude, "Mode change failed: requires altitude"),
            (ModeError::NeedsHome, "Mode change failed: home not set"),
            (ModeError::NeedsMission, "Mode change failed: no mission"),
            (ModeError::OnGround, "Mode change failed: on ground"),
        ];
        for (e, want) in modes {
            assert_eq!(e.to_string(), want);
            assert_eq!(CommandError::Mode(e).to_string(), want);
        }
        let commands = [
            (CommandError::NotArmed, "Command refused: not armed"),
            (CommandError::WrongMode, "Command refused: wrong mode"),
            (CommandError::AlreadyFlying, "Command refused: already flying"),
            (CommandError::BadAltitude, "Command refused: bad altitude"),
            (CommandError::OnGround, "Command refused: on ground"),
            (CommandError::InTransition, "Command refused: in transition"),
            (CommandError::NoAttitude, "Command refused: no attitude"),
        ];
        for (e, want) in commands {
            assert_eq!(e.to_string(), want);
        }
    }
}
