//! Scalar math functions for the core: avr-libc's hand-written float routines on the AVR
//! (5-20x faster than the `libm` crate there, which computes its f32 kernels in f64: measured
//! in simavr with firmware/bench.py, e.g. sqrtf 491 vs 6887 cycles, sinf 1744 vs 36055), the
//! `libm` crate everywhere else. On AVR `double` is 32 bits, so the C functions take `f32`;
//! the firmware links avr-libc's libm.a.

#[cfg(target_arch = "avr")]
mod imp {
    extern "C" {
        fn sqrt(x: f32) -> f32;
        fn sin(x: f32) -> f32;
        fn cos(x: f32) -> f32;
        fn tan(x: f32) -> f32;
        fn asin(x: f32) -> f32;
        fn atan2(y: f32, x: f32) -> f32;
        fn pow(x: f32, y: f32) -> f32;
        fn round(x: f32) -> f32;
    }
    // SAFETY (all): pure functions of their arguments from avr-libc; no pointers, no state.
    #[inline]
    pub fn sqrtf(x: f32) -> f32 {
        unsafe { sqrt(x) }
    }
    #[inline]
    pub fn sinf(x: f32) -> f32 {
        unsafe { sin(x) }
    }
    #[inline]
    pub fn cosf(x: f32) -> f32 {
        unsafe { cos(x) }
    }
    #[inline]
    pub fn tanf(x: f32) -> f32 {
        unsafe { tan(x) }
    }
    #[inline]
    pub fn asinf(x: f32) -> f32 {
        unsafe { asin(x) }
    }
    #[inline]
    pub fn atan2f(y: f32, x: f32) -> f32 {
        unsafe { atan2(y, x) }
    }
    #[inline]
    pub fn powf(x: f32, y: f32) -> f32 {
        unsafe { pow(x, y) }
    }
    #[inline]
    pub fn roundf(x: f32) -> f32 {
        unsafe { round(x) }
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
}
