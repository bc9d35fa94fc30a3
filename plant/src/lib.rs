//! Simulated PacFlyer: the 6-DoF flight dynamics library (no I/O inside).
//!
//! `Simulation` steps the aircraft with the actuator commands in the wire order of
//! `autopilot/src/types/actuators.rs`; the building blocks live in modules with one job each.
//! Conventions: body FRD, earth NED, quaternions w,x,y,z body -> NED. See `plant/MODEL.md`.

// Per-rotor / per-axis loops index several parallel arrays at once; iterators obscure that.
#![allow(clippy::needless_range_loop)]

pub mod aero;
mod aero_strips;
pub mod airframe;
pub mod battery;
pub mod config;
pub mod environment;
pub mod fastmath;
pub mod geo;
pub mod ground;
pub mod model;
pub mod motor;
pub mod outputs;
pub mod prop_wash;
pub mod rigid_body;
pub mod rng;
pub mod rotor;
pub mod sensors;
pub mod servo;
pub mod sim;
pub mod tilt;
pub mod trim;
pub mod vibration;
// The plant process (UDP, the only I/O).
pub mod server;

pub use airframe::Airframe;
pub use sim::{
    AirspeedOut, BaroOut, Disturbance, GeoOrigin, GpsOut, ImuOut, InitialState, Integrator, MagOut,
    SensorFault, SensorFaultKind, SimConfig, Simulation, StepOutput, Thermal, TruthState,
    Turbulence, Wind,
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
    let (f, t) = rotor::forces_and_torques(airframe, thrust_n, front_tilt_rad, rear_tilt_rad);
    ([f.x, f.y, f.z], [t.x, t.y, t.z])
}
