//! Indexed triangle meshes (course II.2.2 facet modelling; lab "scene/object/face" structure)
//! and the lab's primitive objects (lab "Primitive objects and geometric transformations",
//! part 1: cube, sphere, cylinder, cone, torus and the general cube).
//!
//! Positions, normals and uvs are per vertex (`f32`, the render path's precision); each
//! triangle has a material index. Vertex normals default to the average of incident face
//! normals (course IX.7.1.3). Modelling (primitives, transforms, volumes) is done in `f64` and
//! rounded to `f32` once.
//!
//! # Primitives
//!
//! Every primitive is closed and outward-facing: its triangles are counter-clockwise seen from
//! outside, so the signed volume is positive. Vertices are duplicated at creases (cube edges,
//! cap rims) so that flat faces carry their own normals, along the texture seam (`u = 0` and
//! `u = 1`) and at the poles and apex (one copy per wedge, each with its own `u`); duplicated
//! positions are bit-identical, so welding coincident positions gives a watertight surface.
//! The vertical axis is `y` (world "up", DESIGN §2); angles around it increase from `+x`
//! towards `-z` (counter-clockwise seen from above). `u` runs around the axis, `v` along it
//! (south to north, bottom to top, around the tube for the torus).
//!
//! The lab's parameters, as read from its text:
//! - `NPV` ("number of vertical points") is the number of points on a meridian, i.e. along the
//!   vertical direction, poles or apex included; `NPH` ("number of horizontal points") is the
//!   number of points on a parallel, i.e. the number of meridians.
//! - `NPX`, `NPY`, `NPZ` of the general cube are the numbers of points on the cube's edges
//!   along `x`, `y`, `z`, so a face normal to `z` is a grid of `(NPX-1) x (NPY-1)` quads.
//! - "center" is the centre of the primitive's bounding box (the middle of the axis for the
//!   cylinder and the cone).
//! - The torus' inner and outer radii are those of its inner and outer equators (the hole's
//!   radius and the overall radius), so the tube radius is `(outer - inner) / 2` and the
//!   distance from the centre to the tube's centre line is `(inner + outer) / 2`. (GLUT's
//!   `glutSolidTorus(innerRadius, outerRadius, ..)` instead means the tube radius and that
//!   distance.) The lab's extracted text names the torus' radii "Ri" and (garbled) "He".

use std::f64::consts::{PI, TAU};

use glam::{DMat3, DMat4, DVec2, DVec3, Vec2, Vec3};

use crate::memory::{self, MemoryError};

/// Most vertices a primitive constructor builds; larger divisions are rejected (about 0.5 GiB
/// of vertex and index data at this size).
pub const MAX_PRIMITIVE_VERTICES: u128 = 1 << 24;

/// An indexed triangle mesh. Triangles are counter-clockwise seen from outside (front faces).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex normals, one per position (unit length; zero where a vertex has no defined
    /// normal, e.g. one used by no triangle).
    pub normals: Vec<Vec3>,
    /// Texture coordinates, one per position.
    pub uvs: Vec<Vec2>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
    /// Material index of each triangle (into the scene's material list).
    pub materials: Vec<u32>,
}

/// What is wrong with a mesh or with a primitive's parameters.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// A real parameter is not finite or out of its range.
    #[error("{what} must be {requirement}, got {value}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// A number of points (divisions) is too small.
    #[error("{what} must be at least {minimum}, got {value}")]
    TooFewDivisions {
        /// Which parameter.
        what: &'static str,
        /// Smallest accepted value.
        minimum: u32,
        /// The value given.
        value: u32,
    },
    /// A mesh would have more vertices than allowed.
    #[error("{count} vertices exceed the limit of {limit}")]
    TooManyVertices {
        /// Number of vertices asked for.
        count: u128,
        /// The limit.
        limit: u128,
    },
    /// The mesh would not fit the host memory budget.
    #[error(transparent)]
    Memory(#[from] MemoryError),
    /// A per-vertex or per-triangle attribute has the wrong number of entries.
    #[error("{attribute} has {found} entries, expected {expected} (one per {per})")]
    AttributeCount {
        /// Which attribute (`normals`, `uvs`, `materials`).
        attribute: &'static str,
        /// Entries present.
        found: usize,
        /// Entries expected.
        expected: usize,
        /// What there must be one of (`position`, `triangle`).
        per: &'static str,
    },
    /// A vertex attribute holds NaN or an infinity.
    #[error("{attribute} of vertex {index} is not finite")]
    NonFinite {
        /// Which attribute (`position`, `normal`, `uv`).
        attribute: &'static str,
        /// Vertex index.
        index: usize,
    },
    /// A position, placed in the world, is not finite or lies outside the renderers'
    /// coordinate range ([`crate::scene::MAX_COORDINATE`]).
    #[error("{attribute} of vertex {index} is not finite or lies outside +-16777216 (2^24)")]
    OutOfRange {
        /// Which attribute (`deformed position`).
        attribute: &'static str,
        /// Vertex index.
        index: usize,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} uses vertex {vertex} but the mesh has {count} vertices")]
    IndexOutOfRange {
        /// Triangle index.
        triangle: usize,
        /// The offending vertex index.
        vertex: u32,
        /// Number of vertices.
        count: usize,
    },
}

impl Mesh {
    /// Number of triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The corner positions of triangle `t` in `f64`, or `None` if `t` or one of its indices is
    /// out of range.
    fn corners(&self, t: [u32; 3]) -> Option<[DVec3; 3]> {
        let p = |i: u32| self.positions.get(i as usize).map(|p| p.as_dvec3());
        Some([p(t[0])?, p(t[1])?, p(t[2])?])
    }

    /// Unit normal of triangle `t`: `n = normalize((p1 - p0) x (p2 - p0))` (course IX.7.1.2,
    /// the face normal of flat shading), which points to the side from which the triangle is
    /// counter-clockwise. Computed in `f64`. Zero for a degenerate (zero-area) triangle and for
    /// a triangle or index out of range.
    #[must_use]
    pub fn face_normal(&self, t: usize) -> Vec3 {
        self.triangles
            .get(t)
            .and_then(|&t| self.corners(t))
            .map_or(Vec3::ZERO, |p| unit_face_normal(p).as_vec3())
    }

    /// Vertex normals as the course defines them for Gouraud and Phong shading (course
    /// IX.7.1.3, "the average of the normal vectors of the incident faces at this vertex"):
    /// `n_v = normalize(sum of the UNIT face normals of the triangles using vertex v)`, not
    /// weighted by area or angle. The faces are this mesh's triangles (a quad split in two
    /// counts twice at the corners it shares); degenerate triangles add nothing. A vertex used
    /// by no triangle, or whose face normals cancel, gets the zero vector. Triangles with
    /// out-of-range indices are skipped. Summed in `f64`.
    #[must_use]
    pub fn vertex_normals(&self) -> Vec<Vec3> {
        let mut sums = vec![DVec3::ZERO; self.positions.len()];
        for &t in &self.triangles {
            if let Some(p) = self.corners(t) {
                let n = unit_face_normal(p);
                for i in t {
                    sums[i as usize] += n;
                }
            }
        }
        sums.into_iter()
            .map(|s| s.normalize_or_zero().as_vec3())
            .collect()
    }

    /// Replaces `normals` by [`Mesh::vertex_normals`] (course IX.7.1.3: normalised average of
    /// the unit normals of the incident faces).
    pub fn compute_vertex_normals(&mut self) {
        self.normals = self.vertex_normals();
    }

