//! Start-up and shut-down of the SITL process around [`crate::run::Shell`]: storage, tlog,
//! sockets, the plant child, the first plant answer, the mission, the summary.

use std::ffi::OsString;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::cli::{exit, Cli, Speedup};
use crate::core_if::SitlCore;
use crate::links;
use crate::mission_file;
use crate::mission_runner::{MissionRunner, Outcome};
use crate::plant_child::PlantChild;
use crate::plant_link::{free_udp_port, PlantLink};
use crate::run::{End, Runner, Settings, Shell, Signals};
use crate::storage_file::{FileStorage, DEFAULT_CAPACITY};
use crate::tlog::TlogWriter;
use pacflyer_autopilot::gcs::COMPONENT_ID;
use pacflyer_autopilot::time::Micros;

/// How long the plant may take to answer its first actuator message (it loads the airframe
/// and trims first).
const PLANT_START_TIMEOUT: Duration = Duration::from_secs(30);
/// A first-contact actuator message the plant was not listening for yet (the kernel says so)
/// is repeated after this pause.
const PLANT_HELLO_RETRY: Duration = Duration::from_millis(2);
/// Without an answer (and without word that it was lost), the first-contact message is
/// repeated at this interval. Long: a plant that answers both of two messages has stepped
/// twice, and the loop would run one step behind it for the whole flight.
const PLANT_HELLO_INTERVAL: Duration = Duration::from_secs(1);

/// Run the SITL; returns the process exit code. `make_core` builds the core from the storage
/// at the plant's first time stamp, and reports how many ground links it serves.
pub async fn run<C, F>(cli: Cli, make_core: F) -> i32
where
    C: SitlCore,
    F: FnOnce(FileStorage, Micros) -> C,
{
    // First of all, so that Ctrl-C at any point stops the plant in order.
    let mut signals = match Signals::install() {
        Ok(s) => s,
        Err(e) => {
            tracing::error!("cannot install the SIGINT/SIGTERM handlers: {e}");
            return exit::IO;
        }
    };
    let cfg = cli.config();
    if let Some(a) = cli.unknown_unsigned_links().first() {
        tracing::error!("--unsigned-link {a}: no ground link has that address");
        return exit::USAGE;
    }
    let mission = match &cli.flight.mission {
        None => None,
        Some(path) => match std::fs::read_to_string(path)
            .map_err(|e| e.to_string())
            .and_then(|t| mission_file::parse(&t).map_err(|e| e.to_string()))
        {
            Ok(items) => Some(items),
            Err(e) => {
                tracing::error!("mission file {}: {e}", path.display());
                return exit::USAGE;
            }
        },
    };

    if cli.flight.wipe {
        match std::fs::remove_file(&cfg.storage) {
            Ok(()) => tracing::info!(path = %cfg.storage.display(), "storage wiped"),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                tracing::error!(path = %cfg.storage.display(), "cannot wipe storage: {e}");
                return exit::IO;
            }
        }
    }
    let storage = match FileStorage::open(&cfg.storage, DEFAULT_CAPACITY) {
        Ok(s) => s.with_logs(&cfg.logs_dir).with_byte_write_us(cfg.storage_byte_us),
        Err(e) => {
            tracing::error!(path = %cfg.storage.display(), "cannot open storage: {e}");
            return exit::IO;
        }
    };
    let (ground, link_rx) = match links::open(&cfg.links).await {
        Ok(x) => x,
        Err(e) => {
            tracing::error!("cannot open a ground link: {e}");
            return exit::IO;
        }
    };
    for (i, l) in ground.iter().enumerate() {
        tracing::info!(link = i, "ground link: {}", l.spec);
    }

    // The plant: a child process on a free local port.
    let plant_port = match free_udp_port() {
        Ok(p) => p,
        Err(e) => {
            tracing::error!("no free UDP port for the plant: {e}");
            return exit::IO;
        }
    };
    let plant_addr = SocketAddr::from(([127, 0, 0, 1], plant_port));
    let mut plant =
        match PlantLink::bind(cli.hil_bind, plant_addr, cli.sysid.unwrap_or(1), COMPONENT_ID) {
            Ok(p) => p,
            Err(e) => {
                tracing::error!(addr = %cli.hil_bind, "cannot bind the plant link: {e}");
                return exit::IO;
            }
        };
    let (program, mut args): (PathBuf, Vec<OsString>) = match &cli.plant_exe {
        Some(p) => (p.clone(), Vec::new()),
        None => match std::env::current_exe() {
            Ok(me) => (me, vec!["plant".into()]),
            Err(e) => {
                tracing::error!("cannot find my own executable to start the plant: {e}");
                return exit::PLANT_FAILED;
            }
        },
    };
    args.extend(["--bind".into(), plant_addr.to_string().into()]);
    let busy_poll_us =
        cli.busy_poll_us(cfg.speedup, std::thread::available_parallelism().map_or(1, |n| n.get()));
    if busy_poll_us > 0 {
        plant.set_busy_poll(Duration::from_micros(busy_poll_us.into()));
        // Our own plant knows the option; another one is given it with --plant-arg.
        if cli.plant_exe.is_none() {
            args.push(format!("--busy-poll-us={busy_poll_us}").into());
        }
        tracing::info!(us = busy_poll_us, "plant link: busy poll before each wait");
    }
    args.extend(cli.flight.plant_args.iter().cloned());
    let mut child = match PlantChild::spawn(&program, &args) {
        Ok(c) => c,
        Err(e) => {
            tracing::error!(program = %program.display(), "cannot start the plant: {e}");
            return exit::PLANT_FAILED;
        }
    };
    tracing::info!(pid = child.pid(), addr = %plant_addr, "plant started");

    let code = fly(
        &cli,
        cfg.speedup,
        cfg.duration_us,
        cfg.tlog,
        storage,
        ground,
        link_rx,
        &mut plant,
        &mut child,
        &mut signals,
        mission,
        make_core,
    )
    .await;
    match child.shutdown(Duration::from_secs(2)).await {
        Ok(s) => tracing::info!("plant stopped ({s})"),
        Err(e) => tracing::warn!("plant shutdown: {e}"),
    }
    code
}

