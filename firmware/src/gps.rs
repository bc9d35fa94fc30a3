//! The u-blox receiver on USART1, 38400 baud 8N1 (as ArduPilot on the APM2).
//!
//! Receive: the USART1 receive interrupt feeds each byte to the UBX decoder
//! (`pacflyer_drivers::ubx`), which keeps no frame buffer; a completed solution waits in the
//! decoder until the main loop takes it (`UbxDecoder::take_solution`, no second copy). Transmit: the configuration frames (kept in flash) go out from
//! the main loop, a byte whenever the data register is free, at boot and every 5 s until the
//! first solution arrives (the receiver may boot later than the ATmega2560, or have been set
//! to another rate). No transmit interrupt: USART1's vectors (36-38) would be misdelivered in
//! QEMU, where the receive one never fires because nothing is connected.

use crate::clock::Stamp;
use crate::critical;
use avr_device::atmega2560::USART1;
use core::cell::UnsafeCell;
use pacflyer_autopilot::flash::FlashTable;
use pacflyer_autopilot::sensors::GpsFix;
use pacflyer_autopilot::time::Micros;
use pacflyer_drivers::ubx::{self, UbxDecoder, UbxStats};

use crate::clock::CPU_HZ;

/// U2X1 (divisor 8): 16 MHz / (8 x 52) = 38462 baud, +0.16 %.
const UBRR: u16 = ((CPU_HZ + 4 * ubx::BAUD) / (8 * ubx::BAUD) - 1) as u16;
const _: () = assert!(UBRR == 51);
/// Resend the configuration this often while no solution has arrived.
const RECONFIGURE_US: u32 = 5_000_000;

#[cfg_attr(target_arch = "avr", link_section = ".progmem.data")]
static CONFIG: FlashTable<u8, { ubx::CONFIG_LEN }> = FlashTable::new(ubx::CONFIG);

struct RxCell(UnsafeCell<UbxDecoder>);
// SAFETY: the receive handler feeds the decoder; the main loop takes the solution and reads
// the statistics with interrupts off.
unsafe impl Sync for RxCell {}
static RX: RxCell = RxCell(UnsafeCell::new(UbxDecoder::new()));

/// The main loop's half: configuration transmit state.
pub struct Gps {
    /// Next byte of `CONFIG` to send; `CONFIG_LEN` when all is sent.
    tx_next: u16,
    sent_at: Option<Stamp>,
    /// A solution has arrived since boot: the receiver is configured.
    heard: bool,
}

fn regs() -> &'static avr_device::atmega2560::usart1::RegisterBlock {
    // SAFETY: USART1 belongs to this module: the handler reads UDR1, the main loop writes it.
    unsafe { &*USART1::ptr() }
}

impl Gps {
    pub fn init(usart: &USART1) -> Gps {
        usart.ubrr1().write(|w| unsafe { w.bits(UBRR) });
        usart.ucsr1a().write(|w| w.u2x1().set_bit());
        usart
            .ucsr1c()
            .write(|w| w.umsel1().usart_async().upm1().disabled().usbs1().stop1().ucsz1().chr8());
        usart.ucsr1b().write(|w| w.rxcie1().set_bit().rxen1().set_bit().txen1().set_bit());
        Gps { tx_next: 0, sent_at: None, heard: false }
    }

    /// Move configuration bytes to the UART while it has room; a new solution, if one came.
    pub fn poll(&mut self, now: Micros) -> Option<GpsFix> {
        let sol = critical::free(|_| {
            // SAFETY: interrupts are off; see `RxCell`.
            unsafe { (*RX.0.get()).take_solution() }
        });
        if sol.is_some() {
            self.heard = true;
        }
        let due = match self.sent_at {
            None => true,
            Some(t) => !self.heard && t.since(now) >= RECONFIGURE_US,
        };
        if due {
            self.tx_next = 0;
            self.sent_at = Some(Stamp::of(now));
        }
        let u = regs();
        while usize::from(self.tx_next) < ubx::CONFIG_LEN && u.ucsr1a().read().udre1().bit_is_set()
        {
            let b = CONFIG.get(usize::from(self.tx_next)).unwrap_or(0);
            u.udr1().write(|w| unsafe { w.bits(b) });
            self.tx_next += 1;
        }
        sol.map(|s| s.to_gps_fix())
    }

    /// What the decoder has seen.
    pub fn stats(&self) -> UbxStats {
        // SAFETY: interrupts are off; see `RxCell`.
        critical::free(|_| unsafe { (*RX.0.get()).stats() })
    }
}

#[avr_device::interrupt(atmega2560)]
fn USART1_RX() {
    crate::idle::woke();
    let b = regs().udr1().read().bits();
    // SAFETY: the only user of the decoder; interrupts are off in the handler.
    // The solution it may return stays in the decoder for `Gps::poll`.
    if unsafe { &mut *RX.0.get() }.push(b).is_some() {
        // Taken at once, so that the core's GPS time is the solution's arrival.
        crate::idle::work_arrived();
    }
}
