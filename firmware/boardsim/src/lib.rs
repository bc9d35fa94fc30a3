//! `pacflyer-boardsim`: the ArduPilot Mega 2.5 simulated around the unmodified firmware ELF.
//!
//! - [`chip`]: the ATmega2560 (simavr, through `csrc/shim.c`) and the [`chip::Peripherals`]
//!   seam;
//! - [`models`]: register-level models of the board's other chips (MPU-6000, MS5611,
//!   HMC5883L, u-blox receiver, the 32U2's PPM, PWM capture, analog sensors);
//! - [`board`]: those chips wired to the CPU as the APM 2.5 is (`firmware/BOARD.md`);
//! - [`core`]: the board as the SITL shell's core (plant lockstep, telemetry, RC, EEPROM);
//! - [`cli`]: the command line.
//!
//! Honesty rule: the firmware is byte for byte the ELF `avrdude` would flash; the simulator
//! acts only on pins, peripheral registers and buses.

pub mod board;
pub mod chip;
pub mod cli;
pub mod core;
pub mod models;
