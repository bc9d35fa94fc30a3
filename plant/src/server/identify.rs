//! `pacflyer-plant identify`: the thesis's bench test (§3.1.1, fig. 3.2) on the simulated
//! aircraft, fitting y = a x + b by least squares for every actuator.
//!
//! Motors: steady thrust (a scale) and drag torque at each command, battery held at its
//! nominal voltage (a bench supply). Servos (tilts and control surfaces): the angle the
//! simulated servo settles at (a digital angle gauge), read from the simulation's truth.
//! x is the normalized wire command (0..1 or -1..1), as the autopilot's parameters use it.

use clap::{Args, ValueEnum};

use crate::airframe::ServoParams;
use crate::motor::Motor;
use crate::{Airframe, InitialState, SimConfig, Simulation, TruthState};

/// Output format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Human-readable table with residuals.
    Table,
    /// `NAME VALUE` lines for the autopilot's parameters (MAVProxy param-file format).
    Params,
}

#[derive(Clone, Debug, Args)]
pub struct IdentifyOptions {
    /// Airframe TOML file [default: the built-in PacFlyer]
    #[arg(long, value_name = "FILE")]
    pub airframe: Option<std::path::PathBuf>,
    /// Number of commands in each sweep
    #[arg(long, default_value_t = 19, value_parser = clap::value_parser!(u32).range(2..=1000))]
    pub points: u32,
    /// Lowest motor command of the sweep (below it ESCs do not start reliably; thesis fig. 3.2
    /// fits the working range)
    #[arg(long = "motor-min", value_name = "CMD", default_value_t = 0.1)]
    pub motor_min: f64,
    /// Highest motor command of the sweep
    #[arg(long = "motor-max", value_name = "CMD", default_value_t = 1.0)]
    pub motor_max: f64,
    /// Battery voltage of the bench test [default: cells x nominal cell voltage]
    #[arg(long, value_name = "V")]
    pub voltage: Option<f64>,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// y = a x + b over a sweep, with the fit residuals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearFit {
    pub a: f64,
    pub b: f64,
    pub rms_residual: f64,
    pub max_residual: f64,
}

/// Ordinary least squares. `xs` must hold at least two distinct values.
pub fn fit_linear(xs: &[f64], ys: &[f64]) -> LinearFit {
    let n = xs.len().min(ys.len()) as f64;
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let a = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let b = my - a * mx;
    let res: Vec<f64> = xs.iter().zip(ys).map(|(x, y)| y - (a * x + b)).collect();
    let rms_residual = (res.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
    let max_residual = res.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    LinearFit { a, b, rms_residual, max_residual }
}

/// One identified actuator map.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub actuator: &'static str,
    pub quantity: &'static str,
    pub x_range: (f64, f64),
    pub fit: LinearFit,
    /// The autopilot parameters (a, b) this row sets, if any.
    pub params: Params,
}

fn sweep(lo: f64, hi: f64, n: u32) -> Vec<f64> {
    (0..n).map(|i| lo + (hi - lo) * f64::from(i) / f64::from(n - 1)).collect()
}

/// Reads one actuator angle (rad) from the truth state.
type AngleOf = fn(&TruthState) -> f64;
/// Names of the (a, b) parameters a row sets.
type Params = Option<(&'static str, &'static str)>;

/// Settle a servo of the simulated aircraft at each command and read its angle.
fn measure_servo(af: &Airframe, channel: usize, cmds: &[f64], angle_rad: AngleOf) -> Vec<f64> {
    let config = SimConfig {
        initial: InitialState::Ground { heading_deg: 0.0 },
        sensor_noise: false,
        ..SimConfig::default()
    };
    let mut sim = Simulation::new(af.clone(), config);
    let dt_s = 0.01;
    cmds.iter()
        .map(|&c| {
            let mut u = [0.0f32; 8];
            u[channel] = c as f32;
            let mut last = f64::NAN;
            // Up to 10 s of simulated time: the slowest mechanism (front tilt) needs 2 s.
            for _ in 0..1000 {
                sim.step(&u, dt_s);
                let now = angle_rad(&sim.truth());
                if (now - last).abs() < 1e-9 {
                    break;
                }
                last = now;
            }
            angle_rad(&sim.truth()).to_degrees()
        })
        .collect()
}

