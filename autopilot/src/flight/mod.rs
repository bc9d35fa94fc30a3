//! The flight state machine: mode, arming, landed state and home, the two control stacks it
//! drives, and AUTO. Requests (`request_*`, from the ground side and the tests) answer at
//! once and change targets; the scheduled tasks ([`tasks`]: `fast`, `outer`, `medium`,
//! `slow`, called by [`Autopilot`](crate::autopilot::Autopilot)) act on them.
//!
//! Where each part lives:
//! - this file: the [`Vehicle`], its mode changes, arming and pre-arm checks, take-off and
//!   land requests;
//! - [`home`]: home, set on arming or by the ground, resolved into the estimator's NED frame;
//! - [`targets`]: the point, height and heading the modes steer to;
//! - [`hover`]: the hover stack (attitude cascade, mixer, position control) and the hover
//!   modes' guidance;
//! - [`fixed_wing`]: the one fixed-wing stack (cruise attitude, navigator, transition) and
//!   the fixed-wing modes' guidance;
//! - [`blend`]: which of the two flies, and the blend of both during a transition;
//! - [`auto`]: AUTO over a [`MissionSource`](crate::mission::MissionSource);
//! - [`vtol_commands`]: DO_VTOL_TRANSITION, DO_CHANGE_SPEED, DO_REPOSITION;
//! - [`tasks`]: the scheduled tasks, the land detector and the failsafe actions;
//! - [`rc`], [`land_detect`], [`events`], [`arming`], [`status`]: pilot input, touchdown,
//!   texts, pre-arm results and the reported values.

pub mod arming;
pub mod assist;
pub mod auto;
pub mod blend;
pub mod events;
pub mod fixed_wing;
pub mod home;
pub mod hover;
pub mod land_detect;
pub mod motor_test;
pub mod rc;
pub mod rc_map;
#[cfg(feature = "soaring")]
pub mod soaring;
pub mod status;
pub mod stick_arming;
pub mod takeoff;
pub mod targets;
pub mod tasks;
#[cfg(test)]
mod tests;
pub mod vtol_commands;

pub use arming::{ArmError, PreArmFailures};
pub use events::{Severity, VehicleEvent};
pub use status::{
    BatteryStatus, CommandError, Home, LandedState, ModeError, NavStatus, VehicleStatus, VtolState,
};
pub use vtol_commands::Goto;

use crate::battery::ArmBlock;
use crate::control::attitude::AttitudeTarget;
use crate::estimation::accel_cal::AccelCalError;
use crate::estimation::{Estimator, Health, NavEstimate};
use crate::failsafe::gcs::GcsFailsafe;
use crate::flash::FlashStr;
use crate::params::{ParamId as P, Params};
use crate::texts;
use crate::types::actuators::ActuatorCommands;
use crate::types::modes::FlightMode;
use crate::types::sensors::{RcInput, RcOverride};
use crate::types::time::Micros;
use events::EventQueue;
use fixed_wing::FwStack;
use home::HomeNed;
use hover::HoverStack;
use land_detect::LandDetector;
use rc::RcState;
use stick_arming::StickArming;
use targets::Targets;

use crate::fence::rally::RallyPoint;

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
    tkoff_alt_m: f32,
    /// Home closer than this in hover: RTL is flown as QRTL (two stopping distances at
    /// AIRSPEED_CRUISE: a transition there would overfly home), m.
    rtl_trans_m: f32,
    /// Q_RTL_MODE: at the RTL destination, land vertically (true) or loiter on the wing. Set
    /// by [`Self::refresh_rc`] with the RC part (from the first medium step; Q_RTL_MODE's
    /// default until then).
    rtl_lands: bool,
    /// The throttle channel and the stick calibration check, set by [`Self::refresh_rc`]
    /// (until the first medium step: a throttle that reads high, so no arming yet).
    throttle: rc_map::ThrottleStick,
    rc_calibrated: bool,
}

