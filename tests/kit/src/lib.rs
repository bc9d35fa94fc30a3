//! The PacFlyer test kit: one way for every test to drive the core.
//!
//! - [`station`]: a byte-level ground station (MAVLink frames in and out of a core link,
//!   every reply also decoded by the independent `mavlink` crate) on a virtual clock that
//!   jumps to the core's next deadline.
//! - [`harness`] (feature `plant`, on by default): the in-process flight harness, the core
//!   flying the plant library, deterministic and as fast as the CPU allows; on a flight the
//!   plant's steps are the clock, and [`harness::GcsLink`] is the station that follows it
//!   (heartbeats, texts).
//!
//! Users: the core's ground-side integration tests (autopilot/tests/gcs_protocol.rs against
//! the ground side alone, gcs_ground_station.rs against the whole `Autopilot`), the scenarios
//! and flight tests (tests/), and the SITL's mission runner flown against the core in process
//! (autopilot/sitl/tests/mission_runner_core.rs).
//!
//! Why a crate of its own (tests/kit): the core's tests, the scenarios (pacflyer-tests) and
//! the SITL shell's tests all need it, and each of those crates depends on the core. Inside
//! the core it could not use the independent `mavlink` crate or the plant without making
//! them the core's dependencies; inside pacflyer-tests the core could not use it without
//! pulling the plant and the scenarios into the core's dev-dependencies. The core takes the
//! kit as a dev-dependency with `default-features = false` (station only, no plant). That
//! dev-dependency is a cycle cargo allows for integration tests only (they link the same core
//! library the kit does), so the core's ground-side tests that use the station live in
//! autopilot/tests/ and use its public API.

/// The payloads of the messages of one kind in a slice of messages, in order:
/// `payloads!(msgs, MavMessage::PARAM_VALUE)` is a `Vec<PARAM_VALUE_DATA>` (cloned). Works
/// for the core's message enum and the independent `mavlink` crate's alike.
#[macro_export]
macro_rules! payloads {
    ($msgs:expr, $variant:path) => {
        $msgs
            .iter()
            .filter_map(|m| match m {
                $variant(d) => Some(d.clone()),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
}

#[cfg(feature = "plant")]
pub mod harness;
pub mod station;

pub use station::{Frame, GroundStation, LinkTarget, Station};
