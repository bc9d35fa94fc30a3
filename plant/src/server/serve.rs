//! The server loop: lockstep (one step per actuator message) or realtime (paced, last command).

use std::fs::File;
use std::io::BufWriter;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use mavlink::dialects::common::HIL_ACTUATOR_CONTROLS_DATA;

use super::controls::{sanitize, CHANNELS};
use super::encode::{battery_status, gps, state_quaternion, SensorEncoder};
use super::link::{Link, LinkStats};
use super::options::Options;
use super::truth_log::TruthLog;
use super::ServerError;
use crate::Simulation;

/// How often the loop looks at the stop flag while nothing arrives.
const POLL: Duration = Duration::from_millis(100);
/// Silence after which a lockstep peer counts as gone quiet (logged once per silence).
const QUIET_AFTER: Duration = Duration::from_secs(3);
/// Least wall time between two warnings about bad controls or overruns.
const WARN_EVERY: Duration = Duration::from_secs(5);
/// BATTERY_STATUS period, us: the power module read at 10 Hz (ArduPilot reads its battery
/// monitors at 10 Hz).
const BATTERY_PERIOD_US: u64 = 100_000;
/// Lockstep: steps between two looks at the clock for the periodic summary (at the fastest,
/// some 50 000 steps a second, a few milliseconds late; a wait that ends empty looks at once).
const SUMMARY_CHECK_STEPS: u32 = 256;
/// Realtime: further behind the wall clock than this and the plant stops catching up.
const MAX_LAG: Duration = Duration::from_millis(500);

/// What a finished run did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Summary {
    pub steps: u64,
    pub sim_time_us: u64,
    pub link: LinkStats,
    /// Actuator messages with at least one NaN or out-of-range channel.
    pub bad_control_msgs: u64,
    /// Realtime: times the plant fell too far behind the wall clock and skipped ahead.
    pub overruns: u64,
}

/// A warning that says how often it happened and then keeps quiet for a while.
struct RateLimited {
    last: Option<Instant>,
    since_last: u64,
}

impl RateLimited {
    fn new() -> Self {
        RateLimited { last: None, since_last: 0 }
    }

    /// Count one occurrence; returns how many to report if it is time to say so.
    fn hit(&mut self) -> Option<u64> {
        self.since_last += 1;
        let now = Instant::now();
        if self.last.is_none_or(|t| now.duration_since(t) >= WARN_EVERY) {
            self.last = Some(now);
            Some(std::mem::take(&mut self.since_last))
        } else {
            None
        }
    }
}

/// The plant process: the simulation behind a UDP link.
pub struct Server {
    opts: Options,
    sim: Simulation,
    link: Link,
    sensors: SensorEncoder,
    truth_log: Option<TruthLog<BufWriter<File>>>,
    controls: [f32; CHANNELS],
    summary: Summary,
    bad_controls_warn: RateLimited,
    overrun_warn: RateLimited,
}

impl Server {
    /// Load the airframe, build the simulation and bind the socket.
    pub fn new(opts: &Options) -> Result<Server, ServerError> {
        let airframe = opts.load_airframe().map_err(ServerError::Config)?;
        let config = opts.sim_config().map_err(ServerError::Config)?;
        let mut link = Link::bind(opts.bind).map_err(|e| ServerError::Bind(opts.bind, e))?;
        if !opts.realtime {
            link.set_busy_poll(Duration::from_micros(opts.busy_poll_us.into()));
        }
        let truth_log = match &opts.truth_log {
            Some(p) => Some(TruthLog::create(p).map_err(|e| ServerError::TruthLog(p.clone(), e))?),
            None => None,
        };
        Ok(Server {
            opts: opts.clone(),
            sim: Simulation::new(airframe, config),
            link,
            sensors: SensorEncoder::default(),
            truth_log,
            controls: [0.0; CHANNELS],
            summary: Summary::default(),
            bad_controls_warn: RateLimited::new(),
            overrun_warn: RateLimited::new(),
        })
    }

