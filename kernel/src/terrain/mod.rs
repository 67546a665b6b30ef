//! Fractal terrain (course II.2.5, III.4.4; the thesis' `MONTANIA_FRACTAL`) and its
//! simplification into a Delaunay triangulated irregular network.
//!
//! - [`HeightField`]: heights on a regular grid, sample `(i, j)` at
//!   `(x, y, z) = (i cell.x, height, j cell.y)` (y up, DESIGN §2); [`HeightField::to_mesh`].
//! - [`fractal_heightfield`]: the course's recursive construction (III.4.4) as midpoint
//!   displacement or diamond-square with a seed and a Hurst exponent, seeded by the
//!   specified [`SplitMix64`] generator, so a seed gives bit-identical heights everywhere.
//! - [`greedy_tin`]: Garland and Heckbert's greedy insertion into a Delaunay triangulation
//!   (spade) until the vertical error is at most `epsilon` or a vertex budget is reached.
//! - [`fractal_mountain`]: the thesis' fractal mountain (a bilinear base with random heights).
//!
//! Every mesh is counter-clockwise seen from above (`+y`), with vertex normals and uvs
//! `(i / (columns - 1), j / (rows - 1))`.

mod fractal;
mod rng;
mod tin;

use glam::{DVec2, DVec3, Vec2, Vec3};

use crate::memory::MemoryError;
use crate::mesh::{check_mesh_memory, Mesh};
use crate::surface::MAX_TESSELLATION_VERTICES;

pub use fractal::{fractal_heightfield, fractal_mountain, Subdivision, MAX_LEVELS};
pub use rng::SplitMix64;
pub use tin::{greedy_tin, tin_mesh, Tin};

/// Most samples a height field may have (`2^28`, 2 GiB of `f64` heights), so that grid
/// indices fit in `u32` and coordinates products in `i64`.
pub const MAX_GRID_SAMPLES: usize = 1 << 28;

/// What is wrong with a terrain's parameters.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TerrainError {
    /// A real parameter is out of its range.
    #[error("{what} must be {requirement}, got {value}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// A count (grid size, levels, divisions, vertices) is out of its range.
    #[error("{what} must be in {minimum}..={maximum}, got {value}")]
    InvalidCount {
        /// Which count.
        what: &'static str,
        /// Smallest accepted value.
        minimum: usize,
        /// Largest accepted value.
        maximum: usize,
        /// The value given.
        value: usize,
    },
    /// The terrain would not fit the host memory budget.
    #[error(transparent)]
    Memory(#[from] MemoryError),
    /// The heights do not fill the grid.
    #[error("a {columns} x {rows} grid needs {expected} heights, got {found}")]
    HeightCount {
        /// Samples along x.
        columns: usize,
        /// Samples along z.
        rows: usize,
        /// `columns * rows`.
        expected: usize,
        /// Heights given.
        found: usize,
    },
    /// A height is NaN or infinite.
    #[error("height {index} is not finite")]
    NonFiniteHeight {
        /// Index `j * columns + i`.
        index: usize,
    },
    /// A surface (the base of the fractal mountain) is invalid.
    #[error(transparent)]
    Surface(#[from] crate::surface::SurfaceError),
    /// A network is used with a height field of another size than the one it was built on.
    #[error("the network was built on a {expected_columns} x {expected_rows} grid, not {columns} x {rows}")]
    GridMismatch {
        /// Columns of the network's grid.
        expected_columns: usize,
        /// Rows of the network's grid.
        expected_rows: usize,
        /// Columns of the field given.
        columns: usize,
        /// Rows of the field given.
        rows: usize,
    },
    /// The triangulation library refused a point (cannot happen for grid points; kept so no
    /// error is swallowed).
    #[error("Delaunay insertion failed: {0}")]
    Triangulation(String),
}

/// Heights `h(i, j)` on a `columns x rows` grid (`i` along x, `j` along z), stored row by row
/// (`j * columns + i`), with grid step `cell` (x, z).
#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    columns: usize,
    rows: usize,
    heights: Vec<f64>,
    cell: DVec2,
}

/// `Err(InvalidParameter)` unless `value` is finite and positive.
fn positive(what: &'static str, value: f64) -> Result<(), TerrainError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(TerrainError::InvalidParameter {
            what,
            requirement: "positive and finite",
            value,
        })
    }
}

impl HeightField {
    /// A height field; `columns, rows >= 2`, at most [`MAX_GRID_SAMPLES`] samples, finite
    /// heights, positive finite cell sizes.
    ///
    /// # Errors
    /// [`TerrainError::InvalidCount`], [`TerrainError::HeightCount`],
    /// [`TerrainError::NonFiniteHeight`], [`TerrainError::InvalidParameter`].
    pub fn new(
        columns: usize,
        rows: usize,
        heights: Vec<f64>,
        cell: DVec2,
    ) -> Result<Self, TerrainError> {
        for (what, value) in [("columns", columns), ("rows", rows)] {
            if !(2..=MAX_GRID_SAMPLES / 2).contains(&value) {
                return Err(TerrainError::InvalidCount {
                    what,
                    minimum: 2,
                    maximum: MAX_GRID_SAMPLES / 2,
                    value,
                });
            }
        }
        let expected = columns.saturating_mul(rows);
        if expected > MAX_GRID_SAMPLES {
            return Err(TerrainError::InvalidCount {
                what: "samples",
                minimum: 4,
                maximum: MAX_GRID_SAMPLES,
                value: expected,
            });
        }
        if heights.len() != expected {
            return Err(TerrainError::HeightCount {
                columns,
                rows,
                expected,
                found: heights.len(),
            });
        }
        if let Some(index) = heights.iter().position(|h| !h.is_finite()) {
            return Err(TerrainError::NonFiniteHeight { index });
        }
        positive("cell width", cell.x)?;
        positive("cell depth", cell.y)?;
        Ok(Self {
            columns,
            rows,
            heights,
            cell,
        })
    }

