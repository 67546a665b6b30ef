//! The line raster against analytic coverage, and whole frames: a sphere's silhouette against
//! the analytic circle, the styles against the framebuffer.

use glam::{DMat4, DVec3};
use proptest::prelude::*;

use crate::framebuffer::Framebuffer;
use crate::line_drawing::layout::prim_flag;
use crate::line_drawing::raster::{
    coverage, polyline_primitives as polyline, raster, raster_push, Cap, Hidden, Join, LineImage,
    LineStyle, Primitives,
};
use crate::line_drawing::style::{compose, palette, Style, TwoTone};
use crate::line_drawing::test_support::{perspective, scene};
use crate::line_drawing::{draw_cpu, DrawOptions, LineDrawing};
use crate::mesh::sphere;

fn total(image: &LineImage) -> f64 {
    (0..image.keys.len())
        .map(|i| f64::from(image.coverage(i)))
        .sum()
}

fn style(width: f32, cap: Cap) -> LineStyle {
    LineStyle {
        external_width: width,
        internal_width: width,
        cap,
        ..LineStyle::default()
    }
}

fn draw(
    points: &[[f64; 2]],
    style: &LineStyle,
    flags: u32,
    dash: [f64; 2],
) -> (Primitives, LineImage) {
    let prims = polyline([128, 128], points, style, flags, dash);
    let push = raster_push(&prims, style, false);
    let depth = vec![f32::INFINITY; 128 * 128];
    let image = raster(&prims, &push, &depth);
    (prims, image)
}

proptest! {
    #[test]
    fn a_segment_covers_its_area(
        cx in 40.0_f64..88.0, cy in 40.0_f64..88.0,
        angle in 0.0_f64..6.3, length in 5.0_f64..40.0, width in 1.0_f32..8.0,
    ) {
        let (dx, dy) = (0.5 * length * angle.cos(), 0.5 * length * angle.sin());
        let (x0, y0, x1, y1) = (cx - dx, cy - dy, cx + dx, cy + dy);
        let w = f64::from(width);
        for (cap, extra) in [
            (Cap::Butt, 0.0),
            (Cap::Square, w * w),
            (Cap::Round, std::f64::consts::PI * w * w / 4.0),
        ] {
            let (_, image) = draw(&[[x0, y0], [x1, y1]], &style(width, cap), 0, [0.0; 2]);
            let area = length * w + extra;
            let got = total(&image);
            // The box filter is exact along straight sides; corners and thin lines lose a
            // little.
            prop_assert!((got - area).abs() <= 0.04 * area + 1.5, "{cap:?}: {got} vs {area}");
        }
    }

    #[test]
    fn dashes_cover_their_share(angle in 0.0_f64..6.3, dash in 2.0_f64..8.0, gap in 2.0_f64..8.0) {
        let (c, length) = (64.0, 90.0);
        let (dx, dy) = (0.5 * length * angle.cos(), 0.5 * length * angle.sin());
        let line = [[c - dx, c - dy], [c + dx, c + dy]];
        let s = style(3.0, Cap::Butt);
        let (_, solid) = draw(&line, &s, 0, [0.0; 2]);
        let (_, dashed) = draw(&line, &s, prim_flag::DASHED, [dash + gap, dash]);
        let share = total(&dashed) / total(&solid);
        let expected = dash / (dash + gap);
        // Up to one period of the dash pattern cut at the end.
        prop_assert!((share - expected).abs() < (dash + gap) / length + 0.03, "{share} vs {expected}");
    }
}

#[test]
fn strokes_have_no_seams_at_joins() {
    // An L with the corner at (40.5, 40.5): every pixel centre within the width of the path
    // is fully covered, for both joins.
    for join in [Join::Round, Join::Bevel] {
        let s = LineStyle {
            join,
            ..style(4.0, Cap::Butt)
        };
        let (_, image) = draw(
            &[[10.5, 40.5], [40.5, 40.5], [40.5, 90.5], [41.0, 100.0]],
            &s,
            0,
            [0.0; 2],
        );
        for x in 11..40 {
            for y in 39..=41 {
                assert_eq!(image.coverage(y * 128 + x), 1.0, "{join:?} ({x}, {y})");
            }
        }
        for y in 41..90 {
            assert_eq!(image.coverage(y * 128 + 40), 1.0, "{join:?} (40, {y})");
        }
        // The outer corner, uncovered by both segments, is filled by the join: the round
        // join covers (41.5, 39.5) whole, the bevel's cut passes through it.
        let corner = image.coverage(39 * 128 + 41);
        let expected = if join == Join::Round { 1.0 } else { 0.5 };
        assert!((corner - expected).abs() < 1e-4, "{join:?}: {corner}");
    }
}

#[test]
fn the_depth_test_keeps_what_is_in_front() {
    // A line at view depth 2 over a z-buffer at depth 3 on the left half and 1 on the right.
    let s = style(3.0, Cap::Butt);
    let prims = polyline(
        [128, 128],
        &[[10.0, 64.0], [118.0, 64.0]],
        &s,
        prim_flag::DEPTH_TEST,
        [0.0; 2],
    );
    let mut prims = prims;
    for p in &mut prims.prims {
        p.depth = [0.5, 0.5];
    }
    let depth: Vec<f32> = (0..128 * 128)
        .map(|i| if i % 128 < 64 { 3.0 } else { 1.0 })
        .collect();
    let push = raster_push(&prims, &s, false);
    let image = raster(&prims, &push, &depth);
    for x in 12..116 {
        let c = image.coverage(64 * 128 + x);
        assert_eq!(c > 0.0, x < 64, "x = {x}");
    }
    let p = &prims.prims[0];
    assert_eq!(coverage(p, &push, 20, 64, f32::INFINITY), 1.0);
}

