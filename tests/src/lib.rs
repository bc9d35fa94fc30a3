//! Scenarios and figures of merit: the autopilot core flying the plant library through the
//! test kit's harness (`pacflyer_testkit::harness`).
//!
//! - [`campaign`], [`campaign_report`], [`slurm`]: Monte Carlo campaigns over scenarios and
//!   axes, on all cores or as a Slurm job array, and their merged report.
//! - [`metrics`]: estimator error against truth, peaks and recovery times.
//! - [`report`]: figures of merit and the runner's one-line JSON.
//! - [`scenarios`]: hover-attitude, hover-position, hover-takeoff-land, mixer-error.
//! - [`scenarios_cruise`]: cruise and transition flights (thesis figs. 4.6-4.8, 5.4, 5.5).
//! - [`scenarios_assist`]: Q-assist's angle and height triggers in FBWA.
//! - [`scenarios_vtol`]: whole VTOL flights (take-off to landing, failsafes, AUTO).
//! - [`scenarios_fence`]: geofence breaches in hover and cruise.
//! - [`scenarios_modes`]: FBWA, STABILIZE and ACRO side by side; TAKEOFF.
//! - [`scenarios_qacro`]: QACRO, rates from the sticks in the hover.
//! - [`scenarios_soar`]: motor-off gliding, THERMAL in a thermal, the motor at SOAR_ALT_MIN.
//! - [`thesis_report`]: `scenario report --out DIR`, every scenario over seeds 1-10 and the
//!   thesis's figures drawn like-for-like.
//! - [`scenarios_faults`]: sensor faults (baro jump and freeze) and their fallbacks.

/// One scenario module's table: each scenario's name, in the order `scenario list` shows
/// them, with the call that flies it (`seed` is the run's seed, 1 when none is given). It
/// declares the module's `NAMES` and `run(name, seed)`, so a scenario is named once and the
/// list and the dispatch cannot drift apart.
macro_rules! scenario_table {
    (|$seed:ident| $($name:literal => $fly:expr,)+) => {
        pub const NAMES: [&str; [$($name),+].len()] = [$($name),+];

        pub fn run(name: &str, seed: Option<u64>) -> Option<$crate::report::Report> {
            let $seed = seed.unwrap_or(1);
            Some(match name {
                $($name => $fly,)+
                _ => return None,
            })
        }
    };
}

pub mod campaign;
pub mod campaign_report;
pub mod metrics;
pub mod report;
pub mod scenarios;
pub mod scenarios_assist;
pub mod scenarios_cruise;
pub mod scenarios_faults;
pub mod scenarios_fence;
pub mod scenarios_modes;
pub mod scenarios_qacro;
pub mod scenarios_soar;
pub mod scenarios_vtol;
pub mod slurm;
pub mod thesis_report;
