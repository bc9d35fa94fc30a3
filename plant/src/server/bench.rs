//! `pacflyer-plant bench`: plant speed in process and as UDP lockstep round trips.
//!
//! Figures are simulated seconds per wall-clock second (the real-time factor): above 1 the
//! plant is faster than the real aircraft. On a busy machine the wall clock says more about the
//! other processes than about the plant, so the CPU time of the threads involved (Linux,
//! `/proc/thread-self/schedstat`) is reported too.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use clap::Args;
use mavlink::dialects::common::{MavMessage, HIL_ACTUATOR_CONTROLS_DATA};
use mavlink::MavHeader;

use super::link::{decode_datagram, encode_frame};
use super::{Options, Server};
use crate::environment::atmosphere;
use crate::sim::MIN_PHYSICS_RATE_HZ;
use crate::{trim, Airframe, InitialState, SimConfig, Simulation};

/// Mid-range motor commands that keep the motor and aerodynamic models busy; the exact values
/// do not matter for speed.
const BENCH_CONTROLS: [f32; 8] = [0.6, 0.6, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0];

#[derive(Clone, Debug, Args)]
pub struct BenchOptions {
    /// Simulated seconds per measurement
    #[arg(long, value_name = "S", default_value_t = 60.0)]
    pub seconds: f64,
    /// Step rate, Hz
    #[arg(long = "rate", value_name = "HZ", default_value_t = 100.0)]
    pub rate_hz: f64,
    /// Only the in-process figure (no UDP lockstep run)
    #[arg(long)]
    pub in_process_only: bool,
    /// Only the UDP loopback limit: bare ping-pong of HIL-sized datagrams between two threads
    /// (no plant), as microseconds per round trip and the lockstep speed-up it allows at the
    /// step rate
    #[arg(long, conflicts_with = "in_process_only")]
    pub udp_ping: bool,
}

/// Bytes per ping-pong datagram: about a HIL_SENSOR frame.
const PING_DATAGRAM_BYTES: usize = 120;

/// Round trips of `PING_DATAGRAM_BYTES` between two loopback sockets in two threads, one
/// datagram each way per round trip (the least a lockstep exchange needs): (round trips, wall
/// s).
pub fn udp_ping(round_trips: u64) -> Result<(u64, f64), String> {
    let echo = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    let client = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    let timeout = Some(Duration::from_secs(5));
    echo.set_read_timeout(timeout).map_err(|e| e.to_string())?;
    client.set_read_timeout(timeout).map_err(|e| e.to_string())?;
    client.connect(echo.local_addr().map_err(|e| e.to_string())?).map_err(|e| e.to_string())?;
    std::thread::scope(|scope| {
        scope.spawn(|| {
            let mut buf = [0u8; 2048];
            for _ in 0..round_trips {
                let Ok((n, from)) = echo.recv_from(&mut buf) else { return };
                if echo.send_to(&buf[..n], from).is_err() {
                    return;
                }
            }
        });
        let out = [0x55u8; PING_DATAGRAM_BYTES];
        let mut buf = [0u8; 2048];
        let t0 = Instant::now();
        for i in 0..round_trips {
            client.send(&out).map_err(|e| format!("ping {i}: {e}"))?;
            client.recv(&mut buf).map_err(|e| format!("pong {i}: {e}"))?;
        }
        Ok((round_trips, t0.elapsed().as_secs_f64()))
    })
}

/// One measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figure {
    pub steps: u64,
    pub wall_s: f64,
    pub sim_s: f64,
    /// CPU time of the threads doing the work (plant and client), when the OS tells it.
    pub cpu_s: Option<f64>,
}

/// CPU time of the calling thread so far, in seconds (Linux only). The kernel brings it up to
/// date at scheduler ticks, so it is good over tenths of a second, not over milliseconds.
pub fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

fn delta(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    Some(b? - a?)
}

impl Figure {
    pub fn steps_per_s(&self) -> f64 {
        self.steps as f64 / self.wall_s
    }

    /// Simulated seconds per wall second.
    pub fn realtime_factor(&self) -> f64 {
        self.sim_s / self.wall_s
    }
}

fn steps_for(opts: &BenchOptions) -> u64 {
    (opts.seconds * opts.rate_hz).round().max(1.0) as u64
}

/// What the aircraft does while `in_process` times it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Flight {
    /// Hovering 50 m up at the open-loop hover commands (`Simulation::hover_commands`),
    /// placed back at the hover every `HOVER_SEGMENT_S` (open loop it drifts off within
    /// seconds): all rotors loaded, every strip in the rotors' slow inflow.
    Hover,
    /// Level cruise at `CRUISE_AIRSPEED_M_S` true, 100 m up, trimmed (`trim::level`, a stable
    /// glider): front rotors forward in axial inflow, rear rotor stopped.
    Cruise,
    /// At rest on the gear with `BENCH_CONTROLS` (motors running, open loop).
    Ground,
}

