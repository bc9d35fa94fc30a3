//! InvenSense MPU-6000 on SPI (product specification PS-MPU-6000A rev 3.4, register map
//! RM-MPU-6000A rev 4.2), as the firmware sees it: registers, burst reads with
//! auto-increment, the sample clock and its data-ready interrupt line.
//!
//! SPI: the first byte is the register address, bit 7 set for a read; following bytes read or
//! write successive registers. Measurements are latched into ACCEL_/TEMP_/GYRO_OUT at the
//! sample rate (gyro output rate / (1 + SMPLRT_DIV); 8 kHz with the low-pass filter off, 1 kHz
//! with it on), only while the chip is awake; each sample raises DATA_RDY (INT_STATUS bit 0)
//! and, if INT_ENABLE asks, the INT pin. Values are in the chip's own axes.

pub const WHO_AM_I: u8 = 0x75;
pub const WHO_AM_I_VALUE: u8 = 0x68;
pub const PRODUCT_ID: u8 = 0x0C;
/// Product id of a rev D8 part (what APM 2.5 boards of 2012-13 carried).
pub const PRODUCT_ID_VALUE: u8 = 0x58;
pub const SMPLRT_DIV: u8 = 0x19;
pub const CONFIG: u8 = 0x1A;
pub const GYRO_CONFIG: u8 = 0x1B;
pub const ACCEL_CONFIG: u8 = 0x1C;
pub const INT_PIN_CFG: u8 = 0x37;
pub const INT_ENABLE: u8 = 0x38;
pub const INT_STATUS: u8 = 0x3A;
pub const ACCEL_XOUT_H: u8 = 0x3B;
pub const GYRO_XOUT_H: u8 = 0x43;
pub const USER_CTRL: u8 = 0x6A;
pub const PWR_MGMT_1: u8 = 0x6B;

const INT_LEVEL_LOW: u8 = 0x80;
const LATCH_INT_EN: u8 = 0x20;
const INT_RD_CLEAR: u8 = 0x10;
const DATA_RDY_EN: u8 = 0x01;
const DEVICE_RESET: u8 = 0x80;
const SLEEP: u8 = 0x40;
/// Length of the INT pulse when not latched (register map, INT_PIN_CFG).
pub const INT_PULSE_US: u64 = 50;

const G: f64 = 9.80665;

/// One measurement in the chip's axes, SI units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub accel_m_s2: [f64; 3],
    pub gyro_rad_s: [f64; 3],
    pub temp_c: f64,
}

pub struct Mpu6000 {
    regs: [u8; 128],
    selected: bool,
    /// Register of the next data byte of this transfer, and whether it reads.
    cursor: Option<(u8, bool)>,
    motion: Motion,
    /// INT asserted (logical, before polarity).
    int_active: bool,
    /// Register writes that the chip would have taken at a too-fast SCK (counted by the board).
    pub writes: u64,
}

impl Default for Mpu6000 {
    fn default() -> Self {
        Self::new()
    }
}

impl Mpu6000 {
    pub fn new() -> Self {
        let mut m = Self {
            regs: [0; 128],
            selected: false,
            cursor: None,
            motion: Motion { temp_c: 25.0, ..Motion::default() },
            int_active: false,
            writes: 0,
        };
        m.reset();
        m
    }

    fn reset(&mut self) {
        self.regs = [0; 128];
        self.regs[PWR_MGMT_1 as usize] = SLEEP;
        self.regs[WHO_AM_I as usize] = WHO_AM_I_VALUE;
        self.regs[PRODUCT_ID as usize] = PRODUCT_ID_VALUE;
        self.int_active = false;
    }

    pub fn reg(&self, r: u8) -> u8 {
        self.regs[(r & 0x7F) as usize]
    }

    pub fn select(&mut self, low: bool) {
        self.selected = low;
        self.cursor = None;
    }

    pub fn set_motion(&mut self, m: Motion) {
        self.motion = m;
    }

    pub fn awake(&self) -> bool {
        self.reg(PWR_MGMT_1) & SLEEP == 0
    }

    /// Time between samples, microseconds (`None` while asleep).
    pub fn sample_period_us(&self) -> Option<f64> {
        if !self.awake() {
            return None;
        }
        let dlpf = self.reg(CONFIG) & 7;
        let gyro_rate_hz = if dlpf == 0 || dlpf == 7 { 8000.0 } else { 1000.0 };
        Some(1e6 * (1.0 + self.reg(SMPLRT_DIV) as f64) / gyro_rate_hz)
    }

