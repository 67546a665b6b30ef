//! Greedy insertion of grid samples into a Delaunay triangulation (Garland and Heckbert, "Fast
//! polygonal approximation of terrains and height fields", 1995, algorithm III).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use spade::handles::{FixedFaceHandle, FixedVertexHandle, InnerTag};
use spade::{DelaunayTriangulation, Point2, Triangulation};

use super::{grid_triangles_to_mesh, HeightField, TerrainError};
use crate::mesh::{check_mesh_memory, Mesh};

/// A triangulated irregular network on a height field's grid: a subset of the grid samples
/// and their Delaunay triangulation in the world's `(x, z)` plane (sample `(i, j)` at
/// `(i cell.x, j cell.y)`), so that it is Delaunay for the terrain as it is seen, non-square
/// cells included.
#[derive(Clone, Debug, PartialEq)]
pub struct Tin {
    columns: usize,
    rows: usize,
    vertices: Vec<[u32; 2]>,
    triangles: Vec<[u32; 3]>,
    max_error: f64,
}

impl Tin {
    /// The vertices as grid indices `[i, j]`, in insertion order (the four corners first).
    #[must_use]
    pub fn vertices(&self) -> &[[u32; 2]] {
        &self.vertices
    }

    /// The triangles (indices into [`Tin::vertices`]), counter-clockwise in the `(i, j)` plane.
    #[must_use]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The largest vertical error `|h(i, j) - tin(i, j)|` over all grid samples.
    #[must_use]
    pub fn max_error(&self) -> f64 {
        self.max_error
    }

    /// The mesh of this network on `field` (the field it was built from, or one of the same
    /// size): positions as [`HeightField`] places them, triangles counter-clockwise seen from
    /// `+y`, normals by [`Mesh::compute_vertex_normals`], uvs from the grid indices.
    ///
    /// # Errors
    /// [`TerrainError::GridMismatch`] for a field of another size.
    pub fn to_mesh(&self, field: &HeightField) -> Result<Mesh, TerrainError> {
        if (field.columns, field.rows) != (self.columns, self.rows) {
            return Err(TerrainError::GridMismatch {
                expected_columns: self.columns,
                expected_rows: self.rows,
                columns: field.columns,
                rows: field.rows,
            });
        }
        Ok(grid_triangles_to_mesh(
            field,
            &self.vertices,
            &self.triangles,
        ))
    }
}

/// A grid point of a triangle, with its height.
#[derive(Clone, Copy)]
struct Corner {
    x: i64,
    y: i64,
    z: f64,
}

/// The sample of a triangle with the largest vertical error.
#[derive(Clone, Copy, Debug, Default)]
struct Candidate {
    error: f64,
    x: u32,
    y: u32,
}

/// `ceil(a / b)` for `b > 0`.
fn ceil_div(a: i64, b: i64) -> i64 {
    -(-a).div_euclid(b)
}

/// The largest `|h[k] - (start + a offsets[k])|` over a row (0 for an empty row), in four
/// independent lanes so that the compiler can vectorise it.
fn row_max(heights: &[f64], offsets: &[f64], start: f64, a: f64) -> f64 {
    let error = |h: f64, o: f64| (h - (start + a * o)).abs();
    let mut lanes = [0.0f64; 4];
    let (hc, oc) = (heights.chunks_exact(4), offsets.chunks_exact(4));
    let (h_rest, o_rest) = (hc.remainder(), oc.remainder());
    for (h, o) in hc.zip(oc) {
        for k in 0..4 {
            let e = error(h[k], o[k]);
            lanes[k] = if e > lanes[k] { e } else { lanes[k] };
        }
    }
    let mut m = lanes[0].max(lanes[1]).max(lanes[2].max(lanes[3]));
    for (&h, &o) in h_rest.iter().zip(o_rest) {
        m = m.max(error(h, o));
    }
    m
}

