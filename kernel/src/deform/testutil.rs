//! Test helpers shared by the deformation tests: finite differences and proptest strategies
//! built from the geometry (bounded boxes, rotations from axis and angle, lattices around
//! random parallelepipeds).

use glam::{DMat3, DVec3};
use proptest::prelude::*;

use super::barr::{Bend, Pinch, Taper, Translation, Twist};
use super::control::{BSpline, ControlFunction, Extension, Shape};
use super::cylindrical::CylindricalFfd;
use super::drag::{Falloff, PointDrag};
use super::enlt::{Enlt, EnltKind};
use super::ffd::{Ffd, Parallelepiped};
use super::{Axis, Deformation};

/// The proptest configuration of these tests: `cases` cases, no regression files written
/// (they would land outside this module's folder).
pub fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// `(f(x + h) - f(x - h)) / 2h`.
pub fn central_difference_1d(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (f(x + h) - f(x - h)) / (2.0 * h)
}

/// The Jacobian of `f` at `p` by central differences with step `h`.
pub fn central_difference(f: impl Fn(DVec3) -> DVec3, p: DVec3, h: f64) -> DMat3 {
    let col = |e: DVec3| (f(p + e * h) - f(p - e * h)) / (2.0 * h);
    DMat3::from_cols(col(DVec3::X), col(DVec3::Y), col(DVec3::Z))
}

/// Largest absolute entry of `a - b`.
pub fn max_diff(a: DMat3, b: DMat3) -> f64 {
    (a - b)
        .to_cols_array()
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
}

/// Largest absolute entry.
pub fn max_abs(a: DMat3) -> f64 {
    a.to_cols_array()
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
}

/// The central-difference Jacobian of `f` at `p` when `f` is smooth there (central differences
/// with steps `h` and `h/4` agree), else `None` (a kink: region ends, lattice faces, clamps).
pub fn smooth_jacobian(f: impl Fn(DVec3) -> DVec3, p: DVec3) -> Option<DMat3> {
    let coarse = central_difference(&f, p, 4e-5);
    let fine = central_difference(&f, p, 1e-5);
    (max_diff(coarse, fine) <= 1e-6 * (1.0 + max_abs(fine))).then_some(fine)
}

