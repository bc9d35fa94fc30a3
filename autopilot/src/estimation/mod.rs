//! State estimation from the sensors only (never ground truth): attitude and rates, position
//! and velocity, altitude, airspeed, and the health of each sensor and estimate.
//!
//! Call order: `handle_*` as samples arrive (cheap: IMU samples are only summed); `fast` once
//! per fast-loop step (attitude); `outer` once per outer step (position prediction, Euler
//! angles, geodetic position for the GCS).

pub mod accel_cal;
#[cfg(feature = "accel_cal6")]
pub mod accel_six;
pub mod airspeed;
pub mod airspeed_check;
pub mod attitude;
pub mod baro;
pub mod baro_check;
pub mod dead_reckoning;
pub mod gyro_check;
pub mod kf3;
pub mod mag_check;
pub mod position;
pub mod vibration;
pub mod wind;

use crate::math::lowpass2::LowPass2;
use crate::math::{Quat, Vec3, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};
use crate::types::sensors::{AirspeedSample, BaroSample, GpsFix, GpsFixType, ImuSample, MagSample};
use crate::types::time::Micros;
use airspeed::AirspeedEstimator;
use airspeed_check::AirspeedCheck;
use attitude::{AttitudeFilter, AttitudeGains, ImuStep};
use baro::BaroAltitude;
use baro_check::BaroCheck;
use dead_reckoning::DeadReckoning;
use gyro_check::GyroCheck;
use kf3::ProcessNoise;
use mag_check::MagCheck;
use position::{GpsMeasurement, NavNoise, Origin, PositionFilter};
use vibration::Vibration;
use wind::WindEstimator;

/// Sensor timeouts, us.
const IMU_TIMEOUT_US: u64 = 50_000;
const MAG_TIMEOUT_US: u64 = 500_000;
const BARO_TIMEOUT_US: u64 = 500_000;
const GPS_TIMEOUT_US: u64 = 1_000_000;
const AIRSPEED_TIMEOUT_US: u64 = 1_000_000;
/// Low-pass weight of one GPS acceleration sample (at 5 Hz: about 0.6 s). In forward flight
/// it filters only what the turn model below leaves out (along-track and vertical
/// acceleration, the model's own error), not the turn.
const GPS_ACCEL_LPF: f32 = 0.3;
/// Low-pass weight of one airspeed acceleration sample (outer rate, 50 Hz: about 0.6 s).
const AIR_ACCEL_LPF: f32 = 0.033;
/// Below this airspeed the pitot says nothing about the motion (hover, flying backwards), m/s
/// (assumed: a few times its noise; cruise is above 13 m/s).
const AIR_AID_MIN_M_S: f32 = 6.0;
/// Air speed over the ground's frame below which the course gives no heading, m/s (assumed:
/// forward flight, under the 13 m/s stall; the hover's drift points anywhere).
const COURSE_MIN_M_S: f32 = 10.0;
/// Hover rotor drag: the horizontal specific force along body x and y per m/s of air speed
/// in the rotor plane, 1/s (the rotors' H-force, k_h T mu, over the mass; ArduPilot's
/// EK3_DRAG_MCOEF). Measured on the plant (plant/src/rotor.rs, k_h 0.3; the GPS hover of
/// `vtol-gps-loss-hover` at 0.1-0.4 m/s along x and 5 m/s along y): 0.033 along x; along y,
/// the rear rotor's side force taken out, 0.104 at 5 m/s, the side area's quadratic drag on
/// top. Without GPS the accelerometer's reading of it is the one velocity measurement the
/// hover has, and it does not depend on the tilt estimate.
const DRAG_MCOEF_1_S: f32 = 0.033;
/// The side area's quadratic drag along body y, specific force per (m/s)^2, 1/m: measured as
/// above, (0.104 - 0.033) / 5 m/s (ArduPilot's EK3_DRAG_BCOEF_Y is the same drag as a
/// ballistic coefficient).
const DRAG_QUAD_Y_1_M: f32 = 0.014;
/// Forward specific force per m/s of body-down air speed (a climb or descent through the
/// wing, set at an incidence), 1/s: measured on the plant as above, truth accelerometer
/// less the drag along x: -0.0045 m/s^2 climbing at 2 m/s, -0.0003 hovering, +0.0024
/// descending at 1.5 m/s. Left out, a reading learnt in the take-off's climb is 0.2 m/s off
/// in QLAND's descent.
const DRAG_XZ_1_S: f32 = 0.002;
/// Fastest hover in which the zero-speed reading is learnt, m/s (assumed: there the quadratic
/// side drag is under half the linear one, so a model error of a fifth shifts the learnt
/// reading by under 0.02 m/s^2).
const DRAG_LEARN_MAX_M_S: f32 = 1.5;
/// Time constant of the learnt zero-air-speed reading of the accelerometer along body x and y
/// (its bias, the rear rotor's yaw tilt), s (assumed: the accelerometer noise, 0.02 m/s^2 per
/// outer step, averages to under 1 mm/s^2 = 0.03 m/s of drag velocity).
const DRAG_OFFSET_TAU_S: f32 = 5.0;
/// Lowest height above home at which the reading is learnt, m (assumed: clear of the gear's
/// contact and the ground effect of the spool-up and lift-off, which read up to 0.2 m/s^2).
const DRAG_LEARN_MIN_ALT_M: f32 = 3.0;
/// Hover with GPS before the learnt reading is trusted, s (two time constants).
const DRAG_LEARN_MIN_S: f32 = 10.0;
/// MPU-6000 full scale: 2000 deg/s and 16 g.
const GYRO_FULL_SCALE_RAD_S: f32 = 34.9;
const ACCEL_FULL_SCALE_M_S2: f32 = 16.0 * GRAVITY_M_S2;
/// Low-pass weight of one GPS fix for the GPS altitude's offset from the estimate while the
/// baro is healthy (at 5 Hz: about 10 s, longer than the GPS noise, shorter than its drift).
const GPS_HGT_OFFSET_LPF: f32 = 0.02;
/// The GPS altitude's noise as a multiple of INAV_GPS_P_NSE (assumed: a receiver's vertical
/// error is about twice its horizontal one).
const GPS_HGT_NSE_FACTOR: f32 = 2.0;
/// The baro's noise on the wing as a multiple of INAV_BARO_NSE (assumed). In wing-borne flight
/// the static port sits in the airflow, and its error moves with the airspeed and the angle of
/// attack (what ArduPilot's BARO1_WCF_* compensate); the climb-rate estimate then fed the
/// sensor's noise into the cruise pitch through NAV_VZ_P (vtol-auto-leg's
/// `leg_pitch_rate_rms_deg_s` 0.9-1.1 deg/s, 1.8-2.3 at the board's outer rate). Taken 3x
/// noisier there (1 m at the default, half ArduPilot's EKF3 figure of 2 m, EK3_ALT_M_NSE):
/// 0.46-0.50 and 0.9-1.1 deg/s. In the hover the figure stays the sensor's: 1 m there costs
/// QACRO's attitude hold (vtol-qacro failed on seed 4 of 20) and some height hold. The baro
/// check's gate (`baro_check::GATE_SIGMA` times the innovation's sigma, at least
/// `GATE_MIN_M`) widens with it on the wing, as the larger static-port error asks.
const BARO_NSE_WING_FACTOR: f32 = 3.0;

/// Health bits of [`NavEstimate::health`] (also mapped to SYS_STATUS sensor bits by the GCS).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Health(pub HealthBits);

/// The health bit set: 32 bits with the IMU fault checks (their two flags are bits 16 and
/// 17), 16 without (the board: the wider type costs it about 1.9 KB of flash in every test
/// of the bits).
#[cfg(feature = "imu_checks")]
pub type HealthBits = u32;
#[cfg(not(feature = "imu_checks"))]
pub type HealthBits = u16;

