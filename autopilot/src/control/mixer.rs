//! The hover mixer: the thesis's decoupling transformation A^-1 (eq. 3.2.3/3.2.4) from the
//! wanted upward thrust and body torques to the three rotor forces and the rear tilt, with
//! saturation handling, then the inverse linear actuator maps (thesis §3.1.1) to commands.
//!
//! Eq. 3.2.3 (small rear tilt alpha, rotors front-right CW, front-left and rear CCW from above):
//! ```text
//! Fz = F_fr + F_fl + F_r
//! tx = -L_s F_fr + L_s F_fl
//! ty =  L_f F_fr + L_f F_fl - L_b F_r
//! tz = -k_f F_fr + k_f F_fl + k_r F_r + L_b (F_r alpha)
//! ```
//! Solved in closed form (about 25 float operations, the divisions precomputed): the front sum
//! from the pitch balance, the front split from roll, the tilt from yaw.
//!
//! Beyond the thesis: eq. 3.2.3 takes cos(alpha) = 1, so at 15 deg of tilt the rear rotor's
//! vertical force is 3.4 % short (a 0.6 N m pitch error at full rear thrust, a 50 % relative
//! error at 1 N m: see the mixer-error scenario). [`mix`] therefore applies a second-order
//! tilt correction (thrust * (1 + a^2/2), angle * (1 - a^2/3): exact to O(a^4), five
//! multiplications, no trigonometry); [`inverse`] stays the thesis's A^-1 for comparison.
//!
//! Beyond the thesis, too: the front rotors tilted forward by beta (a transition holds
//! Q_TILT_MAX, then tilts on) lift by cos(beta) of their thrust, and their thrust difference
//! then yaws as well as rolls: the lateral arm L_s turns the forward part of the thrust into
//! yaw, and the drag torque, along the tilted axis, into roll. With D = F_fl - F_fr:
//! ```text
//! Fz = cos(beta) (F_fr + F_fl) + F_r
//! ty = L_f cos(beta) (F_fr + F_fl) - L_b F_r
//! tx = (L_s cos(beta) - k_f sin(beta)) D
//! tz = (k_f cos(beta) + L_s sin(beta)) D + k_r F_r + L_b (F_r alpha)
//! ```
//! (plant/src/rotor.rs `forces_and_torques` with the hubs in the CoG's plane). At 20 deg the
//! yaw of a difference is 7.7 times what the upright model gives (0.175 against 0.0226 N m
//! per N); unmodelled, the rear tilt learnt it only from the yaw rate, and a roll held with
//! the front pair could use all of the rear tilt's travel. [`FrontTilt`] keeps the factors
//! for the current angle; upright they are the thesis's to the bit.
//!
//! Saturation, attitude before thrust: every rotor force is affine in Fz for fixed torques, so
//! the feasible Fz is an interval; Fz is clamped into it (throttle limit flags). If the interval
//! is empty the torques themselves cannot be met: a wanted Fz above both bounds comes down
//! towards them by at most a tenth (the clipped rotors give the most torque between the
//! bounds), the rotors are clamped and the roll/pitch limit flags set. The flags feed the rate
//! and climb integrators (anti-windup).

use super::pid::Saturation;
use crate::math::{f, mul_pow2, Vec3, DEG_TO_RAD};
use crate::params::{ParamId as P, Params};
use crate::types::actuators::{
    ActuatorCommands, FRONT_LEFT_MOTOR, FRONT_RIGHT_MOTOR, REAR_MOTOR, REAR_TILT,
};

/// The front rotors' tilt from vertical (0 up) and the factors of the tilted model (module
/// docs) that depend on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontTilt {
    /// The angle the factors were made for, rad (0 up, pi/2 forward).
    angle_rad: f32,
    cos: f32,
    sin: f32,
    /// cos, at least 0.1 (84 deg): beyond, the front rotors hardly lift, and the hover weight
    /// is 0 there anyway.
    lift_cos: f32,
    inv_cos: f32,
    /// 1 / (L_s cos - k_f sin): the thrust difference per N m of roll.
    inv_roll_arm: f32,
    /// k_f cos + L_s sin: the yaw per N of thrust difference.
    yaw_per_diff_m: f32,
}

