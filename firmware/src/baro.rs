//! MS5611 on SPI0: reset and PROM at boot, then one conversion every fast-loop period (at
//! least 9.04 ms apart), one temperature per four pressures; the mean of the four pressures
//! with the temperature before them is one compensated sample (20 Hz). PROM check and
//! arithmetic: `pacflyer_drivers::ms5611`.

use crate::clock::{self, Stamp};
use crate::delay;
use crate::ftext::Describe;
use crate::spi::{self, Device};
use pacflyer_autopilot::flash_str;
use pacflyer_autopilot::gcs::text::Text;
use pacflyer_autopilot::sensors::BaroSample;
use pacflyer_drivers::ms5611::{
    self, cmd, Calibration, Conversion, PressureSum, PromError, Schedule,
};

/// Why the barometer gives no samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaroError {
    Prom(PromError),
    NoBus,
}

impl Describe for BaroError {
    fn describe(&self, t: &mut Text) {
        t.push_flash(match self {
            BaroError::Prom(PromError::Missing) => flash_str!("MS5611 missing"),
            BaroError::Prom(PromError::BadCrc { .. }) => flash_str!("MS5611 PROM CRC bad"),
            BaroError::NoBus => flash_str!("MS5611 missing: no SPI answer"),
        })
    }
}

/// One sample's conversions, not yet compensated.
#[derive(Clone, Copy)]
pub struct RawSample {
    d1: u32,
    d2: u32,
}

pub struct Baro {
    cal: Calibration,
    schedule: Schedule,
    /// The conversion running and when it was started.
    running: Option<(Conversion, Stamp)>,
    d2: Option<u32>,
    /// Pressures since the last temperature.
    pressures: PressureSum,
    /// Conversions read as 0 (not finished, or a bus fault): skipped.
    pub bad_reads: u16,
}

fn command(c: u8) -> Result<(), BaroError> {
    spi::transaction(Device::Ms5611, &mut [c]).map_err(|_| BaroError::NoBus)
}

impl Baro {
    /// Reset the part and read its PROM (SPI at the slow set-up clock).
    pub fn init() -> Result<Baro, BaroError> {
        if !spi::present() {
            return Err(BaroError::NoBus);
        }
        command(cmd::RESET)?;
        delay::ms(3);
        let mut prom = [0u16; 8];
        for (i, w) in prom.iter_mut().enumerate() {
            let mut b = [cmd::PROM_READ + 2 * i as u8, 0, 0];
            spi::transaction(Device::Ms5611, &mut b).map_err(|_| BaroError::NoBus)?;
            *w = u16::from_be_bytes([b[1], b[2]]);
        }
        let cal = ms5611::calibration(&prom).map_err(BaroError::Prom)?;
        Ok(Baro {
            cal,
            schedule: Schedule::new(),
            running: None,
            d2: None,
            pressures: PressureSum::new(),
            bad_reads: 0,
        })
    }

    /// Read a finished conversion and start the next; a sample when the finished one was a
    /// temperature, pressures came before it and a temperature before them.
    ///
    /// The conversion time is measured on the clock at the bus transactions themselves, not
    /// at the start of the loop pass: the part is busy for up to 9.04 ms after its command, and a
    /// command or read sent while it is busy is lost (the read gives 0, the next command is
    /// ignored), so a read even a few microseconds early would make the part finish the old
    /// conversion while the driver takes it for the new one (a temperature read as a pressure).
    ///
    /// The sample comes as its raw conversions (D1 mean, D2): [`compensate`](Self::compensate)
    /// turns them into a sample when the main loop has room for it (0.36 ms of arithmetic).
    pub fn poll(&mut self) -> Option<RawSample> {
        let mut sample = None;
        if let Some((conv, started)) = self.running {
            if started.since(clock::now()) < ms5611::CONVERSION_US {
                return None;
            }
            let mut b = [cmd::ADC_READ, 0, 0, 0];
            let raw = match spi::transaction(Device::Ms5611, &mut b) {
                Ok(()) => u32::from_be_bytes([0, b[1], b[2], b[3]]),
                Err(_) => 0,
            };
            if raw == 0 {
                self.bad_reads = self.bad_reads.saturating_add(1);
            } else {
                match conv {
                    Conversion::Temperature => {
                        if let (Some(d2), Some(d1)) = (self.d2, self.pressures.take()) {
                            sample = Some(RawSample { d1, d2 });
                        }
                        self.d2 = Some(raw);
                    }
                    Conversion::Pressure => self.pressures.add(raw),
                }
            }
        }
        let next = self.schedule.advance();
        self.running = match command(next.command()) {
            // Stamped after the command byte has gone out: the conversion starts then.
            Ok(()) => Some((next, Stamp::of(clock::now()))),
            Err(_) => None,
        };
        sample
    }

    /// The compensated sample of `raw` (first- and second-order temperature compensation).
    pub fn compensate(&self, raw: RawSample) -> BaroSample {
        let (p, t) = ms5611::compensate(&self.cal, raw.d1, raw.d2);
        ms5611::sample(p, t)
    }
}
