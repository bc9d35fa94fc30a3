//! The simulated board as the SITL shell's "core" ([`SitlCore`]): the shell's loop, plant
//! link, ground links, mission runner and summary drive the board exactly as they drive the
//! autopilot core in `pacflyer-sitl`, but here every input becomes a pin, bus or UART event
//! of the simulated APM 2.5, and every output is read back from its pins.
//!
//! Clock: the plant's time is the board's. Cycle 0 of the CPU is the plant's first answer;
//! `update(now)` hands the servos' view of the outputs at `now` to the plant, then runs the
//! firmware from `now` for one plant step with the sensors of `now` on the chips (lockstep on
//! CPU cycles: the same flight always takes the same cycles).
//!
//! Ground links: the firmware has one telemetry port (USART0); every shell link (the TCP
//! server, the mission runner) is a client of it. Their whole frames are merged into USART0's
//! receiver, and every frame the firmware sends goes to all of them.

use std::collections::VecDeque;
use std::net::{SocketAddr, UdpSocket};

use pacflyer_autopilot::actuators::ActuatorCommands;
use pacflyer_autopilot::gcs::text::Text;
use pacflyer_autopilot::mavlink::frame;
use pacflyer_autopilot::sensors::{BatterySample, GpsFix, RcInput};
use pacflyer_autopilot::storage::Storage;
use pacflyer_autopilot::time::Micros;
use pacflyer_sitl::core_if::SitlCore;
use pacflyer_sitl::framing::{common_crc_extra, message_id, Chunk, FrameSplitter, STX_V1};
use pacflyer_sitl::hil::SensorSet;
use pacflyer_sitl::storage_file::FileStorage;

use crate::board::Board;
use crate::chip::{ChipError, Mcu, CYCLES_PER_US};
use crate::models::ppm;

/// Shell links sharing USART0 (TCP servers and the mission runner).
pub const LINKS: usize = 4;
/// Frames kept per link for the shell before the oldest are dropped.
const LINK_QUEUE_FRAMES: usize = 1024;
/// The EEPROM is compared with the storage file this often (simulated), and written through.
const EEPROM_SAVE_US: u64 = 1_000_000;
/// Component id of the simulator's own STATUSTEXTs (not the firmware's 1).
const BOARDSIM_COMPID: u8 = 200;

/// RC input as ArduPilot's SITL takes it: UDP datagrams of 8 or 16 little-endian u16 pulse
/// widths in microseconds.
pub struct RcUdp {
    sock: UdpSocket,
    timeout_us: u64,
    last: Option<([u16; ppm::CHANNELS], u64)>,
    pub packets: u64,
    pub bad_packets: u64,
}

impl RcUdp {
    pub fn bind(addr: SocketAddr, timeout_us: u64) -> std::io::Result<Self> {
        let sock = UdpSocket::bind(addr)?;
        sock.set_nonblocking(true)?;
        Ok(Self { sock, timeout_us, last: None, packets: 0, bad_packets: 0 })
    }

    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.sock.local_addr()
    }

    /// Take the datagrams that arrived; the channels the receiver outputs at `now_us`.
    pub fn poll(&mut self, now_us: u64) -> Option<[u16; ppm::CHANNELS]> {
        let mut buf = [0u8; 64];
        loop {
            match self.sock.recv_from(&mut buf) {
                Ok((n, _)) => match parse_rc(&buf[..n]) {
                    Some(ch) => {
                        self.packets += 1;
                        self.last = Some((ch, now_us));
                    }
                    None => self.bad_packets += 1,
                },
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
                Err(_) => break,
            }
        }
        let (ch, t) = self.last?;
        (now_us.saturating_sub(t) <= self.timeout_us).then_some(ch)
    }
}

/// 8 or 16 little-endian u16 pulse widths; the 32U2 encodes the first 8.
pub fn parse_rc(d: &[u8]) -> Option<[u16; ppm::CHANNELS]> {
    if d.len() != 16 && d.len() != 32 {
        return None;
    }
    Some(std::array::from_fn(|i| u16::from_le_bytes([d[2 * i], d[2 * i + 1]])))
}

/// CPU load as the simulator measures it from outside: the firmware sleeps until its next
/// loop step, so the cycles it is awake (main loop and interrupts) over all cycles is its
/// load, and the longest awake run is its longest loop step (with the interrupts in it).
#[derive(Clone, Copy, Debug, Default)]
pub struct LoadReport {
    pub cycles: u64,
    pub awake_cycles: u64,
    /// Longest uninterrupted awake run, cycles.
    pub max_awake_span: u64,
    /// Simulated time of the lockstep step that held the longest run, us (to find its cause
    /// in a telemetry log or a profile).
    pub max_awake_at_us: u64,
    pub awake_spans: u64,
}

