//! The accepted ranges of docs/scene-format.md ("Accepted ranges", issue 11 item 3): a scene at
//! the edge of each range renders the same objects in the z-buffer and the ray tracer (GPU and
//! CPU reference), and one just past it is refused at load time naming its field. Before the
//! ranges, `fov_deg = 1e-10` left half the z-buffer image empty while the ray tracer filled it,
//! and geometry at `1e20` or `1e300` vanished without a word.

use std::path::Path;

use imsynth_kernel::raytrace::TraceOptions;
use imsynth_scene::format::{parse_scene, Overrides};
use imsynth_scene::render::{Backend, Renderer, Renderers};
use imsynth_tests::{assert_no_validation_messages, gpu_context};

/// Share of pixels whose object id must agree between the renderers (as the other
/// z-buffer-versus-ray-tracer tests: disagreements only on silhouette edges).
const ID_AGREEMENT: f64 = 0.999;

/// `2^22`: the scale of the far scene, whose coordinates reach `2^24`.
const S: f64 = 4_194_304.0;

/// A 48x32 scene with one directional light, the `[camera]` body `camera` and `rest` (objects,
/// more lights).
fn scene(camera: &str, rest: &str) -> String {
    format!(
        "[image]\nwidth = 48\nheight = 32\n[camera]\n{camera}\n[[lights]]\nkind = \"directional\"\ndirection = [-0.3, -1, -0.5]\n{rest}"
    )
}

/// A sphere of radius 1 at the origin and a unit cube below it whose top corner
/// `[0.5, -1, 0.5]` the narrow cameras look at (edges meet in the middle of the image).
const SPHERE_AND_CUBE: &str = "[[objects]]\nkind = \"sphere\"\nradius = 1\n[[objects]]\nkind = \"cube\"\ncenter = [0, -1.5, 0]\n";

/// Scenes just inside each range.
fn inside() -> Vec<(&'static str, String)> {
    let far_object = |translate: [f64; 3]| {
        format!(
            "[[objects]]\nkind = \"cube\"\ntransforms = [{{ scale = [{S}, {S}, {S}] }}, {{ translate = {translate:?} }}]\n"
        )
    };
    // The cube's box reaches x = 2^24 exactly; the sphere, the eye and a point light are
    // placed at the same scale.
    let x = 16_777_216.0 - 0.5 * S;
    let far = format!(
        "{}[[objects]]\nkind = \"sphere\"\nradius = {}\ntransforms = [{{ translate = [{x}, {}, 0] }}]\n[[lights]]\nkind = \"point\"\nposition = [16777216, 16777216, 16777216]\n",
        far_object([x, 0.0, 0.0]),
        0.5 * S,
        1.2 * S,
    );
    vec![
        (
            "fov_deg at its lower bound",
            scene(
                "look_at = { eye = [0.3, 0.7, 3], target = [0.5, -1.0, 0.5] }\nfov_deg = 0.11191",
                SPHERE_AND_CUBE,
            ),
        ),
        (
            "fov_deg at its upper bound",
            scene(
                // Half a thousandth above the cube's top face, looking down at it: the face
                // fills half of the nearly hemispherical view.
                "look_at = { eye = [0.45, -0.9995, 0.45], target = [0.45, -1, 0.45], up = [0, 0, -1] }\nfov_deg = 179.888\nnear = 0.00001",
                SPHERE_AND_CUBE,
            ),
        ),
        (
            "screen distance at the lower tan(fov / 2)",
            scene(
                "look_at = { eye = [0.3, 0.7, 3], target = [0.5, -1.0, 0.5] }\nscreen_distance = 1000\nscreen_half_height = 0.9766",
                SPHERE_AND_CUBE,
            ),
        ),
        (
            "translated and scaled geometry, eye and light at 2^24",
            scene(
                &format!(
                    "look_at = {{ eye = [{}, {}, {}], target = [{x}, 0, 0] }}\nnear = {}\nfar = {}",
                    x + 0.3 * S,
                    1.4 * S,
                    3.0 * S,
                    0.1 * S,
                    10.0 * S
                ),
                &far,
            ),
        ),
    ]
}

