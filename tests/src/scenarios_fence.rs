//! Geofence breaches flown against the plant: the fence list in the core's storage (as an
//! upload leaves it: `gcs-scripts/tests/test_fence_rally.py` uploads through the protocol),
//! FENCE_ENABLE set, the vehicle flown across the boundary; judged on truth and on the
//! STATUSTEXTs a ground station on link 0 receives.
//!
//! - `fence-hover`: an inclusion square of 300 m around home; GUIDED hover reposition 300 m
//!   east. The breach at the boundary takes FENCE_ACTION 1 (RTL, flown as QRTL in hover); the
//!   pilot switches to QLOITER while still outside and keeps it (no second action for the same
//!   breach); back inside the breach clears; out again, a new breach acts again; QRTL lands home.
//! - `fence-cruise`: an inclusion square of 1.2 km around home; GUIDED forward transition and
//!   a reposition 2.5 km north on the wing. The breach takes RTL in FW: back home, back
//!   transition, vertical landing.
//! - `fence-transition`: an inclusion square of 120 m around home; from a hover over home,
//!   DO_VTOL_TRANSITION to FW: the boundary is crossed while the rotors still tilt forward.
//!   RTL is taken in the transition, which completes; home, back transition, landing.
//! - `fence-guided`: as `fence-hover` with FENCE_ACTION 6 and a return point 50 m north-east of
//!   home: the breach flies GUIDED to the return point at FENCE_RET_ALT and holds there.
//! - `rally-rtl`: two rally points (600 m east at 50 m, 2 km west); from a FW loiter 1.5 km
//!   north-east, RTL flies to the nearer rally point (not home) at its altitude, back
//!   transitions there and lands vertically on it (Q_RTL_MODE 1).
//! - `rally-rtl-loiter`: the same with Q_RTL_MODE 0: RTL loiters on the wing around the rally
//!   point at WP_LOITER_RAD.

use crate::report::Report;
use crate::scenarios_vtol::{ne_of, Flight};
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::flight::{Goto, VtolState};
use pacflyer_autopilot::mavlink::consts::{cmd, frame};
use pacflyer_autopilot::mission::store::ListKind;
use pacflyer_autopilot::mission::MissionItem;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::params::ParamId as P;
use pacflyer_autopilot::time::Micros;
use pacflyer_plant::SimConfig;
use pacflyer_testkit::harness::{storage_with_list, truth_pos, CoreStorage, GcsLink, Harness};

scenario_table! {
    |seed|
    "fence-hover" => fence_hover(seed),
    "fence-cruise" => fence_cruise(seed),
    "fence-transition" => fence_transition(seed),
    "fence-guided" => fence_guided(seed),
    "rally-rtl" => rally_rtl(seed, true),
    "rally-rtl-loiter" => rally_rtl(seed, false),
}

/// Home of the plant (SimConfig's origin), deg.
const HOME: (f64, f64) = (47.3977, 8.5456);
/// Metres per degree at HOME (north, east).
const M_PER_DEG: (f64, f64) = (111_132.0, 75_355.0);

fn lat_lon_e7(north_m: f64, east_m: f64) -> (i32, i32) {
    let lat = HOME.0 + north_m / M_PER_DEG.0;
    let lon = HOME.1 + east_m / M_PER_DEG.1;
    ((lat * 1e7).round() as i32, (lon * 1e7).round() as i32)
}

/// Storage holding an inclusion square of side `2 * half_m` centred on home as the fence, and
/// a return point at `ret` (north, east m) if given.
fn storage_with_square(half_m: f64, ret: Option<(f64, f64)>) -> CoreStorage {
    let corners = [(-half_m, -half_m), (half_m, -half_m), (half_m, half_m), (-half_m, half_m)];
    let ret = ret.map(|ne| item_at(4, cmd::NAV_FENCE_RETURN_POINT, ne));
    let vertices = corners.iter().enumerate().map(|(seq, &ne)| MissionItem {
        param1: 4.0,
        ..item_at(seq as u16, cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION, ne)
    });
    let items: Vec<MissionItem> = ret.into_iter().chain(vertices).collect();
    storage_with_list(ListKind::Fence, &items)
}