impl RequestConfig {
    fn from_params(p: &Params) -> Self {
        RequestConfig {
            arming_check: p.get(P::ARMING_CHECK) as u16,
            fs_short_s: p.get(P::FS_SHORT_TIMEOUT),
            alt_hold_rtl_m: p.get(P::ALT_HOLD_RTL),
            loiter_rad_m: p.get(P::WP_LOITER_RAD),
            tkoff_alt_m: p.get(P::TKOFF_ALT),
            rtl_trans_m: 2.0
                * crate::control::transition::stopping_distance_m(p, &p.get(P::AIRSPEED_CRUISE)),
            rtl_lands: true,
            throttle: rc_map::ThrottleStick::default(),
            rc_calibrated: false,
        }
    }

    /// The RC part, and Q_RTL_MODE. Kept out of [`Self::from_params`]: computed there, they
    /// made the compiler build the whole `Vehicle` in a 2 KB stack frame at boot instead of in
    /// place (`firmware/size-report.py` shows it as `start`'s stack).
    fn refresh_rc(&mut self, p: &Params) {
        self.rtl_lands = p.get(P::Q_RTL_MODE) != 0.0;
        self.throttle = rc_map::ThrottleStick::of(p);
        self.rc_calibrated = rc_map::sticks_calibrated(p);
    }
}

/// When each task last ran, for its time step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct TaskClock {
    fast: Option<Micros>,
    /// SCHED_FAST_HZ, and the fast step's nominal length with its clamp (`step_dt`): a
    /// division is about 500 cycles on the AVR, and the rate only changes with a parameter.
    fast_period: (f32, tasks::StepBounds),
    outer: Option<Micros>,
    medium: Option<Micros>,
    outer_period_s: f32,
    /// The outer step's length as `outer_estimate` measured it, for `outer_control`.
    outer_dt_s: f32,
    /// The parameter revision the derived constants (mixer geometry, request limits, outer
    /// period) were computed at: they are recomputed only when a parameter changed.
    derived_at: u16,
}

/// What the failsafes need between tasks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct FailsafeInputs {
    /// Last ground-station heartbeat (any link), for the GCS failsafe.
    gcs_heartbeat: Option<Micros>,
    gcs: GcsFailsafe,
    hover_limit: crate::failsafe::hover_limit::HoverLimit,
    wind_limit: crate::failsafe::wind_limit::WindLimit,
    /// The battery monitor's pre-arm verdict (`Autopilot` passes it before each use).
    battery_block: Option<ArmBlock>,
    /// The fence's pre-arm verdict (passed after each fence check).
    fence_block: Option<crate::fence::ArmBlock>,
}

pub struct Vehicle {
    mode: FlightMode,
    armed: bool,
    landed: LandedState,
    home: Option<HomeNed>,
    /// The rally point RTL would choose now (`None`: home); refreshed by the `Autopilot`.
    rally: Option<RallyPoint>,
    /// Where the RTL/QRTL being flown returns to (`None`: home), chosen when it began.
    return_to: Option<RallyPoint>,
    estimator: Estimator,
    hover: HoverStack,
    fw: FwStack,
    targets: Targets,
    /// AUTO's mission executor.
    auto: auto::AutoState,
    rc: RcState,
    stick_arming: StickArming,
    land_detector: LandDetector,
    failsafes: FailsafeInputs,
    events: EventQueue,
    cfg: RequestConfig,
    nav_status: NavStatus,
    clock: TaskClock,
    outputs: ActuatorCommands,
    /// DO_MOTOR_TEST while disarmed.
    motor_test: Option<motor_test::MotorTest>,
    /// Seconds armed on the ground with the throttle low (auto-disarm).
    disarm_idle_s: f32,
    /// Health bits already reported by `slow`.
    reported_health: crate::estimation::HealthBits,
    /// Armed and no IMU sample for [`tasks::IMU_LOST_US`]: the outputs are safe.
    imu_lost: bool,
    /// Outer steps left of the climb-out limit after the IMU came back (`tasks.rs`; an
    /// integer: the outer task tests it every step, a float compare costs more on the AVR).
    imu_recovery_steps: u16,
    /// Motor-off gliding and THERMAL (`soaring`, the `soaring` feature).
    #[cfg(feature = "soaring")]
    soar: soaring::Soaring,
}

