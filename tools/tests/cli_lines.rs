//! `imsynth render --style`: line drawings from the objects' virtual lights (thesis 2.3, 3.2,
//! 3.5) on the CPU and the GPU z-buffer, frame sequences, the SVG chains, and bad input.

mod common;

use common::{assert_code, assert_fails, imsynth, s, write, TINY};
use imsynth_scene::io::exr::read_exr;

fn scratch(name: &str) -> std::path::PathBuf {
    common::scratch("cli_lines", name)
}

/// Renders `scene` (text) with `extra` options to `dir/o.exr` (+ `o.svg`) and returns the run.
fn render(dir: &std::path::Path, scene: &str, extra: &[&str], env: &[(&str, &str)]) -> common::Run {
    let path = write(dir, "scene.toml", scene);
    let out = s(&dir.join("o.exr"));
    imsynth(&[&["render", &path, "--out", &out], extra].concat(), env)
}

/// Pixels whose colour is within 0.05 of `c` in every channel.
fn pixels_near(color: &[[f32; 4]], c: [f32; 3]) -> usize {
    color
        .iter()
        .filter(|p| (0..3).all(|k| (p[k] - c[k]).abs() < 0.05))
        .count()
}

const INK: [f32; 3] = [0.02, 0.02, 0.03];

#[test]
fn sketches_are_drawn_over_the_flat_image_and_written_as_svg() {
    let dir = scratch("flat");
    let svg = s(&dir.join("o.svg"));
    let args = [
        "--backend",
        "cpu",
        "--style",
        "flat",
        "--width",
        "96",
        "--height",
        "64",
        "--png",
        "--svg",
        &svg,
    ];
    // A light grey background, so that only the lines are near the ink colour.
    let scene = TINY.replacen("[image]\n", "[image]\nbackground = [0.8, 0.8, 0.8]\n", 1);
    let run = render(&dir, &scene, &args, &[]);
    assert_code(&run, 0);
    assert!(
        run.stdout.contains(&format!("wrote {svg}")),
        "{}",
        run.stdout
    );
    let fb = read_exr(&dir.join("o.exr")).unwrap().framebuffer;
    assert_eq!((fb.width, fb.height), (96, 64));
    let ink = pixels_near(&fb.color, INK);
    // Outlines of a sphere and a cube: many pixels, but far from all of them.
    assert!(ink > 60 && ink < fb.len() / 3, "{ink} ink pixels");
    // Ink lies on or next to the objects, never far out in the background.
    for y in 0..64_usize {
        for x in 0..96_usize {
            let i = y * 96 + x;
            if pixels_near(&fb.color[i..=i], INK) == 1 {
                let near = (y.saturating_sub(3)..(y + 4).min(64)).any(|yy| {
                    (x.saturating_sub(3)..(x + 4).min(96)).any(|xx| fb.id[yy * 96 + xx] != 0)
                });
                assert!(near, "ink at ({x}, {y}) far from every object");
            }
        }
    }
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"96\" height=\"64\"")
    );
    assert!(text.contains("<g id=\"visible\"") && text.contains("<g id=\"hidden\""));
    assert!(
        text.matches("<polyline class=\"external\"").count() >= 2,
        "{text}"
    );
    assert!(dir.join("o.png").exists());
    // Deterministic: the same pixels in every channel, the same SVG and PNG byte for byte
    // (the EXR header's attribute order comes from a hash map, so not its bytes).
    let png = std::fs::read(dir.join("o.png")).unwrap();
    assert_code(&render(&dir, &scene, &args, &[]), 0);
    assert_eq!(fb, read_exr(&dir.join("o.exr")).unwrap().framebuffer);
    assert_eq!(png, std::fs::read(dir.join("o.png")).unwrap());
    assert_eq!(text, std::fs::read_to_string(&svg).unwrap());
}

#[test]
fn every_style_and_mode_renders_and_paper_styles_keep_the_paper() {
    let dir = scratch("styles");
    let mut ink = std::collections::BTreeMap::new();
    for style in [
        "wireframe",
        "sketches",
        "flat",
        "two_tone",
        "gouraud",
        "specular",
    ] {
        for mode in ["1", "2", "3"] {
            let args = [
                "--backend",
                "cpu",
                "--style",
                style,
                "--lines-mode",
                mode,
                "--width",
                "64",
                "--height",
                "48",
            ];
            assert_code(&render(&dir, TINY, &args, &[]), 0);
            let fb = read_exr(&dir.join("o.exr")).unwrap().framebuffer;
            if style == "sketches" || style == "wireframe" {
                // Paper (exactly white) wherever no line passes: most of the image.
                let paper = fb
                    .color
                    .iter()
                    .filter(|p| p[..3] == [1.0, 1.0, 1.0])
                    .count();
                let dark = fb.color.iter().filter(|p| p[0] < 0.5).count();
                assert!(
                    paper > fb.len() / 2,
                    "{style} mode {mode}: {paper} paper pixels"
                );
                assert!(dark > 0, "{style} mode {mode}: no lines");
            }
            ink.insert((style, mode), pixels_near(&fb.color, INK));
        }
    }
    // The wireframe draws every edge, so more ink than the sketches alone.
    assert!(
        ink[&("wireframe", "3")] > ink[&("sketches", "3")],
        "{ink:?}"
    );
    // Mode 1 omits nothing visible that mode 3 draws in front: both draw the outlines.
    assert!(
        ink[&("sketches", "1")] > 0 && ink[&("sketches", "2")] > 0,
        "{ink:?}"
    );
}

