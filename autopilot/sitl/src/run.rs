//! The SITL control loop: plant steps, ground links, the mission runner, on one thread.
//!
//! Lockstep: send actuators -> wait for the plant's sensors (which carry the new time) ->
//! feed the core -> `update_actuators` -> (at `--speedup max`: send them now) ->
//! `update_rest` -> flush the core's frames to the links -> (realtime: sleep until the step's
//! wall-clock deadline, then send the actuators) -> repeat. At `max` the plant so computes its
//! step while the core finishes its own: a step's critical path is the round trip, the plant's
//! step and the part of the core's update that the actuators need. The wait for the plant
//! blocks in its socket (see [`crate::plant_link`]): at `--speedup max` the step rate is set
//! by the system calls and wake-ups per step, and this way a step is one send, one receive
//! and one wake-up. The
//! ground-link tasks run beside it on the runtime's worker thread and hand their bytes over a
//! channel that the loop drains between steps. Ground-link bytes are handed to the core as they
//! arrive, at the current core time, but at most [`LINK_BUDGET_EVENTS`] datagrams/chunks and
//! [`LINK_BUDGET_TIME`] of processing per step: a flood on a link waits in the socket buffer
//! (and is dropped by the kernel) instead of stretching a control step.
//!
//! If the plant dies or stops answering, the loop says so (log + STATUSTEXT), kills it, and
//! keeps the core and the ground links running on the wall clock.

use std::time::{Duration, Instant};

use tokio::signal::unix::{signal, SignalKind};
use tokio::sync::{mpsc, watch};
use tokio::time::sleep_until;

use crate::cli::{exit, Speedup};
use crate::core_if::{severity, SitlCore};
use crate::hil::{PlantMsg, Truth};
use crate::links::{Link, LinkEvent};
use crate::mission_runner::{Event, MissionRunner, Outcome};
use crate::mission_score::MissionScore;
use crate::plant_child::PlantChild;
use crate::plant_link::PlantLink;
use crate::stats::LoopStats;
use crate::tlog::TlogWriter;
use pacflyer_autopilot::mavlink::frame::{self, FrameParser};
use pacflyer_autopilot::time::Micros;

/// Ground-link datagrams/chunks handed to the core per control step (at 100 Hz: 6400/s per
/// link set, far above any ground station's needs). Assumed.
pub const LINK_BUDGET_EVENTS: u32 = 64;
/// Wall-clock time the core may spend on ground-link input per control step: a fifth of a
/// 100 Hz step (thesis app. A fast loop), so a flood cannot make steps late. Assumed.
pub const LINK_BUDGET_TIME: Duration = Duration::from_millis(2);
/// Realtime mode: further behind the wall clock than this, the loop stops trying to catch up.
const MAX_LAG: Duration = Duration::from_millis(500);
/// Without a plant, the core is updated at least this often (core time).
const IDLE_TICK_US: u64 = 10_000;
/// Weight of the newest step in the SYS_STATUS load average (about 10 steps, 0.1 s at 100 Hz).
const LOAD_EWMA: f64 = 0.1;
/// MAVLink ids of the internal mission runner (a ground station; MAV_COMP_ID_MISSIONPLANNER).
const RUNNER_SYSID: u8 = 255;
const RUNNER_COMPID: u8 = 190;

/// SIGINT and SIGTERM, caught from the very start of the process (a signal before the
/// handlers exist would kill it without stopping the plant in order). A task turns the first
/// one into its exit code, which the control loop reads between steps without waiting.
pub struct Signals {
    code: watch::Receiver<i32>,
}

impl Signals {
    /// Installs the handlers; must be called inside the runtime.
    pub fn install() -> std::io::Result<Self> {
        let (mut int, mut term) =
            (signal(SignalKind::interrupt())?, signal(SignalKind::terminate())?);
        let (tx, code) = watch::channel(0);
        tokio::spawn(async move {
            let code = tokio::select! {
                _ = int.recv() => exit::SIGINT,
                _ = term.recv() => exit::SIGTERM,
            };
            let _ = tx.send(code);
        });
        Ok(Self { code })
    }

    /// Resolves once a signal has come, with the exit code it means. Cancel-safe.
    pub async fn recv(&mut self) -> i32 {
        match self.code.wait_for(|c| *c != 0).await {
            Ok(c) => *c,
            // The task ended without a signal (the runtime is going down): never resolves.
            Err(_) => std::future::pending().await,
        }
    }

