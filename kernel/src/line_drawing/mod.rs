//! Line drawings from 3D models (the "Alhambra" thesis, chapters 2.3 and 3.2): sketches
//! selected by virtual lights, joined into chains, with the quantitative visibility of every
//! piece, drawn by a line rasterizer in the thesis' three modes and six styles (3.5).
//!
//! The thesis' algorithm (2.3.1, 3.2) and where each step lives:
//!
//! ```text
//! for all objects:
//!     classify and select edges            classify (virtual_light: the configuration)
//!     compute intersections between edges  visibility (pieces and quantitative visibility)
//!     form chains of edges                 chain
//! visualise the chains                     raster (modes 1-3), style (six styles), svg
//! ```
//!
//! [`LineDrawing`] is built once for a scene's topology (the [`adjacency::Adjacency`] of every
//! mesh, the edge attributes); each frame of a deformation sequence gives new positions through
//! [`LineDrawing::frame`]. Every pass that has a GPU kernel (`imsynth_vk::line_drawing`) is
//! written here as its CPU twin.

pub mod adjacency;
pub mod chain;
pub mod classify;
pub mod detmath;
pub mod layout;
pub mod project;
pub mod raster;
pub mod style;
pub mod svg;
pub mod virtual_light;
pub mod visibility;

use glam::Vec3;

use crate::framebuffer::Framebuffer;
use crate::scene::{Scene, SceneError};
use adjacency::{Adjacency, NONE};
use chain::{Chain, Continuation, QiPieces, WholeEdges};
use classify::ClassifyInputs;
use layout::{edge_word, GpuEdge, GpuFace, GpuLineObject, GpuVirtualLight};
use project::Projection;
use raster::{LineImage, LineStyle, Mode, Primitives};
use style::Style;
use virtual_light::{LightFrame, LineConfig};
use visibility::{GridSize, Pieces, Visibility};

/// What went wrong in a line drawing, with the element or field it concerns.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LineDrawingError {
    /// A mesh cannot be used (index out of range, position not finite).
    #[error("mesh: {0}")]
    Mesh(String),
    /// A frame's mesh does not have the topology the drawing was built for.
    #[error("topology changed: {0}")]
    Topology(String),
    /// An edge shared by more than two triangles, or by two that run it the same way.
    #[error("non-manifold edge between vertices {} and {} (triangles {faces:?}): {reason}", vertices[0], vertices[1])]
    NonManifoldEdge {
        /// The edge's mesh vertices.
        vertices: [u32; 2],
        /// The triangles using it.
        faces: Vec<u32>,
        /// What is wrong.
        reason: &'static str,
    },
    /// More elements than `u32` indices hold.
    #[error("{count} {what} exceed u32 indices")]
    TooLarge {
        /// What is counted.
        what: &'static str,
        /// How many.
        count: u128,
    },
    /// A field of a line configuration (`virtual_lights[1].face1.lower`).
    #[error("{path}: {reason}")]
    Config {
        /// The field.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A problem with one object.
    #[error("object {index} '{name}': {source}")]
    Object {
        /// Object index in the scene.
        index: usize,
        /// Object name.
        name: String,
        /// The problem.
        source: Box<LineDrawingError>,
    },
    /// The scene does not validate.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

impl LineDrawingError {
    fn in_object(self, index: usize, name: &str) -> Self {
        Self::Object {
            index,
            name: name.into(),
            source: Box::new(self),
        }
    }
}

fn count_u32(what: &'static str, n: usize) -> Result<u32, LineDrawingError> {
    u32::try_from(n).map_err(|_| LineDrawingError::TooLarge {
        what,
        count: n as u128,
    })
}

/// One object's part of a [`LineDrawing`].
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectLines {
    /// The mesh's adjacency.
    pub adjacency: Adjacency,
    /// The validated configuration.
    pub config: LineConfig,
    /// First global vertex, edge and face of the object.
    pub offsets: Offsets,
}

/// Where an object's elements start in the global (scene-order) numbering.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Offsets {
    /// First vertex.
    pub vertex: u32,
    /// First edge.
    pub edge: u32,
    /// First face (the scene's flattened triangle order).
    pub face: u32,
    /// First light.
    pub light: u32,
}

