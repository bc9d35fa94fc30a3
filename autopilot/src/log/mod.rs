//! Onboard logs in ArduPilot's DataFlash format (`.bin`), written into a shell's
//! [`LogStore`].
//!
//! The [`Logger`] decides what is due at `now` and encodes it ([`format`]); the store (files
//! in SITL, a RAM buffer in tests; the board has no dataflash driver yet) only appends bytes
//! and serves them back to the MAVLink log protocol (`gcs/logs.rs`). A log starts at arming
//! (or at boot with LOG_DISARMED = 1) with the `FMT`, `UNIT`, `MULT` and `FMTU` records of
//! every type, a version `MSG` and one `PARM` per parameter; it ends at disarming (with
//! LOG_DISARMED = 1, when the process ends). Record names and columns follow ArduPlane's
//! where ArduPlane has the same quantity, so its users' tools and habits carry over.
//!
//! Rates come from LOG_BITMASK, with ArduPlane's bit numbers for the groups this build has:
//!
//! | bit | value | records |
//! |-----|-------|---------|
//! | 0   | 1     | ATT at 25 Hz (fast attitude) |
//! | 1   | 2     | ATT at 10 Hz (when bit 0 is clear) |
//! | 2   | 4     | GPS at 5 Hz |
//! | 4   | 16    | CTUN and QTUN at 10 Hz |
//! | 5   | 32    | NTUN at 10 Hz |
//! | 7   | 128   | IMU at 25 Hz; BARO, MAG, ARSP at 10 Hz |
//! | 9   | 512   | BAT at 5 Hz |
//! | 12  | 4096  | PIQR/PIQP/PIQY (hover rate loops) and PIDR/PIDP/PIDY (cruise attitude loops), each while it runs, at 10 Hz |
//! | 13  | 8192  | RCIN and RCOU at 10 Hz |
//!
//! MODE, MSG, EV, TRN (the VTOL transition state) and PARM are written whenever they happen,
//! whatever the bitmask; LOG_BITMASK = 0 writes no log at all (as ArduPilot).

pub mod format;
pub mod records;

use crate::gcs::text::TextRing;
use crate::gcs::Telemetry;
use crate::params::{ParamId, Params};
use crate::types::modes::FlightMode;
use crate::types::sensors::{AirspeedSample, BaroSample, ImuSample, MagSample};
use crate::types::time::Micros;
use format::Sink;
use records as r;

/// One stored log, as LOG_ENTRY reports it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LogInfo {
    /// Bytes.
    pub size: u32,
    /// UTC of the log's start, s since 1970 (0: unknown).
    pub time_utc: u32,
}

/// The shell's log storage: a directory of numbered files in SITL.
///
/// Implementations MUST:
/// - never panic; a failing write drops bytes (the log is then short, never corrupt before
///   the failure point);
/// - number the stored logs `1..=count()`, oldest first, and keep that numbering until the
///   next `begin` or `erase_all`;
/// - let `read` of the log being written return what was appended so far.
pub trait LogStore {
    /// Opens a new log (and closes one still open). `false`: no log can be opened (no room),
    /// the appends until the next `begin` are dropped.
    fn begin(&mut self) -> bool;
    /// Appends one record to the open log (dropped without one).
    fn append(&mut self, record: &[u8]);
    /// Closes the open log (makes it durable).
    fn end(&mut self);
    /// Number of stored logs.
    fn count(&mut self) -> u16;
    /// Log `id` (1-based), `None` past `count()`.
    fn info(&mut self, id: u16) -> Option<LogInfo>;
    /// Reads up to `buf.len()` bytes of log `id` from `offset`: the bytes read, 0 at or past
    /// its end or for an unknown id.
    fn read(&mut self, id: u16, offset: u32, buf: &mut [u8]) -> usize;
    /// Deletes every stored log (the open one too: a new one opens at the next `begin`).
    fn erase_all(&mut self);
}

struct StoreSink<'a>(&'a mut dyn LogStore);