impl Vehicle {
    pub fn new(params: &Params) -> Self {
        Vehicle {
            mode: FlightMode::QStabilize,
            armed: false,
            landed: LandedState::OnGround,
            home: None,
            rally: None,
            return_to: None,
            estimator: Estimator::new(),
            hover: HoverStack::new(params),
            fw: FwStack::new(),
            targets: Targets::default(),
            auto: auto::AutoState::default(),
            rc: RcState::default(),
            stick_arming: StickArming::default(),
            land_detector: LandDetector::default(),
            failsafes: FailsafeInputs::default(),
            events: EventQueue::new(),
            cfg: RequestConfig::from_params(params),
            nav_status: NavStatus::default(),
            clock: TaskClock {
                outer_period_s: 1.0 / params.get(P::SCHED_OUTER_HZ),
                outer_dt_s: 1.0 / params.get(P::SCHED_OUTER_HZ),
                // Not yet: the first medium step computes the RC part of `cfg`.
                derived_at: params.revision().wrapping_sub(1),
                ..TaskClock::default()
            },
            outputs: ActuatorCommands::SAFE,
            motor_test: None,
            disarm_idle_s: 0.0,
            reported_health: 0,
            imu_lost: false,
            imu_recovery_steps: 0,
            #[cfg(feature = "soaring")]
            soar: soaring::Soaring::default(),
        }
    }

    // ----- getters -----

    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// The motors may turn: armed, or a motor test running. The shells drive the motor
    /// outputs from the commands only then (at their minimum otherwise).
    pub fn motors_live(&self) -> bool {
        self.armed || self.motor_test.is_some()
    }

    /// The estimator for a calibration (PREFLIGHT_CALIBRATION: `Estimator::calibrate_gyro`,
    /// `level_accel_offsets`, `level_trim`, `calibrate_baro`), disarmed only: a calibration
    /// changes the attitude and height estimates. The caller stores what it finds and then
    /// [`report`](Self::report)s it.
    pub fn calibration(&mut self) -> Result<&mut Estimator, AccelCalError> {
        if self.armed {
            return Err(AccelCalError::Armed);
        }
        Ok(&mut self.estimator)
    }

    /// The six-position accelerometer calibration (the ground's answers and polls; started by
    /// [`calibration`](Self::calibration)).
    #[cfg(feature = "accel_cal6")]
    pub fn six_position(&mut self) -> &mut crate::estimation::accel_six::SixPosition {
        self.estimator.six_position()
    }

    /// A ground-visible event of the caller's (INFO).
    pub fn report(&mut self, text: FlashStr) {
        self.events.push(Severity::Info, text);
    }

    /// Start DO_MOTOR_TEST (see [`motor_test`]); replaces a running one.
    pub fn request_motor_test(
        &mut self,
        now: Micros,
        r: &motor_test::MotorTestRequest,
        p: &Params,
    ) -> Result<(), motor_test::MotorTestError> {
        self.motor_test = Some(motor_test::MotorTest::start(now, r, self.armed, p)?);
        Ok(())
    }

    pub fn armed(&self) -> bool {
        self.armed
    }

    /// The hover attitude controller (its rate loops' terms go to the onboard log).
    pub fn hover_attitude(&self) -> &crate::control::attitude::AttitudeController {
        &self.hover.attitude
    }

    /// The cruise attitude loops (their terms go to the onboard log).
    pub fn cruise_attitude(&self) -> &crate::control::cruise::CruiseAttitude {
        &self.fw.cruise
    }

    pub fn estimate(&self) -> &NavEstimate {
        self.estimator.estimate()
    }

    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// Mutable estimator (sensor input goes through `Autopilot::handle_*`; tests use this to
    /// force a start attitude).
    #[cfg(any(test, feature = "test-support"))]
    pub fn estimator_mut(&mut self) -> &mut Estimator {
        &mut self.estimator
    }

    pub fn actuators(&self) -> ActuatorCommands {
        self.outputs
    }

    /// The last valid RC input, for the RC_CHANNELS telemetry.
    pub fn rc_input(&self) -> Option<RcInput> {
        self.rc.last_input()
    }

    pub fn landed_state(&self) -> LandedState {
        self.landed
    }

    /// The attitude target of the last outer step.
    pub fn attitude_target(&self) -> &AttitudeTarget {
        &self.hover.att_target
    }

