//! Geofence breaches flown against the plant (tests/src/scenarios_fence.rs): the breach
//! action in hover and in cruise, the pilot's override, clearing and a new breach; RTL to the
//! nearest rally point, landing there or loitering on the wing.

use pacflyer_tests::scenarios::{check, check_seeds};

#[test]
fn breach_in_hover_qrtl_pilot_override_clear_and_new_breach() {
    check("fence-hover", None);
}

#[test]
fn breach_in_cruise_rtl_on_the_wing_and_home() {
    check("fence-cruise", None);
}

#[test]
fn breach_during_the_forward_transition_takes_rtl() {
    check_seeds("fence-transition", [1, 2]);
}

#[test]
fn guided_breach_action_flies_to_the_return_point() {
    check("fence-guided", None);
}

#[test]
fn rtl_flies_to_the_nearest_rally_point_and_lands_there() {
    check("rally-rtl", None);
}

#[test]
fn rtl_loiters_on_the_wing_at_the_rally_point_with_q_rtl_mode_0() {
    check("rally-rtl-loiter", None);
}
