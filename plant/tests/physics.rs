//! Closed-form physics checks of the plant, each with its tolerance.

use nalgebra::{SVector, UnitQuaternion, Vector3};
use pacflyer_plant::motor::Motor;
use pacflyer_plant::rigid_body::{self, BodyState, MassModel};
use pacflyer_plant::sim::hover_equilibrium;
use pacflyer_plant::{rotor_forces_and_torques, Airframe, InitialState, SimConfig, Simulation};

fn ideal(initial: InitialState) -> SimConfig {
    SimConfig { initial, sensor_noise: false, ..SimConfig::default() }
}

fn weight_n(af: &Airframe) -> f64 {
    af.mass.total_kg() * af.environment.gravity_m_s2
}

/// Free fall in vacuum: z(t) = z0 + g t^2 / 2 to 1 um after 2 s; the accelerometer reads zero.
#[test]
fn free_fall_matches_closed_form() {
    let mut af = Airframe::pacflyer();
    af.environment.air_density_scale = 0.0;
    let g = af.environment.gravity_m_s2;
    let mut sim = Simulation::new(
        af,
        ideal(InitialState::Air { altitude_m: 100.0, heading_deg: 0.0, airspeed_m_s: 0.0 }),
    );
    let z0 = sim.truth().position_ned_m[2];
    let mut last = None;
    for _ in 0..200 {
        last = Some(sim.step(&[0.0; 8], 0.01));
    }
    let t = sim.time_us() as f64 * 1e-6;
    assert!((t - 2.0).abs() < 1e-12);
    let truth = sim.truth();
    let expect = z0 + 0.5 * g * t * t;
    assert!(
        (truth.position_ned_m[2] - expect).abs() < 1e-6,
        "z {} vs {expect}",
        truth.position_ned_m[2]
    );
    assert!((truth.velocity_ned_m_s[2] - g * t).abs() < 1e-9);
    let imu = last.unwrap().imu;
    for a in imu.accel_m_s2 {
        assert!(a.abs() < 1e-9, "specific force in free fall {a}");
    }
}

/// Thesis table 2.1 split (37.9/37.9/24 %) of the weight with the docs/airframe.md arms: the rotors
/// carry the weight with zero pitch and roll moment about the CoG (1e-6 N m).
#[test]
fn hover_split_has_zero_pitch_and_roll_moment() {
    let af = Airframe::pacflyer();
    let w = weight_n(&af);
    let t = [0.379 * w, 0.379 * w, 0.240 * w];
    let (f, m) = rotor_forces_and_torques(&af, t, 0.0, 0.0);
    assert!((f[2] + 0.998 * w).abs() < 1e-9, "Fz {} weight {w}", f[2]);
    assert!(m[0].abs() < 1e-9 && m[1].abs() < 1e-6, "moment {m:?}");
    // The rear rotor's drag torque alone is unbalanced in yaw: k_r * T_rear.
    assert!((m[2] - af.rear_propulsion.k_drag_m() * t[2]).abs() < 1e-9);
}

/// In the full simulation, hovering at the exact rotor equilibrium (the split within 0.1 %,
/// the rear tilt cancelling the drag-torque yaw) gives zero angular acceleration (1e-6 rad/s^2)
/// and zero vertical acceleration (1e-6 m/s^2); one second later the rates are still tiny.
#[test]
fn hover_equilibrium_in_simulation() {
    let af = Airframe::pacflyer();
    let mut sim = Simulation::new(
        af.clone(),
        ideal(InitialState::Air { altitude_m: 50.0, heading_deg: 30.0, airspeed_m_s: 0.0 }),
    );
    let cmd = sim.hover_commands();
    let (lin, ang) = sim.accelerations(&cmd);
    println!("hover: commands {cmd:?}, linear acc {lin:?}, angular acc {ang:?}");
    assert!(ang.norm() < 1e-6, "angular acceleration {ang:?}");
    assert!(lin.z.abs() < 1e-6, "vertical acceleration {}", lin.z);
    let (thrust, alpha) = hover_equilibrium(&af);
    let w = weight_n(&af);
    let split = [0.379 / 0.998, 0.379 / 0.998, 0.240 / 0.998];
    for i in 0..3 {
        assert!(
            (thrust[i] / w - split[i]).abs() < 1e-3,
            "rotor {i}: {} of the weight",
            thrust[i] / w
        );
    }
    println!("hover thrusts {thrust:?} N, yaw-balancing rear tilt {:.3} deg", alpha.to_degrees());
    assert!(alpha < 0.0 && alpha.to_degrees() > -1.5);
    for _ in 0..100 {
        sim.step(&sim.hover_commands(), 0.01);
    }
    let tr = sim.truth();
    let rates = Vector3::from(tr.rates_body_rad_s).norm();
    assert!(rates < 0.01, "rates after 1 s {rates}");
    assert!((tr.position_ned_m[2] + 50.0).abs() < 0.05, "altitude drift {}", tr.position_ned_m[2]);
}

