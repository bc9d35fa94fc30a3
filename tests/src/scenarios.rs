//! The hover scenarios of docs/scenarios.md, flown in process against the plant
//! with its full sensor noise (fixed seed): hover-attitude (thesis fig. 3.10), hover-position
//! (fig. 3.11), hover-takeoff-land; and the mixer error analysis (thesis eq. 3.2.5-3.2.7).

use crate::metrics::{peak, recovery_time, EstimatorError};
use crate::report::Report;
use pacflyer_autopilot::control::mixer::{self, MixerGeometry};
use pacflyer_autopilot::flight::LandedState;
use pacflyer_autopilot::math::{Vec3, RAD_TO_DEG};
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::params::{ParamId, Params};
use pacflyer_plant::geo::geodetic_to_ned;
use pacflyer_plant::{Airframe, Disturbance, InitialState, SimConfig};
use pacflyer_testkit::harness::{rc_input, truth_pos, Harness};
use std::io::Write;

pub const NAMES: [&str; 5] =
    ["hover-attitude", "hover-position", "hover-takeoff-land", "qloiter-release", "mixer-error"];

/// Options common to all scenarios.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Write a time series (CSV) here.
    pub csv: Option<std::path::PathBuf>,
    /// Print the core's status texts.
    pub verbose: bool,
    pub seed: Option<u64>,
    /// Override the plant GPS error's correlation time (s): small values make it white noise.
    pub gps_error_tau_s: Option<f64>,
    /// Judge hover-takeoff-land's 1 m targets in truth (for a GPS without slow drift).
    pub judge_truth: bool,
}

/// Every scenario [`run`] knows, in the runner's listing order.
pub fn all_names() -> Vec<&'static str> {
    let mut v: Vec<&str> = NAMES.to_vec();
    v.extend(crate::scenarios_cruise::NAMES);
    v.extend(crate::scenarios_assist::NAMES);
    v.extend(crate::scenarios_vtol::NAMES);
    v.extend(crate::scenarios_fence::NAMES);
    v.extend(crate::scenarios_modes::NAMES);
    v.extend(crate::scenarios_qacro::NAMES);
    v.extend(crate::scenarios_soar::NAMES);
    v.extend(crate::scenarios_faults::NAMES);
    v
}

pub fn run(name: &str, opts: &Options) -> Option<Report> {
    Some(match name {
        "hover-attitude" => hover_attitude(opts),
        "hover-position" => hover_position(opts),
        "hover-takeoff-land" => hover_takeoff_land(opts),
        "qloiter-release" => qloiter_release(opts),
        "mixer-error" => mixer_error(),
        _ => {
            return crate::scenarios_cruise::run(name, opts.seed)
                .or_else(|| crate::scenarios_assist::run(name, opts.seed))
                .or_else(|| crate::scenarios_vtol::run(name, opts.seed))
                .or_else(|| crate::scenarios_fence::run(name, opts.seed))
                .or_else(|| crate::scenarios_modes::run(name, opts.seed))
                .or_else(|| crate::scenarios_qacro::run(name, opts.seed))
                .or_else(|| crate::scenarios_soar::run(name, opts.seed))
                .or_else(|| crate::scenarios_faults::run(name, opts.seed))
        }
    })
}

/// Run scenario `name` (any of the runner's) with `seed`, print its JSON line, and fail the
/// calling test with the failures unless it passed; the report for further checks.
pub fn check(name: &str, seed: Option<u64>) -> Report {
    let opts = Options { seed, ..Options::default() };
    let r = run(name, &opts).unwrap_or_else(|| panic!("unknown scenario {name}"));
    println!("{}", r.to_json());
    assert!(r.pass, "{name} seed {seed:?}: {:?}", r.failures);
    r
}

/// [`check`] for each of `seeds`: the scenario passes on every one.
pub fn check_seeds(name: &str, seeds: impl IntoIterator<Item = u64>) {
    for seed in seeds {
        check(name, Some(seed));
    }
}

