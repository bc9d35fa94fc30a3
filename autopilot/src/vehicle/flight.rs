//! The scheduled flight tasks of the vehicle (thesis app. A):
//! - `fast` (100 Hz): attitude estimate, attitude cascade, mixer, actuator commands;
//! - `outer` (50 Hz): position estimate, mode logic -> targets, position/altitude control;
//! - `medium` (10 Hz): failsafes, land detector, auto-disarm, derived constants;
//! - `slow` (1 Hz): housekeeping.

use crate::math::f;

use super::land_detect::LandInputs;
use super::{LandedState, Severity, Vehicle};
use crate::control::attitude::AttitudeTarget;
use crate::control::mixer::{self, MixerGeometry};
use crate::control::position::{HorizontalTarget, PositionInput, VerticalTarget};
use crate::estimation::Health;
use crate::failsafe::{self, Action, Situation};
use crate::math::{wrap_pi, Quat, Vec3, DEG_TO_RAD, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};
use crate::types::actuators::{ActuatorCommands, FRONT_LEFT_MOTOR, FRONT_RIGHT_MOTOR, REAR_MOTOR};
use crate::types::modes::FlightMode;
use crate::types::time::Micros;

/// Horizontal distance to home at which QRTL starts its landing, m (assumed).
const QRTL_LAND_RADIUS_M: f32 = 2.0;
/// Height band in which a take-off counts as complete, m (assumed).
const TAKEOFF_DONE_BAND_M: f32 = 0.5;
/// Largest heading lead of the yaw target over the estimate, rad (stops wind-up of the
/// heading target when the yaw loop saturates; assumed 30 deg).
const YAW_LEAD_MAX_RAD: f32 = 0.52;

fn step_dt(now: Micros, last: &mut Option<Micros>, nominal_s: f32) -> f32 {
    let dt = match *last {
        Some(t) => now.secs_since(t),
        None => nominal_s,
    };
    *last = Some(now);
    dt.clamp(0.2 * nominal_s, 5.0 * nominal_s)
}

impl Vehicle {
    /// Hover thrust from the mass parameter, N.
    fn hover_thrust_n(p: &Params) -> f32 {
        p.get(P::AF_MASS) * GRAVITY_M_S2
    }

