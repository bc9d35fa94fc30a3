//! u-blox UBX binary protocol on the GPS port: a byte-at-a-time frame decoder and the receiver
//! configuration the firmware sends at boot.
//!
//! Frame: `0xB5 0x62`, class, id, payload length (u16 little-endian), payload, and the 8-bit
//! Fletcher checksum CK_A CK_B over class..payload (u-blox protocol specification, "UBX
//! checksum"). The decoder keeps no payload buffer (SRAM is scarce on the ATmega2560): the
//! fields it needs are taken out while the payload streams by, into the solution being
//! assembled, and the part a frame wrote only counts once its checksum is good.
//!
//! A solution is published when NAV-POSLLH, NAV-SOL and NAV-VELNED of the same epoch (iTOW)
//! have all arrived with good checksums (u-blox 6), or by one NAV-PVT (u-blox 7/M8).

use pacflyer_autopilot::sensors::{GpsFix, GpsFixType};

pub const SYNC_1: u8 = 0xB5;
pub const SYNC_2: u8 = 0x62;
pub const CLASS_NAV: u8 = 0x01;
pub const CLASS_CFG: u8 = 0x06;

/// Message ids of class NAV.
pub mod nav {
    pub const POSLLH: u8 = 0x02;
    pub const SOL: u8 = 0x06;
    pub const PVT: u8 = 0x07;
    pub const VELNED: u8 = 0x12;
    pub const TIMEUTC: u8 = 0x21;
}

/// Payload lengths of the decoded messages (u-blox 6 protocol 12-14, M8 protocol 15+ for PVT).
pub mod len {
    pub const POSLLH: u16 = 28;
    pub const SOL: u16 = 52;
    pub const PVT: u16 = 92;
    pub const VELNED: u16 = 36;
    pub const TIMEUTC: u16 = 20;
}

/// Payloads longer than this are not taken for a frame (the decoder resynchronises): longer
/// than any message the configured receiver sends, short enough that a corrupt length field
/// cannot swallow more than a few epochs of good data.
pub const MAX_PAYLOAD: u16 = 256;

/// The fields of one navigation solution, as the receiver gives them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Solution {
    /// GPS time of week of the epoch, ms.
    pub itow_ms: u32,
    /// NAV-SOL `gpsFix` / NAV-PVT `fixType`: 0 none, 1 dead reckoning, 2 2D, 3 3D,
    /// 4 GPS + dead reckoning, 5 time only.
    pub fix_type: u8,
    /// `gpsFixOK` (flags bit 0): the fix is within the receiver's masks.
    pub fix_ok: bool,
    pub num_sv: u8,
    pub lat_e7: i32,
    pub lon_e7: i32,
    /// Height above mean sea level, mm.
    pub hmsl_mm: i32,
    pub h_acc_mm: u32,
    pub v_acc_mm: u32,
    /// North, east, down, cm/s.
    pub vel_ned_cm_s: [i32; 3],
}

impl Solution {
    /// The solution as the core's [`GpsFix`] (SI units).
    pub fn to_gps_fix(&self) -> GpsFix {
        let fix = match (self.fix_ok, self.fix_type) {
            (true, 3 | 4) => GpsFixType::Fix3d,
            (true, 2) => GpsFixType::Fix2d,
            _ => GpsFixType::NoFix,
        };
        GpsFix {
            fix,
            lat_e7: self.lat_e7,
            lon_e7: self.lon_e7,
            alt_msl_mm: self.hmsl_mm,
            vel_ned_m_s: self.vel_ned_cm_s.map(|v| v as f32 * 0.01),
            h_acc_m: self.h_acc_mm as f32 * 0.001,
            v_acc_m: self.v_acc_mm as f32 * 0.001,
            satellites: self.num_sv,
        }
    }
}

/// What the decoder has seen, for the ground station and the tests. Saturating counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UbxStats {
    /// Frames with a good checksum (any message).
    pub frames: u16,
    /// Frames dropped for a bad checksum.
    pub bad_checksum: u16,
    /// Bytes outside any frame (line noise, NMEA, a lost sync), dropped.
    pub garbage_bytes: u16,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Sync1,
    Sync2,
    Class,
    Id,
    Len1,
    Len2,
    Payload,
    CkA,
    CkB,
}

