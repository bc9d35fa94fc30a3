//! Unit quaternion attitude: Hamilton convention, `q` rotates body-frame (FRD) vectors into the
//! earth frame (NED). Euler angles are the thesis's ZYX Tait-Bryan roll, pitch, yaw (§2.3).

use super::f;

use super::vec3::Vec3;
use core::ops::Mul;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quat {
    pub w: f32,
    pub x: f32,
    pub y: f32,
    pub z: f32,
}

impl Default for Quat {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Quat {
    pub const IDENTITY: Quat = Quat { w: 1.0, x: 0.0, y: 0.0, z: 0.0 };

    pub const fn new(w: f32, x: f32, y: f32, z: f32) -> Self {
        Self { w, x, y, z }
    }

    /// From ZYX Euler angles (three `sin` and three square roots, about 7000 cycles on the
    /// AVR: outer-loop rate only there).
    pub fn from_euler(roll_rad: f32, pitch_rad: f32, yaw_rad: f32) -> Self {
        // Half of the yaw within +-180 deg is within a quarter turn.
        let half_yaw = f::sincos_within_quarter_turn(0.5 * super::wrap_pi(yaw_rad));
        Self::from_euler_half_yaw(roll_rad, pitch_rad, half_yaw)
    }

    /// [`from_euler`](Self::from_euler) with sin and cos of half the yaw given: a caller whose
    /// yaw changes less often than its roll and pitch keeps them (two `sin` and two square
    /// roots, about 4500 cycles on the AVR).
    pub fn from_euler_half_yaw(
        roll_rad: f32,
        pitch_rad: f32,
        half_yaw_sin_cos: (f32, f32),
    ) -> Self {
        // Roll and pitch within +-180 deg (two compares each when they are already), their
        // halves within a quarter turn.
        let (sr, cr) = f::sincos_within_quarter_turn(0.5 * super::wrap_pi(roll_rad));
        let (sp, cp) = f::sincos_within_quarter_turn(0.5 * super::wrap_pi(pitch_rad));
        let (sy, cy) = half_yaw_sin_cos;
        Quat::new(
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        )
    }

    /// Rotation of `angle_rad` about the unit `axis`.
    pub fn from_axis_angle(axis: Vec3, angle_rad: f32) -> Self {
        let (s, c) = f::sincosf(0.5 * angle_rad);
        Quat::new(c, axis.x * s, axis.y * s, axis.z * s)
    }

