//! Cruise navigation (thesis §4.2.2, fig. 4.5, the ArduPilot bearing controller): the outer
//! loop that turns a bearing or a waypoint leg, an altitude and an airspeed into the roll and
//! pitch references of [`cruise`](super::cruise) and the front-motor throttle.
//!
//! - Lateral: ArduPlane's L1 law. The bearing error (to a bearing, or to the L1 point on the
//!   leg from the previous to the next waypoint) gives a lateral acceleration
//!   `a = 4 zeta^2 V^2 / L1 sin(eta)` with `L1 = zeta NAVL1_PERIOD V / pi`, so the turn
//!   dynamics keep their damping at any speed; roll reference `atan(a / g)`, saturated at
//!   `ROLL_LIMIT_DEG` (the thesis's saturated bearing-error -> roll reference).
//! - Vertical: the altitude error gives a climb-rate target (`NAV_ALT_P`, limited to
//!   `TECS_CLMB_MAX` / `TECS_SINK_MAX`), its flight-path angle `climb / V` plus `PTCH_TRIM_DEG`
//!   is the pitch reference, corrected by a PI on the climb-rate error; saturated at the
//!   `PTCH_LIM_*` limits (thesis: altitude error -> saturated pitch reference). No TECS.
//! - Speed: PI on the airspeed error around `TRIM_THROTTLE`, with a climb feed-forward.
//!
//! Runs at the outer-loop rate. The angles between the velocity, the leg and the loiter's
//! wanted course are worked with as sines and cosines from dot and cross products of the
//! vectors: on a leg that is two square roots and the roll's `atan2` where the angles
//! themselves would cost three `atan2`, an `asin` and a `sin` (about 10 000 cycles of the
//! AVR's soft float, 0.6 ms). The bearing reported to the ground is kept as a direction
//! ([`TargetBearing`]) and turned into an angle only when it is sent.

use crate::math::{f, DEG_TO_RAD, GRAVITY_M_S2};
use crate::params::{ParamId as P, Params};
use core::f32::consts::PI;

/// Below this ground speed the course is meaningless and the yaw estimate is used, m/s
/// (assumed: GPS velocity noise is 0.1 m/s, cruise is above 13 m/s).
const MIN_COURSE_SPEED_M_S: f32 = 3.0;
/// Lowest speed used in the L1 length (assumed, as ArduPlane's floor of its L1 distance).
const MIN_L1_SPEED_M_S: f32 = 5.0;
/// sin of the largest L1 intercept angle (ArduPlane: 45 deg).
const MAX_INTERCEPT_SIN: f32 = core::f32::consts::FRAC_1_SQRT_2;
/// Convergence gain of the loiter vector field (assumed 1: 45 deg inward one radius out).
const LOITER_FIELD_K: f32 = 1.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lateral {
    /// Fly a course (rad from north).
    Bearing { rad: f32 },
    /// Fly along a direction (north, east; unit length).
    Direction { unit_ne: [f32; 2] },
    /// Fly the leg from `from` to `to` (north, east metres in the estimator's frame).
    Leg { from_ne_m: [f32; 2], to_ne_m: [f32; 2] },
    /// Circle `center_ne_m` clockwise at `radius_m` (ArduPlane's loiter direction for a
    /// positive radius).
    Loiter { center_ne_m: [f32; 2], radius_m: f32 },
}

/// The loiter radius flown: `radius_m`, or the smallest circle ROLL_LIMIT_DEG allows at
/// `speed_m_s` if that is larger (ArduPlane's L1 loiter enlarges its radius the same way), m.
pub fn loiter_radius_m(p: &Params, radius_m: f32, speed_m_s: f32) -> f32 {
    let tan_max = f::tanf(p.get(P::ROLL_LIMIT_DEG) * DEG_TO_RAD).max(0.05);
    radius_m.max(speed_m_s * speed_m_s / (GRAVITY_M_S2 * tan_max)).max(1.0)
}

