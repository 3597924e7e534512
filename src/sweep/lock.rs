//! One writer per sweep directory: an advisory lock on `<dir>/.lock` (the kernel's, released
//! when the holding process dies however it dies), with the holder's host and pid written in
//! the file, so that a second `sweep`/`--resume` on a directory in use is refused naming the
//! holder, and a directory whose holder was killed is taken over at once.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::Path;

use super::SweepError;
use crate::rundir::{shown_path, OutputError};

/// The lock on a sweep directory; dropping it (or the process ending) releases it.
#[derive(Debug)]
pub struct DirLock {
    file: File,
    path: std::path::PathBuf,
}

impl DirLock {
    /// Writes this process as the holder into the lock file. Done once the sweep's checks
    /// have passed, so that a refused `--resume` leaves the file as it was.
    pub fn claim(&mut self) -> Result<(), SweepError> {
        let path = &self.path;
        let fail = |e: std::io::Error| SweepError::Output(OutputError::Write { path: shown_path(path), source: e });
        self.file.set_len(0).map_err(fail)?;
        self.file.rewind().map_err(fail)?;
        write!(self.file, "pid {} on {}", std::process::id(), host()).map_err(fail)?;
        self.file.flush().map_err(fail)
    }
}

/// This machine's name (Linux), or "unknown".
pub fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .ok()
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// Takes the lock of `dir` (which must exist), or says who holds it; [`DirLock::claim`]
/// then writes the holder.
pub fn acquire(dir: &Path) -> Result<DirLock, SweepError> {
    let path = dir.join(".lock");
    let fail = |e: std::io::Error| SweepError::Output(OutputError::Write { path: shown_path(&path), source: e });
    let mut file = OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).map_err(fail)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            let holder = written_holder(&mut file);
            return Err(SweepError::Locked(shown_path(dir), if holder.is_empty() { "another process".into() } else { holder }));
        }
        Err(TryLockError::Error(e)) => return Err(fail(e)),
    }
    Ok(DirLock { file, path })
}

/// Whether some live process holds the lock of `dir` (and who), without taking it.
pub fn holder(dir: &Path) -> Option<String> {
    let mut file = OpenOptions::new().read(true).write(true).open(dir.join(".lock")).ok()?;
    match file.try_lock() {
        Err(TryLockError::WouldBlock) => Some(written_holder(&mut file)),
        _ => None,
    }
}

/// What the holder wrote into the lock file ("pid P on HOST"; empty if unreadable).
fn written_holder(file: &mut File) -> String {
    let mut who = String::new();
    let _ = file.read_to_string(&mut who);
    who.trim().to_string()
}
