//! `imsynth view` under a virtual X display: each test starts its own Xvfb (installed by
//! tools/setup.sh; a missing Xvfb fails the test) and stops it. A scripted run draws, resizes,
//! changes shading, projection and renderer, steps and plays frames and exits 0 with
//! synchronization validation on and silent; screenshots of the X display (Xvfb's own screen
//! dump, `-fbdir`, an XWD file) equal `imsynth render` of the same view: the ids exactly
//! (through the id false colours), the colour within 1/255 after sRGB; EXR screenshots after
//! an orbit and zoom, or in a chosen projection, equal `imsynth render` of the equivalent
//! camera. Without a display: one error line and exit 69.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Command, Stdio};

use common::xvfb::{Shot, Xvfb};
use common::{assert_code, assert_fails, imsynth, s, scratch, write, Run, TINY};
use imsynth_scene::io::exr::read_exr;
use imsynth_scene::io::png::preview_rgba8;
use imsynth_scene::view::channel::id_from_false_colour;

/// The environment of a viewer run on `x`: validation on, the test's own display.
fn viewer_env(x: &Xvfb) -> [(&str, &str); 2] {
    [("DISPLAY", x.display.as_str()), ("IMSYNTH_VALIDATION", "1")]
}

/// Asserts the run succeeded and the validation layer said nothing.
fn assert_clean(run: &Run) {
    assert_code(run, 0);
    assert!(
        !run.stderr.to_lowercase().contains("validation"),
        "validation messages:\n{}",
        run.stderr
    );
}

/// The `w x h` picture centred in the `window_w x window_h` window at `at` on the screen `shot`
/// (the viewer centres its picture in the window).
fn centred(
    shot: &Shot,
    at: (usize, usize),
    window: (usize, usize),
    w: usize,
    h: usize,
) -> Vec<[u8; 3]> {
    let (x0, y0) = (at.0 + (window.0 - w) / 2, at.1 + (window.1 - h) / 2);
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| shot.rgb[(y0 + y) * shot.width + x0 + x])
        .collect()
}