/// A point in `[-r, r]^3`.
pub fn point_in(r: f64) -> impl Strategy<Value = DVec3> {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// A unit vector (normalised point of a shell).
pub fn unit_vector() -> impl Strategy<Value = DVec3> {
    point_in(1.0).prop_filter_map("non-zero", |v| (v.length() > 0.1).then(|| v.normalize()))
}

/// A rotation from a random axis and angle.
pub fn rotation() -> impl Strategy<Value = DMat3> {
    (unit_vector(), -std::f64::consts::PI..std::f64::consts::PI)
        .prop_map(|(axis, angle)| DMat3::from_axis_angle(axis, angle))
}

/// An axis.
pub fn axis() -> impl Strategy<Value = Axis> {
    prop_oneof![Just(Axis::X), Just(Axis::Y), Just(Axis::Z)]
}

/// An extension.
pub fn extension() -> impl Strategy<Value = Extension> {
    prop_oneof![
        Just(Extension::Clamp),
        Just(Extension::Analytic),
        Just(Extension::Tangent)
    ]
}

/// A bounded shape with values of order `amp` around `centre`.
fn shape(centre: f64, amp: f64) -> impl Strategy<Value = Shape> {
    let v = move || (centre - amp)..(centre + amp);
    let d = move || -amp..amp;
    prop_oneof![
        v().prop_map(Shape::Constant),
        (v(), d()).prop_map(|(intercept, slope)| Shape::Linear { intercept, slope }),
        (v(), prop::collection::vec(d(), 1..4))
            .prop_map(|(c0, rest)| Shape::Polynomial(std::iter::once(c0).chain(rest).collect())),
        (d(), 0.2..2.0_f64, -3.0..3.0_f64).prop_map(move |(amplitude, frequency, phase)| {
            Shape::Sine {
                amplitude,
                frequency,
                phase,
                shift: centre,
            }
        }),
        (2..=4_usize, prop::collection::vec(v(), 4..8))
            .prop_map(|(k, values)| Shape::BSpline(BSpline::new(k, values).expect("valid"))),
    ]
}

/// A control function around `centre` with spread `amp`, with or without a domain in
/// `[-1.5, 1.5]`.
pub fn control_function(centre: f64, amp: f64) -> impl Strategy<Value = ControlFunction> {
    (
        shape(centre, amp),
        prop::option::of((-1.5..0.0_f64, 0.5..3.0_f64, extension())),
    )
        .prop_map(|(shape, domain)| {
            let f = ControlFunction::new(shape);
            match domain {
                Some((lo, w, e)) => f.on(lo, lo + w, e),
                None => f,
            }
        })
}

/// A control function around `centre` with spread `amp` on a domain in `[-1.5, 1.5]`, clamped
/// outside (bounded everywhere, unlike extrapolated polynomials and B-splines).
pub fn clamped_function(centre: f64, amp: f64) -> impl Strategy<Value = ControlFunction> {
    (shape(centre, amp), -1.5..0.0_f64, 0.5..3.0_f64)
        .prop_map(|(shape, lo, w)| ControlFunction::new(shape).on(lo, lo + w, Extension::Clamp))
}

/// A control function with values in about `[0.5, 1.5]` on `[-1.5, 1.5]` (clamped outside its
/// domain, B-splines by the convex hull of their values), for invertible tapers and pinches.
pub fn positive_function() -> impl Strategy<Value = ControlFunction> {
    prop_oneof![
        (0.5..1.5_f64).prop_map(ControlFunction::constant),
        (0.9..1.1_f64, -0.25..0.25_f64).prop_map(|(a, b)| ControlFunction::linear(a, b)),
        (0.0..0.4_f64, 0.2..2.0_f64).prop_map(|(amplitude, frequency)| ControlFunction::new(
            Shape::Sine {
                amplitude,
                frequency,
                phase: 0.3,
                shift: 1.0
            }
        )),
        (
            2..=4_usize,
            prop::collection::vec(0.5..1.5_f64, 4..8),
            -1.5..0.0_f64
        )
            .prop_map(|(k, values, lo)| ControlFunction::new(Shape::BSpline(
                BSpline::new(k, values).expect("valid")
            ))
            .on(lo, lo + 2.0, Extension::Clamp)),
    ]
}

/// A parallelepiped around `[-1, 1]^3`: a rotation times edges of length 1.5 to 3 with shear.
pub fn parallelepiped() -> impl Strategy<Value = Parallelepiped> {
    (
        rotation(),
        (1.5..3.0_f64, 1.5..3.0_f64, 1.5..3.0_f64),
        (-0.5..0.5_f64, -0.5..0.5_f64, -0.5..0.5_f64),
        point_in(0.3),
    )
        .prop_map(|(rot, (a, b, c), (x, y, z), shift)| {
            let s = rot * DVec3::new(a, 0.0, 0.0);
            let t = rot * DVec3::new(x, b, 0.0);
            let u = rot * DVec3::new(y, z, c);
            Parallelepiped {
                origin: shift - 0.5 * (s + t + u),
                s,
                t,
                u,
            }
        })
}

/// An FFD lattice with 1 to 4 divisions per axis and control points moved by up to `amp`.
pub fn ffd(amp: f64) -> impl Strategy<Value = Ffd> {
    (parallelepiped(), (1..=4_usize, 1..=4_usize, 1..=4_usize)).prop_flat_map(
        move |(frame, (l, m, n))| {
            let count = (l + 1) * (m + 1) * (n + 1);
            prop::collection::vec(point_in(1.0), count).prop_map(move |moves| {
                let base = Ffd::new(frame, [l, m, n]).expect("valid frame");
                let points = base
                    .points()
                    .iter()
                    .zip(&moves)
                    .map(|(p, d)| *p + *d * amp)
                    .collect();
                Ffd::from_points(frame, [l, m, n], points).expect("valid points")
            })
        },
    )
}

/// A cylindrical grid around a random axis with displacements up to `amp` (grid units).
pub fn cylindrical(amp: f64) -> impl Strategy<Value = CylindricalFfd> {
    (
        point_in(0.3),
        unit_vector(),
        1.0..2.0_f64,
        2.0..3.5_f64,
        (1..=3_usize, 3..=8_usize, 1..=3_usize),
    )
        .prop_flat_map(move |(centre, up, radius, height, (l, m, n))| {
            let count = (l + 1) * m * (n + 1);
            prop::collection::vec(point_in(1.0), count).prop_map(move |moves| {
                let base = CylindricalFfd::around(
                    centre - up * (0.5 * height),
                    up,
                    radius,
                    height,
                    [l, m, n],
                )
                .expect("valid grid");
                let points = base
                    .points()
                    .iter()
                    .zip(&moves)
                    .map(|(p, d)| *p + *d * amp)
                    .collect();
                CylindricalFfd::from_points(*base.frame(), [l, m, n], points).expect("valid points")
            })
        })
}

/// Any deformation, with bounded parameters.
pub fn deformation() -> impl Strategy<Value = Deformation> {
    let f = || control_function(1.0, 0.5);
    let small = || control_function(0.0, 0.8);
    prop_oneof![
        (axis(), f(), f()).prop_map(|(axis, f, g)| Deformation::Taper(Taper { axis, f, g })),
        (axis(), small()).prop_map(|(axis, f)| Deformation::Twist(Twist { axis, f })),
        (
            axis(),
            1..3_usize,
            -1.5..0.0_f64,
            0.0..2.0_f64,
            -1.0..1.0_f64,
            -1.2..1.2_f64
        )
            .prop_map(|(sel, shift, ymin, len, y0, k)| {
                Deformation::Bend(Bend {
                    selection: sel,
                    application: Axis::from_index(sel.index() + shift),
                    ymin,
                    ymax: ymin + len,
                    y0,
                    k,
                })
            }),
        (axis(), small(), small()).prop_map(|(axis, f, g)| Deformation::Translation(Translation {
            axis,
            f,
            g
        })),
        (axis(), -1.5..0.0_f64, 0.0..2.0_f64, f()).prop_map(|(axis, zmin, len, f)| {
            Deformation::Pinch(Pinch {
                axis,
                zmin,
                zmax: zmin + len,
                f,
            })
        }),
        (
            prop_oneof![
                Just(EnltKind::Translation),
                Just(EnltKind::Scaling),
                Just(EnltKind::Rotation)
            ],
            axis(),
            axis(),
            f()
        )
            .prop_map(|(kind, selection, application, f)| Deformation::Enlt(Enlt {
                kind,
                selection,
                application,
                f
            })),
        (
            point_in(1.0),
            point_in(0.5),
            0.8..2.5_f64,
            prop::option::of((0.5..3.0_f64, 0.5..3.0_f64))
        )
            .prop_map(|(a, d, radius, conv)| {
                let falloff = conv.map_or(Falloff::Uniform, |(u, v)| Falloff::Convergent { u, v });
                Deformation::PointDrag(PointDrag {
                    a,
                    target: a + d,
                    radius,
                    falloff,
                })
            }),
        ffd(0.3).prop_map(Deformation::Ffd),
        cylindrical(0.2).prop_map(Deformation::CylindricalFfd),
    ]
}
