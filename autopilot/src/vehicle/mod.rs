//! The flight state machine: mode, arming, landed state, home, failsafes, and the per-task
//! flight code that turns pilot input and mode into controller targets and actuator commands.
//!
//! Requests (`request_*`) come from the GCS code and the RC shell and answer at once; they
//! change targets that the scheduled tasks (`fast`, `outer`, `medium`, `slow`, called by
//! [`Autopilot`](crate::autopilot::Autopilot)) act on.

pub mod arming;
pub mod auto;
pub mod cruise;
pub mod events;
mod flight;
mod fw_commands;
pub mod land_detect;
pub mod rc;
pub mod status;
#[cfg(test)]
mod tests;

pub use arming::{ArmError, PreArmFailures};
pub use events::{Severity, VehicleEvent};
pub use fw_commands::Goto;
pub use status::{
    BatteryStatus, CommandError, Home, LandedState, ModeError, NavStatus, VehicleStatus, VtolState,
};

use crate::battery::ArmBlock;
use crate::control::attitude::{AttitudeController, AttitudeTarget};
use crate::control::cruise::CruiseAttitude;
use crate::control::mixer::{MixerGeometry, MixerLimits};
use crate::control::navigation::Navigator;
use crate::control::position::PositionController;
use crate::control::transition::Transition;
use crate::estimation::{Estimator, Health, NavEstimate};
use crate::failsafe::gcs::GcsFailsafe;
use crate::params::{ParamId as P, Params};
use crate::types::actuators::ActuatorCommands;
use crate::types::modes::FlightMode;
use crate::types::sensors::RcInput;
use crate::types::time::Micros;
use events::EventQueue;
use land_detect::LandDetector;
use rc::RcState;

/// Highest take-off altitude accepted, m above home (assumed: well inside a VLOS flight).
const TAKEOFF_ALT_MAX_M: f32 = 500.0;
const TAKEOFF_ALT_MIN_M: f32 = 0.5;

/// Parameters the request methods need between scheduled tasks (refreshed by `medium`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct RequestConfig {
    arming_check: u16,
    fs_short_s: f32,
    alt_hold_rtl_m: f32,
    loiter_rad_m: f32,
    /// Home closer than this in hover: RTL is flown as QRTL (two stopping distances at
    /// AIRSPEED_CRUISE: a transition there would overfly home), m.
    rtl_trans_m: f32,
}

impl RequestConfig {
    fn from_params(p: &Params) -> Self {
        RequestConfig {
            arming_check: p.get(P::ARMING_CHECK) as u16,
            fs_short_s: p.get(P::FS_SHORT_TIMEOUT),
            alt_hold_rtl_m: p.get(P::ALT_HOLD_RTL),
            loiter_rad_m: p.get(P::WP_LOITER_RAD),
            rtl_trans_m: 2.0
                * crate::control::transition::stopping_distance_m(p, &p.get(P::AIRSPEED_CRUISE)),
        }
    }
}

/// Home in the estimator's NED frame.
#[derive(Clone, Copy, Debug, PartialEq)]
struct HomeNed {
    home: Home,
    north_m: f32,
    east_m: f32,
    down_m: f32,
    /// NED coordinates resolved against the origin.
    resolved: bool,
}

pub struct Vehicle {
    mode: FlightMode,
    armed: bool,
    landed: LandedState,
    est: Estimator,
    att_ctl: AttitudeController,
    pos_ctl: PositionController,
    geom: MixerGeometry,
    limits: MixerLimits,
    att_target: AttitudeTarget,
    /// Collective thrust demand from the outer loop, N.
    thrust_n: f32,
    outputs: ActuatorCommands,
    home: Option<HomeNed>,
    /// Latched horizontal hold point (NE, m) and height (NED down, m).
    hold_north_m: f32,
    hold_east_m: f32,
    hold_down_m: f32,
    /// True while the pilot's sticks drive velocity / climb (the hold is re-latched on release).
    stick_h_active: bool,
    stick_v_active: bool,
    yaw_target_rad: f32,
    /// Take-off altitude target (NED down, m) while a take-off is in progress.
    takeoff_down_m: Option<f32>,
    land_det: LandDetector,
    rc: RcState,
    events: EventQueue,
    cfg: RequestConfig,
    nav: NavStatus,
    /// Seconds armed on the ground with the throttle low (auto-disarm).
    idle_s: f32,
    /// Descent commanded in the last outer step (for the land detector).
    descending: bool,
    /// Last ground-station heartbeat (any link), for the GCS failsafe.
    gcs_heartbeat: Option<Micros>,
    /// GCS failsafe already acted on the current loss.
    gcs_fs: GcsFailsafe,
    /// The battery monitor's pre-arm verdict (`Autopilot` passes it before each use).
    battery_block: Option<ArmBlock>,
    /// Health bits already reported by `slow`.
    reported_health: u16,
    last_fast: Option<Micros>,
    last_outer: Option<Micros>,
    last_medium: Option<Micros>,
    outer_period_s: f32,
    /// AUTO's mission executor (auto.rs).
    auto: auto::AutoState,
    /// Fixed-wing side (cruise.rs): cruise attitude PIDs, navigator, transition, references.
    cruise: CruiseAttitude,
    navr: Navigator,
    trans: Transition,
    fw: cruise::FwState,
}

