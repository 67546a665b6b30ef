//! Helpers of the CLI tests (`tests/cli*.rs`): run the built binary, scratch folders, the
//! one-line error assertion, a tiny scene.

#![allow(dead_code)] // Each test file uses its own subset.

pub mod xvfb;

use std::path::{Path, PathBuf};
use std::process::Command;

/// A small scene (a Phong sphere and a flat cube, one directional light) that renders in
/// milliseconds everywhere.
pub const TINY: &str = "[image]\nwidth = 24\nheight = 16\n\n[camera]\nlook_at = { eye = [0, 1, 4], target = [0, 0, 0] }\n\n\
                        [[lights]]\nkind = \"directional\"\ndirection = [0, -1, -1]\n\n\
                        [[objects]]\nkind = \"sphere\"\nshading = \"phong\"\n\n[[objects]]\nkind = \"cube\"\nshading = \"flat\"\n\
                        transforms = [{ translate = [1, 0, 0] }]\n";

/// What a run of the binary left.
pub struct Run {
    /// Exit code.
    pub code: i32,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

/// Runs the `imsynth` binary with `args` and extra environment `env` (IMSYNTH_DEVICE unset).
pub fn imsynth(args: &[&str], env: &[(&str, &str)]) -> Run {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_imsynth"));
    // Ten minutes per fence, not the users' 60 s: a cold lavapipe shader compile on a loaded
    // test machine can pass a minute. Tests of the timeout itself set their own value.
    cmd.args(args)
        .env_remove("IMSYNTH_DEVICE")
        .env("IMSYNTH_TIMEOUT_S", "600");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("the imsynth binary runs");
    Run {
        code: out.status.code().expect("exited, not killed"),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A fresh, empty folder `<target tmp>/<group>/<name>`.
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `text` to `dir/name` and returns the path as a string.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

/// `path` as a `&str`-friendly string.
pub fn s(path: &Path) -> String {
    path.to_string_lossy().into_owned()
}

/// Asserts `run` exited with `code`, printing both streams otherwise.
pub fn assert_code(run: &Run, code: i32) {
    assert_eq!(
        run.code, code,
        "stdout:\n{}\nstderr:\n{}",
        run.stdout, run.stderr
    );
}

/// Asserts `run` failed with `code` and exactly one stderr line `imsynth: error: ...`
/// containing every fragment.
pub fn assert_fails(run: &Run, code: i32, fragments: &[&str]) {
    assert_code(run, code);
    let lines: Vec<&str> = run.stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "expected one stderr line, got:\n{}",
        run.stderr
    );
    assert!(lines[0].starts_with("imsynth: error: "), "{}", lines[0]);
    for f in fragments {
        assert!(lines[0].contains(f), "expected {f:?} in {}", lines[0]);
    }
    assert!(!run.stderr.contains("panicked") && !run.stderr.contains("RUST_BACKTRACE"));
}
