//! The cruise and transition scenarios of docs/scenarios.md (thesis figs. 4.6-4.8,
//! 5.4, 5.5), flown in process against the plant with full sensor noise (fixed seed).
//!
//! The vehicle flies them as SITL and the firmware do: `Autopilot` with its own modes and
//! transitions, modes and commands through its request API, sticks through RC input,
//! disturbances from the plant. Figures of merit are judged on the plant's truth (what the
//! aircraft did), with the estimator's error reported beside them.
//!
//! Cruise starts in the air: the plant trimmed in level flight at 20 m/s, the core disarmed
//! while its estimator converges (open loop on the trim, 6 s), then armed at the trim
//! throttle in QSTABILIZE (one outer step, which leaves the ground state) and put into
//! MANUAL, which is fixed-wing at once. The vehicle's front tilt starts up, so the rotors
//! swing back towards vertical and forward again (about 2 s); each scenario lets its
//! fixed-wing mode settle before its measurement, so its disturbances come later than the
//! thesis's (the windows are the thesis's, shifted).

use crate::metrics::EstimatorError;
use crate::report::Report;
use crate::scenarios_vtol::{Flight, STALL_M_S};
use pacflyer_autopilot::actuators::{AILERON, ELEVATOR, FRONT_RIGHT_MOTOR, FRONT_TILT, RUDDER};
use pacflyer_autopilot::control::transition::hover_weight;
use pacflyer_autopilot::estimation::{Health, NavEstimate};
use pacflyer_autopilot::flight::{Goto, LandedState, VtolState};
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::params::ParamId as P;
use pacflyer_autopilot::sensors::{AirspeedSample, RcInput};
use pacflyer_plant::{Disturbance, InitialState, SimConfig};
use pacflyer_testkit::harness::{rc_input, GcsLink, Harness};

pub const NAMES: [&str; 5] = [
    "cruise-open-loop",
    "cruise-attitude",
    "cruise-bearing",
    "transition-forward",
    "transition-back",
];

/// Plant time at which the attitude scenarios' measurement starts: the air start (6 s) and
/// the attitude loops' settling after it (20 s: the pitch trim after the tilt swing).
const SETTLED_S: f64 = 26.0;
/// Seconds the navigation scenarios fly their first leg after the air start before their
/// manoeuvre (the thesis's 6 s hold).
const HOLD_S: f64 = 6.0;
/// Distance of the DO_REPOSITION point that stands in for a bearing: far enough that the
/// loiter circle round it (WP_LOITER_RAD) bends the course by well under a degree, m.
const BEARING_POINT_M: f64 = 200_000.0;

pub fn run(name: &str, seed: Option<u64>) -> Option<Report> {
    let seed = seed.unwrap_or(1);
    Some(match name {
        "cruise-open-loop" => cruise_open_loop(seed),
        "cruise-attitude" => cruise_attitude(seed),
        "cruise-bearing" => cruise_bearing(seed),
        "transition-forward" => transition_forward(seed),
        "transition-back" => transition_back(seed),
        _ => return None,
    })
}

// ---------------------------------------------------------------- starting a flight

/// Level trim of the plant at `airspeed_m_s` and `altitude_m` (open-loop warm-up commands).
fn trim_commands(h: &Harness, airspeed_m_s: f64, altitude_m: f64) -> [f32; 8] {
    let af = h.sim.airframe();
    let rho = pacflyer_plant::environment::atmosphere(
        &af.environment,
        h.sim.config().origin.alt_msl_m + altitude_m,
    )
    .density_kg_m3;
    let t = pacflyer_plant::trim::level(h.sim.model(), airspeed_m_s, rho).expect("level trim");
    h.sim.trim_commands(&t)
}

/// The RC sticks that give `cmd`'s surfaces and front throttle in MANUAL (surfaces follow the
/// sticks past RC_DEADZONE, throttle 1000-2000 us).
fn trim_sticks(h: &Harness, cmd: &[f32; 8]) -> RcInput {
    let dz = h.core.params().get(P::RC_DEADZONE);
    let stick = |u: f32| -> u16 {
        if u == 0.0 {
            1500
        } else {
            let v = u.signum() * (u.abs() * (1.0 - dz) + dz);
            (1500.0 + 500.0 * v).round() as u16
        }
    };
    let throttle = (1000.0 + 1000.0 * cmd[FRONT_RIGHT_MOTOR]).round() as u16;
    rc_input(stick(cmd[AILERON]), stick(cmd[ELEVATOR]), throttle, stick(cmd[RUDDER]))
}