    /// The bound address (useful with port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.link.local_addr().unwrap_or(self.opts.bind)
    }

    /// Serve until `stop` is set; returns what happened.
    pub fn serve(mut self, stop: &AtomicBool) -> Result<Summary, ServerError> {
        tracing::info!(
            bind = %self.local_addr(),
            mode = if self.opts.realtime { "realtime" } else { "lockstep" },
            rate_hz = self.opts.rate_hz,
            speedup = self.opts.speedup,
            airframe = %self.sim.airframe().name,
            seed = self.opts.seed,
            "plant listening for HIL_ACTUATOR_CONTROLS"
        );
        let result = if self.opts.realtime { self.realtime(stop) } else { self.lockstep(stop) };
        if let Some(log) = &mut self.truth_log {
            if let Err(e) = log.flush() {
                tracing::warn!(error = %e, "truth log flush failed");
            }
        }
        self.summary.link = self.link.stats;
        self.summary.sim_time_us = self.sim.time_us();
        self.log_summary("plant stopped");
        result.map(|()| self.summary)
    }

    fn lockstep(&mut self, stop: &AtomicBool) -> Result<(), ServerError> {
        let mut inbox: Vec<HIL_ACTUATOR_CONTROLS_DATA> = Vec::new();
        // Since when nothing came; `None` while messages come. Read from the clock only when a
        // wait ends empty, so a step costs no time query: a silence is then dated to within
        // one `POLL` of its start.
        let mut quiet_since: Option<Instant> = None;
        let mut quiet_logged = false;
        let mut next_summary = self.summary_deadline();
        // Steps since the summary's clock was last looked at.
        let mut unchecked = 0u32;
        while !stop.load(Ordering::Relaxed) {
            inbox.clear();
            self.link.recv(POLL, &mut inbox).map_err(ServerError::Socket)?;
            if inbox.is_empty() {
                let since = *quiet_since.get_or_insert_with(Instant::now);
                if !quiet_logged && self.link.peer().is_some() && since.elapsed() >= QUIET_AFTER {
                    tracing::info!(
                        peer = ?self.link.peer(),
                        sim_time_s = self.sim.time_us() as f64 * 1e-6,
                        "no actuator message for {} s; lockstep waits", QUIET_AFTER.as_secs()
                    );
                    quiet_logged = true;
                }
                unchecked = SUMMARY_CHECK_STEPS;
            } else {
                if quiet_logged {
                    tracing::info!("actuator messages again; resuming");
                }
                quiet_since = None;
                quiet_logged = false;
                for msg in &inbox {
                    self.accept(msg);
                    self.step_and_reply()?;
                }
                unchecked += 1;
            }
            if unchecked >= SUMMARY_CHECK_STEPS {
                unchecked = 0;
                self.maybe_summary(&mut next_summary);
            }
        }
        Ok(())
    }

    fn realtime(&mut self, stop: &AtomicBool) -> Result<(), ServerError> {
        let period = Duration::from_secs_f64(self.opts.dt_s() / self.opts.speedup);
        let mut inbox: Vec<HIL_ACTUATOR_CONTROLS_DATA> = Vec::new();
        // The clock starts with the first actuator message, so nothing is flown unseen.
        let mut next_step: Option<Instant> = None;
        let mut next_summary = self.summary_deadline();
        while !stop.load(Ordering::Relaxed) {
            let wait = match next_step {
                Some(t) => t.saturating_duration_since(Instant::now()).min(POLL),
                None => POLL,
            };
            inbox.clear();
            self.link.recv(wait, &mut inbox).map_err(ServerError::Socket)?;
            for msg in &inbox {
                self.accept(msg);
            }
            if next_step.is_none() && self.link.peer().is_some() {
                next_step = Some(Instant::now());
            }
            if let Some(t) = next_step.as_mut() {
                let now = Instant::now();
                if now.saturating_duration_since(*t) > MAX_LAG {
                    self.summary.overruns += 1;
                    if let Some(n) = self.overrun_warn.hit() {
                        tracing::warn!(
                            times = n,
                            "plant cannot keep up with --speedup; skipping ahead"
                        );
                    }
                    *t = now;
                }
                while *t <= now {
                    self.step_and_reply()?;
                    *t += period;
                }
            }
            self.maybe_summary(&mut next_summary);
        }
        Ok(())
    }

    /// Take a new actuator message as the command of the next step(s).
    fn accept(&mut self, msg: &HIL_ACTUATOR_CONTROLS_DATA) {
        let (controls, check) = sanitize(&msg.controls);
        if !check.is_clean() {
            self.summary.bad_control_msgs += 1;
            if let Some(n) = self.bad_controls_warn.hit() {
                tracing::warn!(
                    messages = n,
                    nan = check.nan,
                    out_of_range = check.clamped,
                    raw = ?&msg.controls[..CHANNELS],
                    "bad actuator values (NaN -> 0, out of range -> clamped)"
                );
            }
        }
        self.controls = controls;
    }

    /// One step with the current command; replies in one datagram HIL_GPS (when new),
    /// HIL_STATE_QUATERNION, BATTERY_STATUS (at 10 Hz) and last HIL_SENSOR, so a client that
    /// has HIL_SENSOR has everything of that step.
    fn step_and_reply(&mut self) -> Result<(), ServerError> {
        let out = self.sim.step(&self.controls, self.opts.dt_s());
        let time_us = self.sim.time_us();
        let truth = self.sim.truth();
        self.summary.steps += 1;
        if let Some(g) = &out.gps {
            self.link.queue_data(&gps(time_us, g));
        }
        let env = &self.sim.airframe().environment;
        self.link.queue_data(&state_quaternion(&truth, env));
        // On the first step and whenever a battery period boundary was crossed.
        let dt_us = (self.opts.dt_s() * 1e6) as u64;
        if time_us <= dt_us || time_us / BATTERY_PERIOD_US != (time_us - dt_us) / BATTERY_PERIOD_US
        {
            let cells = self.sim.airframe().battery.cells;
            self.link.queue_data(&battery_status(&truth, cells));
        }
        self.link.queue_data(&self.sensors.sensor(time_us, &out));
        self.link.flush();
        if let Some(log) = &mut self.truth_log {
            if let Err(e) = log.row(&truth, &self.controls) {
                let path = self.opts.truth_log.clone().unwrap_or_default();
                return Err(ServerError::TruthLog(path, e));
            }
        }
        Ok(())
    }

    fn summary_deadline(&self) -> Option<Instant> {
        let s = self.opts.summary_interval_s;
        (s.is_finite() && s > 0.0).then(|| Instant::now() + Duration::from_secs_f64(s))
    }

    fn maybe_summary(&mut self, deadline: &mut Option<Instant>) {
        if let Some(t) = *deadline {
            if Instant::now() >= t {
                self.summary.link = self.link.stats;
                self.summary.sim_time_us = self.sim.time_us();
                self.log_summary("plant running");
                *deadline = self.summary_deadline();
            }
        }
    }

    fn log_summary(&self, what: &str) {
        let s = &self.summary;
        tracing::info!(
            steps = s.steps,
            sim_time_s = s.sim_time_us as f64 * 1e-6,
            actuator_msgs = s.link.actuator_msgs,
            ignored_msgs = s.link.ignored_msgs,
            bad_datagrams = s.link.bad_datagrams,
            bad_control_msgs = s.bad_control_msgs,
            peer_changes = s.link.peer_changes,
            overruns = s.overruns,
            busy_polls_in_time = self.link.busy_poll.hits,
            busy_polls_missed = self.link.busy_poll.misses,
            peer = ?self.link.peer(),
            "{what}"
        );
    }
}
