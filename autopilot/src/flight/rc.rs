//! Pilot input from RC channels (ArduPilot mapping: 1 roll, 2 pitch, 3 throttle, 4 yaw) and RC
//! loss detection. Without any RC the sticks read neutral and the throttle centre (hold).

use crate::math::rc_to_unit;
use crate::params::{ParamId as P, Params};
use crate::types::sensors::RcInput;
use crate::types::time::Micros;

/// Normalised sticks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sticks {
    /// -1..1, right positive.
    pub roll: f32,
    /// -1..1, pulled back (nose up) positive: PWM high = nose up, as ArduPilot.
    pub pitch: f32,
    /// 0..1.
    pub throttle: f32,
    /// -1..1, yaw right positive.
    pub yaw: f32,
    /// Throttle as a climb demand about the centre, -1..1 with dead zone.
    pub climb: f32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RcState {
    last: RcInput,
    last_valid_at: Option<Micros>,
    pub short_failsafe: bool,
    pub long_failsafe: bool,
}

impl RcState {
    pub fn handle(&mut self, now: Micros, rc: &RcInput, p: &Params) {
        // Receiver-side failsafe: the throttle pulse drops below THR_FS_VALUE.
        let valid = rc.count >= 4 && rc.channels_us[2] as f32 >= p.get(P::THR_FS_VALUE);
        if valid {
            self.last = *rc;
            self.last_valid_at = Some(now);
        }
    }

    /// The last valid RC input (gcs-core: RC_CHANNELS telemetry).
    pub fn last_input(&self) -> Option<RcInput> {
        self.last_valid_at.map(|_| self.last)
    }

    /// Ever had valid RC.
    pub fn seen(&self) -> bool {
        self.last_valid_at.is_some()
    }

    /// Valid RC within the short failsafe timeout.
    pub fn healthy(&self, now: Micros, p: &Params) -> bool {
        self.healthy_within(now, p.get(P::FS_SHORT_TIMEOUT))
    }

    pub fn healthy_within(&self, now: Micros, timeout_s: f32) -> bool {
        self.last_valid_at.is_some_and(|t| now.secs_since(t) < timeout_s)
    }

    /// Update the failsafe flags; returns true on the rising edge of the long failsafe.
    pub fn check_failsafe(&mut self, now: Micros, p: &Params) -> bool {
        let Some(t) = self.last_valid_at else {
            self.short_failsafe = false;
            self.long_failsafe = false;
            return false;
        };
        let lost_s = now.secs_since(t);
        self.short_failsafe = lost_s >= p.get(P::FS_SHORT_TIMEOUT);
        let was = self.long_failsafe;
        self.long_failsafe = lost_s >= p.get(P::FS_LONG_TIMEOUT);
        self.long_failsafe && !was
    }

    /// Sticks now: neutral (throttle centre) without healthy RC.
    pub fn sticks(&self, now: Micros, p: &Params) -> Sticks {
        if !self.healthy(now, p) {
            return Sticks { throttle: 0.5, ..Sticks::default() };
        }
        let dz = p.get(P::RC_DEADZONE);
        let c = &self.last.channels_us;
        let throttle = ((c[2] as f32 - 1000.0) / 1000.0).clamp(0.0, 1.0);
        Sticks {
            roll: rc_to_unit(c[0], dz),
            pitch: rc_to_unit(c[1], dz),
            throttle,
            yaw: rc_to_unit(c[3], dz),
            climb: rc_to_unit(c[2], dz),
        }
    }

    /// Throttle stick at the bottom (pre-arm, auto-disarm), or no healthy RC at all.
    pub fn throttle_low(&self, now: Micros, fs_short_s: f32) -> bool {
        !self.healthy_within(now, fs_short_s) || self.last.channels_us[2] < 1100
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rc(ch: [u16; 4]) -> RcInput {
        let mut r = RcInput { count: 8, ..RcInput::default() };
        r.channels_us[..4].copy_from_slice(&ch);
        r
    }

    #[test]
    fn sticks_failsafe_and_neutral_without_rc() {
        let p = Params::defaults();
        let mut s = RcState::default();
        assert_eq!(s.sticks(Micros(0), &p).throttle, 0.5);
        s.handle(Micros(0), &rc([2000, 1000, 1000, 1500]), &p);
        let st = s.sticks(Micros(10), &p);
        assert_eq!((st.roll, st.pitch, st.throttle, st.climb), (1.0, -1.0, 0.0, -1.0));
        assert!(s.throttle_low(Micros(10), 1.5));
        // Receiver failsafe value is ignored, then the link times out.
        s.handle(Micros(100_000), &rc([1500, 1500, 900, 1500]), &p);
        assert!(!s.check_failsafe(Micros(1_000_000), &p));
        assert!(!s.short_failsafe);
        s.check_failsafe(Micros(2_000_000), &p);
        assert!(s.short_failsafe && !s.long_failsafe);
        assert!(s.check_failsafe(Micros(5_100_000), &p));
        assert!(!s.check_failsafe(Micros(5_200_000), &p), "edge only once");
    }
}
