//! Which mission items this autopilot accepts, answered with `MAV_MISSION_RESULT` codes.
//!
//! The executor flies exactly the commands in [`SUPPORTED_COMMANDS`]; anything else is refused
//! at upload (`MAV_MISSION_UNSUPPORTED`) rather than skipped in flight.

use crate::mavlink::consts::{cmd, frame, mission_result as mr};
use crate::types::mission_item::MissionItem;

/// Commands a mission may contain.
pub const SUPPORTED_COMMANDS: [u16; 14] = [
    cmd::NAV_WAYPOINT,
    cmd::NAV_LOITER_UNLIM,
    cmd::NAV_LOITER_TURNS,
    cmd::NAV_LOITER_TIME,
    cmd::NAV_RETURN_TO_LAUNCH,
    cmd::NAV_LAND,
    cmd::NAV_TAKEOFF,
    cmd::NAV_LOITER_TO_ALT,
    cmd::NAV_VTOL_TAKEOFF,
    cmd::NAV_VTOL_LAND,
    cmd::DO_JUMP,
    cmd::DO_CHANGE_SPEED,
    cmd::DO_SET_HOME,
    cmd::DO_VTOL_TRANSITION,
];

/// Altitude limits of a mission item, m (assumed: below the lowest land surface, and far above
/// what a 5 kg VTOL glider flies; catches unit mistakes such as centimetres or feet x 100).
pub const ALT_MIN_M: f32 = -500.0;
pub const ALT_MAX_M: f32 = 10_000.0;
/// DO_CHANGE_SPEED upper bound, m/s (assumed: well above the airframe's cruise speed).
pub const SPEED_MAX_M_S: f32 = 60.0;

const LAT_MAX_E7: i32 = 900_000_000;
const LON_MAX_E7: i32 = 1_800_000_000;

/// True for the commands that fly to a position (x/y are a location).
fn is_nav(command: u16) -> bool {
    command < 100 // MAV_CMD_NAV_LAST, as the MAVLink spec numbers them
}