/// The per-topology setup of a scene's line drawing: adjacencies, edge attributes and the
/// classification's edge and face records, kept across the frames of a sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct LineDrawing {
    objects: Vec<ObjectLines>,
    edges: Vec<GpuEdge>,
    faces: Vec<GpuFace>,
    vertex_count: u32,
    light_count: u32,
}

/// The per-frame inputs of the classification (world positions, lights) and the camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// World positions, `xyz` packed, global vertex order (each object's transform applied in
    /// `f64`, rounded once).
    pub positions: Vec<f32>,
    /// Every object's lights resolved to world space.
    pub lights: Vec<GpuVirtualLight>,
    /// Objects' light ranges and combinations.
    pub objects: Vec<GpuLineObject>,
    /// Eye (w = 1) or direction towards the viewer (w = 0).
    pub eye: [f32; 4],
    /// The camera of the frame.
    pub camera: crate::scene::Camera,
    /// Image size.
    pub size: [u32; 2],
}

impl LineDrawing {
    /// Builds the adjacency and edge attributes of every object of `scene` with its
    /// configuration (`configs[i]` for object `i`; missing ones get
    /// [`LineConfig::default`], the external sketches).
    ///
    /// # Errors
    /// An invalid scene, a configuration error or a mesh the adjacency refuses, naming the
    /// object; more configurations than objects.
    pub fn new(scene: &Scene, configs: &[LineConfig]) -> Result<Self, LineDrawingError> {
        scene.validate()?;
        if configs.len() > scene.objects.len() {
            return Err(LineDrawingError::Config {
                path: "objects".into(),
                reason: format!(
                    "{} line configurations for {} objects",
                    configs.len(),
                    scene.objects.len()
                ),
            });
        }
        let mut drawing = Self {
            objects: Vec::with_capacity(scene.objects.len()),
            edges: Vec::new(),
            faces: Vec::new(),
            vertex_count: 0,
            light_count: 0,
        };
        let default = LineConfig::default();
        for (i, obj) in scene.objects.iter().enumerate() {
            let config = configs.get(i).unwrap_or(&default);
            let within = |e: LineDrawingError| e.in_object(i, &obj.name);
            config.validate().map_err(within)?;
            let adjacency = Adjacency::new(&obj.mesh, config.non_manifold).map_err(within)?;
            let offsets = Offsets {
                vertex: drawing.vertex_count,
                edge: count_u32("edges", drawing.edges.len()).map_err(within)?,
                face: count_u32("faces", drawing.faces.len()).map_err(within)?,
                light: drawing.light_count,
            };
            let attributes = config.edge_attributes(&adjacency, &obj.mesh.positions);
            let global = |v: u32, base: u32| if v == NONE { NONE } else { v + base };
            for (edge, &attributes) in adjacency.edges().iter().zip(&attributes) {
                drawing.edges.push(GpuEdge {
                    v: edge.v.map(|v| v + offsets.vertex),
                    opposite: edge.opposite.map(|v| global(v, offsets.vertex)),
                    faces: edge.faces.map(|f| global(f, offsets.face)),
                    object: i as u32,
                    attributes,
                });
            }
            for (f, t) in adjacency.triangles().iter().enumerate() {
                drawing.faces.push(GpuFace {
                    v: t.map(|v| v + offsets.vertex),
                    edges: adjacency
                        .face_edges(f as u32)
                        .map(|e| global(e, offsets.edge)),
                    object: i as u32,
                    pad: 0,
                });
            }
            drawing.vertex_count = offsets
                .vertex
                .checked_add(count_u32("vertices", obj.mesh.positions.len()).map_err(within)?)
                .ok_or(LineDrawingError::TooLarge {
                    what: "vertices",
                    count: u128::from(offsets.vertex) + obj.mesh.positions.len() as u128,
                })
                .map_err(within)?;
            drawing.light_count += config.lights.len() as u32;
            count_u32("edges", drawing.edges.len()).map_err(within)?;
            count_u32("faces", drawing.faces.len()).map_err(within)?;
            drawing.objects.push(ObjectLines {
                adjacency,
                config: config.clone(),
                offsets,
            });
        }
        Ok(drawing)
    }

