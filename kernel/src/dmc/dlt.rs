//! The projection matrix (paper §6, eqs. 4-5): the 3x4 matrix `H` (here `P`) with
//! `k (u, v, 1)^T = P (x, y, z, 1)^T` from 3D-2D control points by the direct linear
//! transformation, solved by SVD (the paper cites Numerical Recipes; we use `nalgebra`'s SVD in
//! f64), with Hartley's normalisation.
//!
//! Eq. 5 is garbled in the extracted text; it is the standard DLT system (Hartley and
//! Zisserman, *Multiple View Geometry*, 2nd ed., §7.1): eliminating `k` from eq. 4 gives, per
//! control point `(x, y, z) -> (u, v)` and with `X = (x, y, z, 1)`,
//!
//! ```text
//! [ X^T   0^T  -u X^T ]  (p1)
//! [ 0^T   X^T  -v X^T ]  (p2) = 0,      p_i the rows of P (12 unknowns, defined up to scale),
//!                        (p3)
//! ```
//!
//! so `2n` equations `A p = 0`; `p` is the right singular vector of `A` for its smallest
//! singular value (the least-squares solution with `|p| = 1`).
//!
//! Normalisation (Hartley 1997, "In defense of the eight-point algorithm"; H&Z §4.4.4): image
//! points are translated to their centroid and scaled to mean distance `sqrt 2`, world points to
//! mean distance `sqrt 3`, by similarities `T` and `U`; the DLT of the normalised points gives
//! `P~` and `P = T^-1 P~ U`. Without it the columns of `A` differ in scale by `u x ~ 10^4`, and
//! the smallest singular vector is swamped by rounding; [`Dlt::condition`] measures the
//! condition number `sigma_1 / sigma_11` of `A` that the normalisation improves.
//!
//! Coplanar control points (a planar code) make the DLT degenerate. The issue says two
//! singular values vanish; the algebra says four: if every `X` satisfies `pi . X = 0`, then
//! `P + w pi^T` reproduces every equation for any `w` in R^3, so the null space of `A` holds
//! the true `P` and three more directions, whatever the image noise. We detect it as
//! `sigma_10 / sigma_1 < COPLANAR_TOLERANCE` on the normalised system and then estimate a
//! 3x3 homography between the plane and the image instead (same DLT with `z` dropped, 9
//! unknowns), returned as the 3x4 `P = G M` where `M` maps world points to plane coordinates.

use glam::{DMat3, DVec2, DVec3};
use nalgebra::{DMatrix, SVD};

use super::DmcError;

/// `sigma_10 / sigma_1` below which the world points count as coplanar. Coplanar points give
/// exactly zero up to rounding (about `1e-16`); a sphere cap of arc/R 0.05 still gives ~1e-4.
pub const COPLANAR_TOLERANCE: f64 = 1e-8;

/// A 3x4 projection matrix, rows first.
pub type Matrix34 = [[f64; 4]; 3];

/// How [`estimate`] obtained its matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Method {
    /// Full 3x4 DLT.
    Dlt,
    /// Coplanar points: a plane-to-image homography (the 3x4 has rank-2 action on the plane).
    Homography,
}

/// An estimated projection and its diagnostics.
#[derive(Clone, Debug, PartialEq)]
pub struct Dlt {
    /// The matrix, scaled to unit Frobenius norm with the points in front (`P3 . X > 0`).
    pub p: Matrix34,
    /// Which method produced it.
    pub method: Method,
    /// Singular values of the normalised 12-column DLT system, descending.
    pub singular_values: Vec<f64>,
    /// RMS reprojection error of the control points, in pixels.
    pub rms: f64,
}

/// Projects `x` with `p`; `None` when it lies on the camera's principal plane.
#[must_use]
pub fn project(p: &Matrix34, x: DVec3) -> Option<DVec2> {
    let h = |r: &[f64; 4]| r[0] * x.x + r[1] * x.y + r[2] * x.z + r[3];
    let w = h(&p[2]);
    if w.abs() < 1e-300 || !w.is_finite() {
        return None;
    }
    Some(DVec2::new(h(&p[0]) / w, h(&p[1]) / w))
}

/// RMS distance between `image` and the projections of `world`; infinite when a point
/// cannot be projected.
#[must_use]
pub fn rms_error(p: &Matrix34, world: &[DVec3], image: &[DVec2]) -> f64 {
    rms_error_lines(p, world, image, &vec![None; world.len()])
}

