//! `pacflyer-sitl`: the PacFlyer autopilot core flying the simulated aircraft, with MAVLink
//! ground links (UDP 14550, UDP 14540, TCP 5760 by default). See `--help` and the README.
//!
//! The plant runs as a child process: this same executable with the hidden `plant`
//! subcommand, so `cargo run --release --bin pacflyer-sitl` needs nothing else built.

use std::process::ExitCode;

use clap::Parser;
use pacflyer_sitl::cli::{exit, Cli, Command};
use pacflyer_sitl::process::{init_tracing, run_plant};
use pacflyer_sitl::{app, core_adapter::CoreAdapter};

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_tracing();
    if let Some(Command::Plant { args }) = &cli.command {
        return run_plant("pacflyer-sitl", args);
    }
    // One worker thread runs the ground-link and signal tasks; the control loop runs on this
    // thread and waits for the plant in its blocking socket, so a lockstep step never passes
    // through the task scheduler (see `run.rs`).
    let rt =
        match tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build() {
            Ok(rt) => rt,
            Err(e) => {
                eprintln!("pacflyer-sitl: cannot start the runtime: {e}");
                return ExitCode::from(exit::IO as u8);
            }
        };
    let code = rt.block_on(app::run(cli, CoreAdapter::new));
    ExitCode::from(code as u8)
}
