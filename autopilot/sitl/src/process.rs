//! What every executable that starts the plant as its own child shares (`pacflyer-sitl`,
//! `pacflyer-boardsim`): the log set-up and the hidden `plant` subcommand, which runs the
//! plant server in this same executable so that nothing else needs to be built.

use std::ffi::OsString;
use std::process::ExitCode;

use clap::Parser;

/// Options of the plant, parsed the way `pacflyer-plant` parses them.
#[derive(Parser)]
struct PlantCli {
    #[command(flatten)]
    opts: pacflyer_plant::server::Options,
}

/// Logs to stderr: RUST_LOG as "level" or "target=level,..." (no regex filters: keeps the
/// build small), INFO by default; colour only on a terminal and without NO_COLOR.
pub fn init_tracing() {
    use tracing_subscriber::filter::{LevelFilter, Targets};
    use tracing_subscriber::prelude::*;
    let filter = std::env::var("RUST_LOG")
        .ok()
        .and_then(|s| s.parse::<Targets>().ok())
        .unwrap_or_else(|| Targets::new().with_default(LevelFilter::INFO));
    let ansi = std::env::var_os("NO_COLOR").is_none()
        && std::io::IsTerminal::is_terminal(&std::io::stderr());
    tracing_subscriber::registry()
        .with(tracing_subscriber::fmt::layer().with_writer(std::io::stderr).with_ansi(ansi))
        .with(filter)
        .init();
}

/// The `plant` subcommand: the plant server with `args` (`program` names it in usage errors).
pub fn run_plant(program: &str, args: &[OsString]) -> ExitCode {
    let argv =
        std::iter::once(OsString::from(format!("{program} plant"))).chain(args.iter().cloned());
    let plant = PlantCli::parse_from(argv);
    match pacflyer_plant::server::run(&plant.opts) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("plant: {e}");
            ExitCode::FAILURE
        }
    }
}
