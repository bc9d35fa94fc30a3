//! Whole VTOL flights of the vehicle (not a test stack): the core's own modes, transitions and
//! AUTO fly the plant from the ground with full sensor noise (fixed seed), judged on the
//! plant's truth.
//!
//! - `vtol-stabilize`: QLOITER take-off to 40 m, STABILIZE (forward transition, cruise on the
//!   level sticks), MANUAL 3 s, STABILIZE, QLOITER (back transition, brake), QLAND.
//! - `vtol-mission`: the AUTO survey of gcs-scripts/missions/vtol-survey.plan: VTOL take-off,
//!   DO_VTOL_TRANSITION to FW, DO_CHANGE_SPEED 17 m/s, four fixed-wing waypoints 350-650 m
//!   apart, NAV_VTOL_LAND home.
//! - `vtol-auto-leg`: a QuadPlane mission as QGroundControl plans it, without any
//!   DO_VTOL_TRANSITION: NAV_VTOL_TAKEOFF to 40 m, one NAV_WAYPOINT 1.5 km north at 50 m,
//!   NAV_VTOL_LAND home. ArduPlane flies the waypoint on the wing (automatic forward transition)
//!   and the landing in hover (back transition one stopping distance out); so must the core.
//! - `vtol-rtl`: take-off, GUIDED forward transition, cruise away 400 m (DO_REPOSITION), RTL:
//!   home at ALT_HOLD_RTL, back transition, vertical landing.
//! - `vtol-rc-loss`: FBWA cruise on RC, the receiver goes silent: RC failsafe RTL, home.
//! - `vtol-gps-loss`: GUIDED loiter in FW, the GPS goes silent: position lost, back transition
//!   and QLAND where it is (baro height only).
//! - `vtol-gps-loss-hover`: GUIDED hover reposition at Q_LOIT_SPEED, the GPS goes silent:
//!   QLAND, braking and descending on the rotor-drag velocity; drift and touchdown bounded.
//! - `vtol-trans-fail`: Q_TRANS_FAIL shorter than the acceleration takes: "Transition failed",
//!   rotors back up, QLAND (ArduPlane Q_TRANS_FAIL_ACT 0).
//! - `vtol-gcs-loss`: a ground station on link 0 (HEARTBEAT at 1 Hz, STATUSTEXT read back),
//!   GUIDED loiter in FW, the heartbeats stop: GCS failsafe RTL, home. Checks the transition
//!   texts as the ground station sees them.

use crate::report::Report;
use pacflyer_autopilot::actuators::{FRONT_RIGHT_MOTOR, REAR_MOTOR};
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::flight::{CommandError, Goto, LandedState, VtolState};
use pacflyer_autopilot::mission::MissionItem;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::time::Micros;
use pacflyer_plant::{GeoOrigin, SensorFault, SensorFaultKind, SimConfig};
use pacflyer_testkit::harness::{
    mission_item, rc_input, storage_with_mission, truth_pos, CoreStorage, GcsLink, Harness,
};

scenario_table! {
    |seed|
    "vtol-stabilize" => vtol_stabilize(seed),
    "vtol-mission" => vtol_mission(seed),
    "vtol-auto-leg" => vtol_auto_leg(seed),
    "vtol-rtl" => vtol_rtl(seed),
    "vtol-rc-loss" => vtol_rc_loss(seed),
    "vtol-gps-loss" => vtol_gps_loss(seed),
    "vtol-gps-loss-hover" => vtol_gps_loss_hover(seed),
    "vtol-trans-fail" => vtol_trans_fail(seed),
    "vtol-gcs-loss" => vtol_gcs_loss(seed),
    "vtol-imu-loss" => vtol_imu_loss(seed),
    "vtol-imu-stuck" => vtol_imu_stuck(seed),
    "vtol-compass-loss" => vtol_compass_loss(seed),
    "vtol-wind-limit" => vtol_wind_limit(seed),
}

/// Stall speed of the plant, m/s (plant/MODEL.md: lowest attached-flow trimmed glide).
pub const STALL_M_S: f64 = 13.0;

/// A flight with the VTOL-state edges timed and truth figures collected.
pub struct Flight {
    pub h: Harness,
    pub vtol: Vec<(f64, VtolState)>,
    /// Lowest truth altitude (m above the start) during each transition, and overall.
    pub trans_min_alt_m: Vec<(VtolState, f64, f64)>,
    /// A ground station on link 0 (the vehicle's texts reach it as STATUSTEXT).
    pub gcs: Option<GcsLink>,
    /// `PACFLYER_TRACE`: print the state every this many microseconds (0: never; the
    /// variable's value is the rate in Hz, 1 when it is not a number).
    trace_us: u64,
}

impl Flight {
    pub fn new(seed: u64) -> Flight {
        Self::with_harness(Harness::new(SimConfig { seed, ..SimConfig::default() }))
    }

    pub fn with_harness(h: Harness) -> Flight {
        Flight {
            h,
            vtol: vec![(0.0, VtolState::Mc)],
            trans_min_alt_m: Vec::new(),
            gcs: None,
            trace_us: std::env::var("PACFLYER_TRACE")
                .map_or(0, |v| 1_000_000 / v.parse::<u64>().unwrap_or(1).clamp(1, 1000)),
        }
    }

    pub fn alt_m(&self) -> f64 {
        -self.h.truth().position_ned_m[2]
    }

    fn step(&mut self) {
        self.h.step();
        if let Some(g) = self.gcs.as_mut() {
            g.step(&mut self.h);
        }
        let t = self.h.time_s();
        let st = self.h.core.vehicle().vtol_state();
        let alt = self.alt_m();
        if self.vtol.last().map(|v| v.1) != Some(st) {
            self.vtol.push((t, st));
            if matches!(st, VtolState::TransitionToFw | VtolState::TransitionToMc) {
                self.trans_min_alt_m.push((st, alt, alt));
            }
        }
        if matches!(st, VtolState::TransitionToFw | VtolState::TransitionToMc) {
            if let Some(last) = self.trans_min_alt_m.last_mut() {
                last.2 = last.2.min(alt);
            }
        }
        if self.trace_us > 0 && self.h.sim.time_us() % self.trace_us == 0 {
            let tr = self.h.truth();
            let v = self.h.core.vehicle();
            let o = self.h.core.actuators().0;
            eprintln!(
                "t {t:6.1} {:?} {:?} V {:5.1} ned {:7.1} {:7.1} {:6.1} rpy {:5.1} {:5.1} {:6.1} out {:.2} {:.2} {:.2} {:.2} a {:.2} e {:.2} r {:.2} wp {:.0} vg {:5.2} {:5.2} est rp {:5.1} {:5.1} v {:5.2} {:5.2} bias {:5.3} {:5.3} eas {:5.1} est d {:5.2} vd {:5.2} gnd {}{}",
                v.mode(), v.vtol_state(), tr.airspeed_m_s, tr.position_ned_m[0],
                tr.position_ned_m[1], -tr.position_ned_m[2], tr.euler_rad[0].to_degrees(),
                tr.euler_rad[1].to_degrees(), tr.euler_rad[2].to_degrees(), o[0], o[1], o[2],
                o[4], o[5], o[6], o[7], v.status().nav.wp_dist_m,
                tr.velocity_ned_m_s[0], tr.velocity_ned_m_s[1],
                v.estimate().euler_rad.x.to_degrees(),
                v.estimate().euler_rad.y.to_degrees(),
                v.estimate().vel_ned_m_s.x, v.estimate().vel_ned_m_s.y,
                v.estimator().attitude_filter().gyro_bias().x.to_degrees(),
                v.estimator().attitude_filter().gyro_bias().y.to_degrees(),
                v.estimate().airspeed_m_s,
                v.estimate().pos_ned_m.z,
                v.estimate().vel_ned_m_s.z,
                u8::from(tr.on_ground),
                if v.estimate().health.has(pacflyer_autopilot::estimation::Health::AIRSPEED_SYNTHETIC) { " synthetic" } else { "" },
            );
        }
    }

