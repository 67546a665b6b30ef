//! Raster stage (DESIGN §3.4), CPU twin of `shaders/zbuffer/raster_small.comp` and
//! `raster_tiles.comp`: integer edge functions at pixel centres with the top-left rule, depth
//! from the plane `z = z0 + b1 dz1 + b2 dz2`, and the 64-bit visibility value
//! `(depth bits << 32) | triangle` kept by minimum. Both GPU paths run this same test, so the
//! small and tiled paths and the CPU agree bit for bit.

use super::layout::SetupTri;
use super::setup::{kind, SUBPIXEL};

/// Cleared value of the visibility buffer (nothing visible).
pub const VIS_CLEAR: u64 = u64::MAX;

/// Edge function of edge `a -> b` at `p`: `(bx - ax)(py - ay) - (by - ay)(px - ax)`.
#[must_use]
pub fn edge(ax: i64, ay: i64, bx: i64, by: i64, px: i64, py: i64) -> i64 {
    (bx - ax) * (py - ay) - (by - ay) * (px - ax)
}

/// Top-left rule for `area > 0` in image coordinates (y down): a top edge is horizontal with
/// the triangle below it (`dy == 0 && dx > 0`), a left edge goes up (`dy < 0`). Pixel centres
/// exactly on other edges are not covered, so shared edges are covered exactly once.
#[must_use]
pub fn is_top_left(dx: i64, dy: i64) -> bool {
    (dy == 0 && dx > 0) || dy < 0
}

/// The visibility value of triangle `t` at pixel `(px, py)`, or `None` if the pixel centre is
/// not covered.
#[must_use]
pub fn cover(t: &SetupTri, px: i32, py: i32) -> Option<u64> {
    let [x0, x1, x2] = t.x.map(i64::from);
    let [y0, y1, y2] = t.y.map(i64::from);
    let sx = i64::from(px) * i64::from(SUBPIXEL) + i64::from(SUBPIXEL / 2);
    let sy = i64::from(py) * i64::from(SUBPIXEL) + i64::from(SUBPIXEL / 2);
    let e12 = edge(x1, y1, x2, y2, sx, sy);
    let e20 = edge(x2, y2, x0, y0, sx, sy);
    let e01 = edge(x0, y0, x1, y1, sx, sy);
    let bias = |dx: i64, dy: i64| if is_top_left(dx, dy) { 0 } else { -1 };
    let covered = e12 + bias(x2 - x1, y2 - y1) >= 0
        && e20 + bias(x0 - x2, y0 - y2) >= 0
        && e01 + bias(x1 - x0, y1 - y0) >= 0;
    if !covered {
        return None;
    }
    let b1 = e20 as f32 * t.inv_area;
    let b2 = e01 as f32 * t.inv_area;
    let z = (t.z0 + b1 * t.dz1 + b2 * t.dz2).clamp(0.0, 1.0);
    Some((u64::from(z.to_bits()) << 32) | u64::from(t.tri))
}

/// Rasterizes every set-up triangle into a visibility buffer of `width * height` values.
#[must_use]
pub fn raster_stage(tris: &[SetupTri], width: u32, height: u32) -> Vec<u64> {
    let mut vis = vec![VIS_CLEAR; width as usize * height as usize];
    for t in tris.iter().filter(|t| t.kind != kind::DROPPED) {
        for py in t.bbox[1]..=t.bbox[3] {
            for px in t.bbox[0]..=t.bbox[2] {
                if let Some(v) = cover(t, px, py) {
                    let slot = &mut vis[py as usize * width as usize + px as usize];
                    *slot = (*slot).min(v);
                }
            }
        }
    }
    vis
}
