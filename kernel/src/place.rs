//! Placement of deformed objects (DESIGN §5): the stage that follows the deformation stage
//! inside the z-buffer's render batch. Deformations act in object space, on the object's
//! vertices copied into its range of the scene's world-space arrays; placement then moves
//! that range to world space as [`crate::gpu_scene::prepare::prepare`] does on the CPU:
//! positions through the object's transform, normals through its inverse transpose
//! (normalized), and each triangle's face normal from the placed positions (into `TriInfo`).
//! It also reports the first vertex whose deformed position is not finite or is placed outside
//! the coordinate range ([`crate::scene::MAX_COORDINATE`]), so the render fails as the
//! read-back path's check does.
//!
//! This module is the f32 CPU twin of `shaders/place/vertices.comp` and
//! `shaders/place/faces.comp` (the same operations in the same order; the shaders mark them
//! `precise`); `prepare` stays the f64 reference the renders are compared with.

use bytemuck::{Pod, Zeroable};

use crate::gpu_scene::layout::{Mat4Columns, TriInfo};
use crate::gpu_scene::prepare::columns;
use crate::scene::{in_coordinate_range, Scene};
use crate::zbuffer::vertex::mat_mul;

/// Invocations per workgroup of both placement kernels.
pub const WORKGROUP: u32 = 64;

/// Where one deformed object lies in the scene's arrays and how it is placed (GLSL
/// `PlaceObject` in `shaders/place/place.glsl`, 144 bytes, std430).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct PlaceObject {
    /// Object to world, rounded once from the object's f64 transform.
    pub model: Mat4Columns,
    /// The inverse transpose of the object's transform (for normals; applied with w = 0).
    pub normal: Mat4Columns,
    /// First vertex of the object in the scene's vertex arrays.
    pub first_vertex: u32,
    /// Number of vertices.
    pub vertex_count: u32,
    /// First triangle of the object in the scene's triangle arrays.
    pub first_triangle: u32,
    /// Number of triangles.
    pub triangle_count: u32,
}

/// The placement of object `object` of `scene`: its transforms and where `prepare(scene)` puts
/// its vertices and triangles (objects in order, each mesh's vertices and triangles packed).
/// `None` for an object past the list or arrays past `u32` indices.
#[must_use]
pub fn place_object(scene: &Scene, object: usize) -> Option<PlaceObject> {
    let obj = scene.objects.get(object)?;
    let before = &scene.objects[..object];
    let count = |n: usize| u32::try_from(n).ok();
    Some(PlaceObject {
        model: columns(&obj.transform),
        normal: columns(&obj.transform.inverse().transpose()),
        first_vertex: count(before.iter().map(|o| o.mesh.positions.len()).sum())?,
        vertex_count: count(obj.mesh.positions.len())?,
        first_triangle: count(before.iter().map(|o| o.mesh.triangles.len()).sum())?,
        triangle_count: count(obj.mesh.triangles.len())?,
    })
}

/// `v / |v|`, zero for a zero (or overflowing) vector: `v * (1 / sqrt((x x + y y) + z z))`
/// (GLSL `unit` in `shaders/place/place.glsl`).
#[must_use]
pub fn unit(v: [f32; 3]) -> [f32; 3] {
    let len2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if len2 > 0.0 && len2.is_finite() {
        let r = 1.0 / len2.sqrt();
        [v[0] * r, v[1] * r, v[2] * r]
    } else {
        [0.0; 3]
    }
}

/// One invocation of `vertices.comp`: the deformed object-space position `p` and normal `n`
/// of a vertex of `object`, placed in the world (position, unit normal).
#[must_use]
pub fn place_vertex(object: &PlaceObject, p: [f32; 3], n: [f32; 3]) -> ([f32; 3], [f32; 3]) {
    let q = mat_mul(&object.model, [p[0], p[1], p[2], 1.0]);
    let m = mat_mul(&object.normal, [n[0], n[1], n[2], 0.0]);
    ([q[0], q[1], q[2]], unit([m[0], m[1], m[2]]))
}

