//! Rotor geometry and thrust: hub positions about the CoG, thrust axes for any tilt angle
//! (exact, no small-angle approximation), thrust b w^2 reduced by axial inflow.
//!
//! Inflow model (assumed, linear thrust coefficient in advance ratio):
//! T = b w^2 (1 - V_axial / (p w / 2 pi)), with p the axial advance per revolution at which
//! thrust vanishes. V_axial is the air speed through the disc along the thrust axis (positive
//! when the rotor moves along its thrust direction). The factor is limited to [0, 1.3]: no
//! windmilling thrust reversal, and no vortex-ring modelling in steep descents.

use crate::airframe::Airframe;
use nalgebra::Vector3;

/// Upper bound on the inflow factor in a descent into the rotor's own wake.
const MAX_INFLOW_FACTOR: f64 = 1.3;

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

/// Sign of each rotor's drag-torque reaction on the body along its thrust axis: +1 for a rotor
/// spinning CW seen from above (its spin vector points down, against the thrust), -1 for CCW.
/// The front-left rotor mirrors the front-right one.
pub fn reaction_signs(af: &Airframe) -> [f64; 3] {
    use crate::airframe::Rotation;
    let s = |r: Rotation| if r == Rotation::Cw { 1.0 } else { -1.0 };
    let fr = s(af.front_propulsion.rotation);
    [fr, -fr, s(af.rear_propulsion.rotation)]
}

/// Thrust with axial inflow (see module docs).
pub fn thrust_n(b_n_s2: f64, w_rad_s: f64, v_axial_m_s: f64, zero_thrust_advance_m: f64) -> f64 {
    if w_rad_s <= 0.0 {
        return 0.0;
    }
    let pitch_speed = zero_thrust_advance_m * w_rad_s / (2.0 * std::f64::consts::PI);
    let factor = (1.0 - v_axial_m_s / pitch_speed).clamp(0.0, MAX_INFLOW_FACTOR);
    b_n_s2 * w_rad_s * w_rad_s * factor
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
    let k =
        [af.front_propulsion.k_drag_m, af.front_propulsion.k_drag_m, af.rear_propulsion.k_drag_m];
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

    #[test]
    fn inflow_reduces_thrust() {
        let w = 600.0;
        let t0 = thrust_n(5.83e-5, w, 0.0, 0.3);
        assert!((t0 - 5.83e-5 * w * w).abs() < 1e-12);
        let pitch_speed = 0.3 * w / (2.0 * std::f64::consts::PI);
        assert!((thrust_n(5.83e-5, w, pitch_speed / 2.0, 0.3) - t0 / 2.0).abs() < 1e-9);
        assert_eq!(thrust_n(5.83e-5, w, 2.0 * pitch_speed, 0.3), 0.0);
        assert_eq!(thrust_n(5.83e-5, 0.0, 0.0, 0.3), 0.0);
    }
}