/// A flight without IMU faults must not have set off the IMU fault checks: neither the
/// vibration nor a gyro bias jump seen on any harness of this thread since the last call
/// (`pacflyer_testkit::harness::take_health_seen`). Returns the largest correction the gyro
/// check judged, rad (printed: the margin to its 3 deg threshold).
pub fn assert_imu_checks_quiet(what: &str) -> f32 {
    use pacflyer_autopilot::estimation::Health;
    let (bits, peak) = pacflyer_testkit::harness::take_health_seen();
    println!("{what}: gyro check's largest judged disagreement {:.2} deg", peak.to_degrees());
    assert_eq!(bits & Health::VIBRATION, 0, "{what}: vibration reported without a fault");
    assert_eq!(bits & Health::GYRO_RELEARN, 0, "{what}: gyro bias jump reported without a fault");
    peak
}

/// The thesis's disturbance pair (§3.3): 5 N m about x for 2 s, later 3 N m about y for 2 s.
const ROLL_PULSE: (f64, f64) = (5.0, 7.0);
const PITCH_PULSE: (f64, f64) = (15.0, 17.0);

fn thesis_disturbances() -> Vec<Disturbance> {
    vec![
        Disturbance {
            start_s: ROLL_PULSE.0,
            duration_s: ROLL_PULSE.1 - ROLL_PULSE.0,
            torque_body_nm: [5.0, 0.0, 0.0],
            force_body_n: [0.0; 3],
        },
        Disturbance {
            start_s: PITCH_PULSE.0,
            duration_s: PITCH_PULSE.1 - PITCH_PULSE.0,
            torque_body_nm: [0.0, 3.0, 0.0],
            force_body_n: [0.0; 3],
        },
    ]
}

/// Time series row for plots.
struct Csv {
    out: Option<std::io::BufWriter<std::fs::File>>,
}

impl Csv {
    fn new(path: &Option<std::path::PathBuf>) -> Csv {
        let out =
            path.as_ref().and_then(|p| std::fs::File::create(p).ok()).map(std::io::BufWriter::new);
        let mut c = Csv { out };
        if let Some(o) = c.out.as_mut() {
            let _ = writeln!(
                o,
                "t_s,roll_deg,pitch_deg,yaw_deg,est_roll_deg,est_pitch_deg,est_yaw_deg,p_deg_s,q_deg_s,r_deg_s,\
                 north_m,east_m,down_m,est_north_m,est_east_m,est_down_m,vn_m_s,ve_m_s,vd_m_s,\
                 m_fr,m_fl,m_rear,tilt_rear,mode,armed"
            );
        }
        c
    }

    fn row(&mut self, h: &Harness, est_plant: Vec3) {
        let Some(o) = self.out.as_mut() else { return };
        let t = h.truth();
        let e = h.estimate();
        let a = h.core.actuators().0;
        let d = |r: f64| r.to_degrees();
        let v = h.core.vehicle();
        let _ = writeln!(
            o,
            "{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.2},{:.2},{:.2},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4},{:.4},{},{}",
            h.time_s(),
            d(t.euler_rad[0]),
            d(t.euler_rad[1]),
            d(t.euler_rad[2]),
            e.euler_rad.x * RAD_TO_DEG,
            e.euler_rad.y * RAD_TO_DEG,
            e.euler_rad.z * RAD_TO_DEG,
            d(t.rates_body_rad_s[0]),
            d(t.rates_body_rad_s[1]),
            d(t.rates_body_rad_s[2]),
            t.position_ned_m[0],
            t.position_ned_m[1],
            t.position_ned_m[2],
            est_plant.x,
            est_plant.y,
            est_plant.z,
            t.velocity_ned_m_s[0],
            t.velocity_ned_m_s[1],
            t.velocity_ned_m_s[2],
            a[0],
            a[1],
            a[2],
            a[3],
            v.mode().number(),
            v.armed() as u8
        );
    }
}

/// Boot the core while the plant hovers open loop, then arm in QSTABILIZE at mid throttle
/// (flying at once) and switch to `mode`.
pub(crate) fn air_start(
    h: &mut Harness,
    mode: FlightMode,
    est: &mut EstimatorError,
) -> Result<(), String> {
    let hover = h.sim.hover_commands();
    while h.time_s() < 1.0 {
        h.step_with(&hover);
        est.sample(h);
    }
    h.rc = Some(rc_input(1500, 1500, 1500, 1500));
    // Let the RC frame arrive, still open loop.
    h.step_with(&hover);
    let now = h.now();
    let v = h.core.vehicle_mut();
    v.request_mode(now, FlightMode::QStabilize).map_err(|e| e.to_string())?;
    v.request_arm(now, true).map_err(|e| e.to_string())?;
    // The next outer step sees mid throttle and leaves the ground state.
    if !h.run_until(0.1, |_| {}, |h| h.core.vehicle().landed_state() == LandedState::InAir) {
        return Err("did not take over in QSTABILIZE".into());
    }
    let now = h.now();
    h.core.vehicle_mut().request_mode(now, mode).map_err(|e| e.to_string())?;
    Ok(())
}

