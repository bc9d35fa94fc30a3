//! Mode and arming rules, driven through `Autopilot` with synthetic sensors of a vehicle
//! standing level on the ground.

use crate::autopilot::Autopilot;
use crate::flight::{ArmError, CommandError, LandedState, ModeError, PreArmFailures, VtolState};
use crate::math::GRAVITY_M_S2;
use crate::params::ParamId;
use crate::storage::RamStorage;
use crate::types::modes::FlightMode;
use crate::types::sensors::{BaroSample, GpsFix, GpsFixType, ImuSample, MagSample, RcInput};
use crate::types::time::Micros;

type Ap = Autopilot<RamStorage<2048>>;

struct Bench {
    ap: Ap,
    t: Micros,
    gps: bool,
    rc: Option<u16>,
    /// Yaw (rudder) stick pulse, us.
    yaw_us: u16,
}

impl Bench {
    fn new() -> Self {
        Bench {
            ap: Autopilot::new(RamStorage::new(), Micros(0)),
            t: Micros(0),
            gps: true,
            rc: None,
            yaw_us: 1500,
        }
    }

    /// Feed `secs` of stationary sensors at 400 Hz IMU, 50 Hz baro/mag, 5 Hz GPS, 50 Hz RC.
    fn run(&mut self, secs: f32) {
        let steps = (secs * 400.0) as u32;
        for _ in 0..steps {
            self.t = self.t.plus_us(2_500);
            let t = self.t;
            let ap = &mut self.ap;
            ap.handle_imu(
                t,
                &ImuSample { accel_m_s2: [0.0, 0.0, -GRAVITY_M_S2], gyro_rad_s: [0.0; 3] },
            );
            if t.0 % 20_000 == 0 {
                ap.handle_baro(t, &BaroSample { pressure_pa: 95_000.0, temperature_c: 15.0 });
                ap.handle_mag(t, &MagSample { field_gauss: [0.216, 0.014, 0.42] });
                if let Some(thr) = self.rc {
                    let mut rc = RcInput { channels_us: [1500; 16], count: 8 };
                    rc.channels_us[2] = thr;
                    rc.channels_us[3] = self.yaw_us;
                    ap.handle_rc(t, &rc);
                }
            }
            if self.gps && t.0 % 200_000 == 0 {
                ap.handle_gps(
                    t,
                    &GpsFix {
                        fix: GpsFixType::Fix3d,
                        lat_e7: 473_977_000,
                        lon_e7: 85_456_000,
                        alt_msl_mm: 488_000,
                        vel_ned_m_s: [0.0; 3],
                        h_acc_m: 1.5,
                        v_acc_m: 2.5,
                        satellites: 10,
                    },
                );
            }
            ap.update(t);
        }
    }
}

#[test]
fn prearm_reports_every_missing_sensor_then_passes() {
    let mut b = Bench::new();
    let err = b.ap.vehicle_mut().request_arm(b.t, false).unwrap_err();
    let ArmError::PreArm(f) = err else { panic!("{err:?}") };
    for bit in
        [PreArmFailures::GYRO, PreArmFailures::AHRS, PreArmFailures::BARO, PreArmFailures::COMPASS]
    {
        assert!(f.has(bit), "{f:?} lacks {bit}");
    }
    assert!(b.ap.vehicle_mut().poll_event().unwrap().text.to_string().starts_with("PreArm: "));
    b.run(4.0);
    assert!(b.ap.vehicle().status().prearm_ok, "{:?}", b.ap.vehicle().status().prearm_failures);
    assert!(b.ap.vehicle_mut().request_arm(b.t, false).is_ok());
    assert!(b.ap.vehicle().armed());
    // Home is set where it armed.
    assert_eq!(b.ap.vehicle().home().unwrap().lat_e7, 473_977_000);
    assert!(b.ap.vehicle_mut().request_disarm(b.t, false).is_ok());
}

