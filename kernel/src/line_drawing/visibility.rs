//! Intersections and quantitative visibility of sketch edges (thesis 3.2.2, 3.2.3 and 3.5.1):
//! integer CPU twin of `shaders/line_drawing/qi_count.comp` and
//! `shaders/line_drawing/qi_pieces.comp` (the same operations on the same integers; the
//! shaders build the 128-bit products the Rust code takes from `i128`), so counts, events and
//! pieces are equal exactly.
//!
//! # The triangle-pair algorithm
//! The thesis computes the intersections of the projections of sketch faces with every other
//! face, classifying each vertex against each side of the other triangle (INSIDE, OUTSIDE and
//! the alignments), and records for every edge where it comes IN to and goes OUT of another
//! face, AHEAD of or BEHIND it. We run the same test for each sketch edge `AB` against each
//! candidate triangle `T` (the sketch edges are the sides of the sketch faces that matter):
//!
//! 1. Each side `PiPj` of `T` (oriented so that `T`'s interior is on the positive side) is a
//!    window side, as in Sutherland-Hodgman: `oA = orient(Pi, Pj, A)` and `oB` classify the
//!    endpoints (positive INSIDE, negative OUTSIDE, zero aligned). Both non-positive: `AB`
//!    never enters `T`. A sign change gives the crossing parameter `t = oA / (oA - oB)`
//!    (an IN where `oA <= 0 < oB`, an OUT where `oB <= 0 < oA`).
//! 2. The part of `AB` strictly inside `T` is the open interval `(lo, hi)`, `lo` the last IN,
//!    `hi` the first OUT (`[0, 1]` clips it). An empty interval means no interaction: that is
//!    Agreement 1 (a contact in one vertex is outside) and, since a segment lying on a side of
//!    `T` is never strictly inside it, Agreement 2 for coincident edges (points on the shared
//!    side are outside `T`, so coincident edges do not hide each other).
//! 3. Depth: `D(X) = det(P1 - P0, P2 - P0, X - P0)` times the sign of `T`'s projected area is
//!    positive where `X` is farther than `T`'s plane (`T` in front, `AB` BEHIND) and negative
//!    where it is nearer (AHEAD). `D` is affine along `AB`, so its signs at `lo` and `hi` tell
//!    the whole interval: both non-negative (and not both zero) BEHIND, both non-positive
//!    AHEAD, both zero coplanar (the thesis' coplanar faces: no interaction), opposite signs an
//!    interpenetration at `t* = D(A) / (D(A) - D(B))`, where BEHIND turns into AHEAD or back.
//! 4. Events: IN/BEHIND `(+1 faces in front)`, OUT/BEHIND `(-1)`, IN/AHEAD `(+1 faces
//!    behind)`, OUT/AHEAD `(-1)`, and at `t*` both changes at once.
//!
//! The edge's own faces are never its occluders. Sorting an edge's events by parameter and
//! summing them gives for every piece the number of faces in front of it (Appel's
//! quantitative invisibility, QI) and the number of faces behind it (the thesis' extension).
//! Pieces are the maximal runs of constant `(QI, behind)`: the split points are the crossings
//! of projected face borders (and so of the other sketch edges that bound them) where the
//! counts change; crossings of a border between two faces that both cover the edge cancel and
//! do not split it.
//!
//! # Exact predicates
//! Normalised device coordinates are snapped to integers: `x` and `y` to at most
//! [`XY_UNITS`] units per NDC unit (fewer when a vertex lies far outside the window, so that
//! `|X|, |Y| < 2^19`), depth to `0 <= Z < 2^18` over the frame's depth range. Every test is
//! then exact: orientations fit in 42 bits, `D` in 62, parameters are fractions of 64-bit
//! integers and comparisons of fractions are 128-bit products (at most 2^125). Equal parameters
//! compare equal, so the OUT of one face and the IN of its neighbour across a shared side
//! cancel exactly.
//!
//! # Occluders and the grid
//! Every face of every object is an occluder, clipped to the near plane in clip space (the
//! part behind it dropped, a quadrilateral remainder split in two); faces of zero projected
//! area cover nothing and are left out. A uniform grid over the projected bounding box
//! (thesis 3.5.1: "the normalized coordinate system in a mesh"; 10 x 10 in its study, or sized
//! to the number of occluders with [`GridSize::Auto`]) lists each occluder in the cells its
//! bounding box overlaps; an edge meets the occluders of the cells its bounding box overlaps,
//! each pair once, in the cell at the lower corner of the two ranges' overlap.

