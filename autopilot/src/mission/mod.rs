//! The stored mission and its ground protocol.
//!
//! - [`store`]: the mission in non-volatile storage after the parameter block, item by item.
//! - [`validate`]: which items are accepted, with `MAV_MISSION_*` results.
//! - [`transfer`]: the upload/download/clear state machine (MAVLink mission protocol).
//!
//! Item 0 is home, as on ArduPilot. The executor (flying the items) reads them through
//! [`MissionStore::read`].

pub mod store;
pub mod transfer;
pub mod validate;

pub use crate::mission_item::MissionItem;
pub use store::MissionStore;
pub use transfer::MissionTransfer;
