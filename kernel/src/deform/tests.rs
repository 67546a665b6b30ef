//! Properties of the deformations (course V, thesis 2.4): Jacobians against central
//! differences, Barr's normals against deformed tangents, the course's determinants, inverses,
//! identities, FFD precision, volume, stacks and hierarchies; plus literal examples with the
//! course's formulas written out by hand.

use std::f64::consts::{FRAC_PI_2, PI};

use glam::{DMat3, DVec3, Vec3};
use proptest::prelude::*;

use super::anim::{
    DeformationSpec, EntrySpec, FunctionSpec, Input, Node, Param, ShapeSpec, TimeFunction,
};
use super::barr::{Bend, Pinch, Taper, Translation, Twist};
use super::control::{BSpline, ControlFunction, Extension, Shape};
use super::cylindrical::CylindricalFfd;
use super::drag::{Falloff, PointDrag};
use super::enlt::{Enlt, EnltKind};
use super::ffd::{Ffd, Parallelepiped};
use super::gpu::{deform_vertex, GpuStack};
use super::testutil::*;
use super::*;
use crate::mesh::{subdivided_cube, Mesh};

fn close3(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).abs().max_element() <= tol * (1.0 + b.abs().max_element())
}

/// Whether two cylindrical control points `(r, a, h)` are the same to `tol`: radius and height
/// within `tol`, the arc `|r| da` within `tol` and the angle not wrapped. Near the axis the
/// angle of a point is ill-conditioned (world rounding of 1e-16 turns a point at r = 1e-8 by
/// 1e-8), so the angle alone is compared through its arc.
fn same_cylindrical_point(a: DVec3, b: DVec3, tol: f64) -> bool {
    let scale = 1.0 + b.abs().max_element();
    let da = (a.y - b.y).abs();
    (a.x - b.x).abs() <= tol * scale
        && (a.z - b.z).abs() <= tol * scale
        && da * a.x.abs() <= tol * scale
        && da < 1e-3
}

fn stack_of(d: Deformation) -> ResolvedStack {
    ResolvedStack::composition(vec![d]).expect("valid deformation")
}

