//! A scripted ground station (the test kit's) against the real `Autopilot` (vehicle,
//! parameters, storage), on the core's own deadlines, through MAVLink bytes only: what a
//! shell sees. The replies are checked as the independent `mavlink` crate decodes them.

use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::mavlink::consts::{cmd, mission_result as mr, result};
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::params::{self, Params, COUNT};
use pacflyer_autopilot::storage::RamStorage;
use pacflyer_autopilot::time::Micros;
use pacflyer_testkit::station::independent as ind;
use pacflyer_testkit::{payloads, Frame, Station};

type Store = RamStorage<4096>;
type Gs = Station<Autopilot<Store>>;

/// A core booted from `storage` at t = 0 and its ground station.
fn boot(storage: Store) -> Gs {
    Station::new(Autopilot::new(storage, Micros(0)), Micros(0))
}

/// The same storage in a new core (a power cycle).
fn restart(gs: Gs) -> Gs {
    let bytes = gs.target.storage().bytes;
    boot(RamStorage { bytes })
}

/// The independent decodes of `frames`.
fn ind(frames: &[Frame]) -> Vec<ind::MavMessage> {
    frames.iter().filter_map(|f| f.independent.clone()).collect()
}

/// COMMAND_LONG, then the independent decodes of what came back within 30 ms.
fn command(gs: &mut Gs, command: u16, p: [f32; 7]) -> Vec<ind::MavMessage> {
    gs.send(pacflyer_autopilot::mavlink::command_long((1, 1), command, &p));
    ind(&gs.run_frames(30))
}

fn acked(msgs: &[ind::MavMessage], command: u16, want: u8) -> bool {
    msgs.iter().any(|m| {
        matches!(m, ind::MavMessage::COMMAND_ACK(c)
            if c.command as u16 == command && c.result as u8 == want)
    })
}

fn texts(msgs: &[ind::MavMessage]) -> Vec<String> {
    payloads!(msgs, ind::MavMessage::STATUSTEXT)
        .iter()
        .map(|t| t.text.to_str().unwrap_or("").to_string())
        .collect()
}

fn name16(s: &str) -> mavlink_core::types::CharArray<16> {
    let mut b = [0u8; 16];
    b[..s.len()].copy_from_slice(s.as_bytes());
    mavlink_core::types::CharArray::new(b)
}

#[test]
fn heartbeat_sys_status_and_arm_refusal() {
    let mut gs = boot(Store::new());
    let msgs = ind(&gs.run_frames(2500));
    let hb = payloads!(msgs, ind::MavMessage::HEARTBEAT).first().cloned().expect("heartbeat");
    assert_eq!(
        (hb.mavtype, hb.autopilot),
        (ind::MavType::MAV_TYPE_VTOL_TILTROTOR, ind::MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA)
    );
    assert!(hb.base_mode.contains(ind::MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED));
    assert!(!hb.base_mode.contains(ind::MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED), "disarmed");
    let ss = payloads!(msgs, ind::MavMessage::SYS_STATUS).first().cloned().expect("SYS_STATUS");
    let prearm = ind::MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK;
    assert!(ss.onboard_control_sensors_present.contains(prearm));
    assert!(!ss.onboard_control_sensors_health.contains(prearm), "no sensors: pre-arm fails");
    // Arming without sensors fails with the pre-arm reasons as STATUSTEXT.
    let a = command(&mut gs, cmd::COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(acked(&a, cmd::COMPONENT_ARM_DISARM, result::FAILED));
    assert!(texts(&a).iter().any(|t| t.starts_with("PreArm: ")), "{:?}", texts(&a));
    // An unknown command is UNSUPPORTED (the common dialect has no name for 4242, so this
    // ACK is read with the core's decoder).
    gs.send(pacflyer_autopilot::mavlink::command_long((1, 1), 4242, &[0.0; 7]));
    let a = gs.run(30);
    assert!(a.iter().any(|m| matches!(m, MavMessage::COMMAND_ACK(c)
        if c.command == 4242 && c.result == result::UNSUPPORTED)));
}

#[test]
fn parameters_list_set_and_survive_restart() {
    let mut gs = boot(Store::new());
    gs.send(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 0,
    }));
    let pv = payloads!(ind(&gs.run_frames(3000)), ind::MavMessage::PARAM_VALUE);
    assert_eq!(pv.len(), COUNT);
    assert!(pv.iter().all(|p| p.param_count as usize == COUNT));
    // Set the last parameter to a value inside its range, not its default.
    let i = COUNT - 1;
    let def = params::def(i).unwrap();
    let value = if def.default < def.max { def.max } else { def.min };
    gs.send(MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: 1,
        target_component: 1,
        param_id: name16(def.name.as_str()),
        param_type: 9,
    }));
    let a = ind(&gs.run_frames(30));
    assert!(a.iter().any(|m| matches!(m, ind::MavMessage::PARAM_VALUE(p)
        if p.param_index as usize == i && p.param_value == value)));
    let mut gs = restart(gs);
    assert_eq!(gs.target.params().get_index(i), Some(value));
    gs.send(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: name16(def.name.as_str()),
    }));
    let a = ind(&gs.run_frames(30));
    assert!(a.iter().any(|m| matches!(m, ind::MavMessage::PARAM_VALUE(p)
        if p.param_value == value && p.param_id.to_str().unwrap_or("") == def.name.as_str())));
    let _ = Params::storage_size();
}

