//! Sensor faults from the plant's fault script (plant/MODEL.md "Sensor faults") in the hover:
//! each must be detected (a STATUSTEXT, the sensor's health bit, which SYS_STATUS reports) and
//! met with the fallback ArduPilot takes. The IMU's stuck and silent cases are in
//! [`crate::scenarios_vtol`] (vtol-imu-stuck, vtol-imu-loss).

use crate::report::Report;
use crate::scenarios_vtol::Flight;
use pacflyer_autopilot::estimation::Health;
use pacflyer_autopilot::flight::Goto;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_plant::{SensorFault, SensorFaultKind, SimConfig};
use pacflyer_testkit::harness::{GcsLink, Harness};

scenario_table! {
    |seed|
    "vtol-baro-jump" => vtol_baro_jump(seed),
    "vtol-baro-freeze" => vtol_baro_freeze(seed),
    "vtol-gyro-bias-jump" => vtol_gyro_bias_jump(seed),
    "vtol-accel-bias-jump" => vtol_accel_bias_jump(seed),
    "vtol-imu-noise" => vtol_imu_noise(seed),
}

/// When the fault starts, s (plant time; the take-off to 30 m takes about 30).
const FAULT_AT_S: f64 = 60.0;
/// The hover's height before the fault, m above the start.
const HOVER_ALT_M: f32 = 30.0;
/// Targets. Noticed: the check's 0.5 s of bad samples and the 1 Hz health report.
const NOTICED_S: f64 = 1.5;
/// Height held on the GPS altitude, m: the GPS altitude's own error is what is left. The
/// plant's is 3.5 m (1 sigma) with a 30 s correlation time; the offset learnt before the fault
/// removes what it was then, and over the fault's 20-40 s it changes by 3.5-4.3 m (1 sigma):
/// the target is twice the smaller.
const HEIGHT_ERR_M: f64 = 7.0;
/// The baro taken back: 5 s of consistent samples and the 1 Hz report.
const RECOVERED_S: f64 = 6.5;

const BARO_TEXT: &str = "Baro unhealthy: GPS altitude";
const BARO_BACK_TEXT: &str = "Baro healthy again";

/// GUIDED at 30 m with a GCS link, flown up to `FAULT_AT_S`.
fn hover_until_fault(r: &mut Report, seed: u64, kind: SensorFaultKind, dur_s: f64) -> Flight {
    let fault = SensorFault { start_s: FAULT_AT_S, duration_s: dur_s, kind };
    let cfg = SimConfig { seed, sensor_faults: vec![fault], ..SimConfig::default() };
    let mut f = Flight::with_harness(Harness::new(cfg));
    f.gcs = Some(GcsLink::new());
    r.require("took off", f.take_off(FlightMode::Guided, HOVER_ALT_M));
    r.require("in the hover before the fault", f.h.time_s() < FAULT_AT_S - 10.0);
    f.fly(FAULT_AT_S - f.h.time_s(), |_| {});
    f
}

/// Baro unhealthy but a vertical solution (from the GPS): what SYS_STATUS then reports.
fn baro_out(f: &Flight) -> bool {
    let h = f.h.estimate().health;
    !h.has(Health::BARO) && h.has(Health::BARO_PRESENT | Health::VERT_POS)
}

/// vtol-baro-jump: hovering in GUIDED at 30 m, the baro reads 20 m high for 20 s (a pressure
/// step: a gust into the static port, a sensor glitch). The height innovation leaves its gate:
/// the baro is declared unhealthy and the height held on the GPS altitude, and taken back when
/// it agrees again. Without the check the hover would sink 20 m.
pub fn vtol_baro_jump(seed: u64) -> Report {
    let mut r = Report::new("vtol-baro-jump");
    let dur = 20.0;
    let kind = SensorFaultKind::BaroJump { height_m: 20.0 };
    let mut f = hover_until_fault(&mut r, seed, kind, dur);
    let alt0 = f.alt_m();
    let mut err: f64 = 0.0;
    let mut out_seen = false;
    f.fly(dur + 15.0, |f| {
        err = err.max((f.alt_m() - alt0).abs());
        out_seen |= baro_out(f);
    });
    r.require("baro health bit cleared, vertical on the GPS", out_seen);
    let noticed = f.said_after(BARO_TEXT, FAULT_AT_S);
    r.at_most("noticed_after_s", noticed, NOTICED_S);
    r.at_most("height_err_m", err, HEIGHT_ERR_M);
    baro_recovered(&mut r, &f, FAULT_AT_S + dur);
    r.require("still in GUIDED", f.h.core.vehicle().mode() == FlightMode::Guided);
    r
}

