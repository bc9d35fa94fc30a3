//! Hover <-> cruise transitions (thesis §5.2, figs. 5.2/5.3) in ArduPlane's tilt-rotor shape
//! (docs/platform.md): the transition is a state, not a mode, reported as
//! EXTENDED_SYS_STATE.vtol_state (MC, TRANSITION_TO_FW, FW, TRANSITION_TO_MC).
//!
//! Forward: the front rotors tilt to `Q_TILT_MAX` (the thesis's 20 deg) with the hover and the
//! cruise controllers both active until the equivalent airspeed reaches `AIRSPEED_MIN`, never
//! below 1.2 x stall ([`crate::control::envelope`]; "Transition airspeed reached": lift goes
//! with dynamic pressure, so the hand-off is an equivalent airspeed); then they tilt fully forward at `Q_TILT_RATE_DN`, the hover controller
//! fades out by the thesis's weighting, and after `Q_TRANSITION_MS` the transition is done
//! ("Transition done"). No airspeed within `Q_TRANS_FAIL` s: failed, back to hover.
//! Back: the cruise throttle is cut, the rotors tilt up at `Q_TILT_RATE_UP`, the hover
//! controller fades in by the same weighting (with a velocity target that brakes at
//! `Q_TRANS_DECEL` from the speed it has, see [`brake_speed`]), done `Q_BACKTRANS_MS` after the rotors are up.
//!
//! Hover weighting (thesis §5.2): `w = 1` below `Q_TRANS_W0_DEG` (20 deg) of front tilt,
//! falling linearly to 0 at `Q_TRANS_W1_DEG` (40 deg); it scales the hover controller's
//! rate targets and, in [`blend`], its share of the front motors, the rear motor and tilt.

use crate::control::cruise::SurfaceCommands;
use crate::flash::FlashStr;
use crate::flash_str;
use crate::params::{ParamId as P, Params};
use crate::types::actuators::{
    ActuatorCommands, AILERON, ELEVATOR, FRONT_LEFT_MOTOR, FRONT_RIGHT_MOTOR, FRONT_TILT,
    REAR_MOTOR, REAR_TILT, RUDDER,
};
use crate::types::VtolState;

/// Full front tilt, deg (docs/airframe.md: 0..90 deg, 0 = rotors up).
const FRONT_TILT_RANGE_DEG: f32 = 90.0;
/// The same in radians: the front tilt command times this is the angle from vertical.
pub const FRONT_TILT_RANGE_RAD: f32 = core::f32::consts::FRAC_PI_2;

/// What happened in a step (the vehicle turns these into STATUSTEXT).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransitionEvent {
    AirspeedReached,
    Done,
    /// No airspeed within Q_TRANS_FAIL: back in hover.
    Failed,
    BackDone,
}

