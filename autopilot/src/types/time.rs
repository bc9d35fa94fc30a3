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
    #[inline]
    pub fn as_boot_ms(self) -> u32 {
        (self.0 / 1000) as u32
    }
}
