//! The flash (and EEPROM) image of an AVR ELF file, as `avr-objcopy -O ihex` and then
//! `avrdude` would put it on the chip: every loadable segment's bytes at its load (physical)
//! address. simavr 1.6's own ELF reader takes only the sections named `.text` and `.data`,
//! which would drop the firmware's code after `.data` (`.text_high`, see avr6-lowdata.x).

use std::fmt;

/// The linker's address of the EEPROM in the ELF's unified address space.
const EEPROM_BASE: u32 = 0x0081_0000;
/// Above the EEPROM: fuses, lock bits, signature (not flashed by a bootloader).
const EEPROM_END: u32 = 0x0082_0000;
/// Data space (RAM) addresses start here; nothing there is flashed.
const DATA_BASE: u32 = 0x0080_0000;
/// ATmega2560 flash.
pub const FLASH_BYTES: usize = 256 * 1024;

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ElfError {
    NotElf32Avr,
    Truncated,
    /// A segment does not fit the 256 KB flash (or the 4 KB EEPROM).
    TooBig {
        addr: u32,
        len: u32,
    },
}

impl fmt::Display for ElfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ElfError::NotElf32Avr => f.write_str("not a 32-bit little-endian AVR ELF file"),
            ElfError::Truncated => f.write_str("truncated ELF file"),
            ElfError::TooBig { addr, len } => {
                write!(f, "segment of {len} bytes at {addr:#x} does not fit the ATmega2560")
            }
        }
    }
}

impl std::error::Error for ElfError {}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Flash from address 0 to the end of the last segment; gaps erased (0xFF).
    pub flash: Vec<u8>,
    /// EEPROM contents the ELF carries (`.eeprom`), if any.
    pub eeprom: Vec<u8>,
}

fn u16_at(b: &[u8], o: usize) -> Result<u16, ElfError> {
    b.get(o..o + 2).map(|x| u16::from_le_bytes([x[0], x[1]])).ok_or(ElfError::Truncated)
}

fn u32_at(b: &[u8], o: usize) -> Result<u32, ElfError> {
    b.get(o..o + 4).map(|x| u32::from_le_bytes([x[0], x[1], x[2], x[3]])).ok_or(ElfError::Truncated)
}

/// EM_AVR.
const MACHINE_AVR: u16 = 83;
const PT_LOAD: u32 = 1;

pub fn image(elf: &[u8]) -> Result<Image, ElfError> {
    if elf.len() < 52 || &elf[..4] != b"\x7fELF" || elf[4] != 1 || elf[5] != 1 {
        return Err(ElfError::NotElf32Avr);
    }
    if u16_at(elf, 18)? != MACHINE_AVR {
        return Err(ElfError::NotElf32Avr);
    }
    let phoff = u32_at(elf, 28)? as usize;
    let phentsize = u16_at(elf, 42)? as usize;
    let phnum = u16_at(elf, 44)? as usize;
    let mut flash = Vec::new();
    let mut eeprom = Vec::new();
    for i in 0..phnum {
        let h = phoff + i * phentsize;
        if u32_at(elf, h)? != PT_LOAD {
            continue;
        }
        let (off, paddr, filesz) =
            (u32_at(elf, h + 4)?, u32_at(elf, h + 12)?, u32_at(elf, h + 16)?);
        if filesz == 0 {
            continue;
        }
        let data = elf.get(off as usize..(off + filesz) as usize).ok_or(ElfError::Truncated)?;
        let (mem, at, cap) = if paddr < DATA_BASE {
            (&mut flash, paddr as usize, FLASH_BYTES)
        } else if (EEPROM_BASE..EEPROM_END).contains(&paddr) {
            (&mut eeprom, (paddr - EEPROM_BASE) as usize, crate::chip::EEPROM_BYTES)
        } else {
            continue;
        };
        let end = at + data.len();
        if end > cap {
            return Err(ElfError::TooBig { addr: paddr, len: filesz });
        }
        if mem.len() < end {
            mem.resize(end, 0xFF);
        }
        mem[at..end].copy_from_slice(data);
    }
    Ok(Image { flash, eeprom })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal ELF with the given (paddr, bytes) LOAD segments.
    fn elf(segments: &[(u32, &[u8])]) -> Vec<u8> {
        let mut f = vec![0u8; 52];
        f[..6].copy_from_slice(b"\x7fELF\x01\x01");
        f[18..20].copy_from_slice(&MACHINE_AVR.to_le_bytes());
        f[28..32].copy_from_slice(&52u32.to_le_bytes());
        f[42..44].copy_from_slice(&32u16.to_le_bytes());
        f[44..46].copy_from_slice(&(segments.len() as u16).to_le_bytes());
        let data_at = 52 + 32 * segments.len();
        let mut data = Vec::new();
        for (paddr, bytes) in segments {
            let mut h = [0u8; 32];
            h[0..4].copy_from_slice(&PT_LOAD.to_le_bytes());
            h[4..8].copy_from_slice(&((data_at + data.len()) as u32).to_le_bytes());
            h[12..16].copy_from_slice(&paddr.to_le_bytes());
            h[16..20].copy_from_slice(&(bytes.len() as u32).to_le_bytes());
            f.extend_from_slice(&h);
            data.extend_from_slice(bytes);
        }
        f.extend(data);
        f
    }

    #[test]
    fn segments_land_at_their_load_address_with_erased_gaps() {
        let e = elf(&[(0, &[1, 2]), (6, &[3]), (0x0080_0100, &[9; 4]), (EEPROM_BASE + 2, &[7])]);
        let img = image(&e).unwrap();
        assert_eq!(img.flash, vec![1, 2, 0xFF, 0xFF, 0xFF, 0xFF, 3]);
        assert_eq!(img.eeprom, vec![0xFF, 0xFF, 7]);
    }

    #[test]
    fn bad_files_are_refused() {
        assert_eq!(image(b"not an elf"), Err(ElfError::NotElf32Avr));
        let mut e = elf(&[(0, &[1])]);
        e[18] = 3; // x86
        assert_eq!(image(&e), Err(ElfError::NotElf32Avr));
        let e = elf(&[(0x3FFFF, &[1, 2])]);
        assert!(matches!(image(&e), Err(ElfError::TooBig { .. })));
        let mut e = elf(&[(0, &[1, 2, 3])]);
        e.truncate(e.len() - 1);
        assert_eq!(image(&e), Err(ElfError::Truncated));
    }
}