    /// (roll, pitch, yaw) in radians; yaw in (-pi, pi].
    pub fn to_euler(self) -> Vec3 {
        let Quat { w, x, y, z } = self;
        let roll = f::atan2f(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
        let sinp = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0);
        let pitch = f::asinf(sinp);
        let yaw = f::atan2f(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
        Vec3::new(roll, pitch, yaw)
    }

    /// The nose's direction over the ground (north, east), unit length: the direction of
    /// [`yaw`](Self::yaw) from the body x axis's horizontal part, with a square root where
    /// the yaw's sine and cosine would take two trig calls. North when the nose points
    /// straight up or down (no heading).
    pub fn heading_ne(self) -> [f32; 2] {
        let Quat { w, x, y, z } = self;
        let (n, e) = (1.0 - 2.0 * (y * y + z * z), 2.0 * (w * z + x * y));
        let len = f::sqrtf(n * n + e * e);
        if len > 1e-6 {
            [n / len, e / len]
        } else {
            [1.0, 0.0]
        }
    }

    /// Yaw alone (one atan2).
    pub fn yaw(self) -> f32 {
        let Quat { w, x, y, z } = self;
        f::atan2f(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    }

    #[inline]
    pub fn conj(self) -> Self {
        Quat::new(self.w, -self.x, -self.y, -self.z)
    }

    #[inline]
    pub fn vec(self) -> Vec3 {
        Vec3::new(self.x, self.y, self.z)
    }

    /// Body vector to earth frame (about 30 operations).
    pub fn rotate(self, v: Vec3) -> Vec3 {
        let u = self.vec();
        let t = u.cross(v) * 2.0;
        v + t * self.w + u.cross(t)
    }

    /// Earth vector to body frame.
    pub fn rotate_inv(self, v: Vec3) -> Vec3 {
        self.conj().rotate(v)
    }

    /// The earth "down" unit vector seen in the body frame (third row of the rotation matrix):
    /// what a level accelerometer's gravity direction should read (12 mul, 6 add).
    #[inline]
    pub fn earth_down_in_body(self) -> Vec3 {
        let Quat { w, x, y, z } = self;
        Vec3::new(2.0 * (x * z - w * y), 2.0 * (w * x + y * z), w * w - x * x - y * y + z * z)
    }

    /// `(rotate_inv(v), earth_down_in_body())` from one rotation matrix: 18 multiplications
    /// and 18 additions where the two separately take 36 and 30 (the attitude filter needs
    /// both every fast step). Equal to them for a unit quaternion.
    pub fn to_body_with_down(self, v: Vec3) -> (Vec3, Vec3) {
        let Quat { w, x, y, z } = self;
        let (x2, y2, z2) = (x + x, y + y, z + z);
        let (xx, yy, zz) = (x * x2, y * y2, z * z2);
        let (xy, xz, yz) = (x * y2, x * z2, y * z2);
        let (wx, wy, wz) = (w * x2, w * y2, w * z2);
        // Columns of the body-to-earth matrix R are the rows of R^T.
        let c0 = Vec3::new(1.0 - (yy + zz), xy + wz, xz - wy);
        let c1 = Vec3::new(xy - wz, 1.0 - (xx + zz), yz + wx);
        let down = Vec3::new(xz - wy, yz + wx, 1.0 - (xx + yy));
        let c2 = Vec3::new(xz + wy, yz - wx, down.z);
        (Vec3::new(c0.dot(v), c1.dot(v), c2.dot(v)), down)
    }

    /// The body z axis (down through the belly) in the earth frame (third matrix column).
    #[inline]
    pub fn body_z_in_earth(self) -> Vec3 {
        let Quat { w, x, y, z } = self;
        Vec3::new(2.0 * (x * z + w * y), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z)
    }

    /// Integrate a body angular rate over `dt_s` (first order: exact enough at 100 Hz for the
    /// rates a hovering aircraft sees; renormalised without a square root).
    pub fn integrate(self, rate_rad_s: Vec3, dt_s: f32) -> Self {
        self.integrate_unnormalized(rate_rad_s, dt_s).renormalized()
    }

    /// [`integrate`](Self::integrate) without the renormalisation: each step lengthens the
    /// quaternion by a factor 1 + |rate dt / 2|^2 (2.5e-5 at 1 rad/s and 100 Hz), so a caller
    /// that renormalises every few steps saves 9 of its 24 multiplications in the others.
    pub fn integrate_unnormalized(self, rate_rad_s: Vec3, dt_s: f32) -> Self {
        let h = super::mul_pow2(dt_s, -1);
        let (a, b, c) = (rate_rad_s.x * h, rate_rad_s.y * h, rate_rad_s.z * h);
        let Quat { w, x, y, z } = self;
        // self * (0, a, b, c): the Hamilton product with a pure quaternion (12 multiplications,
        // not 16).
        Quat::new(
            w - (x * a + y * b + z * c),
            x + (w * a + y * c - z * b),
            y + (w * b - x * c + z * a),
            z + (w * c + x * b - y * a),
        )
    }

    /// Normalise by one Newton step of 1/sqrt (no sqrt, no division): valid when the norm is
    /// already close to one, as after a small integration step.
    #[inline]
    pub fn renormalized(self) -> Self {
        let n2 = self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z;
        let k = 1.5 - super::mul_pow2(n2, -1);
        Quat::new(self.w * k, self.x * k, self.y * k, self.z * k)
    }

    /// Exact normalisation (one sqrt, one division).
    pub fn normalized(self) -> Self {
        let n = f::sqrtf(self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z);
        if n <= 0.0 || !n.is_finite() {
            return Quat::IDENTITY;
        }
        let k = 1.0 / n;
        Quat::new(self.w * k, self.x * k, self.y * k, self.z * k)
    }

    /// Small-angle rotation vector taking `self` to `target`, in the body frame of `self`:
    /// 2 * vec(self^-1 * target), sign chosen for the short way round (about 20 operations).
    pub fn error_to(self, target: Quat) -> Vec3 {
        self.half_error_to(target) * 2.0
    }

    /// Half of [`error_to`](Self::error_to): the vector part of self^-1 * target, short way
    /// round (a sign change, no multiplication: a caller with a gain folds the 2 into it).
    #[inline]
    pub fn half_error_to(self, target: Quat) -> Vec3 {
        let e = self.conj() * target;
        let v = e.vec();
        if e.w < 0.0 {
            -v
        } else {
            v
        }
    }
}

impl Mul for Quat {
    type Output = Quat;
    /// Hamilton product (16 mul, 12 add).
    fn mul(self, o: Quat) -> Quat {
        Quat::new(
            self.w * o.w - self.x * o.x - self.y * o.y - self.z * o.z,
            self.w * o.x + self.x * o.w + self.y * o.z - self.z * o.y,
            self.w * o.y - self.x * o.z + self.y * o.w + self.z * o.x,
            self.w * o.z + self.x * o.y - self.y * o.x + self.z * o.w,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::{FRAC_PI_2, PI};

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).norm() < tol
    }

    #[test]
    fn euler_round_trip() {
        let e = Vec3::new(0.3, -0.4, 2.5);
        assert!(close(Quat::from_euler(e.x, e.y, e.z).to_euler(), e, 1e-5));
    }

    #[test]
    fn angles_beyond_half_a_turn_give_the_same_rotation() {
        // The half angles' cosines come from their sines within a quarter turn: angles
        // outside +-180 deg are wrapped first (a vehicle on its back is at roll 180 + a bit).
        let by_rotations = |r: f32, p: f32, y: f32| {
            let axis =
                |x: f32, y: f32, z: f32, a: f32| Quat::from_axis_angle(Vec3::new(x, y, z), a);
            axis(0.0, 0.0, 1.0, y) * axis(0.0, 1.0, 0.0, p) * axis(1.0, 0.0, 0.0, r)
        };
        let v = Vec3::new(0.3, -1.2, 0.9);
        for (r, p, y) in
            [(3.3, 0.2, 7.0), (-3.5, 1.9, -4.0), (PI, FRAC_PI_2, -PI), (0.1, -0.2, 0.3)]
        {
            let q = Quat::from_euler(r, p, y);
            assert!(close(q.rotate(v), by_rotations(r, p, y).rotate(v), 1e-5), "{r} {p} {y}");
        }
    }

    #[test]
    fn the_heading_is_the_yaws_direction_at_any_roll_and_pitch() {
        for (roll, pitch, yaw) in
            [(0.0, 0.0, 0.0), (0.5, -0.3, 2.5), (-1.2, 1.3, -3.0), (3.0, 0.2, -1.0)]
        {
            let q = Quat::from_euler(roll, pitch, yaw);
            let [n, e] = q.heading_ne();
            let want = q.yaw();
            assert!(
                (n - f::cosf(want)).abs() < 1e-5 && (e - f::sinf(want)).abs() < 1e-5,
                "{roll} {pitch} {yaw}"
            );
            assert!((want - yaw).abs() < 1e-4, "{want} vs {yaw}");
        }
    }

    #[test]
    fn positive_pitch_points_nose_up() {
        let q = Quat::from_euler(0.0, 0.5, 0.0);
        let nose = q.rotate(Vec3::new(1.0, 0.0, 0.0));
        assert!(nose.z < -0.4, "nose should point up (negative down) {nose:?}");
        // Down vectors agree with the full rotation.
        let q = Quat::from_euler(0.2, -0.3, 1.0);
        assert!(close(q.earth_down_in_body(), q.rotate_inv(Vec3::new(0.0, 0.0, 1.0)), 1e-6));
        assert!(close(q.body_z_in_earth(), q.rotate(Vec3::new(0.0, 0.0, 1.0)), 1e-6));
        let v = Vec3::new(0.3, -1.2, 0.9);
        let (body, down) = q.to_body_with_down(v);
        assert!(close(body, q.rotate_inv(v), 1e-6) && close(down, q.earth_down_in_body(), 1e-6));
    }

    #[test]
    fn integrate_matches_axis_angle() {
        let mut q = Quat::IDENTITY;
        for _ in 0..100 {
            q = q.integrate(Vec3::new(0.0, 0.0, 1.0), 0.01);
        }
        assert!((q.yaw() - 1.0).abs() < 1e-3);
        // The same step as the full product with (0, rate dt / 2).
        let q0 = Quat::from_euler(0.3, -0.2, 1.1);
        let (w, dt) = (Vec3::new(0.7, -1.1, 0.4), 0.01);
        let full = q0 * Quat::new(0.0, w.x * 0.5 * dt, w.y * 0.5 * dt, w.z * 0.5 * dt);
        let want = Quat::new(q0.w + full.w, q0.x + full.x, q0.y + full.y, q0.z + full.z);
        let got = q0.integrate(w, dt);
        let k = 1.5 - 0.5 * (want.w * want.w + want.vec().norm_sq());
        assert!((got.w - want.w * k).abs() < 1e-6 && close(got.vec(), want.vec() * k, 1e-6));
        let r = Quat::from_euler(0.1, 0.2, 0.3);
        let t = Quat::from_euler(0.1, 0.25, 0.3);
        let e = r.error_to(t);
        assert!(e.y > 0.045 && e.y < 0.055 && e.x.abs() < 0.01);
    }
}
