//! Command line of `pacflyer-sitl`, and its exit codes.

use std::ffi::OsString;
use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::links::LinkSpec;

/// Exit codes: what a script calling `pacflyer-sitl` can rely on.
pub mod exit {
    /// Clean shutdown, or `--mission` flown successfully.
    pub const OK: i32 = 0;
    /// `--mission`: the flight failed (rejected upload, arming refused, failsafe, disarmed early).
    pub const MISSION_FAILED: i32 = 1;
    /// Bad command line or configuration (clap uses 2 as well).
    pub const USAGE: i32 = 2;
    /// `--mission`: the time limit passed before the mission ended.
    pub const MISSION_TIMEOUT: i32 = 3;
    /// The plant could not be started, or died during a `--mission` flight.
    pub const PLANT_FAILED: i32 = 4;
    /// A socket, storage or log file could not be opened.
    pub const IO: i32 = 5;
    /// Stopped by SIGINT (Ctrl-C) / SIGTERM: 128 + signal number, as shells report it.
    pub const SIGINT: i32 = 130;
    pub const SIGTERM: i32 = 143;
}

/// The speed-up factor: a number, or `max` for "as fast as the CPU allows" (lockstep).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speedup {
    Max,
    Factor(f64),
}

impl std::str::FromStr for Speedup {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("max") || s == "0" {
            return Ok(Speedup::Max);
        }
        match s.parse::<f64>() {
            Ok(f) if f.is_finite() && f > 0.0 => Ok(Speedup::Factor(f)),
            _ => Err(format!("{s:?}: expected a positive number or \"max\"")),
        }
    }
}

/// PacFlyer SITL: the autopilot core flying the simulated PacFlyer (a child process), with
/// MAVLink ground links for QGroundControl, MAVProxy, Mission Planner, pymavlink and MAVSDK.
#[derive(Parser, Debug)]
#[command(name = "pacflyer-sitl", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,

    #[command(flatten)]
    pub flight: FlightArgs,

    /// MAVLink UDP outputs (replying to whoever talks to them). Repeatable; default
    /// 127.0.0.1:14550 (GCS) and 127.0.0.1:14540 (MAVSDK / offboard scripts).
    #[arg(long = "udp-out", value_name = "ADDR")]
    pub udp_out: Vec<SocketAddr>,

    /// MAVLink TCP servers (several clients each). Repeatable; default 0.0.0.0:5760.
    #[arg(long = "tcp", value_name = "ADDR")]
    pub tcp: Vec<SocketAddr>,

    /// No ground links besides those given explicitly (no default ports).
    #[arg(long)]
    pub no_default_links: bool,

    /// A ground link without MAVLink 2 signing, given by its address as in --udp-out / --tcp
    /// (e.g. 0.0.0.0:5760): once a signing key is set, that link still accepts unsigned
    /// frames (SETUP_SIGNING among them) and sends unsigned ones, as ArduPilot's MAVn_OPTIONS
    /// bit 0. For a port only local, trusted clients reach. Repeatable.
    #[arg(long = "unsigned-link", value_name = "ADDR")]
    pub unsigned_link: Vec<SocketAddr>,

    /// MAVLink system id of the vehicle: sets and stores the parameter SYSID_THISMAV, as a
    /// ground station would (without it, the stored SYSID_THISMAV stays, default 1). The
    /// component id is the core's, 1 (MAV_COMP_ID_AUTOPILOT1).
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..))]
    pub sysid: Option<u8>,

    /// Local UDP address of the plant link (0 = any free port).
    #[arg(long, default_value = "127.0.0.1:0", value_name = "ADDR")]
    pub hil_bind: SocketAddr,

    /// Run this plant executable instead of our own `plant` subcommand.
    #[arg(long, value_name = "PATH")]
    pub plant_exe: Option<PathBuf>,

    /// UDP input of the simulated RC receiver (ArduPilot SITL's): datagrams of 8 or 16
    /// little-endian u16 pulse widths in microseconds, 0 = channel unchanged.
    #[arg(long, default_value = "127.0.0.1:5501", value_name = "ADDR")]
    pub rc_udp: SocketAddr,

    /// No RC receiver at all: RC loss from boot (ArduPilot's SIM_RC_FAIL 1); ground-station
    /// overrides are then the only RC input.
    #[arg(long)]
    pub no_rc: bool,

    /// Seconds without an answer from the plant before it is declared lost.
    #[arg(long, default_value_t = 2.0, value_name = "S")]
    pub plant_timeout: f64,

    /// At --speedup max: the autopilot and its own plant poll their sockets for up to this
    /// many wall-clock microseconds before each blocking wait, so that a step wakes neither
    /// process (0 = off). Pays where two CPUs are free for the two processes; where other
    /// work competes for the CPUs it costs 5-10 % (README, Benchmarks). Ignored with only one
    /// CPU to run on, where the poll could only delay the other process.
    #[arg(long, default_value_t = 0, value_name = "US")]
    pub busy_poll_us: u32,

    /// Write the storage file one byte per write, pausing this many microseconds after each,
    /// as the board's EEPROM programs a byte in about 3400 us (0: each write whole). For
    /// crash tests: a process killed during a parameter save then stops inside a record, as
    /// a board reset does.
    #[arg(long, default_value_t = 0, value_name = "US")]
    pub storage_byte_us: u32,
}

