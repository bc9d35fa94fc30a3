//! Timer/Counter 1: the firmware's clock, and the pulses of outputs 1 and 2 (OC1B = PB6 = OUT1,
//! OC1A = PB5 = OUT2).
//!
//! Timer1 runs at clk/8 (0.5 us per tick) in CTC mode 12 with TOP = ICR1 = 39999: a 20 ms
//! period, the servo frame. Each output's pulse is made by its compare unit in non-PWM mode:
//! the pin is *set* by the compare match at its rising tick and *cleared* by the match at the
//! rising tick plus the pulse width; the compare interrupt at each edge moves OCR1x to the next
//! edge and switches COM1x between "set" and "clear". Both edges come from the timer hardware,
//! so the width is exact whatever the interrupt latency (it only has to be below the pulse
//! width, about 1 ms). OUT1's rising edge, once per period, is also the clock's tick: the
//! clock is the count of those edges times 20 ms plus the time since the last one.
//!
//! Why this and not ArduPilot's fast PWM (mode 14) on Timer1: QEMU's mega2560 (the MAVLink
//! tests) raises no interrupt in any PWM mode, and delivers every interrupt of vector 33 or
//! higher to vector 33 (observed: TIMER5_OVF ran TIMER3_COMPB's slot), which leaves Timer1's
//! compare vectors (17, 18) as the periodic interrupt that works in QEMU, simavr and on the
//! chip alike. The TOP event itself is raised differently by each (ICF1 on the chip and in
//! QEMU, TOV1 in simavr 1.6), so the clock does not use it. The two outputs' rising edges are
//! 10 ms apart: QEMU serves one compare alarm at a time, and clearing a flag there clears all.

use avr_device::atmega2560::TC1;
use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use pacflyer_autopilot::time::Micros;

/// CPU clock of the APM 2.5 (16 MHz crystal, airframe.md / board schematic).
pub const CPU_HZ: u32 = 16_000_000;
/// CPU cycles per [`ticks`] tick (the prescaler).
pub const CYCLES_PER_TICK: u32 = 8;
/// Timer ticks per period (TOP + 1): 20 ms.
pub const PERIOD_TICKS: u16 = 40_000;
/// OUT1's rising edge, ticks after TOP: the clock's tick.
const RISE_1: u16 = 400;
/// OUT2's rising edge, half a period later.
const RISE_2: u16 = RISE_1 + PERIOD_TICKS / 2;
/// Pulse width before the output driver sets one: 1500 us (a servo's centre).
const DEFAULT_PULSE_TICKS: u16 = 3000;
const _: () = assert!(CPU_HZ / CYCLES_PER_TICK == 2_000_000);

// TCCR1A / TCCR1B bits (datasheet section 17.11).
const COM1A_SHIFT: u8 = 6;
const COM1B_SHIFT: u8 = 4;
/// COM1x in non-PWM mode: 10 clear on match, 11 set on match.
const COM_CLEAR: u8 = 0b10;
const COM_SET: u8 = 0b11;
const WGM13: u8 = 1 << 4;
const WGM12: u8 = 1 << 3;
const CS11: u8 = 1 << 1;
const OCIE1A: u8 = 1 << 1;
const OCIE1B: u8 = 1 << 2;
const OCF1B: u8 = 1 << 2;

/// State the two compare interrupts own; the main loop reads it through the `SEQ` lock.
struct Shared {
    /// Rising edges of OUT1 since `init`.
    periods: u32,
    /// Pulse widths (ticks) the interrupts apply at the next rising edge: [OUT1, OUT2].
    pulse: [u16; 2],
}

struct Cell(UnsafeCell<Shared>);
// SAFETY: written by the compare interrupts (not nested) and, for `pulse`, by the main loop
// with interrupts off; the main loop reads `periods` through the `SEQ` sequence lock.
unsafe impl Sync for Cell {}

static SHARED: Cell = Cell(UnsafeCell::new(Shared { periods: 0, pulse: [DEFAULT_PULSE_TICKS; 2] }));
/// Bumped by every Timer1 compare interrupt: it also tells a reader of TCNT1 that the shared
/// 16-bit TEMP register may have been used in between.
static SEQ: AtomicU8 = AtomicU8::new(0);
/// OUT1 / OUT2 are inside their pulse (the next match clears the pin).
static HIGH_1: AtomicBool = AtomicBool::new(false);
static HIGH_2: AtomicBool = AtomicBool::new(false);

fn tc1() -> &'static avr_device::atmega2560::tc1::RegisterBlock {
    // SAFETY: Timer1 belongs to this module after `init`; see `Cell` for the sharing rules.
    unsafe { &*TC1::ptr() }
}

/// Start Timer1 (clock and output edges) with its compare interrupts. Interrupts must be
/// enabled globally afterwards for the clock to run past 20 ms. The output pins stay inputs
/// until the output driver makes them outputs.
pub fn init(tc1: &TC1) {
    tc1.tccr1b().write(|w| unsafe { w.bits(0) });
    tc1.tcnt1().write(|w| unsafe { w.bits(0) });
    tc1.icr1().write(|w| unsafe { w.bits(PERIOD_TICKS - 1) });
    tc1.ocr1b().write(|w| unsafe { w.bits(RISE_1) });
    tc1.ocr1a().write(|w| unsafe { w.bits(RISE_2) });
    tc1.tccr1a().write(|w| unsafe { w.bits((COM_SET << COM1A_SHIFT) | (COM_SET << COM1B_SHIFT)) });
    clear_flags(tc1);
    tc1.timsk1().write(|w| unsafe { w.bits(OCIE1A | OCIE1B) });
    tc1.tccr1b().write(|w| unsafe { w.bits(WGM13 | WGM12 | CS11) });
}

