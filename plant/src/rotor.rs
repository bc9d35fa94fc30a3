//! Rotor geometry and aerodynamics: hub positions about the CoG, thrust axes for any tilt
//! angle (exact, no small-angle approximation), and each propeller's thrust, shaft torque and
//! in-plane (H) force from its speed, the air's velocity through the disc and the air density.
//!
//! - Static thrust `T0 = b (rho / rho_ref) w^2`: b from the thesis's measured saturation
//!   (table 3.2), rho_ref the density of that bench test. Thrust and torque scale with rho.
//! - Axial inflow (forward flight, climb): thrust coefficient linear in the advance ratio,
//!   `T = T0 (1 - V_axial / (p w / 2 pi))`, p the advance per revolution at which thrust
//!   vanishes (the straight-line fit of a fixed-pitch propeller's CT(J) chart below its zero-thrust
//!   advance ratio). V_axial is the hub's speed through the air along the thrust axis (positive
//!   when the rotor moves along its thrust direction). The factor is limited to [0, 1.3]: no
//!   windmilling thrust reversal, no vortex-ring modelling in steep descents.
//! - Shaft power, momentum theory with losses: `P = kappa T (V_axial+ + v_i) + P0 (1 + 4.65 mu^2)`,
//!   v_i Glauert's induced velocity `v_i = v_h^2 / sqrt(V_inplane^2 + (V_axial+ + v_i)^2)`,
//!   `v_h^2 = T / (2 rho A)`, V_axial+ = max(V_axial, 0) (a descent is charged the power of zero
//!   axial speed), kappa the induced power factor, mu = V_inplane / (w R). The profile power
//!   `P0 = c0 (rho / rho_ref) w^3` is sized so that the static figure of merit
//!   `T^1.5 / (sqrt(2 rho A) P)` equals the airframe's (FM), i.e. `P0 = (1/FM - kappa) P_ideal`
//!   in hover; 4.65 mu^2 is the edgewise growth of profile power (Leishman, *Principles of
//!   Helicopter Aerodynamics*, 2nd ed., 2006, profile power with radial flow). Torque = P / w.
//!   In hover the torque per thrust is constant (thesis eq. 3.2.2: d/b), and FM does not
//!   depend on the density.
//! - In-plane force of an edgewise rotor (blade flapping, induced and profile drag lumped, as in
//!   the multirotor "rotor drag" models, e.g. Mahony, Kumar & Corke, IEEE RAM 2012):
//!   `H = -k_h T0 mu` along the in-plane air velocity, i.e. `-k_h b' w V_inplane / R`: linear in
//!   rotor speed and in-plane speed, zero for a stopped rotor.

use crate::airframe::{Airframe, PropulsionParams};
use nalgebra::Vector3;

/// Upper bound on the inflow factor in a descent into the rotor's own wake.
const MAX_INFLOW_FACTOR: f64 = 1.3;

/// Edgewise growth of profile power, P0 (1 + K mu^2) (Leishman 2006, see module docs).
const PROFILE_POWER_MU2: f64 = 4.65;

/// Newton iterations of Glauert's induced-velocity equation from the hover value (converges to
/// 1e-9 relative in under 5 for any inflow the vehicle meets).
const INDUCED_ITERATIONS: usize = 6;

/// Most Newton iterations from a warm start (the solution of a nearby flow state).
const WARM_INDUCED_ITERATIONS: usize = 8;

/// A warm-started Newton iteration stops after a correction below this fraction of the hover
/// induced velocity: Newton's error after it is of the order of its square (below 1e-16).
/// 3e-5 (an error below 1e-9) saves the third iteration in most hover steps, 5 % of a hover
/// scenario's CPU, but moves the seeded flights (autopilot/OPEN-WORK.md, "Simulation speed").
const WARM_INDUCED_STEP_TOLERANCE: f64 = 1e-8;

