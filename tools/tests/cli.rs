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
