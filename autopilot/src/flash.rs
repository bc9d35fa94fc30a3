//! Constants that stay in flash on the AVR instead of being copied to its 8 KB of SRAM.
//!
//! On the ATmega2560 every `static` and every constant table lands in `.data`, which the start-up
//! code copies from flash to SRAM: the parameter table and its names alone took 2.7 KB of the
//! 8 KB. A `static` placed in `.progmem.data` stays in flash, but ordinary loads (`ld`) read the
//! *data* address space, so such a value must be read with `lpm`. [`Flash<T>`] makes that the
//! only way in: its content is private and [`Flash::get`] copies it out (with `lpm` on AVR,
//! a plain copy elsewhere); [`FlashTable::get`] does the same for one row of a table. Neither
//! is `Copy` or `Clone`: a copy of the wrapper would be an ordinary load. Declare flash data as
//!
//! ```
//! use pacflyer_autopilot::flash::Flash;
//! #[cfg_attr(target_arch = "avr", link_section = ".progmem.data")]
//! static GAINS: [Flash<f32>; 2] = [Flash::new(1.5), Flash::new(0.25)];
//! assert_eq!(GAINS[1].get(), 0.25);
//! ```
//!
//! Without the `link_section` a `Flash` is just a copy in RAM (fine on the host; on AVR it then
//! still works but saves nothing). `lpm` with the 16-bit Z pointer reaches the first 64 KB of
//! flash, where avr-libc's linker script puts `.progmem*` (right after the vectors).
//! [`Name16`] stores a short string inline, so a table of names can live in flash too.

/// A `T` that may live in flash: read it with [`get`](Flash::get), never by reference.
#[repr(transparent)]
pub struct Flash<T: Copy>(T);

// SAFETY: immutable data; `get` only copies it.
unsafe impl<T: Copy> Sync for Flash<T> {}

impl<T: Copy> Flash<T> {
    pub const fn new(value: T) -> Self {
        Flash(value)
    }

    /// A copy of the value (from flash on AVR).
    #[inline]
    pub fn get(&self) -> T {
        // SAFETY: `self.0` is a valid `T`, in flash if placed there.
        unsafe { read(&self.0) }
    }
}

/// A table of `N` rows that may live in flash: rows are read one at a time with
/// [`get`](FlashTable::get), never by reference. For a `link_section` static, as [`Flash`].
#[repr(transparent)]
pub struct FlashTable<T: Copy, const N: usize>([T; N]);

// SAFETY: immutable data; `get` only copies a row.
unsafe impl<T: Copy, const N: usize> Sync for FlashTable<T, N> {}

impl<T: Copy, const N: usize> FlashTable<T, N> {
    pub const fn new(rows: [T; N]) -> Self {
        FlashTable(rows)
    }

    pub const fn len(&self) -> usize {
        N
    }

    pub const fn is_empty(&self) -> bool {
        N == 0
    }

    /// A copy of row `i` (from flash on AVR), `None` past the end.
    #[inline]
    pub fn get(&self, i: usize) -> Option<T> {
        // SAFETY: a valid row of this table.
        self.0.get(i).map(|row| unsafe { read(row) })
    }

    /// Copies of the rows in order.
    pub fn iter(&self) -> impl Iterator<Item = T> + '_ {
        (0..N).filter_map(move |i| self.get(i))
    }
}

