//! The z-buffer's fill rule against an oracle that knows the answer (issue 19, item 1): the
//! top-left rule stated geometrically in `imsynth_tests::fill_rule` (a pixel centre belongs to
//! the triangle that holds it nudged right and, far less, down), evaluated exactly, on shared
//! edges through pixel centres in all 8 directions, a fan of 8 triangles around a pixel centre
//! and triangles on the half-pixel grid. The CPU coverage test and the GPU z-buffer must both
//! give exactly the oracle's pixels, and coverage tests with any other tie rule must be
//! rejected by the same checks (so a rule flipped on both sides cannot pass).

use imsynth_kernel::zbuffer::coverage::{cover, edge, is_top_left};
use imsynth_kernel::zbuffer::layout::SetupTri;
use imsynth_kernel::zbuffer::render_stages;
use imsynth_kernel::zbuffer::setup::{kind, SUBPIXEL};
use imsynth_tests::fill_rule::{
    fan, fan_pixels, fixed, fixed_of_setup, grid_triangles, pixel_scene, shared_edges,
    top_left_covers, PixelTri, DIRECTIONS,
};
use imsynth_tests::{assert_no_validation_messages, gpu_context};
use imsynth_vk::zbuffer::ZBuffer;

/// Image side of every configuration.
const SIZE: i32 = 32;

/// A coverage test: whether a set-up triangle covers the centre of pixel `(x, y)`.
type Coverage<'a> = &'a dyn Fn(&SetupTri, i32, i32) -> bool;

/// A tie rule: whether a centre exactly on the edge `(dx, dy)` is covered.
type TieRule = fn(i64, i64) -> bool;

/// The kernel's coverage test (what both raster paths run).
fn kernel_cover(t: &SetupTri, x: i32, y: i32) -> bool {
    cover(t, x, y).is_some()
}

/// `imsynth_kernel::zbuffer::coverage::cover` with its tie rule replaced by `rule(dx, dy)`
/// (true: a centre exactly on the edge `(dx, dy)` is covered): the mutants the oracle must
/// reject.
fn cover_with_rule(t: &SetupTri, px: i32, py: i32, rule: TieRule) -> bool {
    let [x0, x1, x2] = t.x.map(i64::from);
    let [y0, y1, y2] = t.y.map(i64::from);
    let sub = i64::from(SUBPIXEL);
    let (sx, sy) = (i64::from(px) * sub + sub / 2, i64::from(py) * sub + sub / 2);
    let bias = |dx: i64, dy: i64| if rule(dx, dy) { 0 } else { -1 };
    edge(x1, y1, x2, y2, sx, sy) + bias(x2 - x1, y2 - y1) >= 0
        && edge(x2, y2, x0, y0, sx, sy) + bias(x0 - x2, y0 - y2) >= 0
        && edge(x0, y0, x1, y1, sx, sy) + bias(x1 - x0, y1 - y0) >= 0
}

/// The CPU pipeline's set-up triangles of `tris` (vertex, clip and setup stages), one per
/// triangle, with exactly the fixed-point vertices of the pixel coordinates.
fn cpu_setup(tris: &[PixelTri]) -> Vec<SetupTri> {
    let stages = render_stages(&pixel_scene(SIZE as u32, SIZE as u32, tris)).expect("CPU");
    assert_eq!(stages.setup.len(), tris.len(), "nothing is clipped");
    for (s, t) in stages.setup.iter().zip(tris) {
        if s.kind != kind::DROPPED {
            let mut a = fixed_of_setup(s);
            let mut b = fixed(t);
            a.sort_unstable();
            b.sort_unstable();
            assert_eq!(a, b, "setup snapped {t:?} exactly");
        }
    }
    stages.setup
}

/// Every pixel of the image, row by row.
fn pixels() -> impl Iterator<Item = [i32; 2]> {
    (0..SIZE).flat_map(|y| (0..SIZE).map(move |x| [x, y]))
}

/// The pixels `t` covers under `coverage` (none when set-up dropped it).
fn covered(t: &SetupTri, coverage: Coverage<'_>) -> Vec<[i32; 2]> {
    if t.kind == kind::DROPPED {
        return Vec::new();
    }
    pixels().filter(|p| coverage(t, p[0], p[1])).collect()
}

/// The pixels the oracle gives to the triangle `t`.
fn oracle(t: &PixelTri) -> Vec<[i32; 2]> {
    let v = fixed(t);
    pixels()
        .filter(|p| top_left_covers(&v, p[0], p[1]))
        .collect()
}

