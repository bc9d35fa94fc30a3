//! The ground side's protocols against a fake host, through the test kit's ground station
//! (real MAVLink bytes, every reply also decoded by the `mavlink` crate, the virtual clock
//! jumping to `Gcs::poll_at`).

// The legacy messages (MISSION_ITEM, REQUEST_DATA_STREAM, SET_HOME_POSITION...) are
// deprecated in the XML but still sent by MAVProxy and older ground stations.
#![allow(deprecated)]

use mavlink_core::types::CharArray;
use pacflyer_autopilot::flash::FlashStr;
use pacflyer_autopilot::flash_str;
use pacflyer_autopilot::gcs::*;
use pacflyer_autopilot::mavlink::consts::{cmd, mission_result as mr, result};
use pacflyer_autopilot::mavlink::frame::{self, Version};
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::mission::store::ListKind;
use pacflyer_autopilot::mission::MissionStore;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::params::{def, ParamError, ParamId, Params, COUNT};
use pacflyer_autopilot::sensors::{RcInput, RcOverride};
use pacflyer_autopilot::storage::RamStorage;
use pacflyer_autopilot::time::Micros;
use pacflyer_testkit::payloads;
use pacflyer_testkit::station::{acks, waypoint, LinkTarget, Station};

struct FakeHost {
    params: Params,
    storage: RamStorage<4096>,
    telemetry: Telemetry,
    commands: Vec<VehicleCommand>,
    refuse: Option<Refusal>,
    rc: Vec<RcOverride>,
    texts: Vec<(u8, FlashStr)>,
    mission_changes: usize,
    /// Fence and rally lists changed (their `list_changed` calls).
    list_changes: Vec<ListKind>,
    saved: Vec<usize>,
    mission: MissionStore,
    fence: MissionStore,
    rally: MissionStore,
}

/// List `kind` as the core lays it out in the fake's 4 KB storage.
fn load_list(storage: &mut RamStorage<4096>, kind: ListKind) -> MissionStore {
    MissionStore::load(storage, pacflyer_autopilot::autopilot::region(kind, 4096))
}

impl FakeHost {
    fn new() -> Self {
        let mut t = Telemetry::initial();
        t.system_status = pacflyer_autopilot::mavlink::consts::mav_state::STANDBY;
        FakeHost {
            params: Params::defaults(),
            storage: RamStorage::new(),
            telemetry: t,
            commands: Vec::new(),
            refuse: None,
            rc: Vec::new(),
            texts: Vec::new(),
            mission_changes: 0,
            list_changes: Vec::new(),
            saved: Vec::new(),
            mission: load_list(&mut RamStorage::new(), ListKind::Mission),
            fence: load_list(&mut RamStorage::new(), ListKind::Fence),
            rally: load_list(&mut RamStorage::new(), ListKind::Rally),
        }
    }
}

impl GcsHost for FakeHost {
    fn params(&self) -> &Params {
        &self.params
    }
    fn set_param(&mut self, _now: Micros, index: usize, value: f32) -> Result<(), SetParamError> {
        self.params.set_index(index, value).map_err(SetParamError::Rejected)?;
        self.params.save_one(&mut self.storage, 0, index).map_err(|_| SetParamError::NotSaved)?;
        self.saved.push(index);
        Ok(())
    }
    fn command(&mut self, _now: Micros, c: VehicleCommand) -> Result<(), Refusal> {
        if let Some(r) = self.refuse.clone() {
            return Err(r);
        }
        match c {
            VehicleCommand::Arm { .. } => self.telemetry.armed = true,
            VehicleCommand::Disarm { .. } => self.telemetry.armed = false,
            VehicleCommand::SetMode(m) => self.telemetry.mode = m,
            VehicleCommand::SetHome(Some(p)) => self.telemetry.home = Some(p),
            VehicleCommand::MissionSetCurrent { seq } => self.telemetry.mission_current = seq,
            _ => {}
        }
        self.commands.push(c);
        Ok(())
    }
    fn handle_rc_override(&mut self, _now: Micros, o: &RcOverride) {
        self.rc.push(*o);
        // The set channels as the RC input the telemetry reports (no receiver here).
        let mut rc = RcInput::default();
        for (i, &v) in o.channels_us.iter().enumerate() {
            if v != RcOverride::KEEP && v != RcOverride::RELEASE {
                rc.channels_us[i] = v;
                rc.count = i as u8 + 1;
            }
        }
        self.telemetry.rc = Some(rc);
    }
    fn telemetry(&self, _now: Micros, out: &mut Telemetry) {
        *out = self.telemetry;
    }
    fn poll_text(&mut self) -> Option<(u8, FlashStr)> {
        if self.texts.is_empty() {
            None
        } else {
            Some(self.texts.remove(0))
        }
    }
    fn list(&mut self, kind: ListKind) -> pacflyer_autopilot::mission::Mission<'_> {
        let store = match kind {
            ListKind::Mission => &mut self.mission,
            ListKind::Fence => &mut self.fence,
            ListKind::Rally => &mut self.rally,
        };
        pacflyer_autopilot::mission::Mission { store, storage: &mut self.storage }
    }
    fn list_changed(&mut self, _now: Micros, kind: ListKind) {
        match kind {
            ListKind::Mission => self.mission_changes += 1,
            _ => self.list_changes.push(kind),
        }
    }
    fn armed(&self) -> bool {
        self.telemetry.armed
    }
    fn storage(&mut self) -> &mut dyn pacflyer_autopilot::storage::Storage {
        &mut self.storage
    }
}

impl FakeHost {
    /// The lists as a restart finds them in storage.
    fn reload(&mut self) {
        self.mission = load_list(&mut self.storage, ListKind::Mission);
        self.fence = load_list(&mut self.storage, ListKind::Fence);
        self.rally = load_list(&mut self.storage, ListKind::Rally);
    }
}

/// The ground side alone: [`Gcs`] and the fake host it talks to.
struct GroundSide {
    gcs: Gcs,
    host: FakeHost,
}

impl LinkTarget for GroundSide {
    fn handle_link_bytes(&mut self, now: Micros, link: LinkId, bytes: &[u8]) {
        self.gcs.handle_link_bytes(now, link, bytes, &mut self.host);
    }
    fn poll_link_bytes(&mut self, link: LinkId, out: &mut [u8]) -> Option<usize> {
        self.gcs.poll_link_bytes(link, out, &mut self.host)
    }
    fn update(&mut self, now: Micros) {
        self.gcs.update(now, &mut self.host);
    }
    fn poll_at(&self, _now: Micros) -> Option<Micros> {
        self.gcs.poll_at()
    }
    fn link_count(&self) -> usize {
        MAX_LINKS
    }
}

type St = Station<GroundSide>;

/// The ground side with default parameters (saved, as the core boots) at t = 1 s.
fn station() -> St {
    let mut host = FakeHost::new();
    let params = host.params.clone();
    params.save(&mut host.storage, 0).unwrap();
    host.reload();
    Station::new(GroundSide { gcs: Gcs::new(&params), host }, Micros(1_000_000))
}

fn name16(s: &str) -> CharArray<16> {
    let mut b = [0u8; 16];
    b[..s.len()].copy_from_slice(s.as_bytes());
    CharArray::new(b)
}

// Requests a ground station sends to the vehicle (system 1, component 1).

fn request_data_stream(stream_id: u8, rate_hz: u16, start: bool) -> MavMessage {
    MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
        req_message_rate: rate_hz,
        target_system: 1,
        target_component: 1,
        req_stream_id: stream_id,
        start_stop: u8::from(start),
    })
}

fn param_request_list(target_system: u8) -> MavMessage {
    MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA { target_system, target_component: 1 })
}

/// COMMAND_INT: `p` are param1-4; `x`, `y`, `z` in `frame`.
fn command_int(command: u16, p: [f32; 4], frame: u8, x: i32, y: i32, z: f32) -> MavMessage {
    MavMessage::COMMAND_INT(COMMAND_INT_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        x,
        y,
        z,
        command,
        target_system: 1,
        target_component: 1,
        frame,
        ..COMMAND_INT_DATA::DEFAULT
    })
}

fn set_home_position(latitude: i32, longitude: i32, altitude_mm: i32) -> MavMessage {
    MavMessage::SET_HOME_POSITION(SET_HOME_POSITION_DATA {
        latitude,
        longitude,
        altitude: altitude_mm,
        target_system: 1,
        ..SET_HOME_POSITION_DATA::DEFAULT
    })
}

/// TIMESYNC as sent to everyone: a request if `tc1` is 0.
fn timesync(tc1: i64, ts1: i64) -> MavMessage {
    MavMessage::TIMESYNC(TIMESYNC_DATA { tc1, ts1, target_system: 0, target_component: 0 })
}

/// PARAM_REQUEST_READ by `name` (index -1) or by `index` (name empty).
fn param_request_read(name: &str, index: i16) -> MavMessage {
    MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: index,
        target_system: 1,
        target_component: 1,
        param_id: name16(name),
    })
}

/// PARAM_SET of a REAL32 (type 9) parameter, to `target_system` (0: broadcast).
fn param_set(target_system: u8, name: &str, value: f32) -> MavMessage {
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system,
        target_component: target_system,
        param_id: name16(name),
        param_type: 9,
    })
}

// ---------------------------------------------------------------- heartbeat and streams

#[test]
fn heartbeat_identifies_as_arduplane_vtol() {
    let mut st = station();
    let hbs = payloads!(st.run(3000), MavMessage::HEARTBEAT);
    assert_eq!(hbs.len(), 4, "1 Hz over 3 s, first at t=0");
    let h = &hbs[0];
    assert_eq!((h.mavtype, h.autopilot, h.mavlink_version), (21, 3, 3));
    assert_eq!(h.custom_mode, FlightMode::QStabilize.number());
    assert_eq!(h.base_mode & 1, 1, "CUSTOM_MODE_ENABLED");
    assert_eq!(h.base_mode & 128, 0, "disarmed");
    assert_eq!(h.system_status, pacflyer_autopilot::mavlink::consts::mav_state::STANDBY);
}

