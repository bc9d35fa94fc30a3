//! The MAVLink mission protocol (upload, download, clear) as a state machine on the core's clock.
//!
//! Upload: the ground station sends MISSION_COUNT; the vehicle requests each item in turn with
//! MISSION_REQUEST_INT (MISSION_REQUEST once the station has answered with a legacy
//! MISSION_ITEM), re-requests after [`REREQUEST_US`] of silence, gives up after
//! [`UPLOAD_TIMEOUT_US`] and ends with MISSION_ACK. Items are validated as they arrive
//! (`crate::mission::validate`); the first bad one ends the upload with its `MAV_MISSION_*` code.
//! The stored mission changes only when the last item has arrived (`crate::mission::store`).
//! One upload at a time: a second station is answered MAV_MISSION_DENIED meanwhile.
//!
//! Download is stateless: MISSION_REQUEST_LIST is answered with MISSION_COUNT, and each
//! MISSION_REQUEST(_INT) with the item. Item 0 is home (ArduPilot's convention), so the count
//! is never below 1. Only `MAV_MISSION_TYPE_MISSION` is stored: fence and rally lists are
//! reported empty and their uploads refused as unsupported.

use super::reply::{Peer, Reply};
use crate::mavlink::consts::{mission_result as mr, mission_type};
use crate::storage::Storage;
use crate::types::mission_item::MissionItem;
use crate::types::time::Micros;

use crate::mission::store::{MissionStore, StoreError, WriteSlots};
use crate::mission::validate::validate;

/// Re-request the expected item after this long without it (MAVLink mission protocol and
/// ArduPilot: about 1 s).
pub const REREQUEST_US: u64 = 1_000_000;
/// Abandon an upload after this long without progress (ArduPilot: about 8 s).
pub const UPLOAD_TIMEOUT_US: u64 = 8_000_000;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Upload {
    link: u8,
    from: Peer,
    slots: WriteSlots,
    next: u16,
    /// Request with MISSION_REQUEST_INT (false after a legacy MISSION_ITEM arrived).
    int: bool,
    last_progress: Micros,
    last_request: Micros,
}

/// Who sent a mission message, when, and where the mission lives. Passed by reference: on the
/// AVR more than 18 bytes of arguments go on the stack, which this toolchain miscompiles
/// (firmware/size-report.py checks for it).
pub struct Request<'a> {
    pub now: Micros,
    pub link: u8,
    pub from: Peer,
    pub store: &'a mut MissionStore,
    pub storage: &'a mut dyn Storage,
}

/// What a mission message caused.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outcome {
    /// The answer, on the link the message came from.
    pub reply: Option<Reply>,
    /// The stored mission was replaced or cleared.
    pub changed: bool,
}

impl Outcome {
    fn reply(r: Reply) -> Self {
        Outcome { reply: Some(r), changed: false }
    }
}

/// Upload state (at most one at a time).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MissionTransfer {
    upload: Option<Upload>,
}

impl MissionTransfer {
    pub const fn new() -> Self {
        MissionTransfer { upload: None }
    }

    /// An upload is in progress.
    pub fn busy(&self) -> bool {
        self.upload.is_some()
    }

    /// MISSION_COUNT: start (or restart) an upload of `count` items.
    pub fn handle_count(&mut self, rq: &mut Request, count: u16, mtype: u8) -> Outcome {
        let (now, link, from) = (rq.now, rq.link, rq.from);
        let (store, storage) = (&mut *rq.store, &mut *rq.storage);
        let ack =
            |result| Outcome::reply(Reply::MissionAck { to: from, result, mission_type: mtype });
        if mtype != mission_type::MISSION {
            return ack(mr::UNSUPPORTED);
        }
        if let Some(u) = &self.upload {
            if (u.link, u.from) != (link, from) {
                return ack(mr::DENIED);
            }
        }
        self.upload = None;
        if count == 0 {
            return match store.clear(storage) {
                Ok(()) => Outcome { reply: ack(mr::ACCEPTED).reply, changed: true },
                Err(_) => ack(mr::ERROR),
            };
        }
        let slots = match store.begin_write(storage, count) {
            Ok(s) => s,
            Err(StoreError::NoSpace) => return ack(mr::NO_SPACE),
            Err(StoreError::Storage(_)) => return ack(mr::ERROR),
        };
        self.upload = Some(Upload {
            link,
            from,
            slots,
            next: 0,
            int: true,
            last_progress: now,
            last_request: now,
        });
        Outcome::reply(Reply::MissionRequest { to: from, seq: 0, int: true })
    }

