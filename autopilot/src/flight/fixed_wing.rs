//! Fixed-wing flight of the vehicle: the transitions (control::transition) inside the fast and
//! outer tasks, and the fixed-wing modes' guidance (MANUAL, STABILIZE, RTL, GUIDED and AUTO in
//! FW). This is the one fixed-wing integration: the SITL, the firmware and every cruise and
//! transition scenario fly it. Per task:
//! - fast: hover cascade with its rate target scaled by the hover weight `w`, cruise attitude
//!   PIDs on the surfaces, [`transition::blend`] of the two by `w` and the front tilt;
//! - outer: navigator (L1, altitude, airspeed) references blended with the hover references
//!   (level while accelerating, [`transition::brake_pitch`] while braking) by `w`; the hover
//!   thrust from the vertical loop over cos(roll) cos(pitch) cos(front tilt).
//!
//! ArduPlane QuadPlane behaviour: a fixed-wing mode chosen in hover starts the forward
//! transition (MANUAL: none, fixed-wing at once), a Q mode chosen in FW the back transition;
//! a failed forward transition lands (Q_TRANS_FAIL_ACT 0: QLAND); RTL flies home at
//! ALT_HOLD_RTL and lands vertically there (Q_RTL_MODE 1); VTOL landings in AUTO start their
//! back transition one stopping distance out, hover to the point and descend.

use super::{Severity, Vehicle};
use crate::control::attitude::AttitudeTarget;
use crate::control::cruise::CruiseAttitude;
use crate::control::navigation::Navigator;
use crate::control::navigation::{Lateral, NavInput, NavOutput, NavTarget};
use crate::control::position::{HorizontalTarget, PositionInput, VerticalTarget};
use crate::control::transition::Transition;
use crate::control::transition::{self};
use crate::estimation::{Health, NavEstimate};
use crate::flight::rc::Sticks;
use crate::flight::VtolState;
use crate::math::{f, Quat, Vec3, DEG_TO_RAD, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};
use crate::texts;
use crate::types::modes::FlightMode;

/// Lowest cos(roll) cos(pitch) cos(tilt) the hover thrust is divided by (assumed: at
/// larger angles the rotors cannot hold the height anyway).
const THRUST_COS_MIN: f32 = 0.5;

/// The fixed-wing stack: cruise attitude loops, navigator, transition, and the references
/// and speeds they fly to.
pub struct FwStack {
    pub cruise: CruiseAttitude,
    pub navigator: Navigator,
    pub transition: Transition,
    /// Cruise references and throttle from the last outer step.
    roll_ref_rad: f32,
    pitch_ref_rad: f32,
    throttle: f32,
    /// DO_CHANGE_SPEED: airspeed target (FW) and hover speed limit (Q modes), m/s; 0 = the
    /// parameter (AIRSPEED_CRUISE, Q_LOIT_SPEED).
    airspeed_m_s: f32,
    hover_speed_m_s: f32,
    /// Back transition's brake: track direction and speed when the hover loops came in;
    /// `brake_from_m_s > 0` while braking (also after MC until the hover modes can hold).
    brake_from_m_s: f32,
    brake_dir: [f32; 2],
    brake_s: f32,
    /// Start of the FW leg to the hold point (AUTO: the previous item, RTL: where it began).
    pub leg_from: [f32; 2],
    /// The leg's end was reached (navigator) in the last outer step.
    pub reached: bool,
}

impl FwStack {
    pub fn new() -> Self {
        FwStack {
            cruise: CruiseAttitude::new(),
            navigator: Navigator::new(),
            transition: Transition::new(),
            roll_ref_rad: 0.0,
            pitch_ref_rad: 0.0,
            throttle: 0.0,
            airspeed_m_s: 0.0,
            hover_speed_m_s: 0.0,
            brake_from_m_s: 0.0,
            brake_dir: [0.0; 2],
            brake_s: 0.0,
            leg_from: [0.0; 2],
            reached: false,
        }
    }

    pub fn braking(&self) -> bool {
        self.brake_from_m_s > 0.0
    }

    /// After a disarm: back in hover, references cleared; the DO_CHANGE_SPEED airspeed stays.
    pub fn reset_on_disarm(&mut self) {
        self.transition = Transition::new();
        self.roll_ref_rad = 0.0;
        self.pitch_ref_rad = 0.0;
        self.throttle = 0.0;
        self.hover_speed_m_s = 0.0;
        self.brake_from_m_s = 0.0;
        self.brake_dir = [0.0; 2];
        self.brake_s = 0.0;
        self.leg_from = [0.0; 2];
        self.reached = false;
    }

