//! Mission messages from the ground, handed to the mission transfer state machine
//! (`super::mission_transfer`) and its answers queued on the link they came from.

use super::mission_transfer::{Outcome, Request};
use crate::mavlink::consts::{mission_result as mr, mission_type, severity};
use crate::mavlink::messages::{MavMessage, MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA};
use crate::mission::store::ListKind;
use crate::types::mission_item::MissionItem;
use crate::types::time::Micros;

use super::host::{GcsHost, VehicleCommand};
use super::link::LinkId;
use super::reply::{Peer, Reply};
use super::text::Text;
use super::Gcs;

/// A [`MissionItem`] from MISSION_ITEM_INT or the legacy MISSION_ITEM (the same field names),
/// with x/y already in 1e-7 degrees.
macro_rules! item_from {
    ($m:expr, $x:expr, $y:expr) => {
        MissionItem {
            seq: $m.seq,
            frame: $m.frame,
            command: $m.command,
            current: $m.current != 0,
            autocontinue: $m.autocontinue != 0,
            param1: $m.param1,
            param2: $m.param2,
            param3: $m.param3,
            param4: $m.param4,
            x: $x,
            y: $y,
            z: $m.z,
        }
    };
}

fn item_from_int(m: &MISSION_ITEM_INT_DATA) -> MissionItem {
    item_from!(m, m.x, m.y)
}

/// Legacy MISSION_ITEM: x/y in degrees as f32 (about 1 m resolution: why MISSION_ITEM_INT
/// exists). Converted in f32 (f64 is unreliable on the AVR); saturating, NaN -> 0.
fn item_from_float(m: &MISSION_ITEM_DATA) -> MissionItem {
    item_from!(m, (m.x * 1e7) as i32, (m.y * 1e7) as i32)
}

/// "Mission too big: max N items" (N: slots of this storage, home included; "Fence ..." and
/// "Rally ..." for those lists), built without `core::fmt` (the AVR build keeps its digit
/// tables in SRAM).
fn limit_text(kind: ListKind, capacity: u16) -> Text {
    let prefix = match kind {
        ListKind::Mission => crate::texts::MISSION_TOO_BIG,
        ListKind::Fence => crate::texts::FENCE_TOO_BIG,
        ListKind::Rally => crate::texts::RALLY_TOO_BIG,
    };
    let mut t = Text::from_flash(prefix);
    let (digits, at) = crate::flash::Decimal(capacity as u32).digits();
    for &d in &digits[at..] {
        t.push_ascii(d);
    }
    t.push_flash(crate::texts::ITEMS);
    t
}