    /// Checks what renderers index or divide by: one normal and one uv per position, one
    /// material per triangle, finite positions, normals and uvs, and triangle indices in range.
    /// (Normals are not required to be unit: a vertex without a well-defined normal may carry
    /// zero.)
    ///
    /// # Errors
    /// The first problem found.
    pub fn validate(&self) -> Result<(), MeshError> {
        let n = self.positions.len();
        let count = |attribute, found, expected, per| {
            if found == expected {
                Ok(())
            } else {
                Err(MeshError::AttributeCount {
                    attribute,
                    found,
                    expected,
                    per,
                })
            }
        };
        count("normals", self.normals.len(), n, "position")?;
        count("uvs", self.uvs.len(), n, "position")?;
        count(
            "materials",
            self.materials.len(),
            self.triangles.len(),
            "triangle",
        )?;
        let non_finite = |attribute, index| Err(MeshError::NonFinite { attribute, index });
        if let Some(index) = self.positions.iter().position(|p| !p.is_finite()) {
            return non_finite("position", index);
        }
        if let Some(index) = self.normals.iter().position(|p| !p.is_finite()) {
            return non_finite("normal", index);
        }
        if let Some(index) = self.uvs.iter().position(|p| !p.is_finite()) {
            return non_finite("uv", index);
        }
        for (triangle, t) in self.triangles.iter().enumerate() {
            if let Some(&vertex) = t.iter().find(|&&i| i as usize >= n) {
                return Err(MeshError::IndexOutOfRange {
                    triangle,
                    vertex,
                    count: n,
                });
            }
        }
        Ok(())
    }

    /// Appends `other`'s vertices and triangles (its indices offset by this mesh's vertex
    /// count), like the lab's list of objects merged into one.
    ///
    /// # Errors
    /// [`MeshError::TooManyVertices`] if the result could not be indexed by `u32`; `self` is
    /// then unchanged.
    pub fn append(&mut self, other: &Mesh) -> Result<(), MeshError> {
        let total = self.positions.len() as u128 + other.positions.len() as u128;
        let limit = u128::from(u32::MAX) + 1;
        if total > limit {
            return Err(MeshError::TooManyVertices {
                count: total,
                limit,
            });
        }
        // Cannot truncate: the offset is below the total, which fits in u32 + 1.
        let offset = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        self.uvs.extend_from_slice(&other.uvs);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| t.map(|i| i.wrapping_add(offset))),
        );
        self.materials.extend_from_slice(&other.materials);
        Ok(())
    }

    /// The mesh mapped by the affine matrix `m` (course IV.4; column vectors, `p' = M p`; the
    /// bottom row of `m` is ignored). Positions: `p' = M p`. Normals: `n' = normalize(M3^-T n)`
    /// with `M3` the upper-left 3x3 block, computed as the cofactor matrix
    /// `cof(M3) = det(M3) M3^-T = [b x c, c x a, a x b]` (columns `a, b, c` of `M3`) times the
    /// sign of `det(M3)`, which is the same direction and stays defined when `M3` is singular
    /// (the normals of a flattened mesh become zero or the flattening direction). When
    /// `det(M3) < 0` (a mirror) the triangles' vertex order is reversed so that they stay
    /// counter-clockwise seen from outside. Computed in `f64`, rounded to `f32`.
    #[must_use]
    pub fn transformed(&self, m: DMat4) -> Mesh {
        let linear = DMat3::from_mat4(m);
        let (a, b, c) = (linear.x_axis, linear.y_axis, linear.z_axis);
        let cofactor = DMat3::from_cols(b.cross(c), c.cross(a), a.cross(b));
        let mirror = linear.determinant() < 0.0;
        let normal_map = if mirror { -cofactor } else { cofactor };
        Mesh {
            positions: self
                .positions
                .iter()
                .map(|p| m.transform_point3(p.as_dvec3()).as_vec3())
                .collect(),
            normals: self
                .normals
                .iter()
                .map(|n| (normal_map * n.as_dvec3()).normalize_or_zero().as_vec3())
                .collect(),
            uvs: self.uvs.clone(),
            triangles: if mirror {
                self.triangles.iter().map(|&[i, j, k]| [i, k, j]).collect()
            } else {
                self.triangles.clone()
            },
            materials: self.materials.clone(),
        }
    }

    /// Signed volume enclosed by the triangles, by the divergence theorem:
    /// `V = (1/6) sum over triangles of p0 . (p1 x p2)`, in `f64`. Exact (up to rounding) and
    /// positive for a closed mesh whose triangles are counter-clockwise seen from outside;
    /// meaningless for an open one. Triangles with out-of-range indices are skipped.
    #[must_use]
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .filter_map(|&t| self.corners(t))
            .map(|[p0, p1, p2]| p0.dot(p1.cross(p2)))
            .sum::<f64>()
            / 6.0
    }

    /// Surface area: `A = sum over triangles of |(p1 - p0) x (p2 - p0)| / 2`, in `f64`.
    /// Triangles with out-of-range indices are skipped.
    #[must_use]
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .filter_map(|&t| self.corners(t))
            .map(|[p0, p1, p2]| (p1 - p0).cross(p2 - p0).length())
            .sum::<f64>()
            / 2.0
    }
}

/// `normalize((p1 - p0) x (p2 - p0))`, zero when degenerate or not finite.
fn unit_face_normal([p0, p1, p2]: [DVec3; 3]) -> DVec3 {
    (p1 - p0).cross(p2 - p0).normalize_or_zero()
}

// ---- primitives ------------------------------------------------------------------------------

/// The lab's cube as a polygon mesh: 8 vertices and 6 quadrilateral faces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubeTopology {
    /// Corner `k` is `((k & 1) - 0.5, ((k >> 1) & 1) - 0.5, ((k >> 2) & 1) - 0.5)`: bit 0 is
    /// `x`, bit 1 is `y`, bit 2 is `z`.
    pub vertices: [DVec3; 8],
    /// The faces `-x, +x, -y, +y, -z, +z`, each a quad of corner indices listed
    /// counter-clockwise seen from outside.
    pub faces: [[u32; 4]; 6],
}

/// The faces of [`CubeTopology`]: corner indices counter-clockwise seen from outside, so that
/// `(v1 - v0) x (v3 - v0)` points outward.
const CUBE_FACES: [[u32; 4]; 6] = [
    [0, 4, 6, 2], // -x
    [1, 3, 7, 5], // +x
    [0, 1, 5, 4], // -y
    [2, 6, 7, 3], // +y
    [0, 2, 3, 1], // -z
    [4, 5, 7, 6], // +z
];

/// The lab's unit cube centred on O(0, 0, 0), i.e. `[-0.5, 0.5]^3`, as the lab lists it
/// ("number of points (vertices) = 8, number of faces = 6"): see [`CubeTopology`].
#[must_use]
pub fn cube_topology() -> CubeTopology {
    let corner = |k: u32| {
        DVec3::new(bit(k, 0).into(), bit(k, 1).into(), bit(k, 2).into()) - DVec3::splat(0.5)
    };
    CubeTopology {
        vertices: std::array::from_fn(|k| corner(k as u32)),
        faces: CUBE_FACES,
    }
}

/// Bit `axis` (0 = x, 1 = y, 2 = z) of corner index `k`.
fn bit(k: u32, axis: usize) -> u32 {
    (k >> axis) & 1
}

/// The lab's unit cube centred on O: `[-0.5, 0.5]^3`. Its topology is [`cube_topology`]'s
/// 8 vertices and 6 quads; since each face needs its own (flat) normal, every face stores its
/// own 4 vertices, so the mesh has 24 vertices and 12 triangles. Same as
/// `subdivided_cube(DVec3::ZERO, 1.0, 2, 2, 2)`.
#[must_use]
pub fn unit_cube() -> Mesh {
    cube_grid(DVec3::ZERO, 1.0, [2, 2, 2])
}

