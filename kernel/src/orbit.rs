//! The orbiting camera of the live viewer (`imsynth view`): a scene's camera turned about a
//! pivot (yaw about the view's vertical axis, then pitch about its horizontal axis), panned in
//! the view plane and zoomed. The view transform stays rigid (a rotation and translations), so
//! depth stays a true distance; zoom dollies a perspective camera towards the pivot and scales a
//! parallel projection's window.

use glam::{DMat4, DVec2, DVec3};

use crate::scene::{Camera, Scene};

/// How far the camera has been moved from the scene's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// Turn about the view's vertical axis through the pivot, radians (positive: the scene turns
    /// to the right).
    pub yaw: f64,
    /// Turn about the view's horizontal axis through the pivot, radians (positive: the scene
    /// tips towards the viewer at the top).
    pub pitch: f64,
    /// Shift of the scene in the view plane, in units of the pivot's distance (perspective) or
    /// of world length (parallel).
    pub pan: DVec2,
    /// Magnification, > 0 (1: the scene's camera).
    pub zoom: f64,
}

impl Default for Orbit {
    fn default() -> Self {
        Self {
            yaw: 0.0,
            pitch: 0.0,
            pan: DVec2::ZERO,
            zoom: 1.0,
        }
    }
}

/// Pitch is kept within ±this (just under a quarter turn), so the view never flips over.
pub const MAX_PITCH: f64 = 1.5;

