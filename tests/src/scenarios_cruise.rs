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
use pacflyer_plant::{Disturbance, InitialState, SensorFault, SensorFaultKind, SimConfig, Wind};
use pacflyer_testkit::harness::{rc_input, GcsLink, Harness};

scenario_table! {
    |seed|
    "cruise-open-loop" => cruise_open_loop(seed),
    "cruise-attitude" => cruise_attitude(seed),
    "cruise-bearing" => cruise_bearing(seed),
    "cruise-assist" => cruise_assist(seed),
    "cruise-loiter" => cruise_loiter(seed),
    "cruise-fbwb" => cruise_fbwb(seed),
    "cruise-course" => cruise_course(seed),
    "cruise-circle" => cruise_circle(seed),
    "cruise-airspeed-loss" => cruise_airspeed_loss(seed),
    "cruise-compass-loss" => cruise_compass_loss(seed),
    "transition-forward" => transition_forward(seed),
    "transition-back" => transition_back(seed),
    "cruise-wind-limit" => cruise_wind(seed, WIND_BEYOND_M_S),
    "cruise-wind-quiet" => cruise_wind(seed, WIND_QUIET_M_S),
}

/// Plant time at which the attitude scenarios' measurement starts: the air start (6 s) and
/// the attitude loops' settling after it (20 s: the pitch trim after the tilt swing).
const SETTLED_S: f64 = 26.0;
/// Seconds the navigation scenarios fly their first leg after the air start before their
/// manoeuvre (the thesis's 6 s hold).
const HOLD_S: f64 = 6.0;
/// Distance of the DO_REPOSITION point that stands in for a bearing: far enough that the
/// loiter circle round it (WP_LOITER_RAD) bends the course by well under a degree, m.
const BEARING_POINT_M: f64 = 200_000.0;

