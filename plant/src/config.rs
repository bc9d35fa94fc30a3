//! What a run is configured with (everything that is not the airframe): seed, rates, origin,
//! initial state, wind, turbulence, scripted disturbances and sensor faults.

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

/// A thermal: a column of rising air at a fixed point, its vertical speed a Gaussian of the
/// horizontal distance from its core, w = W0 exp(-(r/R)^2) (Wharington's thermal model, the
/// shape ArduSoar's thermal estimator fits; plant/MODEL.md "Thermals"). Uniform in height
/// from the ground up; it exists from `start_s` on (plant time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thermal {
    /// Core position, north and east of the origin, m.
    pub center_ne_m: [f64; 2],
    /// Updraft at the core, m/s (up positive).
    pub strength_m_s: f64,
    /// Gaussian radius R, m: the updraft is W0/e there.
    pub radius_m: f64,
    pub start_s: f64,
}

impl Thermal {
    /// Updraft at (north, east) at plant time `t_s`, m/s (up positive).
    pub fn updraft_m_s(&self, north_m: f64, east_m: f64, t_s: f64) -> f64 {
        if t_s < self.start_s || self.radius_m <= 0.0 {
            return 0.0;
        }
        let (dn, de) = (north_m - self.center_ne_m[0], east_m - self.center_ne_m[1]);
        self.strength_m_s * (-(dn * dn + de * de) / (self.radius_m * self.radius_m)).exp()
    }
}

/// The sum of the thermals' updrafts at (north, east), m/s (up positive).
pub fn updraft_m_s(thermals: &[Thermal], north_m: f64, east_m: f64, t_s: f64) -> f64 {
    thermals.iter().map(|t| t.updraft_m_s(north_m, east_m, t_s)).sum()
}

/// What a scripted sensor fault does to its sensor while it lasts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SensorFaultKind {
    /// The pitot's ram port is blocked (ice, an insect, a cover left on) and its drain hole
    /// vents the total-pressure line to static: the differential pressure falls to the sensor's
    /// zero offset and noise, whatever the airspeed.
    PitotBlocked,
    /// The IMU repeats its last sample (a hung bus returning stale registers).
    ImuStuck,
    /// The gyro bias steps by this much (body axes, rad/s): a shock or a temperature jump.
    GyroBiasJump { rad_s: [f64; 3] },
    /// The accelerometer bias steps by this much (body axes, m/s^2).
    AccelBiasJump { m_s2: [f64; 3] },
    /// Extra white noise on every IMU sample (1 sigma): a vibration burst, a loose mount.
    ImuNoiseBurst { gyro_rad_s: f64, accel_m_s2: f64 },
    /// The barometer repeats its last pressure (a static port blocked or a hung sensor).
    BaroFreeze,
    /// The barometer's pressure steps as if the height changed by `height_m` (a gust on the
    /// static port, a sensor reset).
    BaroJump { height_m: f64 },
    /// The magnetometer stops answering (a broken I2C cable, a dead sensor).
    MagSilent,
    /// A field added to the magnetometer's reading in body axes, gauss (current in a wire
    /// near the compass, a magnet).
    MagInterference { field_gauss: [f64; 3] },
    /// The accelerometer reads each body axis times this factor (a scale error, before its
    /// bias and noise are added): what a six-position calibration finds.
    AccelScale { scale: [f64; 3] },
    /// The aircraft held still by hand in this attitude (roll, pitch, yaw, rad), as a
    /// six-position accelerometer calibration asks: the IMU reads a body at rest there
    /// (gravity's specific force, no rotation) whatever the simulated body does on its gear.
    Held { attitude_rad: [f64; 3] },
}

/// A scripted sensor fault from `start_s` for `duration_s` (plant time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorFault {
    pub start_s: f64,
    pub duration_s: f64,
    pub kind: SensorFaultKind,
}

impl SensorFault {
    pub fn active_at(&self, time_us: u64) -> bool {
        let t_s = time_us as f64 * 1e-6;
        t_s >= self.start_s && t_s < self.start_s + self.duration_s
    }
}

/// How `Simulation` integrates the equations of motion over one physics step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// Classical Runge-Kutta, four model evaluations per step (fourth order): the reference.
    Rk4,
    /// Heun's method (explicit trapezoid), two evaluations per step (second order). At the
    /// default 500 Hz its trajectories stay within the bounds of `plant/tests/accuracy.rs` of
    /// the 10 kHz RK4 reference (the hold of servo, tilt and battery states over a physics
    /// step, not the integrator's order, sets the error: RK4 is no closer at the same rate).
    #[default]
    Heun,
}

/// Everything about a run that is not the airframe.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    pub seed: u64,
    pub physics_rate_hz: f64,
    pub integrator: Integrator,
    pub origin: GeoOrigin,
    pub initial: InitialState,
    pub wind: Wind,
    pub turbulence: Option<Turbulence>,
    pub disturbances: Vec<Disturbance>,
    pub sensor_faults: Vec<SensorFault>,
    /// Updrafts added to the wind at the aircraft's position.
    pub thermals: Vec<Thermal>,
    /// false gives ideal sensors (no noise, no bias) for tests.
    pub sensor_noise: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 1,
            physics_rate_hz: 500.0,
            integrator: Integrator::default(),
            origin: GeoOrigin::default(),
            initial: InitialState::default(),
            wind: Wind::default(),
            turbulence: None,
            disturbances: Vec::new(),
            sensor_faults: Vec::new(),
            thermals: Vec::new(),
            sensor_noise: true,
        }
    }
}

#[cfg(test)]
mod thermal_tests {
    use super::*;

    #[test]
    fn thermal_is_a_gaussian_of_the_distance_from_its_core() {
        let t = Thermal {
            center_ne_m: [100.0, -50.0],
            strength_m_s: 3.0,
            radius_m: 80.0,
            start_s: 0.0,
        };
        assert!((t.updraft_m_s(100.0, -50.0, 1.0) - 3.0).abs() < 1e-12);
        // At R: W0/e, in every direction.
        let at_r = 3.0 / std::f64::consts::E;
        assert!((t.updraft_m_s(180.0, -50.0, 1.0) - at_r).abs() < 1e-12);
        assert!((t.updraft_m_s(100.0, 30.0, 1.0) - at_r).abs() < 1e-12);
        assert!(t.updraft_m_s(100.0, 400.0, 1.0) < 1e-9);
    }

    #[test]
    fn thermal_starts_at_its_time_and_thermals_add() {
        let a =
            Thermal { center_ne_m: [0.0, 0.0], strength_m_s: 2.0, radius_m: 50.0, start_s: 10.0 };
        let b =
            Thermal { center_ne_m: [0.0, 0.0], strength_m_s: 1.0, radius_m: 50.0, start_s: 0.0 };
        assert_eq!(a.updraft_m_s(0.0, 0.0, 9.9), 0.0);
        assert!((updraft_m_s(&[a, b], 0.0, 0.0, 10.0) - 3.0).abs() < 1e-12);
    }
}
