//! The line rasterizer (thesis 3.2 step 4 and 3.5, Figures 3.7-3.10: the three modes of
//! visualising chains): the primitives of the strokes (CPU setup) and the f32 CPU twin of
//! `shaders/line_drawing/lines.comp`, which covers pixels with the same operations in the same
//! order, so the two line images are equal exactly.
//!
//! Modes ([`Mode`]):
//! 1. [`Mode::Quantitative`]: chains drawn over the shaded image from their quantitative
//!    visibility: pieces with no face in front are drawn solid, hidden ones dashed or omitted
//!    ([`Hidden`]), external sketches wider than internal ones;
//! 2. [`Mode::DepthTest`]: chains depth-tested against the z-buffer's depth image (the thesis
//!    transforms the chains like the objects and lets the z-buffer decide);
//! 3. [`Mode::Edges`]: every sketch edge drawn alone, depth-tested (the fast basic mode).
//!
//! A stroke is a union of primitives, each covering a pixel by a signed distance `sd` of the
//! pixel centre: a convex polygon (`sd` the largest distance to its side lines: segments with
//! butt or square caps, bevel joins) or a disc (`sd = |p - c| - r`: round caps and joins).
//! The coverage is `clamp(0.5 - sd, 0, 1)`, a one-pixel box filter across the outline. Dashes
//! multiply it by the same ramp along the arc length; the depth test zeroes it where the
//! line's depth (`1/w` interpolated linearly in the image, or the view depth for parallel
//! projections) lies behind the z-buffer's by more than the tolerance. Overlapping primitives
//! keep the highest coverage: each pixel takes `max((coverage in 16 bits) << 32 | !index)`, an
//! atomic maximum on the GPU, so the result does not depend on the order and ties go to the
//! lower primitive. Segment ends inside a stroke are extended by half a pixel so that pieces
//! meet without a seam.

use super::chain::{runs, Chain, EdgePieces, Run, SketchType};
use super::detmath::rsqrt;
use super::layout::{prim_flag, prim_kind, GpuLinePrim, RasterPush};
use super::project::Projection;
use super::LineDrawing;

/// How chains are visualised (thesis 3.5, modes 1-3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// Mode 1: quantitative visibility.
    #[default]
    Quantitative,
    /// Mode 2: depth-tested against the z-buffer.
    DepthTest,
    /// Mode 3: single edges, depth-tested.
    Edges,
}

/// The end of an open stroke.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Cap {
    /// Cut at the end point.
    Butt,
    /// A half disc beyond the end point.
    #[default]
    Round,
    /// Half a width beyond the end point.
    Square,
}

/// Where two segments of a stroke meet at an angle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Join {
    /// A disc.
    #[default]
    Round,
    /// The triangle between the outer corners.
    Bevel,
}

/// What mode 1 does with hidden pieces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hidden {
    /// Not drawn.
    Omit,
    /// Dashed: `dash` pixels on, `gap` pixels off.
    Dashed {
        /// Dash length in pixels.
        dash: f32,
        /// Gap length in pixels.
        gap: f32,
    },
}

/// The look of the strokes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineStyle {
    /// Width of external sketches in pixels.
    pub external_width: f32,
    /// Width of internal sketches in pixels.
    pub internal_width: f32,
    /// Hidden pieces in mode 1.
    pub hidden: Hidden,
    /// Width factor of hidden pieces.
    pub hidden_scale: f32,
    /// Width factor of visible pieces that pass in front of other faces (the thesis' extension
    /// of QI: "if the sketch passes ahead, to change the thickness").
    pub ahead_scale: f32,
    /// Caps of open strokes.
    pub cap: Cap,
    /// Joins.
    pub join: Join,
    /// Colour of external sketches (linear RGB).
    pub external_color: [f32; 3],
    /// Colour of internal sketches.
    pub internal_color: [f32; 3],
    /// Colour of hidden pieces.
    pub hidden_color: [f32; 3],
    /// Relative depth tolerance of modes 2 and 3 (a line on its own surface must pass).
    pub depth_tolerance: f32,
}

impl Default for LineStyle {
    fn default() -> Self {
        Self {
            external_width: 2.5,
            internal_width: 1.25,
            hidden: Hidden::Dashed {
                dash: 4.0,
                gap: 3.0,
            },
            hidden_scale: 0.6,
            ahead_scale: 1.0,
            cap: Cap::Round,
            join: Join::Round,
            external_color: [0.02, 0.02, 0.03],
            internal_color: [0.1, 0.1, 0.14],
            hidden_color: [0.45, 0.45, 0.5],
            depth_tolerance: 0.02,
        }
    }
}

