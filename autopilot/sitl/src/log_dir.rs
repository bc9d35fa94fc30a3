//! [`LogStore`] over a directory, laid out as ArduPilot's SITL and boards do it: one
//! `NNNNNNNN.BIN` per log (numbered on from the last, never reused until erased) and
//! `LASTLOG.TXT` holding the number of the newest.
//!
//! Records go through a 16 KB buffer (at `--speedup max`, about 180x, a flight writes about
//! 1 MB/s of log: one write per record would be some 30 000 system calls a second), flushed when the log ends,
//! before every read of the log protocol and when the process ends. A killed process (SIGKILL)
//! loses at most that buffer; the log then ends at a record boundary or inside the last record,
//! where a `.bin` reader stops.

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use pacflyer_autopilot::log::{LogInfo, LogStore};

/// Bytes buffered before a write to the file.
const BUFFER_BYTES: usize = 16 * 1024;

pub struct LogDir {
    dir: PathBuf,
    open: Option<BufWriter<File>>,
    /// Failed writes (the log is short from there); reported by the shell's statistics.
    pub write_errors: u32,
}

impl LogDir {
    /// Logs under `dir` (created at the first log).
    pub fn new(dir: &Path) -> Self {
        Self { dir: dir.to_path_buf(), open: None, write_errors: 0 }
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The numbers of the stored logs, oldest first.
    fn numbers(&self) -> Vec<u32> {
        let mut n: Vec<u32> = fs::read_dir(&self.dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let name = e.file_name().into_string().ok()?;
                let stem = name.strip_suffix(".BIN")?;
                (stem.len() == 8).then(|| stem.parse().ok()).flatten()
            })
            .collect();
        n.sort_unstable();
        n
    }

    fn path_of(&self, number: u32) -> PathBuf {
        self.dir.join(format!("{number:08}.BIN"))
    }

    fn number_of(&self, id: u16) -> Option<u32> {
        self.numbers().get(usize::from(id).checked_sub(1)?).copied()
    }

    fn last_number(&self) -> u32 {
        let last = fs::read_to_string(self.dir.join("LASTLOG.TXT"))
            .ok()
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(0);
        last.max(self.numbers().last().copied().unwrap_or(0))
    }
}

impl LogDir {
    /// The open log's buffered records to the file (so that a read sees them).
    fn flush_open(&mut self) {
        if let Some(f) = self.open.as_mut() {
            if f.flush().is_err() {
                self.write_errors = self.write_errors.saturating_add(1);
            }
        }
    }
}

impl Drop for LogDir {
    fn drop(&mut self) {
        self.end();
    }
}

impl LogStore for LogDir {
    fn begin(&mut self) -> bool {
        self.end();
        let opened = (|| -> std::io::Result<File> {
            fs::create_dir_all(&self.dir)?;
            let number = self.last_number() + 1;
            let file =
                OpenOptions::new().create_new(true).write(true).open(self.path_of(number))?;
            fs::write(self.dir.join("LASTLOG.TXT"), format!("{number}\r\n"))?;
            tracing::info!(path = %self.path_of(number).display(), "onboard log started");
            Ok(file)
        })();
        match opened {
            Ok(f) => {
                self.open = Some(BufWriter::with_capacity(BUFFER_BYTES, f));
                true
            }
            Err(e) => {
                tracing::warn!(dir = %self.dir.display(), "cannot start an onboard log: {e}");
                false
            }
        }
    }

    fn append(&mut self, record: &[u8]) {
        if let Some(f) = self.open.as_mut() {
            if f.write_all(record).is_err() {
                self.write_errors = self.write_errors.saturating_add(1);
            }
        }
    }

    fn end(&mut self) {
        if let Some(mut f) = self.open.take() {
            if f.flush().is_err() {
                self.write_errors = self.write_errors.saturating_add(1);
            }
            let _ = f.get_ref().sync_data();
        }
    }

    fn count(&mut self) -> u16 {
        self.numbers().len().min(u16::MAX as usize) as u16
    }

    fn info(&mut self, id: u16) -> Option<LogInfo> {
        self.flush_open();
        let meta = fs::metadata(self.path_of(self.number_of(id)?)).ok()?;
        let time_utc = meta
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_secs() as u32);
        Some(LogInfo { size: meta.len().min(u32::MAX as u64) as u32, time_utc })
    }

    fn read(&mut self, id: u16, offset: u32, buf: &mut [u8]) -> usize {
        self.flush_open();
        let Some(number) = self.number_of(id) else {
            return 0;
        };
        let read = (|| -> std::io::Result<usize> {
            let mut f = File::open(self.path_of(number))?;
            f.seek(SeekFrom::Start(u64::from(offset)))?;
            let mut n = 0;
            while n < buf.len() {
                match f.read(&mut buf[n..])? {
                    0 => break,
                    k => n += k,
                }
            }
            Ok(n)
        })();
        read.unwrap_or(0)
    }

    fn erase_all(&mut self) {
        self.open = None;
        for n in self.numbers() {
            let _ = fs::remove_file(self.path_of(n));
        }
        let _ = fs::remove_file(self.dir.join("LASTLOG.TXT"));
        tracing::info!(dir = %self.dir.display(), "onboard logs erased");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbered_files_lastlog_read_and_erase() {
        let dir = std::env::temp_dir().join(format!("pacflyer-logdir-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let mut d = LogDir::new(&dir);
        assert_eq!(d.count(), 0);
        for k in 0..3u8 {
            assert!(d.begin());
            d.append(&[k; 100]);
            d.end();
        }
        assert_eq!(d.count(), 3);
        // The open log reads back what was appended, buffered or not.
        assert!(d.begin());
        d.append(&[9; 10]);
        assert_eq!(d.info(4).unwrap().size, 10);
        let mut ten = [0u8; 10];
        assert_eq!(d.read(4, 0, &mut ten), 10);
        d.end();
        fs::remove_file(dir.join("00000004.BIN")).unwrap();
        fs::write(dir.join("LASTLOG.TXT"), "3\r\n").unwrap();
        assert!(dir.join("00000003.BIN").exists());
        assert_eq!(fs::read_to_string(dir.join("LASTLOG.TXT")).unwrap().trim(), "3");
        assert_eq!(d.info(2).unwrap().size, 100);
        assert!(d.info(4).is_none());
        let mut buf = [0u8; 90];
        assert_eq!(d.read(3, 50, &mut buf), 50);
        assert_eq!(buf[0], 2);
        assert_eq!(d.read(3, 100, &mut buf), 0);
        // Numbers go on after a deleted log, as ArduPilot's.
        fs::remove_file(dir.join("00000003.BIN")).unwrap();
        assert!(d.begin());
        d.end();
        assert!(dir.join("00000004.BIN").exists());
        d.erase_all();
        assert_eq!(d.count(), 0);
        assert!(d.begin());
        assert!(dir.join("00000001.BIN").exists());
        fs::remove_dir_all(dir).unwrap();
    }
}
