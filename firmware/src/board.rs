//! Every driver of the APM 2.5, started at boot and polled by the main loop: samples go to the
//! core's `handle_*` as they arrive, the outputs follow the core after each update, and a part
//! that failed its check at boot is named in a STATUSTEXT (at boot and every 30 s while
//! disarmed) besides the core's own pre-arm failure for the missing samples.

use crate::analog::Analog;
use crate::baro::{Baro, BaroError, RawSample};
use crate::compass::{Compass, CompassError};
use crate::ftext::Describe;
use crate::gps::Gps;
use crate::idle::Idle;
use crate::mpu6000::{self, MpuError};
use crate::outputs::Outputs;
use crate::shell::Core;
use crate::{clock, rc_in, spi, twi};
use avr_device::atmega2560 as pac;
use core::fmt::{self, Display, Write};
use pacflyer_autopilot::flash::Decimal;
use pacflyer_autopilot::flash_str;
use pacflyer_autopilot::gcs::text::Text;
use pacflyer_autopilot::mavlink::consts::severity;
use pacflyer_autopilot::params::ParamId as P;
use pacflyer_autopilot::scheduler::cost_us;
use pacflyer_autopilot::sensors::{AirspeedSample, BatterySample, GpsFix};
use pacflyer_autopilot::time::Micros;
use pacflyer_drivers::analog::{self as scale, Zero, ZeroCalibration};

/// A step whose update took this long defers the servos' refresh to the next step: half the
/// 10 ms period, between the fast-only steps (about 3-4 ms) and those with the outer task
/// (6-8 ms; bench.py).
const HEAVY_STEP_US: u32 = 5_000;
/// Fault texts again this often while disarmed (ArduPilot repeats pre-arm failures at 30 s).
const FAULT_TEXT_US: u64 = 30_000_000;
/// Airspeed zero: the mean of the first second of samples (10 at 10 Hz).
const ZERO_SAMPLES: u16 = 10;
/// ARSPD_TYPE for the analog sensor; BATT_MONITOR for voltage only and voltage + current.
const ARSPD_ANALOG: f32 = 2.0;
const BATT_VOLTAGE: f32 = 3.0;
const BATT_VOLTAGE_CURRENT: f32 = 4.0;

/// The peripherals the drivers own (the clock, USART0, EEPROM and watchdog are the shell's).
pub struct Peripherals {
    /// Timer2: the wake-up alarm; its absence (QEMU) also means no PWM modes (see `clock`).
    pub tc2: pac::TC2,
    pub tc3: pac::TC3,
    pub tc4: pac::TC4,
    pub tc5: pac::TC5,
    pub portb: pac::PORTB,
    pub porte: pac::PORTE,
    pub portf: pac::PORTF,
    pub portg: pac::PORTG,
    pub porth: pac::PORTH,
    pub portl: pac::PORTL,
    pub spi: pac::SPI,
    pub exint: pac::EXINT,
    pub twi: pac::TWI,
    pub usart1: pac::USART1,
    pub adc: pac::ADC,
}

pub struct Board {
    imu: Result<(), MpuError>,
    baro: Result<Baro, BaroError>,
    compass: Result<Compass, CompassError>,
    gps: Gps,
    analog: Analog,
    outputs: Outputs,
    pub idle: Idle,
    zero: ZeroCalibration,
    /// The barometer's last temperature, for the airspeed sample.
    temperature_c: f32,
    fault_text_at: Micros,
    /// The last step left the servos as they were (it was heavy).
    servos_deferred: bool,
    /// A GPS fix and a barometer sample that arrived while the loop had no room for their
    /// fusion (`Autopilot::fits`): handed to the core at the next pass with room, which the
    /// step after the next fast task leaves, or at the first pass after
    /// `scheduler::MAX_HOLD_US` (as the tasks: in the VTOL survey's transition the blended
    /// fast step left no pass with the GPS fusion's room, the fix was never fused and the
    /// estimate lost its position). A newer one replaces a held one; the hold counts from
    /// the first one held.
    held_gps: Held<GpsFix>,
    /// A fused fix's down velocity, fused apart (`Autopilot::fuse_gps_vertical`).
    held_gps_vertical: Held<()>,
    held_baro: Held<RawSample>,
    /// An airspeed and power-module reading, held the same way (0.37 ms of scaling and
    /// checks in the core).
    held_analog: Held<crate::analog::Reading>,
}

/// A sample waiting for room for its fusion, and since when one has waited.
struct Held<T> {
    item: Option<T>,
    since: Micros,
}

impl<T> Held<T> {
    const NONE: Held<T> = Held { item: None, since: Micros::ZERO };