    /// Step until `done` (true) or `timeout_s` (false), calling `each` after every step.
    pub fn until(
        &mut self,
        timeout_s: f64,
        mut each: impl FnMut(&Flight),
        mut done: impl FnMut(&Flight) -> bool,
    ) -> bool {
        let end = self.h.time_s() + timeout_s;
        while self.h.time_s() < end {
            self.step();
            each(self);
            if done(self) {
                return true;
            }
        }
        false
    }

    pub fn fly(&mut self, secs: f64, each: impl FnMut(&Flight)) {
        self.until(secs, each, |_| false);
    }

    /// Duration of the first `from -> to` VTOL-state pair after `after_s`.
    pub fn state_duration(&self, from: VtolState, to: VtolState, after_s: f64) -> Option<f64> {
        let i = self.vtol.iter().position(|v| v.0 >= after_s && v.1 == from)?;
        let j = self.vtol[i..].iter().position(|v| v.1 == to)? + i;
        Some(self.vtol[j].0 - self.vtol[i].0)
    }

    /// Converged, then the vehicle in `mode`, armed and climbing to `alt_m`; true when the
    /// take-off completed.
    pub fn take_off(&mut self, mode: FlightMode, alt_m: f32) -> bool {
        if !self.until(30.0, |_| {}, |f| f.h.core.vehicle().status().prearm_ok) {
            return false;
        }
        let now = self.h.now();
        let v = self.h.core.vehicle_mut();
        if v.request_mode(now, mode).is_err() || v.request_arm(now, false).is_err() {
            return false;
        }
        if v.request_takeoff(now, alt_m).is_err() {
            return false;
        }
        self.until(60.0, |_| {}, |f| f.h.core.vehicle().landed_state() == LandedState::InAir)
    }

    /// Converged, then armed in GUIDED and switched to AUTO (an unattended mission start),
    /// each step a requirement of `r`.
    pub fn start_auto(&mut self, r: &mut Report) {
        r.require("converged", self.until(30.0, |_| {}, |f| f.h.core.vehicle().status().prearm_ok));
        let now = self.h.now();
        let v = self.h.core.vehicle_mut();
        r.require("armed", v.request_mode(now, FlightMode::Guided).is_ok());
        r.require("armed", v.request_arm(now, false).is_ok());
        r.require("AUTO", v.request_mode(now, FlightMode::Auto).is_ok());
    }

    /// Land in QLAND (from where it is); true when disarmed on the ground.
    pub fn land(&mut self, timeout_s: f64) -> bool {
        self.until(timeout_s, |_| {}, |f| !f.h.core.vehicle().armed())
    }

    /// GUIDED take-off to 40 m, then the forward transition asked for: each required in `r`.
    pub fn take_off_and_transition(&mut self, r: &mut Report) {
        r.require("took off", self.take_off(FlightMode::Guided, 40.0));
        let now = self.h.now();
        r.require("transition", self.h.core.vehicle_mut().request_transition(now, true).is_ok());
    }

    /// Fly until the VTOL state is `state`; false if it was not within `timeout_s`.
    pub fn until_vtol_state(&mut self, state: VtolState, timeout_s: f64) -> bool {
        self.until(timeout_s, |_| {}, |f| f.h.core.vehicle().vtol_state() == state)
    }

    /// Fly until the mode is `mode`; false if it was not within `timeout_s`.
    pub fn until_mode(&mut self, mode: FlightMode, timeout_s: f64) -> bool {
        self.until(timeout_s, |_| {}, |f| f.h.core.vehicle().mode() == mode)
    }

    pub fn mode(&mut self, m: FlightMode) -> bool {
        let now = self.h.now();
        self.h.core.vehicle_mut().request_mode(now, m).is_ok()
    }

    /// The stick value the core reads from a channel at `us` (RC_DEADZONE taken out of the
    /// travel).
    pub fn stick_of(&self, us: u16) -> f64 {
        let dz = self.h.core.params().get(pacflyer_autopilot::params::ParamId::RC_DEADZONE) as f64;
        let v = (us as f64 - 1500.0) / 500.0;
        v.signum() * ((v.abs() - dz) / (1.0 - dz)).max(0.0)
    }

    /// Seconds from `after_s` to the first STATUSTEXT `text` at or after it (plant time);
    /// infinite if it never came (or there is no ground station).
    pub fn said_after(&self, text: &str, after_s: f64) -> f64 {
        let texts = self.gcs.as_ref().map_or(&[][..], |g| &g.texts[..]);
        texts
            .iter()
            .find(|t| t.1 == text && t.0 >= after_s)
            .map_or(f64::INFINITY, |t| t.0 - after_s)
    }

    pub fn horizontal_m(&self, ne: (f64, f64)) -> f64 {
        let p = truth_pos(&self.h.truth());
        (p.x as f64 - ne.0).hypot(p.y as f64 - ne.1)
    }

    /// Set the transition figures: durations, altitude lost below the start of each.
    pub fn report_transitions(&self, r: &mut Report) {
        if let Some(d) = self.state_duration(VtolState::TransitionToFw, VtolState::Fw, 0.0) {
            r.at_most("forward_transition_s", d, 15.0);
        } else {
            r.require("forward transition done", false);
        }
        if let Some(d) = self.state_duration(VtolState::TransitionToMc, VtolState::Mc, 0.0) {
            r.at_most("back_transition_s", d, 10.0);
        } else {
            r.require("back transition done", false);
        }
        let loss = |want: VtolState| {
            self.trans_min_alt_m
                .iter()
                .filter(|e| e.0 == want)
                .map(|e| e.1 - e.2)
                .fold(f64::NAN, f64::max)
        };
        r.at_most("forward_alt_loss_m", loss(VtolState::TransitionToFw), 5.0);
        r.at_most("back_alt_loss_m", loss(VtolState::TransitionToMc), 5.0);
    }
}

/// Landing error on truth, and the part the controller owns: the estimate's distance from the
/// point (the rest is the GPS/estimator error after minutes of flight).
///
/// `point`: the landing point as the core knows it (lat, lon deg): the mission's point, or
/// `None` for the core's home (set where it armed, from the estimate then). Truth allows the
/// plant's GPS error twice (at arming and at landing; 30 s correlated, a few metres each).
fn landing_errors(r: &mut Report, f: &Flight, truth_ne: (f64, f64), point: Option<(f64, f64)>) {
    let e = f.h.estimate();
    let origin = f.h.sim.config().origin;
    let est = ne_of(&origin, e.lat_e7 as f64 * 1e-7, e.lon_e7 as f64 * 1e-7);
    let point = point.unwrap_or_else(|| {
        let h = f.h.core.vehicle().home().expect("home");
        (h.lat_e7 as f64 * 1e-7, h.lon_e7 as f64 * 1e-7)
    });
    let target = ne_of(&origin, point.0, point.1);
    r.at_most("landing_error_m", f.horizontal_m(truth_ne), 8.0);
    // QRTL lands within its 2 m radius of home (QRTL_LAND_RADIUS_M in autopilot/src/flight/hover.rs).
    r.at_most("landing_error_estimate_m", (est.0 - target.0).hypot(est.1 - target.1), 2.0);
}

/// Touchdown figures on truth: the speeds when the vehicle disarmed (a controlled vertical
/// landing, not an arrival).
fn touchdown(r: &mut Report, f: &Flight) {
    let v = f.h.truth().velocity_ned_m_s;
    r.at_most("touchdown_horizontal_m_s", v[0].hypot(v[1]), 1.0);
    touchdown_tilt(r, f);
}

/// The truth's tilt (the larger of roll and pitch) when the vehicle disarmed.
fn touchdown_tilt(r: &mut Report, f: &Flight) {
    let t = f.h.truth();
    r.at_most(
        "touchdown_tilt_deg",
        t.euler_rad[0].abs().max(t.euler_rad[1].abs()).to_degrees(),
        15.0,
    );
}

