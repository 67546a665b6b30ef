//! Geometric transformations in homogeneous coordinates (course chapter IV).
//!
//! [`Transform2`] is a 2D homogeneous 3x3 matrix, [`Transform3`] a 3D homogeneous 4x4 matrix.
//! Each stores its matrix **and** its inverse; every constructor writes the inverse in closed form
//! (negated translation, reciprocal scale factors, transposed rotation, ...), never by a general
//! matrix inversion, and [`Transform3::then`] / `*` compose the inverses in reverse order.
//!
//! # Conventions
//!
//! - Column vectors, matrices act on the left: `p' = M p`. The course writes row vectors
//!   (`P' = P T`, translation in the last row), so every matrix here is the **transpose** of the
//!   course's matrix with the same name; the tests write the course's rows out literally and
//!   compare.
//! - `t2 * t1` applies `t1` first (course IV.4.5: `M' = Tn ... T2 T1 M`); `t1.then(t2)` is the
//!   same transformation, read in application order.
//! - Rotations are right-handed: a positive angle turns counterclockwise when one looks down the
//!   rotation axis towards the origin (from the positive side of the axis). So `rotation_z(π/2)`
//!   sends +x to +y, `rotation_x(π/2)` sends +y to +z, `rotation_y(π/2)` sends +z to +x, and the
//!   2D `rotation(π/2)` sends +x to +y. The course's printed matrices (IV.4.4) lost their minus
//!   signs in extraction; its linear formulas (`X' = X cos θ - Y sin θ`, `Y' = X sin θ + Y cos θ`
//!   for the plane and for z) fix this standard direction, which we use.
//! - Angles are radians.
//!
//! # Bad input
//!
//! Constructors that can be singular (a zero scale factor, a degenerate shear, a zero rotation
//! axis) return `Option` and give `None` for those cases and for non-finite parameters.
//! The always-invertible constructors (translations, rotations about coordinate axes, 3D shears)
//! never fail; non-finite parameters propagate into the matrix as NaN/inf, as in `glam`.

use std::ops::Mul;

use glam::{DMat2, DMat3, DMat4, DVec2, DVec3, DVec4};

/// A 2D affine transformation as a homogeneous 3x3 matrix together with its inverse
/// (course IV.4, "in the plane"). The matrix is the transpose of the course's row-vector matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform2 {
    matrix: DMat3,
    inverse: DMat3,
}

/// A 3D affine transformation as a homogeneous 4x4 matrix together with its inverse
/// (course IV.4, "in space"). The matrix is the transpose of the course's row-vector matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform3 {
    matrix: DMat4,
    inverse: DMat4,
}

/// The methods shared by [`Transform2`] and [`Transform3`]: identity, accessors, inverse and
/// composition (course IV.4.5).
macro_rules! shared_transform_api {
    ($transform:ident, $mat:ty) => {
        impl $transform {
            /// The identity transformation: matrix `I`, inverse `I`.
            pub const IDENTITY: Self = Self {
                matrix: <$mat>::IDENTITY,
                inverse: <$mat>::IDENTITY,
            };

            /// The identity transformation (same as [`Self::IDENTITY`]).
            #[must_use]
            pub const fn identity() -> Self {
                Self::IDENTITY
            }

            /// The homogeneous matrix `M` (column-vector form: `p' = M p`), the transpose of the
            /// course's row-vector matrix.
            #[must_use]
            pub const fn matrix(&self) -> $mat {
                self.matrix
            }

            /// The closed-form inverse matrix `M⁻¹` stored with `M`.
            #[must_use]
            pub const fn inverse_matrix(&self) -> $mat {
                self.inverse
            }

            /// The inverse transformation: swaps the matrix and its stored inverse (no
            /// arithmetic, so `t.inverse().inverse() == t` exactly).
            #[must_use]
            pub const fn inverse(&self) -> Self {
                Self {
                    matrix: self.inverse,
                    inverse: self.matrix,
                }
            }

            /// "Apply `self`, then `next`": the composite `next * self`, whose inverse is
            /// `self⁻¹ * next⁻¹` (course IV.4.5: `T = T2 T1` applies `T1` first).
            #[must_use]
            pub fn then(self, next: Self) -> Self {
                next * self
            }
        }

        impl Default for $transform {
            /// The identity transformation.
            fn default() -> Self {
                Self::IDENTITY
            }
        }

        impl Mul for $transform {
            type Output = Self;

            /// Matrix product with the matrix meaning: `(t2 * t1)` applies `t1` first; its
            /// inverse is `t1⁻¹ * t2⁻¹` (course IV.4.5).
            fn mul(self, rhs: Self) -> Self {
                Self {
                    matrix: self.matrix * rhs.matrix,
                    inverse: rhs.inverse * self.inverse,
                }
            }
        }
    };
}

shared_transform_api!(Transform2, DMat3);
shared_transform_api!(Transform3, DMat4);

/// `1 / e` when `e` is finite and its reciprocal is finite (so `e ≠ 0` and not subnormal).
fn reciprocal(e: f64) -> Option<f64> {
    let r = 1.0 / e;
    (e.is_finite() && r.is_finite()).then_some(r)
}

/// The unit vector along `v`, or `None` when `v` is zero or not finite. Scales by the largest
/// component first, so very short and very long (but finite) vectors still normalise.
pub(crate) fn unit(v: DVec3) -> Option<DVec3> {
    // `max_element` skips NaN, so finiteness is checked on the whole vector.
    let largest = v.abs().max_element();
    if !(largest > 0.0 && v.is_finite()) {
        return None;
    }
    let scaled = v / largest;
    Some(scaled / scaled.length())
}

impl Transform2 {
    /// The affine map `p ↦ L p + t` with the given closed-form inverse `p ↦ L⁻¹ p + t⁻¹`.
    fn affine(
        linear: DMat2,
        translation: DVec2,
        linear_inv: DMat2,
        translation_inv: DVec2,
    ) -> Self {
        let homogeneous = |l: DMat2, t: DVec2| {
            DMat3::from_cols(l.x_axis.extend(0.0), l.y_axis.extend(0.0), t.extend(1.0))
        };
        Self {
            matrix: homogeneous(linear, translation),
            inverse: homogeneous(linear_inv, translation_inv),
        }
    }

