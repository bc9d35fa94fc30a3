//! MS5611-01BA barometer: PROM check (CRC-4 of application note AN520), the datasheet's
//! first- and second-order temperature compensation, and the order of conversions.

use pacflyer_autopilot::sensors::BaroSample;

/// SPI commands (datasheet, "Commands").
pub mod cmd {
    pub const RESET: u8 = 0x1E;
    /// CONVERT D1 (pressure), OSR 4096.
    pub const CONVERT_D1_4096: u8 = 0x48;
    /// CONVERT D2 (temperature), OSR 4096.
    pub const CONVERT_D2_4096: u8 = 0x58;
    pub const ADC_READ: u8 = 0x00;
    /// PROM READ of word `i` (0..8) is `PROM_READ + 2 * i`.
    pub const PROM_READ: u8 = 0xA0;
}

/// Conversion time at OSR 4096 is at most 9.04 ms (datasheet): results are read one fast-loop
/// period (10 ms) after the command.
pub const CONVERSION_US: u32 = 9_040;

/// Why a PROM is not usable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PromError {
    /// All words 0x0000 or all 0xFFFF: no part answering on the bus.
    Missing,
    /// The CRC-4 in word 7 does not match the other words.
    BadCrc { stored: u8, computed: u8 },
}

impl core::fmt::Display for PromError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PromError::Missing => f.write_str("MS5611 missing"),
            PromError::BadCrc { .. } => f.write_str("MS5611 PROM CRC bad"),
        }
    }
}

/// The six calibration coefficients C1..C6 (PROM words 1..6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Calibration(pub [u16; 6]);

/// CRC-4 of the 8 PROM words as application note AN520 computes it: the 16 bytes MSB first,
/// word 7's low byte (which holds the CRC nibble) taken as zero, through AN520's 16-bit shift
/// register (feedback 0x3000); the CRC is the register's top nibble.
pub fn crc4(prom: &[u16; 8]) -> u8 {
    let mut rem: u16 = 0;
    for i in 0..16 {
        let word = if i / 2 == 7 { prom[7] & 0xFF00 } else { prom[i / 2] };
        rem ^= if i % 2 == 1 { word & 0x00FF } else { word >> 8 };
        for _ in 0..8 {
            rem = if rem & 0x8000 != 0 { (rem << 1) ^ 0x3000 } else { rem << 1 };
        }
    }
    ((rem >> 12) & 0xF) as u8
}

/// Check a PROM read and take its coefficients.
pub fn calibration(prom: &[u16; 8]) -> Result<Calibration, PromError> {
    if prom.iter().all(|&w| w == 0) || prom.iter().all(|&w| w == 0xFFFF) {
        return Err(PromError::Missing);
    }
    let stored = (prom[7] & 0xF) as u8;
    let computed = crc4(prom);
    if stored != computed {
        return Err(PromError::BadCrc { stored, computed });
    }
    let mut c = [0u16; 6];
    c.copy_from_slice(&prom[1..7]);
    Ok(Calibration(c))
}

/// Compensated pressure (Pa) and temperature (0.01 degC) from the raw conversions `d1`
/// (pressure) and `d2` (temperature), 24-bit each: the datasheet's integer algorithm with the
/// second-order correction below 20 degC (and the extra term below -15 degC). Divisions by
/// powers of two are arithmetic shifts (rounding toward minus infinity, at most one LSB off
/// the truncating division where an intermediate is negative).
pub fn compensate(cal: &Calibration, d1: u32, d2: u32) -> (i32, i32) {
    let c = cal.0.map(i64::from);
    let dt = i64::from(d2) - (c[4] << 8);
    let mut temp = 2000 + ((dt * c[5]) >> 23);
    let mut off = (c[1] << 16) + ((c[3] * dt) >> 7);
    let mut sens = (c[0] << 15) + ((c[2] * dt) >> 8);
    if temp < 2000 {
        let t2 = (dt * dt) >> 31;
        let d = temp - 2000;
        let mut off2 = (5 * d * d) >> 1;
        let mut sens2 = (5 * d * d) >> 2;
        if temp < -1500 {
            let e = temp + 1500;
            off2 += 7 * e * e;
            sens2 += (11 * e * e) >> 1;
        }
        temp -= t2;
        off -= off2;
        sens -= sens2;
    }
    let p = (((i64::from(d1) * sens) >> 21) - off) >> 15;
    (p as i32, temp as i32)
}