    /// Full scale of the accelerometer, in g.
    pub fn accel_range_g(&self) -> f64 {
        [2.0, 4.0, 8.0, 16.0][((self.reg(ACCEL_CONFIG) >> 3) & 3) as usize]
    }

    /// Full scale of the gyroscope, in deg/s.
    pub fn gyro_range_dps(&self) -> f64 {
        [250.0, 500.0, 1000.0, 2000.0][((self.reg(GYRO_CONFIG) >> 3) & 3) as usize]
    }

    /// Latch a sample into the output registers (the sample clock ticked). Returns whether
    /// INT is now asserted.
    pub fn sample(&mut self) -> bool {
        if !self.awake() {
            return self.int_active;
        }
        let a_lsb = 32768.0 / (self.accel_range_g() * G);
        let g_lsb = 32768.0 / self.gyro_range_dps().to_radians();
        let q = |v: f64| (v.round().clamp(-32768.0, 32767.0) as i16).to_be_bytes();
        for i in 0..3 {
            let a = q(self.motion.accel_m_s2[i] * a_lsb);
            let g = q(self.motion.gyro_rad_s[i] * g_lsb);
            let ar = ACCEL_XOUT_H as usize + 2 * i;
            let gr = GYRO_XOUT_H as usize + 2 * i;
            self.regs[ar..ar + 2].copy_from_slice(&a);
            self.regs[gr..gr + 2].copy_from_slice(&g);
        }
        // Register map: temperature in degC = TEMP_OUT / 340 + 36.53.
        let t = q((self.motion.temp_c - 36.53) * 340.0);
        self.regs[0x41..0x43].copy_from_slice(&t);
        self.regs[INT_STATUS as usize] |= 0x01;
        if self.reg(INT_ENABLE) & DATA_RDY_EN != 0 {
            self.int_active = true;
        }
        self.int_active
    }

    /// INT is a pulse, not latched: it ends `INT_PULSE_US` after the sample.
    pub fn int_latched(&self) -> bool {
        self.reg(INT_PIN_CFG) & LATCH_INT_EN != 0
    }

    pub fn end_int_pulse(&mut self) {
        if !self.int_latched() {
            self.int_active = false;
        }
    }

    /// Electrical level of the INT pin.
    pub fn int_pin(&self) -> bool {
        let active_low = self.reg(INT_PIN_CFG) & INT_LEVEL_LOW != 0;
        self.int_active != active_low
    }

    fn read(&mut self, r: u8) -> u8 {
        let v = self.reg(r);
        if r == INT_STATUS || self.reg(INT_PIN_CFG) & INT_RD_CLEAR != 0 {
            self.regs[INT_STATUS as usize] &= !0x01;
            if self.int_latched() {
                self.int_active = false;
            }
        }
        v
    }

    fn write(&mut self, r: u8, v: u8) {
        self.writes += 1;
        match r {
            WHO_AM_I | PRODUCT_ID | INT_STATUS | 0x3B..=0x60 => {} // read-only
            PWR_MGMT_1 if v & DEVICE_RESET != 0 => self.reset(),
            _ => self.regs[r as usize] = v,
        }
    }