/// North/east (m) of a lat/lon in the plant's frame (the origin's local tangent plane).
pub fn ne_of(origin: &GeoOrigin, lat: f64, lon: f64) -> (f64, f64) {
    let n = (lat - origin.lat_deg).to_radians() * 6_378_137.0;
    let e = (lon - origin.lon_deg).to_radians() * 6_378_137.0 * origin.lat_deg.to_radians().cos();
    (n, e)
}

/// vtol-stabilize: QLOITER take-off to 40 m, STABILIZE with centred sticks (no RC: level
/// wings, half throttle) for 30 s, QLOITER (back transition), QLAND.
pub fn vtol_stabilize(seed: u64) -> Report {
    let mut r = Report::new("vtol-stabilize");
    let mut f = Flight::new(seed);
    r.require("took off", f.take_off(FlightMode::QLoiter, 40.0));
    f.fly(3.0, |_| {});
    let alt0 = f.alt_m();
    r.require("STABILIZE accepted", f.mode(FlightMode::Stabilize));
    let t0 = f.h.time_s();
    let in_fw = f.until_vtol_state(VtolState::Fw, 30.0);
    r.require("in FW", in_fw);
    let (mut v_min, mut alt_min) = (f64::MAX, f64::MAX);
    f.fly(30.0, |f| {
        let t = f.h.truth();
        v_min = v_min.min(t.airspeed_m_s);
        alt_min = alt_min.min(-t.position_ned_m[2]);
    });
    r.set("fw_transition_s", f.h.time_s() - t0 - 30.0);
    r.at_least("cruise_min_airspeed_m_s", v_min, STALL_M_S);
    r.set("cruise_min_alt_m", alt_min);
    r.set("cruise_alt_change_m", alt_min - alt0);
    // MANUAL for 3 s (centred sticks: surfaces neutral, half throttle), STABILIZE catches it.
    r.require("MANUAL accepted", f.mode(FlightMode::Manual));
    let mut manual_min_v = f64::MAX;
    f.fly(3.0, |f| manual_min_v = manual_min_v.min(f.h.truth().airspeed_m_s));
    r.at_least("manual_min_airspeed_m_s", manual_min_v, STALL_M_S);
    r.require("still FW", f.h.core.vehicle().vtol_state() == VtolState::Fw);
    r.require("STABILIZE again", f.mode(FlightMode::Stabilize));
    f.fly(10.0, |_| {});
    r.require("QLOITER accepted", f.mode(FlightMode::QLoiter));
    let t1 = f.h.time_s();
    let slow = f.until(
        40.0,
        |_| {},
        |f| {
            let v = f.h.truth().velocity_ned_m_s;
            f.h.core.vehicle().vtol_state() == VtolState::Mc && v[0].hypot(v[1]) < 1.0
        },
    );
    r.require("stopped in hover", slow);
    r.set("stop_s", f.h.time_s() - t1);
    f.fly(5.0, |_| {});
    r.require("QLAND accepted", f.mode(FlightMode::QLand));
    r.require("landed and disarmed", f.land(90.0));
    r.require("on the ground", f.h.truth().on_ground);
    f.report_transitions(&mut r);
    r
}

/// The AUTO survey (gcs-scripts/missions/vtol-survey.plan), home first: (command, lat, lon,
/// alt above home, param1).
/// A 350 m x 650 m box north-east-south-west of home at 50 m.
pub const SURVEY: [(u16, f64, f64, f32, f32, f32); 9] = [
    (16, 47.3977, 8.5456, 0.0, 0.0, 0.0),
    (84, 47.3977, 8.5456, 40.0, 0.0, 0.0),
    (3000, 0.0, 0.0, 0.0, 4.0, 0.0),
    (178, 0.0, 0.0, 0.0, 0.0, SURVEY_AIRSPEED_M_S),
    (16, 47.4008476, 8.5456, 50.0, 0.0, 0.0),
    (16, 47.4008476, 8.550245, 50.0, 0.0, 0.0),
    (16, 47.3950021, 8.550245, 50.0, 0.0, 0.0),
    (16, 47.3950021, 8.5456, 50.0, 0.0, 0.0),
    (85, 47.3977, 8.5456, 0.0, 0.0, 0.0),
];

/// The survey's DO_CHANGE_SPEED airspeed, m/s.
pub const SURVEY_AIRSPEED_M_S: f32 = 17.0;

/// Storage holding `items` (command, lat, lon, alt above home, param1, param2) as the stored
/// mission, item `seq` at index `seq`.
pub(crate) fn storage_with(items: &[(u16, f64, f64, f32, f32, f32)]) -> CoreStorage {
    let items: Vec<MissionItem> = items
        .iter()
        .enumerate()
        .map(|(seq, &(command, lat, lon, alt, p1, p2))| {
            mission_item(seq as u16, command, (lat, lon), alt, p1, p2)
        })
        .collect();
    storage_with_mission(&items)
}

/// Window of the airspeed mean that vtol-mission judges against the stall, s. A gust changes
/// the wing's angle of attack and lift for as long as it lasts; one shorter than the aircraft's
/// response (its pitch and sink settle in about a second) costs a few centimetres of height,
/// not the flight, while a stall is the airspeed staying low. In still air the mean and the
/// instantaneous airspeed differ by hundredths (the speed changes slowly); in 1.5 m/s of
/// turbulence the instantaneous truth dips 1-2 m/s in the gusts and said "stall" at 12.1-12.6
/// m/s on seeds where the 1 s mean stayed above 13.
pub const STALL_MEAN_S: f64 = 1.0;

/// vtol-mission's bound on the mean leg airspeed's error in still air, m/s. In turbulence the
/// bound adds the gusts' RMS: the energy controller holds height and the airspeed's mean
/// drifts with the gusts it cannot follow (the survey at 0 m/s wind with 1.5 m/s RMS: 17.3-18.4
/// m/s), which is where a flight in gusts wants to be, above the asked speed, not below it.
pub const LEG_AIRSPEED_ERROR_M_S: f64 = 1.0;

/// Running mean over the last `n` samples; `push` returns it once the window is full.
pub struct MeanWindow {
    buf: std::collections::VecDeque<f64>,
    sum: f64,
    n: usize,
}

impl MeanWindow {
    pub fn new(n: usize) -> Self {
        MeanWindow {
            buf: std::collections::VecDeque::with_capacity(n.max(1)),
            sum: 0.0,
            n: n.max(1),
        }
    }

    pub fn push(&mut self, x: f64) -> Option<f64> {
        self.buf.push_back(x);
        self.sum += x;
        if self.buf.len() > self.n {
            self.sum -= self.buf.pop_front().unwrap_or(0.0);
        }
        (self.buf.len() == self.n).then(|| self.sum / self.n as f64)
    }

    pub fn clear(&mut self) {
        self.buf.clear();
        self.sum = 0.0;
    }
}