/// Everything `coverage` gets wrong on the test configurations (empty when it is right).
fn violations(coverage: Coverage<'_>) -> Vec<String> {
    let mut out = Vec::new();
    let mut same_as_oracle = |what: &str, tris: &[PixelTri], setup: &[SetupTri]| {
        for (k, (t, s)) in tris.iter().zip(setup).enumerate() {
            let (got, want) = (covered(s, coverage), oracle(t));
            if got != want {
                let extra: Vec<_> = got.iter().filter(|p| !want.contains(p)).take(4).collect();
                let missing: Vec<_> = want.iter().filter(|p| !got.contains(p)).take(4).collect();
                out.push(format!(
                    "{what}: triangle {k} {t:?} covers {extra:?} beyond the oracle's pixels \
                     and misses {missing:?}"
                ));
            }
        }
    };
    let edges = shared_edges();
    let fan_tris = fan();
    let grid = grid_triangles(300, 0x2545_f491);
    let edge_setups: Vec<Vec<SetupTri>> = edges.iter().map(|e| cpu_setup(&e.tris)).collect();
    let fan_setup = cpu_setup(&fan_tris);
    let grid_setup = cpu_setup(&grid);
    for (e, setup) in edges.iter().zip(&edge_setups) {
        same_as_oracle(&format!("edge {:?}", e.direction), &e.tris, setup);
    }
    same_as_oracle("fan", &fan_tris, &fan_setup);
    same_as_oracle("grid", &grid, &grid_setup);
    for (e, setup) in edges.iter().zip(&edge_setups) {
        for p in &e.edge_pixels {
            let by: Vec<usize> = (0..2)
                .filter(|&k| setup[k].kind != kind::DROPPED && coverage(&setup[k], p[0], p[1]))
                .collect();
            if by != [e.owner] {
                out.push(format!(
                    "edge {:?}: centre of pixel {p:?} on the shared edge covered by {by:?}, \
                     not by triangle {} alone",
                    e.direction, e.owner
                ));
            }
        }
    }
    let inside = fan_pixels();
    for p in pixels() {
        let n = fan_setup
            .iter()
            .filter(|s| s.kind != kind::DROPPED && coverage(s, p[0], p[1]))
            .count();
        let want = usize::from(inside.contains(&p));
        if n != want {
            out.push(format!(
                "fan: pixel {p:?} covered {n} times, not {want} times"
            ));
        }
    }
    out
}

#[test]
fn kernel_coverage_gives_exactly_the_oracles_pixels() {
    let v = violations(&kernel_cover);
    assert!(v.is_empty(), "{} violations:\n{}", v.len(), v.join("\n"));
}

#[test]
fn each_edge_direction_gives_its_centres_to_the_triangle_on_the_right_or_below() {
    // By hand: right, down-right, down, down-left, left, up-left, up, up-right. The first
    // triangle lies on the left of its edge a -> b as seen on the screen (its third vertex is
    // at +90 degrees, (-dy, dx)): it is right of (or below) the edge for the edges going
    // right (below), up-left, up and up-right.
    let owners: Vec<usize> = shared_edges().iter().map(|e| e.owner).collect();
    assert_eq!(owners, [0, 1, 1, 1, 1, 0, 0, 0]);
    for e in shared_edges() {
        let setup = cpu_setup(&e.tris);
        assert_eq!(e.edge_pixels.len(), 9);
        for p in &e.edge_pixels {
            for (k, s) in setup.iter().enumerate() {
                assert_eq!(
                    kernel_cover(s, p[0], p[1]),
                    k == e.owner,
                    "edge {:?}, pixel {p:?}, triangle {k}",
                    e.direction
                );
            }
        }
    }
}

#[test]
fn a_fan_around_a_pixel_centre_covers_its_square_once() {
    let setup = cpu_setup(&fan());
    let vis = imsynth_kernel::zbuffer::coverage::raster_stage(&setup, SIZE as u32, SIZE as u32);
    let covered: Vec<[i32; 2]> = pixels()
        .filter(|p| vis[(p[1] * SIZE + p[0]) as usize] != u64::MAX)
        .collect();
    assert_eq!(covered, fan_pixels());
    // The centre itself (pixel (16, 16)) goes to the triangle that holds the centre nudged
    // right and slightly down: the one between the directions right and down-right.
    let owner: Vec<usize> = (0..8)
        .filter(|&k| kernel_cover(&setup[k], 16, 16))
        .collect();
    assert_eq!(owner, [0]);
}

#[test]
fn raster_stage_finds_every_covered_centre() {
    // The setup's bounding box must hold every centre the oracle covers, or the raster loop
    // (which only visits the box) would miss it.
    let grid = grid_triangles(300, 0x9e37_79b9);
    let setup = cpu_setup(&grid);
    for (t, s) in grid.iter().zip(&setup) {
        let vis = imsynth_kernel::zbuffer::coverage::raster_stage(
            std::slice::from_ref(s),
            SIZE as u32,
            SIZE as u32,
        );
        let got: Vec<[i32; 2]> = pixels()
            .filter(|p| vis[(p[1] * SIZE + p[0]) as usize] != u64::MAX)
            .collect();
        assert_eq!(got, oracle(t), "{t:?}");
    }
}

