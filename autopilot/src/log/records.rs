//! The record types this build logs: their formats (names and columns after ArduPlane's) and
//! one builder per type. Angles are degrees, as in ArduPlane's logs.

use super::format::{fmt_record, Format, Record, Sink, FMT, MULTS, UNITS};
use super::PidLog;
use crate::battery::BatteryReport;
use crate::gcs::Telemetry;
use crate::params::Params;
use crate::types::modes::FlightMode;
use crate::types::sensors::{AirspeedSample, BaroSample, ImuSample, MagSample};
use crate::types::time::Micros;

macro_rules! formats {
    ($( $konst:ident = $id:literal, $name:literal, $fmt:literal, $labels:literal, $units:literal, $mults:literal; )*) => {
        $( pub const $konst: Format = Format {
            id: $id, name: $name, fmt: $fmt, labels: $labels, units: $units, mults: $mults,
        }; )*
        /// Every record type, in the order the log's header describes them.
        pub const ALL: &[Format] = &[FMT, $($konst),*];
    };
}

formats! {
    UNIT = 177, "UNIT", "QbZ", "TimeUS,Id,Label", "s--", "F--";
    FMTU = 178, "FMTU", "QBNN", "TimeUS,FmtType,UnitIds,MultIds", "s---", "F---";
    MULT = 179, "MULT", "Qbd", "TimeUS,Id,Mult", "s--", "F--";
    PARM = 64, "PARM", "QNff", "TimeUS,Name,Value,Default", "s---", "F---";
    MSG = 65, "MSG", "QZ", "TimeUS,Message", "s-", "F-";
    MODE = 66, "MODE", "QMBB", "TimeUS,Mode,ModeNum,Rsn", "s---", "F---";
    EV = 67, "EV", "QB", "TimeUS,Id", "s-", "F-";
    TRN = 68, "TRN", "QBB", "TimeUS,State,Prev", "s--", "F--";
    ATT = 1, "ATT", "Qffffff", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw", "sdddddd", "F------";
    IMU = 2, "IMU", "QBffffff", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ", "s#EEEooo", "F-------";
    BARO = 3, "BARO", "QBfff", "TimeUS,I,Alt,Press,Temp", "s#mPO", "F----";
    MAG = 4, "MAG", "QBfff", "TimeUS,I,MagX,MagY,MagZ", "s#GGG", "F-CCC";
    GPS = 5, "GPS", "QBBIHBfLLffff", "TimeUS,I,Status,GMS,GWk,NSats,HAcc,Lat,Lng,Alt,Spd,GCrs,VZ", "s#-s--mDUmnhn", "F--C---GG----";
    ARSP = 6, "ARSP", "QBfff", "TimeUS,I,Airspeed,DiffPress,Temp", "s#nPO", "F----";
    RCIN = 7, "RCIN", "QHHHHHHHH", "TimeUS,C1,C2,C3,C4,C5,C6,C7,C8", "sYYYYYYYY", "F--------";
    RCOU = 8, "RCOU", "QHHHHHHHH", "TimeUS,C1,C2,C3,C4,C5,C6,C7,C8", "sYYYYYYYY", "F--------";
    BAT = 9, "BAT", "QBfffB", "TimeUS,I,Volt,Curr,CurrTot,RemPct", "s#vAa%", "F---C-";
    CTUN = 10, "CTUN", "Qffffff", "TimeUS,NavRoll,Roll,NavPitch,Pitch,ThO,As", "sdddd%n", "F------";
    NTUN = 11, "NTUN", "Qfffff", "TimeUS,Dist,TBrg,NavBrg,AltE,XT", "smddmm", "F-----";
    QTUN = 12, "QTUN", "QffffB", "TimeUS,ThO,DAlt,Alt,CRt,Trn", "s%mmn-", "F-----";
    PIDR = 20, "PIDR", "Qffffff", "TimeUS,Tar,Act,P,I,D,FF", "sdd----", "F------";
    PIDP = 21, "PIDP", "Qffffff", "TimeUS,Tar,Act,P,I,D,FF", "sdd----", "F------";
    PIDY = 22, "PIDY", "Qffffff", "TimeUS,Tar,Act,P,I,D,FF", "skk----", "F------";
    PIQR = 23, "PIQR", "Qffffff", "TimeUS,Tar,Act,P,I,D,FF", "skk----", "F------";
    PIQP = 24, "PIQP", "Qffffff", "TimeUS,Tar,Act,P,I,D,FF", "skk----", "F------";
    PIQY = 25, "PIQY", "Qffffff", "TimeUS,Tar,Act,P,I,D,FF", "skk----", "F------";
}