impl Vehicle {
    pub fn new(params: &Params) -> Self {
        Vehicle {
            mode: FlightMode::QStabilize,
            armed: false,
            landed: LandedState::OnGround,
            est: Estimator::new(),
            att_ctl: AttitudeController::new(),
            pos_ctl: PositionController::new(),
            geom: MixerGeometry::from_params(params),
            limits: MixerLimits::default(),
            att_target: AttitudeTarget::default(),
            thrust_n: 0.0,
            outputs: ActuatorCommands::SAFE,
            home: None,
            hold_north_m: 0.0,
            hold_east_m: 0.0,
            hold_down_m: 0.0,
            stick_h_active: false,
            stick_v_active: false,
            yaw_target_rad: 0.0,
            takeoff_down_m: None,
            land_det: LandDetector::default(),
            rc: RcState::default(),
            events: EventQueue::new(),
            cfg: RequestConfig::from_params(params),
            nav: NavStatus::default(),
            idle_s: 0.0,
            descending: false,
            gcs_heartbeat: None,
            gcs_fs: GcsFailsafe::default(),
            battery_block: None,
            reported_health: 0,
            last_fast: None,
            last_outer: None,
            last_medium: None,
            outer_period_s: 1.0 / params.get(P::SCHED_OUTER_HZ),
            auto: auto::AutoState::default(),
            cruise: CruiseAttitude::new(),
            navr: Navigator::new(),
            trans: Transition::new(),
            fw: cruise::FwState::default(),
        }
    }

    // ----- getters -----

    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    pub fn armed(&self) -> bool {
        self.armed
    }

    pub fn estimate(&self) -> &NavEstimate {
        self.est.estimate()
    }

    pub fn estimator(&self) -> &Estimator {
        &self.est
    }

    /// Mutable estimator (sensor input goes through `Autopilot::handle_*`; tests use this to
    /// force a start attitude).
    pub fn estimator_mut(&mut self) -> &mut Estimator {
        &mut self.est
    }

    pub fn actuators(&self) -> ActuatorCommands {
        self.outputs
    }

    pub fn home(&self) -> Option<Home> {
        self.home.map(|h| h.home)
    }

    /// The last valid RC input, for RC_CHANNELS (gcs-core).
    pub fn rc_input(&self) -> Option<RcInput> {
        self.rc.last_input()
    }

    pub fn landed_state(&self) -> LandedState {
        self.landed
    }

    /// The attitude target of the last outer step.
    pub fn attitude_target(&self) -> &AttitudeTarget {
        &self.att_target
    }

    pub fn poll_event(&mut self) -> Option<VehicleEvent> {
        self.events.pop()
    }

    pub fn status(&self) -> VehicleStatus {
        let now = self.last_fast.unwrap_or(Micros::ZERO);
        let fails = self.prearm_failures(now);
        let c = &self.outputs.0;
        VehicleStatus {
            mode: self.mode,
            armed: self.armed,
            landed: self.landed,
            vtol: self.trans.state(),
            prearm_ok: fails.is_empty(),
            prearm_failures: fails,
            health: self.est.estimate().health,
            battery: None,
            nav: self.nav,
            throttle: (c[0] + c[1] + c[2]) * (1.0 / 3.0),
            rc_failsafe: self.rc.short_failsafe,
        }
    }

    // ----- inputs -----

    pub fn handle_rc(&mut self, now: Micros, rc: &RcInput, p: &Params) {
        self.rc.handle(now, rc, p);
    }

    /// Sensor input for the estimator (the `Autopilot` forwards `handle_*` here).
    pub fn sensors(&mut self) -> &mut Estimator {
        &mut self.est
    }

