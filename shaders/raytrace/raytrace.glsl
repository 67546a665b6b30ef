// Ray queries against the BVH: the watertight ray-triangle test (Woop, Benthin and Wald 2013,
// with an exact sign for edge functions that round to zero), the conservative slab test
// (Ize 2013) and ordered fixed-stack traversal of two-box nodes (Aila and Laine 2009) for
// closest and any hit. CPU twin: imsynth_kernel::raytrace::intersect (same names, same float
// operations in the same order; `precise` keeps the compiler from fusing them).
// Structures match the #[repr(C)] structs of the same name in kernel/src/bvh.rs (BvhNode) and
// kernel/src/raytrace/layout.rs (std430).
// The including shader defines RT_NODES_BINDING and RT_TRIS_BINDING, the bindings at which
// this file declares `nodes[]` (BvhNode) and `rt_tris[]` (RtTriangle).
#ifndef IMSYNTH_RAYTRACE_GLSL
#define IMSYNTH_RAYTRACE_GLSL

struct BvhNode {
    vec3 left_min;
    uint left;
    vec3 left_max;
    uint right;
    vec3 right_min;
    uint pad0;
    vec3 right_max;
    uint pad1;
};

struct RtTriangle {
    vec3 v0;
    uint tri;
    vec3 v1;
    uint pad0;
    vec3 v2;
    uint pad1;
};

struct RtMaterial {
    float reflectivity;
    float transparency;
    float ior;
    uint pad;
};

struct TraceParams {
    vec4 ray_origin;
    vec4 origin_dx;
    vec4 origin_dy;
    vec4 ray_dir;
    vec4 dir_dx;
    vec4 dir_dy;
    vec4 near_a;
    vec4 near_b;
    vec4 far_a;
    vec4 far_b;
    uint max_depth;
    uint shadows;
    uint node_count;
    uint triangle_count;
};

struct Ray {
    vec3 origin;
    float t_min;
    vec3 dir;
    float t_max;
};

struct Hit {
    float t;
    float u;
    float v;
    uint tri;
};

#if !defined(RT_NODES_BINDING) || !defined(RT_TRIS_BINDING)
#error "define RT_NODES_BINDING and RT_TRIS_BINDING before including raytrace.glsl"
#endif
layout(std430, binding = RT_NODES_BINDING) readonly buffer Nodes { BvhNode nodes[]; };
layout(std430, binding = RT_TRIS_BINDING) readonly buffer RtTris { RtTriangle rt_tris[]; };

const uint NO_HIT = 0xffffffffu;
// Child words (imsynth_kernel::bvh::child).
const uint CHILD_LEAF = 0x80000000u;
const uint CHILD_COUNT_SHIFT = 27u;
const uint CHILD_FIRST_MASK = (1u << 27) - 1u;
const uint TRAVERSAL_STACK = 64u;
const float BOX_T_SCALE = 1.0000005;
const float TINY_DIR = 1.0e-30;
const float FLT_MAX = 3.402823466e38;

float infinity() {
    return uintBitsToFloat(0x7f800000u);
}

struct RayPre {
    vec3 org;
    vec3 inv;
    uint kx;
    uint ky;
    uint kz;
    vec3 s;
    float t_min;
    bool valid;
};

float inv_of(float c) {
    precise float r = 1.0 / (abs(c) < TINY_DIR ? (c >= 0.0 ? TINY_DIR : -TINY_DIR) : c);
    return r;
}

RayPre ray_pre(Ray ray) {
    RayPre r;
    vec3 d = ray.dir;
    vec3 a = abs(d);
    uint kz = a.x > a.y ? (a.x > a.z ? 0u : 2u) : (a.y > a.z ? 1u : 2u);
    uint kx = (kz + 1u) % 3u;
    uint ky = (kx + 1u) % 3u;
    if (d[kz] < 0.0) {
        uint tmp = kx;
        kx = ky;
        ky = tmp;
    }
    r.org = ray.origin;
    r.inv = vec3(inv_of(d.x), inv_of(d.y), inv_of(d.z));
    r.kx = kx;
    r.ky = ky;
    r.kz = kz;
    precise float sx = d[kx] / d[kz];
    precise float sy = d[ky] / d[kz];
    precise float sz = 1.0 / d[kz];
    r.s = vec3(sx, sy, sz);
    r.t_min = ray.t_min;
    bool finite_d = !any(isinf(d)) && !any(isnan(d));
    bool finite_o = !any(isinf(ray.origin)) && !any(isnan(ray.origin));
    r.valid = a[kz] > 0.0 && a[kz] <= FLT_MAX && finite_d && finite_o;
    return r;
}

// The exact rounding error of a * b (Dekker, Veltkamp split with 2^12 + 1).
float two_product_err(float a, float b) {
    precise float p = a * b;
    precise float ca = 4097.0 * a;
    precise float a_hi = ca - (ca - a);
    precise float a_lo = a - a_hi;
    precise float cb = 4097.0 * b;
    precise float b_hi = cb - (cb - b);
    precise float b_lo = b - b_hi;
    precise float e = ((a_hi * b_hi - p) + a_hi * b_lo + a_lo * b_hi) + a_lo * b_lo;
    return e;
}

