//! Animated scenes (issue 5; thesis 2.4.3 and A.3): the master clock and the deformation
//! hierarchy of a scene's objects, and the scene of one frame with every deformed mesh
//! replaced, deformed on the GPU (`imsynth_vk::deform`, before rasterization or ray tracing)
//! or by the CPU reference (`imsynth_kernel::deform`, in `f64`).
//!
//! Deformations act in object coordinates, before the object's `transforms`; normals follow
//! Barr's rule `normalize(det(J) J^-T n)`, so shading stays exact.

use std::borrow::Cow;

use imsynth_kernel::deform::{DeformError, Hierarchy, MasterClock, ResolvedStack};
use imsynth_kernel::mesh::{Mesh, MeshError};
use imsynth_kernel::scene::{in_coordinate_range, Scene};
use imsynth_vk::deform::{DeformStage, GpuDeformError};

use crate::error::Error;

/// The master clock and one hierarchy node per scene object (same order).
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// The frames and their times.
    pub clock: MasterClock,
    /// The objects' deformations.
    pub hierarchy: Hierarchy,
}

impl Animation {
    /// No deformation, one frame at time 0.
    #[must_use]
    pub fn still(objects: usize) -> Self {
        Self {
            clock: MasterClock {
                frames: 1,
                start: 0.0,
                end: 0.0,
            },
            hierarchy: Hierarchy {
                nodes: vec![Default::default(); objects],
            },
        }
    }

    /// Whether object `i` is deformed: it or one of its ancestors has deformations.
    #[must_use]
    pub fn is_deformed(&self, i: usize) -> bool {
        let nodes = &self.hierarchy.nodes;
        let (mut at, mut hops) = (Some(i), 0);
        while let Some(n) = at.and_then(|j| nodes.get(j)) {
            if !n.stack.entries.is_empty() {
                return true;
            }
            hops += 1;
            if hops > nodes.len() {
                return false;
            }
            at = n.parent;
        }
        false
    }

    /// Whether any object is deformed.
    #[must_use]
    pub fn is_animated(&self) -> bool {
        (0..self.hierarchy.nodes.len()).any(|i| self.is_deformed(i))
    }

    /// The time of `frame`.
    ///
    /// # Errors
    /// A frame past the clock's last ([`Error::Request`]).
    pub fn time(&self, frame: u32) -> Result<f64, Error> {
        self.clock.time(frame).ok_or_else(|| {
            Error::Request(format!(
                "frame {frame} is past the master clock's {} frame(s) (frames 0..{})",
                self.clock.frames, self.clock.frames
            ))
        })
    }

    /// The resolved stack of every deformed object at `time` (`None` for the others).
    ///
    /// # Errors
    /// The first object whose stack does not resolve, with its index.
    pub fn stacks(&self, time: f64) -> Result<Vec<Option<ResolvedStack>>, (usize, DeformError)> {
        (0..self.hierarchy.nodes.len())
            .map(|i| {
                if self.is_deformed(i) {
                    self.hierarchy.at(i, time).map(Some).map_err(|e| (i, e))
                } else {
                    Ok(None)
                }
            })
            .collect()
    }
}

/// Where deformations run.
pub enum Deformer<'a, 'c> {
    /// The GPU kernel.
    Gpu(&'a DeformStage<'c>),
    /// The CPU reference.
    Cpu,
}