/// The lab's general cube: centre `center`, side `width`, and `npx`, `npy`, `npz` points on
/// its edges along `x`, `y`, `z` (each at least 2), so the face normal to `z` is a grid of
/// `(npx - 1) x (npy - 1)` quads, and likewise for the others. Flat normals per face (vertices
/// duplicated along the cube's edges); uvs run from 0 to 1 across each face along its first
/// and last edge in [`CubeTopology`]'s order.
///
/// # Errors
/// [`MeshError`] for a non-finite centre, a width that is not finite and positive, fewer than
/// 2 points on an axis, or more than [`MAX_PRIMITIVE_VERTICES`] vertices.
pub fn subdivided_cube(
    center: DVec3,
    width: f64,
    npx: u32,
    npy: u32,
    npz: u32,
) -> Result<Mesh, MeshError> {
    check_center("cube center", center)?;
    check_positive("cube width", width)?;
    check_points("cube NPX", npx, 2)?;
    check_points("cube NPY", npy, 2)?;
    check_points("cube NPZ", npz, 2)?;
    check_fits_f32("cube width", center, width)?;
    let [x, y, z] = [npx, npy, npz].map(u128::from);
    check_budget("subdivided cube", 2 * (x * y + y * z + z * x))?;
    Ok(cube_grid(center, width, [npx, npy, npz]))
}

/// The general cube for valid parameters. Every face is a grid over the same lattice of
/// coordinates `c + w (i / (n - 1) - 1/2)` per axis, so vertices shared by two faces are
/// bit-identical.
fn cube_grid(center: DVec3, width: f64, points: [u32; 3]) -> Mesh {
    let lattice = |axis: usize, i: u32| {
        center[axis] + width * (f64::from(i) / f64::from(points[axis] - 1) - 0.5)
    };
    let mut b = Builder::default();
    for [c0, c1, _, c3] in CUBE_FACES {
        let (au, av) = (
            (c0 ^ c1).trailing_zeros() as usize,
            (c0 ^ c3).trailing_zeros() as usize,
        );
        let aw = 3 - au - av;
        let (nu, nv) = (points[au], points[av]);
        let normal = DVec3::AXES[aw] * (2.0 * f64::from(bit(c0, aw)) - 1.0);
        // The lattice index along `axis` of the point `t` steps from corner c0 towards c1/c3.
        let index = |axis: usize, t: u32| {
            if bit(c0, axis) == 0 {
                t
            } else {
                points[axis] - 1 - t
            }
        };
        let mut lower = None;
        for j in 0..nv {
            let row = b.row(nu, |i| {
                let mut p = DVec3::ZERO;
                p[au] = lattice(au, index(au, i));
                p[av] = lattice(av, index(av, j));
                p[aw] = lattice(aw, index(aw, 0));
                let uv = DVec2::new(
                    f64::from(i) / f64::from(nu - 1),
                    f64::from(j) / f64::from(nv - 1),
                );
                Vertex {
                    position: p,
                    normal,
                    uv,
                }
            });
            if let Some(lower) = lower {
                b.strip(Row::Ring(lower), Row::Ring(row), nu - 1);
            }
            lower = Some(row);
        }
    }
    b.mesh
}

/// The lab's sphere (course II.7.2: a rotational sweep of a half circle): centre `center`,
/// radius `radius`, `npv` points on each meridian from the south pole (`-y`) to the north pole
/// (`+y`) inclusive (so `npv - 2` parallels between the poles; at least 3) and `nph` points on
/// each parallel (the number of meridians; at least 3). Vertex `(i, j)` is
/// `c + r (cos φ cos θ, sin φ, -cos φ sin θ)` with `φ = -π/2 + π i / (npv - 1)`,
/// `θ = 2π j / nph`; normals are the exact `(p - c) / r`; uv = `(j / nph, i / (npv - 1))`.
/// The caps are triangle fans around the poles (one pole vertex per wedge, at
/// `u = (j + 1/2) / nph`), so no triangle is degenerate.
///
/// # Errors
/// [`MeshError`] for a non-finite centre, a radius that is not finite and positive, too few
/// points, or more than [`MAX_PRIMITIVE_VERTICES`] vertices.
pub fn sphere(center: DVec3, radius: f64, npv: u32, nph: u32) -> Result<Mesh, MeshError> {
    check_center("sphere center", center)?;
    check_positive("sphere radius", radius)?;
    check_points("sphere NPV", npv, 3)?;
    check_points("sphere NPH", nph, 3)?;
    check_fits_f32("sphere radius", center, radius)?;
    check_budget(
        "sphere",
        u128::from(npv - 2) * (u128::from(nph) + 1) + 2 * u128::from(nph),
    )?;
    let bands = f64::from(npv - 1);
    let mut b = Builder::default();
    let pole = |b: &mut Builder, y: f64, v: f64| {
        let normal = DVec3::new(0.0, y, 0.0);
        b.row(nph, |j| Vertex {
            position: center + radius * normal,
            normal,
            uv: DVec2::new(wedge_u(j, nph), v),
        })
    };
    let mut lower = Row::Pole(pole(&mut b, -1.0, 0.0));
    for i in 1..npv - 1 {
        let phi = -PI / 2.0 + PI * f64::from(i) / bands;
        let ring = b.row(nph + 1, |j| {
            let d = around(j, nph);
            let normal = DVec3::new(phi.cos() * d.x, phi.sin(), phi.cos() * d.z);
            Vertex {
                position: center + radius * normal,
                normal,
                uv: DVec2::new(ring_u(j, nph), f64::from(i) / bands),
            }
        });
        b.strip(lower, Row::Ring(ring), nph);
        lower = Row::Ring(ring);
    }
    let north = pole(&mut b, 1.0, 1.0);
    b.strip(lower, Row::Pole(north), nph);
    Ok(b.mesh)
}

/// The lab's cylinder (course II.7.1: a translational sweep of a disc): centre `center` (the
/// middle of its axis, which is parallel to `y`), radius `radius`, height `height`, `npv`
/// points along each vertical side line (at least 2: the bottom and top rims) and `nph` points
/// around (at least 3). Side vertex `(i, j)` is `c + (r cos θ, -h/2 + h i/(npv-1), -r sin θ)`
/// with smooth normal `(cos θ, 0, -sin θ)`, uv `(j / nph, i / (npv - 1))`; the two caps are
/// flat triangle fans (normals `-y`, `+y`; uv `(u, 0)` at the centre to `(u, 1)` on the rim).
///
/// # Errors
/// [`MeshError`] for a non-finite centre, a radius or height that is not finite and
/// positive, too few points, or more than [`MAX_PRIMITIVE_VERTICES`] vertices.
pub fn cylinder(
    center: DVec3,
    radius: f64,
    height: f64,
    npv: u32,
    nph: u32,
) -> Result<Mesh, MeshError> {
    check_center("cylinder center", center)?;
    check_positive("cylinder radius", radius)?;
    check_positive("cylinder height", height)?;
    check_points("cylinder NPV", npv, 2)?;
    check_points("cylinder NPH", nph, 3)?;
    check_fits_f32("cylinder size", center, radius.max(height))?;
    check_budget(
        "cylinder",
        (u128::from(npv) + 2) * (u128::from(nph) + 1) + 2 * u128::from(nph),
    )?;
    let level = |i: u32| -height / 2.0 + height * (f64::from(i) / f64::from(npv - 1));
    let rim = |j: u32, i: u32| center + DVec3::new(0.0, level(i), 0.0) + radius * around(j, nph);
    let mut b = Builder::default();
    b.cap(center + DVec3::new(0.0, level(0), 0.0), nph, -1.0, |j| {
        rim(j, 0)
    });
    let mut lower = None;
    for i in 0..npv {
        let ring = b.row(nph + 1, |j| Vertex {
            position: rim(j, i),
            normal: around(j, nph),
            uv: DVec2::new(ring_u(j, nph), f64::from(i) / f64::from(npv - 1)),
        });
        if let Some(lower) = lower {
            b.strip(Row::Ring(lower), Row::Ring(ring), nph);
        }
        lower = Some(ring);
    }
    b.cap(
        center + DVec3::new(0.0, level(npv - 1), 0.0),
        nph,
        1.0,
        |j| rim(j, npv - 1),
    );
    Ok(b.mesh)
}