impl Health {
    pub const GYRO: HealthBits = 1 << 0;
    pub const ACCEL: HealthBits = 1 << 1;
    pub const MAG: HealthBits = 1 << 2;
    pub const BARO: HealthBits = 1 << 3;
    pub const GPS: HealthBits = 1 << 4;
    pub const AIRSPEED: HealthBits = 1 << 5;
    /// Attitude aligned and agreeing with gravity.
    pub const ATTITUDE: HealthBits = 1 << 6;
    /// Horizontal position valid (origin set, GPS recent).
    pub const HORIZ_POS: HealthBits = 1 << 7;
    /// Altitude valid (baro calibrated and recent).
    pub const VERT_POS: HealthBits = 1 << 8;
    /// Sensor present at all (ever received).
    pub const MAG_PRESENT: HealthBits = 1 << 9;
    pub const GPS_PRESENT: HealthBits = 1 << 10;
    pub const AIRSPEED_PRESENT: HealthBits = 1 << 11;
    pub const BARO_PRESENT: HealthBits = 1 << 12;
    pub const IMU_PRESENT: HealthBits = 1 << 13;
    /// Horizontal velocity valid: with the GPS, or dead-reckoned for a few seconds after it
    /// went (seeded from the airspeed, [`dead_reckoning`]), or for as long as the hover's
    /// rotor-drag velocity corrects it.
    pub const HORIZ_VEL: HealthBits = 1 << 14;
    /// The published airspeed is synthetic (GPS ground velocity minus the learnt wind): the
    /// pitot failed its consistency check ([`airspeed_check`]) or is silent.
    pub const AIRSPEED_SYNTHETIC: HealthBits = 1 << 15;
    /// The accelerometer vibrates above the problem level ([`vibration`]): the position filter
    /// leans on the baro and the GPS (SYS_STATUS reports the accelerometer unhealthy).
    #[cfg(feature = "imu_checks")]
    pub const VIBRATION: HealthBits = 1 << 16;
    /// A gyro bias jump is being re-learnt ([`gyro_check`]; SYS_STATUS reports the gyro
    /// unhealthy meanwhile).
    #[cfg(feature = "imu_checks")]
    pub const GYRO_RELEARN: HealthBits = 1 << 17;

    #[inline]
    pub fn has(self, bits: HealthBits) -> bool {
        self.0 & bits == bits
    }
}

/// The navigation solution as the rest of the core and the GCS see it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NavEstimate {
    /// Body to NED.
    pub attitude: Quat,
    /// (roll, pitch, yaw), rad; refreshed at the outer-loop rate.
    pub euler_rad: Vec3,
    /// Bias-corrected body rates, rad/s.
    pub rate_rad_s: Vec3,
    /// NED from the origin, m (horizontal meaningful only with `Health::HORIZ_POS`).
    pub pos_ned_m: Vec3,
    pub vel_ned_m_s: Vec3,
    pub lat_e7: i32,
    pub lon_e7: i32,
    pub alt_msl_m: f32,
    /// Height above home (or above the origin before home is set), m.
    pub alt_rel_m: f32,
    /// Equivalent airspeed (EAS, [`airspeed`]), m/s: what lift, stall and every airspeed
    /// limit and target go by (ArduPilot's airspeed).
    pub airspeed_m_s: f32,
    /// True airspeed, m/s: EAS times the EAS-to-TAS factor from the baro's air density.
    pub tas_m_s: f32,
    /// Horizontal wind (the air's velocity, north and east), m/s; zero until learnt in
    /// forward flight ([`wind`]).
    pub wind_ne_m_s: [f32; 2],
    pub health: Health,
}

/// The last GPS receiver status, for pre-arm messages and GPS_RAW_INT.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpsStatus {
    pub fix: GpsFixType,
    pub satellites: u8,
    pub h_acc_m: f32,
    pub last: Option<Micros>,
    pub raw: GpsFix,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Estimator {
    att: AttitudeFilter,
    pos: PositionFilter,
    baro: BaroAltitude,
    airspeed: AirspeedEstimator,
    airspeed_check: AirspeedCheck,
    wind: WindEstimator,
    mag_check: MagCheck,
    baro_check: BaroCheck,
    vibration: Vibration,
    gyro_check: GyroCheck,
    /// The rate loops' gyro low-pass (INS_GYRO_FILTER), at the fast step's rate.
    gyro_lpf: LowPass2,
    /// Estimated down position less the GPS one, m: the GPS altitude is fused with it while
    /// the baro is out, so the switch does not step the height.
    gps_height_offset_m: f32,
    /// What the flight state machine says the vehicle flies on (`set_flight_phase`).
    wing_borne: bool,
    forward_flight: bool,
    /// Airborne on the rotors alone (the rotor-drag model holds).
    hovering: bool,
    /// Accelerometer along body x and y at zero air speed in the hover, m/s^2.
    drag_offset: [f32; 2],
    /// The heading `drag_offset` was learnt at (cos, sin, low-passed alike): in a steady wind
    /// the reading holds the wind as the body saw it there.
    drag_heading_cs: [f32; 2],
    /// Seconds of GPS hover that taught `drag_offset` (up to `DRAG_LEARN_MIN_S`).
    drag_learnt_s: f32,
    /// The dead reckoning follows the rotor-drag velocity (no airspeed seeding then).
    drag_aided: bool,
    /// The hover has flown slower than `AIR_AID_MIN_M_S` through the air since it began:
    /// after a back transition the drag model (linear, fitted below 5 m/s) waits for that,
    /// the airspeed along the heading seeding the dead reckoning until then.
    drag_slow: bool,
    /// The rotors' commanded sideways force (the rear tilt's) per unit of collective thrust
    /// along body y, and the sideways specific force it gives summed over the outer step
    /// (m/s^2): not drag.
    rotor_side: f32,
    rotor_side_sum: f32,
    /// Its horizontal acceleration over the last outer step (NED), m/s^2: the attitude's
    /// kinematic reference while drag-aided.
    drag_accel_ne: [f32; 2],
    /// EAS-to-TAS factor sqrt(rho0 / rho) at the last baro sample (1 until the baro is calibrated).
    eas2tas: f32,
    gyro_sum: Vec3,
    accel_sum: Vec3,
    imu_count: u16,
    /// The raw specific force's mean at rest, for the accelerometer's level calibration,
    /// kept only while disarmed (it costs the armed outer step nothing).
    rest_accel: accel_cal::RestAccel,
    /// The six-position calibration, driven while disarmed.
    #[cfg(feature = "accel_cal6")]
    six: accel_six::SixPosition,
    disarmed: bool,
    /// The board-level trim (AHRS_TRIM_X/Y) as the rotation from the airframe to the board,
    /// inverted: the published attitude is the board's times it. Read from the parameters
    /// while disarmed only, so a trim (or a scale factor, below) set in flight takes effect at
    /// the next disarm instead of stepping the attitude under the loops (and the armed step
    /// pays no trigonometry).
    trim_inv: Quat,
    /// INS_ACCSCAL_* are not all 1, read with the trim (while disarmed).
    accel_scaled: bool,
    nav_accel_sum: Vec3,
    nav_count: u16,
    last_accel: Vec3,
    last_gyro: Vec3,
    /// Two successive IMU samples have differed (the stuck check is armed).
    imu_varied: bool,
    last_mag: Option<Vec3>,
    imu_at: Option<Micros>,
    mag_at: Option<Micros>,
    baro_at: Option<Micros>,
    airspeed_at: Option<Micros>,
    gps: GpsStatus,
    /// Down position of home (for `alt_rel_m`), m.
    home_down_m: f32,
    /// Previous GPS velocity and its time (for the kinematic acceleration).
    gps_prev_vel: Option<(Micros, Vec3)>,
    /// Low-passed kinematic acceleration from GPS velocity, NED m/s^2; in forward flight less
    /// the turn model's part (`turn_*`), which the reference then adds back undelayed.
    gps_accel_ned: Vec3,
    /// The turn's centripetal acceleration now (forward flight: airspeed times the earth
    /// frame yaw rate, across the heading), NE m/s^2; zero otherwise.
    turn_accel_ne: [f32; 2],
    /// Its sum over the outer steps since the last GPS fix, and their count.
    turn_sum_ne: [f32; 2],
    turn_count: u16,
    /// Its mean over the interval between the two fixes before (the GPS's delayed difference
    /// spans parts of both intervals).
    turn_prev_ne: [f32; 2],
    /// Airspeed at the previous outer step while the GPS is out (airspeed aiding).
    air_prev_m_s: Option<f32>,
    /// The tilt reference is the airspeed-derived one (no gyro-bias learning from it).
    air_aided: bool,
    /// Horizontal velocity while the GPS is out (published in `vel_ned_m_s` then).
    dr: DeadReckoning,
    est: NavEstimate,
}

