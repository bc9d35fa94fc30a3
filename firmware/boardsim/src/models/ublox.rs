//! A u-blox 6 / M8 GPS receiver on a UART, speaking UBX (u-blox 6 receiver description
//! GPS.G6-SW-10018, u-blox M8 protocol UBX-13003221).
//!
//! Out: for every navigation solution, the NAV messages whose rate is set (default, as the
//! 3DR modules for the APM 2.5 came configured: NAV-POSLLH, NAV-STATUS, NAV-SOL, NAV-VELNED
//! every solution; NAV-PVT and NAV-TIMEUTC off until a CFG-MSG turns them on). In: UBX frames
//! with their Fletcher checksum; CFG-MSG (set a message's rate), CFG-PRT (port baud), CFG-RATE
//! and CFG-NAV5 are applied and acknowledged (ACK-ACK); other CFG frames are acknowledged
//! unchanged; a poll (empty CFG-NAV5/CFG-RATE/CFG-PRT) is answered with the current setting.
//! Bytes that are not a valid UBX frame (NMEA sentences, noise) are counted and dropped.

use pacflyer_autopilot::sensors::{GpsFix, GpsFixType};

const SYNC: [u8; 2] = [0xB5, 0x62];
pub const CLASS_NAV: u8 = 0x01;
pub const CLASS_ACK: u8 = 0x05;
pub const CLASS_CFG: u8 = 0x06;
pub const NAV_POSLLH: u8 = 0x02;
pub const NAV_STATUS: u8 = 0x03;
pub const NAV_SOL: u8 = 0x06;
pub const NAV_PVT: u8 = 0x07;
pub const NAV_VELNED: u8 = 0x12;
pub const NAV_TIMEUTC: u8 = 0x21;
pub const CFG_PRT: u8 = 0x00;
pub const CFG_MSG: u8 = 0x01;
pub const CFG_RATE: u8 = 0x08;
pub const CFG_NAV5: u8 = 0x24;
/// The baud the receivers for the APM 2.5 were set to before shipping (ArduPilot's choice).
pub const DEFAULT_BAUD: u32 = 38_400;
/// Speed accuracy reported with every solution (the plant's GPS has no such figure), m/s.
const SPEED_ACC_M_S: f64 = 0.3;
/// GPS week of the simulated flights (any fixed week: the flights must be repeatable).
const GPS_WEEK: u16 = 2_400;
/// Time of week at simulation time 0, ms (a Tuesday noon).
const TOW0_MS: u32 = 2 * 86_400_000 + 43_200_000;

/// Fletcher-8 over class, id, length and payload.
pub fn checksum(body: &[u8]) -> [u8; 2] {
    let (mut a, mut b) = (0u8, 0u8);
    for &x in body {
        a = a.wrapping_add(x);
        b = b.wrapping_add(a);
    }
    [a, b]
}

/// A whole UBX frame.
pub fn frame(class: u8, id: u8, payload: &[u8]) -> Vec<u8> {
    let mut f = Vec::with_capacity(payload.len() + 8);
    f.extend_from_slice(&SYNC);
    f.extend_from_slice(&[class, id]);
    f.extend_from_slice(&(payload.len() as u16).to_le_bytes());
    f.extend_from_slice(payload);
    let ck = checksum(&f[2..]);
    f.extend_from_slice(&ck);
    f
}

/// WGS-84 geodetic to ECEF, metres.
pub fn ecef(lat_deg: f64, lon_deg: f64, h_m: f64) -> [f64; 3] {
    const A: f64 = 6_378_137.0;
    const E2: f64 = 6.694_379_990_14e-3;
    let (la, lo) = (lat_deg.to_radians(), lon_deg.to_radians());
    let n = A / (1.0 - E2 * la.sin().powi(2)).sqrt();
    [
        (n + h_m) * la.cos() * lo.cos(),
        (n + h_m) * la.cos() * lo.sin(),
        (n * (1.0 - E2) + h_m) * la.sin(),
    ]
}

