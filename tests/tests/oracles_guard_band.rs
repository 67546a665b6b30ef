//! Guard band and huge triangles (issue 19 item 2): the compute z-buffer on the GPU and its CPU
//! twin both cover exactly the pixels an analytic f64 oracle says the triangle covers, for
//! triangles with vertices beyond 2^23 pixels (where 24.8 fixed point would overflow without
//! the guard band), behind the eye and across the far plane.
//!
//! The oracle knows nothing of clipping, guard bands or fixed point. A pixel centre at NDC
//! `(x, y)` is covered by a triangle with clip-space vertices `c_k = P V p_k` (f64) when some
//! point of the triangle, `sum b_k c_k` with `b_k >= 0` and `sum b_k = 1`, lies on the centre's
//! ray, `(x, y, 1) t` with `t = w > 0`, inside the depth range `0 <= z <= w`. Solving
//! `M u = (x, y, 1)` for the 3x3 matrix `M` of the vertices' `(x, y, w)` gives `b = u / sum u`
//! and `t = 1 / sum u`: the centre is covered when every `u_k > 0` (then `t > 0`) and the point
//! `sum b_k c_k` passes the depth test. Its `w` is the view depth the framebuffer must show.
//!
//! Vertices are stored in f32 and transformed in f32, so near the region's boundary the
//! renderers may honestly disagree with the f64 oracle: a pixel whose classification changes
//! within [`MARGIN`] pixels of its centre is left out (and counted: at most a few percent).

use glam::{DVec3, DVec4, Vec3};
use imsynth_kernel::gpu_scene::prepare::{guard_factor, GUARD_PIXELS};
use imsynth_kernel::scene::{Scene, ShadingMode};
use imsynth_kernel::zbuffer::render_stages;
use imsynth_kernel::zbuffer::setup::SUBPIXEL;
use imsynth_tests::{
    assert_framebuffers_match, assert_no_validation_messages, gpu_context, perspective_camera,
    scene_with, triangle_soup,
};
use imsynth_vk::zbuffer::ZBuffer;

const WIDTH: u32 = 64;
const HEIGHT: u32 = 48;
const NEAR: f64 = 0.1;
const FAR: f64 = 100.0;

/// Pixels whose analytic classification changes within this distance (in pixels) of their
/// centre are not compared: f32 vertices and f32 clipping of edges 10^7 pixels long move the
/// boundary by up to ~0.2 pixels (module docs).
const MARGIN: f64 = 0.3;

/// Relative tolerance of the view depth against the oracle's f64 depth.
const DEPTH_REL: f64 = 1e-4;

/// The pixel's analytic view depth when the triangle `clip` (f64 clip-space vertices) covers
/// NDC point `(x, y)`, else `None` (module docs).
fn analytic_depth(clip: &[DVec4; 3], x: f64, y: f64) -> Option<f64> {
    let m = glam::DMat3::from_cols(
        DVec3::new(clip[0].x, clip[0].y, clip[0].w),
        DVec3::new(clip[1].x, clip[1].y, clip[1].w),
        DVec3::new(clip[2].x, clip[2].y, clip[2].w),
    );
    assert!(
        m.determinant().abs() > 1e-12,
        "the triangle's plane passes through the eye"
    );
    let u = m.inverse() * DVec3::new(x, y, 1.0);
    if u.min_element() <= 0.0 {
        return None;
    }
    let b = u / u.element_sum();
    let p = clip[0] * b.x + clip[1] * b.y + clip[2] * b.z;
    (p.z >= 0.0 && p.z <= p.w).then_some(p.w)
}

/// NDC of pixel coordinate `(px, py)` (the viewport mapping of the setup stage).
fn ndc(px: f64, py: f64) -> (f64, f64) {
    (
        2.0 * px / f64::from(WIDTH) - 1.0,
        2.0 * py / f64::from(HEIGHT) - 1.0,
    )
}

/// What the oracle expects of one pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expected {
    /// Covered, at this view depth.
    Covered(f64),
    /// Not covered.
    Empty,
    /// The boundary passes within [`MARGIN`]: not compared.
    Unsure,
}

fn expected(clip: &[DVec4; 3], i: u32, j: u32) -> Expected {
    let (cx, cy) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
    let at = |dx: f64, dy: f64| {
        let (x, y) = ndc(cx + dx, cy + dy);
        analytic_depth(clip, x, y)
    };
    let centre = at(0.0, 0.0);
    let d = MARGIN;
    let around = [
        (d, 0.0),
        (-d, 0.0),
        (0.0, d),
        (0.0, -d),
        (d, d),
        (d, -d),
        (-d, d),
        (-d, -d),
    ];
    if around
        .iter()
        .any(|&(dx, dy)| at(dx, dy).is_some() != centre.is_some())
    {
        return Expected::Unsure;
    }
    centre.map_or(Expected::Empty, Expected::Covered)
}

/// Counts of one comparison.
#[derive(Debug)]
struct Checked {
    covered: usize,
    empty: usize,
    unsure: usize,
}