/// vtol-baro-freeze: hovering in GUIDED at 30 m, the baro repeats its last reading for 40 s
/// (a stopped driver, a blocked static port); 2 s into it the vehicle is sent to 50 m. The GPS
/// says it climbs while the pressure stays put: the baro is declared unhealthy, the climb ends
/// at 50 m on the GPS altitude, and the baro is taken back once it reads again. Without the
/// check the estimate would stay near 30 m while the aircraft climbed on.
pub fn vtol_baro_freeze(seed: u64) -> Report {
    let mut r = Report::new("vtol-baro-freeze");
    let dur = 40.0;
    let mut f = hover_until_fault(&mut r, seed, SensorFaultKind::BaroFreeze, dur);
    let alt0 = f.alt_m();
    f.fly(2.0, |_| {});
    let e = *f.h.estimate();
    let up =
        Goto { lat_e7: e.lat_e7, lon_e7: e.lon_e7, alt_m: HOVER_ALT_M + 20.0, alt_relative: true };
    let t_climb = f.h.time_s();
    let now = f.h.now();
    r.require("climb accepted", f.h.core.vehicle_mut().request_goto(now, &up).is_ok());
    let mut high: f64 = 0.0;
    let mut out_seen = false;
    f.fly(FAULT_AT_S + dur - t_climb, |f| {
        high = high.max(f.alt_m() - alt0);
        out_seen |= baro_out(f);
    });
    r.require("baro health bit cleared, vertical on the GPS", out_seen);
    // The climb at about 2 m/s: 2 m on the GPS, then the 0.5 s of bad samples.
    let noticed = f.said_after(BARO_TEXT, t_climb);
    r.at_most("noticed_after_climb_s", noticed, 3.0);
    r.at_most("overshoot_m", high - 20.0, HEIGHT_ERR_M);
    r.at_most("height_err_at_end_m", (f.alt_m() - alt0 - 20.0).abs(), HEIGHT_ERR_M);
    f.fly(15.0, |_| {});
    baro_recovered(&mut r, &f, FAULT_AT_S + dur);
    r.at_most("height_err_after_m", (f.alt_m() - alt0 - 20.0).abs(), HEIGHT_ERR_M);
    r
}

/// The roll estimate's error against the truth, deg.
fn roll_err_deg(f: &Flight) -> f64 {
    (f.h.estimate().euler_rad.x as f64 - f.h.truth().euler_rad[0]).to_degrees().abs()
}

const GYRO_JUMP_TEXT: &str = "Gyro bias jump: re-learning";
const GYRO_LEARNT_TEXT: &str = "Gyro bias re-learnt";
const VIBE_ON_TEXT: &str = "Vibration compensation ON";
const VIBE_OFF_TEXT: &str = "Vibration compensation OFF";

