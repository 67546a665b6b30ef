//! Sweep solids of a closed plane curve (course II.7): translational (II.7.1), rotational
//! (II.7.2) and conical (II.7.3).
//!
//! The swept region `C` is bounded by a closed B-spline `C(s)` of the plane `z = 0` (its
//! points `(x, y)` are `(x, y, 0)`; the course's base plane `P0`), e.g.
//! [`BSplineCurve::periodic`](crate::curve::BSplineCurve::periodic). The wall is a
//! [`ParametricSurface`] with `s` along the curve; [`TranslationalSweep::solid`] and its twins
//! add planar caps and return a closed mesh with outward normals whatever the curve's
//! direction (the parametrisation follows the curve backwards where that is needed).

use std::f64::consts::TAU;

use glam::{DVec2, DVec3, Vec2};

use super::revolution::Axis;
use super::{tessellate, ParameterDomain, ParametricSurface, SurfaceError, SurfacePoint};
use crate::curve::{lerp_index, BSplineCurve2};
use crate::mesh::Mesh;

/// Most samples around a sweep solid (`divisions_s`): its caps are triangulated by ear
/// clipping, quadratic in the samples, so this bounds the time (about 0.1 s here).
pub const MAX_CAP_SAMPLES: u32 = 4096;

/// Samples used to decide the orientation of a swept curve.
const AREA_SAMPLES: usize = 512;

/// A closed plane curve, possibly traversed backwards (`C(a + b - s)`).
#[derive(Clone, Debug, PartialEq)]
struct Section {
    curve: BSplineCurve2,
    reversed: bool,
}

impl Section {
    /// Checks that the curve is closed (`|C(a) - C(b)| <= 1e-9 (1 + size of the control
    /// polygon)`) and returns it with the signed area (shoelace formula on samples; positive
    /// when counter-clockwise).
    fn new(curve: BSplineCurve2) -> Result<(Self, f64), SurfaceError> {
        let (a, b) = curve.domain();
        let gap = (curve.point(a)? - curve.point(b)?).length();
        let size = curve
            .control_points()
            .iter()
            .map(|p| p.length())
            .fold(0.0, f64::max);
        if gap > 1e-9 * (1.0 + size) {
            return Err(SurfaceError::NotClosed { gap });
        }
        let samples = (0..AREA_SAMPLES)
            .map(|i| curve.point(lerp_index(a, b, i, AREA_SAMPLES)))
            .collect::<Result<Vec<_>, _>>()?;
        let area = shoelace(&samples);
        if area == 0.0 || !area.is_finite() {
            return Err(SurfaceError::InvalidParameter {
                what: "area of the swept region",
                requirement: "non-zero",
                value: area,
            });
        }
        Ok((
            Self {
                curve,
                reversed: false,
            },
            area,
        ))
    }

    fn domain(&self) -> (f64, f64) {
        self.curve.domain()
    }

    /// `C(s)` and `dC/ds` (in the traversal direction).
    fn at(&self, s: f64) -> Result<(DVec2, DVec2), SurfaceError> {
        let (a, b) = self.domain();
        let u = if self.reversed {
            (a + b - s).clamp(a, b)
        } else {
            s
        };
        let d = self.curve.derivatives(u, 1)?;
        Ok((d[0], if self.reversed { -d[1] } else { d[1] }))
    }
}

