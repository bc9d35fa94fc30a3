//! The mission in non-volatile storage, read item by item (it is never held in RAM: on the
//! ATmega2560 a 100-item mission would be 3.2 KB of the 8 KB SRAM).
//!
//! Layout at `offset` (right after the parameter block, `Params::storage_size()`):
//!
//! | bytes | content |
//! |---|---|
//! | 0..2 | `b"PM"` magic |
//! | 2 | layout version (1) |
//! | 3..5 | item count, `u16` LE (item 0 = home) |
//! | 5..7 | first slot of the mission, `u16` LE |
//! | 7 | check byte: XOR of bytes 0..7 with 0xA5 |
//! | 8.. | slots of [`ITEM_BYTES`] each |
//!
//! An upload is written into slots that do not overlap the stored mission whenever both fit
//! (A/B by slot offset) and only then committed by rewriting the 8-byte header, so a failed or
//! abandoned upload leaves the old mission intact. Only when old and new together exceed the
//! capacity is the old mission invalidated first.

use crate::storage::{Storage, StorageError};
use crate::types::mission_item::MissionItem;

/// Bytes per stored item.
pub const ITEM_BYTES: usize = 32;
const HEADER_BYTES: usize = 8;
const MAGIC: [u8; 2] = *b"PM";
const LAYOUT_VERSION: u8 = 1;

/// Where a mission lives in storage and how long it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MissionStore {
    offset: usize,
    capacity: u16,
    count: u16,
    first_slot: u16,
}

/// Slots reserved for an upload in progress (see [`MissionStore::begin_write`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteSlots {
    pub first_slot: u16,
    pub count: u16,
}

/// Why an upload cannot be stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StoreError {
    /// More items than the storage holds.
    NoSpace,
    Storage(StorageError),
}

impl core::fmt::Display for StoreError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            StoreError::NoSpace => f.write_str("mission too large for storage"),
            StoreError::Storage(e) => write!(f, "mission not stored: {e}"),
        }
    }
}

impl From<StorageError> for StoreError {
    fn from(e: StorageError) -> Self {
        StoreError::Storage(e)
    }
}

impl MissionStore {
    /// Reads the header at `offset`; empty, foreign or damaged storage gives an empty mission.
    pub fn load(storage: &mut dyn Storage, offset: usize) -> MissionStore {
        let slots = storage.capacity().saturating_sub(offset + HEADER_BYTES) / ITEM_BYTES;
        let mut store = MissionStore {
            offset,
            capacity: slots.min(u16::MAX as usize) as u16,
            count: 0,
            first_slot: 0,
        };
        let mut h = [0u8; HEADER_BYTES];
        if storage.read(offset, &mut h).is_err() {
            store.capacity = 0;
            return store;
        }
        let check = h[..7].iter().fold(0xA5u8, |a, b| a ^ b);
        if h[..2] != MAGIC || h[2] != LAYOUT_VERSION || h[7] != check {
            return store;
        }
        let count = u16::from_le_bytes([h[3], h[4]]);
        let first = u16::from_le_bytes([h[5], h[6]]);
        if count as u32 + first as u32 <= store.capacity as u32 {
            store.count = count;
            store.first_slot = first;
        }
        store
    }

    /// Stored items, home (item 0) included; 0 for no mission.
    pub fn count(&self) -> u16 {
        self.count
    }

    /// Items the storage can hold.
    pub fn capacity(&self) -> u16 {
        self.capacity
    }

    /// Item `seq` (`seq < count()`); its `seq` field is set to `seq`.
    pub fn read(&self, storage: &mut dyn Storage, seq: u16) -> Result<MissionItem, StorageError> {
        if seq >= self.count {
            return Err(StorageError::OutOfRange);
        }
        self.read_slot(storage, self.first_slot + seq, seq)
    }

    fn slot_offset(&self, slot: u16) -> usize {
        self.offset + HEADER_BYTES + slot as usize * ITEM_BYTES
    }

    fn read_slot(
        &self,
        storage: &mut dyn Storage,
        slot: u16,
        seq: u16,
    ) -> Result<MissionItem, StorageError> {
        let mut b = [0u8; ITEM_BYTES];
        storage.read(self.slot_offset(slot), &mut b)?;
        Ok(decode(&b, seq))
    }

    /// Reserves `count` slots for an upload. Prefers slots that leave the stored mission
    /// readable; otherwise invalidates it (writes an empty header) and uses slot 0.
    pub fn begin_write(
        &mut self,
        storage: &mut dyn Storage,
        count: u16,
    ) -> Result<WriteSlots, StoreError> {
        if count > self.capacity {
            return Err(StoreError::NoSpace);
        }
        let (old_first, old_end) = (self.first_slot, self.first_slot + self.count);
        let first = if self.count == 0 || count <= old_first {
            0
        } else if old_end as u32 + count as u32 <= self.capacity as u32 {
            old_end
        } else {
            self.write_header(storage, 0, 0)?;
            0
        };
        Ok(WriteSlots { first_slot: first, count })
    }

    /// Writes item `seq` of an upload into its reserved slot.
    pub fn write_item(
        &self,
        storage: &mut dyn Storage,
        slots: &WriteSlots,
        seq: u16,
        item: &MissionItem,
    ) -> Result<(), StorageError> {
        if seq >= slots.count {
            return Err(StorageError::OutOfRange);
        }
        storage.write(self.slot_offset(slots.first_slot + seq), &encode(item))
    }