    /// The exit code if a signal has come.
    pub fn try_recv(&self) -> Option<i32> {
        let c = *self.code.borrow();
        (c != 0).then_some(c)
    }
}

/// On a current-thread runtime (the board simulator's) the ground-link and signal tasks run
/// only when the control loop yields, which it then does once per step; on the SITL's
/// multi-thread runtime they run on a worker and the loop never passes through the scheduler.
async fn let_tasks_run(current_thread: bool) {
    if current_thread {
        tokio::task::yield_now().await;
    }
}

fn on_current_thread_runtime() -> bool {
    tokio::runtime::Handle::try_current()
        .is_ok_and(|h| h.runtime_flavor() == tokio::runtime::RuntimeFlavor::CurrentThread)
}

/// How long a lost plant is given to exit after SIGTERM before SIGKILL.
const PLANT_LOST_GRACE: Duration = Duration::from_millis(20);
/// Longest blocking wait for the plant's answer before the loop looks at signals, the plant
/// process and the ground links (a plant that answers never makes it wait this long).
const PLANT_WAIT_SLICE: Duration = Duration::from_millis(20);

/// Why the loop ended.
#[derive(Debug)]
pub enum End {
    Signal(i32),
    Duration,
    Mission(Outcome),
    /// `--mission` and the plant died.
    PlantLost,
}

impl End {
    pub fn exit_code(&self) -> i32 {
        match self {
            End::Signal(code) => *code,
            End::Duration => exit::OK,
            End::Mission(Outcome::Success) => exit::OK,
            End::Mission(Outcome::Failed(_)) => exit::MISSION_FAILED,
            End::Mission(Outcome::TimedOut) => exit::MISSION_TIMEOUT,
            End::PlantLost => exit::PLANT_FAILED,
        }
    }
}

/// The internal ground station of `--mission`, on core link `link`.
pub struct Runner {
    pub link: usize,
    pub mission: MissionRunner,
    /// The flight judged against its plan on the plant's truth.
    pub score: MissionScore,
    parser: FrameParser,
    seq: u8,
}

impl Runner {
    pub fn new(link: usize, mission: MissionRunner) -> Self {
        Self { link, mission, score: MissionScore::default(), parser: FrameParser::new(), seq: 0 }
    }
}

pub struct Settings {
    pub speedup: Speedup,
    pub duration_us: Option<u64>,
    pub plant_timeout: Duration,
    pub stats_interval: Option<Duration>,
    pub vehicle_sysid: u8,
}

pub struct Shell<C: SitlCore> {
    pub core: C,
    pub links: Vec<Link>,
    pub link_rx: mpsc::Receiver<LinkEvent>,
    pub tlog: Option<TlogWriter>,
    pub runner: Option<Runner>,
    pub now: Micros,
    pub settings: Settings,
    pub stats: LoopStats,
    /// Last ground truth from the plant (for the summary).
    pub truth: Option<Truth>,
    /// Horizontal distance flown according to the truth, metres.
    pub path_m: f64,
    /// The simulated RC receiver (`None`: `--no-rc`, or a board whose RC is its own).
    pub receiver: Option<crate::rc_receiver::SimReceiver>,
    frame_buf: Vec<u8>,
    /// Frames of the last `update` waiting to go to their sockets, and (link, length) of each:
    /// at `--speedup max` they are sent after the actuators, while the plant computes.
    outbox: Vec<u8>,
    outbox_frames: Vec<(usize, usize)>,
    /// Queue frames in the outbox instead of sending them at once.
    defer_sends: bool,
    /// Wall time the outbox's sends took since the last load report (part of a step's work).
    outbox_busy: Duration,
    plant_msgs: Vec<(u64, PlantMsg)>,
    budget: u32,
    budget_time: Duration,
    /// Smoothed core time per step over the step's wall-clock share (SYS_STATUS `load`).
    load: f64,
}

