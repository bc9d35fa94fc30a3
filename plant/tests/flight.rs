//! Whole-simulation checks: glide and stall, ground contact, determinism, bad commands,
//! disturbances and sensors.

use nalgebra::Vector3;
use pacflyer_plant::environment::atmosphere;
use pacflyer_plant::{
    trim, Airframe, Disturbance, InitialState, SimConfig, Simulation, Turbulence,
};

/// A roll torque of `nm` (body x) from `start_s` for `duration_s`, the only disturbance.
fn roll_torque(start_s: f64, duration_s: f64, nm: f64) -> Vec<Disturbance> {
    vec![Disturbance {
        start_s,
        duration_s,
        torque_body_nm: [nm, 0.0, 0.0],
        force_body_n: [0.0; 3],
    }]
}

fn ideal(initial: InitialState) -> SimConfig {
    SimConfig { initial, sensor_noise: false, ..SimConfig::default() }
}

const AIR_START: InitialState =
    InitialState::Air { altitude_m: 300.0, heading_deg: 0.0, airspeed_m_s: 17.0 };

/// Trimmed glide at 17 m/s: the trim's glide ratio is within 10 % of the docs/airframe.md polar
/// CL / (CD0 + CL^2 / (pi e AR)); flying it for 8 s holds airspeed within 0.3 m/s and the sink
/// rate within 5 % of the trim.
#[test]
fn trimmed_glide_speed_and_ratio() {
    let af = Airframe::pacflyer();
    let mut sim = Simulation::new(af.clone(), ideal(AIR_START));
    let rho = atmosphere(&af.environment, 488.0 + 300.0).density_kg_m3;
    let t = trim::glide(sim.model(), 17.0, rho).expect("glide trim at 17 m/s");
    let w = af.mass.total_kg() * af.environment.gravity_m_s2;
    let s = af.wing.area_m2();
    let cl = w * t.gamma_rad.cos() / (0.5 * rho * 17.0 * 17.0 * s);
    let polar =
        cl / (0.03 + cl * cl / (std::f64::consts::PI * af.wing.oswald * af.wing.aspect_ratio()));
    println!(
        "glide at 17 m/s: L/D {:.2} (polar {polar:.2}), sink {:.2} m/s, alpha {:.2} deg, elevator {:.2} deg",
        t.glide_ratio,
        -17.0 * t.gamma_rad.sin(),
        t.alpha_rad.to_degrees(),
        t.elevator_rad.to_degrees()
    );
    assert!((t.glide_ratio - polar).abs() / polar < 0.10, "L/D {} vs polar {polar}", t.glide_ratio);
    sim.set_trim(&t);
    let cmd = sim.trim_commands(&t);
    let z0 = sim.truth().position_ned_m[2];
    for _ in 0..800 {
        sim.step(&cmd, 0.01);
        let tr = sim.truth();
        assert!((tr.airspeed_m_s - 17.0).abs() < 0.3, "airspeed {}", tr.airspeed_m_s);
    }
    let sink = (sim.truth().position_ned_m[2] - z0) / 8.0;
    let expect = -17.0 * t.gamma_rad.sin();
    assert!((sink - expect).abs() / expect < 0.05, "sink {sink} vs {expect}");
}

/// The hands-off glide: with the elevator neutral the airframe trims itself between stall and
/// cruise (15-18 m/s), at a glide ratio above 14.
#[test]
fn neutral_elevator_glide_speed() {
    let af = Airframe::pacflyer();
    let sim = Simulation::new(af.clone(), ideal(AIR_START));
    let rho = atmosphere(&af.environment, 488.0 + 300.0).density_kg_m3;
    // Elevator trim falls with speed: bisect for zero.
    let (mut lo, mut hi) = (13.5, 24.0);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        let e = trim::glide(sim.model(), mid, rho).unwrap().elevator_rad;
        if e > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let t = trim::glide(sim.model(), lo, rho).unwrap();
    println!(
        "neutral-elevator glide: {:.2} m/s, L/D {:.2}, sink {:.2} m/s",
        lo,
        t.glide_ratio,
        -lo * t.gamma_rad.sin()
    );
    assert!(t.elevator_rad.abs() < 1e-3);
    assert!((15.0..=18.0).contains(&lo) && t.glide_ratio > 14.0, "{lo} m/s, L/D {}", t.glide_ratio);
}