impl LoadReport {
    fn add(&mut self, cycles: u64, a: &crate::chip::ffi::BsAwake, at_us: u64) {
        self.cycles += cycles;
        self.awake_cycles += a.awake_cycles;
        self.awake_spans += a.spans;
        if a.max_span > self.max_awake_span {
            self.max_awake_span = a.max_span;
            self.max_awake_at_us = at_us;
        }
    }

    /// Average load, 0..1.
    pub fn load(&self) -> f64 {
        self.awake_cycles as f64 / self.cycles.max(1) as f64
    }
}

/// The boot (sensor set-up with its waits) is not a loop step: the first this many simulated
/// microseconds are reported apart.
pub const BOOT_US: u64 = 5_000_000;

/// What the simulator measured, for the summary after the run.
#[derive(Clone, Copy, Debug, Default)]
pub struct BoardReport {
    pub sim_us: u64,
    pub boot: LoadReport,
    pub disarmed: LoadReport,
    pub armed: LoadReport,
    pub stopped: bool,
    /// Bus misuse the chip models saw: each is a driver timing fault a real part would punish.
    pub faults: BusFaults,
}

/// Transactions a real part would answer with zeros or a wrong result.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BusFaults {
    /// MS5611 commands while a conversion ran (ignored; an ADC read then gives 0).
    pub baro_busy_commands: u64,
    /// MS5611 ADC reads with no finished conversion.
    pub baro_empty_reads: u64,
    /// SPI bytes with both chip selects low.
    pub spi_both_selected: u64,
}

pub type ReportHandle = std::rc::Rc<std::cell::Cell<BoardReport>>;

pub struct BoardCore {
    mcu: Mcu<Board>,
    storage: FileStorage,
    saved_eeprom: Vec<u8>,
    next_save_us: u64,
    t0_us: u64,
    prev_us: u64,
    step_us: u64,
    /// Commands the servos and ESCs follow, read from the pins at the last `update`.
    commands: ActuatorCommands,
    armed: bool,
    sysid: u8,
    splitter: FrameSplitter,
    frames: Vec<VecDeque<Vec<u8>>>,
    pub rc: Option<RcUdp>,
    stopped: Option<ChipError>,
    report: ReportHandle,
    seq: u8,
    /// Where to write the flat profile at the end (the chip counts when this is set).
    profile_out: Option<std::path::PathBuf>,
}

impl BoardCore {
    /// The board with `mcu` (firmware loaded), its EEPROM from `storage`, at plant time `now`.
    pub fn new(
        mut mcu: Mcu<Board>,
        mut storage: FileStorage,
        now: Micros,
        rc: Option<RcUdp>,
        report: ReportHandle,
    ) -> Self {
        let mut image = vec![0xFFu8; storage.capacity().min(crate::chip::EEPROM_BYTES)];
        if storage.read(0, &mut image).is_ok() {
            mcu.set_eeprom(&image);
        }
        mcu.with(|b, chip| b.attach(chip));
        Self {
            saved_eeprom: mcu.eeprom(),
            mcu,
            storage,
            next_save_us: EEPROM_SAVE_US,
            t0_us: now.0,
            prev_us: now.0,
            step_us: 0,
            commands: ActuatorCommands::SAFE,
            armed: false,
            sysid: 1,
            splitter: FrameSplitter::new(common_crc_extra),
            frames: (0..LINKS).map(|_| VecDeque::new()).collect(),
            rc,
            stopped: None,
            report,
            seq: 0,
            profile_out: None,
        }
    }

    /// Write the chip's profile (started with [`Mcu::start_profile`]) to `path` when the board
    /// is dropped: one line `ADDRESS CYCLES` (hex byte address, decimal) per executed word,
    /// then the call graph as `call CALLER CALLEE CYCLES CALLS` lines (inclusive awake
    /// cycles), then the longest armed awake run (`span` and its `run` lines), for
    /// firmware/profile.py to put names on.
    pub fn with_profile_out(mut self, path: std::path::PathBuf) -> Self {
        self.profile_out = Some(path);
        self
    }

