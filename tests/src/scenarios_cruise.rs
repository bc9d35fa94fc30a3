//! The cruise and transition scenarios of ../shared/design/scenarios.md (thesis figs. 4.6-4.8,
//! 5.4, 5.5), flown in process against the plant with full sensor noise (fixed seed).
//!
//! The core's estimator runs from the plant's sensors inside `Autopilot` (disarmed, so the
//! vehicle's own outputs are SAFE); [`FwStack`] flies the cruise laws (control::cruise,
//! control::navigation), the transition (control::transition) and the core's hover laws
//! (attitude cascade, vertical loop, mixer) on that estimate, at the core's fast (100 Hz) and
//! outer (50 Hz) rates, the way the vehicle integrates them. Figures of merit are judged on the
//! plant's truth (what the aircraft did), with the estimator's error reported beside them.

use crate::harness::Harness;
use crate::metrics::EstimatorError;
use crate::report::Report;
use pacflyer_autopilot::actuators::ActuatorCommands;
use pacflyer_autopilot::control::attitude::{AttitudeController, AttitudeTarget};
use pacflyer_autopilot::control::cruise::{CruiseAttitude, CruiseState, CruiseTarget};
use pacflyer_autopilot::control::mixer::{self, MixerGeometry, MixerLimits};
use pacflyer_autopilot::control::navigation::{Lateral, NavInput, NavTarget, Navigator};
use pacflyer_autopilot::control::position::{
    HorizontalTarget, PositionController, PositionInput, VerticalTarget,
};
use pacflyer_autopilot::control::transition::{
    self, blend, BlendInput, FixedWingCommands, Transition, TransitionEvent,
};
use pacflyer_autopilot::estimation::Health;
use pacflyer_autopilot::flight::VtolState;
use pacflyer_autopilot::math::{Quat, Vec3, DEG_TO_RAD, GRAVITY_M_S2};
use pacflyer_autopilot::params::{ParamId as P, Params};
use pacflyer_autopilot::sensors::AirspeedSample;
use pacflyer_plant::{Disturbance, InitialState, SimConfig};

pub const NAMES: [&str; 5] = [
    "cruise-open-loop",
    "cruise-attitude",
    "cruise-bearing",
    "transition-forward",
    "transition-back",
];

/// Stall speed of the plant, m/s (plant/MODEL.md: lowest attached-flow trimmed glide).
pub const STALL_M_S: f64 = 13.0;
const FAST_DT_S: f32 = 0.01;
const OUTER_EVERY: u32 = 2;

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

/// What the outer loop asks for in each VTOL state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Guidance {
    /// Cruise attitude only: fixed roll/pitch references, speed by throttle.
    Attitude { roll_rad: f32, pitch_rad: f32 },
    /// Bearing and altitude (thesis fig. 4.5).
    Nav(NavTarget),
}

/// The flight stack on the core's estimate.
pub struct FwStack {
    pub p: Params,
    pub cruise: CruiseAttitude,
    pub nav: Navigator,
    pub trans: Transition,
    hover_att: AttitudeController,
    pos: PositionController,
    geom: MixerGeometry,
    limits: MixerLimits,
    pub guidance: Guidance,
    /// Hover hold: heading (rad) and height (NED down, m).
    pub hold_yaw_rad: f32,
    pub hold_down_m: f32,
    /// Back transition: speed at its start and its track.
    brake_from_m_s: f32,
    brake_dir: [f32; 2],
    back_elapsed_s: f32,
    /// Latest outer outputs.
    roll_ref: f32,
    pitch_ref: f32,
    throttle: f32,
    thrust_n: f32,
    pub out: ActuatorCommands,
    pub events: Vec<(f64, TransitionEvent)>,
    ticks: u32,
}