impl Default for Estimator {
    fn default() -> Self {
        Self::new()
    }
}

/// AHRS_TRIM_X/Y: the rotation from the airframe to the board, inverted. The pitch rotation
/// times the roll one written out: `from_euler` with no yaw would multiply by its zeros.
#[inline(never)]
fn trim_inv(p: &Params) -> Quat {
    let (x, y) = (p.get(P::AHRS_TRIM_X), p.get(P::AHRS_TRIM_Y));
    // No trim is the identity to the bit, which the fast step tests for: avr-libc's cos(0)
    // need not be exactly 1, and a product that is not needed costs the armed step 16
    // soft-float multiplications.
    if x == 0.0 && y == 0.0 {
        return Quat::IDENTITY;
    }
    let (sr, cr) = crate::math::f::sincosf(0.5 * x);
    let (sp, cp) = crate::math::f::sincosf(0.5 * y);
    Quat::new(cp * cr, -cp * sr, -sp * cr, sp * sr)
}

/// INS_ACCSCAL_*: the accelerometer's scale factors (corrected = (raw - offset) * scale).
fn scales(p: &Params) -> Vec3 {
    Vec3::new(p.get(P::INS_ACCSCAL_X), p.get(P::INS_ACCSCAL_Y), p.get(P::INS_ACCSCAL_Z))
}

/// `a` times the scale factors `s`, per axis. Out of line so that the compiler cannot
/// multiply ahead of the check that skips it (on the AVR an `fmul` is a call it would
/// otherwise speculate: the three multiplications cost the unscaled step anyway).
#[inline(never)]
fn scaled(a: Vec3, s: Vec3) -> Vec3 {
    a.hadamard(s)
}

/// INS_ACCOFFS_*: what the accelerometer reads beyond the specific force, m/s^2.
fn accel_offsets(p: &Params) -> Vec3 {
    Vec3::new(p.get(P::INS_ACCOFFS_X), p.get(P::INS_ACCOFFS_Y), p.get(P::INS_ACCOFFS_Z))
}

fn noise(p: &Params) -> NavNoise {
    NavNoise {
        process: ProcessNoise { accel: p.get(P::INAV_ACC_NSE), bias: p.get(P::INAV_ABIAS_NSE) },
        gps_pos_m: p.get(P::INAV_GPS_P_NSE),
        gps_vel_m_s: p.get(P::INAV_GPS_V_NSE),
        baro_m: p.get(P::INAV_BARO_NSE),
    }
}

impl Estimator {
    pub fn new() -> Self {
        Estimator {
            att: AttitudeFilter::new(),
            pos: PositionFilter::new(),
            baro: BaroAltitude::new(),
            airspeed: AirspeedEstimator::new(),
            airspeed_check: AirspeedCheck::new(),
            wind: WindEstimator::new(),
            mag_check: MagCheck::new(),
            baro_check: BaroCheck::new(),
            vibration: Vibration::new(),
            gyro_check: GyroCheck::new(),
            gyro_lpf: LowPass2::new(),
            gps_height_offset_m: 0.0,
            wing_borne: false,
            forward_flight: false,
            hovering: false,
            drag_offset: [0.0; 2],
            drag_heading_cs: [1.0, 0.0],
            drag_learnt_s: 0.0,
            drag_aided: false,
            drag_slow: false,
            drag_accel_ne: [0.0; 2],
            rotor_side: 0.0,
            rotor_side_sum: 0.0,
            eas2tas: 1.0,
            gyro_sum: Vec3::ZERO,
            accel_sum: Vec3::ZERO,
            imu_count: 0,
            rest_accel: accel_cal::RestAccel::new(),
            #[cfg(feature = "accel_cal6")]
            six: accel_six::SixPosition::new(),
            disarmed: true,
            trim_inv: Quat::IDENTITY,
            accel_scaled: false,
            nav_accel_sum: Vec3::ZERO,
            nav_count: 0,
            last_accel: Vec3::ZERO,
            last_gyro: Vec3::ZERO,
            imu_varied: false,
            last_mag: None,
            imu_at: None,
            mag_at: None,
            baro_at: None,
            airspeed_at: None,
            gps: GpsStatus::default(),
            home_down_m: 0.0,
            gps_prev_vel: None,
            air_prev_m_s: None,
            air_aided: false,
            dr: DeadReckoning::new(),
            gps_accel_ned: Vec3::ZERO,
            turn_accel_ne: [0.0; 2],
            turn_sum_ne: [0.0; 2],
            turn_count: 0,
            turn_prev_ne: [0.0; 2],
            est: NavEstimate::default(),
        }
    }

    pub fn estimate(&self) -> &NavEstimate {
        &self.est
    }

    pub fn attitude_filter(&self) -> &AttitudeFilter {
        &self.att
    }

    pub fn position_filter(&self) -> &PositionFilter {
        &self.pos
    }

    pub fn vibration(&self) -> &Vibration {
        &self.vibration
    }

    pub fn gyro_check(&self) -> &GyroCheck {
        &self.gyro_check
    }

    pub fn origin(&self) -> Option<&Origin> {
        self.pos.origin()
    }

    pub fn gps_status(&self) -> &GpsStatus {
        &self.gps
    }

    /// Set the down position of home (alt_rel_m becomes height above it).
    pub fn set_home_down(&mut self, down_m: f32) {
        self.home_down_m = down_m;
    }

    pub fn handle_imu(&mut self, now: Micros, s: &ImuSample) {
        let g = Vec3::from_array(s.gyro_rad_s);
        let a = Vec3::from_array(s.accel_m_s2);
        // A real MPU-6000's noise (0.05 deg/s RMS, several LSB) never repeats all six axes
        // exactly: a repeat is a stuck sensor or bus, handled as a silent IMU (the health
        // bits fall after IMU_TIMEOUT_US, the IMU failsafe after its IMU_LOST_US). Only once
        // the samples have been seen to vary: noise-free inputs (bench tests, a HIL simulator
        // without sensor noise) repeat from the start.
        let repeat = g == self.last_gyro && a == self.last_accel;
        if !(g.is_finite() && a.is_finite()) || (repeat && self.imu_varied) {
            return;
        }
        self.imu_varied |= !repeat && self.imu_at.is_some();
        self.last_gyro = g;
        self.gyro_sum += g;
        self.accel_sum += a;
        self.vibration.add_sample(a);
        self.imu_count = self.imu_count.saturating_add(1);
        self.last_accel = a;
        self.imu_at = Some(now);
    }

    /// The IMU is back after the IMU failsafe (a gap the attitude did not integrate): the
    /// attitude filter converges again (`AttitudeFilter::restart_convergence`).
    pub fn imu_returned(&mut self) {
        self.att.restart_convergence();
    }

    /// The accelerometer offsets that make the last seconds at rest read level (the level
    /// calibration, `accel_cal`).
    pub fn level_accel_offsets(&self, p: &Params) -> Result<Vec3, accel_cal::AccelCalError> {
        self.rest_accel.level_offsets(p.get(P::INS_ACCSCAL_Z))
    }

    /// The six-position calibration (`accel_six`): start it (again).
    #[cfg(feature = "accel_cal6")]
    pub fn start_six_position(&mut self) {
        self.six.start();
    }