impl<C: SitlCore> Shell<C> {
    pub fn new(
        core: C,
        links: Vec<Link>,
        link_rx: mpsc::Receiver<LinkEvent>,
        now: Micros,
        settings: Settings,
    ) -> Self {
        Self {
            core,
            links,
            link_rx,
            tlog: None,
            runner: None,
            now,
            settings,
            stats: LoopStats::new(now.0),
            truth: None,
            path_m: 0.0,
            receiver: None,
            frame_buf: vec![0u8; frame::MIN_SERIALIZE_BUF.max(frame::MAX_FRAME_LEN)],
            outbox: Vec::new(),
            outbox_frames: Vec::new(),
            defer_sends: false,
            outbox_busy: Duration::ZERO,
            plant_msgs: Vec::new(),
            budget: LINK_BUDGET_EVENTS,
            budget_time: LINK_BUDGET_TIME,
            load: 0.0,
        }
    }

    /// Hand plant messages received before the loop started (the first contact) to the core.
    pub fn push_plant_msgs(&mut self, msgs: Vec<(u64, PlantMsg)>) {
        self.plant_msgs = msgs;
        self.feed_plant();
    }

    /// Feed decoded plant messages to the core; true if a step completed (a HIL_SENSOR came).
    fn feed_plant(&mut self) -> bool {
        let mut stepped = false;
        // Drained, not taken: the buffer keeps its capacity (no allocation per step).
        let mut msgs = core::mem::take(&mut self.plant_msgs);
        for (t, m) in msgs.drain(..) {
            // The core's clock must never go backwards.
            let t = Micros(t.max(self.now.0));
            match m {
                PlantMsg::Sensors(s) => {
                    self.now = t;
                    self.core.handle_sensors(t, &s);
                    self.feed_receiver();
                    stepped = true;
                }
                PlantMsg::Gps(fix) => self.core.handle_gps(t, &fix),
                PlantMsg::Rc(rc) => self.core.handle_rc(t, &rc),
                PlantMsg::Battery(b) => self.core.handle_battery(t, &b),
                PlantMsg::Truth(tr) => {
                    if let Some(prev) = self.truth {
                        self.path_m +=
                            flat_distance_m(prev.lat_e7, prev.lon_e7, tr.lat_e7, tr.lon_e7);
                    }
                    self.truth = Some(tr);
                    if let Some(r) = &mut self.runner {
                        r.score.truth(&tr);
                    }
                }
            }
        }
        self.plant_msgs = msgs;
        stepped
    }

    /// The receiver's frame, when one is due.
    fn feed_receiver(&mut self) {
        if let Some(rc) = self.receiver.as_mut().and_then(|r| r.poll(self.now.0)) {
            self.core.handle_rc(self.now, &rc);
        }
    }

    fn has_budget(&self) -> bool {
        self.budget > 0 && !self.budget_time.is_zero()
    }

    /// A link event inside this step's budget (counted in events and processing time).
    fn budgeted_link_event(&mut self, ev: LinkEvent) {
        let t = Instant::now();
        self.budget = self.budget.saturating_sub(1);
        self.on_link_event(ev);
        self.budget_time = self.budget_time.saturating_sub(t.elapsed());
        if !self.has_budget() && !self.link_rx.is_empty() {
            self.stats.deferred();
        }
    }

    /// The link events that are waiting, as far as this step's budget goes.
    fn serve_links(&mut self) {
        while self.has_budget() {
            match self.link_rx.try_recv() {
                Ok(ev) => self.budgeted_link_event(ev),
                Err(_) => break,
            }
        }
    }

    fn on_link_event(&mut self, ev: LinkEvent) {
        let link = match &ev {
            LinkEvent::Bytes { link, .. }
            | LinkEvent::TcpConnected { link, .. }
            | LinkEvent::TcpClosed { link, .. } => *link,
        };
        let Some(l) = self.links.get_mut(link) else { return };
        if let Some(bytes) = l.on_event(ev) {
            self.stats.link_event(bytes.len());
            let datagram = matches!(l.spec, crate::links::LinkSpec::UdpOut(_));
            if let Some(t) = &mut self.tlog {
                if let Err(e) = t.record_inbound(self.now.0, link, &bytes, datagram) {
                    tracing::warn!(error = %e, "tlog write failed; logging stopped");
                    self.tlog = None;
                }
            }
            self.core.handle_link_bytes(self.now, link, &bytes);
            self.flush();
        }
    }

