//! The built `imsynth` binary: exit codes (DESIGN §8), one-line errors, and renders on the CPU
//! and the GPU (lavapipe in CI; the GPU tests fail, not skip, without a Vulkan device).

mod common;

use common::{assert_code, assert_fails, imsynth, write, Run, TINY};
use imsynth_scene::format::source_hash;
use imsynth_scene::io::exr::{read_exr, ATTR_DEVICE, ATTR_DRIVER, ATTR_SCENE_HASH, ATTR_VERSION};

fn scratch(name: &str) -> std::path::PathBuf {
    common::scratch("cli", name)
}

#[test]
fn usage_errors_exit_2_with_one_line() {
    let cases: &[(&[&str], &str)] = &[
        (&["render", "--bogus"], "--bogus"),
        (&["render", "--width", "0"], "--width"),
        (&["render", "--height", "100000"], "--height"),
        (&["render", "--backend", "quantum"], "quantum"),
        (&["render", "--shading", "toon"], "toon"),
        (&["frobnicate"], "frobnicate"),
        (
            &["render", "--out", "picture.png"],
            "--out must name an .exr file",
        ),
        (
            &["render", "--backend", "cpu", "--device", "0"],
            "--device only applies to --backend gpu",
        ),
        (&["render", "a.toml", "b.toml"], "b.toml"),
        (&["render", "--renderer", "radiosity"], "radiosity"),
        (
            &["render", "--max-depth", "2"],
            "only apply to --renderer raytrace",
        ),
        (
            &["render", "--renderer", "raytrace", "--max-depth", "9"],
            "0..=8",
        ),
        (
            &["render", "--renderer", "raytrace", "--gpu-from", "clip"],
            "--gpu-from only applies to --renderer zbuffer on --backend gpu",
        ),
        (
            &["render", "--backend", "cpu", "--gpu-from", "raster"],
            "--gpu-from only applies",
        ),
        (&["render", "--gpu-from", "shadow"], "shadow"),
        (&["profile"], "KERNEL"),
        (&["profile", "zbuffer", "-n", "0"], "--runs"),
        (
            &["profile", "zbuffer", "nosuchscene"],
            "neither a built-in scene (small, large) nor a scene file",
        ),
        (
            &["profile", "zbuffer", "small", "--no-shadows"],
            "only apply to profile raytrace",
        ),
        (&["diff", "a.exr"], "<B>"),
        (
            &["diff", "a.exr", "b.exr", "--channels", "W"],
            "unknown channel 'W'",
        ),
        (
            &["diff", "a.exr", "b.exr", "--tolerance", "id=1"],
            "compared exactly",
        ),
        (&["diff", "a.exr", "b.exr", "--tolerance", "R=-1"], "R=-1"),
        (&["reference"], "--check"),
        (&["reference", "--check", "--update"], "--update"),
    ];
    for (args, fragment) in cases {
        assert_fails(&imsynth(args, &[]), 2, &[fragment]);
    }
}

#[test]
fn help_and_version_exit_0() {
    for args in [&["--help"][..], &["render", "--help"], &["--version"]] {
        let run = imsynth(args, &[]);
        assert_eq!(run.code, 0, "{args:?}: {}", run.stderr);
        assert!(!run.stdout.is_empty());
    }
}

#[test]
fn malformed_scene_exits_65_naming_file_line_and_field() {
    let dir = scratch("malformed");
    let scene = write(&dir, "bad.toml", "[camera]\nlook_at = { eye = [0, 0, 3], target = [0, 0, 0] }\n[[objects]]\nkind = \"torus\"\ninner_radius = 0\n");
    let run = imsynth(
        &[
            "render",
            &scene,
            "--backend",
            "cpu",
            "--out",
            &dir.join("o.exr").to_string_lossy(),
        ],
        &[],
    );
    assert_fails(
        &run,
        65,
        &[&format!(
            "{scene}:5:16: objects[0].inner_radius: must be > 0"
        )],
    );
    assert!(!dir.join("o.exr").exists());
    let syntax = write(&dir, "syntax.toml", "[camera\n");
    assert_fails(
        &imsynth(&["render", &syntax, "--backend", "cpu"], &[]),
        65,
        &[&format!("{syntax}:1:")],
    );
}

