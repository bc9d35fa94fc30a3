//! In-process flights: the core flies the plant library through the hover scenarios and must
//! meet the targets of ../shared/design/scenarios.md (a few seconds each at opt-level 2).

use pacflyer_tests::scenarios::{self, Options};

fn run(name: &str, opts: &Options) -> pacflyer_tests::report::Report {
    let r = scenarios::run(name, opts).expect("known scenario");
    println!("{}", r.to_json());
    r
}

#[test]
fn hover_attitude_rejects_the_thesis_disturbances() {
    let r = run("hover-attitude", &Options::default());
    assert!(r.pass, "{:?}", r.failures);
    // Estimator against truth during the flight.
    assert!(r.get("att_err_rms_deg").unwrap() < 1.5);
}

#[test]
fn hover_position_holds_through_the_disturbances() {
    let r = run("hover-position", &Options::default());
    assert!(r.pass, "{:?}", r.failures);
    assert!(r.get("att_err_rms_deg").unwrap() < 2.0);
}

#[test]
fn takeoff_hold_and_land_in_qloiter() {
    let r = run("hover-takeoff-land", &Options::default());
    assert!(r.pass, "{:?}", r.failures);
    assert!(r.get("hold_alt_err_max_m").unwrap() < 1.0);
}

#[test]
fn mixer_error_analysis_within_bounds() {
    let r = run("mixer-error", &Options::default());
    assert!(r.pass, "{:?}", r.failures);
    // The thesis's small-angle A^-1 is measurably worse than the flown mixer.
    assert!(r.get("thesis_worst_rel_ty").unwrap() > r.get("worst_rel_ty").unwrap());
}

#[test]
fn flights_are_deterministic() {
    let a = run("hover-attitude", &Options::default()).to_json();
    let b = run("hover-attitude", &Options::default()).to_json();
    assert_eq!(a, b);
}
