//! PacFlyer autopilot core.
//!
//! A `no_std`, heap-free, sans-IO state machine (in the manner of smoltcp): it owns no clock,
//! socket, UART or thread. Time comes in as an argument ([`time::Micros`] since boot), sensor
//! samples, RC input and MAVLink messages come in as values, and actuator commands and MAVLink
//! messages to send come out as values. The SITL process, the AVR firmware and the in-process
//! test harness are thin shells around it.
//!
//! Table of contents (data path first):
//! - [`types`]: the value types every layer shares: the clock ([`time`]), sensor samples
//!   ([`sensors`]), actuator commands ([`actuators`]), flight modes ([`modes`]), the mission
//!   item ([`mission_item`]) and the VTOL and landed states (re-exported at the crate root).
//! - [`params`]: the one static parameter table and the parameter store.
//! - [`storage`]: the persistence trait (file in SITL, EEPROM on the board, RAM in tests).
//! - [`math`]: small f32 vectors and quaternions.
//! - [`estimation`]: attitude, position, altitude, airspeed and sensor health from the sensors.
//! - [`control`]: the control laws: PID, hover attitude cascade, decoupling mixer, hover
//!   position control, cruise attitude, navigator (L1, TECS-like altitude/speed), transition.
//! - [`flight`]: the flight state machine (modes, arming, landed state, home), the hover and
//!   fixed-wing stacks it drives, their blend, and AUTO.
//! - [`failsafe`]: RC, GCS, position and battery failsafes as decisions the flight state
//!   machine applies.
//! - [`fence`]: the geofence: breach checks against altitude limits, the home circle and the
//!   uploaded zones, and the breach action.
//! - [`battery`]: battery monitor (consumed charge, remaining, levels).
//! - [`scheduler`]: the 100/50/10/1 Hz task table.
//! - [`autopilot`]: the top-level [`Autopilot`](autopilot::Autopilot) a shell drives.
//! - [`mavlink`]: the MAVLink message set (subset of `common`) and framing.
//! - [`gcs`]: the ground protocols (heartbeat, streams, parameters, commands, mission
//!   transfer).
//! - [`mission`]: the stored lists (mission, fence, rally points) and their validation.
//! - [`log`] (`logs` feature): onboard logs in ArduPilot's DataFlash format.
//! - [`flash`]: constants that stay in flash on the AVR (read with `lpm`); [`texts`]: the
//!   ground-visible texts kept there.
#![cfg_attr(not(feature = "std"), no_std)]
// `lpm` in flash.rs: inline assembly on AVR is still a nightly feature (the AVR build is nightly).
#![cfg_attr(target_arch = "avr", feature(asm_experimental_arch))]

pub mod autopilot;
pub mod battery;
pub mod control;
pub mod estimation;
pub mod failsafe;
pub mod fence;
pub mod flash;
pub mod flight;
pub mod gcs;
#[cfg(feature = "logs")]
pub mod log;
pub mod math;
pub mod mavlink;
pub mod mission;
pub mod outputs;
pub mod params;
pub mod scheduler;
pub mod storage;
pub mod texts;
pub mod types;

// The value types at the crate root too, so a shell writes `pacflyer_autopilot::sensors::..`.
pub use types::{actuators, mission_item, modes, sensors, time};
