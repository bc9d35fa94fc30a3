//! The APM 2.5's analog inputs: ADC counts (10 bit, 5 V AVcc reference) to the airspeed
//! sensor's differential pressure and the power module's battery voltage and current.

use pacflyer_autopilot::sensors::{BatterySample, BATTERY_MAX_CELLS};

/// ADC reference (AVcc) and full scale.
pub const VREF_V: f32 = 5.0;
pub const FULL_SCALE: f32 = 1024.0;
/// MPXV7002DP at 5 V supply: 1 V per kPa (datasheet transfer function
/// Vout = Vs x (0.2 x P/kPa + 0.5)), 2.5 V at zero.
pub const AIRSPEED_PA_PER_V: f32 = 1000.0;
/// A boot-time zero outside 2.5 V +- this is not believed (wind on the pitot, no sensor).
pub const AIRSPEED_OFFSET_TOLERANCE_V: f32 = 0.5;

pub fn volts(adc: u16) -> f32 {
    f32::from(adc) * (VREF_V / FULL_SCALE)
}

/// Differential pressure (Pa) from the sensor voltage and its zero-airspeed voltage.
pub fn airspeed_pressure_pa(v: f32, offset_v: f32) -> f32 {
    (v - offset_v) * AIRSPEED_PA_PER_V
}

/// The power module's sample: voltage through its divider (`volt_mult`, 10.1 for the 3DR
/// module) and current from its sensor (`amp_per_volt`, 17.0 A/V, after `amp_offset_v`).
pub fn battery(
    volt_adc: u16,
    curr_adc: u16,
    volt_mult: f32,
    amp_per_volt: f32,
    amp_offset_v: f32,
) -> BatterySample {
    BatterySample {
        voltage_v: volts(volt_adc) * volt_mult,
        current_a: Some((volts(curr_adc) - amp_offset_v) * amp_per_volt),
        cells_mv: [0; BATTERY_MAX_CELLS],
    }
}

/// The airspeed sensor's zero, averaged over the first samples after boot (the aircraft is
/// on the ground with the pitot covered or in still air, as for ArduPilot's calibration).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ZeroCalibration {
    sum_v: f32,
    n: u16,
}

/// What a finished calibration found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Zero {
    /// Still averaging.
    Pending,
    /// A plausible zero, volts.
    Found(f32),
    /// The mean (volts) is too far from 2.5 V to be a zero: keep the stored one.
    Implausible(f32),
}

impl ZeroCalibration {
    pub const fn new() -> Self {
        ZeroCalibration { sum_v: 0.0, n: 0 }
    }

    /// Add a sample; the result once `samples` have been averaged (then it stays there).
    pub fn add(&mut self, v: f32, samples: u16) -> Zero {
        if self.n >= samples {
            return Zero::Pending;
        }
        self.sum_v += v;
        self.n += 1;
        if self.n < samples {
            return Zero::Pending;
        }
        let mean = self.sum_v / f32::from(self.n);
        if (mean - VREF_V / 2.0).abs() <= AIRSPEED_OFFSET_TOLERANCE_V {
            Zero::Found(mean)
        } else {
            Zero::Implausible(mean)
        }
    }

    pub fn done(&self, samples: u16) -> bool {
        self.n >= samples
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_to_volts_to_pascal() {
        assert_eq!(volts(512), 2.5);
        assert!((airspeed_pressure_pa(volts(612), 2.5) - 488.28125).abs() < 1e-3);
        assert!(airspeed_pressure_pa(2.4, 2.5) < 0.0);
    }

    #[test]
    fn power_module_scaling() {
        // 1.5 V on the voltage pin x 10.1 = 15.15 V; 1 V on the current pin x 17 = 17 A.
        let s = battery(307, 205, 10.1, 17.0, 0.0);
        assert!((s.voltage_v - 307.0 * 5.0 / 1024.0 * 10.1).abs() < 1e-4);
        assert!((s.current_a.unwrap() - 205.0 * 5.0 / 1024.0 * 17.0).abs() < 1e-4);
        let s = battery(0, 10, 10.1, 17.0, 10.0 * 5.0 / 1024.0);
        assert!(s.current_a.unwrap().abs() < 1e-4);
    }

    #[test]
    fn zero_calibration_averages_then_judges() {
        let mut z = ZeroCalibration::new();
        assert_eq!(z.add(2.45, 3), Zero::Pending);
        assert_eq!(z.add(2.55, 3), Zero::Pending);
        assert!(matches!(z.add(2.5, 3), Zero::Found(v) if (v - 2.5).abs() < 1e-6));
        assert!(z.done(3));
        assert_eq!(z.add(1.0, 3), Zero::Pending);
        let mut z = ZeroCalibration::new();
        assert!(matches!(z.add(0.0, 1), Zero::Implausible(_)));
    }
}
