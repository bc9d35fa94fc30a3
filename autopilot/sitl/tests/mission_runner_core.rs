//! The `--mission` runner against the real core in process: the test kit's harness flies the
//! plant library, the kit's ground station carries the runner's messages to the core's link
//! as MAVLink bytes and the core's replies back (both decoders check every reply). The
//! scripted-vehicle tests (src/mission_runner_tests.rs) cover the ways a flight fails; this
//! one checks that what the runner sends is what the core accepts: upload, arm, AUTO, and
//! that it sees the end (every item reached, landed, disarmed) as the core reports it.

use pacflyer_autopilot::gcs::LinkId;
use pacflyer_plant::SimConfig;
use pacflyer_sitl::mission_file;
use pacflyer_sitl::mission_runner::{MissionRunner, Outcome};
use pacflyer_testkit::harness::Harness;
use pacflyer_testkit::GroundStation;

/// The mission file the README's main job flies.
const HOVER_BOX: &str = include_str!("../../../gcs-scripts/missions/hover-box.plan");
/// Simulated seconds the runner may take (the box is flown in about 90 s).
const TIMEOUT_S: u64 = 300;
/// The link the runner talks on (any of the core's; the SITL gives it one of its own).
const RUNNER_LINK: LinkId = 1;

#[test]
fn runner_uploads_arms_and_sees_the_hover_box_flown_to_the_end() {
    let items = mission_file::parse(HOVER_BOX).expect("the plan parses");
    let total = items.len() - 1;
    let mut h = Harness::new(SimConfig::default());
    let mut runner = MissionRunner::new(items, 1, 1, TIMEOUT_S * 1_000_000);
    let mut gs = GroundStation::new(RUNNER_LINK);
    let mut out = Vec::new();
    let end_s = h.time_s() + TIMEOUT_S as f64 + 10.0;
    while runner.outcome().is_none() && h.time_s() < end_s {
        h.step();
        let now = h.now();
        for f in gs.drain(&mut h.core) {
            assert_eq!((f.header.system_id, f.header.component_id), (1, 1));
            runner.handle(now.0, &f.msg);
        }
        runner.poll(now.0, &mut out);
        for m in out.drain(..) {
            gs.send(&mut h.core, now, &m);
        }
    }
    let log: Vec<String> = runner.take_events().into_iter().map(|e| format!("{e:?}")).collect();
    assert_eq!(runner.outcome(), Some(&Outcome::Success), "{log:#?}");
    assert_eq!(runner.telemetry.reached, Some(total as u16), "{log:#?}");
    assert!(!runner.telemetry.armed);
    assert!(runner.telemetry.max_rel_alt_m > 15.0, "{:?}", runner.telemetry);
    assert!(log.iter().any(|l| l.contains("mode AUTO")), "{log:#?}");
}