/// One fixed-pitch propeller's aerodynamics (module docs).
#[derive(Clone, Debug)]
pub struct Rotor {
    /// Static thrust coefficient at the reference density.
    pub b_n_s2: f64,
    pub reference_density_kg_m3: f64,
    pub disc_area_m2: f64,
    pub radius_m: f64,
    pub zero_thrust_advance_m: f64,
    pub induced_power_factor: f64,
    /// Profile power over (rho / rho_ref) w^3, W s^3.
    pub profile_power_w_s3: f64,
    pub h_force_coefficient: f64,
    /// Derived from the fields above in `new` (the loads' chain multiplies by them instead of
    /// dividing): b / rho_ref, profile power / rho_ref, 1 / R, 2 pi / zero-thrust advance,
    /// b / (rho_ref 2 A).
    b_per_density: f64,
    profile_per_density: f64,
    inv_radius_m: f64,
    two_pi_per_advance: f64,
    vh2_per_w2: f64,
}

/// Thrust (along the thrust axis), shaft torque and in-plane force (body axes) of one rotor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RotorLoads {
    pub thrust_n: f64,
    pub torque_nm: f64,
    pub shaft_power_w: f64,
    pub h_force_body_n: Vector3<f64>,
    /// Glauert's induced velocity (a warm start for the next evaluation).
    pub induced_velocity_m_s: f64,
}

/// Momentum theory's ideal (minimum) power to hold thrust `thrust_n` at rest: T^1.5 / sqrt(2 rho A).
pub fn ideal_hover_power_w(thrust_n: f64, rho_kg_m3: f64, disc_area_m2: f64) -> f64 {
    thrust_n.max(0.0).powf(1.5) / (2.0 * rho_kg_m3 * disc_area_m2).sqrt()
}

impl Rotor {
    pub fn new(p: &PropulsionParams) -> Rotor {
        let area = p.disc_area_m2();
        // Hover at the reference density: P = kappa P_ideal + P0 = P_ideal / FM.
        let ideal_per_w3 = p.b_n_s2.powf(1.5) / (2.0 * p.reference_density_kg_m3 * area).sqrt();
        let profile_power_w_s3 =
            (1.0 / p.figure_of_merit - p.induced_power_factor).max(0.0) * ideal_per_w3;
        let b_per_density = p.b_n_s2 / p.reference_density_kg_m3;
        Rotor {
            b_n_s2: p.b_n_s2,
            reference_density_kg_m3: p.reference_density_kg_m3,
            disc_area_m2: area,
            radius_m: p.diameter_m / 2.0,
            zero_thrust_advance_m: p.zero_thrust_advance_m,
            induced_power_factor: p.induced_power_factor,
            profile_power_w_s3,
            h_force_coefficient: p.h_force_coefficient,
            b_per_density,
            profile_per_density: profile_power_w_s3 / p.reference_density_kg_m3,
            inv_radius_m: 2.0 / p.diameter_m,
            two_pi_per_advance: 2.0 * std::f64::consts::PI / p.zero_thrust_advance_m,
            vh2_per_w2: b_per_density / (2.0 * area),
        }
    }

    /// Static thrust coefficient at density `rho`.
    pub fn b_at(&self, rho_kg_m3: f64) -> f64 {
        self.b_n_s2 * rho_kg_m3 / self.reference_density_kg_m3
    }

    /// Thrust with axial inflow (module docs).
    pub fn thrust_n(&self, w_rad_s: f64, v_axial_m_s: f64, rho_kg_m3: f64) -> f64 {
        if w_rad_s <= 0.0 || rho_kg_m3 <= 0.0 {
            return 0.0;
        }
        let pitch_speed = self.zero_thrust_advance_m * w_rad_s / (2.0 * std::f64::consts::PI);
        let factor = (1.0 - v_axial_m_s / pitch_speed).clamp(0.0, MAX_INFLOW_FACTOR);
        self.b_at(rho_kg_m3) * w_rad_s * w_rad_s * factor
    }

    /// Glauert's induced velocity for thrust `thrust_n` with axial speed `v_axial` (>= 0 used)
    /// and in-plane speed `v_inplane` (module docs), by Newton iteration from the hover value.
    pub fn induced_velocity_m_s(
        &self,
        thrust_n: f64,
        v_axial_m_s: f64,
        v_inplane_m_s: f64,
        rho_kg_m3: f64,
    ) -> f64 {
        self.induced_velocity_from_m_s(thrust_n, v_axial_m_s, v_inplane_m_s, rho_kg_m3, 0.0)
    }

