//! SPI0 master: the MPU-6000 (chip select PB0) and the MS5611 (chip select PG1), mode 0, MSB
//! first. 500 kHz while the parts are set up (ArduPilot's APM2 low speed), 8 MHz for samples.
//!
//! Every byte is waited for with a bound: no part answering (or QEMU, which has no SPI) gives
//! [`SpiTimeout`], never a hang. The bus is shared between the MPU-6000's data-ready interrupt
//! and the main loop's barometer reads, so main-loop transactions run with interrupts off
//! ([`transaction`]).

use avr_device::atmega2560::{PORTB, PORTF, PORTG, SPI};

/// The byte did not complete within the bound (no SPI hardware).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SpiTimeout;

impl core::fmt::Display for SpiTimeout {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("SPI transfer timed out")
    }
}

/// A device on the bus.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Device {
    Mpu6000,
    Ms5611,
}

/// Polls of SPIF per byte: a byte is 16 us at 500 kHz (256 cycles); a poll is about 5 cycles.
const SPIN_LIMIT: u16 = 1000;

fn spi() -> &'static avr_device::atmega2560::spi::RegisterBlock {
    // SAFETY: SPI0 belongs to this module; callers serialise access (see the module doc).
    unsafe { &*SPI::ptr() }
}

/// Chip selects high (the MPU-6000's first: the MS5611 does not start on an APM2 otherwise, as
/// ArduPilot found), the optical-flow header's select high, SCK/MOSI outputs, master at 500 kHz.
/// Pins: PB0 the MPU-6000's chip select, PB1 SCK, PB2 MOSI, PG1 the MS5611's chip select, PF3
/// the optical-flow header's chip select (firmware/BOARD.md).
pub fn init(portb: &PORTB, portg: &PORTG, portf: &PORTF, spi: &SPI) {
    portb.portb().modify(|_, w| w.pb0().set_bit());
    portb.ddrb().modify(|_, w| w.pb0().set_bit().pb1().set_bit().pb2().set_bit());
    portg.portg().modify(|_, w| w.pg1().set_bit());
    portg.ddrg().modify(|_, w| w.pg1().set_bit());
    portf.portf().modify(|_, w| w.pf3().set_bit());
    portf.ddrf().modify(|_, w| w.pf3().set_bit());
    // f/64 with SPI2X: 16 MHz / 32 = 500 kHz.
    spi.spcr().write(|w| w.spe().set_bit().mstr().set_bit().spr().fosc_64_32());
    spi.spsr().write(|w| w.spi2x().set_bit());
}

/// Switch to 8 MHz (f/2) once the parts are set up.
pub fn set_fast() {
    spi().spcr().write(|w| w.spe().set_bit().mstr().set_bit().spr().fosc_4_2());
    spi().spsr().write(|w| w.spi2x().set_bit());
}

/// Whether the SPI unit is there at all (its control register keeps what was written).
pub fn present() -> bool {
    let r = spi().spcr().read();
    r.spe().bit_is_set() && r.mstr().bit_is_set()
}

fn select(d: Device, on: bool) {
    // SAFETY: the chip-select bits belong to this module; interrupts are off or the caller is
    // the only bus user (see the module doc).
    unsafe {
        match d {
            // Active low.
            Device::Mpu6000 => {
                (*PORTB::ptr()).portb().modify(|_, w| w.pb0().bit(!on));
            }
            Device::Ms5611 => {
                (*PORTG::ptr()).portg().modify(|_, w| w.pg1().bit(!on));
            }
        }
    }
}

/// Send `b`, return the byte clocked in.
fn transfer(b: u8) -> Result<u8, SpiTimeout> {
    let spi = spi();
    spi.spdr().write(|w| unsafe { w.bits(b) });
    for _ in 0..SPIN_LIMIT {
        if spi.spsr().read().spif().bit_is_set() {
            return Ok(spi.spdr().read().bits());
        }
    }
    Err(SpiTimeout)
}

/// Select `d`, exchange `buf` in place (each byte sent is replaced by the byte received),
/// deselect. Call with interrupts off, or from the one interrupt that uses the bus.
pub fn exchange(d: Device, buf: &mut [u8]) -> Result<(), SpiTimeout> {
    select(d, true);
    let mut r = Ok(());
    for b in buf.iter_mut() {
        match transfer(*b) {
            Ok(x) => *b = x,
            Err(e) => {
                r = Err(e);
                break;
            }
        }
    }
    select(d, false);
    r
}

/// [`exchange`] from the main loop: with interrupts off, so that the MPU-6000's data-ready
/// interrupt does not start its own transfer in the middle.
pub fn transaction(d: Device, buf: &mut [u8]) -> Result<(), SpiTimeout> {
    crate::critical::free(|_| exchange(d, buf))
}
