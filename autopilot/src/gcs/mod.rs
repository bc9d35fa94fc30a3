//! The ground side: MAVLink protocols as state machines on the core's clock.
//!
//! [`Gcs`] owns one [`Link`] per ground link (own parser, sequence numbers, stream rates and
//! queues) plus the state shared by all links (STATUSTEXT ring, mission upload, the cached
//! telemetry snapshot). It talks to the rest of the core only through [`GcsHost`].
//!
//! Call order (all on the core's clock, `now` monotonic):
//! 1. [`Gcs::handle_link_bytes`] with whatever bytes arrived on a link (any chunking);
//! 2. [`Gcs::update`] once per core update: vehicle texts, mission re-requests and timeouts,
//!    the telemetry snapshot when a stream is due;
//! 3. [`Gcs::poll_link_bytes`] per link until it returns `None`: each call writes one frame.
//!
//! With the `ftp` feature it also serves MAVLink FTP (`ftp.rs`: the `@PARAM/param.pck`
//! parameter file, `param_pck.rs`).
//!
//! # No-panic contract
//!
//! No byte sequence on any link, no message content and no call order can make these
//! functions panic; memory is fixed (no heap) and each call does a bounded amount of work.
//! `tests/gcs_fuzz.rs` and the proptests in `tests.rs` hold the code to this.

// The legacy messages (MISSION_ITEM, MISSION_REQUEST, SET_MODE, REQUEST_DATA_STREAM...) are
// deprecated in the XML but still sent by MAVProxy, Mission Planner and older scripts.
#![allow(deprecated)]

pub mod commands;
#[cfg(feature = "ftp")]
pub mod ftp;
pub mod host;
pub mod host_impl;
pub mod link;
#[cfg(feature = "logs")]
pub mod logs;
pub mod mission_transfer;
mod missions;
#[cfg(feature = "ftp")]
pub mod param_pck;
mod params_proto;
pub mod render;
pub mod reply;
pub mod signing;
pub mod streams;
pub mod text;

pub use host::{
    GcsHost, GpsRaw, NavOutput, Position, Refusal, SetParamError, Telemetry, VehicleCommand,
};
pub use link::{Link, LinkId, LinkStats};
pub use reply::{Peer, Reply};
pub use text::Text;

use crate::mavlink::consts::mav_type;
#[cfg(feature = "signing")]
use crate::mavlink::frame::sign;
use crate::mavlink::frame::{serialize, Header, Version};
use crate::mavlink::messages::MavMessage;
use crate::mavlink::MIN_SERIALIZE_BUF;
use crate::mission::store::ListKind;
use crate::params::{ParamId, Params};
use crate::storage::Storage;
use crate::types::time::Micros;
use mission_transfer::MissionTransfer;
#[cfg(feature = "signing")]
use signing::Signing;
use signing::SigningStats;
use text::TextRing;

/// Ground links: 4 on the host (SITL serves UDP 14550, UDP 14540 and TCP 5760), 1 on the
/// board (USART0), where each link costs about 480 bytes of SRAM.
pub const MAX_LINKS: usize = if cfg!(feature = "std") { 4 } else { 1 };

/// Our component id (MAV_COMP_ID_AUTOPILOT1).
pub const COMPONENT_ID: u8 = 1;
/// System id when the parameter table has no SYSID_THISMAV.
pub const DEFAULT_SYSTEM_ID: u8 = 1;
/// Ground station system id when the table has no SYSID_MYGCS (ArduPilot's default, 255:
/// MAVProxy, QGroundControl, pymavlink; MAVSDK uses 245).
pub const DEFAULT_MY_GCS: u8 = 255;

/// SYSID_THISMAV and SYSID_MYGCS (rows `sysid`, `mygcs`), defaults when absent or out of range.
fn system_ids(params: &Params, sysid: Option<usize>, mygcs: Option<usize>) -> (u8, u8) {
    let id = |i: Option<usize>| {
        i.and_then(|i| params.get_index(i)).filter(|v| (1.0..=255.0).contains(v)).map(|v| v as u8)
    };
    (id(sysid).unwrap_or(DEFAULT_SYSTEM_ID), id(mygcs).unwrap_or(DEFAULT_MY_GCS))
}

