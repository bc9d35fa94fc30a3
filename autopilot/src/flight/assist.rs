//! Q-assist (ArduPlane's Q_ASSIST_SPEED, Q_ASSIST_ANGLE, Q_ASSIST_ALT): in fixed-wing flight,
//! the VTOL rotors come back to help when the airspeed stays low, the attitude is far off
//! both the envelope and its reference, or the height above home is too low, each for
//! Q_ASSIST_DELAY. On this tilt-rotor the help is the forward transition's assisted phase: the
//! front rotors tilt up to Q_TILT_MAX, the hover loops hold the attitude level and the height,
//! and the tilted thrust keeps the airspeed up.
//!
//! - Airspeed: the assisted phase ends as any forward transition does, at AIRSPEED_MIN
//!   (`control::transition`), so assistance ends 1.5 m/s EAS (the defaults) above where it
//!   started and cannot chatter.
//! - Angle and height: the trigger holds the assisted phase (`Transition::hold_assist`) until
//!   it has been clear for twice Q_ASSIST_DELAY (ArduPlane's hysteresis); then the airspeed
//!   ends it as above.
//!
//! The assist speed is an equivalent airspeed, raised to [`ASSIST_STALL_MARGIN`] x the stall
//! speed when set lower: the rotors need about 1.25 s of tilt before the hover weight comes in
//! (90 to Q_TRANS_W1_DEG at Q_TILT_RATE_DN), which at the glide's 1 m/s2 of deceleration is
//! about 1.3 m/s of margin. Q_ASSIST_SPEED <= 0 turns all three off (ArduPlane: 0 fails its
//! pre-arm check, -1 disables on purpose; here 0 is not refused, see autopilot/OPEN-WORK.md).

use crate::math::RAD_TO_DEG;
use crate::params::{ParamId as P, Params};

/// Least ratio of the assist speed to the stall speed (see the module comment).
pub const ASSIST_STALL_MARGIN: f32 = 1.1;

/// How far past ROLL_LIMIT_DEG and PTCH_LIM_*_DEG the attitude may go before the angle trigger
/// looks at its error, deg (ArduPlane's allowance).
pub const ENVELOPE_MARGIN_DEG: f32 = 5.0;

/// The assist speed in force for the stall speed `stall_eas_m_s`
/// ([`crate::control::envelope`]), equivalent airspeed, m/s; `None` when assistance is off.
pub fn assist_speed_m_s(p: &Params, stall_eas_m_s: f32) -> Option<f32> {
    let set = p.get(P::Q_ASSIST_SPEED);
    (set > 0.0).then(|| set.max(ASSIST_STALL_MARGIN * stall_eas_m_s))
}

/// What started an assistance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AssistTrigger {
    Airspeed,
    Angle,
    Altitude,
}

/// What the monitor looks at in one outer step of fixed-wing flight.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AssistInput {
    /// Equivalent airspeed, m/s.
    pub airspeed_m_s: f32,
    /// Estimated roll and pitch, rad.
    pub roll_rad: f32,
    pub pitch_rad: f32,
    /// The mode's roll and pitch references, rad.
    pub roll_ref_rad: f32,
    pub pitch_ref_rad: f32,
    /// Height above home, m; `None` without a home.
    pub height_m: Option<f32>,
    pub dt_s: f32,
    /// Level-flight stall speed, equivalent airspeed, m/s.
    pub stall_eas_m_s: f32,
}

/// The angle and height triggers, indices of [`AssistMonitor`]'s hysteresis.
const ANGLE: usize = 0;
const ALT: usize = 1;

/// Watches fixed-wing flight; says when assistance starts and whether it must hold. The angle
/// and height triggers have ArduPlane's hysteresis: active once true for Q_ASSIST_DELAY,
/// cleared once false for twice that (one timer each, counting the holding while inactive and
/// the clearing while active; 16 B in all, in the cruise side's SRAM budget).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AssistMonitor {
    /// Time the airspeed has been below the assist speed, s.
    low_s: f32,
    timer_s: [f32; 2],
    /// Bit `ANGLE`, bit `ALT`: that trigger is active.
    active: u8,
}

impl AssistMonitor {
    pub fn reset(&mut self) {
        *self = AssistMonitor::default();
    }

    /// An angle or height trigger is active: the assisted phase must not end yet.
    pub fn holding(&self) -> bool {
        self.active != 0
    }

    /// One step of trigger `k`'s hysteresis; true in the step it becomes active.
    fn hysteresis(&mut self, k: usize, trigger: bool, delay_s: f32, dt_s: f32) -> bool {
        let bit = 1u8 << k;
        let active = self.active & bit != 0;
        if trigger == active {
            // Holding while active, or clear while inactive: nothing counts.
            self.timer_s[k] = 0.0;
            return false;
        }
        self.timer_s[k] += dt_s;
        if !active && self.timer_s[k] >= delay_s {
            self.active |= bit;
            self.timer_s[k] = 0.0;
            return true;
        }
        if active && self.timer_s[k] >= 2.0 * delay_s {
            self.active &= !bit;
            self.timer_s[k] = 0.0;
        }
        false
    }