// ax by - ay bx with an exact sign.
float edge(float ax, float ay, float bx, float by) {
    precise float p = ax * by;
    precise float q = ay * bx;
    precise float e = p - q;
    if (e != 0.0) {
        return e;
    }
    precise float f = two_product_err(ax, by) - two_product_err(ay, bx);
    return f;
}

// Watertight test for t in (t_min, t_max]; back faces (det < 0) skipped when cull.
bool intersect_triangle(RayPre r, vec3 v0, vec3 v1, vec3 v2, float t_max, bool cull, out float t, out vec3 b) {
    t = 0.0;
    b = vec3(0.0);
    precise vec3 a = v0 - r.org;
    precise vec3 bb = v1 - r.org;
    precise vec3 c = v2 - r.org;
    precise float ax = a[r.kx] - r.s.x * a[r.kz];
    precise float ay = a[r.ky] - r.s.y * a[r.kz];
    precise float bx = bb[r.kx] - r.s.x * bb[r.kz];
    precise float by = bb[r.ky] - r.s.y * bb[r.kz];
    precise float cx = c[r.kx] - r.s.x * c[r.kz];
    precise float cy = c[r.ky] - r.s.y * c[r.kz];
    float u = edge(cx, cy, bx, by);
    float v = edge(ax, ay, cx, cy);
    float w = edge(bx, by, ax, ay);
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) {
        return false;
    }
    precise float det = u + v + w;
    if (det == 0.0 || (cull && det < 0.0)) {
        return false;
    }
    precise float az = r.s.z * a[r.kz];
    precise float bz = r.s.z * bb[r.kz];
    precise float cz = r.s.z * c[r.kz];
    precise float big_t = u * az + v * bz + w * cz;
    precise float rcp = 1.0 / det;
    precise float tt = big_t * rcp;
    if (!(tt > r.t_min && tt <= t_max)) {
        return false;
    }
    t = tt;
    precise vec3 weights = vec3(u * rcp, v * rcp, w * rcp);
    b = weights;
    return true;
}

// Conservative slab test for t in (t_min, t_max]; t_near is the entry distance.
bool intersect_box(RayPre r, vec3 lo, vec3 hi, float t_max, out float t_near) {
    t_near = r.t_min;
    float t_far = infinity();
    for (uint i = 0u; i < 3u; ++i) {
        float near_p = r.inv[i] >= 0.0 ? lo[i] : hi[i];
        float far_p = r.inv[i] >= 0.0 ? hi[i] : lo[i];
        precise float t0 = (near_p - r.org[i]) * r.inv[i];
        precise float t1 = (far_p - r.org[i]) * r.inv[i];
        t_near = max(t_near, t0);
        t_far = min(t_far, t1);
    }
    precise float scaled = t_far * BOX_T_SCALE;
    t_far = min(scaled, t_max);
    return t_near <= t_far;
}

bool better(float t, uint tri, Hit best) {
    return t < best.t || (t == best.t && tri < best.tri);
}

// Closest hit (any_hit false) or the first hit found (any_hit true); tri = NO_HIT on a miss.
Hit traverse(Ray ray, bool cull, bool any_hit) {
    Hit best = Hit(ray.t_max, 0.0, 0.0, NO_HIT);
    RayPre r = ray_pre(ray);
    if (!r.valid) {
        return best;
    }
    uint stack[TRAVERSAL_STACK];
    float stack_t[TRAVERSAL_STACK];
    uint sp = 0u;
    uint cur = 0u;
    while (true) {
        if ((cur & CHILD_LEAF) != 0u) {
            uint first = cur & CHILD_FIRST_MASK;
            uint count = (cur & ~CHILD_LEAF) >> CHILD_COUNT_SHIFT;
            for (uint slot = first; slot < first + count; ++slot) {
                RtTriangle tri = rt_tris[slot];
                float t;
                vec3 b;
                if (intersect_triangle(r, tri.v0, tri.v1, tri.v2, best.t, cull, t, b) && better(t, tri.tri, best)) {
                    best = Hit(t, b.y, b.z, tri.tri);
                    if (any_hit) {
                        return best;
                    }
                }
            }
        } else {
            BvhNode node = nodes[cur];
            float tl;
            float tr;
            bool hit_left = intersect_box(r, node.left_min, node.left_max, best.t, tl);
            bool hit_right = intersect_box(r, node.right_min, node.right_max, best.t, tr);
            if (hit_left && hit_right) {
                bool left_first = tl <= tr;
                stack[sp] = left_first ? node.right : node.left;
                stack_t[sp] = left_first ? tr : tl;
                sp += 1u;
                cur = left_first ? node.left : node.right;
                continue;
            }
            if (hit_left) {
                cur = node.left;
                continue;
            }
            if (hit_right) {
                cur = node.right;
                continue;
            }
        }
        // Pop the nearest pending entry that can still hold a closer hit.
        bool found = false;
        while (sp > 0u) {
            sp -= 1u;
            if (stack_t[sp] <= best.t) {
                cur = stack[sp];
                found = true;
                break;
            }
        }
        if (!found) {
            return best;
        }
    }
    return best;
}

Hit closest_hit(Ray ray, bool cull) {
    return traverse(ray, cull, false);
}

bool occluded(Ray ray) {
    return traverse(ray, false, true).tri != NO_HIT;
}

#endif
