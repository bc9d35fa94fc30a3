//! The scheduled flight tasks of the vehicle (thesis app. A):
//! - `fast` (100 Hz): attitude estimate, attitude cascade, mixer, actuator commands;
//! - `outer` (50 Hz): position estimate, mode logic -> targets, position/altitude control;
//! - `medium` (10 Hz): failsafes, land detector, auto-disarm, derived constants;
//! - `slow` (1 Hz): housekeeping.

use super::blend::Loops;
use super::land_detect::LandInputs;
use super::stick_arming::{StickInput, StickRequest};
use super::{LandedState, Severity, Vehicle, VtolState};
use crate::control::mixer::MixerGeometry;
use crate::estimation::Health;
use crate::failsafe::{self, Action, Situation};
use crate::math::{wrap_pi, DEG_TO_RAD, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};
use crate::texts;
use crate::types::actuators::{
    ActuatorCommands, FRONT_LEFT_MOTOR, FRONT_RIGHT_MOTOR, FRONT_TILT, REAR_MOTOR,
};
use crate::types::modes::FlightMode;
use crate::types::time::Micros;

/// Largest heading lead of the yaw target over the estimate, rad (stops wind-up of the
/// heading target when the yaw loop saturates; assumed 30 deg).
const YAW_LEAD_MAX_RAD: f32 = 0.52;

/// Armed without an IMU sample this long: the IMU failsafe, us (assumed: twice the
/// estimator's 50 ms gyro health timeout, ten fast steps; one late sample or a scheduling
/// hiccup must not stop the motors).
pub const IMU_LOST_US: u64 = 100_000;

/// After the IMU failsafe, for this long the hover's collective is held under
/// `IMU_RECOVERY_THRUST_G` of the weight, s: the attitude filter's time to converge again
/// (`AttitudeFilter::restart_convergence`, 3 s).
const IMU_RECOVERY_S: f32 = 3.0;
/// The collective's limit then, in units of the weight (assumed). A tilt error of the stale
/// estimate pushes sideways with the thrust times its sine: near the weight the error costs
/// g sin(err) of drift, not 1.5 g sin(err) at the rotors' full thrust, and the fall is still
/// arrested at 1 m/s/s (vtol-imu-loss seeds 1-40: tilt at most 32.7 deg, 9.4-12.2 m lost;
/// without the limit seed 2 tilted 46.8 deg).
const IMU_RECOVERY_THRUST_G: f32 = 1.1;

/// The rotors' thrust cap after the IMU failsafe, N (`IMU_RECOVERY_THRUST_G` of the weight).
pub(super) fn imu_recovery_thrust_cap_n(p: &Params) -> f32 {
    p.get(P::AF_MASS) * GRAVITY_M_S2 * IMU_RECOVERY_THRUST_G
}

/// A task's nominal step and the band its measured step is clamped to, s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct StepBounds {
    nominal_s: f32,
    min_s: f32,
    max_s: f32,
}

impl StepBounds {
    fn of(nominal_s: f32) -> Self {
        StepBounds { nominal_s, min_s: 0.2 * nominal_s, max_s: 5.0 * nominal_s }
    }
}

fn step_dt(now: Micros, last: &mut Option<Micros>, nominal_s: f32) -> f32 {
    step_dt_within(now, last, &StepBounds::of(nominal_s))
}

fn step_dt_within(now: Micros, last: &mut Option<Micros>, b: &StepBounds) -> f32 {
    let nominal_s = b.nominal_s;
    let dt = match *last {
        // Through u32 (71 minutes; the clamp below is far shorter): converting a u64 to
        // float is several times the cost on the AVR.
        Some(t) => now.since(t).min(u32::MAX as u64) as u32 as f32 * 1e-6,
        None => nominal_s,
    };
    *last = Some(now);
    dt.clamp(b.min_s, b.max_s)
}

impl Vehicle {
    /// Whether the board's loop will run the outer control half after the next fast step
    /// (see `fixed_wing::CRUISE_HALF_RATE`).
    pub fn set_light_fast_step(&mut self, light: bool) {
        self.fw.light_step = light;
    }

