//! The release firmware ELF on the simulated board, without the plant: it boots, talks
//! MAVLink on USART0 at its own pace, and its CPU sleeps between loop steps.
//!
//! Needs the ELF (`cd firmware && cargo build --release`; `PACFLYER_FW_ELF` overrides it).
//! Without it the test fails and says how to build it: CI builds the firmware first.

use std::path::PathBuf;

use pacflyer_boardsim::board::Board;
use pacflyer_boardsim::chip::{Mcu, CYCLES_PER_US};
use pacflyer_boardsim::cli::DEFAULT_ELF;
use pacflyer_sitl::framing::{common_crc_extra, message_id, Chunk, FrameSplitter};

fn elf() -> PathBuf {
    let p = std::env::var_os("PACFLYER_FW_ELF")
        .map_or_else(|| PathBuf::from(DEFAULT_ELF), PathBuf::from);
    assert!(p.is_file(), "{} missing: cd firmware && cargo build --release", p.display());
    p
}

#[test]
fn boots_and_sends_heartbeats_on_usart0() {
    let mut mcu = Mcu::load(&elf(), Board::new()).expect("load");
    mcu.with(|b, chip| b.attach(chip));
    let seconds = 3;
    mcu.run_until(seconds * 1_000_000 * CYCLES_PER_US).expect("firmware runs");
    let bytes = mcu.with(|b, _| std::mem::take(&mut b.telemetry_out));
    let mut ids = Vec::new();
    let mut split = FrameSplitter::new(common_crc_extra);
    split.push(&bytes, &mut |c| {
        if let Chunk::Frame(f) = c {
            ids.push(message_id(f).unwrap());
        }
    });
    let heartbeats = ids.iter().filter(|&&i| i == 0).count();
    assert!((2..=4).contains(&heartbeats), "{heartbeats} HEARTBEATs in {seconds} s: {ids:?}");
    assert!(ids.contains(&1), "SYS_STATUS among {ids:?}");
    // 57600 baud is at most 5760 bytes/s; the firmware's streams use part of it.
    assert!(bytes.len() < 5760 * seconds as usize, "{} bytes", bytes.len());
    let a = mcu.take_awake();
    // The last instruction may end a few cycles past the target.
    let ran = mcu.cycle();
    assert!(a.awake_cycles > 0 && a.awake_cycles <= ran, "awake {} of {ran} cycles", a.awake_cycles);
}
