//! Command line of `pacflyer-boardsim`. Flags shared with `pacflyer-sitl` mean the same; they
//! are handed to the SITL shell's own command line ([`BoardCli::shell_cli`]), which then runs
//! the flight, the mission and the summary exactly as `pacflyer-sitl` does.

use std::ffi::OsString;
use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Parser, Subcommand};
use pacflyer_sitl::cli::Cli as ShellCli;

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

    /// Fly this mission (QGC .plan or "QGC WPL 110") unattended, then exit with a summary
    /// (the same summary and exit codes as pacflyer-sitl --mission).
    #[arg(long, value_name = "FILE")]
    pub mission: Option<PathBuf>,

    /// Time limit of a --mission flight, in simulated seconds.
    #[arg(long, default_value_t = 1800.0, value_name = "S")]
    pub mission_timeout: f64,

    /// Simulated seconds per wall-clock second, or "max" (default with --mission; else 1).
    #[arg(long, value_name = "X|max")]
    pub speedup: Option<String>,

    /// Stop after this many simulated seconds (0 = run until Ctrl-C).
    #[arg(long, default_value_t = 0.0, value_name = "S")]
    pub duration: f64,

    /// Plant steps per simulated second (lockstep granularity: the sensors the chips hold
    /// between steps, and the latency from the pins to the plant).
    #[arg(long, default_value_t = 500.0, value_name = "HZ")]
    pub plant_rate: f64,

    /// Extra argument for the plant process (repeatable), e.g. --plant-arg=--wind=3,0,0.
    #[arg(long = "plant-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub plant_args: Vec<OsString>,

    /// Directory of the EEPROM file and the logs (default $XDG_STATE_HOME/pacflyer-boardsim
    /// or ~/.local/state/pacflyer-boardsim).
    #[arg(long, value_name = "DIR")]
    pub state_dir: Option<PathBuf>,

    /// The board's EEPROM (parameters, mission) as a file (default STATE_DIR/pacflyer-boardsim.eeprom).
    #[arg(long, value_name = "FILE")]
    pub storage: Option<PathBuf>,

    /// Erase the EEPROM file first (a new board).
    #[arg(long)]
    pub wipe: bool,

    /// Write a flat profile of the firmware (awake cycles per instruction address) to FILE
    /// at exit; `firmware/profile.py` names the functions.
    #[arg(long, value_name = "FILE")]
    pub profile: Option<PathBuf>,

    /// Telemetry log of every frame (default STATE_DIR/logs/<UTC time>.tlog).
    #[arg(long, value_name = "FILE")]
    pub tlog: Option<PathBuf>,

    #[arg(long, conflicts_with = "tlog")]
    pub no_tlog: bool,

    /// Seconds without an answer from the plant before it is declared lost.
    #[arg(long, default_value_t = 5.0, value_name = "S")]
    pub plant_timeout: f64,

    /// Interval of the loop statistics log line, wall-clock seconds (0 = off).
    #[arg(long, default_value_t = 10.0, value_name = "S")]
    pub stats_interval: f64,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run the plant process (started by pacflyer-boardsim itself).
    #[command(hide = true, disable_help_flag = true)]
    Plant {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<OsString>,
    },
}

impl BoardCli {
    pub fn state_dir(&self) -> PathBuf {
        if let Some(d) = &self.state_dir {
            return d.clone();
        }
        if let Some(x) = std::env::var_os("XDG_STATE_HOME").filter(|x| !x.is_empty()) {
            return PathBuf::from(x).join("pacflyer-boardsim");
        }
        match std::env::var_os("HOME") {
            Some(h) => PathBuf::from(h).join(".local/state/pacflyer-boardsim"),
            None => PathBuf::from("pacflyer-boardsim-state"),
        }
    }

    /// The SITL shell's command line for this run.
    pub fn shell_cli(&self) -> Result<ShellCli, clap::Error> {
        let dir = self.state_dir();
        let mut a: Vec<OsString> = vec!["pacflyer-boardsim".into(), "--no-default-links".into()];
        for t in &self.tcp {
            a.extend(["--tcp".into(), t.to_string().into()]);
        }
        if let Some(m) = &self.mission {
            a.extend(["--mission".into(), m.clone().into_os_string()]);
        }
        a.push(format!("--mission-timeout={}", self.mission_timeout).into());
        if let Some(s) = &self.speedup {
            a.push(format!("--speedup={s}").into());
        }
        a.push(format!("--duration={}", self.duration).into());
        a.push("--state-dir".into());
        a.push(dir.clone().into_os_string());
        a.push("--storage".into());
        a.push(
            self.storage
                .clone()
                .unwrap_or_else(|| dir.join("pacflyer-boardsim.eeprom"))
                .into_os_string(),
        );
        if self.wipe {
            a.push("--wipe".into());
        }
        if let Some(t) = &self.tlog {
            a.extend(["--tlog".into(), t.clone().into_os_string()]);
        }
        if self.no_tlog {
            a.push("--no-tlog".into());
        }
        a.push(format!("--plant-timeout={}", self.plant_timeout).into());
        a.push(format!("--stats-interval={}", self.stats_interval).into());
        a.push(format!("--plant-arg=--rate={}", self.plant_rate).into());
        for p in &self.plant_args {
            let mut s = OsString::from("--plant-arg=");
            s.push(p);
            a.push(s);
        }
        ShellCli::try_parse_from(a)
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
        assert_eq!(s.plant_args, vec![OsString::from("--rate=500"), "--wind=3,0,0".into()]);
        assert!(s.mission.is_none());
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
        assert_eq!(s.mission, Some(PathBuf::from("m.plan")));
        assert_eq!(s.mission_timeout, 600.0);
        assert!(s.no_tlog);
    }
}
