//! Sensor models (docs/airframe.md "Sensors"): IMU every step, barometer, magnetometer and airspeed
//! at their rates, GPS at 5 Hz with latency and a correlated position error.
//!
//! Noise figures come from `[sensors]` in the airframe file. Biases are drawn once per seed.
//! With `noise == false` every output is the ideal value (tests, identification).

use crate::airframe::{EnvironmentParams, SensorParams};
use crate::config::{GeoOrigin, SensorFault, SensorFaultKind};
use crate::environment::{atmosphere, pressure_altitude_m};
use crate::geo::ned_to_geodetic;
use crate::outputs::{AirspeedOut, BaroOut, GpsOut, ImuOut, MagOut};
use crate::rng::Pcg32;
use nalgebra::{UnitQuaternion, Vector3};
use std::collections::VecDeque;

const KELVIN_0C: f64 = 273.15;

/// What the sensors see at the end of a step (truth).
#[derive(Clone, Copy, Debug)]
pub struct SensorTruth {
    pub time_us: u64,
    /// Step-averaged specific force and angular rate (the IMU's anti-alias filter).
    pub accel_body_m_s2: Vector3<f64>,
    pub gyro_body_rad_s: Vector3<f64>,
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_m_s: Vector3<f64>,
    pub attitude: UnitQuaternion<f64>,
    /// Air-relative velocity, body axes.
    pub v_air_body_m_s: Vector3<f64>,
}

/// A due-time schedule for a periodic sensor.
#[derive(Clone, Debug)]
struct Schedule {
    period_us: u64,
    next_us: u64,
}

impl Schedule {
    fn new(rate_hz: f64) -> Schedule {
        Schedule { period_us: (1e6 / rate_hz).round().max(1.0) as u64, next_us: 0 }
    }

    fn due(&mut self, now_us: u64) -> bool {
        if now_us < self.next_us {
            return false;
        }
        while self.next_us <= now_us {
            self.next_us += self.period_us;
        }
        true
    }
}

#[derive(Clone, Debug)]
pub struct Sensors {
    p: SensorParams,
    env: EnvironmentParams,
    origin: GeoOrigin,
    noise: bool,
    rng: Pcg32,
    gyro_bias: Vector3<f64>,
    accel_bias: Vector3<f64>,
    airspeed_offset_pa: f64,
    faults: Vec<SensorFault>,
    /// The last outputs, for the faults that freeze a sensor.
    last_imu: Option<ImuOut>,
    last_pressure_pa: Option<f64>,
    gps_error_m: Vector3<f64>,
    baro: Schedule,
    mag: Schedule,
    airspeed: Schedule,
    gps: Schedule,
    /// (time, position, velocity) history for the GPS latency.
    history: VecDeque<(u64, Vector3<f64>, Vector3<f64>)>,
}

impl Sensors {
    pub fn new(
        p: &SensorParams,
        env: &EnvironmentParams,
        origin: GeoOrigin,
        seed: u64,
        noise: bool,
        faults: &[SensorFault],
    ) -> Sensors {
        let mut rng = Pcg32::new(seed, 0x7365_6e73);
        let (gyro_bias, accel_bias, offset, gps0) = if noise {
            (
                Vector3::from(rng.normal3(p.imu_gyro_bias_deg_s.to_radians())),
                Vector3::from(rng.normal3(p.imu_accel_bias_m_s2)),
                p.airspeed_offset_pa * rng.normal(),
                Vector3::new(
                    p.gps_horizontal_sigma_m * rng.normal(),
                    p.gps_horizontal_sigma_m * rng.normal(),
                    p.gps_vertical_sigma_m * rng.normal(),
                ),
            )
        } else {
            (Vector3::zeros(), Vector3::zeros(), 0.0, Vector3::zeros())
        };
        Sensors {
            p: p.clone(),
            env: env.clone(),
            origin,
            noise,
            rng,
            gyro_bias,
            accel_bias,
            airspeed_offset_pa: offset,
            faults: faults.to_vec(),
            last_imu: None,
            last_pressure_pa: None,
            gps_error_m: gps0,
            baro: Schedule::new(p.baro_rate_hz),
            mag: Schedule::new(p.mag_rate_hz),
            airspeed: Schedule::new(p.airspeed_rate_hz),
            gps: Schedule::new(p.gps_rate_hz),
            history: VecDeque::new(),
        }
    }

    fn gauss(&mut self, sigma: f64) -> f64 {
        if self.noise {
            sigma * self.rng.normal()
        } else {
            0.0
        }
    }

    fn gauss3(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(self.gauss(sigma), self.gauss(sigma), self.gauss(sigma))
    }

