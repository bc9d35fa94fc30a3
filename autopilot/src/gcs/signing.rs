//! MAVLink 2 signing, the vehicle's policy: the key and the signing timestamp, which frames
//! to accept, and their persistence. As ArduPilot (`GCS_Signing.cpp`) and the MAVLink
//! message-signing specification:
//!
//! - no key (never set, or set to all zeros): every frame is accepted, nothing is signed;
//! - with a key, every frame sent is signed, and a received frame is handled only if its
//!   signature matches and its timestamp passes the rules below, or it is on the
//!   [exception list](UNSIGNED_ACCEPTED), or it arrived on a link marked unsigned
//!   ([`Signing::set_link_unsigned`], ArduPilot's `MAVn_OPTIONS` bit 0, "signing disabled on
//!   this link": nothing signed out, anything accepted in);
//! - timestamp rules, per stream (sender's link id, system id, component id): a known stream's
//!   timestamp must be greater than the last one accepted on it (replays fail); a new stream's
//!   must be no more than one minute behind the vehicle's timestamp; the stream table is
//!   bounded ([`MAX_STREAMS`]) and a new stream is refused when it is full;
//! - the vehicle's timestamp follows the core's clock from the last reference, the shell's
//!   Unix time when it knows one, and every accepted timestamp; every frame sent takes the
//!   next value;
//! - it is stored whenever it has run [`SAVE_AHEAD_10US`] past the stored value (every 30 s by
//!   the clock, as ArduPilot, or at once after a jump), and at start it resumes at the stored
//!   value plus that margin plus the one-minute window, so that no frame accepted before a
//!   restart passes as a new stream after it.
//!
//! SETUP_SIGNING itself goes through the same acceptance (unsigned only when no key is set or
//! on an unsigned link), and is refused while armed (ArduPilot). The ground side (`mod.rs`)
//! calls [`Signing::check`] for each received frame and [`Signing::tx_timestamp`] for each
//! frame sent.

use crate::mavlink::frame::Header;
use crate::mavlink::signing::{self, FrameSignature, SecretKey, TIMESTAMP_MAX_10US};
use crate::storage::{Storage, StorageError};
use crate::types::time::Micros;

use super::link::LinkId;

/// Streams remembered (the MAVLink C library's default on the host; one ground station with
/// a few components on the board, where each costs 10 bytes of SRAM).
pub const MAX_STREAMS: usize = if cfg!(feature = "std") { 16 } else { 4 };
/// How far a new stream's timestamp may be behind the vehicle's: one minute (specification).
pub const NEW_STREAM_WINDOW_10US: u64 = 60 * 100_000;
/// The stored timestamp is renewed when the vehicle's has run this far past it (30 s).
pub const SAVE_AHEAD_10US: u64 = 30 * 100_000;
/// Messages accepted unsigned on every link: RADIO_STATUS, which SiK telemetry radios inject
/// without a key (ArduPilot's list also has the ardupilotmega RADIO, outside our set).
/// HEARTBEAT is not on it: as on ArduPilot, an unsigned ground station is not heard at all.
pub const UNSIGNED_ACCEPTED: [u32; 1] = [109];

/// Bytes of storage the signing block takes (two copies of the key record, two timestamp
/// slots).
pub const STORAGE_BYTES: usize = 2 * KEY_RECORD + 2 * TS_RECORD;
const KEY_RECORD: usize = 4 + 32 + 2;
const TS_RECORD: usize = 8 + 2;
/// Version of the stored layout ("PFS1").
const MAGIC: u32 = u32::from_le_bytes(*b"PFS1");

/// Why a received frame was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reject {
    /// No signature, and neither on the exception list nor on an unsigned link.
    Unsigned,
    /// A signature that does not match the key.
    BadSignature,
    /// Not newer than the last frame accepted on its stream.
    Replay,
    /// A new stream more than one minute behind the vehicle's timestamp.
    Stale,
    /// A new stream while the stream table is full.
    StreamsFull,
}

impl core::fmt::Display for Reject {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Reject::Unsigned => "unsigned frame on a signed link",
            Reject::BadSignature => "signature does not match the key",
            Reject::Replay => "timestamp not newer than the stream's last",
            Reject::Stale => "new stream more than a minute behind the vehicle's time",
            Reject::StreamsFull => "new stream while the stream table is full",
        })
    }
}

