//! The MAVLink enum values the core uses, named as in the standard `common.xml` (the
//! generated message types carry plain integers: see `mavlink/extract_subset.py`).

/// `MAV_TYPE`: what HEARTBEAT says the vehicle is. pymavlink (`AP_MAV_TYPE_MODE_MAP`), MAVProxy
/// and MAVSDK all decode `custom_mode` of a VTOL_TILTROTOR with the ArduPlane mode table.
pub mod mav_type {
    pub const FIXED_WING: u8 = 1;
    pub const GCS: u8 = 6;
    pub const VTOL_TILTROTOR: u8 = 21;
}

/// `MAV_AUTOPILOT`.
pub mod mav_autopilot {
    pub const ARDUPILOTMEGA: u8 = 3;
    pub const INVALID: u8 = 8;
}

/// `MAV_MODE_FLAG` (HEARTBEAT `base_mode` bits).
pub mod mode_flag {
    pub const CUSTOM_MODE_ENABLED: u8 = 1;
    pub const AUTO_ENABLED: u8 = 4;
    pub const GUIDED_ENABLED: u8 = 8;
    pub const STABILIZE_ENABLED: u8 = 16;
    pub const MANUAL_INPUT_ENABLED: u8 = 64;
    pub const SAFETY_ARMED: u8 = 128;
}

/// `MAV_STATE` (HEARTBEAT `system_status`).
pub mod mav_state {
    pub const BOOT: u8 = 1;
    pub const STANDBY: u8 = 3;
    pub const ACTIVE: u8 = 4;
    pub const CRITICAL: u8 = 5;
}

/// `MAV_SYS_STATUS_SENSOR` bits of SYS_STATUS.
pub mod sensor {
    pub const GYRO_3D: u32 = 1;
    pub const ACCEL_3D: u32 = 2;
    pub const MAG_3D: u32 = 4;
    pub const ABSOLUTE_PRESSURE: u32 = 8;
    pub const DIFFERENTIAL_PRESSURE: u32 = 16;
    pub const GPS: u32 = 32;
    pub const ANGULAR_RATE_CONTROL: u32 = 1024;
    pub const ATTITUDE_STABILIZATION: u32 = 2048;
    pub const YAW_POSITION: u32 = 4096;
    pub const Z_ALTITUDE_CONTROL: u32 = 8192;
    pub const XY_POSITION_CONTROL: u32 = 16384;
    pub const MOTOR_OUTPUTS: u32 = 32768;
    pub const RC_RECEIVER: u32 = 65536;
    pub const GEOFENCE: u32 = 1_048_576;
    pub const AHRS: u32 = 2_097_152;
    pub const BATTERY: u32 = 33_554_432;
    pub const PREARM_CHECK: u32 = 268_435_456;
}

/// `MAV_PARAM_TYPE`: every PacFlyer parameter is a float (PARAM_FLOAT capability).
pub const MAV_PARAM_TYPE_REAL32: u8 = 9;

