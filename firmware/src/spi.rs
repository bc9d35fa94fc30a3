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

// Port bits.
const PB0_MPU_CS: u8 = 1 << 0;
const PB1_SCK: u8 = 1 << 1;
const PB2_MOSI: u8 = 1 << 2;
const PG1_BARO_CS: u8 = 1 << 1;
const PF3_FLOW_CS: u8 = 1 << 3;
// SPCR / SPSR bits.
const SPE: u8 = 1 << 6;
const MSTR: u8 = 1 << 4;
const SPR1: u8 = 1 << 1;
const SPI2X: u8 = 1 << 0;
const SPIF: u8 = 1 << 7;
/// Polls of SPIF per byte: a byte is 16 us at 500 kHz (256 cycles); a poll is about 5 cycles.
const SPIN_LIMIT: u16 = 1000;

fn spi() -> &'static avr_device::atmega2560::spi::RegisterBlock {
    // SAFETY: SPI0 belongs to this module; callers serialise access (see the module doc).
    unsafe { &*SPI::ptr() }
}

/// Chip selects high (the MPU-6000's first: the MS5611 does not start on an APM2 otherwise, as
/// ArduPilot found), the optical-flow header's select high, SCK/MOSI outputs, master at 500 kHz.
pub fn init(portb: &PORTB, portg: &PORTG, portf: &PORTF, spi: &SPI) {
    portb.portb().modify(|r, w| unsafe { w.bits(r.bits() | PB0_MPU_CS) });
    portb.ddrb().modify(|r, w| unsafe { w.bits(r.bits() | PB0_MPU_CS | PB1_SCK | PB2_MOSI) });
    portg.portg().modify(|r, w| unsafe { w.bits(r.bits() | PG1_BARO_CS) });
    portg.ddrg().modify(|r, w| unsafe { w.bits(r.bits() | PG1_BARO_CS) });
    portf.portf().modify(|r, w| unsafe { w.bits(r.bits() | PF3_FLOW_CS) });
    portf.ddrf().modify(|r, w| unsafe { w.bits(r.bits() | PF3_FLOW_CS) });
    spi.spcr().write(|w| unsafe { w.bits(SPE | MSTR | SPR1) });
    spi.spsr().write(|w| unsafe { w.bits(SPI2X) });
}

/// Switch to 8 MHz (f/2) once the parts are set up.
pub fn set_fast() {
    spi().spcr().write(|w| unsafe { w.bits(SPE | MSTR) });
    spi().spsr().write(|w| unsafe { w.bits(SPI2X) });
}

/// Whether the SPI unit is there at all (its control register keeps what was written).
pub fn present() -> bool {
    spi().spcr().read().bits() & (SPE | MSTR) == SPE | MSTR
}

fn select(d: Device, on: bool) {
    // SAFETY: the chip-select bits belong to this module; interrupts are off or the caller is
    // the only bus user (see the module doc).
    unsafe {
        match d {
            Device::Mpu6000 => {
                let p = &*PORTB::ptr();
                p.portb().modify(|r, w| {
                    w.bits(if on { r.bits() & !PB0_MPU_CS } else { r.bits() | PB0_MPU_CS })
                });
            }
            Device::Ms5611 => {
                let p = &*PORTG::ptr();
                p.portg().modify(|r, w| {
                    w.bits(if on { r.bits() & !PG1_BARO_CS } else { r.bits() | PG1_BARO_CS })
                });
            }
        }
    }
}

/// Send `b`, return the byte clocked in.
fn transfer(b: u8) -> Result<u8, SpiTimeout> {
    let spi = spi();
    spi.spdr().write(|w| unsafe { w.bits(b) });
    for _ in 0..SPIN_LIMIT {
        if spi.spsr().read().bits() & SPIF != 0 {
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
