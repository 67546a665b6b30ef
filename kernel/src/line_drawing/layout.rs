//! Structures of the line drawings (thesis 3.2) shared with their shaders, declared twice and
//! tied together (STYLE): each `#[repr(C)]` struct here matches the GLSL struct of the same
//! name in `shaders/line_drawing/line_drawing.glsl` under std430 rules (scalar arrays only, so
//! no `vec3` padding); `tests/tests/line_drawing_gpu_cpu.rs` writes every field on the GPU and
//! reads it back through these types.

use bytemuck::{Pod, Zeroable};

/// Most virtual lights per object: two bits of class per light fill the low half of an edge
/// word ([`edge_word`]).
pub const MAX_LIGHTS: usize = 8;

/// Most terms of an object's AND/OR combination.
pub const MAX_TERMS: usize = 8;

/// The bits of the per-edge word the classification writes.
pub mod edge_word {
    /// Class of light `l` in bits `2 l .. 2 l + 2` ([`super::class`]).
    pub const CLASS_SHIFT: u32 = 0;
    /// Whether light `l` selects the edge (after the edge attributes), bit `16 + l`.
    pub const SELECTED_SHIFT: u32 = 16;
    /// The edge is a sketch: the object's combination of its lights selects it.
    pub const SKETCH: u32 = 1 << 24;
    /// Class of the edge for the observer (a diffuse virtual light at the eye), bits 25..27.
    pub const OBSERVER_SHIFT: u32 = 25;
}

/// Edge classes (thesis 3.2: `normal`, `visible_sketch`, `invisible_sketch`) and the border
/// class of open surfaces.
pub mod class {
    /// Both faces visible or both invisible.
    pub const NORMAL: u32 = 0;
    /// One face visible, one not, and the visible one in front (a convex fold).
    pub const VISIBLE_SKETCH: u32 = 1;
    /// One face visible, one not, and the invisible one in front (a concave fold).
    pub const INVISIBLE_SKETCH: u32 = 2;
    /// A border edge (one face).
    pub const BORDER: u32 = 3;
}

/// The bits of the per-face word.
pub mod face_word {
    /// Face visible from light `l` (Definition 7), bit `l`.
    pub const VISIBLE_SHIFT: u32 = 0;
    /// Face visible from the observer (front-facing).
    pub const FRONT: u32 = 1 << 8;
    /// The face has a sketch edge (`sketch_face`; otherwise `normal_face`).
    pub const SKETCH_FACE: u32 = 1 << 9;
}

/// Per-edge attribute codes, two bits per light (thesis 3.2.1: always, never, depends).
pub mod attribute {
    /// The lights' conditions decide.
    pub const DEPENDS: u32 = 0;
    /// Always selected by this light.
    pub const ALWAYS: u32 = 1;
    /// Never selected by this light.
    pub const NEVER: u32 = 2;
}

/// Flags of one condition in [`GpuVirtualLight::flags`], eight bits per condition.
pub mod condition {
    /// The lower bound applies.
    pub const HAS_LOWER: u32 = 1;
    /// The lower bound is inclusive.
    pub const LOWER_INCLUSIVE: u32 = 2;
    /// The upper bound applies.
    pub const HAS_UPPER: u32 = 4;
    /// The upper bound is inclusive.
    pub const UPPER_INCLUSIVE: u32 = 8;
    /// The result is negated.
    pub const NEGATE: u32 = 16;
    /// Index of face 1's angle condition (IC).
    pub const FACE1: usize = 0;
    /// Index of face 2's angle condition (IC).
    pub const FACE2: usize = 1;
    /// Index of the normals' angle condition (DC).
    pub const NORMALS: usize = 2;
    /// Index of the reflection condition (RC).
    pub const REFLECTION: usize = 3;
}