    pub fn poll_event(&mut self) -> Option<VehicleEvent> {
        self.events.pop()
    }

    pub fn status(&self) -> VehicleStatus {
        let now = self.clock.fast.unwrap_or(Micros::ZERO);
        let fails = self.prearm_failures(now);
        let c = &self.outputs.0;
        VehicleStatus {
            mode: self.mode,
            armed: self.armed,
            landed: self.landed,
            vtol: self.fw.transition.state(),
            prearm_ok: fails.is_empty(),
            prearm_failures: fails,
            health: self.estimator.estimate().health,
            battery: None,
            nav: self.nav_status,
            throttle: (c[0] + c[1] + c[2]) * (1.0 / 3.0),
            rc_failsafe: self.rc.short_failsafe,
        }
    }

    // ----- inputs -----

    /// A receiver frame (the board's PPM, the SITL's simulated receiver).
    pub fn handle_rc(&mut self, now: Micros, rc: &RcInput, p: &Params) {
        let moved = self.rc.handle(now, rc, p);
        self.mode_switch_moved(now, moved, p);
    }

    /// A ground station's RC override (RC_CHANNELS_OVERRIDE, MANUAL_CONTROL).
    pub fn handle_rc_override(&mut self, now: Micros, o: &RcOverride, p: &Params) {
        let moved = self.rc.handle_override(now, o, p);
        self.mode_switch_moved(now, moved, p);
    }

    /// The flight-mode switch moved to `position` (0-5): FLTMODE1-6's mode, through the
    /// same checks as a ground station's request. A refused or unknown mode leaves the mode
    /// as it is (the HEARTBEAT shows it).
    fn mode_switch_moved(&mut self, now: Micros, position: Option<u8>, p: &Params) {
        const FLTMODE: [P; 6] =
            [P::FLTMODE1, P::FLTMODE2, P::FLTMODE3, P::FLTMODE4, P::FLTMODE5, P::FLTMODE6];
        let Some(pos) = position else { return };
        let number = p.get(FLTMODE[pos as usize % 6]) as u32;
        if let Some(mode) = FlightMode::from_number(number) {
            let _ = self.request_mode(now, mode);
        }
    }

    /// The estimator, to hand it sensor samples (the `Autopilot`'s `handle_*` only).
    pub(crate) fn estimator_input(&mut self) -> &mut Estimator {
        &mut self.estimator
    }

    /// The time of the last ground-station heartbeat (the `Autopilot` passes the GCS side's
    /// value before each medium task). `None`: never seen, so no GCS failsafe (as ArduPilot).
    pub fn set_gcs_heartbeat(&mut self, last: Option<Micros>) {
        self.failsafes.gcs_heartbeat = last;
    }

    /// The battery monitor's pre-arm check (`None`: passes, or no monitor). The `Autopilot`
    /// passes it before each task run and each ground command.
    pub fn set_battery_check(&mut self, block: Option<ArmBlock>) {
        self.failsafes.battery_block = block;
    }

    /// The fence's pre-arm check (`None`: passes or no fence), passed after each fence check.
    pub fn set_fence_check(&mut self, block: Option<crate::fence::ArmBlock>) {
        self.failsafes.fence_block = block;
    }

    pub(crate) fn outer_period_s(&self) -> f32 {
        self.clock.outer_period_s
    }

    // ----- requests -----

