//! The seam between the ground protocols and the rest of the core.
//!
//! The protocol state machines in this module never touch the vehicle directly: they talk to a
//! [`GcsHost`], which the `Autopilot` implements over its vehicle, parameters and storage
//! (`host_impl.rs`), and which unit tests implement with a small fake. Everything crossing the
//! seam is a plain value in MAVLink units.

use crate::battery::BatteryReport;
use crate::flash::FlashStr;
use crate::mission::store::ListKind;
use crate::mission::Mission;
use crate::params::{ParamError, Params};
use crate::storage::Storage;
use crate::types::modes::FlightMode;
use crate::types::sensors::{RcInput, RcOverride};
use crate::types::time::Micros;

use super::text::Text;

/// A request from the ground, already decoded from COMMAND_LONG/COMMAND_INT or a message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VehicleCommand {
    Arm {
        force: bool,
    },
    Disarm {
        force: bool,
    },
    SetMode(FlightMode),
    /// NAV_TAKEOFF / NAV_VTOL_TAKEOFF: climb to `alt_m` above home.
    Takeoff {
        alt_m: f32,
        vtol: bool,
    },
    /// NAV_LAND / NAV_VTOL_LAND where the vehicle is.
    Land,
    ReturnToLaunch,
    /// MISSION_START: fly the mission from `first` (AUTO).
    MissionStart {
        first: u16,
    },
    /// MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT.
    MissionSetCurrent {
        seq: u16,
    },
    /// DO_SET_HOME: `None` = here.
    SetHome(Option<Position>),
    /// DO_VTOL_TRANSITION to fixed-wing (`true`) or multicopter (`false`).
    Transition {
        to_fixed_wing: bool,
    },
    /// DO_CHANGE_SPEED: `airspeed` or ground speed, m/s.
    ChangeSpeed {
        airspeed: bool,
        speed_m_s: f32,
    },
    /// PREFLIGHT_CALIBRATION, one or more of its forms, carried out in this order.
    Calibrate {
        /// param1 = 1: the gyro's bias from the last seconds at rest.
        gyro: bool,
        /// param3 = 1: the baro's ground pressure measured again.
        baro: bool,
        /// param5.
        accel: AccelCalibration,
    },
    /// The ground station's answer that the vehicle is placed as the six-position calibration
    /// asked: ACCELCAL_VEHICLE_POS's position, or `None` for the older COMMAND_ACK form.
    #[cfg(feature = "accel_cal6")]
    AccelcalPlaced(Option<f32>),
    /// DO_MOTOR_TEST: spin hover motors while disarmed.
    MotorTest(crate::flight::motor_test::MotorTestRequest),
    /// DO_FENCE_ENABLE: 0 off, 1 on, 2 the floor off (`param1` as sent).
    FenceEnable {
        param1: f32,
    },
    /// DO_REPOSITION: go to and hold (GUIDED). `alt_m` above home if `alt_relative`, else AMSL.
    Reposition {
        lat_e7: i32,
        lon_e7: i32,
        alt_m: f32,
        alt_relative: bool,
    },
}

/// PREFLIGHT_CALIBRATION's param5 forms (`estimation::accel_cal`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelCalibration {
    None,
    /// param5 = 4: the accelerometer's offsets from the last seconds at rest, the vehicle
    /// level (INS_ACCOFFS_*).
    Level,
    /// param5 = 2: the board-level trim from the attitude at rest (AHRS_TRIM_X/Y).
    Trim,
    /// param5 = 1: the six-position calibration is started (INS_ACCOFFS_*, INS_ACCSCAL_*).
    #[cfg(feature = "accel_cal6")]
    SixPosition,
}

/// A global position as MAVLink carries it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Position {
    pub lat_e7: i32,
    pub lon_e7: i32,
    pub alt_msl_m: f32,
}

/// Why a command was not carried out: the COMMAND_ACK result and an optional STATUSTEXT.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    /// `MAV_RESULT` (never ACCEPTED).
    pub result: u8,
    pub text: Option<Text>,
}

impl Refusal {
    pub fn new(result: u8) -> Self {
        Refusal { result, text: None }
    }

