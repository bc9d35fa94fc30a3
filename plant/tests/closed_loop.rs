//! The thesis's hover mixer (docs/airframe.md, eq. 3.2.3) with a plain PD attitude/altitude loop on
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
        let (kf, kr) = (af.front_propulsion.k_drag_m(), af.rear_propulsion.k_drag_m());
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

/// Hover -> cruise as the thesis flew it (§5.2), on ground truth with the hover loop above,
/// the w(tilt) weighting and plain cruise surface loops: tilt the front rotors to 20 deg, let
/// the aircraft accelerate to 14 m/s, tilt fully forward, stop the rear rotor. The plant must
/// make this flyable: after 13 s the rotors are forward, the speed is cruise-like (> 17 m/s),
/// wings level, the altitude within 10 m of the start and the pitch never beyond 35 deg (the
/// front rotors' lift ahead of the CoG pitches the nose up while the rear rotor spins down).
#[test]
fn hover_to_cruise_transition_is_flyable() {
    let af = Airframe::pacflyer();
    let cfg = SimConfig {
        initial: InitialState::Air { altitude_m: 30.0, heading_deg: 0.0, airspeed_m_s: 0.0 },
        sensor_noise: false,
        ..SimConfig::default()
    };
    let mut sim = Simulation::new(af.clone(), cfg);
    let hover = Hover::new(&af);
    let m = &af.mass;
    let weight = m.total_kg() * af.environment.gravity_m_s2;
    let mut tilt_cmd = 0.0f32;
    let (mut min_alt, mut max_pitch) = (f64::MAX, 0.0f64);
    for k in 0..1300 {
        let t = k as f64 * 0.01;
        let tr = sim.truth();
        let [roll, pitch, yaw] = tr.euler_rad;
        let [p, q, r] = tr.rates_body_rad_s;
        let tilt = tr.front_tilt_rad;
        // Thesis hover weighting: 1 below 20 deg tilt, 0 above 40 deg.
        let w_hover = (1.0 - (tilt.to_degrees() - 20.0) / 20.0).clamp(0.0, 1.0);
        let speed = tr.airspeed_m_s;
        if t > 2.0 && tilt_cmd < 20.0 / 90.0 {
            tilt_cmd = 20.0 / 90.0;
        }
        if speed > 14.0 {
            tilt_cmd = 1.0;
        }
        let z_err = tr.position_ned_m[2] + 30.0;
        let vz = tr.velocity_ned_m_s[2];
        let mut cmd = [0.0f32; 8];
        if w_hover > 0.0 {
            let torque = [
                w_hover * m.ixx_kg_m2 * (-36.0 * roll - 12.0 * p),
                w_hover * m.iyy_kg_m2 * (-36.0 * pitch - 12.0 * q),
                w_hover * m.izz_kg_m2 * (-4.0 * yaw - 4.0 * r),
            ];
            // The wing takes over the weight as the speed approaches the stall speed.
            let wing_share = 0.8 * (speed / 14.0).powi(2).min(1.0);
            let up = (weight * (1.0 - wing_share) + m.total_kg() * (4.0 * z_err + 4.0 * vz))
                / (roll.cos() * pitch.cos() * tilt.min(20f64.to_radians()).cos());
            cmd = hover.commands(w_hover * up, torque, tr.battery_voltage_v);
            cmd[2] *= w_hover as f32;
        }
        cmd[4] = tilt_cmd;
        // Cruise surfaces, speed-scaled (thesis §4.2.2): pitch 3 deg + altitude, wings level.
        let pitch_ref = (3f64.to_radians() + 0.05 * z_err).clamp(-0.2, 0.25);
        let sigma = (15.0 / speed.max(5.0)).powi(2).min(4.0);
        cmd[6] = (sigma * (2.0 * (pitch_ref - pitch) - 0.5 * q)).clamp(-1.0, 1.0) as f32;
        cmd[5] = (sigma * (-1.5 * roll - 0.3 * p)).clamp(-1.0, 1.0) as f32;
        cmd[7] = (sigma * (-0.5 * r)).clamp(-1.0, 1.0) as f32;
        if w_hover < 1.0 {
            // Moderate thrust while tilting (the front rotors' lift sits ahead of the CoG and
            // the rear rotor is spinning down), speed-hold once fully forward.
            let cruise = if tilt < 80f64.to_radians() {
                0.45
            } else {
                (0.6 + 0.1 * (18.0 - speed)).clamp(0.0, 1.0) as f32
            };
            let blend = w_hover as f32;
            let c = blend * 0.5 * (cmd[0] + cmd[1]) + (1.0 - blend) * cruise;
            cmd[0] = c;
            cmd[1] = c;
        }
        sim.step(&cmd, 0.01);
        min_alt = min_alt.min(-tr.position_ned_m[2]);
        max_pitch = max_pitch.max(pitch.abs());
        if k % 100 == 0 {
            println!(
                "t {t:5.2} tilt {:5.1} deg, airspeed {speed:5.2}, alt {:6.2}, pitch {:6.2}, alpha {:6.2}, thrust {:.1} {:.1} {:.1} N",
                tilt.to_degrees(),
                -tr.position_ned_m[2],
                pitch.to_degrees(),
                tr.alpha_rad.to_degrees(),
                tr.thrust_n[0],
                tr.thrust_n[1],
                tr.thrust_n[2]
            );
        }
    }
    let tr = sim.truth();
    let alt = -tr.position_ned_m[2];
    assert!((tr.front_tilt_rad.to_degrees() - 90.0).abs() < 0.1);
    assert!(tr.airspeed_m_s > 17.0, "airspeed {}", tr.airspeed_m_s);
    assert!((alt - 30.0).abs() < 10.0 && min_alt > 25.0, "altitude {alt}, lowest {min_alt}");
    assert!(tr.euler_rad[0].abs() < 2f64.to_radians(), "roll {}", tr.euler_rad[0]);
    assert!(tr.motor_rpm[2] < 100.0, "rear rotor stopped in cruise");
    println!("largest pitch excursion {:.1} deg", max_pitch.to_degrees());
    assert!(max_pitch < 35f64.to_radians(), "pitch excursion {}", max_pitch.to_degrees());
}
