//! Fixed-wing flight of the vehicle: the transitions (control::transition) inside the fast and
//! outer tasks, and the fixed-wing modes' guidance (MANUAL, STABILIZE, RTL, GUIDED and AUTO in
//! FW). The integration is the one of the test-only `FwStack` (tests/src/scenarios_cruise.rs)
//! that the cruise and transition scenarios tuned:
//! - fast: hover cascade with its rate target scaled by the hover weight `w`, cruise attitude
//!   PIDs on the surfaces, [`blend`] of the two by `w` and the front tilt;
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
use crate::control::attitude::{AttitudeController, AttitudeTarget};
use crate::control::cruise::{CruiseState, CruiseTarget};
use crate::control::mixer;
use crate::control::navigation::{Lateral, NavInput, NavOutput, NavTarget};
use crate::control::position::{HorizontalTarget, PositionInput, VerticalTarget};
use crate::control::transition::{self, blend, BlendInput, FixedWingCommands, TransitionEvent};
use crate::estimation::{Health, NavEstimate};
use crate::math::{f, Quat, Vec3, DEG_TO_RAD, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};
use crate::types::actuators::{ActuatorCommands, AILERON, ELEVATOR, RUDDER};
use crate::types::modes::FlightMode;
use crate::types::time::Micros;
use crate::vehicle::rc::Sticks;
use crate::vehicle::VtolState;

/// Lowest cos(roll) cos(pitch) cos(tilt) the hover thrust is divided by (FwStack's 0.5: at
/// larger angles the rotors cannot hold the height anyway).
const THRUST_COS_MIN: f32 = 0.5;

/// The fixed-wing side's state (about 60 bytes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FwState {
    /// Cruise references and throttle from the last outer step.
    roll_ref_rad: f32,
    pitch_ref_rad: f32,
    throttle: f32,
    /// DO_CHANGE_SPEED: airspeed target (FW) and hover speed limit (Q modes), m/s; 0 = the
    /// parameter (AIRSPEED_CRUISE, Q_LOIT_SPEED).
    pub(super) airspeed_m_s: f32,
    pub(super) hover_speed_m_s: f32,
    /// Back transition's brake: track direction and speed when the hover loops came in;
    /// `brake_from_m_s > 0` while braking (also after MC until the hover modes can hold).
    brake_from_m_s: f32,
    brake_dir: [f32; 2],
    brake_s: f32,
    /// Start of the FW leg to the hold point (AUTO: the previous item, RTL: where it began).
    pub(super) leg_from: [f32; 2],
    /// The leg's end was reached (navigator) in the last outer step.
    pub(super) reached: bool,
}

impl FwState {
    pub fn braking(&self) -> bool {
        self.brake_from_m_s > 0.0
    }

    /// After a disarm: all cleared but the DO_CHANGE_SPEED airspeed.
    pub(super) fn reset(&mut self) {
        *self = FwState { airspeed_m_s: self.airspeed_m_s, ..Default::default() };
    }
}

impl Vehicle {
    /// MAV_VTOL_STATE now (EXTENDED_SYS_STATE).
    pub fn vtol_state(&self) -> VtolState {
        self.trans.state()
    }

    /// True while the fixed-wing side flies: in FW or a transition, or braking after one.
    pub(super) fn fw_flight(&self) -> bool {
        self.trans.state() != VtolState::Mc || self.fw.braking()
    }

    /// Airspeed target now, m/s.
    fn airspeed_target(&self, p: &Params) -> f32 {
        if self.fw.airspeed_m_s > 0.0 {
            self.fw.airspeed_m_s
        } else {
            p.get(P::AIRSPEED_CRUISE)
        }
    }

    /// Hover speed limit for PositionInput (0 = Q_LOIT_SPEED).
    pub(super) fn hover_speed_limit(&self) -> f32 {
        self.fw.hover_speed_m_s
    }

    /// Start the forward transition (from hover or a back transition).
    pub(super) fn start_forward(&mut self) {
        if self.trans.fw_or_to_fw() {
            return;
        }
        self.trans.start_forward();
        self.fw.brake_from_m_s = 0.0;
        self.navr.reset();
        self.cruise.reset();
        let e = self.est.estimate();
        self.yaw_target_rad = e.euler_rad.z;
        self.fw.leg_from = [e.pos_ned_m.x, e.pos_ned_m.y];
        self.events.push(Severity::Info, "Transition started");
    }

