//! In-process cruise and transition flights (docs/scenarios.md, thesis figs.
//! 4.6-4.8, 5.4, 5.5): the cruise laws and the transition on the core's estimator must meet
//! the targets.

use pacflyer_tests::report::Report;
use pacflyer_tests::scenarios_cruise;

fn run(name: &str) -> Report {
    let r = scenarios_cruise::run(name, None).expect("known scenario");
    println!("{}", r.to_json());
    r
}

#[test]
fn cruise_open_loop_is_aerodynamically_stable() {
    let r = run("cruise-open-loop");
    assert!(r.pass, "{:?}", r.failures);
    let zeta = r.get("damping_ratio").unwrap();
    assert!(zeta > 0.0 && zeta < 1.0, "damping ratio {zeta}");
}

#[test]
fn cruise_attitude_regulates_the_disturbances() {
    let r = run("cruise-attitude");
    assert!(r.pass, "{:?}", r.failures);
}

#[test]
fn cruise_bearing_turns_and_climbs_to_the_target() {
    let r = run("cruise-bearing");
    assert!(r.pass, "{:?}", r.failures);
}

#[test]
fn transition_forward_reaches_cruise() {
    let r = run("transition-forward");
    assert!(r.pass, "{:?}", r.failures);
}

#[test]
fn transition_back_brakes_to_hover() {
    let r = run("transition-back");
    assert!(r.pass, "{:?}", r.failures);
}
