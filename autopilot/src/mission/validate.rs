//! Which mission, fence and rally items this autopilot accepts, answered with
//! `MAV_MISSION_RESULT` codes.
//!
//! The executor flies exactly the commands in [`SUPPORTED_COMMANDS`]; anything else is refused
//! at upload (`MAV_MISSION_UNSUPPORTED`) rather than skipped in flight. Fence lists are checked
//! as a whole while they arrive ([`ListCheck`]): a polygon's vertices carry the same vertex
//! count, follow each other, number at least 3 and all arrive; so a list that passes the last
//! item is complete, and a bad one is refused before it replaces the stored list.

use crate::flash::FlashStr;
use crate::mavlink::consts::{cmd, frame, mission_result as mr};
use crate::mission::store::ListKind;
use crate::texts;
use crate::types::mission_item::MissionItem;

/// Why an item was refused: the MISSION_ACK result and, for fence and rally lists, the
/// STATUSTEXT that says what is wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Refused {
    pub result: u8,
    pub text: Option<FlashStr>,
}

impl From<u8> for Refused {
    fn from(result: u8) -> Self {
        Refused { result, text: None }
    }
}

fn refused(result: u8, text: FlashStr) -> Refused {
    Refused { result, text: Some(text) }
}

/// The state of a fence upload between its items (a few bytes, held by the upload).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ListCheck {
    /// Vertices still due in the current polygon.
    polygon_left: u8,
    /// The current polygon's vertex count and command.
    polygon_count: u8,
    polygon_command: u16,
    /// A return point has arrived.
    has_return: bool,
}

/// Largest circle fence radius accepted, m (assumed: a glider's whole flying area; catches a
/// radius in cm or feet x 100).
pub const FENCE_RADIUS_MAX_M: f32 = 100_000.0;

/// Checks item `item.seq` of a list `kind` of `count` items, items arriving in order.
pub fn validate_list(
    kind: ListKind,
    item: &MissionItem,
    count: u16,
    check: &mut ListCheck,
) -> Result<(), Refused> {
    match kind {
        ListKind::Mission => validate(item, count).map_err(Refused::from),
        ListKind::Fence => validate_fence(item, count, check),
        ListKind::Rally => validate_rally(item),
    }
}

fn is_global(f: u8) -> bool {
    matches!(
        f,
        frame::GLOBAL
            | frame::GLOBAL_RELATIVE_ALT
            | frame::GLOBAL_INT
            | frame::GLOBAL_RELATIVE_ALT_INT
    )
}

/// Frame and horizontal position of a fence or rally item.
fn check_position(item: &MissionItem) -> Result<(), Refused> {
    if !is_global(item.frame) {
        return Err(Refused::from(mr::UNSUPPORTED_FRAME));
    }
    if !(-LAT_MAX_E7..=LAT_MAX_E7).contains(&item.x) {
        return Err(refused(mr::INVALID_PARAM5_X, texts::LIST_BAD_POSITION));
    }
    if !(-LON_MAX_E7..=LON_MAX_E7).contains(&item.y) {
        return Err(refused(mr::INVALID_PARAM6_Y, texts::LIST_BAD_POSITION));
    }
    Ok(())
}

/// One fence item (MAV_CMD_NAV_FENCE_*), in upload order.
fn validate_fence(item: &MissionItem, count: u16, check: &mut ListCheck) -> Result<(), Refused> {
    let c = item.command;
    let polygon = c == cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION
        || c == cmd::NAV_FENCE_POLYGON_VERTEX_EXCLUSION;
    let circle = c == cmd::NAV_FENCE_CIRCLE_INCLUSION || c == cmd::NAV_FENCE_CIRCLE_EXCLUSION;
    if !(polygon || circle || c == cmd::NAV_FENCE_RETURN_POINT) {
        return Err(Refused::from(mr::UNSUPPORTED));
    }
    check_position(item)?;
    if check.polygon_left > 0 {
        // Inside a polygon: only its next vertex may come.
        let n = item.param1;
        if c != check.polygon_command || n != check.polygon_count as f32 {
            return Err(refused(mr::INVALID_PARAM1, texts::FENCE_VERTEX_COUNT));
        }
        check.polygon_left -= 1;
        return Ok(());
    }
    if polygon {
        let n = item.param1;
        if !((3.0..=255.0).contains(&n) && n == (n as u8) as f32) {
            return Err(refused(mr::INVALID_PARAM1, texts::FENCE_FEW_VERTICES));
        }
        if item.seq as u32 + n as u32 > count as u32 {
            return Err(refused(mr::INVALID_PARAM1, texts::FENCE_POLYGON_CUT));
        }
        *check = ListCheck {
            polygon_left: n as u8 - 1,
            polygon_count: n as u8,
            polygon_command: c,
            ..*check
        };
        return Ok(());
    }
    if circle {
        let r = item.param1;
        if !(r > 0.0 && r <= FENCE_RADIUS_MAX_M) {
            return Err(refused(mr::INVALID_PARAM1, texts::FENCE_BAD_RADIUS));
        }
        return Ok(());
    }
    if check.has_return {
        return Err(refused(mr::INVALID, texts::FENCE_TWO_RETURNS));
    }
    if !(ALT_MIN_M..=ALT_MAX_M).contains(&item.z) {
        return Err(Refused::from(mr::INVALID_PARAM7));
    }
    check.has_return = true;
    Ok(())
}

