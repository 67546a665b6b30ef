//! The imaginary grid (paper §2 and §6: "an imaginary grid of points is constructed which has
//! the same orientation as the surface"; "since the real world dimension of the DMC is
//! approximatively known and also the radius of the curvature is known, the real world
//! coordinates ... can be calculated"): the 3D centre of every module on a plane, a cylinder
//! or a sphere, from the symbol's real size, its module count and the radius.
//!
//! The paper does not say how a flat symbol is laid on a curved surface. We lay it by the
//! surface's exponential map at the symbol centre, which is what marking "with constant module
//! pitch along the surface" means: a point at surface coordinates `(s, t)` (arc lengths, `s`
//! along the columns, `t` up along the rows) lies at geodesic distance `sqrt(s^2 + t^2)` from
//! the centre in the direction `(s, t)`. In the code's local frame (origin at the symbol centre
//! on the surface, `z` the outward normal, the centre of curvature at `(0, 0, -R)`):
//!
//! - plane: `X = (s, t, 0)`;
//! - cylinder with its axis along `t` (the rows wrap around it):
//!   `X = (R sin(s/R), t, R cos(s/R) - R)`, exactly isometric (a label wrapped round a shaft);
//!   with the axis along `s`, swap the roles of `s` and `t`;
//! - sphere: with `rho = sqrt(s^2 + t^2)`,
//!   `X = (R sin(rho/R) s/rho, R sin(rho/R) t/rho, R cos(rho/R) - R)` (azimuthal equidistant:
//!   distances from the centre are kept, the edges bulge outward as the paper's spherical
//!   codes do, and opposite edges curve in opposite directions, Table 1).
//!
//! Module `(r, c)` of a `rows x cols` symbol (row 0 at the top, the clock track) with pitch
//! `p = symbol_size / cols` has its centre at `s = (c + 1/2 - cols/2) p`,
//! `t = (rows/2 - r - 1/2) p`.

use glam::DVec3;

/// Which way a cylinder's axis runs in the symbol.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum CylinderAxis {
    /// Along the symbol's columns (`t`): the rows wrap around the cylinder.
    #[default]
    AlongColumns,
    /// Along the symbol's rows (`s`): the columns wrap around.
    AlongRows,
}

/// The surface a symbol is marked on, in the code's local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Surface {
    /// The plane `z = 0`.
    Plane,
    /// A cylinder of radius `radius` tangent to `z = 0` at the origin.
    Cylinder {
        /// Radius (same unit as the symbol size).
        radius: f64,
        /// Axis direction.
        axis: CylinderAxis,
    },
    /// A sphere of radius `radius` tangent to `z = 0` at the origin.
    Sphere {
        /// Radius.
        radius: f64,
    },
}

/// `sin(x) / x`, exact to rounding near 0.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// `(1 - cos x) / x`, exact to rounding near 0.
fn versinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        x / 2.0
    } else {
        2.0 * (x / 2.0).sin().powi(2) / x
    }
}

impl Surface {
    /// The point at surface coordinates `(s, t)` (module docs).
    #[must_use]
    pub fn point(&self, s: f64, t: f64) -> DVec3 {
        match *self {
            Surface::Plane => DVec3::new(s, t, 0.0),
            Surface::Cylinder { radius, axis } => {
                let (a, b) = match axis {
                    CylinderAxis::AlongColumns => (s, t),
                    CylinderAxis::AlongRows => (t, s),
                };
                let u = a / radius;
                // R sin(a/R) = a sinc(u); R cos(a/R) - R = -a versinc(u).
                let (wrapped, along, z) = (a * sinc(u), b, -a * versinc(u));
                match axis {
                    CylinderAxis::AlongColumns => DVec3::new(wrapped, along, z),
                    CylinderAxis::AlongRows => DVec3::new(along, wrapped, z),
                }
            }
            Surface::Sphere { radius } => {
                let rho = s.hypot(t);
                let u = rho / radius;
                // R sin(rho/R) / rho = sinc(u); R cos(rho/R) - R = -rho versinc(u).
                let k = sinc(u);
                DVec3::new(s * k, t * k, -rho * versinc(u))
            }
        }
    }

    /// The outward unit normal at `(s, t)`.
    #[must_use]
    pub fn normal(&self, s: f64, t: f64) -> DVec3 {
        match *self {
            Surface::Plane => DVec3::Z,
            Surface::Cylinder { radius, axis } => {
                let c = DVec3::new(0.0, 0.0, -radius);
                let p = self.point(s, t) - c;
                match axis {
                    CylinderAxis::AlongColumns => DVec3::new(p.x, 0.0, p.z).normalize(),
                    CylinderAxis::AlongRows => DVec3::new(0.0, p.y, p.z).normalize(),
                }
            }
            Surface::Sphere { radius } => {
                (self.point(s, t) - DVec3::new(0.0, 0.0, -radius)).normalize()
            }
        }
    }

    /// The radius, `None` for the plane.
    #[must_use]
    pub fn radius(&self) -> Option<f64> {
        match *self {
            Surface::Plane => None,
            Surface::Cylinder { radius, .. } | Surface::Sphere { radius } => Some(radius),
        }
    }

    /// Largest geodesic distance from the centre on which the map is one to one (half the
    /// circumference on a cylinder and a sphere).
    #[must_use]
    pub fn max_extent(&self) -> f64 {
        self.radius()
            .map_or(f64::INFINITY, |r| std::f64::consts::PI * r)
    }
}

/// The module layout of a symbol: `rows x cols` modules of pitch `pitch` centred on the
/// origin of the surface coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ModuleGrid {
    /// Module rows.
    pub rows: usize,
    /// Module columns.
    pub cols: usize,
    /// Module pitch (symbol width / cols).
    pub pitch: f64,
}