/// vtol-mission: the survey in AUTO, unattended, from arming to the disarm on the ground.
pub fn vtol_mission(seed: u64) -> Report {
    let mut r = Report::new("vtol-mission");
    let mut h = Harness::new(SimConfig { seed, ..SimConfig::default() });
    h.core = Autopilot::new(storage_with(&SURVEY), Micros(h.sim.time_us()));
    let origin = h.sim.config().origin;
    let mut f = Flight::with_harness(h);
    f.start_auto(&mut r);
    let t0 = f.h.time_s();
    let wps: Vec<(f64, f64)> = SURVEY[4..8].iter().map(|w| ne_of(&origin, w.1, w.2)).collect();
    let mut closest = vec![f64::MAX; wps.len()];
    let mut order = Vec::new();
    let mut v_min_fw = f64::MAX;
    let mut v_window = MeanWindow::new((STALL_MEAN_S / f.h.step_s).round() as usize);
    let (mut v_sum, mut v_n) = (0.0, 0u32);
    let done = f.until(
        600.0,
        |f| {
            let p = truth_pos(&f.h.truth());
            for (c, w) in closest.iter_mut().zip(&wps) {
                *c = c.min((p.x as f64 - w.0).hypot(p.y as f64 - w.1));
            }
            let cur = f.h.core.vehicle().mission_current();
            if order.last() != Some(&cur) {
                order.push(cur);
            }
            if f.h.core.vehicle().vtol_state() == VtolState::Fw {
                if let Some(m) = v_window.push(f.h.truth().airspeed_m_s) {
                    v_min_fw = v_min_fw.min(m);
                }
                // Legs after the first waypoint: the speed has settled on DO_CHANGE_SPEED's.
                if cur >= 5 {
                    v_sum += f.h.estimate().airspeed_m_s as f64;
                    v_n += 1;
                }
            } else {
                v_window.clear();
            }
        },
        |f| !f.h.core.vehicle().armed(),
    );
    r.require("mission ended disarmed", done);
    r.set("mission_s", f.h.time_s() - t0);
    order.retain(|&s| SURVEY[s as usize].0 < 100);
    r.require("items flown in order", order == vec![1, 4, 5, 6, 7, 8]);
    let radius = f.h.core.params().get(pacflyer_autopilot::params::ParamId::WP_RADIUS) as f64;
    for (i, c) in closest.iter().enumerate() {
        // Passed within WP_RADIUS by the estimate (or overflown): truth adds its error.
        r.at_most(&format!("wp{}_pass_m", i + 1), *c, radius + 10.0);
    }
    // The lowest STALL_MEAN_S mean of the truth airspeed on the wing (see STALL_MEAN_S).
    r.at_least("fw_min_airspeed_m_s", v_min_fw, STALL_M_S);
    let v_mean = v_sum / v_n.max(1) as f64;
    r.set("leg_mean_airspeed_m_s", v_mean);
    let turbulence = f.h.sim.config().turbulence.map_or(0.0, |t| t.intensity_m_s);
    r.at_most(
        "leg_airspeed_error_m_s",
        (v_mean - SURVEY_AIRSPEED_M_S as f64).abs(),
        LEG_AIRSPEED_ERROR_M_S + turbulence,
    );
    let home = ne_of(&origin, SURVEY[8].1, SURVEY[8].2);
    landing_errors(&mut r, &f, home, Some((SURVEY[8].1, SURVEY[8].2)));
    touchdown(&mut r, &f);
    r.require("on the ground", f.h.truth().on_ground);
    f.report_transitions(&mut r);
    r
}

/// vtol-auto-leg's mission, home first: (command, lat, lon, alt above home, param1, param2).
/// The waypoint is 1500 m north of home (0.013475 deg of latitude on the 6378137 m sphere the
/// core's origin uses).
pub const AUTO_LEG: [(u16, f64, f64, f32, f32, f32); 4] = [
    (16, 47.3977, 8.5456, 0.0, 0.0, 0.0),
    (84, 47.3977, 8.5456, 40.0, 0.0, 0.0),
    (16, 47.411175, 8.5456, 50.0, 0.0, 0.0),
    (85, 47.3977, 8.5456, 0.0, 0.0, 0.0),
];

/// vtol-auto-leg's bound on the truth's pitch-rate rms on the straight leg, deg/s (still air,
/// sensor noise only), and the same at the board's outer rate (`BOARD_OUTER_HZ`).
const LEG_PITCH_RATE_RMS_DEG_S: f64 = 0.7;
const LEG_PITCH_RATE_RMS_BOARD_DEG_S: f64 = 1.3;

/// vtol-auto-leg: the leg is flown in FW at AIRSPEED_CRUISE, the landing in hover.
pub fn vtol_auto_leg(seed: u64) -> Report {
    let mut r = Report::new("vtol-auto-leg");
    let mut h = Harness::new(SimConfig { seed, ..SimConfig::default() });
    h.core = Autopilot::new(storage_with(&AUTO_LEG), Micros(h.sim.time_us()));
    let origin = h.sim.config().origin;
    let cruise_m_s =
        h.core.params().get(pacflyer_autopilot::params::ParamId::AIRSPEED_CRUISE) as f64;
    let mut f = Flight::with_harness(h);
    f.start_auto(&mut r);
    let t0 = f.h.time_s();
    let wp = ne_of(&origin, AUTO_LEG[2].1, AUTO_LEG[2].2);
    let mut closest = f64::MAX;
    let mut state_at_closest = VtolState::Mc;
    let mut order = Vec::new();
    // On the waypoint's item: seconds in each VTOL state, and the airspeed (estimate, EAS as
    // AIRSPEED_CRUISE) once in FW and 300 m along the leg (the speed has settled after the
    // transition's climb to the leg's height).
    let (mut leg_mc_s, mut leg_fw_s) = (0.0, 0.0);
    let (mut v_sum, mut v_n, mut v_min_fw) = (0.0, 0u32, f64::MAX);
    // On the same stretch, short of the waypoint's turn: the truth's pitch rate and elevator,
    // the straight leg's steadiness (sums and sums of squares).
    let (mut q_sq, mut elev_sum, mut elev_sq) = (0.0, 0.0, 0.0);
    // On the landing item, below 10 m above home: the highest ground speed and the VTOL state.
    let (mut low_gs_max, mut low_fw) = (0.0f64, false);
    let dt = f.h.step_s;
    let done = f.until(
        600.0,
        |f| {
            let t = f.h.truth();
            let p = truth_pos(&t);
            let d = (p.x as f64 - wp.0).hypot(p.y as f64 - wp.1);
            let st = f.h.core.vehicle().vtol_state();
            let cur = f.h.core.vehicle().mission_current();
            if cur == 2 && d < closest {
                closest = d;
                state_at_closest = st;
            }
            if order.last() != Some(&cur) {
                order.push(cur);
            }
            if cur == 2 {
                match st {
                    VtolState::Mc => leg_mc_s += dt,
                    VtolState::Fw => {
                        leg_fw_s += dt;
                        v_min_fw = v_min_fw.min(t.airspeed_m_s);
                        if p.x > 300.0 && p.x < 1300.0 {
                            v_sum += f.h.estimate().airspeed_m_s as f64;
                            v_n += 1;
                            q_sq += t.rates_body_rad_s[1].to_degrees().powi(2);
                            elev_sum += t.surfaces_rad[1].to_degrees();
                            elev_sq += t.surfaces_rad[1].to_degrees().powi(2);
                        }
                    }
                    _ => {}
                }
            }
            if cur == 3 && f.alt_m() < 10.0 {
                low_gs_max = low_gs_max.max(t.velocity_ned_m_s[0].hypot(t.velocity_ned_m_s[1]));
                low_fw |= st != VtolState::Mc;
            }
        },
        |f| !f.h.core.vehicle().armed(),
    );
    r.require("mission ended disarmed", done);
    r.set("mission_s", f.h.time_s() - t0);
    r.require("items flown in order", order == vec![1, 2, 3]);
    // ArduPlane: no hover leg; the transition starts as the waypoint loads.
    r.at_most("leg_hover_s", leg_mc_s, 1.0);
    r.at_least("leg_fw_s", leg_fw_s, 60.0);
    r.require("over the waypoint in FW", state_at_closest == VtolState::Fw);
    let radius = f.h.core.params().get(pacflyer_autopilot::params::ParamId::WP_RADIUS) as f64;
    r.at_most("wp_pass_m", closest, radius + 10.0);
    r.at_least("fw_min_airspeed_m_s", v_min_fw, STALL_M_S);
    let v_mean = v_sum / v_n.max(1) as f64;
    r.set("leg_mean_airspeed_m_s", v_mean);
    r.at_most("leg_airspeed_error_m_s", (v_mean - cruise_m_s).abs(), 1.0);
    let n = v_n.max(1) as f64;
    // The pitch's steadiness on the leg. With the baro taken at the sensor's noise on the wing,
    // the climb-rate estimate fed that noise into the pitch reference: 0.9-1.1 deg/s here,
    // 1.8-2.3 at the board's 10 Hz outer rate, where the reference moves in 100 ms steps
    // (`estimation::BARO_NSE_WING_FACTOR`); 0.47-0.52 and 0.9-1.1 now.
    let board_rate = f.h.core.params().get(pacflyer_autopilot::params::ParamId::SCHED_OUTER_HZ)
        < pacflyer_autopilot::params::BOARD_OUTER_HZ + 1.0;
    let q_rms_max =
        if board_rate { LEG_PITCH_RATE_RMS_BOARD_DEG_S } else { LEG_PITCH_RATE_RMS_DEG_S };
    r.at_most("leg_pitch_rate_rms_deg_s", (q_sq / n).sqrt(), q_rms_max);
    let elev_mean = elev_sum / n;
    r.set("leg_elevator_sd_deg", (elev_sq / n - elev_mean * elev_mean).max(0.0).sqrt());
    r.require("landing descent in hover", !low_fw);
    r.at_most("landing_low_ground_speed_m_s", low_gs_max, 2.0);
    let home = ne_of(&origin, AUTO_LEG[3].1, AUTO_LEG[3].2);
    landing_errors(&mut r, &f, home, Some((AUTO_LEG[3].1, AUTO_LEG[3].2)));
    touchdown(&mut r, &f);
    r.require("landed in hover", f.h.core.vehicle().vtol_state() == VtolState::Mc);
    r.require("on the ground", f.h.truth().on_ground);
    f.report_transitions(&mut r);
    r
}