/// Open loop on `cmd` while the core's estimator converges; true once it has attitude,
/// position and altitude.
fn warm_up(h: &mut Harness, cmd: &[f32; 8], secs: f64, est: &mut EstimatorError) -> bool {
    let end = h.time_s() + secs;
    while h.time_s() < end {
        h.step_with(cmd);
        est.sample(h);
    }
    h.estimate().health.has(Health::ATTITUDE | Health::HORIZ_POS | Health::VERT_POS)
}

/// The pitot's zero as calibrated on the ground before the launch: the core averages the
/// first 50 samples as the offset with the aircraft still (as ArduPilot calibrates at boot);
/// an air start at 20 m/s would take the dynamic pressure for the offset. The plant's residual
/// offset is 0.5 Pa (1 sigma), so still air reads about 0 Pa.
fn ground_calibrate_pitot(h: &mut Harness) {
    let now = h.now();
    for _ in 0..50 {
        h.core.handle_airspeed(now, &AirspeedSample { diff_pressure_pa: 0.0, temperature_c: 15.0 });
    }
}

/// Air start in level cruise at `alt_m` (see the module docs), ending in MANUAL with the
/// sticks at the plant's trim; returns those sticks.
fn cruise_air_start(
    f: &mut Flight,
    alt_m: f64,
    est: &mut EstimatorError,
) -> Result<RcInput, String> {
    let h = &mut f.h;
    ground_calibrate_pitot(h);
    let cmd = trim_commands(h, 20.0, alt_m);
    if !warm_up(h, &cmd, 6.0, est) {
        return Err("estimator did not converge".into());
    }
    let sticks = trim_sticks(h, &cmd);
    h.rc = Some(sticks);
    // Let the RC frame arrive, still open loop.
    h.step_with(&cmd);
    let now = h.now();
    let v = h.core.vehicle_mut();
    v.request_mode(now, FlightMode::QStabilize).map_err(|e| e.to_string())?;
    v.request_arm(now, true).map_err(|e| e.to_string())?;
    if !f.until(0.1, |_| {}, |f| f.h.core.vehicle().landed_state() == LandedState::InAir) {
        return Err("did not take over in QSTABILIZE".into());
    }
    if !f.mode(FlightMode::Manual) {
        return Err("MANUAL refused".into());
    }
    Ok(sticks)
}

/// A cruise flight from `cfg` (an air start at `alt_m`), its estimator error and the trim
/// sticks; `None` after recording the failure in `r`.
fn start_cruise(
    r: &mut Report,
    cfg: SimConfig,
    alt_m: f64,
    h_step_s: Option<f64>,
) -> Option<(Flight, EstimatorError, RcInput)> {
    let mut est = EstimatorError::new(cfg.origin);
    let mut h = Harness::new(cfg);
    if let Some(dt) = h_step_s {
        h.step_s = dt;
    }
    let mut f = Flight::with_harness(h);
    match cruise_air_start(&mut f, alt_m, &mut est) {
        Ok(trim) => Some((f, est, trim)),
        Err(e) => {
            r.require(&format!("start: {e}"), false);
            None
        }
    }
}

/// GUIDED on `bearing_deg` at `alt_m` for the thesis's first-leg hold.
fn guided_leg(
    r: &mut Report,
    f: &mut Flight,
    est: &mut EstimatorError,
    bearing_deg: f64,
    alt_m: f64,
) {
    let ok = guided_bearing(f, bearing_deg, alt_m);
    r.require(&format!("GUIDED on {bearing_deg} deg at {alt_m} m"), ok);
    f.fly(HOLD_S, |f| est.sample(&f.h));
}

/// DO_REPOSITION `dist_m` from the estimate along `bearing_deg` at `alt_m` above the plant's
/// origin (AMSL, so the target is the height the scenario names, as the estimate sees it).
fn point_along(f: &Flight, bearing_deg: f64, dist_m: f64, alt_m: f64) -> Goto {
    let e: &NavEstimate = f.h.estimate();
    let (lat, lon) = (e.lat_e7 as f64 * 1e-7, e.lon_e7 as f64 * 1e-7);
    let (s, c) = bearing_deg.to_radians().sin_cos();
    let r = 6_378_137.0;
    let lat_t = lat + (dist_m * c / r).to_degrees();
    let lon_t = lon + (dist_m * s / (r * lat.to_radians().cos())).to_degrees();
    Goto {
        lat_e7: (lat_t * 1e7).round() as i32,
        lon_e7: (lon_t * 1e7).round() as i32,
        alt_m: (f.h.sim.config().origin.alt_msl_m + alt_m) as f32,
        alt_relative: false,
    }
}