    /// The time of the last ground-station heartbeat (the `Autopilot` passes the GCS side's
    /// value before each medium task). `None`: never seen, so no GCS failsafe (as ArduPilot).
    pub fn set_gcs_heartbeat(&mut self, last: Option<Micros>) {
        self.gcs_heartbeat = last;
    }

    /// The battery monitor's pre-arm check (`None`: passes, or no monitor). The `Autopilot`
    /// passes it before each task run and each ground command.
    pub fn set_battery_check(&mut self, block: Option<ArmBlock>) {
        self.battery_block = block;
    }

    pub(crate) fn outer_period_s(&self) -> f32 {
        self.outer_period_s
    }

    // ----- requests -----

    /// Change mode. A fixed-wing mode chosen in hover starts the forward transition, a Q mode
    /// chosen in FW the back transition (cruise.rs); fixed-wing modes need to be flying.
    pub fn request_mode(&mut self, now: Micros, mut mode: FlightMode) -> Result<(), ModeError> {
        let _ = now;
        if mode == self.mode {
            return Ok(());
        }
        let h = self.est.estimate().health;
        let on_ground_armed = self.armed && self.landed == LandedState::OnGround;
        match mode {
            FlightMode::Manual | FlightMode::Stabilize | FlightMode::Fbwa => {
                if on_ground_armed {
                    return Err(ModeError::OnGround);
                }
            }
            FlightMode::Rtl => {
                if !h.has(Health::HORIZ_POS | Health::VERT_POS) {
                    return Err(ModeError::NeedsPosition);
                }
                if self.home.is_none() {
                    return Err(ModeError::NeedsHome);
                }
                if on_ground_armed {
                    return Err(ModeError::OnGround);
                }
                // In hover near home a transition would overfly it: QRTL (ArduPlane's
                // Q_RTL_MODE 1 lands vertically anyway).
                if !self.trans.fw_or_to_fw() && self.home_within_rtl_transition() {
                    mode = FlightMode::QRtl;
                    if mode == self.mode {
                        return Ok(());
                    }
                }
            }
            // AUTO (auto.rs): hover mission flight needs position, home and a mission.
            FlightMode::Auto => {
                if !h.has(Health::HORIZ_POS | Health::VERT_POS) {
                    return Err(ModeError::NeedsPosition);
                }
                if self.home.is_none() {
                    return Err(ModeError::NeedsHome);
                }
                if self.auto.count < 2 {
                    return Err(ModeError::NeedsMission);
                }
                self.auto.restart();
                let p = self.est.estimate().pos_ned_m;
                self.auto.set_previous_point([p.x, p.y]);
            }
            FlightMode::QLoiter | FlightMode::Guided => {
                if !h.has(Health::HORIZ_POS | Health::VERT_POS) {
                    return Err(ModeError::NeedsPosition);
                }
            }
            FlightMode::QRtl => {
                if !h.has(Health::HORIZ_POS | Health::VERT_POS) {
                    return Err(ModeError::NeedsPosition);
                }
                if self.home.is_none() {
                    return Err(ModeError::NeedsHome);
                }
            }
            FlightMode::QHover => {
                if !h.has(Health::VERT_POS) {
                    return Err(ModeError::NeedsAltitude);
                }
            }
            // Always accepted: the pilot's and the failsafes' way down.
            FlightMode::QStabilize | FlightMode::QLand => {}
        }
        self.enter_mode(mode);
        Ok(())
    }

    /// Arm. `force` skips the pre-arm checks (MAVLink param2 = 21196).
    pub fn request_arm(&mut self, now: Micros, force: bool) -> Result<(), ArmError> {
        if self.armed {
            return Ok(());
        }
        if !force {
            let fails = self.prearm_failures(now);
            if !fails.is_empty() {
                for t in fails.texts() {
                    self.events.push(Severity::Critical, t);
                }
                return Err(ArmError::PreArm(fails));
            }
        }
        self.armed = true;
        self.landed = LandedState::OnGround;
        self.idle_s = 0.0;
        self.takeoff_down_m = None;
        self.reset_controllers();
        // ArduPilot sets home where it arms (unless the GCS set one).
        if self.home.is_none() {
            self.set_home_here();
        }
        self.events.push(Severity::Info, "Arming motors");
        Ok(())
    }

    /// Disarm. In the air only with `force`.
    pub fn request_disarm(&mut self, now: Micros, force: bool) -> Result<(), ArmError> {
        let _ = now;
        if !self.armed {
            return Ok(());
        }
        if !force && self.landed != LandedState::OnGround {
            return Err(ArmError::Flying);
        }
        self.disarm("Disarming motors");
        Ok(())
    }