    /// The linear map `L` applied about `center`: `p ↦ C + L (p - C)`, i.e. translation to the
    /// origin, `L`, translation back (course IV.4.3.1 and IV.4.4.1, "relative to the object
    /// center"). Inverse `p ↦ C + L⁻¹ (p - C)`.
    fn about(center: DVec2, linear: DMat2, linear_inv: DMat2) -> Self {
        Self::affine(
            linear,
            center - linear * center,
            linear_inv,
            center - linear_inv * center,
        )
    }

    /// Translation by `t = (dx, dy)`: `x' = x + dx`, `y' = y + dy`; inverse: translation by `-t`
    /// (course IV.4.2.1).
    #[must_use]
    pub fn translation(t: DVec2) -> Self {
        Self::affine(DMat2::IDENTITY, t, DMat2::IDENTITY, -t)
    }

    /// Change of scale about the origin, `Eo(Ex, Ey)`: `x' = Ex x`, `y' = Ey y`; inverse
    /// `Eo(1/Ex, 1/Ey)` (course IV.4.3.1, case 1). `None` when a factor is zero (no inverse
    /// exists), not finite, or too small for its reciprocal to be finite.
    #[must_use]
    pub fn scaling(e: DVec2) -> Option<Self> {
        Self::scaling_about(DVec2::ZERO, e)
    }

    /// Change of scale about `center` C, `Ec(Ex, Ey)`: `x' = Ex (x - Cx) + Cx`,
    /// `y' = Ey (y - Cy) + Cy`; translation row of the course's matrix
    /// `(Cx (1 - Ex), Cy (1 - Ey))`; inverse: the same with `1/Ex, 1/Ey` (course IV.4.3.1, case 2).
    /// `None` under the same conditions as [`Self::scaling`].
    #[must_use]
    pub fn scaling_about(center: DVec2, e: DVec2) -> Option<Self> {
        let inv = DVec2::new(reciprocal(e.x)?, reciprocal(e.y)?);
        Some(Self::about(
            center,
            DMat2::from_diagonal(e),
            DMat2::from_diagonal(inv),
        ))
    }

    /// The 2x2 rotation by `angle` (counterclockwise): columns `(cos θ, sin θ)`,
    /// `(-sin θ, cos θ)`, and its inverse, the transpose.
    fn rotation_linear(angle: f64) -> (DMat2, DMat2) {
        let (s, c) = angle.sin_cos();
        let r = DMat2::from_cols(DVec2::new(c, s), DVec2::new(-s, c));
        (r, r.transpose())
    }

    /// Rotation about the origin by `angle` (radians, counterclockwise, +x towards +y),
    /// `Ro(θ)`: `x' = x cos θ - y sin θ`, `y' = x sin θ + y cos θ`; inverse `Ro(-θ)`, the
    /// transpose (course IV.4.4.1, case 1).
    #[must_use]
    pub fn rotation(angle: f64) -> Self {
        let (r, r_inv) = Self::rotation_linear(angle);
        Self::affine(r, DVec2::ZERO, r_inv, DVec2::ZERO)
    }

    /// Rotation about `center` C by `angle`, `Rc(θ)`:
    /// `x' = x cos θ - y sin θ + Cx (1 - cos θ) + Cy sin θ`,
    /// `y' = x sin θ + y cos θ + Cy (1 - cos θ) - Cx sin θ`; inverse `Rc(-θ)`
    /// (course IV.4.4.1, case 2).
    #[must_use]
    pub fn rotation_about(center: DVec2, angle: f64) -> Self {
        let (r, r_inv) = Self::rotation_linear(angle);
        Self::about(center, r, r_inv)
    }

    /// Shear `x' = x + shx y`, `y' = y + shy x` (linear part `[[1, shx], [shy, 1]]` in rows).
    /// Not in the course; the standard 2D shear (Foley et al., Computer Graphics, §5.2). Its
    /// determinant is `Δ = 1 - shx shy` and its inverse is `(1/Δ) [[1, -shx], [-shy, 1]]`.
    /// `None` when `Δ = 0` (the shear flattens the plane onto a line), when `1/Δ` is not finite
    /// or when a factor is not finite.
    #[must_use]
    pub fn shear(shx: f64, shy: f64) -> Option<Self> {
        if !(shx.is_finite() && shy.is_finite()) {
            return None;
        }
        let inv_det = reciprocal(1.0 - shx * shy)?;
        let linear = DMat2::from_cols(DVec2::new(1.0, shy), DVec2::new(shx, 1.0));
        let linear_inv = DMat2::from_cols(DVec2::new(1.0, -shy), DVec2::new(-shx, 1.0)) * inv_det;
        Some(Self::affine(linear, DVec2::ZERO, linear_inv, DVec2::ZERO))
    }

    /// Image of the point `p` (homogeneous `w = 1`): `M (p, 1)`. All transformations built here
    /// are affine, so `w` stays 1 and no division happens.
    #[must_use]
    pub fn apply_point(&self, p: DVec2) -> DVec2 {
        self.matrix.transform_point2(p)
    }

    /// Image of a homogeneous vector: `M p`. A point at infinity (`w = 0`, a direction,
    /// course IV.3.2) stays at infinity.
    #[must_use]
    pub fn apply_homogeneous(&self, p: DVec3) -> DVec3 {
        self.matrix * p
    }

    /// Image of the direction `v` (homogeneous `w = 0`): the linear part only, no translation.
    #[must_use]
    pub fn apply_vector(&self, v: DVec2) -> DVec2 {
        self.matrix.transform_vector2(v)
    }

    /// Image of the normal `n`: `(L⁻¹)ᵀ n`, with `L⁻¹` the linear part of the stored inverse,
    /// so that the image stays perpendicular to the images of the tangents. Not normalised.
    #[must_use]
    pub fn apply_normal(&self, n: DVec2) -> DVec2 {
        DMat2::from_mat3(self.inverse).transpose() * n
    }
}

impl Transform3 {
    /// The affine map `p ↦ L p + t` with the given closed-form inverse `p ↦ L⁻¹ p + t⁻¹`.
    fn affine(
        linear: DMat3,
        translation: DVec3,
        linear_inv: DMat3,
        translation_inv: DVec3,
    ) -> Self {
        Self {
            matrix: DMat4::from_mat3_translation(linear, translation),
            inverse: DMat4::from_mat3_translation(linear_inv, translation_inv),
        }
    }

    /// The linear map `L` applied about `center`: `p ↦ C + L (p - C)` (course IV.4.3.2 case 2,
    /// and the rotation about an axis through a point). Inverse `p ↦ C + L⁻¹ (p - C)`.
    fn about(center: DVec3, linear: DMat3, linear_inv: DMat3) -> Self {
        Self::affine(
            linear,
            center - linear * center,
            linear_inv,
            center - linear_inv * center,
        )
    }