/// The core's sample from [`compensate`]'s result.
pub fn sample(pressure_pa: i32, temp_centi_c: i32) -> BaroSample {
    BaroSample { pressure_pa: pressure_pa as f32, temperature_c: temp_centi_c as f32 * 0.01 }
}

/// Which conversion comes next: one temperature (D2) for every four pressures (D1), as
/// ArduPilot's AVR driver did: with one conversion per 10 ms, pressure at 80 Hz and temperature
/// at 20 Hz. Temperature changes slowly; the four pressures are averaged ([`PressureSum`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Schedule {
    step: u8,
}

/// One conversion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Conversion {
    Pressure,
    Temperature,
}

impl Conversion {
    pub fn command(self) -> u8 {
        match self {
            Conversion::Pressure => cmd::CONVERT_D1_4096,
            Conversion::Temperature => cmd::CONVERT_D2_4096,
        }
    }
}

impl Schedule {
    /// Starts with a temperature conversion (pressure needs one to be compensated).
    pub const fn new() -> Self {
        Schedule { step: 0 }
    }

    /// The conversion to start now; advances the schedule.
    pub fn advance(&mut self) -> Conversion {
        let c = if self.step == 0 { Conversion::Temperature } else { Conversion::Pressure };
        self.step = (self.step + 1) % 5;
        c
    }
}

/// Pressures (D1) summed between two temperature conversions, to be compensated once as
/// their mean with the temperature they were taken at: one sample per temperature cycle
/// (20 Hz) for a quarter of the integer compensation, the altitude's `powf` and the
/// filter's update, and half the noise of a single conversion. As ArduPilot's AVR MS5611
/// driver did, which summed conversions in its timer and averaged them when read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PressureSum {
    sum: u32,
    count: u8,
}

impl PressureSum {
    pub const fn new() -> Self {
        PressureSum { sum: 0, count: 0 }
    }

    /// One 24-bit D1. Beyond 255 conversions (no temperature for seconds: never on this
    /// schedule) the oldest are dropped by starting over.
    pub fn add(&mut self, d1: u32) {
        if self.count == u8::MAX {
            *self = PressureSum::new();
        }
        self.sum += d1 & 0x00FF_FFFF;
        self.count += 1;
    }