/// Stall near 13 m/s: the lowest trimmable glide on the attached-flow branch (docs/airframe.md:
/// CL_max 1.2, about 12.5 m/s for the wing alone; tail download adds a little).
#[test]
fn stall_speed_near_13_m_s() {
    let af = Airframe::pacflyer();
    let sim = Simulation::new(af.clone(), ideal(AIR_START));
    let rho = atmosphere(&af.environment, 488.0).density_kg_m3;
    let vs = trim::stall_speed(sim.model(), rho, 0.05);
    println!("stall speed {vs:.2} m/s at rho {rho:.4}");
    assert!((12.3..=13.7).contains(&vs), "stall speed {vs}");
    // Below the stall speed no steady glide exists on the attached branch.
    let below = trim::glide(sim.model(), vs - 0.5, rho);
    assert!(below.map(|t| t.alpha_rad > trim::wing_cl_peak_alpha(sim.model())).unwrap_or(true));
}

/// A level-flight air start (cruise scenarios) is trimmed: over 3 s the airspeed stays within
/// 0.3 m/s and the altitude within 1 m holding the trim commands.
#[test]
fn level_flight_start_is_trimmed() {
    let cfg = ideal(InitialState::Air { altitude_m: 100.0, heading_deg: 90.0, airspeed_m_s: 20.0 });
    let mut sim = Simulation::new(Airframe::pacflyer(), cfg);
    let rho = atmosphere(&sim.airframe().environment, 588.0).density_kg_m3;
    let t = trim::level(sim.model(), 20.0, rho).unwrap();
    let cmd = sim.trim_commands(&t);
    let tr0 = sim.truth();
    assert!((tr0.euler_rad[2] - 90f64.to_radians()).abs() < 1e-9);
    for _ in 0..300 {
        sim.step(&cmd, 0.01);
    }
    let tr = sim.truth();
    println!(
        "level 20 m/s: thrust {:.2} N, airspeed after 3 s {:.2}, altitude {:.2}",
        t.front_thrust_n, tr.airspeed_m_s, -tr.position_ned_m[2]
    );
    assert!((tr.airspeed_m_s - 20.0).abs() < 0.3);
    assert!((tr.position_ned_m[2] + 100.0).abs() < 1.0);
    assert!(tr.velocity_ned_m_s[1] > 19.0, "flying east");
}

/// On the ground with the motors off the aircraft rests for 10 s: no drift (1 mm), no sinking
/// (gear deflection stays at its static value within 1 mm), reads about -g on the IMU.
#[test]
fn rests_on_ground_without_drift() {
    let mut sim =
        Simulation::new(Airframe::pacflyer(), ideal(InitialState::Ground { heading_deg: 45.0 }));
    let p0 = sim.truth().position_ned_m;
    let mut out = None;
    let wall = std::time::Instant::now();
    for _ in 0..1000 {
        out = Some(sim.step(&[0.0; 8], 0.01));
        assert!(sim.truth().on_ground);
    }
    let rate = 10_000.0 / wall.elapsed().as_secs_f64();
    println!("physics steps per second (1 kHz, sensors every 10 ms): {rate:.0}");
    let p1 = sim.truth().position_ned_m;
    for i in 0..3 {
        assert!((p1[i] - p0[i]).abs() < 1e-3, "drift on axis {i}: {} -> {}", p0[i], p1[i]);
    }
    let a = Vector3::from(out.unwrap().imu.accel_m_s2);
    assert!((a.norm() - 9.80665).abs() < 1e-3, "at rest |f| {}", a.norm());
    assert!(p1[2] < 0.0, "CoG above ground");
}