/// Sticks centred, the throttle stick where `trim` has it: FBWA's wings level at
/// PTCH_TRIM_DEG at the trim throttle.
fn centred(trim: &RcInput) -> RcInput {
    let c = &trim.channels_us;
    rc_input(1500, 1500, c[2], 1500)
}

/// GUIDED towards a point far along `bearing_deg` at `alt_m`: the navigator's bearing and
/// height hold at AIRSPEED_CRUISE (thesis fig. 4.5), as a ground station commands it.
fn guided_bearing(f: &mut Flight, bearing_deg: f64, alt_m: f64) -> bool {
    let g = point_along(f, bearing_deg, BEARING_POINT_M, alt_m);
    let now = f.h.now();
    f.h.core.vehicle_mut().request_goto(now, &g).is_ok()
}

fn cruise_config(
    seed: u64,
    altitude_m: f64,
    heading_deg: f64,
    disturbances: Vec<Disturbance>,
) -> SimConfig {
    SimConfig {
        seed,
        initial: InitialState::Air { altitude_m, heading_deg, airspeed_m_s: 20.0 },
        disturbances,
        ..SimConfig::default()
    }
}

fn pulse(start_s: f64, duration_s: f64, torque: [f64; 3]) -> Disturbance {
    Disturbance { start_s, duration_s, torque_body_nm: torque, force_body_n: [0.0; 3] }
}

fn finish_estimator(r: &mut Report, est: &EstimatorError) {
    r.set("att_err_rms_deg", est.attitude_deg.rms());
    r.set("att_err_max_deg", est.attitude_deg.max());
    r.set("alt_err_rms_m", est.vertical_m.rms());
}

/// The estimator's NED down (its origin is the first GPS fix) for `alt_m` above the plant's
/// origin, from the estimate's own geodetic altitude.
fn down_for_alt(h: &Harness, alt_m: f64) -> f32 {
    let e = h.estimate();
    let alt_msl = h.sim.config().origin.alt_msl_m + alt_m;
    ((e.pos_ned_m.z + e.alt_msl_m) as f64 - alt_msl) as f32
}

/// The hover weight the vehicle flies now, from its front tilt command.
fn flown_hover_weight(h: &Harness) -> f32 {
    let tilt_deg = h.core.actuators().0[FRONT_TILT] * 90.0;
    hover_weight(h.core.params(), &tilt_deg)
}

fn deg(r: f64) -> f64 {
    r.to_degrees()
}

fn wrap_deg(d: f64) -> f64 {
    (d + 180.0).rem_euclid(360.0) - 180.0
}

/// Oscillation of `x(t)` about its mean: (period s, damping ratio, peak-to-peak ratio) from
/// successive maxima and minima (log decrement of the peak-to-peak amplitudes).
pub fn oscillation(samples: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    // Extrema of a 1 s moving average (keeps noise from making false peaks).
    let n = samples.len();
    if n < 10 {
        return None;
    }
    let dt = (samples[n - 1].0 - samples[0].0) / (n - 1) as f64;
    let k = ((0.5 / dt) as usize).max(1);
    let sm: Vec<(f64, f64)> = (k..n - k)
        .map(|i| {
            (
                samples[i].0,
                samples[i - k..=i + k].iter().map(|s| s.1).sum::<f64>() / (2 * k + 1) as f64,
            )
        })
        .collect();
    let mut ext: Vec<(f64, f64, bool)> = Vec::new();
    for i in 1..sm.len() - 1 {
        let (a, b, c) = (sm[i - 1].1, sm[i].1, sm[i + 1].1);
        let is_max = b > a && b >= c;
        let is_min = b < a && b <= c;
        if is_max || is_min {
            if let Some(last) = ext.last() {
                if last.2 == is_max || sm[i].0 - last.0 < 1.0 {
                    continue;
                }
            }
            ext.push((sm[i].0, b, is_max));
        }
    }
    if ext.len() < 4 {
        return None;
    }
    let pp: Vec<f64> = ext.windows(2).map(|w| (w[1].1 - w[0].1).abs()).collect();
    let maxima: Vec<f64> = ext.iter().filter(|e| e.2).map(|e| e.0).collect();
    let period = if maxima.len() >= 2 {
        (maxima[maxima.len() - 1] - maxima[0]) / (maxima.len() - 1) as f64
    } else {
        2.0 * (ext[ext.len() - 1].0 - ext[0].0) / (ext.len() - 1) as f64
    };
    // One period = two half-swings.
    let ratio = (pp[pp.len() - 1] / pp[0]).powf(2.0 / (pp.len() - 1) as f64);
    let delta = -ratio.ln();
    let zeta = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
    Some((period, zeta, ratio))
}

