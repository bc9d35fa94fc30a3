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
//! MISSION_REQUEST(_INT) with the item. In the mission, item 0 is home (ArduPilot's
//! convention), so its count is never below 1; fence and rally lists count from their first
//! item. The three lists (`mission_type` MISSION, FENCE, RALLY) each have their own store, so
//! uploading one never touches another; MISSION_CLEAR_ALL with type ALL clears all three.
//! A fence upload is checked as a whole while it arrives (`crate::mission::validate`), so a
//! bad one ends with its error before the stored fence changes.

use super::reply::{Peer, Reply};
use crate::mavlink::consts::mission_result as mr;
use crate::storage::Storage;
use crate::types::mission_item::MissionItem;
use crate::types::time::Micros;

use crate::flash::FlashStr;
use crate::mission::store::{ListKind, MissionStore, StoreError, WriteSlots};
use crate::mission::validate::{validate_list, ListCheck};

/// Re-request the expected item after this long without it (MAVLink mission protocol and
/// ArduPilot: about 1 s).
pub const REREQUEST_US: u64 = 1_000_000;
/// Abandon an upload after this long without progress (ArduPilot: about 8 s).
pub const UPLOAD_TIMEOUT_US: u64 = 8_000_000;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Upload {
    link: u8,
    from: Peer,
    kind: ListKind,
    check: ListCheck,
    slots: WriteSlots,
    next: u16,
    /// Request with MISSION_REQUEST_INT (false after a legacy MISSION_ITEM arrived).
    int: bool,
    last_progress: Micros,
    last_request: Micros,
}

/// Who sent a mission message, when, and where its list lives (the store of the message's
/// `mission_type`). Passed by reference: on the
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
    /// This stored list was replaced or cleared.
    pub changed: Option<ListKind>,
    /// Why an item was refused, for STATUSTEXT.
    pub text: Option<FlashStr>,
}

impl Outcome {
    fn reply(r: Reply) -> Self {
        Outcome { reply: Some(r), changed: None, text: None }
    }
}

fn ack(to: Peer, result: u8, mission_type: u8) -> Outcome {
    Outcome::reply(Reply::MissionAck { to, result, mission_type })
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
        let ack = |result| ack(from, result, mtype);
        let Some(kind) = ListKind::from_mission_type(mtype) else {
            return ack(mr::UNSUPPORTED);
        };
        debug_assert_eq!(store.kind(), kind);
        if let Some(u) = &self.upload {
            if (u.link, u.from) != (link, from) {
                return ack(mr::DENIED);
            }
        }
        self.upload = None;
        if count == 0 {
            return match store.clear(storage) {
                Ok(()) => Outcome { changed: Some(kind), ..ack(mr::ACCEPTED) },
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
            kind,
            check: ListCheck::default(),
            slots,
            next: 0,
            int: true,
            last_progress: now,
            last_request: now,
        });
        Outcome::reply(Reply::MissionRequest { to: from, seq: 0, int: true, mission_type: mtype })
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
        if (u.link, u.from) != (link, from) || mtype != u.kind.mission_type() {
            // Not part of this upload: ignored (the owner of the upload is not disturbed).
            return Outcome::default();
        }
        debug_assert_eq!(store.kind(), u.kind);
        if !int {
            u.int = false;
        }
        if item.seq < u.next {
            // A duplicate of an item we have (the link doubled it, or the station answered a
            // request twice): ignored. Answering it with a request would start a second
            // request/item chain beside the first, and a link that duplicates datagrams would
            // multiply the chains without end; our request for `next` is out, and the timer
            // repeats it if it was lost. (ArduPilot answers INVALID_SEQUENCE, no request.)
            self.upload = Some(u);
            return Outcome::default();
        }
        let request =
            |seq| Reply::MissionRequest { to: from, seq, int: u.int, mission_type: mtype };
        if item.seq != u.next {
            // An item from the future: our request was lost or overtaken; ask again.
            u.last_request = now;
            self.upload = Some(u);
            return Outcome::reply(request(u.next));
        }
        let ack = |result| ack(from, result, mtype);
        if let Err(e) = validate_list(u.kind, item, u.slots.count, &mut u.check) {
            self.upload = None;
            return Outcome { text: e.text, ..ack(e.result) };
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
                Ok(()) => Outcome { changed: Some(u.kind), ..ack(mr::ACCEPTED) },
                Err(_) => ack(mr::ERROR),
            };
        }
        self.upload = Some(u);
        Outcome::reply(request(u.next))
    }

    /// MISSION_REQUEST_LIST (`store`: the list of `mtype`).
    pub fn handle_request_list(&self, from: Peer, mtype: u8, store: &MissionStore) -> Outcome {
        let count = reported_count(store);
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
        if seq >= reported_count(store) {
            return ack(from, mr::INVALID_SEQUENCE, mtype);
        }
        Outcome::reply(Reply::MissionItem { to: from, seq, int, mission_type: mtype })
    }

    /// MISSION_CLEAR_ALL of one list (`store`, of type `mtype`; the caller clears each list
    /// for MAV_MISSION_TYPE_ALL): also cancels an upload of that list in progress.
    pub fn handle_clear(
        &mut self,
        from: Peer,
        mtype: u8,
        store: &mut MissionStore,
        storage: &mut dyn Storage,
    ) -> Outcome {
        if self.upload.is_some_and(|u| u.kind == store.kind()) {
            self.upload = None;
        }
        match store.clear(storage) {
            Ok(()) => Outcome { changed: Some(store.kind()), ..ack(from, mr::ACCEPTED, mtype) },
            Err(_) => ack(from, mr::ERROR, mtype),
        }
    }

    /// Re-requests and the timeout: returns the link and the message to send, if any.
    pub fn update(&mut self, now: Micros) -> Option<(u8, Reply)> {
        let u = self.upload.as_mut()?;
        if now.since(u.last_progress) >= UPLOAD_TIMEOUT_US {
            let (link, to, mission_type) = (u.link, u.from, u.kind.mission_type());
            self.upload = None;
            let result = mr::OPERATION_CANCELLED;
            return Some((link, Reply::MissionAck { to, result, mission_type }));
        }
        if now.since(u.last_request) >= REREQUEST_US {
            u.last_request = now;
            let (to, seq, int, mission_type) = (u.from, u.next, u.int, u.kind.mission_type());
            return Some((u.link, Reply::MissionRequest { to, seq, int, mission_type }));
        }
        None
    }

    /// When [`update`](Self::update) next has something to do.
    pub fn poll_at(&self) -> Option<Micros> {
        let u = self.upload.as_ref()?;
        Some(u.last_request.plus_us(REREQUEST_US).min(u.last_progress.plus_us(UPLOAD_TIMEOUT_US)))
    }
}

/// The count a ground station sees: for the mission at least 1, item 0 being home.
pub fn reported_count(store: &MissionStore) -> u16 {
    match store.kind() {
        ListKind::Mission => store.count().max(1),
        ListKind::Fence | ListKind::Rally => store.count(),
    }
}
