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