    /// Move every frame the core queued to its link (and the tlog); run the mission runner.
    pub fn flush(&mut self) {
        let n = self.core.link_count();
        let runner_link = self.runner.as_ref().map(|r| r.link);
        for link in 0..n {
            while let Some(len) = self.core.poll_link_frame(link, &mut self.frame_buf) {
                let f = &self.frame_buf[..len];
                if let Some(l) = self.links.get_mut(link) {
                    if self.defer_sends {
                        self.outbox.extend_from_slice(f);
                        self.outbox_frames.push((link, len));
                    } else {
                        l.send(f);
                    }
                } else if Some(link) != runner_link {
                    continue; // a core link with no socket: nobody listens
                }
                if let Some(t) = &mut self.tlog {
                    let _ = t.record_outbound(self.now.0, f);
                }
                if link == 0 {
                    log_statustext(f);
                }
                if Some(link) == runner_link {
                    let r = self.runner.as_mut().unwrap();
                    let mut rest = f;
                    while let Some((h, msg)) = r.parser.parse(&mut rest) {
                        if h.system_id == self.settings.vehicle_sysid {
                            r.mission.handle(self.now.0, &msg);
                            if let Some(t) = &self.truth {
                                let reached = r.mission.telemetry.reached;
                                r.score.reached(reached, r.mission.items(), t);
                            }
                        }
                    }
                }
            }
        }
        self.poll_runner();
    }

    /// Send the frames the outbox holds, in order per link, packed into as few datagrams as
    /// [`crate::links::MAX_PACKED_DATAGRAM`] allows: at `--speedup max` a ground station
    /// gets thousands of frames a second, and a datagram each would overflow its socket
    /// buffer (the kernel counts a buffer's room in datagrams more than in bytes).
    fn send_outbox(&mut self) {
        if self.outbox_frames.is_empty() {
            return;
        }
        let t = Instant::now();
        for (link, l) in self.links.iter_mut().enumerate() {
            let (mut start, mut end, mut frames) = (0, 0, 0);
            let mut at = 0;
            for &(frame_link, len) in &self.outbox_frames {
                let frame_at = at;
                at += len;
                if frame_link != link {
                    continue;
                }
                // Frames of one link lie in order but not side by side: send the run so far
                // when the next frame does not follow it or would make it too long.
                if frames > 0
                    && (frame_at != end || end - start + len > crate::links::MAX_PACKED_DATAGRAM)
                {
                    l.send_frames(&self.outbox[start..end], frames);
                    frames = 0;
                }
                if frames == 0 {
                    start = frame_at;
                }
                end = frame_at + len;
                frames += 1;
            }
            if frames > 0 {
                l.send_frames(&self.outbox[start..end], frames);
            }
        }
        self.outbox.clear();
        self.outbox_frames.clear();
        self.outbox_busy += t.elapsed();
    }

    fn poll_runner(&mut self) {
        let Some(r) = self.runner.as_mut() else { return };
        let mut out = Vec::new();
        r.mission.poll(self.now.0, &mut out);
        for ev in r.mission.take_events() {
            // (The vehicle's own texts are logged from the outgoing frames, once.)
            let Event::Progress(s) = ev;
            tracing::info!(target: "mission", "{s}");
        }
        let link = r.link;
        let mut frames = Vec::new();
        for msg in &out {
            let mut buf = [0u8; frame::MIN_SERIALIZE_BUF];
            if let Some(n) = frame::serialize(
                frame::Version::V2,
                r.seq,
                RUNNER_SYSID,
                RUNNER_COMPID,
                msg,
                &mut buf,
            ) {
                r.seq = r.seq.wrapping_add(1);
                frames.push(buf[..n].to_vec());
            }
        }
        for f in frames {
            if let Some(t) = &mut self.tlog {
                let _ = t.record_inbound(self.now.0, link, &f, true);
            }
            self.core.handle_link_bytes(self.now, link, &f);
        }
    }

    /// SYS_STATUS `load`: the core's time for one step (update and flush; ground input is
    /// budgeted separately) over the wall time the step may take at the speed-up (the
    /// simulated step itself for `--speedup max`), smoothed.
    fn report_load(&mut self, busy: Duration, step_us: u64) {
        if step_us == 0 {
            return;
        }
        let f = match self.settings.speedup {
            Speedup::Factor(f) => f,
            Speedup::Max => 1.0,
        };
        let share = busy.as_secs_f64() / (step_us as f64 * 1e-6 / f);
        self.load += LOAD_EWMA * (share - self.load);
        // Rounded up: a loop that runs at all shows at least 0.1 % (a few microseconds of
        // disarmed work in a 2.5 ms step at 4x truncated to 0 on an idle machine).
        self.core.set_load_permille((self.load * 1000.0).ceil().clamp(0.0, 1000.0) as u16);
    }