    /// Fast task: attitude estimate, then (armed and flying) the attitude cascade and mixer.
    pub fn fast(&mut self, now: Micros, p: &Params) {
        let dt = step_dt(now, &mut self.last_fast, 1.0 / p.get(P::SCHED_FAST_HZ));
        self.est.fast(now, dt, p);
        if !self.armed {
            self.outputs = ActuatorCommands::SAFE;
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
        if self.trans.state() != crate::vehicle::VtolState::Mc || self.trans.tilt_deg() > 0.0 {
            self.fast_fw(now, p, dt);
            return;
        }
        let e = self.est.estimate();
        let torque =
            self.att_ctl.update(p, e.attitude, e.rate_rad_s, &self.att_target, dt, &self.limits);
        let (forces, limits) = mixer::mix(&self.geom, self.thrust_n, torque);
        self.limits = limits;
        mixer::to_commands(&self.geom, &forces, &mut self.outputs);
    }

    /// Outer task: position estimate, mode logic, position and altitude control.
    pub fn outer(&mut self, now: Micros, p: &Params) {
        let dt = step_dt(now, &mut self.last_outer, 1.0 / p.get(P::SCHED_OUTER_HZ));
        self.est.outer(now, dt, p);
        self.resolve_home();
        if self.home.is_none() && self.est.estimate().health.has(Health::HORIZ_POS) {
            self.set_home_here();
        }
        let e = *self.est.estimate();
        let sticks = self.rc.sticks(now, p);
        let yaw_now = e.euler_rad.z;
        let yaw_rate = sticks.yaw * p.get(P::Q_A_RATE_Y_MAX) * DEG_TO_RAD;
        if p.get(P::Q_A_ANG_YAW_P) > 0.0 {
            let lead = wrap_pi(self.yaw_target_rad + yaw_rate * dt - yaw_now);
            self.yaw_target_rad =
                wrap_pi(yaw_now + lead.clamp(-YAW_LEAD_MAX_RAD, YAW_LEAD_MAX_RAD));
        } else {
            self.yaw_target_rad = yaw_now;
        }

        if !self.armed {
            self.latch_hold();
            self.thrust_n = 0.0;
            self.descending = false;
            return;
        }

        if self.landed == LandedState::OnGround {
            let pilot_takeoff = self.rc.healthy(now, p)
                && match self.mode {
                    FlightMode::QStabilize => sticks.throttle > 0.1,
                    FlightMode::QHover | FlightMode::QLoiter => sticks.climb > 0.0,
                    _ => false,
                };
            if !pilot_takeoff {
                self.latch_hold();
                self.thrust_n = 0.0;
                self.descending = false;
                return;
            }
            self.landed = LandedState::InAir;
            self.reset_controllers();
            self.latch_hold();
        }
        if self.fw_flight() {
            self.outer_fw(p, &sticks, dt);
            return;
        }

        let hover_n = Self::hover_thrust_n(p);
        let angle_max = p.get(P::Q_ANGLE_MAX) * DEG_TO_RAD;
        let pos_ok = e.health.has(Health::HORIZ_POS);
        let alt_ok = e.health.has(Health::VERT_POS);
        let mut roll = sticks.roll * angle_max;
        let mut pitch = sticks.pitch * angle_max;
        self.descending = false;

        match self.mode {
            FlightMode::QStabilize => {
                self.thrust_n = throttle_curve(p, &self.geom, sticks.throttle, hover_n);
                self.descending = sticks.throttle < 0.1;
            }
            FlightMode::QHover => {
                let v = self.vertical_target(p, sticks.climb, e.pos_ned_m.z, alt_ok);
                let input = PositionInput {
                    h: HorizontalTarget::Velocity { north_m_s: 0.0, east_m_s: 0.0 },
                    v,
                    pos: e.pos_ned_m,
                    vel: e.vel_ned_m_s,
                    yaw_rad: yaw_now,
                    dt_s: dt,
                    speed_max_m_s: self.hover_speed_limit(),
                };
                let (a_up, climb) = self.pos_ctl.vertical(p, &input, &self.limits);
                let tilt_cos = (f::cosf(roll) * f::cosf(pitch)).max(0.7);
                self.thrust_n = p.get(P::AF_MASS) * (GRAVITY_M_S2 + a_up) / tilt_cos;
                self.descending = climb < -0.05;
                self.nav.alt_error_m = e.pos_ned_m.z - self.hold_down_m;
            }
            FlightMode::QLoiter
            | FlightMode::Guided
            | FlightMode::QLand
            | FlightMode::QRtl
            | FlightMode::Auto => {
                let h = self.horizontal_target(p, &sticks, &e, yaw_now);
                let v = self.vertical_target(p, sticks.climb, e.pos_ned_m.z, alt_ok);
                if let VerticalTarget::ClimbRate { up_m_s } = v {
                    self.descending = up_m_s < -0.05;
                }
                let input = PositionInput {
                    h,
                    v,
                    pos: e.pos_ned_m,
                    vel: e.vel_ned_m_s,
                    yaw_rad: yaw_now,
                    dt_s: dt,
                    speed_max_m_s: self.hover_speed_limit(),
                };
                if pos_ok {
                    let out = self.pos_ctl.update(p, &input, &self.limits);
                    roll = out.roll_rad;
                    pitch = out.pitch_rad;
                    self.thrust_n = out.thrust_n;
                } else if e.health.has(Health::HORIZ_VEL)
                    && sticks.roll == 0.0
                    && sticks.pitch == 0.0
                {
                    // No position, a dead-reckoned velocity for a few seconds (after a back
                    // transition without GPS): brake to rest on it.
                    let input = PositionInput {
                        h: HorizontalTarget::Velocity { north_m_s: 0.0, east_m_s: 0.0 },
                        ..input
                    };
                    let out = self.pos_ctl.update(p, &input, &self.limits);
                    roll = out.roll_rad;
                    pitch = out.pitch_rad;
                    self.thrust_n = out.thrust_n;
                } else {
                    // No position: level attitude (or the pilot's), altitude loop only.
                    let (a_up, _) = self.pos_ctl.vertical(p, &input, &self.limits);
                    self.thrust_n = p.get(P::AF_MASS) * (GRAVITY_M_S2 + a_up);
                }
                self.update_nav_status(&e, h);
            }
            // Fixed-wing modes fly in outer_fw; here only when on the ground or after a
            // transition fell back to hover: land.
            FlightMode::Manual | FlightMode::Stabilize | FlightMode::Fbwa | FlightMode::Rtl => {
                self.enter_mode(FlightMode::QLand);
            }
        }
        self.nav.nav_roll_rad = roll;
        self.nav.nav_pitch_rad = pitch;
        self.att_target = AttitudeTarget {
            attitude: Quat::from_euler(roll, pitch, self.yaw_target_rad),
            rate_ff_rad_s: Vec3::new(0.0, 0.0, yaw_rate),
        };
    }

    /// The vertical target of the current mode; also completes a take-off.
    fn vertical_target(
        &mut self,
        p: &Params,
        climb_stick: f32,
        down_m: f32,
        alt_ok: bool,
    ) -> VerticalTarget {
        let up = p.get(P::Q_PILOT_SPD_UP);
        let dn = p.get(P::Q_PILOT_SPD_DN);
        if let Some(t) = self.takeoff_down_m {
            if (down_m - t).abs() < TAKEOFF_DONE_BAND_M {
                self.takeoff_down_m = None;
                self.landed = LandedState::InAir;
                self.hold_down_m = t;
                self.events.push(Severity::Info, "Takeoff complete");
            } else {
                return VerticalTarget::Altitude {
                    down_m: t,
                    max_up_m_s: p.get(P::Q_WP_SPEED_UP),
                    max_down_m_s: p.get(P::Q_WP_SPEED_DN),
                };
            }
        }
        match self.mode {
            // AUTO's landing items descend as QLAND does (auto.rs).
            FlightMode::QLand | FlightMode::Auto
                if self.mode == FlightMode::QLand || self.auto.landing() =>
            {
                let above_home =
                    self.home.filter(|h| h.resolved).map_or(-down_m, |h| h.down_m - down_m);
                let rate = if above_home > p.get(P::Q_LAND_FINAL_ALT) {
                    p.get(P::Q_WP_SPEED_DN)
                } else {
                    p.get(P::Q_LAND_SPEED)
                };
                VerticalTarget::ClimbRate { up_m_s: -rate }
            }
            _ if !alt_ok => VerticalTarget::ClimbRate {
                up_m_s: climb_stick * if climb_stick > 0.0 { up } else { dn },
            },
            FlightMode::QHover | FlightMode::QLoiter if climb_stick != 0.0 => {
                self.stick_v_active = true;
                VerticalTarget::ClimbRate {
                    up_m_s: climb_stick * if climb_stick > 0.0 { up } else { dn },
                }
            }
            _ => {
                if self.stick_v_active {
                    self.stick_v_active = false;
                    self.hold_down_m = down_m;
                }
                VerticalTarget::Altitude {
                    down_m: self.hold_down_m,
                    max_up_m_s: up,
                    max_down_m_s: dn,
                }
            }
        }
    }

    /// The horizontal target of the position modes.
    fn horizontal_target(
        &mut self,
        p: &Params,
        sticks: &super::rc::Sticks,
        e: &crate::estimation::NavEstimate,
        yaw: f32,
    ) -> HorizontalTarget {
        match self.mode {
            FlightMode::QLoiter if sticks.roll != 0.0 || sticks.pitch != 0.0 => {
                self.stick_h_active = true;
                let v = p.get(P::Q_LOIT_SPEED);
                // Stick forward (pitch negative) flies forward.
                let fwd = -sticks.pitch * v;
                let right = sticks.roll * v;
                let (s, c) = f::sincosf(yaw);
                HorizontalTarget::Velocity {
                    north_m_s: c * fwd - s * right,
                    east_m_s: s * fwd + c * right,
                }
            }
            FlightMode::QRtl => {
                let (hn, he) =
                    self.home.filter(|h| h.resolved).map_or((0.0, 0.0), |h| (h.north_m, h.east_m));
                let dn = hn - e.pos_ned_m.x;
                let de = he - e.pos_ned_m.y;
                if dn * dn + de * de < QRTL_LAND_RADIUS_M * QRTL_LAND_RADIUS_M {
                    self.enter_mode(FlightMode::QLand);
                    self.hold_north_m = hn;
                    self.hold_east_m = he;
                }
                HorizontalTarget::Position { north_m: hn, east_m: he }
            }
            _ => {
                if self.stick_h_active {
                    self.stick_h_active = false;
                    self.hold_north_m = e.pos_ned_m.x;
                    self.hold_east_m = e.pos_ned_m.y;
                }
                HorizontalTarget::Position { north_m: self.hold_north_m, east_m: self.hold_east_m }
            }
        }
    }

    fn update_nav_status(&mut self, e: &crate::estimation::NavEstimate, h: HorizontalTarget) {
        if let HorizontalTarget::Position { north_m, east_m } = h {
            let dn = north_m - e.pos_ned_m.x;
            let de = east_m - e.pos_ned_m.y;
            self.nav.wp_dist_m = f::sqrtf(dn * dn + de * de);
            self.nav.target_bearing_rad = f::atan2f(de, dn);
        } else {
            self.nav.wp_dist_m = 0.0;
        }
        let target_down = self.takeoff_down_m.unwrap_or(self.hold_down_m);
        self.nav.alt_error_m = e.pos_ned_m.z - target_down;
    }

    /// Medium task: derived constants, failsafes, land detector, auto-disarm.
    pub fn medium(&mut self, now: Micros, p: &Params) {
        let dt = step_dt(now, &mut self.last_medium, 1.0 / p.get(P::SCHED_MED_HZ));
        self.geom = MixerGeometry::from_params(p);
        self.cfg = super::RequestConfig::from_params(p);
        self.outer_period_s = 1.0 / p.get(P::SCHED_OUTER_HZ);
        let was_short = self.rc.short_failsafe;
        let long_edge = self.rc.check_failsafe(now, p);
        let flying = self.armed && self.landed != LandedState::OnGround;
        if self.rc.short_failsafe && !was_short {
            self.events.push(Severity::Warning, "RC failsafe");
        }
        if long_edge {
            let action = failsafe::rc::on_long_loss(&self.failsafe_situation());
            self.apply_failsafe(now, action);
        }
        let gcs_lost = self.gcs_fs.check(now, self.gcs_heartbeat, p, &self.failsafe_situation());
        self.apply_failsafe(now, gcs_lost);
        let pos_lost = failsafe::position::check(&self.failsafe_situation());
        self.apply_failsafe(now, pos_lost);

        if flying && self.landed != LandedState::Takeoff {
            let auto_land = self.mode == FlightMode::Auto && self.auto.landing();
            if self.mode == FlightMode::QLand || auto_land {
                self.landed = LandedState::Landing;
            }
            let vd = self.est.estimate().vel_ned_m_s.z;
            let hover = Self::hover_thrust_n(p);
            let inputs = LandInputs {
                descent_commanded: self.descending,
                vel_down_m_s: vd,
                thrust_n: self.thrust_n,
                hover_thrust_n: hover,
                dt_s: dt,
            };
            if self.land_det.update(p, &inputs) {
                self.landed = LandedState::OnGround;
                self.reset_controllers();
                self.events.push(Severity::Info, "Land complete");
                if auto_land {
                    // Before the disarm: MISSION_ITEM_REACHED precedes the disarmed heartbeat.
                    self.auto_touchdown();
                }
                if self.mode == FlightMode::QLand || auto_land {
                    self.disarm("Disarming: landed");
                }
            }
        }

        if self.armed
            && self.landed == LandedState::OnGround
            && self.rc.throttle_low(now, self.cfg.fs_short_s)
        {
            self.idle_s += dt;
            let delay = p.get(P::DISARM_DELAY);
            if delay > 0.0 && self.idle_s >= delay {
                self.disarm("Auto disarmed");
            }
        } else {
            self.idle_s = 0.0;
        }
    }

    /// What the failsafes look at now.
    pub fn failsafe_situation(&self) -> Situation {
        Situation {
            mode: self.mode,
            flying: self.armed && self.landed != LandedState::OnGround,
            fixed_wing: self.trans.fw_or_to_fw(),
            home_set: self.home.is_some(),
            health: self.est.estimate().health,
            landing: self.mode == FlightMode::QLand
                || (self.mode == FlightMode::Auto && self.auto.landing()),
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
            Some(Action::Return { first }) => {
                if self.request_mode(now, first).is_err()
                    && self.request_mode(now, FlightMode::QRtl).is_err()
                {
                    let _ = self.request_mode(now, FlightMode::QLand);
                }
            }
            Some(Action::Land) => {
                // Always accepted.
                let _ = self.request_mode(now, FlightMode::QLand);
            }
        }
    }

    /// Slow task: estimator milestones for the ground station (edges of the health bits).
    pub fn slow(&mut self, _now: Micros, _p: &Params) {
        let h = self.est.estimate().health.0;
        let rose = h & !self.reported_health;
        let fell = !h & self.reported_health;
        if rose & Health::ATTITUDE != 0 {
            self.events.push(Severity::Info, "AHRS: attitude converged");
        }
        if rose & Health::HORIZ_POS != 0 {
            self.events.push(Severity::Info, "EKF: using GPS");
        }
        if fell & Health::GPS != 0 {
            self.events.push(Severity::Warning, "GPS: fix lost");
        }
        self.reported_health = h;
    }
}

/// QSTABILIZE throttle: stick 0..Q_THR_MID gives 0..hover thrust, the rest up to the total
/// rotor limit (the shape of ArduPilot's throttle mid / hover learn, with a fixed hover).
/// Always inlined: size-report.py found the out-of-line copy reading stack-passed arguments,
/// which this AVR toolchain miscompiles (firmware notes F3/F4).
#[inline(always)]
fn throttle_curve(p: &Params, g: &MixerGeometry, stick: f32, hover_n: f32) -> f32 {
    let mid = p.get(P::Q_THR_MID);
    let max = 2.0 * g.f_max_front + g.f_max_rear;
    if stick < mid {
        hover_n * stick / mid
    } else {
        hover_n + (stick - mid) / (1.0 - mid) * (max - hover_n)
    }
}
