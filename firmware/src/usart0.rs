//! USART0 driver: interrupt-driven receive and transmit rings, 8N1.
//!
//! On the APM 2.5, USART0 is the USB port and, through a multiplexer, the telemetry port
//! (docs/platform.md). [`BAUD`] is 57600, the rate of the usual SiK telemetry radios; the
//! 16 MHz clock gives 57142 baud with U2X (-0.8 %), well inside the receivers' tolerance
//! (115200 would be 117647, +2.1 %).
//!
//! The receive interrupt moves each byte from UDR0 into [`Ring`] `RX`; the main loop drains it.
//! The main loop fills `TX`; the data-register-empty interrupt sends from it, so a frame never
//! blocks the loop for its airtime (a 37-byte PARAM_VALUE is 6.4 ms at 57600 baud).

use crate::clock::CPU_HZ;
use crate::ring::Ring;
use avr_device::atmega2560::USART0;
use core::sync::atomic::{AtomicU8, Ordering};

pub const BAUD: u32 = 57_600;
/// Double-speed mode (U2X0): divisor 8 instead of 16, for a smaller baud error.
const UBRR: u16 = ((CPU_HZ + 4 * BAUD) / (8 * BAUD) - 1) as u16;

/// Receive ring: 128 bytes = 22 ms of line time at 57600 baud, longer than the slowest loop
/// iteration (about 7 ms with the 50 Hz task; an EEPROM write of a parameter is about 14 ms).
pub const RX_LEN: usize = 128;
/// Transmit ring: refilled on every pass of the main loop, so 64 bytes (11 ms of line time)
/// keep the line busy; SRAM is scarce.
pub const TX_LEN: usize = 64;

static RX: Ring<RX_LEN> = Ring::new();
static TX: Ring<TX_LEN> = Ring::new();
/// Received bytes dropped because `RX` was full, or lost in hardware (data overrun), saturating.
static RX_DROPPED: AtomicU8 = AtomicU8::new(0);

/// Configure USART0 for [`BAUD`] 8N1 with the receive interrupt on.
pub fn init(usart: &USART0) {
    usart.ubrr0().write(|w| unsafe { w.bits(UBRR) });
    usart.ucsr0a().write(|w| w.u2x0().set_bit());
    usart
        .ucsr0c()
        .write(|w| w.umsel0().usart_async().upm0().disabled().usbs0().stop1().ucsz0().chr8());
    usart.ucsr0b().write(|w| w.rxcie0().set_bit().rxen0().set_bit().txen0().set_bit());
}

fn regs() -> &'static avr_device::atmega2560::usart0::RegisterBlock {
    // SAFETY: USART0 is owned by this module after `init`; the ISRs and the main loop touch
    // disjoint bits, and UCSR0B is modified only with interrupts off (see `kick_tx`).
    unsafe { &*USART0::ptr() }
}

/// Copy received bytes into `buf`; returns how many.
pub fn read(buf: &mut [u8]) -> usize {
    let mut n = 0;
    while n < buf.len() {
        match RX.pop() {
            Some(b) => {
                buf[n] = b;
                n += 1;
            }
            None => break,
        }
    }
    n
}

/// Free space in the transmit ring.
pub fn tx_free() -> usize {
    TX.free()
}

/// Queue as much of `data` as fits; returns how many bytes were queued.
pub fn write(data: &[u8]) -> usize {
    let mut n = 0;
    for &b in data {
        if !TX.push(b) {
            break;
        }
        n += 1;
    }
    if n > 0 {
        kick_tx();
    }
    n
}

/// Queue all of `data`, waiting for room (for short text output such as benchmark reports).
pub fn write_all(mut data: &[u8]) {
    while !data.is_empty() {
        let n = write(data);
        data = &data[n..];
    }
}

/// Wait until the transmit ring is empty (the last byte may still be in the shift register).
pub fn flush() {
    while !TX.is_empty() {}
}

/// Received bytes lost so far (saturates at 255).
pub fn rx_dropped() -> u8 {
    RX_DROPPED.load(Ordering::Relaxed)
}

fn note_drop() {
    let d = RX_DROPPED.load(Ordering::Relaxed);
    RX_DROPPED.store(d.saturating_add(1), Ordering::Relaxed);
}

/// Enable the data-register-empty interrupt; it sends until `TX` is empty.
fn kick_tx() {
    crate::critical::free(|_| {
        regs().ucsr0b().modify(|_, w| w.udrie0().set_bit());
    });
}

#[avr_device::interrupt(atmega2560)]
fn USART0_RX() {
    crate::idle::woke();
    let u = regs();
    let overrun = u.ucsr0a().read().dor0().bit_is_set();
    let byte = u.udr0().read().bits();
    if overrun {
        note_drop();
    }
    if !RX.push(byte) {
        note_drop();
    }
    // Half full (11 ms of line time left): drain it now rather than at the next step.
    if RX.len() >= RX_LEN / 2 {
        crate::idle::work_arrived();
    }
}

#[avr_device::interrupt(atmega2560)]
fn USART0_UDRE() {
    crate::idle::woke();
    let u = regs();
    match TX.pop() {
        Some(b) => {
            u.udr0().write(|w| unsafe { w.bits(b) });
        }
        None => {
            u.ucsr0b().modify(|_, w| w.udrie0().clear_bit());
        }
    }
}
