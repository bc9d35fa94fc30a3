//! Vehicle states as MAVLink numbers them: shared by the flight state machine that sets them,
//! the transition controller that steps the VTOL state, and the ground side that reports them.

/// MAVLink `MAV_LANDED_STATE` numbering.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum LandedState {
    #[default]
    Undefined = 0,
    OnGround = 1,
    InAir = 2,
    Takeoff = 3,
    Landing = 4,
}

/// MAVLink `MAV_VTOL_STATE` numbering (EXTENDED_SYS_STATE).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum VtolState {
    #[default]
    Undefined = 0,
    TransitionToFw = 1,
    TransitionToMc = 2,
    Mc = 3,
    Fw = 4,
}