#[allow(clippy::too_many_arguments)]
async fn fly<C, F>(
    cli: &Cli,
    speedup: Speedup,
    duration_us: Option<u64>,
    tlog_path: Option<PathBuf>,
    storage: FileStorage,
    ground: Vec<links::Link>,
    link_rx: tokio::sync::mpsc::Receiver<links::LinkEvent>,
    plant: &mut PlantLink,
    child: &mut PlantChild,
    signals: &mut Signals,
    mission: Option<Vec<pacflyer_autopilot::mission_item::MissionItem>>,
    make_core: F,
) -> i32
where
    C: SitlCore,
    F: FnOnce(FileStorage, Micros) -> C,
{
    // First contact: repeat a safe actuator message until the plant answers with sensors.
    let wall0 = Instant::now();
    let mut msgs = Vec::new();
    let mut send_hello = true;
    let first_t = loop {
        if wall0.elapsed() > PLANT_START_TIMEOUT {
            tracing::error!("the plant did not answer within {PLANT_START_TIMEOUT:?}");
            return exit::PLANT_FAILED;
        }
        if let Some(st) = child.try_wait() {
            tracing::error!("the plant exited at start-up ({st})");
            return exit::PLANT_FAILED;
        }
        let safe = pacflyer_autopilot::actuators::ActuatorCommands::SAFE;
        if send_hello {
            if let Err(e) = plant.send_actuators(0, &safe, false, true) {
                tracing::error!("cannot send to the plant: {e}");
                return exit::PLANT_FAILED;
            }
        }
        // Blocking (the plant socket is the loop's, not the runtime's): the signal and link
        // tasks run meanwhile on the runtime's worker, or after the wait on a current-thread
        // runtime.
        let got = plant.recv_timeout(PLANT_HELLO_INTERVAL, &mut msgs);
        // Lost (the plant is not listening yet): again after a pause. Unanswered: again only
        // after the long wait.
        send_hello = !matches!(got, Ok(true));
        if plant.refused {
            std::thread::sleep(PLANT_HELLO_RETRY);
        }
        tokio::task::yield_now().await;
        if let Some(code) = signals.try_recv() {
            return code;
        }
        if let Err(e) = got {
            tracing::error!("plant socket: {e}");
            return exit::PLANT_FAILED;
        }
        if let Some(t) = msgs
            .iter()
            .find_map(|(t, m)| matches!(m, crate::hil::PlantMsg::Sensors(_)).then_some(*t))
        {
            break t;
        }
    };
    tracing::info!(after_ms = wall0.elapsed().as_millis() as u64, "plant answered");

    let mut core = make_core(storage, Micros(first_t));
    if let Some(id) = cli.sysid {
        if let Err(e) = core.set_system_id(Micros(first_t), id) {
            tracing::error!("--sysid {id}: {e}");
            return exit::USAGE;
        }
    }
    let sysid = core.system_id();
    tracing::info!(sysid, compid = COMPONENT_ID, "vehicle MAVLink ids");
    let n_links = core.link_count();
    let runner_link = ground.len();
    let needed = ground.len() + usize::from(mission.is_some());
    if needed > n_links {
        tracing::error!("{needed} ground links configured (incl. the mission runner's), the core serves {n_links}");
        return exit::USAGE;
    }
    let unsigned = cli.config().unsigned;
    for (i, _) in unsigned.iter().enumerate().filter(|(_, u)| **u) {
        if !core.set_link_unsigned(i) {
            tracing::error!(
                link = i,
                "--unsigned-link: this core cannot turn signing off on a link"
            );
            return exit::USAGE;
        }
        tracing::info!(link = i, "ground link without MAVLink 2 signing (--unsigned-link)");
    }
    // The mission runner is in this process: nothing on a network reaches its link.
    if mission.is_some() && !core.set_link_unsigned(runner_link) {
        tracing::warn!("the mission runner's link stays signed: a stored key would refuse it");
    }
    let settings = Settings {
        speedup,
        duration_us: duration_us.map(|d| first_t + d),
        plant_timeout: Duration::from_secs_f64(cli.plant_timeout.max(0.1)),
        stats_interval: (cli.flight.stats_interval > 0.0)
            .then(|| Duration::from_secs_f64(cli.flight.stats_interval)),
        vehicle_sysid: sysid,
    };
    let mut shell = Shell::new(core, ground, link_rx, Micros(first_t), settings);
    if cli.no_rc {
        tracing::info!("no RC receiver (--no-rc): RC loss from boot");
    } else {
        shell.receiver = Some(crate::rc_receiver::SimReceiver::bind(cli.rc_udp));
    }
    shell.push_plant_msgs(msgs);
    if let Some(path) = &tlog_path {
        match TlogWriter::create(path, n_links) {
            Ok(t) => {
                tracing::info!(path = %path.display(), "telemetry log");
                shell.tlog = Some(t);
            }
            Err(e) => {
                tracing::error!(path = %path.display(), "cannot create the tlog: {e}");
                return exit::IO;
            }
        }
    }
    if let Some(items) = mission {
        tracing::info!(items = items.len() - 1, path = %cli.flight.mission.as_ref().unwrap().display(), "flying mission");
        let timeout_us = (cli.flight.mission_timeout.max(1.0) * 1e6) as u64;
        shell.runner = Some(Runner::new(
            runner_link,
            MissionRunner::new(items, sysid, COMPONENT_ID, timeout_us),
        ));
    }
    match speedup {
        Speedup::Max => tracing::info!("lockstep, as fast as possible"),
        Speedup::Factor(f) => tracing::info!("lockstep, paced at {f}x real time"),
    }
    let wall_fly = Instant::now();
    let end = shell.run(plant, child, signals).await;
    let wall_s = wall_fly.elapsed().as_secs_f64();
    let sim_s = shell.now.since(Micros(first_t)) as f64 * 1e-6;
    if let Some(t) = &mut shell.tlog {
        let _ = t.flush();
        tracing::info!(path = %t.path().display(), frames = t.frames(), "tlog written");
    }
    summarize(&shell, &end, sim_s, wall_s);
    let bp = &plant.busy_poll;
    if !bp.spin().is_zero() {
        tracing::info!(in_time = bp.hits, missed = bp.misses, "plant link busy polls");
    }
    end.exit_code()
}

