// Triangle setup (DESIGN §3.3), run by both clip passes on every triangle they pass on:
// perspective division, 24.8 fixed point, i64 signed area, culling, pixel bounding box, depth
// plane, small or large. CPU twin: imsynth_kernel::zbuffer::setup. Include after clip.glsl
// (it uses `frame` and `counters`); declares the setup records (binding 5) and the list of
// large triangles (binding 6).
#ifndef IMSYNTH_SETUP_GLSL
#define IMSYNTH_SETUP_GLSL

layout(std430, binding = 5) writeonly buffer Setup { SetupTri setup[]; };
layout(std430, binding = 6) writeonly buffer Large { uint large[]; };

const int SUBPIXEL_BITS = 8;
const int SUBPIXEL = 1 << SUBPIXEL_BITS;
const int SMALL_TRIANGLE_EXTENT = 16;

int snap(float p) {
    precise float s = p * float(SUBPIXEL) + 0.5;
    return int(floor(s));
}

// Sets up the clip-space triangle v of scene triangle `tri` into record `slot` (dropped past
// the capacity: the counter still counts it, and the render is repeated with room for all).
void setup_triangle(uint slot, vec4 v[3], uint tri) {
    if (slot >= frame.sub_capacity) {
        return;
    }
    SetupTri s;
    s.tri = tri;
    s.kind = KIND_DROPPED;
    s.bbox = int[4](0, 0, 0, 0);
    s.z0 = 0.0;
    s.dz1 = 0.0;
    s.dz2 = 0.0;
    s.inv_area = 0.0;
    int x[3];
    int y[3];
    float z[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
        vec4 c = v[k];
        ok = ok && c.w > 0.0;
        precise float px = (c.x / c.w * 0.5 + 0.5) * float(frame.width);
        precise float py = (c.y / c.w * 0.5 + 0.5) * float(frame.height);
        x[k] = snap(px);
        y[k] = snap(py);
        z[k] = c.z / c.w;
    }
    int64_t area = (int64_t(x[1]) - int64_t(x[0])) * (int64_t(y[2]) - int64_t(y[0]))
        - (int64_t(y[1]) - int64_t(y[0])) * (int64_t(x[2]) - int64_t(x[0]));
    if (!ok || area == 0L || (frame.cull_backfaces != 0u && area > 0L)) {
        s.x = int[3](0, 0, 0);
        s.y = int[3](0, 0, 0);
        setup[slot] = s;
        return;
    }
    if (area < 0L) {
        int tx = x[1]; x[1] = x[2]; x[2] = tx;
        int ty = y[1]; y[1] = y[2]; y[2] = ty;
        float tz = z[1]; z[1] = z[2]; z[2] = tz;
        area = -area;
    }
    s.x = x;
    s.y = y;
    int half_px = SUBPIXEL / 2;
    int min_x = (min(min(x[0], x[1]), x[2]) + half_px - 1) >> SUBPIXEL_BITS;
    int min_y = (min(min(y[0], y[1]), y[2]) + half_px - 1) >> SUBPIXEL_BITS;
    int max_x = (max(max(x[0], x[1]), x[2]) - half_px) >> SUBPIXEL_BITS;
    int max_y = (max(max(y[0], y[1]), y[2]) - half_px) >> SUBPIXEL_BITS;
    int bbox[4] = int[4](max(min_x, 0), max(min_y, 0), min(max_x, int(frame.width) - 1), min(max_y, int(frame.height) - 1));
    if (bbox[0] > bbox[2] || bbox[1] > bbox[3]) {
        s.x = int[3](0, 0, 0);
        s.y = int[3](0, 0, 0);
        setup[slot] = s;
        return;
    }
    s.bbox = bbox;
    bool small = bbox[2] - bbox[0] < SMALL_TRIANGLE_EXTENT && bbox[3] - bbox[1] < SMALL_TRIANGLE_EXTENT;
    s.z0 = z[0];
    precise float dz1 = z[1] - z[0];
    precise float dz2 = z[2] - z[0];
    s.dz1 = dz1;
    s.dz2 = dz2;
    s.inv_area = 1.0 / float(area);
    s.kind = small ? KIND_SMALL : KIND_LARGE;
    setup[slot] = s;
    if (!small) {
        uint at = atomicAdd(counters[COUNTER_LARGE], 1u);
        large[at] = slot;
    }
}

#endif