/// Asserts the one-triangle scene's framebuffer equals the oracle on every pixel it is sure
/// of: primitive 1 at the analytic depth where covered, nothing elsewhere.
fn assert_matches_oracle(
    what: &str,
    scene: &Scene,
    fb: &imsynth_kernel::framebuffer::Framebuffer,
) -> Checked {
    let vp = scene.camera.projection * scene.camera.view;
    let positions = &scene.objects[0].mesh.positions;
    assert_eq!(positions.len(), 3, "one triangle");
    let clip: [DVec4; 3] = std::array::from_fn(|k| vp * positions[k].as_dvec3().extend(1.0));
    let mut checked = Checked {
        covered: 0,
        empty: 0,
        unsure: 0,
    };
    for j in 0..HEIGHT {
        for i in 0..WIDTH {
            let p = (j * WIDTH + i) as usize;
            match expected(&clip, i, j) {
                Expected::Unsure => checked.unsure += 1,
                Expected::Empty => {
                    assert_eq!(
                        fb.prim[p], 0,
                        "{what}: pixel ({i}, {j}) is outside the triangle but shows it"
                    );
                    checked.empty += 1;
                }
                Expected::Covered(depth) => {
                    assert_eq!(
                        fb.prim[p], 1,
                        "{what}: pixel ({i}, {j}) is inside the triangle (depth {depth}) but empty"
                    );
                    let got = f64::from(fb.depth[p]);
                    assert!(
                        (got - depth).abs() <= DEPTH_REL * depth,
                        "{what}: pixel ({i}, {j}) depth {got}, analytic {depth}"
                    );
                    checked.covered += 1;
                }
            }
        }
    }
    checked
}

/// Renders the one-triangle scene on the GPU and the CPU; both must equal each other (every
/// stage's count, every channel) and the oracle. Returns the oracle's counts.
fn gpu_and_cpu_match_the_oracle(what: &str, triangle: [Vec3; 3]) -> (Checked, usize) {
    let camera = perspective_camera(
        DVec3::new(0.0, 0.0, 3.0),
        DVec3::ZERO,
        60.0,
        WIDTH,
        HEIGHT,
        NEAR,
        FAR,
    );
    let scene = scene_with(
        camera,
        WIDTH,
        HEIGHT,
        vec![(triangle_soup(&[triangle]), ShadingMode::Flat)],
    );
    let cpu = render_stages(&scene).expect("CPU render");
    let ctx = gpu_context();
    let gpu = ZBuffer::new(&ctx)
        .expect("pipelines")
        .render(&scene)
        .expect("GPU render");
    assert_eq!(
        gpu.sub_triangles as usize,
        cpu.subs.len(),
        "{what}: clip stage counts differ"
    );
    assert_no_validation_messages(&ctx);
    let on_cpu = assert_matches_oracle(&format!("{what} (CPU)"), &scene, &cpu.framebuffer);
    let on_gpu = assert_matches_oracle(&format!("{what} (GPU)"), &scene, &gpu.framebuffer);
    assert_framebuffers_match(&gpu.framebuffer, &cpu.framebuffer);
    assert_eq!(on_gpu.unsure, on_cpu.unsure);
    let all = (WIDTH * HEIGHT) as usize;
    assert!(
        on_cpu.unsure * 20 <= all,
        "{what}: {} of {all} pixels too close to the boundary to compare",
        on_cpu.unsure
    );
    (on_cpu, cpu.subs.len())
}

/// The largest |pixel coordinate| of `v` on this camera, for the tests' own claims about
/// where their vertices land.
fn pixel_extent(v: Vec3) -> f64 {
    let camera = perspective_camera(
        DVec3::new(0.0, 0.0, 3.0),
        DVec3::ZERO,
        60.0,
        WIDTH,
        HEIGHT,
        NEAR,
        FAR,
    );
    let c: DVec4 = camera.projection * camera.view * v.as_dvec3().extend(1.0);
    let (x, y) = (c.x / c.w, c.y / c.w);
    let px = (x * 0.5 + 0.5) * f64::from(WIDTH);
    let py = (y * 0.5 + 0.5) * f64::from(HEIGHT);
    px.abs().max(py.abs())
}

/// 2^23 pixels: in 24.8 fixed point, 2^31 (i32 overflows).
const FIXED_POINT_LIMIT: f64 = (1u64 << 23) as f64;

#[test]
fn a_vertex_beyond_2_pow_23_pixels_covers_the_analytic_region() {
    // Two vertices on screen, one 10^7 pixels to the right (and ~2 10^6 down): the two edges
    // towards it cross the screen at slopes of ~0.2.
    let far_vertex = Vec3::new(1.0e6, -2.0e5, -1.0);
    let tri = [
        Vec3::new(-1.0, 0.6, -1.0),
        far_vertex,
        Vec3::new(0.5, -1.0, -1.0),
    ];
    assert!(pixel_extent(far_vertex) > FIXED_POINT_LIMIT);
    let (c, subs) = gpu_and_cpu_match_the_oracle("vertex at 1e7 pixels", tri);
    assert!(subs >= 1, "the guard band clips the triangle into a fan");
    assert!(
        c.covered > 300 && c.empty > 300,
        "the region must cross the screen: {c:?}"
    );
}

