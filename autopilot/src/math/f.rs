//! Scalar math functions for the core: avr-libc's hand-written float routines on the AVR
//! (5-20x faster than the `libm` crate there, which computes its f32 kernels in f64: measured
//! in simavr with firmware/bench.py, e.g. sqrtf 491 vs 6887 cycles, sinf 1744 vs 36055), the
//! `libm` crate everywhere else. On AVR `double` is 32 bits, so the C functions take `f32`;
//! the firmware links avr-libc's libm.a.

#[cfg(target_arch = "avr")]
mod imp {
    /// Each `name = c_name(args)`: the C function `c_name` of f32 arguments, declared, and
    /// `name` calling it.
    macro_rules! avr_libc {
        ($($name:ident = $c:ident($($arg:ident),+);)*) => {
            extern "C" {
                $(fn $c($($arg: f32),+) -> f32;)*
            }
            $(
                #[inline]
                pub fn $name($($arg: f32),+) -> f32 {
                    // SAFETY: a pure function of its arguments from avr-libc; no pointers, no
                    // state.
                    unsafe { $c($($arg),+) }
                }
            )*
        };
    }
    avr_libc! {
        sqrtf = sqrt(x);
        sinf = sin(x);
        cosf = cos(x);
        tanf = tan(x);
        asinf = asin(x);
        atan2f = atan2(y, x);
        powf = pow(x, y);
        roundf = round(x);
    }
    #[inline]
    pub fn sincosf(x: f32) -> (f32, f32) {
        (sinf(x), cosf(x))
    }
}

#[cfg(not(target_arch = "avr"))]
mod imp {
    pub use libm::{asinf, atan2f, cosf, powf, roundf, sincosf, sinf, sqrtf, tanf};
}

pub use imp::*;

/// sin and cos of an angle within +-90 deg, such as half a roll or pitch angle in a
/// quaternion: there the cosine is not negative and follows from the sine, a square root (491
/// cycles on the AVR) in place of `cos` (1744). Outside that range the cosine's sign is wrong.
#[inline]
pub fn sincos_within_quarter_turn(x: f32) -> (f32, f32) {
    debug_assert!(x.abs() <= core::f32::consts::FRAC_PI_2 + 1e-3, "{x} rad");
    let s = sinf(x);
    (s, sqrtf((1.0 - s * s).max(0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_functions_agree_with_std() {
        assert!((sqrtf(2.0) - core::f32::consts::SQRT_2).abs() < 1e-7);
        let (s, c) = sincosf(0.5);
        assert!((s - sinf(0.5)).abs() < 1e-7 && (c - cosf(0.5)).abs() < 1e-7);
        assert!((atan2f(1.0, 1.0) - core::f32::consts::FRAC_PI_4).abs() < 1e-7);
        assert_eq!(roundf(2.5), 3.0);
    }

    #[test]
    fn the_quarter_turn_cosine_is_the_cosine() {
        for i in -100..=100 {
            let x = i as f32 * (core::f32::consts::FRAC_PI_2 / 100.0);
            let (s, c) = sincos_within_quarter_turn(x);
            assert_eq!(s, sinf(x));
            // Rounding of 1 - s^2, which grows as the cosine goes to 0.
            let tol = if x.abs() < 1.5 { 1e-6 } else { 1e-3 };
            assert!((c - cosf(x)).abs() < tol, "{x}: {c} vs {}", cosf(x));
        }
    }
}
