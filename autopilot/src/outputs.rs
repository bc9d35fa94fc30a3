//! The APM 2.5's eight outputs: which actuator each drives, and the pulse width each gets
//! for a command. The board's output driver sets these pulses; every shell reports the pulses
//! it drives back to the core (`Autopilot::set_output_pulses_us`), so SERVO_OUTPUT_RAW and
//! the log's RCOU show OUT1-8 as a ground station expects, after the SERVOn ranges.
//!
//! Motors get Q_M_PWM_MIN..Q_M_PWM_MAX over throttle 0..1 and Q_M_PWM_MIN whenever the vehicle
//! is disarmed, whatever the command. Servos get SERVOn_TRIM at 0 and SERVOn_MIN / SERVOn_MAX
//! at -1 / +1 (each side scaled on its own, as ArduPilot does); a servo mounted the other way
//! round is reversed by giving it MIN above MAX. The front tilt servo's command is 0..1
//! (rotors up .. fully forward) and spans MIN..MAX. Commands are clamped to their range first
//! (a NaN command reads as neutral), pulses to [`PULSE_MIN_US`]..=[`PULSE_MAX_US`] last.

use crate::actuators::{
    ActuatorCommands, AILERON, ELEVATOR, FRONT_LEFT_MOTOR, FRONT_RIGHT_MOTOR, FRONT_TILT,
    REAR_MOTOR, REAR_TILT, RUDDER,
};
use crate::params::{ParamId as P, Params};

/// No pulse outside these, whatever the parameters say.
pub const PULSE_MIN_US: u16 = 800;
pub const PULSE_MAX_US: u16 = 2200;

/// How an output turns its command into a pulse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    /// An ESC: throttle 0..1, minimum when disarmed; 490 Hz.
    Motor,
    /// A servo commanded -1..1 around its trim; 50 Hz.
    Servo,
    /// A servo commanded 0..1 from MIN to MAX; 50 Hz.
    ServoUnipolar,
}

/// One of the board's outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Output {
    /// Index into [`ActuatorCommands`].
    pub actuator: usize,
    pub drive: Drive,
}

/// Outputs 1..8 in order (index 0 is OUT1). The motors sit together on OUT3-5 because those
/// share Timer4, which alone runs at the ESC rate; the servos are on the 50 Hz timers (Timer1:
/// OUT1-2, Timer3: OUT6-8). See BOARD.md.
pub const OUTPUTS: [Output; 8] = [
    Output { actuator: AILERON, drive: Drive::Servo },
    Output { actuator: ELEVATOR, drive: Drive::Servo },
    Output { actuator: FRONT_RIGHT_MOTOR, drive: Drive::Motor },
    Output { actuator: FRONT_LEFT_MOTOR, drive: Drive::Motor },
    Output { actuator: REAR_MOTOR, drive: Drive::Motor },
    Output { actuator: RUDDER, drive: Drive::Servo },
    Output { actuator: FRONT_TILT, drive: Drive::ServoUnipolar },
    Output { actuator: REAR_TILT, drive: Drive::Servo },
];

/// A servo's pulse widths at -1 (or 0 for a unipolar servo), 0 and +1, us.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ServoRange {
    pub min_us: u16,
    pub trim_us: u16,
    pub max_us: u16,
}

/// Pulse ranges for all outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ranges {
    pub motor_min_us: u16,
    pub motor_max_us: u16,
    /// Per output (index 0 = OUT1); motor outputs ignore theirs.
    pub servo: [ServoRange; 8],
}

/// The range a motor output carries in [`Ranges`] (unused).
const NO_SERVO: ServoRange = ServoRange { min_us: 1500, trim_us: 1500, max_us: 1500 };

