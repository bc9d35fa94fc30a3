//! The wind envelope (autopilot/OPEN-WORK.md "Wind envelope"): the VTOL survey in wind from
//! behind and in turbulence, and the fixed-wing wind limit (autopilot/src/failsafe/wind_limit.rs).
//! A few representative cases of tests/campaigns/vtol-survey-wind.toml and
//! vtol-survey-turbulence.toml, each judged by the scenario's own bounds (forward transition
//! within 15 s, no altitude lost beyond 5 m, waypoints within WP_RADIUS + 10 m, the stall on a
//! 1 s mean, landing within 8 m); about 1-2 s each.

use pacflyer_autopilot::params::Params;
use pacflyer_testkit::harness::Variation;
use pacflyer_tests::campaign::fly;
use pacflyer_tests::scenarios::{check, Options};

fn survey(seed: u64, wind_m_s: f64, from_deg: f64, turbulence_m_s: f64) {
    survey_with(seed, wind_m_s, from_deg, turbulence_m_s, &[]);
}

fn survey_with(
    seed: u64,
    wind_m_s: f64,
    from_deg: f64,
    turbulence_m_s: f64,
    params: &[(&str, f32)],
) {
    let opts = Options { seed: Some(seed), ..Options::default() };
    let v = Variation {
        wind_speed_m_s: wind_m_s,
        wind_from_deg: from_deg,
        turbulence_m_s,
        params: params
            .iter()
            .map(|(name, x)| (Params::find(name).expect("a parameter"), *x))
            .collect(),
        ..Variation::default()
    };
    let r = fly("vtol-mission", &opts, &v).expect("vtol-mission");
    println!("{}", r.to_json());
    assert!(
        r.pass,
        "vtol-mission seed {seed} wind {wind_m_s} m/s from {from_deg} deg, turbulence \
         {turbulence_m_s}, {params:?}: {:?}",
        r.failures
    );
}

/// 8 m/s from behind the first leg: the forward transition used to take 14-17 s (the rotors'
/// push falls as the wing takes the weight); seed 3 was over the 15 s.
#[test]
fn survey_forward_transition_in_a_tail_wind() {
    for seed in [1, 3] {
        survey(seed, 8.0, 180.0, 0.0);
    }
}

/// 1.5 m/s RMS turbulence: still wind (seed 3 dipped under the stall speed for an instant),
/// and 8 m/s from ahead and from the side behind.
#[test]
fn survey_in_turbulence() {
    survey(3, 0.0, 0.0, 1.5);
    survey(1, 8.0, 0.0, 1.5);
    survey(2, 8.0, 135.0, 1.5);
}

/// The wing and the gusts held the aircraft 2.6-4.7 m up at a low thrust, level, slow and at
/// a steady height for LAND_DET_TIME, and it disarmed there ("on the ground" failed; seed 2,
/// 8 m/s from 135 deg, with the guidance's damping at 0.78, 0.80 or 0.85). Away from home's
/// height the land detector now waits 4 x LAND_DET_TIME (autopilot/src/flight/land_detect.rs).
#[test]
fn gusts_holding_the_wing_up_are_no_touchdown() {
    for damping in [0.78, 0.85] {
        survey_with(2, 8.0, 135.0, 1.5, &[("NAVL1_DAMPING", damping)]);
    }
}

/// 14 m/s, beyond 0.6 x AIRSPEED_CRUISE: "Wind over the limit: RTL" within 90 s of the leg
/// downwind, home within 240 s and 100 m (seeds 1-3: 15.0 s, 87-88 s, 45-50 m).
#[test]
fn wind_beyond_the_wing_returns_home() {
    check("cruise-wind-limit", Some(1));
}

/// 8 m/s: GUIDED for three minutes without a word.
#[test]
fn wind_within_the_envelope_stays_quiet() {
    check("cruise-wind-quiet", Some(1));
}