/// Time (s after `from_s`) and overshoot (% of the peak) of a regulated deviation `x`
/// (reference 0): the overshoot is the largest excursion of the other sign after the peak.
fn regulation(
    x: &[(f64, f64)],
    from_s: f64,
    to_s: f64,
    release_s: f64,
    band: f64,
) -> (f64, f64, f64) {
    let win: Vec<(f64, f64)> = x.iter().copied().filter(|s| s.0 >= from_s && s.0 <= to_s).collect();
    let (tp, pk) =
        win.iter()
            .fold((from_s, 0.0f64), |m, s| if s.1.abs() > m.1.abs() { (s.0, s.1) } else { m });
    let over = win.iter().filter(|s| s.0 > tp).map(|s| -s.1 * pk.signum()).fold(0.0f64, f64::max);
    let t_reg = crate::metrics::recovery_time(&win, release_s, to_s, band);
    (pk.abs(), t_reg, 100.0 * over / pk.abs().max(1e-9))
}

// ---------------------------------------------------------------- scenarios

/// When cruise-open-loop's MANUAL starts and its nose-up pulse comes, s.
const OPEN_LOOP_MANUAL_S: f64 = SETTLED_S + 14.0;
const OPEN_LOOP_PULSE_S: f64 = OPEN_LOOP_MANUAL_S + 1.0;

/// cruise-open-loop (fig. 4.6): every controller off: MANUAL with the sticks fixed at the
/// plant's level trim at 20 m/s, after FBWA at the trim throttle has settled the air start;
/// a 2 N m nose-up pulse for 0.5 s excites the pitch modes; period and damping of the pitch
/// oscillation over the 59 s after it.
pub fn cruise_open_loop(seed: u64) -> Report {
    let mut r = Report::new("cruise-open-loop");
    let cfg = cruise_config(seed, 200.0, 0.0, vec![pulse(OPEN_LOOP_PULSE_S, 0.5, [0.0, 2.0, 0.0])]);
    let Some((mut f, mut est, trim)) = start_cruise(&mut r, cfg, 200.0, Some(0.005)) else {
        return r;
    };
    r.require("FBWA", f.mode(FlightMode::Fbwa));
    f.h.rc = Some(centred(&trim));
    let settle = OPEN_LOOP_MANUAL_S - f.h.time_s();
    f.fly(settle, |f| est.sample(&f.h));
    r.require("MANUAL", f.mode(FlightMode::Manual));
    f.h.rc = Some(trim);
    let measure_from = OPEN_LOOP_PULSE_S + 1.0;
    let end = measure_from + 59.0;
    let mut pitch = Vec::new();
    let mut roll_max: f64 = 0.0;
    f.fly(end - f.h.time_s(), |f| {
        est.sample(&f.h);
        let t = f.h.truth();
        if f.h.time_s() >= measure_from {
            pitch.push((f.h.time_s(), deg(t.euler_rad[1])));
            roll_max = roll_max.max(deg(t.euler_rad[0]).abs());
        }
    });
    match oscillation(&pitch) {
        Some((period, zeta, ratio)) => {
            r.set("pitch_period_s", period);
            r.set("damping_ratio", zeta);
            r.at_most("amplitude_ratio_per_period", ratio, 0.999);
        }
        None => r.require("a pitch oscillation to measure", false),
    }
    let last = pitch.last().map_or(0.0, |s| s.1);
    r.set(
        "peak_pitch_dev_deg",
        crate::metrics::peak(
            &pitch.iter().map(|&(t, p)| (t, p - last)).collect::<Vec<_>>(),
            0.0,
            end,
        ),
    );
    r.set("max_roll_deg", roll_max);
    r.set("final_airspeed_m_s", f.h.truth().airspeed_m_s);
    // The core's true airspeed against the plant's (issue 10: it read 7 % high as EAS).
    let tas = f.h.estimate().tas_m_s as f64;
    r.set("estimated_tas_m_s", tas);
    r.set("estimated_eas_m_s", f.h.estimate().airspeed_m_s as f64);
    r.at_most("tas_error_pct", 100.0 * (tas / f.h.truth().airspeed_m_s - 1.0).abs(), 2.0);
    r.require("still flying (above 100 m)", f.alt_m() > 100.0);
    r.require("still MANUAL", f.h.core.vehicle().mode() == FlightMode::Manual);
    finish_estimator(&mut r, &est);
    r
}

