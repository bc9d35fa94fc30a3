//! Command-line options of the plant process (clap derive, reusable by other binaries).

use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use serde::Deserialize;

use crate::{
    Airframe, Disturbance, GeoOrigin, InitialState, Integrator, SensorFault, SensorFaultKind,
    SimConfig, Thermal, Turbulence, Wind,
};

/// Where the flight starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Start {
    /// At rest on the landing gear at --lat/--lon/--alt.
    Ground,
    /// In the air --altitude above the origin at --heading and --airspeed (0 = hovering).
    Air,
}

/// Options of the plant server (`pacflyer-plant [OPTIONS]`).
#[derive(Clone, Debug, Args)]
pub struct Options {
    /// Airframe TOML file [default: the built-in PacFlyer, plant/airframes/pacflyer.toml]
    #[arg(long, value_name = "FILE")]
    pub airframe: Option<PathBuf>,
    /// Step rate: each HIL_ACTUATOR_CONTROLS advances the simulation by 1/HZ seconds (lockstep);
    /// in realtime mode the plant steps at this rate on the wall clock times --speedup
    #[arg(long = "rate", value_name = "HZ", default_value_t = 100.0)]
    pub rate_hz: f64,
    /// Internal integration rate; must be a whole multiple of --rate [default: the smallest
    /// multiple of --rate at or above the library's 500]
    #[arg(long = "physics-rate", value_name = "HZ")]
    pub physics_rate_hz: Option<f64>,
    /// Seed of every random source (sensor noise, turbulence): same seed, same flight
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Steady wind, the velocity of the air in m/s north, east, down
    #[arg(long, value_name = "N,E,D", value_parser = parse_vec3, default_value = "0,0,0")]
    pub wind: [f64; 3],
    /// Turbulence RMS gust speed in m/s and optionally its length scale in m [default scale: 100]
    #[arg(long, value_name = "INTENSITY[,SCALE]", value_parser = parse_turbulence)]
    pub turbulence: Option<Turbulence>,
    /// TOML file of scripted force/torque pulses: [[disturbance]] start_s, duration_s,
    /// torque_body_nm = [x, y, z], force_body_n = [x, y, z]; and sensor faults:
    /// [[sensor_fault]] start_s, duration_s, kind = pitot_blocked | imu_stuck | baro_freeze |
    /// gyro_bias_jump (gyro_deg_s = [x, y, z]) | accel_bias_jump (accel_m_s2 = [x, y, z]) |
    /// imu_noise_burst (gyro_noise_deg_s, accel_noise_m_s2) | baro_jump (height_m) |
    /// mag_silent | mag_interference (field_gauss = [x, y, z]) | accel_scale (scale = [x, y, z])
    /// | held (attitude_deg = [roll, pitch, yaw]: held still by hand, the IMU reads a body at
    /// rest in that attitude; a six-position calibration); and thermals (a Gaussian
    /// updraft W0 exp(-(r/R)^2)): [[thermal]] north_m, east_m, strength_m_s, radius_m, start_s
    #[arg(long = "disturbance-script", value_name = "FILE")]
    pub disturbance_script: Option<PathBuf>,
    /// UDP address to listen on; replies go to whoever sends HIL_ACTUATOR_CONTROLS
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:4560")]
    pub bind: SocketAddr,
    /// Pace to the wall clock and keep flying on the last command instead of lockstep
    #[arg(long)]
    pub realtime: bool,
    /// Realtime speed-up factor (simulated seconds per wall second)
    #[arg(long, value_name = "X", default_value_t = 1.0, requires = "realtime")]
    pub speedup: f64,
    /// Initial state
    #[arg(long, value_enum, default_value_t = Start::Ground)]
    pub start: Start,
    /// Latitude of the origin (take-off point), degrees [default: 47.3977, ETH Zurich]
    #[arg(long = "lat", value_name = "DEG", allow_negative_numbers = true)]
    pub lat_deg: Option<f64>,
    /// Longitude of the origin, degrees [default: 8.5456]
    #[arg(long = "lon", value_name = "DEG", allow_negative_numbers = true)]
    pub lon_deg: Option<f64>,
    /// Ground altitude of the origin above mean sea level, m [default: 488]
    #[arg(long = "alt", value_name = "M", allow_negative_numbers = true)]
    pub alt_msl_m: Option<f64>,
    /// With --start air: height above the origin, m
    #[arg(long = "altitude", value_name = "M", default_value_t = 100.0)]
    pub altitude_m: f64,
    /// Initial heading, degrees from north
    #[arg(
        long = "heading",
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub heading_deg: f64,
    /// With --start air: airspeed, m/s (20 = cruise, docs/airframe.md; 0 = hover)
    #[arg(long = "airspeed", value_name = "M_S", default_value_t = 20.0)]
    pub airspeed_m_s: f64,
    /// Ideal sensors: no noise, no bias
    #[arg(long)]
    pub no_noise: bool,
    /// Write the ground truth of every step to this CSV file
    #[arg(long = "truth-log", value_name = "FILE")]
    pub truth_log: Option<PathBuf>,
    /// Seconds (wall clock) between the periodic log summaries; 0 = none
    #[arg(long = "summary-interval", value_name = "S", default_value_t = 10.0)]
    pub summary_interval_s: f64,
    /// Lockstep: after each answer, poll the socket without sleeping for up to this many
    /// wall-clock microseconds before a blocking wait (0 = always block). The autopilot's
    /// next message then finds the plant awake: no wake-up on either side. Costs a CPU
    /// while it polls; only worth it where the autopilot runs on another CPU
    #[arg(long = "busy-poll-us", value_name = "US", default_value_t = 0)]
    pub busy_poll_us: u32,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            airframe: None,
            rate_hz: 100.0,
            physics_rate_hz: None,
            seed: 1,
            wind: [0.0; 3],
            turbulence: None,
            disturbance_script: None,
            bind: SocketAddr::from(([127, 0, 0, 1], 4560)),
            realtime: false,
            speedup: 1.0,
            start: Start::Ground,
            lat_deg: None,
            lon_deg: None,
            alt_msl_m: None,
            altitude_m: 100.0,
            heading_deg: 0.0,
            airspeed_m_s: 20.0,
            no_noise: false,
            truth_log: None,
            summary_interval_s: 10.0,
            busy_poll_us: 0,
        }
    }
}