/// Which decoded message the current frame is (by class, id and length).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Other,
    PosLlh,
    VelNed,
    Sol,
    Pvt,
}

/// An epoch tag that matches no iTOW the receiver sends (iTOW < 604 800 000 ms).
const NONE: u32 = u32::MAX;

/// The streaming decoder. Feed it every received byte with [`push`](Self::push).
#[derive(Clone, Debug)]
pub struct UbxDecoder {
    state: State,
    kind: Kind,
    class: u8,
    id: u8,
    len: u16,
    offset: u16,
    ck_a: u8,
    ck_b: u8,
    /// The last four payload bytes, the newest in the top byte: a little-endian u32 field
    /// that ends at the current offset.
    word: u32,
    /// iTOW of the frame being received.
    frame_itow: u32,
    /// The solution being assembled. A part's fields are valid for the epoch in its tag.
    sol: Solution,
    pos_itow: u32,
    vel_itow: u32,
    sol_itow: u32,
    published_itow: u32,
    /// `sol` is a published solution not yet [taken](UbxDecoder::take_solution) and not yet being
    /// overwritten by a newer frame.
    fresh: bool,
    stats: UbxStats,
}

impl Default for UbxDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl UbxDecoder {
    pub const fn new() -> Self {
        UbxDecoder {
            state: State::Sync1,
            kind: Kind::Other,
            class: 0,
            id: 0,
            len: 0,
            offset: 0,
            ck_a: 0,
            ck_b: 0,
            word: 0,
            frame_itow: NONE,
            sol: Solution {
                itow_ms: 0,
                fix_type: 0,
                fix_ok: false,
                num_sv: 0,
                lat_e7: 0,
                lon_e7: 0,
                hmsl_mm: 0,
                h_acc_mm: 0,
                v_acc_mm: 0,
                vel_ned_cm_s: [0; 3],
            },
            pos_itow: NONE,
            vel_itow: NONE,
            sol_itow: NONE,
            published_itow: NONE,
            fresh: false,
            stats: UbxStats { frames: 0, bad_checksum: 0, garbage_bytes: 0 },
        }
    }

    pub fn stats(&self) -> UbxStats {
        self.stats
    }

    /// The last published solution, once, if no newer frame has begun to overwrite it: for a
    /// receive interrupt that calls [`push`](UbxDecoder::push) and a main loop that takes the
    /// solution later, without a second copy of it (a newer epoch's first frame ends the
    /// chance to take the older one: never a mix of two epochs).
    pub fn take_solution(&mut self) -> Option<Solution> {
        if !self.fresh {
            return None;
        }
        self.fresh = false;
        Some(self.sol)
    }

    /// One received byte; a newly completed solution when this byte completed one.
    pub fn push(&mut self, b: u8) -> Option<Solution> {
        match self.state {
            State::Sync1 => {
                if b == SYNC_1 {
                    self.state = State::Sync2;
                } else {
                    self.garbage(1);
                }
            }
            State::Sync2 => {
                if b == SYNC_2 {
                    self.state = State::Class;
                    self.ck_a = 0;
                    self.ck_b = 0;
                } else if b == SYNC_1 {
                    // The first 0xB5 was noise; this one may start a frame.
                    self.garbage(1);
                } else {
                    self.garbage(2);
                    self.state = State::Sync1;
                }
            }
            State::Class => {
                self.checksum(b);
                self.class = b;
                self.state = State::Id;
            }
            State::Id => {
                self.checksum(b);
                self.id = b;
                self.state = State::Len1;
            }
            State::Len1 => {
                self.checksum(b);
                self.len = u16::from(b);
                self.state = State::Len2;
            }
            State::Len2 => {
                self.checksum(b);
                self.len |= u16::from(b) << 8;
                if self.len > MAX_PAYLOAD {
                    // Not a frame: the header bytes were noise.
                    self.garbage(6);
                    self.state = State::Sync1;
                    return None;
                }
                self.start_frame();
                self.state = if self.len == 0 { State::CkA } else { State::Payload };
            }
            State::Payload => {
                self.checksum(b);
                self.word = (self.word >> 8) | (u32::from(b) << 24);
                self.take(self.offset, b);
                self.offset += 1;
                if self.offset == self.len {
                    self.state = State::CkA;
                }
            }
            State::CkA => {
                if b == self.ck_a {
                    self.state = State::CkB;
                } else {
                    self.bad_frame();
                }
            }
            State::CkB => {
                self.state = State::Sync1;
                if b == self.ck_b {
                    return self.good_frame();
                }
                self.bad_frame();
            }
        }
        None
    }