use std::cmp::Ordering;

use glam::DVec4;

use super::adjacency::NONE;
use super::layout::{edge_word, GpuEvent, GpuGrid, GpuOccluder, GpuPiece, GpuSketchEdge};
use super::project::Projection;
use super::{LineDrawing, LineDrawingError};

/// Largest number of integer units per NDC unit in `x` and `y`.
pub const XY_UNITS: f64 = 131_072.0;
/// Integer `x` and `y` stay below this magnitude.
pub const XY_LIMIT: f64 = 524_287.0;
/// Integer depths lie in `0..=Z_LIMIT`.
pub const Z_LIMIT: f64 = 262_143.0;

/// Cells of the spatial grid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GridSize {
    /// `n x n` cells (the thesis' study used 10 x 10; 1 x 1 is the quadratic algorithm).
    Fixed(u32),
    /// About four occluders per cell: `max(10, ceil(sqrt(occluders / 4)))` cells a side, at
    /// most 1024.
    #[default]
    Auto,
}

/// The uniform grid: per cell, the occluders whose bounding box overlaps it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Grid {
    /// Origin, cell size, sides and counts.
    pub params: GpuGrid,
    /// Cell `c` lists `items[offsets[c]..offsets[c + 1]]` (cells row by row).
    pub offsets: Vec<u32>,
    /// Occluder indices, ascending within each cell.
    pub items: Vec<u32>,
}

/// A frame's sketch edges and occluders in integer coordinates, with their grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Visibility {
    /// Global ids of the sketch edges, ascending.
    pub sketch: Vec<u32>,
    /// Index of each sketch edge in [`Visibility::edges`], [`NONE`] for an edge with an
    /// endpoint behind the near plane (not drawn).
    pub slot: Vec<u32>,
    /// The sketch edges in front of the near plane.
    pub edges: Vec<GpuSketchEdge>,
    /// The occluders.
    pub occluders: Vec<GpuOccluder>,
    /// Their grid.
    pub grid: Grid,
}

/// A piece of a sketch edge with its visibility, along the edge's direction `v[0] -> v[1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    /// Start parameter along the projected edge.
    pub t0: f64,
    /// End parameter.
    pub t1: f64,
    /// Faces in front.
    pub qi: u32,
    /// Faces behind.
    pub ahead: u32,
}

/// The pieces of every sketch edge in [`Visibility::edges`] order, as the GPU writes them:
/// edge `i` has `count[i]` pieces from `pieces[first[i]]` (its region holds one more than its
/// number of events).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Pieces {
    /// Start of each edge's region.
    pub first: Vec<u32>,
    /// Number of pieces of each edge.
    pub count: Vec<u32>,
    /// The pieces (unused slots zero).
    pub pieces: Vec<GpuPiece>,
}

impl Pieces {
    /// The pieces of sketch edge slot `i`, as parameters in `[0, 1]`.
    #[must_use]
    pub fn of(&self, i: usize) -> Vec<Piece> {
        let first = self.first[i] as usize;
        let list = &self.pieces[first..first + self.count[i] as usize];
        list.iter()
            .enumerate()
            .map(|(k, p)| Piece {
                t0: p.num as f64 / p.den as f64,
                t1: list.get(k + 1).map_or(1.0, |q| q.num as f64 / q.den as f64),
                qi: p.qi,
                ahead: p.ahead,
            })
            .collect()
    }
}

fn snap(v: f64, scale: f64, limit: f64) -> i32 {
    (v * scale).round().clamp(-limit, limit) as i32
}

/// The point of segment `a b` (clip space) where `z = 0`, computed from the endpoint with the
/// smaller vertex id so that both faces of an edge get the same point.
fn near_point(a: (u32, DVec4), b: (u32, DVec4)) -> DVec4 {
    let ((_, p), (_, q)) = if a.0 <= b.0 { (a, b) } else { (b, a) };
    let t = p.z / (p.z - q.z);
    p + (q - p) * t
}

