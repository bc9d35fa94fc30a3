//! [`Storage`] backed by a file: the SITL's "EEPROM", so parameters and the mission survive a
//! restart of the process.
//!
//! The whole image is kept in memory and written through on every `write` (parameter and
//! mission writes are rare and small; the image is a few KB). A missing or short file reads as
//! erased (`0xFF`), exactly like a new board.

use std::fs::{File, OpenOptions};
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use pacflyer_autopilot::log::LogStore;
use pacflyer_autopilot::storage::{Storage, StorageError};

use crate::log_dir::LogDir;

/// Default image size: 32 KB, ArduPilot SITL's storage (HAL_STORAGE_SIZE 32768 in its SITL
/// board header), so a ground station's survey fits as it does on ArduPilot's SITL: 850
/// mission items of 32 bytes after the parameters (ArduPlane holds 724 on a 16 KB board),
/// besides 100 fence items and 20 rally points at the end of the image
/// (`pacflyer_autopilot::autopilot::region`). The board's 4 KB EEPROM holds 59, 12 and 5; it
/// states those limits itself when an upload is too big.
pub const DEFAULT_CAPACITY: usize = 32 * 1024;

pub struct FileStorage {
    file: File,
    path: PathBuf,
    image: Vec<u8>,
    /// The onboard logs beside the image (`None`: the vehicle keeps none).
    logs: Option<LogDir>,
    /// Microseconds per byte when writing a byte at a time, as an EEPROM does (0: whole writes).
    byte_write_us: u32,
}