/// Lift-off at full throttle, then a motors-off drop from about 1 m: lands, stops bouncing
/// within 5 s, the gear never compresses by more than 12 cm (CoG stays 13 cm above ground).
#[test]
fn takes_off_and_lands() {
    let mut sim =
        Simulation::new(Airframe::pacflyer(), ideal(InitialState::Ground { heading_deg: 0.0 }));
    let mut full = sim.hover_commands();
    for c in full.iter_mut().take(3) {
        *c = 1.0;
    }
    let mut t_lift = None;
    for k in 0..300 {
        sim.step(&full, 0.01);
        if t_lift.is_none() && !sim.truth().on_ground {
            t_lift = Some(k);
        }
        if sim.truth().position_ned_m[2] < -1.0 {
            break;
        }
    }
    assert!(t_lift.is_some() && sim.truth().position_ned_m[2] < -1.0, "did not climb to 1 m");
    let mut contacts = 0;
    let mut was = false;
    let mut deepest: f64 = -1.0;
    for _ in 0..500 {
        sim.step(&[0.0; 8], 0.01);
        let tr = sim.truth();
        if tr.on_ground && !was {
            contacts += 1;
        }
        was = tr.on_ground;
        deepest = deepest.max(tr.position_ned_m[2]);
    }
    let tr = sim.truth();
    println!(
        "landing: {contacts} touchdowns, CoG lowest at {deepest:.3} m (down), final speed {:.4}",
        Vector3::from(tr.velocity_ned_m_s).norm()
    );
    assert!(tr.on_ground && Vector3::from(tr.velocity_ned_m_s).norm() < 0.01);
    assert!(contacts <= 4, "bounced {contacts} times");
    assert!(deepest < -0.13, "gear compressed too far: CoG at {deepest}");
}

fn run(
    cfg: SimConfig,
    steps: usize,
) -> (Vec<pacflyer_plant::TruthState>, Vec<pacflyer_plant::StepOutput>) {
    let mut sim = Simulation::new(Airframe::pacflyer(), cfg);
    let mut cmd = sim.hover_commands();
    let (mut truths, mut outs) = (Vec::new(), Vec::new());
    for k in 0..steps {
        cmd[5] = ((k as f32) * 0.05).sin() * 0.3;
        outs.push(sim.step(&cmd, 0.01));
        truths.push(sim.truth());
    }
    (truths, outs)
}

/// Same seed, same flight (with turbulence and noise); another seed changes the sensor noise
/// and the gusts.
#[test]
fn determinism_by_seed() {
    let air = InitialState::Air { altitude_m: 30.0, heading_deg: 0.0, airspeed_m_s: 0.0 };
    let cfg = |seed| SimConfig {
        seed,
        initial: air,
        turbulence: Some(Turbulence { intensity_m_s: 1.0, scale_m: 30.0 }),
        ..SimConfig::default()
    };
    let (t1, o1) = run(cfg(5), 200);
    let (t2, o2) = run(cfg(5), 200);
    assert_eq!(t1, t2);
    assert_eq!(o1, o2);
    let (t3, o3) = run(cfg(6), 200);
    assert_ne!(o1[10].imu, o3[10].imu);
    assert_ne!(t1[199], t3[199]);
    // Without turbulence the truth does not depend on the seed, only the sensors do.
    let calm = |seed| SimConfig { seed, initial: air, ..SimConfig::default() };
    let (a, oa) = run(calm(1), 50);
    let (b, ob) = run(calm(2), 50);
    assert_eq!(a, b);
    assert_ne!(oa[5].imu.gyro_rad_s, ob[5].imu.gyro_rad_s);
}

/// NaN and out-of-range commands are clamped (NaN -> the SAFE value) and counted.
#[test]
fn bad_commands_are_clamped_and_counted() {
    let mut sim =
        Simulation::new(Airframe::pacflyer(), ideal(InitialState::Ground { heading_deg: 0.0 }));
    sim.step(&[f32::NAN; 8], 0.01);
    assert_eq!(sim.bad_controls(), 8);
    sim.step(&[2.0, -1.0, 0.5, 3.0, -0.1, f32::INFINITY, 0.0, -7.0], 0.01);
    assert_eq!(sim.bad_controls(), 8 + 6);
    for _ in 0..50 {
        sim.step(&[f32::NAN, 0.2, 0.2, 0.0, 0.0, 0.0, 0.0, f32::NAN], 0.01);
    }
    let tr = sim.truth();
    assert!(tr.position_ned_m.iter().chain(tr.attitude_quat.iter()).all(|v| v.is_finite()));
    assert!(tr.motor_rpm[0] < 50.0, "NaN motor command means motor off: {} rpm", tr.motor_rpm[0]);
    assert!(tr.rear_tilt_rad.abs() < 1e-12);
}

