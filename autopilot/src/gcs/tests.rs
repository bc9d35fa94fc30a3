//! Protocol tests against a fake host, on a virtual clock, through real MAVLink bytes.

use super::*;
use crate::mavlink::consts::{cmd, mission_result as mr, result};
use crate::mavlink::frame::{FrameParser, Version};
use crate::mavlink::messages::*;
use crate::mission::MissionStore;
use crate::params::{def, ParamError, ParamId, Params, COUNT};
use crate::sensors::RcInput;
use crate::storage::RamStorage;
use mavlink_core::types::CharArray;

pub(crate) struct FakeHost {
    pub params: Params,
    pub storage: RamStorage<4096>,
    pub telemetry: Telemetry,
    pub commands: Vec<VehicleCommand>,
    pub refuse: Option<Refusal>,
    pub rc: Vec<RcInput>,
    pub texts: Vec<(u8, &'static str)>,
    pub mission_changes: usize,
    pub saved: Vec<usize>,
    pub mission: MissionStore,
}

impl FakeHost {
    pub fn new() -> Self {
        let mut t = Telemetry::initial();
        t.system_status = crate::mavlink::consts::mav_state::STANDBY;
        FakeHost {
            params: Params::defaults(),
            storage: RamStorage::new(),
            telemetry: t,
            commands: Vec::new(),
            refuse: None,
            rc: Vec::new(),
            texts: Vec::new(),
            mission_changes: 0,
            saved: Vec::new(),
            mission: MissionStore::load(&mut RamStorage::<4096>::new(), Params::storage_size()),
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
    fn handle_rc(&mut self, _now: Micros, rc: &RcInput) {
        self.rc.push(*rc);
        self.telemetry.rc = Some(*rc);
    }
    fn telemetry(&self, _now: Micros, out: &mut Telemetry) {
        *out = self.telemetry;
    }
    fn poll_text(&mut self) -> Option<(u8, &'static str)> {
        if self.texts.is_empty() {
            None
        } else {
            Some(self.texts.remove(0))
        }
    }
    fn mission(&mut self) -> crate::mission::Mission<'_> {
        crate::mission::Mission { store: &mut self.mission, storage: &mut self.storage }
    }
    fn mission_changed(&mut self, _now: Micros) {
        self.mission_changes += 1;
    }
}

/// A scripted ground station: system 255, component 190 (MAVProxy's ids), speaking bytes.
pub(crate) struct Station {
    pub gcs: Gcs,
    pub host: FakeHost,
    pub now: Micros,
    seq: u8,
    parser: FrameParser,
    pub link: LinkId,
}

impl Station {
    pub fn new() -> Self {
        let mut host = FakeHost::new();
        let params = host.params.clone();
        params.save(&mut host.storage, 0).unwrap();
        host.mission = MissionStore::load(&mut host.storage, Params::storage_size());
        Station {
            gcs: Gcs::new(&params),
            host,
            now: Micros(1_000_000),
            seq: 0,
            parser: FrameParser::new(),
            link: 0,
        }
    }

    /// Sends `msg` as bytes on the current link.
    pub fn send(&mut self, msg: MavMessage) {
        let mut buf = [0u8; 300];
        let n = crate::mavlink::frame::serialize(self.seq, 255, 190, &msg, &mut buf).unwrap();
        self.seq = self.seq.wrapping_add(1);
        self.gcs.handle_link_bytes(self.now, self.link, &buf[..n], &mut self.host);
    }

    /// Advances the clock by `ms` in 10 ms core updates, collecting everything sent on the
    /// current link (decoded from the bytes).
    pub fn run(&mut self, ms: u64) -> Vec<MavMessage> {
        let mut out = Vec::new();
        let end = self.now.plus_us(ms * 1000);
        loop {
            self.gcs.update(self.now, &mut self.host);
            let mut buf = [0u8; 300];
            while let Some(n) = self.gcs.poll_link_bytes(self.link, &mut buf, &mut self.host) {
                let mut bytes = &buf[..n];
                let (h, m) = self.parser.parse(&mut bytes).expect("own frame parses");
                assert_eq!((h.system_id, h.component_id, h.version), (1, 1, Version::V2));
                out.push(m);
            }
            if self.now >= end {
                break;
            }
            self.now = self.now.plus_us(10_000);
        }
        out
    }

