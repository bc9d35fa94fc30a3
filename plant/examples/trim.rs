//! Prints the PacFlyer's trimmed glides, level-flight trims, stall speed, the trim table
//! (elevator, throttle, pitch against airspeed, 13-25 m/s), and the hover and
//! cruise power and endurance on the airframe's pack from the plant model:
//! `cargo run -p pacflyer-plant --example trim`.

use pacflyer_plant::environment::atmosphere;
use pacflyer_plant::model::Model;
use pacflyer_plant::motor::Motor;
use pacflyer_plant::rotor::ideal_hover_power_w;
use pacflyer_plant::{trim, Airframe, InitialState, SimConfig, Simulation};

fn main() {
    let af = Airframe::pacflyer();
    let model = Model::new(&af);
    let rho = atmosphere(&af.environment, 488.0 + 100.0).density_kg_m3;
    println!("air density {rho:.4} kg/m^3 (ISA, 588 m MSL)");
    println!(
        "speed  | glide: alpha  gamma  elevator  L/D   sink   | level: alpha elevator thrust rpm"
    );
    for v in [12.0, 13.0, 14.0, 15.0, 16.0, 18.0, 20.0, 22.0, 25.0] {
        let g = trim::glide(&model, v, rho);
        let l = trim::level(&model, v, rho);
        let gs = match g {
            Ok(t) => format!(
                "{:6.2} {:6.2} {:8.2} {:6.2} {:5.2}",
                t.alpha_rad.to_degrees(),
                t.gamma_rad.to_degrees(),
                t.elevator_rad.to_degrees(),
                t.glide_ratio,
                -v * t.gamma_rad.sin()
            ),
            Err(e) => format!("{e:38}"),
        };
        let ls = match l {
            Ok(t) => format!(
                "{:6.2} {:7.2} {:6.2} {:6.0}",
                t.alpha_rad.to_degrees(),
                t.elevator_rad.to_degrees(),
                t.front_thrust_n,
                t.front_motor_rad_s * 60.0 / (2.0 * std::f64::consts::PI)
            ),
            Err(e) => e,
        };
        println!("{v:5.1}  | {gs} | {ls}");
    }
    let vs = trim::stall_speed(&model, rho, 0.05);
    println!("stall speed (lowest attached-flow glide trim): {vs:.2} m/s");
    let (thrust, alpha) = trim::hover_equilibrium(&af);
    println!(
        "hover: thrusts {:.2} / {:.2} / {:.2} N, rear tilt {:.3} deg",
        thrust[0],
        thrust[1],
        thrust[2],
        alpha.to_degrees()
    );
    trim_table(&af, &model, rho);
    power_and_endurance(&af, &model, rho);
}

/// Elevator, throttle and pitch of level flight against true airspeed (the scenario report's
/// trim table, `scenario report --out DIR`).
fn trim_table(af: &Airframe, model: &Model, rho: f64) {
    let pack_v = af.battery.nominal_v();
    println!("level-flight trim at {pack_v:.1} V (pack nominal):");
    println!("airspeed m/s | elevator deg | throttle | pitch deg | thrust N | front power W");
    for (v, row) in trim::level_table(model, rho, pack_v, &trim::TABLE_SPEEDS_M_S) {
        match row {
            Ok(t) => println!(
                "{v:12.1} | {:12.2} | {:8.3} | {:9.2} | {:8.2} | {:13.0}",
                t.elevator_rad.to_degrees(),
                t.throttle,
                t.pitch_rad.to_degrees(),
                t.front_thrust_n,
                t.front_electrical_power_w
            ),
            Err(e) => println!("{v:12.1} | does not trim: {e}"),
        }
    }
}

/// Hover (still air, 100 m above the 488 m origin) and level cruise electrical power, and the
/// endurance they give on the whole pack capacity at its nominal voltage (no reserve).
fn power_and_endurance(af: &Airframe, model: &Model, rho: f64) {
    let sim = Simulation::new(
        af.clone(),
        SimConfig {
            initial: InitialState::Air { altitude_m: 100.0, heading_deg: 0.0, airspeed_m_s: 0.0 },
            sensor_noise: false,
            ..SimConfig::default()
        },
    );
    let (w, u) = (sim.hover_speeds_rad_s(), sim.hover_voltages_v());
    for v in [af.battery.full_v(), af.battery.nominal_v()] {
        let c: Vec<String> = (0..3)
            .map(|i| format!("{:.3}", model.motors[i].command_for_voltage(u[i], v)))
            .collect();
        println!("hover motor commands at {v:.1} V: {}", c.join(" / "));
    }
    let tau = model.motors[0].time_constant_s(w[0]);
    println!("front motor time constant at hover: {:.1} ms (bench torque)", tau * 1e3);
    let pack_v = af.battery.nominal_v();
    let capacity_ah = af.battery.capacity_mah / 1000.0;
    let endurance_min = |power_w: f64| capacity_ah / (power_w / pack_v) * 60.0;
    let mut hover_w = 0.0;
    for (i, name) in ["front right", "front left", "rear"].iter().enumerate() {
        let rotor = &model.rotors[i];
        let shaft = rotor.shaft_power_w(w[i], 0.0, 0.0, rho);
        let thrust = rotor.thrust_n(w[i], 0.0, rho);
        let current = model.motors[i].current_a(w[i], u[i]);
        let electrical = current * u[i];
        hover_w += electrical;
        println!(
            "hover {name:11}: thrust {thrust:5.2} N, {:5.0} rpm, shaft {shaft:5.1} W, FM {:.3}, motor {:.2} V {current:5.1} A = {electrical:5.1} W",
            Motor::rpm(w[i]),
            ideal_hover_power_w(thrust, rho, rotor.disc_area_m2) / shaft,
            u[i],
        );
    }
    println!(
        "hover electrical power {hover_w:.0} W: {:.1} A from the {pack_v:.1} V pack, endurance {:.1} min on {:.0} mAh",
        hover_w / pack_v,
        endurance_min(hover_w),
        af.battery.capacity_mah
    );
    for v in [15.0, 16.0, 18.0, 18.5, 20.0, 22.0] {
        match trim::level(model, v, rho) {
            Ok(t) => println!(
                "cruise {v:4.1} m/s (true): alpha {:.2} deg, thrust {:.2} N, throttle {:.3} at {:.1} V / {:.3} at {pack_v:.1} V, front electrical power {:.0} W, endurance {:.1} min",
                t.alpha_rad.to_degrees(),
                t.front_thrust_n,
                model.motors[0].command_for_voltage(t.front_motor_voltage_v, af.battery.full_v()),
                af.battery.full_v(),
                model.motors[0].command_for_voltage(t.front_motor_voltage_v, pack_v),
                t.front_electrical_power_w,
                endurance_min(t.front_electrical_power_w)
            ),
            Err(e) => println!("cruise {v:4.1} m/s: {e}"),
        }
    }
}
