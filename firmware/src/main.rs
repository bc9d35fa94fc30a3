//! PacFlyer firmware for the ArduPilot Mega 2.5: the autopilot core on the ATmega2560 with the
//! board's sensors, RC input and outputs (BOARD.md), and its MAVLink side on USART0 (57600
//! baud 8N1, [`usart0::BAUD`]).
//!
//! The main loop: samples that arrived go into the core; when the core's next deadline has
//! come, the IMU's samples since the last step, then `update(now)`, then the outputs; frames
//! the core wants to send go into the UART's transmit ring; then sleep until the next
//! deadline or interrupt.
#![no_std]
#![no_main]

use pacflyer_autopilot::time::Micros;
use pacflyer_firmware::board::{self, Board};
use pacflyer_firmware::link::UartLink;
use pacflyer_firmware::shell::{self, Core};
use pacflyer_firmware::{clock, eeprom::Eeprom, halt, idle, mpu6000, usart0, watchdog};

#[avr_device::entry]
fn main() -> ! {
    // `take` cannot fail: this is its only call.
    let Some(dp) = avr_device::atmega2560::Peripherals::take() else { halt() };
    let avr_device::atmega2560::Peripherals {
        CPU,
        WDT,
        TC1,
        USART0,
        EEPROM,
        TC2,
        TC3,
        TC4,
        TC5,
        PORTB,
        PORTE,
        PORTF,
        PORTG,
        PORTH,
        PORTL,
        SPI,
        EXINT,
        TWI,
        USART1,
        ADC,
        ..
    } = dp;
    // After a watchdog reset the watchdog stays on; a bootloader may leave it on too.
    watchdog::take_reset_flags(&CPU);
    watchdog::disable(&WDT);
    let timer1_pwm = idle::alarm_present(&TC2);
    clock::init(&TC1, if timer1_pwm { clock::Mode::Outputs } else { clock::Mode::ClockOnly });
    usart0::init(&USART0);
    // SAFETY: the drivers' statics are initialised; their handlers may run from here on.
    unsafe { avr_device::interrupt::enable() };

    // SAFETY: the only call.
    let core = unsafe { shell::start(Eeprom::new(EEPROM), clock::now()) };
    let parts = board::Peripherals {
        tc2: TC2,
        tc3: TC3,
        tc4: TC4,
        tc5: TC5,
        portb: PORTB,
        porte: PORTE,
        portf: PORTF,
        portg: PORTG,
        porth: PORTH,
        portl: PORTL,
        spi: SPI,
        exint: EXINT,
        twi: TWI,
        usart1: USART1,
        adc: ADC,
    };
    run(core, parts, timer1_pwm)
}

/// The drivers' start and the main loop. Out of line so that the link's 267-byte frame buffer
/// and the drivers' state are on the stack only from here on, not under the core's
/// construction as well (the boot's deeper stack path).
#[inline(never)]
fn run(core: &mut Core, parts: board::Peripherals, timer1_pwm: bool) -> ! {
    let mut board = Board::start(parts, core, clock::now(), timer1_pwm);
    let mut link = UartLink::new();
    let mut wake = Micros::ZERO;
    loop {
        iterate(core, &mut link, &mut board, &mut wake);
    }
}

/// One pass of the main loop: samples, received bytes, due tasks and outputs, frames to send,
/// sleep.
#[inline(never)]
///
/// `wake` is when the last pass found the core's next piece of work (`shell::wake_at`): before
/// it nothing of the core can run unless received bytes changed its plans (a command, a
/// stream rate), so a pass woken earlier (a GPS solution) leaves the core's step out.
fn iterate(core: &mut Core, link: &mut UartLink, board: &mut Board, wake: &mut Micros) {
    let now = clock::now();
    board.poll_inputs(core, now);
    let mut received = false;
    link.receive(|bytes| {
        received = true;
        shell::receive(core, now, bytes)
    });
    if received || now >= *wake {
        step(core, board, now);
    }
    link.transmit(|buf| shell::next_frame(core, buf));
    // A frame still waiting for ring space needs no wake-up of its own: the next step (at most
    // 10 ms on) refills the 64-byte ring before its 11 ms of line time run out. Held work
    // (a piece that did not fit before the next fast deadline) waits for that deadline too.
    *wake = shell::wake_at(core, clock::now());
    board.idle.sleep_until(*wake);
}

/// A deadline of the core has come: the IMU's samples since the last step and the fast task
/// with the outputs, then the pieces of work that fit before the next fast deadline in order
/// of their worth to the flight (the other tasks, the held GPS and barometer samples, the
/// ground side; frames follow in `iterate`). Out of line so that its locals are not on the
/// stack under the receive path.
#[inline(never)]
fn step(core: &mut Core, board: &mut Board, now: Micros) {
    if let Some(imu) = mpu6000::take() {
        core.handle_imu(now, &imu);
    }
    if shell::fast(core, now) {
        let busy_us = clock::Stamp::of(now).since(clock::now());
        board.after_update(core, now, busy_us);
    }
    shell::rest(core);
    board.deliver_held(core, clock::now());
    shell::ground(core);
}
