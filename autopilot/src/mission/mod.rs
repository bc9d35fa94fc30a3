//! The stored mission: where it lives and which items are accepted. The ground side uploads
//! and downloads it (`gcs::mission_transfer`), AUTO flies it (`flight::auto`); both borrow it
//! from the [`Autopilot`](crate::autopilot::Autopilot), which owns the store.
//!
//! - [`store`]: the mission in non-volatile storage after the parameter block, item by item.
//! - [`validate`]: which items are accepted, with `MAV_MISSION_*` results.
//!
//! Item 0 is home, as on ArduPilot.

pub mod store;
pub mod validate;

pub use crate::types::mission_item::MissionItem;
pub use store::MissionStore;

use crate::storage::Storage;

/// Where AUTO reads mission items from (the stored mission, or a fixed list in tests).
pub trait MissionSource {
    /// Items including home (item 0); 0 or 1: no mission.
    fn count(&self) -> u16;
    /// Item `seq`, `None` when unreadable.
    fn item(&mut self, seq: u16) -> Option<MissionItem>;
}

/// The stored mission lent out for one call: the store and the storage it lives in.
pub struct Mission<'a> {
    pub store: &'a mut MissionStore,
    pub storage: &'a mut dyn Storage,
}

impl MissionSource for Mission<'_> {
    fn count(&self) -> u16 {
        self.store.count()
    }
    fn item(&mut self, seq: u16) -> Option<MissionItem> {
        self.store.read(self.storage, seq).ok()
    }
}
