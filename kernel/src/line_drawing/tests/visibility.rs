//! Pieces and quantitative visibility against a ray-count oracle: from the midpoint of every
//! piece, the faces crossed on the way to the eye (stopping at the near plane) must be the
//! piece's QI, and the faces crossed beyond it the number of faces it is in front of. Faces are
//! tested with Moller-Trumbore in world space (`f64`); pieces whose midpoint lies within a few
//! snapping units of a face's outline or plane (where the answer depends on rounding) are not
//! compared, and there must be few of them.

use glam::{DMat4, DVec3, DVec4};

use crate::line_drawing::layout::GpuEdge;
use crate::line_drawing::project::Projection;
use crate::line_drawing::test_support::{
    classified, corners, parallel, perspective, random_closed_mesh, random_rigid, scene, Lcg,
};
use crate::line_drawing::visibility::{GridSize, Pieces, Visibility, XY_UNITS, Z_LIMIT};
use crate::line_drawing::Frame;
use crate::mesh::Mesh;
use crate::scene::Scene;

/// Snapping units of margin.
const MARGIN_UNITS: f64 = 8.0;

struct Oracle<'a> {
    frame: &'a Frame,
    projection: &'a Projection,
    world: Vec<[DVec3; 3]>,
    inverse: DMat4,
    xy_margin: f64,
    z_margin: f64,
}

/// Segment (`end = Some`) or ray from `o` along `d` crossing triangle `t` at `s` in `(0, end)`.
fn crosses(o: DVec3, d: DVec3, end: Option<f64>, t: [DVec3; 3]) -> bool {
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return false;
    }
    let s0 = o - t[0];
    let u = s0.dot(p) / det;
    let q = s0.cross(e1);
    let v = d.dot(q) / det;
    let s = e2.dot(q) / det;
    u > 0.0 && v > 0.0 && u + v < 1.0 && s > 0.0 && end.is_none_or(|e| s < e)
}

/// The part of a clip-space triangle in front of the near plane (`z >= 0`), in NDC.
fn clipped_ndc(c: [DVec4; 3]) -> Vec<DVec3> {
    let mut out = Vec::new();
    for k in 0..3 {
        let (a, b) = (c[k], c[(k + 1) % 3]);
        if a.z >= 0.0 {
            out.push(a.truncate() / a.w);
        }
        if (a.z >= 0.0) != (b.z >= 0.0) {
            let p = a + (b - a) * (a.z / (a.z - b.z));
            out.push(p.truncate() / p.w);
        }
    }
    out
}

impl Oracle<'_> {
    /// `(faces in front, faces behind)` of the point at NDC `m` on edge `edge`, `None` when
    /// rounding could decide it.
    fn count(&self, edge: &GpuEdge, m: DVec3) -> Option<(u32, u32)> {
        let h = self.inverse * m.extend(1.0);
        let point = h.truncate() / h.w;
        let eye = self.frame.eye;
        let e = DVec3::new(f64::from(eye[0]), f64::from(eye[1]), f64::from(eye[2]));
        let (towards, end) = if eye[3] != 0.0 {
            // The segment to the eye stops at the near plane: clip z is affine along it.
            let zm = (self.projection.view_proj * point.extend(1.0)).z;
            let ze = (self.projection.view_proj * e.extend(1.0)).z;
            (e - point, Some(if ze < 0.0 { zm / (zm - ze) } else { 1.0 }))
        } else {
            (e, None)
        };
        let (mut front, mut behind) = (0, 0);
        for (f, tri) in self.world.iter().enumerate() {
            if edge.faces.contains(&(f as u32)) {
                continue;
            }
            let clip = tri.map(|p| self.projection.view_proj * p.extend(1.0));
            let poly = clipped_ndc(clip);
            if poly.len() < 3 {
                continue;
            }
            // Signed distances of m to the polygon's sides, positive inside.
            let area: f64 = (0..poly.len())
                .map(|k| {
                    let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
                    a.x * b.y - a.y * b.x
                })
                .sum();
            if area.abs() < 1e-18 {
                continue;
            }
            let d: Vec<f64> = (0..poly.len())
                .map(|k| {
                    let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
                    let side = (b - a).truncate();
                    area.signum() * side.perp_dot((m - a).truncate()) / side.length()
                })
                .collect();
            if d.iter().any(|&d| d < -self.xy_margin) {
                continue;
            }
            if d.iter().any(|&d| d < self.xy_margin) {
                return None;
            }
            // Depth of the face's plane at m (the plane stays a plane in NDC).
            let (a, b, c) = (poly[0], poly[1], poly[2]);
            let n = (b - a).cross(c - a);
            let z = a.z - (n.x * (m.x - a.x) + n.y * (m.y - a.y)) / n.z;
            if (z - m.z).abs() < self.z_margin {
                return None;
            }
            if crosses(point, towards, end, *tri) {
                front += 1;
            } else if crosses(point, -towards, None, *tri) {
                behind += 1;
            }
        }
        Some((front, behind))
    }
}