/// Hovering at 200 m, heading north, with the thesis's disturbances.
fn hover_config(opts: &Options) -> SimConfig {
    SimConfig {
        seed: opts.seed.unwrap_or(1),
        initial: InitialState::Air { altitude_m: 200.0, heading_deg: 0.0, airspeed_m_s: 0.0 },
        disturbances: thesis_disturbances(),
        ..SimConfig::default()
    }
}

/// After each step: the estimator's error, the CSV row, the core's texts.
fn record(h: &mut Harness, est: &mut EstimatorError, csv: &mut Csv, verbose: bool) {
    est.sample(h);
    // The estimate's geodetic conversion only for a CSV that takes it (every step otherwise).
    if csv.out.is_some() {
        let p = est.estimate_in_plant_frame(h);
        csv.row(h, p);
    }
    h.drain_events(verbose);
}

fn finish_estimator(r: &mut Report, est: &EstimatorError) {
    r.set("att_err_rms_deg", est.attitude_deg.rms());
    r.set("att_err_max_deg", est.attitude_deg.max());
    r.set("pos_err_rms_m", est.horizontal_m.rms());
    r.set("alt_err_rms_m", est.vertical_m.rms());
}

/// hover-attitude (fig. 3.10): QHOVER at 200 m (attitude loops, altitude hold, no position
/// control), yaw as a rate only; the thesis's disturbance torques.
pub fn hover_attitude(opts: &Options) -> Report {
    let mut r = Report::new("hover-attitude");
    let config = hover_config(opts);
    let origin = config.origin;
    let mut h = Harness::new(config);
    h.core.params_mut().set(ParamId::Q_A_ANG_YAW_P, 0.0).unwrap();
    let mut est = EstimatorError::new(origin);
    let mut csv = Csv::new(&opts.csv);
    if let Err(e) = air_start(&mut h, FlightMode::QHover, &mut est) {
        r.require(&format!("start: {e}"), false);
        return r;
    }
    let mut roll = Vec::new();
    let mut pitch = Vec::new();
    let verbose = opts.verbose;
    h.run_for(24.0, |h| {
        let t = h.truth();
        let s = h.time_s();
        roll.push((s, t.euler_rad[0].to_degrees()));
        pitch.push((s, t.euler_rad[1].to_degrees()));
        record(h, &mut est, &mut csv, verbose);
    });
    r.at_most("peak_roll_deg", peak(&roll, ROLL_PULSE.0, PITCH_PULSE.0), 15.0);
    r.at_most("peak_pitch_deg", peak(&pitch, PITCH_PULSE.0, 25.0), 15.0);
    // Both pulses' worst tilt in one figure (a campaign's attitude error).
    let peak_roll = r.get("peak_roll_deg").unwrap_or(f64::NAN);
    r.set("peak_attitude_deg", peak_roll.max(r.get("peak_pitch_deg").unwrap_or(f64::NAN)));
    r.at_most("recovery_roll_s", recovery_time(&roll, ROLL_PULSE.1, PITCH_PULSE.0, 2.0), 2.0);
    r.at_most("recovery_pitch_s", recovery_time(&pitch, PITCH_PULSE.1, 25.0, 2.0), 2.0);
    r.set("alt_change_m", (h.truth().position_ned_m[2] + 200.0).abs());
    r.require(
        "still armed and in QHOVER",
        h.core.vehicle().armed() && h.core.vehicle().mode() == FlightMode::QHover,
    );
    finish_estimator(&mut r, &est);
    r
}

