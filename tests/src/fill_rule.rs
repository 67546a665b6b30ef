//! The top-left fill rule (DESIGN §3.3) as an oracle that shares no code with
//! `imsynth_kernel::zbuffer::coverage`, and the triangle configurations it is checked on
//! (issue 19, item 1).
//!
//! # The rule, stated geometrically
//! A pixel centre `p` belongs to a triangle when the point `p + (e, e^2)` lies strictly inside
//! it for every small enough `e > 0`: the centre nudged right, and by a far smaller amount
//! down (image coordinates, y down). For a centre strictly inside or outside the triangle the
//! nudge changes nothing; for a centre on a non-horizontal edge it picks the triangle on the
//! right (+x) of the edge; on a horizontal edge, the triangle below it (+y); at a shared vertex,
//! exactly one of the triangles around it. This is Direct3D's and Vulkan's "top-left" rule (a
//! centre on an edge is covered when the edge is a left edge or a flat top edge of the
//! triangle), and it covers every centre of a shared edge or vertex exactly once.
//!
//! # Exact evaluation
//! With fixed-point vertices `V` (1/256 pixel) and the centre `p`, scale everything by
//! `S = K^2` (`K = 2^20`) and take the concrete point `q = S p + (K, 1)`. The edge function of
//! `a -> b` at `q` is `S^2 E(p) + S (dx - K dy)` with `(dx, dy) = b - a`: while `|dx|, |dy| < K`
//! its sign is that of `E(p)` when `E(p) != 0`, else that of `dx - K dy`, which is the sign at
//! `p + (e, e^2)` for every small `e`. The point `q` is inside when the three edge functions
//! have the (non-zero) sign of the doubled area; everything is computed in `i128`.

use glam::{DMat4, Vec3};
use imsynth_kernel::scene::ShadingMode;
use imsynth_kernel::scene::{Camera, Scene};
use imsynth_kernel::zbuffer::layout::SetupTri;
use imsynth_kernel::zbuffer::setup::SUBPIXEL;

/// A triangle in pixel coordinates (x right, y down, multiples of 1/256 pixel).
pub type PixelTri = [[f32; 2]; 3];

/// Fixed-point (1/256 pixel) vertices of a triangle.
pub type FixedTri = [[i64; 2]; 3];

/// Largest fixed-point coordinate the exact evaluation accepts (`2^24`: 65536 pixels).
const LIMIT: i64 = 1 << 24;

/// The fixed-point vertices of `t`; panics when a coordinate is not a multiple of 1/256 or
/// beyond the oracle's range (test data, not input).
#[must_use]
pub fn fixed(t: &PixelTri) -> FixedTri {
    t.map(|p| {
        p.map(|c| {
            let f = f64::from(c) * f64::from(SUBPIXEL);
            assert!(
                f.fract() == 0.0 && f.abs() < LIMIT as f64,
                "{c} is not a multiple of 1/256 within the oracle's range"
            );
            f as i64
        })
    })
}

/// The fixed-point vertices of a set-up triangle.
#[must_use]
pub fn fixed_of_setup(t: &SetupTri) -> FixedTri {
    [0, 1, 2].map(|i| [i64::from(t.x[i]), i64::from(t.y[i])])
}

/// Whether the centre of pixel `(px, py)` belongs to triangle `v` by the top-left rule (see
/// the module documentation). A zero-area triangle covers nothing.
#[must_use]
pub fn top_left_covers(v: &FixedTri, px: i32, py: i32) -> bool {
    const K: i128 = 1 << 20;
    const S: i128 = K * K;
    for p in v {
        assert!(
            p.iter().all(|c| c.abs() < LIMIT),
            "vertex {p:?} beyond the oracle's range"
        );
    }
    let sub = i128::from(SUBPIXEL);
    let q = [
        (i128::from(px) * sub + sub / 2) * S + K,
        (i128::from(py) * sub + sub / 2) * S + 1,
    ];
    let s = v.map(|p| p.map(|c| i128::from(c) * S));
    let cross = |a: [i128; 2], b: [i128; 2], p: [i128; 2]| {
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    };
    let area = cross(s[0], s[1], s[2]).signum();
    area != 0
        && cross(s[1], s[2], q).signum() == area
        && cross(s[2], s[0], q).signum() == area
        && cross(s[0], s[1], q).signum() == area
}

/// The 8 edge directions: right, down-right, down, down-left, left, up-left, up, up-right
/// (image coordinates, y down), in clockwise order on the screen.
pub const DIRECTIONS: [[i32; 2]; 8] = [
    [1, 0],
    [1, 1],
    [0, 1],
    [-1, 1],
    [-1, 0],
    [-1, -1],
    [0, -1],
    [1, -1],
];

/// Two triangles sharing an edge that runs through pixel centres.
#[derive(Clone, Debug)]
pub struct SharedEdge {
    /// Direction of the edge as the first triangle lists it (`a -> b`).
    pub direction: [i32; 2],
    /// The two triangles; the first lists the edge `a -> b`, the second `b -> a`.
    pub tris: [PixelTri; 2],
    /// Which of the two owns the pixel centres inside the edge: the one on the right of a
    /// non-horizontal edge, the one below a horizontal edge.
    pub owner: usize,
    /// The pixels whose centres lie strictly inside the shared edge.
    pub edge_pixels: Vec<[i32; 2]>,
}