    /// Runs `ms` and returns the messages that are not periodic telemetry.
    pub fn answers(&mut self, ms: u64) -> Vec<MavMessage> {
        self.run(ms).into_iter().filter(|m| !is_stream(m)).collect()
    }

    pub fn command(&mut self, command: u16, p: [f32; 7]) -> Vec<MavMessage> {
        self.send(crate::mavlink::command_long((1, 1), command, &p));
        self.run(20)
    }
}

pub(crate) fn is_stream(m: &MavMessage) -> bool {
    let id = mavlink_core::Message::message_id(m);
    streams::Stream::from_message_id(id).is_some()
}

pub(crate) fn acks(msgs: &[MavMessage]) -> Vec<(u16, u8)> {
    msgs.iter()
        .filter_map(|m| match m {
            MavMessage::COMMAND_ACK(a) => Some((a.command, a.result)),
            _ => None,
        })
        .collect()
}

fn name16(s: &str) -> CharArray<16> {
    let mut b = [0u8; 16];
    b[..s.len()].copy_from_slice(s.as_bytes());
    CharArray::new(b)
}

// ---------------------------------------------------------------- heartbeat and streams

#[test]
fn heartbeat_identifies_as_arduplane_vtol() {
    let mut st = Station::new();
    let msgs = st.run(3000);
    let hbs: Vec<_> = msgs
        .iter()
        .filter_map(|m| match m {
            MavMessage::HEARTBEAT(h) => Some(h.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(hbs.len(), 4, "1 Hz over 3 s, first at t=0");
    let h = &hbs[0];
    assert_eq!((h.mavtype, h.autopilot, h.mavlink_version), (21, 3, 3));
    assert_eq!(h.custom_mode, FlightMode::QStabilize.number());
    assert_eq!(h.base_mode & 1, 1, "CUSTOM_MODE_ENABLED");
    assert_eq!(h.base_mode & 128, 0, "disarmed");
    assert_eq!(h.system_status, crate::mavlink::consts::mav_state::STANDBY);
}

use crate::modes::FlightMode;

#[test]
fn request_data_stream_and_message_interval_change_rates() {
    let mut st = Station::new();
    let count = |msgs: &[MavMessage], id: u32| {
        msgs.iter().filter(|m| mavlink_core::Message::message_id(*m) == id).count()
    };
    let base = st.run(2000);
    assert_eq!(count(&base, 30), 9, "ATTITUDE default 4 Hz over 2 s (+1 at t=0)");
    st.send(MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
        req_message_rate: 10,
        target_system: 1,
        target_component: 1,
        req_stream_id: crate::mavlink::consts::data_stream::EXTRA1,
        start_stop: 1,
    }));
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
    let mut st = Station::new();
    st.link = 1;
    st.send(MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
        req_message_rate: 0,
        target_system: 1,
        target_component: 1,
        req_stream_id: 0,
        start_stop: 0,
    }));
    let on1 = st.run(2000);
    st.link = 0;
    let on0 = st.run(2000);
    let att = |v: &[MavMessage]| v.iter().filter(|m| matches!(m, MavMessage::ATTITUDE(_))).count();
    assert_eq!(att(&on1), 0);
    assert!(att(&on0) >= 8);
    // Separate sequence numbers: link 1 sent only heartbeats, link 0 much more.
    let s0 = st.gcs.link_stats(0).unwrap().tx_frames;
    let s1 = st.gcs.link_stats(1).unwrap().tx_frames;
    assert!(s0 > s1 && s1 >= 2, "{s0} {s1}");
}

// ---------------------------------------------------------------- parameters

fn param_values(msgs: &[MavMessage]) -> Vec<PARAM_VALUE_DATA> {
    msgs.iter()
        .filter_map(|m| match m {
            MavMessage::PARAM_VALUE(p) => Some(p.clone()),
            _ => None,
        })
        .collect()
}

#[test]
fn param_list_streams_every_parameter_once() {
    let mut st = Station::new();
    st.send(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    }));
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
    let mut st = Station::new();
    let name = def(1).unwrap().name;
    let name = name.as_str();
    st.send(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: name16(name),
    }));
    st.send(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: 0,
        target_system: 1,
        target_component: 1,
        param_id: name16(""),
    }));
    // Unknown name and index: no answer.
    st.send(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: name16("NO_SUCH_PARAM"),
    }));
    st.send(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: 30_000,
        target_system: 1,
        target_component: 1,
        param_id: name16(""),
    }));
    let pv = param_values(&st.answers(50));
    let got: Vec<_> = pv.iter().map(|p| p.param_index as usize).collect();
    assert_eq!(got, vec![1, 0]);
    assert_eq!(pv[0].param_id.to_str().unwrap(), name);
}