/// hover-position (fig. 3.11): QLOITER at 200 m with attitude and position control, the same
/// disturbances. The position error is the controller's (estimate against its hold point, as
/// NAV_CONTROLLER_OUTPUT reports it); the truth deviation, which also contains the GPS error's
/// drift, is reported beside it.
pub fn hover_position(opts: &Options) -> Report {
    let mut r = Report::new("hover-position");
    let config = hover_config(opts);
    let origin = config.origin;
    let mut h = Harness::new(config);
    let mut est = EstimatorError::new(origin);
    let mut csv = Csv::new(&opts.csv);
    if let Err(e) = air_start(&mut h, FlightMode::QLoiter, &mut est) {
        r.require(&format!("start: {e}"), false);
        return r;
    }
    let mut err = Vec::new();
    let mut dev = Vec::new();
    let mut hold_truth: Option<Vec3> = None;
    let mut peak_att_deg = 0.0f64;
    let verbose = opts.verbose;
    h.run_for(29.0, |h| {
        let s = h.time_s();
        if s >= ROLL_PULSE.0 {
            let e = h.truth().euler_rad;
            peak_att_deg = peak_att_deg.max(e[0].abs().max(e[1].abs()).to_degrees());
        }
        let nav = h.core.vehicle().status().nav;
        err.push((s, (nav.wp_dist_m as f64).hypot(nav.alt_error_m as f64)));
        let tp = truth_pos(&h.truth());
        if s >= ROLL_PULSE.0 {
            let hp = *hold_truth.get_or_insert(tp);
            dev.push((s, (tp - hp).norm() as f64));
        }
        record(h, &mut est, &mut csv, verbose);
    });
    r.set("settled_err_before_m", peak(&err, 3.0, ROLL_PULSE.0));
    let p1 = peak(&err, ROLL_PULSE.0, PITCH_PULSE.0);
    let p2 = peak(&err, PITCH_PULSE.0, 30.0);
    r.at_most("peak_pos_err_m", p1.max(p2), 3.0);
    let rec1 = recovery_time(&err, ROLL_PULSE.1, PITCH_PULSE.0, 0.5);
    let rec2 = recovery_time(&err, PITCH_PULSE.1, 30.0, 0.5);
    r.at_most("recovery_s", rec1.max(rec2), 6.0);
    r.set("peak_pos_dev_truth_m", peak(&dev, ROLL_PULSE.0, 30.0));
    r.set("peak_attitude_deg", peak_att_deg);
    r.require(
        "still armed and in QLOITER",
        h.core.vehicle().armed() && h.core.vehicle().mode() == FlightMode::QLoiter,
    );
    finish_estimator(&mut r, &est);
    r
}