    /// MISSION_ITEM_INT (`int`) or MISSION_ITEM, already converted to a [`MissionItem`].
    pub fn handle_item(
        &mut self,
        rq: &mut Request,
        item: &MissionItem,
        mtype: u8,
        int: bool,
    ) -> Outcome {
        let (now, link, from) = (rq.now, rq.link, rq.from);
        let (store, storage) = (&mut *rq.store, &mut *rq.storage);
        let Some(mut u) = self.upload else { return Outcome::default() };
        if (u.link, u.from) != (link, from) || mtype != mission_type::MISSION {
            // Not part of this upload: ignored (the owner of the upload is not disturbed).
            return Outcome::default();
        }
        if !int {
            u.int = false;
        }
        if item.seq != u.next {
            // A duplicate or an item from the future: ask again for the one we need.
            u.last_request = now;
            self.upload = Some(u);
            return Outcome::reply(Reply::MissionRequest { to: from, seq: u.next, int: u.int });
        }
        let ack =
            |result| Outcome::reply(Reply::MissionAck { to: from, result, mission_type: mtype });
        if let Err(code) = validate(item, u.slots.count) {
            self.upload = None;
            return ack(code);
        }
        if store.write_item(storage, &u.slots, item.seq, item).is_err() {
            self.upload = None;
            return ack(mr::ERROR);
        }
        u.next += 1;
        u.last_progress = now;
        u.last_request = now;
        if u.next == u.slots.count {
            self.upload = None;
            return match store.commit(storage, u.slots) {
                Ok(()) => Outcome { reply: ack(mr::ACCEPTED).reply, changed: true },
                Err(_) => ack(mr::ERROR),
            };
        }
        self.upload = Some(u);
        Outcome::reply(Reply::MissionRequest { to: from, seq: u.next, int: u.int })
    }

    /// MISSION_REQUEST_LIST.
    pub fn handle_request_list(&self, from: Peer, mtype: u8, store: &MissionStore) -> Outcome {
        let count = if mtype == mission_type::MISSION { reported_count(store) } else { 0 };
        Outcome::reply(Reply::MissionCount { to: from, count, mission_type: mtype })
    }

    /// MISSION_REQUEST_INT (`int`) or MISSION_REQUEST for item `seq`.
    pub fn handle_request(
        &self,
        from: Peer,
        seq: u16,
        mtype: u8,
        int: bool,
        store: &MissionStore,
    ) -> Outcome {
        if mtype != mission_type::MISSION || seq >= reported_count(store) {
            return Outcome::reply(Reply::MissionAck {
                to: from,
                result: mr::INVALID_SEQUENCE,
                mission_type: mtype,
            });
        }
        Outcome::reply(Reply::MissionItem { to: from, seq, int })
    }

    /// MISSION_CLEAR_ALL: also cancels an upload in progress.
    pub fn handle_clear(
        &mut self,
        from: Peer,
        mtype: u8,
        store: &mut MissionStore,
        storage: &mut dyn Storage,
    ) -> Outcome {
        let ack =
            |result| Outcome::reply(Reply::MissionAck { to: from, result, mission_type: mtype });
        if mtype != mission_type::MISSION && mtype != mission_type::ALL {
            return ack(mr::UNSUPPORTED);
        }
        self.upload = None;
        match store.clear(storage) {
            Ok(()) => Outcome { reply: ack(mr::ACCEPTED).reply, changed: true },
            Err(_) => ack(mr::ERROR),
        }
    }

    /// Re-requests and the timeout: returns the link and the message to send, if any.
    pub fn update(&mut self, now: Micros) -> Option<(u8, Reply)> {
        let u = self.upload.as_mut()?;
        if now.since(u.last_progress) >= UPLOAD_TIMEOUT_US {
            let (link, to) = (u.link, u.from);
            self.upload = None;
            let result = mr::OPERATION_CANCELLED;
            return Some((
                link,
                Reply::MissionAck { to, result, mission_type: mission_type::MISSION },
            ));
        }
        if now.since(u.last_request) >= REREQUEST_US {
            u.last_request = now;
            return Some((u.link, Reply::MissionRequest { to: u.from, seq: u.next, int: u.int }));
        }
        None
    }

    /// When [`update`](Self::update) next has something to do.
    pub fn poll_at(&self) -> Option<Micros> {
        let u = self.upload.as_ref()?;
        Some(u.last_request.plus_us(REREQUEST_US).min(u.last_progress.plus_us(UPLOAD_TIMEOUT_US)))
    }
}

/// The count a ground station sees: at least 1, item 0 being home.
pub fn reported_count(store: &MissionStore) -> u16 {
    store.count().max(1)
}
