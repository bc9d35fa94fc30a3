//! Soaring, as ArduPlane's SOAR_* options fly it: with SOAR_ENABLE in AUTO, FBWB, CRUISE and
//! LOITER on the wing the front motor is stopped (throttle 0, rotors forward) from above
//! SOAR_ALT_CUTOFF (or from the start, if above SOAR_ALT_MIN then) until the height falls
//! below SOAR_ALT_MIN; meanwhile the pitch flies the airspeed (a glide) instead of the height.
//! A total-energy climb rate above SOAR_VSPEED starts THERMAL, which circles the lift and moves
//! its circle onto the core; THERMAL ends above SOAR_ALT_MAX, below SOAR_ALT_MIN, or once the
//! lift has gone after SOAR_MIN_THML_S, and the mode it came from resumes where it left off.
//!
//! Centring: ArduSoar fits a Gaussian thermal with an EKF. This is a smaller estimator with the
//! same fixed point: over each full circle, the positions flown are averaged with the lift
//! met there as weight, and the next circle is flown about that centroid. Circling off-centre,
//! the side nearer the core has more lift, so the centroid lies towards the core; circling on
//! it, the lift is the same all round and the centre stays (unit test below: a 60 m circle
//! 41 m off the core of a 100 m Gaussian is 10.9, 6.4, 3.7, 2.1 m off after turns 1-4).

use super::Vehicle;
use crate::control::navigation::NavInput;
use crate::estimation::NavEstimate;
use crate::math::{f, DEG_TO_RAD, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};
use crate::types::modes::FlightMode;

/// Time constant of the energy-height filter before the derivative, s (assumed: it takes
/// the airspeed noise out of the V^2/2g term).
const ENERGY_TAU_S: f32 = 1.0;
/// Time constant on the climb rate itself, s (assumed).
const VARIO_TAU_S: f32 = 1.0;
/// The trigger and lift-gone filter on top, s (assumed: a few seconds of lift, not a gust).
const TRIGGER_TAU_S: f32 = 3.0;
/// Delay of the centring reading behind the air it was measured in (the two filters), s.
const VARIO_LAG_S: f32 = ENERGY_TAU_S + VARIO_TAU_S;
/// Glide law: pitch per m/s of excess airspeed, rad, its integral, rad/s per m/s, and pitch
/// per m/s^2 of airspeed rate, rad (the phugoid's damping: without it the glide swung by
/// +-2.5 m/s at an 8 s period in soar-thermal); tuned on the plant.
const GLIDE_P: f32 = 0.05;
const GLIDE_I: f32 = 0.02;
const GLIDE_D: f32 = 0.12;
/// Time constant of the airspeed filter the rate is taken from, s (assumed).
const GLIDE_RATE_TAU_S: f32 = 0.5;
/// How fast the remembered strongest lift fades, m/s per s (assumed: a peak 10 s old counts
/// 1 m/s less than a fresh one).
const PEAK_FADE_M_S2: f32 = 0.1;
const GLIDE_I_MAX_RAD: f32 = 0.2;
/// The glide's starting flight-path angle, rad: about -1/14 (plant L/D near 14 at
/// AIRSPEED_CRUISE: 3.5 N trim thrust for 49.4 N weight; plant/MODEL.md).
const GLIDE_ANGLE_RAD: f32 = -0.07;
/// The motor off this long before lift is looked for, s (assumed: the trigger filter's 3 s
/// and more, so the motor's last acceleration does not read as lift).
const MOTOR_SETTLE_S: f32 = 6.0;
const TWO_PI: f32 = 2.0 * core::f32::consts::PI;

/// Total-energy variometer: d/dt (h + V^2 / 2g) from the estimate's height and true
/// airspeed, i.e. the climb rate with the trading of speed for height taken out (a glider
/// pilot's compensated vario).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vario {
    energy_m: Option<f32>,
    /// Climb rate for centring (about [`VARIO_LAG_S`] behind), m/s.
    pub fast_m_s: f32,
    /// Climb rate for the trigger and the lift-gone check, m/s.
    pub slow_m_s: f32,
}

fn lp(dt: f32, tau: f32) -> f32 {
    dt / (tau + dt)
}

impl Vario {
    pub fn update(&mut self, height_m: f32, tas_m_s: f32, dt: f32) {
        let h = height_m + tas_m_s * tas_m_s * (0.5 / GRAVITY_M_S2);
        let prev = match self.energy_m {
            Some(e) if dt > 0.0 => e,
            _ => {
                self.energy_m = Some(h);
                return;
            }
        };
        let now = prev + (h - prev) * lp(dt, ENERGY_TAU_S);
        self.energy_m = Some(now);
        self.fast_m_s += ((now - prev) / dt - self.fast_m_s) * lp(dt, VARIO_TAU_S);
        self.slow_m_s += (self.fast_m_s - self.slow_m_s) * lp(dt, TRIGGER_TAU_S);
    }
}