#[test]
fn throttle_and_mode_rules() {
    let mut b = Bench::new();
    b.rc = Some(1600);
    b.run(4.0);
    let err = b.ap.vehicle_mut().request_arm(b.t, false).unwrap_err();
    assert_eq!(err.to_string(), "PreArm: Throttle not low");
    // Forced arming skips the checks.
    b.rc = Some(1000);
    b.run(0.1);
    b.ap.vehicle_mut().request_mode(b.t, FlightMode::QLand).unwrap();
    let err = b.ap.vehicle_mut().request_arm(b.t, false).unwrap_err();
    assert_eq!(err, ArmError::PreArm(PreArmFailures(PreArmFailures::MODE)));
    // AUTO needs a stored mission (auto.rs).
    assert_eq!(
        b.ap.vehicle_mut().request_mode(b.t, FlightMode::Auto),
        Err(ModeError::NeedsMission)
    );
    assert_eq!(b.ap.vehicle().mode(), FlightMode::QLand);
    // Disarmed, a fixed-wing mode may be selected (no transition), but not armed in.
    b.ap.vehicle_mut().request_mode(b.t, FlightMode::Stabilize).unwrap();
    assert_eq!(b.ap.vehicle().vtol_state(), VtolState::Mc);
    let err = b.ap.vehicle_mut().request_arm(b.t, false).unwrap_err();
    assert_eq!(err, ArmError::PreArm(PreArmFailures(PreArmFailures::MODE)));
    b.ap.vehicle_mut().request_mode(b.t, FlightMode::QLoiter).unwrap();
    assert!(b.ap.vehicle_mut().request_arm(b.t, false).is_ok());
    // Armed on the ground: no fixed-wing mode, no transition, no reposition.
    assert_eq!(
        b.ap.vehicle_mut().request_mode(b.t, FlightMode::Stabilize),
        Err(ModeError::OnGround)
    );
    assert_eq!(b.ap.vehicle_mut().request_mode(b.t, FlightMode::Rtl), Err(ModeError::OnGround));
    assert_eq!(b.ap.vehicle_mut().request_mode(b.t, FlightMode::Acro), Err(ModeError::OnGround));
    assert_eq!(b.ap.vehicle_mut().request_transition(b.t, true), Err(CommandError::OnGround));
    assert_eq!(b.ap.vehicle().mode(), FlightMode::QLoiter);
    assert_eq!(b.ap.vehicle().status().vtol, VtolState::Mc);
    // DO_CHANGE_SPEED is taken in any state (it applies when its flight state comes).
    assert!(b.ap.vehicle_mut().request_speed(b.t, true, 18.0).is_ok());
    b.ap.vehicle_mut().request_disarm(b.t, false).unwrap();
    assert_eq!(b.ap.vehicle_mut().request_transition(b.t, false), Err(CommandError::NotArmed));
}

#[test]
fn position_modes_need_gps_and_takeoff_needs_the_right_state() {
    let mut b = Bench::new();
    b.gps = false;
    b.run(3.0);
    assert_eq!(
        b.ap.vehicle_mut().request_mode(b.t, FlightMode::QLoiter),
        Err(ModeError::NeedsPosition)
    );
    assert!(b.ap.vehicle_mut().request_mode(b.t, FlightMode::QHover).is_ok());
    assert_eq!(b.ap.vehicle_mut().request_takeoff(b.t, 10.0), Err(CommandError::NotArmed));
    b.ap.vehicle_mut().request_mode(b.t, FlightMode::QStabilize).unwrap();
    b.ap.vehicle_mut().request_arm(b.t, true).unwrap();
    assert_eq!(b.ap.vehicle_mut().request_takeoff(b.t, 10.0), Err(CommandError::WrongMode));
    b.ap.vehicle_mut().request_mode(b.t, FlightMode::QHover).unwrap();
    assert_eq!(b.ap.vehicle_mut().request_takeoff(b.t, 0.1), Err(CommandError::BadAltitude));
    assert!(b.ap.vehicle_mut().request_takeoff(b.t, 10.0).is_ok());
    assert_eq!(b.ap.vehicle().landed_state(), LandedState::Takeoff);
    assert_eq!(b.ap.vehicle_mut().request_takeoff(b.t, 10.0), Err(CommandError::AlreadyFlying));
    // In the air: disarm needs force.
    assert_eq!(b.ap.vehicle_mut().request_disarm(b.t, false), Err(ArmError::Flying));
    assert!(b.ap.vehicle_mut().request_disarm(b.t, true).is_ok());
}

