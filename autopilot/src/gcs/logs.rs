//! The MAVLink log protocol over the storage's [`LogStore`]: LOG_REQUEST_LIST is answered
//! with one LOG_ENTRY per log, LOG_REQUEST_DATA with LOG_DATA chunks of 90 bytes, LOG_ERASE
//! deletes every log, LOG_REQUEST_END stops a transfer (MAVProxy `log list` / `log download`,
//! QGroundControl's log download page, pymavlink).
//!
//! As on ArduPilot, the requests are ignored while armed (a download competes with the
//! control loop for the link), and a store without logs answers a list with the one
//! LOG_ENTRY the protocol prescribes for none (id 0, num_logs 0).
//!
//! At most [`BURST`] LOG_DATA go out per core update, so that a download shares the line
//! with the streams and a UDP socket's buffer is not flooded; a ground station re-requests
//! what it lost.

use super::LinkId;
use crate::log::LogStore;
use crate::mavlink::messages::{
    LOG_DATA_DATA, LOG_ENTRY_DATA, LOG_REQUEST_DATA_DATA, LOG_REQUEST_LIST_DATA,
};
use crate::mavlink::MavMessage;

/// LOG_DATA per core update (32 x 90 bytes at the 100 Hz fast task, SCHED_FAST_HZ: about
/// 290 KB/s of vehicle time, far above a 57600-baud radio).
pub const BURST: u8 = 32;
/// Bytes per LOG_DATA.
pub const CHUNK: usize = 90;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Listing {
    link: LinkId,
    next: u16,
    last: u16,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Download {
    link: LinkId,
    id: u16,
    ofs: u32,
    end: u32,
    size: u32,
}

/// The protocol's state: at most one listing and one download at a time (a new request
/// replaces the old, as ArduPilot's).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LogServer {
    listing: Option<Listing>,
    /// A list with no logs: its one empty LOG_ENTRY is still to go out on this link.
    empty_list: Option<LinkId>,
    download: Option<Download>,
    budget: u8,
}

impl LogServer {
    pub const fn new() -> Self {
        LogServer { listing: None, empty_list: None, download: None, budget: BURST }
    }

    /// Once per core update: refills the LOG_DATA budget.
    pub fn update(&mut self) {
        self.budget = BURST;
    }

    /// Something is ready to go out.
    pub fn has_output(&self) -> bool {
        self.listing.is_some()
            || self.empty_list.is_some()
            || (self.download.is_some() && self.budget > 0)
    }

    pub fn handle_list(
        &mut self,
        link: LinkId,
        m: &LOG_REQUEST_LIST_DATA,
        store: Option<&mut dyn LogStore>,
    ) {
        let count = store.map_or(0, |s| s.count());
        if count == 0 {
            self.listing = None;
            self.empty_list = Some(link);
            return;
        }
        let first = m.start.max(1);
        let last = m.end.min(count);
        self.listing = (first <= last).then_some(Listing { link, next: first, last });
    }

    pub fn handle_data(
        &mut self,
        link: LinkId,
        m: &LOG_REQUEST_DATA_DATA,
        store: Option<&mut dyn LogStore>,
    ) {
        let Some(info) = store.and_then(|s| s.info(m.id)) else {
            return;
        };
        let end = m.ofs.saturating_add(m.count).min(info.size);
        let size = info.size;
        self.download = Some(Download { link, id: m.id, ofs: m.ofs, end: end.max(m.ofs), size });
    }

    pub fn handle_erase(&mut self, store: Option<&mut dyn LogStore>) {
        self.listing = None;
        self.download = None;
        if let Some(s) = store {
            s.erase_all();
        }
    }

    pub fn handle_end(&mut self) {
        self.listing = None;
        self.download = None;
    }