/// The first text of every log: ground tools read the vehicle type from it (pymavlink's
/// DFReader takes "Plane" for ArduPlane's mode numbers, which this build uses).
pub const VERSION_TEXT: &str = "PacFlyer QuadPlane (ArduPlane modes)";

fn deg(rad: f32) -> f32 {
    rad.to_degrees()
}

/// Heading in 0..360 degrees.
fn heading_deg(rad: f32) -> f32 {
    let d = deg(rad) % 360.0;
    if d < 0.0 {
        d + 360.0
    } else {
        d
    }
}

/// The records a log starts with: the formats, units and multipliers, the version text and
/// every parameter.
pub fn write_header(sink: &mut dyn Sink, now: Micros, params: &Params) {
    for f in ALL {
        sink.write(fmt_record(f).bytes());
    }
    for (id, label) in UNITS {
        let mut r = Record::new(UNIT.id);
        r.u64(now.0).u8(*id).chars::<64>(label.as_bytes());
        sink.write(r.bytes());
    }
    for (id, mult) in MULTS {
        let mut r = Record::new(MULT.id);
        r.u64(now.0).u8(*id).f64(*mult);
        sink.write(r.bytes());
    }
    for f in ALL {
        let mut r = Record::new(FMTU.id);
        r.u64(now.0).u8(f.id).chars::<16>(f.units.as_bytes()).chars::<16>(f.mults.as_bytes());
        sink.write(r.bytes());
    }
    sink.write(msg(now, VERSION_TEXT.as_bytes()).bytes());
    for (i, def) in crate::params::defs().enumerate() {
        let value = params.get_index(i).unwrap_or(def.default);
        let mut r = Record::new(PARM.id);
        r.u64(now.0).chars::<16>(def.name.as_bytes()).f32(value).f32(def.default);
        sink.write(r.bytes());
    }
}

pub fn msg(now: Micros, text: &[u8]) -> Record {
    let mut r = Record::new(MSG.id);
    r.u64(now.0).chars::<64>(text);
    r
}

pub fn mode(now: Micros, m: FlightMode) -> Record {
    let mut r = Record::new(MODE.id);
    // Rsn 0: ArduPilot's "unknown" reason (the core does not keep why a mode changed).
    r.u64(now.0).u8(m.number() as u8).u8(m.number() as u8).u8(0);
    r
}

pub fn ev(now: Micros, id: u8) -> Record {
    let mut r = Record::new(EV.id);
    r.u64(now.0).u8(id);
    r
}

/// The VTOL state (MAV_VTOL_STATE numbers: 1 to FW, 2 to MC, 3 MC, 4 FW) and the one before.
pub fn trn(now: Micros, state: u8, prev: u8) -> Record {
    let mut r = Record::new(TRN.id);
    r.u64(now.0).u8(state).u8(prev);
    r
}

pub fn att(now: Micros, t: &Telemetry) -> Record {
    let [roll, pitch, yaw] = t.euler_rad;
    let mut r = Record::new(ATT.id);
    r.u64(now.0).f32(deg(t.nav.nav_roll_rad)).f32(deg(roll));
    r.f32(deg(t.nav.nav_pitch_rad)).f32(deg(pitch));
    r.f32(heading_deg(t.nav.nav_bearing_rad)).f32(heading_deg(yaw));
    r
}

pub fn imu(now: Micros, s: &ImuSample) -> Record {
    let mut r = Record::new(IMU.id);
    r.u64(now.0).u8(0);
    for g in s.gyro_rad_s {
        r.f32(g);
    }
    for a in s.accel_m_s2 {
        r.f32(a);
    }
    r
}

/// BARO.Alt from the pressure with the standard atmosphere's height formula, relative to
/// `ground_pa` (the first sample since boot).
pub fn baro(now: Micros, s: &BaroSample, ground_pa: f32) -> Record {
    let ratio = if ground_pa > 0.0 { s.pressure_pa / ground_pa } else { 1.0 };
    let alt_m = 44_330.0 * (1.0 - libm::powf(ratio, 0.190_3));
    let mut r = Record::new(BARO.id);
    r.u64(now.0).u8(0).f32(alt_m).f32(s.pressure_pa).f32(s.temperature_c);
    r
}

/// MAG in milligauss (ArduPilot's unit).
pub fn mag(now: Micros, s: &MagSample) -> Record {
    let mut r = Record::new(MAG.id);
    r.u64(now.0).u8(0);
    for f in s.field_gauss {
        r.f32(f * 1000.0);
    }
    r
}

