//! Which stack flies, decided here and nowhere else, and the blend of the two during a
//! transition (thesis §5.2; the transition itself is `control::transition`).
//!
//! - Fast task: the hover cascade alone only in plain hover with the front rotors up; in any
//!   other VTOL state (or with the rotors tilted) `Vehicle::fast_blended` runs the hover
//!   cascade with its rate target scaled by the hover weight `w`, the cruise attitude PIDs on
//!   the surfaces, and [`blend`] of the two by `w` and the front tilt.
//! - Outer task: the hover modes' guidance in plain hover; in FW, a transition, or while
//!   braking after a back transition, the fixed-wing guidance (`fixed_wing.rs`) with the hover
//!   references blended in by `w`.

use super::fixed_wing::{FwStack, CRUISE_HALF_RATE};
use super::{Severity, Vehicle};
use crate::control::cruise::{stick_mix, CruiseState, CruiseTarget, RateTarget};
use crate::control::transition::{
    blend, BlendInput, FixedWingCommands, TransitionEvent, FRONT_TILT_RANGE_RAD,
};
use crate::estimation::NavEstimate;
use crate::flight::rc::Sticks;
use crate::math::DEG_TO_RAD;
use crate::params::{ParamId as P, Params};
use crate::types::actuators::{ActuatorCommands, AILERON, ELEVATOR, RUDDER};
use crate::types::modes::FlightMode;
use crate::types::time::Micros;
use crate::types::VtolState;

/// Which loops a task step runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loops {
    /// The hover stack alone.
    Hover,
    /// Both stacks (fixed-wing guidance, or a transition's blend).
    Blended,
}

impl FwStack {
    /// The fast task's loops.
    pub fn fast_loops(&self) -> Loops {
        if self.transition.state() != VtolState::Mc || self.transition.tilt_deg() > 0.0 {
            Loops::Blended
        } else {
            Loops::Hover
        }
    }

    /// The outer task's loops: fixed-wing guidance in FW or a transition, or braking after
    /// one (until the hover modes can hold).
    pub fn outer_loops(&self) -> Loops {
        if self.transition.state() != VtolState::Mc || self.braking() {
            Loops::Blended
        } else {
            Loops::Hover
        }
    }
}

