//! AUTO's less common mission items, flown in process against the plant: DO_SET_HOME (RTL then
//! lands at the new home), NAV_LOITER_TO_ALT (ends at the height, not after a time) and
//! NAV_LOITER_TURNS (counts turns: radians of heading in FW, the FW circle's time in hover),
//! and ArduPlane's VTOL mode of a mission (DO_VTOL_TRANSITION 3 in flight: the items after it
//! in hover).

use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::flight::auto::Phase;
use pacflyer_autopilot::flight::VtolState;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::params::ParamId;
use pacflyer_autopilot::time::Micros;
use pacflyer_plant::SimConfig;
use pacflyer_testkit::harness::{mission_item, storage_with_mission, Harness};
use std::f64::consts::PI;

/// Home of the plant's default origin (as the hover-box plan), degrees.
const HOME: (f64, f64) = (47.3977, 8.5456);
/// Degrees of latitude per metre north.
const DEG_PER_M: f64 = 180.0 / PI / 6_378_137.0;

fn north_of_home(m: f64) -> (f64, f64) {
    (HOME.0 + m * DEG_PER_M, HOME.1)
}

/// Boot with `items` stored, wait for the pre-arm checks, arm in GUIDED and switch to AUTO.
fn start(items: &[(u16, (f64, f64), f32, f32)]) -> Harness {
    let items: Vec<_> = items
        .iter()
        .enumerate()
        .map(|(seq, &(cmd, at, alt, p1))| mission_item(seq as u16, cmd, at, alt, p1, 0.0))
        .collect();
    let mut h = Harness::new(SimConfig::default());
    h.core = Autopilot::new(storage_with_mission(&items), Micros(h.sim.time_us()));
    assert!(h.run_until(30.0, |_| {}, |h| h.core.vehicle().status().prearm_ok), "pre-arm");
    let now = h.now();
    let v = h.core.vehicle_mut();
    v.request_mode(now, FlightMode::Guided).unwrap();
    v.request_arm(now, false).unwrap();
    v.request_mode(now, FlightMode::Auto).unwrap();
    h
}

/// Per step: (current item, executor phase) changes with their times and estimated heights.
struct Log {
    changes: Vec<(f64, u16, Phase, f32)>,
}

impl Log {
    fn sample(&mut self, h: &Harness) {
        let v = h.core.vehicle();
        let now = (v.mission_current(), v.auto_state().phase());
        if self.changes.last().map(|c| (c.1, c.2)) != Some(now) {
            self.changes.push((h.time_s(), now.0, now.1, h.estimate().alt_rel_m));
        }
    }

    /// (time, height) when item `seq` first became current with `phase`.
    fn first(&self, seq: u16, phase: Phase) -> Option<(f64, f32)> {
        self.changes.iter().find(|c| c.1 == seq && c.2 == phase).map(|c| (c.0, c.3))
    }
}

#[test]
fn hover_set_home_loiter_to_alt_and_turns_then_rtl_to_the_new_home() {
    let new_home = north_of_home(30.0);
    let mut h = start(&[
        (16, HOME, 0.0, 0.0),
        (3000, (0.0, 0.0), 0.0, 3.0), // DO_VTOL_TRANSITION to MC: the items fly in hover
        (84, HOME, 20.0, 0.0),
        (179, new_home, 0.0, 0.0),  // DO_SET_HOME at the item's point
        (31, HOME, 30.0, 0.0),      // NAV_LOITER_TO_ALT 30 m
        (18, HOME, 30.0, 1.0),      // NAV_LOITER_TURNS 1
        (20, (0.0, 0.0), 0.0, 0.0), // NAV_RETURN_TO_LAUNCH
    ]);
    let mut log = Log { changes: Vec::new() };
    let done = h.run_until(240.0, |h| log.sample(h), |h| !h.core.vehicle().armed());
    assert!(done, "mission ended disarmed: {:?}", log.changes);
    let home = h.core.vehicle().home().expect("home");
    assert_eq!(home.lat_e7, (new_home.0 * 1e7).round() as i32, "home moved by DO_SET_HOME");

    // Items: DO items are not current, so LOITER_TO_ALT is current after the take-off (4),
    // then LOITER_TURNS (5), then RTL (6). LOITER_TO_ALT: over when at 30 m (hover: no hold).
    let (t_alt, alt) = log.first(5, Phase::Load).expect("item 5 started");
    assert!((alt - 30.0).abs() < 1.2, "LOITER_TO_ALT ended at {alt:.1} m");
    // LOITER_TURNS in hover: the time one FW circle takes at AIRSPEED_CRUISE.
    let p = h.core.params();
    let circle_s =
        2.0 * PI * p.get(ParamId::WP_LOITER_RAD) as f64 / p.get(ParamId::AIRSPEED_CRUISE) as f64;
    let (t_hold, _) = log.first(5, Phase::Hold).expect("item 5 held");
    let (t_next, _) = log.first(6, Phase::Load).expect("item 6 started");
    let held = t_next - t_hold;
    assert!((held - circle_s).abs() < 0.5, "held {held:.1} s for 1 turn, want {circle_s:.1} s");
    assert!(t_hold > t_alt);

    // RTL went to the new home and landed there (navigation frame: the estimate's error
    // against truth is the GPS's, judged in the other AUTO tests).
    let e = h.estimate().pos_ned_m;
    let d = ((e.x as f64 - 30.0).powi(2) + (e.y as f64).powi(2)).sqrt();
    assert!(d < 2.0 + 2.0, "landed {d:.1} m from the new home (estimate frame)");
    assert!(h.truth().on_ground);
}