#[test]
fn param_set_accepts_persists_and_rejects() {
    let mut st = Station::new();
    let id = ParamId::SCHED_OUTER_HZ;
    let name = def(id as usize).unwrap().name;
    let name = name.as_str();
    let set = |st: &mut Station, v: f32| {
        st.send(MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: v,
            target_system: 1,
            target_component: 1,
            param_id: name16(name),
            param_type: 9,
        }));
        st.answers(30)
    };
    let a = set(&mut st, 25.0);
    let pv = param_values(&a);
    assert_eq!(pv.len(), 1);
    assert_eq!(pv[0].param_value, 25.0);
    assert_eq!(st.host.params.get(id), 25.0);
    // Persisted: a reload of the storage sees it.
    let (loaded, _) = Params::load(&mut st.host.storage, 0).unwrap();
    assert_eq!(loaded.get(id), 25.0);
    // Out of range: unchanged value reported, plus a STATUSTEXT.
    let a = set(&mut st, 1e9);
    let pv = param_values(&a);
    assert_eq!(pv.len(), 1);
    assert_eq!(pv[0].param_value, 25.0);
    assert_eq!(st.host.params.get(id), 25.0);
    assert!(a.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
        if t.text.to_str().unwrap().contains("out of range"))));
    let a = set(&mut st, f32::NAN);
    assert_eq!(param_values(&a)[0].param_value, 25.0);
    assert!(matches!(st.host.params.set(id, f32::NAN), Err(ParamError::OutOfRange { .. })));
}

#[test]
fn param_set_broadcasts_to_all_links() {
    let mut st = Station::new();
    st.send(MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 30.0,
        target_system: 1,
        target_component: 1,
        param_id: name16(def(1).unwrap().name.as_str()),
        param_type: 9,
    }));
    st.link = 2;
    let other = st.answers(20);
    assert_eq!(param_values(&other).len(), 1);
}

#[test]
fn messages_for_other_systems_are_ignored() {
    let mut st = Station::new();
    st.send(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 7,
        target_component: 1,
    }));
    st.send(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: cmd::COMPONENT_ARM_DISARM,
        param1: 1.0,
        target_system: 7,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    }));
    assert!(st.answers(500).is_empty());
    assert!(st.host.commands.is_empty());
}

// ---------------------------------------------------------------- commands

#[test]
fn command_acks_carry_the_right_result() {
    let mut st = Station::new();
    let z = [0.0f32; 7];
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::COMPONENT_ARM_DISARM, arm)), vec![(400, result::ACCEPTED)]);
    assert_eq!(st.host.commands.last(), Some(&VehicleCommand::Arm { force: false }));
    let force = [0.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::COMPONENT_ARM_DISARM, force)), vec![(400, result::ACCEPTED)]);
    assert_eq!(st.host.commands.last(), Some(&VehicleCommand::Disarm { force: true }));
    // Out-of-range parameter: DENIED without reaching the vehicle.
    let n = st.host.commands.len();
    let bad = [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::COMPONENT_ARM_DISARM, bad)), vec![(400, result::DENIED)]);
    assert_eq!(st.host.commands.len(), n);
    // Modes: known -> accepted, unknown number -> UNSUPPORTED, no custom flag -> DENIED.
    let mode = |m: f32| [1.0, m, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::DO_SET_MODE, mode(19.0))), vec![(176, result::ACCEPTED)]);
    assert_eq!(st.host.telemetry.mode, FlightMode::QLoiter);
    assert_eq!(acks(&st.command(cmd::DO_SET_MODE, mode(1.0))), vec![(176, result::UNSUPPORTED)]);
    let no_flag = [0.0, 19.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(acks(&st.command(cmd::DO_SET_MODE, no_flag)), vec![(176, result::DENIED)]);
    // Take-off needs a positive altitude.
    let to = |alt: f32| [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, alt];
    assert_eq!(acks(&st.command(cmd::NAV_VTOL_TAKEOFF, to(20.0))), vec![(84, result::ACCEPTED)]);
    assert_eq!(st.host.commands.last(), Some(&VehicleCommand::Takeoff { alt_m: 20.0, vtol: true }));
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
    let mut st = Station::new();
    st.host.refuse = Some(Refusal::with_text(result::FAILED, &"PreArm: GPS not healthy"));
    let a = st.command(cmd::COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(400, result::FAILED)]);
    assert!(a.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
        if t.text.to_str().unwrap() == "PreArm: GPS not healthy")));
    st.host.refuse = Some(Refusal::new(result::TEMPORARILY_REJECTED));
    let a = st.command(cmd::NAV_TAKEOFF, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0]);
    assert_eq!(acks(&a), vec![(22, result::TEMPORARILY_REJECTED)]);
}

