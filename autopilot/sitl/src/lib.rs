//! `pacflyer-sitl`: the tokio SITL process around the sans-IO core (host only).
//!
//! It owns everything the core does not: the clock (the plant's simulation time, lockstep),
//! the plant child process and its UDP link, the ground-link sockets, the storage file, the
//! `.tlog`, and the `--mission` runner. The core never sees a socket; the shell never decodes
//! a ground-link frame (only the plant link's and, in `--mission`, the runner's own link).
//!
//! Table of contents:
//! - [`cli`]: command line, exit codes.
//! - [`core_if`]: the trait the loop drives (implemented for the real core in [`core_adapter`]).
//! - [`app`]: start-up and shut-down; [`run`]: the control loop.
//! - [`plant_child`], [`plant_link`], [`hil`]: the plant process and its messages.
//! - [`links`], [`framing`]: ground-link sockets and frame boundaries.
//! - [`rc_receiver`]: the simulated RC receiver and its UDP input.
//! - [`tlog`], [`storage_file`], [`stats`]: logs, the "EEPROM" file, loop statistics.
//! - [`mission_file`], [`mission_runner`]: `.plan` / `QGC WPL 110` files and the unattended flight.

pub mod app;
pub mod cli;
pub mod core_adapter;
pub mod core_if;
pub mod framing;
pub mod hil;
pub mod links;
pub mod log_dir;
pub mod mission_file;
pub mod mission_runner;
#[cfg(test)]
mod mission_runner_tests;
pub mod mission_score;
pub mod plant_child;
pub mod plant_link;
pub mod process;
pub mod rc_receiver;
pub mod run;
#[cfg(test)]
mod run_tests;
pub mod stats;
pub mod storage_file;
pub mod tlog;