/// Storage holding rally points at (north, east, height above home) m.
fn storage_with_rally(points: &[(f64, f64, f32)]) -> CoreStorage {
    let items: Vec<MissionItem> = points
        .iter()
        .enumerate()
        .map(|(seq, &(n, e, alt))| MissionItem {
            frame: frame::GLOBAL_RELATIVE_ALT_INT,
            z: alt,
            ..item_at(seq as u16, cmd::NAV_RALLY_POINT, (n, e))
        })
        .collect();
    storage_with_list(ListKind::Rally, &items)
}

/// `command` as item `seq` at (north, east) m of home (frame GLOBAL_INT).
fn item_at(seq: u16, command: u16, (n, e): (f64, f64)) -> MissionItem {
    let (x, y) = lat_lon_e7(n, e);
    MissionItem {
        seq,
        frame: frame::GLOBAL_INT,
        command,
        autocontinue: true,
        x,
        y,
        ..Default::default()
    }
}

/// A flight over a fence square of `half_m`, FENCE_ENABLE 1, FENCE_TYPE 4 (the uploaded
/// polygon), FENCE_ACTION 1, and a ground station on link 0.
fn fenced_flight(seed: u64, half_m: f64) -> Flight {
    fenced_flight_with(seed, storage_with_square(half_m, None))
}

fn fenced_flight_with(seed: u64, storage: CoreStorage) -> Flight {
    let mut h = Harness::new(SimConfig { seed, ..SimConfig::default() });
    h.core = Autopilot::new(storage, Micros(h.sim.time_us()));
    for (id, v) in [(P::FENCE_ENABLE, 1.0), (P::FENCE_TYPE, 4.0), (P::FENCE_ACTION, 1.0)] {
        h.core.params_mut().set(id, v).expect("in range");
    }
    let mut f = Flight::with_harness(h);
    f.gcs = Some(GcsLink::new());
    f
}

/// `fenced_flight` taken off in GUIDED to 40 m, its forward transition asked for; `r`
/// requires both.
fn fenced_transition(r: &mut Report, seed: u64, half_m: f64) -> Flight {
    let mut f = fenced_flight(seed, half_m);
    f.take_off_and_transition(r);
    f
}

fn texts(f: &Flight) -> Vec<(f64, String)> {
    f.gcs.as_ref().map_or(Vec::new(), |g| g.texts.clone())
}

fn count_texts(f: &Flight, want: &str) -> usize {
    texts(f).iter().filter(|t| t.1.starts_with(want)).count()
}

fn goto(f: &mut Flight, north_m: f64, east_m: f64, alt_m: f32) -> bool {
    let (lat_e7, lon_e7) = lat_lon_e7(north_m, east_m);
    let g = Goto { lat_e7, lon_e7, alt_m, alt_relative: true };
    let now = f.h.now();
    f.h.core.vehicle_mut().request_goto(now, &g).is_ok()
}

fn returning(f: &Flight) -> bool {
    matches!(f.h.core.vehicle().mode(), FlightMode::Rtl | FlightMode::QRtl)
}

/// Truth north/east of the vehicle, m from the plant's origin (home).
fn in_rtl(f: &Flight) -> bool {
    f.h.core.vehicle().mode() == FlightMode::Rtl
}

/// Flies on until the fence reports a breach, for at most `within_s`; `r` requires it, and
/// that it came in the state `at.1` (named `at.0`).
fn first_breach(r: &mut Report, f: &mut Flight, within_s: f64, at: (&str, VtolState)) {
    let out = f.until(within_s, |_| {}, |f| f.h.core.fence().status().breaches != 0);
    r.require("breached", out);
    r.require(at.0, f.h.core.vehicle().vtol_state() == at.1);
}

/// Flies on until `taken` (the breach's action, named `what`), for at most 1 s; `r` requires
/// it and reports the seconds it took (`action_after_s`).
fn action_taken(r: &mut Report, f: &mut Flight, what: &str, taken: impl FnMut(&Flight) -> bool) {
    let t_breach = f.h.time_s();
    r.require(what, f.until(1.0, |_| {}, taken));
    r.set("action_after_s", f.h.time_s() - t_breach);
}