/// A cone (the lab's menu primitive; course II.7.3: a conical sweep of a disc towards a
/// vertex): centre `center` (the middle of its axis, parallel to `y`), base radius `radius`
/// at `y = c.y - h/2`, apex at `c + (0, h/2, 0)`, `npv` points along each side line from the
/// base rim to the apex inclusive (at least 2) and `nph` points around (at least 3). Side
/// vertex `(i, j)` with `t = i / (npv - 1)` is `c + (r (1-t) cos θ, -h/2 + h t, -r (1-t) sin θ)`
/// with the smooth normal `normalize(h cos θ, r, -h sin θ)`; the apex has one vertex per wedge,
/// with the normal at the wedge's middle angle. The base is a flat fan (normal `-y`).
///
/// # Errors
/// [`MeshError`] for a non-finite centre, a radius or height that is not finite and
/// positive, too few points, or more than [`MAX_PRIMITIVE_VERTICES`] vertices.
pub fn cone(
    center: DVec3,
    radius: f64,
    height: f64,
    npv: u32,
    nph: u32,
) -> Result<Mesh, MeshError> {
    check_center("cone center", center)?;
    check_positive("cone radius", radius)?;
    check_positive("cone height", height)?;
    check_points("cone NPV", npv, 2)?;
    check_points("cone NPH", nph, 3)?;
    check_fits_f32("cone size", center, radius.max(height))?;
    check_budget(
        "cone",
        u128::from(npv) * (u128::from(nph) + 1) + 2 * u128::from(nph),
    )?;
    let t = |i: u32| f64::from(i) / f64::from(npv - 1);
    let point = |i: u32, d: DVec3| {
        center + DVec3::new(0.0, height * (t(i) - 0.5), 0.0) + radius * (1.0 - t(i)) * d
    };
    let normal = |d: DVec3| DVec3::new(height * d.x, radius, height * d.z).normalize();
    let mut b = Builder::default();
    b.cap(point(0, DVec3::ZERO), nph, -1.0, |j| {
        point(0, around(j, nph))
    });
    let mut lower = None;
    for i in 0..npv - 1 {
        let ring = b.row(nph + 1, |j| {
            let d = around(j, nph);
            Vertex {
                position: point(i, d),
                normal: normal(d),
                uv: DVec2::new(ring_u(j, nph), t(i)),
            }
        });
        if let Some(lower) = lower {
            b.strip(Row::Ring(lower), Row::Ring(ring), nph);
        }
        lower = Some(ring);
    }
    let apex = b.row(nph, |j| {
        let d = around_at(f64::from(j) + 0.5, nph);
        Vertex {
            position: point(npv - 1, d),
            normal: normal(d),
            uv: DVec2::new(wedge_u(j, nph), 1.0),
        }
    });
    if let Some(lower) = lower {
        b.strip(Row::Ring(lower), Row::Pole(apex), nph);
    }
    Ok(b.mesh)
}

/// The lab's torus (course II.7.2: a rotational sweep of a circle) around the `y` axis
/// through `center`, with `inner_radius` the radius of its inner equator (the hole) and
/// `outer_radius` that of its outer equator (`0 < inner < outer`): the tube radius is
/// `r = (outer - inner) / 2` and the centre line's radius `R = (inner + outer) / 2` (see the
/// module doc for GLUT's other convention). `n_major` points around the `y` axis (the lab's
/// NPH) and `n_minor` points around the tube (the lab's NPV), each at least 3. Vertex
/// `(j, k)` is `c + ((R + r cos ψ) cos θ, r sin ψ, -(R + r cos ψ) sin θ)` with
/// `θ = 2π j / n_major`, `ψ = 2π k / n_minor` (ψ = 0 on the outer equator), smooth normal
/// `(cos ψ cos θ, sin ψ, -cos ψ sin θ)` and uv `(j / n_major, k / n_minor)`.
///
/// # Errors
/// [`MeshError`] for a non-finite centre, radii not finite with `0 < inner < outer`, too few
/// points, or more than [`MAX_PRIMITIVE_VERTICES`] vertices.
pub fn torus(
    center: DVec3,
    inner_radius: f64,
    outer_radius: f64,
    n_major: u32,
    n_minor: u32,
) -> Result<Mesh, MeshError> {
    check_center("torus center", center)?;
    check_positive("torus inner radius", inner_radius)?;
    check_positive("torus outer radius", outer_radius)?;
    if outer_radius <= inner_radius {
        return Err(MeshError::InvalidParameter {
            what: "torus outer radius",
            requirement: "greater than the inner radius",
            value: outer_radius,
        });
    }
    check_points("torus n_major (NPH)", n_major, 3)?;
    check_points("torus n_minor (NPV)", n_minor, 3)?;
    let (big, small) = (
        (inner_radius + outer_radius) / 2.0,
        (outer_radius - inner_radius) / 2.0,
    );
    check_fits_f32("torus outer radius", center, outer_radius)?;
    check_budget(
        "torus",
        (u128::from(n_major) + 1) * (u128::from(n_minor) + 1),
    )?;
    let mut b = Builder::default();
    let mut lower = None;
    for k in 0..=n_minor {
        let psi = TAU * f64::from(k % n_minor) / f64::from(n_minor);
        let ring = b.row(n_major + 1, |j| {
            let d = around(j, n_major);
            let normal = psi.cos() * d + DVec3::new(0.0, psi.sin(), 0.0);
            Vertex {
                position: center + big * d + small * normal,
                normal,
                uv: DVec2::new(ring_u(j, n_major), f64::from(k) / f64::from(n_minor)),
            }
        });
        if let Some(lower) = lower {
            b.strip(Row::Ring(lower), Row::Ring(ring), n_major);
        }
        lower = Some(ring);
    }
    Ok(b.mesh)
}

/// Unit direction in the `xz` plane at angle `θ = 2π (j mod n) / n` from `+x` towards `-z`
/// (the index is reduced so that the seam's two copies are bit-identical).
fn around(j: u32, n: u32) -> DVec3 {
    around_at(f64::from(j % n), n)
}

/// Unit direction `(cos θ, 0, -sin θ)` at `θ = 2π s / n`.
fn around_at(s: f64, n: u32) -> DVec3 {
    let theta = TAU * s / f64::from(n);
    DVec3::new(theta.cos(), 0.0, -theta.sin())
}

/// `u` of the `j`-th of `n + 1` ring vertices (`j = n` is the seam copy at `u = 1`).
fn ring_u(j: u32, n: u32) -> f64 {
    f64::from(j) / f64::from(n)
}

/// `u` of the pole (or apex, or cap centre) vertex of wedge `j` of `n`: its middle.
fn wedge_u(j: u32, n: u32) -> f64 {
    (f64::from(j) + 0.5) / f64::from(n)
}

fn check_center(what: &'static str, c: DVec3) -> Result<(), MeshError> {
    match c.to_array().into_iter().find(|x| !x.is_finite()) {
        Some(value) => Err(MeshError::InvalidParameter {
            what,
            requirement: "finite",
            value,
        }),
        None => Ok(()),
    }
}

fn check_positive(what: &'static str, value: f64) -> Result<(), MeshError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(MeshError::InvalidParameter {
            what,
            requirement: "finite and positive",
            value,
        })
    }
}

fn check_points(what: &'static str, value: u32, minimum: u32) -> Result<(), MeshError> {
    if value >= minimum {
        Ok(())
    } else {
        Err(MeshError::TooFewDivisions {
            what,
            minimum,
            value,
        })
    }
}

/// Requires every coordinate of a primitive within `c ± extent` to be finite in `f32`.
fn check_fits_f32(what: &'static str, c: DVec3, extent: f64) -> Result<(), MeshError> {
    if c.abs().max_element() + extent < f64::from(f32::MAX) {
        Ok(())
    } else {
        Err(MeshError::InvalidParameter {
            what,
            requirement: "small enough for f32 coordinates",
            value: extent,
        })
    }
}

