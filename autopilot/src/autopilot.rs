//! The top-level core: parameters, the vehicle (estimation, control, flight state machine)
//! and the scheduler, around a [`Storage`].
//!
//! Call order for a shell (SITL, firmware, in-process harness), all with a monotonic `now`:
//! 1. `handle_imu` / `handle_baro` / `handle_mag` / `handle_gps` / `handle_airspeed` /
//!    `handle_rc` / `handle_battery` as inputs arrive (cheap: they store or sum samples), and
//!    `handle_link_bytes(now, link, bytes)` with the bytes of a ground link as they arrive;
//! 2. `update(now)` at the latest when [`poll_at`](Autopilot::poll_at) says; it runs every
//!    task that is due, each a bounded amount of work (or, for a shell whose actuators are
//!    waited for, `update_actuators(now)`, send them, then `update_rest(now)`);
//! 3. `actuators()` for the outputs, and `poll_link_bytes(link, buf)` until `None`, sending
//!    each frame (vehicle texts leave that way, as STATUSTEXT);
//! 4. sleep until `poll_at(now)` or the next input.

use crate::battery::BatteryMonitor;
use crate::failsafe;
use crate::fence::{self, Fence};
use crate::flight::Vehicle;
use crate::gcs::host::SetParamError;
use crate::gcs::host_impl::CoreHost;
use crate::gcs::{Gcs, LinkId};
use crate::mavlink::{Header, MavMessage};
use crate::mission::store::{ListKind, Region};
use crate::mission::{Mission, MissionStore};
use crate::params::Params;
use crate::scheduler::{Scheduler, Task};
use crate::storage::{Storage, StorageError};
use crate::types::actuators::ActuatorCommands;
use crate::types::sensors::{
    AirspeedSample, BaroSample, BatterySample, GpsFix, ImuSample, MagSample, RcInput,
};
use crate::types::time::Micros;
use core::mem::MaybeUninit;
use core::ptr::addr_of_mut;

/// Where the parameter block lives in storage.
pub const PARAMS_OFFSET: usize = 0;

/// Bytes reserved for the parameter block and, at its end, the storage journal and the signing
/// block (6 + 6 per parameter: room for 260 parameters beside the journal's 14 bytes and the
/// signing block's 96), so a table that grows does not move the stored mission. The mission
/// follows it. It grew from 1632 for the calibration offsets (INS_ACCOFFS_*, COMPASS_OFS_*):
/// storage written before keeps its parameters (found by name), its fence and rally lists (at
/// the end of storage), but not its mission or signing key.
pub const PARAMS_RESERVED: usize = 1680;
/// Where the signing key and timestamp live (`gcs/signing.rs`): the last bytes of the
/// parameter block's headroom, so the mission stays where it was.
pub const SIGNING_OFFSET: usize =
    PARAMS_OFFSET + PARAMS_RESERVED - crate::gcs::signing::STORAGE_BYTES;
/// The journal that makes parameter and list-header writes all-or-nothing
/// ([`crate::storage::write_atomic`]): just before the signing block, in the parameter
/// block's headroom (which so holds 260 parameters).
pub const JOURNAL_OFFSET: usize = SIGNING_OFFSET - crate::storage::JOURNAL_BYTES;
const _: () = assert!(
    Params::storage_size() <= JOURNAL_OFFSET - PARAMS_OFFSET,
    "the parameter block would overwrite the storage journal"
);
/// Where the mission lives in storage: after the parameter block and its headroom.
pub const MISSION_OFFSET: usize = PARAMS_OFFSET
    + if Params::storage_size() > PARAMS_RESERVED {
        Params::storage_size()
    } else {
        PARAMS_RESERVED
    };

/// Fence and rally items a storage of `capacity` bytes holds: the board's 4 KB EEPROM keeps
/// room for a 10-vertex polygon, a circle and a return point, and 5 rally points, leaving 57
/// mission items; a 32 KB SITL image holds 100 fence items and 20 rally points besides 850
/// mission items (ArduPilot's SITL: about 700).
pub const fn list_limits(capacity: usize) -> (usize, usize) {
    if capacity >= 16 * 1024 {
        (100, 20)
    } else {
        (12, 5)
    }
}

/// Where list `kind` lives in a storage of `capacity` bytes: the mission after the parameter
/// block, the fence and rally lists at the end of storage (so a larger storage image grows the
/// mission).
pub const fn region(kind: ListKind, capacity: usize) -> Region {
    let (fence_items, rally_items) = list_limits(capacity);
    let rally = Region::for_items(ListKind::Rally, 0, rally_items);
    let fence = Region::for_items(ListKind::Fence, 0, fence_items);
    let rally_at = capacity.saturating_sub(rally.len);
    let fence_at = rally_at.saturating_sub(fence.len);
    match kind {
        ListKind::Mission => {
            Region { kind, offset: MISSION_OFFSET, len: fence_at.saturating_sub(MISSION_OFFSET) }
        }
        ListKind::Fence => Region { offset: fence_at, ..fence },
        ListKind::Rally => Region { offset: rally_at, ..rally },
    }
}

pub struct Autopilot<S: Storage> {
    storage: S,
    params: Params,
    vehicle: Vehicle,
    scheduler: Scheduler,
    /// Parameters loaded from storage at start (0: empty or foreign storage, defaults used).
    loaded_params: usize,
    /// The MAVLink ground side: links, streams and the ground protocols.
    gcs: Gcs,
    /// Battery monitor and failsafe (ground).
    battery: BatteryMonitor,
    /// The stored mission: the ground side uploads it, AUTO flies it (each borrows it).
    mission: MissionStore,
    /// The stored fence and rally lists (the fence checks and RTL read them).
    fence_list: MissionStore,
    rally_list: MissionStore,
    /// The geofence's enable and breach state.
    fence: Fence,
    /// Onboard logs (`logs` feature): what is due, into the storage's log store.
    #[cfg(feature = "logs")]
    logger: crate::log::Logger,
}

