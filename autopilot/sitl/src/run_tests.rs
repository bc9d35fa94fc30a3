//! The control loop against a scripted core and a scripted plant over real UDP sockets:
//! lockstep timing, ground bytes in and out, and life after the plant stops answering.

use std::net::SocketAddr;
use std::time::Duration;

use ::mavlink::dialects::common::{HilSensorUpdatedFlags, MavMessage, HIL_SENSOR_DATA};
use ::mavlink::{MavHeader, MavlinkVersion};
use tokio::net::UdpSocket;

use crate::cli::Speedup;
use crate::core_if::SitlCore;
use crate::hil::{parse_frame, SensorSet};
use crate::links::{self, LinkOut, LinkSpec};
use crate::plant_child::PlantChild;
use crate::plant_link::PlantLink;
use crate::run::{End, Settings, Shell, Signals};
use pacflyer_autopilot::actuators::ActuatorCommands;
use pacflyer_autopilot::sensors::{BatterySample, GpsFix, RcInput};
use pacflyer_autopilot::time::Micros;

/// Echoes every ground chunk back on its link, prefixed with "ECHO"; records its inputs.
#[derive(Default)]
struct ScriptedCore {
    sensor_times: Vec<u64>,
    link_bytes: Vec<(u64, usize, Vec<u8>)>,
    queues: [Vec<Vec<u8>>; 2],
    updates: u64,
    load: Option<u16>,
}

impl SitlCore for ScriptedCore {
    fn link_count(&self) -> usize {
        2
    }
    fn handle_sensors(&mut self, now: Micros, s: &SensorSet) {
        assert!(s.imu.is_some());
        self.sensor_times.push(now.0);
    }
    fn handle_gps(&mut self, _: Micros, _: &GpsFix) {}
    fn handle_rc(&mut self, _: Micros, _: &RcInput) {}
    fn handle_battery(&mut self, _: Micros, _: &BatterySample) {}
    fn set_load_permille(&mut self, load: u16) {
        self.load = Some(load);
    }
    fn handle_link_bytes(&mut self, now: Micros, link: usize, bytes: &[u8]) {
        self.link_bytes.push((now.0, link, bytes.to_vec()));
        let mut e = b"ECHO".to_vec();
        e.extend_from_slice(bytes);
        self.queues[link].push(e);
    }
    fn update(&mut self, _: Micros) {
        self.updates += 1;
    }
    fn poll_at(&self, _: Micros) -> Option<Micros> {
        None
    }
    fn actuators(&self) -> ActuatorCommands {
        ActuatorCommands::SAFE
    }
    fn armed(&self) -> bool {
        false
    }
    fn poll_link_frame(&mut self, link: usize, buf: &mut [u8]) -> Option<usize> {
        let f = self.queues[link].pop()?;
        buf[..f.len()].copy_from_slice(&f);
        Some(f.len())
    }
    fn system_id(&self) -> u8 {
        1
    }
    fn set_system_id(&mut self, _: Micros, id: u8) -> Result<(), String> {
        Err(format!("scripted core keeps id 1, not {id}"))
    }
    fn send_statustext(&mut self, _: Micros, _: u8, text: &str) {
        for q in &mut self.queues {
            q.push(text.as_bytes().to_vec());
        }
    }
}

/// A plant's HIL_SENSOR frame at `time_usec` with only the vertical specific force set.
fn sensor_frame(time_usec: u64, zacc: f32) -> Vec<u8> {
    let msg = MavMessage::HIL_SENSOR(HIL_SENSOR_DATA {
        time_usec,
        zacc,
        fields_updated: HilSensorUpdatedFlags::HIL_SENSOR_UPDATED_XACC,
        ..Default::default()
    });
    let mut f = Vec::new();
    ::mavlink::write_versioned_msg(&mut f, MavlinkVersion::V2, MavHeader::default(), &msg).unwrap();
    f
}

/// Answers `steps` actuator messages with a HIL_SENSOR 10 ms later each, then goes silent.
async fn scripted_plant(sock: UdpSocket, steps: u32) {
    let mut buf = vec![0u8; 2048];
    let mut t = 1_000_000u64;
    for _ in 0..steps {
        let (n, from) = sock.recv_from(&mut buf).await.unwrap();
        assert!(matches!(parse_frame(&buf[..n]), Some(MavMessage::HIL_ACTUATOR_CONTROLS(_))));
        t += 10_000;
        sock.send_to(&sensor_frame(t, -9.81), from).await.unwrap();
    }
    // Keep the socket open but never answer again: a hung plant.
    tokio::time::sleep(Duration::from_secs(30)).await;
}

