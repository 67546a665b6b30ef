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

/// Which framebuffer channel the viewer shows (`imsynth view`); its 8-bit colours are defined
/// by `imsynth_scene::view::channel::channel_rgba8` and its GPU twin
/// `shaders/present/channel.comp`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Channel {
    /// Linear colour, sRGB-encoded.
    #[default]
    Colour,
    /// View depth as grey: the nearest visible point white, the farthest dark grey, nothing
    /// black.
    Depth,
    /// World normal `n * 0.5 + 0.5` as RGB; black where nothing is hit.
    Normal,
    /// Object id as false colour (`id * ID_SPREAD mod 2^24` as 24-bit RGB).
    Id,
    /// Primitive (triangle) id as false colour.
    Prim,
}

impl Channel {
    /// Every channel, in the order the viewer's key cycles them.
    pub const ALL: [Self; 5] = [
        Self::Colour,
        Self::Depth,
        Self::Normal,
        Self::Id,
        Self::Prim,
    ];

    /// The name in scripts and in the title bar.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Colour => "colour",
            Self::Depth => "depth",
            Self::Normal => "normal",
            Self::Id => "id",
            Self::Prim => "prim",
        }
    }

    /// The channel called `name`.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The next channel in [`Channel::ALL`], wrapping.
    #[must_use]
    pub fn next(self) -> Self {
        let i = Self::ALL.iter().position(|&c| c == self).unwrap_or(0);
        Self::ALL[(i + 1) % Self::ALL.len()]
    }
}

/// The odd multiplier that spreads ids over the 24-bit colours (the golden ratio's fraction in
/// 24 bits, made odd).
pub const ID_SPREAD: u32 = 0x9E_3779;