/// Run every sweep and fit.
pub fn identify(af: &Airframe, opts: &IdentifyOptions) -> Vec<Row> {
    let v = opts.voltage.unwrap_or(af.battery.nominal_v());
    let motor_cmds = sweep(opts.motor_min, opts.motor_max, opts.points);
    let front = Motor::new(&af.front_propulsion, &af.esc);
    let rear = Motor::new(&af.rear_propulsion, &af.esc);
    let mut rows = Vec::new();
    let motors = [
        ("front-right motor", &front, ("MOT_FR_A", "MOT_FR_B")),
        ("front-left motor", &front, ("MOT_FL_A", "MOT_FL_B")),
        ("rear motor", &rear, ("MOT_RR_A", "MOT_RR_B")),
    ];
    for (name, m, params) in motors {
        let ss: Vec<(f64, f64, f64)> = motor_cmds.iter().map(|&c| m.steady_state(c, v)).collect();
        let thrust: Vec<f64> = ss.iter().map(|s| s.1).collect();
        let torque: Vec<f64> = ss.iter().map(|s| m.drag_torque_nm(Motor::rad_s(s.0))).collect();
        let range = (opts.motor_min, opts.motor_max);
        rows.push(Row {
            actuator: name,
            quantity: "thrust N",
            x_range: range,
            fit: fit_linear(&motor_cmds, &thrust),
            params: Some(params),
        });
        rows.push(Row {
            actuator: name,
            quantity: "drag Nm",
            x_range: range,
            fit: fit_linear(&motor_cmds, &torque),
            params: None,
        });
    }
    let s = &af.servos;
    let servos: [(&str, usize, &ServoParams, AngleOf, Params); 5] = [
        ("rear tilt", 3, &s.rear_tilt, |t| t.rear_tilt_rad, Some(("TILT_R_A", "TILT_R_B"))),
        ("front tilt", 4, &s.front_tilt, |t| t.front_tilt_rad, None),
        ("aileron", 5, &s.aileron, |t| t.surfaces_rad[0], None),
        ("elevator", 6, &s.elevator, |t| t.surfaces_rad[1], None),
        ("rudder", 7, &s.rudder, |t| t.surfaces_rad[2], None),
    ];
    for (name, ch, sp, angle, params) in servos {
        let cmds = sweep(sp.cmd_min, sp.cmd_max, opts.points);
        let deg = measure_servo(af, ch, &cmds, angle);
        let fit = fit_linear(&cmds, &deg);
        rows.push(Row {
            actuator: name,
            quantity: "angle deg",
            x_range: (sp.cmd_min, sp.cmd_max),
            fit,
            params,
        });
    }
    rows
}

/// Render the rows in the chosen format.
pub fn render(rows: &[Row], format: Format, voltage_v: f64) -> String {
    let mut s = String::new();
    match format {
        Format::Table => {
            s += &format!(
                "Actuator maps y = a x + b (x = wire command), motors at {voltage_v:.2} V\n"
            );
            s += &format!(
                "{:<18} {:<11} {:>13} {:>10} {:>10} {:>9} {:>9}  {}\n",
                "actuator", "quantity", "x range", "a", "b", "rms res", "max res", "parameters"
            );
            for r in rows {
                let p = r.params.map(|(a, b)| format!("{a} {b}")).unwrap_or_default();
                s += &format!(
                    "{:<18} {:<11} {:>6.2}..{:<5.2} {:>10.4} {:>10.4} {:>9.4} {:>9.4}  {p}\n",
                    r.actuator,
                    r.quantity,
                    r.x_range.0,
                    r.x_range.1,
                    r.fit.a,
                    r.fit.b,
                    r.fit.rms_residual,
                    r.fit.max_residual
                );
            }
        }
        Format::Params => {
            for r in rows {
                if let Some((a, b)) = r.params {
                    s += &format!("{a} {:.4}\n{b} {:.4}\n", r.fit.a, r.fit.b);
                }
            }
        }
    }
    s
}

