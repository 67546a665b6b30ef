//! The reference set in tests/reference (DESIGN §9) on lavapipe, validation on: every scene
//! re-rendered by its renderer matches its reference EXR (integer channels exactly, float
//! channels within imsynth_scene::reference's tolerances); a perturbed reference fails and leaves
//! the current image and heat maps in the failures folder; a missing reference fails; a
//! reference rendered from another version of its scene file fails; neither the CPU backend
//! nor a run under CI (`CI=true`) ever updates references. `IMSYNTH_UPDATE_REFERENCE=1`
//! rewrites the references and the texture (never done by a normal run, refused under CI).

use std::path::{Path, PathBuf};

use imsynth_scene::diff::{Channel, ChannelStats, FirstDifference, Pixel};
use imsynth_scene::io::exr::{read_exr, write_exr, ExrMetadata};
use imsynth_scene::reference::{
    refuse_update_under_ci, run, Outcome, RunOptions, CI_VARIABLE, INDEX_FILE,
};
use imsynth_scene::render::Backend;
use imsynth_vk::{Context, ContextOptions, Validation};

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("reference")
}

/// Whether `IMSYNTH_UPDATE_REFERENCE=1` asks to rewrite the references; panics under CI, where
/// a reference is never regenerated.
fn updating() -> bool {
    let asked = std::env::var("IMSYNTH_UPDATE_REFERENCE").is_ok_and(|v| v == "1");
    if asked {
        let ci = std::env::var(CI_VARIABLE).ok();
        if let Err(e) = refuse_update_under_ci(ci.as_deref()) {
            panic!("IMSYNTH_UPDATE_REFERENCE=1: {e}");
        }
    }
    asked
}

/// A context with the standard validation layer on the device of `IMSYNTH_DEVICE` (lavapipe in
/// CI); panics without one: a GPU test never passes quietly.
fn gpu() -> Context {
    let options = ContextOptions {
        validation: Validation::Standard,
        device: std::env::var("IMSYNTH_DEVICE")
            .ok()
            .filter(|s| !s.is_empty()),
        timeout: imsynth_tests::TEST_TIMEOUT,
        ..ContextOptions::default()
    };
    Context::new(&options).unwrap_or_else(|e| {
        panic!("the reference test needs a Vulkan device with validation layers: {e}")
    })
}

