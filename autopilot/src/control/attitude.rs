//! Hover attitude control (thesis §3.2.1, fig. 3.5): P on the angle error gives a rate target,
//! PID on the rate (derivative on the gyro, low-passed) gives the body torque the mixer must
//! produce. Roll, pitch and yaw are separate SISO loops thanks to the decoupling mixer.
//!
//! The angle error is the small-angle rotation vector from the estimate to the target
//! quaternion (about 30 float operations, no trigonometry in the fast loop); for the angles a
//! hovering aircraft flies it equals the thesis's per-angle errors. Yaw: with
//! Q_A_ANG_YAW_P = 0 the yaw loop is a pure rate loop (the thesis's pilot's wish, §3.3);
//! otherwise the heading target is held and the pilot's yaw rate moves it.

use super::mixer::MixerLimits;
use super::pid::{Pid, PidGains, StepTime};
use crate::math::{Quat, Vec3, DEG_TO_RAD};
use crate::params::{ParamId as P, Params};

/// What the outer loop or the pilot asks of the attitude loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeTarget {
    /// Body-to-NED target attitude (its yaw is ignored by a pure rate yaw loop).
    pub attitude: Quat,
    /// Feed-forward body rates, rad/s (the pilot's yaw rate).
    pub rate_ff_rad_s: Vec3,
}

impl Default for AttitudeTarget {
    fn default() -> Self {
        AttitudeTarget { attitude: Quat::IDENTITY, rate_ff_rad_s: Vec3::ZERO }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AttitudeController {
    roll: Pid,
    pitch: Pid,
    yaw: Pid,
    rate_target: Vec3,
    angle: AngleGains,
}

/// The angle loops' gains as the fast step uses them, worked out when the parameter table's
/// revision changes (six soft-float multiplications a step fewer on the AVR): the P gains
/// doubled, since the error is taken as half the rotation vector
/// ([`Quat::half_error_to`]), and the rate limits in rad/s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct AngleGains {
    revision: Option<u16>,
    kp_twice: Vec3,
    max_rad_s: Vec3,
}

impl AngleGains {
    fn refresh(&mut self, p: &Params) -> &Self {
        if self.revision != Some(p.revision()) {
            *self = AngleGains {
                revision: Some(p.revision()),
                kp_twice: Vec3::new(
                    2.0 * p.get(P::Q_A_ANG_RLL_P),
                    2.0 * p.get(P::Q_A_ANG_PIT_P),
                    2.0 * p.get(P::Q_A_ANG_YAW_P),
                ),
                max_rad_s: Vec3::new(
                    p.get(P::Q_A_RATE_R_MAX) * DEG_TO_RAD,
                    p.get(P::Q_A_RATE_P_MAX) * DEG_TO_RAD,
                    p.get(P::Q_A_RATE_Y_MAX) * DEG_TO_RAD,
                ),
            };
        }
        self
    }
}

pub fn rate_gains(p: &Params) -> [PidGains; 3] {
    [
        PidGains {
            kp: p.get(P::Q_A_RAT_RLL_P),
            ki: p.get(P::Q_A_RAT_RLL_I),
            kd: p.get(P::Q_A_RAT_RLL_D),
            i_max: p.get(P::Q_A_RAT_RLL_IMX),
            d_lpf_hz: p.get(P::Q_A_RAT_RLL_FLTD),
        },
        PidGains {
            kp: p.get(P::Q_A_RAT_PIT_P),
            ki: p.get(P::Q_A_RAT_PIT_I),
            kd: p.get(P::Q_A_RAT_PIT_D),
            i_max: p.get(P::Q_A_RAT_PIT_IMX),
            d_lpf_hz: p.get(P::Q_A_RAT_PIT_FLTD),
        },
        PidGains {
            kp: p.get(P::Q_A_RAT_YAW_P),
            ki: p.get(P::Q_A_RAT_YAW_I),
            kd: p.get(P::Q_A_RAT_YAW_D),
            i_max: p.get(P::Q_A_RAT_YAW_IMX),
            d_lpf_hz: p.get(P::Q_A_RAT_YAW_FLTD),
        },
    ]
}

impl AttitudeController {
    pub const fn new() -> Self {
        AttitudeController {
            roll: Pid::new(),
            pitch: Pid::new(),
            yaw: Pid::new(),
            rate_target: Vec3::ZERO,
            angle: AngleGains { revision: None, kp_twice: Vec3::ZERO, max_rad_s: Vec3::ZERO },
        }
    }

