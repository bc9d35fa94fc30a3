//! MAV_CMD_DO_MOTOR_TEST as ArduPilot's QuadPlane serves it: with the vehicle disarmed, one
//! hover motor (or several in turn) spins at a given throttle for a given time, so the pilot
//! can check the order and the direction of rotation before the first flight (props off).
//!
//! Motors are numbered in ArduPilot's test order, clockwise seen from above starting at the
//! front right: 1 front right, 2 rear, 3 front left. The throttle is given as a percentage,
//! as a pulse width (over Q_M_PWM_MIN..Q_M_PWM_MAX) or as the pilot's throttle stick. A test
//! ends at its time, on arming, or when a new test replaces it.

use crate::params::{ParamId as P, Params};
use crate::types::actuators::{ActuatorCommands, FRONT_LEFT_MOTOR, FRONT_RIGHT_MOTOR, REAR_MOTOR};
use crate::types::time::Micros;

/// The hover motors in test order (1-based sequence numbers index this).
const TEST_ORDER: [usize; 3] = [FRONT_RIGHT_MOTOR, REAR_MOTOR, FRONT_LEFT_MOTOR];

/// Longest test of one motor, s (ArduPilot's limit).
pub const TIMEOUT_MAX_S: f32 = 600.0;

/// MOTOR_TEST_THROTTLE_TYPE.
pub mod throttle_type {
    pub const PERCENT: u8 = 0;
    pub const PWM: u8 = 1;
    pub const PILOT: u8 = 2;
}

/// The command's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorTestRequest {
    /// First motor, 1-based in test order.
    pub seq: f32,
    pub throttle_type: f32,
    pub value: f32,
    pub timeout_s: f32,
    /// Motors to test in turn from `seq` (0 and 1: one).
    pub count: f32,
}

/// Why a test was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotorTestError {
    Armed,
    NoSuchMotor,
    BadThrottle,
    BadTimeout,
}

impl core::fmt::Display for MotorTestError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use crate::flash_str;
        match self {
            MotorTestError::Armed => flash_str!("Motor test: disarm first").fmt(f),
            MotorTestError::NoSuchMotor => flash_str!("Motor test: motor 1-3 only").fmt(f),
            MotorTestError::BadThrottle => flash_str!("Motor test: throttle out of range").fmt(f),
            MotorTestError::BadTimeout => flash_str!("Motor test: timeout 0-600 s").fmt(f),
        }
    }
}

/// A running test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorTest {
    /// Index into `TEST_ORDER` of the motor spinning now.
    slot: u8,
    /// Motors still to come after this one.
    left: u8,
    throttle_type: u8,
    /// Throttle 0..1 (percent and PWM types).
    throttle: f32,
    step_us: u64,
    until: Micros,
}

impl MotorTest {
    /// A new test from `now`, checked as ArduPilot checks it.
    pub fn start(
        now: Micros,
        r: &MotorTestRequest,
        armed: bool,
        p: &Params,
    ) -> Result<Self, MotorTestError> {
        if armed {
            return Err(MotorTestError::Armed);
        }
        let n = TEST_ORDER.len() as f32;
        if !(r.seq >= 1.0 && r.seq <= n && r.seq == (r.seq as u8) as f32) {
            return Err(MotorTestError::NoSuchMotor);
        }
        if !(r.timeout_s > 0.0 && r.timeout_s <= TIMEOUT_MAX_S) {
            return Err(MotorTestError::BadTimeout);
        }
        let throttle_type = r.throttle_type as u8;
        let throttle = match throttle_type {
            _ if r.throttle_type != throttle_type as f32 => {
                return Err(MotorTestError::BadThrottle)
            }
            throttle_type::PERCENT if (0.0..=100.0).contains(&r.value) => r.value * 0.01,
            throttle_type::PWM => {
                let (lo, hi) = (p.get(P::Q_M_PWM_MIN), p.get(P::Q_M_PWM_MAX));
                if !(r.value >= lo && r.value <= hi && hi > lo) {
                    return Err(MotorTestError::BadThrottle);
                }
                (r.value - lo) / (hi - lo)
            }
            throttle_type::PILOT => 0.0,
            _ => return Err(MotorTestError::BadThrottle),
        };
        let slot = r.seq as u8 - 1;
        let count = if r.count.is_finite() { r.count.clamp(1.0, n) as u8 } else { 1 };
        let step_us = (r.timeout_s * 1e6) as u64;
        Ok(MotorTest {
            slot,
            left: count.min(TEST_ORDER.len() as u8 - slot) - 1,
            throttle_type,
            throttle,
            step_us,
            until: now.plus_us(step_us),
        })
    }

