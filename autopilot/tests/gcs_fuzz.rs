//! The no-panic contract of the ground side, held by proptest: random bytes, truncated frames,
//! bad CRCs, and (the interesting part) well-framed messages with arbitrary payloads, which get
//! past the parser into every handler, interleaved with updates and polls on several links.
//! Afterwards the link must still answer valid traffic.

use mavlink_core::Message;
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::mavlink::frame::{crc_frame, serialize, FrameParser, Version};
use pacflyer_autopilot::mavlink::messages::*;
use pacflyer_autopilot::storage::RamStorage;
use pacflyer_autopilot::time::Micros;
use proptest::prelude::*;

/// Every message id of the PacFlyer set.
const IDS: [u32; 47] = [
    0, 1, 2, 11, 20, 21, 22, 23, 24, 30, 32, 33, 36, 39, 40, 41, 42, 43, 44, 45, 46, 47, 51, 62,
    65, 66, 69, 70, 73, 74, 75, 76, 77, 92, 93, 107, 110, 111, 113, 115, 147, 148, 242, 243, 244,
    245, 253,
];

/// A v2 frame of message `id` with `payload`, correct CRC, from system 255.
fn frame(id: u32, payload: &[u8], seq: u8) -> Vec<u8> {
    let payload = &payload[..payload.len().min(255)];
    let id_b = id.to_le_bytes();
    let mut f = vec![0xFD, payload.len() as u8, 0, 0, seq, 255, 190, id_b[0], id_b[1], id_b[2]];
    f.extend_from_slice(payload);
    let crc = crc_frame(&f[1..], MavMessage::extra_crc(id));
    f.extend(crc.to_le_bytes());
    f
}

#[derive(Debug, Clone)]
enum Input {
    Garbage(Vec<u8>),
    /// A valid frame with arbitrary payload (target bytes forced to us half the time).
    Message {
        id_index: usize,
        payload: Vec<u8>,
        to_us: bool,
    },
    /// A valid frame cut short, or with a flipped byte.
    Broken {
        id_index: usize,
        payload: Vec<u8>,
        cut: usize,
        flip: Option<usize>,
    },
    Tick(u16),
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..64).prop_map(Input::Garbage),
        (0..IDS.len(), proptest::collection::vec(any::<u8>(), 0..80), any::<bool>())
            .prop_map(|(id_index, payload, to_us)| Input::Message { id_index, payload, to_us }),
        (
            0..IDS.len(),
            proptest::collection::vec(any::<u8>(), 0..80),
            0usize..100,
            proptest::option::of(0usize..100)
        )
            .prop_map(|(id_index, payload, cut, flip)| Input::Broken {
                id_index,
                payload,
                cut,
                flip
            }),
        (0u16..3000).prop_map(Input::Tick),
    ]
}