    /// The mean D1 (rounded) since the last call, or `None` if there was none.
    pub fn take(&mut self) -> Option<u32> {
        let PressureSum { sum, count } = core::mem::take(self);
        match count {
            0 => None,
            // The usual case, a shift; any other count (after a bad read) divides.
            4 => Some((sum + 2) >> 2),
            n => Some((sum + u32::from(n) / 2) / u32::from(n)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_sum_is_the_rounded_mean_of_what_came() {
        let mut s = PressureSum::new();
        assert_eq!(s.take(), None);
        for d1 in [9_085_466, 9_085_467, 9_085_468, 9_085_470] {
            s.add(d1);
        }
        assert_eq!(s.take(), Some(9_085_468)); // 36_341_871 / 4 = 9_085_467.75
        assert_eq!(s.take(), None);
        s.add(10);
        s.add(13);
        s.add(13);
        assert_eq!(s.take(), Some(12));
        // Full-scale 24-bit values: no overflow over the 255 kept.
        for _ in 0..255 {
            s.add(0x00FF_FFFF);
        }
        assert_eq!(s.take(), Some(0x00FF_FFFF));
    }

    /// The datasheet's example (MS5611-01BA03, "Pressure and temperature calculation").
    const C: Calibration = Calibration([40127, 36924, 23317, 23282, 33464, 28312]);

    fn with_crc(mut prom: [u16; 8]) -> [u16; 8] {
        prom[7] &= 0xFFF0;
        prom[7] |= u16::from(crc4(&prom));
        prom
    }

    #[test]
    fn datasheet_example_first_order() {
        let (p, t) = compensate(&C, 9_085_466, 8_569_150);
        assert_eq!(t, 2007);
        assert_eq!(p, 100_009);
    }

    #[test]
    fn second_order_below_20_and_below_minus_15_degc() {
        // D2 for about 0 degC and about -30 degC with the example coefficients.
        let d2_0c = (33464u32 << 8) - 480_000;
        let (_, t0) = compensate(&C, 9_085_466, d2_0c);
        let first_order = 2000 + (((i64::from(d2_0c) - (33464i64 << 8)) * 28312) >> 23);
        assert!(first_order < 2000);
        let t2 = ((i64::from(d2_0c) - (33464i64 << 8)).pow(2)) >> 31;
        assert_eq!(i64::from(t0), first_order - t2);
        // Colder: the pressure correction grows (OFF2/SENS2 with the -15 degC term).
        let d2_cold = (33464u32 << 8) - 1_500_000;
        let (p_cold, t_cold) = compensate(&C, 9_085_466, d2_cold);
        assert!(t_cold < -1500, "{t_cold}");
        assert!((30_000..150_000).contains(&p_cold), "{p_cold}");
    }

    #[test]
    fn pressure_grows_with_d1() {
        let (p1, _) = compensate(&C, 8_000_000, 8_569_150);
        let (p2, _) = compensate(&C, 9_000_000, 8_569_150);
        assert!(p2 > p1);
    }

    #[test]
    fn crc_accepts_its_own_and_detects_every_single_bit_error() {
        let prom = with_crc([0x0000, 40127, 36924, 23317, 23282, 33464, 28312, 0x0000]);
        assert_eq!(calibration(&prom), Ok(C));
        for word in 0..8 {
            for bit in 0..16 {
                // Word 7's low byte (the CRC nibble and four reserved bits) is not covered.
                if word == 7 && bit < 8 {
                    continue;
                }
                let mut bad = prom;
                bad[word] ^= 1 << bit;
                assert!(
                    matches!(calibration(&bad), Err(PromError::BadCrc { .. })),
                    "word {word} bit {bit} not detected"
                );
            }
        }
    }

    #[test]
    fn crc_of_the_application_note_example() {
        // AN520's worked example: these eight words give CRC 0xB.
        let prom = [0x3132, 0x3334, 0x3536, 0x3738, 0x3940, 0x4142, 0x4344, 0x4500];
        assert_eq!(crc4(&prom), 0xB);
        assert!(matches!(calibration(&prom), Err(PromError::BadCrc { stored: 0, computed: 0xB })));
        let mut good = prom;
        good[7] |= 0xB;
        assert!(calibration(&good).is_ok());
    }

    #[test]
    fn missing_part_is_not_a_crc_error() {
        assert_eq!(calibration(&[0; 8]), Err(PromError::Missing));
        assert_eq!(calibration(&[0xFFFF; 8]), Err(PromError::Missing));
    }

    #[test]
    fn schedule_is_one_temperature_per_four_pressures() {
        let mut s = Schedule::new();
        let seq: [Conversion; 10] = core::array::from_fn(|_| s.advance());
        use Conversion::*;
        assert_eq!(
            seq,
            [
                Temperature,
                Pressure,
                Pressure,
                Pressure,
                Pressure,
                Temperature,
                Pressure,
                Pressure,
                Pressure,
                Pressure
            ]
        );
        assert_eq!(Pressure.command(), 0x48);
        assert_eq!(Temperature.command(), 0x58);
    }
}