impl Sink for StoreSink<'_> {
    fn write(&mut self, record: &[u8]) {
        self.0.append(record);
    }
}

/// LOG_BITMASK bits (ArduPlane's numbers).
pub mod mask {
    pub const ATTITUDE_FAST: u32 = 1 << 0;
    pub const ATTITUDE_MED: u32 = 1 << 1;
    pub const GPS: u32 = 1 << 2;
    pub const CTUN: u32 = 1 << 4;
    pub const NTUN: u32 = 1 << 5;
    pub const IMU: u32 = 1 << 7;
    pub const CURRENT: u32 = 1 << 9;
    pub const PID: u32 = 1 << 12;
    pub const RC: u32 = 1 << 13;
}

/// ArduPilot's event ids (`LogEvent`) for the events this build has.
pub mod event {
    pub const ARMED: u8 = 10;
    pub const DISARMED: u8 = 11;
    pub const LAND_COMPLETE: u8 = 18;
    pub const NOT_LANDED: u8 = 28;
}

/// The record groups with a rate, in the order of [`GROUP_RATES_HZ`].
#[derive(Clone, Copy)]
enum Group {
    Fast,
    Medium,
    Gps,
}
const GROUPS: usize = 3;
const GROUP_RATES_HZ: [u32; GROUPS] = [25, 10, 5];

/// The latest sensor samples (the core's estimator keeps filtered values, the log the raw).
#[derive(Clone, Copy, Default)]
struct Samples {
    imu: Option<ImuSample>,
    baro: Option<BaroSample>,
    /// The first pressure since boot: BARO.Alt is relative to it.
    baro_ground_pa: Option<f32>,
    mag: Option<MagSample>,
    airspeed: Option<AirspeedSample>,
}

/// One loop's values for a PIDx/PIQx record: target and actual (rad or rad/s), P, I, D, FF.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidLog {
    pub target: f32,
    pub actual: f32,
    pub p: f32,
    pub i: f32,
    pub d: f32,
    pub ff: f32,
}

impl PidLog {
    pub const ZERO: PidLog = PidLog { target: 0.0, actual: 0.0, p: 0.0, i: 0.0, d: 0.0, ff: 0.0 };
}

/// PIDR, PIDP, PIDY from the cruise attitude loops' last step (`control/cruise.rs`).
pub fn cruise_pids(ctrl: &crate::control::cruise::CruiseAttitude) -> [(u8, PidLog); 3] {
    let t = ctrl.terms();
    [(r::PIDR.id, t[0]), (r::PIDP.id, t[1]), (r::PIDY.id, t[2])]
}

/// PIQR, PIQP, PIQY from the hover rate controllers: target and measured body rate, the P
/// term from them and the rate gains, the integrator and the D term; FF 0 (the rate loops
/// have no feed-forward). Units: rad/s for target and actual (the records say deg/s), the
/// terms in the controller's output unit (N m of torque demand).
pub fn hover_pids(
    params: &Params,
    ctrl: &crate::control::attitude::AttitudeController,
    rate_rad_s: [f32; 3],
) -> [(u8, PidLog); 3] {
    let gains = crate::control::attitude::rate_gains(params);
    let target = ctrl.rate_target();
    let targets = [target.x, target.y, target.z];
    let ids = [r::PIQR.id, r::PIQP.id, r::PIQY.id];
    let pids = ctrl.rate_pids();
    core::array::from_fn(|i| {
        let g = &gains[i];
        let (t, a) = (targets[i], rate_rad_s[i]);
        let log = PidLog {
            target: t,
            actual: a,
            p: g.kp * (t - a),
            i: pids[i].integrator(),
            d: g.kd * pids[i].derivative(),
            ff: 0.0,
        };
        (ids[i], log)
    })
}

/// Decides and encodes the records due; owns no I/O.
pub struct Logger {
    /// A log is open.
    active: bool,
    next_due: [Micros; GROUPS],
    last_mode: Option<FlightMode>,
    last_armed: bool,
    last_landed: u8,
    last_vtol: u8,
    /// Reader position in the ground side's STATUSTEXT ring (MSG records).
    text_cursor: Option<u16>,
    samples: Samples,
}