    fn garbage(&mut self, n: u16) {
        self.stats.garbage_bytes = self.stats.garbage_bytes.saturating_add(n);
    }

    fn checksum(&mut self, b: u8) {
        self.ck_a = self.ck_a.wrapping_add(b);
        self.ck_b = self.ck_b.wrapping_add(self.ck_a);
    }

    /// Header complete: which message this is, and its part of the solution is no longer
    /// valid (its fields get overwritten as the payload arrives).
    fn start_frame(&mut self) {
        self.offset = 0;
        self.frame_itow = NONE;
        self.kind = match (self.class, self.id, self.len) {
            (CLASS_NAV, nav::POSLLH, len::POSLLH) => Kind::PosLlh,
            (CLASS_NAV, nav::VELNED, len::VELNED) => Kind::VelNed,
            (CLASS_NAV, nav::SOL, len::SOL) => Kind::Sol,
            (CLASS_NAV, nav::PVT, len::PVT) => Kind::Pvt,
            _ => Kind::Other,
        };
        self.stamp(NONE);
        if self.kind != Kind::Other {
            self.fresh = false;
        }
    }

    /// Payload byte `b` at `offset`; `self.word` holds the four bytes ending here.
    fn take(&mut self, offset: u16, b: u8) {
        let s = &mut self.sol;
        // Offset of the u32 field that ends at this byte, if one does.
        let word_at = if offset % 4 == 3 { Some(offset - 3) } else { None };
        let w = self.word;
        match (self.kind, word_at) {
            (Kind::Other, _) => {}
            (_, Some(0)) => self.frame_itow = w,
            (Kind::PosLlh, Some(4)) => s.lon_e7 = w as i32,
            (Kind::PosLlh, Some(8)) => s.lat_e7 = w as i32,
            (Kind::PosLlh, Some(16)) => s.hmsl_mm = w as i32,
            (Kind::PosLlh, Some(20)) => s.h_acc_mm = w,
            (Kind::PosLlh, Some(24)) => s.v_acc_mm = w,
            (Kind::VelNed, Some(4)) => s.vel_ned_cm_s[0] = w as i32,
            (Kind::VelNed, Some(8)) => s.vel_ned_cm_s[1] = w as i32,
            (Kind::VelNed, Some(12)) => s.vel_ned_cm_s[2] = w as i32,
            (Kind::Sol, _) => match offset {
                10 => s.fix_type = b,
                11 => s.fix_ok = b & 1 != 0,
                47 => s.num_sv = b,
                _ => {}
            },
            (Kind::Pvt, Some(24)) => s.lon_e7 = w as i32,
            (Kind::Pvt, Some(28)) => s.lat_e7 = w as i32,
            (Kind::Pvt, Some(36)) => s.hmsl_mm = w as i32,
            (Kind::Pvt, Some(40)) => s.h_acc_mm = w,
            (Kind::Pvt, Some(44)) => s.v_acc_mm = w,
            // NAV-PVT velN, velE, velD are in mm/s.
            (Kind::Pvt, Some(48)) => s.vel_ned_cm_s[0] = (w as i32) / 10,
            (Kind::Pvt, Some(52)) => s.vel_ned_cm_s[1] = (w as i32) / 10,
            (Kind::Pvt, Some(56)) => s.vel_ned_cm_s[2] = (w as i32) / 10,
            (Kind::Pvt, _) => match offset {
                20 => s.fix_type = b,
                21 => s.fix_ok = b & 1 != 0,
                23 => s.num_sv = b,
                _ => {}
            },
            _ => {}
        }
    }