/// The MAVLink ground interface of the core.
pub struct Gcs {
    links: [Link; MAX_LINKS],
    texts: TextRing,
    transfer: MissionTransfer,
    telemetry: Telemetry,
    /// A command changed the vehicle: refresh the snapshot at the next update.
    telemetry_stale: bool,
    /// When the snapshot was taken: it is fresh for every stream that fell due by then.
    telemetry_at: Micros,
    /// Main-loop load reported by the shell (SYS_STATUS `load`), 0.1 %.
    load_permille: u16,
    /// The shell's error counters (SYS_STATUS `errors_count1..4`).
    error_counts: [u16; 4],
    /// The pulses on the shell's outputs OUT1-8, us (SERVO_OUTPUT_RAW), 0 until reported.
    output_pulses_us: [u16; 8],
    /// Unix time at boot from the shell, us (0 = unknown), and the board's unique id
    /// (AUTOPILOT_VERSION `uid`, 0 = none).
    unix_boot_us: u64,
    uid: u64,
    now: Micros,
    system_id: u8,
    sysid_param: Option<usize>,
    /// SYSID_MYGCS: the ground station whose heartbeats the GCS failsafe counts.
    my_gcs: u8,
    mygcs_param: Option<usize>,
    /// MAVLink FTP: the parameter file (`ftp` feature).
    #[cfg(feature = "ftp")]
    ftp: ftp::FtpServer,
    /// The MAVLink log protocol over the storage's log store (`logs` feature).
    #[cfg(feature = "logs")]
    logs: logs::LogServer,
    /// MAVLink 2 signing: key, timestamp, streams (`signing.rs`; `signing` feature).
    #[cfg(feature = "signing")]
    signing: Signing,
    /// Rejected frames already reported in a STATUSTEXT, and when.
    #[cfg(feature = "signing")]
    reported_rejects: u32,
    #[cfg(feature = "signing")]
    report_at: Option<Micros>,
}

/// At most one STATUSTEXT about rejected frames per this interval (a flood of unsigned
/// frames must not become a flood of texts).
pub const REJECT_REPORT_INTERVAL_US: u64 = 10_000_000;

impl Gcs {
    /// `params` gives SYSID_THISMAV and SYSID_MYGCS. The stored mission is not the ground
    /// side's: the host lends it for each call ([`GcsHost::mission`]).
    pub fn new(params: &Params) -> Self {
        // By id, not by name: the names would be string constants in the AVR's SRAM.
        let sysid_param = Some(ParamId::SYSID_THISMAV as usize);
        let mygcs_param = Some(ParamId::SYSID_MYGCS as usize);
        let (system_id, my_gcs) = system_ids(params, sysid_param, mygcs_param);
        Gcs {
            links: core::array::from_fn(|_| Link::new()),
            texts: TextRing::new(),
            transfer: MissionTransfer::new(),
            telemetry: Telemetry::initial(),
            telemetry_stale: true,
            telemetry_at: Micros::ZERO,
            load_permille: 0,
            error_counts: [0; 4],
            output_pulses_us: [0; 8],
            unix_boot_us: 0,
            uid: 0,
            now: Micros::ZERO,
            system_id,
            sysid_param,
            my_gcs,
            mygcs_param,
            #[cfg(feature = "ftp")]
            ftp: ftp::FtpServer::new(),
            #[cfg(feature = "logs")]
            logs: logs::LogServer::new(),
            #[cfg(feature = "signing")]
            signing: Signing::new(),
            #[cfg(feature = "signing")]
            reported_rejects: 0,
            #[cfg(feature = "signing")]
            report_at: None,
        }
    }

    /// Loads the signing key and timestamp stored at `offset` (the core's storage layout);
    /// without them, or without the `signing` feature, signing is off.
    pub fn load_signing(&mut self, now: Micros, storage: &mut dyn Storage, offset: usize) {
        #[cfg(feature = "signing")]
        self.signing.load(now, storage, offset);
        #[cfg(not(feature = "signing"))]
        let _ = (now, storage, offset);
    }