/// qloiter-release: QLOITER at 200 m without disturbances, the pitch stick full forward for 8 s
/// (Q_LOIT_SPEED north), then released. ArduPlane's QLOITER (ArduCopter's AC_Loiter) brakes
/// to a stop and holds where it stopped; it must not fly back to the release point. Judged in
/// the navigation frame (the estimate the controller steers), along the release velocity.
pub fn qloiter_release(opts: &Options) -> Report {
    let mut r = Report::new("qloiter-release");
    let config = SimConfig {
        seed: opts.seed.unwrap_or(1),
        initial: InitialState::Air { altitude_m: 200.0, heading_deg: 0.0, airspeed_m_s: 0.0 },
        ..SimConfig::default()
    };
    let origin = config.origin;
    let mut h = Harness::new(config);
    let mut est = EstimatorError::new(origin);
    if let Err(e) = air_start(&mut h, FlightMode::QLoiter, &mut est) {
        r.require(&format!("start: {e}"), false);
        return r;
    }
    h.run_for(5.0, |_| {});
    h.rc = Some(rc_input(1500, 1000, 1500, 1500));
    h.run_for(8.0, |_| {});
    h.rc = Some(rc_input(1500, 1500, 1500, 1500));
    // The RC frame in flight: the release is the first outer step that sees centred sticks.
    let e = *h.estimate();
    let (p0, v0) = (e.pos_ned_m, e.vel_ned_m_s);
    let speed0 = (v0.x as f64).hypot(v0.y as f64);
    let dir = (v0.x as f64 / speed0.max(0.1), v0.y as f64 / speed0.max(0.1));
    let t0 = h.time_s();
    // Distance along the release direction (estimate), its furthest point and the least after it.
    let (mut far_m, mut back_m, mut t_stop) = (f64::MIN, 0.0f64, f64::NAN);
    let mut side_max_m = 0.0f64;
    h.run_for(20.0, |h| {
        let p = h.estimate().pos_ned_m - p0;
        let along = p.x as f64 * dir.0 + p.y as f64 * dir.1;
        let side = (p.y as f64 * dir.0 - p.x as f64 * dir.1).abs();
        side_max_m = side_max_m.max(side);
        if along > far_m {
            far_m = along;
            t_stop = h.time_s() - t0;
        }
        back_m = back_m.max(far_m - along);
    });
    let a_max = h.core.params().get(ParamId::Q_LOIT_ACC_MAX) as f64;
    r.at_least("release_speed_m_s", speed0, 4.0);
    r.set("stop_s", t_stop);
    // Braking at Q_LOIT_ACC_MAX would take v^2 / (2 a); the ramp brakes at 0.8 of it
    // (BRAKE_ACC_SHARE in autopilot/src/flight/hover.rs) and the loops lag it by about 0.5 s.
    let ideal_m = speed0 * speed0 / (2.0 * a_max);
    r.set("stop_distance_at_acc_max_m", ideal_m);
    r.require("stop_distance_m >= stop_distance_at_acc_max_m", far_m >= ideal_m);
    r.at_most("stop_distance_m", far_m, ideal_m / 0.8 + speed0 * 0.5);
    // The estimate's own noise (GPS, a few dm) is in the peak; the settled position (mean of
    // the next 5 s) is what the controller holds.
    r.set("flown_back_peak_m", back_m);
    r.at_most("sideways_m", side_max_m, 0.5);
    let (mut along_sum, mut n) = (0.0, 0u32);
    h.run_for(5.0, |h| {
        let p = h.estimate().pos_ned_m - p0;
        along_sum += p.x as f64 * dir.0 + p.y as f64 * dir.1;
        n += 1;
    });
    r.at_most("flown_back_m", far_m - along_sum / n.max(1) as f64, 0.5);
    r.require(
        "still armed and in QLOITER",
        h.core.vehicle().armed() && h.core.vehicle().mode() == FlightMode::QLoiter,
    );
    r
}

