//! Texts kept in flash. On the AVR a `&str` constant is copied into SRAM at boot (`.data`):
//! the board's fault texts would cost about 0.4 KB of the 8 KB there. [`flash_str!`] puts a
//! text in `.progmem.data` as a [`FlashStr`], whose `Display` reads it byte by byte with
//! `lpm`; [`Hex`] writes a register value without `core::fmt`'s hex formatting tables.

use core::fmt::{self, Display, Write};
use pacflyer_autopilot::flash::FlashTable;

/// An ASCII text in flash; see [`flash_str!`].
pub struct FlashStr<const N: usize>(pub FlashTable<u8, N>);

impl<const N: usize> Display for FlashStr<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for b in self.0.iter() {
            f.write_char(char::from(b))?;
        }
        Ok(())
    }
}

/// The bytes of `s` as an array (for [`flash_str!`]; `N` must be `s.len()`).
pub const fn bytes<const N: usize>(s: &str) -> [u8; N] {
    let b = s.as_bytes();
    assert!(b.len() == N);
    let mut out = [0u8; N];
    let mut i = 0;
    while i < N {
        out[i] = b[i];
        i += 1;
    }
    out
}

/// `&'static FlashStr` of a string literal, kept in flash on the AVR.
#[macro_export]
macro_rules! flash_str {
    ($s:literal) => {{
        const S: &str = $s;
        #[cfg_attr(target_arch = "avr", link_section = ".progmem.data")]
        static T: $crate::ftext::FlashStr<{ S.len() }> = $crate::ftext::FlashStr(
            pacflyer_autopilot::flash::FlashTable::new($crate::ftext::bytes(S)),
        );
        &T
    }};
}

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