    /// VTOL take-off to `alt_m` above home, then hold there (GUIDED, QLOITER or QHOVER).
    pub fn request_takeoff(&mut self, now: Micros, alt_m: f32) -> Result<(), CommandError> {
        let _ = now;
        if !self.armed {
            return Err(CommandError::NotArmed);
        }
        if !matches!(self.mode, FlightMode::Guided | FlightMode::QLoiter | FlightMode::QHover) {
            return Err(CommandError::WrongMode);
        }
        if self.landed != LandedState::OnGround {
            return Err(CommandError::AlreadyFlying);
        }
        if !(TAKEOFF_ALT_MIN_M..=TAKEOFF_ALT_MAX_M).contains(&alt_m) {
            return Err(CommandError::BadAltitude);
        }
        let home_down = self.home.filter(|h| h.resolved).map_or(0.0, |h| h.down_m);
        let down = home_down - alt_m;
        self.takeoff_down_m = Some(down);
        self.landed = LandedState::Takeoff;
        self.reset_controllers();
        self.latch_hold();
        self.events.push(Severity::Info, "Takeoff started");
        Ok(())
    }

    /// Vertical landing where the vehicle is (QLAND).
    pub fn request_land(&mut self, now: Micros) -> Result<(), CommandError> {
        self.request_mode(now, FlightMode::QLand).map_err(CommandError::Mode)
    }

    /// Return to launch: in FW, RTL (fly home, back transition, land); in hover, QRTL.
    pub fn request_rtl(&mut self, now: Micros) -> Result<(), CommandError> {
        let m = if self.trans.fw_or_to_fw() { FlightMode::Rtl } else { FlightMode::QRtl };
        self.request_mode(now, m).map_err(CommandError::Mode)
    }

    /// Set home (GCS `DO_SET_HOME`). Always inlined: 22 bytes of arguments would cross the
    /// AVR backend's 18-byte stack-argument bug (firmware notes).
    #[inline(always)]
    pub fn set_home(&mut self, now: Micros, lat_e7: i32, lon_e7: i32, alt_msl_m: f32) {
        let _ = now;
        self.set_home_to(&Home { lat_e7, lon_e7, alt_msl_m });
    }

    /// Set home from a [`Home`] value.
    pub fn set_home_to(&mut self, home: &Home) {
        self.home =
            Some(HomeNed { home: *home, north_m: 0.0, east_m: 0.0, down_m: 0.0, resolved: false });
        self.resolve_home();
        self.events.push(Severity::Info, "Home set");
    }

    // ----- internals shared with flight.rs -----

    fn set_home_here(&mut self) {
        let e = *self.est.estimate();
        if self.est.origin().is_some() && e.health.has(Health::HORIZ_POS) {
            self.home = Some(HomeNed {
                home: Home { lat_e7: e.lat_e7, lon_e7: e.lon_e7, alt_msl_m: e.alt_msl_m },
                north_m: e.pos_ned_m.x,
                east_m: e.pos_ned_m.y,
                down_m: e.pos_ned_m.z,
                resolved: true,
            });
            self.est.set_home_down(e.pos_ned_m.z);
        }
    }

    fn resolve_home(&mut self) {
        let Some(o) = self.est.origin().copied() else { return };
        if let Some(h) = self.home.as_mut() {
            if !h.resolved {
                let (n, e) = o.to_ne(h.home.lat_e7, h.home.lon_e7);
                h.north_m = n;
                h.east_m = e;
                h.down_m = o.alt_msl_m - h.home.alt_msl_m;
                h.resolved = true;
                self.est.set_home_down(h.down_m);
            }
        }
    }

    /// Hold the current position, height and heading.
    fn latch_hold(&mut self) {
        let e = self.est.estimate();
        self.hold_north_m = e.pos_ned_m.x;
        self.hold_east_m = e.pos_ned_m.y;
        self.hold_down_m = e.pos_ned_m.z;
        self.yaw_target_rad = e.euler_rad.z;
        self.stick_h_active = false;
        self.stick_v_active = false;
    }

    fn reset_controllers(&mut self) {
        self.att_ctl.reset();
        self.pos_ctl.reset();
        self.land_det.reset();
        self.limits = MixerLimits::default();
    }

    fn disarm(&mut self, text: &'static str) {
        self.armed = false;
        self.landed = LandedState::OnGround;
        self.takeoff_down_m = None;
        self.outputs = ActuatorCommands::SAFE;
        self.trans = Transition::new();
        self.fw.reset();
        self.reset_controllers();
        self.events.push(Severity::Info, text);
    }

