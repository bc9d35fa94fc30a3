//! Prints the PacFlyer's trimmed glides, level-flight trims and stall speed from the plant model:
//! `cargo run -p pacflyer-plant --example trim`.

use pacflyer_plant::environment::atmosphere;
use pacflyer_plant::model::Model;
use pacflyer_plant::motor::Motor;
use pacflyer_plant::{trim, Airframe};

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
    for v in [af.battery.full_v(), af.battery.nominal_v()] {
        let c: Vec<String> = (0..3)
            .map(|i| {
                let w = (thrust[i] / model.motors[i].b_n_s2).sqrt();
                format!("{:.3}", model.motors[i].command_for_speed(w, v))
            })
            .collect();
        println!("hover motor commands at {v:.1} V: {}", c.join(" / "));
    }
    let front = Motor::new(&af.front_propulsion, &af.esc);
    let tau = front.time_constant_s((thrust[0] / front.b_n_s2).sqrt());
    println!("front motor time constant at hover: {:.1} ms", tau * 1e3);
}