#[test]
fn auto_disarm_on_the_ground_and_idle_outputs() {
    let mut b = Bench::new();
    b.run(3.0);
    b.ap.params_mut().set(ParamId::DISARM_DELAY, 2.0).unwrap();
    b.ap.vehicle_mut().request_arm(b.t, false).unwrap();
    b.run(0.5);
    let idle = b.ap.params().get(ParamId::Q_M_SPIN_ARM);
    assert_eq!(b.ap.actuators().0[0], idle, "armed on the ground: idle spin");
    b.run(2.0);
    assert!(!b.ap.vehicle().armed(), "auto-disarmed after DISARM_DELAY");
    assert_eq!(b.ap.actuators().0[0], 0.0);
}

#[test]
fn rc_loss_in_the_air_lands() {
    let mut b = Bench::new();
    b.rc = Some(1000);
    b.run(3.0);
    b.ap.vehicle_mut().request_mode(b.t, FlightMode::QHover).unwrap();
    b.ap.vehicle_mut().request_arm(b.t, false).unwrap();
    // Climb stick: leaves the ground state.
    b.rc = Some(1900);
    b.run(0.5);
    assert_eq!(b.ap.vehicle().landed_state(), LandedState::InAir);
    b.rc = None;
    b.run(6.0);
    assert_eq!(b.ap.vehicle().mode(), FlightMode::QLand);
    assert!(b.ap.vehicle().status().rc_failsafe);
}

#[test]
fn gcs_heartbeat_loss_returns_home_when_enabled() {
    let mut b = Bench::new();
    b.rc = Some(1000);
    b.run(3.0);
    b.ap.params_mut().set(ParamId::FS_GCS_ENABL, 1.0).unwrap();
    b.ap.vehicle_mut().request_mode(b.t, FlightMode::QLoiter).unwrap();
    b.ap.vehicle_mut().request_arm(b.t, false).unwrap();
    b.rc = Some(1900);
    b.run(0.5);
    b.rc = Some(1500);
    // Home 100 m north, so QRTL has somewhere to go (at home it would land at once).
    b.ap.vehicle_mut().set_home(b.t, 473_986_000, 85_456_000, 488.0);
    let t0 = b.t;
    // A heartbeat seen once (as the GCS side reports it), then silence.
    b.ap.vehicle_mut().set_gcs_heartbeat(Some(t0));
    b.run(4.0);
    assert_eq!(b.ap.vehicle().mode(), FlightMode::QLoiter, "not before FS_GCS_TIMEOUT");
    b.run(1.5);
    assert_eq!(b.ap.vehicle().mode(), FlightMode::QRtl);
}

#[test]
fn fixed_wing_state_stays_small() {
    // SRAM budget of the cruise side in `Vehicle` (AVR: 8 KB in all; firmware notes).
    // FwStack holds the cruise attitude loops, the navigator and the transition (152 B: the
    // level turn's pitch rate kept between the rudder's step and the pitch loop's is 4 B, the
    // back transition's planned stopping distance and its rotors' take-over latch 8 B), 172 B
    // with the surfaces held between the board's 50 Hz cruise steps (`CRUISE_HALF_RATE`:
    // 19 B on the AVR, 20 B here with the padding), 184 B with the stall speed and the lowest
    // airspeed kept for the parameters (`Envelope`, 12 B; 11 on the AVR), 212 B with the
    // guidance's result kept for the board's blend one fast period later (`FwGuidance`, 28 B;
    // 22 on the AVR).
    let fw = core::mem::size_of::<crate::flight::fixed_wing::FwStack>();
    println!(
        "fixed-wing state {fw} B, Vehicle {} B, AutoState {} B",
        core::mem::size_of::<crate::flight::Vehicle>(),
        core::mem::size_of::<crate::flight::auto::AutoState>()
    );
    // The PIDR/PIDP/PIDY terms kept for the onboard log: only in `logs` builds (not the AVR's).
    let log_terms =
        if cfg!(feature = "logs") { core::mem::size_of::<[crate::log::PidLog; 3]>() } else { 0 };
    assert!(fw <= 212 + log_terms, "{fw} B");
}