/// NED velocity to ECEF at `lat`/`lon`.
fn ned_to_ecef(lat_deg: f64, lon_deg: f64, v: [f64; 3]) -> [f64; 3] {
    let (sl, cl) = lat_deg.to_radians().sin_cos();
    let (so, co) = lon_deg.to_radians().sin_cos();
    let [n, e, d] = v;
    [-sl * co * n - so * e - cl * co * d, -sl * so * n + co * e - cl * so * d, cl * n - sl * d]
}

struct Parser {
    buf: Vec<u8>,
}

pub struct Receiver {
    /// Rate (per solution) of each NAV message id.
    rates: [(u8, u8); 6],
    pub baud: u32,
    nav5: [u8; 36],
    meas_rate_ms: u16,
    parser: Parser,
    /// UBX frames applied / acknowledged.
    pub frames_in: u64,
    /// Bytes dropped (not part of a valid frame).
    pub junk_in: u64,
    solutions: u32,
    out: Vec<u8>,
}

impl Default for Receiver {
    fn default() -> Self {
        Self::new()
    }
}

impl Receiver {
    pub fn new() -> Self {
        let mut nav5 = [0u8; 36];
        nav5[0..2].copy_from_slice(&0xFFFFu16.to_le_bytes());
        nav5[2] = 0; // portable
        nav5[3] = 3; // auto 2D/3D
        Self {
            rates: [
                (NAV_POSLLH, 1),
                (NAV_STATUS, 1),
                (NAV_SOL, 1),
                (NAV_VELNED, 1),
                (NAV_PVT, 0),
                (NAV_TIMEUTC, 0),
            ],
            baud: DEFAULT_BAUD,
            nav5,
            meas_rate_ms: 200,
            parser: Parser { buf: Vec::new() },
            frames_in: 0,
            junk_in: 0,
            solutions: 0,
            out: Vec::new(),
        }
    }

