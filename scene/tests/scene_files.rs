//! Scene files: every camera placement and projection, light, material and object kind parses
//! to a valid scene; malformed files give `file:line:column: field: message`; the parser never
//! panics.

use std::path::{Path, PathBuf};

use glam::{DVec3, DVec4, Vec3};
use imsynth_kernel::scene::{Light, ShadingMode};
use imsynth_scene::format::{
    default_scene, load_scene, parse_scene, Overrides, DEFAULT_SCENE_TOML,
};
use proptest::prelude::*;

const CAMERA: &str = "[camera]\nlook_at = { eye = [0, 1, 5], target = [0, 0, 0] }\n";

/// A scratch folder unique to `name`, emptied.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("scene_files")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn parse(text: &str) -> Result<imsynth_scene::format::LoadedScene, imsynth_scene::SceneFileError> {
    parse_scene(
        text,
        Path::new("scene.toml"),
        Path::new("."),
        &Overrides::default(),
    )
}

fn parse_ok(text: &str) -> imsynth_kernel::scene::Scene {
    match parse(text) {
        Ok(s) => s.scene,
        Err(e) => panic!("{e}\n--- input ---\n{text}"),
    }
}

/// NDC of world point `p`.
fn ndc(s: &imsynth_kernel::scene::Scene, p: DVec3) -> DVec3 {
    let q = s.camera.projection * s.camera.view * DVec4::new(p.x, p.y, p.z, 1.0);
    q.truncate() / q.w
}

#[test]
fn every_camera_placement_and_projection_parses() {
    let look = "look_at = { eye = [0, 1, 5], target = [0, 0, 0], up = [0, 1, 0] }";
    let observer = "observer = { distance = 5, theta_deg = 30, phi_deg = 20, target = [0, 0, 0] }";
    let cases = [
        (format!("{look}\nprojection = \"perspective\"\nfov_deg = 50\nnear = 0.5\nfar = 20"), false),
        (format!("{look}\nscreen_distance = 2\nscreen_half_height = 1"), false),
        (observer.to_string(), false),
        ("observer = { distance = 5, theta_deg = 0, phi_deg = 0, screen_distance = 3 }".to_string(), false),
        (format!("{look}\nprojection = \"orthographic\""), true),
        (format!("{look}\nprojection = \"orthographic\"\nview = \"front\"\nwindow = [-2, -1, 2, 1]"), true),
        (format!("{look}\nprojection = \"orthographic\"\nview = \"top\"\nhalf_height = 3"), true),
        (format!("{look}\nprojection = \"orthographic\"\nview = \"side\""), true),
        (format!("{observer}\nprojection = \"isometric\""), true),
        (format!("{look}\nprojection = \"dimetric\"\nratio = 0.5"), true),
        (format!("{look}\nprojection = \"trimetric\"\nphi_deg = 30\ntheta_deg = 20"), true),
        (format!("{look}\nprojection = \"cavalier\"\nalpha_deg = 45"), true),
        (format!("{look}\nprojection = \"cabinet\"\nalpha_deg = 30\nnear = -5\nfar = 8"), true),
        (
            "phigs = { vrp = [0, 0, 0], vpn = [0, 0, 1], vup = [0, 1, 0], prp = [0, 0, 20], window = [-4, -3, 4, 3], front = 5, back = -5, parallel = false }".to_string(),
            false,
        ),
        (
            "phigs = { vrp = [0, 0, 0], vpn = [1, 1, 1], vup = [0, 1, 0], prp = [1, 0, 20], window = [-4, -3, 4, 3], front = 5, back = -5, parallel = true }".to_string(),
            true,
        ),
    ];
    for (camera, parallel) in cases {
        let s = parse_ok(&format!("[camera]\n{camera}\n"));
        assert_eq!(s.camera.parallel, parallel, "{camera}");
        // The target (origin) is inside the view volume for every case.
        let c = ndc(&s, DVec3::ZERO);
        assert!(
            c.abs().max_element() <= 1.0 && (0.0..=1.0).contains(&c.z),
            "{camera}: target at {c}"
        );
    }
}