    /// The six-position calibration's state, for the ground's answers and the ground side's
    /// polls.
    #[cfg(feature = "accel_cal6")]
    pub fn six_position(&mut self) -> &mut accel_six::SixPosition {
        &mut self.six
    }

    /// The gyro calibration (PREFLIGHT_CALIBRATION param1 1): the gyro's mean over the last
    /// seconds at rest becomes the attitude filter's bias estimate, which goes on learning
    /// from there. Nothing is changed on a refusal.
    pub fn calibrate_gyro(&mut self) -> Result<Vec3, accel_cal::AccelCalError> {
        let b = self.rest_accel.gyro_bias()?;
        self.att.adjust_gyro_bias(b - self.att.gyro_bias());
        Ok(b)
    }

    /// The board-level trim (AHRS_TRIM_X, AHRS_TRIM_Y, rad) that makes the last seconds at
    /// rest read level, from the accelerometer corrected by its calibration in force.
    pub fn level_trim(&self, p: &Params) -> Result<(f32, f32), accel_cal::AccelCalError> {
        if !self.rest_accel.settled() {
            return Err(accel_cal::AccelCalError::NotStill);
        }
        accel_cal::level_trim((self.rest_accel.accel_mean() - accel_offsets(p)).hadamard(scales(p)))
    }

    /// The baro's ground calibration (PREFLIGHT_CALIBRATION param3 1): the ground pressure is
    /// measured again from the next samples, so the height reads 0 here (ArduPilot's
    /// `update_calibration`; the baro's drift since start-up goes). The position filter
    /// follows the new zero through its baro fusion.
    pub fn calibrate_baro(&mut self) {
        self.baro.recalibrate();
    }

    /// Time since the last IMU sample, us; `None` before the first.
    pub fn imu_age_us(&self, now: Micros) -> Option<u64> {
        self.imu_at.map(|t| now.since(t))
    }

    pub fn handle_mag(&mut self, now: Micros, s: &MagSample, p: &Params) {
        // COMPASS_OFS_* in mGauss, the samples in gauss. Added, as ArduPilot adds them, so
        // offsets a ground station's compass calibration wrote for ArduPilot mean the same here.
        let ofs =
            Vec3::new(p.get(P::COMPASS_OFS_X), p.get(P::COMPASS_OFS_Y), p.get(P::COMPASS_OFS_Z));
        let m = Vec3::from_array(s.field_gauss) + ofs * 1e-3;
        if !m.is_finite() || m.norm_sq() < 1e-6 {
            return;
        }
        // An interfered sample neither steers the heading nor keeps the compass healthy.
        if !self.mag_check.update(m.norm()) {
            return;
        }
        self.last_mag = Some(m);
        self.mag_at = Some(now);
        self.att.handle_mag(now, m, p.get(P::COMPASS_DEC));
    }

    pub fn handle_baro(&mut self, now: Micros, s: &BaroSample, p: &Params) {
        if let Some(alt) = self.baro.update(s.pressure_pa, s.temperature_c) {
            self.eas2tas = airspeed::eas_to_tas(s.pressure_pa, self.baro.air_temperature_k(alt));
            let mut n = noise(p);
            if self.wing_borne {
                n.baro_m *= BARO_NSE_WING_FACTOR;
            }
            let (innovation, sigma) = self.pos.baro_innovation(alt, &n);
            let mut gate = (baro_check::GATE_SIGMA * sigma).max(baro_check::GATE_MIN_M);
            if self.baro_check.failed() {
                // Held on the GPS altitude the estimate is only as good as it: a baro reading
                // right again differs from it by the GPS's drift since the failure.
                gate += 3.0 * p.get(P::INAV_GPS_P_NSE) * GPS_HGT_NSE_FACTOR;
            }
            let gps = self.est.health.has(Health::GPS);
            let vd = if gps { self.gps.raw.vel_ned_m_s[2] } else { 0.0 };
            let dt = self.baro_at.map_or(0.0, |t| now.secs_since(t).min(1.0));
            // Without GPS the baro, failed or not, is the only height there is.
            let outside = innovation.abs() > gate;
            if self.baro_check.update(s.pressure_pa, outside, vd * dt) || !gps {
                self.pos.handle_baro(alt, &n);
            }
            self.baro_at = Some(now);
        }
    }

    pub fn handle_airspeed(&mut self, now: Micros, s: &AirspeedSample, p: &Params) {
        self.airspeed.update(s.diff_pressure_pa, p.get(P::ARSPD_RATIO));
        if self.airspeed.calibrated() {
            self.airspeed_at = Some(now);
        }
    }

    /// `outer_dt_s` is the outer-loop period (the position filter's history step).
    pub fn handle_gps(&mut self, now: Micros, fix: &GpsFix, p: &Params, outer_dt_s: f32) {
        self.gps = GpsStatus {
            fix: fix.fix,
            satellites: fix.satellites,
            h_acc_m: fix.h_acc_m,
            last: Some(now),
            raw: *fix,
        };
        let vel = Vec3::from_array(fix.vel_ned_m_s);
        if !self.gps_quality_ok(p) || !vel.is_finite() {
            self.gps_prev_vel = None;
            self.gps_accel_ned = Vec3::ZERO;
            self.att.set_kinematic_accel(Vec3::ZERO);
            return;
        }
        // Kinematic acceleration for the attitude filter's gravity reference: GPS velocity
        // differences (noisy: 0.1 m/s over 0.2 s), low-passed with about 0.6 s at 5 Hz. The
        // difference of two delayed fixes is the mean acceleration over the interval one
        // latency (GPS_DELAY_MS) back, so the turn model is taken out over that same interval:
        // the remainder is what the model misses, and the lag of the GPS and of the low-pass
        // falls on it alone, not on the turn.
        let turn_mean = self.turn_interval_mean();
        if let Some((t, v)) = self.gps_prev_vel {
            let dt = now.secs_since(t);
            if dt > 0.05 && dt < 1.0 {
                let inv_dt = 1.0 / dt;
                // The delayed interval [t - L, now - L] overlaps the one before by L: the two
                // interval means weighted so (linear in time, exactly the delayed mean).
                let w = (p.get(P::GPS_DELAY_MS) * 1e-3 * inv_dt).min(1.0);
                let [cn, ce] = turn_mean;
                let [pn, pe] = self.turn_prev_ne;
                let model = Vec3::new(pn + (cn - pn) * (1.0 - w), pe + (ce - pe) * (1.0 - w), 0.0);
                let a = (vel - v) * inv_dt - model;
                self.gps_accel_ned += (a - self.gps_accel_ned) * GPS_ACCEL_LPF;
                self.set_turn_reference();
            }
        }
        self.turn_prev_ne = turn_mean;
        self.gps_prev_vel = Some((now, vel));
        if !self.pos.vertical_valid() {
            return;
        }
        let m = GpsMeasurement {
            lat_e7: fix.lat_e7,
            lon_e7: fix.lon_e7,
            alt_msl_m: fix.alt_msl_mm as f32 * 1e-3,
            vel_ned_m_s: vel,
            delay_s: p.get(P::GPS_DELAY_MS) * 1e-3,
        };
        self.pos.handle_gps(&m, outer_dt_s, &noise(p));
        if let Some(alt0) = self.pos.origin().map(|o| o.alt_msl_m) {
            let gps_down = alt0 - m.alt_msl_m;
            let off = &mut self.gps_height_offset_m;
            if self.est.health.has(Health::BARO) {
                *off += (self.pos.position_ned_m().z - gps_down - *off) * GPS_HGT_OFFSET_LPF;
            } else {
                // ArduPilot's EKF3 too takes the GPS height when the baro fails.
                let sigma = p.get(P::INAV_GPS_P_NSE) * GPS_HGT_NSE_FACTOR;
                self.pos.fuse_down(gps_down + *off, sigma);
            }
        }
    }

