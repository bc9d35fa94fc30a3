//! RC input: the PPM sum from the board's ATmega32U2 on ICP5 (PL1), captured by Timer5 at each
//! rising edge. Timer5 counts 0.5 us ticks from 0 to OCR5A = 39999 (fast PWM mode 15, as
//! ArduPilot's APM2 driver: ICR5 stays free for capture). The capture interrupt turns each
//! interval into a channel or a frame gap (`pacflyer_drivers::ppm`, which checks each frame
//! whole); an accepted frame waits in a one-slot mailbox for the main loop. The clock (Timer1,
//! same tick) tells a gap of a whole Timer5 period or more, which the captures alone cannot.
//! Without frames nothing reaches the core, whose RC failsafe then acts on its own timeout,
//! as in SITL.
//!
//! Timer5's vectors (46-50) would be misdelivered in QEMU, but QEMU raises no interrupt in PWM
//! modes, and only the capture interrupt is enabled.

use crate::{clock, critical};
use avr_device::atmega2560::{PORTL, TC5};
use core::cell::UnsafeCell;
use pacflyer_autopilot::sensors::RcInput;
use pacflyer_drivers::ppm::{self, Frame, PpmDecoder, PpmStats};

/// Fast PWM mode 15 is WGM53:50 = 0b1111 (datasheet section 17.11): WGM51:50 in TCCR5A,
/// WGM53:52 in TCCR5B.
const WGM5_MODE15_HALF: u8 = 0b11;

struct State {
    decoder: PpmDecoder,
    /// The previous edge: its capture and the clock then.
    prev: Option<(u16, u32)>,
    mailbox: Option<Frame>,
}
struct Cell(UnsafeCell<State>);
// SAFETY: the capture handler owns the decoder; the main loop takes the mailbox and reads the
// statistics with interrupts off.
unsafe impl Sync for Cell {}
static STATE: Cell =
    Cell(UnsafeCell::new(State { decoder: PpmDecoder::new(), prev: None, mailbox: None }));

pub fn init(tc5: &TC5, portl: &PORTL) {
    // PL1 (ICP5) an input.
    portl.ddrl().modify(|_, w| w.pl1().clear_bit());
    tc5.tccr5b().write(|w| unsafe { w.bits(0) });
    tc5.tccr5a().write(|w| w.wgm5().set(WGM5_MODE15_HALF));
    tc5.ocr5a().write(|w| unsafe { w.bits(ppm::TIMER_PERIOD_TICKS - 1) });
    tc5.tcnt5().write(|w| unsafe { w.bits(0) });
    // Writing the flag clears it.
    tc5.tifr5().write(|w| w.icf5().set_bit());
    tc5.timsk5().write(|w| w.icie5().set_bit());
    // Capture on the rising edge, clk/8.
    tc5.tccr5b().write(|w| w.ices5().set_bit().wgm5().set(WGM5_MODE15_HALF).cs5().prescale_8());
}

/// The last accepted frame since the previous call.
pub fn take() -> Option<RcInput> {
    let f = critical::free(|_| {
        // SAFETY: interrupts are off; see `Cell`.
        unsafe { (*STATE.0.get()).mailbox.take() }
    })?;
    let mut rc = RcInput { count: f.count, ..RcInput::default() };
    rc.channels_us[..ppm::MAX_CHANNELS].copy_from_slice(&f.channels_us);
    Some(rc)
}

pub fn stats() -> PpmStats {
    // SAFETY: interrupts are off; see `Cell`.
    critical::free(|_| unsafe { (*STATE.0.get()).decoder.stats() })
}

#[avr_device::interrupt(atmega2560)]
fn TIMER5_CAPT() {
    crate::idle::woke();
    // SAFETY: Timer5 belongs to this module; interrupts are off in the handler.
    let capture = unsafe { &*TC5::ptr() }.icr5().read().bits();
    let t = clock::ticks32();
    // SAFETY: the only user of the decoder.
    let s = unsafe { &mut *STATE.0.get() };
    if let Some((prev, prev_t)) = s.prev {
        if let Some(frame) = s.decoder.edge(ppm::interval(prev, capture, t.wrapping_sub(prev_t))) {
            s.mailbox = Some(frame);
        }
    }
    s.prev = Some((capture, t));
}
