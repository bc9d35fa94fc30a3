//! The ATmega2560's 4 KB EEPROM as the core's [`Storage`] (parameters and mission).
//!
//! Byte access through EEAR/EEDR/EECR (datasheet section 8.6). A write skips bytes that already
//! hold the value (each programmed byte costs about 3.4 ms and one of its ~100k erase cycles)
//! and waits for completion, so a `write` is durable when it returns, as [`Storage`] requires.
//! The wait blocks the main loop: a PARAM_SET goes through the core's storage journal and
//! changes 12-16 bytes, 41-54 ms.
//!
//! QEMU's mega2560 does not emulate the EEPROM (reads give 0, writes are lost): the core then
//! finds no valid parameter block and uses the defaults. simavr emulates it.

use avr_device::atmega2560::EEPROM;
use pacflyer_autopilot::storage::{Storage, StorageError};

/// EEPROM size of the ATmega2560.
pub const CAPACITY: usize = 4096;

pub struct Eeprom {
    regs: EEPROM,
}

impl Eeprom {
    pub fn new(regs: EEPROM) -> Self {
        Self { regs }
    }

    fn wait_ready(&self) {
        while self.regs.eecr().read().eepe().bit_is_set() {}
    }

    fn read_byte(&self, addr: u16) -> u8 {
        self.wait_ready();
        self.regs.eear().write(|w| unsafe { w.bits(addr) });
        self.regs.eecr().write(|w| w.eere().set_bit());
        self.regs.eedr().read().bits()
    }

    fn write_byte(&self, addr: u16, value: u8) {
        self.wait_ready();
        self.regs.eear().write(|w| unsafe { w.bits(addr) });
        self.regs.eedr().write(|w| unsafe { w.bits(value) });
        // EEPE must be set within 4 cycles of EEMPE, so no interrupt may come between them.
        // EEPM1:0 = 00: erase and write in one operation.
        crate::critical::free(|_| {
            self.regs.eecr().write(|w| w.eempe().set_bit());
            self.regs.eecr().write(|w| w.eempe().set_bit().eepe().set_bit());
        });
    }
}

fn range(offset: usize, len: usize) -> Result<core::ops::Range<u16>, StorageError> {
    let end = offset.checked_add(len).ok_or(StorageError::OutOfRange)?;
    if end > CAPACITY {
        return Err(StorageError::OutOfRange);
    }
    Ok(offset as u16..end as u16)
}

impl Storage for Eeprom {
    fn capacity(&self) -> usize {
        CAPACITY
    }

    fn read(&mut self, offset: usize, buf: &mut [u8]) -> Result<(), StorageError> {
        for (addr, b) in range(offset, buf.len())?.zip(buf.iter_mut()) {
            *b = self.read_byte(addr);
        }
        Ok(())
    }

    fn write(&mut self, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        for (addr, &b) in range(offset, data.len())?.zip(data.iter()) {
            if self.read_byte(addr) != b {
                self.write_byte(addr, b);
            }
        }
        self.wait_ready();
        Ok(())
    }
}
