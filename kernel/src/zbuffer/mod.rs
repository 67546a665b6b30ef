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

/// Renders `scene` with the CPU reference z-buffer.
///
/// # Errors
/// The scene does not validate.
pub fn render(scene: &Scene) -> Result<Framebuffer, SceneError> {
    render_stages(scene).map(|s| s.framebuffer)
}
