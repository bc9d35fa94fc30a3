//! Hover position control (thesis §3.2.2): position error -> velocity target (P) -> PID on
//! velocity -> wanted acceleration -> thrust vector, turned into a desired roll and pitch by
//! eq. 3.2.8 (with the yaw rotation) and a collective thrust T = |(Tx, Ty, Tz)|.
//!
//! The thesis wraps one PID around position; the cascade P(position) -> PID(velocity) used here
//! is the same structure with the velocity (which the estimator measures well from GPS
//! velocity) made explicit, so speed, acceleration and climb-rate limits are simple clamps.
//! Limits: horizontal speed Q_LOIT_SPEED, acceleration Q_LOIT_ACC_MAX, tilt Q_ANGLE_MAX (the
//! horizontal force is cut, never the vertical), climb Q_PILOT_SPD_UP / descent per target.
//! Anti-windup: the velocity integrators stop when the tilt/acceleration clamp or the mixer's
//! thrust flags say the demand was not delivered.
//! Runs at the outer-loop rate (about 100 float operations plus an asin and an atan2).

use crate::math::f;

use super::mixer::MixerLimits;
use super::pid::{Pid, PidGains, Saturation, StepTime};
use crate::math::{Vec3, DEG_TO_RAD, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};

/// Derivative filter of the velocity loops, Hz (assumed: well below the 5 Hz GPS-aided noise).
const VEL_D_LPF_HZ: f32 = 2.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HorizontalTarget {
    /// Hold or fly to a point, north/east metres from the origin.
    Position { north_m: f32, east_m: f32 },
    /// Fly a velocity over ground (pilot sticks in QLOITER), m/s NED.
    Velocity { north_m_s: f32, east_m_s: f32 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VerticalTarget {
    /// Hold or go to a height (NED down, m) with climb/descent limits (m/s, positive).
    Altitude { down_m: f32, max_up_m_s: f32, max_down_m_s: f32 },
    /// Climb rate, m/s, up positive.
    ClimbRate { up_m_s: f32 },
}

/// One step's targets and estimate (a struct by reference: see the AVR argument note in
/// estimation/attitude.rs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionInput {
    pub h: HorizontalTarget,
    pub v: VerticalTarget,
    /// Estimated position and velocity, NED.
    pub pos: Vec3,
    pub vel: Vec3,
    pub yaw_rad: f32,
    pub dt_s: f32,
    /// Horizontal speed limit, m/s (DO_CHANGE_SPEED); 0: Q_LOIT_SPEED. Never above Q_LOIT_SPEED.
    pub speed_max_m_s: f32,
    /// Tilt limit beyond the trim, rad (a landing's final phase); 0: Q_ANGLE_MAX alone. The
    /// horizontal acceleration the velocity integrators hold (the steady wind's drag) comes on
    /// top, so the limit curbs the corrections without letting the wind blow the aircraft
    /// off the point. The limit alone never goes above Q_ANGLE_MAX.
    pub tilt_max_rad: f32,
}

/// Result for the attitude loop and the mixer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PositionOutput {
    pub roll_rad: f32,
    pub pitch_rad: f32,
    /// Collective thrust along body -z, N.
    pub thrust_n: f32,
    /// Wanted kinematic acceleration after limits, NED m/s^2.
    pub accel_ned_m_s2: Vec3,
    pub velocity_target_ned_m_s: Vec3,
}

/// Eq. 3.2.8: the roll and pitch that point the thrust along the force `f_ned` (N, the force
/// the rotors must produce) at heading `yaw_rad`, and its magnitude T.
/// (1/T) R_z(psi)^T (-f) = [sin(th) cos(ph), -sin(ph), cos(th) cos(ph)].
pub fn thrust_vector_to_attitude(f_ned: Vec3, yaw_rad: f32) -> (f32, f32, f32) {
    let t = f_ned.norm();
    if t < 1e-3 {
        return (0.0, 0.0, 0.0);
    }
    let (s, c) = f::sincosf(yaw_rad);
    // Body z axis wanted = -f / T, rotated into the heading frame.
    let k = -1.0 / t;
    let (zx, zy, zz) = (f_ned.x * k, f_ned.y * k, f_ned.z * k);
    let hx = c * zx + s * zy;
    let hy = -s * zx + c * zy;
    let roll = f::asinf((-hy).clamp(-1.0, 1.0));
    let pitch = f::atan2f(hx, zz);
    (roll, pitch, t)
}

