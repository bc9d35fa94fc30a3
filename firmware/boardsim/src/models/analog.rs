//! The analog sensors on the APM 2.5's ADC inputs: what voltage each puts on its pin.

/// Supply and ADC reference of the board, volts.
pub const VCC_V: f64 = 5.0;

/// MPXV7002DP differential pressure sensor (the APM airspeed kit), ratiometric:
/// Vout = Vs (0.2 P[kPa] + 0.5) over -2..2 kPa (datasheet MPXV7002 rev 2), clipped to the
/// output swing 0.25..4.75 V at 5 V.
pub fn mpxv7002_volts(diff_pressure_pa: f64) -> f64 {
    (VCC_V * (0.2 * diff_pressure_pa * 1e-3 + 0.5)).clamp(0.25, 4.75)
}

/// 3DR power module: battery voltage through a divider (ArduPilot's APM 2.5 default
/// BATT_VOLT_MULT 10.1).
pub const PM_VOLT_DIVIDER: f64 = 10.1;
/// 3DR power module current sense, amps per volt (ArduPilot's BATT_AMP_PERVOLT 17.0).
pub const PM_AMPS_PER_VOLT: f64 = 17.0;

pub fn power_module_volts(battery_v: f64, current_a: f64) -> (f64, f64) {
    (
        (battery_v / PM_VOLT_DIVIDER).clamp(0.0, VCC_V),
        (current_a / PM_AMPS_PER_VOLT).clamp(0.0, VCC_V),
    )
}

pub fn millivolts(v: f64) -> u32 {
    (v * 1000.0).round().clamp(0.0, VCC_V * 1000.0) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transfer_functions() {
        assert_eq!(mpxv7002_volts(0.0), 2.5);
        assert!((mpxv7002_volts(1000.0) - 3.5).abs() < 1e-12);
        assert_eq!(mpxv7002_volts(5000.0), 4.75);
        let (v, i) = power_module_volts(12.6, 8.5);
        assert!((v - 1.2475).abs() < 1e-4 && (i - 0.5).abs() < 1e-12);
        assert_eq!(millivolts(7.0), 5000);
    }
}
