//! Atomic file output (DESIGN §7): the content goes to a new temporary file in the target's
//! folder, which is flushed, synced and then renamed over the target. A reader sees either the
//! old file or the complete new one; on any error (or a panic in the writer) the temporary file
//! is removed and the target is untouched.
//!
//! Several outputs of one run (an EXR and its PNG) are a [`FileSet`]: every file is written to
//! its temporary first, and only when all are complete are they renamed, under an exclusive
//! lock on each target folder, so of concurrent runs to the same paths the last to complete
//! wins for the whole set. The temporary files being written are registered process-wide so
//! that a signal handler can remove them ([`remove_pending_temporaries_then`]).

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};

use crate::error::FileError;

/// Distinguishes temporary files of concurrent writes from one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary files of this process that exist and are not renamed yet. Held while a
/// temporary is created or renamed, so a file is always either listed here or final.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Removes every temporary file this process is writing, then calls `then` with their count
/// while still holding the registry, so no new temporary appears and none is renamed before
/// `then` returns (a signal handler passes `std::process::exit`). A write whose temporary was
/// removed fails at its rename, leaving its target unchanged.
pub fn remove_pending_temporaries_then<T>(then: impl FnOnce(usize) -> T) -> T {
    let mut pending = pending();
    let removed = pending
        .drain(..)
        .filter(|p| fs::remove_file(p).is_ok())
        .count();
    then(removed)
}

/// [`remove_pending_temporaries_then`] without a continuation: the count removed.
pub fn remove_pending_temporaries() -> usize {
    remove_pending_temporaries_then(|n| n)
}

/// Removes the temporary file when dropped, unless it was renamed into place.
struct TempFile {
    path: PathBuf,
    armed: bool,
}

impl TempFile {
    /// Creates the temporary file for `target` (registered as pending).
    fn create(target: &Path) -> Result<(Self, File), FileError> {
        let path = temp_path(target);
        let mut pending = pending();
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            // Named by the file asked for: the temporary name means nothing to the user.
            .map_err(FileError::on("create a temporary file for", target))?;
        pending.push(path.clone());
        Ok((Self { path, armed: true }, file))
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if self.armed {
            let mut pending = pending();
            pending.retain(|p| *p != self.path);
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

/// One complete temporary file waiting for its rename.
struct Staged {
    temp: TempFile,
    target: PathBuf,
}

/// Output files written as a set: [`FileSet::write`] fills and syncs each one's temporary
/// file, [`FileSet::commit`] renames them all into place. Dropped without a commit (an error,
/// a panic), it removes its temporaries and leaves every target unchanged.
#[derive(Default)]
pub struct FileSet {
    staged: Vec<Staged>,
}

impl FileSet {
    /// An empty set.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes the file that will replace `path` at the commit: `write` fills a buffered
    /// temporary file next to `path`, which is then flushed and synced. A symbolic link is
    /// written through (the file it points to is replaced, the link kept); an existing `path`
    /// that is not a regular file (a device, a FIFO, a folder) is refused.
    ///
    /// # Errors
    /// `write`'s error, or a [`FileError`] (converted into `E`) when `path` is not a regular
    /// file or the temporary file cannot be created, flushed or synced (e.g. the folder is
    /// missing or read-only). No temporary file of this `path` remains then.
    pub fn write<T, E>(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut BufWriter<File>) -> Result<T, E>,
    ) -> Result<T, E>
    where
        E: From<FileError>,
    {
        let target = target_of(path)?;
        let (temp, file) = TempFile::create(&target)?;
        let mut writer = BufWriter::new(file);
        let value = write(&mut writer)?;
        let file = writer
            .into_inner()
            .map_err(|e| FileError::on("write", &target)(e.into_error()))?;
        file.sync_all().map_err(FileError::on("sync", &target))?;
        drop(file);
        self.staged.push(Staged { temp, target });
        Ok(value)
    }

    /// [`FileSet::write`] for content already in memory.
    ///
    /// # Errors
    /// As [`FileSet::write`].
    pub fn write_bytes(&mut self, path: &Path, bytes: &[u8]) -> Result<(), FileError> {
        self.write(path, |w| {
            w.write_all(bytes).map_err(FileError::on("write", path))
        })
    }

    /// Renames every written file into place, holding an exclusive lock on each target folder
    /// (in a fixed order) meanwhile, so the renames of concurrent sets do not interleave.
    ///
    /// # Errors
    /// A [`FileError`] when a folder cannot be locked or a rename fails (e.g. a folder appeared
    /// at a target); the temporaries not yet renamed are removed then.
    pub fn commit(mut self) -> Result<(), FileError> {
        let mut folders: Vec<PathBuf> = self
            .staged
            .iter()
            .map(|s| match s.target.parent() {
                Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
                _ => PathBuf::from("."),
            })
            .collect();
        folders.sort();
        folders.dedup();
        let mut locks = Vec::with_capacity(folders.len());
        for dir in &folders {
            let folder = File::open(dir).map_err(FileError::on("open the folder", dir))?;
            rustix::fs::flock(&folder, rustix::fs::FlockOperation::LockExclusive)
                .map_err(|e| FileError::on("lock the folder", dir)(e.into()))?;
            locks.push(folder);
        }
        for staged in &mut self.staged {
            let mut pending = pending();
            fs::rename(&staged.temp.path, &staged.target)
                .map_err(FileError::on("rename a temporary file to", &staged.target))?;
            pending.retain(|p| *p != staged.temp.path);
            staged.temp.armed = false;
        }
        // The folder locks (flock) are released when the folders are closed.
        drop(locks);
        Ok(())
    }
}

/// Writes `path` atomically: a [`FileSet`] of one file, written and committed.
///
/// # Errors
/// As [`FileSet::write`] and [`FileSet::commit`]. In every error case no temporary file
/// remains and `path` is unchanged.
pub fn write_atomically<T, E>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<T, E>,
) -> Result<T, E>
where
    E: From<FileError>,
{
    let mut set = FileSet::new();
    let value = set.write(path, write)?;
    set.commit()?;
    Ok(value)
}

/// [`write_atomically`] for content already in memory.
///
/// # Errors
/// As [`write_atomically`].
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let mut set = FileSet::new();
    set.write_bytes(path, bytes)?;
    set.commit()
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
    fn a_folder_that_cannot_be_written_is_reported_by_the_target_path() {
        let dir = scratch("missing-folder");
        let target = dir.join("absent").join("a.bin");
        let e = write_bytes_atomically(&target, b"x").unwrap_err();
        assert_eq!(e.path, target, "{e}");
        assert!(!e.to_string().contains(".tmp"), "{e}");
        assert!(e.to_string().contains("absent/a.bin"), "{e}");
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