/// [`rms_error`] where a point with `lines[i] = Some(direction)` counts only its distance
/// across `direction`.
#[must_use]
pub fn rms_error_lines(
    p: &Matrix34,
    world: &[DVec3],
    image: &[DVec2],
    lines: &[Option<DVec2>],
) -> f64 {
    if world.is_empty() {
        return 0.0;
    }
    let mut sum = 0.0;
    for ((x, u), line) in world.iter().zip(image).zip(lines) {
        let Some(q) = project(p, *x) else {
            return f64::INFINITY;
        };
        let d = q - *u;
        sum += match line {
            None => d.length_squared(),
            Some(dir) => d.dot(dir.perp().normalize_or_zero()).powi(2),
        };
    }
    (sum / world.len() as f64).sqrt()
}

/// Hartley's similarity for 2D points: centroid to the origin, mean distance `sqrt 2`.
fn normalise2(points: &[DVec2]) -> (DMat3, Vec<DVec2>) {
    let n = points.len() as f64;
    let c = points.iter().copied().sum::<DVec2>() / n;
    let mean = points.iter().map(|p| (*p - c).length()).sum::<f64>() / n;
    let k = if mean > 0.0 { 2f64.sqrt() / mean } else { 1.0 };
    let t = DMat3::from_cols(
        DVec3::new(k, 0.0, 0.0),
        DVec3::new(0.0, k, 0.0),
        DVec3::new(-k * c.x, -k * c.y, 1.0),
    );
    (t, points.iter().map(|p| (*p - c) * k).collect())
}

/// Hartley's similarity for 3D points: centroid to the origin, mean distance `sqrt 3`; returns
/// `(scale, centroid, normalised points)`, the map being `X -> scale (X - centroid)`.
fn normalise3(points: &[DVec3]) -> (f64, DVec3, Vec<DVec3>) {
    let n = points.len() as f64;
    let c = points.iter().copied().sum::<DVec3>() / n;
    let mean = points.iter().map(|p| (*p - c).length()).sum::<f64>() / n;
    let k = if mean > 0.0 { 3f64.sqrt() / mean } else { 1.0 };
    (k, c, points.iter().map(|p| (*p - c) * k).collect())
}

/// The DLT design matrix of eq. 5 (`2n x 12`).
#[must_use]
pub fn design_matrix(world: &[DVec3], image: &[DVec2]) -> DMatrix<f64> {
    design_matrix_lines(world, image, &vec![None; world.len()])
}

/// Rows of the linear system for `k` unknown columns of `P` (4 for the DLT, 3 for the
/// homography) from homogeneous world points `xh`: two per point (eq. 5), one per line
/// constraint `l . (P X) = 0` with `l` the image line through the point along `dir`.
fn rows_for(xh: &[Vec<f64>], image: &[DVec2], lines: &[Option<DVec2>]) -> DMatrix<f64> {
    let k = xh.first().map_or(4, Vec::len);
    let n_rows: usize = lines.iter().map(|l| if l.is_some() { 1 } else { 2 }).sum();
    let mut a = DMatrix::zeros(n_rows, 3 * k);
    let mut row = 0;
    for ((x, u), line) in xh.iter().zip(image).zip(lines) {
        match line {
            None => {
                for j in 0..k {
                    a[(row, j)] = x[j];
                    a[(row, 2 * k + j)] = -u.x * x[j];
                    a[(row + 1, k + j)] = x[j];
                    a[(row + 1, 2 * k + j)] = -u.y * x[j];
                }
                row += 2;
            }
            Some(dir) => {
                let nrm = dir.perp().normalize_or_zero();
                let l = [nrm.x, nrm.y, -nrm.dot(*u)];
                for (i, li) in l.iter().enumerate() {
                    for j in 0..k {
                        a[(row, i * k + j)] = li * x[j];
                    }
                }
                row += 1;
            }
        }
    }
    a
}

/// The design matrix with line constraints where `lines[i]` is `Some(direction)`.
#[must_use]
pub fn design_matrix_lines(
    world: &[DVec3],
    image: &[DVec2],
    lines: &[Option<DVec2>],
) -> DMatrix<f64> {
    let xh: Vec<Vec<f64>> = world.iter().map(|x| vec![x.x, x.y, x.z, 1.0]).collect();
    rows_for(&xh, image, lines)
}