/// Torque-free rotation with the full inertia (incl. Ixz): RK4 at 1 kHz for 10 s keeps the
/// inertial angular momentum to 1e-9 relative and the kinetic energy to 1e-9 relative.
#[test]
fn torque_free_rotation_conserves_momentum_and_energy() {
    let af = Airframe::pacflyer();
    let m = &af.mass;
    let mass = MassModel::new(m.mass_kg, m.ixx_kg_m2, m.iyy_kg_m2, m.izz_kg_m2, m.ixz_kg_m2);
    let mut b =
        BodyState::at_rest(Vector3::zeros(), UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0));
    b.rates_body_rad_s = Vector3::new(1.5, -2.0, 3.0);
    let (h0, e0) = (b.angular_momentum_ned(&mass), b.rotational_energy_j(&mass));
    let mut x = SVector::<f64, 13>::zeros();
    b.pack(&mut x);
    let zero = Vector3::zeros();
    for _ in 0..10_000 {
        x = rigid_body::rk4(&x, 1e-3, |s| {
            let mut d = SVector::<f64, 13>::zeros();
            rigid_body::derivative(&BodyState::unpack(s), &mass, &zero, &zero, &zero, 0.0)
                .pack(&mut d);
            d
        });
        let mut s = BodyState::unpack(&x);
        s.normalize();
        s.pack(&mut x);
    }
    let b1 = BodyState::unpack(&x);
    let dh = (b1.angular_momentum_ned(&mass) - h0).norm() / h0.norm();
    let de = (b1.rotational_energy_j(&mass) - e0).abs() / e0;
    println!("torque-free 10 s: |dH|/|H| = {dh:.2e}, |dE|/E = {de:.2e}");
    assert!(dh < 1e-9 && de < 1e-9, "dH {dh} dE {de}");
    // The rates really changed (the body tumbles; a constant-rate bug would pass otherwise).
    assert!((b1.rates_body_rad_s - b.rates_body_rad_s).norm() > 0.1);
}

/// Motor (thesis eq. 3.1.3): steady speed and current against the closed form from kV, Ri, I0
/// and d; the step response's 63 % time against the linearised time constant
/// J / (k_tau/(kV Ri) + 2 d w) within 3 %; saturation at table 3.2's 6500 rpm / 27 N.
#[test]
fn motor_step_response_and_steady_state() {
    let af = Airframe::pacflyer();
    for p in [&af.front_propulsion, &af.rear_propulsion] {
        let m = Motor::new(p, &af.esc);
        let kv = p.kv_rpm_v * std::f64::consts::PI / 30.0;
        assert!((m.k_tau_nm_a - 1.0 / kv).abs() < 1e-15);
        let v = 14.8;
        let (rpm, thrust, current) = m.steady_state(0.6, v);
        let w = Motor::rad_s(rpm);
        let u = v * 0.6f64.sqrt() * m.cap_voltage_v() / af.esc.calibration_voltage_v;
        // Closed form: torque balance I k_tau = I0 k_tau + d w^2 and Ohm's law U = w/kV + I Ri.
        let i_expect = p.i0_a + p.static_torque_coefficient_nm_s2() * w * w * kv;
        assert!((current - i_expect).abs() < 1e-9, "current {current} vs {i_expect}");
        assert!(
            (u - (w / kv + current * p.ri_ohm)).abs() < 1e-9,
            "U {u} vs {}",
            w / kv + current * p.ri_ohm
        );
        assert!((thrust - p.b_n_s2 * w * w).abs() < 1e-9);

        // Step from 50 % to 55 % of that voltage, integrate eq. 3.1.3 with RK4 at 10 kHz.
        let (u0, u1) = (0.5 * u, 0.55 * u);
        let (w0, w1) = (m.steady_speed_rad_s(u0), m.steady_speed_rad_s(u1));
        let tau = m.time_constant_s(0.5 * (w0 + w1));
        let target = w0 + (1.0 - (-1.0f64).exp()) * (w1 - w0);
        let (mut speed, mut t, h) = (w0, 0.0, 1e-4);
        while speed < target {
            let f = |s: f64| m.acceleration_rad_s2(s, u1, m.drag_torque_nm(s));
            let k1 = f(speed);
            let k2 = f(speed + 0.5 * h * k1);
            let k3 = f(speed + 0.5 * h * k2);
            let k4 = f(speed + h * k3);
            speed += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            t += h;
        }
        println!("motor kV {}: tau measured {:.4} s, linearised {:.4} s", p.kv_rpm_v, t, tau);
        assert!((t - tau).abs() / tau < 0.03, "time constant {t} vs {tau}");
        // At standstill the no-load friction holds the rotor below U = I0 Ri.
        assert_eq!(m.acceleration_rad_s2(0.0, 0.9 * p.i0_a * p.ri_ohm, 0.0), 0.0);
        assert!(m.acceleration_rad_s2(0.0, 1.1 * p.i0_a * p.ri_ohm, 0.0) > 0.0);
        // Full throttle at or above the nominal pack voltage is the table 3.2 saturation; a
        // nearly empty pack (3.3 V per cell) gives less, about (13.2 / 14.8)^2.
        assert!(m.steady_state(1.0, 13.2).1 < 0.85 * m.steady_state(1.0, 16.8).1);
        let (rpm_max, t_max, _) = m.steady_state(1.0, 16.8);
        assert!((rpm_max - p.max_rpm).abs() < 1e-6, "rpm cap {rpm_max}");
        assert!((t_max - p.b_n_s2 * Motor::rad_s(p.max_rpm).powi(2)).abs() < 1e-9);
    }
}