#[test]
fn without_a_display_it_is_one_line_and_69() {
    let out = Command::new(env!("CARGO_BIN_EXE_imsynth"))
        .args(["view", "--exit-after", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let run = Run {
        code: out.status.code().unwrap(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert_fails(&run, 69, &["cannot present to a window", "no display"]);
}

#[test]
fn a_bad_script_line_is_named() {
    let dir = scratch("view", "bad_script");
    let script = write(&dir, "bad.txt", "0 orbit 10 5\n1 fly away\n");
    let run = imsynth(&["view", "--script", &script], &[("DISPLAY", ":0")]);
    assert_fails(&run, 2, &["bad.txt", "line 2", "unknown action 'fly'"]);
}

#[test]
fn a_scripted_run_resizes_shades_steps_and_exits_clean() {
    let dir = scratch("view", "scripted");
    let x = Xvfb::start(dir.clone());
    let squash = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/squash.toml"),
    )
    .unwrap()
    .replace("width = 480\nheight = 360", "width = 40\nheight = 30");
    let scene = write(&dir, "squash.toml", &squash);
    let shot = dir.join("shot.exr");
    let timings = dir.join("timings.json");
    let script = write(
        &dir,
        "script.txt",
        &format!(
            "0 shading flat\n1 resize 60 50\n2 orbit 20 10\n3 shading gouraud\n\
             3 projection isometric\n4 frame next\n5 play on\n6 projection scene\n\
             7 play off\n7 renderer raytrace\n8 channel depth\n\
             9 screenshot {}\n9 reset\n10 frame prev\n",
            s(&shot)
        ),
    );
    let run = imsynth(
        &[
            "view",
            &scene,
            "--script",
            &script,
            "--exit-after",
            "12",
            "--json-timings",
            &s(&timings),
        ],
        // Synchronization validation as well as the standard checks.
        &[
            ("DISPLAY", x.display.as_str()),
            ("IMSYNTH_VALIDATION", "sync"),
        ],
    );
    assert_clean(&run);
    assert!(
        run.stdout.lines().any(|l| window_position(l).is_some()),
        "{}",
        run.stdout
    );
    let frames: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&timings).unwrap()).unwrap();
    let frames = frames.as_array().unwrap();
    assert_eq!(frames.len(), 12);
    let field = |i: usize, k: &str| frames[i][k].clone();
    // Frame 4 steps the animation; frames 5 and 6 play; frame 10 steps back.
    let animation: Vec<u64> = (0..12)
        .map(|i| field(i, "frame").as_u64().unwrap())
        .collect();
    assert_eq!(animation, [0, 0, 0, 0, 1, 1, 2, 3, 3, 3, 2, 2]);
    assert_eq!(field(6, "renderer"), "zbuffer");
    assert_eq!(field(7, "renderer"), "raytrace");
    assert_eq!(field(8, "channel"), "depth");
    for i in 0..12 {
        let stages = field(i, "stages");
        let stages = stages.as_array().unwrap();
        assert!(stages.iter().all(|s| s["gpu_ms"].as_f64().unwrap() >= 0.0));
        let labels: Vec<&str> = stages
            .iter()
            .map(|s| s["label"].as_str().unwrap())
            .collect();
        // The render's dispatches, then the frame's way to the window on the GPU: the channel
        // conversion (after the depth range for the depth channel) and the copy.
        let present: &[&str] = if i == 8 {
            &["present.depth_range", "present.channel", "present.copy"]
        } else {
            &["present.channel", "present.copy"]
        };
        assert!(
            labels.len() > present.len() && labels.ends_with(present),
            "frame {i}: {labels:?}"
        );
    }
    let image = read_exr(&shot).unwrap();
    assert_eq!(
        (image.framebuffer.width, image.framebuffer.height),
        (40, 30)
    );
    assert!(
        image.framebuffer.id.iter().any(|&id| id > 0),
        "the cube is in view"
    );
    assert!(run.stdout.contains(&format!("wrote {}", s(&shot))));
}

/// Where the viewer said its window is on the screen (`window: 0xID at X,Y`).
fn window_position(line: &str) -> Option<(usize, usize)> {
    let (_, at) = line.strip_prefix("window: 0x")?.split_once(" at ")?;
    let (x, y) = at.split_once(',')?;
    Some((x.parse().ok()?, y.parse().ok()?))
}

/// Runs the viewer with `script` (which holds the view `holds` times with `wait-stdin`) and
/// takes a screenshot of the X screen each time it waits; also the window's position.
fn held_screenshots(
    x: &Xvfb,
    scene: &str,
    script: &str,
    holds: usize,
) -> (Vec<Shot>, (usize, usize), Run) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_imsynth"))
        .args(["view", scene, "--script", script])
        .env_remove("IMSYNTH_DEVICE")
        .envs(viewer_env(x))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut stdout = String::new();
    let mut window = None;
    let mut shots = Vec::new();
    while shots.len() < holds {
        let Some(Ok(line)) = lines.next() else {
            break;
        };
        stdout.push_str(&line);
        stdout.push('\n');
        if line.starts_with("window: ") {
            window = Some(window_position(&line).expect("window: 0xID at X,Y"));
        }
        if line == "waiting for stdin" {
            assert!(window.is_some(), "the window line comes first");
            shots.push(x.screen());
            writeln!(stdin, "go").unwrap();
        }
    }
    drop(stdin);
    for line in lines {
        stdout.push_str(&line.unwrap());
        stdout.push('\n');
    }
    let out = child.wait_with_output().unwrap();
    let run = Run {
        code: out.status.code().unwrap(),
        stdout,
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert_eq!(
        shots.len(),
        holds,
        "stdout:\n{}\nstderr:\n{}",
        run.stdout,
        run.stderr
    );
    (shots, window.expect("a window line"), run)
}

#[test]
fn an_x_screenshot_equals_imsynth_render_of_the_same_view() {
    let dir = scratch("view", "screenshot");
    let scene = write(&dir, "tiny.toml", TINY);
    let reference = dir.join("render.exr");
    let render = imsynth(
        &["render", &scene, "--out", &s(&reference)],
        &[("IMSYNTH_VALIDATION", "1")],
    );
    assert_code(&render, 0);
    let expected = read_exr(&reference).unwrap().framebuffer;
    let (w, h) = (expected.width as usize, expected.height as usize);
    let x = Xvfb::start(dir.clone());
    // The window grows past the picture, which stays centred on black.
    let script = write(
        &dir,
        "script.txt",
        "0 channel id\n0 resize 40 30\n2 wait-stdin\n2 channel colour\n4 wait-stdin\n4 exit\n",
    );
    let (shots, at, run) = held_screenshots(&x, &scene, &script, 2);
    assert_clean(&run);
    for shot in &shots {
        assert_eq!((shot.width, shot.height), (320, 240), "the whole screen");
        assert_eq!(
            shot.rgb[at.1 * shot.width + at.0],
            [0, 0, 0],
            "black around the picture"
        );
    }
    let ids: Vec<u32> = centred(&shots[0], at, (40, 30), w, h)
        .into_iter()
        .map(id_from_false_colour)
        .collect();
    assert_eq!(ids, expected.id, "object ids, exactly");
    assert!(ids.contains(&1) && ids.contains(&2) && ids.contains(&0));
    let preview = preview_rgba8(&expected);
    let colour = centred(&shots[1], at, (40, 30), w, h);
    for (i, (got, want)) in colour.iter().zip(preview.chunks_exact(4)).enumerate() {
        for c in 0..3 {
            assert!(
                got[c].abs_diff(want[c]) <= 1,
                "pixel {i} channel {c}: shown {got:?}, rendered {want:?}"
            );
        }
    }
}

/// Three unit cubes along z about the origin (so the viewer's pivot, the centre of the bounds,
/// is exactly the origin), seen by a camera on +z at distance 4; `{eye}` is replaced.
const CUBES: &str = "[image]\nwidth = 32\nheight = 24\n\n\
                     [camera]\nlook_at = { eye = {eye}, target = [0, 0, 0] }\n\n\
                     [[lights]]\nkind = \"directional\"\ndirection = [1, -1, -0.5]\n\n\
                     [[objects]]\nkind = \"cube\"\nshading = \"flat\"\n\n\
                     [[objects]]\nkind = \"cube\"\nshading = \"flat\"\n\
                     transforms = [{ translate = [0, 0, 1.2] }]\n\n\
                     [[objects]]\nkind = \"cube\"\nshading = \"flat\"\n\
                     transforms = [{ translate = [0, 0, -1.2] }]\n";

#[test]
fn a_screenshot_after_orbit_and_zoom_equals_imsynth_render_of_that_camera() {
    let dir = scratch("view", "orbit");
    let scene = write(&dir, "cubes.toml", &CUBES.replace("{eye}", "[0, 0, 4]"));
    // A quarter turn (the scene turns right: the camera goes to -x) and a zoom of 1.25 (the
    // pivot from 4 to 3.2 away) put the eye at (-3.2, 0, 0), looking at the origin.
    let moved = write(&dir, "moved.toml", &CUBES.replace("{eye}", "[-3.2, 0, 0]"));
    let shot = dir.join("shot.exr");
    let script = write(
        &dir,
        "script.txt",
        &format!(
            "0 orbit 90 0\n0 zoom 1.25\n0 screenshot {}\n1 exit\n",
            s(&shot)
        ),
    );
    let x = Xvfb::start(dir.clone());
    let run = imsynth(&["view", &scene, "--script", &script], &viewer_env(&x));
    assert_clean(&run);
    let shown = read_exr(&shot).unwrap().framebuffer;
    let render = |scene: &str, out: &Path| {
        let run = imsynth(
            &["render", scene, "--out", &s(out)],
            &[("IMSYNTH_VALIDATION", "1")],
        );
        assert_code(&run, 0);
        read_exr(out).unwrap().framebuffer
    };
    let expected = render(&moved, &dir.join("moved.exr"));
    let unmoved = render(&scene, &dir.join("unmoved.exr"));
    assert_eq!(shown.id, expected.id, "object ids, exactly");
    assert_ne!(shown.id, unmoved.id, "the orbit moved the view");
    for id in 1..=3 {
        assert!(shown.id.contains(&id), "cube {id} in view from the side");
    }
    let (a, b) = (preview_rgba8(&shown), preview_rgba8(&expected));
    for (i, (got, want)) in a.chunks_exact(4).zip(b.chunks_exact(4)).enumerate() {
        for c in 0..4 {
            assert!(
                got[c].abs_diff(want[c]) <= 1,
                "pixel {i} channel {c}: viewer {got:?}, render {want:?}"
            );
        }
    }
}

#[test]
fn screenshots_in_chosen_projections_equal_imsynth_render_of_that_projection() {
    let dir = scratch("view", "projections");
    let front = "target = [0, 0, 0] }\n";
    let cubes = CUBES.replace("{eye}", "[0, 0, 4]");
    let scene = write(&dir, "cubes.toml", &cubes);
    // The viewer's projection key builds the file format's camera with the same eye, view
    // direction and up, the target at the pivot's depth (here the origin): these files.
    let with = |name: &str, extra: &str| {
        let text = cubes.replace(front, &format!("{front}projection = \"{name}\"\n{extra}"));
        write(&dir, &format!("{name}.toml"), &text)
    };
    let cases = [
        ("isometric", with("isometric", "")),
        ("cabinet", with("cabinet", "alpha_deg = 45\n")),
        ("perspective", with("perspective", "")),
    ];
    let mut script = String::new();
    for (i, (name, _)) in cases.iter().enumerate() {
        let shot = s(&dir.join(format!("{name}-shot.exr")));
        script.push_str(&format!("{i} projection {name}\n{i} screenshot {shot}\n"));
    }
    script.push_str(&format!("{} exit\n", cases.len()));
    let script = write(&dir, "script.txt", &script);
    let x = Xvfb::start(dir.clone());
    let run = imsynth(&["view", &scene, "--script", &script], &viewer_env(&x));
    assert_clean(&run);
    let mut ids = Vec::new();
    for (name, file) in &cases {
        let out = dir.join(format!("{name}.exr"));
        let render = imsynth(
            &["render", file, "--out", &s(&out)],
            &[("IMSYNTH_VALIDATION", "1")],
        );
        assert_code(&render, 0);
        let expected = read_exr(&out).unwrap().framebuffer;
        let shown = read_exr(&dir.join(format!("{name}-shot.exr")))
            .unwrap()
            .framebuffer;
        assert_eq!(shown.id, expected.id, "{name}: object ids, exactly");
        assert_eq!(
            preview_rgba8(&shown),
            preview_rgba8(&expected),
            "{name}: colour"
        );
        ids.push(shown.id);
    }
    assert_ne!(ids[0], ids[1], "isometric and cabinet differ");
    assert_ne!(ids[0], ids[2], "isometric and perspective differ");
}
