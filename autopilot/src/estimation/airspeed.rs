//! Indicated airspeed from the pitot's differential pressure (MPXV7002DP): v = sqrt(ratio *
//! (dp - offset)), with the zero offset averaged at start-up (the aircraft is still then, as
//! ArduPilot's airspeed calibration assumes) and a light low-pass (the sensor is noisy at low
//! speed).

use crate::math::f;

/// Samples averaged for the zero offset.
const CAL_SAMPLES: u16 = 50;
/// Largest believable zero offset. A start-up mean above it is dynamic pressure (an air start, an
/// in-flight reboot, wind on the pitot: 20 Pa is about 5.7 m/s at sea level), not sensor offset;
/// the MPXV7002DP's residual offset is a few Pa (airframe `airspeed_offset_pa`). Then zero is kept.
const MAX_ZERO_OFFSET_PA: f32 = 20.0;
/// Low-pass weight of a new sample (at 10-50 Hz: a time constant of about 0.1-0.5 s).
const LPF: f32 = 0.2;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AirspeedEstimator {
    offset_pa: f32,
    sum_pa: f32,
    count: u16,
    speed_m_s: f32,
    /// The start-up calibration read like a moving aircraft and was not applied.
    cal_rejected: bool,
}

impl AirspeedEstimator {
    pub const fn new() -> Self {
        AirspeedEstimator {
            offset_pa: 0.0,
            sum_pa: 0.0,
            count: 0,
            speed_m_s: 0.0,
            cal_rejected: false,
        }
    }

    pub fn calibrated(&self) -> bool {
        self.count >= CAL_SAMPLES
    }

    /// True when the start-up zero calibration was refused (see `MAX_ZERO_OFFSET_PA`).
    pub fn calibration_rejected(&self) -> bool {
        self.cal_rejected
    }

    pub fn airspeed_m_s(&self) -> f32 {
        self.speed_m_s
    }

    /// One sample; `ratio` is ARSPD_RATIO (2 / air density).
    pub fn update(&mut self, diff_pressure_pa: f32, ratio: f32) {
        if !diff_pressure_pa.is_finite() {
            return;
        }
        if self.count < CAL_SAMPLES {
            self.sum_pa += diff_pressure_pa;
            self.count += 1;
            if self.count == CAL_SAMPLES {
                let mean_pa = self.sum_pa / CAL_SAMPLES as f32;
                self.cal_rejected = mean_pa.abs() > MAX_ZERO_OFFSET_PA;
                self.offset_pa = if self.cal_rejected { 0.0 } else { mean_pa };
            }
            return;
        }
        let dp = (diff_pressure_pa - self.offset_pa).max(0.0);
        let v = f::sqrtf(dp * ratio);
        self.speed_m_s += LPF * (v - self.speed_m_s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_removed_and_speed_from_dynamic_pressure() {
        let mut a = AirspeedEstimator::new();
        for _ in 0..CAL_SAMPLES {
            a.update(3.0, 1.9936);
        }
        // q = 0.5 rho v^2 = 0.5 * 1.225 * 20^2 = 245 Pa.
        for _ in 0..100 {
            a.update(3.0 + 245.0, 2.0 / 1.225);
        }
        assert!((a.airspeed_m_s() - 20.0).abs() < 0.05, "{}", a.airspeed_m_s());
    }

    #[test]
    fn air_start_does_not_take_dynamic_pressure_as_offset() {
        // Booted while flying at 20 m/s: every calibration sample is the dynamic pressure.
        let ratio = 2.0 / 1.225;
        let mut a = AirspeedEstimator::new();
        for _ in 0..CAL_SAMPLES + 100 {
            a.update(245.0, ratio);
        }
        assert!(a.calibration_rejected());
        assert!((a.airspeed_m_s() - 20.0).abs() < 0.05, "{}", a.airspeed_m_s());
    }
}