/// Microseconds since [`init`]. Monotonic. Call with interrupts enabled or from an interrupt.
pub fn now() -> Micros {
    Micros(ticks() >> 1)
}

/// Timer ticks (0.5 us = 8 CPU cycles) since [`init`] (OUT1's first rising edge); for cycle
/// measurements.
pub fn ticks() -> u64 {
    let tc1 = tc1();
    loop {
        let seq = SEQ.load(Ordering::Acquire);
        // SAFETY: a torn read (an interrupt ran meanwhile) is discarded by the `SEQ` check.
        let mut periods = unsafe { core::ptr::read_volatile(&(*SHARED.0.get()).periods) };
        let high = HIGH_1.load(Ordering::Relaxed);
        let count = tc1.tcnt1().read().bits();
        let flag = tc1.tifr1().read().bits() & OCF1B != 0;
        if SEQ.load(Ordering::Acquire) != seq {
            continue;
        }
        // The rising edge has happened but its interrupt has not run yet (interrupts off).
        if flag && !high && count >= RISE_1 {
            periods = periods.wrapping_add(1);
        }
        let since = if count >= RISE_1 { count - RISE_1 } else { count + (PERIOD_TICKS - RISE_1) };
        return u64::from(periods) * u64::from(PERIOD_TICKS) + u64::from(since);
    }
}

/// Timer1's count now (0..PERIOD_TICKS): for measuring short intervals inside an interrupt.
pub fn count() -> u16 {
    tc1().tcnt1().read().bits()
}

/// The pulse widths of OUT1 and OUT2, in ticks, from the next period on.
pub fn set_pulses(out1_ticks: u16, out2_ticks: u16) {
    crate::critical::free(|_| {
        // SAFETY: interrupts are off; the compare interrupts are the only other users.
        unsafe { (*SHARED.0.get()).pulse = [out1_ticks, out2_ticks] };
    });
}

/// Clear the compare flags on the chip (write 1) and in QEMU (whose TIFR1 takes the written
/// value as is and is not cleared when the vector runs); writing 0 is a no-op on the chip.
fn clear_flags(tc1: &avr_device::atmega2560::tc1::RegisterBlock) {
    tc1.tifr1().write(|w| unsafe { w.bits(0x2F) });
    tc1.tifr1().write(|w| unsafe { w.bits(0) });
}

/// The next edge of one output after the match that raised its interrupt: (new OCR1x, COM1x,
/// now high).
fn next_edge(rise: u16, high: bool, pulse: u16) -> (u16, u8, bool) {
    if high {
        // The falling edge just happened: the next match sets the pin at the next rise.
        (rise, COM_SET, false)
    } else {
        // The rising edge just happened: the next match clears the pin after the pulse.
        (rise + pulse, COM_CLEAR, true)
    }
}

fn set_com(tc1: &avr_device::atmega2560::tc1::RegisterBlock, shift: u8, com: u8) {
    let a = tc1.tccr1a().read().bits() & !(0b11 << shift);
    tc1.tccr1a().write(|w| unsafe { w.bits(a | (com << shift)) });
}

#[avr_device::interrupt(atmega2560)]
fn TIMER1_COMPB() {
    crate::idle::woke();
    let tc1 = tc1();
    tc1.tifr1().write(|w| unsafe { w.bits(0) });
    // SAFETY: interrupts are off in the handler; see `Cell`.
    let s = unsafe { &mut *SHARED.0.get() };
    let high = HIGH_1.load(Ordering::Relaxed);
    if !high {
        s.periods = s.periods.wrapping_add(1);
    }
    let (ocr, com, now_high) = next_edge(RISE_1, high, s.pulse[0]);
    tc1.ocr1b().write(|w| unsafe { w.bits(ocr) });
    set_com(tc1, COM1B_SHIFT, com);
    HIGH_1.store(now_high, Ordering::Relaxed);
    SEQ.store(SEQ.load(Ordering::Relaxed).wrapping_add(1), Ordering::Release);
}

#[avr_device::interrupt(atmega2560)]
fn TIMER1_COMPA() {
    crate::idle::woke();
    let tc1 = tc1();
    tc1.tifr1().write(|w| unsafe { w.bits(0) });
    // SAFETY: interrupts are off in the handler; see `Cell`.
    let s = unsafe { &*SHARED.0.get() };
    let high = HIGH_2.load(Ordering::Relaxed);
    let (ocr, com, now_high) = next_edge(RISE_2, high, s.pulse[1]);
    tc1.ocr1a().write(|w| unsafe { w.bits(ocr) });
    set_com(tc1, COM1A_SHIFT, com);
    HIGH_2.store(now_high, Ordering::Relaxed);
    SEQ.store(SEQ.load(Ordering::Relaxed).wrapping_add(1), Ordering::Release);
}
