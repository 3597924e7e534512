//! The one way files are written (SPEC §7): into a temporary file beside the target, synced to
//! disk, renamed over the target, and the directory synced, so that a crash or a power loss
//! leaves either the old file or the new one, never a part of either.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::OutputError;

/// The temporary name of `path` for process `pid`: `.NAME.tmp-PID.EXT` in the same directory
/// (the extension kept, for writers that choose a format by it).
fn temporary(path: &Path) -> PathBuf {
    let stem = path.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    path.with_file_name(format!(".{stem}.tmp-{}{ext}", std::process::id()))
}

/// Whether `name` is a temporary file of [`write_with`] (left behind by a killed writer).
pub fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.contains(".tmp-")
}

/// Writes `path` atomically: `fill` writes the temporary file whose path it is given; the
/// file is then synced, renamed over `path`, and the directory synced. On any error the
/// temporary file is removed and `path` is untouched.
pub fn write_with(path: &Path, fill: impl FnOnce(&Path) -> Result<(), String>) -> Result<(), OutputError> {
    let tmp = temporary(path);
    let fail = |message: String| OutputError::Write { path: super::shown_path(path), source: std::io::Error::other(message) };
    let result = fill(&tmp).and_then(|()| {
        let sync = |p: &Path| std::fs::File::open(p).and_then(|f| f.sync_all());
        sync(&tmp).map_err(|e| e.to_string())?;
        std::fs::rename(&tmp, path).map_err(|e| e.to_string())?;
        // The rename itself is made durable by syncing the directory that holds it.
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        sync(dir).map_err(|e| e.to_string())
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(fail)
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_with(path, |tmp| {
        let mut f = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        f.write_all(bytes).map_err(|e| e.to_string())
    })
}

/// Removes the temporary files that killed writers left in `dir` (not below it); returns how
/// many.
pub fn remove_stale(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else { return 0 };
    entries
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()) && is_temporary(&e.file_name().to_string_lossy()))
        .filter(|e| std::fs::remove_file(e.path()).is_ok())
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = std::env::temp_dir().join(format!("cqlarm-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.txt");
        write_atomic(&path, b"old").unwrap();
        let err = write_with(&path, |tmp| {
            std::fs::write(tmp, b"half").unwrap();
            Err("disk full".into())
        });
        assert!(err.unwrap_err().to_string().contains("disk full"));
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        std::fs::write(dir.join(".b.tmp-999.bin"), b"stale").unwrap();
        assert_eq!(remove_stale(&dir), 1);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