    /// The vertical part of the last GPS fix's fusion (`PositionFilter::fuse_gps_vertical`);
    /// whether one was waiting.
    pub fn fuse_gps_vertical(&mut self, p: &Params) -> bool {
        self.pos.fuse_gps_vertical(&noise(p))
    }

    /// Whether a GPS fix's down velocity waits for [`fuse_gps_vertical`](Self::fuse_gps_vertical).
    pub fn gps_vertical_pending(&self) -> bool {
        self.pos.gps_vertical_pending()
    }

    fn gps_quality_ok(&self, p: &Params) -> bool {
        self.gps.fix == GpsFixType::Fix3d
            && self.gps.satellites as f32 >= p.get(P::GPS_MIN_SATS)
            && self.gps.h_acc_m <= p.get(P::GPS_MAX_HACC)
    }

    /// The GPS was in use (the origin is set from its first good fix) and is not usable now:
    /// no velocity reference for the attitude. Before the first fix (on the ground, still)
    /// the accelerometer is gravity and the bias is learnt as usual.
    fn gps_lost(&self) -> bool {
        self.pos.origin().is_some() && !self.est.health.has(Health::GPS)
    }

    /// Fast-loop step: attitude from the IMU samples summed since the last step.
    pub fn fast(&mut self, now: Micros, dt_s: f32, p: &Params) {
        if self.imu_count == 0 {
            return;
        }
        // No division for the usual counts (about 500 cycles on the AVR), and for 2 and 4
        // (the 200 Hz IMU, 100 Hz steps) no multiplication either: the same values.
        let gyro = self.gyro_sum.mean_of(self.imu_count);
        // The offsets on the step mean, not on each sample: three subtractions a step.
        let accel = self.accel_sum.mean_of(self.imu_count) - accel_offsets(p);
        // The scale factors (INS_ACCSCAL_*) only when set: at their default of 1 the step pays
        // a flag's test instead of three soft-float multiplications (152 cycles each on the
        // AVR).
        let accel = if self.accel_scaled { scaled(accel, scales(p)) } else { accel };
        self.vibration.step(accel, self.imu_count, dt_s);
        self.pos.set_accel_noise_floor(self.vibration.accel_noise_floor());
        self.gyro_sum = Vec3::ZERO;
        self.accel_sum = Vec3::ZERO;
        self.imu_count = 0;
        if !self.att.aligned() {
            // Wait briefly for a magnetometer sample so the heading starts right.
            if self.last_mag.is_some() || now.0 > 2_000_000 {
                self.att.align(accel, self.last_mag, p.get(P::COMPASS_DEC));
            }
            return;
        }
        let gains = AttitudeGains {
            kp_tilt: p.get(P::AHRS_RP_P),
            kp_yaw: p.get(P::AHRS_YAW_P),
            // The airspeed-derived reference misses sideslip and climb: a few degrees off at
            // times, so the bias learnt with GPS is kept while it is in use. After a GPS loss
            // without it the accelerometer reads the thrust direction, not gravity, whenever the
            // hover accelerates: the integral would learn the tilt error as gyro bias.
            ki_bias: if self.air_aided || self.gps_lost() { 0.0 } else { p.get(P::AHRS_GYRO_KI) },
        };
        let gains = self.check_gyro(gains, dt_s);
        self.att.update(now, &ImuStep { gyro_rad_s: gyro, accel_m_s2: accel, dt_s }, &gains);
        self.nav_accel_sum += accel;
        if cfg!(feature = "gps-drag") {
            self.rotor_side_sum -= self.rotor_side * accel.z;
        }
        self.nav_count = self.nav_count.saturating_add(1);
        // The trim, when there is one, as ArduPilot applies AHRS_TRIM: to the attitude only;
        // the rates stay the board's (within the trim's 10 deg, the rate loops' axes barely
        // differ). A quaternion product, 16 multiplications, only with a trim set.
        self.est.attitude = if self.trim_inv.w.to_bits() != 1.0f32.to_bits() {
            self.att.attitude() * self.trim_inv
        } else {
            self.att.attitude()
        };
        // The rate loops fly on the low-passed rate; the attitude integrates the unfiltered
        // one (the step mean is already the angle increment over the step, and a lag there
        // would be a lag of the attitude too). The filter runs at the nominal fast rate: the
        // steps' jitter would otherwise move its coefficients.
        self.gyro_lpf.configure(p.get(P::INS_GYRO_FILTER), p.get(P::SCHED_FAST_HZ));
        self.est.rate_rad_s = self.gyro_lpf.apply(self.att.rate_rad_s());
    }

    /// Outer-loop step: position prediction with the mean specific force since the last step,
    /// then the derived outputs and health.
    pub fn outer(&mut self, now: Micros, dt_s: f32, p: &Params) {
        let mut f_body = None;
        let dr_before = self.dr.vel_ne_m_s();
        if self.nav_count > 0 && self.att.aligned() {
            let f = self.nav_accel_sum * (1.0 / self.nav_count as f32);
            if self.disarmed {
                let gyro = self.att.rate_rad_s() + self.att.gyro_bias();
                let s = scales(p);
                let raw = Vec3::new(f.x / s.x, f.y / s.y, f.z / s.z) + accel_offsets(p);
                self.rest_accel.update(raw, gyro, dt_s);
                #[cfg(feature = "accel_cal6")]
                self.six.update(raw, self.rest_accel.still_s(), dt_s);
                self.trim_inv = trim_inv(p);
                self.accel_scaled = s != Vec3::new(1.0, 1.0, 1.0);
            } else {
                self.rest_accel.reset();
                #[cfg(feature = "accel_cal6")]
                self.six.armed();
            }
            let a_ned = self.att.attitude().rotate(f) + Vec3::new(0.0, 0.0, GRAVITY_M_S2);
            self.pos.predict(a_ned, dt_s, &noise(p));
            self.dr.predict(a_ned, dt_s);
            if cfg!(feature = "gps-drag") {
                let side = self.rotor_side_sum * (1.0 / self.nav_count as f32);
                f_body = Some(Vec3::new(f.x, f.y - side, f.z));
            }
        }
        self.rotor_side_sum = 0.0;
        self.nav_accel_sum = Vec3::ZERO;
        self.nav_count = 0;
        self.refresh(now, p);
        self.check_airspeed(dt_s);
        self.turn_model();
        self.course_heading(now);
        self.drag_aiding(f_body, dr_before, dt_s);
        self.air_aiding(dt_s);
        self.publish_dead_reckoning();
    }

    /// The hover mixer's commanded sideways rotor force per unit of collective thrust along
    /// body y (the rear tilt that balances yaw), after each fast step's mix: the drag
    /// velocity takes it (times the accelerometer's thrust reading) out of the sideways
    /// reading. Left at 0 by any other loop.
    pub fn set_rotor_side(&mut self, per_thrust: f32) {
        if cfg!(feature = "gps-drag") {
            self.rotor_side = per_thrust;
        }
    }

    /// While the hover flies on the rotor-drag velocity: the heading its zero reading was
    /// learnt at, rad. Held there, a steady wind reads as it did then, and the velocity is
    /// the ground one; at another heading the wind seen sideways differs by
    /// 2 w sin(change / 2) (5 m/s and a 40 deg weathervane in a GPS hover: 3.4 m/s).
    pub fn drag_heading_rad(&self) -> Option<f32> {
        let [c, s] = self.drag_heading_cs;
        (cfg!(feature = "gps-drag") && self.drag_aided).then(|| crate::math::f::atan2f(s, c))
    }

    /// What the vehicle flies on: `wing_borne` in fixed-wing flight (no sideslip: the air
    /// velocity is along the heading, so the wind may be learnt), `forward_flight` in that or
    /// a transition or Q-assist (flying forward: a learnt wind may judge the pitot, which a
    /// failing pitot's assistance must not stop), `hovering` airborne with the rotors up and
    /// not probably on the gear (the rotor-drag velocity holds).
    /// Disarmed: the level calibration's mean at rest is kept (`level_accel_offsets`).
    pub fn set_disarmed(&mut self, disarmed: bool) {
        self.disarmed = disarmed;
    }

