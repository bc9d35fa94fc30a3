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
    twi.twcr().write(|w| w.twen().set_bit());
}

/// Whether the TWI unit is there (its bit-rate register keeps what was written).
pub fn present() -> bool {
    twi().twbr().read().bits() == TWBR_400KHZ
}

/// What a bus step does.
#[derive(Clone, Copy)]
enum Step {
    /// A START or repeated START condition.
    Start,
    /// Receive a byte and acknowledge it.
    ReceiveAck,
    /// Send the byte in TWDR, or receive one without acknowledging it.
    Byte,
}

fn step(what: Step, expect: u8) -> Result<u8, TwiError> {
    let t = twi();
    // Writing TWINT clears it, which starts the step; TWEN keeps the unit on.
    t.twcr().write(|w| {
        let w = w.twint().set_bit().twen().set_bit();
        match what {
            Step::Start => w.twsta().set_bit(),
            Step::ReceiveAck => w.twea().set_bit(),
            Step::Byte => w,
        }
    });
    for _ in 0..SPIN_LIMIT {
        if t.twcr().read().twint().bit_is_set() {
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
    step(Step::Byte, expect).map(|_| ())
}

fn stop() {
    let t = twi();
    t.twcr().write(|w| w.twint().set_bit().twen().set_bit().twsto().set_bit());
    for _ in 0..SPIN_LIMIT {
        if t.twcr().read().twsto().bit_is_clear() {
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
        step(Step::Start, START)?;
        send(addr << 1, SLA_W_ACK)?;
        send(reg, DATA_W_ACK)?;
        send(value, DATA_W_ACK)
    })
}

/// Read `buf.len()` registers from `reg` on (the part's pointer auto-increments).
pub fn read_regs(addr: u8, reg: u8, buf: &mut [u8]) -> Result<(), TwiError> {
    with_stop(|| {
        step(Step::Start, START)?;
        send(addr << 1, SLA_W_ACK)?;
        send(reg, DATA_W_ACK)?;
        step(Step::Start, REP_START)?;
        send((addr << 1) | 1, SLA_R_ACK)?;
        let n = buf.len();
        for (i, b) in buf.iter_mut().enumerate() {
            *b = if i + 1 < n {
                step(Step::ReceiveAck, DATA_R_ACK)?
            } else {
                step(Step::Byte, DATA_R_NACK)?
            };
        }
        Ok(())
    })
}