    /// The parts of the solution that a frame of `self.kind` carries are as of `itow` (`NONE`:
    /// not yet).
    fn stamp(&mut self, itow: u32) {
        match self.kind {
            Kind::PosLlh => self.pos_itow = itow,
            Kind::VelNed => self.vel_itow = itow,
            Kind::Sol => self.sol_itow = itow,
            Kind::Pvt => {
                self.pos_itow = itow;
                self.vel_itow = itow;
                self.sol_itow = itow;
            }
            Kind::Other => {}
        }
    }

    fn bad_frame(&mut self) {
        self.stats.bad_checksum = self.stats.bad_checksum.saturating_add(1);
        self.state = State::Sync1;
    }

    fn good_frame(&mut self) -> Option<Solution> {
        self.stats.frames = self.stats.frames.saturating_add(1);
        let t = self.frame_itow;
        if self.kind == Kind::Other {
            return None;
        }
        self.stamp(t);
        if t != NONE && self.pos_itow == t && self.vel_itow == t && self.sol_itow == t {
            if self.published_itow == t {
                return None;
            }
            self.published_itow = t;
            self.sol.itow_ms = t;
            self.fresh = true;
            return Some(self.sol);
        }
        None
    }
}

/// Payload of CFG-PRT for UART1: 8N1 at 38400 baud, UBX and NMEA in, UBX out.
const CFG_PRT: [u8; 20] = [
    1, 0, 0, 0, // port 1 (UART1), reserved, txReady off
    0xD0, 0x08, 0, 0, // mode: 8 bits, no parity, 1 stop bit
    0x00, 0x96, 0, 0, // 38400 baud
    0x03, 0x00, // in: UBX + NMEA
    0x01, 0x00, // out: UBX only
    0, 0, 0, 0,
];
/// The baud rate in [`CFG_PRT`], which the firmware's USART1 must match.
pub const BAUD: u32 = 38_400;
/// Payload of CFG-RATE: a solution every 200 ms (5 Hz), one per measurement, GPS time.
const CFG_RATE: [u8; 6] = [200, 0, 1, 0, 1, 0];
/// Payload of CFG-NAV5: only the dynamic model (mask bit 0), model 8 "airborne < 4 g".
const CFG_NAV5: [u8; 36] = {
    let mut p = [0u8; 36];
    p[0] = 0x01;
    p[2] = 8;
    p
};
/// CFG-MSG payloads: (class, id, rate in solutions) for the messages the decoder uses.
const CFG_MSGS: [[u8; 3]; 4] = [
    [CLASS_NAV, nav::POSLLH, 1],
    [CLASS_NAV, nav::SOL, 1],
    [CLASS_NAV, nav::VELNED, 1],
    [CLASS_NAV, nav::TIMEUTC, 5],
];

const fn frame_len(payload: usize) -> usize {
    payload + 8
}

/// Bytes of [`CONFIG`].
pub const CONFIG_LEN: usize = frame_len(CFG_PRT.len())
    + frame_len(CFG_RATE.len())
    + frame_len(CFG_NAV5.len())
    + CFG_MSGS.len() * frame_len(3);

/// The receiver configuration, as UBX frames in the order they are sent: CFG-PRT, CFG-RATE,
/// CFG-NAV5, then CFG-MSG for NAV-POSLLH, NAV-SOL, NAV-VELNED (every solution) and
/// NAV-TIMEUTC (every 5th). Built at compile time so the firmware can keep it in flash.
pub const CONFIG: [u8; CONFIG_LEN] = {
    let mut out = [0u8; CONFIG_LEN];
    let mut at = put_frame(&mut out, 0, CLASS_CFG, 0x00, &CFG_PRT);
    at = put_frame(&mut out, at, CLASS_CFG, 0x08, &CFG_RATE);
    at = put_frame(&mut out, at, CLASS_CFG, 0x24, &CFG_NAV5);
    let mut i = 0;
    while i < CFG_MSGS.len() {
        at = put_frame(&mut out, at, CLASS_CFG, 0x01, &CFG_MSGS[i]);
        i += 1;
    }
    assert!(at == CONFIG_LEN);
    out
};