proptest! {
    #![proptest_config(config(512))]

    #[test]
    fn jacobian_matches_central_difference(d in deformation(), p in point_in(1.5)) {
        prop_assert_eq!(d.validate(), Ok(()));
        let Some(fd) = smooth_jacobian(|q| d.map(q), p) else { return Ok(()) };
        let j = d.jacobian(p);
        prop_assert!(max_diff(j, fd) <= 1e-5 * (1.0 + max_abs(fd)), "{d:?}\nat {p}: J = {j}\ncentral difference {fd}");
    }

    #[test]
    fn lattice_jacobians_match_central_difference_inside(ffd in ffd(0.3), grid in cylindrical(0.25), l in point_in(0.49), c in (0.15..0.98_f64, 0.0..1.0_f64, 0.02..0.98_f64)) {
        // Points inside the lattices (where they deform), away from the faces and the axis
        // (where the polar map curves fast).
        let p = ffd.frame().world(l + DVec3::splat(0.5));
        let fd = smooth_jacobian(|q| ffd.map(q), p).expect("smooth inside the lattice");
        prop_assert!(max_diff(ffd.jacobian(p), fd) <= 1e-5 * (1.0 + max_abs(fd)), "FFD at {p}: {} vs {fd}", ffd.jacobian(p));
        let [gl, gm, gn] = grid.divisions();
        let q = grid.world(DVec3::new(c.0 * gl as f64, c.1 * gm as f64, c.2 * gn as f64));
        let fd = smooth_jacobian(|x| grid.map(x), q).expect("smooth inside the grid");
        prop_assert!(max_diff(grid.jacobian(q), fd) <= 1e-5 * (1.0 + max_abs(fd)), "cylindrical at {q}: {} vs {fd}", grid.jacobian(q));
    }

    #[test]
    fn normal_transform_is_perpendicular_to_deformed_tangents(d in deformation(), p in point_in(1.5), n in unit_vector(), t in unit_vector()) {
        // A surface through p with normal n: tangent t projected on its plane.
        let t = t - n * t.dot(n);
        prop_assume!(t.length() > 0.1);
        let t = t.normalize();
        let h = 1e-6;
        let tangent = (d.map(p + t * h) - d.map(p - t * h)) / (2.0 * h);
        let Some(_) = smooth_jacobian(|q| d.map(q), p) else { return Ok(()) };
        let normal = d.normal(p, n);
        let scale = normal.length() * tangent.length();
        prop_assume!(scale > 1e-6);
        prop_assert!(normal.dot(tangent).abs() <= 1e-6 * scale.max(1.0), "{d:?} at {p}: N . t' = {}", normal.dot(tangent));
    }

    #[test]
    fn stack_jacobian_matches_central_difference(steps in prop::collection::vec((deformation(), any::<bool>()), 1..4), p in point_in(1.2)) {
        let stack = ResolvedStack::new(steps.into_iter().map(|(deformation, actualize)| Step { deformation, actualize }).collect()).expect("valid");
        let Some(fd) = smooth_jacobian(|q| stack.apply(q).0, p) else { return Ok(()) };
        let j = stack.apply(p).1;
        prop_assert!(max_diff(j, fd) <= 1e-5 * (1.0 + max_abs(fd)), "{stack:?}\nat {p}: J = {j}\ncentral difference {fd}");
    }

    #[test]
    fn twist_and_translation_have_unit_determinant(axis in axis(), f in control_function(0.0, 1.0), g in control_function(0.0, 1.0), p in point_in(2.0)) {
        let twist = Twist { axis, f: f.clone() };
        prop_assert!((twist.jacobian(p).determinant() - 1.0).abs() < 1e-12);
        let translation = Translation { axis, f, g };
        prop_assert!((translation.jacobian(p).determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn taper_determinant_is_f_times_g(axis in axis(), f in control_function(1.0, 1.0), g in control_function(1.0, 1.0), p in point_in(2.0)) {
        let z = p[axis.index()];
        let expected = f.value(z) * g.value(z);
        let taper = Taper { axis, f, g };
        prop_assert!((taper.jacobian(p).determinant() - expected).abs() < 1e-12 * (1.0 + expected.abs()));
    }

    #[test]
    fn pinch_determinant_is_f_squared_inside_and_one_outside(axis in axis(), f in control_function(1.0, 0.5), zmin in -1.0..0.0_f64, len in 0.0..1.0_f64, p in point_in(2.0)) {
        let z = p[axis.index()];
        let pinch = Pinch { axis, zmin, zmax: zmin + len, f: f.clone() };
        let expected = if (zmin..=zmin + len).contains(&z) { f.value(z).powi(2) } else { 1.0 };
        prop_assert!((pinch.jacobian(p).determinant() - expected).abs() < 1e-12 * (1.0 + expected));
    }

    #[test]
    fn bend_determinant_is_one_minus_kz_inside_and_one_outside(ymin in -1.5..0.0_f64, len in 0.0..2.0_f64, y0 in -1.0..1.0_f64, k in -2.0..2.0_f64, p in point_in(2.0)) {
        let bend = Bend::new(ymin, ymin + len, y0, k);
        let inside = (ymin..=ymin + len).contains(&p.y);
        let expected = if inside { 1.0 - k * p.z } else { 1.0 };
        prop_assert!((bend.jacobian(p).determinant() - expected).abs() < 1e-12 * (1.0 + expected.abs()), "det {} vs {expected}", bend.jacobian(p).determinant());
    }

    #[test]
    fn inverse_after_map_is_identity(
        axis in axis(), f in positive_function(), g in positive_function(), angle in clamped_function(0.0, 1.5), shift in clamped_function(0.0, 1.0),
        ymin in -1.5..0.0_f64, len in 0.0..1.5_f64, y0 in -1.0..1.0_f64, k in -1.0..1.0_f64, zmin in -1.0..0.0_f64,
        enlt_axes in (axis(), axis()), p in point_in(1.5),
    ) {
        let mut invertible = vec![
            Deformation::Taper(Taper { axis, f: f.clone(), g: g.clone() }),
            Deformation::Twist(Twist { axis, f: angle.clone() }),
            Deformation::Translation(Translation { axis, f: shift.clone(), g: angle.clone() }),
            Deformation::Pinch(Pinch { axis, zmin, zmax: zmin + 1.0, f: f.clone() }),
            Deformation::Enlt(Enlt { kind: EnltKind::Rotation, selection: axis, application: axis, f: angle.clone() }),
        ];
        let (sel, app) = enlt_axes;
        if sel != app {
            invertible.push(Deformation::Enlt(Enlt { kind: EnltKind::Translation, selection: sel, application: app, f: shift.clone() }));
            invertible.push(Deformation::Enlt(Enlt { kind: EnltKind::Scaling, selection: sel, application: app, f: f.clone() }));
        }
        // The bend's inverse: on the side 1 - k z > 0, with a total bend angle below pi.
        if 1.0 - k * p.z > 0.05 {
            invertible.push(Deformation::Bend(Bend::new(ymin, ymin + len, y0, k)));
        }
        for d in &invertible {
            let q = d.map(p);
            let back = d.inverse(q);
            prop_assert!(back.is_some_and(|b| close3(b, p, 1e-9)), "{d:?}: {p} -> {q} -> {back:?}");
        }
        // Barr's composition of them inverts in reverse order (without the bend, whose
        // inverse needs 1 - k z > 0 at the point it receives).
        invertible.retain(|d| !matches!(d, Deformation::Bend(_)));
        // Rounding scales with the largest intermediate point (extrapolated B-splines grow).
        let largest = invertible.iter().scan(p, |q, d| { *q = d.map(*q); Some(q.abs().max_element()) }).fold(1.0, f64::max);
        let stack = ResolvedStack::composition(invertible).expect("valid");
        let back = stack.inverse(stack.map(p));
        prop_assert!(back.is_some_and(|b| (b - p).abs().max_element() <= 1e-12 * largest), "stack: {p} -> {back:?} (largest {largest})");
    }

    #[test]
    fn identity_parameters_give_identity(axis in axis(), sel in axis(), p in point_in(2.0), ymin in -1.0..0.0_f64, y0 in -1.0..1.0_f64, a in point_in(1.0), frame in parallelepiped()) {
        let one = ControlFunction::constant(1.0);
        let zero = ControlFunction::constant(0.0);
        let identities = [
            Deformation::Taper(Taper { axis, f: one.clone(), g: one.clone() }),
            Deformation::Twist(Twist { axis, f: zero.clone() }),
            Deformation::Bend(Bend::new(ymin, ymin + 1.0, y0, 0.0)),
            Deformation::Translation(Translation { axis, f: zero.clone(), g: zero.clone() }),
            Deformation::Pinch(Pinch { axis, zmin: -1.0, zmax: 1.0, f: one.clone() }),
            Deformation::Enlt(Enlt { kind: EnltKind::Translation, selection: sel, application: axis, f: zero.clone() }),
            Deformation::Enlt(Enlt { kind: EnltKind::Scaling, selection: sel, application: axis, f: one }),
            Deformation::Enlt(Enlt { kind: EnltKind::Rotation, selection: sel, application: axis, f: zero }),
            Deformation::PointDrag(PointDrag { a, target: a, radius: 1.0, falloff: Falloff::Uniform }),
            Deformation::Ffd(Ffd::new(frame, [3, 2, 4]).expect("valid")),
        ];
        for d in &identities {
            prop_assert!(close3(d.map(p), p, 1e-12), "{d:?}: {p} -> {}", d.map(p));
            prop_assert!(max_diff(d.jacobian(p), DMat3::IDENTITY) < 1e-11, "{d:?}: J = {}", d.jacobian(p));
        }
    }

    #[test]
    fn undisplaced_lattice_is_identity(frame in parallelepiped(), dims in (1..=6_usize, 1..=6_usize, 1..=6_usize), l in point_in(0.5)) {
        let ffd = Ffd::new(frame, [dims.0, dims.1, dims.2]).expect("valid");
        let p = frame.world(l + DVec3::splat(0.5));
        prop_assert!(close3(ffd.map(p), p, 1e-12), "{p} -> {}", ffd.map(p));
        prop_assert!(max_diff(ffd.jacobian(p), DMat3::IDENTITY) < 1e-10);
        // Local coordinates by the course's cross-product formulas invert P0 + sS + tT + uU.
        prop_assert!(close3(frame.local(p), l + DVec3::splat(0.5), 1e-12));
    }

    #[test]
    fn affinely_displaced_lattice_gives_the_affine_map(ffd in ffd(0.0), rot in rotation(), scale in point_in(1.0), shift in point_in(2.0), l in point_in(0.5)) {
        // An affine map x -> A x + b with A = R diag(1.5 + scale).
        let a = rot * DMat3::from_diagonal(scale + DVec3::splat(1.5));
        let affine = |x: DVec3| a * x + shift;
        let moved = Ffd::from_points(*ffd.frame(), ffd.divisions(), ffd.points().iter().map(|&p| affine(p)).collect()).expect("valid");
        let p = ffd.frame().world(l + DVec3::splat(0.5));
        prop_assert!(close3(moved.map(p), affine(p), 1e-11), "{} vs {}", moved.map(p), affine(p));
        prop_assert!(max_diff(moved.jacobian(p), a) < 1e-10, "J = {} vs {a}", moved.jacobian(p));
    }

    #[test]
    fn global_deformation_of_control_points_acts_through_the_lattice(ffd in ffd(0.0), angle in -PI..PI, axis in axis(), l in point_in(0.5)) {
        // Course V.6 with a constant rotation (an affine map): the FFD of the rotated control
        // points is the rotation.
        let rotation = Enlt { kind: EnltKind::Rotation, selection: axis, application: axis, f: ControlFunction::constant(angle) };
        let moved = ffd.deformed_by(&rotation).expect("finite");
        let p = ffd.frame().world(l + DVec3::splat(0.5));
        prop_assert!(close3(moved.map(p), rotation.map(p), 1e-11));
    }

    #[test]
    fn undisplaced_cylindrical_grid_is_identity(centre in point_in(1.0), up in unit_vector(), radius in 0.5..3.0_f64, height in 0.5..3.0_f64, dims in (1..=4_usize, 3..=12_usize, 1..=4_usize), c in (0.0..1.0_f64, 0.0..1.0_f64, 0.0..1.0_f64)) {
        let grid = CylindricalFfd::around(centre, up, radius, height, [dims.0, dims.1, dims.2]).expect("valid");
        // A point inside the cylinder, from fractions of radius, turn and height.
        let p = grid.world(DVec3::new(c.0 * dims.0 as f64, c.1 * dims.1 as f64, c.2 * dims.2 as f64));
        // Stated tolerance: 1e-12 of the cylinder's size (the polar round trip's rounding).
        prop_assert!(close3(grid.map(p), p, 1e-12 * (radius + height)), "{p} -> {}", grid.map(p));
        prop_assert!(max_diff(grid.jacobian(p), DMat3::IDENTITY) < 1e-9, "J = {}", grid.jacobian(p));
        let axis_point = centre + up * (c.2 * height);
        prop_assert!(close3(grid.map(axis_point), axis_point, 1e-12 * (radius + height)));
        prop_assert!(max_diff(grid.jacobian(axis_point), DMat3::IDENTITY) < 1e-9);
    }

    #[test]
    fn cylindrical_grid_deformed_by_the_identity_is_unchanged(grid in cylindrical(0.3)) {
        // Course V.6 with an identity map: every control point comes back where it was, those
        // of the radial layer on the axis included (their angle is undefined there).
        let identity = Twist { axis: Axis::Z, f: ControlFunction::constant(0.0) };
        let same = grid.deformed_by(&identity).expect("finite");
        for (a, b) in grid.points().iter().zip(same.points()) {
            prop_assert!(same_cylindrical_point(*a, *b, 1e-9), "{a} -> {b}");
        }
    }

    #[test]
    fn cylindrical_grid_wraps_around_the_angle(grid in cylindrical(0.3), r in 0.0..1.0_f64, h in 0.0..1.0_f64, eps in 1e-9..1e-6_f64) {
        // Continuity across a = 0 (= m): points just before and after the seam map close.
        let [l, m, n] = grid.divisions();
        let (rr, hh) = (r * l as f64, h * n as f64);
        let before = grid.map(grid.world(DVec3::new(rr, m as f64 - eps, hh)));
        let after = grid.map(grid.world(DVec3::new(rr, eps, hh)));
        prop_assert!((before - after).length() < 1e-4, "{before} vs {after}");
    }

    #[test]
    fn twist_preserves_signed_volume_of_closed_mesh(f in control_function(0.0, 0.5), axis in axis()) {
        // det J = 1, so the exact twisted solid keeps its volume. The tessellation's flat
        // triangles lose about (theta' h)^2 / 6 of it (measured with linear twists), so the
        // stated tolerance is (max |theta'| h)^2 / 4 on the unit cube, with h = 1/24.
        let h = 1.0 / 24.0;
        let cube = subdivided_cube(DVec3::ZERO, 1.0, 25, 25, 25).expect("valid cube");
        let slope = (0..=1000).map(|i| f.eval(f64::from(i) / 1000.0 - 0.5).1.abs()).fold(0.0, f64::max);
        let twisted = stack_of(Deformation::Twist(Twist { axis, f })).deform_mesh(&cube).expect("valid mesh");
        let (v0, v1) = (cube.signed_volume(), twisted.signed_volume());
        prop_assert!((v1 - v0).abs() <= 0.25 * (slope * h).powi(2) * v0 + 1e-6, "volume {v0} -> {v1}, max slope {slope}");
    }

    #[test]
    fn taper_is_two_enlt_scalings_with_the_same_selection_axis(axis in axis(), f in control_function(1.0, 0.5), g in control_function(1.0, 0.5), p in point_in(1.5)) {
        // Thesis 2.4.1: the taper along z is the scaling of x by f(z) then of y by g(z),
        // both reading z from the initial list.
        let [a, b, _] = axis.course_frame();
        let steps = vec![
            Step { deformation: Deformation::Enlt(Enlt { kind: EnltKind::Scaling, selection: axis, application: Axis::from_index(a), f: f.clone() }), actualize: false },
            Step { deformation: Deformation::Enlt(Enlt { kind: EnltKind::Scaling, selection: axis, application: Axis::from_index(b), f: g.clone() }), actualize: false },
        ];
        let enlt = ResolvedStack::new(steps).expect("valid");
        let taper = Taper { axis, f, g };
        prop_assert!(close3(enlt.map(p), taper.map(p), 1e-14));
        prop_assert!(max_diff(enlt.jacobian(p), taper.jacobian(p)) < 1e-12);
    }

    #[test]
    fn f32_twin_matches_the_f64_reference(steps in prop::collection::vec((deformation(), any::<bool>()), 1..4), p in point_in(1.2), n in unit_vector()) {
        let stack = ResolvedStack::new(steps.into_iter().map(|(deformation, actualize)| Step { deformation, actualize }).collect()).expect("valid");
        let (q, j) = stack.apply(p);
        let gpu = GpuStack::new(&stack).expect("encodable");
        let (q32, n32) = deform_vertex(&gpu.records, &gpu.data, p.as_vec3().to_array(), n.as_vec3().to_array());
        // Skip points where f32 rounding can flip a branch (region ends, lattice faces).
        prop_assume!(smooth_jacobian(|x| stack.apply(x).0, p).is_some());
        let scale = 1.0 + max_abs(j);
        prop_assert!(close3(Vec3::from(q32).as_dvec3(), q, 2e-5 * scale), "{q32:?} vs {q}");
        let normal = (cofactor(j) * n).normalize_or_zero();
        let cond = max_abs(j) * max_abs(j.inverse()).min(1e6);
        prop_assume!(normal != DVec3::ZERO && cond < 1e3);
        prop_assert!((Vec3::from(n32).as_dvec3() - normal).length() < 1e-4 * cond, "{n32:?} vs {normal}");
    }
}

#[test]
fn twisted_volume_error_is_the_tessellation_error() {
    // Halving the grid step quarters the volume lost by a linear twist: the loss is the
    // O(h^2) chord error, not a change of the solid's volume.
    let loss = |n: u32| {
        let cube = subdivided_cube(DVec3::ZERO, 1.0, n, n, n).expect("valid cube");
        let twisted = stack_of(Deformation::Twist(Twist {
            axis: Axis::Z,
            f: ControlFunction::linear(0.3, 1.5),
        }))
        .deform_mesh(&cube)
        .expect("valid");
        cube.signed_volume() - twisted.signed_volume()
    };
    let (coarse, fine) = (loss(13), loss(25));
    assert!(
        fine > 0.0 && (coarse / fine - 4.0).abs() < 0.05,
        "losses {coarse} and {fine}"
    );
}

#[test]
fn course_formulas_by_hand() {
    let p = DVec3::new(0.3, -0.7, 0.4);
    let (x, y, z) = (p.x, p.y, p.z);
    // Taper: x' = f(z) x, y' = g(z) y with f(z) = 1 + z, g(z) = 2 - z.
    let taper = Taper {
        axis: Axis::Z,
        f: ControlFunction::linear(1.0, 1.0),
        g: ControlFunction::linear(2.0, -1.0),
    };
    assert!(close3(
        taper.map(p),
        DVec3::new((1.0 + z) * x, (2.0 - z) * y, z),
        1e-15
    ));
    // Twist: theta = 0.9 z, counter-clockwise about +z.
    let twist = Twist {
        axis: Axis::Z,
        f: ControlFunction::linear(0.0, 0.9),
    };
    let t = 0.9 * z;
    assert!(close3(
        twist.map(p),
        DVec3::new(x * t.cos() - y * t.sin(), x * t.sin() + y * t.cos(), z),
        1e-15
    ));
    // A quarter turn takes +x to +y (right-handed about the selection axis), for each axis.
    for (axis, from, to) in [
        (Axis::Z, DVec3::X, DVec3::Y),
        (Axis::X, DVec3::Y, DVec3::Z),
        (Axis::Y, DVec3::Z, DVec3::X),
    ] {
        let quarter = Twist {
            axis,
            f: ControlFunction::constant(FRAC_PI_2),
        };
        assert!(close3(quarter.map(from), to, 1e-15), "{axis:?}");
    }
    // Bend: region [-0.5, 0.5], y0 = 0, k = 0.8; inside and beyond ymax (course V.3.2.3).
    let (k, y0, ymax) = (0.8, 0.0, 0.5);
    let bend = Bend::new(-0.5, ymax, y0, k);
    let inside = DVec3::new(0.2, 0.3, 0.1);
    let th = k * (inside.y - y0);
    let expect_in = DVec3::new(
        0.2,
        -th.sin() * (inside.z - 1.0 / k) + y0,
        th.cos() * (inside.z - 1.0 / k) + 1.0 / k,
    );
    assert!(close3(bend.map(inside), expect_in, 1e-14));
    let beyond = DVec3::new(0.2, 1.1, 0.1);
    let th = k * (ymax - y0);
    let expect_out = DVec3::new(
        0.2,
        -th.sin() * (beyond.z - 1.0 / k) + y0 + th.cos() * (beyond.y - ymax),
        th.cos() * (beyond.z - 1.0 / k) + 1.0 / k + th.sin() * (beyond.y - ymax),
    );
    assert!(close3(bend.map(beyond), expect_out, 1e-14));
    // Translation: T = (f(z), g(z), 0).
    let tr = Translation {
        axis: Axis::Z,
        f: ControlFunction::linear(0.1, 2.0),
        g: ControlFunction::constant(-0.5),
    };
    assert!(close3(
        tr.map(p),
        DVec3::new(x + 0.1 + 2.0 * z, y - 0.5, z),
        1e-15
    ));
    // Pinch on [0, 0.5] with f(z) = 1 - z: inside scaled, outside untouched.
    let pinch = Pinch {
        axis: Axis::Z,
        zmin: 0.0,
        zmax: 0.5,
        f: ControlFunction::linear(1.0, -1.0),
    };
    assert!(close3(pinch.map(p), DVec3::new(0.6 * x, 0.6 * y, z), 1e-15));
    assert_eq!(pinch.map(DVec3::new(x, y, 0.7)), DVec3::new(x, y, 0.7));
    // Drag: A = 0 to A' = (0, 0, 1), R = 2; M at distance 1.
    let (a, target, m) = (DVec3::ZERO, DVec3::Z, DVec3::new(1.0, 0.0, 0.0));
    let uniform = PointDrag {
        a,
        target,
        radius: 2.0,
        falloff: Falloff::Uniform,
    };
    assert!(close3(uniform.map(m), m + 0.5 * (target - a), 1e-15));
    let convergent = PointDrag {
        a,
        target,
        radius: 2.0,
        falloff: Falloff::Convergent { u: 2.0, v: 3.0 },
    };
    assert!(close3(
        convergent.map(m),
        m + (1.0 - 0.25_f64).powi(3) * (target - m),
        1e-15
    ));
    assert_eq!(convergent.map(a), target, "A goes to A'");
    assert_eq!(
        uniform.map(DVec3::new(2.0, 0.0, 0.0)),
        DVec3::new(2.0, 0.0, 0.0),
        "the border stays"
    );
}

#[test]
fn ffd_matches_bernstein_by_hand() {
    // One moved control point of a 2x1x1 lattice on the unit cube: X = P + B_{2,1}(s) B_{1,1}(t)
    // B_{1,0}(u) delta.
    let frame = Parallelepiped::axis_aligned(DVec3::ZERO, DVec3::ONE);
    let mut ffd = Ffd::new(frame, [2, 1, 1]).expect("valid");
    let delta = DVec3::new(0.1, -0.2, 0.3);
    assert!(ffd.set_point(1, 1, 0, DVec3::new(0.5, 1.0, 0.0) + delta));
    assert!(!ffd.set_point(3, 0, 0, DVec3::ZERO), "out of range");
    let p = DVec3::new(0.3, 0.6, 0.2);
    let weight = 2.0 * 0.3 * 0.7 * 0.6 * 0.8;
    assert!(close3(ffd.map(p), p + weight * delta, 1e-15));
    // A skewed frame: local coordinates by the cross products.
    let skew = Parallelepiped {
        origin: DVec3::new(1.0, 2.0, 3.0),
        s: DVec3::new(2.0, 0.0, 0.0),
        t: DVec3::new(1.0, 1.0, 0.0),
        u: DVec3::new(0.0, 1.0, 3.0),
    };
    let l = DVec3::new(0.25, 0.5, 0.75);
    assert!(close3(skew.local(skew.world(l)), l, 1e-15));
    // Outside the lattice nothing moves.
    assert_eq!(
        ffd.map(DVec3::new(1.5, 0.5, 0.5)),
        DVec3::new(1.5, 0.5, 0.5)
    );
    assert_eq!(ffd.jacobian(DVec3::new(-0.1, 0.5, 0.5)), DMat3::IDENTITY);
}

#[test]
fn cylindrical_grid_moves_by_the_blended_displacement() {
    // Pushing every control point of the outer radial layer outwards by 0.5 grid units moves a
    // point on that layer by 0.5 radially (B-spline partition of unity along a and h).
    let mut grid =
        CylindricalFfd::around(DVec3::ZERO, DVec3::Z, 2.0, 2.0, [2, 8, 2]).expect("valid");
    let [l, m, n] = grid.divisions();
    for j in 0..m {
        for k in 0..=n {
            assert!(grid.set_point(l, j, k, DVec3::new(l as f64 + 0.5, j as f64, k as f64)));
        }
    }
    // At r = l the cubic blend of layers l-1, l, l+1 (phantom 2 D_l - D_{l-1}) is D_l.
    let on_layer = grid.world(DVec3::new(2.0, 1.3, 0.7));
    let moved = grid.map(on_layer);
    let radial = DVec3::new(on_layer.x, on_layer.y, 0.0).normalize();
    assert!(
        close3(moved, on_layer + radial * 0.5, 1e-12),
        "{on_layer} -> {moved}"
    );
    // Out of the grid (beyond the radius or the height) nothing moves.
    let outside = DVec3::new(2.5, 0.0, 1.0);
    assert_eq!(grid.map(outside), outside);
}

#[test]
fn twisted_box_matches_directly_tessellated_twist() {
    // Deform a subdivided box with theta = k z, and tessellate the same shape directly: the
    // closed-form twist applied to the grid positions, normals from the closed-form partial
    // derivatives of the twisted faces.
    let k = 1.3;
    let twist_point = |p: DVec3| {
        let t = k * p.z;
        DVec3::new(
            p.x * t.cos() - p.y * t.sin(),
            p.x * t.sin() + p.y * t.cos(),
            p.z,
        )
    };
    // d/dv of the twisted point along the direction v.
    let twist_derivative = |p: DVec3, v: DVec3| {
        let t = k * p.z;
        let (s, c) = t.sin_cos();
        DVec3::new(v.x * c - v.y * s, v.x * s + v.y * c, v.z)
            + v.z * k * DVec3::new(-p.x * s - p.y * c, p.x * c - p.y * s, 0.0)
    };
    let cube = subdivided_cube(DVec3::new(0.1, -0.2, 0.3), 1.5, 7, 9, 13).expect("valid cube");
    let stack = stack_of(Deformation::Twist(Twist {
        axis: Axis::Z,
        f: ControlFunction::linear(0.0, k),
    }));
    let deformed = stack.deform_mesh(&cube).expect("valid mesh");
    let direct = Mesh {
        positions: cube
            .positions
            .iter()
            .map(|p| twist_point(p.as_dvec3()).as_vec3())
            .collect(),
        ..cube.clone()
    };
    let discrete = direct.vertex_normals();
    for (i, (p, n0)) in cube.positions.iter().zip(&cube.normals).enumerate() {
        let (p, n0) = (p.as_dvec3(), n0.as_dvec3());
        assert!(
            (deformed.positions[i].as_dvec3() - direct.positions[i].as_dvec3()).length() < 1e-6,
            "vertex {i}"
        );
        // Face tangents t1, t2 with t1 x t2 = n0 (the outward face normal).
        let t1 = n0.any_orthonormal_vector();
        let t2 = n0.cross(t1);
        let analytic = twist_derivative(p, t1)
            .cross(twist_derivative(p, t2))
            .normalize();
        let got = deformed.normals[i].as_dvec3();
        assert!(
            (got - analytic).length() < 1e-6,
            "vertex {i}: {got} vs {analytic}"
        );
        // The directly tessellated mesh's averaged face normals agree to the tessellation error.
        assert!(
            got.dot(discrete[i].as_dvec3()) > 0.98,
            "vertex {i}: {got} vs discrete {}",
            discrete[i]
        );
    }
}

/// The thesis' squash-and-stretch cube (A.4.1) with one clock frequency for both functions.
fn squash_and_stretch() -> Stack {
    let sine = |amplitude: f64, shift: f64| TimeFunction {
        input: Input::Clock,
        function: FunctionSpec::new(ShapeSpec::Sine {
            amplitude: amplitude.into(),
            frequency: 1.0.into(),
            phase: 0.0.into(),
            shift: shift.into(),
        })
        .on(0.0, 1.0, Extension::Analytic),
    };
    let bspline = |values: Vec<f64>, ordinates: [Param; 2]| {
        FunctionSpec::new(ShapeSpec::BSpline {
            order: values.len(),
            values: values.into_iter().map(Param::Value).collect(),
            ordinates: Some(ordinates),
        })
        .on(0.0, 100.0, Extension::Clamp)
    };
    let translation = bspline(vec![0.0, 1.0], [0.0.into(), Param::Function(0)]);
    let scaling = bspline(vec![0.0, 1.0, 0.0], [1.0.into(), Param::Function(1)]);
    let enlt = |kind, application, f: &FunctionSpec| {
        EntrySpec::new(DeformationSpec::Enlt {
            kind,
            selection: Axis::Y,
            application,
            f: f.clone(),
        })
    };
    Stack {
        functions: vec![sine(50.0, 0.0), sine(-0.4, 1.0)],
        entries: vec![
            enlt(EnltKind::Translation, Axis::Y, &translation),
            enlt(EnltKind::Scaling, Axis::Z, &scaling),
            enlt(EnltKind::Scaling, Axis::X, &scaling),
        ],
    }
}

#[test]
fn squash_and_stretch_cube_follows_thesis_a41() {
    // Cube of height 100 on y in [0, 100], x and z in [-50, 50].
    let cube = subdivided_cube(DVec3::new(0.0, 50.0, 0.0), 100.0, 5, 5, 5).expect("valid cube");
    let stack = squash_and_stretch();
    let clock = MasterClock::new(5, 0.0, 1.0).expect("valid clock");
    for (frame, time) in clock.ticks() {
        let mesh = deform_mesh(&cube, &stack, time).expect("valid");
        let stretch = 50.0 * (std::f64::consts::TAU * time).sin();
        let mid_scale = 1.0 - 0.4 * (std::f64::consts::TAU * time).sin();
        for (p0, p) in cube.positions.iter().zip(&mesh.positions) {
            let (p0, p) = (p0.as_dvec3(), p.as_dvec3());
            let tau = p0.y / 100.0;
            // Translation: the B-spline (0, 1) with ordinates 0 .. FUN_1 is linear in y.
            assert!(
                (p.y - (p0.y + stretch * tau)).abs() < 1e-3,
                "frame {frame}: y {p0} -> {p}"
            );
            // Scaling: the quadratic bump 2 tau (1 - tau), mapped from [0, 1/2] to [1, FUN_2],
            // read on the initial y.
            let s = 1.0 + (mid_scale - 1.0) * 4.0 * tau * (1.0 - tau);
            assert!(
                (p.x - s * p0.x).abs() < 1e-3 && (p.z - s * p0.z).abs() < 1e-3,
                "frame {frame}: {p0} -> {p} (scale {s})"
            );
        }
    }
    assert_eq!(clock.time(5), None);
    assert_eq!(
        MasterClock::new(1, 2.0, 3.0).expect("valid").time(0),
        Some(2.0)
    );
}

#[test]
fn time_functions_chain_and_cycles_are_errors() {
    // f0 = 2 t; f1 = f0(t)^... : f1 is linear in f0's value with slope f0 itself.
    let linear =
        |intercept: Param, slope: Param| FunctionSpec::new(ShapeSpec::Linear { intercept, slope });
    let mut stack = Stack {
        functions: vec![
            TimeFunction {
                input: Input::Clock,
                function: linear(0.0.into(), 2.0.into()),
            },
            TimeFunction {
                input: Input::Function(0),
                function: linear(1.0.into(), Param::Function(0)),
            },
        ],
        entries: vec![EntrySpec::new(DeformationSpec::Twist {
            axis: Axis::Z,
            f: FunctionSpec::constant(Param::Function(1)),
        })],
    };
    let values = stack.time_values(0.5).expect("valid");
    assert_eq!(values, vec![1.0, 2.0]);
    let resolved = stack.at(0.5).expect("valid");
    assert!(close3(
        resolved.map(DVec3::X),
        DVec3::new(2.0_f64.cos(), 2.0_f64.sin(), 0.0),
        1e-15
    ));
    stack.functions[0].function = linear(0.0.into(), Param::Function(1));
    assert_eq!(
        stack.time_values(0.5),
        Err(DeformError::FunctionCycle { index: 0 })
    );
    stack.functions[0].function = linear(0.0.into(), Param::Function(7));
    assert!(matches!(
        stack.time_values(0.5),
        Err(DeformError::UnknownFunction { index: 7, .. })
    ));
    assert!(stack.time_values(f64::NAN).is_err());
}

#[test]
fn hierarchy_child_follows_parent_with_its_extension() {
    // The parent translates x by f(y) = y on its range [0, 1] (clamped outside); a child above
    // the range (y = 2) follows: by f(1) = 1 as defined, by the tangent (2) or analytically (2).
    let parent = Stack {
        functions: vec![],
        entries: vec![EntrySpec::new(DeformationSpec::Enlt {
            kind: EnltKind::Translation,
            selection: Axis::Y,
            application: Axis::X,
            f: FunctionSpec::new(ShapeSpec::Linear {
                intercept: 0.0.into(),
                slope: 1.0.into(),
            })
            .on(0.0, 1.0, Extension::Clamp),
        })],
    };
    // The child's own transformation lifts it by 1 first (a constant translation along y).
    let own = Stack {
        functions: vec![],
        entries: vec![EntrySpec::new(DeformationSpec::Enlt {
            kind: EnltKind::Translation,
            selection: Axis::Y,
            application: Axis::Y,
            f: FunctionSpec::constant(1.0),
        })],
    };
    let child = |extension| Node {
        stack: own.clone(),
        parent: Some(0),
        extension,
    };
    let h = Hierarchy {
        nodes: vec![
            Node {
                stack: parent,
                parent: None,
                extension: None,
            },
            child(None),
            child(Some(Extension::Tangent)),
            child(Some(Extension::Analytic)),
        ],
    };
    let p = DVec3::new(0.0, 1.0, 0.0);
    for (node, dx) in [(1, 1.0), (2, 2.0), (3, 2.0)] {
        let q = h.at(node, 0.0).expect("valid").map(p);
        assert!(
            close3(q, DVec3::new(dx, 2.0, 0.0), 1e-15),
            "node {node}: {q}"
        );
    }
    // Bad links are errors, not panics.
    let mut bad = h.clone();
    bad.nodes[0].parent = Some(2);
    assert!(matches!(bad.at(1, 0.0), Err(DeformError::Hierarchy { .. })));
    bad.nodes[0].parent = Some(9);
    assert!(matches!(bad.at(1, 0.0), Err(DeformError::Hierarchy { .. })));
    assert!(matches!(h.at(4, 0.0), Err(DeformError::Hierarchy { .. })));
}

#[test]
fn initial_list_keeps_successive_transformations_intuitive() {
    // Thesis 2.4.1: a translation of y by f(y) followed by a scaling of x by g(y): g reads the
    // initial y, unless the first step is actualized.
    let shift = Enlt {
        kind: EnltKind::Translation,
        selection: Axis::Y,
        application: Axis::Y,
        f: ControlFunction::constant(5.0),
    };
    let scale = Enlt {
        kind: EnltKind::Scaling,
        selection: Axis::Y,
        application: Axis::X,
        f: ControlFunction::linear(0.0, 1.0),
    };
    let p = DVec3::new(1.0, 2.0, 0.0);
    let run = |actualize| {
        ResolvedStack::new(vec![
            Step {
                deformation: Deformation::Enlt(shift.clone()),
                actualize,
            },
            Step {
                deformation: Deformation::Enlt(scale.clone()),
                actualize: false,
            },
        ])
        .expect("valid")
        .map(p)
    };
    assert_eq!(run(false), DVec3::new(2.0, 7.0, 0.0));
    assert_eq!(run(true), DVec3::new(7.0, 7.0, 0.0));
}

#[test]
fn bad_input_is_rejected_without_panics() {
    let bad_bend = Bend {
        selection: Axis::Y,
        application: Axis::Y,
        ..Bend::new(0.0, 1.0, 0.0, 1.0)
    };
    assert!(bad_bend.validate().is_err());
    assert!(
        Bend::new(1.0, 0.0, 0.0, 1.0).validate().is_err()
            && Bend::new(0.0, 1.0, f64::NAN, 1.0).validate().is_err()
    );
    let _ = Bend::new(1.0, 0.0, 0.0, 1.0).map(DVec3::ONE);
    assert!(Pinch {
        axis: Axis::Z,
        zmin: 1.0,
        zmax: 0.0,
        f: ControlFunction::constant(1.0)
    }
    .validate()
    .is_err());
    let drag = |radius, falloff| {
        PointDrag {
            a: DVec3::ZERO,
            target: DVec3::X,
            radius,
            falloff,
        }
        .validate()
    };
    assert!(drag(0.0, Falloff::Uniform).is_err() && drag(f64::NAN, Falloff::Uniform).is_err());
    assert!(
        drag(1.0, Falloff::Convergent { u: 0.0, v: 1.0 }).is_err()
            && drag(1.0, Falloff::Convergent { u: 1.0, v: -1.0 }).is_err()
    );
    let flat = Parallelepiped {
        origin: DVec3::ZERO,
        s: DVec3::X,
        t: DVec3::Y,
        u: DVec3::X + DVec3::Y,
    };
    assert!(matches!(
        Ffd::new(flat, [2, 2, 2]),
        Err(DeformError::DegenerateFrame { .. })
    ));
    let cube = Parallelepiped::axis_aligned(DVec3::ZERO, DVec3::ONE);
    assert!(Ffd::new(cube, [0, 2, 2]).is_err() && CylindricalFfd::new(cube, [1, 2, 1]).is_err());
    assert!(Ffd::from_points(cube, [1, 1, 1], vec![DVec3::ZERO; 7]).is_err());
    assert!(Ffd::from_points(cube, [1, 1, 1], vec![DVec3::NAN; 8]).is_err());
    assert!(CylindricalFfd::around(DVec3::ZERO, DVec3::ZERO, 1.0, 1.0, [1, 4, 1]).is_err());
    // Meshes: mismatched or non-finite normals and positions.
    let stack = ResolvedStack::default();
    let mut mesh = subdivided_cube(DVec3::ZERO, 1.0, 2, 2, 2).expect("valid");
    mesh.normals.pop();
    assert!(matches!(
        stack.deform_mesh(&mesh),
        Err(DeformError::Mesh(_))
    ));
    mesh.normals.clear();
    assert_eq!(
        stack
            .deform_mesh(&mesh)
            .expect("no normals is fine")
            .normals,
        vec![]
    );
    mesh.positions[0].x = f32::NAN;
    assert!(matches!(
        stack.deform_mesh(&mesh),
        Err(DeformError::Mesh(_))
    ));
    // Deformations evaluate without panicking on any input.
    let twist = Twist {
        axis: Axis::X,
        f: ControlFunction::new(Shape::BSpline(
            BSpline::new(3, vec![0.0, 1.0, 2.0]).expect("valid"),
        )),
    };
    for v in [f64::NAN, f64::INFINITY, -1e300] {
        let p = DVec3::splat(v);
        let _ = (
            twist.map(p),
            twist.jacobian(p),
            twist.inverse(p),
            bad_bend.map(p),
        );
    }
    // Too large for the GPU.
    let big = Ffd::new(cube, [16, 1, 1]).expect("valid");
    assert!(matches!(
        GpuStack::new(&stack_of(Deformation::Ffd(big))),
        Err(DeformError::Encoding(_))
    ));
    let huge = Twist {
        axis: Axis::Z,
        f: ControlFunction::constant(1e300),
    };
    assert!(GpuStack::new(&stack_of(Deformation::Twist(huge))).is_err());
}

#[test]
fn cylindrical_identity_near_the_axis_keeps_each_point_to_rounding() {
    // A control point 1e-8 grid units off the axis: its world position is rounded to about
    // 1e-16, which moves its angle by about 1e-8 (CI drew such a point and the old per-coordinate
    // check at 1e-9 failed). The point itself stays put to rounding: same radius and height, and
    // an arc r * da far below 1e-9.
    let mut grid = CylindricalFfd::around(
        DVec3::new(0.2, -0.1, 0.3),
        DVec3::new(0.3, 0.5, 0.8).normalize(),
        1.7,
        3.1,
        [1, 5, 1],
    )
    .expect("valid");
    let identity = Twist {
        axis: Axis::Z,
        f: ControlFunction::constant(0.0),
    };
    for r in [1e-8, 1e-7, -1e-7, 1e-5, 0.25] {
        assert!(grid.set_point(0, 2, 1, DVec3::new(r, 2.3, 1.1)));
        let same = grid.deformed_by(&identity).expect("finite");
        let idx = grid.index(0, 2, 1).expect("in range");
        let (a, b) = (grid.points()[idx], same.points()[idx]);
        assert!(same_cylindrical_point(a, b, 1e-9), "r = {r:e}: {a} -> {b}");
    }
}