#[test]
fn mission_survives_restart() {
    let mut gs = boot(Store::new());
    let items: Vec<MISSION_ITEM_INT_DATA> = (0..4u16)
        .map(|seq| MISSION_ITEM_INT_DATA {
            param1: 0.0,
            param2: 2.0,
            param3: 0.0,
            param4: 0.0,
            x: 473_977_420 + seq as i32 * 500,
            y: 85_455_940,
            z: 20.0,
            seq,
            command: if seq == 1 { cmd::NAV_VTOL_TAKEOFF } else { cmd::NAV_WAYPOINT },
            target_system: 1,
            target_component: 1,
            frame: 3,
            current: 0,
            autocontinue: 1,
            mission_type: 0,
        })
        .collect();
    gs.send(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 4,
        target_system: 1,
        target_component: 1,
        mission_type: 0,
        opaque_id: 0,
    }));
    let mut done = false;
    for _ in 0..6 {
        for m in ind(&gs.run_frames(20)) {
            match m {
                ind::MavMessage::MISSION_REQUEST_INT(r) => {
                    gs.send(MavMessage::MISSION_ITEM_INT(items[r.seq as usize].clone()))
                }
                ind::MavMessage::MISSION_ACK(a) => {
                    assert_eq!(a.mavtype as u8, mr::ACCEPTED);
                    done = true;
                }
                _ => {}
            }
        }
    }
    assert!(done);
    let mut gs = restart(gs);
    assert_eq!(gs.target.mission().count(), 4);
    gs.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq: 3,
        target_system: 1,
        target_component: 1,
        mission_type: 0,
    }));
    let got = payloads!(ind(&gs.run_frames(30)), ind::MavMessage::MISSION_ITEM_INT).remove(0);
    assert_eq!(
        (got.x, got.y, got.z, got.command as u16),
        (items[3].x, items[3].y, 20.0, cmd::NAV_WAYPOINT)
    );
}