    /// Samples along x.
    #[must_use]
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Samples along z.
    #[must_use]
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The heights, row by row (`j * columns + i`).
    #[must_use]
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }

    /// The grid step (x, z).
    #[must_use]
    pub fn cell(&self) -> DVec2 {
        self.cell
    }

    /// `h(i, j)`, `None` outside the grid.
    #[must_use]
    pub fn height(&self, i: usize, j: usize) -> Option<f64> {
        (i < self.columns && j < self.rows).then(|| self.heights[j * self.columns + i])
    }

    /// The world position of sample `(i, j)`: `(i cell.x, h(i, j), j cell.y)` (`i`, `j` in the
    /// grid).
    fn position(&self, i: usize, j: usize) -> DVec3 {
        DVec3::new(
            i as f64 * self.cell.x,
            self.heights[j * self.columns + i],
            j as f64 * self.cell.y,
        )
    }

    fn uv(&self, i: usize, j: usize) -> Vec2 {
        Vec2::new(
            i as f32 / (self.columns - 1) as f32,
            j as f32 / (self.rows - 1) as f32,
        )
    }

    /// The full grid as a mesh: one vertex per sample (index `j * columns + i`), two triangles
    /// per cell, counter-clockwise from above; normals `normalize(-dh/dx, 1, -dh/dz)` by central
    /// differences (one-sided at the border).
    ///
    /// # Errors
    /// [`TerrainError::InvalidCount`] if the grid has more vertices than a surface
    /// tessellation may ([`MAX_TESSELLATION_VERTICES`]: `2^26`, so levels up to 12 of
    /// [`fractal_heightfield`]), [`TerrainError::Memory`] over the host memory budget.
    pub fn to_mesh(&self) -> Result<Mesh, TerrainError> {
        let (c, r) = (self.columns, self.rows);
        check_grid_mesh(c, r)?;
        let h = |i: usize, j: usize| self.heights[j * c + i];
        let slope = |lo: f64, hi: f64, steps: usize, cell: f64| (hi - lo) / (steps as f64 * cell);
        let mut mesh = Mesh::default();
        for j in 0..r {
            for i in 0..c {
                let (i0, i1, j0, j1) = (
                    i.saturating_sub(1),
                    (i + 1).min(c - 1),
                    j.saturating_sub(1),
                    (j + 1).min(r - 1),
                );
                let dx = slope(h(i0, j), h(i1, j), i1 - i0, self.cell.x);
                let dz = slope(h(i, j0), h(i, j1), j1 - j0, self.cell.y);
                mesh.positions.push(self.position(i, j).as_vec3());
                mesh.normals
                    .push(DVec3::new(-dx, 1.0, -dz).normalize().as_vec3());
                mesh.uvs.push(self.uv(i, j));
            }
        }
        let index = |i: usize, j: usize| (j * c + i) as u32;
        for j in 0..r - 1 {
            for i in 0..c - 1 {
                let (a, b, cc, d) = (
                    index(i, j),
                    index(i + 1, j),
                    index(i + 1, j + 1),
                    index(i, j + 1),
                );
                mesh.triangles.push([a, cc, b]);
                mesh.triangles.push([a, d, cc]);
            }
        }
        mesh.materials = vec![0; mesh.triangles.len()];
        Ok(mesh)
    }
}

/// Refuses the full-grid mesh of `columns x rows` samples over [`MAX_TESSELLATION_VERTICES`]
/// or the host memory budget, before anything is allocated.
fn check_grid_mesh(columns: usize, rows: usize) -> Result<(), TerrainError> {
    let count = columns as u128 * rows as u128;
    if count > u128::from(MAX_TESSELLATION_VERTICES) {
        return Err(TerrainError::InvalidCount {
            what: "heightfield mesh vertices",
            minimum: 4,
            maximum: MAX_TESSELLATION_VERTICES as usize,
            value: usize::try_from(count).unwrap_or(usize::MAX),
        });
    }
    Ok(check_mesh_memory("heightfield", count)?)
}

/// A mesh from grid-indexed vertices and triangles counter-clockwise in the `(i, j)` plane
/// (which is clockwise seen from `+y`, so each is reversed); normals by
/// [`Mesh::compute_vertex_normals`].
fn grid_triangles_to_mesh(
    field: &HeightField,
    vertices: &[[u32; 2]],
    triangles: &[[u32; 3]],
) -> Mesh {
    let mut mesh = Mesh {
        positions: vertices
            .iter()
            .map(|&[i, j]| field.position(i as usize, j as usize).as_vec3())
            .collect(),
        normals: vec![Vec3::ZERO; vertices.len()],
        uvs: vertices
            .iter()
            .map(|&[i, j]| field.uv(i as usize, j as usize))
            .collect(),
        triangles: triangles.iter().map(|&[a, b, c]| [a, c, b]).collect(),
        materials: vec![0; triangles.len()],
    };
    mesh.compute_vertex_normals();
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heightfield_levels_13_is_over_the_tessellation_limit() {
        // 2^13 + 1 = 8193 samples a side: 67,125,249 vertices > 2^26 (issue 11 item 5). The
        // check needs the sizes only, so no 512 MiB of heights are allocated here.
        let e = check_grid_mesh(8193, 8193).unwrap_err();
        assert_eq!(
            e,
            TerrainError::InvalidCount {
                what: "heightfield mesh vertices",
                minimum: 4,
                maximum: 1 << 26,
                value: 67_125_249,
            }
        );
        assert_eq!(check_grid_mesh(4097, 4097), Ok(()));
    }
}
