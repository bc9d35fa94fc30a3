//! A scripted ground station against the real `Autopilot` (vehicle, parameters, storage), on a
//! virtual clock, through MAVLink bytes only: what a shell sees.

use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::mavlink::consts::{cmd, mission_result as mr, result};
use pacflyer_autopilot::mavlink::frame::{serialize, FrameParser};
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::params::{self, Params, COUNT};
use pacflyer_autopilot::storage::RamStorage;
use pacflyer_autopilot::time::Micros;

type Store = RamStorage<4096>;

struct Gs {
    ap: Autopilot<Store>,
    now: Micros,
    seq: u8,
    rx: FrameParser,
}

impl Gs {
    fn new(storage: Store) -> Self {
        Gs {
            ap: Autopilot::new(storage, Micros(0)),
            now: Micros(0),
            seq: 0,
            rx: FrameParser::new(),
        }
    }

    fn send(&mut self, msg: MavMessage) {
        let mut buf = [0u8; 300];
        let n = serialize(self.seq, 255, 190, &msg, &mut buf).unwrap();
        self.seq = self.seq.wrapping_add(1);
        self.ap.handle_link_bytes(self.now, 0, &buf[..n]);
    }

    /// Runs the core at 100 Hz for `ms`, returning what link 0 sent.
    fn run(&mut self, ms: u64) -> Vec<MavMessage> {
        let mut out = Vec::new();
        let end = self.now.plus_us(ms * 1000);
        while self.now < end {
            self.ap.update(self.now);
            let mut buf = [0u8; 300];
            while let Some(n) = self.ap.poll_link_bytes(0, &mut buf) {
                let mut bytes = &buf[..n];
                while let Some((_, m)) = self.rx.parse(&mut bytes) {
                    out.push(m);
                }
            }
            self.now = self.now.plus_us(10_000);
        }
        out
    }

    fn command(&mut self, command: u16, p: [f32; 7]) -> Vec<MavMessage> {
        self.send(pacflyer_autopilot::mavlink::command_long((1, 1), command, &p));
        self.run(30)
    }

    fn restart(self) -> Gs {
        let bytes = self.ap.storage().bytes;
        Gs::new(RamStorage { bytes })
    }
}

fn name16(s: &str) -> mavlink_core::types::CharArray<16> {
    let mut b = [0u8; 16];
    b[..s.len()].copy_from_slice(s.as_bytes());
    mavlink_core::types::CharArray::new(b)
}

#[test]
fn heartbeat_sys_status_and_arm_refusal() {
    let mut gs = Gs::new(Store::new());
    let msgs = gs.run(2500);
    let hb = msgs
        .iter()
        .find_map(|m| match m {
            MavMessage::HEARTBEAT(h) => Some(h.clone()),
            _ => None,
        })
        .expect("heartbeat");
    assert_eq!((hb.mavtype, hb.autopilot), (21, 3));
    assert_eq!(hb.base_mode & 0x81, 0x01, "custom mode enabled, disarmed");
    let ss = msgs
        .iter()
        .find_map(|m| match m {
            MavMessage::SYS_STATUS(s) => Some(s.clone()),
            _ => None,
        })
        .expect("SYS_STATUS");
    let prearm = pacflyer_autopilot::mavlink::consts::sensor::PREARM_CHECK;
    assert_ne!(ss.onboard_control_sensors_present & prearm, 0);
    assert_eq!(ss.onboard_control_sensors_health & prearm, 0, "no sensors: pre-arm fails");
    // Arming without sensors fails with the pre-arm reasons as STATUSTEXT.
    let a = gs.command(cmd::COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(a.iter().any(|m| matches!(m, MavMessage::COMMAND_ACK(c)
        if c.command == 400 && c.result == result::FAILED)));
    assert!(a.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
        if t.text.to_str().unwrap().starts_with("PreArm: "))));
    // An unknown command is UNSUPPORTED, a cruise mode this build does not fly too.
    let a = gs.command(4242, [0.0; 7]);
    assert!(a.iter().any(|m| matches!(m, MavMessage::COMMAND_ACK(c)
        if c.command == 4242 && c.result == result::UNSUPPORTED)));
}

#[test]
fn parameters_list_set_and_survive_restart() {
    let mut gs = Gs::new(Store::new());
    gs.send(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 0,
    }));
    let pv: Vec<_> = gs
        .run(3000)
        .into_iter()
        .filter_map(|m| match m {
            MavMessage::PARAM_VALUE(p) => Some(p),
            _ => None,
        })
        .collect();
    assert_eq!(pv.len(), COUNT);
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
    let a = gs.run(30);
    assert!(a.iter().any(|m| matches!(m, MavMessage::PARAM_VALUE(p)
        if p.param_index as usize == i && p.param_value == value)));
    let mut gs = gs.restart();
    assert_eq!(gs.ap.params().get_index(i), Some(value));
    gs.send(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: name16(def.name.as_str()),
    }));
    let a = gs.run(30);
    assert!(a.iter().any(|m| matches!(m, MavMessage::PARAM_VALUE(p) if p.param_value == value)));
    let _ = Params::storage_size();
}