    /// Marks `link` as a link without signing (a trusted local port, as ArduPilot's
    /// `MAVn_OPTIONS` bit 0): once a key is set, it still accepts unsigned frames and sends
    /// unsigned ones. Links >= [`MAX_LINKS`] are ignored.
    pub fn set_link_unsigned(&mut self, link: LinkId, unsigned: bool) {
        #[cfg(feature = "signing")]
        if (link as usize) < MAX_LINKS {
            self.signing.set_link_unsigned(link, unsigned);
        }
        #[cfg(not(feature = "signing"))]
        let _ = (link, unsigned);
    }

    /// Signing on (a key is set), and its counters.
    pub fn signing_enabled(&self) -> bool {
        #[cfg(feature = "signing")]
        return self.signing.enabled();
        #[cfg(not(feature = "signing"))]
        false
    }

    pub fn signing_stats(&self) -> SigningStats {
        #[cfg(feature = "signing")]
        return self.signing.stats();
        #[cfg(not(feature = "signing"))]
        SigningStats::default()
    }

    /// The line rate of `link` in bytes/s (a UART's baud / 10), for pacing FTP bursts as
    /// ArduPilot does on links without flow control; 0 (the default): not paced (UDP, TCP).
    #[cfg(feature = "ftp")]
    pub fn set_link_bandwidth(&mut self, link: LinkId, bytes_per_s: u32) {
        self.ftp.set_link_bandwidth(link, bytes_per_s);
    }

    /// Our MAVLink system id (SYSID_THISMAV).
    pub fn system_id(&self) -> u8 {
        self.system_id
    }

    /// When the last HEARTBEAT of the ground station SYSID_MYGCS (MAV_TYPE_GCS) arrived on any
    /// link; the GCS failsafe compares it with FS_GCS_TIMEOUT. As on ArduPilot, heartbeats of
    /// other ground stations (e.g. MAVSDK's 245) do not count unless SYSID_MYGCS says so.
    pub fn last_gcs_heartbeat(&self) -> Option<Micros> {
        self.links.iter().filter_map(|l| l.last_gcs_heartbeat).max()
    }

    /// Counters of link `link` (`None` for a link number >= [`MAX_LINKS`]).
    pub fn link_stats(&self, link: LinkId) -> Option<LinkStats> {
        self.links.get(link as usize).map(Link::stats)
    }

    /// The main loop's load in 0.1 % (busy time / period x 1000), for SYS_STATUS `load`. Only
    /// the shell can measure it (the core owns no clock): SITL and firmware call this once
    /// per loop or per second; values above 1000 are clamped.
    pub fn set_load_permille(&mut self, load: u16) {
        self.load_permille = load.min(1000);
    }

    /// The pulses on the shell's outputs OUT1-8, us (SERVO_OUTPUT_RAW).
    pub fn set_output_pulses_us(&mut self, pulses_us: [u16; 8]) {
        self.output_pulses_us = pulses_us;
    }

    /// The shell's last output pulses OUT1-8 (what SERVO_OUTPUT_RAW and the log's RCOU carry), us.
    pub fn output_pulses_us(&self) -> [u16; 8] {
        self.output_pulses_us
    }

    /// The shell's error counters for SYS_STATUS `errors_count1..4`.
    pub fn set_error_counts(&mut self, counts: [u16; 4]) {
        self.error_counts = counts;
    }

    /// Unix time at boot (us), for SYSTEM_TIME: the shell knows the wall clock (SITL) or a
    /// GPS time (board), the core does not.
    pub fn set_unix_boot_us(&mut self, unix_us: u64) {
        self.unix_boot_us = unix_us;
    }

    /// Unix time at boot (us) as the shell set it (0: unknown).
    pub fn unix_boot_us(&self) -> u64 {
        self.unix_boot_us
    }

    /// The unique id of this board for AUTOPILOT_VERSION `uid` (0: none, as without one).
    pub fn set_uid(&mut self, uid: u64) {
        self.uid = uid;
    }

    /// The STATUSTEXT ring (the onboard log reads it with its own cursor).
    pub fn texts(&self) -> &TextRing {
        &self.texts
    }

    /// Queues a text for STATUSTEXT on every link.
    pub fn send_text(&mut self, severity: u8, text: &str) {
        self.texts.push(severity, Text::new(text));
    }

    /// Queues a composed text for STATUSTEXT on every link.
    pub fn send_composed_text(&mut self, severity: u8, text: Text) {
        self.texts.push(severity, text);
    }

