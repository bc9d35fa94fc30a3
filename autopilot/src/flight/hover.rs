//! The hover stack and the hover modes' guidance (thesis §3.2).
//!
//! [`HoverStack`]: the attitude cascade, the decoupling mixer and the position/altitude
//! controller, with the attitude target and thrust the outer step leaves for the fast step.
//! The `impl Vehicle` below turns each hover mode (QSTABILIZE, QHOVER, QLOITER, GUIDED,
//! QLAND, QRTL, AUTO in hover) into the stack's horizontal and vertical targets.

use super::rc::Sticks;
use super::{LandedState, Severity, Vehicle};
use crate::control::attitude::{AttitudeController, AttitudeTarget};
use crate::control::mixer::{self, MixerGeometry, MixerLimits};
use crate::control::navigation::TargetBearing;
use crate::control::position::{
    HorizontalTarget, PositionController, PositionInput, VerticalTarget,
};
use crate::estimation::{Health, NavEstimate};
use crate::math::{f, Quat, Vec3, DEG_TO_RAD, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};
use crate::texts;
use crate::types::actuators::ActuatorCommands;
use crate::types::modes::FlightMode;

/// Horizontal distance to home at which QRTL starts its landing, m (assumed).
const QRTL_LAND_RADIUS_M: f32 = 2.0;
/// Height band in which a take-off counts as complete, m (assumed).
const TAKEOFF_DONE_BAND_M: f32 = 0.5;
/// Tilt limit of a landing's final phase (below Q_LAND_FINAL_ALT), deg, beyond the lean the
/// steady wind needs (the velocity integrators' trim, `PositionInput::tilt_max_rad`):
/// ArduCopter's land controller limits the lean angle to 7 deg near the ground, so a late
/// correction cannot put a leaning aircraft onto its gear (a foot catching while the vehicle
/// slides and leans).
const LAND_FINAL_TILT_MAX_DEG: f32 = 7.0;
/// QLOITER's braking after a stick release: the share of Q_LOIT_ACC_MAX the velocity target
/// falls at (assumed: headroom under the position controller's acceleration clamp lets the
/// velocity loop follow the ramp instead of lagging it and overshooting; ArduCopter brakes at
/// LOIT_BRK_ACCEL 2.5 m/s2 under LOIT_ACC_MAX 5 m/s2, a share of 0.5).
const BRAKE_ACC_SHARE: f32 = 0.8;
/// Ground speed below which the braking vehicle counts as stopped and the hold point is
/// latched, m/s (assumed: what is left then carries it v^2 / (2 Q_LOIT_ACC_MAX) = 1.5 cm on).
const BRAKE_STOPPED_M_S: f32 = 0.3;
/// QACRO's stick shaping time constant, s (ArduCopter's ATC_INPUT_TC default): a stick
/// step becomes a rate the rate loops can follow, so the target does not run ahead and the
/// aircraft overshoot catching up.
#[cfg(feature = "qacro")]
const ACRO_INPUT_TC_S: f32 = 0.15;
/// How far QACRO's attitude target may lead the estimate, rad (assumed: about 29 deg, near
/// Q_ANGLE_MAX's default and 0.3 s of full roll rate).
#[cfg(feature = "qacro")]
const ACRO_LEAD_MAX_RAD: f32 = 0.5;

/// The hover control stack.
pub struct HoverStack {
    pub attitude: AttitudeController,
    pub position: PositionController,
    pub geom: MixerGeometry,
    /// Which mixer outputs saturated in the last fast step (the integrators stop there).
    pub limits: MixerLimits,
    /// The attitude target of the last outer step.
    pub att_target: AttitudeTarget,
    /// Collective thrust demand from the outer step, N.
    pub thrust_n: f32,
    /// The mixer's rotor forces and rear tilt of the last fast step.
    pub forces: mixer::RotorForces,
    /// A descent was commanded in the last outer step (for the land detector).
    pub descending: bool,
    /// Sine and cosine of half the heading target, for the yaw it was computed at: the
    /// heading target stays put between pilot or mission yaw changes.
    half_yaw: (f32, (f32, f32)),
}

