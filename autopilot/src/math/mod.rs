//! Small fixed-size math: three-vectors, quaternions, scalar helpers. f32 only (the AVR has no
//! FPU and no reliable f64); every function states or implies its float-operation count.

pub mod f;
pub mod lowpass2;
pub mod quat;
pub mod vec3;

pub use quat::Quat;
pub use vec3::Vec3;

/// Standard gravity, m/s^2.
pub const GRAVITY_M_S2: f32 = 9.80665;
pub const DEG_TO_RAD: f32 = core::f32::consts::PI / 180.0;
pub const RAD_TO_DEG: f32 = 180.0 / core::f32::consts::PI;

/// Wrap an angle to (-pi, pi].
pub fn wrap_pi(a: f32) -> f32 {
    use core::f32::consts::PI;
    let mut a = a;
    while a > PI {
        a -= 2.0 * PI;
    }
    while a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// `x * 2^k`, bit for bit: when `x` and the result are normal numbers, by moving the
/// exponent field (an integer addition; a soft-float multiplication on the AVR is about 150
/// cycles), otherwise by the multiplication. `k` within -126..=127.
#[inline]
pub fn mul_pow2(x: f32, k: i32) -> f32 {
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32;
    if e > 0 && e < 255 && e + k > 0 && e + k < 255 {
        f32::from_bits(bits.wrapping_add((k << 23) as u32))
    } else {
        mul_pow2_by_multiplying(x, k)
    }
}

/// The other cases of [`mul_pow2`]. Out of line: inlined, the compiler evaluated the
/// multiplication on both paths and chose afterwards (a float multiplication is cheap on the
/// machines it models, a library call on the AVR), which saved nothing.
#[cold]
#[inline(never)]
fn mul_pow2_by_multiplying(x: f32, k: i32) -> f32 {
    x * f32::from_bits(((127 + k) as u32) << 23)
}

/// First-order low-pass coefficient for cutoff `hz` at step `dt_s` (0 disables filtering: 1).
pub fn lpf_alpha(hz: f32, dt_s: f32) -> f32 {
    if hz <= 0.0 {
        return 1.0;
    }
    dt_s / (dt_s + lpf_rc_s(hz))
}

/// Time constant RC = 1 / (2 pi f) of a first-order low-pass with cut-off `hz`; 0 (no
/// filtering) for `hz` <= 0.
#[inline]
pub fn lpf_rc_s(hz: f32) -> f32 {
    if hz <= 0.0 {
        0.0
    } else {
        core::f32::consts::FRAC_1_PI * 0.5 / hz
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mul_pow2_is_the_multiplication_bit_for_bit() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -3.5,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::MIN_POSITIVE * 0.25, // subnormal
            f32::MAX,
            -f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1.0e-37,
            3.0e38,
        ];
        let mut x = 1.0e-38f32;
        let mut values = specials.to_vec();
        while x < 1.0e38 {
            values.push(x);
            values.push(-x * 1.37);
            x *= 3.1;
        }
        for &v in &values {
            for k in [-126, -20, -3, -2, -1, 1, 2, 5, 127] {
                let want = v * f32::from_bits(((127 + k) as u32) << 23);
                assert_eq!(mul_pow2(v, k).to_bits(), want.to_bits(), "{v:e} * 2^{k}");
            }
        }
        assert!(mul_pow2(f32::NAN, -1).is_nan());
    }

    #[test]
    fn wrap() {
        assert!((wrap_pi(3.0 * core::f32::consts::PI) - core::f32::consts::PI).abs() < 1e-5);
    }
}
