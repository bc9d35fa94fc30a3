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
//!
//! Texts: a string literal is a constant like any other, so every STATUSTEXT, refusal and
//! pre-arm text of the core would cost its length in SRAM. [`flash_str!`](crate::flash_str)
//! puts a literal in `.progmem.data` and gives a [`FlashStr`] (its address and length, 3 bytes
//! on the AVR), which is passed around like a `&'static str` and read out with `lpm`: by its
//! `Display`, [`FlashStr::copy_to`] or [`FlashStr::bytes`]. [`Decimal`] writes an integer
//! without `core::fmt`'s 200-byte digit table, which would land in SRAM too.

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
/// in a [`Flash`] table; `as_str` of a copy from [`Flash::get`] gives the text. Zero padded,
/// without a length byte (one byte per parameter in the flash table): a name has no NUL, so
/// it ends at the first zero.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Name16 {
    bytes: [u8; 16],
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
            assert!(src[i] != 0, "a name has no NUL");
            bytes[i] = src[i];
            i += 1;
        }
        Name16 { bytes }
    }

    /// Its length: up to the first zero.
    fn len(&self) -> usize {
        self.bytes.iter().position(|&b| b == 0).unwrap_or(16)
    }

    pub fn as_str(&self) -> &str {
        // SAFETY: only `new` builds a `Name16` (the fields are private; a copy read from flash
        // is byte-exact), from a `&str` cut at a character boundary: valid UTF-8. Unchecked, so
        // that the AVR build does not link `from_utf8` and its 256-byte table into SRAM.
        unsafe { core::str::from_utf8_unchecked(self.as_bytes()) }
    }

    /// The name's bytes (no padding).
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len()]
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

/// An ASCII text of at most 255 bytes that may live in flash: make one with
/// [`flash_str!`](crate::flash_str). Copy it like a `&'static str`; read it with its
/// `Display`, [`copy_to`](FlashStr::copy_to) or [`bytes`](FlashStr::bytes), never by
/// reference. On the host it is an ordinary static read with ordinary loads.
#[derive(Clone, Copy)]
pub struct FlashStr {
    // A raw pointer, not a reference: a reference would tell the compiler that it may load
    // through it with `ld`, which on the AVR reads the data space at that address.
    start: *const u8,
    len: u8,
}

// SAFETY: immutable static data; every read copies it.
unsafe impl Sync for FlashStr {}
// SAFETY: as above.
unsafe impl Send for FlashStr {}

impl FlashStr {
    /// The empty text.
    pub const EMPTY: FlashStr = FlashStr { start: core::ptr::null(), len: 0 };

    /// For [`flash_str!`](crate::flash_str) only.
    ///
    /// # Safety
    /// On the AVR `bytes` is a static in `.progmem.data` (below 64 KB of flash, where the
    /// linker script puts it). Panics (at compile time in a `const`) unless `bytes` is ASCII
    /// and at most 255 bytes long, so that every piece of it is valid UTF-8.
    #[doc(hidden)]
    pub const unsafe fn from_progmem(bytes: &'static [u8]) -> FlashStr {
        assert!(bytes.len() <= u8::MAX as usize, "flash text over 255 bytes");
        let mut i = 0;
        while i < bytes.len() {
            assert!(bytes[i] < 0x80, "flash text not ASCII");
            i += 1;
        }
        FlashStr { start: bytes.as_ptr(), len: bytes.len() as u8 }
    }

    pub const fn len(self) -> usize {
        self.len as usize
    }

    pub const fn is_empty(self) -> bool {
        self.len == 0
    }

    /// Byte `i` (from flash on AVR); `i < len()`.
    #[inline]
    fn byte(self, i: usize) -> u8 {
        debug_assert!(i < self.len());
        // SAFETY: `start + i` is a byte of the text (in flash on AVR: `from_progmem`).
        unsafe { read(self.start.add(i)) }
    }

    /// The text without its first `n` bytes (empty if `n >= len()`).
    pub fn skip(self, n: usize) -> FlashStr {
        if n >= self.len() {
            return FlashStr::EMPTY;
        }
        // SAFETY: `n < len`: still inside the text.
        FlashStr { start: unsafe { self.start.add(n) }, len: self.len - n as u8 }
    }

    /// Copies bytes `from..` into `out` as far as it reaches; returns how many were copied.
    pub fn copy_to(self, from: usize, out: &mut [u8]) -> usize {
        let n = self.len().saturating_sub(from).min(out.len());
        for (i, o) in out[..n].iter_mut().enumerate() {
            *o = self.byte(from + i);
        }
        n
    }

    /// The bytes in order (from flash on AVR).
    pub fn bytes(self) -> impl Iterator<Item = u8> {
        (0..self.len()).map(move |i| self.byte(i))
    }

    /// True if the text is `s`, byte for byte.
    pub fn eq_bytes(self, s: &[u8]) -> bool {
        s.len() == self.len() && self.bytes().zip(s).all(|(a, &b)| a == b)
    }
}