    /// The faults in force at `time_us`.
    fn active(&self, time_us: u64) -> impl Iterator<Item = SensorFaultKind> + '_ {
        self.faults.iter().filter(move |f| f.active_at(time_us)).map(|f| f.kind)
    }

    fn fault_active(&self, kind: SensorFaultKind, time_us: u64) -> bool {
        self.active(time_us).any(|k| k == kind)
    }

    /// The IMU sample with the faults in force applied (none: `imu` unchanged).
    fn imu_faults(&mut self, imu: ImuOut, time_us: u64) -> ImuOut {
        if self.faults.is_empty() {
            return imu;
        }
        let (mut g, mut a) = (Vector3::from(imu.gyro_rad_s), Vector3::from(imu.accel_m_s2));
        for i in 0..self.faults.len() {
            let f = self.faults[i];
            if !f.active_at(time_us) {
                continue;
            }
            match f.kind {
                SensorFaultKind::ImuStuck => {
                    if let Some(last) = self.last_imu {
                        return last;
                    }
                }
                SensorFaultKind::GyroBiasJump { rad_s } => g += Vector3::from(rad_s),
                SensorFaultKind::AccelBiasJump { m_s2 } => a += Vector3::from(m_s2),
                // Drawn even with ideal sensors (`noise` false): the fault is the noise.
                SensorFaultKind::ImuNoiseBurst { gyro_rad_s, accel_m_s2 } => {
                    g += Vector3::from(self.rng.normal3(gyro_rad_s));
                    a += Vector3::from(self.rng.normal3(accel_m_s2));
                }
                _ => {}
            }
        }
        let out = ImuOut { accel_m_s2: a.into(), gyro_rad_s: g.into() };
        self.last_imu = Some(out);
        out
    }

    /// IMU: gyro white noise 0.05 deg/s RMS + bias; accel density 400 ug/sqrt(Hz) over the
    /// DLPF bandwidth + bias.
    pub fn imu(&mut self, t: &SensorTruth) -> ImuOut {
        let gyro_sigma = self.p.imu_gyro_noise_deg_s.to_radians();
        let accel_sigma = self.p.imu_accel_noise_ug_rthz
            * 1e-6
            * self.env.gravity_m_s2
            * self.p.imu_accel_bandwidth_hz.sqrt();
        let (mut gyro, mut accel) = (t.gyro_body_rad_s, t.accel_body_m_s2);
        // Held first (it replaces the body's motion), then the scale error on what is read.
        for k in self.active(t.time_us) {
            if let SensorFaultKind::Held { attitude_rad: [r, p, y] } = k {
                let body_to_ned = UnitQuaternion::from_euler_angles(r, p, y);
                let at_rest = Vector3::new(0.0, 0.0, -self.env.gravity_m_s2);
                accel = body_to_ned.inverse_transform_vector(&at_rest);
                gyro = Vector3::zeros();
            }
        }
        for k in self.active(t.time_us) {
            if let SensorFaultKind::AccelScale { scale } = k {
                accel.component_mul_assign(&Vector3::from(scale));
            }
        }
        let g = gyro + self.gyro_bias + self.gauss3(gyro_sigma);
        let a = accel + self.accel_bias + self.gauss3(accel_sigma);
        ImuOut { accel_m_s2: a.into(), gyro_rad_s: g.into() }
    }

    /// All sensors due at `t.time_us` (the IMU always).
    pub fn sample(
        &mut self,
        t: &SensorTruth,
    ) -> (ImuOut, Option<BaroOut>, Option<MagOut>, Option<AirspeedOut>, Option<GpsOut>) {
        let imu = self.imu(t);
        let imu = self.imu_faults(imu, t.time_us);
        // The air at the aircraft only when a sensor that reads it is due (its pressure is a
        // power function: at the IMU's rate it was a fifth of the sensors' cost).
        let alt_msl = self.origin.alt_msl_m - t.pos_ned_m.z;
        let baro_due = self.baro.due(t.time_us);
        let mag_due = self.mag.due(t.time_us);
        let airspeed_due = self.airspeed.due(t.time_us);
        let air = (baro_due || airspeed_due).then(|| atmosphere(&self.env, alt_msl));
        let temp_c = air.map_or(0.0, |a| a.temperature_k - KELVIN_0C);
        let baro = if let (true, Some(air)) = (baro_due, air) {
            // Noise specified in metres, applied as pressure through dp/dh = -rho g.
            let rho_true = air.pressure_pa / (287.053 * air.temperature_k);
            let dp = self.gauss(self.p.baro_noise_m) * rho_true * self.env.gravity_m_s2;
            let mut pressure = air.pressure_pa - dp;
            for k in self.active(t.time_us) {
                match k {
                    SensorFaultKind::BaroFreeze => {
                        pressure = self.last_pressure_pa.unwrap_or(pressure);
                    }
                    SensorFaultKind::BaroJump { height_m } => {
                        pressure -= height_m * rho_true * self.env.gravity_m_s2;
                    }
                    _ => {}
                }
            }
            self.last_pressure_pa = Some(pressure);
            Some(BaroOut {
                pressure_pa: pressure,
                temperature_c: temp_c,
                pressure_alt_m: pressure_altitude_m(&self.env, pressure),
            })
        } else {
            None
        };
        let mag_silent = self.fault_active(SensorFaultKind::MagSilent, t.time_us);
        let mag = if mag_due && !mag_silent {
            let field = t.attitude.inverse() * Vector3::from(self.p.mag_field_ned_gauss);
            let mut noisy = field + self.gauss3(self.p.mag_noise_gauss);
            for k in self.active(t.time_us) {
                if let SensorFaultKind::MagInterference { field_gauss } = k {
                    noisy += Vector3::from(field_gauss);
                }
            }
            Some(MagOut { field_gauss: noisy.into() })
        } else {
            None
        };
        let airspeed = if let (true, Some(air)) = (airspeed_due, air) {
            // Pitot along body x: dynamic pressure of the axial component (real air density).
            let rho_true = air.pressure_pa / (287.053 * air.temperature_k);
            let u = t.v_air_body_m_s.x.max(0.0);
            let blocked = self.fault_active(SensorFaultKind::PitotBlocked, t.time_us);
            let q = if blocked { 0.0 } else { 0.5 * rho_true * u * u }
                + self.airspeed_offset_pa
                + self.gauss(self.p.airspeed_noise_pa);
            Some(AirspeedOut { diff_pressure_pa: q, temperature_c: temp_c })
        } else {
            None
        };
        self.history.push_back((t.time_us, t.pos_ned_m, t.vel_ned_m_s));
        let latency_us = (self.p.gps_latency_s * 1e6) as u64;
        while self.history.len() > 1 && self.history[1].0 + latency_us <= t.time_us {
            self.history.pop_front();
        }
        let gps = if self.gps.due(t.time_us) {
            let dt = 1.0 / self.p.gps_rate_hz;
            let a = (-dt / self.p.gps_error_time_constant_s).exp();
            let s = (1.0 - a * a).sqrt();
            let (h, v) = (self.p.gps_horizontal_sigma_m, self.p.gps_vertical_sigma_m);
            let drive = Vector3::new(self.gauss(h * s), self.gauss(h * s), self.gauss(v * s));
            self.gps_error_m = self.gps_error_m * a + drive;
            let (_, pos, vel) = self.history[0];
            let (lat, lon, alt) = ned_to_geodetic(&self.origin, (pos + self.gps_error_m).into());
            let vel_noisy = vel + self.gauss3(self.p.gps_velocity_sigma_m_s);
            Some(GpsOut {
                fix_type: 3,
                lat_deg: lat,
                lon_deg: lon,
                alt_msl_m: alt,
                vel_ned_m_s: vel_noisy.into(),
                eph_m: self.p.gps_horizontal_sigma_m,
                epv_m: self.p.gps_vertical_sigma_m,
                satellites: self.p.gps_satellites,
            })
        } else {
            None
        };
        (imu, baro, mag, airspeed, gps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::Airframe;

    fn truth(time_us: u64) -> SensorTruth {
        SensorTruth {
            time_us,
            accel_body_m_s2: Vector3::new(0.0, 0.0, -9.81),
            gyro_body_rad_s: Vector3::new(0.01 * time_us as f64 * 1e-6, 0.0, 0.0),
            pos_ned_m: Vector3::new(0.0, 0.0, -100.0 - 1e-6 * time_us as f64),
            vel_ned_m_s: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            v_air_body_m_s: Vector3::new(18.0, 0.0, 0.0),
        }
    }

    /// Noise-free sensors with one fault from 1 s to 2 s: (before, during, after) of `read`,
    /// each the last value seen in its second.
    fn around<T: Copy>(
        kind: SensorFaultKind,
        mut read: impl FnMut(&mut Sensors, &SensorTruth) -> Option<T>,
    ) -> [T; 3] {
        let af = Airframe::pacflyer();
        let fault = SensorFault { start_s: 1.0, duration_s: 1.0, kind };
        let mut s =
            Sensors::new(&af.sensors, &af.environment, GeoOrigin::default(), 1, false, &[fault]);
        let mut seen = [None; 3];
        for step in 0..3000 {
            let t = truth(step * 1000);
            if let Some(v) = read(&mut s, &t) {
                seen[(step / 1000) as usize] = Some(v);
            }
        }
        seen.map(|v| v.expect("a sample every second"))
    }

    #[test]
    fn each_fault_acts_on_its_sensor_only_while_it_lasts() {
        let dp = |s: &mut Sensors, t: &SensorTruth| s.sample(t).3.map(|a| a.diff_pressure_pa);
        let [b, d, a] = around(SensorFaultKind::PitotBlocked, dp);
        assert!(b > 150.0 && d.abs() < 1e-9 && a > 150.0, "{b} {d} {a}");

        let gyro_x = |s: &mut Sensors, t: &SensorTruth| Some(s.sample(t).0.gyro_rad_s[0]);
        let [b, d, a] = around(SensorFaultKind::ImuStuck, gyro_x);
        // The truth's roll rate grows 0.01 rad/s per second: stuck at its value at 1 s.
        assert!((b - 0.01).abs() < 1e-4 && (d - 0.01).abs() < 1e-4 && (a - 0.03).abs() < 1e-4);
        let jump = SensorFaultKind::GyroBiasJump { rad_s: [0.5, 0.0, 0.0] };
        let [_, d, a] = around(jump, gyro_x);
        assert!((d - 0.52).abs() < 1e-4 && (a - 0.03).abs() < 1e-4, "{d} {a}");
        let accel_z = |s: &mut Sensors, t: &SensorTruth| Some(s.sample(t).0.accel_m_s2[2]);
        let [_, d, _] = around(SensorFaultKind::AccelBiasJump { m_s2: [0.0, 0.0, 1.0] }, accel_z);
        assert!((d + 8.81).abs() < 1e-9, "{d}");
        let [b, d, a] = around(SensorFaultKind::AccelScale { scale: [1.0, 1.0, 1.02] }, accel_z);
        assert!((d - 1.02 * b).abs() < 1e-9 && (a - b).abs() < 1e-9, "{b} {d} {a}");
        // Held nose up: the specific force along body x, no rotation, whatever the truth does.
        let nose_up = SensorFaultKind::Held { attitude_rad: [0.0, 90f64.to_radians(), 0.3] };
        let imu = |s: &mut Sensors, t: &SensorTruth| Some(s.sample(t).0);
        let [_, d, a] = around(nose_up, imu);
        let g = Airframe::pacflyer().environment.gravity_m_s2;
        assert!((d.accel_m_s2[0] - g).abs() < 1e-9 && d.accel_m_s2[2].abs() < 1e-9, "{d:?}");
        assert!(d.gyro_rad_s == [0.0; 3] && a.gyro_rad_s[0] > 0.02, "{d:?} {a:?}");

        let alt = |s: &mut Sensors, t: &SensorTruth| s.sample(t).1.map(|b| b.pressure_alt_m);
        let [b, d, a] = around(SensorFaultKind::BaroFreeze, alt);
        // Climbing 1 m/s (truth): frozen at about the 1 s height while the truth went on.
        assert!(d - b < 0.2 && a - b > 1.5, "{b} {d} {a}");
        let [b, d, a] = around(SensorFaultKind::BaroJump { height_m: 20.0 }, alt);
        assert!((d - b - 21.0).abs() < 0.3 && (a - b - 2.0).abs() < 0.3, "{b} {d} {a}");

        let mag_x = |s: &mut Sensors, t: &SensorTruth| s.sample(t).2.map(|m| m.field_gauss[0]);
        let added = SensorFaultKind::MagInterference { field_gauss: [0.3, 0.0, 0.0] };
        let [b, d, a] = around(added, mag_x);
        assert!((d - b - 0.3).abs() < 1e-9 && (a - b).abs() < 1e-9, "{b} {d} {a}");
        // Samples per second: 50 before and after, none while silent.
        let mut counts = [0; 3];
        around(SensorFaultKind::MagSilent, |s, t| {
            if s.sample(t).2.is_some() {
                counts[(t.time_us / 1_000_000) as usize] += 1;
            }
            Some(())
        });
        assert_eq!(counts, [50, 0, 50]);
    }

    #[test]
    fn a_noise_burst_adds_noise_even_to_ideal_sensors() {
        let burst = SensorFaultKind::ImuNoiseBurst { gyro_rad_s: 0.2, accel_m_s2: 2.0 };
        let gyro_y = |s: &mut Sensors, t: &SensorTruth| Some(s.sample(t).0.gyro_rad_s[1]);
        let [b, d, a] = around(burst, gyro_y);
        assert!(b == 0.0 && a == 0.0 && d != 0.0, "{b} {d} {a}");
    }
}
