//! The ADC: airspeed sensor on ADC0 (PF0), power module current on ADC12 (PK4) and voltage on
//! ADC13 (PK5), AVcc reference, 125 kHz ADC clock (104 us per conversion). One conversion at
//! a time, started and collected by the main loop without waiting; a set of three every
//! 100 ms. Scaling: `pacflyer_drivers::analog` with the ARSPD_* / BATT_* parameters.

use crate::clock::Stamp;
use avr_device::atmega2560::ADC;
use pacflyer_autopilot::time::Micros;

/// The channels in conversion order: airspeed, battery voltage, battery current.
pub const CHANNELS: [u8; 3] = [0, 13, 12];
const PERIOD_US: u32 = 100_000;
/// A conversion that has not finished after this is taken as no ADC (QEMU has none).
const TIMEOUT_US: u32 = 2_000;

/// Counts (0..1023) of the three channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reading {
    pub airspeed: u16,
    pub volt: u16,
    pub curr: u16,
}

pub struct Analog {
    next_set_at: Stamp,
    /// Index into `CHANNELS` of the conversion running, and when it started.
    running: Option<(u8, Stamp)>,
    counts: [u16; 3],
    /// The ADC did not answer: no readings.
    pub absent: bool,
}

fn adc() -> &'static avr_device::atmega2560::adc::RegisterBlock {
    // SAFETY: the ADC belongs to this module; only the main loop uses it.
    unsafe { &*ADC::ptr() }
}

impl Analog {
    pub fn init(adc: &ADC) -> Analog {
        // Digital input buffers off on the analog pins (less noise, less current).
        adc.didr0().write(|w| w.adc0d().set_bit());
        adc.didr2().write(|w| w.adc12d().set_bit().adc13d().set_bit());
        // clk/128: 125 kHz, within the 50-200 kHz the datasheet asks for 10 bits.
        adc.adcsra().write(|w| w.aden().set_bit().adps().prescaler_128());
        let absent = adc.adcsra().read().aden().bit_is_clear();
        Analog { next_set_at: Stamp::of(Micros(0)), running: None, counts: [0; 3], absent }
    }

    fn start(&mut self, i: u8, now: Micros) {
        let ch = CHANNELS[usize::from(i)];
        let a = adc();
        // AVCC reference; channels 8-15 are MUX5:0 = 1_0xxx.
        a.admux().write(|w| w.refs().avcc().mux().set(ch & 0x07));
        a.adcsrb().write(|w| w.mux5().bit(ch >= 8));
        a.adcsra().write(|w| w.aden().set_bit().adsc().set_bit().adps().prescaler_128());
        self.running = Some((i, Stamp::of(now)));
    }

    /// Collect a finished conversion, start the next; the set of counts when complete.
    pub fn poll(&mut self, now: Micros) -> Option<Reading> {
        if self.absent {
            return None;
        }
        match self.running {
            None => {
                if self.next_set_at.reached(now) {
                    self.next_set_at = Stamp::after(now, PERIOD_US);
                    self.start(0, now);
                }
                None
            }
            Some((i, started)) => {
                if adc().adcsra().read().adsc().bit_is_set() {
                    if started.since(now) > TIMEOUT_US {
                        self.absent = true;
                        self.running = None;
                    }
                    return None;
                }
                self.counts[usize::from(i)] = adc().adc().read().bits() & 0x3FF;
                if usize::from(i) + 1 < CHANNELS.len() {
                    self.start(i + 1, now);
                    return None;
                }
                self.running = None;
                let [airspeed, volt, curr] = self.counts;
                Some(Reading { airspeed, volt, curr })
            }
        }
    }
}