#[test]
fn autopilot_version_and_request_message() {
    let mut st = Station::new();
    let a = st.command(cmd::REQUEST_AUTOPILOT_CAPABILITIES, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(520, result::ACCEPTED)]);
    let caps = a
        .iter()
        .find_map(|m| match m {
            MavMessage::AUTOPILOT_VERSION(v) => Some(v.capabilities),
            _ => None,
        })
        .expect("AUTOPILOT_VERSION follows the ACK");
    for bit in [1u64, 2, 4, 8, 8192] {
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
    let mut st = Station::new();
    st.send(MavMessage::COMMAND_INT(COMMAND_INT_DATA {
        param1: -1.0,
        x: 473_977_420,
        y: 85_455_940,
        z: 30.0,
        command: cmd::DO_REPOSITION,
        target_system: 1,
        target_component: 1,
        frame: crate::mavlink::consts::frame::GLOBAL_INT,
        ..COMMAND_INT_DATA::DEFAULT
    }));
    assert_eq!(acks(&st.answers(20)), vec![(192, result::ACCEPTED)]);
    assert_eq!(
        st.host.commands.last(),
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
    let mut st = Station::new();
    st.send(MavMessage::RC_CHANNELS_OVERRIDE(RC_CHANNELS_OVERRIDE_DATA {
        chan1_raw: 1600,
        chan2_raw: 1400,
        chan3_raw: 1100,
        chan4_raw: 1500,
        chan5_raw: 0,
        chan6_raw: 1900,
        target_system: 1,
        target_component: 1,
        ..RC_CHANNELS_OVERRIDE_DATA::DEFAULT
    }));
    let rc = st.host.rc.last().copied().unwrap();
    assert_eq!(&rc.channels_us[..6], &[1600, 1400, 1100, 1500, 0, 1900]);
    assert_eq!(rc.count, 6);
    st.send(MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        x: 1000,
        y: -1000,
        z: 500,
        r: 0,
        target: 1,
        ..MANUAL_CONTROL_DATA::DEFAULT
    }));
    let rc = st.host.rc.last().copied().unwrap();
    assert_eq!(&rc.channels_us[..4], &[1000, 1000, 1500, 1500]);
    // RC_CHANNELS reports what arrived.
    let msgs = st.run(1100);
    assert!(msgs.iter().any(|m| matches!(m, MavMessage::RC_CHANNELS(c)
        if c.chancount == 4 && c.chan3_raw == 1500)));
}

#[test]
fn gcs_heartbeat_time_is_recorded() {
    let mut st = Station::new();
    assert_eq!(st.gcs.last_gcs_heartbeat(), None);
    st.now = Micros(5_000_000);
    st.send(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: crate::mavlink::consts::mav_type::GCS,
        autopilot: crate::mavlink::consts::mav_autopilot::INVALID,
        ..HEARTBEAT_DATA::DEFAULT
    }));
    assert_eq!(st.gcs.last_gcs_heartbeat(), Some(Micros(5_000_000)));
}

#[test]
fn only_sysid_mygcs_heartbeats_count_and_sysid_follows_its_param() {
    let Some(mygcs) = Params::find("SYSID_MYGCS") else { return };
    let Some(thismav) = Params::find("SYSID_THISMAV") else { return };
    let mut st = Station::new();
    // MAVSDK's heartbeat (system 245) does not feed the GCS failsafe by default.
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: crate::mavlink::consts::mav_type::GCS,
        ..HEARTBEAT_DATA::DEFAULT
    });
    let mut buf = [0u8; 300];
    let n = crate::mavlink::frame::serialize(0, 245, 190, &hb, &mut buf).unwrap();
    st.gcs.handle_link_bytes(st.now, 0, &buf[..n], &mut st.host);
    assert_eq!(st.gcs.last_gcs_heartbeat(), None);
    let set = |st: &mut Station, index: usize, v: f32| {
        st.send(MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: v,
            target_system: 0,
            target_component: 0,
            param_id: name16(def(index).unwrap().name.as_str()),
            param_type: 9,
        }));
    };
    set(&mut st, mygcs, 245.0);
    st.gcs.handle_link_bytes(st.now, 0, &buf[..n], &mut st.host);
    assert_eq!(st.gcs.last_gcs_heartbeat(), Some(st.now));
    // SYSID_THISMAV 7: frames go out as system 7 and requests to system 1 are ignored.
    set(&mut st, thismav, 7.0);
    assert_eq!(st.gcs.system_id(), 7);
}

