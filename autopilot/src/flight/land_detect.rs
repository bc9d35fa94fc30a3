//! Touchdown detection for the hover modes: the controller asks to descend (or to hold while
//! the throttle stick is down), yet the vehicle does not move vertically and the thrust demand
//! is well below hover: the ground carries the weight. All three for LAND_DET_TIME (as
//! ArduCopter's land detector, without a range finder), and the height held within
//! `HEIGHT_BAND_M` over that time (as ArduPlane's QuadPlane detector holds it).
//!
//! The thrust is then taken down to a floor (ArduCopter's and ArduPlane's detectors want
//! the throttle at its lower limit): once the conditions have held for `MAYBE_S` the
//! [`thrust_ceiling_n`](LandDetector::thrust_ceiling_n) falls from `THRUST_FRACTION` to
//! `FLOOR_SHARE` of hover over `RAMP_S`, and the touchdown is confirmed no earlier than
//! `HOLD_S` after that (LAND_DET_TIME is at least 1 s). An aircraft the wing and a gust hold just above the gear at a low
//! thrust sinks then and restarts the timer; one on its gear is pressed onto it, so the
//! disarm comes with the weight on the ground (vtol-mission, 8 m/s from 270 deg with 1.5 m/s
//! turbulence, seed 3, disarmed bouncing on a lightly loaded gear at 0.4 x hover thrust).
//!
//! With a position fix the horizontal speed must stay under `HORIZ_SPEED_M_S` too (ArduCopter
//! asks for little motion): the gear's friction holds the aircraft against the wind, while in
//! the air at the floor thrust the wing's drag and the gusts carry it off. Without that test a
//! wing in 11 m/s of head wind held the aircraft level at the floor thrust 4.7 m up (the same
//! mission from 315 deg, seed 1).
//!
//! Away from home's height (more than `HOME_BAND_M` from it, or from the origin before home
//! is set) the conditions must hold `AWAY_TIME_FACTOR` times LAND_DET_TIME: without a range
//! finder the estimated height above home is the one hint of where the ground is, and a wing
//! in gusty wind can carry all the weight. In vtol-mission, 8 m/s from 135 deg with 1.5 m/s
//! turbulence (seed 2, NAVL1_DAMPING 0.78, 0.80 or 0.85), an updraft held the aircraft
//! 2.6-4.7 m up at the floor thrust, level, under 0.4 m/s and within the height band for the
//! 1.5 s, and it disarmed there; the estimate put it 2.6 m above home. A landing on ground
//! higher or lower than home (a hill, a baro that drifted) is not refused, only slower.
//!
//! Why the height: in a strong wind the wing and the rotors' translational lift carry much
//! of the weight, so the thrust demand is low in the air too, and a slow sink inside the speed
//! threshold once disarmed a landing 1.2 m up (vtol-mission, 8 m/s from 180 deg with 1.5 m/s
//! turbulence); 0.2 m/s of sink for the 1.5 s moves the height 0.3 m.

use crate::params::{ParamId as P, Params};

/// Thrust below this fraction of the hover thrust counts as "ground carries the weight"
/// (assumed; ArduCopter uses a similar throttle-below-hover test).
const THRUST_FRACTION: f32 = 0.8;
/// Largest change of the estimated height over LAND_DET_TIME on the ground, m (assumed: the
/// estimate's wander on the gear is a few centimetres; ArduPlane uses a band of this size).
const HEIGHT_BAND_M: f32 = 0.15;
/// How long the conditions hold before a touchdown counts as likely, s (ArduCopter's
/// land-complete-maybe trigger, 0.2 s): the gear may carry the weight, so the accelerometer's
/// horizontal reading is the ground's friction, not the air's drag.
const MAYBE_S: f32 = 0.2;
/// Largest horizontal speed on the gear, m/s (assumed: the estimate's GPS noise on the gear
/// reached 0.2 m/s in the gusty runs above; in the air it passed 0.6 within a second).
const HORIZ_SPEED_M_S: f32 = 0.4;
/// Where the thrust ceiling ends, a share of the hover thrust (assumed: the gear then
/// carries at least half the weight, and the rotors keep the authority to hold the attitude
/// against the wind's moments on the gear; at the vertical loop's floor, 0.2, a 6 m/s head
/// wind pitched the aircraft 11.6 deg nose-down about its front gear).
const FLOOR_SHARE: f32 = 0.5;
/// How long the thrust ceiling takes from `THRUST_FRACTION` to `FLOOR_SHARE` of hover,
/// s (assumed: quick against the vertical loop's own wind-down, 1 m/s2 per s at
/// Q_LAND_SPEED, slow enough not to drop the aircraft).
const RAMP_S: f32 = 0.5;
/// Least time at the floor before a touchdown is confirmed, s (assumed: several periods of
/// a bounce on the gear's spring).
const HOLD_S: f32 = 0.3;
/// Largest difference between the estimated height and home's where the ground is taken to
/// be home's height, m (assumed: the baro-led height estimate came back to within 0.05 m of
/// home on the gear after the 270 s turbulence missions; a real baro drifts more, and a
/// larger difference only makes the touchdown slower).
const HOME_BAND_M: f32 = 1.0;
/// LAND_DET_TIME is this many times longer away from home's height (assumed: at 8 m/s with
/// 1.5 m/s RMS turbulence the aircraft held 2.6 m up within the conditions for 1.5 s, never
/// for much longer; a landing on a hill waits 4.5 s more).
const AWAY_TIME_FACTOR: f32 = 4.0;
// LAND_DET_TIME's least value (params.rs) covers the likely phase, the ramp and the hold.
const _: () = assert!(MAYBE_S + RAMP_S + HOLD_S <= 1.0);