    /// Start the back transition here: brake along the present track, hold this height.
    pub(super) fn start_back(&mut self) {
        if !self.trans.fw_or_to_fw() {
            return;
        }
        self.trans.start_back();
        let e = self.est.estimate();
        let (vn, ve) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
        let gs = f::sqrtf(vn * vn + ve * ve).max(0.1);
        self.fw.brake_from_m_s = gs;
        self.fw.brake_dir = [vn / gs, ve / gs];
        self.fw.brake_s = 0.0;
        self.hold_down_m = e.pos_ned_m.z;
        self.yaw_target_rad = e.euler_rad.z;
        self.events.push(Severity::Info, "Back transition started");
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
                self.trans.force_fw();
                self.fw.brake_from_m_s = 0.0;
            }
            FlightMode::Stabilize | FlightMode::Fbwa => self.start_forward(),
            FlightMode::Rtl => {
                self.start_forward();
                let e = self.est.estimate();
                self.fw.leg_from = [e.pos_ned_m.x, e.pos_ned_m.y];
                let home = self.home.filter(|h| h.resolved);
                let alt = self.rtl_alt_m(self.est.estimate().pos_ned_m.z);
                if let Some(h) = home {
                    self.hold_north_m = h.north_m;
                    self.hold_east_m = h.east_m;
                    self.hold_down_m = h.down_m - alt;
                }
            }
            FlightMode::Guided if self.trans.fw_or_to_fw() => self.loiter_ahead(0.0),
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
        let e = self.est.estimate();
        let (vn, ve) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
        let gs = f::sqrtf(vn * vn + ve * ve);
        let (un, ue) = if gs > 1.0 {
            (vn / gs, ve / gs)
        } else {
            let (s, c) = f::sincosf(e.euler_rad.z);
            (c, s)
        };
        let r = self.cfg.loiter_rad_m;
        self.hold_north_m = e.pos_ned_m.x + un * ahead_m - ue * r;
        self.hold_east_m = e.pos_ned_m.y + ue * ahead_m + un * r;
    }

    /// Fast task in a VTOL state other than plain hover: hover and cruise loops blended.
    pub(super) fn fast_fw(&mut self, now: Micros, p: &Params, dt: f32) {
        let e = *self.est.estimate();
        let ev = self.trans.update(p, &e.airspeed_m_s, &dt);
        if let Some(ev) = ev {
            self.events.push(Severity::Info, ev.text());
            match ev {
                TransitionEvent::Done => {
                    let thr = self.fw.throttle - p.get(P::TRIM_THROTTLE);
                    self.navr.set_throttle_integrator(p, &thr);
                }
                // Q_TRANS_FAIL_ACT 0 (ArduPlane): land where it is.
                TransitionEvent::Failed => self.enter_mode(FlightMode::QLand),
                _ => {}
            }
        }
        let w = self.trans.hover_weight(p);
        let mut hover = ActuatorCommands::SAFE;
        if w > 0.0 {
            let rt = AttitudeController::rate_target_for(p, e.attitude, &self.att_target) * w;
            let torque = self.att_ctl.update_rates(p, rt, e.rate_rad_s, dt, &self.limits);
            let (forces, limits) = mixer::mix(&self.geom, self.thrust_n, torque);
            self.limits = limits;
            mixer::to_commands(&self.geom, &forces, &mut hover);
        } else {
            self.att_ctl.reset();
        }
        let cruise = self.trans.cruise_active();
        let mut fw = FixedWingCommands {
            throttle: self.fw.throttle.min(self.trans.throttle_limit(p)),
            ..Default::default()
        };
        if cruise && self.mode == FlightMode::Manual {
            // MANUAL: sticks straight to the surfaces (thesis §4.2.1).
            let s = self.rc.sticks(now, p);
            fw.surfaces.aileron = s.roll;
            fw.surfaces.elevator = s.pitch;
            fw.surfaces.rudder = s.yaw;
            self.cruise.reset();
        } else if cruise {
            if w >= 1.0 {
                // The hover loops hold the attitude; no cruise integrator fights them.
                self.cruise.reset();
            }
            let eul = e.euler_rad;
            let cs = CruiseState {
                roll_rad: eul.x,
                pitch_rad: eul.y,
                rate_rad_s: [e.rate_rad_s.x, e.rate_rad_s.y, e.rate_rad_s.z],
                airspeed_m_s: e.airspeed_m_s,
                dt_s: dt,
            };
            let ct = CruiseTarget {
                roll_rad: self.fw.roll_ref_rad,
                pitch_rad: self.fw.pitch_ref_rad,
                rudder_ff: 0.0,
            };
            fw.surfaces = self.cruise.update(p, &cs, &ct);
        }
        let b = BlendInput { w, tilt: self.trans.tilt_command(), cruise };
        self.outputs = blend(&hover, &fw, &b);
        if !cruise {
            for ch in [AILERON, ELEVATOR, RUDDER] {
                self.outputs.0[ch] = 0.0;
            }
        }
    }

    /// Outer task while the fixed-wing side flies (see [`Vehicle::fw_flight`]).
    pub(super) fn outer_fw(&mut self, p: &Params, sticks: &Sticks, dt: f32) {
        let e = *self.est.estimate();
        let w = self.trans.hover_weight(p);
        let st = self.trans.state();
        let (vn, ve) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
        let pos_ok = e.health.has(Health::HORIZ_POS);
        let vmin = p.get(P::AIRSPEED_MIN);
        // Speed along the braking track (the airspeed without a position estimate).
        let along = if pos_ok {
            vn * self.fw.brake_dir[0] + ve * self.fw.brake_dir[1]
        } else {
            e.airspeed_m_s
        };
        if self.fw.braking() {
            self.fw.brake_s += dt;
            if w == 0.0 {
                // Gliding, rotors still forward: the ramp starts when the hover loops come in.
                self.fw.brake_from_m_s = along.max(0.1);
                self.fw.brake_s = 0.0;
            }
            let speed = if pos_ok { f::sqrtf(vn * vn + ve * ve) } else { e.airspeed_m_s };
            if st == VtolState::Mc && speed < p.get(P::Q_LOIT_SPEED) {
                self.end_brake();
                return;
            }
        }
        if w == 0.0 {
            self.yaw_target_rad = e.euler_rad.z;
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
                down_m: self.hold_down_m,
                airspeed_m_s: p.get(P::AIRSPEED_MIN),
            };
            let o = self.navr.update(p, &t, &ni);
            self.fw.throttle = 0.0;
            (o.roll_rad, o.pitch_rad)
        } else {
            self.fw_mode_refs(p, sticks, &ni)
        };
        if st == VtolState::TransitionToFw && w >= 1.0 {
            self.navr.reset();
        }
        if w > 0.0 {
            let (h_roll, h_pitch) = if self.fw.braking() {
                let v_ref = transition::brake_speed(p, &self.fw.brake_from_m_s, &self.fw.brake_s);
                // Without a position the airspeed stands in for the speed; it says nothing at
                // low speed, so the nose-up stays at its AIRSPEED_MIN limit there (a steeper
                // stop would leave the attitude reference an unaided deceleration to misread).
                let v_brake = if pos_ok { e.airspeed_m_s } else { e.airspeed_m_s.max(vmin) };
                (0.0, transition::brake_pitch(p, &along, &v_ref, &v_brake))
            } else {
                (0.0, 0.0)
            };
            roll = w * h_roll + (1.0 - w) * roll;
            pitch = w * h_pitch + (1.0 - w) * pitch;
            let input = PositionInput {
                h: HorizontalTarget::Velocity { north_m_s: 0.0, east_m_s: 0.0 },
                v: VerticalTarget::Altitude {
                    down_m: self.hold_down_m,
                    max_up_m_s: p.get(P::Q_PILOT_SPD_UP),
                    max_down_m_s: p.get(P::Q_PILOT_SPD_DN),
                },
                pos: e.pos_ned_m,
                vel: e.vel_ned_m_s,
                yaw_rad: e.euler_rad.z,
                dt_s: dt,
                speed_max_m_s: 0.0,
            };
            let (a_up, _) = self.pos_ctl.vertical(p, &input, &self.limits);
            let tilt = self.trans.tilt_deg() * DEG_TO_RAD;
            let c = (f::cosf(e.euler_rad.x) * f::cosf(e.euler_rad.y) * f::cosf(tilt))
                .max(THRUST_COS_MIN);
            self.thrust_n = p.get(P::AF_MASS) * (GRAVITY_M_S2 + a_up) / c;
        } else {
            self.thrust_n = 0.0;
            self.pos_ctl.reset();
        }
        self.fw.roll_ref_rad = roll;
        self.fw.pitch_ref_rad = pitch;
        self.nav.nav_roll_rad = roll;
        self.nav.nav_pitch_rad = pitch;
        self.descending = false;
        self.att_target = AttitudeTarget {
            attitude: Quat::from_euler(roll, pitch, self.yaw_target_rad),
            rate_ff_rad_s: Vec3::ZERO,
        };
    }

    /// Braking over: the hover modes take over from where the vehicle is (AUTO keeps its
    /// item's point; QRTL flies to home by itself).
    fn end_brake(&mut self) {
        self.fw.brake_from_m_s = 0.0;
        let e = self.est.estimate();
        if self.mode == FlightMode::Auto {
            self.hold_down_m = self.auto.target_down_m();
        } else {
            self.hold_north_m = e.pos_ned_m.x;
            self.hold_east_m = e.pos_ned_m.y;
            self.hold_down_m = e.pos_ned_m.z;
        }
        self.pos_ctl.reset();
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
                    down_m: self.hold_down_m,
                    airspeed_m_s: self.airspeed_target(p),
                };
                let o = self.navr.update(p, &t, ni);
                self.fw.throttle = o.throttle;
                self.fw.reached = o.reached;
                self.nav_status_fw(&o);
                if self.mode == FlightMode::Rtl && self.trans.state() == VtolState::Fw {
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
        let to = [self.hold_north_m, self.hold_east_m];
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
        self.nav.wp_dist_m = o.wp_dist_m;
        self.nav.target_bearing_rad = o.target_bearing_rad;
        self.nav.alt_error_m = o.alt_error_m;
        self.nav.xtrack_m = o.xtrack_m;
    }
}

/// Is this estimate good enough for guided fixed-wing flight (position and height)?
pub(super) fn has_nav(e: &NavEstimate) -> bool {
    e.health.has(Health::HORIZ_POS | Health::VERT_POS)
}