#[test]
fn a_deformed_sequence_becomes_a_line_drawn_animation() {
    let dir = scratch("squash");
    let scene = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/squash.toml"
    ))
    .unwrap();
    let svg = s(&dir.join("o.svg"));
    let args = [
        "--backend",
        "cpu",
        "--style",
        "two_tone",
        "--frames",
        "0..=2",
        "--width",
        "120",
        "--height",
        "90",
        "--svg",
        &svg,
    ];
    let run = render(&dir, &scene, &args, &[]);
    assert_code(&run, 0);
    let texts: Vec<String> = (0..3)
        .map(|f| {
            assert!(dir.join(format!("o_{f:04}.exr")).exists());
            std::fs::read_to_string(dir.join(format!("o_{f:04}.svg"))).unwrap()
        })
        .collect();
    assert!(texts.iter().all(|t| t.contains("<polyline")));
    // The cube squashes: its outline moves between frames.
    assert_ne!(texts[0], texts[2]);
}

#[test]
fn the_gpu_z_buffer_gives_the_same_chains() {
    let dir = scratch("gpu");
    let svg = s(&dir.join("o.svg"));
    let base = [
        "--style", "flat", "--width", "64", "--height", "48", "--svg", &svg,
    ];
    assert_code(
        &render(
            &dir,
            TINY,
            &[&base[..], &["--backend", "cpu"]].concat(),
            &[],
        ),
        0,
    );
    let cpu = std::fs::read_to_string(&svg).unwrap();
    let run = render(
        &dir,
        TINY,
        &[&base[..], &["--backend", "gpu"]].concat(),
        &[("IMSYNTH_VALIDATION", "1")],
    );
    assert_code(&run, 0);
    assert!(
        !run.stderr.contains("validation layer reported"),
        "{}",
        run.stderr
    );
    assert_eq!(cpu, std::fs::read_to_string(&svg).unwrap());
    let fb = read_exr(&dir.join("o.exr")).unwrap().framebuffer;
    assert!(pixels_near(&fb.color, INK) > 0);
}

#[test]
fn line_options_are_checked() {
    let cases: &[(&[&str], &str)] = &[
        (&["render", "--lines-mode", "2"], "only apply with --style"),
        (&["render", "--svg", "a.svg"], "only apply with --style"),
        (
            &["render", "--style", "flat", "--lines-mode", "4"],
            "--lines-mode",
        ),
        (&["render", "--style", "toon"], "toon"),
        (
            &["render", "--style", "flat", "--renderer", "raytrace"],
            "needs --renderer zbuffer",
        ),
        (
            &["render", "--style", "flat", "--svg", "a.png"],
            "--svg must name an .svg file",
        ),
        (
            &[
                "render",
                "--style",
                "flat",
                "--hidden",
                "omit",
                "--lines-mode",
                "3",
            ],
            "--hidden only applies to --lines-mode 1",
        ),
    ];
    for (args, fragment) in cases {
        assert_fails(&imsynth(args, &[]), 2, &[fragment]);
    }
}

#[test]
fn malformed_virtual_lights_exit_65_with_file_line_and_field() {
    let dir = scratch("malformed");
    let head = "[camera]\nlook_at = { eye = [0, 0, 3], target = [0, 0, 0] }\n[[objects]]\nkind = \"sphere\"\n";
    let cases = [
        (
            "[[objects.virtual_lights]]\ndirection = [0, 0, 0]\n",
            "6:13: objects[0].virtual_lights[0].direction: a direction must not be zero",
        ),
        (
            "[[objects.virtual_lights]]\nnormals = { gt = 200 }\n",
            "6:18: objects[0].virtual_lights[0].normals.gt: must be in [-180, 180]",
        ),
        (
            "[[objects.virtual_lights]]\nillumination = \"specular\"\n",
            "objects[0].virtual_lights[0].exponent: a specular light needs an exponent",
        ),
        (
            "[[objects.virtual_lights]]\ncolour = 1\n",
            "6:1: objects[0].virtual_lights[0]: unknown field `colour`, expected one of `illumination`",
        ),
        (
            "line_combination = [{ light = 2 }]\n",
            "5:31: objects[0].line_combination[0].light: light 2 does not exist (1 defined)",
        ),
        (
            "[[objects.edge_attributes]]\nattribute = \"never\"\n",
            "objects[0].edge_attributes[0]: needs exactly one of edges, pairs and inside",
        ),
        (
            "[[objects.virtual_lights]]\nface1 = { gt = 10, ge = 20 }\n",
            "objects[0].virtual_lights[0].face1: give at most one of gt and ge",
        ),
    ];
    for (tail, fragment) in cases {
        let scene = write(&dir, "bad.toml", &format!("{head}{tail}"));
        let run = imsynth(
            &[
                "render",
                &scene,
                "--backend",
                "cpu",
                "--style",
                "flat",
                "--out",
                &s(&dir.join("o.exr")),
            ],
            &[],
        );
        assert_fails(&run, 65, &[&format!("{scene}:"), fragment]);
        assert!(!dir.join("o.exr").exists());
    }
}