    /// `induced_velocity_m_s` by Newton iteration from `guess_m_s` (the solution at a nearby
    /// flow state, e.g. the previous integration stage) when it is positive: the same root to
    /// 1e-9 relative, usually in two iterations instead of six.
    pub fn induced_velocity_from_m_s(
        &self,
        thrust_n: f64,
        v_axial_m_s: f64,
        v_inplane_m_s: f64,
        rho_kg_m3: f64,
        guess_m_s: f64,
    ) -> f64 {
        if thrust_n <= 0.0 || rho_kg_m3 <= 0.0 {
            return 0.0;
        }
        let vh2 = thrust_n / (2.0 * rho_kg_m3 * self.disc_area_m2);
        Self::glauert_m_s(vh2, v_axial_m_s, v_inplane_m_s, guess_m_s)
    }

    /// Glauert's induced velocity for the hover value's square `vh2` (m^2/s^2, > 0) by
    /// Newton iteration, warm from `guess_m_s` when it is positive.
    #[inline(always)]
    fn glauert_m_s(vh2: f64, v_axial_m_s: f64, v_inplane_m_s: f64, guess_m_s: f64) -> f64 {
        let va = v_axial_m_s.max(0.0);
        let warm = guess_m_s > 0.0;
        let mut vi = if warm { guess_m_s } else { vh2.sqrt() };
        // The stopping test on squares: |step| <= tol vh without vh's square root.
        let stop_step2 = WARM_INDUCED_STEP_TOLERANCE * WARM_INDUCED_STEP_TOLERANCE * vh2;
        let iterations = if warm { WARM_INDUCED_ITERATIONS } else { INDUCED_ITERATIONS };
        for _ in 0..iterations {
            // f(vi) = vi sqrt(Vp^2 + (Va + vi)^2) - vh^2
            // f' = s + vi (Va + vi) / s, so f / f' = f s / (s^2 + vi (Va + vi)).
            let s2 = v_inplane_m_s * v_inplane_m_s + (va + vi) * (va + vi);
            let s = s2.sqrt();
            let f = vi * s - vh2;
            let next = (vi - f * s / (s2 + vi * (va + vi))).max(0.0);
            let step = next - vi;
            vi = next;
            if warm && step * step <= stop_step2 {
                break;
            }
        }
        vi
    }

    /// Shaft power at speed `w` for the given inflow (module docs).
    pub fn shaft_power_w(
        &self,
        w_rad_s: f64,
        v_axial_m_s: f64,
        v_inplane_m_s: f64,
        rho_kg_m3: f64,
    ) -> f64 {
        if w_rad_s <= 0.0 || rho_kg_m3 <= 0.0 {
            return 0.0;
        }
        let t = self.thrust_n(w_rad_s, v_axial_m_s, rho_kg_m3);
        let vi = self.induced_velocity_m_s(t, v_axial_m_s, v_inplane_m_s, rho_kg_m3);
        self.power_for_w(w_rad_s, t, vi, v_axial_m_s, v_inplane_m_s, rho_kg_m3)
    }

    /// Shaft power from thrust `t` and induced velocity `vi` (module docs).
    fn power_for_w(
        &self,
        w_rad_s: f64,
        t: f64,
        vi: f64,
        v_axial_m_s: f64,
        v_inplane_m_s: f64,
        rho_kg_m3: f64,
    ) -> f64 {
        let mu = v_inplane_m_s / (w_rad_s * self.radius_m);
        let profile = self.profile_power_w_s3 * rho_kg_m3 / self.reference_density_kg_m3
            * (w_rad_s * w_rad_s * w_rad_s)
            * (1.0 + PROFILE_POWER_MU2 * mu * mu);
        self.induced_power_factor * t * (v_axial_m_s.max(0.0) + vi) + profile
    }

    /// Thrust, torque and H-force for speed `w`, hub air velocity `v_hub_body` (the hub's
    /// velocity relative to the air, body axes) and unit thrust axis `axis`.
    pub fn loads(
        &self,
        w_rad_s: f64,
        v_hub_body_m_s: &Vector3<f64>,
        axis: &Vector3<f64>,
        rho_kg_m3: f64,
    ) -> RotorLoads {
        self.loads_from(w_rad_s, v_hub_body_m_s, axis, rho_kg_m3, 0.0)
    }