impl TransitionEvent {
    /// ArduPlane's texts where it has one (in flash).
    pub fn text(self) -> FlashStr {
        match self {
            TransitionEvent::AirspeedReached => flash_str!("Transition airspeed reached"),
            TransitionEvent::Done => flash_str!("Transition done"),
            TransitionEvent::Failed => flash_str!("Transition failed"),
            TransitionEvent::BackDone => flash_str!("Back transition done"),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    state: VtolState,
    /// Front tilt command, deg (slewed).
    tilt_deg: f32,
    /// Time in the current state, s.
    elapsed_s: f32,
    /// Time since the airspeed was reached (forward) or the rotors were up (back), s.
    timer_s: Option<f32>,
    /// Q-assist's hold ([`Transition::hold_assist`]); cleared by every change of state.
    hold: bool,
}

impl Default for Transition {
    fn default() -> Self {
        Self::new()
    }
}

/// Thesis §5.2 weighting of the hover controller by the front tilt.
pub fn hover_weight(p: &Params, tilt_deg: &f32) -> f32 {
    let (w0, w1) = (p.get(P::Q_TRANS_W0_DEG), p.get(P::Q_TRANS_W1_DEG));
    (1.0 - (*tilt_deg - w0) / (w1 - w0).max(1.0)).clamp(0.0, 1.0)
}

/// Time constant of the brake's last metres per second, s (assumed: about the hover attitude
/// loop's settling time). Below `Q_TRANS_DECEL x STOP_TAU_S` the wanted deceleration fades
/// with the speed target, so the nose comes level as the aircraft stops instead of
/// overshooting into a drift backwards.
const STOP_TAU_S: f32 = 1.0;

/// Most deceleration the brake asks for when it is behind its plan, as a multiple of
/// `Q_TRANS_DECEL` (assumed: 1.8 x 2 m/s2 is atan(3.6 / g) = 20 deg of nose-up, which leaves
/// the 25 deg transition envelope of docs/scenarios.md 5 deg for the attitude loop's swing and
/// the estimate's lag while it decelerates).
const CATCH_UP_MAX: f32 = 1.6;

/// The brake's deceleration while it follows its plan, m/s2: `Q_TRANS_DECEL`, or, when the
/// aircraft at `speed_m_s` is `left_m` short of the stopping point planned at the start
/// ([`stopping_distance_m`]), the constant deceleration that still stops it there,
/// `v^2 / 2d`, within [`CATCH_UP_MAX`] x `Q_TRANS_DECEL`. ArduPlane's QuadPlane likewise
/// brakes to its stopping point with the deceleration the distance left needs. Above the
/// stall speed the wing's drag alone brakes (about 0.9 m/s2 here) and the wing's angle of
/// attack limits the brake until it carries less than half the weight, so the aircraft falls
/// behind the plan; this is where it catches up.
pub fn plan_decel(p: &Params, speed_m_s: &f32, left_m: &f32) -> f32 {
    let d = p.get(P::Q_TRANS_DECEL);
    (*speed_m_s * *speed_m_s / (2.0 * left_m.max(1.0))).clamp(d, CATCH_UP_MAX * d)
}

/// The brake's wanted deceleration at speed target `target_m_s`, m/s2: `decel_m_s2` (from
/// [`plan_decel`]), scaled down in proportion to the target over its last
/// `Q_TRANS_DECEL x STOP_TAU_S` metres per second.
fn brake_decel(p: &Params, target_m_s: f32, decel_m_s2: f32) -> f32 {
    let end = p.get(P::Q_TRANS_DECEL) * STOP_TAU_S;
    decel_m_s2 * (target_m_s.max(0.0) / end).min(1.0)
}

/// Back transition's brake: the next horizontal speed target, m/s. It falls at the brake's
/// deceleration `decel_m_s2` ([`plan_decel`]) from `prev_m_s`, but never more than
/// `Q_TRANS_DECEL / (2 Q_P_VELXY_P)` below the speed along the track now. Above the stall
/// speed the wing carries the weight and only its drag brakes (about 1 m/s2 here): a ramp
/// tied to time alone runs ahead of the aircraft, and the speed error it leaves would ask for
/// a steep nose-up the moment the wing unloads (ArduPlane's back transition likewise slows
/// from the speed it has).
pub fn brake_speed(
    p: &Params,
    prev_m_s: &f32,
    along_m_s: &f32,
    decel_m_s2: &f32,
    dt_s: &f32,
) -> f32 {
    let lag = p.get(P::Q_TRANS_DECEL) / (2.0 * p.get(P::Q_P_VELXY_P).max(0.1));
    (*prev_m_s - brake_decel(p, *prev_m_s, *decel_m_s2) * *dt_s).max(*along_m_s - lag).max(0.0)
}

/// Ground distance a back transition from `speed_m_s` needs until the hover loops hold
/// (m): the glide while the rotors tilt from fully forward to `Q_TRANS_W1_DEG` (no hover
/// braking yet), then the `Q_TRANS_DECEL` ramp. AUTO's VTOL landings and RTL start their back
/// transition this far out (ArduPlane's stopping-distance approach).
pub fn stopping_distance_m(p: &Params, speed_m_s: &f32) -> f32 {
    let v = speed_m_s.max(0.0);
    let glide_s =
        (FRONT_TILT_RANGE_DEG - p.get(P::Q_TRANS_W1_DEG)).max(0.0) / p.get(P::Q_TILT_RATE_UP);
    v * glide_s + v * v / (2.0 * p.get(P::Q_TRANS_DECEL))
}

/// Back transition's brake as a hover pitch reference (rad, nose up positive): the wanted
/// deceleration of the speed target's ramp ([`brake_speed`]) plus
/// `Q_P_VELXY_P` times the speed error along the track, as `atan(a / g)`. Nose-up is limited
/// to `Q_BCK_PIT_LIM` at the stall speed ([`crate::control::envelope::stall_eas_m_s`]), scaled
/// by `(V_stall / V)^2`, V the equivalent airspeed (the extra wing lift
/// of a given nose-up goes as V^2: more at speed balloons, as ArduPlane's Q_BCK_PIT_LIM
/// guards against), never beyond Q_ANGLE_MAX.
pub fn brake_pitch(
    p: &Params,
    along_m_s: &f32,
    target_m_s: &f32,
    airspeed_m_s: &f32,
    decel_m_s2: &f32,
    stall_eas_m_s: &f32,
) -> f32 {
    let d = p.get(P::Q_TRANS_DECEL);
    let a = (brake_decel(p, *target_m_s, *decel_m_s2)
        + p.get(P::Q_P_VELXY_P) * (*along_m_s - *target_m_s))
        .min((1.5 * d).max(CATCH_UP_MAX * d));
    let v = airspeed_m_s.max(1.0);
    let scale = (*stall_eas_m_s * *stall_eas_m_s) / (v * v);
    let max = p.get(P::Q_ANGLE_MAX).min(p.get(P::Q_BCK_PIT_LIM) * scale) * crate::math::DEG_TO_RAD;
    crate::math::f::atan2f(a, crate::math::GRAVITY_M_S2).clamp(-max, max)
}

/// Highest angle of attack the back transition's brake flies while the wing carries more
/// than half the weight, rad (assumed: below the CL peak of a glider airfoil, about 10-11 deg;
/// the plant's is at 10.7 deg, plant/airframes/pacflyer.toml).
const BRAKE_ALPHA_MAX_RAD: f32 = 9.0 * crate::math::DEG_TO_RAD;

/// The dynamic pressure, as a share of the stall speed's, down to which the brake holds
/// [`BRAKE_ALPHA_MAX_RAD`]: below it the wing carries less than half the weight even at its
/// CL_max, so the rotors take the weight ([`rotors_take_over`]). (0.4 kept the angle no
/// better, seeds 1-10, and cost 0.2 s.)
const BRAKE_ALPHA_HOLD_Q: f32 = 0.5;

/// Least share of the weight the hover thrust carries once the rotors have taken it from the
/// wing ([`rotors_take_over`]): what the wing can no longer carry at that speed. Without it
/// the vertical loop hands the weight back to the wing while the nose comes up through the
/// wing's CL peak (the wing's extra lift there climbs), and the wing stalls while it carries
/// more than half (14-16 deg of angle of attack on seeds 7 and 10). A higher floor climbs:
/// 0.6 took the height 3.6-4.0 m up, seeds 1-10.
pub const BRAKE_ROTOR_FLOOR: f32 = 0.5;

/// Most height the back transition trades the speed above the stall for, m (assumed: a third
/// of the 3 m band docs/scenarios.md gives the transitions, the rest for the loops' swing).
const BACK_CLIMB_MAX_M: f32 = 2.0;

/// What the wing does now, for [`brake_pitch_on_wing`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WingState {
    /// The fixed-wing navigator's pitch for the height (the wing's lift), rad.
    pub nav_pitch_rad: f32,
    /// Equivalent airspeed, m/s.
    pub airspeed_m_s: f32,
    /// Climb rate, m/s.
    pub climb_m_s: f32,
    /// The rotors have taken the weight from the wing in this brake ([`rotors_take_over`]).
    pub on_rotors: bool,
    /// Level-flight stall speed, equivalent airspeed ([`crate::control::envelope`]), m/s.
    pub stall_eas_m_s: f32,
}

/// True when the rotors take the weight from the wing: the dynamic pressure, as a share
/// `q_ratio` of the stall speed's, is below [`BRAKE_ALPHA_HOLD_Q`], so the wing carries less
/// than half the weight even at its CL_max. The caller latches it for the rest of the brake
/// and keeps the hover thrust at [`BRAKE_ROTOR_FLOOR`] or more from then on.
pub fn rotors_take_over(q_ratio: &f32) -> bool {
    *q_ratio <= BRAKE_ALPHA_HOLD_Q
}

/// The brake's pitch `brake_rad` ([`brake_pitch`]) with the wing in mind. Above the stall speed
/// the wing can carry the weight, and then the rotors cannot brake without climbing: the
/// navigator's pitch holds the height there and the brake only lowers it. Until the rotors
/// have taken the weight ([`rotors_take_over`]) the nose stays within
/// [`BRAKE_ALPHA_MAX_RAD`] of the flight path, so the wing does not stall while it still
/// decides the height; after that the rotors carry most of it and the brake's own limits hold.
pub fn brake_pitch_on_wing(brake_rad: &f32, wing: &WingState) -> f32 {
    let v_stall = wing.stall_eas_m_s;
    let v = wing.airspeed_m_s;
    let mut pitch = *brake_rad;
    if v > v_stall {
        pitch = pitch.min(wing.nav_pitch_rad);
    }
    if !wing.on_rotors {
        let gamma = crate::math::f::asinf((wing.climb_m_s / v.max(1.0)).clamp(-0.5, 0.5));
        pitch = pitch.min(gamma + BRAKE_ALPHA_MAX_RAD);
    }
    pitch
}

/// Height a back transition from true airspeed `tas_m_s` climbs first, m: the kinetic energy
/// above the stall speed `stall_tas_m_s` as height, `(V^2 - V_s^2) / 2g`, within
/// [`BACK_CLIMB_MAX_M`]. Above the stall speed only the wing's drag brakes (about 0.9 m/s2 on
/// this airframe); a climb slows the aircraft by g per metre and second of climb rate on top.
pub fn back_climb_m(tas_m_s: &f32, stall_tas_m_s: &f32) -> f32 {
    let e =
        (*tas_m_s * *tas_m_s - *stall_tas_m_s * *stall_tas_m_s) / (2.0 * crate::math::GRAVITY_M_S2);
    e.clamp(0.0, BACK_CLIMB_MAX_M)
}

/// Back transition's brake across the track as a hover roll reference (rad, right wing down
/// positive): `Q_P_VELXY_P` times the drift to the right `cross_m_s`, as `atan(a / g)`,
/// within `Q_ANGLE_MAX`. Wings level while the speed is high (the hover weight blends it
/// in); it holds the track in a cross-wind while the rotors stop the aircraft.
pub fn brake_roll(p: &Params, cross_m_s: &f32) -> f32 {
    let a = -p.get(P::Q_P_VELXY_P) * *cross_m_s;
    let max = p.get(P::Q_ANGLE_MAX) * crate::math::DEG_TO_RAD;
    crate::math::f::atan2f(a, crate::math::GRAVITY_M_S2).clamp(-max, max)
}

/// Nose-down of the forward transition's assisted phase per m/s of tail wind beyond
/// `TAIL_DEADBAND_M_S`, rad, and its limit (assumed; tuned on vtol-mission in 4-8 m/s of tail
/// wind, see [`forward_tail_wind_pitch`]). The dead band keeps still air as it was: while
/// the aircraft accelerates the filtered true airspeed lags the ground speed by a metre per
/// second or so.
const TAIL_PITCH_RAD_PER_M_S: f32 = 1.0 * crate::math::DEG_TO_RAD;
const TAIL_PITCH_MAX_RAD: f32 = 6.0 * crate::math::DEG_TO_RAD;
const TAIL_DEADBAND_M_S: f32 = 2.0;

/// Forward transition in a tail wind: the hover pitch reference (rad, nose up positive) while
/// the rotors wait at `Q_TILT_MAX` for the airspeed. With the tilt fixed, the forward push is
/// the rotors' thrust times sin(tilt), and that thrust falls as the wing takes the weight: in
/// still air the hand-off comes at 15.5 m/s over the ground, but with a tail wind of 8 m/s it
/// needs 23.5, and the last metres per second come at a few tenths of a m/s2 (vtol-mission from
/// behind: 14-17 s against 8 s). A nose-down of `TAIL_PITCH_RAD_PER_M_S` per m/s of tail wind
/// (the ground speed along the nose less the true airspeed, so 0 in still air and a head
/// wind) tilts the whole thrust forward and unloads the wing, so the rotors push harder; it
/// stays within `TAIL_PITCH_MAX_RAD`, small beside Q_ANGLE_MAX, so the hover loops keep their
/// authority and the height. (ArduPlane lets the fixed-wing pitch demand through within a few
/// degrees in a transition, Q_TRAN_PIT_MAX; this is the same order, asked for only in a
/// tail wind.)
pub fn forward_tail_wind_pitch(ground_along_m_s: &f32, tas_m_s: &f32) -> f32 {
    let tail = (*ground_along_m_s - tas_m_s.max(0.0) - TAIL_DEADBAND_M_S).max(0.0);
    -(tail * TAIL_PITCH_RAD_PER_M_S).min(TAIL_PITCH_MAX_RAD)
}

/// Nose-down of the forward transition's assisted phase at the hand-off airspeed, rad
/// (assumed; the order of ArduPlane's Q_TRAN_PIT_MAX, 3 deg, which bounds the pitch the
/// fixed-wing side may ask for in a transition; see [`forward_pitch`]).
const FORWARD_PITCH_RAD: f32 = 2.0 * crate::math::DEG_TO_RAD;

/// Forward transition: the hover pitch reference (rad, nose up positive) while the rotors
/// wait at `Q_TILT_MAX` for the airspeed. As the airspeed builds, the cambered wing lifts at
/// the hover's level attitude and the vertical loop takes the rotors' thrust back by as much,
/// so the forward push, the thrust times sin(tilt), fades as the hand-off comes near (still
/// air, seeds 3 and 9: 4.5 s from 13 to 16 m/s true). A nose-down growing with the dynamic
/// pressure, `q_ratio` its share of the hand-off's, to [`FORWARD_PITCH_RAD`] at the hand-off
/// keeps that lift off the wing, so the rotors keep their thrust, and tilts the thrust
/// forward (seeds 1-10: 7.3-9.7 s to "Transition done" against 8.2-12.7 s level). In a
/// tail wind [`forward_tail_wind_pitch`]'s nose-down applies instead where it is the larger
/// (the sum lost up to 2.4 m of height in transition-forward with 5 m/s from behind).
pub fn forward_pitch(q_ratio: &f32, ground_along_m_s: &f32, tas_m_s: &f32) -> f32 {
    let unload = -FORWARD_PITCH_RAD * q_ratio.clamp(0.0, 1.0);
    unload.min(forward_tail_wind_pitch(ground_along_m_s, tas_m_s))
}

impl Transition {
    pub const fn new() -> Self {
        Transition {
            state: VtolState::Mc,
            tilt_deg: 0.0,
            elapsed_s: 0.0,
            timer_s: None,
            hold: false,
        }
    }