/// hover-takeoff-land: on the ground, no RC (ground-station style): wait for the pre-arm
/// checks, QLOITER, arm, take off to 20 m, hold 60 s, QLAND; touchdown, auto-disarm.
/// Errors are horizontal, truth against the truth take-off point; the navigation-frame errors
/// (estimate against the estimate at take-off) are reported beside them.
pub fn hover_takeoff_land(opts: &Options) -> Report {
    let mut r = Report::new("hover-takeoff-land");
    let config = SimConfig { seed: opts.seed.unwrap_or(1), ..SimConfig::default() };
    let origin = config.origin;
    let mut af = Airframe::pacflyer();
    if let Some(tau) = opts.gps_error_tau_s {
        af.sensors.gps_error_time_constant_s = tau;
    }
    let latency_s = af.sensors.gps_latency_s;
    let mut h = Harness::with_airframe(af, config);
    let mut est = EstimatorError::new(origin);
    let mut csv = Csv::new(&opts.csv);
    let verbose = opts.verbose;
    // GPS error (fix minus the truth of when it was measured), to separate the GPS's own
    // drift from what the controller and estimator did.
    let mut truth_hist: std::collections::VecDeque<(f64, Vec3)> = Default::default();
    let gps_err: std::cell::Cell<Vec3> = std::cell::Cell::new(Vec3::ZERO);
    let mut each = |h: &mut Harness| {
        let s = h.time_s();
        truth_hist.push_back((s, truth_pos(&h.truth())));
        while truth_hist.len() > 2 && truth_hist[1].0 <= s - latency_s {
            truth_hist.pop_front();
        }
        if let Some(g) = h.last_output().gps {
            let ned = geodetic_to_ned(&origin, g.lat_deg, g.lon_deg, g.alt_msl_m);
            let then = truth_hist[0].1;
            gps_err.set(Vec3::new(ned[0] as f32 - then.x, ned[1] as f32 - then.y, 0.0));
        }
        record(h, &mut est, &mut csv, verbose);
    };
    let ready = h.run_until(30.0, &mut each, |h| h.core.vehicle().status().prearm_ok);
    r.set("prearm_ok_s", h.time_s());
    r.require("pre-arm checks pass within 30 s", ready);
    let now = h.now();
    let v = h.core.vehicle_mut();
    if let Err(e) = v.request_mode(now, FlightMode::QLoiter) {
        r.require(&format!("QLOITER: {e}"), false);
        return r;
    }
    if let Err(e) = v.request_arm(now, false) {
        r.require(&format!("arm: {e}"), false);
        return r;
    }
    let start = truth_pos(&h.truth());
    let start_est = h.estimate().pos_ned_m;
    let gps_err0 = gps_err.get();
    let t0 = h.time_s();
    if let Err(e) = h.core.vehicle_mut().request_takeoff(now, 20.0) {
        r.require(&format!("takeoff: {e}"), false);
        return r;
    }
    let up =
        h.run_until(40.0, &mut each, |h| h.core.vehicle().landed_state() == LandedState::InAir);
    r.set("takeoff_s", h.time_s() - t0);
    r.require("take-off completes", up);
    let mut hold_truth: f64 = 0.0;
    let mut hold_nav: f64 = 0.0;
    let mut alt_err: f64 = 0.0;
    h.run_for(60.0, |h| {
        let tp = truth_pos(&h.truth());
        hold_truth = hold_truth.max(((tp.x - start.x) as f64).hypot((tp.y - start.y) as f64));
        let e = h.estimate().pos_ned_m;
        hold_nav = hold_nav.max(((e.x - start_est.x) as f64).hypot((e.y - start_est.y) as f64));
        alt_err = alt_err.max((h.estimate().alt_rel_m as f64 - 20.0).abs());
        each(h);
    });
    r.set("hold_alt_err_max_m", alt_err);
    let now = h.now();
    if let Err(e) = h.core.vehicle_mut().request_land(now) {
        r.require(&format!("land: {e}"), false);
        return r;
    }
    let t_land = h.time_s();
    let down = h.run_until(120.0, &mut each, |h| !h.core.vehicle().armed());
    r.set("land_s", h.time_s() - t_land);
    r.require("lands and disarms", down);
    let tp = truth_pos(&h.truth());
    let e = h.estimate().pos_ned_m;
    let drift = gps_err.get() - gps_err0;
    let hold_truth_lim = if opts.judge_truth { 1.0 } else { f64::INFINITY };
    r.at_most("hold_err_max_m", hold_truth, hold_truth_lim);
    r.at_most(
        "landing_err_m",
        ((tp.x - start.x) as f64).hypot((tp.y - start.y) as f64),
        hold_truth_lim,
    );
    r.set("gps_drift_m", (drift.x as f64).hypot(drift.y as f64));
    // With the plant's GPS (2.1 m sigma, 30 s correlation) the receiver's own drift over the
    // flight is metres: no GPS-only autopilot lands closer than that in truth. The targets are
    // then judged in the navigation frame (where the autopilot believes it is against where it
    // believed it took off); `judge_truth` (a GPS without slow drift) judges the truth.
    r.at_most("hold_err_max_nav_m", hold_nav, 1.0);
    r.at_most(
        "landing_err_nav_m",
        ((e.x - start_est.x) as f64).hypot((e.y - start_est.y) as f64),
        1.0,
    );
    r.require("on the ground", h.truth().on_ground);
    finish_estimator(&mut r, &est);
    r
}

/// One point of the mixer error grid: the wanted (Fz, tx, ty, tz) and what the plant's exact
/// rotor model makes of the thesis's A^-1 and of the core's mixer for it (N, N m).
#[derive(Clone, Copy, Debug)]
pub struct MixerPoint {
    pub want: [f64; 4],
    pub thesis: [f64; 4],
    pub core: [f64; 4],
}

/// The grid of wanted (Fz, tx, ty, tz) over the hover envelope, mapped through the thesis's
/// A^-1 (`mixer::inverse`) and the mixer the core flies (`mixer::mix`, with the second-order
/// tilt correction), the rotor forces and tilt applied to the plant's exact rotor model
/// (`pacflyer_plant::rotor_forces_and_torques`). Points outside the actuators' range are left
/// out.
pub fn mixer_grid() -> Vec<MixerPoint> {
    mixer_grid_tilted(0.0, true)
}