#[test]
fn look_at_perspective_puts_target_at_image_centre() {
    let s = parse_ok(CAMERA);
    let c = ndc(&s, DVec3::ZERO);
    assert!(c.x.abs() < 1e-12 && c.y.abs() < 1e-12, "{c}");
    // World up appears up on screen: Vulkan clip y points down.
    assert!(ndc(&s, DVec3::new(0.0, 0.5, 0.0)).y < 0.0);
}

#[test]
fn every_light_kind_parses_with_its_fields() {
    let text = format!(
        "{CAMERA}\n[[lights]]\nkind = \"directional\"\ndirection = [0, -1, 0]\ncolor = [0.5, 0.5, 0.5]\n\
         [[lights]]\nkind = \"point\"\nposition = [1, 2, 3]\nattenuation = [1, 0.1, 0.01]\n\
         [[lights]]\nkind = \"spot\"\nposition = [0, 5, 0]\ndirection = [0, -1, 0]\ncutoff_deg = 30\nexponent = 4\n"
    );
    let s = parse_ok(&text);
    assert_eq!(
        s.lights[0],
        Light::Directional {
            direction: Vec3::NEG_Y,
            color: Vec3::splat(0.5)
        }
    );
    assert_eq!(
        s.lights[1],
        Light::Point {
            position: Vec3::new(1.0, 2.0, 3.0),
            color: Vec3::ONE,
            attenuation: [1.0, 0.1, 0.01]
        }
    );
    let Light::Spot {
        cutoff,
        exponent,
        attenuation,
        ..
    } = s.lights[2]
    else {
        panic!("{:?}", s.lights[2])
    };
    assert!((cutoff - 30f32.to_radians()).abs() < 1e-7);
    assert_eq!((exponent, attenuation), (4.0, [1.0, 0.0, 0.0]));
}

