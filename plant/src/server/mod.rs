//! The plant process: the simulation served over MAVLink 2 / UDP (the only I/O of the crate).
//!
//! Protocol (see `plant/README.md`, "Wire contract"): the autopilot sends
//! `HIL_ACTUATOR_CONTROLS`; in lockstep each one advances the simulation by one step and is
//! answered with `HIL_GPS` (at the GPS rate), `HIL_STATE_QUATERNION` (truth) and `HIL_SENSOR`,
//! in that order, stamped with the simulation time after the step. In realtime mode the plant
//! steps on the wall clock with the last command and sends the same messages every step.
//!
//! Other binaries (the SITL launcher) embed it with [`Options`] (clap `Args`) and [`run`] or
//! [`Server`].

pub mod bench;
pub mod controls;
pub mod encode;
pub mod identify;
pub mod link;
pub mod options;
pub mod serve;
pub mod truth_log;

use std::fmt;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

pub use options::{Options, Start};
pub use serve::{Server, Summary};

/// Why the plant could not start or had to stop.
#[derive(Debug)]
pub enum ServerError {
    /// Bad option values, airframe file or disturbance script.
    Config(String),
    Bind(SocketAddr, std::io::Error),
    /// The socket failed while serving.
    Socket(std::io::Error),
    TruthLog(PathBuf, std::io::Error),
    /// The SIGINT/SIGTERM handler could not be installed.
    Signal(String),
}

impl fmt::Display for ServerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ServerError::Config(m) => write!(f, "{m}"),
            ServerError::Bind(a, e) => write!(f, "cannot bind {a}: {e}"),
            ServerError::Socket(e) => write!(f, "socket error: {e}"),
            ServerError::TruthLog(p, e) => write!(f, "truth log {}: {e}", p.display()),
            ServerError::Signal(m) => write!(f, "cannot install the signal handler: {m}"),
        }
    }
}

impl std::error::Error for ServerError {}

/// A flag set by SIGINT or SIGTERM (a process can install this once).
pub fn stop_on_signal() -> Result<Arc<AtomicBool>, ServerError> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .map_err(|e| ServerError::Signal(e.to_string()))?;
    Ok(stop)
}

/// Serve until SIGINT/SIGTERM. This is the whole `pacflyer-plant` server.
pub fn run(opts: &Options) -> Result<Summary, ServerError> {
    let server = Server::new(opts)?;
    let stop = stop_on_signal()?;
    server.serve(&stop)
}
