//! The APM 2.5 around the CPU: its chips ([`crate::models`]) wired to the ATmega2560's pins,
//! buses and UARTs as [`wiring`] says, fed with the plant's sensor values.

pub mod wiring;

use std::collections::VecDeque;

use pacflyer_autopilot::actuators::{ActuatorCommands, CHANNELS};
use pacflyer_autopilot::sensors::{BatterySample, GpsFix};
use pacflyer_sitl::hil::SensorSet;

use crate::chip::{twi_cond, Chip, Peripherals, TwiEvent, TwiReply, CYCLES_PER_US};
use crate::models::analog;
use crate::models::hmc5883l::Hmc5883l;
use crate::models::mpu6000::{Motion, Mpu6000, INT_PULSE_US};
use crate::models::ms5611::{Ms5611, EXAMPLE_COEFFS};
use crate::models::ppm;
use crate::models::pwm::PulseCapture;
use crate::models::ublox::Receiver;
use wiring::*;

const T_MPU_SAMPLE: usize = 0;
const T_MPU_PULSE: usize = 1;
const T_MAG: usize = 2;
const T_PPM: usize = 3;
const T_UART_PUMP: usize = 4;

/// Pin watch ids: outputs are 0..8, then the chip selects.
const PIN_MPU_CS: u32 = 100;
const PIN_BARO_CS: u32 = 101;

/// The UARTs' input queues are topped up this often.
const UART_PUMP_US: u64 = 1_000;
/// Asleep or idle chips are looked at again this often.
const IDLE_POLL_US: u64 = 10_000;
/// Bytes queued for a UART whose receiver takes none (not enabled yet): beyond this the
/// oldest are lost, as on a wire nobody listens to.
const UART_QUEUE_MAX: usize = 4096;
/// A baud mismatch beyond this fraction garbles every byte (UART framing tolerates ~2-3 %).
const BAUD_TOLERANCE: f64 = 0.03;

/// Counters for the log and the tests.
#[derive(Clone, Copy, Debug, Default)]
pub struct BoardStats {
    pub spi_bytes: u64,
    pub spi_unselected: u64,
    pub spi_both_selected: u64,
    pub twi_events: u64,
    pub ppm_frames: u64,
    pub gps_bytes_garbled: u64,
    pub uart_bytes_lost: u64,
}

pub struct Board {
    pub mpu: Mpu6000,
    pub baro: Ms5611,
    pub mag: Hmc5883l,
    pub gps: Receiver,
    mpu_cs_low: bool,
    baro_cs_low: bool,
    mpu_int_level: bool,
    mag_addressed: bool,
    outputs: [PulseCapture; CHANNELS],
    held: ActuatorCommands,
    /// RC channels the 32U2 is sending (`None`: no receiver signal, PPM stopped).
    rc_channels: Option<[u16; ppm::CHANNELS]>,
    ppm_edges: Vec<(u32, bool)>,
    ppm_next: usize,
    ppm_frame_start: u64,
    /// Bytes the firmware sent on USART0 (telemetry), not yet taken.
    pub telemetry_out: Vec<u8>,
    telemetry_in: VecDeque<u8>,
    gps_tx: VecDeque<u8>,
    pub stats: BoardStats,
}

impl Default for Board {
    fn default() -> Self {
        Self::new()
    }
}

impl Board {
    pub fn new() -> Self {
        Self {
            mpu: Mpu6000::new(),
            baro: Ms5611::new(EXAMPLE_COEFFS),
            mag: Hmc5883l::new(),
            gps: Receiver::new(),
            mpu_cs_low: false,
            baro_cs_low: false,
            mpu_int_level: false,
            mag_addressed: false,
            outputs: [PulseCapture::default(); CHANNELS],
            held: ActuatorCommands::SAFE,
            rc_channels: None,
            ppm_edges: Vec::new(),
            ppm_next: 0,
            ppm_frame_start: 0,
            telemetry_out: Vec::new(),
            telemetry_in: VecDeque::new(),
            gps_tx: VecDeque::new(),
            stats: BoardStats::default(),
        }
    }