/// The options of a flight that `pacflyer-sitl` and `pacflyer-boardsim` share: both fly it
/// through [`crate::app::run`], so the flags mean the same in each. The defaults that name
/// the program (state directory, storage file) take its name.
#[derive(Args, Clone, Debug)]
pub struct FlightArgs {
    /// Fly this mission (QGC .plan or "QGC WPL 110") unattended, then exit with a summary.
    #[arg(long, value_name = "FILE")]
    pub mission: Option<PathBuf>,

    /// Time limit of a --mission flight, in simulated seconds.
    #[arg(long, default_value_t = 1800.0, value_name = "S")]
    pub mission_timeout: f64,

    /// Simulated seconds per wall-clock second. Default 1 (real time) for flying with a
    /// ground station; "max" runs lockstep as fast as the CPU allows (the default with
    /// --mission).
    #[arg(long, value_name = "X|max")]
    pub speedup: Option<Speedup>,

    /// Stop after this many simulated seconds (0 = run until Ctrl-C).
    #[arg(long, default_value_t = 0.0, value_name = "S")]
    pub duration: f64,

    /// Directory for the storage file and logs (default $XDG_STATE_HOME/PROGRAM or
    /// ~/.local/state/PROGRAM, PROGRAM being pacflyer-sitl or pacflyer-boardsim).
    #[arg(long, value_name = "DIR")]
    pub state_dir: Option<PathBuf>,

    /// The "EEPROM" file: parameters and the mission survive restarts in it
    /// (default STATE_DIR/PROGRAM.eeprom).
    #[arg(long, value_name = "FILE")]
    pub storage: Option<PathBuf>,

    /// Erase the storage file first (parameters back to defaults, no mission).
    #[arg(long)]
    pub wipe: bool,

    /// Telemetry log of every ground-link frame (default STATE_DIR/logs/<UTC time>.tlog).
    #[arg(long, value_name = "FILE")]
    pub tlog: Option<PathBuf>,

    /// Do not write a .tlog.
    #[arg(long, conflicts_with = "tlog")]
    pub no_tlog: bool,

    /// Extra argument for the plant process (repeatable), e.g. --plant-arg=--wind=3,0,0.
    #[arg(long = "plant-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub plant_args: Vec<OsString>,

    /// Interval of the loop statistics log line, wall-clock seconds (0 = off).
    #[arg(long, default_value_t = 10.0, value_name = "S")]
    pub stats_interval: f64,
}

