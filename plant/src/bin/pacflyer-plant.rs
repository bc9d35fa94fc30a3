//! `pacflyer-plant`: the simulated PacFlyer as its own process (MAVLink HIL over UDP).
//!
//! Exit codes: 0 after SIGINT/SIGTERM or a finished subcommand, 1 on a runtime error,
//! 2 on a bad command line.

use std::io::IsTerminal;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use pacflyer_plant::server::{self, bench::BenchOptions, identify::IdentifyOptions, Options};
use tracing_subscriber::EnvFilter;

/// The simulated PacFlyer VTOL: answers HIL_ACTUATOR_CONTROLS with HIL_SENSOR, HIL_GPS and
/// HIL_STATE_QUATERNION (lockstep by default). Logs go to stderr; RUST_LOG sets the level.
#[derive(Parser)]
#[command(name = "pacflyer-plant", version, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    serve: Options,
}

#[derive(Subcommand)]
enum Command {
    /// Bench-test every actuator (thesis §3.1.1) and fit the linear maps y = a x + b
    Identify(IdentifyOptions),
    /// Measure plant speed: in process and as UDP lockstep round trips
    Bench(BenchOptions),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .init();
    let result = match &cli.command {
        None => server::run(&cli.serve).map(|_| ()).map_err(|e| e.to_string()),
        Some(Command::Identify(o)) => server::identify::run(o).map(|s| print!("{s}")),
        Some(Command::Bench(o)) => server::bench::run(o).map(|s| print!("{s}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pacflyer-plant: {e}");
            ExitCode::FAILURE
        }
    }
}