/// Scans the grid samples of the closed triangle `c` (counter-clockwise, non-degenerate):
/// row by row, the exact integer span where all three edge functions are non-negative, and
/// returns the sample (other than the corners) farthest in height from the triangle's plane
/// `z = z0 + a (x - x0) + b (y - y0)`; error 0 when there is none. `offsets` holds
/// `0, 1, 2, ..` (at least one per column). Each row is first reduced to its largest error
/// (vectorised); only a row that beats the best so far is scanned again for the sample.
fn scan(heights: &[f64], columns: usize, offsets: &[f64], c: [Corner; 3]) -> Candidate {
    let [p0, p1, p2] = c;
    let (e1x, e1y, e2x, e2y) = (p1.x - p0.x, p1.y - p0.y, p2.x - p0.x, p2.y - p0.y);
    let det = (e1x * e2y - e2x * e1y) as f64;
    let (dz1, dz2) = (p1.z - p0.z, p2.z - p0.z);
    let a = (dz1 * e2y as f64 - dz2 * e1y as f64) / det;
    let b = (dz2 * e1x as f64 - dz1 * e2x as f64) / det;
    let mut best = Candidate::default();
    let (y_min, y_max) = (p0.y.min(p1.y).min(p2.y), p0.y.max(p1.y).max(p2.y));
    let (x_min, x_max) = (p0.x.min(p1.x).min(p2.x), p0.x.max(p1.x).max(p2.x));
    for y in y_min..=y_max {
        let (mut lo, mut hi) = (x_min, x_max);
        for (p, q) in [(p0, p1), (p1, p2), (p2, p0)] {
            // Inside (left of p -> q): dy (x - px) <= dx (y - py).
            let (dx, dy) = (q.x - p.x, q.y - p.y);
            let n = dx * (y - p.y);
            match dy.cmp(&0) {
                Ordering::Greater => hi = hi.min(p.x + n.div_euclid(dy)),
                Ordering::Less => lo = lo.max(p.x + ceil_div(-n, -dy)),
                Ordering::Equal if n < 0 => hi = lo - 1,
                Ordering::Equal => {}
            }
        }
        if lo > hi {
            continue;
        }
        let row = &heights[y as usize * columns + lo as usize..=y as usize * columns + hi as usize];
        let offsets = &offsets[..row.len()];
        // z at x = lo + k is start + a k.
        let start = p0.z + b * (y - p0.y) as f64 + a * (lo - p0.x) as f64;
        if row_max(row, offsets, start, a) <= best.error {
            continue;
        }
        let corner = |p: Corner| if p.y == y { p.x } else { -1 };
        let (s0, s1, s2) = (corner(p0), corner(p1), corner(p2));
        for (k, (&h, &o)) in row.iter().zip(offsets).enumerate() {
            let error = (h - (start + a * o)).abs();
            let x = lo + k as i64;
            if error > best.error && x != s0 && x != s1 && x != s2 {
                best = Candidate {
                    error,
                    x: x as u32,
                    y: y as u32,
                };
            }
        }
    }
    best
}

/// A candidate in the priority queue; stale when `version` is not the face's current one.
#[derive(Clone, Copy, Debug)]
struct Entry {
    error: f64,
    face: FixedFaceHandle<InnerTag>,
    version: u32,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    /// By error, ties by the lower face index first (deterministic).
    fn cmp(&self, other: &Self) -> Ordering {
        self.error
            .total_cmp(&other.error)
            .then_with(|| other.face.index().cmp(&self.face.index()))
    }
}

/// Candidates per face (by face index) and the queue of those above the tolerance.
struct Queue {
    /// `0, 1, 2, ..`, one per grid column.
    offsets: Vec<f64>,
    candidates: Vec<Candidate>,
    versions: Vec<u32>,
    heap: BinaryHeap<Entry>,
    max_error: f64,
}

impl Queue {
    /// Recomputes the candidate of `face` and queues it if its error exceeds the tolerance.
    fn rescan(
        &mut self,
        tri: &DelaunayTriangulation<Point2<f64>>,
        grid: &[[u32; 2]],
        field: &HeightField,
        face: FixedFaceHandle<InnerTag>,
    ) {
        let k = face.index();
        if self.candidates.len() <= k {
            self.candidates.resize(k + 1, Candidate::default());
            self.versions.resize(k + 1, 0);
        }
        let corners = tri.face(face).vertices().map(|v| {
            let [i, j] = grid[v.fix().index()];
            Corner {
                x: i64::from(i),
                y: i64::from(j),
                z: field.heights[j as usize * field.columns + i as usize],
            }
        });
        let candidate = scan(&field.heights, field.columns, &self.offsets, corners);
        self.candidates[k] = candidate;
        self.versions[k] = self.versions[k].wrapping_add(1);
        if candidate.error > self.max_error {
            self.heap.push(Entry {
                error: candidate.error,
                face,
                version: self.versions[k],
            });
        }
    }
}

