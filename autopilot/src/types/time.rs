//! The core's clock: microseconds since boot, supplied by the shell.
//!
//! `u64` on purpose: it never wraps in practice, so every comparison is a plain `<`, and the
//! AVR cost of a 64-bit add or compare (a few dozen cycles) is negligible at 100 Hz. Divisions
//! of `u64` are expensive on AVR: convert differences to `f32` seconds instead.

/// An instant on the core's clock, in microseconds since boot. Must be monotonic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Micros(pub u64);

impl Micros {
    pub const ZERO: Micros = Micros(0);

    /// Time elapsed since `earlier`, saturating at zero if `earlier` is in the future.
    #[inline]
    pub fn since(self, earlier: Micros) -> u64 {
        self.0.saturating_sub(earlier.0)
    }

    /// Seconds elapsed since `earlier` as f32 (saturating at zero).
    #[inline]
    pub fn secs_since(self, earlier: Micros) -> f32 {
        self.since(earlier) as f32 * 1e-6
    }

    #[inline]
    pub fn plus_us(self, us: u64) -> Micros {
        Micros(self.0.saturating_add(us))
    }

    /// Milliseconds since boot, as MAVLink's `time_boot_ms` (wraps after 49 days, as on the wire).
    ///
    /// `(self.0 / 1000) as u32`, computed with 32-bit divisions only: on the AVR a `u64`
    /// division links compiler_builtins' 2.8 KB 64-bit divider and takes far longer.
    /// x / 1000 = (x / 8) / 125, and the division by 125 is a long division in 16-bit digits
    /// (each partial dividend is below 125 * 2^16, so each digit of the quotient fits 16 bits;
    /// the digits above the low 32 bits are the ones `as u32` drops).
    #[inline]
    pub fn as_boot_ms(self) -> u32 {
        let x = self.0 >> 3;
        let high = ((x >> 32) as u32) % 125;
        let mid = (high << 16) | ((x >> 16) as u32 & 0xFFFF);
        let low = ((mid % 125) << 16) | (x as u32 & 0xFFFF);
        ((mid / 125) << 16) | (low / 125)
    }
}

#[cfg(test)]
mod tests {
    use super::Micros;

    #[test]
    fn boot_ms_is_the_truncated_division() {
        let edges = [
            0,
            1,
            999,
            1000,
            1001,
            7_999,
            8_000,
            124_999,
            125_000,
            1 << 32,
            (1 << 32) * 1000 - 1,
            (1 << 32) * 1000,
            (1 << 35) + 12_345,
            u64::MAX - 1,
            u64::MAX,
        ];
        for x in edges {
            assert_eq!(Micros(x).as_boot_ms(), (x / 1000) as u32, "{x}");
        }
        // A deterministic spread over the whole range (xorshift).
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            for v in [x, x >> 20, x >> 40] {
                assert_eq!(Micros(v).as_boot_ms(), (v / 1000) as u32, "{v}");
            }
        }
    }
}