#[test]
fn rudder_stick_arms_and_disarms_as_arduplane() {
    let mut b = Bench::new();
    // No auto-disarm: an armed vehicle staying armed then means the gesture did nothing.
    b.ap.params_mut().set(ParamId::DISARM_DELAY, 0.0).unwrap();
    b.rc = Some(1000);
    b.run(12.0); // sensors healthy, attitude converged
    assert!(!b.ap.vehicle().armed());
    // Full right rudder, throttle down: armed after the 3 s hold, not before.
    b.yaw_us = 2000;
    b.run(2.5);
    assert!(!b.ap.vehicle().armed(), "armed before the hold time");
    b.run(1.0);
    assert!(b.ap.vehicle().armed());
    // Full left: ARMING_RUDDER 1 (the default) does not disarm.
    b.yaw_us = 1000;
    b.run(4.0);
    assert!(b.ap.vehicle().armed(), "arm-only must not disarm");
    b.ap.params_mut().set(ParamId::ARMING_RUDDER, 2.0).unwrap();
    b.yaw_us = 1500;
    b.run(0.5);
    b.yaw_us = 1000;
    b.run(3.5);
    assert!(!b.ap.vehicle().armed(), "ARMING_RUDDER 2 disarms on the ground");
    // Throttle up: the gesture is ignored.
    b.rc = Some(1300);
    b.yaw_us = 2000;
    b.run(4.0);
    assert!(!b.ap.vehicle().armed());
    // Not in AUTO or GUIDED (the throttle is not the pilot's there).
    b.rc = Some(1000);
    b.ap.vehicle_mut().request_mode(b.t, FlightMode::Guided).unwrap();
    b.yaw_us = 1500;
    b.run(0.5);
    b.yaw_us = 2000;
    b.run(4.0);
    assert!(!b.ap.vehicle().armed());
}

#[test]
fn takeoff_mode_is_armable_and_climbs_from_the_ground_on_arming() {
    let mut b = Bench::new();
    b.gps = false;
    b.run(3.0);
    // TAKEOFF needs a position (ArduPlane).
    assert_eq!(
        b.ap.vehicle_mut().request_mode(b.t, FlightMode::Takeoff),
        Err(ModeError::NeedsPosition)
    );
    // With a position (and so a home): chosen disarmed, no climb yet; armed, the climb starts
    // at the next outer step; still hover (the transition comes at TKOFF_ALT).
    b.gps = true;
    b.run(4.0);
    b.ap.vehicle_mut().request_mode(b.t, FlightMode::Takeoff).unwrap();
    b.run(0.1);
    assert_eq!(b.ap.vehicle().landed_state(), LandedState::OnGround);
    b.ap.vehicle_mut().request_arm(b.t, false).unwrap();
    b.run(0.1);
    assert_eq!(b.ap.vehicle().landed_state(), LandedState::Takeoff);
    assert_eq!(b.ap.vehicle().vtol_state(), VtolState::Mc);
}

#[cfg(feature = "qacro")]
#[test]
fn qacro_needs_nothing_is_armable_and_takes_off_on_the_throttle() {
    let mut b = Bench::new();
    b.gps = false;
    b.rc = Some(1000);
    b.run(4.0);
    // No position: QACRO, like QSTABILIZE, needs only the attitude.
    b.ap.vehicle_mut().request_mode(b.t, FlightMode::QAcro).unwrap();
    assert!(b.ap.vehicle_mut().request_arm(b.t, false).is_ok(), "armable (ArduPlane)");
    b.run(1.0);
    assert_eq!(b.ap.vehicle().landed_state(), LandedState::OnGround, "throttle low: idle");
    b.rc = Some(1600);
    b.run(0.1);
    assert_ne!(b.ap.vehicle().landed_state(), LandedState::OnGround, "the pilot's take-off");
    assert_eq!(b.ap.vehicle().vtol_state(), VtolState::Mc);
}
