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

use super::assist::{AssistInput, AssistMonitor, AssistTrigger};
use super::{Severity, Vehicle};
use crate::control::attitude::AttitudeTarget;
use crate::control::cruise::{CruiseAttitude, SurfaceCommands};
use crate::control::envelope::Envelope;
use crate::control::navigation::{self, Navigator};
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
/// Ground speed below which a back transition's brake has stopped the aircraft and the hover
/// modes hold where it is, m/s (assumed, as QLOITER's stop in hover.rs: what is left then
/// carries it a few centimetres).
const BRAKE_STOPPED_M_S: f32 = 0.3;
/// How far above Q_ASSIST_ALT the height trigger's assistance lifts the pilot's attitude
/// modes, m (assumed: clear of the altitude loop's overshoot, so the trigger clears).
const ASSIST_ALT_CLIMB_M: f32 = 2.0;

/// The fixed-wing stack: cruise attitude loops, navigator, transition, and the references
/// and speeds they fly to.
pub struct FwStack {
    pub cruise: CruiseAttitude,
    pub navigator: Navigator,
    pub transition: Transition,
    /// The stall speed and the lowest airspeed, for the parameters as they are now.
    pub(super) envelope: Envelope,
    /// Cruise references and throttle from the last outer step.
    roll_ref_rad: f32,
    pitch_ref_rad: f32,
    throttle: f32,
    /// DO_CHANGE_SPEED: airspeed target (FW) and hover speed limit (Q modes), m/s; 0 = the
    /// parameter (AIRSPEED_CRUISE, Q_LOIT_SPEED).
    airspeed_m_s: f32,
    hover_speed_m_s: f32,
    /// Back transition's brake: the speed target along the track, m/s, `Some` while braking
    /// (also after MC until the hover modes can hold), and the track's direction.
    brake_target_m_s: Option<f32>,
    brake_dir: [f32; 2],
    /// The back transition's climb ([`transition::back_climb_m`]) is still to be added to
    /// the height target (at the next outer step, which has the parameters).
    brake_climb_pending: bool,
    /// Distance along the track to the stopping point planned at the back transition's
    /// start ([`transition::stopping_distance_m`]), m; the brake catches up with it
    /// ([`transition::plan_decel`]).
    brake_left_m: f32,
    /// The rotors have taken the weight from the wing in this brake
    /// ([`transition::rotors_take_over`]).
    brake_on_rotors: bool,
    /// Start of the FW leg to the hold point (AUTO: the previous item, RTL: where it began).
    pub leg_from: [f32; 2],
    /// The leg's end was reached (navigator) in the last outer step.
    pub reached: bool,
    /// RTL arrived with Q_RTL_MODE 0: loitering at its destination.
    rtl_loiter: bool,
    /// ACRO's rate-loop state (cleared at each entry).
    pub acro: crate::control::cruise::AcroState,
    /// Q-assist's airspeed watch ([`super::assist`]), and whether the present forward
    /// transition is an assist.
    assist: AssistMonitor,
    assisting: bool,
    /// The cruise attitude loops' surfaces while they run at every second fast step
    /// ([`CRUISE_HALF_RATE`]): held for the step between, with the time since they ran and
    /// the steps since (at most two).
    pub(super) held_surfaces: Option<SurfaceCommands>,
    pub(super) held_dt_s: f32,
    pub(super) held_steps: u8,
    /// The board's loop will run the outer task's control half after this fast step
    /// (`Autopilot::update_fast`): a step that holds the surfaces, so that the two fit in
    /// the worst-step budget together.
    pub(super) light_step: bool,
    /// The guidance half's result, waiting for [`Vehicle::outer_blend`] (`None` once blended,
    /// or when the guidance ended the brake or found the vehicle on the ground).
    guidance: Option<FwGuidance>,
}