/// The soaring state of the vehicle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Soaring {
    pub vario: Vario,
    /// Soaring is on and the vehicle in a mode it works in.
    active: bool,
    /// The front motor is stopped.
    pub motor_cut: bool,
    /// The last outer step flew the glide law.
    gliding: bool,
    glide_i: f32,
    glide_v_m_s: f32,
    glide_dv_m_s2: f32,
    /// Strongest lift met outside THERMAL (fading) and where (NE, m): THERMAL's first centre.
    peak_m_s: f32,
    peak_ne_m: [f32; 2],
    /// In THERMAL: time in it; else time since the last THERMAL ended, s.
    timer_s: f32,
    /// Time since the motor stopped, s.
    cut_s: f32,
    /// The mode and targets THERMAL resumes.
    resume: Option<(FlightMode, [f32; 3], Option<f32>)>,
    /// The circle's centre now (NE, m) and the present circle's lift-weighted sums.
    centre_ne_m: [f32; 2],
    sum_w: f32,
    sum_ne: [f32; 2],
    swept_rad: f32,
    last_angle_rad: f32,
}

impl Soaring {
    /// Airspeed flown in THERMAL, EAS m/s: halfway between AIRSPEED_MIN and AIRSPEED_CRUISE
    /// (assumed: slower circles tighter in the lift; at AIRSPEED_MIN the 30 deg bank leaves
    /// 14 % over the stall and Q-assist close).
    pub fn thermal_airspeed_m_s(p: &Params) -> f32 {
        0.5 * (p.get(P::AIRSPEED_MIN) + p.get(P::AIRSPEED_CRUISE))
    }

    /// The centroid circle's centre estimate (NE, m).
    pub fn centre_ne_m(&self) -> [f32; 2] {
        self.centre_ne_m
    }

    /// One circle's lift-weighted centroid; the next circle is flown about it.
    fn centre_step(&mut self, e: &NavEstimate, dt: f32) {
        let [n, east] = lagged_ne_m(e);
        let angle = f::atan2f(east - self.centre_ne_m[1], n - self.centre_ne_m[0]);
        let mut d = angle - self.last_angle_rad;
        if d > core::f32::consts::PI {
            d -= TWO_PI;
        } else if d < -core::f32::consts::PI {
            d += TWO_PI;
        }
        self.last_angle_rad = angle;
        self.swept_rad += d.abs();
        let w = self.vario.fast_m_s.max(0.0) * dt;
        self.sum_w += w;
        self.sum_ne[0] += w * n;
        self.sum_ne[1] += w * east;
        if self.swept_rad >= TWO_PI {
            if self.sum_w > 0.0 {
                self.centre_ne_m = [self.sum_ne[0] / self.sum_w, self.sum_ne[1] / self.sum_w];
            }
            self.sum_w = 0.0;
            self.sum_ne = [0.0; 2];
            self.swept_rad = 0.0;
        }
    }
}

/// Where the air was that the vario reads now (NE, m).
fn lagged_ne_m(e: &NavEstimate) -> [f32; 2] {
    let (v, pos) = (e.vel_ned_m_s, e.pos_ned_m);
    [pos.x - v.x * VARIO_LAG_S, pos.y - v.y * VARIO_LAG_S]
}

impl Vehicle {
    /// The soaring state (vario, motor cut, THERMAL's centre).
    pub fn soaring(&self) -> &Soaring {
        &self.soar
    }

