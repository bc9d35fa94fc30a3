//! The in-process flight harness: the autopilot core flies the plant library in one process,
//! deterministically (same seed, same flight) and as fast as the CPU allows.
//!
//! One `step`: the plant advances `step_s` holding the core's last actuator commands; its
//! sensor outputs are converted to the core's sample types and handed in at the plant's time;
//! then the core's due tasks run. The core never sees the truth; the harness reads it only to
//! measure errors.

use crate::station::{independent, GroundStation};
use pacflyer_autopilot::autopilot::{region, Autopilot};
use pacflyer_autopilot::estimation::NavEstimate;
use pacflyer_autopilot::math::{Quat, Vec3};
use pacflyer_autopilot::mavlink::consts::{mav_autopilot, mav_type};
use pacflyer_autopilot::mavlink::messages::{MavMessage, HEARTBEAT_DATA};
use pacflyer_autopilot::mission::store::ListKind;
use pacflyer_autopilot::mission::{MissionItem, MissionStore};
use pacflyer_autopilot::sensors::{
    AirspeedSample, BaroSample, GpsFix, GpsFixType, ImuSample, MagSample, RcInput,
};
use pacflyer_autopilot::storage::{RamStorage, Storage};
use pacflyer_autopilot::time::Micros;
use pacflyer_plant::{
    Airframe, Disturbance, GpsOut, SimConfig, Simulation, StepOutput, TruthState, Turbulence,
};
use std::cell::{Cell, RefCell};

thread_local! {
    /// Simulated microseconds all harnesses of this thread have stepped (the scenario
    /// runner's speed figure: simulated seconds per wall second). Per thread, so a campaign's
    /// workers do not share one counter's cache line every step.
    static SIMULATED_US: Cell<u64> = const { Cell::new(0) };
}

thread_local! {
    /// Health bits any harness of this thread has seen since the last
    /// [`take_health_seen`], and the gyro check's largest judged correction (rad): tests of
    /// normal flights assert the IMU fault checks stayed quiet.
    static HEALTH_SEEN: Cell<(u32, f32)> = const { Cell::new((0, 0.0)) };
}

/// The health bits (OR) every harness of this thread has seen, and the largest correction
/// the gyro check judged (rad), since the last call; resets both.
pub fn take_health_seen() -> (u32, f32) {
    HEALTH_SEEN.with(|c| c.replace((0, 0.0)))
}

/// Simulated seconds stepped by every harness on this thread so far.
pub fn simulated_s_total() -> f64 {
    SIMULATED_US.with(|c| c.get()) as f64 * 1e-6
}

/// Turbulence length scale for a `Variation`'s intensity (m): the plant process's default for
/// `--turbulence I` (plant/src/server/options.rs).
pub const VARIATION_TURBULENCE_SCALE_M: f64 = 100.0;

/// A GPS outage: the receiver's fixes are dropped for `duration_s` from `start_s` (plant time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpsOutage {
    pub start_s: f64,
    pub duration_s: f64,
}

/// How a campaign varies a scenario's flight, on top of what the scenario sets itself: every
/// harness built on this thread while it is in force (`with_variation`) takes it, so each
/// scenario is varied the same way without its own code knowing about campaigns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Variation {
    /// Steady horizontal wind (m/s), added to the scenario's own.
    pub wind_speed_m_s: f64,
    /// Where the wind blows from (deg, clockwise from north, as a weather report gives it).
    pub wind_from_deg: f64,
    /// Dryden turbulence RMS (m/s) at `VARIATION_TURBULENCE_SCALE_M`; 0 leaves the scenario's.
    pub turbulence_m_s: f64,
    /// Added to the airframe's mass (kg; the inertia is kept).
    pub mass_delta_kg: f64,
    /// CoG moved forward (x) and down (z) in body axes (m): the rotor hubs, wing, tail and gear
    /// are then that much further from it the other way.
    pub cog_offset_m: [f64; 2],
    /// Battery charge at the start (0..1); None keeps the airframe file's.
    pub battery_charge: Option<f64>,
    /// Core parameters (index in the one table, value) set before the first step, after the
    /// scenario's own settings: the campaign's value is the one flown.
    pub params: Vec<(usize, f32)>,
    /// Force/torque pulses added to the scenario's (plant time).
    pub pulses: Vec<Disturbance>,
    pub gps_outages: Vec<GpsOutage>,
}