impl Default for FrontTilt {
    fn default() -> Self {
        FrontTilt {
            angle_rad: 0.0,
            cos: 1.0,
            sin: 0.0,
            lift_cos: 1.0,
            inv_cos: 1.0,
            inv_roll_arm: 0.0,
            yaw_per_diff_m: 0.0,
        }
    }
}

impl FrontTilt {
    /// Rotors up: the thesis's eq. 3.2.3.
    fn up(inv_l_s: f32, k_f: f32) -> Self {
        FrontTilt { inv_roll_arm: inv_l_s, yaw_per_diff_m: k_f, ..Default::default() }
    }

    /// At `angle_rad` from vertical (0..pi/2: sine and cosine both at least 0).
    fn tilted(l_s: f32, k_f: f32, angle_rad: f32) -> Self {
        let (sin, cos) = f::sincos_within_quarter_turn(angle_rad);
        let arm = l_s * cos - k_f * sin;
        let lift_cos = cos.max(0.1);
        FrontTilt {
            angle_rad,
            cos,
            sin,
            lift_cos,
            inv_cos: 1.0 / lift_cos,
            inv_roll_arm: 1.0 / arm.max(0.1 * l_s),
            yaw_per_diff_m: k_f * cos + l_s * sin,
        }
    }
}

/// Geometry and limits with the divisions done once (refreshed by the slow task), and the
/// front rotors' current tilt ([`MixerGeometry::set_front_tilt_rad`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MixerGeometry {
    pub l_f: f32,
    pub l_b: f32,
    pub l_s: f32,
    pub k_f: f32,
    pub k_r: f32,
    pub f_max_front: f32,
    pub f_max_rear: f32,
    pub alpha_max_rad: f32,
    inv_l_s: f32,
    inv_l_fb: f32,
    inv_l_b: f32,
    /// dF_front_each/dFz and dF_rear/dFz at fixed torques, and their reciprocals.
    slope_front: f32,
    slope_rear: f32,
    inv_slope_front: f32,
    inv_slope_rear: f32,
    // Inverse actuator maps: cmd = (y - B) * inv_A.
    fr_b: f32,
    fr_inv_a: f32,
    fl_b: f32,
    fl_inv_a: f32,
    rr_b: f32,
    rr_inv_a: f32,
    tilt_b_rad: f32,
    tilt_inv_a: f32,
    front: FrontTilt,
}

impl MixerGeometry {
    /// The rear rotor's share of the collective thrust at fixed torques, l_f / (l_f + l_b).
    pub fn rear_share(&self) -> f32 {
        self.slope_rear
    }

    /// Rear motor command that balances the pitch moment of one unit of command on each of
    /// the two front motors, rotors up: `2 L_f A_f = L_b A_r x`, A the thrust per unit
    /// command of the linear actuator maps (the front pair's mean).
    pub fn rear_balance_per_front(&self) -> f32 {
        let a_front_pair = 1.0 / self.fr_inv_a + 1.0 / self.fl_inv_a;
        a_front_pair * self.l_f * self.inv_l_b * self.rr_inv_a
    }

    /// The front rotors at `angle_rad` from vertical (0..pi/2). Its sine and cosine and the
    /// factors are worked out only when it changed: the tilt moves only while it slews, and
    /// on the wing it stays at pi/2 (about 2.2 k cycles a fast step on the AVR otherwise).
    pub fn set_front_tilt_rad(&mut self, angle_rad: f32) {
        if angle_rad != self.front.angle_rad {
            self.front = if angle_rad == 0.0 {
                FrontTilt::up(self.inv_l_s, self.k_f)
            } else {
                FrontTilt::tilted(self.l_s, self.k_f, angle_rad)
            };
        }
    }

    /// The cosine of the front rotors' tilt set last ([`Self::set_front_tilt_rad`]).
    pub fn front_tilt_cos(&self) -> f32 {
        self.front.cos
    }

