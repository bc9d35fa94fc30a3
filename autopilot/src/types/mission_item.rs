//! One mission item, as `MISSION_ITEM_INT` carries it (the stored form of the mission).
//! Item 0 is home, as on ArduPilot.

/// A mission item. `x`/`y` are latitude/longitude in 1e-7 deg for global frames (or local
/// metres x 1e4 for local frames, as MAVLink defines); `z` is altitude in metres in `frame`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MissionItem {
    pub seq: u16,
    /// `MAV_FRAME` number (0 global AMSL, 3 global relative to home, 10 terrain...).
    pub frame: u8,
    /// `MAV_CMD` number.
    pub command: u16,
    pub current: bool,
    pub autocontinue: bool,
    pub param1: f32,
    pub param2: f32,
    pub param3: f32,
    pub param4: f32,
    pub x: i32,
    pub y: i32,
    pub z: f32,
}