impl Gcs {
    // Not inlined into the dispatcher: each handler's locals then share one stack slot
    // range instead of adding up (AVR stack).
    #[inline(never)]
    pub(super) fn handle_mission_message<H: GcsHost>(
        &mut self,
        now: Micros,
        link: LinkId,
        from: Peer,
        msg: &MavMessage,
        host: &mut H,
    ) {
        use MavMessage as M;
        // A mission_type outside MAV_MISSION_TYPE is a malformed request: ignored, so no
        // reply carries an invalid enum (strict decoders drop such frames).
        let mtype = match msg {
            M::MISSION_COUNT(m) => m.mission_type,
            M::MISSION_ITEM_INT(m) => m.mission_type,
            M::MISSION_ITEM(m) => m.mission_type,
            M::MISSION_REQUEST_LIST(m) => m.mission_type,
            M::MISSION_REQUEST_INT(m) => m.mission_type,
            M::MISSION_REQUEST(m) => m.mission_type,
            M::MISSION_CLEAR_ALL(m) => m.mission_type,
            _ => mission_type::MISSION,
        };
        if !matches!(
            mtype,
            mission_type::MISSION | mission_type::FENCE | mission_type::RALLY | mission_type::ALL
        ) {
            return;
        }
        let t = &mut self.transfer;
        if let M::MISSION_CLEAR_ALL(m) = msg {
            if mtype == mission_type::ALL
                && for_us(self.system_id, m.target_system, m.target_component)
            {
                // Every list; one ACK, the first failure if any.
                let mut result = mr::ACCEPTED;
                for kind in [ListKind::Mission, ListKind::Fence, ListKind::Rally] {
                    let list = host.list(kind);
                    let out = t.handle_clear(from, mtype, list.store, list.storage);
                    if let Some(Reply::MissionAck { result: r, .. }) = out.reply {
                        if result == mr::ACCEPTED {
                            result = r;
                        }
                    }
                    host.list_changed(now, kind);
                }
                let ack = Reply::MissionAck { to: from, result, mission_type: mtype };
                self.links[link as usize].queue.push(ack);
                return;
            }
        }
        // MISSION_COUNT of type ALL: refused below (handle_count); any store will do.
        let kind = ListKind::from_mission_type(mtype).unwrap_or(ListKind::Mission);
        let mission = host.list(kind);
        let (store, storage) = (mission.store, mission.storage);
        let out: Outcome = match msg {
            M::MISSION_COUNT(m) if for_us(self.system_id, m.target_system, m.target_component) => {
                let mut rq = Request { now, link, from, store, storage };
                let out = t.handle_count(&mut rq, m.count, m.mission_type);
                if matches!(out.reply, Some(Reply::MissionAck { result: mr::NO_SPACE, .. })) {
                    // NO_SPACE alone does not say how many would fit; the ground station shows
                    // this text (ArduPilot's "Only N items are supported" in spirit).
                    self.texts.push(severity::WARNING, limit_text(kind, store.capacity()));
                }
                out
            }
            M::MISSION_ITEM_INT(m)
                if for_us(self.system_id, m.target_system, m.target_component) =>
            {
                let item = item_from_int(m);
                let mut rq = Request { now, link, from, store, storage };
                t.handle_item(&mut rq, &item, m.mission_type, true)
            }
            M::MISSION_ITEM(m) if for_us(self.system_id, m.target_system, m.target_component) => {
                let item = item_from_float(m);
                let mut rq = Request { now, link, from, store, storage };
                t.handle_item(&mut rq, &item, m.mission_type, false)
            }
            M::MISSION_REQUEST_LIST(m)
                if for_us(self.system_id, m.target_system, m.target_component) =>
            {
                t.handle_request_list(from, m.mission_type, store)
            }
            M::MISSION_REQUEST_INT(m)
                if for_us(self.system_id, m.target_system, m.target_component) =>
            {
                t.handle_request(from, m.seq, m.mission_type, true, store)
            }
            M::MISSION_REQUEST(m)
                if for_us(self.system_id, m.target_system, m.target_component) =>
            {
                t.handle_request(from, m.seq, m.mission_type, false, store)
            }
            M::MISSION_CLEAR_ALL(m)
                if for_us(self.system_id, m.target_system, m.target_component) =>
            {
                t.handle_clear(from, m.mission_type, store, storage)
            }
            M::MISSION_SET_CURRENT(m)
                if for_us(self.system_id, m.target_system, m.target_component) =>
            {
                // Legacy: answered with MISSION_CURRENT (no ACK exists for it).
                let total = super::mission_transfer::reported_count(host.mission().store);
                if m.seq < total
                    && host.command(now, VehicleCommand::MissionSetCurrent { seq: m.seq }).is_ok()
                {
                    self.telemetry_stale = true;
                }
                Outcome { reply: Some(Reply::MissionCurrent), ..Outcome::default() }
            }
            // MISSION_ACK ends a download (nothing to do); anything else is not for us.
            _ => Outcome::default(),
        };
        if let Some(r) = out.reply {
            self.links[link as usize].queue.push(r);
        }
        if let Some(text) = out.text {
            self.texts.push(severity::WARNING, Text::from_flash(text));
        }
        if let Some(kind) = out.changed {
            host.list_changed(now, kind);
        }
    }
}

fn for_us(system_id: u8, system: u8, component: u8) -> bool {
    (system == 0 || system == system_id) && (component == 0 || component == super::COMPONENT_ID)
}
