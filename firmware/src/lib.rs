//! Board support for the ArduPilot Mega 2.5 (ATmega2560, 16 MHz): the shell around the
//! PacFlyer autopilot core. The core owns no clock, UART or storage; this crate provides them.
//!
//! - [`clock`]: microseconds since boot (Timer1).
//! - [`critical`]: interrupt-free sections that QEMU handles right.
//! - [`usart0`]: the telemetry/USB UART with interrupt-driven rings.
//! - [`ring`]: the interrupt-safe byte ring the UART uses.
//! - [`link`]: USART0 as the core's MAVLink link (frame-at-a-time transmit).
//! - [`eeprom`]: the 4 KB EEPROM as the core's `Storage`.
//! - [`shell`]: the core in a static and the main loop's calls into it.
//! - [`stack`]: stack high-water mark (paint at boot, measure later).
//! - [`text`]: decimal text output for reports.
//! - [`watchdog`]: off at boot; deliberate reset for tests.
#![no_std]
#![feature(abi_avr_interrupt)]

pub mod clock;
pub mod critical;
pub mod eeprom;
pub mod link;
pub mod ring;
pub mod shell;
pub mod stack;
pub mod text;
pub mod usart0;
pub mod watchdog;