/// A scripted roll torque of 2 N m for 0.5 s in hover (thesis disturbance tests) gives the
/// roll rate the inertia predicts, tau t / Ixx, within 5 %.
#[test]
fn scripted_disturbance_torque() {
    let mut cfg =
        ideal(InitialState::Air { altitude_m: 50.0, heading_deg: 0.0, airspeed_m_s: 0.0 });
    cfg.disturbances = roll_torque(0.2, 0.5, 2.0);
    let mut sim = Simulation::new(Airframe::pacflyer(), cfg);
    for _ in 0..70 {
        sim.step(&sim.hover_commands(), 0.01);
    }
    let p = sim.truth().rates_body_rad_s[0];
    let expect = 2.0 * 0.5 / 2.15;
    println!("roll rate after the disturbance {p:.4} rad/s (rigid body {expect:.4})");
    assert!((p - expect).abs() / expect < 0.05);
}

/// Sensors with noise: gyro noise at rest is 0.05 deg/s RMS (10 %); GPS at 5 Hz; baro,
/// magnetometer and airspeed at 50 Hz; the magnetometer reads the Zurich field.
#[test]
fn sensor_rates_and_noise() {
    let mut sim = Simulation::new(Airframe::pacflyer(), SimConfig::default());
    let (mut gyro, mut n_gps, mut n_baro, mut n_mag, mut n_as) = (Vec::new(), 0, 0, 0, 0);
    let mut mag_sum = Vector3::<f64>::zeros();
    for _ in 0..1000 {
        let o = sim.step(&[0.0; 8], 0.01);
        gyro.push(o.imu.gyro_rad_s[0]);
        n_gps += o.gps.is_some() as u32;
        n_baro += o.baro.is_some() as u32;
        n_as += o.airspeed.is_some() as u32;
        if let Some(m) = o.mag {
            n_mag += 1;
            mag_sum += Vector3::from(m.field_gauss);
        }
    }
    let mean = gyro.iter().sum::<f64>() / gyro.len() as f64;
    let rms = (gyro.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / gyro.len() as f64).sqrt();
    assert!((rms.to_degrees() - 0.05).abs() < 0.005, "gyro noise {} deg/s", rms.to_degrees());
    // The first samples come with the first step, then one per period.
    assert_eq!((n_gps, n_baro, n_mag, n_as), (51, 501, 501, 501));
    let m: Vector3<f64> = mag_sum / n_mag as f64;
    let earth: Vector3<f64> = Vector3::new(0.216, 0.014, 0.42);
    assert!((m.norm() - earth.norm()).abs() < 0.002, "mag {m:?}");
}

/// GPS latency: in level flight north at 20 m/s the fix trails the truth by 0.15 s * 20 m/s.
#[test]
fn gps_latency_in_flight() {
    let cfg = ideal(InitialState::Air { altitude_m: 100.0, heading_deg: 0.0, airspeed_m_s: 20.0 });
    let mut sim = Simulation::new(Airframe::pacflyer(), cfg);
    let rho = atmosphere(&sim.airframe().environment, 588.0).density_kg_m3;
    let cmd = sim.trim_commands(&trim::level(sim.model(), 20.0, rho).unwrap());
    let mut checked = 0;
    for _ in 0..100 {
        let o = sim.step(&cmd, 0.01);
        if let Some(g) = o.gps {
            if sim.time_us() > 300_000 {
                let ned = pacflyer_plant::geo::geodetic_to_ned(
                    &sim.config().origin,
                    g.lat_deg,
                    g.lon_deg,
                    g.alt_msl_m,
                );
                let lag = sim.truth().position_ned_m[0] - ned[0];
                assert!((lag - 3.0).abs() < 0.25, "gps lag {lag} m");
                checked += 1;
            }
        }
    }
    assert!(checked >= 3);
}