    /// Airspeed target now, m/s.
    fn airspeed_target(&self, p: &Params) -> f32 {
        if self.airspeed_m_s > 0.0 {
            self.airspeed_m_s
        } else {
            p.get(P::AIRSPEED_CRUISE)
        }
    }

    /// Hover speed limit for PositionInput (0 = Q_LOIT_SPEED).
    pub fn hover_speed_limit(&self) -> f32 {
        self.hover_speed_m_s
    }

    /// DO_CHANGE_SPEED: the airspeed target or the hover speed limit, m/s.
    pub fn set_speed(&mut self, airspeed: bool, speed_m_s: f32) {
        if airspeed {
            self.airspeed_m_s = speed_m_s;
        } else {
            self.hover_speed_m_s = speed_m_s;
        }
    }

    /// The cruise throttle of the last outer step.
    pub fn throttle(&self) -> f32 {
        self.throttle
    }

    /// The cruise attitude references of the last outer step: (roll, pitch), rad.
    pub fn refs_rad(&self) -> (f32, f32) {
        (self.roll_ref_rad, self.pitch_ref_rad)
    }
}

impl Default for FwStack {
    fn default() -> Self {
        Self::new()
    }
}

impl Vehicle {
    /// MAV_VTOL_STATE now (EXTENDED_SYS_STATE).
    pub fn vtol_state(&self) -> VtolState {
        self.fw.transition.state()
    }

    /// Start the forward transition (from hover or a back transition).
    pub(super) fn start_forward(&mut self) {
        if self.fw.transition.fw_or_to_fw() {
            return;
        }
        self.fw.transition.start_forward();
        self.fw.brake_from_m_s = 0.0;
        self.fw.navigator.reset();
        self.fw.cruise.reset();
        let e = self.estimator.estimate();
        self.targets.yaw_rad = e.euler_rad.z;
        self.fw.leg_from = [e.pos_ned_m.x, e.pos_ned_m.y];
        self.events.push(Severity::Info, texts::TRANSITION_STARTED);
    }

    /// Start the back transition here: brake along the present track, hold this height.
    pub(super) fn start_back(&mut self) {
        if !self.fw.transition.fw_or_to_fw() {
            return;
        }
        self.fw.transition.start_back();
        let e = self.estimator.estimate();
        let (vn, ve) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
        let gs = f::sqrtf(vn * vn + ve * ve).max(0.1);
        self.fw.brake_from_m_s = gs;
        self.fw.brake_dir = [vn / gs, ve / gs];
        self.fw.brake_s = 0.0;
        self.targets.down_m = e.pos_ned_m.z;
        self.targets.yaw_rad = e.euler_rad.z;
        self.events.push(Severity::Info, texts::BACK_TRANSITION_STARTED);
    }

    /// The transition a mode change asks for (called by `enter_mode`).
    pub(super) fn transition_for_mode(&mut self, mode: FlightMode) {
        let flying = self.armed && self.landed != super::LandedState::OnGround;
        if !flying {
            return;
        }
        match mode {
            m if m.is_vtol() => self.start_back(),
            FlightMode::Manual => {
                self.fw.transition.force_fw();
                self.fw.brake_from_m_s = 0.0;
            }
            FlightMode::Stabilize | FlightMode::Fbwa => self.start_forward(),
            FlightMode::Rtl => {
                self.start_forward();
                let e = self.estimator.estimate();
                self.fw.leg_from = [e.pos_ned_m.x, e.pos_ned_m.y];
                let home = self.home.filter(|h| h.resolved);
                let alt = self.rtl_alt_m(self.estimator.estimate().pos_ned_m.z);
                if let Some(h) = home {
                    self.targets.north_m = h.north_m;
                    self.targets.east_m = h.east_m;
                    self.targets.down_m = h.down_m - alt;
                }
            }
            FlightMode::Guided if self.fw.transition.fw_or_to_fw() => self.loiter_ahead(0.0),
            _ => {}
        }
    }

    /// RTL altitude above home, m (ALT_HOLD_RTL; -1: the height now).
    fn rtl_alt_m(&self, down_now_m: f32) -> f32 {
        let home_down = self.home.filter(|h| h.resolved).map_or(0.0, |h| h.down_m);
        let now = home_down - down_now_m;
        let p = self.cfg.alt_hold_rtl_m;
        if p < 0.0 {
            now
        } else {
            p
        }
    }

