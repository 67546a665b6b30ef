//! CPU reference of the compute ray tracer (DESIGN §4; course VIII.4.4 ray tracing, IX.7.2
//! cast shadows), the twin of `shaders/raytrace/*.comp`.
//!
//! [`prepare`] flattens the scene exactly as the z-buffer does (`gpu_scene::prepare`), builds a
//! binned-SAH BVH over the world-space triangles ([`crate::bvh`]), stores the triangles in
//! leaf order ([`layout::RtTriangle`]) and the ray-tracing material fields
//! ([`layout::RtMaterial`]); [`TraceScene::render`] traces one Whitted ray tree per pixel
//! ([`whitted`]) with the watertight intersection and ordered traversal of [`intersect`].
//! The output has the z-buffer's channels (colour, view depth, normal oriented towards the
//! viewer, object id + 1, triangle id + 1), so the two renderers compare pixel by pixel.

pub mod intersect;
pub mod layout;
pub mod whitted;

pub use intersect::{closest_hit, occluded, Accel};
pub use layout::{Hit, Ray, RtMaterial, RtTriangle, TraceParams, NO_HIT};
pub use whitted::{trace_pixel, TraceInputs, TracedPixel, MAX_TRACE_DEPTH};

use crate::bvh::{build, Bvh, BvhError, BvhOptions};
use crate::framebuffer::Framebuffer;
use crate::gpu_scene::prepare::{prepare as prepare_raster, Prepared};
use crate::scene::{Scene, SceneError};
use glam::Vec3;

/// Ray-tracing options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceOptions {
    /// Reflection/refraction bounces after the primary hit, 0 ..= [`MAX_TRACE_DEPTH`]
    /// (default 4).
    pub max_depth: u32,
    /// Cast shadow rays (default true); without them every light reaches every point.
    pub shadows: bool,
    /// BVH build parameters.
    pub bvh: BvhOptions,
}

impl Default for TraceOptions {
    fn default() -> Self {
        Self {
            max_depth: 4,
            shadows: true,
            bvh: BvhOptions::default(),
        }
    }
}

/// Why a scene cannot be ray traced.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TraceError {
    /// The scene does not validate.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The BVH cannot be built.
    #[error(transparent)]
    Bvh(#[from] BvhError),
    /// `max_depth` is over the stack's capacity.
    #[error("ray depth {depth} exceeds the limit of {limit}")]
    Depth {
        /// Requested depth.
        depth: u32,
        /// [`MAX_TRACE_DEPTH`].
        limit: u32,
    },
    /// A material's ray-tracing fields are out of range.
    #[error("material {index}: {reason}")]
    Material {
        /// Material index.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// The view-projection matrix has no usable inverse, or its primary rays are degenerate.
    #[error("the camera's view-projection matrix is singular or gives no primary rays")]
    Camera,
}

/// A scene ready to trace: the z-buffer's flattening plus the BVH, the triangles in leaf order,
/// the ray-tracing materials and constants.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceScene {
    /// The flattened scene (shared with the z-buffer).
    pub prepared: Prepared,
    /// The BVH (with its statistics).
    pub bvh: Bvh,
    /// Triangles in BVH leaf order.
    pub triangles: Vec<RtTriangle>,
    /// Ray-tracing materials, same index as `prepared.materials`.
    pub materials: Vec<RtMaterial>,
    /// Ray-tracing constants.
    pub params: TraceParams,
}

fn rt_material(index: usize, m: &crate::scene::Material) -> Result<RtMaterial, TraceError> {
    let bad = |reason: String| Err(TraceError::Material { index, reason });
    let unit = |v: f32| (0.0..=1.0).contains(&v);
    if !unit(m.reflectivity) || !unit(m.transparency) {
        return bad(format!(
            "reflectivity {} and transparency {} must lie in [0, 1]",
            m.reflectivity, m.transparency
        ));
    }
    if m.reflectivity + m.transparency > 1.0 {
        return bad(format!(
            "reflectivity + transparency = {} exceeds 1",
            m.reflectivity + m.transparency
        ));
    }
    if !(m.ior.is_finite() && m.ior > 0.0) {
        return bad(format!(
            "index of refraction {} must be finite and > 0",
            m.ior
        ));
    }
    Ok(RtMaterial {
        reflectivity: m.reflectivity,
        transparency: m.transparency,
        ior: m.ior,
        pad: 0,
    })
}