    /// The objects' setups.
    #[must_use]
    pub fn objects(&self) -> &[ObjectLines] {
        &self.objects
    }

    /// Every edge (global numbering).
    #[must_use]
    pub fn edges(&self) -> &[GpuEdge] {
        &self.edges
    }

    /// Every face (global numbering, the scene's flattened triangle order).
    #[must_use]
    pub fn faces(&self) -> &[GpuFace] {
        &self.faces
    }

    /// Total number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> u32 {
        self.vertex_count
    }

    /// The per-frame inputs for `scene`, which must have the topology the drawing was built
    /// from (its meshes' positions, object transforms, camera and image size may change).
    ///
    /// # Errors
    /// A different number of objects, a mesh with other triangles or vertex count, a position
    /// that is not finite, or an invalid scene.
    pub fn frame(&self, scene: &Scene) -> Result<Frame, LineDrawingError> {
        scene.validate()?;
        if scene.objects.len() != self.objects.len() {
            return Err(LineDrawingError::Topology(format!(
                "{} objects, the drawing was built for {}",
                scene.objects.len(),
                self.objects.len()
            )));
        }
        let mut positions = Vec::with_capacity(3 * self.vertex_count as usize);
        let mut lights = Vec::with_capacity(self.light_count as usize);
        let mut objects = Vec::with_capacity(self.objects.len());
        for (i, (obj, lines)) in scene.objects.iter().zip(&self.objects).enumerate() {
            let within = |e: LineDrawingError| e.in_object(i, &obj.name);
            if !lines.adjacency.matches(&obj.mesh) {
                return Err(within(LineDrawingError::Topology(
                    "the mesh's triangles or vertex count differ".into(),
                )));
            }
            lines
                .adjacency
                .check_positions(&obj.mesh.positions)
                .map_err(within)?;
            positions.extend(obj.mesh.positions.iter().flat_map(|p| {
                obj.transform
                    .transform_point3(p.as_dvec3())
                    .as_vec3()
                    .to_array()
            }));
            let light_frame = LightFrame::new(&scene.camera, obj.transform);
            lights.extend(
                lines
                    .config
                    .lights
                    .iter()
                    .map(|s| virtual_light::resolve(s, &light_frame)),
            );
            objects.push(lines.config.gpu_object(lines.offsets.light));
        }
        Ok(Frame {
            positions,
            lights,
            objects,
            eye: crate::gpu_scene::prepare::eye(&scene.camera),
            camera: scene.camera.clone(),
            size: [scene.width, scene.height],
        })
    }

    /// The classification inputs of `frame`.
    #[must_use]
    pub fn classify_inputs<'a>(&'a self, frame: &'a Frame) -> ClassifyInputs<'a> {
        ClassifyInputs {
            positions: &frame.positions,
            edges: &self.edges,
            faces: &self.faces,
            lights: &frame.lights,
            objects: &frame.objects,
            eye: frame.eye,
        }
    }
}

/// How a frame is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawOptions {
    /// Visualisation mode (thesis 3.5, modes 1-3).
    pub mode: Mode,
    /// Result style.
    pub style: Style,
    /// Stroke widths, colours, caps and joins.
    pub line: LineStyle,
    /// Spatial grid of the visibility pass.
    pub grid: GridSize,
    /// Interior or exterior continuation of chains.
    pub continuation: Continuation,
    /// Background of the wireframe and sketch styles.
    pub paper: [f32; 4],
}