    /// Already flying as an aeroplane (an air start in cruise, a test).
    pub const fn fixed_wing() -> Self {
        Transition {
            state: VtolState::Fw,
            tilt_deg: FRONT_TILT_RANGE_DEG,
            elapsed_s: 0.0,
            timer_s: None,
            hold: false,
        }
    }

    pub fn state(&self) -> VtolState {
        self.state
    }

    /// Front tilt command, 0..1 (actuators.rs FRONT_TILT).
    pub fn tilt_command(&self) -> f32 {
        self.tilt_deg * (1.0 / FRONT_TILT_RANGE_DEG)
    }

    pub fn tilt_deg(&self) -> f32 {
        self.tilt_deg
    }

    /// Time in the present state, s.
    pub fn elapsed_s(&self) -> f32 {
        self.elapsed_s
    }

    /// The hover controller's weight now.
    pub fn hover_weight(&self, p: &Params) -> f32 {
        hover_weight(p, &self.tilt_deg)
    }

    /// Upper limit of the cruise throttle now: `Q_TRANS_THR_MAX` while the front rotors are
    /// between `Q_TILT_MAX` and fully forward in a forward transition, tilting down after the
    /// airspeed was reached or up in a Q-assist (their lift ahead of the CoG pitches the nose
    /// up while the rear rotor is weak or not yet in; the plant's transition test flies the
    /// same limit), else 1. Not while Q-assist holds ([`Transition::hold_assist`]): its
    /// triggers fire at speed, where the elevator holds that pitch-up and the cut would cost
    /// the height (cruise-assist-angle: 27 m lost with the cut, 20 m without).
    pub fn throttle_limit(&self, p: &Params) -> f32 {
        let between = self.tilt_deg > p.get(P::Q_TILT_MAX) + 1e-3
            && self.tilt_deg < FRONT_TILT_RANGE_DEG - 1e-3;
        let tilting =
            self.state == VtolState::TransitionToFw && (self.timer_s.is_some() || between);
        if tilting && !self.hold {
            p.get(P::Q_TRANS_THR_MAX)
        } else {
            1.0
        }
    }