/// Checks item `item.seq` of a mission of `count` items (item 0 is home and always accepted:
/// the vehicle replaces it with its home, as ArduPilot does).
pub fn validate(item: &MissionItem, count: u16) -> Result<(), u8> {
    if item.seq == 0 {
        return Ok(());
    }
    if !SUPPORTED_COMMANDS.contains(&item.command) {
        return Err(mr::UNSUPPORTED);
    }
    let global = matches!(
        item.frame,
        frame::GLOBAL
            | frame::GLOBAL_RELATIVE_ALT
            | frame::GLOBAL_INT
            | frame::GLOBAL_RELATIVE_ALT_INT
    );
    // RTL carries no position: QGroundControl sends it in MAV_FRAME_MISSION.
    let positionless = item.command == cmd::NAV_RETURN_TO_LAUNCH && item.frame == frame::MISSION;
    if is_nav(item.command) && !positionless {
        if !global {
            return Err(mr::UNSUPPORTED_FRAME);
        }
    } else if !(global || item.frame == frame::MISSION) {
        return Err(mr::UNSUPPORTED_FRAME);
    }
    // NaN is MAVLink's "unchanged / default" for params 1-4; infinities are not.
    let params = [item.param1, item.param2, item.param3, item.param4];
    if let Some(i) = params.iter().position(|p| p.is_infinite()) {
        return Err(mr::INVALID_PARAM1 + i as u8);
    }
    if is_nav(item.command) {
        if !(-LAT_MAX_E7..=LAT_MAX_E7).contains(&item.x) {
            return Err(mr::INVALID_PARAM5_X);
        }
        if !(-LON_MAX_E7..=LON_MAX_E7).contains(&item.y) {
            return Err(mr::INVALID_PARAM6_Y);
        }
        if !(ALT_MIN_M..=ALT_MAX_M).contains(&item.z) {
            return Err(mr::INVALID_PARAM7);
        }
    }
    match item.command {
        cmd::NAV_TAKEOFF | cmd::NAV_VTOL_TAKEOFF if item.z <= 0.0 => Err(mr::INVALID_PARAM7),
        cmd::NAV_LOITER_TIME | cmd::NAV_LOITER_TURNS
            if item.param1.is_nan() || item.param1 < 0.0 =>
        {
            Err(mr::INVALID_PARAM1)
        }
        cmd::DO_JUMP => {
            let target = item.param1;
            if !(1.0..count as f32).contains(&target) || target == item.seq as f32 {
                Err(mr::INVALID_PARAM1)
            } else if item.param2.is_nan() || item.param2 < -1.0 {
                Err(mr::INVALID_PARAM2)
            } else {
                Ok(())
            }
        }
        cmd::DO_CHANGE_SPEED if !(item.param2 >= -2.0 && item.param2 <= SPEED_MAX_M_S) => {
            Err(mr::INVALID_PARAM2)
        }
        cmd::DO_VTOL_TRANSITION if item.param1 != 3.0 && item.param1 != 4.0 => {
            Err(mr::INVALID_PARAM1)
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp(seq: u16) -> MissionItem {
        MissionItem {
            seq,
            frame: frame::GLOBAL_RELATIVE_ALT_INT,
            command: cmd::NAV_WAYPOINT,
            autocontinue: true,
            x: 473_977_420,
            y: 85_455_940,
            z: 30.0,
            param4: f32::NAN,
            ..Default::default()
        }
    }

    #[test]
    fn accepts_and_rejects_with_the_right_code() {
        assert_eq!(validate(&wp(1), 3), Ok(()));
        assert_eq!(validate(&MissionItem { command: 31_000, ..wp(1) }, 3), Err(mr::UNSUPPORTED));
        assert_eq!(validate(&MissionItem { frame: 1, ..wp(1) }, 3), Err(mr::UNSUPPORTED_FRAME));
        assert_eq!(
            validate(&MissionItem { frame: frame::GLOBAL_TERRAIN_ALT_INT, ..wp(1) }, 3),
            Err(mr::UNSUPPORTED_FRAME)
        );
        assert_eq!(
            validate(&MissionItem { x: 950_000_000, ..wp(1) }, 3),
            Err(mr::INVALID_PARAM5_X)
        );
        assert_eq!(validate(&MissionItem { y: i32::MIN, ..wp(1) }, 3), Err(mr::INVALID_PARAM6_Y));
        assert_eq!(validate(&MissionItem { z: 1e6, ..wp(1) }, 3), Err(mr::INVALID_PARAM7));
        assert_eq!(validate(&MissionItem { z: f32::NAN, ..wp(1) }, 3), Err(mr::INVALID_PARAM7));
        assert_eq!(
            validate(&MissionItem { param3: f32::INFINITY, ..wp(1) }, 3),
            Err(mr::INVALID_PARAM1 + 2)
        );
        // Item 0 is home: anything goes.
        assert_eq!(validate(&MissionItem { command: 31_000, frame: 99, ..wp(0) }, 3), Ok(()));
    }

    #[test]
    fn command_specific_checks() {
        let jump = |target: f32| MissionItem {
            command: cmd::DO_JUMP,
            frame: frame::MISSION,
            param1: target,
            param2: 2.0,
            ..wp(2)
        };
        assert_eq!(validate(&jump(1.0), 4), Ok(()));
        assert_eq!(validate(&jump(4.0), 4), Err(mr::INVALID_PARAM1));
        assert_eq!(validate(&jump(2.0), 4), Err(mr::INVALID_PARAM1));
        let tr = |p1: f32| MissionItem {
            command: cmd::DO_VTOL_TRANSITION,
            frame: 2,
            param1: p1,
            ..wp(1)
        };
        assert_eq!(validate(&tr(4.0), 3), Ok(()));
        assert_eq!(validate(&tr(5.0), 3), Err(mr::INVALID_PARAM1));
        let to = MissionItem { command: cmd::NAV_VTOL_TAKEOFF, z: 0.0, ..wp(1) };
        assert_eq!(validate(&to, 3), Err(mr::INVALID_PARAM7));
        let spd = MissionItem { command: cmd::DO_CHANGE_SPEED, frame: 2, param2: 500.0, ..wp(1) };
        assert_eq!(validate(&spd, 3), Err(mr::INVALID_PARAM2));
    }
}
