//! The seed corpus, generated: real frames and operation lists that reach deep into each
//! target (a whole mission upload, a signed link, parameter sets and a restart). Written to
//! `fuzz/corpus/TARGET/` by `cargo run -p pacflyer-fuzz --bin fuzz-seeds`; the replay test
//! runs both, the committed files and these.

use mavlink_core::types::CharArray;
use mavlink_core::{MavlinkVersion, Message};
use pacflyer_autopilot::mavlink::frame::{serialize, sign, Version};
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::mavlink::MIN_SERIALIZE_BUF;
use pacflyer_autopilot::mission_item::MissionItem;
use pacflyer_autopilot::params::Params;

use crate::mission_upload::{self, HOME_E7};
use crate::{links, param_set, wire, OpWriter};

/// Seeds of target `name`: (file name, bytes).
pub fn seeds(name: &str) -> Vec<(String, Vec<u8>)> {
    let named = |v: Vec<(&str, Vec<u8>)>| v.into_iter().map(|(n, b)| (n.to_string(), b)).collect();
    match name {
        "frame" => named(frame()),
        "links" => named(links()),
        "mission_upload" => named(mission_upload()),
        "param_set" => named(param_set()),
        "mission_file" => named(mission_file()),
        "plant_controls" => named(plant_controls()),
        _ => Vec::new(),
    }
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: 6,
        autopilot: 8,
        base_mode: 192,
        system_status: 4,
        mavlink_version: 3,
    })
}

fn param_set_msg(name: &str, value: f32) -> MavMessage {
    let i = Params::find(name).expect("a parameter");
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: 1,
        target_component: 1,
        param_id: CharArray::new(pacflyer_autopilot::params::def(i).expect("known").name.wire()),
        param_type: 9,
    })
}

fn mission_item_int(seq: u16, command: u16, frame: u8, z: f32) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        seq,
        command,
        frame,
        x: HOME_E7.0 + seq as i32 * 1000,
        y: HOME_E7.1,
        z,
        target_system: 1,
        target_component: 1,
        autocontinue: 1,
        ..MISSION_ITEM_INT_DATA::DEFAULT
    })
}

fn v2(msg: &MavMessage, seq: u8) -> Vec<u8> {
    wire::frame(msg, seq, wire::STATIONS[0])
}

fn frame() -> Vec<(&'static str, Vec<u8>)> {
    let mut out = [0u8; MIN_SERIALIZE_BUF];
    let n = serialize(Version::V1, 5, 255, 190, &heartbeat(), &mut out).expect("room");
    let v1 = out[..n].to_vec();
    let n = serialize(Version::V2, 6, 255, 190, &heartbeat(), &mut out).expect("room");
    let n = sign(&mut out, n, &crate::frame::KEY, 2, 1_234_567).expect("room");
    let signed = out[..n].to_vec();
    let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 3,
        target_system: 1,
        target_component: 1,
        ..MISSION_COUNT_DATA::DEFAULT
    });
    let mut stream = b"\x00junk\xfd\x09".to_vec();
    stream.extend(v2(&heartbeat(), 1));
    stream.extend(v2(&param_set_msg("SYSID_MYGCS", 250.0), 2));
    stream.extend(&signed);
    vec![
        ("heartbeat-v2", v2(&heartbeat(), 0)),
        ("heartbeat-v1", v1),
        ("param-set", v2(&param_set_msg("BATT_LOW_TIMER", 7.0), 1)),
        ("mission-count", v2(&count, 2)),
        ("mission-item-int", v2(&mission_item_int(1, 16, 3, 25.0), 3)),
        ("heartbeat-signed", signed),
        ("stream-with-junk", stream),
    ]
}

/// A links MESSAGE (or SIGNED) operation carrying `msg`.
fn message_op(w: &mut OpWriter, tag: u8, link: u8, msg: &MavMessage) {
    let id = msg.message_id();
    let i = wire::IDS.iter().position(|&x| x == id).expect("in the set");
    let mut payload = [0u8; 255];
    let n = msg.ser(MavlinkVersion::V2, &mut payload);
    w.u8(tag).u8(link).u8(0).u8(i as u8).u8(1).blob(&payload[..n]);
}