impl HoverStack {
    /// sin and cos of half of `yaw_rad`, recomputed only when the yaw changed.
    fn half_yaw_sin_cos(&mut self, yaw_rad: f32) -> (f32, f32) {
        if self.half_yaw.0 != yaw_rad {
            self.half_yaw = (yaw_rad, f::sincosf(0.5 * yaw_rad));
        }
        self.half_yaw.1
    }
}

impl HoverStack {
    pub fn new(p: &Params) -> Self {
        HoverStack {
            attitude: AttitudeController::new(),
            position: PositionController::new(),
            geom: MixerGeometry::from_params(p),
            limits: MixerLimits::default(),
            att_target: AttitudeTarget::default(),
            thrust_n: 0.0,
            forces: mixer::RotorForces::default(),
            descending: false,
            half_yaw: (0.0, (0.0, 1.0)),
        }
    }

    /// Controller state cleared (arming, take-off, touchdown).
    pub fn reset(&mut self) {
        self.attitude.reset();
        self.position.reset();
        self.limits = MixerLimits::default();
    }

    /// One fast step in plain hover: attitude cascade and mixer into `out`.
    pub fn fly(&mut self, p: &Params, e: &NavEstimate, dt: f32, out: &mut ActuatorCommands) {
        let torque =
            self.attitude.update(p, e.attitude, e.rate_rad_s, &self.att_target, dt, &self.limits);
        let (forces, limits) = mixer::mix(&self.geom, self.thrust_n, torque);
        self.limits = limits;
        self.forces = forces;
        mixer::to_commands(&self.geom, &forces, out);
    }

    /// The rear rotor's sideways force per unit of collective thrust (body y): the tilt
    /// that balances yaw (positive alpha pushes toward -y; plant/src/rotor.rs `thrust_axes`)
    /// times the rear rotor's share of the thrust from the geometry. Not the mixer's rear
    /// force: that goes through the motor's thrust map, 15 % under the plant's in the hover.
    pub fn rear_side_per_thrust(&self) -> f32 {
        -self.geom.rear_share() * self.forces.rear_tilt_rad
    }

    /// One fast step with the rate target scaled by the hover weight `w` (transitions): the
    /// hover share of the commands into `out`, or nothing (and the cascade reset) at `w` 0.
    pub fn fly_weighted(
        &mut self,
        p: &Params,
        e: &NavEstimate,
        dt: f32,
        w: f32,
        out: &mut ActuatorCommands,
    ) {
        if w > 0.0 {
            let rt = self.attitude.rate_target_for(p, e.attitude, &self.att_target) * w;
            let torque = self.attitude.update_rates(p, rt, e.rate_rad_s, dt, &self.limits);
            let (forces, limits) = mixer::mix(&self.geom, self.thrust_n, torque);
            self.limits = limits;
            mixer::to_commands(&self.geom, &forces, out);
        } else {
            self.attitude.reset();
        }
    }
}

impl Vehicle {
    /// Hover thrust from the mass parameter, N.
    pub(super) fn hover_thrust_n(p: &Params) -> f32 {
        p.get(P::AF_MASS) * GRAVITY_M_S2
    }