impl Variation {
    /// The steady wind as the air's velocity in NED (m/s): blowing *from* `wind_from_deg`.
    pub fn wind_ned_m_s(&self) -> [f64; 3] {
        let to = (self.wind_from_deg + 180.0).to_radians();
        [self.wind_speed_m_s * to.cos(), self.wind_speed_m_s * to.sin(), 0.0]
    }

    fn apply(&self, af: &mut Airframe, config: &mut SimConfig) {
        let w = self.wind_ned_m_s();
        for (c, wi) in config.wind.steady_ned_m_s.iter_mut().zip(w) {
            *c += wi;
        }
        if self.turbulence_m_s > 0.0 {
            config.turbulence = Some(Turbulence {
                intensity_m_s: self.turbulence_m_s,
                scale_m: VARIATION_TURBULENCE_SCALE_M,
            });
        }
        config.disturbances.extend_from_slice(&self.pulses);
        af.mass.mass_kg += self.mass_delta_kg;
        let [dx, dz] = self.cog_offset_m;
        af.mass.cog_m[0] += dx;
        af.mass.cog_m[2] += dz;
        af.geometry.l_f_m -= dx;
        af.geometry.l_b_m += dx;
        af.geometry.rotor_dz_m -= dz;
        if let Some(c) = self.battery_charge {
            af.battery.initial_charge = c;
        }
    }

    fn gps_out_at(&self, t_s: f64) -> bool {
        self.gps_outages.iter().any(|o| t_s >= o.start_s && t_s < o.start_s + o.duration_s)
    }
}

/// What every harness of one run measured, whatever the scenario reports: summed over the
/// harnesses the run built (on this thread).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunStats {
    pub simulated_s: f64,
    /// Energy drawn from the battery (Wh).
    pub energy_used_wh: f64,
    /// Speed (m/s, truth, 3-D) at the last ground contact after being airborne, if any.
    pub touchdown_speed_m_s: Option<f64>,
    /// Its vertical part (m/s, down positive).
    pub touchdown_sink_m_s: Option<f64>,
}

/// One sample of a traced flight (`with_trace`): truth, the core's attitude estimate and its
/// actuator commands, in the plant's NED frame and time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceRow {
    /// Which harness of the run (0 = the first one built while tracing).
    pub harness: u32,
    pub t_s: f64,
    /// Roll, pitch, yaw (deg, truth).
    pub euler_deg: [f64; 3],
    /// Roll, pitch, yaw (deg, the core's estimate).
    pub est_euler_deg: [f64; 3],
    /// Body rates p, q, r (deg/s, truth).
    pub rates_deg_s: [f64; 3],
    pub pos_ned_m: [f64; 3],
    pub vel_ned_m_s: [f64; 3],
    /// True airspeed (m/s).
    pub airspeed_m_s: f64,
    /// The scenario's disturbance torque in force now (N m, body axes).
    pub disturbance_nm: [f64; 3],
    /// The core's actuator commands.
    pub actuators: [f32; 8],
    /// The core's flight mode (ArduPlane's number).
    pub mode: u32,
}

/// A traced run: rows every `every_s` of each harness's time, and the scenarios' marks
/// (`Harness::mark`: harness, time s, name), e.g. where a thesis figure's time axis starts.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub every_s: f64,
    pub rows: Vec<TraceRow>,
    pub marks: Vec<(u32, f64, &'static str)>,
    harnesses: u32,
}

impl Trace {
    /// The first mark named `name`: (harness, time s).
    pub fn mark(&self, name: &str) -> Option<(u32, f64)> {
        self.marks.iter().find(|m| m.2 == name).map(|m| (m.0, m.1))
    }

    /// The rows of `harness` with `from_s <= t < to_s`.
    pub fn window(&self, harness: u32, from_s: f64, to_s: f64) -> Vec<TraceRow> {
        self.rows
            .iter()
            .filter(|r| r.harness == harness && r.t_s >= from_s - 1e-9 && r.t_s < to_s)
            .copied()
            .collect()
    }
}

thread_local! {
    static TRACE: RefCell<Option<Trace>> = const { RefCell::new(None) };
}

