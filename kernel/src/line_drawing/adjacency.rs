//! Mesh adjacency for the line drawings (thesis 3.1 and 3.1.1: a triangle-based b-rep in a
//! winged-edge structure, Figures 3.3 and 3.4), as an implicit triangle half-edge structure.
//!
//! Half-edge `h = 3 f + i` of triangle `f` runs from corner `i` to corner `(i + 1) % 3`, so
//! `next(h) = 3 f + (i + 1) % 3` and `face(h) = h / 3` need no storage; [`Adjacency`] stores
//! each half-edge's `twin` (the opposite half-edge of the neighbouring face, [`NONE`] on a
//! border) and its undirected [`Edge`], the thesis' winged edge: two vertices, the face on each
//! side and the vertex of each face opposite the edge.
//!
//! # Welding
//! Corners are joined by position, not by index: a mesh duplicates vertices where normals or
//! uvs differ (cube edges, texture seams, poles), and those copies must share their edges. Two
//! vertices are welded when their `f32` coordinates are equal (`-0.0 == 0.0`); welded ids are
//! numbered in order of first use by a triangle. A triangle with two corners welded together
//! has a zero-length edge: it is left out of the adjacency (listed in
//! [`Adjacency::dropped_triangles`]) and takes no part in the drawing.
//!
//! # Borders and non-manifold edges
//! An edge used by one triangle is a border (`faces[1] == NONE`): open surfaces have them, and
//! the classification treats them as contours of every virtual light (docs/line_drawing.md).
//! The thesis' system "only allows two-manifold objects" (3.1.1). An edge used by three or more
//! triangles, or by two triangles that run it in the same direction (an inconsistently oriented
//! pair, whose "in front" relation is undefined), is non-manifold; [`NonManifold`] says what
//! happens to it: [`NonManifold::Error`] refuses the mesh and names the edge,
//! [`NonManifold::Split`] gives each of its triangles a border edge of its own (each drawn as
//! a contour) and lists them in [`Adjacency::split_edges`].
//!
//! # Frames of a sequence
//! The adjacency depends on the triangle list and on which positions coincide, not on where
//! they are: it is built once from a mesh and kept across the frames of a deformation
//! sequence, each frame giving only new positions ([`Adjacency::check_positions`]).

use glam::Vec3;

use super::LineDrawingError;
use crate::mesh::Mesh;

/// "No such element": the missing face of a border edge, the missing twin of a border
/// half-edge.
pub const NONE: u32 = u32::MAX;

/// What to do with an edge that is not shared by exactly two consistently oriented triangles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NonManifold {
    /// Refuse the mesh with [`LineDrawingError::NonManifoldEdge`] (the thesis' rule).
    #[default]
    Error,
    /// Give every triangle of the edge a border edge of its own.
    Split,
}

/// An undirected edge (the thesis' winged edge).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// Its mesh vertices, in the direction in which `faces[0]` runs it (so `faces[0]` lies to
    /// the left of `v[0] -> v[1]` seen from its front).
    pub v: [u32; 2],
    /// The triangle running `v[0] -> v[1]` and the one running `v[1] -> v[0]` ([`NONE`] on a
    /// border).
    pub faces: [u32; 2],
    /// The mesh vertex of each face opposite the edge ([`NONE`] for a missing face).
    pub opposite: [u32; 2],
}

impl Edge {
    /// Whether the edge has a single face.
    #[must_use]
    pub fn is_border(&self) -> bool {
        self.faces[1] == NONE
    }
}

/// The adjacency of one mesh's topology.
#[derive(Clone, Debug, PartialEq)]
pub struct Adjacency {
    triangles: Vec<[u32; 3]>,
    vertex_count: usize,
    welded: Vec<u32>,
    welded_count: usize,
    twin: Vec<u32>,
    edge_of: Vec<u32>,
    edges: Vec<Edge>,
    dropped: Vec<u32>,
    split: Vec<u32>,
}

/// Bits of a coordinate with `-0.0` folded onto `0.0`, the welding key.
fn key(p: Vec3) -> [u32; 3] {
    p.to_array().map(|c| (c + 0.0).to_bits())
}