    pub fn set_flight_phase(&mut self, wing_borne: bool, forward_flight: bool, hovering: bool) {
        self.wing_borne = wing_borne;
        self.forward_flight = forward_flight;
        self.hovering = hovering;
    }

    /// The rotor-drag velocity (ArduPilot's EKF3 fuses the same when it has no GPS): in the
    /// hover the accelerometer along body x and y reads the rotors' H-force, -DRAG_MCOEF_1_S
    /// times the air velocity in the rotor plane, whatever the tilt. With GPS its
    /// zero-air-speed reading is learnt (the air velocity taken as the GPS one: in a steady
    /// wind the learnt reading takes the wind in, and the velocity after the loss is the
    /// ground one while the heading holds); without GPS it corrects the dead reckoning, which
    /// then stays valid for the whole descent.
    fn drag_aiding(&mut self, f_body: Option<Vec3>, before: [f32; 2], dt_s: f32) {
        self.drag_aided = false;
        if !cfg!(feature = "gps-drag") {
            return;
        }
        let h = self.est.health;
        self.drag_slow = self.hovering
            && (self.drag_slow || !h.has(Health::AIRSPEED) || self.est.tas_m_s < AIR_AID_MIN_M_S);
        let Some(f) = f_body else { return };
        if !self.hovering {
            return;
        }
        let q = self.att.attitude();
        let off = &mut self.drag_offset;
        if h.has(Health::GPS | Health::HORIZ_POS) {
            let vb = q.rotate_inv(self.est.vel_ned_m_s);
            if vb.x * vb.x + vb.y * vb.y > DRAG_LEARN_MAX_M_S * DRAG_LEARN_MAX_M_S
                || self.est.alt_rel_m < DRAG_LEARN_MIN_ALT_M
            {
                return;
            }
            let k = (dt_s / DRAG_OFFSET_TAU_S).min(1.0);
            off[0] += (f.x + DRAG_MCOEF_1_S * vb.x - DRAG_XZ_1_S * vb.z - off[0]) * k;
            let side = (DRAG_MCOEF_1_S + DRAG_QUAD_Y_1_M * vb.y.abs()) * vb.y;
            off[1] += (f.y + side - off[1]) * k;
            let (s, c) = crate::math::f::sincosf(self.est.euler_rad.z);
            let hc = &mut self.drag_heading_cs;
            hc[0] += (c - hc[0]) * k;
            hc[1] += (s - hc[1]) * k;
            self.drag_learnt_s = (self.drag_learnt_s + dt_s).min(DRAG_LEARN_MIN_S);
        } else if !h.has(Health::GPS) && self.drag_slow && self.drag_learnt_s >= DRAG_LEARN_MIN_S {
            // The body's vertical air velocity from the estimate (the baro's sink rate seen
            // through the tilt), the in-plane part from the drag.
            let [vn, ve] = self.dr.vel_ne_m_s();
            let vz = q.rotate_inv(Vec3::new(vn, ve, self.est.vel_ned_m_s.z)).z;
            let vx = (off[0] + DRAG_XZ_1_S * vz - f.x) * (1.0 / DRAG_MCOEF_1_S);
            // Side: DRAG_MCOEF |v| + DRAG_QUAD_Y |v|^2 = |f| solved for |v|.
            let fy = off[1] - f.y;
            let (m, c) = (DRAG_MCOEF_1_S, DRAG_QUAD_Y_1_M);
            let vy = 2.0 * fy / (m + crate::math::f::sqrtf(m * m + 4.0 * c * fy.abs()));
            let v = q.rotate(Vec3::new(vx, vy, vz));
            let was_valid = self.dr.valid();
            self.dr.correct([v.x, v.y], dt_s);
            let [vn, ve] = self.dr.vel_ne_m_s();
            self.drag_accel_ne = if was_valid && dt_s > 0.0 {
                [(vn - before[0]) / dt_s, (ve - before[1]) / dt_s]
            } else {
                [0.0; 2]
            };
            self.drag_aided = true;
        }
    }

    /// The pitot's consistency with the synthetic airspeed, 0..1 (1: agrees).
    pub fn airspeed_health_probability(&self) -> f32 {
        self.airspeed_check.probability()
    }

    /// With GPS: in forward flight the pitot checked against the synthetic airspeed, and on
    /// the wing the wind learnt while they agree; in any flight the synthetic airspeed published instead of
    /// the pitot's while it is failed or silent (an aircraft without a pitot flies on it too,
    /// as ArduPlane does). In the hover the pitot sees the wind at any angle to the nose, so it
    /// neither teaches the wind nor is judged there.
    fn check_airspeed(&mut self, dt_s: f32) {
        let e = &mut self.est;
        let gps = e.health.has(Health::GPS | Health::HORIZ_POS);
        let pitot_recent = e.health.has(Health::AIRSPEED);
        if gps && pitot_recent && self.forward_flight {
            let synthetic = self.wind.synthetic_tas_m_s(e.vel_ned_m_s);
            if self.wind.valid() && e.tas_m_s.max(synthetic) >= wind::MIN_TAS_M_S {
                self.airspeed_check.update(e.tas_m_s, synthetic, dt_s);
            }
            // The wind is the ground velocity less the air velocity along the heading: only
            // learnt on the wing and while the compass gives the heading (else it would learn
            // the sideslip or its own heading error).
            if self.wing_borne && self.airspeed_check.trusted() && e.health.has(Health::MAG) {
                self.wind.learn(e.vel_ned_m_s, e.tas_m_s, e.euler_rad.z, dt_s);
            }
        }
        // Without GPS there is nothing better than the pitot, failed or not (ArduPilot too
        // takes a disabled airspeed sensor back as the GPS fall-back).
        if gps && self.airspeed_check.failed() {
            e.health.0 &= !Health::AIRSPEED;
        }
        e.wind_ne_m_s = self.wind.wind_ne_m_s();
        if gps && !e.health.has(Health::AIRSPEED) {
            e.tas_m_s = self.wind.synthetic_tas_m_s(e.vel_ned_m_s);
            e.airspeed_m_s = e.tas_m_s / self.eas2tas;
            e.health.0 |= Health::AIRSPEED_SYNTHETIC;
        }
    }

    /// The compass out (silent or interfered) in forward flight with GPS: the heading is the
    /// direction of the air velocity, ground velocity less the wind learnt before (sideslip
    /// taken as zero, as ArduPilot's DCM does with its GPS heading). Slower than
    /// `COURSE_MIN_M_S` the course says nothing about the heading (hover: the gyros hold it).
    fn course_heading(&mut self, now: Micros) {
        let e = &self.est;
        if e.health.has(Health::MAG) || !e.health.has(Health::GPS | Health::HORIZ_POS) {
            return;
        }
        let [wn, we] = e.wind_ne_m_s;
        let (n, east) = (e.vel_ned_m_s.x - wn, e.vel_ned_m_s.y - we);
        if n * n + east * east < COURSE_MIN_M_S * COURSE_MIN_M_S {
            return;
        }
        self.att.handle_heading(now, crate::math::f::atan2f(east, n));
    }