/// `r` requires the one "Fence breached: polygon" text so far.
fn one_breach_text(r: &mut Report, f: &Flight) {
    let once = count_texts(f, "Fence breached: polygon") == 1;
    r.require("STATUSTEXT Fence breached: polygon", once);
}

/// Lands, within `within_s`; `r` requires it, and the touchdown on the ground within 8 m of
/// `at` (north, east of the origin, m: `landing_error_m`).
fn landed_at(r: &mut Report, f: &mut Flight, within_s: f64, at: (f64, f64)) {
    r.require("landed", f.land(within_s));
    let (n, e) = ne(f);
    r.at_most("landing_error_m", (n - at.0).hypot(e - at.1), 8.0);
    r.require("on the ground", f.h.truth().on_ground);
}

fn ne(f: &Flight) -> (f64, f64) {
    let p = truth_pos(&f.h.truth());
    (p.x as f64, p.y as f64)
}

pub fn fence_hover(seed: u64) -> Report {
    let mut r = Report::new("fence-hover");
    let half = 150.0;
    let mut f = fenced_flight(seed, half);
    r.require("took off inside the fence", f.take_off(FlightMode::Guided, 30.0));
    r.require("fence enabled and present", {
        let s = f.h.core.fence().status();
        s.enabled && s.present && s.breaches == 0
    });
    // Out east in hover.
    r.require("reposition east", goto(&mut f, 0.0, 2.0 * half, 30.0));
    first_breach(&mut r, &mut f, 120.0, ("breach in hover", VtolState::Mc));
    // The check runs at 3 Hz on the estimate: the boundary within a check's travel at about
    // Q_LOIT_SPEED plus the GPS error.
    r.set("breach_east_m", ne(&f).1);
    r.at_most("breach_beyond_boundary_m", (ne(&f).1 - half).abs(), 8.0);
    action_taken(&mut r, &mut f, "RTL/QRTL taken", returning);
    one_breach_text(&mut r, &f);
    // The pilot takes over while still outside: the action is not taken again.
    r.require("pilot QLOITER", f.mode(FlightMode::QLoiter));
    let mut stayed = true;
    let mut outside_all_along = true;
    f.fly(10.0, |f| {
        stayed &= f.h.core.vehicle().mode() == FlightMode::QLoiter;
        outside_all_along &= f.h.core.fence().status().breaches != 0;
    });
    r.require("still outside while the pilot holds", outside_all_along);
    r.require("pilot's QLOITER kept (no second action)", stayed);
    r.require("no second breach text", count_texts(&f, "Fence breached") == 1);
    // Back inside: the breach clears.
    r.require("reposition inside", goto(&mut f, 0.0, half - 50.0, 30.0));
    r.require("cleared", f.until(60.0, |_| {}, |f| f.h.core.fence().status().breaches == 0));
    f.fly(1.0, |_| {});
    r.require("STATUSTEXT Fence breach cleared", count_texts(&f, "Fence breach cleared") == 1);
    r.require("GUIDED kept inside", f.h.core.vehicle().mode() == FlightMode::Guided);
    // Out again: a new breach, the action again.
    r.require("reposition east again", goto(&mut f, 0.0, 2.0 * half, 30.0));
    r.require(
        "second breach acted on",
        f.until(120.0, |_| {}, |f| f.h.core.fence().status().breaches != 0 && returning(f)),
    );
    r.require("two breach texts", count_texts(&f, "Fence breached: polygon") == 2);
    let s = f.h.core.fence().status();
    r.require("FENCE_STATUS count 2, type boundary", s.breach_count == 2 && s.breach_type == 3);
    r.require("mitigating", s.mitigating);
    landed_at(&mut r, &mut f, 240.0, (0.0, 0.0));
    r
}