impl FwStack {
    pub fn new(p: &Params, trans: Transition, guidance: Guidance) -> FwStack {
        FwStack {
            p: p.clone(),
            cruise: CruiseAttitude::new(),
            nav: Navigator::new(),
            trans,
            hover_att: AttitudeController::new(),
            pos: PositionController::new(),
            geom: MixerGeometry::from_params(p),
            limits: MixerLimits::default(),
            guidance,
            hold_yaw_rad: 0.0,
            hold_down_m: 0.0,
            brake_from_m_s: 0.0,
            brake_dir: [1.0, 0.0],
            back_elapsed_s: 0.0,
            roll_ref: 0.0,
            pitch_ref: 0.0,
            throttle: p.get(P::TRIM_THROTTLE),
            thrust_n: 0.0,
            out: ActuatorCommands::SAFE,
            events: Vec::new(),
            ticks: 0,
        }
    }

    pub fn start_back(&mut self, h: &Harness) {
        let e = h.estimate();
        let (vn, ve) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
        let gs = vn.hypot(ve).max(0.1);
        self.brake_from_m_s = gs;
        self.brake_dir = [vn / gs, ve / gs];
        self.hold_down_m = e.pos_ned_m.z;
        self.hold_yaw_rad = e.euler_rad.z;
        self.trans.start_back();
    }

    /// One fast-loop tick (every 10 ms of plant time); the outer loop every other tick.
    pub fn tick(&mut self, h: &Harness) {
        let e = *h.estimate();
        let t = h.time_s();
        let dt = FAST_DT_S;
        if self.ticks % OUTER_EVERY == 0 {
            self.outer(h, dt * OUTER_EVERY as f32);
        }
        self.ticks += 1;
        if let Some(ev) = self.trans.update(&self.p, &e.airspeed_m_s, &dt) {
            self.events.push((t, ev));
            if ev == TransitionEvent::Done {
                let thr = self.throttle - self.p.get(P::TRIM_THROTTLE);
                self.nav.set_throttle_integrator(&self.p, &thr);
            }
        }
        let p = &self.p;
        let w = self.trans.hover_weight(p);
        let eul = e.attitude.to_euler();
        let rate = e.rate_rad_s;

        // Cruise side (all states but MC): the thesis's PID with speed scaler.
        let thr = self.throttle.min(self.trans.throttle_limit(p));
        let mut fw = FixedWingCommands { throttle: thr, ..Default::default() };
        if self.trans.cruise_active() {
            if w >= 1.0 {
                // The hover loops hold the attitude; no cruise integrator fights them.
                self.cruise.reset();
            }
            let cs = CruiseState {
                roll_rad: eul.x,
                pitch_rad: eul.y,
                rate_rad_s: [rate.x, rate.y, rate.z],
                airspeed_m_s: e.airspeed_m_s,
                dt_s: dt,
            };
            let ct =
                CruiseTarget { roll_rad: self.roll_ref, pitch_rad: self.pitch_ref, rudder_ff: 0.0 };
            fw.surfaces = self.cruise.update(p, &cs, &ct);
        }
        // Hover side, weighted (thesis §5.2: w scales the rate targets).
        let mut hover = ActuatorCommands::SAFE;
        if w > 0.0 {
            let target = AttitudeTarget {
                attitude: Quat::from_euler(self.roll_ref, self.pitch_ref, self.hold_yaw_rad),
                rate_ff_rad_s: Vec3::ZERO,
            };
            let rt = AttitudeController::rate_target_for(p, e.attitude, &target) * w;
            let torque = self.hover_att.update_rates(p, rt, rate, dt, &self.limits);
            let (forces, lim) = mixer::mix(&self.geom, self.thrust_n, torque);
            self.limits = lim;
            mixer::to_commands(&self.geom, &forces, &mut hover);
        } else {
            self.hover_att.reset();
            self.pos.reset();
        }
        self.out = blend(
            &hover,
            &fw,
            &BlendInput { w, tilt: self.trans.tilt_command(), cruise: self.trans.cruise_active() },
        );
    }

