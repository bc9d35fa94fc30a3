//! Microseconds since boot (the core's [`Micros`]) from Timer/Counter 1, free-running at clk/8
//! (0.5 us per tick at 16 MHz). Its overflow interrupt (every 65536 ticks = 32.768 ms) extends
//! the count to 48 bits.
//!
//! Why Timer1: QEMU's mega2560 emulates only the 16-bit timers (1, 3, 4, 5), and QEMU 7.2
//! delivers every interrupt of vector number 33 or higher to vector 33 (observed: TIMER5_OVF,
//! vector 50, ran the TIMER3_COMPB slot), which leaves TIMER1_OVF (vector 20) as the one
//! 16-bit overflow interrupt that works in both QEMU and on the board. On the APM 2.5 Timer1
//! also drives PWM outputs 1-2 (OC1A/OC1B, ArduPilot's AP_HAL_AVR); a PWM driver will have to
//! move the clock to Timer5 (vector 50, fine on hardware) or share Timer1's period.

use avr_device::atmega2560::TC1;
use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicU8, Ordering};
use pacflyer_autopilot::time::Micros;

/// CPU clock of the APM 2.5 (16 MHz crystal: docs/platform.md, the APM 2.5 board).
pub const CPU_HZ: u32 = 16_000_000;
/// Timer prescaler 8: 16 MHz / 8 = 2 ticks per microsecond, so ticks >> 1 are microseconds
/// (a shift: a u64 division costs thousands of cycles on the AVR).
const TICK_SHIFT: u32 = 1;
const _: () = assert!(CPU_HZ / 8 == 1_000_000 << TICK_SHIFT);

/// Timer overflows since `init`; written only by the overflow interrupt.
static OVERFLOWS: Overflows = Overflows(UnsafeCell::new(0));
/// Bumped by the overflow interrupt after each update of `OVERFLOWS`, so the main loop can read
/// the 4-byte count without disabling interrupts (a sequence lock; see `now`).
static SEQ: AtomicU8 = AtomicU8::new(0);

struct Overflows(UnsafeCell<u32>);
// SAFETY: one writer (the overflow ISR); readers detect a concurrent write through `SEQ`.
unsafe impl Sync for Overflows {}

/// Start the timer (normal mode, clk/8) and its overflow interrupt. Interrupts must be
/// enabled globally afterwards for the clock to run past 32 ms.
pub fn init(tc1: &TC1) {
    tc1.tccr1a().write(|w| unsafe { w.bits(0) });
    tc1.tcnt1().write(|w| unsafe { w.bits(0) });
    clear_overflow_flag(tc1);
    tc1.timsk1().write(|w| w.toie1().set_bit());
    tc1.tccr1b().write(|w| w.cs1().prescale_8());
}

/// Microseconds since [`init`]. Monotonic. Call from the main loop (not from an interrupt).
///
/// Interrupts stay enabled: a loop that spends its idle time here must not hold the overflow
/// interrupt off (QEMU 7.2 then drops most overflow interrupts and the clock runs slow).
pub fn now() -> Micros {
    Micros(ticks() >> TICK_SHIFT)
}

/// CPU cycles per [`ticks`] tick (the prescaler).
pub const CYCLES_PER_TICK: u32 = 8;

/// Timer ticks (0.5 us = 8 CPU cycles) since [`init`]; for cycle measurements.
pub fn ticks() -> u64 {
    // SAFETY: read-only register access; TC1 is owned by this module after `init`.
    let tc1 = unsafe { &*TC1::ptr() };
    loop {
        let seq = SEQ.load(Ordering::Acquire);
        // SAFETY: a torn read (the ISR ran meanwhile) is discarded by the `SEQ` check below.
        let mut overflows = unsafe { core::ptr::read_volatile(OVERFLOWS.0.get()) };
        let count = tc1.tcnt1().read().bits();
        let pending = tc1.tifr1().read().tov1().bit_is_set();
        if SEQ.load(Ordering::Acquire) != seq {
            continue;
        }
        // The counter wrapped but the interrupt has not run yet: count that overflow if the
        // value read is from after the wrap.
        if pending && count < 0x8000 {
            overflows = overflows.wrapping_add(1);
        }
        return (u64::from(overflows) << 16) | u64::from(count);
    }
}

/// Clear TOV1 on the chip (write 1) and in QEMU (whose TIFR1 takes the written value as is
/// and is not cleared when the vector runs); writing 0 is a no-op on the chip.
fn clear_overflow_flag(tc1: &TC1) {
    tc1.tifr1().write(|w| w.tov1().set_bit());
    tc1.tifr1().write(|w| unsafe { w.bits(0) });
}

#[avr_device::interrupt(atmega2560)]
fn TIMER1_OVF() {
    // On the chip, entering the vector cleared TOV1 already; QEMU needs the explicit write.
    // SAFETY: only the flag register is written; see `clear_overflow_flag`.
    unsafe { &*TC1::ptr() }.tifr1().write(|w| unsafe { w.bits(0) });
    // SAFETY: the only writer; interrupts are off inside the handler.
    unsafe { *OVERFLOWS.0.get() = (*OVERFLOWS.0.get()).wrapping_add(1) };
    SEQ.store(SEQ.load(Ordering::Relaxed).wrapping_add(1), Ordering::Release);
}