#[test]
fn vehicle_texts_go_out_as_statustext_on_every_link() {
    let mut st = Station::new();
    st.host.texts.push((4, "Transition airspeed reached"));
    let on0 = st.answers(20);
    st.link = 3;
    let on3 = st.answers(20);
    for msgs in [on0, on3] {
        assert!(msgs.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(t)
            if t.severity == 4 && t.text.to_str().unwrap() == "Transition airspeed reached")));
    }
}

// ---------------------------------------------------------------- missions

fn wp(seq: u16, lat_e7: i32) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        param1: 0.0,
        param2: 2.0,
        param3: 0.0,
        param4: f32::NAN,
        x: lat_e7,
        y: 85_455_940,
        z: 30.0 + seq as f32,
        seq,
        command: cmd::NAV_WAYPOINT,
        target_system: 1,
        target_component: 1,
        frame: crate::mavlink::consts::frame::GLOBAL_RELATIVE_ALT_INT,
        current: 0,
        autocontinue: 1,
        mission_type: 0,
    }
}

fn mission(n: u16) -> Vec<MISSION_ITEM_INT_DATA> {
    (0..n).map(|i| wp(i, 473_977_420 + 1000 * i as i32)).collect()
}

fn count_msg(n: u16) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 1,
        mission_type: 0,
        opaque_id: 0,
    })
}

fn mission_acks(msgs: &[MavMessage]) -> Vec<u8> {
    msgs.iter()
        .filter_map(|m| match m {
            MavMessage::MISSION_ACK(a) => Some(a.mavtype),
            _ => None,
        })
        .collect()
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
fn upload(st: &mut Station, items: &[MISSION_ITEM_INT_DATA]) -> Vec<u8> {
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

fn download(st: &mut Station) -> Vec<MISSION_ITEM_INT_DATA> {
    st.send(MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: 0,
    }));
    let a = st.answers(20);
    let n = a
        .iter()
        .find_map(|m| match m {
            MavMessage::MISSION_COUNT(c) => Some(c.count),
            _ => None,
        })
        .expect("MISSION_COUNT");
    let mut items = Vec::new();
    for seq in 0..n {
        st.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: 1,
            target_component: 1,
            mission_type: 0,
        }));
        let a = st.answers(20);
        items.extend(a.into_iter().filter_map(|m| match m {
            MavMessage::MISSION_ITEM_INT(i) => Some(i),
            _ => None,
        }));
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
    let mut st = Station::new();
    let items = mission(5);
    assert_eq!(upload(&mut st, &items), vec![mr::ACCEPTED]);
    assert_eq!(st.host.mission_changes, 1);
    let got = download(&mut st);
    assert_eq!(got.len(), 5);
    for (a, b) in got.iter().zip(&items).skip(1) {
        assert!(same_item(a, b), "{a:?} != {b:?}");
    }
    // Item 0 is home once the vehicle has one.
    st.host.telemetry.home = Some(Position { lat_e7: 1, lon_e7: 2, alt_msl_m: 400.0 });
    let got = download(&mut st);
    assert_eq!((got[0].x, got[0].y, got[0].z), (1, 2, 400.0));
    // A restart: a new Gcs over the same storage has the same mission.
    st.host.mission = MissionStore::load(&mut st.host.storage, Params::storage_size());
    st.gcs = Gcs::new(&st.host.params);
    let got = download(&mut st);
    assert_eq!(got.len(), 5);
    assert!(same_item(&got[4], &items[4]));
}

#[test]
fn legacy_mission_item_upload_is_answered_with_legacy_requests() {
    let mut st = Station::new();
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
    let item = st.host.mission.read(&mut st.host.storage, 2).unwrap();
    assert!((item.x - 473_977_420).abs() < 100, "{}", item.x);
}

