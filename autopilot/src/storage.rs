//! Persistence for parameters and the mission: a file in SITL, EEPROM on the board, RAM in tests.

/// A small byte-addressed non-volatile store (the ATmega2560 has 4 KB of EEPROM).
///
/// Implementations MUST:
/// - return exactly what was last written at an address, across restarts of the core;
/// - return `Err` (never panic) for an access outside `0..capacity()`;
/// - make a completed `write` durable before returning, or at the latest on `flush`;
/// - read never-written bytes as `0xFF` (erased EEPROM) so readers can detect empty storage.
pub trait Storage {
    /// Size in bytes.
    fn capacity(&self) -> usize;
    fn read(&mut self, offset: usize, buf: &mut [u8]) -> Result<(), StorageError>;
    fn write(&mut self, offset: usize, data: &[u8]) -> Result<(), StorageError>;
    fn flush(&mut self) -> Result<(), StorageError> {
        Ok(())
    }
    /// The shell's store of onboard logs beside this storage (SITL: numbered files in its
    /// state directory); `None` (the default): no logs, LOG_REQUEST_LIST answers none.
    #[cfg(feature = "logs")]
    fn logs(&mut self) -> Option<&mut dyn crate::log::LogStore> {
        None
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StorageError {
    OutOfRange,
    Io,
}

impl core::fmt::Display for StorageError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            StorageError::OutOfRange => f.write_str("storage access out of range"),
            StorageError::Io => f.write_str("storage I/O error"),
        }
    }
}

/// Bytes of the journal record [`write_atomic`] keeps at [`crate::autopilot::JOURNAL_OFFSET`]:
/// target offset (`u16`), length, up to [`ATOMIC_MAX`] data bytes, CRC-16 of those 11 bytes,
/// and the commit byte.
pub const JOURNAL_BYTES: usize = 14;
/// Most bytes one [`write_atomic`] writes: a mission list's header (8), a parameter record (6).
pub const ATOMIC_MAX: usize = 8;
/// The commit byte of a journal record that is whole and not yet copied to its place. Any other
/// value (erased 0xFF included) means "nothing pending".
const COMMITTED: u8 = 0x5A;
const COMMIT_AT: usize = JOURNAL_BYTES - 1;

/// Writes `data` (at most [`ATOMIC_MAX`] bytes) at `offset` so that a write cut short at any byte
/// (a reset, a power cut, a killed process) leaves either the old or the new bytes after
/// [`recover`], never a mix. A redo journal: the record goes to the journal first, a one-byte
/// commit marks it whole, then the bytes go to their place and the marker is cleared. Only
/// single-byte writes (the commit marker) are assumed to be all-or-nothing; a torn marker byte
/// is harmless either way (see [`recover`]). Durable when it returns `Ok`.
///
/// The journal is erased before a record is written into it (by the last `write_atomic` or by
/// [`recover`] at start), so a record cut short never carries the commit byte.
pub fn write_atomic(
    storage: &mut dyn Storage,
    offset: usize,
    data: &[u8],
) -> Result<(), StorageError> {
    let at = crate::autopilot::JOURNAL_OFFSET;
    if data.len() > ATOMIC_MAX || offset > u16::MAX as usize {
        return Err(StorageError::OutOfRange);
    }
    // A record left committed by a write that failed half way is finished first, so the one
    // written now starts from an empty journal.
    recover(storage)?;
    let mut rec = [0xFFu8; JOURNAL_BYTES];
    rec[..2].copy_from_slice(&(offset as u16).to_le_bytes());
    rec[2] = data.len() as u8;
    rec[3..3 + data.len()].copy_from_slice(data);
    let crc = journal_crc(&rec);
    rec[11..13].copy_from_slice(&crc.to_le_bytes());
    storage.write(at, &rec[..COMMIT_AT])?;
    storage.flush()?;
    storage.write(at + COMMIT_AT, &[COMMITTED])?;
    storage.flush()?;
    storage.write(offset, data)?;
    storage.flush()?;
    storage.write(at + COMMIT_AT, &[0xFF])?;
    storage.flush()
}

/// Finishes a [`write_atomic`] cut short: a committed, whole journal record is copied to its
/// place (again: copying twice is harmless), then the journal is cleared. Call it at start,
/// before anything reads the storage. A record that fails its CRC or the commit check is
/// dropped: its write never reached its place, so the old bytes stand.
pub fn recover(storage: &mut dyn Storage) -> Result<(), StorageError> {
    let at = crate::autopilot::JOURNAL_OFFSET;
    let mut rec = [0u8; JOURNAL_BYTES];
    storage.read(at, &mut rec)?;
    if rec[COMMIT_AT] == 0xFF {
        return Ok(());
    }
    let len = rec[2] as usize;
    let whole = rec[COMMIT_AT] == COMMITTED
        && len <= ATOMIC_MAX
        && rec[11..13] == journal_crc(&rec).to_le_bytes();
    if whole {
        let offset = u16::from_le_bytes([rec[0], rec[1]]) as usize;
        storage.write(offset, &rec[3..3 + len])?;
        storage.flush()?;
    }
    storage.write(at + COMMIT_AT, &[0xFF])?;
    storage.flush()
}

/// CRC-16 (MAVLink's X.25) of a journal record's first 11 bytes.
fn journal_crc(rec: &[u8; JOURNAL_BYTES]) -> u16 {
    rec[..11].iter().fold(0xFFFF, |c, &b| crate::mavlink::frame::crc_accumulate(b, c))
}

/// RAM-backed storage for tests and the in-process harness.
pub struct RamStorage<const N: usize> {
    pub bytes: [u8; N],
}

impl<const N: usize> RamStorage<N> {
    pub const fn new() -> Self {
        Self { bytes: [0xFF; N] }
    }
}

impl<const N: usize> Default for RamStorage<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Storage for RamStorage<N> {
    fn capacity(&self) -> usize {
        N
    }
    fn read(&mut self, offset: usize, buf: &mut [u8]) -> Result<(), StorageError> {
        let end = offset.checked_add(buf.len()).ok_or(StorageError::OutOfRange)?;
        let src = self.bytes.get(offset..end).ok_or(StorageError::OutOfRange)?;
        buf.copy_from_slice(src);
        Ok(())
    }
    fn write(&mut self, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        let end = offset.checked_add(data.len()).ok_or(StorageError::OutOfRange)?;
        let dst = self.bytes.get_mut(offset..end).ok_or(StorageError::OutOfRange)?;
        dst.copy_from_slice(data);
        Ok(())
    }
}