    /// Queues a formatted text (cut to 50 characters) for STATUSTEXT on every link.
    pub fn send_text_display(&mut self, severity: u8, text: &dyn core::fmt::Display) {
        self.texts.push(severity, Text::display(text));
    }

    /// Feeds bytes received on `link` (any chunking; garbage is skipped and counted) and
    /// handles every complete message. Bytes for a link >= [`MAX_LINKS`] are ignored.
    pub fn handle_link_bytes<H: GcsHost>(
        &mut self,
        now: Micros,
        link: LinkId,
        mut bytes: &[u8],
        host: &mut H,
    ) {
        let i = link as usize;
        if i >= MAX_LINKS {
            return;
        }
        // One frame at a time: the parser's borrow ends before the handler runs.
        #[cfg(feature = "signing")]
        while let Some((header, msg)) =
            self.links[i].parser.parse_keyed(&mut bytes, self.signing.rx_key(link))
        {
            if header.system_id == self.system_id && header.component_id == COMPONENT_ID {
                // Our own frames echoed back: no stream of theirs in the signing table.
                continue;
            }
            let sig = self.links[i].parser.last_signature();
            if self.signing.check(now, link, &header, sig).is_err() {
                continue;
            }
            if self.signing.save_due() {
                // A failure is counted; the next save retries after another interval.
                let _ = self.signing.save_timestamp(host.storage());
            }
            self.handle_message(now, link, &header, &msg, host);
        }
        #[cfg(not(feature = "signing"))]
        while let Some((header, msg)) = self.links[i].parser.parse(&mut bytes) {
            self.handle_message(now, link, &header, &msg, host);
        }
    }

