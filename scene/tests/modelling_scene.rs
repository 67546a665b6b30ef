//! The modelling scene (`scenes/modelling.toml`) uses every modelling object kind; each
//! builds a valid, non-empty mesh, and the whole scene renders on the CPU reference.

use std::path::Path;

use imsynth_scene::format::{load_scene, Overrides};

#[test]
fn modelling_scene_builds_every_kind_and_renders() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/modelling.toml");
    let text = std::fs::read_to_string(&path).expect("scene file");
    for kind in [
        "terrain",
        "bspline_surface",
        "revolution",
        "bezier_surface",
        "ruled",
        "translational_sweep",
        "rotational_sweep",
        "conical_sweep",
        "bilinear",
        "mountain",
    ] {
        assert!(
            text.contains(&format!("kind = \"{kind}\"")),
            "the scene shows {kind}"
        );
    }
    let loaded = load_scene(
        &path,
        &Overrides {
            width: Some(96),
            height: Some(54),
            shading: None,
        },
    )
    .expect("scene loads");
    for o in &loaded.scene.objects {
        assert!(!o.mesh.triangles.is_empty(), "{}", o.name);
        o.mesh.validate().expect("valid mesh");
    }
    let fb = imsynth_kernel::zbuffer::render(&loaded.scene).expect("renders");
    let ids: std::collections::BTreeSet<u32> = fb.id.iter().copied().filter(|&i| i != 0).collect();
    assert!(ids.len() >= 8, "most objects are visible: {ids:?}");
}
