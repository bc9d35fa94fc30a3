//! The one static parameter table: every gain and limit, with name (at most 16 characters,
//! as MAVLink `PARAM_VALUE.param_id` allows), default, range, unit and description.
//! The table drives the parameter protocol, persistence and the generated documentation.
//!
//! Access in code is typed (`params.get(ParamId::Q_A_RAT_RLL_P)`), never by string: a typo is
//! a compile error, not a silent default. Names follow ArduPlane where a counterpart exists.
//!
//! Add a parameter by adding one line to the `param_table!` invocation below.

use crate::storage::{Storage, StorageError};

/// One row of the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamDef {
    pub name: &'static str,
    pub default: f32,
    pub min: f32,
    pub max: f32,
    /// SI-style unit symbol ("rad/s", "m", "deg", "" for dimensionless).
    pub unit: &'static str,
}

macro_rules! param_table {
    ($( $id:ident : $default:expr, $min:expr, $max:expr, $unit:literal, $desc:literal; )*) => {
        /// Typed handle of each parameter; the discriminant is the MAVLink `param_index`.
        #[allow(non_camel_case_types)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(u8)]
        pub enum ParamId { $($id,)* }

        /// Number of parameters.
        pub const COUNT: usize = [$(ParamId::$id),*].len();

        /// The table, indexed by `ParamId as usize`.
        pub static TABLE: [ParamDef; COUNT] = [
            $(ParamDef { name: stringify!($id), default: $default, min: $min, max: $max, unit: $unit },)*
        ];

        /// One-line descriptions (host builds only: on the AVR they would cost SRAM).
        #[cfg(feature = "std")]
        pub static DESCRIPTIONS: [&str; COUNT] = [$($desc,)*];

        impl ParamId {
            pub const ALL: [ParamId; COUNT] = [$(ParamId::$id),*];
        }
    };
}

// Sources: "thesis" = Verling & Zilly 2013; "ArduPlane" = the ArduPlane parameter of the same
// name (default copied where the meaning is the same); otherwise tuned on the plant (see the
// scenario notes).
param_table! {
    SCHED_FAST_HZ: 100.0, 50.0, 400.0, "Hz", "Fast loop rate: estimation, inner loops, mixer, outputs (thesis app. A)";
    SCHED_OUTER_HZ: 50.0, 10.0, 200.0, "Hz", "Outer loop rate: position and navigation (thesis ch. 6)";
}

/// Why a parameter could not be set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamError {
    /// No parameter of that name or index.
    Unknown,
    /// Value outside `[min, max]` (or not finite); the stored value is unchanged.
    OutOfRange { min: f32, max: f32 },
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ParamError::Unknown => f.write_str("unknown parameter"),
            ParamError::OutOfRange { min, max } => write!(f, "value out of range [{min}, {max}]"),
        }
    }
}

/// The live parameter values.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    values: [f32; COUNT],
}

impl Default for Params {
    fn default() -> Self {
        Self::defaults()
    }
}

impl Params {
    /// Every parameter at its default.
    pub fn defaults() -> Self {
        let mut values = [0.0; COUNT];
        for (v, d) in values.iter_mut().zip(TABLE.iter()) {
            *v = d.default;
        }
        Self { values }
    }

    #[inline]
    pub fn get(&self, id: ParamId) -> f32 {
        self.values[id as usize]
    }

    /// Value by MAVLink index.
    pub fn get_index(&self, index: usize) -> Option<f32> {
        self.values.get(index).copied()
    }

    /// Index of the parameter called `name` (exact match, as MAVLink compares names).
    pub fn find(name: &str) -> Option<usize> {
        TABLE.iter().position(|d| d.name == name)
    }

    /// Set by index, bounds-checked. A rejected value leaves the stored value unchanged.
    pub fn set_index(&mut self, index: usize, value: f32) -> Result<(), ParamError> {
        let def = TABLE.get(index).ok_or(ParamError::Unknown)?;
        if !value.is_finite() || value < def.min || value > def.max {
            return Err(ParamError::OutOfRange { min: def.min, max: def.max });
        }
        self.values[index] = value;
        Ok(())
    }

    pub fn set(&mut self, id: ParamId, value: f32) -> Result<(), ParamError> {
        self.set_index(id as usize, value)
    }

    /// Save all values. Layout: `b"PFP1"`, `u16` count, then per parameter a `u16` hash of its
    /// name and the `f32` value (little endian), so a reordered table still loads by name.
    pub fn save(&self, storage: &mut dyn Storage, offset: usize) -> Result<(), StorageError> {
        storage.write(offset, &MAGIC)?;
        storage.write(offset + 4, &(COUNT as u16).to_le_bytes())?;
        for (i, def) in TABLE.iter().enumerate() {
            let mut rec = [0u8; RECORD];
            rec[..2].copy_from_slice(&name_hash(def.name).to_le_bytes());
            rec[2..].copy_from_slice(&self.values[i].to_le_bytes());
            storage.write(offset + HEADER + i * RECORD, &rec)?;
        }
        storage.flush()
    }