/// Refuses a primitive `what` of `count` vertices over [`MAX_PRIMITIVE_VERTICES`] or over the
/// host memory budget ([`check_mesh_memory`]).
fn check_budget(what: &'static str, count: u128) -> Result<(), MeshError> {
    if count > MAX_PRIMITIVE_VERTICES {
        return Err(MeshError::TooManyVertices {
            count,
            limit: MAX_PRIMITIVE_VERTICES,
        });
    }
    Ok(check_mesh_memory(what, count)?)
}

/// Host bytes of a mesh per vertex, as [`check_mesh_memory`] estimates it: the vertex's
/// position, normal and uv (32 bytes) and two triangles with their materials (2 x 16 bytes:
/// a grid has two triangles per vertex, every other mesh here fewer).
pub const MESH_BYTES_PER_VERTEX: u128 = 64;

/// Refuses a mesh `what` (`"sphere"`, `"heightfield"`) of `vertices` vertices whose
/// [`MESH_BYTES_PER_VERTEX`] estimate exceeds the host memory budget ([`crate::memory`]).
///
/// # Errors
/// [`MemoryError`] naming the mesh, its vertices and the bytes needed.
pub fn check_mesh_memory(what: &str, vertices: u128) -> Result<(), MemoryError> {
    memory::check(
        || format!("a {what} mesh of {vertices} vertices"),
        vertices * MESH_BYTES_PER_VERTEX,
    )
}

/// One vertex in `f64` before rounding.
struct Vertex {
    position: DVec3,
    normal: DVec3,
    uv: DVec2,
}

/// A row of vertices in a [`Builder`], by its first index: a `Ring` of `n + 1` vertices (the
/// last one the seam copy of the first, or simply the row's end on a cube face) or a `Pole` of
/// `n` coincident vertices, one per wedge.
#[derive(Clone, Copy)]
enum Row {
    Ring(u32),
    Pole(u32),
}

/// Assembles a primitive from rows of vertices joined by strips of quads or fans.
#[derive(Default)]
struct Builder {
    mesh: Mesh,
}

impl Builder {
    /// Pushes `count` vertices `vertex(0..count)`, rounded to `f32`; returns the first index.
    /// (Callers keep the count under [`MAX_PRIMITIVE_VERTICES`], so indices fit in `u32`.)
    fn row(&mut self, count: u32, vertex: impl Fn(u32) -> Vertex) -> u32 {
        let first = self.mesh.positions.len() as u32;
        for j in 0..count {
            let v = vertex(j);
            self.mesh.positions.push(v.position.as_vec3());
            self.mesh.normals.push(v.normal.as_vec3());
            self.mesh.uvs.push(v.uv.as_vec2());
        }
        first
    }

    /// Joins row `lower` to row `upper` with `n` quads (two triangles each) or, where one row is
    /// a pole, `n` fan triangles. With `u` increasing along a row and `v` from `lower` to
    /// `upper`, the triangles face the side `du x dv` points to.
    fn strip(&mut self, lower: Row, upper: Row, n: u32) {
        for j in 0..n {
            match (lower, upper) {
                (Row::Ring(a), Row::Ring(b)) => {
                    self.triangle([a + j, a + j + 1, b + j + 1]);
                    self.triangle([a + j, b + j + 1, b + j]);
                }
                (Row::Pole(p), Row::Ring(b)) => self.triangle([p + j, b + j + 1, b + j]),
                (Row::Ring(a), Row::Pole(p)) => self.triangle([a + j, a + j + 1, p + j]),
                (Row::Pole(_), Row::Pole(_)) => {}
            }
        }
    }

    fn triangle(&mut self, t: [u32; 3]) {
        self.mesh.triangles.push(t);
        self.mesh.materials.push(0);
    }