impl Default for DrawOptions {
    fn default() -> Self {
        Self {
            mode: Mode::Quantitative,
            style: Style::Flat,
            line: LineStyle::default(),
            grid: GridSize::Auto,
            continuation: Continuation::Exterior,
            paper: [1.0, 1.0, 1.0, 1.0],
        }
    }
}

/// A frame's sketches: the classification words, the visibility inputs and pieces (mode 1),
/// and the chains.
#[derive(Clone, Debug, PartialEq)]
pub struct Sketch {
    /// The frame's projection.
    pub projection: Projection,
    /// Edge words of the classification.
    pub edge_words: Vec<u32>,
    /// Face words.
    pub face_words: Vec<u32>,
    /// Sketch edges in integer coordinates with their grid (mode 1).
    pub visibility: Option<Visibility>,
    /// Their pieces, once computed (by the CPU twin or the GPU).
    pub pieces: Option<Pieces>,
    /// The chains.
    pub chains: Vec<Chain>,
}

impl Sketch {
    /// Everything that follows the classification of `frame`, except the pieces: the
    /// visibility inputs when the mode needs them, and the chains.
    ///
    /// # Errors
    /// Sizes past `u32` indices.
    pub fn new(
        drawing: &LineDrawing,
        frame: &Frame,
        edge_words: Vec<u32>,
        face_words: Vec<u32>,
        options: &DrawOptions,
    ) -> Result<Self, LineDrawingError> {
        let projection = Projection::new(frame);
        let visibility = if options.mode == Mode::Quantitative && options.style != Style::Wireframe
        {
            Some(Visibility::new(
                drawing,
                &projection,
                &edge_words,
                options.grid,
            )?)
        } else {
            None
        };
        let chains = chain::build(
            drawing,
            &edge_words,
            &face_words,
            &projection,
            options.continuation,
        );
        Ok(Self {
            projection,
            edge_words,
            face_words,
            visibility,
            pieces: None,
            chains,
        })
    }

    /// Number of sketch edges (a scene without any deserves a warning).
    #[must_use]
    pub fn sketch_count(&self) -> usize {
        self.edge_words
            .iter()
            .filter(|w| *w & edge_word::SKETCH != 0)
            .count()
    }

    /// The primitives of the strokes for `options` (mode 1 needs the pieces).
    #[must_use]
    pub fn primitives(&self, drawing: &LineDrawing, options: &DrawOptions) -> Primitives {
        let (p, words) = (&self.projection, &self.edge_words);
        if options.style == Style::Wireframe {
            let all: Vec<u32> = (0..drawing.edges().len() as u32).collect();
            return raster::edge_primitives(drawing, words, p, &all, &options.line, false);
        }
        match (options.mode, &self.visibility, &self.pieces) {
            (Mode::Edges, _, _) => {
                let sketch: Vec<u32> = (0..words.len() as u32)
                    .filter(|&e| words[e as usize] & edge_word::SKETCH != 0)
                    .collect();
                raster::edge_primitives(drawing, words, p, &sketch, &options.line, true)
            }
            (Mode::Quantitative, Some(visibility), Some(pieces)) => {
                let qi = QiPieces { visibility, pieces };
                raster::chain_primitives(
                    drawing,
                    words,
                    p,
                    &self.chains,
                    &qi,
                    &options.line,
                    options.mode,
                )
            }
            _ => {
                let whole = WholeEdges {
                    projection: p,
                    drawing,
                };
                raster::chain_primitives(
                    drawing,
                    words,
                    p,
                    &self.chains,
                    &whole,
                    &options.line,
                    options.mode,
                )
            }
        }
    }

