//! Sensor faults injected by the plant's fault script (plant/MODEL.md): each detected, said
//! to the ground station, and met with the fallback ArduPilot would take
//! (tests/src/scenarios_vtol.rs, autopilot/README.md "Sensor faults").

use pacflyer_tests::scenarios::check_seeds;

/// The IMU repeating its last sample for 1 s in the hover, seeds 1-10: handled as a silent
/// IMU, motors off within 0.12 s with the CRITICAL text, a level hover again after it within
/// 15 s, with the bounds of vtol-imu-loss on the tilt (seeds 1-10: 0.10 s, 9.8-11.3 m lost,
/// at most 38.1 deg and 14.8 deg over the tilt at the return, hovering again after 7.2-8.9 s;
/// seeds 4 and 7 needed 19.5 and 15.9 s before the attitude converged again after the gap).
#[test]
fn stuck_imu_in_hover_is_handled_as_a_silent_one() {
    check_seeds("vtol-imu-stuck", 1..=10);
}

/// The baro reading 20 m high for 20 s in the hover, seeds 1-5: unhealthy within 1.5 s, the
/// height held on the GPS altitude within 7 m (the GPS's own drift), taken back within 6.5 s
/// of the end (seeds 1-5: 1.03 s, 1.8-5.9 m, 5.03 s).
#[test]
fn baro_jump_in_hover_holds_the_height_on_the_gps() {
    check_seeds("vtol-baro-jump", 1..=5);
}

/// The baro frozen for 40 s in the hover, sent 20 m up 2 s into it, seeds 1-5: unhealthy
/// within 3 s of the climb's start, no more than 7 m past the new height, taken back within
/// 6.5 s of the end (seeds 1-5: 2.03 s, overshoot -0.3-5.7 m, 5.03 s).
#[test]
fn baro_freeze_in_a_climb_switches_to_the_gps_altitude() {
    check_seeds("vtol-baro-freeze", 1..=5);
}

/// A 3 deg/s roll-gyro bias step in the hover, seeds 1-5: "Gyro bias jump: re-learning"
/// within 3.5 s, the bias stepped by what the correction shows and the filter's gains doubled
/// (autopilot/src/estimation/gyro_check.rs); roll error at most 6 deg, two thirds learnt within 6.5 s
/// (seeds 1-5: said after 3.03 s, 4.5-5.6 deg, 5.1-6.1 s; without the check 7.6-8.3 deg and
/// 16.5-16.9 s).
#[test]
fn gyro_bias_step_in_hover_is_detected_and_relearnt() {
    check_seeds("vtol-gyro-bias-jump", 1..=5);
}

/// A 0.5 m/s/s (body z) and 0.3 (x) accelerometer bias step in the hover, seeds 1-5: the
/// position filter's bias states take it up while the baro and the GPS hold the height
/// within 1 m, and the gyro check does not take it for a gyro fault (seeds 1-5: 0.26-0.38 m,
/// half learnt after 39.6-40.6 s, drift 2.1-6.8 m).
#[test]
fn accel_bias_step_in_hover_is_absorbed_by_the_position_filter() {
    check_seeds("vtol-accel-bias-jump", 1..=5);
}

/// 20 s of 30 m/s/s and 0.5 rad/s IMU noise in the hover, seeds 1-5: "Vibration compensation
/// ON" within 2.5 s and OFF within 7 s of its end (autopilot/src/estimation/vibration.rs), the height
/// estimate within 1 m of the truth, the hover no worse than before the check (seeds 1-5,
/// plant vibration on, INS_GYRO_FILTER 20 Hz: 2.03 s, 5.03-6.03 s, estimate 0.28-0.39 m off,
/// height 2.4-2.8 m, drift 2.9-13.4 m; without the gyro low-pass seed 3 missed the height,
/// 6.1 m; before the check: 2.6-5.2 m, 7.9-32.8 m).
#[test]
fn imu_noise_burst_in_hover_is_detected_and_the_height_held_on_the_baro() {
    check_seeds("vtol-imu-noise", 1..=5);
}
