//! `atan2` and `exp` as short branch-free polynomials for the aerodynamic strip loop, and a
//! `sin_cos` for small angles.
//!
//! libm's versions cost 60-180 instructions a call and are opaque to the vectoriser; called
//! per wing strip per Runge-Kutta stage they were a third of the plant's time. These agree
//! with libm to a few units in the last place (see the tests): the strip loads they feed
//! match the reference implementation to rounding.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// tan(pi/8), where the argument is folded.
const TAN_PI_8: f64 = 0.414_213_562_373_095_03;

/// atan(t)/t as a polynomial in z = t^2 on 0 <= t <= tan(pi/8): least-squares fit on 20000
/// Chebyshev nodes (degree 9 in z), largest error of t * P(t^2) against atan 6.1e-16.
const ATAN_POLY: [f64; 10] = [
    0.999_999_999_999_998_6,
    -0.333_333_333_332_235_97,
    0.199_999_999_789_149_06,
    -0.142_857_126_925_146_77,
    0.111_110_497_571_423_58,
    -0.090_895_449_095_614_95,
    0.076_736_813_581_931_37,
    -0.065_068_149_194_722_41,
    0.050_273_236_064_681_12,
    -0.025_349_372_691_207_79,
];

/// x^2, x^4 and x^8, Estrin's scheme's powers.
#[inline(always)]
fn squares(x: f64) -> (f64, f64, f64) {
    let x2 = x * x;
    let x4 = x2 * x2;
    (x2, x4, x4 * x4)
}

/// c[0] + c[1] x + ... + c[7] x^7 by Estrin's scheme, given x^2 and x^4: the terms pair up
/// in independent multiply-adds, so the chain of dependent operations is three deep instead
/// of Horner's seven (the strip loop is bound by that latency, not by the operation count).
#[inline(always)]
fn estrin8(c: &[f64], x: f64, x2: f64, x4: f64) -> f64 {
    let p01 = c[0] + c[1] * x;
    let p23 = c[2] + c[3] * x;
    let p45 = c[4] + c[5] * x;
    let p67 = c[6] + c[7] * x;
    let p03 = p01 + p23 * x2;
    let p47 = p45 + p67 * x2;
    p03 + p47 * x4
}

/// c[0] + ... + c[9] x^9 by Estrin's scheme (see `estrin8`): four deep instead of nine.
#[inline(always)]
fn estrin10(c: &[f64; 10], x: f64) -> f64 {
    let (x2, x4, x8) = squares(x);
    let p89 = c[8] + c[9] * x;
    estrin8(c, x, x2, x4) + p89 * x8
}

/// c[0] + ... + c[12] x^12 by Estrin's scheme (see `estrin8`).
#[inline(always)]
fn estrin13(c: &[f64; 13], x: f64) -> f64 {
    let (x2, x4, x8) = squares(x);
    let p89 = c[8] + c[9] * x;
    let p1011 = c[10] + c[11] * x;
    let p811 = p89 + p1011 * x2;
    let p812 = p811 + c[12] * x4;
    estrin8(c, x, x2, x4) + p812 * x8
}

/// Four-quadrant arctangent of y/x in (-pi, pi]; 0 for (0, 0).
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ay > ax { (ax, ay) } else { (ay, ax) };
    // Above tan(pi/8) fold with atan(t) = pi/4 + atan((t-1)/(t+1)), t = lo/hi: one division.
    let folded = lo > TAN_PI_8 * hi;
    let num = if folded { lo - hi } else { lo };
    let den = if folded { lo + hi } else { hi };
    let u = if den > 0.0 { num / den } else { 0.0 };
    let z = u * u;
    let p = estrin10(&ATAN_POLY, z);
    let mut r = u * p + if folded { FRAC_PI_4 } else { 0.0 };
    if ay > ax {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 {
        -r
    } else {
        r
    }
}

/// Below this |x| `sin_cos` uses its Taylor polynomials (the last term left out is below
/// 1e-17 there).
const SIN_COS_POLY_MAX: f64 = 0.5;

/// (-1)^k / (2k+1)! and (-1)^k / (2k)! for k = 0..=8.
const SIN_TAYLOR: [f64; 9] = taylor_alternating(1);
const COS_TAYLOR: [f64; 9] = taylor_alternating(0);

const fn taylor_alternating(first_power: usize) -> [f64; 9] {
    let mut t = [0.0; 9];
    let mut k = 0;
    while k < 9 {
        let n = 2 * k + first_power;
        let mut f = 1.0;
        let mut i = 2;
        while i <= n {
            f *= i as f64;
            i += 1;
        }
        t[k] = if k % 2 == 0 { 1.0 / f } else { -1.0 / f };
        k += 1;
    }
    t
}