/// The primitives of a frame's strokes, with what each one draws.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Primitives {
    /// The primitives.
    pub prims: Vec<GpuLinePrim>,
    /// Colour of each.
    pub colors: Vec<[f32; 3]>,
    /// Global edge id + 1 of each (0: none).
    pub edges: Vec<u32>,
    /// Image size.
    pub size: [u32; 2],
}

/// One stroke to set up: a polyline with its width, colour and flags.
struct Stroke<'a> {
    points: &'a [[f64; 3]],
    /// Global edge id of each segment.
    edges: &'a [u32],
    width: f64,
    color: [f32; 3],
    flags: u32,
    dash: [f64; 2],
    start_cap: bool,
    end_cap: bool,
    arc: f64,
}

/// Outward edge lines `(nx, ny, c)` of a convex polygon (a triangle repeats its last side).
fn polygon(corners: &[[f64; 2]]) -> [f32; 12] {
    let n = corners.len() as f64;
    let cx = corners.iter().map(|p| p[0]).sum::<f64>() / n;
    let cy = corners.iter().map(|p| p[1]).sum::<f64>() / n;
    let mut shape = [0.0_f32; 12];
    for k in 0..4 {
        let i = k.min(corners.len() - 1);
        let (a, b) = (corners[i], corners[(i + 1) % corners.len()]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy).max(1e-12);
        let (mut nx, mut ny) = (dy / len, -dx / len);
        if nx * (cx - a[0]) + ny * (cy - a[1]) > 0.0 {
            nx = -nx;
            ny = -ny;
        }
        shape[3 * k] = nx as f32;
        shape[3 * k + 1] = ny as f32;
        shape[3 * k + 2] = (-(nx * a[0] + ny * a[1])) as f32;
    }
    shape
}

impl Primitives {
    fn bbox(&self, min: [f64; 2], max: [f64; 2]) -> Option<[i32; 4]> {
        let (w, h) = (f64::from(self.size[0]), f64::from(self.size[1]));
        let x0 = (min[0] - 1.0).floor().max(0.0);
        let y0 = (min[1] - 1.0).floor().max(0.0);
        let x1 = (max[0] + 1.0).ceil().min(w - 1.0);
        let y1 = (max[1] + 1.0).ceil().min(h - 1.0);
        (x0 <= x1 && y0 <= y1 && x1 >= 0.0 && y1 >= 0.0)
            .then_some([x0 as i32, y0 as i32, x1 as i32, y1 as i32])
    }

    fn push(&mut self, prim: GpuLinePrim, color: [f32; 3], edge: u32) {
        self.prims.push(prim);
        self.colors.push(color);
        self.edges.push(edge);
    }

    fn disc(&mut self, s: &Stroke<'_>, c: [f64; 3], arc: f64, edge: u32) {
        let r = s.width / 2.0;
        let Some(bbox) = self.bbox([c[0] - r, c[1] - r], [c[0] + r, c[1] + r]) else {
            return;
        };
        let mut shape = [0.0; 12];
        shape[..3].copy_from_slice(&[c[0] as f32, c[1] as f32, r as f32]);
        let prim = GpuLinePrim {
            kind: prim_kind::DISC,
            flags: s.flags,
            bbox,
            shape,
            axis: [0.0; 3],
            length: 0.0,
            depth: [c[2] as f32; 2],
            dash: [arc as f32, s.dash[0] as f32, s.dash[1] as f32],
            inv_period: if s.dash[0] > 0.0 {
                (1.0 / s.dash[0]) as f32
            } else {
                0.0
            },
        };
        self.push(prim, s.color, edge + 1);
    }

    fn corners(
        &mut self,
        s: &Stroke<'_>,
        corners: &[[f64; 2]],
        a: [f64; 3],
        b: [f64; 3],
        arc: f64,
        edge: u32,
    ) {
        let min = corners
            .iter()
            .fold([f64::INFINITY; 2], |m, p| [m[0].min(p[0]), m[1].min(p[1])]);
        let max = corners.iter().fold([f64::NEG_INFINITY; 2], |m, p| {
            [m[0].max(p[0]), m[1].max(p[1])]
        });
        let Some(bbox) = self.bbox(min, max) else {
            return;
        };
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let axis = if l2 > 0.0 {
            [dx / l2, dy / l2, -(a[0] * dx + a[1] * dy) / l2]
        } else {
            [0.0; 3]
        };
        let prim = GpuLinePrim {
            kind: prim_kind::POLYGON,
            flags: s.flags,
            bbox,
            shape: polygon(corners),
            axis: axis.map(|v| v as f32),
            length: l2.sqrt() as f32,
            depth: [a[2] as f32, b[2] as f32],
            dash: [arc as f32, s.dash[0] as f32, s.dash[1] as f32],
            inv_period: if s.dash[0] > 0.0 {
                (1.0 / s.dash[0]) as f32
            } else {
                0.0
            },
        };
        self.push(prim, s.color, edge + 1);
    }

