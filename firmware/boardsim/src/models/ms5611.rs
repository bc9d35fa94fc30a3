//! MEAS MS5611-01BA barometer on SPI (datasheet DA5611-01BA03, application note AN520).
//!
//! Commands (one byte, chip select low): `0x1E` reset, `0x40 | osr` convert D1 (pressure),
//! `0x50 | osr` convert D2 (temperature), `0x00` read the 24-bit ADC result (three more
//! bytes, MSB first), `0xA0 + 2 k` read PROM word `k` (two more bytes). A conversion takes the
//! datasheet's maximum time for its oversampling ratio; reading the ADC before it is done, or
//! twice, gives 0, as the chip does. The raw D1/D2 are what the datasheet's first- and
//! second-order compensation turns back into the pressure and temperature being simulated.

/// Calibration words of the datasheet's example (C1..C6), with word 0 (factory data) and
/// word 7 (serial code and CRC-4, computed in [`Ms5611::new`]).
pub const EXAMPLE_COEFFS: [u16; 6] = [40127, 36924, 23317, 23282, 33464, 28312];
const FACTORY_WORD: u16 = 0x0004;
const SERIAL_WORD: u16 = 0x5A30;

/// Maximum conversion time per OSR (256, 512, 1024, 2048, 4096), microseconds.
pub const CONVERSION_US: [u64; 5] = [600, 1170, 2280, 4540, 9040];

/// CRC-4 of the 8 PROM words as AN520 computes it: over the 16 bytes, high byte first, with
/// word 7's whole low byte (the CRC nibble and the 4 bits above it) taken as 0.
pub fn crc4(prom: &[u16; 8]) -> u8 {
    let mut words = *prom;
    words[7] &= 0xFF00;
    let mut rem: u16 = 0;
    for cnt in 0..16 {
        let w = words[cnt >> 1];
        rem ^= if cnt % 2 == 1 { w & 0x00FF } else { w >> 8 };
        for _ in 0..8 {
            rem = if rem & 0x8000 != 0 { (rem << 1) ^ 0x3000 } else { rem << 1 };
        }
    }
    ((rem >> 12) & 0xF) as u8
}

/// The datasheet's compensation (first order, and second order below 20 degC): D1, D2 ->
/// (pressure in Pa, temperature in 0.01 degC).
pub fn compensate(c: &[u16; 6], d1: u32, d2: u32) -> (i64, i64) {
    let [c1, c2, c3, c4, c5, c6] = c.map(|v| v as i64);
    let dt = d2 as i64 - (c5 << 8);
    let mut temp = 2000 + ((dt * c6) >> 23);
    let mut off = (c2 << 16) + ((c4 * dt) >> 7);
    let mut sens = (c1 << 15) + ((c3 * dt) >> 8);
    if temp < 2000 {
        let t2 = (dt * dt) >> 31;
        let d = temp - 2000;
        let mut off2 = 5 * d * d / 2;
        let mut sens2 = 5 * d * d / 4;
        if temp < -1500 {
            let e = temp + 1500;
            off2 += 7 * e * e;
            sens2 += 11 * e * e / 2;
        }
        temp -= t2;
        off -= off2;
        sens -= sens2;
    }
    let p = (((d1 as i64 * sens) >> 21) - off) >> 15;
    (p, temp)
}