#[test]
fn non_manifold_meshes_are_refused_or_split_as_asked() {
    let dir = scratch("non_manifold");
    // Three triangles on the edge 1-2 (a fin).
    write(
        &dir,
        "fin.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv -1 0 0\nvt 0 0\nvn 0 0 1\n\
         f 1/1/1 2/1/1 3/1/1\nf 2/1/1 4/1/1 3/1/1\nf 2/1/1 5/1/1 3/1/1\n",
    );
    let scene = "[camera]\nlook_at = { eye = [2, 1, 3], target = [0, 0.3, 0] }\n[[objects]]\nkind = \"obj\"\npath = \"fin.obj\"\n";
    let run = render(&dir, scene, &["--backend", "cpu", "--style", "flat"], &[]);
    assert_fails(&run, 65, &["non-manifold edge between vertices 1 and 2"]);
    let split = format!("{scene}non_manifold = \"split\"\n");
    assert_code(
        &render(&dir, &split, &["--backend", "cpu", "--style", "flat"], &[]),
        0,
    );
    // Without --style the mesh is an ordinary mesh.
    assert_code(&render(&dir, scene, &["--backend", "cpu"], &[]), 0);
}

#[test]
fn a_scene_without_sketches_renders_with_a_warning() {
    let dir = scratch("no_sketch");
    // A sphere has no crease sharper than 170 degrees, and its only light selects nothing
    // else (it replaces the default observer light).
    let sole = "[image]\nwidth = 24\nheight = 16\n[camera]\nlook_at = { eye = [0, 1, 4], target = [0, 0, 0] }\n[[objects]]\nkind = \"sphere\"\n[[objects.virtual_lights]]\nnormals = { gt = 170 }\n";
    let run = render(&dir, sole, &["--backend", "cpu", "--style", "flat"], &[]);
    assert_code(&run, 0);
    assert!(
        run.stderr.contains("warning: no edge is a sketch"),
        "{}",
        run.stderr
    );
    assert!(dir.join("o.exr").exists());
    // In a sequence the warning names the frame.
    let scene = format!("[animation]\nframes = 2\n{sole}");
    let run = render(
        &dir,
        &scene,
        &["--backend", "cpu", "--style", "flat", "--frames", "0..2"],
        &[],
    );
    assert_code(&run, 0);
    for f in 0..2 {
        assert!(
            run.stderr
                .contains(&format!("warning: frame {f}: no edge is a sketch")),
            "{}",
            run.stderr
        );
    }
}

#[test]
fn the_lines_scene_draws_external_and_internal_sketches_with_hidden_pieces() {
    let dir = scratch("lines_scene");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/lines.toml");
    let draw = |name: &str, extra: &[&str]| {
        let svg = s(&dir.join(format!("{name}.svg")));
        let out = s(&dir.join(format!("{name}.exr")));
        let args = [
            &[
                "render",
                scene,
                "--backend",
                "cpu",
                "--style",
                "sketches",
                "--width",
                "160",
                "--height",
                "120",
                "--svg",
                &svg,
                "--out",
                &out,
            ][..],
            extra,
        ]
        .concat();
        assert_code(&imsynth(&args, &[]), 0);
        let text = std::fs::read_to_string(&svg).unwrap();
        let fb = read_exr(&dir.join(format!("{name}.exr")))
            .unwrap()
            .framebuffer;
        (text, fb)
    };
    let hidden_group = |text: &str| -> usize {
        let start = text.find("<g id=\"hidden\"").unwrap();
        let end = text.find("<g id=\"visible\"").unwrap();
        text[start..end].matches("<polyline").count()
    };
    let (dashed, fb) = draw("dashed", &[]);
    // External sketches of both objects, internal ones (the cube's creases, the torus'
    // terminator), and pieces hidden by the cube or by the objects themselves.
    assert!(
        dashed.matches("class=\"external\"").count() >= 2,
        "{dashed}"
    );
    assert!(dashed.contains("class=\"internal\""), "{dashed}");
    assert!(hidden_group(&dashed) > 0, "{dashed}");
    // Dashed hidden pieces are grey on the paper.
    let grey = |fb: &imsynth_kernel::framebuffer::Framebuffer| {
        fb.color
            .iter()
            .filter(|p| (0.3..0.8).contains(&p[0]) && (p[0] - p[2]).abs() < 0.1)
            .count()
    };
    let (omitted, fb_omit) = draw("omit", &["--hidden", "omit"]);
    assert_eq!(hidden_group(&omitted), 0, "{omitted}");
    assert!(
        grey(&fb) > grey(&fb_omit),
        "{} {}",
        grey(&fb),
        grey(&fb_omit)
    );
}
