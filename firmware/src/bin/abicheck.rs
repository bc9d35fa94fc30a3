//! Toolchain canary: does a function with stack-passed arguments receive them right?
//!
//! On the ATmega2560 (3-byte return address) rustc nightly 1.97's AVR backend reads
//! stack-passed arguments one byte too low: `many` below gets its last two arguments wrong,
//! in simavr and in QEMU alike. The firmware works around it (size-report.py lists every
//! function that reads stack arguments); this binary says when the compiler is fixed.
//! Prints `many=... expect=...` twice and `PASS`/`FAIL`, then halts (simavr exits).
#![no_std]
#![no_main]

use core::hint::black_box as bb;
use pacflyer_firmware::{halt, text, usart0};

/// 16 bytes travel in r25..r10, `e` in r9:r8, `f` and `g` on the stack.
#[inline(never)]
fn many(a: u32, b: u32, c: u32, d: u32, e: u16, f: u8, g: u8) -> u32 {
    a.wrapping_add(b).wrapping_add(c).wrapping_add(d)
        ^ (u32::from(e) << 16)
        ^ (u32::from(f) << 8)
        ^ u32::from(g)
}

fn check(args: (u32, u32, u32, u32, u16, u8, u8)) -> bool {
    let (a, b, c, d, e, f, g) = args;
    let got = many(bb(a), bb(b), bb(c), bb(d), bb(e), bb(f), bb(g));
    // Computed inline (no call), so the reference value does not depend on the bug.
    let want = bb(a).wrapping_add(b).wrapping_add(c).wrapping_add(d)
        ^ (u32::from(e) << 16)
        ^ (u32::from(f) << 8)
        ^ u32::from(g);
    text::put_u32("many=", got);
    text::put_u32(" expect=", want);
    text::put("\n");
    got == want
}

#[avr_device::entry]
fn main() -> ! {
    let Some(dp) = avr_device::atmega2560::Peripherals::take() else { halt() };
    usart0::init(&dp.USART0);
    // SAFETY: the UART driver is initialised.
    unsafe { avr_device::interrupt::enable() };
    let ok = check((1, 2, 3, 4, 5, 0x66, 0x77)) & check((10, 20, 30, 40, 50, 0x12, 0x34));
    text::verdict(ok, "stack-passed arguments read wrongly")
}