    /// With the `Display` of `why` as the STATUSTEXT (truncated to 50 characters).
    pub fn with_text(result: u8, why: &dyn core::fmt::Display) -> Self {
        Refusal { result, text: Some(Text::display(why)) }
    }
}

/// Why a PARAM_SET did not fully succeed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SetParamError {
    /// Not set: unknown or out of range (the value in force is unchanged).
    Rejected(ParamError),
    /// Set in RAM, but writing it to storage failed (lost at the next restart).
    NotSaved,
}

impl core::fmt::Display for SetParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SetParamError::Rejected(e) => write!(f, "not set: {e}"),
            SetParamError::NotSaved => f.write_str("set, but not saved to storage"),
        }
    }
}

/// Raw GPS receiver state (GPS_RAW_INT).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpsRaw {
    /// `GPS_FIX_TYPE` (0 = no GPS connected).
    pub fix_type: u8,
    pub lat_e7: i32,
    pub lon_e7: i32,
    pub alt_msl_mm: i32,
    pub h_acc_m: f32,
    pub v_acc_m: f32,
    pub ground_speed_m_s: f32,
    /// Course over ground, rad from north.
    pub course_rad: f32,
    pub satellites: u8,
}

/// Navigation controller state (NAV_CONTROLLER_OUTPUT).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NavOutput {
    pub nav_roll_rad: f32,
    pub nav_pitch_rad: f32,
    pub nav_bearing_rad: f32,
    pub target_bearing_rad: f32,
    pub wp_dist_m: f32,
    pub alt_error_m: f32,
    pub xtrack_error_m: f32,
}

/// Everything the telemetry streams report, in one snapshot taken when a stream is due.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Telemetry {
    pub mode: FlightMode,
    pub armed: bool,
    /// `MAV_STATE` for HEARTBEAT.
    pub system_status: u8,
    pub euler_rad: [f32; 3],
    pub rate_rad_s: [f32; 3],
    /// Local position valid (origin set).
    pub local_valid: bool,
    pub pos_ned_m: [f32; 3],
    pub vel_ned_m_s: [f32; 3],
    /// Global position valid.
    pub global_valid: bool,
    pub lat_e7: i32,
    pub lon_e7: i32,
    pub alt_msl_m: f32,
    pub alt_rel_m: f32,
    pub airspeed_m_s: f32,
    /// The estimator's wind (the air's velocity, north and east), m/s (WIND).
    pub wind_ne_m_s: [f32; 2],
    /// The accelerometer's vibration per body axis, m/s/s, and its clipped samples
    /// (VIBRATION).
    pub vibration_m_s2: [f32; 3],
    pub clipping: u32,
    /// Mean motor command, 0..1.
    pub throttle: f32,
    pub gps: GpsRaw,
    /// `MAV_SYS_STATUS_SENSOR` bit sets.
    pub sensors_present: u32,
    pub sensors_enabled: u32,
    pub sensors_health: u32,
    /// Main-loop load in 0.1 % (SYS_STATUS `load`).
    pub load_permille: u16,
    /// The shell's own error counters (SYS_STATUS `errors_count1..4`; see
    /// `Autopilot::set_error_counts`).
    pub error_counts: [u16; 4],
    /// Unix time at boot, us (SYSTEM_TIME; 0 = unknown).
    pub unix_boot_us: u64,
    /// Battery monitor state (`None`: no monitor).
    pub battery: Option<BatteryReport>,
    /// `MAV_LANDED_STATE` and `MAV_VTOL_STATE`.
    pub landed_state: u8,
    pub vtol_state: u8,
    pub nav: NavOutput,
    /// Current mission item (MISSION_CURRENT).
    pub mission_current: u16,
    pub home: Option<Position>,
    /// The pulses on OUT1-8, us, as the shell reported them (SERVO_OUTPUT_RAW, RCOU).
    pub servo_pwm_us: [u16; 8],
    /// Last RC input and its receive time (RC_CHANNELS).
    pub rc: Option<RcInput>,
    /// The geofence (FENCE_STATUS; `None`: no fence support).
    pub fence: Option<crate::fence::Status>,
}