    /// `p ↦ Q p + t` for an orthogonal `Q` (`Qᵀ Q = I`: rotations, reflections, changes of
    /// orthonormal frame), with the closed-form inverse `p ↦ Qᵀ p - Qᵀ t`. The caller guarantees
    /// that `Q` is orthogonal.
    pub(crate) fn orthogonal(q: DMat3, translation: DVec3) -> Self {
        let q_inv = q.transpose();
        Self::affine(q, translation, q_inv, -(q_inv * translation))
    }

    /// Translation by `t = (dx, dy, dz)`: `X' = X + dx`, `Y' = Y + dy`, `Z' = Z + dz`; inverse:
    /// translation by `-t` (course IV.4.2.2).
    #[must_use]
    pub fn translation(t: DVec3) -> Self {
        Self::affine(DMat3::IDENTITY, t, DMat3::IDENTITY, -t)
    }

    /// Change of scale about the origin, `Eo(Ex, Ey, Ez)`: `X' = Ex X`, `Y' = Ey Y`,
    /// `Z' = Ez Z`; inverse `Eo(1/Ex, 1/Ey, 1/Ez)` (course IV.4.3.2, case 1). `None` when a factor
    /// is zero (no inverse exists), not finite, or too small for its reciprocal to be finite.
    /// Negative factors are allowed (reflections).
    #[must_use]
    pub fn scaling(e: DVec3) -> Option<Self> {
        Self::scaling_about(DVec3::ZERO, e)
    }

    /// Change of scale about `center` C, `Ec(Ex, Ey, Ez)`: `X' = Ex (X - Cx) + Cx` and likewise
    /// for y and z; the course's translation row is `(Cx (1 - Ex), Cy (1 - Ey), Cz (1 - Ez))`;
    /// inverse: the same with the reciprocal factors (course IV.4.3.2, case 2). `None` under the
    /// same conditions as [`Self::scaling`].
    #[must_use]
    pub fn scaling_about(center: DVec3, e: DVec3) -> Option<Self> {
        let inv = DVec3::new(reciprocal(e.x)?, reciprocal(e.y)?, reciprocal(e.z)?);
        Some(Self::about(
            center,
            DMat3::from_diagonal(e),
            DMat3::from_diagonal(inv),
        ))
    }

    /// Rotation about the x axis by `angle`, `Rx(θ)` (+y towards +z):
    /// `X' = X`, `Y' = Y cos θ - Z sin θ`, `Z' = Y sin θ + Z cos θ`; inverse `Rx(-θ)`, the
    /// transpose (course IV.4.4.2, case 1).
    #[must_use]
    pub fn rotation_x(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self::orthogonal(
            DMat3::from_cols(DVec3::X, DVec3::new(0.0, c, s), DVec3::new(0.0, -s, c)),
            DVec3::ZERO,
        )
    }

    /// Rotation about the y axis by `angle`, `Ry(θ)` (+z towards +x):
    /// `X' = X cos θ + Z sin θ`, `Y' = Y`, `Z' = -X sin θ + Z cos θ`; inverse `Ry(-θ)`, the
    /// transpose (course IV.4.4.2, case 2).
    #[must_use]
    pub fn rotation_y(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self::orthogonal(
            DMat3::from_cols(DVec3::new(c, 0.0, -s), DVec3::Y, DVec3::new(s, 0.0, c)),
            DVec3::ZERO,
        )
    }

    /// Rotation about the z axis by `angle`, `Rz(θ)` (+x towards +y):
    /// `X' = X cos θ - Y sin θ`, `Y' = X sin θ + Y cos θ`, `Z' = Z`; inverse `Rz(-θ)`, the
    /// transpose (course IV.4.4.2, case 3).
    #[must_use]
    pub fn rotation_z(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self::orthogonal(
            DMat3::from_cols(DVec3::new(c, s, 0.0), DVec3::new(-s, c, 0.0), DVec3::Z),
            DVec3::ZERO,
        )
    }

    /// The Rodrigues rotation matrix `R = cos θ I + sin θ [k]ₓ + (1 - cos θ) k kᵀ` about the
    /// unit axis `k`, with `[k]ₓ v = k × v`.
    fn rodrigues(k: DVec3, angle: f64) -> DMat3 {
        let (s, c) = angle.sin_cos();
        let cross = DMat3::from_cols(
            DVec3::new(0.0, k.z, -k.y),
            DVec3::new(-k.z, 0.0, k.x),
            DVec3::new(k.y, -k.x, 0.0),
        );
        let outer = DMat3::from_cols(k * k.x, k * k.y, k * k.z);
        DMat3::IDENTITY * c + cross * s + outer * (1.0 - c)
    }

    /// Rotation by `angle` about the axis through the origin along `axis` (normalised here),
    /// right-handed (counterclockwise looking down `axis` towards the origin), by Rodrigues'
    /// formula `R = cos θ I + sin θ [k]ₓ + (1 - cos θ) k kᵀ`, `k = axis / |axis|`; inverse `Rᵀ`.
    /// Generalises course IV.4.4.2 (`rotation_axis(X, θ) = rotation_x(θ)`, ...). `None` when
    /// `axis` is zero or not finite, or `angle` is not finite.
    #[must_use]
    pub fn rotation_axis(axis: DVec3, angle: f64) -> Option<Self> {
        Self::rotation_about_axis(DVec3::ZERO, axis, angle)
    }

    /// Rotation by `angle` about the line through `point` along `axis`: translation of `point`
    /// to the origin, [`Self::rotation_axis`], translation back, `p ↦ P + R (p - P)`; inverse
    /// `p ↦ P + Rᵀ (p - P)`. `None` as for [`Self::rotation_axis`] or when `point` is not finite.
    #[must_use]
    pub fn rotation_about_axis(point: DVec3, axis: DVec3, angle: f64) -> Option<Self> {
        if !(point.is_finite() && angle.is_finite()) {
            return None;
        }
        let r = Self::rodrigues(unit(axis)?, angle);
        Some(Self::about(point, r, r.transpose()))
    }