impl FlightArgs {
    /// `--state-dir`, else `program`'s directory under $XDG_STATE_HOME or ~/.local/state.
    pub fn state_dir(&self, program: &str) -> PathBuf {
        if let Some(d) = &self.state_dir {
            return d.clone();
        }
        if let Some(x) = std::env::var_os("XDG_STATE_HOME").filter(|x| !x.is_empty()) {
            return PathBuf::from(x).join(program);
        }
        match std::env::var_os("HOME") {
            Some(h) => PathBuf::from(h).join(".local/state").join(program),
            None => PathBuf::from(format!("{program}-state")),
        }
    }

    /// `--storage`, else `program`.eeprom in [`FlightArgs::state_dir`].
    pub fn storage(&self, program: &str) -> PathBuf {
        self.storage
            .clone()
            .unwrap_or_else(|| self.state_dir(program).join(format!("{program}.eeprom")))
    }
}

/// The name the defaults of [`FlightArgs`] take for `pacflyer-sitl`.
const PROGRAM: &str = "pacflyer-sitl";

/// The subcommands of `pacflyer-sitl` and `pacflyer-boardsim`.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run the plant process (started by the program itself; arguments go to the plant).
    #[command(hide = true, disable_help_flag = true)]
    Plant {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<OsString>,
    },
}

/// Everything derived from the command line that the loop needs.
#[derive(Clone, Debug)]
pub struct Config {
    pub links: Vec<LinkSpec>,
    /// Per entry of `links`: signing off on that link (`--unsigned-link`).
    pub unsigned: Vec<bool>,
    pub speedup: Speedup,
    pub storage: PathBuf,
    /// Onboard DataFlash logs (STATE_DIR/logs, beside the .tlogs).
    pub logs_dir: PathBuf,
    pub tlog: Option<PathBuf>,
    pub duration_us: Option<u64>,
    /// `--storage-byte-us`.
    pub storage_byte_us: u32,
}

impl Cli {
    /// The busy poll of the plant link in microseconds (see `--busy-poll-us`); `cpus` is how
    /// many CPUs the process may run on.
    pub fn busy_poll_us(&self, speedup: Speedup, cpus: usize) -> u32 {
        if speedup == Speedup::Max && cpus >= 2 {
            self.busy_poll_us
        } else {
            0
        }
    }

    /// The `--unsigned-link` addresses that name no ground link (a typo would otherwise leave
    /// the port signed without a word).
    pub fn unknown_unsigned_links(&self) -> Vec<SocketAddr> {
        let cfg = self.config();
        let known: Vec<SocketAddr> = cfg
            .links
            .iter()
            .map(|l| match l {
                LinkSpec::UdpOut(a) | LinkSpec::TcpServer(a) => *a,
            })
            .collect();
        self.unsigned_link.iter().filter(|a| !known.contains(a)).copied().collect()
    }

    pub fn config(&self) -> Config {
        let mut links = Vec::new();
        let udp: Vec<SocketAddr> = if self.udp_out.is_empty() && !self.no_default_links {
            vec!["127.0.0.1:14550".parse().unwrap(), "127.0.0.1:14540".parse().unwrap()]
        } else {
            self.udp_out.clone()
        };
        let tcp: Vec<SocketAddr> = if self.tcp.is_empty() && !self.no_default_links {
            vec!["0.0.0.0:5760".parse().unwrap()]
        } else {
            self.tcp.clone()
        };
        links.extend(udp.into_iter().map(LinkSpec::UdpOut));
        links.extend(tcp.into_iter().map(LinkSpec::TcpServer));
        let unsigned = links
            .iter()
            .map(|l| match l {
                LinkSpec::UdpOut(a) | LinkSpec::TcpServer(a) => self.unsigned_link.contains(a),
            })
            .collect();
        let f = &self.flight;
        let dir = f.state_dir(PROGRAM);
        let speedup = f.speedup.unwrap_or(if f.mission.is_some() {
            Speedup::Max
        } else {
            Speedup::Factor(1.0)
        });
        let tlog = if f.no_tlog {
            None
        } else {
            Some(
                f.tlog
                    .clone()
                    .unwrap_or_else(|| dir.join("logs").join(format!("{}.tlog", utc_stamp()))),
            )
        };
        Config {
            links,
            unsigned,
            speedup,
            storage: f.storage(PROGRAM),
            logs_dir: dir.join("logs"),
            tlog,
            duration_us: (f.duration > 0.0).then_some((f.duration * 1e6) as u64),
            storage_byte_us: self.storage_byte_us,
        }
    }
}

