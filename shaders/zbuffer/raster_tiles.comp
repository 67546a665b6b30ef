#version 460
// Raster stage, large triangles (DESIGN §3.4): one workgroup per 16x16 tile. The workgroup
// bins the large-triangle list against its tile in chunks of 256 (shared-memory compaction of
// the triangles whose bounding box overlaps the tile), then every invocation tests its pixel
// against the binned triangles and keeps the minimum. CPU twin: imsynth_kernel::raster::coverage.
#extension GL_EXT_shader_atomic_int64 : require
#include "coverage.glsl"

layout(local_size_x = 16, local_size_y = 16) in;

layout(std430, binding = 0) readonly buffer Frame { FrameParams frame; };
layout(std430, binding = 1) readonly buffer Counters { uint counters[]; };
layout(std430, binding = 2) readonly buffer Setup { SetupTri setup[]; };
layout(std430, binding = 3) readonly buffer Large { uint large[]; };
layout(std430, binding = 4) buffer Vis { uint64_t vis[]; };

shared uint s_count;
shared uint s_list[256];

void main() {
    ivec2 pix = ivec2(gl_GlobalInvocationID.xy);
    bool inside = pix.x < int(frame.width) && pix.y < int(frame.height);
    ivec2 tile_min = ivec2(gl_WorkGroupID.xy) * 16;
    ivec2 tile_max = tile_min + ivec2(15);
    uint n = counters[COUNTER_LARGE];
    uint local = gl_LocalInvocationIndex;
    uint64_t best = VIS_CLEAR;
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
                uint slot = atomicAdd(s_count, 1u);
                s_list[slot] = idx;
            }
        }
        barrier();
        uint m = s_count;
        if (inside) {
            for (uint j = 0u; j < m; ++j) {
                SetupTri t = setup[s_list[j]];
                if (pix.x >= t.bbox[0] && pix.x <= t.bbox[2] && pix.y >= t.bbox[1] && pix.y <= t.bbox[3]) {
                    best = min(best, cover(t, pix.x, pix.y));
                }
            }
        }
        barrier();
    }
    if (inside && best != VIS_CLEAR) {
        uint p = uint(pix.y) * frame.width + uint(pix.x);
        if (best < vis[p]) {
            atomicMin(vis[p], best);
        }
    }
}