    /// Connect the board to the CPU (before the firmware runs).
    pub fn attach(&mut self, chip: &Chip) {
        for (i, (pin, unit, _, _)) in OUTPUTS.iter().enumerate() {
            chip.watch_output((pin.0, pin.1), *unit, i as u32);
        }
        chip.watch_pin(MPU_CS.0, MPU_CS.1, PIN_MPU_CS);
        chip.watch_pin(BARO_CS.0, BARO_CS.1, PIN_BARO_CS);
        // The chips' reset levels on the lines they drive.
        chip.drive_pin(MPU_INT.0, MPU_INT.1, self.mpu.int_pin());
        self.mpu_int_level = self.mpu.int_pin();
        chip.drive_pin(PPM_IN.0, PPM_IN.1, false);
        self.set_battery(chip, &BatterySample::default());
        chip.adc_in(ADC_AIRSPEED, analog::millivolts(analog::mpxv7002_volts(0.0)));
        chip.schedule(T_MPU_SAMPLE, IDLE_POLL_US * CYCLES_PER_US);
        chip.schedule(T_MAG, IDLE_POLL_US * CYCLES_PER_US);
        chip.schedule(T_PPM, IDLE_POLL_US * CYCLES_PER_US);
        chip.schedule(T_UART_PUMP, UART_PUMP_US * CYCLES_PER_US);
    }

    /// One plant step's sensor readings, in body axes, onto the chips.
    pub fn set_sensors(&mut self, chip: &Chip, s: &SensorSet) {
        let temp_c = s.baro.map_or(25.0, |b| b.temperature_c as f64);
        if let Some(imu) = &s.imu {
            self.mpu.set_motion(Motion {
                accel_m_s2: body_to_mpu(imu.accel_m_s2.map(f64::from)),
                gyro_rad_s: body_to_mpu(imu.gyro_rad_s.map(f64::from)),
                temp_c,
            });
        }
        if let Some(b) = &s.baro {
            self.baro.set_environment(b.pressure_pa as f64, b.temperature_c as f64);
        }
        if let Some(m) = &s.mag {
            self.mag.set_field(body_to_hmc(m.field_gauss.map(f64::from)));
        }
        if let Some(a) = &s.airspeed {
            let v = analog::mpxv7002_volts(a.diff_pressure_pa as f64);
            chip.adc_in(ADC_AIRSPEED, analog::millivolts(v));
        }
    }

    pub fn set_battery(&mut self, chip: &Chip, b: &BatterySample) {
        let (v, i) =
            analog::power_module_volts(b.voltage_v as f64, b.current_a.unwrap_or(0.0) as f64);
        chip.adc_in(ADC_BATTERY_VOLTAGE, analog::millivolts(v));
        chip.adc_in(ADC_BATTERY_CURRENT, analog::millivolts(i));
    }

    /// A navigation solution: the receiver starts sending it.
    pub fn gps_solution(&mut self, t_us: u64, fix: &GpsFix) {
        self.gps.solution(t_us, fix);
        let out = self.gps.take_output();
        queue(&mut self.gps_tx, &out, &mut self.stats.uart_bytes_lost);
    }

    /// Bytes that are no UBX frame on the GPS line (NMEA text, noise), sent after whatever
    /// the receiver has queued.
    pub fn gps_line_noise(&mut self, bytes: &[u8]) {
        queue(&mut self.gps_tx, bytes, &mut self.stats.uart_bytes_lost);
    }

    /// Bytes from a ground station for USART0.
    pub fn telemetry_in(&mut self, bytes: &[u8]) {
        queue(&mut self.telemetry_in, bytes, &mut self.stats.uart_bytes_lost);
    }

    /// The RC receiver's channels (`None`: signal lost, the 32U2 stops the PPM stream).
    pub fn set_rc(&mut self, channels: Option<[u16; ppm::CHANNELS]>) {
        self.rc_channels = channels;
    }