impl Default for Logger {
    fn default() -> Self {
        Self::new()
    }
}

impl Logger {
    pub const fn new() -> Self {
        Logger {
            active: false,
            next_due: [Micros::ZERO; GROUPS],
            last_mode: None,
            last_armed: false,
            last_landed: 0,
            last_vtol: 0,
            text_cursor: None,
            samples: Samples {
                imu: None,
                baro: None,
                baro_ground_pa: None,
                mag: None,
                airspeed: None,
            },
        }
    }

    pub fn handle_imu(&mut self, s: &ImuSample) {
        self.samples.imu = Some(*s);
    }
    pub fn handle_baro(&mut self, s: &BaroSample) {
        self.samples.baro = Some(*s);
        self.samples.baro_ground_pa.get_or_insert(s.pressure_pa);
    }
    pub fn handle_mag(&mut self, s: &MagSample) {
        self.samples.mag = Some(*s);
    }
    pub fn handle_airspeed(&mut self, s: &AirspeedSample) {
        self.samples.airspeed = Some(*s);
    }

    /// A log is open.
    pub fn active(&self) -> bool {
        self.active
    }

    /// Whether [`update`](Self::update) has anything to do at `now`: cheap, so that the
    /// caller builds the telemetry snapshot only when this says so.
    pub fn due(&self, now: Micros, params: &Params, armed: bool, texts: &TextRing) -> bool {
        let bitmask = params.get(ParamId::LOG_BITMASK) as u32;
        if !self.active {
            return bitmask != 0 && (armed || params.get(ParamId::LOG_DISARMED) >= 0.5);
        }
        if bitmask == 0 {
            return true;
        }
        armed != self.last_armed
            || self.next_due.iter().any(|&t| now >= t)
            || self.text_cursor.is_some_and(|c| c != texts.head())
    }

