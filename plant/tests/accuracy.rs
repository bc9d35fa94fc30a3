//! Accuracy of the integration the plant runs by default (Heun's method at 500 Hz,
//! `Integrator::Heun`) against a converged reference: the same model by classical RK4 at
//! 10 kHz. Three open-loop segments of 30 s, no noise, no wind: a hover at the open-loop hover
//! commands (unstable: it drifts off and tumbles slowly, as the real aircraft would), a
//! transition (front rotors tilted forward under power) and a cruise (level trim at 18.5 m/s
//! with an elevator and an aileron doublet).
//!
//! The stated bound, after 30 s: position within 5 cm, attitude (largest Euler angle
//! difference) within 0.2 deg of the reference. Measured when this test was written, at the
//! default 500 Hz: 2.3 cm and 0.074 deg (hover), 1.4 cm and 0.005 deg (transition), 2.8 cm and
//! 0.016 deg (cruise); at 1 kHz a half to a third of that.
//! The error is first order in the physics step whatever the integrator: servo, tilt and
//! battery states are held over each physics step, so RK4 is no closer to the reference than
//! Heun at the same rate (they differ by a tenth of their distance to it or less); the test
//! checks that too, and that halving the step halves the error (the reference is converged). The closed-loop counterpart (the autopilot flying) is
//! `tests/tests/plant_accuracy.rs`.

use pacflyer_plant::environment::atmosphere;
use pacflyer_plant::{trim, Airframe, InitialState, Integrator, SimConfig, Simulation};

/// The harness's step (tests/kit): one physics step at the default rate.
const STEP_S: f64 = 0.002;
const SEGMENT_S: f64 = 30.0;
const CRUISE_M_S: f64 = 18.5;
/// The stated bounds after `SEGMENT_S`.
const POSITION_BOUND_M: f64 = 0.05;
const ATTITUDE_BOUND_DEG: f64 = 0.2;

#[derive(Clone, Copy, Debug)]
enum Segment {
    Hover,
    Transition,
    Cruise,
}

fn config(segment: Segment, integrator: Integrator, rate_hz: f64) -> SimConfig {
    let initial = match segment {
        Segment::Hover => {
            InitialState::Air { altitude_m: 300.0, heading_deg: 0.0, airspeed_m_s: 0.0 }
        }
        // It dives about 300 m in the 30 s.
        Segment::Transition => {
            InitialState::Air { altitude_m: 600.0, heading_deg: 0.0, airspeed_m_s: 0.0 }
        }
        Segment::Cruise => {
            InitialState::Air { altitude_m: 300.0, heading_deg: 0.0, airspeed_m_s: CRUISE_M_S }
        }
    };
    SimConfig {
        initial,
        integrator,
        physics_rate_hz: rate_hz,
        sensor_noise: false,
        ..SimConfig::default()
    }
}

/// Commands at time `t_s` of the segment (`base`: the trim of its start).
fn commands(segment: Segment, base: [f32; 8], t_s: f64) -> [f32; 8] {
    let mut c = base;
    match segment {
        Segment::Hover => {}
        Segment::Transition => {
            // Front rotors forward from 2 s on at the tilt mechanism's rate, with more power.
            if t_s >= 2.0 {
                c[4] = 1.0;
                c[0] += 0.05;
                c[1] += 0.05;
            }
        }
        Segment::Cruise => {
            let pulse = |from: f64| {
                if (from..from + 1.0).contains(&t_s) {
                    0.3
                } else if (from + 1.0..from + 2.0).contains(&t_s) {
                    -0.3
                } else {
                    0.0
                }
            };
            c[6] += pulse(5.0);
            c[5] += pulse(12.0);
        }
    }
    c
}

/// Position (NED, m) and Euler angles (rad) after `SEGMENT_S`, and whether it stayed in the air.
fn fly(segment: Segment, integrator: Integrator, rate_hz: f64) -> ([f64; 3], [f64; 3], bool) {
    let mut sim = Simulation::new(Airframe::pacflyer(), config(segment, integrator, rate_hz));
    let base = match segment {
        Segment::Hover | Segment::Transition => sim.hover_commands(),
        Segment::Cruise => {
            let alt_msl_m = sim.config().origin.alt_msl_m - sim.truth().position_ned_m[2];
            let rho = atmosphere(&sim.airframe().environment, alt_msl_m).density_kg_m3;
            let t = trim::level(sim.model(), CRUISE_M_S, rho).expect("level trim at 18.5 m/s");
            sim.trim_commands(&t)
        }
    };
    let steps = (SEGMENT_S / STEP_S).round() as usize;
    let mut airborne = true;
    for i in 0..steps {
        sim.step(&commands(segment, base, i as f64 * STEP_S), STEP_S);
        airborne &= !sim.truth().on_ground;
    }
    let t = sim.truth();
    (t.position_ned_m, t.euler_rad, airborne)
}

/// (position difference m, largest Euler angle difference deg).
fn difference(a: &([f64; 3], [f64; 3], bool), b: &([f64; 3], [f64; 3], bool)) -> (f64, f64) {
    let dp = (0..3).map(|i| (a.0[i] - b.0[i]).powi(2)).sum::<f64>().sqrt();
    let da = (0..3)
        .map(|i| {
            let d = a.1[i] - b.1[i];
            (d + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
        })
        .map(f64::abs)
        .fold(0.0, f64::max);
    (dp, da.to_degrees())
}

/// The checks for one segment.
fn check(segment: Segment) {
    let default = SimConfig::default();
    assert_eq!((default.integrator, default.physics_rate_hz), (Integrator::Heun, 500.0));
    let reference = fly(segment, Integrator::Rk4, 10_000.0);
    let fast = fly(segment, Integrator::Heun, 500.0);
    let rk4 = fly(segment, Integrator::Rk4, 500.0);
    let fine = fly(segment, Integrator::Heun, 1000.0);
    let (dp, da) = difference(&fast, &reference);
    let (dp_rk4, da_rk4) = difference(&rk4, &reference);
    let (dp_fine, _) = difference(&fine, &reference);
    let (dp_pair, _) = difference(&fast, &rk4);
    println!(
        "{segment:?}: Heun 500 Hz {dp:.2e} m {da:.2e} deg, RK4 500 Hz {dp_rk4:.2e} m \
         {da_rk4:.2e} deg, Heun 1 kHz {dp_fine:.2e} m; Heun vs RK4 at 500 Hz {dp_pair:.2e} m; \
         reference ends at {:?}",
        reference.0
    );
    assert!(reference.2 && fast.2, "{segment:?}: the segment must stay in the air");
    assert!(dp < POSITION_BOUND_M, "{segment:?}: position {dp} m off the reference");
    assert!(da < ATTITUDE_BOUND_DEG, "{segment:?}: attitude {da} deg off the reference");
    // The integrator is not what limits the accuracy ...
    assert!(dp_pair < 0.2 * dp_rk4, "{segment:?}: Heun and RK4 differ by {dp_pair} m");
    // ... the physics step is: half the step, about half the error.
    assert!(dp_fine < 0.7 * dp, "{segment:?}: 1 kHz {dp_fine} m vs 500 Hz {dp} m");
}

#[test]
fn open_loop_hover_stays_within_the_bound_of_the_reference() {
    check(Segment::Hover);
}

#[test]
fn open_loop_transition_stays_within_the_bound_of_the_reference() {
    check(Segment::Transition);
}

#[test]
fn open_loop_cruise_stays_within_the_bound_of_the_reference() {
    check(Segment::Cruise);
}