    /// Commands as the servos and ESCs follow the pulses measured at `now_cycle`.
    pub fn actuators(&mut self, now_cycle: u64) -> ActuatorCommands {
        let mut c = ActuatorCommands::SAFE;
        for (i, (_, _, act, rig)) in OUTPUTS.iter().enumerate() {
            let w = self.outputs[i].width_us(now_cycle, CYCLES_PER_US);
            c.0[*act] = rig.command(w, self.held.0[*act]);
        }
        self.held = c;
        c
    }

    /// Last pulse widths per output OUT1..OUT8 (us; `None`: no signal).
    pub fn pulse_widths(&self, now_cycle: u64) -> [Option<f64>; CHANNELS] {
        std::array::from_fn(|i| self.outputs[i].width_us(now_cycle, CYCLES_PER_US))
    }

    /// Time between the last two rising edges per output OUT1..OUT8 (us; `None`: fewer than
    /// two pulses yet): the frame rate a servo or ESC is given.
    pub fn frame_periods_us(&self) -> [Option<f64>; CHANNELS] {
        std::array::from_fn(|i| {
            self.outputs[i].period_cycles.map(|c| c as f64 / CYCLES_PER_US as f64)
        })
    }

    fn drive_mpu_int(&mut self, chip: &Chip) {
        let level = self.mpu.int_pin();
        if level != self.mpu_int_level {
            self.mpu_int_level = level;
            chip.drive_pin(MPU_INT.0, MPU_INT.1, level);
        }
    }

    fn pump_uarts(&mut self, chip: &Chip) {
        push_queue(chip, TELEMETRY_UART, &mut self.telemetry_in);
        if self.gps_tx.is_empty() {
            return;
        }
        // Both ends must agree on the baud, or every byte arrives as a framing error.
        let matched = chip
            .uart_baud(GPS_UART)
            .is_some_and(|b| (b / self.gps.baud as f64 - 1.0).abs() <= BAUD_TOLERANCE);
        if !matched {
            let n = self.gps_tx.len().min(8);
            let garbled: Vec<u8> =
                self.gps_tx.drain(..n).map(|b| b.rotate_left(3) | 0x80).collect();
            let taken = chip.uart_push(GPS_UART, &garbled);
            self.stats.gps_bytes_garbled += taken as u64;
            return;
        }
        push_queue(chip, GPS_UART, &mut self.gps_tx);
    }

    fn ppm_tick(&mut self, chip: &Chip, cycle: u64) -> u64 {
        if self.ppm_next >= self.ppm_edges.len() {
            // Frame boundary: start the next frame, or stay low without a receiver signal.
            let Some(ch) = self.rc_channels else {
                self.ppm_edges.clear();
                self.ppm_next = 0;
                return cycle + IDLE_POLL_US * CYCLES_PER_US;
            };
            self.ppm_edges = ppm::frame_edges(&ch);
            self.ppm_edges.push((ppm::frame_period_us(&ch), false));
            self.ppm_next = 0;
            self.ppm_frame_start = cycle;
            self.stats.ppm_frames += 1;
        }
        let (_, level) = self.ppm_edges[self.ppm_next];
        chip.drive_pin(PPM_IN.0, PPM_IN.1, level);
        self.ppm_next += 1;
        match self.ppm_edges.get(self.ppm_next) {
            Some(&(t, _)) => self.ppm_frame_start + t as u64 * CYCLES_PER_US,
            None => cycle + 1,
        }
    }
}

fn queue(q: &mut VecDeque<u8>, bytes: &[u8], lost: &mut u64) {
    q.extend(bytes);
    if q.len() > UART_QUEUE_MAX {
        let n = q.len() - UART_QUEUE_MAX;
        q.drain(..n);
        *lost += n as u64;
    }
}

fn push_queue(chip: &Chip, uart: u8, q: &mut VecDeque<u8>) {
    while !q.is_empty() {
        let (a, _) = q.as_slices();
        let len = a.len();
        let n = chip.uart_push(uart, a);
        q.drain(..n);
        if n < len {
            break;
        }
    }
}