    /// `loads` with the induced-velocity iteration started from `induced_guess_m_s`
    /// (`induced_velocity_from_m_s`; 0 for none).
    pub fn loads_from(
        &self,
        w_rad_s: f64,
        v_hub_body_m_s: &Vector3<f64>,
        axis: &Vector3<f64>,
        rho_kg_m3: f64,
        induced_guess_m_s: f64,
    ) -> RotorLoads {
        if w_rad_s <= 0.0 || rho_kg_m3 <= 0.0 {
            return RotorLoads::default();
        }
        let v_axial = v_hub_body_m_s.dot(axis);
        let v_inplane = v_hub_body_m_s - axis * v_axial;
        let v_ip = v_inplane.norm();
        // `thrust_n`, `induced_velocity_m_s`, `power_for_w` and the H force written out with
        // one division (by the speed) and the constants' reciprocals: this is the longest
        // dependency chain of a physics step, and a division is several multiplications long.
        let inv_w = 1.0 / w_rad_s;
        let b = self.b_per_density * rho_kg_m3;
        let factor =
            (1.0 - v_axial * inv_w * self.two_pi_per_advance).clamp(0.0, MAX_INFLOW_FACTOR);
        let w2_factor = w_rad_s * w_rad_s * factor;
        let thrust = b * w2_factor;
        // v_h^2 = T / (2 rho A): the density cancels.
        let vh2 = self.vh2_per_w2 * w2_factor;
        let vi =
            if vh2 > 0.0 { Self::glauert_m_s(vh2, v_axial, v_ip, induced_guess_m_s) } else { 0.0 };
        let mu = v_ip * inv_w * self.inv_radius_m;
        let profile = self.profile_per_density
            * rho_kg_m3
            * (w_rad_s * w_rad_s * w_rad_s)
            * (1.0 + PROFILE_POWER_MU2 * mu * mu);
        let power = self.induced_power_factor * thrust * (v_axial.max(0.0) + vi) + profile;
        let h = v_inplane * (-self.h_force_coefficient * b * w_rad_s * self.inv_radius_m);
        RotorLoads {
            thrust_n: thrust,
            torque_nm: power * inv_w,
            shaft_power_w: power,
            h_force_body_n: h,
            induced_velocity_m_s: vi,
        }
    }

    /// Static figure of merit at speed `w`: momentum theory's ideal power over the model's.
    pub fn static_figure_of_merit(&self, w_rad_s: f64, rho_kg_m3: f64) -> f64 {
        let t = self.thrust_n(w_rad_s, 0.0, rho_kg_m3);
        ideal_hover_power_w(t, rho_kg_m3, self.disc_area_m2)
            / self.shaft_power_w(w_rad_s, 0.0, 0.0, rho_kg_m3)
    }
}

/// Index of each rotor in arrays (wire order).
pub const FRONT_RIGHT: usize = 0;
pub const FRONT_LEFT: usize = 1;
pub const REAR: usize = 2;

/// Hub positions (body, relative to the CoG) of the three rotors.
pub fn hub_positions_m(af: &Airframe) -> [Vector3<f64>; 3] {
    let g = &af.geometry;
    [
        Vector3::new(g.l_f_m, g.l_s_m, g.rotor_dz_m),
        Vector3::new(g.l_f_m, -g.l_s_m, g.rotor_dz_m),
        Vector3::new(-g.l_b_m, 0.0, g.rotor_dz_m),
    ]
}

/// Unit thrust axes (body) for the front tilt (0 up, pi/2 forward) and rear tilt alpha
/// (positive towards -y, see `tilt`).
pub fn thrust_axes(front_tilt_rad: f64, rear_tilt_rad: f64) -> [Vector3<f64>; 3] {
    let (st, ct) = front_tilt_rad.sin_cos();
    let (sa, ca) = rear_tilt_rad.sin_cos();
    let front = Vector3::new(st, 0.0, -ct);
    [front, front, Vector3::new(0.0, -sa, -ca)]
}

/// Time derivatives of `thrust_axes` when the front tilt turns at `front_rate` and the rear
/// tilt at `rear_rate` (rad/s).
pub fn thrust_axis_rates(
    front_tilt_rad: f64,
    rear_tilt_rad: f64,
    front_rate_rad_s: f64,
    rear_rate_rad_s: f64,
) -> [Vector3<f64>; 3] {
    let (st, ct) = front_tilt_rad.sin_cos();
    let (sa, ca) = rear_tilt_rad.sin_cos();
    let front = Vector3::new(ct, 0.0, st) * front_rate_rad_s;
    [front, front, Vector3::new(0.0, -ca, sa) * rear_rate_rad_s]
}

