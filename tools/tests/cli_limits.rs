//! Sizes and inputs the command line refuses with one line and its exit code instead of
//! aborting, hanging or filling memory (issue 11 items 4, 5, 6): input files that are not
//! regular files or are over their cap, requests over the host memory budget
//! (`IMSYNTH_MEMORY_BUDGET`), sizes whose counts overflow (docs/cli.md, "Limits").

mod common;

use std::fs::File;
use std::path::{Path, PathBuf};

use common::{assert_fails, imsynth, s, write};

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli_limits", name)
}

/// The camera every scene here needs.
const CAMERA: &str = "[camera]\nlook_at = { eye = [0, 1, 4], target = [0, 0, 0] }\n\n";

/// A scene of one `obj` object at `path`.
fn obj_scene(dir: &Path, path: &str) -> String {
    write(
        dir,
        "obj.toml",
        &format!("{CAMERA}[[objects]]\nkind = \"obj\"\npath = \"{path}\"\n"),
    )
}

/// A scene whose material's texture is `path`.
fn texture_scene(dir: &Path, path: &str) -> String {
    write(
        dir,
        "texture.toml",
        &format!(
            "{CAMERA}[[materials]]\nname = \"t\"\ntexture = \"{path}\"\n\n\
             [[objects]]\nkind = \"cube\"\nmaterial = \"t\"\n"
        ),
    )
}

/// A sparse file of `len` bytes (no blocks written: cheap at any size).
fn sparse(dir: &Path, name: &str, len: u64) -> String {
    let path = dir.join(name);
    File::create(&path).unwrap().set_len(len).unwrap();
    s(&path)
}

const SPEC: &str =
    "[[deform]]\nkind = \"twist\"\naxis = \"y\"\nf = { shape = \"linear\", slope = 1 }\n";

#[test]
fn dev_zero_is_refused_as_every_kind_of_input() {
    let dir = scratch("dev_zero");
    let out = s(&dir.join("out.exr"));
    let not_regular = "not a regular file (a device)";
    // In a scene: the object's or material's field is named (bad scene, 65).
    let scene = obj_scene(&dir, "/dev/zero");
    let run = imsynth(&["render", &scene, "--backend", "cpu", "--out", &out], &[]);
    assert_fails(&run, 65, &["objects[0].path", "'/dev/zero'", not_regular]);
    let scene = texture_scene(&dir, "/dev/zero");
    let run = imsynth(&["render", &scene, "--backend", "cpu", "--out", &out], &[]);
    assert_fails(
        &run,
        65,
        &["materials[0].texture", "'/dev/zero'", not_regular],
    );
    // On the command line: a file that cannot be read (74).
    let spec = write(&dir, "spec.toml", SPEC);
    let obj = s(&dir.join("out.obj"));
    let run = imsynth(
        &[
            "deform",
            "/dev/zero",
            "--spec",
            &spec,
            "--out",
            &obj,
            "--backend",
            "cpu",
        ],
        &[],
    );
    assert_fails(&run, 74, &["cannot read '/dev/zero'", not_regular]);
    let run = imsynth(&["diff", "/dev/zero", "/dev/zero"], &[]);
    assert_fails(&run, 74, &["cannot read '/dev/zero'", not_regular]);
    let png = s(&dir.join("out.png"));
    let run = imsynth(
        &[
            "image",
            "/dev/zero",
            "--op",
            "gray",
            "--out",
            &png,
            "--backend",
            "cpu",
        ],
        &[],
    );
    assert_fails(&run, 74, &["cannot read '/dev/zero'", not_regular]);
    let run = imsynth(
        &["render", "/dev/zero", "--backend", "cpu", "--out", &out],
        &[],
    );
    assert_fails(&run, 74, &["cannot read scene '/dev/zero'", not_regular]);
}

#[test]
fn a_fifo_is_refused_without_waiting_for_a_writer() {
    let dir = scratch("fifo");
    let fifo = dir.join("in.exr");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    // Should the binary open the FIFO, this writer lets its open return and sends EOF, so the
    // test fails on the message instead of hanging. (It stays blocked, harmlessly, otherwise.)
    let writer = fifo.clone();
    std::thread::spawn(move || drop(File::options().write(true).open(writer)));
    let run = imsynth(&["diff", &s(&fifo), &s(&fifo)], &[]);
    assert_fails(&run, 74, &["cannot read", "not a regular file (a FIFO)"]);
    let scene = obj_scene(&dir, &s(&fifo));
    let out = s(&dir.join("out.exr"));
    let run = imsynth(&["render", &scene, "--backend", "cpu", "--out", &out], &[]);
    assert_fails(
        &run,
        65,
        &["objects[0].path", "not a regular file (a FIFO)"],
    );
}