/// Counters of the signing policy (for tests and the ground's STATUSTEXT).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SigningStats {
    /// Frames with a valid signature and timestamp.
    pub accepted_signed: u32,
    /// Unsigned or wrongly signed frames let through (exception list, unsigned link).
    pub accepted_unsigned: u32,
    pub unsigned: u32,
    pub bad_signature: u32,
    pub replay: u32,
    pub stale: u32,
    pub streams_full: u32,
    /// Timestamp saves that failed (storage error).
    pub save_errors: u32,
}

impl SigningStats {
    /// Frames dropped, for every reason.
    pub fn rejected(&self) -> u32 {
        self.unsigned
            .saturating_add(self.bad_signature)
            .saturating_add(self.replay)
            .saturating_add(self.stale)
            .saturating_add(self.streams_full)
    }
}

#[derive(Clone, Copy)]
struct Stream {
    link_id: u8,
    system_id: u8,
    component_id: u8,
    timestamp_10us: u64,
}

/// What SETUP_SIGNING did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetupOutcome {
    Enabled,
    Disabled,
}

pub struct Signing {
    key: Option<SecretKey>,
    /// The vehicle's signing timestamp (10 us units since 2015).
    timestamp_10us: u64,
    /// Core time and timestamp at the last reference: the timestamp runs with the clock.
    reference: (Micros, u64),
    /// The value in storage.
    saved_10us: u64,
    /// Timestamp slot the next save writes (0 or 1).
    next_slot: u8,
    streams: [Stream; MAX_STREAMS],
    n_streams: u8,
    /// Bit per link: signing off on that link.
    unsigned_links: u8,
    stats: SigningStats,
    offset: usize,
}

impl Default for Signing {
    fn default() -> Self {
        Self::new()
    }
}

impl Signing {
    /// Signing off, nothing stored yet.
    pub const fn new() -> Self {
        Signing {
            key: None,
            timestamp_10us: 0,
            reference: (Micros::ZERO, 0),
            saved_10us: 0,
            next_slot: 0,
            streams: [Stream { link_id: 0, system_id: 0, component_id: 0, timestamp_10us: 0 };
                MAX_STREAMS],
            n_streams: 0,
            unsigned_links: 0,
            stats: SigningStats {
                accepted_signed: 0,
                accepted_unsigned: 0,
                unsigned: 0,
                bad_signature: 0,
                replay: 0,
                stale: 0,
                streams_full: 0,
                save_errors: 0,
            },
            offset: 0,
        }
    }

    /// Loads the key and timestamp stored at `offset` (nothing stored, or unreadable: signing
    /// off). The timestamp resumes past anything accepted before the restart (module doc).
    pub fn load(&mut self, now: Micros, storage: &mut dyn Storage, offset: usize) {
        self.offset = offset;
        let key = read_key(storage, offset);
        let (ts, slot) = read_timestamp(storage, offset);
        self.next_slot = slot;
        self.saved_10us = ts;
        self.key = key.filter(|k| !signing::is_zero_key(k));
        let start = if self.key.is_some() {
            ts.saturating_add(SAVE_AHEAD_10US + NEW_STREAM_WINDOW_10US + 1)
        } else {
            ts
        };
        self.timestamp_10us = start.min(TIMESTAMP_MAX_10US);
        self.reference = (now, self.timestamp_10us);
        self.n_streams = 0;
    }

    /// Signing on (a key is set).
    pub fn enabled(&self) -> bool {
        self.key.is_some()
    }

    /// Marks `link` (< 8) as a link without signing (a trusted local port).
    pub fn set_link_unsigned(&mut self, link: LinkId, unsigned: bool) {
        if let Some(bit) = 1u8.checked_shl(u32::from(link)) {
            if unsigned {
                self.unsigned_links |= bit;
            } else {
                self.unsigned_links &= !bit;
            }
        }
    }

    fn link_unsigned(&self, link: LinkId) -> bool {
        1u8.checked_shl(u32::from(link)).is_some_and(|bit| self.unsigned_links & bit != 0)
    }