/// What the detector looks at, each medium step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandInputs {
    pub descent_commanded: bool,
    pub vel_down_m_s: f32,
    /// The square of the horizontal speed estimate, m2/s2; 0 without a position fix (the
    /// dead-reckoned velocity is no sign of contact).
    pub horiz_speed_sq_m2_s2: f32,
    /// The estimated height (NED down), m.
    pub down_m: f32,
    /// The estimated height above home (above the origin before home is set), m.
    pub above_home_m: f32,
    pub thrust_n: f32,
    pub hover_thrust_n: f32,
    pub dt_s: f32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LandDetector {
    timer_s: f32,
    /// The height when the conditions began to hold.
    start_down_m: f32,
}

impl LandDetector {
    pub fn reset(&mut self) {
        self.timer_s = 0.0;
    }

    /// One medium-rate step. Returns true when touchdown is confirmed.
    pub fn update(&mut self, p: &Params, s: &LandInputs) -> bool {
        let LandInputs {
            descent_commanded,
            vel_down_m_s,
            horiz_speed_sq_m2_s2,
            down_m,
            above_home_m,
            thrust_n,
            hover_thrust_n,
            dt_s,
        } = *s;
        let still = vel_down_m_s.abs() < p.get(P::LAND_DET_VZ)
            && horiz_speed_sq_m2_s2 < HORIZ_SPEED_M_S * HORIZ_SPEED_M_S;
        let light = thrust_n < THRUST_FRACTION * hover_thrust_n;
        if self.timer_s == 0.0 || (down_m - self.start_down_m).abs() > HEIGHT_BAND_M {
            self.timer_s = 0.0;
            self.start_down_m = down_m;
        }
        if descent_commanded && still && light {
            self.timer_s += dt_s;
        } else {
            self.timer_s = 0.0;
        }
        // LAND_DET_TIME's least value, 1 s, covers MAYBE_S + RAMP_S + HOLD_S.
        let away = above_home_m.abs() > HOME_BAND_M;
        self.timer_s >= p.get(P::LAND_DET_TIME) * if away { AWAY_TIME_FACTOR } else { 1.0 }
    }

    /// The most thrust a descent may ask for once a touchdown is likely
    /// ([`maybe`](Self::maybe)), N: falling from `THRUST_FRACTION` of hover to the floor.
    pub fn thrust_ceiling_n(&self, hover_thrust_n: f32) -> f32 {
        let k = ((self.timer_s - MAYBE_S) * (1.0 / RAMP_S)).min(1.0);
        hover_thrust_n * (THRUST_FRACTION + (FLOOR_SHARE - THRUST_FRACTION) * k)
    }

