//! Clip stage (DESIGN §3.2), CPU twin of `shaders/zbuffer/clip.comp` and `clip_slow.comp` (the
//! pass-through and the clipping pass on the GPU), in f32 with the shaders' operation order. A
//! triangle wholly outside one frustum plane is culled; one with a vertex in front of the near
//! plane, behind the far plane or outside the guard band `|x|, |y| <= G w` is clipped by
//! Sutherland-Hodgman (course VII.5) against those six planes in homogeneous coordinates and
//! emitted as a fan; the rest pass through unchanged.
//!
//! This is the f32 mirror of the shader, with a guard band and no attribute weights (the
//! resolve stage recomputes barycentrics from the scene triangle). The general f64 clipper
//! with barycentric weights against the exact frustum is `crate::clip::clip_triangle`.

use super::layout::SubTri;

/// Most vertices a triangle has after clipping against six planes (3 + 6).
pub const MAX_POLYGON: usize = 9;

/// Signed distance of `v` to clip plane `plane` (0 near `z`, 1 far `w - z`, 2 left `G w + x`,
/// 3 right `G w - x`, 4 top `G w + y`, 5 bottom `G w - y`); inside when `>= 0`.
#[must_use]
pub fn plane_distance(v: [f32; 4], plane: usize, guard: f32) -> f32 {
    match plane {
        0 => v[2],
        1 => v[3] - v[2],
        2 => guard * v[3] + v[0],
        3 => guard * v[3] - v[0],
        4 => guard * v[3] + v[1],
        _ => guard * v[3] - v[1],
    }
}

/// `a + t (b - a)` per component.
fn lerp(a: [f32; 4], b: [f32; 4], t: f32) -> [f32; 4] {
    std::array::from_fn(|c| a[c] + t * (b[c] - a[c]))
}

/// Whether all three vertices lie outside one plane of the real frustum (G = 1).
#[must_use]
pub fn outside_frustum(v: &[[f32; 4]; 3]) -> bool {
    (0..6).any(|plane| v.iter().all(|&p| plane_distance(p, plane, 1.0) < 0.0))
}

/// Whether any vertex lies outside any of the six clipping planes (guard band `guard`).
#[must_use]
pub fn needs_clipping(v: &[[f32; 4]; 3], guard: f32) -> bool {
    (0..6).any(|plane| v.iter().any(|&p| plane_distance(p, plane, guard) < 0.0))
}

/// Clips polygon `poly[..n]` against one plane into `out`, returning the new count. The
/// intersection is computed from the inside endpoint, `t = d_in / (d_in - d_out)`, so both
/// orientations of an edge give the same point.
fn clip_against(
    poly: &[[f32; 4]; MAX_POLYGON],
    n: usize,
    plane: usize,
    guard: f32,
    out: &mut [[f32; 4]; MAX_POLYGON],
) -> usize {
    let mut m = 0;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let da = plane_distance(a, plane, guard);
        let db = plane_distance(b, plane, guard);
        if da >= 0.0 {
            out[m] = a;
            m += 1;
        }
        // Only a strict crossing makes a new vertex: a vertex exactly on the plane is kept once.
        if ((da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0)) && m < MAX_POLYGON {
            out[m] = if da >= 0.0 {
                lerp(a, b, da / (da - db))
            } else {
                lerp(b, a, db / (db - da))
            };
            m += 1;
        }
    }
    m
}

/// Clips one triangle and appends its sub-triangles (0 if culled, 1 if untouched, up to 7 for
/// a fan) to `out`, each tagged with the scene triangle `tri`.
pub fn clip_triangle(v: [[f32; 4]; 3], tri: u32, guard: f32, out: &mut Vec<SubTri>) {
    if outside_frustum(&v) {
        return;
    }
    if !needs_clipping(&v, guard) {
        out.push(SubTri {
            v,
            tri,
            pad: [0; 3],
        });
        return;
    }
    let mut poly = [[0.0_f32; 4]; MAX_POLYGON];
    let mut next = [[0.0_f32; 4]; MAX_POLYGON];
    poly[..3].copy_from_slice(&v);
    let mut n = 3;
    for plane in 0..6 {
        n = clip_against(&poly, n, plane, guard, &mut next);
        poly = next;
        if n < 3 {
            return;
        }
    }
    for k in 1..n - 1 {
        out.push(SubTri {
            v: [poly[0], poly[k], poly[k + 1]],
            tri,
            pad: [0; 3],
        });
    }
}

/// The clip stage over every triangle: `clip[indices[3t + i]]` are triangle `t`'s vertices.
#[must_use]
pub fn clip_stage(clip: &[[f32; 4]], indices: &[u32], guard: f32) -> Vec<SubTri> {
    let mut out = Vec::with_capacity(indices.len() / 3);
    for (t, idx) in indices.chunks_exact(3).enumerate() {
        let v = [
            clip[idx[0] as usize],
            clip[idx[1] as usize],
            clip[idx[2] as usize],
        ];
        clip_triangle(v, t as u32, guard, &mut out);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area_ndc(t: &SubTri) -> f32 {
        let p: Vec<[f32; 2]> = t.v.iter().map(|v| [v[0] / v[3], v[1] / v[3]]).collect();
        0.5 * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1])
            - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]))
    }

    #[test]
    fn triangle_inside_passes_unchanged() {
        let v = [
            [0.0, 0.0, 0.5, 1.0],
            [0.5, 0.0, 0.5, 1.0],
            [0.0, 0.5, 0.5, 1.0],
        ];
        let mut out = Vec::new();
        clip_triangle(v, 7, 2.0, &mut out);
        assert_eq!(
            out,
            vec![SubTri {
                v,
                tri: 7,
                pad: [0; 3]
            }]
        );
    }

    #[test]
    fn triangle_behind_the_eye_is_culled() {
        let v = [
            [0.0, 0.0, -0.5, -1.0],
            [0.5, 0.0, -0.5, -1.0],
            [0.0, 0.5, -0.2, -2.0],
        ];
        let mut out = Vec::new();
        clip_triangle(v, 0, 2.0, &mut out);
        assert!(out.is_empty());
    }

    #[test]
    fn near_crossing_triangle_becomes_fan_in_front_of_the_eye() {
        // One vertex behind the near plane (z < 0): the result is a quad, two triangles.
        let v = [
            [0.0, 0.0, -0.5, 0.5],
            [0.5, 0.0, 0.5, 1.0],
            [0.0, 0.5, 0.5, 1.0],
        ];
        let mut out = Vec::new();
        clip_triangle(v, 3, 2.0, &mut out);
        assert_eq!(out.len(), 2);
        for t in &out {
            assert_eq!(t.tri, 3);
            for p in t.v {
                assert!(p[2] >= 0.0 && p[3] > 0.0 && p[2] <= p[3], "{p:?}");
            }
            assert!(area_ndc(t).abs() > 0.0);
        }
    }

    #[test]
    fn guard_band_crossing_triangle_is_clipped_to_the_guard() {
        let v = [
            [-100.0, 0.0, 0.5, 1.0],
            [100.0, 0.0, 0.5, 1.0],
            [0.0, 0.5, 0.5, 1.0],
        ];
        let mut out = Vec::new();
        clip_triangle(v, 0, 4.0, &mut out);
        assert!(!out.is_empty());
        for t in &out {
            for p in t.v {
                assert!(p[0].abs() <= 4.0 * p[3] + 1e-4, "{p:?}");
            }
        }
    }
}
