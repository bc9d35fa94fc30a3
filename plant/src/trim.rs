//! Trim: steady wings-level flight solved on the full model by Newton iteration.
//!
//! `glide`: motors off, front rotors forward, unknowns angle of attack, flight-path angle and
//! elevator. `level`: front motors on (tilted forward, rear off), unknowns angle of attack,
//! front motor speed and elevator. Residuals: NED accelerations (x, z) and pitch acceleration.
//! `stall_speed` lowers the glide speed by continuation until the trim leaves the attached
//! branch: the lowest steady 1-g-ish glide the airframe can hold.

use crate::aero::Surfaces;
use crate::airframe::Airframe;
use crate::model::{Inputs, Model, StateVec};
use crate::rigid_body::{BodyState, BODY_STATES};
use crate::rotor;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// A trimmed flight condition (heading north, still air).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trim {
    pub airspeed_m_s: f64,
    pub alpha_rad: f64,
    /// Flight-path angle (negative = descending).
    pub gamma_rad: f64,
    pub pitch_rad: f64,
    /// Elevator angle in the actuator convention (positive = trailing edge up).
    pub elevator_rad: f64,
    /// Front motor speed (0 in a glide).
    pub front_motor_rad_s: f64,
    /// Total front thrust (0 in a glide).
    pub front_thrust_n: f64,
    /// Voltage each front ESC applies to hold the motor speed against the rotor's torque.
    pub front_motor_voltage_v: f64,
    /// Electrical power of both front motors (winding current x applied voltage).
    pub front_electrical_power_w: f64,
    /// Horizontal distance per height lost, -1/tan(gamma) (infinite in level flight).
    pub glide_ratio: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Glide,
    Level,
}

fn state_and_inputs(
    model: &Model,
    kind: Kind,
    v: f64,
    z: &Vector3<f64>,
    rho: f64,
) -> (StateVec, Inputs) {
    let alpha = z[0];
    let (gamma, motor) = match kind {
        Kind::Glide => (z[1], 0.0),
        Kind::Level => (0.0, z[1].max(0.0)),
    };
    let theta = alpha + gamma;
    let body = BodyState {
        pos_ned_m: Vector3::new(0.0, 0.0, -1000.0),
        vel_ned_m_s: Vector3::new(v * gamma.cos(), 0.0, -v * gamma.sin()),
        quat: *UnitQuaternion::from_euler_angles(0.0, theta, 0.0).quaternion(),
        rates_body_rad_s: Vector3::zeros(),
    };
    let mut x = StateVec::zeros();
    body.pack(&mut x);
    x[BODY_STATES] = motor;
    x[BODY_STATES + 1] = motor;
    let uv = if motor > 0.0 {
        // The voltage that holds the motor speed against the rotor torque in this inflow.
        let v_air_body = body.attitude().inverse() * body.vel_ned_m_s;
        let axis = rotor::thrust_axes(std::f64::consts::FRAC_PI_2, 0.0)[0];
        let load = model.rotor_loads(0, motor, &v_air_body, &Vector3::zeros(), &axis, rho);
        model.motors[0].voltage_for_load_v(motor, load.torque_nm)
    } else {
        0.0
    };
    let inputs = Inputs {
        applied_v: [uv, uv, 0.0],
        front_tilt_rad: std::f64::consts::FRAC_PI_2,
        rear_tilt_rad: 0.0,
        surfaces: Surfaces { aileron_rad: 0.0, elevator_rad: z[2], rudder_rad: 0.0 },
        rho_kg_m3: rho,
        ..Inputs::default()
    };
    (x, inputs)
}

fn residual(model: &Model, kind: Kind, v: f64, z: &Vector3<f64>, rho: f64) -> Vector3<f64> {
    let (x, u) = state_and_inputs(model, kind, v, z, rho);
    let (dx, _) = model.derivative(&x, &u);
    Vector3::new(dx[3], dx[5], dx[11])
}

