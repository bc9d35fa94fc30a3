//! Barometric altitude above the ground pressure measured at start-up (MS5611), and the air
//! temperature: the ground temperature measured with it, less the ISA lapse rate with height
//! (as ArduPilot's EAS-to-TAS estimate; the sensor's own temperature is the board's).

use crate::math::f;

/// Samples averaged for the ground pressure (at the 10-50 Hz baro rate: 0.5-2 s).
const CAL_SAMPLES: u16 = 25;
/// ISA troposphere lapse rate, K/m.
const ISA_LAPSE_K_M: f32 = 0.0065;
/// Celsius to kelvin.
const KELVIN_0C: f32 = 273.15;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaroAltitude {
    ground_pa: f32,
    sum_pa: f32,
    ground_c: f32,
    sum_c: f32,
    count: u16,
}

impl BaroAltitude {
    pub const fn new() -> Self {
        BaroAltitude { ground_pa: 0.0, sum_pa: 0.0, ground_c: 0.0, sum_c: 0.0, count: 0 }
    }

    /// Measure the ground pressure and temperature again from the next `CAL_SAMPLES` samples
    /// (no altitude until then; the old ground is kept for the air temperature meanwhile).
    pub fn recalibrate(&mut self) {
        self.sum_pa = 0.0;
        self.sum_c = 0.0;
        self.count = 0;
    }

    pub fn calibrated(&self) -> bool {
        self.count >= CAL_SAMPLES
    }

    pub fn ground_pa(&self) -> f32 {
        self.ground_pa
    }

    /// Air temperature at `height_m` above the ground, K.
    pub fn air_temperature_k(&self, height_m: f32) -> f32 {
        self.ground_c + KELVIN_0C - ISA_LAPSE_K_M * height_m
    }

    /// Feed one sample; returns the altitude above the ground level once calibrated.
    /// International standard atmosphere: h = 44330.8 (1 - (p/p0)^0.190263) m (one `powf`
    /// per baro sample, never in the fast loop).
    pub fn update(&mut self, pressure_pa: f32, temperature_c: f32) -> Option<f32> {
        if !(pressure_pa.is_finite() && pressure_pa > 1000.0 && temperature_c.is_finite()) {
            return None;
        }
        if self.count < CAL_SAMPLES {
            self.sum_pa += pressure_pa;
            self.sum_c += temperature_c;
            self.count += 1;
            if self.count == CAL_SAMPLES {
                self.ground_pa = self.sum_pa / CAL_SAMPLES as f32;
                self.ground_c = self.sum_c / CAL_SAMPLES as f32;
            }
            return None;
        }
        Some(44_330.8 * (1.0 - f::powf(pressure_pa / self.ground_pa, 0.190_263)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hundred_metres_is_about_twelve_hectopascal() {
        let mut b = BaroAltitude::new();
        for _ in 0..CAL_SAMPLES {
            assert_eq!(b.update(101_325.0, 15.0), None);
        }
        let h = b.update(101_325.0 - 1_195.0, 14.0).unwrap();
        assert!((h - 100.0).abs() < 1.5, "{h}");
        assert!((b.air_temperature_k(h) - (288.15 - 0.65)).abs() < 0.02);
    }
}