#[test]
fn every_object_kind_parses_with_material_shading_and_transform() {
    let dir = scratch("objects");
    std::fs::write(
        dir.join("tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
    let text = format!(
        "{CAMERA}\n[[materials]]\nname = \"m\"\ncolor = [0.2, 0.4, 0.6]\nka = 0.1\nkd = 0.5\nks = 0.4\nshininess = 10\n\
         reflectivity = 0.3\ntransparency = 0.2\nior = 1.33\n\
         [[objects]]\nkind = \"cube\"\nsize = 2\nshading = \"flat\"\nmaterial = \"m\"\ntransforms = [{{translate = [1, 0, 0]}}]\n\
         [[objects]]\nkind = \"sphere\"\nradius = 1\nnpv = 9\nnph = 12\nshading = \"gouraud\"\n\
         [[objects]]\nkind = \"cylinder\"\nradius = 1\nheight = 2\nnpv = 3\nnph = 8\nshading = \"phong\"\n\
         [[objects]]\nkind = \"cone\"\nradius = 1\nheight = 2\ncenter = [0, 1, 0]\n\
         [[objects]]\nkind = \"torus\"\ninner_radius = 1\nouter_radius = 2\nn_major = 12\nn_minor = 6\n\
         [[objects]]\nkind = \"subdivided_cube\"\nnpx = 3\nnpy = 4\nnpz = 5\nname = \"grid\"\n\
         [[objects]]\nkind = \"obj\"\npath = \"tri.obj\"\nmaterial = \"m\"\n"
    );
    let file = dir.join("scene.toml");
    std::fs::write(&file, text).unwrap();
    let loaded = load_scene(&file, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let s = loaded.scene;
    assert_eq!(s.objects.len(), 7);
    let m = &s.materials[0];
    assert_eq!(
        (m.color, m.ka, m.kd, m.ks, m.shininess),
        (Vec3::new(0.2, 0.4, 0.6), 0.1, 0.5, 0.4, 10.0)
    );
    assert_eq!((m.reflectivity, m.transparency, m.ior), (0.3, 0.2, 1.33));
    // Objects without a material share the built-in default, appended after "m".
    assert_eq!(s.materials.len(), 2);
    assert!(s.objects[0].mesh.materials.iter().all(|&k| k == 0));
    assert!(s.objects[1].mesh.materials.iter().all(|&k| k == 1));
    assert_eq!(s.objects[0].mesh.triangles.len(), 12);
    assert_eq!(
        s.objects[0].transform.w_axis,
        DVec4::new(1.0, 0.0, 0.0, 1.0)
    );
    let shading: Vec<_> = s.objects.iter().map(|o| o.shading).collect();
    assert_eq!(
        &shading[..3],
        [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong]
    );
    assert_eq!(s.objects[5].name, "grid");
    assert_eq!(s.objects[6].mesh.triangles.len(), 2);
    assert!(s.objects[6].mesh.materials.iter().all(|&k| k == 0));
}

#[test]
fn texture_is_loaded_relative_to_the_scene_and_decoded_to_linear() {
    let dir = scratch("texture");
    let pixels: Vec<u8> = vec![255, 0, 0, 255, 188, 188, 188, 128];
    image::save_buffer(dir.join("t.png"), &pixels, 2, 1, image::ColorType::Rgba8).unwrap();
    let text = format!("{CAMERA}\n[[materials]]\nname = \"t\"\ntexture = \"t.png\"\n[[materials]]\nname = \"u\"\ntexture = \"t.png\"\n");
    let file = dir.join("scene.toml");
    std::fs::write(&file, text).unwrap();
    let s = load_scene(&file, &Overrides::default()).unwrap().scene;
    assert_eq!(s.textures.len(), 1, "the same file is loaded once");
    assert_eq!(
        (s.materials[0].texture, s.materials[1].texture),
        (Some(0), Some(0))
    );
    let t = &s.textures[0];
    assert_eq!((t.width, t.height), (2, 1));
    assert_eq!(t.texels[0], [1.0, 0.0, 0.0, 1.0]);
    // sRGB 188 is linear 0.5029; alpha is linear.
    assert!(
        (t.texels[1][0] - 0.502_886).abs() < 1e-5,
        "{:?}",
        t.texels[1]
    );
    assert!((t.texels[1][3] - 128.0 / 255.0).abs() < 1e-7);
}

#[test]
fn overrides_replace_image_size_and_every_shading_mode() {
    let ov = Overrides {
        width: Some(64),
        height: Some(32),
        shading: Some(ShadingMode::Flat),
    };
    let s = default_scene(&ov).unwrap().scene;
    assert_eq!((s.width, s.height), (64, 32));
    assert!(s.objects.iter().all(|o| o.shading == ShadingMode::Flat));
    // The camera follows the new aspect ratio: x and y scales differ by the aspect ratio 2.
    let p = s.camera.projection;
    assert!((p.y_axis.y.abs() / p.x_axis.x - 2.0).abs() < 1e-9);
}

#[test]
fn default_scene_text_is_the_built_in_default() {
    let from_text = parse(DEFAULT_SCENE_TOML).unwrap();
    assert_eq!(
        from_text.scene,
        default_scene(&Overrides::default()).unwrap().scene
    );
    assert_eq!((from_text.scene.width, from_text.scene.height), (960, 540));
}

#[test]
fn every_shipped_scene_parses() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let loaded = load_scene(&path, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
            assert!(
                loaded.warnings.is_empty(),
                "{}: {:?}",
                path.display(),
                loaded.warnings
            );
            count += 1;
        }
    }
    assert!(count >= 3, "{count} scenes in {}", dir.display());
}

#[test]
fn default_scene_objects_are_all_in_view() {
    let s = default_scene(&Overrides::default()).unwrap().scene;
    for o in &s.objects {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for p in &o.mesh.positions {
            let w = o.transform * DVec4::new(f64::from(p.x), f64::from(p.y), f64::from(p.z), 1.0);
            let c = ndc(&s, w.truncate());
            (lo, hi) = (lo.min(c), hi.max(c));
        }
        let centre = (lo + hi) / 2.0;
        assert!(
            centre.x.abs() < 1.0 && centre.y.abs() < 1.0,
            "{}: centre at {centre}",
            o.name
        );
        assert!(lo.z > 0.0 && hi.z < 1.0, "{}: depth {lo} .. {hi}", o.name);
        if o.name != "ground" {
            assert!(
                lo.x > -1.0 && hi.x < 1.0 && lo.y > -1.0 && hi.y < 1.0,
                "{}: {lo} .. {hi}",
                o.name
            );
        }
    }
}

/// Broken snippets and what their error must contain. `{C}` is a valid camera table.
const BROKEN: &[(&str, &[&str])] = &[
    // TOML syntax
    ("[camera\n", &["scene.toml:1:", "invalid table header"]),
    ("{C}width = 3\nwidth = 4\n", &["scene.toml:4:1:", "duplicate key"]),
    // types and unknown fields
    ("[image]\nwidth = \"wide\"\n{C}", &["scene.toml:2:9: image.width:", "invalid type"]),
    ("[image]\nwidth = -5\n{C}", &["scene.toml:2:9: image.width:"]),
    ("[image]\nwidht = 5\n{C}", &["scene.toml:2:1: image:", "unknown field `widht`"]),
    ("{C}ambient = [0.1, 0.1, 0.1]\n", &["scene.toml:3:1: camera:", "unknown field `ambient`", "before the first [table]"]),
    ("[image]\nwidth = 5\n", &["missing field `camera`"]),
    ("[camera]\nprojection = \"fisheye\"\n", &["scene.toml:2:14: camera.projection:", "unknown variant `fisheye`"]),
    ("{C}[[objects]]\nkind = \"teapot\"\n", &["scene.toml:4:8: objects[0].kind:", "unknown variant"]),
    ("{C}[[objects]]\nkind = \"cube\"\ntransforms = [{ translate = [1, 2] }]\n", &["scene.toml:5:29: objects[0].transforms[0].translate:", "expected 3 numbers, found 2"]),
    ("{C}[[objects]]\nkind = \"cube\"\ntransforms = [{ shear = 1 }]\n", &["scene.toml:5:17: objects[0].transforms[0]:", "unknown variant `shear`"]),
    ("{C}[[objects]]\nkind = \"cube\"\ntransforms = [{ rotate_axis = { point = [0, 0, 0], axis = [0, 0, 1], angle = 3 } }]\n", &["objects[0].transforms[0]", "angle"]),
    // camera semantics
    ("[camera]\nfov_deg = 40\n", &["scene.toml:1:1: camera:", "one of look_at, observer, phigs"]),
    ("{C}observer = { distance = 3, theta_deg = 0, phi_deg = 0 }\n", &["scene.toml:3:12: camera.observer:", "only one of"]),
    ("[camera]\nlook_at = { eye = [1, 1, 1], target = [1, 1, 1] }\n", &["scene.toml:2:39: camera.look_at.target:", "must differ"]),
    ("[camera]\nlook_at = { eye = [0, 5, 0], target = [0, 0, 0] }\n", &["camera.look_at.up:", "parallel"]),
    ("{C}fov_deg = 180\n", &["scene.toml:3:11: camera.fov_deg:", "[0.11191, 179.88809]"]),
    ("{C}fov_deg = 40\nscreen_distance = 2\n", &["camera.fov_deg:", "not both"]),
    ("{C}near = 0\n", &["scene.toml:3:8: camera.near:", "must be > 0"]),
    ("{C}near = 5\nfar = 2\n", &["scene.toml:4:7: camera.far:", "must be > near"]),
    ("{C}ratio = 0.5\n", &["scene.toml:3:9: camera.ratio:", "not used with projection = \"perspective\""]),
    ("{C}projection = \"dimetric\"\n", &["camera.ratio:", "required with projection = \"dimetric\""]),
    ("{C}projection = \"dimetric\"\nratio = 1.5\n", &["scene.toml:4:9: camera.ratio:", "[0, 1]"]),
    ("{C}projection = \"trimetric\"\nphi_deg = 10\n", &["camera.theta_deg:", "required"]),
    ("{C}projection = \"cavalier\"\nalpha_deg = 30\nwindow = [1, 0, 0, 1]\n", &["scene.toml:5:10: camera.window:", "left < right"]),
    ("{C}projection = \"isometric\"\nhalf_height = 2\nwindow = [0, 0, 1, 1]\n", &["camera.half_height:", "not both"]),
    ("{C}projection = \"orthographic\"\nview = \"back\"\n", &["camera.view:", "unknown variant `back`"]),
    ("[camera]\nobserver = { distance = 0, theta_deg = 0, phi_deg = 0 }\n", &["scene.toml:2:25: camera.observer.distance:", "must be > 0"]),
    ("[camera]\nobserver = { distance = 1, theta_deg = 0, phi_deg = 0, screen_distance = 2 }\nprojection = \"isometric\"\n", &["camera.observer.screen_distance:", "only used with projection = \"perspective\""]),
    ("[camera]\nphigs = { vrp = [0, 0, 0], vpn = [0, 0, 1], vup = [0, 1, 0], prp = [0, 0, 2], window = [-1, -1, 1, 1], front = 5, back = -5 }\n", &["camera.phigs.prp:", "> front"]),
    ("[camera]\nphigs = { vrp = [0, 0, 0], vpn = [0, 0, 1], vup = [0, 0, 3], prp = [0, 0, 9], window = [-1, -1, 1, 1], front = 5, back = -5 }\n", &["camera.phigs.vup:", "parallel"]),
    ("[camera]\nphigs = { vrp = [0, 0, 0], vpn = [0, 0, 1], vup = [0, 1, 0], prp = [0, 0, 9], window = [-1, -1, 1, 1], front = -5, back = 5 }\n", &["camera.phigs.back:", "must be < front"]),
    ("[camera]\nphigs = { vrp = [0, 0, 0], vpn = [0, 0, 1], vup = [0, 1, 0], prp = [0, 0, 9], window = [-1, -1, 1, 1], front = 5, back = -5 }\nfov_deg = 30\n", &["camera.fov_deg:", "not used with phigs"]),
    // image, lights, materials
    ("[image]\nwidth = 0\n{C}", &["scene.toml:2:9: image.width:", "1..=16384"]),
    ("[image]\nheight = 20000\n{C}", &["image.height:", "1..=16384"]),
    ("[image]\nbackground = [1, 2]\n{C}", &["image.background:", "3 (RGB) or 4 (RGBA)"]),
    ("ambient = [0.1, -1, 0]\n{C}", &["scene.toml:1:11: ambient:", ">= 0"]),
    ("{C}[[lights]]\nkind = \"point\"\n", &["scene.toml:3:1: lights[0].position:", "required with kind = \"point\""]),
    ("{C}[[lights]]\nkind = \"directional\"\ndirection = [0, 0, 0]\n", &["scene.toml:5:13: lights[0].direction:", "nonzero"]),
    ("{C}[[lights]]\nkind = \"directional\"\ndirection = [0, -1, 0]\ncutoff_deg = 10\n", &["lights[0].cutoff_deg:", "not used with kind = \"directional\""]),
    ("{C}[[lights]]\nkind = \"spot\"\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\ncutoff_deg = 120\n", &["lights[0].cutoff_deg:", "[0, 90]"]),
    ("{C}[[lights]]\nkind = \"point\"\nposition = [0, 1, 0]\nattenuation = [0, 0, 0]\n", &["lights[0].attenuation:", "all zero"]),
    ("{C}[[materials]]\nname = \"a\"\nkd = 1.5\n", &["scene.toml:5:6: materials[0].kd:", "[0, 1]"]),
    ("{C}[[materials]]\nname = \"a\"\n[[materials]]\nname = \"a\"\n", &["scene.toml:6:8: materials[1].name:", "duplicate material name 'a'"]),
    ("{C}[[materials]]\nname = \"a\"\ntexture = \"missing.png\"\n", &["scene.toml:5:11: materials[0].texture:", "missing.png"]),
    // objects
    ("{C}[[objects]]\nkind = \"sphere\"\nradius = -1\n", &["scene.toml:5:10: objects[0].radius:", "must be > 0"]),
    ("{C}[[objects]]\nkind = \"sphere\"\nnpv = 2\n", &["objects[0].npv:", "at least 3"]),
    ("{C}[[objects]]\nkind = \"sphere\"\nnpv = 100000\nnph = 100000\n", &["scene.toml:3:1: objects[0]:", "exceed the limit"]),
    ("{C}[[objects]]\nkind = \"torus\"\ninner_radius = 2\nouter_radius = 1\n", &["objects[0].outer_radius:", "> inner_radius"]),
    ("{C}[[objects]]\nkind = \"cube\"\nradius = 1\n", &["scene.toml:5:10: objects[0].radius:", "not used with kind = \"cube\""]),
    ("{C}[[objects]]\nkind = \"obj\"\n", &["scene.toml:3:1: objects[0].path:", "required with kind = \"obj\""]),
    ("{C}[[objects]]\nkind = \"obj\"\npath = \"missing.obj\"\n", &["scene.toml:5:8: objects[0].path:", "missing.obj"]),
    ("{C}[[objects]]\nkind = \"cube\"\nmaterial = \"steel\"\n", &["scene.toml:5:12: objects[0].material:", "unknown material 'steel'"]),
    ("{C}[[objects]]\nkind = \"cube\"\ntransforms = [{ scale = [1, 0, 1] }]\n", &["scene.toml:5:25: objects[0].transforms[0].scale:", "nonzero"]),
    ("{C}[[objects]]\nkind = \"cube\"\ntransforms = [{ rotate_axis = { point = [0, 0, 0], axis = [0, 0, 0], angle_deg = 3 } }]\n", &["objects[0].transforms[0].rotate_axis.axis:", "nonzero"]),
    ("{C}[[objects]]\nkind = \"cube\"\ntransforms = [{ scale = [1e300, 1e300, 1e300] }, { scale = [1e300, 1, 1] }]\n", &["objects[0].transforms:", "overflows"]),
];

#[test]
fn malformed_scene_errors_name_file_line_and_field() {
    let camera = "[camera]\nlook_at = { eye = [0, 1, 5], target = [0, 0, 0] }\n";
    let mut failures = Vec::new();
    for (snippet, fragments) in BROKEN {
        let text = snippet.replace("{C}", camera);
        let message = match parse(&text) {
            Ok(_) => {
                failures.push(format!("accepted:\n{text}"));
                continue;
            }
            Err(e) => e.to_string(),
        };
        let one_line = !message.contains('\n') && message.starts_with("scene.toml");
        if !one_line || fragments.iter().any(|f| !message.contains(f)) {
            failures.push(format!(
                "expected {fragments:?} in\n  {message}\nfor\n{text}"
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n\n{}",
        failures.len(),
        BROKEN.len(),
        failures.join("\n\n")
    );
}

#[test]
fn scene_file_errors_name_the_file_given() {
    let dir = scratch("errors");
    let file = dir.join("broken.toml");
    std::fs::write(&file, "[camera]\nlook_at = { eye = [0, 0, 1], target = [0, 0, 0] }\n[[objects]]\nkind = \"cube\"\nsize = 0\n").unwrap();
    let e = load_scene(&file, &Overrides::default())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        format!(
            "{}:5:8: objects[0].size: must be > 0, got 0",
            file.display()
        )
    );
    std::fs::write(&file, b"[camera]\nlook_at = 1\n\xff\n").unwrap();
    let e = load_scene(&file, &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.ends_with("broken.toml:3:1: the file is not valid UTF-8"),
        "{e}"
    );
}

#[test]
fn deeply_nested_or_endless_input_is_an_error_not_a_crash() {
    let deep = format!("a = {}{}", "[".repeat(100_000), "]".repeat(100_000));
    let e = parse(&deep).unwrap_err().to_string();
    assert!(e.contains("recursion limit"), "{e}");
    let e = load_scene(Path::new("/dev/zero"), &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a regular file (a device)"), "{e}");
}

/// A random mutation of `text`: replace, insert or delete a few bytes.
fn mutate(text: &str, edits: &[(usize, u8, u8)]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for &(at, op, byte) in edits {
        let i = at % (bytes.len() + 1);
        match op % 3 {
            0 if i < bytes.len() => bytes[i] = byte,
            1 => bytes.insert(i, byte),
            _ if i < bytes.len() => {
                bytes.remove(i);
            }
            _ => {}
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Bytes that make TOML-ish edits likely: digits, signs, brackets, quotes, newlines, letters.
fn toml_byte() -> impl Strategy<Value = u8> {
    prop_oneof![
        Just(b'0'),
        Just(b'9'),
        Just(b'-'),
        Just(b'.'),
        Just(b'['),
        Just(b']'),
        Just(b'"'),
        Just(b'\n'),
        Just(b'='),
        Just(b'e'),
        any::<u8>()
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn scene_parser_never_panics_on_random_input(
        text in prop_oneof![
            proptest::collection::vec(any::<u8>(), 0..400).prop_map(|b| String::from_utf8_lossy(&b).into_owned()),
            proptest::collection::vec((any::<usize>(), any::<u8>(), toml_byte()), 1..6)
                .prop_map(|edits| mutate(DEFAULT_SCENE_TOML, &edits)),
        ]
    ) {
        match parse(&text) {
            Ok(loaded) => prop_assert!(loaded.scene.validate().is_ok()),
            Err(e) => {
                let message = e.to_string();
                prop_assert!(!message.contains('\n'), "{}", message);
                prop_assert!(message.starts_with("scene.toml"));
            }
        }
    }
}

/// Issue 11 item 10: a fixed-length array has exactly its length; more or fewer elements are
/// refused at the array, with the counts (serde's `[T; N]` would drop the extra ones).
#[test]
fn fixed_length_arrays_must_have_exactly_their_length() {
    let cases: &[(&str, &str)] = &[
        (
            "[camera]\nlook_at = { eye = [0, 0, 5, \"junk\"], target = [0, 0, 0] }\n",
            "scene.toml:2:19: camera.look_at.eye: expected 3 numbers, found 4",
        ),
        (
            "[camera]\nlook_at = { eye = [0, 5], target = [0, 0, 0] }\n",
            "scene.toml:2:19: camera.look_at.eye: expected 3 numbers, found 2",
        ),
        (
            "{C}[[lights]]\nkind = \"point\"\nposition = [0, 1, 0]\ncolor = [1, 1, 1, \"alpha?\"]\n",
            "scene.toml:6:9: lights[0].color: expected 3 numbers, found 4",
        ),
        (
            "{C}[[objects]]\nkind = \"cube\"\ntransforms = [{ translate = [1, 2, 3, 4] }]\n",
            "scene.toml:5:29: objects[0].transforms[0].translate: expected 3 numbers, found 4",
        ),
        (
            "{C}[[objects]]\nkind = \"bilinear\"\ncorners = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0, 9]]\n",
            "objects[0].corners[3]: expected 3 numbers, found 4",
        ),
        (
            "{C}[[objects]]\nkind = \"bilinear\"\ncorners = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\n",
            "objects[0].corners: expected 4 arrays, found 3",
        ),
        (
            "{C}[[objects]]\nkind = \"cube\"\n[[objects.deform]]\nkind = \"ffd\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\ndivisions = [2, 2, 2, \"x\"]\n",
            "scene.toml:9:13: objects[0].deform[0].divisions: expected 3 integers, found 4",
        ),
        (
            "{C}[[objects]]\nkind = \"cube\"\n[[objects.deform]]\nkind = \"drag\"\na = [0, 0, 0, 1]\ntarget = [0, 0, 1]\nradius = 1\n",
            "objects[0].deform[0].a: expected 3 numbers or time-function names, found 4",
        ),
    ];
    let mut failures = Vec::new();
    for (snippet, expected) in cases {
        let text = snippet.replace("{C}", CAMERA);
        match parse(&text) {
            Ok(_) => failures.push(format!("accepted:\n{text}")),
            Err(e) if e.to_string().contains(expected) => {}
            Err(e) => failures.push(format!("expected {expected:?}, got\n  {e}")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    // Exactly the length is accepted.
    parse_ok(&format!(
        "{CAMERA}[[lights]]\nkind = \"point\"\nposition = [0, 1, 0]\ncolor = [1, 1, 1]\n"
    ));
}

/// Issue 11 item 12: a material whose reflectivity and transparency add up to more than 1 is
/// refused when the file is read (for both renderers), at its line.
#[test]
fn reflectivity_plus_transparency_over_one_names_file_and_line() {
    let text = format!(
        "{CAMERA}[[materials]]\nname = \"m\"\nreflectivity = 0.7\ntransparency = 0.6\n\
         [[objects]]\nkind = \"cube\"\nmaterial = \"m\"\n"
    );
    let e = parse(&text).expect_err("0.7 + 0.6 > 1");
    assert!(
        e.to_string().starts_with(
            "scene.toml:6:16: materials[0].transparency: reflectivity + transparency = 1.3"
        ),
        "{e}"
    );
    let only_reflectivity = text
        .replace("transparency = 0.6\n", "")
        .replace("0.7", "1.0");
    parse_ok(&only_reflectivity);
}
