//! CPU reference of the compute z-buffer (DESIGN §3), one module per GPU stage, mirroring
//! `shaders/zbuffer/*.comp` with the same names, order of operations and data layout (STYLE:
//! a CPU twin for every GPU kernel), so any single stage can be swapped and compared.

pub mod clip;
pub mod coverage;
pub mod layout;
pub mod resolve;
pub mod setup;
pub mod vertex;

use crate::framebuffer::Framebuffer;
use crate::scene::{Scene, SceneError};

/// Every intermediate of a CPU render, for stage-by-stage comparison with the GPU.
#[derive(Clone, Debug)]
pub struct Stages {
    /// The flattened scene.
    pub prepared: crate::gpu_scene::prepare::Prepared,
    /// Vertex stage output.
    pub clip: Vec<[f32; 4]>,
    /// Clip stage output.
    pub subs: Vec<layout::SubTri>,
    /// Setup stage output.
    pub setup: Vec<layout::SetupTri>,
    /// Raster stage output: the visibility buffer.
    pub vis: Vec<u64>,
    /// Resolve stage output.
    pub framebuffer: Framebuffer,
}

/// Runs every stage of the CPU z-buffer on `scene`.
///
/// # Errors
/// The scene does not validate.
pub fn render_stages(scene: &Scene) -> Result<Stages, SceneError> {
    let prepared = crate::gpu_scene::prepare::prepare(scene)?;
    let f = prepared.params;
    let clip = vertex::transform_vertices(&f.view_proj, &prepared.positions);
    let subs = clip::clip_stage(&clip, &prepared.indices, f.guard);
    let setup = setup::setup_stage(&subs, f.width, f.height, f.cull_backfaces != 0);
    let vis = coverage::raster_stage(&setup, f.width, f.height);
    let inputs = resolve::ResolveInputs {
        scene: prepared.view(),
        clip: &clip,
    };
    let framebuffer = resolve::resolve_stage(&inputs, &vis);
    Ok(Stages {
        prepared,
        clip,
        subs,
        setup,
        vis,
        framebuffer,
    })
}

/// The z-buffer's stages in order, as the GPU runs them (the clip stage includes setup, the
/// raster stage both the small-triangle and the tile pass). `imsynth render --gpu-from STAGE`
/// runs the CPU reference before `STAGE` and the GPU kernels from it on, so a disagreement
/// between the two is found stage by stage (vello's practice).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// World to clip space.
    Vertex,
    /// Culling, homogeneous clipping and setup.
    Clip,
    /// Coverage into the visibility buffer.
    Raster,
    /// Shading of the visible triangles.
    Resolve,
}

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 4] = [Stage::Vertex, Stage::Clip, Stage::Raster, Stage::Resolve];

    /// The stage's name (the `zbuffer.<name>` dispatch labels start with it).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Vertex => "vertex",
            Self::Clip => "clip",
            Self::Raster => "raster",
            Self::Resolve => "resolve",
        }
    }
}

/// What the CPU stages before a [`Stage`] hand to the GPU: the outputs a GPU run starting there
/// reads instead of computing them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Handoff {
    /// Clip-space vertices (from [`Stage::Clip`] on).
    pub clip: Option<Vec<[f32; 4]>>,
    /// Set-up triangles, dropped ones included (from [`Stage::Raster`] on: raster only).
    pub setup: Option<Vec<layout::SetupTri>>,
    /// The visibility buffer (from [`Stage::Resolve`] on).
    pub vis: Option<Vec<u64>>,
}

/// Runs the CPU stages of `prepared` that come before `start`.
#[must_use]
pub fn cpu_before(prepared: &crate::gpu_scene::prepare::Prepared, start: Stage) -> Handoff {
    let f = prepared.params;
    if start == Stage::Vertex {
        return Handoff::default();
    }
    let clip = vertex::transform_vertices(&f.view_proj, &prepared.positions);
    if start == Stage::Clip {
        return Handoff {
            clip: Some(clip),
            ..Handoff::default()
        };
    }
    let subs = clip::clip_stage(&clip, &prepared.indices, f.guard);
    let setup = setup::setup_stage(&subs, f.width, f.height, f.cull_backfaces != 0);
    if start == Stage::Raster {
        return Handoff {
            clip: Some(clip),
            setup: Some(setup),
            vis: None,
        };
    }
    let vis = coverage::raster_stage(&setup, f.width, f.height);
    Handoff {
        clip: Some(clip),
        setup: None,
        vis: Some(vis),
    }
}

/// Renders `scene` with the CPU reference z-buffer.
///
/// # Errors
/// The scene does not validate.
pub fn render(scene: &Scene) -> Result<Framebuffer, SceneError> {
    render_stages(scene).map(|s| s.framebuffer)
}
