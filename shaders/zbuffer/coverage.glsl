// Coverage test shared by both raster paths. CPU twin: imsynth_kernel::zbuffer::coverage.
#ifndef IMSYNTH_COVERAGE_GLSL
#define IMSYNTH_COVERAGE_GLSL

#include "zbuffer.glsl"

const int SUBPIXEL_BITS = 8;
const int SUBPIXEL = 1 << SUBPIXEL_BITS;

int64_t edge_fn(int64_t ax, int64_t ay, int64_t bx, int64_t by, int64_t px, int64_t py) {
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

// Top-left rule for area > 0 in image coordinates (y down).
int64_t top_left_bias(int64_t dx, int64_t dy) {
    return ((dy == 0L && dx > 0L) || dy < 0L) ? 0L : -1L;
}

// Visibility value (depth bits << 32 | triangle) of t at pixel (px, py), or VIS_CLEAR.
uint64_t cover(SetupTri t, int px, int py) {
    int64_t x0 = int64_t(t.x[0]), x1 = int64_t(t.x[1]), x2 = int64_t(t.x[2]);
    int64_t y0 = int64_t(t.y[0]), y1 = int64_t(t.y[1]), y2 = int64_t(t.y[2]);
    int64_t sx = int64_t(px) * int64_t(SUBPIXEL) + int64_t(SUBPIXEL / 2);
    int64_t sy = int64_t(py) * int64_t(SUBPIXEL) + int64_t(SUBPIXEL / 2);
    int64_t e12 = edge_fn(x1, y1, x2, y2, sx, sy);
    int64_t e20 = edge_fn(x2, y2, x0, y0, sx, sy);
    int64_t e01 = edge_fn(x0, y0, x1, y1, sx, sy);
    bool covered = e12 + top_left_bias(x2 - x1, y2 - y1) >= 0L
        && e20 + top_left_bias(x0 - x2, y0 - y2) >= 0L
        && e01 + top_left_bias(x1 - x0, y1 - y0) >= 0L;
    if (!covered) {
        return VIS_CLEAR;
    }
    precise float b1 = float(e20) * t.inv_area;
    precise float b2 = float(e01) * t.inv_area;
    precise float z = t.z0 + b1 * t.dz1 + b2 * t.dz2;
    z = clamp(z, 0.0, 1.0);
    return (uint64_t(floatBitsToUint(z)) << 32) | uint64_t(t.tri);
}

#endif