/// The least thrust the vertical loop asks for, as a share of the hover thrust (assumed: the
/// rotors keep some attitude authority).
pub const MIN_THRUST_SHARE: f32 = 0.2;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PositionController {
    vel_n: Pid,
    vel_e: Pid,
    vel_up: Pid,
    sat_n: Saturation,
    sat_e: Saturation,
    /// tan of the tilt limit, for the limit it was computed at (the limit changes with the
    /// mode or a parameter, not every step; tan costs about 2500 cycles on the AVR).
    tan_tilt: (f32, f32),
}

impl PositionController {
    pub const fn new() -> Self {
        PositionController {
            vel_n: Pid::new(),
            vel_e: Pid::new(),
            vel_up: Pid::new(),
            sat_n: Saturation { upper: false, lower: false },
            sat_e: Saturation { upper: false, lower: false },
            tan_tilt: (0.0, 0.0),
        }
    }

    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// Forget the horizontal velocity integrators (the learnt wind trim): on the gear the
    /// friction holds the aircraft against the wind, and the trim would only lean it over
    /// (ArduCopter softens its horizontal loop once a landing is likely, too).
    pub fn forget_xy_trim(&mut self) {
        self.vel_n.reset();
        self.vel_e.reset();
    }

    /// Vertical velocity integrator, m/s^2 (the learned hover-thrust error).
    pub fn climb_integrator(&self) -> f32 {
        self.vel_up.integrator()
    }

    /// The vertical loop alone (QHOVER, and the vertical half of [`update`](Self::update)):
    /// returns the wanted upward acceleration (m/s^2) and the climb-rate target (m/s, up).
    /// Uses `input.v`, the down components of `input.pos`/`input.vel` and `input.dt_s`.
    pub fn vertical(
        &mut self,
        p: &Params,
        input: &PositionInput,
        mixer: &MixerLimits,
    ) -> (f32, f32) {
        self.vertical_at(p, input, mixer, StepTime::new(input.dt_s))
    }

    fn vertical_at(
        &mut self,
        p: &Params,
        input: &PositionInput,
        mixer: &MixerLimits,
        t: StepTime,
    ) -> (f32, f32) {
        let (down_m, vel_down_m_s) = (input.pos.z, input.vel.z);
        let climb_t = match input.v {
            VerticalTarget::Altitude { down_m: target, max_up_m_s, max_down_m_s } => {
                (p.get(P::Q_P_POSZ_P) * (down_m - target)).clamp(-max_down_m_s, max_up_m_s)
            }
            VerticalTarget::ClimbRate { up_m_s } => up_m_s,
        };
        let gz = PidGains {
            kp: p.get(P::Q_P_VELZ_P),
            ki: p.get(P::Q_P_VELZ_I),
            kd: 0.0,
            i_max: p.get(P::Q_P_VELZ_IMAX),
            d_lpf_hz: 0.0,
        };
        // Never ask for less than MIN_THRUST_SHARE of hover thrust (keeps attitude authority).
        let a_up = self
            .vel_up
            .update(&gz, climb_t, -vel_down_m_s, t, mixer.thrust)
            .max((MIN_THRUST_SHARE - 1.0) * GRAVITY_M_S2);
        (a_up, climb_t)
    }