/// `MAV_CMD` numbers handled by the command protocol or the mission.
pub mod cmd {
    pub const NAV_WAYPOINT: u16 = 16;
    pub const NAV_LOITER_UNLIM: u16 = 17;
    pub const NAV_LOITER_TURNS: u16 = 18;
    pub const NAV_LOITER_TIME: u16 = 19;
    pub const NAV_RETURN_TO_LAUNCH: u16 = 20;
    pub const NAV_LAND: u16 = 21;
    pub const NAV_TAKEOFF: u16 = 22;
    pub const NAV_LOITER_TO_ALT: u16 = 31;
    pub const NAV_VTOL_TAKEOFF: u16 = 84;
    pub const NAV_VTOL_LAND: u16 = 85;
    pub const NAV_DELAY: u16 = 93;
    pub const CONDITION_DELAY: u16 = 112;
    pub const DO_SET_MODE: u16 = 176;
    pub const DO_JUMP: u16 = 177;
    pub const DO_CHANGE_SPEED: u16 = 178;
    pub const DO_SET_HOME: u16 = 179;
    pub const DO_LAND_START: u16 = 189;
    pub const DO_REPOSITION: u16 = 192;
    pub const DO_MOTOR_TEST: u16 = 209;
    pub const PREFLIGHT_CALIBRATION: u16 = 241;
    /// PREFLIGHT_CALIBRATION param5 for the one-position ("simple") accelerometer
    /// calibration (ArduPilot).
    pub const CALIBRATION_ACCEL_SIMPLE: f32 = 4.0;
    /// PREFLIGHT_CALIBRATION param5 for the board-level trim (ArduPilot: AHRS_TRIM_X/Y).
    pub const CALIBRATION_ACCEL_TRIM: f32 = 2.0;
    /// PREFLIGHT_CALIBRATION param5 for the six-position accelerometer calibration.
    pub const CALIBRATION_ACCEL_SIX: f32 = 1.0;
    /// ArduPilot's MAV_CMD_ACCELCAL_VEHICLE_POS: the vehicle asks for a position, the ground
    /// station answers that it is placed (param1 the position, 1-6).
    pub const ACCELCAL_VEHICLE_POS: u16 = 42429;
    pub const MISSION_START: u16 = 300;
    pub const COMPONENT_ARM_DISARM: u16 = 400;
    pub const GET_HOME_POSITION: u16 = 410;
    pub const GET_MESSAGE_INTERVAL: u16 = 510;
    pub const SET_MESSAGE_INTERVAL: u16 = 511;
    pub const REQUEST_MESSAGE: u16 = 512;
    pub const REQUEST_AUTOPILOT_CAPABILITIES: u16 = 520;
    pub const DO_VTOL_TRANSITION: u16 = 3000;
    pub const DO_FENCE_ENABLE: u16 = 207;
    /// Fence list items (MAV_MISSION_TYPE_FENCE).
    pub const NAV_FENCE_RETURN_POINT: u16 = 5000;
    pub const NAV_FENCE_POLYGON_VERTEX_INCLUSION: u16 = 5001;
    pub const NAV_FENCE_POLYGON_VERTEX_EXCLUSION: u16 = 5002;
    pub const NAV_FENCE_CIRCLE_INCLUSION: u16 = 5003;
    pub const NAV_FENCE_CIRCLE_EXCLUSION: u16 = 5004;
    /// The rally list's only item (MAV_MISSION_TYPE_RALLY).
    pub const NAV_RALLY_POINT: u16 = 5100;
    /// COMPONENT_ARM_DISARM param2 that skips the pre-arm checks (ArduPilot convention).
    pub const ARM_FORCE_MAGIC: f32 = 21196.0;
}

/// `MAV_RESULT` (COMMAND_ACK `result`).
pub mod result {
    pub const ACCEPTED: u8 = 0;
    pub const TEMPORARILY_REJECTED: u8 = 1;
    pub const DENIED: u8 = 2;
    pub const UNSUPPORTED: u8 = 3;
    pub const FAILED: u8 = 4;
}

/// `MAV_MISSION_RESULT` (MISSION_ACK `type`).
pub mod mission_result {
    pub const ACCEPTED: u8 = 0;
    pub const ERROR: u8 = 1;
    pub const UNSUPPORTED_FRAME: u8 = 2;
    pub const UNSUPPORTED: u8 = 3;
    pub const NO_SPACE: u8 = 4;
    pub const INVALID: u8 = 5;
    /// INVALID_PARAM1..INVALID_PARAM7 are `INVALID_PARAM1 + (n - 1)`.
    pub const INVALID_PARAM1: u8 = 6;
    pub const INVALID_PARAM2: u8 = 7;
    pub const INVALID_PARAM5_X: u8 = 10;
    pub const INVALID_PARAM6_Y: u8 = 11;
    pub const INVALID_PARAM7: u8 = 12;
    pub const INVALID_SEQUENCE: u8 = 13;
    pub const DENIED: u8 = 14;
    pub const OPERATION_CANCELLED: u8 = 15;
}