/// The motors inside the simulation reach the bench steady state (on the ground, no inflow):
/// rpm within 0.5 % and current within 2 % of `Motor::steady_state` at the sagged voltage.
#[test]
fn simulated_motor_reaches_bench_steady_state() {
    let af = Airframe::pacflyer();
    let mut sim = Simulation::new(af.clone(), ideal(InitialState::Ground { heading_deg: 0.0 }));
    let cmd = [0.3f32, 0.3, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..150 {
        sim.step(&cmd, 0.01);
    }
    let tr = sim.truth();
    for (i, p) in
        [&af.front_propulsion, &af.front_propulsion, &af.rear_propulsion].iter().enumerate()
    {
        let m = Motor::new(p, &af.esc);
        let (rpm, _, current) = m.steady_state(0.3, tr.battery_voltage_v);
        assert!(
            (tr.motor_rpm[i] - rpm).abs() / rpm < 0.005,
            "motor {i}: {} vs {rpm}",
            tr.motor_rpm[i]
        );
        assert!((tr.motor_current_a[i] - current).abs() / current < 0.02);
    }
    assert!(tr.on_ground, "30 % throttle must not lift off");
}

/// Eq. 3.1.4 for given rotor forces, tilt alpha = 0.2 rad, rotors up: the exact model against
/// the thesis's rows written out (with this plant's sign of alpha, see plant/README.md).
#[test]
fn eq_3_1_4_torques_for_given_forces() {
    let af = Airframe::pacflyer();
    let g = &af.geometry;
    let (kf, kr) = (af.front_propulsion.k_drag_m(), af.rear_propulsion.k_drag_m());
    let (ffr, ffl, fr, a): (f64, f64, f64, f64) = (20.0, 17.0, 12.0, 0.2);
    let (f, m) = rotor_forces_and_torques(&af, [ffr, ffl, fr], 0.0, a);
    let expect_f = [0.0, -fr * a.sin(), -ffr - ffl - fr * a.cos()];
    let expect_m = [
        -ffr * g.l_s_m + ffl * g.l_s_m,
        ffr * g.l_f_m + ffl * g.l_f_m - fr * a.cos() * g.l_b_m + kr * fr * a.sin(),
        -kf * ffr + kf * ffl + kr * fr * a.cos() + fr * a.sin() * g.l_b_m,
    ];
    for i in 0..3 {
        assert!((f[i] - expect_f[i]).abs() < 1e-12, "F[{i}] {} vs {}", f[i], expect_f[i]);
        assert!((m[i] - expect_m[i]).abs() < 1e-12, "tau[{i}] {} vs {}", m[i], expect_m[i]);
    }
    // Front rotors fully forward: thrust along +x, differential thrust yaws.
    let (f, m) = rotor_forces_and_torques(&af, [10.0, 8.0, 0.0], std::f64::consts::FRAC_PI_2, 0.0);
    assert!((f[0] - 18.0).abs() < 1e-12 && f[2].abs() < 1e-12);
    assert!((m[2] - g.l_s_m * (8.0 - 10.0)).abs() < 1e-12);
    assert!((m[0] - kf * (10.0 - 8.0)).abs() < 1e-12, "drag torques now act in roll");
}

/// The thesis's small-angle mixer (docs/airframe.md matrix) against the exact model: within 2 % of
/// the larger torque components at alpha = 5 deg (the error analysis of eq. 3.2.5-3.2.7).
#[test]
fn small_angle_mixer_error_is_small_at_small_tilt() {
    let af = Airframe::pacflyer();
    let g = &af.geometry;
    let (kf, kr) = (af.front_propulsion.k_drag_m(), af.rear_propulsion.k_drag_m());
    let (ffr, ffl, fr, a) = (19.0, 18.0, 12.0, 5f64.to_radians());
    let (_, m) = rotor_forces_and_torques(&af, [ffr, ffl, fr], 0.0, a);
    let mixer_ty = g.l_f_m * (ffr + ffl) - g.l_b_m * fr;
    let mixer_tz = -kf * ffr + kf * ffl + kr * fr + g.l_b_m * fr * a;
    assert!((m[1] - mixer_ty).abs() < 0.02 * (g.l_b_m * fr), "ty {} vs {mixer_ty}", m[1]);
    assert!((m[2] - mixer_tz).abs() < 0.02 * m[2].abs(), "tz {} vs {mixer_tz}", m[2]);
}

/// Rotor loads of the hovering aircraft through the model's own derivative (speeds of the exact
/// hover equilibrium at 588 m MSL, still air) and the same state in air of 0.8 x that density.
/// Returns the model's auxiliary outputs, the motor accelerations and the applied voltages.
fn hover_rotor_aux(rho: f64) -> (pacflyer_plant::model::Aux, [f64; 3], [f64; 3]) {
    use pacflyer_plant::model::{Inputs, StateVec};
    use pacflyer_plant::rigid_body::BODY_STATES;
    let af = Airframe::pacflyer();
    let sim = Simulation::new(
        af.clone(),
        ideal(InitialState::Air { altitude_m: 100.0, heading_deg: 0.0, airspeed_m_s: 0.0 }),
    );
    let model = sim.model();
    let w = sim.hover_speeds_rad_s();
    let mut x = StateVec::zeros();
    BodyState::at_rest(Vector3::new(0.0, 0.0, -100.0), UnitQuaternion::identity()).pack(&mut x);
    for i in 0..3 {
        x[BODY_STATES + i] = w[i];
    }
    let u = Inputs { applied_v: sim.hover_voltages_v(), rho_kg_m3: rho, ..Inputs::default() };
    let (dx, aux) = model.derivative(&x, &u);
    let acc = [dx[BODY_STATES], dx[BODY_STATES + 1], dx[BODY_STATES + 2]];
    (aux, acc, u.applied_v)
}

/// Momentum theory bounds the rotors: in hover each one's figure of merit, momentum theory's
/// ideal power T^1.5 / sqrt(2 rho A) over the model's shaft power, is at most 0.8 (the
/// airframe's 0.70, docs/airframe.md); each motor's electrical power exceeds its shaft power.
/// At 0.8 x the density and the same speeds, thrust and shaft power are 0.8 x (1e-9) and the
/// figure of merit is unchanged.
#[test]
fn rotors_obey_momentum_theory_and_scale_with_density() {
    use pacflyer_plant::environment::atmosphere;
    use pacflyer_plant::rotor::ideal_hover_power_w;
    let af = Airframe::pacflyer();
    let rho = atmosphere(&af.environment, 488.0 + 100.0).density_kg_m3;
    let (aux, motor_acc, volts) = hover_rotor_aux(rho);
    let (thin, _, _) = hover_rotor_aux(0.8 * rho);
    let (hover_t, _) = hover_equilibrium(&af);
    let props = [&af.front_propulsion, &af.front_propulsion, &af.rear_propulsion];
    let area = props.map(|p| std::f64::consts::PI * p.diameter_m * p.diameter_m / 4.0);
    for i in 0..3 {
        let t = aux.thrust_n[i];
        let p = aux.shaft_power_w[i];
        let fm = ideal_hover_power_w(t, rho, area[i]) / p;
        let electrical = aux.motor_current_a[i] * volts[i];
        println!(
            "rotor {i}: thrust {t:.2} N, shaft {p:.1} W, electrical {electrical:.1} W, FM {fm:.3}"
        );
        assert!((t - hover_t[i]).abs() < 1e-6 * hover_t[i], "thrust {t} vs {}", hover_t[i]);
        assert!(fm <= 0.8 && fm > 0.5, "figure of merit {fm}");
        assert!((fm - props[i].figure_of_merit).abs() < 1e-9);
        assert!(electrical > p, "electrical {electrical} W vs shaft {p} W");
        assert!(motor_acc[i].abs() < 1e-6, "hover voltage holds the speed: {}", motor_acc[i]);
        assert!((thin.thrust_n[i] / t - 0.8).abs() < 1e-9, "thrust ratio {}", thin.thrust_n[i] / t);
        let pr = thin.shaft_power_w[i] / p;
        assert!((pr - 0.8).abs() < 1e-9, "power ratio {pr}");
        let fm_thin =
            ideal_hover_power_w(thin.thrust_n[i], 0.8 * rho, area[i]) / thin.shaft_power_w[i];
        assert!((fm_thin - fm).abs() < 1e-9, "figure of merit at 0.8 rho {fm_thin}");
    }
}