#[test]
fn request_data_stream_and_message_interval_change_rates() {
    let mut st = station();
    let count = |msgs: &[MavMessage], id: u32| {
        msgs.iter().filter(|m| mavlink_core::Message::message_id(*m) == id).count()
    };
    let base = st.run(2000);
    assert_eq!(count(&base, 30), 9, "ATTITUDE default 4 Hz over 2 s (+1 at t=0)");
    st.send(request_data_stream(
        pacflyer_autopilot::mavlink::consts::data_stream::EXTRA1,
        10,
        true,
    ));
    let _ = st.run(10);
    assert_eq!(count(&st.run(1990), 30), 20);
    // SET_MESSAGE_INTERVAL ATTITUDE 50 Hz, GET_MESSAGE_INTERVAL answers 20000 us.
    let a = st.command(cmd::SET_MESSAGE_INTERVAL, [30.0, 20_000.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(cmd::SET_MESSAGE_INTERVAL, result::ACCEPTED)]);
    assert_eq!(count(&st.run(1000), 30), 50);
    let a = st.command(cmd::GET_MESSAGE_INTERVAL, [30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(a.iter().any(|m| matches!(m,
        MavMessage::MESSAGE_INTERVAL(i) if i.message_id == 30 && i.interval_us == 20_000)));
    // Off, and an unknown message id is DENIED.
    let a = st.command(cmd::SET_MESSAGE_INTERVAL, [30.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(cmd::SET_MESSAGE_INTERVAL, result::ACCEPTED)]);
    assert_eq!(count(&st.run(1000), 30), 0);
    let a = st.command(cmd::SET_MESSAGE_INTERVAL, [27.0, 1000.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(cmd::SET_MESSAGE_INTERVAL, result::DENIED)]);
    let a = st.command(cmd::GET_MESSAGE_INTERVAL, [30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(a.iter().any(|m| matches!(m,
        MavMessage::MESSAGE_INTERVAL(i) if i.message_id == 30 && i.interval_us == -1)));
}

#[test]
fn links_are_independent() {
    let mut st = station();
    st.gs.link = 1;
    st.send(request_data_stream(0, 0, false));
    let on1 = st.run(2000);
    st.gs.link = 0;
    let on0 = st.run(2000);
    let att = |v: &[MavMessage]| v.iter().filter(|m| matches!(m, MavMessage::ATTITUDE(_))).count();
    assert_eq!(att(&on1), 0);
    assert!(att(&on0) >= 8);
    // Separate sequence numbers: link 1 sent only heartbeats, link 0 much more.
    let s0 = st.target.gcs.link_stats(0).unwrap().tx_frames;
    let s1 = st.target.gcs.link_stats(1).unwrap().tx_frames;
    assert!(s0 > s1 && s1 >= 2, "{s0} {s1}");
}

// ---------------------------------------------------------------- parameters

fn param_values(msgs: &[MavMessage]) -> Vec<PARAM_VALUE_DATA> {
    payloads!(msgs, MavMessage::PARAM_VALUE)
}

#[test]
fn param_list_streams_every_parameter_once() {
    let mut st = station();
    st.send(param_request_list(1));
    let pv = param_values(&st.run(2000));
    assert_eq!(pv.len(), COUNT);
    for (i, p) in pv.iter().enumerate() {
        assert_eq!(p.param_index as usize, i);
        assert_eq!(p.param_count as usize, COUNT);
        assert_eq!(p.param_id.to_str().unwrap(), def(i).unwrap().name.as_str());
        assert_eq!(p.param_value, def(i).unwrap().default);
        assert_eq!(p.param_type, 9);
    }
}

#[test]
fn param_read_by_name_and_index() {
    let mut st = station();
    let name = def(1).unwrap().name;
    let name = name.as_str();
    st.send(param_request_read(name, -1));
    st.send(param_request_read("", 0));
    // Unknown name and index: no answer.
    st.send(param_request_read("NO_SUCH_PARAM", -1));
    st.send(param_request_read("", 30_000));
    let pv = param_values(&st.answers(50));
    let got: Vec<_> = pv.iter().map(|p| p.param_index as usize).collect();
    assert_eq!(got, vec![1, 0]);
    assert_eq!(pv[0].param_id.to_str().unwrap(), name);
}

#[test]
fn param_set_accepts_persists_and_rejects() {
    let mut st = station();
    let id = ParamId::SCHED_OUTER_HZ;
    let name = def(id as usize).unwrap().name;
    let name = name.as_str();
    let set = |st: &mut St, v: f32| {
        st.send(param_set(1, name, v));
        st.answers(30)
    };
    let a = set(&mut st, 25.0);
    let pv = param_values(&a);
    assert_eq!(pv.len(), 1);
    assert_eq!(pv[0].param_value, 25.0);
    assert_eq!(st.target.host.params.get(id), 25.0);
    // Persisted: a reload of the storage sees it.
    let (loaded, _) = Params::load(&mut st.target.host.storage, 0).unwrap();
    assert_eq!(loaded.get(id), 25.0);
    // Out of range: unchanged value reported, plus a STATUSTEXT.
    let a = set(&mut st, 1e9);
    let pv = param_values(&a);
    assert_eq!(pv.len(), 1);
    assert_eq!(pv[0].param_value, 25.0);
    assert_eq!(st.target.host.params.get(id), 25.0);
    assert!(a.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
        if t.text.to_str().unwrap().contains("out of range"))));
    let a = set(&mut st, f32::NAN);
    assert_eq!(param_values(&a)[0].param_value, 25.0);
    assert!(matches!(st.target.host.params.set(id, f32::NAN), Err(ParamError::OutOfRange { .. })));
}

#[test]
fn param_set_broadcasts_to_all_links() {
    let mut st = station();
    st.send(param_set(1, def(1).unwrap().name.as_str(), 30.0));
    st.gs.link = 2;
    let other = st.answers(20);
    assert_eq!(param_values(&other).len(), 1);
}

#[test]
fn messages_for_other_systems_are_ignored() {
    let mut st = station();
    st.send(param_request_list(7));
    st.send(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: cmd::COMPONENT_ARM_DISARM,
        param1: 1.0,
        target_system: 7,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    }));
    assert!(st.answers(500).is_empty());
    assert!(st.target.host.commands.is_empty());
}

// ---------------------------------------------------------------- commands

#[test]
fn command_acks_carry_the_right_result() {
    let mut st = station();
    let z = [0.0f32; 7];
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::COMPONENT_ARM_DISARM, arm)), vec![(400, result::ACCEPTED)]);
    assert_eq!(st.target.host.commands.last(), Some(&VehicleCommand::Arm { force: false }));
    let force = [0.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::COMPONENT_ARM_DISARM, force)), vec![(400, result::ACCEPTED)]);
    assert_eq!(st.target.host.commands.last(), Some(&VehicleCommand::Disarm { force: true }));
    // Out-of-range parameter: DENIED without reaching the vehicle.
    let n = st.target.host.commands.len();
    let bad = [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::COMPONENT_ARM_DISARM, bad)), vec![(400, result::DENIED)]);
    assert_eq!(st.target.host.commands.len(), n);
    // Modes: known -> accepted, unknown number -> UNSUPPORTED, no custom flag -> DENIED.
    let mode = |m: f32| [1.0, m, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::DO_SET_MODE, mode(19.0))), vec![(176, result::ACCEPTED)]);
    assert_eq!(st.target.host.telemetry.mode, FlightMode::QLoiter);
    assert_eq!(acks(&st.command(cmd::DO_SET_MODE, mode(3.0))), vec![(176, result::UNSUPPORTED)]);
    let no_flag = [0.0, 19.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::DO_SET_MODE, no_flag)), vec![(176, result::DENIED)]);
    // Take-off needs a positive altitude.
    let to = |alt: f32| [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, alt];
    assert_eq!(acks(&st.command(cmd::NAV_VTOL_TAKEOFF, to(20.0))), vec![(84, result::ACCEPTED)]);
    assert_eq!(
        st.target.host.commands.last(),
        Some(&VehicleCommand::Takeoff { alt_m: 20.0, vtol: true })
    );
    assert_eq!(acks(&st.command(cmd::NAV_TAKEOFF, to(-5.0))), vec![(22, result::DENIED)]);
    assert_eq!(acks(&st.command(cmd::NAV_TAKEOFF, to(f32::NAN))), vec![(22, result::DENIED)]);
    assert_eq!(acks(&st.command(cmd::NAV_VTOL_LAND, z)), vec![(85, result::ACCEPTED)]);
    assert_eq!(acks(&st.command(cmd::NAV_RETURN_TO_LAUNCH, z)), vec![(20, result::ACCEPTED)]);
    // Transition: 3 or 4 only.
    let tr = |s: f32| [s, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::DO_VTOL_TRANSITION, tr(4.0))), vec![(3000, 0)]);
    assert_eq!(acks(&st.command(cmd::DO_VTOL_TRANSITION, tr(7.0))), vec![(3000, result::DENIED)]);
    // Speed change: bounded.
    let spd = |s: f32| [0.0, s, -1.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::DO_CHANGE_SPEED, spd(18.0))), vec![(178, 0)]);
    assert_eq!(acks(&st.command(cmd::DO_CHANGE_SPEED, spd(900.0))), vec![(178, result::DENIED)]);
    // Home: explicit position, or out of range.
    let home = [0.0, 0.0, 0.0, 0.0, 47.397742, 8.545594, 488.0];
    let a = st.command(cmd::DO_SET_HOME, home);
    assert_eq!(acks(&a), vec![(179, result::ACCEPTED)]);
    // COMMAND_LONG carries degrees as f32: about 1e-6 deg (0.1 m) resolution.
    assert!(a.iter().any(|m| matches!(m, MavMessage::HOME_POSITION(h)
        if (h.latitude - 473_977_420).abs() < 100)));
    let bad_home = [0.0, 0.0, 0.0, 0.0, 147.0, 8.5, 488.0];
    assert_eq!(acks(&st.command(cmd::DO_SET_HOME, bad_home)), vec![(179, result::DENIED)]);
    // Unknown command: UNSUPPORTED.
    assert_eq!(acks(&st.command(31_337, z)), vec![(31_337, result::UNSUPPORTED)]);
    assert_eq!(acks(&st.command(cmd::NAV_LOITER_TURNS, z)), vec![(18, result::UNSUPPORTED)]);
}