impl core::fmt::Display for FlashStr {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let mut buf = [0u8; 16];
        let mut at = 0;
        while at < self.len() {
            let n = self.copy_to(at, &mut buf);
            // SAFETY: ASCII (`from_progmem`), so any piece of it is UTF-8.
            f.write_str(unsafe { core::str::from_utf8_unchecked(&buf[..n]) })?;
            at += n;
        }
        Ok(())
    }
}

impl core::fmt::Debug for FlashStr {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use core::fmt::Write;
        f.write_char('"')?;
        core::fmt::Display::fmt(self, f)?;
        f.write_char('"')
    }
}

impl PartialEq for FlashStr {
    fn eq(&self, other: &FlashStr) -> bool {
        self.len == other.len && self.bytes().zip(other.bytes()).all(|(a, b)| a == b)
    }
}

impl Eq for FlashStr {}

impl PartialEq<&str> for FlashStr {
    fn eq(&self, other: &&str) -> bool {
        self.eq_bytes(other.as_bytes())
    }
}

/// A string literal as a [`FlashStr`] in `.progmem.data` (flash) on the AVR; a compile error
/// unless it is ASCII and at most 255 bytes. Usable in `const` and `static` initialisers.
///
/// ```
/// use pacflyer_autopilot::{flash::FlashStr, flash_str};
/// const HELLO: FlashStr = flash_str!("Hello");
/// assert_eq!(HELLO, "Hello");
/// assert_eq!(format!("{HELLO}, {}", flash_str!("world")), "Hello, world");
/// ```
#[macro_export]
macro_rules! flash_str {
    ($s:literal) => {{
        const BYTES: &[u8] = $s.as_bytes();
        #[cfg_attr(target_arch = "avr", link_section = ".progmem.data")]
        static TEXT: [u8; BYTES.len()] = $crate::flash::bytes_of(BYTES);
        // SAFETY: `TEXT` is in `.progmem.data` on the AVR; `from_progmem` checks the rest.
        const FLASH: $crate::flash::FlashStr =
            unsafe { $crate::flash::FlashStr::from_progmem(&TEXT) };
        FLASH
    }};
}

/// `src` as an array (for [`flash_str!`](crate::flash_str); `N` is `src.len()`).
#[doc(hidden)]
pub const fn bytes_of<const N: usize>(src: &[u8]) -> [u8; N] {
    assert!(src.len() == N);
    let mut out = [0u8; N];
    let mut i = 0;
    while i < N {
        out[i] = src[i];
        i += 1;
    }
    out
}

/// `Display` of an unsigned integer in decimal, digit by digit: `core::fmt`'s integer
/// formatting reads a 200-byte table of digit pairs, which the AVR build would keep in SRAM.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Decimal(pub u32);

impl Decimal {
    /// The ASCII digits: `digits[at..]` of the returned `(digits, at)` (for writers without
    /// `core::fmt`, such as the firmware's reports).
    pub fn digits(self) -> ([u8; 10], usize) {
        let mut digits = [0u8; 10];
        let mut at = digits.len();
        let mut v = self.0;
        loop {
            at -= 1;
            digits[at] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        (digits, at)
    }
}

impl core::fmt::Display for Decimal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let (digits, at) = self.digits();
        // SAFETY: ASCII digits.
        f.write_str(unsafe { core::str::from_utf8_unchecked(&digits[at..]) })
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

    const LONG: FlashStr = flash_str!("PreArm: Position estimate not ready");
    static IN_TABLE: FlashTable<(u8, FlashStr), 2> =
        FlashTable::new([(1, flash_str!("one")), (2, flash_str!(""))]);

    #[test]
    fn flash_texts_read_back_exactly() {
        assert_eq!(LONG.len(), 35);
        assert_eq!(LONG.to_string(), "PreArm: Position estimate not ready");
        assert_eq!(format!("{LONG:?}"), "\"PreArm: Position estimate not ready\"");
        assert_eq!(LONG.skip(8), "Position estimate not ready");
        assert!(LONG.skip(35).is_empty() && LONG.skip(99).is_empty());
        let mut buf = [0u8; 10];
        assert_eq!(LONG.copy_to(30, &mut buf), 5);
        assert_eq!(&buf[..5], b"ready");
        assert_eq!(LONG.copy_to(2, &mut buf), 10);
        assert_eq!(&buf, b"eArm: Posi");
        assert_eq!(LONG.bytes().count(), 35);
        assert!(LONG != flash_str!("PreArm: Position estimate not read"));
        assert_eq!(LONG, LONG.skip(0));
        assert_eq!(IN_TABLE.get(0).map(|r| r.1.to_string()).as_deref(), Some("one"));
        assert!(IN_TABLE.get(1).unwrap().1.is_empty());
        assert_eq!(FlashStr::EMPTY.to_string(), "");
    }

    #[test]
    fn decimal_writes_every_digit() {
        for v in [0, 7, 10, 99, 100, 3012, 65_535, 1_000_000, u32::MAX] {
            assert_eq!(Decimal(v).to_string(), v.to_string());
        }
    }
}