    /// Handles one decoded message from `link` (tests and shells with their own framing): a
    /// trusted path, without the signing checks of [`handle_link_bytes`](Self::handle_link_bytes).
    /// Out of line: inlined into `handle_link_bytes`, its temporaries would sit on the stack
    /// under the frame parser's as well (the AVR build's deepest path).
    #[inline(never)]
    pub fn handle_message<H: GcsHost>(
        &mut self,
        now: Micros,
        link: LinkId,
        header: &Header,
        msg: &MavMessage,
        host: &mut H,
    ) {
        if link as usize >= MAX_LINKS {
            return;
        }
        self.now = self.now.max(now);
        let from = Peer { system_id: header.system_id, component_id: header.component_id };
        let l = &mut self.links[link as usize];
        l.last_rx = Some(now);
        if header.system_id == self.system_id && header.component_id == COMPONENT_ID {
            // Our own frames echoed back (a looped-back link): never act on them.
            return;
        }
        use MavMessage as M;
        match msg {
            M::HEARTBEAT(hb) => {
                if hb.mavtype == mav_type::GCS && header.system_id == self.my_gcs {
                    l.last_gcs_heartbeat = Some(now);
                }
            }
            M::PARAM_REQUEST_LIST(m) if self.for_us(m.target_system, m.target_component) => {
                self.links[link as usize].start_param_list(now);
            }
            M::PARAM_REQUEST_READ(m) if self.for_us(m.target_system, m.target_component) => {
                self.handle_param_read(link, m);
            }
            M::PARAM_SET(m) if self.for_us(m.target_system, m.target_component) => {
                self.handle_param_set(now, m, host);
            }
            M::COMMAND_LONG(m) if self.for_us(m.target_system, m.target_component) => {
                let c = commands::CommandIn::from_long(m);
                self.handle_command(now, link, from, &c, host);
            }
            // The six-position calibration's older answer (MAVProxy: command = the position,
            // QGC: 0; result 1), taken while it waits, as ArduPilot does; no ACK to an ACK.
            #[cfg(feature = "accel_cal6")]
            M::COMMAND_ACK(m)
                if m.command <= 6
                    && m.result == crate::mavlink::consts::result::TEMPORARILY_REJECTED =>
            {
                let _ = host.command(now, VehicleCommand::AccelcalPlaced(None));
            }
            M::COMMAND_INT(m) if self.for_us(m.target_system, m.target_component) => {
                let c = commands::CommandIn::from_int(m);
                self.handle_command(now, link, from, &c, host);
            }
            M::SET_MODE(m) if self.for_us(m.target_system, 0) => {
                let c = commands::CommandIn::from_set_mode(m);
                self.handle_command(now, link, from, &c, host);
            }
            // TIMESYNC request (tc1 = 0): answered with our clock in ns (MAVSDK, MAVROS).
            M::TIMESYNC(m) if m.tc1 == 0 && self.for_us(m.target_system, m.target_component) => {
                self.links[link as usize].timesync = Some((m.ts1, from));
            }
            M::SET_HOME_POSITION(m) if self.for_us(m.target_system, 0) => {
                // Legacy form of DO_SET_HOME: no ACK exists; HOME_POSITION follows on success.
                let pos = Position {
                    lat_e7: m.latitude,
                    lon_e7: m.longitude,
                    alt_msl_m: m.altitude as f32 / 1000.0,
                };
                let valid = (-900_000_000..=900_000_000).contains(&pos.lat_e7)
                    && (-1_800_000_000..=1_800_000_000).contains(&pos.lon_e7);
                // HOME_POSITION follows on every link once the snapshot shows the new home.
                if valid && host.command(now, VehicleCommand::SetHome(Some(pos))).is_ok() {
                    self.telemetry_stale = true;
                }
            }
            M::REQUEST_DATA_STREAM(m) if self.for_us(m.target_system, m.target_component) => {
                let rate = m.req_message_rate;
                self.links[link as usize].schedule.set_group_rate(
                    now,
                    m.req_stream_id,
                    rate,
                    m.start_stop != 0,
                );
            }
            M::RC_CHANNELS_OVERRIDE(m) if self.for_us(m.target_system, m.target_component) => {
                host.handle_rc_override(now, &commands::rc_from_override(m));
            }
            M::MANUAL_CONTROL(m) if self.for_us(m.target, 0) => {
                let o = commands::rc_from_manual(m, host.params());
                host.handle_rc_override(now, &o);
            }
            #[cfg(feature = "ftp")]
            M::FILE_TRANSFER_PROTOCOL(m) if self.for_us(m.target_system, m.target_component) => {
                self.ftp.handle(now, link, from, m, host.params());
            }
            #[cfg(not(feature = "logs"))]
            M::LOG_REQUEST_LIST(m) if self.for_us(m.target_system, m.target_component) => {
                self.links[link as usize].queue.push(Reply::NoLogs);
            }
            #[cfg(feature = "logs")]
            M::LOG_REQUEST_LIST(m) if self.for_us(m.target_system, m.target_component) => {
                if !host.armed() {
                    self.logs.handle_list(link, m, host.storage().logs());
                }
            }
            #[cfg(feature = "logs")]
            M::LOG_REQUEST_DATA(m) if self.for_us(m.target_system, m.target_component) => {
                if !host.armed() {
                    self.logs.handle_data(link, m, host.storage().logs());
                }
            }
            #[cfg(feature = "logs")]
            M::LOG_ERASE(m) if self.for_us(m.target_system, m.target_component) => {
                if !host.armed() {
                    self.logs.handle_erase(host.storage().logs());
                }
            }
            #[cfg(feature = "logs")]
            M::LOG_REQUEST_END(m) if self.for_us(m.target_system, m.target_component) => {
                self.logs.handle_end();
            }
            M::SETUP_SIGNING(m) if self.for_us(m.target_system, m.target_component) => {
                self.handle_setup_signing(now, m, host);
            }
            _ => self.handle_mission_message(now, link, from, msg, host),
        }
    }

    /// SETUP_SIGNING that passed the signing checks: refused while armed (ArduPilot), else
    /// stored and in force at once. No ACK exists; a STATUSTEXT says what happened.
    #[inline(never)]
    fn handle_setup_signing<H: GcsHost>(
        &mut self,
        now: Micros,
        m: &crate::mavlink::messages::SETUP_SIGNING_DATA,
        host: &mut H,
    ) {
        use crate::mavlink::consts::severity;
        use crate::texts;
        #[cfg(not(feature = "signing"))]
        let (sev, text) = {
            let _ = (now, m, &host);
            (severity::ERROR, texts::SIGNING_UNSUPPORTED)
        };
        #[cfg(feature = "signing")]
        let (sev, text) = if host.armed() {
            (severity::WARNING, texts::SIGNING_NOT_WHILE_ARMED)
        } else {
            match self.signing.setup(now, &m.secret_key, m.initial_timestamp, host.storage()) {
                Ok(signing::SetupOutcome::Enabled) => (severity::INFO, texts::SIGNING_ON),
                Ok(signing::SetupOutcome::Disabled) => (severity::INFO, texts::SIGNING_OFF),
                Err(_) => (severity::ERROR, texts::SIGNING_NOT_SAVED),
            }
        };
        self.texts.push(sev, Text::from_flash(text));
    }

