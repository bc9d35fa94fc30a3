use pacflyer_plant::environment::atmosphere;
use pacflyer_plant::{trim, Airframe, InitialState, Integrator, SimConfig, Simulation};
fn run(integ: Integrator, rate: f64, cruise: bool, secs: f64) -> ([f64;3],[f64;3]) {
    let initial = if cruise { InitialState::Air { altitude_m: 100.0, heading_deg: 0.0, airspeed_m_s: 18.5 } } else { InitialState::Air { altitude_m: 300.0, heading_deg: 0.0, airspeed_m_s: 0.0 } };
    let cfg = SimConfig { initial, integrator: integ, physics_rate_hz: rate, sensor_noise: false, ..SimConfig::default() };
    let mut sim = Simulation::new(Airframe::pacflyer(), cfg);
    let c = if cruise {
        let rho = atmosphere(&sim.airframe().environment, sim.config().origin.alt_msl_m + 100.0).density_kg_m3;
        let t = trim::level(sim.model(), 18.5, rho).unwrap(); sim.trim_commands(&t) } else { sim.hover_commands() };
    let n = (secs / 0.002) as usize;
    for i in 0..n {
        let mut cc = c;
        let t = i as f64 * 0.002;
        if cruise { if (5.0..6.0).contains(&t) { cc[6] += 0.3 } if (6.0..7.0).contains(&t) { cc[6] -= 0.3 } if (10.0..11.0).contains(&t) { cc[5] += 0.3 } if (11.0..12.0).contains(&t) { cc[5] -= 0.3 } }
        sim.step(&cc, 0.002);
    }
    let t = sim.truth();
    (t.position_ned_m, t.euler_rad)
}
fn main() {
    for cruise in [true, false] {
        for secs in [5.0, 10.0, 30.0] {
            let r = run(Integrator::Rk4, 10000.0, cruise, secs);
            for (name, integ, rate) in [("rk4 1k", Integrator::Rk4, 1000.0), ("heun 1k", Integrator::Heun, 1000.0), ("rk4 500", Integrator::Rk4, 500.0), ("heun 500", Integrator::Heun, 500.0), ("heun 2k", Integrator::Heun, 2000.0)] {
                let f = run(integ, rate, cruise, secs);
                let dp = ((0..3).map(|i| (f.0[i]-r.0[i]).powi(2)).sum::<f64>()).sqrt();
                let da = (0..3).map(|i| { let mut d = f.1[i]-r.1[i]; while d > std::f64::consts::PI { d -= 2.0*std::f64::consts::PI } while d < -std::f64::consts::PI { d += 2.0*std::f64::consts::PI } d.abs() }).fold(0.0, f64::max).to_degrees();
                println!("cruise={cruise} t={secs} {name}: dpos {dp:.3e} m datt {da:.3e} deg  ref pos {:?}", r.0);
            }
        }
    }
}