/// Write one UBX frame into `out` at `at`; the index after it.
const fn put_frame<const N: usize>(
    out: &mut [u8; N],
    at: usize,
    class: u8,
    id: u8,
    payload: &[u8],
) -> usize {
    out[at] = SYNC_1;
    out[at + 1] = SYNC_2;
    out[at + 2] = class;
    out[at + 3] = id;
    out[at + 4] = payload.len() as u8;
    out[at + 5] = (payload.len() >> 8) as u8;
    let mut i = 0;
    while i < payload.len() {
        out[at + 6 + i] = payload[i];
        i += 1;
    }
    let (a, b) = fletcher(out, at + 2, at + 6 + payload.len());
    out[at + 6 + payload.len()] = a;
    out[at + 7 + payload.len()] = b;
    at + frame_len(payload.len())
}

/// UBX checksum (CK_A, CK_B) over `bytes[from..to]`.
pub const fn fletcher<const N: usize>(bytes: &[u8; N], from: usize, to: usize) -> (u8, u8) {
    let (mut a, mut b) = (0u8, 0u8);
    let mut i = from;
    while i < to {
        a = a.wrapping_add(bytes[i]);
        b = b.wrapping_add(a);
        i += 1;
    }
    (a, b)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    fn frame(class: u8, id: u8, payload: &[u8]) -> Vec<u8> {
        let mut f =
            std::vec![SYNC_1, SYNC_2, class, id, payload.len() as u8, (payload.len() >> 8) as u8];
        f.extend_from_slice(payload);
        let (mut a, mut b) = (0u8, 0u8);
        for &x in &f[2..] {
            a = a.wrapping_add(x);
            b = b.wrapping_add(a);
        }
        f.push(a);
        f.push(b);
        f
    }

    fn put_u32(p: &mut [u8], at: usize, v: u32) {
        p[at..at + 4].copy_from_slice(&v.to_le_bytes());
    }

    fn posllh(itow: u32, lat: i32, lon: i32, hmsl: i32, hacc: u32, vacc: u32) -> Vec<u8> {
        let mut p = [0u8; 28];
        put_u32(&mut p, 0, itow);
        put_u32(&mut p, 4, lon as u32);
        put_u32(&mut p, 8, lat as u32);
        put_u32(&mut p, 12, (hmsl + 47_000) as u32); // ellipsoid height: not used
        put_u32(&mut p, 16, hmsl as u32);
        put_u32(&mut p, 20, hacc);
        put_u32(&mut p, 24, vacc);
        frame(CLASS_NAV, nav::POSLLH, &p)
    }

    fn velned(itow: u32, v: [i32; 3]) -> Vec<u8> {
        let mut p = [0u8; 36];
        put_u32(&mut p, 0, itow);
        for (i, x) in v.iter().enumerate() {
            put_u32(&mut p, 4 + 4 * i, *x as u32);
        }
        frame(CLASS_NAV, nav::VELNED, &p)
    }

    fn sol(itow: u32, fix: u8, flags: u8, sv: u8) -> Vec<u8> {
        let mut p = [0u8; 52];
        put_u32(&mut p, 0, itow);
        p[10] = fix;
        p[11] = flags;
        p[47] = sv;
        frame(CLASS_NAV, nav::SOL, &p)
    }

    fn feed(d: &mut UbxDecoder, bytes: &[u8]) -> Vec<Solution> {
        bytes.iter().filter_map(|&b| d.push(b)).collect()
    }

    fn epoch(itow: u32) -> Vec<u8> {
        let mut v = posllh(itow, 473_977_420, 85_455_940, 488_000, 1_200, 2_500);
        v.extend(velned(itow, [150, -230, 40]));
        v.extend(sol(itow, 3, 0x0D, 9));
        v
    }

    #[test]
    fn configuration_frames_match_known_receiver_commands() {
        // Published byte strings for "5 Hz" and "NAV-POSLLH on" used with u-blox 6 receivers.
        let rate =
            [0xB5, 0x62, 0x06, 0x08, 0x06, 0x00, 0xC8, 0x00, 0x01, 0x00, 0x01, 0x00, 0xDE, 0x6A];
        let posllh_on = [0xB5, 0x62, 0x06, 0x01, 0x03, 0x00, 0x01, 0x02, 0x01, 0x0E, 0x47];
        let find = |needle: &[u8]| CONFIG.windows(needle.len()).any(|w| w == needle);
        assert!(find(&rate));
        assert!(find(&posllh_on));
        // Every frame in CONFIG is one the decoder accepts.
        let mut d = UbxDecoder::new();
        feed(&mut d, &CONFIG);
        assert_eq!(d.stats(), UbxStats { frames: 7, bad_checksum: 0, garbage_bytes: 0 });
        assert_eq!(CONFIG[2..4], [CLASS_CFG, 0x00]);
        assert_eq!(u32::from_le_bytes(CONFIG[14..18].try_into().unwrap()), BAUD);
    }

    #[test]
    fn one_epoch_of_posllh_velned_sol_gives_one_fix() {
        let mut d = UbxDecoder::new();
        let fixes = feed(&mut d, &epoch(345_600_200));
        assert_eq!(fixes.len(), 1);
        let f = fixes[0].to_gps_fix();
        assert_eq!(f.fix, GpsFixType::Fix3d);
        assert_eq!((f.lat_e7, f.lon_e7, f.alt_msl_mm), (473_977_420, 85_455_940, 488_000));
        for (v, want) in f.vel_ned_m_s.iter().zip([1.5, -2.3, 0.4]) {
            assert!((v - want).abs() < 1e-6, "{:?}", f.vel_ned_m_s);
        }
        assert!((f.h_acc_m - 1.2).abs() < 1e-6 && (f.v_acc_m - 2.5).abs() < 1e-6);
        assert_eq!(f.satellites, 9);
        assert_eq!(fixes[0].itow_ms, 345_600_200);
        // The same epoch again (a repeated SOL) publishes nothing new; the next epoch does.
        assert!(feed(&mut d, &sol(345_600_200, 3, 1, 9)).is_empty());
        assert_eq!(feed(&mut d, &epoch(345_600_400)).len(), 1);
    }

    #[test]
    fn take_solution_gives_the_published_solution_once_and_never_a_mix_of_epochs() {
        let mut d = UbxDecoder::new();
        assert_eq!(d.take_solution(), None);
        let published = feed(&mut d, &epoch(2000));
        assert_eq!(d.take_solution(), Some(published[0]));
        assert_eq!(d.take_solution(), None);
        // Published but not taken before the next epoch's first frame: that frame overwrites
        // part of it, so it is no longer offered (even after a frame that fails its checksum).
        feed(&mut d, &epoch(2200));
        let mut next = posllh(2400, 9, 9, 9, 9, 9);
        let n = next.len();
        next[n - 1] ^= 0xFF;
        feed(&mut d, &next);
        assert_eq!(d.take_solution(), None);
        // Other messages do not touch the solution.
        feed(&mut d, &epoch(2600));
        feed(&mut d, &CONFIG);
        assert_eq!(d.take_solution().map(|s| s.itow_ms), Some(2600));
    }

    #[test]
    fn parts_of_different_epochs_do_not_combine() {
        let mut d = UbxDecoder::new();
        let mut bytes = posllh(1000, 1, 2, 3, 4, 5);
        bytes.extend(velned(1000, [0; 3]));
        bytes.extend(sol(1200, 3, 1, 8));
        assert!(feed(&mut d, &bytes).is_empty());
    }

    #[test]
    fn fix_type_needs_fix_ok() {
        let mk = |fix, flags| {
            Solution { fix_type: fix, fix_ok: flags, ..Default::default() }.to_gps_fix().fix
        };
        assert_eq!(mk(3, true), GpsFixType::Fix3d);
        assert_eq!(mk(4, true), GpsFixType::Fix3d);
        assert_eq!(mk(2, true), GpsFixType::Fix2d);
        assert_eq!(mk(3, false), GpsFixType::NoFix);
        assert_eq!(mk(5, true), GpsFixType::NoFix);
        assert_eq!(mk(1, true), GpsFixType::NoFix);
    }

    #[test]
    fn garbage_and_nmea_are_dropped_and_counted() {
        let mut d = UbxDecoder::new();
        let nmea = b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n";
        let mut bytes = nmea.to_vec();
        bytes.extend(epoch(5000));
        bytes.extend([0xB5, 0x00, 0xFF]);
        let fixes = feed(&mut d, &bytes);
        assert_eq!(fixes.len(), 1);
        assert_eq!(d.stats().garbage_bytes as usize, nmea.len() + 3);
        assert_eq!(d.stats().frames, 3);
    }

    #[test]
    fn a_corrupt_frame_is_rejected_and_its_part_invalidated() {
        let mut d = UbxDecoder::new();
        let mut bytes = epoch(7000);
        // Flip one latitude bit of the POSLLH frame: checksum fails, no fix for this epoch.
        bytes[6 + 8] ^= 0x10;
        assert!(feed(&mut d, &bytes).is_empty());
        assert_eq!(d.stats().bad_checksum, 1);
        // The next epoch is whole again.
        let fixes = feed(&mut d, &epoch(7200));
        assert_eq!(fixes.len(), 1);
        assert_eq!(fixes[0].lat_e7, 473_977_420);
    }

    #[test]
    fn a_frame_split_anywhere_still_decodes() {
        let bytes = epoch(9000);
        for cut in 0..bytes.len() {
            let mut d = UbxDecoder::new();
            let a = feed(&mut d, &bytes[..cut]);
            let b = feed(&mut d, &bytes[cut..]);
            assert_eq!(a.len() + b.len(), 1, "cut at {cut}");
        }
    }

    #[test]
    fn an_oversized_length_resynchronises() {
        let mut d = UbxDecoder::new();
        let mut bytes = std::vec![SYNC_1, SYNC_2, 0x01, 0x02, 0xFF, 0x7F];
        bytes.extend(epoch(11_000));
        assert_eq!(feed(&mut d, &bytes).len(), 1);
        assert_eq!(d.stats().garbage_bytes, 6);
    }

    #[test]
    fn wrong_length_known_message_is_skipped_not_decoded() {
        let mut d = UbxDecoder::new();
        let mut p = [0u8; 24];
        put_u32(&mut p, 0, 13_000);
        let mut bytes = frame(CLASS_NAV, nav::POSLLH, &p);
        bytes.extend(velned(13_000, [0; 3]));
        bytes.extend(sol(13_000, 3, 1, 7));
        assert!(feed(&mut d, &bytes).is_empty());
        assert_eq!(d.stats().frames, 3);
    }

    #[test]
    fn nav_pvt_alone_gives_a_fix() {
        let mut p = [0u8; 92];
        put_u32(&mut p, 0, 20_000);
        p[20] = 3;
        p[21] = 0x01;
        p[23] = 14;
        put_u32(&mut p, 24, 85_455_940);
        put_u32(&mut p, 28, (-33_856_780i32) as u32);
        put_u32(&mut p, 36, 12_345);
        put_u32(&mut p, 40, 900);
        put_u32(&mut p, 44, 1_500);
        put_u32(&mut p, 48, 1_234); // mm/s
        put_u32(&mut p, 52, (-560i32) as u32);
        put_u32(&mut p, 56, 70);
        let mut d = UbxDecoder::new();
        let fixes = feed(&mut d, &frame(CLASS_NAV, nav::PVT, &p));
        assert_eq!(fixes.len(), 1);
        let s = fixes[0];
        assert_eq!(
            (s.lat_e7, s.lon_e7, s.hmsl_mm, s.num_sv),
            (-33_856_780, 85_455_940, 12_345, 14)
        );
        assert_eq!(s.vel_ned_cm_s, [123, -56, 7]);
        assert_eq!(s.to_gps_fix().fix, GpsFixType::Fix3d);
    }

    #[test]
    fn timeutc_is_a_good_frame_but_no_fix() {
        let mut d = UbxDecoder::new();
        let p = [0u8; 20];
        assert!(feed(&mut d, &frame(CLASS_NAV, nav::TIMEUTC, &p)).is_empty());
        assert_eq!(d.stats().frames, 1);
    }
}
