//! The board's chips other than the CPU, each a register-level model without I/O.

pub mod analog;
pub mod hmc5883l;
pub mod mpu6000;
pub mod ms5611;
pub mod ppm;
pub mod pwm;
pub mod ublox;
