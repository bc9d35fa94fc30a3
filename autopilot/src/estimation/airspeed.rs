//! Airspeed from the pitot's differential pressure (MPXV7002DP), in ArduPilot's two senses:
//!
//! - equivalent airspeed `EAS = sqrt(ratio * (dp - offset))` with `ratio` = ARSPD_RATIO. A
//!   pitot measures the dynamic pressure `dp = rho V^2 / 2`; with `ratio = 2 / rho0` (rho0 the
//!   sea-level ISA density 1.225 kg/m^3) this is the speed with the same dynamic pressure at sea
//!   level. Lift, drag and surface authority go with dynamic pressure, so stall and the other
//!   airspeed limits are EAS and do not change with altitude. A real pitot-static installation
//!   reads low and ArduPilot's default ratio (1.9936) absorbs that; a loss-free pitot (the
//!   plant's) needs 2 / 1.225 = 1.6327.
//! - true airspeed `TAS = EAS * sqrt(rho0 / rho)` ([`eas_to_tas`]), rho from the barometer's
//!   pressure and temperature: the speed through the air, for kinematics (dead reckoning, the
//!   attitude reference's acceleration).
//!
//! The zero offset is averaged at start-up (the aircraft is still then, as ArduPilot's airspeed
//! calibration assumes) and the speed lightly low-passed (the sensor is noisy at low speed).

use crate::math::f;

/// Sea-level ISA air density, kg/m^3: where equivalent and true airspeed agree.
pub const RHO_SEA_LEVEL_KG_M3: f32 = 1.225;
/// Specific gas constant of dry air, J/(kg K).
const R_AIR_J_KG_K: f32 = 287.053;
/// Bounds of the EAS-to-TAS factor: sea level to about 15 km, so a bad baro sample cannot
/// turn the airspeed into nonsense.
const EAS2TAS_RANGE: (f32, f32) = (0.9, 2.0);

/// EAS-to-TAS factor sqrt(rho0 / rho), rho = p / (R T) (ArduPilot's `get_EAS2TAS`).
pub fn eas_to_tas(pressure_pa: f32, temperature_k: f32) -> f32 {
    if !(pressure_pa > 0.0 && temperature_k > 0.0) {
        return 1.0;
    }
    let rho = pressure_pa / (R_AIR_J_KG_K * temperature_k);
    f::sqrtf(RHO_SEA_LEVEL_KG_M3 / rho).clamp(EAS2TAS_RANGE.0, EAS2TAS_RANGE.1)
}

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

    /// Equivalent airspeed (module docs).
    pub fn eas_m_s(&self) -> f32 {
        self.speed_m_s
    }

    /// One sample; `ratio` is ARSPD_RATIO (2 / sea-level density for a loss-free pitot).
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
        assert!((a.eas_m_s() - 20.0).abs() < 0.05, "{}", a.eas_m_s());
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
        assert!((a.eas_m_s() - 20.0).abs() < 0.05, "{}", a.eas_m_s());
    }

    /// At 588 m MSL (ISA 94460 Pa, 284.33 K: rho 1.1573) a true 22.04 m/s gives dp 281.1 Pa;
    /// the equivalent airspeed is 22.04 sqrt(1.1573 / 1.225) and the factor takes it back.
    #[test]
    fn equivalent_and_true_airspeed_at_the_field() {
        let (p, t) = (94_460.0f32, 284.33f32);
        let rho = p / (R_AIR_J_KG_K * t);
        assert!((rho - 1.1573).abs() < 5e-4, "{rho}");
        let tas = 22.04f32;
        let dp = 0.5 * rho * tas * tas;
        let mut a = AirspeedEstimator::new();
        for _ in 0..CAL_SAMPLES {
            a.update(0.0, 2.0 / RHO_SEA_LEVEL_KG_M3);
        }
        for _ in 0..100 {
            a.update(dp, 2.0 / RHO_SEA_LEVEL_KG_M3);
        }
        let eas = a.eas_m_s();
        assert!((eas - tas * (rho / RHO_SEA_LEVEL_KG_M3).sqrt()).abs() < 0.01, "EAS {eas}");
        let k = eas_to_tas(p, t);
        assert!((eas * k - tas).abs() < 0.01, "TAS {}", eas * k);
        assert!((eas_to_tas(101_325.0, 288.15) - 1.0).abs() < 1e-3);
        assert_eq!(eas_to_tas(0.0, 288.15), 1.0);
    }
}