#[test]
fn mission_survives_restart() {
    let mut gs = Gs::new(Store::new());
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
        for m in gs.run(20) {
            match m {
                MavMessage::MISSION_REQUEST_INT(r) => {
                    gs.send(MavMessage::MISSION_ITEM_INT(items[r.seq as usize].clone()))
                }
                MavMessage::MISSION_ACK(a) => {
                    assert_eq!(a.mavtype, mr::ACCEPTED);
                    done = true;
                }
                _ => {}
            }
        }
    }
    assert!(done);
    let mut gs = gs.restart();
    assert_eq!(gs.ap.mission().count(), 4);
    gs.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq: 3,
        target_system: 1,
        target_component: 1,
        mission_type: 0,
    }));
    let got = gs
        .run(30)
        .into_iter()
        .find_map(|m| match m {
            MavMessage::MISSION_ITEM_INT(i) => Some(i),
            _ => None,
        })
        .unwrap();
    assert_eq!((got.x, got.y, got.z, got.command), (items[3].x, items[3].y, 20.0, 16));
}

/// The battery path inside the core: samples through `Autopilot::handle_battery`, the
/// failsafe in the medium task while armed, its text, the CRITICAL state, and the ground view.
#[test]
fn battery_samples_failsafe_and_reports() {
    use pacflyer_autopilot::mavlink::consts::{mav_state, sensor};
    use pacflyer_autopilot::sensors::{BatterySample, BATTERY_MAX_CELLS};
    let mut gs = Gs::new(Store::new());
    let i = Params::find("BATT_LOW_VOLT").unwrap();
    gs.ap.set_param(Params::find("BATT_LOW_TIMER").unwrap(), 1.0).unwrap();
    let mut sample =
        BatterySample { voltage_v: 16.0, current_a: Some(20.0), cells_mv: [0; BATTERY_MAX_CELLS] };
    sample.cells_mv[..4].fill(4000);
    let feed = |gs: &mut Gs, ms: u64| {
        let mut out = Vec::new();
        for _ in 0..ms / 100 {
            gs.ap.handle_battery(gs.now, &sample);
            out.extend(gs.run(100));
        }
        out
    };
    let out = feed(&mut gs, 1200);
    let ss = out.iter().rev().find_map(|m| match m {
        MavMessage::SYS_STATUS(s) => Some(s.clone()),
        _ => None,
    });
    let ss = ss.unwrap();
    assert_ne!(ss.onboard_control_sensors_health & sensor::BATTERY, 0);
    assert_eq!((ss.voltage_battery, ss.current_battery), (16_000, 2000));
    // Armed (forced: no sensors here), the pack "below" BATT_LOW_VOLT: after the 1 s timer the
    // failsafe fires once.
    let a = gs.command(cmd::COMPONENT_ARM_DISARM, [1.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(a
        .iter()
        .any(|m| matches!(m, MavMessage::COMMAND_ACK(c) if c.result == result::ACCEPTED)));
    gs.ap.set_param(i, 16.5).unwrap();
    let out = feed(&mut gs, 2500);
    let texts: Vec<String> = out
        .iter()
        .filter_map(|m| match m {
            MavMessage::STATUSTEXT(t) => Some(t.text.to_str().unwrap().to_string()),
            _ => None,
        })
        .collect();
    let low: Vec<_> =
        texts.iter().filter(|t| t.starts_with("Battery 1 is low 16.00V used ")).collect();
    assert_eq!(low.len(), 1, "{texts:?}");
    let hb = out.iter().rev().find_map(|m| match m {
        MavMessage::HEARTBEAT(h) => Some(h.clone()),
        _ => None,
    });
    assert_eq!(hb.unwrap().system_status, mav_state::CRITICAL);
    let b = out.iter().rev().find_map(|m| match m {
        MavMessage::BATTERY_STATUS(b) => Some(b.clone()),
        _ => None,
    });
    let b = b.unwrap();
    assert_eq!(b.charge_state, 2, "MAV_BATTERY_CHARGE_STATE_LOW");
    // 20 A for about 3.7 s: about 20 mAh.
    assert!((15..=25).contains(&b.current_consumed), "{}", b.current_consumed);
    // Disarmed, the latched failsafe refuses arming.
    let _ = gs.command(cmd::COMPONENT_ARM_DISARM, [0.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let a = gs.command(cmd::COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(a.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
        if t.text.to_str().unwrap() == "PreArm: Battery failsafe")));
}