    /// In the forward transition's assisted phase: rotors at `Q_TILT_MAX`, waiting for the
    /// airspeed.
    pub fn waiting_for_airspeed(&self) -> bool {
        self.state == VtolState::TransitionToFw && self.timer_s.is_none()
    }

    /// True while the cruise controller flies the surfaces (all states but MC).
    pub fn cruise_active(&self) -> bool {
        self.state != VtolState::Mc
    }

    /// Start the forward transition (from MC or an interrupted back transition).
    pub fn start_forward(&mut self) {
        if matches!(self.state, VtolState::Mc | VtolState::TransitionToMc | VtolState::Undefined) {
            self.enter(VtolState::TransitionToFw);
        }
    }

    /// Q-assist from FW: back to the assisted phase of the forward transition (the rotors
    /// tilt up to `Q_TILT_MAX` and the hover loops help until the airspeed is reached again).
    pub fn start_assist(&mut self) {
        if self.state == VtolState::Fw {
            self.enter(VtolState::TransitionToFw);
        }
    }

    /// Q-assist's angle or height trigger is active: the assisted phase of a forward
    /// transition neither ends with the airspeed nor fails; one already tilting forward goes
    /// back to it. Call each outer step (a change of state clears it).
    pub fn hold_assist(&mut self, hold: bool) {
        let tilting_fw = self.state == VtolState::TransitionToFw && self.timer_s.is_some();
        if hold && tilting_fw {
            self.timer_s = None;
        }
        self.hold = hold && self.state == VtolState::TransitionToFw;
    }

    /// MANUAL: fixed-wing at once, no assisted phase (ArduPlane: MANUAL has no VTOL assist);
    /// the rotors still tilt forward at `Q_TILT_RATE_DN`, so the hover weight fades with them.
    pub fn force_fw(&mut self) {
        if self.state != VtolState::Fw {
            self.enter(VtolState::Fw);
        }
    }

    /// True in FW and while transitioning to it (the fixed-wing modes' guidance flies).
    pub fn fw_or_to_fw(&self) -> bool {
        matches!(self.state, VtolState::Fw | VtolState::TransitionToFw)
    }

    /// Start the back transition (from FW or an interrupted forward transition).
    pub fn start_back(&mut self) {
        if matches!(self.state, VtolState::Fw | VtolState::TransitionToFw) {
            self.enter(VtolState::TransitionToMc);
        }
    }

    fn enter(&mut self, s: VtolState) {
        self.state = s;
        self.elapsed_s = 0.0;
        self.timer_s = None;
        self.hold = false;
    }

    fn slew(&mut self, target_deg: f32, rate_deg_s: f32, dt_s: f32) -> bool {
        let step = rate_deg_s * dt_s;
        self.tilt_deg += (target_deg - self.tilt_deg).clamp(-step, step);
        (self.tilt_deg - target_deg).abs() < 1e-3
    }