    /// A flat disc cap facing `side * y` (`side` = 1 or -1): a fan from `centre` (one copy per
    /// wedge) to the rim points `rim(0..=n)`, with uv `(u, 0)` at the centre and `(u, 1)` on
    /// the rim.
    fn cap(&mut self, centre: DVec3, n: u32, side: f64, rim: impl Fn(u32) -> DVec3) {
        let normal = DVec3::new(0.0, side, 0.0);
        let hub = Row::Pole(self.row(n, |j| Vertex {
            position: centre,
            normal,
            uv: DVec2::new(wedge_u(j, n), 0.0),
        }));
        let ring = Row::Ring(self.row(n + 1, |j| Vertex {
            position: rim(j),
            normal,
            uv: DVec2::new(ring_u(j, n), 1.0),
        }));
        // Seen from below (-y) the rim runs clockwise, so the bottom cap goes from the hub out.
        if side < 0.0 {
            self.strip(hub, ring, n);
        } else {
            self.strip(ring, hub, n);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;
    use std::f64::consts::{PI, TAU};

    use glam::{DMat4, DVec3, Vec2, Vec3};
    use proptest::prelude::*;

    use super::{
        cone, cube_topology, cylinder, sphere, subdivided_cube, torus, unit_cube, Mesh, MeshError,
    };
    use crate::transform::testing::{angle, unit3};

    /// A primitive with its parameters, so tests can compute what its mesh must be.
    #[derive(Clone, Debug)]
    enum Primitive {
        Cube {
            c: DVec3,
            w: f64,
            n: [u32; 3],
        },
        Sphere {
            c: DVec3,
            r: f64,
            npv: u32,
            nph: u32,
        },
        Cylinder {
            c: DVec3,
            r: f64,
            h: f64,
            npv: u32,
            nph: u32,
        },
        Cone {
            c: DVec3,
            r: f64,
            h: f64,
            npv: u32,
            nph: u32,
        },
        Torus {
            c: DVec3,
            inner: f64,
            outer: f64,
            major: u32,
            minor: u32,
        },
    }

    /// A point in [-2, 2]³, often exactly the origin (where rounding of sin(2π) would show).
    fn center() -> impl Strategy<Value = DVec3> {
        prop_oneof![
            Just(DVec3::ZERO),
            (-2.0..2.0, -2.0..2.0, -2.0..2.0).prop_map(|(x, y, z)| DVec3::new(x, y, z)),
        ]
    }

    fn primitive() -> impl Strategy<Value = Primitive> {
        let size = 0.2..5.0_f64;
        prop_oneof![
            (center(), size.clone(), 2..7_u32, 2..7_u32, 2..7_u32)
                .prop_map(|(c, w, x, y, z)| Primitive::Cube { c, w, n: [x, y, z] }),
            (center(), size.clone(), 3..24_u32, 3..24_u32)
                .prop_map(|(c, r, npv, nph)| Primitive::Sphere { c, r, npv, nph }),
            (center(), size.clone(), size.clone(), 2..8_u32, 3..24_u32)
                .prop_map(|(c, r, h, npv, nph)| Primitive::Cylinder { c, r, h, npv, nph }),
            (center(), size.clone(), size.clone(), 2..8_u32, 3..24_u32)
                .prop_map(|(c, r, h, npv, nph)| Primitive::Cone { c, r, h, npv, nph }),
            (center(), size.clone(), 0.1..3.0_f64, 3..24_u32, 3..24_u32).prop_map(
                |(c, inner, tube, major, minor)| {
                    Primitive::Torus {
                        c,
                        inner,
                        outer: inner + tube,
                        major,
                        minor,
                    }
                }
            ),
        ]
    }

    /// `sin(x) / x`: the ratio of a regular polygon's area to its circumcircle's
    /// (`x = 2π / n`).
    fn sinc(x: f64) -> f64 {
        x.sin() / x
    }

    impl Primitive {
        fn build(&self) -> Mesh {
            match *self {
                Primitive::Cube { c, w, n: [x, y, z] } => subdivided_cube(c, w, x, y, z),
                Primitive::Sphere { c, r, npv, nph } => sphere(c, r, npv, nph),
                Primitive::Cylinder { c, r, h, npv, nph } => cylinder(c, r, h, npv, nph),
                Primitive::Cone { c, r, h, npv, nph } => cone(c, r, h, npv, nph),
                Primitive::Torus {
                    c,
                    inner,
                    outer,
                    major,
                    minor,
                } => torus(c, inner, outer, major, minor),
            }
            .expect("valid parameters")
        }

        /// Volume of the smooth solid: w³, 4/3 π r³, π r² h, π r² h / 3, 2 π² R r².
        fn analytic_volume(&self) -> f64 {
            match *self {
                Primitive::Cube { w, .. } => w.powi(3),
                Primitive::Sphere { r, .. } => 4.0 / 3.0 * PI * r.powi(3),
                Primitive::Cylinder { r, h, .. } => PI * r * r * h,
                Primitive::Cone { r, h, .. } => PI * r * r * h / 3.0,
                Primitive::Torus { inner, outer, .. } => {
                    2.0 * PI * PI * (inner + outer) / 2.0 * ((outer - inner) / 2.0).powi(2)
                }
            }
        }

        /// Exact volume of the tessellated solid. Every side quad of these surfaces of
        /// revolution is a planar trapezoid, so the slice at height y within a wedge is the
        /// triangle (axis, ρ(y) e_j, ρ(y) e_j+1) and V = n sin(2π/n) ∬_P ρ dA over the
        /// meridian polygon P (n points around): for a polygon of area A with centroid at
        /// distance ρ̄, V = n sin(2π/n) A ρ̄.
        fn polyhedral_volume(&self) -> f64 {
            let around = |n: u32| sinc(TAU / f64::from(n));
            match *self {
                Primitive::Cube { w, .. } => w.powi(3),
                Primitive::Cylinder { nph, .. } | Primitive::Cone { nph, .. } => {
                    self.analytic_volume() * around(nph)
                }
                Primitive::Torus { major, minor, .. } => {
                    self.analytic_volume() * around(major) * around(minor)
                }
                Primitive::Sphere { r, npv, nph, .. } => {
                    // P = fan of triangles (0, v_i, v_i+1), v_i = r (cos φ_i, sin φ_i): area
                    // r² sin(π/k) / 2, centroid ρ = r (cos φ_i + cos φ_i+1) / 3.
                    let k = f64::from(npv - 1);
                    let phi = |i: f64| -PI / 2.0 + PI * i / k;
                    let integral: f64 = (0..npv - 1)
                        .map(f64::from)
                        .map(|i| {
                            r * r * (PI / k).sin() / 2.0 * r * (phi(i).cos() + phi(i + 1.0).cos())
                                / 3.0
                        })
                        .sum();
                    f64::from(nph) * (TAU / f64::from(nph)).sin() * integral
                }
            }
        }

        /// Bound on the relative volume lost by tessellation: `(Δ1² + Δ2²) / 3` for angular
        /// steps Δ (each sinc factor loses at most Δ²/6; the sphere's sum was checked to stay
        /// within 1.45 times `(Δθ² + Δφ²) / 6` for 2..60 steps).
        fn tessellation_error(&self) -> f64 {
            let step = |n: u32| TAU / f64::from(n);
            match *self {
                Primitive::Cube { .. } => 0.0,
                Primitive::Sphere { npv, nph, .. } => {
                    (step(nph).powi(2) + (PI / f64::from(npv - 1)).powi(2)) / 3.0
                }
                Primitive::Cylinder { nph, .. } | Primitive::Cone { nph, .. } => {
                    step(nph).powi(2) / 3.0
                }
                Primitive::Torus { major, minor, .. } => {
                    (step(major).powi(2) + step(minor).powi(2)) / 3.0
                }
            }
        }
    }

    /// The triangles with coincident positions welded: vertex ids by exact bit pattern
    /// (with -0.0 taken as 0.0).
    fn welded_triangles(mesh: &Mesh) -> Vec<[usize; 3]> {
        let mut ids = HashMap::new();
        let id: Vec<usize> = mesh
            .positions
            .iter()
            .map(|p| {
                let key = (*p + Vec3::ZERO).to_array().map(f32::to_bits);
                let next = ids.len();
                *ids.entry(key).or_insert(next)
            })
            .collect();
        mesh.triangles
            .iter()
            .map(|t| t.map(|i| id[i as usize]))
            .collect()
    }

    /// Every welded triangle has three distinct vertices and every directed edge appears
    /// exactly once with its reverse exactly once: each undirected edge is used by exactly two
    /// triangles, consistently oriented.
    fn check_closed(mesh: &Mesh) -> Result<(), TestCaseError> {
        let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
        for t in welded_triangles(mesh) {
            prop_assert!(
                t[0] != t[1] && t[1] != t[2] && t[2] != t[0],
                "degenerate triangle {t:?}"
            );
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            prop_assert_eq!(
                count,
                1,
                "directed edge ({}, {}) used {} times",
                a,
                b,
                count
            );
            prop_assert_eq!(
                edges.get(&(b, a)).copied(),
                Some(1),
                "edge ({}, {}) has no reverse",
                a,
                b
            );
        }
        Ok(())
    }

    /// Brute force: normalize(sum of unit face normals of the triangles containing `v`).
    fn averaged_normal(mesh: &Mesh, v: u32) -> DVec3 {
        (0..mesh.triangle_count())
            .filter(|&t| mesh.triangles[t].contains(&v))
            .map(|t| {
                let [a, b, c] = mesh.triangles[t].map(|i| mesh.positions[i as usize].as_dvec3());
                (b - a).cross(c - a).normalize_or_zero()
            })
            .sum::<DVec3>()
    }

    /// A mesh of random triangles over `points` (points in a box), sharing vertices.
    fn random_mesh() -> impl Strategy<Value = Mesh> {
        let point =
            (-1.0..1.0_f32, -1.0..1.0_f32, -1.0..1.0_f32).prop_map(|(x, y, z)| Vec3::new(x, y, z));
        prop::collection::vec(point, 3..12).prop_flat_map(|positions| {
            let n = positions.len() as u32;
            let triangle =
                (0..n, 0..n, 0..n).prop_filter("distinct", |(a, b, c)| a != b && b != c && c != a);
            prop::collection::vec(triangle, 1..20).prop_map(move |tris| {
                let triangles: Vec<[u32; 3]> =
                    tris.into_iter().map(|(a, b, c)| [a, b, c]).collect();
                Mesh {
                    positions: positions.clone(),
                    normals: vec![Vec3::ZERO; positions.len()],
                    uvs: vec![Vec2::ZERO; positions.len()],
                    materials: vec![0; triangles.len()],
                    triangles,
                }
            })
        })
    }

    /// A random affine map: a rotation, a per-axis scale (either sign, |s| in [0.25, 4]),
    /// another rotation (each about a random axis by a random angle), then a translation; so
    /// the scaling axes are not the mesh's.
    fn affine() -> impl Strategy<Value = DMat4> {
        let factor = (0.25..4.0_f64, any::<bool>()).prop_map(|(s, neg)| if neg { -s } else { s });
        let rotation = || (unit3(), angle()).prop_map(|(axis, a)| DMat4::from_axis_angle(axis, a));
        (
            rotation(),
            (factor.clone(), factor.clone(), factor),
            rotation(),
            center(),
        )
            .prop_map(|(r1, (x, y, z), r2, t)| {
                DMat4::from_translation(t) * r2 * DMat4::from_scale(DVec3::new(x, y, z)) * r1
            })
    }

    proptest! {
        #[test]
        fn primitives_are_closed_and_watertight(p in primitive()) {
            let mesh = p.build();
            prop_assert_eq!(mesh.validate(), Ok(()));
            check_closed(&mesh)?;
        }

        #[test]
        fn primitives_are_outward_facing(p in primitive()) {
            let mesh = p.build();
            let volume = mesh.signed_volume();
            let (exact, analytic) = (p.polyhedral_volume(), p.analytic_volume());
            prop_assert!(volume > 0.0, "signed volume {volume}");
            prop_assert!((volume - exact).abs() <= 1e-4 * exact, "volume {volume} vs polyhedron {exact}");
            let lost = (analytic - exact) / analytic;
            prop_assert!(lost >= -1e-12 && lost <= p.tessellation_error(),
                "polyhedron {exact} vs analytic {analytic}: relative loss {lost} > {}", p.tessellation_error());
        }

        #[test]
        fn primitive_normals_are_unit_and_agree_with_faces(p in primitive()) {
            let mesh = p.build();
            for (i, n) in mesh.normals.iter().enumerate() {
                prop_assert!((n.length() - 1.0).abs() < 1e-5, "normal {i} = {n}");
            }
            // Smooth normals lean less than 90° from their faces' (at most a division step of
            // 2π/3); flat faces (cube faces, the caps: the only horizontal triangles of the
            // cylinder and the cone) carry their face normal.
            let cube = matches!(p, Primitive::Cube { .. });
            let capped = matches!(p, Primitive::Cylinder { .. } | Primitive::Cone { .. });
            for (t, tri) in mesh.triangles.iter().enumerate() {
                let face = mesh.face_normal(t);
                let flat = cube || capped && face.y.abs() == 1.0;
                for &i in tri {
                    let n = mesh.normals[i as usize];
                    let least = if flat { 1.0 - 1e-6 } else { 0.0 };
                    prop_assert!(n.dot(face) > least, "triangle {t}: vertex normal {n} vs face {face}");
                }
            }
            for uv in &mesh.uvs {
                prop_assert!(uv.cmpge(Vec2::ZERO).all() && uv.cmple(Vec2::ONE).all(), "uv {uv}");
            }
        }

        #[test]
        fn vertex_normals_are_unit_and_average_face_normals(mesh in random_mesh()) {
            let normals = mesh.vertex_normals();
            prop_assert_eq!(normals.len(), mesh.positions.len());
            for (v, n) in normals.iter().enumerate() {
                let sum = averaged_normal(&mesh, v as u32);
                if sum.length() > 1e-3 {
                    prop_assert!((n.length() - 1.0).abs() < 1e-6, "vertex {v}: |n| = {}", n.length());
                    prop_assert!((n.as_dvec3() - sum.normalize()).length() < 1e-5, "vertex {v}: {n} vs {sum}");
                } else if sum == DVec3::ZERO {
                    prop_assert_eq!(*n, Vec3::ZERO);
                }
            }
            let mut computed = mesh.clone();
            computed.compute_vertex_normals();
            prop_assert_eq!(computed.normals, normals);
        }

        #[test]
        fn sphere_vertices_lie_on_the_sphere(
            c in center(), r in 0.1..10.0_f64, npv in 3..30_u32, nph in 3..30_u32,
        ) {
            let mesh = sphere(c, r, npv, nph).expect("valid sphere");
            prop_assert_eq!(mesh.positions.len() as u32, (npv - 2) * (nph + 1) + 2 * nph);
            prop_assert_eq!(mesh.triangle_count() as u32, 2 * (npv - 2) * nph);
            let tol = 1e-6 * (c.length() + r);
            for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
                let d = p.as_dvec3() - c;
                prop_assert!((d.length() - r).abs() <= tol, "|p - c| = {} != {r}", d.length());
                prop_assert!((d / r - n.as_dvec3()).length() <= tol / r + 1e-6, "normal {n} != (p - c) / r");
            }
        }

        #[test]
        fn transformed_keeps_normals_perpendicular_to_faces(m in affine(), n in (2..5_u32, 2..5_u32, 2..5_u32)) {
            // A flat-shaded cube: every vertex normal is its face's normal, so after the map
            // it must still be perpendicular to the (mapped) face, and point out of the solid.
            let cube = subdivided_cube(DVec3::ZERO, 1.0, n.0, n.1, n.2).expect("valid cube");
            let mapped = cube.transformed(m);
            prop_assert_eq!(mapped.validate(), Ok(()));
            for (t, tri) in mapped.triangles.iter().enumerate() {
                let face = mapped.face_normal(t);
                for &i in tri {
                    let normal = mapped.normals[i as usize];
                    prop_assert!((normal.dot(face) - 1.0).abs() < 1e-4, "triangle {t}: {normal} vs face {face}");
                }
            }
            let det = m.determinant();
            prop_assert!((mapped.signed_volume() - det.abs()).abs() < 1e-4 * det.abs(),
                "volume {} after a map of determinant {det}", mapped.signed_volume());
        }
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        let c = DVec3::ZERO;
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(
                matches!(
                    sphere(c, bad, 8, 8),
                    Err(MeshError::InvalidParameter { .. })
                ),
                "radius {bad}"
            );
            assert!(cylinder(c, bad, 1.0, 2, 8).is_err() && cylinder(c, 1.0, bad, 2, 8).is_err());
            assert!(cone(c, bad, 1.0, 2, 8).is_err() && cone(c, 1.0, bad, 2, 8).is_err());
            assert!(torus(c, bad, 2.0, 8, 8).is_err() && torus(c, 1.0, bad, 8, 8).is_err());
            assert!(subdivided_cube(c, bad, 2, 2, 2).is_err());
            let far = DVec3::new(0.0, bad, 0.0);
            if !bad.is_finite() {
                assert!(sphere(far, 1.0, 8, 8).is_err() && cylinder(far, 1.0, 1.0, 2, 8).is_err());
                assert!(cone(far, 1.0, 1.0, 2, 8).is_err() && torus(far, 1.0, 2.0, 8, 8).is_err());
                assert!(subdivided_cube(far, 1.0, 2, 2, 2).is_err());
            }
        }
        // Inner radius not below the outer one.
        assert!(torus(c, 2.0, 2.0, 8, 8).is_err() && torus(c, 3.0, 2.0, 8, 8).is_err());
        // Too few points.
        let few = |r: Result<Mesh, MeshError>| matches!(r, Err(MeshError::TooFewDivisions { .. }));
        assert!(few(sphere(c, 1.0, 2, 8)) && few(sphere(c, 1.0, 8, 2)));
        assert!(few(cylinder(c, 1.0, 1.0, 1, 8)) && few(cylinder(c, 1.0, 1.0, 2, 2)));
        assert!(few(cone(c, 1.0, 1.0, 1, 8)) && few(cone(c, 1.0, 1.0, 2, 2)));
        assert!(few(torus(c, 1.0, 2.0, 2, 8)) && few(torus(c, 1.0, 2.0, 8, 2)));
        assert!(few(subdivided_cube(c, 1.0, 1, 2, 2)) && few(subdivided_cube(c, 1.0, 2, 2, 0)));
        // Too many vertices, including counts that overflow u32 or u64 arithmetic.
        let many = |r: Result<Mesh, MeshError>| matches!(r, Err(MeshError::TooManyVertices { .. }));
        assert!(many(sphere(c, 1.0, u32::MAX, u32::MAX)) && many(torus(c, 1.0, 2.0, u32::MAX, 3)));
        assert!(
            many(cylinder(c, 1.0, 1.0, u32::MAX, u32::MAX)) && many(cone(c, 1.0, 1.0, 5000, 5000))
        );
        assert!(many(subdivided_cube(c, 1.0, u32::MAX, u32::MAX, u32::MAX)));
        // Coordinates beyond f32.
        assert!(sphere(c, 1e39, 8, 8).is_err() && sphere(DVec3::splat(4e38), 1.0, 8, 8).is_err());
    }