/// Run `f` with every harness it builds on this thread recording a [`TraceRow`] every
/// `every_s` (plant time); the trace comes back beside its result. Off (the default), the
/// harness records nothing and pays one thread-local read per step.
pub fn with_trace<T>(every_s: f64, f: impl FnOnce() -> T) -> (T, Trace) {
    struct Reset;
    impl Drop for Reset {
        fn drop(&mut self) {
            TRACE.with(|c| *c.borrow_mut() = None);
        }
    }
    TRACE.with(|c| *c.borrow_mut() = Some(Trace { every_s, ..Trace::default() }));
    let reset = Reset;
    let out = f();
    let trace = TRACE.with(|c| c.borrow_mut().take()).unwrap_or_default();
    drop(reset);
    (out, trace)
}

thread_local! {
    static VARIATION: RefCell<Option<Variation>> = const { RefCell::new(None) };
    static RUN_STATS: RefCell<RunStats> = RefCell::new(RunStats::default());
}

/// Run `f` with `v` applied to every harness it builds on this thread; the stats of those
/// harnesses come back beside its result (taken when each harness is dropped).
pub fn with_variation<T>(v: &Variation, f: impl FnOnce() -> T) -> (T, RunStats) {
    struct Reset;
    impl Drop for Reset {
        fn drop(&mut self) {
            VARIATION.with(|c| *c.borrow_mut() = None);
        }
    }
    VARIATION.with(|c| *c.borrow_mut() = Some(v.clone()));
    RUN_STATS.with(|s| *s.borrow_mut() = RunStats::default());
    let _reset = Reset;
    let out = f();
    (out, RUN_STATS.with(|s| *s.borrow()))
}

/// EEPROM-sized parameter storage (the ATmega2560 has 4 KB).
pub type CoreStorage = RamStorage<4096>;
pub type Core = Autopilot<CoreStorage>;

/// Default harness step: 2 ms (500 Hz IMU samples, one physics step at the plant's default
/// 500 Hz).
pub const DEFAULT_STEP_S: f64 = 0.002;
/// RC frames are sent at 50 Hz (a PPM receiver's frame rate).
const RC_PERIOD_US: u64 = 20_000;

/// Convert plant GPS output to the core's fix (degrees -> 1e-7 degrees, m -> mm).
pub fn gps_fix(g: &GpsOut) -> GpsFix {
    GpsFix {
        fix: match g.fix_type {
            3.. => GpsFixType::Fix3d,
            2 => GpsFixType::Fix2d,
            _ => GpsFixType::NoFix,
        },
        lat_e7: (g.lat_deg * 1e7).round() as i32,
        lon_e7: (g.lon_deg * 1e7).round() as i32,
        alt_msl_mm: (g.alt_msl_m * 1e3).round() as i32,
        vel_ned_m_s: g.vel_ned_m_s.map(|v| v as f32),
        h_acc_m: g.eph_m as f32,
        v_acc_m: g.epv_m as f32,
        satellites: g.satellites,
    }
}

/// RC input with the four sticks (us) and the rest centred.
pub fn rc_input(roll_us: u16, pitch_us: u16, throttle_us: u16, yaw_us: u16) -> RcInput {
    let mut rc = RcInput { channels_us: [1500; 16], count: 8 };
    rc.channels_us[..4].copy_from_slice(&[roll_us, pitch_us, throttle_us, yaw_us]);
    rc
}

pub struct Harness {
    pub sim: Simulation,
    pub core: Core,
    pub step_s: f64,
    /// RC frames to send (None: no receiver at all).
    pub rc: Option<RcInput>,
    /// The GPS receiver is silent (its fixes are dropped: a GPS outage).
    pub gps_silent: bool,
    /// The IMU is silent (its samples are dropped: a dead sensor or bus).
    pub imu_silent: bool,
    next_rc_us: u64,
    last: StepOutput,
    /// The campaign's variation in force when this harness was built.
    variation: Option<Variation>,
    /// Parameters still to set at the first step (the variation's).
    params_pending: bool,
    was_airborne: bool,
    touchdown: Option<(f64, f64)>,
    /// This harness's number in the trace in force when it was built (None: not traced).
    trace_id: Option<u32>,
    next_trace_us: u64,
}

impl Harness {
    /// The PacFlyer airframe with `config`; core parameters at their defaults.
    pub fn new(config: SimConfig) -> Harness {
        Self::with_airframe(Airframe::pacflyer(), config)
    }