impl Ranges {
    /// The pulse ranges the parameter table gives (Q_M_PWM_*, SERVOn_*).
    pub fn from_params(p: &Params) -> Ranges {
        let us = |id: P| p.get(id) as u16;
        let servo = |min: P, trim: P, max: P| ServoRange {
            min_us: us(min),
            trim_us: us(trim),
            max_us: us(max),
        };
        let unipolar =
            |min: P, max: P| ServoRange { min_us: us(min), trim_us: us(min), max_us: us(max) };
        Ranges {
            motor_min_us: us(P::Q_M_PWM_MIN),
            motor_max_us: us(P::Q_M_PWM_MAX),
            servo: [
                servo(P::SERVO1_MIN, P::SERVO1_TRIM, P::SERVO1_MAX),
                servo(P::SERVO2_MIN, P::SERVO2_TRIM, P::SERVO2_MAX),
                NO_SERVO,
                NO_SERVO,
                NO_SERVO,
                servo(P::SERVO6_MIN, P::SERVO6_TRIM, P::SERVO6_MAX),
                unipolar(P::SERVO7_MIN, P::SERVO7_MAX),
                servo(P::SERVO8_MIN, P::SERVO8_TRIM, P::SERVO8_MAX),
            ],
        }
    }
}

/// A command in Q15 (32768 = 1.0) clamped to `lo..=hi`; NaN reads as 0 (Rust's float to
/// integer conversion saturates and maps NaN to 0). One float multiply and conversion per
/// output, the rest in integers: soft float costs about 100-500 cycles an operation on the
/// AVR, and this runs for the outputs every fast-loop step.
fn q15(v: f32, lo: i32, hi: i32) -> i32 {
    ((v * 32768.0) as i32).clamp(lo, hi)
}

const Q_ONE: i32 = 1 << 15;

/// `base_us + q * span_us` (q in Q15), rounded, within the hard pulse limits.
fn scaled(base_us: u16, span_us: i32, q: i32) -> u16 {
    // |q| <= 2^15 and |span| < 2^12: the product fits an i32.
    let us = i32::from(base_us) + ((q * span_us + (1 << 14)) >> 15);
    us.clamp(i32::from(PULSE_MIN_US), i32::from(PULSE_MAX_US)) as u16
}

/// Servo pulse for a command in -1..1.
pub fn servo_us(v: f32, r: ServoRange) -> u16 {
    let q = q15(v, -Q_ONE, Q_ONE);
    let (min, trim, max) = (i32::from(r.min_us), i32::from(r.trim_us), i32::from(r.max_us));
    let side = if q >= 0 { max - trim } else { trim - min };
    scaled(r.trim_us, side, q)
}

/// Servo pulse for a command in 0..1.
pub fn servo_unipolar_us(v: f32, r: ServoRange) -> u16 {
    scaled(r.min_us, i32::from(r.max_us) - i32::from(r.min_us), q15(v, 0, Q_ONE))
}

/// ESC pulse for a throttle in 0..1.
pub fn motor_us(throttle: f32, armed: bool, min_us: u16, max_us: u16) -> u16 {
    let q = if armed { q15(throttle, 0, Q_ONE) } else { 0 };
    scaled(min_us, i32::from(max_us) - i32::from(min_us), q)
}

/// Pulse width (us) of output `i` (0 = OUT1; below 8).
pub fn pulse_us(i: usize, cmd: &ActuatorCommands, armed: bool, r: &Ranges) -> u16 {
    let out = OUTPUTS[i];
    let v = cmd.0[out.actuator];
    match out.drive {
        Drive::Motor => motor_us(v, armed, r.motor_min_us, r.motor_max_us),
        Drive::Servo => servo_us(v, r.servo[i]),
        Drive::ServoUnipolar => servo_unipolar_us(v, r.servo[i]),
    }
}

/// Pulse widths (us) for outputs 1..8.
pub fn pulses_us(cmd: &ActuatorCommands, armed: bool, r: &Ranges) -> [u16; 8] {
    core::array::from_fn(|i| pulse_us(i, cmd, armed, r))
}

/// The outputs that drive ESCs (OUT3-5, Timer4).
pub const MOTOR_OUTPUTS: core::ops::Range<usize> = 2..5;