    /// Bytes the receiver has queued for its TX line since the last call.
    pub fn take_output(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.out)
    }

    pub fn rate(&self, id: u8) -> u8 {
        self.rates.iter().find(|r| r.0 == id).map_or(0, |r| r.1)
    }

    /// A navigation solution at simulation time `t_us`: queue the enabled NAV messages.
    pub fn solution(&mut self, t_us: u64, fix: &GpsFix) {
        self.solutions += 1;
        let n = self.solutions;
        let itow = TOW0_MS.wrapping_add((t_us / 1000) as u32);
        let due = |rate: u8| rate != 0 && n % rate as u32 == 0;
        for (id, rate) in self.rates {
            if !due(rate) {
                continue;
            }
            let p = match id {
                NAV_POSLLH => posllh(itow, fix),
                NAV_STATUS => status(itow, t_us, fix),
                NAV_SOL => sol(itow, fix),
                NAV_VELNED => velned(itow, fix),
                NAV_PVT => pvt(itow, fix),
                _ => timeutc(itow),
            };
            self.out.extend(frame(CLASS_NAV, id, &p));
        }
    }

    /// A byte from the autopilot.
    pub fn receive(&mut self, byte: u8) {
        let buf = &mut self.parser.buf;
        buf.push(byte);
        loop {
            let buf = &mut self.parser.buf;
            // Resynchronise on the two sync bytes.
            let start = buf.windows(2).position(|w| w == SYNC);
            let keep = match start {
                Some(s) => s,
                None => buf.len().saturating_sub(usize::from(buf.last() == Some(&SYNC[0]))),
            };
            if keep > 0 {
                self.junk_in += keep as u64;
                buf.drain(..keep);
            }
            if buf.len() < 6 {
                return;
            }
            let len = u16::from_le_bytes([buf[4], buf[5]]) as usize;
            if len > 512 {
                self.junk_in += 2;
                buf.drain(..2);
                continue;
            }
            if buf.len() < 8 + len {
                return;
            }
            let f: Vec<u8> = buf.drain(..8 + len).collect();
            if checksum(&f[2..6 + len]) != [f[6 + len], f[7 + len]] {
                self.junk_in += f.len() as u64;
                continue;
            }
            self.frames_in += 1;
            self.apply(f[2], f[3], &f[6..6 + len]);
        }
    }

    fn ack(&mut self, class: u8, id: u8, ok: bool) {
        self.out.extend(frame(CLASS_ACK, u8::from(ok), &[class, id]));
    }

    fn apply(&mut self, class: u8, id: u8, p: &[u8]) {
        if class != CLASS_CFG {
            return; // polls of NAV/MON messages are not answered by this model
        }
        match (id, p.len()) {
            (CFG_MSG, 3 | 8) => {
                let (mc, mi) = (p[0], p[1]);
                // 8 bytes: rates per port, UART1 is port 1; 3 bytes: the current port.
                let rate = if p.len() == 8 { p[3] } else { p[2] };
                if mc == CLASS_NAV {
                    if let Some(r) = self.rates.iter_mut().find(|r| r.0 == mi) {
                        r.1 = rate;
                    }
                }
                self.ack(class, id, true);
            }
            (CFG_MSG, 2) => {
                let rate = self.rate(p[1]);
                self.out.extend(frame(CLASS_CFG, CFG_MSG, &[p[0], p[1], rate]));
            }
            (CFG_PRT, 20) => {
                self.ack(class, id, true);
                if p[0] == 1 {
                    // The ACK still leaves at the old baud; the port changes after it.
                    self.baud = u32::from_le_bytes([p[8], p[9], p[10], p[11]]);
                }
            }
            (CFG_PRT, 0 | 1) => {
                let mut r = [0u8; 20];
                r[0] = 1;
                r[4..8].copy_from_slice(&0x08D0u32.to_le_bytes()); // 8N1
                r[8..12].copy_from_slice(&self.baud.to_le_bytes());
                r[12] = 0x07; // in: UBX, NMEA, RTCM
                r[14] = 0x01; // out: UBX
                self.out.extend(frame(CLASS_CFG, CFG_PRT, &r));
            }
            (CFG_RATE, 6) => {
                self.meas_rate_ms = u16::from_le_bytes([p[0], p[1]]);
                self.ack(class, id, true);
            }
            (CFG_RATE, 0) => {
                let mut r = [0u8; 6];
                r[0..2].copy_from_slice(&self.meas_rate_ms.to_le_bytes());
                r[2] = 1;
                r[4] = 1;
                self.out.extend(frame(CLASS_CFG, CFG_RATE, &r));
            }
            (CFG_NAV5, 36) => {
                let mask = u16::from_le_bytes([p[0], p[1]]);
                if mask & 1 != 0 {
                    self.nav5[2] = p[2];
                }
                if mask & 4 != 0 {
                    self.nav5[3] = p[3];
                }
                self.ack(class, id, true);
            }
            (CFG_NAV5, 0) => {
                let n = self.nav5;
                self.out.extend(frame(CLASS_CFG, CFG_NAV5, &n));
            }
            _ => self.ack(class, id, true),
        }
    }

    /// Dynamic platform model set by CFG-NAV5 (0 portable, 6..8 airborne).
    pub fn dyn_model(&self) -> u8 {
        self.nav5[2]
    }
}

fn fix_code(f: &GpsFix) -> u8 {
    match f.fix {
        GpsFixType::NoFix => 0,
        GpsFixType::Fix2d => 2,
        GpsFixType::Fix3d => 3,
    }
}

fn mm(m: f32) -> u32 {
    if m.is_finite() {
        (m as f64 * 1000.0).round().clamp(0.0, u32::MAX as f64) as u32
    } else {
        u32::MAX
    }
}

fn put(p: &mut Vec<u8>, bytes: &[u8]) {
    p.extend_from_slice(bytes);
}

