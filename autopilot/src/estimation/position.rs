//! Position and velocity (NED, metres from the origin) from the accelerometer (rotated to the
//! earth frame), GPS position and velocity, and barometric altitude: [`kf3`]
//! filters for north/east (shared covariance) and down.
//!
//! GPS latency (GPS_DELAY_MS, about 0.1-0.2 s): the filter keeps a short history of its own
//! horizontal state; a fix is compared with the state of when it was measured, and the
//! correction is applied to the current state. The baro has no meaningful delay.
//!
//! The origin is the first healthy 3-D fix; positions are relative to it (as ArduPilot's EKF
//! origin). The down axis is zeroed by the barometer's ground calibration.

use crate::math::f;

use super::kf3::{self, Cov3, ProcessNoise, POS, VEL};
use crate::math::{Vec3, DEG_TO_RAD};

/// History slots (one per outer step, every `HISTORY_DECIMATION` steps).
const HISTORY: usize = 8;
/// Store one history slot every this many predictions (outer loop 50 Hz: 40 ms per slot,
/// 320 ms of history).
const HISTORY_DECIMATION: u8 = 2;
/// WGS-84 semi-major axis, m, and first eccentricity squared: the local radii of curvature
/// at the origin make the flat-earth conversion exact to millimetres over a few kilometres
/// (a mean radius would be off by up to 0.3 %, 0.6 m at 200 m).
const WGS84_A_M: f32 = 6_378_137.0;
const WGS84_E2: f32 = 6.694_38e-3;

/// The geodetic origin and the metres per 1e-7 degree there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Origin {
    pub lat_e7: i32,
    pub lon_e7: i32,
    /// Altitude above mean sea level of NED z = 0, m.
    pub alt_msl_m: f32,
    m_per_e7_north: f32,
    m_per_e7_east: f32,
}

impl Origin {
    pub fn new(lat_e7: i32, lon_e7: i32, alt_msl_m: f32) -> Self {
        let (s, c) = f::sincosf(lat_e7 as f32 * 1e-7 * DEG_TO_RAD);
        let w = 1.0 - WGS84_E2 * s * s;
        let r_east = WGS84_A_M / f::sqrtf(w);
        let r_north = r_east * (1.0 - WGS84_E2) / w;
        let k = DEG_TO_RAD * 1e-7;
        Origin {
            lat_e7,
            lon_e7,
            alt_msl_m,
            m_per_e7_north: (r_north + alt_msl_m) * k,
            m_per_e7_east: (r_east + alt_msl_m) * c * k,
        }
    }

    /// North and east metres of a point from the origin (exact to centimetres for 1e7-unit
    /// differences up to about 1.6 degrees: f32 holds them without rounding).
    pub fn to_ne(&self, lat_e7: i32, lon_e7: i32) -> (f32, f32) {
        let dlat = lat_e7.wrapping_sub(self.lat_e7) as f32;
        let dlon = lon_e7.wrapping_sub(self.lon_e7) as f32;
        (dlat * self.m_per_e7_north, dlon * self.m_per_e7_east)
    }

    pub fn to_lat_lon(&self, north_m: f32, east_m: f32) -> (i32, i32) {
        let lat = self.lat_e7.wrapping_add(f::roundf(north_m / self.m_per_e7_north) as i32);
        let lon = if self.m_per_e7_east > 0.0 {
            self.lon_e7.wrapping_add(f::roundf(east_m / self.m_per_e7_east) as i32)
        } else {
            self.lon_e7
        };
        (lat, lon)
    }
}

/// One GPS solution for the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpsMeasurement {
    pub lat_e7: i32,
    pub lon_e7: i32,
    pub alt_msl_m: f32,
    pub vel_ned_m_s: Vec3,
    /// Age of the solution when it arrives (GPS_DELAY_MS), s.
    pub delay_s: f32,
}

