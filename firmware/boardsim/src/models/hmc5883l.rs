//! Honeywell HMC5883L compass on TWI (datasheet 900405 rev E), address 0x1E.
//!
//! A write sets the register pointer (first byte) and writes registers from there; a read
//! returns registers from the pointer on, which then advances (wrapping from 12 to 0; after
//! data register 8 it goes back to 3, as the datasheet describes for continuous reading of
//! the outputs). Data are X, Z, Y (MSB first) in counts of the gain chosen in CRB; a value
//! beyond the ADC's range reads -4096. Measurements happen at the output rate of CRA in
//! continuous mode, once in single mode (then idle); positive/negative bias mode adds or
//! subtracts the self-test field (1.16 Ga on X and Y, 1.08 Ga on Z), which drivers use to
//! calibrate the gain.

pub const ADDRESS: u8 = 0x1E;
pub const CRA: u8 = 0;
pub const CRB: u8 = 1;
pub const MODE: u8 = 2;
pub const DATA_X_MSB: u8 = 3;
pub const STATUS: u8 = 9;
pub const ID_A: u8 = 10;

/// Counts per gauss for each CRB gain setting (datasheet table 9).
pub const GAIN_LSB_PER_GAUSS: [f64; 8] = [1370.0, 1090.0, 820.0, 660.0, 440.0, 390.0, 330.0, 230.0];
/// Typical output rates of CRA's DO bits, Hz (7 is reserved; taken as the fastest).
const RATE_HZ: [f64; 8] = [0.75, 1.5, 3.0, 7.5, 15.0, 30.0, 75.0, 75.0];
/// Self-test field, gauss (X, Y, Z).
pub const SELF_TEST_GAUSS: [f64; 3] = [1.16, 1.16, 1.08];
/// A single measurement takes about 6 ms (datasheet: "single-measurement mode").
pub const SINGLE_MEASUREMENT_US: u64 = 6_000;

pub struct Hmc5883l {
    regs: [u8; 13],
    pointer: u8,
    /// Bytes received in this write transaction (the first sets the pointer).
    written: usize,
    addressed: bool,
    /// Field at the sensor, chip axes, gauss.
    field_gauss: [f64; 3],
    /// Data registers read since the last measurement (the chip locks them until read).
    read_since_measure: bool,
}

impl Default for Hmc5883l {
    fn default() -> Self {
        Self::new()
    }
}

impl Hmc5883l {
    pub fn new() -> Self {
        let mut regs = [0u8; 13];
        regs[CRA as usize] = 0x10; // 15 Hz, 1 sample, normal
        regs[CRB as usize] = 0x20; // gain 1090
        regs[MODE as usize] = 0x01; // single measurement at power-on
        regs[ID_A as usize..].copy_from_slice(b"H43");
        Self {
            regs,
            pointer: 0,
            written: 0,
            addressed: false,
            field_gauss: [0.0; 3],
            read_since_measure: true,
        }
    }

    pub fn set_field(&mut self, gauss: [f64; 3]) {
        self.field_gauss = gauss;
    }

    /// Continuous (0), single (1) or idle (2, 3).
    pub fn mode(&self) -> u8 {
        self.regs[MODE as usize] & 3
    }

    /// Time to the next measurement from now (`None` when idle).
    pub fn measurement_interval_us(&self) -> Option<u64> {
        match self.mode() {
            0 => Some((1e6 / RATE_HZ[((self.regs[CRA as usize] >> 2) & 7) as usize]) as u64),
            1 => Some(SINGLE_MEASUREMENT_US),
            _ => None,
        }
    }

