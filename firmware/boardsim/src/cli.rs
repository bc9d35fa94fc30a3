//! Command line of `pacflyer-boardsim`. Flags shared with `pacflyer-sitl` mean the same; they
//! are handed to the SITL shell's own command line ([`BoardCli::shell_cli`]), which then runs
//! the flight, the mission and the summary exactly as `pacflyer-sitl` does.

use std::ffi::OsString;
use std::net::SocketAddr;
use std::path::PathBuf;

use clap::Parser;
/// The same subcommand as `pacflyer-sitl`'s (the hidden `plant`).
pub use pacflyer_sitl::cli::Command;
use pacflyer_sitl::cli::{Cli as ShellCli, FlightArgs};

/// The release firmware this source tree builds (`cd firmware && cargo build --release`).
pub const DEFAULT_ELF: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../target/avr-none/release/pacflyer-firmware.elf");

/// PacFlyer board simulator: the unmodified firmware ELF on a cycle-accurate ATmega2560
/// (simavr) inside a simulated ArduPilot Mega 2.5, its sensors fed by the plant (a child
/// process), its telemetry port a TCP server and its RC input a UDP port.
#[derive(Parser, Debug)]
#[command(name = "pacflyer-boardsim", version, about, long_about = None)]
pub struct BoardCli {
    #[command(subcommand)]
    pub command: Option<Command>,

    /// The firmware, as avrdude would flash it.
    #[arg(long, value_name = "FILE", default_value = DEFAULT_ELF)]
    pub elf: PathBuf,

    /// The telemetry port (USART0) as a TCP server for ground stations. Repeatable.
    #[arg(long = "tcp", value_name = "ADDR", default_value = "127.0.0.1:5762")]
    pub tcp: Vec<SocketAddr>,

    /// RC input: UDP datagrams of 8 or 16 little-endian u16 pulse widths (us), as ArduPilot's
    /// SITL takes them; the 32U2 turns them into the PPM sum. Without packets, PPM stops.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:5501")]
    pub rc_udp: SocketAddr,

    /// Simulated seconds without an RC packet after which the receiver has lost the
    /// transmitter (PPM stops).
    #[arg(long, value_name = "S", default_value_t = 0.5)]
    pub rc_timeout: f64,

    /// Plant steps per simulated second (lockstep granularity: the sensors the chips hold
    /// between steps, and the latency from the pins to the plant).
    #[arg(long, default_value_t = 500.0, value_name = "HZ")]
    pub plant_rate: f64,

    #[command(flatten)]
    pub flight: FlightArgs,

    /// Write a profile of the firmware (awake cycles per instruction address, and the call
    /// graph) to FILE at exit; `firmware/profile.py` names the functions.
    #[arg(long, value_name = "FILE")]
    pub profile: Option<PathBuf>,

    /// Seconds without an answer from the plant before it is declared lost.
    #[arg(long, default_value_t = 5.0, value_name = "S")]
    pub plant_timeout: f64,
}

/// The name the defaults of [`FlightArgs`] take for `pacflyer-boardsim`.
const PROGRAM: &str = "pacflyer-boardsim";

impl BoardCli {
    /// The SITL shell's command line for this run: the shared flight options as given (the
    /// state directory and storage file resolved under this program's name), the telemetry
    /// TCP servers as the only ground links, and the plant stepped at `--plant-rate`.
    pub fn shell_cli(&self) -> Result<ShellCli, clap::Error> {
        // The board's RC is its own (the 32U2's PPM from --rc-udp), not the SITL's receiver.
        let mut shell = ShellCli::try_parse_from([PROGRAM, "--no-default-links", "--no-rc"])?;
        let mut plant_args = vec![OsString::from(format!("--rate={}", self.plant_rate))];
        plant_args.extend(self.flight.plant_args.iter().cloned());
        shell.flight = FlightArgs {
            state_dir: Some(self.flight.state_dir(PROGRAM)),
            storage: Some(self.flight.storage(PROGRAM)),
            plant_args,
            ..self.flight.clone()
        };
        shell.tcp = self.tcp.clone();
        shell.plant_timeout = self.plant_timeout;
        Ok(shell)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pacflyer_sitl::links::LinkSpec;

    #[test]
    fn defaults_and_the_shell_command_line() {
        let cli = BoardCli::parse_from([
            "pacflyer-boardsim",
            "--state-dir",
            "/tmp/b",
            "--plant-arg=--wind=3,0,0",
        ]);
        assert!(cli.elf.ends_with("target/avr-none/release/pacflyer-firmware.elf"));
        assert_eq!(cli.rc_udp, "127.0.0.1:5501".parse().unwrap());
        let s = cli.shell_cli().unwrap();
        let c = s.config();
        assert_eq!(c.links, vec![LinkSpec::TcpServer("127.0.0.1:5762".parse().unwrap())]);
        assert_eq!(c.storage, PathBuf::from("/tmp/b/pacflyer-boardsim.eeprom"));
        assert_eq!(s.flight.plant_args, vec![OsString::from("--rate=500"), "--wind=3,0,0".into()]);
        assert!(s.flight.mission.is_none());
    }

    #[test]
    fn mission_flags_reach_the_shell() {
        let cli = BoardCli::parse_from([
            "pacflyer-boardsim",
            "--mission",
            "m.plan",
            "--mission-timeout",
            "600",
            "--no-tlog",
            "--speedup",
            "max",
        ]);
        let s = cli.shell_cli().unwrap();
        assert_eq!(s.flight.mission, Some(PathBuf::from("m.plan")));
        assert_eq!(s.flight.mission_timeout, 600.0);
        assert!(s.flight.no_tlog);
        assert_eq!(s.config().speedup, pacflyer_sitl::cli::Speedup::Max);
        assert_eq!(s.plant_timeout, 5.0);
    }
}