fn summarize<C: SitlCore>(shell: &Shell<C>, end: &End, sim_s: f64, wall_s: f64) {
    let speed = sim_s / wall_s.max(1e-9);
    let how = match end {
        End::Signal(_) => "stopped by signal".to_string(),
        End::Duration => "duration reached".to_string(),
        End::PlantLost => "plant lost".to_string(),
        End::Mission(Outcome::Success) => "mission SUCCESS".to_string(),
        End::Mission(Outcome::Failed(why)) => format!("mission FAILED: {why}"),
        End::Mission(Outcome::TimedOut) => "mission TIMED OUT".to_string(),
    };
    let mut line = format!("{how}; simulated {sim_s:.1} s in {wall_s:.1} s wall ({speed:.1}x)");
    if let Some(r) = &shell.runner {
        let t = &r.mission.telemetry;
        line += &format!(
            "; items reached {}/{}; max altitude {:.1} m; flown {:.0} m (truth)",
            t.reached.map_or(0, |x| x as usize),
            r.mission.total(),
            t.max_rel_alt_m,
            shell.path_m
        );
        if let Some(e) = r.score.max_alt_err_m {
            line += &format!("; max altitude error {e:.1} m at the items reached (truth)");
        }
        if let Some(e) = shell.truth.and_then(|tr| r.score.landing_error_m(r.mission.items(), &tr))
        {
            line += &format!("; landing error {e:.1} m (truth)");
        }
        if let Some((mah, v)) = t.battery {
            line += &format!("; battery {v:.2} V, used {mah} mAh");
        }
    }
    tracing::info!(target: "summary", "{line}");
    if shell.runner.is_some() {
        // One plain line on stdout for scripts.
        println!("{line}");
    }
}