/// vtol-rtl: GUIDED take-off to 40 m, DO_REPOSITION in hover (30 m east, 45 m), DO_VTOL_TRANSITION
/// to FW, DO_REPOSITION 400 m north at 60 m (FW loiter there), then RTL from cruise: home at
/// ALT_HOLD_RTL, back transition, land.
pub fn vtol_rtl(seed: u64) -> Report {
    let mut r = Report::new("vtol-rtl");
    let mut f = Flight::new(seed);
    let origin = f.h.sim.config().origin;
    r.require("took off", f.take_off(FlightMode::Guided, 40.0));
    // DO_REPOSITION in hover: 30 m east (lon + 30 m / 75.35 km per deg at 47.4 deg), 45 m.
    let east = Goto { lat_e7: 473_977_000, lon_e7: 85_459_981, alt_m: 45.0, alt_relative: true };
    let now = f.h.now();
    r.require("hover reposition accepted", f.h.core.vehicle_mut().request_goto(now, &east).is_ok());
    let east_ne = ne_of(&origin, 47.3977, 8.5459981);
    // Reached in the navigation frame: the estimate within 1 m of the point and its height.
    let there = f.until(
        40.0,
        |_| {},
        |f| {
            let e = f.h.estimate();
            let p = ne_of(&origin, e.lat_e7 as f64 * 1e-7, e.lon_e7 as f64 * 1e-7);
            let d = (p.0 - east_ne.0).hypot(p.1 - east_ne.1);
            d < 1.0 && (e.alt_rel_m as f64 - 45.0).abs() < 1.0
        },
    );
    r.require("hover reposition reached (navigation frame)", there);
    r.set("hover_reposition_truth_m", f.horizontal_m(east_ne));
    let now = f.h.now();
    r.require("transition accepted", f.h.core.vehicle_mut().request_transition(now, true).is_ok());
    let again = f.h.core.vehicle_mut().request_transition(now, false);
    r.require("in transition: refused", again == Err(CommandError::InTransition));
    let far = Goto { lat_e7: 474_013_000, lon_e7: 85_456_000, alt_m: 60.0, alt_relative: true };
    r.require("in FW", f.until_vtol_state(VtolState::Fw, 30.0));
    let now = f.h.now();
    r.require("reposition accepted", f.h.core.vehicle_mut().request_goto(now, &far).is_ok());
    let far_ne = ne_of(&origin, 47.4013, 8.5456);
    r.require("out there", f.until(90.0, |_| {}, |f| f.horizontal_m(far_ne) < 150.0));
    let now = f.h.now();
    r.require("RTL accepted", f.h.core.vehicle_mut().request_rtl(now).is_ok());
    r.require("RTL in FW", f.h.core.vehicle().mode() == FlightMode::Rtl);
    let home = ne_of(&origin, 47.3977, 8.5456);
    let mut alt_max: f64 = 0.0;
    r.require(
        "landed",
        f.until(240.0, |f| alt_max = alt_max.max(f.alt_m()), |f| !f.h.core.vehicle().armed()),
    );
    r.set("rtl_max_alt_m", alt_max);
    landing_errors(&mut r, &f, home, None);
    r.require("on the ground", f.h.truth().on_ground);
    f.report_transitions(&mut r);
    r
}

/// vtol-rc-loss: QLOITER take-off on RC (sticks centred), FBWA cruise, then the receiver
/// goes silent: after FS_LONG_TIMEOUT the RC failsafe flies RTL (FW), back transition near
/// home, QRTL landing.
pub fn vtol_rc_loss(seed: u64) -> Report {
    let mut r = Report::new("vtol-rc-loss");
    let mut f = Flight::new(seed);
    let origin = f.h.sim.config().origin;
    f.h.rc = Some(rc_input(1500, 1500, 1000, 1500));
    r.require("took off", {
        let ok = f.until(30.0, |_| {}, |f| f.h.core.vehicle().status().prearm_ok);
        let now = f.h.now();
        let v = f.h.core.vehicle_mut();
        ok && v.request_mode(now, FlightMode::QLoiter).is_ok()
            && v.request_arm(now, false).is_ok()
            && v.request_takeoff(now, 40.0).is_ok()
    });
    // Throttle centred: hold the height in QLOITER, half throttle in STABILIZE.
    f.h.rc = Some(rc_input(1500, 1500, 1500, 1500));
    r.require(
        "in the air",
        f.until(60.0, |_| {}, |f| f.h.core.vehicle().landed_state() == LandedState::InAir),
    );
    r.require("FBWA", f.mode(FlightMode::Fbwa));
    r.require("in FW", f.until_vtol_state(VtolState::Fw, 30.0));
    f.fly(10.0, |_| {});
    let far = f.horizontal_m(ne_of(&origin, 47.3977, 8.5456));
    r.set("distance_at_loss_m", far);
    f.h.rc = None;
    let t_loss = f.h.time_s();
    let rtl = f.until_mode(FlightMode::Rtl, 10.0);
    r.require("RC failsafe: RTL", rtl);
    r.set("failsafe_after_s", f.h.time_s() - t_loss);
    r.require("landed", f.land(240.0));
    landing_errors(&mut r, &f, ne_of(&origin, 47.3977, 8.5456), None);
    r.require("on the ground", f.h.truth().on_ground);
    f.report_transitions(&mut r);
    r
}

/// vtol-gps-loss: GUIDED take-off, forward transition, FW loiter; then the GPS goes silent:
/// "Position lost: QLAND", back transition (braking on the airspeed), vertical landing.
pub fn vtol_gps_loss(seed: u64) -> Report {
    let mut r = Report::new("vtol-gps-loss");
    let mut f = Flight::new(seed);
    f.take_off_and_transition(&mut r);
    r.require("in FW", f.until_vtol_state(VtolState::Fw, 30.0));
    f.fly(10.0, |_| {});
    f.h.gps_silent = true;
    let t_loss = f.h.time_s();
    let qland = f.until_mode(FlightMode::QLand, 20.0);
    r.require("QLAND on position loss", qland);
    r.set("position_lost_after_s", f.h.time_s() - t_loss);
    let mut peak_roll: f64 = 0.0;
    let mut track = GpsLossTrack::default();
    let landed = f.until(
        180.0,
        |f| {
            peak_roll = peak_roll.max(f.h.truth().euler_rad[0].to_degrees().abs());
            track.step(f);
        },
        |f| !f.h.core.vehicle().armed(),
    );
    r.require("landed and disarmed", landed);
    r.at_most("peak_roll_deg", peak_roll, 45.0);
    gps_loss_touchdown(&mut r, &f, &track);
    r.require("on the ground", f.h.truth().on_ground);
    f.report_transitions(&mut r);
    r
}