/// Smallest 24-bit raw value whose compensated output reaches `target` (the outputs grow
/// with the raw values; bisection keeps the inverse exact to one count).
fn invert(target: i64, f: impl Fn(u32) -> i64) -> u32 {
    let (mut lo, mut hi) = (0u32, (1 << 24) - 1);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if f(mid) < target {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Raw (D1, D2) for `pressure_pa` and `temp_c`, through the compensation of `c`.
pub fn raw_for(c: &[u16; 6], pressure_pa: f64, temp_c: f64) -> (u32, u32) {
    let temp_target = (temp_c * 100.0).round() as i64;
    let d2 = invert(temp_target, |d2| compensate(c, 8_000_000, d2).1);
    let p_target = pressure_pa.round() as i64;
    let d1 = invert(p_target, |d1| compensate(c, d1, d2).0);
    (d1, d2)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Conv {
    Pressure,
    Temperature,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cmd {
    None,
    /// Shifting out the ADC result, byte index.
    Adc(u8),
    /// Shifting out PROM word `k`, byte index.
    Prom(u8, u8),
    /// A command byte that takes no further bytes.
    Done,
}

pub struct Ms5611 {
    prom: [u16; 8],
    coeffs: [u16; 6],
    selected: bool,
    cmd: Cmd,
    /// Conversion in progress: what, and when it completes (us).
    converting: Option<(Conv, u64)>,
    /// The last completed result, readable once.
    result: Option<u32>,
    /// The result being shifted out.
    out: u32,
    pressure_pa: f64,
    temp_c: f64,
    /// Commands received while a conversion was running (the chip ignores or corrupts them).
    pub busy_commands: u64,
    /// ADC reads with no completed conversion (answered with 0).
    pub empty_reads: u64,
}

impl Ms5611 {
    pub fn new(coeffs: [u16; 6]) -> Self {
        let mut prom = [0u16; 8];
        prom[0] = FACTORY_WORD;
        prom[1..7].copy_from_slice(&coeffs);
        prom[7] = SERIAL_WORD;
        prom[7] |= crc4(&prom) as u16;
        Self {
            prom,
            coeffs,
            selected: false,
            cmd: Cmd::None,
            converting: None,
            result: None,
            out: 0,
            pressure_pa: 101_325.0,
            temp_c: 20.0,
            busy_commands: 0,
            empty_reads: 0,
        }
    }

    pub fn prom(&self) -> [u16; 8] {
        self.prom
    }

    /// The air the sensor sits in.
    pub fn set_environment(&mut self, pressure_pa: f64, temp_c: f64) {
        self.pressure_pa = pressure_pa;
        self.temp_c = temp_c;
    }

    pub fn select(&mut self, low: bool) {
        self.selected = low;
        self.cmd = Cmd::None;
    }

    fn poll(&mut self, now_us: u64) {
        if let Some((what, done)) = self.converting {
            if now_us >= done {
                let (d1, d2) = raw_for(&self.coeffs, self.pressure_pa, self.temp_c);
                self.result = Some(if what == Conv::Pressure { d1 } else { d2 });
                self.converting = None;
            }
        }
    }

    /// One SPI byte at time `now_us`.
    pub fn exchange(&mut self, now_us: u64, mosi: u8) -> u8 {
        if !self.selected {
            return 0xFF;
        }
        self.poll(now_us);
        match self.cmd {
            Cmd::Adc(i) => {
                let b = (self.out >> (16 - 8 * i as u32)) as u8;
                self.cmd = if i < 2 { Cmd::Adc(i + 1) } else { Cmd::Done };
                b
            }
            Cmd::Prom(k, i) => {
                let w = self.prom[k as usize];
                self.cmd = if i == 0 { Cmd::Prom(k, 1) } else { Cmd::Done };
                if i == 0 {
                    (w >> 8) as u8
                } else {
                    w as u8
                }
            }
            Cmd::Done => 0xFF,
            Cmd::None => {
                self.command(now_us, mosi);
                // MISO during the command byte is not defined; the chip drives it high.
                0xFF
            }
        }
    }

    fn command(&mut self, now_us: u64, c: u8) {
        self.cmd = Cmd::Done;
        if self.converting.is_some() && c != 0x1E {
            // The chip is busy; an ADC read then shifts out zeros.
            self.busy_commands += 1;
            if c == 0x00 {
                self.out = 0;
                self.cmd = Cmd::Adc(0);
            }
            return;
        }
        match c {
            0x1E => {
                self.converting = None;
                self.result = None;
            }
            0x00 => {
                self.out = match self.result.take() {
                    Some(r) => r,
                    None => {
                        self.empty_reads += 1;
                        0
                    }
                };
                self.cmd = Cmd::Adc(0);
            }
            0x40..=0x48 | 0x50..=0x58 if c & 1 == 0 => {
                let osr = ((c & 0x0F) >> 1) as usize;
                let what = if c & 0x10 == 0 { Conv::Pressure } else { Conv::Temperature };
                self.result = None;
                self.converting = Some((what, now_us + CONVERSION_US[osr]));
            }
            0xA0..=0xAE if c & 1 == 0 => self.cmd = Cmd::Prom((c - 0xA0) >> 1, 0),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn xfer(m: &mut Ms5611, t: u64, bytes: &[u8]) -> Vec<u8> {
        m.select(true);
        let r = bytes.iter().map(|&b| m.exchange(t, b)).collect();
        m.select(false);
        r
    }

    #[test]
    fn an520_crc_example() {
        // AN520's example PROM (0x3132 ... 0x4500) has CRC 0xB.
        let prom = [0x3132, 0x3334, 0x3536, 0x3738, 0x3940, 0x4142, 0x4344, 0x4500];
        assert_eq!(crc4(&prom), 0x0B);
        // Bits 4..7 of word 7 are outside the sum, as AN520's code zeroes the whole low byte.
        let mut serial = prom;
        serial[7] |= 0x30;
        assert_eq!(crc4(&serial), 0x0B);
    }

    #[test]
    fn prom_reads_back_with_a_valid_crc() {
        let mut m = Ms5611::new(EXAMPLE_COEFFS);
        let mut words = [0u16; 8];
        for (k, w) in words.iter_mut().enumerate() {
            let r = xfer(&mut m, 0, &[0xA0 + 2 * k as u8, 0, 0]);
            *w = u16::from_be_bytes([r[1], r[2]]);
        }
        assert_eq!(&words[1..7], &EXAMPLE_COEFFS);
        assert_eq!(words[7] & 0xF, crc4(&words) as u16);
        // A flipped bit in any coefficient breaks the CRC.
        let mut bad = words;
        bad[3] ^= 0x0100;
        assert_ne!(bad[7] & 0xF, crc4(&bad) as u16);
    }

    #[test]
    fn datasheet_example_compensates_to_its_values() {
        // DA5611-01BA03: D1 = 9085466, D2 = 8569150 -> 20.07 degC, 1000.09 mbar.
        let (p, t) = compensate(&EXAMPLE_COEFFS, 9_085_466, 8_569_150);
        assert_eq!(t, 2007);
        assert_eq!(p, 100_009);
    }

    #[test]
    fn raw_values_compensate_back_including_second_order() {
        for &(p, t) in &[(101_325.0, 25.0), (95_000.0, 10.0), (70_000.0, -20.0), (101_000.0, 19.99)]
        {
            let (d1, d2) = raw_for(&EXAMPLE_COEFFS, p, t);
            let (pc, tc) = compensate(&EXAMPLE_COEFFS, d1, d2);
            assert_eq!(tc, (t * 100.0_f64).round() as i64, "temp at {p} {t}");
            assert!((pc - p as i64).abs() <= 1, "pressure {pc} for {p} at {t}");
        }
    }

    #[test]
    fn conversion_takes_its_time_and_is_read_once() {
        let mut m = Ms5611::new(EXAMPLE_COEFFS);
        m.set_environment(100_000.0, 20.0);
        xfer(&mut m, 1_000, &[0x48]); // D1, OSR 4096
        let early = xfer(&mut m, 1_000 + 9_000, &[0x00, 0, 0, 0]);
        assert_eq!(&early[1..], &[0, 0, 0], "read during the conversion: busy, gives nothing");
        // (the read during the conversion was a busy command; convert again)
        xfer(&mut m, 20_000, &[0x48]);
        let r = xfer(&mut m, 20_000 + 9_040, &[0x00, 0, 0, 0]);
        let d1 = u32::from_be_bytes([0, r[1], r[2], r[3]]);
        assert_eq!(d1, raw_for(&EXAMPLE_COEFFS, 100_000.0, 20.0).0);
        let again = xfer(&mut m, 40_000, &[0x00, 0, 0, 0]);
        assert_eq!(&again[1..], &[0, 0, 0]);
        assert_eq!(m.busy_commands, 1);
        assert_eq!(m.empty_reads, 1);
    }

    #[test]
    fn not_selected_means_no_answer() {
        let mut m = Ms5611::new(EXAMPLE_COEFFS);
        assert_eq!(m.exchange(0, 0xA2), 0xFF);
        assert_eq!(m.exchange(0, 0x00), 0xFF);
    }
}