#[test]
fn is_top_left_names_left_edges_and_flat_top_edges() {
    // Positive area in image coordinates (y down) is clockwise on the screen: a left edge
    // goes up (dy < 0), a top edge is horizontal going right (the triangle below it).
    for (dx, dy, want) in [
        (1, 0, true),
        (-1, 0, false),
        (0, -1, true),
        (0, 1, false),
        (7, -3, true),
        (-7, -3, true),
        (7, 3, false),
        (-7, 3, false),
        (0, 0, false),
    ] {
        assert_eq!(is_top_left(dx, dy), want, "({dx}, {dy})");
    }
    // The same, from geometry: on every set-up triangle (area > 0), an edge is top-left
    // exactly when it is horizontal with the third vertex below, or has the third vertex on
    // its right.
    let grid = grid_triangles(300, 7);
    let mut seen = [0_usize; 3];
    for s in cpu_setup(&grid).iter().filter(|s| s.kind != kind::DROPPED) {
        let v = fixed_of_setup(s);
        for i in 0..3 {
            let (a, b, c) = (v[i], v[(i + 1) % 3], v[(i + 2) % 3]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let geometric = if dy == 0 {
                seen[0] += 1;
                c[1] > a[1]
            } else {
                // x of the edge's line at the third vertex's height, compared exactly.
                seen[1 + usize::from(dy > 0)] += 1;
                let lhs = (c[0] - a[0]) * dy;
                let rhs = (c[1] - a[1]) * dx;
                if dy > 0 {
                    lhs > rhs
                } else {
                    lhs < rhs
                }
            };
            assert_eq!(
                is_top_left(dx, dy),
                geometric,
                "edge {a:?} -> {b:?}, third {c:?}"
            );
        }
    }
    assert!(
        seen[0] >= 10 && seen[1] > 100 && seen[2] > 100,
        "every kind of edge seen: {seen:?}"
    );
}

#[test]
fn the_mutation_harness_is_the_kernel_test_with_only_the_rule_changed() {
    let faithful = |t: &SetupTri, x, y| cover_with_rule(t, x, y, is_top_left);
    let v = violations(&faithful);
    assert!(v.is_empty(), "{}", v.join("\n"));
    for s in cpu_setup(&grid_triangles(300, 11)) {
        for p in pixels() {
            assert_eq!(faithful(&s, p[0], p[1]), kernel_cover(&s, p[0], p[1]));
        }
    }
}

#[test]
fn every_other_tie_rule_is_rejected() {
    let rules: [(&str, TieRule); 6] = [
        ("bottom-right", |dx, dy| (dy == 0 && dx < 0) || dy > 0),
        ("top-right", |dx, dy| (dy == 0 && dx > 0) || dy > 0),
        ("bottom-left", |dx, dy| (dy == 0 && dx < 0) || dy < 0),
        ("left without flat tops", |_, dy| dy < 0),
        ("every edge in", |_, _| true),
        ("every edge out", |_, _| false),
    ];
    for (name, rule) in rules {
        let mutant = move |t: &SetupTri, x, y| cover_with_rule(t, x, y, rule);
        let v = violations(&mutant);
        assert!(!v.is_empty(), "the {name} rule passed the fill-rule oracle");
        // And the shared-edge check alone (stated by hand, not through the oracle) sees it.
        assert!(
            v.iter()
                .any(|m| m.contains("shared edge") || m.contains("fan:")),
            "{name}: {}",
            v.join("\n")
        );
    }
}

/// The pixels the GPU z-buffer covers when it renders `t` alone.
fn gpu_covered(zb: &ZBuffer<'_>, t: &PixelTri) -> Vec<[i32; 2]> {
    let fb = zb
        .render(&pixel_scene(
            SIZE as u32,
            SIZE as u32,
            std::slice::from_ref(t),
        ))
        .expect("GPU render")
        .framebuffer;
    pixels()
        .filter(|p| fb.prim[(p[1] * SIZE + p[0]) as usize] != 0)
        .collect()
}

#[test]
fn gpu_zbuffer_gives_exactly_the_oracles_pixels() {
    let ctx = gpu_context();
    let zb = ZBuffer::new(&ctx).expect("pipelines");
    let mut tris: Vec<PixelTri> = shared_edges().iter().flat_map(|e| e.tris).collect();
    tris.extend(fan());
    tris.extend(grid_triangles(40, 0x2545_f491));
    for t in &tris {
        assert_eq!(gpu_covered(&zb, t), oracle(t), "triangle {t:?}");
    }
    // Both triangles of each shared edge together, at one depth: the edge's centres show the
    // owner (a centre covered by both would show the lower index, one covered by neither the
    // background).
    for e in shared_edges() {
        let fb = zb
            .render(&pixel_scene(SIZE as u32, SIZE as u32, &e.tris))
            .expect("GPU render")
            .framebuffer;
        for p in &e.edge_pixels {
            assert_eq!(
                fb.prim[(p[1] * SIZE + p[0]) as usize],
                e.owner as u32 + 1,
                "edge {:?}, pixel {p:?}",
                e.direction
            );
        }
    }
    let fb = zb
        .render(&pixel_scene(SIZE as u32, SIZE as u32, &fan()))
        .expect("GPU render")
        .framebuffer;
    let covered: Vec<[i32; 2]> = pixels()
        .filter(|p| fb.prim[(p[1] * SIZE + p[0]) as usize] != 0)
        .collect();
    assert_eq!(covered, fan_pixels());
    assert_eq!(DIRECTIONS.len(), 8);
    assert_no_validation_messages(&ctx);
}
