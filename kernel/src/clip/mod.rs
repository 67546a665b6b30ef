//! Clipping (course chapter VII): points, segments and polygons against rectangles, boxes, the
//! pyramid of vision, the normalised volumes of VII.6.2 and Vulkan's homogeneous clip volume.
//!
//! Conventions (DESIGN §2): view space is right-handed with the camera at the origin looking
//! down -z, so the course's observer depth `Z` (it looks down +Z) is our `-z`. All boundaries are
//! inclusive: a point on an edge or a face is inside, and every clipper here agrees on that.
//!
//! Modules:
//! - [`outcode`], [`outcode3`], [`cohen_sutherland`], [`liang_barsky`] and their `_3d` twins:
//!   segments against a rectangle (VII.5.1.2) and a parallelepiped (VII.6.1.1.2);
//! - [`ViewPyramid`], [`cohen_sutherland_pyramid`], [`perspective_to_parallel`]: the pyramid of
//!   vision (VII.6.1.2) and the normalised volumes (VII.6.2);
//! - [`sutherland_hodgman_rect`], [`sutherland_hodgman_convex`], [`sutherland_hodgman_box`]:
//!   polygons (VII.5, the polygon primitive);
//! - [`clip_triangle`]: a triangle in Vulkan clip space, the CPU twin of the GPU clip stage.

mod homogeneous;
mod polygon;
mod pyramid;
mod segment;
#[cfg(test)]
mod test_support;

pub use homogeneous::{
    clip_space_outcode, clip_triangle, clip_triangle_against, ClipPlane, ClipVertex,
    ClippedPolygon, ALL_CLIP_PLANES, MAX_CLIPPED_VERTICES,
};
pub use polygon::{
    signed_area, sutherland_hodgman_box, sutherland_hodgman_convex, sutherland_hodgman_rect,
    ConvexWindow,
};
pub use pyramid::{
    cohen_sutherland_pyramid, perspective_to_parallel, pyramid_outcode, ViewPyramid,
};
pub use segment::{cohen_sutherland, cohen_sutherland_3d, liang_barsky, liang_barsky_3d};

use glam::{DMat4, DVec2, DVec3};
use std::fmt;
use std::ops::{Add, BitAnd, BitOr, Index, IndexMut, Mul, Sub};

/// A Cohen-Sutherland region code of `BITS` bits (course VII.5.1.2.1 and VII.6.1.1.2).
///
/// Bit of rank `r` (the course counts ranks from 1, rightmost first, as in its example
/// `0001 AND 1000 = 0000`) is `1 << (r - 1)`:
/// rank 1 left, rank 2 right, rank 3 bottom, rank 4 top, rank 5 behind, rank 6 in front.
/// For an axis-aligned region, rank `2k + 1` means "below the minimum on axis k" and rank
/// `2k + 2` "above the maximum on axis k" (k = 0, 1, 2 for x, y, z). The course's garbled text
/// prints `x > xmin`, `y > ymin`, `y < ymax` for right, bottom and top; we read them as
/// `x > xmax`, `y < ymin`, `y > ymax` (y up), the only reading consistent with the nine regions.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Outcode<const BITS: usize>(u8);

/// The 4-bit code of a point against a rectangle (course VII.5.1.2.1).
pub type Outcode2 = Outcode<4>;

/// The 6-bit code of a point against a parallelepiped or a pyramid of vision (course
/// VII.6.1.1.2, VII.6.1.2.1; the pyramid without near and far planes uses only ranks 1 to 4).
pub type Outcode3 = Outcode<6>;

impl<const BITS: usize> Outcode<BITS> {
    /// The code of a point inside the region: `0000`.
    pub const INSIDE: Self = Self(0);

    /// The code from raw bits, dropping bits above rank `BITS`.
    #[must_use]
    pub const fn from_bits_truncate(bits: u8) -> Self {
        // BITS <= 8, so the mask fits in u16 before narrowing.
        Self(bits & ((1u16 << BITS) - 1) as u8)
    }

    /// The raw bits: rank `r` is `1 << (r - 1)`.
    #[must_use]
    pub const fn bits(self) -> u8 {
        self.0
    }

    /// `true` for `0000`: the point is inside (boundaries included).
    #[must_use]
    pub const fn is_inside(self) -> bool {
        self.0 == 0
    }

    /// `true` when every bit of `other` is set in `self`.
    #[must_use]
    pub const fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// The course's trivial rejection test: the logical AND of two codes is not `0000`, so both
    /// points lie outside the same boundary and the segment between them is invisible.
    #[must_use]
    pub const fn shares_outside_side(self, other: Self) -> bool {
        self.0 & other.0 != 0
    }
}