#[test]
fn vehicle_refusal_is_reported_with_its_text() {
    let mut st = station();
    st.target.host.refuse = Some(Refusal::with_text(result::FAILED, &"PreArm: GPS not healthy"));
    let a = st.command(cmd::COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(400, result::FAILED)]);
    assert!(a.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
        if t.text.to_str().unwrap() == "PreArm: GPS not healthy")));
    st.target.host.refuse = Some(Refusal::new(result::TEMPORARILY_REJECTED));
    let a = st.command(cmd::NAV_TAKEOFF, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0]);
    assert_eq!(acks(&a), vec![(22, result::TEMPORARILY_REJECTED)]);
}

#[test]
fn autopilot_version_and_request_message() {
    let mut st = station();
    let a = st.command(cmd::REQUEST_AUTOPILOT_CAPABILITIES, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(520, result::ACCEPTED)]);
    let caps = payloads!(a, MavMessage::AUTOPILOT_VERSION)
        .first()
        .expect("AUTOPILOT_VERSION follows the ACK")
        .capabilities;
    for bit in [1u64, 2, 4, 8, 8192, 16384, 32768] {
        assert_ne!(caps & bit, 0, "capability {bit}");
    }
    let a = st.command(cmd::REQUEST_MESSAGE, [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(a.iter().any(|m| matches!(m, MavMessage::AUTOPILOT_VERSION(_))));
    let a = st.command(cmd::REQUEST_MESSAGE, [245.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(512, result::ACCEPTED)]);
    // HOME_POSITION before home is set: FAILED; an id we do not have: DENIED.
    let a = st.command(cmd::REQUEST_MESSAGE, [242.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(512, result::FAILED)]);
    let a = st.command(cmd::REQUEST_MESSAGE, [27.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(512, result::DENIED)]);
}

#[test]
fn command_int_reposition_uses_its_frame() {
    let mut st = station();
    let frame = pacflyer_autopilot::mavlink::consts::frame::GLOBAL_INT;
    let speed_default = [-1.0, 0.0, 0.0, 0.0];
    st.send(command_int(cmd::DO_REPOSITION, speed_default, frame, 473_977_420, 85_455_940, 30.0));
    assert_eq!(acks(&st.answers(20)), vec![(192, result::ACCEPTED)]);
    assert_eq!(
        st.target.host.commands.last(),
        Some(&VehicleCommand::Reposition {
            lat_e7: 473_977_420,
            lon_e7: 85_455_940,
            alt_m: 30.0,
            alt_relative: false
        })
    );
}

#[test]
fn rc_override_and_manual_control_reach_the_vehicle() {
    const K: u16 = RcOverride::KEEP;
    const R: u16 = RcOverride::RELEASE;
    let mut st = station();
    st.send(MavMessage::RC_CHANNELS_OVERRIDE(RC_CHANNELS_OVERRIDE_DATA {
        chan1_raw: 1600,
        chan2_raw: 1400,
        chan3_raw: 1100,
        chan4_raw: u16::MAX,
        chan5_raw: 0,
        chan6_raw: 1900,
        chan7_raw: 0,
        chan8_raw: 0,
        chan9_raw: 0,
        chan10_raw: u16::MAX - 1,
        chan11_raw: 1200,
        chan12_raw: u16::MAX,
        target_system: 1,
        target_component: 1,
        ..RC_CHANNELS_OVERRIDE_DATA::DEFAULT
    }));
    // Channels 1-8: 0 releases, UINT16_MAX keeps; 9-16: 0 and UINT16_MAX keep,
    // UINT16_MAX-1 releases (common.xml).
    let o = st.target.host.rc.last().copied().unwrap();
    assert_eq!(&o.channels_us[..12], &[1600, 1400, 1100, K, R, 1900, R, R, K, R, 1200, K]);
    assert_eq!(&o.channels_us[12..], &[K; 4]);
    st.send(MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        x: 1000,
        y: -1000,
        z: 500,
        r: i16::MAX,
        target: 1,
        ..MANUAL_CONTROL_DATA::DEFAULT
    }));
    // x forward = pitch down = low pulse; z 0..1000 over the throttle's range; an unused
    // axis (INT16_MAX) releases its channel; channels 5-16 untouched.
    let o = st.target.host.rc.last().copied().unwrap();
    assert_eq!(&o.channels_us[..4], &[1000, 1000, 1500, R]);
    assert_eq!(&o.channels_us[4..], &[K; 12]);
    // RC_CHANNELS reports what the vehicle says its input is.
    let msgs = st.run(1100);
    assert!(msgs.iter().any(|m| matches!(m, MavMessage::RC_CHANNELS(c)
        if c.chancount == 3 && c.chan3_raw == 1500)));
}

#[test]
fn gcs_heartbeat_time_is_recorded() {
    let mut st = station();
    assert_eq!(st.target.gcs.last_gcs_heartbeat(), None);
    st.now = Micros(5_000_000);
    st.send(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: pacflyer_autopilot::mavlink::consts::mav_type::GCS,
        autopilot: pacflyer_autopilot::mavlink::consts::mav_autopilot::INVALID,
        ..HEARTBEAT_DATA::DEFAULT
    }));
    assert_eq!(st.target.gcs.last_gcs_heartbeat(), Some(Micros(5_000_000)));
}

#[test]
fn only_sysid_mygcs_heartbeats_count_and_sysid_follows_its_param() {
    let Some(mygcs) = Params::find("SYSID_MYGCS") else { return };
    let Some(thismav) = Params::find("SYSID_THISMAV") else { return };
    let mut st = station();
    // MAVSDK's heartbeat (system 245) does not feed the GCS failsafe by default.
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: pacflyer_autopilot::mavlink::consts::mav_type::GCS,
        ..HEARTBEAT_DATA::DEFAULT
    });
    let mut buf = [0u8; 300];
    let n = frame::serialize(Version::V2, 0, 245, 190, &hb, &mut buf).unwrap();
    st.send_bytes(&buf[..n]);
    assert_eq!(st.target.gcs.last_gcs_heartbeat(), None);
    let set = |st: &mut St, index: usize, v: f32| {
        st.send(param_set(0, def(index).unwrap().name.as_str(), v));
    };
    set(&mut st, mygcs, 245.0);
    st.send_bytes(&buf[..n]);
    assert_eq!(st.target.gcs.last_gcs_heartbeat(), Some(st.now));
    // SYSID_THISMAV 7: frames go out as system 7 and requests to system 1 are ignored.
    set(&mut st, thismav, 7.0);
    assert_eq!(st.target.gcs.system_id(), 7);
}

#[test]
fn vehicle_texts_go_out_as_statustext_on_every_link() {
    let mut st = station();
    st.target.host.texts.push((4, flash_str!("Transition airspeed reached")));
    let on0 = st.answers(20);
    st.gs.link = 3;
    let on3 = st.answers(20);
    for msgs in [on0, on3] {
        assert!(msgs.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
            if t.severity == 4 && t.text.to_str().unwrap() == "Transition airspeed reached")));
    }
}

// ---------------------------------------------------------------- missions

fn wp(seq: u16, lat_e7: i32) -> MISSION_ITEM_INT_DATA {
    waypoint(seq, lat_e7, 30.0 + seq as f32)
}

fn mission(n: u16) -> Vec<MISSION_ITEM_INT_DATA> {
    (0..n).map(|i| wp(i, 473_977_420 + 1000 * i as i32)).collect()
}

/// MISSION_COUNT of a mission (`mission_type` 0) upload.
fn count_msg(n: u16) -> MavMessage {
    mission_count(n, 0)
}

fn mission_count(n: u16, mission_type: u8) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 1,
        mission_type,
        opaque_id: 0,
    })
}

fn mission_request_int(seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: 1,
        target_component: 1,
        mission_type: 0,
    })
}

fn mission_request_list(mission_type: u8) -> MavMessage {
    MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
        mission_type,
    })
}

fn mission_acks(msgs: &[MavMessage]) -> Vec<u8> {
    payloads!(msgs, MavMessage::MISSION_ACK).iter().map(|a| a.mavtype).collect()
}

fn requested(msgs: &[MavMessage]) -> Vec<u16> {
    msgs.iter()
        .filter_map(|m| match m {
            MavMessage::MISSION_REQUEST_INT(r) => Some(r.seq),
            MavMessage::MISSION_REQUEST(r) => Some(r.seq),
            _ => None,
        })
        .collect()
}

/// Uploads `items` answering each request; returns the final MISSION_ACK result.
fn upload(st: &mut St, items: &[MISSION_ITEM_INT_DATA]) -> Vec<u8> {
    st.send(count_msg(items.len() as u16));
    let mut acks = Vec::new();
    for _ in 0..=items.len() {
        let a = st.answers(20);
        acks.extend(mission_acks(&a));
        match requested(&a).last() {
            Some(&seq) => st.send(MavMessage::MISSION_ITEM_INT(items[seq as usize].clone())),
            None => break,
        }
    }
    acks
}

fn download(st: &mut St) -> Vec<MISSION_ITEM_INT_DATA> {
    st.send(mission_request_list(0));
    let n =
        payloads!(st.answers(20), MavMessage::MISSION_COUNT).first().expect("MISSION_COUNT").count;
    let mut items = Vec::new();
    for seq in 0..n {
        st.send(mission_request_int(seq));
        items.extend(payloads!(st.answers(20), MavMessage::MISSION_ITEM_INT));
    }
    items
}

