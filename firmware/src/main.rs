//! PacFlyer firmware for the ArduPilot Mega 2.5: the autopilot core on the ATmega2560, with
//! its MAVLink side on USART0 (57600 baud 8N1, [`usart0::BAUD`]).
//!
//! The main loop is the whole shell: bytes from the UART go into the core, `update(now)` runs
//! the due tasks, frames the core wants to send go into the UART's transmit ring. There are no
//! sensor drivers yet: the core runs without sensors and reports them missing (SYS_STATUS).
#![no_std]
#![no_main]

use pacflyer_firmware::link::UartLink;
use pacflyer_firmware::shell::{self, Core};
use pacflyer_firmware::{clock, eeprom::Eeprom, usart0, watchdog};

#[avr_device::entry]
fn main() -> ! {
    // `take` cannot fail: this is its only call.
    let Some(dp) = avr_device::atmega2560::Peripherals::take() else { halt() };
    // After a watchdog reset the watchdog stays on; a bootloader may leave it on too.
    watchdog::take_reset_flags(&dp.CPU);
    watchdog::disable(&dp.WDT);
    clock::init(&dp.TC1);
    usart0::init(&dp.USART0);
    // SAFETY: the drivers' statics are initialised; their handlers may run from here on.
    unsafe { avr_device::interrupt::enable() };

    // SAFETY: the only call.
    let core = unsafe { shell::start(Eeprom::new(dp.EEPROM), clock::now()) };
    run(core)
}

/// The main loop. Out of line so that the link's 267-byte frame buffer is on the stack only
/// from here on, not under the core's construction as well (the boot's deeper stack path).
#[inline(never)]
fn run(core: &mut Core) -> ! {
    let mut link = UartLink::new();
    loop {
        iterate(core, &mut link);
    }
}

/// One pass of the main loop: received bytes, due tasks, frames to send.
#[inline(never)]
fn iterate(core: &mut Core, link: &mut UartLink) {
    let now = clock::now();
    link.receive(|bytes| shell::receive(core, now, bytes));
    shell::tasks(core, clock::now());
    link.transmit(|buf| shell::next_frame(core, buf));
}

/// Stop for good (interrupts off, sleep): an unrecoverable fault.
fn halt() -> ! {
    avr_device::interrupt::disable();
    loop {
        avr_device::asm::sleep();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    halt()
}