/// `YYYYmmdd-HHMMSS` in UTC, for log file names (no date crate for one line).
pub fn utc_stamp() -> String {
    let secs = crate::tlog::unix_now_us() / 1_000_000;
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    let (y, m, d) = civil_from_days(days);
    format!("{y:04}{m:02}{d:02}-{:02}{:02}{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

/// The civil date (year, month 1-12, day 1-31) of `days` since 1970-01-01 (H. Hinnant's
/// algorithm; proleptic Gregorian).
pub fn civil_from_days(days: i64) -> (i64, i64, i64) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates_of_known_days() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(3_657), (1980, 1, 6)); // the GPS epoch
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(20_805), (2026, 12, 18));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }

    #[test]
    fn defaults_are_the_ardupilot_ports_and_realtime() {
        let cli = Cli::parse_from(["pacflyer-sitl", "--state-dir", "/tmp/x"]);
        let c = cli.config();
        assert_eq!(
            c.links,
            vec![
                LinkSpec::UdpOut("127.0.0.1:14550".parse().unwrap()),
                LinkSpec::UdpOut("127.0.0.1:14540".parse().unwrap()),
                LinkSpec::TcpServer("0.0.0.0:5760".parse().unwrap()),
            ]
        );
        assert_eq!(c.speedup, Speedup::Factor(1.0));
        assert_eq!(c.storage, PathBuf::from("/tmp/x/pacflyer-sitl.eeprom"));
        assert!(c.tlog.unwrap().starts_with("/tmp/x/logs"));
    }

    #[test]
    fn unsigned_link_marks_the_link_of_that_address() {
        let cli = Cli::parse_from(["pacflyer-sitl", "--unsigned-link", "0.0.0.0:5760"]);
        assert_eq!(cli.config().unsigned, vec![false, false, true]);
        assert!(cli.unknown_unsigned_links().is_empty());
        let cli = Cli::parse_from(["pacflyer-sitl", "--unsigned-link", "127.0.0.1:5761"]);
        assert_eq!(cli.config().unsigned, vec![false, false, false]);
        assert_eq!(cli.unknown_unsigned_links(), vec!["127.0.0.1:5761".parse().unwrap()]);
    }

    #[test]
    fn mission_runs_flat_out_and_links_are_configurable() {
        let cli = Cli::parse_from([
            "pacflyer-sitl",
            "--mission",
            "m.plan",
            "--no-default-links",
            "--tcp",
            "127.0.0.1:5770",
            "--no-tlog",
        ]);
        let c = cli.config();
        assert_eq!(c.speedup, Speedup::Max);
        assert_eq!(c.links, vec![LinkSpec::TcpServer("127.0.0.1:5770".parse().unwrap())]);
        assert!(c.tlog.is_none());
        assert_eq!("2.5".parse::<Speedup>(), Ok(Speedup::Factor(2.5)));
        assert!("-1".parse::<Speedup>().is_err());
    }

    #[test]
    fn plant_subcommand_passes_arguments_through() {
        let cli = Cli::parse_from(["pacflyer-sitl", "plant", "--bind", "127.0.0.1:9000", "--help"]);
        let Some(Command::Plant { args }) = cli.command else { panic!() };
        assert_eq!(args, vec![OsString::from("--bind"), "127.0.0.1:9000".into(), "--help".into()]);
    }

    #[test]
    fn utc_stamp_has_the_right_shape() {
        let s = utc_stamp();
        assert_eq!(s.len(), 15);
        assert!(s.starts_with("20"));
    }
}