fn same_item(a: &MISSION_ITEM_INT_DATA, b: &MISSION_ITEM_INT_DATA) -> bool {
    (a.seq, a.command, a.frame, a.x, a.y, a.z, a.autocontinue)
        == (b.seq, b.command, b.frame, b.x, b.y, b.z, b.autocontinue)
        && a.param4.is_nan() == b.param4.is_nan()
}

#[test]
fn mission_upload_download_round_trip_and_restart() {
    let mut st = station();
    let items = mission(5);
    assert_eq!(upload(&mut st, &items), vec![mr::ACCEPTED]);
    assert_eq!(st.target.host.mission_changes, 1);
    let got = download(&mut st);
    assert_eq!(got.len(), 5);
    for (a, b) in got.iter().zip(&items).skip(1) {
        assert!(same_item(a, b), "{a:?} != {b:?}");
    }
    // Item 0 is home once the vehicle has one.
    st.target.host.telemetry.home = Some(Position { lat_e7: 1, lon_e7: 2, alt_msl_m: 400.0 });
    let got = download(&mut st);
    assert_eq!((got[0].x, got[0].y, got[0].z), (1, 2, 400.0));
    // A restart: a new Gcs over the same storage has the same mission.
    st.target.host.reload();
    st.target.gcs = Gcs::new(&st.target.host.params);
    let got = download(&mut st);
    assert_eq!(got.len(), 5);
    assert!(same_item(&got[4], &items[4]));
}

#[test]
fn legacy_mission_item_upload_is_answered_with_legacy_requests() {
    let mut st = station();
    st.send(count_msg(3));
    for seq in 0..3u16 {
        let a = st.answers(20);
        assert_eq!(requested(&a), vec![seq]);
        st.send(MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
            x: 47.397742,
            y: 8.545594,
            z: 25.0,
            seq,
            command: cmd::NAV_WAYPOINT,
            target_system: 1,
            target_component: 1,
            frame: 3,
            autocontinue: 1,
            ..MISSION_ITEM_DATA::DEFAULT
        }));
    }
    let a = st.answers(20);
    assert_eq!(mission_acks(&a), vec![mr::ACCEPTED]);
    let item = st.target.host.mission.read(&mut st.target.host.storage, 2).unwrap();
    assert!((item.x - 473_977_420).abs() < 100, "{}", item.x);
}

#[test]
fn mission_rerequest_then_timeout_keeps_old_mission() {
    let mut st = station();
    assert_eq!(upload(&mut st, &mission(3)), vec![mr::ACCEPTED]);
    st.send(count_msg(4));
    let first = st.answers(20);
    assert_eq!(requested(&first), vec![0]);
    st.send(MavMessage::MISSION_ITEM_INT(wp(0, 1)));
    // Silence: re-requests of item 1 about every second, then a cancel after 8 s.
    let a = st.answers(9000);
    let re = requested(&a);
    assert!((6..=9).contains(&re.len()), "{re:?}");
    assert!(re.iter().all(|&s| s == 1));
    assert_eq!(mission_acks(&a), vec![mr::OPERATION_CANCELLED]);
    assert_eq!(st.target.host.mission.count(), 3, "the old mission survives");
    assert_eq!(st.target.host.mission_changes, 1);
}

/// The board's 4 KB EEPROM after the parameter block and beside the fence and rally lists:
/// the limits its NO_SPACE texts state (the SITL's 32 KB image holds 850 mission items, 100
/// fence items and 20 rally points: gcs-scripts/tests/test_mission_size.py).
#[test]
fn board_and_sitl_storage_limits() {
    use pacflyer_autopilot::autopilot::region;
    let cap = |kind, bytes| {
        let mut s = RamStorage::<32768>::new();
        let r = region(kind, bytes);
        MissionStore::load(&mut s, r).capacity()
    };
    assert_eq!(cap(ListKind::Mission, 4096), 57);
    assert_eq!(cap(ListKind::Fence, 4096), 12);
    assert_eq!(cap(ListKind::Rally, 4096), 5);
    assert_eq!(cap(ListKind::Mission, 32768), 850);
    assert_eq!(cap(ListKind::Fence, 32768), 100);
    assert_eq!(cap(ListKind::Rally, 32768), 20);
    // The regions follow each other inside the storage without overlapping.
    for bytes in [4096, 32768] {
        let (m, f, r) = (
            region(ListKind::Mission, bytes),
            region(ListKind::Fence, bytes),
            region(ListKind::Rally, bytes),
        );
        assert!(m.offset >= Params::storage_size());
        assert_eq!(m.offset + m.len, f.offset);
        assert_eq!(f.offset + f.len, r.offset);
        assert_eq!(r.offset + r.len, bytes);
    }
}

#[test]
fn invalid_items_are_nacked_with_their_code() {
    let mut st = station();
    let mut items = mission(3);
    items[2].command = 31_000;
    assert_eq!(upload(&mut st, &items), vec![mr::UNSUPPORTED]);
    let mut items = mission(3);
    items[1].frame = 1; // MAV_FRAME_LOCAL_NED
    assert_eq!(upload(&mut st, &items), vec![mr::UNSUPPORTED_FRAME]);
    let mut items = mission(3);
    items[1].x = 910_000_000;
    assert_eq!(upload(&mut st, &items), vec![mr::INVALID_PARAM5_X]);
    let mut items = mission(3);
    items[2].z = 50_000.0;
    assert_eq!(upload(&mut st, &items), vec![mr::INVALID_PARAM7]);
    let cap = st.target.host.mission.capacity();
    st.send(count_msg(cap + 1));
    let a = st.answers(20);
    assert_eq!(mission_acks(&a), vec![mr::NO_SPACE]);
    // The refusal says how many items this storage holds.
    let want = format!("Mission too big: max {cap} items");
    assert!(
        a.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
            if t.text.to_str().unwrap() == want)),
        "{want:?} not in {a:?}"
    );
    assert_eq!(st.target.host.mission.count(), 0);
    assert_eq!(st.target.host.mission_changes, 0);
}

#[test]
fn out_of_order_items_are_rerequested_and_second_uploader_denied() {
    let mut st = station();
    st.send(count_msg(3));
    let _ = st.answers(20);
    st.send(MavMessage::MISSION_ITEM_INT(wp(2, 1)));
    assert_eq!(requested(&st.answers(20)), vec![0]);
    // Another station on another link is denied while this upload runs.
    st.gs.link = 1;
    st.send(count_msg(2));
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::DENIED]);
    st.gs.link = 0;
    let items = mission(3);
    for it in &items {
        st.send(MavMessage::MISSION_ITEM_INT(it.clone()));
    }
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::ACCEPTED]);
}

#[test]
fn clear_set_current_and_bad_download_request() {
    let mut st = station();
    assert_eq!(upload(&mut st, &mission(4)), vec![mr::ACCEPTED]);
    let a = st.command(224, [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(224, result::ACCEPTED)]);
    assert!(a
        .iter()
        .any(|m| matches!(m, MavMessage::MISSION_CURRENT(c) if c.seq == 2 && c.total == 3)));
    let a = st.command(224, [9.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(224, result::DENIED)]);
    st.send(mission_request_int(7));
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::INVALID_SEQUENCE]);
    st.send(MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: 0,
    }));
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::ACCEPTED]);
    assert_eq!(st.target.host.mission.count(), 0);
    assert_eq!(download(&mut st).len(), 1, "home only");
}

/// Memory of the ground side: fixed, and small enough for the AVR (one link there).
#[test]
fn memory_budget() {
    use core::mem::size_of;
    let link = size_of::<Link>();
    let msg = size_of::<MavMessage>();
    let gcs_one_link = size_of::<Gcs>() - (MAX_LINKS - 1) * link;
    println!(
        "Link {link} B, Gcs {} B ({MAX_LINKS} links; {gcs_one_link} B with 1), Telemetry {} B, \
         MavMessage {msg} B, Reply {} B",
        size_of::<Gcs>(),
        size_of::<Telemetry>(),
        size_of::<Reply>()
    );
    // On the host the reply queue is 48 deep; on the AVR 8 (about 40 x 12 B less).
    assert!(link < 1100, "{link}");
    // FILE_TRANSFER_PROTOCOL (251-byte payload; the `ftp` feature, left out of the AVR build)
    // is the one large message; without it every message fits 128 bytes.
    assert!(msg <= if cfg!(feature = "ftp") { 264 } else { 128 }, "{msg}");
    assert!(size_of::<Reply>() <= 12);
}

#[test]
fn mavlink1_requests_are_answered() {
    let mut st = station();
    let mut buf = [0u8; 300];
    let req = param_request_read("", 0);
    let n = frame::serialize(Version::V1, 0, 255, 190, &req, &mut buf).unwrap();
    assert_eq!(buf[0], 0xFE);
    st.send_bytes(&buf[..n]);
    assert_eq!(param_values(&st.answers(20)).len(), 1);
}

#[test]
fn poll_at_names_the_next_deadline() {
    let mut st = station();
    let _ = st.run(1500);
    // poll_at covers every link: drain the others too.
    let drain = |st: &mut St| {
        let mut buf = [0u8; 300];
        for l in 0..MAX_LINKS as u8 {
            while st.target.gcs.poll_link_bytes(l, &mut buf, &mut st.target.host).is_some() {}
        }
    };
    drain(&mut st);
    // Nothing queued: the next stream (at most a 250 ms interval away) is the deadline.
    let at = st.target.gcs.poll_at().unwrap();
    assert!(at > st.now && at <= st.now.plus_us(250_000), "{at:?} vs {:?}", st.now);
    // A queued reply is due at once.
    st.send(param_request_read("", 0));
    assert_eq!(st.target.gcs.poll_at(), Some(st.now));
    // Every stream off (HEARTBEAT refuses to go off: it stays at 1 Hz) and an upload running:
    // the deadline is at most the 1 s re-request away.
    let a = st.command(cmd::SET_MESSAGE_INTERVAL, [0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(511, result::ACCEPTED)]);
    st.send(request_data_stream(0, 0, false));
    for l in 1..MAX_LINKS as u8 {
        st.gs.link = l;
        st.send(request_data_stream(0, 0, false));
    }
    st.gs.link = 0;
    st.send(count_msg(3));
    let _ = st.run(10);
    drain(&mut st);
    let at = st.target.gcs.poll_at().unwrap();
    assert!(at <= st.now.plus_us(1_000_000), "{at:?}");
}