#[test]
fn values_past_the_accepted_ranges_exit_65_naming_the_field() {
    // Issue 11 item 3: refused at load time (docs/scene-format.md, "Accepted ranges").
    let dir = scratch("ranges");
    let camera = "[camera]\nlook_at = { eye = [0, 0, 3], target = [0, 0, 0] }\n";
    let fov = write(
        &dir,
        "fov.toml",
        &format!("{camera}fov_deg = 1e-30\n[[objects]]\nkind = \"cube\"\n"),
    );
    let far = write(&dir, "far.toml", &format!("{camera}[[objects]]\nkind = \"cube\"\ntransforms = [{{ translate = [1e300, 0, 0] }}]\n"));
    for (scene, place) in [
        (&fov, "3:11: camera.fov_deg: must be in [0.11191, 179.88809]"),
        (&far, "5:14: objects[0].transforms: the transformed bounding box must lie within +-16777216 (2^24)"),
    ] {
        let out = dir.join("o.exr");
        let run = imsynth(&["render", scene, "--backend", "cpu", "--out", &out.to_string_lossy()], &[]);
        assert_fails(&run, 65, &[&format!("{scene}:{place}")]);
        assert!(!out.exists());
    }
}

#[test]
fn a_deformation_past_the_coordinate_range_exits_65_on_both_backends() {
    // A translation by f = 2e7 carries the cube past 2^24; by 1.6e7 it stays inside.
    let dir = scratch("deformed_range");
    let scene = |f: &str| {
        format!("[image]\nwidth = 8\nheight = 8\n[camera]\nlook_at = {{ eye = [0, 0, 3], target = [0, 0, 0] }}\n[[objects]]\nkind = \"cube\"\ndeform = [{{ kind = \"translation\", f = {f}, g = 0 }}]\n")
    };
    let past = write(&dir, "past.toml", &scene("2e7"));
    let inside = write(&dir, "inside.toml", &scene("1.6e7"));
    for backend in ["cpu", "gpu"] {
        let out = dir.join(format!("{backend}.exr"));
        let out = out.to_string_lossy();
        let run = imsynth(&["render", &past, "--backend", backend, "--out", &out], &[]);
        assert_fails(
            &run,
            65,
            &[
                "objects[0]",
                "frame 0",
                "deformed position of vertex",
                "lies outside +-16777216 (2^24)",
            ],
        );
        let run = imsynth(
            &["render", &inside, "--backend", backend, "--out", &out],
            &[],
        );
        assert_code(&run, 0);
    }
}

#[test]
fn missing_obj_exits_65() {
    let dir = scratch("missing-obj");
    let scene = write(&dir, "s.toml", "[camera]\nlook_at = { eye = [0, 0, 3], target = [0, 0, 0] }\n[[objects]]\nkind = \"obj\"\npath = \"models/none.obj\"\n");
    let run = imsynth(
        &[
            "render",
            &scene,
            "--backend",
            "cpu",
            "--out",
            &dir.join("o.exr").to_string_lossy(),
        ],
        &[],
    );
    assert_fails(
        &run,
        65,
        &[&format!("{scene}:5:8: objects[0].path:"), "none.obj"],
    );
}

#[test]
fn missing_scene_file_exits_74() {
    let dir = scratch("missing-scene");
    let scene = dir.join("nothing.toml");
    assert_fails(
        &imsynth(
            &["render", &scene.to_string_lossy(), "--backend", "cpu"],
            &[],
        ),
        74,
        &["cannot read scene", "nothing.toml"],
    );
}

#[test]
fn unwritable_output_exits_74() {
    let run = imsynth(
        &[
            "render",
            "--backend",
            "cpu",
            "--width",
            "8",
            "--height",
            "8",
            "--out",
            "/proc/imsynth/out.exr",
        ],
        &[],
    );
    assert_fails(&run, 74, &["/proc/imsynth"]);
}

#[test]
fn no_vulkan_driver_exits_69() {
    let env = [
        ("VK_DRIVER_FILES", "/nonexistent/icd.json"),
        ("VK_ICD_FILENAMES", "/nonexistent/icd.json"),
    ];
    assert_fails(&imsynth(&["devices"], &env), 69, &[]);
    let dir = scratch("no-driver");
    let out = dir.join("o.exr");
    assert_fails(
        &imsynth(
            &[
                "render",
                "--width",
                "8",
                "--height",
                "8",
                "--out",
                &out.to_string_lossy(),
            ],
            &env,
        ),
        69,
        &[],
    );
    assert!(!out.exists());
}