/// vtol-gps-loss-hover: GUIDED take-off to 30 m, DO_REPOSITION 150 m east in hover; at full
/// hover speed the GPS goes silent: "Position lost: QLAND", the hover brakes from the last
/// GPS-aided velocity on the dead reckoning the rotor-drag velocity corrects, and descends on
/// it.
pub fn vtol_gps_loss_hover(seed: u64) -> Report {
    let mut r = Report::new("vtol-gps-loss-hover");
    let mut f = Flight::new(seed);
    r.require("took off", f.take_off(FlightMode::Guided, 30.0));
    // 150 m east (75.35 km per degree of longitude at 47.4 deg).
    let east = Goto { lat_e7: 473_977_000, lon_e7: 85_475_907, alt_m: 30.0, alt_relative: true };
    let now = f.h.now();
    r.require("reposition accepted", f.h.core.vehicle_mut().request_goto(now, &east).is_ok());
    f.fly(15.0, |_| {});
    let v = f.h.truth().velocity_ned_m_s;
    r.set("speed_at_loss_m_s", v[0].hypot(v[1]));
    let t = truth_pos(&f.h.truth());
    let at_loss = (t.x as f64, t.y as f64);
    f.h.gps_silent = true;
    let t_loss = f.h.time_s();
    let qland = f.until_mode(FlightMode::QLand, 5.0);
    r.require("QLAND on position loss", qland);
    r.set("position_lost_after_s", f.h.time_s() - t_loss);
    let mut track = GpsLossTrack::default();
    let landed = f.until(120.0, |f| track.step(f), |f| !f.h.core.vehicle().armed());
    r.require("landed and disarmed", landed);
    gps_loss_touchdown(&mut r, &f, &track);
    // The brake from 5 m/s and the descent's drift after it (seeds 1-20: 3.1-10.1 m).
    r.at_most("drift_from_loss_m", f.horizontal_m(at_loss), GPS_LOSS_HOVER_DRIFT_M);
    r.require("on the ground", f.h.truth().on_ground);
    r
}

/// vtol-compass-loss's script: plant time at which a 0.3 gauss field (a wire carrying about
/// 7.5 A 5 cm from the compass) adds itself to the compass's body x, for good; the take-off
/// to 30 m is done well before.
const COMPASS_INTERFERED_AT_S: f64 = 60.0;
/// Its bounds: QLAND within the check's 0.5 s, the health timeout's 0.5 s and a medium step;
/// the touchdown as with GPS (`touchdown`); the touchdown point within 1 m of that of the same
/// flight (same seed: the same GPS error) with the compass working and QLAND asked for at the
/// same moment (assumed: what a heading held on the gyros for the 30 s descent may add).
const COMPASS_QLAND_S: f64 = 1.5;
const COMPASS_LANDING_SHIFT_M: f64 = 1.0;

/// One vtol-compass-loss flight: GUIDED at 30 m, then from `COMPASS_INTERFERED_AT_S` either
/// the interference (the failsafe's QLAND) or, with `interfere` false, QLAND asked for by the
/// ground `qland_after_s` later. Returns the flight landed (or timed out), the time QLAND
/// came, and the north/east where it was then.
fn compass_case(
    r: &mut Report,
    seed: u64,
    interfere: bool,
    qland_after_s: f64,
) -> (Flight, Option<f64>, (f64, f64)) {
    let fault = SensorFault {
        start_s: COMPASS_INTERFERED_AT_S,
        duration_s: f64::INFINITY,
        kind: SensorFaultKind::MagInterference { field_gauss: [0.3, 0.0, 0.0] },
    };
    let faults = if interfere { vec![fault] } else { Vec::new() };
    let cfg = SimConfig { seed, sensor_faults: faults, ..SimConfig::default() };
    let mut f = Flight::with_harness(Harness::new(cfg));
    f.gcs = Some(GcsLink::new());
    r.require("took off", f.take_off(FlightMode::Guided, 30.0));
    r.require("in the hover before the fault", f.h.time_s() < COMPASS_INTERFERED_AT_S - 10.0);
    f.fly(COMPASS_INTERFERED_AT_S - f.h.time_s(), |_| {});
    let t = truth_pos(&f.h.truth());
    let at_loss = (t.x as f64, t.y as f64);
    if !interfere {
        f.fly(qland_after_s, |_| {});
        r.require("QLAND accepted", f.mode(FlightMode::QLand));
    }
    let qland = f.until_mode(FlightMode::QLand, 5.0);
    let qland_at = qland.then(|| f.h.time_s() - COMPASS_INTERFERED_AT_S);
    let landed = f.until(120.0, |_| {}, |f| !f.h.core.vehicle().armed());
    r.require("landed and disarmed", landed);
    r.require("on the ground", f.h.truth().on_ground);
    (f, qland_at, at_loss)
}

/// vtol-compass-loss: hovering in GUIDED at 30 m, the compass reads an interfering field: the
/// core stops using it, says so and lands where it is (QLAND, "Compass lost: QLAND"), as
/// close to where the same flight lands with a good compass as the gyro-held heading allows.
pub fn vtol_compass_loss(seed: u64) -> Report {
    let mut r = Report::new("vtol-compass-loss");
    let (f, qland_at, at_loss) = compass_case(&mut r, seed, true, 0.0);
    r.require("QLAND on compass loss", qland_at.is_some());
    let qland_after_s = qland_at.unwrap_or(f64::INFINITY);
    r.at_most("qland_after_s", qland_after_s, COMPASS_QLAND_S);
    touchdown(&mut r, &f);
    r.set("drift_from_loss_m", f.horizontal_m(at_loss));
    let yaw_err = (f.h.estimate().euler_rad.z as f64 - f.h.truth().euler_rad[2]).to_degrees();
    r.set("yaw_err_at_touchdown_deg", (yaw_err + 180.0).rem_euclid(360.0) - 180.0);
    let said = |what: &str| f.said_after(what, COMPASS_INTERFERED_AT_S).is_finite();
    r.require("\"Compass unhealthy\" said", said("Compass unhealthy"));
    r.require("\"Compass lost: QLAND\" said", said("Compass lost: QLAND"));
    if qland_after_s.is_finite() {
        let (plain, _, _) = compass_case(&mut r, seed, false, qland_after_s);
        let p = truth_pos(&plain.h.truth());
        r.at_most(
            "landing_shift_m",
            f.horizontal_m((p.x as f64, p.y as f64)),
            COMPASS_LANDING_SHIFT_M,
        );
    }
    r
}

/// vtol-wind-limit's wind: 12 m/s from the east, across a take-off heading north: more than
/// the hover can hold (autopilot/src/failsafe/hover_limit.rs).
const WIND_LIMIT_WIND_M_S: f64 = 12.0;
/// Its bounds: announced and landing within 100 s of the take-off command (the failsafe's
/// 69 s of saturation and the climb before it), down within 40 m of the take-off point
/// (assumed: the drift while it tried, against the 1.2 km the vehicle drifted in ten minutes
/// without the failsafe), touchdown below 2 m/s and upright.
const WIND_LIMIT_DECIDED_S: f64 = 100.0;
const WIND_LIMIT_DRIFT_M: f64 = 40.0;