/// Centripetal acceleration of a clockwise circle of `radius_m` at ground speed `gs_m_s`,
/// faded out with the distance `d_m` from the circle (none at the centre or two radii out,
/// where the vector field alone steers): without it the L1 term commands no turn on the
/// circle, and the aircraft settles where its course error makes the turn, outside it. m/s^2.
pub fn loiter_centripetal_m_s2(gs_m_s: f32, d_m: f32, radius_m: f32) -> f32 {
    let fade = (1.0 - (d_m - radius_m).abs() / radius_m).clamp(0.0, 1.0);
    fade * gs_m_s * gs_m_s / radius_m
}

/// The height target (NED down) that makes the climb-rate target (NAV_ALT_P times the height
/// error, below) the pitch stick's: `stick` (-1..1, nose up positive) times FBWB_CLIMB_RATE
/// above or below `down_now_m` (ArduPlane FBWB/CRUISE), m.
pub fn stick_climb_down_m(p: &Params, down_now_m: f32, stick: f32) -> f32 {
    let climb = stick.clamp(-1.0, 1.0) * p.get(P::FBWB_CLIMB_RATE);
    down_now_m - climb / p.get(P::NAV_ALT_P).max(0.01)
}

/// CIRCLE's bank: a third of ROLL_LIMIT_DEG, to the right (ArduPlane's gentle failsafe
/// circle, flown without a position), rad.
pub fn circle_roll_rad(p: &Params) -> f32 {
    p.get(P::ROLL_LIMIT_DEG) * DEG_TO_RAD * (1.0 / 3.0)
}

/// The airspeed the throttle stick (0..1) asks for in FBWB/CRUISE: AIRSPEED_MIN at the bottom,
/// AIRSPEED_MAX at the top (ArduPlane with an airspeed sensor), m/s.
pub fn stick_airspeed_m_s(p: &Params, throttle: f32) -> f32 {
    let (lo, hi) = (p.get(P::AIRSPEED_MIN), p.get(P::AIRSPEED_MAX));
    lo + throttle.clamp(0.0, 1.0) * (hi - lo).max(0.0)
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavTarget {
    pub lateral: Lateral,
    /// Target altitude as NED down, m.
    pub down_m: f32,
    pub airspeed_m_s: f32,
}

/// Estimate and step, bundled (AVR argument note).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NavInput {
    pub pos_ned_m: [f32; 3],
    pub vel_ned_m_s: [f32; 3],
    pub yaw_rad: f32,
    pub airspeed_m_s: f32,
    pub dt_s: f32,
    /// The lowest airspeed target flown ([`crate::control::envelope::Envelope`]), m/s.
    pub min_airspeed_m_s: f32,
}

/// The bearing to the target as NAV_CONTROLLER_OUTPUT reports it: a course, or the direction
/// (north, east; any length) whose angle is worked out only when it is read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TargetBearing {
    Rad(f32),
    Toward([f32; 2]),
}

impl TargetBearing {
    /// Rad from north, in (-pi, pi].
    pub fn rad(&self) -> f32 {
        match *self {
            TargetBearing::Rad(rad) => rad,
            TargetBearing::Toward([n, e]) => f::atan2f(e, n),
        }
    }
}

