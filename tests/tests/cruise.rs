//! In-process cruise and transition flights of the vehicle (docs/scenarios.md, thesis figs.
//! 4.6-4.8, 5.4, 5.5) must meet their targets.

use pacflyer_testkit::harness::{with_variation, Variation};
use pacflyer_tests::scenarios::{self, assert_imu_checks_quiet, check, check_seeds, Options};
use pacflyer_tests::scenarios_cruise::WING_STALL_DEG;

#[test]
fn cruise_open_loop_is_aerodynamically_stable() {
    let r = check("cruise-open-loop", None);
    let zeta = r.get("damping_ratio").unwrap();
    assert!(zeta > 0.0 && zeta < 1.0, "damping ratio {zeta}");
}

/// FBWA with centred sticks at the trim throttle (fig. 4.7): roll and pitch back within 1 deg
/// of the attitude held before the pulses in 3 s, overshoot at most 10 %, and the wings held
/// within 0.9 deg of level, seeds 1-10. The pitch pulse becomes a speed swing at the pilot's
/// fixed throttle; PTCH2SRV_P holds the attitude through it (docs/scenarios.md,
/// cruise-attitude).
#[test]
fn cruise_attitude_regulates_the_disturbances() {
    check_seeds("cruise-attitude", 1..=10);
}

#[test]
fn cruise_bearing_turns_and_climbs_to_the_target() {
    check("cruise-bearing", None);
}

/// Q-assist keeps the wing below its stall angle in a throttle-off pull-up; seed 1's glide
/// without assistance stalls (so the scenario does reach the stall).
#[test]
fn cruise_assist_keeps_the_wing_flying() {
    let r = check("cruise-assist", Some(1));
    let alpha = r.get("unassisted_max_wing_alpha_deg").unwrap();
    assert!(alpha > 13.0, "unassisted glide peaks at {alpha} deg");
    assert!(r.get("unassisted_alt_loss_m").unwrap() > 4.0 * r.get("alt_loss_m").unwrap());
}

/// LOITER circles its entry point: radius error RMS within 5 m and at most 10 m on the circle,
/// height within 3 m of the entry height, at least two clockwise turns, seeds 1-10.
#[test]
fn cruise_loiter_circles_the_entry_point() {
    check_seeds("cruise-loiter", 1..=10);
    assert_imu_checks_quiet("cruise-loiter seeds 1-10");
}

/// FBWB: the pitch stick's climb and sink rate within 0.3 m/s of FBWB_CLIMB_RATE, the height
/// within 2 m with the stick centred (after the release: once 10 s have settled the
/// overshoot), the throttle stick's airspeed within 1 m/s, seeds 1-5.
#[test]
fn cruise_fbwb_climbs_at_the_stick_rate_and_holds_the_height_centred() {
    check_seeds("cruise-fbwb", 1..=5);
}

/// CRUISE: the ground course at the roll stick's release held within 3 deg from 10 s after it
/// (after a 47 deg turn), the entry course within 3 deg, the height within 5 m, seeds 1-5.
#[test]
fn cruise_course_holds_the_released_ground_course() {
    check_seeds("cruise-course", 1..=5);
}

/// CIRCLE: the bank within 1.5 deg of ROLL_LIMIT_DEG / 3 on the truth (0.5 deg on the core's
/// estimate) and within 2 deg of its mean, the height within 3 m, a full turn, seeds 1-5.
#[test]
fn cruise_circle_banks_at_a_third_of_the_roll_limit_and_holds_the_height() {
    check_seeds("cruise-circle", 1..=5);
}

/// FBWA, STABILIZE and ACRO on the same roll stick: FBWA banks to stick x ROLL_LIMIT_DEG
/// within 2 deg, STABILIZE at least 5 deg further (the stick is surface), both level within
/// 3 deg centred; ACRO rolls within 30 % of stick x ACRO_ROLL_RATE and holds the bank of the
/// release within 3 deg (estimate) with the stick centred, seeds 1-5.
#[test]
fn cruise_stick_modes_differ_as_arduplane_s() {
    check_seeds("cruise-stick-modes", 1..=5);
}

/// TAKEOFF from the ground: the vertical climb within 3 m of the take-off point, the forward
/// transition at TKOFF_ALT within 1 m, the loiter TKOFF_DIST ahead within 15 m of
/// WP_LOITER_RAD and 5 m of TKOFF_ALT, seeds 1-5.
#[test]
fn vtol_takeoff_mode_climbs_transitions_and_loiters_ahead() {
    check_seeds("vtol-takeoff-mode", 1..=5);
}