impl<S: Storage> Autopilot<S> {
    /// Load the parameters from `storage` (defaults for empty storage) and start the clock.
    pub fn new(storage: S, now: Micros) -> Self {
        let mut ap = MaybeUninit::<Self>::uninit();
        // SAFETY: `ap` is valid for writes and aligned; `init_in_place` initialises it fully.
        unsafe {
            Self::init_in_place(ap.as_mut_ptr(), storage, now);
            ap.assume_init()
        }
    }

    /// [`new`](Self::new) built directly in `slot`, one part at a time, each part out of line:
    /// on the AVR `new` would assemble the whole 2.8 KB core in its own stack frame before the
    /// copy to its static, the deepest stack use of the firmware (4.7 KB, more than is left).
    ///
    /// # Safety
    /// `slot` is valid for writes of `Self` and aligned. Its old content is overwritten
    /// without being dropped; afterwards it holds an initialised `Autopilot`.
    pub unsafe fn init_in_place(slot: *mut Self, storage: S, now: Micros) {
        // Field `$f` of `*slot` as `&mut MaybeUninit<_>` (valid while uninitialised).
        macro_rules! field {
            ($slot:ident . $f:ident) => {
                &mut *addr_of_mut!((*$slot).$f).cast::<MaybeUninit<_>>()
            };
        }
        // SAFETY: every field is written exactly once (the pattern in `_every_field_written`
        // fails to compile when a field is added), and a field is only read after its write.
        unsafe {
            put(field!(slot.storage), || storage);
            let storage = &mut *addr_of_mut!((*slot).storage);
            // A write cut short by the reset is finished (or dropped) before anything is read.
            let _ = crate::storage::recover(storage);
            // Unreadable storage: the defaults (and nothing loaded).
            put(field!(slot.params), Params::defaults);
            let params = &mut *addr_of_mut!((*slot).params);
            let loaded_params = params.load_or_defaults(storage, PARAMS_OFFSET);
            addr_of_mut!((*slot).loaded_params).write(loaded_params);
            let params = &*params;
            put(field!(slot.vehicle), || Vehicle::new(params));
            put(field!(slot.scheduler), || Scheduler::new(params, now));
            let cap = storage.capacity();
            let load = |storage: &mut S, kind| MissionStore::load(storage, region(kind, cap));
            put(field!(slot.mission), || load(storage, ListKind::Mission));
            put(field!(slot.fence_list), || load(storage, ListKind::Fence));
            put(field!(slot.rally_list), || load(storage, ListKind::Rally));
            put(field!(slot.fence), || Fence::new(params));
            put(field!(slot.gcs), || Gcs::new(params));
            (*addr_of_mut!((*slot).gcs)).load_signing(now, storage, SIGNING_OFFSET);
            put(field!(slot.battery), BatteryMonitor::new);
            #[cfg(feature = "logs")]
            put(field!(slot.logger), crate::log::Logger::new);
        }
    }

    pub fn handle_imu(&mut self, now: Micros, s: &ImuSample) {
        self.vehicle.estimator_input().handle_imu(now, s);
        #[cfg(feature = "logs")]
        self.logger.handle_imu(s);
    }

    pub fn handle_baro(&mut self, now: Micros, s: &BaroSample) {
        self.vehicle.estimator_input().handle_baro(now, s, &self.params);
        #[cfg(feature = "logs")]
        self.logger.handle_baro(s);
    }

    pub fn handle_mag(&mut self, now: Micros, s: &MagSample) {
        self.vehicle.estimator_input().handle_mag(now, s, &self.params);
        #[cfg(feature = "logs")]
        self.logger.handle_mag(s);
    }

    /// A GPS fix. On the board its down velocity is fused apart, by
    /// [`fuse_gps_vertical`](Self::fuse_gps_vertical) in a step with room
    /// (`scheduler::SPLIT_STEPS`); elsewhere here, right after the horizontal part.
    pub fn handle_gps(&mut self, now: Micros, fix: &GpsFix) {
        let outer_s = self.vehicle.outer_period_s();
        let estimator = self.vehicle.estimator_input();
        estimator.handle_gps(now, fix, &self.params, outer_s);
        if !crate::scheduler::SPLIT_STEPS {
            estimator.fuse_gps_vertical(&self.params);
        }
    }

    /// The down velocity of the last GPS fix fused (the board's second piece of
    /// [`handle_gps`](Self::handle_gps)); whether one was waiting.
    pub fn fuse_gps_vertical(&mut self) -> bool {
        self.vehicle.estimator_input().fuse_gps_vertical(&self.params)
    }

    /// Whether a GPS fix's down velocity waits for [`fuse_gps_vertical`](Self::fuse_gps_vertical).
    pub fn gps_vertical_pending(&self) -> bool {
        self.vehicle.estimator().gps_vertical_pending()
    }

    pub fn handle_airspeed(&mut self, now: Micros, s: &AirspeedSample) {
        self.vehicle.estimator_input().handle_airspeed(now, s, &self.params);
        #[cfg(feature = "logs")]
        self.logger.handle_airspeed(s);
    }

    /// A receiver frame (the board's PPM decoder, the SITL's simulated receiver); a ground
    /// station's overrides arrive through the ground link and are merged over it per channel.
    pub fn handle_rc(&mut self, now: Micros, rc: &RcInput) {
        self.vehicle.handle_rc(now, rc, &self.params);
    }

    /// A battery-monitor sample (power module; SITL: the plant's BATTERY_STATUS).
    pub fn handle_battery(&mut self, now: Micros, s: &BatterySample) {
        self.battery.handle_sample(now, s);
    }

    /// The battery monitor (consumed charge, failsafe level).
    pub fn battery(&self) -> &BatteryMonitor {
        &self.battery
    }

    /// Run the due tasks, fastest first (the outer loop then sees this step's attitude):
    /// [`update_actuators`](Self::update_actuators) then [`update_rest`](Self::update_rest).
    pub fn update(&mut self, now: Micros) {
        self.update_actuators(now);
        self.update_rest(now);
    }

