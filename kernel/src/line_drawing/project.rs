//! The projection of a frame's vertices for the line drawings (thesis 3.2.2: "the algorithm
//! works in normalized coordinates"; 3.5: the chains drawn on the image): clip space in `f64`,
//! normalised device coordinates, pixel positions and view depth. CPU only; the GPU passes
//! receive its results.
//!
//! A vertex is usable when it lies in front of the near plane (Vulkan clip `z >= 0`, so
//! `w > 0`); a sketch edge with an endpoint behind it is not drawn (docs/line_drawing.md).

use glam::{DMat4, DVec3, DVec4};

use super::Frame;

/// Every vertex of a frame, projected.
#[derive(Clone, Debug, PartialEq)]
pub struct Projection {
    /// Clip-space positions.
    pub clip: Vec<DVec4>,
    /// Normalised device coordinates (`x` right, `y` down, depth in `[0, 1]` between the near
    /// and far planes); meaningful only where [`Projection::in_front`].
    pub ndc: Vec<DVec3>,
    /// Positive view-space depth (distance along the viewing direction).
    pub depth: Vec<f64>,
    /// In front of the near plane.
    pub in_front: Vec<bool>,
    /// World to clip.
    pub view_proj: DMat4,
    /// Image size in pixels.
    pub size: [u32; 2],
    /// Whether the projection is parallel.
    pub parallel: bool,
}

impl Projection {
    /// Projects every vertex of `frame`.
    #[must_use]
    pub fn new(frame: &Frame) -> Self {
        let view = frame.camera.view;
        let view_proj = frame.camera.projection * view;
        let n = frame.positions.len() / 3;
        let mut p = Self {
            clip: Vec::with_capacity(n),
            ndc: Vec::with_capacity(n),
            depth: Vec::with_capacity(n),
            in_front: Vec::with_capacity(n),
            view_proj,
            size: frame.size,
            parallel: frame.camera.parallel,
        };
        for q in frame.positions.chunks_exact(3) {
            let w = DVec3::new(f64::from(q[0]), f64::from(q[1]), f64::from(q[2])).extend(1.0);
            let c = view_proj * w;
            let front = c.z >= 0.0 && c.w > 0.0;
            p.clip.push(c);
            p.ndc.push(if front {
                c.truncate() / c.w
            } else {
                DVec3::ZERO
            });
            p.depth.push(-(view * w).z);
            p.in_front.push(front);
        }
        p
    }

    /// Pixel position of normalised device coordinates (pixel `(x, y)` has its centre at
    /// `(x + 0.5, y + 0.5)`; row 0 on top).
    #[must_use]
    pub fn pixel(&self, ndc: DVec3) -> [f64; 2] {
        [
            (ndc.x + 1.0) * 0.5 * f64::from(self.size[0]),
            (ndc.y + 1.0) * 0.5 * f64::from(self.size[1]),
        ]
    }

    /// Pixel position of vertex `v`.
    #[must_use]
    pub fn vertex_pixel(&self, v: u32) -> [f64; 2] {
        self.pixel(self.ndc[v as usize])
    }

    /// The image-plane position of vertex `v` with `y` up (for turning directions).
    #[must_use]
    pub fn vertex_up(&self, v: u32) -> [f64; 2] {
        let q = self.ndc[v as usize];
        [q.x, -q.y]
    }
}