/// cruise-attitude's roll and pitch pulses, s.
const ROLL_PULSE_S: f64 = SETTLED_S;
const PITCH_PULSE_S: f64 = SETTLED_S + 10.0;

/// cruise-attitude (fig. 4.7): level cruise in FBWA (the attitude loops: sticks centred, so
/// wings level at PTCH_TRIM_DEG, the throttle stick at the trim); 4 N m roll torque for 1 s,
/// 10 s later 2 N m pitch torque for 1 s.
pub fn cruise_attitude(seed: u64) -> Report {
    let mut r = Report::new("cruise-attitude");
    let cfg = cruise_config(
        seed,
        200.0,
        0.0,
        vec![pulse(ROLL_PULSE_S, 1.0, [4.0, 0.0, 0.0]), pulse(PITCH_PULSE_S, 1.0, [0.0, 2.0, 0.0])],
    );
    let Some((mut f, mut est, trim)) = start_cruise(&mut r, cfg, 200.0, None) else {
        return r;
    };
    r.require("FBWA", f.mode(FlightMode::Fbwa));
    f.h.rc = Some(centred(&trim));
    let (mut roll, mut pitch) = (Vec::new(), Vec::new());
    let mut pitch_ref_truth = 0.0;
    let mut n_ref = 0;
    let end = PITCH_PULSE_S + 10.0;
    f.fly(end - f.h.time_s(), |f| {
        let t = f.h.truth();
        let ts = f.h.time_s();
        roll.push((ts, deg(t.euler_rad[0])));
        pitch.push((ts, deg(t.euler_rad[1])));
        if (ROLL_PULSE_S - 3.0..ROLL_PULSE_S).contains(&ts) {
            pitch_ref_truth += deg(t.euler_rad[1]);
            n_ref += 1;
        }
        est.sample(&f.h);
    });
    let pref = pitch_ref_truth / n_ref.max(1) as f64;
    let pitch_dev: Vec<(f64, f64)> = pitch.iter().map(|&(t, v)| (t, v - pref)).collect();
    let (pk_r, t_r, os_r) = regulation(&roll, ROLL_PULSE_S, PITCH_PULSE_S, ROLL_PULSE_S + 1.0, 1.0);
    let (pk_p, t_p, os_p) = regulation(&pitch_dev, PITCH_PULSE_S, end, PITCH_PULSE_S + 1.0, 1.0);
    r.set("peak_roll_deg", pk_r);
    r.at_most("regulate_roll_s", t_r, 3.0);
    r.at_most("overshoot_roll_pct", os_r, 10.0);
    r.set("peak_pitch_deg", pk_p);
    r.at_most("regulate_pitch_s", t_p, 3.0);
    r.at_most("overshoot_pitch_pct", os_p, 10.0);
    r.set("level_pitch_truth_deg", pref);
    r.set("final_airspeed_m_s", f.h.truth().airspeed_m_s);
    r.require("still FBWA", f.h.core.vehicle().mode() == FlightMode::Fbwa);
    finish_estimator(&mut r, &est);
    r
}