/// Default turbulence length scale, m (Dryden low-altitude scale order; *assumed*).
pub const DEFAULT_TURBULENCE_SCALE_M: f64 = 100.0;

fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected three comma-separated numbers N,E,D, got {s:?}"));
    }
    let mut v = [0.0; 3];
    for (o, p) in v.iter_mut().zip(parts) {
        *o = finite(p)?;
    }
    Ok(v)
}

fn finite(p: &str) -> Result<f64, String> {
    match p.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("{p:?} is not a finite number")),
    }
}

fn parse_turbulence(s: &str) -> Result<Turbulence, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let (intensity_m_s, scale_m) = match parts.as_slice() {
        [i] => (finite(i)?, DEFAULT_TURBULENCE_SCALE_M),
        [i, l] => (finite(i)?, finite(l)?),
        _ => return Err(format!("expected INTENSITY or INTENSITY,SCALE, got {s:?}")),
    };
    if intensity_m_s < 0.0 || scale_m <= 0.0 {
        return Err("turbulence intensity must be >= 0 and scale > 0".into());
    }
    Ok(Turbulence { intensity_m_s, scale_m })
}

/// One `[[disturbance]]` entry of a disturbance script.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DisturbanceEntry {
    start_s: f64,
    duration_s: f64,
    #[serde(default)]
    torque_body_nm: [f64; 3],
    #[serde(default)]
    force_body_n: [f64; 3],
}