    pub fn from_params(p: &Params) -> Self {
        let l_f = p.get(P::MIX_ARM_F);
        let l_b = p.get(P::MIX_ARM_B);
        let inv_l_fb = 1.0 / (l_f + l_b);
        let (l_s, k_f) = (p.get(P::MIX_ARM_S), p.get(P::MIX_K_F));
        MixerGeometry {
            l_f,
            l_b,
            l_s,
            k_f,
            k_r: p.get(P::MIX_K_R),
            f_max_front: p.get(P::MOT_F_MAX),
            f_max_rear: p.get(P::MOT_R_MAX),
            alpha_max_rad: p.get(P::TILT_R_MAX) * DEG_TO_RAD,
            inv_l_s: 1.0 / l_s,
            inv_l_fb,
            inv_l_b: 1.0 / l_b,
            slope_front: 0.5 * l_b * inv_l_fb,
            slope_rear: l_f * inv_l_fb,
            inv_slope_front: 2.0 * (l_f + l_b) / l_b,
            inv_slope_rear: (l_f + l_b) / l_f,
            fr_b: p.get(P::MOT_FR_B),
            fr_inv_a: 1.0 / p.get(P::MOT_FR_A),
            fl_b: p.get(P::MOT_FL_B),
            fl_inv_a: 1.0 / p.get(P::MOT_FL_A),
            rr_b: p.get(P::MOT_RR_B),
            rr_inv_a: 1.0 / p.get(P::MOT_RR_A),
            tilt_b_rad: p.get(P::TILT_R_B) * DEG_TO_RAD,
            // TILT_R_A may be negative (reversed servo) but not zero: 0 gives a centred servo.
            tilt_inv_a: {
                let a = p.get(P::TILT_R_A) * DEG_TO_RAD;
                if a.abs() > 1e-6 {
                    1.0 / a
                } else {
                    0.0
                }
            },
            front: FrontTilt::up(1.0 / l_s, k_f),
        }
    }
}

/// Rotor forces (N, along each rotor's axis) and the rear tilt (rad, the thesis's alpha).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RotorForces {
    pub front_right_n: f32,
    pub front_left_n: f32,
    pub rear_n: f32,
    pub rear_tilt_rad: f32,
}

/// What the mixer could not deliver, per axis (ArduPilot's `limit` flags).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MixerLimits {
    pub thrust: Saturation,
    pub roll: Saturation,
    pub pitch: Saturation,
    pub yaw: Saturation,
}

/// Eq. 3.2.3 with the front tilt (module docs): the thrust and torques the linear model
/// predicts for given rotor forces (its lift taken at 84 deg from there on: [`FrontTilt`]).
pub fn forward(g: &MixerGeometry, f: &RotorForces) -> (f32, Vec3) {
    let t = &g.front;
    let (sum, diff) = (f.front_right_n + f.front_left_n, f.front_left_n - f.front_right_n);
    let fz = t.lift_cos * sum + f.rear_n;
    let tx = (g.l_s * t.cos - g.k_f * t.sin) * diff;
    let ty = g.l_f * t.lift_cos * sum - g.l_b * f.rear_n;
    let tz = (g.k_f * t.cos + g.l_s * t.sin) * diff
        + g.k_r * f.rear_n
        + g.l_b * f.rear_n * f.rear_tilt_rad;
    (fz, Vec3::new(tx, ty, tz))
}

/// Eq. 3.2.4 without limits: the exact inverse of [`forward`].
pub fn inverse(g: &MixerGeometry, fz_n: f32, torque_nm: Vec3) -> RotorForces {
    // The front pair's lift, from the pitch balance; its thrust is that over cos.
    let front_lift = (torque_nm.y + g.l_b * fz_n) * g.inv_l_fb;
    let rear = fz_n - front_lift;
    let front = front_lift * g.front.inv_cos;
    let diff = torque_nm.x * g.front.inv_roll_arm;
    let fr = 0.5 * (front - diff);
    let fl = 0.5 * (front + diff);
    let alpha = tilt_rad(g, diff, rear, torque_nm.z);
    RotorForces { front_right_n: fr, front_left_n: fl, rear_n: rear, rear_tilt_rad: alpha }
}