    /// In forward flight with GPS: the turn's centripetal acceleration from the gyros and the
    /// airspeed, known at once, where the GPS difference gives it about 0.6 s late (5 Hz
    /// differences, 0.15 s latency, the low-pass its noise needs). In a 35 deg turn at 18 m/s
    /// the acceleration (7 m/s^2) turns at 0.38 rad/s, so that lag alone puts the reference
    /// about 13 deg of turn behind: 1.6 m/s^2 of reference error, several degrees of tilt
    /// (cruise-loiter's attitude error was 4.8-6.3 deg RMS so). ArduPilot's DCM, flying forward,
    /// takes the centripetal part from the airspeed and the yaw rate in the same way. With no
    /// sideslip the air velocity is along the heading and turns at the earth-frame yaw rate;
    /// in a steady wind its change is the ground velocity's. Along-track and vertical
    /// acceleration stay with the GPS (small in cruise; the pitch plane's path rate lags the
    /// pitch rate, so V * pitch rate would be wrong in a pitch pulse). About 30 float
    /// operations at the outer rate, no trigonometry or division; none in the fast step.
    fn turn_model(&mut self) {
        let e = &self.est;
        let gps = e.health.has(Health::GPS) && self.gps_prev_vel.is_some();
        let airspeed = e.health.0 & (Health::AIRSPEED | Health::AIRSPEED_SYNTHETIC) != 0;
        self.turn_accel_ne = [0.0; 2];
        if !gps {
            self.turn_sum_ne = [0.0; 2];
            self.turn_count = 0;
            self.turn_prev_ne = [0.0; 2];
            return;
        }
        if self.forward_flight && airspeed && e.tas_m_s > AIR_AID_MIN_M_S {
            let Quat { w, x, y, z } = self.att.attitude();
            let r = self.att.rate_rad_s();
            let (x2, y2, z2) = (x + x, y + y, z + z);
            let (xx, yy, zz) = (x * x2, y * y2, z * z2);
            // The body rate's earth-vertical part (the rotation matrix's third row) and the
            // heading's horizontal direction (its first column; its length cos(pitch) is
            // the horizontal share of the airspeed).
            let yaw_rate =
                (x * z2 - w * y2) * r.x + (y * z2 + w * x2) * r.y + (1.0 - xx - yy) * r.z;
            let (hn, he) = (1.0 - yy - zz, x * y2 + w * z2);
            let k = e.tas_m_s * yaw_rate;
            self.turn_accel_ne = [-k * he, k * hn];
        }
        self.turn_sum_ne[0] += self.turn_accel_ne[0];
        self.turn_sum_ne[1] += self.turn_accel_ne[1];
        self.turn_count = self.turn_count.saturating_add(1);
        self.set_turn_reference();
    }

    /// The turn model's mean since the last GPS fix (its value now if no outer step ran),
    /// restarting the sum.
    fn turn_interval_mean(&mut self) -> [f32; 2] {
        let [sn, se] = self.turn_sum_ne;
        let m = match self.turn_count {
            0 => self.turn_accel_ne,
            n => {
                let k = 1.0 / n as f32;
                [sn * k, se * k]
            }
        };
        self.turn_sum_ne = [0.0; 2];
        self.turn_count = 0;
        m
    }

    /// The attitude's reference: the GPS part (what the turn model leaves) plus the turn now.
    fn set_turn_reference(&mut self) {
        let [tn, te] = self.turn_accel_ne;
        self.att.set_kinematic_accel(self.gps_accel_ned + Vec3::new(tn, te, 0.0));
    }

    /// Without GPS: the dead-reckoned horizontal velocity replaces the position filter's
    /// (which integrates since the loss) while it is valid.
    fn publish_dead_reckoning(&mut self) {
        let h = &mut self.est.health;
        if h.has(Health::GPS) {
            if h.has(Health::HORIZ_POS) {
                h.0 |= Health::HORIZ_VEL;
                // Kept seeded: a loss in the hover starts from the last GPS-aided velocity.
                let v = self.est.vel_ned_m_s;
                self.dr.seed_ne(v.x, v.y);
            } else {
                self.dr.clear();
            }
        } else if self.dr.valid() {
            let [vn, ve] = self.dr.vel_ne_m_s();
            self.est.vel_ned_m_s.x = vn;
            self.est.vel_ned_m_s.y = ve;
            h.0 |= Health::HORIZ_VEL;
        }
    }

    /// Without GPS in forward flight the attitude reference takes its kinematic acceleration
    /// from the airspeed (as ArduPilot's DCM does): its rate of change along the heading and
    /// the turn's centripetal part V * yaw rate. Without it a deceleration of 1.5 m/s^2 (a
    /// back transition on drag) reads as 9 deg of pitch, and the hover loops then "level"
    /// the aircraft into flying backwards.
    fn air_aiding(&mut self, dt_s: f32) {
        let h = self.est.health;
        let v = self.est.tas_m_s;
        if cfg!(feature = "gps-drag") && self.drag_aided {
            // The drag-aided dead reckoning's acceleration is the reference (its velocity is
            // measured, so the tilt error it learns reaches the attitude too), pitot or not.
            self.air_prev_m_s = None;
            self.air_aided = false;
            self.att.set_gyro_only(false);
            let target = Vec3::new(self.drag_accel_ne[0], self.drag_accel_ne[1], 0.0);
            self.gps_accel_ned += (target - self.gps_accel_ned) * AIR_ACCEL_LPF;
            self.att.set_kinematic_accel(self.gps_accel_ned);
            return;
        }
        if h.has(Health::GPS) || !h.has(Health::AIRSPEED) || !self.att.aligned() {
            self.air_prev_m_s = None;
            self.air_aided = false;
            self.att.set_gyro_only(false);
            return;
        }
        let prev = self.air_prev_m_s.replace(v);
        self.air_aided = false;
        let target = match prev {
            Some(v0) if v > AIR_AID_MIN_M_S && v0 > AIR_AID_MIN_M_S && dt_s > 0.0 => {
                let e = &self.est;
                let (sr, cr) = crate::math::f::sincosf(e.euler_rad.x);
                let yaw_rate = e.rate_rad_s.y * sr + e.rate_rad_s.z * cr;
                let along = (v - v0) / dt_s;
                let across = v * yaw_rate;
                let (sy, cy) = crate::math::f::sincosf(e.euler_rad.z);
                self.dr.seed(v, cy, sy);
                self.air_aided = true;
                Vec3::new(cy * along - sy * across, sy * along + cy * across, 0.0)
            }
            // Dead reckoning after the airspeed: the tilt held on the gyros while the hover
            // brakes (the reference is the measured acceleration itself, so the accelerometer
            // corrects nothing); then the accelerometer as the gravity reference.
            _ if self.dr.valid() => {
                self.gps_accel_ned = Vec3::ZERO;
                self.att.set_kinematic_accel(Vec3::ZERO);
                self.att.set_gyro_only(true);
                return;
            }
            _ => Vec3::ZERO,
        };
        self.att.set_gyro_only(false);
        self.gps_accel_ned += (target - self.gps_accel_ned) * AIR_ACCEL_LPF;
        self.att.set_kinematic_accel(self.gps_accel_ned);
    }