    /// The unipotent shear whose linear part is `I + a eᵢ eₖᵀ + b eⱼ eₖᵀ`: coordinates `i` and
    /// `j` are moved by `a` and `b` times coordinate `k`, which stays fixed; the inverse shears
    /// by `-a`, `-b` (exact, since coordinate `k` is unchanged).
    fn shear_by(i: usize, j: usize, k: usize, a: f64, b: f64) -> Self {
        let linear = |a: f64, b: f64| {
            let mut m = DMat3::IDENTITY;
            m.col_mut(k)[i] = a;
            m.col_mut(k)[j] = b;
            m
        };
        Self::affine(linear(a, b), DVec3::ZERO, linear(-a, -b), DVec3::ZERO)
    }

    /// Shear of x and y by z, `SHxy(a, b)`: `x' = x + a z`, `y' = y + b z`, `z' = z`; inverse
    /// `SHxy(-a, -b)`. Not in the course; Foley et al., Computer Graphics, §5.7. The three shears
    /// (`shear_xy`, `shear_xz`, `shear_yz`) each fix one coordinate, so each has this exact
    /// inverse; a general shear is a product of them.
    #[must_use]
    pub fn shear_xy(a: f64, b: f64) -> Self {
        Self::shear_by(0, 1, 2, a, b)
    }

    /// Shear of x and z by y, `SHxz(a, b)`: `x' = x + a y`, `y' = y`, `z' = z + b y`; inverse
    /// `SHxz(-a, -b)` (see [`Self::shear_xy`]).
    #[must_use]
    pub fn shear_xz(a: f64, b: f64) -> Self {
        Self::shear_by(0, 2, 1, a, b)
    }

    /// Shear of y and z by x, `SHyz(a, b)`: `x' = x`, `y' = y + a x`, `z' = z + b x`; inverse
    /// `SHyz(-a, -b)` (see [`Self::shear_xy`]).
    #[must_use]
    pub fn shear_yz(a: f64, b: f64) -> Self {
        Self::shear_by(1, 2, 0, a, b)
    }

    /// Image of the point `p` (homogeneous `w = 1`): `M (p, 1)`. All transformations built here
    /// are affine, so `w` stays 1 and no division happens.
    #[must_use]
    pub fn apply_point(&self, p: DVec3) -> DVec3 {
        self.matrix.transform_point3(p)
    }

    /// Image of a homogeneous vector: `M p`. A point at infinity (`w = 0`, a direction,
    /// course IV.3.2) stays at infinity: the last row of an affine matrix is `(0, 0, 0, 1)`.
    #[must_use]
    pub fn apply_homogeneous(&self, p: DVec4) -> DVec4 {
        self.matrix * p
    }

    /// Image of the direction `v` (homogeneous `w = 0`): the linear part only, no translation.
    #[must_use]
    pub fn apply_vector(&self, v: DVec3) -> DVec3 {
        self.matrix.transform_vector3(v)
    }

    /// Image of the normal `n`: `(L⁻¹)ᵀ n`, with `L⁻¹` the linear part of the stored inverse,
    /// so that the image stays perpendicular to the images of the tangents. Not normalised.
    #[must_use]
    pub fn apply_normal(&self, n: DVec3) -> DVec3 {
        DMat3::from_mat4(self.inverse).transpose() * n
    }
}

/// The point `(X/w, Y/w, Z/w)` of the homogeneous vector `(X, Y, Z, w)` (course IV.3.1), or
/// `None` when `w` is zero (a point at infinity, IV.3.2), `w` is not finite, or the quotient is
/// not finite (NaN input or overflow for a tiny `w`).
#[must_use]
pub fn dehomogenize(p: DVec4) -> Option<DVec3> {
    let q = p.truncate() / p.w;
    (p.w != 0.0 && p.w.is_finite() && q.is_finite()).then_some(q)
}

/// The 2D point `(X/w, Y/w)` of the homogeneous vector `(X, Y, w)` (course IV.3.1), or `None`
/// under the same conditions as [`dehomogenize`].
#[must_use]
pub fn dehomogenize2(p: DVec3) -> Option<DVec2> {
    let q = p.truncate() / p.z;
    (p.z != 0.0 && p.z.is_finite() && q.is_finite()).then_some(q)
}

/// Test helpers shared with the other modules' tests: approximate comparisons that print the
/// difference, and geometric proptest strategies.
#[cfg(test)]
pub(crate) mod testing {
    use glam::{DMat4, DVec3};
    use proptest::prelude::*;

    use super::Transform3;

    /// Largest absolute entry-wise difference of two 4x4 matrices.
    pub fn max_diff4(a: DMat4, b: DMat4) -> f64 {
        (a - b)
            .to_cols_array()
            .iter()
            .fold(0.0_f64, |m, d| m.max(d.abs()))
    }

    /// Asserts `|actual - expected| <= tol` entry-wise, printing both and the difference.
    pub fn assert_mat4_near(actual: DMat4, expected: DMat4, tol: f64) {
        let diff = max_diff4(actual, expected);
        assert!(
            diff <= tol,
            "matrices differ by {diff:e} > {tol:e}\nactual   {actual:?}\nexpected {expected:?}"
        );
    }

    /// Asserts `|actual - expected| <= tol (1 + |expected|)` component-wise, printing the
    /// difference.
    pub fn assert_vec3_near(actual: DVec3, expected: DVec3, tol: f64) {
        let diff = (actual - expected).abs().max_element();
        let bound = tol * (1.0 + expected.abs().max_element());
        assert!(
            diff <= bound,
            "vectors differ by {diff:e} > {bound:e}\nactual   {actual:?}\nexpected {expected:?}"
        );
    }

    /// An angle in [-2π, 2π].
    pub fn angle() -> impl Strategy<Value = f64> {
        -std::f64::consts::TAU..std::f64::consts::TAU
    }