    /// FW loiter centre `ahead_m` along and one loiter radius right of the track: the
    /// present course is the clockwise tangent there, so the aircraft joins without a turn.
    pub(super) fn loiter_ahead(&mut self, ahead_m: f32) {
        let e = self.estimator.estimate();
        let (vn, ve) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
        let gs = f::sqrtf(vn * vn + ve * ve);
        let (un, ue) = if gs > 1.0 {
            (vn / gs, ve / gs)
        } else {
            let (s, c) = f::sincosf(e.euler_rad.z);
            (c, s)
        };
        let r = self.cfg.loiter_rad_m;
        self.targets.north_m = e.pos_ned_m.x + un * ahead_m - ue * r;
        self.targets.east_m = e.pos_ned_m.y + ue * ahead_m + un * r;
    }

    /// Outer task while the fixed-wing side flies (see [`FwStack::outer_loops`]).
    pub(super) fn outer_fw(&mut self, p: &Params, sticks: &Sticks, dt: f32) {
        let e = *self.estimator.estimate();
        let w = self.fw.transition.hover_weight(p);
        let st = self.fw.transition.state();
        let (vn, ve) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
        let pos_ok = e.health.has(Health::HORIZ_POS);
        let v_stall = crate::control::envelope::stall_eas_m_s(p);
        // Speed along the braking track (the true airspeed without a position estimate).
        let along =
            if pos_ok { vn * self.fw.brake_dir[0] + ve * self.fw.brake_dir[1] } else { e.tas_m_s };
        if self.fw.braking() {
            self.fw.brake_s += dt;
            if w == 0.0 {
                // Gliding, rotors still forward: the ramp starts when the hover loops come in.
                self.fw.brake_from_m_s = along.max(0.1);
                self.fw.brake_s = 0.0;
            }
            let speed = if pos_ok { f::sqrtf(vn * vn + ve * ve) } else { e.tas_m_s };
            if st == VtolState::Mc && speed < p.get(P::Q_LOIT_SPEED) {
                self.end_brake();
                return;
            }
        }
        if w == 0.0 {
            self.targets.yaw_rad = e.euler_rad.z;
        }
        let ni = NavInput {
            pos_ned_m: [e.pos_ned_m.x, e.pos_ned_m.y, e.pos_ned_m.z],
            vel_ned_m_s: [vn, ve, e.vel_ned_m_s.z],
            yaw_rad: e.euler_rad.z,
            airspeed_m_s: e.airspeed_m_s,
            dt_s: dt,
        };
        let (mut roll, mut pitch) = if self.fw.braking() {
            // Wings level along the braking track, height held, throttle off.
            let brg = f::atan2f(self.fw.brake_dir[1], self.fw.brake_dir[0]);
            let t = NavTarget {
                lateral: Lateral::Bearing { rad: brg },
                down_m: self.targets.down_m,
                airspeed_m_s: crate::control::envelope::min_airspeed_m_s(p),
            };
            let o = self.fw.navigator.update(p, &t, &ni);
            self.fw.throttle = 0.0;
            (o.roll_rad, o.pitch_rad)
        } else {
            self.fw_mode_refs(p, sticks, &ni)
        };
        if st == VtolState::TransitionToFw && w >= 1.0 {
            self.fw.navigator.reset();
        }
        if w > 0.0 {
            let (h_roll, h_pitch) = if self.fw.braking() {
                let v_ref = transition::brake_speed(p, &self.fw.brake_from_m_s, &self.fw.brake_s);
                // Without a position the airspeed stands in for the speed; it says nothing at
                // low speed, so the nose-up stays at its stall-speed limit there (a steeper
                // stop would leave the attitude reference an unaided deceleration to misread).
                let v_brake = if pos_ok { e.airspeed_m_s } else { e.airspeed_m_s.max(v_stall) };
                (0.0, transition::brake_pitch(p, &along, &v_ref, &v_brake))
            } else {
                (0.0, 0.0)
            };
            roll = w * h_roll + (1.0 - w) * roll;
            pitch = w * h_pitch + (1.0 - w) * pitch;
            let input = PositionInput {
                h: HorizontalTarget::Velocity { north_m_s: 0.0, east_m_s: 0.0 },
                v: VerticalTarget::Altitude {
                    down_m: self.targets.down_m,
                    max_up_m_s: p.get(P::Q_PILOT_SPD_UP),
                    max_down_m_s: p.get(P::Q_PILOT_SPD_DN),
                },
                pos: e.pos_ned_m,
                vel: e.vel_ned_m_s,
                yaw_rad: e.euler_rad.z,
                dt_s: dt,
                speed_max_m_s: 0.0,
                tilt_max_rad: 0.0,
            };
            let (a_up, _) = self.hover.position.vertical(p, &input, &self.hover.limits);
            let tilt = self.fw.transition.tilt_deg() * DEG_TO_RAD;
            let c = (f::cosf(e.euler_rad.x) * f::cosf(e.euler_rad.y) * f::cosf(tilt))
                .max(THRUST_COS_MIN);
            self.hover.thrust_n = p.get(P::AF_MASS) * (GRAVITY_M_S2 + a_up) / c;
        } else {
            self.hover.thrust_n = 0.0;
            self.hover.position.reset();
        }
        self.fw.roll_ref_rad = roll;
        self.fw.pitch_ref_rad = pitch;
        self.nav_status.nav_roll_rad = roll;
        self.nav_status.nav_pitch_rad = pitch;
        self.hover.descending = false;
        self.hover.att_target = AttitudeTarget {
            attitude: Quat::from_euler(roll, pitch, self.targets.yaw_rad),
            rate_ff_rad_s: Vec3::ZERO,
        };
    }

