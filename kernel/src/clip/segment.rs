//! Segment clipping against a rectangle and a parallelepiped: Cohen-Sutherland (course
//! VII.5.1.2.1, VII.6.1.1.2) and, as an independent second clipper, Liang-Barsky.

use super::{axis_outcode, towards, AxisPoint, ClipBox, ClipRect};
use glam::{DVec2, DVec3};

/// Cohen-Sutherland clipping of the segment `[p, q]` to `window` (course VII.5.1.2.1).
///
/// Each end gets its 4-bit code ([`super::outcode`]). While the codes are not both `0000`: if
/// their AND is not `0000` the segment is invisible (`None`); otherwise the outside end with the
/// lowest set rank (left, right, bottom, top) is moved to the course's algebraic intersection
/// with that edge, e.g. for the left edge `x = xmin`, `y = y1 + (y2 - y1)(xmin - x1)/(x2 - x1)`.
///
/// The intersection is always taken on the line through the original `p` and `q`, with the
/// edge coordinate set exactly; the result is kept inside the bounding box of the current
/// segment, so every step removes one bit for good and the loop ends after at most four moves.
/// Boundaries are inclusive. `None` for non-finite ends. Returns the visible part, `p`'s end
/// first.
///
/// Agrees with [`liang_barsky`] on accept/reject whenever the answer does not hinge on
/// rounding, in particular for segments touching the window exactly at a representable corner
/// or along an edge. A segment passing within rounding distance (~1e-16) of a corner has a
/// single point or nothing as its exact answer; the two clippers may round that differently.
#[must_use]
pub fn cohen_sutherland(p: DVec2, q: DVec2, window: &ClipRect) -> Option<(DVec2, DVec2)> {
    cohen_sutherland_axes(p, q, window.min(), window.max())
}

/// Cohen-Sutherland clipping of `[p, q]` to the parallelepiped `volume` (course VII.6.1.1.2):
/// 6-bit codes (left, right, bottom, top, behind `z < zmin`, front `z > zmax`) and the course's
/// parametric intersection with the plane `x_k = c`: `t = (c - x1_k)/(x2_k - x1_k)`,
/// `P = P1 + (P2 - P1) t`. Same structure and guarantees as [`cohen_sutherland`].
#[must_use]
pub fn cohen_sutherland_3d(p: DVec3, q: DVec3, volume: &ClipBox) -> Option<(DVec3, DVec3)> {
    cohen_sutherland_axes(p, q, volume.min(), volume.max())
}

/// Liang-Barsky clipping of `[p, q]` to `window`, an independent check of [`cohen_sutherland`].
///
/// With `P(t) = p + t (q - p)`, each edge gives `pk t <= qk`:
/// `(-dx, x1 - xmin)`, `(dx, xmax - x1)`, `(-dy, y1 - ymin)`, `(dy, ymax - y1)`.
/// `pk < 0` enters (`t0 = max(t0, qk/pk)`), `pk > 0` leaves (`t1 = min(t1, qk/pk)`), `pk = 0` is
/// parallel (invisible if `qk < 0`). Visible iff `t0 <= t1` (inclusive: a segment touching a
/// corner is kept as one point). Ends at `t = 0` and `t = 1` are returned exactly and the others
/// are clamped into the window against rounding. `None` for non-finite ends.
#[must_use]
pub fn liang_barsky(p: DVec2, q: DVec2, window: &ClipRect) -> Option<(DVec2, DVec2)> {
    liang_barsky_axes(p, q, window.min(), window.max())
}

/// Liang-Barsky clipping of `[p, q]` to the parallelepiped `volume`: [`liang_barsky`] with the
/// two more planes `(-dz, z1 - zmin)`, `(dz, zmax - z1)`.
#[must_use]
pub fn liang_barsky_3d(p: DVec3, q: DVec3, volume: &ClipBox) -> Option<(DVec3, DVec3)> {
    liang_barsky_axes(p, q, volume.min(), volume.max())
}

