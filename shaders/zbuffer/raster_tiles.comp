#version 460
// Raster stage, large triangles (DESIGN §3.4): one workgroup of 16x16 invocations per 32x32
// tile, four pixels each (pixel (x, y), (x + 16, y), (x, y + 16), (x + 16, y + 16) of the
// tile). The workgroup bins the large-triangle list against its tile in chunks of 256; every
// invocation then tests its pixels against the binned triangles and keeps the minimum,
// starting from what the small-triangle pass left in the visibility buffer. CPU twin:
// imsynth_kernel::zbuffer::coverage (the same minimum, computed without the culling below).
// On llvmpipe a 32x32 tile took a third of the time of 16x16 tiles with one pixel per
// invocation (one classification per triangle serves four times the pixels); 64x64 tiles
// (sixteen pixels an invocation) saved about a quarter more.
//
// Tile culling, exact by construction (it only drops triangles that cannot win a pixel):
// - The edge functions at the tile's four corner pixel centres (exact i64, top-left rule)
//   classify each triangle: outside one edge at all four corners, it covers no pixel centre of
//   the tile (edges are linear, the centres lie in the corners' hull) and is dropped; inside
//   all three edges at all four corners, it covers every pixel of the tile ("full").
// - The plane depth at the corners bounds the triangle's depth over the tile; the bounds are
//   widened by the float rounding of the per-pixel depth (2e-6 of the magnitudes of its terms)
//   and clamped like it.
// - s_far is an upper bound of the depth every pixel of the tile ends with: the far bound of
//   every full triangle (that triangle, or one nearer still, will be kept at every pixel) and
//   the farthest depth already in the tile, whichever is nearer. A triangle whose near bound lies beyond s_far
//   loses every pixel (its keys' depth bits are larger) and is dropped, at binning and before
//   the pixel loop. Depths are in [0, 1], so their float bits order like the floats.
#extension GL_EXT_shader_atomic_int64 : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "coverage.glsl"

layout(local_size_x = 16, local_size_y = 16) in;

layout(std430, binding = 0) readonly buffer Frame { SceneParams frame; };
layout(std430, binding = 1) readonly buffer Counters { uint counters[]; };
layout(std430, binding = 2) readonly buffer Setup { SetupTri setup[]; };
layout(std430, binding = 3) readonly buffer Large { uint large[]; };
layout(std430, binding = 4) buffer Vis { uint64_t vis[]; };

shared uint s_count;
shared uint s_far;
shared uint s_stored;
shared uint s_list[256];
shared uint s_near[256];

// A workgroup's tile: TILE_SIDE^2 pixels, PER x PER of them for each of the 16x16 invocations
// (one tile classification then serves four times as many pixels).
const int TILE_SIDE = 32;
const int PER = 2;

// Relative float rounding of the per-pixel depth z0 + b1 dz1 + b2 dz2 (a few ulps of each term).
const float DEPTH_ROUNDING = 2e-6;

// Whether t covers no pixel centre of the tile, whether it covers all of them, and the bounds
// of its clamped depth over the tile.
void classify(SetupTri t, ivec2 tile_min, out bool none, out bool full, out float near, out float far) {
    int64_t x0 = int64_t(t.x[0]), x1 = int64_t(t.x[1]), x2 = int64_t(t.x[2]);
    int64_t y0 = int64_t(t.y[0]), y1 = int64_t(t.y[1]), y2 = int64_t(t.y[2]);
    int64_t b12 = top_left_bias(x2 - x1, y2 - y1);
    int64_t b20 = top_left_bias(x0 - x2, y0 - y2);
    int64_t b01 = top_left_bias(x1 - x0, y1 - y0);
    bool out12 = true, out20 = true, out01 = true;
    full = true;
    near = 1.0;
    far = 0.0;
    float slack = 0.0;
    for (int c = 0; c < 4; ++c) {
        ivec2 pix = tile_min + ivec2((c & 1) * (TILE_SIDE - 1), (c >> 1) * (TILE_SIDE - 1));
        int64_t sx = int64_t(pix.x) * int64_t(SUBPIXEL) + int64_t(SUBPIXEL / 2);
        int64_t sy = int64_t(pix.y) * int64_t(SUBPIXEL) + int64_t(SUBPIXEL / 2);
        int64_t e12 = edge_fn(x1, y1, x2, y2, sx, sy) + b12;
        int64_t e20 = edge_fn(x2, y2, x0, y0, sx, sy);
        int64_t e01 = edge_fn(x0, y0, x1, y1, sx, sy);
        out12 = out12 && e12 < 0L;
        out20 = out20 && e20 + b20 < 0L;
        out01 = out01 && e01 + b01 < 0L;
        full = full && e12 >= 0L && e20 + b20 >= 0L && e01 + b01 >= 0L;
        float w1 = float(e20) * t.inv_area * t.dz1;
        float w2 = float(e01) * t.inv_area * t.dz2;
        float z = t.z0 + w1 + w2;
        near = min(near, z);
        far = max(far, z);
        slack = max(slack, abs(t.z0) + abs(w1) + abs(w2));
    }
    none = out12 || out20 || out01;
    near = clamp(near - 2.0 * DEPTH_ROUNDING * slack, 0.0, 1.0);
    far = clamp(far + 2.0 * DEPTH_ROUNDING * slack, 0.0, 1.0);
    if (isnan(near) || isnan(far)) {
        // No bound: never dropped for depth, never lowers s_far.
        near = 0.0;
        far = 1.0;
        full = false;
    }
}

