//! `pacflyer-boardsim`: see `--help` and firmware/README.md ("The board simulator").

use std::process::ExitCode;

use clap::Parser;
use pacflyer_boardsim::board::Board;
use pacflyer_boardsim::chip::{Mcu, CPU_HZ, CYCLES_PER_US};
use pacflyer_boardsim::cli::{BoardCli, Command};
use pacflyer_boardsim::core::{BoardCore, BoardReport, RcUdp, ReportHandle};
use pacflyer_sitl::app;
use pacflyer_sitl::cli::exit;
use pacflyer_sitl::process::{init_tracing, run_plant};

fn main() -> ExitCode {
    let cli = BoardCli::parse();
    init_tracing();
    if let Some(Command::Plant { args }) = &cli.command {
        return run_plant("pacflyer-boardsim", args);
    }
    let shell_cli = match cli.shell_cli() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("pacflyer-boardsim: {e}");
            return ExitCode::from(exit::USAGE as u8);
        }
    };
    let mut mcu = match Mcu::load(&cli.elf, Board::new()) {
        Ok(m) => m,
        Err(e) => {
            tracing::error!("{e} (build it: cd firmware && cargo build --release)");
            return ExitCode::from(exit::USAGE as u8);
        }
    };
    tracing::info!(elf = %cli.elf.display(), "firmware loaded into the simulated ATmega2560");
    let rc = match RcUdp::bind(cli.rc_udp, (cli.rc_timeout.max(0.0) * 1e6) as u64) {
        Ok(r) => r,
        Err(e) => {
            tracing::error!(addr = %cli.rc_udp, "cannot bind the RC port: {e}");
            return ExitCode::from(exit::IO as u8);
        }
    };
    tracing::info!(addr = %cli.rc_udp, "RC input (UDP, 8 or 16 x u16 us)");
    let rt = match tokio::runtime::Builder::new_current_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("pacflyer-boardsim: cannot start the runtime: {e}");
            return ExitCode::from(exit::IO as u8);
        }
    };
    let report = ReportHandle::default();
    let handle = report.clone();
    let wall = std::time::Instant::now();
    let profile = cli.profile.clone();
    if profile.is_some() {
        if let Err(e) = mcu.start_profile() {
            tracing::error!("{e}");
            return ExitCode::from(exit::IO as u8);
        }
    }
    let code = rt.block_on(app::run(shell_cli, move |storage, now| {
        let core = BoardCore::new(mcu, storage, now, Some(rc), handle);
        match profile {
            Some(path) => core.with_profile_out(path),
            None => core,
        }
    }));
    print_report(&report.get(), wall.elapsed().as_secs_f64());
    ExitCode::from(code as u8)
}

/// One line per phase on stdout, for scripts (firmware/boardsim-budgets.py) and people.
fn print_report(r: &BoardReport, wall_s: f64) {
    let sim_s = r.sim_us as f64 * 1e-6;
    println!(
        "boardsim: simulated {sim_s:.1} s of the ATmega2560 in {wall_s:.1} s wall ({:.2}x real time){}",
        sim_s / wall_s.max(1e-9),
        if r.stopped { "; the firmware STOPPED" } else { "" }
    );
    for (name, l) in [("boot", &r.boot), ("disarmed", &r.disarmed), ("armed", &r.armed)] {
        if l.cycles == 0 {
            continue;
        }
        println!(
            "boardsim load {name}: {:.1} s, average {:.1} %, longest awake run {} cycles = {:.0} us \
             = {:.1} % of the 10 ms period (at {:.2} s), {} runs",
            l.cycles as f64 / CPU_HZ as f64,
            100.0 * l.load(),
            l.max_awake_span,
            l.max_awake_span as f64 / CYCLES_PER_US as f64,
            l.max_awake_span as f64 / (CPU_HZ as f64 / 100.0) * 100.0,
            l.max_awake_at_us as f64 * 1e-6,
            l.awake_spans
        );
    }
    let f = &r.faults;
    println!(
        "boardsim bus faults: MS5611 commands while converting {}, MS5611 empty ADC reads {}, \
         SPI bytes with both chips selected {}",
        f.baro_busy_commands, f.baro_empty_reads, f.spi_both_selected
    );
}
