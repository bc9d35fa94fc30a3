//! The wing against the wind: the learnt wind (`NavEstimate::wind_ne_m_s`, from the pitot and
//! the GPS on the wing) against the cruise airspeed. A wind that is a large share of the
//! airspeed leaves little ground speed into it: a survey that carries on downwind may find the
//! way home slower than its battery, and the hover landing at the end is near the hover's own
//! limit (about 12 m/s across for this airframe, [`super::hover_limit`]). ArduPlane has no such
//! failsafe (its users watch the wind on the ground station and fly RTL); an autonomous flight
//! here says so and returns while home is still upwind within reach, and lands where it is when
//! it cannot get home at all, instead of drifting away.
//!
//! - Wind above `LIMIT_SHARE` x AIRSPEED_CRUISE for `HOLD_S` in an autonomous fixed-wing mode
//!   (AUTO, GUIDED, LOITER, CIRCLE, CRUISE, FBWB, THERMAL, TAKEOFF on the wing): RTL ("Wind
//!   over the limit: RTL"); the pilot's attitude modes (MANUAL, ACRO, STABILIZE, FBWA) are
//!   left to the pilot.
//! - In RTL (or when the return would start), the ground speed the cruise airspeed makes good
//!   towards home in that wind below `HOME_SPEED_MIN_M_S` for `HOLD_S`: QLAND where it is
//!   ("Wind: no way home: QLAND").
//!
//! AIRSPEED_CRUISE is an equivalent airspeed and the wind a true one: at the field heights of
//! this airframe (a few hundred metres) TAS is 2-4 % above EAS, so the limit is that much on
//! the cautious side.

use super::{Action, Situation};
use crate::math::f;
use crate::texts;
use crate::types::FlightMode;

/// Share of AIRSPEED_CRUISE above which the wind is beyond the aircraft (assumed: 0.6 x 18 m/s
/// = 10.8 m/s, between the survey's 8 m/s envelope, which completes, and the hover's 12 m/s
/// limit for the landing at home; into it the wing still makes 7 m/s good).
pub const LIMIT_SHARE: f32 = 0.6;
/// Ground speed towards home below which the return cannot make good progress, m/s (assumed:
/// a 1 km way home in over 8 minutes).
pub const HOME_SPEED_MIN_M_S: f32 = 2.0;
/// How long a condition must hold, s: the learnt wind is already a slow filter, this keeps a
/// gust's overshoot or a turn's transient out.
pub const HOLD_S: f32 = 10.0;

/// What the wind limit looks at, each medium step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindInput {
    /// Learnt wind, north/east, m/s (zero until the estimator has learnt one).
    pub wind_ne_m_s: [f32; 2],
    /// From the vehicle to home (or the rally point), north/east, m; `None` without home.
    pub to_home_ne_m: Option<[f32; 2]>,
    /// AIRSPEED_CRUISE, m/s.
    pub cruise_m_s: f32,
    pub dt_s: f32,
}

/// Ground speed (m/s) that airspeed `va` makes good along unit vector `u` in wind `w`:
/// the crab angle takes the cross wind, the wind along adds or subtracts; negative when the
/// cross wind alone is beyond the airspeed.
pub fn ground_speed_along(va: f32, w: [f32; 2], u: [f32; 2]) -> f32 {
    let along = w[0] * u[0] + w[1] * u[1];
    let cross = w[0] * u[1] - w[1] * u[0];
    let left = va * va - cross * cross;
    if left <= 0.0 {
        return -f::sqrtf(-left);
    }
    f::sqrtf(left) + along
}

/// Timers of the two conditions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindLimit {
    over_s: f32,
    no_way_s: f32,
}

fn autonomous_fw(s: &Situation) -> bool {
    match s.mode {
        FlightMode::Auto
        | FlightMode::Guided
        | FlightMode::Loiter
        | FlightMode::Circle
        | FlightMode::Cruise
        | FlightMode::Fbwb
        | FlightMode::Thermal
        | FlightMode::Takeoff => s.fixed_wing,
        _ => false,
    }
}

