//! Board support for the ArduPilot Mega 2.5 (ATmega2560, 16 MHz): the shell around the
//! PacFlyer autopilot core. The core owns no clock, UART, storage or sensor; this crate
//! provides them (pin map: BOARD.md). Register access lives here; the arithmetic and protocol
//! of each driver is in `pacflyer_drivers`, tested on the host.
//!
//! - [`clock`]: microseconds since boot (Timer1), and outputs 1-2 from its compare units.
//! - [`idle`]: sleeping until the next deadline; CPU load.
//! - [`critical`]: interrupt-free sections that QEMU handles right.
//! - [`usart0`], [`ring`], [`link`]: the telemetry/USB UART as the core's MAVLink link.
//! - [`eeprom`]: the 4 KB EEPROM as the core's `Storage`.
//! - [`spi`], [`mpu6000`], [`baro`]: the SPI bus, the IMU (data-ready interrupt), the MS5611.
//! - [`twi`], [`compass`]: the I2C bus and the HMC5883L.
//! - [`gps`]: the u-blox receiver on USART1.
//! - [`rc_in`]: the PPM sum on Timer5's input capture.
//! - [`outputs`]: the eight PWM outputs (Timers 1, 3, 4).
//! - [`analog`]: airspeed sensor and power module on the ADC.
//! - [`board`]: all of the above started at boot and polled by the main loop.
//! - [`shell`]: the core in a static and the main loop's calls into it.
//! - [`ftext`]: texts kept in flash.
//! - [`delay`], [`stack`], [`text`], [`watchdog`]: small helpers.
#![no_std]
#![feature(abi_avr_interrupt)]
#![feature(asm_experimental_arch)]

pub mod analog;
pub mod baro;
pub mod board;
pub mod clock;
pub mod compass;
pub mod critical;
pub mod delay;
pub mod eeprom;
pub mod ftext;
pub mod gps;
pub mod idle;
pub mod link;
pub mod mpu6000;
pub mod outputs;
pub mod rc_in;
pub mod ring;
pub mod shell;
pub mod spi;
pub mod stack;
pub mod text;
pub mod twi;
pub mod usart0;
pub mod watchdog;

/// Stop for good (an unrecoverable fault, or a test program's end): motors to minimum,
/// interrupts off, sleep. The timers keep the ESCs at minimum throttle. simavr ends the
/// simulation at a sleep with interrupts off, which the test programs use to finish.
pub fn halt() -> ! {
    avr_device::interrupt::disable();
    outputs::panic_safe();
    loop {
        avr_device::asm::sleep();
    }
}

/// One handler for every program of this crate: motors to minimum first, then "panic" on
/// USART0 if interrupts are on (the transmit ring needs them to drain), then [`halt`].
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    outputs::panic_safe();
    if avr_device::interrupt::disable_save().enabled() {
        // SAFETY: they were enabled a moment ago; the text needs them.
        unsafe { avr_device::interrupt::enable() };
        text::put("\npanic\n");
        usart0::flush();
    }
    halt()
}