fn posllh(itow: u32, f: &GpsFix) -> Vec<u8> {
    let mut p = Vec::with_capacity(28);
    put(&mut p, &itow.to_le_bytes());
    put(&mut p, &f.lon_e7.to_le_bytes());
    put(&mut p, &f.lat_e7.to_le_bytes());
    put(&mut p, &f.alt_msl_mm.to_le_bytes()); // height above ellipsoid: no geoid model
    put(&mut p, &f.alt_msl_mm.to_le_bytes());
    put(&mut p, &mm(f.h_acc_m).to_le_bytes());
    put(&mut p, &mm(f.v_acc_m).to_le_bytes());
    p
}

fn status(itow: u32, t_us: u64, f: &GpsFix) -> Vec<u8> {
    let fix = fix_code(f);
    let mut p = Vec::with_capacity(16);
    put(&mut p, &itow.to_le_bytes());
    p.push(fix);
    p.push(if fix >= 2 { 0x0D } else { 0x0C }); // gpsFixOk, week and TOW set
    p.push(0);
    p.push(0);
    put(&mut p, &(if fix >= 2 { 30_000u32 } else { 0 }).to_le_bytes()); // ttff
    put(&mut p, &((t_us / 1000) as u32).to_le_bytes()); // ms since startup
    p
}

fn cm(v: f64) -> i32 {
    (v * 100.0).round() as i32
}

fn sol(itow: u32, f: &GpsFix) -> Vec<u8> {
    let (lat, lon) = (f.lat_e7 as f64 * 1e-7, f.lon_e7 as f64 * 1e-7);
    let pos = ecef(lat, lon, f.alt_msl_mm as f64 * 1e-3);
    let v = f.vel_ned_m_s.map(|x| x as f64);
    let vel = ned_to_ecef(lat, lon, v);
    let fix = fix_code(f);
    let mut p = Vec::with_capacity(52);
    put(&mut p, &itow.to_le_bytes());
    put(&mut p, &0i32.to_le_bytes());
    put(&mut p, &GPS_WEEK.to_le_bytes());
    p.push(fix);
    p.push(if fix >= 2 { 0x0D } else { 0x0C });
    for c in pos {
        put(&mut p, &cm(c).to_le_bytes());
    }
    let p_acc = (f.h_acc_m.hypot(f.v_acc_m) as f64 * 100.0).min(u32::MAX as f64) as u32;
    put(&mut p, &p_acc.to_le_bytes());
    for c in vel {
        put(&mut p, &cm(c).to_le_bytes());
    }
    put(&mut p, &((SPEED_ACC_M_S * 100.0) as u32).to_le_bytes());
    put(&mut p, &((f.h_acc_m as f64 / 2.0 * 100.0).clamp(0.0, 9999.0) as u16).to_le_bytes()); // pDOP
    p.push(0);
    p.push(f.satellites);
    put(&mut p, &0u32.to_le_bytes());
    p
}

fn heading_e5(v: [f32; 3]) -> i32 {
    let h = (v[1] as f64).atan2(v[0] as f64).to_degrees();
    (h.rem_euclid(360.0) * 1e5).round() as i32
}

fn velned(itow: u32, f: &GpsFix) -> Vec<u8> {
    let v = f.vel_ned_m_s;
    let g = (v[0] as f64).hypot(v[1] as f64);
    let s = g.hypot(v[2] as f64);
    let mut p = Vec::with_capacity(36);
    put(&mut p, &itow.to_le_bytes());
    for c in v {
        put(&mut p, &cm(c as f64).to_le_bytes());
    }
    put(&mut p, &(cm(s) as u32).to_le_bytes());
    put(&mut p, &(cm(g) as u32).to_le_bytes());
    put(&mut p, &heading_e5(v).to_le_bytes());
    put(&mut p, &((SPEED_ACC_M_S * 100.0) as u32).to_le_bytes());
    put(&mut p, &(if g > 0.5 { 5_000_000u32 } else { 18_000_000 }).to_le_bytes()); // cAcc
    p
}

