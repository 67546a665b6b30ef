//! Setup stage (DESIGN §3.3), CPU twin of `shaders/zbuffer/setup.glsl` (run by both clip passes
//! on the GPU): perspective division,
//! viewport mapping, snapping to 24.8 fixed point (8 sub-pixel bits), the signed area, face
//! culling, orientation normalised to `area > 0`, the pixel bounding box and the depth plane.

use super::layout::{SetupTri, SubTri};

/// Triangles whose pixel bounding box is narrower and lower than this are rasterized by one
/// invocation each; larger ones go to the tile pass (32x32 tiles).
pub const SMALL_TRIANGLE_EXTENT: i32 = 16;

/// Sub-pixel bits of the fixed-point grid.
pub const SUBPIXEL_BITS: u32 = 8;
/// Fixed-point units per pixel.
pub const SUBPIXEL: i32 = 1 << SUBPIXEL_BITS;

/// `SetupTri::kind` values.
pub mod kind {
    /// Dropped: zero area, back-facing while culling, or no pixel centre in its box.
    pub const DROPPED: u32 = 0;
    /// Rasterized by one invocation over its bounding box.
    pub const SMALL: u32 = 1;
    /// Rasterized by the tile pass.
    pub const LARGE: u32 = 2;
}

/// Snaps a pixel coordinate to fixed point: `floor(p * 256 + 0.5)`.
#[must_use]
pub fn snap(p: f32) -> i32 {
    (p * SUBPIXEL as f32 + 0.5).floor() as i32
}

/// Twice the signed area of the fixed-point triangle, `(x1-x0)(y2-y0) - (y1-y0)(x2-x0)`, in
/// i64. In image coordinates (y down) a counter-clockwise front face has a negative area.
#[must_use]
pub fn signed_area(x: [i32; 3], y: [i32; 3]) -> i64 {
    let [x0, x1, x2] = x.map(i64::from);
    let [y0, y1, y2] = y.map(i64::from);
    (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
}

/// Sets up one sub-triangle for an image of `width` x `height` pixels.
#[must_use]
pub fn setup_triangle(t: &SubTri, width: u32, height: u32, cull_backfaces: bool) -> SetupTri {
    let dropped = SetupTri {
        tri: t.tri,
        kind: kind::DROPPED,
        ..SetupTri::default()
    };
    let mut x = [0_i32; 3];
    let mut y = [0_i32; 3];
    let mut z = [0.0_f32; 3];
    for i in 0..3 {
        let [cx, cy, cz, cw] = t.v[i];
        if cw <= 0.0 {
            return dropped;
        }
        let px = (cx / cw * 0.5 + 0.5) * width as f32;
        let py = (cy / cw * 0.5 + 0.5) * height as f32;
        x[i] = snap(px);
        y[i] = snap(py);
        z[i] = cz / cw;
    }
    let mut area = signed_area(x, y);
    if area == 0 || (cull_backfaces && area > 0) {
        return dropped;
    }
    if area < 0 {
        x.swap(1, 2);
        y.swap(1, 2);
        z.swap(1, 2);
        area = -area;
    }
    let half = SUBPIXEL / 2;
    let min_x = (x[0].min(x[1]).min(x[2]) + half - 1) >> SUBPIXEL_BITS;
    let min_y = (y[0].min(y[1]).min(y[2]) + half - 1) >> SUBPIXEL_BITS;
    let max_x = (x[0].max(x[1]).max(x[2]) - half) >> SUBPIXEL_BITS;
    let max_y = (y[0].max(y[1]).max(y[2]) - half) >> SUBPIXEL_BITS;
    let bbox = [
        min_x.max(0),
        min_y.max(0),
        max_x.min(width as i32 - 1),
        max_y.min(height as i32 - 1),
    ];
    if bbox[0] > bbox[2] || bbox[1] > bbox[3] {
        return dropped;
    }
    let small =
        bbox[2] - bbox[0] < SMALL_TRIANGLE_EXTENT && bbox[3] - bbox[1] < SMALL_TRIANGLE_EXTENT;
    SetupTri {
        x,
        y,
        bbox,
        z0: z[0],
        dz1: z[1] - z[0],
        dz2: z[2] - z[0],
        inv_area: 1.0 / area as f32,
        tri: t.tri,
        kind: if small { kind::SMALL } else { kind::LARGE },
    }
}

/// The setup stage over every sub-triangle.
#[must_use]
pub fn setup_stage(
    subs: &[SubTri],
    width: u32,
    height: u32,
    cull_backfaces: bool,
) -> Vec<SetupTri> {
    subs.iter()
        .map(|t| setup_triangle(t, width, height, cull_backfaces))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapping_rounds_to_nearest_subpixel() {
        assert_eq!(snap(0.0), 0);
        assert_eq!(snap(1.0), 256);
        assert_eq!(snap(0.5 / 256.0), 1);
        assert_eq!(snap(-0.25), -64);
    }

    #[test]
    fn front_face_has_negative_area_and_is_normalised() {
        // Counter-clockwise in view (y up) is clockwise in the image (y down).
        let t = SubTri {
            v: [
                [-0.5, 0.5, 0.5, 1.0],
                [0.5, 0.5, 0.5, 1.0],
                [0.0, -0.5, 0.5, 1.0],
            ],
            tri: 1,
            pad: [0; 3],
        };
        let s = setup_triangle(&t, 64, 64, false);
        assert!(signed_area(s.x, s.y) > 0);
        assert_ne!(s.kind, kind::DROPPED);
        // The same triangle is front-facing: culling keeps it.
        let culled = setup_triangle(&t, 64, 64, true);
        assert_eq!(culled.kind, s.kind);
        let mut back = t;
        back.v.swap(1, 2);
        assert_eq!(setup_triangle(&back, 64, 64, true).kind, kind::DROPPED);
    }

    #[test]
    fn bounding_box_holds_exactly_the_candidate_pixel_centres() {
        // Pixel centres at 0.5, 1.5, ...: a triangle spanning x in [0.6, 2.4] can cover
        // only pixels 1 (centre 1.5).
        let w = 8.0;
        let ndc = |p: f32| p / w * 2.0 - 1.0;
        let t = SubTri {
            v: [
                [ndc(0.6), ndc(0.6), 0.5, 1.0],
                [ndc(2.4), ndc(0.6), 0.5, 1.0],
                [ndc(0.6), ndc(2.4), 0.5, 1.0],
            ],
            tri: 0,
            pad: [0; 3],
        };
        let s = setup_triangle(&t, 8, 8, false);
        assert_eq!(s.bbox, [1, 1, 1, 1]);
        assert_eq!(s.kind, kind::SMALL);
    }
}