    /// Makes a finished upload the stored mission.
    pub fn commit(
        &mut self,
        storage: &mut dyn Storage,
        slots: WriteSlots,
    ) -> Result<(), StorageError> {
        self.write_header(storage, slots.count, slots.first_slot)?;
        storage.flush()
    }

    /// Removes the mission.
    pub fn clear(&mut self, storage: &mut dyn Storage) -> Result<(), StorageError> {
        self.write_header(storage, 0, 0)?;
        storage.flush()
    }

    fn write_header(
        &mut self,
        storage: &mut dyn Storage,
        count: u16,
        first: u16,
    ) -> Result<(), StorageError> {
        let c = count.to_le_bytes();
        let f = first.to_le_bytes();
        let mut h = [MAGIC[0], MAGIC[1], LAYOUT_VERSION, c[0], c[1], f[0], f[1], 0];
        h[7] = h[..7].iter().fold(0xA5u8, |a, b| a ^ b);
        storage.write(self.offset, &h)?;
        self.count = count;
        self.first_slot = first;
        Ok(())
    }
}

fn encode(it: &MissionItem) -> [u8; ITEM_BYTES] {
    let mut b = [0u8; ITEM_BYTES];
    b[0] = it.frame;
    b[1] = it.current as u8 | (it.autocontinue as u8) << 1;
    b[2..4].copy_from_slice(&it.command.to_le_bytes());
    for (i, p) in [it.param1, it.param2, it.param3, it.param4].iter().enumerate() {
        b[4 + 4 * i..8 + 4 * i].copy_from_slice(&p.to_le_bytes());
    }
    b[20..24].copy_from_slice(&it.x.to_le_bytes());
    b[24..28].copy_from_slice(&it.y.to_le_bytes());
    b[28..32].copy_from_slice(&it.z.to_le_bytes());
    b
}

fn decode(b: &[u8; ITEM_BYTES], seq: u16) -> MissionItem {
    let f = |i: usize| f32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    let n = |i: usize| i32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    MissionItem {
        seq,
        frame: b[0],
        command: u16::from_le_bytes([b[2], b[3]]),
        current: b[1] & 1 != 0,
        autocontinue: b[1] & 2 != 0,
        param1: f(4),
        param2: f(8),
        param3: f(12),
        param4: f(16),
        x: n(20),
        y: n(24),
        z: f(28),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::storage::RamStorage;

    fn item(seq: u16) -> MissionItem {
        MissionItem {
            seq,
            frame: 3,
            command: 16,
            current: seq == 0,
            autocontinue: true,
            param1: 1.5,
            param2: f32::NAN,
            param3: -2.0,
            param4: 0.25,
            x: 473_977_420 + seq as i32,
            y: 85_455_940,
            z: 20.0 + seq as f32,
        }
    }

    fn upload(store: &mut MissionStore, s: &mut dyn Storage, n: u16) {
        let slots = store.begin_write(s, n).unwrap();
        for i in 0..n {
            store.write_item(s, &slots, i, &item(i)).unwrap();
        }
        store.commit(s, slots).unwrap();
    }

    #[test]
    fn round_trip_survives_reload() {
        let mut s = RamStorage::<1024>::new();
        let mut store = MissionStore::load(&mut s, 100);
        assert_eq!((store.count(), store.capacity()), (0, (1024 - 108) / 32));
        upload(&mut store, &mut s, 5);
        let again = MissionStore::load(&mut s, 100);
        assert_eq!(again.count(), 5);
        for i in 0..5 {
            let got = again.read(&mut s, i).unwrap();
            let want = item(i);
            assert_eq!(got.x, want.x);
            assert!(got.param2.is_nan());
            assert_eq!((got.frame, got.command, got.current, got.z), (3, 16, i == 0, want.z));
        }
        assert!(again.read(&mut s, 5).is_err());
    }

    #[test]
    fn abandoned_upload_keeps_old_mission() {
        let mut s = RamStorage::<1024>::new();
        let mut store = MissionStore::load(&mut s, 0);
        upload(&mut store, &mut s, 4);
        let slots = store.begin_write(&mut s, 6).unwrap();
        store.write_item(&mut s, &slots, 0, &item(9)).unwrap();
        // Never committed: the old mission is intact, also after a restart.
        let reloaded = MissionStore::load(&mut s, 0);
        assert_eq!(reloaded.count(), 4);
        assert_eq!(reloaded.read(&mut s, 3).unwrap().x, item(3).x);
    }

    #[test]
    fn no_space_and_overlap() {
        let mut s = RamStorage::<{ 8 + 10 * 32 }>::new();
        let mut store = MissionStore::load(&mut s, 0);
        assert_eq!(store.capacity(), 10);
        assert_eq!(store.begin_write(&mut s, 11), Err(StoreError::NoSpace));
        upload(&mut store, &mut s, 6);
        // 6 + 6 > 10: the old mission is invalidated first.
        let slots = store.begin_write(&mut s, 6).unwrap();
        assert_eq!(store.count(), 0);
        assert_eq!(slots.first_slot, 0);
    }

    #[test]
    fn damaged_header_is_empty() {
        let mut s = RamStorage::<512>::new();
        let mut store = MissionStore::load(&mut s, 0);
        upload(&mut store, &mut s, 3);
        s.bytes[3] ^= 1;
        assert_eq!(MissionStore::load(&mut s, 0).count(), 0);
    }
}