    /// Set the motor under test in `out` (the others stay as they are: at rest while
    /// disarmed); `pilot_throttle` is the stick, 0..1. `false` once the test has ended.
    pub fn apply(&mut self, now: Micros, pilot_throttle: f32, out: &mut ActuatorCommands) -> bool {
        while now >= self.until {
            if self.left == 0 {
                return false;
            }
            self.left -= 1;
            self.slot += 1;
            self.until = self.until.plus_us(self.step_us);
        }
        let t =
            if self.throttle_type == throttle_type::PILOT { pilot_throttle } else { self.throttle };
        out.0[TEST_ORDER[self.slot as usize]] = t.clamp(0.0, 1.0);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(seq: f32, kind: u8, value: f32, timeout_s: f32, count: f32) -> MotorTestRequest {
        MotorTestRequest { seq, throttle_type: kind as f32, value, timeout_s, count }
    }

    #[test]
    fn one_motor_spins_for_its_time_then_stops() {
        let p = Params::defaults();
        let mut t = MotorTest::start(Micros(0), &req(2.0, 0, 15.0, 2.0, 0.0), false, &p).unwrap();
        let mut out = ActuatorCommands::SAFE;
        assert!(t.apply(Micros(1_000_000), 0.0, &mut out));
        assert!((out.0[REAR_MOTOR] - 0.15).abs() < 1e-6, "motor 2 is the rear");
        assert_eq!(out.0[FRONT_RIGHT_MOTOR], ActuatorCommands::SAFE.0[FRONT_RIGHT_MOTOR]);
        let mut out = ActuatorCommands::SAFE;
        assert!(!t.apply(Micros(2_000_000), 0.0, &mut out));
    }

    #[test]
    fn a_sequence_runs_the_motors_in_test_order() {
        let p = Params::defaults();
        let r = req(1.0, throttle_type::PWM, 1200.0, 1.0, 3.0);
        let mut t = MotorTest::start(Micros(0), &r, false, &p).unwrap();
        let spinning = |t: &mut MotorTest, s: u64| {
            let mut out = ActuatorCommands::SAFE;
            t.apply(Micros(s * 1_000_000 + 500_000), 0.0, &mut out)
                .then(|| TEST_ORDER.iter().position(|&m| out.0[m] > 0.0).expect("one motor spins"))
        };
        assert_eq!(spinning(&mut t, 0), Some(0));
        assert_eq!(spinning(&mut t, 1), Some(1));
        assert_eq!(spinning(&mut t, 2), Some(2));
        assert_eq!(spinning(&mut t, 3), None);
        // 1200 us on the default 1000-2000 us range.
        let mut out = ActuatorCommands::SAFE;
        let mut t = MotorTest::start(Micros(0), &r, false, &p).unwrap();
        t.apply(Micros(0), 0.0, &mut out);
        assert!((out.0[FRONT_RIGHT_MOTOR] - 0.2).abs() < 1e-6);
    }

    #[test]
    fn bad_requests_are_refused_with_their_reason() {
        let p = Params::defaults();
        let start = |r: MotorTestRequest, armed: bool| MotorTest::start(Micros(0), &r, armed, &p);
        assert_eq!(start(req(1.0, 0, 10.0, 2.0, 1.0), true), Err(MotorTestError::Armed));
        assert_eq!(start(req(4.0, 0, 10.0, 2.0, 1.0), false), Err(MotorTestError::NoSuchMotor));
        assert_eq!(start(req(1.5, 0, 10.0, 2.0, 1.0), false), Err(MotorTestError::NoSuchMotor));
        assert_eq!(start(req(1.0, 0, 101.0, 2.0, 1.0), false), Err(MotorTestError::BadThrottle));
        assert_eq!(start(req(1.0, 1, 900.0, 2.0, 1.0), false), Err(MotorTestError::BadThrottle));
        assert_eq!(start(req(1.0, 3, 10.0, 2.0, 1.0), false), Err(MotorTestError::BadThrottle));
        assert_eq!(start(req(1.0, 0, f32::NAN, 2.0, 1.0), false), Err(MotorTestError::BadThrottle));
        assert_eq!(start(req(1.0, 0, 10.0, 0.0, 1.0), false), Err(MotorTestError::BadTimeout));
        assert_eq!(start(req(1.0, 0, 10.0, 601.0, 1.0), false), Err(MotorTestError::BadTimeout));
        // A sequence never runs past the last motor.
        let mut t = start(req(3.0, 0, 10.0, 1.0, 3.0), false).unwrap();
        let mut out = ActuatorCommands::SAFE;
        assert!(!t.apply(Micros(1_000_000), 0.0, &mut out));
    }

    #[test]
    fn pilot_throttle_follows_the_stick() {
        let p = Params::defaults();
        let mut t =
            MotorTest::start(Micros(0), &req(3.0, throttle_type::PILOT, 0.0, 5.0, 1.0), false, &p)
                .unwrap();
        let mut out = ActuatorCommands::SAFE;
        t.apply(Micros(10), 0.3, &mut out);
        assert!((out.0[FRONT_LEFT_MOTOR] - 0.3).abs() < 1e-6);
    }
}
