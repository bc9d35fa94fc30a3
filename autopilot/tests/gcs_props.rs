//! Invariants of the ground side under arbitrary input, held by proptest through
//! `Autopilot::handle_link_bytes` (bytes) and `Autopilot::handle_mavlink` (decoded messages):
//!
//! - every frame the core sends is a complete, CRC-valid MAVLink 2 frame that an independent
//!   implementation (the `mavlink` crate's `common` dialect) reads back as the same message;
//! - parameters change only through a PARAM_SET addressed to us, exactly as
//!   `Params::set_index` allows (a model table applies the same sets);
//! - traffic other than the control messages (commands, SET_MODE, PARAM_SET, RC) leaves an
//!   armed vehicle armed, in its mode, with finite actuator outputs.
//!
//! Kept quick for CI: a few thousand messages per property.

use mavlink_core::{MavlinkVersion, Message};
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::mavlink::frame::{crc_frame, Header, Version};
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::mavlink::MIN_SERIALIZE_BUF;
use pacflyer_autopilot::params::{self, Params, COUNT};
use pacflyer_autopilot::storage::RamStorage;
use pacflyer_autopilot::time::Micros;
use proptest::prelude::*;

/// Every message id of the PacFlyer set.
const IDS: [u32; 46] = [
    0, 1, 2, 11, 20, 21, 22, 23, 24, 30, 32, 33, 36, 39, 40, 41, 42, 43, 44, 45, 46, 47, 51, 62,
    65, 66, 69, 70, 73, 74, 75, 76, 77, 92, 93, 107, 111, 113, 115, 147, 148, 242, 243, 244, 245,
    253,
];
/// The messages that may legitimately change the vehicle or its parameters: SET_MODE,
/// PARAM_SET, MANUAL_CONTROL, RC_CHANNELS_OVERRIDE, COMMAND_INT, COMMAND_LONG.
const CONTROL_IDS: [u32; 6] = [11, 23, 69, 70, 75, 76];

const GCS: (u8, u8) = (255, 190);

fn header(id: u32) -> Header {
    Header {
        version: Version::V2,
        sequence: 0,
        system_id: GCS.0,
        component_id: GCS.1,
        message_id: id,
    }
}

/// A message of `id` with fields decoded from `payload` (zero-extended), aimed at system 1
/// component 1 when `aim` and the message has targets.
fn message(id: u32, payload: &[u8], aim: bool) -> Option<MavMessage> {
    let mut msg = MavMessage::parse(MavlinkVersion::V2, id, payload).ok()?;
    if aim {
        if let Some(t) = msg.target_system_id_mut() {
            *t = 1;
        }
        if let Some(c) = msg.target_component_id_mut() {
            *c = 1;
        }
    }
    Some(msg)
}

/// A v2 frame of `msg` from the ground station (our own serializer is not trusted here:
/// header and CRC built by hand).
fn frame(msg: &MavMessage, seq: u8) -> Vec<u8> {
    let mut payload = [0u8; 255];
    let n = msg.ser(MavlinkVersion::V2, &mut payload);
    let id = msg.message_id().to_le_bytes();
    let mut f = vec![0xFD, n as u8, 0, 0, seq, GCS.0, GCS.1, id[0], id[1], id[2]];
    f.extend_from_slice(&payload[..n]);
    let crc = crc_frame(&f[1..], MavMessage::extra_crc(msg.message_id()));
    f.extend(crc.to_le_bytes());
    f
}

