//! The plant process and the autopilot agree on the wire contract of `HIL_ACTUATOR_CONTROLS`.
//! (The end-to-end tests of the real `pacflyer-plant` process live in
//! `plant/tests/plant_process.rs`, where Cargo hands them the binary's path.)

use pacflyer_autopilot::actuators::{self, ActuatorCommands};
use pacflyer_plant::server::controls;

#[test]
fn channel_ranges_match_the_autopilot() {
    assert_eq!(controls::CHANNELS, actuators::CHANNELS);
    for i in 0..actuators::CHANNELS {
        assert_eq!(controls::range(i), ActuatorCommands::range(i), "channel {i}");
    }
}

#[test]
fn channel_order_matches_the_autopilot() {
    // The plant's README table and controls.rs use these indices.
    let order = [
        actuators::FRONT_RIGHT_MOTOR,
        actuators::FRONT_LEFT_MOTOR,
        actuators::REAR_MOTOR,
        actuators::REAR_TILT,
        actuators::FRONT_TILT,
        actuators::AILERON,
        actuators::ELEVATOR,
        actuators::RUDDER,
    ];
    assert_eq!(order, [0, 1, 2, 3, 4, 5, 6, 7]);
}

#[test]
fn autopilot_commands_pass_the_plant_unchanged() {
    let cmd = ActuatorCommands([0.379, 0.379, 0.24, -0.3, 0.25, 0.1, -0.2, 0.4]);
    let mut wire = [0.0f32; 16];
    wire[..8].copy_from_slice(&cmd.0);
    let (got, check) = controls::sanitize(&wire);
    assert!(check.is_clean());
    assert_eq!(got, cmd.0);
}
