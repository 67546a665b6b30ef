//! Line-drawn renders (thesis 2.3 and 3.2; docs/line_drawing.md): the scene's z-buffer image
//! in the style's shading, on the chosen backend, with the sketches of every object's
//! virtual lights drawn over it by the kernel's line drawing (classification, quantitative
//! visibility, chains and the line raster, CPU references), and the chains as SVG text.
//!
//! A [`LineRenderer`] builds the meshes' adjacency once and keeps it across the frames of a
//! sequence (a deformation moves vertices but keeps the topology).

use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::line_drawing::style::styled_scene;
use imsynth_kernel::line_drawing::svg::to_svg_string;
use imsynth_kernel::line_drawing::virtual_light::LineConfig;
use imsynth_kernel::line_drawing::{draw_over, DrawOptions, LineDrawing};
use imsynth_kernel::raytrace::TraceOptions;
use imsynth_kernel::scene::Scene;

use crate::error::Error;
use crate::render::{Backend, Renderer, Renderers};

/// One line-drawn frame.
#[derive(Clone, Debug, PartialEq)]
pub struct LineFrame {
    /// The z-buffer's framebuffer with its colour replaced by the styled image (lines
    /// composed over the base colour).
    pub framebuffer: Framebuffer,
    /// The chains as an SVG document.
    pub svg: String,
    /// Number of sketch edges (0 deserves a warning).
    pub sketch_edges: usize,
    /// Number of chains.
    pub chains: usize,
}

/// The line drawing of a scene's topology, kept across frames.
#[derive(Clone, Debug, PartialEq)]
pub struct LineRenderer {
    drawing: LineDrawing,
}

impl LineRenderer {
    /// The adjacency and edge attributes of `scene`'s meshes with `configs` (one per object,
    /// as [`crate::format::LoadedScene::lines`]).
    ///
    /// # Errors
    /// A mesh the adjacency refuses (non-manifold with `non_manifold = "error"`), a bad
    /// configuration, an invalid scene (all 65).
    pub fn new(scene: &Scene, configs: &[LineConfig]) -> Result<Self, Error> {
        Ok(Self {
            drawing: LineDrawing::new(scene, configs)?,
        })
    }

    /// Draws `scene` (a frame of the topology this was built for): the z-buffer of the
    /// style's scene on `backend`, the lines over it.
    ///
    /// # Errors
    /// A scene of another topology (65), a render failure.
    pub fn draw(
        &self,
        renderers: &Renderers<'_>,
        scene: &Scene,
        backend: Backend,
        options: &DrawOptions,
    ) -> Result<LineFrame, Error> {
        let styled = styled_scene(scene, options.style);
        let framebuffer = renderers.render(
            &styled,
            Renderer::Zbuffer,
            backend,
            &TraceOptions::default(),
        )?;
        let drawn = draw_over(&self.drawing, scene, options, framebuffer)?;
        let polylines = drawn.sketch.polylines(&self.drawing);
        let svg = to_svg_string([scene.width, scene.height], &polylines, &options.line);
        let mut framebuffer = drawn.framebuffer;
        framebuffer.color = drawn.image;
        Ok(LineFrame {
            framebuffer,
            svg,
            sketch_edges: drawn.sketch.sketch_count(),
            chains: drawn.sketch.chains.len(),
        })
    }
}