    fn stroke(&mut self, s: &Stroke<'_>, cap: Cap, join: Join) {
        let hw = s.width / 2.0;
        let mut arc = s.arc;
        let segments: Vec<(usize, usize)> = (0..s.points.len().saturating_sub(1))
            .map(|i| (i, i + 1))
            .filter(|&(i, j)| {
                let (a, b) = (s.points[i], s.points[j]);
                (b[0] - a[0]).hypot(b[1] - a[1]) > 1e-9
            })
            .collect();
        if segments.is_empty() {
            if s.start_cap && s.end_cap && cap == Cap::Round {
                if let (Some(&p), Some(&e)) = (s.points.first(), s.edges.first()) {
                    self.disc(s, p, arc, e);
                }
            }
            return;
        }
        for (k, &(i, j)) in segments.iter().enumerate() {
            let (a, b) = (s.points[i], s.points[j]);
            let edge = s.edges[i];
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            let d = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
            let n = [-d[1], d[0]];
            let first = k == 0;
            let last = k + 1 == segments.len();
            let extend = |at_cap: bool| match (at_cap, cap) {
                (false, _) => 0.5,
                (true, Cap::Square) => hw,
                (true, _) => 0.0,
            };
            let e0 = extend(first && s.start_cap);
            let e1 = extend(last && s.end_cap);
            let p0 = [a[0] - d[0] * e0, a[1] - d[1] * e0];
            let p1 = [b[0] + d[0] * e1, b[1] + d[1] * e1];
            let quad = [
                [p0[0] + n[0] * hw, p0[1] + n[1] * hw],
                [p1[0] + n[0] * hw, p1[1] + n[1] * hw],
                [p1[0] - n[0] * hw, p1[1] - n[1] * hw],
                [p0[0] - n[0] * hw, p0[1] - n[1] * hw],
            ];
            self.corners(s, &quad, a, b, arc, edge);
            if first && s.start_cap && cap == Cap::Round {
                self.disc(s, a, arc, edge);
            }
            arc += len;
            if last && s.end_cap && cap == Cap::Round {
                self.disc(s, b, arc, edge);
            }
            if !last {
                let (_, j2) = segments[k + 1];
                let c = s.points[j2];
                let len2 = (c[0] - b[0]).hypot(c[1] - b[1]);
                let d2 = [(c[0] - b[0]) / len2, (c[1] - b[1]) / len2];
                let cross = d[0] * d2[1] - d[1] * d2[0];
                if cross.abs() > 1e-9 {
                    match join {
                        Join::Round => self.disc(s, b, arc, edge),
                        Join::Bevel => {
                            let side = -cross.signum() * hw;
                            let n2 = [-d2[1], d2[0]];
                            let tri = [
                                [b[0], b[1]],
                                [b[0] + n[0] * side, b[1] + n[1] * side],
                                [b[0] + n2[0] * side, b[1] + n2[1] * side],
                            ];
                            self.corners(s, &tri, b, b, arc, edge);
                        }
                    }
                }
            }
        }
    }
}

/// What a run looks like in mode 1, or `None` when it is not drawn.
fn run_look(
    style: &LineStyle,
    kind: SketchType,
    run: &Run,
    mode: Mode,
) -> Option<(f64, [f32; 3], u32, [f64; 2])> {
    let (base, color) = match kind {
        SketchType::External => (style.external_width, style.external_color),
        SketchType::Internal => (style.internal_width, style.internal_color),
    };
    if mode != Mode::Quantitative {
        return Some((f64::from(base), color, prim_flag::DEPTH_TEST, [0.0; 2]));
    }
    if run.visible {
        let scale = if run.ahead > 0 {
            style.ahead_scale
        } else {
            1.0
        };
        return Some((f64::from(base * scale), color, 0, [0.0; 2]));
    }
    match style.hidden {
        Hidden::Omit => None,
        Hidden::Dashed { dash, gap } => Some((
            f64::from(base * style.hidden_scale),
            style.hidden_color,
            prim_flag::DASHED,
            [f64::from(dash + gap), f64::from(dash)],
        )),
    }
}