impl Telemetry {
    /// Before the first snapshot: disarmed, nothing valid.
    pub const fn initial() -> Self {
        Telemetry {
            mode: FlightMode::QStabilize,
            armed: false,
            system_status: crate::mavlink::consts::mav_state::BOOT,
            euler_rad: [0.0; 3],
            rate_rad_s: [0.0; 3],
            local_valid: false,
            pos_ned_m: [0.0; 3],
            vel_ned_m_s: [0.0; 3],
            global_valid: false,
            lat_e7: 0,
            lon_e7: 0,
            alt_msl_m: 0.0,
            alt_rel_m: 0.0,
            airspeed_m_s: 0.0,
            wind_ne_m_s: [0.0; 2],
            vibration_m_s2: [0.0; 3],
            clipping: 0,
            throttle: 0.0,
            gps: GpsRaw {
                fix_type: 0,
                lat_e7: 0,
                lon_e7: 0,
                alt_msl_mm: 0,
                h_acc_m: 0.0,
                v_acc_m: 0.0,
                ground_speed_m_s: 0.0,
                course_rad: 0.0,
                satellites: 0,
            },
            sensors_present: 0,
            sensors_enabled: 0,
            sensors_health: 0,
            load_permille: 0,
            error_counts: [0; 4],
            unix_boot_us: 0,
            battery: None,
            landed_state: 0,
            vtol_state: 0,
            nav: NavOutput {
                nav_roll_rad: 0.0,
                nav_pitch_rad: 0.0,
                nav_bearing_rad: 0.0,
                target_bearing_rad: 0.0,
                wp_dist_m: 0.0,
                alt_error_m: 0.0,
                xtrack_error_m: 0.0,
            },
            mission_current: 0,
            home: None,
            servo_pwm_us: [0; 8],
            rc: None,
            fence: None,
        }
    }
}

/// What the ground side needs from the rest of the core. Implementations MUST:
/// - never panic for any argument value (they receive ground input, range-checked only for
///   MAVLink-level validity);
/// - persist a successful [`set_param`](GcsHost::set_param) before returning (or report the
///   storage error as `Err`), and leave the value unchanged when returning `Err`;
/// - do a bounded amount of work per call.
pub trait GcsHost {
    fn params(&self) -> &Params;
    /// Set parameter `index` (bounds-checked by [`Params::set_index`]) and persist it.
    fn set_param(&mut self, now: Micros, index: usize, value: f32) -> Result<(), SetParamError>;
    /// Carry out a ground command; `Err` says which COMMAND_ACK result and why.
    fn command(&mut self, now: Micros, cmd: VehicleCommand) -> Result<(), Refusal>;
    /// Pilot input from RC_CHANNELS_OVERRIDE / MANUAL_CONTROL, over the receiver's channels.
    fn handle_rc_override(&mut self, now: Micros, o: &RcOverride);
    /// A snapshot for the telemetry streams, written into `out` (an out-parameter: on the AVR
    /// a returned 200-byte value costs another copy on the stack).
    fn telemetry(&self, now: Micros, out: &mut Telemetry);
    /// The next vehicle text for STATUSTEXT: (`MAV_SEVERITY`, text).
    fn poll_text(&mut self) -> Option<(u8, FlashStr)>;
    /// The next mission item the executor reached (MISSION_ITEM_REACHED).
    fn poll_mission_reached(&mut self) -> Option<u16> {
        None
    }
    /// The next ACCELCAL_VEHICLE_POS for the ground (the six-position calibration's request
    /// for a position, or its result), having done what goes with it (its STATUSTEXT, the
    /// result stored).
    fn poll_accelcal(&mut self) -> Option<u32> {
        None
    }
    /// Stored list `kind` (mission, fence or rally points), lent for the call (upload,
    /// download, MISSION_CURRENT's total).
    fn list(&mut self, kind: ListKind) -> Mission<'_>;
    /// The stored mission.
    fn mission(&mut self) -> Mission<'_> {
        self.list(ListKind::Mission)
    }
    /// Stored list `kind` was replaced or cleared (the executor or the fence re-reads it).
    fn list_changed(&mut self, now: Micros, kind: ListKind);
    /// The vehicle is armed (SETUP_SIGNING is refused then).
    fn armed(&self) -> bool;
    /// The vehicle's storage, for the ground side's own block (the signing key and timestamp
    /// at the offset given to `Gcs::load_signing`).
    fn storage(&mut self) -> &mut dyn Storage;
}