    pub fn with_airframe(mut airframe: Airframe, mut config: SimConfig) -> Harness {
        let variation = VARIATION.with(|c| c.borrow().clone());
        if let Some(v) = &variation {
            v.apply(&mut airframe, &mut config);
        }
        let sim = Simulation::new(airframe, config);
        let core = Autopilot::new(CoreStorage::new(), Micros(sim.time_us()));
        let trace_id = TRACE.with(|c| {
            c.borrow_mut().as_mut().map(|t| {
                t.harnesses += 1;
                t.harnesses - 1
            })
        });
        Harness {
            sim,
            core,
            step_s: DEFAULT_STEP_S,
            rc: None,
            gps_silent: false,
            imu_silent: false,
            next_rc_us: 0,
            last: StepOutput::default(),
            params_pending: variation.as_ref().is_some_and(|v| !v.params.is_empty()),
            variation,
            was_airborne: false,
            touchdown: None,
            trace_id,
            next_trace_us: 0,
        }
    }

    /// Mark this moment in the trace in force (nothing when not traced): a report finds a
    /// figure's time axis by it.
    pub fn mark(&self, name: &'static str) {
        if let Some(id) = self.trace_id {
            let t = self.time_s();
            TRACE.with(|c| {
                if let Some(tr) = c.borrow_mut().as_mut() {
                    tr.marks.push((id, t, name));
                }
            });
        }
    }

    fn record_trace(&mut self, id: u32) {
        let now_us = self.sim.time_us();
        if now_us < self.next_trace_us {
            return;
        }
        let t = self.sim.truth();
        let e = self.core.vehicle().estimate();
        let t_s = self.time_s();
        let mut disturbance_nm = [0.0; 3];
        for d in &self.sim.config().disturbances {
            if t_s >= d.start_s && t_s < d.start_s + d.duration_s {
                for (a, b) in disturbance_nm.iter_mut().zip(d.torque_body_nm) {
                    *a += b;
                }
            }
        }
        let row = TraceRow {
            harness: id,
            t_s,
            euler_deg: t.euler_rad.map(f64::to_degrees),
            est_euler_deg: [e.euler_rad.x, e.euler_rad.y, e.euler_rad.z]
                .map(|a| (a as f64).to_degrees()),
            rates_deg_s: t.rates_body_rad_s.map(f64::to_degrees),
            pos_ned_m: t.position_ned_m,
            vel_ned_m_s: t.velocity_ned_m_s,
            airspeed_m_s: t.airspeed_m_s,
            disturbance_nm,
            actuators: self.core.actuators().0,
            mode: self.core.vehicle().mode().number(),
        };
        let every_us = TRACE.with(|c| {
            let mut c = c.borrow_mut();
            let tr = c.as_mut()?;
            tr.rows.push(row);
            Some((tr.every_s * 1e6).round() as u64)
        });
        match every_us {
            Some(dt) => self.next_trace_us = now_us + dt.max(1),
            None => self.trace_id = None,
        }
    }

    /// The variation's parameters, after whatever the scenario set (or the core it swapped in).
    fn apply_pending_params(&mut self) {
        self.params_pending = false;
        if let Some(v) = &self.variation {
            for &(i, value) in &v.params {
                // Checked against the table's range when the campaign was read.
                let _ = self.core.params_mut().set_index(i, value);
            }
        }
    }

    pub fn now(&self) -> Micros {
        Micros(self.sim.time_us())
    }

    pub fn time_s(&self) -> f64 {
        self.sim.time_us() as f64 * 1e-6
    }

    /// One plant step with the core's commands, then the sensors into the core and its tasks.
    pub fn step(&mut self) {
        let cmd = self.core.actuators().0;
        self.step_with(&cmd);
    }