/// vtol-gyro-bias-jump: hovering in GUIDED at 30 m, the roll gyro's bias steps by 3 deg/s
/// (a knock, a temperature step). The steady hover's tilt correction shows it
/// (`autopilot/src/estimation/gyro_check.rs`): a text, the gyro reported unhealthy, and the attitude filter's
/// gains raised until it is learnt. Without the check the nominal gains hold a roll error of
/// up to bias / AHRS_RP_P = 10 deg and learn two thirds of the step in 16.5-16.9 s.
pub fn vtol_gyro_bias_jump(seed: u64) -> Report {
    let mut r = Report::new("vtol-gyro-bias-jump");
    let step = 3f64.to_radians();
    let kind = SensorFaultKind::GyroBiasJump { rad_s: [step, 0.0, 0.0] };
    let mut f = hover_until_fault(&mut r, seed, kind, f64::INFINITY);
    let t0 = f.h.time_s();
    let bias0 = f.h.core.vehicle().estimator().attitude_filter().gyro_bias().x as f64;
    let (mut peak, mut learnt_at): (f64, Option<f64>) = (0.0, None);
    let mut drift: f64 = 0.0;
    let mut flagged = false;
    let p0 = pacflyer_testkit::harness::truth_pos(&f.h.truth());
    f.fly(60.0, |f| {
        peak = peak.max(roll_err_deg(f));
        let bias = f.h.core.vehicle().estimator().attitude_filter().gyro_bias().x as f64;
        if learnt_at.is_none() && bias - bias0 > step * 2.0 / 3.0 {
            learnt_at = Some(f.h.time_s() - t0);
        }
        drift = drift.max(f.horizontal_m((p0.x as f64, p0.y as f64)));
        flagged |= f.h.estimate().health.has(Health::GYRO_RELEARN);
    });
    r.require("gyro re-learn bit set", flagged);
    // Targets: said within 3.5 s (the 2 s low-pass and the 1 Hz text), the roll error held
    // to 6 deg (the nominal 7.6-8.3), two thirds learnt in 6.5 s (the nominal 16.5-16.9).
    r.at_most("detected_after_s", f.said_after(GYRO_JUMP_TEXT, t0), 3.5);
    r.at_most("roll_err_peak_deg", peak, 6.0);
    r.at_most("two_thirds_learnt_after_s", learnt_at.unwrap_or(f64::INFINITY), 6.5);
    r.at_most("relearnt_after_s", f.said_after(GYRO_LEARNT_TEXT, t0), 25.0);
    r.set("drift_m", drift);
    r.require("re-learning over", !f.h.estimate().health.has(Health::GYRO_RELEARN));
    r.require("still in GUIDED", f.h.core.vehicle().mode() == FlightMode::Guided);
    r
}

/// vtol-accel-bias-jump: hovering in GUIDED at 30 m, the accelerometer's bias steps by
/// 0.5 m/s/s along body z and 0.3 along x (a knock on the mount). The position filter's
/// accelerometer-bias states take it up against the baro and the GPS (`autopilot/src/estimation/kf3.rs`);
/// the attitude sees the x part as a 1.8 deg pitch, which the steady-hover gyro check must not
/// take for a gyro bias.
pub fn vtol_accel_bias_jump(seed: u64) -> Report {
    let mut r = Report::new("vtol-accel-bias-jump");
    let jump = [0.3, 0.0, 0.5];
    let kind = SensorFaultKind::AccelBiasJump { m_s2: jump };
    let mut f = hover_until_fault(&mut r, seed, kind, f64::INFINITY);
    let t0 = f.h.time_s();
    let alt0 = f.alt_m();
    let p0 = pacflyer_testkit::harness::truth_pos(&f.h.truth());
    let b0 = f.h.core.vehicle().estimator().position_filter().accel_bias_ned();
    let (mut dz, mut drift, mut learnt_at): (f64, f64, Option<f64>) = (0.0, 0.0, None);
    let mut flagged = false;
    f.fly(60.0, |f| {
        dz = dz.max((f.alt_m() - alt0).abs());
        drift = drift.max(f.horizontal_m((p0.x as f64, p0.y as f64)));
        let b = f.h.core.vehicle().estimator().position_filter().accel_bias_ned();
        // Body z is down in the hover: the bias state (NED) takes the step on its down axis.
        if learnt_at.is_none() && (b.z - b0.z) as f64 > jump[2] / 2.0 {
            learnt_at = Some(f.h.time_s() - t0);
        }
        flagged |= f.h.estimate().health.has(Health::GYRO_RELEARN);
    });
    let b = f.h.core.vehicle().estimator().position_filter().accel_bias_ned();
    r.set("down_bias_learnt_m_s2", (b.z - b0.z) as f64);
    // Targets: the height within 1 m (the baro and the GPS hold it while the state learns),
    // the drift within the GPS's own 7 m, the state half learnt within 45 s (its random walk,
    // INAV_ABIAS_NSE, makes it slow).
    r.at_most("half_learnt_after_s", learnt_at.unwrap_or(f64::INFINITY), 45.0);
    r.at_most("height_err_m", dz, 1.0);
    r.at_most("drift_m", drift, HEIGHT_ERR_M);
    r.require("not taken for a gyro bias jump", !flagged);
    r.require("still in GUIDED", f.h.core.vehicle().mode() == FlightMode::Guided);
    r
}