    /// The chains as polylines (with their visibility when the pieces are known).
    #[must_use]
    pub fn polylines(&self, drawing: &LineDrawing) -> Vec<svg::Polyline> {
        let (p, words) = (&self.projection, &self.edge_words);
        match (&self.visibility, &self.pieces) {
            (Some(visibility), Some(pieces)) => svg::polylines(
                drawing,
                words,
                p,
                &self.chains,
                &QiPieces { visibility, pieces },
            ),
            _ => svg::polylines(
                drawing,
                words,
                p,
                &self.chains,
                &WholeEdges {
                    projection: p,
                    drawing,
                },
            ),
        }
    }
}

/// A frame drawn by the CPU references.
#[derive(Clone, Debug, PartialEq)]
pub struct Drawn {
    /// Sketches, pieces and chains.
    pub sketch: Sketch,
    /// The strokes' primitives.
    pub prims: Primitives,
    /// The line image.
    pub lines: LineImage,
    /// The z-buffer's framebuffer of the styled scene.
    pub framebuffer: Framebuffer,
    /// The styled colour image.
    pub image: Vec<[f32; 4]>,
}

/// Draws `scene` (of the drawing's topology) entirely with the CPU references: classification,
/// visibility (mode 1), chains, the z-buffer of [`style::styled_scene`], the line raster and
/// the style.
///
/// # Errors
/// A scene of another topology, an invalid scene, sizes past `u32` indices.
pub fn draw_cpu(
    drawing: &LineDrawing,
    scene: &Scene,
    options: &DrawOptions,
) -> Result<Drawn, LineDrawingError> {
    let framebuffer = crate::zbuffer::render(&style::styled_scene(scene, options.style))?;
    draw_over(drawing, scene, options, framebuffer)
}

/// Draws `scene` over `framebuffer`, the z-buffer's image of [`style::styled_scene`] of
/// `scene` for `options.style` (from the CPU reference or the GPU kernel): classification,
/// visibility (mode 1) and chains by the CPU references, the line raster depth-tested against
/// the framebuffer's depth (modes 2 and 3), and the style.
///
/// # Errors
/// A scene of another topology, an invalid scene, sizes past `u32` indices, a framebuffer of
/// another size.
pub fn draw_over(
    drawing: &LineDrawing,
    scene: &Scene,
    options: &DrawOptions,
    framebuffer: Framebuffer,
) -> Result<Drawn, LineDrawingError> {
    if (framebuffer.width, framebuffer.height) != (scene.width, scene.height) {
        return Err(LineDrawingError::Topology(format!(
            "a {}x{} framebuffer for a {}x{} scene",
            framebuffer.width, framebuffer.height, scene.width, scene.height
        )));
    }
    let frame = drawing.frame(scene)?;
    let (edge_words, face_words) = classify::classify(&drawing.classify_inputs(&frame));
    let mut sketch = Sketch::new(drawing, &frame, edge_words, face_words, options)?;
    if let Some(v) = &sketch.visibility {
        sketch.pieces = Some(v.pieces(&v.count_events()));
    }
    let prims = sketch.primitives(drawing, options);
    let push = raster::raster_push(&prims, &options.line, scene.camera.parallel);
    let lines = raster::raster(&prims, &push, &framebuffer.depth);
    let image = style::compose(
        options.style,
        &framebuffer,
        &lines,
        &prims,
        &style::palette(scene),
        &style::TwoTone::from_scene(scene),
        options.paper,
    );
    Ok(Drawn {
        sketch,
        prims,
        lines,
        framebuffer,
        image,
    })
}

/// A world position of `frame` by global vertex index.
#[must_use]
pub fn world_position(frame: &Frame, v: u32) -> Vec3 {
    let i = 3 * v as usize;
    Vec3::new(
        frame.positions[i],
        frame.positions[i + 1],
        frame.positions[i + 2],
    )
}

#[cfg(test)]
mod test_support;
#[cfg(test)]
mod tests;