    fn outer(&mut self, h: &Harness, dt: f32) {
        let p = &self.p;
        let e = *h.estimate();
        let w = self.trans.hover_weight(p);
        let eul = e.attitude.to_euler();
        if self.brake_from_m_s > 0.0 {
            self.back_elapsed_s += dt;
            if w == 0.0 {
                // Gliding, rotors still forward: the brake ramp starts when the hover
                // controller comes in, from the speed then.
                let along =
                    e.vel_ned_m_s.x * self.brake_dir[0] + e.vel_ned_m_s.y * self.brake_dir[1];
                self.brake_from_m_s = along.max(0.1);
                self.back_elapsed_s = 0.0;
            }
        }
        let ni = NavInput {
            pos_ned_m: [e.pos_ned_m.x, e.pos_ned_m.y, e.pos_ned_m.z],
            vel_ned_m_s: [e.vel_ned_m_s.x, e.vel_ned_m_s.y, e.vel_ned_m_s.z],
            yaw_rad: eul.z,
            airspeed_m_s: e.airspeed_m_s,
            dt_s: dt,
        };
        // Cruise references.
        let (mut roll, mut pitch) = match self.guidance {
            Guidance::Attitude { roll_rad, pitch_rad } => {
                let o = self.nav.update(
                    p,
                    &NavTarget {
                        lateral: Lateral::Bearing { rad: eul.z },
                        down_m: e.pos_ned_m.z,
                        airspeed_m_s: p.get(P::AIRSPEED_CRUISE),
                    },
                    &ni,
                );
                self.throttle = o.throttle;
                (roll_rad, pitch_rad)
            }
            Guidance::Nav(t) => {
                let o = self.nav.update(p, &t, &ni);
                self.throttle = o.throttle;
                (o.roll_rad, o.pitch_rad)
            }
        };
        match self.trans.state() {
            VtolState::TransitionToMc => self.throttle = 0.0,
            VtolState::TransitionToFw if w >= 1.0 => self.nav.reset(),
            _ => {}
        }
        if w > 0.0 {
            // Hover references: wings level and heading held; pitch level while accelerating,
            // pitched back to brake in the back transition (thesis §5.2).
            let (h_roll, h_pitch) = match self.trans.state() {
                VtolState::TransitionToMc | VtolState::Mc if self.brake_from_m_s > 0.0 => {
                    let v_ref =
                        transition::brake_speed(p, &self.brake_from_m_s, &self.back_elapsed_s);
                    let along =
                        e.vel_ned_m_s.x * self.brake_dir[0] + e.vel_ned_m_s.y * self.brake_dir[1];
                    (0.0, transition::brake_pitch(p, &along, &v_ref, &e.airspeed_m_s))
                }
                _ => (0.0, 0.0),
            };
            roll = w * h_roll + (1.0 - w) * roll;
            pitch = w * h_pitch + (1.0 - w) * pitch;
            let input = PositionInput {
                h: HorizontalTarget::Velocity { north_m_s: 0.0, east_m_s: 0.0 },
                v: VerticalTarget::Altitude {
                    down_m: self.hold_down_m,
                    max_up_m_s: p.get(P::Q_PILOT_SPD_UP),
                    max_down_m_s: p.get(P::Q_PILOT_SPD_DN),
                },
                pos: e.pos_ned_m,
                vel: e.vel_ned_m_s,
                yaw_rad: eul.z,
                dt_s: dt,
                speed_max_m_s: 0.0,
            };
            let (a_up, _) = self.pos.vertical(p, &input, &self.limits);
            let tilt = self.trans.tilt_deg() * DEG_TO_RAD;
            let c = (eul.x.cos() * eul.y.cos() * tilt.cos()).max(0.5);
            self.thrust_n = p.get(P::AF_MASS) * (GRAVITY_M_S2 + a_up) / c;
        }
        self.roll_ref = roll;
        self.pitch_ref = pitch;
    }
}

// ---------------------------------------------------------------- running a flight

