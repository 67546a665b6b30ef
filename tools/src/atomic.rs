//! Atomic file output (DESIGN §7): the content goes to a new temporary file in the target's
//! folder, which is flushed, synced and then renamed over the target. A reader sees either the
//! old file or the complete new one; on any error (or a panic in the writer) the temporary file
//! is removed and the target is untouched.

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::FileError;

/// Distinguishes temporary files of concurrent writes from one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file when dropped, unless it was renamed into place.
struct TempFile {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if self.armed {
            // Best effort: the error being reported is the one that made us clean up.
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// The temporary name for `target`: `.<file name>.<pid>.<n>.tmp` in the same folder, so the
/// final rename stays on one file system (and so is atomic on POSIX).
fn temp_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    target.with_file_name(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// Writes `path` atomically: `write` fills a buffered temporary file next to `path`, which is
/// then flushed, synced to disk and renamed to `path`.
///
/// # Errors
/// `write`'s error, or a [`FileError`] (converted into `E`) when the temporary file cannot be
/// created, flushed, synced or renamed (e.g. the folder is missing or read-only, or `path` is a
/// folder). In every error case no temporary file remains and `path` is unchanged.
pub fn write_atomically<T, E>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<T, E>,
) -> Result<T, E>
where
    E: From<FileError>,
{
    let mut temp = TempFile {
        path: temp_path(path),
        armed: true,
    };
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temp.path)
        .map_err(FileError::on("create", &temp.path))?;
    let mut writer = BufWriter::new(file);
    let value = write(&mut writer)?;
    let file = writer
        .into_inner()
        .map_err(|e| FileError::on("write", path)(e.into_error()))?;
    file.sync_all().map_err(FileError::on("sync", path))?;
    drop(file);
    fs::rename(&temp.path, path).map_err(FileError::on("rename a temporary file to", path))?;
    temp.armed = false;
    Ok(value)
}

/// [`write_atomically`] for content already in memory.
///
/// # Errors
/// As [`write_atomically`].
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    write_atomically(path, |w| {
        w.write_all(bytes).map_err(FileError::on("write", path))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("imsynth-atomic-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<_> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn atomic_write_replaces_target_and_leaves_no_temp() {
        let dir = scratch("replace");
        let target = dir.join("a.bin");
        fs::write(&target, b"old").unwrap();
        write_bytes_atomically(&target, b"new").unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"new");
        assert_eq!(entries(&dir), ["a.bin"]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn atomic_write_failure_in_writer_keeps_old_file_and_removes_temp() {
        let dir = scratch("writer-fails");
        let target = dir.join("a.bin");
        fs::write(&target, b"old").unwrap();
        let result: Result<(), FileError> = write_atomically(&target, |w| {
            w.write_all(b"partial").unwrap();
            Err(FileError::on("write", &target)(std::io::Error::other(
                "disk full",
            )))
        });
        assert!(result.is_err());
        assert_eq!(fs::read(&target).unwrap(), b"old");
        assert_eq!(entries(&dir), ["a.bin"]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn atomic_write_panic_in_writer_removes_temp() {
        let dir = scratch("writer-panics");
        let target = dir.join("a.bin");
        let result = std::panic::catch_unwind(|| {
            let _: Result<(), FileError> = write_atomically(&target, |_| panic!("boom"));
        });
        assert!(result.is_err());
        assert!(entries(&dir).is_empty());
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn atomic_write_onto_a_folder_fails_and_removes_temp() {
        let dir = scratch("onto-folder");
        let target = dir.join("sub");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("keep"), b"x").unwrap();
        assert!(write_bytes_atomically(&target, b"new").is_err());
        assert_eq!(entries(&dir), ["sub"]);
        fs::remove_dir_all(dir).unwrap();
    }
}