    /// One plant step with the given commands (open-loop phases), the core still estimating.
    pub fn step_with(&mut self, cmd: &[f32; 8]) {
        if self.params_pending {
            self.apply_pending_params();
        }
        let before_us = self.sim.time_us();
        let mut out = self.sim.step(cmd, self.step_s);
        let stepped = self.sim.time_us() - before_us;
        SIMULATED_US.with(|c| c.set(c.get() + stepped));
        if let Some(v) = &self.variation {
            if v.gps_out_at(self.time_s()) {
                out.gps = None;
            }
            // Touchdown: the first step on the gear after flying (only in campaigns: it reads
            // the truth every step).
            let t = self.sim.truth();
            if t.on_ground && self.was_airborne {
                let vel = t.velocity_ned_m_s;
                let speed = (vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2]).sqrt();
                self.touchdown = Some((speed, vel[2]));
            }
            self.was_airborne = !t.on_ground;
        }
        if self.gps_silent {
            out.gps = None;
        }
        let now = self.now();
        let rc = match self.rc {
            Some(rc) if now.0 >= self.next_rc_us => {
                self.next_rc_us = now.0 + RC_PERIOD_US;
                Some(rc)
            }
            _ => None,
        };
        feed_core(&mut self.core, now, &out, rc.as_ref(), !self.imu_silent);
        self.last = out;
        if let Some(id) = self.trace_id {
            self.record_trace(id);
        }
        let est = self.core.vehicle().estimator();
        let (bits, peak) = (est.estimate().health.0, est.gyro_check().peak_judged_rad());
        HEALTH_SEEN.with(|c| {
            let (b, p) = c.get();
            c.set((b | bits, p.max(peak)));
        });
    }

    /// The sensor outputs of the last step.
    pub fn last_output(&self) -> &StepOutput {
        &self.last
    }

    /// Run for `seconds`, calling `each` after every step.
    pub fn run_for(&mut self, seconds: f64, mut each: impl FnMut(&mut Harness)) {
        let end = self.time_s() + seconds;
        while self.time_s() < end - 1e-9 {
            self.step();
            each(self);
        }
    }

    /// Step until `done` or `timeout_s`; true if `done` happened.
    pub fn run_until(
        &mut self,
        timeout_s: f64,
        mut each: impl FnMut(&mut Harness),
        mut done: impl FnMut(&Harness) -> bool,
    ) -> bool {
        let end = self.time_s() + timeout_s;
        while self.time_s() < end {
            self.step();
            each(self);
            if done(self) {
                return true;
            }
        }
        false
    }

    pub fn truth(&self) -> TruthState {
        self.sim.truth()
    }

    pub fn estimate(&self) -> &NavEstimate {
        self.core.vehicle().estimate()
    }

    /// Drain the core's status texts (printing them when `print`).
    pub fn drain_events(&mut self, print: bool) -> Vec<pacflyer_autopilot::flash::FlashStr> {
        let mut v = Vec::new();
        let t = self.time_s();
        while let Some(e) = self.core.vehicle_mut().poll_event() {
            if print {
                eprintln!("[{t:7.2} s] {:?}: {}", e.severity, e.text);
            }
            v.push(e.text);
        }
        v
    }
}

impl Drop for Harness {
    fn drop(&mut self) {
        if self.variation.is_none() {
            return;
        }
        let energy = self.sim.energy_used_wh();
        let sim_s = self.time_s();
        let td = self.touchdown;
        RUN_STATS.with(|s| {
            let mut s = s.borrow_mut();
            s.simulated_s += sim_s;
            s.energy_used_wh += energy;
            if let Some((speed, sink)) = td {
                s.touchdown_speed_m_s = Some(speed);
                s.touchdown_sink_m_s = Some(sink);
            }
        });
    }
}

/// A plant figure (f64) as the core's (f32).
trait Narrow {
    type Core;
    fn narrow(self) -> Self::Core;
}

impl Narrow for f64 {
    type Core = f32;
    fn narrow(self) -> f32 {
        self as f32
    }
}

impl<const N: usize> Narrow for [f64; N] {
    type Core = [f32; N];
    fn narrow(self) -> [f32; N] {
        self.map(|v| v as f32)
    }
}

/// Hand one plant step's sensor outputs to the core at `now` and run its due tasks: everything
/// the core does per step, in one non-inlined function so a profiler (`tests/bench/loop_cost.sh`,
/// callgrind `--toggle-collect`) can count the core's cost apart from the plant's. `imu`: the
/// IMU sample is delivered.
#[inline(never)]
pub fn feed_core(c: &mut Core, now: Micros, out: &StepOutput, rc: Option<&RcInput>, imu: bool) {
    // The core's sample of a plant output: the same fields, each narrowed to f32.
    macro_rules! narrowed {
        ($sample:ident { $($field:ident),* } from $out:expr) => {
            $sample { $($field: $out.$field.narrow()),* }
        };
    }
    if imu {
        c.handle_imu(now, &narrowed!(ImuSample { accel_m_s2, gyro_rad_s } from out.imu));
    }
    if let Some(b) = out.baro {
        c.handle_baro(now, &narrowed!(BaroSample { pressure_pa, temperature_c } from b));
    }
    if let Some(m) = out.mag {
        c.handle_mag(now, &narrowed!(MagSample { field_gauss } from m));
    }
    if let Some(a) = out.airspeed {
        let s = narrowed!(AirspeedSample { diff_pressure_pa, temperature_c } from a);
        c.handle_airspeed(now, &s);
    }
    if let Some(g) = out.gps {
        c.handle_gps(now, &gps_fix(&g));
    }
    if let Some(rc) = rc {
        c.handle_rc(now, rc);
    }
    c.update(now);
    c.set_output_pulses_from_commands();
}