#[test]
fn mission_rerequest_then_timeout_keeps_old_mission() {
    let mut st = Station::new();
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
    assert_eq!(st.host.mission.count(), 3, "the old mission survives");
    assert_eq!(st.host.mission_changes, 1);
}

#[test]
fn invalid_items_are_nacked_with_their_code() {
    let mut st = Station::new();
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
    let cap = st.host.mission.capacity();
    st.send(count_msg(cap + 1));
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::NO_SPACE]);
    // Fence uploads are not supported.
    st.send(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 3,
        target_system: 1,
        target_component: 1,
        mission_type: 1,
        opaque_id: 0,
    }));
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::UNSUPPORTED]);
    assert_eq!(st.host.mission.count(), 0);
    assert_eq!(st.host.mission_changes, 0);
}

#[test]
fn out_of_order_items_are_rerequested_and_second_uploader_denied() {
    let mut st = Station::new();
    st.send(count_msg(3));
    let _ = st.answers(20);
    st.send(MavMessage::MISSION_ITEM_INT(wp(2, 1)));
    assert_eq!(requested(&st.answers(20)), vec![0]);
    // Another station on another link is denied while this upload runs.
    st.link = 1;
    st.send(count_msg(2));
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::DENIED]);
    st.link = 0;
    let items = mission(3);
    for it in &items {
        st.send(MavMessage::MISSION_ITEM_INT(it.clone()));
    }
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::ACCEPTED]);
}

#[test]
fn clear_set_current_and_bad_download_request() {
    let mut st = Station::new();
    assert_eq!(upload(&mut st, &mission(4)), vec![mr::ACCEPTED]);
    let a = st.command(224, [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(224, result::ACCEPTED)]);
    assert!(a
        .iter()
        .any(|m| matches!(m, MavMessage::MISSION_CURRENT(c) if c.seq == 2 && c.total == 3)));
    let a = st.command(224, [9.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(224, result::DENIED)]);
    st.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq: 7,
        target_system: 1,
        target_component: 1,
        mission_type: 0,
    }));
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::INVALID_SEQUENCE]);
    st.send(MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: 0,
    }));
    assert_eq!(mission_acks(&st.answers(20)), vec![mr::ACCEPTED]);
    assert_eq!(st.host.mission.count(), 0);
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
    assert!(msg <= 128, "{msg}");
    assert!(size_of::<Reply>() <= 12);
}

#[test]
fn mavlink1_requests_are_answered() {
    let mut st = Station::new();
    let mut buf = [0u8; 300];
    let req = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: 0,
        target_system: 1,
        target_component: 1,
        param_id: name16(""),
    });
    let n = crate::mavlink::frame::serialize_v1(0, 255, 190, &req, &mut buf).unwrap();
    assert_eq!(buf[0], 0xFE);
    st.gcs.handle_link_bytes(st.now, 0, &buf[..n], &mut st.host);
    assert_eq!(param_values(&st.answers(20)).len(), 1);
}

#[test]
fn poll_at_names_the_next_deadline() {
    let mut st = Station::new();
    let _ = st.run(1500);
    // poll_at covers every link: drain the others too.
    let drain = |st: &mut Station| {
        let mut buf = [0u8; 300];
        for l in 0..MAX_LINKS as u8 {
            while st.gcs.poll_link_bytes(l, &mut buf, &mut st.host).is_some() {}
        }
    };
    drain(&mut st);
    // Nothing queued: the next stream (at most a 250 ms interval away) is the deadline.
    let at = st.gcs.poll_at().unwrap();
    assert!(at > st.now && at <= st.now.plus_us(250_000), "{at:?} vs {:?}", st.now);
    // A queued reply is due at once.
    st.send(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: 0,
        target_system: 1,
        target_component: 1,
        param_id: name16(""),
    }));
    assert_eq!(st.gcs.poll_at(), Some(st.now));
    // Every stream off (HEARTBEAT refuses to go off: it stays at 1 Hz) and an upload running:
    // the deadline is at most the 1 s re-request away.
    let a = st.command(cmd::SET_MESSAGE_INTERVAL, [0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks(&a), vec![(511, result::ACCEPTED)]);
    st.send(MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
        req_message_rate: 0,
        target_system: 1,
        target_component: 1,
        req_stream_id: 0,
        start_stop: 0,
    }));
    for l in 1..MAX_LINKS as u8 {
        st.link = l;
        st.send(MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
            req_message_rate: 0,
            target_system: 1,
            target_component: 1,
            req_stream_id: 0,
            start_stop: 0,
        }));
    }
    st.link = 0;
    st.send(count_msg(3));
    let _ = st.run(10);
    drain(&mut st);
    let at = st.gcs.poll_at().unwrap();
    assert!(at <= st.now.plus_us(1_000_000), "{at:?}");
}

