//! [`GcsHost`] over the real core: the vehicle, the parameters and the storage of an
//! `Autopilot`, borrowed for the duration of one ground-side call.
//!
//! This is the one place that maps vehicle results to MAVLink: `ModeError`/`ArmError`/
//! `CommandError` to `MAV_RESULT`, `Health` to `MAV_SYS_STATUS_SENSOR` bits.

use crate::estimation::accel_cal::AccelCalError;
use crate::estimation::Health;
use crate::flash::FlashStr;
use crate::flight::{ArmError, CommandError, Goto, ModeError, Vehicle};
use crate::mavlink::consts::{gps_fix, mav_state, result, sensor};
use crate::mission::store::ListKind;
use crate::mission::{Mission, MissionStore};
use crate::params::{ParamId as P, Params, COUNT};
use crate::storage::Storage;
use crate::texts;
use crate::types::sensors::{GpsFixType, RcOverride};
use crate::types::time::Micros;

use super::host::{
    AccelCalibration, GcsHost, GpsRaw, NavOutput, Position, Refusal, SetParamError, Telemetry,
    VehicleCommand,
};

/// A calibration refused: TEMPORARILY_REJECTED while not yet still, else FAILED.
fn cal_refusal(e: AccelCalError) -> Refusal {
    let res = if e.temporary() { result::TEMPORARILY_REJECTED } else { result::FAILED };
    Refusal::with_text(res, &e)
}

/// The pieces of an `Autopilot` the ground side works on.
pub struct CoreHost<'a, S: Storage> {
    pub vehicle: &'a mut Vehicle,
    pub params: &'a mut Params,
    pub storage: &'a mut S,
    /// The stored mission (owned by the `Autopilot`, lent with the storage it lives in).
    pub mission: &'a mut MissionStore,
    /// The stored fence and rally lists (owned by the `Autopilot` as the mission is).
    pub fence_list: &'a mut MissionStore,
    pub rally_list: &'a mut MissionStore,
    /// The geofence (DO_FENCE_ENABLE, FENCE_STATUS, SYS_STATUS).
    pub fence: &'a mut crate::fence::Fence,
    /// `Autopilot::loaded_params`: below `COUNT` until a full parameter block exists in storage.
    pub loaded_params: &'a mut usize,
    pub params_offset: usize,
    /// The battery monitor (SYS_STATUS, BATTERY_STATUS, the battery arming check).
    pub battery: &'a crate::battery::BatteryMonitor,
}

impl<S: Storage> CoreHost<'_, S> {
    /// Set and save a calibration's parameters; a write that fails is a FAILED refusal (the
    /// values are in force, but lost at the next restart).
    fn save_params(&mut self, values: &[(P, f32)]) -> Result<(), Refusal> {
        for &(id, value) in values {
            self.set_and_save_param(id as usize, value)
                .map_err(|_| Refusal::with_text(result::FAILED, &texts::PARAM_NOT_SAVED))?;
        }
        Ok(())
    }

    /// Set one parameter and persist it: the whole block while storage does not hold every
    /// parameter (empty storage, or a block of another table, whose slots need not match this
    /// one's), afterwards only the changed record.
    pub fn set_and_save_param(&mut self, index: usize, value: f32) -> Result<(), SetParamError> {
        self.params.set_index(index, value).map_err(SetParamError::Rejected)?;
        let saved = if *self.loaded_params < COUNT {
            self.params.save(self.storage, self.params_offset)
        } else {
            self.params.save_one(self.storage, self.params_offset, index)
        };
        match saved {
            Ok(()) => {
                *self.loaded_params = COUNT;
                Ok(())
            }
            Err(_) => Err(SetParamError::NotSaved),
        }
    }
}

fn mode_result(e: ModeError) -> u8 {
    match e {
        ModeError::NotImplemented(_) => result::UNSUPPORTED,
        _ => result::FAILED,
    }
}

fn command_result(e: CommandError) -> u8 {
    match e {
        CommandError::Mode(m) => mode_result(m),
        CommandError::BadAltitude => result::DENIED,
        _ => result::FAILED,
    }
}