pub fn fence_cruise(seed: u64) -> Report {
    let mut r = Report::new("fence-cruise");
    let half = 600.0;
    let mut f = fenced_transition(&mut r, seed, half);
    r.require("in FW", f.until_vtol_state(VtolState::Fw, 30.0));
    r.require("reposition north", goto(&mut f, 2500.0, 0.0, 60.0));
    first_breach(&mut r, &mut f, 240.0, ("breach on the wing", VtolState::Fw));
    // A 3 Hz check at about 17 m/s (6 m) plus the GPS error.
    r.set("breach_north_m", ne(&f).0);
    r.at_most("breach_beyond_boundary_m", (ne(&f).0 - half).abs(), 15.0);
    action_taken(&mut r, &mut f, "RTL taken", in_rtl);
    one_breach_text(&mut r, &f);
    // How far out the turn back takes it, and that it comes back in.
    let mut furthest: f64 = 0.0;
    let back_in = f.until(
        120.0,
        |f| furthest = furthest.max(ne(f).0 - half),
        |f| f.h.core.fence().status().breaches == 0,
    );
    r.require("back inside", back_in);
    // The turn back at the bank limit: about one WP_LOITER_RAD (60 m) out; at most 2.5 of it.
    r.at_most("furthest_beyond_boundary_m", furthest, 150.0);
    let home = ne_of(&f.h.sim.config().origin, HOME.0, HOME.1);
    landed_at(&mut r, &mut f, 300.0, home);
    r.require("one breach", f.h.core.fence().status().breach_count == 1);
    r
}

pub fn fence_transition(seed: u64) -> Report {
    let mut r = Report::new("fence-transition");
    let half = 60.0;
    let mut f = fenced_transition(&mut r, seed, half);
    let during = ("breach during the forward transition", VtolState::TransitionToFw);
    first_breach(&mut r, &mut f, 60.0, during);
    let (n, e) = ne(&f);
    r.set("breach_distance_m", n.abs().max(e.abs()));
    r.at_most("breach_beyond_boundary_m", (n.abs().max(e.abs()) - half).abs(), 10.0);
    r.require("RTL taken", f.until(1.0, |_| {}, in_rtl));
    one_breach_text(&mut r, &f);
    r.require("transition completes", f.until_vtol_state(VtolState::Fw, 30.0));
    let home = ne_of(&f.h.sim.config().origin, HOME.0, HOME.1);
    landed_at(&mut r, &mut f, 300.0, home);
    f.report_transitions(&mut r);
    r
}

pub fn fence_guided(seed: u64) -> Report {
    let mut r = Report::new("fence-guided");
    let half = 150.0;
    let ret = (50.0, 50.0);
    let ret_alt = 35.0;
    let mut f = fenced_flight_with(seed, storage_with_square(half, Some(ret)));
    f.h.core.params_mut().set(P::FENCE_ACTION, 6.0).expect("in range");
    f.h.core.params_mut().set(P::FENCE_RET_ALT, ret_alt).expect("in range");
    r.require("took off", f.take_off(FlightMode::Guided, 30.0));
    r.require("reposition east", goto(&mut f, 0.0, 2.0 * half, 30.0));
    r.require("breached", f.until(120.0, |_| {}, |f| f.h.core.fence().status().breaches != 0));
    r.require("STATUSTEXT Fence breached: polygon", {
        f.fly(0.5, |_| {});
        count_texts(&f, "Fence breached: polygon") == 1
    });
    r.require("GUIDED kept", f.h.core.vehicle().mode() == FlightMode::Guided);
    // Heading for the return point: there within 90 s, held at FENCE_RET_ALT. Judged in the
    // navigation frame (the controller's part) and on truth (plus the plant's GPS error).
    let origin = f.h.sim.config().origin;
    let ret_ne = {
        let (x, y) = lat_lon_e7(ret.0, ret.1);
        ne_of(&origin, x as f64 * 1e-7, y as f64 * 1e-7)
    };
    let est_dist = move |f: &Flight| {
        let e = f.h.estimate();
        let p = ne_of(&origin, e.lat_e7 as f64 * 1e-7, e.lon_e7 as f64 * 1e-7);
        (p.0 - ret_ne.0).hypot(p.1 - ret_ne.1)
    };
    r.require("at the return point", f.until(90.0, |_| {}, |f| est_dist(f) < 1.0));
    let (mut est_max, mut truth_max, mut alt_err) = (0.0f64, 0.0f64, 0.0f64);
    f.fly(20.0, |f| {
        est_max = est_max.max(est_dist(f));
        truth_max = truth_max.max(f.horizontal_m(ret_ne));
        alt_err = alt_err.max((f.alt_m() - ret_alt as f64).abs());
    });
    r.at_most("hold_distance_estimate_max_m", est_max, 1.5);
    r.at_most("hold_distance_truth_max_m", truth_max, 8.0);
    r.at_most("hold_alt_error_m", alt_err, 2.0);
    r.require("still GUIDED", f.h.core.vehicle().mode() == FlightMode::Guided);
    r.require("fence clear at the return point", f.h.core.fence().status().breaches == 0);
    r.require("QLAND", f.mode(FlightMode::QLand));
    r.require("landed", f.land(120.0));
    r
}