/// The unit normal `(b - a) x (c - a)` of a triangle (GLSL `face_normal`).
#[must_use]
pub fn face_normal(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> [f32; 3] {
    let e = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let f = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    unit([
        e[1] * f[2] - e[2] * f[1],
        e[2] * f[0] - e[0] * f[2],
        e[0] * f[1] - e[1] * f[0],
    ])
}

/// The twin of `vertices.comp` over `object`: its range of packed `xyz` `positions` and
/// `normals` (deformed, in object space) placed in the world in place. Returns the first
/// vertex (counted from the object's first) whose deformed position is not finite or whose
/// placed position lies outside [`crate::scene::MAX_COORDINATE`] (`vertices.comp` compares
/// with the push constant `max_coordinate`, that bound in f32, exactly).
///
/// # Panics
/// Never for `object` from [`place_object`] on arrays of the same scene; a range past the
/// arrays is a caller's bug and panics on the slice.
pub fn place_vertices(
    object: &PlaceObject,
    positions: &mut [f32],
    normals: &mut [f32],
) -> Option<u32> {
    let span =
        3 * object.first_vertex as usize..3 * (object.first_vertex + object.vertex_count) as usize;
    let mut non_finite = None;
    for (i, (p, n)) in positions[span.clone()]
        .chunks_exact_mut(3)
        .zip(normals[span].chunks_exact_mut(3))
        .enumerate()
    {
        let (q, m) = place_vertex(object, [p[0], p[1], p[2]], [n[0], n[1], n[2]]);
        let placed = q.map(f64::from);
        if non_finite.is_none()
            && (p.iter().any(|x| !x.is_finite()) || !in_coordinate_range(placed))
        {
            non_finite = Some(i as u32);
        }
        p.copy_from_slice(&q);
        n.copy_from_slice(&m);
    }
    non_finite
}

/// The twin of `faces.comp` over `object`: the face normal of each of its triangles, from the
/// placed world `positions` and the scene's `indices`, written to `tris`.
///
/// # Panics
/// As [`place_vertices`].
pub fn place_faces(object: &PlaceObject, positions: &[f32], indices: &[u32], tris: &mut [TriInfo]) {
    let vertex = |i: u32| {
        let i = 3 * i as usize;
        [positions[i], positions[i + 1], positions[i + 2]]
    };
    let first = object.first_triangle as usize;
    for (t, tri) in tris[first..first + object.triangle_count as usize]
        .iter_mut()
        .enumerate()
    {
        let k = 3 * (first + t);
        let n = face_normal(
            vertex(indices[k]),
            vertex(indices[k + 1]),
            vertex(indices[k + 2]),
        );
        tri.face_normal = [n[0], n[1], n[2], 0.0];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu_scene::prepare::prepare;
    use crate::mesh::subdivided_cube;
    use crate::scene::{Camera, Material, Object, ShadingMode};
    use glam::{DMat4, DQuat, DVec3};

    fn scene() -> Scene {
        let cube = |size, n| subdivided_cube(DVec3::ZERO, size, n, n, n).expect("cube");
        let object = |name: &str, size, n, transform| Object {
            name: name.into(),
            mesh: cube(size, n),
            transform,
            shading: ShadingMode::Flat,
        };
        Scene {
            width: 8,
            height: 8,
            background: [0.0; 4],
            camera: Camera {
                view: DMat4::IDENTITY,
                projection: DMat4::IDENTITY,
                parallel: false,
            },
            ambient: glam::Vec3::ZERO,
            lights: Vec::new(),
            materials: vec![Material::default()],
            textures: Vec::new(),
            objects: vec![
                object("a", 1.0, 2, DMat4::IDENTITY),
                object(
                    "b",
                    2.0,
                    3,
                    DMat4::from_scale_rotation_translation(
                        DVec3::new(1.5, 0.5, 2.0),
                        DQuat::from_rotation_y(0.7),
                        DVec3::new(3.0, -1.0, 2.0),
                    ),
                ),
            ],
            cull_backfaces: false,
        }
    }

    /// Placing each object's object-space vertices reproduces `prepare`'s world arrays (f64
    /// there, f32 here: a few ulp of the coordinates' size) and its face normals.
    #[test]
    fn placement_matches_the_f64_preparation() {
        let s = scene();
        let reference = prepare(&s).expect("prepare");
        let (mut positions, mut normals) = (Vec::new(), Vec::new());
        for o in &s.objects {
            positions.extend(o.mesh.positions.iter().flat_map(|p| p.to_array()));
            normals.extend(o.mesh.normals.iter().flat_map(|n| n.to_array()));
        }
        let mut tris = reference.tris.clone();
        for t in &mut tris {
            t.face_normal = [9.0; 4];
        }
        for i in 0..s.objects.len() {
            let object = place_object(&s, i).expect("placement");
            assert_eq!(place_vertices(&object, &mut positions, &mut normals), None);
            place_faces(&object, &positions, &reference.indices, &mut tris);
        }
        let close = |a: &[f32], b: &[f32], tol: f32| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
        };
        assert!(close(&positions, &reference.positions, 4e-6));
        assert!(close(&normals, &reference.normals, 1e-6));
        for (t, r) in tris.iter().zip(&reference.tris) {
            assert!(close(&t.face_normal, &r.face_normal, 1e-6), "{t:?} {r:?}");
            assert_eq!(
                (t.material, t.object, t.shading),
                (r.material, r.object, r.shading)
            );
        }
        assert_eq!(
            place_object(&s, 1).map(|o| o.first_vertex),
            Some(s.objects[0].mesh.positions.len() as u32)
        );
        assert_eq!(place_object(&s, 2), None);
    }

    #[test]
    fn the_first_non_finite_position_is_reported() {
        let s = scene();
        let object = place_object(&s, 0).expect("placement");
        let n = 3 * object.vertex_count as usize;
        let (mut positions, mut normals) = (vec![1.0; n], vec![0.0; n]);
        positions[3 * 5 + 1] = f32::NAN;
        positions[3 * 7] = f32::INFINITY;
        assert_eq!(
            place_vertices(&object, &mut positions, &mut normals),
            Some(5)
        );
        assert_eq!(&normals[..3], &[0.0; 3], "a zero normal stays zero");
    }

    #[test]
    fn unit_vectors() {
        assert_eq!(unit([3.0, 0.0, 4.0]), [0.6, 0.0, 0.8]);
        assert_eq!(unit([0.0; 3]), [0.0; 3]);
        assert_eq!(unit([f32::MAX, 0.0, 0.0]), [0.0; 3]);
        assert_eq!(
            face_normal([0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            [0.0, 0.0, 1.0]
        );
    }
}