    /// Moves the signing timestamp on, saves it when due, and reports rejected frames (at
    /// most once per [`REJECT_REPORT_INTERVAL_US`]).
    #[cfg(feature = "signing")]
    fn update_signing<H: GcsHost>(&mut self, now: Micros, host: &mut H) {
        if !self.signing.enabled() {
            return;
        }
        let unix = (self.unix_boot_us != 0).then(|| self.unix_boot_us.saturating_add(now.0));
        self.signing.advance(now, unix);
        if self.signing.save_due() {
            let _ = self.signing.save_timestamp(host.storage());
        }
        let stats = self.signing.stats();
        let rejected = stats.rejected();
        let quiet = self.report_at.is_some_and(|t| now.0 < t.0 + REJECT_REPORT_INTERVAL_US);
        if rejected > self.reported_rejects && !quiet {
            let text = signing_text::Rejected { count: rejected - self.reported_rejects, stats };
            self.texts.push(crate::mavlink::consts::severity::WARNING, Text::display(&text));
            self.reported_rejects = rejected;
            self.report_at = Some(now);
        }
    }

    /// True if a message addressed to (`system`, `component`) is for us (0 = broadcast).
    fn for_us(&self, system: u8, component: u8) -> bool {
        (system == 0 || system == self.system_id) && (component == 0 || component == COMPONENT_ID)
    }

    /// Re-reads SYSID_THISMAV and SYSID_MYGCS (at start and after a PARAM_SET of either).
    fn refresh_system_id(&mut self, params: &Params) {
        (self.system_id, self.my_gcs) = system_ids(params, self.sysid_param, self.mygcs_param);
    }

    /// Once per core update: drains vehicle texts and reached items, runs the mission
    /// re-request/timeout timer and refreshes the telemetry snapshot when a stream falls due.
    #[inline(never)] // its own frame in profiles and stack reports (firmware/profile.py)
    pub fn update<H: GcsHost>(&mut self, now: Micros, host: &mut H) {
        let snapshot = self.snapshot_due(now);
        self.update_with(now, host, snapshot);
    }

    /// [`update`](Self::update) with [`snapshot_due`](Self::snapshot_due)'s answer at `now`
    /// already known (the board's loop asks it first; on the AVR it costs about 1000 cycles).
    pub fn update_with<H: GcsHost>(&mut self, now: Micros, host: &mut H, snapshot: bool) {
        self.now = self.now.max(now);
        #[cfg(feature = "signing")]
        self.update_signing(now, host);
        #[cfg(feature = "logs")]
        self.logs.update();
        // Bounded: a handful per update is all a queue of texts can hold.
        for _ in 0..8 {
            match host.poll_text() {
                Some((sev, t)) => self.texts.push(sev, Text::from_flash(t)),
                None => break,
            }
        }
        for _ in 0..4 {
            match host.poll_mission_reached() {
                Some(seq) => self.broadcast(Reply::MissionItemReached { seq }),
                None => break,
            }
        }
        #[cfg(feature = "accel_cal6")]
        if let Some(pos) = host.poll_accelcal() {
            self.broadcast(Reply::AccelcalPos { pos });
        }
        if let Some((link, reply)) = self.transfer.update(now) {
            // A timeout is a MISSION_ACK OPERATION_CANCELLED: no extra text (its bytes would
            // sit in the AVR's SRAM).
            if let Some(l) = self.links.get_mut(link as usize) {
                l.queue.push(reply);
            }
        }
        // Refreshed when a stream falls due, not on every update while streams wait for a
        // slow line (the board's UART): the snapshot costs about 8000 cycles on the AVR.
        if snapshot {
            let home = self.telemetry.home;
            self.telemetry_at = now;
            host.telemetry(now, &mut self.telemetry);
            self.telemetry.load_permille = self.load_permille;
            self.telemetry.error_counts = self.error_counts;
            self.telemetry.servo_pwm_us = self.output_pulses_us;
            self.telemetry.unix_boot_us = self.unix_boot_us;
            self.telemetry_stale = false;
            // A new or moved home goes out at once on every link, as on ArduPilot (arming,
            // DO_SET_HOME, SET_HOME_POSITION), not only with the 0.2 Hz stream.
            if self.telemetry.home.is_some() && self.telemetry.home != home {
                self.broadcast(Reply::Stream(streams::Stream::HomePosition));
            }
        }
    }