/// Inserts grid sample `[i, j]` at its world position `(i cell.x, j cell.y)` and records its
/// grid index under spade's vertex index (vertices are numbered in insertion order).
fn insert_sample(
    tri: &mut DelaunayTriangulation<Point2<f64>>,
    grid: &mut Vec<[u32; 2]>,
    cell: glam::DVec2,
    sample: [u32; 2],
    hint: Option<FixedVertexHandle>,
) -> Result<FixedVertexHandle, TerrainError> {
    let p = Point2::new(f64::from(sample[0]) * cell.x, f64::from(sample[1]) * cell.y);
    let v = match hint {
        Some(h) => tri.insert_with_hint(p, h),
        None => tri.insert(p),
    }
    .map_err(|e| TerrainError::Triangulation(format!("sample {sample:?} at {p:?}: {e:?}")))?;
    if v.index() != grid.len() {
        return Err(TerrainError::Triangulation(format!(
            "sample {sample:?} at {p:?} coincides with vertex {}",
            v.index()
        )));
    }
    grid.push(sample);
    Ok(v)
}

/// Greedy insertion (Garland and Heckbert 1995, algorithm III): start from the Delaunay
/// triangulation of the grid's four corners, then repeatedly insert the grid sample with the
/// largest vertical error `|h(i, j) - tin(i, j)|` (the TIN linear on each triangle), until that
/// error is at most `max_error` or the network has `max_vertices` vertices.
///
/// Each triangle keeps its worst sample (found by scanning the grid samples inside it, edges
/// included, with exact integer edge tests on the grid indices: a positive scaling of each axis
/// keeps every sample on the same side of every edge) in a priority queue with lazy
/// invalidation; after an insertion only the triangles around the new vertex, the ones the
/// Delaunay update created or changed, are rescanned. The triangulation is spade's, of the
/// world positions `(i cell.x, j cell.y)` (spade's predicates are exact on these f64 values),
/// so the network is Delaunay in world space for any cell shape; cocircular points make the
/// Delaunay triangulation non-unique and spade picks one. Ties between equal errors go to the
/// first sample in row-major order within a triangle and to the lower face index in the queue,
/// so the result is deterministic.
///
/// # Errors
/// [`TerrainError::InvalidParameter`] for a negative or non-finite `max_error`,
/// [`TerrainError::InvalidCount`] for `max_vertices` below 4, [`TerrainError::Triangulation`]
/// when spade refuses a world position (beyond its coordinate range).
pub fn greedy_tin(
    field: &HeightField,
    max_error: f64,
    max_vertices: usize,
) -> Result<Tin, TerrainError> {
    if !(max_error >= 0.0 && max_error.is_finite()) {
        return Err(TerrainError::InvalidParameter {
            what: "max_error",
            requirement: "finite and >= 0",
            value: max_error,
        });
    }
    let samples = field.columns * field.rows;
    if max_vertices < 4 {
        return Err(TerrainError::InvalidCount {
            what: "max_vertices",
            minimum: 4,
            maximum: samples,
            value: max_vertices,
        });
    }
    // The mesh has at most this many vertices (the triangulation's own records are of the
    // same order).
    check_mesh_memory("terrain", max_vertices.min(samples) as u128)?;
    let mut tri: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::new();
    let mut grid: Vec<[u32; 2]> = Vec::new();
    // Grid sizes are at most MAX_GRID_SAMPLES / 2 (HeightField::new), so they fit u32.
    let (cx, cy) = ((field.columns - 1) as u32, (field.rows - 1) as u32);
    for sample in [[0, 0], [cx, 0], [0, cy], [cx, cy]] {
        insert_sample(&mut tri, &mut grid, field.cell, sample, None)?;
    }
    let offsets = (0..field.columns).map(|k| k as f64).collect();
    let mut queue = Queue {
        offsets,
        candidates: Vec::new(),
        versions: Vec::new(),
        heap: BinaryHeap::new(),
        max_error,
    };
    let initial: Vec<_> = tri.fixed_inner_faces().collect();
    for face in initial {
        queue.rescan(&tri, &grid, field, face);
    }
    let mut star = Vec::new();
    while tri.num_vertices() < max_vertices {
        let Some(entry) = queue.heap.pop() else { break };
        if entry.version != queue.versions[entry.face.index()] {
            continue;
        }
        let c = queue.candidates[entry.face.index()];
        let hint = tri.face(entry.face).vertices()[0].fix();
        let v = insert_sample(&mut tri, &mut grid, field.cell, [c.x, c.y], Some(hint))?;
        star.clear();
        star.extend(
            tri.vertex(v)
                .out_edges()
                .filter_map(|e| e.face().as_inner())
                .map(|f| f.fix()),
        );
        for &face in &star {
            queue.rescan(&tri, &grid, field, face);
        }
    }
    let triangles = tri
        .inner_faces()
        .map(|f| f.vertices().map(|v| v.fix().index() as u32))
        .collect();
    let max_error = tri
        .fixed_inner_faces()
        .map(|f| queue.candidates[f.index()].error)
        .fold(0.0, f64::max);
    Ok(Tin {
        columns: field.columns,
        rows: field.rows,
        vertices: grid,
        triangles,
        max_error,
    })
}