fn solve(
    model: &Model,
    kind: Kind,
    v: f64,
    rho: f64,
    guess: Vector3<f64>,
) -> Result<Vector3<f64>, String> {
    let mut z = guess;
    let step_limit = Vector3::new(0.03, if kind == Kind::Glide { 0.03 } else { 50.0 }, 0.03);
    for _ in 0..60 {
        let r = residual(model, kind, v, &z, rho);
        if r.norm() < 1e-9 {
            return Ok(z);
        }
        let mut jac = Matrix3::zeros();
        for k in 0..3 {
            let h = if kind == Kind::Level && k == 1 { 1e-3 } else { 1e-7 };
            let mut zp = z;
            zp[k] += h;
            let col = (residual(model, kind, v, &zp, rho) - r) / h;
            jac.set_column(k, &col);
        }
        let Some(inv) = jac.try_inverse() else {
            return Err(format!("trim at {v:.2} m/s: singular Jacobian"));
        };
        let dz = -(inv * r);
        z += dz.zip_map(&step_limit, |d, l| d.clamp(-l, l));
        if !z.iter().all(|c| c.is_finite()) {
            return Err(format!("trim at {v:.2} m/s diverged"));
        }
    }
    Err(format!("trim at {v:.2} m/s did not converge"))
}

fn finish(model: &Model, kind: Kind, v: f64, z: Vector3<f64>, rho: f64) -> Trim {
    let (gamma, w) = match kind {
        Kind::Glide => (z[1], 0.0),
        Kind::Level => (0.0, z[1]),
    };
    let (x, u) = state_and_inputs(model, kind, v, &z, rho);
    let aux = model.derivative(&x, &u).1;
    let thrust = aux.thrust_n[0] + aux.thrust_n[1];
    let power = 2.0 * aux.motor_current_a[0] * u.applied_v[0];
    Trim {
        airspeed_m_s: v,
        alpha_rad: z[0],
        gamma_rad: gamma,
        pitch_rad: z[0] + gamma,
        elevator_rad: z[2],
        front_motor_rad_s: w,
        front_thrust_n: if kind == Kind::Glide { 0.0 } else { thrust },
        front_motor_voltage_v: u.applied_v[0],
        front_electrical_power_w: power,
        glide_ratio: if kind == Kind::Glide { -1.0 / gamma.tan() } else { f64::INFINITY },
    }
}

/// Motors-off glide at `airspeed_m_s` in air of density `rho`.
pub fn glide(model: &Model, airspeed_m_s: f64, rho: f64) -> Result<Trim, String> {
    glide_from(model, airspeed_m_s, rho, Vector3::new(0.05, -0.07, 0.0))
}

fn glide_from(model: &Model, v: f64, rho: f64, guess: Vector3<f64>) -> Result<Trim, String> {
    solve(model, Kind::Glide, v, rho, guess).map(|z| finish(model, Kind::Glide, v, z, rho))
}

/// Level flight at `airspeed_m_s` on the front rotors (tilted forward).
pub fn level(model: &Model, airspeed_m_s: f64, rho: f64) -> Result<Trim, String> {
    // Start where the propeller's zero-thrust speed is 1.4 x the airspeed (positive thrust).
    let advance = model.rotors[0].zero_thrust_advance_m;
    let w_guess = (0.7 * model.motors[0].max_w_rad_s)
        .max(1.4 * airspeed_m_s * 2.0 * std::f64::consts::PI / advance);
    solve(model, Kind::Level, airspeed_m_s, rho, Vector3::new(0.05, w_guess, 0.0))
        .map(|z| finish(model, Kind::Level, airspeed_m_s, z, rho))
}

/// Lowest trimmed glide speed on the attached-flow branch, searched downward from 20 m/s in
/// `step_m_s` decrements with warm starts (the stall speed).
pub fn stall_speed(model: &Model, rho: f64, step_m_s: f64) -> f64 {
    let alpha_peak = wing_cl_peak_alpha(model);
    let mut v = 20.0;
    let mut last = glide(model, v, rho).ok();
    let mut stall = v;
    while let Some(t) = last {
        if t.alpha_rad >= alpha_peak {
            break;
        }
        stall = v;
        v -= step_m_s;
        let guess = Vector3::new(t.alpha_rad, t.gamma_rad, t.elevator_rad);
        last = glide_from(model, v, rho, guess).ok();
    }
    stall
}