#[test]
fn unknown_device_exits_69() {
    let dir = scratch("unknown-device");
    let out = dir.join("o.exr");
    let run = imsynth(
        &[
            "render",
            "--device",
            "no-such-gpu-xyz",
            "--width",
            "8",
            "--height",
            "8",
            "--out",
            &out.to_string_lossy(),
        ],
        &[],
    );
    assert_fails(&run, 69, &["no-such-gpu-xyz"]);
}

/// Renders TINY with `renderer` on `backend` (plus `extra` options) and checks the EXR has all
/// ten channels and the header; returns the run and the EXR's path.
fn render_tiny(
    renderer: &str,
    backend: &str,
    extra: &[&str],
    env: &[(&str, &str)],
) -> (Run, std::path::PathBuf) {
    let dir = scratch(&format!("tiny-{renderer}-{backend}{}", extra.join("")));
    let scene = write(&dir, "tiny.toml", TINY);
    let out = dir.join("nested").join("tiny.exr");
    let run = imsynth(
        &[
            &[
                "render",
                &scene,
                "--renderer",
                renderer,
                "--backend",
                backend,
            ],
            extra,
            &["--png", "--out", &out.to_string_lossy()],
        ]
        .concat(),
        env,
    );
    assert_code(&run, 0);
    assert!(run.stdout.contains("device: "), "{}", run.stdout);
    assert!(
        run.stdout.contains(&format!("wrote {}", out.display())),
        "{}",
        run.stdout
    );
    let image = read_exr(&out).unwrap();
    let fb = &image.framebuffer;
    assert_eq!((fb.width, fb.height), (24, 16));
    assert_eq!(fb.len(), 24 * 16);
    for attr in [ATTR_DEVICE, ATTR_DRIVER, ATTR_VERSION] {
        assert!(
            image.attributes.get(attr).is_some_and(|v| !v.is_empty()),
            "{attr}: {:?}",
            image.attributes
        );
    }
    let hash = format!("fnv1a64:{:016x}", source_hash(TINY.as_bytes()));
    assert_eq!(image.attributes.get(ATTR_SCENE_HASH), Some(&hash));
    assert_eq!(
        image::image_dimensions(out.with_extension("png")).unwrap(),
        (24, 16)
    );
    let mut left: Vec<_> = std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    left.sort();
    assert_eq!(left, ["tiny.exr", "tiny.png"], "no temporary files remain");
    (run, out)
}

#[test]
fn cpu_render_of_tiny_scene_writes_exr_with_all_channels() {
    let (run, _) = render_tiny("zbuffer", "cpu", &[], &[]);
    assert!(
        run.stdout
            .contains("CPU reference (imsynth-kernel zbuffer)"),
        "{}",
        run.stdout
    );
}

#[test]
fn gpu_render_of_tiny_scene_writes_exr_with_all_channels() {
    let (run, _) = render_tiny("zbuffer", "gpu", &[], &[("IMSYNTH_VALIDATION", "1")]);
    assert!(!run.stdout.contains("CPU reference"), "{}", run.stdout);
    assert!(
        !run.stderr.contains("validation layer reported"),
        "{}",
        run.stderr
    );
}

#[test]
fn gpu_from_each_stage_gives_the_all_gpu_visibility() {
    let env = [("IMSYNTH_VALIDATION", "1")];
    let all_gpu = read_exr(&render_tiny("zbuffer", "gpu", &[], &env).1).unwrap();
    for stage in ["clip", "raster", "resolve"] {
        let (_, out) = render_tiny("zbuffer", "gpu", &["--gpu-from", stage], &env);
        let split = read_exr(&out).unwrap();
        assert_eq!(split.framebuffer.prim, all_gpu.framebuffer.prim, "{stage}");
        assert_eq!(
            split.framebuffer.depth, all_gpu.framebuffer.depth,
            "{stage}"
        );
        assert!(
            split.framebuffer.prim.iter().any(|&p| p != 0),
            "{stage}: the tiny scene covers pixels"
        );
    }
}

