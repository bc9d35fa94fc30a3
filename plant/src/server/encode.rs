//! Simulation output -> MAVLink HIL messages, in the units the MAVLink common dialect defines.
//!
//! `HIL_SENSOR`: accel m/s^2, gyro rad/s, mag gauss (body FRD), abs/diff pressure hPa,
//! pressure altitude m, temperature degC; `fields_updated` says which sensors are new this step
//! (the others repeat their last value, so a reader that ignores the bits still sees sane data).
//! `HIL_GPS`: lat/lon degE7, alt mm MSL, eph/epv cm, vel/vn/ve/vd cm/s, cog cdeg.
//! `HIL_STATE_QUATERNION`: ground truth; speeds cm/s, accelerations mG.
//! `BATTERY_STATUS`: the power module's reading: cell voltages mV, current cA.

use mavlink::dialects::common::{
    HilSensorUpdatedFlags, MavBatteryFunction, MavBatteryType, BATTERY_STATUS_DATA, HIL_GPS_DATA,
    HIL_SENSOR_DATA, HIL_STATE_QUATERNION_DATA,
};

use crate::airframe::EnvironmentParams;
use crate::{GpsOut, StepOutput, TruthState};

/// Standard gravity for the mG unit of `HIL_STATE_QUATERNION` (MAVLink's definition).
const G0_M_S2: f64 = 9.80665;
/// Specific gas constant of dry air, J/(kg K) (ISA).
const R_AIR_J_KG_K: f64 = 287.052_87;
/// "Unknown" for the u16 fields of `HIL_GPS` (MAVLink: UINT16_MAX).
const UNKNOWN_U16: u16 = u16::MAX;

fn sat_i16(x: f64) -> i16 {
    x.round().clamp(i16::MIN as f64, i16::MAX as f64) as i16
}

/// u16 with `u16::MAX` kept free for "unknown".
fn sat_u16(x: f64) -> u16 {
    x.round().clamp(0.0, (u16::MAX - 1) as f64) as u16
}

fn deg_e7(deg: f64) -> i32 {
    (deg * 1e7).round().clamp(i32::MIN as f64, i32::MAX as f64) as i32
}

fn mm(m: f64) -> i32 {
    (m * 1e3).round().clamp(i32::MIN as f64, i32::MAX as f64) as i32
}

/// Course over ground in centidegrees 0..35999 from a NED velocity.
pub fn cog_cdeg(vn_m_s: f64, ve_m_s: f64) -> u16 {
    let deg = ve_m_s.atan2(vn_m_s).to_degrees().rem_euclid(360.0);
    ((deg * 100.0).round() as u32 % 36_000) as u16
}

/// ISA density ratio rho/rho0 at `alt_msl_m` (troposphere), for indicated airspeed.
pub fn density_ratio(env: &EnvironmentParams, alt_msl_m: f64) -> f64 {
    let t0 = env.sea_level_temperature_k;
    let t = (t0 - env.lapse_rate_k_m * alt_msl_m).max(1.0);
    let exponent = env.gravity_m_s2 / (env.lapse_rate_k_m * R_AIR_J_KG_K) - 1.0;
    (t / t0).powf(exponent)
}

/// Builds `HIL_SENSOR` and remembers the last value of each sensor between updates.
#[derive(Clone, Debug, Default)]
pub struct SensorEncoder {
    last: HIL_SENSOR_DATA,
}

impl SensorEncoder {
    pub fn sensor(&mut self, time_us: u64, out: &StepOutput) -> HIL_SENSOR_DATA {
        let m = &mut self.last;
        m.time_usec = time_us;
        let f = |x: f64| x as f32;
        [m.xacc, m.yacc, m.zacc] = out.imu.accel_m_s2.map(f);
        [m.xgyro, m.ygyro, m.zgyro] = out.imu.gyro_rad_s.map(f);
        let mut bits = HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_XACC
            | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_YACC
            | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_ZACC
            | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_XGYRO
            | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_YGYRO
            | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_ZGYRO;
        if let Some(mag) = &out.mag {
            [m.xmag, m.ymag, m.zmag] = mag.field_gauss.map(f);
            bits |= HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_XMAG
                | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_YMAG
                | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_ZMAG;
        }
        if let Some(baro) = &out.baro {
            m.abs_pressure = (baro.pressure_pa / 100.0) as f32;
            m.pressure_alt = baro.pressure_alt_m as f32;
            m.temperature = baro.temperature_c as f32;
            bits |= HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_ABS_PRESSURE
                | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_PRESSURE_ALT
                | HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_TEMPERATURE;
        }
        if let Some(air) = &out.airspeed {
            m.diff_pressure = (air.diff_pressure_pa / 100.0) as f32;
            bits |= HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_DIFF_PRESSURE;
        }
        m.fields_updated = bits;
        m.clone()
    }
}