    /// The next LOG_ENTRY or LOG_DATA for `link`.
    pub fn poll(&mut self, link: LinkId, store: Option<&mut dyn LogStore>) -> Option<MavMessage> {
        if self.empty_list == Some(link) {
            self.empty_list = None;
            return Some(MavMessage::LOG_ENTRY(LOG_ENTRY_DATA::default()));
        }
        let store = store?;
        if let Some(l) = self.listing.filter(|l| l.link == link) {
            let count = store.count();
            let entry = store.info(l.next).unwrap_or_default();
            let msg = LOG_ENTRY_DATA {
                time_utc: entry.time_utc,
                size: entry.size,
                id: l.next,
                num_logs: count,
                last_log_num: count,
            };
            self.listing = (l.next < l.last).then_some(Listing { next: l.next + 1, ..l });
            return Some(MavMessage::LOG_ENTRY(msg));
        }
        let d = self.download.filter(|d| d.link == link && self.budget > 0)?;
        self.budget -= 1;
        let mut data = [0u8; CHUNK];
        let want = (d.end - d.ofs).min(CHUNK as u32) as usize;
        let n = store.read(d.id, d.ofs, &mut data[..want]);
        let next = d.ofs + n as u32;
        // The last chunk is the short one (a zero-length one when the log ends on a chunk
        // boundary), as ground stations expect.
        let more = n == CHUNK && (next < d.end || d.end == d.size);
        self.download = more.then_some(Download { ofs: next, ..d });
        Some(MavMessage::LOG_DATA(LOG_DATA_DATA { ofs: d.ofs, id: d.id, count: n as u8, data }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::tests::RamLogs;

    fn req_data(id: u16, ofs: u32, count: u32) -> LOG_REQUEST_DATA_DATA {
        LOG_REQUEST_DATA_DATA { ofs, count, id, target_system: 1, target_component: 1 }
    }

    fn drain(s: &mut LogServer, logs: &mut RamLogs) -> std::vec::Vec<MavMessage> {
        let mut out = std::vec::Vec::new();
        for _ in 0..1000 {
            s.update();
            match s.poll(0, Some(logs)) {
                Some(m) => out.push(m),
                None => break,
            }
        }
        out
    }

    #[test]
    fn no_logs_is_one_empty_entry() {
        let mut s = LogServer::new();
        let list = LOG_REQUEST_LIST_DATA { start: 0, end: 0xFFFF, ..Default::default() };
        s.handle_list(0, &list, None);
        assert!(s.has_output());
        let Some(MavMessage::LOG_ENTRY(e)) = s.poll(0, None) else { panic!() };
        assert_eq!((e.id, e.num_logs, e.last_log_num, e.size), (0, 0, 0, 0));
        assert!(s.poll(0, None).is_none());
    }

    #[test]
    fn list_and_download_a_log_whole() {
        let mut logs = RamLogs::default();
        for len in [10usize, 180, 200] {
            logs.begin();
            logs.append(&(0..len).map(|i| i as u8).collect::<std::vec::Vec<_>>());
            logs.end();
        }
        let mut s = LogServer::new();
        let list = LOG_REQUEST_LIST_DATA { start: 0, end: 0xFFFF, ..Default::default() };
        s.handle_list(0, &list, Some(&mut logs));
        let entries = drain(&mut s, &mut logs);
        let sizes: std::vec::Vec<_> = entries
            .iter()
            .map(|m| match m {
                MavMessage::LOG_ENTRY(e) => (e.id, e.num_logs, e.size),
                _ => panic!(),
            })
            .collect();
        assert_eq!(sizes, [(1, 3, 10), (2, 3, 180), (3, 3, 200)]);
        for (id, len) in [(2u16, 180usize), (3, 200)] {
            s.handle_data(0, &req_data(id, 0, u32::MAX), Some(&mut logs));
            let mut got = std::vec::Vec::new();
            let msgs = drain(&mut s, &mut logs);
            for m in &msgs {
                let MavMessage::LOG_DATA(d) = m else { panic!() };
                assert_eq!((d.id, d.ofs as usize), (id, got.len()));
                got.extend_from_slice(&d.data[..d.count as usize]);
            }
            assert_eq!(got, logs.logs[id as usize - 1]);
            let MavMessage::LOG_DATA(last) = msgs.last().unwrap() else { panic!() };
            assert!((last.count as usize) < CHUNK, "the transfer ends with a short chunk");
            assert_eq!(msgs.len(), len / CHUNK + 1);
        }
        // A part, then erase.
        s.handle_data(0, &req_data(3, 95, 10), Some(&mut logs));
        let msgs = drain(&mut s, &mut logs);
        let MavMessage::LOG_DATA(d) = &msgs[0] else { panic!() };
        assert_eq!((msgs.len(), d.ofs, d.count, d.data[0]), (1, 95, 10, 95));
        s.handle_erase(Some(&mut logs));
        assert_eq!(logs.count(), 0);
    }

    #[test]
    fn a_burst_is_bounded_per_update() {
        let mut logs = RamLogs::default();
        logs.begin();
        logs.append(&[7u8; 90 * 100]);
        let mut s = LogServer::new();
        s.handle_data(0, &req_data(1, 0, u32::MAX), Some(&mut logs));
        let mut n = 0;
        while s.poll(0, Some(&mut logs)).is_some() {
            n += 1;
        }
        assert_eq!(n, BURST as usize);
        assert!(!s.has_output());
        s.update();
        assert!(s.has_output());
        // Another link's poll gets nothing of it.
        assert!(s.poll(1, Some(&mut logs)).is_none());
    }
}