/// cruise-bearing (fig. 4.8): GUIDED at 180 m on bearing 60 deg until settled, then the
/// ground station repositions to a point far along 0 deg at 200 m.
pub fn cruise_bearing(seed: u64) -> Report {
    let mut r = Report::new("cruise-bearing");
    let cfg = cruise_config(seed, 180.0, 60.0, vec![]);
    let Some((mut f, mut est, _)) = start_cruise(&mut r, cfg, 180.0, None) else {
        return r;
    };
    guided_leg(&mut r, &mut f, &mut est, 60.0, 180.0);
    let t0 = f.h.time_s();
    r.require("GUIDED on 0 deg at 200 m", guided_bearing(&mut f, 0.0, 200.0));
    let down_t = down_for_alt(&f.h, 200.0);
    let (mut hdg, mut alt) = (Vec::new(), Vec::new());
    let mut min_airspeed = f64::MAX;
    let mut max_roll: f64 = 0.0;
    let mut alt_truth = Vec::new();
    f.fly(30.0, |f| {
        let t = f.h.truth();
        hdg.push((f.h.time_s(), wrap_deg(deg(t.euler_rad[2]))));
        // The controller's altitude error (estimate against target, as NAV_CONTROLLER_OUTPUT
        // reports it); the truth, which also holds the GPS/baro altitude error, beside it.
        alt.push((f.h.time_s(), (down_t - f.h.estimate().pos_ned_m.z) as f64));
        alt_truth.push((f.h.time_s(), f.alt_m() - 200.0));
        min_airspeed = min_airspeed.min(t.airspeed_m_s);
        max_roll = max_roll.max(deg(t.euler_rad[0]).abs());
        est.sample(&f.h);
    });
    let end = t0 + 30.0;
    r.at_most("heading_5deg_s", crate::metrics::recovery_time(&hdg, t0, end, 5.0), 10.0);
    let over = hdg.iter().map(|s| -s.1).fold(0.0f64, f64::max);
    r.at_most("heading_overshoot_deg", over, 5.0);
    r.at_most("alt_2m_s", crate::metrics::recovery_time(&alt, t0, end, 2.0), 20.0);
    r.set("alt_2m_truth_s", crate::metrics::recovery_time(&alt_truth, t0, end, 2.0));
    r.set("final_alt_err_truth_m", alt_truth.last().map_or(f64::NAN, |s| s.1));
    let alt_over = alt.iter().map(|s| s.1).fold(0.0f64, f64::max);
    r.set("alt_overshoot_m", alt_over);
    r.set("max_roll_deg", max_roll);
    r.set("min_airspeed_m_s", min_airspeed);
    r.require("no stall", min_airspeed > STALL_M_S);
    finish_estimator(&mut r, &est);
    r
}

/// transition-forward (fig. 5.4): QHOVER at 200 m (8 s), then DO_VTOL_TRANSITION to FW in
/// GUIDED towards a point far ahead at the same height; duration to "Transition done",
/// altitude band, airspeed margin over the stall once the hover controller is off.
pub fn transition_forward(seed: u64) -> Report {
    let mut r = Report::new("transition-forward");
    let cfg = SimConfig {
        seed,
        initial: InitialState::Air { altitude_m: 200.0, heading_deg: 0.0, airspeed_m_s: 0.0 },
        ..SimConfig::default()
    };
    let origin = cfg.origin;
    let mut f = Flight::with_harness(Harness::new(cfg));
    f.gcs = Some(GcsLink::new());
    let mut est = EstimatorError::new(origin);
    if let Err(e) = crate::scenarios::air_start(&mut f.h, FlightMode::QHover, &mut est) {
        r.require(&format!("start: {e}"), false);
        return r;
    }
    f.fly(8.0, |f| est.sample(&f.h));
    r.require(
        "estimator converged",
        f.h.estimate().health.has(Health::ATTITUDE | Health::HORIZ_POS | Health::VERT_POS),
    );
    let alt0 = f.alt_m();
    let e = *f.h.estimate();
    let t0 = f.h.time_s();
    let now = f.h.now();
    r.require("transition accepted", f.h.core.vehicle_mut().request_transition(now, true).is_ok());
    let ahead = Goto {
        alt_m: e.alt_msl_m,
        ..point_along(&f, deg(e.euler_rad.z as f64), BEARING_POINT_M, 0.0)
    };
    r.require("reposition ahead", f.h.core.vehicle_mut().request_goto(now, &ahead).is_ok());
    let mut alt_dev: f64 = 0.0;
    let mut margin = f64::MAX;
    let mut max_pitch: f64 = 0.0;
    let mut done_at: Option<f64> = None;
    let mut t_end = t0 + 25.0;
    // Issue 10's forward-transition figures: height lost below the start, and the longest run
    // with the elevator at a travel limit (within 0.05 deg).
    let elevator = f.h.sim.airframe().servos.elevator.clone();
    let (mut alt_min, mut sat_run_s, mut sat_max_s) = (alt0, 0.0f64, 0.0f64);
    while f.h.time_s() < t_end {
        f.fly(0.01, |_| {});
        est.sample(&f.h);
        let t = f.h.truth();
        alt_dev = alt_dev.max((-t.position_ned_m[2] - alt0).abs());
        alt_min = alt_min.min(-t.position_ned_m[2]);
        let elev_deg = deg(t.surfaces_rad[1]);
        let at_limit =
            elev_deg <= elevator.deg_at_min + 0.05 || elev_deg >= elevator.deg_at_max - 0.05;
        sat_run_s = if at_limit { sat_run_s + 0.01 } else { 0.0 };
        sat_max_s = sat_max_s.max(sat_run_s);
        max_pitch = max_pitch.max(deg(t.euler_rad[1]).abs());
        if flown_hover_weight(&f.h) == 0.0 {
            margin = margin.min(t.airspeed_m_s - STALL_M_S);
        }
        if done_at.is_none() && f.h.core.vehicle().vtol_state() == VtolState::Fw {
            done_at = Some(f.h.time_s());
            t_end = f.h.time_s() + 5.0;
        }
    }
    let reached_at = f
        .gcs
        .as_ref()
        .and_then(|g| g.texts.iter().find(|t| t.1 == "Transition airspeed reached"))
        .map(|t| t.0);
    r.require("transition done", done_at.is_some());
    r.set("airspeed_reached_s", reached_at.map_or(f64::NAN, |t| t - t0));
    r.at_most("duration_s", done_at.map_or(f64::INFINITY, |t| t - t0), 12.0);
    r.at_most("alt_change_m", alt_dev, 3.0);
    r.set("alt_loss_m", alt0 - alt_min);
    r.set("elevator_saturated_max_s", sat_max_s);
    r.set("min_airspeed_margin_m_s", margin);
    r.require("no stall after hover off", margin > 0.0 && margin < f64::MAX);
    r.set("max_pitch_deg", max_pitch);
    r.require("in FW", f.h.core.vehicle().vtol_state() == VtolState::Fw);
    finish_estimator(&mut r, &est);
    r
}

