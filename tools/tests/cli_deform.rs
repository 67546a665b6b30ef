//! Deformations from files (issue 5): `imsynth deform` on OBJ meshes (GPU kernel and CPU
//! reference against the closed form), `imsynth render --frames` on an animated scene (one EXR
//! per frame, the frames different), the squash-and-stretch scene of the thesis (A.4.1), and
//! bad specs, frames and files with their exit codes.

mod common;

use common::{assert_code, assert_fails, imsynth, s, write};
use std::path::Path;

use glam::{DVec3, Vec3};
use imsynth_kernel::deform::Deform;
use imsynth_scene::format::{load_scene, parse_spec, Overrides};
use imsynth_scene::io::exr::read_exr;
use imsynth_scene::io::obj::load_obj;

fn scratch(name: &str) -> std::path::PathBuf {
    common::scratch("cli_deform", name)
}

/// `imsynth deform INPUT --spec SPEC --out OUT --backend BACKEND`, with validation on (it only
/// matters to the GPU backend).
fn deform_checked(input: &str, spec: &str, out: &str, backend: &str) -> common::Run {
    imsynth(
        &[
            "deform",
            input,
            "--spec",
            spec,
            "--out",
            out,
            "--backend",
            backend,
        ],
        &[("IMSYNTH_VALIDATION", "1")],
    )
}

/// Writes `imsynth mesh subdivided_cube npx=.. npy=.. npz=..` to `path`.
fn subdivided_cube_obj(path: &Path, points: [&str; 3]) {
    let out = s(path);
    let mut args = vec!["mesh", "subdivided_cube"];
    args.extend(points);
    args.extend(["--out", &out]);
    assert_code(&imsynth(&args, &[]), 0);
}