#[test]
fn cpu_ray_trace_of_tiny_scene_writes_exr_with_all_channels() {
    let options = ["--max-depth", "2", "--no-shadows"];
    let (run, _) = render_tiny("raytrace", "cpu", &options, &[]);
    assert!(
        run.stdout
            .contains("CPU reference (imsynth-kernel raytrace)"),
        "{}",
        run.stdout
    );
}

#[test]
fn gpu_ray_trace_of_tiny_scene_writes_exr_with_all_channels() {
    let (run, _) = render_tiny("raytrace", "gpu", &[], &[("IMSYNTH_VALIDATION", "1")]);
    assert!(!run.stdout.contains("CPU reference"), "{}", run.stdout);
    assert!(
        !run.stderr.contains("validation layer reported"),
        "{}",
        run.stderr
    );
}

#[test]
fn ray_tracer_rejects_bad_materials_with_65() {
    let dir = scratch("bad-material");
    let scene = write(
        &dir,
        "s.toml",
        "[camera]\nlook_at = { eye = [0, 0, 3], target = [0, 0, 0] }\n\
         [[materials]]\nname = \"m\"\nreflectivity = 0.7\ntransparency = 0.6\n\
         [[objects]]\nkind = \"cube\"\nmaterial = \"m\"\n",
    );
    let out = dir.join("o.exr").to_string_lossy().into_owned();
    for backend in ["cpu", "gpu"] {
        let args = [
            "render",
            &scene,
            "--renderer",
            "raytrace",
            "--backend",
            backend,
        ];
        let run = imsynth(&[&args[..], &["--out", &out]].concat(), &[]);
        assert_fails(&run, 65, &["reflectivity + transparency"]);
    }
}

