//! In-process flights: the core flies the plant library through the hover scenarios and must
//! meet the targets of docs/scenarios.md (a few seconds each at opt-level 2).

use pacflyer_tests::scenarios::{self, check, check_seeds, Options};

#[test]
fn hover_attitude_rejects_the_thesis_disturbances() {
    let r = check("hover-attitude", None);
    // Estimator against truth during the flight.
    assert!(r.get("att_err_rms_deg").unwrap() < 1.5);
}

#[test]
fn hover_position_holds_through_the_disturbances() {
    let r = check("hover-position", None);
    assert!(r.get("att_err_rms_deg").unwrap() < 2.0);
}

#[test]
fn takeoff_hold_and_land_in_qloiter() {
    let r = check("hover-takeoff-land", None);
    assert!(r.get("hold_alt_err_max_m").unwrap() < 1.0);
}

/// Seeds 1-3: the stop after a stick release is ArduCopter's loiter brake, no flying back.
#[test]
fn qloiter_brakes_to_a_stop_after_a_stick_release() {
    check_seeds("qloiter-release", [1, 2, 3]);
}

#[test]
fn mixer_error_analysis_within_bounds() {
    let r = check("mixer-error", None);
    // The thesis's small-angle A^-1 is measurably worse than the flown mixer.
    assert!(r.get("thesis_worst_rel_ty").unwrap() > r.get("worst_rel_ty").unwrap());
}

/// The front rotors tilted as a forward transition holds them (Q_TILT_MAX 20 deg) and on to
/// where the hover weight ends (40 deg): the mixer told the tilt delivers the torques and the
/// vertical force the plant's exact rotor model makes of its forces within the upright
/// mixer-error bounds (measured: 0.084 N m, 0.010 N at 20 deg); flying the upright model
/// there, the yaw is off by 2.0 N m and the lift by 3.1 N at 20 deg.
#[test]
fn the_tilted_mixer_delivers_the_torques_of_the_exact_rotor_model() {
    let worst = |pts: &[scenarios::MixerPoint]| {
        let mut w = [0.0f64; 4];
        for p in pts {
            for (i, w) in w.iter_mut().enumerate() {
                *w = w.max((p.core[i] - p.want[i]).abs());
            }
        }
        w
    };
    for deg in [20.0, 30.0, 40.0] {
        let told = scenarios::mixer_grid_tilted(deg, true);
        assert!(told.len() > 300, "{deg} deg: {} points", told.len());
        let w = worst(&told);
        let torque = w[1..].iter().cloned().fold(0.0, f64::max);
        assert!(torque <= 0.3, "{deg} deg: torque off by {torque} N m ({w:?})");
        assert!(w[0] <= 0.1, "{deg} deg: vertical force off by {} N", w[0]);
        let upright = worst(&scenarios::mixer_grid_tilted(deg, false));
        assert!(upright[3] > 1.0, "{deg} deg: the upright model's yaw error {upright:?}");
    }
}

#[test]
fn flights_are_deterministic() {
    let run = || scenarios::run("hover-attitude", &Options::default()).unwrap().to_json();
    assert_eq!(run(), run());
}

/// The pilot flies away in QLOITER with the pitch stick, then QRTL brings the vehicle home
/// (navigation frame) and lands it.
#[test]
fn pilot_flies_away_then_qrtl_lands_at_home() {
    use pacflyer_autopilot::flight::LandedState;
    use pacflyer_autopilot::modes::FlightMode;
    use pacflyer_plant::SimConfig;
    use pacflyer_testkit::harness::{rc_input, Harness};

    let mut h = Harness::new(SimConfig::default());
    h.rc = Some(rc_input(1500, 1500, 1000, 1500));
    assert!(h.run_until(30.0, |_| {}, |h| h.core.vehicle().status().prearm_ok));
    let now = h.now();
    h.core.vehicle_mut().request_mode(now, FlightMode::QLoiter).unwrap();
    h.core.vehicle_mut().request_arm(now, false).unwrap();
    let home = h.estimate().pos_ned_m;
    // Climb stick up to about 15 m, then centre.
    h.rc = Some(rc_input(1500, 1500, 1900, 1500));
    assert!(h.run_until(30.0, |_| {}, |h| h.estimate().alt_rel_m > 15.0));
    assert_eq!(h.core.vehicle().landed_state(), LandedState::InAir);
    // Pitch stick forward (low PWM) for 8 s: flies north (heading 0).
    h.rc = Some(rc_input(1500, 1100, 1500, 1500));
    h.run_for(8.0, |_| {});
    h.rc = Some(rc_input(1500, 1500, 1500, 1500));
    h.run_for(3.0, |_| {});
    let away = h.estimate().pos_ned_m - home;
    assert!(away.x > 15.0, "flew north: {away:?}");
    let now = h.now();
    h.core.vehicle_mut().request_rtl(now).unwrap();
    assert_eq!(h.core.vehicle().mode(), FlightMode::QRtl);
    // Back, QLAND, touchdown, disarm (throttle centred: QLAND ignores it).
    assert!(h.run_until(120.0, |_| {}, |h| !h.core.vehicle().armed()), "landed and disarmed");
    let miss = h.estimate().pos_ned_m - home;
    assert!((miss.x.powi(2) + miss.y.powi(2)).sqrt() < 2.0, "landed {miss:?} from home");
    assert!(h.truth().on_ground);
}