/// Copy a `T` from `src`: with `lpm` on AVR (flash), a plain read elsewhere.
///
/// # Safety
/// `src` points to a valid `T`; on AVR in the first 64 KB of program memory or, for data not
/// placed in `.progmem*`, wherever (then `lpm` would read the wrong bytes: so only `Flash` and
/// `FlashTable` call this, and their doc says to place them in flash).
#[inline]
unsafe fn read<T: Copy>(src: *const T) -> T {
    #[cfg(target_arch = "avr")]
    {
        let mut out = core::mem::MaybeUninit::<T>::uninit();
        let dst = out.as_mut_ptr().cast::<u8>();
        let base = src.cast::<u8>() as u16;
        for i in 0..core::mem::size_of::<T>() as u16 {
            let byte: u8;
            // SAFETY: `base + i` is a byte of the value in program memory; `lpm` only reads.
            unsafe {
                core::arch::asm!(
                    "lpm {b}, Z",
                    b = out(reg) byte,
                    in("Z") base.wrapping_add(i),
                    options(pure, readonly, nostack, preserves_flags)
                );
                dst.add(i as usize).write(byte);
            }
        }
        // SAFETY: every byte was copied from a valid `T` (`T: Copy`, no drop glue).
        unsafe { out.assume_init() }
    }
    #[cfg(not(target_arch = "avr"))]
    {
        // SAFETY: the caller's contract.
        unsafe { *src }
    }
}

/// A string of at most 16 bytes stored inline (MAVLink `param_id` length), so that it can sit
/// in a [`Flash`] table; `as_str` of a copy from [`Flash::get`] gives the text.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Name16 {
    bytes: [u8; 16],
    len: u8,
}

impl Name16 {
    /// `s` truncated to 16 bytes (at a character boundary).
    pub const fn new(s: &str) -> Self {
        let src = s.as_bytes();
        let mut len = if src.len() < 16 { src.len() } else { 16 };
        while len > 0 && len < src.len() && (src[len] & 0xC0) == 0x80 {
            len -= 1;
        }
        let mut bytes = [0u8; 16];
        let mut i = 0;
        while i < len {
            bytes[i] = src[i];
            i += 1;
        }
        Name16 { bytes, len: len as u8 }
    }

    pub fn as_str(&self) -> &str {
        // SAFETY: only `new` builds a `Name16` (the fields are private; a copy read from flash
        // is byte-exact), from a `&str` cut at a character boundary: valid UTF-8. Unchecked, so
        // that the AVR build does not link `from_utf8` and its 256-byte table into SRAM.
        unsafe { core::str::from_utf8_unchecked(self.as_bytes()) }
    }

    /// The name's bytes (no padding).
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len as usize]
    }

    /// The 16 bytes MAVLink puts in `param_id` (zero padded).
    pub fn wire(&self) -> [u8; 16] {
        self.bytes
    }
}

impl core::fmt::Debug for Name16 {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        core::fmt::Debug::fmt(self.as_str(), f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Row {
        name: Name16,
        min: f32,
        max: f32,
    }

    static ROWS: FlashTable<Row, 2> = FlashTable::new([
        Row { name: Name16::new("Q_A_RAT_RLL_P"), min: 0.0, max: 2.0 },
        Row { name: Name16::new("A_NAME_LONGER_THAN_16"), min: -1.0, max: 1.0 },
    ]);
    static ONE: Flash<f32> = Flash::new(0.25);

    #[test]
    fn get_copies_the_value() {
        let r = ROWS.get(0).unwrap();
        assert_eq!(r.name.as_str(), "Q_A_RAT_RLL_P");
        assert_eq!((r.min, r.max), (0.0, 2.0));
        assert!(ROWS.get(2).is_none());
        assert_eq!(ROWS.len(), 2);
        assert_eq!(ROWS.iter().map(|r| r.max).sum::<f32>(), 3.0);
        assert_eq!(ONE.get(), 0.25);
    }

    #[test]
    fn names_are_cut_at_16_bytes_and_zero_padded() {
        let n = ROWS.get(1).unwrap().name;
        assert_eq!(n.as_str(), "A_NAME_LONGER_TH");
        let short = Name16::new("AB").wire();
        assert_eq!(&short[..3], b"AB\0");
        assert_eq!(Name16::new("ÄÖÜÄÖÜÄÖÜ").as_str(), "ÄÖÜÄÖÜÄÖ"); // 16 bytes, 8 characters
    }
}