#[test]
fn default_scene_renders_with_overrides() {
    let dir = scratch("default");
    let out = dir.join("d.exr");
    let run = imsynth(
        &[
            "render",
            "--backend",
            "cpu",
            "--width",
            "48",
            "--height",
            "27",
            "--shading",
            "gouraud",
            "--out",
            &out.to_string_lossy(),
        ],
        &[],
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let image = read_exr(&out).unwrap();
    assert_eq!(
        (image.framebuffer.width, image.framebuffer.height),
        (48, 27)
    );
    let hash = format!(
        "fnv1a64:{:016x}",
        source_hash(imsynth_scene::format::DEFAULT_SCENE_TOML.as_bytes())
    );
    assert_eq!(image.attributes.get(ATTR_SCENE_HASH), Some(&hash));
}

#[test]
fn devices_lists_each_device_with_driver_and_limits() {
    let run = imsynth(&["devices"], &[]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    for field in [
        "0: ",
        "driver: ",
        "maxStorageBufferRange",
        "maxMemoryAllocationSize",
        "maxComputeWorkGroupCount",
        "shaderBufferInt64Atomics",
    ] {
        assert!(
            run.stdout.contains(field),
            "{field} missing in\n{}",
            run.stdout
        );
    }
}

/// Issue 11 item 12: clap's missing-argument error keeps the arguments' names; bare `imsynth`
/// says what is wrong on one line, then prints the help, all on stderr, exit 2.
#[test]
fn missing_arguments_and_a_missing_command_are_named() {
    assert_fails(
        &imsynth(&["mesh", "sphere"], &[]),
        2,
        &["the following required arguments were not provided: --out <OUT>"],
    );
    let bare = imsynth(&[], &[]);
    assert_code(&bare, 2);
    assert!(bare.stdout.is_empty(), "{}", bare.stdout);
    assert!(
        bare.stderr.starts_with("imsynth: error: no command given"),
        "{}",
        bare.stderr
    );
    assert!(
        bare.stderr.contains("Usage:") && bare.stderr.contains("render"),
        "{}",
        bare.stderr
    );
}

/// Issue 11 item 12 and issue 12 item 7: `imsynth mesh` creates a missing output folder;
/// an output it cannot create is reported by the `--out` path, not a temporary name; the
/// help lists the kinds with their parameters.
#[test]
fn mesh_creates_its_folder_and_reports_the_out_path() {
    let dir = scratch("mesh-out");
    let out = dir.join("new").join("deeper").join("c.obj");
    let run = imsynth(&["mesh", "cube", "--out", &out.to_string_lossy()], &[]);
    assert_code(&run, 0);
    assert!(out.is_file());
    // A folder that cannot be made (a file is in the way): the error names the path asked for.
    let blocked = dir.join("new").join("deeper").join("c.obj").join("x.obj");
    let run = imsynth(&["mesh", "cube", "--out", &blocked.to_string_lossy()], &[]);
    assert_fails(&run, 74, &[&dir.join("new/deeper/c.obj").to_string_lossy()]);
    assert!(!run.stderr.contains(".tmp"), "{}", run.stderr);
    let help = imsynth(&["mesh", "--help"], &[]);
    assert_code(&help, 0);
    for line in [
        "sphere: center, radius, npv, nph",
        "obj: path (required)",
        "terrain:",
    ] {
        assert!(help.stdout.contains(line), "{line}: {}", help.stdout);
    }
}

/// Issue 11 item 12: OBJ lines the parser rejects are named by file and line, and classic
/// Mac OS line ends are reported as such.
#[test]
fn obj_parse_errors_name_file_and_line() {
    let dir = scratch("obj-lines");
    let cases = [
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 x 1\nf 1 2 3\n",
            "bad.obj: line 4: OBJ parse error",
        ),
        (
            "v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r",
            "bad.obj: line 1: a carriage return without a line feed",
        ),
    ];
    for (text, fragment) in cases {
        let obj = write(&dir, "bad.obj", text);
        let scene = write(
            &dir,
            "s.toml",
            "[camera]\nlook_at = { eye = [0, 0, 3], target = [0, 0, 0] }\n[[objects]]\nkind = \"obj\"\npath = \"bad.obj\"\n",
        );
        let out = dir.join("o.exr").to_string_lossy().into_owned();
        let run = imsynth(&["render", &scene, "--backend", "cpu", "--out", &out], &[]);
        assert_fails(&run, 65, &[fragment]);
        let spec = write(&dir, "spec.toml", "[[deform]]\nkind = \"twist\"\nf = 0.5\n");
        let deformed = dir.join("d.obj").to_string_lossy().into_owned();
        let run = imsynth(
            &[
                "deform",
                &obj,
                "--spec",
                &spec,
                "--out",
                &deformed,
                "--backend",
                "cpu",
            ],
            &[],
        );
        assert_fails(&run, 65, &[fragment]);
        let _ = std::fs::remove_file(obj);
    }
}

/// Issue 11 item 14: two runs of one command write the same bytes: EXR (its `imsynth.*`
/// header attributes in a fixed order), PNG and OBJ.
#[test]
fn outputs_are_byte_identical_across_runs() {
    let dir = scratch("bytes");
    let scene = write(&dir, "tiny.toml", TINY);
    let cube = dir.join("cube.obj").to_string_lossy().into_owned();
    let spec = write(
        &dir,
        "twist.toml",
        "[[deform]]\nkind = \"twist\"\nf = 0.5\n",
    );
    let mut runs = Vec::new();
    // Three runs: a HashMap's order of four attributes repeats by chance 1 time in 24.
    for i in 0..3 {
        let out = dir.join(format!("r{i}.exr")).to_string_lossy().into_owned();
        let mesh = dir.join(format!("m{i}.obj")).to_string_lossy().into_owned();
        let deformed = dir.join(format!("d{i}.obj")).to_string_lossy().into_owned();
        let render = ["render", &scene, "--backend", "cpu", "--png", "--out", &out];
        assert_code(&imsynth(&render, &[]), 0);
        assert_code(&imsynth(&["mesh", "torus", "--out", &mesh], &[]), 0);
        assert_code(&imsynth(&["mesh", "cube", "--out", &cube], &[]), 0);
        let deform = [
            "deform",
            &cube,
            "--spec",
            &spec,
            "--out",
            &deformed,
            "--backend",
            "cpu",
        ];
        assert_code(&imsynth(&deform, &[]), 0);
        let read = |p: &std::path::Path| std::fs::read(p).unwrap();
        let exr = std::path::PathBuf::from(&out);
        runs.push([
            read(&exr),
            read(&exr.with_extension("png")),
            read(std::path::Path::new(&mesh)),
            read(std::path::Path::new(&deformed)),
        ]);
    }
    for (i, run) in runs.iter().enumerate().skip(1) {
        for (k, name) in ["EXR", "PNG", "mesh OBJ", "deformed OBJ"]
            .iter()
            .enumerate()
        {
            assert!(
                run[k] == runs[0][k],
                "run {i}: the {name} bytes differ from run 0"
            );
        }
    }
}

/// Issue 11 item 15: the EXR and PNG of a run are a set: when the PNG cannot be written (here
/// a folder is in its place) the old EXR is kept, and no temporary file remains.
#[test]
fn a_failed_png_leaves_the_previous_exr_in_place() {
    let dir = scratch("pairs");
    let scene = write(&dir, "tiny.toml", TINY);
    let out = dir.join("o.exr");
    std::fs::write(&out, b"the previous render").unwrap();
    std::fs::create_dir(dir.join("o.png")).unwrap();
    let run = imsynth(
        &[
            "render",
            &scene,
            "--backend",
            "cpu",
            "--png",
            "--out",
            &out.to_string_lossy(),
        ],
        &[],
    );
    assert_fails(&run, 74, &["o.png", "not a regular file"]);
    assert_eq!(std::fs::read(&out).unwrap(), b"the previous render");
    let mut left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["o.exr", "o.png", "tiny.toml"]);
}