/// The parts of face `v` in front of the near plane, as triangles of clip-space points.
fn clip_face(projection: &Projection, v: [u32; 3]) -> Vec<[DVec4; 3]> {
    let inside = v.map(|i| projection.in_front[i as usize]);
    if inside.iter().all(|&b| b) {
        return vec![v.map(|i| projection.clip[i as usize])];
    }
    let mut polygon = Vec::with_capacity(4);
    for k in 0..3 {
        let (a, b) = (v[k], v[(k + 1) % 3]);
        let (pa, pb) = (projection.clip[a as usize], projection.clip[b as usize]);
        if inside[k] {
            polygon.push(pa);
        }
        if inside[k] != inside[(k + 1) % 3] {
            polygon.push(near_point((a, pa), (b, pb)));
        }
    }
    (1..polygon.len().saturating_sub(1))
        .map(|k| [polygon[0], polygon[k], polygon[k + 1]])
        .collect()
}

fn orient(a: [i32; 3], b: [i32; 3], c: [i32; 3]) -> i64 {
    (i64::from(b[0]) - i64::from(a[0])) * (i64::from(c[1]) - i64::from(a[1]))
        - (i64::from(b[1]) - i64::from(a[1])) * (i64::from(c[0]) - i64::from(a[0]))
}

/// `det(P1 - P0, P2 - P0, X - P0)` (rows), in 62 bits.
fn depth_det(p: &[[i32; 3]; 3], x: [i32; 3]) -> i64 {
    let d = |a: [i32; 3], b: [i32; 3]| [0, 1, 2].map(|k| i64::from(a[k]) - i64::from(b[k]));
    let (u, v, w) = (d(p[1], p[0]), d(p[2], p[0]), d(x, p[0]));
    w[0] * (u[1] * v[2] - u[2] * v[1]) - w[1] * (u[0] * v[2] - u[2] * v[0])
        + w[2] * (u[0] * v[1] - u[1] * v[0])
}

/// A parameter `num / den` with `den > 0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Frac {
    num: i64,
    den: i64,
}

fn frac_cmp(a: Frac, b: Frac) -> Ordering {
    (i128::from(a.num) * i128::from(b.den)).cmp(&(i128::from(b.num) * i128::from(a.den)))
}

/// Sign of `da + t (db - da)` at `t`.
fn depth_sign(da: i64, db: i64, t: Frac) -> i32 {
    let v = i128::from(da) * i128::from(t.den) + i128::from(db - da) * i128::from(t.num);
    v.signum() as i32
}

/// The events of sketch edge `e` against occluder `o` (none, two or three), passed to `emit`
/// in order of parameter.
pub fn pair_events(e: &GpuSketchEdge, o: &GpuOccluder, mut emit: impl FnMut(GpuEvent)) {
    if o.face == e.faces[0] || o.face == e.faces[1] {
        return;
    }
    let p = &o.p;
    let area = orient(p[0], p[1], p[2]);
    if area == 0 {
        return;
    }
    let s = area.signum();
    let mut lo = Frac { num: 0, den: 1 };
    let mut hi = Frac { num: 1, den: 1 };
    for i in 0..3 {
        let (pi, pj) = (p[i], p[(i + 1) % 3]);
        let oa = s * orient(pi, pj, e.a);
        let ob = s * orient(pi, pj, e.b);
        if oa <= 0 && ob <= 0 {
            return;
        }
        if oa <= 0 {
            let t = Frac {
                num: -oa,
                den: ob - oa,
            };
            if frac_cmp(t, lo) == Ordering::Greater {
                lo = t;
            }
        } else if ob <= 0 {
            let t = Frac {
                num: oa,
                den: oa - ob,
            };
            if frac_cmp(t, hi) == Ordering::Less {
                hi = t;
            }
        }
    }
    if frac_cmp(lo, hi) != Ordering::Less {
        return;
    }
    let da = s * depth_det(p, e.a);
    let db = s * depth_det(p, e.b);
    let (sl, sh) = (depth_sign(da, db, lo), depth_sign(da, db, hi));
    let event = |t: Frac, dqi: i32, dahead: i32| GpuEvent {
        num: t.num,
        den: t.den,
        dqi,
        dahead,
    };
    if sl == 0 && sh == 0 {
        return;
    }
    if sl >= 0 && sh >= 0 {
        emit(event(lo, 1, 0));
        emit(event(hi, -1, 0));
    } else if sl <= 0 && sh <= 0 {
        emit(event(lo, 0, 1));
        emit(event(hi, 0, -1));
    } else {
        let cross = if da > db {
            Frac {
                num: da,
                den: da - db,
            }
        } else {
            Frac {
                num: -da,
                den: db - da,
            }
        };
        if sl > 0 {
            emit(event(lo, 1, 0));
            emit(event(cross, -1, 1));
            emit(event(hi, 0, -1));
        } else {
            emit(event(lo, 0, 1));
            emit(event(cross, 1, -1));
            emit(event(hi, -1, 0));
        }
    }
}