impl Adjacency {
    /// Builds the adjacency of `mesh`'s triangles, welding its vertices by position.
    ///
    /// # Errors
    /// [`LineDrawingError::Mesh`] for a triangle index out of range or a position that is not
    /// finite; [`LineDrawingError::NonManifoldEdge`] under [`NonManifold::Error`];
    /// [`LineDrawingError::TooLarge`] past `u32` half-edge indices.
    pub fn new(mesh: &Mesh, rule: NonManifold) -> Result<Self, LineDrawingError> {
        let n = mesh.positions.len();
        if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
            return Err(LineDrawingError::Mesh(format!(
                "position of vertex {i} is not finite"
            )));
        }
        if let Some((t, &v)) = mesh
            .triangles
            .iter()
            .enumerate()
            .find_map(|(t, tri)| tri.iter().find(|&&v| v as usize >= n).map(|v| (t, v)))
        {
            return Err(LineDrawingError::Mesh(format!(
                "triangle {t} uses vertex {v} but the mesh has {n} vertices"
            )));
        }
        let half_edges = mesh
            .triangles
            .len()
            .checked_mul(3)
            .filter(|&h| h < NONE as usize);
        let Some(half_edges) = half_edges else {
            return Err(LineDrawingError::TooLarge {
                what: "half-edges",
                count: mesh.triangles.len() as u128 * 3,
            });
        };
        // Weld in order of first use by a triangle.
        let mut welded = vec![NONE; n];
        let mut ids = std::collections::HashMap::<[u32; 3], u32>::new();
        for &v in mesh.triangles.iter().flatten() {
            if welded[v as usize] == NONE {
                let next = ids.len() as u32;
                welded[v as usize] = *ids.entry(key(mesh.positions[v as usize])).or_insert(next);
            }
        }
        let welded_count = ids.len();
        // Half-edges keyed by their welded endpoints (smaller first), sorted so that equal
        // keys are adjacent and the edge order does not depend on hashing.
        let mut dropped = Vec::new();
        let mut keyed: Vec<(u32, u32, u32)> = Vec::with_capacity(half_edges);
        for (f, t) in mesh.triangles.iter().enumerate() {
            let w = t.map(|v| welded[v as usize]);
            if w[0] == w[1] || w[1] == w[2] || w[2] == w[0] {
                dropped.push(f as u32);
                continue;
            }
            for i in 0..3 {
                let (a, b) = (w[i], w[(i + 1) % 3]);
                keyed.push((a.min(b), a.max(b), (3 * f + i) as u32));
            }
        }
        keyed.sort_unstable();
        let mut twin = vec![NONE; half_edges];
        let mut edge_of = vec![NONE; half_edges];
        let mut edges = Vec::with_capacity(keyed.len() / 2 + 1);
        let mut split = Vec::new();
        let corner = |h: u32| mesh.triangles[h as usize / 3][h as usize % 3];
        let head = |h: u32| corner(3 * (h / 3) + (h % 3 + 1) % 3);
        let apex = |h: u32| corner(3 * (h / 3) + (h % 3 + 2) % 3);
        let border = |h: u32| Edge {
            v: [corner(h), head(h)],
            faces: [h / 3, NONE],
            opposite: [apex(h), NONE],
        };
        let mut start = 0;
        while start < keyed.len() {
            let (a, b, _) = keyed[start];
            let end = start
                + keyed[start..]
                    .iter()
                    .take_while(|k| (k.0, k.1) == (a, b))
                    .count();
            let group: Vec<u32> = keyed[start..end].iter().map(|k| k.2).collect();
            start = end;
            let same_direction = group.len() == 2
                && welded[corner(group[0]) as usize] == welded[corner(group[1]) as usize];
            if group.len() == 1 {
                edge_of[group[0] as usize] = edges.len() as u32;
                edges.push(border(group[0]));
            } else if group.len() == 2 && !same_direction {
                let (h0, h1) = (group[0], group[1]);
                twin[h0 as usize] = h1;
                twin[h1 as usize] = h0;
                edge_of[h0 as usize] = edges.len() as u32;
                edge_of[h1 as usize] = edges.len() as u32;
                edges.push(Edge {
                    v: [corner(h0), head(h0)],
                    faces: [h0 / 3, h1 / 3],
                    opposite: [apex(h0), apex(h1)],
                });
            } else {
                if rule == NonManifold::Error {
                    return Err(LineDrawingError::NonManifoldEdge {
                        vertices: [corner(group[0]), head(group[0])],
                        faces: group.iter().map(|h| h / 3).collect(),
                        reason: if same_direction {
                            "its two triangles run it in the same direction"
                        } else {
                            "it has more than two triangles"
                        },
                    });
                }
                for h in group {
                    edge_of[h as usize] = edges.len() as u32;
                    split.push(edges.len() as u32);
                    edges.push(border(h));
                }
            }
        }
        Ok(Self {
            triangles: mesh.triangles.clone(),
            vertex_count: n,
            welded,
            welded_count,
            twin,
            edge_of,
            edges,
            dropped,
            split,
        })
    }

    /// The triangles (mesh vertex indices), as given.
    #[must_use]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Number of mesh vertices the positions of a frame must have.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// The undirected edges.
    #[must_use]
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// The welded id of each mesh vertex ([`NONE`] for a vertex no triangle uses).
    #[must_use]
    pub fn welded(&self) -> &[u32] {
        &self.welded
    }

    /// Number of welded vertices.
    #[must_use]
    pub fn welded_count(&self) -> usize {
        self.welded_count
    }

    /// The twin of half-edge `h` ([`NONE`] on a border or for a dropped triangle).
    #[must_use]
    pub fn twin(&self, h: u32) -> u32 {
        self.twin.get(h as usize).copied().unwrap_or(NONE)
    }

    /// The next half-edge around the same triangle.
    #[must_use]
    pub fn next(h: u32) -> u32 {
        3 * (h / 3) + (h % 3 + 1) % 3
    }

    /// The edge of half-edge `h` ([`NONE`] for a dropped triangle).
    #[must_use]
    pub fn edge_of(&self, h: u32) -> u32 {
        self.edge_of.get(h as usize).copied().unwrap_or(NONE)
    }

    /// The three edges of triangle `f`, corner `i`'s edge running to corner `i + 1`
    /// ([`NONE`] for a dropped triangle).
    #[must_use]
    pub fn face_edges(&self, f: u32) -> [u32; 3] {
        [0, 1, 2].map(|i| self.edge_of(3 * f + i))
    }

    /// Triangles left out because two of their corners weld together.
    #[must_use]
    pub fn dropped_triangles(&self) -> &[u32] {
        &self.dropped
    }

    /// Border edges made by [`NonManifold::Split`] from non-manifold edges.
    #[must_use]
    pub fn split_edges(&self) -> &[u32] {
        &self.split
    }

    /// Whether `mesh` has this adjacency's topology: the same triangles and vertex count (the
    /// positions may differ).
    #[must_use]
    pub fn matches(&self, mesh: &Mesh) -> bool {
        mesh.positions.len() == self.vertex_count && mesh.triangles == self.triangles
    }

    /// Checks the positions of a new frame of the same topology: one per mesh vertex, finite.
    /// (Welded copies must stay together; a deformation, a function of position, keeps them
    /// together.)
    ///
    /// # Errors
    /// [`LineDrawingError::Topology`] for a wrong count, [`LineDrawingError::Mesh`] for a
    /// position that is not finite.
    pub fn check_positions(&self, positions: &[Vec3]) -> Result<(), LineDrawingError> {
        if positions.len() != self.vertex_count {
            return Err(LineDrawingError::Topology(format!(
                "{} positions for a mesh of {} vertices",
                positions.len(),
                self.vertex_count
            )));
        }
        match positions.iter().position(|p| !p.is_finite()) {
            Some(i) => Err(LineDrawingError::Mesh(format!(
                "position of vertex {i} is not finite"
            ))),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{sphere, torus, unit_cube};
    use glam::{DVec3, Vec2};

    fn soup(positions: &[[f32; 3]], triangles: &[[u32; 3]]) -> Mesh {
        Mesh {
            positions: positions.iter().map(|&p| Vec3::from(p)).collect(),
            normals: vec![Vec3::Z; positions.len()],
            uvs: vec![Vec2::ZERO; positions.len()],
            triangles: triangles.to_vec(),
            materials: vec![0; triangles.len()],
        }
    }

    /// Euler characteristic V - E + F of a welded closed mesh.
    fn euler(adj: &Adjacency) -> i64 {
        adj.welded_count() as i64 - adj.edges().len() as i64 + adj.triangles().len() as i64
    }

    fn check_invariants(adj: &Adjacency) {
        for (h, &t) in adj.twin.iter().enumerate() {
            if t != NONE {
                assert_eq!(adj.twin(t), h as u32, "twin of twin");
                assert_eq!(adj.edge_of(t), adj.edge_of(h as u32));
                // Twins run the edge in opposite directions.
                let w = |h: u32| {
                    let f = adj.triangles[h as usize / 3];
                    adj.welded[f[h as usize % 3] as usize]
                };
                assert_eq!(w(h as u32), w(Adjacency::next(t)));
            }
        }
        for (e, edge) in adj.edges().iter().enumerate() {
            for s in 0..2 {
                if edge.faces[s] == NONE {
                    continue;
                }
                let f = adj.triangles[edge.faces[s] as usize];
                assert!(adj.face_edges(edge.faces[s]).contains(&(e as u32)));
                assert!(f.contains(&edge.opposite[s]));
            }
        }
    }

    #[test]
    fn closed_primitives_weld_into_closed_two_manifolds() {
        // The primitives duplicate vertices at creases and seams: welded, they are closed.
        let meshes = [
            (unit_cube(), 2),
            (sphere(DVec3::ZERO, 1.0, 9, 12).expect("sphere"), 2),
            (torus(DVec3::ZERO, 1.0, 2.0, 16, 8).expect("torus"), 0),
        ];
        for (mesh, chi) in meshes {
            let adj = Adjacency::new(&mesh, NonManifold::Error).expect("manifold");
            assert!(adj.edges().iter().all(|e| !e.is_border()));
            assert_eq!(2 * adj.edges().len(), 3 * mesh.triangles.len());
            assert_eq!(euler(&adj), chi);
            check_invariants(&adj);
        }
    }

    #[test]
    fn open_surface_has_border_edges_around_it() {
        // Two triangles of a square: four border edges and one shared.
        let mesh = soup(
            &[
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            &[[0, 1, 2], [0, 2, 3]],
        );
        let adj = Adjacency::new(&mesh, NonManifold::Error).expect("open is fine");
        assert_eq!(adj.edges().len(), 5);
        assert_eq!(adj.edges().iter().filter(|e| e.is_border()).count(), 4);
        let inner = adj
            .edges()
            .iter()
            .find(|e| !e.is_border())
            .expect("diagonal");
        assert_eq!(inner.faces, [0, 1]);
        assert_eq!(inner.v, [2, 0]);
        assert_eq!(inner.opposite, [1, 3]);
        check_invariants(&adj);
    }

    #[test]
    fn welds_by_position_and_folds_negative_zero() {
        // The same square with every triangle owning its corners, one of them at -0.0.
        let mesh = soup(
            &[
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [-0.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, -0.0],
            ],
            &[[0, 1, 2], [3, 4, 5]],
        );
        let adj = Adjacency::new(&mesh, NonManifold::Error).expect("open is fine");
        assert_eq!(adj.welded_count(), 4);
        assert_eq!(adj.welded()[0], adj.welded()[3]);
        assert_eq!(adj.edges().len(), 5);
    }

    #[test]
    fn non_manifold_edges_are_refused_or_split() {
        // Three triangles on the edge (0, 1).
        let positions = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, -1.0, 0.0],
            [0.5, 0.0, 1.0],
        ];
        let mesh = soup(&positions, &[[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
        match Adjacency::new(&mesh, NonManifold::Error) {
            Err(LineDrawingError::NonManifoldEdge {
                vertices, faces, ..
            }) => {
                assert_eq!(faces, vec![0, 1, 2]);
                assert!(vertices.contains(&0) && vertices.contains(&1));
            }
            other => panic!("expected a non-manifold error, got {other:?}"),
        }
        let adj = Adjacency::new(&mesh, NonManifold::Split).expect("split");
        assert_eq!(adj.split_edges().len(), 3);
        for &e in adj.split_edges() {
            assert!(adj.edges()[e as usize].is_border());
        }
        // Two triangles running the edge the same way (one flipped) are non-manifold too.
        let flipped = soup(&positions, &[[0, 1, 2], [0, 1, 3]]);
        assert!(matches!(
            Adjacency::new(&flipped, NonManifold::Error),
            Err(LineDrawingError::NonManifoldEdge { .. })
        ));
        check_invariants(&adj);
    }

    #[test]
    fn degenerate_triangles_are_dropped_and_bad_meshes_refused() {
        let mut mesh = soup(
            &[
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 0.0, 0.0],
            ],
            &[[0, 1, 2], [1, 3, 2]],
        );
        let adj = Adjacency::new(&mesh, NonManifold::Error).expect("fine");
        assert_eq!(adj.dropped_triangles(), &[1]);
        assert_eq!(adj.face_edges(1), [NONE; 3]);
        assert_eq!(adj.edges().len(), 3);
        mesh.triangles.push([0, 1, 9]);
        assert!(matches!(
            Adjacency::new(&mesh, NonManifold::Error),
            Err(LineDrawingError::Mesh(_))
        ));
        mesh.triangles.pop();
        mesh.positions[2].x = f32::NAN;
        assert!(matches!(
            Adjacency::new(&mesh, NonManifold::Error),
            Err(LineDrawingError::Mesh(_))
        ));
    }

    #[test]
    fn positions_of_later_frames_are_checked_against_the_topology() {
        let mesh = unit_cube();
        let adj = Adjacency::new(&mesh, NonManifold::Error).expect("cube");
        let moved: Vec<Vec3> = mesh.positions.iter().map(|p| *p * 2.0).collect();
        adj.check_positions(&moved).expect("same topology");
        assert!(adj.check_positions(&moved[1..]).is_err());
        let mut bad = moved.clone();
        bad[3] = Vec3::INFINITY;
        assert!(adj.check_positions(&bad).is_err());
        let mut other = mesh.clone();
        assert!(adj.matches(&other));
        other.triangles.swap(0, 1);
        assert!(!adj.matches(&other));
    }
}