/// Measurement noise figures (from the INAV_* parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavNoise {
    pub process: ProcessNoise,
    pub gps_pos_m: f32,
    pub gps_vel_m_s: f32,
    pub baro_m: f32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Snapshot {
    north: [f32; 2],
    east: [f32; 2],
    vd: f32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct PositionFilter {
    north: [f32; 3],
    east: [f32; 3],
    down: [f32; 3],
    p_h: Cov3,
    p_v: Cov3,
    /// Prediction time not yet applied to `p_h` / `p_v`, s, and the process noise to apply
    /// it with. The covariances are needed only by the measurement updates (GPS at 5 Hz, the
    /// baro at 20 Hz), not at the 50 Hz prediction rate, so they are advanced once over the
    /// whole interval just before each update. F(a) F(b) = F(a + b) for this model and the
    /// white-acceleration part of Q sums exactly, so this equals stepping the covariance
    /// (up to the bias walk's small cross terms); it saves two thirds of the filter's cost.
    cov_due_h_s: f32,
    cov_due_v_s: f32,
    process: ProcessNoise,
    /// Least acceleration process noise, m/s/s per sqrt(Hz): raised while the IMU vibrates
    /// ([`super::vibration`]), 0 otherwise.
    accel_noise_floor: f32,
    origin: Option<Origin>,
    horizontal_valid: bool,
    vertical_valid: bool,
    /// The last GPS fix's down velocity less the estimate at the fix's time, m/s, waiting for
    /// [`fuse_gps_vertical`](Self::fuse_gps_vertical).
    gps_vd_innovation: Option<f32>,
    history: [Snapshot; HISTORY],
    head: u8,
    decimate: u8,
}

impl Default for PositionFilter {
    fn default() -> Self {
        Self::new()
    }
}

impl PositionFilter {
    pub fn new() -> Self {
        PositionFilter {
            north: [0.0; 3],
            east: [0.0; 3],
            down: [0.0; 3],
            p_h: kf3::initial_cov(10.0, 2.0, 0.3),
            p_v: kf3::initial_cov(1.0, 1.0, 0.3),
            cov_due_h_s: 0.0,
            cov_due_v_s: 0.0,
            process: ProcessNoise { accel: 0.0, bias: 0.0 },
            accel_noise_floor: 0.0,
            origin: None,
            horizontal_valid: false,
            vertical_valid: false,
            gps_vd_innovation: None,
            history: [Snapshot::default(); HISTORY],
            head: 0,
            decimate: 0,
        }
    }

    pub fn origin(&self) -> Option<&Origin> {
        self.origin.as_ref()
    }

    pub fn horizontal_valid(&self) -> bool {
        self.horizontal_valid
    }

    pub fn vertical_valid(&self) -> bool {
        self.vertical_valid
    }

    pub fn position_ned_m(&self) -> Vec3 {
        Vec3::new(self.north[POS], self.east[POS], self.down[POS])
    }

    pub fn velocity_ned_m_s(&self) -> Vec3 {
        Vec3::new(self.north[VEL], self.east[VEL], self.down[VEL])
    }

    pub fn accel_bias_ned(&self) -> Vec3 {
        Vec3::new(self.north[2], self.east[2], self.down[2])
    }

    /// Horizontal position standard deviation, m.
    pub fn horizontal_sigma_m(&self) -> f32 {
        let mut p = self.p_h;
        if self.cov_due_h_s > 0.0 {
            kf3::predict_cov(&mut p, self.cov_due_h_s, &self.process);
        }
        f::sqrtf(p[0][0].max(0.0))
    }

    /// The horizontal covariance brought up to now (before a measurement uses it).
    fn p_h_now(&mut self) -> &mut Cov3 {
        if self.cov_due_h_s > 0.0 {
            kf3::predict_cov(&mut self.p_h, self.cov_due_h_s, &self.process);
            self.cov_due_h_s = 0.0;
        }
        &mut self.p_h
    }

    /// The vertical covariance brought up to now.
    fn p_v_now(&mut self) -> &mut Cov3 {
        if self.cov_due_v_s > 0.0 {
            kf3::predict_cov(&mut self.p_v, self.cov_due_v_s, &self.process);
            self.cov_due_v_s = 0.0;
        }
        &mut self.p_v
    }

    /// The least acceleration process noise from now on (0: the parameter's).
    pub fn set_accel_noise_floor(&mut self, accel: f32) {
        if cfg!(feature = "imu_checks") {
            self.accel_noise_floor = accel;
        }
    }

    /// One prediction with the earth-frame kinematic acceleration (specific force rotated to
    /// NED, plus gravity), m/s^2.
    pub fn predict(&mut self, accel_ned: Vec3, dt_s: f32, noise: &NavNoise) {
        if dt_s <= 0.0 {
            return;
        }
        if self.horizontal_valid {
            kf3::predict_state(&mut self.north, accel_ned.x, dt_s);
            kf3::predict_state(&mut self.east, accel_ned.y, dt_s);
            self.cov_due_h_s += dt_s;
        }
        kf3::predict_state(&mut self.down, accel_ned.z, dt_s);
        self.cov_due_v_s += dt_s;
        self.process = noise.process;
        #[cfg(feature = "imu_checks")]
        {
            self.process.accel = self.process.accel.max(self.accel_noise_floor);
        }

        self.decimate += 1;
        if self.decimate >= HISTORY_DECIMATION {
            self.decimate = 0;
            self.head = (self.head + 1) % HISTORY as u8;
            self.history[self.head as usize] = Snapshot {
                north: [self.north[POS], self.north[VEL]],
                east: [self.east[POS], self.east[VEL]],
                vd: self.down[VEL],
            };
        }
    }

    /// The stored state closest to `delay_s` ago (the current state for no delay).
    fn delayed(&self, delay_s: f32, outer_dt_s: f32) -> Snapshot {
        let slot_s = outer_dt_s * HISTORY_DECIMATION as f32;
        let back = if slot_s > 0.0 { f::roundf(delay_s / slot_s) as usize } else { 0 };
        if back == 0 {
            return Snapshot {
                north: [self.north[POS], self.north[VEL]],
                east: [self.east[POS], self.east[VEL]],
                vd: self.down[VEL],
            };
        }
        let back = back.min(HISTORY - 1);
        self.history[(self.head as usize + HISTORY - back) % HISTORY]
    }

    /// A healthy 3-D fix: sets the origin on the first, else corrects the horizontal filter
    /// and leaves the down velocity for [`fuse_gps_vertical`](Self::fuse_gps_vertical).
    /// `outer_dt_s` is the prediction interval (to locate the delayed state).
    pub fn handle_gps(&mut self, m: &GpsMeasurement, outer_dt_s: f32, noise: &NavNoise) {
        let GpsMeasurement { lat_e7, lon_e7, alt_msl_m, vel_ned_m_s, delay_s } = *m;
        let origin = match self.origin {
            Some(o) => o,
            None => {
                // NED z = 0 is where the baro zero is: origin altitude = fix altitude + down.
                let o = Origin::new(lat_e7, lon_e7, alt_msl_m + self.down[POS]);
                self.origin = Some(o);
                o
            }
        };
        let (n, e) = origin.to_ne(lat_e7, lon_e7);
        if !self.horizontal_valid {
            self.north = [n, vel_ned_m_s.x, 0.0];
            self.east = [e, vel_ned_m_s.y, 0.0];
            self.p_h = kf3::initial_cov(noise.gps_pos_m, noise.gps_vel_m_s, 0.3);
            self.cov_due_h_s = 0.0;
            self.horizontal_valid = true;
            for s in self.history.iter_mut() {
                *s = Snapshot {
                    north: [n, vel_ned_m_s.x],
                    east: [e, vel_ned_m_s.y],
                    vd: vel_ned_m_s.z,
                };
            }
            return;
        }
        let past = self.delayed(delay_s, outer_dt_s);
        let k = kf3::gain_and_update(self.p_h_now(), POS, noise.gps_pos_m * noise.gps_pos_m);
        kf3::apply(&mut self.north, &k, n - past.north[0]);
        kf3::apply(&mut self.east, &k, e - past.east[0]);
        let k = kf3::gain_and_update(self.p_h_now(), VEL, noise.gps_vel_m_s * noise.gps_vel_m_s);
        kf3::apply(&mut self.north, &k, vel_ned_m_s.x - past.north[1]);
        kf3::apply(&mut self.east, &k, vel_ned_m_s.y - past.east[1]);
        self.gps_vd_innovation = self.vertical_valid.then_some(vel_ned_m_s.z - past.vd);
    }

    /// The vertical part of the last fix's fusion: its down velocity, against the state at the
    /// fix's time as the horizontal part. Its own call so that the board can run it in a later
    /// step than [`handle_gps`](Self::handle_gps) (together they are longer than the room
    /// after a transition's fast step); whether one was waiting.
    pub fn fuse_gps_vertical(&mut self, noise: &NavNoise) -> bool {
        let Some(innovation) = self.gps_vd_innovation.take() else { return false };
        let r = 4.0 * noise.gps_vel_m_s * noise.gps_vel_m_s;
        let k = kf3::gain_and_update(self.p_v_now(), VEL, r);
        kf3::apply(&mut self.down, &k, innovation);
        true
    }

    /// Whether a fix's down velocity waits for [`fuse_gps_vertical`](Self::fuse_gps_vertical).
    pub fn gps_vertical_pending(&self) -> bool {
        self.gps_vd_innovation.is_some()
    }

    /// Barometric altitude above the baro's ground zero, m (up positive).
    pub fn handle_baro(&mut self, alt_m: f32, noise: &NavNoise) {
        if !self.vertical_valid {
            self.down = [-alt_m, 0.0, 0.0];
            self.vertical_valid = true;
            return;
        }
        self.fuse_down(-alt_m, noise.baro_m);
    }

    /// A barometric altitude's innovation (measured less predicted, up positive) and its
    /// standard deviation, m; zero before the vertical is initialised.
    pub fn baro_innovation(&mut self, alt_m: f32, noise: &NavNoise) -> (f32, f32) {
        if !self.vertical_valid {
            return (0.0, 0.0);
        }
        let p = self.p_v_now()[POS][POS];
        (alt_m + self.down[POS], f::sqrtf(p + noise.baro_m * noise.baro_m))
    }

    /// A down position measured another way (the GPS altitude while the baro is out), m.
    pub fn fuse_down(&mut self, down_m: f32, sigma_m: f32) {
        let k = kf3::gain_and_update(self.p_v_now(), POS, sigma_m * sigma_m);
        let innovation = down_m - self.down[POS];
        kf3::apply(&mut self.down, &k, innovation);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOISE: NavNoise = NavNoise {
        process: ProcessNoise { accel: 0.35, bias: 0.005 },
        gps_pos_m: 1.5,
        gps_vel_m_s: 0.2,
        baro_m: 0.3,
    };

    #[test]
    fn origin_round_trip() {
        let o = Origin::new(473_977_420, 85_455_940, 488.0);
        let (n, e) = o.to_ne(473_986_420, 85_445_940);
        // WGS-84 at 47.4 deg: about 111.18 km per degree north, 75.42 km per degree east.
        assert!((n - 100.08).abs() < 0.1 && (e + 75.42).abs() < 0.1, "{n} {e}");
        assert_eq!(o.to_lat_lon(n, e), (473_986_420, 85_445_940));
    }

    #[test]
    fn delayed_fixes_of_a_moving_vehicle_give_no_lag() {
        // Vehicle moving north at 5 m/s; fixes 0.2 s old arrive at 5 Hz.
        let o = Origin::new(470_000_000, 80_000_000, 400.0);
        let mut f = PositionFilter::new();
        f.handle_baro(0.0, &NOISE);
        let dt = 0.02;
        let delay = 0.2;
        for step in 0..1000 {
            let t = step as f32 * dt;
            f.predict(Vec3::ZERO, dt, &NOISE);
            if step % 10 == 0 {
                let north = 5.0 * (t - delay);
                let lat = o.lat_e7 + (north / o.m_per_e7_north) as i32;
                let m = GpsMeasurement {
                    lat_e7: lat,
                    lon_e7: o.lon_e7,
                    alt_msl_m: 400.0,
                    vel_ned_m_s: Vec3::new(5.0, 0.0, 0.0),
                    delay_s: delay,
                };
                f.handle_gps(&m, dt, &NOISE);
            }
        }
        // The filter's origin is the first fix, taken at true north -5 * delay.
        let expected = 5.0 * 999.0 * dt + 5.0 * delay;
        let err = f.position_ned_m().x - expected;
        assert!(err.abs() < 0.1, "lag error {err}");
    }

    #[test]
    fn a_fixs_down_velocity_waits_for_its_own_fusion() {
        let o = Origin::new(470_000_000, 80_000_000, 400.0);
        let mut f = PositionFilter::new();
        f.handle_baro(0.0, &NOISE);
        let climbing = GpsMeasurement {
            lat_e7: o.lat_e7,
            lon_e7: o.lon_e7,
            alt_msl_m: 400.0,
            vel_ned_m_s: Vec3::new(0.0, 0.0, -1.0),
            delay_s: 0.0,
        };
        // The first fix sets the origin and the horizontal state; the second is fused.
        f.handle_gps(&climbing, 0.02, &NOISE);
        f.handle_gps(&climbing, 0.02, &NOISE);
        assert!(f.gps_vertical_pending());
        assert_eq!(f.velocity_ned_m_s().z, 0.0, "the down velocity before its fusion");
        // A step later (the board's next pass with room): fused against the fix's state.
        f.predict(Vec3::ZERO, 0.02, &NOISE);
        assert!(f.fuse_gps_vertical(&NOISE));
        let vd = f.velocity_ned_m_s().z;
        assert!(vd < -0.1 && vd > -1.0, "down velocity {vd} after a -1 m/s fix");
        assert!(!f.gps_vertical_pending() && !f.fuse_gps_vertical(&NOISE), "fused once");
    }
}
