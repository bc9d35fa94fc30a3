//! Value types the vehicle reports and the errors its requests return.

use super::arming::PreArmFailures;
use crate::estimation::Health;
use crate::types::modes::FlightMode;
pub use crate::types::{LandedState, VtolState};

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
    /// Bearing to the horizontal target, rad from north.
    pub target_bearing_rad: f32,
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

fn mode_change_failed(f: &mut core::fmt::Formatter<'_>, why: &str) -> core::fmt::Result {
    f.write_str("Mode change failed: ")?;
    f.write_str(why)
}

impl core::fmt::Display for ModeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ModeError::NotImplemented(m) => {
                f.write_str("Mode not implemented: ")?;
                f.write_str(m.name())
            }
            // One copy of the prefix: on the AVR every text constant costs SRAM.
            ModeError::NeedsPosition => mode_change_failed(f, "requires position"),
            ModeError::NeedsAltitude => mode_change_failed(f, "requires altitude"),
            ModeError::NeedsHome => mode_change_failed(f, "home not set"),
            ModeError::NeedsMission => mode_change_failed(f, "no mission"),
            ModeError::OnGround => mode_change_failed(f, "on ground"),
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
            CommandError::NotArmed => "not armed",
            CommandError::WrongMode => "wrong mode",
            CommandError::AlreadyFlying => "already flying",
            CommandError::BadAltitude => "bad altitude",
            CommandError::OnGround => "on ground",
            CommandError::InTransition => "in transition",
            CommandError::NoAttitude => "no attitude",
        };
        // One copy of the prefix, as in `ModeError`.
        f.write_str("Command refused: ")?;
        f.write_str(why)
    }
}