/// Harness steps per fast tick (2 ms steps, 10 ms fast loop).
fn steps_per_tick(h: &Harness) -> u32 {
    ((FAST_DT_S as f64 / h.step_s).round() as u32).max(1)
}

/// Fly `secs` with the stack, calling `each` after every fast tick.
fn fly(h: &mut Harness, s: &mut FwStack, secs: f64, mut each: impl FnMut(&Harness, &FwStack)) {
    let n = steps_per_tick(h);
    let end = h.time_s() + secs;
    while h.time_s() < end - 1e-9 {
        s.tick(h);
        for _ in 0..n {
            h.step_with(&s.out.0);
        }
        each(h, s);
        trace(h, s);
    }
}

/// With PACFLYER_TRACE set, a line every 0.5 s on stderr (truth, estimate, references, outputs).
fn trace(h: &Harness, s: &FwStack) {
    if std::env::var_os("PACFLYER_TRACE").is_none() || s.ticks % 50 != 0 {
        return;
    }
    let t = h.truth();
    let e = h.estimate();
    let o = &s.out.0;
    eprintln!(
        "t {:6.2} {:?} tilt {:4.1} w {:.2} | V {:5.2} alt {:6.1} rpy {:6.1} {:6.1} {:6.1} | est rpy {:6.1} {:6.1} {:6.1} V {:5.2} d {:6.1} vd {:5.2} | ref r {:5.1} p {:5.1} thr {:.2} T {:5.1} | out {:.2} {:.2} {:.2} a {:5.2} e {:5.2} r {:5.2}",
        h.time_s(), s.trans.state(), s.trans.tilt_deg(), s.trans.hover_weight(&s.p),
        t.airspeed_m_s, -t.position_ned_m[2], deg(t.euler_rad[0]), deg(t.euler_rad[1]), deg(t.euler_rad[2]),
        e.euler_rad.x.to_degrees(), e.euler_rad.y.to_degrees(), e.euler_rad.z.to_degrees(), e.airspeed_m_s, e.pos_ned_m.z, e.vel_ned_m_s.z,
        s.roll_ref.to_degrees(), s.pitch_ref.to_degrees(), s.throttle, s.thrust_n,
        o[0], o[1], o[2], o[5], o[6], o[7]
    );
}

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