/// The polar angle (from the direction towards the eye) at which a sphere of radius `r` seen
/// from distance `d` has its contour, and the image radius (in units of `tan(fov / 2)`) of
/// the sphere's points at polar angle `a`.
fn image_radius(r: f64, d: f64, a: f64, tan_half_fov: f64) -> f64 {
    (r * a.sin() / (d - r * a.cos())) / tan_half_fov
}

#[test]
fn the_silhouette_of_a_sphere_lies_in_a_band_around_the_analytic_circle() {
    let mut bands = Vec::new();
    for (npv, nph) in [(9, 12), (17, 24), (33, 48)] {
        let (r, d, size) = (1.0, 4.0, 256);
        let mesh = sphere(DVec3::ZERO, r, npv, nph).expect("sphere");
        let eye = DVec3::new(0.3, 0.5, 1.0).normalize() * d;
        let camera = perspective(eye, DVec3::ZERO, size, size);
        let scene = scene(vec![(mesh, DMat4::IDENTITY)], camera, size, size);
        let drawing = LineDrawing::new(&scene, &[]).expect("drawing");
        let options = DrawOptions {
            style: Style::Sketches,
            line: LineStyle {
                hidden: Hidden::Omit,
                ..LineStyle::default()
            },
            ..DrawOptions::default()
        };
        let drawn = draw_cpu(&drawing, &scene, &options).expect("draw");
        // Angular step of the tessellation: the contour's vertices are within it of the
        // contour circle.
        let step = std::f64::consts::PI / f64::from(npv - 1).min(f64::from(nph) / 2.0);
        let a0 = (r / d).acos();
        let t = (30_f64.to_radians()).tan();
        // The contour's vertices lie within a face diagonal of the contour circle, where the
        // image radius peaks.
        let inner =
            image_radius(r, d, a0 - 1.5 * step, t).min(image_radius(r, d, a0 + 1.5 * step, t));
        let outer = image_radius(r, d, a0, t);
        let half = f64::from(size) / 2.0;
        let mut points = 0;
        for line in drawn.sketch.polylines(&drawing) {
            assert!(line.visible);
            for p in &line.points {
                let rho = ((p[0] - half).hypot(p[1] - half)) / half;
                assert!(
                    rho >= inner - 1e-9 && rho <= outer + 1e-9,
                    "{npv}x{nph}: {rho} not in [{inner}, {outer}]"
                );
                points += 1;
            }
        }
        assert!(points >= nph as usize / 2);
        // The drawn pixels: within the band widened by the stroke.
        let w = f64::from(options.line.external_width);
        for (i, _) in drawn.lines.keys.iter().enumerate().filter(|(_, &k)| k != 0) {
            let (x, y) = (
                (i % size as usize) as f64 + 0.5,
                (i / size as usize) as f64 + 0.5,
            );
            let rho = (x - half).hypot(y - half);
            assert!(
                rho >= inner * half - w && rho <= outer * half + w,
                "pixel ({x}, {y})"
            );
        }
        bands.push(outer - inner);
    }
    // The band shrinks with the tessellation (quadratically: the radius peaks on the contour).
    assert!(
        bands[1] < bands[0] / 3.0 && bands[2] < bands[1] / 3.0,
        "{bands:?}"
    );
}

#[test]
fn styles_put_lines_over_their_base_colour() {
    let mut fb = Framebuffer::new(2, 1, [0.1, 0.2, 0.3, 1.0]);
    fb.prim[1] = 1;
    fb.color[1] = [0.5, 0.5, 0.5, 1.0];
    fb.normal[1] = [0.0, 1.0, 0.0];
    let lines = LineImage {
        width: 2,
        height: 1,
        keys: vec![0, (32768_u64 << 32) | u64::from(u32::MAX)],
    };
    let prims = Primitives {
        colors: vec![[0.0, 0.0, 0.0]],
        ..Primitives::default()
    };
    let colours = [[1.0, 0.0, 0.0]];
    let up = TwoTone {
        toward_light: glam::Vec3::Y,
        threshold: 0.1,
        shadow: 0.5,
    };
    let down = TwoTone {
        toward_light: -glam::Vec3::Y,
        ..up
    };
    let a = 32768.0 / 65535.0;
    let paper = [1.0; 4];
    let cases = [
        (Style::Sketches, up, [1.0, 1.0, 1.0]),
        (Style::Flat, up, [1.0, 0.0, 0.0]),
        (Style::TwoTone, up, [1.0, 0.0, 0.0]),
        (Style::TwoTone, down, [0.5, 0.0, 0.0]),
        (Style::Gouraud, up, [0.5, 0.5, 0.5]),
    ];
    for (style, tone, base) in cases {
        let image = compose(style, &fb, &lines, &prims, &colours, &tone, paper);
        let background = if matches!(style, Style::Sketches) {
            [1.0; 3]
        } else {
            [0.1, 0.2, 0.3]
        };
        assert_eq!(image[0][..3], background, "{style:?}");
        for k in 0..3 {
            assert!(
                (image[1][k] - base[k] * (1.0 - a)).abs() < 1e-6,
                "{style:?}"
            );
        }
    }
    let s = scene(
        vec![(
            sphere(DVec3::ZERO, 1.0, 4, 4).expect("sphere"),
            DMat4::IDENTITY,
        )],
        perspective(DVec3::Z * 3.0, DVec3::ZERO, 8, 8),
        8,
        8,
    );
    assert_eq!(palette(&s).len(), s.objects[0].mesh.triangles.len());
}