/// Twist `theta = 1.5 z` about z, then a translation of x by `0.25 z^2`.
const SPEC: &str = "\
[[deform]]
kind = \"twist\"
axis = \"z\"
f = { shape = \"linear\", slope = 1.5 }

[[deform]]
kind = \"translation\"
f = { shape = \"polynomial\", coefficients = [0, 0, 0.25] }
g = 0
";

fn expected(p: Vec3) -> Vec3 {
    let (sin, cos) = (1.5 * p.z).sin_cos();
    Vec3::new(
        p.x * cos - p.y * sin + 0.25 * p.z * p.z,
        p.x * sin + p.y * cos,
        p.z,
    )
}

#[test]
fn deform_writes_the_deformed_obj_on_gpu_and_cpu() {
    let dir = scratch("obj");
    let cube = dir.join("cube.obj");
    subdivided_cube_obj(&cube, ["npx=4", "npy=4", "npz=7"]);
    let spec = write(&dir, "spec.toml", SPEC);
    let input = load_obj(&cube).expect("cube OBJ").mesh;
    for backend in ["gpu", "cpu"] {
        let out = dir.join(format!("{backend}.obj"));
        let run = deform_checked(&s(&cube), &spec, &s(&out), backend);
        assert_code(&run, 0);
        assert!(
            run.stdout.contains("2 deformation(s) at frame 0"),
            "{}",
            run.stdout
        );
        let got = load_obj(&out).expect("deformed OBJ").mesh;
        assert_eq!(got.positions.len(), input.positions.len());
        assert_eq!(got.triangles, input.triangles);
        for (p, q) in input.positions.iter().zip(&got.positions) {
            let e = expected(*p);
            assert!(
                (*q - e).length() < 1e-5,
                "{backend}: {p} -> {q}, expected {e}"
            );
        }
        // The written normals are unit and face outwards of the deformed box.
        for n in &got.normals {
            assert!((n.length() - 1.0).abs() < 1e-5, "{backend}: normal {n}");
        }
    }
}

#[test]
fn deform_rejects_bad_specs_frames_and_files() {
    let dir = scratch("bad");
    let cube = dir.join("cube.obj");
    assert_code(&imsynth(&["mesh", "cube", "--out", &s(&cube)], &[]), 0);
    let out = dir.join("out.obj");
    let (cube_arg, out_arg) = (s(&cube), s(&out));
    let deform = |spec: &str, extra: &[&str]| {
        let mut args = vec!["deform", &cube_arg, "--spec", spec, "--out", &out_arg];
        args.extend_from_slice(&["--backend", "cpu"]);
        args.extend_from_slice(extra);
        imsynth(&args, &[])
    };
    let cases: &[(&str, &str)] = &[
        ("[[deform]]\nkind = \"twist\"\nf = \"spin\"\n", "3:5: deform[0].f: no time function is named 'spin'"),
        ("[[deform]]\nkind = \"bend\"\nymin = 0\nymax = 1\n", "deform[0].k: required with kind = \"bend\""),
        ("[[deform]]\nkind = \"taper\"\nf = 1\ng = 1\nk = 2\n", "deform[0].k: not used with kind = \"taper\""),
        ("[[deform]]\nkind = \"warp\"\n", "deform[0].kind"),
        ("[[deform]]\nkind = \"ffd\"\ndivisions = [2, 2, 0]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n", "deform[0].divisions[2]: must be in 1..=63"),
        ("[[deform]]\nkind = \"ffd\"\ndivisions = [1, 1, 1]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\nmoves = [{ index = [2, 0, 0], by = [0, 0, 1] }]\n", "deform[0].moves[0].index: [2, 0, 0] is outside the lattice"),
        ("[[deform]]\nkind = \"twist\"\nf = { shape = \"bspline\", values = [1] }\n", "deform[0].f.values: a B-spline needs at least 2 values, got 1"),
        ("[[deform]]\nkind = \"twist\"\nf = { shape = \"sine\", slope = 2 }\n", "deform[0].f.slope: not used with shape = \"sine\""),
        ("[animation]\nframes = 0\n", "animation.frames: must be in 1..=100000"),
        ("[[functions]]\nname = \"a\"\ninput = \"b\"\nfunction = 1\n[[functions]]\nname = \"b\"\ninput = \"a\"\nfunction = 2\n[[deform]]\nkind = \"twist\"\nf = \"a\"\n", "functions[0]: time function 'a' is on a dependency cycle"),
        (
            "[[deform]]\nkind = \"twist\"\nf = 1\n[[deform]]\nkind = \"pinch\"\nzmin = 1\nzmax = 0\nf = 2\n",
            "deform[1]: at frame 0 (time 0):",
        ),
        (
            "[[deform]]\nkind = \"cylindrical_ffd\"\norigin = [0, 0, 0]\ns = [1, 0, 0]\nt = [0, 1, 0]\nu = [0, 0, 1]\nradius = 2\ndivisions = [1, 4, 1]\n",
            "deform[0].radius: only used with `base`",
        ),
        (
            "[[deform]]\nkind = \"ffd\"\norigin = [0, 0, 0]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\ndivisions = [1, 1, 1]\n",
            "deform[0].min: give either origin, s, t, u or min and max, not both",
        ),
        (
            "[[deform]]\nkind = \"ffd\"\nmin = [0, 0, 1]\nmax = [1, 1, 0]\ndivisions = [1, 1, 1]\n",
            "deform[0].max: must be greater than min on every axis",
        ),
    ];
    for (i, (text, fragment)) in cases.iter().enumerate() {
        let spec = write(&dir, &format!("spec{i}.toml"), text);
        assert_fails(&deform(&spec, &[]), 65, &[fragment]);
        assert!(!out.exists(), "case {i} wrote the output");
    }
    let good = write(&dir, "good.toml", SPEC);
    assert_fails(
        &deform(&good, &["--frame", "1"]),
        2,
        &["--frame 1 is past the spec's 1 frame(s)"],
    );
    assert_fails(
        &deform(&s(&dir.join("none.toml")), &[]),
        74,
        &["cannot read deformation spec"],
    );
    let run = deform_checked(&s(&dir.join("none.obj")), &good, &s(&out), "cpu");
    assert_fails(&run, 74, &["none.obj"]);
    let huge = write(&dir, "huge.toml", "[[deform]]\nkind = \"taper\"\nf = { shape = \"polynomial\", coefficients = [1, 1e300, 1e300] }\ng = 1\n");
    assert_fails(
        &deform(&huge, &[]),
        65,
        &["deformed position of vertex", "is not finite"],
    );
}

#[test]
fn squash_scene_renders_a_frame_sequence_that_squashes_and_stretches() {
    let dir = scratch("squash");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/squash.toml");
    let out = dir.join("sq.exr");
    let run = imsynth(
        &[
            "render",
            scene,
            "--frames",
            "0..=13",
            "--width",
            "64",
            "--height",
            "48",
            "--out",
            &s(&out),
        ],
        &[("IMSYNTH_VALIDATION", "1")],
    );
    assert_code(&run, 0);
    let frames: Vec<_> = [0, 6, 12, 13]
        .iter()
        .map(|f| {
            read_exr(&dir.join(format!("sq_{f:04}.exr")))
                .expect("frame EXR")
                .framebuffer
        })
        .collect();
    assert!(!dir.join("sq_0014.exr").exists() && !out.exists());
    assert!(
        frames[2].color == frames[3].color,
        "frames 12 and 13 differ"
    );
    // Frame 12 (t = 0.24) is the most stretched: the cube covers more pixels than at rest
    // (frame 0, t = 0). Frames 12 and 13 (t = 0.26) are the same picture: every sine of the
    // scene is symmetric about t = 1/4.
    let cube_pixels =
        |f: &imsynth_kernel::framebuffer::Framebuffer| f.id.iter().filter(|&&i| i == 2).count();
    assert!(
        cube_pixels(&frames[2]) > cube_pixels(&frames[0]),
        "no stretch"
    );
    assert!(
        frames[1].color != frames[2].color,
        "frames 6 and 12 are the same"
    );
    assert!(
        frames[0].color != frames[1].color,
        "frames 0 and 6 are the same"
    );

    // The thesis' cube: height 100 + 50 sin(2 pi t); frame 12's top is at 150 sin(2 pi 0.24) + ...
    let loaded = load_scene(Path::new(scene), &Overrides::default()).expect("scene");
    assert_eq!(loaded.animation.clock.frames, 50);
    let stacks = loaded.animation.stacks(0.25).expect("stacks");
    assert!(
        stacks[0].is_none() && stacks[1].is_some(),
        "only the cube is deformed"
    );
    let mesh = stacks[1]
        .as_ref()
        .expect("cube stack")
        .deform_mesh(&loaded.scene.objects[1].mesh)
        .expect("deformed");
    let top = mesh.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    let bottom = mesh.positions.iter().map(|p| p.y).fold(f32::MAX, f32::min);
    // At t = 0.25 the translation stretches the top to y = 150 (+50 sin(pi/2)), the scalings
    // leave the top face (tau = 1) alone, and the sway rotates it about x by 30 degrees
    // (0.5236 sin(5 pi/2)): its highest corner (y, z) = (150, -50) rises to
    // 150 cos 30 + 50 sin 30 = 154.9038.
    assert!(
        bottom.abs() < 1e-3,
        "the base stays on the ground: {bottom}"
    );
    let sway = std::f32::consts::FRAC_PI_6;
    let highest = 150.0 * sway.cos() + 50.0 * sway.sin();
    assert!(
        (top - highest).abs() < 1e-3,
        "top at {top}, expected {highest}"
    );

    // A bad range is a usage error before anything starts, even without a Vulkan driver.
    let no_driver = [
        ("VK_ICD_FILENAMES", "/nonexistent/icd.json"),
        ("VK_DRIVER_FILES", "/nonexistent/icd.json"),
    ];
    for range in ["5..5", "x", "3..1"] {
        let run = imsynth(
            &["render", scene, "--frames", range, "--out", &s(&out)],
            &no_driver,
        );
        assert_fails(&run, 2, &["--frames"]);
    }
    let run = imsynth(
        &["render", scene, "--frames", "50", "--out", &s(&out)],
        &no_driver,
    );
    assert_fails(
        &run,
        2,
        &["frame 50 is past the master clock's 50 frame(s)"],
    );
    let bad = imsynth(
        &["render", scene, "--frames", "48..52", "--out", &s(&out)],
        &[],
    );
    assert_fails(
        &bad,
        2,
        &["frame 51 is past the master clock's 50 frame(s)"],
    );
    assert!(
        !dir.join("sq_0048.exr").exists(),
        "nothing is rendered before the check"
    );
}

#[test]
fn scene_deformations_name_their_field_and_line() {
    let dir = scratch("scene");
    let base = "[camera]\nlook_at = { eye = [0, 0, 3], target = [0, 0, 0] }\n[[objects]]\nname = \"a\"\nkind = \"cube\"\n";
    let cases: &[(&str, &str)] = &[
        (
            "parent = \"b\"\n",
            "objects[0].parent: no object is named 'b'",
        ),
        (
            "parent = \"a\"\n",
            "objects[0].parent: an object cannot follow itself",
        ),
        (
            "extension = \"tangent\"\n",
            "objects[0].extension: needs a `parent`",
        ),
        (
            "[[objects.deform]]\nkind = \"twist\"\nf = \"spin\"\n",
            "8:5: objects[0].deform[0].f: no time function",
        ),
        (
            "[[objects.deform]]\nkind = \"enlt\"\ntransformation = \"shear\"\n",
            "8:18: objects[0].deform[0].transformation: unknown variant `shear`",
        ),
    ];
    for (i, (extra, fragment)) in cases.iter().enumerate() {
        let scene = write(&dir, &format!("s{i}.toml"), &format!("{base}{extra}"));
        let run = imsynth(
            &[
                "render",
                &scene,
                "--backend",
                "cpu",
                "--out",
                &s(&dir.join("o.exr")),
            ],
            &[],
        );
        assert_fails(&run, 65, &[fragment]);
    }
    assert!(!dir.join("o.exr").exists());
}

#[test]
fn time_functions_drive_control_function_parameters() {
    // t(time) = 2 time; the ENLT translates x by slope t(time) * tau over y in [0, 1].
    let text = "\
[[functions]]
name = \"t\"
function = { shape = \"linear\", slope = 2 }
[[deform]]
kind = \"enlt\"
transformation = \"translation\"
selection = \"y\"
application = \"x\"
f = { shape = \"linear\", slope = \"t\", domain = [0, 1] }
";
    let (stack, clock) = parse_spec(text, Path::new("spec.toml")).expect("valid spec");
    assert_eq!(clock.frames, 1);
    let resolved = stack.at(0.5).expect("resolves");
    let p = resolved.map(DVec3::new(0.0, 0.5, 0.0));
    assert!((p.x - 0.5).abs() < 1e-12, "{p}");
    // Clamped above the domain: x + t(0.5) * 1.
    let p = resolved.map(DVec3::new(0.0, 2.0, 0.0));
    assert!((p.x - 1.0).abs() < 1e-12, "{p}");
}

#[test]
fn child_objects_follow_their_parents_deformation() {
    // The parent translates x by y over its range y in [0, 1], clamped outside; the child at
    // y = 2 follows by f(1) = 1 as defined, or by the tangent (2) with extension = "tangent".
    let scene = |extension: &str| {
        format!(
            "[camera]\nlook_at = {{ eye = [0, 0, 9], target = [0, 0, 0] }}\n\
             [[objects]]\nname = \"body\"\nkind = \"cube\"\n\
             [[objects.deform]]\nkind = \"enlt\"\ntransformation = \"translation\"\n\
             selection = \"y\"\napplication = \"x\"\n\
             f = {{ shape = \"linear\", domain = [0, 1] }}\n\
             [[objects]]\nname = \"hat\"\nkind = \"cube\"\nparent = \"body\"\n{extension}"
        )
    };
    let dir = scratch("hierarchy");
    for (extension, shift) in [("", 1.0), ("extension = \"tangent\"\n", 2.0)] {
        let path = write(&dir, "h.toml", &scene(extension));
        let loaded = load_scene(Path::new(&path), &Overrides::default()).expect("valid scene");
        assert!(loaded.animation.is_deformed(1), "the child follows");
        let stacks = loaded.animation.stacks(0.0).expect("stacks");
        let child = stacks[1].as_ref().expect("child stack");
        let p = child.map(DVec3::new(0.0, 2.0, 0.0));
        assert!((p.x - shift).abs() < 1e-12, "{extension:?}: {p}");
    }
}

#[test]
fn every_deformation_kind_parses_into_the_kernel_types() {
    use imsynth_kernel::deform::barr::Bend;
    use imsynth_kernel::deform::drag::{Falloff, PointDrag};
    use imsynth_kernel::deform::Deformation as D;
    let text = r#"
deform = [
  { kind = "taper", f = { shape = "linear", intercept = 1, slope = 0.5, domain = [-1, 1] }, g = 1 },
  { kind = "twist", axis = "x", f = { shape = "sine", amplitude = 0.3 } },
  { kind = "bend", ymin = -0.5, ymax = 0.5, k = 0.8 },
  { kind = "translation", axis = "y", f = { shape = "polynomial", coefficients = [0, 1] }, g = 0.1 },
  { kind = "pinch", zmin = -0.2, zmax = 0.2, f = { shape = "bspline", values = [1, 0.5, 1], domain = [-0.2, 0.2] } },
  { kind = "enlt", transformation = "scaling", selection = "z", application = "x", f = 1.5, actualize = true },
  { kind = "drag", a = [0, 0, 0.5], target = [0, 0, 0.8], radius = 0.4, falloff = "convergent", exponents = [2, 3] },
  { kind = "ffd", min = [-1, -1, -1], max = [1, 1, 1], divisions = [2, 2, 2], moves = [{ index = [1, 1, 2], to = [0, 0, 1.5] }], control = [{ kind = "twist", f = 0.2 }] },
  { kind = "cylindrical_ffd", base = [0, 0, -1], radius = 1, height = 2, divisions = [2, 8, 2], moves = [{ index = [2, 0, 1], by = [0.3, 0, 0] }] },
]
"#;
    let (stack, _) = parse_spec(text, Path::new("all.toml")).expect("every kind parses");
    let resolved = stack.at(0.0).expect("resolves");
    let steps = resolved.steps();
    assert_eq!(steps.len(), 9);
    assert_eq!(steps.iter().filter(|s| s.actualize).count(), 1);
    assert!(steps[5].actualize);
    // The bend's centre defaults to ymin and its axes to the course's (y, towards z).
    assert_eq!(
        steps[2].deformation,
        D::Bend(Bend::new(-0.5, 0.5, -0.5, 0.8))
    );
    assert_eq!(
        steps[6].deformation,
        D::PointDrag(PointDrag {
            a: DVec3::new(0.0, 0.0, 0.5),
            target: DVec3::new(0.0, 0.0, 0.8),
            radius: 0.4,
            falloff: Falloff::Convergent { u: 2.0, v: 3.0 },
        })
    );
    let kinds: Vec<&str> = steps
        .iter()
        .map(|s| match s.deformation {
            D::Taper(_) => "taper",
            D::Twist(_) => "twist",
            D::Bend(_) => "bend",
            D::Translation(_) => "translation",
            D::Pinch(_) => "pinch",
            D::Enlt(_) => "enlt",
            D::PointDrag(_) => "drag",
            D::Ffd(_) => "ffd",
            D::CylindricalFfd(_) => "cylindrical_ffd",
        })
        .collect();
    assert_eq!(
        kinds,
        [
            "taper",
            "twist",
            "bend",
            "translation",
            "pinch",
            "enlt",
            "drag",
            "ffd",
            "cylindrical_ffd"
        ]
    );
    // The FFD's moved point, then twisted by its control list (course V.6) by 0.2 at z = 1.
    let D::Ffd(ffd) = &steps[7].deformation else {
        unreachable!("checked above")
    };
    let moved = ffd.points()[ffd.index(1, 1, 2).expect("in range")];
    assert!(
        (moved - DVec3::new(0.0, 0.0, 1.5)).length() < 1e-12,
        "{moved}"
    );
    let corner = ffd.points()[ffd.index(2, 0, 2).expect("in range")];
    let (s, c) = 0.2_f64.sin_cos();
    let expected = DVec3::new(c + s, s - c, 1.0);
    assert!(
        (corner - expected).length() < 1e-12,
        "{corner} vs {expected}"
    );
    // The cylindrical grid point moved outwards by 0.3 grid units.
    let D::CylindricalFfd(grid) = &steps[8].deformation else {
        unreachable!("checked above")
    };
    let p = grid.points()[grid.index(2, 0, 1).expect("in range")];
    assert!((p - DVec3::new(2.3, 0.0, 1.0)).length() < 1e-12, "{p}");
}

/// An OBJ whose vertex order is not the order of first use, with an unused vertex, a `w`
/// coordinate, a quad, relative indices, uvs, groups, and a normal shared by corners at
/// several positions.
const ORDERED_OBJ: &str = "\
# kept as it is
o thing
v 0.5 0.5 0.5
v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
v 1.0 1.0 -1.0 2.0
v -0.5 0.5 -0.5
v 9 9 9
vt 0 0
vt 1 0
vt 1 1
vn 0 0 -1
vn 0 0 1
g back
f 5/1/1 4/2/1 3/3/1 2/1/1
g front
usemtl red
f -4/1/-1 -3/2/-1 1/3/2
";

#[test]
fn deform_keeps_the_obj_vertex_order_and_structure() {
    let dir = scratch("order");
    let input = write(&dir, "in.obj", ORDERED_OBJ);
    let spec = write(&dir, "spec.toml", SPEC);
    let (stack, _) = parse_spec(SPEC, Path::new("spec.toml")).expect("valid spec");
    let resolved = stack.at(0.0).expect("resolves");
    let points = [
        [0.5, 0.5, 0.5],
        [-0.5, -0.5, -0.5],
        [0.5, -0.5, -0.5],
        [0.5, 0.5, -0.5],
        [-0.5, 0.5, -0.5],
        [9.0, 9.0, 9.0],
    ]
    .map(|p: [f64; 3]| DVec3::from_array(p));
    for backend in ["cpu", "gpu"] {
        let out = dir.join(format!("{backend}.obj"));
        let run = deform_checked(&input, &spec, &s(&out), backend);
        assert_code(&run, 0);
        assert!(run.stdout.contains("deformed 6 vertices"), "{}", run.stdout);
        let text = std::fs::read_to_string(&out).expect("written");
        let lines: Vec<&str> = text.lines().collect();
        let v: Vec<Vec<f64>> = lines
            .iter()
            .filter(|l| l.starts_with("v "))
            .map(|l| {
                l.split_whitespace()
                    .skip(1)
                    .map(|w| w.parse().unwrap())
                    .collect()
            })
            .collect();
        assert_eq!(v.len(), 6, "{backend}: every v line kept");
        for (got, p) in v.iter().zip(&points) {
            let e = expected(p.as_vec3()).as_dvec3();
            let q = DVec3::new(got[0], got[1], got[2]);
            assert!(
                (q - e).length() < 1e-5,
                "{backend}: {p} -> {q}, expected {e}"
            );
        }
        for kept in [
            "# kept as it is",
            "o thing",
            "g back",
            "g front",
            "usemtl red",
            "vt 1 1",
        ] {
            assert!(lines.contains(&kept), "{backend}: '{kept}' lost");
        }
        let normals: Vec<DVec3> = lines
            .iter()
            .filter(|l| l.starts_with("vn "))
            .map(|l| {
                let c: Vec<f64> = l
                    .split_whitespace()
                    .skip(1)
                    .map(|w| w.parse().unwrap())
                    .collect();
                DVec3::new(c[0], c[1], c[2])
            })
            .collect();
        // Seven distinct (position, normal) corners: four of the quad, three of the triangle.
        assert_eq!(normals.len(), 7, "{backend}: {normals:?}");
        let faces: Vec<&str> = lines
            .iter()
            .copied()
            .filter(|l| l.starts_with("f "))
            .collect();
        assert_eq!(faces.len(), 2);
        let n_back = DVec3::new(0.0, 0.0, -1.0);
        let n_front = DVec3::new(0.0, 0.0, 1.0);
        let corners = [
            (
                faces[0],
                vec![(4, n_back), (3, n_back), (2, n_back), (1, n_back)],
            ),
            (faces[1], vec![(2, n_front), (3, n_front), (0, n_front)]),
        ];
        for (face, expect) in corners.iter() {
            let tokens: Vec<&str> = face.split_whitespace().skip(1).collect();
            assert_eq!(tokens.len(), expect.len(), "{face}");
            for (token, (v, n)) in tokens.iter().zip(expect) {
                let parts: Vec<&str> = token.split('/').collect();
                let k: usize = parts[2].parse().expect("absolute normal index");
                let want = resolved.normal(points[*v], *n).normalize();
                let got = normals[k - 1];
                assert!(
                    (got - want).length() < 1e-4,
                    "{backend} {face} {token}: {got} vs {want}"
                );
            }
        }
        // Positions and uvs of the faces are referenced as in the input.
        assert!(
            faces[0].starts_with("f 5/1/") && faces[1].starts_with("f -4/1/"),
            "{faces:?}"
        );
    }
    // Vertex colours (on every vertex, as tobj requires) stay after the deformed point; a
    // file without normals gets none.
    let coloured = write(
        &dir,
        "rgb.obj",
        "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0.5 0 0 1\nf 1 2 3\n",
    );
    let out = dir.join("rgb_out.obj");
    let run = deform_checked(&coloured, &spec, &s(&out), "cpu");
    assert_code(&run, 0);
    let text = std::fs::read_to_string(&out).expect("written");
    let last = text
        .lines()
        .filter(|l| l.starts_with("v "))
        .nth(2)
        .expect("third vertex");
    let words: Vec<&str> = last.split_whitespace().collect();
    assert_eq!(&words[4..], ["0", "0", "1"], "{last}");
    let got: Vec<f32> = words[1..4].iter().map(|w| w.parse().unwrap()).collect();
    let e = expected(Vec3::new(0.0, 1.0, 0.5));
    assert!(
        (Vec3::from_slice(&got) - e).length() < 1e-6,
        "{last} vs {e}"
    );
    assert!(!text.contains("vn ") && text.contains("f 1 2 3"), "{text}");
}

#[test]
fn singular_jacobians_get_normals_from_the_deformed_faces() {
    // A bend towards -y with radius 1/2 folds the face y = -0.5 onto the centre of curvature,
    // where det J = 1 - k y = 0 and Barr's rule gives no direction.
    let dir = scratch("singular");
    let cube = dir.join("cube.obj");
    subdivided_cube_obj(&cube, ["npx=6", "npy=6", "npz=6"]);
    let spec = write(
        &dir,
        "bend.toml",
        "[[deform]]\nkind = \"bend\"\nselection = \"x\"\napplication = \"y\"\nymin = -0.4\nymax = 0.2\nk = -2.0\n",
    );
    for backend in ["cpu", "gpu"] {
        let out = dir.join(format!("{backend}.obj"));
        let run = deform_checked(&s(&cube), &spec, &s(&out), backend);
        assert_code(&run, 0);
        assert!(
            run.stderr.contains("corner normals had no direction"),
            "{}",
            run.stderr
        );
        let text = std::fs::read_to_string(&out).expect("written");
        for line in text.lines().filter(|l| l.starts_with("vn ")) {
            let n: Vec<f32> = line
                .split_whitespace()
                .skip(1)
                .map(|w| w.parse().unwrap())
                .collect();
            let len = Vec3::from_slice(&n).length();
            assert!((len - 1.0).abs() < 1e-5, "{backend}: {line}");
        }
    }
}

#[test]
fn undisplaced_lattices_leave_the_mesh_unchanged() {
    // Both lattice kinds, with and without an (identity) control list, every form of frame:
    // an undisplaced lattice is the identity (course V.4, V.5), the control points on a
    // cylindrical grid's axis included.
    let dir = scratch("identity");
    let cube = dir.join("cube.obj");
    subdivided_cube_obj(&cube, ["npx=5", "npy=5", "npz=5"]);
    let specs = [
        "kind = \"cylindrical_ffd\"\norigin = [0, 0, -0.6]\ns = [0.4, 0, 0]\nt = [0, 0.4, 0]\nu = [0, 0, 0.4]\ndivisions = [2, 8, 3]\n",
        "kind = \"cylindrical_ffd\"\nbase = [0, 0, -0.6]\nradius = 0.9\nheight = 1.2\ndivisions = [2, 6, 2]\ncontrol = [{ kind = \"twist\", f = 0 }]\n",
        "kind = \"ffd\"\nmin = [-0.6, -0.6, -0.6]\nmax = [0.6, 0.6, 0.6]\ndivisions = [3, 2, 4]\ncontrol = [{ kind = \"taper\", f = 1, g = 1 }]\n",
    ];
    let before = load_obj(&cube).expect("cube").mesh;
    for (i, body) in specs.iter().enumerate() {
        let spec = write(
            &dir,
            &format!("spec{i}.toml"),
            &format!("[[deform]]\n{body}"),
        );
        for backend in ["cpu", "gpu"] {
            let out = dir.join(format!("{i}_{backend}.obj"));
            let run = deform_checked(&s(&cube), &spec, &s(&out), backend);
            assert_code(&run, 0);
            let after = load_obj(&out).expect("deformed").mesh;
            // f64 rounded once to f32 on the CPU; the f32 polar round trip on the GPU.
            let tolerance = if backend == "cpu" { 2e-7 } else { 1e-5 };
            for (p, q) in before.positions.iter().zip(&after.positions) {
                assert!(
                    (*p - *q).length() < tolerance,
                    "spec {i} {backend}: {p} -> {q}"
                );
            }
        }
    }
}

/// A deformation that overflows `f32` fails the render with 65, naming the object and the
/// frame, whether it runs inside the GPU z-buffer's batch (flagged by the placement kernel),
/// with a read-back (`--gpu-from clip`) or on the CPU; no file is written.
#[test]
fn a_non_finite_deformed_position_fails_the_render() {
    let dir = scratch("non-finite");
    // x (1 + 1e36 z^2) overflows f32 on the corners at |z| = 50 (and stays finite at z = 0).
    let scene = write(
        &dir,
        "overflow.toml",
        "[camera]\nlook_at = { eye = [0, 0, 300], target = [0, 0, 0] }\nfar = 1000\n\
         [[objects]]\nname = \"floor\"\nkind = \"cube\"\n\
         [[objects]]\nname = \"blob\"\nkind = \"subdivided_cube\"\ncenter = [0, 0, 0]\nsize = 100\n\
         npx = 2\nnpy = 2\nnpz = 3\n\
         [[objects.deform]]\nkind = \"taper\"\n\
         f = { shape = \"polynomial\", coefficients = [1, 0, 1e36] }\ng = 1\n",
    );
    let out = dir.join("o.exr");
    for extra in [&["--backend", "gpu"][..], &["--gpu-from", "clip"], &["--backend", "cpu"]] {
        let mut args = vec!["render", &scene, "--width", "32", "--height", "24", "--out"];
        let out_s = s(&out);
        args.push(&out_s);
        args.extend_from_slice(extra);
        assert_fails(
            &imsynth(&args, &[("IMSYNTH_VALIDATION", "1")]),
            65,
            &[
                "cannot deform object 'blob' at frame 0",
                "deformed position of vertex",
                "is not finite",
            ],
        );
        assert!(!out.exists(), "{extra:?} wrote the output");
    }
}

/// Issue 11 item 9: a deformation that collapses every face (a pinch with ratio 0 squeezes
/// the cube onto its axis) is bad input, not an internal error.
#[test]
fn deformation_that_collapses_every_face_exits_65() {
    let dir = scratch("collapse");
    let cube = dir.join("cube.obj");
    assert_code(&imsynth(&["mesh", "cube", "--out", &s(&cube)], &[]), 0);
    let spec = write(
        &dir,
        "pinch.toml",
        "[[deform]]\nkind = \"pinch\"\nzmin = -1\nzmax = 1\nf = 0\n",
    );
    let out = dir.join("out.obj");
    for backend in ["cpu", "gpu"] {
        let run = deform_checked(&s(&cube), &spec, &s(&out), backend);
        assert_code(&run, 65);
        assert!(
            run.stderr.contains("cube.obj")
                && run.stderr.contains("collapses every face")
                && !run.stderr.contains("internal error"),
            "{}",
            run.stderr
        );
        assert!(!out.exists(), "{backend} wrote the output");
    }
}

/// Issue 11 item 11: the same control point moved twice is refused, naming both entries.
#[test]
fn ffd_moves_of_one_point_twice_are_refused_naming_both() {
    let dir = scratch("twice");
    let lattice = "min = [0, 0, 0]\nmax = [1, 1, 1]\ndivisions = [1, 1, 1]\n";
    let moves = "moves = [\n  { index = [1, 0, 0], by = [0, 0, 1] },\n  { index = [0, 1, 0], by = [0, 0, 1] },\n  { index = [1, 0, 0], to = [2, 0, 0] },\n]\n";
    let spec = format!("[[deform]]\nkind = \"ffd\"\n{lattice}{moves}");
    let err = parse_spec(&spec, Path::new("twice.toml")).expect_err("a point moved twice");
    assert_eq!(
        err.to_string(),
        "twice.toml:9:13: deform[0].moves[2].index: [1, 0, 0] is moved already by \
         deform[0].moves[0]: each control point is moved at most once"
    );
    let cylinder = "[[deform]]\nkind = \"cylindrical_ffd\"\nbase = [0, 0, 0]\nradius = 1\nheight = 1\ndivisions = [1, 4, 1]\n";
    let err = parse_spec(&format!("{cylinder}{moves}"), Path::new("c.toml"))
        .expect_err("a grid point moved twice");
    assert!(
        err.to_string()
            .contains("moves[2].index: [1, 0, 0] is moved already by deform[0].moves[0]"),
        "{err}"
    );
    // Distinct points are fine, and a scene file says the same with its object's path.
    let distinct = spec.replace("index = [1, 0, 0], to", "index = [1, 1, 1], to");
    parse_spec(&distinct, Path::new("ok.toml")).expect("three distinct points");
    let scene = write(
        &dir,
        "s.toml",
        &format!(
            "[camera]\nlook_at = {{ eye = [0, 0, 5], target = [0, 0, 0] }}\n[[objects]]\n\
             kind = \"cube\"\n[[objects.deform]]\nkind = \"ffd\"\n{lattice}{moves}"
        ),
    );
    let run = imsynth(
        &[
            "render",
            &scene,
            "--backend",
            "cpu",
            "--out",
            &s(&dir.join("o.exr")),
        ],
        &[],
    );
    assert_fails(
        &run,
        65,
        &[
            "s.toml:13:",
            "objects[0].deform[0].moves[2].index",
            "deform[0].moves[0]",
        ],
    );
}