    /// Fast task: attitude estimate, then (armed and flying) the attitude cascade and mixer.
    #[inline(never)] // its own frame in profiles and stack reports (firmware/profile.py)
    pub fn fast(&mut self, now: Micros, p: &Params) {
        let hz = p.get(P::SCHED_FAST_HZ);
        if self.clock.fast_period.0 != hz {
            self.clock.fast_period = (hz, StepBounds::of(1.0 / hz));
        }
        let dt = step_dt_within(now, &mut self.clock.fast, &self.clock.fast_period.1);
        self.estimator.fast(now, dt, p);
        if !self.armed {
            self.outputs = ActuatorCommands::SAFE;
            if let Some(t) = &mut self.motor_test {
                let stick = self.rc.sticks(now, p).throttle;
                if !t.apply(now, stick, &mut self.outputs) {
                    self.motor_test = None;
                }
            }
            return;
        }
        if self.imu_failsafe(now) {
            return;
        }
        if self.landed == LandedState::OnGround {
            // Armed on the ground: props turning at idle, no control (ArduPilot's SPIN_ARM).
            let idle = p.get(P::Q_M_SPIN_ARM);
            self.outputs = ActuatorCommands::SAFE;
            self.outputs.0[FRONT_RIGHT_MOTOR] = idle;
            self.outputs.0[FRONT_LEFT_MOTOR] = idle;
            self.outputs.0[REAR_MOTOR] = idle;
            return;
        }
        match self.fw.fast_loops() {
            Loops::Blended => {
                self.fast_blended(now, p, dt);
                self.estimator.set_rotor_side(0.0);
            }
            Loops::Hover => {
                self.hover.geom.set_front_tilt_rad(0.0);
                self.hover.fly(p, self.estimator.estimate(), dt, &mut self.outputs);
                self.estimator.set_rotor_side(self.hover.rear_side_per_thrust());
            }
        }
    }

    /// Disarmed, or armed on the ground without the pilot taking off: the hold follows the
    /// vehicle where it stands and the rotors give no thrust.
    fn rest_on_the_ground(&mut self) {
        self.latch_hold();
        self.hover.thrust_n = 0.0;
        self.hover.descending = false;
    }

    /// Armed, the IMU silent for [`IMU_LOST_US`]: no attitude to fly on, so the motors stop
    /// and the surfaces centre (the front tilt stays where it is: a tilt servo slewing at
    /// speed would add a moment nobody controls), as a real board's output failsafe does
    /// when its flight computer stops; "IMU lost" (CRITICAL) once. When samples come back,
    /// the control loops start from cleared integrators (what they summed over stale
    /// estimates would kick the aircraft) and say so, the attitude converges again from its
    /// stale value (`Estimator::imu_returned`), and the climb out of the fall is held under
    /// `IMU_RECOVERY_THRUST_G` for `IMU_RECOVERY_S` (`outer_control`). True while lost.
    fn imu_failsafe(&mut self, now: Micros) -> bool {
        let lost = self.estimator.imu_age_us(now).is_some_and(|age| age > IMU_LOST_US);
        if lost != self.imu_lost {
            self.imu_lost = lost;
            if lost {
                self.events.push(Severity::Critical, texts::IMU_LOST);
            } else {
                self.estimator.imu_returned();
                self.imu_recovery_steps = (IMU_RECOVERY_S / self.clock.outer_period_s) as u16;
                self.hover.reset();
                self.fw.cruise.reset();
                self.fw.navigator.reset();
                self.events.push(Severity::Warning, texts::IMU_BACK);
            }
        }
        if lost {
            let tilt = self.outputs.0[FRONT_TILT];
            self.outputs = ActuatorCommands::SAFE;
            self.outputs.0[FRONT_TILT] = tilt;
        }
        lost
    }

    /// Outer task, its first half: the position estimate and home. The scheduler runs the
    /// second half, [`outer_control`](Self::outer_control), one fast period later (each half
    /// is about 3 ms on the ATmega2560, and one step of both with the fast task's 4 ms was
    /// over the 8 ms worst-step budget).
    #[inline(never)] // its own frame in profiles and stack reports (firmware/profile.py)
    pub fn outer_estimate(&mut self, now: Micros, p: &Params) {
        let dt = step_dt(now, &mut self.clock.outer, 1.0 / p.get(P::SCHED_OUTER_HZ));
        self.clock.outer_dt_s = dt;
        let flying = self.armed && self.landed != LandedState::OnGround;
        let st = self.fw.transition.state();
        self.estimator.set_flight_phase(
            flying && st == VtolState::Fw,
            flying && st != VtolState::Mc,
            flying && st == VtolState::Mc && !self.land_detector.maybe(),
        );
        self.estimator.set_disarmed(!self.armed);
        self.estimator.outer(now, dt, p);
        self.resolve_home();
        if self.home.is_none() && self.estimator.estimate().health.has(Health::HORIZ_POS) {
            self.set_home_here();
        }
    }