/// The world-space corners of every triangle of a flattened scene.
#[must_use]
pub fn world_triangles(p: &Prepared) -> Vec<[Vec3; 3]> {
    let at = |i: u32| {
        let i = 3 * i as usize;
        Vec3::new(p.positions[i], p.positions[i + 1], p.positions[i + 2])
    };
    p.indices
        .chunks_exact(3)
        .map(|t| [at(t[0]), at(t[1]), at(t[2])])
        .collect()
}

/// Flattens `scene`, builds its BVH and checks the options and materials.
///
/// # Errors
/// An invalid scene, material or option, a singular camera, or a BVH that cannot be built.
pub fn prepare(scene: &Scene, options: &TraceOptions) -> Result<TraceScene, TraceError> {
    if options.max_depth > MAX_TRACE_DEPTH {
        return Err(TraceError::Depth {
            depth: options.max_depth,
            limit: MAX_TRACE_DEPTH,
        });
    }
    let prepared = prepare_raster(scene)?;
    let mut materials = scene
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| rt_material(i, m))
        .collect::<Result<Vec<_>, _>>()?;
    if materials.is_empty() {
        materials.push(RtMaterial {
            ior: 1.0,
            ..RtMaterial::default()
        });
    }
    let rays = whitted::primary_rays(&scene.camera, scene.width, scene.height)
        .ok_or(TraceError::Camera)?;
    let world = world_triangles(&prepared);
    let bvh = build(&world, &options.bvh)?;
    let triangles = RtTriangle::in_leaf_order(&world, &bvh.order);
    let [ray_origin, origin_dx, origin_dy, ray_dir, dir_dx, dir_dy, near_a, near_b, far_a, far_b] =
        rays;
    let params = TraceParams {
        ray_origin,
        origin_dx,
        origin_dy,
        ray_dir,
        dir_dx,
        dir_dy,
        near_a,
        near_b,
        far_a,
        far_b,
        max_depth: options.max_depth,
        shadows: u32::from(options.shadows),
        node_count: bvh.nodes.len() as u32,
        triangle_count: prepared.params.triangle_count,
    };
    Ok(TraceScene {
        prepared,
        bvh,
        triangles,
        materials,
        params,
    })
}

impl TraceScene {
    /// The BVH and its triangles.
    #[must_use]
    pub fn accel(&self) -> Accel<'_> {
        Accel {
            nodes: &self.bvh.nodes,
            triangles: &self.triangles,
        }
    }

    /// Everything the per-pixel kernel reads.
    #[must_use]
    pub fn inputs(&self) -> TraceInputs<'_> {
        TraceInputs {
            scene: self.prepared.view(),
            params: &self.params,
            accel: self.accel(),
            rt_materials: &self.materials,
        }
    }

    /// Traces row `y` (a unit of work for callers that spread rows over threads).
    #[must_use]
    pub fn trace_row(&self, y: u32) -> Vec<TracedPixel> {
        let inputs = self.inputs();
        (0..self.prepared.params.width)
            .map(|x| trace_pixel(&inputs, x, y))
            .collect()
    }

    /// Assembles traced rows (top first) into a framebuffer.
    #[must_use]
    pub fn framebuffer(&self, pixels: impl IntoIterator<Item = TracedPixel>) -> Framebuffer {
        let f = &self.prepared.params;
        let mut fb = Framebuffer::new(f.width, f.height, f.background);
        for (i, px) in pixels.into_iter().enumerate().take(fb.len()) {
            fb.color[i] = px.color;
            fb.depth[i] = px.depth;
            fb.normal[i] = px.normal;
            fb.id[i] = px.id;
            fb.prim[i] = px.prim;
        }
        fb
    }

    /// Traces every pixel, single-threaded.
    #[must_use]
    pub fn render(&self) -> Framebuffer {
        self.framebuffer((0..self.prepared.params.height).flat_map(|y| self.trace_row(y)))
    }
}

/// Ray traces `scene` on the CPU (the reference of `imsynth_vk::raytrace`).
///
/// # Errors
/// As [`prepare`].
pub fn render(scene: &Scene, options: &TraceOptions) -> Result<Framebuffer, TraceError> {
    Ok(prepare(scene, options)?.render())
}
