//! Sleeping until the core's next deadline, and the CPU load that leaves.
//!
//! The main loop calls [`sleep_until`] when it has nothing to do: Timer2 (8 bit, clk/1024,
//! 64 us per tick, CTC) is set to interrupt at the deadline (or 16 ms on, at most), and the
//! CPU sleeps in idle mode, where every interrupt wakes it: a received byte, a sensor's data
//! ready, a PPM edge, the clock's compare edges, or the Timer2 alarm. Most of those leave
//! nothing the loop must handle before its next deadline (the IMU's samples are summed by
//! its handler, an RC frame or a sent byte can wait for the next 10 ms step), so the CPU goes
//! back to sleep at once; only a handler that calls [`work_arrived`] (the telemetry receive
//! ring filling up, a GPS solution) ends the wait early. Without that, each of the 5760 sent
//! bytes a second and each of the 1000 IMU samples ran a whole loop pass.
//!
//! Load: the time from `sleep` to the interrupt that ends it is idle. Every interrupt handler
//! calls [`woke`] first, which notes Timer1's count if the CPU was asleep; the loop adds that
//! interval to a [`LoadMeter`] and reports the busy share (main loop and interrupts) once per
//! second as SYS_STATUS `load`. A sleep is always shorter than Timer1's period (20 ms; the
//! alarm is at most 255 x 64 us = 16.3 ms away), so the interval is the difference of two
//! counts modulo the period.
//!
//! Without Timer2 (QEMU's mega2560 has none: [`alarm_present`] reads back what was written)
//! nothing would end a sleep at the deadline (QEMU 7.2 did not even wake on the clock's
//! overflow interrupt), so there the loop does not sleep and the load reads 100 %.

use crate::clock;
use avr_device::atmega2560::{CPU, TC2};
use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicBool, Ordering};
use pacflyer_autopilot::time::Micros;
use pacflyer_drivers::load::LoadMeter;

/// Timer2 ticks are 64 us (clk/1024).
const ALARM_US_PER_TICK: u32 = 64;
/// The load window: one second.
const LOAD_WINDOW_TICKS: u32 = 2_000_000;

/// An interrupt handler left work for the main loop that should not wait for the deadline.
static WORK: AtomicBool = AtomicBool::new(false);
/// The CPU is asleep (set just before `sleep`, cleared by the first interrupt).
static ASLEEP: AtomicBool = AtomicBool::new(false);
/// Timer1's count when the first interrupt after `sleep` began.
static WOKE_AT: WakeCount = WakeCount(UnsafeCell::new(0));

struct WakeCount(UnsafeCell<u16>);
// SAFETY: written by an interrupt handler only while `ASLEEP` is set (the main loop is then
// halted in `sleep`), read by the main loop after `ASLEEP` was cleared.
unsafe impl Sync for WakeCount {}

/// First thing in every interrupt handler: note the end of a sleep.
#[inline(always)]
pub fn woke() {
    if ASLEEP.load(Ordering::Relaxed) {
        // SAFETY: see `WakeCount`.
        unsafe { *WOKE_AT.0.get() = clock::count() };
        ASLEEP.store(false, Ordering::Relaxed);
    }
}

/// From an interrupt handler: the main loop has work before its next deadline.
#[inline(always)]
pub fn work_arrived() {
    WORK.store(true, Ordering::Relaxed);
}

/// Whether Timer2 is there: its compare register keeps a written value (an absent one reads
/// 0). Leaves the timer stopped.
pub fn alarm_present(tc2: &TC2) -> bool {
    tc2.tccr2b().write(|w| unsafe { w.bits(0) });
    tc2.ocr2a().write(|w| unsafe { w.bits(0xA5) });
    tc2.ocr2a().read().bits() == 0xA5
}

/// The sleeping half of the main loop.
pub struct Idle {
    meter: LoadMeter,
    /// Timer2 is there to end a sleep (see the module doc).
    alarm: bool,
}

impl Idle {
    /// Timer2 as the wake-up alarm (stopped until the first sleep), if `alarm`.
    pub fn new(tc2: &TC2, alarm: bool) -> Self {
        tc2.tccr2b().write(|w| unsafe { w.bits(0) });
        tc2.tccr2a().write(|w| w.wgm2().ctc());
        tc2.timsk2().write(|w| unsafe { w.bits(0) });
        Idle { meter: LoadMeter::new(clock::ticks()), alarm }
    }

    /// Sleep until `deadline`, or until an interrupt handler calls [`work_arrived`].
    pub fn sleep_until(&mut self, deadline: Micros) {
        if !self.alarm {
            return;
        }
        while self.sleep_once(deadline) {}
    }

    /// One sleep, until `deadline` or the next interrupt; `false` when the loop must run
    /// instead (the deadline has come, or work arrived).
    fn sleep_once(&mut self, deadline: Micros) -> bool {
        let now = clock::now();
        if deadline <= now {
            return false;
        }
        let wait_us = (deadline.0 - now.0).min(u64::from(u32::MAX)) as u32;
        let alarm = (wait_us / ALARM_US_PER_TICK).clamp(1, 255) as u8;
        // SAFETY: Timer2 and SMCR belong to this module.
        let (tc2, cpu) = unsafe { (&*TC2::ptr(), &*CPU::ptr()) };
        avr_device::interrupt::disable();
        // Checked with interrupts off: a handler that sets it from here on is pending when
        // `sei` runs, and its interrupt ends the `sleep` at once.
        if WORK.load(Ordering::Relaxed) {
            WORK.store(false, Ordering::Relaxed);
            // SAFETY: interrupts were on when this was called (the main loop runs with them).
            unsafe { avr_device::interrupt::enable() };
            return false;
        }
        tc2.tccr2b().write(|w| unsafe { w.bits(0) });
        tc2.tcnt2().write(|w| unsafe { w.bits(0) });
        tc2.ocr2a().write(|w| unsafe { w.bits(alarm) });
        // Writing the flag clears it.
        tc2.tifr2().write(|w| w.ocf2a().set_bit());
        tc2.timsk2().write(|w| w.ocie2a().set_bit());
        tc2.tccr2b().write(|w| w.cs2().prescale_1024());
        let slept_at = clock::count();
        ASLEEP.store(true, Ordering::Relaxed);
        // Idle mode: timers, UARTs, SPI, TWI and ADC keep running.
        cpu.smcr().write(|w| w.sm().idle().se().set_bit());
        // SAFETY: `sei` takes effect after the next instruction, so an interrupt that is
        // already pending wakes the `sleep` at once instead of being taken before it.
        unsafe {
            core::arch::asm!("sei", "sleep", options(nostack));
        }
        cpu.smcr().write(|w| unsafe { w.bits(0) });
        tc2.timsk2().write(|w| unsafe { w.bits(0) });
        if !ASLEEP.load(Ordering::Relaxed) {
            // SAFETY: `ASLEEP` is clear, so the handler that cleared it has written it.
            let woke_at = unsafe { *WOKE_AT.0.get() };
            self.meter.add_idle(clock::interval(slept_at, woke_at));
        } else {
            // Woken by an interrupt without a handler (none are enabled): not counted.
            ASLEEP.store(false, Ordering::Relaxed);
        }
        true
    }

    /// The load (0.1 %) of the last second, once per second.
    pub fn load_permille(&mut self) -> Option<u16> {
        self.meter.poll(clock::ticks(), LOAD_WINDOW_TICKS)
    }
}

#[avr_device::interrupt(atmega2560)]
fn TIMER2_COMPA() {
    woke();
}