fn pvt(itow: u32, f: &GpsFix) -> Vec<u8> {
    let v = f.vel_ned_m_s;
    let g = (v[0] as f64).hypot(v[1] as f64);
    let fix = fix_code(f);
    let mut p = Vec::with_capacity(92);
    put(&mut p, &itow.to_le_bytes());
    let (y, mo, d, h, mi, s) = utc_of(itow);
    put(&mut p, &y.to_le_bytes());
    p.extend_from_slice(&[mo, d, h, mi, s, 0x07]); // date, time, fully resolved
    put(&mut p, &50u32.to_le_bytes()); // tAcc ns
    put(&mut p, &0i32.to_le_bytes()); // nano
    p.push(fix);
    p.push(if fix >= 2 { 0x01 } else { 0 });
    p.push(0);
    p.push(f.satellites);
    put(&mut p, &f.lon_e7.to_le_bytes());
    put(&mut p, &f.lat_e7.to_le_bytes());
    put(&mut p, &f.alt_msl_mm.to_le_bytes());
    put(&mut p, &f.alt_msl_mm.to_le_bytes());
    put(&mut p, &mm(f.h_acc_m).to_le_bytes());
    put(&mut p, &mm(f.v_acc_m).to_le_bytes());
    for c in v {
        put(&mut p, &((c as f64 * 1000.0).round() as i32).to_le_bytes());
    }
    put(&mut p, &((g * 1000.0).round() as i32).to_le_bytes());
    put(&mut p, &heading_e5(v).to_le_bytes());
    put(&mut p, &((SPEED_ACC_M_S * 1000.0) as u32).to_le_bytes());
    put(&mut p, &(if g > 0.5 { 5_000_000u32 } else { 18_000_000 }).to_le_bytes());
    put(&mut p, &((f.h_acc_m as f64 / 2.0 * 100.0).clamp(0.0, 9999.0) as u16).to_le_bytes());
    p.extend_from_slice(&[0; 6]);
    put(&mut p, &0i32.to_le_bytes()); // headVeh
    put(&mut p, &0i16.to_le_bytes()); // magDec
    put(&mut p, &0u16.to_le_bytes()); // magAcc
    p
}

/// UTC of a time of week in [`GPS_WEEK`] (leap seconds ignored: 18 s in that era).
fn utc_of(itow_ms: u32) -> (u16, u8, u8, u8, u8, u8) {
    // GPS epoch 1980-01-06.
    let secs = GPS_WEEK as i64 * 604_800 + (itow_ms / 1000) as i64 - 18;
    let days = secs.div_euclid(86_400) + 3_657; // 1970-01-01 to 1980-01-06
    let rem = secs.rem_euclid(86_400);
    let (y, m, d) = pacflyer_sitl::cli::civil_from_days(days);
    (y as u16, m as u8, d as u8, (rem / 3600) as u8, (rem % 3600 / 60) as u8, (rem % 60) as u8)
}

