//! The SITL's mission-file reader (`autopilot/sitl/src/mission_file.rs`: QGroundControl
//! `.plan` JSON and `QGC WPL 110` text) on arbitrary text.
//!
//! Invariants: a file that parses has home and at least one more item, numbered 0..n; written
//! back as `QGC WPL 110` (what MAVProxy's `wp save` writes) it parses to the same items
//! (NaN as NaN), and writing that again gives the same text.

use pacflyer_autopilot::mission_item::MissionItem;
use pacflyer_sitl::mission_file::{parse, to_wpl};

use crate::same_f32;

fn same(a: &MissionItem, b: &MissionItem) -> bool {
    let f = |i: &MissionItem| [i.param1, i.param2, i.param3, i.param4, i.z];
    (a.seq, a.frame, a.command, a.current, a.autocontinue, a.x, a.y)
        == (b.seq, b.frame, b.command, b.current, b.autocontinue, b.x, b.y)
        && f(a).iter().zip(f(b)).all(|(x, y)| same_f32(*x, y))
}

pub fn run(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(items) = parse(text) else { return };
    assert!(items.len() >= 2, "home alone parsed: {items:?}");
    for (i, it) in items.iter().enumerate() {
        assert_eq!(it.seq as usize, i, "numbering");
    }
    let wpl = to_wpl(&items);
    let again = parse(&wpl).unwrap_or_else(|e| panic!("our own WPL does not parse ({e}):\n{wpl}"));
    assert_eq!(again.len(), items.len());
    for (a, b) in items.iter().zip(&again) {
        assert!(same(a, b), "changed by the round trip:\n{a:?}\n{b:?}\n{wpl}");
    }
    assert_eq!(to_wpl(&again), wpl, "writing is not stable");
}
