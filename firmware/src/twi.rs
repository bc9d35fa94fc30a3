//! TWI (I2C) master, polled, 400 kHz: the HMC5883L. Every step is waited for with a bound, so a
//! missing part or bus (QEMU has no TWI) gives an error, never a hang.

use avr_device::atmega2560::TWI;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// Why a TWI transfer failed (`compass` words it for the ground station).
pub enum TwiError {
    /// A bus step did not complete (no TWI unit, or SCL held low).
    Timeout,
    /// The bus answered with an unexpected status (TWSR): no acknowledge from the address.
    Status(u8),
}

// TWCR bits.
const TWINT: u8 = 1 << 7;
const TWEA: u8 = 1 << 6;
const TWSTA: u8 = 1 << 5;
const TWSTO: u8 = 1 << 4;
const TWEN: u8 = 1 << 2;
// TWSR status codes (prescaler bits masked off), datasheet section 24.
const START: u8 = 0x08;
const REP_START: u8 = 0x10;
const SLA_W_ACK: u8 = 0x18;
const DATA_W_ACK: u8 = 0x28;
const SLA_R_ACK: u8 = 0x40;
const DATA_R_ACK: u8 = 0x50;
const DATA_R_NACK: u8 = 0x58;
/// 16 MHz / (16 + 2 x 12) = 400 kHz, prescaler 1.
const TWBR_400KHZ: u8 = 12;
/// Polls per step: a byte is 22.5 us at 400 kHz (360 cycles); a poll is about 6 cycles.
const SPIN_LIMIT: u16 = 1000;

fn twi() -> &'static avr_device::atmega2560::twi::RegisterBlock {
    // SAFETY: the TWI unit belongs to this module; only the main loop uses it.
    unsafe { &*TWI::ptr() }
}

pub fn init(twi: &TWI) {
    twi.twsr().write(|w| unsafe { w.bits(0) });
    twi.twbr().write(|w| unsafe { w.bits(TWBR_400KHZ) });
    twi.twcr().write(|w| unsafe { w.bits(TWEN) });
}

/// Whether the TWI unit is there (its bit-rate register keeps what was written).
pub fn present() -> bool {
    twi().twbr().read().bits() == TWBR_400KHZ
}

fn step(twcr: u8, expect: u8) -> Result<u8, TwiError> {
    let t = twi();
    t.twcr().write(|w| unsafe { w.bits(twcr | TWINT | TWEN) });
    for _ in 0..SPIN_LIMIT {
        if t.twcr().read().bits() & TWINT != 0 {
            let status = t.twsr().read().bits() & 0xF8;
            return if status == expect {
                Ok(t.twdr().read().bits())
            } else {
                Err(TwiError::Status(status))
            };
        }
    }
    Err(TwiError::Timeout)
}

fn send(b: u8, expect: u8) -> Result<(), TwiError> {
    twi().twdr().write(|w| unsafe { w.bits(b) });
    step(0, expect).map(|_| ())
}

fn stop() {
    let t = twi();
    t.twcr().write(|w| unsafe { w.bits(TWINT | TWEN | TWSTO) });
    for _ in 0..SPIN_LIMIT {
        if t.twcr().read().bits() & TWSTO == 0 {
            return;
        }
    }
}

fn with_stop<T>(f: impl FnOnce() -> Result<T, TwiError>) -> Result<T, TwiError> {
    let r = f();
    stop();
    r
}

/// Write `value` to register `reg` of the part at 7-bit address `addr`.
pub fn write_reg(addr: u8, reg: u8, value: u8) -> Result<(), TwiError> {
    with_stop(|| {
        step(TWSTA, START)?;
        send(addr << 1, SLA_W_ACK)?;
        send(reg, DATA_W_ACK)?;
        send(value, DATA_W_ACK)
    })
}

/// Read `buf.len()` registers from `reg` on (the part's pointer auto-increments).
pub fn read_regs(addr: u8, reg: u8, buf: &mut [u8]) -> Result<(), TwiError> {
    with_stop(|| {
        step(TWSTA, START)?;
        send(addr << 1, SLA_W_ACK)?;
        send(reg, DATA_W_ACK)?;
        step(TWSTA, REP_START)?;
        send((addr << 1) | 1, SLA_R_ACK)?;
        let n = buf.len();
        for (i, b) in buf.iter_mut().enumerate() {
            *b = if i + 1 < n { step(TWEA, DATA_R_ACK)? } else { step(0, DATA_R_NACK)? };
        }
        Ok(())
    })
}