impl Outcode<4> {
    /// Rank 1: left of the window, `x < xmin`.
    pub const LEFT: Self = Self(0b0001);
    /// Rank 2: right of the window, `x > xmax`.
    pub const RIGHT: Self = Self(0b0010);
    /// Rank 3: below the window, `y < ymin`.
    pub const BOTTOM: Self = Self(0b0100);
    /// Rank 4: above the window, `y > ymax`.
    pub const TOP: Self = Self(0b1000);
}

impl Outcode<6> {
    /// Rank 1: left of the volume (`x < xmin`; pyramid: `x < z tan(ax/2)`).
    pub const LEFT: Self = Self(0b00_0001);
    /// Rank 2: right of the volume (`x > xmax`; pyramid: `x > -z tan(ax/2)`).
    pub const RIGHT: Self = Self(0b00_0010);
    /// Rank 3: below the volume (`y < ymin`; pyramid: `y < z tan(ay/2)`).
    pub const BOTTOM: Self = Self(0b00_0100);
    /// Rank 4: above the volume (`y > ymax`; pyramid: `y > -z tan(ay/2)`).
    pub const TOP: Self = Self(0b00_1000);
    /// Rank 5: behind the volume, farther from the eye (`z < zmin`; pyramid: `z < -far`).
    pub const BEHIND: Self = Self(0b01_0000);
    /// Rank 6: in front of the volume, nearer the eye (`z > zmax`; pyramid: `z > -near`).
    pub const FRONT: Self = Self(0b10_0000);
}

impl<const BITS: usize> BitAnd for Outcode<BITS> {
    type Output = Self;
    fn bitand(self, rhs: Self) -> Self {
        Self(self.0 & rhs.0)
    }
}

impl<const BITS: usize> BitOr for Outcode<BITS> {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

impl<const BITS: usize> fmt::Debug for Outcode<BITS> {
    /// The course's notation, highest rank first: `Outcode(1001)` is top-left.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Outcode({:0width$b})", self.0, width = BITS)
    }
}

/// An axis-aligned rectangle, the course's fence or window (VII.3, VII.4): `min <= p <= max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipRect {
    min: DVec2,
    max: DVec2,
}

impl ClipRect {
    /// The rectangle `[min.x, max.x] x [min.y, max.y]`; `None` unless both corners are finite and
    /// `min <= max` on each axis (a zero width or height is allowed).
    #[must_use]
    pub fn new(min: DVec2, max: DVec2) -> Option<Self> {
        valid_bounds(min, max).then_some(Self { min, max })
    }

    /// The corner `(xmin, ymin)`.
    #[must_use]
    pub const fn min(&self) -> DVec2 {
        self.min
    }

    /// The corner `(xmax, ymax)`.
    #[must_use]
    pub const fn max(&self) -> DVec2 {
        self.max
    }

    /// Clipping of a point (course VII.5.1.1): `xmin <= x <= xmax` and `ymin <= y <= ymax`.
    /// The course's pseudo-code uses strict inequalities; we include the boundary so that point,
    /// segment and polygon clipping agree. A NaN point is outside.
    #[must_use]
    pub fn contains(&self, p: DVec2) -> bool {
        axis_outcode(p, self.min, self.max) == 0
    }
}

/// An axis-aligned rectangular parallelepiped, the parallel-projection vision volume
/// (course VII.6.1.1): `min <= p <= max`. With our camera looking down -z, `z = zmax` is the
/// front plane (nearest the eye) and `z = zmin` the back plane, as the course names them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipBox {
    min: DVec3,
    max: DVec3,
}

impl ClipBox {
    /// The normalised parallel vision volume of course VII.6.2: the cube `[-1, 1]^3`.
    pub const CANONICAL_PARALLEL: Self = Self {
        min: DVec3::NEG_ONE,
        max: DVec3::ONE,
    };

    /// The box `[min, max]`; `None` unless both corners are finite and `min <= max` on each axis.
    #[must_use]
    pub fn new(min: DVec3, max: DVec3) -> Option<Self> {
        valid_bounds(min, max).then_some(Self { min, max })
    }

    /// The corner `(xmin, ymin, zmin)`.
    #[must_use]
    pub const fn min(&self) -> DVec3 {
        self.min
    }

    /// The corner `(xmax, ymax, zmax)`.
    #[must_use]
    pub const fn max(&self) -> DVec3 {
        self.max
    }

