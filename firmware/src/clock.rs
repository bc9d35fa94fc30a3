//! Microseconds since boot (the core's [`Micros`]) from Timer/Counter 1 at clk/8 (0.5 us per
//! tick at 16 MHz), counting 0..=TOP. Its overflow interrupt (once per period: 20 ms with the
//! outputs, 32.768 ms without) adds the period to a 64-bit base.
//!
//! Why Timer1: QEMU's mega2560 emulates only the 16-bit timers (1, 3, 4, 5), and QEMU 7.2
//! delivers every interrupt of vector number 33 or higher to vector 33 (observed: TIMER5_OVF,
//! vector 50, ran the TIMER3_COMPB slot), which leaves TIMER1_OVF (vector 20) as the one
//! 16-bit overflow interrupt that works in both QEMU and on the board.
//!
//! On the APM 2.5 Timer1 also makes outputs 1 and 2 (OC1B = PB6 = OUT1, OC1A = PB5 = OUT2).
//! With [`Mode::Outputs`] it runs fast PWM mode 14 with TOP = ICR1 = 39999, as ArduPilot's APM2
//! support did: the compare units make the two servo pulses in hardware, one frame per
//! 40000 ticks (20 ms, 50 Hz, the rate servos are specified for), and the clock counts whole
//! periods in its base. QEMU raises no interrupt in PWM modes, so there (a chip without
//! Timer2, see `idle`) the timer stays in normal mode ([`Mode::ClockOnly`], TOP 0xFFFF) and
//! outputs 1 and 2 make no pulses.
//!
//! Writes of OCR1A/OCR1B by the output driver are double-buffered by the hardware in mode 14
//! (taken at TOP), so a pulse is never cut short; simavr, which re-times a timer on every OCR
//! write in normal and CTC modes, also leaves a PWM timer's count alone.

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

/// Ticks at the last overflow; written only by the overflow interrupt.
static BASE: Base = Base(UnsafeCell::new(0));
/// Bumped by the overflow interrupt after each update of `BASE`, so the main loop can read
/// the 8-byte base without disabling interrupts (a sequence lock; see `now`).
static SEQ: AtomicU8 = AtomicU8::new(0);
/// Timer1's TOP: the count runs 0..=TOP, so a period is TOP + 1 ticks. Written once by
/// `init`, before interrupts are enabled.
static TOP: Top = Top(UnsafeCell::new(0xFFFF));

struct Base(UnsafeCell<u64>);
// SAFETY: one writer (the overflow ISR); readers detect a concurrent write through `SEQ`.
unsafe impl Sync for Base {}

struct Top(UnsafeCell<u16>);
// SAFETY: written by `init` only, while the overflow interrupt is not yet enabled.
unsafe impl Sync for Top {}

/// TOP of [`Mode::Outputs`]: 40000 ticks of 0.5 us, a 20 ms (50 Hz) servo frame.
pub const OUTPUTS_TOP: u16 = 39_999;

/// How Timer1 runs besides the clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Normal mode: the clock only (QEMU).
    ClockOnly,
    /// Fast PWM mode 14, TOP = ICR1 = 0xFFFF: the clock and the pulses of outputs 1 and 2
    /// (non-inverting; the pins stay inputs until the output driver makes them outputs).
    Outputs,
}

/// Fast PWM mode 14 (TOP = ICRn) of the 16-bit timers is WGMn3:0 = 0b1110 (datasheet section
/// 17.11): WGMn1:0 in TCCRnA, WGMn3:2 in TCCRnB.
pub const WGM_MODE14_A: u8 = 0b10;
pub const WGM_MODE14_B: u8 = 0b11;
/// 1500 us, a servo's centre, until the output driver sets the pulses.
const CENTRE_TICKS: u16 = 3000;