/// Control and stability signs in trimmed flight at 18 m/s, as `autopilot/src/types/actuators.rs`
/// documents them: +aileron rolls right, +elevator pitches up, +rudder yaws right, +rear tilt
/// yaws right in hover; roll rate is damped; sideslip is weathervane-stable.
#[test]
fn control_surface_and_stability_signs() {
    let cfg = ideal(InitialState::Air { altitude_m: 100.0, heading_deg: 0.0, airspeed_m_s: 18.0 });
    let sim = Simulation::new(Airframe::pacflyer(), cfg);
    let rho = atmosphere(&sim.airframe().environment, 588.0).density_kg_m3;
    let base = sim.trim_commands(&trim::level(sim.model(), 18.0, rho).unwrap());
    let (_, a0) = sim.accelerations(&base);
    assert!(a0.norm() < 1e-6, "trim is an equilibrium: {a0:?}");
    let with = |i: usize, v: f32| {
        let mut c = base;
        c[i] = v;
        sim.accelerations(&c).1
    };
    let ail = with(5, 0.5);
    let ele = with(6, 0.5);
    let rud = with(7, 0.5);
    println!("d(rates)/dt: aileron {ail:?} elevator {ele:?} rudder {rud:?}");
    assert!(ail.x > 1.0, "aileron roll {ail:?}");
    assert!(ele.y > 0.5, "elevator pitch {ele:?}");
    assert!(rud.z > 0.2, "rudder yaw {rud:?}");
    // Rear tilt in hover: positive command -> positive yaw acceleration.
    let hover = Simulation::new(
        Airframe::pacflyer(),
        ideal(InitialState::Air { altitude_m: 20.0, heading_deg: 0.0, airspeed_m_s: 0.0 }),
    );
    let mut h = hover.hover_commands();
    h[3] = 0.5;
    assert!(hover.accelerations(&h).1.z > 1.0);
}

/// Roll damping and weathervane stability: a roll rate decays and a sideslip yaws the nose
/// into the relative wind.
#[test]
fn roll_damping_and_weathervane() {
    let cfg = ideal(InitialState::Air { altitude_m: 100.0, heading_deg: 0.0, airspeed_m_s: 18.0 });
    let mut sim = Simulation::new(Airframe::pacflyer(), cfg.clone());
    let rho = atmosphere(&sim.airframe().environment, 588.0).density_kg_m3;
    let t = trim::level(sim.model(), 18.0, rho).unwrap();
    let cmd = sim.trim_commands(&t);
    // A disturbance torque spins up roll, then the wing damps it.
    let mut c2 = cfg;
    c2.disturbances = roll_torque(0.0, 0.1, 20.0);
    let mut d = Simulation::new(Airframe::pacflyer(), c2);
    let mut peak: f64 = 0.0;
    for _ in 0..60 {
        d.step(&cmd, 0.01);
        peak = peak.max(d.truth().rates_body_rad_s[0]);
    }
    let p_end = d.truth().rates_body_rad_s[0];
    println!("roll rate peak {peak:.3} rad/s, 0.5 s later {p_end:.3}");
    assert!(peak > 0.3 && p_end.abs() < 0.3 * peak);
    // A side push to the right gives sideslip (air from the right): the fin yaws the nose right.
    let mut c3 = d.config().clone();
    c3.disturbances = vec![Disturbance {
        start_s: 0.0,
        duration_s: 0.2,
        torque_body_nm: [0.0; 3],
        force_body_n: [0.0, 30.0, 0.0],
    }];
    sim = Simulation::new(Airframe::pacflyer(), c3);
    for _ in 0..30 {
        sim.step(&cmd, 0.01);
    }
    let r = sim.truth().rates_body_rad_s[2];
    println!("yaw rate after a side push {r:.3} rad/s");
    assert!(r > 0.02, "weathervane yaw {r}");
}

/// Robustness: 30 s of random commands (seeded) from a hover start, including crashes and
/// tumbling on the ground: the state stays finite and nothing sinks far into the ground.
#[test]
fn random_commands_never_break_the_state() {
    let cfg = SimConfig {
        initial: InitialState::Air { altitude_m: 15.0, heading_deg: 0.0, airspeed_m_s: 0.0 },
        turbulence: Some(Turbulence { intensity_m_s: 2.0, scale_m: 20.0 }),
        wind: pacflyer_plant::Wind { steady_ned_m_s: [3.0, -2.0, 0.0] },
        ..SimConfig::default()
    };
    let mut sim = Simulation::new(Airframe::pacflyer(), cfg);
    let mut rng = pacflyer_plant::rng::Pcg32::new(99, 3);
    let mut cmd = sim.hover_commands();
    let (mut ground_steps, mut max_alt, mut max_rate) = (0, 0.0f64, 0.0f64);
    for k in 0..3000 {
        if k % 50 == 0 {
            for (i, c) in cmd.iter_mut().enumerate() {
                let u = rng.uniform() as f32;
                *c = if i < 3 || i == 4 { u } else { 2.0 * u - 1.0 };
            }
        }
        let out = sim.step(&cmd, 0.01);
        let tr = sim.truth();
        let finite = tr
            .position_ned_m
            .iter()
            .chain(&tr.velocity_ned_m_s)
            .chain(&tr.attitude_quat)
            .chain(&out.imu.accel_m_s2)
            .all(|v| v.is_finite());
        assert!(finite, "non-finite state at step {k}: {tr:?}");
        assert!(
            tr.position_ned_m[2] < 0.05,
            "CoG {} m below ground at step {k}",
            tr.position_ned_m[2]
        );
        ground_steps += tr.on_ground as u32;
        max_alt = max_alt.max(-tr.position_ned_m[2]);
        max_rate = max_rate.max(Vector3::from(tr.rates_body_rad_s).norm());
    }
    println!("random flight: {ground_steps} steps on the ground, max altitude {max_alt:.1} m, max rate {max_rate:.1} rad/s");
    assert!(ground_steps > 0, "the random flight should have hit the ground at least once");
}