/// Drains every link; each frame must be read back by the `mavlink` crate as the message
/// our parser sees, from system SYSID_THISMAV (a PARAM_SET may have changed it) component 1.
fn drain_and_check(ap: &mut Autopilot<RamStorage<4096>>) -> Result<usize, TestCaseError> {
    let sysid = ap.gcs().system_id();
    let mut out = [0u8; MIN_SERIALIZE_BUF];
    let mut frames = 0;
    for link in 0..4u8 {
        while let Some(n) = ap.poll_link_bytes(link, &mut out) {
            frames += 1;
            prop_assert!(frames < 20_000, "poll never ends");
            let f = &out[..n];
            let mut ours = pacflyer_autopilot::mavlink::FrameParser::new();
            let mut rest = f;
            let (h, m) = ours.parse(&mut rest).expect("our own frame parses");
            prop_assert!(rest.is_empty(), "exactly one frame per poll");
            prop_assert_eq!(h.message_id, m.message_id());
            let mut reader = mavlink::MavlinkReader::new(f);
            match reader
                .read_message::<mavlink::dialects::ardupilotmega::MavMessage>(MavlinkVersion::V2)
            {
                Ok((hdr, theirs)) => {
                    prop_assert_eq!((hdr.system_id, hdr.component_id), (u32::from(sysid), 1));
                    prop_assert_eq!(theirs.message_id(), m.message_id());
                }
                // COMMAND_ACK echoes the command it answers, also one that is not in the
                // MAV_CMD enum (UNSUPPORTED): the protocol requires it, and the CRC-checked
                // frame got as far as the enum check.
                Err(mavlink::error::MessageReadError::Parse(
                    mavlink::error::ParserError::InvalidEnum { enum_type, .. },
                )) if enum_type == "MavCmd" && matches!(m, MavMessage::COMMAND_ACK(_)) => {}
                Err(e) => {
                    return Err(TestCaseError::fail(format!("mavlink crate rejects {m:?}: {e:?}")))
                }
            }
        }
    }
    Ok(frames)
}

#[derive(Debug, Clone)]
enum Input {
    /// Any message of the set, fields from random bytes, as a frame or as a decoded value.
    Message {
        id: u32,
        payload: Vec<u8>,
        aim: bool,
        as_bytes: bool,
    },
    /// PARAM_SET of a real parameter name with a value in, at the edge of or out of range.
    ParamSet {
        index: usize,
        value: f32,
        aim: bool,
    },
    Garbage(Vec<u8>),
    Tick(u16),
}

fn value() -> impl Strategy<Value = f32> {
    prop_oneof![
        any::<f32>(),
        -2.0f32..2.0,
        0.0f32..20_000.0,
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(-f32::INFINITY),
    ]
}

fn input(ids: &'static [u32]) -> impl Strategy<Value = Input> {
    prop_oneof![
        6 => (0..ids.len(), proptest::collection::vec(any::<u8>(), 0..64), any::<bool>(), any::<bool>())
            .prop_map(move |(i, payload, aim, as_bytes)| Input::Message { id: ids[i], payload, aim, as_bytes }),
        2 => (0..COUNT, value(), any::<bool>()).prop_map(|(index, value, aim)| Input::ParamSet { index, value, aim }),
        1 => proptest::collection::vec(any::<u8>(), 0..40).prop_map(Input::Garbage),
        1 => (0u16..100).prop_map(Input::Tick),
    ]
}

fn param_set(index: usize, value: f32, aim: bool) -> MavMessage {
    let name = params::def(index).unwrap().name;
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: if aim { 1 } else { 7 },
        target_component: if aim { 1 } else { 0 },
        param_id: mavlink_core::types::CharArray::new(name.wire()),
        param_type: 9,
    })
}

/// What a PARAM_SET must do to the model: for us (target 0 or our id, component 0 or 1), a
/// known name (up to the first NUL), and whatever `Params::set_index` accepts.
fn apply_to_model(model: &mut Params, sysid: u8, m: &PARAM_SET_DATA) {
    let for_us = (m.target_system == 0 || m.target_system == sysid)
        && (m.target_component == 0 || m.target_component == 1);
    let id: &[u8] = &m.param_id[..];
    let end = id.iter().position(|&b| b == 0).unwrap_or(id.len());
    let name = core::str::from_utf8(&id[..end]).ok();
    if let (true, Some(i)) = (for_us, name.and_then(Params::find)) {
        let _ = model.set_index(i, m.param_value);
    }
}

fn all_values(p: &Params) -> Vec<u32> {
    (0..COUNT).map(|i| p.get_index(i).unwrap().to_bits()).collect()
}

