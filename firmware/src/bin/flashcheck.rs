//! Self-test of the core's `flash::Flash` on the chip, for simavr: a table in `.progmem.data`
//! must read back exactly through `lpm`, and must not occupy SRAM (`.data`). Prints the rows'
//! checksum against the one computed from the same values as immediates, and `PASS`/`FAIL`.
//! Then the core's texts in flash (`flash::FlashStr`): a text copied out, one composed by its
//! `Display`, and a table's, each against the same words as an ordinary string in SRAM.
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
    text::put("\n");
    text::verdict(ok, "flash reads differ from the immediates")
}
