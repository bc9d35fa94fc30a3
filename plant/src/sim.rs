//! The simulation: configuration, state stepping and sensor outputs.

use crate::airframe::Airframe;

/// Geodetic position of the NED origin (the take-off point, on the ground).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoOrigin {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_msl_m: f64,
}

impl Default for GeoOrigin {
    /// ETH Zurich (the thesis's lab), as PX4 SITL uses.
    fn default() -> Self {
        GeoOrigin { lat_deg: 47.3977, lon_deg: 8.5456, alt_msl_m: 488.0 }
    }
}

/// Where the flight starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InitialState {
    /// At rest on the gear at the origin.
    Ground { heading_deg: f64 },
    /// In the air `altitude_m` above the origin. Airspeed 0: hovering with the rotors at hover
    /// thrust; otherwise trimmed level flight, rotors tilted forward.
    Air { altitude_m: f64, heading_deg: f64, airspeed_m_s: f64 },
}

impl Default for InitialState {
    fn default() -> Self {
        InitialState::Ground { heading_deg: 0.0 }
    }
}

/// Steady wind (NED, the velocity of the air).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wind {
    pub steady_ned_m_s: [f64; 3],
}

/// Dryden-class turbulence: RMS gust speed and length scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Turbulence {
    pub intensity_m_s: f64,
    pub scale_m: f64,
}

/// A scripted force/torque pulse in body axes (replays the thesis's disturbance tests).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    pub start_s: f64,
    pub duration_s: f64,
    pub torque_body_nm: [f64; 3],
    pub force_body_n: [f64; 3],
}

/// Everything about a run that is not the airframe.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    pub seed: u64,
    pub physics_rate_hz: f64,
    pub origin: GeoOrigin,
    pub initial: InitialState,
    pub wind: Wind,
    pub turbulence: Option<Turbulence>,
    pub disturbances: Vec<Disturbance>,
    /// false gives ideal sensors (no noise, no bias) for tests.
    pub sensor_noise: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 1,
            physics_rate_hz: 1000.0,
            origin: GeoOrigin::default(),
            initial: InitialState::default(),
            wind: Wind::default(),
            turbulence: None,
            disturbances: Vec::new(),
            sensor_noise: true,
        }
    }
}

/// Ground truth at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TruthState {
    pub time_us: u64,
    pub position_ned_m: [f64; 3],
    pub velocity_ned_m_s: [f64; 3],
    /// w, x, y, z; rotates body vectors into NED.
    pub attitude_quat: [f64; 4],
    /// roll, pitch, yaw (ZYX Tait-Bryan).
    pub euler_rad: [f64; 3],
    pub rates_body_rad_s: [f64; 3],
    /// Specific force (what an ideal accelerometer at the CoG reads).
    pub accel_body_m_s2: [f64; 3],
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_msl_m: f64,
    pub airspeed_m_s: f64,
    pub alpha_rad: f64,
    pub on_ground: bool,
    pub motor_rpm: [f64; 3],
    pub motor_current_a: [f64; 3],
    pub battery_voltage_v: f64,
    /// 0..1
    pub battery_remaining: f64,
    pub front_tilt_rad: f64,
    pub rear_tilt_rad: f64,
    pub thrust_n: [f64; 3],
}

/// IMU sample: body FRD specific force and angular rate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImuOut {
    pub accel_m_s2: [f64; 3],
    pub gyro_rad_s: [f64; 3],
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaroOut {
    pub pressure_pa: f64,
    pub temperature_c: f64,
    pub pressure_alt_m: f64,
}

/// Magnetic field in body axes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MagOut {
    pub field_gauss: [f64; 3],
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AirspeedOut {
    pub diff_pressure_pa: f64,
    pub temperature_c: f64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpsOut {
    /// 3 = 3D fix.
    pub fix_type: u8,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_msl_m: f64,
    pub vel_ned_m_s: [f64; 3],
    pub eph_m: f64,
    pub epv_m: f64,
    pub satellites: u8,
}

/// The sensors produced by one `step`: the IMU always, the others when they are due.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutput {
    pub imu: ImuOut,
    pub baro: Option<BaroOut>,
    pub mag: Option<MagOut>,
    pub airspeed: Option<AirspeedOut>,
    pub gps: Option<GpsOut>,
}

/// The simulated aircraft (crude first version: vertical point mass).
pub struct Simulation {
    airframe: Airframe,
    config: SimConfig,
    time_us: u64,
    bad_controls: u64,
    pos: [f64; 3],
    vel: [f64; 3],
}

impl Simulation {
    pub fn new(airframe: Airframe, config: SimConfig) -> Simulation {
        let pos = match config.initial {
            InitialState::Ground { .. } => [0.0; 3],
            InitialState::Air { altitude_m, .. } => [0.0, 0.0, -altitude_m],
        };
        Simulation { airframe, config, time_us: 0, bad_controls: 0, pos, vel: [0.0; 3] }
    }

    /// Advance by `dt_s` (rounded to whole physics steps) holding `controls` (wire order).
    pub fn step(&mut self, controls: &[f32; 8], dt_s: f64) -> StepOutput {
        let mut c = [0.0f64; 8];
        for (i, v) in controls.iter().enumerate() {
            let (lo, hi) = if i < 3 || i == 4 { (0.0, 1.0) } else { (-1.0, 1.0) };
            if v.is_nan() || (*v as f64) < lo || (*v as f64) > hi {
                self.bad_controls += 1;
            }
            c[i] = if v.is_nan() { 0.0 } else { (*v as f64).clamp(lo, hi) };
        }
        let h = 1.0 / self.config.physics_rate_hz;
        let n = ((dt_s / h).round() as u64).max(1);
        let g = self.airframe.environment.gravity_m_s2;
        let m = self.airframe.mass.total_kg();
        let thrust = 27.0 * (c[0] + c[1]) + 17.0 * c[2];
        for _ in 0..n {
            let az = g - thrust / m;
            self.vel[2] += az * h;
            self.pos[2] += self.vel[2] * h;
            if self.pos[2] > 0.0 {
                self.pos[2] = 0.0;
                self.vel[2] = self.vel[2].min(0.0);
            }
            self.time_us += (h * 1e6).round() as u64;
        }
        StepOutput {
            imu: ImuOut { accel_m_s2: [0.0, 0.0, -thrust / m], gyro_rad_s: [0.0; 3] },
            ..Default::default()
        }
    }

    pub fn time_us(&self) -> u64 {
        self.time_us
    }

    pub fn truth(&self) -> TruthState {
        TruthState {
            time_us: self.time_us,
            position_ned_m: self.pos,
            velocity_ned_m_s: self.vel,
            attitude_quat: [1.0, 0.0, 0.0, 0.0],
            lat_deg: self.config.origin.lat_deg,
            lon_deg: self.config.origin.lon_deg,
            alt_msl_m: self.config.origin.alt_msl_m - self.pos[2],
            on_ground: self.pos[2] >= 0.0,
            battery_voltage_v: 16.8,
            battery_remaining: 1.0,
            ..Default::default()
        }
    }

    pub fn bad_controls(&self) -> u64 {
        self.bad_controls
    }

    pub fn airframe(&self) -> &Airframe {
        &self.airframe
    }

    pub fn config(&self) -> &SimConfig {
        &self.config
    }
}