/// The rear tilt that balances yaw (eq. 3.2.3's last row) with the front pair split by
/// `diff` = F_fl - F_fr and the rear force `rear_n`; 0 while the rear rotor is nearly off.
fn tilt_rad(g: &MixerGeometry, diff: f32, rear_n: f32, yaw_torque_nm: f32) -> f32 {
    let tilt_force = (yaw_torque_nm - g.front.yaw_per_diff_m * diff - g.k_r * rear_n) * g.inv_l_b;
    if rear_n > 0.1 {
        tilt_force / rear_n
    } else {
        0.0
    }
}

/// The share of the wanted thrust the mixer gives up when the torques are beyond authority
/// (as ArduCopter's throttle mix bounds its own trade). Tuned on the scenarios: the full trade
/// (any thrust down to the bound) lost 4.7-9.4 m of height in vtol-imu-noise's burst of IMU
/// noise (seeds 1-3; 2.4-3.2 m without it), 10 % loses 2.6-3.3 m.
const THRUST_FOR_ATTITUDE: f32 = 0.1;

/// A^-1 with the saturation policy of the module docs.
pub fn mix(g: &MixerGeometry, fz_n: f32, torque_nm: Vec3) -> (RotorForces, MixerLimits) {
    let mut lim = MixerLimits::default();
    // Each rotor force is affine in Fz at fixed torques: f = f0 + Fz / inv_slope, with f0 the
    // forces at Fz = 0. Computing f0 once and the forces from it costs six multiplications
    // where a second A^-1 would cost a dozen and a division.
    // Tilted, the front pair's thrust is its lift over cos (module docs): f0 and the slope
    // of the front rotors scale by 1 / cos, which is 1 to the bit with the rotors up.
    let t = &g.front;
    let diff = torque_nm.x * t.inv_roll_arm;
    let front0 = torque_nm.y * g.inv_l_fb;
    let (half_front, half_diff) = (mul_pow2(front0 * t.inv_cos, -1), mul_pow2(diff, -1));
    let (fr0, fl0, rear0) = (half_front - half_diff, half_front + half_diff, -front0);
    let (kf, kr) = (g.inv_slope_front * t.lift_cos, g.inv_slope_rear);
    // Feasible Fz interval from each rotor's [0, max] (multiplications only: the AVR divides
    // in about 550 cycles). Both slopes are positive, so of the front pair only the lower
    // rotor bounds it below and only the higher above: two products a side, not three.
    let (front_lo, front_hi) = (half_front - half_diff.abs(), half_front + half_diff.abs());
    let lo = (-front_lo * kf).max(-rear0 * kr);
    let hi = ((g.f_max_front - front_hi) * kf).min((g.f_max_rear - rear0) * kr);
    let mut fz = fz_n;
    let feasible = lo <= hi;
    if feasible {
        if fz > hi {
            fz = hi;
            lim.thrust.upper = true;
        } else if fz < lo {
            fz = lo;
            lim.thrust.lower = true;
        }
    } else if fz > lo {
        // No thrust meets the torques (`hi` < `lo`), and the wanted one is beyond both
        // bounds, as in a climb at full throttle: there every rotor clips at its maximum and no
        // torque is left. Down to `lo` the clipped rotors give the most torque there is; at
        // most THRUST_FOR_ATTITUDE of the wanted thrust is given for it.
        fz = lo.max(fz * (1.0 - THRUST_FOR_ATTITUDE));
    }
    let (sf, sr) = (fz * (g.slope_front * t.inv_cos), fz * g.slope_rear);
    let mut out = RotorForces {
        front_right_n: fr0 + sf,
        front_left_n: fl0 + sf,
        rear_n: rear0 + sr,
        rear_tilt_rad: 0.0,
    };
    if !feasible {
        // Torques beyond authority: clip the rotors, tell the roll and pitch loops.
        out.front_right_n = out.front_right_n.clamp(0.0, g.f_max_front);
        out.front_left_n = out.front_left_n.clamp(0.0, g.f_max_front);
        out.rear_n = out.rear_n.clamp(0.0, g.f_max_rear);
        lim.thrust = Saturation { upper: true, lower: true };
        set_dir(&mut lim.roll, torque_nm.x);
        set_dir(&mut lim.pitch, torque_nm.y);
    }
    // The yaw balance with the front pair's wanted difference (the roll torque's), as in
    // [`split`]; clipped front rotors do not change what the tilt must do for yaw.
    out.rear_tilt_rad = tilt_rad(g, diff, out.rear_n, torque_nm.z);
    // Second-order tilt correction: vertical rear force F_r and lateral F_r a0 delivered by a
    // thrust F_r (1 + a0^2/2) at the angle atan(a0) ~ a0 (1 - a0^2/3).
    // (The series is monotonic only for |a0| < 1 rad; beyond, the limit below applies anyway.)
    let a0 = out.rear_tilt_rad.clamp(-1.0, 1.0);
    let a2 = a0 * a0;
    out.rear_n = (out.rear_n * (1.0 + 0.5 * a2)).min(g.f_max_rear);
    out.rear_tilt_rad = a0 * (1.0 - a2 * (1.0 / 3.0));
    if out.rear_tilt_rad > g.alpha_max_rad {
        out.rear_tilt_rad = g.alpha_max_rad;
        lim.yaw.upper = true;
    } else if out.rear_tilt_rad < -g.alpha_max_rad {
        out.rear_tilt_rad = -g.alpha_max_rad;
        lim.yaw.lower = true;
    }
    (out, lim)
}