impl FileStorage {
    /// Open or create `path` with `capacity` bytes. An existing larger file is truncated to
    /// `capacity` in memory only (the bytes beyond stay on disk untouched).
    pub fn open(path: &Path, capacity: usize) -> io::Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let mut file =
            OpenOptions::new().read(true).write(true).create(true).truncate(false).open(path)?;
        let mut image = Vec::with_capacity(capacity);
        (&mut file).take(capacity as u64).read_to_end(&mut image)?;
        image.resize(capacity, 0xFF);
        Ok(Self { file, path: path.to_path_buf(), image, logs: None, byte_write_us: 0 })
    }

    /// Keeps the onboard logs in `dir` (ArduPilot's layout: `00000001.BIN`, `LASTLOG.TXT`).
    pub fn with_logs(mut self, dir: &Path) -> Self {
        self.logs = Some(LogDir::new(dir));
        self
    }

    /// Writes one byte per system call and waits `us` after each (0: each `write` is one
    /// system call, which a killed process never leaves half done). With it a process killed
    /// during a save leaves a record cut short, as a reset of the board's EEPROM does: the
    /// core's storage journal must then restore the old or the new record at the restart.
    pub fn with_byte_write_us(mut self, us: u32) -> Self {
        self.byte_write_us = us;
        self
    }

    /// Puts `data` at `offset` of the image and replaces the file with the whole image at
    /// once (a temporary file beside it, fsync, rename), so the file holds the image before or
    /// after, whenever the process dies. For a shell that copies a whole memory in snapshots
    /// (the board simulator's EEPROM), where the order of its writes is not the order the
    /// firmware wrote the bytes in.
    pub fn replace_range(&mut self, offset: usize, data: &[u8]) -> io::Result<()> {
        let end = offset.checked_add(data.len()).filter(|&e| e <= self.image.len());
        let end = end.ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "out of range"))?;
        self.image[offset..end].copy_from_slice(data);
        let mut tmp_name = self.path.as_os_str().to_owned();
        tmp_name.push(".tmp");
        let tmp = PathBuf::from(tmp_name);
        let mut f = File::create(&tmp)?;
        f.write_all(&self.image)?;
        f.sync_all()?;
        std::fs::rename(&tmp, &self.path)?;
        if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty()) {
            File::open(dir)?.sync_all()?;
        }
        self.file = OpenOptions::new().read(true).write(true).open(&self.path)?;
        Ok(())
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Storage for FileStorage {
    fn capacity(&self) -> usize {
        self.image.len()
    }

    fn read(&mut self, offset: usize, buf: &mut [u8]) -> Result<(), StorageError> {
        let end = offset.checked_add(buf.len()).ok_or(StorageError::OutOfRange)?;
        buf.copy_from_slice(self.image.get(offset..end).ok_or(StorageError::OutOfRange)?);
        Ok(())
    }

    fn write(&mut self, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        let end = offset.checked_add(data.len()).ok_or(StorageError::OutOfRange)?;
        self.image.get_mut(offset..end).ok_or(StorageError::OutOfRange)?.copy_from_slice(data);
        // Write through: the bytes before `offset` may not exist yet in a fresh file, so write
        // the whole image prefix up to `end` when the file is short.
        let io = (|| -> io::Result<()> {
            let file_len = self.file.metadata()?.len() as usize;
            let from = offset.min(file_len);
            self.file.seek(SeekFrom::Start(from as u64))?;
            if self.byte_write_us == 0 {
                return self.file.write_all(&self.image[from..end]);
            }
            self.file.write_all(&self.image[from..offset])?;
            for b in &self.image[offset..end] {
                self.file.write_all(core::slice::from_ref(b))?;
                std::thread::sleep(std::time::Duration::from_micros(self.byte_write_us.into()));
            }
            Ok(())
        })();
        io.map_err(|_| StorageError::Io)
    }

    fn flush(&mut self) -> Result<(), StorageError> {
        self.file.sync_data().map_err(|_| StorageError::Io)
    }

    fn logs(&mut self) -> Option<&mut dyn LogStore> {
        self.logs.as_mut().map(|l| l as &mut dyn LogStore)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A storage file of its own for the test `tag` (this process's, none there yet) and its
    /// folder.
    fn fresh(tag: &str) -> (PathBuf, PathBuf) {
        let dir =
            std::env::temp_dir().join(format!("pacflyer-storage-{tag}-{}", std::process::id()));
        let path = dir.join("e.eeprom");
        let _ = std::fs::remove_file(&path);
        (dir, path)
    }

    #[test]
    fn survives_reopen_and_reads_erased_elsewhere() {
        let (dir, path) = fresh("e");
        {
            let mut s = FileStorage::open(&path, 64).unwrap();
            assert_eq!(s.capacity(), 64);
            s.write(10, &[1, 2, 3]).unwrap();
            s.flush().unwrap();
            assert_eq!(s.write(62, &[0; 3]), Err(StorageError::OutOfRange));
        }
        let mut s = FileStorage::open(&path, 64).unwrap();
        let mut buf = [0u8; 5];
        s.read(9, &mut buf).unwrap();
        assert_eq!(buf, [0xFF, 1, 2, 3, 0xFF]);
        assert_eq!(s.read(usize::MAX, &mut buf), Err(StorageError::OutOfRange));
        s.write(0, &[7]).unwrap();
        drop(s);
        let mut s = FileStorage::open(&path, 64).unwrap();
        let mut one = [0u8; 1];
        s.read(0, &mut one).unwrap();
        assert_eq!(one, [7]);
        s.read(11, &mut one).unwrap();
        assert_eq!(one, [2]);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn replace_range_swaps_the_whole_file_and_writes_go_on() {
        let (dir, path) = fresh("r");
        let mut s = FileStorage::open(&path, 16).unwrap();
        s.write(0, &[1]).unwrap();
        s.replace_range(4, &[5, 6]).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), {
            let mut v = vec![0xFF; 16];
            v[0] = 1;
            v[4..6].copy_from_slice(&[5, 6]);
            v
        });
        // The storage writes into the new file, not the replaced one.
        s.write(15, &[7]).unwrap();
        assert_eq!(std::fs::read(&path).unwrap()[15], 7);
        assert!(s.replace_range(15, &[0, 0]).is_err());
        assert!(!dir.join("e.eeprom.tmp").exists());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn byte_at_a_time_writes_the_same_file() {
        let (dir, path) = fresh("b");
        {
            let mut s = FileStorage::open(&path, 64).unwrap().with_byte_write_us(1);
            s.write(10, &[1, 2, 3]).unwrap();
            s.write(0, &[9]).unwrap();
        }
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes.len(), 13, "the file ends after the last byte written");
        assert_eq!((bytes[0], &bytes[9..]), (9, &[0xFF, 1, 2, 3][..]));
        std::fs::remove_dir_all(dir).unwrap();
    }
}