/// Singular values (descending) and the right singular vector of the smallest one.
fn null_vector(a: DMatrix<f64>) -> Result<(Vec<f64>, Vec<f64>), DmcError> {
    let cols = a.ncols();
    let svd = SVD::try_new(a, false, true, 1e-15, 10_000)
        .ok_or_else(|| DmcError::Dlt("SVD did not converge".into()))?;
    let v_t = svd
        .v_t
        .ok_or_else(|| DmcError::Dlt("SVD returned no V".into()))?;
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let sigma: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
    let last = *order
        .last()
        .ok_or_else(|| DmcError::Dlt("empty system".into()))?;
    if sigma.len() < cols {
        return Err(DmcError::Dlt(format!(
            "{} equations for {cols} unknowns",
            sigma.len()
        )));
    }
    Ok((sigma, v_t.row(last).iter().copied().collect()))
}

/// Condition number `sigma_1 / sigma_11` of the DLT system for `world -> image`, with or
/// without Hartley's normalisation (the ratio that bounds the solution's sensitivity: the
/// smallest singular value belongs to the solution itself).
///
/// # Errors
/// Fewer than six points or an SVD failure.
pub fn condition(world: &[DVec3], image: &[DVec2], normalised: bool) -> Result<f64, DmcError> {
    check_counts(world.len(), image.len(), 6)?;
    let a = if normalised {
        let (_, img) = normalise2(image);
        let (_, _, w) = normalise3(world);
        design_matrix(&w, &img)
    } else {
        design_matrix(world, image)
    };
    let (sigma, _) = null_vector(a)?;
    Ok(sigma[0] / sigma[10])
}

fn check_counts(world: usize, image: usize, min: usize) -> Result<(), DmcError> {
    if world != image {
        return Err(DmcError::Dlt(format!(
            "{world} world points but {image} image points"
        )));
    }
    if world < min {
        return Err(DmcError::Dlt(format!(
            "{world} control points, at least {min} needed"
        )));
    }
    Ok(())
}

/// Scales `p` to unit Frobenius norm with `P3 . X > 0` at `x` (points in front).
fn canonical(mut p: Matrix34, x: DVec3) -> Matrix34 {
    let norm = p.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
    let w = p[2][0] * x.x + p[2][1] * x.y + p[2][2] * x.z + p[2][3];
    let k = if w < 0.0 { -1.0 / norm } else { 1.0 / norm };
    for v in p.iter_mut().flatten() {
        *v *= k;
    }
    p
}

/// Estimates `P` from control points (at least six): DLT with Hartley normalisation, or a
/// homography when the world points are coplanar (module docs).
///
/// # Errors
/// [`DmcError::Dlt`]: mismatched or too few points, non-finite input, SVD failure, or all
/// points collinear.
pub fn estimate(world: &[DVec3], image: &[DVec2]) -> Result<Dlt, DmcError> {
    estimate_lines(world, image, &vec![None; world.len()])
}

/// [`estimate`] where a point with `lines[i] = Some(direction)` is only known across
/// `direction` (a point of a solid bar): it gives the one equation `l . (P X) = 0`, `l` the
/// image line through it along `direction`. At least 11 equations are needed.
///
/// # Errors
/// Those of [`estimate`].
pub fn estimate_lines(
    world: &[DVec3],
    image: &[DVec2],
    lines: &[Option<DVec2>],
) -> Result<Dlt, DmcError> {
    check_counts(world.len(), image.len(), 6)?;
    check_counts(world.len(), lines.len(), 6)?;
    if world.iter().any(|x| !x.is_finite())
        || image.iter().any(|u| !u.is_finite())
        || lines
            .iter()
            .flatten()
            .any(|d| !d.is_finite() || d.length() == 0.0)
    {
        return Err(DmcError::Dlt("control point is not finite".into()));
    }
    let equations: usize = lines.iter().map(|l| if l.is_some() { 1 } else { 2 }).sum();
    if equations < 12 {
        return Err(DmcError::Dlt(format!(
            "{equations} equations from the control points, at least 12 needed"
        )));
    }
    let (t, img) = normalise2(image);
    let (k, c, w) = normalise3(world);
    let (sigma, v) = null_vector(design_matrix_lines(&w, &img, lines))?;
    let coplanar = sigma[9] < COPLANAR_TOLERANCE * sigma[0];
    let (p, method) = if coplanar {
        (
            homography_projection(world, &t, &img, lines)?,
            Method::Homography,
        )
    } else {
        // P = T^-1 P~ U with U = [k I, -k c; 0 1].
        let pn = DMatrix::from_row_slice(3, 4, &v);
        let u = DMatrix::from_row_slice(
            4,
            4,
            &[
                k,
                0.0,
                0.0,
                -k * c.x,
                0.0,
                k,
                0.0,
                -k * c.y,
                0.0,
                0.0,
                k,
                -k * c.z,
                0.0,
                0.0,
                0.0,
                1.0,
            ],
        );
        let ti = mat3_to_na(&t.inverse());
        let m = ti * pn * u;
        (
            std::array::from_fn(|r| std::array::from_fn(|j| m[(r, j)])),
            Method::Dlt,
        )
    };
    let p = canonical(p, c);
    Ok(Dlt {
        p,
        method,
        rms: rms_error_lines(&p, world, image, lines),
        singular_values: sigma,
    })
}