/// Makes target_system/target_component (where the message has them) point at us, so the
/// payload reaches the handler instead of being ignored.
fn aim(id: u32, payload: &mut [u8]) {
    let Some(mut msg) = MavMessage::parse(mavlink_core::MavlinkVersion::V2, id, payload).ok()
    else {
        return;
    };
    if let Some(t) = msg.target_system_id_mut() {
        *t = 1;
    }
    if let Some(c) = msg.target_component_id_mut() {
        *c = 1;
    }
    let mut buf = [0u8; 300];
    let n = msg.ser(mavlink_core::MavlinkVersion::V2, &mut buf);
    let n = n.min(payload.len());
    payload[..n].copy_from_slice(&buf[..n]);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn no_input_panics_and_links_keep_working(
        inputs in proptest::collection::vec((0u8..5, input()), 1..60)
    ) {
        let mut ap = Autopilot::new(RamStorage::<4096>::new(), Micros(0));
        let mut now = Micros(0);
        let mut seq = 0u8;
        let mut out = [0u8; 300];
        for (link, inp) in inputs {
            let bytes = match inp {
                Input::Garbage(b) => b,
                Input::Message { id_index, mut payload, to_us } => {
                    let id = IDS[id_index];
                    if to_us {
                        aim(id, &mut payload);
                    }
                    frame(id, &payload, seq)
                }
                Input::Broken { id_index, payload, cut, flip } => {
                    let mut f = frame(IDS[id_index], &payload, seq);
                    if let Some(i) = flip {
                        let i = i % f.len();
                        f[i] ^= 0x5A;
                    }
                    f.truncate(cut.min(f.len()));
                    f
                }
                Input::Tick(ms) => {
                    now = now.plus_us(ms as u64 * 1000);
                    Vec::new()
                }
            };
            seq = seq.wrapping_add(1);
            // Link 4 is out of range on purpose: ignored, not a panic.
            ap.handle_link_bytes(now, link, &bytes);
            ap.update(now);
            for l in 0..5u8 {
                let mut n = 0;
                while ap.poll_link_bytes(l, &mut out).is_some() {
                    n += 1;
                    prop_assert!(n < 10_000, "poll never ends");
                }
            }
        }
        // After all that, a clean request on each link is still answered.
        let probe = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: 0,
            target_system: 1,
            target_component: 1,
            param_id: mavlink_core::types::CharArray::new([0; 16]),
        });
        let sysid = ap.gcs().system_id();
        prop_assert_eq!(sysid, 1);
        for l in 0..4u8 {
            let mut buf = [0u8; 300];
            // A zero run first flushes whatever partial frame the link holds.
            ap.handle_link_bytes(now, l, &[0u8; 300]);
            let n = serialize(Version::V2, 1, 255, 190, &probe, &mut buf).unwrap();
            ap.handle_link_bytes(now, l, &buf[..n]);
            now = now.plus_us(1000);
            ap.update(now);
            let mut rx = FrameParser::new();
            let mut answered = false;
            while let Some(n) = ap.poll_link_bytes(l, &mut out) {
                let mut bytes = &out[..n];
                while let Some((_, m)) = rx.parse(&mut bytes) {
                    answered |= matches!(m, MavMessage::PARAM_VALUE(p) if p.param_index == 0);
                }
            }
            prop_assert!(answered, "link {} no longer answers", l);
        }
    }
}

/// A flood of requests: bounded queues, no growth, every link still alive.
#[test]
fn request_flood_is_bounded() {
    let mut ap = Autopilot::new(RamStorage::<4096>::new(), Micros(0));
    let req = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: 512, // REQUEST_MESSAGE
        param1: 148.0,
        target_system: 1,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    });
    let mut buf = [0u8; 300];
    let n = serialize(Version::V2, 0, 255, 190, &req, &mut buf).unwrap();
    let mut many = Vec::new();
    for _ in 0..10_000 {
        many.extend_from_slice(&buf[..n]);
    }
    ap.handle_link_bytes(Micros(1000), 0, &many);
    ap.update(Micros(2000));
    let mut out = [0u8; 300];
    let mut sent = 0;
    while ap.poll_link_bytes(0, &mut out).is_some() {
        sent += 1;
    }
    let stats = ap.gcs().link_stats(0).unwrap();
    assert_eq!(stats.rx_frames, 10_000);
    assert!(stats.replies_dropped > 9_000, "{stats:?}");
    assert!(sent < 200, "{sent}");
}

/// The fuzz inputs really reach the handlers: aimed random payloads of every message are
/// parsed (none lost) and commands among them are all acknowledged.
#[test]
fn random_payloads_reach_the_handlers() {
    let mut ap = Autopilot::new(RamStorage::<4096>::new(), Micros(0));
    let mut x: u32 = 0x1234_5678;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        x
    };
    let (mut sent, mut commands, mut acks) = (0u32, 0u32, 0u32);
    let mut out = [0u8; 300];
    let mut rx = FrameParser::new();
    for i in 0..2000u32 {
        let id = IDS[rnd() as usize % IDS.len()];
        let mut payload: Vec<u8> = (0..(rnd() % 80)).map(|_| rnd() as u8).collect();
        aim(id, &mut payload);
        if payload.is_empty() {
            payload.push(0);
        }
        ap.handle_link_bytes(Micros(i as u64 * 10_000), 0, &frame(id, &payload, i as u8));
        sent += 1;
        commands += (id == 76 || id == 75 || id == 11) as u32;
        ap.update(Micros(i as u64 * 10_000 + 5000));
        while let Some(n) = ap.poll_link_bytes(0, &mut out) {
            let mut bytes = &out[..n];
            while let Some((_, m)) = rx.parse(&mut bytes) {
                acks += matches!(m, MavMessage::COMMAND_ACK(_)) as u32;
            }
        }
    }
    assert_eq!(ap.gcs().link_stats(0).unwrap().rx_frames, sent);
    assert!(commands > 50);
    assert_eq!(acks, commands, "every COMMAND_LONG/INT/SET_MODE aimed at us is acknowledged");
}