    /// Clipping of a point (course VII.6.1.1.1): `min <= p <= max` on every axis, boundaries
    /// included (the course's `Zp > Zmax and p < Zmax` is a typo for `Zmin <= Zp <= Zmax`).
    #[must_use]
    pub fn contains(&self, p: DVec3) -> bool {
        axis_outcode(p, self.min, self.max) == 0
    }

    /// The normalising transform of course VII.6.2 for a parallel projection: the map
    /// `p' = 2 (p - c) / (max - min)` with `c = (min + max) / 2`, i.e. `S * T(-c)`, sending this
    /// box onto [`ClipBox::CANONICAL_PARALLEL`] (front `zmax` to `+1`, back `zmin` to `-1`).
    /// `None` when an extent is zero.
    #[must_use]
    pub fn normalizing_transform(&self) -> Option<DMat4> {
        let extent = self.max - self.min;
        if extent.min_element() <= 0.0 {
            return None;
        }
        let centre = (self.min + self.max) * 0.5;
        Some(DMat4::from_scale(2.0 / extent) * DMat4::from_translation(-centre))
    }
}

/// The point types the axis-aligned clippers are written for (`DVec2`, `DVec3`).
trait AxisPoint:
    Copy
    + Index<usize, Output = f64>
    + IndexMut<usize>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
{
    const DIM: usize;
    fn all_finite(self) -> bool;
    fn min_per_axis(self, other: Self) -> Self;
    fn max_per_axis(self, other: Self) -> Self;
}

macro_rules! impl_axis_point {
    ($t:ty, $dim:expr) => {
        impl AxisPoint for $t {
            const DIM: usize = $dim;
            fn all_finite(self) -> bool {
                self.is_finite()
            }
            fn min_per_axis(self, other: Self) -> Self {
                self.min(other)
            }
            fn max_per_axis(self, other: Self) -> Self {
                self.max(other)
            }
        }
    };
}
impl_axis_point!(DVec2, 2);
impl_axis_point!(DVec3, 3);

fn valid_bounds<P: AxisPoint>(min: P, max: P) -> bool {
    min.all_finite() && max.all_finite() && (0..P::DIM).all(|axis| min[axis] <= max[axis])
}

/// The region code of `p` against `[min, max]`: rank `2k + 1` when `p[k] < min[k]`, rank `2k + 2`
/// when `p[k] > max[k]`. A NaN coordinate sets both bits of its axis, a code no real point has.
fn axis_outcode<P: AxisPoint>(p: P, min: P, max: P) -> u8 {
    let mut code = 0;
    for axis in 0..P::DIM {
        let x = p[axis];
        if x < min[axis] || x.is_nan() {
            code |= 1 << (2 * axis);
        }
        if x > max[axis] || x.is_nan() {
            code |= 2 << (2 * axis);
        }
    }
    code
}

/// The 4-bit Cohen-Sutherland code of `p` against `window` (course VII.5.1.2.1), ranks as in
/// [`Outcode`]: left `0001`, right `0010`, bottom `0100`, top `1000`.
#[must_use]
pub fn outcode(p: DVec2, window: &ClipRect) -> Outcode2 {
    Outcode(axis_outcode(p, window.min, window.max))
}

/// The 6-bit Cohen-Sutherland code of `p` against `volume` (course VII.6.1.1.2): ranks 1-4 as in
/// 2D, rank 5 behind (`z < zmin`), rank 6 in front (`z > zmax`).
#[must_use]
pub fn outcode3(p: DVec3, volume: &ClipBox) -> Outcode3 {
    Outcode(axis_outcode(p, volume.min, volume.max))
}