/// The mesh of [`greedy_tin`]`(field, max_error, max_vertices)` ([`Tin::to_mesh`]).
///
/// # Errors
/// Those of [`greedy_tin`].
pub fn tin_mesh(
    field: &HeightField,
    max_error: f64,
    max_vertices: usize,
) -> Result<Mesh, TerrainError> {
    greedy_tin(field, max_error, max_vertices)?.to_mesh(field)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::{fractal_heightfield, Subdivision};
    use glam::DVec2;
    use proptest::prelude::*;

    /// `orient(a, b, c)`: twice the signed area, exact in `i128`.
    fn orient(a: [i128; 2], b: [i128; 2], c: [i128; 2]) -> i128 {
        (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
    }

    /// The incircle determinant of `d` against the counter-clockwise triangle `a, b, c`,
    /// exact in `i128` on the integer grid coordinates: positive iff `d` is strictly inside
    /// the circumcircle.
    fn incircle(a: [i128; 2], b: [i128; 2], c: [i128; 2], d: [i128; 2]) -> i128 {
        let row = |p: [i128; 2]| {
            let (x, y) = (p[0] - d[0], p[1] - d[1]);
            (x, y, x * x + y * y)
        };
        let (ax, ay, aw) = row(a);
        let (bx, by, bw) = row(b);
        let (cx, cy, cw) = row(c);
        ax * (by * cw - bw * cy) - ay * (bx * cw - bw * cx) + aw * (bx * cy - by * cx)
    }

    fn terrain(levels: u32, seed: u64, hurst: f64) -> HeightField {
        fractal_heightfield(
            levels,
            DVec2::ONE,
            10.0,
            hurst,
            seed,
            Subdivision::DiamondSquare,
        )
        .unwrap()
    }

    /// Cells `(a 2^e, b 2^(e + d))` as integer multiples of the unit `2^min(e, e + d)`: the
    /// world positions of the samples are then exact in f64 and, in that unit, integers.
    #[derive(Clone, Copy, Debug)]
    struct DyadicCells {
        a: i128,
        b: i128,
        e: i32,
        d: i32,
    }

    impl DyadicCells {
        fn cell(self) -> DVec2 {
            DVec2::new(
                self.a as f64 * 2f64.powi(self.e),
                self.b as f64 * 2f64.powi(self.e + self.d),
            )
        }

        /// World position of grid sample `[i, j]` in units of `2^min(e, e + d)`.
        fn world(self, v: [u32; 2]) -> [i128; 2] {
            let (sx, sy) = if self.d >= 0 {
                (0, self.d)
            } else {
                (-self.d, 0)
            };
            [
                (i128::from(v[0]) * self.a) << sx,
                (i128::from(v[1]) * self.b) << sy,
            ]
        }
    }

    fn cells() -> impl Strategy<Value = DyadicCells> {
        (1i128..=64, 1i128..=64, -20i32..=20, -6i32..=6).prop_map(|(a, b, e, d)| DyadicCells {
            a,
            b,
            e,
            d,
        })
    }

    /// A fractal field on `cells` of amplitude `amplitude` (negative heights included).
    fn terrain_on(
        levels: u32,
        seed: u64,
        hurst: f64,
        c: DyadicCells,
        amplitude: f64,
    ) -> HeightField {
        let n = f64::from(1u32 << levels);
        fractal_heightfield(
            levels,
            c.cell() * n,
            amplitude,
            hurst,
            seed,
            Subdivision::DiamondSquare,
        )
        .unwrap()
    }

    /// Every triangle's circumcircle, in world space, has no vertex strictly inside (exact).
    fn assert_world_delaunay(tin: &Tin, c: DyadicCells) -> Result<(), TestCaseError> {
        let points: Vec<[i128; 2]> = tin.vertices().iter().map(|&v| c.world(v)).collect();
        for &t in tin.triangles() {
            let [a, b, cc] = t.map(|v| points[v as usize]);
            prop_assert!(orient(a, b, cc) > 0, "triangle {t:?} not counter-clockwise");
            for &d in &points {
                prop_assert!(
                    incircle(a, b, cc, d) <= 0,
                    "vertex {d:?} inside the world circumcircle of {t:?} ({c:?})"
                );
            }
        }
        Ok(())
    }

    fn corners(tin: &Tin, t: [u32; 3]) -> [[i128; 2]; 3] {
        t.map(|v| tin.vertices()[v as usize].map(i128::from))
    }

    /// The vertical error at every sample, by an independent scan: every sample must lie in
    /// some triangle (barycentric test in exact integers); returns the maximum error.
    fn independent_max_error(field: &HeightField, tin: &Tin) -> f64 {
        let mut error = vec![f64::NAN; field.columns() * field.rows()];
        for &t in tin.triangles() {
            let [a, b, c] = corners(tin, t);
            let det = orient(a, b, c);
            let h = |p: [i128; 2]| field.height(p[0] as usize, p[1] as usize).unwrap();
            for y in a[1].min(b[1]).min(c[1])..=a[1].max(b[1]).max(c[1]) {
                for x in a[0].min(b[0]).min(c[0])..=a[0].max(b[0]).max(c[0]) {
                    let p = [x, y];
                    let (wa, wb, wc) = (orient(b, c, p), orient(c, a, p), orient(a, b, p));
                    if wa < 0 || wb < 0 || wc < 0 {
                        continue;
                    }
                    let z = (wa as f64 * h(a) + wb as f64 * h(b) + wc as f64 * h(c)) / det as f64;
                    let e = (z - h(p)).abs();
                    let slot = &mut error[y as usize * field.columns() + x as usize];
                    *slot = if slot.is_nan() { e } else { slot.max(e) };
                }
            }
        }
        assert!(
            error.iter().all(|e| !e.is_nan()),
            "a grid sample is in no triangle"
        );
        error.into_iter().fold(0.0, f64::max)
    }

    #[test]
    fn incircle_predicate_examples() {
        // The circumcircle of (0,0), (2,0), (0,2) passes through (2,2).
        let (a, b, c) = ([0, 0], [2, 0], [0, 2]);
        assert_eq!(incircle(a, b, c, [2, 2]), 0);
        assert!(incircle(a, b, c, [1, 1]) > 0);
        assert!(incircle(a, b, c, [3, 3]) < 0);
        assert!(incircle(a, b, c, [2, 1]) > 0 && incircle(a, b, c, [-1, -1]) < 0);
    }

    #[test]
    fn flat_grid_needs_only_the_corners() {
        let field = HeightField::new(5, 3, vec![2.0; 15], DVec2::ONE).unwrap();
        let tin = greedy_tin(&field, 0.0, 100).unwrap();
        assert_eq!(tin.vertices().len(), 4);
        assert_eq!(tin.triangles().len(), 2);
        assert_eq!(tin.max_error(), 0.0);
    }

    #[test]
    fn single_peak_is_inserted_first() {
        let mut h = vec![0.0; 25];
        h[2 * 5 + 3] = 4.0;
        let field = HeightField::new(5, 5, h, DVec2::ONE).unwrap();
        let tin = greedy_tin(&field, 0.0, 5).unwrap();
        assert_eq!(tin.vertices()[4], [3, 2]);
        assert!(greedy_tin(&field, -1.0, 5).is_err());
        assert!(greedy_tin(&field, f64::NAN, 5).is_err());
        assert!(greedy_tin(&field, 0.0, 3).is_err());
    }

    #[test]
    fn far_fewer_triangles_than_the_grid() {
        let field = terrain(7, 11, 0.8);
        let tin = greedy_tin(&field, 0.5, usize::MAX).unwrap();
        let grid_triangles = 2 * 128 * 128;
        assert!(
            tin.triangles().len() * 4 < grid_triangles,
            "{} triangles",
            tin.triangles().len()
        );
        assert!(tin.max_error() <= 0.5);
        let mesh = tin.to_mesh(&field).unwrap();
        mesh.validate().unwrap();
        assert!(matches!(
            tin.to_mesh(&terrain(3, 1, 0.5)),
            Err(TerrainError::GridMismatch { .. })
        ));
        assert!(mesh.normals.iter().all(|n| n.y > 0.0), "normals face up");
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            assert!((b - a).cross(c - a).y > 0.0, "counter-clockwise from above");
        }
    }

    #[test]
    fn tin_is_delaunay_in_world_space_on_anisotropic_cells() {
        // extent [8, 12] on a 129 x 129 grid: cells 1/16 by 3/32, in units of 1/32 (2, 3).
        // Triangulated in grid space, 570 of this kind of network's edges failed the test.
        let c = DyadicCells {
            a: 1,
            b: 3,
            e: -4,
            d: -1,
        };
        assert_eq!(c.cell() * 128.0, DVec2::new(8.0, 12.0));
        let field = fractal_heightfield(
            7,
            DVec2::new(8.0, 12.0),
            1.0,
            0.7,
            7,
            Subdivision::DiamondSquare,
        )
        .unwrap();
        let tin = greedy_tin(&field, 0.02, usize::MAX).unwrap();
        assert!(
            tin.vertices().len() > 500,
            "{} vertices",
            tin.vertices().len()
        );
        assert_world_delaunay(&tin, c).unwrap();
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn tin_vertical_error_at_most_epsilon(
            seed: u64,
            levels in 2u32..6,
            hurst in 0.2..1.0f64,
            eps in 0.005..0.3f64,
            c in cells(),
            amplitude in prop_oneof![0.01..10.0f64, 1e3..1e9f64],
        ) {
            let field = terrain_on(levels, seed, hurst, c, amplitude);
            let eps = eps * amplitude;
            let tin = greedy_tin(&field, eps, usize::MAX).unwrap();
            let measured = independent_max_error(&field, &tin);
            let slack = 1e-12 * amplitude;
            prop_assert!(measured <= eps + slack, "max error {measured} > {eps}");
            prop_assert!((measured - tin.max_error()).abs() <= slack);
        }

        #[test]
        fn tin_is_delaunay_in_world_space(
            seed: u64,
            levels in 2u32..5,
            eps in 0.0..0.2f64,
            c in cells(),
            amplitude in prop_oneof![0.01..10.0f64, 1e3..1e9f64],
        ) {
            let field = terrain_on(levels, seed, 0.5, c, amplitude);
            let tin = greedy_tin(&field, eps * amplitude, usize::MAX).unwrap();
            assert_world_delaunay(&tin, c)?;
        }

        #[test]
        fn tin_euler_count_area_and_orientation(seed: u64, levels in 1u32..6, eps in 0.0..2.0f64, budget in 4usize..300) {
            let field = terrain(levels, seed, 0.6);
            let tin = greedy_tin(&field, eps, budget).unwrap();
            let n = tin.vertices().len();
            prop_assert!(n <= budget);
            let (w, h) = ((field.columns() - 1) as u32, (field.rows() - 1) as u32);
            let hull = tin.vertices().iter().filter(|v| v[0] == 0 || v[1] == 0 || v[0] == w || v[1] == h).count();
            prop_assert_eq!(tin.triangles().len(), 2 * n - 2 - hull, "2n - 2 - h");
            let mut twice_area = 0;
            for &t in tin.triangles() {
                let [a, b, c] = corners(&tin, t);
                let o = orient(a, b, c);
                prop_assert!(o > 0, "triangle {t:?} not counter-clockwise");
                twice_area += o;
            }
            prop_assert_eq!(twice_area, 2 * i128::from(w) * i128::from(h), "areas add up to the hull's");
        }

        #[test]
        fn tin_same_seed_same_terrain(seed: u64, eps in 0.1..2.0f64) {
            let a = greedy_tin(&terrain(5, seed, 0.7), eps, usize::MAX).unwrap();
            let b = greedy_tin(&terrain(5, seed, 0.7), eps, usize::MAX).unwrap();
            prop_assert_eq!(a, b);
        }
    }
}
