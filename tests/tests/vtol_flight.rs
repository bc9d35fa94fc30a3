//! Whole VTOL flights of the vehicle's own modes against the plant (tests/src/scenarios_vtol.rs):
//! take-off, transitions, fixed-wing cruise in STABILIZE / AUTO / RTL, landing.

use pacflyer_tests::scenarios::check;

#[test]
fn qloiter_takeoff_stabilize_cruise_back_transition_qland() {
    check("vtol-stabilize", None);
}

#[test]
fn auto_vtol_survey_mission() {
    check("vtol-mission", None);
}

#[test]
fn rtl_from_cruise_lands_at_home() {
    check("vtol-rtl", None);
}

#[test]
fn rc_loss_in_fbwa_cruise_returns_home() {
    check("vtol-rc-loss", None);
}

/// Seeds 1 and 2 (about 1 s each in release); seeds 1-10 with their numbers: the
/// `touchdown_horizontal_m_s` note in tests/src/scenarios_vtol.rs.
#[test]
fn gps_loss_in_cruise_back_transitions_and_lands() {
    for seed in [1, 2] {
        check("vtol-gps-loss", Some(seed));
    }
}

#[test]
fn gps_loss_in_hover_brakes_and_lands() {
    for seed in [1, 2] {
        check("vtol-gps-loss-hover", Some(seed));
    }
}

#[test]
fn failed_forward_transition_lands() {
    check("vtol-trans-fail", None);
}

#[test]
fn gcs_loss_in_fw_guided_returns_home_with_the_texts() {
    check("vtol-gcs-loss", None);
}
