//! AUTO in process: the hover-box mission (gcs-scripts/missions/hover-box.plan: DO_VTOL_TRANSITION
//! to MC so that the waypoints fly in hover, as ArduPlane's VTOL mode of a mission; VTOL take-off
//! to 20 m, four waypoints of a ~40 m box at 20 m, VTOL land at the start) is written into the
//! core's mission store, the vehicle arms, switches to AUTO and must fly it unattended.

use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::mission::MissionItem;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::time::Micros;
use pacflyer_plant::SimConfig;
use pacflyer_testkit::harness::{mission_item, storage_with_mission, CoreStorage, Harness};

/// The items of hover-box.plan (QGroundControl plan; frame 3 = relative altitude), home first.
const BOX: [(u16, f64, f64, f32); 8] = [
    (16, 47.3977, 8.5456, 0.0),
    (3000, 0.0, 0.0, 0.0),
    (84, 47.3977, 8.5456, 20.0),
    (16, 47.3980597, 8.5456, 20.0),
    (16, 47.3980597, 8.5461314, 20.0),
    (16, 47.3977, 8.5461314, 20.0),
    (16, 47.3977, 8.5456, 20.0),
    (85, 47.3977, 8.5456, 0.0),
];
/// Acceptance radius of the waypoints in the plan (param2), m.
const WP_RADIUS_M: f32 = 2.0;

fn storage_with_box() -> CoreStorage {
    let items: Vec<MissionItem> = BOX
        .iter()
        .enumerate()
        .map(|(seq, &(command, lat, lon, alt))| {
            let radius = if command == 16 && seq > 0 { WP_RADIUS_M } else { 0.0 };
            // DO_VTOL_TRANSITION param1 3: MAV_VTOL_STATE_MC.
            let p1 = if command == 3000 { 3.0 } else { 0.0 };
            mission_item(seq as u16, command, (lat, lon), alt, p1, radius)
        })
        .collect();
    storage_with_mission(&items)
}

#[test]
fn hover_box_mission_flies_and_lands_on_the_last_point() {
    let mut h = Harness::new(SimConfig::default());
    h.core = Autopilot::new(storage_with_box(), Micros(h.sim.time_us()));
    assert_eq!(h.core.mission().count(), BOX.len() as u16);
    assert!(h.run_until(30.0, |_| {}, |h| h.core.vehicle().status().prearm_ok));
    let now = h.now();
    h.core.vehicle_mut().request_mode(now, FlightMode::Guided).unwrap();
    h.core.vehicle_mut().request_arm(now, false).unwrap();
    h.core.vehicle_mut().request_mode(now, FlightMode::Auto).unwrap();

    // Closest truth approach (horizontal, m) and height at it, per item 3..=6; reached events.
    let origin = h.sim.config().origin;
    let target_ne = |lat: f64, lon: f64| {
        let n = (lat - origin.lat_deg).to_radians() * 6_378_137.0;
        let e =
            (lon - origin.lon_deg).to_radians() * 6_378_137.0 * origin.lat_deg.to_radians().cos();
        (n, e)
    };
    let mut closest = [f64::MAX; 8];
    let mut reached = Vec::new();
    let done = h.run_until(
        240.0,
        |h| {
            let t = h.truth();
            let p = pacflyer_testkit::harness::truth_pos(&t);
            for (i, c) in closest.iter_mut().enumerate().skip(3).take(4) {
                let (n, e) = target_ne(BOX[i].1, BOX[i].2);
                let d = ((p.x as f64 - n).powi(2) + (p.y as f64 - e).powi(2)).sqrt();
                *c = c.min(d);
            }
            // The ground side drains MISSION_ITEM_REACHED; the current item shows the sequence.
            let cur = h.core.vehicle().mission_current();
            if reached.last() != Some(&cur) {
                reached.push(cur);
            }
        },
        |h| !h.core.vehicle().armed(),
    );
    assert!(done, "mission ended disarmed; reached {reached:?}");
    assert_eq!(reached, vec![1, 2, 3, 4, 5, 6, 7], "items flown in order");
    for (i, c) in closest.iter().enumerate().skip(3).take(4) {
        // Reached by the core's estimate within its radius; truth allows the estimate error.
        assert!(*c < WP_RADIUS_M as f64 + 1.0, "waypoint {i}: closest {c:.2} m");
    }
    let t = h.truth();
    let p = pacflyer_testkit::harness::truth_pos(&t);
    let (n, e) = target_ne(BOX[7].1, BOX[7].2);
    let miss = ((p.x as f64 - n).powi(2) + (p.y as f64 - e).powi(2)).sqrt();
    assert!(miss < 1.5, "landed {miss:.2} m from the land point");
    assert!(t.on_ground);
}