    fn write_profile(&self, path: &std::path::Path) -> std::io::Result<()> {
        use std::io::Write;
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        for (word, &cycles) in self.mcu.profile().iter().enumerate() {
            if cycles != 0 {
                writeln!(f, "{:x} {cycles}", word * 2)?;
            }
        }
        let (edges, lost) = self.mcu.call_graph();
        writeln!(f, "# call graph: caller callee cycles calls; {lost} calls not counted")?;
        for e in edges {
            writeln!(f, "call {:x} {:x} {} {}", e.caller, e.callee, e.cycles, e.calls)?;
        }
        let (start, span, calls, lost) = self.mcu.longest_run();
        writeln!(
            f,
            "# the longest armed awake run: span START_CYCLE CYCLES LOST (the calls at its end \
             that did not fit), then its calls as they returned: run END_OFFSET DEPTH FUNCTION \
             CYCLES"
        )?;
        writeln!(f, "span {start} {span} {lost}")?;
        for c in calls {
            writeln!(f, "run {} {} {:x} {}", c.end_offset, c.depth, c.func, c.cycles)?;
        }
        f.flush()
    }

    pub fn board(&self) -> &Board {
        self.mcu.periph()
    }

    /// Why the firmware stopped running, if it did.
    pub fn stopped(&self) -> Option<&ChipError> {
        self.stopped.as_ref()
    }

    pub fn report(&self) -> BoardReport {
        self.report.get()
    }

    /// Simulated time since the CPU's reset, microseconds.
    pub fn board_time_us(&self) -> u64 {
        self.mcu.cycle() / CYCLES_PER_US
    }

    fn take_telemetry(&mut self) {
        let bytes = self.mcu.with(|b, _| std::mem::take(&mut b.telemetry_out));
        let mut chunks: Vec<Vec<u8>> = Vec::new();
        self.splitter.push(&bytes, &mut |c| match c {
            Chunk::Frame(f) | Chunk::Junk(f) => chunks.push(f.to_vec()),
        });
        for f in chunks {
            self.note_frame(&f);
            for q in &mut self.frames {
                if q.len() >= LINK_QUEUE_FRAMES {
                    q.pop_front();
                }
                q.push_back(f.clone());
            }
        }
    }

    /// Follow the vehicle's HEARTBEAT (system id, armed) for the shell and the plant.
    fn note_frame(&mut self, f: &[u8]) {
        if message_id(f) != Some(0) {
            return;
        }
        let (hdr, sys) = if f[0] == STX_V1 { (6, 3) } else { (10, 5) };
        let payload_len = f[1] as usize;
        // base_mode is payload byte 6 (MAVLink 2 may truncate trailing zeros).
        let base_mode = if payload_len > 6 { f[hdr + 6] } else { 0 };
        // MAV_TYPE_GCS (6) heartbeats are ground stations', not the vehicle's.
        let mavtype = if payload_len > 4 { f[hdr + 4] } else { 0 };
        if mavtype != 6 {
            self.armed = base_mode & 0x80 != 0;
            self.sysid = f[sys];
        }
    }

    /// The EEPROM into the storage file when it changed: the whole image at once, so a kill
    /// of this process leaves the file as the EEPROM was at one instant (a state a reset could
    /// leave, which the core's storage journal recovers from), never the changed bytes half
    /// copied in address order.
    fn save_eeprom(&mut self) {
        let now = self.mcu.eeprom();
        if now == self.saved_eeprom {
            return;
        }
        if let Err(e) = self.storage.replace_range(0, &now) {
            tracing::warn!("EEPROM image not saved: {e}");
            return;
        }
        self.saved_eeprom = now;
    }

    fn own_statustext(&mut self, severity: u8, text: &str) {
        let msg = pacflyer_autopilot::gcs::render::statustext(severity, &Text::new(text));
        let mut buf = [0u8; frame::MIN_SERIALIZE_BUF];
        if let Some(n) = frame::serialize(
            frame::Version::V2,
            self.seq,
            self.sysid,
            BOARDSIM_COMPID,
            &msg,
            &mut buf,
        ) {
            self.seq = self.seq.wrapping_add(1);
            for q in &mut self.frames {
                q.push_back(buf[..n].to_vec());
            }
        }
    }
}

impl Drop for BoardCore {
    fn drop(&mut self) {
        if let Some(path) = &self.profile_out {
            if let Err(e) = self.write_profile(path) {
                tracing::warn!(path = %path.display(), "profile not written: {e}");
            }
        }
        self.save_eeprom();
    }
}

impl SitlCore for BoardCore {
    fn link_count(&self) -> usize {
        LINKS
    }

    fn handle_sensors(&mut self, _now: Micros, s: &SensorSet) {
        self.mcu.with(|b, chip| b.set_sensors(chip, s));
    }

    fn handle_gps(&mut self, now: Micros, fix: &GpsFix) {
        let t = now.0.saturating_sub(self.t0_us);
        self.mcu.with(|b, _| b.gps_solution(t, fix));
    }

    fn handle_rc(&mut self, _now: Micros, _rc: &RcInput) {
        // RC reaches the board through the 32U2's PPM stream (the --rc-udp port), not the plant.
    }

