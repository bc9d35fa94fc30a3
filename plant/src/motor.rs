//! Brushless motor + ESC + propeller speed dynamics (thesis eq. 3.1.3).
//!
//! dw/dt = (1/J) [ (U_a - w/kV) k_tau/R_i - (I0 k_tau + tau_load(w)) ], with kV in rad/s/V and
//! k_tau = 1/kV (SI). The ESC applies U_a = cmd^exponent * V_batt * U_cap / V_cal, at most
//! U_cap: U_cap is the voltage whose steady speed is the table 3.2 saturation (max_rpm), and
//! V_cal the pack voltage at which the throttle end point was calibrated (full command =
//! saturation at that voltage if the pack can drive it; more slope on a fuller pack, less
//! thrust as the pack sags), and never more than the pack voltage (an ESC only chops its
//! supply). In flight the load is the
//! rotor's shaft torque (`rotor::Rotor::loads`); the bench functions here use the static
//! torque d w^2 at the bench density, d from the propeller's figure of merit
//! (`PropulsionParams::static_torque_coefficient_nm_s2`).

use crate::airframe::{EscParams, PropulsionParams};

const RPM_PER_RAD_S: f64 = 60.0 / (2.0 * std::f64::consts::PI);

/// One motor/propeller assembly with its constants in SI units.
#[derive(Clone, Debug)]
pub struct Motor {
    /// Speed constant, rad/s per volt.
    pub kv_rad_s_v: f64,
    /// Torque constant, N m per ampere (= 1/kV).
    pub k_tau_nm_a: f64,
    pub ri_ohm: f64,
    pub i0_a: f64,
    pub b_n_s2: f64,
    /// Static drag torque coefficient d (N m s^2) at the bench density.
    pub d_nm_s2: f64,
    pub inertia_kg_m2: f64,
    pub max_w_rad_s: f64,
    pub throttle_exponent: f64,
    /// Pack voltage at which full command reaches the saturation speed.
    pub calibration_voltage_v: f64,
    /// Derived in `new` (the speed dynamics multiply by them instead of dividing, once per
    /// rotor and integration stage): 1 / kV, 1 / R_i, 1 / J.
    inv_kv_v_s: f64,
    inv_ri: f64,
    inv_inertia: f64,
}

impl Motor {
    pub fn new(p: &PropulsionParams, esc: &EscParams) -> Motor {
        let kv = p.kv_rpm_v / RPM_PER_RAD_S;
        Motor {
            kv_rad_s_v: kv,
            k_tau_nm_a: 1.0 / kv,
            ri_ohm: p.ri_ohm,
            i0_a: p.i0_a,
            b_n_s2: p.b_n_s2,
            d_nm_s2: p.static_torque_coefficient_nm_s2(),
            inertia_kg_m2: p.inertia_kg_m2,
            max_w_rad_s: p.max_rpm / RPM_PER_RAD_S,
            throttle_exponent: esc.throttle_exponent,
            calibration_voltage_v: esc.calibration_voltage_v,
            inv_kv_v_s: 1.0 / kv,
            inv_ri: 1.0 / p.ri_ohm,
            inv_inertia: 1.0 / p.inertia_kg_m2,
        }
    }

    /// Voltage at which the unloaded-by-inflow steady speed is exactly the saturation speed.
    pub fn cap_voltage_v(&self) -> f64 {
        let w = self.max_w_rad_s;
        w / self.kv_rad_s_v + self.ri_ohm * (self.i0_a + self.d_nm_s2 * w * w / self.k_tau_nm_a)
    }

    /// Voltage the ESC applies to the motor for command `cmd` (0..1) at battery voltage `v_batt`.
    pub fn applied_voltage_v(&self, cmd: f64, v_batt: f64) -> f64 {
        self.applied_voltage_for_shape_v(self.throttle_shape(cmd), v_batt)
    }

    /// The ESC's throttle curve, cmd^exponent for the command clamped to 0..1.
    pub fn throttle_shape(&self, cmd: f64) -> f64 {
        cmd.clamp(0.0, 1.0).powf(self.throttle_exponent)
    }

    /// `applied_voltage_v` from the command's `throttle_shape` (the simulation keeps that
    /// while the command stays the same, the power function being the costly part).
    pub fn applied_voltage_for_shape_v(&self, shape: f64, v_batt: f64) -> f64 {
        let cap = self.cap_voltage_v();
        let v = v_batt.max(0.0);
        (v * shape * cap / self.calibration_voltage_v).min(cap).min(v)
    }

