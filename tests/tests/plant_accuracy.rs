//! Closed-loop accuracy of the plant's default integration (Heun at 500 Hz,
//! `pacflyer_plant::Integrator`): the autopilot core flies the same script against it and
//! against the reference (the same model by RK4 at 10 kHz), same seed, same sensor noise, and
//! the two flights' truths are compared after each 30 s segment: a QLOITER hover at 40 m, a
//! STABILIZE forward transition and a GUIDED cruise after it towards one fixed point. The
//! open-loop counterpart is `plant/tests/accuracy.rs`.
//!
//! The cruise holds a track rather than STABILIZE's free heading: the flights leave the
//! transition with their headings 0.04 deg apart (seed 3, with the front rotors' slipstream
//! over the wing; within the attitude bound), and an unheld heading turns that into 0.5 m
//! across the track over the 650 m of cruise, which is the attitude difference carried
//! forward, not an integration error of the cruise (Heun and RK4 at the same 10 kHz agree to
//! 0.2 mm; the gap does not shrink with Heun's step: 0.71, 0.77, 0.52 m at 0.5, 1, 2 kHz).
//!
//! Every mode change happens at a fixed simulated time (not on an event), so both flights get
//! the same commands from the ground side; what differs is only the integration. The rotors'
//! IMU vibration is switched off in both: it is sampled at the physics rate on purpose, so at
//! 10 kHz the IMU's step mean of it differs from the 500 Hz one (a sensor input, not an
//! integration error).
//!
//! The stated bound after each segment: position within 0.25 m, attitude (largest Euler angle
//! difference) within 0.5 deg. Measured when this test was written (seed 3): 0.6 mm and
//! 0.053 deg after the hover, 6.4 cm and 0.004 deg after the transition (520 m flown), 9.7 cm
//! and 0.004 deg after the cruise (1.2 km flown); `-- --nocapture` prints them.

use pacflyer_autopilot::flight::Goto;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_plant::{Airframe, Integrator, SimConfig, TruthState};
use pacflyer_testkit::harness::Harness;
use pacflyer_tests::scenarios_vtol::Flight;

const POSITION_BOUND_M: f64 = 0.25;
const ATTITUDE_BOUND_DEG: f64 = 0.5;

/// Simulated times of the script (s): arm and take off to 40 m; hover; STABILIZE; GUIDED cruise.
const TAKEOFF_S: f64 = 20.0;
const HOVER_FROM_S: f64 = 45.0;
const TRANSITION_FROM_S: f64 = HOVER_FROM_S + 30.0;
const CRUISE_FROM_S: f64 = TRANSITION_FROM_S + 30.0;
const END_S: f64 = CRUISE_FROM_S + 30.0;

/// Truth at the end of the hover, the transition and the cruise segment.
fn fly(config: SimConfig) -> [TruthState; 3] {
    let mut airframe = Airframe::pacflyer();
    airframe.sensors.vibration_scale = 0.0;
    let mut f = Flight::with_harness(Harness::with_airframe(airframe, config));
    let to = |f: &mut Flight, t_s: f64| {
        let left = t_s - f.h.time_s();
        f.fly(left, |_| {});
    };
    to(&mut f, TAKEOFF_S);
    assert!(f.h.core.vehicle().status().prearm_ok, "pre-arm checks pass by {TAKEOFF_S} s");
    let now = f.h.now();
    let v = f.h.core.vehicle_mut();
    v.request_mode(now, FlightMode::QLoiter).expect("QLOITER");
    v.request_arm(now, false).expect("arm");
    v.request_takeoff(now, 40.0).expect("take-off");
    to(&mut f, TRANSITION_FROM_S);
    let hover = f.h.truth();
    assert!((-hover.position_ned_m[2] - 40.0).abs() < 3.0, "hovering at 40 m: {hover:?}");
    assert!(f.mode(FlightMode::Stabilize), "STABILIZE");
    to(&mut f, CRUISE_FROM_S);
    let transition = f.h.truth();
    // The same point for both flights: 3 km north of the origin, 30 m west, 80 m up (where the
    // transition leaves the aircraft heading).
    let o = f.h.sim.config().origin;
    let r_m = 6_378_137.0f64;
    let ahead = Goto {
        lat_e7: ((o.lat_deg + (3000.0 / r_m).to_degrees()) * 1e7).round() as i32,
        lon_e7: ((o.lon_deg - (30.0 / (r_m * o.lat_deg.to_radians().cos())).to_degrees()) * 1e7)
            .round() as i32,
        alt_m: (o.alt_msl_m + 80.0) as f32,
        alt_relative: false,
    };
    let now = f.h.now();
    let v = f.h.core.vehicle_mut();
    v.request_mode(now, FlightMode::Guided).expect("GUIDED");
    v.request_goto(now, &ahead).expect("goto");
    to(&mut f, END_S);
    let cruise = f.h.truth();
    assert!(cruise.airspeed_m_s > 13.0, "cruising: {cruise:?}");
    [hover, transition, cruise]
}

#[test]
fn closed_loop_flight_on_the_default_plant_stays_within_the_bound_of_the_reference() {
    let default = SimConfig { seed: 3, ..SimConfig::default() };
    let reference =
        SimConfig { integrator: Integrator::Rk4, physics_rate_hz: 10_000.0, ..default.clone() };
    let a = fly(default);
    let b = fly(reference);
    for (name, (x, y)) in ["hover", "transition", "cruise"].iter().zip(a.iter().zip(&b)) {
        let dp = (0..3).map(|i| (x.position_ned_m[i] - y.position_ned_m[i]).powi(2)).sum::<f64>();
        let da = (0..3)
            .map(|i| {
                let d = x.euler_rad[i] - y.euler_rad[i];
                ((d + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI)
                    .abs()
            })
            .fold(0.0, f64::max)
            .to_degrees();
        let dp = dp.sqrt();
        println!(
            "{name}: position {dp:.3e} m, attitude {da:.3e} deg apart; reference at {:?} m, {:.1} m/s",
            y.position_ned_m, y.airspeed_m_s
        );
        assert!(dp < POSITION_BOUND_M, "{name}: position {dp} m off the reference");
        assert!(da < ATTITUDE_BOUND_DEG, "{name}: attitude {da} deg off the reference");
    }
}
