//! Arming and disarming by rudder stick, as ArduPlane does it (ARMING_RUDDER): throttle at the
//! bottom and the rudder (yaw) stick held full right arms, full left disarms, each after a
//! hold time so that a stick brushed on the way cannot do either. One attempt per hold: the
//! stick has to leave the end before the next, so a refused arm (a failing pre-arm check)
//! does not repeat its texts ten times a second.

/// How far the yaw stick must be deflected, of full travel (ArduPlane: 4000 of 4500).
const END_DEFLECTION: f32 = 0.89;
/// Hold time in medium-task ticks (10 Hz): 3 s, ArduPlane's rudder-arm hold.
const HOLD_TICKS: u8 = 30;

/// `ARMING_RUDDER` values (ArduPlane numbering).
pub const RUDDER_DISABLED: f32 = 0.0;
pub const RUDDER_ARM_DISARM: f32 = 2.0;

/// What the held sticks ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StickRequest {
    Arm,
    Disarm,
}

/// The pilot's sticks as the gesture needs them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StickInput {
    /// Valid RC within the short failsafe timeout.
    pub rc_healthy: bool,
    pub throttle_low: bool,
    /// -1 (full left) .. 1 (full right).
    pub yaw: f32,
    /// ARMING_RUDDER: 0 off, 1 arm only, 2 arm and disarm.
    pub mode: f32,
}

/// The hold counter: one byte of state (the AVR's SRAM is tight).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StickArming {
    /// Ticks the current gesture has been held; `u8::MAX` once it has fired.
    held: u8,
    /// The gesture being held is a disarm (else an arm).
    disarm: bool,
}

impl StickArming {
    /// One medium-task tick. Returns a request once, when a gesture has been held long enough.
    pub fn update(&mut self, s: &StickInput) -> Option<StickRequest> {
        let gesture = if !s.rc_healthy || !s.throttle_low || s.mode <= RUDDER_DISABLED {
            None
        } else if s.yaw >= END_DEFLECTION {
            Some(false)
        } else if s.yaw <= -END_DEFLECTION && s.mode >= RUDDER_ARM_DISARM {
            Some(true)
        } else {
            None
        };
        let Some(disarm) = gesture else {
            *self = StickArming::default();
            return None;
        };
        if disarm != self.disarm {
            *self = StickArming { held: 0, disarm };
        }
        if self.held == u8::MAX {
            return None;
        }
        self.held += 1;
        if self.held < HOLD_TICKS {
            return None;
        }
        self.held = u8::MAX;
        Some(if disarm { StickRequest::Disarm } else { StickRequest::Arm })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(yaw: f32) -> StickInput {
        StickInput { rc_healthy: true, throttle_low: true, yaw, mode: RUDDER_ARM_DISARM }
    }

    fn ticks_until_request(
        a: &mut StickArming,
        s: &StickInput,
        max: u32,
    ) -> Option<(u32, StickRequest)> {
        (1..=max).find_map(|k| a.update(s).map(|r| (k, r)))
    }

    #[test]
    fn full_right_held_three_seconds_arms_once() {
        let mut a = StickArming::default();
        let r = ticks_until_request(&mut a, &input(1.0), 100);
        assert_eq!(r, Some((30, StickRequest::Arm)));
        // Held on: no second attempt until the stick leaves the end.
        assert_eq!(ticks_until_request(&mut a, &input(1.0), 100), None);
        a.update(&input(0.0));
        assert_eq!(ticks_until_request(&mut a, &input(1.0), 100), Some((30, StickRequest::Arm)));
    }

    #[test]
    fn a_short_or_partial_deflection_does_nothing() {
        let mut a = StickArming::default();
        for _ in 0..29 {
            assert_eq!(a.update(&input(1.0)), None);
        }
        assert_eq!(a.update(&input(0.5)), None, "released before the hold time");
        assert_eq!(ticks_until_request(&mut a, &input(0.8), 100), None, "not at the end");
    }

    #[test]
    fn throttle_up_rc_loss_or_disabled_block_it() {
        let mut a = StickArming::default();
        let up = StickInput { throttle_low: false, ..input(1.0) };
        assert_eq!(ticks_until_request(&mut a, &up, 100), None);
        let lost = StickInput { rc_healthy: false, ..input(1.0) };
        assert_eq!(ticks_until_request(&mut a, &lost, 100), None);
        let off = StickInput { mode: RUDDER_DISABLED, ..input(1.0) };
        assert_eq!(ticks_until_request(&mut a, &off, 100), None);
    }

    #[test]
    fn full_left_disarms_only_with_arm_disarm() {
        let mut a = StickArming::default();
        assert_eq!(
            ticks_until_request(&mut a, &input(-1.0), 100),
            Some((30, StickRequest::Disarm))
        );
        let arm_only = StickInput { mode: 1.0, ..input(-1.0) };
        let mut a = StickArming::default();
        assert_eq!(ticks_until_request(&mut a, &arm_only, 100), None);
    }

    #[test]
    fn switching_sides_restarts_the_hold() {
        let mut a = StickArming::default();
        for _ in 0..20 {
            a.update(&input(1.0));
        }
        assert_eq!(
            ticks_until_request(&mut a, &input(-1.0), 100),
            Some((30, StickRequest::Disarm))
        );
    }
}