/// rally-rtl / rally-rtl-loiter (`lands`: Q_RTL_MODE 1, else 0).
pub fn rally_rtl(seed: u64, lands: bool) -> Report {
    let mut r = Report::new(if lands { "rally-rtl" } else { "rally-rtl-loiter" });
    let rally = (0.0, 600.0);
    let rally_alt = 50.0;
    let mut h = Harness::new(SimConfig { seed, ..SimConfig::default() });
    let storage = storage_with_rally(&[(rally.0, rally.1, rally_alt), (0.0, -2000.0, 80.0)]);
    h.core = Autopilot::new(storage, Micros(h.sim.time_us()));
    h.core.params_mut().set(P::Q_RTL_MODE, if lands { 1.0 } else { 0.0 }).expect("in range");
    let mut f = Flight::with_harness(h);
    f.take_off_and_transition(&mut r);
    r.require("in FW", f.until_vtol_state(VtolState::Fw, 30.0));
    r.require("reposition", goto(&mut f, 1000.0, 1100.0, 70.0));
    let far = (1000.0, 1100.0);
    r.require(
        "out there",
        f.until(
            120.0,
            |_| {},
            |f| {
                let p = ne(f);
                (p.0 - far.0).hypot(p.1 - far.1) < 150.0
            },
        ),
    );
    let now = f.h.now();
    r.require("RTL accepted", f.h.core.vehicle_mut().request_rtl(now).is_ok());
    r.require("RTL in FW", f.h.core.vehicle().mode() == FlightMode::Rtl);
    // Never towards home: the closest it comes to home after the RTL starts.
    let mut home_min = f64::MAX;
    let near_rally = |f: &Flight| {
        let p = ne(f);
        (p.0 - rally.0).hypot(p.1 - rally.1)
    };
    r.require(
        "at the rally point",
        f.until(
            120.0,
            |f| home_min = home_min.min(ne(f).0.hypot(ne(f).1)),
            |f| near_rally(f) < 150.0,
        ),
    );
    r.set("closest_to_home_m", home_min);
    r.require("not via home", home_min > 400.0);
    if lands {
        r.require("landed", f.land(240.0));
        r.at_most("landing_error_from_rally_m", near_rally(&f), 8.0);
        r.require("on the ground", f.h.truth().on_ground);
    } else {
        // Loiter on the wing around it at the rally point's height for a minute.
        f.fly(20.0, |_| {});
        let (mut d_min, mut d_max, mut alt_err, mut fw) = (f64::MAX, 0.0f64, 0.0f64, true);
        f.fly(60.0, |f| {
            let d = near_rally(f);
            d_min = d_min.min(d);
            d_max = d_max.max(d);
            alt_err = alt_err.max((f.alt_m() - rally_alt as f64).abs());
            fw &= f.h.core.vehicle().vtol_state() == VtolState::Fw
                && f.h.core.vehicle().mode() == FlightMode::Rtl;
        });
        r.require("RTL on the wing all along", fw);
        // WP_LOITER_RAD 60 m.
        r.set("loiter_radius_min_m", d_min);
        r.at_most("loiter_radius_max_m", d_max, 90.0);
        r.require("loiter_radius_min_m >= 30", d_min >= 30.0);
        r.at_most("loiter_alt_error_m", alt_err, 8.0);
    }
    r
}