    /// A point in the box [-100, 100]³.
    pub fn point3() -> impl Strategy<Value = DVec3> {
        (-100.0..100.0, -100.0..100.0, -100.0..100.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    /// A uniformly distributed unit vector (uniform height on the sphere, uniform azimuth).
    pub fn unit3() -> impl Strategy<Value = DVec3> {
        (-1.0..1.0_f64, 0.0..std::f64::consts::TAU).prop_map(|(z, a): (f64, f64)| {
            let r = (1.0 - z * z).sqrt();
            DVec3::new(r * a.cos(), r * a.sin(), z)
        })
    }

    /// A random rigid motion: a rotation about a random axis by a random angle, then a random
    /// translation.
    pub fn rigid3() -> impl Strategy<Value = Transform3> {
        (unit3(), angle(), point3()).prop_map(|(axis, a, t)| {
            Transform3::rotation_axis(axis, a)
                .expect("unit axis")
                .then(Transform3::translation(t))
        })
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use glam::{DMat2, DMat3, DMat4, DVec2, DVec3, DVec4};
    use proptest::prelude::*;

    use super::testing::{angle, assert_mat4_near, assert_vec3_near, point3, rigid3, unit3};
    use super::{dehomogenize, dehomogenize2, Transform2, Transform3};

    const TOL: f64 = 1e-9;

    /// The matrix whose ROWS are `rows`, i.e. a course matrix written as printed.
    fn course3(rows: [[f64; 3]; 3]) -> DMat3 {
        DMat3::from_cols_array_2d(&rows).transpose()
    }

    /// The matrix whose ROWS are `rows`, i.e. a course matrix written as printed.
    fn course4(rows: [[f64; 4]; 4]) -> DMat4 {
        DMat4::from_cols_array_2d(&rows).transpose()
    }

    /// Embeds a 3x3 matrix as the upper-left block of a 4x4 so one comparison serves 2D and 3D.
    fn lift(m: DMat3) -> DMat4 {
        DMat4::from_mat3(m)
    }

    fn assert_mat3_near(actual: DMat3, expected: DMat3, tol: f64) {
        assert_mat4_near(lift(actual), lift(expected), tol);
    }

    /// Checks `M M⁻¹ = I`, `M⁻¹ M = I` and that the inverse undoes the transform on `p`.
    fn assert_inverse3(t: Transform3, p: DVec3) {
        assert_mat4_near(t.matrix() * t.inverse_matrix(), DMat4::IDENTITY, TOL);
        assert_mat4_near(t.inverse_matrix() * t.matrix(), DMat4::IDENTITY, TOL);
        assert_vec3_near(t.inverse().apply_point(t.apply_point(p)), p, TOL);
    }

    /// 2D version of [`assert_inverse3`].
    fn assert_inverse2(t: Transform2, p: DVec2) {
        assert_mat3_near(t.matrix() * t.inverse_matrix(), DMat3::IDENTITY, TOL);
        assert_mat3_near(t.inverse_matrix() * t.matrix(), DMat3::IDENTITY, TOL);
        let back = t.inverse().apply_point(t.apply_point(p));
        assert_vec3_near(back.extend(0.0), p.extend(0.0), TOL);
    }

    fn point2() -> impl Strategy<Value = DVec2> {
        point3().prop_map(|p| p.truncate())
    }

    /// A scale factor of magnitude in [0.1, 10] and either sign.
    fn factor() -> impl Strategy<Value = f64> {
        (0.1..10.0_f64, any::<bool>()).prop_map(|(m, neg)| if neg { -m } else { m })
    }

    fn factors3() -> impl Strategy<Value = DVec3> {
        (factor(), factor(), factor()).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    /// A shear factor in [-0.9, 0.9] (keeps the 2D shear's determinant ≥ 0.19).
    fn shear_factor() -> impl Strategy<Value = f64> {
        -0.9..0.9_f64
    }

    /// A general affine map: non-uniform scale (either sign), shear, rotation, translation.
    fn affine3() -> impl Strategy<Value = Transform3> {
        (factors3(), shear_factor(), shear_factor(), rigid3()).prop_map(|(e, a, b, rigid)| {
            Transform3::scaling(e)
                .expect("factors are nonzero")
                .then(Transform3::shear_xy(a, b))
                .then(rigid)
        })
    }

    proptest! {
        // ---- inverse_after_transform_is_identity_<family> -----------------------------------

        #[test]
        fn inverse_after_transform_is_identity_translation(t in point3(), p in point3()) {
            assert_inverse3(Transform3::translation(t), p);
            assert_inverse2(Transform2::translation(t.truncate()), p.truncate());
        }

        #[test]
        fn inverse_after_transform_is_identity_scaling(e in factors3(), p in point3()) {
            assert_inverse3(Transform3::scaling(e).unwrap(), p);
            assert_inverse2(Transform2::scaling(e.truncate()).unwrap(), p.truncate());
        }

        #[test]
        fn inverse_after_transform_is_identity_scaling_about(
            c in point3(), e in factors3(), p in point3()
        ) {
            assert_inverse3(Transform3::scaling_about(c, e).unwrap(), p);
            assert_inverse2(
                Transform2::scaling_about(c.truncate(), e.truncate()).unwrap(),
                p.truncate(),
            );
        }

        #[test]
        fn inverse_after_transform_is_identity_rotation(a in angle(), p in point2()) {
            assert_inverse2(Transform2::rotation(a), p);
        }

        #[test]
        fn inverse_after_transform_is_identity_rotation_about(
            c in point2(), a in angle(), p in point2()
        ) {
            assert_inverse2(Transform2::rotation_about(c, a), p);
        }

        #[test]
        fn inverse_after_transform_is_identity_shear_2d(
            shx in shear_factor(), shy in shear_factor(), p in point2()
        ) {
            assert_inverse2(Transform2::shear(shx, shy).unwrap(), p);
        }

        #[test]
        fn inverse_after_transform_is_identity_rotation_xyz(a in angle(), p in point3()) {
            assert_inverse3(Transform3::rotation_x(a), p);
            assert_inverse3(Transform3::rotation_y(a), p);
            assert_inverse3(Transform3::rotation_z(a), p);
        }

        #[test]
        fn inverse_after_transform_is_identity_rotation_axis(
            axis in unit3(), len in 1e-3..1e3_f64, a in angle(), p in point3()
        ) {
            assert_inverse3(Transform3::rotation_axis(axis * len, a).unwrap(), p);
        }

        #[test]
        fn inverse_after_transform_is_identity_rotation_about_axis(
            q in point3(), axis in unit3(), a in angle(), p in point3()
        ) {
            assert_inverse3(Transform3::rotation_about_axis(q, axis, a).unwrap(), p);
        }

        #[test]
        fn inverse_after_transform_is_identity_shear_3d(
            a in -5.0..5.0_f64, b in -5.0..5.0_f64, p in point3()
        ) {
            assert_inverse3(Transform3::shear_xy(a, b), p);
            assert_inverse3(Transform3::shear_xz(a, b), p);
            assert_inverse3(Transform3::shear_yz(a, b), p);
        }

        #[test]
        fn inverse_after_transform_is_identity_composite(t in affine3(), p in point3()) {
            assert_inverse3(t, p);
        }

        // ---- rotations ----------------------------------------------------------------------

        #[test]
        fn rotations_are_orthonormal_with_det_one(axis in unit3(), a in angle()) {
            for r in [
                Transform3::rotation_x(a),
                Transform3::rotation_y(a),
                Transform3::rotation_z(a),
                Transform3::rotation_axis(axis, a).unwrap(),
            ] {
                let q = DMat3::from_mat4(r.matrix());
                assert_mat3_near(q.transpose() * q, DMat3::IDENTITY, TOL);
                prop_assert!((q.determinant() - 1.0).abs() <= TOL);
            }
            let q2 = DMat2::from_mat3(Transform2::rotation(a).matrix());
            assert_mat3_near(
                DMat3::from_mat2(q2.transpose() * q2),
                DMat3::IDENTITY,
                TOL,
            );
            prop_assert!((q2.determinant() - 1.0).abs() <= TOL);
        }

        #[test]
        fn rotation_axis_fixes_axis_and_turns_counterclockwise(
            axis in unit3(), v in unit3(), a in 0.1..3.0_f64
        ) {
            let r = Transform3::rotation_axis(axis, a).unwrap();
            assert_vec3_near(r.apply_vector(axis), axis, TOL);
            // The component of v perpendicular to the axis turns by +a about the axis.
            let perp = v - axis * v.dot(axis);
            prop_assume!(perp.length() > 1e-3);
            let turned = r.apply_vector(perp);
            let expected = perp * a.cos() + axis.cross(perp) * a.sin();
            assert_vec3_near(turned, expected, TOL);
        }

        #[test]
        fn rotation_axis_on_coordinate_axes_is_rotation_xyz(a in angle()) {
            let cases = [
                (DVec3::X, Transform3::rotation_x(a)),
                (DVec3::Y, Transform3::rotation_y(a)),
                (DVec3::Z, Transform3::rotation_z(a)),
            ];
            for (axis, expected) in cases {
                let r = Transform3::rotation_axis(axis * 3.0, a).unwrap();
                assert_mat4_near(r.matrix(), expected.matrix(), TOL);
                assert_mat4_near(r.inverse_matrix(), expected.inverse_matrix(), TOL);
            }
            // The 2D rotation is the z rotation restricted to the plane.
            let (r2, rz) = (Transform2::rotation(a).matrix(), Transform3::rotation_z(a).matrix());
            assert_mat3_near(
                DMat3::from_mat2(DMat2::from_mat3(r2)),
                DMat3::from_mat4(rz),
                TOL,
            );
        }

        #[test]
        fn rotation_about_axis_fixes_points_on_the_axis(
            q in point3(), axis in unit3(), a in angle(), s in -10.0..10.0_f64
        ) {
            let r = Transform3::rotation_about_axis(q, axis, a).unwrap();
            let on_axis = q + axis * s;
            assert_vec3_near(r.apply_point(on_axis), on_axis, TOL);
        }

        // ---- <constructor>_is_transpose_of_course_matrix -------------------------------------
        // Each course matrix is written with its rows as printed in the course (signs restored
        // from the course's linear formulas where the extraction lost them).

        #[test]
        fn translation_is_transpose_of_course_matrix(d in point3()) {
            // Course IV.4.2.2, T(dx, dy, dz) and its inverse.
            let course = course4([
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
                [d.x, d.y, d.z, 1.0],
            ]);
            let course_inv = course4([
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
                [-d.x, -d.y, -d.z, 1.0],
            ]);
            let t = Transform3::translation(d);
            prop_assert_eq!(t.matrix(), course.transpose());
            prop_assert_eq!(t.inverse_matrix(), course_inv.transpose());
            // Course IV.4.2.1, T(dx, dy) and its inverse.
            let course2 = course3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [d.x, d.y, 1.0]]);
            let course2_inv = course3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-d.x, -d.y, 1.0]]);
            let t2 = Transform2::translation(d.truncate());
            prop_assert_eq!(t2.matrix(), course2.transpose());
            prop_assert_eq!(t2.inverse_matrix(), course2_inv.transpose());
        }