/// The battery path inside the core: samples through `Autopilot::handle_battery`, the
/// failsafe in the medium task while armed, its text, the CRITICAL state, and the ground view.
#[test]
fn battery_samples_failsafe_and_reports() {
    use pacflyer_autopilot::sensors::{BatterySample, BATTERY_MAX_CELLS};
    let mut gs = boot(Store::new());
    let i = Params::find("BATT_LOW_VOLT").unwrap();
    gs.target.set_param(Params::find("BATT_LOW_TIMER").unwrap(), 1.0).unwrap();
    let mut sample =
        BatterySample { voltage_v: 16.0, current_a: Some(20.0), cells_mv: [0; BATTERY_MAX_CELLS] };
    sample.cells_mv[..4].fill(4000);
    // A sample every 100 ms, as the shells read the pack.
    let feed = |gs: &mut Gs, ms: u64| {
        let mut out = Vec::new();
        for _ in 0..ms / 100 {
            let now = gs.now;
            gs.target.handle_battery(now, &sample);
            out.extend(ind(&gs.run_frames(100)));
        }
        out
    };
    let out = feed(&mut gs, 1200);
    let ss = payloads!(out, ind::MavMessage::SYS_STATUS).pop().unwrap();
    assert!(ss
        .onboard_control_sensors_health
        .contains(ind::MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY));
    assert_eq!((ss.voltage_battery, ss.current_battery), (16_000, 2000));
    // Armed (forced: no sensors here), the pack "below" BATT_LOW_VOLT: after the 1 s timer the
    // failsafe fires once.
    let a = command(&mut gs, cmd::COMPONENT_ARM_DISARM, [1.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(acked(&a, cmd::COMPONENT_ARM_DISARM, result::ACCEPTED));
    gs.target.set_param(i, 16.5).unwrap();
    let out = feed(&mut gs, 2500);
    let said = texts(&out);
    let low: Vec<_> =
        said.iter().filter(|t| t.starts_with("Battery 1 is low 16.00V used ")).collect();
    assert_eq!(low.len(), 1, "{said:?}");
    let hb = payloads!(out, ind::MavMessage::HEARTBEAT).pop();
    assert_eq!(hb.unwrap().system_status, ind::MavState::MAV_STATE_CRITICAL);
    let b = payloads!(out, ind::MavMessage::BATTERY_STATUS).pop().unwrap();
    assert_eq!(b.charge_state, ind::MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_LOW);
    // 20 A for about 3.7 s: about 20 mAh.
    assert!((15..=25).contains(&b.current_consumed), "{}", b.current_consumed);
    // Disarmed, the latched failsafe refuses arming.
    let _ = command(&mut gs, cmd::COMPONENT_ARM_DISARM, [0.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let a = command(&mut gs, cmd::COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(texts(&a).iter().any(|t| t == "PreArm: Battery failsafe"), "{:?}", texts(&a));
}

/// The one-position accelerometer calibration (PREFLIGHT_CALIBRATION param5 4): an IMU whose
/// accelerometer reads (0.4, -0.3, 0.6) m/s^2 beyond gravity, level and still, gets those
/// offsets as INS_ACCOFFS_* (saved: they survive a restart), and the attitude estimate then
/// reads level where it read about 1.9 deg of roll and 2.5 of pitch. Refused while the board is
/// moved, with the reason as STATUSTEXT; the other calibrations are UNSUPPORTED.
#[test]
fn level_accelerometer_calibration_finds_the_offsets_and_saves_them() {
    use pacflyer_autopilot::sensors::{ImuSample, MagSample};
    let mut gs = boot(Store::new());
    let offsets = [0.4f32, -0.3, 0.6];
    let g = pacflyer_autopilot::math::GRAVITY_M_S2;
    // 1 kHz samples, a little noise so the core does not take the IMU for a stuck one.
    let feed = |gs: &mut Gs, ms: u64, rate_x: f32| {
        let mut out = Vec::new();
        for k in 0..ms {
            let now = gs.now;
            let n = if k % 2 == 0 { 0.002 } else { -0.002 };
            let accel_m_s2 = [offsets[0] + n, offsets[1], offsets[2] - g];
            gs.target
                .handle_imu(now, &ImuSample { accel_m_s2, gyro_rad_s: [rate_x + n, 0.0, 0.0] });
            if k % 10 == 0 {
                gs.target.handle_mag(now, &MagSample { field_gauss: [0.21, 0.0, 0.43] });
            }
            out.extend(ind(&gs.run_frames(1)));
        }
        out
    };
    let calibrate = [0.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0];
    let roll_pitch = |msgs: &[ind::MavMessage]| {
        let a = payloads!(msgs, ind::MavMessage::ATTITUDE).pop().expect("ATTITUDE");
        (a.roll.to_degrees(), a.pitch.to_degrees())
    };
    let before = roll_pitch(&feed(&mut gs, 4000, 0.0));
    assert!(before.0.abs() > 1.5 && before.1.abs() > 2.0, "uncalibrated {before:?}");
    let a = command(&mut gs, cmd::PREFLIGHT_CALIBRATION, calibrate);
    assert!(acked(&a, cmd::PREFLIGHT_CALIBRATION, result::ACCEPTED), "{a:?}");
    assert!(texts(&a).contains(&"Accel calibration: offsets saved".to_string()), "{a:?}");
    let p = gs.target.params();
    for (name, want) in ["INS_ACCOFFS_X", "INS_ACCOFFS_Y", "INS_ACCOFFS_Z"].iter().zip(offsets) {
        let got = p.get_index(Params::find(name).unwrap()).unwrap();
        assert!((got - want).abs() < 0.01, "{name} {got}");
    }
    let after = roll_pitch(&feed(&mut gs, 8000, 0.0));
    assert!(after.0.abs() < 0.2 && after.1.abs() < 0.2, "calibrated {after:?}");
    let gs = restart(gs);
    let got = gs.target.params().get_index(Params::find("INS_ACCOFFS_Z").unwrap()).unwrap();
    assert!((got - offsets[2]).abs() < 0.01, "after restart {got}");
    // Still for 4 s, then turned (0.2 rad/s) for half a second: not still any more.
    let mut gs = gs;
    let _ = feed(&mut gs, 4000, 0.0);
    let _ = feed(&mut gs, 500, 0.2);
    let a = command(&mut gs, cmd::PREFLIGHT_CALIBRATION, calibrate);
    assert!(acked(&a, cmd::PREFLIGHT_CALIBRATION, result::TEMPORARILY_REJECTED), "{a:?}");
    assert!(texts(&a).contains(&"Accel calibration: hold level and still".to_string()));
    // The compass (param2), radio (param4), temperature (param5 3) forms are not built, and
    // a command that also asks for one of them is refused whole.
    for p in [
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0],
        [1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
        [0.0; 7],
    ] {
        let a = command(&mut gs, cmd::PREFLIGHT_CALIBRATION, p);
        assert!(acked(&a, cmd::PREFLIGHT_CALIBRATION, result::UNSUPPORTED), "{p:?}: {a:?}");
    }
}

/// The gyro calibration (PREFLIGHT_CALIBRATION param1 1) and the board-level trim (param5 2)
/// on a board mounted 3 deg rolled and 2 deg pitched in a level airframe whose gyro reads a
/// bias of (0.02, -0.015, 0.03) rad/s: afterwards the ATTITUDE rates read zero at rest at once
/// (the filter's own learning takes minutes), AHRS_TRIM_X/Y are the mounting angles (saved),
/// and the attitude reads level; refused armed and while moved, with the old values kept.
#[test]
fn gyro_calibration_and_board_level_trim() {
    use pacflyer_autopilot::sensors::{ImuSample, MagSample};
    let mut gs = boot(Store::new());
    let g = pacflyer_autopilot::math::GRAVITY_M_S2;
    let (roll, pitch) = (3f32.to_radians(), 2f32.to_radians());
    let bias = [0.02f32, -0.015, 0.03];
    let feed = |gs: &mut Gs, ms: u64, turn: f32| {
        let mut out = Vec::new();
        for k in 0..ms {
            let now = gs.now;
            let n = if k % 2 == 0 { 0.002 } else { -0.002 };
            let accel_m_s2 =
                [g * pitch.sin() + n, -g * roll.sin() * pitch.cos(), -g * roll.cos() * pitch.cos()];
            let gyro_rad_s = [bias[0] + n + turn, bias[1], bias[2]];
            gs.target.handle_imu(now, &ImuSample { accel_m_s2, gyro_rad_s });
            if k % 10 == 0 {
                gs.target.handle_mag(now, &MagSample { field_gauss: [0.21, 0.0, 0.43] });
            }
            out.extend(ind(&gs.run_frames(1)));
        }
        out
    };
    let attitude = |msgs: &[ind::MavMessage]| {
        payloads!(msgs, ind::MavMessage::ATTITUDE).pop().expect("ATTITUDE")
    };
    let param = |gs: &Gs, name: &str| gs.target.params().get_index(Params::find(name).unwrap());
    let before = attitude(&feed(&mut gs, 4000, 0.0));
    assert!(before.rollspeed.abs() > 0.01 && before.yawspeed.abs() > 0.01, "{before:?}");
    let a = command(&mut gs, cmd::PREFLIGHT_CALIBRATION, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(acked(&a, cmd::PREFLIGHT_CALIBRATION, result::ACCEPTED), "{a:?}");
    assert!(texts(&a).contains(&"Gyro calibration: bias set".to_string()), "{a:?}");
    let after = attitude(&feed(&mut gs, 500, 0.0));
    for r in [after.rollspeed, after.pitchspeed, after.yawspeed] {
        assert!(r.abs() < 0.003, "rates after the gyro calibration {after:?}");
    }
    // The board's tilt reads as the attitude until trimmed.
    let before = attitude(&feed(&mut gs, 3500, 0.0));
    assert!((before.roll - roll).abs() < 0.01 && (before.pitch - pitch).abs() < 0.01);
    let a = command(&mut gs, cmd::PREFLIGHT_CALIBRATION, [0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0]);
    assert!(acked(&a, cmd::PREFLIGHT_CALIBRATION, result::ACCEPTED), "{a:?}");
    assert!(texts(&a).contains(&"Trim: AHRS_TRIM saved".to_string()), "{a:?}");
    let (tx, ty) = (param(&gs, "AHRS_TRIM_X").unwrap(), param(&gs, "AHRS_TRIM_Y").unwrap());
    assert!((tx - roll).abs() < 0.002 && (ty - pitch).abs() < 0.002, "trim {tx} {ty}");
    let after = attitude(&feed(&mut gs, 500, 0.0));
    // Within the filter's own settling (the untrimmed attitude was within 0.01 of the tilt).
    assert!(after.roll.abs() < 0.01 && after.pitch.abs() < 0.01, "trimmed {after:?}");
    let gs = restart(gs);
    assert!((param(&gs, "AHRS_TRIM_X").unwrap() - roll).abs() < 0.002, "after restart");
    // Turned for half a second: both refused, the trim kept.
    let mut gs = gs;
    let _ = feed(&mut gs, 4000, 0.0);
    let _ = feed(&mut gs, 500, 0.3);
    for (p, text) in [
        ([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], "Gyro calibration: hold still"),
        ([0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0], "Accel calibration: hold level and still"),
    ] {
        let a = command(&mut gs, cmd::PREFLIGHT_CALIBRATION, p);
        assert!(acked(&a, cmd::PREFLIGHT_CALIBRATION, result::TEMPORARILY_REJECTED), "{a:?}");
        assert!(texts(&a).contains(&text.to_string()), "{a:?}");
    }
    assert!((param(&gs, "AHRS_TRIM_X").unwrap() - roll).abs() < 0.002, "kept");
}

/// The six-position calibration (PREFLIGHT_CALIBRATION param5 1) as Mission Planner runs it,
/// in MAVLink bytes: the vehicle asks for each position with COMMAND_LONG
/// ACCELCAL_VEHICLE_POS, the ground station answers with the same command once the IMU reads
/// the position (another position's answer is FAILED); the offsets and scale factors of an
/// accelerometer with a bias and a scale error per axis come out as INS_ACCOFFS_* and
/// INS_ACCSCAL_*, saved, the level position's tilt as AHRS_TRIM_X/Y, with "Calibration
/// successful" and ACCELCAL_VEHICLE_POS 16777215.
#[test]
fn six_position_accelerometer_calibration() {
    use pacflyer_autopilot::math::{Quat, Vec3};
    use pacflyer_autopilot::sensors::{ImuSample, MagSample};
    let mut gs = boot(Store::new());
    let g = pacflyer_autopilot::math::GRAVITY_M_S2;
    let (bias, scale) = ([0.3f32, -0.2, 0.5], [1.02f32, 0.97, 1.03]);
    let d90 = core::f32::consts::FRAC_PI_2;
    // Level as the airframe sits: the board 1.7 deg rolled, 1.1 deg pitched down.
    let (roll, pitch) = (0.03f32, -0.02f32);
    let poses = [(roll, pitch), (-d90, 0.0), (d90, 0.0), (0.0, -d90), (0.0, d90), (2.0 * d90, 0.0)];
    let feed = |gs: &mut Gs, ms: u64, pose: (f32, f32)| {
        let f = Quat::from_euler(pose.0, pose.1, 0.0).rotate_inv(Vec3::new(0.0, 0.0, -g));
        let mut out = Vec::new();
        for k in 0..ms {
            let now = gs.now;
            let n = if k % 2 == 0 { 0.002 } else { -0.002 };
            let f = f.to_array();
            let accel_m_s2: [f32; 3] = core::array::from_fn(|i| f[i] * scale[i] + bias[i] + n);
            gs.target.handle_imu(now, &ImuSample { accel_m_s2, gyro_rad_s: [n, 0.0, 0.0] });
            if k % 10 == 0 {
                gs.target.handle_mag(now, &MagSample { field_gauss: [0.21, 0.0, 0.43] });
            }
            out.extend(ind(&gs.run_frames(1)));
        }
        out
    };
    let asked = |msgs: &[ind::MavMessage]| -> Vec<u32> {
        payloads!(msgs, ind::MavMessage::COMMAND_LONG)
            .iter()
            .filter(|c| c.command as u16 == cmd::ACCELCAL_VEHICLE_POS)
            .map(|c| c.param1 as u32)
            .collect()
    };
    let _ = feed(&mut gs, 3000, poses[0]);
    let a = command(&mut gs, cmd::PREFLIGHT_CALIBRATION, [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    assert!(acked(&a, cmd::PREFLIGHT_CALIBRATION, result::ACCEPTED), "{a:?}");
    let mut seen = a;
    for (i, &pose) in poses.iter().enumerate() {
        let pos = i as f32 + 1.0;
        seen.extend(feed(&mut gs, 1500, pose));
        assert!(asked(&seen).contains(&(i as u32 + 1)), "position {pos} asked: {:?}", asked(&seen));
        let p = |x: f32| [x, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let a = command(&mut gs, cmd::ACCELCAL_VEHICLE_POS, p(pos + 1.0));
        assert!(acked(&a, cmd::ACCELCAL_VEHICLE_POS, result::FAILED), "{a:?}");
        let a = command(&mut gs, cmd::ACCELCAL_VEHICLE_POS, p(pos));
        assert!(acked(&a, cmd::ACCELCAL_VEHICLE_POS, result::ACCEPTED), "{a:?}");
        seen = feed(&mut gs, 3500, pose);
    }
    seen.extend(feed(&mut gs, 1500, poses[0]));
    assert!(texts(&seen).contains(&"Calibration successful".to_string()), "{:?}", texts(&seen));
    assert!(asked(&seen).contains(&16_777_215), "{:?}", asked(&seen));
    let param = |gs: &Gs, name: &str| gs.target.params().get_index(Params::find(name).unwrap());
    for (i, axis) in ["X", "Y", "Z"].iter().enumerate() {
        let o = param(&gs, &format!("INS_ACCOFFS_{axis}")).unwrap();
        let s = param(&gs, &format!("INS_ACCSCAL_{axis}")).unwrap();
        assert!((o - bias[i]).abs() < 0.005 && (s - 1.0 / scale[i]).abs() < 5e-4, "{axis} {o} {s}");
    }
    // The level position's attitude is the trim, as with ArduPilot's INS_TRIM_OPTION 1.
    let (tx, ty) = (param(&gs, "AHRS_TRIM_X").unwrap(), param(&gs, "AHRS_TRIM_Y").unwrap());
    assert!((tx - roll).abs() < 1e-3 && (ty - pitch).abs() < 1e-3, "trim {tx} {ty}");
    let gs = restart(gs);
    let s = param(&gs, "INS_ACCSCAL_Z").unwrap();
    assert!((s - 1.0 / scale[2]).abs() < 5e-4, "after restart {s}");
}
