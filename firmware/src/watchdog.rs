//! Watchdog: turn it off at boot (it stays on after a watchdog reset, which would otherwise
//! reset the board again 16 ms later), and a deliberate reset for tests.

use avr_device::atmega2560::{CPU, WDT};

/// The MCUSR flags as [`take_reset_flags`] returns them: bit 0 power-on, 1 external,
/// 2 brown-out, 3 watchdog, 4 JTAG reset (datasheet section 12.5).
const RESET_FLAGS: u8 = 0x1F;
const WDRF: u8 = 1 << 3;

/// Why the chip last reset: the MCUSR flags (bit 0 power-on, 1 external, 2 brown-out,
/// 3 watchdog), read and cleared. Call first thing in `main`.
pub fn take_reset_flags(cpu: &CPU) -> u8 {
    let flags = cpu.mcusr().read().bits() & RESET_FLAGS;
    cpu.mcusr().write(|w| unsafe { w.bits(0) });
    flags
}

/// True if `flags` from [`take_reset_flags`] say the watchdog caused the reset.
pub fn was_watchdog_reset(flags: u8) -> bool {
    flags & WDRF != 0
}

/// Stop the watchdog (WDRF must be clear first: [`take_reset_flags`]).
pub fn disable(wdt: &WDT) {
    crate::critical::free(|_| {
        // Timed sequence: the new value within 4 cycles of setting WDCE.
        wdt.wdtcsr().write(|w| w.wdce().set_bit().wde().set_bit());
        wdt.wdtcsr().write(|w| unsafe { w.bits(0) });
    });
}

/// Reset the chip through the watchdog (shortest timeout, 16 ms). Never returns.
pub fn reset(wdt: &WDT) -> ! {
    avr_device::interrupt::disable();
    wdt.wdtcsr().write(|w| w.wdce().set_bit().wde().set_bit());
    wdt.wdtcsr().write(|w| w.wde().set_bit());
    loop {
        // Spin until the watchdog fires (not `sleep`: with interrupts off, simavr would end
        // the simulation there).
        avr_device::asm::nop();
    }
}
