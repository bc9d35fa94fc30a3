//! Soaring scenarios (docs/scenarios.md): motor-off gliding with SOAR_ENABLE in CRUISE, a
//! thermal found and climbed in THERMAL (mode 24), and the motor's return at SOAR_ALT_MIN.
//! Air start as the cruise scenarios (scenarios_cruise.rs); home is then set on the ground
//! below the start, so the SOAR_ALT_* heights are heights above the plant's origin.

use crate::report::Report;
use crate::scenarios_cruise::{cruise_config, start_cruise};
use crate::scenarios_vtol::{Flight, STALL_M_S};
use pacflyer_autopilot::actuators::FRONT_RIGHT_MOTOR;
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::params::ParamId as P;
use pacflyer_autopilot::time::Micros;
use pacflyer_plant::{SimConfig, Thermal};
use pacflyer_testkit::harness::rc_input;

scenario_table! {
    |seed|
    "soar-thermal" => soar_thermal(seed),
    "soar-glide" => soar_glide(seed),
    "soar-auto" => soar_auto(seed),
}

/// The thermal of soar-thermal: 4 m/s at the core, Gaussian radius 100 m, 900 m north of the
/// start (a strong cumulus thermal; plant/MODEL.md "Thermals").
pub const THERMAL: Thermal =
    Thermal { center_ne_m: [900.0, 30.0], strength_m_s: 4.0, radius_m: 100.0, start_s: 0.0 };
/// Start height, and soar-thermal's SOAR_ALT_MAX, m above the origin.
const START_ALT_M: f64 = 300.0;
const THERMAL_ALT_MAX_M: f32 = 360.0;
/// soar-glide's start height, m (SOAR_ALT_MIN stays at its default 50 m).
const GLIDE_START_M: f64 = 110.0;

/// Bounds of soar-thermal (docs/scenarios.md).
const DETECT_MAX_S: f64 = 8.0;
const CENTRE_MAX_M: f64 = 30.0;
const CLIMB_MIN_M_S: f64 = 1.0;
const EXIT_ALT_M: f64 = 5.0;
/// soar-glide: the motor comes back within this of SOAR_ALT_MIN, m, and the height it holds.
const MOTOR_ON_ALT_M: f64 = 3.0;
const HOLD_ALT_M: f64 = 5.0;

/// Air start at `alt_m`, home on the ground below, SOAR_ENABLE, then CRUISE with the sticks
/// centred (the course north locked).
fn start_soaring(r: &mut Report, seed: u64, alt_m: f64, thermals: Vec<Thermal>) -> Option<Flight> {
    let mut cfg = cruise_config(seed, alt_m, 0.0, vec![]);
    cfg.thermals = thermals;
    let (mut f, _, _) = start_cruise(r, cfg, alt_m, None)?;
    let o = f.h.sim.config().origin;
    let now = f.h.now();
    let v = f.h.core.vehicle_mut();
    v.set_home(now, (o.lat_deg * 1e7) as i32, (o.lon_deg * 1e7) as i32, o.alt_msl_m as f32);
    f.h.core.params_mut().set(P::SOAR_ENABLE, 1.0).expect("in range");
    f.fly(2.0, |_| {});
    f.h.rc = Some(rc_input(1500, 1500, 1500, 1500));
    f.fly(0.1, |_| {});
    r.require("CRUISE accepted", f.mode(FlightMode::Cruise));
    Some(f)
}

fn front_motor(f: &Flight) -> f32 {
    f.h.core.actuators().0[FRONT_RIGHT_MOTOR]
}