/// On the SITL's runtime (one worker for the tasks: here the scripted plant and ground
/// station; the loop blocks the test's own thread while it waits for the plant).
#[tokio::test(flavor = "multi_thread", worker_threads = 1)]
async fn lockstep_links_and_plant_loss() {
    let plant_sock = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let plant_addr = plant_sock.local_addr().unwrap();
    let gcs = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let gcs_addr: SocketAddr = gcs.local_addr().unwrap();
    let (ground, rx) = links::open(&[LinkSpec::UdpOut(gcs_addr)]).await.unwrap();
    let LinkOut::Udp { sock, .. } = &ground[0].out else { panic!() };
    let link_addr = sock.get_ref().local_addr().unwrap();
    let mut plant = PlantLink::bind("127.0.0.1:0".parse().unwrap(), plant_addr, 1, 1).unwrap();
    // A stand-in child process: the loop must kill it when the plant stops answering.
    let mut child = PlantChild::spawn(&"sleep".into(), &["30".into()]).unwrap();
    let settings = Settings {
        speedup: Speedup::Max,
        duration_us: Some(1_000_000 + 1_500_000),
        plant_timeout: Duration::from_millis(200),
        stats_interval: None,
        vehicle_sysid: 1,
    };
    let mut shell = Shell::new(ScriptedCore::default(), ground, rx, Micros(1_000_000), settings);
    tokio::spawn(scripted_plant(plant_sock, 100));
    let gcs_task = tokio::spawn(async move {
        let mut got = Vec::new();
        let mut buf = vec![0u8; 2048];
        gcs.send_to(b"PING1", link_addr).await.unwrap();
        // Wait well past the plant's end (0.2 s timeout) and ping again.
        let deadline = tokio::time::Instant::now() + Duration::from_millis(900);
        let mut pinged = false;
        while let Ok(Ok((n, _))) = tokio::time::timeout_at(deadline, gcs.recv_from(&mut buf)).await
        {
            got.push(buf[..n].to_vec());
            if !pinged && got.iter().any(|g| g.starts_with(b"SITL: plant lost")) {
                gcs.send_to(b"PING2", link_addr).await.unwrap();
                pinged = true;
            }
        }
        got
    });
    let mut signals = Signals::install().unwrap();
    let end = shell.run(&mut plant, &mut child, &mut signals).await;
    assert!(matches!(end, End::Duration), "{end:?}");
    let core = &shell.core;
    assert_eq!(core.sensor_times.len(), 100);
    for (i, t) in core.sensor_times.iter().enumerate() {
        assert_eq!(*t, 1_000_000 + 10_000 * (i as u64 + 1), "the plant's time is the core's clock");
    }
    assert!(core.updates >= 100, "update runs every step and keeps running without the plant");
    let load = core.load.expect("the loop reports its load for SYS_STATUS");
    assert!(load <= 1000, "{load}");
    assert!(shell.now.0 >= 2_500_000, "time went on after the plant was lost");
    assert!(child.try_wait().is_some(), "the hung plant was killed");
    let got = gcs_task.await.unwrap();
    assert!(
        got.iter().any(|g| g == b"ECHOPING1"),
        "ground bytes reach the core and answers go back"
    );
    assert!(got.iter().any(|g| g == b"ECHOPING2"), "links are served after the plant is gone");
    let pings: Vec<_> = core.link_bytes.iter().filter(|(_, l, _)| *l == 0).collect();
    assert_eq!(pings.len(), 2);
    assert!(pings[0].0 < 2_000_000, "PING1 arrived during the lockstep phase");
    assert!(pings[1].0 >= 2_000_000, "PING2 handled after the plant's last step");
}

/// A core whose update is split: `update_actuators` numbers its commands, `update_rest` then
/// changes what `actuators()` would say (as a disarm in the outer tasks does).
#[derive(Default)]
struct SplitCore {
    steps: u32,
    /// (time of update_actuators, time of the update_rest after it).
    calls: Vec<(u64, Option<u64>)>,
}

impl SplitCore {
    fn numbered(n: u32) -> ActuatorCommands {
        let mut c = ActuatorCommands::SAFE;
        c.0[0] = n as f32 * 1e-3;
        c
    }
}