    /// The key to check received frames of `link` with (`None`: nothing to check).
    pub fn rx_key(&self, link: LinkId) -> Option<&SecretKey> {
        self.key.as_ref().filter(|_| !self.link_unsigned(link))
    }

    pub fn stats(&self) -> SigningStats {
        self.stats
    }

    /// The vehicle's current signing timestamp.
    pub fn timestamp_10us(&self) -> u64 {
        self.timestamp_10us
    }

    /// Moves the timestamp on with the core's clock and, if known, the Unix time.
    pub fn advance(&mut self, now: Micros, unix_us: Option<u64>) {
        let (t0, ts0) = self.reference;
        let by_clock = ts0.saturating_add(now.0.saturating_sub(t0.0) / 10);
        let by_unix = unix_us.map_or(0, signing::timestamp_of_unix_us);
        self.timestamp_10us =
            self.timestamp_10us.max(by_clock).max(by_unix).min(TIMESTAMP_MAX_10US);
    }

    /// Whether to handle a frame that arrived on `link` with signature block `sig` (as the
    /// parser reported it, checked with [`rx_key`](Self::rx_key)). Counts the outcome.
    pub fn check(
        &mut self,
        now: Micros,
        link: LinkId,
        header: &Header,
        sig: Option<FrameSignature>,
    ) -> Result<(), Reject> {
        if self.key.is_none() {
            return Ok(());
        }
        let verdict = match sig {
            Some(s) if s.valid => self.check_stream(now, header, s),
            Some(_) => Err(Reject::BadSignature),
            None => Err(Reject::Unsigned),
        };
        let excepted = self.link_unsigned(link) || UNSIGNED_ACCEPTED.contains(&header.message_id);
        let c = &mut self.stats;
        match verdict {
            Ok(()) => {
                c.accepted_signed = c.accepted_signed.saturating_add(1);
                Ok(())
            }
            Err(_) if excepted => {
                c.accepted_unsigned = c.accepted_unsigned.saturating_add(1);
                Ok(())
            }
            Err(r) => {
                let n = match r {
                    Reject::Unsigned => &mut c.unsigned,
                    Reject::BadSignature => &mut c.bad_signature,
                    Reject::Replay => &mut c.replay,
                    Reject::Stale => &mut c.stale,
                    Reject::StreamsFull => &mut c.streams_full,
                };
                *n = n.saturating_add(1);
                Err(r)
            }
        }
    }

    /// The timestamp rules for a frame whose signature matched.
    fn check_stream(&mut self, now: Micros, h: &Header, s: FrameSignature) -> Result<(), Reject> {
        self.advance(now, None);
        let n = self.n_streams as usize;
        let found = self.streams[..n].iter().position(|st| {
            st.link_id == s.link_id
                && st.system_id == h.system_id
                && st.component_id == h.component_id
        });
        match found {
            Some(i) if s.timestamp_10us <= self.streams[i].timestamp_10us => {
                return Err(Reject::Replay)
            }
            Some(i) => self.streams[i].timestamp_10us = s.timestamp_10us,
            None => {
                if s.timestamp_10us.saturating_add(NEW_STREAM_WINDOW_10US) < self.timestamp_10us {
                    return Err(Reject::Stale);
                }
                if n >= MAX_STREAMS {
                    return Err(Reject::StreamsFull);
                }
                self.streams[n] = Stream {
                    link_id: s.link_id,
                    system_id: h.system_id,
                    component_id: h.component_id,
                    timestamp_10us: s.timestamp_10us,
                };
                self.n_streams += 1;
            }
        }
        self.timestamp_10us = self.timestamp_10us.max(s.timestamp_10us);
        Ok(())
    }

    /// The key and timestamp for the next frame sent on `link` (`None`: send it unsigned).
    pub fn tx_timestamp(&mut self, now: Micros, link: LinkId) -> Option<(&SecretKey, u64)> {
        if self.key.is_none() || self.link_unsigned(link) {
            return None;
        }
        self.advance(now, None);
        self.timestamp_10us = (self.timestamp_10us + 1).min(TIMESTAMP_MAX_10US);
        let ts = self.timestamp_10us;
        self.key.as_ref().map(|k| (k, ts))
    }