fn cohen_sutherland_axes<P: AxisPoint>(p: P, q: P, min: P, max: P) -> Option<(P, P)> {
    if !(p.all_finite() && q.all_finite()) {
        return None;
    }
    let mut ends = [p, q];
    let mut codes = [axis_outcode(p, min, max), axis_outcode(q, min, max)];
    // Each pass clears one bit of codes[0] | codes[1] for good (see the doc), so 2 * DIM moves
    // and one last test suffice.
    for _ in 0..=2 * P::DIM {
        if codes[0] | codes[1] == 0 {
            return Some((ends[0], ends[1]));
        }
        if codes[0] & codes[1] != 0 {
            return None;
        }
        let end = usize::from(codes[0] == 0);
        let rank = codes[end].trailing_zeros() as usize;
        let axis = rank / 2;
        let bound = if rank % 2 == 1 { max[axis] } else { min[axis] };
        let hit = line_meets_plane(p, q, axis, bound);
        let (lo, hi) = (ends[0].min_per_axis(ends[1]), ends[0].max_per_axis(ends[1]));
        ends[end] = hit.max_per_axis(lo).min_per_axis(hi);
        codes[end] = axis_outcode(ends[end], min, max);
    }
    None
}

/// The course's algebraic intersection of the line `(p, q)` with the plane `x_axis = bound`:
/// `x_k = p_k + ((q_k - p_k)(bound - p_axis)) / (q_axis - p_axis)`, the product formed before the
/// division so that an intersection on a grid point (a window corner) comes out exact.
/// The caller guarantees `q_axis != p_axis` (one end is strictly on each side of the plane).
fn line_meets_plane<P: AxisPoint>(p: P, q: P, axis: usize, bound: f64) -> P {
    let (num, den) = (bound - p[axis], q[axis] - p[axis]);
    let mut hit = p;
    for k in 0..P::DIM {
        hit[k] = if k == axis {
            bound
        } else {
            p[k] + ((q[k] - p[k]) * num) / den
        };
    }
    hit
}

fn liang_barsky_axes<P: AxisPoint>(p: P, q: P, min: P, max: P) -> Option<(P, P)> {
    if !(p.all_finite() && q.all_finite()) {
        return None;
    }
    let d = q - p;
    let (mut t0, mut t1) = (0.0, 1.0);
    for axis in 0..P::DIM {
        for (pk, qk) in [
            (-d[axis], p[axis] - min[axis]),
            (d[axis], max[axis] - p[axis]),
        ] {
            if !clip_parameter(pk, qk, &mut t0, &mut t1) {
                return None;
            }
        }
    }
    let at = |t: f64| {
        let point = if t == 0.0 {
            p
        } else if t == 1.0 {
            q
        } else {
            towards(p, q, t)
        };
        point.max_per_axis(min).min_per_axis(max)
    };
    Some((at(t0), at(t1)))
}