/// DO_VTOL_TRANSITION / DO_REPOSITION: DENIED when not flying (disarmed, on the ground),
/// TEMPORARILY_REJECTED while a transition runs or the attitude estimate is unhealthy, else as
/// other commands.
fn flight_result(e: CommandError) -> u8 {
    match e {
        CommandError::NotArmed | CommandError::OnGround | CommandError::WrongMode => result::DENIED,
        CommandError::InTransition | CommandError::NoAttitude => result::TEMPORARILY_REJECTED,
        _ => command_result(e),
    }
}

// The refusals pick their result code first and format their text once, at the end: a
// `Refusal` (with its 50-byte text) built in a helper and returned through another costs a
// stack frame per level on the AVR's deepest path.
fn mode_refusal(e: ModeError) -> Refusal {
    Refusal::with_text(mode_result(e), &e)
}

fn command_refusal(e: CommandError) -> Refusal {
    Refusal::with_text(command_result(e), &e)
}

fn flight_refusal(e: CommandError) -> Refusal {
    Refusal::with_text(flight_result(e), &e)
}

fn arm_refusal(e: ArmError) -> Refusal {
    match e {
        // The vehicle already queued one "PreArm: ..." text per failing check.
        ArmError::PreArm(_) => Refusal::new(result::FAILED),
        ArmError::Flying => Refusal::with_text(result::FAILED, &e),
    }
}

impl<S: Storage> CoreHost<'_, S> {
    fn sensor_bits(&self, now: Micros) -> (u32, u32, u32) {
        let st = self.vehicle.status();
        let h = st.health;
        let mut present = sensor::AHRS
            | sensor::ANGULAR_RATE_CONTROL
            | sensor::ATTITUDE_STABILIZATION
            | sensor::YAW_POSITION
            | sensor::Z_ALTITUDE_CONTROL
            | sensor::XY_POSITION_CONTROL
            | sensor::MOTOR_OUTPUTS
            | sensor::PREARM_CHECK;
        let mut health = sensor::ANGULAR_RATE_CONTROL
            | sensor::ATTITUDE_STABILIZATION
            | sensor::YAW_POSITION
            | sensor::Z_ALTITUDE_CONTROL
            | sensor::XY_POSITION_CONTROL
            | sensor::MOTOR_OUTPUTS;
        let pairs = [
            (Health::IMU_PRESENT, Health::GYRO, sensor::GYRO_3D),
            (Health::IMU_PRESENT, Health::ACCEL, sensor::ACCEL_3D),
            (Health::MAG_PRESENT, Health::MAG, sensor::MAG_3D),
            (Health::BARO_PRESENT, Health::BARO, sensor::ABSOLUTE_PRESSURE),
            (Health::AIRSPEED_PRESENT, Health::AIRSPEED, sensor::DIFFERENTIAL_PRESSURE),
            (Health::GPS_PRESENT, Health::GPS, sensor::GPS),
        ];
        for (p, ok, bit) in pairs {
            if h.has(p) {
                present |= bit;
                if h.has(ok) {
                    health |= bit;
                }
            }
        }
        if h.has(Health::ATTITUDE) {
            health |= sensor::AHRS;
        }
        // A vibrating accelerometer, a gyro whose bias jumped: reported as ArduPilot reports
        // a sensor its estimator distrusts.
        #[cfg(feature = "imu_checks")]
        if h.has(Health::VIBRATION) {
            health &= !sensor::ACCEL_3D;
        }
        #[cfg(feature = "imu_checks")]
        if h.has(Health::GYRO_RELEARN) {
            health &= !sensor::GYRO_3D;
        }
        if self.vehicle.rc_input().is_some() {
            present |= sensor::RC_RECEIVER;
            if !st.rc_failsafe {
                health |= sensor::RC_RECEIVER;
            }
        }
        // ArduPilot: present with a monitor, healthy while it reads and no failsafe is latched.
        if let Some(b) = self.battery.report(now, self.params) {
            present |= sensor::BATTERY;
            if b.healthy && b.failsafe == crate::battery::Level::None {
                health |= sensor::BATTERY;
            }
        }
        if st.prearm_ok {
            health |= sensor::PREARM_CHECK;
        }
        // GEOFENCE (ArduPilot): present with something to check, enabled while on, healthy
        // unless breached, also without a fence (MAVProxy otherwise announces a breach).
        let fs = self.fence.status();
        let mut enabled = present;
        if fs.present {
            present |= sensor::GEOFENCE;
            if fs.enabled {
                enabled |= sensor::GEOFENCE;
            }
        }
        let fence_ok = if fs.enabled && fs.breaches != 0 { 0 } else { sensor::GEOFENCE };
        (present, enabled, (health & present) | fence_ok)
    }
}

