//! The eight PWM outputs (channel map and pulse scaling: `pacflyer_autopilot::outputs`, BOARD.md).
//!
//! - OUT1, OUT2: Timer1's compare units B and A in fast PWM mode 14 with TOP = 39999 (Timer1
//!   is also the clock, see `clock`): 50 Hz. None where Timer1 cannot run PWM (QEMU).
//! - OUT3-5 (motors): Timer4 fast PWM mode 14, TOP = ICR4 = 4081: 490 Hz, ArduPilot's ESC rate
//!   on the APM2 (2 MHz / 490).
//! - OUT6-8 (servos): Timer3 fast PWM mode 14, TOP = ICR3 = 39999: 50 Hz.
//!
//! [`Outputs::init`] runs first at boot: the compare registers get the safe pulses (motors at
//! Q_M_PWM_MIN, servos at trim) before the pins become outputs, so an ESC never sees anything
//! but minimum throttle until the core commands otherwise. After a watchdog reset the pins are
//! inputs (no pulses) until this runs again. [`panic_safe`] puts the motors at minimum before
//! the firmware halts; the timers keep the pulses going with interrupts off.

use crate::clock::{WGM_MODE14_A, WGM_MODE14_B};
use avr_device::atmega2560::{PORTB, PORTE, PORTH, TC1, TC3, TC4};
use core::sync::atomic::{AtomicU16, Ordering};
use pacflyer_autopilot::actuators::ActuatorCommands;
use pacflyer_autopilot::outputs::{self as pwm, Ranges};
use pacflyer_autopilot::params::Params;

/// 2 MHz / 490 Hz (ArduPilot's `_timer_period(490)`).
const ESC_TOP: u16 = 4081;
const SERVO_TOP: u16 = 39_999;

/// Q_M_PWM_MIN in timer ticks, for the panic handler.
static MOTOR_MIN_TICKS: AtomicU16 = AtomicU16::new(2000);

/// Timer compare ticks (0.5 us) for a pulse width in us.
fn ticks(us: u16) -> u16 {
    us * 2
}

/// The outputs' pulse ranges, kept from the parameters they were made of: working them out
/// (16 values, each a float-to-integer conversion) took more time than the pulses themselves.
pub struct Outputs {
    ranges: Ranges,
    /// `Params::revision` the ranges were made at.
    revision: u16,
    /// The command (bit pattern) each output's `pulses_us` were computed from, `None` until
    /// computed, and the arming state the motors' were. The loop calls `update` after every
    /// core step, most of which leave the commands as they were (disarmed: always), and in
    /// the hover a fast step moves the three motors and the rear tilt but not the other four
    /// servos: each pulse is recomputed only when its own command changed. The registers are
    /// still written on every call, as before the cache: QEMU's Timer1 in normal mode (the
    /// clock) stopped delivering its overflow interrupt, and so froze the clock, once
    /// OCR1A/OCR1B were no longer written.
    held: [Option<u32>; 8],
    held_armed: bool,
    pulses_us: [u16; 8],
}

fn write(p: [u16; 8]) {
    write_ticks(p.map(ticks));
}

type Timers = (
    &'static avr_device::atmega2560::tc1::RegisterBlock,
    &'static avr_device::atmega2560::tc3::RegisterBlock,
    &'static avr_device::atmega2560::tc4::RegisterBlock,
);

fn timers() -> Timers {
    // SAFETY: the compare registers of Timers 1, 3 and 4 belong to this module; only the main
    // loop (and the panic handler, which never returns) writes them. Nothing else of Timer1
    // (the clock) is touched, and no interrupt handler uses a 16-bit register of it.
    unsafe { (&*TC1::ptr(), &*TC3::ptr(), &*TC4::ptr()) }
}

/// OUT1 (OCR1B) and OUT2 (OCR1A) with interrupts off: handlers read TCNT1, which would
/// change Timer1's shared TEMP register between the two byte writes (see `clock::count`).
fn write_timer1(tc1: &avr_device::atmega2560::tc1::RegisterBlock, out1: u16, out2: u16) {
    crate::critical::free(|_| {
        tc1.ocr1b().write(|w| unsafe { w.bits(out1) });
        tc1.ocr1a().write(|w| unsafe { w.bits(out2) });
    });
}

fn write_ticks(t: [u16; 8]) {
    let (tc1, tc3, tc4) = timers();
    write_timer1(tc1, t[0], t[1]);
    tc4.ocr4c().write(|w| unsafe { w.bits(t[2]) });
    tc4.ocr4b().write(|w| unsafe { w.bits(t[3]) });
    tc4.ocr4a().write(|w| unsafe { w.bits(t[4]) });
    tc3.ocr3c().write(|w| unsafe { w.bits(t[5]) });
    tc3.ocr3b().write(|w| unsafe { w.bits(t[6]) });
    tc3.ocr3a().write(|w| unsafe { w.bits(t[7]) });
}