    /// The first part of [`update`](Self::update): the fast task if it is due (attitude
    /// estimate, rate loops, mixer), which is all the actuator commands of this step need.
    /// Returns them. A shell whose actuators wait on it (the SITL's lockstep plant) sends
    /// them now and calls [`update_rest`](Self::update_rest) with the same `now` while the
    /// plant steps; the core computes the same as in `update`, in the same order. Only a
    /// disarm in the rest (auto-disarm, a failsafe) sets the outputs safe after they left:
    /// they then go out safe one step later, from the next fast task, as a board's outputs
    /// written at the end of its fast loop would.
    #[inline]
    pub fn update_actuators(&mut self, now: Micros) -> ActuatorCommands {
        self.vehicle.set_mission_count(self.mission.count());
        if self.scheduler.take_due(Task::Fast, now) {
            self.vehicle.fast(now, &self.params);
        }
        self.vehicle.actuators()
    }

    /// The board's loop (firmware/src/main.rs) runs [`update`](Self::update)'s work in
    /// pieces, each call with a fresh `now`: [`update_fast`](Self::update_fast), then
    /// [`update_task`](Self::update_task) until it returns false, then
    /// [`update_ground`](Self::update_ground). Every piece after the fast task starts only if
    /// its expected cost ([`crate::scheduler::cost_us`]) ends
    /// [`ROOM_MARGIN_US`](crate::scheduler::ROOM_MARGIN_US) before the next fast deadline, as
    /// ArduPilot's AP_Scheduler runs a task only if the time left before the next fast loop
    /// covers the task's budget: so the work of a busy stretch waits for the next fast step
    /// instead of running into it. The fast task is never held. The order and the arithmetic
    /// are `update`'s; a held task runs later, and one held past its whole period skips that
    /// step (as after a stall).
    ///
    /// The fast task if it is due; whether it ran.
    pub fn update_fast(&mut self, now: Micros) -> bool {
        self.vehicle.set_mission_count(self.mission.count());
        let due = self.scheduler.take_due(Task::Fast, now);
        if due {
            // The control half comes after this step: the cruise loops hold this one.
            let light = self.scheduler.next_at(Task::OuterControl) <= now;
            self.vehicle.set_light_fast_step(light);
            self.vehicle.fast(now, &self.params);
        }
        due
    }

    /// One of the tasks after the fast one that is due at `now` and fits before the next fast
    /// deadline (in `update_rest`'s order; no piece of the outer task before a held earlier
    /// one); whether one ran.
    pub fn update_task(&mut self, now: Micros) -> bool {
        use crate::scheduler::cost_us as c;
        let pending = self.vehicle.blend_pending();
        let s = &mut self.scheduler;
        if !pending && s.next_at(Task::Outer) > now && s.next_at(Task::OuterControl) > now {
            // Nothing to blend (hover): the blend is not scheduled. Its deadline is passed
            // over without a start and without a wake-up of its own (`update_pieces_at`
            // leaves it out), so that a guidance result from the next control piece waits
            // its fast period, as the split intends, instead of a stale deadline letting the
            // blend run in the control piece's step.
            s.take_due(Task::OuterBlend, now);
        }
        let s = &self.scheduler;
        let due = |t: Task| s.next_at(t) <= now;
        let go = |t: Task, cost: u32| due(t) && s.may_start(s.next_at(t), now, cost);
        let task = if due(Task::Outer) {
            go(Task::Outer, c::OUTER_ESTIMATE).then_some(Task::Outer)
        } else if due(Task::OuterControl) {
            go(Task::OuterControl, c::OUTER_CONTROL).then_some(Task::OuterControl)
        } else {
            go(Task::OuterBlend, c::OUTER_BLEND).then_some(Task::OuterBlend)
        };
        let task = task
            .or_else(|| go(Task::Medium, c::MEDIUM).then_some(Task::Medium))
            .or_else(|| go(Task::Slow, c::SLOW).then_some(Task::Slow));
        let Some(task) = task else { return false };
        self.scheduler.started();
        self.scheduler.take_due(task, now);
        self.run_task(task, now);
        true
    }

    /// The ground side's update, if it fits before the next fast deadline: with a telemetry
    /// snapshot (a stream fell due; the streams wait with it) or without (texts, mission
    /// progress, transfer timeouts); whether it ran.
    pub fn update_ground(&mut self, now: Micros) -> bool {
        use crate::scheduler::cost_us as c;
        let snapshot = self.gcs.snapshot_due(now);
        let cost = if snapshot { c::SNAPSHOT } else { c::GROUND };
        if !self.scheduler.ground_may_start(now, cost) {
            return false;
        }
        let (gcs, mut host) = self.ground();
        gcs.update_with(now, &mut host, snapshot);
        #[cfg(feature = "logs")]
        self.log_update(now);
        true
    }

    /// Whether the shell's own deferrable work (a frame to render, a sample's fusion),
    /// expected to take `cost_us`, may start at `now` on the board's loop (see
    /// [`update_fast`](Self::update_fast)).
    pub fn fits(&self, now: Micros, cost_us: u32) -> bool {
        self.scheduler.fits(now, cost_us)
    }

    /// Whether the shell's deferrable work that has waited since `due` may start at `now`: it
    /// fits ([`fits`](Self::fits)), or it has waited
    /// [`MAX_HOLD_US`](crate::scheduler::MAX_HOLD_US) and nothing has started since the fast
    /// step, as a held task ([`crate::scheduler::Scheduler::may_start`]). A true answer counts
    /// as the work's start.
    pub fn may_start(&mut self, due: Micros, now: Micros, cost_us: u32) -> bool {
        let go = self.scheduler.may_start(due, now, cost_us);
        if go {
            self.scheduler.started();
        }
        go
    }

