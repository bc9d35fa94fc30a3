//! Whole VTOL flights of the vehicle's own modes against the plant (tests/src/scenarios_vtol.rs):
//! take-off, transitions, fixed-wing cruise in STABILIZE / AUTO / RTL, landing.

use pacflyer_tests::report::Report;
use pacflyer_tests::scenarios_vtol;

fn run(name: &str) -> Report {
    let r = scenarios_vtol::run(name, None).expect("known scenario");
    println!("{}", r.to_json());
    r
}

#[test]
fn qloiter_takeoff_stabilize_cruise_back_transition_qland() {
    let r = run("vtol-stabilize");
    assert!(r.pass, "{:?}", r.failures);
}

#[test]
fn auto_vtol_survey_mission() {
    let r = run("vtol-mission");
    assert!(r.pass, "{:?}", r.failures);
}

#[test]
fn rtl_from_cruise_lands_at_home() {
    let r = run("vtol-rtl");
    assert!(r.pass, "{:?}", r.failures);
}

#[test]
fn rc_loss_in_fbwa_cruise_returns_home() {
    let r = run("vtol-rc-loss");
    assert!(r.pass, "{:?}", r.failures);
}

/// Seeds 1 and 2 (about 1 s each in release); seeds 1-10 with their numbers: the
/// `touchdown_horizontal_m_s` note in tests/src/scenarios_vtol.rs.
#[test]
fn gps_loss_in_cruise_back_transitions_and_lands() {
    for seed in [1, 2] {
        let r = scenarios_vtol::run("vtol-gps-loss", Some(seed)).expect("known scenario");
        println!("{}", r.to_json());
        assert!(r.pass, "seed {seed}: {:?}", r.failures);
    }
}

#[test]
fn gps_loss_in_hover_brakes_and_lands() {
    for seed in [1, 2] {
        let r = scenarios_vtol::run("vtol-gps-loss-hover", Some(seed)).expect("known scenario");
        println!("{}", r.to_json());
        assert!(r.pass, "seed {seed}: {:?}", r.failures);
    }
}

#[test]
fn failed_forward_transition_lands() {
    let r = run("vtol-trans-fail");
    assert!(r.pass, "{:?}", r.failures);
}

#[test]
fn gcs_loss_in_fw_guided_returns_home_with_the_texts() {
    let r = run("vtol-gcs-loss");
    assert!(r.pass, "{:?}", r.failures);
}
