//! `--mission FILE`: an internal ground station that flies a mission unattended.
//!
//! It talks to the core over a link of its own, through the same MAVLink protocols a person's
//! ground station uses (mission upload, ARM_DISARM, DO_SET_MODE), so `--mission` exercises the
//! real vehicle interface rather than a back door. Sans-IO like the core: [`MissionRunner::handle`]
//! takes the vehicle's messages, [`MissionRunner::poll`] returns what to send, both on the
//! core's clock.
//!
//! Success: every item reached; when the mission ends by landing (NAV_LAND, NAV_VTOL_LAND or
//! RTL), also landed and disarmed. Failure: a rejected upload, arming or mode change that never
//! succeeds, leaving AUTO early (a failsafe), a disarm before the end, or the time limit.

// REQUEST_DATA_STREAM and MISSION_REQUEST are deprecated in common.xml but are what ArduPilot
// ground stations still send and vehicles answer; the runner speaks both on purpose.
#![allow(deprecated)]

use pacflyer_autopilot::gcs::reply::Peer;
use pacflyer_autopilot::mavlink::messages::{
    MavMessage, HEARTBEAT_DATA, MISSION_COUNT_DATA, REQUEST_DATA_STREAM_DATA,
};
use pacflyer_autopilot::mission_item::MissionItem;
use pacflyer_autopilot::modes::FlightMode;

use pacflyer_autopilot::mavlink::consts::{
    cmd, landed_state, mav_autopilot, mav_type, mission_result, mode_flag, result,
};

/// Resend an unanswered request after this long (ArduPilot's GCS-side mission timeout is
/// about 1 s; 2 s leaves room for a busy core). Assumed.
const RETRY_US: u64 = 2_000_000;
/// Give up on the upload after this many unanswered MISSION_COUNTs. Assumed.
const UPLOAD_TRIES: u32 = 5;
/// Arming may wait for the estimator and GPS to settle (pre-arm checks): try this long.
const ARM_WINDOW_US: u64 = 120_000_000;
/// Progress line interval on the core's clock.
const PROGRESS_US: u64 = 5_000_000;
/// Telemetry rate requested from the vehicle (REQUEST_DATA_STREAM, all streams).
const STREAM_RATE_HZ: u16 = 4;

#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    Success,
    Failed(String),
    TimedOut,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    WaitVehicle,
    Upload,
    Arm,
    SetAuto,
    Flying,
    Done,
}

/// What the vehicle last said about itself.
#[derive(Clone, Copy, Debug, Default)]
pub struct Telemetry {
    pub mode: Option<u32>,
    pub armed: bool,
    pub mission_seq: u16,
    pub reached: Option<u16>,
    pub rel_alt_m: f32,
    pub max_rel_alt_m: f32,
    pub wp_dist_m: u16,
    pub landed_state: u8,
    pub lat_e7: i32,
    pub lon_e7: i32,
    /// Last BATTERY_STATUS: charge used (mAh, -1 unknown) and pack voltage (V).
    pub battery: Option<(i32, f32)>,
}

/// One line for the log (the shell prints these with `tracing`).
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    Progress(String),
}

pub struct MissionRunner {
    items: Vec<MissionItem>,
    vehicle: (u8, u8),
    phase: Phase,
    outcome: Option<Outcome>,
    started_us: Option<u64>,
    timeout_us: u64,
    last_request_us: u64,
    tries: u32,
    phase_since_us: u64,
    last_heartbeat_us: Option<u64>,
    last_progress_us: u64,
    been_armed_in_auto: bool,
    pub telemetry: Telemetry,
    events: Vec<Event>,
    last_ack_result: Option<u8>,
    /// The vehicle's last STATUSTEXT (quoted in failure reasons, e.g. a PreArm message).
    last_text: Option<String>,
    /// Items the vehicle asked for, answered on the next `poll`.
    requested: Vec<u16>,
    next_heartbeat_us: u64,
}

fn mode_name(n: u32) -> String {
    FlightMode::from_number(n).map_or_else(|| format!("mode {n}"), |m| m.name().to_string())
}