    /// Outer task, its second half (after [`outer_estimate`](Self::outer_estimate), over the
    /// same step): mode logic, position and altitude control.
    #[inline(never)] // its own frame in profiles and stack reports (firmware/profile.py)
    pub fn outer_control(&mut self, now: Micros, p: &Params) {
        let dt = self.clock.outer_dt_s;
        let e = *self.estimator.estimate();
        let sticks = self.rc.sticks(now, p);
        let yaw_now = e.euler_rad.z;
        let yaw_rate = sticks.yaw * p.get(P::Q_A_RATE_Y_MAX) * DEG_TO_RAD;
        if p.get(P::Q_A_ANG_YAW_P) > 0.0 {
            let lead = wrap_pi(self.targets.yaw_rad + yaw_rate * dt - yaw_now);
            self.targets.yaw_rad =
                wrap_pi(yaw_now + lead.clamp(-YAW_LEAD_MAX_RAD, YAW_LEAD_MAX_RAD));
        } else {
            self.targets.yaw_rad = yaw_now;
        }
        // Without GPS on the rotor-drag velocity: back to the heading its zero reading was
        // learnt at (estimation/mod.rs `drag_heading_rad`), unless the pilot yaws.
        if let Some(h) = self.estimator.drag_heading_rad().filter(|_| sticks.yaw == 0.0) {
            let lead = wrap_pi(h - yaw_now).clamp(-YAW_LEAD_MAX_RAD, YAW_LEAD_MAX_RAD);
            self.targets.yaw_rad = wrap_pi(yaw_now + lead);
        }

        if !self.armed {
            self.rest_on_the_ground();
            return;
        }

        if self.mode == FlightMode::Takeoff {
            self.takeoff_step();
        }
        if self.landed == LandedState::OnGround {
            let pilot_takeoff = self.rc.healthy(now, p)
                && match self.mode {
                    FlightMode::QStabilize | FlightMode::QAcro => sticks.throttle > 0.1,
                    FlightMode::QHover | FlightMode::QLoiter => sticks.climb > 0.0,
                    _ => false,
                };
            if !pilot_takeoff {
                self.rest_on_the_ground();
                return;
            }
            self.landed = LandedState::InAir;
            self.reset_controllers();
            self.latch_hold();
        }
        match self.fw.outer_loops() {
            Loops::Blended => self.outer_fw(p, &sticks, dt),
            Loops::Hover => self.outer_hover(p, &sticks, &e, dt, yaw_rate),
        }
        // After the IMU failsafe: the climb out of the fall on a converging attitude.
        if self.imu_recovery_steps > 0 {
            self.imu_recovery_steps -= 1;
            self.hover.thrust_n = self.hover.thrust_n.min(imu_recovery_thrust_cap_n(p));
            // The blend, if one is pending, sets the thrust anew: capped there too.
            self.fw.cap_blend_thrust();
        }
    }