#[test]
fn a_triangle_with_every_vertex_beyond_2_pow_23_pixels_covers_the_analytic_region() {
    // Integer coordinates (exact in f32): the edge from A to B runs through the screen centre
    // with slope 1/4, C lies far below: the covered region is the screen below that line.
    let a = Vec3::new(-1_048_576.0, -262_144.0, -1.0);
    let b = Vec3::new(1_048_576.0, 262_144.0, -1.0);
    let c = Vec3::new(0.0, -1_048_576.0, -1.0);
    for v in [a, b, c] {
        assert!(pixel_extent(v) > FIXED_POINT_LIMIT);
    }
    let (checked, _) = gpu_and_cpu_match_the_oracle("every vertex beyond 2^23 pixels", [a, b, c]);
    assert!(
        checked.covered > 1000 && checked.empty > 1000,
        "the line through the centre halves the screen: {checked:?}"
    );
}

#[test]
fn a_triangle_reaching_behind_the_eye_covers_the_analytic_region() {
    // A floor below the eye (at z = 3) reaching 5 units behind it: its image is bounded by
    // the projections of the two edges that pass beside and behind the eye, and the near
    // plane cuts it.
    let tri = [
        Vec3::new(-1.0, -0.5, 0.0),
        Vec3::new(1.0, -0.5, 0.0),
        Vec3::new(0.0, -0.5, 8.0),
    ];
    let (c, subs) = gpu_and_cpu_match_the_oracle("behind the eye", tri);
    assert!(subs >= 1);
    assert!(
        c.covered > 300 && c.empty > 300,
        "the floor covers the lower part of the screen: {c:?}"
    );
}

#[test]
fn a_vertex_behind_the_eye_and_beyond_the_guard_band_covers_the_analytic_region() {
    // One vertex just behind the eye's plane and far to the side: its edges cut the near
    // plane and leave the guard band on the way.
    let tri = [
        Vec3::new(-0.8, -0.7, -1.0),
        Vec3::new(0.9, -0.4, -1.0),
        Vec3::new(40.0, 30.0, 3.05),
    ];
    let (c, _) = gpu_and_cpu_match_the_oracle("behind the eye, beyond the guard band", tri);
    assert!(c.covered > 100 && c.empty > 100, "{c:?}");
}

#[test]
fn a_triangle_across_the_far_plane_ends_at_the_far_plane() {
    // A wall tilted in depth from 50 to 150 units (the far plane is at 100) across the
    // screen: the half beyond the far plane is cut.
    let tri = [
        Vec3::new(-60.0, -80.0, -47.0),
        Vec3::new(-60.0, 80.0, -47.0),
        Vec3::new(60.0, 0.0, -147.0),
    ];
    let (c, subs) = gpu_and_cpu_match_the_oracle("across the far plane", tri);
    assert!(subs >= 1);
    assert!(
        c.covered > 300 && c.empty > 300,
        "the far plane cuts the wall on screen: {c:?}"
    );
}

#[test]
fn guard_factor_keeps_the_guard_band_within_guard_pixels_and_fixed_point() {
    // G w in clip space is NDC x = G, pixel (G + 1) side / 2 from the image's left edge: the
    // guard band ends at GUARD_PIXELS for the image's longer side, 1023 for 64 pixels.
    assert_eq!(guard_factor(64, 48), 1023.0);
    assert_eq!(guard_factor(48, 64), 1023.0);
    assert_eq!(guard_factor(1024, 768), 63.0);
    assert_eq!(guard_factor(16384, 16384), 3.0);
    // Never inside the screen: an image wider than 2 GUARD_PIXELS still clips at its edges.
    assert_eq!(guard_factor(65536, 4), 1.0);
    assert_eq!(guard_factor(u32::MAX, 1), 1.0);
    for side in [1_u32, 2, 3, 7, 64, 100, 1000, 4097, 16384, 32768, 65535] {
        let g = f64::from(guard_factor(side, 1));
        assert!(
            g >= 1.0,
            "side {side}: G = {g} would clip inside the screen"
        );
        let extent = (g + 1.0) * f64::from(side) / 2.0;
        assert!(
            extent <= GUARD_PIXELS * (1.0 + 1e-6) || g == 1.0,
            "side {side}: the guard band reaches pixel {extent}, beyond {GUARD_PIXELS}"
        );
        assert!(
            extent >= GUARD_PIXELS * (1.0 - 1e-6) || g == 1.0,
            "side {side}: G = {g} wastes the guard band ({extent} pixels)"
        );
        // Both ends of the band snapped to 24.8 fixed point fit an i32 with a factor 2^7 to
        // spare, and so do edge-function products in i64.
        let fixed = extent.max((g - 1.0) * f64::from(side) / 2.0) * f64::from(SUBPIXEL);
        assert!(fixed < f64::from(i32::MAX) / 128.0, "side {side}: {fixed}");
    }
}
