//! The ground-visible texts of the core that are not rows of a table: STATUSTEXTs of the
//! vehicle's events and failsafes, and the pieces of its refusal texts. They are
//! [`FlashStr`]s, so on the AVR they stay in flash instead of costing their length in SRAM
//! (see [`crate::flash`]). The tables keep their own texts: pre-arm checks
//! (`flight::arming`), flight modes (`types::modes`), transition events (`control::transition`).
//!
//! Ground stations and the end-to-end tests match several of these, so they are ArduPilot's
//! words where ArduPilot has them; the test below holds every one byte for byte.

use crate::flash::FlashStr;
use crate::flash_str;

// Arming and disarming (flight/mod.rs, flight/tasks.rs).
pub const ARMING_MOTORS: FlashStr = flash_str!("Arming motors");
pub const DISARMING_MOTORS: FlashStr = flash_str!("Disarming motors");
pub const DISARMING_LANDED: FlashStr = flash_str!("Disarming: landed");
pub const AUTO_DISARMED: FlashStr = flash_str!("Auto disarmed");

// Take-off and landing.
pub const TAKEOFF_STARTED: FlashStr = flash_str!("Takeoff started");
pub const TAKEOFF_COMPLETE: FlashStr = flash_str!("Takeoff complete");
pub const LAND_COMPLETE: FlashStr = flash_str!("Land complete");
pub const HOME_SET: FlashStr = flash_str!("Home set");

// Transitions commanded by the vehicle (their progress: `control::transition`).
pub const TRANSITION_STARTED: FlashStr = flash_str!("Transition started");
pub const BACK_TRANSITION_STARTED: FlashStr = flash_str!("Back transition started");
pub const ASSIST_AIRSPEED_LOW: FlashStr = flash_str!("Assist: airspeed low");
pub const ASSIST_ANGLE: FlashStr = flash_str!("Angle assist");
pub const ASSIST_ALT: FlashStr = flash_str!("Alt assist");

// The IMU failsafe (flight/tasks.rs).
pub const IMU_LOST: FlashStr = flash_str!("IMU lost: motors off");
pub const IMU_BACK: FlashStr = flash_str!("IMU back: control resumed");

// Estimator milestones.
pub const AHRS_CONVERGED: FlashStr = flash_str!("AHRS: attitude converged");
pub const EKF_USING_GPS: FlashStr = flash_str!("EKF: using GPS");
pub const GPS_FIX_LOST: FlashStr = flash_str!("GPS: fix lost");
pub const AIRSPEED_FAILED: FlashStr = flash_str!("Airspeed sensor failed: using synthetic");
pub const AIRSPEED_RECOVERED: FlashStr = flash_str!("Airspeed sensor recovered");
pub const COMPASS_UNHEALTHY: FlashStr = flash_str!("Compass unhealthy");
pub const COMPASS_HEALTHY: FlashStr = flash_str!("Compass healthy again");
pub const BARO_UNHEALTHY: FlashStr = flash_str!("Baro unhealthy: GPS altitude");
pub const BARO_HEALTHY: FlashStr = flash_str!("Baro healthy again");
pub const VIBRATION_ON: FlashStr = flash_str!("Vibration compensation ON");
pub const VIBRATION_OFF: FlashStr = flash_str!("Vibration compensation OFF");
pub const GYRO_BIAS_JUMP: FlashStr = flash_str!("Gyro bias jump: re-learning");
pub const GYRO_BIAS_LEARNT: FlashStr = flash_str!("Gyro bias re-learnt");

// AUTO.
pub const AUTO_BAD_TRANSITION: FlashStr = flash_str!("AUTO: bad transition");
pub const AUTO_LANDING: FlashStr = flash_str!("AUTO: landing");
pub const AUTO_DONE_LANDED: FlashStr = flash_str!("AUTO: mission done, landed");
pub const AUTO_DONE_HOLDING: FlashStr = flash_str!("AUTO: mission done, holding");
pub const AUTO_BAD_ITEM: FlashStr = flash_str!("AUTO: bad item, holding");