#[test]
fn set_home_position_message_sets_home() {
    let mut st = station();
    st.send(set_home_position(473_977_420, 85_455_940, 488_000));
    let out = st.run(20);
    assert!(out.iter().any(|m| matches!(m, MavMessage::HOME_POSITION(h) if h.altitude == 488_000)));
    assert_eq!(
        st.target.host.commands.last(),
        Some(&VehicleCommand::SetHome(Some(Position {
            lat_e7: 473_977_420,
            lon_e7: 85_455_940,
            alt_msl_m: 488.0
        })))
    );
    // Out of range: ignored.
    st.send(set_home_position(999_999_999, 0, 0));
    let n = st.target.host.commands.len();
    let _ = st.run(20);
    assert_eq!(st.target.host.commands.len(), n);
}

#[test]
fn timesync_requests_are_answered() {
    let mut st = station();
    st.send(timesync(0, 123_456_789));
    // A TIMESYNC answer (tc1 != 0) is not a request: ignored.
    st.send(timesync(5, 1));
    let now_ns = st.now.0 as i64 * 1000;
    let out = st.answers(20);
    let ts: Vec<_> = payloads!(out, MavMessage::TIMESYNC)
        .iter()
        .map(|t| (t.tc1, t.ts1, t.target_system))
        .collect();
    assert_eq!(ts, vec![(now_ns, 123_456_789, 255)]);
}

#[test]
fn sys_status_reports_the_shells_load() {
    let mut st = station();
    st.target.gcs.set_load_permille(4321);
    let out = st.run(1100);
    assert!(out.iter().any(|m| matches!(m, MavMessage::SYS_STATUS(s) if s.load == 1000)));
    st.target.gcs.set_load_permille(250);
    let out = st.run(1100);
    assert!(out.iter().any(|m| matches!(m, MavMessage::SYS_STATUS(s) if s.load == 250)));
}

#[test]
fn servo_output_raw_carries_the_pulses_the_shell_drives() {
    let mut st = station();
    // OUT1-8 as the board's output driver reported them, not the core's actuator order.
    let pulses = [1510, 1490, 1100, 1200, 1300, 1500, 1900, 1450];
    st.target.gcs.set_output_pulses_us(pulses);
    let a = st.command(cmd::SET_MESSAGE_INTERVAL, [36.0, 100_000.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(cmd::SET_MESSAGE_INTERVAL, result::ACCEPTED)]);
    let out = st.run(500);
    let got: Vec<[u16; 8]> = payloads!(out, MavMessage::SERVO_OUTPUT_RAW)
        .iter()
        .map(|s| {
            [
                s.servo1_raw,
                s.servo2_raw,
                s.servo3_raw,
                s.servo4_raw,
                s.servo5_raw,
                s.servo6_raw,
                s.servo7_raw,
                s.servo8_raw,
            ]
        })
        .collect();
    assert!(!got.is_empty() && got.iter().all(|p| *p == pulses), "{got:?}");
}

#[test]
fn home_position_goes_to_every_link_when_home_changes() {
    let mut st = station();
    let _ = st.run(50);
    // Home appears (e.g. set by arming): every link gets HOME_POSITION at once, not in 5 s.
    st.target.host.telemetry.home =
        Some(Position { lat_e7: 473_977_420, lon_e7: 85_455_940, alt_msl_m: 488.0 });
    let mut seen = [false; 2];
    for (i, link) in [0u8, 1].into_iter().enumerate() {
        st.gs.link = link;
        let out = st.run(if i == 0 { 300 } else { 0 });
        seen[i] =
            out.iter().any(|m| matches!(m, MavMessage::HOME_POSITION(h) if h.altitude == 488_000));
    }
    assert_eq!(seen, [true, true]);
    // Unchanged: no repeat before the 0.2 Hz stream.
    st.gs.link = 0;
    let out = st.run(1000);
    assert!(!out.iter().any(|m| matches!(m, MavMessage::HOME_POSITION(_))));
}

#[test]
fn system_time_carries_unix_time_once_the_shell_knows_it() {
    let mut st = station();
    let sys_time = |st: &mut St| payloads!(st.run(5100), MavMessage::SYSTEM_TIME).first().cloned();
    assert_eq!(sys_time(&mut st).unwrap().time_unix_usec, 0, "unknown");
    st.target.gcs.set_unix_boot_us(1_765_000_000_000_000);
    let t = sys_time(&mut st).unwrap();
    assert_eq!(t.time_unix_usec, 1_765_000_000_000_000 + t.time_boot_ms as u64 * 1000);
}

#[test]
fn autopilot_version_has_exactly_the_supported_capabilities() {
    use pacflyer_autopilot::mavlink::consts::capability as c;
    let mut st = station();
    st.target.gcs.set_uid(0x1234_5678_9abc);
    let a = st.command(cmd::REQUEST_MESSAGE, [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let v = payloads!(a, MavMessage::AUTOPILOT_VERSION).first().cloned().unwrap();
    // What the core handles, FTP (32) in this build (the `ftp` feature), the fence and rally
    // lists; not SET_ATTITUDE_TARGET (128), SET_POSITION_TARGET_* (256, 512), PARAM_UNION
    // (16): a ground station would try them.
    let lists = c::MISSION_FENCE | c::MISSION_RALLY;
    assert_eq!(
        v.capabilities,
        c::MISSION_FLOAT
            | c::PARAM_FLOAT
            | c::MISSION_INT
            | c::COMMAND_INT
            | c::MAVLINK2
            | c::FTP
            | lists
    );
    assert_eq!(v.uid, 0x1234_5678_9abc);
    let want = (env!("CARGO_PKG_VERSION_MAJOR").parse::<u32>().unwrap() << 24)
        | (env!("CARGO_PKG_VERSION_MINOR").parse::<u32>().unwrap() << 16)
        | (env!("CARGO_PKG_VERSION_PATCH").parse::<u32>().unwrap() << 8);
    assert_eq!(v.flight_sw_version, want, "major.minor.patch, type DEV");
    // REQUEST_AUTOPILOT_CAPABILITIES needs param1 = 1.
    let a = st.command(cmd::REQUEST_AUTOPILOT_CAPABILITIES, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(520, result::DENIED)]);
}

#[test]
fn command_int_runs_the_same_commands_as_command_long() {
    let mut st = station();
    let int = command_int;
    use pacflyer_autopilot::mavlink::consts::frame as fr;
    let cases: [(MavMessage, u16, u8); 6] = [
        (
            int(cmd::COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0], fr::MISSION, 0, 0, 0.0),
            400,
            result::ACCEPTED,
        ),
        (
            int(cmd::COMPONENT_ARM_DISARM, [7.0, 0.0, 0.0, 0.0], fr::MISSION, 0, 0, 0.0),
            400,
            result::DENIED,
        ),
        (
            int(cmd::DO_SET_MODE, [1.0, 19.0, 0.0, 0.0], fr::MISSION, 0, 0, 0.0),
            176,
            result::ACCEPTED,
        ),
        (
            int(cmd::DO_SET_HOME, [0.0; 4], fr::GLOBAL_INT, 473_977_420, 85_455_940, 488.0),
            179,
            result::ACCEPTED,
        ),
        // A relative home altitude cannot be resolved: refused, not misread as AMSL.
        (
            int(
                cmd::DO_SET_HOME,
                [0.0; 4],
                fr::GLOBAL_RELATIVE_ALT_INT,
                473_977_420,
                85_455_940,
                5.0,
            ),
            179,
            result::DENIED,
        ),
        (int(31_999, [0.0; 4], fr::MISSION, 0, 0, 0.0), 31_999, result::UNSUPPORTED),
    ];
    for (msg, command, want) in cases {
        st.send(msg);
        assert_eq!(acks(&st.answers(20)), vec![(command, want)], "command {command}");
    }
    assert_eq!(st.target.host.telemetry.mode, pacflyer_autopilot::modes::FlightMode::QLoiter);
    assert_eq!(st.target.host.telemetry.home.unwrap().alt_msl_m, 488.0);
}

#[test]
fn battery_state_in_sys_status_and_battery_status() {
    use pacflyer_autopilot::battery::{BatteryReport, Level};
    use pacflyer_autopilot::mavlink::consts::charge_state;
    let mut st = station();
    let mut cells = [0u16; pacflyer_autopilot::sensors::BATTERY_MAX_CELLS];
    cells[..4].copy_from_slice(&[4100, 4101, 4099, 4100]);
    st.target.host.telemetry.battery = Some(BatteryReport {
        voltage_v: 16.4,
        current_a: Some(31.25),
        consumed_mah: 1234.4,
        consumed_wh: 20.0,
        remaining_pct: Some(75),
        cells_mv: cells,
        healthy: true,
        failsafe: Level::Low,
    });
    let out = st.run(1100);
    let s = payloads!(out, MavMessage::SYS_STATUS).last().cloned().unwrap();
    assert_eq!((s.voltage_battery, s.current_battery, s.battery_remaining), (16_400, 3125, 75));
    let b = payloads!(out, MavMessage::BATTERY_STATUS).last().cloned().unwrap();
    assert_eq!(&b.voltages[..5], &[4100, 4101, 4099, 4100, u16::MAX]);
    assert_eq!((b.current_consumed, b.energy_consumed), (1234, 720));
    assert_eq!((b.battery_remaining, b.charge_state), (75, charge_state::LOW));
    // A monitor without cells or current: the pack voltage in cell 0, the rest unknown.
    st.target.host.telemetry.battery = Some(BatteryReport {
        voltage_v: 12.6,
        current_a: None,
        cells_mv: [0; pacflyer_autopilot::sensors::BATTERY_MAX_CELLS],
        remaining_pct: None,
        healthy: true,
        failsafe: Level::None,
        ..BatteryReport::default()
    });
    let b = payloads!(st.run(1100), MavMessage::BATTERY_STATUS).last().cloned().unwrap();
    assert_eq!((b.voltages[0], b.voltages[1]), (12_600, u16::MAX));
    assert_eq!((b.current_battery, b.current_consumed, b.battery_remaining), (-1, -1, -1));
    assert_eq!(b.charge_state, charge_state::OK);
}

