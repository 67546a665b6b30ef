//! Clipping of a triangle in Vulkan clip space, before the division by `w` (DESIGN §3, stage 2;
//! course VII.6.2: clipping in normalised screen coordinates, in homogeneous form).
//!
//! The clip volume is `-w <= x <= w`, `-w <= y <= w`, `0 <= z <= w` (Vulkan: y down, depth in
//! [0, 1]); as half-spaces, in this fixed order:
//! `w + x >= 0`, `w - x >= 0`, `w + y >= 0`, `w - y >= 0`, `z >= 0`, `w - z >= 0`.
//! Together they imply `w >= 0`, so a triangle behind the eye clips to nothing; and for a
//! perspective projection `z >= 0` is `w >= near > 0`, so the output can be divided by `w`.
//!
//! This is the CPU twin of the GPU clip stage: fixed arrays of [`MAX_CLIPPED_VERTICES`], the
//! planes in [`ClipPlane::ALL`] order, the Sutherland-Hodgman rules of `polygon.rs` and the
//! crossing point `I + t (O - I)`, `t = dI / (dI - dO)`, from the inside end `I`. Mirror it in
//! GLSL with the same expressions (not `mix`) and `precise` on them.

use super::polygon::sutherland_hodgman_pass;
use super::towards;
use glam::{DVec3, DVec4};

/// One plane of the Vulkan clip volume; the discriminant is its index in [`ClipPlane::ALL`] and
/// its bit in [`clip_space_outcode`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum ClipPlane {
    /// `w + x >= 0` (`x/w >= -1`, the left of the image).
    XMin = 0,
    /// `w - x >= 0` (`x/w <= 1`, the right).
    XMax = 1,
    /// `w + y >= 0` (`y/w >= -1`, the top of the image: Vulkan's y points down).
    YMin = 2,
    /// `w - y >= 0` (`y/w <= 1`, the bottom of the image).
    YMax = 3,
    /// `z >= 0` (depth `z/w >= 0`, the near plane).
    Near = 4,
    /// `w - z >= 0` (depth `z/w <= 1`, the far plane).
    Far = 5,
}

impl ClipPlane {
    /// The planes in clipping order.
    pub const ALL: [Self; 6] = [
        Self::XMin,
        Self::XMax,
        Self::YMin,
        Self::YMax,
        Self::Near,
        Self::Far,
    ];

    /// `1 << index`, this plane's bit in [`clip_space_outcode`] and in a plane mask.
    #[must_use]
    pub const fn bit(self) -> u8 {
        1 << self as u8
    }

    /// The signed distance of `v` to the plane, positive inside: `w + x`, `w - x`, `w + y`,
    /// `w - y`, `z` or `w - z`.
    #[must_use]
    pub fn distance(self, v: DVec4) -> f64 {
        match self {
            Self::XMin => v.w + v.x,
            Self::XMax => v.w - v.x,
            Self::YMin => v.w + v.y,
            Self::YMax => v.w - v.y,
            Self::Near => v.z,
            Self::Far => v.w - v.z,
        }
    }
}

/// The mask of all six planes.
pub const ALL_CLIP_PLANES: u8 = 0b11_1111;

/// The most vertices a triangle can have after clipping: each of the 6 planes adds at most one
/// vertex to a convex polygon, `3 + 6 = 9`.
pub const MAX_CLIPPED_VERTICES: usize = 9;

/// The outcode of a clip-space vertex: bit `ClipPlane::bit()` set when the vertex is outside
/// that plane (or the distance is NaN). A triangle whose three codes have a common bit is
/// outside the volume (cull it); one whose codes are all 0 is inside (no clipping needed).
#[must_use]
pub fn clip_space_outcode(v: DVec4) -> u8 {
    ClipPlane::ALL
        .into_iter()
        .filter(|plane| {
            let d = plane.distance(v);
            d < 0.0 || d.is_nan()
        })
        .fold(0, |code, plane| code | plane.bit())
}

