//! Plain value types shared by every layer: what comes into the core (sensor samples, RC),
//! what goes out (actuator commands), the clock, the flight modes and states, and the stored
//! mission item. Nothing here has behaviour beyond conversions, so `estimation`, `control`,
//! `flight`, `mission` and `gcs` may all import it without depending on each other.

pub mod actuators;
pub mod mission_item;
pub mod modes;
pub mod sensors;
pub mod states;
pub mod time;

pub use actuators::ActuatorCommands;
pub use mission_item::MissionItem;
pub use modes::FlightMode;
pub use states::{LandedState, VtolState};
pub use time::Micros;