/// One rally point (MAV_CMD_NAV_RALLY_POINT).
fn validate_rally(item: &MissionItem) -> Result<(), Refused> {
    if item.command != cmd::NAV_RALLY_POINT {
        return Err(Refused::from(mr::UNSUPPORTED));
    }
    check_position(item)?;
    if !(ALT_MIN_M..=ALT_MAX_M).contains(&item.z) {
        return Err(Refused::from(mr::INVALID_PARAM7));
    }
    Ok(())
}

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
    let global = is_global(item.frame);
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

    fn fence_item(seq: u16, command: u16, param1: f32) -> MissionItem {
        MissionItem { command, param1, param4: 0.0, z: 0.0, frame: frame::GLOBAL_INT, ..wp(seq) }
    }

    /// Validates `items` in order as one upload: the first refusal, with its index.
    fn check_fence(items: &[MissionItem]) -> Result<(), (usize, Refused)> {
        let mut check = ListCheck::default();
        for (i, it) in items.iter().enumerate() {
            validate_list(ListKind::Fence, it, items.len() as u16, &mut check)
                .map_err(|e| (i, e))?;
        }
        Ok(())
    }

    #[test]
    fn fence_lists_are_checked_as_a_whole() {
        use cmd::*;
        let v = |seq, n| fence_item(seq, NAV_FENCE_POLYGON_VERTEX_INCLUSION, n);
        let good = [
            fence_item(0, NAV_FENCE_RETURN_POINT, 0.0),
            v(1, 3.0),
            v(2, 3.0),
            v(3, 3.0),
            fence_item(4, NAV_FENCE_CIRCLE_EXCLUSION, 20.0),
        ];
        assert_eq!(check_fence(&good), Ok(()));
        // Two vertices only.
        let r = check_fence(&[v(0, 2.0), v(1, 2.0)]).unwrap_err();
        assert_eq!((r.0, r.1.result), (0, mr::INVALID_PARAM1));
        assert_eq!(r.1.text, Some(texts::FENCE_FEW_VERTICES));
        // A polygon of 4 in a list that ends after 3 of them.
        let r = check_fence(&[v(0, 4.0), v(1, 4.0), v(2, 4.0)]).unwrap_err();
        assert_eq!((r.0, r.1.text), (0, Some(texts::FENCE_POLYGON_CUT)));
        // The count changes inside a polygon; an exclusion vertex inside an inclusion polygon;
        // a circle cutting a polygon.
        for bad in [
            v(2, 4.0),
            fence_item(2, NAV_FENCE_POLYGON_VERTEX_EXCLUSION, 3.0),
            fence_item(2, NAV_FENCE_CIRCLE_INCLUSION, 50.0),
        ] {
            let r = check_fence(&[v(0, 3.0), v(1, 3.0), bad, v(3, 3.0)]).unwrap_err();
            assert_eq!((r.0, r.1.result), (2, mr::INVALID_PARAM1));
            assert_eq!(r.1.text, Some(texts::FENCE_VERTEX_COUNT));
        }
        // Radius, fractional counts, a second return point, positions, frames, commands.
        for (bad, result) in [
            (fence_item(0, NAV_FENCE_CIRCLE_INCLUSION, 0.0), mr::INVALID_PARAM1),
            (fence_item(0, NAV_FENCE_CIRCLE_INCLUSION, -5.0), mr::INVALID_PARAM1),
            (fence_item(0, NAV_FENCE_CIRCLE_INCLUSION, f32::NAN), mr::INVALID_PARAM1),
            (v(0, 3.5), mr::INVALID_PARAM1),
            (MissionItem { x: 900_000_001, ..v(0, 3.0) }, mr::INVALID_PARAM5_X),
            (MissionItem { y: -1_800_000_001, ..v(0, 3.0) }, mr::INVALID_PARAM6_Y),
            (MissionItem { frame: frame::MISSION, ..v(0, 3.0) }, mr::UNSUPPORTED_FRAME),
            (fence_item(0, cmd::NAV_WAYPOINT, 0.0), mr::UNSUPPORTED),
            (fence_item(0, NAV_RALLY_POINT, 0.0), mr::UNSUPPORTED),
        ] {
            assert_eq!(check_fence(&[bad]).unwrap_err().1.result, result, "{bad:?}");
        }
        let two = [
            fence_item(0, NAV_FENCE_RETURN_POINT, 0.0),
            fence_item(1, NAV_FENCE_RETURN_POINT, 0.0),
        ];
        assert_eq!(
            check_fence(&two).unwrap_err(),
            (1, refused(mr::INVALID, texts::FENCE_TWO_RETURNS))
        );
    }

    #[test]
    fn rally_points() {
        let mut c = ListCheck::default();
        let rp = MissionItem { command: cmd::NAV_RALLY_POINT, ..wp(0) };
        assert_eq!(validate_list(ListKind::Rally, &rp, 1, &mut c), Ok(()));
        let bad = MissionItem { command: cmd::NAV_WAYPOINT, ..rp };
        assert_eq!(
            validate_list(ListKind::Rally, &bad, 1, &mut c).unwrap_err().result,
            mr::UNSUPPORTED
        );
        let high = MissionItem { z: 20_000.0, ..rp };
        assert_eq!(
            validate_list(ListKind::Rally, &high, 1, &mut c).unwrap_err().result,
            mr::INVALID_PARAM7
        );
        let far = MissionItem { x: i32::MAX, ..rp };
        assert_eq!(
            validate_list(ListKind::Rally, &far, 1, &mut c).unwrap_err().result,
            mr::INVALID_PARAM5_X
        );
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
