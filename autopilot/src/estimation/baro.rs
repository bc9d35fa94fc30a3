//! Barometric altitude above the ground pressure measured at start-up (MS5611).

use crate::math::f;

/// Samples averaged for the ground pressure (at the 10-50 Hz baro rate: 0.5-2 s).
const CAL_SAMPLES: u16 = 25;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaroAltitude {
    ground_pa: f32,
    sum_pa: f32,
    count: u16,
}

impl BaroAltitude {
    pub const fn new() -> Self {
        BaroAltitude { ground_pa: 0.0, sum_pa: 0.0, count: 0 }
    }

    pub fn calibrated(&self) -> bool {
        self.count >= CAL_SAMPLES
    }

    pub fn ground_pa(&self) -> f32 {
        self.ground_pa
    }

    /// Feed one pressure sample; returns the altitude above the ground level once calibrated.
    /// International standard atmosphere: h = 44330.8 (1 - (p/p0)^0.190263) m (one `powf`
    /// per baro sample, never in the fast loop).
    pub fn update(&mut self, pressure_pa: f32) -> Option<f32> {
        if !(pressure_pa.is_finite() && pressure_pa > 1000.0) {
            return None;
        }
        if self.count < CAL_SAMPLES {
            self.sum_pa += pressure_pa;
            self.count += 1;
            if self.count == CAL_SAMPLES {
                self.ground_pa = self.sum_pa / CAL_SAMPLES as f32;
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
            assert_eq!(b.update(101_325.0), None);
        }
        let h = b.update(101_325.0 - 1_195.0).unwrap();
        assert!((h - 100.0).abs() < 1.5, "{h}");
    }
}