fn links() -> Vec<(&'static str, Vec<u8>)> {
    use links::op;
    let mut a = OpWriter::default();
    message_op(&mut a, op::MESSAGE, 0, &heartbeat());
    let list = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    });
    message_op(&mut a, op::MESSAGE, 1, &list);
    for _ in 0..3 {
        a.u8(op::TICK).u8(0).u16(1000);
    }
    a.u8(op::DRAIN).u8(0);
    message_op(&mut a, op::MESSAGE, 2, &heartbeat());
    a.u8(op::BYTES).u8(3).blob(&[0xfd, 0x09, 0x00, 0x00, 0x00, 0xff]);
    let mut b = OpWriter::default();
    b.u8(op::SETUP_SIGNING).u8(0).u32(1000);
    let arm = pacflyer_autopilot::mavlink::command_long(
        (1, 1),
        400,
        &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    message_op(&mut b, op::SIGNED, 0, &arm);
    b.u8(1);
    message_op(&mut b, op::MESSAGE, 1, &arm);
    b.u8(op::TICK).u8(0).u16(2000);
    message_op(&mut b, op::BROKEN, 0, &heartbeat());
    b.u8(5).u8(0);
    vec![("params-and-streams", a.bytes), ("signed-link", b.bytes)]
}

/// A mission_upload item (the layout of `mission_upload::item`).
fn item(w: &mut OpWriter, it: &MissionItem) {
    let c = mission_upload::COMMANDS.iter().position(|&c| c == it.command);
    match c {
        Some(c) => w.u8(c as u8),
        None => w.u8(255).u16(it.command),
    };
    let f = mission_upload::FRAMES.iter().position(|&f| f == it.frame);
    w.u8(f.map_or(it.frame.max(4), |f| f as u8));
    w.u8(0).i32(it.x).u8(0).i32(it.y);
    w.f32(it.z).f32(it.param1).f32(it.param2).f32(it.param3).f32(it.param4);
    w.u8(it.current as u8).u8(it.autocontinue as u8);
}

fn upload_items() -> Vec<MissionItem> {
    let at = |seq: u16, command: u16, frame: u8, z: f32| MissionItem {
        seq,
        frame,
        command,
        autocontinue: true,
        x: HOME_E7.0 + seq as i32 * 1000,
        y: HOME_E7.1,
        z,
        ..MissionItem::default()
    };
    vec![at(0, 16, 0, 488.0), at(1, 84, 3, 20.0), at(2, 16, 3, 25.0), at(3, 85, 3, 0.0)]
}

fn mission_upload() -> Vec<(&'static str, Vec<u8>)> {
    use mission_upload::op;
    let items = upload_items();
    // The whole upload, answering the vehicle's requests, then a download.
    let mut a = OpWriter::default();
    a.u8(op::COUNT).u8(0).u8(0).u8(1).u8(items.len() as u8).u8(0);
    for it in &items {
        a.u8(op::ANSWER).u8(0).u8(0).u8(0);
        item(&mut a, it);
    }
    a.u8(op::REQUEST_LIST).u8(0).u8(0).u8(1).u8(0);
    a.u8(op::REQUEST).u8(0).u8(0).u8(1).u8(0).u8(2);
    // Two stations at once, legacy items, a timeout, a clear.
    let mut b = OpWriter::default();
    b.u8(op::COUNT).u8(0).u8(0).u8(1).u8(3).u8(0);
    b.u8(op::COUNT).u8(1).u8(1).u8(1).u8(2).u8(0);
    b.u8(op::ANSWER).u8(0).u8(0).u8(1);
    item(&mut b, &items[0]);
    b.u8(op::ITEM).u8(0).u8(0).u8(1).u8(2).u8(0).u8(0);
    item(&mut b, &items[2]);
    b.u8(op::TICK).u8(0).u8(0).u8(1).u16(9000);
    b.u8(op::CLEAR).u8(1).u8(1).u8(1).u8(0);
    // A fence upload beside the mission (a circle around home).
    let mut c = OpWriter::default();
    c.u8(op::COUNT).u8(2).u8(2).u8(1).u8(1).u8(1);
    let circle = MissionItem {
        seq: 0,
        frame: 0,
        command: 5003,
        param1: 300.0,
        x: HOME_E7.0,
        y: HOME_E7.1,
        ..MissionItem::default()
    };
    c.u8(op::ANSWER).u8(2).u8(2).u8(0);
    item(&mut c, &circle);
    vec![("upload-download", a.bytes), ("two-stations", b.bytes), ("fence", c.bytes)]
}

