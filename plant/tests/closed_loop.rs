//! The thesis's hover mixer (airframe.md, eq. 3.2.3) with a plain PD attitude/altitude loop on
//! ground truth holds the plant in hover, rejects a roll disturbance and follows a yaw step. This checks that the
//! plant's sign conventions (rotation directions, rear tilt -> yaw) match the mixer.

use nalgebra::{Matrix4, Vector4};
use pacflyer_plant::motor::Motor;
use pacflyer_plant::{Airframe, Disturbance, InitialState, SimConfig, Simulation};

struct Hover {
    inv: Matrix4<f64>,
    motors: [Motor; 3],
    b: [f64; 3],
}

impl Hover {
    fn new(af: &Airframe) -> Hover {
        let g = &af.geometry;
        let (kf, kr) = (af.front_propulsion.k_drag_m, af.rear_propulsion.k_drag_m);
        // Rows: total upward thrust, roll, pitch, yaw; columns: F_fr, F_fl, F_rear, F_rear*alpha.
        let a = Matrix4::new(
            1.0, 1.0, 1.0, 0.0, //
            -g.l_s_m, g.l_s_m, 0.0, 0.0, //
            g.l_f_m, g.l_f_m, -g.l_b_m, 0.0, //
            -kf, kf, kr, g.l_b_m,
        );
        let front = Motor::new(&af.front_propulsion, &af.esc);
        let rear = Motor::new(&af.rear_propulsion, &af.esc);
        let b = [front.b_n_s2, front.b_n_s2, rear.b_n_s2];
        Hover { inv: a.try_inverse().unwrap(), motors: [front.clone(), front, rear], b }
    }

    /// Wire commands for thrust (N, up) and body torques, at battery voltage `v`.
    fn commands(&self, thrust: f64, torque: [f64; 3], v: f64) -> [f32; 8] {
        let f = self.inv * Vector4::new(thrust, torque[0], torque[1], torque[2]);
        let mut c = [0.0f32; 8];
        for i in 0..3 {
            let w = (f[i].max(0.0) / self.b[i]).sqrt();
            c[i] = self.motors[i].command_for_speed(w, v) as f32;
        }
        let alpha = if f[2] > 0.1 { f[3] / f[2] } else { 0.0 };
        c[3] = (alpha.to_degrees() / 15.0).clamp(-1.0, 1.0) as f32;
        c
    }
}

#[test]
fn thesis_mixer_holds_hover_rejects_a_roll_kick_and_yaws_right() {
    let af = Airframe::pacflyer();
    let mut cfg = SimConfig {
        initial: InitialState::Air { altitude_m: 20.0, heading_deg: 0.0, airspeed_m_s: 0.0 },
        sensor_noise: false,
        ..SimConfig::default()
    };
    cfg.disturbances = vec![Disturbance {
        start_s: 2.0,
        duration_s: 0.5,
        torque_body_nm: [5.0, 0.0, 0.0],
        force_body_n: [0.0; 3],
    }];
    let mut sim = Simulation::new(af.clone(), cfg);
    let hover = Hover::new(&af);
    let m = &af.mass;
    let weight = m.total_kg() * af.environment.gravity_m_s2;
    let (mut peak_roll, mut max_alt_err) = (0.0f64, 0.0f64);
    for k in 0..1000 {
        // After 5 s, a yaw step of 0.5 rad (nose right): only the rear tilt can make it.
        let yaw_ref = if k >= 500 { 0.5 } else { 0.0 };
        let tr = sim.truth();
        let [roll, pitch, yaw] = tr.euler_rad;
        let [p, q, r] = tr.rates_body_rad_s;
        let (wn, zeta) = (6.0, 1.0);
        let torque = [
            m.ixx_kg_m2 * (-wn * wn * roll - 2.0 * zeta * wn * p),
            m.iyy_kg_m2 * (-wn * wn * pitch - 2.0 * zeta * wn * q),
            m.izz_kg_m2 * (-4.0 * (yaw - yaw_ref) - 4.0 * r),
        ];
        let z_err = tr.position_ned_m[2] + 20.0;
        let thrust = (weight + m.total_kg() * (4.0 * z_err + 4.0 * tr.velocity_ned_m_s[2]))
            / (roll.cos() * pitch.cos());
        let cmd = hover.commands(thrust, torque, tr.battery_voltage_v);
        sim.step(&cmd, 0.01);
        if k > 100 {
            peak_roll = peak_roll.max(roll.abs());
            max_alt_err = max_alt_err.max(z_err.abs());
        }
    }
    let tr = sim.truth();
    println!(
        "closed-loop hover: peak roll {:.3} rad after a 5 N m / 0.5 s kick, final roll {:.4}, pitch {:.4}, yaw {:.4}, max altitude error {max_alt_err:.3} m",
        peak_roll, tr.euler_rad[0], tr.euler_rad[1], tr.euler_rad[2]
    );
    assert!(peak_roll > 0.01 && peak_roll < 0.3, "peak roll {peak_roll}");
    assert!(tr.euler_rad[0].abs() < 0.01 && tr.euler_rad[1].abs() < 0.01, "{:?}", tr.euler_rad);
    assert!((tr.euler_rad[2] - 0.5).abs() < 0.03, "yaw step reached {}", tr.euler_rad[2]);
    assert!(max_alt_err < 0.5, "altitude error {max_alt_err}");
}