/// One `[[sensor_fault]]` entry of a disturbance script.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorFaultEntry {
    start_s: f64,
    duration_s: f64,
    kind: SensorFaultName,
    /// gyro_bias_jump: the step, deg/s (body x, y, z).
    gyro_deg_s: Option<[f64; 3]>,
    /// accel_bias_jump: the step, m/s^2.
    accel_m_s2: Option<[f64; 3]>,
    /// imu_noise_burst: the added noise, 1 sigma.
    gyro_noise_deg_s: Option<f64>,
    accel_noise_m_s2: Option<f64>,
    /// baro_jump: the apparent height step, m.
    height_m: Option<f64>,
    /// mag_interference: the added field, gauss (body x, y, z).
    field_gauss: Option<[f64; 3]>,
    /// accel_scale: the factor per body axis.
    scale: Option<[f64; 3]>,
    /// held: roll, pitch, yaw, deg.
    attitude_deg: Option<[f64; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case")]
enum SensorFaultName {
    PitotBlocked,
    ImuStuck,
    GyroBiasJump,
    AccelBiasJump,
    ImuNoiseBurst,
    BaroFreeze,
    BaroJump,
    MagSilent,
    MagInterference,
    AccelScale,
    Held,
}

/// The fault an entry describes, with the value its kind needs (and no other).
fn sensor_fault_kind(i: usize, f: &SensorFaultEntry) -> Result<SensorFaultKind, String> {
    use SensorFaultName as N;
    let given = [
        ("gyro_deg_s", f.gyro_deg_s.is_some()),
        ("accel_m_s2", f.accel_m_s2.is_some()),
        ("gyro_noise_deg_s", f.gyro_noise_deg_s.is_some()),
        ("accel_noise_m_s2", f.accel_noise_m_s2.is_some()),
        ("height_m", f.height_m.is_some()),
        ("field_gauss", f.field_gauss.is_some()),
        ("scale", f.scale.is_some()),
        ("attitude_deg", f.attitude_deg.is_some()),
    ];
    let needs: &[&str] = match f.kind {
        N::GyroBiasJump => &["gyro_deg_s"],
        N::AccelBiasJump => &["accel_m_s2"],
        N::ImuNoiseBurst => &["gyro_noise_deg_s", "accel_noise_m_s2"],
        N::BaroJump => &["height_m"],
        N::MagInterference => &["field_gauss"],
        N::AccelScale => &["scale"],
        N::Held => &["attitude_deg"],
        N::PitotBlocked | N::ImuStuck | N::BaroFreeze | N::MagSilent => &[],
    };
    for (name, is) in given {
        if is != needs.contains(&name) {
            let what = if is { "does not take" } else { "needs" };
            return Err(format!("sensor_fault {}: {:?} {what} {name}", i + 1, f.kind));
        }
    }
    let values = f.gyro_deg_s.iter().chain(&f.accel_m_s2).chain(&f.field_gauss);
    let values = values.chain(&f.scale).chain(&f.attitude_deg).flatten();
    let scalars = [f.gyro_noise_deg_s, f.accel_noise_m_s2, f.height_m];
    if values.chain(scalars.iter().flatten()).any(|x| !x.is_finite()) {
        return Err(format!("sensor_fault {}: all values must be finite", i + 1));
    }
    if f.gyro_noise_deg_s.unwrap_or(0.0) < 0.0 || f.accel_noise_m_s2.unwrap_or(0.0) < 0.0 {
        return Err(format!("sensor_fault {}: noise must be >= 0", i + 1));
    }
    let deg3 = |v: [f64; 3]| v.map(f64::to_radians);
    Ok(match f.kind {
        N::PitotBlocked => SensorFaultKind::PitotBlocked,
        N::ImuStuck => SensorFaultKind::ImuStuck,
        N::GyroBiasJump => {
            SensorFaultKind::GyroBiasJump { rad_s: deg3(f.gyro_deg_s.unwrap_or_default()) }
        }
        N::AccelBiasJump => {
            SensorFaultKind::AccelBiasJump { m_s2: f.accel_m_s2.unwrap_or_default() }
        }
        N::ImuNoiseBurst => SensorFaultKind::ImuNoiseBurst {
            gyro_rad_s: f.gyro_noise_deg_s.unwrap_or(0.0).to_radians(),
            accel_m_s2: f.accel_noise_m_s2.unwrap_or(0.0),
        },
        N::BaroFreeze => SensorFaultKind::BaroFreeze,
        N::BaroJump => SensorFaultKind::BaroJump { height_m: f.height_m.unwrap_or(0.0) },
        N::MagSilent => SensorFaultKind::MagSilent,
        N::MagInterference => {
            SensorFaultKind::MagInterference { field_gauss: f.field_gauss.unwrap_or_default() }
        }
        N::AccelScale => SensorFaultKind::AccelScale { scale: f.scale.unwrap_or([1.0; 3]) },
        N::Held => SensorFaultKind::Held { attitude_rad: deg3(f.attitude_deg.unwrap_or_default()) },
    })
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DisturbanceScript {
    #[serde(default)]
    disturbance: Vec<DisturbanceEntry>,
    #[serde(default)]
    sensor_fault: Vec<SensorFaultEntry>,
    #[serde(default)]
    thermal: Vec<ThermalEntry>,
}

/// One `[[thermal]]` entry of a disturbance script (config::Thermal).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ThermalEntry {
    north_m: f64,
    east_m: f64,
    strength_m_s: f64,
    radius_m: f64,
    #[serde(default)]
    start_s: f64,
}

/// What a disturbance script scripts: force/torque pulses and sensor faults.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Script {
    pub disturbances: Vec<Disturbance>,
    pub sensor_faults: Vec<SensorFault>,
    pub thermals: Vec<Thermal>,
}