    /// One outer step of fixed-wing flight that may be assisted (FW or assisted, armed,
    /// flying, a mode with VTOL assistance). `Some` once per trigger: when it has held for
    /// Q_ASSIST_DELAY (several in one step: the first of airspeed, angle, height).
    pub fn update(&mut self, p: &Params, i: &AssistInput) -> Option<AssistTrigger> {
        let Some(v_assist) = assist_speed_m_s(p, i.stall_eas_m_s) else {
            self.reset();
            return None;
        };
        let delay = p.get(P::Q_ASSIST_DELAY);
        let dt = i.dt_s;
        let speed = if i.airspeed_m_s >= v_assist {
            self.low_s = 0.0;
            false
        } else {
            let was = self.low_s;
            self.low_s += dt;
            was < delay && self.low_s >= delay
        };

        let angle_max = p.get(P::Q_ASSIST_ANGLE);
        let (roll, pitch) = (i.roll_rad * RAD_TO_DEG, i.pitch_rad * RAD_TO_DEG);
        let outside = roll.abs() > p.get(P::ROLL_LIMIT_DEG) + ENVELOPE_MARGIN_DEG
            || pitch > p.get(P::PTCH_LIM_MAX_DEG) + ENVELOPE_MARGIN_DEG
            || pitch < p.get(P::PTCH_LIM_MIN_DEG) - ENVELOPE_MARGIN_DEG;
        let off_ref = (roll - i.roll_ref_rad * RAD_TO_DEG).abs() >= angle_max
            || (pitch - i.pitch_ref_rad * RAD_TO_DEG).abs() >= angle_max;
        let angle = self.hysteresis(ANGLE, angle_max > 0.0 && outside && off_ref, delay, dt);

        let alt_min = p.get(P::Q_ASSIST_ALT);
        let low = matches!(i.height_m, Some(h) if h < alt_min);
        let alt = self.hysteresis(ALT, alt_min > 0.0 && low, delay, dt);

        if speed {
            Some(AssistTrigger::Airspeed)
        } else if angle {
            Some(AssistTrigger::Angle)
        } else if alt {
            Some(AssistTrigger::Altitude)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::envelope::stall_eas_m_s;
    use crate::math::DEG_TO_RAD;

    const DT: f32 = 0.02;

    fn at_speed(v: f32) -> AssistInput {
        AssistInput {
            airspeed_m_s: v,
            height_m: Some(100.0),
            dt_s: DT,
            stall_eas_m_s: stall_eas_m_s(&Params::defaults()),
            ..Default::default()
        }
    }

    /// Steps over `secs`: how many starts of `which` there were.
    fn starts(
        m: &mut AssistMonitor,
        p: &Params,
        i: &AssistInput,
        secs: f32,
        which: AssistTrigger,
    ) -> usize {
        (0..(secs / DT).round() as usize).filter(|_| m.update(p, i) == Some(which)).count()
    }

    #[test]
    fn the_assist_speed_keeps_its_margin_over_the_stall() {
        let mut p = Params::defaults();
        let floor = ASSIST_STALL_MARGIN * stall_eas_m_s(&p);
        let v = assist_speed_m_s(&p, stall_eas_m_s(&p)).expect("on by default");
        assert!(v >= floor && v < crate::control::envelope::min_airspeed_m_s(&p), "{v}");
        p.set(P::Q_ASSIST_SPEED, 5.0).unwrap();
        assert_eq!(assist_speed_m_s(&p, stall_eas_m_s(&p)), Some(floor), "raised to the margin");
        for off in [0.0, -1.0] {
            p.set(P::Q_ASSIST_SPEED, off).unwrap();
            assert_eq!(assist_speed_m_s(&p, stall_eas_m_s(&p)), None);
        }
    }

    #[test]
    fn starts_once_after_the_delay_and_rearms_when_the_speed_is_back() {
        let p = Params::defaults();
        let v = assist_speed_m_s(&p, stall_eas_m_s(&p)).unwrap();
        let delay = p.get(P::Q_ASSIST_DELAY);
        let a = AssistTrigger::Airspeed;
        let mut m = AssistMonitor::default();
        assert_eq!(starts(&mut m, &p, &at_speed(v + 0.1), 5.0, a), 0, "fast enough");
        assert_eq!(starts(&mut m, &p, &at_speed(v - 0.1), delay - 0.1, a), 0, "not yet");
        assert_eq!(starts(&mut m, &p, &at_speed(v - 0.1), 0.2, a), 1, "after Q_ASSIST_DELAY");
        assert_eq!(starts(&mut m, &p, &at_speed(v - 0.1), 5.0, a), 0, "once");
        assert!(!m.holding(), "the airspeed ends its own assistance");
        // A dip shorter than the delay does nothing; a new low spell starts again.
        assert_eq!(starts(&mut m, &p, &at_speed(v + 1.0), 0.1, a), 0);
        assert_eq!(starts(&mut m, &p, &at_speed(v - 1.0), delay * 0.5, a), 0);
        assert_eq!(starts(&mut m, &p, &at_speed(v + 1.0), 0.1, a), 0);
        assert_eq!(starts(&mut m, &p, &at_speed(v - 1.0), delay + 0.1, a), 1);
    }

    #[test]
    fn the_angle_needs_both_the_envelope_and_the_error_and_holds_twice_the_delay() {
        let p = Params::defaults();
        let delay = p.get(P::Q_ASSIST_DELAY);
        let lim = p.get(P::ROLL_LIMIT_DEG) + ENVELOPE_MARGIN_DEG;
        let angle = p.get(P::Q_ASSIST_ANGLE);
        let rolled = |roll_deg: f32, ref_deg: f32| AssistInput {
            roll_rad: roll_deg * DEG_TO_RAD,
            roll_ref_rad: ref_deg * DEG_TO_RAD,
            ..at_speed(20.0)
        };
        let g = AssistTrigger::Angle;
        let mut m = AssistMonitor::default();
        // Past the envelope but near the reference (a commanded steep turn): no.
        assert_eq!(starts(&mut m, &p, &rolled(lim + 2.0, lim - 10.0), 5.0, g), 0);
        // Far off the reference inside the envelope (a roll reversal): no.
        assert_eq!(starts(&mut m, &p, &rolled(lim - 1.0, -lim), 5.0, g), 0);
        // Both: after the delay, once; holds until clear for twice the delay.
        let upset = rolled(lim + angle + 1.0, 0.0);
        assert_eq!(starts(&mut m, &p, &upset, delay - 0.1, g), 0);
        assert_eq!(starts(&mut m, &p, &upset, 0.2, g), 1);
        assert_eq!(starts(&mut m, &p, &upset, 3.0, g), 0);
        assert!(m.holding());
        assert_eq!(starts(&mut m, &p, &rolled(0.0, 0.0), 2.0 * delay - 0.1, g), 0);
        assert!(m.holding(), "a return shorter than the clear delay keeps it");
        assert_eq!(starts(&mut m, &p, &upset, 0.1, g), 0, "still the same assistance");
        assert_eq!(starts(&mut m, &p, &rolled(0.0, 0.0), 2.0 * delay + 0.1, g), 0);
        assert!(!m.holding(), "clear");
        // Pitch: past PTCH_LIM_MIN_DEG nose down and far off a level reference.
        let dive = AssistInput {
            pitch_rad: (p.get(P::PTCH_LIM_MIN_DEG) - angle - 1.0) * DEG_TO_RAD,
            ..at_speed(20.0)
        };
        assert_eq!(starts(&mut m, &p, &dive, delay + 0.1, g), 1);
    }

    #[test]
    fn the_height_trigger_is_off_at_zero_and_holds_while_low() {
        let mut p = Params::defaults();
        let delay = p.get(P::Q_ASSIST_DELAY);
        let at = |h: Option<f32>| AssistInput { height_m: h, ..at_speed(20.0) };
        let a = AssistTrigger::Altitude;
        let mut m = AssistMonitor::default();
        assert_eq!(p.get(P::Q_ASSIST_ALT), 0.0, "off by default (ArduPlane)");
        assert_eq!(starts(&mut m, &p, &at(Some(1.0)), 5.0, a), 0);
        p.set(P::Q_ASSIST_ALT, 30.0).unwrap();
        assert_eq!(starts(&mut m, &p, &at(None), 5.0, a), 0, "no home, no height");
        assert_eq!(starts(&mut m, &p, &at(Some(31.0)), 5.0, a), 0);
        assert_eq!(starts(&mut m, &p, &at(Some(29.0)), delay + 0.1, a), 1);
        assert_eq!(starts(&mut m, &p, &at(Some(29.0)), 10.0, a), 0);
        assert!(m.holding());
        assert_eq!(starts(&mut m, &p, &at(Some(31.0)), 2.0 * delay + 0.1, a), 0);
        assert!(!m.holding());
    }

    #[test]
    fn off_never_starts() {
        let mut p = Params::defaults();
        p.set(P::Q_ASSIST_ALT, 50.0).unwrap();
        p.set(P::Q_ASSIST_SPEED, -1.0).unwrap();
        let mut m = AssistMonitor::default();
        let i = AssistInput { roll_rad: 3.0, height_m: Some(0.0), ..at_speed(0.0) };
        assert!(!(0..1000).any(|_| m.update(&p, &i).is_some() || m.holding()));
    }
}