/// Open loop on the trim while the core's estimator converges; true once it has attitude,
/// position and altitude.
fn warm_up(h: &mut Harness, cmd: &[f32; 8], secs: f64, est: &mut EstimatorError) -> bool {
    let end = h.time_s() + secs;
    while h.time_s() < end {
        h.step_with(cmd);
        est.sample(h);
    }
    h.estimate().health.has(Health::ATTITUDE | Health::HORIZ_POS | Health::VERT_POS)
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

// ---------------------------------------------------------------- scenarios

/// cruise-open-loop (fig. 4.6): level trim at 20 m/s, every controller off; a 2 N m nose-up
/// pulse for 0.5 s excites the pitch modes; period and damping of the pitch oscillation.
pub fn cruise_open_loop(seed: u64) -> Report {
    let mut r = Report::new("cruise-open-loop");
    let cfg = cruise_config(seed, 200.0, 0.0, vec![pulse(5.0, 0.5, [0.0, 2.0, 0.0])]);
    let origin = cfg.origin;
    let mut h = Harness::new(cfg);
    h.step_s = 0.005;
    ground_calibrate_pitot(&mut h);
    let cmd = trim_commands(&h, 20.0, 200.0);
    let mut est = EstimatorError::new(origin);
    let mut pitch = Vec::new();
    let mut roll_max: f64 = 0.0;
    let end = 65.0;
    while h.time_s() < end {
        h.step_with(&cmd);
        est.sample(&h);
        let t = h.truth();
        if h.time_s() >= 6.0 {
            pitch.push((h.time_s(), deg(t.euler_rad[1])));
            roll_max = roll_max.max(deg(t.euler_rad[0]).abs());
        }
    }
    match oscillation(&pitch) {
        Some((period, zeta, ratio)) => {
            r.set("pitch_period_s", period);
            r.set("damping_ratio", zeta);
            r.at_most("amplitude_ratio_per_period", ratio, 0.999);
        }
        None => r.require("a pitch oscillation to measure", false),
    }
    r.set(
        "peak_pitch_dev_deg",
        crate::metrics::peak(
            &pitch.iter().map(|&(t, p)| (t, p - pitch[pitch.len() - 1].1)).collect::<Vec<_>>(),
            0.0,
            end,
        ),
    );
    r.set("max_roll_deg", roll_max);
    r.set("final_airspeed_m_s", h.truth().airspeed_m_s);
    r.require("still flying (above 100 m)", -h.truth().position_ned_m[2] > 100.0);
    finish_estimator(&mut r, &est);
    r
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

/// Start in level cruise (pitot zeroed on the ground), warm the estimator up open loop.
fn cruise_start(h: &mut Harness, alt_m: f64, est: &mut EstimatorError) -> bool {
    ground_calibrate_pitot(h);
    let cmd = trim_commands(h, 20.0, alt_m);
    warm_up(h, &cmd, 6.0, est)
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

/// cruise-attitude (fig. 4.7): level cruise on the attitude controller (speed by throttle);
/// 4 N m roll torque for 1 s at 12 s, 2 N m pitch torque for 1 s at 22 s.
pub fn cruise_attitude(seed: u64) -> Report {
    let mut r = Report::new("cruise-attitude");
    let cfg = cruise_config(
        seed,
        200.0,
        0.0,
        vec![pulse(12.0, 1.0, [4.0, 0.0, 0.0]), pulse(22.0, 1.0, [0.0, 2.0, 0.0])],
    );
    let origin = cfg.origin;
    let mut h = Harness::new(cfg);
    let mut est = EstimatorError::new(origin);
    r.require("estimator converged", cruise_start(&mut h, 200.0, &mut est));
    let p = h.core.params().clone();
    let trim = p.get(P::PTCH_TRIM_DEG) * DEG_TO_RAD;
    let mut s = FwStack::new(
        &p,
        Transition::fixed_wing(),
        Guidance::Attitude { roll_rad: 0.0, pitch_rad: trim },
    );
    let (mut roll, mut pitch) = (Vec::new(), Vec::new());
    let mut pitch_ref_truth = 0.0;
    let mut n_ref = 0;
    fly(&mut h, &mut s, 26.0, |h, _| {
        let t = h.truth();
        let ts = h.time_s();
        roll.push((ts, deg(t.euler_rad[0])));
        pitch.push((ts, deg(t.euler_rad[1])));
        if (9.0..12.0).contains(&ts) {
            pitch_ref_truth += deg(t.euler_rad[1]);
            n_ref += 1;
        }
        est.sample(h);
    });
    let pref = pitch_ref_truth / n_ref.max(1) as f64;
    let pitch_dev: Vec<(f64, f64)> = pitch.iter().map(|&(t, v)| (t, v - pref)).collect();
    let (pk_r, t_r, os_r) = regulation(&roll, 12.0, 22.0, 13.0, 1.0);
    let (pk_p, t_p, os_p) = regulation(&pitch_dev, 22.0, 32.0, 23.0, 1.0);
    r.set("peak_roll_deg", pk_r);
    r.at_most("regulate_roll_s", t_r, 3.0);
    r.at_most("overshoot_roll_pct", os_r, 10.0);
    r.set("peak_pitch_deg", pk_p);
    r.at_most("regulate_pitch_s", t_p, 3.0);
    r.at_most("overshoot_pitch_pct", os_p, 10.0);
    r.set("level_pitch_truth_deg", pref);
    r.set("final_airspeed_m_s", h.truth().airspeed_m_s);
    finish_estimator(&mut r, &est);
    r
}

/// cruise-bearing (fig. 4.8): at 180 m heading 60 deg (held 6 s after the warm-up), then the
/// target becomes 200 m and 0 deg.
pub fn cruise_bearing(seed: u64) -> Report {
    let mut r = Report::new("cruise-bearing");
    let cfg = cruise_config(seed, 180.0, 60.0, vec![]);
    let origin = cfg.origin;
    let mut h = Harness::new(cfg);
    let mut est = EstimatorError::new(origin);
    r.require("estimator converged", cruise_start(&mut h, 180.0, &mut est));
    let p = h.core.params().clone();
    let v = p.get(P::AIRSPEED_CRUISE);
    let target = |h: &Harness, brg_deg: f32, alt: f64| {
        Guidance::Nav(NavTarget {
            lateral: Lateral::Bearing { rad: brg_deg * DEG_TO_RAD },
            down_m: down_for_alt(h, alt),
            airspeed_m_s: v,
        })
    };
    let mut s = FwStack::new(&p, Transition::fixed_wing(), target(&h, 60.0, 180.0));
    fly(&mut h, &mut s, 6.0, |h, _| est.sample(h));
    let t0 = h.time_s();
    s.guidance = target(&h, 0.0, 200.0);
    let (mut hdg, mut alt) = (Vec::new(), Vec::new());
    let mut min_airspeed = f64::MAX;
    let mut max_roll: f64 = 0.0;
    let mut alt_truth = Vec::new();
    let down_t = match s.guidance {
        Guidance::Nav(t) => t.down_m,
        _ => unreachable!(),
    };
    fly(&mut h, &mut s, 30.0, |h, _| {
        let t = h.truth();
        hdg.push((h.time_s(), wrap_deg(deg(t.euler_rad[2]))));
        // The controller's altitude error (estimate against target, as NAV_CONTROLLER_OUTPUT
        // reports it); the truth, which also holds the GPS/baro altitude error, beside it.
        alt.push((h.time_s(), (down_t - h.estimate().pos_ned_m.z) as f64));
        alt_truth.push((h.time_s(), -t.position_ned_m[2] - 200.0));
        min_airspeed = min_airspeed.min(t.airspeed_m_s);
        max_roll = max_roll.max(deg(t.euler_rad[0]).abs());
        est.sample(h);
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

/// transition-forward (fig. 5.4): hover at 200 m on the hover loops (8 s), then the forward
/// transition; duration to "Transition done", altitude band, airspeed margin over the stall
/// once the hover controller is off.
pub fn transition_forward(seed: u64) -> Report {
    let mut r = Report::new("transition-forward");
    let cfg = SimConfig {
        seed,
        initial: InitialState::Air { altitude_m: 200.0, heading_deg: 0.0, airspeed_m_s: 0.0 },
        ..SimConfig::default()
    };
    let origin = cfg.origin;
    let mut h = Harness::new(cfg);
    let mut est = EstimatorError::new(origin);
    let hover = h.sim.hover_commands();
    warm_up(&mut h, &hover, 1.0, &mut est);
    let p = h.core.params().clone();
    let mut s =
        FwStack::new(&p, Transition::new(), Guidance::Attitude { roll_rad: 0.0, pitch_rad: 0.0 });
    s.hold_down_m = h.estimate().pos_ned_m.z;
    s.hold_yaw_rad = h.estimate().euler_rad.z;
    fly(&mut h, &mut s, 8.0, |h, _| est.sample(h));
    r.require(
        "estimator converged",
        h.estimate().health.has(Health::ATTITUDE | Health::HORIZ_POS | Health::VERT_POS),
    );
    let alt0 = -h.truth().position_ned_m[2];
    s.hold_down_m = h.estimate().pos_ned_m.z;
    s.guidance = Guidance::Nav(NavTarget {
        lateral: Lateral::Bearing { rad: s.hold_yaw_rad },
        down_m: s.hold_down_m,
        airspeed_m_s: p.get(P::AIRSPEED_CRUISE),
    });
    let t0 = h.time_s();
    s.trans.start_forward();
    let mut alt_dev: f64 = 0.0;
    let mut margin = f64::MAX;
    let mut max_pitch: f64 = 0.0;
    let mut done_at: Option<f64> = None;
    let mut reached_at: Option<f64> = None;
    let mut t_end = t0 + 25.0;
    while h.time_s() < t_end {
        fly(&mut h, &mut s, 0.01, |_, _| {});
        est.sample(&h);
        let t = h.truth();
        alt_dev = alt_dev.max((-t.position_ned_m[2] - alt0).abs());
        max_pitch = max_pitch.max(deg(t.euler_rad[1]).abs());
        if s.trans.hover_weight(&p) == 0.0 {
            margin = margin.min(t.airspeed_m_s - STALL_M_S);
        }
        for &(te, ev) in &s.events {
            match ev {
                TransitionEvent::AirspeedReached if reached_at.is_none() => reached_at = Some(te),
                TransitionEvent::Done if done_at.is_none() => {
                    done_at = Some(te);
                    t_end = te + 5.0;
                }
                _ => {}
            }
        }
    }
    r.require("transition done", done_at.is_some());
    r.set("airspeed_reached_s", reached_at.map_or(f64::NAN, |t| t - t0));
    r.at_most("duration_s", done_at.map_or(f64::INFINITY, |t| t - t0), 12.0);
    r.at_most("alt_change_m", alt_dev, 3.0);
    r.set("min_airspeed_margin_m_s", margin);
    r.require("no stall after hover off", margin > 0.0 && margin < f64::MAX);
    r.set("max_pitch_deg", max_pitch);
    r.require("in FW", s.trans.state() == VtolState::Fw);
    finish_estimator(&mut r, &est);
    r
}

/// transition-back (fig. 5.5): level cruise at 20 m/s, then the back transition and the hover
/// controller braking to a stop; time to < 1 m/s ground speed, altitude band, peak attitude.
pub fn transition_back(seed: u64) -> Report {
    let mut r = Report::new("transition-back");
    let cfg = cruise_config(seed, 200.0, 0.0, vec![]);
    let origin = cfg.origin;
    let mut h = Harness::new(cfg);
    let mut est = EstimatorError::new(origin);
    r.require("estimator converged", cruise_start(&mut h, 200.0, &mut est));
    let p = h.core.params().clone();
    let g = Guidance::Nav(NavTarget {
        lateral: Lateral::Bearing { rad: 0.0 },
        down_m: down_for_alt(&h, 200.0),
        airspeed_m_s: p.get(P::AIRSPEED_CRUISE),
    });
    let mut s = FwStack::new(&p, Transition::fixed_wing(), g);
    fly(&mut h, &mut s, 6.0, |h, _| est.sample(h));
    let alt0 = -h.truth().position_ned_m[2];
    let t0 = h.time_s();
    s.start_back(&h);
    let mut alt_dev: f64 = 0.0;
    let (mut peak_roll, mut peak_pitch): (f64, f64) = (0.0, 0.0);
    let mut slow_at: Option<f64> = None;
    let mut speed = Vec::new();
    fly(&mut h, &mut s, 25.0, |h, _| {
        let t = h.truth();
        let gs = t.velocity_ned_m_s[0].hypot(t.velocity_ned_m_s[1]);
        speed.push((h.time_s(), gs));
        if slow_at.is_none() && gs < 1.0 {
            slow_at = Some(h.time_s());
        }
        alt_dev = alt_dev.max((-t.position_ned_m[2] - alt0).abs());
        peak_roll = peak_roll.max(deg(t.euler_rad[0]).abs());
        peak_pitch = peak_pitch.max(deg(t.euler_rad[1]).abs());
        est.sample(h);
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
    r.require("back in MC", s.trans.state() == VtolState::Mc);
    finish_estimator(&mut r, &est);
    r
}
