//! The pure half of the APM 2.5 board drivers: everything that is arithmetic or protocol, none
//! of it touching a register, so that `cargo test -p pacflyer-drivers` checks it on the host.
//! The firmware (`firmware/src/`) keeps only the register access and calls in here.
//!
//! Why a crate of its own and not the core: these are facts of this board's parts (an
//! MS5611's PROM, a u-blox's frames, the 32U2's PPM stream, the servo rail), not of the
//! autopilot; SITL and the in-process harness never see them. The output channel map and the
//! pulse widths are the exception: they live in the core (`pacflyer_autopilot::outputs`),
//! because the ground station's SERVO_OUTPUT_RAW shows OUT1-8 from every shell. They produce the core's sample
//! types ([`pacflyer_autopilot::sensors`]), so the core stays the only place that decides what
//! a sample means.
//!
//! - [`ubx`]: u-blox binary frames, streaming decode of the navigation messages, the
//!   receiver configuration sent at boot.
//! - [`ms5611`]: PROM CRC-4 and the datasheet's first- and second-order compensation.
//! - [`ppm`]: PPM-sum frame decoding with per-frame checks.
//! - [`mpu6000`], [`hmc5883`]: raw registers to body-frame SI samples.
//! - [`analog`]: ADC counts to airspeed pressure and battery voltage/current.
//! - [`load`]: CPU load from idle time.
#![no_std]

pub mod analog;
pub mod hmc5883;
pub mod load;
pub mod mpu6000;
pub mod ms5611;
pub mod ppm;
pub mod ubx;