fn mat3_to_na(m: &DMat3) -> DMatrix<f64> {
    DMatrix::from_fn(3, 3, |r, j| m.col(j)[r])
}

/// The plane through `world` (least squares: the centroid and the two largest principal
/// directions), a homography from its coordinates to the image, and the 3x4 `P = G M`.
fn homography_projection(
    world: &[DVec3],
    t: &DMat3,
    img: &[DVec2],
    lines: &[Option<DVec2>],
) -> Result<Matrix34, DmcError> {
    let n = world.len() as f64;
    let c = world.iter().copied().sum::<DVec3>() / n;
    let mut cov = DMatrix::<f64>::zeros(3, 3);
    for x in world {
        let d = *x - c;
        let d = [d.x, d.y, d.z];
        for i in 0..3 {
            for j in 0..3 {
                cov[(i, j)] += d[i] * d[j];
            }
        }
    }
    let eig = cov.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let axis = |i: usize| {
        let col = eig.eigenvectors.column(order[i]);
        DVec3::new(col[0], col[1], col[2])
    };
    let (e1, e2) = (axis(0), axis(1));
    if eig.eigenvalues[order[1]] <= 1e-24 * eig.eigenvalues[order[0]].max(1e-300) {
        return Err(DmcError::Dlt("control points are collinear".into()));
    }
    let plane: Vec<DVec2> = world
        .iter()
        .map(|x| DVec2::new((*x - c).dot(e1), (*x - c).dot(e2)))
        .collect();
    let (s, plane_n) = normalise2(&plane);
    let xh: Vec<Vec<f64>> = plane_n.iter().map(|x| vec![x.x, x.y, 1.0]).collect();
    let a = rows_for(&xh, img, lines);
    let (sigma, h) = null_vector(a)?;
    if sigma[7] < 1e-12 * sigma[0] {
        return Err(DmcError::Dlt("homography is degenerate".into()));
    }
    // G = T^-1 G~ S maps plane coordinates to pixels; M maps X to (e1.(X-c), e2.(X-c), 1).
    let g = mat3_to_na(&t.inverse()) * DMatrix::from_row_slice(3, 3, &h) * mat3_to_na(&s);
    let m = DMatrix::from_row_slice(
        3,
        4,
        &[
            e1.x,
            e1.y,
            e1.z,
            -e1.dot(c),
            e2.x,
            e2.y,
            e2.z,
            -e2.dot(c),
            0.0,
            0.0,
            0.0,
            1.0,
        ],
    );
    let p = g * m;
    Ok(std::array::from_fn(|r| std::array::from_fn(|j| p[(r, j)])))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference_frame::look_at;
    use glam::DMat4;
    use proptest::prelude::*;

    /// A pinhole camera `K [R | t]` looking at the origin from `eye`, focal `f` pixels,
    /// principal point `(cx, cy)`, image y down.
    fn camera(eye: DVec3, f: f64, cx: f64, cy: f64) -> Matrix34 {
        let view: DMat4 = look_at(eye, DVec3::ZERO, DVec3::Y)
            .expect("camera")
            .matrix();
        // View space looks down -z with y up; pixels: u = cx + f x / -z, v = cy - f y / -z.
        let k = [[f, 0.0, -cx], [0.0, -f, -cy], [0.0, 0.0, -1.0]];
        std::array::from_fn(|r| {
            std::array::from_fn(|j| (0..3).map(|i| k[r][i] * view.col(j)[i]).sum())
        })
    }

    fn max_rel_diff(a: &Matrix34, b: &Matrix34) -> f64 {
        let norm = |m: &Matrix34| m.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
        let (na, nb) = (norm(a), norm(b));
        let dot: f64 = a
            .iter()
            .flatten()
            .zip(b.iter().flatten())
            .map(|(x, y)| x * y)
            .sum();
        let s = dot.signum() * na / nb;
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .map(|(x, y)| (x - s * y).abs() / na)
            .fold(0.0, f64::max)
    }

    fn eye() -> impl Strategy<Value = DVec3> {
        (0.3f64..1.2, -3.1f64..3.1, 20.0f64..80.0).prop_map(|(polar, az, d)| {
            DVec3::new(polar.sin() * az.cos(), polar.cos(), polar.sin() * az.sin()) * d
        })
    }

    fn cloud(seed: u64, n: usize, flat: f64) -> Vec<DVec3> {
        let mut rng = crate::terrain::SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                DVec3::new(
                    rng.next_signed(),
                    rng.next_signed(),
                    flat * rng.next_signed(),
                ) * 5.0
            })
            .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Exact correspondences from a random camera give that camera up to scale.
        #[test]
        fn exact_points_give_the_camera(
            e in eye(), f in 300.0f64..2000.0, cx in 200.0f64..500.0, cy in 150.0f64..400.0,
            seed in any::<u64>(), n in 6usize..40
        ) {
            let p = camera(e, f, cx, cy);
            let world = cloud(seed, n, 1.0);
            let image: Vec<DVec2> = world.iter().map(|x| project(&p, *x).expect("in front")).collect();
            let est = estimate(&world, &image).expect("dlt");
            prop_assert_eq!(est.method, Method::Dlt);
            let d = max_rel_diff(&est.p, &p);
            prop_assert!(d < 1e-7, "P differs by {d:e}");
            prop_assert!(est.rms < 1e-6, "rms {}", est.rms);
        }

        /// Coplanar points are detected (four vanishing singular values) and the homography
        /// reproduces every point.
        #[test]
        fn coplanar_points_use_a_homography(
            e in eye(), f in 300.0f64..2000.0, seed in any::<u64>(), n in 6usize..40
        ) {
            let p = camera(e, f, 320.0, 240.0);
            let world = cloud(seed, n, 0.0);
            let image: Vec<DVec2> = world.iter().map(|x| project(&p, *x).expect("in front")).collect();
            let est = estimate(&world, &image).expect("homography");
            prop_assert_eq!(est.method, Method::Homography);
            let s = &est.singular_values;
            prop_assert!(s[7] > 1e-6 * s[0], "only four may vanish: {s:?}");
            prop_assert!(s[8] < 1e-10 * s[0], "four vanish: {s:?}");
            prop_assert!(est.rms < 1e-6, "rms {}", est.rms);
        }
    }

    #[test]
    fn hartley_normalisation_improves_conditioning() {
        let p = camera(DVec3::new(20.0, 30.0, 40.0), 1200.0, 320.0, 240.0);
        let world = cloud(7, 15, 0.3);
        let image: Vec<DVec2> = world
            .iter()
            .map(|x| project(&p, *x).expect("in front"))
            .collect();
        let raw = condition(&world, &image, false).expect("raw");
        let norm = condition(&world, &image, true).expect("normalised");
        assert!(norm * 100.0 < raw, "normalised {norm:e}, raw {raw:e}");
        // And it matters: with 0.3 px noise the normalised estimate reprojects better.
        let mut rng = crate::terrain::SplitMix64::new(3);
        let noisy: Vec<DVec2> = image
            .iter()
            .map(|u| *u + DVec2::new(rng.next_signed(), rng.next_signed()) * 0.3)
            .collect();
        let est = estimate(&world, &noisy).expect("dlt");
        assert!(est.rms < 0.5, "{}", est.rms);
    }

    #[test]
    fn bad_input_is_an_error() {
        let w = cloud(1, 5, 1.0);
        let i = vec![DVec2::ZERO; 5];
        assert!(matches!(estimate(&w, &i), Err(DmcError::Dlt(_))));
        let w = cloud(1, 8, 1.0);
        assert!(matches!(estimate(&w, &i), Err(DmcError::Dlt(_))));
        let line: Vec<DVec3> = (0..8).map(|i| DVec3::X * f64::from(i)).collect();
        let img: Vec<DVec2> = (0..8).map(|i| DVec2::X * f64::from(i)).collect();
        assert!(estimate(&line, &img).is_err());
        let mut nan = cloud(2, 8, 1.0);
        nan[3].x = f64::NAN;
        assert!(estimate(&nan, &[DVec2::ZERO; 8]).is_err());
    }
}