    /// When the board's loop next has a piece to run (see
    /// [`update_fast`](Self::update_fast)): the fast deadline, or before it a task or ground
    /// deadline whose work fits there. Never before `now`.
    pub fn update_pieces_at(&self, now: Micros) -> Micros {
        use crate::scheduler::cost_us as c;
        let s = &self.scheduler;
        let mut at = s.next_at(Task::Fast);
        for (t, cost) in [
            (Task::Outer, c::OUTER_ESTIMATE),
            (Task::OuterControl, c::OUTER_CONTROL),
            (Task::Medium, c::MEDIUM),
            (Task::Slow, c::SLOW),
        ] {
            at = at.min(s.wake_for(s.next_at(t), now, cost));
        }
        // The blend only with a guidance result to blend: in hover it wakes nothing.
        if self.vehicle.blend_pending() {
            let blend = Task::OuterBlend;
            at = at.min(s.wake_for(s.next_at(blend), now, c::OUTER_BLEND));
        }
        if let Some(ground) = self.gcs.update_at() {
            at = at.min(s.wake_for(ground, now, c::SNAPSHOT));
        }
        at.max(now)
    }

    /// Task `t` (not the fast one), as `update_rest` runs it.
    fn run_task(&mut self, t: Task, now: Micros) {
        match t {
            Task::Outer => {
                let mut src = Mission { store: &mut self.mission, storage: &mut self.storage };
                self.vehicle.auto_update(&self.params, &mut src);
                self.vehicle.outer_estimate(now, &self.params);
            }
            Task::OuterControl => self.vehicle.outer_control(now, &self.params),
            Task::OuterBlend => self.vehicle.outer_blend(&self.params),
            Task::Medium => self.medium(now),
            Task::Slow => {
                self.scheduler.refresh(&self.params);
                self.vehicle.slow(now, &self.params);
            }
            Task::Fast => {}
        }
    }

    /// The medium task with its inputs and the battery and fence checks.
    fn medium(&mut self, now: Micros) {
        // GCS failsafe input: the last ground-station heartbeat on any link.
        if let Some(t) = self.gcs.last_gcs_heartbeat() {
            self.vehicle.set_gcs_heartbeat(Some(t));
        }
        // Pre-arm input at the pre-arm checks' rate (the battery report is some hundred
        // soft-float operations on the AVR: not for every update).
        self.vehicle.set_battery_check(self.battery.arm_check(now, &self.params).err());
        self.vehicle.medium(now, &self.params);
        // Battery failsafe: announce a new level, then its action.
        if let Some(level) = self.battery.update(now, &self.params, self.vehicle.armed()) {
            let text = self.battery.failsafe_text(level);
            self.gcs.send_text_display(crate::mavlink::consts::severity::WARNING, &text);
            let situation = self.vehicle.failsafe_situation();
            let action = failsafe::battery::on_level(level, &self.params, &situation);
            self.vehicle.apply_failsafe(now, action);
        }
        if self.fence.due(now) {
            self.fence_check(now);
        }
    }

    /// The rest of [`update`](Self::update), after
    /// [`update_actuators`](Self::update_actuators) at the same `now`: the outer, medium and
    /// slow tasks when due (navigation, mode logic, failsafes, mission), the ground side and
    /// the onboard log.
    #[inline]
    pub fn update_rest(&mut self, now: Micros) {
        let due = self.scheduler.take_due_after_fast(now);
        let is_due = |t: Task| due & (1 << t as u8) != 0;
        if is_due(Task::Outer) {
            // AUTO (flight/auto.rs): the current mission item -> the hover hold point.
            let mut src = Mission { store: &mut self.mission, storage: &mut self.storage };
            self.vehicle.auto_update(&self.params, &mut src);
            self.vehicle.outer_estimate(now, &self.params);
        }
        if is_due(Task::OuterControl) {
            self.vehicle.outer_control(now, &self.params);
        }
        if is_due(Task::OuterBlend) {
            self.vehicle.outer_blend(&self.params);
        }
        if is_due(Task::Medium) {
            self.medium(now);
        }
        if is_due(Task::Slow) {
            self.scheduler.refresh(&self.params);
            self.vehicle.slow(now, &self.params);
        }
        let (gcs, mut host) = self.ground();
        gcs.update(now, &mut host);
        #[cfg(feature = "logs")]
        self.log_update(now);
    }

    /// The onboard log's records due at `now` (after the ground side's update, so that this
    /// update's texts are in its ring). Out of line: the telemetry snapshot stays off the
    /// update's stack frame.
    #[cfg(feature = "logs")]
    #[inline(never)]
    fn log_update(&mut self, now: Micros) {
        use crate::gcs::GcsHost;
        if self.storage.logs().is_none() {
            return;
        }
        let armed = self.vehicle.armed();
        if !self.logger.due(now, &self.params, armed, self.gcs.texts()) {
            return;
        }
        let mut t = crate::gcs::Telemetry::initial();
        self.ground().1.telemetry(now, &mut t);
        t.unix_boot_us = self.gcs.unix_boot_us();
        // RCOU: the pulses the shell drives, as SERVO_OUTPUT_RAW (the host's snapshot has none).
        t.servo_pwm_us = self.gcs.output_pulses_us();
        // The hover rate loops run in MC and in the transitions, the cruise loops on the wing
        // and in the transitions.
        use crate::mavlink::consts::vtol_state as vs;
        let hover =
            crate::log::hover_pids(&self.params, self.vehicle.hover_attitude(), t.rate_rad_s);
        let cruise = crate::log::cruise_pids(self.vehicle.cruise_attitude());
        let both = [hover[0], hover[1], hover[2], cruise[0], cruise[1], cruise[2]];
        let pids: &[(u8, crate::log::PidLog)] = match t.vtol_state {
            vs::MC => &hover,
            vs::FW => &cruise,
            _ => &both,
        };
        if let Some(store) = self.storage.logs() {
            self.logger.update(now, &self.params, &t, pids, self.gcs.texts(), store);
        }
    }

    /// Closes the open onboard log (a shell that ends: a LOG_DISARMED log has no other end).
    #[cfg(feature = "logs")]
    pub fn close_log(&mut self) {
        if let Some(store) = self.storage.logs() {
            self.logger.close(store);
        }
    }