    /// The soaring logic of one outer step in FW flight; true: fly the glide (motor off).
    #[inline(never)] // smaller on the AVR than inlined into the outer task
    pub(super) fn soaring_step(&mut self, p: &Params, e: &NavEstimate, fw: bool, dt: f32) -> bool {
        self.soar.vario.update(e.alt_rel_m, e.tas_m_s, dt);
        self.soar.timer_s += dt;
        let mode = self.mode;
        if mode != FlightMode::Thermal {
            // Left by the pilot or a failsafe: nothing to resume.
            self.soar.resume = None;
        }
        let eligible = matches!(
            mode,
            FlightMode::Auto
                | FlightMode::Fbwb
                | FlightMode::Cruise
                | FlightMode::Loiter
                | FlightMode::Thermal
        ) && fw
            && super::fixed_wing::has_nav(e)
            && (mode != FlightMode::Auto || self.auto.flying_leg());
        let enabled = p.get(P::SOAR_ENABLE) >= 0.5;
        if !enabled || !eligible {
            // Another mode or an AUTO item of its own flies the motor; the cut's hysteresis
            // (SOAR_ALT_MIN .. SOAR_ALT_CUTOFF) is kept for the return, unless soaring is off.
            if !enabled {
                self.soar.active = false;
                self.soar.motor_cut = false;
            }
            if mode == FlightMode::Thermal {
                self.thermal_exit();
            }
            return false;
        }
        let alt = e.alt_rel_m;
        if !self.soar.active {
            self.soar.active = true;
            self.soar.motor_cut = alt > p.get(P::SOAR_ALT_MIN);
            self.soar.timer_s = p.get(P::SOAR_MIN_CRSE_S);
        }
        if self.soar.motor_cut && alt < p.get(P::SOAR_ALT_MIN) {
            self.soar.motor_cut = false;
            // The pilot's height modes hold the height the motor came back at.
            if matches!(mode, FlightMode::Fbwb | FlightMode::Cruise) {
                self.targets.down_m = e.pos_ned_m.z;
            }
        } else if !self.soar.motor_cut && alt > p.get(P::SOAR_ALT_CUTOFF) {
            self.soar.motor_cut = true;
        }
        self.soar.cut_s = if self.soar.motor_cut { self.soar.cut_s + dt } else { 0.0 };
        if mode == FlightMode::Thermal && self.soar.resume.is_none() {
            // Chosen by the ground station: circle from here, LOITER after it.
            self.soar.peak_ne_m = [e.pos_ned_m.x, e.pos_ned_m.y];
            self.thermal_enter(e);
        }
        if mode == FlightMode::Thermal {
            self.soar.centre_step(e, dt);
            let [n, east] = self.soar.centre_ne_m;
            self.targets.north_m = n;
            self.targets.east_m = east;
            let gone =
                self.soar.timer_s > p.get(P::SOAR_MIN_THML_S) && self.soar.vario.slow_m_s < 0.0;
            if !self.soar.motor_cut || alt > p.get(P::SOAR_ALT_MAX) || gone {
                self.thermal_exit();
            }
        } else if self.soar.motor_cut
            && {
                let s = &mut self.soar;
                s.peak_m_s -= PEAK_FADE_M_S2 * dt;
                if s.vario.fast_m_s > s.peak_m_s {
                    s.peak_m_s = s.vario.fast_m_s;
                    s.peak_ne_m = lagged_ne_m(e);
                }
                true
            }
            && self.soar.timer_s >= p.get(P::SOAR_MIN_CRSE_S)
            && self.soar.cut_s >= MOTOR_SETTLE_S
            && alt < p.get(P::SOAR_ALT_MAX)
            && self.soar.vario.slow_m_s > p.get(P::SOAR_VSPEED)
        {
            self.thermal_enter(e);
        }
        self.soar.motor_cut
    }

    /// Lift found: circle it, first about where the lift was strongest (the trigger's filter
    /// fires seconds after that).
    fn thermal_enter(&mut self, e: &NavEstimate) {
        let t = self.targets;
        let from = if self.mode == FlightMode::Thermal { FlightMode::Loiter } else { self.mode };
        self.soar.resume = Some((from, [t.north_m, t.east_m, t.down_m], t.course_rad));
        if self.mode != FlightMode::Thermal {
            self.enter_mode(FlightMode::Thermal);
        }
        let c = self.soar.peak_ne_m;
        let s = &mut self.soar;
        s.centre_ne_m = c;
        s.last_angle_rad = f::atan2f(e.pos_ned_m.y - c[1], e.pos_ned_m.x - c[0]);
        s.sum_w = 0.0;
        s.sum_ne = [0.0; 2];
        s.swept_rad = 0.0;
        s.timer_s = 0.0;
        self.targets.north_m = c[0];
        self.targets.east_m = c[1];
    }

    /// THERMAL over: the mode it came from goes on (AUTO with its present item, from here).
    fn thermal_exit(&mut self) {
        let e = *self.estimator.estimate();
        let here = [e.pos_ned_m.x, e.pos_ned_m.y, e.pos_ned_m.z];
        let (mode, ned, course) =
            self.soar.resume.take().unwrap_or((FlightMode::Loiter, here, None));
        self.soar.timer_s = 0.0;
        self.enter_mode(mode);
        self.fw.leg_from = [e.pos_ned_m.x, e.pos_ned_m.y];
        // The height to hold once the motor runs: where it is now, or the resumed mode's.
        let down = if self.soar.motor_cut { e.pos_ned_m.z } else { ned[2] };
        self.targets.north_m = ned[0];
        self.targets.east_m = ned[1];
        self.targets.down_m = down;
        self.targets.course_rad = course;
    }