// `..DEFAULT` is needless without the extension fields, needed with them.
#[allow(clippy::needless_update)]
pub fn gps(time_us: u64, g: &GpsOut) -> HIL_GPS_DATA {
    let [vn, ve, vd] = g.vel_ned_m_s;
    let ground_speed_m_s = vn.hypot(ve);
    let finite_or_unknown = |x: f64| if x.is_finite() { sat_u16(x * 100.0) } else { UNKNOWN_U16 };
    HIL_GPS_DATA {
        time_usec: time_us,
        lat: deg_e7(g.lat_deg),
        lon: deg_e7(g.lon_deg),
        alt: mm(g.alt_msl_m),
        eph: finite_or_unknown(g.eph_m),
        epv: finite_or_unknown(g.epv_m),
        vel: sat_u16(ground_speed_m_s * 100.0),
        vn: sat_i16(vn * 100.0),
        ve: sat_i16(ve * 100.0),
        vd: sat_i16(vd * 100.0),
        cog: if ground_speed_m_s > 0.0 { cog_cdeg(vn, ve) } else { UNKNOWN_U16 },
        fix_type: g.fix_type,
        satellites_visible: g.satellites,
        // Extension fields (id, yaw) exist when mavlink-bindgen has `mav2-message-extensions`,
        // which the autopilot's build-dependency switches on for the whole workspace.
        ..HIL_GPS_DATA::DEFAULT
    }
}

/// The battery monitor's reading of the pack: the terminal voltage split evenly over the
/// `cells` (the model has no cell imbalance), the current drawn; the consumed charge and the
/// remaining percent are left to the autopilot's monitor (-1: not measured).
pub fn battery_status(t: &TruthState, cells: u32) -> BATTERY_STATUS_DATA {
    let mut voltages = [u16::MAX; 10];
    let n = (cells as usize).clamp(1, voltages.len());
    let cell_mv = sat_u16(t.battery_voltage_v / n as f64 * 1000.0);
    voltages[..n].fill(cell_mv);
    BATTERY_STATUS_DATA {
        current_consumed: -1,
        energy_consumed: -1,
        temperature: i16::MAX,
        voltages,
        current_battery: sat_i16(t.battery_current_a * 100.0),
        battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
        mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
        battery_remaining: -1,
        ..BATTERY_STATUS_DATA::DEFAULT
    }
}