/// What the fixed-wing guidance ([`Vehicle::outer_fw`]) hands to the blend with the hover loops
/// ([`Vehicle::outer_blend`]), which the board runs one fast period later.
#[derive(Clone, Copy, Debug, PartialEq)]
struct FwGuidance {
    /// The wing's own attitude references, rad.
    roll_rad: f32,
    pitch_rad: f32,
    /// The hover weight at the guidance's start.
    w: f32,
    /// Speed along the braking track (the true airspeed without a position), m/s.
    along_m_s: f32,
    /// The brake's deceleration, m/s/s.
    decel_m_s2: f32,
    /// The rotors' thrust capped after the IMU failsafe: `outer_control` caps it after the
    /// guidance, and the blend, which sets it anew, keeps that cap.
    thrust_capped: bool,
}

/// On the ATmega2560 the cruise attitude loops (about 0.8 ms a step there) run at every
/// second fast step, 50 Hz: the surfaces' servos (OUT1, OUT2, OUT6) take a pulse every 20 ms,
/// so half of the 100 Hz results never reached them. The step between holds the surfaces,
/// and the loops integrate over the time since they ran. On the host every step, as before.
pub const CRUISE_HALF_RATE: bool = cfg!(target_arch = "avr");

impl FwStack {
    /// The pending blend's thrust capped as the IMU failsafe's recovery caps it (nothing
    /// pending: nothing to do).
    pub(super) fn cap_blend_thrust(&mut self) {
        if let Some(g) = &mut self.guidance {
            g.thrust_capped = true;
        }
    }

    pub fn new() -> Self {
        FwStack {
            cruise: CruiseAttitude::new(),
            navigator: Navigator::new(),
            transition: Transition::new(),
            envelope: Envelope::new(),
            roll_ref_rad: 0.0,
            pitch_ref_rad: 0.0,
            throttle: 0.0,
            airspeed_m_s: 0.0,
            hover_speed_m_s: 0.0,
            brake_target_m_s: None,
            brake_dir: [0.0; 2],
            brake_climb_pending: false,
            brake_left_m: 0.0,
            brake_on_rotors: false,
            leg_from: [0.0; 2],
            reached: false,
            rtl_loiter: false,
            acro: Default::default(),
            assist: AssistMonitor::default(),
            assisting: false,
            held_surfaces: None,
            held_dt_s: 0.0,
            held_steps: 0,
            light_step: false,
            guidance: None,
        }
    }

    pub fn braking(&self) -> bool {
        self.brake_target_m_s.is_some()
    }

    /// After a disarm: back in hover, references cleared; the DO_CHANGE_SPEED airspeed stays.
    pub fn reset_on_disarm(&mut self) {
        self.transition = Transition::new();
        self.roll_ref_rad = 0.0;
        self.pitch_ref_rad = 0.0;
        self.throttle = 0.0;
        self.hover_speed_m_s = 0.0;
        self.brake_target_m_s = None;
        self.brake_dir = [0.0; 2];
        self.brake_climb_pending = false;
        self.brake_left_m = 0.0;
        self.brake_on_rotors = false;
        self.leg_from = [0.0; 2];
        self.reached = false;
        self.rtl_loiter = false;
        self.assist.reset();
        self.assisting = false;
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
        self.fw.brake_target_m_s = None;
        self.fw.navigator.reset();
        self.fw.cruise.reset();
        let e = self.estimator.estimate();
        self.targets.yaw_rad = e.euler_rad.z;
        self.fw.leg_from = [e.pos_ned_m.x, e.pos_ned_m.y];
        self.events.push(Severity::Info, texts::TRANSITION_STARTED);
    }

    /// Q-assist: a trigger has held in FW flight, so the rotors tilt up and help (the forward
    /// transition's assisted phase, [`super::assist`]). The pilot's attitude modes hold the
    /// height they are at, after the height trigger ASSIST_ALT_CLIMB_M above Q_ASSIST_ALT
    /// (the trigger holds the rotors while below it, so they lift the aircraft out of it);
    /// the navigating modes keep their own.
    fn start_assist(&mut self, p: &Params, why: AssistTrigger) {
        self.fw.transition.start_assist();
        self.fw.assisting = true;
        let e = self.estimator.estimate();
        if matches!(self.mode, FlightMode::Stabilize | FlightMode::Fbwa) {
            self.targets.down_m = e.pos_ned_m.z;
            if let (AssistTrigger::Altitude, Some(h)) = (why, self.home.filter(|h| h.resolved)) {
                let floor = h.down_m - p.get(P::Q_ASSIST_ALT) - ASSIST_ALT_CLIMB_M;
                self.targets.down_m = self.targets.down_m.min(floor);
            }
        }
        self.targets.yaw_rad = e.euler_rad.z;
        self.hover.position.reset();
        let text = match why {
            AssistTrigger::Airspeed => texts::ASSIST_AIRSPEED_LOW,
            AssistTrigger::Angle => texts::ASSIST_ANGLE,
            AssistTrigger::Altitude => texts::ASSIST_ALT,
        };
        self.events.push(Severity::Warning, text);
    }