    /// The last rate target, rad/s (for logging and the GCS).
    pub fn rate_target(&self) -> Vec3 {
        self.rate_target
    }

    /// Angle P: body rate target from the attitude error, limited per axis.
    pub fn rate_target_for(&mut self, p: &Params, estimate: Quat, target: &AttitudeTarget) -> Vec3 {
        let g = self.angle.refresh(p);
        let half_err = estimate.half_error_to(target.attitude);
        let lim = |v: f32, m: f32| v.clamp(-m, m);
        let ff = target.rate_ff_rad_s;
        Vec3::new(
            lim(g.kp_twice.x * half_err.x + ff.x, g.max_rad_s.x),
            lim(g.kp_twice.y * half_err.y + ff.y, g.max_rad_s.y),
            lim(g.kp_twice.z * half_err.z + ff.z, g.max_rad_s.z),
        )
    }

    /// One fast-loop step: torque demand (N m, body) for the mixer. `limits` are the mixer's
    /// flags from the previous step (anti-windup).
    pub fn update(
        &mut self,
        p: &Params,
        estimate: Quat,
        rate_rad_s: Vec3,
        target: &AttitudeTarget,
        dt_s: f32,
        limits: &MixerLimits,
    ) -> Vec3 {
        let rt = self.rate_target_for(p, estimate, target);
        self.update_rates(p, rt, rate_rad_s, dt_s, limits)
    }

    /// Rate loops only (an acro-style caller or a test).
    pub fn update_rates(
        &mut self,
        p: &Params,
        rate_target: Vec3,
        rate_rad_s: Vec3,
        dt_s: f32,
        limits: &MixerLimits,
    ) -> Vec3 {
        let g = rate_gains(p);
        let t = StepTime::new(dt_s);
        self.rate_target = rate_target;
        Vec3::new(
            self.roll.update(&g[0], rate_target.x, rate_rad_s.x, t, limits.roll),
            self.pitch.update(&g[1], rate_target.y, rate_rad_s.y, t, limits.pitch),
            self.yaw.update(&g[2], rate_target.z, rate_rad_s.z, t, limits.yaw),
        )
    }

    /// Clear the integrators (on the ground, on disarm).
    pub fn reset(&mut self) {
        self.roll.reset();
        self.pitch.reset();
        self.yaw.reset();
    }

    /// The roll, pitch and yaw rate controllers (their terms for the PIQx log records).
    pub fn rate_pids(&self) -> [&Pid; 3] {
        [&self.roll, &self.pitch, &self.yaw]
    }

    pub fn integrators(&self) -> Vec3 {
        Vec3::new(self.roll.integrator(), self.pitch.integrator(), self.yaw.integrator())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_error_gives_rate_target_of_the_right_sign_and_limit() {
        let p = Params::defaults();
        let t =
            AttitudeTarget { attitude: Quat::from_euler(0.1, 0.0, 0.0), rate_ff_rad_s: Vec3::ZERO };
        let rt = AttitudeController::new().rate_target_for(&p, Quat::IDENTITY, &t);
        assert!((rt.x - 0.1 * p.get(P::Q_A_ANG_RLL_P)).abs() < 1e-3 && rt.y.abs() < 1e-4);
        let t = AttitudeTarget {
            attitude: Quat::from_euler(0.0, -1.0, 0.0),
            rate_ff_rad_s: Vec3::ZERO,
        };
        let rt = AttitudeController::new().rate_target_for(&p, Quat::IDENTITY, &t);
        assert!((rt.y + p.get(P::Q_A_RATE_P_MAX) * DEG_TO_RAD).abs() < 1e-5, "limited {rt:?}");
    }

    #[test]
    fn yaw_rate_only_when_heading_gain_is_zero() {
        let mut p = Params::defaults();
        p.set(P::Q_A_ANG_YAW_P, 0.0).unwrap();
        let t = AttitudeTarget {
            attitude: Quat::from_euler(0.0, 0.0, 1.0),
            rate_ff_rad_s: Vec3::new(0.0, 0.0, 0.2),
        };
        let rt = AttitudeController::new().rate_target_for(&p, Quat::IDENTITY, &t);
        assert!((rt.z - 0.2).abs() < 1e-6);
    }
}