    /// One step with the estimated equivalent airspeed (m/s) over `dt_s`; the forward
    /// transition hands over at `min_airspeed_m_s` ([`crate::control::envelope`]).
    pub fn update(
        &mut self,
        p: &Params,
        airspeed_m_s: &f32,
        min_airspeed_m_s: &f32,
        dt_s: &f32,
    ) -> Option<TransitionEvent> {
        let dt = *dt_s;
        self.elapsed_s += dt;
        let (rate_dn, rate_up) = (p.get(P::Q_TILT_RATE_DN), p.get(P::Q_TILT_RATE_UP));
        match self.state {
            VtolState::Mc | VtolState::Undefined => {
                self.slew(0.0, rate_up, dt);
                None
            }
            VtolState::Fw => {
                self.slew(FRONT_TILT_RANGE_DEG, rate_dn, dt);
                None
            }
            VtolState::TransitionToFw => match self.timer_s {
                None => {
                    self.slew(p.get(P::Q_TILT_MAX), rate_dn, dt);
                    if self.hold {
                        self.elapsed_s = 0.0;
                        None
                    } else if *airspeed_m_s >= *min_airspeed_m_s {
                        self.timer_s = Some(0.0);
                        Some(TransitionEvent::AirspeedReached)
                    } else if self.elapsed_s > p.get(P::Q_TRANS_FAIL)
                        && p.get(P::Q_TRANS_FAIL) > 0.0
                    {
                        self.enter(VtolState::Mc);
                        Some(TransitionEvent::Failed)
                    } else {
                        None
                    }
                }
                Some(t) => {
                    let up = self.slew(FRONT_TILT_RANGE_DEG, rate_dn, dt);
                    let t = t + dt;
                    self.timer_s = Some(t);
                    if up && t * 1000.0 >= p.get(P::Q_TRANSITION_MS) {
                        self.enter(VtolState::Fw);
                        Some(TransitionEvent::Done)
                    } else {
                        None
                    }
                }
            },
            VtolState::TransitionToMc => {
                let up = self.slew(0.0, rate_up, dt);
                let t = match (up, self.timer_s) {
                    (false, _) => return None,
                    (true, None) => 0.0,
                    (true, Some(t)) => t + dt,
                };
                self.timer_s = Some(t);
                if t * 1000.0 >= p.get(P::Q_BACKTRANS_MS) {
                    self.enter(VtolState::Mc);
                    Some(TransitionEvent::BackDone)
                } else {
                    None
                }
            }
        }
    }
}

/// What the cruise side asks for: surfaces and the front-motor throttle (0..1).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FixedWingCommands {
    pub surfaces: SurfaceCommands,
    pub throttle: f32,
}

/// Weight and tilt for [`blend`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BlendInput {
    /// Hover weight, 0..1.
    pub w: f32,
    /// Front tilt command, 0..1.
    pub tilt: f32,
    /// The cosine of the front tilt from vertical (`tilt` times [`FRONT_TILT_RANGE_RAD`]).
    pub tilt_cos: f32,
    /// The cruise controller flies the surfaces (otherwise they stay neutral).
    pub cruise: bool,
    /// Rear motor command that balances the pitch moment of one unit of command on each front
    /// motor with the front rotors up ([`MixerGeometry::rear_balance_per_front`]).
    ///
    /// [`MixerGeometry::rear_balance_per_front`]: crate::control::mixer::MixerGeometry::rear_balance_per_front
    pub rear_per_front: f32,
}

