//! Texts for the board's STATUSTEXTs without SRAM and without `core::fmt`: the literals are the
//! core's `flash_str!` (kept in flash, read with `lpm`: `pacflyer_autopilot::flash`) copied
//! straight into a [`Text`], and [`push_hex`] writes a register value as digits.
//!
//! The parts' fault texts once went through `core::fmt` (`&dyn Display` inside `&dyn Display`)
//! and, in some builds, arrived as 50 bytes of the formatter's own stack frame instead of the
//! text (firmware README, Known problems); this path has no formatter at all.

use core::fmt::Write;
use pacflyer_autopilot::gcs::text::Text;

/// A part's fault, as words for the ground.
pub trait Describe {
    /// Append the description to `t` (truncated at the STATUSTEXT's 50 characters).
    fn describe(&self, t: &mut Text);
}

/// `v` as `0x` and two lower-case hex digits.
pub fn push_hex(t: &mut Text, v: u8) {
    let digit = |n: u8| if n < 10 { b'0' + n } else { b'a' + n - 10 };
    let s = [b'0', b'x', digit(v >> 4), digit(v & 0x0F)];
    // SAFETY: ASCII digits.
    let _ = t.write_str(unsafe { core::str::from_utf8_unchecked(&s) });
}