void main() {
    ivec2 tile_min = ivec2(gl_WorkGroupID.xy) * TILE_SIDE;
    ivec2 tile_max = tile_min + ivec2(TILE_SIDE - 1);
    uint n = counters[COUNTER_LARGE];
    uint local = gl_LocalInvocationIndex;
    // This invocation's pixels: its position in the 16x16 grid, repeated every 16 pixels.
    ivec2 pix[PER * PER];
    bool inside[PER * PER];
    uint p[PER * PER];
    for (int q = 0; q < PER * PER; ++q) {
        pix[q] = tile_min + ivec2(gl_LocalInvocationID.xy) + 16 * ivec2(q % PER, q / PER);
        inside[q] = pix[q].x < int(frame.width) && pix[q].y < int(frame.height);
        p[q] = uint(pix[q].y) * frame.width + uint(pix[q].x);
    }
    // The tile's stored depths are read once, when the first triangle is binned to it (most
    // tiles of a scene of small triangles get none).
    bool loaded = false;
    uint64_t before[PER * PER];
    uint64_t best[PER * PER];
    for (int q = 0; q < PER * PER; ++q) {
        before[q] = VIS_CLEAR;
        best[q] = VIS_CLEAR;
    }

    if (local == 0u) {
        s_far = 0xffffffffu;
    }
    for (uint base = 0u; base < n; base += 256u) {
        if (local == 0u) {
            s_count = 0u;
        }
        barrier();
        uint k = base + local;
        if (k < n) {
            uint idx = large[k];
            SetupTri t = setup[idx];
            if (t.bbox[0] <= tile_max.x && t.bbox[2] >= tile_min.x && t.bbox[1] <= tile_max.y && t.bbox[3] >= tile_min.y) {
                bool none;
                bool full;
                float near;
                float far;
                classify(t, tile_min, none, full, near, far);
                uint near_bits = floatBitsToUint(near);
                if (!none && near_bits <= s_far) {
                    uint slot = atomicAdd(s_count, 1u);
                    s_list[slot] = idx;
                    s_near[slot] = near_bits;
                }
                if (!none && full) {
                    atomicMin(s_far, floatBitsToUint(far));
                }
            }
        }
        barrier();
        uint m = s_count;
        if (m > 0u && !loaded) {
            // m is shared: the whole workgroup takes this branch together.
            loaded = true;
            uint farthest = 0u;
            for (int q = 0; q < PER * PER; ++q) {
                before[q] = inside[q] ? vis[p[q]] : 0UL;
                best[q] = inside[q] ? before[q] : VIS_CLEAR;
                farthest = max(farthest, uint(before[q] >> 32));
            }
            if (local == 0u) {
                s_stored = 0u;
            }
            barrier();
            farthest = subgroupMax(farthest);
            if (subgroupElect()) {
                atomicMax(s_stored, farthest);
            }
            barrier();
            if (local == 0u) {
                atomicMin(s_far, s_stored);
            }
            barrier();
        }
        uint bound = s_far;
        for (uint j = 0u; j < m; ++j) {
            if (s_near[j] > bound) {
                continue;
            }
            SetupTri t = setup[s_list[j]];
            for (int q = 0; q < PER * PER; ++q) {
                if (inside[q] && pix[q].x >= t.bbox[0] && pix[q].x <= t.bbox[2] && pix[q].y >= t.bbox[1] && pix[q].y <= t.bbox[3]) {
                    best[q] = min(best[q], cover(t, pix[q].x, pix[q].y));
                }
            }
        }
        barrier();
    }
    for (int q = 0; q < PER * PER; ++q) {
        if (loaded && inside[q] && best[q] < before[q]) {
            atomicMin(vis[p[q]], best[q]);
        }
    }
}
