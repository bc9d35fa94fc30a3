//! Scenarios and figures of merit: the autopilot core flying the plant library through the
//! test kit's harness (`pacflyer_testkit::harness`).
//!
//! - [`metrics`]: estimator error against truth, peaks and recovery times.
//! - [`report`]: figures of merit and the runner's one-line JSON.
//! - [`scenarios`]: hover-attitude, hover-position, hover-takeoff-land, mixer-error.
//! - [`scenarios_cruise`]: cruise and transition flights (thesis figs. 4.6-4.8, 5.4, 5.5).
//! - [`scenarios_vtol`]: whole VTOL flights (take-off to landing, failsafes, AUTO).

pub mod metrics;
pub mod report;
pub mod scenarios;
pub mod scenarios_cruise;
pub mod scenarios_vtol;