#[test]
fn invalid_mission_type_is_ignored_not_echoed() {
    let mut st = station();
    for mission_type in [3u8, 77] {
        st.send(mission_request_list(mission_type));
        assert!(st.answers(50).is_empty(), "no reply carries mission_type {mission_type}");
    }
    st.send(mission_request_list(2));
    let a = st.answers(50);
    assert!(
        matches!(a.as_slice(), [MavMessage::MISSION_COUNT(c)] if c.mission_type == 2 && c.count == 0)
    );
}

/// The station's clock jumps to the ground side's next deadline: an idle link costs one
/// update per stream message due, not one per fixed step, and every heartbeat still comes.
#[test]
fn station_clock_jumps_to_the_deadlines() {
    let mut st = station();
    let msgs = st.run(10_000);
    let heartbeats = msgs.iter().filter(|m| matches!(m, MavMessage::HEARTBEAT(_))).count();
    assert_eq!(heartbeats, 11, "1 Hz over 10 s, first at t=0");
    let messages = msgs.len() as u64;
    assert!(st.updates <= messages + 1, "{} updates for {messages} messages", st.updates);
    // A 10 ms step would be 1000 updates; the streams' deadlines are about 40.
    assert!(st.updates < 100, "{} updates", st.updates);
}

// --- MAVLink FTP (gcs/ftp.rs) ---

use pacflyer_autopilot::gcs::ftp::{err, op, DATA_LEN};
use pacflyer_autopilot::gcs::param_pck;

/// An FTP request from the ground station (system 255) to us.
fn ftp(seq: u16, session: u8, opcode: u8, size: u8, offset: u32, data: &[u8]) -> MavMessage {
    let mut payload = [0u8; 251];
    payload[..2].copy_from_slice(&seq.to_le_bytes());
    payload[2] = session;
    payload[3] = opcode;
    payload[4] = size;
    payload[8..12].copy_from_slice(&offset.to_le_bytes());
    payload[12..12 + data.len()].copy_from_slice(data);
    MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: 1,
        target_component: 1,
        payload,
    })
}

fn ftp_name(seq: u16, session: u8, opcode: u8, name: &str) -> MavMessage {
    ftp(seq, session, opcode, name.len() as u8, 0, name.as_bytes())
}

/// A reply's header and data.
#[derive(Debug, Clone, PartialEq)]
struct FtpReply {
    seq: u16,
    session: u8,
    opcode: u8,
    req_opcode: u8,
    burst_complete: bool,
    offset: u32,
    data: Vec<u8>,
}

fn ftp_replies(msgs: &[MavMessage]) -> Vec<FtpReply> {
    payloads!(msgs, MavMessage::FILE_TRANSFER_PROTOCOL)
        .iter()
        .map(|m| {
            assert_eq!((m.target_system, m.target_component), (255, 190), "addressed to us");
            let p = &m.payload;
            let size = p[4] as usize;
            assert!(size <= DATA_LEN);
            FtpReply {
                seq: u16::from_le_bytes([p[0], p[1]]),
                session: p[2],
                opcode: p[3],
                req_opcode: p[5],
                burst_complete: p[6] != 0,
                offset: u32::from_le_bytes([p[8], p[9], p[10], p[11]]),
                data: p[12..12 + size].to_vec(),
            }
        })
        .collect()
}

/// Sends `msg`, runs 50 ms, and returns the one FTP reply.
fn ftp_one(st: &mut St, msg: MavMessage) -> FtpReply {
    st.send(msg);
    let r = ftp_replies(&st.run(50));
    assert_eq!(r.len(), 1, "{r:?}");
    r[0].clone()
}

fn nak(code: u8) -> (u8, Vec<u8>) {
    (op::NAK, vec![code])
}

/// A decoded entry: name, value, default.
type Entry = (String, f32, Option<f32>);

/// Decodes a param.pck as MAVProxy's param_ftp module does: (name, value, default).
fn decode_pck(data: &[u8]) -> (u16, usize, Vec<Entry>) {
    let magic = u16::from_le_bytes([data[0], data[1]]);
    let total = u16::from_le_bytes([data[4], data[5]]) as usize;
    let with_defaults = magic == param_pck::MAGIC_WITH_DEFAULTS;
    let (mut d, mut last, mut out) = (&data[6..], Vec::new(), Vec::new());
    loop {
        while d.first() == Some(&0) {
            d = &d[1..];
        }
        if d.is_empty() {
            break;
        }
        let has_default = with_defaults && d[0] & 0x10 != 0;
        let name_len = (d[1] >> 4) as usize + 1;
        let mut name: Vec<u8> = last[..(d[1] & 0x0f) as usize].to_vec();
        name.extend_from_slice(&d[2..2 + name_len]);
        let v = 2 + name_len;
        let value = f32::from_le_bytes(d[v..v + 4].try_into().unwrap());
        let default = has_default.then(|| f32::from_le_bytes(d[v + 4..v + 8].try_into().unwrap()));
        d = &d[v + if has_default { 8 } else { 4 }..];
        last = name.clone();
        out.push((String::from_utf8(name).unwrap(), value, default));
    }
    (magic, total, out)
}

#[test]
fn ftp_param_file_by_burst_read_equals_the_parameter_table() {
    let mut st = station();
    st.target.host.params.set(ParamId::Q_A_RAT_PIT_P, 9.5).unwrap();
    // MAVProxy's default parameter fetch: a random session, open, one burst, terminate.
    let open =
        ftp_one(&mut st, ftp_name(0, 77, op::OPEN_FILE_RO, "@PARAM/param.pck?withdefaults=1"));
    assert_eq!(
        (open.seq, open.session, open.opcode, open.req_opcode),
        (1, 77, op::ACK, op::OPEN_FILE_RO)
    );
    let size = u32::from_le_bytes(open.data[..4].try_into().unwrap());
    st.send(ftp(1, 77, op::BURST_READ_FILE, DATA_LEN as u8, 0, &[]));
    let burst = ftp_replies(&st.run(100));
    let (last, packets) = burst.split_last().unwrap();
    // Packets count on from the request's seq_number, at consecutive offsets.
    let mut file = Vec::new();
    for (i, p) in packets.iter().enumerate() {
        assert_eq!((p.seq, p.opcode, p.req_opcode), (2 + i as u16, op::ACK, op::BURST_READ_FILE));
        assert_eq!(p.offset as usize, file.len());
        assert_eq!(p.burst_complete, i == packets.len() - 1, "only the short last packet ends it");
        file.extend_from_slice(&p.data);
    }
    assert!(packets.last().unwrap().data.len() < DATA_LEN);
    assert_eq!((last.opcode, last.data.clone()), nak(err::EOF));
    assert_eq!(last.offset as usize, file.len(), "EOF NAK at the end offset");
    assert_eq!(file.len() as u32, size, "the open's size is the file's");
    let (magic, total, entries) = decode_pck(&file);
    assert_eq!((magic, total, entries.len()), (param_pck::MAGIC_WITH_DEFAULTS, COUNT, COUNT));
    for (i, (name, value, default)) in entries.iter().enumerate() {
        assert_eq!(name, def(i).unwrap().name.as_str());
        assert_eq!(*value, st.target.host.params.get_index(i).unwrap(), "{name}");
        assert_eq!(*default, Some(def(i).unwrap().default));
    }
    // A lost packet re-read by ReadFile gives the same bytes.
    let r = ftp_one(&mut st, ftp(30, 77, op::READ_FILE, DATA_LEN as u8, DATA_LEN as u32, &[]));
    assert_eq!((r.seq, r.opcode, r.offset), (31, op::ACK, DATA_LEN as u32));
    assert_eq!(r.data, file[DATA_LEN..2 * DATA_LEN]);
    let eof = ftp_one(&mut st, ftp(31, 77, op::READ_FILE, DATA_LEN as u8, size, &[]));
    assert_eq!((eof.opcode, eof.data), nak(err::EOF));
    // The CRC is ArduPilot's crc_crc32 of the bytes a client gets.
    let crc =
        ftp_one(&mut st, ftp_name(32, 77, op::CALC_FILE_CRC32, "@PARAM/param.pck?withdefaults=1"));
    assert_eq!(crc.data, param_pck::crc32(0, &file).to_le_bytes());
    let t = ftp_one(&mut st, ftp(33, 77, op::TERMINATE_SESSION, 0, 0, &[]));
    assert_eq!((t.seq, t.opcode), (34, op::ACK));
    let r = ftp_one(&mut st, ftp(34, 77, op::READ_FILE, 10, 0, &[]));
    assert_eq!((r.opcode, r.data), nak(err::INVALID_SESSION), "closed");
}

