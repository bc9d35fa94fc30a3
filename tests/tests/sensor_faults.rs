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