/// soar-thermal: CRUISE north at 300 m with soaring on (motor stopped above SOAR_ALT_MIN);
/// the glide meets [`THERMAL`]; THERMAL must start, centre on the core, climb with the motor
/// off to SOAR_ALT_MAX = 360 m, and hand back to CRUISE. Figures on the truth: detection delay
/// (from the first time within the thermal's radius R to THERMAL), the mean climb rate in
/// THERMAL against the core's 4 m/s, the height gained, the distance of the last circle's
/// centre (mean truth position over it) from the core.
pub fn soar_thermal(seed: u64) -> Report {
    let mut r = Report::new("soar-thermal");
    let Some(mut f) = start_soaring(&mut r, seed, START_ALT_M, vec![THERMAL]) else {
        return r;
    };
    f.h.core.params_mut().set(P::SOAR_ALT_MAX, THERMAL_ALT_MAX_M).expect("in range");
    let core = THERMAL.center_ne_m;
    let dist = |f: &Flight| {
        let p = f.h.truth().position_ned_m;
        (p[0] - core[0]).hypot(p[1] - core[1])
    };
    let (mut t_in_r, mut t_thermal, mut t_exit) = (None, None, None);
    let (mut alt_in, mut alt_out) = (0.0, 0.0);
    let (mut motor_max, mut min_airspeed) = (0.0f32, f64::MAX);
    let mut track: Vec<(f64, [f64; 2])> = Vec::new();
    let done = f.until(
        400.0,
        |f| {
            let t = f.h.time_s();
            let mode = f.h.core.vehicle().mode();
            min_airspeed = min_airspeed.min(f.h.truth().airspeed_m_s);
            if t_in_r.is_none() && dist(f) < THERMAL.radius_m {
                t_in_r = Some(t);
            }
            if mode == FlightMode::Thermal {
                if t_thermal.is_none() {
                    t_thermal = Some(t);
                    alt_in = f.alt_m();
                }
                motor_max = motor_max.max(front_motor(f));
                let p = f.h.truth().position_ned_m;
                track.push((t, [p[0], p[1]]));
            } else if t_thermal.is_some() && t_exit.is_none() {
                t_exit = Some(t);
                alt_out = f.alt_m();
            }
        },
        // Back in CRUISE near SOAR_ALT_MAX: THERMAL has ended there.
        |f| {
            f.h.core.vehicle().mode() == FlightMode::Cruise
                && f.alt_m() > THERMAL_ALT_MAX_M as f64 - 5.0
        },
    );
    r.require("back in CRUISE at SOAR_ALT_MAX within 400 s", done);
    r.require("THERMAL entered", t_thermal.is_some());
    r.require("THERMAL left", t_exit.is_some());
    let (Some(t_r), Some(t_th), Some(t_ex)) = (t_in_r, t_thermal, t_exit) else {
        return r;
    };
    r.at_most("detection_delay_s", t_th - t_r, DETECT_MAX_S);
    let climb = (alt_out - alt_in) / (t_ex - t_th);
    r.at_least("climb_rate_m_s", climb, CLIMB_MIN_M_S);
    r.set("thermal_core_m_s", THERMAL.strength_m_s);
    r.set("height_gained_m", alt_out - alt_in);
    r.set("thermal_s", t_ex - t_th);
    // SOAR_ALT_MAX is on the estimate's height: the truth within its error of it.
    r.at_most("exit_alt_err_m", (alt_out - THERMAL_ALT_MAX_M as f64).abs(), EXIT_ALT_M);
    // The last circle: about 2 pi WP_LOITER_RAD at the thermal airspeed.
    let period = 2.0 * std::f64::consts::PI * 60.0 / 17.0;
    let last: Vec<_> = track.iter().filter(|(t, _)| *t > t_ex - period).collect();
    let n = last.len().max(1) as f64;
    let c = [
        last.iter().map(|(_, p)| p[0]).sum::<f64>() / n,
        last.iter().map(|(_, p)| p[1]).sum::<f64>() / n,
    ];
    r.at_most("centring_dist_m", (c[0] - core[0]).hypot(c[1] - core[1]), CENTRE_MAX_M);
    r.at_most("thermal_front_motor_max", motor_max as f64, 0.0);
    r.require("CRUISE resumed", f.h.core.vehicle().mode() == FlightMode::Cruise);
    r.set("min_airspeed_m_s", min_airspeed);
    r.require("no stall", min_airspeed > STALL_M_S);
    r
}

/// soar-glide: CRUISE north at 110 m with soaring on and no thermal: the motor stops, the
/// glide sinks to SOAR_ALT_MIN (50 m) where the motor comes back and CRUISE holds that height.
/// Figures on the truth: the glide's sink rate and airspeed, the height the motor came back
/// at, the height held for 30 s after.
pub fn soar_glide(seed: u64) -> Report {
    let mut r = Report::new("soar-glide");
    let Some(mut f) = start_soaring(&mut r, seed, GLIDE_START_M, vec![]) else {
        return r;
    };
    let alt_min = f.h.core.params().get(P::SOAR_ALT_MIN) as f64;
    f.fly(3.0, |_| {});
    r.require("motor stopped", f.h.core.vehicle().soaring().motor_cut && front_motor(&f) == 0.0);
    let (t0, alt0) = (f.h.time_s(), f.alt_m());
    let mut speeds = Vec::new();
    let mut min_airspeed = f64::MAX;
    let on = f.until(
        120.0,
        |f| {
            speeds.push(f.h.truth().airspeed_m_s);
            min_airspeed = min_airspeed.min(f.h.truth().airspeed_m_s);
        },
        |f| front_motor(f) > 0.0,
    );
    r.require("motor back on", on);
    let alt_on = f.alt_m();
    r.set("glide_sink_m_s", (alt0 - alt_on) / (f.h.time_s() - t0));
    r.set("glide_airspeed_m_s", speeds.iter().sum::<f64>() / speeds.len().max(1) as f64);
    r.at_most("motor_on_alt_err_m", (alt_on - alt_min).abs(), MOTOR_ON_ALT_M);
    let mut dev = 0.0f64;
    f.fly(30.0, |f| {
        dev = dev.max((f.alt_m() - alt_on).abs());
        min_airspeed = min_airspeed.min(f.h.truth().airspeed_m_s);
    });
    r.at_most("hold_alt_dev_m", dev, HOLD_ALT_M);
    r.require("still CRUISE", f.h.core.vehicle().mode() == FlightMode::Cruise);
    r.set("min_airspeed_m_s", min_airspeed);
    r.require("no stall", min_airspeed > STALL_M_S);
    r
}