    /// Take a measurement into the data registers.
    pub fn measure(&mut self) {
        let gain = GAIN_LSB_PER_GAUSS[(self.regs[CRB as usize] >> 5) as usize];
        let bias = match self.regs[CRA as usize] & 3 {
            1 => 1.0,
            2 => -1.0,
            _ => 0.0,
        };
        let counts = |i: usize| {
            let c = ((self.field_gauss[i] + bias * SELF_TEST_GAUSS[i]) * gain).round();
            if (-2048.0..=2047.0).contains(&c) {
                c as i16
            } else {
                -4096
            }
        };
        // Register order X, Z, Y.
        for (slot, axis) in [0usize, 2, 1].into_iter().enumerate() {
            let b = counts(axis).to_be_bytes();
            self.regs[DATA_X_MSB as usize + 2 * slot] = b[0];
            self.regs[DATA_X_MSB as usize + 2 * slot + 1] = b[1];
        }
        self.regs[STATUS as usize] |= 0x01;
        self.read_since_measure = false;
        if self.mode() == 1 {
            self.regs[MODE as usize] = (self.regs[MODE as usize] & !3) | 3; // idle after single
        }
    }

    fn advance(&mut self) {
        self.pointer = match self.pointer {
            8 => 3,
            12 => 0,
            p => p + 1,
        };
    }

    /// One TWI event for this address (the board filters by address). Returns the byte for a
    /// read, `None` for the other events.
    pub fn start(&mut self) {
        self.addressed = true;
        self.written = 0;
    }

    pub fn stop(&mut self) {
        self.addressed = false;
    }

    /// A byte written by the master. Returns whether it was taken (ACK).
    pub fn write(&mut self, v: u8) -> bool {
        if self.written == 0 {
            self.pointer = v.min(12);
        } else {
            let p = self.pointer as usize;
            if p <= MODE as usize {
                self.regs[p] = v;
                if p == MODE as usize && v & 3 == 1 {
                    self.regs[STATUS as usize] &= !0x01;
                }
            }
            self.advance();
        }
        self.written += 1;
        true
    }

    /// A byte read by the master.
    pub fn read(&mut self) -> u8 {
        let v = self.regs[self.pointer as usize];
        if self.pointer == 8 {
            self.read_since_measure = true;
            self.regs[STATUS as usize] &= !0x01;
        }
        self.advance();
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_regs(h: &mut Hmc5883l, bytes: &[u8]) {
        h.start();
        for &b in bytes {
            assert!(h.write(b));
        }
        h.stop();
    }

    fn read_from(h: &mut Hmc5883l, reg: u8, n: usize) -> Vec<u8> {
        write_regs(h, &[reg]);
        h.start();
        let r = (0..n).map(|_| h.read()).collect();
        h.stop();
        r
    }

    #[test]
    fn identification_registers() {
        let mut h = Hmc5883l::new();
        assert_eq!(read_from(&mut h, ID_A, 3), b"H43");
    }

    #[test]
    fn continuous_mode_reads_x_z_y_at_the_gain() {
        let mut h = Hmc5883l::new();
        write_regs(&mut h, &[CRA, 0x18, 0x20, 0x00]); // 75 Hz, gain 1090, continuous
        assert_eq!(h.measurement_interval_us(), Some(13_333));
        h.set_field([0.2, -0.1, 0.45]);
        h.measure();
        let r = read_from(&mut h, DATA_X_MSB, 6);
        let w = |i: usize| i16::from_be_bytes([r[2 * i], r[2 * i + 1]]);
        assert_eq!((w(0), w(1), w(2)), (218, 491, -109), "X, Z, Y");
        assert_eq!(h.read(), r[0], "pointer wrapped from 8 back to 3");
    }

    #[test]
    fn overflow_reads_minus_4096_and_bias_adds_the_self_test_field() {
        let mut h = Hmc5883l::new();
        write_regs(&mut h, &[CRA, 0x11, 0xE0, 0x01]); // positive bias, gain 230, single
        h.set_field([0.0; 3]);
        h.measure();
        let r = read_from(&mut h, DATA_X_MSB, 6);
        let w = |i: usize| i16::from_be_bytes([r[2 * i], r[2 * i + 1]]);
        assert_eq!((w(0), w(1), w(2)), (267, 248, 267));
        assert_eq!(h.mode(), 3, "idle after a single measurement");
        write_regs(&mut h, &[CRA, 0x10, 0xE0, 0x00]);
        h.set_field([9.0, 0.0, 0.0]);
        h.measure();
        let r = read_from(&mut h, DATA_X_MSB, 2);
        assert_eq!(i16::from_be_bytes([r[0], r[1]]), -4096);
    }
}