/// [`mixer_grid`] with the front rotors tilted forward by `front_tilt_deg` in the plant, and
/// the mixer told so (`told`) or flying the upright model as if they were up. The grid's Fz is
/// the vertical force.
pub fn mixer_grid_tilted(front_tilt_deg: f32, told: bool) -> Vec<MixerPoint> {
    let af = Airframe::pacflyer();
    let mut g = MixerGeometry::from_params(&Params::defaults());
    let tilt_rad = front_tilt_deg.to_radians();
    if told {
        g.set_front_tilt_rad(tilt_rad);
    }
    let exact = |f: &mixer::RotorForces| {
        let (force, torque) = pacflyer_plant::rotor_forces_and_torques(
            &af,
            [f.front_right_n as f64, f.front_left_n as f64, f.rear_n as f64],
            tilt_rad as f64,
            f.rear_tilt_rad as f64,
        );
        [-force[2], torque[0], torque[1], torque[2]]
    };
    let mut points = Vec::new();
    for fz in [35.0f32, 42.0, 49.4, 56.0, 63.0] {
        for tx in [-6.0f32, -3.0, -1.0, 0.0, 1.0, 3.0, 6.0] {
            for ty in [-6.0f32, -3.0, -1.0, 0.0, 1.0, 3.0, 6.0] {
                for tz in [-3.0f32, -2.0, -1.0, -0.3, 0.0, 0.3, 1.0, 2.0, 3.0] {
                    let want = Vec3::new(tx, ty, tz);
                    let f = mixer::inverse(&g, fz, want);
                    let in_range = f.front_right_n >= 0.0
                        && f.front_left_n >= 0.0
                        && f.rear_n > 0.5
                        && f.front_right_n <= g.f_max_front
                        && f.front_left_n <= g.f_max_front
                        && f.rear_n <= g.f_max_rear
                        && f.rear_tilt_rad.abs() <= g.alpha_max_rad;
                    let (fc, lim) = mixer::mix(&g, fz, want);
                    let core_ok = lim == mixer::MixerLimits::default();
                    if in_range && core_ok {
                        points.push(MixerPoint {
                            want: [fz as f64, tx as f64, ty as f64, tz as f64],
                            thesis: exact(&f),
                            core: exact(&fc),
                        });
                    }
                }
            }
        }
    }
    points
}

/// Relative errors are taken where the reference is at least this large (the thesis's "sharp
/// rises close to 0 N m" show in the absolute error instead): Fz, tx, ty, tz.
pub const MIXER_REL_FLOOR: [f64; 4] = [1.0, 0.5, 0.5, 0.5];

/// Thesis eq. 3.2.5-3.2.7 (figs. 3.7/3.8): the worst errors over [`mixer_grid`] for the
/// thesis's A^-1 and for the mixer the core flies.
pub fn mixer_error() -> Report {
    let mut r = Report::new("mixer-error");
    // [thesis, core] x [fz, tx, ty, tz]
    let mut worst_rel = [[0.0f64; 4]; 2];
    let mut worst_abs = [[0.0f64; 4]; 2];
    let points = mixer_grid();
    let n = points.len();
    for p in &points {
        for (k, got) in [p.thesis, p.core].iter().enumerate() {
            for i in 0..4 {
                let abs = (got[i] - p.want[i]).abs();
                worst_abs[k][i] = worst_abs[k][i].max(abs);
                if p.want[i].abs() >= MIXER_REL_FLOOR[i] {
                    worst_rel[k][i] = worst_rel[k][i].max(abs / p.want[i].abs());
                }
            }
        }
    }
    r.set("grid_points", n as f64);
    for (k, prefix) in ["thesis_", ""].iter().enumerate() {
        for (i, name) in ["fz", "tx", "ty", "tz"].iter().enumerate() {
            r.set(&format!("{prefix}worst_rel_{name}"), worst_rel[k][i]);
            r.set(&format!("{prefix}worst_abs_{name}"), worst_abs[k][i]);
        }
    }
    // The thesis found about 20 % worst case for its A^-1; the flown mixer must do better
    // than that bound, and no torque may be off by more than 0.3 N m.
    let worst = worst_rel[1].iter().cloned().fold(0.0, f64::max);
    let worst_abs_torque = worst_abs[1][1..].iter().cloned().fold(0.0, f64::max);
    r.at_most("worst_rel", worst, 0.2);
    r.at_most("worst_abs_torque_nm", worst_abs_torque, 0.3);
    r.require("grid covers the envelope", n > 500);
    r
}