/// transition-back (fig. 5.5): level cruise at 20 m/s in GUIDED (bearing 0 deg, 200 m), then
/// DO_VTOL_TRANSITION to MC: the hover controller brakes to a stop where it is; time to
/// < 1 m/s ground speed, altitude band, peak attitude.
pub fn transition_back(seed: u64) -> Report {
    let mut r = Report::new("transition-back");
    let cfg = cruise_config(seed, 200.0, 0.0, vec![]);
    let Some((mut f, mut est, _)) = start_cruise(&mut r, cfg, 200.0, None) else {
        return r;
    };
    guided_leg(&mut r, &mut f, &mut est, 0.0, 200.0);
    let alt0 = f.alt_m();
    let t0 = f.h.time_s();
    let now = f.h.now();
    r.require(
        "back transition accepted",
        f.h.core.vehicle_mut().request_transition(now, false).is_ok(),
    );
    let mut alt_dev: f64 = 0.0;
    let (mut peak_roll, mut peak_pitch): (f64, f64) = (0.0, 0.0);
    let mut slow_at: Option<f64> = None;
    let mut speed = Vec::new();
    f.fly(25.0, |f| {
        let t = f.h.truth();
        let gs = t.velocity_ned_m_s[0].hypot(t.velocity_ned_m_s[1]);
        speed.push((f.h.time_s(), gs));
        if slow_at.is_none() && gs < 1.0 {
            slow_at = Some(f.h.time_s());
        }
        alt_dev = alt_dev.max((f.alt_m() - alt0).abs());
        peak_roll = peak_roll.max(deg(t.euler_rad[0]).abs());
        peak_pitch = peak_pitch.max(deg(t.euler_rad[1]).abs());
        est.sample(&f.h);
    });
    r.at_most("time_to_1m_s_s", slow_at.map_or(f64::INFINITY, |t| t - t0), 15.0);
    r.at_most("alt_change_m", alt_dev, 5.0);
    r.set("peak_roll_deg", peak_roll);
    r.set("peak_pitch_deg", peak_pitch);
    r.set("final_speed_m_s", speed.last().map_or(f64::NAN, |s| s.1));
    r.require(
        "stays controlled (roll < 30 deg, pitch < 45 deg)",
        peak_roll < 30.0 && peak_pitch < 45.0,
    );
    r.require("back in MC", f.h.core.vehicle().vtol_state() == VtolState::Mc);
    finish_estimator(&mut r, &est);
    r
}