/// Simulated seconds of one open-loop hover before it is placed back at the hover.
const HOVER_SEGMENT_S: f64 = 2.0;
/// The fixed-wing loops' cruise speed (docs/airframe.md: 18.5 m/s true at 588 m).
const CRUISE_AIRSPEED_M_S: f64 = 18.5;

/// The configuration for `flight` with one physics step per bench step (`--rate 1000`: the
/// physics at 1 kHz, as JSBSim is compared at dt 1 ms), or the default physics rate if the
/// bench rate is below the slowest one accepted.
fn flight_config(flight: Flight, rate_hz: f64) -> SimConfig {
    let physics_rate_hz =
        if rate_hz >= MIN_PHYSICS_RATE_HZ { rate_hz } else { SimConfig::default().physics_rate_hz };
    let initial = match flight {
        Flight::Hover => {
            InitialState::Air { altitude_m: 50.0, heading_deg: 0.0, airspeed_m_s: 0.0 }
        }
        Flight::Cruise => InitialState::Air {
            altitude_m: 100.0,
            heading_deg: 0.0,
            airspeed_m_s: CRUISE_AIRSPEED_M_S,
        },
        Flight::Ground => InitialState::Ground { heading_deg: 0.0 },
    };
    SimConfig { initial, physics_rate_hz, ..SimConfig::default() }
}

/// A simulation flying `flight` and the commands that hold it.
fn flight_start(flight: Flight, rate_hz: f64) -> (Simulation, [f32; 8]) {
    let sim = Simulation::new(Airframe::pacflyer(), flight_config(flight, rate_hz));
    let controls = match flight {
        Flight::Hover => sim.hover_commands(),
        Flight::Cruise => {
            let alt_msl_m = sim.config().origin.alt_msl_m + 100.0;
            let rho = atmosphere(&sim.airframe().environment, alt_msl_m).density_kg_m3;
            let t = trim::level(sim.model(), CRUISE_AIRSPEED_M_S, rho)
                .expect("the airframe trims in level flight at its cruise speed");
            sim.trim_commands(&t)
        }
        Flight::Ground => BENCH_CONTROLS,
    };
    (sim, controls)
}

