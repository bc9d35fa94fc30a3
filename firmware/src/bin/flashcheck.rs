//! Self-test of the core's `flash::Flash` on the chip, for simavr: a table in `.progmem.data`
//! must read back exactly through `lpm`, and must not occupy SRAM (`.data`). Prints the rows'
//! checksum against the one computed from the same values as immediates, and `PASS`/`FAIL`.
//! Then the core's texts in flash (`flash::FlashStr`): a text copied out, one composed by its
//! `Display`, and a table's, each against the same words as an ordinary string in SRAM.
//! Last, the core's table-driven MAVLink codec on this chip's memory layout against the
//! generated decoders and serializers (`codec_check`).
//! tests/test_firmware_simavr.py runs it and checks the ELF's sections.
#![no_std]
#![no_main]

use core::hint::black_box;
use pacflyer_autopilot::flash::{FlashTable, Name16};
use pacflyer_autopilot::flight::{ArmError, PreArmFailures};
use pacflyer_autopilot::gcs::Text;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::texts;
use pacflyer_firmware::{halt, text, usart0};

#[derive(Clone, Copy)]
struct Row {
    name: Name16,
    min: f32,
    max: f32,
    id: u16,
}

const fn row(i: u16) -> Row {
    Row { name: Name16::new("FLASH_ROW_NAME_X"), min: -(i as f32), max: i as f32 * 2.5, id: i * 7 }
}

/// 64 rows x 26 B = 1664 B: large enough to see in `.data` if it landed there.
#[link_section = ".progmem.data"]
static ROWS: FlashTable<Row, 64> = FlashTable::new({
    let mut t = [row(0); 64];
    let mut i = 0;
    while i < 64 {
        t[i] = row(i as u16);
        i += 1;
    }
    t
});

#[avr_device::entry]
fn main() -> ! {
    let Some(dp) = avr_device::atmega2560::Peripherals::take() else { halt() };
    usart0::init(&dp.USART0);
    // SAFETY: the UART driver is initialised.
    unsafe { avr_device::interrupt::enable() };
    let mut ok = true;
    let mut sum: u32 = 0;
    for i in 0..64u16 {
        let Some(r) = ROWS.get(black_box(i) as usize) else { halt() };
        ok &= r.name.as_str() == "FLASH_ROW_NAME_X";
        ok &= r.id == i * 7 && r.min == -(i as f32) && r.max == i as f32 * 2.5;
        sum = sum.wrapping_mul(31).wrapping_add(u32::from(r.id)).wrapping_add(r.max as u32);
    }
    text::put_u32("rows=64 checksum=", sum);
    let fails = PreArmFailures(PreArmFailures::GYRO | PreArmFailures::THROTTLE);
    let texts: [(Text, &str); 4] = [
        (
            Text::from_flash(black_box(texts::DISARM_REFUSED_FLYING)),
            "Disarm refused: flying (force to override)",
        ),
        (
            Text::display(black_box(&ArmError::PreArm(fails))),
            "PreArm: Gyros not healthy, Throttle not low",
        ),
        (Text::from_flash(black_box(FlightMode::QLoiter).change_text()), "Mode QLOITER"),
        (Text::display(&black_box(FlightMode::QStabilize).name()), "QSTABILIZE"),
    ];
    let mut same = 0;
    for (got, want) in &texts {
        same += u32::from(got.as_str() == *want);
    }
    ok &= same == texts.len() as u32;
    text::put_u32("\ntexts=", same);
    let (checked, same) = codec_check();
    ok &= checked > 0 && same == checked;
    text::put_u32("\ncodec_checked=", checked);
    text::put_u32("\ncodec_same=", same);
    text::put("\n");
    text::verdict(ok, "flash reads differ from the immediates")
}

/// For every message id of the set (0-511): a MAVLink 2 frame of a pseudo-random payload,
/// full and cut short, parses to the message the generated `MavMessage::parse` decodes, which
/// serializes as MAVLink 2 and 1 to the payload the generated `ser` writes. The payload bytes
/// stay below 0x7F, so that no float is NaN and `==` compares every field. Returns (cases
/// checked, cases that agreed).
#[inline(never)]
fn codec_check() -> (u32, u32) {
    use mavlink_core::{MavlinkVersion, Message};
    use pacflyer_autopilot::mavlink::frame::{self, FrameParser, Version};
    use pacflyer_autopilot::mavlink::MavMessage;
    let (mut checked, mut same) = (0u32, 0u32);
    let mut seed = 0x2545_f491u32;
    let mut wire = [0u8; frame::MAX_FRAME_LEN];
    let mut out = [0u8; frame::MAX_FRAME_LEN];
    let mut theirs_out = [0u8; 255];
    let mut parser = FrameParser::new();
    for id in 0..512u32 {
        if MavMessage::default_message_from_id(black_box(id)).is_none() {
            continue;
        }
        for len in [255usize, 5] {
            let [id0, id1, id2, _] = id.to_le_bytes();
            wire[..10].copy_from_slice(&[frame::STX_V2, len as u8, 0, 0, 0, 1, 1, id0, id1, id2]);
            for b in &mut wire[10..10 + len] {
                seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                *b = (seed >> 16) as u8 & 0x7e;
            }
            let crc = frame::crc_frame(&wire[1..10 + len], frame::extra_crc(id));
            wire[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
            let payload = &wire[10..10 + len];
            let theirs = MavMessage::parse(MavlinkVersion::V2, id, payload).ok();
            let mut rest: &[u8] = black_box(&wire[..12 + len]);
            let ours = parser.parse(&mut rest).map(|(_, m)| m);
            checked += 1;
            let (Some(ours), Some(theirs)) = (ours, theirs) else { continue };
            let mut agree = ours == theirs;
            for (v, mv, header) in
                [(Version::V2, MavlinkVersion::V2, 10), (Version::V1, MavlinkVersion::V1, 6)]
            {
                if v == Version::V1 && id > 255 {
                    continue;
                }
                let n = frame::serialize(v, 0, 1, 1, &ours, &mut out).unwrap_or(0);
                let m = theirs.ser(mv, &mut theirs_out);
                agree &= n == header + m + 2 && out[header..header + m] == theirs_out[..m];
            }
            same += u32::from(agree);
        }
    }
    (checked, same)
}
