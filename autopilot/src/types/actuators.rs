//! The actuator output vector.
//!
//! The index order is the plant link's wire contract (`HIL_ACTUATOR_CONTROLS.controls`):
//!
//! | index | actuator | range |
//! |---|---|---|
//! | 0 | front-right motor | 0..1 throttle |
//! | 1 | front-left motor | 0..1 throttle |
//! | 2 | rear motor | 0..1 throttle |
//! | 3 | rear tilt servo | -1..1 over +-15 deg (positive = thesis's positive alpha) |
//! | 4 | front tilt servo | 0..1 over 0..90 deg (0 = rotors up, 1 = fully forward) |
//! | 5 | aileron | -1..1 over the surface's travel (positive = right aileron trailing edge up, roll right) |
//! | 6 | elevator | -1..1 over the surface's travel (positive = trailing edge up, pitch up) |
//! | 7 | rudder | -1..1 over the surface's travel (positive = trailing edge right, yaw right) |
//!
//! Indices 8..15 of the wire message are unused (sent as 0).

pub const FRONT_RIGHT_MOTOR: usize = 0;
pub const FRONT_LEFT_MOTOR: usize = 1;
pub const REAR_MOTOR: usize = 2;
pub const REAR_TILT: usize = 3;
pub const FRONT_TILT: usize = 4;
pub const AILERON: usize = 5;
pub const ELEVATOR: usize = 6;
pub const RUDDER: usize = 7;
/// Number of actuator channels in use.
pub const CHANNELS: usize = 8;

/// Normalized actuator commands in wire order (see the module docs for ranges).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActuatorCommands(pub [f32; CHANNELS]);

impl ActuatorCommands {
    /// All motors off, tilt up, surfaces neutral.
    pub const SAFE: ActuatorCommands = ActuatorCommands([0.0; CHANNELS]);

    /// The lower and upper bound of channel `i`.
    pub const fn range(i: usize) -> (f32, f32) {
        match i {
            FRONT_RIGHT_MOTOR | FRONT_LEFT_MOTOR | REAR_MOTOR | FRONT_TILT => (0.0, 1.0),
            _ => (-1.0, 1.0),
        }
    }
}