/// The trace mark (`Harness::mark`) where a thesis figure's time axis starts: the moment the
/// thesis's simulation begins (the controllers off, the reposition, the transition command).
pub const THESIS_T0: &str = "thesis-t0";
/// The time span of the thesis's transition figures 5.4 and 5.5 (s): the transitions fly at
/// least that long after their command.
const THESIS_SPAN_S: f64 = 30.0;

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
pub(crate) fn start_cruise(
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
pub(crate) fn centred(trim: &RcInput) -> RcInput {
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

/// [`start_cruise`] as most cruise scenarios start: the air start at 200 m heading north
/// with no disturbances.
pub(crate) fn start_cruise_north_200(
    r: &mut Report,
    seed: u64,
) -> Option<(Flight, EstimatorError, RcInput)> {
    start_cruise(r, cruise_config(seed, 200.0, 0.0, vec![]), 200.0, None)
}

pub(crate) fn cruise_config(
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

pub(crate) fn pulse(start_s: f64, duration_s: f64, torque: [f64; 3]) -> Disturbance {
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
    f.h.mark(THESIS_T0);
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

/// How far from level the wings may be held in straight flight, deg: three sigma of the tilt
/// that the plant's accelerometer bias (0.05 m/s^2, 1 sigma) gives the attitude estimate.
const LEVEL_ERROR_MAX_DEG: f64 = 0.9;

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
    let (mut pitch_ref_truth, mut roll_ref_truth) = (0.0, 0.0);
    let mut n_ref = 0;
    let end = PITCH_PULSE_S + 10.0;
    f.fly(end - f.h.time_s(), |f| {
        let t = f.h.truth();
        let ts = f.h.time_s();
        roll.push((ts, deg(t.euler_rad[0])));
        pitch.push((ts, deg(t.euler_rad[1])));
        if (ROLL_PULSE_S - 3.0..ROLL_PULSE_S).contains(&ts) {
            pitch_ref_truth += deg(t.euler_rad[1]);
            roll_ref_truth += deg(t.euler_rad[0]);
            n_ref += 1;
        }
        est.sample(&f.h);
    });
    // Both axes are judged about the attitude held before the pulses, as the thesis's figure
    // shows the controller regulating back to its trim. The roll held is not exactly level:
    // the attitude estimate levels the wings to the accelerometer, whose bias (the plant's
    // 0.05 m/s^2, 1 sigma) tilts it by about 0.3 deg, which no attitude filter sees in
    // straight flight without another roll reference; that error is bounded on its own.
    let pref = pitch_ref_truth / n_ref.max(1) as f64;
    let rref = roll_ref_truth / n_ref.max(1) as f64;
    let pitch_dev: Vec<(f64, f64)> = pitch.iter().map(|&(t, v)| (t, v - pref)).collect();
    let roll_dev: Vec<(f64, f64)> = roll.iter().map(|&(t, v)| (t, v - rref)).collect();
    let (pk_r, t_r, os_r) =
        regulation(&roll_dev, ROLL_PULSE_S, PITCH_PULSE_S, ROLL_PULSE_S + 1.0, 1.0);
    let (pk_p, t_p, os_p) = regulation(&pitch_dev, PITCH_PULSE_S, end, PITCH_PULSE_S + 1.0, 1.0);
    r.set("peak_roll_deg", pk_r);
    r.at_most("regulate_roll_s", t_r, 3.0);
    r.at_most("overshoot_roll_pct", os_r, 10.0);
    // 3 sigma of the accelerometer bias's tilt (0.05 m/s^2 x 3 / 9.81 = 0.9 deg).
    r.at_most("level_roll_truth_abs_deg", rref.abs(), LEVEL_ERROR_MAX_DEG);
    // The overshoot about exact level, which includes the estimate's trim error.
    let (_, _, os_level) = regulation(&roll, ROLL_PULSE_S, PITCH_PULSE_S, ROLL_PULSE_S + 1.0, 1.0);
    r.set("overshoot_roll_about_level_pct", os_level);
    r.set("level_roll_truth_deg", rref);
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
    f.h.mark(THESIS_T0);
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

/// cruise-airspeed-loss's script (plant time): the pitot blocks at `PITOT_BLOCKED_AT_S`
/// (about 28 s into the GUIDED leg: the wind is learnt), the aircraft turns from north to
/// east `PITOT_TURN_AFTER_S` later, and the pitot clears after `PITOT_BLOCKED_S`.
const PITOT_BLOCKED_AT_S: f64 = 40.0;
const PITOT_TURN_AFTER_S: f64 = 20.0;
const PITOT_BLOCKED_S: f64 = 60.0;
/// Its wind: 5 m/s from the west, across the first leg and along the second, m/s.
const PITOT_WIND_EAST_M_S: f64 = 5.0;
/// Its bounds. Detection: the consistency check's 4.4 s (autopilot/src/estimation/airspeed_check.rs,
/// ArduPilot's probability filter) and the 1 Hz text; recovery: its 29 s and the text.
/// Synthetic airspeed error against the truth's true airspeed while the pitot is out
/// (assumed: the wind estimate's heading error and the turn's sideslip, about 1 m/s).
/// Height: the seconds before detection fly on a pitot reading zero (the speed loop pitches
/// down for speed, Q-assist may tilt the rotors up), assumed 10 m as a survey's margin.
const PITOT_DETECT_S: f64 = 6.0;
const PITOT_RECOVER_S: f64 = 35.0;
const PITOT_SYNTHETIC_RMS_M_S: f64 = 1.0;
const PITOT_SYNTHETIC_MAX_M_S: f64 = 2.5;
const PITOT_HEIGHT_M: f64 = 10.0;

/// The sensor-fault scenarios' flight: GUIDED north at 200 m in the cross wind, a ground station
/// listening, flown to the plant time at which `kind` starts (`PITOT_BLOCKED_AT_S`, for
/// `PITOT_BLOCKED_S`).
fn cruise_to_sensor_fault(
    r: &mut Report,
    seed: u64,
    kind: SensorFaultKind,
) -> Option<(Flight, EstimatorError)> {
    let mut cfg = cruise_config(seed, 200.0, 0.0, vec![]);
    cfg.wind = Wind { steady_ned_m_s: [0.0, PITOT_WIND_EAST_M_S, 0.0] };
    cfg.sensor_faults =
        vec![SensorFault { start_s: PITOT_BLOCKED_AT_S, duration_s: PITOT_BLOCKED_S, kind }];
    let (mut f, mut est, _) = start_cruise(r, cfg, 200.0, None)?;
    f.gcs = Some(GcsLink::new());
    guided_leg(r, &mut f, &mut est, 0.0, 200.0);
    f.fly(PITOT_BLOCKED_AT_S - f.h.time_s(), |f| est.sample(&f.h));
    Some((f, est))
}

/// cruise-compass-loss's bounds: the heading estimate's error against the truth while the
/// compass is silent, through the turn (assumed: sideslip in the turn and the wind's error
/// give a few degrees; the hover's position loop after a back transition needs about 10), and
/// the course error once settled on the new bearing, deg; the text within the 0.5 s health
/// timeout and the 1 Hz report.
const COMPASS_HEADING_ERR_DEG: f64 = 5.0;
const COMPASS_COURSE_ERR_DEG: f64 = 5.0;
const COMPASS_REPORT_S: f64 = 2.0;

/// cruise-compass-loss: the same flight as cruise-airspeed-loss with the compass silent for
/// the 60 s instead: the heading comes from the GPS course less the learnt wind, the turn is
/// flown on it, and the compass is taken back when it answers again.
pub fn cruise_compass_loss(seed: u64) -> Report {
    let mut r = Report::new("cruise-compass-loss");
    let Some((mut f, mut est)) = cruise_to_sensor_fault(&mut r, seed, SensorFaultKind::MagSilent)
    else {
        return r;
    };
    let alt0 = f.alt_m();
    let blocked_end = PITOT_BLOCKED_AT_S + PITOT_BLOCKED_S;
    let (mut heading_err, mut height_dev, mut min_airspeed) = (0.0f64, 0.0f64, f64::INFINITY);
    let mut course_err = 0.0f64;
    let mut unhealthy_seen = false;
    let settle_at = PITOT_BLOCKED_AT_S + PITOT_TURN_AFTER_S + COURSE_SETTLE_S;
    let mut each = |f: &Flight| {
        let t = f.h.truth();
        let e = wrap_deg(deg(f.h.estimate().euler_rad.z as f64 - t.euler_rad[2]));
        heading_err = heading_err.max(e.abs());
        unhealthy_seen |= !f.h.estimate().health.has(Health::MAG);
        height_dev = height_dev.max((f.alt_m() - alt0).abs());
        min_airspeed = min_airspeed.min(t.airspeed_m_s);
        if f.h.time_s() >= settle_at {
            let course = deg(t.velocity_ned_m_s[1].atan2(t.velocity_ned_m_s[0]));
            course_err = course_err.max(wrap_deg(course - 90.0).abs());
        }
        est.sample(&f.h);
    };
    f.fly(PITOT_TURN_AFTER_S, &mut each);
    r.require("turned east", guided_bearing(&mut f, 90.0, 200.0));
    f.fly(blocked_end - f.h.time_s(), &mut each);
    f.fly(10.0, |f| est.sample(&f.h));
    let said = |what: &str, after: f64| f.said_after(what, after);
    r.at_most("reported_after_s", said("Compass unhealthy", PITOT_BLOCKED_AT_S), COMPASS_REPORT_S);
    r.require("SYS_STATUS compass unhealthy while out", unhealthy_seen);
    r.at_most("back_after_s", said("Compass healthy again", blocked_end), COMPASS_REPORT_S);
    r.at_most("heading_err_max_deg", heading_err, COMPASS_HEADING_ERR_DEG);
    r.at_most("course_err_max_deg", course_err, COMPASS_COURSE_ERR_DEG);
    r.at_most("height_dev_m", height_dev, PITOT_HEIGHT_M);
    r.set("min_airspeed_m_s", min_airspeed);
    r.require("no stall", min_airspeed > STALL_M_S);
    r.require("still GUIDED", f.h.core.vehicle().mode() == FlightMode::Guided);
    finish_estimator(&mut r, &est);
    r
}

/// cruise-airspeed-loss: GUIDED north at 200 m in a 5 m/s cross wind; the pitot's ram port
/// blocks (the plant's fault script: it reads its zero), the core notices the pitot disagree
/// with the ground velocity and the learnt wind, says so, clears the SYS_STATUS airspeed
/// health and flies on the synthetic airspeed, through a 90 deg turn; when the pitot clears
/// it is taken back. Judged on the truth.
pub fn cruise_airspeed_loss(seed: u64) -> Report {
    let mut r = Report::new("cruise-airspeed-loss");
    let Some((mut f, mut est)) =
        cruise_to_sensor_fault(&mut r, seed, SensorFaultKind::PitotBlocked)
    else {
        return r;
    };
    let [wn, we] = f.h.estimate().wind_ne_m_s;
    r.set("wind_err_m_s", (wn as f64).hypot(we as f64 - PITOT_WIND_EAST_M_S));
    let alt0 = f.alt_m();
    let (mut min_airspeed, mut height_dev) = (f64::INFINITY, 0.0f64);
    let mut synth_err = Vec::new();
    let mut unhealthy_seen = false;
    let blocked_end = PITOT_BLOCKED_AT_S + PITOT_BLOCKED_S;
    let mut each = |f: &Flight| {
        let t = f.h.truth();
        min_airspeed = min_airspeed.min(t.airspeed_m_s);
        height_dev = height_dev.max((f.alt_m() - alt0).abs());
        let e = f.h.estimate();
        if e.health.has(Health::AIRSPEED_SYNTHETIC) {
            synth_err.push(e.tas_m_s as f64 - t.airspeed_m_s);
            unhealthy_seen |= !e.health.has(Health::AIRSPEED);
        }
        est.sample(&f.h);
    };
    f.fly(PITOT_TURN_AFTER_S, &mut each);
    r.require("turned east", guided_bearing(&mut f, 90.0, 200.0));
    f.fly(blocked_end - f.h.time_s(), &mut each);
    f.fly(PITOT_RECOVER_S + 5.0, |f| {
        min_airspeed = min_airspeed.min(f.h.truth().airspeed_m_s);
        est.sample(&f.h);
    });
    let said = |what: &str, after: f64| f.said_after(what, after);
    r.at_most(
        "detected_after_s",
        said("Airspeed sensor failed: using synthetic", PITOT_BLOCKED_AT_S),
        PITOT_DETECT_S,
    );
    r.require("SYS_STATUS airspeed unhealthy while out", unhealthy_seen);
    r.at_most("recovered_after_s", said("Airspeed sensor recovered", blocked_end), PITOT_RECOVER_S);
    let rms = (synth_err.iter().map(|x| x * x).sum::<f64>() / synth_err.len().max(1) as f64).sqrt();
    let max = synth_err.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    r.at_most("synthetic_err_rms_m_s", rms, PITOT_SYNTHETIC_RMS_M_S);
    r.at_most("synthetic_err_max_m_s", max, PITOT_SYNTHETIC_MAX_M_S);
    r.at_most("height_dev_m", height_dev, PITOT_HEIGHT_M);
    r.set("min_airspeed_m_s", min_airspeed);
    r.require("no stall", min_airspeed > STALL_M_S);
    let e = f.h.estimate();
    r.require(
        "pitot in use again",
        e.health.has(Health::AIRSPEED) && !e.health.has(Health::AIRSPEED_SYNTHETIC),
    );
    r.require("still GUIDED", f.h.core.vehicle().mode() == FlightMode::Guided);
    finish_estimator(&mut r, &est);
    r
}

/// Seconds LOITER gets to fly out from its centre onto the circle before the measurement
/// (about a quarter turn to leave the centre and half a turn to settle at 18 m/s).
const LOITER_JOIN_S: f64 = 30.0;
/// Seconds of LOITER measured on the circle (about three turns of 60 m at 18 m/s).
const LOITER_MEASURE_S: f64 = 60.0;

/// cruise-loiter: GUIDED at 200 m on bearing 0 deg, then LOITER (ArduPlane's mode 12): the
/// aircraft circles the point where the mode was entered at WP_LOITER_RAD, at the height it
/// had. Judged on the truth about the truth's entry point: the radius error on the circle
/// (after [`LOITER_JOIN_S`]), the height against the entry height, the turns flown.
pub fn cruise_loiter(seed: u64) -> Report {
    let mut r = Report::new("cruise-loiter");
    let Some((mut f, mut est, _)) = start_cruise_north_200(&mut r, seed) else {
        return r;
    };
    guided_leg(&mut r, &mut f, &mut est, 0.0, 200.0);
    let entry = f.h.truth().position_ned_m;
    let alt0 = f.alt_m();
    r.require("LOITER accepted", f.mode(FlightMode::Loiter));
    let radius = f.h.core.params().get(P::WP_LOITER_RAD) as f64;
    let t0 = f.h.time_s();
    let (mut rad_err, mut alt_err) = (Vec::new(), Vec::new());
    let mut min_airspeed = f64::MAX;
    let (mut swept, mut last_theta): (f64, Option<f64>) = (0.0, None);
    f.fly(LOITER_JOIN_S + LOITER_MEASURE_S, |f| {
        let t = f.h.truth();
        let (n, e) = (t.position_ned_m[0] - entry[0], t.position_ned_m[1] - entry[1]);
        min_airspeed = min_airspeed.min(t.airspeed_m_s);
        alt_err.push(f.alt_m() - alt0);
        est.sample(&f.h);
        if f.h.time_s() < t0 + LOITER_JOIN_S {
            return;
        }
        rad_err.push(n.hypot(e) - radius);
        let theta = e.atan2(n);
        if let Some(last) = last_theta {
            swept += wrap_deg(deg(theta - last));
        }
        last_theta = Some(theta);
    });
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    r.require("still LOITER", f.h.core.vehicle().mode() == FlightMode::Loiter);
    r.at_most("radius_err_rms_m", rms(&rad_err), LOITER_RADIUS_RMS_M);
    r.at_most("radius_err_max_m", max_abs(&rad_err), LOITER_RADIUS_MAX_M);
    r.set("radius_err_mean_m", rad_err.iter().sum::<f64>() / rad_err.len().max(1) as f64);
    r.at_most("alt_err_max_m", max_abs(&alt_err), LOITER_ALT_MAX_M);
    r.set("alt_err_rms_m", rms(&alt_err));
    // Clockwise (WP_LOITER_RAD positive, as ArduPlane) and at least two full turns.
    r.at_least("turns_clockwise", swept / 360.0, 2.0);
    r.set("min_airspeed_m_s", min_airspeed);
    r.require("no stall", min_airspeed > STALL_M_S);
    finish_estimator(&mut r, &est);
    r
}

/// cruise-loiter's bounds: RMS and largest radius error on the circle, and the largest height
/// error against the entry height, m (see docs/scenarios.md).
const LOITER_RADIUS_RMS_M: f64 = 5.0;
const LOITER_RADIUS_MAX_M: f64 = 10.0;
const LOITER_ALT_MAX_M: f64 = 3.0;

/// cruise-fbwb: FBWB (ArduPlane's mode 6) from cruise at 200 m, roll stick centred, throttle stick
/// at its middle: sticks centred for 10 s (the entry) and 15 s more (height held), the pitch stick
/// full back for 25 s (FBWB_CLIMB_RATE up), full forward for 25 s (down), centred for 25 s (the
/// height where it was released held). Judged on the truth: the climb rate over the last 15 s of
/// each stick phase, the height against the height at each release.
pub fn cruise_fbwb(seed: u64) -> Report {
    let mut r = Report::new("cruise-fbwb");
    let Some((mut f, mut est, _)) = start_cruise_north_200(&mut r, seed) else {
        return r;
    };
    f.fly(4.0, |f| est.sample(&f.h));
    let stick = |pitch_us: u16| rc_input(1500, pitch_us, 1500, 1500);
    f.h.rc = Some(stick(1500));
    f.fly(0.1, |_| {});
    r.require("FBWB accepted", f.mode(FlightMode::Fbwb));
    let rate = f.h.core.params().get(P::FBWB_CLIMB_RATE) as f64;
    let v_mid = {
        let p = f.h.core.params();
        0.5 * (p.get(P::AIRSPEED_MIN) + p.get(P::AIRSPEED_MAX)) as f64
    };
    let mut min_airspeed = f64::MAX;
    // One phase: `secs` with the pitch stick at `pitch_us`; the mean climb rate (truth) over
    // its last 15 s, the largest height change from its start after `settle_s`, and the mean
    // airspeed (truth, EAS at this height is within 3 % of it) over the last 15 s.
    let mut phase = |f: &mut Flight, pitch_us: u16, secs: f64, settle_s: f64| {
        f.h.rc = Some(stick(pitch_us));
        let (t0, alt0) = (f.h.time_s(), f.alt_m());
        let (mut climbs, mut speeds, mut dev) = (Vec::new(), Vec::new(), 0.0f64);
        f.fly(secs, |f| {
            let t = f.h.truth();
            min_airspeed = min_airspeed.min(t.airspeed_m_s);
            est.sample(&f.h);
            let el = f.h.time_s() - t0;
            if el >= secs - 15.0 {
                climbs.push(-t.velocity_ned_m_s[2]);
                speeds.push(t.airspeed_m_s);
            }
            if el >= settle_s {
                dev = dev.max((f.alt_m() - alt0).abs());
            }
        });
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        (mean(&climbs), dev, mean(&speeds))
    };
    // The entry: from MANUAL's 20 m/s to the stick's 18.25 m/s; the navigator has no energy
    // control, so the speed lost goes into height first (about 3.4 m). Reported, then held.
    let (_, entry_dev, _) = phase(&mut f, 1500, 10.0, 0.0);
    r.set("entry_alt_change_m", entry_dev);
    let (_, hold0, v_hold) = phase(&mut f, 1500, 15.0, 0.0);
    r.at_most("centred_alt_dev_m", hold0, FBWB_HOLD_M);
    r.set("centred_airspeed_m_s", v_hold);
    r.at_most("airspeed_err_m_s", (v_hold - v_mid).abs(), FBWB_AIRSPEED_M_S);
    let (up, _, _) = phase(&mut f, 2000, 25.0, f64::INFINITY);
    r.at_most("climb_rate_err_m_s", (up - rate).abs(), FBWB_RATE_M_S);
    r.set("climb_rate_m_s", up);
    let (down, _, _) = phase(&mut f, 1000, 25.0, f64::INFINITY);
    r.at_most("sink_rate_err_m_s", (down + rate).abs(), FBWB_RATE_M_S);
    r.set("sink_rate_m_s", down);
    // After the release: the overshoot of the 2 m/s descent settles, then the height holds.
    r.set("release_alt_m", f.alt_m());
    let (_, hold, _) = phase(&mut f, 1500, 25.0, 10.0);
    r.at_most("released_alt_dev_after_10s_m", hold, FBWB_HOLD_M);
    r.set("min_airspeed_m_s", min_airspeed);
    r.require("no stall", min_airspeed > STALL_M_S);
    r.require("still FBWB", f.h.core.vehicle().mode() == FlightMode::Fbwb);
    finish_estimator(&mut r, &est);
    r
}

/// cruise-course: CRUISE (ArduPlane's mode 7) from cruise at 200 m, sticks centred, throttle
/// at its middle: 20 s on the entry course, then the roll stick at 1750 us for 6 s (a turn
/// right) and released: the ground course at the release is held. Judged on the truth's
/// course (from its ground velocity) against the course when the stick was released, from
/// [`COURSE_SETTLE_S`] after it; the height against the entry height.
pub fn cruise_course(seed: u64) -> Report {
    let mut r = Report::new("cruise-course");
    let Some((mut f, mut est, _)) = start_cruise_north_200(&mut r, seed) else {
        return r;
    };
    f.fly(4.0, |f| est.sample(&f.h));
    f.h.rc = Some(rc_input(1500, 1500, 1500, 1500));
    f.fly(0.1, |_| {});
    r.require("CRUISE accepted", f.mode(FlightMode::Cruise));
    let course = |f: &Flight| {
        let v = f.h.truth().velocity_ned_m_s;
        deg(v[1].atan2(v[0]))
    };
    let alt0 = f.alt_m();
    let c_entry = course(&f);
    let (mut entry_dev, mut alt_dev, mut min_airspeed) = (0.0f64, 0.0f64, f64::MAX);
    f.fly(20.0, |f| {
        entry_dev = entry_dev.max(wrap_deg(course(f) - c_entry).abs());
        alt_dev = alt_dev.max((f.alt_m() - alt0).abs());
        est.sample(&f.h);
    });
    r.at_most("entry_course_dev_deg", entry_dev, COURSE_HOLD_DEG);
    f.h.rc = Some(rc_input(1750, 1500, 1500, 1500));
    f.fly(6.0, |f| est.sample(&f.h));
    f.h.rc = Some(rc_input(1500, 1500, 1500, 1500));
    let c_release = course(&f);
    r.at_least("turn_deg", wrap_deg(c_release - c_entry), 30.0);
    let t0 = f.h.time_s();
    let (mut dev, mut over) = (0.0f64, 0.0f64);
    let mut last = 0.0;
    f.fly(40.0, |f| {
        let t = f.h.truth();
        min_airspeed = min_airspeed.min(t.airspeed_m_s);
        let d = wrap_deg(course(f) - c_release);
        over = over.max(d);
        if f.h.time_s() - t0 >= COURSE_SETTLE_S {
            dev = dev.max(d.abs());
        }
        last = d;
        alt_dev = alt_dev.max((f.alt_m() - alt0).abs());
        est.sample(&f.h);
    });
    r.at_most("course_dev_deg", dev, COURSE_HOLD_DEG);
    r.set("course_overshoot_deg", over);
    r.set("final_course_err_deg", last);
    r.at_most("alt_dev_m", alt_dev, COURSE_ALT_M);
    r.set("min_airspeed_m_s", min_airspeed);
    r.require("no stall", min_airspeed > STALL_M_S);
    r.require("still CRUISE", f.h.core.vehicle().mode() == FlightMode::Cruise);
    finish_estimator(&mut r, &est);
    r
}

/// cruise-circle: CIRCLE (ArduPlane's mode 1) from GUIDED on 0 deg at 200 m: a constant right bank
/// of ROLL_LIMIT_DEG / 3 at the entry height. Judged on the truth from [`CIRCLE_SETTLE_S`] after
/// the entry for [`CIRCLE_MEASURE_S`]: the bank's mean against the target and its largest
/// deviation, the height against the entry height, the turns flown.
pub fn cruise_circle(seed: u64) -> Report {
    let mut r = Report::new("cruise-circle");
    let Some((mut f, mut est, _)) = start_cruise_north_200(&mut r, seed) else {
        return r;
    };
    guided_leg(&mut r, &mut f, &mut est, 0.0, 200.0);
    let alt0 = f.alt_m();
    r.require("CIRCLE accepted", f.mode(FlightMode::Circle));
    let bank = f.h.core.params().get(P::ROLL_LIMIT_DEG) as f64 / 3.0;
    let t0 = f.h.time_s();
    let (mut rolls, mut alt_dev, mut min_airspeed) = (Vec::new(), 0.0f64, f64::MAX);
    let mut est_rolls = Vec::new();
    let (mut swept, mut last_hdg): (f64, Option<f64>) = (0.0, None);
    f.fly(CIRCLE_SETTLE_S + CIRCLE_MEASURE_S, |f| {
        let t = f.h.truth();
        min_airspeed = min_airspeed.min(t.airspeed_m_s);
        alt_dev = alt_dev.max((f.alt_m() - alt0).abs());
        est.sample(&f.h);
        if f.h.time_s() - t0 < CIRCLE_SETTLE_S {
            return;
        }
        rolls.push(deg(t.euler_rad[0]));
        est_rolls.push(deg(f.h.estimate().euler_rad.x as f64));
        let hdg = deg(t.velocity_ned_m_s[1].atan2(t.velocity_ned_m_s[0]));
        if let Some(l) = last_hdg {
            swept += wrap_deg(hdg - l);
        }
        last_hdg = Some(hdg);
    });
    let mean = rolls.iter().sum::<f64>() / rolls.len().max(1) as f64;
    let dev = rolls.iter().fold(0.0f64, |m, x| m.max((x - mean).abs()));
    r.at_most("bank_mean_err_deg", (mean - bank).abs(), CIRCLE_BANK_MEAN_DEG);
    r.set("bank_mean_deg", mean);
    // What the core flew: its own roll estimate (the truth's offset from it is the attitude
    // estimate's error in the steady turn).
    let est_mean = est_rolls.iter().sum::<f64>() / est_rolls.len().max(1) as f64;
    r.at_most("bank_mean_est_err_deg", (est_mean - bank).abs(), CIRCLE_BANK_EST_DEG);
    r.at_most("bank_dev_max_deg", dev, CIRCLE_BANK_DEV_DEG);
    r.at_most("alt_dev_m", alt_dev, CIRCLE_ALT_M);
    r.at_least("turns_clockwise", swept / 360.0, 1.0);
    r.set("min_airspeed_m_s", min_airspeed);
    r.require("no stall", min_airspeed > STALL_M_S);
    r.require("still CIRCLE", f.h.core.vehicle().mode() == FlightMode::Circle);
    finish_estimator(&mut r, &est);
    r
}

/// cruise-circle's bounds: the seconds the bank has to settle after the entry and the seconds
/// measured (a 10 deg turn at 18.5 m/s takes about 67 s); the mean bank (truth, and the
/// core's estimate) against ROLL_LIMIT_DEG / 3 and the largest deviation from that mean, deg;
/// the height, m.
const CIRCLE_SETTLE_S: f64 = 10.0;
const CIRCLE_MEASURE_S: f64 = 80.0;
const CIRCLE_BANK_MEAN_DEG: f64 = 1.5;
const CIRCLE_BANK_EST_DEG: f64 = 0.5;
const CIRCLE_BANK_DEV_DEG: f64 = 2.0;
const CIRCLE_ALT_M: f64 = 3.0;

/// cruise-course's bounds: the largest course error once settled, deg; the seconds after the
/// release it has to settle (the aircraft is still banked at the release); the height, m.
const COURSE_HOLD_DEG: f64 = 3.0;
const COURSE_SETTLE_S: f64 = 10.0;
const COURSE_ALT_M: f64 = 5.0;

/// cruise-fbwb's bounds: the mean climb/sink rate against FBWB_CLIMB_RATE, m/s; the height
/// held with the stick centred, m; the airspeed against the throttle stick's, m/s.
const FBWB_RATE_M_S: f64 = 0.3;
const FBWB_HOLD_M: f64 = 2.0;
const FBWB_AIRSPEED_M_S: f64 = 1.0;

/// The plant wing's stall angle (plant/airframes/pacflyer.toml `alpha_stall_deg`; the CL peak
/// is near 10.7 deg), deg.
pub const WING_STALL_DEG: f64 = 13.0;

/// What one glide towards the stall showed.
struct Glide {
    assist_at_s: Option<f64>,
    min_airspeed_m_s: f64,
    max_alpha_deg: f64,
    alt_loss_m: f64,
    back_in_fw: bool,
}

/// FBWA at the trim, then the throttle cut and the stick held fully back (FBWA's pitch demand at
/// PTCH_LIM_MAX_DEG, 20 deg) for 40 s, with Q-assist on (the defaults) or off (Q_ASSIST_SPEED
/// -1). Full stick rather than part: with the front slipstream over the inboard wing the
/// cruise trims at a lower angle of attack, and a 0.7 pull's unassisted glide peaked at
/// 12.9 deg, just short of the stall it is there to show.
fn glide_towards_stall(r: &mut Report, seed: u64, assist: bool) -> Option<Glide> {
    let (mut f, mut est, _) = start_cruise_north_200(r, seed)?;
    if !f.mode(FlightMode::Fbwa) {
        r.require("FBWA", false);
        return None;
    }
    if !assist {
        f.h.core.params_mut().set(P::Q_ASSIST_SPEED, -1.0).expect("in range");
    }
    f.gcs = Some(GcsLink::new());
    let alt0 = f.alt_m();
    let t0 = f.h.time_s();
    f.h.rc = Some(rc_input(1500, 2000, 1000, 1500));
    let mut g = Glide {
        assist_at_s: None,
        min_airspeed_m_s: f64::INFINITY,
        max_alpha_deg: f64::NEG_INFINITY,
        alt_loss_m: 0.0,
        back_in_fw: false,
    };
    let mut left_fw = false;
    f.fly(40.0, |f| {
        let t = f.h.truth();
        g.min_airspeed_m_s = g.min_airspeed_m_s.min(t.airspeed_m_s);
        g.alt_loss_m = g.alt_loss_m.max(alt0 - f.alt_m());
        // The wing's angle of attack while it flies on it (the rotors tilted less than
        // half-way up: before assistance, and again after it).
        if t.front_tilt_rad > 45f64.to_radians() {
            g.max_alpha_deg = g.max_alpha_deg.max(deg(t.alpha_rad));
        }
        let st = f.h.core.vehicle().vtol_state();
        left_fw |= st != VtolState::Fw;
        g.back_in_fw |= left_fw && st == VtolState::Fw;
        est.sample(&f.h);
    });
    g.assist_at_s = f
        .gcs
        .as_ref()
        .and_then(|gl| gl.texts.iter().find(|t| t.1 == "Assist: airspeed low"))
        .map(|t| t.0 - t0);
    Some(g)
}

/// cruise-assist (ArduPlane Q_ASSIST_SPEED): in FBWA the pilot cuts the throttle and holds the
/// stick fully back, so the airspeed bleeds off. With assistance the rotors tilt up before the wing
/// stalls, hold the height and bring the airspeed back, and the flight returns to FW; the same
/// glide without assistance (Q_ASSIST_SPEED -1) stalls, reported beside it.
pub fn cruise_assist(seed: u64) -> Report {
    let mut r = Report::new("cruise-assist");
    let Some(on) = glide_towards_stall(&mut r, seed, true) else {
        return r;
    };
    let Some(off) = glide_towards_stall(&mut r, seed, false) else {
        return r;
    };
    r.require("assistance started", on.assist_at_s.is_some());
    r.set("assist_at_s", on.assist_at_s.unwrap_or(f64::NAN));
    // True airspeed: the zoom and the glide fly below the 1 g stall speed without stalling
    // (the wing carries less than the weight), so the angle of attack is the stall figure.
    r.set("min_airspeed_m_s", on.min_airspeed_m_s);
    r.at_most("max_wing_alpha_deg", on.max_alpha_deg, WING_STALL_DEG);
    // Assumed target: the 5 m band docs/scenarios.md gives a back transition.
    r.at_most("alt_loss_m", on.alt_loss_m, 5.0);
    r.require("back in FW after the airspeed came back", on.back_in_fw);
    r.set("unassisted_min_airspeed_m_s", off.min_airspeed_m_s);
    r.set("unassisted_max_wing_alpha_deg", off.max_alpha_deg);
    r.set("unassisted_alt_loss_m", off.alt_loss_m);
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
    f.h.mark(THESIS_T0);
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
    let mut t_end = t0 + THESIS_SPAN_S;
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
            // 5 s on the wing, and at least the thesis's 30 s figure (the report draws it).
            t_end = (f.h.time_s() + 5.0).max(t0 + THESIS_SPAN_S);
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
    // Issue 10 item 3's targets: at most 2 m lost, the elevator at a stop for at most 0.5 s.
    r.at_most("alt_loss_m", alt0 - alt_min, 2.0);
    r.at_most("elevator_saturated_max_s", sat_max_s, 0.5);
    r.set("min_airspeed_margin_m_s", margin);
    r.require("no stall after hover off", margin > 0.0 && margin < f64::MAX);
    r.set("max_pitch_deg", max_pitch);
    r.require("in FW", f.h.core.vehicle().vtol_state() == VtolState::Fw);
    finish_estimator(&mut r, &est);
    r
}

/// transition-back (fig. 5.5): level cruise in GUIDED (bearing 0 deg, 200 m) at
/// AIRSPEED_CRUISE (at least 18 m/s true, issue 10), then DO_VTOL_TRANSITION to MC: the
/// hover controller brakes to a stop where it is; time to < 1 m/s ground speed, altitude
/// within 3 m, true pitch within 25 deg and the wing below its stall angle while it carries
/// more than half the weight (the transition envelope of docs/scenarios.md).
pub fn transition_back(seed: u64) -> Report {
    let mut r = Report::new("transition-back");
    let Some((mut f, mut est, _)) = start_cruise_north_200(&mut r, seed) else {
        return r;
    };
    guided_leg(&mut r, &mut f, &mut est, 0.0, 200.0);
    f.fly(BACK_SETTLE_S, |f| est.sample(&f.h));
    let alt0 = f.alt_m();
    let t0 = f.h.time_s();
    let start_tas = f.h.truth().airspeed_m_s;
    f.h.mark(THESIS_T0);
    let now = f.h.now();
    r.require(
        "back transition accepted",
        f.h.core.vehicle_mut().request_transition(now, false).is_ok(),
    );
    let mass = f.h.sim.airframe().mass.mass_kg;
    let mut alt_dev: f64 = 0.0;
    let (mut peak_roll, mut peak_pitch): (f64, f64) = (0.0, 0.0);
    let mut slow_at: Option<f64> = None;
    let mut air_slow_at: Option<f64> = None;
    let mut speed = Vec::new();
    // The stall figure: the wing's angle of attack (incidence 0, so the body's) while the
    // rotors carry less than half the weight; past that the wing's lift is the smaller part and
    // a wing past its CL peak no longer decides the height.
    let mut wing_alpha: f64 = f64::NEG_INFINITY;
    f.fly(THESIS_SPAN_S, |f| {
        let t = f.h.truth();
        let gs = t.velocity_ned_m_s[0].hypot(t.velocity_ned_m_s[1]);
        speed.push((f.h.time_s(), gs));
        if slow_at.is_none() && gs < 1.0 {
            slow_at = Some(f.h.time_s());
        }
        if air_slow_at.is_none() && t.airspeed_m_s < 1.0 {
            air_slow_at = Some(f.h.time_s());
        }
        let share = rotor_lift_share(&t, mass);
        if share < 0.5 {
            wing_alpha = wing_alpha.max(deg(t.alpha_rad));
        }
        alt_dev = alt_dev.max((f.alt_m() - alt0).abs());
        peak_roll = peak_roll.max(deg(t.euler_rad[0]).abs());
        peak_pitch = peak_pitch.max(deg(t.euler_rad[1]).abs());
        est.sample(&f.h);
    });
    // The thesis's figure 5.5 stops within its 30 s plot; issue 10's envelope asks for 12 s
    // from at least 18 m/s true (seeds 1-10: 11.2-11.7 s).
    r.at_least("start_airspeed_m_s", start_tas, 18.0);
    r.at_most("time_to_1m_s_s", slow_at.map_or(f64::INFINITY, |t| t - t0), 12.0);
    r.set("airspeed_below_1m_s_s", air_slow_at.map_or(f64::NAN, |t| t - t0));
    r.at_most("alt_change_m", alt_dev, 3.0);
    r.set("peak_roll_deg", peak_roll);
    r.at_most("peak_pitch_deg", peak_pitch, 25.0);
    // Issue 10's "no stall": the wing within its stall angle while it carries more than half.
    r.at_most("max_wing_alpha_deg", wing_alpha, WING_STALL_DEG);
    r.set("start_speed_m_s", speed.first().map_or(f64::NAN, |s| s.1));
    r.set("final_speed_m_s", speed.last().map_or(f64::NAN, |s| s.1));
    r.require("stays level (roll < 30 deg)", peak_roll < 30.0);
    r.require("back in MC", f.h.core.vehicle().vtol_state() == VtolState::Mc);
    finish_estimator(&mut r, &est);
    r
}

/// transition-back's settling after the first leg, s: the air start's 20 m/s settles on
/// AIRSPEED_CRUISE (18 m/s EAS, 18.4-18.5 m/s true at 588 m), so the back transition starts
/// at the shipped cruise speed, at least issue 10's 18 m/s.
const BACK_SETTLE_S: f64 = 6.0;

/// Share of the weight the rotors' thrust carries (its upward component over m g).
fn rotor_lift_share(t: &pacflyer_plant::TruthState, mass_kg: f64) -> f64 {
    let [w, x, y, z] = t.attitude_quat;
    // Third row of the body-to-NED rotation: the down component of a body vector.
    let row = [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)];
    let (sf, cf) = t.front_tilt_rad.sin_cos();
    let (sr, cr) = t.rear_tilt_rad.sin_cos();
    let front = [sf, 0.0, -cf];
    let rear = [0.0, -sr, -cr];
    let down = |v: [f64; 3]| row[0] * v[0] + row[1] * v[1] + row[2] * v[2];
    let up_n = -(down(front) * (t.thrust_n[0] + t.thrust_n[1]) + down(rear) * t.thrust_n[2]);
    up_n / (mass_kg * 9.80665)
}

/// cruise-wind-limit's wind: 14 m/s from the north, beyond the wing's limit (0.6 x
/// AIRSPEED_CRUISE = 10.8 m/s, autopilot/src/failsafe/wind_limit.rs) but below the cruise
/// airspeed, so the way home into it is still there (about 4.5 m/s over the ground).
pub const WIND_BEYOND_M_S: f64 = 14.0;
/// cruise-wind-quiet's: 8 m/s, the edge of the survey's envelope, where the limit stays silent.
pub const WIND_QUIET_M_S: f64 = 8.0;
/// Bounds: the learnt wind needs a few tens of seconds on a straight leg and the failsafe its
/// 10 s hold: the RTL comes within 90 s of the start of the leg downwind (assumed: about 1 km
/// downwind at 18 m/s); then the vehicle works back upwind at about 4.5 m/s and starts its VTOL
/// landing (Q_RTL_MODE 1: QRTL after the back transition) within 240 s, at most 100 m from home
/// (its stopping distance at the speed it closes at, plus the error of turning onto it).
const WIND_DECIDED_S: f64 = 90.0;
const WIND_HOME_S: f64 = 240.0;
const WIND_HOME_M: f64 = 100.0;

/// cruise-wind-limit / cruise-wind-quiet: air start at 200 m heading north into the wind, then
/// GUIDED downwind (south, away from home) as a survey leg would. Beyond the limit the vehicle
/// says "Wind over the limit: RTL", switches to RTL and works its way back upwind; at 8 m/s it
/// flies the leg for the whole time in GUIDED without a word.
pub fn cruise_wind(seed: u64, wind_m_s: f64) -> Report {
    let beyond = wind_m_s > WIND_QUIET_M_S;
    let mut r = Report::new(if beyond { "cruise-wind-limit" } else { "cruise-wind-quiet" });
    let mut cfg = cruise_config(seed, 200.0, 0.0, vec![]);
    cfg.wind = Wind { steady_ned_m_s: [-wind_m_s, 0.0, 0.0] };
    let Some((mut f, mut est, _)) = start_cruise(&mut r, cfg, 200.0, None) else {
        return r;
    };
    f.gcs = Some(GcsLink::new());
    r.require("home set", f.h.core.vehicle().home().is_some());
    // Home is where the core armed, a step ago (truth; the estimate's error is metres).
    let p_arm = f.h.truth().position_ned_m;
    let home_ne = (p_arm[0], p_arm[1]);
    r.require("GUIDED downwind", guided_bearing(&mut f, 180.0, 200.0));
    let t0 = f.h.time_s();
    let rtl = f.until(
        if beyond { WIND_DECIDED_S } else { 180.0 },
        |f| est.sample(&f.h),
        |f| f.h.core.vehicle().mode() != FlightMode::Guided,
    );
    let wind = f.h.estimate().wind_ne_m_s;
    r.set("learnt_wind_m_s", (wind[0] as f64).hypot(wind[1] as f64));
    let said = f.said_after("Wind over the limit: RTL", t0);
    if !beyond {
        r.require("still GUIDED, nothing said", !rtl && said.is_infinite());
        finish_estimator(&mut r, &est);
        return r;
    }
    r.require("RTL", f.h.core.vehicle().mode() == FlightMode::Rtl);
    r.at_most("decided_after_s", said, WIND_DECIDED_S);
    let p0 = f.h.truth().position_ned_m;
    r.set("distance_at_rtl_m", (p0[0] - home_ne.0).hypot(p0[1] - home_ne.1));
    let t1 = f.h.time_s();
    let home = f.until(
        WIND_HOME_S,
        |f| est.sample(&f.h),
        |f| f.h.core.vehicle().mode() != FlightMode::Rtl,
    );
    r.require("back home: QRTL", home && f.h.core.vehicle().mode() == FlightMode::QRtl);
    r.set("return_s", f.h.time_s() - t1);
    let p1 = f.h.truth().position_ned_m;
    r.at_most("home_at_qrtl_m", (p1[0] - home_ne.0).hypot(p1[1] - home_ne.1), WIND_HOME_M);
    finish_estimator(&mut r, &est);
    r
}