/// TAKEOFF chosen hovering at 10 m: as from the ground, the climb to TKOFF_ALT above home.
#[test]
fn vtol_takeoff_mode_from_a_hover_climbs_on_to_tkoff_alt() {
    check_seeds("vtol-takeoff-mode-air", 1..=3);
}

/// TAKEOFF entered on the wing below TKOFF_ALT: the loiter TKOFF_DIST ahead along the course
/// within 15 m of WP_LOITER_RAD and 5 m of TKOFF_ALT above home, the climb never 5 m below
/// the entry height, seeds 1-5.
#[test]
fn cruise_takeoff_mode_climbs_to_tkoff_alt_on_a_loiter_ahead() {
    check_seeds("cruise-takeoff-mode", 1..=5);
}

/// A blocked pitot in cruise (5 m/s cross wind): noticed and announced within 6 s, SYS_STATUS
/// airspeed unhealthy, the synthetic airspeed within 1 m/s RMS (2.5 m/s at most) of the true
/// one through a 90 deg turn, the height within 10 m, no stall, the pitot back within 35 s of
/// clearing, seeds 1-5.
#[test]
fn cruise_airspeed_loss_flies_on_the_synthetic_airspeed() {
    check_seeds("cruise-airspeed-loss", 1..=5);
}

/// The compass silent for 60 s in cruise (5 m/s cross wind), seeds 1-5: reported within 2 s,
/// SYS_STATUS compass unhealthy, the heading from the GPS course less the wind within 5 deg of
/// the truth through a 90 deg turn, the new course held within 5 deg, the height within 10 m,
/// no stall, the compass back within 2 s of answering (seeds 1-10: heading within 1.7-2.3 deg,
/// course within 3.7-4.1 deg).
#[test]
fn cruise_compass_loss_holds_the_heading_on_the_gps_course() {
    check_seeds("cruise-compass-loss", 1..=5);
}

#[test]
fn transition_forward_reaches_cruise() {
    check("transition-forward", None);
    assert_imu_checks_quiet("transition-forward");
}

/// Issue 10's forward-transition envelope, seeds 1-10 in still air and seeds 1-2 in 5 m/s of
/// head-, tail- and cross-wind (from 0, 180, 90 and 270 deg; the transition flies north): at
/// most 2 m of height lost and the elevator at a stop for at most 0.5 s (seeds 1-10: 0 s
/// still air, 0-0.15 s in the winds; heights 0.19-1.57 m), and every other check of the
/// scenario, its 12 s to "Transition done" included (7.3-9.7 s still air, 6.3-9.0 s in the
/// winds).
#[test]
fn transition_forward_keeps_the_height_and_the_elevator_off_its_stop() {
    let mut cases: Vec<(u64, Option<f64>)> = (1..=10).map(|s| (s, None)).collect();
    for from_deg in [0.0, 180.0, 90.0, 270.0] {
        cases.extend((1..=2).map(|s| (s, Some(from_deg))));
    }
    for (seed, from_deg) in cases {
        let v = Variation {
            wind_speed_m_s: if from_deg.is_some() { 5.0 } else { 0.0 },
            wind_from_deg: from_deg.unwrap_or(0.0),
            ..Variation::default()
        };
        let (r, _) = with_variation(&v, || {
            let opts = Options { seed: Some(seed), ..Options::default() };
            scenarios::run("transition-forward", &opts).expect("known scenario")
        });
        println!("{}", r.to_json());
        let at = format!("seed {seed}, wind from {from_deg:?} deg");
        let sat = r.get("elevator_saturated_max_s").unwrap();
        let loss = r.get("alt_loss_m").unwrap();
        assert!(sat <= 0.5, "{at}: elevator at its stop for {sat} s");
        assert!(loss <= 2.0, "{at}: {loss} m lost");
        assert!(r.failures.is_empty(), "{at}: {:?}", r.failures);
    }
    assert_imu_checks_quiet("transition-forward seeds 1-10 and in wind");
}

/// Issue 10's back transition, seeds 1-10, from the shipped cruise (at least 18 m/s true):
/// below 1 m/s within 12 s of the command (11.2-11.7 s), true pitch within 25 deg, altitude
/// within 3 m, the wing within its 13 deg stall angle while it carries more than half the
/// weight (the scenario's bounds, `check` fails on any of them).
#[test]
fn transition_back_stops_within_12_s() {
    for seed in 1..=10 {
        let r = check("transition-back", Some(seed));
        let v = r.get("start_airspeed_m_s").unwrap();
        let t = r.get("time_to_1m_s_s").unwrap();
        let alpha = r.get("max_wing_alpha_deg").unwrap();
        assert!(v >= 18.0, "seed {seed}: started at {v} m/s");
        assert!(t <= 12.0, "seed {seed}: {t} s");
        assert!(alpha <= WING_STALL_DEG, "seed {seed}: {alpha} deg");
    }
    assert_imu_checks_quiet("transition-back seeds 1-10");
}

