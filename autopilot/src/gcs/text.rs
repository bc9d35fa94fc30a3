//! STATUSTEXT: a fixed 50-character text and the small ring that fans texts out to every link.

use crate::flash::FlashStr;
use core::fmt::Write;

/// STATUSTEXT `text` length.
pub const TEXT_LEN: usize = 50;

/// A text of at most 50 bytes (longer input is truncated at a character boundary).
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Text {
    bytes: [u8; TEXT_LEN],
    len: u8,
}

impl core::fmt::Debug for Text {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        core::fmt::Debug::fmt(self.as_str(), f)
    }
}

impl Text {
    pub const fn empty() -> Self {
        Text { bytes: [0; TEXT_LEN], len: 0 }
    }

    pub fn new(s: &str) -> Self {
        let mut t = Text::empty();
        let _ = t.write_str(s);
        t
    }

    /// A text kept in flash, truncated.
    pub fn from_flash(s: FlashStr) -> Self {
        let mut t = Text::empty();
        t.push_flash(s);
        t
    }

    /// Appends what fits of `s`, copied straight from flash (no `core::fmt` on the way).
    pub fn push_flash(&mut self, s: FlashStr) {
        let at = self.len as usize;
        // ASCII (a `FlashStr` is), so any cut is at a character boundary.
        self.len += s.copy_to(0, &mut self.bytes[at..]) as u8;
    }

    /// Appends one ASCII byte if it fits (digits written without `core::fmt`).
    pub fn push_ascii(&mut self, b: u8) {
        if b.is_ascii() && (self.len as usize) < TEXT_LEN {
            self.bytes[self.len as usize] = b;
            self.len += 1;
        }
    }

    /// The `Display` of `value`, truncated.
    pub fn display(value: &dyn core::fmt::Display) -> Self {
        let mut t = Text::empty();
        let _ = write!(t, "{value}");
        t
    }

    pub fn as_str(&self) -> &str {
        // SAFETY: the fields are private and `write_str` copies in only whole UTF-8 characters.
        // Unchecked: `from_utf8` would put its 256-byte table into the AVR's SRAM.
        unsafe { core::str::from_utf8_unchecked(&self.bytes[..self.len as usize]) }
    }

    /// The wire form: zero-padded to 50 bytes.
    pub fn wire(&self) -> [u8; TEXT_LEN] {
        self.bytes
    }
}

impl Write for Text {
    /// Appends what fits; never fails (truncation is the documented behaviour).
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for c in s.chars() {
            let mut tmp = [0u8; 4];
            let enc = c.encode_utf8(&mut tmp).as_bytes();
            let at = self.len as usize;
            if at + enc.len() > TEXT_LEN {
                break;
            }
            self.bytes[at..at + enc.len()].copy_from_slice(enc);
            self.len += enc.len() as u8;
        }
        Ok(())
    }
}

/// Texts waiting to go out on every link. On the AVR 4 entries cost 212 bytes of SRAM.
pub const TEXT_RING_LEN: usize = 4;

/// A broadcast ring: each link reads with its own cursor; a link that falls more than
/// [`TEXT_RING_LEN`] texts behind skips the oldest.
pub struct TextRing {
    items: [(u8, Text); TEXT_RING_LEN],
    /// Number of texts ever pushed (wrapping); the cursor of a link is such a count.
    written: u16,
}

impl Default for TextRing {
    fn default() -> Self {
        Self::new()
    }
}

impl TextRing {
    pub const fn new() -> Self {
        TextRing { items: [(0, Text::empty()); TEXT_RING_LEN], written: 0 }
    }

    pub fn push(&mut self, severity: u8, text: Text) {
        self.items[self.written as usize % TEXT_RING_LEN] = (severity, text);
        self.written = self.written.wrapping_add(1);
    }

    /// The cursor a new reader starts at (sees only texts pushed from now on).
    pub fn head(&self) -> u16 {
        self.written
    }

    /// The text at `*cursor`, advancing it; `None` when the reader is up to date.
    pub fn read(&self, cursor: &mut u16) -> Option<(u8, Text)> {
        let behind = self.written.wrapping_sub(*cursor);
        if behind == 0 {
            return None;
        }
        if behind as usize > TEXT_RING_LEN {
            *cursor = self.written.wrapping_sub(TEXT_RING_LEN as u16);
        }
        let item = self.items[*cursor as usize % TEXT_RING_LEN];
        *cursor = cursor.wrapping_add(1);
        Some(item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncates_at_50_on_char_boundary() {
        let long = "é".repeat(40); // 80 bytes
        let t = Text::new(&long);
        assert_eq!(t.as_str().len(), 50);
        assert_eq!(Text::new("PreArm: GPS").as_str(), "PreArm: GPS");
    }

    #[test]
    fn flash_texts_are_copied_and_truncated_at_50() {
        use crate::flash_str;
        let mut t = Text::new("Q_A_RAT_RLL_P");
        t.push_flash(flash_str!(" out of range"));
        assert_eq!(t.as_str(), "Q_A_RAT_RLL_P out of range");
        let long = flash_str!("PreArm: Battery 1 below minimum arming voltage, and more");
        assert_eq!(Text::from_flash(long).as_str(), &long.to_string()[..50]);
        let mut full = Text::from_flash(long);
        full.push_flash(flash_str!("x"));
        assert_eq!(full.as_str().len(), 50);
    }

    #[test]
    fn ring_fans_out_and_skips_when_behind() {
        let mut r = TextRing::new();
        let (mut a, mut b) = (r.head(), r.head());
        r.push(6, Text::new("one"));
        assert_eq!(r.read(&mut a).unwrap().1.as_str(), "one");
        assert!(r.read(&mut a).is_none());
        for i in 0..6u8 {
            r.push(i, Text::new("x"));
        }
        // b is 7 behind: the oldest 3 are gone.
        let mut got = 0;
        while let Some((sev, _)) = r.read(&mut b) {
            assert!(sev >= 2 || got > 0);
            got += 1;
        }
        assert_eq!(got, TEXT_RING_LEN);
    }
}