/// A virtual light resolved to world space for one frame (GLSL `GpuVirtualLight`, 80 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuVirtualLight {
    /// Position (w = 1, local light) or direction towards the light (w = 0, non-local).
    pub source: [f32; 4],
    /// Specular exponent n.
    pub exponent: f32,
    /// 0 diffuse (`I = N.L`), 1 specular (`I = sign(R.V) |R.V|^n`).
    pub model: u32,
    /// 0 contour (Definition 8), 1 conditions (Definition 9).
    pub selection: u32,
    /// Relation between the faces' reflections in the low byte (0 any, 1 face 1 < face 2,
    /// 2 face 1 > face 2, 3 equal), reflection operation in the next byte
    /// ([`crate::line_drawing::virtual_light::ReflectionOp`] order).
    pub relation: u32,
    /// Lower and upper keys of the conditions face 1, face 2, normals, reflection
    /// ([`condition`] indices), as compared by the classification.
    pub keys: [f32; 8],
    /// Eight bits of [`condition`] flags per condition.
    pub flags: u32,
    /// Padding.
    pub pad: [u32; 3],
}

/// One object's virtual lights and their combination (GLSL `GpuLineObject`, 48 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLineObject {
    /// First light of the object in the light buffer.
    pub first_light: u32,
    /// Number of lights (at most [`MAX_LIGHTS`]).
    pub light_count: u32,
    /// Number of combination terms (at most [`MAX_TERMS`]; 0 selects nothing).
    pub term_count: u32,
    /// Padding.
    pub pad: u32,
    /// Term `k`: light index in bits 0..8, bit 8 set for "selected" (the thesis'
    /// `REFLEXION_SI`, clear for `REFLEXION_NO`), bit 9 set when it joins the terms before it
    /// by AND (clear: OR; ignored for the first term).
    pub terms: [u32; MAX_TERMS],
}

/// An edge for the classification pass (GLSL `GpuEdge`, 32 bytes). Indices are global
/// (objects' vertices and faces concatenated in scene order).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuEdge {
    /// Vertices, in the direction `faces[0]` runs them.
    pub v: [u32; 2],
    /// Vertex of each face opposite the edge (`NONE` for a border's missing face).
    pub opposite: [u32; 2],
    /// The two faces (`faces[1] == NONE` on a border).
    pub faces: [u32; 2],
    /// Object index.
    pub object: u32,
    /// Two bits of [`attribute`] per light.
    pub attributes: u32,
}

impl GpuEdge {
    /// Whether the edge has a single face.
    #[must_use]
    pub fn is_border(&self) -> bool {
        self.faces[1] == u32::MAX
    }
}

/// A face for the classification pass (GLSL `GpuFace`, 32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuFace {
    /// Global vertex indices of the corners.
    pub v: [u32; 3],
    /// Global edge indices (corner `i` to `i + 1`; `NONE` for a dropped triangle).
    pub edges: [u32; 3],
    /// Object index.
    pub object: u32,
    /// Padding.
    pub pad: u32,
}

/// Push constants of the classification passes (32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ClassifyPush {
    /// Eye position (w = 1) or direction towards the viewer (w = 0), world space.
    pub eye: [f32; 4],
    /// First element (edge or face) of this dispatch.
    pub first: u32,
    /// Number of elements.
    pub count: u32,
    /// Invocations per dispatch row.
    pub row_width: u32,
    /// Padding.
    pub pad: u32,
}

/// A face projected for the visibility pass (GLSL `GpuOccluder`, 40 bytes): integer
/// normalised coordinates (x, y, depth) of its corners.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuOccluder {
    /// Corners: `[x, y, z]` each.
    pub p: [[i32; 3]; 3],
    /// Global face index it comes from.
    pub face: u32,
}

/// A sketch edge projected for the visibility pass (GLSL `GpuSketchEdge`, 32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuSketchEdge {
    /// First endpoint `[x, y, z]`.
    pub a: [i32; 3],
    /// Second endpoint.
    pub b: [i32; 3],
    /// Its own faces (global; `NONE` when missing), never counted as occluders.
    pub faces: [u32; 2],
}

/// The uniform grid of candidate occluders (GLSL `GpuGrid`, 32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuGrid {
    /// Integer coordinates of the lower corner of cell (0, 0).
    pub origin: [i32; 2],
    /// Cell width and height (at least 1).
    pub cell: [i32; 2],
    /// Cells along x and y.
    pub side: [u32; 2],
    /// Number of sketch edges.
    pub edge_count: u32,
    /// Number of occluders.
    pub occluder_count: u32,
}