    /// The glide law: throttle 0, the pitch holds `airspeed_m_s` (EAS); returns the pitch.
    pub(super) fn glide_pitch_rad(&mut self, p: &Params, ni: &NavInput, airspeed_m_s: f32) -> f32 {
        let s = &mut self.soar;
        let v = ni.airspeed_m_s;
        if !s.gliding {
            s.glide_i = GLIDE_ANGLE_RAD;
            s.glide_v_m_s = v;
            s.glide_dv_m_s2 = 0.0;
        }
        let dt = ni.dt_s;
        if dt > 0.0 {
            let v_f = s.glide_v_m_s + (v - s.glide_v_m_s) * lp(dt, GLIDE_RATE_TAU_S);
            s.glide_dv_m_s2 = (v_f - s.glide_v_m_s) / dt;
            s.glide_v_m_s = v_f;
        }
        let err = v - airspeed_m_s;
        s.glide_i = (s.glide_i + GLIDE_I * err * dt).clamp(-GLIDE_I_MAX_RAD, GLIDE_I_MAX_RAD);
        let pitch = p.get(P::PTCH_TRIM_DEG) * DEG_TO_RAD
            + s.glide_i
            + GLIDE_P * err
            + GLIDE_D * s.glide_dv_m_s2;
        pitch
            .clamp(p.get(P::PTCH_LIM_MIN_DEG) * DEG_TO_RAD, p.get(P::PTCH_LIM_MAX_DEG) * DEG_TO_RAD)
    }

    /// Mark whether this outer step glided; the navigator starts afresh when the motor
    /// comes back (its integrators ran open-loop meanwhile).
    pub(super) fn set_gliding(&mut self, gliding: bool) {
        if self.soar.gliding && !gliding {
            self.fw.navigator.reset();
        }
        self.soar.gliding = gliding;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    /// Circling at 60 m about the estimate, 17 m/s, in a Gaussian thermal (3 m/s, R 100 m)
    /// whose core is 40 m off: each turn's centroid moves the circle onto the core.
    #[test]
    fn centroid_circles_converge_on_the_core() {
        let core = [40.0f32, -10.0];
        let (r, v, dt) = (60.0f32, 17.0f32, 0.02f32);
        let w = v / r;
        let mut s = Soaring::default();
        let mut theta = 0.0f32;
        let mut err_after = [0.0f32; 6];
        for err in err_after.iter_mut() {
            let mut t = 0.0;
            while t < 2.0 * core::f32::consts::PI / w {
                let c = s.centre_ne_m;
                let (sn, cs) = f::sincosf(theta);
                let pos = Vec3::new(c[0] + r * cs, c[1] + r * sn, -100.0);
                // Clockwise seen from above (north to east): the velocity is the tangent.
                let vel = Vec3::new(-v * sn, v * cs, 0.0);
                let e = NavEstimate { pos_ned_m: pos, vel_ned_m_s: vel, ..Default::default() };
                // The vario reads the air of VARIO_LAG_S ago, less 1.3 m/s of sink.
                let [ln, le] = lagged_ne_m(&e);
                let d2 = (ln - core[0]) * (ln - core[0]) + (le - core[1]) * (le - core[1]);
                s.vario.fast_m_s = 3.0 * (-d2 / 1e4).exp() - 1.3;
                s.centre_step(&e, dt);
                theta += w * dt;
                t += dt;
            }
            let c = s.centre_ne_m;
            *err = f::sqrtf((c[0] - core[0]).powi(2) + (c[1] - core[1]).powi(2));
        }
        // 41 m off at the start: 10.9, 6.4, 3.7, 2.1 m after turns 1-4.
        assert!(err_after[0] < 12.0, "{err_after:?}");
        assert!(err_after.windows(2).all(|p| p[1] < p[0]), "{err_after:?}");
        assert!(err_after[3] < 2.5, "{err_after:?}");
    }

    #[test]
    fn vario_reads_the_climb_and_ignores_speed_traded_for_height() {
        let mut v = Vario::default();
        let dt = 0.02;
        // Climbing at 2 m/s at a steady speed.
        for i in 0..1000 {
            v.update(100.0 + 2.0 * i as f32 * dt, 18.0, dt);
        }
        assert!((v.fast_m_s - 2.0).abs() < 0.01 && (v.slow_m_s - 2.0).abs() < 0.05, "{v:?}");
        // A zoom: speed traded for height at constant energy reads no climb.
        let mut v = Vario::default();
        let e0 = 100.0 + 20.0 * 20.0 / (2.0 * GRAVITY_M_S2);
        for i in 0..1000 {
            let speed = 20.0 - 4.0 * (i as f32 / 1000.0);
            v.update(e0 - speed * speed / (2.0 * GRAVITY_M_S2), speed, dt);
        }
        assert!(v.fast_m_s.abs() < 0.01 && v.slow_m_s.abs() < 0.01, "{v:?}");
    }
}