    /// The geofence and rally check: the uploaded zones and rally points read from storage,
    /// the breach state, its texts and the breach action, and RTL's rally point. Out of line: its locals stay off the update's stack frame.
    #[inline(never)]
    fn fence_check(&mut self, now: Micros) {
        use crate::mavlink::consts::severity;
        let at = self.vehicle.fence_position();
        let zones = {
            let mut list = Mission { store: &mut self.fence_list, storage: &mut self.storage };
            fence::geometry::check(&mut list, at.as_ref().map(|a| &a.0), at.map(|a| a.1))
        };
        // The rally point RTL would fly to from here (RTL latches it when it starts).
        let rally = match (at, self.vehicle.home_ne()) {
            (Some((o, pos)), Some(home)) => {
                let mut list = Mission { store: &mut self.rally_list, storage: &mut self.storage };
                fence::rally::best(&mut list, &o, pos, home, &self.params)
            }
            _ => None,
        };
        self.vehicle.set_rally_point(rally);
        let input = self.vehicle.fence_input(zones);
        let d = self.fence.check(now, &self.params, &input);
        self.vehicle.set_fence_check(self.fence.arm_check(input.has_position, &self.params));
        if d.new_breaches != 0 && input.armed {
            let mut t = crate::gcs::text::Text::from_flash(crate::texts::FENCE_BREACHED);
            let names = [
                (fence::kind::ALT_MAX, crate::texts::FENCE_MAX_ALT),
                (fence::kind::ALT_MIN, crate::texts::FENCE_MIN_ALT),
                (fence::kind::CIRCLE, crate::texts::FENCE_CIRCLE),
                (fence::kind::POLYGON, crate::texts::FENCE_POLYGON),
            ];
            for (bit, name) in names {
                if d.new_breaches & bit != 0 {
                    t.push_ascii(b' ');
                    t.push_flash(name);
                }
            }
            self.gcs.send_composed_text(severity::CRITICAL, t);
        }
        if d.cleared && input.armed {
            self.gcs.send_text_display(severity::NOTICE, &crate::texts::FENCE_CLEARED);
        }
        let applied = match d.action {
            None => false,
            Some(fence::Action::Rtl) => {
                let rtl = failsafe::Action::Return { first: crate::types::FlightMode::Rtl };
                self.vehicle.apply_failsafe(now, Some(rtl));
                true
            }
            Some(fence::Action::Guided { lat_e7, lon_e7, alt_rel_m }) => {
                let g =
                    crate::flight::Goto { lat_e7, lon_e7, alt_m: alt_rel_m, alt_relative: true };
                if self.vehicle.request_goto(now, &g).is_err() {
                    // No GUIDED possible (no position): RTL's fallbacks.
                    let rtl = failsafe::Action::Return { first: crate::types::FlightMode::Rtl };
                    self.vehicle.apply_failsafe(now, Some(rtl));
                }
                true
            }
        };
        if applied {
            self.fence.action_taken(self.vehicle.mode());
        }
    }

    /// The fence's state (FENCE_STATUS).
    pub fn fence(&self) -> &Fence {
        &self.fence
    }

    /// The ground side and the core pieces it works on, borrowed apart so each handler can
    /// change the vehicle, parameters and mission while the ground side holds its own state.
    fn ground(&mut self) -> (&mut Gcs, CoreHost<'_, S>) {
        let host = CoreHost {
            vehicle: &mut self.vehicle,
            params: &mut self.params,
            storage: &mut self.storage,
            mission: &mut self.mission,
            fence_list: &mut self.fence_list,
            rally_list: &mut self.rally_list,
            fence: &mut self.fence,
            loaded_params: &mut self.loaded_params,
            params_offset: PARAMS_OFFSET,
            battery: &self.battery,
        };
        (&mut self.gcs, host)
    }

    /// Bytes received on ground link `link` (any chunking; garbage is skipped). Never panics.
    pub fn handle_link_bytes(&mut self, now: Micros, link: LinkId, bytes: &[u8]) {
        let (gcs, mut host) = self.ground();
        gcs.handle_link_bytes(now, link, bytes, &mut host);
    }

    /// One decoded MAVLink message from ground link `link` (tests, shells with own framing).
    pub fn handle_mavlink(&mut self, now: Micros, link: LinkId, header: &Header, msg: &MavMessage) {
        let (gcs, mut host) = self.ground();
        gcs.handle_message(now, link, header, msg, &mut host);
    }

    /// The next frame for ground link `link` written into `out` (at least
    /// `mavlink::MIN_SERIALIZE_BUF` = 267 bytes): its length, or `None` when nothing is due.
    pub fn poll_link_bytes(&mut self, link: LinkId, out: &mut [u8]) -> Option<usize> {
        let (gcs, mut host) = self.ground();
        gcs.poll_link_bytes(link, out, &mut host)
    }

    /// The next message for ground link `link`, as a value.
    pub fn poll_mavlink(&mut self, link: LinkId) -> Option<MavMessage> {
        let (gcs, mut host) = self.ground();
        gcs.poll_message(link, &mut host)
    }

    /// Marks ground link `link` as a link without MAVLink 2 signing (a trusted local port):
    /// once a key is set it still accepts unsigned frames and sends unsigned ones.
    pub fn set_link_unsigned(&mut self, link: LinkId, unsigned: bool) {
        self.gcs.set_link_unsigned(link, unsigned);
    }

    /// The stored mission.
    pub fn mission(&self) -> &MissionStore {
        &self.mission
    }

    /// The ground side: link counters, GCS heartbeat time.
    pub fn gcs(&self) -> &Gcs {
        &self.gcs
    }

    /// What only the shell can measure or knows, for the ground side: the main loop's load
    /// in 0.1 % (SYS_STATUS `load`).
    pub fn set_load_permille(&mut self, load: u16) {
        self.gcs.set_load_permille(load);
    }

    /// The pulses the shell's outputs carry, OUT1-8 in us (SERVO_OUTPUT_RAW, the log's RCOU):
    /// the board's output driver's, or [`crate::outputs::pulses_us`] of the commands where
    /// the shell has no outputs of its own (SITL, the harness).
    pub fn set_output_pulses_us(&mut self, pulses_us: [u16; 8]) {
        self.gcs.set_output_pulses_us(pulses_us);
    }