impl MissionRunner {
    /// `items` with item 0 = home (as the parsers return them); `timeout_us` of core time for
    /// the whole run from the first vehicle heartbeat.
    pub fn new(
        items: Vec<MissionItem>,
        vehicle_sysid: u8,
        vehicle_compid: u8,
        timeout_us: u64,
    ) -> Self {
        Self {
            items,
            vehicle: (vehicle_sysid, vehicle_compid),
            phase: Phase::WaitVehicle,
            outcome: None,
            started_us: None,
            timeout_us,
            last_request_us: 0,
            tries: 0,
            phase_since_us: 0,
            last_heartbeat_us: None,
            last_progress_us: 0,
            been_armed_in_auto: false,
            telemetry: Telemetry::default(),
            events: Vec::new(),
            last_ack_result: None,
            last_text: None,
            requested: Vec::new(),
            next_heartbeat_us: 0,
        }
    }

    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// The plan, item 0 = home.
    pub fn items(&self) -> &[MissionItem] {
        &self.items
    }

    /// Items after home.
    pub fn total(&self) -> usize {
        self.items.len().saturating_sub(1)
    }

    /// Drain log events.
    pub fn take_events(&mut self) -> Vec<Event> {
        core::mem::take(&mut self.events)
    }

    /// Core time spent since the vehicle first answered.
    pub fn elapsed_us(&self, now_us: u64) -> u64 {
        self.started_us.map_or(0, |s| now_us.saturating_sub(s))
    }

    /// True if the mission ends by landing, so success also needs landed and disarmed.
    fn ends_landed(&self) -> bool {
        matches!(
            self.items.last().map(|i| i.command),
            Some(cmd::NAV_LAND | cmd::NAV_VTOL_LAND | cmd::NAV_RETURN_TO_LAUNCH)
        )
    }

    fn last_seq(&self) -> u16 {
        self.total() as u16
    }

    fn finish(&mut self, o: Outcome) {
        if self.outcome.is_none() {
            self.outcome = Some(o);
            self.phase = Phase::Done;
        }
    }

    fn enter(&mut self, phase: Phase, now_us: u64) {
        self.phase = phase;
        self.phase_since_us = now_us;
        self.last_request_us = 0;
        self.tries = 0;
        self.last_ack_result = None;
    }

    /// One message from the vehicle (already filtered to the vehicle's system id).
    pub fn handle(&mut self, now_us: u64, msg: &MavMessage) {
        match msg {
            MavMessage::HEARTBEAT(h) => {
                if h.mavtype == mav_type::GCS {
                    return;
                }
                let armed = h.base_mode & mode_flag::SAFETY_ARMED != 0;
                if self.telemetry.mode != Some(h.custom_mode) {
                    self.events.push(Event::Progress(format!("mode {}", mode_name(h.custom_mode))));
                }
                if armed != self.telemetry.armed {
                    self.events
                        .push(Event::Progress(if armed { "armed" } else { "disarmed" }.into()));
                }
                self.telemetry.mode = Some(h.custom_mode);
                self.telemetry.armed = armed;
                self.last_heartbeat_us = Some(now_us);
                if self.phase == Phase::WaitVehicle {
                    self.started_us = Some(now_us);
                    self.enter(Phase::Upload, now_us);
                }
            }
            MavMessage::MISSION_REQUEST_INT(r) if self.phase == Phase::Upload => {
                self.send_item(r.seq)
            }
            MavMessage::MISSION_REQUEST(r) if self.phase == Phase::Upload => self.send_item(r.seq),
            MavMessage::MISSION_ACK(a) if self.phase == Phase::Upload => {
                if a.mavtype == mission_result::ACCEPTED {
                    self.events
                        .push(Event::Progress(format!("mission uploaded: {} items", self.total())));
                    self.enter(Phase::Arm, now_us);
                } else {
                    self.finish(Outcome::Failed(format!(
                        "mission rejected: MAV_MISSION_RESULT {}",
                        a.mavtype
                    )));
                }
            }
            MavMessage::COMMAND_ACK(a) => {
                let ours = match self.phase {
                    Phase::Arm => a.command == cmd::COMPONENT_ARM_DISARM,
                    Phase::SetAuto => a.command == cmd::DO_SET_MODE,
                    _ => false,
                };
                if ours {
                    self.last_ack_result = Some(a.result);
                }
            }
            MavMessage::MISSION_CURRENT(c) => {
                if c.seq != self.telemetry.mission_seq && self.phase == Phase::Flying {
                    self.events.push(Event::Progress(format!(
                        "heading for item {}/{}",
                        c.seq,
                        self.total()
                    )));
                }
                self.telemetry.mission_seq = c.seq;
            }
            MavMessage::MISSION_ITEM_REACHED(r) => {
                self.telemetry.reached =
                    Some(self.telemetry.reached.map_or(r.seq, |x| x.max(r.seq)));
                self.events.push(Event::Progress(format!(
                    "reached item {}/{}",
                    r.seq,
                    self.total()
                )));
            }
            MavMessage::GLOBAL_POSITION_INT(g) => {
                self.telemetry.rel_alt_m = g.relative_alt as f32 * 1e-3;
                self.telemetry.max_rel_alt_m =
                    self.telemetry.max_rel_alt_m.max(self.telemetry.rel_alt_m);
                self.telemetry.lat_e7 = g.lat;
                self.telemetry.lon_e7 = g.lon;
            }
            MavMessage::NAV_CONTROLLER_OUTPUT(n) => self.telemetry.wp_dist_m = n.wp_dist,
            MavMessage::EXTENDED_SYS_STATE(e) => self.telemetry.landed_state = e.landed_state,
            MavMessage::BATTERY_STATUS(b) => {
                let mv: u32 =
                    b.voltages.iter().filter(|&&c| c != u16::MAX).map(|&c| c as u32).sum();
                self.telemetry.battery = Some((b.current_consumed, mv as f32 * 1e-3));
            }
            MavMessage::STATUSTEXT(t) => {
                let text = t.text.to_str().unwrap_or("<not UTF-8>").trim_end_matches('\0');
                self.last_text = Some(text.to_string());
            }
            _ => {}
        }
    }