/// The `identify` subcommand.
pub fn run(opts: &IdentifyOptions) -> Result<String, String> {
    let af = match &opts.airframe {
        Some(p) => Airframe::load(p).map_err(|e| format!("{}: {e}", p.display()))?,
        None => Airframe::pacflyer(),
    };
    if !(0.0..1.0).contains(&opts.motor_min)
        || opts.motor_max <= opts.motor_min
        || opts.motor_max > 1.0
    {
        return Err("need 0 <= --motor-min < --motor-max <= 1".into());
    }
    let v = opts.voltage.unwrap_or(af.battery.nominal_v());
    if !(v.is_finite() && v > 0.0) {
        return Err("--voltage must be > 0".into());
    }
    Ok(render(&identify(&af, opts), opts.format, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn least_squares_recovers_a_line_and_reports_residuals() {
        let xs = sweep(0.0, 1.0, 11);
        let ys: Vec<f64> = xs.iter().map(|x| 27.0 * x - 1.5).collect();
        let f = fit_linear(&xs, &ys);
        assert!((f.a - 27.0).abs() < 1e-12 && (f.b + 1.5).abs() < 1e-12);
        assert!(f.rms_residual < 1e-12);
        // y = x^2 at 0, 0.5, 1: a = 1, b = -1/12, residuals 1/12, -1/6, 1/12.
        let f = fit_linear(&[0.0, 0.5, 1.0], &[0.0, 0.25, 1.0]);
        assert!((f.a - 1.0).abs() < 1e-12 && (f.b + 1.0 / 12.0).abs() < 1e-12, "{f:?}");
        assert!((f.max_residual - 1.0 / 6.0).abs() < 1e-12);
    }

    /// The airframe's static command -> angle map of a servo (piecewise linear through zero).
    fn servo_map_deg(s: &ServoParams, cmd: f64) -> f64 {
        let c = cmd.clamp(s.cmd_min, s.cmd_max);
        if c >= 0.0 {
            if s.cmd_max > 0.0 {
                s.deg_at_max * c / s.cmd_max
            } else {
                0.0
            }
        } else if s.cmd_min < 0.0 {
            s.deg_at_min * c / s.cmd_min
        } else {
            0.0
        }
    }

    #[test]
    fn servo_rows_measure_the_airframe_servo_maps() {
        let af = Airframe::pacflyer();
        let e = &af.servos.elevator;
        assert_eq!((servo_map_deg(e, 1.0), servo_map_deg(e, -1.0)), (e.deg_at_max, e.deg_at_min));
        let opts = IdentifyOptions {
            airframe: None,
            points: 9,
            motor_min: 0.1,
            motor_max: 1.0,
            voltage: None,
            format: Format::Table,
        };
        let rows = identify(&af, &opts);
        let s = &af.servos;
        let maps = [&s.rear_tilt, &s.front_tilt, &s.aileron, &s.elevator, &s.rudder];
        assert_eq!(rows.len(), 6 + maps.len());
        for (row, sp) in rows[6..].iter().zip(maps) {
            let xs = sweep(sp.cmd_min, sp.cmd_max, opts.points);
            let ys: Vec<f64> = xs.iter().map(|&c| servo_map_deg(sp, c)).collect();
            let want = fit_linear(&xs, &ys);
            let close = |a: f64, b: f64| (a - b).abs() < 1e-3;
            assert!(
                close(row.fit.a, want.a) && close(row.fit.b, want.b),
                "{}: {:?} vs {want:?}",
                row.actuator,
                row.fit
            );
        }
        // The rear tilt is linear (+-15 deg, thesis table 3.2): TILT_R_A = 15 deg per unit.
        assert!((rows[6].fit.a - 15.0).abs() < 1e-3 && rows[6].fit.rms_residual < 1e-3);
        // The elevator is not (-6.5..+10 deg): the fit reports the residual.
        assert!(rows[9].fit.max_residual > 0.5);
    }

    #[test]
    fn motor_rows_match_the_motor_model_and_params_render() {
        let af = Airframe::pacflyer();
        let opts = IdentifyOptions {
            airframe: None,
            points: 10,
            motor_min: 0.1,
            motor_max: 1.0,
            voltage: None,
            format: Format::Params,
        };
        let rows = identify(&af, &opts);
        let fr = &rows[0];
        assert_eq!(fr.params, Some(("MOT_FR_A", "MOT_FR_B")));
        // The fit passes near the model's thrust at the ends of the sweep.
        let v = af.battery.nominal_v();
        let m = Motor::new(&af.front_propulsion, &af.esc);
        let t_max = m.steady_state(1.0, v).1;
        assert!(fr.fit.a > 0.0);
        assert!((fr.fit.a + fr.fit.b - t_max).abs() <= 2.0 * fr.fit.max_residual + 1e-9);
        let text = render(&rows, Format::Params, v);
        let names: Vec<&str> = text.lines().map(|l| l.split(' ').next().unwrap()).collect();
        assert_eq!(
            names,
            [
                "MOT_FR_A", "MOT_FR_B", "MOT_FL_A", "MOT_FL_B", "MOT_RR_A", "MOT_RR_B", "TILT_R_A",
                "TILT_R_B"
            ]
        );
    }
}
