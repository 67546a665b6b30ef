//! The course's recursive terrain (III.4.4) and the thesis' fractal mountain.

use glam::{DVec2, DVec3};

use super::rng::{exp2_neg, SplitMix64};
use super::{positive, HeightField, TerrainError};
use crate::mesh::Mesh;
use crate::surface::{tessellate, BilinearSurface};

/// Most subdivision levels: `2^13 + 1 = 8193` samples a side (512 MiB of heights).
pub const MAX_LEVELS: u32 = 13;

/// How the heights of the new points of a subdivision level are predicted before the random
/// displacement is added.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Subdivision {
    /// The course's construction (III.4.4): each square gets five new points, its centre
    /// (mean of its four corners) and its four edge midpoints (mean of the edge's two ends).
    /// Neighbouring squares share their edge midpoints, so there are no cracks.
    MidpointDisplacement,
    /// Diamond-square (Fournier, Fussell and Carpenter 1982; Miller 1986): centres as above,
    /// then each edge midpoint is the mean of its up to four neighbours at the level's half
    /// step (the two edge ends and the centres of the squares on either side).
    DiamondSquare,
}

/// Checks a value against an inclusive range, as a count.
fn count_in(
    what: &'static str,
    value: usize,
    minimum: usize,
    maximum: usize,
) -> Result<(), TerrainError> {
    if (minimum..=maximum).contains(&value) {
        Ok(())
    } else {
        Err(TerrainError::InvalidCount {
            what,
            minimum,
            maximum,
            value,
        })
    }
}

/// The course's recursive fractal terrain (III.4.4, II.2.5): a square grid of
/// `(2^levels + 1)^2` samples over the rectangle `size` (x, z). The four corners get random
/// heights `amplitude * U`, `U` uniform in `[-1, 1)`; then each level `l = 1 ..= levels` splits
/// every square into four, and each new point gets the predicted height of `method` plus
/// `amplitude * r^l * U`, with the roughness factor `r = 2^(-hurst)` (the random displacement
/// shrinks by `r` per level; `hurst` in `[0, 1]`, 1 smooth, 0 rough, fractal dimension
/// `3 - hurst`).
///
/// Random numbers come from [`SplitMix64`] seeded with `seed`, drawn in a fixed order: the four
/// corners `(0,0), (n,0), (0,n), (n,n)`, then per level first all square centres and then all
/// edge midpoints, each in row-major order (`j` outer, `i` inner). Only `+ - * /` of `f64`
/// are used (`r` by [`exp2_neg`]), so a seed gives bit-identical heights on every platform.
///
/// # Errors
/// [`TerrainError::InvalidCount`] for `levels` outside `1 ..= MAX_LEVELS`,
/// [`TerrainError::InvalidParameter`] for a non-finite or negative `amplitude`, `hurst`
/// outside `[0, 1]`, or a non-positive `size`.
pub fn fractal_heightfield(
    levels: u32,
    size: DVec2,
    amplitude: f64,
    hurst: f64,
    seed: u64,
    method: Subdivision,
) -> Result<HeightField, TerrainError> {
    count_in("levels", levels as usize, 1, MAX_LEVELS as usize)?;
    if !(amplitude >= 0.0 && amplitude.is_finite()) {
        return Err(TerrainError::InvalidParameter {
            what: "amplitude",
            requirement: "finite and >= 0",
            value: amplitude,
        });
    }
    if !(0.0..=1.0).contains(&hurst) {
        return Err(TerrainError::InvalidParameter {
            what: "hurst",
            requirement: "in [0, 1]",
            value: hurst,
        });
    }
    positive("terrain width", size.x)?;
    positive("terrain depth", size.y)?;
    let n = 1usize << levels;
    let side = n + 1;
    // At most (2^13 + 1)^2 samples (MAX_LEVELS): no overflow.
    crate::memory::check(
        || format!("a terrain height field of {side}x{side} samples"),
        crate::memory::bytes_of::<f64>((side * side) as u128),
    )?;
    let mut h = vec![0.0; side * side];
    let mut rng = SplitMix64::new(seed);
    for (i, j) in [(0, 0), (n, 0), (0, n), (n, n)] {
        h[j * side + i] = amplitude * rng.next_signed();
    }
    let roughness = exp2_neg(hurst);
    let mut sigma = amplitude;
    let mut step = n;
    while step > 1 {
        let half = step / 2;
        sigma *= roughness;
        // Square centres: mean of the four corners.
        for j in (half..n).step_by(step) {
            for i in (half..n).step_by(step) {
                let corners = h[(j - half) * side + i - half]
                    + h[(j - half) * side + i + half]
                    + h[(j + half) * side + i - half]
                    + h[(j + half) * side + i + half];
                h[j * side + i] = corners / 4.0 + sigma * rng.next_signed();
            }
        }
        // Edge midpoints: points of the half grid with exactly one odd coordinate.
        for j in (0..=n).step_by(half) {
            let odd_row = (j / half) % 2 == 1;
            let first = if odd_row { 0 } else { half };
            for i in (first..=n).step_by(step) {
                let predicted = match method {
                    Subdivision::MidpointDisplacement => {
                        if odd_row {
                            (h[(j - half) * side + i] + h[(j + half) * side + i]) / 2.0
                        } else {
                            (h[j * side + i - half] + h[j * side + i + half]) / 2.0
                        }
                    }
                    Subdivision::DiamondSquare => {
                        let mut sum = 0.0;
                        let mut count = 0.0;
                        let neighbours = [
                            (i.checked_sub(half), Some(j)),
                            (Some(i + half).filter(|&x| x <= n), Some(j)),
                            (Some(i), j.checked_sub(half)),
                            (Some(i), Some(j + half).filter(|&y| y <= n)),
                        ];
                        for (x, y) in neighbours {
                            if let (Some(x), Some(y)) = (x, y) {
                                sum += h[y * side + x];
                                count += 1.0;
                            }
                        }
                        sum / count
                    }
                };
                h[j * side + i] = predicted + sigma * rng.next_signed();
            }
        }
        step = half;
    }
    HeightField::new(side, side, h, size / n as f64)
}