    fn mission_end(&self) -> Option<End> {
        self.runner.as_ref()?.mission.outcome().map(|o| End::Mission(o.clone()))
    }

    fn log_stats(&mut self) {
        let r = self.stats.report(self.now.0);
        let (mut out, mut dropped) = (0, 0);
        for l in &self.links {
            out += l.counters.frames_out;
            dropped += l.counters.frames_dropped;
        }
        tracing::info!(target: "loop", frames_out = out, frames_dropped = dropped, "{r}");
    }

    /// Run with the plant until a signal, the duration, the mission's end or the plant's loss.
    pub async fn run(
        &mut self,
        plant: &mut PlantLink,
        child: &mut PlantChild,
        signals: &mut Signals,
    ) -> End {
        let lockstep = true;
        let current_thread = on_current_thread_runtime();
        let slice = PLANT_WAIT_SLICE.min(self.settings.plant_timeout);
        let mut pace = (Instant::now(), self.now);
        let mut prev_now = self.now;
        let mut next_stats = self.settings.stats_interval.map(|d| Instant::now() + d);
        let max = self.settings.speedup == Speedup::Max;
        // The plant's first answer is in the core, but no update has run on it yet: the first
        // message carries the commands the core starts with.
        let mut stepped = false;
        let lost: String = 'steps: loop {
            let (busy_from, step_from) = (Instant::now(), prev_now);
            let act =
                if stepped { self.core.update_actuators(self.now) } else { self.core.actuators() };
            let armed = self.core.armed();
            let mut busy = busy_from.elapsed();
            let done = self.settings.duration_us.is_some_and(|d| self.now.0 >= d);
            let mut sent = Instant::now();
            // At `max` the commands go out at once: the plant steps while the core does the rest
            // of its update and the shell its sends (paced, they go after the wait below).
            if max && !done {
                if let Err(e) = plant.send_actuators(self.now.0, &act, armed, lockstep) {
                    break 'steps format!("cannot send to the plant: {e}");
                }
            }
            if stepped {
                let rest_from = Instant::now();
                self.core.update_rest(self.now);
                // Everything but the sockets now (the tlog, the mission runner, which may end
                // the flight here); the sends below, after the actuator message.
                self.defer_sends = true;
                self.flush();
                self.defer_sends = false;
                busy += rest_from.elapsed();
                if !max {
                    self.send_outbox();
                }
                // The sends count as this step's work (at `max`, the last step's).
                busy += core::mem::take(&mut self.outbox_busy);
                self.report_load(busy, self.now.since(step_from));
                prev_now = self.now;
                if let Speedup::Factor(f) = self.settings.speedup {
                    let target =
                        pace.0 + Duration::from_secs_f64(self.now.since(pace.1) as f64 * 1e-6 / f);
                    let wall = Instant::now();
                    if wall > target {
                        self.stats.lateness(wall - target);
                        if wall - target > MAX_LAG {
                            self.stats.overruns += 1;
                            pace = (wall, self.now);
                        }
                    } else {
                        self.stats.lateness(Duration::ZERO);
                        let t = tokio::time::Instant::from_std(target);
                        loop {
                            tokio::select! {
                                biased;
                                code = signals.recv() => return End::Signal(code),
                                Some(ev) = self.link_rx.recv(), if self.has_budget() => self.budgeted_link_event(ev),
                                _ = sleep_until(t) => break,
                            }
                        }
                    }
                }
                if let Some(t) = next_stats {
                    if Instant::now() >= t {
                        self.log_stats();
                        next_stats = self.settings.stats_interval.map(|d| Instant::now() + d);
                    }
                }
            }
            if let Some(end) = self.mission_end() {
                self.send_outbox();
                return end;
            }
            if done {
                self.send_outbox();
                return End::Duration;
            }
            if !max {
                sent = Instant::now();
                if let Err(e) = plant.send_actuators(self.now.0, &act, armed, lockstep) {
                    break 'steps format!("cannot send to the plant: {e}");
                }
            }
            // The ground frames: at `max` their system calls overlap the plant's step.
            self.send_outbox();
            let deadline = sent + self.settings.plant_timeout;
            self.budget = LINK_BUDGET_EVENTS;
            self.budget_time = LINK_BUDGET_TIME;
            // Wait for the step's sensors in the socket itself; while the plant is silent,
            // look at signals, the plant process and the ground links every slice.
            loop {
                match plant.recv_timeout(slice, &mut self.plant_msgs) {
                    Err(e) => break 'steps format!("plant socket error: {e}"),
                    Ok(true) => {
                        if self.feed_plant() {
                            self.stats.step(sent.elapsed());
                            break;
                        }
                    }
                    Ok(false) => {
                        let_tasks_run(current_thread).await;
                        if let Some(code) = signals.try_recv() {
                            return End::Signal(code);
                        }
                        if let Some(st) = child.try_wait() {
                            break 'steps format!("plant process exited ({st})");
                        }
                        if Instant::now() >= deadline {
                            break 'steps format!(
                                "no answer from the plant for {:?}",
                                self.settings.plant_timeout
                            );
                        }
                        self.serve_links();
                    }
                }
            }
            let_tasks_run(current_thread).await;
            if let Some(code) = signals.try_recv() {
                return End::Signal(code);
            }
            // The link events that came during the step, in its budget.
            self.serve_links();
            stepped = true;
        };
        self.send_outbox();
        tracing::error!("{lost}; the autopilot keeps running without it");
        // The ground hears of it first; a plant that stopped answering gets a short grace
        // only (a hung process never handles SIGTERM), so the core's clock runs on soon and
        // its own sensor failsafes act as they would on a board whose sensors died.
        self.core.send_statustext(self.now, severity::CRITICAL, "SITL: plant lost, no sensor data");
        self.flush();
        let _ = child.shutdown(PLANT_LOST_GRACE).await;
        if self.runner.is_some() && self.mission_end().is_none() {
            return End::PlantLost;
        }
        self.run_without_plant(signals).await
    }

    /// The plant is gone: keep the core and the links alive on the wall clock.
    async fn run_without_plant(&mut self, signals: &mut Signals) -> End {
        let factor = match self.settings.speedup {
            Speedup::Factor(f) => f,
            Speedup::Max => 1.0,
        };
        let (wall0, sim0) = (Instant::now(), self.now);
        loop {
            let next = self
                .core
                .poll_at(self.now)
                .map_or(IDLE_TICK_US, |t| t.since(self.now).clamp(1, IDLE_TICK_US));
            let wake =
                tokio::time::Instant::now() + Duration::from_secs_f64(next as f64 * 1e-6 / factor);
            tokio::select! {
                biased;
                code = signals.recv() => return End::Signal(code),
                Some(ev) = self.link_rx.recv() => self.on_link_event(ev),
                _ = sleep_until(wake) => {}
            }
            let t = sim0.plus_us((wall0.elapsed().as_secs_f64() * factor * 1e6) as u64);
            self.now = t.max(self.now);
            self.feed_receiver();
            self.core.update(self.now);
            self.flush();
            if self.settings.duration_us.is_some_and(|d| self.now.0 >= d) {
                return End::Duration;
            }
        }
    }
}

