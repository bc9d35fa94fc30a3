//! The mission runner against a scripted vehicle: the message sequence of a good flight, and
//! each way a flight fails.

use crate::mission_runner::{MissionRunner, Outcome};
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::mission_item::MissionItem;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_testkit::payloads;

const S: u64 = 1_000_000;

fn items() -> Vec<MissionItem> {
    let mut v = vec![MissionItem { seq: 0, command: 16, ..Default::default() }];
    for (seq, command) in [(1, 84), (2, 16), (3, 85)] {
        v.push(MissionItem {
            seq,
            frame: 3,
            command,
            autocontinue: true,
            x: 473_977_000,
            y: 85_456_000,
            z: 20.0,
            ..Default::default()
        });
    }
    v
}

/// A runner for the four-item mission of [`items`], to system 1, component 1, with a time
/// limit of `limit_s` simulated seconds.
fn runner(limit_s: u64) -> MissionRunner {
    MissionRunner::new(items(), 1, 1, limit_s * S)
}

/// The flight failed, and why it did says each of `fragments`.
fn failure_says(r: &MissionRunner, fragments: &[&str]) {
    match r.outcome() {
        Some(Outcome::Failed(why)) => {
            assert!(fragments.iter().all(|f| why.contains(f)), "{why}")
        }
        other => panic!("not a failure: {other:?}"),
    }
}

fn heartbeat(mode: FlightMode, armed: bool) -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: mode.number(),
        mavtype: 21,
        autopilot: 3,
        base_mode: 1 | if armed { 128 } else { 0 },
        system_status: 3,
        mavlink_version: 3,
    })
}

fn ack(command: u16, result: u8) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA { command, result, ..Default::default() })
}

fn poll(r: &mut MissionRunner, now: u64) -> Vec<MavMessage> {
    let mut out = Vec::new();
    r.poll(now, &mut out);
    out
}

fn commands(out: &[MavMessage]) -> Vec<(u16, f32, f32)> {
    payloads!(out, MavMessage::COMMAND_LONG)
        .iter()
        .map(|c| (c.command, c.param1, c.param2))
        .collect()
}

/// Drive the runner through upload and arming into AUTO; returns the time reached.
fn into_auto(r: &mut MissionRunner) -> u64 {
    let mut t = S;
    r.handle(t, &heartbeat(FlightMode::QStabilize, false));
    let out = poll(r, t);
    assert!(out.iter().any(|m| matches!(m, MavMessage::MISSION_COUNT(c) if c.count == 4)));
    assert!(out.iter().any(|m| matches!(m, MavMessage::HEARTBEAT(h) if h.mavtype == 6)));
    for seq in 0..4u16 {
        t += 10_000;
        let req = mission_request_int(seq);
        r.handle(t, &req);
        let sent = payloads!(poll(r, t), MavMessage::MISSION_ITEM_INT);
        assert_eq!(sent.len(), 1);
        assert_eq!((sent[0].seq, sent[0].command), (seq, items()[seq as usize].command));
        assert_eq!(
            (sent[0].x, sent[0].z, sent[0].frame),
            (items()[seq as usize].x, items()[seq as usize].z, items()[seq as usize].frame)
        );
    }
    r.handle(t, &mission_ack(0));
    t += 10_000;
    assert_eq!(commands(&poll(r, t)), vec![(400, 1.0, 0.0)], "arm");
    r.handle(t, &ack(400, 0));
    r.handle(t, &heartbeat(FlightMode::QStabilize, true));
    t += 10_000;
    poll(r, t);
    t += 10_000;
    assert_eq!(commands(&poll(r, t)), vec![(176, 1.0, 10.0)], "DO_SET_MODE AUTO");
    r.handle(t, &ack(176, 0));
    r.handle(t, &heartbeat(FlightMode::Auto, true));
    t += 10_000;
    poll(r, t);
    assert!(r.outcome().is_none());
    t
}