    /// Outer step of the hover modes: targets of the mode -> attitude target and thrust.
    pub(super) fn outer_hover(
        &mut self,
        p: &Params,
        sticks: &Sticks,
        e: &NavEstimate,
        dt: f32,
        yaw_rate: f32,
    ) {
        let e = *e;
        let yaw_now = e.euler_rad.z;

        let hover_n = Self::hover_thrust_n(p);
        let angle_max = p.get(P::Q_ANGLE_MAX) * DEG_TO_RAD;
        let pos_ok = e.health.has(Health::HORIZ_POS);
        let alt_ok = e.health.has(Health::VERT_POS);
        let mut roll = sticks.roll * angle_max;
        let mut pitch = sticks.pitch * angle_max;
        self.hover.descending = false;

        match self.mode {
            FlightMode::QStabilize => {
                self.hover.thrust_n = throttle_curve(p, &self.hover.geom, sticks.throttle, hover_n);
                self.hover.descending = sticks.throttle < 0.1;
            }
            #[cfg(feature = "qacro")]
            FlightMode::QAcro => {
                self.hover.thrust_n = throttle_curve(p, &self.hover.geom, sticks.throttle, hover_n);
                self.hover.descending = sticks.throttle < 0.1;
                self.hover.att_target = self.acro_target(p, sticks, &e, dt, yaw_rate);
                self.nav_status.nav_roll_rad = e.euler_rad.x;
                self.nav_status.nav_pitch_rad = e.euler_rad.y;
                return;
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
                    speed_max_m_s: self.fw.hover_speed_limit(),
                    tilt_max_rad: 0.0,
                };
                let (a_up, climb) = self.hover.position.vertical(p, &input, &self.hover.limits);
                let tilt_cos = (f::cosf(roll) * f::cosf(pitch)).max(0.7);
                self.hover.thrust_n = p.get(P::AF_MASS) * (GRAVITY_M_S2 + a_up) / tilt_cos;
                self.hover.descending = climb < -0.05;
                self.nav_status.alt_error_m = e.pos_ned_m.z - self.targets.down_m;
            }
            FlightMode::QLoiter
            | FlightMode::Guided
            | FlightMode::QLand
            | FlightMode::QRtl
            | FlightMode::Auto
            | FlightMode::Takeoff => {
                let h = self.horizontal_target(p, sticks, &e, yaw_now);
                let v = self.vertical_target(p, sticks.climb, e.pos_ned_m.z, alt_ok);
                if let VerticalTarget::ClimbRate { up_m_s } = v {
                    self.hover.descending = up_m_s < -0.05;
                }
                let tilt_max_rad = if self.land_final(p, e.pos_ned_m.z) {
                    LAND_FINAL_TILT_MAX_DEG * DEG_TO_RAD
                } else {
                    0.0
                };
                let input = PositionInput {
                    h,
                    v,
                    pos: e.pos_ned_m,
                    vel: e.vel_ned_m_s,
                    yaw_rad: yaw_now,
                    dt_s: dt,
                    speed_max_m_s: self.fw.hover_speed_limit(),
                    tilt_max_rad,
                };
                if pos_ok {
                    let out = self.hover.position.update(p, &input, &self.hover.limits);
                    roll = out.roll_rad;
                    pitch = out.pitch_rad;
                    self.hover.thrust_n = out.thrust_n;
                } else if e.health.has(Health::HORIZ_VEL)
                    && sticks.roll == 0.0
                    && sticks.pitch == 0.0
                    && !self.land_detector.maybe()
                {
                    // No position, a dead-reckoned velocity (after a back transition without
                    // GPS, or the rotor-drag one in the hover): brake to rest on it. Level once
                    // the gear probably touches: its friction is no drag.
                    let input = PositionInput {
                        h: HorizontalTarget::Velocity { north_m_s: 0.0, east_m_s: 0.0 },
                        ..input
                    };
                    let out = self.hover.position.update(p, &input, &self.hover.limits);
                    roll = out.roll_rad;
                    pitch = out.pitch_rad;
                    self.hover.thrust_n = out.thrust_n;
                } else {
                    // No position: level attitude (or the pilot's), altitude loop only.
                    let (a_up, _) = self.hover.position.vertical(p, &input, &self.hover.limits);
                    self.hover.thrust_n = p.get(P::AF_MASS) * (GRAVITY_M_S2 + a_up);
                }
                self.update_nav_status(&e, h);
            }
            // The wing's modes (`is_wing_only`, and RTL) fly in outer_fw; here only when on
            // the ground or after a transition fell back to hover: land (and QACRO left out
            // of the build, which cannot be entered).
            mode => {
                let left_out = cfg!(not(feature = "qacro")) && mode == FlightMode::QAcro;
                debug_assert!(mode.is_wing_only() || mode == FlightMode::Rtl || left_out);
                self.enter_mode(FlightMode::QLand);
            }
        }
        if self.hover.descending && self.land_detector.maybe() {
            // A likely touchdown: the thrust goes down to its floor (land_detect.rs), and the
            // wind trim is forgotten (the gear's friction holds the aircraft now; kept, it
            // leaned the aircraft 11 deg on its gear in 6 m/s of wind).
            self.hover.thrust_n =
                self.hover.thrust_n.min(self.land_detector.thrust_ceiling_n(hover_n));
            self.hover.position.forget_xy_trim();
        }
        self.nav_status.nav_roll_rad = roll;
        self.nav_status.nav_pitch_rad = pitch;
        let half_yaw = self.hover.half_yaw_sin_cos(self.targets.yaw_rad);
        self.hover.att_target = AttitudeTarget {
            attitude: Quat::from_euler_half_yaw(roll, pitch, half_yaw),
            rate_ff_rad_s: Vec3::new(0.0, 0.0, yaw_rate),
        };
    }

    /// QACRO's attitude target: the stick rates (full stick: Q_A_RATE_R_MAX, Q_A_RATE_P_MAX,
    /// and `yaw_rate`) through a first-order lag of [`ACRO_INPUT_TC_S`] as the feed-forward,
    /// and the attitude they move, integrated in the body frame. Centred sticks leave it
    /// where it is, so the attitude loop holds it (ArduCopter's ACRO without its trainer).
    /// The target never leads the estimate by more than [`ACRO_LEAD_MAX_RAD`]: a rate the
    /// rotors cannot follow does not wind up an attitude error that would fling the aircraft
    /// round once the stick is back.
    #[cfg(feature = "qacro")]
    fn acro_target(
        &mut self,
        p: &Params,
        sticks: &Sticks,
        e: &NavEstimate,
        dt: f32,
        yaw_rate: f32,
    ) -> AttitudeTarget {
        let stick = Vec3::new(
            sticks.roll * p.get(P::Q_A_RATE_R_MAX) * DEG_TO_RAD,
            sticks.pitch * p.get(P::Q_A_RATE_P_MAX) * DEG_TO_RAD,
            yaw_rate,
        );
        let k = (dt * (1.0 / ACRO_INPUT_TC_S)).min(1.0);
        let rates = self.targets.acro_rate + (stick - self.targets.acro_rate) * k;
        self.targets.acro_rate = rates;
        let mut q = self.targets.acro_att.integrate(rates, dt);
        let lead = e.attitude.error_to(q);
        let n = lead.norm();
        if n > ACRO_LEAD_MAX_RAD {
            q = e.attitude * Quat::from_axis_angle(lead * (1.0 / n), ACRO_LEAD_MAX_RAD);
        }
        self.targets.acro_att = q;
        AttitudeTarget { attitude: q, rate_ff_rad_s: rates }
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
        if let Some(t) = self.targets.takeoff_down_m {
            if (down_m - t).abs() < TAKEOFF_DONE_BAND_M {
                self.targets.takeoff_down_m = None;
                self.landed = LandedState::InAir;
                self.targets.down_m = t;
                self.events.push(Severity::Info, texts::TAKEOFF_COMPLETE);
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
            FlightMode::QLand | FlightMode::Auto if self.landing() => {
                let rate = if self.land_final(p, down_m) {
                    p.get(P::Q_LAND_SPEED)
                } else {
                    p.get(P::Q_WP_SPEED_DN)
                };
                VerticalTarget::ClimbRate { up_m_s: -rate }
            }
            _ if !alt_ok => VerticalTarget::ClimbRate {
                up_m_s: climb_stick * if climb_stick > 0.0 { up } else { dn },
            },
            FlightMode::QHover | FlightMode::QLoiter if climb_stick != 0.0 => {
                self.targets.stick_v = true;
                VerticalTarget::ClimbRate {
                    up_m_s: climb_stick * if climb_stick > 0.0 { up } else { dn },
                }
            }
            _ => {
                if self.targets.stick_v {
                    self.targets.stick_v = false;
                    self.targets.down_m = down_m;
                }
                VerticalTarget::Altitude {
                    down_m: self.targets.down_m,
                    max_up_m_s: up,
                    max_down_m_s: dn,
                }
            }
        }
    }

    /// QLAND, or AUTO on a landing item: the vertical descent.
    fn landing(&self) -> bool {
        self.mode == FlightMode::QLand || (self.mode == FlightMode::Auto && self.auto.landing())
    }

    /// Landing and at or below Q_LAND_FINAL_ALT above home (above the origin before home is set).
    fn land_final(&self, p: &Params, down_m: f32) -> bool {
        self.landing() && self.above_home_m(down_m) <= p.get(P::Q_LAND_FINAL_ALT)
    }

    /// The estimated height above home (above the origin before home is set), m.
    pub(super) fn above_home_m(&self, down_m: f32) -> f32 {
        self.home.filter(|h| h.resolved).map_or(-down_m, |h| h.down_m - down_m)
    }

    /// The horizontal target of the position modes.
    fn horizontal_target(
        &mut self,
        p: &Params,
        sticks: &Sticks,
        e: &NavEstimate,
        yaw: f32,
    ) -> HorizontalTarget {
        match self.mode {
            FlightMode::QLoiter if sticks.roll != 0.0 || sticks.pitch != 0.0 => {
                self.targets.stick_h = true;
                self.targets.brake_ne_m_s = None;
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
                // The rally point chosen at entry, else home.
                let (hn, he) = self.return_ne(self.return_to).unwrap_or((0.0, 0.0));
                let dn = hn - e.pos_ned_m.x;
                let de = he - e.pos_ned_m.y;
                if dn * dn + de * de < QRTL_LAND_RADIUS_M * QRTL_LAND_RADIUS_M {
                    self.enter_mode(FlightMode::QLand);
                    self.targets.north_m = hn;
                    self.targets.east_m = he;
                }
                HorizontalTarget::Position { north_m: hn, east_m: he }
            }
            // Sticks released: brake to a stop on a velocity target that falls at
            // Q_LOIT_ACC_MAX x BRAKE_ACC_SHARE, then hold where the vehicle stopped (ArduPlane's
            // QLOITER is ArduCopter's AC_Loiter: it never flies back to the release point).
            FlightMode::QLoiter if self.targets.stick_h => {
                let [mut vn, mut ve] =
                    self.targets.brake_ne_m_s.unwrap_or([e.vel_ned_m_s.x, e.vel_ned_m_s.y]);
                let v = f::sqrtf(vn * vn + ve * ve);
                let dv = p.get(P::Q_LOIT_ACC_MAX) * BRAKE_ACC_SHARE * self.clock.outer_period_s;
                if v > dv {
                    let k = (v - dv) / v;
                    vn *= k;
                    ve *= k;
                } else {
                    (vn, ve) = (0.0, 0.0);
                }
                let (un, ue) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
                if v > dv || un * un + ue * ue > BRAKE_STOPPED_M_S * BRAKE_STOPPED_M_S {
                    self.targets.brake_ne_m_s = Some([vn, ve]);
                    HorizontalTarget::Velocity { north_m_s: vn, east_m_s: ve }
                } else {
                    self.targets.latch_horizontal(e);
                    HorizontalTarget::Position { north_m: e.pos_ned_m.x, east_m: e.pos_ned_m.y }
                }
            }
            _ => {
                if self.targets.stick_h {
                    self.targets.latch_horizontal(e);
                }
                HorizontalTarget::Position {
                    north_m: self.targets.north_m,
                    east_m: self.targets.east_m,
                }
            }
        }
    }

    fn update_nav_status(&mut self, e: &NavEstimate, h: HorizontalTarget) {
        if let HorizontalTarget::Position { north_m, east_m } = h {
            let dn = north_m - e.pos_ned_m.x;
            let de = east_m - e.pos_ned_m.y;
            self.nav_status.wp_dist_m = f::sqrtf(dn * dn + de * de);
            self.nav_status.target_bearing = TargetBearing::Toward([dn, de]);
        } else {
            self.nav_status.wp_dist_m = 0.0;
        }
        let target_down = self.targets.takeoff_down_m.unwrap_or(self.targets.down_m);
        self.nav_status.alt_error_m = e.pos_ned_m.z - target_down;
    }
}

/// QSTABILIZE throttle: stick 0..Q_THR_MID gives 0..hover thrust, the rest up to the total
/// rotor limit (the shape of ArduPilot's throttle mid / hover learn, with a fixed hover).
/// Always inlined: size-report.py found the out-of-line copy reading stack-passed arguments,
/// which this AVR toolchain miscompiles (firmware/README.md, Known problems).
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