impl ModuleGrid {
    /// The grid of a `rows x cols` symbol `symbol_size` wide.
    #[must_use]
    pub fn new(rows: usize, cols: usize, symbol_size: f64) -> Self {
        Self {
            rows,
            cols,
            pitch: symbol_size / cols as f64,
        }
    }

    /// Surface coordinates `(s, t)` of the centre of module `(r, c)`; fractional and
    /// out-of-range indices extrapolate (`r = -1` is the quiet-zone row above the symbol).
    #[must_use]
    pub fn st(&self, r: f64, c: f64) -> (f64, f64) {
        (
            (c + 0.5 - self.cols as f64 / 2.0) * self.pitch,
            (self.rows as f64 / 2.0 - r - 0.5) * self.pitch,
        )
    }

    /// The 3D centre of module `(r, c)` on `surface`.
    #[must_use]
    pub fn centre(&self, surface: &Surface, r: f64, c: f64) -> DVec3 {
        let (s, t) = self.st(r, c);
        surface.point(s, t)
    }

    /// Every module centre, row-major.
    #[must_use]
    pub fn centres(&self, surface: &Surface) -> Vec<DVec3> {
        (0..self.rows)
            .flat_map(|r| (0..self.cols).map(move |c| (r, c)))
            .map(|(r, c)| self.centre(surface, r as f64, c as f64))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn surfaces(radius: f64) -> [Surface; 4] {
        [
            Surface::Plane,
            Surface::Cylinder {
                radius,
                axis: CylinderAxis::AlongColumns,
            },
            Surface::Cylinder {
                radius,
                axis: CylinderAxis::AlongRows,
            },
            Surface::Sphere { radius },
        ]
    }

    proptest! {
        /// Every point lies on its surface, and the normal is the surface normal there
        /// (orthogonal to both central-difference tangents).
        #[test]
        fn points_on_surface_and_normals_orthogonal(
            radius in 0.5f64..50.0, s in -1.4f64..1.4, t in -1.4f64..1.4
        ) {
            let (s, t) = (s * radius, t * radius);
            for surf in surfaces(radius) {
                let p = surf.point(s, t);
                let c = DVec3::new(0.0, 0.0, -radius);
                let dist = match surf {
                    Surface::Plane => p.z.abs(),
                    Surface::Cylinder { axis: CylinderAxis::AlongColumns, .. } =>
                        (DVec3::new(p.x, 0.0, p.z) - DVec3::new(0.0, 0.0, c.z)).length() - radius,
                    Surface::Cylinder { .. } =>
                        (DVec3::new(0.0, p.y, p.z) - DVec3::new(0.0, 0.0, c.z)).length() - radius,
                    Surface::Sphere { .. } => (p - c).length() - radius,
                };
                prop_assert!(dist.abs() < 1e-9 * radius.max(1.0), "{surf:?}: off by {dist}");
                let h = 1e-5 * radius;
                let ds = (surf.point(s + h, t) - surf.point(s - h, t)) / (2.0 * h);
                let dt = (surf.point(s, t + h) - surf.point(s, t - h)) / (2.0 * h);
                let n = surf.normal(s, t);
                prop_assert!((n.length() - 1.0).abs() < 1e-12);
                prop_assert!(n.dot(ds).abs() < 1e-6 && n.dot(dt).abs() < 1e-6, "{surf:?}");
            }
        }

        /// The map keeps geodesic distance from the centre: the surface derivative along the
        /// radial direction has unit length (all surfaces), and on the cylinder the map is an
        /// isometry (both tangents unit and orthogonal).
        #[test]
        fn radial_arc_length_is_kept(
            radius in 0.5f64..50.0, s in -1.4f64..1.4, t in -1.4f64..1.4
        ) {
            let (s, t) = (s * radius, t * radius);
            let rho = s.hypot(t);
            prop_assume!(rho > 1e-3 * radius);
            let (ds, dt) = (s / rho, t / rho);
            let h = 1e-6 * radius;
            for surf in surfaces(radius) {
                let d = (surf.point(s + h * ds, t + h * dt) - surf.point(s - h * ds, t - h * dt))
                    / (2.0 * h);
                prop_assert!((d.length() - 1.0).abs() < 1e-6, "{surf:?}: |dX/drho| = {}", d.length());
            }
            for surf in &surfaces(radius)[..3] {
                let a = (surf.point(s + h, t) - surf.point(s - h, t)) / (2.0 * h);
                let b = (surf.point(s, t + h) - surf.point(s, t - h)) / (2.0 * h);
                prop_assert!((a.length() - 1.0).abs() < 1e-6 && (b.length() - 1.0).abs() < 1e-6);
                prop_assert!(a.dot(b).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn grid_centres_and_closed_forms() {
        let g = ModuleGrid::new(10, 10, 5.0);
        assert_eq!(g.st(0.0, 0.0), (-2.25, 2.25));
        assert_eq!(g.st(9.0, 9.0), (2.25, -2.25));
        // A quarter of the circumference along s on a cylinder of radius 2: 90 degrees round.
        let cyl = Surface::Cylinder {
            radius: 2.0,
            axis: CylinderAxis::AlongColumns,
        };
        let p = cyl.point(std::f64::consts::PI, 0.7);
        assert!((p - DVec3::new(2.0, 0.7, -2.0)).length() < 1e-12, "{p}");
        let sph = Surface::Sphere { radius: 3.0 };
        let p = sph.point(0.0, -1.5 * std::f64::consts::PI);
        assert!((p - DVec3::new(0.0, -3.0, -3.0)).length() < 1e-12, "{p}");
        assert_eq!(g.centres(&Surface::Plane).len(), 100);
    }
}