    /// Save one value (after a `PARAM_SET`) without rewriting the whole block. Requires a block
    /// written by `save` at `offset` with the same table.
    pub fn save_one(
        &self,
        storage: &mut dyn Storage,
        offset: usize,
        index: usize,
    ) -> Result<(), StorageError> {
        if index >= COUNT {
            return Err(StorageError::OutOfRange);
        }
        storage.write(offset + HEADER + index * RECORD + 2, &self.values[index].to_le_bytes())?;
        storage.flush()
    }

    /// Load values saved by `save`. Empty or foreign storage gives the defaults; a stored
    /// value that is now out of range keeps the default. Returns how many values were loaded.
    pub fn load(storage: &mut dyn Storage, offset: usize) -> Result<(Self, usize), StorageError> {
        let mut params = Self::defaults();
        let mut head = [0u8; HEADER];
        storage.read(offset, &mut head)?;
        if head[..4] != MAGIC {
            return Ok((params, 0));
        }
        let stored = u16::from_le_bytes([head[4], head[5]]) as usize;
        let mut loaded = 0;
        for slot in 0..stored {
            let mut rec = [0u8; RECORD];
            storage.read(offset + HEADER + slot * RECORD, &mut rec)?;
            let hash = u16::from_le_bytes([rec[0], rec[1]]);
            let value = f32::from_le_bytes([rec[2], rec[3], rec[4], rec[5]]);
            // Same position first (the common case), then search.
            let index = if TABLE.get(slot).is_some_and(|d| name_hash(d.name) == hash) {
                Some(slot)
            } else {
                TABLE.iter().position(|d| name_hash(d.name) == hash)
            };
            if let Some(i) = index {
                if params.set_index(i, value).is_ok() {
                    loaded += 1;
                }
            }
        }
        Ok((params, loaded))
    }

    /// Bytes `save` writes.
    pub const fn storage_size() -> usize {
        HEADER + COUNT * RECORD
    }
}

const MAGIC: [u8; 4] = *b"PFP1";
const HEADER: usize = 6;
const RECORD: usize = 6;

/// FNV-1a folded to 16 bits: cheap on the AVR, and a table test checks there are no collisions.
fn name_hash(name: &str) -> u16 {
    let mut h: u32 = 0x811c_9dc5;
    for b in name.bytes() {
        h ^= b as u32;
        h = h.wrapping_mul(0x0100_0193);
    }
    (h ^ (h >> 16)) as u16
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::storage::RamStorage;

    #[test]
    fn table_is_well_formed() {
        for (i, d) in TABLE.iter().enumerate() {
            assert!(d.name.len() <= 16, "{} longer than 16 characters", d.name);
            assert!(d.min <= d.default && d.default <= d.max, "{} default out of range", d.name);
            for e in &TABLE[i + 1..] {
                assert_ne!(
                    name_hash(d.name),
                    name_hash(e.name),
                    "hash collision {} {}",
                    d.name,
                    e.name
                );
            }
            assert!(!DESCRIPTIONS[i].is_empty());
        }
    }

    #[test]
    fn out_of_range_rejected_and_unchanged() {
        let mut p = Params::defaults();
        let before = p.get(ParamId::SCHED_FAST_HZ);
        assert!(matches!(p.set(ParamId::SCHED_FAST_HZ, 1e6), Err(ParamError::OutOfRange { .. })));
        assert!(p.set(ParamId::SCHED_FAST_HZ, f32::NAN).is_err());
        assert_eq!(p.get(ParamId::SCHED_FAST_HZ), before);
    }

    #[test]
    fn save_load_round_trip() {
        let mut s = RamStorage::<1024>::new();
        let (p, n) = Params::load(&mut s, 0).unwrap();
        assert_eq!((p, n), (Params::defaults(), 0));
        let mut p = Params::defaults();
        p.set(ParamId::SCHED_OUTER_HZ, 25.0).unwrap();
        p.save(&mut s, 0).unwrap();
        p.set(ParamId::SCHED_FAST_HZ, 200.0).unwrap();
        p.save_one(&mut s, 0, ParamId::SCHED_FAST_HZ as usize).unwrap();
        let (q, n) = Params::load(&mut s, 0).unwrap();
        assert_eq!(n, COUNT);
        assert_eq!(q, p);
    }
}
