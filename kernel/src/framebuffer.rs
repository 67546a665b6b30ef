//! The framebuffer every renderer produces (DESIGN §1, §7): colour, view-space depth, world
//! normal, object id and primitive id per pixel, row 0 on top.

/// Host bytes of one framebuffer pixel: colour (16), depth (4), normal (12), id (4), prim (4).
pub const BYTES_PER_PIXEL: u64 = 40;

/// Renderer output, `width * height` pixels in row-major order, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear RGBA colour.
    pub color: Vec<[f32; 4]>,
    /// View-space depth (positive distance along the viewing direction), `+inf` where nothing
    /// is hit.
    pub depth: Vec<f32>,
    /// World-space unit normal of the visible surface, zero where nothing is hit.
    pub normal: Vec<[f32; 3]>,
    /// Object index + 1, 0 for background.
    pub id: Vec<u32>,
    /// Triangle index + 1 (in the scene's flattened triangle list), 0 for background.
    pub prim: Vec<u32>,
}

impl Framebuffer {
    /// A framebuffer filled with `background` colour, infinite depth and zero ids.
    #[must_use]
    pub fn new(width: u32, height: u32, background: [f32; 4]) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            color: vec![background; n],
            depth: vec![f32::INFINITY; n],
            normal: vec![[0.0; 3]; n],
            id: vec![0; n],
            prim: vec![0; n],
        }
    }

    /// Number of pixels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.color.len()
    }

    /// Whether the image has no pixels.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.color.is_empty()
    }
}