impl Default for TargetBearing {
    fn default() -> Self {
        TargetBearing::Rad(0.0)
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NavOutput {
    pub roll_rad: f32,
    pub pitch_rad: f32,
    pub throttle: f32,
    /// Bearing to the target (NAV_CONTROLLER_OUTPUT.target_bearing).
    pub target_bearing: TargetBearing,
    /// Distance to the next waypoint, m (0 in bearing mode).
    pub wp_dist_m: f32,
    /// Cross-track error, m (right of the leg positive).
    pub xtrack_m: f32,
    /// Positive: too low.
    pub alt_error_m: f32,
    /// The leg's end is within WP_RADIUS or has been passed.
    pub reached: bool,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Navigator {
    climb_i: f32,
    speed_i: f32,
    pitch_sat: i8,
    thr_sat: i8,
}

impl Navigator {
    pub const fn new() -> Self {
        Navigator { climb_i: 0.0, speed_i: 0.0, pitch_sat: 0, thr_sat: 0 }
    }

    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// Seed the speed integrator (e.g. with the throttle at the end of a transition).
    pub fn set_throttle_integrator(&mut self, p: &Params, value: &f32) {
        let m = p.get(P::THR_SPD_IMAX);
        self.speed_i = value.clamp(-m, m);
    }

    pub fn update(&mut self, p: &Params, t: &NavTarget, s: &NavInput) -> NavOutput {
        let mut out = NavOutput::default();
        let [vn, ve, vd] = s.vel_ned_m_s;
        let gs = f::sqrtf(vn * vn + ve * ve);
        let moving = gs > MIN_COURSE_SPEED_M_S;
        // The course as a unit vector (north, east), if fast enough for one.
        let mut course = moving.then(|| [vn / gs, ve / gs]);
        let v = gs.max(MIN_L1_SPEED_M_S);
        let zeta = p.get(P::NAVL1_DAMPING);
        let l1 = zeta * p.get(P::NAVL1_PERIOD) * v * (1.0 / PI);
        // Lateral acceleration flown on top of the L1 term (the loiter's centripetal part).
        let mut a_ff = 0.0;
        // The L1 reference direction (unit, north and east), and which way to turn when it
        // is behind (None: the shorter way).
        let (want, behind) = match t.lateral {
            Lateral::Bearing { rad } => {
                out.target_bearing = TargetBearing::Rad(rad);
                let (s, c) = f::sincosf(rad);
                ([c, s], None)
            }
            Lateral::Direction { unit_ne } => {
                out.target_bearing = TargetBearing::Toward(unit_ne);
                (unit_ne, None)
            }
            Lateral::Leg { from_ne_m, to_ne_m } => {
                let (tn, te) = (to_ne_m[0] - from_ne_m[0], to_ne_m[1] - from_ne_m[1]);
                let len = f::sqrtf(tn * tn + te * te).max(1e-3);
                let (un, ue) = (tn / len, te / len);
                let (rn, re) = (s.pos_ned_m[0] - from_ne_m[0], s.pos_ned_m[1] - from_ne_m[1]);
                // Right normal of the leg is (-ue, un).
                let xt = -rn * ue + re * un;
                let along = rn * un + re * ue;
                let (dn, de) = (to_ne_m[0] - s.pos_ned_m[0], to_ne_m[1] - s.pos_ned_m[1]);
                out.wp_dist_m = f::sqrtf(dn * dn + de * de);
                out.target_bearing = TargetBearing::Toward([dn, de]);
                out.xtrack_m = xt;
                out.reached = out.wp_dist_m < p.get(P::WP_RADIUS) || along >= len;
                // ArduPlane's L1: the leg turned by the intercept angle nu1 (at most 45 deg)
                // back towards it; too slow for a course, the leg's own direction stands in.
                let sin_nu1 = (-xt / l1).clamp(-MAX_INTERCEPT_SIN, MAX_INTERCEPT_SIN);
                let cos_nu1 = f::sqrtf(1.0 - sin_nu1 * sin_nu1);
                let [cn, ce] = *course.get_or_insert([un, ue]);
                // Its eta = nu1 - nu2 is not wrapped: flying away from the leg, the turn is
                // to the left when the velocity points right of the leg, and the other way.
                let right_of_leg = -cn * ue + ce * un >= 0.0;
                (
                    [un * cos_nu1 - ue * sin_nu1, ue * cos_nu1 + un * sin_nu1],
                    Some(if right_of_leg { -1.0 } else { 1.0 }),
                )
            }
            Lateral::Loiter { center_ne_m, radius_m } => {
                let (rn, re) = (s.pos_ned_m[0] - center_ne_m[0], s.pos_ned_m[1] - center_ne_m[1]);
                let d = f::sqrtf(rn * rn + re * re);
                let r = loiter_radius_m(p, radius_m, s.airspeed_m_s.max(t.airspeed_m_s));
                a_ff = loiter_centripetal_m_s2(gs, d, r);
                out.wp_dist_m = d;
                out.target_bearing = TargetBearing::Toward([-rn, -re]);
                out.xtrack_m = d - r;
                out.reached = d < r + p.get(P::WP_RADIUS);
                // Vector field (Nelson et al. 2007): the course is the clockwise tangent,
                // turned inward by atan(k (d - r) / r): towards the centre far out, outward
                // inside the circle. At the centre any tangent will do: north's.
                let (radial_n, radial_e) = if d > 1e-3 { (rn / d, re / d) } else { (1.0, 0.0) };
                let (k, h) = (LOITER_FIELD_K * (d - r), r);
                let l = f::sqrtf(k * k + h * h).max(1e-3);
                let (cos_in, sin_in) = (h / l, k / l);
                // The clockwise tangent (-radial_e, radial_n), turned right by the angle.
                (
                    [-radial_e * cos_in - radial_n * sin_in, radial_n * cos_in - radial_e * sin_in],
                    None,
                )
            }
        };
        // Too slow for a course: the yaw's direction stands in (on a leg, the leg's).
        let course = course.unwrap_or_else(|| {
            let (s, c) = f::sincosf(s.yaw_rad);
            [c, s]
        });
        let sin_eta = sin_towards(course, want, behind);
        let a_lat = 4.0 * zeta * zeta * v * v / l1 * sin_eta + a_ff;
        let roll_max = p.get(P::ROLL_LIMIT_DEG) * DEG_TO_RAD;
        out.roll_rad = f::atan2f(a_lat, GRAVITY_M_S2).clamp(-roll_max, roll_max);

        // Vertical: altitude error -> climb target -> flight-path angle + PI -> pitch.
        let alt_err = s.pos_ned_m[2] - t.down_m;
        out.alt_error_m = alt_err;
        let climb_t = (p.get(P::NAV_ALT_P) * alt_err)
            .clamp(-p.get(P::TECS_SINK_MAX), p.get(P::TECS_CLMB_MAX));
        let climb = -vd;
        let va = s.airspeed_m_s.max(p.get(P::AIRSPEED_MIN));
        let gamma = f::asinf((climb_t / va).clamp(-0.5, 0.5));
        let e_climb = climb_t - climb;
        let di = p.get(P::NAV_VZ_I) * e_climb * s.dt_s;
        if !((di > 0.0 && self.pitch_sat > 0) || (di < 0.0 && self.pitch_sat < 0)) {
            let m = p.get(P::NAV_VZ_IMAX);
            self.climb_i = (self.climb_i + di).clamp(-m, m);
        }
        let pitch = p.get(P::PTCH_TRIM_DEG) * DEG_TO_RAD
            + gamma
            + p.get(P::NAV_VZ_P) * e_climb
            + self.climb_i;
        let (pmin, pmax) =
            (p.get(P::PTCH_LIM_MIN_DEG) * DEG_TO_RAD, p.get(P::PTCH_LIM_MAX_DEG) * DEG_TO_RAD);
        self.pitch_sat = if pitch >= pmax {
            1
        } else if pitch <= pmin {
            -1
        } else {
            0
        };
        out.pitch_rad = pitch.clamp(pmin, pmax);

        // Speed: PI on the airspeed error around the trim throttle, climb feed-forward.
        let v_min = s.min_airspeed_m_s;
        let v_t = t.airspeed_m_s.clamp(v_min, p.get(P::AIRSPEED_MAX).max(v_min));
        let e_v = v_t - s.airspeed_m_s;
        let di = p.get(P::THR_SPD_I) * e_v * s.dt_s;
        if !((di > 0.0 && self.thr_sat > 0) || (di < 0.0 && self.thr_sat < 0)) {
            let m = p.get(P::THR_SPD_IMAX);
            self.speed_i = (self.speed_i + di).clamp(-m, m);
        }
        let thr = p.get(P::TRIM_THROTTLE)
            + p.get(P::THR_SPD_P) * e_v
            + self.speed_i
            + p.get(P::THR_CLMB_FF) * climb_t;
        let (tmin, tmax) = (p.get(P::THR_MIN), p.get(P::THR_MAX));
        self.thr_sat = if thr >= tmax {
            1
        } else if thr <= tmin {
            -1
        } else {
            0
        };
        out.throttle = thr.clamp(tmin, tmax);
        out
    }
}

/// sin of the angle from the unit direction `from` to the unit direction `to` (right, that is
/// clockwise seen from above, positive), as the angle limited to +-90 deg gives it: when `to`
/// is behind, `behind`, or by default the sign of the shorter turn.
fn sin_towards(from: [f32; 2], to: [f32; 2], behind: Option<f32>) -> f32 {
    let sin = from[0] * to[1] - from[1] * to[0];
    let cos = from[0] * to[0] + from[1] * to[1];
    if cos >= 0.0 {
        sin
    } else {
        behind.unwrap_or(if sin >= 0.0 { 1.0 } else { -1.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::wrap_pi;
    use core::f32::consts::FRAC_PI_2;

    fn level(vn: f32, ve: f32) -> NavInput {
        NavInput {
            pos_ned_m: [0.0, 0.0, -200.0],
            vel_ned_m_s: [vn, ve, 0.0],
            yaw_rad: f::atan2f(ve, vn),
            airspeed_m_s: 20.0,
            dt_s: 0.02,
            min_airspeed_m_s: crate::control::envelope::min_airspeed_m_s(&Params::defaults()),
        }
    }

    fn bearing(rad: f32, down_m: f32) -> NavTarget {
        NavTarget { lateral: Lateral::Bearing { rad }, down_m, airspeed_m_s: 20.0 }
    }

    #[test]
    fn bearing_error_banks_towards_the_target_and_saturates() {
        let p = Params::defaults();
        let mut n = Navigator::new();
        // Flying north, target 30 deg right: bank right.
        let o = n.update(&p, &bearing(0.5, -200.0), &level(20.0, 0.0));
        assert!(o.roll_rad > 0.05, "{o:?}");
        // Flying east (90 deg), target north: bank left, at the limit.
        let o = n.update(&p, &bearing(0.0, -200.0), &level(0.0, 20.0));
        assert!((o.roll_rad + p.get(P::ROLL_LIMIT_DEG) * DEG_TO_RAD).abs() < 1e-5, "{o:?}");
        // On course: wings level.
        let o = n.update(&p, &bearing(0.0, -200.0), &level(20.0, 0.0));
        assert!(o.roll_rad.abs() < 1e-4);
    }

    #[test]
    fn altitude_error_gives_a_saturated_pitch_up() {
        let p = Params::defaults();
        let mut n = Navigator::new();
        let trim = n.update(&p, &bearing(0.0, -200.0), &level(20.0, 0.0)).pitch_rad;
        assert!((trim - p.get(P::PTCH_TRIM_DEG) * DEG_TO_RAD).abs() < 1e-4);
        let o = n.update(&p, &bearing(0.0, -220.0), &level(20.0, 0.0));
        assert!(o.pitch_rad > trim + 0.05 && o.alt_error_m > 19.0, "{o:?}");
        assert!(o.pitch_rad <= p.get(P::PTCH_LIM_MAX_DEG) * DEG_TO_RAD + 1e-6);
        let o = n.update(&p, &bearing(0.0, 0.0), &level(20.0, 0.0));
        assert!(o.pitch_rad < 0.0, "too high: nose down {o:?}");
        assert!(o.pitch_rad >= p.get(P::PTCH_LIM_MIN_DEG) * DEG_TO_RAD - 1e-6);
    }

    #[test]
    fn slow_means_more_throttle_and_windup_stops_at_the_limit() {
        let p = Params::defaults();
        let mut n = Navigator::new();
        let mut s = level(20.0, 0.0);
        let o = n.update(&p, &bearing(0.0, -200.0), &s);
        assert!((o.throttle - p.get(P::TRIM_THROTTLE)).abs() < 1e-4);
        s.airspeed_m_s = 14.0;
        let o = n.update(&p, &bearing(0.0, -200.0), &s);
        assert!(o.throttle > p.get(P::TRIM_THROTTLE) + 0.1, "{o:?}");
        s.airspeed_m_s = 5.0;
        for _ in 0..10_000 {
            n.update(&p, &bearing(0.0, -200.0), &s);
        }
        // Pinned at THR_MAX: the integrator stopped growing long before its bound.
        assert!(n.speed_i < p.get(P::THR_SPD_IMAX));
    }

    #[test]
    fn leg_guidance_steers_back_onto_the_track_and_detects_arrival() {
        let p = Params::defaults();
        let mut n = Navigator::new();
        let leg = NavTarget {
            lateral: Lateral::Leg { from_ne_m: [0.0, 0.0], to_ne_m: [500.0, 0.0] },
            down_m: -200.0,
            airspeed_m_s: 20.0,
        };
        // 40 m right (east) of a northbound leg, flying north: bank left.
        let mut s = level(20.0, 0.0);
        s.pos_ned_m = [100.0, 40.0, -200.0];
        let o = n.update(&p, &leg, &s);
        assert!(o.roll_rad < -0.05 && (o.xtrack_m - 40.0).abs() < 1e-3, "{o:?}");
        assert!(!o.reached && (o.wp_dist_m - 401.99).abs() < 0.1);
        // Left of it: bank right.
        s.pos_ned_m = [100.0, -40.0, -200.0];
        assert!(n.update(&p, &leg, &s).roll_rad > 0.05);
        // On the track, converging at 45 deg from the left: already turning back (lead).
        s.pos_ned_m = [100.0, 0.0, -200.0];
        s.vel_ned_m_s = [14.1, 14.1, 0.0];
        assert!(n.update(&p, &leg, &s).roll_rad < -0.05);
        // Inside the acceptance radius, or past the end.
        s.pos_ned_m = [490.0, 0.0, -200.0];
        assert!(n.update(&p, &leg, &s).reached);
        s.pos_ned_m = [520.0, 300.0, -200.0];
        assert!(n.update(&p, &leg, &s).reached);
    }

    #[test]
    fn loiter_flies_the_clockwise_tangent_and_turns_in_from_outside() {
        let p = Params::defaults();
        let mut n = Navigator::new();
        let lo = |r| NavTarget {
            lateral: Lateral::Loiter { center_ne_m: [0.0, 0.0], radius_m: r },
            down_m: -200.0,
            airspeed_m_s: 20.0,
        };
        // On the circle north of the centre, flying east (clockwise) at 15 m/s: the circle's
        // own bank, atan(v^2 / (g r)) = 20.9 deg, to the right.
        let mut s = level(0.0, 15.0);
        s.airspeed_m_s = 15.0;
        s.pos_ned_m = [60.0, 0.0, -200.0];
        let o = n.update(&p, &NavTarget { airspeed_m_s: 15.0, ..lo(60.0) }, &s);
        let bank = f::atan2f(15.0 * 15.0, GRAVITY_M_S2 * 60.0);
        assert!((o.roll_rad - bank).abs() < 0.01 && o.reached, "{o:?}");
        assert!(o.xtrack_m.abs() < 1e-3, "{o:?}");
        let mut s = level(0.0, 20.0);
        // Far north, flying east: turn right towards the centre (south).
        s.pos_ned_m = [600.0, 0.0, -200.0];
        let o = n.update(&p, &lo(60.0), &s);
        assert!(o.roll_rad > 0.1 && !o.reached, "{o:?}");
        // Flying west on the circle (anticlockwise): hard turn.
        s = level(0.0, -20.0);
        s.pos_ned_m = [60.0, 0.0, -200.0];
        assert!(n.update(&p, &lo(60.0), &s).roll_rad.abs() > 0.3);
    }

    #[test]
    fn pitch_stick_sets_the_climb_rate_target_and_throttle_the_airspeed() {
        let p = Params::defaults();
        let mut n = Navigator::new();
        let climb_target = |n: &mut Navigator, stick: f32| {
            let t = NavTarget {
                lateral: Lateral::Bearing { rad: 0.0 },
                down_m: stick_climb_down_m(&p, -200.0, stick),
                airspeed_m_s: 18.0,
            };
            let mut s = level(18.0, 0.0);
            s.pos_ned_m = [0.0, 0.0, -200.0];
            let o = n.update(&p, &t, &s);
            // The height error the navigator turns into its climb target.
            o.alt_error_m * p.get(P::NAV_ALT_P)
        };
        // Full back: FBWB_CLIMB_RATE (2 m/s) up; half forward: 1 m/s down; centred: none.
        assert!((climb_target(&mut n, 1.0) - 2.0).abs() < 1e-4);
        assert!((climb_target(&mut n, -0.5) + 1.0).abs() < 1e-4);
        assert_eq!(climb_target(&mut n, 0.0), 0.0);
        assert!((climb_target(&mut n, 3.0) - 2.0).abs() < 1e-4, "stick clamped");
        assert_eq!(stick_airspeed_m_s(&p, 0.0), p.get(P::AIRSPEED_MIN));
        assert_eq!(stick_airspeed_m_s(&p, 1.0), p.get(P::AIRSPEED_MAX));
        assert!((stick_airspeed_m_s(&p, 0.5) - 18.25).abs() < 1e-4);
        // CIRCLE: ROLL_LIMIT_DEG 30 / 3.
        assert!((circle_roll_rad(&p) - 10.0 * DEG_TO_RAD).abs() < 1e-6);
    }

    #[test]
    fn loiter_radius_grows_to_what_the_bank_limit_allows() {
        let p = Params::defaults();
        // ROLL_LIMIT_DEG 30: 15 m/s turns on 39.7 m, so 60 m stands; 20 m/s needs 70.6 m.
        assert_eq!(loiter_radius_m(&p, 60.0, 15.0), 60.0);
        let r = loiter_radius_m(&p, 60.0, 20.0);
        assert!((r - 70.6).abs() < 0.1, "{r}");
        // A zero radius still makes a circle.
        assert!(loiter_radius_m(&p, 0.0, 0.0) >= 1.0);
    }

    #[test]
    fn loiter_centripetal_part_fades_away_from_the_circle() {
        let full = 20.0 * 20.0 / 80.0;
        assert!((loiter_centripetal_m_s2(20.0, 80.0, 80.0) - full).abs() < 1e-4);
        assert!((loiter_centripetal_m_s2(20.0, 120.0, 80.0) - 0.5 * full).abs() < 1e-4);
        assert_eq!(loiter_centripetal_m_s2(20.0, 0.0, 80.0), 0.0);
        assert_eq!(loiter_centripetal_m_s2(20.0, 400.0, 80.0), 0.0);
    }

    /// The L1 law written with the angles themselves (atan2, asin, sin), as ArduPlane writes
    /// it: the roll reference the vector form must give.
    fn roll_from_angles(p: &Params, t: &NavTarget, s: &NavInput) -> f32 {
        let [vn, ve, _] = s.vel_ned_m_s;
        let gs = f::sqrtf(vn * vn + ve * ve);
        let course = if gs > MIN_COURSE_SPEED_M_S { f::atan2f(ve, vn) } else { s.yaw_rad };
        let v = gs.max(MIN_L1_SPEED_M_S);
        let zeta = p.get(P::NAVL1_DAMPING);
        let l1 = zeta * p.get(P::NAVL1_PERIOD) * v / PI;
        let mut a_ff = 0.0;
        let eta = match t.lateral {
            Lateral::Bearing { rad } => wrap_pi(rad - course),
            Lateral::Direction { unit_ne } => wrap_pi(f::atan2f(unit_ne[1], unit_ne[0]) - course),
            Lateral::Leg { from_ne_m, to_ne_m } => {
                let (tn, te) = (to_ne_m[0] - from_ne_m[0], to_ne_m[1] - from_ne_m[1]);
                let len = f::sqrtf(tn * tn + te * te);
                let (un, ue) = (tn / len, te / len);
                let (rn, re) = (s.pos_ned_m[0] - from_ne_m[0], s.pos_ned_m[1] - from_ne_m[1]);
                let xt = -rn * ue + re * un;
                let nu2 = if gs > MIN_COURSE_SPEED_M_S {
                    f::atan2f(-vn * ue + ve * un, vn * un + ve * ue)
                } else {
                    0.0
                };
                f::asinf((-xt / l1).clamp(-MAX_INTERCEPT_SIN, MAX_INTERCEPT_SIN)) - nu2
            }
            Lateral::Loiter { center_ne_m, radius_m } => {
                let (rn, re) = (s.pos_ned_m[0] - center_ne_m[0], s.pos_ned_m[1] - center_ne_m[1]);
                let d = f::sqrtf(rn * rn + re * re);
                let r = loiter_radius_m(p, radius_m, s.airspeed_m_s.max(t.airspeed_m_s));
                a_ff = loiter_centripetal_m_s2(gs, d, r);
                let want = f::atan2f(re, rn) + FRAC_PI_2 + f::atan2f(LOITER_FIELD_K * (d - r), r);
                wrap_pi(want - course)
            }
        };
        let a = 4.0 * zeta * zeta * v * v / l1 * f::sinf(eta.clamp(-FRAC_PI_2, FRAC_PI_2)) + a_ff;
        let roll_max = p.get(P::ROLL_LIMIT_DEG) * DEG_TO_RAD;
        f::atan2f(a, GRAVITY_M_S2).clamp(-roll_max, roll_max)
    }

    #[test]
    fn the_vector_form_flies_the_angles_of_the_l1_law() {
        let p = Params::defaults();
        let leg = Lateral::Leg { from_ne_m: [-50.0, 30.0], to_ne_m: [400.0, 120.0] };
        let loiter = Lateral::Loiter { center_ne_m: [20.0, -10.0], radius_m: 60.0 };
        let unit = |a: f32| [f::cosf(a), f::sinf(a)];
        let dir = Lateral::Direction { unit_ne: unit(2.0) };
        let mut worst = 0.0f32;
        // Positions around the leg and the circle, velocities of every direction and of
        // 1-25 m/s (below MIN_COURSE_SPEED_M_S the yaw stands in for the course).
        for lateral in [leg, loiter, dir] {
            for i in 0..12 {
                for j in 0..12 {
                    for k in 0..24 {
                        let pos = [-200.0 + 40.0 * i as f32, -220.0 + 40.0 * j as f32, -100.0];
                        let course = k as f32 * (2.0 * PI / 24.0) + 0.01;
                        let speed = [1.0, 8.0, 15.0, 25.0][(i + j + k) % 4];
                        let [cn, ce] = unit(course);
                        let s = NavInput {
                            pos_ned_m: pos,
                            vel_ned_m_s: [speed * cn, speed * ce, 0.0],
                            yaw_rad: course - 0.2,
                            airspeed_m_s: 18.0,
                            dt_s: 0.1,
                            min_airspeed_m_s: crate::control::envelope::min_airspeed_m_s(&p),
                        };
                        let t = NavTarget { lateral, down_m: -100.0, airspeed_m_s: 18.0 };
                        let got = Navigator::new().update(&p, &t, &s).roll_rad;
                        let want = roll_from_angles(&p, &t, &s);
                        worst = worst.max((got - want).abs());
                    }
                }
            }
        }
        // Rounding only (f32 over angles of a few radians).
        assert!(worst < 1e-4, "largest roll difference {worst} rad");
    }
}
