//! A scripted ground station that speaks MAVLink bytes to one link of a [`LinkTarget`] (the
//! whole `Autopilot`, or the ground side alone behind a fake host).
//!
//! - [`GroundStation`]: the link end: frames what it sends (system 255, component 190, as
//!   MAVProxy), and decodes every frame it receives twice: with the core's own parser (the
//!   typed [`MavMessage`] tests match on) and with the independent `mavlink` crate (common
//!   dialect from the official XML). A frame the independent decoder rejects, or reads as
//!   another message or from another sender, fails the test at once: the core's serializer
//!   and its subset XML are checked on every reply, not only where a test looks.
//! - [`Station`]: a ground station plus its target on a virtual clock. `run` does not step a
//!   fixed period: it calls `update`, drains the link, then jumps to the target's next
//!   deadline ([`LinkTarget::poll_at`]), so a test sees exactly the updates the target asked
//!   for, and an idle second costs one call.
//!
//! Flights on the plant drive the clock themselves (the plant's time): they use a
//! [`GroundStation`] directly, `send` and `drain` at each step.

/// The independent decoder's message set: the `mavlink` crate's ardupilotmega dialect (common
/// and ArduPilot's own, WIND among them), as ArduPilot's ground stations decode.
pub use mavlink::dialects::ardupilotmega as independent;
use mavlink::Message as _;
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::gcs::LinkId;
use pacflyer_autopilot::mavlink::consts::{cmd, frame};
use pacflyer_autopilot::mavlink::frame::{serialize, FrameParser, Header, Version};
use pacflyer_autopilot::mavlink::messages::{MavMessage, MISSION_ITEM_INT_DATA};
use pacflyer_autopilot::mavlink::MIN_SERIALIZE_BUF;
use pacflyer_autopilot::storage::Storage;
use pacflyer_autopilot::time::Micros;

/// The ground station's system id: SYSID_MYGCS's default (MAVProxy, QGroundControl).
pub const GCS_SYSTEM_ID: u8 = 255;
/// MAV_COMP_ID_MISSIONPLANNER, as MAVProxy sends.
pub const GCS_COMPONENT_ID: u8 = 190;

/// Updates at one instant before [`Station::run`] calls the target stuck: its deadline stays
/// at or before `now` although every update ran and every frame was read.
const MAX_UPDATES_AT_ONE_INSTANT: u32 = 64;

/// What the ground station talks to: a byte link, an update, and the next deadline.
pub trait LinkTarget {
    fn handle_link_bytes(&mut self, now: Micros, link: LinkId, bytes: &[u8]);
    /// One frame for `link` into `out`, or `None` when nothing is due.
    fn poll_link_bytes(&mut self, link: LinkId, out: &mut [u8]) -> Option<usize>;
    fn update(&mut self, now: Micros);
    /// The next time `update` has something to do (`None`: nothing scheduled).
    fn poll_at(&self, now: Micros) -> Option<Micros>;
    /// Ground links 0..n.
    fn link_count(&self) -> usize;
}

impl<S: Storage> LinkTarget for Autopilot<S> {
    fn handle_link_bytes(&mut self, now: Micros, link: LinkId, bytes: &[u8]) {
        Autopilot::handle_link_bytes(self, now, link, bytes);
    }
    fn poll_link_bytes(&mut self, link: LinkId, out: &mut [u8]) -> Option<usize> {
        Autopilot::poll_link_bytes(self, link, out)
    }
    fn update(&mut self, now: Micros) {
        Autopilot::update(self, now);
    }
    fn poll_at(&self, now: Micros) -> Option<Micros> {
        Autopilot::poll_at(self, now)
    }
    fn link_count(&self) -> usize {
        pacflyer_autopilot::gcs::MAX_LINKS
    }
}

/// One frame the target sent, decoded by both decoders.
#[derive(Clone, Debug)]
pub struct Frame {
    pub header: Header,
    /// The core's own decode.
    pub msg: MavMessage,
    /// The `mavlink` crate's decode of the same bytes (`None`: a field holds a value its
    /// enum in the common dialect does not name; framing and CRC were still checked).
    pub independent: Option<independent::MavMessage>,
}

/// The ground end of one link.
pub struct GroundStation {
    pub link: LinkId,
    pub system_id: u8,
    pub component_id: u8,
    seq: u8,
    parser: FrameParser,
}

impl Default for GroundStation {
    fn default() -> Self {
        Self::new(0)
    }
}

impl GroundStation {
    /// A ground station on `link`, as system 255 component 190.
    pub fn new(link: LinkId) -> Self {
        GroundStation {
            link,
            system_id: GCS_SYSTEM_ID,
            component_id: GCS_COMPONENT_ID,
            seq: 0,
            parser: FrameParser::new(),
        }
    }