    fn send_item(&mut self, seq: u16) {
        if (seq as usize) < self.items.len() && !self.requested.contains(&seq) {
            self.requested.push(seq);
        }
    }

    /// Messages to send now; call after every `handle` batch and on every loop step.
    pub fn poll(&mut self, now_us: u64, out: &mut Vec<MavMessage>) {
        for seq in core::mem::take(&mut self.requested) {
            out.push(self.item_msg(&self.items[seq as usize]));
        }
        if self.phase == Phase::Done {
            return;
        }
        // Our own heartbeat, 1 Hz, so the vehicle sees a live ground station.
        if now_us >= self.next_heartbeat_us {
            self.next_heartbeat_us = now_us + 1_000_000;
            out.push(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: mav_type::GCS,
                autopilot: mav_autopilot::INVALID,
                base_mode: 0,
                system_status: 0,
                mavlink_version: 3,
            }));
        }
        if let Some(s) = self.started_us {
            if now_us.saturating_sub(s) > self.timeout_us {
                self.finish(Outcome::TimedOut);
                return;
            }
        }
        let due =
            self.last_request_us == 0 || now_us.saturating_sub(self.last_request_us) >= RETRY_US;
        match self.phase {
            Phase::WaitVehicle | Phase::Done => {}
            Phase::Upload => {
                if due {
                    if self.tries >= UPLOAD_TRIES {
                        self.finish(Outcome::Failed(
                            "mission upload: no answer from the vehicle".into(),
                        ));
                        return;
                    }
                    self.tries += 1;
                    self.last_request_us = now_us;
                    out.push(MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
                        req_message_rate: STREAM_RATE_HZ,
                        target_system: self.vehicle.0,
                        target_component: self.vehicle.1,
                        req_stream_id: 0,
                        start_stop: 1,
                    }));
                    out.push(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                        count: self.items.len() as u16,
                        target_system: self.vehicle.0,
                        target_component: self.vehicle.1,
                        mission_type: 0,
                        opaque_id: 0,
                    }));
                }
            }
            Phase::Arm | Phase::SetAuto if self.final_refusal() => {
                let what = if self.phase == Phase::Arm { "arming" } else { "AUTO" };
                let why = self.refusal_reason();
                self.finish(Outcome::Failed(format!("{what} refused ({why})")));
            }
            Phase::Arm => {
                if self.telemetry.armed {
                    self.enter(Phase::SetAuto, now_us);
                } else if now_us.saturating_sub(self.phase_since_us) > ARM_WINDOW_US {
                    let why = self.refusal_reason();
                    self.finish(Outcome::Failed(format!("arming refused ({why})")));
                } else if due {
                    self.last_request_us = now_us;
                    out.push(
                        self.command(
                            cmd::COMPONENT_ARM_DISARM,
                            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                        ),
                    );
                }
            }
            Phase::SetAuto => {
                if self.telemetry.mode == Some(FlightMode::Auto.number()) {
                    self.enter(Phase::Flying, now_us);
                    self.been_armed_in_auto = true;
                } else if !self.telemetry.armed {
                    self.finish(Outcome::Failed("disarmed before AUTO was entered".into()));
                } else if now_us.saturating_sub(self.phase_since_us) > 10 * RETRY_US {
                    let why = self.refusal_reason();
                    self.finish(Outcome::Failed(format!("AUTO refused ({why})")));
                } else if due {
                    self.last_request_us = now_us;
                    let mode = FlightMode::Auto.number() as f32;
                    out.push(self.command(
                        cmd::DO_SET_MODE,
                        [mode_flag::CUSTOM_MODE_ENABLED as f32, mode, 0.0, 0.0, 0.0, 0.0, 0.0],
                    ));
                }
            }
            Phase::Flying => self.check_flight(now_us),
        }
        if self.phase == Phase::Flying
            && now_us.saturating_sub(self.last_progress_us) >= PROGRESS_US
        {
            self.last_progress_us = now_us;
            let t = &self.telemetry;
            self.events.push(Event::Progress(format!(
                "{} item {}/{} alt {:.1} m dist {} m",
                t.mode.map_or("?".into(), mode_name),
                t.mission_seq,
                self.total(),
                t.rel_alt_m,
                t.wp_dist_m
            )));
        }
    }

    /// The last answer to our command can not change by retrying.
    fn final_refusal(&self) -> bool {
        matches!(self.last_ack_result, Some(result::DENIED | result::UNSUPPORTED))
    }

    fn refusal_reason(&self) -> String {
        let mut why =
            self.last_ack_result.map_or("no answer".into(), |r| format!("MAV_RESULT {r}"));
        if let Some(t) = &self.last_text {
            why += &format!("; vehicle: \"{t}\"");
        }
        why
    }

    fn check_flight(&mut self, _now_us: u64) {
        let t = self.telemetry;
        let all_reached = t.reached.is_some_and(|r| r >= self.last_seq());
        let landed = !t.armed && (t.landed_state == landed_state::ON_GROUND || t.landed_state == 0);
        if self.ends_landed() {
            if all_reached && landed {
                self.finish(Outcome::Success);
            } else if !t.armed && !all_reached {
                // All reached and disarmed: wait for the landed state (EXTENDED_SYS_STATE can
                // trail the disarmed HEARTBEAT); the time limit catches a vehicle that never
                // reports on-ground.
                self.finish(Outcome::Failed(format!(
                    "disarmed at item {}/{} before the mission ended",
                    t.mission_seq,
                    self.total()
                )));
            }
        } else if all_reached {
            self.finish(Outcome::Success);
        } else if !t.armed {
            self.finish(Outcome::Failed(format!(
                "disarmed at item {}/{}",
                t.mission_seq,
                self.total()
            )));
        }
        if self.outcome.is_none() {
            let allowed = [
                FlightMode::Auto.number(),
                FlightMode::Rtl.number(),
                FlightMode::QRtl.number(),
                FlightMode::QLand.number(),
            ];
            match t.mode {
                Some(m) if m == FlightMode::Auto.number() => {}
                // Landing modes are what a mission's own RTL/land item may switch to.
                Some(m)
                    if allowed.contains(&m)
                        && self.ends_landed()
                        && t.mission_seq >= self.last_seq() => {}
                Some(m) => self.finish(Outcome::Failed(format!(
                    "left AUTO for {} at item {}/{} (failsafe?)",
                    mode_name(m),
                    t.mission_seq,
                    self.total()
                ))),
                None => {}
            }
        }
    }

    fn command(&self, command: u16, p: [f32; 7]) -> MavMessage {
        pacflyer_autopilot::mavlink::command_long(self.vehicle, command, &p)
    }

    fn item_msg(&self, it: &MissionItem) -> MavMessage {
        let to = Peer { system_id: self.vehicle.0, component_id: self.vehicle.1 };
        pacflyer_autopilot::gcs::render::mission_item(it, to, true, 0)
    }
}