    /// Braking over: the hover modes take over from where the vehicle is (AUTO keeps its
    /// item's point; QRTL flies to home by itself).
    fn end_brake(&mut self) {
        self.fw.brake_from_m_s = 0.0;
        let e = self.estimator.estimate();
        if self.mode == FlightMode::Auto {
            self.targets.down_m = self.auto.target_down_m();
        } else {
            self.targets.north_m = e.pos_ned_m.x;
            self.targets.east_m = e.pos_ned_m.y;
            self.targets.down_m = e.pos_ned_m.z;
        }
        self.hover.position.reset();
    }

    /// The fixed-wing references of the present mode: (roll, pitch); sets the throttle.
    fn fw_mode_refs(&mut self, p: &Params, s: &Sticks, ni: &NavInput) -> (f32, f32) {
        match self.mode {
            FlightMode::Manual | FlightMode::Stabilize | FlightMode::Fbwa => {
                // The pilot's attitude within the limits and the pilot's throttle (FBWA).
                self.fw.throttle = s.throttle;
                let pitch_lim = if s.pitch >= 0.0 {
                    p.get(P::PTCH_LIM_MAX_DEG)
                } else {
                    -p.get(P::PTCH_LIM_MIN_DEG)
                };
                (
                    s.roll * p.get(P::ROLL_LIMIT_DEG) * DEG_TO_RAD,
                    (p.get(P::PTCH_TRIM_DEG) + s.pitch * pitch_lim) * DEG_TO_RAD,
                )
            }
            _ => {
                let lateral = self.fw_lateral();
                let t = NavTarget {
                    lateral,
                    down_m: self.targets.down_m,
                    airspeed_m_s: self.fw.airspeed_target(p),
                };
                let o = self.fw.navigator.update(p, &t, ni);
                self.fw.throttle = o.throttle;
                self.fw.reached = o.reached;
                self.nav_status_fw(&o);
                if self.mode == FlightMode::Rtl && self.fw.transition.state() == VtolState::Fw {
                    let [vn, ve, _] = ni.vel_ned_m_s;
                    let gs = f::sqrtf(vn * vn + ve * ve);
                    if o.wp_dist_m < transition::stopping_distance_m(p, &gs) {
                        // Q_RTL_MODE 1: at home, a VTOL landing (QRTL after the brake).
                        self.enter_mode(FlightMode::QRtl);
                    }
                }
                (o.roll_rad, o.pitch_rad)
            }
        }
    }

    /// Lateral guidance of the guided fixed-wing modes.
    fn fw_lateral(&self) -> Lateral {
        let to = [self.targets.north_m, self.targets.east_m];
        let loiter = Lateral::Loiter { center_ne_m: to, radius_m: self.cfg.loiter_rad_m };
        match self.mode {
            FlightMode::Rtl => Lateral::Leg { from_ne_m: self.fw.leg_from, to_ne_m: to },
            FlightMode::Auto if self.auto.flying_leg() => {
                Lateral::Leg { from_ne_m: self.fw.leg_from, to_ne_m: to }
            }
            _ => loiter,
        }
    }

    fn nav_status_fw(&mut self, o: &NavOutput) {
        self.nav_status.wp_dist_m = o.wp_dist_m;
        self.nav_status.target_bearing_rad = o.target_bearing_rad;
        self.nav_status.alt_error_m = o.alt_error_m;
        self.nav_status.xtrack_m = o.xtrack_m;
    }
}

/// Is this estimate good enough for guided fixed-wing flight (position and height)?
pub(super) fn has_nav(e: &NavEstimate) -> bool {
    e.health.has(Health::HORIZ_POS | Health::VERT_POS)
}
