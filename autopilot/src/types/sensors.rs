//! Sensor samples as the shells hand them to the core. SI units, body frame FRD, earth NED.
//! Each struct mirrors what the real part (MPU-6000, MS5611, HMC5883L, u-blox, MPXV7002DP) or
//! the `HIL_SENSOR` / `HIL_GPS` messages deliver, already scaled to SI.

/// One IMU sample (MPU-6000): specific force and angular rate in the body frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImuSample {
    pub accel_m_s2: [f32; 3],
    pub gyro_rad_s: [f32; 3],
}

/// One barometer sample (MS5611).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaroSample {
    pub pressure_pa: f32,
    pub temperature_c: f32,
}

/// One magnetometer sample (HMC5883L), body frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MagSample {
    pub field_gauss: [f32; 3],
}

/// One differential-pressure sample (MPXV7002DP pitot).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AirspeedSample {
    pub diff_pressure_pa: f32,
    pub temperature_c: f32,
}

/// GPS fix type, as MAVLink `GPS_FIX_TYPE`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GpsFixType {
    #[default]
    NoFix = 1,
    Fix2d = 2,
    Fix3d = 3,
}

/// One GPS solution. Latitude/longitude in 1e-7 degrees (as on the wire: f32 cannot hold
/// degrees to centimetres), altitude above mean sea level in millimetres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpsFix {
    pub fix: GpsFixType,
    pub lat_e7: i32,
    pub lon_e7: i32,
    pub alt_msl_mm: i32,
    pub vel_ned_m_s: [f32; 3],
    /// Horizontal / vertical accuracy estimates, metres.
    pub h_acc_m: f32,
    pub v_acc_m: f32,
    pub satellites: u8,
}

/// RC input: up to 16 channel pulse widths in microseconds; `count` valid channels.
/// ArduPilot's default mapping: 1 roll, 2 pitch, 3 throttle, 4 yaw, 5 mode switch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RcInput {
    pub channels_us: [u16; 16],
    pub count: u8,
}

/// A ground station's RC override (RC_CHANNELS_OVERRIDE, MANUAL_CONTROL) with one meaning per
/// channel, whatever the message's own encoding: a pulse width in microseconds, [`Self::RELEASE`]
/// (the channel goes back to the receiver) or [`Self::KEEP`] (the channel's override, or its
/// absence, stays as it is). Channels 17 and 18 of RC_CHANNELS_OVERRIDE have no slot: the
/// core reads 16 channels, as [`RcInput`] carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RcOverride {
    pub channels_us: [u16; 16],
}

impl RcOverride {
    pub const RELEASE: u16 = 0;
    pub const KEEP: u16 = u16::MAX;
    /// Every channel kept: a message that changes nothing.
    pub const NONE: RcOverride = RcOverride { channels_us: [Self::KEEP; 16] };
}

/// Cells a [`BatterySample`] can carry (6S packs; BATTERY_STATUS has room for 10).
pub const BATTERY_MAX_CELLS: usize = 6;

/// One battery-monitor sample (on the board: the power module's voltage divider and current
/// sensor; in SITL: the plant's `BATTERY_STATUS`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BatterySample {
    /// Pack voltage at the terminals, V.
    pub voltage_v: f32,
    /// Current drawn from the pack, A (`None`: the monitor measures voltage only).
    pub current_a: Option<f32>,
    /// Cell voltages in mV where the monitor measures them (0 = not measured).
    pub cells_mv: [u16; BATTERY_MAX_CELLS],
}
