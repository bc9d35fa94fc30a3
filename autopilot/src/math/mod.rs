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
    fn wrap() {
        assert!((wrap_pi(3.0 * core::f32::consts::PI) - core::f32::consts::PI).abs() < 1e-5);
    }
}
