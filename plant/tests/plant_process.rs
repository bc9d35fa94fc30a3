//! End-to-end tests of the real `pacflyer-plant` process, driven over UDP by a small client.

use std::io::{BufRead, BufReader};
use std::net::{SocketAddr, UdpSocket};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mavlink::dialects::common::{
    MavMessage, HEARTBEAT_DATA, HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA,
    HIL_STATE_QUATERNION_DATA,
};
use mavlink::MavHeader;
use pacflyer_plant::server::link::{decode_datagram, encode_frame};

const BIN: &str = env!("CARGO_BIN_EXE_pacflyer-plant");
/// The default step, 1/100 s.
const STEP_US: u64 = 10_000;

/// A running plant process; SIGKILLed on drop if a test fails half-way.
struct Plant {
    child: Child,
    addr: SocketAddr,
    log: Arc<Mutex<Vec<String>>>,
}

impl Plant {
    fn start(args: &[&str]) -> Plant {
        let mut child = Command::new(BIN)
            .args(["--bind", "127.0.0.1:0", "--summary-interval", "0"])
            .args(args)
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start pacflyer-plant");
        let stderr = child.stderr.take().unwrap();
        let log = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = std::sync::mpsc::channel();
        let sink = log.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if line.contains("plant listening") {
                    let _ = tx.send(line.clone());
                }
                sink.lock().unwrap().push(line);
            }
        });
        let line = rx.recv_timeout(Duration::from_secs(30)).expect("plant announces its address");
        let addr = line
            .split_whitespace()
            .find_map(|w| w.strip_prefix("bind="))
            .and_then(|a| a.parse().ok())
            .unwrap_or_else(|| panic!("no bind= in {line:?}"));
        Plant { child, addr, log }
    }

    fn logged(&self, what: &str) -> bool {
        self.log.lock().unwrap().iter().any(|l| l.contains(what))
    }

    /// Whether `what` shows up in the log within `within` (logs arrive through a pipe).
    fn logs_within(&self, what: &str, within: Duration) -> bool {
        let t0 = Instant::now();
        while !self.logged(what) {
            if t0.elapsed() > within {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        true
    }

    fn signal(&mut self, sig: &str) -> ExitStatus {
        let pid = self.child.id().to_string();
        assert!(Command::new("kill").args([sig, &pid]).status().unwrap().success());
        let t0 = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(t0.elapsed() < Duration::from_secs(10), "plant ignored {sig}");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Plant {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Everything the plant sent for one step.
#[derive(Debug, Clone, PartialEq)]
struct Reply {
    gps: Option<HIL_GPS_DATA>,
    battery: Option<mavlink::dialects::common::BATTERY_STATUS_DATA>,
    state: HIL_STATE_QUATERNION_DATA,
    sensor: HIL_SENSOR_DATA,
}

struct Client {
    sock: UdpSocket,
    plant: SocketAddr,
    seq: u8,
    buf: Vec<u8>,
}

impl Client {
    fn new(plant: SocketAddr) -> Client {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        Client { sock, plant, seq: 0, buf: Vec::new() }
    }

    fn frame(&mut self, msg: &MavMessage) -> Vec<u8> {
        let header = MavHeader { system_id: 1, component_id: 1, sequence: self.seq };
        self.seq = self.seq.wrapping_add(1);
        encode_frame(&mut self.buf, header, msg);
        self.buf.clone()
    }

    fn actuator_frame(&mut self, controls: &[f32]) -> Vec<u8> {
        let mut d = HIL_ACTUATOR_CONTROLS_DATA::default();
        d.controls[..controls.len()].copy_from_slice(controls);
        self.frame(&MavMessage::HIL_ACTUATOR_CONTROLS(d))
    }

    fn send_raw(&self, bytes: &[u8]) {
        self.sock.send_to(bytes, self.plant).unwrap();
    }

    /// Read until the HIL_SENSOR that closes a step.
    fn recv_reply(&self) -> Reply {
        let mut rx = [0u8; 2048];
        let (mut gps, mut state, mut battery) = (None, None, None);
        loop {
            let n = self.sock.recv(&mut rx).expect("plant replies");
            for (_, m) in decode_datagram(&rx[..n]).messages {
                match m {
                    MavMessage::HIL_GPS(g) => gps = Some(g),
                    MavMessage::HIL_STATE_QUATERNION(s) => state = Some(s),
                    MavMessage::BATTERY_STATUS(b) => battery = Some(b),
                    MavMessage::HIL_SENSOR(sensor) => {
                        let state = state.expect("HIL_STATE_QUATERNION before HIL_SENSOR");
                        return Reply { gps, battery, state, sensor };
                    }
                    other => panic!("unexpected message {other:?}"),
                }
            }
        }
    }

    fn step(&mut self, controls: &[f32]) -> Reply {
        let f = self.actuator_frame(controls);
        self.send_raw(&f);
        self.recv_reply()
    }

    /// Nothing arrives within `wait`.
    fn silent_for(&self, wait: Duration) -> bool {
        self.sock.set_read_timeout(Some(wait)).unwrap();
        let mut rx = [0u8; 2048];
        let silent = self.sock.recv(&mut rx).is_err();
        self.sock.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        silent
    }
}

/// A throttle profile that makes the aircraft do something (spin up, lift, pitch).
fn profile(i: usize) -> [f32; 8] {
    let t = i as f32 * 0.01;
    let thr = if t < 1.0 { t } else { 0.8 };
    [thr, thr, 0.9 * thr, 0.2 * (t * 3.0).sin(), 0.0, 0.1, -0.1, 0.05]
}

fn fly(args: &[&str], steps: usize) -> Vec<Reply> {
    let mut plant = Plant::start(args);
    let mut c = Client::new(plant.addr);
    let replies: Vec<Reply> = (0..steps).map(|i| c.step(&profile(i))).collect();
    assert!(plant.signal("-TERM").success());
    replies
}

#[test]
fn lockstep_is_deterministic_for_a_seed() {
    let a = fly(&["--seed", "7"], 200);
    let b = fly(&["--seed", "7"], 200);
    let c = fly(&["--seed", "8"], 200);
    for (i, r) in a.iter().enumerate() {
        assert_eq!(r.state.time_usec, (i as u64 + 1) * STEP_US, "time_usec is simulation time");
        assert_eq!(r.sensor.time_usec, r.state.time_usec);
    }
    assert_eq!(a, b, "same seed, same truth and sensors, step by step");
    let sensors = |v: &[Reply]| v.iter().map(|r| r.sensor.clone()).collect::<Vec<_>>();
    assert_ne!(sensors(&a), sensors(&c), "another seed gives other sensor noise");
    // The flight did something: the truth is not a constant.
    assert_ne!(a[0].state.attitude_quaternion, a[199].state.attitude_quaternion);
}

#[test]
fn full_throttle_lifts_off_and_messages_have_their_rates() {
    let mut plant = Plant::start(&["--no-noise"]);
    let mut c = Client::new(plant.addr);
    let ground = c.step(&[0.0; 8]);
    let mut gps_steps = Vec::new();
    let mut batteries = Vec::new();
    let mut replies = Vec::new();
    for i in 0..300 {
        let r = c.step(&[1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        if r.gps.is_some() {
            gps_steps.push(i);
        }
        batteries.extend(r.battery.clone());
        replies.push(r);
    }
    // Open loop, nobody keeps it level for long: judge the lift-off at 1.5 s.
    let lifted = &replies[149];
    let climb_m = f64::from(lifted.state.alt - ground.state.alt) / 1000.0;
    assert!(climb_m > 1.0, "1.5 s at full throttle climbed only {climb_m} m");
    assert!(lifted.state.vz < -100, "climbing faster than 1 m/s: vz {} cm/s", lifted.state.vz);
    assert!(lifted.sensor.abs_pressure < ground.sensor.abs_pressure, "baro sees the climb");
    let last = &replies[299];
    // GPS at its own rate (airframe: 5 Hz): about 15 fixes in 3 s, not one per step.
    let n = gps_steps.len();
    assert!((10..=20).contains(&n), "{n} GPS fixes in 300 steps");
    // BATTERY_STATUS every 100 ms: 30 in 3 s; 4 cells (airframe 4S) sagging under full
    // throttle below the full 4.2 V, drawing current.
    assert_eq!(batteries.len(), 30, "BATTERY_STATUS in 300 steps");
    let b = batteries.last().unwrap();
    assert_eq!(b.voltages[4], u16::MAX);
    assert!((3000..4200).contains(&b.voltages[0]), "cell {} mV", b.voltages[0]);
    assert!(b.current_battery > 1000, "full throttle draws {} cA", b.current_battery);
    assert!(ground.battery.is_some(), "the first step carries one");
    // IMU bits on every HIL_SENSOR.
    assert_eq!(last.sensor.fields_updated.bits() & 0x3f, 0x3f);
    assert!(plant.signal("-INT").success(), "SIGINT is a clean exit");
}

#[test]
fn malformed_input_never_breaks_it() {
    let mut plant = Plant::start(&[]);
    let mut c = Client::new(plant.addr);
    let mut t = c.step(&[0.0; 8]).state.time_usec;
    let mut next = |c: &mut Client, controls: &[f32]| {
        let r = c.step(controls);
        assert_eq!(r.state.time_usec, t + STEP_US, "exactly one step per actuator message");
        t = r.state.time_usec;
        r
    };

    // Random datagrams of every size, including a maximal one.
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut rand = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    for len in [1usize, 2, 10, 50, 279, 280, 1000, 65_000] {
        let bytes: Vec<u8> = (0..len).map(|_| rand() as u8).collect();
        c.send_raw(&bytes);
    }
    c.send_raw(&[0xfd; 300]); // start bytes only
    let good = c.actuator_frame(&[0.5; 8]);
    c.send_raw(&good[..good.len() / 2]); // truncated
    let mut bad_crc = good.clone();
    *bad_crc.last_mut().unwrap() ^= 0xff;
    c.send_raw(&bad_crc);
    let mut unknown_id = good.clone();
    unknown_id[7] = 0x7b; // message id 0x000e7b: not in the common dialect
    unknown_id[8] = 0x0e;
    c.send_raw(&unknown_id);
    let hb = c.frame(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
    c.send_raw(&hb); // valid, other type: ignored
    assert!(c.silent_for(Duration::from_millis(300)), "junk and other messages get no reply");
    next(&mut c, &[0.0; 8]);

    // NaN, infinities and out-of-range values: answered, clamped, motors stay safe.
    let r =
        next(&mut c, &[f32::NAN, f32::INFINITY, -5.0, 9.0, f32::NEG_INFINITY, f32::NAN, 2.0, -2.0]);
    assert!(r.sensor.xacc.is_finite() && r.state.attitude_quaternion.iter().all(|q| q.is_finite()));
    // Two actuator messages in one datagram are two steps.
    let mut two = c.actuator_frame(&[0.0; 8]);
    two.extend(c.actuator_frame(&[0.0; 8]));
    c.send_raw(&two);
    t = c.recv_reply().state.time_usec;
    let second = c.recv_reply().state.time_usec;
    assert_eq!(second, t + STEP_US);
    t = second;

    // A new address takes the link over; the old one hears nothing more.
    let mut other = Client::new(plant.addr);
    let r = other.step(&[0.0; 8]);
    assert_eq!(r.state.time_usec, t + STEP_US);
    assert!(c.silent_for(Duration::from_millis(200)));

    assert!(plant.logs_within("bad actuator values", Duration::from_secs(5)), "NaN is logged");
    assert!(plant.logs_within("new address", Duration::from_secs(5)), "address change is logged");
    assert!(plant.signal("-TERM").success());
    let counted = plant.logs_within("bad_datagrams=12", Duration::from_secs(5));
    assert!(counted, "junk counted: {:?}", plant.log.lock().unwrap());
}

fn temp_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("pacflyer-plant-test-{}-{name}", std::process::id()))
}

#[test]
fn disturbance_script_and_truth_log() {
    let script = temp_path("disturbance.toml");
    std::fs::write(
        &script,
        "[[disturbance]]\nstart_s = 0.1\nduration_s = 0.3\ntorque_body_nm = [5.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let csv = temp_path("truth.csv");
    let base = ["--start", "air", "--altitude", "50", "--airspeed", "0", "--no-noise"];
    let roll_rates = |extra: &[&str]| {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        fly(&args, 50).iter().map(|r| r.state.rollspeed).collect::<Vec<f32>>()
    };
    let calm = roll_rates(&[]);
    let pushed = roll_rates(&[
        "--disturbance-script",
        script.to_str().unwrap(),
        "--truth-log",
        csv.to_str().unwrap(),
    ]);
    // Same commands; the scripted 5 N m about x spins the aircraft up in roll, positive.
    assert_eq!(calm[..9], pushed[..9], "nothing before start_s");
    assert!(pushed[40] - calm[40] > 0.1, "roll rate {} vs {}", pushed[40], calm[40]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 51, "header + one row per step");
    assert!(lines[0].starts_with("time_s,n_m,e_m,d_m"));
    assert!(lines[50].starts_with("0.500000,"));
    let _ = std::fs::remove_file(script);
    let _ = std::fs::remove_file(csv);
}

#[test]
fn a_quiet_sender_is_waited_for() {
    let mut plant = Plant::start(&[]);
    let mut c = Client::new(plant.addr);
    let t = c.step(&[0.0; 8]).state.time_usec;
    // The plant logs the silence once (after 3 s) and does not step on its own.
    std::thread::sleep(Duration::from_millis(3000));
    assert!(plant.logs_within("lockstep waits", Duration::from_secs(5)));
    assert_eq!(c.step(&[0.0; 8]).state.time_usec, t + STEP_US);
    assert!(plant.signal("-TERM").success());
}

#[test]
fn realtime_keeps_flying_on_the_last_command() {
    let mut plant = Plant::start(&["--realtime", "--speedup", "10"]);
    let mut c = Client::new(plant.addr);
    let first = c.step(&[0.0; 8]);
    let t0 = Instant::now();
    let mut last = first.state.time_usec;
    let mut n = 0;
    while t0.elapsed() < Duration::from_millis(500) {
        let r = c.recv_reply();
        assert!(r.state.time_usec > last && r.state.time_usec % STEP_US == 0);
        last = r.state.time_usec;
        n += 1;
    }
    // 0.5 s wall at 10x and 100 Hz is about 500 steps; a loaded machine may lag.
    assert!(n >= 50, "only {n} steps in 0.5 s at --speedup 10");
    assert!(plant.signal("-TERM").success());
}

#[test]
fn command_line_errors_and_identify() {
    let code =
        |args: &[&str]| Command::new(BIN).args(args).stderr(Stdio::null()).status().unwrap().code();
    assert_eq!(code(&["--rate", "fast"]), Some(2), "bad CLI is exit 2");
    assert_eq!(code(&["--no-such-option"]), Some(2));
    assert_eq!(code(&["--rate", "0", "--bind", "127.0.0.1:0"]), Some(1), "bad value is exit 1");
    let help = Command::new(BIN).arg("--help").output().unwrap();
    let help = String::from_utf8(help.stdout).unwrap();
    for opt in [
        "--airframe",
        "--rate",
        "--seed",
        "--wind",
        "--turbulence",
        "--disturbance-script",
        "--bind",
        "--realtime",
        "--speedup",
        "--start",
        "--lat",
        "--altitude",
        "--heading",
        "--airspeed",
        "--truth-log",
        "identify",
        "bench",
    ] {
        assert!(help.contains(opt), "--help lacks {opt}");
    }
    let out = Command::new(BIN).args(["identify", "--format", "params"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mot_fr_a: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("MOT_FR_A "))
        .expect("MOT_FR_A line")
        .parse()
        .unwrap();
    assert!(mot_fr_a > 5.0, "front thrust per unit command {mot_fr_a} N");
}

/// pymavlink (an independent MAVLink implementation) drives the plant: its frames decode here
/// and ours decode there, CRC extras included.
const PYMAVLINK_CLIENT: &str = r#"
import sys
from pymavlink import mavutil
m = mavutil.mavlink_connection('udpout:' + sys.argv[1], source_system=1, source_component=1, dialect='common')
seen = {}
for i in range(100):
    m.mav.hil_actuator_controls_send(0, [1.0, 1.0, 1.0] + [0.0] * 13, 0, 0)
    while True:
        msg = m.recv_match(blocking=True, timeout=5)
        assert msg is not None, 'no reply to step %d' % i
        seen[msg.get_type()] = seen.get(msg.get_type(), 0) + 1
        if msg.get_type() == 'HIL_SENSOR':
            assert msg.time_usec == (i + 1) * 10000, msg.time_usec
            break
print('HIL_SENSOR=%d HIL_STATE_QUATERNION=%d HIL_GPS=%d' % (
    seen.get('HIL_SENSOR', 0), seen.get('HIL_STATE_QUATERNION', 0), seen.get('HIL_GPS', 0)))
"#;

#[test]
fn pymavlink_can_drive_the_plant() {
    let has_pymavlink = Command::new("python3")
        .args(["-c", "import pymavlink"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !has_pymavlink {
        // tests/setup.sh installs it; CI must not skip.
        assert!(std::env::var_os("CI").is_none(), "pymavlink missing on CI");
        eprintln!("skipped: python3 with pymavlink not found");
        return;
    }
    let mut plant = Plant::start(&[]);
    let out = Command::new("python3")
        .args(["-c", PYMAVLINK_CLIENT, &plant.addr.to_string()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("HIL_SENSOR=100 HIL_STATE_QUATERNION=100"), "{stdout}");
    assert!(!stdout.contains("HIL_GPS=0"), "{stdout}");
    assert!(plant.signal("-TERM").success());
}