/// Sign of each rotor's drag-torque reaction on the body along its thrust axis: +1 for a rotor
/// spinning CW seen from above (its spin vector points down, against the thrust), -1 for CCW.
/// The front-left rotor mirrors the front-right one.
pub fn reaction_signs(af: &Airframe) -> [f64; 3] {
    use crate::airframe::Rotation;
    let s = |r: Rotation| if r == Rotation::Cw { 1.0 } else { -1.0 };
    let fr = s(af.front_propulsion.rotation);
    [fr, -fr, s(af.rear_propulsion.rotation)]
}

/// Exact generalisation of thesis eq. 3.1.4: body force and torque about the CoG from the
/// three rotor thrusts, with drag torques k_drag * T along each axis.
pub fn forces_and_torques(
    af: &Airframe,
    thrust: [f64; 3],
    front_tilt_rad: f64,
    rear_tilt_rad: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let pos = hub_positions_m(af);
    let axes = thrust_axes(front_tilt_rad, rear_tilt_rad);
    let sign = reaction_signs(af);
    let (kf, kr) = (af.front_propulsion.k_drag_m(), af.rear_propulsion.k_drag_m());
    let k = [kf, kf, kr];
    let mut f = Vector3::zeros();
    let mut tq = Vector3::zeros();
    for i in 0..3 {
        let fi = axes[i] * thrust[i];
        f += fi;
        tq += pos[i].cross(&fi) + axes[i] * (sign[i] * k[i] * thrust[i]);
    }
    (f, tq)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn front() -> Rotor {
        Rotor::new(&Airframe::pacflyer().front_propulsion)
    }

    #[test]
    fn inflow_reduces_thrust() {
        let r = front();
        let rho = r.reference_density_kg_m3;
        let w = 600.0;
        let t0 = r.thrust_n(w, 0.0, rho);
        assert!((t0 - r.b_n_s2 * w * w).abs() < 1e-12);
        let pitch_speed = r.zero_thrust_advance_m * w / (2.0 * std::f64::consts::PI);
        assert!((r.thrust_n(w, pitch_speed / 2.0, rho) - t0 / 2.0).abs() < 1e-9);
        assert_eq!(r.thrust_n(w, 2.0 * pitch_speed, rho), 0.0);
        assert_eq!(r.thrust_n(0.0, 0.0, rho), 0.0);
    }

    #[test]
    fn glauert_induced_velocity_solves_its_equation() {
        let r = front();
        let rho = 1.15;
        let t = 18.0;
        let vh2 = t / (2.0 * rho * r.disc_area_m2);
        assert!((r.induced_velocity_m_s(t, 0.0, 0.0, rho) - vh2.sqrt()).abs() < 1e-12);
        for (va, vp) in [(5.0, 0.0), (0.0, 8.0), (3.0, 12.0), (20.0, 1.0)] {
            let vi = r.induced_velocity_m_s(t, va, vp, rho);
            let resid = vi * (vp * vp + (va + vi) * (va + vi)).sqrt() - vh2;
            assert!(resid.abs() < 1e-9 * vh2, "va {va} vp {vp}: residual {resid}");
        }
        // Axial climb: the closed form -V/2 + sqrt(V^2/4 + vh^2).
        let vi = r.induced_velocity_m_s(t, 6.0, 0.0, rho);
        assert!((vi - (-3.0 + (9.0 + vh2).sqrt())).abs() < 1e-9);
    }

    #[test]
    fn h_force_opposes_the_in_plane_air_velocity_and_vanishes_when_stopped() {
        let r = front();
        let axis = Vector3::new(0.0, 0.0, -1.0);
        let v = Vector3::new(5.0, -2.0, 0.0);
        let l = r.loads(550.0, &v, &axis, 1.15);
        assert!(l.h_force_body_n.dot(&v) < 0.0);
        assert!(l.h_force_body_n.cross(&v).norm() < 1e-12);
        assert!(l.h_force_body_n.z.abs() < 1e-15);
        assert_eq!(r.loads(0.0, &v, &axis, 1.15), RotorLoads::default());
    }
}
