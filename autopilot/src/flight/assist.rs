//! Q-assist (ArduPlane's Q_ASSIST_SPEED): in fixed-wing flight, the VTOL rotors come back to
//! help when the airspeed stays below the assist speed for Q_ASSIST_DELAY, before the wing
//! stalls. On this tilt-rotor the help is the forward transition's assisted phase: the front
//! rotors tilt up to Q_TILT_MAX, the hover loops hold the attitude and the height, and the
//! tilted thrust brings the airspeed back; at AIRSPEED_MIN the transition completes as any
//! forward transition does (`control::transition`), so assistance ends 1.5 m/s EAS (the
//! defaults) above where it started and cannot chatter.
//!
//! The assist speed is an equivalent airspeed, raised to [`ASSIST_STALL_MARGIN`] x the stall
//! speed when set lower: the rotors need about 1.25 s of tilt before the hover weight comes in
//! (90 to Q_TRANS_W1_DEG at Q_TILT_RATE_DN), which at the glide's 1 m/s2 of deceleration is
//! about 1.3 m/s of margin. Q_ASSIST_SPEED <= 0 turns it off (ArduPlane: 0 warns at arming,
//! -1 disables on purpose).

use crate::control::envelope::stall_eas_m_s;
use crate::params::{ParamId as P, Params};

/// Least ratio of the assist speed to the stall speed (see the module comment).
pub const ASSIST_STALL_MARGIN: f32 = 1.1;

/// The assist speed in force, equivalent airspeed, m/s; `None` when assistance is off.
pub fn assist_speed_m_s(p: &Params) -> Option<f32> {
    let set = p.get(P::Q_ASSIST_SPEED);
    (set > 0.0).then(|| set.max(ASSIST_STALL_MARGIN * stall_eas_m_s(p)))
}

/// Watches the airspeed in fixed-wing flight; says when assistance starts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AssistMonitor {
    /// Time the airspeed has been below the assist speed, s.
    low_s: f32,
}

impl AssistMonitor {
    pub fn reset(&mut self) {
        self.low_s = 0.0;
    }

    /// One outer step of fixed-wing flight that may be assisted (FW state, armed, flying, a
    /// mode with VTOL assistance) at equivalent airspeed `airspeed_m_s`. True once: when the
    /// airspeed has been low for Q_ASSIST_DELAY.
    pub fn update(&mut self, p: &Params, airspeed_m_s: &f32, dt_s: &f32) -> bool {
        let Some(v_assist) = assist_speed_m_s(p) else {
            self.low_s = 0.0;
            return false;
        };
        if *airspeed_m_s >= v_assist {
            self.low_s = 0.0;
            return false;
        }
        let was = self.low_s;
        self.low_s += *dt_s;
        let delay = p.get(P::Q_ASSIST_DELAY);
        was < delay && self.low_s >= delay
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_assist_speed_keeps_its_margin_over_the_stall() {
        let mut p = Params::defaults();
        let floor = ASSIST_STALL_MARGIN * stall_eas_m_s(&p);
        let v = assist_speed_m_s(&p).expect("on by default");
        assert!(v >= floor && v < crate::control::envelope::min_airspeed_m_s(&p), "{v}");
        p.set(P::Q_ASSIST_SPEED, 5.0).unwrap();
        assert_eq!(assist_speed_m_s(&p), Some(floor), "raised to the margin");
        for off in [0.0, -1.0] {
            p.set(P::Q_ASSIST_SPEED, off).unwrap();
            assert_eq!(assist_speed_m_s(&p), None);
        }
    }

    #[test]
    fn starts_once_after_the_delay_and_rearms_when_the_speed_is_back() {
        let p = Params::defaults();
        let v = assist_speed_m_s(&p).unwrap();
        let delay = p.get(P::Q_ASSIST_DELAY);
        let dt = 0.02;
        let steps = |m: &mut AssistMonitor, speed: f32, secs: f32| {
            (0..(secs / dt).round() as usize).filter(|_| m.update(&p, &speed, &dt)).count()
        };
        let mut m = AssistMonitor::default();
        assert_eq!(steps(&mut m, v + 0.1, 5.0), 0, "fast enough");
        assert_eq!(steps(&mut m, v - 0.1, delay - 0.1), 0, "not yet");
        assert_eq!(steps(&mut m, v - 0.1, 0.2), 1, "after Q_ASSIST_DELAY");
        assert_eq!(steps(&mut m, v - 0.1, 5.0), 0, "once");
        // A dip shorter than the delay does nothing; a new low spell starts again.
        assert_eq!(steps(&mut m, v + 1.0, 0.1), 0);
        assert_eq!(steps(&mut m, v - 1.0, delay * 0.5), 0);
        assert_eq!(steps(&mut m, v + 1.0, 0.1), 0);
        assert_eq!(steps(&mut m, v - 1.0, delay + 0.1), 1);
    }

    #[test]
    fn off_never_starts() {
        let mut p = Params::defaults();
        p.set(P::Q_ASSIST_SPEED, -1.0).unwrap();
        let mut m = AssistMonitor::default();
        assert!(!(0..1000).any(|_| m.update(&p, &0.0, &0.02)));
    }
}
