//! MPU-6000 samples: the 14 data bytes of a burst read to body-frame SI units.
//!
//! Register values and the mounting are in BOARD.md. The sensor sits rotated on the APM 2.5
//! (as ArduPilot's APM2 driver maps it): body x = sensor y, body y = sensor x, body
//! z = -sensor z.

use pacflyer_autopilot::sensors::ImuSample;

/// Registers the firmware writes or reads.
pub mod reg {
    pub const SMPLRT_DIV: u8 = 0x19;
    pub const CONFIG: u8 = 0x1A;
    pub const GYRO_CONFIG: u8 = 0x1B;
    pub const ACCEL_CONFIG: u8 = 0x1C;
    pub const INT_PIN_CFG: u8 = 0x37;
    pub const INT_ENABLE: u8 = 0x38;
    pub const INT_STATUS: u8 = 0x3A;
    pub const USER_CTRL: u8 = 0x6A;
    pub const PWR_MGMT_1: u8 = 0x6B;
    pub const PWR_MGMT_2: u8 = 0x6C;
    pub const PRODUCT_ID: u8 = 0x0C;
    pub const WHO_AM_I: u8 = 0x75;
    /// Bit 7 of the address byte: read.
    pub const READ: u8 = 0x80;
}

/// Values written at set-up (in this order after the reset), and why.
pub mod value {
    pub const DEVICE_RESET: u8 = 0x80;
    /// Wake up, PLL with the Z gyro as reference (more stable than the internal oscillator).
    pub const CLK_ZGYRO: u8 = 0x03;
    /// Disable the I2C interface: SPI only.
    pub const I2C_IF_DIS: u8 = 0x10;
    /// DLPF_CFG 3: 42 Hz gyro / 44 Hz accel bandwidth, 1 kHz internal rate.
    pub const DLPF_42HZ: u8 = 0x03;
    /// 1 kHz / (1 + 4) = 200 Hz samples: two per 100 Hz fast-loop step.
    pub const SMPLRT_200HZ: u8 = 0x04;
    /// FS_SEL 2: +-1000 deg/s.
    pub const GYRO_1000DPS: u8 = 0x10;
    /// AFS_SEL 2: +-8 g (rev D and later parts).
    pub const ACCEL_8G: u8 = 0x10;
    /// AFS_SEL 1 on rev C parts, which have half the sensitivity: also 4096 LSB/g.
    pub const ACCEL_8G_REV_C: u8 = 0x08;
    pub const RAW_RDY_EN: u8 = 0x01;
    /// INT active high, push-pull, latched until any register read.
    pub const INT_LATCH_ANY_READ_CLEAR: u8 = 0x30;
}

pub const WHO_AM_I_MPU6000: u8 = 0x68;

/// Rev C parts (PRODUCT_ID), whose accelerometer needs AFS_SEL 1 for 4096 LSB/g.
pub fn is_rev_c(product_id: u8) -> bool {
    matches!(product_id, 0x14 | 0x15 | 0x54 | 0x55)
}

/// ACCEL_CONFIG for this part.
pub fn accel_config(product_id: u8) -> u8 {
    if is_rev_c(product_id) {
        value::ACCEL_8G_REV_C
    } else {
        value::ACCEL_8G
    }
}

/// 4096 LSB per g at +-8 g.
pub const ACCEL_M_S2_PER_LSB: f32 = 9.80665 / 4096.0;
/// 32.8 LSB per deg/s at +-1000 deg/s.
pub const GYRO_RAD_S_PER_LSB: f32 = core::f32::consts::PI / 180.0 / 32.8;

/// Sums of board-frame raw samples since the last [`take`](ImuSum::take). Integer sums so that
/// the data-ready interrupt adds a sample in a few dozen cycles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ImuSum {
    pub accel: [i32; 3],
    pub gyro: [i32; 3],
    pub count: u16,
    /// Bursts that read all zero (a bus fault, or no part): not added.
    pub bad: u16,
}

fn be(b: &[u8; 14], i: usize) -> i32 {
    i32::from(i16::from_be_bytes([b[2 * i], b[2 * i + 1]]))
}