/// One Liang-Barsky constraint `pk t <= qk` applied to `[t0, t1]`; `false` when it empties it.
fn clip_parameter(pk: f64, qk: f64, t0: &mut f64, t1: &mut f64) -> bool {
    if pk == 0.0 {
        return qk >= 0.0;
    }
    let r = qk / pk;
    if pk < 0.0 {
        if r > *t1 {
            return false;
        }
        *t0 = t0.max(r);
    } else {
        if r < *t0 {
            return false;
        }
        *t1 = t1.min(r);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::test_support::*;
    use proptest::prelude::*;

    type Clipper2 = fn(DVec2, DVec2, &ClipRect) -> Option<(DVec2, DVec2)>;
    type Clipper3 = fn(DVec3, DVec3, &ClipBox) -> Option<(DVec3, DVec3)>;
    const CLIPPERS_2D: [(&str, Clipper2); 2] = [
        ("cohen_sutherland", cohen_sutherland),
        ("liang_barsky", liang_barsky),
    ];
    const CLIPPERS_3D: [(&str, Clipper3); 2] = [
        ("cohen_sutherland_3d", cohen_sutherland_3d),
        ("liang_barsky_3d", liang_barsky_3d),
    ];

    /// Checks a clipped segment `(a, b)` of `[p, q]`: inside the region (exactly), on the
    /// original segment, in the same direction, each end either the original end or on the
    /// boundary, and every sampled point of `[p, q]` well inside the region is covered.
    fn check_clip<P: AxisPoint + std::fmt::Debug>(
        name: &str,
        (p, q): (P, P),
        (min, max): (P, P),
        clipped: Option<(P, P)>,
    ) -> Result<(), TestCaseError> {
        let samples: Vec<f64> = (0..=64).map(|i| f64::from(i) / 64.0).collect();
        let deep_inside = |x: P| (0..P::DIM).all(|k| x[k] - min[k] > 1e-9 && max[k] - x[k] > 1e-9);
        let Some((a, b)) = clipped else {
            for &t in &samples {
                prop_assert!(
                    !deep_inside(towards(p, q, t)),
                    "{name} rejected a visible part at t={t}"
                );
            }
            return Ok(());
        };
        let scale = 1.0
            + (0..P::DIM)
                .map(|k| p[k].abs().max(q[k].abs()))
                .fold(0.0, f64::max);
        let tol = 1e-9 * scale;
        let (ta, tb) = (parameter_on(p, q, a), parameter_on(p, q, b));
        for (x, t, end) in [(a, ta, p), (b, tb, q)] {
            prop_assert!(
                axis_outcode(x, min, max) == 0,
                "{name}: {x:?} outside the region"
            );
            prop_assert!(
                distance_to_segment(p, q, x) <= tol,
                "{name}: {x:?} off the segment"
            );
            let on_boundary =
                (0..P::DIM).any(|k| (x[k] - min[k]).abs() <= tol || (x[k] - max[k]).abs() <= tol);
            let is_end = distance(x, end) <= tol;
            prop_assert!(
                on_boundary || is_end,
                "{name}: {x:?} neither an end nor on the boundary (t={t})"
            );
        }
        prop_assert!(
            ta <= tb + 1e-9,
            "{name}: clipped segment reversed ({ta} > {tb})"
        );
        for &t in &samples {
            if deep_inside(towards(p, q, t)) {
                prop_assert!(
                    ta - 1e-9 <= t && t <= tb + 1e-9,
                    "{name} lost t={t} (kept [{ta}, {tb}])"
                );
            }
        }
        Ok(())
    }

    fn assert_same_clip<P: AxisPoint + std::fmt::Debug>(
        a: Option<(P, P)>,
        b: Option<(P, P)>,
    ) -> Result<(), TestCaseError> {
        match (a, b) {
            (None, None) => Ok(()),
            (Some((a0, a1)), Some((b0, b1))) => {
                prop_assert!(
                    distance(a0, b0) <= 1e-9 && distance(a1, b1) <= 1e-9,
                    "{a:?} vs {b:?}"
                );
                Ok(())
            }
            _ => Err(TestCaseError::fail(format!(
                "accept/reject differ: {a:?} vs {b:?}"
            ))),
        }
    }

    proptest! {
        #[test]
        fn cohen_sutherland_agrees_with_liang_barsky_2d(
            w in clip_rect(), p in point2(), q in point2(),
        ) {
            assert_same_clip(cohen_sutherland(p, q, &w), liang_barsky(p, q, &w))?;
        }

        #[test]
        fn cohen_sutherland_agrees_with_liang_barsky_3d(
            b in clip_box(), p in point3(), q in point3(),
        ) {
            assert_same_clip(cohen_sutherland_3d(p, q, &b), liang_barsky_3d(p, q, &b))?;
        }

        #[test]
        fn clipped_segment_lies_inside_window_and_on_original(
            w in clip_rect(), p in point2(), q in point2(),
        ) {
            for (name, clip) in CLIPPERS_2D {
                check_clip(name, (p, q), (w.min(), w.max()), clip(p, q, &w))?;
            }
        }

        #[test]
        fn clipped_segment_lies_inside_volume_and_on_original(
            b in clip_box(), p in point3(), q in point3(),
        ) {
            for (name, clip) in CLIPPERS_3D {
                check_clip(name, (p, q), (b.min(), b.max()), clip(p, q, &b))?;
            }
        }

        /// Segments passing within rounding distance of a corner (1e-15): the exact answer is
        /// a single point or nothing, and the two clippers may round it differently. They may
        /// then differ only by that point: what one accepts is a corner, of length < 1e-14.
        #[test]
        fn clippers_differ_at_most_by_a_corner_point_on_grazing_segments(
            w in solid_rect(), corner in 0usize..4, angle in 0.0..std::f64::consts::TAU,
            offset in -5e-16..5e-16f64, before in 0.5..3.0f64, after in 0.5..3.0f64,
        ) {
            let (lo, hi) = (w.min(), w.max());
            let c = [lo, hi, DVec2::new(lo.x, hi.y), DVec2::new(hi.x, lo.y)][corner];
            let d = DVec2::from_angle(angle);
            let base = c + d.perp() * offset;
            let (p, q) = (base - d * before, base + d * after);
            let (cs, lb) = (cohen_sutherland(p, q, &w), liang_barsky(p, q, &w));
            match (cs, lb) {
                (Some((a, b)), Some((e, f))) => {
                    prop_assert!(distance(a, e) <= 1e-9 && distance(b, f) <= 1e-9);
                }
                (Some((a, b)), None) | (None, Some((a, b))) => {
                    let corner_point = distance(a, b) < 1e-14 && distance(a, c) < 1e-14;
                    prop_assert!(corner_point, "{:?} vs {:?}", cs, lb);
                }
                (None, None) => {}
            }
        }

        #[test]
        fn segment_clipping_is_idempotent(
            w in clip_rect(), b in clip_box(), p in point3(), q in point3(),
        ) {
            for (name, clip) in CLIPPERS_2D {
                if let Some((a0, a1)) = clip(p.truncate(), q.truncate(), &w) {
                    prop_assert_eq!(clip(a0, a1, &w), Some((a0, a1)), "{}", name);
                }
            }
            for (name, clip) in CLIPPERS_3D {
                if let Some((a0, a1)) = clip(p, q, &b) {
                    prop_assert_eq!(clip(a0, a1, &b), Some((a0, a1)), "{}", name);
                }
            }
        }
    }

    #[test]
    fn segments_touching_the_window_boundary_are_kept_by_both() {
        let w = ClipRect::new(DVec2::ZERO, DVec2::ONE).unwrap();
        let corner = DVec2::new(1.0, 1.0);
        let cases = [
            // Through the top-right corner only, slope -1/3 (a non-dyadic intersection parameter).
            (
                DVec2::new(-2.0, 2.0),
                DVec2::new(4.0, 0.0),
                Some((corner, corner)),
            ),
            // Along the top edge, from outside to outside.
            (
                DVec2::new(-1.0, 1.0),
                DVec2::new(3.0, 1.0),
                Some((DVec2::new(0.0, 1.0), corner)),
            ),
            // Ending exactly on the left edge from outside.
            (
                DVec2::new(-1.0, 0.5),
                DVec2::new(0.0, 0.5),
                Some((DVec2::new(0.0, 0.5), DVec2::new(0.0, 0.5))),
            ),
            // Through the top-left corner, slope 3/4: the course's form (product, then division)
            // lands exactly on it, `p + d (num / den)` would miss it by an ulp and reject.
            (
                DVec2::new(-4.5, -2.375),
                DVec2::new(2.5, 2.875),
                Some((DVec2::new(0.0, 1.0), DVec2::new(0.0, 1.0))),
            ),
            // Missing the corner by a little.
            (DVec2::new(-2.0, 2.0 + 1e-9), DVec2::new(4.0, 1e-9), None),
        ];
        for (p, q, expected) in cases {
            for (name, clip) in CLIPPERS_2D {
                let got = clip(p, q, &w);
                match (got, expected) {
                    (Some((a, b)), Some((ea, eb))) => assert!(
                        a.abs_diff_eq(ea, 1e-15) && b.abs_diff_eq(eb, 1e-15),
                        "{name} {p} {q}: {got:?}"
                    ),
                    _ => assert_eq!(got, expected, "{name} {p} {q}"),
                }
            }
        }
        let b = ClipBox::new(DVec3::ZERO, DVec3::ONE).unwrap();
        // Through the box edge x = 1, y = 1 only.
        let (p, q) = (DVec3::new(-2.0, 2.0, 0.5), DVec3::new(4.0, 0.0, 0.5));
        for (name, clip) in CLIPPERS_3D {
            let (a, c) =
                clip(p, q, &b).unwrap_or_else(|| panic!("{name} rejected a touching segment"));
            assert!(
                a.abs_diff_eq(DVec3::new(1.0, 1.0, 0.5), 1e-15) && a == c,
                "{name}: {a} {c}"
            );
        }
    }

    #[test]
    fn cohen_sutherland_terminates_on_segments_through_two_corners() {
        // Near both the (xmax, ymax) and (xmin, ymin) corners: without the bounding-box clamp a
        // rounded intersection re-enters an outside region and the four moves run out.
        let w = ClipRect::new(DVec2::new(-1.0, -0.75), DVec2::new(1.25, 1.0)).unwrap();
        let (p, q) = (
            DVec2::new(1.80014812543388, 1.3399304904673295),
            DVec2::new(-3.578454127420131, -2.6744660131441),
        );
        let (a, b) = cohen_sutherland(p, q, &w).expect("the segment crosses the window");
        let (c, d) = liang_barsky(p, q, &w).expect("the segment crosses the window");
        assert!(
            a.abs_diff_eq(c, 1e-12) && b.abs_diff_eq(d, 1e-12),
            "{a} {b} vs {c} {d}"
        );
    }

    #[test]
    fn cohen_sutherland_literal_crossing_segment() {
        let w = ClipRect::new(DVec2::new(1.0, 1.0), DVec2::new(5.0, 3.0)).unwrap();
        // From the left region 0001 to the top region 1000: crosses x = 1 at y = 2 and y = 3 at
        // x = 3 (line y = x / 2 + 1.5).
        let (p, q) = (DVec2::new(-1.0, 1.0), DVec2::new(5.0, 4.0));
        let (a, b) = cohen_sutherland(p, q, &w).unwrap();
        assert!(a.abs_diff_eq(DVec2::new(1.0, 2.0), 1e-15), "{a}");
        assert!(b.abs_diff_eq(DVec2::new(3.0, 3.0), 1e-15), "{b}");
        assert_eq!(cohen_sutherland(q, p, &w), Some((b, a)));
        // Both ends left of the window: trivially rejected.
        assert_eq!(
            cohen_sutherland(DVec2::new(0.0, 0.0), DVec2::new(0.5, 9.0), &w),
            None
        );
    }

    #[test]
    fn degenerate_segments_do_not_panic() {
        let w = ClipRect::new(DVec2::ZERO, DVec2::ONE).unwrap();
        let b = ClipBox::new(DVec3::ZERO, DVec3::ONE).unwrap();
        let inside = DVec2::splat(0.5);
        for (_, clip) in CLIPPERS_2D {
            assert_eq!(
                clip(inside, inside, &w),
                Some((inside, inside)),
                "zero length inside"
            );
            assert_eq!(
                clip(DVec2::splat(2.0), DVec2::splat(2.0), &w),
                None,
                "zero length outside"
            );
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert_eq!(clip(inside, DVec2::new(bad, 0.5), &w), None);
                assert_eq!(clip(DVec2::new(0.5, bad), inside, &w), None);
            }
        }
        for (_, clip) in CLIPPERS_3D {
            assert_eq!(
                clip(DVec3::splat(0.5), DVec3::splat(0.5), &b),
                Some((DVec3::splat(0.5), DVec3::splat(0.5)))
            );
            assert_eq!(
                clip(DVec3::splat(0.5), DVec3::new(0.5, f64::NAN, 0.0), &b),
                None
            );
        }
        let point = ClipRect::new(DVec2::ONE, DVec2::ONE).unwrap();
        for (_, clip) in CLIPPERS_2D {
            assert_eq!(
                clip(DVec2::ZERO, DVec2::splat(2.0), &point),
                Some((DVec2::ONE, DVec2::ONE))
            );
        }
    }
}