// Failsafes (the RC short failsafe's warning, then the actions of `failsafe`).
pub const RC_FAILSAFE: FlashStr = flash_str!("RC failsafe");
pub const RC_FAILSAFE_RTL: FlashStr = flash_str!("RC failsafe: RTL");
pub const RC_FAILSAFE_QLAND: FlashStr = flash_str!("RC failsafe: QLAND");
pub const GCS_FAILSAFE_RTL: FlashStr = flash_str!("GCS failsafe: RTL");
pub const GCS_FAILSAFE_QRTL: FlashStr = flash_str!("GCS failsafe: QRTL");
pub const GCS_FAILSAFE_QLAND: FlashStr = flash_str!("GCS failsafe: QLAND");
pub const FAILSAFE_QLAND: FlashStr = flash_str!("Failsafe: QLAND");
pub const POSITION_LOST_QLAND: FlashStr = flash_str!("Position lost: QLAND");
pub const COMPASS_LOST_QLAND: FlashStr = flash_str!("Compass lost: QLAND");
pub const HOVER_LIMIT_QLAND: FlashStr = flash_str!("Hover at its thrust limit (wind?): QLAND");
pub const WIND_LIMIT_RTL: FlashStr = flash_str!("Wind over the limit: RTL");
pub const WIND_NO_WAY_QLAND: FlashStr = flash_str!("Wind: no way home: QLAND");

// Refusals (`flight::status`, `flight::arming`, the ground side's own).
pub const MODE_CHANGE_FAILED: FlashStr = flash_str!("Mode change failed: ");
pub const MODE_NOT_IMPLEMENTED: FlashStr = flash_str!("Mode not implemented: ");
pub const REQUIRES_POSITION: FlashStr = flash_str!("requires position");
pub const REQUIRES_ALTITUDE: FlashStr = flash_str!("requires altitude");
pub const HOME_NOT_SET: FlashStr = flash_str!("home not set");
pub const NO_MISSION: FlashStr = flash_str!("no mission");
pub const MISSION_TOO_BIG: FlashStr = flash_str!("Mission too big: max ");
pub const ITEMS: FlashStr = flash_str!(" items");
pub const FENCE_TOO_BIG: FlashStr = flash_str!("Fence too big: max ");
pub const RALLY_TOO_BIG: FlashStr = flash_str!("Rally too big: max ");

// Fence breaches (`fence`; composed in `autopilot`).
pub const FENCE_BREACHED: FlashStr = flash_str!("Fence breached:");
pub const FENCE_CLEARED: FlashStr = flash_str!("Fence breach cleared");
pub const FENCE_MAX_ALT: FlashStr = flash_str!("max alt");
pub const FENCE_MIN_ALT: FlashStr = flash_str!("min alt");
pub const FENCE_CIRCLE: FlashStr = flash_str!("circle");
pub const FENCE_POLYGON: FlashStr = flash_str!("polygon");

// Fence and rally uploads refused (`mission::validate`).
pub const FENCE_FEW_VERTICES: FlashStr = flash_str!("Fence: polygon needs 3 or more vertices");
pub const FENCE_VERTEX_COUNT: FlashStr = flash_str!("Fence: polygon vertex count mismatch");
pub const FENCE_POLYGON_CUT: FlashStr = flash_str!("Fence: polygon incomplete");
pub const FENCE_BAD_RADIUS: FlashStr = flash_str!("Fence: circle radius must be > 0");
pub const FENCE_TWO_RETURNS: FlashStr = flash_str!("Fence: more than one return point");
pub const LIST_BAD_POSITION: FlashStr = flash_str!("Fence/rally: position out of range");
pub const ON_GROUND: FlashStr = flash_str!("on ground");
pub const COMMAND_REFUSED: FlashStr = flash_str!("Command refused: ");
pub const NOT_ARMED: FlashStr = flash_str!("not armed");
pub const WRONG_MODE: FlashStr = flash_str!("wrong mode");
pub const ALREADY_FLYING: FlashStr = flash_str!("already flying");
pub const BAD_ALTITUDE: FlashStr = flash_str!("bad altitude");
pub const IN_TRANSITION: FlashStr = flash_str!("in transition");
pub const NO_ATTITUDE: FlashStr = flash_str!("no attitude");
pub const PREARM_CHECKS_FAILED: FlashStr = flash_str!("PreArm: checks failed");
/// The prefix of every pre-arm text, and the separator of a combined one.
pub const PREARM: FlashStr = flash_str!("PreArm: ");
pub const LIST_SEPARATOR: FlashStr = flash_str!(", ");
pub const DISARM_REFUSED_FLYING: FlashStr =
    flash_str!("Disarm refused: flying (force to override)");