/// The actuator vector of a VTOL state: hover motors and rear tilt weighted by `w`, the front
/// motors shared `w` hover / `1 - w` cruise throttle, the surfaces from the cruise side.
///
/// The cruise share of the front motors lifts ahead of the CoG while the front rotors are not
/// yet fully forward (by the cosine of the tilt), and nothing in the hover mix answers it: in
/// a forward transition it pitched the nose up by more than the elevator's full nose-down
/// moment at the hand-off speed (docs/scenarios.md, transition-forward). The rear motor
/// therefore adds the command that balances that lift as if the rotors' thrust were their static one;
/// at speed the front rotors lose thrust to the axial inflow, so this errs nose-down, where
/// the elevator has more travel.
pub fn blend(hover: &ActuatorCommands, fw: &FixedWingCommands, b: &BlendInput) -> ActuatorCommands {
    let w = b.w.clamp(0.0, 1.0);
    let h = &hover.0;
    let mut c = [0.0f32; crate::types::actuators::CHANNELS];
    let thr = (1.0 - w) * fw.throttle;
    c[FRONT_RIGHT_MOTOR] = (w * h[FRONT_RIGHT_MOTOR] + thr).clamp(0.0, 1.0);
    c[FRONT_LEFT_MOTOR] = (w * h[FRONT_LEFT_MOTOR] + thr).clamp(0.0, 1.0);
    let up = b.tilt_cos.clamp(0.0, 1.0);
    let balance = b.rear_per_front * thr.max(0.0) * up;
    c[REAR_MOTOR] = (w * h[REAR_MOTOR] + balance).clamp(0.0, 1.0);
    c[REAR_TILT] = (w * h[REAR_TILT]).clamp(-1.0, 1.0);
    c[FRONT_TILT] = b.tilt.clamp(0.0, 1.0);
    if b.cruise {
        c[AILERON] = fw.surfaces.aileron;
        c[ELEVATOR] = fw.surfaces.elevator;
        c[RUDDER] = fw.surfaces.rudder;
    }
    ActuatorCommands(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tilt_cos(tilt: f32) -> f32 {
        crate::math::f::cosf(tilt * FRONT_TILT_RANGE_RAD)
    }

    fn run(t: &mut Transition, p: &Params, v: f32, secs: f32) -> Vec<TransitionEvent> {
        let dt = 0.01;
        let mut ev = Vec::new();
        for _ in 0..(secs / dt) as usize {
            if let Some(e) = t.update(p, &v, &crate::control::envelope::min_airspeed_m_s(p), &dt) {
                ev.push(e);
            }
        }
        ev
    }

    #[test]
    fn weighting_is_the_thesis_ramp() {
        let p = Params::defaults();
        assert_eq!(hover_weight(&p, &0.0), 1.0);
        assert_eq!(hover_weight(&p, &20.0), 1.0);
        assert!((hover_weight(&p, &30.0) - 0.5).abs() < 1e-6);
        assert_eq!(hover_weight(&p, &40.0), 0.0);
        assert_eq!(hover_weight(&p, &90.0), 0.0);
    }

    #[test]
    fn forward_holds_the_small_tilt_until_airspeed_then_tilts_and_times_out() {
        let p = Params::defaults();
        let mut t = Transition::new();
        t.start_forward();
        assert_eq!(t.state(), VtolState::TransitionToFw);
        assert!(run(&mut t, &p, 5.0, 3.0).is_empty());
        assert!((t.tilt_deg() - p.get(P::Q_TILT_MAX)).abs() < 1e-3, "{}", t.tilt_deg());
        assert_eq!(t.hover_weight(&p), 1.0);
        let v = p.get(P::AIRSPEED_MIN) + 0.5;
        assert_eq!(t.throttle_limit(&p), 1.0);
        assert_eq!(run(&mut t, &p, v, 0.01), vec![TransitionEvent::AirspeedReached]);
        assert_eq!(t.throttle_limit(&p), p.get(P::Q_TRANS_THR_MAX), "limited while tilting");
        let tilt_time = (90.0 - p.get(P::Q_TILT_MAX)) / p.get(P::Q_TILT_RATE_DN);
        let total = tilt_time.max(p.get(P::Q_TRANSITION_MS) / 1000.0);
        assert!(run(&mut t, &p, v, total - 0.1).is_empty());
        assert_eq!(t.state(), VtolState::TransitionToFw);
        assert_eq!(run(&mut t, &p, v, 0.2), vec![TransitionEvent::Done]);
        assert_eq!(t.state(), VtolState::Fw);
        assert_eq!(t.tilt_command(), 1.0);
        assert_eq!(t.hover_weight(&p), 0.0);
        assert_eq!(t.throttle_limit(&p), 1.0);
    }

    #[test]
    fn assist_tilts_back_to_the_assisted_phase_and_completes_with_the_airspeed() {
        let p = Params::defaults();
        let mut t = Transition::new();
        t.start_assist();
        assert_eq!(t.state(), VtolState::Mc, "only from FW");
        let mut t = Transition::fixed_wing();
        t.start_assist();
        assert_eq!(t.state(), VtolState::TransitionToFw);
        let slow = p.get(P::AIRSPEED_MIN) - 2.0;
        run(&mut t, &p, slow, 0.5);
        assert_eq!(t.throttle_limit(&p), p.get(P::Q_TRANS_THR_MAX), "limited while tilting up");
        assert!(run(&mut t, &p, slow, 2.5).is_empty());
        assert_eq!(t.throttle_limit(&p), 1.0, "at Q_TILT_MAX");
        assert!((t.tilt_deg() - p.get(P::Q_TILT_MAX)).abs() < 1e-3, "{}", t.tilt_deg());
        assert_eq!(t.hover_weight(&p), 1.0, "the hover loops help");
        let fast = p.get(P::AIRSPEED_MIN) + 0.5;
        let ev = run(&mut t, &p, fast, 5.0);
        assert_eq!(ev, vec![TransitionEvent::AirspeedReached, TransitionEvent::Done]);
        assert_eq!(t.state(), VtolState::Fw);
    }

    #[test]
    fn a_held_assist_stays_assisted_at_speed_and_goes_back_from_tilting_forward() {
        let p = Params::defaults();
        let fast = p.get(P::AIRSPEED_MIN) + 5.0;
        let mut t = Transition::fixed_wing();
        t.start_assist();
        for _ in 0..(p.get(P::Q_TRANS_FAIL) as usize + 5) * 100 {
            t.hold_assist(true);
            let v_min = crate::control::envelope::min_airspeed_m_s(&p);
            assert_eq!(t.update(&p, &fast, &v_min, &0.01), None, "neither reached nor failed");
        }
        assert_eq!(t.hover_weight(&p), 1.0);
        t.hold_assist(false);
        assert_eq!(run(&mut t, &p, fast, 0.01), vec![TransitionEvent::AirspeedReached]);
        run(&mut t, &p, fast, 0.5);
        assert!(t.tilt_deg() > p.get(P::Q_TILT_MAX) + 5.0, "tilting forward");
        t.hold_assist(true);
        run(&mut t, &p, fast, 3.0);
        assert!((t.tilt_deg() - p.get(P::Q_TILT_MAX)).abs() < 1e-3, "back up");
        t.hold_assist(false);
        let ev = run(&mut t, &p, fast, 5.0);
        assert_eq!(ev, vec![TransitionEvent::AirspeedReached, TransitionEvent::Done]);
        t.hold_assist(true);
        assert!(run(&mut t, &p, fast, 1.0).is_empty());
        assert_eq!(t.state(), VtolState::Fw, "no hold outside a forward transition");
    }

    #[test]
    fn forward_fails_without_airspeed() {
        let p = Params::defaults();
        let mut t = Transition::new();
        t.start_forward();
        let ev = run(&mut t, &p, 3.0, p.get(P::Q_TRANS_FAIL) + 1.0);
        assert_eq!(ev, vec![TransitionEvent::Failed]);
        assert_eq!(t.state(), VtolState::Mc);
        run(&mut t, &p, 3.0, 2.0);
        assert_eq!(t.tilt_command(), 0.0, "rotors back up");
    }

    #[test]
    fn back_tilts_up_then_waits_and_ends_in_hover() {
        let p = Params::defaults();
        let mut t = Transition::fixed_wing();
        assert!(t.cruise_active());
        t.start_back();
        assert_eq!(t.state(), VtolState::TransitionToMc);
        let up = 90.0 / p.get(P::Q_TILT_RATE_UP);
        let ev = run(&mut t, &p, 18.0, up + p.get(P::Q_BACKTRANS_MS) / 1000.0 + 0.1);
        assert_eq!(ev, vec![TransitionEvent::BackDone]);
        assert_eq!((t.state(), t.tilt_command()), (VtolState::Mc, 0.0));
        assert!(!t.cruise_active());
    }

    #[test]
    fn blend_shares_the_front_motors_and_fades_the_rear() {
        let mut hover = ActuatorCommands::SAFE;
        hover.0[FRONT_RIGHT_MOTOR] = 0.6;
        hover.0[FRONT_LEFT_MOTOR] = 0.6;
        hover.0[REAR_MOTOR] = 0.6;
        hover.0[REAR_TILT] = -0.1;
        let fw = FixedWingCommands {
            surfaces: SurfaceCommands { aileron: 0.1, elevator: -0.2, rudder: 0.3 },
            throttle: 0.4,
        };
        let c = blend(
            &hover,
            &fw,
            &BlendInput {
                w: 0.5,
                tilt: 0.3,
                tilt_cos: tilt_cos(0.3),
                cruise: true,
                rear_per_front: 0.0,
            },
        );
        assert!((c.0[FRONT_RIGHT_MOTOR] - 0.5).abs() < 1e-6);
        assert!((c.0[REAR_MOTOR] - 0.3).abs() < 1e-6 && (c.0[REAR_TILT] + 0.05).abs() < 1e-6);
        assert_eq!((c.0[FRONT_TILT], c.0[ELEVATOR], c.0[RUDDER]), (0.3, -0.2, 0.3));
        let c = blend(
            &hover,
            &fw,
            &BlendInput { w: 1.0, tilt: 0.0, tilt_cos: 1.0, cruise: false, rear_per_front: 0.0 },
        );
        assert_eq!(c.0[AILERON], 0.0);
        assert_eq!(c.0[FRONT_LEFT_MOTOR], 0.6);
    }

    #[test]
    fn blend_balances_the_front_cruise_share_with_the_rear_while_tilted() {
        let mut hover = ActuatorCommands::SAFE;
        hover.0[REAR_MOTOR] = 0.4;
        let fw = FixedWingCommands { throttle: 0.2, ..Default::default() };
        let k = 0.9;
        let b = |w: f32, tilt: f32| BlendInput {
            w,
            tilt,
            tilt_cos: tilt_cos(tilt),
            cruise: true,
            rear_per_front: k,
        };
        // Half way through the fade at 30 deg: half the hover rear, plus the balance of the
        // front's cruise share 0.5 * 0.2 by the cosine of the tilt.
        let c = blend(&hover, &fw, &b(0.5, 30.0 / 90.0));
        let want = 0.5 * 0.4 + k * 0.1 * (30.0f32).to_radians().cos();
        assert!((c.0[REAR_MOTOR] - want).abs() < 1e-5, "{}", c.0[REAR_MOTOR]);
        // Rotors forward: the front lifts nothing ahead, the rear stays off.
        assert_eq!(blend(&hover, &fw, &b(0.0, 1.0)).0[REAR_MOTOR], 0.0);
        // No cruise throttle, nothing to balance.
        let idle = FixedWingCommands::default();
        assert_eq!(blend(&hover, &idle, &b(0.0, 0.5)).0[REAR_MOTOR], 0.0);
    }

    #[test]
    fn brake_pitch_is_nose_up_when_too_fast_and_bounded() {
        let p = Params::defaults();
        let vmin = crate::control::envelope::stall_eas_m_s(&p);
        let d = p.get(P::Q_TRANS_DECEL);
        assert!(brake_pitch(&p, &vmin, &vmin, &vmin, &d, &vmin) > 0.1, "the ramp's deceleration");
        assert_eq!(brake_pitch(&p, &0.0, &0.0, &0.0, &d, &vmin), 0.0);
        assert!(brake_pitch(&p, &-2.0, &0.0, &2.0, &d, &vmin) < 0.0, "drifting back: nose down");
        let max = p.get(P::Q_BCK_PIT_LIM) * crate::math::DEG_TO_RAD;
        assert!((brake_pitch(&p, &50.0, &0.0, &vmin, &d, &vmin) - max).abs() < 1e-6);
        // Twice the speed: a quarter of the nose-up.
        let fast = brake_pitch(&p, &50.0, &0.0, &(2.0 * vmin), &d, &vmin);
        assert!((fast - 0.25 * max).abs() < 1e-3, "{fast}");
        // Slow: the deceleration asked for stays within CATCH_UP_MAX x Q_TRANS_DECEL, even
        // with a large speed error (Q_ANGLE_MAX would allow more).
        let slow = brake_pitch(&p, &50.0, &0.0, &1.0, &d, &vmin);
        let want = crate::math::f::atan2f(CATCH_UP_MAX * d, crate::math::GRAVITY_M_S2);
        assert!((slow - want).abs() < 1e-6, "{slow}");
        assert!(want < p.get(P::Q_ANGLE_MAX) * crate::math::DEG_TO_RAD);
        // On the plan the ramp asks for Q_TRANS_DECEL; behind it, for the plan's more.
        let on = brake_pitch(&p, &8.0, &8.0, &3.0, &d, &vmin);
        let behind = brake_pitch(&p, &8.0, &8.0, &3.0, &(1.5 * d), &vmin);
        assert!((on - crate::math::f::atan2f(d, crate::math::GRAVITY_M_S2)).abs() < 1e-6);
        assert!((behind - crate::math::f::atan2f(1.5 * d, crate::math::GRAVITY_M_S2)).abs() < 1e-6);
    }

    #[test]
    fn manual_is_fixed_wing_at_once_and_tilts_at_the_rate() {
        let p = Params::defaults();
        let mut t = Transition::new();
        t.force_fw();
        assert_eq!(t.state(), VtolState::Fw);
        assert!(t.fw_or_to_fw() && t.cruise_active());
        assert_eq!(t.tilt_command(), 0.0, "no jump of the rotors");
        let half = 45.0 / p.get(P::Q_TILT_RATE_DN);
        assert!(run(&mut t, &p, 0.0, half).is_empty());
        assert!((t.tilt_deg() - 45.0).abs() < 0.5, "{}", t.tilt_deg());
        run(&mut t, &p, 0.0, half + 0.1);
        assert_eq!(t.tilt_command(), 1.0);
    }

    #[test]
    fn stopping_distance_is_glide_plus_braking() {
        let p = Params::defaults();
        assert_eq!(stopping_distance_m(&p, &0.0), 0.0);
        let glide = (90.0 - p.get(P::Q_TRANS_W1_DEG)) / p.get(P::Q_TILT_RATE_UP);
        let d = stopping_distance_m(&p, &20.0);
        let want = 20.0 * glide + 400.0 / (2.0 * p.get(P::Q_TRANS_DECEL));
        assert!((d - want).abs() < 1e-3 && d > 100.0, "{d}");
    }

    #[test]
    fn brake_roll_leans_against_the_drift() {
        let p = Params::defaults();
        assert_eq!(brake_roll(&p, &0.0), 0.0);
        assert!(brake_roll(&p, &1.0) < 0.0, "drifting right: left wing down");
        assert!(brake_roll(&p, &-1.0) > 0.0);
        let max = p.get(P::Q_ANGLE_MAX) * crate::math::DEG_TO_RAD;
        assert!((brake_roll(&p, &-100.0) - max).abs() < 1e-6);
    }

    #[test]
    fn brake_speed_ramps_down_and_stays_near_the_aircraft() {
        let p = Params::defaults();
        let d = p.get(P::Q_TRANS_DECEL);
        let lag = d / (2.0 * p.get(P::Q_P_VELXY_P));
        let dt = 0.1;
        // The aircraft keeps up: the target falls at the ramp rate, the plan's when behind.
        assert!((brake_speed(&p, &20.0, &20.0, &d, &dt) - (20.0 - d * dt)).abs() < 1e-5);
        let more = 1.5 * d;
        assert!((brake_speed(&p, &20.0, &20.0, &more, &dt) - (20.0 - more * dt)).abs() < 1e-5);
        // The aircraft lags: the target waits `lag` below it.
        let mut t = 20.0;
        for _ in 0..100 {
            t = brake_speed(&p, &t, &18.0, &d, &dt);
        }
        assert!((t - (18.0 - lag)).abs() < 1e-5, "{t}");
        // The last metres per second: the ramp fades with the target, never below zero, as
        // fast in proportion when braking harder.
        let slow = brake_speed(&p, &0.5, &0.0, &d, &dt);
        assert!(slow < 0.5 && slow > 0.5 - d * dt, "{slow}");
        let faster = brake_speed(&p, &0.5, &0.0, &more, &dt);
        assert!((0.5 - faster) > 1.4 * (0.5 - slow), "{faster}");
        assert_eq!(brake_speed(&p, &0.0, &0.0, &d, &dt), 0.0);
    }

    #[test]
    fn brake_on_the_wing_holds_the_height_above_stall_and_the_alpha_while_it_carries_most() {
        let p = Params::defaults();
        let vs = crate::control::envelope::stall_eas_m_s(&p);
        let deg = crate::math::DEG_TO_RAD;
        let wing = |nav_deg: f32, v: f32, climb: f32| WingState {
            nav_pitch_rad: nav_deg * deg,
            airspeed_m_s: v,
            climb_m_s: climb,
            on_rotors: rotors_take_over(&((v * v) / (vs * vs))),
            stall_eas_m_s: vs,
        };
        // Above the stall speed the navigator's pitch caps the brake's.
        let fast = brake_pitch_on_wing(&(6.0 * deg), &wing(3.0, 1.3 * vs, 0.0));
        assert!((fast - 3.0 * deg).abs() < 1e-6, "{fast}");
        // Below it the brake flies, within the angle of attack while the wing carries most.
        let slow = brake_pitch_on_wing(&(20.0 * deg), &wing(3.0, 0.9 * vs, 0.0));
        assert!((slow - BRAKE_ALPHA_MAX_RAD).abs() < 1e-6, "{slow}");
        // Sinking raises the angle of attack: the nose comes down by the flight path angle.
        let sink = brake_pitch_on_wing(&(20.0 * deg), &wing(3.0, 0.9 * vs, -1.0));
        assert!(sink < slow - 0.05, "{sink}");
        // Slow enough that the wing cannot carry half even at its CL_max: the rotors take
        // the weight, and the brake's own pitch flies.
        assert!(!rotors_take_over(&0.51) && rotors_take_over(&0.5));
        let hover = brake_pitch_on_wing(&(20.0 * deg), &wing(3.0, 0.6 * vs, 0.0));
        assert!((hover - 20.0 * deg).abs() < 1e-6, "{hover}");
    }

    #[test]
    fn plan_decel_catches_up_with_the_planned_stopping_point_within_its_cap() {
        let p = Params::defaults();
        let d = p.get(P::Q_TRANS_DECEL);
        // On the plan: v^2 / 2d is the parameter's deceleration.
        let v = 15.0;
        let on = v * v / (2.0 * d);
        assert!((plan_decel(&p, &v, &on) - d).abs() < 1e-5);
        // Ahead of it: never softer than Q_TRANS_DECEL.
        assert_eq!(plan_decel(&p, &v, &(2.0 * on)), d);
        // Behind it: what still stops at the point...
        let behind = plan_decel(&p, &v, &(0.8 * on));
        assert!((behind - d / 0.8).abs() < 1e-4, "{behind}");
        // ...within the cap, also past the point.
        assert_eq!(plan_decel(&p, &v, &(0.1 * on)), CATCH_UP_MAX * d);
        assert_eq!(plan_decel(&p, &v, &-20.0), CATCH_UP_MAX * d);
        assert_eq!(plan_decel(&p, &0.0, &-20.0), d);
    }

    #[test]
    fn back_climb_is_the_energy_above_stall_within_its_cap() {
        assert_eq!(back_climb_m(&10.0, &13.0), 0.0);
        let h = back_climb_m(&14.0, &13.0);
        assert!((h - 27.0 / (2.0 * crate::math::GRAVITY_M_S2)).abs() < 1e-4, "{h}");
        assert_eq!(back_climb_m(&18.5, &13.0), BACK_CLIMB_MAX_M);
    }

    #[test]
    fn tail_wind_pitch_is_nose_down_beyond_the_dead_band_and_bounded() {
        let deg = |x: f32| x / crate::math::DEG_TO_RAD;
        assert_eq!(forward_tail_wind_pitch(&10.0, &10.0), 0.0, "still air");
        assert_eq!(forward_tail_wind_pitch(&5.0, &12.0), 0.0, "head wind");
        assert_eq!(forward_tail_wind_pitch(&6.0, &4.5), 0.0, "lag of the airspeed");
        assert!((deg(forward_tail_wind_pitch(&20.0, &14.0)) + 4.0).abs() < 1e-3);
        assert!((deg(forward_tail_wind_pitch(&25.0, &0.0)) + 6.0).abs() < 1e-3);
    }

    #[test]
    fn forward_pitch_unloads_the_wing_with_the_dynamic_pressure_and_keeps_the_tail_winds() {
        let deg = |x: f32| x / crate::math::DEG_TO_RAD;
        assert_eq!(forward_pitch(&0.0, &0.0, &0.0), 0.0, "no airspeed: level");
        assert!((deg(forward_pitch(&0.5, &10.0, &10.0)) + 1.0).abs() < 1e-4);
        assert!((deg(forward_pitch(&1.0, &16.0, &16.0)) + 2.0).abs() < 1e-4);
        assert!((deg(forward_pitch(&3.0, &16.0, &16.0)) + 2.0).abs() < 1e-4, "bounded");
        // A tail wind's nose-down where it is the larger, not added.
        let tail = forward_tail_wind_pitch(&20.0, &14.0);
        assert_eq!(forward_pitch(&0.8, &20.0, &14.0), tail);
        assert!((deg(forward_pitch(&0.8, &14.0, &12.0)) + 1.6).abs() < 1e-4);
    }

    #[test]
    fn event_texts_are_arduplanes() {
        let want = [
            (TransitionEvent::AirspeedReached, "Transition airspeed reached"),
            (TransitionEvent::Done, "Transition done"),
            (TransitionEvent::Failed, "Transition failed"),
            (TransitionEvent::BackDone, "Back transition done"),
        ];
        for (ev, text) in want {
            assert_eq!(ev.text().to_string(), text);
        }
    }
}