/// Cell range `[x0, y0, x1, y1]` of a bounding box.
fn cell_range(g: &GpuGrid, min: [i32; 2], max: [i32; 2]) -> [u32; 4] {
    let cell = |v: i32, k: usize| {
        let c = (i64::from(v) - i64::from(g.origin[k])) / i64::from(g.cell[k]);
        c.clamp(0, i64::from(g.side[k]) - 1) as u32
    };
    [
        cell(min[0], 0),
        cell(min[1], 1),
        cell(max[0], 0),
        cell(max[1], 1),
    ]
}

fn occluder_box(o: &GpuOccluder) -> ([i32; 2], [i32; 2]) {
    let xs = [o.p[0][0], o.p[1][0], o.p[2][0]];
    let ys = [o.p[0][1], o.p[1][1], o.p[2][1]];
    (
        [xs[0].min(xs[1]).min(xs[2]), ys[0].min(ys[1]).min(ys[2])],
        [xs[0].max(xs[1]).max(xs[2]), ys[0].max(ys[1]).max(ys[2])],
    )
}

fn edge_box(e: &GpuSketchEdge) -> ([i32; 2], [i32; 2]) {
    (
        [e.a[0].min(e.b[0]), e.a[1].min(e.b[1])],
        [e.a[0].max(e.b[0]), e.a[1].max(e.b[1])],
    )
}

/// Calls `visit` with every candidate occluder of edge `e` once.
fn candidates(vis: &Visibility, e: &GpuSketchEdge, mut visit: impl FnMut(&GpuOccluder)) {
    let g = &vis.grid.params;
    let (min, max) = edge_box(e);
    let r = cell_range(g, min, max);
    for cy in r[1]..=r[3] {
        for cx in r[0]..=r[2] {
            let c = (cy * g.side[0] + cx) as usize;
            let items =
                &vis.grid.items[vis.grid.offsets[c] as usize..vis.grid.offsets[c + 1] as usize];
            for &i in items {
                let o = &vis.occluders[i as usize];
                let (omin, omax) = occluder_box(o);
                let ro = cell_range(g, omin, omax);
                if cx == r[0].max(ro[0]) && cy == r[1].max(ro[1]) {
                    visit(o);
                }
            }
        }
    }
}