fn timeutc(itow: u32) -> Vec<u8> {
    let (y, mo, d, h, mi, s) = utc_of(itow);
    let mut p = Vec::with_capacity(20);
    put(&mut p, &itow.to_le_bytes());
    put(&mut p, &50u32.to_le_bytes());
    put(&mut p, &0i32.to_le_bytes());
    put(&mut p, &y.to_le_bytes());
    p.extend_from_slice(&[mo, d, h, mi, s, 0x07]);
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fix() -> GpsFix {
        GpsFix {
            fix: GpsFixType::Fix3d,
            lat_e7: 473_977_419,
            lon_e7: 85_455_939,
            alt_msl_mm: 488_000,
            vel_ned_m_s: [3.0, 4.0, -0.5],
            h_acc_m: 1.5,
            v_acc_m: 2.5,
            satellites: 10,
        }
    }

    /// Split a byte stream into (class, id, payload), checking each checksum.
    fn frames(mut b: &[u8]) -> Vec<(u8, u8, Vec<u8>)> {
        let mut v = Vec::new();
        while !b.is_empty() {
            assert_eq!(&b[..2], &SYNC);
            let len = u16::from_le_bytes([b[4], b[5]]) as usize;
            assert_eq!(checksum(&b[2..6 + len]), [b[6 + len], b[7 + len]]);
            v.push((b[2], b[3], b[6..6 + len].to_vec()));
            b = &b[8 + len..];
        }
        v
    }

    fn i32_at(p: &[u8], o: usize) -> i32 {
        i32::from_le_bytes(p[o..o + 4].try_into().unwrap())
    }

    #[test]
    fn default_solution_messages_and_fields() {
        let mut r = Receiver::new();
        r.solution(1_000_000, &fix());
        let f = frames(&r.take_output());
        let ids: Vec<u8> = f.iter().map(|x| x.1).collect();
        assert_eq!(ids, vec![NAV_POSLLH, NAV_STATUS, NAV_SOL, NAV_VELNED]);
        let pos = &f[0].2;
        assert_eq!(pos.len(), 28);
        assert_eq!(
            (i32_at(pos, 4), i32_at(pos, 8), i32_at(pos, 16)),
            (85_455_939, 473_977_419, 488_000)
        );
        assert_eq!(i32_at(pos, 20), 1500, "hAcc mm");
        assert_eq!(f[1].2[4], 3, "3D fix");
        assert_eq!(f[2].2.len(), 52);
        assert_eq!(f[2].2[47], 10, "numSV");
        let vel = &f[3].2;
        assert_eq!(vel.len(), 36);
        assert_eq!((i32_at(vel, 4), i32_at(vel, 8), i32_at(vel, 12)), (300, 400, -50));
        assert_eq!(i32_at(vel, 20), 500, "ground speed cm/s");
        assert_eq!(i32_at(vel, 24), 5_313_010, "heading 53.13 deg");
        // ECEF of NAV-SOL agrees with the position (Zurich: about 4.27e6, 0.64e6, 4.68e6 m).
        let x = i32_at(&f[2].2, 12) as f64 / 100.0;
        assert!((x - 4_275_000.0).abs() < 10_000.0, "{x}");
    }

    #[test]
    fn cfg_msg_turns_pvt_on_and_posllh_off_with_acks() {
        let mut r = Receiver::new();
        let mut cfg = frame(CLASS_CFG, CFG_MSG, &[CLASS_NAV, NAV_PVT, 1]);
        cfg.extend(frame(CLASS_CFG, CFG_MSG, &[CLASS_NAV, NAV_POSLLH, 0, 0, 0, 0, 0, 0]));
        cfg.extend(b"$PUBX,41,1,0007,0003,38400,0*20\r\n"); // NMEA: ignored
        for b in cfg {
            r.receive(b);
        }
        let acks = frames(&r.take_output());
        assert_eq!(acks, vec![(CLASS_ACK, 1, vec![CLASS_CFG, CFG_MSG]); 2]);
        assert_eq!(r.frames_in, 2);
        assert!(r.junk_in >= 30);
        r.solution(0, &fix());
        let ids: Vec<u8> = frames(&r.take_output()).iter().map(|x| x.1).collect();
        assert_eq!(ids, vec![NAV_STATUS, NAV_SOL, NAV_VELNED, NAV_PVT]);
    }

    #[test]
    fn bad_checksum_is_dropped_and_prt_changes_the_baud() {
        let mut r = Receiver::new();
        let mut bad = frame(CLASS_CFG, CFG_RATE, &[100, 0, 1, 0, 1, 0]);
        let n = bad.len();
        bad[n - 1] ^= 0xFF;
        for b in bad {
            r.receive(b);
        }
        assert!(r.take_output().is_empty());
        assert_eq!(r.frames_in, 0);
        let mut prt = [0u8; 20];
        prt[0] = 1;
        prt[8..12].copy_from_slice(&115_200u32.to_le_bytes());
        for b in frame(CLASS_CFG, CFG_PRT, &prt) {
            r.receive(b);
        }
        assert_eq!(r.baud, 115_200);
        assert_eq!(frames(&r.take_output())[0].0, CLASS_ACK);
    }

    #[test]
    fn pvt_date_is_a_real_date() {
        let (y, m, d, h, mi, _) = utc_of(TOW0_MS);
        assert_eq!((y, m, d, h, mi), (2026, 1, 6, 11, 59));
    }
}