impl WindLimit {
    pub fn check(&mut self, i: &WindInput, s: &Situation) -> Option<Action> {
        let w = i.wind_ne_m_s;
        let speed = f::sqrtf(w[0] * w[0] + w[1] * w[1]);
        let watching = s.flying && s.fixed_wing && !s.landing;
        let returning = s.mode == FlightMode::Rtl;
        let over =
            watching && (autonomous_fw(s) || returning) && speed > LIMIT_SHARE * i.cruise_m_s;
        let home_speed = i.to_home_ne_m.and_then(|d| {
            let dist = f::sqrtf(d[0] * d[0] + d[1] * d[1]);
            (dist > 1.0).then(|| ground_speed_along(i.cruise_m_s, w, [d[0] / dist, d[1] / dist]))
        });
        let no_way = over && home_speed.is_some_and(|v| v < HOME_SPEED_MIN_M_S);
        self.over_s = if over { self.over_s + i.dt_s } else { 0.0 };
        self.no_way_s = if no_way { self.no_way_s + i.dt_s } else { 0.0 };
        if self.no_way_s >= HOLD_S {
            self.no_way_s = 0.0;
            self.over_s = 0.0;
            return Some(Action::Switch {
                mode: FlightMode::QLand,
                text: texts::WIND_NO_WAY_QLAND,
            });
        }
        if self.over_s >= HOLD_S && !returning {
            self.over_s = 0.0;
            if !s.can_return() {
                return Some(Action::Switch {
                    mode: FlightMode::QLand,
                    text: texts::WIND_NO_WAY_QLAND,
                });
            }
            return Some(Action::Switch { mode: FlightMode::Rtl, text: texts::WIND_LIMIT_RTL });
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::failsafe::situation;

    fn input(wind_n: f32, home_n_m: f32) -> WindInput {
        WindInput {
            wind_ne_m_s: [wind_n, 0.0],
            to_home_ne_m: Some([home_n_m, 0.0]),
            cruise_m_s: 18.0,
            dt_s: 0.1,
        }
    }

    fn run(w: &mut WindLimit, i: &WindInput, s: &Situation, secs: f32) -> Option<Action> {
        for _ in 0..(secs / i.dt_s).round() as usize {
            if let Some(a) = w.check(i, s) {
                return Some(a);
            }
        }
        None
    }

    #[test]
    fn ground_speed_is_the_crab_and_the_wind_along() {
        assert!((ground_speed_along(18.0, [0.0, 0.0], [1.0, 0.0]) - 18.0).abs() < 1e-4);
        // Wind from ahead (blowing south) against a track north: 18 - 10.
        assert!((ground_speed_along(18.0, [-10.0, 0.0], [1.0, 0.0]) - 8.0).abs() < 1e-4);
        // 10 m/s across: sqrt(18^2 - 10^2) = 14.97.
        assert!((ground_speed_along(18.0, [0.0, 10.0], [1.0, 0.0]) - 14.967).abs() < 1e-2);
        assert!(ground_speed_along(18.0, [0.0, 20.0], [1.0, 0.0]) < 0.0);
    }

    #[test]
    fn quiet_at_eight_returns_beyond_the_limit_lands_without_a_way_home() {
        let auto = situation(FlightMode::Auto);
        let mut w = WindLimit::default();
        // 8 m/s for ten minutes: nothing.
        assert_eq!(run(&mut w, &input(8.0, -500.0), &auto, 600.0), None);
        // 12 m/s (over 10.8): RTL after HOLD_S, not before.
        let i = input(12.0, -500.0);
        assert_eq!(run(&mut w, &i, &auto, HOLD_S - 0.5), None);
        let a = run(&mut w, &i, &auto, 1.0);
        assert_eq!(a, Some(Action::Switch { mode: FlightMode::Rtl, text: texts::WIND_LIMIT_RTL }));
        // Returning into it makes 6 m/s good: RTL carries on.
        let rtl = situation(FlightMode::Rtl);
        assert_eq!(run(&mut w, &i, &rtl, 600.0), None);
        // 17 m/s from home's side: 1 m/s good, under the floor: QLAND.
        let a = run(&mut w, &input(-17.0, 500.0), &rtl, HOLD_S + 0.5);
        assert_eq!(
            a,
            Some(Action::Switch { mode: FlightMode::QLand, text: texts::WIND_NO_WAY_QLAND })
        );
    }

    #[test]
    fn not_in_the_pilots_modes_the_hover_or_a_landing() {
        let i = input(14.0, -500.0);
        for m in [FlightMode::Fbwa, FlightMode::Manual, FlightMode::QLoiter, FlightMode::QLand] {
            let mut w = WindLimit::default();
            assert_eq!(run(&mut w, &i, &situation(m), 60.0), None, "{m:?}");
        }
        let landing = Situation { landing: true, ..situation(FlightMode::Auto) };
        assert_eq!(run(&mut WindLimit::default(), &i, &landing, 60.0), None);
        // Over the limit in a transition to the hover: GUIDED not on the wing.
        let hover = Situation { fixed_wing: false, ..situation(FlightMode::Guided) };
        assert_eq!(run(&mut WindLimit::default(), &i, &hover, 60.0), None);
    }
}