/// The thesis' fractal mountain (`MONTANIA_FRACTAL`, Appendix A: "a mountain-like surface
/// created from a bilinear surface and changing the height in a random manner"; the exact
/// randomisation is not given, this is our reading): the bilinear surface of the corners
/// `p00, p10, p01, p11` ([`BilinearSurface`]) tessellated into `divisions_u x divisions_v`
/// cells ([`tessellate`], same vertex layout and winding), each vertex raised along `+y` by
/// `max_height * f(u, v)`, where `f` is a midpoint-displacement field
/// ([`fractal_heightfield`], `levels = ceil(log2(max(divisions)))`, the given `hurst` and
/// `seed`) rescaled to `[0, 1]` and sampled bilinearly at the vertex's `(u, v)`. Normals by
/// [`Mesh::compute_vertex_normals`].
///
/// # Errors
/// [`TerrainError::InvalidCount`] for divisions outside `1 ..= 2^MAX_LEVELS`,
/// [`TerrainError::InvalidParameter`] for a negative or non-finite `max_height` or `hurst`
/// outside `[0, 1]`, [`TerrainError::Surface`] for non-finite corners or too many vertices.
pub fn fractal_mountain(
    corners: [DVec3; 4],
    divisions_u: u32,
    divisions_v: u32,
    max_height: f64,
    hurst: f64,
    seed: u64,
) -> Result<Mesh, TerrainError> {
    let maximum = 1usize << MAX_LEVELS;
    count_in("divisions_u", divisions_u as usize, 1, maximum)?;
    count_in("divisions_v", divisions_v as usize, 1, maximum)?;
    if !(max_height >= 0.0 && max_height.is_finite()) {
        return Err(TerrainError::InvalidParameter {
            what: "max_height",
            requirement: "finite and >= 0",
            value: max_height,
        });
    }
    let [p00, p10, p01, p11] = corners;
    let mut mesh = tessellate(
        &BilinearSurface::new(p00, p10, p01, p11)?,
        divisions_u,
        divisions_v,
    )?;
    let levels = divisions_u
        .max(divisions_v)
        .next_power_of_two()
        .trailing_zeros()
        .max(1);
    let field = fractal_heightfield(
        levels,
        DVec2::ONE,
        1.0,
        hurst,
        seed,
        Subdivision::MidpointDisplacement,
    )?;
    let (lo, hi) = field
        .heights()
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| {
            (lo.min(h), hi.max(h))
        });
    let range = if hi > lo { hi - lo } else { 1.0 };
    let n = (field.columns() - 1) as f64;
    let sample = |x: f64, y: f64| field.height(x as usize, y as usize).unwrap_or(lo);
    for (p, uv) in mesh.positions.iter_mut().zip(&mesh.uvs) {
        let (x, y) = (f64::from(uv.x) * n, f64::from(uv.y) * n);
        let (x0, y0) = (x.floor().min(n - 1.0), y.floor().min(n - 1.0));
        let (fx, fy) = (x - x0, y - y0);
        let h = (sample(x0, y0) * (1.0 - fx) + sample(x0 + 1.0, y0) * fx) * (1.0 - fy)
            + (sample(x0, y0 + 1.0) * (1.0 - fx) + sample(x0 + 1.0, y0 + 1.0) * fx) * fy;
        p.y += (max_height * (h - lo) / range) as f32;
    }
    mesh.compute_vertex_normals();
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// FNV-1a over the heights' bits: a fingerprint of a whole field.
    fn fingerprint(field: &HeightField) -> u64 {
        field.heights().iter().fold(0xcbf2_9ce4_8422_2325, |h, x| {
            (h ^ x.to_bits()).wrapping_mul(0x100_0000_01b3)
        })
    }

    #[test]
    fn fractal_terrain_is_pinned_for_a_seed() {
        // Pinned bit patterns: any change of generator, draw order or arithmetic shows here,
        // and the same numbers must come out on every platform.
        let md = fractal_heightfield(
            4,
            DVec2::ONE,
            10.0,
            0.7,
            42,
            Subdivision::MidpointDisplacement,
        )
        .unwrap();
        let ds =
            fractal_heightfield(4, DVec2::ONE, 10.0, 0.7, 42, Subdivision::DiamondSquare).unwrap();
        assert_eq!(
            md.heights()[0].to_bits(),
            (10.0 * SplitMix64::new(42).next_signed()).to_bits()
        );
        assert_eq!((fingerprint(&md), fingerprint(&ds)), (PINNED_MD, PINNED_DS));
    }

    const PINNED_MD: u64 = 0xa043_8eb8_0570_dcc8;
    const PINNED_DS: u64 = 0x0fed_b369_4672_4b3a;

    #[test]
    fn course_construction_example() {
        // One level: corners from the generator, the centre is their mean plus the displacement.
        let f = fractal_heightfield(
            1,
            DVec2::new(4.0, 2.0),
            1.0,
            1.0,
            5,
            Subdivision::MidpointDisplacement,
        )
        .unwrap();
        let mut r = SplitMix64::new(5);
        let c: Vec<f64> = (0..4).map(|_| r.next_signed()).collect();
        let centre = (c[0] + c[1] + c[2] + c[3]) / 4.0 + 0.5 * r.next_signed();
        assert_eq!(f.height(1, 1), Some(centre));
        let first_edge = (c[0] + c[1]) / 2.0 + 0.5 * r.next_signed();
        assert_eq!(f.height(1, 0), Some(first_edge));
        assert_eq!(f.cell(), DVec2::new(2.0, 1.0));
    }

    #[test]
    fn rejects_bad_parameters() {
        let ok = |l, a, h| {
            fractal_heightfield(l, DVec2::ONE, a, h, 0, Subdivision::DiamondSquare).is_ok()
        };
        assert!(!ok(0, 1.0, 0.5) && !ok(MAX_LEVELS + 1, 1.0, 0.5));
        assert!(
            !ok(3, f64::NAN, 0.5) && !ok(3, -1.0, 0.5) && !ok(3, 1.0, 1.5) && !ok(3, 1.0, f64::NAN)
        );
        assert!(fractal_heightfield(
            3,
            DVec2::new(0.0, 1.0),
            1.0,
            0.5,
            0,
            Subdivision::DiamondSquare
        )
        .is_err());
        let corners = [DVec3::ZERO, DVec3::X, DVec3::Z, DVec3::new(1.0, 0.0, 1.0)];
        assert!(fractal_mountain(corners, 0, 4, 1.0, 0.5, 1).is_err());
        assert!(fractal_mountain(corners, 4, 4, f64::INFINITY, 0.5, 1).is_err());
        assert!(fractal_mountain([DVec3::NAN; 4], 4, 4, 1.0, 0.5, 1).is_err());
    }

    #[test]
    fn thesis_mountain_is_a_displaced_bilinear_grid() {
        // Corners counter-clockwise seen from above: p00, p10 along +x... with t along -z.
        let corners = [
            DVec3::new(0.0, 0.0, 10.0),
            DVec3::new(10.0, 0.0, 10.0),
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(10.0, 0.0, 0.0),
        ];
        let mesh = fractal_mountain(corners, 30, 20, 5.0, 0.8, 3).unwrap();
        mesh.validate().unwrap();
        assert_eq!(mesh.positions.len(), 31 * 21);
        let ys: Vec<f32> = mesh.positions.iter().map(|p| p.y).collect();
        assert!(ys.iter().all(|&y| (0.0..=5.0 + 1e-5).contains(&y)));
        assert!(ys.iter().any(|&y| y > 4.0) && ys.iter().any(|&y| y < 1.0));
        assert!(mesh.normals.iter().all(|n| n.y > 0.0), "normals face up");
    }

    /// Extents from tiny to huge, each side on its own (non-square cells).
    fn extent() -> impl Strategy<Value = DVec2> {
        let side = prop_oneof![1e-3..1.0f64, 1.0..1e3f64, 1e3..1e7f64];
        (side.clone(), side).prop_map(|(x, z)| DVec2::new(x, z))
    }

    /// Amplitudes from tiny to huge (heights are signed: `amplitude * U`, `U` in `[-1, 1)`).
    fn amplitude() -> impl Strategy<Value = f64> {
        prop_oneof![1e-3..1.0f64, 1.0..1e3f64, 1e3..1e9f64]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn same_seed_same_terrain(seed: u64, hurst in 0.0..=1.0f64, levels in 1u32..6, ds: bool, size in extent(), amplitude in amplitude()) {
            let method = if ds { Subdivision::DiamondSquare } else { Subdivision::MidpointDisplacement };
            let a = fractal_heightfield(levels, size, amplitude, hurst, seed, method).unwrap();
            let b = fractal_heightfield(levels, size, amplitude, hurst, seed, method).unwrap();
            prop_assert_eq!(fingerprint(&a), fingerprint(&b));
            let c = fractal_heightfield(levels, size, amplitude, hurst, seed ^ 1, method).unwrap();
            prop_assert_ne!(fingerprint(&a), fingerprint(&c));
        }

        #[test]
        fn displacement_is_bounded_by_the_geometric_series(seed: u64, hurst in 0.0..=1.0f64, levels in 1u32..6, size in extent(), amplitude in amplitude()) {
            // |h| <= amplitude * sum_(l=0..levels) r^l: each new point is a mean of bounded
            // values plus a displacement bounded by amplitude r^l.
            let f = fractal_heightfield(levels, size, amplitude, hurst, seed, Subdivision::DiamondSquare).unwrap();
            let r = 2f64.powf(-hurst);
            let bound: f64 = (0..=levels).map(|l| amplitude * r.powi(l as i32)).sum();
            prop_assert!(f.heights().iter().all(|h| h.abs() <= bound * (1.0 + 1e-12)));
        }

        #[test]
        fn heightfield_mesh_stands_on_the_grid(seed: u64, levels in 1u32..6, size in extent(), amplitude in amplitude()) {
            // Sample (i, j) at (i size.x / n, h, j size.z / n), n = 2^levels; every triangle
            // counter-clockwise from above, every normal pointing up.
            let f = fractal_heightfield(levels, size, amplitude, 0.5, seed, Subdivision::MidpointDisplacement).unwrap();
            let n = 1usize << levels;
            prop_assert_eq!(f.cell(), size / n as f64);
            let mesh = f.to_mesh().unwrap();
            mesh.validate().unwrap();
            for j in 0..=n {
                for i in 0..=n {
                    let p = mesh.positions[j * (n + 1) + i].as_dvec3();
                    let expected = DVec3::new(
                        i as f64 * size.x / n as f64,
                        f.height(i, j).unwrap(),
                        j as f64 * size.y / n as f64,
                    );
                    prop_assert!((p - expected).abs().max_element() <= 1e-6 * expected.abs().max_element().max(1e-30), "{p} vs {expected}");
                }
            }
            prop_assert!(mesh.normals.iter().all(|v| v.y > 0.0));
            for t in &mesh.triangles {
                let [a, b, c] = t.map(|v| mesh.positions[v as usize].as_dvec3());
                prop_assert!((b - a).cross(c - a).y > 0.0, "counter-clockwise from above");
            }
        }
    }
}
