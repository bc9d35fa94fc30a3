//! `pacflyer-sitl`: the PacFlyer autopilot core flying the simulated aircraft, with MAVLink
//! ground links (UDP 14550, UDP 14540, TCP 5760 by default). See `--help` and the README.
//!
//! The plant runs as a child process: this same executable with the hidden `plant`
//! subcommand, so `cargo run --release --bin pacflyer-sitl` needs nothing else built.

use std::process::ExitCode;

use clap::Parser;
use pacflyer_sitl::cli::{exit, Cli, Command};
use pacflyer_sitl::{app, core_adapter::CoreAdapter};

/// Options of the plant, parsed the way `pacflyer-plant` parses them.
#[derive(Parser)]
#[command(name = "pacflyer-sitl plant")]
struct PlantCli {
    #[command(flatten)]
    opts: pacflyer_plant::server::Options,
}

fn init_tracing() {
    use tracing_subscriber::filter::{LevelFilter, Targets};
    use tracing_subscriber::prelude::*;
    // RUST_LOG as "level" or "target=level,..." (no regex filters: keeps the build small).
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_tracing();
    if let Some(Command::Plant { args }) = &cli.command {
        let argv = std::iter::once("pacflyer-sitl plant".into()).chain(args.iter().cloned());
        let plant = PlantCli::parse_from(argv);
        return match pacflyer_plant::server::run(&plant.opts) {
            Ok(_) => ExitCode::SUCCESS,
            Err(e) => {
                tracing::error!("plant: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let rt = match tokio::runtime::Builder::new_current_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("pacflyer-sitl: cannot start the runtime: {e}");
            return ExitCode::from(exit::IO as u8);
        }
    };
    let code = rt.block_on(app::run(cli, CoreAdapter::new));
    ExitCode::from(code as u8)
}