/// GPS week and milliseconds of the week at Unix time `unix_us` (0, 0 when unknown): the
/// GPS epoch is 1980-01-06, 315 964 800 s after Unix's, and GPS time runs 18 leap seconds
/// ahead of UTC (since 2017).
pub fn gps_week_ms(unix_us: u64) -> (u16, u32) {
    const GPS_EPOCH_UNIX_S: u64 = 315_964_800;
    const LEAP_S: u64 = 18;
    const WEEK_MS: u64 = 604_800_000;
    let Some(gps_ms) = (unix_us / 1000).checked_sub(GPS_EPOCH_UNIX_S * 1000) else {
        return (0, 0);
    };
    let gps_ms = gps_ms + LEAP_S * 1000;
    ((gps_ms / WEEK_MS) as u16, (gps_ms % WEEK_MS) as u32)
}

/// GPS; GMS and GWk (GPS time, from the shell's clock at boot) let a reader put the log on
/// the wall clock.
pub fn gps(now: Micros, t: &Telemetry) -> Record {
    let g = &t.gps;
    let unix_us = if t.unix_boot_us == 0 { 0 } else { t.unix_boot_us + now.0 };
    let (week, ms) = gps_week_ms(unix_us);
    let mut r = Record::new(GPS.id);
    // Status: the MAVLink fix type, as ArduPilot's GPS.Status (3 = 3D fix).
    r.u64(now.0).u8(0).u8(g.fix_type).u32(ms).u16(week).u8(g.satellites).f32(g.h_acc_m);
    r.i32(g.lat_e7).i32(g.lon_e7).f32(g.alt_msl_mm as f32 / 1000.0);
    r.f32(g.ground_speed_m_s).f32(heading_deg(g.course_rad)).f32(t.vel_ned_m_s[2]);
    r
}

pub fn arsp(now: Micros, airspeed_m_s: f32, s: &AirspeedSample) -> Record {
    let mut r = Record::new(ARSP.id);
    r.u64(now.0).u8(0).f32(airspeed_m_s).f32(s.diff_pressure_pa).f32(s.temperature_c);
    r
}

fn channels(id: u8, now: Micros, us: &[u16]) -> Record {
    let mut r = Record::new(id);
    r.u64(now.0);
    for i in 0..8 {
        r.u16(us.get(i).copied().unwrap_or(0));
    }
    r
}

pub fn rcin(now: Micros, us: &[u16]) -> Record {
    channels(RCIN.id, now, us)
}

pub fn rcou(now: Micros, us: &[u16]) -> Record {
    channels(RCOU.id, now, us)
}

pub fn bat(now: Micros, b: &BatteryReport) -> Record {
    let mut r = Record::new(BAT.id);
    r.u64(now.0).u8(0).f32(b.voltage_v).f32(b.current_a.unwrap_or(0.0)).f32(b.consumed_mah);
    r.u8(b.remaining_pct.unwrap_or(0));
    r
}

pub fn ctun(now: Micros, t: &Telemetry) -> Record {
    let mut r = Record::new(CTUN.id);
    r.u64(now.0).f32(deg(t.nav.nav_roll_rad)).f32(deg(t.euler_rad[0]));
    r.f32(deg(t.nav.nav_pitch_rad)).f32(deg(t.euler_rad[1]));
    r.f32(t.throttle * 100.0).f32(t.airspeed_m_s);
    r
}

pub fn ntun(now: Micros, t: &Telemetry) -> Record {
    let n = &t.nav;
    let mut r = Record::new(NTUN.id);
    r.u64(now.0).f32(n.wp_dist_m).f32(heading_deg(n.target_bearing_rad));
    r.f32(heading_deg(n.nav_bearing_rad)).f32(n.alt_error_m).f32(n.xtrack_error_m);
    r
}

/// QTUN: DAlt is the altitude the controllers aim for (the altitude plus its error).
pub fn qtun(now: Micros, t: &Telemetry) -> Record {
    let mut r = Record::new(QTUN.id);
    r.u64(now.0).f32(t.throttle * 100.0).f32(t.alt_rel_m + t.nav.alt_error_m);
    r.f32(t.alt_rel_m).f32(-t.vel_ned_m_s[2]).u8(t.vtol_state);
    r
}

/// One of PIDR..PIQY (`id`); target and actual written in deg (PIDR, PIDP: angles) or
/// deg/s (the rates).
pub fn pid(id: u8, now: Micros, p: &PidLog) -> Record {
    let mut r = Record::new(id);
    r.u64(now.0).f32(deg(p.target)).f32(deg(p.actual)).f32(p.p).f32(p.i).f32(p.d).f32(p.ff);
    r
}

/// Length check for the tests: the bytes a builder wrote for `f` match its format.
pub fn length_matches(f: &Format, rec: &Record) -> bool {
    f.record_len() == Some(rec.bytes().len()) && rec.bytes()[2] == f.id
}