    /// One SPI byte. Returns MISO.
    pub fn exchange(&mut self, mosi: u8) -> u8 {
        if !self.selected {
            return 0xFF;
        }
        match self.cursor {
            None => {
                self.cursor = Some((mosi & 0x7F, mosi & 0x80 != 0));
                0x00
            }
            Some((r, true)) => {
                self.cursor = Some(((r + 1) & 0x7F, true));
                self.read(r)
            }
            Some((r, false)) => {
                self.cursor = Some(((r + 1) & 0x7F, false));
                self.write(r, mosi);
                0x00
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn xfer(m: &mut Mpu6000, bytes: &[u8]) -> Vec<u8> {
        m.select(true);
        let r = bytes.iter().map(|&b| m.exchange(b)).collect();
        m.select(false);
        r
    }

    fn read_reg(m: &mut Mpu6000, r: u8) -> u8 {
        xfer(m, &[0x80 | r, 0])[1]
    }

    #[test]
    fn identifies_itself_and_starts_asleep() {
        let mut m = Mpu6000::new();
        assert_eq!(read_reg(&mut m, WHO_AM_I), 0x68);
        assert_eq!(read_reg(&mut m, PRODUCT_ID), PRODUCT_ID_VALUE);
        assert_eq!(read_reg(&mut m, PWR_MGMT_1), 0x40);
        assert_eq!(m.sample_period_us(), None);
        assert!(!m.sample(), "no data while asleep");
    }

    #[test]
    fn configured_rates_ranges_and_burst_read() {
        let mut m = Mpu6000::new();
        xfer(&mut m, &[PWR_MGMT_1, 0x03]); // wake, gyro Z clock
        xfer(&mut m, &[SMPLRT_DIV, 4]); // 1 kHz / 5 = 200 Hz
        xfer(&mut m, &[CONFIG, 3]); // DLPF 42 Hz
        xfer(&mut m, &[GYRO_CONFIG, 3 << 3]); // 2000 deg/s
        xfer(&mut m, &[ACCEL_CONFIG, 2 << 3]); // 8 g
        xfer(&mut m, &[INT_PIN_CFG, INT_RD_CLEAR]);
        xfer(&mut m, &[INT_ENABLE, DATA_RDY_EN]);
        assert_eq!(m.sample_period_us(), Some(5000.0));
        m.set_motion(Motion {
            accel_m_s2: [0.0, 0.0, G],
            gyro_rad_s: [1.0f64.to_radians(), 0.0, -100.0f64.to_radians()],
            temp_c: 36.53,
        });
        assert!(m.sample(), "INT asserted on data ready");
        assert!(m.int_pin(), "active high");
        let r = xfer(&mut m, &[0x80 | INT_STATUS, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(r[1] & 1, 1, "DATA_RDY");
        let w = |i: usize| i16::from_be_bytes([r[2 + 2 * i], r[3 + 2 * i]]);
        assert_eq!((w(0), w(1), w(2)), (0, 0, 4096), "1 g at 4096 LSB/g");
        assert_eq!(w(3), 0, "temperature 36.53 degC reads 0");
        assert_eq!((w(4), w(5)), (16, 0), "1 deg/s at 16.4 LSB");
        assert_eq!(w(6), -1638);
        assert_eq!(read_reg(&mut m, INT_STATUS) & 1, 0, "any read cleared DATA_RDY");
        assert!(m.int_pin(), "not latched: a pulse...");
        m.end_int_pulse();
        assert!(!m.int_pin(), "...that ends by itself");
    }

    #[test]
    fn saturates_at_full_scale_and_resets() {
        let mut m = Mpu6000::new();
        xfer(&mut m, &[PWR_MGMT_1, 0x00]);
        m.set_motion(Motion { accel_m_s2: [100.0, -100.0, 0.0], ..Motion::default() });
        m.sample();
        let r = xfer(&mut m, &[0x80 | ACCEL_XOUT_H, 0, 0, 0, 0]);
        assert_eq!(i16::from_be_bytes([r[1], r[2]]), 32767);
        assert_eq!(i16::from_be_bytes([r[3], r[4]]), -32768);
        xfer(&mut m, &[PWR_MGMT_1, DEVICE_RESET]);
        assert_eq!(read_reg(&mut m, PWR_MGMT_1), 0x40);
        assert_eq!(read_reg(&mut m, ACCEL_XOUT_H), 0);
    }

    #[test]
    fn latched_active_low_interrupt_clears_on_status_read() {
        let mut m = Mpu6000::new();
        xfer(&mut m, &[PWR_MGMT_1, 0x00]);
        xfer(&mut m, &[INT_PIN_CFG, INT_LEVEL_LOW | LATCH_INT_EN]);
        xfer(&mut m, &[INT_ENABLE, DATA_RDY_EN]);
        assert!(m.int_pin(), "idle high when active low");
        m.sample();
        assert!(!m.int_pin());
        m.end_int_pulse();
        assert!(!m.int_pin(), "latched: stays until read");
        read_reg(&mut m, ACCEL_XOUT_H);
        assert!(!m.int_pin(), "only an INT_STATUS read clears without INT_RD_CLEAR");
        read_reg(&mut m, INT_STATUS);
        assert!(m.int_pin());
    }
}