/// The primitives of `chains` in mode 1 or 2 (`pieces`: the quantitative visibility in mode 1,
/// whole edges in mode 2).
#[must_use]
pub fn chain_primitives(
    drawing: &LineDrawing,
    edge_words: &[u32],
    projection: &Projection,
    chains: &[Chain],
    pieces: &impl EdgePieces,
    style: &LineStyle,
    mode: Mode,
) -> Primitives {
    let mut out = Primitives {
        size: projection.size,
        ..Primitives::default()
    };
    for chain in chains {
        let runs = runs(chain, drawing, edge_words, projection, pieces);
        let looks: Vec<_> = runs
            .iter()
            .map(|r| run_look(style, chain.kind, r, mode))
            .collect();
        // A closed chain drawn without a gap joins its last run to its first.
        let seamless = chain.closed && runs.iter().skip(1).all(|r| r.joined);
        let drawn = |k: usize| looks.get(k).is_some_and(Option::is_some);
        let mut arc = 0.0;
        for (k, run) in runs.iter().enumerate() {
            let before = if k == 0 {
                seamless && drawn(runs.len() - 1)
            } else {
                run.joined && drawn(k - 1)
            };
            let after = if k + 1 == runs.len() {
                seamless && drawn(0)
            } else {
                runs[k + 1].joined && drawn(k + 1)
            };
            if let Some((width, color, flags, dash)) = looks[k] {
                let stroke = Stroke {
                    points: &run.points,
                    edges: &run.edges,
                    width,
                    color,
                    flags,
                    dash,
                    start_cap: !before,
                    end_cap: !after,
                    arc,
                };
                out.stroke(&stroke, style.cap, style.join);
                if k == 0 && before {
                    // The closing corner.
                    if let (Some(&p), Some(&e)) = (run.points.first(), run.edges.first()) {
                        out.disc(&stroke, p, arc, e);
                    }
                }
            }
            arc += run
                .points
                .windows(2)
                .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                .sum::<f64>();
        }
    }
    out
}

/// The primitives of single edges (mode 3, and every edge for the wireframe style): each edge
/// a stroke with caps, `depth_test` as asked.
#[must_use]
pub fn edge_primitives(
    drawing: &LineDrawing,
    edge_words: &[u32],
    projection: &Projection,
    edges: &[u32],
    style: &LineStyle,
    depth_test: bool,
) -> Primitives {
    let mut out = Primitives {
        size: projection.size,
        ..Primitives::default()
    };
    for &e in edges {
        let edge = drawing.edges()[e as usize];
        if !edge.v.iter().all(|&v| projection.in_front[v as usize]) {
            continue;
        }
        let point = |v: u32| {
            let p = projection.vertex_pixel(v);
            let d = projection.depth[v as usize];
            [p[0], p[1], if projection.parallel { d } else { 1.0 / d }]
        };
        let points = [point(edge.v[0]), point(edge.v[1])];
        let (width, color) = match SketchType::of(edge_words[e as usize]) {
            SketchType::External => (style.external_width, style.external_color),
            SketchType::Internal => (style.internal_width, style.internal_color),
        };
        let stroke = Stroke {
            points: &points,
            edges: &[e],
            width: f64::from(width),
            color,
            flags: if depth_test { prim_flag::DEPTH_TEST } else { 0 },
            dash: [0.0; 2],
            start_cap: true,
            end_cap: true,
            arc: 0.0,
        };
        out.stroke(&stroke, style.cap, style.join);
    }
    out
}

/// The primitives of one open polyline in pixel coordinates (depth 0), with the external width
/// and colour, caps and join of `style`, `flags` ([`prim_flag`]) and `dash` (period, length)
/// for dashed ones.
#[must_use]
pub fn polyline_primitives(
    size: [u32; 2],
    points: &[[f64; 2]],
    style: &LineStyle,
    flags: u32,
    dash: [f64; 2],
) -> Primitives {
    let mut out = Primitives {
        size,
        ..Primitives::default()
    };
    let points: Vec<[f64; 3]> = points.iter().map(|p| [p[0], p[1], 0.0]).collect();
    let edges = vec![0; points.len().saturating_sub(1)];
    let stroke = Stroke {
        points: &points,
        edges: &edges,
        width: f64::from(style.external_width),
        color: style.external_color,
        flags,
        dash,
        start_cap: true,
        end_cap: true,
        arc: 0.0,
    };
    out.stroke(&stroke, style.cap, style.join);
    out
}

