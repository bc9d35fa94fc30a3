//! Simulated PacFlyer: the 6-DoF flight dynamics library (no I/O inside).
//!
//! `Simulation` steps the aircraft with the actuator commands in the wire order of
//! `autopilot/src/actuators.rs`; the building blocks live in modules with one job each.
//! Conventions: body FRD, earth NED, quaternions w,x,y,z body -> NED. See `plant/README.md`.

pub mod airframe;
pub mod motor;
pub mod sim;
// The plant process (UDP, the only I/O); owned by the plant-process work.
pub mod server;

pub use airframe::Airframe;
pub use sim::{
    AirspeedOut, BaroOut, Disturbance, GeoOrigin, GpsOut, ImuOut, InitialState, MagOut, SimConfig,
    Simulation, StepOutput, Turbulence, TruthState, Wind,
};

/// Body-frame force and torque about the CoG of the three rotors, exact for any tilt (the
/// generalisation of thesis eq. 3.1.4 that keeps the sines and cosines).
///
/// `thrust_n` = [front right, front left, rear]; `front_tilt_rad` 0 = rotors up, pi/2 =
/// forward; `rear_tilt_rad` = thesis alpha, positive tilts the rear thrust towards body -y so
/// that the yaw torque is positive (nose right), matching the mixer's `+L_b F_rear alpha` term.
/// Drag torques are k_drag * T along each spin axis (front right CW, front left CCW, rear CCW
/// seen from above). Returns (force_body_n, torque_about_cog_nm).
pub fn rotor_forces_and_torques(
    airframe: &Airframe,
    thrust_n: [f64; 3],
    front_tilt_rad: f64,
    rear_tilt_rad: f64,
) -> ([f64; 3], [f64; 3]) {
    let g = &airframe.geometry;
    let (st, ct) = front_tilt_rad.sin_cos();
    let (sa, ca) = rear_tilt_rad.sin_cos();
    // Thrust directions (unit, body frame).
    let n_front = [st, 0.0, -ct];
    let n_rear = [0.0, -sa, -ca];
    // Hub positions relative to the CoG.
    let pos = [
        [g.l_f_m, g.l_s_m, g.rotor_dz_m],
        [g.l_f_m, -g.l_s_m, g.rotor_dz_m],
        [-g.l_b_m, 0.0, g.rotor_dz_m],
    ];
    let dirs = [n_front, n_front, n_rear];
    // Body reaction to the drag torque: +k T n for a CW rotor, -k T n for CCW (seen from above).
    let spin_sign = rotor_reaction_signs(airframe);
    let k = [
        airframe.front_propulsion.k_drag_m,
        airframe.front_propulsion.k_drag_m,
        airframe.rear_propulsion.k_drag_m,
    ];
    let mut f = [0.0; 3];
    let mut tq = [0.0; 3];
    for i in 0..3 {
        let t = thrust_n[i];
        let fi = [t * dirs[i][0], t * dirs[i][1], t * dirs[i][2]];
        let r = pos[i];
        let m = [
            r[1] * fi[2] - r[2] * fi[1],
            r[2] * fi[0] - r[0] * fi[2],
            r[0] * fi[1] - r[1] * fi[0],
        ];
        for a in 0..3 {
            f[a] += fi[a];
            tq[a] += m[a] + spin_sign[i] * k[i] * t * dirs[i][a];
        }
    }
    (f, tq)
}

/// Sign of each rotor's drag-torque reaction along its thrust axis: +1 for CW seen from above,
/// -1 for CCW. The front-left rotor mirrors the front-right one.
pub fn rotor_reaction_signs(airframe: &Airframe) -> [f64; 3] {
    use airframe::Rotation;
    let s = |r: Rotation| if r == Rotation::Cw { 1.0 } else { -1.0 };
    let fr = s(airframe.front_propulsion.rotation);
    [fr, -fr, s(airframe.rear_propulsion.rotation)]
}