fn set(w: &mut OpWriter, link: u8, target: u8, name: &str, value: f32) {
    let i = Params::find(name).expect("a parameter");
    w.u8(param_set::op::SET).u8(link).u8(0).u8(target).u16(i as u16).f32(value);
}

fn param_set() -> Vec<(&'static str, Vec<u8>)> {
    use param_set::op;
    let mut a = OpWriter::default();
    set(&mut a, 0, 0, "BATT_LOW_TIMER", 7.0);
    set(&mut a, 1, 0, "BATT_LOW_TIMER", 1e9);
    set(&mut a, 2, 1, "BATT_LOW_TIMER", f32::NAN);
    set(&mut a, 0, 2, "BATT_LOW_TIMER", 9.0);
    set(&mut a, 3, 3, "SYSID_THISMAV", 2.0);
    a.u8(op::RESTART).u8(0).u8(0);
    set(&mut a, 0, 0, "SYSID_THISMAV", 1.0);
    a.u8(op::READ).u8(0).u8(0).u16(0xFFFF).u16(3);
    let mut b = OpWriter::default();
    b.u8(op::SET_NAME).u8(0).u8(1);
    b.bytes.extend(*b"BATT_LOW_TIMER\0X");
    b.f32(5.0);
    b.u8(op::LIST).u8(1).u8(0);
    b.u8(op::TICK).u8(0).u8(0).u16(3000);
    b.u8(op::RESTART).u8(0).u8(0);
    vec![("set-restart-read", a.bytes), ("name-list", b.bytes)]
}

fn mission_file() -> Vec<(&'static str, Vec<u8>)> {
    let wpl = pacflyer_sitl::mission_file::to_wpl(&upload_items());
    vec![
        ("hover-box.plan", include_bytes!("../../gcs-scripts/missions/hover-box.plan").to_vec()),
        (
            "hover-box.waypoints",
            include_bytes!("../../gcs-scripts/missions/hover-box.waypoints").to_vec(),
        ),
        (
            "vtol-survey.plan",
            include_bytes!("../../gcs-scripts/missions/vtol-survey.plan").to_vec(),
        ),
        (
            "rally-two.waypoints",
            include_bytes!("../../gcs-scripts/missions/rally-two.waypoints").to_vec(),
        ),
        ("generated.waypoints", wpl.into_bytes()),
    ]
}

fn plant_controls() -> Vec<(&'static str, Vec<u8>)> {
    use mavlink::dialects::common::{MavMessage as Common, HIL_ACTUATOR_CONTROLS_DATA};
    use mavlink::MavHeader;
    use pacflyer_plant::server::link::append_frame;
    let h = MavHeader { system_id: 1, component_id: 1, sequence: 3 };
    let cmd = |controls: [f32; 16]| {
        Common::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
            time_usec: 2500,
            controls,
            mode: mavlink::dialects::common::MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
            ..HIL_ACTUATOR_CONTROLS_DATA::default()
        })
    };
    let mut hover = [0.0f32; 16];
    hover[..8].copy_from_slice(&[0.38, 0.38, 0.24, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut bad = hover;
    bad[0] = f32::NAN;
    bad[3] = f32::INFINITY;
    bad[4] = -0.5;
    let mut one = Vec::new();
    append_frame(&mut one, h, &cmd(hover));
    let mut two = Vec::new();
    append_frame(
        &mut two,
        h,
        &Common::HEARTBEAT(mavlink::dialects::common::HEARTBEAT_DATA::default()),
    );
    append_frame(&mut two, h, &cmd(bad));
    vec![("actuators", one), ("heartbeat-and-bad-actuators", two)]
}