impl SitlCore for SplitCore {
    fn link_count(&self) -> usize {
        1
    }
    fn handle_sensors(&mut self, _: Micros, _: &SensorSet) {}
    fn handle_gps(&mut self, _: Micros, _: &GpsFix) {}
    fn handle_rc(&mut self, _: Micros, _: &RcInput) {}
    fn handle_battery(&mut self, _: Micros, _: &BatterySample) {}
    fn set_load_permille(&mut self, _: u16) {}
    fn handle_link_bytes(&mut self, _: Micros, _: usize, _: &[u8]) {}
    fn update(&mut self, _: Micros) {
        panic!("the lockstep loop runs the update in its two parts");
    }
    fn update_actuators(&mut self, now: Micros) -> ActuatorCommands {
        assert!(self.calls.last().is_none_or(|c| c.1.is_some()), "update_rest was skipped");
        self.steps += 1;
        self.calls.push((now.0, None));
        Self::numbered(self.steps)
    }
    fn update_rest(&mut self, now: Micros) {
        let last = self.calls.last_mut().expect("update_actuators first");
        assert_eq!(last.1, None, "one update_rest per update_actuators");
        last.1 = Some(now.0);
    }
    fn poll_at(&self, _: Micros) -> Option<Micros> {
        None
    }
    fn actuators(&self) -> ActuatorCommands {
        // What the rest left: never what the plant must get.
        let mut c = ActuatorCommands::SAFE;
        c.0[0] = if self.calls.last().is_some_and(|c| c.1.is_some()) { 0.9 } else { 0.0 };
        c
    }
    fn armed(&self) -> bool {
        false
    }
    fn poll_link_frame(&mut self, _: usize, _: &mut [u8]) -> Option<usize> {
        None
    }
    fn system_id(&self) -> u8 {
        1
    }
    fn set_system_id(&mut self, _: Micros, _: u8) -> Result<(), String> {
        Ok(())
    }
    fn send_statustext(&mut self, _: Micros, _: u8, _: &str) {}
}

/// Answers every actuator message with a HIL_SENSOR 10 ms later; returns the first channel of
/// each message it got.
async fn recording_plant(sock: UdpSocket, steps: u32) -> Vec<f32> {
    let mut buf = vec![0u8; 2048];
    let mut got = Vec::new();
    let mut t = 1_000_000u64;
    for _ in 0..steps {
        let (n, from) = sock.recv_from(&mut buf).await.unwrap();
        let Some(MavMessage::HIL_ACTUATOR_CONTROLS(a)) = parse_frame(&buf[..n]) else {
            panic!("not an actuator message")
        };
        got.push(a.controls[0]);
        t += 10_000;
        sock.send_to(&sensor_frame(t, 0.0), from).await.unwrap();
    }
    got
}

/// At `max` and paced alike, the plant gets the commands of `update_actuators` (not what the
/// core's outputs are after `update_rest`), and every step runs both parts at the step's time;
/// the last step (the duration reached) sends nothing, so the plant steps once per update.
#[tokio::test(flavor = "multi_thread", worker_threads = 1)]
async fn the_plant_gets_the_commands_of_the_first_part_of_the_update() {
    for speedup in [Speedup::Max, Speedup::Factor(20.0)] {
        let plant_sock = UdpSocket::bind("127.0.0.1:0").await.unwrap();
        let plant_addr = plant_sock.local_addr().unwrap();
        let (ground, rx) = links::open(&[]).await.unwrap();
        let mut plant = PlantLink::bind("127.0.0.1:0".parse().unwrap(), plant_addr, 1, 1).unwrap();
        let mut child = PlantChild::spawn(&"sleep".into(), &["30".into()]).unwrap();
        let settings = Settings {
            speedup,
            // The first contact's step at 1.00 s, then 20 more.
            duration_us: Some(1_000_000 + 200_000),
            plant_timeout: Duration::from_secs(2),
            stats_interval: None,
            vehicle_sysid: 1,
        };
        let mut shell = Shell::new(SplitCore::default(), ground, rx, Micros(1_000_000), settings);
        let plant_task = tokio::spawn(recording_plant(plant_sock, 20));
        let mut signals = Signals::install().unwrap();
        let end = shell.run(&mut plant, &mut child, &mut signals).await;
        assert!(matches!(end, End::Duration), "{speedup:?}: {end:?}");
        let _ = child.shutdown(Duration::from_millis(20)).await;
        let got = plant_task.await.unwrap();
        // The first message: the core's commands before any update (no rest has run).
        assert_eq!(got[0], 0.0, "{speedup:?}");
        for (i, c) in got.iter().enumerate().skip(1) {
            assert_eq!(*c, SplitCore::numbered(i as u32).0[0], "{speedup:?}: message {i}");
        }
        let calls = &shell.core.calls;
        assert_eq!(calls.len(), 20, "{speedup:?}");
        for (i, (t, rest)) in calls.iter().enumerate() {
            assert_eq!(*t, 1_000_000 + 10_000 * (i as u64 + 1), "{speedup:?}");
            assert_eq!(*rest, Some(*t), "{speedup:?}: the rest at the step's time");
        }
    }
}