impl Vehicle {
    /// Fast step with both stacks: the transition stepped, the hover cascade at weight `w`,
    /// the cruise loops on the surfaces, and the two blended by `w` and the front tilt.
    pub(super) fn fast_blended(&mut self, now: Micros, p: &Params, dt: f32) {
        let e = *self.estimator.estimate();
        let v_min = self.fw.envelope.update(p).min_airspeed_m_s();
        let ev = self.fw.transition.update(p, &e.airspeed_m_s, &v_min, &dt);
        if let Some(ev) = ev {
            self.events.push(Severity::Info, ev.text());
            match ev {
                TransitionEvent::Done => {
                    let thr = self.fw.throttle() - p.get(P::TRIM_THROTTLE);
                    self.fw.navigator.set_throttle_integrator(p, &thr);
                }
                // Q_TRANS_FAIL_ACT 0 (ArduPlane): land where it is.
                TransitionEvent::Failed => self.enter_mode(FlightMode::QLand),
                _ => {}
            }
        }
        let w = self.fw.transition.hover_weight(p);
        // The front rotors' tilt, for the blend's lift and the hover mixer's tilted model.
        let tilt = self.fw.transition.tilt_command();
        self.hover.geom.set_front_tilt_rad(tilt * FRONT_TILT_RANGE_RAD);
        let tilt_cos = self.hover.geom.front_tilt_cos();
        let mut hover = ActuatorCommands::SAFE;
        self.hover.fly_weighted(p, &e, dt, w, &mut hover);
        let cruise = self.fw.transition.cruise_active();
        let mut fw = FixedWingCommands {
            throttle: self.fw.throttle().min(self.fw.transition.throttle_limit(p)),
            ..Default::default()
        };
        if cruise && self.mode == FlightMode::Manual {
            // MANUAL: sticks straight to the surfaces (thesis §4.2.1).
            let s = self.rc.sticks(now, p);
            fw.surfaces.aileron = s.roll;
            fw.surfaces.elevator = s.pitch;
            fw.surfaces.rudder = s.yaw;
            self.fw.cruise.reset();
        } else if cruise && self.mode == FlightMode::Acro {
            // ACRO: body rates from the sticks, the attitude held with them centred.
            let s = self.rc.sticks(now, p);
            let t = RateTarget {
                roll_rad_s: s.roll * p.get(P::ACRO_ROLL_RATE) * DEG_TO_RAD,
                pitch_rad_s: s.pitch * p.get(P::ACRO_PITCH_RATE) * DEG_TO_RAD,
                rudder: s.yaw,
            };
            let cs = cruise_state(&e, dt);
            fw.surfaces = self.fw.cruise.update_acro(p, &cs, &t, &mut self.fw.acro);
        } else if cruise {
            // At half rate (the board): hold the last surfaces at every second step, and at
            // the step before the outer control half even after a held one (so the two
            // share a light step from then on).
            let fw_s = &self.fw;
            let held = fw_s
                .held_surfaces
                .filter(|_| fw_s.held_steps == 0 || (fw_s.held_steps == 1 && fw_s.light_step));
            if let Some(surfaces) = held {
                fw.surfaces = surfaces;
                self.fw.held_dt_s += dt;
                self.fw.held_steps += 1;
            } else {
                if w >= 1.0 {
                    // The hover loops hold the attitude; no cruise integrator fights them.
                    self.fw.cruise.reset();
                }
                // On the host `held_dt_s` stays 0 and this is `dt`, bit for bit.
                let cs = cruise_state(&e, self.fw.held_dt_s + dt);
                let (roll_rad, pitch_rad) = self.fw.refs_rad();
                let stab = self.mode == FlightMode::Stabilize;
                let s = if stab { self.rc.sticks(now, p) } else { Sticks::default() };
                let hold_i = [s.roll != 0.0, s.pitch != 0.0];
                let ct = CruiseTarget { roll_rad, pitch_rad, rudder_ff: 0.0, hold_i };
                fw.surfaces = self.fw.cruise.update(p, &cs, &ct);
                if stab {
                    // STABILIZE: the sticks on the surfaces, the levelling fading out.
                    fw.surfaces.aileron = stick_mix(&fw.surfaces.aileron, &s.roll);
                    fw.surfaces.elevator = stick_mix(&fw.surfaces.elevator, &s.pitch);
                }
                self.fw.held_surfaces = CRUISE_HALF_RATE.then_some(fw.surfaces);
                self.fw.held_dt_s = 0.0;
                self.fw.held_steps = 0;
            }
        }
        if !cruise || matches!(self.mode, FlightMode::Manual | FlightMode::Acro) {
            self.fw.held_surfaces = None;
            self.fw.held_dt_s = 0.0;
            self.fw.held_steps = 0;
        }
        let b = BlendInput {
            w,
            tilt,
            tilt_cos,
            cruise,
            // Only in a forward transition (or Q-assist's return to it): the VTOL motors are
            // not the pilot's in MANUAL, which tilts the rotors forward from a hover at once.
            rear_per_front: if self.fw.transition.state() == VtolState::TransitionToFw {
                self.hover.geom.rear_balance_per_front()
            } else {
                0.0
            },
        };
        self.outputs = blend(&hover, &fw, &b);
        if !cruise {
            for ch in [AILERON, ELEVATOR, RUDDER] {
                self.outputs.0[ch] = 0.0;
            }
        }
    }
}

/// The cruise loops' view of the estimate.
fn cruise_state(e: &NavEstimate, dt: f32) -> CruiseState {
    CruiseState {
        roll_rad: e.euler_rad.x,
        pitch_rad: e.euler_rad.y,
        rate_rad_s: [e.rate_rad_s.x, e.rate_rad_s.y, e.rate_rad_s.z],
        airspeed_m_s: e.airspeed_m_s,
        dt_s: dt,
    }
}