    /// `msg` as a v2 frame from this station.
    pub fn frame(&mut self, msg: &MavMessage) -> Vec<u8> {
        self.frame_as(Version::V2, msg)
    }

    /// `msg` as a v1 frame from this station.
    pub fn frame_v1(&mut self, msg: &MavMessage) -> Vec<u8> {
        self.frame_as(Version::V1, msg)
    }

    fn frame_as(&mut self, version: Version, msg: &MavMessage) -> Vec<u8> {
        let mut buf = [0u8; MIN_SERIALIZE_BUF];
        let n = serialize(version, self.seq, self.system_id, self.component_id, msg, &mut buf)
            .expect("a buffer of MIN_SERIALIZE_BUF and, for v1, a v1 message id");
        self.seq = self.seq.wrapping_add(1);
        buf[..n].to_vec()
    }

    pub fn send<T: LinkTarget + ?Sized>(&mut self, target: &mut T, now: Micros, msg: &MavMessage) {
        let bytes = self.frame(msg);
        target.handle_link_bytes(now, self.link, &bytes);
    }

    /// Every frame due on this station's link now, decoded (see the module docs for the
    /// checks).
    pub fn drain<T: LinkTarget + ?Sized>(&mut self, target: &mut T) -> Vec<Frame> {
        self.drain_link(target, self.link)
    }

    /// The same for another link of the target.
    pub fn drain_link<T: LinkTarget + ?Sized>(
        &mut self,
        target: &mut T,
        link: LinkId,
    ) -> Vec<Frame> {
        let mut out = Vec::new();
        let mut buf = [0u8; MIN_SERIALIZE_BUF];
        while let Some(n) = target.poll_link_bytes(link, &mut buf) {
            out.push(self.decode(&buf[..n]));
        }
        out
    }

    /// Decode one frame as the core wrote it (one `poll_link_bytes` call is one frame).
    pub fn decode(&mut self, bytes: &[u8]) -> Frame {
        let mut rest = bytes;
        let (header, msg) = self
            .parser
            .parse(&mut rest)
            .unwrap_or_else(|| panic!("the core's parser rejects its own frame {bytes:02x?}"));
        assert!(rest.is_empty(), "one poll wrote more than one frame: {bytes:02x?}");
        use mavlink::error::{MessageReadError, ParserError};
        let decoded =
            mavlink::MavlinkReader::new(bytes).read_any_message::<independent::MavMessage>();
        let (ih, independent) = match decoded {
            Ok((ih, m)) => (ih, Some(m)),
            // A field value outside the dialect's enum (COMMAND_ACK of a command the dialect
            // does not name): well framed and CRC-valid, but not a typed message there.
            Err(MessageReadError::Parse(ParserError::InvalidEnum { .. })) => {
                let raw = mavlink::MavlinkReader::new(bytes)
                    .read_any_raw_message::<independent::MavMessage>()
                    .unwrap_or_else(|e| panic!("the mavlink crate rejects {bytes:02x?}: {e:?}"));
                let h = mavlink::MavHeader {
                    system_id: raw.system_id(),
                    component_id: raw.component_id(),
                    sequence: raw.sequence(),
                };
                assert_eq!(raw.message_id(), header.message_id, "message id of {bytes:02x?}");
                (h, None)
            }
            Err(e) => panic!("the mavlink crate rejects {bytes:02x?}: {e:?}"),
        };
        if let Some(m) = &independent {
            assert_eq!(m.message_id(), header.message_id, "message id of {bytes:02x?}");
        }
        assert_eq!(
            (ih.system_id, ih.component_id, ih.sequence),
            (u32::from(header.system_id), header.component_id, header.sequence),
            "the two decoders disagree on the header of {bytes:02x?}"
        );
        Frame { header, msg, independent }
    }
}

/// How long [`Station::command`] waits for the answers, ms (one reply is due at once; the
/// margin catches a second one, such as a text after the ACK).
pub const COMMAND_REPLY_MS: u64 = 20;

/// A ground station and its target on a virtual clock (see the module docs). It reads every
/// link of the target after each update (a shell does; a link left unread would keep the
/// target's deadline at `now`) and keeps each link's frames until the station, switched to
/// that link, reads them.
pub struct Station<T: LinkTarget> {
    pub target: T,
    pub now: Micros,
    pub gs: GroundStation,
    inbox: Vec<Vec<Frame>>,
    /// Every frame received must come from this (system, component) as MAVLink 2 (`None`:
    /// any sender).
    pub expect_from: Option<(u8, u8)>,
    /// Calls of `update` so far (how often the clock stopped).
    pub updates: u64,
}