impl Peripherals for Board {
    fn spi_exchange(&mut self, chip: &Chip, mosi: u8) -> u8 {
        self.stats.spi_bytes += 1;
        match (self.mpu_cs_low, self.baro_cs_low) {
            (true, false) => {
                let m = self.mpu.exchange(mosi);
                self.drive_mpu_int(chip);
                m
            }
            (false, true) => self.baro.exchange(chip.micros(), mosi),
            (false, false) => {
                self.stats.spi_unselected += 1;
                0xFF
            }
            (true, true) => {
                // Two slaves drive MISO at once: the result is their AND (open lines pull up).
                self.stats.spi_both_selected += 1;
                self.mpu.exchange(mosi) & self.baro.exchange(chip.micros(), mosi)
            }
        }
    }

    fn twi_event(&mut self, _chip: &Chip, ev: TwiEvent) -> TwiReply {
        self.stats.twi_events += 1;
        if ev.cond & twi_cond::STOP != 0 {
            if self.mag_addressed {
                self.mag.stop();
            }
            self.mag_addressed = false;
        }
        if ev.cond & twi_cond::START != 0 {
            self.mag_addressed = ev.addr >> 1 == MAG_TWI_ADDRESS;
            if !self.mag_addressed {
                return TwiReply::None;
            }
            self.mag.start();
            return TwiReply::Ack;
        }
        if !self.mag_addressed {
            return TwiReply::None;
        }
        if ev.cond & twi_cond::WRITE != 0 {
            return if self.mag.write(ev.data) { TwiReply::Ack } else { TwiReply::None };
        }
        if ev.cond & twi_cond::READ != 0 {
            return TwiReply::Data(self.mag.read());
        }
        TwiReply::None
    }

    fn uart_out(&mut self, _chip: &Chip, uart: u8, byte: u8) {
        match uart {
            TELEMETRY_UART => self.telemetry_out.push(byte),
            GPS_UART => self.gps.receive(byte),
            _ => {}
        }
    }

    fn pin(&mut self, chip: &Chip, id: u32, level: bool) {
        match id {
            PIN_MPU_CS => self.mpu.select(!level),
            PIN_BARO_CS => self.baro.select(!level),
            i if (i as usize) < CHANNELS => self.outputs[i as usize].edge(chip.cycle(), level),
            _ => {}
        }
        self.mpu_cs_low = id_level(id, PIN_MPU_CS, level, self.mpu_cs_low);
        self.baro_cs_low = id_level(id, PIN_BARO_CS, level, self.baro_cs_low);
    }

    fn timer(&mut self, chip: &Chip, id: usize, cycle: u64) -> Option<u64> {
        let us = |t: f64| (t * CYCLES_PER_US as f64).round() as u64;
        match id {
            T_MPU_SAMPLE => {
                let Some(period) = self.mpu.sample_period_us() else {
                    return Some(cycle + IDLE_POLL_US * CYCLES_PER_US);
                };
                self.mpu.sample();
                self.drive_mpu_int(chip);
                if !self.mpu.int_latched() {
                    chip.schedule(T_MPU_PULSE, INT_PULSE_US * CYCLES_PER_US);
                }
                Some(cycle + us(period))
            }
            T_MPU_PULSE => {
                self.mpu.end_int_pulse();
                self.drive_mpu_int(chip);
                None
            }
            T_MAG => match self.mag.measurement_interval_us() {
                Some(dt) => {
                    self.mag.measure();
                    Some(cycle + dt * CYCLES_PER_US)
                }
                None => Some(cycle + IDLE_POLL_US * CYCLES_PER_US),
            },
            T_PPM => Some(self.ppm_tick(chip, cycle)),
            T_UART_PUMP => {
                self.pump_uarts(chip);
                Some(cycle + UART_PUMP_US * CYCLES_PER_US)
            }
            _ => None,
        }
    }
}

/// A chip select's "low" state after pin `id` changed to `level`.
fn id_level(id: u32, which: u32, level: bool, was_low: bool) -> bool {
    if id == which {
        !level
    } else {
        was_low
    }
}