#[test]
fn files_over_their_cap_are_refused_before_reading() {
    let dir = scratch("oversized");
    // One byte over each documented cap (docs/cli.md, "Input files").
    let obj = sparse(&dir, "big.obj", (1 << 30) + 1);
    let spec = write(&dir, "spec.toml", SPEC);
    let out = s(&dir.join("out.obj"));
    let run = imsynth(
        &[
            "deform",
            &obj,
            "--spec",
            &spec,
            "--out",
            &out,
            "--backend",
            "cpu",
        ],
        &[],
    );
    assert_fails(
        &run,
        65,
        &[
            "big.obj",
            "1073741825 bytes, over the limit of 1073741824 bytes for an OBJ file",
        ],
    );
    let exr = sparse(&dir, "big.exr", 48 * 16384 * 16384 + 1);
    let run = imsynth(&["diff", &exr, &exr], &[]);
    assert_fails(
        &run,
        65,
        &[
            "big.exr",
            "12884901889 bytes, over the limit of 12884901888",
        ],
    );
    let scene = sparse(&dir, "big.toml", (64 << 20) + 1);
    let run = imsynth(&["render", &scene, "--backend", "cpu"], &[]);
    assert_fails(
        &run,
        65,
        &["big.toml", "67108865 bytes, over the limit of 67108864"],
    );
}

#[test]
fn u32_max_divisions_are_refused_not_wrapped() {
    // (2^32)^2 vertices wrapped to 0 in u64 and passed the check; the process then allocated
    // until it aborted.
    let dir = scratch("divisions");
    let out = s(&dir.join("x.obj"));
    let run = imsynth(
        &[
            "mesh",
            "bilinear",
            "corners=[[0,0,0],[1,0,0],[0,1,0],[1,1,0]]",
            "div_u=4294967295",
            "div_v=4294967295",
            "--out",
            &out,
        ],
        &[],
    );
    assert_fails(
        &run,
        65,
        &["18446744073709551616 vertices exceed the limit of 67108864"],
    );
    assert!(!dir.join("x.obj").exists());
}

#[test]
fn requests_over_the_memory_budget_name_the_bytes_needed() {
    let dir = scratch("budget");
    let out = s(&dir.join("big.exr"));
    let budget = [("IMSYNTH_MEMORY_BUDGET", "64M")];
    // 16384^2 pixels at 120 bytes (framebuffer and EXR encoding), before any is rendered.
    let run = imsynth(
        &[
            "render",
            "--width",
            "16384",
            "--height",
            "16384",
            "--backend",
            "cpu",
            "--out",
            &out,
        ],
        &budget,
    );
    assert_fails(
        &run,
        65,
        &[
            "a 16384x16384 render (framebuffer and EXR encoding) needs 32212254720 bytes (30.0 GiB)",
            "over the budget of 67108864 bytes (64.0 MiB; IMSYNTH_MEMORY_BUDGET sets it)",
        ],
    );
    // heightfield levels = 13: 8193^2 heights of 8 bytes (then 67 M vertices).
    let obj = s(&dir.join("hf.obj"));
    let run = imsynth(
        &["mesh", "heightfield", "levels=13", "--out", &obj],
        &budget,
    );
    assert_fails(
        &run,
        65,
        &[
            "8193x8193 samples needs 537001992 bytes",
            "budget of 67108864 bytes",
        ],
    );
    // A sphere within the vertex limit but over a budget of 1 MiB: 64 bytes a vertex.
    let run = imsynth(
        &["mesh", "sphere", "npv=130", "nph=127", "--out", &obj],
        &[("IMSYNTH_MEMORY_BUDGET", "1M")],
    );
    assert_fails(
        &run,
        65,
        &[
            "a sphere mesh of 16638 vertices needs 1064832 bytes",
            "budget of 1048576 bytes",
        ],
    );
    // The same sphere under a budget of 2 MiB is written.
    let run = imsynth(
        &["mesh", "sphere", "npv=130", "nph=127", "--out", &obj],
        &[("IMSYNTH_MEMORY_BUDGET", "2M")],
    );
    common::assert_code(&run, 0);
}

#[test]
fn a_bad_memory_budget_is_a_usage_error_naming_the_variable() {
    let dir = scratch("bad_budget");
    let obj = s(&dir.join("c.obj"));
    for bad in ["12X", "0", "", "1.5G"] {
        let run = imsynth(
            &["mesh", "cube", "--out", &obj],
            &[("IMSYNTH_MEMORY_BUDGET", bad)],
        );
        assert_fails(
            &run,
            2,
            &[
                &format!("IMSYNTH_MEMORY_BUDGET={bad:?} is not accepted"),
                "K, M, G or T",
            ],
        );
    }
}