#[test]
fn ftp_lists_the_root_and_the_parameter_directory() {
    let mut st = station();
    let root = ftp_one(&mut st, ftp_name(0, 1, op::LIST_DIRECTORY, "/"));
    assert_eq!((root.opcode, root.data.clone()), (op::ACK, b"D@PARAM\0".to_vec()));
    let more = ftp_one(&mut st, ftp(1, 1, op::LIST_DIRECTORY, 1, 1, b"/"));
    assert_eq!((more.opcode, more.data), nak(err::EOF), "one entry");
    let dir = ftp_one(&mut st, ftp_name(2, 1, op::LIST_DIRECTORY, "@PARAM/"));
    let len = param_pck::len(Default::default(), DATA_LEN as u32);
    assert_eq!(dir.data, format!("Fparam.pck\t{len}\0").into_bytes());
    let sys = ftp_one(&mut st, ftp_name(3, 1, op::LIST_DIRECTORY, "@SYS"));
    assert_eq!((sys.opcode, sys.data), nak(err::FILE_NOT_FOUND), "no @SYS files yet");
}

#[test]
fn ftp_refuses_with_the_right_naks() {
    let mut st = station();
    let cases: Vec<(MavMessage, (u8, Vec<u8>))> = vec![
        (ftp(0, 3, op::READ_FILE, 10, 0, &[]), nak(err::INVALID_SESSION)),
        (ftp(0, 3, op::BURST_READ_FILE, 10, 0, &[]), nak(err::INVALID_SESSION)),
        (ftp_name(0, 3, op::OPEN_FILE_RO, "@PARAM/nothing"), nak(err::FILE_NOT_FOUND)),
        (ftp_name(0, 3, op::OPEN_FILE_RO, "@PARAM"), nak(err::FILE_NOT_FOUND)),
        (
            ftp_name(0, 3, op::OPEN_FILE_RO, "@PARAM/param.pck?withdefaults=7"),
            (op::NAK, vec![err::FAIL_ERRNO, 22]),
        ),
        (ftp(0, 3, op::OPEN_FILE_RO, 0, 0, &[]), nak(err::INVALID_DATA_SIZE)),
        (ftp(0, 3, op::OPEN_FILE_RO, 240, 0, &[]), nak(err::INVALID_DATA_SIZE)),
        (ftp(0, 3, op::OPEN_FILE_RO, 4, 0, b"ab\0c"), nak(err::INVALID_DATA_SIZE)),
        (ftp_name(0, 3, op::CREATE_FILE, "x.txt"), nak(err::FILE_PROTECTED)),
        (ftp(0, 3, op::WRITE_FILE, 3, 0, b"abc"), nak(err::FILE_PROTECTED)),
        (ftp_name(0, 3, op::REMOVE_FILE, "@PARAM/param.pck"), nak(err::FILE_PROTECTED)),
        (ftp_name(0, 3, op::CREATE_DIRECTORY, "logs"), nak(err::FILE_PROTECTED)),
        (ftp(0, 3, 16, 1, 0, b"/"), nak(err::UNKNOWN_COMMAND)),
        (ftp(0, 3, 200, 0, 0, &[]), nak(err::UNKNOWN_COMMAND)),
    ];
    for (i, (msg, (opcode, data))) in cases.into_iter().enumerate() {
        let seq = 100 + i as u16;
        let msg = match msg {
            MavMessage::FILE_TRANSFER_PROTOCOL(mut m) => {
                m.payload[..2].copy_from_slice(&seq.to_le_bytes());
                MavMessage::FILE_TRANSFER_PROTOCOL(m)
            }
            m => m,
        };
        let r = ftp_one(&mut st, msg);
        assert_eq!((r.seq, r.opcode, r.data), (seq + 1, opcode, data), "case {i}");
    }
    // Replies to us are not answered; requests for another system neither.
    st.send(ftp(0, 3, op::ACK, 0, 0, &[]));
    let mut other = ftp(0, 3, op::NONE, 0, 0, &[]);
    if let MavMessage::FILE_TRANSFER_PROTOCOL(m) = &mut other {
        m.target_system = 9;
    }
    st.send(other);
    assert!(ftp_replies(&st.run(50)).is_empty());
}

#[test]
fn ftp_sessions_are_bounded_and_a_lost_open_ack_is_resent() {
    use pacflyer_autopilot::gcs::ftp::SESSIONS;
    let mut st = station();
    let name = "@PARAM/param.pck";
    for s in 0..SESSIONS as u8 {
        assert_eq!(ftp_one(&mut st, ftp_name(5, s, op::OPEN_FILE_RO, name)).opcode, op::ACK);
    }
    let full = ftp_one(&mut st, ftp_name(5, 200, op::OPEN_FILE_RO, name));
    assert_eq!((full.opcode, full.data), nak(err::NO_SESSIONS_AVAILABLE));
    // The same open again (its ACK lost): ACKed; a second file on a session: refused.
    assert_eq!(ftp_one(&mut st, ftp_name(5, 0, op::OPEN_FILE_RO, name)).opcode, op::ACK);
    let again = ftp_one(&mut st, ftp_name(6, 0, op::OPEN_FILE_RO, name));
    assert_eq!((again.opcode, again.data), nak(err::FAIL));
    // After 3 s idle a session may be taken over (ArduPilot); a reset frees all of a client's.
    st.run(3100);
    assert_eq!(ftp_one(&mut st, ftp_name(5, 200, op::OPEN_FILE_RO, name)).opcode, op::ACK);
    assert_eq!(ftp_one(&mut st, ftp(0, 0, op::RESET_SESSIONS, 0, 0, &[])).opcode, op::ACK);
    for s in 0..SESSIONS as u8 {
        assert_eq!(ftp_one(&mut st, ftp_name(9, 100 + s, op::OPEN_FILE_RO, name)).opcode, op::ACK);
    }
}

#[test]
fn ftp_burst_is_paced_on_a_slow_link_and_streams_go_on() {
    let mut st = station();
    st.target.gcs.set_link_bandwidth(0, 5760); // 57600 baud
    st.send(request_data_stream(0, 4, true));
    st.run(10);
    ftp_one(&mut st, ftp_name(0, 5, op::OPEN_FILE_RO, "@PARAM/param.pck"));
    st.send(ftp(1, 5, op::BURST_READ_FILE, DATA_LEN as u8, 0, &[]));
    let start = st.now;
    let mut times = Vec::new();
    let mut streams = 0;
    for _ in 0..400 {
        let frames = st.run_frames(10);
        for f in &frames {
            match &f.msg {
                MavMessage::FILE_TRANSFER_PROTOCOL(_) => times.push(st.now.since(start)),
                m if pacflyer_testkit::station::is_stream(m) => streams += 1,
                _ => {}
            }
        }
    }
    assert!(times.len() > 3, "{times:?}");
    // One 266-byte packet per three packet times: 3 * 266 / 5760 s = 139 ms apart (the EOF
    // NAK follows the short last packet sooner: it waits three times that packet's length).
    for w in times[..times.len() - 1].windows(2) {
        assert!(w[1] - w[0] >= 130_000, "{times:?}");
    }
    assert!(streams > 20, "telemetry between the packets: {streams}");
}

// ---------------------------------------------------------------- fence and rally lists

const FENCE: u8 = pacflyer_autopilot::mavlink::consts::mission_type::FENCE;
const RALLY: u8 = pacflyer_autopilot::mavlink::consts::mission_type::RALLY;

fn list_item(
    mission_type: u8,
    seq: u16,
    command: u16,
    param1: f32,
    lat_e7: i32,
    z: f32,
) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        param1,
        param2: 0.0,
        param4: 0.0,
        command,
        z,
        mission_type,
        frame: pacflyer_autopilot::mavlink::consts::frame::GLOBAL_INT,
        ..wp(seq, lat_e7)
    }
}

/// A return point, a square inclusion polygon and an exclusion circle.
fn fence_list() -> Vec<MISSION_ITEM_INT_DATA> {
    let v =
        |seq, lat| list_item(FENCE, seq, cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION, 4.0, lat, 0.0);
    vec![
        list_item(FENCE, 0, cmd::NAV_FENCE_RETURN_POINT, 0.0, 473_977_420, 40.0),
        v(1, 473_900_000),
        v(2, 474_000_000),
        v(3, 474_000_001),
        v(4, 473_900_001),
        list_item(FENCE, 5, cmd::NAV_FENCE_CIRCLE_EXCLUSION, 25.0, 473_950_000, 0.0),
    ]
}

fn rally_list(n: u16) -> Vec<MISSION_ITEM_INT_DATA> {
    (0..n)
        .map(|i| {
            list_item(
                RALLY,
                i,
                cmd::NAV_RALLY_POINT,
                0.0,
                473_977_420 + 5000 * i as i32,
                60.0 + i as f32,
            )
        })
        .collect()
}

/// Uploads list `items` (their `mission_type`) answering each request: the MISSION_ACK
/// results and every answer seen.
fn upload_list(st: &mut St, items: &[MISSION_ITEM_INT_DATA]) -> (Vec<u8>, Vec<MavMessage>) {
    let mtype = items[0].mission_type;
    st.send(mission_count(items.len() as u16, mtype));
    let (mut acks, mut all) = (Vec::new(), Vec::new());
    for _ in 0..=items.len() {
        let a = st.answers(20);
        for m in &a {
            match m {
                MavMessage::MISSION_REQUEST_INT(r) => assert_eq!(r.mission_type, mtype),
                MavMessage::MISSION_ACK(r) => assert_eq!(r.mission_type, mtype),
                _ => {}
            }
        }
        acks.extend(mission_acks(&a));
        let next = requested(&a).last().copied();
        all.extend(a);
        match next {
            Some(seq) => st.send(MavMessage::MISSION_ITEM_INT(items[seq as usize].clone())),
            None => break,
        }
    }
    (acks, all)
}

fn download_list(st: &mut St, mission_type: u8) -> Vec<MISSION_ITEM_INT_DATA> {
    st.send(mission_request_list(mission_type));
    let counts = payloads!(st.answers(20), MavMessage::MISSION_COUNT);
    let c = counts.first().expect("MISSION_COUNT");
    assert_eq!(c.mission_type, mission_type);
    let mut items = Vec::new();
    for seq in 0..c.count {
        st.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: 1,
            target_component: 1,
            mission_type,
        }));
        items.extend(payloads!(st.answers(20), MavMessage::MISSION_ITEM_INT));
    }
    items
}