/// `scene` at `frame` of `animation`: every deformed object's mesh replaced by its deformed
/// mesh. A scene without deformations is returned as it is (borrowed, not copied).
///
/// # Errors
/// A frame past the clock, a stack that does not resolve or a mesh that does not deform
/// (65, naming the object and frame), or a Vulkan failure.
pub fn frame_scene<'s>(
    scene: &'s Scene,
    animation: &Animation,
    frame: u32,
    deformer: &Deformer<'_, '_>,
) -> Result<Cow<'s, Scene>, Error> {
    let named = |i: usize, source: DeformError| deform_error(scene, i, frame, source);
    let stacks = frame_stacks(scene, animation, frame)?;
    let jobs: Vec<(usize, &ResolvedStack)> = stacks
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.as_ref().map(|s| (i, s)))
        .filter(|(i, _)| *i < scene.objects.len())
        .collect();
    if jobs.is_empty() {
        return Ok(Cow::Borrowed(scene));
    }
    let mut out = scene.clone();
    match deformer {
        Deformer::Cpu => {
            for &(i, stack) in &jobs {
                out.objects[i].mesh = stack
                    .deform_mesh(&scene.objects[i].mesh)
                    .map_err(|e| named(i, e))?;
            }
        }
        Deformer::Gpu(stage) => {
            let pairs: Vec<_> = jobs
                .iter()
                .map(|&(i, s)| (&scene.objects[i].mesh, s))
                .collect();
            let (meshes, _) = stage.deform_meshes(&pairs).map_err(|e| match e {
                // The stacks and meshes are checked before anything runs; name the first object.
                GpuDeformError::Deform(d) => named(jobs[0].0, d),
                GpuDeformError::Vk(v) => Error::Vk(v),
            })?;
            for (&(i, _), mesh) in jobs.iter().zip(meshes) {
                out.objects[i].mesh = mesh;
            }
        }
    }
    for &(i, _) in &jobs {
        let object = &out.objects[i];
        check_placed(&object.mesh, &object.transform).map_err(|e| named(i, e))?;
    }
    Ok(Cow::Owned(out))
}

/// The resolved stack of every deformed object of `scene` at `frame` (`None` for the others).
///
/// # Errors
/// A frame past the clock, or a stack that does not resolve (65, naming the object and frame).
pub fn frame_stacks(
    scene: &Scene,
    animation: &Animation,
    frame: u32,
) -> Result<Vec<Option<ResolvedStack>>, Error> {
    let time = animation.time(frame)?;
    animation
        .stacks(time)
        .map_err(|(i, e)| deform_error(scene, i, frame, e))
}

/// The error of object `i` of `scene` failing to deform at `frame` (65).
#[must_use]
pub fn deform_error(scene: &Scene, i: usize, frame: u32, source: DeformError) -> Error {
    Error::Deform {
        object: scene
            .objects
            .get(i)
            .map_or_else(|| format!("objects[{i}]"), |o| o.name.clone()),
        frame,
        source,
    }
}

/// The error of a deformed position of object `i` at vertex `index` that is not finite or,
/// placed, outside the coordinate range (the GPU placement's flag), as [`check_placed`]
/// reports the latter.
#[must_use]
pub fn placement_error(scene: &Scene, i: usize, frame: u32, index: usize) -> Error {
    let source = MeshError::OutOfRange {
        attribute: PLACED_POSITION,
        index,
    };
    deform_error(scene, i, frame, source.into())
}

/// The attribute named when a deformed position is not finite.
const DEFORMED_POSITION: &str = "deformed position";
/// The attribute named when a deformed position, placed in the world, is out of range (the
/// same words as [`DEFORMED_POSITION`]: the GPU flag does not tell the two apart).
const PLACED_POSITION: &str = "deformed position";

/// Checks that a deformed mesh's positions are finite and that, placed by the object's
/// `transform`, they lie in the renderers' coordinate range
/// ([`imsynth_kernel::scene::MAX_COORDINATE`]).
///
/// # Errors
/// The first vertex that is not finite, else the first placed out of range.
pub fn check_placed(mesh: &Mesh, transform: &glam::DMat4) -> Result<(), DeformError> {
    check_finite(mesh)?;
    let placed = |p: &glam::Vec3| transform.transform_point3(p.as_dvec3()).to_array();
    match mesh
        .positions
        .iter()
        .position(|p| !in_coordinate_range(placed(p)))
    {
        Some(index) => Err(MeshError::OutOfRange {
            attribute: PLACED_POSITION,
            index,
        }
        .into()),
        None => Ok(()),
    }
}

/// Checks that a deformed mesh's positions are finite (a control function can overflow).
///
/// # Errors
/// The first vertex that is not finite.
pub fn check_finite(mesh: &Mesh) -> Result<(), DeformError> {
    match mesh.positions.iter().position(|p| !p.is_finite()) {
        Some(index) => Err(MeshError::NonFinite {
            attribute: DEFORMED_POSITION,
            index,
        }
        .into()),
        None => Ok(()),
    }
}