#[test]
fn fw_loiter_to_alt_ends_at_the_height_and_loiter_turns_counts_a_turn() {
    // Climbing 70 m takes longer than the leg: the circle must wait for the height.
    let far = north_of_home(250.0);
    let mut h = start(&[
        (16, HOME, 0.0, 0.0),
        (84, HOME, 40.0, 0.0),
        (3000, (0.0, 0.0), 0.0, 4.0), // DO_VTOL_TRANSITION to FW
        (31, far, 110.0, 0.0),        // NAV_LOITER_TO_ALT 110 m
        (18, far, 110.0, 1.0),        // NAV_LOITER_TURNS 1
        (85, HOME, 0.0, 0.0),         // NAV_VTOL_LAND at home
    ]);
    let mut log = Log { changes: Vec::new() };
    // Heading turned (truth, unwrapped) while LOITER_TURNS (item 4) holds.
    let mut turned_rad = 0.0;
    let mut last_yaw: Option<f64> = None;
    let done = h.run_until(
        400.0,
        |h| {
            log.sample(h);
            let v = h.core.vehicle();
            if v.mission_current() == 4 && v.auto_state().phase() == Phase::Hold {
                let yaw = h.truth().euler_rad[2];
                if let Some(l) = last_yaw {
                    let mut d = yaw - l;
                    d -= (d / (2.0 * PI)).round() * 2.0 * PI;
                    turned_rad += d.abs();
                }
                last_yaw = Some(yaw);
            }
        },
        |h| !h.core.vehicle().armed(),
    );
    assert!(done, "mission ended disarmed: {:?}", log.changes);
    let (t_circle, _) = log.first(3, Phase::Hold).expect("LOITER_TO_ALT circled");
    let (t_end, alt) = log.first(4, Phase::Load).expect("item 4 started");
    assert!((alt - 110.0).abs() < 5.0, "LOITER_TO_ALT ended at {alt:.1} m");
    assert!(t_end - t_circle > 5.0, "circled {:.1} s for the height", t_end - t_circle);
    let turns = turned_rad / (2.0 * PI);
    assert!((turns - 1.0).abs() < 0.1, "LOITER_TURNS 1 circled {turns:.2} turns");
    assert!(h.truth().on_ground);
}

#[test]
fn a_waypoint_flies_on_the_wing_until_do_vtol_transition_3_puts_the_mission_in_vtol_mode() {
    let far = north_of_home(400.0);
    let near = north_of_home(430.0);
    let mut h = start(&[
        (16, HOME, 0.0, 0.0),
        (84, HOME, 40.0, 0.0),        // NAV_VTOL_TAKEOFF
        (16, far, 40.0, 0.0),         // NAV_WAYPOINT: on the wing (automatic transition)
        (3000, (0.0, 0.0), 0.0, 3.0), // DO_VTOL_TRANSITION to MC: VTOL mode from here
        (16, near, 40.0, 0.0),        // NAV_WAYPOINT: in hover
        (85, near, 0.0, 0.0),         // NAV_VTOL_LAND there
    ]);
    let mut log = Log { changes: Vec::new() };
    // VTOL states seen while each item is current.
    let mut states: Vec<(u16, VtolState)> = Vec::new();
    let done = h.run_until(
        400.0,
        |h| {
            log.sample(h);
            let v = h.core.vehicle();
            let now = (v.mission_current(), v.vtol_state());
            if !states.contains(&now) {
                states.push(now);
            }
        },
        |h| !h.core.vehicle().armed(),
    );
    assert!(done, "mission ended disarmed: {:?}", log.changes);
    assert!(states.contains(&(2, VtolState::Fw)), "the first waypoint in FW: {states:?}");
    // Item 4 starts in the back transition (DO_VTOL_TRANSITION 3) and is reached in hover.
    assert!(log.first(4, Phase::Hold).is_some(), "hover waypoint reached: {:?}", log.changes);
    assert!(
        states.contains(&(4, VtolState::Mc)) && !states.contains(&(4, VtolState::Fw)),
        "the second waypoint in hover: {states:?}"
    );
    assert!(
        !states.contains(&(5, VtolState::Fw)) && !states.contains(&(5, VtolState::TransitionToFw)),
        "the landing in hover: {states:?}"
    );
    assert!(h.truth().on_ground);
    // Landed at the hover waypoint (navigation frame, 430 m north).
    let e = h.estimate().pos_ned_m;
    assert!(((e.x as f64 - 430.0).powi(2) + (e.y as f64).powi(2)).sqrt() < 2.0, "landed at {e:?}");
}