impl Visibility {
    /// Snaps the frame's sketch edges (those with [`edge_word::SKETCH`] in `edge_words`) and
    /// every face to integer coordinates and builds the grid.
    ///
    /// # Errors
    /// More occluders or grid entries than `u32` indices hold.
    pub fn new(
        drawing: &LineDrawing,
        projection: &Projection,
        edge_words: &[u32],
        grid: GridSize,
    ) -> Result<Self, LineDrawingError> {
        let sketch: Vec<u32> = (0..edge_words.len() as u32)
            .filter(|&e| edge_words[e as usize] & edge_word::SKETCH != 0)
            .collect();
        let clipped: Vec<Vec<[DVec4; 3]>> = drawing
            .faces()
            .iter()
            .map(|f| clip_face(projection, f.v))
            .collect();
        // Scales from the bounds of every point that will be snapped.
        let ndc = |c: DVec4| c.truncate() / c.w;
        let mut extent = 0.0_f64;
        let (mut zmin, mut zmax) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut bound = |q: glam::DVec3| {
            extent = extent.max(q.x.abs()).max(q.y.abs());
            zmin = zmin.min(q.z);
            zmax = zmax.max(q.z);
        };
        for t in clipped.iter().flatten() {
            t.iter().for_each(|&c| bound(ndc(c)));
        }
        for &e in &sketch {
            for v in drawing.edges()[e as usize].v {
                if projection.in_front[v as usize] {
                    bound(projection.ndc[v as usize]);
                }
            }
        }
        let sxy = if extent * XY_UNITS > XY_LIMIT {
            XY_LIMIT / extent
        } else {
            XY_UNITS
        };
        let sz = if zmax > zmin {
            Z_LIMIT / (zmax - zmin)
        } else {
            0.0
        };
        let snap3 = |q: glam::DVec3| {
            [
                snap(q.x, sxy, XY_LIMIT),
                snap(q.y, sxy, XY_LIMIT),
                snap(q.z - zmin, sz, Z_LIMIT).max(0),
            ]
        };
        let mut occluders = Vec::new();
        for (f, parts) in clipped.iter().enumerate() {
            for t in parts {
                let p = t.map(|c| snap3(ndc(c)));
                if orient(p[0], p[1], p[2]) != 0 {
                    occluders.push(GpuOccluder { p, face: f as u32 });
                }
            }
        }
        let mut slot = Vec::with_capacity(sketch.len());
        let mut edges = Vec::new();
        for &e in &sketch {
            let edge = &drawing.edges()[e as usize];
            if edge.v.iter().all(|&v| projection.in_front[v as usize]) {
                slot.push(edges.len() as u32);
                let [a, b] = edge.v.map(|v| snap3(projection.ndc[v as usize]));
                edges.push(GpuSketchEdge {
                    a,
                    b,
                    faces: edge.faces,
                });
            } else {
                slot.push(NONE);
            }
        }
        let grid = build_grid(&occluders, &edges, grid)?;
        Ok(Self {
            sketch,
            slot,
            edges,
            occluders,
            grid,
        })
    }

    /// Number of events of each sketch edge (CPU twin of `qi_count.comp`).
    #[must_use]
    pub fn count_events(&self) -> Vec<u32> {
        self.edges
            .iter()
            .map(|e| {
                let mut n = 0;
                candidates(self, e, |o| pair_events(e, o, |_| n += 1));
                n
            })
            .collect()
    }

    /// The pieces of every sketch edge given its event count (CPU twin of
    /// `qi_pieces.comp`): events gathered, sorted by parameter (insertion sort, as the shader)
    /// and summed.
    #[must_use]
    pub fn pieces(&self, counts: &[u32]) -> Pieces {
        let mut first = Vec::with_capacity(self.edges.len());
        let mut total = 0_usize;
        for (i, &c) in counts.iter().enumerate() {
            first.push((total + i) as u32);
            total += c as usize;
        }
        let mut out = Pieces {
            first,
            count: vec![0; self.edges.len()],
            pieces: vec![GpuPiece::default(); total + self.edges.len()],
        };
        let mut events = Vec::new();
        for (i, e) in self.edges.iter().enumerate() {
            events.clear();
            candidates(self, e, |o| pair_events(e, o, |ev| events.push(ev)));
            sort_events(&mut events);
            let region = out.first[i] as usize;
            out.count[i] = sweep(&events, &mut out.pieces[region..region + events.len() + 1]);
        }
        out
    }
}

/// Insertion sort by parameter.
fn sort_events(events: &mut [GpuEvent]) {
    for i in 1..events.len() {
        let x = events[i];
        let key = Frac {
            num: x.num,
            den: x.den,
        };
        let mut j = i;
        while j > 0
            && frac_cmp(
                Frac {
                    num: events[j - 1].num,
                    den: events[j - 1].den,
                },
                key,
            ) == Ordering::Greater
        {
            events[j] = events[j - 1];
            j -= 1;
        }
        events[j] = x;
    }
}