fn set_dir(s: &mut Saturation, wanted: f32) {
    if wanted > 0.0 {
        s.upper = true;
    } else {
        s.lower = true;
    }
}

/// The inverse linear maps (thesis §3.1.1): rotor forces and tilt to normalised commands in
/// the hover channels of `out` (the other channels are left as they are).
pub fn to_commands(g: &MixerGeometry, f: &RotorForces, out: &mut ActuatorCommands) {
    let c = &mut out.0;
    c[FRONT_RIGHT_MOTOR] = ((f.front_right_n - g.fr_b) * g.fr_inv_a).clamp(0.0, 1.0);
    c[FRONT_LEFT_MOTOR] = ((f.front_left_n - g.fl_b) * g.fl_inv_a).clamp(0.0, 1.0);
    c[REAR_MOTOR] = ((f.rear_n - g.rr_b) * g.rr_inv_a).clamp(0.0, 1.0);
    c[REAR_TILT] = ((f.rear_tilt_rad - g.tilt_b_rad) * g.tilt_inv_a).clamp(-1.0, 1.0);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom() -> MixerGeometry {
        MixerGeometry::from_params(&Params::defaults())
    }

    #[test]
    fn rear_balance_cancels_the_front_pairs_pitch_moment() {
        let p = Params::defaults();
        let g = geom();
        let x = g.rear_balance_per_front();
        // One unit more command on each front motor and x more on the rear: the thrust
        // increments of the linear maps leave no pitch moment.
        let f = RotorForces {
            front_right_n: p.get(P::MOT_FR_A),
            front_left_n: p.get(P::MOT_FL_A),
            rear_n: x * p.get(P::MOT_RR_A),
            rear_tilt_rad: 0.0,
        };
        let (_, t) = forward(&g, &f);
        assert!(t.y.abs() < 1e-4, "{}", t.y);
        assert!(x > 0.5 && x < 1.5, "{x}");
    }

    #[test]
    fn inverse_inverts_forward() {
        let g = geom();
        for &(fz, t) in &[
            (49.4, Vec3::new(0.0, 0.0, 0.0)),
            (45.0, Vec3::new(2.0, -1.5, 1.0)),
            (55.0, Vec3::new(-3.0, 2.0, -2.5)),
        ] {
            let f = inverse(&g, fz, t);
            let (fz2, t2) = forward(&g, &f);
            assert!((fz2 - fz).abs() < 1e-4 && (t2 - t).norm() < 1e-4, "{fz} {t:?} -> {f:?}");
        }
    }

    fn tilted(deg: f32) -> MixerGeometry {
        let mut g = geom();
        g.set_front_tilt_rad(deg * DEG_TO_RAD);
        g
    }

    #[test]
    fn the_tilted_inverse_inverts_the_tilted_forward() {
        for deg in [5.0, 20.0, 40.0, 80.0] {
            let g = tilted(deg);
            for t in [Vec3::new(2.0, -1.5, 1.0), Vec3::new(-3.0, 2.0, -2.5)] {
                let f = inverse(&g, 45.0, t);
                let (fz2, t2) = forward(&g, &f);
                assert!((fz2 - 45.0).abs() < 1e-3 && (t2 - t).norm() < 1e-4, "{deg}: {t2:?}");
            }
        }
    }

    #[test]
    fn tilted_the_front_pair_lifts_less_and_its_difference_yaws() {
        let (up, g) = (geom(), tilted(20.0));
        let c = (20.0 * DEG_TO_RAD).cos();
        // The same lift and pitch need the front thrust over cos(20 deg).
        let (f_up, f) = (inverse(&up, 45.0, Vec3::ZERO), inverse(&g, 45.0, Vec3::ZERO));
        let sum = |f: &RotorForces| f.front_right_n + f.front_left_n;
        assert!((sum(&f) * c - sum(&f_up)).abs() < 1e-4 && (f.rear_n - f_up.rear_n).abs() < 1e-4);
        // A pure roll torque: the rear tilt now cancels the front pair's yaw, 7.7 times
        // what the upright model would have it cancel.
        let roll = Vec3::new(1.0, 0.0, 0.0);
        let (d_up, d) = (inverse(&up, 45.0, roll), inverse(&g, 45.0, roll));
        let yaw_up = up.k_f * (d_up.front_left_n - d_up.front_right_n);
        let yaw = g.front.yaw_per_diff_m * (d.front_left_n - d.front_right_n);
        assert!(yaw / yaw_up > 7.0 && yaw > 0.3, "{yaw} {yaw_up}");
        let tilt_for = |g: &MixerGeometry, t: Vec3| inverse(g, 45.0, t).rear_tilt_rad;
        let moved = tilt_for(&g, roll) - tilt_for(&g, Vec3::ZERO);
        let want = -yaw / (g.l_b * f.rear_n);
        assert!((moved - want).abs() < 1e-4, "{moved} {want}");
        // `mix` agrees with the tilted inverse inside the limits.
        let (m, lim) = mix(&g, 45.0, roll);
        assert_eq!(lim, MixerLimits::default());
        assert!((m.front_left_n - d.front_left_n).abs() < 1e-4);
        assert!((m.front_right_n - d.front_right_n).abs() < 1e-4);
    }

    #[test]
    fn rotors_up_the_tilted_model_is_the_thesis_to_the_bit() {
        let mut g = tilted(20.0);
        g.set_front_tilt_rad(0.0);
        assert_eq!(g, geom());
    }

    #[test]
    fn hover_split_matches_thesis_table_2_1() {
        // Zero torque at the hover thrust: the thesis's 37.9 / 37.9 / 24 % split (table 2.1),
        // up to the drag-torque yaw that the rear tilt absorbs.
        let g = geom();
        let fz = 5.035 * 9.80665;
        let f = inverse(&g, fz, Vec3::ZERO);
        assert!((f.front_right_n / fz - 0.379).abs() < 0.003, "{f:?}");
        assert!((f.rear_n / fz - 0.240).abs() < 0.005, "{f:?}");
        assert!(f.rear_tilt_rad.abs() < 0.05);
    }

    #[test]
    fn unsaturated_mix_is_the_inverse_with_the_tilt_correction() {
        // `mix` builds the forces from their value at zero thrust and their slopes; inside
        // the limits that must be A^-1 itself, then the second-order tilt correction.
        let g = geom();
        for &(fz, t) in &[(49.4, Vec3::new(0.3, -0.2, 0.4)), (40.0, Vec3::new(-0.5, 0.6, -0.3))] {
            let (m, lim) = mix(&g, fz, t);
            assert_eq!(lim, MixerLimits::default());
            let f = inverse(&g, fz, t);
            let a = f.rear_tilt_rad;
            assert!((m.front_right_n - f.front_right_n).abs() < 1e-4, "{m:?} {f:?}");
            assert!((m.front_left_n - f.front_left_n).abs() < 1e-4);
            assert!((m.rear_n - f.rear_n * (1.0 + 0.5 * a * a)).abs() < 1e-4);
            assert!((m.rear_tilt_rad - a * (1.0 - a * a / 3.0)).abs() < 1e-5);
        }
    }

    #[test]
    fn saturation_keeps_attitude_and_sets_flags() {
        let g = geom();
        // Far more thrust than available: Fz is reduced, torques still delivered (no yaw
        // torque here, so the tilt correction does not enter).
        let t = Vec3::new(1.0, 0.5, 0.0);
        let (f, lim) = mix(&g, 200.0, t);
        assert!(lim.thrust.upper && !lim.roll.upper);
        let (_, t2) = forward(&g, &f);
        // `forward` is the small-angle model; the tilt correction differs from it by
        // O(alpha^2) of the rear force (a few 0.01 N m at the hover tilt).
        assert!((t2 - t).norm() < 0.05, "{t2:?}");
        assert!(f.front_right_n <= g.f_max_front + 1e-4 && f.rear_n <= g.f_max_rear + 1e-4);
        // Impossible roll torque: flagged in its direction.
        let (_, lim) = mix(&g, 49.0, Vec3::new(40.0, 0.0, 0.0));
        assert!(lim.roll.upper && !lim.roll.lower);
        // ... and still the most roll the rotors have, up to a tenth more thrust wanted than
        // the most that torque leaves room for (a climb at full throttle): not every rotor at
        // its maximum.
        // Twice the roll the front pair has: beyond authority at any thrust. The most roll
        // (one rotor at its maximum, the other off) needs Fz at most `lo`, where the lower
        // rotor reaches 0.
        let full = g.l_s * g.f_max_front;
        let want = Vec3::new(2.0 * full, 0.0, 0.0);
        let roll = |fz: f32| forward(&g, &mix(&g, fz, want).0).1.x;
        let lo = g.f_max_front * g.inv_slope_front;
        for fz in [0.0, 0.5 * lo, lo, 1.1 * lo - 0.5] {
            assert!(roll(fz) >= 0.999 * full, "{} N m at {fz} N (lo {lo} N)", roll(fz));
        }
        assert!(roll(1.3 * lo) < 0.9 * full, "beyond the tenth the thrust wins");
        // Tilt limit: yaw flagged.
        let (f, lim) = mix(&g, 49.0, Vec3::new(0.0, 0.0, -20.0));
        assert!(lim.yaw.lower && (f.rear_tilt_rad + g.alpha_max_rad).abs() < 1e-6);
    }

    #[test]
    fn commands_invert_the_linear_maps() {
        let p = Params::defaults();
        let g = geom();
        let mut out = ActuatorCommands::SAFE;
        // Forces at command 0.5 and 1.0 of each identified map y = A x + B.
        let at = |a: P, b: P, x: f32| p.get(a) * x + p.get(b);
        let f = RotorForces {
            front_right_n: at(P::MOT_FR_A, P::MOT_FR_B, 0.5),
            front_left_n: at(P::MOT_FL_A, P::MOT_FL_B, 1.0),
            rear_n: at(P::MOT_RR_A, P::MOT_RR_B, 0.5),
            rear_tilt_rad: at(P::TILT_R_A, P::TILT_R_B, -0.5) * DEG_TO_RAD,
        };
        to_commands(&g, &f, &mut out);
        assert!((out.0[FRONT_RIGHT_MOTOR] - 0.5).abs() < 1e-5);
        assert!((out.0[FRONT_LEFT_MOTOR] - 1.0).abs() < 1e-5);
        assert!((out.0[REAR_MOTOR] - 0.5).abs() < 1e-5);
        assert!((out.0[REAR_TILT] + 0.5).abs() < 1e-5);
    }
}