impl ImuSum {
    pub const fn new() -> Self {
        ImuSum { accel: [0; 3], gyro: [0; 3], count: 0, bad: 0 }
    }

    /// Add the 14 bytes ACCEL_XOUT_H..GYRO_ZOUT_L of one burst, in the body frame.
    pub fn add(&mut self, d: &[u8; 14]) {
        if d.iter().all(|&b| b == 0) {
            self.bad = self.bad.saturating_add(1);
            return;
        }
        if self.count == u16::MAX {
            return;
        }
        self.accel[0] += be(d, 1);
        self.accel[1] += be(d, 0);
        self.accel[2] -= be(d, 2);
        self.gyro[0] += be(d, 5);
        self.gyro[1] += be(d, 4);
        self.gyro[2] -= be(d, 6);
        self.count += 1;
    }

    /// The mean of the summed samples in SI units, `None` if there were none.
    pub fn mean(&self) -> Option<ImuSample> {
        if self.count == 0 {
            return None;
        }
        let n = f32::from(self.count);
        let a = ACCEL_M_S2_PER_LSB / n;
        let g = GYRO_RAD_S_PER_LSB / n;
        Some(ImuSample {
            accel_m_s2: self.accel.map(|v| v as f32 * a),
            gyro_rad_s: self.gyro.map(|v| v as f32 * g),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn burst(accel: [i16; 3], gyro: [i16; 3]) -> [u8; 14] {
        let mut d = [0u8; 14];
        for (i, v) in accel.iter().chain([0x1234i16].iter()).chain(gyro.iter()).enumerate() {
            d[2 * i..2 * i + 2].copy_from_slice(&v.to_be_bytes());
        }
        d
    }

    #[test]
    fn level_at_rest_reads_minus_g_on_body_z() {
        // The chip's z points up on the board: at rest it measures +1 g on its z.
        let mut s = ImuSum::new();
        s.add(&burst([0, 0, 4096], [0, 0, 0]));
        let m = s.mean().unwrap();
        assert!(m.accel_m_s2[0].abs() < 1e-6 && m.accel_m_s2[1].abs() < 1e-6);
        assert!((m.accel_m_s2[2] + 9.80665).abs() < 1e-4);
    }

    #[test]
    fn axes_map_as_on_the_apm2() {
        let mut s = ImuSum::new();
        // Sensor x = 100, y = 200, z = 300 (accel); 10, 20, 30 (gyro).
        s.add(&burst([100, 200, 300], [10, 20, 30]));
        assert_eq!((s.accel, s.gyro), ([200, 100, -300], [20, 10, -30]));
        let m = s.mean().unwrap();
        // 32.8 LSB = 1 deg/s.
        s = ImuSum::new();
        s.add(&burst([0; 3], [328, 0, 0]));
        let g = s.mean().unwrap().gyro_rad_s;
        assert!((g[1] - 10f32.to_radians()).abs() < 1e-5, "{g:?}");
        assert!(m.gyro_rad_s[2] < 0.0);
    }

    #[test]
    fn the_mean_of_two_samples() {
        let mut s = ImuSum::new();
        s.add(&burst([0, 0, 4000], [0, 0, 0]));
        s.add(&burst([0, 0, 4192], [0, 0, 0]));
        assert_eq!(s.count, 2);
        assert!((s.mean().unwrap().accel_m_s2[2] + 9.80665).abs() < 1e-4);
        assert_eq!(ImuSum::new().mean(), None);
    }

    #[test]
    fn an_all_zero_burst_is_a_bus_fault_not_a_sample() {
        let mut s = ImuSum::new();
        s.add(&[0; 14]);
        assert_eq!((s.count, s.bad), (0, 1));
    }

    #[test]
    fn rev_c_parts_get_the_other_accel_range() {
        assert_eq!(accel_config(0x55), 0x08);
        assert_eq!(accel_config(0x58), 0x10);
        assert_eq!(accel_config(0x00), 0x10);
    }
}