/// The back transition in 5 m/s of head-, tail- and cross-wind (seeds 1-2): true pitch within
/// 25 deg, height within 3 m, the wing within its stall angle while it carries more than half
/// the weight, back in hover, and stopped within 12 s. A tail wind adds its 5 m/s to the
/// ground speed to kill (23.4 m/s at the start; seeds 1-10 need 13.1-13.6 s to 1 m/s over the
/// ground), so there the stop is judged on the airspeed, which falls through 1 m/s as the
/// ground speed passes the wind's: the aircraft has stopped in the air (seeds 1-10:
/// 11.1-11.3 s; on the ground speed, head wind 9.8-10.1 s, cross 10.7-11.0 s).
#[test]
fn transition_back_keeps_its_envelope_in_wind() {
    for from_deg in [0.0, 90.0, 180.0, 270.0] {
        for seed in 1..=2 {
            let v =
                Variation { wind_speed_m_s: 5.0, wind_from_deg: from_deg, ..Variation::default() };
            let (r, _) = with_variation(&v, || {
                let opts = Options { seed: Some(seed), ..Options::default() };
                scenarios::run("transition-back", &opts).expect("known scenario")
            });
            let at = format!("wind from {from_deg} deg, seed {seed}");
            let pitch = r.get("peak_pitch_deg").unwrap();
            let alt = r.get("alt_change_m").unwrap();
            let alpha = r.get("max_wing_alpha_deg").unwrap();
            let stop = if from_deg == 180.0 { "airspeed_below_1m_s_s" } else { "time_to_1m_s_s" };
            let t = r.get(stop).unwrap();
            assert!(pitch <= 25.0, "{at}: pitch {pitch} deg");
            assert!(alt <= 3.0, "{at}: height {alt} m");
            assert!(alpha <= WING_STALL_DEG, "{at}: wing at {alpha} deg");
            assert!(t <= 12.0, "{at}: {stop} {t} s");
            let tail = from_deg == 180.0;
            assert!(
                r.failures.iter().all(|f| tail && f.starts_with("time_to_1m_s_s")),
                "{at}: {:?}",
                r.failures
            );
        }
    }
}

/// Soaring: gliding north with the motor stopped, THERMAL (24) starts within 8 s of entering
/// the thermal's radius, centres within 30 m of its core, climbs at least 1 m/s with the motor
/// off (the core gives 4 m/s), leaves at SOAR_ALT_MAX (within the 5 m of the height estimate's
/// error) and CRUISE resumes, seeds 1-5.
#[test]
fn soar_thermal_climbs_in_the_thermal_with_the_motor_off() {
    check_seeds("soar-thermal", 1..=5);
}

/// Soaring without lift: the motor stops, the glide reaches SOAR_ALT_MIN, the motor comes back
/// within 3 m of it and CRUISE holds that height within 5 m for 30 s, seeds 1-5.
#[test]
fn soar_glide_restarts_the_motor_at_soar_alt_min() {
    check_seeds("soar-glide", 1..=5);
}

/// Soaring in AUTO: on vtol-auto-leg's FW leg the motor stops, a thermal on the leg is
/// circled with the motor off up to SOAR_ALT_MAX (within 5 m), AUTO resumes on the same item
/// and the mission ends landed and disarmed, seeds 1-5.
#[test]
fn soar_auto_thermals_on_the_leg_and_resumes_the_mission() {
    check_seeds("soar-auto", 1..=5);
}

/// Q_ASSIST_ANGLE: a roll torque past the ailerons' authority rolls the aircraft past the
/// envelope; "Angle assist" within Q_ASSIST_DELAY and the estimate's lag (0.75 s), the roll
/// back inside the envelope within 4 s of it with the torque still on, then FW again, seeds
/// 1-5.
#[test]
fn cruise_assist_angle_brings_the_roll_back_inside_the_envelope() {
    check_seeds("cruise-assist-angle", 1..=5);
}

/// Q_ASSIST_ALT: a descent in FBWA below it starts assistance, the rotors lift the aircraft
/// back over it (never more than 10 m below it) and the flight ends in FW above it, seeds 1-5.
#[test]
fn cruise_assist_alt_lifts_the_aircraft_back_over_q_assist_alt() {
    check_seeds("cruise-assist-alt", 1..=5);
}

/// Turns at ROLL_LIMIT_DEG and half-stick pitch manoeuvres with both triggers armed start no
/// assistance and leave FW never, seeds 1-5.
#[test]
fn cruise_assist_quiet_does_not_fire_in_normal_flight() {
    check_seeds("cruise-assist-quiet", 1..=5);
}