/// The raster's push constants for `prims` and a depth tolerance.
#[must_use]
pub fn raster_push(prims: &Primitives, style: &LineStyle, parallel: bool) -> RasterPush {
    RasterPush {
        width: prims.size[0],
        height: prims.size[1],
        first: 0,
        count: prims.prims.len() as u32,
        depth_scale: 1.0 + style.depth_tolerance,
        parallel: u32::from(parallel),
        row_width: 0,
        pad: 0,
    }
}

/// Coverage of pixel `(px, py)` by `prim` (`depth`: the z-buffer's view depth there).
#[must_use]
pub fn coverage(prim: &GpuLinePrim, push: &RasterPush, px: i32, py: i32, depth: f32) -> f32 {
    let x = px as f32 + 0.5;
    let y = py as f32 + 0.5;
    let s = &prim.shape;
    let sd = if prim.kind == prim_kind::POLYGON {
        let mut m = s[0] * x + s[1] * y + s[2];
        for k in 1..4 {
            m = m.max(s[3 * k] * x + s[3 * k + 1] * y + s[3 * k + 2]);
        }
        m
    } else {
        let dx = x - s[0];
        let dy = y - s[1];
        let d2 = dx * dx + dy * dy;
        d2 * rsqrt(d2) - s[2]
    };
    let mut cov = (0.5 - sd).clamp(0.0, 1.0);
    let t = (prim.axis[0] * x + prim.axis[1] * y + prim.axis[2]).clamp(0.0, 1.0);
    if prim.flags & prim_flag::DASHED != 0 {
        let arc = prim.dash[0] + t * prim.length;
        let period = prim.dash[1];
        let on = prim.dash[2];
        let m = arc - period * (arc * prim.inv_period).floor();
        let inside = if m <= on {
            (m).min(on - m)
        } else {
            -(m - on).min(period - m)
        };
        cov *= (inside + 0.5).clamp(0.0, 1.0);
    }
    if prim.flags & prim_flag::DEPTH_TEST != 0 {
        let q = prim.depth[0] + t * (prim.depth[1] - prim.depth[0]);
        let z = depth * push.depth_scale;
        let visible = if push.parallel != 0 {
            q <= z
        } else {
            1.0 <= q * z
        };
        if !visible {
            cov = 0.0;
        }
    }
    cov
}

/// The value a primitive offers a pixel: quantised coverage over the inverted index.
#[must_use]
pub fn key(cov: f32, index: u32) -> u64 {
    let q = (cov * 65535.0 + 0.5) as u32;
    if q == 0 {
        0
    } else {
        (u64::from(q) << 32) | u64::from(u32::MAX - index)
    }
}

/// The line image: per pixel the winning key (0: no line).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LineImage {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Keys, row 0 on top.
    pub keys: Vec<u64>,
}

impl LineImage {
    /// Coverage of pixel `i` in `[0, 1]`.
    #[must_use]
    pub fn coverage(&self, i: usize) -> f32 {
        (self.keys[i] >> 32) as f32 / 65535.0
    }

    /// Primitive covering pixel `i` most, if any.
    #[must_use]
    pub fn prim(&self, i: usize) -> Option<u32> {
        (self.keys[i] != 0).then(|| u32::MAX - (self.keys[i] & 0xffff_ffff) as u32)
    }
}

/// Rasterizes `prims` (CPU twin of `lines.comp`): `depth` is the z-buffer's view depth image
/// (`+inf` where nothing was drawn), used by depth-tested primitives.
#[must_use]
pub fn raster(prims: &Primitives, push: &RasterPush, depth: &[f32]) -> LineImage {
    let (w, h) = (prims.size[0], prims.size[1]);
    let mut keys = vec![0_u64; w as usize * h as usize];
    for (i, prim) in prims.prims.iter().enumerate() {
        for py in prim.bbox[1]..=prim.bbox[3] {
            for px in prim.bbox[0]..=prim.bbox[2] {
                let p = py as usize * w as usize + px as usize;
                let z = depth.get(p).copied().unwrap_or(f32::INFINITY);
                let k = key(coverage(prim, push, px, py, z), i as u32);
                if k > keys[p] {
                    keys[p] = k;
                }
            }
        }
    }
    LineImage {
        width: w,
        height: h,
        keys,
    }
}