/// Start the timer (clk/8) and its overflow interrupt. Interrupts must be enabled globally
/// afterwards for the clock to run past 32 ms.
pub fn init(tc1: &TC1, mode: Mode) {
    tc1.tccr1b().write(|w| unsafe { w.bits(0) });
    tc1.tcnt1().write(|w| unsafe { w.bits(0) });
    let outputs = mode == Mode::Outputs;
    // SAFETY: see `Top`: the overflow interrupt is enabled below.
    unsafe { *TOP.0.get() = if outputs { OUTPUTS_TOP } else { 0xFFFF } };
    if outputs {
        tc1.icr1().write(|w| unsafe { w.bits(OUTPUTS_TOP) });
        tc1.ocr1a().write(|w| unsafe { w.bits(CENTRE_TICKS) });
        tc1.ocr1b().write(|w| unsafe { w.bits(CENTRE_TICKS) });
    }
    tc1.tccr1a().write(|w| {
        if outputs {
            w.com1a().match_clear().com1b().match_clear().wgm1().set(WGM_MODE14_A)
        } else {
            w
        }
    });
    clear_overflow_flag(tc1);
    tc1.timsk1().write(|w| w.toie1().set_bit());
    tc1.tccr1b().write(|w| {
        let w = w.cs1().prescale_8();
        if outputs {
            w.wgm1().set(WGM_MODE14_B)
        } else {
            w
        }
    });
}

/// Timer1's count now, for intervals shorter than one overflow period ([`interval`]).
///
/// Timer1's 16-bit registers share one TEMP register between their two byte accesses, and
/// interrupt handlers read TCNT1 (this, and [`ticks32`]): the main loop accesses TCNT1 and
/// OCR1A/OCR1B only with interrupts off.
pub fn count() -> u16 {
    // SAFETY: read-only register access; called from handlers or with interrupts off.
    unsafe { &*TC1::ptr() }.tcnt1().read().bits()
}

/// Ticks per overflow period of [`count`].
pub fn period_ticks() -> u32 {
    // SAFETY: see `Top`.
    u32::from(unsafe { *TOP.0.get() }) + 1
}

/// Ticks from count `from` to count `to`, for intervals shorter than one period: the counts
/// are modulo [`period_ticks`], not 2^16.
pub fn interval(from: u16, to: u16) -> u32 {
    if to >= from {
        u32::from(to - from)
    } else {
        period_ticks() - u32::from(from) + u32::from(to)
    }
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
        let mut base = unsafe { core::ptr::read_volatile(BASE.0.get()) };
        // With interrupts off: a handler that reads TCNT1 too (the PPM capture's `ticks32`)
        // would overwrite Timer1's TEMP register between the two byte reads.
        let (count, pending) = crate::critical::free(|_| {
            (tc1.tcnt1().read().bits(), tc1.tifr1().read().tov1().bit_is_set())
        });
        if SEQ.load(Ordering::Acquire) != seq {
            continue;
        }
        // The counter wrapped but the interrupt has not run yet: count that period if the
        // value read is from after the wrap.
        let period = period_ticks();
        if pending && u32::from(count) < period / 2 {
            base += u64::from(period);
        }
        return base + u64::from(count);
    }
}

/// The low 32 bits of [`ticks`] (wraps every 35.8 minutes): for intervals measured in an
/// interrupt handler, where the 64-bit arithmetic of [`ticks`] costs stack and time.
pub fn ticks32() -> u32 {
    ticks() as u32
}

/// The low 32 bits of a [`Micros`], for the drivers' deadlines (4 bytes and 32-bit compares on
/// the AVR instead of 8 and 64). Exact while the times compared are under 2^31 us (35 minutes)
/// apart: for deadlines that are renewed every few periods.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stamp(u32);

impl Stamp {
    pub fn of(t: Micros) -> Stamp {
        Stamp(t.0 as u32)
    }

    /// `us` after `t`.
    pub fn after(t: Micros, us: u32) -> Stamp {
        Stamp((t.0 as u32).wrapping_add(us))
    }

    /// Microseconds from this stamp to `now` (0 if `now` is before it).
    pub fn since(self, now: Micros) -> u32 {
        let d = (now.0 as u32).wrapping_sub(self.0);
        if d < 1 << 31 {
            d
        } else {
            0
        }
    }

    /// `now` is at or past this stamp.
    pub fn reached(self, now: Micros) -> bool {
        (now.0 as u32).wrapping_sub(self.0) < 1 << 31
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
    unsafe { *BASE.0.get() += u64::from(period_ticks()) };
    SEQ.store(SEQ.load(Ordering::Relaxed).wrapping_add(1), Ordering::Release);
}
