//! `imsynth reference`: a passing check exits 0, a failing one 1 with the failure files named,
//! updating from the CPU backend or under CI (`CI=true`) is refused (2) and writes nothing, a
//! missing set is an I/O error (74), a set without scenes is bad data (65).

mod common;

use std::path::{Path, PathBuf};

use common::{assert_code, assert_fails, imsynth, s};

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/reference")
}

#[test]
fn check_of_one_shipped_scene_exits_0() {
    let failures = common::scratch("cli_reference", "pass");
    let args = [
        "reference",
        "--check",
        "--dir",
        &s(&reference_dir()),
        "--only",
        "cabinet",
        "--failures",
        &s(&failures),
    ];
    let run = imsynth(&args, &[("IMSYNTH_VALIDATION", "1")]);
    assert_code(&run, 0);
    assert!(
        run.stdout.contains("ok      cabinet (zbuffer on gpu)"),
        "{}",
        run.stdout
    );
    assert!(run.stdout.contains("checked 1 scenes"), "{}", run.stdout);
}

#[test]
fn failing_check_exits_1_and_names_the_failure_files() {
    let dir = common::scratch("cli_reference", "fail");
    let scene = reference_dir().join("cavalier.toml");
    let index = format!(
        "[[scene]]\nname = \"cavalier\"\nscene = '{}'\n",
        scene.display()
    );
    std::fs::write(dir.join("index.toml"), index).unwrap();
    // The reference of another scene: same size, different picture, stamped with this
    // scene file's hash (a changed scene file fails on its own, before the pixels).
    let other = imsynth_scene::io::exr::read_exr(&reference_dir().join("cabinet.exr")).unwrap();
    let meta = imsynth_scene::io::exr::ExrMetadata {
        device: "test".into(),
        driver: "test".into(),
        scene_hash: imsynth_scene::format::load_scene(&scene, &Default::default())
            .unwrap()
            .source_hash,
        version: "0".into(),
    };
    imsynth_scene::io::exr::write_exr(&dir.join("cavalier.exr"), &other.framebuffer, &meta)
        .unwrap();
    let failures = dir.join("failures");
    let args = [
        "reference",
        "--check",
        "--dir",
        &s(&dir),
        "--failures",
        &s(&failures),
    ];
    let run = imsynth(&args, &[]);
    assert_code(&run, 1);
    assert!(run.stdout.contains("FAIL    cavalier"), "{}", run.stdout);
    assert!(run.stdout.contains("id: "), "{}", run.stdout);
    assert!(
        run.stdout.contains(&s(&failures.join("cavalier.heat.png"))),
        "{}",
        run.stdout
    );
    assert!(failures.join("cavalier.exr").exists());
}

#[test]
fn update_from_cpu_is_refused_and_missing_set_is_74() {
    let dir = common::scratch("cli_reference", "refuse");
    std::fs::write(dir.join("index.toml"), "[[scene]]\nname = \"x\"\n").unwrap();
    let args = [
        "reference",
        "--update",
        "--backend",
        "cpu",
        "--dir",
        &s(&dir),
    ];
    assert_fails(&imsynth(&args, &[("CI", "")]), 2, &["CPU backend"]);
    let missing = dir.join("nothing");
    assert_fails(
        &imsynth(&["reference", "--check", "--dir", &s(&missing)], &[]),
        74,
        &["index.toml"],
    );
}

#[test]
fn frame_past_the_scene_clock_is_an_index_error() {
    let dir = common::scratch("cli_reference", "frame");
    let scene = reference_dir().join("deformations.toml");
    let index = format!(
        "[[scene]]\nname = \"deformations\"\nscene = '{}'\nframe = 9\n",
        scene.display()
    );
    std::fs::write(dir.join("index.toml"), index).unwrap();
    let args = [
        "reference",
        "--check",
        "--dir",
        &s(&dir),
        "--backend",
        "cpu",
    ];
    assert_fails(
        &imsynth(&args, &[]),
        65,
        &[
            "index.toml",
            "scene 'deformations'.frame",
            "frame 9 is past the 4 frame(s)",
        ],
    );
}

#[test]
fn update_under_ci_is_refused_and_writes_nothing() {
    let dir = common::scratch("cli_reference", "ci");
    let scene = reference_dir().join("cabinet.toml");
    let index = format!(
        "[[scene]]\nname = \"cabinet\"\nscene = '{}'\n",
        scene.display()
    );
    std::fs::write(dir.join("index.toml"), index).unwrap();
    let args = ["reference", "--update", "--dir", &s(&dir)];
    for ci in ["true", "1"] {
        assert_fails(
            &imsynth(&args, &[("CI", ci), ("IMSYNTH_VALIDATION", "1")]),
            2,
            &[&format!("CI={ci}"), "never updated under CI"],
        );
        assert!(
            !dir.join("cabinet.exr").exists(),
            "CI={ci} wrote a reference"
        );
    }
}

/// Issue 11 item 13: a check of an index without scenes passed with "checked 0 scenes".
#[test]
fn check_of_an_index_without_scenes_fails() {
    let dir = common::scratch("cli_reference", "empty");
    std::fs::write(dir.join("index.toml"), "# no scenes yet\n").unwrap();
    let run = imsynth(&["reference", "--check", "--dir", &s(&dir)], &[]);
    assert_fails(&run, 65, &["index.toml", "no [[scene]] entries"]);
    assert!(!run.stdout.contains("checked 0 scenes"), "{}", run.stdout);
}