/// `MAV_MISSION_TYPE`.
pub mod mission_type {
    pub const MISSION: u8 = 0;
    pub const FENCE: u8 = 1;
    pub const RALLY: u8 = 2;
    pub const ALL: u8 = 255;
}

/// `MAV_FRAME`.
pub mod frame {
    pub const GLOBAL: u8 = 0;
    pub const MISSION: u8 = 2;
    pub const GLOBAL_RELATIVE_ALT: u8 = 3;
    pub const GLOBAL_INT: u8 = 5;
    pub const GLOBAL_RELATIVE_ALT_INT: u8 = 6;
    pub const GLOBAL_TERRAIN_ALT: u8 = 10;
    pub const GLOBAL_TERRAIN_ALT_INT: u8 = 11;
}

/// `MAV_SEVERITY` (STATUSTEXT).
pub mod severity {
    pub const EMERGENCY: u8 = 0;
    pub const ALERT: u8 = 1;
    pub const CRITICAL: u8 = 2;
    pub const ERROR: u8 = 3;
    pub const WARNING: u8 = 4;
    pub const NOTICE: u8 = 5;
    pub const INFO: u8 = 6;
    pub const DEBUG: u8 = 7;
}

/// `MAV_LANDED_STATE` (EXTENDED_SYS_STATE).
pub mod landed_state {
    pub const UNDEFINED: u8 = 0;
    pub const ON_GROUND: u8 = 1;
    pub const IN_AIR: u8 = 2;
    pub const TAKEOFF: u8 = 3;
    pub const LANDING: u8 = 4;
}

/// `MAV_VTOL_STATE` (EXTENDED_SYS_STATE).
pub mod vtol_state {
    pub const UNDEFINED: u8 = 0;
    pub const TRANSITION_TO_FW: u8 = 1;
    pub const TRANSITION_TO_MC: u8 = 2;
    pub const MC: u8 = 3;
    pub const FW: u8 = 4;
}

/// `MAV_PROTOCOL_CAPABILITY` bits (AUTOPILOT_VERSION `capabilities`).
pub mod capability {
    pub const MISSION_FLOAT: u64 = 1;
    pub const PARAM_FLOAT: u64 = 2;
    pub const MISSION_INT: u64 = 4;
    pub const COMMAND_INT: u64 = 8;
    pub const FTP: u64 = 32;
    pub const MAVLINK2: u64 = 8192;
    pub const MISSION_FENCE: u64 = 16384;
    pub const MISSION_RALLY: u64 = 32768;
}

/// `MAV_DATA_STREAM` (REQUEST_DATA_STREAM `req_stream_id`), as ArduPilot groups them.
pub mod data_stream {
    pub const ALL: u8 = 0;
    pub const RAW_SENSORS: u8 = 1;
    pub const EXTENDED_STATUS: u8 = 2;
    pub const RC_CHANNELS: u8 = 3;
    pub const RAW_CONTROLLER: u8 = 4;
    pub const POSITION: u8 = 6;
    pub const EXTRA1: u8 = 10;
    pub const EXTRA2: u8 = 11;
    pub const EXTRA3: u8 = 12;
}

/// `GPS_FIX_TYPE`.
pub mod gps_fix {
    pub const NO_GPS: u8 = 0;
    pub const NO_FIX: u8 = 1;
    pub const FIX_2D: u8 = 2;
    pub const FIX_3D: u8 = 3;
}

/// `MAV_BATTERY_FUNCTION_ALL` / `MAV_BATTERY_TYPE_LIPO`.
pub const MAV_BATTERY_FUNCTION_ALL: u8 = 1;
pub const MAV_BATTERY_TYPE_LIPO: u8 = 1;

/// `MAV_BATTERY_CHARGE_STATE` (ArduPilot `get_mavlink_charge_state`).
pub mod charge_state {
    pub const OK: u8 = 1;
    pub const LOW: u8 = 2;
    pub const CRITICAL: u8 = 3;
    pub const UNHEALTHY: u8 = 6;
}