    /// Winding current at speed `w` and applied voltage `u`, (U_a - w/kV)/Ri as eq. 3.1.3 has
    /// it. It goes negative when the command drops below the speed (the ESC's synchronous
    /// rectification brakes the propeller), so spin-down is as quick as spin-up.
    pub fn current_a(&self, w_rad_s: f64, u_v: f64) -> f64 {
        (u_v - w_rad_s * self.inv_kv_v_s) * self.inv_ri
    }

    /// Eq. 3.1.3: rotor acceleration for speed `w`, applied voltage `u` and aerodynamic load
    /// torque. The no-load friction I0 k_tau opposes the motion; at standstill it holds the
    /// rotor until the drive torque exceeds it (no creeping start at tiny commands, no reverse
    /// spin when braking).
    pub fn acceleration_rad_s2(&self, w_rad_s: f64, u_v: f64, load_nm: f64) -> f64 {
        let drive = self.current_a(w_rad_s, u_v) * self.k_tau_nm_a;
        let friction = self.i0_a * self.k_tau_nm_a;
        if w_rad_s > 0.0 {
            (drive - friction - load_nm) * self.inv_inertia
        } else {
            (drive - friction - load_nm).max(0.0) * self.inv_inertia
        }
    }

    /// Propeller drag torque at zero inflow, d w^2.
    pub fn drag_torque_nm(&self, w_rad_s: f64) -> f64 {
        self.d_nm_s2 * w_rad_s * w_rad_s
    }

    /// Steady state for command `cmd` at battery voltage `v_batt` with no axial inflow:
    /// (rpm, thrust N, motor current A). Solves d w^2 + k_tau/(kV Ri) w + I0 k_tau - U k_tau/Ri = 0.
    pub fn steady_state(&self, cmd: f64, v_batt: f64) -> (f64, f64, f64) {
        let u = self.applied_voltage_v(cmd, v_batt);
        let w = self.steady_speed_rad_s(u);
        let i = if w > 0.0 { self.current_a(w, u) } else { 0.0 };
        (w * RPM_PER_RAD_S, self.b_n_s2 * w * w, i)
    }

    /// Steady speed at applied voltage `u` (zero inflow).
    pub fn steady_speed_rad_s(&self, u_v: f64) -> f64 {
        let a = self.d_nm_s2;
        let b = self.k_tau_nm_a / (self.kv_rad_s_v * self.ri_ohm);
        let c = self.i0_a * self.k_tau_nm_a - u_v * self.k_tau_nm_a / self.ri_ohm;
        if c >= 0.0 {
            return 0.0;
        }
        (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
    }

    /// Applied voltage that holds speed `w` steady at zero inflow (bench density).
    pub fn voltage_for_speed_v(&self, w_rad_s: f64) -> f64 {
        self.voltage_for_load_v(w_rad_s, self.drag_torque_nm(w_rad_s))
    }

    /// Applied voltage that holds speed `w` steady against the load torque `load_nm`.
    pub fn voltage_for_load_v(&self, w_rad_s: f64, load_nm: f64) -> f64 {
        w_rad_s / self.kv_rad_s_v + self.ri_ohm * (self.i0_a + load_nm / self.k_tau_nm_a)
    }

    /// Command that holds speed `w` steady at battery voltage `v_batt` (inverse of the ESC map)
    /// at zero inflow and the bench density.
    pub fn command_for_speed(&self, w_rad_s: f64, v_batt: f64) -> f64 {
        if w_rad_s <= 0.0 {
            return 0.0;
        }
        self.command_for_voltage(self.voltage_for_speed_v(w_rad_s), v_batt)
    }

    /// Command whose applied voltage is `u_v` at battery voltage `v_batt` (1 if out of reach).
    pub fn command_for_voltage(&self, u_v: f64, v_batt: f64) -> f64 {
        let full = v_batt * self.cap_voltage_v() / self.calibration_voltage_v;
        (u_v / full).clamp(0.0, 1.0).powf(1.0 / self.throttle_exponent)
    }

    /// Small-signal time constant of the speed loop around speed `w` (s):
    /// tau = J / (k_tau/(kV Ri) + 2 d w).
    pub fn time_constant_s(&self, w_rad_s: f64) -> f64 {
        self.inertia_kg_m2
            / (self.k_tau_nm_a / (self.kv_rad_s_v * self.ri_ohm) + 2.0 * self.d_nm_s2 * w_rad_s)
    }

    /// Speed from rpm.
    pub fn rad_s(rpm: f64) -> f64 {
        rpm / RPM_PER_RAD_S
    }

    /// Rpm from speed.
    pub fn rpm(w_rad_s: f64) -> f64 {
        w_rad_s * RPM_PER_RAD_S
    }
}
