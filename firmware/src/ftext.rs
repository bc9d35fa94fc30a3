//! Texts for the board's STATUSTEXTs without SRAM: the literals are the core's
//! `flash_str!` (kept in flash, read with `lpm`: `pacflyer_autopilot::flash`), and [`Hex`]
//! writes a register value without `core::fmt`'s hex formatting tables.

use core::fmt::{self, Display, Write};

/// A byte as `0x` and two lower-case hex digits.
pub struct Hex(pub u8);

impl Display for Hex {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let digit = |n: u8| char::from(if n < 10 { b'0' + n } else { b'a' + n - 10 });
        f.write_char('0')?;
        f.write_char('x')?;
        f.write_char(digit(self.0 >> 4))?;
        f.write_char(digit(self.0 & 0x0F))
    }
}