    /// True when the timestamp has run far enough past the stored one to be saved.
    pub fn save_due(&self) -> bool {
        self.key.is_some() && self.timestamp_10us > self.saved_10us.saturating_add(SAVE_AHEAD_10US)
    }

    /// Saves the timestamp into the next slot (the other keeps the previous value, so a write
    /// cut short loses nothing).
    pub fn save_timestamp(&mut self, storage: &mut dyn Storage) -> Result<(), StorageError> {
        let ts = self.timestamp_10us;
        let at = self.offset + 2 * KEY_RECORD + self.next_slot as usize * TS_RECORD;
        let r = storage.write(at, &ts_record(ts)).and_then(|()| storage.flush());
        match r {
            Ok(()) => {
                self.saved_10us = ts;
                self.next_slot ^= 1;
            }
            Err(_) => {
                self.stats.save_errors = self.stats.save_errors.saturating_add(1);
                // Retried after another interval, not on every frame.
                self.saved_10us = ts;
            }
        }
        r
    }

    /// SETUP_SIGNING (already accepted by [`check`](Self::check)): stores and activates `key`
    /// with `initial_10us`; an all-zero key turns signing off. The stream table starts empty.
    pub fn setup(
        &mut self,
        now: Micros,
        key: &SecretKey,
        initial_10us: u64,
        storage: &mut dyn Storage,
    ) -> Result<SetupOutcome, StorageError> {
        let off = signing::is_zero_key(key);
        // The same key again may not move the timestamp back (that would reopen replays).
        let ts = if self.key.as_ref() == Some(key) {
            initial_10us.max(self.timestamp_10us)
        } else {
            initial_10us
        }
        .min(TIMESTAMP_MAX_10US);
        let record = key_record(key);
        // Copy A first, then B: a write cut short leaves one whole copy, old or new.
        storage.write(self.offset, &record)?;
        storage.write(self.offset + KEY_RECORD, &record)?;
        let ts_at = self.offset + 2 * KEY_RECORD;
        storage.write(ts_at, &ts_record(ts))?;
        storage.write(ts_at + TS_RECORD, &ts_record(ts))?;
        storage.flush()?;
        self.key = (!off).then_some(*key);
        self.timestamp_10us = ts;
        self.saved_10us = ts;
        self.reference = (now, ts);
        self.next_slot = 0;
        self.n_streams = 0;
        Ok(if off { SetupOutcome::Disabled } else { SetupOutcome::Enabled })
    }
}

fn crc(bytes: &[u8]) -> u16 {
    bytes.iter().fold(0xFFFF, |c, &b| crate::mavlink::frame::crc_accumulate(b, c))
}

fn key_record(key: &SecretKey) -> [u8; KEY_RECORD] {
    let mut r = [0u8; KEY_RECORD];
    r[..4].copy_from_slice(&MAGIC.to_le_bytes());
    r[4..36].copy_from_slice(key);
    let c = crc(&r[..36]);
    r[36..].copy_from_slice(&c.to_le_bytes());
    r
}

fn ts_record(ts: u64) -> [u8; TS_RECORD] {
    let mut r = [0u8; TS_RECORD];
    r[..8].copy_from_slice(&ts.to_le_bytes());
    let c = crc(&r[..8]);
    r[8..].copy_from_slice(&c.to_le_bytes());
    r
}

/// The key of the first whole copy (A, else B); `None` if neither is.
fn read_key(storage: &mut dyn Storage, offset: usize) -> Option<SecretKey> {
    (0..2).find_map(|copy| {
        let mut r = [0u8; KEY_RECORD];
        storage.read(offset + copy * KEY_RECORD, &mut r).ok()?;
        let whole = r[..4] == MAGIC.to_le_bytes() && r[36..] == crc(&r[..36]).to_le_bytes();
        whole.then(|| r[4..36].try_into().ok()).flatten()
    })
}