/// Steady wind: a level start at 20 m/s airspeed into a 5 m/s headwind flies 15 m/s over the
/// ground, and the pitot reads the airspeed (q = rho V^2 / 2 within 1 %); a hovering aircraft
/// is pushed downwind.
#[test]
fn steady_wind_is_air_relative() {
    let cfg = SimConfig {
        wind: pacflyer_plant::Wind { steady_ned_m_s: [-5.0, 0.0, 0.0] },
        ..ideal(InitialState::Air { altitude_m: 100.0, heading_deg: 0.0, airspeed_m_s: 20.0 })
    };
    let mut sim = Simulation::new(Airframe::pacflyer(), cfg.clone());
    let rho = atmosphere(&sim.airframe().environment, 588.0).density_kg_m3;
    let cmd = sim.trim_commands(&trim::level(sim.model(), 20.0, rho).unwrap());
    let out = sim.step(&cmd, 0.01);
    let tr = sim.truth();
    assert!(
        (tr.velocity_ned_m_s[0] - 15.0).abs() < 0.05,
        "ground speed {}",
        tr.velocity_ned_m_s[0]
    );
    assert!((tr.airspeed_m_s - 20.0).abs() < 0.05);
    let q = out.airspeed.expect("airspeed sample on the first step").diff_pressure_pa;
    let elevator = trim::level(sim.model(), 20.0, rho).unwrap().elevator_rad;
    assert!((tr.surfaces_rad[1] - elevator).abs() < 1e-6, "truth carries the elevator angle");
    let u = tr.airspeed_m_s * tr.alpha_rad.cos();
    assert!((q - 0.5 * rho * u * u).abs() / q < 0.01, "pitot {q} Pa");
    let hover_cfg = SimConfig {
        initial: InitialState::Air { altitude_m: 30.0, heading_deg: 0.0, airspeed_m_s: 0.0 },
        ..cfg
    };
    let mut h = Simulation::new(Airframe::pacflyer(), hover_cfg);
    for _ in 0..200 {
        h.step(&h.hover_commands(), 0.01);
    }
    assert!(
        h.truth().velocity_ned_m_s[0] < -0.3,
        "hover drifts downwind: {:?}",
        h.truth().velocity_ned_m_s
    );
}

/// Battery: hovering draws tens of amps (front 2 x about 16 A at about 12 V plus the rear),
/// the pack sags and discharges at the rate the current implies; endurance is minutes.
#[test]
fn hover_battery_drain() {
    let cfg = ideal(InitialState::Air { altitude_m: 30.0, heading_deg: 0.0, airspeed_m_s: 0.0 });
    let mut sim = Simulation::new(Airframe::pacflyer(), cfg);
    let v0 = sim.truth().battery_voltage_v;
    for _ in 0..1000 {
        sim.step(&sim.hover_commands(), 0.01);
    }
    let tr = sim.truth();
    let used = 1.0 - tr.battery_remaining;
    let endurance_min = 10.0 / used / 60.0;
    let currents = tr.motor_current_a;
    println!("hover: motor currents {currents:?} A, pack {v0:.2} -> {:.2} V, endurance about {endurance_min:.1} min", tr.battery_voltage_v);
    assert!(currents[0] > 10.0 && currents[0] < 25.0);
    assert!(tr.battery_current_a > 20.0 && tr.battery_current_a < currents.iter().sum::<f64>());
    assert_eq!(Airframe::pacflyer().battery.nominal_v(), 14.8);
    assert!(tr.battery_voltage_v < v0);
    assert!((5.0..20.0).contains(&endurance_min), "endurance {endurance_min} min");
}