    /// Medium task: derived constants, failsafes, land detector, auto-disarm.
    #[inline(never)] // its own frame in profiles and stack reports (firmware/profile.py)
    pub fn medium(&mut self, now: Micros, p: &Params) {
        let dt = step_dt(now, &mut self.clock.medium, 1.0 / p.get(P::SCHED_MED_HZ));
        if p.revision() != self.clock.derived_at {
            self.hover.geom = MixerGeometry::from_params(p);
            self.cfg = super::RequestConfig::from_params(p);
            self.cfg.refresh_rc(p);
            self.clock.outer_period_s = 1.0 / p.get(P::SCHED_OUTER_HZ);
            self.clock.derived_at = p.revision();
        }
        let was_short = self.rc.short_failsafe;
        let long_edge = self.rc.check_failsafe(now, p);
        let flying = self.armed && self.landed != LandedState::OnGround;
        if self.rc.short_failsafe && !was_short {
            self.events.push(Severity::Warning, texts::RC_FAILSAFE);
        }
        if long_edge {
            let action = failsafe::rc::on_long_loss(&self.failsafe_situation());
            self.apply_failsafe(now, action);
        }
        let gcs_lost = self.failsafes.gcs.check(
            now,
            self.failsafes.gcs_heartbeat,
            p,
            &self.failsafe_situation(),
        );
        self.apply_failsafe(now, gcs_lost);
        let pos_lost = failsafe::position::check(&self.failsafe_situation());
        self.apply_failsafe(now, pos_lost);
        let compass_lost = failsafe::compass::check(&self.failsafe_situation());
        self.apply_failsafe(now, compass_lost);
        let saturated = self.hover.limits.thrust.upper;
        let situation = self.failsafe_situation();
        let in_hover = self.fw.transition.state() == VtolState::Mc;
        let at_limit = self.failsafes.hover_limit.check(saturated, in_hover, dt, &situation);
        self.apply_failsafe(now, at_limit);
        let e = self.estimator.estimate();
        let wind = failsafe::wind_limit::WindInput {
            wind_ne_m_s: e.wind_ne_m_s,
            to_home_ne_m: self
                .return_ne(if self.mode == FlightMode::Rtl { self.return_to } else { self.rally })
                .map(|(n, east)| [n - e.pos_ned_m.x, east - e.pos_ned_m.y]),
            cruise_m_s: p.get(P::AIRSPEED_CRUISE),
            dt_s: dt,
        };
        let situation = self.failsafe_situation();
        let too_windy = self.failsafes.wind_limit.check(&wind, &situation);
        self.apply_failsafe(now, too_windy);
        self.stick_arming_tick(now, p);

        if flying && self.landed != LandedState::Takeoff {
            let auto_land = self.mode == FlightMode::Auto && self.auto.landing();
            if self.mode == FlightMode::QLand || auto_land {
                self.landed = LandedState::Landing;
            }
            let e = self.estimator.estimate();
            let v = e.vel_ned_m_s;
            let hover = Self::hover_thrust_n(p);
            let inputs = LandInputs {
                descent_commanded: self.hover.descending,
                vel_down_m_s: v.z,
                horiz_speed_sq_m2_s2: if e.health.has(Health::HORIZ_POS) {
                    v.x * v.x + v.y * v.y
                } else {
                    0.0
                },
                down_m: e.pos_ned_m.z,
                above_home_m: self.above_home_m(e.pos_ned_m.z),
                thrust_n: self.hover.thrust_n,
                hover_thrust_n: hover,
                dt_s: dt,
            };
            if self.land_detector.update(p, &inputs) {
                self.landed = LandedState::OnGround;
                self.reset_controllers();
                self.events.push(Severity::Info, texts::LAND_COMPLETE);
                if auto_land {
                    // Before the disarm: MISSION_ITEM_REACHED precedes the disarmed heartbeat.
                    self.auto_touchdown();
                }
                if self.mode == FlightMode::QLand || auto_land {
                    self.disarm(texts::DISARMING_LANDED);
                }
            }
        }

        if self.armed
            && self.landed == LandedState::OnGround
            && self.rc.throttle_low(now, self.cfg.fs_short_s, &self.cfg.throttle)
        {
            self.disarm_idle_s += dt;
            let delay = p.get(P::DISARM_DELAY);
            if delay > 0.0 && self.disarm_idle_s >= delay {
                self.disarm(texts::AUTO_DISARMED);
            }
        } else {
            self.disarm_idle_s = 0.0;
        }
    }

    /// What the failsafes look at now.
    pub fn failsafe_situation(&self) -> Situation {
        Situation {
            mode: self.mode,
            flying: self.armed && self.landed != LandedState::OnGround,
            fixed_wing: self.fw.transition.fw_or_to_fw(),
            home_set: self.home.is_some(),
            health: self.estimator.estimate().health,
            landing: self.mode == FlightMode::QLand
                || (self.mode == FlightMode::Auto && self.auto.landing()),
        }
    }

    /// The fence check's view of the vehicle, with the uploaded `zones` already checked.
    pub fn fence_input(&self, zones: crate::fence::Zones) -> crate::fence::Input {
        let e = self.estimator.estimate();
        let s = self.failsafe_situation();
        let has_position = e.health.has(Health::HORIZ_POS);
        let home = self.home.filter(|h| h.resolved);
        let home_dist_m = home.filter(|_| has_position).map(|h| {
            let (dn, de) = (e.pos_ned_m.x - h.north_m, e.pos_ned_m.y - h.east_m);
            crate::math::f::sqrtf(dn * dn + de * de)
        });
        crate::fence::Input {
            alt_rel_m: e.health.has(Health::VERT_POS).then_some(e.alt_rel_m),
            home_dist_m,
            zones,
            home: self.home.map(|h| (h.home.lat_e7, h.home.lon_e7)),
            has_position,
            armed: self.armed,
            flying: s.flying,
            landing: s.landing,
            mode: self.mode,
        }
    }

    /// The fence check's position: NE from the estimator origin, m, with the origin
    /// (`None` without a horizontal position estimate).
    pub fn fence_position(&self) -> Option<(crate::estimation::position::Origin, [f32; 2])> {
        let e = self.estimator.estimate();
        let o = self.estimator.origin().copied()?;
        e.health.has(Health::HORIZ_POS).then_some((o, [e.pos_ned_m.x, e.pos_ned_m.y]))
    }

