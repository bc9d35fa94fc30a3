//! Stack high-water mark: paint the free SRAM between the end of `.bss` and the stack at boot,
//! later find the lowest byte the stack overwrote. Nothing else uses that memory (no heap).

use core::ptr::{addr_of, read_volatile, write_volatile};

/// Last SRAM address of the ATmega2560 (RAMEND); the stack starts here and grows down.
const RAMEND: usize = 0x21FF;
const PAINT: u8 = 0xC5;
/// Bytes below the current stack pointer left unpainted (the painting code's own frame).
const MARGIN: usize = 16;

extern "C" {
    /// First free byte after `.data`/`.bss`/`.noinit`, from avr-libc's linker script.
    static __heap_start: u8;
}

fn heap_start() -> usize {
    // Only the address of the linker symbol is taken (no read).
    addr_of!(__heap_start) as usize
}

fn stack_pointer() -> usize {
    // SAFETY: SPL/SPH at data addresses 0x5D/0x5E are always readable.
    unsafe {
        let lo = read_volatile(0x5D as *const u8);
        let hi = read_volatile(0x5E as *const u8);
        usize::from(lo) | (usize::from(hi) << 8)
    }
}

/// Paint the free stack area. Call once, early in `main`.
pub fn paint() {
    let top = stack_pointer().saturating_sub(MARGIN);
    for addr in heap_start()..top {
        // SAFETY: [heap_start, SP - MARGIN) is unused SRAM: below the live stack, above .bss.
        unsafe { write_volatile(addr as *mut u8, PAINT) };
    }
}

/// Peak stack use in bytes since [`paint`] (the deepest overwritten byte; a call that wrote
/// the paint value itself would hide up to that byte, an underestimate of at most a few bytes).
pub fn peak_bytes() -> usize {
    let mut addr = heap_start();
    // SAFETY: reading SRAM between .bss and the stack.
    while addr < RAMEND && unsafe { read_volatile(addr as *const u8) } == PAINT {
        addr += 1;
    }
    RAMEND + 1 - addr
}

/// Free SRAM between the end of `.bss` and the stack's peak.
pub fn headroom_bytes() -> usize {
    RAMEND + 1 - heap_start() - peak_bytes()
}
