//! How the APM 2.5 connects its chips to the ATmega2560, and how the PacFlyer is rigged to its
//! outputs: the simulator's side of `firmware/BOARD.md` (keep the two in step).

use crate::chip::CompareUnit;
use pacflyer_autopilot::actuators;

/// An ATmega2560 pin: port letter and bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pin(pub char, pub u8);

/// MPU-6000 chip select (SPI0), low active.
pub const MPU_CS: Pin = Pin('B', 0);
/// MPU-6000 INT (data ready) into INT6.
pub const MPU_INT: Pin = Pin('E', 6);
/// MS5611 chip select (SPI0), low active.
pub const BARO_CS: Pin = Pin('G', 1);
/// The 32U2's PPM sum into ICP5.
pub const PPM_IN: Pin = Pin('L', 1);
/// HMC5883L's 7-bit TWI address.
pub const MAG_TWI_ADDRESS: u8 = 0x1E;
pub const TELEMETRY_UART: u8 = 0;
pub const GPS_UART: u8 = 1;
pub const ADC_AIRSPEED: u8 = 0;
pub const ADC_BATTERY_CURRENT: u8 = 12;
pub const ADC_BATTERY_VOLTAGE: u8 = 13;

/// What hangs on an output, as a servo or ESC turns a pulse into its command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rig {
    /// ESC calibrated to 1000..2000 us: throttle 0..1; no signal: motor off.
    Esc,
    /// Servo centred at 1500 us, full travel at +-500 us: -1..1; no signal: holds.
    Servo,
    /// The front tilt servo: 1000 us rotors up (0) .. 2000 us fully forward (1).
    TiltServo,
}

/// Output pins OUT1..OUT8, the compare unit whose OCnx function each pin has, and the
/// actuator (index into the core's and the plant's command order,
/// `pacflyer_autopilot::actuators`) on each.
pub const OUTPUTS: [(Pin, CompareUnit, usize, Rig); 8] = [
    (Pin('B', 6), OC1B, actuators::AILERON, Rig::Servo),
    (Pin('B', 5), OC1A, actuators::ELEVATOR, Rig::Servo),
    (Pin('H', 5), OC4C, actuators::FRONT_RIGHT_MOTOR, Rig::Esc),
    (Pin('H', 4), OC4B, actuators::FRONT_LEFT_MOTOR, Rig::Esc),
    (Pin('H', 3), OC4A, actuators::REAR_MOTOR, Rig::Esc),
    (Pin('E', 5), OC3C, actuators::RUDDER, Rig::Servo),
    (Pin('E', 4), OC3B, actuators::FRONT_TILT, Rig::TiltServo),
    (Pin('E', 3), OC3A, actuators::REAR_TILT, Rig::Servo),
];

/// The ATmega2560's TCCRnA data addresses (datasheet, register summary).
const TCCR1A: u16 = 0x80;
const TCCR3A: u16 = 0x90;
const TCCR4A: u16 = 0xA0;
const OC1A: CompareUnit = CompareUnit { timer: '1', unit: 0, tccra: TCCR1A };
const OC1B: CompareUnit = CompareUnit { timer: '1', unit: 1, tccra: TCCR1A };
const OC3A: CompareUnit = CompareUnit { timer: '3', unit: 0, tccra: TCCR3A };
const OC3B: CompareUnit = CompareUnit { timer: '3', unit: 1, tccra: TCCR3A };
const OC3C: CompareUnit = CompareUnit { timer: '3', unit: 2, tccra: TCCR3A };
const OC4A: CompareUnit = CompareUnit { timer: '4', unit: 0, tccra: TCCR4A };
const OC4B: CompareUnit = CompareUnit { timer: '4', unit: 1, tccra: TCCR4A };
const OC4C: CompareUnit = CompareUnit { timer: '4', unit: 2, tccra: TCCR4A };

impl Rig {
    /// The command this actuator follows for a pulse of `width_us` (`None`: no signal).
    /// `held` is the last command, which a servo keeps without signal.
    pub fn command(self, width_us: Option<f64>, held: f32) -> f32 {
        match (self, width_us) {
            (Rig::Esc, None) => 0.0,
            (_, None) => held,
            (Rig::Esc | Rig::TiltServo, Some(w)) => ((w - 1000.0) / 1000.0).clamp(0.0, 1.0) as f32,
            (Rig::Servo, Some(w)) => ((w - 1500.0) / 500.0).clamp(-1.0, 1.0) as f32,
        }
    }
}

/// Body FRD to the MPU-6000's axes (mounted rotated: body x = chip y, body y = chip x,
/// body z = -chip z).
pub fn body_to_mpu(v: [f64; 3]) -> [f64; 3] {
    [v[1], v[0], -v[2]]
}

/// Body FRD to the HMC5883L's axes (body x = -X, body y = Y, body z = -Z).
pub fn body_to_hmc(v: [f64; 3]) -> [f64; 3] {
    [-v[0], v[1], -v[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_actuator_is_on_one_output() {
        let mut seen: Vec<usize> = OUTPUTS.iter().map(|o| o.2).collect();
        seen.sort_unstable();
        assert_eq!(seen, (0..actuators::CHANNELS).collect::<Vec<_>>());
    }

    #[test]
    fn rigging() {
        assert_eq!(Rig::Esc.command(Some(1000.0), 0.5), 0.0);
        assert_eq!(Rig::Esc.command(Some(1750.0), 0.5), 0.75);
        assert_eq!(Rig::Esc.command(None, 0.5), 0.0);
        assert_eq!(Rig::Servo.command(Some(1250.0), 0.0), -0.5);
        assert_eq!(Rig::Servo.command(None, 0.3), 0.3);
        assert_eq!(Rig::TiltServo.command(Some(2100.0), 0.0), 1.0);
    }

    #[test]
    fn at_rest_the_mpu_z_axis_reads_plus_one_g() {
        assert_eq!(body_to_mpu([0.0, 0.0, -9.8]), [0.0, 0.0, 9.8]);
        assert_eq!(body_to_mpu([1.0, 2.0, 0.0]), [2.0, 1.0, -0.0]);
    }
}