#[test]
fn scenes_at_the_edges_of_the_accepted_ranges_render_alike_in_both_renderers() {
    let ctx = gpu_context();
    let renderers = Renderers::new(Some(&ctx));
    let options = TraceOptions::default();
    for (what, text) in inside() {
        let loaded = parse_scene(
            &text,
            Path::new("edge.toml"),
            Path::new(""),
            &Overrides::default(),
        )
        .unwrap_or_else(|e| panic!("{what}: refused: {e}"));
        for backend in [Backend::Gpu, Backend::Cpu] {
            let render = |renderer| {
                renderers
                    .render(&loaded.scene, renderer, backend, &options)
                    .unwrap_or_else(|e| panic!("{what}, {backend:?} {renderer:?}: {e}"))
            };
            let zb = render(Renderer::Zbuffer);
            let rt = render(Renderer::Raytrace);
            let covered = zb.id.iter().filter(|&&id| id != 0).count();
            assert!(
                covered > zb.id.len() / 20,
                "{what}, {backend:?}: the z-buffer shows only {covered} object pixels"
            );
            let agree = zb.id.iter().zip(&rt.id).filter(|(a, b)| a == b).count();
            let share = agree as f64 / zb.id.len() as f64;
            assert!(
                share >= ID_AGREEMENT,
                "{what}, {backend:?}: ids agree on {share:.4} of the pixels ({covered} covered)"
            );
        }
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn values_just_past_the_accepted_ranges_are_refused_naming_the_field() {
    let look = "look_at = { eye = [0.3, 0.7, 3], target = [0, 0, 0] }";
    let with_fov = |fov: &str| scene(&format!("{look}\nfov_deg = {fov}"), SPHERE_AND_CUBE);
    let translated = |t: &str| {
        scene(
            look,
            &format!("[[objects]]\nkind = \"cube\"\ntransforms = [{{ scale = [{S}, {S}, {S}] }}, {{ translate = {t} }}]\n"),
        )
    };
    let cases = [
        (with_fov("0.1119"), "camera.fov_deg", "must be in [0.11191, 179.88809]"),
        (with_fov("179.8881"), "camera.fov_deg", "must be in [0.11191, 179.88809]"),
        (with_fov("1e-30"), "camera.fov_deg", "(tan(fov / 2) in [2^-10, 2^10])"),
        (
            scene(&format!("{look}\nscreen_distance = 1000\nscreen_half_height = 0.976"), SPHERE_AND_CUBE),
            "camera.screen_half_height",
            "must be in [2^-10, 2^10]",
        ),
        (
            translated("[14680065, 0, 0]"),
            "objects[0].transforms",
            "the transformed bounding box must lie within +-16777216 (2^24)",
        ),
        (translated("[1e300, 0, 0]"), "objects[0].transforms", "bounding box"),
        (
            scene(look, "[[objects]]\nkind = \"sphere\"\nradius = 2e7\n"),
            "objects[0]",
            "the transformed bounding box must lie within",
        ),
        (
            scene(look, "[[objects]]\nkind = \"bilinear\"\ncorners = [[-1e15, -1, -1e15], [1e15, -1, -1e15], [-1e15, -1, 1e15], [1e15, -1, 1e15]]\n"),
            "objects[0]",
            "the transformed bounding box must lie within",
        ),
        (
            scene("look_at = { eye = [0, 0, 16777217], target = [0, 0, 0] }", SPHERE_AND_CUBE),
            "camera.look_at.eye",
            "must lie within +-16777216",
        ),
        (
            scene("look_at = { eye = [0, 0, 3], target = [0, -1e20, 0] }", SPHERE_AND_CUBE),
            "camera.look_at.target",
            "must lie within +-16777216",
        ),
        (
            scene("observer = { distance = 3e7, theta_deg = 30, phi_deg = 20 }", SPHERE_AND_CUBE),
            "camera.observer",
            "the eye must lie within +-16777216",
        ),
        (
            scene(look, &format!("{SPHERE_AND_CUBE}[[lights]]\nkind = \"point\"\nposition = [0, 16777217, 0]\n")),
            "lights[1].position",
            "must lie within +-16777216",
        ),
    ];
    for (text, field, fragment) in cases {
        let Err(e) = parse_scene(
            &text,
            Path::new("past.toml"),
            Path::new(""),
            &Overrides::default(),
        ) else {
            panic!("{field}: accepted");
        };
        assert_eq!(e.field, field, "{e}");
        assert!(e.position.is_some(), "{e}: no line and column");
        assert!(e.message.contains(fragment), "{field}: {e}");
    }
}