/// A vertex of a clipped triangle: its clip-space position and its barycentric weights relative
/// to the three original vertices, `position = b.x V0 + b.y V1 + b.z V2`. Interpolate any vertex
/// attribute with the same weights (linear in clip space, as the position; the rasterizer then
/// does the perspective-correct interpolation with `1/w`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipVertex {
    /// The position in clip space.
    pub position: DVec4,
    /// The weights of the original vertices; they sum to 1.
    pub barycentric: DVec3,
}

impl ClipVertex {
    const ZERO: Self = Self {
        position: DVec4::ZERO,
        barycentric: DVec3::ZERO,
    };

    /// The vertex at parameter `t` from `self` towards `other`, weights interpolated alike.
    fn towards(&self, other: &Self, t: f64) -> Self {
        Self {
            position: towards(self.position, other.position, t),
            barycentric: towards(self.barycentric, other.barycentric, t),
        }
    }
}

/// A clipped triangle: a convex polygon of at most [`MAX_CLIPPED_VERTICES`] vertices, in the
/// triangle's winding order. Empty when the triangle is invisible.
#[derive(Clone, Copy, Debug)]
pub struct ClippedPolygon {
    vertices: [ClipVertex; MAX_CLIPPED_VERTICES],
    len: usize,
}

impl ClippedPolygon {
    const EMPTY: Self = Self {
        vertices: [ClipVertex::ZERO; MAX_CLIPPED_VERTICES],
        len: 0,
    };

    /// The vertices in order.
    #[must_use]
    pub fn vertices(&self) -> &[ClipVertex] {
        &self.vertices[..self.len]
    }

    /// The number of vertices (0, or 3 to 9 for a non-degenerate triangle).
    #[must_use]
    pub const fn len(&self) -> usize {
        self.len
    }

    /// `true` when nothing is left.
    #[must_use]
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The polygon as a triangle fan `[0, i, i + 1]`, `i = 1 .. len - 2`, as DESIGN §3 emits it.
    pub fn fan(&self) -> impl Iterator<Item = [usize; 3]> {
        (1..self.len.saturating_sub(1)).map(|i| [0, i, i + 1])
    }

    /// Appends a vertex. In exact arithmetic a convex polygon never exceeds the capacity;
    /// should rounding on a degenerate (sliver) triangle make a pass produce more, the extra
    /// vertices are dropped, as the fixed-size GPU array must.
    fn push(&mut self, v: ClipVertex) {
        if let Some(slot) = self.vertices.get_mut(self.len) {
            *slot = v;
            self.len += 1;
        }
    }
}

impl PartialEq for ClippedPolygon {
    fn eq(&self, other: &Self) -> bool {
        self.vertices() == other.vertices()
    }
}

/// Sutherland-Hodgman clipping of the clip-space triangle `triangle` against all six planes of
/// the Vulkan clip volume, in [`ClipPlane::ALL`] order (see the module doc for the rules).
/// Non-finite input clips to nothing.
#[must_use]
pub fn clip_triangle(triangle: [DVec4; 3]) -> ClippedPolygon {
    clip_triangle_against(triangle, ALL_CLIP_PLANES)
}