/// MISSION_ACK of an upload with `result` (MAV_MISSION_RESULT), as the vehicle sends it.
fn mission_ack(result: u8) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA { mavtype: result, ..Default::default() })
}

/// MISSION_CURRENT as the vehicle sends it.
fn mission_current(seq: u16) -> MavMessage {
    MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA { seq, ..Default::default() })
}

/// MISSION_REQUEST_INT as the vehicle sends it.
fn mission_request_int(seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA { seq, ..Default::default() })
}

#[test]
fn a_good_flight_succeeds_after_landing_and_disarm() {
    let mut r = runner(600);
    let mut t = into_auto(&mut r);
    for seq in 1..=3 {
        t += 5 * S;
        r.handle(t, &mission_current(seq));
        r.handle(t, &MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq }));
        poll(&mut r, t);
    }
    assert!(r.outcome().is_none(), "reached the end but still armed: not done");
    r.handle(
        t,
        &MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA { vtol_state: 3, landed_state: 1 }),
    );
    r.handle(t, &heartbeat(FlightMode::Auto, false));
    poll(&mut r, t + 10_000);
    assert_eq!(r.outcome(), Some(&Outcome::Success));
    assert_eq!(r.telemetry.reached, Some(3));
    let log: Vec<_> = r.take_events().into_iter().map(|e| format!("{e:?}")).collect();
    assert!(log.iter().any(|l| l.contains("reached item 3/3")), "{log:?}");
    assert!(log.iter().any(|l| l.contains("mode AUTO")), "{log:?}");
}

#[test]
fn a_rejected_upload_fails_with_the_result() {
    let mut r = runner(600);
    r.handle(S, &heartbeat(FlightMode::QStabilize, false));
    poll(&mut r, S);
    r.handle(S, &mission_ack(13));
    failure_says(&r, &["13"]);
}

#[test]
fn an_unanswered_upload_gives_up() {
    let mut r = runner(600);
    r.handle(S, &heartbeat(FlightMode::QStabilize, false));
    let mut counts = 0;
    for k in 0..20 {
        let out = poll(&mut r, S + k * S);
        counts += out.iter().filter(|m| matches!(m, MavMessage::MISSION_COUNT(_))).count();
    }
    assert_eq!(counts, 5, "resent every 2 s, five times");
    failure_says(&r, &["no answer"]);
}

#[test]
fn an_unsupported_mode_fails_at_once_with_the_vehicle_text() {
    let mut r = runner(600);
    r.handle(S, &heartbeat(FlightMode::QStabilize, false));
    poll(&mut r, S);
    r.handle(S, &mission_ack(0));
    poll(&mut r, S);
    r.handle(S, &heartbeat(FlightMode::QStabilize, true));
    poll(&mut r, S + 10_000);
    poll(&mut r, S + 20_000);
    let text = STATUSTEXT_DATA {
        severity: 4,
        text: "Mode not implemented: AUTO".into(),
        ..Default::default()
    };
    r.handle(S + 30_000, &MavMessage::STATUSTEXT(text));
    r.handle(S + 30_000, &ack(176, 3));
    poll(&mut r, S + 40_000);
    failure_says(&r, &["AUTO refused", "Mode not implemented"]);
}

#[test]
fn leaving_auto_mid_mission_is_a_failure() {
    let mut r = runner(600);
    let t = into_auto(&mut r);
    r.handle(t, &mission_current(2));
    r.handle(t, &heartbeat(FlightMode::QLand, true));
    poll(&mut r, t + 10_000);
    failure_says(&r, &["QLAND", "2/3"]);
}

#[test]
fn a_stuck_flight_times_out() {
    let mut r = runner(60);
    let t = into_auto(&mut r);
    for k in 0..70 {
        poll(&mut r, t + k * S);
    }
    assert_eq!(r.outcome(), Some(&Outcome::TimedOut));
}