/// Issue 11 item 15: of concurrent runs to one `--out`, the EXR and PNG left behind come from
/// the same run (each run has its own width, so a mixed pair shows as two sizes).
#[test]
fn concurrent_runs_to_one_out_leave_a_matching_pair() {
    let dir = scratch("concurrent");
    let scene = write(&dir, "tiny.toml", TINY);
    let out = dir.join("o.exr");
    let runs: Vec<_> = (0..12_u32)
        .map(|i| {
            std::process::Command::new(env!("CARGO_BIN_EXE_imsynth"))
                .args(["render", &scene, "--backend", "cpu", "--png"])
                .args(["--width", &(24 + i).to_string()])
                .args(["--out", &out.to_string_lossy()])
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut run in runs {
        assert!(run.wait().unwrap().success());
    }
    let exr = read_exr(&out).unwrap().framebuffer;
    let (w, h) = image::image_dimensions(out.with_extension("png")).unwrap();
    assert_eq!(
        (exr.width, exr.height),
        (w, h),
        "the EXR and PNG are of different runs"
    );
}

/// Issue 11 item 15: SIGTERM and SIGINT end a run with 128 + the signal's number (the
/// handler that removes the temporary files ran) and leave no temporary file. The delays
/// count from the handler's installation; the render takes seconds (11 s on 2 cores), so
/// every signal arrives while it runs.
#[test]
fn signals_end_a_render_without_leaving_temporaries() {
    let dir = scratch("signals");
    let scene = write(
        &dir,
        "big.toml",
        &TINY
            .replace("width = 24", "width = 2400")
            .replace("height = 16", "height = 1800"),
    );
    let out = dir.join("o.exr").to_string_lossy().into_owned();
    let mut interrupted = 0;
    for (i, delay_ms) in [0_u64, 50, 150, 300, 600].into_iter().enumerate() {
        let (signal, code) = if i % 2 == 0 {
            ("TERM", 143)
        } else {
            ("INT", 130)
        };
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_imsynth"))
            .args([
                "render",
                &scene,
                "--renderer",
                "raytrace",
                "--backend",
                "cpu",
            ])
            .args(["--png", "--out", &out])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // From the moment the handler is installed (the process catches both signals).
        let caught = |pid: u32| {
            let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
            let mask = status
                .lines()
                .find_map(|l| l.strip_prefix("SigCgt:"))
                .map(|m| u64::from_str_radix(m.trim(), 16).unwrap())
                .unwrap();
            mask & 0x4002 == 0x4002 // bits 1 and 14: SIGINT (2) and SIGTERM (15)
        };
        let start = std::time::Instant::now();
        while !caught(child.id()) {
            assert!(
                start.elapsed().as_secs() < 30,
                "no signal handler after 30 s"
            );
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let kill = std::process::Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let status = child.wait().unwrap();
        assert_eq!(
            status.code(),
            Some(code),
            "SIG{signal} after {delay_ms} ms: {status}"
        );
        interrupted += 1;
        let temporaries: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect();
        assert!(
            temporaries.is_empty(),
            "after {delay_ms} ms: {temporaries:?}"
        );
    }
    assert_eq!(interrupted, 5);
}