    /// Change mode. A fixed-wing mode chosen in hover starts the forward transition, a Q mode
    /// chosen in FW the back transition (fixed_wing.rs); fixed-wing modes need to be flying.
    pub fn request_mode(&mut self, now: Micros, mut mode: FlightMode) -> Result<(), ModeError> {
        let _ = now;
        if mode == self.mode {
            return Ok(());
        }
        // The board leaves soaring out (flash); THERMAL is then not flown.
        if cfg!(not(feature = "soaring")) && mode == FlightMode::Thermal {
            return Err(ModeError::NotImplemented(mode));
        }
        // A board build may leave QACRO out (the `qacro` feature).
        if cfg!(not(feature = "qacro")) && mode == FlightMode::QAcro {
            return Err(ModeError::NotImplemented(mode));
        }
        let h = self.estimator.estimate().health;
        // What the mode needs: a position estimate, a home, to be flying (fixed-wing modes).
        // QSTABILIZE and QLAND need nothing: the pilot's and the failsafes' way down.
        let (needs_position, needs_home, needs_flying) = match mode {
            FlightMode::Manual | FlightMode::Stabilize | FlightMode::Acro | FlightMode::Fbwa => {
                (false, false, true)
            }
            // Armed or not, on the ground or flying (takeoff.rs).
            FlightMode::Takeoff => (true, true, false),
            FlightMode::Rtl => (true, true, true),
            FlightMode::Loiter => (true, false, true),
            // Entered by the soaring logic (ArduPlane lets the pilot choose it too).
            FlightMode::Thermal => (true, false, true),
            FlightMode::Fbwb | FlightMode::Circle => (false, false, true),
            // The course lock needs the ground velocity.
            FlightMode::Cruise => (true, false, true),
            FlightMode::Auto | FlightMode::QRtl => (true, true, false),
            FlightMode::QLoiter | FlightMode::Guided => (true, false, false),
            FlightMode::QHover | FlightMode::QStabilize | FlightMode::QLand | FlightMode::QAcro => {
                (false, false, false)
            }
        };
        if needs_position && !h.has(Health::HORIZ_POS | Health::VERT_POS) {
            return Err(ModeError::NeedsPosition);
        }
        if needs_home && self.home.is_none() {
            return Err(ModeError::NeedsHome);
        }
        if needs_flying && self.armed && self.landed == LandedState::OnGround {
            return Err(ModeError::OnGround);
        }
        match mode {
            // In hover near home a transition would overfly it: QRTL (ArduPlane's Q_RTL_MODE 1
            // lands vertically anyway).
            FlightMode::Rtl
                if !self.fw.transition.fw_or_to_fw() && self.home_within_rtl_transition() =>
            {
                mode = FlightMode::QRtl;
                if mode == self.mode {
                    return Ok(());
                }
            }
            // AUTO (auto.rs) needs a mission besides; it starts from the first item.
            FlightMode::Auto => {
                if self.auto.count < 2 {
                    return Err(ModeError::NeedsMission);
                }
                self.auto.restart();
                let p = self.estimator.estimate().pos_ned_m;
                self.auto.set_previous_point([p.x, p.y]);
            }
            FlightMode::QHover | FlightMode::Fbwb | FlightMode::Circle
                if !h.has(Health::VERT_POS) =>
            {
                return Err(ModeError::NeedsAltitude);
            }
            _ => {}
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
        self.motor_test = None;
        self.landed = LandedState::OnGround;
        self.disarm_idle_s = 0.0;
        self.targets.takeoff_down_m = None;
        self.reset_controllers();
        // ArduPilot sets home where it arms (unless the GCS set one).
        if self.home.is_none() {
            self.set_home_here();
        }
        self.events.push(Severity::Info, texts::ARMING_MOTORS);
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
        self.disarm(texts::DISARMING_MOTORS);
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
        self.start_climb(home_down - alt_m);
        Ok(())
    }

    /// On the ground, armed: start the vertical climb to `down_m` (the target height, NED
    /// down) from the point held where it stands, with the controllers from rest. Every
    /// take-off starts here: the command, AUTO's NAV_TAKEOFF and the TAKEOFF mode.
    pub(super) fn start_climb(&mut self, down_m: f32) {
        self.targets.takeoff_down_m = Some(down_m);
        self.landed = LandedState::Takeoff;
        self.reset_controllers();
        self.latch_hold();
        self.events.push(Severity::Info, texts::TAKEOFF_STARTED);
    }

    /// Vertical landing where the vehicle is (QLAND).
    pub fn request_land(&mut self, now: Micros) -> Result<(), CommandError> {
        self.request_mode(now, FlightMode::QLand).map_err(CommandError::Mode)
    }

    /// Return to launch: in FW, RTL (fly home, back transition, land); in hover, QRTL.
    pub fn request_rtl(&mut self, now: Micros) -> Result<(), CommandError> {
        let m = if self.fw.transition.fw_or_to_fw() { FlightMode::Rtl } else { FlightMode::QRtl };
        self.request_mode(now, m).map_err(CommandError::Mode)
    }

    // ----- internals shared with the task and stack files -----

    /// Hold the current position, height and heading.
    fn latch_hold(&mut self) {
        self.targets.latch(self.estimator.estimate());
    }

    fn reset_controllers(&mut self) {
        self.hover.reset();
        self.land_detector.reset();
    }

    fn disarm(&mut self, text: FlashStr) {
        self.armed = false;
        self.landed = LandedState::OnGround;
        self.targets.takeoff_down_m = None;
        self.outputs = ActuatorCommands::SAFE;
        self.fw.reset_on_disarm();
        #[cfg(feature = "soaring")]
        {
            self.soar = soaring::Soaring::default();
        }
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
        let keep = holds_point(self.mode) && holds_point(mode) && !self.targets.stick_h;
        // RTL, and QRTL entered on its own, choose their destination now; QRTL after RTL
        // lands where RTL went.
        if mode == FlightMode::Rtl || (mode == FlightMode::QRtl && self.mode != FlightMode::Rtl) {
            self.return_to = self.rally;
        }
        let (n, e) = (self.targets.north_m, self.targets.east_m);
        self.mode = mode;
        // Hold where we are; modes refine their targets in the next outer step.
        self.latch_hold();
        if keep {
            self.targets.north_m = n;
            self.targets.east_m = e;
        }
        if mode != FlightMode::Guided && mode != FlightMode::QLoiter && mode != FlightMode::QHover {
            self.targets.takeoff_down_m = None;
            if self.landed == LandedState::Takeoff {
                self.landed = LandedState::InAir;
            }
        }
        self.events.push(Severity::Info, mode.change_text());
        self.transition_for_mode(mode);
        if mode == FlightMode::Takeoff {
            self.enter_takeoff();
        }
    }

    /// The pre-arm checks now (ARMING_CHECK selects the sensor checks; the mode, throttle,
    /// RC-failsafe and battery checks always apply).
    pub fn prearm_failures(&self, now: Micros) -> PreArmFailures {
        let h = self.estimator.estimate().health;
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
        let needs_pos = matches!(
            self.mode,
            FlightMode::QLoiter | FlightMode::Guided | FlightMode::Auto | FlightMode::Takeoff
        );
        if on(8) && (needs_pos || h.has(Health::GPS_PRESENT)) && !h.has(Health::GPS) {
            f |= PreArmFailures::GPS;
        }
        if needs_pos && !h.has(Health::HORIZ_POS | Health::VERT_POS) {
            f |= PreArmFailures::POSITION;
        }
        if on(64) && !self.cfg.rc_calibrated {
            f |= PreArmFailures::RC_CALIBRATION;
        }
        if !matches!(
            self.mode,
            FlightMode::QStabilize
                | FlightMode::QHover
                | FlightMode::QLoiter
                | FlightMode::QAcro
                | FlightMode::Guided
                | FlightMode::Auto
                | FlightMode::Takeoff
        ) {
            f |= PreArmFailures::MODE;
        }
        // The last RC seen decides (no RC at all: ground-station arming, throttle counts low).
        if self.rc.seen() && self.rc.long_failsafe {
            f |= PreArmFailures::RC_FAILSAFE;
        } else if self.rc.seen()
            && !self.rc.throttle_low(now, self.cfg.fs_short_s, &self.cfg.throttle)
        {
            f |= PreArmFailures::THROTTLE;
        }
        f |= match self.failsafes.battery_block {
            None => 0,
            Some(ArmBlock::Unhealthy) => PreArmFailures::BATTERY_UNHEALTHY,
            Some(ArmBlock::LowVoltage) => PreArmFailures::BATTERY_LOW,
            Some(ArmBlock::Failsafe) => PreArmFailures::BATTERY_FAILSAFE,
        };
        f |= match self.failsafes.fence_block {
            None => 0,
            Some(crate::fence::ArmBlock::Outside) => PreArmFailures::FENCE_OUTSIDE,
            Some(crate::fence::ArmBlock::NoPosition) => PreArmFailures::FENCE_NO_POSITION,
        };
        PreArmFailures(f)
    }
}