    fn enter_mode(&mut self, mode: FlightMode) {
        let holds_point = |m: FlightMode| {
            matches!(
                m,
                FlightMode::QLoiter | FlightMode::Guided | FlightMode::QLand | FlightMode::Auto
            )
        };
        // From one position-holding mode to another the held point stays (QLOITER -> QLAND
        // lands on the loiter point, not wherever the last gust left the vehicle).
        let keep = holds_point(self.mode) && holds_point(mode) && !self.stick_h_active;
        let (n, e) = (self.hold_north_m, self.hold_east_m);
        self.mode = mode;
        // Hold where we are; modes refine their targets in the next outer step.
        self.latch_hold();
        if keep {
            self.hold_north_m = n;
            self.hold_east_m = e;
        }
        if mode != FlightMode::Guided && mode != FlightMode::QLoiter && mode != FlightMode::QHover {
            self.takeoff_down_m = None;
            if self.landed == LandedState::Takeoff {
                self.landed = LandedState::InAir;
            }
        }
        self.events.push(Severity::Info, mode_text(mode));
        self.transition_for_mode(mode);
    }

    /// The pre-arm checks now (ARMING_CHECK selects the sensor checks; the mode, throttle,
    /// RC-failsafe and battery checks always apply).
    pub fn prearm_failures(&self, now: Micros) -> PreArmFailures {
        let h = self.est.estimate().health;
        let mask = self.cfg.arming_check;
        let all = mask & 1 != 0;
        let on = |bit: u16| all || mask & bit != 0;
        let mut f = 0u16;
        if on(16) {
            if !h.has(Health::GYRO) {
                f |= PreArmFailures::GYRO;
            }
            if !h.has(Health::ACCEL) {
                f |= PreArmFailures::ACCEL;
            }
            if !h.has(Health::ATTITUDE) {
                f |= PreArmFailures::AHRS;
            }
        }
        if on(2) && !h.has(Health::BARO | Health::VERT_POS) {
            f |= PreArmFailures::BARO;
        }
        if on(4) && !h.has(Health::MAG) {
            f |= PreArmFailures::COMPASS;
        }
        let needs_pos =
            matches!(self.mode, FlightMode::QLoiter | FlightMode::Guided | FlightMode::Auto);
        if on(8) && (needs_pos || h.has(Health::GPS_PRESENT)) && !h.has(Health::GPS) {
            f |= PreArmFailures::GPS;
        }
        if needs_pos && !h.has(Health::HORIZ_POS | Health::VERT_POS) {
            f |= PreArmFailures::POSITION;
        }
        if !matches!(
            self.mode,
            FlightMode::QStabilize
                | FlightMode::QHover
                | FlightMode::QLoiter
                | FlightMode::Guided
                | FlightMode::Auto
        ) {
            f |= PreArmFailures::MODE;
        }
        // The last RC seen decides (no RC at all: ground-station arming, throttle counts low).
        if self.rc.seen() && self.rc.long_failsafe {
            f |= PreArmFailures::RC_FAILSAFE;
        } else if self.rc.seen() && !self.rc.throttle_low(now, self.cfg.fs_short_s) {
            f |= PreArmFailures::THROTTLE;
        }
        f |= match self.battery_block {
            None => 0,
            Some(ArmBlock::Unhealthy) => PreArmFailures::BATTERY_UNHEALTHY,
            Some(ArmBlock::LowVoltage) => PreArmFailures::BATTERY_LOW,
            Some(ArmBlock::Failsafe) => PreArmFailures::BATTERY_FAILSAFE,
        };
        PreArmFailures(f)
    }
}

/// STATUSTEXT for a mode change (static: no formatting in the core).
pub fn mode_text(mode: FlightMode) -> &'static str {
    match mode {
        FlightMode::Manual => "Mode MANUAL",
        FlightMode::Stabilize => "Mode STABILIZE",
        FlightMode::Fbwa => "Mode FBWA",
        FlightMode::Auto => "Mode AUTO",
        FlightMode::Rtl => "Mode RTL",
        FlightMode::Guided => "Mode GUIDED",
        FlightMode::QStabilize => "Mode QSTABILIZE",
        FlightMode::QHover => "Mode QHOVER",
        FlightMode::QLoiter => "Mode QLOITER",
        FlightMode::QLand => "Mode QLAND",
        FlightMode::QRtl => "Mode QRTL",
    }
}