/// (sin x, cos x): Taylor polynomials for |x| <= 0.5 (the downwash angle, where libm's call
/// costs more than the series), libm beyond.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > SIN_COS_POLY_MAX {
        return x.sin_cos();
    }
    let z = x * x;
    let (mut s, mut c) = (SIN_TAYLOR[8], COS_TAYLOR[8]);
    for k in (0..8).rev() {
        s = s * z + SIN_TAYLOR[k];
        c = c * z + COS_TAYLOR[k];
    }
    (x * s, c)
}

/// (sin, cos) of the angle `turns` * 2 pi for 0 <= turns <= 1 (Box-Muller's angle): reduced
/// to the nearest quarter turn, where |x| <= pi/4 and the series are exact to rounding; within
/// a few units in the last place of libm.
#[inline]
pub fn sin_cos_turns(turns: f64) -> (f64, f64) {
    let t = 4.0 * turns.clamp(0.0, 1.0);
    // Truncation is a plain instruction; rounding is a library call on baseline x86-64.
    let q = (t + 0.5) as i64;
    let x = (t - q as f64) * FRAC_PI_2;
    let z = x * x;
    let (mut s, mut c) = (SIN_TAYLOR[8], COS_TAYLOR[8]);
    for k in (0..8).rev() {
        s = s * z + SIN_TAYLOR[k];
        c = c * z + COS_TAYLOR[k];
    }
    let s = x * s;
    match q & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Largest |x| passed to the exponential: e^708 is just below f64::MAX.
const EXP_LIMIT: f64 = 708.0;
/// 1.5 * 2^52: x + ROUND_MAGIC - ROUND_MAGIC is x rounded to the nearest integer.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
/// ln 2 split into a part exact in 32 bits and the remainder (Cody-Waite reduction).
const LN2_HI: f64 = 0.693_147_180_369_123_8;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;

/// 1/k! for k = 0..=12.
const INV_FACTORIAL: [f64; 13] = {
    let mut t = [1.0; 13];
    let mut k = 1;
    while k < 13 {
        t[k] = t[k - 1] / k as f64;
        k += 1;
    }
    t
};

/// e^x for |x| <= 708 (larger arguments are clamped): x = k ln 2 + r with |r| <= ln2 / 2,
/// e^r from its Taylor series to r^12 (truncation below 2e-16), times 2^k built in the
/// exponent bits.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    let x = x.clamp(-EXP_LIMIT, EXP_LIMIT);
    // Adding 1.5 * 2^52 rounds to an integer (no rounding instruction needed) and leaves k in
    // the low mantissa bits.
    let shifted = x * std::f64::consts::LOG2_E + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let e = estrin13(&INV_FACTORIAL, r);
    // |k| <= 1022 here, so 2^k is a normal number built from its exponent bits.
    let k_int = shifted.to_bits().wrapping_sub(ROUND_MAGIC.to_bits()) as i64;
    e * f64::from_bits(((k_int + 1023) as u64) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_matches_libm_over_the_circle() {
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let a = -PI + 2.0 * PI * (i as f64 + 0.37) / 200_000.0;
            for r in [1e-3, 1.0, 37.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 2e-15, "largest difference {worst:e}");
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert_eq!(atan2(0.0, -1.0), PI);
        assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
        assert_eq!(atan2(-1.0, 0.0), -FRAC_PI_2);
        assert!((atan2(1.0, 1.0) - FRAC_PI_4).abs() < 1e-16);
    }

    #[test]
    fn sin_cos_matches_libm() {
        let mut worst = 0.0f64;
        for i in 0..200_001 {
            let x = -0.6 + 1.2 * i as f64 / 200_000.0;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 3e-16, "largest difference {worst:e}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(2.0), 2.0f64.sin_cos());
    }

    #[test]
    fn sin_cos_turns_matches_libm() {
        let mut worst = 0.0f64;
        for i in 0..=400_000 {
            let u = i as f64 / 400_000.0;
            let (s, c) = sin_cos_turns(u);
            let (ls, lc) = (2.0 * PI * u).sin_cos();
            worst = worst.max((s - ls).abs()).max((c - lc).abs());
        }
        assert!(worst < 1e-15, "largest difference {worst:e}");
    }

    #[test]
    fn exp_matches_libm() {
        let mut worst = 0.0f64;
        for i in 0..400_001 {
            let x = -700.0 + 1400.0 * i as f64 / 400_000.0;
            worst = worst.max(((exp(x) - x.exp()) / x.exp()).abs());
        }
        for i in 0..100_001 {
            let x = -2.0 + 4.0 * i as f64 / 100_000.0;
            worst = worst.max(((exp(x) - x.exp()) / x.exp()).abs());
        }
        assert!(worst < 1e-15, "largest relative difference {worst:e}");
        assert_eq!(exp(0.0), 1.0);
        assert!(exp(1000.0).is_finite() && exp(-1000.0) >= 0.0);
    }
}