/// Angle of attack of the wing section's CL maximum (0.01 deg resolution).
pub fn wing_cl_peak_alpha(model: &Model) -> f64 {
    let sec = model.aero.wing_section();
    let mut best = (f64::MIN, 0.0);
    for i in 0..3000 {
        let a = (0.01 * i as f64).to_radians();
        let cl = sec.coefficients(a, 0.0, 0.0).0;
        if cl > best.0 {
            best = (cl, a);
        }
    }
    best.1
}

/// Exact hover equilibrium of the rotors (rotors up): front thrust (each), rear thrust and rear
/// tilt alpha such that the rotors carry the weight with zero torque about the CoG, found by
/// Newton iteration from the thesis's split (table 2.1) and alpha = 0. The result differs from
/// the split only by the tilt's cosine and the rear drag torque's pitch component (< 0.1 %).
pub fn hover_equilibrium(af: &Airframe) -> ([f64; 3], f64) {
    let w = af.mass.total_kg() * af.environment.gravity_m_s2;
    let g = &af.geometry;
    let sum = 2.0 * g.hover_share_front + g.hover_share_rear;
    let mut z =
        nalgebra::Vector3::new(g.hover_share_front / sum * w, g.hover_share_rear / sum * w, 0.0);
    let residual = |z: &nalgebra::Vector3<f64>| {
        let (f, m) = crate::rotor::forces_and_torques(af, [z[0], z[0], z[1]], 0.0, z[2]);
        nalgebra::Vector3::new(f.z + w, m.y, m.z)
    };
    for _ in 0..20 {
        let r = residual(&z);
        if r.norm() < 1e-12 {
            break;
        }
        let mut jac = nalgebra::Matrix3::zeros();
        for k in 0..3 {
            let mut zp = z;
            zp[k] += 1e-7;
            jac.set_column(k, &((residual(&zp) - r) / 1e-7));
        }
        match jac.try_inverse() {
            Some(inv) => z -= inv * r,
            None => break,
        }
    }
    ([z[0], z[0], z[1]], z[2])
}

/// Rear tilt alpha of the exact hover equilibrium (see `hover_equilibrium`).
pub fn hover_yaw_balance_tilt_rad(af: &Airframe) -> f64 {
    hover_equilibrium(af).1
}

/// One row of the level-flight trim table: what the wing and the front motors need at one
/// true airspeed (still air, density `rho` of the table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrimRow {
    pub airspeed_m_s: f64,
    pub pitch_rad: f64,
    /// Elevator angle, positive trailing edge up (the actuator convention).
    pub elevator_rad: f64,
    /// Front motor command (0..1) that holds the trim's motor voltage on a pack at `pack_v`.
    pub throttle: f64,
    pub front_thrust_n: f64,
    pub front_electrical_power_w: f64,
}

/// The level-flight trim table: elevator, throttle and pitch at each of `speeds_m_s` (true
/// airspeed) in air of density `rho`, the throttle for a pack at `pack_v`. A speed that does
/// not trim comes back as its error.
pub fn level_table(
    model: &Model,
    rho: f64,
    pack_v: f64,
    speeds_m_s: &[f64],
) -> Vec<(f64, Result<TrimRow, String>)> {
    speeds_m_s
        .iter()
        .map(|&v| {
            let row = level(model, v, rho).map(|t| TrimRow {
                airspeed_m_s: v,
                pitch_rad: t.pitch_rad,
                elevator_rad: t.elevator_rad,
                throttle: model.motors[0].command_for_voltage(t.front_motor_voltage_v, pack_v),
                front_thrust_n: t.front_thrust_n,
                front_electrical_power_w: t.front_electrical_power_w,
            });
            (v, row)
        })
        .collect()
}

/// The speeds of the trim table the tools print: 13 to 25 m/s in 1 m/s steps (from about the
/// stall speed to above the thesis's 20 m/s cruise).
pub const TABLE_SPEEDS_M_S: [f64; 13] =
    [13.0, 14.0, 15.0, 16.0, 17.0, 18.0, 19.0, 20.0, 21.0, 22.0, 23.0, 24.0, 25.0];
