//! The encoder against a small reader written from the format's description (the e2e test
//! reads whole logs with pymavlink's DFReader).

use super::format::{field_len, Format, Record, Sink, FMT_TYPE, HEAD};
use super::records::{self as r, ALL};
use super::*;
use crate::params::Params;
use proptest::prelude::*;

#[derive(Default)]
struct Buf(std::vec::Vec<u8>);

impl Sink for Buf {
    fn write(&mut self, record: &[u8]) {
        self.0.extend_from_slice(record);
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Value {
    U(u64),
    I(i64),
    F(f64),
    S(std::string::String),
}

/// A decoded FMT: type -> (name, format, labels).
type Formats =
    std::collections::BTreeMap<u8, (std::string::String, std::string::String, std::string::String)>;

fn cstr(b: &[u8]) -> std::string::String {
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    std::string::String::from_utf8(b[..end].to_vec()).unwrap()
}

fn field(c: u8, b: &[u8]) -> Value {
    match c {
        b'B' | b'M' => Value::U(b[0] as u64),
        b'b' => Value::I(b[0] as i8 as i64),
        b'H' => Value::U(u16::from_le_bytes([b[0], b[1]]) as u64),
        b'I' => Value::U(u32::from_le_bytes(b[..4].try_into().unwrap()) as u64),
        b'i' | b'L' => Value::I(i32::from_le_bytes(b[..4].try_into().unwrap()) as i64),
        b'Q' => Value::U(u64::from_le_bytes(b[..8].try_into().unwrap())),
        b'f' => Value::F(f32::from_le_bytes(b[..4].try_into().unwrap()) as f64),
        b'd' => Value::F(f64::from_le_bytes(b[..8].try_into().unwrap())),
        b'n' | b'N' | b'Z' => Value::S(cstr(b)),
        _ => panic!("format char {c}"),
    }
}

/// Every record of `log` as (name, fields), FMT records included, as a reader that knows
/// only FMT would see them.
fn parse(log: &[u8]) -> std::vec::Vec<(std::string::String, std::vec::Vec<Value>)> {
    let mut formats = Formats::new();
    formats.insert(FMT_TYPE, ("FMT".into(), "BBnNZ".into(), "".into()));
    let mut out = std::vec::Vec::new();
    let mut at = 0;
    while at < log.len() {
        assert_eq!(log[at..at + 2], HEAD, "header at {at}");
        let id = log[at + 2];
        let (name, fmt, _) = formats.get(&id).unwrap_or_else(|| panic!("no FMT for {id}")).clone();
        let mut p = at + 3;
        let mut fields = std::vec::Vec::new();
        for c in fmt.bytes() {
            let n = field_len(c).unwrap();
            fields.push(field(c, &log[p..p + n]));
            p += n;
        }
        if id == FMT_TYPE {
            let (Value::U(t), Value::U(len)) = (&fields[0], &fields[1]) else { panic!() };
            let (Value::S(n), Value::S(f), Value::S(l)) = (&fields[2], &fields[3], &fields[4])
            else {
                panic!()
            };
            // The stated length is the sum of the field lengths.
            let sum: usize = 3 + f.bytes().map(|c| field_len(c).unwrap()).sum::<usize>();
            assert_eq!(*len as usize, sum, "{n}");
            formats.insert(*t as u8, (n.clone(), f.clone(), l.clone()));
        }
        out.push((name, fields));
        at = p;
    }
    out
}

#[test]
fn every_format_is_consistent() {
    let mut ids = std::collections::BTreeSet::new();
    for f in ALL {
        assert!(ids.insert(f.id), "{} reuses id {}", f.name, f.id);
        assert!(f.name.len() <= 4 && f.fmt.len() <= 16 && f.labels.len() <= 64, "{}", f.name);
        let cols = f.labels.split(',').count();
        assert_eq!(cols, f.fmt.len(), "{} columns", f.name);
        assert_eq!(f.units.len(), cols, "{} units", f.name);
        assert_eq!(f.mults.len(), cols, "{} mults", f.name);
        assert!(f.record_len().is_some_and(|n| n <= format::MAX_RECORD), "{}", f.name);
        for u in f.units.bytes() {
            assert!(format::UNITS.iter().any(|(c, _)| *c == u), "{} unit {}", f.name, u as char);
        }
        for m in f.mults.bytes() {
            assert!(format::MULTS.iter().any(|(c, _)| *c == m), "{} mult {}", f.name, m as char);
        }
    }
}

#[test]
fn header_and_a_record_round_trip() {
    let params = Params::defaults();
    let mut buf = Buf::default();
    r::write_header(&mut buf, Micros(1234), &params);
    let mut t = Telemetry::initial();
    t.euler_rad = [0.1, -0.2, 3.0];
    t.nav.nav_roll_rad = 0.05;
    let att = r::att(Micros(5_000_000), &t);
    assert!(r::length_matches(&r::ATT, &att));
    buf.write(att.bytes());
    let recs = parse(&buf.0);
    let names: std::collections::BTreeSet<_> = recs.iter().map(|(n, _)| n.as_str()).collect();
    for n in ["FMT", "UNIT", "MULT", "FMTU", "MSG", "PARM", "ATT"] {
        assert!(names.contains(n), "{n} missing");
    }
    let parms = recs.iter().filter(|(n, _)| n == "PARM").count();
    assert_eq!(parms, crate::params::COUNT);
    let (_, f) = recs.iter().find(|(n, _)| n == "ATT").unwrap();
    assert_eq!(f[0], Value::U(5_000_000));
    let Value::F(roll) = f[2] else { panic!() };
    assert!((roll - 0.1f64.to_degrees()).abs() < 1e-4, "{roll}");
    let Value::F(yaw) = f[6] else { panic!() };
    assert!((yaw - 3.0f64.to_degrees()).abs() < 1e-3, "{yaw}");
    let (_, p) = recs.iter().find(|(n, _)| n == "PARM").unwrap();
    assert_eq!(p[1], Value::S(crate::params::def(0).unwrap().name.as_str().into()));
}

#[test]
fn gps_time_of_a_known_instant() {
    // 2024-01-01T00:00:00Z is GPS week 2295, Monday: 1 day + 18 s into the week.
    assert_eq!(r::gps_week_ms(1_704_067_200_000_000), (2295, 86_418_000));
    assert_eq!(r::gps_week_ms(0), (0, 0));
}

#[test]
fn every_builder_matches_its_format() {
    let t = Telemetry::initial();
    let now = Micros(1);
    let imu = ImuSample { accel_m_s2: [0.0, 0.0, -9.8], gyro_rad_s: [0.0; 3] };
    let baro = BaroSample { pressure_pa: 101_000.0, temperature_c: 20.0 };
    let mag = MagSample { field_gauss: [0.2, 0.0, 0.4] };
    let arsp = AirspeedSample { diff_pressure_pa: 50.0, temperature_c: 20.0 };
    let bat = crate::battery::BatteryReport {
        voltage_v: 12.0,
        current_a: Some(3.0),
        consumed_mah: 10.0,
        consumed_wh: 0.1,
        remaining_pct: Some(90),
        cells_mv: [0; crate::types::sensors::BATTERY_MAX_CELLS],
        healthy: true,
        failsafe: crate::battery::Level::None,
    };
    let cases: [(Format, Record); 17] = [
        (r::MSG, r::msg(now, b"x")),
        (r::MODE, r::mode(now, FlightMode::QHover)),
        (r::EV, r::ev(now, event::ARMED)),
        (r::TRN, r::trn(now, 1, 3)),
        (r::ATT, r::att(now, &t)),
        (r::IMU, r::imu(now, &imu)),
        (r::BARO, r::baro(now, &baro, 101_325.0)),
        (r::MAG, r::mag(now, &mag)),
        (r::GPS, r::gps(now, &t)),
        (r::ARSP, r::arsp(now, 10.0, &arsp)),
        (r::RCIN, r::rcin(now, &[1500; 16])),
        (r::RCOU, r::rcou(now, &[1500; 8])),
        (r::BAT, r::bat(now, &bat)),
        (r::CTUN, r::ctun(now, &t)),
        (r::NTUN, r::ntun(now, &t)),
        (r::QTUN, r::qtun(now, &t)),
        (r::PIQR, r::pid(r::PIQR.id, now, &PidLog::default())),
    ];
    for (f, rec) in &cases {
        assert!(r::length_matches(f, rec), "{}", f.name);
    }
    // BARO.Alt: about 8.3 m per hPa near sea level.
    let Value::F(alt) = parse_one(&r::BARO, &r::baro(now, &baro, 101_325.0))[2] else { panic!() };
    assert!((alt - 27.1).abs() < 0.5, "{alt}");
}

fn parse_one(f: &Format, rec: &Record) -> std::vec::Vec<Value> {
    let mut buf = Buf::default();
    buf.write(format::fmt_record(f).bytes());
    buf.write(rec.bytes());
    parse(&buf.0).pop().unwrap().1
}

/// A RAM log store: one log at a time, for the logger and protocol tests.
#[derive(Default)]
pub struct RamLogs {
    pub logs: std::vec::Vec<std::vec::Vec<u8>>,
    pub open: bool,
}

impl LogStore for RamLogs {
    fn begin(&mut self) -> bool {
        self.logs.push(std::vec::Vec::new());
        self.open = true;
        true
    }
    fn append(&mut self, record: &[u8]) {
        if self.open {
            self.logs.last_mut().unwrap().extend_from_slice(record);
        }
    }
    fn end(&mut self) {
        self.open = false;
    }
    fn count(&mut self) -> u16 {
        self.logs.len() as u16
    }
    fn info(&mut self, id: u16) -> Option<LogInfo> {
        let l = self.logs.get((id as usize).checked_sub(1)?)?;
        Some(LogInfo { size: l.len() as u32, time_utc: 0 })
    }
    fn read(&mut self, id: u16, offset: u32, buf: &mut [u8]) -> usize {
        let Some(l) = (id as usize).checked_sub(1).and_then(|i| self.logs.get(i)) else {
            return 0;
        };
        let from = (offset as usize).min(l.len());
        let n = buf.len().min(l.len() - from);
        buf[..n].copy_from_slice(&l[from..from + n]);
        n
    }
    fn erase_all(&mut self) {
        self.logs.clear();
        self.open = false;
    }
}

#[test]
fn one_log_per_arming_with_events_modes_and_rates() {
    let params = Params::defaults();
    let texts = TextRing::new();
    let mut logs = RamLogs::default();
    let mut lg = Logger::new();
    let mut t = Telemetry::initial();
    let step_us = 2_500;
    let mut now = Micros(0);
    let run = |lg: &mut Logger, t: &Telemetry, logs: &mut RamLogs, secs: u64, now: &mut Micros| {
        for _ in 0..secs * 1_000_000 / step_us {
            *now = now.plus_us(step_us);
            if lg.due(*now, &params, t.armed, &texts) {
                lg.update(*now, &params, t, &[], &texts, logs);
            }
        }
    };
    run(&mut lg, &t, &mut logs, 1, &mut now);
    assert!(logs.logs.is_empty(), "no log while disarmed (LOG_DISARMED 0)");
    t.armed = true;
    t.gps.fix_type = 3;
    run(&mut lg, &t, &mut logs, 2, &mut now);
    t.mode = FlightMode::QLoiter;
    run(&mut lg, &t, &mut logs, 2, &mut now);
    t.armed = false;
    run(&mut lg, &t, &mut logs, 1, &mut now);
    assert_eq!(logs.logs.len(), 1);
    assert!(!logs.open);
    let recs = parse(&logs.logs[0]);
    let count = |name: &str| recs.iter().filter(|(n, _)| n == name).count();
    // 4 s armed: ATT at 25 Hz, GPS at 5 Hz, CTUN at 10 Hz (one more for the first step).
    assert!((100..=102).contains(&count("ATT")), "{}", count("ATT"));
    assert!((20..=21).contains(&count("GPS")), "{}", count("GPS"));
    assert!((40..=41).contains(&count("CTUN")), "{}", count("CTUN"));
    assert_eq!(count("MODE"), 2);
    assert_eq!(count("EV"), 2, "armed and disarmed");
    assert_eq!(count("IMU"), 0, "no IMU sample was given");
}

#[test]
fn log_disarmed_is_one_log_from_boot_and_bitmask_zero_stops_it() {
    let mut params = Params::defaults();
    params.set(crate::params::ParamId::LOG_DISARMED, 1.0).unwrap();
    let texts = TextRing::new();
    let mut logs = RamLogs::default();
    let mut lg = Logger::new();
    let mut t = Telemetry::initial();
    let mut now = Micros(0);
    for armed in [false, true, false, true, false] {
        t.armed = armed;
        for _ in 0..100 {
            now = now.plus_us(10_000);
            if lg.due(now, &params, t.armed, &texts) {
                lg.update(now, &params, &t, &[], &texts, &mut logs);
            }
        }
    }
    assert_eq!(logs.logs.len(), 1, "one log per boot");
    assert!(logs.open);
    let evs = parse(&logs.logs[0]).iter().filter(|(n, _)| n == "EV").count();
    assert_eq!(evs, 4, "two armings, two disarms");
    params.set(crate::params::ParamId::LOG_BITMASK, 0.0).unwrap();
    now = now.plus_us(10_000);
    assert!(lg.due(now, &params, t.armed, &texts));
    lg.update(now, &params, &t, &[], &texts, &mut logs);
    assert!(!logs.open && !lg.active());
    now = now.plus_us(10_000);
    assert!(!lg.due(now, &params, t.armed, &texts));
}

proptest! {
    #[test]
    fn gps_fields_round_trip(lat in -900_000_000i32..=900_000_000, lon in i32::MIN..=i32::MAX,
                             alt_mm in -1_000_000i32..10_000_000, sats in 0u8..=255,
                             spd in 0.0f32..100.0, now in 0u64..u64::MAX / 2) {
        let mut t = Telemetry::initial();
        t.gps.lat_e7 = lat;
        t.gps.lon_e7 = lon;
        t.gps.alt_msl_mm = alt_mm;
        t.gps.satellites = sats;
        t.gps.ground_speed_m_s = spd;
        t.gps.fix_type = 3;
        let f = parse_one(&r::GPS, &r::gps(Micros(now), &t));
        prop_assert_eq!(&f[0], &Value::U(now));
        prop_assert_eq!(&f[2], &Value::U(3));
        prop_assert_eq!(&f[5], &Value::U(sats as u64));
        prop_assert_eq!(&f[7], &Value::I(lat as i64));
        prop_assert_eq!(&f[8], &Value::I(lon as i64));
        let Value::F(alt) = f[9] else { panic!() };
        prop_assert!((alt - alt_mm as f64 / 1000.0).abs() < 1e-2);
        prop_assert_eq!(&f[10], &Value::F(spd as f64));
    }

    #[test]
    fn a_text_is_cut_and_padded(text in "[ -~]{0,80}") {
        let f = parse_one(&r::MSG, &r::msg(Micros(0), text.as_bytes()));
        let want: std::string::String = text.chars().take(64).collect();
        prop_assert_eq!(&f[1], &Value::S(want));
    }
}