/// Log a STATUSTEXT the vehicle sends (at the log level of its severity).
fn log_statustext(f: &[u8]) {
    if crate::framing::message_id(f) != Some(STATUSTEXT_ID) {
        return;
    }
    let mut p = FrameParser::new();
    let mut rest = f;
    if let Some((_, pacflyer_autopilot::mavlink::MavMessage::STATUSTEXT(t))) = p.parse(&mut rest) {
        let text = t.text.to_str().unwrap_or("<not UTF-8>").trim_end_matches('\0');
        match t.severity {
            0..=3 => tracing::error!(target: "vehicle", "{text}"),
            4 => tracing::warn!(target: "vehicle", "{text}"),
            _ => tracing::info!(target: "vehicle", "{text}"),
        }
    }
}

/// MAVLink id of STATUSTEXT.
const STATUSTEXT_ID: u32 = 253;

/// Horizontal distance between two lat/lon points (1e-7 deg), flat-earth (fine below km).
pub fn flat_distance_m(lat1: i32, lon1: i32, lat2: i32, lon2: i32) -> f64 {
    const M_PER_E7_DEG: f64 = 6_371_000.0 * core::f64::consts::PI / 180.0 * 1e-7;
    let dn = (lat2 - lat1) as f64 * M_PER_E7_DEG;
    let de = (lon2 - lon1) as f64 * M_PER_E7_DEG * (lat1 as f64 * 1e-7).to_radians().cos();
    dn.hypot(de)
}