    fn refresh(&mut self, now: Micros, p: &Params) {
        let gps_quality = self.gps_quality_ok(p);
        let e = &mut self.est;
        e.euler_rad = e.attitude.to_euler();
        e.pos_ned_m = self.pos.position_ned_m();
        e.vel_ned_m_s = self.pos.velocity_ned_m_s();
        e.alt_rel_m = self.home_down_m - e.pos_ned_m.z;
        if let Some(o) = self.pos.origin() {
            let (lat, lon) = o.to_lat_lon(e.pos_ned_m.x, e.pos_ned_m.y);
            e.lat_e7 = lat;
            e.lon_e7 = lon;
            e.alt_msl_m = o.alt_msl_m - e.pos_ned_m.z;
        }
        e.airspeed_m_s = self.airspeed.eas_m_s();
        e.tas_m_s = e.airspeed_m_s * self.eas2tas;

        let recent = |at: Option<Micros>, timeout: u64| at.is_some_and(|t| now.since(t) < timeout);
        let mut h: HealthBits = 0;
        if self.imu_at.is_some() {
            h |= Health::IMU_PRESENT;
        }
        if recent(self.imu_at, IMU_TIMEOUT_US) {
            if e.rate_rad_s.x.abs() < GYRO_FULL_SCALE_RAD_S
                && e.rate_rad_s.y.abs() < GYRO_FULL_SCALE_RAD_S
                && e.rate_rad_s.z.abs() < GYRO_FULL_SCALE_RAD_S
            {
                h |= Health::GYRO;
            }
            if self.last_accel.norm_sq() < ACCEL_FULL_SCALE_M_S2 * ACCEL_FULL_SCALE_M_S2 {
                h |= Health::ACCEL;
            }
        }
        if self.mag_at.is_some() {
            h |= Health::MAG_PRESENT;
        }
        if recent(self.mag_at, MAG_TIMEOUT_US) {
            h |= Health::MAG;
        }
        if self.baro_at.is_some() {
            h |= Health::BARO_PRESENT;
        }
        let baro_recent = recent(self.baro_at, BARO_TIMEOUT_US);
        if baro_recent && !self.baro_check.failed() {
            h |= Health::BARO;
        }
        if self.gps.last.is_some() {
            h |= Health::GPS_PRESENT;
        }
        let gps_ok = recent(self.gps.last, GPS_TIMEOUT_US) && gps_quality;
        if !gps_ok && self.gps_prev_vel.is_some() {
            self.gps_prev_vel = None;
            self.gps_accel_ned = Vec3::ZERO;
            self.att.set_kinematic_accel(Vec3::ZERO);
        }
        if self.pos.vertical_valid() && (baro_recent || gps_ok) {
            h |= Health::VERT_POS;
        }
        if gps_ok {
            h |= Health::GPS;
            if self.pos.horizontal_valid() {
                h |= Health::HORIZ_POS;
            }
        }
        if self.airspeed_at.is_some() {
            h |= Health::AIRSPEED_PRESENT;
        }
        if recent(self.airspeed_at, AIRSPEED_TIMEOUT_US) {
            h |= Health::AIRSPEED;
        }
        if self.att.converged() && h & Health::GYRO != 0 {
            h |= Health::ATTITUDE;
        }
        #[cfg(feature = "imu_checks")]
        if self.vibration.high() {
            h |= Health::VIBRATION;
        }
        #[cfg(feature = "imu_checks")]
        if self.gyro_check.relearning() {
            h |= Health::GYRO_RELEARN;
        }
        e.health = Health(h);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(i: u32) -> ImuSample {
        let n = (i % 7) as f32 * 1e-3;
        ImuSample { accel_m_s2: [n, 0.0, -GRAVITY_M_S2], gyro_rad_s: [0.0, n, 0.0] }
    }

    /// 100 mGauss of hard iron along body y turns the plant's field (0.21 N, 0.43 D gauss)
    /// by 25 deg in the heading the attitude aligns to; COMPASS_OFS_Y = -100 takes it off.
    #[test]
    fn compass_offsets_are_added_to_the_field_as_ardupilot_adds_them() {
        let aligned_yaw_deg = |ofs_y_mgauss: f32| {
            let mut p = Params::defaults();
            p.set(P::COMPASS_OFS_Y, ofs_y_mgauss).unwrap();
            p.set(P::COMPASS_DEC, 0.0).unwrap();
            let mut e = Estimator::new();
            let now = Micros(10_000);
            e.handle_mag(now, &MagSample { field_gauss: [0.21, 0.1, 0.43] }, &p);
            e.handle_imu(now, &sample(1));
            e.fast(now, 0.01, &p);
            assert!(e.att.aligned());
            e.att.attitude().yaw() * crate::math::RAD_TO_DEG
        };
        let (raw, corrected) = (aligned_yaw_deg(0.0), aligned_yaw_deg(-100.0));
        assert!(raw.abs() > 20.0, "{raw}");
        assert!(corrected.abs() < 0.5, "{corrected}");
    }

    #[test]
    fn a_repeating_imu_counts_as_silent_once_it_has_varied() {
        let mut e = Estimator::new();
        // Noise-free input, the same from the start: used (a bench, a noise-free simulator).
        let mut t = Micros(0);
        for _ in 0..100 {
            t = t.plus_us(2_500);
            e.handle_imu(t, &sample(0));
        }
        assert_eq!(e.imu_age_us(t), Some(0));
        // Varying, then stuck: the stuck samples do not refresh it.
        for i in 0..100 {
            t = t.plus_us(2_500);
            e.handle_imu(t, &sample(i));
        }
        let last = t;
        for _ in 0..40 {
            t = t.plus_us(2_500);
            e.handle_imu(t, &sample(99));
        }
        assert_eq!(e.imu_age_us(t), Some(t.since(last)));
        t = t.plus_us(2_500);
        e.handle_imu(t, &sample(5));
        assert_eq!(e.imu_age_us(t), Some(0));
    }

    /// A level 35 deg turn at 18 m/s entered at once, the GPS 0.15 s late at 5 Hz: the tilt
    /// reference's horizontal acceleration against the truth's, largest error over the first
    /// 3 s of the turn, m/s^2.
    fn turn_entry_reference_error(forward_flight: bool) -> f32 {
        let p = Params::defaults();
        let mut e = Estimator::new();
        let (v, bank) = (18.0f32, 35.0 * crate::math::DEG_TO_RAD);
        let yaw_rate = GRAVITY_M_S2 * crate::math::f::tanf(bank) / v;
        let (turn_at, latency) = (2.0f32, p.get(P::GPS_DELAY_MS) * 1e-3);
        let heading = |t: f32| if t < turn_at { 0.0 } else { yaw_rate * (t - turn_at) };
        let (sb, cb) = crate::math::f::sincosf(bank);
        e.set_flight_phase(true, forward_flight, false);
        let mut worst: f32 = 0.0;
        for i in 1..=250u32 {
            let t = i as f32 * 0.02;
            let now = Micros(i as u64 * 20_000);
            let turning = t >= turn_at;
            let phi = if turning { bank } else { 0.0 };
            // The truth's attitude and body rates (a coordinated level turn), the filter's
            // gains at zero so it holds them.
            let q = Quat::from_euler(phi, 0.0, heading(t));
            let r = if turning { Vec3::new(0.0, yaw_rate * sb, yaw_rate * cb) } else { Vec3::ZERO };
            let step = ImuStep { gyro_rad_s: r, accel_m_s2: Vec3::ZERO, dt_s: 0.02 };
            let gains = AttitudeGains { kp_tilt: 0.0, kp_yaw: 0.0, ki_bias: 0.0 };
            e.att.set_attitude(q);
            e.att.update(now, &step, &gains);
            e.att.set_attitude(q);
            if i % 10 == 0 {
                let (s, c) = crate::math::f::sincosf(heading(t - latency));
                let fix = GpsFix {
                    fix: GpsFixType::Fix3d,
                    vel_ned_m_s: [v * c, v * s, 0.0],
                    h_acc_m: 1.0,
                    satellites: 12,
                    ..GpsFix::default()
                };
                e.handle_gps(now, &fix, &p, 0.02);
            }
            e.est.health = Health(Health::GPS | Health::AIRSPEED);
            e.est.tas_m_s = v;
            e.turn_model();
            if turning && t < turn_at + 3.0 {
                let a = e.att.down_reference() * (-GRAVITY_M_S2);
                let k = v * yaw_rate;
                let (s, c) = crate::math::f::sincosf(heading(t));
                let (en, ee) = (a.x + k * s, a.y - k * c);
                worst = worst.max(crate::math::f::sqrtf(en * en + ee * ee));
            }
        }
        worst
    }

    #[test]
    fn the_turn_s_acceleration_is_in_the_reference_at_once_in_forward_flight() {
        let (model, gps) = (turn_entry_reference_error(true), turn_entry_reference_error(false));
        // The GPS alone lags the 6.9 m/s^2 of the turn by its latency, sampling and low-pass
        // (6.9 m/s^2 at the entry).
        assert!(gps > 3.0, "GPS-only reference error {gps} m/s^2");
        // With the turn model the GPS correction sees no step (the delayed interval means
        // match the GPS's): within 1 deg of tilt, g tan(1 deg) (0.03 m/s^2 measured).
        assert!(model < 0.17, "reference error with the turn model {model} m/s^2");
    }
}