/// `inside + (outside - inside) * t`: the point at parameter `t` from `inside`, the form every
/// intersection here uses (written out, not `lerp`, so the GLSL twin can repeat it exactly).
fn towards<P: Copy + Add<Output = P> + Sub<Output = P> + Mul<f64, Output = P>>(
    inside: P,
    outside: P,
    t: f64,
) -> P {
    inside + (outside - inside) * t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcodes_match_bit_ranks_of_the_course() {
        let window = ClipRect::new(DVec2::ZERO, DVec2::ONE).unwrap();
        let code = |x, y| outcode(DVec2::new(x, y), &window).bits();
        assert_eq!(code(0.5, 0.5), 0b0000);
        assert_eq!(code(-1.0, 0.5), 0b0001, "rank 1: left");
        assert_eq!(code(2.0, 0.5), 0b0010, "rank 2: right");
        assert_eq!(code(0.5, -1.0), 0b0100, "rank 3: bottom");
        assert_eq!(code(0.5, 2.0), 0b1000, "rank 4: top");
        assert_eq!(code(-1.0, 2.0), 0b1001, "top-left region");
        assert_eq!(code(2.0, -1.0), 0b0110, "bottom-right region");
        assert_eq!(
            Outcode2::LEFT | Outcode2::TOP,
            Outcode::from_bits_truncate(0b1001)
        );
        // The course's example: codes 0001 and 1000, AND = 0000, partially visible.
        let (a, b) = (
            outcode(DVec2::new(-1.0, 0.5), &window),
            outcode(DVec2::new(0.5, 2.0), &window),
        );
        assert_eq!((a.bits(), b.bits()), (0b0001, 0b1000));
        assert!(!a.shares_outside_side(b));
        assert_eq!(format!("{a:?}"), "Outcode(0001)");

        let volume = ClipBox::new(DVec3::ZERO, DVec3::ONE).unwrap();
        let code3 = |x, y, z| outcode3(DVec3::new(x, y, z), &volume).bits();
        assert_eq!(code3(-1.0, 0.5, 0.5), 0b00_0001);
        assert_eq!(code3(2.0, 0.5, 0.5), 0b00_0010);
        assert_eq!(code3(0.5, -1.0, 0.5), 0b00_0100);
        assert_eq!(code3(0.5, 2.0, 0.5), 0b00_1000);
        assert_eq!(
            code3(0.5, 0.5, -1.0),
            0b01_0000,
            "rank 5: behind, farther along -z"
        );
        assert_eq!(
            code3(0.5, 0.5, 2.0),
            0b10_0000,
            "rank 6: in front, nearer the eye"
        );
        assert_eq!(Outcode3::BEHIND.bits() | Outcode3::FRONT.bits(), 0b11_0000);
    }

    #[test]
    fn point_clipping_is_inclusive() {
        let window = ClipRect::new(DVec2::new(-1.0, 2.0), DVec2::new(3.0, 4.0)).unwrap();
        for p in [
            DVec2::new(-1.0, 2.0),
            DVec2::new(3.0, 4.0),
            DVec2::new(0.0, 4.0),
        ] {
            assert!(window.contains(p), "{p} on the boundary is inside");
        }
        assert!(!window.contains(DVec2::new(3.0 + 1e-12, 3.0)));
        assert!(!window.contains(DVec2::new(f64::NAN, 3.0)));
        assert_eq!(outcode(DVec2::new(f64::NAN, 3.0), &window).bits(), 0b0011);

        let volume = ClipBox::new(DVec3::splat(-1.0), DVec3::splat(1.0)).unwrap();
        assert!(volume.contains(DVec3::new(1.0, -1.0, 1.0)));
        assert!(!volume.contains(DVec3::new(0.0, 0.0, -1.5)));
        assert!(!volume.contains(DVec3::splat(f64::NAN)));
    }

    #[test]
    fn invalid_regions_are_refused() {
        assert!(ClipRect::new(DVec2::ONE, DVec2::ZERO).is_none());
        assert!(ClipRect::new(DVec2::ZERO, DVec2::new(f64::NAN, 1.0)).is_none());
        assert!(ClipRect::new(DVec2::ZERO, DVec2::new(f64::INFINITY, 1.0)).is_none());
        assert!(
            ClipRect::new(DVec2::ONE, DVec2::ONE).is_some(),
            "a point window is allowed"
        );
        assert!(ClipBox::new(DVec3::ZERO, DVec3::new(1.0, -1.0, 1.0)).is_none());
        let flat = ClipBox::new(DVec3::ZERO, DVec3::new(1.0, 0.0, 1.0)).unwrap();
        assert!(flat.normalizing_transform().is_none());
    }

    #[test]
    fn box_normalizing_transform_maps_corners_to_the_canonical_cube() {
        let volume =
            ClipBox::new(DVec3::new(-3.0, 1.0, -10.0), DVec3::new(5.0, 2.0, -2.0)).unwrap();
        let n = volume.normalizing_transform().unwrap();
        assert!(n
            .transform_point3(volume.min())
            .abs_diff_eq(DVec3::NEG_ONE, 1e-15));
        assert!(n
            .transform_point3(volume.max())
            .abs_diff_eq(DVec3::ONE, 1e-15));
        let inside = DVec3::new(4.0, 1.5, -3.0);
        assert!(ClipBox::CANONICAL_PARALLEL.contains(n.transform_point3(inside)));
        let outside = DVec3::new(4.0, 1.5, -11.0);
        assert!(!ClipBox::CANONICAL_PARALLEL.contains(n.transform_point3(outside)));
    }
}