/// Centre of the configurations: the centre of pixel (16, 16).
const CENTRE: [f32; 2] = [16.5, 16.5];

fn at(c: [f32; 2], d: [i32; 2], k: f32) -> [f32; 2] {
    [c[0] + d[0] as f32 * k, c[1] + d[1] as f32 * k]
}

/// One shared edge per direction of [`DIRECTIONS`]: the edge from `CENTRE - 5 d` to
/// `CENTRE + 5 d` (its 9 inner points are pixel centres), with the third vertices 4 steps to
/// either side along the perpendicular `(-dy, dx)`. Odd directions list the first triangle
/// clockwise on the screen, even ones counter-clockwise, so both windings are covered.
#[must_use]
pub fn shared_edges() -> Vec<SharedEdge> {
    DIRECTIONS
        .iter()
        .enumerate()
        .map(|(k, &d)| {
            let (a, b) = (at(CENTRE, d, -5.0), at(CENTRE, d, 5.0));
            let n = [-d[1], d[0]];
            let (c0, c1) = (at(CENTRE, n, 4.0), at(CENTRE, n, -4.0));
            let first = if k % 2 == 0 { [a, b, c0] } else { [a, c0, b] };
            let tris = [first, [b, a, c1]];
            // Right of the edge at the third vertex's height, or below a horizontal edge.
            let beyond = |c: [f32; 2]| {
                if d[1] == 0 {
                    c[1] > CENTRE[1]
                } else {
                    let x_line = CENTRE[0] + (c[1] - CENTRE[1]) * d[0] as f32 / d[1] as f32;
                    c[0] > x_line
                }
            };
            assert_ne!(
                beyond(c0),
                beyond(c1),
                "the third vertices lie on either side"
            );
            let owner = if beyond(c0) { 0 } else { 1 };
            let edge_pixels = (-4..=4).map(|j| [16 + d[0] * j, 16 + d[1] * j]).collect();
            SharedEdge {
                direction: d,
                tris,
                owner,
                edge_pixels,
            }
        })
        .collect()
}

/// Eight triangles around the centre of pixel (16, 16), one between each pair of neighbouring
/// directions, 5 pixels long: together the square of corners `CENTRE +- (5, 5)`, whose
/// pixel centres with x and y in `[11.5, 21.5)` (10 x 10 pixels) the rule covers exactly
/// once each (left and top sides in, right and bottom sides out).
#[must_use]
pub fn fan() -> Vec<PixelTri> {
    (0..8)
        .map(|k| {
            [
                CENTRE,
                at(CENTRE, DIRECTIONS[k], 5.0),
                at(CENTRE, DIRECTIONS[(k + 1) % 8], 5.0),
            ]
        })
        .collect()
}

/// The pixels [`fan`] covers: x and y in 11 ..= 20.
#[must_use]
pub fn fan_pixels() -> Vec<[i32; 2]> {
    (11..=20)
        .flat_map(|y| (11..=20).map(move |x| [x, y]))
        .collect()
}

/// `n` triangles inside a 32 x 32 image with vertices on the half-pixel grid (pixel centres,
/// corners and edge midpoints, so many edges pass through centres), every fourth one moved by
/// a few 1/256 steps; deterministic (xorshift).
#[must_use]
pub fn grid_triangles(n: usize, seed: u32) -> Vec<PixelTri> {
    let mut s = seed.max(1);
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        s
    };
    (0..n)
        .map(|k| {
            [0, 1, 2].map(|_| {
                let mut p = [0, 1].map(|_| (next() % 64) as f32 * 0.5);
                if k % 4 == 3 {
                    p[0] += (next() % 7) as f32 / 256.0;
                }
                p
            })
        })
        .collect()
}

/// A scene whose world coordinates are pixel coordinates: triangles `tris` in the plane z = 0
/// of an image `width` x `height`, seen by a parallel camera whose view-projection maps
/// `(x, y)` to NDC `(2 x / width - 1, 2 y / height - 1)`. For power-of-two sizes every step is
/// exact in f32, so the set-up triangles have exactly the fixed-point vertices [`fixed`] gives.
#[must_use]
pub fn pixel_scene(width: u32, height: u32, tris: &[PixelTri]) -> Scene {
    let (w, h) = (f64::from(width), f64::from(height));
    let projection = DMat4::from_cols_array(&[
        2.0 / w,
        0.0,
        0.0,
        0.0,
        0.0,
        2.0 / h,
        0.0,
        0.0,
        0.0,
        0.0,
        -0.01,
        0.0,
        -1.0,
        -1.0,
        0.5,
        1.0,
    ]);
    let camera = Camera {
        view: DMat4::IDENTITY,
        projection,
        parallel: true,
    };
    let soup: Vec<[Vec3; 3]> = tris
        .iter()
        .map(|t| t.map(|p| Vec3::new(p[0], p[1], 0.0)))
        .collect();
    crate::scene_with(
        camera,
        width,
        height,
        vec![(crate::triangle_soup(&soup), ShadingMode::Flat)],
    )
}