/// Compares every piece of every sketch edge with the oracle; returns (compared, skipped,
/// pieces with faces in front, pieces with faces behind, edges behind the near plane).
fn check_scene(scene: &Scene, grid: GridSize) -> ([usize; 5], Pieces) {
    let (drawing, frame, edge_words, _) = classified(scene, &[]);
    let projection = Projection::new(&frame);
    let vis = Visibility::new(&drawing, &projection, &edge_words, grid).expect("visibility");
    let pieces = vis.pieces(&vis.count_events());
    let zs: Vec<f64> = projection.ndc.iter().map(|q| q.z).collect();
    let zrange = zs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - zs.iter().copied().fold(f64::INFINITY, f64::min);
    let oracle = Oracle {
        frame: &frame,
        projection: &projection,
        world: (0..drawing.faces().len() as u32)
            .map(|f| corners(&drawing, &frame, f))
            .collect(),
        inverse: projection.view_proj.inverse(),
        xy_margin: MARGIN_UNITS / XY_UNITS,
        z_margin: MARGIN_UNITS * zrange / Z_LIMIT,
    };
    let mut stats = [0; 5];
    for (k, &e) in vis.sketch.iter().enumerate() {
        let slot = vis.slot[k];
        if slot == u32::MAX {
            // An endpoint behind the near plane: not drawn.
            stats[4] += 1;
            continue;
        }
        let edge = &drawing.edges()[e as usize];
        let (a, b) = (
            projection.ndc[edge.v[0] as usize],
            projection.ndc[edge.v[1] as usize],
        );
        let list = pieces.of(slot as usize);
        assert!(!list.is_empty());
        assert_eq!(list[0].t0, 0.0);
        assert_eq!(list.last().map(|p| p.t1), Some(1.0));
        for w in list.windows(2) {
            assert!(w[0].t1 == w[1].t0 && w[0].t0 < w[0].t1);
            assert_ne!(
                (w[0].qi, w[0].ahead),
                (w[1].qi, w[1].ahead),
                "pieces are maximal"
            );
        }
        for p in &list {
            let length = (b - a).truncate().length() * (p.t1 - p.t0);
            if length < 2.0 * oracle.xy_margin {
                stats[1] += 1;
                continue;
            }
            let m = a + (b - a) * (0.5 * (p.t0 + p.t1));
            match oracle.count(edge, m) {
                Some(expected) => {
                    assert_eq!((p.qi, p.ahead), expected, "edge {e} piece {p:?}");
                    stats[0] += 1;
                    stats[2] += usize::from(p.qi > 0);
                    stats[3] += usize::from(p.ahead > 0);
                }
                None => stats[1] += 1,
            }
        }
    }
    (stats, pieces)
}

fn random_scene(rng: &mut Lcg, case: usize) -> Scene {
    let count = 3 + case % 2;
    let objects: Vec<(Mesh, DMat4)> = (0..count)
        .map(|k| {
            let mesh = random_closed_mesh(k + case, rng);
            let scale = rng.range(0.4, 0.8);
            let place = DMat4::from_translation(rng.unit() * rng.range(0.3, 1.3))
                * random_rigid(rng)
                * DMat4::from_scale(DVec3::splat(scale));
            (mesh, place)
        })
        .collect();
    let eye = rng.unit() * rng.range(4.0, 6.0);
    let camera = if case % 3 == 2 {
        parallel(eye, DVec3::ZERO, 2.5)
    } else {
        perspective(eye, DVec3::ZERO, 64, 64)
    };
    scene(objects, camera, 64, 64)
}

#[test]
fn quantitative_visibility_of_every_piece_matches_the_ray_count_oracle() {
    let mut rng = Lcg(2024);
    let mut total = [0; 5];
    for case in 0..6 {
        let scene = random_scene(&mut rng, case);
        let (stats, _) = check_scene(&scene, GridSize::Auto);
        for k in 0..5 {
            total[k] += stats[k];
        }
    }
    let [compared, skipped, hidden, in_front, clipped] = total;
    assert_eq!(clipped, 0, "test scenes lie in front of the near plane");
    assert!(compared > 500, "{total:?}");
    assert!(
        skipped * 10 < compared,
        "too many ambiguous pieces: {total:?}"
    );
    assert!(hidden > 100 && in_front > 100, "{total:?}");
}

#[test]
fn the_grid_changes_the_cost_not_the_pieces() {
    let mut rng = Lcg(99);
    let scene = random_scene(&mut rng, 1);
    let (_, auto) = check_scene(&scene, GridSize::Auto);
    for side in [1, 3, 10, 37] {
        let (_, fixed) = check_scene(&scene, GridSize::Fixed(side));
        for (i, (&na, &nb)) in auto.count.iter().zip(&fixed.count).enumerate() {
            assert_eq!(na, nb, "edge slot {i}, grid {side}");
            let (fa, fb) = (auto.first[i] as usize, fixed.first[i] as usize);
            assert_eq!(
                auto.pieces[fa..fa + na as usize],
                fixed.pieces[fb..fb + nb as usize],
                "grid {side}"
            );
        }
    }
}

#[test]
fn faces_crossing_the_near_plane_still_hide() {
    // A wall from behind the camera to beyond a sphere, seen at a grazing angle, and the
    // sphere partly behind it.
    let mut rng = Lcg(8);
    let sphere = random_closed_mesh(0, &mut rng);
    let wall = Mesh {
        positions: vec![
            DVec3::new(0.2, -3.0, 6.0).as_vec3(),
            DVec3::new(0.2, -3.0, -3.0).as_vec3(),
            DVec3::new(0.2, 3.0, -3.0).as_vec3(),
            DVec3::new(0.2, 3.0, 6.0).as_vec3(),
        ],
        normals: vec![glam::Vec3::X; 4],
        uvs: vec![glam::Vec2::ZERO; 4],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        materials: vec![0; 2],
    };
    let camera = perspective(DVec3::new(1.5, 0.3, 4.0), DVec3::new(0.0, 0.0, 0.0), 64, 64);
    let scene = scene(
        vec![(sphere, DMat4::IDENTITY), (wall, DMat4::IDENTITY)],
        camera,
        64,
        64,
    );
    let (stats, _) = check_scene(&scene, GridSize::Auto);
    assert!(stats[0] > 20 && stats[2] > 5 && stats[4] > 0, "{stats:?}");
}
