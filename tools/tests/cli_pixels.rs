//! Smoke tests of `imsynth render` that look at the pixels (issue 19 item 8): a sphere covers
//! about its analytic projected area, and `--shading` changes the colours but not what is
//! visible, for each renderer on each backend. The image size options are read back by
//! independent EXR readers in `exr_readers.rs`.

mod common;

use std::path::PathBuf;

use common::{assert_code, imsynth, s, write};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_scene::io::exr::read_exr;

/// One sphere of radius 0.5 about the origin (id 1), seen from 4 along +z with the default
/// 45 degree vertical field of view.
const SPHERE: &str = "[image]\nwidth = 96\nheight = 64\n\n\
                      [camera]\nlook_at = { eye = [0, 0, 4], target = [0, 0, 0] }\n\n\
                      [[lights]]\nkind = \"directional\"\ndirection = [-1, -1, -1]\n\n\
                      [[objects]]\nkind = \"sphere\"\nshading = \"phong\"\n";

/// The sphere's silhouette in pixels: a disc of angular radius asin(r / d), i.e. of radius
/// `tan(asin(r / d)) = r / sqrt(d^2 - r^2)` on the image plane at distance 1, where the image's
/// half height is `tan(22.5 deg)`.
fn sphere_disc_pixels(height: u32) -> f64 {
    let (r, d) = (0.5_f64, 4.0_f64);
    let radius = r / (d * d - r * r).sqrt() / 22.5_f64.to_radians().tan() * f64::from(height) / 2.0;
    std::f64::consts::PI * radius * radius
}

/// Renders SPHERE with `renderer` on `backend` plus `extra` options (validation on), in a
/// scratch folder of the test `test` (tests run in parallel: each needs its own folders).
fn render(test: &str, renderer: &str, backend: &str, extra: &[&str]) -> Framebuffer {
    let dir = common::scratch(
        "cli_pixels",
        &format!("{test}-{renderer}-{backend}{}", extra.join("")),
    );
    let scene = write(&dir, "sphere.toml", SPHERE);
    let out: PathBuf = dir.join("sphere.exr");
    let out_arg = s(&out);
    let args = [
        &[
            "render",
            &scene,
            "--renderer",
            renderer,
            "--backend",
            backend,
            "--out",
            &out_arg,
        ][..],
        extra,
    ]
    .concat();
    let run = imsynth(&args, &[("IMSYNTH_VALIDATION", "1")]);
    assert_code(&run, 0);
    assert!(
        !run.stderr.contains("validation layer reported"),
        "{}",
        run.stderr
    );
    read_exr(&out).unwrap().framebuffer
}

const PAIRS: [(&str, &str); 4] = [
    ("zbuffer", "cpu"),
    ("zbuffer", "gpu"),
    ("raytrace", "cpu"),
    ("raytrace", "gpu"),
];

#[test]
fn a_render_covers_the_projected_area_of_its_sphere() {
    let disc = sphere_disc_pixels(64);
    // The tessellation (17 x 32 points) lies inside the sphere: its silhouette is a polygon
    // inscribed in the disc, within (1 - cos(pi / 32)) of its radius; the pixel lattice adds
    // at most the disc's perimeter either way.
    let perimeter = 2.0 * (std::f64::consts::PI * disc).sqrt();
    let shrunk = disc * (std::f64::consts::PI / 32.0).cos().powi(2);
    for (renderer, backend) in PAIRS {
        let fb = render("area", renderer, backend, &[]);
        assert_eq!((fb.width, fb.height), (96, 64));
        let covered = fb.id.iter().filter(|&&id| id == 1).count() as f64;
        assert!(
            (shrunk - perimeter..=disc + perimeter).contains(&covered),
            "{renderer} on {backend}: {covered} sphere pixels, expected about {disc:.0}"
        );
        assert!(
            fb.id.iter().all(|&id| id <= 1),
            "{renderer} on {backend}: an id other than the sphere's"
        );
        // The centre pixel shows the sphere's front, 4 - 0.5 from the eye.
        let centre = (32 * 96 + 48) as usize;
        assert_eq!(fb.id[centre], 1, "{renderer} on {backend}");
        assert!(
            (f64::from(fb.depth[centre]) - 3.5).abs() < 0.01,
            "{renderer} on {backend}: depth {}",
            fb.depth[centre]
        );
    }
}

#[test]
fn shading_changes_the_colours_but_not_the_visibility() {
    for (renderer, backend) in PAIRS {
        let phong = render("shading", renderer, backend, &[]);
        let flat = render("shading", renderer, backend, &["--shading", "flat"]);
        assert_eq!(
            phong.prim, flat.prim,
            "{renderer} on {backend}: visibility changed"
        );
        let on_sphere = phong.id.iter().filter(|&&id| id == 1).count();
        let changed = (0..phong.len())
            .filter(|&i| phong.id[i] == 1)
            .filter(|&i| (0..3).any(|c| (phong.color[i][c] - flat.color[i][c]).abs() > 1e-3))
            .count();
        // Flat shading gives each facet one colour: nearly every pixel differs from the
        // per-pixel (Phong) evaluation by more than float noise.
        assert!(
            changed * 10 >= on_sphere * 8,
            "{renderer} on {backend}: only {changed} of {on_sphere} sphere pixels changed"
        );
        // Background pixels keep the background colour.
        let bg = phong.id.iter().position(|&id| id == 0).unwrap();
        assert_eq!(phong.color[bg], flat.color[bg]);
    }
}