    /// [`set_output_pulses_us`](Self::set_output_pulses_us) with the pulses the board's
    /// outputs would carry for the current commands: for a shell with no outputs of its own
    /// (SITL, the harness). Call it after each update.
    pub fn set_output_pulses_from_commands(&mut self) {
        let ranges = crate::outputs::Ranges::from_params(&self.params);
        let live = self.vehicle.motors_live();
        let pulses = crate::outputs::pulses_us(&self.actuators(), live, &ranges);
        self.gcs.set_output_pulses_us(pulses);
    }

    /// The shell's own error counters, sent as SYS_STATUS `errors_count1..4` (MAVLink leaves
    /// their meaning to the autopilot). The board's: GPS frames with a bad checksum, GPS
    /// bytes outside any frame, RC (PPM) frames rejected, telemetry bytes lost to a full
    /// receive ring (firmware/README.md, "Error counters").
    pub fn set_error_counts(&mut self, counts: [u16; 4]) {
        self.gcs.set_error_counts(counts);
    }

    /// Unix time at boot, us (SYSTEM_TIME): the wall clock (SITL) or GPS time (board).
    pub fn set_unix_boot_us(&mut self, unix_us: u64) {
        self.gcs.set_unix_boot_us(unix_us);
    }

    /// The board's unique id (AUTOPILOT_VERSION `uid`).
    pub fn set_uid(&mut self, uid: u64) {
        self.gcs.set_uid(uid);
    }

    /// A shell's own message (a driver fault, a dead plant) as STATUSTEXT on every link.
    pub fn send_text(&mut self, severity: u8, text: &str) {
        self.gcs.send_text(severity, text);
    }

    /// [`send_text`](Self::send_text) of a formatted text (cut to 50 characters): for a shell
    /// whose texts are not `&str` in RAM (the AVR firmware keeps its own in flash).
    pub fn send_text_display(&mut self, severity: u8, text: &dyn core::fmt::Display) {
        self.gcs.send_text_display(severity, text);
    }

    /// Direct access for tests; a shell uses the methods above.
    #[cfg(any(test, feature = "test-support"))]
    pub fn gcs_mut(&mut self) -> &mut Gcs {
        &mut self.gcs
    }

    /// When `update` is next due: the earliest task or ground-side deadline, never before
    /// `now` (an overdue one gives `now`), so a shell can sleep `at - now` without checks.
    /// `None` would mean nothing is scheduled; the flight tasks always are, so a running
    /// autopilot always answers `Some`.
    pub fn poll_at(&self, now: Micros) -> Option<Micros> {
        let tasks = self.scheduler.poll_at();
        let next = self.gcs.poll_at().map_or(tasks, |ground| ground.min(tasks));
        Some(next.max(now))
    }

    /// When `update` is next due, leaving out replies that are queued for the links (those
    /// need only `poll_link_bytes`): for a shell whose link is slower than the core's output,
    /// which sends as the line frees and sleeps until this. Never before `now`.
    pub fn update_at(&self, now: Micros) -> Micros {
        let tasks = self.scheduler.poll_at();
        let next = self.gcs.update_at().map_or(tasks, |ground| ground.min(tasks));
        next.max(now)
    }