pub const HOME_NO_POSITION: FlashStr = flash_str!("Home: no position yet");
// The accelerometer's level calibration (estimation/accel_cal.rs).
pub const ACCEL_CAL_DONE: FlashStr = flash_str!("Accel calibration: offsets saved");
pub const ACCEL_CAL_NOT_STILL: FlashStr = flash_str!("Accel calibration: hold level and still");
pub const ACCEL_CAL_TOO_LARGE: FlashStr = flash_str!("Accel calibration: offsets too large");
pub const CAL_ARMED: FlashStr = flash_str!("Calibration: disarm first");
// The gyro calibration and the board-level trim (estimation/accel_cal.rs).
pub const GYRO_CAL_DONE: FlashStr = flash_str!("Gyro calibration: bias set");
pub const GYRO_CAL_NOT_STILL: FlashStr = flash_str!("Gyro calibration: hold still");
pub const GYRO_CAL_TOO_LARGE: FlashStr = flash_str!("Gyro calibration: bias too large");
pub const TRIM_DONE: FlashStr = flash_str!("Trim: AHRS_TRIM saved");
pub const TRIM_TOO_LARGE: FlashStr = flash_str!("Trim: over 10 deg, level the airframe");
// The six-position accelerometer calibration (estimation/accel_six.rs): ArduPilot's prompts,
// which ground stations (MAVProxy: "Place ") look for, and its result texts.
pub const PLACE_VEHICLE: [FlashStr; 6] = [
    flash_str!("Place vehicle level and press any key."),
    flash_str!("Place vehicle on its LEFT side and press any key."),
    flash_str!("Place vehicle on its RIGHT side and press any key."),
    flash_str!("Place vehicle nose DOWN and press any key."),
    flash_str!("Place vehicle nose UP and press any key."),
    flash_str!("Place vehicle on its BACK and press any key."),
];
pub const ACCEL6_SUCCESS: FlashStr = flash_str!("Calibration successful");
pub const ACCEL6_FAILED: FlashStr = flash_str!("Calibration FAILED");
pub const ACCEL6_NOT_STILL: FlashStr = flash_str!("Accel calibration: position not held still");
pub const ACCEL6_WRONG_POSITION: FlashStr = flash_str!("Accel calibration: not the position asked");
pub const ACCEL6_BAD_FIT: FlashStr = flash_str!("Accel calibration: fit out of limits");
// The baro's ground calibration (estimation/baro.rs), ArduPilot's text.
pub const BARO_CAL: FlashStr = flash_str!("Updating barometer calibration");
/// Appended to a parameter's name when a PARAM_SET fails.
pub const PARAM_OUT_OF_RANGE: FlashStr = flash_str!(" out of range");
pub const PARAM_NOT_SAVED: FlashStr = flash_str!(" not saved");

// The battery failsafe's "Battery 1 is low 14.02V used 3012 mAh" (`battery`).
pub const BATTERY_IS: FlashStr = flash_str!("Battery 1 is ");
pub const CRITICAL: FlashStr = flash_str!("critical");
pub const LOW: FlashStr = flash_str!("low");
pub const VOLTS_USED: FlashStr = flash_str!("V used ");
pub const MAH: FlashStr = flash_str!(" mAh");