/// vtol-imu-noise: hovering in GUIDED at 30 m, 20 s of vibration on the IMU (plant fault
/// `imu_noise_burst`: 30 m/s/s and 0.5 rad/s of white noise per sample on top of the sensor's
/// own, a loose mount or a damaged propeller). The vibration level (`autopilot/src/estimation/vibration.rs`,
/// ArduPilot's VIBE) passes 30 m/s/s: a text, the accelerometer reported unhealthy, and the
/// position filter's acceleration noise raised so the baro and the GPS carry the height.
/// Without it (before the check): height off by 2.6-5.2 m, drift 7.9-32.8 m, seeds 1-5.
pub fn vtol_imu_noise(seed: u64) -> Report {
    let mut r = Report::new("vtol-imu-noise");
    let dur = 20.0;
    let kind = SensorFaultKind::ImuNoiseBurst { gyro_rad_s: 0.5, accel_m_s2: 30.0 };
    let mut f = hover_until_fault(&mut r, seed, kind, dur);
    let alt0 = f.alt_m();
    let p0 = pacflyer_testkit::harness::truth_pos(&f.h.truth());
    let (mut dz, mut drift, mut tilt_err, mut vibe): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    let mut flagged = false;
    let est_off = f.h.estimate().alt_rel_m as f64 - alt0;
    let mut est_err: f64 = 0.0;
    f.fly(dur + 10.0, |f| {
        dz = dz.max((f.alt_m() - alt0).abs());
        est_err = est_err.max((f.h.estimate().alt_rel_m as f64 - f.alt_m() - est_off).abs());
        drift = drift.max(f.horizontal_m((p0.x as f64, p0.y as f64)));
        tilt_err = tilt_err.max(roll_err_deg(f));
        let l = f.h.core.vehicle().estimator().vibration().level_m_s2();
        vibe = vibe.max(l[0].max(l[1]).max(l[2]) as f64);
        flagged |= f.h.estimate().health.has(Health::VIBRATION);
    });
    r.require("vibration bit set", flagged);
    r.set("vibration_peak_m_s2", vibe);
    // The 2 Hz smoothing and 1 s above the level, the 1 Hz text; off after 5 s under it.
    r.at_most("noticed_after_s", f.said_after(VIBE_ON_TEXT, FAULT_AT_S), 2.5);
    r.at_most("over_after_end_s", f.said_after(VIBE_OFF_TEXT, FAULT_AT_S + dur), 7.0);
    // The height estimate stays within 0.3-0.4 m of the truth; what is left is the hover's
    // control through the noise (autopilot/OPEN-WORK.md). Targets: no worse than before the
    // check (5.2 m, 32.8 m over seeds 1-5).
    r.at_most("height_err_m", dz, 5.2);
    r.at_most("height_estimate_err_m", est_err, 1.0);
    r.at_most("drift_m", drift, 32.8);
    r.set("roll_err_peak_deg", tilt_err);
    r.require("still in GUIDED", f.h.core.vehicle().mode() == FlightMode::Guided);
    r
}

/// The baro taken back after the fault that ended at `end_s`: the text within RECOVERED_S,
/// healthy at the end.
fn baro_recovered(r: &mut Report, f: &Flight, end_s: f64) {
    r.at_most("recovered_after_s", f.said_after(BARO_BACK_TEXT, end_s), RECOVERED_S);
    r.require("baro healthy at the end", f.h.estimate().health.has(Health::BARO));
}