    #[test]
    fn cube_topology_has_8_vertices_and_6_faces() {
        let cube = cube_topology();
        assert_eq!(cube.vertices.len(), 8);
        assert_eq!(cube.faces.len(), 6);
        for v in cube.vertices {
            assert_eq!(
                v.abs(),
                DVec3::splat(0.5),
                "corner {v} of the cube [-0.5, 0.5]^3"
            );
        }
        let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
        for face in cube.faces {
            let p = face.map(|i| cube.vertices[i as usize]);
            let normal = (p[1] - p[0]).cross(p[3] - p[0]);
            let centroid = p.iter().sum::<DVec3>() / 4.0;
            // Planar, a unit square, counter-clockwise seen from outside.
            assert_eq!(normal.length(), 1.0);
            assert_eq!(normal, 2.0 * centroid, "face {face:?} must face outward");
            assert!(p.iter().all(|q| (*q - centroid).dot(normal) == 0.0));
            for k in 0..4 {
                *edges.entry((face[k], face[(k + 1) % 4])).or_default() += 1;
            }
        }
        // 12 edges, each used once in each direction: V - E + F = 8 - 12 + 6 = 2.
        assert_eq!(edges.len(), 24);
        assert!(edges
            .iter()
            .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1)));
        // The mesh stores 4 vertices per face for flat normals.
        let mesh = unit_cube();
        assert_eq!((mesh.positions.len(), mesh.triangle_count()), (24, 12));
        assert_eq!(
            mesh,
            subdivided_cube(DVec3::ZERO, 1.0, 2, 2, 2).expect("valid")
        );
        assert_eq!(welded_triangles(&mesh).iter().flatten().max(), Some(&7));
        assert!((mesh.signed_volume() - 1.0).abs() < 1e-12 && (mesh.area() - 6.0).abs() < 1e-12);
    }

    #[test]
    fn subdivided_cube_faces_are_grids_of_npx_minus_1_quads() {
        let mesh = subdivided_cube(DVec3::new(1.0, 2.0, 3.0), 2.0, 3, 4, 5).expect("valid");
        // (npx-1)(npy-1) quads on the two z faces, and likewise: 2 (2*3 + 3*4 + 4*2) quads.
        assert_eq!(mesh.triangle_count(), 2 * 2 * (2 * 3 + 3 * 4 + 4 * 2));
        assert_eq!(mesh.positions.len(), 2 * (3 * 4 + 4 * 5 + 5 * 3));
        let (lo, hi) = mesh
            .positions
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        assert_eq!(
            (lo, hi),
            (Vec3::new(0.0, 1.0, 2.0), Vec3::new(2.0, 3.0, 4.0))
        );
    }

    #[test]
    fn lab_primitives_have_the_stated_extents() {
        let c = DVec3::new(1.0, -2.0, 0.5);
        let bounds = |m: &Mesh| {
            m.positions
                .iter()
                .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), p| {
                    (lo.min(*p), hi.max(*p))
                })
        };
        let close = |a: Vec3, b: DVec3| (a.as_dvec3() - b).abs().max_element() < 1e-6;
        // Cylinder and cone: centre in the middle of the axis, axis along y.
        for m in [cylinder(c, 0.5, 3.0, 2, 16), cone(c, 0.5, 3.0, 2, 16)] {
            let (lo, hi) = bounds(&m.expect("valid"));
            assert!(
                close(lo, c - DVec3::new(0.5, 1.5, 0.5))
                    && close(hi, c + DVec3::new(0.5, 1.5, 0.5)),
                "{lo} {hi}"
            );
        }
        // Torus: inner and outer equators at 1 and 3, so the tube radius is 1.
        let (lo, hi) = bounds(&torus(c, 1.0, 3.0, 16, 8).expect("valid"));
        assert!(
            close(lo, c - DVec3::new(3.0, 1.0, 3.0)) && close(hi, c + DVec3::new(3.0, 1.0, 3.0)),
            "{lo} {hi}"
        );
        let ring = torus(c, 1.0, 3.0, 16, 8).expect("valid");
        let closest = ring
            .positions
            .iter()
            .map(|p| (p.as_dvec3() - c).length())
            .fold(f64::MAX, f64::min);
        assert!((closest - 1.0).abs() < 1e-6, "inner equator at {closest}");
        // The coarsest sphere is a bipyramid: two poles, one ring of NPH points.
        let bipyramid = sphere(c, 1.0, 3, 4).expect("valid");
        assert_eq!(
            welded_triangles(&bipyramid).iter().flatten().max(),
            Some(&5)
        );
        assert_eq!(bipyramid.triangle_count(), 8);
    }

    #[test]
    fn face_normal_is_zero_for_degenerate_or_missing_triangles() {
        let mut mesh = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(2.0, 0.0, 0.0)],
            triangles: vec![[0, 1, 2], [0, 1, 3], [0, 1, 9]],
            ..Mesh::default()
        };
        assert_eq!(mesh.face_normal(0), Vec3::Z);
        assert_eq!(mesh.face_normal(1), Vec3::ZERO, "collinear corners");
        assert_eq!(mesh.face_normal(2), Vec3::ZERO, "index out of range");
        assert_eq!(mesh.face_normal(3), Vec3::ZERO, "no such triangle");
        // Bad triangles contribute nothing; an unused vertex gets zero.
        mesh.compute_vertex_normals();
        assert_eq!(mesh.normals, vec![Vec3::Z, Vec3::Z, Vec3::Z, Vec3::ZERO]);
        assert!((mesh.area() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn validate_reports_each_defect() {
        let good = unit_cube();
        assert_eq!(good.validate(), Ok(()));
        let broken = |f: fn(&mut Mesh)| {
            let mut m = good.clone();
            f(&mut m);
            m.validate().expect_err("defect must be found")
        };
        assert!(matches!(
            broken(|m| {
                m.normals.pop();
            }),
            MeshError::AttributeCount {
                attribute: "normals",
                ..
            }
        ));
        assert!(matches!(
            broken(|m| {
                m.uvs.push(Vec2::ZERO);
            }),
            MeshError::AttributeCount {
                attribute: "uvs",
                ..
            }
        ));
        assert!(matches!(
            broken(|m| {
                m.materials.clear();
            }),
            MeshError::AttributeCount {
                attribute: "materials",
                ..
            }
        ));
        assert_eq!(
            broken(|m| m.positions[3].y = f32::NAN),
            MeshError::NonFinite {
                attribute: "position",
                index: 3
            }
        );
        assert_eq!(
            broken(|m| m.normals[5].x = f32::INFINITY),
            MeshError::NonFinite {
                attribute: "normal",
                index: 5
            }
        );
        assert_eq!(
            broken(|m| m.uvs[7].x = f32::NAN),
            MeshError::NonFinite {
                attribute: "uv",
                index: 7
            }
        );
        assert_eq!(
            broken(|m| m.triangles[2][1] = 24),
            MeshError::IndexOutOfRange {
                triangle: 2,
                vertex: 24,
                count: 24
            }
        );
    }

    #[test]
    fn append_offsets_indices_and_keeps_the_parts() {
        let mut mesh = unit_cube();
        let ball = sphere(DVec3::new(3.0, 0.0, 0.0), 1.0, 6, 8).expect("valid");
        mesh.append(&ball).expect("fits");
        assert_eq!(mesh.validate(), Ok(()));
        assert_eq!(mesh.positions.len(), 24 + ball.positions.len());
        assert_eq!(mesh.triangles[12], ball.triangles[0].map(|i| i + 24));
        assert!((mesh.signed_volume() - 1.0 - ball.signed_volume()).abs() < 1e-9);
        let mut empty = Mesh::default();
        empty.append(&ball).expect("fits");
        assert_eq!(empty, ball);
    }

    #[test]
    fn transformed_mirror_keeps_triangles_outward() {
        let ball = sphere(DVec3::ZERO, 1.0, 8, 12).expect("valid");
        let mirrored = ball.transformed(DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0)));
        assert!((mirrored.signed_volume() - ball.signed_volume()).abs() < 1e-6);
        for (p, n) in mirrored.positions.iter().zip(&mirrored.normals) {
            assert!(
                (*p - *n).length() < 1e-6,
                "normal {n} at {p} must stay radial and outward"
            );
        }
        // A singular map flattens the mesh without producing NaN.
        let flat = ball.transformed(DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0)));
        assert_eq!(flat.validate(), Ok(()));
    }
}