/// [`clip_triangle`] against only the planes whose [`ClipPlane::bit`] is set in `planes` (for a
/// guard-band rasterizer that clips only against `Near`, say), still in [`ClipPlane::ALL`]
/// order. The output satisfies the selected planes; `planes = 0` returns the triangle.
#[must_use]
pub fn clip_triangle_against(triangle: [DVec4; 3], planes: u8) -> ClippedPolygon {
    let mut polygon = ClippedPolygon::EMPTY;
    if !triangle.iter().all(|v| v.is_finite()) {
        return polygon;
    }
    for (position, barycentric) in triangle.into_iter().zip([DVec3::X, DVec3::Y, DVec3::Z]) {
        polygon.push(ClipVertex {
            position,
            barycentric,
        });
    }
    for plane in ClipPlane::ALL {
        if planes & plane.bit() == 0 {
            continue;
        }
        let input = polygon;
        polygon = ClippedPolygon::EMPTY;
        sutherland_hodgman_pass(
            input.vertices(),
            |v| plane.distance(v.position),
            ClipVertex::towards,
            |v| polygon.push(v),
        );
        if polygon.is_empty() {
            break;
        }
    }
    polygon
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::test_support::{area3, hausdorff};
    use crate::clip::{sutherland_hodgman_box, ClipBox};
    use glam::DMat4;
    use proptest::prelude::*;

    /// A Vulkan perspective matrix (right-handed view looking down -z; y down; depth [0, 1]),
    /// written here so these tests do not depend on `projection.rs`:
    /// `x_c = fx x`, `y_c = -fy y`, `z_c = (far z + near far) / (near - far)`, `w_c = -z`.
    fn vulkan_perspective(fov_y: f64, aspect: f64, near: f64, far: f64) -> DMat4 {
        let fy = 1.0 / (fov_y * 0.5).tan();
        DMat4::from_cols(
            DVec4::new(fy / aspect, 0.0, 0.0, 0.0),
            DVec4::new(0.0, -fy, 0.0, 0.0),
            DVec4::new(0.0, 0.0, far / (near - far), -1.0),
            DVec4::new(0.0, 0.0, near * far / (near - far), 0.0),
        )
    }

    fn camera() -> impl Strategy<Value = (DMat4, f64)> {
        (0.4..2.4f64, 0.5..2.0f64, 0.05..1.0f64, 2.0..50.0f64)
            .prop_map(|(fov, aspect, near, far)| (vulkan_perspective(fov, aspect, near, far), near))
    }

    fn vec3(lo: f64, hi: f64) -> impl Strategy<Value = DVec3> {
        (lo..hi, lo..hi, lo..hi).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    /// A clip-space vertex with `w > 0`: an NDC point around the volume (many triangles cross
    /// it), times `w`.
    fn clip_vertex_in_front() -> impl Strategy<Value = DVec4> {
        ((-2.0..2.0f64, -2.0..2.0f64, -1.0..2.0f64), 0.25..4.0f64)
            .prop_map(|((x, y, z), w)| DVec4::new(x * w, y * w, z * w, w))
    }

    fn any_clip_vertex() -> impl Strategy<Value = DVec4> {
        (vec3(-5.0, 5.0), -5.0..5.0f64).prop_map(|(v, w)| v.extend(w))
    }

    fn tolerance(triangle: &[DVec4; 3]) -> f64 {
        1e-9 * (1.0
            + triangle
                .iter()
                .map(|v| v.abs().max_element())
                .fold(0.0, f64::max))
    }

    fn positions(polygon: &ClippedPolygon) -> Vec<DVec4> {
        polygon.vertices().iter().map(|v| v.position).collect()
    }

    #[test]
    fn literal_triangle_crossing_the_right_plane() {
        // In NDC (w = 1): x from 0 to 2 crosses x = 1 halfway along two edges.
        let tri = [
            DVec4::new(0.0, 0.0, 0.5, 1.0),
            DVec4::new(2.0, 0.0, 0.5, 1.0),
            DVec4::new(0.0, 0.5, 0.5, 1.0),
        ];
        let clipped = clip_triangle(tri);
        let expected = [
            DVec4::new(0.0, 0.0, 0.5, 1.0),
            DVec4::new(1.0, 0.0, 0.5, 1.0),
            DVec4::new(1.0, 0.25, 0.5, 1.0),
            DVec4::new(0.0, 0.5, 0.5, 1.0),
        ];
        assert_eq!(positions(&clipped), expected);
        assert_eq!(clipped.vertices()[1].barycentric, DVec3::new(0.5, 0.5, 0.0));
        assert_eq!(clipped.fan().collect::<Vec<_>>(), [[0, 1, 2], [0, 2, 3]]);
        assert_eq!(clip_space_outcode(tri[1]), ClipPlane::XMax.bit());
        assert_eq!(
            clip_space_outcode(DVec4::new(0.0, 0.0, -1.0, -1.0)),
            0b11_1111 & !ClipPlane::Far.bit()
        );
        assert_eq!(clip_space_outcode(DVec4::splat(f64::NAN)), ALL_CLIP_PLANES);
    }

    #[test]
    fn degenerate_triangles_do_not_panic() {
        let v = DVec4::new(0.2, 0.1, 0.5, 1.0);
        assert!(clip_triangle([v, DVec4::new(f64::NAN, 0.0, 0.0, 1.0), v]).is_empty());
        assert!(clip_triangle([v, v, DVec4::splat(f64::INFINITY)]).is_empty());
        assert_eq!(
            clip_triangle([v; 3]).len(),
            3,
            "a point triangle inside stays"
        );
        // The origin (w = 0) meets every plane with equality; a perspective projection never
        // produces it (its Near plane has z < 0 at w = 0).
        assert_eq!(clip_triangle([DVec4::ZERO; 3]).len(), 3);
        // Vertices exactly on several planes at once (corners of the volume).
        let corners = [
            DVec4::new(-1.0, -1.0, 0.0, 1.0),
            DVec4::new(1.0, -1.0, 1.0, 1.0),
            DVec4::new(1.0, 1.0, 0.0, 1.0),
        ];
        assert_eq!(positions(&clip_triangle(corners)), corners);
        assert_eq!(clip_triangle_against(corners, 0), clip_triangle(corners));
    }

    proptest! {
        #[test]
        fn sutherland_hodgman_output_satisfies_every_plane_homogeneous(
            a in any_clip_vertex(), b in any_clip_vertex(), c in any_clip_vertex(), mask in 0u8..64,
        ) {
            let tri = [a, b, c];
            let tol = tolerance(&tri);
            for v in clip_triangle_against(tri, mask).vertices() {
                for plane in ClipPlane::ALL.into_iter().filter(|p| mask & p.bit() != 0) {
                    prop_assert!(plane.distance(v.position) >= -tol, "{:?} outside {:?}", v, plane);
                }
            }
        }

        #[test]
        fn homogeneous_clip_then_divide_equals_divide_then_clip(
            a in clip_vertex_in_front(), b in clip_vertex_in_front(), c in clip_vertex_in_front(),
        ) {
            let divide = |v: DVec4| v.truncate() / v.w;
            let ndc_volume = ClipBox::new(DVec3::new(-1.0, -1.0, 0.0), DVec3::ONE).unwrap();
            let clipped = clip_triangle([a, b, c]);
            let clip_first: Vec<DVec3> =
                clipped.vertices().iter().map(|v| divide(v.position)).collect();
            let ndc = [divide(a), divide(b), divide(c)];
            let divide_first = sutherland_hodgman_box(&ndc, &ndc_volume);
            prop_assert_eq!(clip_first.is_empty(), divide_first.is_empty());
            prop_assert!((area3(&clip_first) - area3(&divide_first)).abs() <= 1e-9);
            let same = clip_first.is_empty() || hausdorff(&clip_first, &divide_first) <= 1e-9;
            prop_assert!(same, "{:?} vs {:?}", clip_first, divide_first);
        }

        #[test]
        fn triangle_behind_eye_clips_to_nothing(
            (m, _) in camera(), view in prop::collection::vec(vec3(-10.0, 10.0), 3),
            depths in prop::collection::vec(0.0..10.0f64, 3),
            raw in prop::collection::vec(any_clip_vertex(), 3),
        ) {
            // View-space points at z >= 0 (behind or beside the eye) ...
            let project = |i: usize| m * DVec4::new(view[i].x, view[i].y, depths[i], 1.0);
            prop_assert!(clip_triangle([project(0), project(1), project(2)]).is_empty());
            // ... and any clip-space points with w < 0.
            let negative = |v: DVec4| DVec4::new(v.x, v.y, v.z, -v.w.abs() - 1e-3);
            let tri = [negative(raw[0]), negative(raw[1]), negative(raw[2])];
            prop_assert!(clip_triangle(tri).is_empty());
        }

        #[test]
        fn triangle_crossing_near_plane_clips_to_polygon_with_positive_w(
            (m, near) in camera(), u in -0.9..0.9f64, v in -0.9..0.9f64, depth in 1.01..1.9f64,
            behind in vec3(-3.0, 3.0), third in vec3(-3.0, 3.0),
        ) {
            // One vertex inside the frustum (inside the pyramid of the projection, between near
            // and 2 near), one behind the eye, one anywhere.
            let z = -near * depth;
            let inside = DVec4::new(u * -z / m.x_axis.x, v * -z / -m.y_axis.y, z, 1.0);
            let behind = DVec4::new(behind.x, behind.y, behind.z.abs() + 0.01, 1.0);
            let clipped = clip_triangle([m * inside, m * behind, m * third.extend(1.0)]);
            prop_assert!(clipped.len() >= 3, "{:?}", clipped);
            for v in clipped.vertices() {
                let w = v.position.w;
                prop_assert!(w >= near * (1.0 - 1e-9), "w = {} < near {}", w, near);
            }
        }

        #[test]
        fn barycentric_weights_reproduce_clipped_vertices(
            a in any_clip_vertex(), b in any_clip_vertex(), c in any_clip_vertex(),
        ) {
            let tri = [a, b, c];
            let tol = tolerance(&tri);
            for v in clip_triangle(tri).vertices() {
                let w = v.barycentric;
                let sum_is_one = (w.element_sum() - 1.0).abs() <= 1e-12;
                prop_assert!(sum_is_one && w.min_element() >= -1e-12, "{}", w);
                let rebuilt = a * w.x + b * w.y + c * w.z;
                let error = (rebuilt - v.position).abs().max_element();
                prop_assert!(error <= tol, "{} vs {}", rebuilt, v.position);
            }
        }

        #[test]
        fn triangle_inside_the_volume_is_returned_unchanged(
            p in prop::collection::vec((vec3(-1.0, 1.0), 0.25..4.0f64), 3),
        ) {
            let lift =
                |(v, w): (DVec3, f64)| DVec4::new(v.x * w, v.y * w, (v.z * 0.5 + 0.5) * w, w);
            let tri = [lift(p[0]), lift(p[1]), lift(p[2])];
            prop_assume!(tri.iter().all(|&v| clip_space_outcode(v) == 0));
            let clipped = clip_triangle(tri);
            prop_assert_eq!(positions(&clipped), tri.to_vec());
            let weights: Vec<DVec3> = clipped.vertices().iter().map(|v| v.barycentric).collect();
            prop_assert_eq!(weights, vec![DVec3::X, DVec3::Y, DVec3::Z]);
        }

        #[test]
        fn clipped_vertices_do_not_depend_on_the_winding(
            a in any_clip_vertex(), b in any_clip_vertex(), c in any_clip_vertex(),
        ) {
            // Crossing points are computed from the inside end, so reversing the triangle gives
            // the same points bit for bit (reversed), as the GPU twin must.
            let key = |v: &DVec4| v.to_array().map(f64::to_bits);
            let sorted_bits = |tri: [DVec4; 3]| {
                let mut bits: Vec<_> = positions(&clip_triangle(tri)).iter().map(key).collect();
                bits.sort_unstable();
                bits
            };
            let (forward, backward) = (sorted_bits([a, b, c]), sorted_bits([c, b, a]));
            prop_assert_eq!(forward, backward);
        }
    }
}