/// Pieces of maximal constant `(qi, ahead)` from sorted events; returns how many.
fn sweep(events: &[GpuEvent], out: &mut [GpuPiece]) -> u32 {
    let (mut qi, mut ahead) = (0_i32, 0_i32);
    let mut start = Frac { num: 0, den: 1 };
    let mut n = 0;
    let mut i = 0;
    while i < events.len() {
        let t = Frac {
            num: events[i].num,
            den: events[i].den,
        };
        let (mut nq, mut na) = (qi, ahead);
        while i < events.len()
            && frac_cmp(
                Frac {
                    num: events[i].num,
                    den: events[i].den,
                },
                t,
            ) == Ordering::Equal
        {
            nq += events[i].dqi;
            na += events[i].dahead;
            i += 1;
        }
        if (nq, na) != (qi, ahead) {
            if frac_cmp(t, start) == Ordering::Greater {
                out[n] = GpuPiece {
                    num: start.num,
                    den: start.den,
                    qi: qi as u32,
                    ahead: ahead as u32,
                };
                n += 1;
                start = t;
            }
            qi = nq;
            ahead = na;
        }
    }
    if frac_cmp(start, Frac { num: 1, den: 1 }) == Ordering::Less {
        out[n] = GpuPiece {
            num: start.num,
            den: start.den,
            qi: qi as u32,
            ahead: ahead as u32,
        };
        n += 1;
    }
    n as u32
}

/// The grid of `occluders` over the bounding box of them and `edges`.
fn build_grid(
    occluders: &[GpuOccluder],
    edges: &[GpuSketchEdge],
    size: GridSize,
) -> Result<Grid, LineDrawingError> {
    let mut min = [i32::MAX; 2];
    let mut max = [i32::MIN; 2];
    let mut grow = |lo: [i32; 2], hi: [i32; 2]| {
        for k in 0..2 {
            min[k] = min[k].min(lo[k]);
            max[k] = max[k].max(hi[k]);
        }
    };
    occluders.iter().for_each(|o| {
        let (lo, hi) = occluder_box(o);
        grow(lo, hi);
    });
    edges.iter().for_each(|e| {
        let (lo, hi) = edge_box(e);
        grow(lo, hi);
    });
    if min[0] > max[0] {
        min = [0; 2];
        max = [0; 2];
    }
    let side = match size {
        GridSize::Fixed(n) => n.clamp(1, 4096),
        GridSize::Auto => ((occluders.len() as f64 / 4.0).sqrt().ceil() as u32).clamp(10, 1024),
    };
    let cell = [0, 1].map(|k| {
        let span = i64::from(max[k]) - i64::from(min[k]) + 1;
        span.div_euclid(i64::from(side)) as i32 + 1
    });
    let params = GpuGrid {
        origin: min,
        cell,
        side: [side, side],
        edge_count: edges.len() as u32,
        occluder_count: u32::try_from(occluders.len()).map_err(|_| LineDrawingError::TooLarge {
            what: "occluders",
            count: occluders.len() as u128,
        })?,
    };
    let cells = (side * side) as usize;
    let mut counts = vec![0_u64; cells + 1];
    let ranges: Vec<[u32; 4]> = occluders
        .iter()
        .map(|o| {
            let (lo, hi) = occluder_box(o);
            cell_range(&params, lo, hi)
        })
        .collect();
    for r in &ranges {
        for cy in r[1]..=r[3] {
            for cx in r[0]..=r[2] {
                counts[(cy * side + cx) as usize + 1] += 1;
            }
        }
    }
    for c in 0..cells {
        counts[c + 1] += counts[c];
    }
    let total = counts[cells];
    if total >= u64::from(u32::MAX) {
        return Err(LineDrawingError::TooLarge {
            what: "grid entries",
            count: u128::from(total),
        });
    }
    let offsets: Vec<u32> = counts.iter().map(|&c| c as u32).collect();
    let mut fill: Vec<u32> = offsets.clone();
    let mut items = vec![0_u32; total as usize];
    for (i, r) in ranges.iter().enumerate() {
        for cy in r[1]..=r[3] {
            for cx in r[0]..=r[2] {
                let c = (cy * side + cx) as usize;
                items[fill[c] as usize] = i as u32;
                fill[c] += 1;
            }
        }
    }
    Ok(Grid {
        params,
        offsets,
        items,
    })
}
