//! Parameter persistence across a reset, on the real EEPROM driver, for simavr (which emulates
//! the EEPROM; QEMU does not): `simavr -m atmega2560 -f 16000000 persist.elf`.
//!
//! Boot 1 (erased EEPROM): the core finds no parameter block; set one parameter in range (the
//! PARAM_SET path, which persists it), check an out-of-range value is refused, then reset the
//! chip through the watchdog. Boot 2: a new core loads every parameter from the EEPROM and
//! the changed value must be there. Prints `key=value` lines and `PASS` or `FAIL`, then halts.
//! firmware/tests/test_firmware_simavr.py runs it.
#![no_std]
#![no_main]

use pacflyer_autopilot::params::{self, COUNT};
use pacflyer_firmware::{clock, eeprom::Eeprom, halt, shell, text, usart0, watchdog};

#[avr_device::entry]
fn main() -> ! {
    let dp = match avr_device::atmega2560::Peripherals::take() {
        Some(dp) => dp,
        None => halt(),
    };
    let flags = watchdog::take_reset_flags(&dp.CPU);
    watchdog::disable(&dp.WDT);
    clock::init(&dp.TC1, clock::Mode::ClockOnly);
    usart0::init(&dp.USART0);
    // SAFETY: drivers initialised.
    unsafe { avr_device::interrupt::enable() };

    // SAFETY: the only call. In its static, as the firmware's: no room for it on the stack.
    let ap = unsafe { shell::start(Eeprom::new(dp.EEPROM), clock::now()) };
    let (index, value) = probe();
    text::put_u32("boot reset_flags=", u32::from(flags));
    text::put_u32(" loaded=", ap.loaded_params() as u32);
    text::put_u32(" count=", COUNT as u32);
    text::put("\n");

    if !watchdog::was_watchdog_reset(flags) {
        if ap.loaded_params() != 0 {
            text::verdict(false, "EEPROM not erased at first boot");
        }
        if ap.set_param(index, value).is_err() {
            text::verdict(false, "in-range set refused");
        }
        let Some(max) = params::def(index).map(|d| d.max) else { text::verdict(false, "no row") };
        if ap.set_param(index, max + 1.0 + max.abs()).is_ok() {
            text::verdict(false, "out-of-range set accepted");
        }
        text::put("set, resetting\n");
        usart0::flush();
        watchdog::reset(&dp.WDT)
    }
    if ap.loaded_params() != COUNT {
        text::verdict(false, "parameters not loaded after reset");
    }
    let got = ap.params().get_index(index).unwrap_or(f32::NAN);
    text::put_u32("param_index=", index as u32);
    text::put_u32(" value_x1000=", (got * 1000.0) as u32);
    text::put("\n");
    text::verdict(got == value, "value after reset differs")
}

/// The parameter to change (the first with room above its default) and its new value.
fn probe() -> (usize, f32) {
    for (i, d) in params::defs().enumerate() {
        if d.max > d.default {
            return (i, d.default + 0.25 * (d.max - d.default));
        }
    }
    // No such row: NaN is refused by the set, so the test reports the failure.
    (0, f32::NAN)
}