/// Truth attitude as the core's quaternion type.
pub fn truth_quat(t: &TruthState) -> Quat {
    let q = t.attitude_quat;
    Quat::new(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32)
}

pub fn truth_pos(t: &TruthState) -> Vec3 {
    Vec3::new(t.position_ned_m[0] as f32, t.position_ned_m[1] as f32, t.position_ned_m[2] as f32)
}

/// One mission item as a ground station uploads it: `command` at (lat, lon) degrees and `alt_m`
/// (frame 3, relative to home; item 0, home, in frame 0), params 1 and 2.
pub fn mission_item(
    seq: u16,
    command: u16,
    lat_lon_deg: (f64, f64),
    alt_m: f32,
    p1: f32,
    p2: f32,
) -> MissionItem {
    MissionItem {
        seq,
        frame: if seq == 0 { 0 } else { 3 },
        command,
        autocontinue: true,
        param1: p1,
        param2: p2,
        x: (lat_lon_deg.0 * 1e7).round() as i32,
        y: (lat_lon_deg.1 * 1e7).round() as i32,
        z: alt_m,
        ..Default::default()
    }
}

/// Storage holding `items` as the stored mission (what an upload leaves behind), for a core
/// built with `Autopilot::new(storage_with_mission(..), ..)`.
pub fn storage_with_mission(items: &[MissionItem]) -> CoreStorage {
    storage_with_list(ListKind::Mission, items)
}

/// Storage holding `items` as the list `kind` (mission, fence or rally), each in the slot of
/// its `seq` (written in the order given).
pub fn storage_with_list(kind: ListKind, items: &[MissionItem]) -> CoreStorage {
    let mut storage = CoreStorage::new();
    let list_region = region(kind, storage.capacity());
    let mut store = MissionStore::load(&mut storage, list_region);
    let slots = store.begin_write(&mut storage, items.len() as u16).expect("list space");
    for item in items {
        store.write_item(&mut storage, &slots, item.seq, item).expect("list item");
    }
    store.commit(&mut storage, slots).expect("list commit");
    storage
}

/// The kit's ground station on a flight's clock (the plant's time: the harness steps, this
/// follows): on link 0, sends a HEARTBEAT every second as a ground station does (the GCS
/// failsafe watches it), reads the STATUSTEXTs (as the independent `mavlink` crate decodes
/// them).
pub struct GcsLink {
    /// Send a HEARTBEAT every second (false: the ground station is gone).
    pub heartbeat: bool,
    next_hb_us: u64,
    gs: GroundStation,
    /// STATUSTEXTs received: (time s, text).
    pub texts: Vec<(f64, String)>,
}

impl Default for GcsLink {
    fn default() -> Self {
        Self::new()
    }
}

impl GcsLink {
    /// System 255 = SYSID_MYGCS's default: the heartbeat the GCS failsafe watches.
    pub fn new() -> Self {
        GcsLink { heartbeat: true, next_hb_us: 0, gs: GroundStation::new(0), texts: Vec::new() }
    }

    /// Call after each harness step: the heartbeat when due, then every frame the core sent.
    pub fn step(&mut self, h: &mut Harness) {
        let now = h.now();
        if self.heartbeat && now.0 >= self.next_hb_us {
            self.next_hb_us = now.0 + 1_000_000;
            let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: mav_type::GCS,
                autopilot: mav_autopilot::INVALID,
                ..HEARTBEAT_DATA::DEFAULT
            });
            self.gs.send(&mut h.core, now, &hb);
        }
        for f in self.gs.drain(&mut h.core) {
            if let Some(independent::MavMessage::STATUSTEXT(t)) = f.independent {
                self.texts.push((h.time_s(), t.text.to_str().unwrap_or("").to_string()));
            }
        }
    }
}
