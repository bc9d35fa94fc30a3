//! LiPo battery: open-circuit voltage from the state of charge, internal resistance, capacity.
//!
//! Open-circuit cell voltage is piecewise linear through (0, empty), (0.15, nominal), (1, full)
//! (an *assumed* shape of a LiPo discharge curve: steep near empty, flat plateau above).

use crate::airframe::BatteryParams;

/// Knee of the discharge curve: charge fraction at which the cell sits at its nominal voltage.
const KNEE_CHARGE: f64 = 0.15;

#[derive(Clone, Debug)]
pub struct Battery {
    params: BatteryParams,
    /// Remaining charge, 0..1.
    charge: f64,
    current_a: f64,
    /// Energy delivered at the terminals since the start (J).
    energy_used_j: f64,
}

impl Battery {
    pub fn new(params: &BatteryParams) -> Battery {
        Battery {
            params: params.clone(),
            charge: params.initial_charge.clamp(0.0, 1.0),
            current_a: 0.0,
            energy_used_j: 0.0,
        }
    }

    /// Open-circuit pack voltage at the present charge.
    pub fn open_circuit_v(&self) -> f64 {
        let p = &self.params;
        let cell = if self.charge < KNEE_CHARGE {
            p.cell_empty_v + (p.cell_nominal_v - p.cell_empty_v) * self.charge / KNEE_CHARGE
        } else {
            p.cell_nominal_v
                + (p.cell_full_v - p.cell_nominal_v) * (self.charge - KNEE_CHARGE)
                    / (1.0 - KNEE_CHARGE)
        };
        cell * p.cells as f64
    }

    /// Terminal voltage under the last drawn current.
    pub fn voltage_v(&self) -> f64 {
        (self.open_circuit_v() - self.current_a * self.params.internal_resistance_ohm).max(0.0)
    }

    /// Draw `current_a` for `dt_s`; the charge never goes below zero.
    pub fn draw(&mut self, current_a: f64, dt_s: f64) {
        self.current_a = current_a.max(0.0);
        self.energy_used_j += self.voltage_v() * self.current_a * dt_s;
        let capacity_as = self.params.capacity_mah * 3.6;
        self.charge = (self.charge - self.current_a * dt_s / capacity_as).max(0.0);
    }

    pub fn remaining(&self) -> f64 {
        self.charge
    }

    pub fn current_a(&self) -> f64 {
        self.current_a
    }

    /// Energy delivered at the terminals so far (Wh): the terminal voltage under each draw
    /// times its current, summed over the draws.
    pub fn energy_used_wh(&self) -> f64 {
        self.energy_used_j / 3600.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Airframe;

    #[test]
    fn full_pack_voltage_sag_and_discharge() {
        let af = Airframe::pacflyer();
        let mut b = Battery::new(&af.battery);
        assert!((b.voltage_v() - 16.8).abs() < 1e-9);
        // 50 A for one minute: 0.833 Ah of 5 Ah, and 50 A * 0.02 ohm = 1 V sag.
        for _ in 0..60 {
            b.draw(50.0, 1.0);
        }
        assert!((b.remaining() - (1.0 - 50.0 * 60.0 / 18000.0)).abs() < 1e-9);
        assert!((b.open_circuit_v() - b.voltage_v() - 1.0).abs() < 1e-9);
        // 50 A for 60 s at the sagged terminal voltage: 15.8 V at the first draw, lower by the
        // open-circuit drop over 1/6 of the charge on the plateau (4 x 0.5 V x (1/6) / 0.85 =
        // 0.392 V) at the last; the energy lies between those two voltages times 50 A x 60 s.
        let e = b.energy_used_wh();
        assert!(e < 50.0 * 15.8 / 60.0 && e > 50.0 * (15.8 - 0.392) / 60.0, "{e}");
    }
}
