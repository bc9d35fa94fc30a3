//! HMC5883L on the TWI bus: ID check and continuous mode at boot, then six data registers every
//! 100 ms (the part updates at 75 Hz). Register values and axes: BOARD.md and
//! `pacflyer_drivers::hmc5883`.

use crate::clock::Stamp;
use crate::ftext::{push_hex, Describe};
use crate::twi::{self, TwiError};
use pacflyer_autopilot::gcs::text::Text;

use pacflyer_autopilot::flash_str;
use pacflyer_autopilot::sensors::MagSample;
use pacflyer_autopilot::time::Micros;
use pacflyer_drivers::hmc5883::{self as hmc, reg, ADDRESS};

/// Read interval: 10 Hz, as the thesis's software and ArduPlane on the APM2 read the compass
/// in their 10 Hz loop. The heading correction it feeds is slow (AHRS_YAW_P 0.3 /s) and holds
/// the last error between reads; each read costs the bus transfer, a rotation and an atan2
/// (about 1.5 % of the CPU at 50 Hz).
const PERIOD_US: u32 = 100_000;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompassError {
    Bus(TwiError),
    WrongId([u8; 3]),
}

impl Describe for CompassError {
    fn describe(&self, t: &mut Text) {
        match *self {
            CompassError::Bus(TwiError::Timeout) => {
                t.push_flash(flash_str!("HMC5883L missing: I2C timeout"))
            }
            CompassError::Bus(TwiError::Status(s)) => {
                t.push_flash(flash_str!("HMC5883L missing: I2C status "));
                push_hex(t, s);
            }
            CompassError::WrongId(id) => {
                t.push_flash(flash_str!("HMC5883L wrong ID"));
                for b in id {
                    t.push_flash(flash_str!(" "));
                    push_hex(t, b);
                }
                t.push_flash(flash_str!(", not H43"));
            }
        }
    }
}

pub struct Compass {
    next_at: Stamp,
    /// Reads that failed or overflowed since boot.
    pub bad_reads: u16,
}

impl Compass {
    pub fn init() -> Result<Compass, CompassError> {
        if !twi::present() {
            return Err(CompassError::Bus(TwiError::Timeout));
        }
        let mut id = [0u8; 3];
        twi::read_regs(ADDRESS, reg::ID_A, &mut id).map_err(CompassError::Bus)?;
        if id != hmc::ID {
            return Err(CompassError::WrongId(id));
        }
        for (r, v) in [
            (reg::CONFIG_A, hmc::CONFIG_A),
            (reg::CONFIG_B, hmc::CONFIG_B),
            (reg::MODE, hmc::MODE_CONTINUOUS),
        ] {
            twi::write_reg(ADDRESS, r, v).map_err(CompassError::Bus)?;
        }
        Ok(Compass { next_at: Stamp::of(Micros(0)), bad_reads: 0 })
    }

    /// A sample when one is due.
    /// A reading is due (`poll` would read the part).
    pub fn due(&self, now: Micros) -> bool {
        self.next_at.reached(now)
    }

    /// Microseconds since a reading fell due (0 before).
    pub fn overdue_us(&self, now: Micros) -> u32 {
        self.next_at.since(now)
    }

    pub fn poll(&mut self, now: Micros) -> Option<MagSample> {
        if !self.next_at.reached(now) {
            return None;
        }
        self.next_at = Stamp::after(now, PERIOD_US);
        let mut d = [0u8; 6];
        let s =
            twi::read_regs(ADDRESS, reg::DATA_X_MSB, &mut d).ok().and_then(|()| hmc::sample(&d));
        if s.is_none() {
            self.bad_reads = self.bad_reads.saturating_add(1);
        }
        s
    }
}
