//! Whole VTOL flights of the vehicle's own modes against the plant (tests/src/scenarios_vtol.rs):
//! take-off, transitions, fixed-wing cruise in STABILIZE / AUTO / RTL, landing.

use pacflyer_autopilot::params::{ParamId, BOARD_OUTER_HZ, BOARD_VELXY_P};
use pacflyer_testkit::harness::{with_variation, Variation};
use pacflyer_tests::scenarios::{self, assert_imu_checks_quiet, check, check_seeds, Options};

#[test]
fn qloiter_takeoff_stabilize_cruise_back_transition_qland() {
    check("vtol-stabilize", None);
    assert_imu_checks_quiet("vtol-stabilize");
}

#[test]
fn auto_vtol_survey_mission() {
    check("vtol-mission", None);
    assert_imu_checks_quiet("vtol-mission");
}

#[test]
fn auto_waypoint_after_vtol_takeoff_is_flown_on_the_wing() {
    check("vtol-auto-leg", None);
}

#[test]
fn rtl_from_cruise_lands_at_home() {
    check("vtol-rtl", None);
}

#[test]
fn rc_loss_in_fbwa_cruise_returns_home() {
    check("vtol-rc-loss", None);
}

/// GPS loss: touchdown at 2 m/s at most, upright (5 deg), drifting at most 20 m per minute of
/// descent after the brake, on the rotor-drag velocity; seeds 1-3 here (about 0.1 s each in
/// release), seeds 1-20 with their figures at `GPS_LOSS_TOUCHDOWN_M_S` in
/// tests/src/scenarios_vtol.rs (all meet the bounds).
#[test]
fn gps_loss_in_cruise_back_transitions_and_lands() {
    check_seeds("vtol-gps-loss", 1..=3);
}

/// The same from a 5 m/s hover, and within 15 m of where the GPS went.
#[test]
fn gps_loss_in_hover_brakes_and_lands() {
    check_seeds("vtol-gps-loss-hover", 1..=3);
}

#[test]
fn failed_forward_transition_lands() {
    check("vtol-trans-fail", None);
}

/// A 1 s IMU stall in hover, seeds 1-10: motors off within 0.12 s with the CRITICAL text,
/// back to a level hover after it within 15 s, the tilt after the return at most 45 deg and
/// at most 30 deg (the hover's tilt limit) above the tilt carried in from the gap (seeds
/// 1-10: 9.4-11.5 m lost, 3.4-15.3 deg at the return, at most 32.6 deg and 17.2 deg more,
/// hovering again after 7.1-8.0 s; seed 6 was lost, pitched to 87 deg, before the attitude
/// converged again after the gap, autopilot/src/estimation/attitude.rs).
#[test]
fn imu_stall_in_hover_stops_the_motors_then_recovers() {
    check_seeds("vtol-imu-loss", 1..=10);
}

/// A compass interfered with in the hover, seeds 1-5: "Compass unhealthy" and QLAND within
/// 1.5 s, landed upright at under 1 m/s, within 1 m of where the same flight lands with a
/// good compass (seeds 1-10: 0.51 s, 0.3-3.9 mm).
#[test]
fn compass_loss_in_hover_lands_where_it_is() {
    check_seeds("vtol-compass-loss", 1..=5);
}

/// A take-off in a 12 m/s cross wind, more than the hover can hold, seeds 1-3: the motors
/// saturate, the vehicle says so and lands where it is within 100 s, within 40 m of the
/// take-off point, below 2 m/s (seeds 1-10: 68.9-69.0 s, 1.5-9.0 m, 0.52-0.92 m/s).
#[test]
fn wind_beyond_the_hover_lands_instead_of_drifting() {
    check_seeds("vtol-wind-limit", 1..=3);
}

#[test]
fn gcs_loss_in_fw_guided_returns_home_with_the_texts() {
    check("vtol-gcs-loss", None);
}

/// After a GPS loss in the hover the gyro bias learnt with GPS is kept: without a velocity
/// reference the accelerometer reads the thrust direction while the hover accelerates, and the
/// filter's integral would learn the tilt error as bias (autopilot/src/estimation/mod.rs).
#[test]
fn gyro_bias_is_held_after_a_gps_loss() {
    use pacflyer_autopilot::modes::FlightMode;
    use pacflyer_tests::scenarios_vtol::Flight;
    let mut f = Flight::new(1);
    assert!(f.take_off(FlightMode::Guided, 40.0), "took off");
    f.fly(5.0, |_| {});
    f.h.gps_silent = true;
    // The GPS timeout (1 s), then the dead reckoning's gyro-only hold (8 s) has run out.
    f.fly(10.0, |_| {});
    let bias = |f: &Flight| f.h.core.vehicle().estimator().attitude_filter().gyro_bias();
    let held = bias(&f);
    // 12 s of QLAND's accelerometer-referenced descent (1.5 m/s from about 26 m).
    f.fly(12.0, |_| {});
    assert!(f.h.core.vehicle().armed() && f.alt_m() > 2.0, "still descending");
    let d = bias(&f) - held;
    assert!(d.x.abs() < 1e-7 && d.y.abs() < 1e-7, "bias moved by {d:?}");
}

/// QACRO: roll and pitch inputs move the attitude by stick x Q_A_RATE_*_MAX x time within 10 %,
/// the body rate within 40 % (the attitude filter's drag while banked), centred sticks hold
/// roll and pitch (rate RMS 5 deg/s, 4 deg), QHOVER levels it after, seeds 1-5.
#[test]
fn vtol_qacro_flies_the_stick_rates_and_holds_with_them_centred() {
    check_seeds("vtol-qacro", 1..=5);
}

/// The ATmega2560's outer loop rate (10 Hz) with its horizontal velocity gain: the take-off,
/// the position hold under the thesis's disturbances and the AUTO survey with its transitions
/// pass as at the host's 50 Hz. With the host's gain (2 1/s) at 10 Hz the first two fail and
/// the survey's forward transition loses 14 m (params.rs `Q_P_VELXY_P_DEFAULT`).
#[test]
fn the_boards_outer_rate_and_velocity_gain_fly_the_hover_and_the_survey() {
    let board = Variation {
        params: vec![
            (ParamId::SCHED_OUTER_HZ as usize, BOARD_OUTER_HZ),
            (ParamId::Q_P_VELXY_P as usize, BOARD_VELXY_P),
        ],
        ..Variation::default()
    };
    for name in ["hover-takeoff-land", "hover-position", "vtol-mission", "vtol-auto-leg"] {
        let (r, _) =
            with_variation(&board, || scenarios::run(name, &Options::default()).expect("known"));
        println!("{}", r.to_json());
        assert!(r.pass, "{name} at the board's rates: {:?}", r.failures);
    }
}