impl Outputs {
    /// Start the timers with the safe pulses, then turn the pins into outputs (OUT1 and OUT2
    /// only if `timer1_pwm`: Timer1 runs `clock::Mode::Outputs`).
    pub fn init(
        tc3: &TC3,
        tc4: &TC4,
        ports: (&PORTB, &PORTH, &PORTE),
        timer1_pwm: bool,
        p: &Params,
    ) -> Outputs {
        let (portb, porth, porte) = ports;
        let r = Ranges::from_params(p);
        MOTOR_MIN_TICKS.store(
            ticks(r.motor_min_us.clamp(pwm::PULSE_MIN_US, pwm::PULSE_MAX_US)),
            Ordering::Relaxed,
        );
        tc4.icr4().write(|w| unsafe { w.bits(ESC_TOP) });
        tc3.icr3().write(|w| unsafe { w.bits(SERVO_TOP) });
        write(pwm::safe_pulses_us(&r));
        // Fast PWM mode 14 (TOP = ICR), clk/8; all three channels clear on match, set at
        // BOTTOM.
        tc4.tccr4a().write(|w| {
            let w = w.com4a().match_clear().com4b().match_clear().com4c().match_clear();
            w.wgm4().set(WGM_MODE14_A)
        });
        tc4.tccr4b().write(|w| w.wgm4().set(WGM_MODE14_B).cs4().prescale_8());
        tc3.tccr3a().write(|w| {
            let w = w.com3a().match_clear().com3b().match_clear().com3c().match_clear();
            w.wgm3().set(WGM_MODE14_A)
        });
        tc3.tccr3b().write(|w| w.wgm3().set(WGM_MODE14_B).cs3().prescale_8());
        // Pins low, then outputs: OUT1 PB6, OUT2 PB5; OUT3-5 PH5, PH4, PH3; OUT6-8 PE5, PE4,
        // PE3.
        if timer1_pwm {
            portb.portb().modify(|_, w| w.pb6().clear_bit().pb5().clear_bit());
        }
        porth.porth().modify(|_, w| w.ph5().clear_bit().ph4().clear_bit().ph3().clear_bit());
        porte.porte().modify(|_, w| w.pe5().clear_bit().pe4().clear_bit().pe3().clear_bit());
        if timer1_pwm {
            portb.ddrb().modify(|_, w| w.pb6().set_bit().pb5().set_bit());
        }
        porth.ddrh().modify(|_, w| w.ph5().set_bit().ph4().set_bit().ph3().set_bit());
        porte.ddre().modify(|_, w| w.pe5().set_bit().pe4().set_bit().pe3().set_bit());
        Outputs::new(p)
    }

    /// The ranges of `p`, without touching the timers (the benchmark's outputs).
    pub fn new(p: &Params) -> Outputs {
        Outputs {
            ranges: Ranges::from_params(p),
            revision: p.revision(),
            held: [None; 8],
            held_armed: false,
            pulses_us: [0; 8],
        }
    }

    /// The core's commands to the pulses (motors at minimum unless `armed`): the motors
    /// always, the servos if `servos`, each output only when its own command changed. The
    /// ESCs take a new pulse every 2 ms, so the motors follow every fast-loop step; a servo frame is 20 or 32.8 ms, so the caller may refresh
    /// the servos on every second step only (the pulse arithmetic costs about 1 000 cycles an
    /// output and the ranges from the parameters 4 000, measured by bench.py).
    pub fn update(&mut self, cmd: &ActuatorCommands, armed: bool, p: &Params, servos: bool) {
        if p.revision() != self.revision {
            self.ranges = Ranges::from_params(p);
            self.revision = p.revision();
            let min_us = self.ranges.motor_min_us.clamp(pwm::PULSE_MIN_US, pwm::PULSE_MAX_US);
            MOTOR_MIN_TICKS.store(ticks(min_us), Ordering::Relaxed);
            self.held = [None; 8];
        }
        let arming_changed = self.held_armed != armed;
        self.held_armed = armed;
        for (i, out) in pwm::OUTPUTS.iter().enumerate() {
            let motor = pwm::MOTOR_OUTPUTS.contains(&i);
            let bits = cmd.0[out.actuator].to_bits();
            if (motor || servos) && (self.held[i] != Some(bits) || (motor && arming_changed)) {
                self.pulses_us[i] = pwm::pulse_us(i, cmd, armed, &self.ranges);
                self.held[i] = Some(bits);
            }
        }
        let k = self.pulses_us.map(ticks);
        let (tc1, tc3, tc4) = timers();
        tc4.ocr4c().write(|w| unsafe { w.bits(k[2]) });
        tc4.ocr4b().write(|w| unsafe { w.bits(k[3]) });
        tc4.ocr4a().write(|w| unsafe { w.bits(k[4]) });
        if servos {
            write_timer1(tc1, k[0], k[1]);
            tc3.ocr3c().write(|w| unsafe { w.bits(k[5]) });
            tc3.ocr3b().write(|w| unsafe { w.bits(k[6]) });
            tc3.ocr3a().write(|w| unsafe { w.bits(k[7]) });
        }
    }

    /// The pulses OUT1-8 carry now, us (SERVO_OUTPUT_RAW).
    pub fn pulses_us(&self) -> [u16; 8] {
        self.pulses_us
    }
}

/// Motors to minimum throttle; for the panic handler (interrupts are off, nothing returns).
pub fn panic_safe() {
    let t = MOTOR_MIN_TICKS.load(Ordering::Relaxed);
    // SAFETY: the firmware is stopping; nothing else writes these registers any more.
    let tc4 = unsafe { &*TC4::ptr() };
    tc4.ocr4a().write(|w| unsafe { w.bits(t) });
    tc4.ocr4b().write(|w| unsafe { w.bits(t) });
    tc4.ocr4c().write(|w| unsafe { w.bits(t) });
}