/// The larger of the whole timestamp slots (0 if none) and the slot to write next (the
/// other one).
fn read_timestamp(storage: &mut dyn Storage, offset: usize) -> (u64, u8) {
    let mut best: Option<(u64, u8)> = None;
    for slot in 0..2u8 {
        let mut r = [0u8; TS_RECORD];
        let at = offset + 2 * KEY_RECORD + slot as usize * TS_RECORD;
        if storage.read(at, &mut r).is_err() || r[8..] != crc(&r[..8]).to_le_bytes() {
            continue;
        }
        let ts = u64::from_le_bytes(r[..8].try_into().unwrap_or([0; 8]));
        if best.is_none_or(|(b, _)| ts > b) {
            best = Some((ts, slot));
        }
    }
    best.map_or((0, 0), |(ts, slot)| (ts, slot ^ 1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mavlink::frame::Version;
    use crate::storage::RamStorage;
    use proptest::prelude::*;

    const KEY: SecretKey = [7; 32];

    fn header(sys: u8, comp: u8, id: u32) -> Header {
        Header {
            version: Version::V2,
            sequence: 0,
            system_id: sys,
            component_id: comp,
            message_id: id,
        }
    }

    fn sig(link_id: u8, ts: u64) -> Option<FrameSignature> {
        Some(FrameSignature { link_id, timestamp_10us: ts, valid: true })
    }

    fn keyed(ts: u64) -> (Signing, RamStorage<256>) {
        let mut s = Signing::new();
        let mut st = RamStorage::new();
        s.load(Micros(0), &mut st, 0);
        s.setup(Micros(0), &KEY, ts, &mut st).unwrap();
        (s, st)
    }

    #[test]
    fn without_a_key_everything_passes_and_nothing_is_signed() {
        let mut s = Signing::new();
        s.load(Micros(0), &mut RamStorage::<256>::new(), 0);
        assert!(!s.enabled());
        assert_eq!(s.check(Micros(0), 0, &header(255, 190, 76), None), Ok(()));
        assert!(s.tx_timestamp(Micros(0), 0).is_none());
        assert!(s.rx_key(0).is_none());
    }

    #[test]
    fn unsigned_and_bad_signatures_are_dropped_except_the_list_and_unsigned_links() {
        let (mut s, _) = keyed(1_000_000);
        let h = header(255, 190, 76);
        assert_eq!(s.check(Micros(0), 0, &h, None), Err(Reject::Unsigned));
        let bad = Some(FrameSignature { link_id: 0, timestamp_10us: 2_000_000, valid: false });
        assert_eq!(s.check(Micros(0), 0, &h, bad), Err(Reject::BadSignature));
        assert_eq!(s.check(Micros(0), 0, &header(51, 68, 109), None), Ok(()), "RADIO_STATUS");
        s.set_link_unsigned(2, true);
        assert_eq!(s.check(Micros(0), 2, &h, None), Ok(()));
        assert_eq!(s.check(Micros(0), 2, &h, bad), Ok(()));
        assert!(s.tx_timestamp(Micros(0), 2).is_none(), "nothing signed on an unsigned link");
        assert!(s.rx_key(2).is_none());
        assert!(s.tx_timestamp(Micros(0), 0).is_some());
        let st = s.stats();
        assert_eq!(
            (st.unsigned, st.bad_signature, st.accepted_unsigned, st.rejected()),
            (1, 1, 3, 2)
        );
    }

    #[test]
    fn zero_key_turns_signing_off() {
        let (mut s, mut st) = keyed(5);
        assert_eq!(s.setup(Micros(0), &[0; 32], 0, &mut st), Ok(SetupOutcome::Disabled));
        assert!(!s.enabled());
        let mut again = Signing::new();
        again.load(Micros(0), &mut st, 0);
        assert!(!again.enabled(), "off after a restart too");
    }

    #[test]
    fn key_and_timestamp_survive_a_restart_and_resume_past_the_window() {
        let (mut s, mut st) = keyed(10_000_000);
        // 95 s of clock: saved at least every 30 s of timestamp.
        for t in 0..=95u64 {
            s.advance(Micros(t * 1_000_000), None);
            if s.save_due() {
                s.save_timestamp(&mut st).unwrap();
            }
        }
        let before = s.timestamp_10us();
        assert!(before >= 10_000_000 + 95 * 100_000);
        let mut r = Signing::new();
        r.load(Micros(0), &mut st, 0);
        assert!(r.enabled());
        assert!(
            r.timestamp_10us() > before + NEW_STREAM_WINDOW_10US,
            "{} {before}",
            r.timestamp_10us()
        );
        // A frame signed before the restart is refused as a new stream.
        assert_eq!(
            r.check(Micros(0), 0, &header(255, 190, 76), sig(0, before)),
            Err(Reject::Stale)
        );
    }

    #[test]
    fn a_torn_key_write_leaves_the_other_copy() {
        let (_, mut st) = keyed(5);
        // The second setup's first copy half written, the second still the old key.
        let mut rec = key_record(&[9; 32]);
        rec[20] ^= 0xFF;
        st.write(0, &rec).unwrap();
        let mut s = Signing::new();
        s.load(Micros(0), &mut st, 0);
        assert_eq!(s.key, Some(KEY));
        // Both copies garbage: no key (never a key made of garbage).
        st.write(KEY_RECORD, &rec).unwrap();
        s.load(Micros(0), &mut st, 0);
        assert_eq!(s.key, None);
    }

    #[test]
    fn full_stream_table_refuses_new_streams_but_keeps_the_known_ones() {
        let (mut s, _) = keyed(1_000_000);
        for c in 0..MAX_STREAMS as u8 {
            assert_eq!(s.check(Micros(0), 0, &header(255, c, 0), sig(0, 1_000_100)), Ok(()));
        }
        assert_eq!(
            s.check(Micros(0), 0, &header(254, 1, 0), sig(0, 1_000_200)),
            Err(Reject::StreamsFull)
        );
        assert_eq!(s.check(Micros(0), 0, &header(255, 0, 0), sig(0, 1_000_300)), Ok(()));
    }

    proptest! {
        /// On any sequence of signed frames of a few streams: a frame is accepted exactly when
        /// its timestamp is above its stream's last accepted one, or, for a new stream, no more
        /// than a minute behind the vehicle's timestamp (which never goes back).
        #[test]
        fn timestamp_rules(frames in proptest::collection::vec((0u8..3, 0u8..3, 0u64..20_000_000, 0u64..2_000_000), 1..80)) {
            let (mut s, _) = keyed(10_000_000);
            let mut last: std::collections::HashMap<(u8, u8), u64> = Default::default();
            let mut now = 0u64;
            let mut vehicle_prev = s.timestamp_10us();
            for (link_id, comp, ts, dt_us) in frames {
                now += dt_us;
                let t = Micros(now);
                // The model: the vehicle's timestamp before this frame, by the clock.
                s.advance(t, None);
                let vehicle = s.timestamp_10us();
                prop_assert!(vehicle >= vehicle_prev);
                let want = match last.get(&(link_id, comp)) {
                    Some(&l) => ts > l,
                    None => ts + NEW_STREAM_WINDOW_10US >= vehicle,
                };
                let got = s.check(t, 0, &header(255, comp, 76), sig(link_id, ts));
                prop_assert_eq!(got.is_ok(), want, "ts {} vehicle {} last {:?}", ts, vehicle, last.get(&(link_id, comp)));
                if want {
                    last.insert((link_id, comp), ts);
                    prop_assert!(s.timestamp_10us() >= ts);
                }
                // Replaying the same frame always fails.
                prop_assert!(s.check(t, 0, &header(255, comp, 76), sig(link_id, ts)).is_err());
                vehicle_prev = s.timestamp_10us();
            }
        }

        /// Sent timestamps strictly increase, across saves and a restart.
        #[test]
        fn sent_timestamps_increase(steps in proptest::collection::vec(0u64..40_000_000, 1..40)) {
            let (mut s, mut st) = keyed(1);
            let mut now = 0u64;
            let mut prev = 0u64;
            for (i, dt) in steps.iter().enumerate() {
                now += dt;
                if i == steps.len() / 2 {
                    let mut r = Signing::new();
                    r.load(Micros(now), &mut st, 0);
                    s = r;
                }
                let (_, ts) = s.tx_timestamp(Micros(now), 0).unwrap();
                prop_assert!(ts > prev);
                prev = ts;
                if s.save_due() {
                    s.save_timestamp(&mut st).unwrap();
                }
            }
        }
    }
}