    /// Whether [`update`](Self::update) at `now` takes a telemetry snapshot (a stream fell due
    /// since the last one, or a command changed the vehicle): the board's loop holds the
    /// update until the snapshot fits before its next fast step. Until then the streams that
    /// fell due wait too, as they are taken at the last update's time.
    pub fn snapshot_due(&self, now: Micros) -> bool {
        let since = self.telemetry_at;
        self.telemetry_stale || self.links.iter().any(|l| l.schedule.fell_due(since, now))
    }

    /// The next instant at which [`update`](Self::update) or a poll has work (a stream or
    /// parameter due, or a mission re-request). Output already due is due immediately.
    pub fn poll_at(&self) -> Option<Micros> {
        if self.output_waiting() {
            return Some(self.now);
        }
        self.update_at()
    }

    /// The next instant at which [`update`](Self::update) has work: a stream or parameter
    /// falling due (so that the telemetry is fresh when it goes out), or a mission
    /// re-request. Output already due (queued replies, a due stream or parameter) needs no
    /// update, only [`poll_link_bytes`](Self::poll_link_bytes): a shell whose line is slower
    /// than the output (a 57600 baud UART) sends as the line frees and sleeps until this.
    pub fn update_at(&self) -> Option<Micros> {
        let mut next = self.transfer.poll_at();
        let mut at = |t: Micros| next = Some(next.map_or(t, |n: Micros| n.min(t)));
        for l in &self.links {
            if l.param_cursor.is_some() && l.param_next > self.now {
                at(l.param_next);
            }
            if let Some(us) = l.schedule.us_until_next_due(self.now) {
                at(self.now.plus_us(u64::from(us)));
            }
        }
        #[cfg(feature = "ftp")]
        if let Some(t) = self.ftp.next_burst_at().filter(|&t| t > self.now) {
            at(t);
        }
        next
    }

    /// Some link has output due: a reply, a time-sync answer, a parameter of a list or a
    /// stream.
    fn output_waiting(&self) -> bool {
        #[cfg(feature = "ftp")]
        if self.ftp.has_output(self.now) {
            return true;
        }
        #[cfg(feature = "logs")]
        if self.logs.has_output() {
            return true;
        }
        self.links.iter().any(|l| {
            !l.queue.is_empty()
                || l.timesync.is_some()
                || (l.param_cursor.is_some() && l.param_next <= self.now)
                || l.schedule.any_due(self.now)
        })
    }

    /// Writes the next frame for `link` into `out` and returns its length, or `None` when
    /// nothing is due on that link (or `out` is shorter than [`MIN_SERIALIZE_BUF`], or the
    /// link number is >= [`MAX_LINKS`]). Order: replies, texts, parameter list, streams.
    pub fn poll_link_bytes<H: GcsHost>(
        &mut self,
        link: LinkId,
        out: &mut [u8],
        host: &mut H,
    ) -> Option<usize> {
        if out.len() < MIN_SERIALIZE_BUF || link as usize >= MAX_LINKS {
            return None;
        }
        let msg = self.next_message(link, host)?;
        let sysid = self.system_id;
        let l = &mut self.links[link as usize];
        #[allow(unused_mut)] // signed in place with the `signing` feature
        let mut n = serialize(Version::V2, l.tx_seq, sysid, COMPONENT_ID, &msg, out)?;
        #[cfg(feature = "signing")]
        if let Some((key, ts)) = self.signing.tx_timestamp(self.now, link) {
            n = sign(out, n, key, link, ts)?;
        }
        l.tx_seq = l.tx_seq.wrapping_add(1);
        l.tx_frames = l.tx_frames.saturating_add(1);
        Some(n)
    }