    /// Opens, writes and closes the log as the arming state and LOG_BITMASK / LOG_DISARMED
    /// say. Call after each core update with that update's telemetry snapshot; a bounded
    /// amount of work except at a log's start (every parameter, once).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        now: Micros,
        params: &Params,
        t: &Telemetry,
        pids: &[(u8, PidLog)],
        texts: &TextRing,
        store: &mut dyn LogStore,
    ) {
        let bitmask = params.get(ParamId::LOG_BITMASK) as u32;
        let when_disarmed = params.get(ParamId::LOG_DISARMED) >= 0.5;
        let want = bitmask != 0 && (t.armed || when_disarmed || (self.active && self.last_armed));
        if want && !self.active {
            self.active = store.begin();
            if self.active {
                let mut sink = StoreSink(store);
                r::write_header(&mut sink, now, params);
                self.next_due = [now; GROUPS];
                self.last_mode = None;
                self.last_vtol = 0;
                self.last_landed = t.landed_state;
                self.text_cursor = Some(texts.head());
            }
        }
        if self.active && bitmask == 0 {
            // LOG_BITMASK set to 0 in flight: logging stops, as on ArduPilot.
            store.end();
            self.active = false;
        }
        if !self.active {
            self.last_armed = t.armed;
            return;
        }
        let mut sink = StoreSink(store);
        let sink: &mut dyn Sink = &mut sink;
        self.events(now, t, texts, sink);
        for (g, rate) in GROUP_RATES_HZ.iter().enumerate() {
            if now < self.next_due[g] {
                continue;
            }
            let period = 1_000_000 / u64::from(*rate);
            // Keep the phase; after a stall, restart from now rather than catch up.
            let next = self.next_due[g].plus_us(period);
            self.next_due[g] = if next > now { next } else { now.plus_us(period) };
            let group = [Group::Fast, Group::Medium, Group::Gps][g];
            self.write_group(group, now, bitmask, t, pids, sink);
        }
        if !t.armed && self.last_armed && !when_disarmed {
            store.end();
            self.active = false;
        }
        self.last_armed = t.armed;
    }

    /// Closes the open log (the shell ends; a LOG_DISARMED log has no other end).
    pub fn close(&mut self, store: &mut dyn LogStore) {
        if self.active {
            store.end();
            self.active = false;
        }
    }

    fn events(&mut self, now: Micros, t: &Telemetry, texts: &TextRing, sink: &mut dyn Sink) {
        // Landed before disarmed, armed before taking off: the order they happen in.
        if !t.armed {
            self.landed_event(now, t, sink);
        }
        if t.armed != self.last_armed {
            let id = if t.armed { event::ARMED } else { event::DISARMED };
            sink.write(r::ev(now, id).bytes());
        }
        if self.last_mode != Some(t.mode) {
            sink.write(r::mode(now, t.mode).bytes());
            self.last_mode = Some(t.mode);
        }
        if t.vtol_state != self.last_vtol {
            sink.write(r::trn(now, t.vtol_state, self.last_vtol).bytes());
            self.last_vtol = t.vtol_state;
        }
        self.landed_event(now, t, sink);
        if let Some(cursor) = self.text_cursor.as_mut() {
            while let Some((_, text)) = texts.read(cursor) {
                sink.write(r::msg(now, text.as_str().as_bytes()).bytes());
            }
        }
    }

    fn landed_event(&mut self, now: Micros, t: &Telemetry, sink: &mut dyn Sink) {
        use crate::mavlink::consts::landed_state as ls;
        if t.landed_state != self.last_landed {
            if t.landed_state == ls::ON_GROUND {
                sink.write(r::ev(now, event::LAND_COMPLETE).bytes());
            } else if self.last_landed == ls::ON_GROUND {
                sink.write(r::ev(now, event::NOT_LANDED).bytes());
            }
            self.last_landed = t.landed_state;
        }
    }

    fn write_group(
        &mut self,
        group: Group,
        now: Micros,
        bitmask: u32,
        t: &Telemetry,
        pids: &[(u8, PidLog)],
        sink: &mut dyn Sink,
    ) {
        let on = |bit: u32| bitmask & bit != 0;
        let s = &self.samples;
        match group {
            Group::Fast => {
                if on(mask::ATTITUDE_FAST) {
                    sink.write(r::att(now, t).bytes());
                }
                if on(mask::IMU) {
                    if let Some(imu) = &s.imu {
                        sink.write(r::imu(now, imu).bytes());
                    }
                }
            }
            Group::Medium => {
                if on(mask::ATTITUDE_MED) && !on(mask::ATTITUDE_FAST) {
                    sink.write(r::att(now, t).bytes());
                }
                if on(mask::IMU) {
                    if let (Some(b), Some(p0)) = (&s.baro, s.baro_ground_pa) {
                        sink.write(r::baro(now, b, p0).bytes());
                    }
                    if let Some(m) = &s.mag {
                        sink.write(r::mag(now, m).bytes());
                    }
                    if let Some(a) = &s.airspeed {
                        sink.write(r::arsp(now, t.airspeed_m_s, a).bytes());
                    }
                }
                if on(mask::CTUN) {
                    sink.write(r::ctun(now, t).bytes());
                    sink.write(r::qtun(now, t).bytes());
                }
                if on(mask::NTUN) {
                    sink.write(r::ntun(now, t).bytes());
                }
                if on(mask::RC) {
                    if let Some(rc) = &t.rc {
                        sink.write(r::rcin(now, &rc.channels_us).bytes());
                    }
                    sink.write(r::rcou(now, &t.servo_pwm_us).bytes());
                }
                if on(mask::PID) {
                    for (id, p) in pids {
                        sink.write(r::pid(*id, now, p).bytes());
                    }
                }
            }
            Group::Gps => {
                if on(mask::GPS) && t.gps.fix_type > 0 {
                    sink.write(r::gps(now, t).bytes());
                }
                if on(mask::CURRENT) {
                    if let Some(b) = &t.battery {
                        sink.write(r::bat(now, b).bytes());
                    }
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests;