/// `Simulation::step` alone, flying `flight` (placing the hover back costs one
/// `Simulation::new` per `HOVER_SEGMENT_S`, included).
pub fn in_process(opts: &BenchOptions, flight: Flight) -> Figure {
    let dt_s = 1.0 / opts.rate_hz;
    let n = steps_for(opts);
    let segment = match flight {
        Flight::Hover => ((HOVER_SEGMENT_S * opts.rate_hz).round() as u64).max(1),
        _ => u64::MAX,
    };
    let (mut sim, mut controls) = flight_start(flight, opts.rate_hz);
    let mut sim_s = 0.0;
    let c0 = thread_cpu_s();
    let t0 = Instant::now();
    for i in 0..n {
        if i > 0 && i % segment == 0 {
            sim_s += sim.time_us() as f64 * 1e-6;
            (sim, controls) = flight_start(flight, opts.rate_hz);
        }
        std::hint::black_box(sim.step(&controls, dt_s));
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let cpu_s = delta(c0, thread_cpu_s());
    sim_s += sim.time_us() as f64 * 1e-6;
    Figure { steps: n, wall_s, sim_s, cpu_s }
}

/// Send one HIL_ACTUATOR_CONTROLS and wait for the step's HIL_SENSOR; returns its time_usec.
pub fn round_trip(
    sock: &UdpSocket,
    plant: SocketAddr,
    seq: u8,
    buf: &mut Vec<u8>,
) -> std::io::Result<u64> {
    let mut d = HIL_ACTUATOR_CONTROLS_DATA::default();
    d.controls[..8].copy_from_slice(&BENCH_CONTROLS);
    let header = MavHeader { system_id: 1, component_id: 1, sequence: seq };
    encode_frame(buf, header, &MavMessage::HIL_ACTUATOR_CONTROLS(d));
    sock.send_to(buf, plant)?;
    let mut rx = [0u8; 2048];
    loop {
        let n = sock.recv(&mut rx)?;
        for (_, m) in decode_datagram(&rx[..n]).messages {
            if let MavMessage::HIL_SENSOR(s) = m {
                return Ok(s.time_usec);
            }
        }
    }
}

/// Lockstep through a real server on a loopback socket (server in a thread).
pub fn udp_lockstep(opts: &BenchOptions) -> Result<Figure, String> {
    let server_opts = Options {
        bind: "127.0.0.1:0".parse().expect("literal address"),
        rate_hz: opts.rate_hz,
        summary_interval_s: 0.0,
        ..Options::default()
    };
    let server = Server::new(&server_opts).map_err(|e| e.to_string())?;
    let addr = server.local_addr();
    let stop = AtomicBool::new(false);
    let n = steps_for(opts);
    std::thread::scope(|scope| {
        let handle = scope.spawn(|| {
            let c0 = thread_cpu_s();
            let served = server.serve(&stop);
            (served, delta(c0, thread_cpu_s()))
        });
        let result = (|| {
            let sock = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
            sock.set_read_timeout(Some(Duration::from_secs(5))).map_err(|e| e.to_string())?;
            let mut buf = Vec::new();
            let c0 = thread_cpu_s();
            let t0 = Instant::now();
            let mut last_us = 0;
            for i in 0..n {
                last_us = round_trip(&sock, addr, i as u8, &mut buf)
                    .map_err(|e| format!("round trip {i}: {e}"))?;
            }
            let wall_s = t0.elapsed().as_secs_f64();
            let cpu_s = delta(c0, thread_cpu_s());
            Ok(Figure { steps: n, wall_s, sim_s: last_us as f64 * 1e-6, cpu_s })
        })();
        stop.store(true, Ordering::Relaxed);
        let (served, server_cpu_s) =
            handle.join().map_err(|_| "server thread panicked".to_string())?;
        served.map_err(|e| e.to_string())?;
        result.map(|f: Figure| Figure { cpu_s: f.cpu_s.zip(server_cpu_s).map(|(a, b)| a + b), ..f })
    })
}

/// The `bench` subcommand's report.
pub fn run(opts: &BenchOptions) -> Result<String, String> {
    if !(opts.seconds > 0.0
        && opts.rate_hz > 0.0
        && opts.seconds.is_finite()
        && opts.rate_hz.is_finite())
    {
        return Err("--seconds and --rate must be > 0".into());
    }
    if opts.udp_ping {
        let (n, wall_s) = udp_ping(steps_for(opts))?;
        let rtt_s = wall_s / n as f64;
        return Ok(format!(
            "UDP loopback ping-pong, {PING_DATAGRAM_BYTES}-byte datagrams: {n} round trips {:.3} s \
             wall {:.2} us per round trip; lockstep limit at {} Hz steps {:.0} x realtime\n",
            wall_s,
            rtt_s * 1e6,
            opts.rate_hz,
            1.0 / (rtt_s * opts.rate_hz)
        ));
    }
    let hover = in_process(opts, Flight::Hover);
    let cruise = in_process(opts, Flight::Cruise);
    let ground = in_process(opts, Flight::Ground);
    let line = |name: &str, f: &Figure| {
        let cpu = match f.cpu_s {
            Some(c) => format!(" {c:>7.3} s CPU {:>8.1} x realtime per CPU s", f.sim_s / c),
            None => String::new(),
        };
        format!(
            "{name:<20} {:>7} steps {:>7.3} s wall {:>8.0} steps/s {:>7.1} x realtime{cpu}\n",
            f.steps,
            f.wall_s,
            f.steps_per_s(),
            f.realtime_factor()
        )
    };
    let udp = if opts.in_process_only {
        String::new()
    } else {
        line("UDP lockstep", &udp_lockstep(opts)?)
    };
    Ok(format!(
        "plant benchmark at {} Hz, {} simulated s each\n{}{}{}{udp}",
        opts.rate_hz,
        opts.seconds,
        line("in process, hover", &hover),
        line("in process, cruise", &cruise),
        line("in process, ground", &ground),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoke_run_counts_steps_and_time() {
        let opts =
            BenchOptions { seconds: 0.5, rate_hz: 100.0, in_process_only: false, udp_ping: false };
        let a = in_process(&opts, Flight::Ground);
        assert_eq!(a.steps, 50);
        assert!((a.sim_s - 0.5).abs() < 1e-9);
        let long = BenchOptions { seconds: 5.0, ..opts.clone() };
        for flight in [Flight::Hover, Flight::Cruise] {
            let f = in_process(&long, flight);
            assert_eq!(f.steps, 500);
            assert!((f.sim_s - 5.0).abs() < 1e-9, "{flight:?}: {f:?}");
        }
        let b = udp_lockstep(&opts).unwrap();
        assert_eq!(b.steps, 50);
        assert!((b.sim_s - 0.5).abs() < 1e-9, "last HIL_SENSOR at {} s", b.sim_s);
        assert!(b.realtime_factor() > 0.0);
        assert_eq!(udp_ping(20).unwrap().0, 20);
        if let (Some(ca), Some(cb)) = (a.cpu_s, b.cpu_s) {
            // The kernel updates the figure at scheduler ticks (ms): only bounds for 2 ms runs.
            assert!(ca >= 0.0 && cb >= 0.0 && ca <= a.wall_s + 0.02, "{a:?} {b:?}");
        }
    }
}