/// vtol-wind-limit: GUIDED take-off to 40 m in a 12 m/s cross wind: the climb stalls with the
/// motors saturated; the vehicle says so and lands where it is instead of drifting away.
pub fn vtol_wind_limit(seed: u64) -> Report {
    let mut r = Report::new("vtol-wind-limit");
    let cfg = SimConfig {
        seed,
        wind: pacflyer_plant::Wind { steady_ned_m_s: [0.0, -WIND_LIMIT_WIND_M_S, 0.0] },
        ..SimConfig::default()
    };
    let mut f = Flight::with_harness(Harness::new(cfg));
    f.gcs = Some(GcsLink::new());
    let prearm = f.until(30.0, |_| {}, |f| f.h.core.vehicle().status().prearm_ok);
    r.require("pre-arm checks pass", prearm);
    let (now, t0) = (f.h.now(), f.h.time_s());
    let v = f.h.core.vehicle_mut();
    // Not `take_off`: whether the climb reaches 40 m at all in this wind is not the question.
    let started = v.request_mode(now, FlightMode::Guided).is_ok()
        && v.request_arm(now, false).is_ok()
        && v.request_takeoff(now, 40.0).is_ok();
    r.require("take-off started", started);
    let qland = f.until_mode(FlightMode::QLand, WIND_LIMIT_DECIDED_S);
    r.require("QLAND at the hover's limit", qland);
    let said = f.said_after("Hover at its thrust limit (wind?): QLAND", t0);
    r.at_most("decided_after_s", said, WIND_LIMIT_DECIDED_S);
    let mut contact = None;
    let landed =
        f.until(120.0, |f| first_contact(f, &mut contact), |f| !f.h.core.vehicle().armed());
    r.require("landed and disarmed", landed);
    r.require("on the ground", f.h.truth().on_ground);
    r.at_most("drift_m", f.horizontal_m((0.0, 0.0)), WIND_LIMIT_DRIFT_M);
    let v = contact.unwrap_or(f.h.truth().velocity_ned_m_s);
    r.at_most("contact_speed_m_s", (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(), 2.0);
    touchdown_tilt(&mut r, &f);
    r
}

/// How long the IMU stays silent in vtol-imu-loss, s: a bus or sensor stall that ends.
const IMU_STALL_S: f64 = 1.0;

/// After the IMU's return: the largest tilt, deg (assumed: well short of a flip), and the
/// largest rise over the tilt the vehicle carries in from the gap, deg: the hover's own tilt
/// limit (Q_ANGLE_MAX, 30 deg). The tilt at the return is the fall's (3-25 deg over seeds
/// 1-40 of both IMU scenarios) and no controller chose it; what the recovery adds on top is
/// the controller's, flying on an attitude that is still converging.
const IMU_RECOVERY_TILT_DEG: f64 = 45.0;
const IMU_RECOVERY_TILT_RISE_DEG: f64 = 30.0;

/// vtol-imu-loss: hovering in GUIDED at 60 m, the IMU goes silent for 1 s, then comes back.
/// The core notices within its IMU_LOST_US (0.1 s), stops the motors with a CRITICAL text
/// (no attitude to fly on), and when the samples return it flies again from cleared loops,
/// the attitude converging again and the climb out held to 1.1 g for 3 s
/// (autopilot/src/flight/tasks.rs `imu_failsafe`): back to a level hover at its target
/// height, armed, in GUIDED.
pub fn vtol_imu_loss(seed: u64) -> Report {
    imu_outage("vtol-imu-loss", seed, false)
}

/// When the IMU of vtol-imu-stuck sticks, s (plant time; the take-off to 60 m takes about 40).
const IMU_STUCK_AT_S: f64 = 60.0;

/// vtol-imu-stuck: as vtol-imu-loss, but the IMU keeps sending its last sample unchanged for
/// 1 s (the plant's imu_stuck fault): the core must see that repeated samples carry no
/// information and take the same failsafe as for a silent IMU.
pub fn vtol_imu_stuck(seed: u64) -> Report {
    imu_outage("vtol-imu-stuck", seed, true)
}

fn imu_outage(name: &str, seed: u64, stuck: bool) -> Report {
    let mut r = Report::new(name);
    let faults = if stuck {
        vec![SensorFault {
            start_s: IMU_STUCK_AT_S,
            duration_s: IMU_STALL_S,
            kind: SensorFaultKind::ImuStuck,
        }]
    } else {
        Vec::new()
    };
    let cfg = SimConfig { seed, sensor_faults: faults, ..SimConfig::default() };
    let mut f = Flight::with_harness(Harness::new(cfg));
    f.gcs = Some(GcsLink::new());
    r.require("took off", f.take_off(FlightMode::Guided, 60.0));
    f.fly(5.0, |_| {});
    if stuck {
        r.require("in the hover before the fault", f.h.time_s() < IMU_STUCK_AT_S);
        f.fly(IMU_STUCK_AT_S - f.h.time_s(), |_| {});
    }
    let alt0 = f.alt_m();
    let t_loss = f.h.time_s();
    f.h.imu_silent = !stuck;
    let mut motors_off_at = None;
    f.fly(IMU_STALL_S, |f| {
        let o = f.h.core.actuators().0;
        if motors_off_at.is_none() && o[FRONT_RIGHT_MOTOR] == 0.0 && o[REAR_MOTOR] == 0.0 {
            motors_off_at = Some(f.h.time_s());
        }
    });
    f.h.imu_silent = false;
    let t_back = f.h.time_s();
    let tilt_deg = |f: &Flight| {
        let t = f.h.truth();
        t.euler_rad[0].abs().max(t.euler_rad[1].abs()).to_degrees()
    };
    let tilt_back = tilt_deg(&f);
    r.set("tilt_at_return_deg", tilt_back);
    let (mut low, mut tilt_max): (f64, f64) = (f64::INFINITY, 0.0);
    let mut held_at = None;
    f.fly(20.0, |f| {
        let t = f.h.truth();
        low = low.min(f.alt_m());
        tilt_max = tilt_max.max(tilt_deg(f));
        let v = t.velocity_ned_m_s;
        let still = v[0].hypot(v[1]) < 1.0 && v[2].abs() < 0.5;
        if held_at.is_none() && still && (f.alt_m() - alt0).abs() < 2.0 {
            held_at = Some(f.h.time_s());
        }
    });
    let lost_after_s = f.said_after("IMU lost: motors off", t_loss);
    r.require("IMU loss announced", lost_after_s.is_finite());
    // Noticed within IMU_LOST_US and one fast step.
    r.at_most("noticed_after_s", lost_after_s, 0.12);
    r.at_most("motors_off_after_s", motors_off_at.map_or(f64::INFINITY, |t| t - t_loss), 0.12);
    r.require(
        "IMU return announced",
        f.said_after("IMU back: control resumed", t_loss).is_finite(),
    );
    r.set("height_lost_m", alt0 - low);
    r.require("never reached the ground", low > 10.0);
    r.at_most("tilt_after_return_deg", tilt_max, IMU_RECOVERY_TILT_DEG);
    r.at_most("tilt_rise_after_return_deg", tilt_max - tilt_back, IMU_RECOVERY_TILT_RISE_DEG);
    r.at_most("hover_again_after_s", held_at.map_or(f64::INFINITY, |t| t - t_back), 15.0);
    r.require(
        "armed, in GUIDED",
        f.h.core.vehicle().armed() && f.h.core.vehicle().mode() == FlightMode::Guided,
    );
    r
}

/// The truth velocity (NED) at the first ground contact (the gear's feet touching).
fn first_contact(f: &Flight, at: &mut Option<[f64; 3]>) {
    let t = f.h.truth();
    if at.is_none() && t.on_ground {
        *at = Some(t.velocity_ned_m_s);
    }
}

/// The GPS-loss landings' targets (issue 11): touchdown at 2 m/s at most (truth, horizontal,
/// first contact), upright (at the disarm; the vehicle rests on its gear at 1.9 deg), and
/// the drift after the brake at most `GPS_LOSS_DRIFT_PER_MIN_M` per minute of descent. Without
/// GPS the hover's velocity is the rotor-drag one (autopilot/src/estimation/mod.rs
/// `drag_aiding`). Measured over seeds 1-20 (still air, as these scenarios fly): cruise
/// 0.01-0.16 m/s, 0.3-1.9 deg, 1.2-4.9 m in the 32-35 s after the brake (2.2-9.1 m/min);
/// hover 0.01-0.29 m/s, 1.4-1.9 deg, 0.3-7.3 m in 26-27 s (0.8-16.7 m/min), 3.1-10.1 m
/// from the loss; docs/scenarios.md "GPS loss: rotor-drag velocity".
const GPS_LOSS_TOUCHDOWN_M_S: f64 = 2.0;
const GPS_LOSS_TILT_DEG: f64 = 5.0;
const GPS_LOSS_DRIFT_PER_MIN_M: f64 = 20.0;
/// vtol-gps-loss-hover: the whole way from the loss at 5 m/s to the touchdown, m.
const GPS_LOSS_HOVER_DRIFT_M: f64 = 15.0;
/// Truth ground speed below which the vehicle counts as stopped after the loss (the brake
/// done), m/s (assumed).
const GPS_LOSS_STOPPED_M_S: f64 = 0.5;

/// What a GPS-loss landing is judged by: where and when the brake ended (truth speed under
/// `GPS_LOSS_STOPPED_M_S` for the first time), and the first ground contact's velocity,
/// position and time.
#[derive(Default)]
struct GpsLossTrack {
    stopped: Option<(f64, (f64, f64))>,
    contact: Option<([f64; 3], (f64, f64), f64)>,
}

impl GpsLossTrack {
    fn step(&mut self, f: &Flight) {
        let t = f.h.truth();
        let p = truth_pos(&t);
        let ne = (p.x as f64, p.y as f64);
        let v = t.velocity_ned_m_s;
        let airborne = f.h.core.vehicle().vtol_state() == VtolState::Mc && !t.on_ground;
        if self.stopped.is_none() && airborne && v[0].hypot(v[1]) < GPS_LOSS_STOPPED_M_S {
            self.stopped = Some((f.h.time_s(), ne));
        }
        if self.contact.is_none() && t.on_ground {
            self.contact = Some((v, ne, f.h.time_s()));
        }
    }
}

/// Touchdown after a GPS loss against the targets above (plant truth at the first contact,
/// tilt at the disarm), and the drift from the end of the brake to the contact per minute
/// of that descent.
fn gps_loss_touchdown(r: &mut Report, f: &Flight, track: &GpsLossTrack) {
    let t = f.h.truth();
    r.require("ground contact seen", track.contact.is_some());
    r.require("stopped after the loss", track.stopped.is_some());
    let (v, at, t_contact) = track.contact.unwrap_or((t.velocity_ned_m_s, (0.0, 0.0), 0.0));
    r.at_most("touchdown_horizontal_m_s", v[0].hypot(v[1]), GPS_LOSS_TOUCHDOWN_M_S);
    r.at_most("touchdown_vertical_m_s", v[2].abs(), 1.5);
    r.at_most(
        "touchdown_tilt_deg",
        t.euler_rad[0].abs().max(t.euler_rad[1].abs()).to_degrees(),
        GPS_LOSS_TILT_DEG,
    );
    if let Some((t_stop, ne)) = track.stopped {
        let drift = (at.0 - ne.0).hypot(at.1 - ne.1);
        let minutes = ((t_contact - t_stop) / 60.0).max(1.0 / 60.0);
        r.set("descent_after_brake_s", t_contact - t_stop);
        r.set("drift_after_brake_m", drift);
        r.at_most("drift_per_min_m", drift / minutes, GPS_LOSS_DRIFT_PER_MIN_M);
    }
}

/// vtol-trans-fail: Q_TRANS_FAIL = 2 s (the airspeed needs about 4 s to reach AIRSPEED_MIN):
/// STABILIZE from QLOITER, the transition times out, the rotors tilt back, QLAND lands.
pub fn vtol_trans_fail(seed: u64) -> Report {
    use pacflyer_autopilot::params::ParamId as P;
    let mut r = Report::new("vtol-trans-fail");
    let mut f = Flight::new(seed);
    f.h.core.params_mut().set(P::Q_TRANS_FAIL, 2.0).expect("in range");
    r.require("took off", f.take_off(FlightMode::QLoiter, 30.0));
    let alt0 = f.alt_m();
    r.require("STABILIZE", f.mode(FlightMode::Stabilize));
    let t0 = f.h.time_s();
    let failed = f.until_mode(FlightMode::QLand, 10.0);
    r.require("QLAND after the failed transition", failed);
    r.set("failed_after_s", f.h.time_s() - t0);
    r.require("back in MC", f.h.core.vehicle().vtol_state() == VtolState::Mc);
    r.require("never FW", f.vtol.iter().all(|v| v.1 != VtolState::Fw));
    let mut tilt_up_at = None;
    let mut peak_pitch: f64 = 0.0;
    let landed = f.until(
        90.0,
        |f| {
            if f.alt_m() > 10.0 {
                peak_pitch = peak_pitch.max(f.h.truth().euler_rad[1].to_degrees().abs());
            }
            if tilt_up_at.is_none() && f.h.core.actuators().0[4] == 0.0 {
                tilt_up_at = Some(f.h.time_s());
            }
        },
        |f| !f.h.core.vehicle().armed(),
    );
    r.require("rotors back up", tilt_up_at.is_some());
    r.require("landed and disarmed", landed);
    touchdown(&mut r, &f);
    r.set("alt_at_start_m", alt0);
    // The QLAND descent starts at once: judged above 10 m, the climb-out of the failure.
    r.set("peak_pitch_deg", peak_pitch);
    r.require("controlled (pitch < 35 deg)", peak_pitch < 35.0);
    r.require("on the ground", f.h.truth().on_ground);
    r
}

/// vtol-gcs-loss: FS_GCS_ENABL 1, a ground station's heartbeats on link 0; GUIDED take-off,
/// DO_VTOL_TRANSITION to FW, loiter; the heartbeats stop: after FS_GCS_TIMEOUT the GCS failsafe
/// flies RTL (FW), back transition near home, QRTL landing. The STATUSTEXTs the ground station
/// received must tell each step.
pub fn vtol_gcs_loss(seed: u64) -> Report {
    use pacflyer_autopilot::params::ParamId as P;
    let mut r = Report::new("vtol-gcs-loss");
    let mut f = Flight::new(seed);
    let origin = f.h.sim.config().origin;
    f.h.core.params_mut().set(P::FS_GCS_ENABL, 1.0).expect("in range");
    f.gcs = Some(GcsLink::new());
    f.take_off_and_transition(&mut r);
    r.require("in FW", f.until_vtol_state(VtolState::Fw, 30.0));
    f.fly(15.0, |_| {});
    r.require("still GUIDED", f.h.core.vehicle().mode() == FlightMode::Guided);
    if let Some(g) = f.gcs.as_mut() {
        g.heartbeat = false;
    }
    let t_loss = f.h.time_s();
    let rtl = f.until_mode(FlightMode::Rtl, 10.0);
    r.require("GCS failsafe: RTL", rtl);
    r.set("failsafe_after_s", f.h.time_s() - t_loss);
    r.require("landed", f.land(240.0));
    landing_errors(&mut r, &f, ne_of(&origin, 47.3977, 8.5456), None);
    touchdown(&mut r, &f);
    let texts: Vec<String> =
        f.gcs.as_ref().map_or(Vec::new(), |g| g.texts.iter().map(|t| t.1.clone()).collect());
    for want in [
        "Transition started",
        "Transition airspeed reached",
        "Transition done",
        "GCS failsafe: RTL",
        "Mode RTL",
        "Back transition started",
        "Back transition done",
        "Mode QRTL",
        "Land complete",
    ] {
        r.require(&format!("STATUSTEXT {want:?}"), texts.iter().any(|t| t == want));
    }
    f.report_transitions(&mut r);
    r
}
