//! In-process flight harness and scenarios: the autopilot core flying the plant library.
//!
//! - [`harness`]: the deterministic loop (plant sensors -> core, core actuators -> plant).
//! - [`metrics`]: estimator error against truth, peaks and recovery times.
//! - [`report`]: figures of merit and the runner's one-line JSON.
//! - [`scenarios`]: hover-attitude, hover-position, hover-takeoff-land, mixer-error.

pub mod harness;
pub mod metrics;
pub mod report;
pub mod scenarios;
pub mod scenarios_cruise;
pub mod scenarios_vtol;