pub fn state_quaternion(t: &TruthState, env: &EnvironmentParams) -> HIL_STATE_QUATERNION_DATA {
    let ias_m_s = t.airspeed_m_s * density_ratio(env, t.alt_msl_m).sqrt();
    let mg = |a: f64| sat_i16(a / G0_M_S2 * 1000.0);
    HIL_STATE_QUATERNION_DATA {
        time_usec: t.time_us,
        attitude_quaternion: t.attitude_quat.map(|x| x as f32),
        rollspeed: t.rates_body_rad_s[0] as f32,
        pitchspeed: t.rates_body_rad_s[1] as f32,
        yawspeed: t.rates_body_rad_s[2] as f32,
        lat: deg_e7(t.lat_deg),
        lon: deg_e7(t.lon_deg),
        alt: mm(t.alt_msl_m),
        vx: sat_i16(t.velocity_ned_m_s[0] * 100.0),
        vy: sat_i16(t.velocity_ned_m_s[1] * 100.0),
        vz: sat_i16(t.velocity_ned_m_s[2] * 100.0),
        ind_airspeed: sat_u16(ias_m_s * 100.0),
        true_airspeed: sat_u16(t.airspeed_m_s * 100.0),
        xacc: mg(t.accel_body_m_s2[0]),
        yacc: mg(t.accel_body_m_s2[1]),
        zacc: mg(t.accel_body_m_s2[2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Airframe, AirspeedOut, BaroOut, ImuOut, MagOut};

    #[test]
    fn sensor_units_and_update_bits() {
        let mut enc = SensorEncoder::default();
        let mut out = StepOutput {
            imu: ImuOut { accel_m_s2: [0.1, -0.2, -9.8], gyro_rad_s: [0.01, 0.02, -0.03] },
            baro: Some(BaroOut {
                pressure_pa: 95_461.0,
                temperature_c: 11.8,
                pressure_alt_m: 488.0,
            }),
            mag: Some(MagOut { field_gauss: [0.21, 0.01, 0.42] }),
            airspeed: Some(AirspeedOut { diff_pressure_pa: 245.0, temperature_c: 11.8 }),
            gps: None,
        };
        let s = enc.sensor(10_000, &out);
        assert_eq!(s.time_usec, 10_000);
        assert_eq!((s.xacc, s.zacc, s.zgyro), (0.1, -9.8, -0.03));
        assert!((s.abs_pressure - 954.61).abs() < 1e-3);
        assert!((s.diff_pressure - 2.45).abs() < 1e-6);
        assert_eq!((s.pressure_alt, s.temperature, s.zmag), (488.0, 11.8, 0.42));
        assert_eq!(s.fields_updated.bits(), 0x1fff);
        // Next step: IMU only; the others keep their last value but lose their bits.
        out.baro = None;
        out.mag = None;
        out.airspeed = None;
        let s = enc.sensor(20_000, &out);
        assert_eq!(s.fields_updated.bits(), 0x3f);
        assert!((s.abs_pressure - 954.61).abs() < 1e-3);
        assert_eq!(s.zmag, 0.42);
    }

    #[test]
    fn gps_scaling_and_course() {
        let g = GpsOut {
            fix_type: 3,
            lat_deg: 47.397_742_1,
            lon_deg: -8.545_594_3,
            alt_msl_m: 488.123_4,
            vel_ned_m_s: [-3.0, -4.0, 0.5],
            eph_m: 1.2,
            epv_m: 2.5,
            satellites: 10,
        };
        let m = gps(5, &g);
        assert_eq!((m.lat, m.lon, m.alt), (473_977_421, -85_455_943, 488_123));
        assert_eq!((m.eph, m.epv, m.vel), (120, 250, 500));
        assert_eq!((m.vn, m.ve, m.vd), (-300, -400, 50));
        // atan2(-4, -3) = -126.87 deg -> 233.13 deg
        assert_eq!(m.cog, 23_313);
        assert_eq!((m.fix_type, m.satellites_visible), (3, 10));
        assert_eq!(cog_cdeg(1.0, 0.0), 0);
        assert_eq!(cog_cdeg(0.0, 1.0), 9000);
        assert_eq!(cog_cdeg(1.0, -1e-9), 0, "359.99999.. wraps to 0");
        let still = gps(5, &GpsOut { vel_ned_m_s: [0.0; 3], eph_m: f64::NAN, ..g });
        assert_eq!((still.cog, still.eph), (u16::MAX, u16::MAX));
    }

    #[test]
    fn battery_cells_and_current() {
        let t =
            TruthState { battery_voltage_v: 16.4, battery_current_a: 31.25, ..Default::default() };
        let b = battery_status(&t, 4);
        assert_eq!(&b.voltages[..5], &[4100, 4100, 4100, 4100, u16::MAX]);
        assert_eq!(b.current_battery, 3125);
        assert_eq!((b.current_consumed, b.battery_remaining), (-1, -1));
    }

    #[test]
    fn truth_scaling_and_indicated_airspeed() {
        let af = Airframe::pacflyer();
        let t = TruthState {
            time_us: 123,
            attitude_quat: [0.5, 0.5, -0.5, 0.5],
            velocity_ned_m_s: [20.0, -1.0, 400.0],
            accel_body_m_s2: [0.0, 0.0, -G0_M_S2],
            alt_msl_m: 0.0,
            airspeed_m_s: 20.0,
            ..Default::default()
        };
        let m = state_quaternion(&t, &af.environment);
        assert_eq!(m.attitude_quaternion, [0.5, 0.5, -0.5, 0.5]);
        assert_eq!((m.vx, m.vy, m.vz), (2000, -100, i16::MAX));
        assert_eq!(m.zacc, -1000);
        assert_eq!(m.true_airspeed, 2000);
        assert!((i32::from(m.ind_airspeed) - 2000).abs() <= 1, "IAS = TAS at sea level");
        let high = state_quaternion(&TruthState { alt_msl_m: 2000.0, ..t }, &af.environment);
        // ISA: rho(2000 m)/rho0 = 0.8217 -> IAS = 20 * 0.9065
        assert!((f64::from(high.ind_airspeed) - 1813.0).abs() < 3.0, "{}", high.ind_airspeed);
    }
}