    /// The conditions have held for `MAYBE_S`: probably on the gear.
    pub fn maybe(&self) -> bool {
        self.timer_s >= MAYBE_S
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Still at home's height, descending commanded, at `thrust_n` of a 49.4 N hover: the
    /// tests change what they are about.
    fn still(thrust_n: f32, dt_s: f32) -> LandInputs {
        LandInputs {
            descent_commanded: true,
            vel_down_m_s: 0.0,
            horiz_speed_sq_m2_s2: 0.0,
            above_home_m: 0.0,
            down_m: 0.0,
            thrust_n,
            hover_thrust_n: 49.4,
            dt_s,
        }
    }

    #[test]
    fn needs_all_conditions_for_the_whole_time() {
        let p = Params::defaults();
        let mut d = LandDetector::default();
        let hover = 49.4;
        let inp = |vd: f32, thrust: f32| LandInputs { vel_down_m_s: vd, ..still(thrust, 0.1) };
        // Descending normally: never.
        for _ in 0..100 {
            assert!(!d.update(&p, &inp(0.5, hover)));
        }
        // Stopped but still at hover thrust (holding in the air): never.
        for _ in 0..100 {
            assert!(!d.update(&p, &inp(0.0, hover)));
        }
        // On the ground: after LAND_DET_TIME.
        let steps = (p.get(P::LAND_DET_TIME) / 0.1) as usize;
        for _ in 0..steps - 1 {
            assert!(!d.update(&p, &inp(0.0, 20.0)));
        }
        assert!(d.update(&p, &inp(0.05, 20.0)) || d.update(&p, &inp(0.0, 20.0)));
    }

    /// Once likely, the ceiling falls to the floor; confirmation waits for the floor, and a
    /// sink at the lowered thrust (held in the air, not on the gear) restarts it all.
    #[test]
    fn the_thrust_goes_to_its_floor_before_the_touchdown_counts() {
        let mut p = Params::defaults();
        p.set(P::LAND_DET_TIME, 1.0).unwrap();
        let hover: f32 = 49.4;
        let mut d = LandDetector::default();
        let step = |d: &mut LandDetector, vd: f32| {
            let ceiling = if d.maybe() { d.thrust_ceiling_n(hover) } else { f32::INFINITY };
            let thrust = (0.5_f32 * hover).min(ceiling);
            let s = LandInputs { vel_down_m_s: vd, ..still(thrust, 0.01) };
            (d.update(&p, &s), thrust)
        };
        assert!(!d.maybe());
        let mut t = 0.0;
        loop {
            let (done, thrust) = step(&mut d, 0.0);
            t += 0.01;
            if done {
                assert!(thrust <= FLOOR_SHARE * hover + 1e-3, "{thrust}");
                break;
            }
        }
        // The shortest LAND_DET_TIME does not skip the ramp and the hold.
        assert!(t >= MAYBE_S + RAMP_S + HOLD_S - 0.02, "{t}");
        // Held up: the sink at the lowered thrust restarts the timer and lifts the ceiling.
        let mut d = LandDetector::default();
        for _ in 0..50 {
            assert!(!step(&mut d, 0.0).0);
        }
        assert!(d.thrust_ceiling_n(hover) < THRUST_FRACTION * hover);
        assert!(!step(&mut d, 0.6).0);
        assert!(!d.maybe());
    }

    /// Level on the wing at a low thrust but carried along by the wind: not on the gear.
    #[test]
    fn drifting_sideways_is_not_a_touchdown() {
        let p = Params::defaults();
        let mut d = LandDetector::default();
        for i in 0..300 {
            let s = LandInputs {
                // A gust every 0.5 s.
                horiz_speed_sq_m2_s2: if i % 50 < 5 { 0.36 } else { 0.01 },
                down_m: -4.7,
                ..still(10.0, 0.01)
            };
            assert!(!d.update(&p, &s), "at step {i}");
        }
    }

    /// Held on the wing above home's height, inside every other condition: confirmed only
    /// after `AWAY_TIME_FACTOR` x LAND_DET_TIME (a landing on a hill), at home's height after
    /// LAND_DET_TIME.
    #[test]
    fn away_from_home_height_the_touchdown_takes_longer() {
        let p = Params::defaults();
        let t = p.get(P::LAND_DET_TIME);
        let steps_to_confirm = |above_home_m: f32| {
            let mut d = LandDetector::default();
            (1..100_000)
                .find(|_| {
                    let s = LandInputs { down_m: -above_home_m, above_home_m, ..still(10.0, 0.01) };
                    d.update(&p, &s)
                })
                .unwrap() as f32
                * 0.01
        };
        for h in [0.0, HOME_BAND_M - 0.1, -(HOME_BAND_M - 0.1)] {
            assert!((steps_to_confirm(h) - t).abs() < 0.02, "{h} m");
        }
        for h in [2.6, -5.0, 20.0] {
            assert!((steps_to_confirm(h) - AWAY_TIME_FACTOR * t).abs() < 0.02, "{h} m");
        }
    }

    /// Floating down slowly on the wing with the thrust low: the speed is inside
    /// LAND_DET_VZ, but the height moves out of the band and restarts the timer.
    #[test]
    fn a_slow_sink_is_not_a_touchdown() {
        let p = Params::defaults();
        let mut d = LandDetector::default();
        let mut down = -1.5;
        for _ in 0..200 {
            down += 0.2 * 0.1;
            let s = LandInputs { vel_down_m_s: 0.2, down_m: down, ..still(15.0, 0.1) };
            assert!(!d.update(&p, &s), "at {down} m");
        }
    }
}