    /// One outer step.
    pub fn update(
        &mut self,
        p: &Params,
        input: &PositionInput,
        mixer: &MixerLimits,
    ) -> PositionOutput {
        let PositionInput { h, pos, vel, yaw_rad, dt_s, speed_max_m_s, tilt_max_rad, .. } = *input;
        let mass = p.get(P::AF_MASS);
        let loit = p.get(P::Q_LOIT_SPEED);
        let vmax = if speed_max_m_s > 0.0 { speed_max_m_s.min(loit) } else { loit };
        // Horizontal velocity target.
        let (mut vt_n, mut vt_e) = match h {
            HorizontalTarget::Position { north_m, east_m } => {
                let k = p.get(P::Q_P_POSXY_P);
                (k * (north_m - pos.x), k * (east_m - pos.y))
            }
            HorizontalTarget::Velocity { north_m_s, east_m_s } => (north_m_s, east_m_s),
        };
        let vh = f::sqrtf(vt_n * vt_n + vt_e * vt_e);
        if vh > vmax {
            let k = vmax / vh;
            vt_n *= k;
            vt_e *= k;
        }

        let gxy = PidGains {
            kp: p.get(P::Q_P_VELXY_P),
            ki: p.get(P::Q_P_VELXY_I),
            kd: p.get(P::Q_P_VELXY_D),
            i_max: p.get(P::Q_P_VELXY_IMAX),
            d_lpf_hz: VEL_D_LPF_HZ,
        };
        let t = StepTime::new(dt_s);
        let mut a_n = self.vel_n.update(&gxy, vt_n, vel.x, t, self.sat_n);
        let mut a_e = self.vel_e.update(&gxy, vt_e, vel.y, t, self.sat_e);
        let (a_up, climb_t) = self.vertical_at(p, input, mixer, t);

        // Horizontal limits: acceleration, then tilt for the vertical force this step needs.
        let angle_max = p.get(P::Q_ANGLE_MAX) * DEG_TO_RAD;
        let tilt_max = if tilt_max_rad > 0.0 { tilt_max_rad.min(angle_max) } else { angle_max };
        if self.tan_tilt.0 != tilt_max {
            self.tan_tilt = (tilt_max, f::tanf(tilt_max));
        }
        let mut a_tilt = (GRAVITY_M_S2 + a_up) * self.tan_tilt.1;
        if tilt_max < angle_max {
            // The trim is at most Q_P_VELXY_IMAX, the sum at most Q_LOIT_ACC_MAX (below).
            let (i_n, i_e) = (self.vel_n.integrator(), self.vel_e.integrator());
            a_tilt += f::sqrtf(i_n * i_n + i_e * i_e);
        }
        let a_max = p.get(P::Q_LOIT_ACC_MAX).min(a_tilt);
        let ah = f::sqrtf(a_n * a_n + a_e * a_e);
        self.sat_n = Saturation::default();
        self.sat_e = Saturation::default();
        if ah > a_max {
            let k = a_max / ah;
            self.sat_n = Saturation { upper: a_n > 0.0, lower: a_n < 0.0 };
            self.sat_e = Saturation { upper: a_e > 0.0, lower: a_e < 0.0 };
            a_n *= k;
            a_e *= k;
        }
        let accel = Vec3::new(a_n, a_e, -a_up);
        // Rotor force = m (a - g), g pointing down.
        let f = Vec3::new(mass * a_n, mass * a_e, mass * (-a_up - GRAVITY_M_S2));
        let (roll, pitch, thrust) = thrust_vector_to_attitude(f, yaw_rad);
        PositionOutput {
            roll_rad: roll,
            pitch_rad: pitch,
            thrust_n: thrust,
            accel_ned_m_s2: accel,
            velocity_target_ned_m_s: Vec3::new(vt_n, vt_e, -climb_t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;

    #[test]
    fn eq_3_2_8_points_the_thrust_along_the_force() {
        for &(f, yaw) in &[
            (Vec3::new(0.0, 0.0, -49.0), 0.0),
            (Vec3::new(5.0, 0.0, -49.0), 0.0),
            (Vec3::new(0.0, -4.0, -49.0), 0.0),
            (Vec3::new(3.0, 4.0, -45.0), 1.2),
            (Vec3::new(-6.0, 2.0, -52.0), -2.5),
        ] {
            let (roll, pitch, t) = thrust_vector_to_attitude(f, yaw);
            // The thrust of that attitude (along body -z) must equal f.
            let q = Quat::from_euler(roll, pitch, yaw);
            let thrust = q.rotate(Vec3::new(0.0, 0.0, -t));
            assert!((thrust - f).norm() < 1e-3, "{f:?} yaw {yaw}: {thrust:?}");
        }
        // Forward force: nose down (thesis §3.2.2); force to the right: right wing down.
        let (_, pitch, _) = thrust_vector_to_attitude(Vec3::new(5.0, 0.0, -49.0), 0.0);
        assert!(pitch < 0.0);
        let (roll, _, _) = thrust_vector_to_attitude(Vec3::new(0.0, 5.0, -49.0), 0.0);
        assert!(roll > 0.0);
    }

    impl PositionController {
        #[allow(clippy::too_many_arguments)]
        fn update_with(
            &mut self,
            p: &Params,
            h: HorizontalTarget,
            v: VerticalTarget,
            pos: Vec3,
            vel: Vec3,
            yaw_rad: f32,
            dt_s: f32,
            mixer: &MixerLimits,
        ) -> PositionOutput {
            self.update(
                p,
                &PositionInput {
                    h,
                    v,
                    pos,
                    vel,
                    yaw_rad,
                    dt_s,
                    speed_max_m_s: 0.0,
                    tilt_max_rad: 0.0,
                },
                mixer,
            )
        }
    }

    #[test]
    fn tilt_and_speed_limits_hold_and_stop_the_integrator() {
        let p = Params::defaults();
        let mut c = PositionController::new();
        let far = HorizontalTarget::Position { north_m: 1000.0, east_m: 0.0 };
        let hold = VerticalTarget::Altitude { down_m: -10.0, max_up_m_s: 2.0, max_down_m_s: 1.0 };
        let mut out = PositionOutput::default();
        for _ in 0..500 {
            out = c.update_with(
                &p,
                far,
                hold,
                Vec3::new(0.0, 0.0, -10.0),
                Vec3::ZERO,
                0.0,
                0.02,
                &MixerLimits::default(),
            );
        }
        assert!((out.velocity_target_ned_m_s.x - p.get(P::Q_LOIT_SPEED)).abs() < 1e-4);
        let tilt_max = p.get(P::Q_ANGLE_MAX) * DEG_TO_RAD;
        assert!(out.pitch_rad < 0.0 && -out.pitch_rad <= tilt_max + 1e-4, "{out:?}");
        // Only the first step (before the clamp reported saturation) integrated.
        assert!(c.vel_n.integrator() <= 0.5 * 5.0 * 0.02 + 1e-6, "saturated: no wind-up");
        // Climb rate limited by the target's limit.
        let up = VerticalTarget::Altitude { down_m: -100.0, max_up_m_s: 2.0, max_down_m_s: 1.0 };
        let here = HorizontalTarget::Position { north_m: 0.0, east_m: 0.0 };
        let out =
            c.update_with(&p, here, up, Vec3::ZERO, Vec3::ZERO, 0.0, 0.02, &MixerLimits::default());
        assert!((out.velocity_target_ned_m_s.z + 2.0).abs() < 1e-5);
    }

    #[test]
    fn a_tilt_limit_below_q_angle_max_holds() {
        let p = Params::defaults();
        let far = HorizontalTarget::Position { north_m: 1000.0, east_m: 0.0 };
        let hold = VerticalTarget::Altitude { down_m: -10.0, max_up_m_s: 2.0, max_down_m_s: 1.0 };
        let limit = 7.0 * DEG_TO_RAD;
        let mut c = PositionController::new();
        let mut out = PositionOutput::default();
        for _ in 0..500 {
            let input = PositionInput {
                h: far,
                v: hold,
                pos: Vec3::new(0.0, 0.0, -10.0),
                vel: Vec3::ZERO,
                yaw_rad: 0.0,
                dt_s: 0.02,
                speed_max_m_s: 0.0,
                tilt_max_rad: limit,
            };
            out = c.update(&p, &input, &MixerLimits::default());
        }
        // The integrator stopped at the clamp after its first step: the limit plus that trim.
        let trim = c.vel_n.integrator();
        assert!(trim > 0.0 && trim < 0.1, "{trim}");
        let bound = f::atan2f(f::tanf(limit) + trim / GRAVITY_M_S2, 1.0);
        assert!(out.pitch_rad < 0.0 && -out.pitch_rad <= bound + 1e-4, "{out:?}");
        assert!(-out.pitch_rad > bound - 1e-3, "at the limit: {out:?}");
    }

    /// A learnt steady wind (the velocity integrator) widens the final-phase limit by its
    /// acceleration: the aircraft may lean into the wind by the trim plus the limit.
    #[test]
    fn the_tilt_limit_is_about_the_wind_trim() {
        let p = Params::defaults();
        let hold = VerticalTarget::Altitude { down_m: -10.0, max_up_m_s: 2.0, max_down_m_s: 1.0 };
        let mut c = PositionController::new();
        let mut input = PositionInput {
            h: HorizontalTarget::Velocity { north_m_s: 0.0, east_m_s: 0.0 },
            v: hold,
            pos: Vec3::new(0.0, 0.0, -10.0),
            vel: Vec3::new(-0.5, 0.0, 0.0),
            yaw_rad: 0.0,
            dt_s: 0.02,
            speed_max_m_s: 0.0,
            tilt_max_rad: 0.0,
        };
        // A wind from ahead holds the aircraft 0.5 m/s back: the integrator learns it.
        for _ in 0..200 {
            c.update(&p, &input, &MixerLimits::default());
        }
        let trim = c.vel_n.integrator();
        assert!(trim > 0.4, "{trim}");
        input.tilt_max_rad = 7.0 * DEG_TO_RAD;
        input.h = HorizontalTarget::Position { north_m: 1000.0, east_m: 0.0 };
        let out = c.update(&p, &input, &MixerLimits::default());
        // This step still integrated (the clamp had not been reported yet).
        let trim = c.vel_n.integrator();
        let bound = f::atan2f(f::tanf(input.tilt_max_rad) + trim / GRAVITY_M_S2, 1.0);
        assert!(-out.pitch_rad > input.tilt_max_rad + 0.5 * (bound - input.tilt_max_rad));
        assert!(-out.pitch_rad <= bound + 1e-3, "{out:?}");
    }
}