    /// Q-assist's watch in one outer step: starts an assistance from FW, holds the assisted
    /// phase while an angle or height trigger is active; `refs` are the mode's roll and pitch
    /// references, rad.
    fn assist_step(&mut self, p: &Params, e: &NavEstimate, refs: (f32, f32), dt: f32) {
        let st = self.fw.transition.state();
        // MANUAL and ACRO have no VTOL assistance (ArduPlane).
        let flying = self.armed && self.landed != super::LandedState::OnGround;
        let manual = matches!(self.mode, FlightMode::Manual | FlightMode::Acro);
        let watched = st == VtolState::Fw || (st == VtolState::TransitionToFw && self.fw.assisting);
        if !(watched && flying && !manual) {
            self.fw.assist.reset();
        } else {
            let i = AssistInput {
                airspeed_m_s: e.airspeed_m_s,
                roll_rad: e.euler_rad.x,
                pitch_rad: e.euler_rad.y,
                roll_ref_rad: refs.0,
                pitch_ref_rad: refs.1,
                height_m: self.home.filter(|h| h.resolved).map(|h| h.down_m - e.pos_ned_m.z),
                dt_s: dt,
                stall_eas_m_s: self.fw.envelope.update(p).stall_eas_m_s(),
            };
            if let Some(why) = self.fw.assist.update(p, &i) {
                if st == VtolState::Fw {
                    self.start_assist(p, why);
                }
            }
        }
        self.fw.transition.hold_assist(self.fw.assist.holding());
        self.fw.assisting &= self.fw.transition.state() == VtolState::TransitionToFw;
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
        self.fw.brake_target_m_s = Some(gs);
        self.fw.brake_dir = [vn / gs, ve / gs];
        self.targets.down_m = e.pos_ned_m.z;
        self.fw.brake_climb_pending = true;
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
            // No VTOL help in MANUAL and ACRO (ArduPlane QuadPlane): the rotors tilt forward.
            FlightMode::Manual | FlightMode::Acro => {
                self.fw.transition.force_fw();
                self.fw.brake_target_m_s = None;
                self.fw.acro = Default::default();
            }
            FlightMode::Stabilize | FlightMode::Fbwa => self.start_forward(),
            // The centre and height are where the mode was entered (`enter_mode` latched
            // them); the navigator's loiter circle flies out to WP_LOITER_RAD from there.
            FlightMode::Loiter
            | FlightMode::Fbwb
            | FlightMode::Cruise
            | FlightMode::Circle
            | FlightMode::Thermal => self.start_forward(),
            FlightMode::Rtl => {
                self.start_forward();
                let e = self.estimator.estimate();
                self.fw.leg_from = [e.pos_ned_m.x, e.pos_ned_m.y];
                self.fw.rtl_loiter = false;
                let home = self.home.filter(|h| h.resolved);
                // A rally point's own altitude, else ALT_HOLD_RTL (ArduPlane).
                let alt = match self.return_to {
                    Some(r) => r.alt_rel_m,
                    None => self.rtl_alt_m(self.estimator.estimate().pos_ned_m.z),
                };
                if let (Some(h), Some((n, e))) = (home, self.return_ne(self.return_to)) {
                    self.targets.north_m = n;
                    self.targets.east_m = e;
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
        let (un, ue) = track_dir(e);
        let r = self.cfg.loiter_rad_m;
        self.targets.north_m = e.pos_ned_m.x + un * ahead_m - ue * r;
        self.targets.east_m = e.pos_ned_m.y + ue * ahead_m + un * r;
    }

    /// Outer task while the fixed-wing side flies (see [`FwStack::outer_loops`]), its guidance
    /// half: the brake's progress, the mode's wing references and throttle, Q-assist; the
    /// blend with the hover loops follows in [`outer_blend`](Self::outer_blend).
    pub(super) fn outer_fw(&mut self, p: &Params, sticks: &Sticks, dt: f32) {
        self.fw.guidance = None;
        let e = *self.estimator.estimate();
        let w = self.fw.transition.hover_weight(p);
        let st = self.fw.transition.state();
        let (vn, ve) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
        let pos_ok = e.health.has(Health::HORIZ_POS);
        let env = self.fw.envelope.update(p);
        // Speed along the braking track (the true airspeed without a position estimate).
        let along =
            if pos_ok { vn * self.fw.brake_dir[0] + ve * self.fw.brake_dir[1] } else { e.tas_m_s };
        if self.fw.brake_climb_pending {
            // The speed above the stall is traded for a little height first (the wing brakes
            // only with its drag until then; transition::back_climb_m).
            self.fw.brake_climb_pending = false;
            let eas2tas = if e.airspeed_m_s > 1.0 { e.tas_m_s / e.airspeed_m_s } else { 1.0 };
            let v_stall_tas = crate::control::envelope::stall_tas_m_s(p, &eas2tas);
            self.targets.down_m -= transition::back_climb_m(&e.tas_m_s, &v_stall_tas);
            self.fw.brake_left_m = transition::stopping_distance_m(p, &along);
            self.fw.brake_on_rotors = false;
        }
        let mut decel = p.get(P::Q_TRANS_DECEL);
        if let Some(prev) = self.fw.brake_target_m_s {
            self.fw.brake_left_m -= along * dt;
            decel = transition::plan_decel(p, &along, &self.fw.brake_left_m);
            // Gliding, rotors still forward: the ramp starts when the hover loops come in.
            self.fw.brake_target_m_s = Some(if w == 0.0 {
                along.max(0.1)
            } else {
                transition::brake_speed(p, &prev, &along, &decel, &dt)
            });
            // A hover mode flying to a point of its own (AUTO's item, QRTL's home) takes
            // over at its speed limit. One holding where the vehicle is gets it stopped by
            // the brake (a hold point latched at speed would be overshot and flown back to).
            // Without a position the airspeed says nothing at low speed: the hover modes
            // take over at their speed limit.
            let has_point = matches!(self.mode, FlightMode::Auto | FlightMode::QRtl);
            let (speed, stopped) = if pos_ok && !has_point {
                (f::sqrtf(vn * vn + ve * ve), BRAKE_STOPPED_M_S)
            } else if pos_ok {
                (f::sqrtf(vn * vn + ve * ve), p.get(P::Q_LOIT_SPEED))
            } else {
                (e.tas_m_s, p.get(P::Q_LOIT_SPEED))
            };
            if st == VtolState::Mc && speed < stopped {
                self.end_brake();
                return;
            }
        }
        let flying = self.armed && self.landed != super::LandedState::OnGround;
        let manual = matches!(self.mode, FlightMode::Manual | FlightMode::Acro);
        if w == 0.0 {
            self.targets.yaw_rad = e.euler_rad.z;
        }
        let ni = NavInput {
            pos_ned_m: [e.pos_ned_m.x, e.pos_ned_m.y, e.pos_ned_m.z],
            vel_ned_m_s: [vn, ve, e.vel_ned_m_s.z],
            yaw_rad: e.euler_rad.z,
            airspeed_m_s: e.airspeed_m_s,
            dt_s: dt,
            min_airspeed_m_s: env.min_airspeed_m_s(),
        };
        let glide = self.soaring_step(p, &e, st == VtolState::Fw && flying && !manual, dt)
            && !self.fw.braking();
        let (roll, pitch) = if self.fw.braking() {
            // Wings level along the braking track, height held, throttle off.
            let t = NavTarget {
                lateral: Lateral::Direction { unit_ne: self.fw.brake_dir },
                down_m: self.targets.down_m,
                airspeed_m_s: env.min_airspeed_m_s(),
            };
            let o = self.fw.navigator.update(p, &t, &ni);
            self.fw.throttle = 0.0;
            self.fw.assist.reset();
            (o.roll_rad, o.pitch_rad)
        } else {
            #[cfg_attr(not(feature = "soaring"), allow(unused_mut))]
            let (roll, mut pitch) = self.fw_mode_refs(p, sticks, &ni);
            self.assist_step(p, &e, (roll, pitch), dt);
            #[cfg(feature = "soaring")]
            if glide {
                // Soaring: the motor stopped, the pitch flies the airspeed.
                let v = if self.mode == FlightMode::Thermal {
                    super::soaring::Soaring::thermal_airspeed_m_s(p)
                } else {
                    self.fw.airspeed_target(p)
                };
                self.fw.throttle = 0.0;
                pitch = self.glide_pitch_rad(p, &ni, v);
            }
            if self.fw.assisting {
                // The wing is near its stall and the rotors need about 1.25 s of tilt before
                // they help: no more nose-up than level flight's until then.
                (roll, pitch.min(p.get(P::PTCH_TRIM_DEG) * DEG_TO_RAD))
            } else {
                (roll, pitch)
            }
        };
        #[cfg(feature = "soaring")]
        self.set_gliding(glide);
        #[cfg(not(feature = "soaring"))]
        let _ = glide;
        if st == VtolState::TransitionToFw && w >= 1.0 {
            self.fw.navigator.reset();
        }
        self.fw.guidance = Some(FwGuidance {
            roll_rad: roll,
            pitch_rad: pitch,
            w,
            along_m_s: along,
            decel_m_s2: decel,
            thrust_capped: false,
        });
    }

    /// Whether [`outer_blend`](Self::outer_blend) has a guidance result to blend.
    pub fn blend_pending(&self) -> bool {
        self.fw.guidance.is_some()
    }

    /// A guidance result left to blend, as the fixed-wing guidance leaves one (tests of the
    /// board's scheduling of the blend).
    #[cfg(test)]
    pub(crate) fn leave_blend_pending(&mut self) {
        self.fw.guidance = Some(FwGuidance {
            roll_rad: 0.0,
            pitch_rad: 0.0,
            w: 1.0,
            along_m_s: 0.0,
            decel_m_s2: 0.0,
            thrust_capped: false,
        });
    }

    /// The outer task's last piece while the fixed-wing side flies, after
    /// [`outer_fw`](Self::outer_fw) (in its step on the host, one fast period later on the
    /// board, where the two together are longer than the room after a transition's fast
    /// step): the guidance's references blended with the hover references by the hover
    /// weight, the rotors' vertical loop, the attitude target. Nothing to do in hover.
    #[inline(never)] // its own frame in profiles and stack reports (firmware/profile.py)
    pub fn outer_blend(&mut self, p: &Params) {
        let Some(g) = self.fw.guidance.take() else { return };
        let FwGuidance { roll_rad: mut roll, pitch_rad: mut pitch, w, .. } = g;
        let (along, decel) = (g.along_m_s, g.decel_m_s2);
        let dt = self.clock.outer_dt_s;
        let e = *self.estimator.estimate();
        let (vn, ve) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
        let pos_ok = e.health.has(Health::HORIZ_POS);
        let env = self.fw.envelope.update(p);
        let v_stall = env.stall_eas_m_s();
        // The rotors' share of the weight the hover thrust's feed-forward assumes: all of it,
        // but while braking only what the wing cannot carry at its CL_max.
        let mut rotor_share = 1.0;
        // The vertical loop's floor, as a share of the weight (20 %: attitude authority).
        let mut floor = 0.2;
        if w > 0.0 {
            let (h_roll, h_pitch) = if let Some(v_ref) = self.fw.brake_target_m_s {
                // Without a position the airspeed stands in for the speed; it says nothing at
                // low speed, so the nose-up stays at its stall-speed limit there (a steeper
                // stop would leave the attitude reference an unaided deceleration to misread).
                let v_brake = if pos_ok { e.airspeed_m_s } else { e.airspeed_m_s.max(v_stall) };
                let cross = if pos_ok {
                    ve * self.fw.brake_dir[0] - vn * self.fw.brake_dir[1]
                } else {
                    0.0
                };
                let q_ratio = (e.airspeed_m_s * e.airspeed_m_s) / (v_stall * v_stall);
                rotor_share = (1.0 - q_ratio).clamp(0.0, 1.0);
                let climb = -e.vel_ned_m_s.z;
                self.fw.brake_on_rotors |= transition::rotors_take_over(&q_ratio);
                if self.fw.brake_on_rotors {
                    floor = transition::BRAKE_ROTOR_FLOOR;
                }
                let wing = transition::WingState {
                    nav_pitch_rad: pitch,
                    airspeed_m_s: e.airspeed_m_s,
                    climb_m_s: climb,
                    on_rotors: self.fw.brake_on_rotors,
                    stall_eas_m_s: v_stall,
                };
                (
                    transition::brake_roll(p, &cross),
                    transition::brake_pitch_on_wing(
                        &transition::brake_pitch(p, &along, &v_ref, &v_brake, &decel, &v_stall),
                        &wing,
                    ),
                )
            } else if self.fw.transition.waiting_for_airspeed() && !self.fw.assisting && pos_ok {
                let [c, s] = e.attitude.heading_ne();
                let along_nose = vn * c + ve * s;
                let v = e.airspeed_m_s / env.min_airspeed_m_s();
                (0.0, transition::forward_pitch(&(v * v), &along_nose, &e.tas_m_s))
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
            // cos(roll) cos(pitch) is the body z axis's vertical part: no trig for it.
            let c = (e.attitude.body_z_in_earth().z * f::cosf(tilt)).max(THRUST_COS_MIN);
            let a = (GRAVITY_M_S2 * rotor_share + a_up).max(floor * GRAVITY_M_S2);
            self.hover.thrust_n = p.get(P::AF_MASS) * a / c;
        } else {
            self.hover.thrust_n = 0.0;
            self.hover.position.reset();
        }
        if g.thrust_capped {
            self.hover.thrust_n =
                self.hover.thrust_n.min(super::tasks::imu_recovery_thrust_cap_n(p));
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
        self.fw.brake_target_m_s = None;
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
            FlightMode::Fbwb | FlightMode::Cruise => self.fbwb_refs(p, s, ni),
            FlightMode::Circle => self.circle_refs(p, ni),
            FlightMode::Stabilize => {
                // Wings level at the trim pitch; the sticks are mixed onto the surfaces in
                // the fast step (blend.rs), the throttle is the pilot's.
                self.fw.throttle = s.throttle;
                (0.0, p.get(P::PTCH_TRIM_DEG) * DEG_TO_RAD)
            }
            FlightMode::Manual | FlightMode::Acro | FlightMode::Fbwa => {
                // The pilot's attitude within the limits and the pilot's throttle (FBWA; the
                // references MANUAL and ACRO report, their surfaces are the sticks' own).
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
                    // Only while not flying away from home: downwind and away (the turn back
                    // at the start of an RTL in a strong wind) the ground speed is high and
                    // the stopping distance it gives says nothing about the brake ahead.
                    // Circling home, the velocity is across the line to it and counts.
                    let [vn, ve, _] = ni.vel_ned_m_s;
                    let gs = f::sqrtf(vn * vn + ve * ve);
                    let (dn, de) = (
                        self.targets.north_m - ni.pos_ned_m[0],
                        self.targets.east_m - ni.pos_ned_m[1],
                    );
                    let leaving = vn * dn + ve * de < 0.0;
                    if !leaving && o.wp_dist_m < transition::stopping_distance_m(p, &gs) {
                        if self.cfg.rtl_lands {
                            // Q_RTL_MODE 1: there, a VTOL landing (QRTL after the brake).
                            self.enter_mode(FlightMode::QRtl);
                        } else {
                            // Q_RTL_MODE 0: loiter there on the wing.
                            self.fw.rtl_loiter = true;
                        }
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
            FlightMode::Rtl if self.fw.rtl_loiter => loiter,
            FlightMode::Rtl => Lateral::Leg { from_ne_m: self.fw.leg_from, to_ne_m: to },
            FlightMode::Auto if self.auto.flying_leg() => {
                Lateral::Leg { from_ne_m: self.fw.leg_from, to_ne_m: to }
            }
            _ => loiter,
        }
    }

    /// FBWB and CRUISE: the pilot's roll (as FBWA; CRUISE with the roll stick centred: the
    /// ground course locked at its release), the navigator's pitch and throttle to the height
    /// the pitch stick moves at its climb rate ([`navigation::stick_climb_down_m`]; latched
    /// where the aircraft is when the stick comes back to centre) and the throttle stick's
    /// airspeed.
    fn fbwb_refs(&mut self, p: &Params, s: &Sticks, ni: &NavInput) -> (f32, f32) {
        let down_now = ni.pos_ned_m[2];
        if s.pitch != 0.0 {
            self.targets.down_m = navigation::stick_climb_down_m(p, down_now, s.pitch);
            self.targets.stick_v = true;
        } else if self.targets.stick_v {
            self.targets.down_m = down_now;
            self.targets.stick_v = false;
        }
        let [vn, ve, _] = ni.vel_ned_m_s;
        let course_now = f::atan2f(ve, vn);
        // CRUISE: the ground course at the roll stick's release is held while it stays
        // centred; FBWB (and CRUISE with the stick out) flies the pilot's roll.
        let lock = if self.mode == FlightMode::Cruise && s.roll == 0.0 {
            Some(*self.targets.course_rad.get_or_insert(course_now))
        } else {
            self.targets.course_rad = None;
            None
        };
        let t = NavTarget {
            // Without a lock, the course flown now: the navigator's roll is not used.
            lateral: Lateral::Bearing { rad: lock.unwrap_or(course_now) },
            down_m: self.targets.down_m,
            airspeed_m_s: navigation::stick_airspeed_m_s(p, s.throttle),
        };
        let o = self.fw.navigator.update(p, &t, ni);
        self.fw.throttle = o.throttle;
        self.nav_status.alt_error_m = o.alt_error_m;
        self.nav_status.target_bearing = o.target_bearing;
        let roll = match lock {
            Some(_) => o.roll_rad,
            None => s.roll * p.get(P::ROLL_LIMIT_DEG) * DEG_TO_RAD,
        };
        (roll, o.pitch_rad)
    }

    /// CIRCLE: bank right at [`navigation::circle_roll_rad`], the navigator's pitch and
    /// throttle to the height latched at the entry, at AIRSPEED_CRUISE; no position used.
    fn circle_refs(&mut self, p: &Params, ni: &NavInput) -> (f32, f32) {
        let t = NavTarget {
            // Only the navigator's pitch and throttle are used.
            lateral: Lateral::Bearing { rad: ni.yaw_rad },
            down_m: self.targets.down_m,
            airspeed_m_s: self.fw.airspeed_target(p),
        };
        let o = self.fw.navigator.update(p, &t, ni);
        self.fw.throttle = o.throttle;
        self.nav_status.alt_error_m = o.alt_error_m;
        (navigation::circle_roll_rad(p), o.pitch_rad)
    }

    fn nav_status_fw(&mut self, o: &NavOutput) {
        self.nav_status.wp_dist_m = o.wp_dist_m;
        self.nav_status.target_bearing = o.target_bearing;
        self.nav_status.alt_error_m = o.alt_error_m;
        self.nav_status.xtrack_m = o.xtrack_m;
    }
}

/// Unit vector (north, east) of the ground track, or of the heading below 1 m/s (standing,
/// hovering: the track is noise there).
pub(super) fn track_dir(e: &NavEstimate) -> (f32, f32) {
    let (vn, ve) = (e.vel_ned_m_s.x, e.vel_ned_m_s.y);
    let gs = f::sqrtf(vn * vn + ve * ve);
    if gs > 1.0 {
        (vn / gs, ve / gs)
    } else {
        let [c, s] = e.attitude.heading_ne();
        (c, s)
    }
}

/// Is this estimate good enough for guided fixed-wing flight (position and height)?
pub(super) fn has_nav(e: &NavEstimate) -> bool {
    e.health.has(Health::HORIZ_POS | Health::VERT_POS)
}

/// Without the `soaring` feature (the board): never a glide.
#[cfg(not(feature = "soaring"))]
impl Vehicle {
    fn soaring_step(&mut self, _p: &Params, _e: &NavEstimate, _fw: bool, _dt: f32) -> bool {
        false
    }
}