    fn put(&mut self, now: Micros, x: T) {
        if self.item.is_none() {
            self.since = now;
        }
        self.item = Some(x);
    }

    fn is_some(&self) -> bool {
        self.item.is_some()
    }

    /// The held sample if its fusion, expected to take `cost_us`, may start at `now`
    /// (`Autopilot::may_start`: it fits, or it has waited `MAX_HOLD_US`).
    fn take_if(&mut self, core: &mut Core, now: Micros, cost_us: u32) -> Option<T> {
        if self.item.is_some() && core.may_start(self.since, now, cost_us) {
            self.item.take()
        } else {
            None
        }
    }
}

impl Board {
    /// Start every driver (the core is built already: the outputs take their pulse ranges
    /// from its parameters). The sensors are set up at the slow SPI clock, in ArduPilot's
    /// order (MPU-6000, then MS5611), then the bus goes fast and the IMU's interrupt starts.
    #[inline(never)]
    pub fn start(dp: Peripherals, core: &mut Core, now: Micros, timer1_pwm: bool) -> Board {
        let ports = (&dp.portb, &dp.porth, &dp.porte);
        let outputs = Outputs::init(&dp.tc3, &dp.tc4, ports, timer1_pwm, core.params());
        spi::init(&dp.portb, &dp.portg, &dp.portf, &dp.spi);
        let imu = mpu6000::init();
        let baro = Baro::init();
        spi::set_fast();
        if imu.is_ok() {
            mpu6000::start(&dp.exint);
        }
        twi::init(&dp.twi);
        let compass = Compass::init();
        let gps = Gps::init(&dp.usart1);
        rc_in::init(&dp.tc5, &dp.portl);
        let analog = Analog::init(&dp.adc);
        let idle = Idle::new(&dp.tc2, timer1_pwm);
        Board {
            imu,
            baro,
            compass,
            gps,
            analog,
            outputs,
            idle,
            zero: ZeroCalibration::new(),
            temperature_c: 15.0,
            fault_text_at: now,
            servos_deferred: false,
            held_gps: Held::NONE,
            held_gps_vertical: Held::NONE,
            held_baro: Held::NONE,
            held_analog: Held::NONE,
        }
    }

    /// The failed parts, each once.
    fn each_fault(&self, mut f: impl FnMut(&dyn Describe)) {
        if let Err(e) = &self.imu {
            f(e);
        }
        if let Err(e) = &self.baro {
            f(e);
        }
        if let Err(e) = &self.compass {
            f(e);
        }
    }

    /// Samples that arrived since the last pass, to the core (a GPS fix and a barometer
    /// sample only with room for their fusion, else they are held: [`Self::deliver_held`]).
    #[inline(never)]
    pub fn poll_inputs(&mut self, core: &mut Core, now: Micros) {
        if let Some(fix) = self.gps.poll(now) {
            self.held_gps.put(now, fix);
        }
        if let Some(rc) = rc_in::take() {
            core.handle_rc(now, &rc);
        }
        if let Ok(baro) = &mut self.baro {
            if let Some(raw) = baro.poll() {
                self.held_baro.put(now, raw);
            }
        }
        if let Some(r) = self.analog.poll(now) {
            self.held_analog.put(now, r);
        }
        self.deliver_held(core, now);
    }

    /// The held GPS fix (its horizontal part, then its down velocity as a piece of its own) and
    /// barometer sample, each if its fusion fits before the next fast deadline
    /// (`pacflyer_autopilot::scheduler::cost_us`), then the analog reading, then a
    /// compass reading if one is due and fits (the HMC5883L keeps its last result until read);
    /// each also after waiting `scheduler::MAX_HOLD_US` without room. The time given with each
    /// is when it is fused: the core's estimate has moved on to then.
    #[inline(never)]
    pub fn deliver_held(&mut self, core: &mut Core, now: Micros) {
        if let Some(fix) = self.held_gps.take_if(core, now, cost_us::GPS) {
            core.handle_gps(now, &fix);
            if core.gps_vertical_pending() {
                self.held_gps_vertical.put(now, ());
            }
        }
        if self.held_gps_vertical.is_some() {
            let now = clock::now();
            if self.held_gps_vertical.take_if(core, now, cost_us::GPS_VERTICAL).is_some() {
                core.fuse_gps_vertical();
            }
        }
        if let (Ok(baro), true) = (&self.baro, self.held_baro.is_some()) {
            let now = clock::now();
            if let Some(raw) = self.held_baro.take_if(core, now, cost_us::BARO) {
                let s = baro.compensate(raw);
                self.temperature_c = s.temperature_c;
                core.handle_baro(now, &s);
            }
        }
        if self.held_analog.is_some() {
            let now = clock::now();
            if let Some(r) = self.held_analog.take_if(core, now, cost_us::ANALOG) {
                self.analog_reading(core, now, r);
            }
        }
        if let Ok(compass) = &mut self.compass {
            let now = clock::now();
            // Due since `due_at`; held at most `MAX_HOLD_US` past it, as the samples above.
            let due_at = Micros(now.0.saturating_sub(u64::from(compass.overdue_us(now))));
            if compass.due(now) && core.may_start(due_at, now, cost_us::MAG) {
                if let Some(s) = compass.poll(now) {
                    core.handle_mag(now, &s);
                }
            }
        }
    }