fn assert_validation_clean(ctx: &Context) {
    let v = ctx.validation();
    assert_eq!(
        (v.errors(), v.warnings()),
        (0, 0),
        "validation: {}",
        v.first_message().unwrap_or_default()
    );
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("reference")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The texture `textures/checker.png` of the reference set: 32x32 8-bit sRGB, a checker of
/// 4-pixel cells, cream `(230, 225, 210)` and blue `(40, 60, 160)`, with a red `(220, 40, 30)`
/// 8x8 marker in the top-left corner (u = 0, v = 0) that shows the texture's orientation.
fn checker_texture() -> image::RgbaImage {
    image::RgbaImage::from_fn(32, 32, |x, y| {
        let rgb = if x < 8 && y < 8 {
            [220, 40, 30]
        } else if (x / 4 + y / 4) % 2 == 0 {
            [230, 225, 210]
        } else {
            [40, 60, 160]
        };
        image::Rgba([rgb[0], rgb[1], rgb[2], 255])
    })
}

#[test]
fn committed_checker_texture_matches_its_generator() {
    let path = reference_dir().join("textures/checker.png");
    if updating() {
        checker_texture().save(&path).unwrap();
    }
    let committed = image::open(&path).unwrap().to_rgba8();
    assert!(committed == checker_texture(), "{} differs", path.display());
}

fn options(failures: &Path) -> RunOptions {
    RunOptions {
        update: updating(),
        only: Vec::new(),
        backend: None,
        failures: failures.to_path_buf(),
    }
}

#[test]
fn reference_set_matches_on_lavapipe() {
    let ctx = gpu();
    let failures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/reference-failures");
    let results = run(&reference_dir(), Some(&ctx), &options(&failures), |_| {}).unwrap();
    assert!(results.len() >= 10, "{} scenes", results.len());
    let failed: Vec<String> = results
        .iter()
        .filter(|r| r.outcome.is_failure())
        .map(|r| format!("{}: {:?}", r.scene.name, r.outcome))
        .collect();
    assert!(failed.is_empty(), "failed:\n{}", failed.join("\n"));
    assert_validation_clean(&ctx);
}

/// A one-scene reference set in `dir` pointing at the real scene `name`, with its reference
/// copied and `edit`ed, stamped with the scene file's hash.
fn one_scene_set(
    dir: &Path,
    name: &str,
    edit: impl FnOnce(&mut imsynth_kernel::framebuffer::Framebuffer),
) {
    let scene = reference_dir().join(format!("{name}.toml"));
    let hash = imsynth_scene::format::load_scene(&scene, &Default::default())
        .unwrap()
        .source_hash;
    one_scene_set_with_hash(dir, name, hash, edit);
}

/// As [`one_scene_set`], with the reference stamped with `scene_hash`.
fn one_scene_set_with_hash(
    dir: &Path,
    name: &str,
    scene_hash: u64,
    edit: impl FnOnce(&mut imsynth_kernel::framebuffer::Framebuffer),
) {
    let scene = reference_dir().join(format!("{name}.toml"));
    let index = format!(
        "[[scene]]\nname = \"{name}\"\nscene = '{}'\n",
        scene.display()
    );
    std::fs::write(dir.join(INDEX_FILE), index).unwrap();
    let mut reference = read_exr(&reference_dir().join(format!("{name}.exr"))).unwrap();
    edit(&mut reference.framebuffer);
    let meta = ExrMetadata {
        device: "test".into(),
        driver: "test".into(),
        scene_hash,
        version: "0".into(),
    };
    write_exr(
        &dir.join(format!("{name}.exr")),
        &reference.framebuffer,
        &meta,
    )
    .unwrap();
}

#[test]
fn perturbed_reference_fails_and_writes_current_image_and_heat_maps() {
    let ctx = gpu();
    let dir = scratch("perturbed");
    let failures = dir.join("failures");
    // One object id off by one at (17, 60), and one colour sample off by 1e-3 at (3, 4).
    let (w, at) = (160, 60 * 160 + 17);
    one_scene_set(&dir, "ortho_front", |fb| {
        fb.id[at] += 1;
        fb.color[4 * w + 3][1] += 1e-3;
    });
    let opts = RunOptions {
        update: false,
        ..options(&failures)
    };
    let results = run(&dir, Some(&ctx), &opts, |_| {}).unwrap();
    let Outcome::Failed(diff, written) = &results[0].outcome else {
        panic!("expected a failure, got {:?}", results[0].outcome)
    };
    let id = diff
        .channels
        .iter()
        .find(|c| c.channel == Channel::Id)
        .unwrap();
    let ChannelStats::Uint(u) = &id.stats else {
        panic!("id is an integer channel")
    };
    let current = read_exr(&failures.join("ortho_front.exr")).unwrap();
    assert_eq!(u.differing, 1);
    assert_eq!(
        u.first,
        Some(FirstDifference {
            at: Pixel { x: 17, y: 60 },
            a: current.framebuffer.id[at],
            b: current.framebuffer.id[at] + 1
        })
    );
    let g = diff
        .channels
        .iter()
        .find(|c| c.channel == Channel::G)
        .unwrap();
    assert!(!g.passes());
    for file in [
        "ortho_front.exr",
        "ortho_front.png",
        "ortho_front.reference.png",
        "ortho_front.heat.exr",
        "ortho_front.heat.png",
    ] {
        assert!(written.contains(&failures.join(file)), "{file} not written");
        assert!(failures.join(file).exists(), "{file} missing");
    }
    assert_validation_clean(&ctx);
}

/// A reference rendered from another version of its scene file fails the check, even with
/// the image untouched (issue 19 item 7: it used to be a warning).
#[test]
fn a_changed_scene_file_fails_the_check() {
    let dir = scratch("changed");
    one_scene_set_with_hash(&dir, "isometric", 0x1234, |_| {});
    let opts = RunOptions {
        update: false,
        backend: Some(Backend::Cpu),
        ..options(&dir.join("failures"))
    };
    let results = run(&dir, None, &opts, |_| {}).unwrap();
    let Outcome::SceneChanged(message) = &results[0].outcome else {
        panic!("expected SceneChanged, got {:?}", results[0].outcome)
    };
    assert!(results[0].outcome.is_failure());
    assert!(message.contains("0000000000001234"), "{message}");
    // The same reference with the file's own hash passes: only the hash made it fail.
    one_scene_set(&dir, "isometric", |_| {});
    let results = run(&dir, None, &opts, |_| {}).unwrap();
    assert!(
        matches!(results[0].outcome, Outcome::Passed(_)),
        "{:?}",
        results[0].outcome
    );
}

#[test]
fn missing_reference_fails_and_cpu_never_updates() {
    let dir = scratch("missing");
    one_scene_set(&dir, "isometric", |_| {});
    std::fs::remove_file(dir.join("isometric.exr")).unwrap();
    let cpu = RunOptions {
        update: false,
        backend: Some(Backend::Cpu),
        ..options(&dir.join("failures"))
    };
    let results = run(&dir, None, &cpu, |_| {}).unwrap();
    assert_eq!(results[0].outcome, Outcome::Missing);
    assert!(results[0].outcome.is_failure());
    let update = RunOptions {
        update: true,
        ..cpu
    };
    let e = run(&dir, None, &update, |_| {}).unwrap_err();
    assert!(matches!(e, imsynth_scene::Error::Request(_)), "{e}");
    assert!(e.to_string().contains("CPU backend"), "{e}");
    assert!(!dir.join("isometric.exr").exists());
}

#[test]
fn cpu_reference_renderers_match_the_gpu_references_of_zbuffer_scenes() {
    let dir = reference_dir();
    let all = imsynth_scene::reference::load_index(&dir).unwrap();
    // Deformed scenes are left out: the GPU deforms in f32 with the driver's sin/cos and the CPU
    // reference in f64, so a few edge pixels change triangle (exactly compared here). The
    // deformed GPU and CPU paths are compared with a tolerance in tests/tests/deformed_render.rs.
    let only: Vec<String> = all
        .iter()
        .filter(|s| s.renderer == imsynth_scene::render::Renderer::Zbuffer)
        .filter(|s| {
            let loaded = imsynth_scene::format::load_scene(&s.scene, &Default::default()).unwrap();
            !loaded.animation.is_animated()
        })
        .map(|s| s.name.clone())
        .collect();
    assert!(only.len() >= 10, "only {} scenes", only.len());
    let failures = scratch("cpu").join("failures");
    let opts = RunOptions {
        update: false,
        only,
        backend: Some(Backend::Cpu),
        failures,
    };
    let results = run(&dir, None, &opts, |_| {}).unwrap();
    let failed: Vec<String> = results
        .iter()
        .filter(|r| r.outcome.is_failure())
        .map(|r| format!("{}: {:?}", r.scene.name, r.outcome))
        .collect();
    assert!(failed.is_empty(), "failed:\n{}", failed.join("\n"));
}
