//! Temporary files still being written are removed on request (what the CLI's SIGINT and
//! SIGTERM handler does). Alone in its test binary: the removal is process-wide, and would
//! remove the temporaries of other tests running beside it.

use std::fs;
use std::io::Write;

use imsynth_scene::io::atomic_write::{remove_pending_temporaries, write_atomically};
use imsynth_scene::FileError;

fn entries(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into())
        .collect();
    v.sort();
    v
}

#[test]
fn pending_temporaries_are_removed_on_request() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("pending_temporaries");
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    let target = dir.join("a.bin");
    let mut seen = Vec::new();
    let mut removed = 0;
    let result: Result<(), FileError> = write_atomically(&target, |w| {
        w.write_all(b"partial")
            .and_then(|()| w.flush())
            .map_err(FileError::on("write", &target))?;
        seen = entries(&dir);
        // What the signal handler does while a write is under way.
        removed = remove_pending_temporaries();
        Ok(())
    });
    assert_eq!(removed, 1);
    assert_eq!(seen.len(), 1, "the temporary existed: {seen:?}");
    assert!(seen[0].starts_with(".a.bin.") && seen[0].ends_with(".tmp"));
    // The rename then fails (its temporary is gone) and nothing is left behind.
    assert!(result.is_err());
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    assert_eq!(
        remove_pending_temporaries(),
        0,
        "nothing pending after the write"
    );
    fs::remove_dir_all(dir).unwrap();
}