/// The signed area `sum (x_i y_(i+1) - x_(i+1) y_i) / 2` of a closed polygon.
fn shoelace(points: &[DVec2]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| points[i].perp_dot(points[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

fn lift(p: DVec2) -> DVec3 {
    DVec3::new(p.x, p.y, 0.0)
}

fn check_finite(v: DVec3, what: &'static str) -> Result<(), SurfaceError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SurfaceError::NonFinite { what })
    }
}

/// `2 * signed area` of the triangle `a, b, c` (positive when counter-clockwise).
fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Triangulates a simple polygon by ear clipping (Meisters 1975): repeatedly cut off a convex
/// vertex whose triangle contains no other vertex. Where no convex ear is left (collinear
/// runs), a straight vertex is cut as a zero-area triangle so every polygon edge stays in
/// exactly one triangle. Triangles are counter-clockwise in the plane. `None` when no ear can
/// be found (the polygon is not simple).
fn triangulate_polygon(q: &[DVec2]) -> Option<Vec<[usize; 3]>> {
    let mut ring: Vec<usize> = (0..q.len()).collect();
    if shoelace(q) < 0.0 {
        ring.reverse();
    }
    let mut triangles = Vec::with_capacity(q.len().saturating_sub(2));
    let empty = |ring: &[usize], [a, b, c]: [usize; 3]| {
        ring.iter().all(|&p| {
            let x = q[p];
            x == q[a]
                || x == q[b]
                || x == q[c]
                || orient(q[a], q[b], x) < 0.0
                || orient(q[b], q[c], x) < 0.0
                || orient(q[c], q[a], x) < 0.0
        })
    };
    while ring.len() > 3 {
        let n = ring.len();
        let corner = |i: usize| [ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]];
        let convex = (0..n).find(|&i| {
            let t = corner(i);
            orient(q[t[0]], q[t[1]], q[t[2]]) > 0.0 && empty(&ring, t)
        });
        let straight = || {
            (0..n).find(|&i| {
                let [a, b, c] = corner(i);
                orient(q[a], q[b], q[c]) == 0.0 && (q[b] - q[a]).dot(q[c] - q[b]) >= 0.0
            })
        };
        let i = convex.or_else(straight)?;
        triangles.push(corner(i));
        ring.remove(i);
    }
    if let [a, b, c] = ring[..] {
        triangles.push([a, b, c]);
    }
    Some(triangles)
}

/// A cap of a sweep solid: the row `j` of the wall and the plane's unit normal.
struct Cap {
    row: usize,
    plane_normal: DVec3,
    /// Whether the solid lies on the side of decreasing `t` (the last row).
    end: bool,
}

/// Tessellates the wall and adds planar caps: cap vertices copy the wall's boundary
/// positions bit for bit (watertight after welding), carry the outward plane normal, and uvs
/// from the curve's bounding box.
fn solid_mesh(
    wall: &impl ParametricSurface,
    section: &Section,
    divisions_s: u32,
    divisions_t: u32,
    caps: &[Cap],
) -> Result<Mesh, SurfaceError> {
    if divisions_s < 3 {
        return Err(SurfaceError::TooFewDivisions {
            what: "divisions_s",
            minimum: 3,
            value: divisions_s,
        });
    }
    if divisions_s > MAX_CAP_SAMPLES {
        return Err(SurfaceError::TooManyDivisions {
            what: "divisions_s",
            maximum: MAX_CAP_SAMPLES,
            value: divisions_s,
        });
    }
    let mut mesh = tessellate(wall, divisions_s, divisions_t)?;
    let (ns, nt) = (divisions_s as usize, divisions_t as usize);
    let (a, b) = section.domain();
    let outline = (0..ns)
        .map(|i| Ok(section.at(lerp_index(a, b, i, ns))?.0))
        .collect::<Result<Vec<_>, SurfaceError>>()?;
    let triangles = triangulate_polygon(&outline).ok_or(SurfaceError::NotSimple { samples: ns })?;
    let (lo, hi) = outline
        .iter()
        .fold((DVec2::MAX, DVec2::MIN), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    let extent = (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE));
    let domain = wall.domain();
    for cap in caps {
        let t = lerp_index(domain.t.0, domain.t.1, cap.row, nt);
        let into_solid = wall.evaluate(a, t)?.dt * if cap.end { -1.0 } else { 1.0 };
        let m = cap.plane_normal;
        let normal = if into_solid.dot(m) > 0.0 { -m } else { m };
        let base = mesh.positions.len() as u32;
        for (i, &q) in outline.iter().enumerate() {
            mesh.positions.push(mesh.positions[i * (nt + 1) + cap.row]);
            mesh.normals.push(normal.as_vec3());
            let uv = (q - lo) / extent;
            mesh.uvs.push(Vec2::new(uv.x as f32, uv.y as f32));
        }
        // Orient the cap's triangles along `normal` (they share the polygon's orientation).
        let area: DVec3 = triangles
            .iter()
            .map(|t| {
                let [p, q, r] = t.map(|v| mesh.positions[base as usize + v].as_dvec3());
                (q - p).cross(r - p)
            })
            .sum();
        let flip = area.dot(normal) < 0.0;
        for &[p, q, r] in &triangles {
            let tri = [p, q, r].map(|v| base + v as u32);
            mesh.triangles
                .push(if flip { [tri[0], tri[2], tri[1]] } else { tri });
            mesh.materials.push(0);
        }
    }
    Ok(mesh)
}

/// The course's translational sweep (II.7.1): the region `C` of the base plane `z = 0` moved
/// by the distance `d` along the unit vector `T`:
/// `p(s, t) = C(s) + t d T`, `t in [0, 1]`, `dp/ds = C'(s)`, `dp/dt = d T`.
#[derive(Clone, Debug, PartialEq)]
pub struct TranslationalSweep {
    section: Section,
    offset: DVec3,
}

impl TranslationalSweep {
    /// The sweep of the closed curve `curve` along `direction` (normalised; it must leave the
    /// plane `z = 0`) by `distance > 0`.
    ///
    /// # Errors
    /// [`SurfaceError::NotClosed`], [`SurfaceError::NonFinite`],
    /// [`SurfaceError::InvalidParameter`] (distance not positive, direction parallel to the
    /// base plane, curve enclosing no area).
    pub fn new(
        curve: BSplineCurve2,
        direction: DVec3,
        distance: f64,
    ) -> Result<Self, SurfaceError> {
        check_finite(direction, "the sweep direction")?;
        if !(distance > 0.0 && distance.is_finite()) {
            return Err(SurfaceError::InvalidParameter {
                what: "distance",
                requirement: "positive and finite",
                value: distance,
            });
        }
        let dir = direction.try_normalize().unwrap_or(DVec3::ZERO);
        if dir.z == 0.0 {
            return Err(SurfaceError::InvalidParameter {
                what: "z of the sweep direction",
                requirement: "non-zero",
                value: dir.z,
            });
        }
        let (mut section, area) = Section::new(curve)?;
        section.reversed = area * dir.z < 0.0;
        Ok(Self {
            section,
            offset: dir * distance,
        })
    }

    /// The closed solid: wall (`divisions_s >= 3` around, `divisions_t` along `T`) and both
    /// caps.
    ///
    /// # Errors
    /// [`SurfaceError::TooFewDivisions`], [`SurfaceError::NotSimple`], tessellation errors.
    pub fn solid(&self, divisions_s: u32, divisions_t: u32) -> Result<Mesh, SurfaceError> {
        let caps = [
            Cap {
                row: 0,
                plane_normal: DVec3::Z,
                end: false,
            },
            Cap {
                row: divisions_t as usize,
                plane_normal: DVec3::Z,
                end: true,
            },
        ];
        solid_mesh(self, &self.section, divisions_s, divisions_t, &caps)
    }
}

impl ParametricSurface for TranslationalSweep {
    fn domain(&self) -> ParameterDomain {
        ParameterDomain {
            s: self.section.domain(),
            t: (0.0, 1.0),
        }
    }

    fn evaluate(&self, s: f64, t: f64) -> Result<SurfacePoint, SurfaceError> {
        self.domain().check(s, t)?;
        let (c, dc) = self.section.at(s)?;
        Ok(SurfacePoint {
            position: lift(c) + self.offset * t,
            ds: lift(dc),
            dt: self.offset,
        })
    }

    fn closed_in_s(&self) -> bool {
        true
    }
}

/// The course's rotational sweep (II.7.2): the region `C` rotated about an axis `A`. Here the
/// curve's plane is the half-plane of the axis: `x` is the distance `r(s)` from the axis (the
/// course's radial function), `y` the height along it, and the axis is `y` through the base
/// point `B` = the origin. `p(s, t) = R_y(t) C(s)`, `t in [0, angle]` (right-handed about `y`),
/// `dp/ds = R_y(t) C'(s)`, `dp/dt = y x p`. A full turn (`angle = 2 pi`) gives a closed
/// torus-like solid; a smaller angle adds the two planar caps.
#[derive(Clone, Debug, PartialEq)]
pub struct RotationalSweep {
    section: Section,
    angle: f64,
}

impl RotationalSweep {
    /// The sweep of the closed curve `curve`, whose control points must all lie strictly on
    /// one side of the axis (`x > 0` or `x < 0`), by `angle in (0, 2 pi]` radians (values
    /// within `1e-12` of `2 pi` are a full turn).
    ///
    /// # Errors
    /// [`SurfaceError::CrossesAxis`], [`SurfaceError::NotClosed`],
    /// [`SurfaceError::InvalidParameter`].
    pub fn new(curve: BSplineCurve2, angle: f64) -> Result<Self, SurfaceError> {
        if !(angle > 0.0 && angle <= TAU + 1e-12) {
            return Err(SurfaceError::InvalidParameter {
                what: "angle",
                requirement: "in (0, 2 pi]",
                value: angle,
            });
        }
        let side = curve.control_points()[0].x.signum();
        if curve.control_points().iter().any(|p| p.x * side <= 0.0) {
            return Err(SurfaceError::CrossesAxis);
        }
        let (mut section, area) = Section::new(curve)?;
        section.reversed = area * side > 0.0;
        let angle = if angle >= TAU - 1e-12 { TAU } else { angle };
        Ok(Self { section, angle })
    }

    fn full_turn(&self) -> bool {
        self.angle == TAU
    }

    /// The closed solid: wall (`divisions_s >= 3` along the curve, `divisions_t` around) and,
    /// for less than a full turn, the two caps.
    ///
    /// # Errors
    /// [`SurfaceError::TooFewDivisions`], [`SurfaceError::NotSimple`], tessellation errors.
    pub fn solid(&self, divisions_s: u32, divisions_t: u32) -> Result<Mesh, SurfaceError> {
        let caps = if self.full_turn() {
            vec![]
        } else {
            let (sin, cos) = self.angle.sin_cos();
            vec![
                Cap {
                    row: 0,
                    plane_normal: DVec3::Z,
                    end: false,
                },
                Cap {
                    row: divisions_t as usize,
                    plane_normal: Axis::Y.rotate(DVec3::Z, cos, sin),
                    end: true,
                },
            ]
        };
        solid_mesh(self, &self.section, divisions_s, divisions_t, &caps)
    }
}

impl ParametricSurface for RotationalSweep {
    fn domain(&self) -> ParameterDomain {
        ParameterDomain {
            s: self.section.domain(),
            t: (0.0, self.angle),
        }
    }

    fn evaluate(&self, s: f64, t: f64) -> Result<SurfacePoint, SurfaceError> {
        self.domain().check(s, t)?;
        let (c, dc) = self.section.at(s)?;
        let (sin, cos) = t.sin_cos();
        let position = Axis::Y.rotate(lift(c), cos, sin);
        Ok(SurfacePoint {
            position,
            ds: Axis::Y.rotate(lift(dc), cos, sin),
            dt: DVec3::Y.cross(position),
        })
    }

    fn closed_in_s(&self) -> bool {
        true
    }

    fn closed_in_t(&self) -> bool {
        self.full_turn()
    }
}

/// The course's conical sweep (II.7.3): the region `C` moved towards the vertex `S` while
/// scaled about it: `p(s, t) = S + (1 - t) (C(s) - S)`, `t in [0, 1 - top_scale]`,
/// `dp/ds = (1 - t) C'(s)`, `dp/dt = S - C(s)`. `top_scale = 0` gives a cone with its apex at
/// `S`; `0 < top_scale < 1` a frustum whose top is `C` scaled by `top_scale` about `S`.
#[derive(Clone, Debug, PartialEq)]
pub struct ConicalSweep {
    section: Section,
    apex: DVec3,
    top_scale: f64,
}

impl ConicalSweep {
    /// The sweep of the closed curve `curve` towards `apex` (off the plane `z = 0`), stopped
    /// where the section is scaled by `top_scale in [0, 1)`.
    ///
    /// # Errors
    /// [`SurfaceError::NotClosed`], [`SurfaceError::NonFinite`],
    /// [`SurfaceError::InvalidParameter`].
    pub fn new(curve: BSplineCurve2, apex: DVec3, top_scale: f64) -> Result<Self, SurfaceError> {
        check_finite(apex, "the apex")?;
        if apex.z == 0.0 {
            return Err(SurfaceError::InvalidParameter {
                what: "z of the apex",
                requirement: "non-zero",
                value: 0.0,
            });
        }
        if !(0.0..1.0).contains(&top_scale) {
            return Err(SurfaceError::InvalidParameter {
                what: "top_scale",
                requirement: "in [0, 1)",
                value: top_scale,
            });
        }
        let (mut section, area) = Section::new(curve)?;
        section.reversed = area * apex.z < 0.0;
        Ok(Self {
            section,
            apex,
            top_scale,
        })
    }

    /// The closed solid: wall (`divisions_s >= 3` around, `divisions_t` towards the apex), the
    /// base cap and, for a frustum, the top cap.
    ///
    /// # Errors
    /// [`SurfaceError::TooFewDivisions`], [`SurfaceError::NotSimple`], tessellation errors.
    pub fn solid(&self, divisions_s: u32, divisions_t: u32) -> Result<Mesh, SurfaceError> {
        let mut caps = vec![Cap {
            row: 0,
            plane_normal: DVec3::Z,
            end: false,
        }];
        if self.top_scale > 0.0 {
            caps.push(Cap {
                row: divisions_t as usize,
                plane_normal: DVec3::Z,
                end: true,
            });
        }
        solid_mesh(self, &self.section, divisions_s, divisions_t, &caps)
    }
}

impl ParametricSurface for ConicalSweep {
    fn domain(&self) -> ParameterDomain {
        ParameterDomain {
            s: self.section.domain(),
            t: (0.0, 1.0 - self.top_scale),
        }
    }

    fn evaluate(&self, s: f64, t: f64) -> Result<SurfacePoint, SurfaceError> {
        self.domain().check(s, t)?;
        let (c, dc) = self.section.at(s)?;
        let c = lift(c);
        Ok(SurfacePoint {
            position: self.apex + (c - self.apex) * (1.0 - t),
            ds: lift(dc) * (1.0 - t),
            dt: self.apex - c,
        })
    }

    fn closed_in_s(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::test_support::point2;
    use crate::surface::test_support::*;
    use proptest::prelude::*;

    /// A closed cubic curve around `centre` from a star-shaped control polygon of `n` points.
    fn blob(centre: DVec2, radii: &[f64], clockwise: bool) -> BSplineCurve2 {
        let n = radii.len();
        let mut points: Vec<DVec2> = radii
            .iter()
            .enumerate()
            .map(|(i, &r)| {
                let a = TAU * i as f64 / n as f64;
                centre + DVec2::new(a.cos(), a.sin()) * r
            })
            .collect();
        if clockwise {
            points.reverse();
        }
        BSplineCurve2::periodic(&points, 4).unwrap()
    }

    fn radii() -> impl Strategy<Value = Vec<f64>> {
        proptest::collection::vec(0.5..2.0f64, 5..10)
    }

    #[test]
    fn ear_clipping_square_with_collinear_points() {
        let q: Vec<DVec2> = [
            (0.0, 0.0),
            (1.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (2.0, 2.0),
            (0.0, 2.0),
            (0.0, 1.0),
        ]
        .map(|(x, y)| DVec2::new(x, y))
        .to_vec();
        let t = triangulate_polygon(&q).unwrap();
        assert_eq!(t.len(), q.len() - 2);
        let area: f64 = t
            .iter()
            .map(|&[a, b, c]| orient(q[a], q[b], q[c]) / 2.0)
            .sum();
        assert_eq!(area, 4.0);
        assert!(t.iter().all(|&[a, b, c]| orient(q[a], q[b], q[c]) >= 0.0));
    }

    #[test]
    fn sweeps_reject_bad_input() {
        let open = BSplineCurve2::open_uniform(vec![DVec2::ZERO, DVec2::X, DVec2::Y], 3).unwrap();
        assert!(matches!(
            TranslationalSweep::new(open, DVec3::Z, 1.0),
            Err(SurfaceError::NotClosed { .. })
        ));
        let c = blob(DVec2::ZERO, &[1.0; 6], false);
        assert!(TranslationalSweep::new(c.clone(), DVec3::X, 1.0).is_err());
        assert!(TranslationalSweep::new(c.clone(), DVec3::Z, 0.0).is_err());
        assert!(TranslationalSweep::new(c.clone(), DVec3::NAN, 1.0).is_err());
        assert_eq!(
            RotationalSweep::new(c.clone(), TAU),
            Err(SurfaceError::CrossesAxis)
        );
        assert!(ConicalSweep::new(c.clone(), DVec3::new(0.0, 0.0, 1.0), 1.0).is_err());
        assert!(ConicalSweep::new(c, DVec3::ZERO, 0.0).is_err());
    }

    proptest! {
        #[test]
        fn translational_sweep_is_closed_and_outward(centre in point2(), r in radii(), cw: bool, dir in (-1.0..1.0f64, -1.0..1.0f64, prop_oneof![-2.0..-0.3f64, 0.3..2.0f64]), d in 0.1..5.0f64) {
            let sweep = TranslationalSweep::new(blob(centre, &r, cw), DVec3::new(dir.0, dir.1, dir.2), d).unwrap();
            let mesh = sweep.solid(24, 3).unwrap();
            mesh.validate().unwrap();
            assert_watertight(&mesh);
            prop_assert!(signed_volume(&mesh) > 0.0);
            assert_winding_matches_normals(&mesh);
            assert_normals_perpendicular(&sweep, 3);
            assert_partials_match_differences(&sweep, 3, 1e-5);
        }

        #[test]
        fn rotational_sweep_is_closed_and_outward(r in radii(), cw: bool, x in prop_oneof![-8.0..-3.0f64, 3.0..8.0f64], angle in prop_oneof![Just(TAU), 0.3..6.0f64]) {
            let sweep = RotationalSweep::new(blob(DVec2::new(x, 1.0), &r, cw), angle).unwrap();
            let mesh = sweep.solid(20, 16).unwrap();
            mesh.validate().unwrap();
            assert_watertight(&mesh);
            prop_assert!(signed_volume(&mesh) > 0.0);
            assert_winding_matches_normals(&mesh);
            assert_normals_perpendicular(&sweep, 3);
            assert_partials_match_differences(&sweep, 3, 1e-5);
        }

        #[test]
        fn conical_sweep_is_closed_and_outward(centre in point2(), r in radii(), cw: bool, apex in (-1.0..1.0f64, -1.0..1.0f64, prop_oneof![-3.0..-0.5f64, 0.5..3.0f64]), top in prop_oneof![Just(0.0), 0.1..0.9f64]) {
            let apex = DVec3::new(centre.x + apex.0, centre.y + apex.1, apex.2);
            let sweep = ConicalSweep::new(blob(centre, &r, cw), apex, top).unwrap();
            let mesh = sweep.solid(24, 4).unwrap();
            mesh.validate().unwrap();
            assert_watertight(&mesh);
            prop_assert!(signed_volume(&mesh) > 0.0);
            assert_winding_matches_normals(&mesh);
            assert_normals_perpendicular(&sweep, 3);
        }
    }
}