    /// The next message for `link`, as a value (for tests and shells with their own framing).
    pub fn poll_message<H: GcsHost>(&mut self, link: LinkId, host: &mut H) -> Option<MavMessage> {
        if link as usize >= MAX_LINKS {
            return None;
        }
        self.next_message(link, host)
    }

    fn next_message<H: GcsHost>(&mut self, link: LinkId, host: &mut H) -> Option<MavMessage> {
        let now = self.now;
        let i = link as usize;
        // Replies first: a reply that cannot be rendered (e.g. an item gone after a clear) is
        // skipped, never retried forever.
        while let Some(r) = self.links[i].queue.pop() {
            if let Some(m) = self.render_reply(&r, host) {
                return Some(m);
            }
        }
        if let Some((ts1, to)) = self.links[i].timesync.take() {
            return Some(render::timesync(now, ts1, to));
        }
        let mut cursor = self.links[i].text_cursor;
        let text = self.texts.read(&mut cursor);
        self.links[i].text_cursor = cursor;
        if let Some((sev, t)) = text {
            return Some(render::statustext(sev, &t));
        }
        #[cfg(feature = "ftp")]
        if let Some(m) = self.ftp.poll(now, link, host.params()) {
            return Some(MavMessage::FILE_TRANSFER_PROTOCOL(m));
        }
        #[cfg(feature = "logs")]
        if let Some(m) = self.logs.poll(link, host.storage().logs()) {
            return Some(m);
        }
        let count = crate::params::COUNT;
        if let Some(index) = self.links[i].take_param(now, count) {
            return Some(render::param_value(host.params(), index));
        }
        while let Some(s) = self.links[i].schedule.take_due(now) {
            if let Some(m) = self.render_stream(s, host) {
                return Some(m);
            }
        }
        None
    }

    /// Queues `r` on every link.
    fn broadcast(&mut self, r: Reply) {
        for l in &mut self.links {
            l.queue.push(r);
        }
    }

    fn render_stream<H: GcsHost>(&self, s: streams::Stream, host: &mut H) -> Option<MavMessage> {
        let errors: u32 = self.links.iter().map(|l| l.stats().rx_errors).sum();
        // MISSION_CURRENT.total excludes a home stored as item 0 (MAVLink spec: on the last
        // item, seq == total).
        let total = mission_transfer::reported_count(host.mission().store) - 1;
        render::stream(s, &self.telemetry, self.now, errors, total)
    }

    fn render_reply<H: GcsHost>(&self, r: &Reply, host: &mut H) -> Option<MavMessage> {
        match *r {
            Reply::ParamValue { index } => Some(render::param_value(host.params(), index)),
            Reply::MissionItem { to, seq, int, mission_type } => {
                let kind = ListKind::from_mission_type(mission_type)?;
                let m = host.list(kind);
                let item = if seq == 0 && kind == ListKind::Mission {
                    render::home_item(self.telemetry.home, m.store, m.storage)
                } else {
                    m.store.read(m.storage, seq).ok()?
                };
                Some(render::mission_item(&item, to, int, mission_type))
            }
            Reply::Stream(s) => self.render_stream(s, host),
            Reply::MissionCurrent => self.render_stream(streams::Stream::MissionCurrent, host),
            _ => render::reply(r, self.uid),
        }
    }
}

/// The STATUSTEXT about rejected frames, from flash pieces (no `core::fmt` tables in SRAM).
#[cfg(feature = "signing")]
mod signing_text {
    use super::signing::SigningStats;
    use crate::flash::Decimal;
    use crate::texts;

    pub struct Rejected {
        pub count: u32,
        pub stats: SigningStats,
    }

    impl core::fmt::Display for Rejected {
        fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            let s = &self.stats;
            texts::SIGNING_REJECTED.fmt(f)?;
            Decimal(self.count).fmt(f)?;
            // Totals by reason: unsigned, bad signature, replayed or stale, table full.
            for (label, n) in [
                (texts::SIGNING_UNSIGNED, s.unsigned),
                (texts::SIGNING_BAD, s.bad_signature),
                (texts::SIGNING_REPLAY, s.replay.saturating_add(s.stale)),
                (texts::SIGNING_FULL, s.streams_full),
            ] {
                if n > 0 {
                    label.fmt(f)?;
                    Decimal(n).fmt(f)?;
                }
            }
            Ok(())
        }
    }
}
