//! The plant's side of the actuator link: `decode_datagram` (`plant/src/server/link.rs`: the
//! frames of one UDP datagram, checksummed by the plant itself) and `sanitize`
//! (`plant/src/server/controls.rs`: the actuator vector made safe for the simulation).
//!
//! Invariants: every message decoded encodes (`append_frame`) and decodes again to the same
//! bytes; a valid HIL_ACTUATOR_CONTROLS after the datagram's bytes and a gap longer than any
//! frame is always found; every sanitized channel is finite and within its wire range,
//! equal to the value sent when that was in range, and counted when it was not.

use mavlink::dialects::common::{MavMessage, MavModeFlag, HIL_ACTUATOR_CONTROLS_DATA};
use mavlink::MavHeader;
use pacflyer_plant::server::controls::{range, sanitize, CHANNELS};
use pacflyer_plant::server::link::{append_frame, decode_datagram};

fn encoded(h: MavHeader, m: &MavMessage) -> Vec<u8> {
    let mut b = Vec::new();
    append_frame(&mut b, h, m);
    b
}

pub fn run(data: &[u8]) {
    let d = decode_datagram(data);
    for (h, m) in &d.messages {
        let e = encoded(*h, m);
        let again = decode_datagram(&e);
        assert_eq!(again.messages.len(), 1, "{m:?} does not decode after encoding");
        assert_eq!(encoded(again.messages[0].0, &again.messages[0].1), e, "not stable: {m:?}");
        if let MavMessage::HIL_ACTUATOR_CONTROLS(c) = m {
            check_controls(&c.controls);
        }
    }

    // The same bytes, a gap of zeros longer than any frame, then a real command.
    let mut controls = [0.0f32; 16];
    for (i, c) in controls.iter_mut().enumerate().take(CHANNELS) {
        *c = range(i).1 * 0.25;
    }
    let cmd = HIL_ACTUATOR_CONTROLS_DATA {
        time_usec: 77,
        controls,
        mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
        ..HIL_ACTUATOR_CONTROLS_DATA::default()
    };
    let h = MavHeader { system_id: 1, component_id: 1, sequence: 9 };
    let mut bytes = data.to_vec();
    bytes.extend([0u8; 300]);
    append_frame(&mut bytes, h, &MavMessage::HIL_ACTUATOR_CONTROLS(cmd.clone()));
    // (The datagram's own frames may differ: a frame cut off at its end can be completed by
    // the zeros.)
    match decode_datagram(&bytes).messages.last() {
        Some((_, MavMessage::HIL_ACTUATOR_CONTROLS(c))) => assert_eq!(c, &cmd),
        other => panic!("the command after the bytes was lost: {other:?}"),
    }
}

fn check_controls(raw: &[f32; 16]) {
    let (out, check) = sanitize(raw);
    let mut bad = 0;
    for (i, (&o, &r)) in out.iter().zip(raw.iter()).enumerate() {
        let (lo, hi) = range(i);
        assert!(o.is_finite() && (lo..=hi).contains(&o), "channel {i}: {r} -> {o}");
        if (lo..=hi).contains(&r) {
            assert_eq!(o.to_bits(), r.to_bits(), "channel {i} changed in range");
        } else {
            bad += 1;
        }
    }
    assert_eq!(check.nan + check.clamped, bad, "counted {check:?}, {bad} bad");
    assert_eq!(check.is_clean(), bad == 0);
}