#[test]
fn set_home_position_message_sets_home() {
    let mut st = Station::new();
    st.send(MavMessage::SET_HOME_POSITION(SET_HOME_POSITION_DATA {
        latitude: 473_977_420,
        longitude: 85_455_940,
        altitude: 488_000,
        target_system: 1,
        ..SET_HOME_POSITION_DATA::DEFAULT
    }));
    let out = st.run(20);
    assert!(out.iter().any(|m| matches!(m, MavMessage::HOME_POSITION(h) if h.altitude == 488_000)));
    assert_eq!(
        st.host.commands.last(),
        Some(&VehicleCommand::SetHome(Some(Position {
            lat_e7: 473_977_420,
            lon_e7: 85_455_940,
            alt_msl_m: 488.0
        })))
    );
    // Out of range: ignored.
    st.send(MavMessage::SET_HOME_POSITION(SET_HOME_POSITION_DATA {
        latitude: 999_999_999,
        target_system: 1,
        ..SET_HOME_POSITION_DATA::DEFAULT
    }));
    let n = st.host.commands.len();
    let _ = st.run(20);
    assert_eq!(st.host.commands.len(), n);
}

#[test]
fn timesync_requests_are_answered() {
    let mut st = Station::new();
    st.send(MavMessage::TIMESYNC(TIMESYNC_DATA {
        tc1: 0,
        ts1: 123_456_789,
        target_system: 0,
        target_component: 0,
    }));
    // A TIMESYNC answer (tc1 != 0) is not a request: ignored.
    st.send(MavMessage::TIMESYNC(TIMESYNC_DATA {
        tc1: 5,
        ts1: 1,
        target_system: 0,
        target_component: 0,
    }));
    let now_ns = st.now.0 as i64 * 1000;
    let out = st.answers(20);
    let ts: Vec<_> = out
        .iter()
        .filter_map(|m| match m {
            MavMessage::TIMESYNC(t) => Some((t.tc1, t.ts1, t.target_system)),
            _ => None,
        })
        .collect();
    assert_eq!(ts, vec![(now_ns, 123_456_789, 255)]);
}

#[test]
fn sys_status_reports_the_shells_load() {
    let mut st = Station::new();
    st.gcs.set_load_permille(4321);
    let out = st.run(1100);
    assert!(out.iter().any(|m| matches!(m, MavMessage::SYS_STATUS(s) if s.load == 1000)));
    st.gcs.set_load_permille(250);
    let out = st.run(1100);
    assert!(out.iter().any(|m| matches!(m, MavMessage::SYS_STATUS(s) if s.load == 250)));
}

#[test]
fn home_position_goes_to_every_link_when_home_changes() {
    let mut st = Station::new();
    let _ = st.run(50);
    // Home appears (e.g. set by arming): every link gets HOME_POSITION at once, not in 5 s.
    st.host.telemetry.home =
        Some(Position { lat_e7: 473_977_420, lon_e7: 85_455_940, alt_msl_m: 488.0 });
    let mut seen = [false; 2];
    for (i, link) in [0u8, 1].into_iter().enumerate() {
        st.link = link;
        let out = st.run(if i == 0 { 300 } else { 0 });
        seen[i] =
            out.iter().any(|m| matches!(m, MavMessage::HOME_POSITION(h) if h.altitude == 488_000));
    }
    assert_eq!(seen, [true, true]);
    // Unchanged: no repeat before the 0.2 Hz stream.
    st.link = 0;
    let out = st.run(1000);
    assert!(!out.iter().any(|m| matches!(m, MavMessage::HOME_POSITION(_))));
}