// MAVLink 2 signing (gcs/signing.rs).
pub const SIGNING_ON: FlashStr = flash_str!("Signing: key set");
pub const SIGNING_OFF: FlashStr = flash_str!("Signing: disabled");
pub const SIGNING_NOT_SAVED: FlashStr = flash_str!("Signing: key not saved");
pub const SIGNING_UNSUPPORTED: FlashStr = flash_str!("Signing: not in this build");
pub const SIGNING_NOT_WHILE_ARMED: FlashStr = flash_str!("Signing: not changed while armed");
pub const SIGNING_REJECTED: FlashStr = flash_str!("Signing: rejected ");
pub const SIGNING_UNSIGNED: FlashStr = flash_str!(", unsigned ");
pub const SIGNING_BAD: FlashStr = flash_str!(", bad sig ");
pub const SIGNING_REPLAY: FlashStr = flash_str!(", old ts ");
pub const SIGNING_FULL: FlashStr = flash_str!(", no slot ");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gcs::text::TEXT_LEN;

    /// Every text above with the words it had as a `&'static str` before it moved to flash.
    const ALL: &[(FlashStr, &str)] = &[
        (ARMING_MOTORS, "Arming motors"),
        (DISARMING_MOTORS, "Disarming motors"),
        (DISARMING_LANDED, "Disarming: landed"),
        (AUTO_DISARMED, "Auto disarmed"),
        (TAKEOFF_STARTED, "Takeoff started"),
        (TAKEOFF_COMPLETE, "Takeoff complete"),
        (LAND_COMPLETE, "Land complete"),
        (HOME_SET, "Home set"),
        (TRANSITION_STARTED, "Transition started"),
        (BACK_TRANSITION_STARTED, "Back transition started"),
        (ASSIST_AIRSPEED_LOW, "Assist: airspeed low"),
        (ASSIST_ANGLE, "Angle assist"),
        (ASSIST_ALT, "Alt assist"),
        (IMU_LOST, "IMU lost: motors off"),
        (IMU_BACK, "IMU back: control resumed"),
        (AHRS_CONVERGED, "AHRS: attitude converged"),
        (EKF_USING_GPS, "EKF: using GPS"),
        (GPS_FIX_LOST, "GPS: fix lost"),
        (AIRSPEED_FAILED, "Airspeed sensor failed: using synthetic"),
        (AIRSPEED_RECOVERED, "Airspeed sensor recovered"),
        (COMPASS_UNHEALTHY, "Compass unhealthy"),
        (COMPASS_HEALTHY, "Compass healthy again"),
        (BARO_UNHEALTHY, "Baro unhealthy: GPS altitude"),
        (BARO_HEALTHY, "Baro healthy again"),
        (VIBRATION_ON, "Vibration compensation ON"),
        (VIBRATION_OFF, "Vibration compensation OFF"),
        (GYRO_BIAS_JUMP, "Gyro bias jump: re-learning"),
        (GYRO_BIAS_LEARNT, "Gyro bias re-learnt"),
        (AUTO_BAD_TRANSITION, "AUTO: bad transition"),
        (AUTO_LANDING, "AUTO: landing"),
        (AUTO_DONE_LANDED, "AUTO: mission done, landed"),
        (AUTO_DONE_HOLDING, "AUTO: mission done, holding"),
        (AUTO_BAD_ITEM, "AUTO: bad item, holding"),
        (RC_FAILSAFE, "RC failsafe"),
        (RC_FAILSAFE_RTL, "RC failsafe: RTL"),
        (RC_FAILSAFE_QLAND, "RC failsafe: QLAND"),
        (GCS_FAILSAFE_RTL, "GCS failsafe: RTL"),
        (GCS_FAILSAFE_QRTL, "GCS failsafe: QRTL"),
        (GCS_FAILSAFE_QLAND, "GCS failsafe: QLAND"),
        (FAILSAFE_QLAND, "Failsafe: QLAND"),
        (POSITION_LOST_QLAND, "Position lost: QLAND"),
        (COMPASS_LOST_QLAND, "Compass lost: QLAND"),
        (HOVER_LIMIT_QLAND, "Hover at its thrust limit (wind?): QLAND"),
        (WIND_LIMIT_RTL, "Wind over the limit: RTL"),
        (WIND_NO_WAY_QLAND, "Wind: no way home: QLAND"),
        (MODE_CHANGE_FAILED, "Mode change failed: "),
        (MODE_NOT_IMPLEMENTED, "Mode not implemented: "),
        (REQUIRES_POSITION, "requires position"),
        (REQUIRES_ALTITUDE, "requires altitude"),
        (HOME_NOT_SET, "home not set"),
        (NO_MISSION, "no mission"),
        (MISSION_TOO_BIG, "Mission too big: max "),
        (ITEMS, " items"),
        (FENCE_BREACHED, "Fence breached:"),
        (FENCE_CLEARED, "Fence breach cleared"),
        (FENCE_MAX_ALT, "max alt"),
        (FENCE_MIN_ALT, "min alt"),
        (FENCE_CIRCLE, "circle"),
        (FENCE_POLYGON, "polygon"),
        (FENCE_TOO_BIG, "Fence too big: max "),
        (RALLY_TOO_BIG, "Rally too big: max "),
        (FENCE_FEW_VERTICES, "Fence: polygon needs 3 or more vertices"),
        (FENCE_VERTEX_COUNT, "Fence: polygon vertex count mismatch"),
        (FENCE_POLYGON_CUT, "Fence: polygon incomplete"),
        (FENCE_BAD_RADIUS, "Fence: circle radius must be > 0"),
        (FENCE_TWO_RETURNS, "Fence: more than one return point"),
        (LIST_BAD_POSITION, "Fence/rally: position out of range"),
        (SIGNING_ON, "Signing: key set"),
        (SIGNING_OFF, "Signing: disabled"),
        (SIGNING_NOT_SAVED, "Signing: key not saved"),
        (SIGNING_UNSUPPORTED, "Signing: not in this build"),
        (SIGNING_NOT_WHILE_ARMED, "Signing: not changed while armed"),
        (SIGNING_REJECTED, "Signing: rejected "),
        (SIGNING_UNSIGNED, ", unsigned "),
        (SIGNING_BAD, ", bad sig "),
        (SIGNING_REPLAY, ", old ts "),
        (SIGNING_FULL, ", no slot "),
        (ON_GROUND, "on ground"),
        (COMMAND_REFUSED, "Command refused: "),
        (NOT_ARMED, "not armed"),
        (WRONG_MODE, "wrong mode"),
        (ALREADY_FLYING, "already flying"),
        (BAD_ALTITUDE, "bad altitude"),
        (IN_TRANSITION, "in transition"),
        (NO_ATTITUDE, "no attitude"),
        (PREARM_CHECKS_FAILED, "PreArm: checks failed"),
        (PREARM, "PreArm: "),
        (LIST_SEPARATOR, ", "),
        (DISARM_REFUSED_FLYING, "Disarm refused: flying (force to override)"),
        (HOME_NO_POSITION, "Home: no position yet"),
        (ACCEL_CAL_DONE, "Accel calibration: offsets saved"),
        (ACCEL_CAL_NOT_STILL, "Accel calibration: hold level and still"),
        (ACCEL_CAL_TOO_LARGE, "Accel calibration: offsets too large"),
        (CAL_ARMED, "Calibration: disarm first"),
        (GYRO_CAL_DONE, "Gyro calibration: bias set"),
        (GYRO_CAL_NOT_STILL, "Gyro calibration: hold still"),
        (GYRO_CAL_TOO_LARGE, "Gyro calibration: bias too large"),
        (TRIM_DONE, "Trim: AHRS_TRIM saved"),
        (TRIM_TOO_LARGE, "Trim: over 10 deg, level the airframe"),
        (BARO_CAL, "Updating barometer calibration"),
        (PLACE_VEHICLE[0], "Place vehicle level and press any key."),
        (PLACE_VEHICLE[1], "Place vehicle on its LEFT side and press any key."),
        (PLACE_VEHICLE[2], "Place vehicle on its RIGHT side and press any key."),
        (PLACE_VEHICLE[3], "Place vehicle nose DOWN and press any key."),
        (PLACE_VEHICLE[4], "Place vehicle nose UP and press any key."),
        (PLACE_VEHICLE[5], "Place vehicle on its BACK and press any key."),
        (ACCEL6_SUCCESS, "Calibration successful"),
        (ACCEL6_FAILED, "Calibration FAILED"),
        (ACCEL6_NOT_STILL, "Accel calibration: position not held still"),
        (ACCEL6_WRONG_POSITION, "Accel calibration: not the position asked"),
        (ACCEL6_BAD_FIT, "Accel calibration: fit out of limits"),
        (PARAM_OUT_OF_RANGE, " out of range"),
        (PARAM_NOT_SAVED, " not saved"),
        (BATTERY_IS, "Battery 1 is "),
        (CRITICAL, "critical"),
        (LOW, "low"),
        (VOLTS_USED, "V used "),
        (MAH, " mAh"),
    ];

    #[test]
    fn every_text_reads_back_exactly() {
        for &(text, want) in ALL {
            assert_eq!(text.to_string(), want);
            assert_eq!(text, want);
            assert_eq!(text.len(), want.len());
            assert!(text.len() <= TEXT_LEN, "{want:?} does not fit one STATUSTEXT");
            let mut copy = [0u8; TEXT_LEN];
            let n = text.copy_to(0, &mut copy);
            assert_eq!(&copy[..n], want.as_bytes());
        }
    }
}
