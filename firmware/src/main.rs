//! PacFlyer firmware for the ArduPilot Mega 2.5: the autopilot core on the ATmega2560, with
//! its MAVLink side on USART0.
//!
//! The main loop is the whole shell: bytes from the UART go into the core, `update(now)` runs
//! the due tasks, bytes the core wants to send go into the UART's transmit ring. There are no
//! sensor drivers yet: the core runs without sensors and reports them missing.
#![no_std]
#![no_main]

use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_firmware::{clock, eeprom::Eeprom, usart0};

#[avr_device::entry]
fn main() -> ! {
    // `take` cannot fail: this is its only call.
    let dp = match avr_device::atmega2560::Peripherals::take() {
        Some(dp) => dp,
        None => halt(),
    };
    clock::init(&dp.TC1);
    usart0::init(&dp.USART0);
    // SAFETY: the drivers' statics are initialised; their handlers may run from here on.
    unsafe { avr_device::interrupt::enable() };

    let mut ap = Autopilot::new(Eeprom::new(dp.EEPROM), clock::now());
    loop {
        let now = clock::now();
        ap.update(now);
    }
}

/// Stop for good (interrupts off, sleep): an unrecoverable start-up fault.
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