    fn analog_reading(&mut self, core: &mut Core, now: Micros, r: crate::analog::Reading) {
        let p = core.params();
        if p.get(P::ARSPD_TYPE) == ARSPD_ANALOG {
            let v = scale::volts(r.airspeed);
            if !self.zero.done(ZERO_SAMPLES) {
                match self.zero.add(v, ZERO_SAMPLES) {
                    Zero::Pending => {}
                    Zero::Found(offset) => {
                        // Persisted like ArduPilot's calibration (EEPROM skips unchanged bytes).
                        let _ = core.set_param(P::ARSPD_OFFSET as usize, offset);
                        core.send_text_display(severity::INFO, &ZeroText(offset, true));
                    }
                    Zero::Implausible(mean) => {
                        core.send_text_display(severity::WARNING, &ZeroText(mean, false));
                    }
                }
            } else {
                let s = AirspeedSample {
                    diff_pressure_pa: scale::airspeed_pressure_pa(v, p.get(P::ARSPD_OFFSET)),
                    temperature_c: self.temperature_c,
                };
                core.handle_airspeed(now, &s);
            }
        }
        let p = core.params();
        let monitor = p.get(P::BATT_MONITOR);
        if monitor == BATT_VOLTAGE || monitor == BATT_VOLTAGE_CURRENT {
            let mut s: BatterySample = scale::battery(
                r.volt,
                r.curr,
                p.get(P::BATT_VOLT_MULT),
                p.get(P::BATT_AMP_PERVLT),
                p.get(P::BATT_AMP_OFFSET),
            );
            if monitor == BATT_VOLTAGE {
                s.current_a = None;
            }
            core.handle_battery(now, &s);
        }
    }

    /// After the core's update, which took `busy_us`: the outputs, the load, the fault texts.
    /// The servos are refreshed on every step that was not a heavy one, and at least every
    /// second step (see `Outputs::update`): so the 4-9 k cycles of their arithmetic do not
    /// add to the outer task's steps, the longest of the loop.
    #[inline(never)]
    pub fn after_update(&mut self, core: &mut Core, now: Micros, busy_us: u32) {
        let armed = core.vehicle().armed();
        let servos = busy_us < HEAVY_STEP_US || self.servos_deferred;
        self.servos_deferred = !servos;
        // Motors follow their commands while armed or in a motor test (DO_MOTOR_TEST).
        let live = core.vehicle().motors_live();
        self.outputs.update(&core.actuators(), live, core.params(), servos);
        core.set_output_pulses_us(self.outputs.pulses_us());
        if let Some(load) = self.idle.load_permille() {
            core.set_load_permille(load);
            // Once a second with the load: what the drivers dropped (README, "Error counters").
            let gps = self.gps.stats();
            core.set_error_counts([
                gps.bad_checksum,
                gps.garbage_bytes,
                rc_in::stats().rejected,
                u16::from(crate::usart0::rx_dropped()),
            ]);
        }
        if !armed && now >= self.fault_text_at {
            self.fault_text_at = Micros(now.0 + FAULT_TEXT_US);
            self.each_fault(|e| {
                let mut t = Text::from_flash(pacflyer_autopilot::texts::PREARM);
                e.describe(&mut t);
                core.send_text(severity::CRITICAL, t.as_str());
            });
        }
    }
}

/// "Airspeed zero 2.49 V" or "Airspeed zero 3.90 V implausible, kept ARSPD_OFFSET".
struct ZeroText(f32, bool);

impl Display for ZeroText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let cv = (self.0 * 100.0 + 0.5) as u32;
        let digit = |n: u32| char::from(b'0' + (n % 10) as u8);
        flash_str!("Airspeed zero ").fmt(f)?;
        Decimal(cv / 100).fmt(f)?;
        f.write_char('.')?;
        f.write_char(digit(cv / 10))?;
        f.write_char(digit(cv))?;
        flash_str!(" V").fmt(f)?;
        if !self.1 {
            flash_str!(" implausible, kept ARSPD_OFFSET").fmt(f)?;
        }
        Ok(())
    }
}