#[test]
fn system_time_carries_unix_time_once_the_shell_knows_it() {
    let mut st = Station::new();
    let sys_time = |st: &mut Station| {
        st.run(5100).into_iter().find_map(|m| match m {
            MavMessage::SYSTEM_TIME(t) => Some(t),
            _ => None,
        })
    };
    assert_eq!(sys_time(&mut st).unwrap().time_unix_usec, 0, "unknown");
    st.gcs.set_unix_boot_us(1_765_000_000_000_000);
    let t = sys_time(&mut st).unwrap();
    assert_eq!(t.time_unix_usec, 1_765_000_000_000_000 + t.time_boot_ms as u64 * 1000);
}

#[test]
fn autopilot_version_has_exactly_the_supported_capabilities() {
    use crate::mavlink::consts::capability as c;
    let mut st = Station::new();
    st.gcs.set_uid(0x1234_5678_9abc);
    let a = st.command(cmd::REQUEST_MESSAGE, [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let v = a
        .iter()
        .find_map(|m| match m {
            MavMessage::AUTOPILOT_VERSION(v) => Some(v.clone()),
            _ => None,
        })
        .unwrap();
    // What the core handles; not SET_ATTITUDE_TARGET (128), SET_POSITION_TARGET_* (256, 512),
    // PARAM_UNION (16), FTP (32), MISSION_FENCE / MISSION_RALLY (fence and rally lists are
    // refused): a ground station would try them.
    assert_eq!(
        v.capabilities,
        c::MISSION_FLOAT | c::PARAM_FLOAT | c::MISSION_INT | c::COMMAND_INT | c::MAVLINK2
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
    let mut st = Station::new();
    let int = |command: u16, p: [f32; 4], frame: u8, x: i32, y: i32, z: f32| {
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
    };
    use crate::mavlink::consts::frame as fr;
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
    assert_eq!(st.host.telemetry.mode, crate::modes::FlightMode::QLoiter);
    assert_eq!(st.host.telemetry.home.unwrap().alt_msl_m, 488.0);
}

#[test]
fn battery_state_in_sys_status_and_battery_status() {
    use crate::battery::{BatteryReport, Level};
    use crate::mavlink::consts::charge_state;
    let mut st = Station::new();
    let mut cells = [0u16; crate::sensors::BATTERY_MAX_CELLS];
    cells[..4].copy_from_slice(&[4100, 4101, 4099, 4100]);
    st.host.telemetry.battery = Some(BatteryReport {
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
    let s = out.iter().rev().find_map(|m| match m {
        MavMessage::SYS_STATUS(s) => Some(s.clone()),
        _ => None,
    });
    let s = s.unwrap();
    assert_eq!((s.voltage_battery, s.current_battery, s.battery_remaining), (16_400, 3125, 75));
    let b = out.iter().rev().find_map(|m| match m {
        MavMessage::BATTERY_STATUS(b) => Some(b.clone()),
        _ => None,
    });
    let b = b.unwrap();
    assert_eq!(&b.voltages[..5], &[4100, 4101, 4099, 4100, u16::MAX]);
    assert_eq!((b.current_consumed, b.energy_consumed), (1234, 720));
    assert_eq!((b.battery_remaining, b.charge_state), (75, charge_state::LOW));
    // A monitor without cells or current: the pack voltage in cell 0, the rest unknown.
    st.host.telemetry.battery = Some(BatteryReport {
        voltage_v: 12.6,
        current_a: None,
        cells_mv: [0; crate::sensors::BATTERY_MAX_CELLS],
        remaining_pct: None,
        healthy: true,
        failsafe: Level::None,
        ..BatteryReport::default()
    });
    let b = st.run(1100).into_iter().rev().find_map(|m| match m {
        MavMessage::BATTERY_STATUS(b) => Some(b),
        _ => None,
    });
    let b = b.unwrap();
    assert_eq!((b.voltages[0], b.voltages[1]), (12_600, u16::MAX));
    assert_eq!((b.current_battery, b.current_consumed, b.battery_remaining), (-1, -1, -1));
    assert_eq!(b.charge_state, charge_state::OK);
}

#[test]
fn invalid_mission_type_is_ignored_not_echoed() {
    let mut st = Station::new();
    for mission_type in [3u8, 77] {
        st.send(MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type,
        }));
        assert!(st.answers(50).is_empty(), "no reply carries mission_type {mission_type}");
    }
    st.send(MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: 2,
    }));
    let a = st.answers(50);
    assert!(
        matches!(a.as_slice(), [MavMessage::MISSION_COUNT(c)] if c.mission_type == 2 && c.count == 0)
    );
}