    /// Rudder-stick arming and disarming (ARMING_RUDDER), in the modes where the throttle stick
    /// is the pilot's (ArduPlane allows it only there): not in AUTO or GUIDED.
    fn stick_arming_tick(&mut self, now: Micros, p: &Params) {
        let pilot_throttle =
            matches!(self.mode, FlightMode::QStabilize | FlightMode::QHover | FlightMode::QLoiter);
        let input = StickInput {
            rc_healthy: pilot_throttle && self.rc.healthy(now, p),
            throttle_low: self.rc.throttle_low(now, self.cfg.fs_short_s, &self.cfg.throttle),
            yaw: self.rc.sticks(now, p).yaw,
            mode: p.get(P::ARMING_RUDDER),
        };
        match self.stick_arming.update(&input) {
            // Refusals report themselves (the pre-arm texts; disarm only on the ground).
            Some(StickRequest::Arm) if !self.armed => {
                let _ = self.request_arm(now, false);
            }
            Some(StickRequest::Disarm) if self.armed => {
                let _ = self.request_disarm(now, false);
            }
            _ => {}
        }
    }

    /// Carry out a failsafe's action (see [`failsafe::Action`]).
    pub fn apply_failsafe(&mut self, now: Micros, action: Option<Action>) {
        match action {
            None => {}
            Some(Action::Switch { mode, text }) => {
                self.enter_mode(mode);
                self.events.push(Severity::Critical, text);
            }
            // The return mode if it is possible, else QRTL, else QLAND (always accepted).
            Some(Action::Return { first })
                if self.request_mode(now, first).is_err()
                    && self.request_mode(now, FlightMode::QRtl).is_err() =>
            {
                let _ = self.request_mode(now, FlightMode::QLand);
            }
            Some(Action::Return { .. }) => {}
            Some(Action::Land) => {
                // Always accepted.
                let _ = self.request_mode(now, FlightMode::QLand);
            }
        }
    }

    /// Slow task: estimator milestones for the ground station (edges of the health bits).
    pub fn slow(&mut self, _now: Micros, _p: &Params) {
        let h = self.estimator.estimate().health.0;
        let rose = h & !self.reported_health;
        let fell = !h & self.reported_health;
        if rose & Health::ATTITUDE != 0 {
            self.events.push(Severity::Info, texts::AHRS_CONVERGED);
        }
        if rose & Health::HORIZ_POS != 0 {
            self.events.push(Severity::Info, texts::EKF_USING_GPS);
        }
        if fell & Health::GPS != 0 {
            self.events.push(Severity::Warning, texts::GPS_FIX_LOST);
        }
        if fell & Health::MAG != 0 {
            self.events.push(Severity::Warning, texts::COMPASS_UNHEALTHY);
        }
        if rose & Health::MAG != 0 && self.reported_health & Health::MAG_PRESENT != 0 {
            self.events.push(Severity::Info, texts::COMPASS_HEALTHY);
        }
        if fell & Health::BARO != 0 {
            self.events.push(Severity::Warning, texts::BARO_UNHEALTHY);
        }
        if rose & Health::BARO != 0 && self.reported_health & Health::BARO_PRESENT != 0 {
            self.events.push(Severity::Info, texts::BARO_HEALTHY);
        }
        // ArduCopter's words for its vibration-resistant height estimate.
        #[cfg(feature = "imu_checks")]
        self.imu_check_texts(rose, fell);
        // The pitot failed or went silent with GPS there (not an aircraft without one).
        if rose & Health::AIRSPEED_SYNTHETIC != 0 && h & Health::AIRSPEED_PRESENT != 0 {
            self.events.push(Severity::Warning, texts::AIRSPEED_FAILED);
        }
        if fell & Health::AIRSPEED_SYNTHETIC != 0
            && rose & Health::AIRSPEED != 0
            && h & Health::GPS != 0
        {
            self.events.push(Severity::Info, texts::AIRSPEED_RECOVERED);
        }
        self.reported_health = h;
    }

    /// The IMU fault checks' edges (`slow`).
    #[cfg(feature = "imu_checks")]
    fn imu_check_texts(&mut self, rose: u32, fell: u32) {
        if rose & Health::VIBRATION != 0 {
            self.events.push(Severity::Warning, texts::VIBRATION_ON);
        }
        if fell & Health::VIBRATION != 0 {
            self.events.push(Severity::Info, texts::VIBRATION_OFF);
        }
        if rose & Health::GYRO_RELEARN != 0 {
            self.events.push(Severity::Warning, texts::GYRO_BIAS_JUMP);
        }
        if fell & Health::GYRO_RELEARN != 0 {
            self.events.push(Severity::Info, texts::GYRO_BIAS_LEARNT);
        }
    }
}