        #[test]
        fn scaling_is_transpose_of_course_matrix(e in factors3()) {
            // Course IV.4.3.2 case 1, Eo(Ex, Ey, Ez) and its inverse.
            let course = course4([
                [e.x, 0.0, 0.0, 0.0],
                [0.0, e.y, 0.0, 0.0],
                [0.0, 0.0, e.z, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            let course_inv = course4([
                [1.0 / e.x, 0.0, 0.0, 0.0],
                [0.0, 1.0 / e.y, 0.0, 0.0],
                [0.0, 0.0, 1.0 / e.z, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            let t = Transform3::scaling(e).unwrap();
            assert_mat4_near(t.matrix(), course.transpose(), 0.0);
            assert_mat4_near(t.inverse_matrix(), course_inv.transpose(), 0.0);
            // Course IV.4.3.1 case 1, Eo(Ex, Ey) and its inverse.
            let course2 = course3([[e.x, 0.0, 0.0], [0.0, e.y, 0.0], [0.0, 0.0, 1.0]]);
            let course2_inv =
                course3([[1.0 / e.x, 0.0, 0.0], [0.0, 1.0 / e.y, 0.0], [0.0, 0.0, 1.0]]);
            let t2 = Transform2::scaling(e.truncate()).unwrap();
            assert_mat3_near(t2.matrix(), course2.transpose(), 0.0);
            assert_mat3_near(t2.inverse_matrix(), course2_inv.transpose(), 0.0);
        }

        #[test]
        fn scaling_about_is_transpose_of_course_matrix(c in point3(), e in factors3()) {
            // Course IV.4.3.2 case 2, Ec(Ex, Ey, Ez): translation row Ci (1 - Ei); inverse:
            // diagonal 1/Ei, translation row -Ci (1 - Ei) / Ei.
            let course = course4([
                [e.x, 0.0, 0.0, 0.0],
                [0.0, e.y, 0.0, 0.0],
                [0.0, 0.0, e.z, 0.0],
                [c.x * (1.0 - e.x), c.y * (1.0 - e.y), c.z * (1.0 - e.z), 1.0],
            ]);
            let course_inv = course4([
                [1.0 / e.x, 0.0, 0.0, 0.0],
                [0.0, 1.0 / e.y, 0.0, 0.0],
                [0.0, 0.0, 1.0 / e.z, 0.0],
                [
                    -c.x * (1.0 - e.x) / e.x,
                    -c.y * (1.0 - e.y) / e.y,
                    -c.z * (1.0 - e.z) / e.z,
                    1.0,
                ],
            ]);
            let t = Transform3::scaling_about(c, e).unwrap();
            assert_mat4_near(t.matrix(), course.transpose(), TOL);
            assert_mat4_near(t.inverse_matrix(), course_inv.transpose(), TOL);
            // Course IV.4.3.1 case 2, Ec(Ex, Ey) and its inverse.
            let course2 = course3([
                [e.x, 0.0, 0.0],
                [0.0, e.y, 0.0],
                [c.x * (1.0 - e.x), c.y * (1.0 - e.y), 1.0],
            ]);
            let course2_inv = course3([
                [1.0 / e.x, 0.0, 0.0],
                [0.0, 1.0 / e.y, 0.0],
                [-c.x * (1.0 - e.x) / e.x, -c.y * (1.0 - e.y) / e.y, 1.0],
            ]);
            let t2 = Transform2::scaling_about(c.truncate(), e.truncate()).unwrap();
            assert_mat3_near(t2.matrix(), course2.transpose(), TOL);
            assert_mat3_near(t2.inverse_matrix(), course2_inv.transpose(), TOL);
        }

        #[test]
        fn rotation_is_transpose_of_course_matrix(a in angle()) {
            // Course IV.4.4.1 case 1, Ro(θ) and its inverse Ro(-θ).
            let (s, c) = a.sin_cos();
            let course = course3([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]);
            let course_inv = course3([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]);
            let t = Transform2::rotation(a);
            assert_mat3_near(t.matrix(), course.transpose(), 0.0);
            assert_mat3_near(t.inverse_matrix(), course_inv.transpose(), 0.0);
        }

        #[test]
        fn rotation_about_is_transpose_of_course_matrix(cen in point2(), a in angle()) {
            // Course IV.4.4.1 case 2, Rc(θ): translation row
            // (Cx (1 - cos θ) + Cy sin θ, Cy (1 - cos θ) - Cx sin θ); inverse Rc(-θ).
            let (s, c) = a.sin_cos();
            let course = course3([
                [c, s, 0.0],
                [-s, c, 0.0],
                [cen.x * (1.0 - c) + cen.y * s, cen.y * (1.0 - c) - cen.x * s, 1.0],
            ]);
            let course_inv = course3([
                [c, -s, 0.0],
                [s, c, 0.0],
                [cen.x * (1.0 - c) - cen.y * s, cen.y * (1.0 - c) + cen.x * s, 1.0],
            ]);
            let t = Transform2::rotation_about(cen, a);
            assert_mat3_near(t.matrix(), course.transpose(), TOL);
            assert_mat3_near(t.inverse_matrix(), course_inv.transpose(), TOL);
        }

        #[test]
        fn rotation_x_is_transpose_of_course_matrix(a in angle()) {
            // Course IV.4.4.2 case 1, Rx(θ) and its inverse Rx(-θ).
            let (s, c) = a.sin_cos();
            let course = course4([
                [1.0, 0.0, 0.0, 0.0],
                [0.0, c, s, 0.0],
                [0.0, -s, c, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            let t = Transform3::rotation_x(a);
            assert_mat4_near(t.matrix(), course.transpose(), 0.0);
            assert_mat4_near(t.inverse_matrix(), course, 0.0);
        }

        #[test]
        fn rotation_y_is_transpose_of_course_matrix(a in angle()) {
            // Course IV.4.4.2 case 2, Ry(θ) (X' = X cos θ + Z sin θ, Z' = -X sin θ + Z cos θ).
            let (s, c) = a.sin_cos();
            let course = course4([
                [c, 0.0, -s, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [s, 0.0, c, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            let t = Transform3::rotation_y(a);
            assert_mat4_near(t.matrix(), course.transpose(), 0.0);
            assert_mat4_near(t.inverse_matrix(), course, 0.0);
        }

        #[test]
        fn rotation_z_is_transpose_of_course_matrix(a in angle()) {
            // Course IV.4.4.2 case 3, Rz(θ) and its inverse Rz(-θ).
            let (s, c) = a.sin_cos();
            let course = course4([
                [c, s, 0.0, 0.0],
                [-s, c, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            let t = Transform3::rotation_z(a);
            assert_mat4_near(t.matrix(), course.transpose(), 0.0);
            assert_mat4_near(t.inverse_matrix(), course, 0.0);
        }

        #[test]
        fn shear_matches_its_linear_formula(a in -5.0..5.0_f64, b in -5.0..5.0_f64, p in point3()) {
            let expect = |t: Transform3, q: DVec3| assert_vec3_near(t.apply_point(p), q, 0.0);
            expect(Transform3::shear_xy(a, b), DVec3::new(p.x + a * p.z, p.y + b * p.z, p.z));
            expect(Transform3::shear_xz(a, b), DVec3::new(p.x + a * p.y, p.y, p.z + b * p.y));
            expect(Transform3::shear_yz(a, b), DVec3::new(p.x, p.y + a * p.x, p.z + b * p.x));
            let (shx, shy) = (a / 6.0, b / 6.0);
            let q = Transform2::shear(shx, shy).unwrap().apply_point(p.truncate());
            let expected = DVec2::new(p.x + shx * p.y, p.y + shy * p.x);
            assert_vec3_near(q.extend(0.0), expected.extend(0.0), 0.0);
        }

        // ---- composition, homogeneous coordinates, normals ------------------------------------

        #[test]
        fn composition_applies_right_factor_first(
            t1 in affine3(), t2 in affine3(), p in point3()
        ) {
            let one_by_one = t2.apply_point(t1.apply_point(p));
            assert_vec3_near((t2 * t1).apply_point(p), one_by_one, TOL);
            prop_assert_eq!(t1.then(t2), t2 * t1);
            // The inverse of the composite undoes t2 first, then t1.
            let back = t1.inverse().apply_point(t2.inverse().apply_point(one_by_one));
            assert_vec3_near((t2 * t1).inverse().apply_point(one_by_one), back, TOL);
            assert_vec3_near(back, p, 1e-7);
        }

        #[test]
        fn points_at_infinity_stay_at_infinity(t in affine3(), d in point3()) {
            let image = t.apply_homogeneous(d.extend(0.0));
            prop_assert_eq!(image.w, 0.0);
            assert_vec3_near(image.truncate(), t.apply_vector(d), 0.0);
            prop_assert_eq!(dehomogenize(image), None);
            // A finite point stays finite and agrees with apply_point.
            let q = t.apply_homogeneous(d.extend(2.0));
            assert_vec3_near(dehomogenize(q).unwrap(), t.apply_point(d / 2.0), TOL);
            let r = Transform2::rotation(d.z).then(Transform2::translation(d.truncate()));
            prop_assert_eq!(r.apply_homogeneous(d.truncate().extend(0.0)).z, 0.0);
        }

        #[test]
        fn dehomogenize_at_w_zero_is_none(p in point3(), w in 0.01..100.0_f64) {
            for bad_w in [0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                prop_assert_eq!(dehomogenize(p.extend(bad_w)), None);
                prop_assert_eq!(dehomogenize2(p.truncate().extend(bad_w)), None);
            }
            assert_vec3_near(dehomogenize((p * w).extend(w)).unwrap(), p, TOL);
            let q = dehomogenize2((p.truncate() * -w).extend(-w)).unwrap();
            assert_vec3_near(q.extend(0.0), p.truncate().extend(0.0), TOL);
        }

        #[test]
        fn normals_stay_perpendicular_to_transformed_tangents(
            t in affine3(), n in unit3(), v in unit3(), shx in shear_factor(), a in angle()
        ) {
            let tangent = n.cross(v);
            prop_assume!(tangent.length() > 1e-3);
            let (n2, t2) = (t.apply_normal(n), t.apply_vector(tangent));
            prop_assert!(n2.dot(t2).abs() <= TOL * n2.length() * t2.length());
            let t2d = Transform2::shear(shx, 0.3).unwrap().then(Transform2::rotation(a));
            let (m, u) = (t2d.apply_normal(n.truncate()), t2d.apply_vector(n.truncate().perp()));
            prop_assert!(m.dot(u).abs() <= TOL * m.length() * u.length());
        }
    }

    #[test]
    fn rotation_sign_convention_is_counterclockwise() {
        let quarter = |t: Transform3, from: DVec3, to: DVec3| {
            assert_vec3_near(t.apply_vector(from), to, 1e-15);
        };
        quarter(Transform3::rotation_x(FRAC_PI_2), DVec3::Y, DVec3::Z);
        quarter(Transform3::rotation_y(FRAC_PI_2), DVec3::Z, DVec3::X);
        quarter(Transform3::rotation_z(FRAC_PI_2), DVec3::X, DVec3::Y);
        let r = Transform2::rotation(FRAC_PI_2).apply_vector(DVec2::X);
        assert_vec3_near(r.extend(0.0), DVec3::Y, 1e-15);
    }

    #[test]
    fn literal_composition_example() {
        // Rotate a quarter turn about z, then translate by +x: (1, 0, 0) -> (0, 1, 0) -> (1, 1, 0).
        let t = Transform3::rotation_z(FRAC_PI_2).then(Transform3::translation(DVec3::X));
        assert_vec3_near(t.apply_point(DVec3::X), DVec3::new(1.0, 1.0, 0.0), 1e-15);
        // The other order: (1, 0, 0) -> (2, 0, 0) -> (0, 2, 0).
        let u = Transform3::rotation_z(FRAC_PI_2) * Transform3::translation(DVec3::X);
        assert_vec3_near(u.apply_point(DVec3::X), DVec3::new(0.0, 2.0, 0.0), 1e-15);
        // Rotation by 90° about the centre (1, 1) sends (2, 1) to (1, 2).
        let r = Transform2::rotation_about(DVec2::ONE, FRAC_PI_2).apply_point(DVec2::new(2.0, 1.0));
        assert_vec3_near(r.extend(0.0), DVec3::new(1.0, 2.0, 0.0), 1e-15);
        // Scaling by 2 about (1, 1, 1) sends the origin to (-1, -1, -1).
        let s = Transform3::scaling_about(DVec3::ONE, DVec3::splat(2.0)).unwrap();
        assert_vec3_near(s.apply_point(DVec3::ZERO), DVec3::splat(-1.0), 0.0);
    }

    #[test]
    fn singular_constructors_are_none() {
        assert_eq!(Transform3::scaling(DVec3::new(1.0, 0.0, 1.0)), None);
        assert_eq!(Transform3::scaling(DVec3::new(1.0, f64::NAN, 1.0)), None);
        assert_eq!(Transform3::scaling(DVec3::new(1e-320, 1.0, 1.0)), None);
        assert_eq!(Transform2::scaling(DVec2::new(-0.0, 1.0)), None);
        assert_eq!(
            Transform2::scaling_about(DVec2::ONE, DVec2::new(f64::INFINITY, 1.0)),
            None
        );
        assert_eq!(Transform2::shear(2.0, 0.5), None);
        assert_eq!(Transform2::shear(f64::NAN, 0.0), None);
        assert_eq!(Transform3::rotation_axis(DVec3::ZERO, 1.0), None);
        assert_eq!(
            Transform3::rotation_axis(DVec3::new(f64::NAN, 0.0, 1.0), 1.0),
            None
        );
        assert_eq!(Transform3::rotation_axis(DVec3::Z, f64::INFINITY), None);
        assert_eq!(
            Transform3::rotation_about_axis(DVec3::NAN, DVec3::Z, 1.0),
            None
        );
        // Extreme but valid axes still normalise.
        for axis in [DVec3::new(0.0, 0.0, 1e-300), DVec3::new(0.0, 0.0, 1e300)] {
            let r = Transform3::rotation_axis(axis, 0.5).unwrap();
            assert_mat4_near(r.matrix(), Transform3::rotation_z(0.5).matrix(), 1e-15);
        }
        assert_eq!(dehomogenize(DVec4::new(1.0, f64::NAN, 0.0, 1.0)), None);
        // A subnormal w overflows the quotient.
        assert_eq!(dehomogenize(DVec4::new(1.0, 1.0, 1.0, 1e-320)), None);
    }

    #[test]
    fn inverse_is_an_exact_swap() {
        let t = Transform3::rotation_about_axis(DVec3::ONE, DVec3::new(1.0, 2.0, 3.0), 0.7)
            .unwrap()
            .then(Transform3::shear_xz(0.3, -0.2));
        assert_eq!(t.inverse().inverse(), t);
        assert_eq!(t.inverse().matrix(), t.inverse_matrix());
        assert_eq!(Transform3::default(), Transform3::identity());
        assert_eq!(Transform2::default().matrix(), DMat3::IDENTITY);
    }
}