/// soar-auto's thermal: on vtol-auto-leg's 1.5 km leg north, 500 m out.
const AUTO_THERMAL: Thermal =
    Thermal { center_ne_m: [500.0, 0.0], strength_m_s: 4.0, radius_m: 100.0, start_s: 0.0 };
/// soar-auto's SOAR_ALT_MIN, SOAR_ALT_CUTOFF and SOAR_ALT_MAX, m: the motor stops on the
/// leg's climb to 50 m, THERMAL climbs to 90 m.
const AUTO_SOAR_M: [f32; 3] = [10.0, 45.0, 90.0];

/// soar-auto: vtol-auto-leg's mission (VTOL take-off to 40 m, a leg of 1.5 km north at 50 m,
/// VTOL landing) with soaring on and [`AUTO_THERMAL`] on the leg: THERMAL from AUTO's leg,
/// the motor off in it, the climb to SOAR_ALT_MAX, AUTO resumed on the same item, and the
/// mission flown to its landing.
pub fn soar_auto(seed: u64) -> Report {
    let mut r = Report::new("soar-auto");
    let cfg = SimConfig { seed, thermals: vec![AUTO_THERMAL], ..SimConfig::default() };
    let mut h = pacflyer_testkit::harness::Harness::new(cfg);
    h.core = Autopilot::new(
        crate::scenarios_vtol::storage_with(&crate::scenarios_vtol::AUTO_LEG),
        Micros(h.sim.time_us()),
    );
    for (id, v) in
        [P::SOAR_ALT_MIN, P::SOAR_ALT_CUTOFF, P::SOAR_ALT_MAX].into_iter().zip(AUTO_SOAR_M)
    {
        h.core.params_mut().set(id, v).expect("in range");
    }
    h.core.params_mut().set(P::SOAR_ENABLE, 1.0).expect("in range");
    let mut f = Flight::with_harness(h);
    f.start_auto(&mut r);
    let (mut t_in, mut alt_in, mut item_in) = (None, 0.0, 0u16);
    let (mut t_out, mut alt_out, mut item_out) = (None, 0.0, 0u16);
    let mut motor_max = 0.0f32;
    let done = f.until(
        900.0,
        |f| {
            let v = f.h.core.vehicle();
            let thermal = v.mode() == FlightMode::Thermal;
            if thermal {
                motor_max = motor_max.max(front_motor(f));
                if t_in.is_none() {
                    (t_in, alt_in, item_in) = (Some(f.h.time_s()), f.alt_m(), v.mission_current());
                }
            } else if t_in.is_some() && t_out.is_none() {
                // The item handed back to counts only if the mode is AUTO again.
                let item =
                    if v.mode() == FlightMode::Auto { v.mission_current() } else { u16::MAX };
                (t_out, alt_out, item_out) = (Some(f.h.time_s()), f.alt_m(), item);
            }
        },
        |f| !f.h.core.vehicle().armed(),
    );
    r.require("mission ended disarmed", done);
    r.require("THERMAL entered from AUTO's leg", t_in.is_some() && item_in == 2);
    let (Some(a), Some(b)) = (t_in, t_out) else {
        return r;
    };
    r.require("AUTO resumed on the same item", item_out == 2);
    r.at_most("thermal_front_motor_max", motor_max as f64, 0.0);
    r.at_most("exit_alt_err_m", (alt_out - AUTO_SOAR_M[2] as f64).abs(), EXIT_ALT_M);
    r.set("height_gained_m", alt_out - alt_in);
    r.set("climb_rate_m_s", (alt_out - alt_in) / (b - a));
    r.set("thermal_s", b - a);
    r
}