impl<S: Storage> GcsHost for CoreHost<'_, S> {
    fn armed(&self) -> bool {
        self.vehicle.armed()
    }

    fn storage(&mut self) -> &mut dyn Storage {
        self.storage
    }

    fn params(&self) -> &Params {
        self.params
    }

    fn set_param(&mut self, _now: Micros, index: usize, value: f32) -> Result<(), SetParamError> {
        self.set_and_save_param(index, value)
    }

    fn command(&mut self, now: Micros, cmd: VehicleCommand) -> Result<(), Refusal> {
        let v = &mut *self.vehicle;
        match cmd {
            VehicleCommand::Arm { force } => {
                // The battery check at this instant, with the vehicle's own pre-arm checks.
                v.set_battery_check(self.battery.arm_check(now, self.params).err());
                v.request_arm(now, force).map_err(arm_refusal)
            }
            VehicleCommand::Disarm { force } => v.request_disarm(now, force).map_err(arm_refusal),
            VehicleCommand::SetMode(m) => v.request_mode(now, m).map_err(mode_refusal),
            VehicleCommand::Takeoff { alt_m, .. } => {
                v.request_takeoff(now, alt_m).map_err(command_refusal)
            }
            VehicleCommand::Land => v.request_land(now).map_err(command_refusal),
            VehicleCommand::ReturnToLaunch => v.request_rtl(now).map_err(command_refusal),
            VehicleCommand::MissionStart { first } => {
                if first > 0 && !v.mission_set_current(first) {
                    return Err(Refusal::new(result::DENIED));
                }
                v.request_mode(now, crate::types::modes::FlightMode::Auto).map_err(mode_refusal)
            }
            VehicleCommand::MissionSetCurrent { seq } => {
                if v.mission_set_current(seq) {
                    Ok(())
                } else {
                    Err(Refusal::new(result::DENIED))
                }
            }
            VehicleCommand::SetHome(Some(p)) => {
                v.set_home(now, p.lat_e7, p.lon_e7, p.alt_msl_m);
                Ok(())
            }
            VehicleCommand::SetHome(None) => {
                let e = *v.estimate();
                if !e.health.has(Health::HORIZ_POS | Health::VERT_POS) {
                    return Err(Refusal::with_text(
                        result::TEMPORARILY_REJECTED,
                        &texts::HOME_NO_POSITION,
                    ));
                }
                v.set_home(now, e.lat_e7, e.lon_e7, e.alt_msl_m);
                Ok(())
            }
            VehicleCommand::Transition { to_fixed_wing } => {
                v.request_transition(now, to_fixed_wing).map_err(flight_refusal)
            }
            VehicleCommand::ChangeSpeed { airspeed, speed_m_s } => {
                v.request_speed(now, airspeed, speed_m_s).map_err(command_refusal)
            }
            VehicleCommand::MotorTest(r) => v
                .request_motor_test(now, &r, self.params)
                .map_err(|e| Refusal::with_text(result::FAILED, &e)),
            VehicleCommand::Calibrate { gyro, baro, accel } => {
                let est = v.calibration().map_err(cal_refusal)?;
                if gyro {
                    est.calibrate_gyro().map_err(cal_refusal)?;
                    v.report(texts::GYRO_CAL_DONE);
                }
                let est = v.calibration().map_err(cal_refusal)?;
                if baro {
                    est.calibrate_baro();
                    v.report(texts::BARO_CAL);
                }
                let est = v.calibration().map_err(cal_refusal)?;
                match accel {
                    AccelCalibration::None => Ok(()),
                    AccelCalibration::Level => {
                        let o = est.level_accel_offsets(self.params).map_err(cal_refusal)?;
                        self.save_params(&[
                            (P::INS_ACCOFFS_X, o.x),
                            (P::INS_ACCOFFS_Y, o.y),
                            (P::INS_ACCOFFS_Z, o.z),
                        ])?;
                        self.vehicle.report(texts::ACCEL_CAL_DONE);
                        Ok(())
                    }
                    AccelCalibration::Trim => {
                        let (x, y) = est.level_trim(self.params).map_err(cal_refusal)?;
                        self.save_params(&[(P::AHRS_TRIM_X, x), (P::AHRS_TRIM_Y, y)])?;
                        self.vehicle.report(texts::TRIM_DONE);
                        Ok(())
                    }
                    #[cfg(feature = "accel_cal6")]
                    AccelCalibration::SixPosition => {
                        est.start_six_position();
                        Ok(())
                    }
                }
            }
            // Answered ACCEPTED if it is the position asked for, else FAILED (ArduPilot).
            #[cfg(feature = "accel_cal6")]
            VehicleCommand::AccelcalPlaced(pos) => {
                if v.six_position().answer(pos) {
                    Ok(())
                } else {
                    Err(Refusal::new(result::FAILED))
                }
            }
            VehicleCommand::FenceEnable { param1 } => {
                self.fence.handle_enable(param1).map_err(|_| Refusal::new(result::DENIED))
            }
            VehicleCommand::Reposition { lat_e7, lon_e7, alt_m, alt_relative } => {
                let g = Goto { lat_e7, lon_e7, alt_m, alt_relative };
                v.request_goto(now, &g).map_err(flight_refusal)
            }
        }
    }

    fn handle_rc_override(&mut self, now: Micros, o: &RcOverride) {
        self.vehicle.handle_rc_override(now, o, self.params);
    }

    fn telemetry(&self, now: Micros, out: &mut Telemetry) {
        let st = self.vehicle.status();
        // The bearing's one angle, worked out at the stream's rate, not the outer loop's.
        let target_bearing_rad = st.nav.target_bearing.rad();
        let e = self.vehicle.estimate();
        let g = self.vehicle.estimator().gps_status();
        let (present, enabled, health) = self.sensor_bits(now);
        let battery = self.battery.report(now, self.params);
        let battery_failsafe =
            battery.as_ref().is_some_and(|b| b.failsafe != crate::battery::Level::None);
        let system_status = if !e.health.has(Health::ATTITUDE) && !st.armed {
            mav_state::BOOT
        } else if st.armed && (st.rc_failsafe || battery_failsafe) {
            // A failsafe acts (ArduPilot: CRITICAL while armed in any failsafe).
            mav_state::CRITICAL
        } else if st.armed {
            mav_state::ACTIVE
        } else {
            mav_state::STANDBY
        };
        let fix_type = match (g.last, g.fix) {
            (None, _) => gps_fix::NO_GPS,
            (Some(_), GpsFixType::NoFix) => gps_fix::NO_FIX,
            (Some(_), GpsFixType::Fix2d) => gps_fix::FIX_2D,
            (Some(_), GpsFixType::Fix3d) => gps_fix::FIX_3D,
        };
        let raw = &g.raw;
        let [vn, ve, _] = raw.vel_ned_m_s;
        let v3 = |v: crate::math::Vec3| [v.x, v.y, v.z];
        *out = Telemetry {
            mode: st.mode,
            armed: st.armed,
            system_status,
            euler_rad: v3(e.euler_rad),
            rate_rad_s: v3(e.rate_rad_s),
            local_valid: e.health.has(Health::HORIZ_POS),
            pos_ned_m: v3(e.pos_ned_m),
            vel_ned_m_s: v3(e.vel_ned_m_s),
            global_valid: e.health.has(Health::HORIZ_POS | Health::VERT_POS),
            lat_e7: e.lat_e7,
            lon_e7: e.lon_e7,
            alt_msl_m: e.alt_msl_m,
            alt_rel_m: e.alt_rel_m,
            airspeed_m_s: e.airspeed_m_s,
            wind_ne_m_s: e.wind_ne_m_s,
            vibration_m_s2: self.vehicle.estimator().vibration().level_m_s2(),
            clipping: self.vehicle.estimator().vibration().clipping(),
            throttle: st.throttle,
            gps: GpsRaw {
                fix_type,
                lat_e7: raw.lat_e7,
                lon_e7: raw.lon_e7,
                alt_msl_mm: raw.alt_msl_mm,
                h_acc_m: raw.h_acc_m,
                v_acc_m: raw.v_acc_m,
                ground_speed_m_s: crate::math::f::sqrtf(vn * vn + ve * ve),
                course_rad: crate::math::f::atan2f(ve, vn),
                satellites: raw.satellites,
            },
            sensors_present: present,
            sensors_enabled: enabled,
            sensors_health: health,
            load_permille: 0,
            error_counts: [0; 4],
            unix_boot_us: 0,
            battery,
            landed_state: st.landed as u8,
            vtol_state: st.vtol as u8,
            nav: NavOutput {
                nav_roll_rad: st.nav.nav_roll_rad,
                nav_pitch_rad: st.nav.nav_pitch_rad,
                // Desired heading: in hover the attitude target's yaw (ArduPlane's VTOL view
                // sends the attitude target), in cruise the bearing the navigator steers to.
                nav_bearing_rad: if st.vtol == crate::flight::VtolState::Mc {
                    self.vehicle.attitude_target().attitude.yaw()
                } else {
                    target_bearing_rad
                },
                target_bearing_rad,
                wp_dist_m: st.nav.wp_dist_m,
                alt_error_m: st.nav.alt_error_m,
                xtrack_error_m: st.nav.xtrack_m,
            },
            mission_current: self.vehicle.mission_current(),
            home: self.vehicle.home().map(|h| Position {
                lat_e7: h.lat_e7,
                lon_e7: h.lon_e7,
                alt_msl_m: h.alt_msl_m,
            }),
            // The shell's report, filled in by `Gcs` (`set_output_pulses_us`).
            servo_pwm_us: [0; 8],
            rc: self.vehicle.rc_input(),
            fence: Some(self.fence.status()),
        };
    }

    fn poll_text(&mut self) -> Option<(u8, FlashStr)> {
        self.vehicle.poll_event().map(|e| (e.severity as u8, e.text))
    }

    fn list(&mut self, kind: ListKind) -> Mission<'_> {
        let store = match kind {
            ListKind::Mission => &mut *self.mission,
            ListKind::Fence => &mut *self.fence_list,
            ListKind::Rally => &mut *self.rally_list,
        };
        Mission { store, storage: self.storage }
    }

    fn poll_mission_reached(&mut self) -> Option<u16> {
        self.vehicle.poll_mission_reached()
    }

    #[cfg(feature = "accel_cal6")]
    fn poll_accelcal(&mut self) -> Option<u32> {
        use crate::estimation::accel_six::{SixEvent, POS_FAILED, POS_SUCCESS};
        let event = self.vehicle.six_position().poll()?;
        Some(match event {
            SixEvent::Ask { pos, prompt } => {
                if prompt {
                    self.vehicle.report(texts::PLACE_VEHICLE[usize::from(pos - 1)]);
                }
                u32::from(pos)
            }
            SixEvent::Done { offsets: o, scales: s, trim } => {
                let mut saved = self.save_params(&[
                    (P::INS_ACCOFFS_X, o.x),
                    (P::INS_ACCOFFS_Y, o.y),
                    (P::INS_ACCOFFS_Z, o.z),
                    (P::INS_ACCSCAL_X, s.x),
                    (P::INS_ACCSCAL_Y, s.y),
                    (P::INS_ACCSCAL_Z, s.z),
                ]);
                if let (Ok(()), Some((x, y))) = (&saved, trim) {
                    saved = self.save_params(&[(P::AHRS_TRIM_X, x), (P::AHRS_TRIM_Y, y)]);
                }
                if saved.is_ok() {
                    self.vehicle.report(texts::ACCEL6_SUCCESS);
                    POS_SUCCESS
                } else {
                    self.vehicle.six_position().not_saved();
                    self.vehicle.report(texts::ACCEL6_FAILED);
                    POS_FAILED
                }
            }
            SixEvent::Failed(e) => {
                self.vehicle.report(texts::ACCEL6_FAILED);
                self.vehicle.report(e.text());
                POS_FAILED
            }
            SixEvent::Result(pos) => pos,
        })
    }

    fn list_changed(&mut self, _now: Micros, kind: ListKind) {
        match kind {
            // The executor re-reads its current item (its count follows in Autopilot::update).
            ListKind::Mission => self.vehicle.mission_changed(),
            // The fence and RTL read their lists from storage at each check.
            ListKind::Fence | ListKind::Rally => {}
        }
    }
}