fn check_times(what: &str, i: usize, start_s: f64, duration_s: f64) -> Result<(), String> {
    if !(start_s.is_finite() && duration_s.is_finite() && start_s >= 0.0 && duration_s >= 0.0) {
        return Err(format!("{what} {}: times must be >= 0 and finite", i + 1));
    }
    Ok(())
}

/// Parse a disturbance script (see `--disturbance-script`).
pub fn parse_disturbance_script(text: &str) -> Result<Script, String> {
    let script: DisturbanceScript = toml::from_str(text).map_err(|e| e.to_string())?;
    let mut out = Script::default();
    for (i, d) in script.disturbance.into_iter().enumerate() {
        check_times("disturbance", i, d.start_s, d.duration_s)?;
        if d.torque_body_nm.iter().chain(&d.force_body_n).any(|x| !x.is_finite()) {
            return Err(format!("disturbance {}: all values must be finite", i + 1));
        }
        out.disturbances.push(Disturbance {
            start_s: d.start_s,
            duration_s: d.duration_s,
            torque_body_nm: d.torque_body_nm,
            force_body_n: d.force_body_n,
        });
    }
    for (i, f) in script.sensor_fault.into_iter().enumerate() {
        check_times("sensor_fault", i, f.start_s, f.duration_s)?;
        let kind = sensor_fault_kind(i, &f)?;
        out.sensor_faults.push(SensorFault { start_s: f.start_s, duration_s: f.duration_s, kind });
    }
    for (i, t) in script.thermal.into_iter().enumerate() {
        check_times("thermal", i, t.start_s, 0.0)?;
        let v = [t.north_m, t.east_m, t.strength_m_s, t.radius_m];
        if v.iter().any(|x| !x.is_finite()) || t.radius_m <= 0.0 {
            return Err(format!("thermal {}: values must be finite, radius_m > 0", i + 1));
        }
        out.thermals.push(Thermal {
            center_ne_m: [t.north_m, t.east_m],
            strength_m_s: t.strength_m_s,
            radius_m: t.radius_m,
            start_s: t.start_s,
        });
    }
    Ok(out)
}

fn load_disturbances(path: &Path) -> Result<Script, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_disturbance_script(&text).map_err(|e| format!("{}: {e}", path.display()))
}

