//! What the simulation hands out: ground truth and the sensor samples of one step.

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
    /// Aileron, elevator, rudder angles, signs as in autopilot/src/types/actuators.rs.
    pub surfaces_rad: [f64; 3],
    /// Current drawn from the battery (ESC power balance).
    pub battery_current_a: f64,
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