fn same_list_item(a: &MISSION_ITEM_INT_DATA, b: &MISSION_ITEM_INT_DATA) -> bool {
    (a.seq, a.command, a.frame, a.x, a.y, a.z, a.param1, a.mission_type, a.autocontinue)
        == (b.seq, b.command, b.frame, b.x, b.y, b.z, b.param1, b.mission_type, b.autocontinue)
}

fn texts_of(msgs: &[MavMessage]) -> Vec<String> {
    payloads!(msgs, MavMessage::STATUSTEXT)
        .iter()
        .map(|t| t.text.to_str().unwrap().to_string())
        .collect()
}

#[test]
fn fence_and_rally_round_trip_beside_the_mission_and_survive_a_restart() {
    let mut st = station();
    assert_eq!(upload(&mut st, &mission(4)), vec![mr::ACCEPTED]);
    let fence = fence_list();
    assert_eq!(upload_list(&mut st, &fence).0, vec![mr::ACCEPTED]);
    let rally = rally_list(3);
    assert_eq!(upload_list(&mut st, &rally).0, vec![mr::ACCEPTED]);
    assert_eq!(st.target.host.list_changes, vec![ListKind::Fence, ListKind::Rally]);
    assert_eq!(st.target.host.mission_changes, 1, "fence and rally uploads leave the mission");
    for _ in 0..2 {
        let got = download_list(&mut st, FENCE);
        assert_eq!(got.len(), fence.len());
        for (a, b) in got.iter().zip(&fence) {
            assert!(same_list_item(a, b), "{a:?} != {b:?}");
        }
        let got = download_list(&mut st, RALLY);
        assert_eq!(got.len(), 3);
        for (a, b) in got.iter().zip(&rally) {
            assert!(same_list_item(a, b), "{a:?} != {b:?}");
        }
        let m = download(&mut st);
        assert_eq!(m.len(), 4);
        assert!(same_item(&m[3], &mission(4)[3]));
        // Again after a restart over the same storage.
        st.target.host.reload();
        st.target.gcs = Gcs::new(&st.target.host.params);
    }
    // A new mission leaves the fence and rally points.
    assert_eq!(upload(&mut st, &mission(6)), vec![mr::ACCEPTED]);
    assert_eq!(download_list(&mut st, FENCE).len(), fence.len());
    assert_eq!(download_list(&mut st, RALLY).len(), 3);
    // Out of range, and with a type of its own.
    st.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq: 3,
        target_system: 1,
        target_component: 1,
        mission_type: RALLY,
    }));
    let a = payloads!(st.answers(20), MavMessage::MISSION_ACK);
    assert_eq!((a[0].mavtype, a[0].mission_type), (mr::INVALID_SEQUENCE, RALLY));
}

#[test]
fn bad_fence_is_refused_with_its_reason_and_the_old_fence_stays() {
    let mut st = station();
    let good = fence_list();
    assert_eq!(upload_list(&mut st, &good).0, vec![mr::ACCEPTED]);
    let v = |seq, n| {
        list_item(
            FENCE,
            seq,
            cmd::NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
            n,
            473_950_000 + seq as i32,
            0.0,
        )
    };
    let cases: Vec<(Vec<MISSION_ITEM_INT_DATA>, u8, &str)> = vec![
        (vec![v(0, 2.0), v(1, 2.0)], mr::INVALID_PARAM1, "Fence: polygon needs 3 or more vertices"),
        (
            vec![v(0, 3.0), v(1, 3.0), v(2, 4.0)],
            mr::INVALID_PARAM1,
            "Fence: polygon vertex count mismatch",
        ),
        (vec![v(0, 5.0), v(1, 5.0), v(2, 5.0)], mr::INVALID_PARAM1, "Fence: polygon incomplete"),
        (
            vec![list_item(FENCE, 0, cmd::NAV_FENCE_CIRCLE_INCLUSION, 0.0, 473_950_000, 0.0)],
            mr::INVALID_PARAM1,
            "Fence: circle radius must be > 0",
        ),
        (
            vec![list_item(FENCE, 0, cmd::NAV_FENCE_CIRCLE_INCLUSION, 10.0, 910_000_000, 0.0)],
            mr::INVALID_PARAM5_X,
            "Fence/rally: position out of range",
        ),
    ];
    for (items, result, text) in cases {
        let (acks, all) = upload_list(&mut st, &items);
        assert_eq!(acks, vec![result], "{text}");
        assert!(texts_of(&all).iter().any(|t| t == text), "{text:?} not in {:?}", texts_of(&all));
        let got = download_list(&mut st, FENCE);
        assert_eq!(got.len(), good.len(), "the old fence stays");
        assert!(got.iter().zip(&good).all(|(a, b)| same_list_item(a, b)));
    }
    // A mission item in a rally list, a rally point in the fence.
    let mut wrong = rally_list(1);
    wrong[0].command = cmd::NAV_WAYPOINT;
    assert_eq!(upload_list(&mut st, &wrong).0, vec![mr::UNSUPPORTED]);
    let mut wrong = rally_list(1);
    wrong[0].mission_type = FENCE;
    assert_eq!(upload_list(&mut st, &wrong).0, vec![mr::UNSUPPORTED]);
    assert_eq!(st.target.host.list_changes, vec![ListKind::Fence]);
}

#[test]
fn list_limits_are_stated_and_an_abandoned_fence_upload_keeps_the_old_one() {
    let mut st = station();
    let good = fence_list();
    assert_eq!(upload_list(&mut st, &good).0, vec![mr::ACCEPTED]);
    for (mtype, max, word) in [(FENCE, 12, "Fence"), (RALLY, 5, "Rally")] {
        st.send(mission_count(max + 1, mtype));
        let a = st.answers(20);
        assert_eq!(mission_acks(&a), vec![mr::NO_SPACE]);
        let want = format!("{word} too big: max {max} items");
        assert!(texts_of(&a).contains(&want), "{want:?} not in {:?}", texts_of(&a));
    }
    // The largest fence the board holds, abandoned after half of it: the old one stays,
    // also when the store would have to make room.
    let v = |seq| {
        list_item(
            FENCE,
            seq,
            cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            12.0,
            473_900_000 + seq as i32,
            0.0,
        )
    };
    let big: Vec<_> = (0..12).map(v).collect();
    assert_eq!(upload_list(&mut st, &big).0, vec![mr::ACCEPTED]);
    let other: Vec<_> = (0..12).map(|seq| MISSION_ITEM_INT_DATA { y: 1, ..v(seq) }).collect();
    st.send(mission_count(12, FENCE));
    for seq in 0..6 {
        let a = st.answers(20);
        assert_eq!(requested(&a), vec![seq]);
        st.send(MavMessage::MISSION_ITEM_INT(other[seq as usize].clone()));
    }
    let a = st.answers(9000);
    assert_eq!(mission_acks(&a), vec![mr::OPERATION_CANCELLED]);
    assert_eq!(payloads!(a, MavMessage::MISSION_ACK)[0].mission_type, FENCE);
    st.target.host.reload();
    let got = download_list(&mut st, FENCE);
    assert_eq!(got.len(), 12, "the old fence survives the abandoned upload and a restart");
    assert!(got.iter().zip(&big).all(|(a, b)| same_list_item(a, b)));
}

#[test]
fn clear_one_list_or_all() {
    let mut st = station();
    assert_eq!(upload(&mut st, &mission(3)), vec![mr::ACCEPTED]);
    assert_eq!(upload_list(&mut st, &fence_list()).0, vec![mr::ACCEPTED]);
    assert_eq!(upload_list(&mut st, &rally_list(2)).0, vec![mr::ACCEPTED]);
    let clear = |mission_type| {
        MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
            target_system: 1,
            target_component: 1,
            mission_type,
        })
    };
    st.send(clear(RALLY));
    let a = payloads!(st.answers(20), MavMessage::MISSION_ACK);
    assert_eq!((a[0].mavtype, a[0].mission_type), (mr::ACCEPTED, RALLY));
    assert_eq!(download_list(&mut st, RALLY).len(), 0);
    assert_eq!(download_list(&mut st, FENCE).len(), 6);
    assert_eq!(download(&mut st).len(), 3);
    // An empty upload (count 0) clears the fence too.
    st.send(mission_count(0, FENCE));
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::ACCEPTED]);
    assert_eq!(download_list(&mut st, FENCE).len(), 0);
    assert_eq!(upload_list(&mut st, &fence_list()).0, vec![mr::ACCEPTED]);
    st.send(clear(255));
    let a = payloads!(st.answers(20), MavMessage::MISSION_ACK);
    assert_eq!(a.len(), 1);
    assert_eq!((a[0].mavtype, a[0].mission_type), (mr::ACCEPTED, 255));
    assert_eq!(download_list(&mut st, FENCE).len(), 0);
    assert_eq!(download(&mut st).len(), 1, "only home is left");
    // An upload of type ALL is refused.
    st.send(mission_count(2, 255));
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::UNSUPPORTED]);
}

/// A vehicle without logs (the fake's RAM storage has no log store; the board build has no
/// log support at all) answers a log list with the protocol's one entry for none, as
/// ArduPilot does, so MAVProxy says "No logs" instead of waiting.
#[test]
fn a_log_list_without_logs_is_one_empty_entry() {
    let mut st = station();
    st.send(MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
        start: 0,
        end: 0xFFFF,
        target_system: 1,
        target_component: 1,
    }));
    let out = st.answers(20);
    let entries: Vec<_> = payloads!(out, MavMessage::LOG_ENTRY)
        .iter()
        .map(|e| (e.id, e.num_logs, e.last_log_num, e.size))
        .collect();
    assert_eq!(entries, vec![(0, 0, 0, 0)]);
}
