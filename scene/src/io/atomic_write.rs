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

/// The file a write to `path` replaces: `path` itself, or for a symbolic link the file it points
/// to (so the link stays a link), which must be a regular file if it exists: a device, a FIFO
/// or a folder is refused rather than replaced.
fn target_of(path: &Path) -> Result<PathBuf, FileError> {
    let mut target = path.to_path_buf();
    // Follow a bounded chain of links (a loop is refused by the metadata call below).
    for _ in 0..32 {
        match fs::symlink_metadata(&target) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = fs::read_link(&target).map_err(FileError::on("read the link", path))?;
                target = match target.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            _ => break,
        }
    }
    match fs::metadata(&target) {
        Ok(m) if !m.is_file() => Err(FileError::on("write", path)(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (a folder, device or FIFO is not replaced)",
        ))),
        Ok(_) => Ok(target),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(target),
        Err(e) => Err(FileError::on("write", path)(e)),
    }
}

/// Writes `path` atomically: `write` fills a buffered temporary file next to `path`, which is
/// then flushed, synced to disk and renamed to `path`. A symbolic link is written through (the
/// file it points to is replaced, the link kept); an existing `path` that is not a regular
/// file (a device, a FIFO, a folder) is refused.
///
/// # Errors
/// `write`'s error, or a [`FileError`] (converted into `E`) when `path` is not a regular file
/// or the temporary file cannot be created, flushed, synced or renamed (e.g. the folder is
/// missing or read-only). In every error case no temporary file remains and `path` is
/// unchanged.
pub fn write_atomically<T, E>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<T, E>,
) -> Result<T, E>
where
    E: From<FileError>,
{
    let target = target_of(path)?;
    let path = target.as_path();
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
    fn atomic_write_goes_through_links_and_refuses_special_files() {
        let dir = scratch("special");
        let real = dir.join("real.obj");
        fs::write(&real, b"old").unwrap();
        let link = dir.join("link.obj");
        std::os::unix::fs::symlink("real.obj", &link).unwrap();
        write_bytes_atomically(&link, b"new").unwrap();
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(fs::read(&real).unwrap(), b"new");
        let dangling = dir.join("dangling.obj");
        std::os::unix::fs::symlink("made.obj", &dangling).unwrap();
        write_bytes_atomically(&dangling, b"made").unwrap();
        assert_eq!(fs::read(dir.join("made.obj")).unwrap(), b"made");
        let fifo = dir.join("fifo");
        let status = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(status.success(), "mkfifo");
        let err = write_bytes_atomically(&fifo, b"x").unwrap_err();
        assert!(err.to_string().contains("not a regular file"), "{err}");
        assert!(
            !fs::metadata(&fifo).unwrap().is_file(),
            "the FIFO was replaced"
        );
        let folder = dir.join("folder");
        fs::create_dir(&folder).unwrap();
        assert!(write_bytes_atomically(&folder, b"x").is_err());
        assert!(fs::metadata(&folder).unwrap().is_dir());
        fs::remove_dir_all(dir).unwrap();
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
    fn atomic_write_that_fails_at_rename_removes_temp() {
        // A folder appears at the target while the data is written (another process, say): the
        // final rename fails and the temporary file goes.
        let dir = scratch("onto-folder");
        let target = dir.join("sub");
        let e = write_atomically(&target, |w| {
            fs::create_dir(&target).unwrap();
            fs::write(target.join("keep"), b"x").unwrap();
            w.write_all(b"new").map_err(FileError::on("write", &target))
        })
        .unwrap_err();
        assert!(e.to_string().contains("rename"), "{e}");
        assert_eq!(entries(&dir), ["sub"]);
        fs::remove_dir_all(dir).unwrap();
    }
}