impl Options {
    /// Step length in seconds.
    pub fn dt_s(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// The airframe this run flies.
    pub fn load_airframe(&self) -> Result<Airframe, String> {
        match &self.airframe {
            Some(path) => Airframe::load(path).map_err(|e| format!("{}: {e}", path.display())),
            None => Ok(Airframe::pacflyer()),
        }
    }

    /// Check the numbers and build the library's configuration (reads the disturbance script).
    pub fn sim_config(&self) -> Result<SimConfig, String> {
        let defaults = SimConfig::default();
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(format!("--rate must be > 0, got {}", self.rate_hz));
        }
        let physics_rate_hz = self.physics_rate_hz.unwrap_or_else(|| {
            self.rate_hz * (defaults.physics_rate_hz / self.rate_hz).ceil().max(1.0)
        });
        if !(physics_rate_hz.is_finite() && physics_rate_hz >= self.rate_hz) {
            return Err(format!(
                "--physics-rate {physics_rate_hz} must be >= --rate {}",
                self.rate_hz
            ));
        }
        let ratio = physics_rate_hz / self.rate_hz;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio {
            return Err(format!(
                "--physics-rate {physics_rate_hz} must be a whole multiple of --rate {} (else steps drift)",
                self.rate_hz
            ));
        }
        if !(self.speedup.is_finite() && self.speedup > 0.0) {
            return Err(format!("--speedup must be > 0, got {}", self.speedup));
        }
        for (name, x) in [
            ("--altitude", self.altitude_m),
            ("--heading", self.heading_deg),
            ("--airspeed", self.airspeed_m_s),
        ] {
            if !x.is_finite() {
                return Err(format!("{name} must be finite"));
            }
        }
        if self.start == Start::Air && (self.altitude_m <= 0.0 || self.airspeed_m_s < 0.0) {
            return Err("--start air needs --altitude > 0 and --airspeed >= 0".into());
        }
        let d = defaults.origin;
        let origin = GeoOrigin {
            lat_deg: self.lat_deg.unwrap_or(d.lat_deg),
            lon_deg: self.lon_deg.unwrap_or(d.lon_deg),
            alt_msl_m: self.alt_msl_m.unwrap_or(d.alt_msl_m),
        };
        if !(origin.lat_deg.abs() < 90.0
            && origin.lon_deg.abs() <= 180.0
            && origin.alt_msl_m.is_finite())
        {
            return Err("--lat must be within +-90 (exclusive), --lon within +-180".into());
        }
        let initial = match self.start {
            Start::Ground => InitialState::Ground { heading_deg: self.heading_deg },
            Start::Air => InitialState::Air {
                altitude_m: self.altitude_m,
                heading_deg: self.heading_deg,
                airspeed_m_s: self.airspeed_m_s,
            },
        };
        let script = match &self.disturbance_script {
            Some(p) => load_disturbances(p)?,
            None => Script::default(),
        };
        Ok(SimConfig {
            seed: self.seed,
            physics_rate_hz,
            integrator: Integrator::default(),
            origin,
            initial,
            wind: Wind { steady_ned_m_s: self.wind },
            turbulence: self.turbulence,
            disturbances: script.disturbances,
            sensor_faults: script.sensor_faults,
            thermals: script.thermals,
            sensor_noise: !self.no_noise,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        opts: Options,
    }

    fn parse(args: &[&str]) -> Result<Options, clap::Error> {
        Cli::try_parse_from(std::iter::once("plant").chain(args.iter().copied())).map(|c| c.opts)
    }

    #[test]
    fn defaults_match_the_default_impl() {
        let o = parse(&[]).unwrap();
        // Every field, so `Default` cannot drift from the clap defaults.
        assert_eq!(format!("{o:?}"), format!("{:?}", Options::default()));
        assert_eq!(o.sim_config().unwrap().origin, GeoOrigin::default());
    }

    #[test]
    fn full_command_line_builds_the_config() {
        let o = parse(&[
            "--rate",
            "200",
            "--physics-rate",
            "2000",
            "--seed",
            "42",
            "--wind",
            "3,-1.5,0",
            "--turbulence",
            "1.5,50",
            "--start",
            "air",
            "--altitude",
            "180",
            "--heading",
            "-60",
            "--airspeed",
            "20",
            "--lat",
            "-33.9",
            "--lon",
            "151.2",
            "--alt",
            "10",
            "--no-noise",
            "--bind",
            "127.0.0.1:0",
        ])
        .unwrap();
        let c = o.sim_config().unwrap();
        assert_eq!((c.seed, c.physics_rate_hz, c.sensor_noise), (42, 2000.0, false));
        assert_eq!(c.wind.steady_ned_m_s, [3.0, -1.5, 0.0]);
        assert_eq!(c.turbulence, Some(Turbulence { intensity_m_s: 1.5, scale_m: 50.0 }));
        assert_eq!(
            c.initial,
            InitialState::Air { altitude_m: 180.0, heading_deg: -60.0, airspeed_m_s: 20.0 }
        );
        assert_eq!(c.origin, GeoOrigin { lat_deg: -33.9, lon_deg: 151.2, alt_msl_m: 10.0 });
        assert_eq!(o.dt_s(), 0.005);
    }

    #[test]
    fn bad_values_are_rejected() {
        assert!(parse(&["--wind", "1,2"]).is_err());
        assert!(parse(&["--wind", "1,nan,2"]).is_err());
        assert!(parse(&["--turbulence", "-1"]).is_err());
        assert!(parse(&["--speedup", "2"]).is_err(), "--speedup needs --realtime");
        assert!(parse(&["--bind", "nowhere"]).is_err());
        assert_eq!(parse(&["--turbulence", "2"]).unwrap().turbulence.unwrap().scale_m, 100.0);
        let bad = |a: &[&str]| parse(a).unwrap().sim_config().is_err();
        assert!(bad(&["--rate", "0"]));
        assert!(
            bad(&["--rate", "300", "--physics-rate", "500"]),
            "500 Hz is not a multiple of 300 Hz"
        );
        let physics = |a: &[&str]| parse(a).unwrap().sim_config().unwrap().physics_rate_hz;
        assert_eq!(physics(&["--rate", "300"]), 600.0, "the default: the next multiple of --rate");
        assert_eq!(physics(&["--rate", "1000"]), 1000.0);
        assert_eq!(physics(&[]), 500.0);
        assert!(bad(&["--physics-rate", "50"]));
        assert!(bad(&["--realtime", "--speedup", "0"]));
        assert!(bad(&["--start", "air", "--altitude", "0"]));
        assert!(bad(&["--lat", "91"]));
    }

    #[test]
    fn thermal_entries_parse_and_checks() {
        let t = parse_disturbance_script(
            "[[thermal]]\nnorth_m = 400.0\neast_m = -20.0\nstrength_m_s = 4.0\nradius_m = 100.0\n",
        )
        .unwrap()
        .thermals;
        assert_eq!(
            t,
            [Thermal {
                center_ne_m: [400.0, -20.0],
                strength_m_s: 4.0,
                radius_m: 100.0,
                start_s: 0.0
            }]
        );
        let bad = "[[thermal]]\nnorth_m = 0.0\neast_m = 0.0\nstrength_m_s = 4.0\nradius_m = 0.0\n";
        assert!(parse_disturbance_script(bad).is_err());
        assert!(parse_disturbance_script("[[thermal]]\nnorth_m = 0.0\n").is_err());
    }

    #[test]
    fn disturbance_script_parses_and_checks() {
        let d = parse_disturbance_script(
            "[[disturbance]]\nstart_s = 5.0\nduration_s = 2.0\ntorque_body_nm = [5.0, 0.0, 0.0]\n\n\
             [[disturbance]]\nstart_s = 12.0\nduration_s = 2.0\nforce_body_n = [0.0, 3.0, 0.0]\n",
        )
        .unwrap()
        .disturbances;
        assert_eq!(d.len(), 2);
        assert_eq!(d[0].torque_body_nm, [5.0, 0.0, 0.0]);
        assert_eq!(
            (d[1].start_s, d[1].force_body_n, d[1].torque_body_nm),
            (12.0, [0.0, 3.0, 0.0], [0.0; 3])
        );
        assert!(parse_disturbance_script("[[disturbance]]\nstart_s = 1.0\n").is_err());
        assert!(parse_disturbance_script("[[disturbance]]\nstart_s = -1.0\nduration_s = 1.0\n")
            .is_err());
        assert!(
            parse_disturbance_script("[[disturbance]]\nstart = 1.0\nduration_s = 1.0\n").is_err()
        );
        assert_eq!(parse_disturbance_script("").unwrap(), Script::default());
        let f = parse_disturbance_script(
            "[[sensor_fault]]\nstart_s = 30.0\nduration_s = 1e9\nkind = \"pitot_blocked\"\n",
        )
        .unwrap()
        .sensor_faults;
        assert_eq!(
            f,
            [SensorFault { start_s: 30.0, duration_s: 1e9, kind: SensorFaultKind::PitotBlocked }]
        );
        let fault = |body: &str| {
            parse_disturbance_script(&format!(
                "[[sensor_fault]]\nstart_s = 1.0\nduration_s = 2.0\n{body}\n"
            ))
            .map(|s| s.sensor_faults[0].kind)
        };
        assert!(fault("kind = \"pitot_on_fire\"").is_err());
        assert_eq!(
            fault("kind = \"gyro_bias_jump\"\ngyro_deg_s = [0.0, 0.0, 180.0]"),
            Ok(SensorFaultKind::GyroBiasJump { rad_s: [0.0, 0.0, std::f64::consts::PI] })
        );
        assert_eq!(
            fault("kind = \"baro_jump\"\nheight_m = -20.0"),
            Ok(SensorFaultKind::BaroJump { height_m: -20.0 })
        );
        assert_eq!(fault("kind = \"baro_freeze\""), Ok(SensorFaultKind::BaroFreeze));
        let e = fault("kind = \"baro_jump\"").unwrap_err();
        assert!(e.contains("needs height_m"), "{e}");
        let e = fault("kind = \"imu_stuck\"\nheight_m = 3.0").unwrap_err();
        assert!(e.contains("does not take height_m"), "{e}");
        assert!(fault(
            "kind = \"imu_noise_burst\"\ngyro_noise_deg_s = -1.0\naccel_noise_m_s2 = 1.0"
        )
        .is_err());
        assert!(fault("kind = \"mag_interference\"\nfield_gauss = [0.1, 0.0]").is_err());
    }
}