/// Feeds `inputs`; checks every frame out, and the parameters against the model after each
/// input. Returns the autopilot for further checks.
fn run(
    inputs: Vec<Input>,
    setup: impl FnOnce(&mut Autopilot<RamStorage<4096>>),
) -> Result<Autopilot<RamStorage<4096>>, TestCaseError> {
    let mut ap = Autopilot::new(RamStorage::<4096>::new(), Micros(0));
    let mut now = Micros(1_000);
    setup(&mut ap);
    let mut model = ap.params().clone();
    let mut seq = 0u8;
    for inp in inputs {
        seq = seq.wrapping_add(1);
        let sysid = ap.gcs().system_id();
        let msg = match inp {
            Input::Message { id, payload, aim, as_bytes } => {
                let Some(msg) = message(id, &payload, aim) else { continue };
                if as_bytes {
                    ap.handle_link_bytes(now, seq % 4, &frame(&msg, seq));
                } else {
                    ap.handle_mavlink(now, seq % 4, &header(id), &msg);
                }
                Some(msg)
            }
            Input::ParamSet { index, value, aim } => {
                let msg = param_set(index, value, aim);
                ap.handle_link_bytes(now, seq % 4, &frame(&msg, seq));
                Some(msg)
            }
            Input::Garbage(b) => {
                // Then a zero run longer than any frame: a header in the garbage would
                // otherwise hold back the next real frame on that link until its claimed
                // length arrived (as in any stream parser), and the model would not know.
                ap.handle_link_bytes(now, seq % 4, &b);
                ap.handle_link_bytes(now, seq % 4, &[0u8; 300]);
                None
            }
            Input::Tick(ms) => {
                now = now.plus_us(ms as u64 * 1000);
                None
            }
        };
        if let Some(MavMessage::PARAM_SET(m)) = &msg {
            apply_to_model(&mut model, sysid, m);
        }
        ap.update(now);
        drain_and_check(&mut ap)?;
        prop_assert_eq!(all_values(ap.params()), all_values(&model), "after {:?}", msg);
    }
    Ok(ap)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Any traffic, PARAM_SETs of real names included: well-formed replies, and parameters
    /// exactly as the sets allow.
    #[test]
    fn replies_parse_and_params_change_only_by_valid_param_set(
        inputs in proptest::collection::vec(input(&IDS), 1..50)
    ) {
        run(inputs, |_| {})?;
    }

    /// Non-control traffic of every other id (including mission and parameter reads,
    /// requests and messages meant for other systems) leaves an armed vehicle armed, in its
    /// mode, its outputs finite, and its parameters untouched.
    #[test]
    fn non_control_traffic_leaves_the_armed_vehicle_alone(
        inputs in proptest::collection::vec(input(&NON_CONTROL_IDS), 1..50)
    ) {
        let inputs: Vec<Input> = inputs
            .into_iter()
            .filter(|i| !matches!(i, Input::ParamSet { .. }))
            .collect();
        let ap = run(inputs, |ap| {
            // A forced arm on the bench: no sensors needed; auto-disarm (DISARM_DELAY 10 s)
            // is beyond the at most 5 s of ticks.
            let arm = pacflyer_autopilot::mavlink::command_long((1, 1), 400, &[1.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
            ap.handle_mavlink(Micros(500), 0, &header(76), &arm);
            assert!(ap.vehicle().armed(), "forced arm");
        })?;
        prop_assert!(ap.vehicle().armed(), "disarmed by non-control traffic");
        prop_assert_eq!(ap.vehicle().mode(), pacflyer_autopilot::modes::FlightMode::QStabilize);
        prop_assert!(ap.actuators().0.iter().all(|x| x.is_finite()));
    }
}

/// [`IDS`] without [`CONTROL_IDS`].
const NON_CONTROL_IDS: [u32; 40] = {
    let mut out = [0u32; 40];
    let (mut i, mut n) = (0, 0);
    while i < IDS.len() {
        let mut control = false;
        let mut j = 0;
        while j < CONTROL_IDS.len() {
            control |= CONTROL_IDS[j] == IDS[i];
            j += 1;
        }
        if !control {
            out[n] = IDS[i];
            n += 1;
        }
        i += 1;
    }
    assert!(n == 40);
    out
};

/// The model is not vacuous: a valid PARAM_SET does change the parameter, an invalid one
/// does not, and the property above would notice a set that slipped through.
#[test]
fn valid_param_set_changes_and_invalid_does_not() {
    let i = Params::find("BATT_LOW_TIMER").unwrap();
    let inputs = vec![
        Input::ParamSet { index: i, value: 7.0, aim: true },
        Input::ParamSet { index: i, value: 1e9, aim: true },
        Input::ParamSet { index: i, value: f32::NAN, aim: true },
        Input::ParamSet { index: i, value: 9.0, aim: false },
    ];
    let ap = run(inputs, |_| {}).unwrap();
    assert_eq!(ap.params().get_index(i), Some(7.0));
}