/// A visibility change along a sketch edge (GLSL `GpuEvent`, 24 bytes): at parameter
/// `num / den` (`den > 0`) the number of faces in front changes by `dqi` and the number of
/// faces behind by `dahead` (thesis 3.2.3: IN/OUT x BEHIND/AHEAD).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuEvent {
    /// Numerator of the parameter.
    pub num: i64,
    /// Denominator (positive).
    pub den: i64,
    /// Change of the quantitative invisibility (faces in front).
    pub dqi: i32,
    /// Change of the number of faces behind.
    pub dahead: i32,
}

/// A piece of a sketch edge (GLSL `GpuPiece`, 24 bytes): from parameter `num / den` to the
/// next piece's start (or 1), `qi` faces in front of it and `ahead` faces behind it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuPiece {
    /// Numerator of the start parameter.
    pub num: i64,
    /// Denominator (positive).
    pub den: i64,
    /// Faces in front (Appel's quantitative invisibility).
    pub qi: u32,
    /// Faces behind (the thesis' extension: how many faces the piece is in front of).
    pub ahead: u32,
}

/// Primitive kinds of the line raster.
pub mod prim_kind {
    /// A convex polygon of up to four edges (segments, square caps, bevel joins).
    pub const POLYGON: u32 = 0;
    /// A disc (round caps and joins).
    pub const DISC: u32 = 1;
}

/// Flags of a line primitive.
pub mod prim_flag {
    /// Dashed (hidden pieces in mode 1).
    pub const DASHED: u32 = 1;
    /// Depth-tested against the z-buffer's depth (mode 2 and 3).
    pub const DEPTH_TEST: u32 = 2;
}

/// One primitive of the line raster (GLSL `GpuLinePrim`, 112 bytes), in pixel coordinates
/// (pixel `(x, y)` has its centre at `(x + 0.5, y + 0.5)`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLinePrim {
    /// [`prim_kind`].
    pub kind: u32,
    /// [`prim_flag`] bits.
    pub flags: u32,
    /// Pixel bounding box, inclusive: min x, min y, max x, max y.
    pub bbox: [i32; 4],
    /// Polygon: four edge lines `(nx, ny, c)` with unit normals pointing out, signed distance
    /// `nx x + ny y + c`; a triangle repeats its last edge. Disc: centre x, y and radius.
    pub shape: [f32; 12],
    /// `t = axis[0] x + axis[1] y + axis[2]`: the parameter along the segment (0 at its
    /// start, 1 at its end) for depth and dashes.
    pub axis: [f32; 3],
    /// Segment length in pixels.
    pub length: f32,
    /// Depth quantity at `t = 0` and `t = 1`: `1 / w` (perspective) or view depth
    /// (parallel), interpolated linearly in t.
    pub depth: [f32; 2],
    /// Arc length at `t = 0`, dash period, dash length (pixels).
    pub dash: [f32; 3],
    /// `1 / period` (the shader multiplies instead of dividing).
    pub inv_period: f32,
}

/// Push constants of the line raster (32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RasterPush {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// First primitive of this dispatch.
    pub first: u32,
    /// Number of primitives.
    pub count: u32,
    /// `1 + tolerance` of the depth test: a line point passes where its depth is at most the
    /// z-buffer's times this.
    pub depth_scale: f32,
    /// 1 for a parallel projection (depth is view depth), 0 for perspective (depth is 1/w).
    pub parallel: u32,
    /// Invocations per dispatch row.
    pub row_width: u32,
    /// Padding.
    pub pad: u32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::size_of;

    #[test]
    fn sizes_follow_std430() {
        assert_eq!(size_of::<GpuVirtualLight>(), 80);
        assert_eq!(size_of::<GpuLineObject>(), 48);
        assert_eq!(size_of::<GpuEdge>(), 32);
        assert_eq!(size_of::<GpuFace>(), 32);
        assert_eq!(size_of::<ClassifyPush>(), 32);
        assert_eq!(size_of::<GpuOccluder>(), 40);
        assert_eq!(size_of::<GpuSketchEdge>(), 32);
        assert_eq!(size_of::<GpuGrid>(), 32);
        assert_eq!(size_of::<GpuEvent>(), 24);
        assert_eq!(size_of::<GpuPiece>(), 24);
        assert_eq!(size_of::<GpuLinePrim>(), 112);
        assert_eq!(size_of::<RasterPush>(), 32);
    }
}
