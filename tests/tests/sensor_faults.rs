//! Sensor faults injected by the plant's fault script (plant/MODEL.md): each detected, said
//! to the ground station, and met with the fallback ArduPilot would take
//! (tests/src/scenarios_vtol.rs, autopilot/README.md "Sensor faults").

use pacflyer_tests::scenarios::check;

/// The IMU repeating its last sample for 1 s in the hover, seeds 1-3: handled as a silent
/// IMU, motors off within 0.12 s with the CRITICAL text, a level hover again after it (seed 1:
/// 0.10 s, 9.5 m lost, hovering again after 13.4 s; seed 4 needs 18.7 s, autopilot/OPEN-WORK.md).
#[test]
fn stuck_imu_in_hover_is_handled_as_a_silent_one() {
    for seed in 1..=3 {
        check("vtol-imu-stuck", Some(seed));
    }
}

/// The baro reading 20 m high for 20 s in the hover, seeds 1-5: unhealthy within 1.5 s, the
/// height held on the GPS altitude within 7 m (the GPS's own drift), taken back within 6.5 s
/// of the end (seeds 1-5: 1.03 s, 1.8-5.9 m, 5.03 s).
#[test]
fn baro_jump_in_hover_holds_the_height_on_the_gps() {
    for seed in 1..=5 {
        check("vtol-baro-jump", Some(seed));
    }
}

/// The baro frozen for 40 s in the hover, sent 20 m up 2 s into it, seeds 1-5: unhealthy
/// within 3 s of the climb's start, no more than 7 m past the new height, taken back within
/// 6.5 s of the end (seeds 1-5: 2.03 s, overshoot -0.3-5.7 m, 5.03 s).
#[test]
fn baro_freeze_in_a_climb_switches_to_the_gps_altitude() {
    for seed in 1..=5 {
        check("vtol-baro-freeze", Some(seed));
    }
}

/// A 3 deg/s roll-gyro bias step in the hover, seeds 1-5: not detected yet; the roll error
/// stays under the nominal filter's bias / kp = 10 deg (seeds 1-5: 7.6-8.3 deg, two thirds of
/// the step learnt after 16.5-16.9 s).
#[test]
fn gyro_bias_step_in_hover_stays_within_the_filter_bound() {
    for seed in 1..=5 {
        check("vtol-gyro-bias-jump", Some(seed));
    }
}