impl Orbit {
    /// Adds a turn; pitch is clamped to ±[`MAX_PITCH`].
    pub fn rotate(&mut self, yaw: f64, pitch: f64) {
        self.yaw = (self.yaw + yaw) % std::f64::consts::TAU;
        self.pitch = (self.pitch + pitch).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Multiplies the zoom by `factor` (ignored unless finite and > 0).
    pub fn scale(&mut self, factor: f64) {
        if factor.is_finite() && factor > 0.0 {
            self.zoom *= factor;
        }
    }

    /// `base` moved by this orbit about `pivot` (world space).
    #[must_use]
    pub fn camera(&self, base: &Camera, pivot: DVec3) -> Camera {
        let p = base.view.transform_point3(pivot);
        // Perspective: pan and zoom are relative to the pivot's distance; parallel: absolute.
        let distance = if base.parallel || p.z.abs() < 1e-9 {
            1.0
        } else {
            p.z.abs()
        };
        let turn = DMat4::from_translation(p)
            * DMat4::from_rotation_x(self.pitch)
            * DMat4::from_rotation_y(self.yaw)
            * DMat4::from_translation(-p);
        let zoom = if self.zoom.is_finite() && self.zoom > 0.0 {
            self.zoom
        } else {
            1.0
        };
        let pan = DVec3::new(self.pan.x * distance, self.pan.y * distance, 0.0);
        let (dolly, projection) = if base.parallel {
            (
                0.0,
                DMat4::from_scale(DVec3::new(zoom, zoom, 1.0)) * base.projection,
            )
        } else {
            // The pivot moves from depth p.z to p.z / zoom.
            (p.z / zoom - p.z, base.projection)
        };
        Camera {
            view: DMat4::from_translation(pan + DVec3::new(0.0, 0.0, dolly)) * turn * base.view,
            projection,
            parallel: base.parallel,
        }
    }
}

/// The pivot the viewer orbits about: the centre of the world-space bounding box of every
/// object's vertices, the origin for a scene without vertices.
#[must_use]
pub fn pivot(scene: &Scene) -> DVec3 {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for object in &scene.objects {
        for &v in &object.mesh.positions {
            let w = object.transform.transform_point3(v.as_dvec3());
            if w.is_finite() {
                lo = lo.min(w);
                hi = hi.max(w);
            }
        }
    }
    if lo.x <= hi.x {
        (lo + hi) * 0.5
    } else {
        DVec3::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference_frame::look_at;

    fn perspective_camera() -> Camera {
        Camera {
            view: look_at(
                DVec3::new(0.0, 1.0, 5.0),
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::Y,
            )
            .unwrap()
            .matrix(),
            projection: DMat4::perspective_rh(0.8, 1.5, 0.1, 100.0),
            parallel: false,
        }
    }

    fn assert_rigid(m: DMat4) {
        let r = glam::DMat3::from_mat4(m);
        let should_be_identity = r.transpose() * r;
        assert!(
            should_be_identity.abs_diff_eq(glam::DMat3::IDENTITY, 1e-12),
            "{m}"
        );
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn no_orbit_is_the_scene_camera() {
        let base = perspective_camera();
        let moved = Orbit::default().camera(&base, DVec3::new(0.3, -0.2, 0.1));
        assert_eq!(moved, base);
    }

    #[test]
    fn turning_keeps_the_pivot_in_place_and_the_view_rigid() {
        let base = perspective_camera();
        let pivot = DVec3::new(0.5, 0.25, -1.0);
        let before = base.view.transform_point3(pivot);
        let orbit = Orbit {
            yaw: 0.7,
            pitch: -0.4,
            ..Orbit::default()
        };
        let moved = orbit.camera(&base, pivot);
        assert!(moved
            .view
            .transform_point3(pivot)
            .abs_diff_eq(before, 1e-12));
        assert_rigid(moved.view);
        // A point beside the pivot does move, and keeps its distance to the pivot.
        let q = pivot + DVec3::X;
        let (a, b) = (
            base.view.transform_point3(q),
            moved.view.transform_point3(q),
        );
        assert!(a.distance(b) > 0.1);
        assert!((b.distance(before) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_quarter_yaw_turns_the_pivot_offset_about_the_view_vertical() {
        // Camera at the origin looking down -z at a pivot 4 units ahead.
        let base = Camera {
            view: DMat4::IDENTITY,
            projection: DMat4::IDENTITY,
            parallel: false,
        };
        let pivot = DVec3::new(0.0, 0.0, -4.0);
        let orbit = Orbit {
            yaw: std::f64::consts::FRAC_PI_2,
            ..Orbit::default()
        };
        let moved = orbit.camera(&base, pivot);
        // The point one unit right of the pivot ends up one unit in front of it (towards +z).
        let q = moved.view.transform_point3(DVec3::new(1.0, 0.0, -4.0));
        assert!(q.abs_diff_eq(DVec3::new(0.0, 0.0, -5.0), 1e-12), "{q}");
    }

    #[test]
    fn zoom_dollies_a_perspective_camera_and_scales_a_parallel_window() {
        let base = perspective_camera();
        let pivot = DVec3::ZERO;
        let d = base.view.transform_point3(pivot).z;
        let orbit = Orbit {
            zoom: 2.0,
            ..Orbit::default()
        };
        let moved = orbit.camera(&base, pivot);
        assert!((moved.view.transform_point3(pivot).z - d / 2.0).abs() < 1e-12);
        assert_eq!(moved.projection, base.projection);
        let parallel = Camera {
            parallel: true,
            projection: DMat4::orthographic_rh(-2.0, 2.0, -1.0, 1.0, 0.1, 10.0),
            ..base.clone()
        };
        let zoomed = orbit.camera(&parallel, pivot);
        assert_eq!(zoomed.view, parallel.view);
        let x = zoomed.projection * glam::DVec4::new(1.0, 0.5, -1.0, 1.0);
        let x0 = parallel.projection * glam::DVec4::new(1.0, 0.5, -1.0, 1.0);
        assert!((x.x - 2.0 * x0.x).abs() < 1e-12 && (x.y - 2.0 * x0.y).abs() < 1e-12);
        assert_eq!(x.z, x0.z);
    }

    #[test]
    fn pan_is_relative_to_the_pivot_distance() {
        let base = perspective_camera();
        let pivot = DVec3::ZERO;
        let p = base.view.transform_point3(pivot);
        let orbit = Orbit {
            pan: DVec2::new(0.1, -0.2),
            ..Orbit::default()
        };
        let q = orbit.camera(&base, pivot).view.transform_point3(pivot);
        let d = p.z.abs();
        assert!(q.abs_diff_eq(p + DVec3::new(0.1 * d, -0.2 * d, 0.0), 1e-12));
    }

    #[test]
    fn pitch_is_clamped_and_bad_zoom_factors_are_ignored() {
        let mut orbit = Orbit::default();
        orbit.rotate(0.0, 10.0);
        assert_eq!(orbit.pitch, MAX_PITCH);
        orbit.rotate(0.0, -20.0);
        assert_eq!(orbit.pitch, -MAX_PITCH);
        orbit.scale(0.0);
        orbit.scale(f64::NAN);
        orbit.scale(-2.0);
        assert_eq!(orbit.zoom, 1.0);
        orbit.scale(1.25);
        assert_eq!(orbit.zoom, 1.25);
    }

    #[test]
    fn the_pivot_is_the_centre_of_the_world_bounds() {
        let mesh = crate::mesh::Mesh {
            positions: vec![
                glam::Vec3::new(-1.0, 0.0, 0.0),
                glam::Vec3::new(3.0, 2.0, 4.0),
            ],
            ..crate::mesh::Mesh::default()
        };
        let object = crate::scene::Object {
            name: "a".into(),
            mesh,
            transform: DMat4::from_translation(DVec3::new(0.0, 0.0, -10.0)),
            shading: crate::scene::ShadingMode::Phong,
        };
        let mut scene = crate::scene::Scene {
            width: 4,
            height: 4,
            background: [0.0; 4],
            camera: perspective_camera(),
            ambient: glam::Vec3::ZERO,
            lights: Vec::new(),
            materials: Vec::new(),
            textures: Vec::new(),
            objects: vec![object],
            cull_backfaces: false,
        };
        assert_eq!(pivot(&scene), DVec3::new(1.0, 1.0, -8.0));
        scene.objects.clear();
        assert_eq!(pivot(&scene), DVec3::ZERO);
    }
}