    /// Actuator commands in wire order.
    pub fn actuators(&self) -> ActuatorCommands {
        self.vehicle.actuators()
    }

    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// Direct access for tests and scenarios (requests without a ground station); the shells
    /// go through `handle_*` and the ground side.
    #[cfg(any(test, feature = "test-support"))]
    pub fn vehicle_mut(&mut self) -> &mut Vehicle {
        &mut self.vehicle
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Change parameters without persisting them (tests, scenarios). Derived constants follow
    /// within one medium-task period.
    #[cfg(any(test, feature = "test-support"))]
    pub fn params_mut(&mut self) -> &mut Params {
        &mut self.params
    }

    /// Set one parameter by index and persist it, as PARAM_SET does.
    /// `Err(NotSaved)`: the value is in force but will not survive a restart.
    pub fn set_param(&mut self, index: usize, value: f32) -> Result<(), SetParamError> {
        self.ground().1.set_and_save_param(index, value)
    }

    /// Persist every parameter.
    pub fn save_params(&mut self) -> Result<(), StorageError> {
        self.params.save(&mut self.storage, PARAMS_OFFSET)?;
        self.loaded_params = crate::params::COUNT;
        Ok(())
    }

    /// How many parameters came from storage at start.
    pub fn loaded_params(&self) -> usize {
        self.loaded_params
    }

    pub fn storage(&self) -> &S {
        &self.storage
    }

    #[cfg(any(test, feature = "test-support"))]
    pub fn storage_mut(&mut self) -> &mut S {
        &mut self.storage
    }
}

/// Does not run: it stops compiling when `Autopilot` gets a field that `init_in_place` does
/// not know, because that field would be left uninitialised.
#[allow(dead_code)]
fn _every_field_written<S: Storage>(ap: &Autopilot<S>) {
    let Autopilot {
        storage: _,
        params: _,
        vehicle: _,
        scheduler: _,
        loaded_params: _,
        gcs: _,
        battery: _,
        mission: _,
        fence_list: _,
        rally_list: _,
        fence: _,
        #[cfg(feature = "logs")]
            logger: _,
    } = ap;
}

/// `dst.write(make())` out of line, so that each part's temporaries take stack only while it
/// is built (inlined, LLVM gives every part its own slot in one frame). `dst` is a `&mut`, which
/// tells LLVM it aliases nothing, so it can build the part right there instead of on the stack.
#[inline(never)]
fn put<T>(dst: &mut MaybeUninit<T>, make: impl FnOnce() -> T) {
    dst.write(make());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamId;
    use crate::storage::RamStorage;

    #[test]
    fn parameters_persist_across_restart() {
        let mut ap = Autopilot::new(RamStorage::<2048>::new(), Micros(0));
        assert_eq!(ap.loaded_params(), 0);
        ap.set_param(ParamId::Q_A_RAT_RLL_P as usize, 3.5).unwrap();
        assert!(ap.set_param(ParamId::Q_A_RAT_RLL_P as usize, -1.0).is_err());
        let storage = RamStorage { bytes: ap.storage().bytes };
        let ap2 = Autopilot::new(storage, Micros(0));
        assert_eq!(ap2.params().get(ParamId::Q_A_RAT_RLL_P), 3.5);
        assert_eq!(ap2.loaded_params(), crate::params::COUNT);
    }

    #[test]
    fn poll_at_is_the_next_task_deadline_and_never_in_the_past() {
        // A shell's step: update, then send whatever the ground side queued.
        fn step(ap: &mut Autopilot<RamStorage<2048>>, now: Micros) {
            ap.update(now);
            let mut frame = [0u8; crate::mavlink::MIN_SERIALIZE_BUF];
            for link in 0..crate::gcs::MAX_LINKS {
                while ap.poll_link_bytes(link as LinkId, &mut frame).is_some() {}
            }
        }
        let mut ap = Autopilot::new(RamStorage::<2048>::new(), Micros(0));
        assert_eq!(ap.poll_at(Micros(0)), Some(Micros(0)));
        step(&mut ap, Micros(0));
        let fast_us = (1.0e6 / ap.params().get(ParamId::SCHED_FAST_HZ)) as u64;
        assert_eq!(ap.poll_at(Micros(0)), Some(Micros(fast_us)));
        // Overdue: now.
        assert_eq!(ap.poll_at(Micros(7 * fast_us)), Some(Micros(7 * fast_us)));
        // Jumping from deadline to deadline: each update consumes what was due (no busy
        // loop), and a second of flight takes the fast steps plus a few ground deadlines.
        let mut now = Micros(0);
        let mut wakeups = 0;
        while now < Micros(1_000_000) {
            now = ap.poll_at(now).unwrap();
            step(&mut ap, now);
            assert!(ap.poll_at(now).unwrap() > now, "still due after update at {now:?}");
            wakeups += 1;
        }
        assert!((100..=200).contains(&wakeups), "{wakeups} wake-ups in 1 s");
    }

    #[test]
    fn board_pieces_end_before_the_next_fast_step_and_keep_their_rates() {
        use crate::scheduler::{cost_us as c, ROOM_MARGIN_US};
        // The board's loop on a clock that each piece advances by its expected cost (the
        // fast task with the outputs 3.8 ms, the longest seen on the board), with the
        // board's rates and split outer task.
        const FAST_US: u64 = 3_800;
        let mut ap = Autopilot::new(RamStorage::<2048>::new(), Micros(0));
        ap.set_param(ParamId::SCHED_OUTER_HZ as usize, 10.0).unwrap();
        ap.scheduler = Scheduler::with_steps(&ap.params, Micros(0), true);
        let mut counts = [0u32; 6];
        let (mut now, mut wakeups, mut longest_run) = (Micros(0), 0u32, 0u64);
        let mut counts_snapshots = 0u32;
        while now < Micros(2_000_000) {
            let start = now;
            if ap.update_fast(now) {
                counts[Task::Fast as usize] += 1;
                now = now.plus_us(FAST_US);
            }
            let next_fast = ap.scheduler.next_at(Task::Fast);
            loop {
                let before = ap.scheduler;
                if !ap.update_task(now) {
                    break;
                }
                let t = crate::scheduler::TASKS[1..]
                    .iter()
                    .copied()
                    .find(|&t| before.next_at(t) != ap.scheduler.next_at(t))
                    .unwrap();
                counts[t as usize] += 1;
                let cost = match t {
                    Task::Outer => c::OUTER_ESTIMATE,
                    Task::OuterControl => c::OUTER_CONTROL,
                    Task::OuterBlend => c::OUTER_BLEND,
                    Task::Medium => c::MEDIUM,
                    _ => c::SLOW,
                };
                now = now.plus_us(u64::from(cost));
                assert!(now.0 + ROOM_MARGIN_US <= next_fast.0, "{t:?} ran into the fast step");
            }
            let snapshot = ap.gcs.snapshot_due(now);
            if ap.update_ground(now) && snapshot {
                counts_snapshots += 1;
                now = now.plus_us(u64::from(c::SNAPSHOT));
                assert!(now.0 + ROOM_MARGIN_US <= next_fast.0, "the snapshot ran into it");
            }
            // Frames as the board's transmit path renders them: each only with room.
            let mut frame = [0u8; crate::mavlink::MIN_SERIALIZE_BUF];
            while ap.fits(now, c::FRAME) && ap.poll_link_bytes(0, &mut frame).is_some() {
                now = now.plus_us(u64::from(c::FRAME));
                assert!(now.0 + ROOM_MARGIN_US <= next_fast.0, "a frame ran into it");
            }
            longest_run = longest_run.max(now.0 - start.0);
            let next = ap.update_pieces_at(now);
            assert!(next > start, "woke at {start:?} for nothing");
            now = next;
            wakeups += 1;
        }
        // Nothing skipped: every task at its rate (outer estimate and control 10 Hz, medium
        // 10, slow 1). The blend never: on the ground in hover the guidance leaves nothing to
        // blend, and a blend with nothing pending is not scheduled (`update_task`), so it
        // neither starts nor wakes the loop (`update_pieces_at`).
        assert_eq!(counts, [200, 20, 20, 2, 20, 0]);
        // A run is the fast step and what fits after it: within the 8 ms worst-step budget.
        assert!(longest_run <= 10_000 - ROOM_MARGIN_US, "longest run {longest_run} us");
        assert!(wakeups <= 2 * 200, "{wakeups} wake-ups in 2 s");
        // The disarmed streams without a ground station: the heartbeat at 1 Hz at least.
        assert!(counts_snapshots >= 2, "{counts_snapshots} snapshots in 2 s");
    }

    #[test]
    fn board_blend_runs_only_after_a_guidance_result_and_a_step_later() {
        // The board's loop (split outer task, outer rate 10 Hz) on an idealized clock: in the
        // first half second the guidance leaves nothing to blend (hover), in the second each
        // control piece leaves a result, as in a transition.
        let mut ap = Autopilot::new(RamStorage::<2048>::new(), Micros(0));
        ap.set_param(ParamId::SCHED_OUTER_HZ as usize, 10.0).unwrap();
        ap.scheduler = Scheduler::with_steps(&ap.params, Micros(0), true);
        let period = ap.scheduler.period_us(Task::OuterControl);
        let (mut controls, mut blends) = (std::vec::Vec::new(), std::vec::Vec::new());
        let mut now = Micros(0);
        while now < Micros(1_000_000) {
            ap.update_fast(now);
            loop {
                let before = ap.scheduler.next_at(Task::OuterControl);
                let pending = ap.vehicle.blend_pending();
                if !ap.update_task(now) {
                    break;
                }
                if pending && !ap.vehicle.blend_pending() {
                    blends.push(now);
                }
                if before != ap.scheduler.next_at(Task::OuterControl) {
                    controls.push(now);
                    if now >= Micros(500_000) {
                        ap.vehicle.leave_blend_pending();
                    }
                }
            }
            ap.update_ground(now);
            let mut frame = [0u8; crate::mavlink::MIN_SERIALIZE_BUF];
            while ap.poll_link_bytes(0, &mut frame).is_some() {}
            let next = ap.update_pieces_at(now);
            assert!(next > now, "woke at {now:?} for nothing");
            now = next;
        }
        let late: std::vec::Vec<_> = controls.iter().filter(|&&t| t >= Micros(500_000)).collect();
        assert_eq!(controls.len(), 10);
        // No blend in hover; after each result exactly one, in a later step than the
        // guidance's and before the next control piece.
        assert_eq!(blends.len(), late.len(), "controls {controls:?} blends {blends:?}");
        for (c, b) in late.iter().zip(&blends) {
            assert!(**c < *b && b.0 < c.0 + period, "control at {c:?}, blend at {b:?}");
        }
    }

    #[test]
    fn update_at_leaves_out_replies_that_wait_for_the_line() {
        let mut ap = Autopilot::new(RamStorage::<2048>::new(), Micros(0));
        ap.update(Micros(0));
        let mut frame = [0u8; crate::mavlink::MIN_SERIALIZE_BUF];
        for link in 0..crate::gcs::MAX_LINKS {
            while ap.poll_link_bytes(link as LinkId, &mut frame).is_some() {}
        }
        let next_update = ap.update_at(Micros(0));
        assert!(next_update > Micros(0));
        // A TIMESYNC request queues an answer: due at once for poll_link_bytes, no update.
        let req = crate::mavlink::MavMessage::TIMESYNC(crate::mavlink::messages::TIMESYNC_DATA {
            tc1: 0,
            ts1: 42,
            ..Default::default()
        });
        let n =
            crate::mavlink::serialize(crate::mavlink::Version::V2, 0, 255, 190, &req, &mut frame)
                .unwrap();
        ap.handle_link_bytes(Micros(0), 0, &frame[..n]);
        assert_eq!(ap.poll_at(Micros(0)), Some(Micros(0)));
        assert_eq!(ap.update_at(Micros(0)), next_update);
        assert!(ap.poll_link_bytes(0, &mut frame).is_some());
        assert_eq!(ap.poll_at(Micros(0)), Some(next_update));
        // A second later, updated every fast step but never polled (the line is full): the
        // streams are due and wait for the line; the update is due at the next fast step.
        let fast_us = (1.0e6 / ap.params().get(ParamId::SCHED_FAST_HZ)) as u64;
        let mut now = Micros(0);
        while now < Micros(1_000_000) {
            now = now.plus_us(fast_us);
            ap.update(now);
        }
        assert_eq!(ap.poll_at(now), Some(now), "streams are due");
        assert_eq!(ap.update_at(now), now.plus_us(fast_us));
    }

    /// Storage whose writes fail (a worn EEPROM, a full disk).
    struct ReadOnlyStorage(RamStorage<2048>);

    impl Storage for ReadOnlyStorage {
        fn capacity(&self) -> usize {
            self.0.capacity()
        }
        fn read(&mut self, offset: usize, buf: &mut [u8]) -> Result<(), StorageError> {
            self.0.read(offset, buf)
        }
        fn write(&mut self, _offset: usize, _data: &[u8]) -> Result<(), StorageError> {
            Err(StorageError::Io)
        }
    }

    #[test]
    fn set_param_reports_a_failed_save_and_keeps_the_value() {
        let mut ap = Autopilot::new(ReadOnlyStorage(RamStorage::new()), Micros(0));
        let i = ParamId::Q_A_RAT_RLL_P as usize;
        assert_eq!(ap.set_param(i, 3.5), Err(SetParamError::NotSaved));
        assert_eq!(ap.params().get(ParamId::Q_A_RAT_RLL_P), 3.5);
        assert_eq!(ap.loaded_params(), 0);
        assert!(matches!(ap.set_param(i, -1.0), Err(SetParamError::Rejected(_))));
        assert_eq!(ap.params().get(ParamId::Q_A_RAT_RLL_P), 3.5);
    }

    #[test]
    fn init_in_place_overwrites_a_dirty_slot_like_new() {
        let mut ap = Autopilot::new(RamStorage::<2048>::new(), Micros(0));
        ap.set_param(ParamId::SYSID_THISMAV as usize, 7.0).unwrap();
        let bytes = ap.storage().bytes;
        let mut slot = core::mem::MaybeUninit::<Autopilot<RamStorage<2048>>>::uninit();
        // SAFETY: a valid, aligned slot; garbage first, as after a reset in a static.
        let ap2 = unsafe {
            slot.as_mut_ptr().cast::<u8>().write_bytes(0xA5, core::mem::size_of_val(&slot));
            Autopilot::init_in_place(slot.as_mut_ptr(), RamStorage { bytes }, Micros(5));
            slot.assume_init()
        };
        let fresh = Autopilot::new(RamStorage { bytes }, Micros(5));
        assert_eq!(ap2.params(), fresh.params());
        assert_eq!(ap2.loaded_params(), crate::params::COUNT);
        assert_eq!(ap2.gcs().system_id(), 7);
        assert_eq!(ap2.poll_at(Micros(5)), fresh.poll_at(Micros(5)));
        assert_eq!(ap2.vehicle().status(), fresh.vehicle().status());
    }
}
