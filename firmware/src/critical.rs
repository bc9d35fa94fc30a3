//! Critical sections that end with `sei` rather than `out SREG`.
//!
//! `avr_device::interrupt::free` restores SREG with `out 0x3F`. QEMU 7.2 re-checks pending
//! interrupts after `sei` but not after an `out` to SREG, so in a main loop that spends most
//! of its time in short critical sections (reading the clock) the timer-overflow interrupt
//! was taken only every few periods and the clock ran about 3x slow. On the chip both forms
//! behave the same.

use avr_device::interrupt::{self, CriticalSection};

/// Run `f` with interrupts disabled, then re-enable them if they were enabled before.
#[inline(always)]
pub fn free<R>(f: impl FnOnce(CriticalSection) -> R) -> R {
    let saved = interrupt::disable_save();
    // SAFETY: interrupts are disabled until the end of this function.
    let r = f(unsafe { CriticalSection::new() });
    if saved.enabled() {
        // SAFETY: interrupts were enabled on entry; this only restores that state.
        unsafe { interrupt::enable() };
    }
    r
}
