//! PacFlyer autopilot core.
//!
//! A `no_std`, heap-free, sans-IO state machine (in the manner of smoltcp): it owns no clock,
//! socket, UART or thread. Time comes in as an argument ([`time::Micros`] since boot), sensor
//! samples, RC input and MAVLink messages come in as values, and actuator commands and MAVLink
//! messages to send come out as values. The SITL process, the AVR firmware and the in-process
//! test harness are thin shells around it.
//!
//! Table of contents (data path first):
//! - [`time`]: the core's clock type.
//! - [`sensors`]: sensor sample types handed to the core.
//! - [`actuators`]: the actuator output vector and its wire order.
//! - [`params`]: the one static parameter table and the parameter store.
//! - [`storage`]: the persistence trait (file in SITL, EEPROM on the board, RAM in tests).
//! - [`mission_item`]: one stored mission item (as `MISSION_ITEM_INT`).
//! - [`modes`]: flight modes with ArduPlane numbering.
//! - [`math`]: small f32 vectors and quaternions.
//! - [`estimation`]: attitude, position, altitude, airspeed and sensor health from the sensors.
//! - [`control`]: PID, hover attitude cascade, decoupling mixer, hover position control.
//! - [`vehicle`]: the flight state machine (modes, arming, landing, failsafes).
//! - [`scheduler`]: the 100/50/10/1 Hz task table.
//! - [`battery`]: battery monitor (consumed charge, remaining) and the low-battery failsafe.
//! - [`autopilot`]: the top-level [`Autopilot`](autopilot::Autopilot) a shell drives.
//! - `sitl` (feature `sitl`): the tokio SITL shell around the core (host only).
//! - [`mavlink`]: the MAVLink message set (subset of `common`) and framing.
//! - [`gcs`]: the ground protocols (heartbeat, streams, parameters, commands, missions).
//! - [`mission`]: the stored mission, its validation and transfer protocol.
//! - [`flash`]: constants that stay in flash on the AVR (read with `lpm`).
#![cfg_attr(not(feature = "std"), no_std)]
// `lpm` in flash.rs: inline assembly on AVR is still a nightly feature (the AVR build is nightly).
#![cfg_attr(target_arch = "avr", feature(asm_experimental_arch))]

pub mod autopilot;
pub mod battery;
pub mod control;
pub mod estimation;
pub mod failsafe;
pub mod flash;
pub mod gcs;
pub mod math;
pub mod mavlink;
pub mod mission;
pub mod params;
pub mod scheduler;
#[cfg(feature = "sitl")]
pub mod sitl;
pub mod storage;
pub mod types;
pub mod flight;

// The value types at the crate root too, so a shell writes `pacflyer_autopilot::sensors::..`.
pub use types::{actuators, mission_item, modes, sensors, time};