    fn handle_battery(&mut self, _now: Micros, sample: &BatterySample) {
        self.mcu.with(|b, chip| b.set_battery(chip, sample));
    }

    fn handle_link_bytes(&mut self, _now: Micros, _link: usize, bytes: &[u8]) {
        self.mcu.with(|b, _| b.telemetry_in(bytes));
    }

    fn update(&mut self, now: Micros) {
        if now.0 > self.prev_us {
            self.step_us = now.0 - self.prev_us;
            self.prev_us = now.0;
        }
        if self.stopped.is_some() || self.step_us == 0 {
            return;
        }
        let cycle = self.mcu.cycle();
        self.commands = self.mcu.with(|b, _| b.actuators(cycle));
        let rel_us = now.0 - self.t0_us;
        if let Some(rc) = &mut self.rc {
            let ch = rc.poll(rel_us);
            self.mcu.with(|b, _| b.set_rc(ch));
        }
        let target = (rel_us + self.step_us) * CYCLES_PER_US;
        let from = self.mcu.cycle();
        if let Err(e) = self.mcu.run_until(target) {
            tracing::error!("{e}");
            self.own_statustext(2, "BOARDSIM: firmware stopped");
            self.stopped = Some(e);
        }
        let a = self.mcu.take_awake();
        let mut r = self.report.get();
        let phase = if rel_us < BOOT_US {
            &mut r.boot
        } else if self.armed {
            &mut r.armed
        } else {
            &mut r.disarmed
        };
        phase.add(self.mcu.cycle() - from, &a, rel_us);
        // The runs that end in the next step count as armed if this one did.
        self.mcu.trace_select(rel_us >= BOOT_US && self.armed);
        r.sim_us = self.mcu.cycle() / CYCLES_PER_US;
        r.stopped = self.stopped.is_some();
        r.faults = self.mcu.with(|b, _| BusFaults {
            baro_busy_commands: b.baro.busy_commands,
            baro_empty_reads: b.baro.empty_reads,
            spi_both_selected: b.stats.spi_both_selected,
        });
        self.report.set(r);
        self.take_telemetry();
        if rel_us >= self.next_save_us {
            self.next_save_us = rel_us + EEPROM_SAVE_US;
            self.save_eeprom();
        }
    }

    fn poll_at(&self, _now: Micros) -> Option<Micros> {
        None
    }

    fn actuators(&self) -> ActuatorCommands {
        self.commands
    }

    fn armed(&self) -> bool {
        self.armed
    }

    fn poll_link_frame(&mut self, link: usize, buf: &mut [u8]) -> Option<usize> {
        let f = self.frames.get_mut(link)?.pop_front()?;
        let n = f.len().min(buf.len());
        buf[..n].copy_from_slice(&f[..n]);
        Some(n)
    }

    fn system_id(&self) -> u8 {
        self.sysid
    }

    fn set_system_id(&mut self, _now: Micros, _id: u8) -> Result<(), String> {
        Err("the firmware's system id is its parameter SYSID_THISMAV: set it over MAVLink".into())
    }

    fn set_load_permille(&mut self, _load: u16) {
        // The firmware measures its own load (SYS_STATUS); the simulator's is in `load()`.
    }

    fn send_statustext(&mut self, _now: Micros, severity: u8, text: &str) {
        self.own_statustext(severity, text);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rc_packets_of_8_or_16_channels() {
        let mut d = Vec::new();
        for c in [1500u16, 1100, 1900, 1000, 2000, 1500, 1500, 1234] {
            d.extend(c.to_le_bytes());
        }
        assert_eq!(parse_rc(&d).unwrap()[7], 1234);
        d.extend([0u8; 16]);
        assert_eq!(parse_rc(&d).unwrap()[2], 1900);
        assert!(parse_rc(&d[..10]).is_none());
    }

    #[test]
    fn rc_stops_after_the_timeout() {
        let mut rc = RcUdp::bind("127.0.0.1:0".parse().unwrap(), 500_000).unwrap();
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        let pkt: Vec<u8> = [1500u16; 8].iter().flat_map(|c| c.to_le_bytes()).collect();
        tx.send_to(&pkt, rc.local_addr().unwrap()).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(50));
        assert_eq!(rc.poll(1_000_000), Some([1500; 8]));
        assert_eq!(rc.poll(1_400_000), Some([1500; 8]));
        assert_eq!(rc.poll(1_600_000), None, "no packet for 0.6 s: PPM stops");
        tx.send_to(&pkt[..5], rc.local_addr().unwrap()).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(50));
        rc.poll(1_700_000);
        assert_eq!(rc.bad_packets, 1);
    }
}