/// The pulses that are safe with no command: motors at their minimum, servos at trim (the
/// front tilt at MIN, rotors up). Used at boot and on a panic.
pub fn safe_pulses_us(r: &Ranges) -> [u16; 8] {
    pulses_us(&ActuatorCommands::SAFE, false, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuators::CHANNELS;

    const STD: ServoRange = ServoRange { min_us: 1100, trim_us: 1500, max_us: 1900 };

    fn ranges() -> Ranges {
        Ranges { motor_min_us: 1000, motor_max_us: 2000, servo: [STD; 8] }
    }

    #[test]
    fn every_actuator_has_exactly_one_output() {
        let mut seen = [0; CHANNELS];
        for o in OUTPUTS {
            seen[o.actuator] += 1;
        }
        assert_eq!(seen, [1; CHANNELS]);
        let motors: usize =
            OUTPUTS[MOTOR_OUTPUTS].iter().filter(|o| o.drive == Drive::Motor).count();
        assert_eq!(motors, 3, "the motors must share Timer4 (OUT3-5)");
        assert!(OUTPUTS.iter().filter(|o| o.drive == Drive::Motor).count() == 3);
    }

    #[test]
    fn servo_sides_scale_separately_and_reverse_with_swapped_limits() {
        let r = ServoRange { min_us: 1000, trim_us: 1400, max_us: 2000 };
        assert_eq!(servo_us(0.0, r), 1400);
        assert_eq!(servo_us(1.0, r), 2000);
        assert_eq!(servo_us(-1.0, r), 1000);
        assert_eq!(servo_us(0.5, r), 1700);
        assert_eq!(servo_us(-0.5, r), 1200);
        let rev = ServoRange { min_us: 2000, trim_us: 1500, max_us: 1000 };
        assert_eq!(servo_us(1.0, rev), 1000);
        assert_eq!(servo_us(-1.0, rev), 2000);
    }

    #[test]
    fn integer_scaling_matches_the_exact_pulse_within_a_microsecond() {
        let r = ServoRange { min_us: 900, trim_us: 1520, max_us: 2100 };
        for i in -1000..=1000 {
            let v = i as f32 / 1000.0;
            let trim = f32::from(r.trim_us);
            let side =
                if v >= 0.0 { f32::from(r.max_us) - trim } else { trim - f32::from(r.min_us) };
            let exact = trim + v * side;
            assert!((f32::from(servo_us(v, r)) - exact).abs() <= 1.0, "{v}: {}", servo_us(v, r));
            let t = (v + 1.0) / 2.0;
            let exact = 1000.0 + t * 1000.0;
            assert!((f32::from(motor_us(t, true, 1000, 2000)) - exact).abs() <= 1.0, "{t}");
        }
    }

    #[test]
    fn commands_saturate_and_nan_is_neutral() {
        assert_eq!(servo_us(3.0, STD), 1900);
        assert_eq!(servo_us(-7.0, STD), 1100);
        assert_eq!(servo_us(f32::NAN, STD), 1500);
        assert_eq!(servo_unipolar_us(1.5, STD), 1900);
        assert_eq!(servo_unipolar_us(f32::NAN, STD), 1100);
        assert_eq!(motor_us(2.0, true, 1000, 2000), 2000);
        assert_eq!(motor_us(f32::NAN, true, 1000, 2000), 1000);
        // Parameters cannot push a pulse past the hard limits.
        assert_eq!(motor_us(1.0, true, 1000, 2600), PULSE_MAX_US);
    }

    #[test]
    fn motors_are_at_minimum_while_disarmed() {
        let cmd = ActuatorCommands([0.8; CHANNELS]);
        let p = pulses_us(&cmd, false, &ranges());
        assert_eq!(&p[2..5], &[1000, 1000, 1000]);
        let p = pulses_us(&cmd, true, &ranges());
        assert_eq!(&p[2..5], &[1800, 1800, 1800]);
        // Servos follow their command armed or not.
        assert_eq!(p[0], 1820);
    }

    #[test]
    fn the_channel_map_routes_each_command() {
        let mut cmd = ActuatorCommands::SAFE;
        cmd.0[AILERON] = 1.0;
        cmd.0[ELEVATOR] = -1.0;
        cmd.0[FRONT_RIGHT_MOTOR] = 0.1;
        cmd.0[FRONT_LEFT_MOTOR] = 0.2;
        cmd.0[REAR_MOTOR] = 0.3;
        cmd.0[RUDDER] = 0.5;
        cmd.0[FRONT_TILT] = 1.0;
        cmd.0[REAR_TILT] = -0.5;
        let p = pulses_us(&cmd, true, &ranges());
        assert_eq!(p, [1900, 1100, 1100, 1200, 1300, 1700, 1900, 1300]);
        assert_eq!(safe_pulses_us(&ranges()), [1500, 1500, 1000, 1000, 1000, 1500, 1100, 1500]);
    }
}