impl<T: LinkTarget> Station<T> {
    /// A station on link 0 with the clock at `now`, expecting the core's default ids (1, 1).
    pub fn new(target: T, now: Micros) -> Self {
        let inbox = (0..target.link_count()).map(|_| Vec::new()).collect();
        Station {
            target,
            now,
            gs: GroundStation::new(0),
            inbox,
            expect_from: Some((1, 1)),
            updates: 0,
        }
    }

    /// Switch this station to another link of the target.
    pub fn set_link(&mut self, link: LinkId) {
        self.gs.link = link;
    }

    pub fn send(&mut self, msg: MavMessage) {
        self.gs.send(&mut self.target, self.now, &msg);
    }

    /// Bytes as they are (garbage, other senders, hand-made frames).
    pub fn send_bytes(&mut self, bytes: &[u8]) {
        self.target.handle_link_bytes(self.now, self.gs.link, bytes);
    }

    pub fn send_v1(&mut self, msg: MavMessage) {
        let bytes = self.gs.frame_v1(&msg);
        self.send_bytes(&bytes);
    }

    /// Run the target for `ms` of virtual time: update at every deadline up to and including
    /// the end, reading the link after each; the clock ends at `now + ms`.
    pub fn run_frames(&mut self, ms: u64) -> Vec<Frame> {
        let end = self.now.plus_us(ms * 1000);
        let mut at_instant = 0u32;
        loop {
            self.target.update(self.now);
            self.updates += 1;
            for link in 0..self.inbox.len() {
                for f in self.gs.drain_link(&mut self.target, link as LinkId) {
                    if let Some(from) = self.expect_from {
                        let h = &f.header;
                        assert_eq!(
                            (h.system_id, h.component_id, h.version),
                            (from.0, from.1, Version::V2),
                            "sender of {:?} on link {link}",
                            f.msg
                        );
                    }
                    self.inbox[link].push(f);
                }
            }
            let next = match self.target.poll_at(self.now) {
                Some(t) if t <= end => t,
                _ => break,
            };
            if next <= self.now {
                at_instant += 1;
                assert!(
                    at_instant < MAX_UPDATES_AT_ONE_INSTANT,
                    "the target's deadline stays at {:?} (now {:?}) after update and drain",
                    next,
                    self.now
                );
            } else {
                at_instant = 0;
                self.now = next;
            }
        }
        self.now = end;
        std::mem::take(&mut self.inbox[self.gs.link as usize])
    }

    /// [`run_frames`](Self::run_frames), the core's decode only.
    pub fn run(&mut self, ms: u64) -> Vec<MavMessage> {
        self.run_frames(ms).into_iter().map(|f| f.msg).collect()
    }

    /// [`run`](Self::run) without the periodic telemetry (the streams): the answers.
    pub fn answers(&mut self, ms: u64) -> Vec<MavMessage> {
        self.run(ms).into_iter().filter(|m| !is_stream(m)).collect()
    }

    /// COMMAND_LONG to system 1 component 1, then what came back within `ms`.
    pub fn command_within(&mut self, command: u16, p: [f32; 7], ms: u64) -> Vec<MavMessage> {
        self.send(pacflyer_autopilot::mavlink::command_long((1, 1), command, &p));
        self.run(ms)
    }

    /// COMMAND_LONG to system 1 component 1, then what came back within
    /// [`COMMAND_REPLY_MS`].
    pub fn command(&mut self, command: u16, p: [f32; 7]) -> Vec<MavMessage> {
        self.command_within(command, p, COMMAND_REPLY_MS)
    }
}

/// Periodic telemetry (a message some stream sends), as opposed to an answer.
pub fn is_stream(m: &MavMessage) -> bool {
    use pacflyer_autopilot::gcs::streams::Stream;
    Stream::from_message_id(m.message_id()).is_some()
}

/// The COMMAND_ACKs among `msgs`: (command, result).
pub fn acks(msgs: &[MavMessage]) -> Vec<(u16, u8)> {
    crate::payloads!(msgs, MavMessage::COMMAND_ACK).iter().map(|a| (a.command, a.result)).collect()
}

/// A NAV_WAYPOINT mission item at (`lat_e7`, 8.5455940 deg E), `alt_m` above home, with the
/// other fields as a ground station sends them: 2 m acceptance radius, no yaw (NaN), to
/// system 1 component 1.
pub fn waypoint(seq: u16, lat_e7: i32, alt_m: f32) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        param1: 0.0,
        param2: 2.0,
        param3: 0.0,
        param4: f32::NAN,
        x: lat_e7,
        y: 85_455_940,
        z: alt_m,
        seq,
        command: cmd::NAV_WAYPOINT,
        target_system: 1,
        target_component: 1,
        frame: frame::GLOBAL_RELATIVE_ALT_INT,
        current: 0,
        autocontinue: 1,
        mission_type: 0,
    }
}
