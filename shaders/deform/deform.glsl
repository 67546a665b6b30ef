// Deformation stacks on the GPU (course chapter V, thesis 2.4). GpuFunction and GpuRecord match
// the #[repr(C)] structs of the same names in kernel/src/deform/gpu.rs under std430 rules (its
// size test checks them); every function below mirrors the Rust function of the same name there
// (the f32 CPU twin), with the same operations in the same order, `precise` so that nothing is
// fused into an FMA.
//
// Declares the read-only buffers `records[]` (binding DEFORM_RECORDS_BINDING, default 0) and
// `data[]` (binding DEFORM_DATA_BINDING, default 1). DEFORM_KINDS (a mask of the DEFORM_GROUP_*
// values, default all) selects which record kinds are compiled: a GPU that runs every branch
// under an execution mask (llvmpipe) pays only for those. With DEFORM_APPLY defined this file
// also holds the kernel's main() (shaders/deform/apply*.comp).
#ifndef IMSYNTH_DEFORM_GLSL
#define IMSYNTH_DEFORM_GLSL

#extension GL_EXT_control_flow_attributes : require

#ifndef DEFORM_RECORDS_BINDING
#define DEFORM_RECORDS_BINDING 0
#endif
#ifndef DEFORM_DATA_BINDING
#define DEFORM_DATA_BINDING 1
#endif

// kernel::deform::gpu::group.
#define DEFORM_GROUP_SELECTION 1
#define DEFORM_GROUP_DRAG 2
#define DEFORM_GROUP_FFD 4
#define DEFORM_GROUP_CYLINDRICAL 8
#ifndef DEFORM_KINDS
#define DEFORM_KINDS 15
#endif

struct GpuFunction {
    vec4 params;
    vec2 domain;
    uint kind;
    uint extension;
    uint offset;
    uint count;
    uint order;
    uint pad;
};

struct GpuRecord {
    uint kind;
    uint selection;
    uint application;
    uint flags;
    uvec4 ints;
    vec4 v[8];
    GpuFunction f;
    GpuFunction g;
};

layout(std430, binding = DEFORM_RECORDS_BINDING) restrict readonly buffer DeformRecords { GpuRecord records[]; };
layout(std430, binding = DEFORM_DATA_BINDING) restrict readonly buffer DeformData { float data[]; };

const uint KIND_TAPER = 0u;
const uint KIND_TWIST = 1u;
const uint KIND_BEND = 2u;
const uint KIND_TRANSLATION = 3u;
const uint KIND_PINCH = 4u;
const uint KIND_ENLT_TRANSLATION = 5u;
const uint KIND_ENLT_SCALING = 6u;
const uint KIND_ENLT_ROTATION = 7u;
const uint KIND_DRAG_UNIFORM = 8u;
const uint KIND_DRAG_CONVERGENT = 9u;
const uint KIND_FFD = 10u;
const uint KIND_CYLINDRICAL_FFD = 11u;

const uint SHAPE_CONSTANT = 0u;
const uint SHAPE_LINEAR = 1u;
const uint SHAPE_POLYNOMIAL = 2u;
const uint SHAPE_SINE = 3u;

const uint EXTENSION_NONE = 0u;
const uint EXTENSION_CLAMP = 1u;
const uint EXTENSION_TANGENT = 3u;

const uint FLAG_ACTUALIZE = 1u;
const float DEFORM_TAU = 6.28318530717958647692;
// kernel::deform::cylindrical::AXIS_RADIUS.
const float AXIS_RADIUS = 1e-3;

// Component i of v, and v with component i replaced: selects instead of dynamic indexing (which
// llvmpipe turns into per-lane memory accesses). The twin indexes; the data moved is the same.
float component(vec3 v, uint i) {
    return i == 0u ? v.x : (i == 1u ? v.y : v.z);
}

vec3 with_component(vec3 v, uint i, float x) {
    return vec3(i == 0u ? x : v.x, i == 1u ? x : v.y, i == 2u ? x : v.z);
}

mat3 with_entry(mat3 m, uint row, uint col, float x) {
    return mat3(col == 0u ? with_component(m[0], row, x) : m[0], col == 1u ? with_component(m[1], row, x) : m[1],
                col == 2u ? with_component(m[2], row, x) : m[2]);
}

float dot3(vec3 a, vec3 b) {
    precise float r = a.x * b.x + a.y * b.y + a.z * b.z;
    return r;
}

vec3 cross3(vec3 a, vec3 b) {
    precise vec3 r = vec3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
    return r;
}

vec3 mat_vec3(mat3 m, vec3 v) {
    precise vec3 r = m[0] * v.x + m[1] * v.y;
    r = r + m[2] * v.z;
    return r;
}

mat3 mat_mul3(mat3 a, mat3 b) {
    return mat3(mat_vec3(a, b[0]), mat_vec3(a, b[1]), mat_vec3(a, b[2]));
}

mat3 add_outer(mat3 m, vec3 u, vec3 w) {
    precise vec3 c0 = m[0] + u * w.x;
    precise vec3 c1 = m[1] + u * w.y;
    precise vec3 c2 = m[2] + u * w.z;
    return mat3(c0, c1, c2);
}

vec3 datum3(uint i) {
    return vec3(data[i], data[i + 1u], data[i + 2u]);
}

int span_index(float x, int last) {
    return clamp(int(clamp(floor(x), 0.0, float(last))), 0, last);
}

float bspline_knot(int i, int order, int count) {
    return float(clamp(i - (order - 1), 0, count - order + 1));
}

void bspline_eval(GpuFunction f, float tau, out float value, out float slope) {
    int order = int(f.order);
    int count = int(f.count);
    precise float spans = float(count - order + 1);
    precise float u = tau * spans;
    int mu = span_index(u, count - order) + order - 1;
    int p = order - 1;
    precise float basis[4] = float[4](1.0, 0.0, 0.0, 0.0);
    precise float lower[4] = float[4](0.0, 0.0, 0.0, 0.0);
    precise float left[4] = float[4](0.0, 0.0, 0.0, 0.0);
    precise float right[4] = float[4](0.0, 0.0, 0.0, 0.0);
    // Constant loop bounds (order <= 4), guarded by the order: the same operations as the twin's
    // loops up to p, unrolled so that the small arrays live in registers.
    for (int j = 1; j <= 3; ++j) {
        if (j <= p) {
            if (j == p) {
                lower = basis;
            }
            left[j] = u - bspline_knot(mu + 1 - j, order, count);
            right[j] = bspline_knot(mu + j, order, count) - u;
            precise float saved = 0.0;
            for (int r = 0; r < 3; ++r) {
                if (r < j) {
                    precise float temp = basis[r] / (right[r + 1] + left[j - r]);
                    basis[r] = saved + right[r + 1] * temp;
                    saved = left[j - r] * temp;
                }
            }
            basis[j] = saved;
        }
    }
    uint first = f.offset + uint(mu - p);
    precise float v = 0.0;
    for (int r = 0; r <= 3; ++r) {
        if (r <= p) {
            v += basis[r] * data[first + uint(r)];
        }
    }
    precise float s = 0.0;
    for (int r = 0; r < 3; ++r) {
        if (r < p) {
            precise float dy = data[first + uint(r) + 1u] - data[first + uint(r)];
            precise float dt = bspline_knot(mu + r + 1, order, count) - bspline_knot(mu + r + 1 - p, order, count);
            s += lower[r] * float(p) * dy / dt;
        }
    }
    value = v;
    slope = s * spans;
}

void shape_eval(GpuFunction f, float tau, out float value, out float slope) {
    if (f.kind == SHAPE_CONSTANT) {
        value = f.params.x;
        slope = 0.0;
    } else if (f.kind == SHAPE_LINEAR) {
        precise float v = f.params.x + f.params.y * tau;
        value = v;
        slope = f.params.y;
    } else if (f.kind == SHAPE_POLYNOMIAL) {
        precise float v = 0.0;
        precise float d = 0.0;
        for (int i = int(f.count) - 1; i >= 0; --i) {
            d = d * tau + v;
            v = v * tau + data[f.offset + uint(i)];
        }
        value = v;
        slope = d;
    } else if (f.kind == SHAPE_SINE) {
        float theta_per_tau = f.extension == EXTENSION_NONE ? 1.0 : DEFORM_TAU;
        precise float arg = f.params.y * (theta_per_tau * tau) + f.params.z;
        precise float v = f.params.x * sin(arg) + f.params.w;
        precise float d = f.params.x * f.params.y * theta_per_tau * cos(arg);
        value = v;
        slope = d;
    } else {
        bspline_eval(f, tau, value, slope);
    }
}

void function_eval(GpuFunction f, float x, out float value, out float slope) {
    if (f.extension == EXTENSION_NONE) {
        shape_eval(f, x, value, slope);
        return;
    }
    precise float width = f.domain.y - f.domain.x;
    precise float tau = (x - f.domain.x) / width;
    bool bounded = f.extension == EXTENSION_CLAMP || f.extension == EXTENSION_TANGENT;
    float t = bounded ? clamp(tau, 0.0, 1.0) : tau;
    precise float v;
    precise float d;
    shape_eval(f, t, v, d);
    if (f.extension == EXTENSION_CLAMP && (tau < 0.0 || tau > 1.0)) {
        d = 0.0;
    }
    if (f.extension == EXTENSION_TANGENT && tau < 0.0) {
        v += d * tau;
    }
    if (f.extension == EXTENSION_TANGENT && tau > 1.0) {
        v += d * (tau - 1.0);
    }
    value = v;
    slope = d / width;
}

float sinc(float x, float sin_x) {
    precise float r = abs(x) < 1e-2 ? 1.0 - x * x / 6.0 : sin_x / x;
    return r;
}

struct StepResult {
    vec3 q;
    mat3 a;
    vec3 ds;
};

StepResult rotate_step(vec3 p, uint c, float sn, float cs, float dtheta) {
    uint a = (c + 1u) % 3u;
    uint b = (c + 2u) % 3u;
    float pa = component(p, a);
    float pb = component(p, b);
    precise float qa = pa * cs - pb * sn;
    precise float qb = pa * sn + pb * cs;
    precise float da = (-pa * sn - pb * cs) * dtheta;
    precise float db = (pa * cs - pb * sn) * dtheta;
    StepResult res;
    res.q = with_component(with_component(p, a, qa), b, qb);
    res.a = with_entry(with_entry(with_entry(with_entry(mat3(1.0), a, a, cs), a, b, -sn), b, a, sn), b, b, cs);
    res.ds = with_component(with_component(vec3(0.0), a, da), b, db);
    return res;
}

StepResult selection_step(uint ri, vec3 p, float s) {
    uint kind = records[ri].kind;
    uint sel = records[ri].selection;
    uint app = records[ri].application;
    uint a = (sel + 1u) % 3u;
    uint b = (sel + 2u) % 3u;
    float f;
    float df;
    float g;
    float dg;
    function_eval(records[ri].f, s, f, df);
    function_eval(records[ri].g, s, g, dg);
    vec4 prm = records[ri].v[0];
    float ymin = prm.x;
    float ymax = prm.y;
    float y0 = prm.z;
    float k = prm.w;
    float y_hat = min(max(s, ymin), ymax);
    precise float d = y_hat - y0;
    precise float theta = kind == KIND_BEND ? k * d : f;
    float sn = sin(theta);
    float cs = cos(theta);
    float pa = component(p, a);
    float pb = component(p, b);
    StepResult res;
    res.q = p;
    res.a = mat3(1.0);
    res.ds = vec3(0.0);
    if (kind == KIND_TAPER) {
        precise float qa = f * pa;
        precise float qb = g * pb;
        precise float da = df * pa;
        precise float db = dg * pb;
        res.q = with_component(with_component(p, a, qa), b, qb);
        res.a = with_entry(with_entry(mat3(1.0), a, a, f), b, b, g);
        res.ds = with_component(with_component(vec3(0.0), a, da), b, db);
    } else if (kind == KIND_TWIST || kind == KIND_ENLT_ROTATION) {
        res = rotate_step(p, app, sn, cs, df);
    } else if (kind == KIND_BEND) {
        uint y = sel;
        uint z = app;
        precise float s_k = d * sinc(theta, sn);
        precise float half_theta = 0.5 * theta;
        float sin_half = sin(half_theta);
        precise float c_k = d * sin_half * sinc(half_theta, sin_half);
        float py = component(p, y);
        float pz = component(p, z);
        precise float dy = py - y_hat;
        precise float qy = y0 + cs * dy - sn * pz + s_k;
        precise float qz = sn * dy + cs * pz + c_k;
        res.q = with_component(with_component(p, y, qy), z, qz);
        res.a = with_entry(with_entry(with_entry(with_entry(mat3(1.0), y, y, cs), z, y, sn), y, z, -sn), z, z, cs);
        if (ymin <= s && s <= ymax) {
            precise float dsy = -k * (sn * dy + cs * pz);
            precise float dsz = k * (cs * dy - sn * pz);
            res.ds = with_component(with_component(vec3(0.0), y, dsy), z, dsz);
        }
    } else if (kind == KIND_TRANSLATION) {
        precise float qa = pa + f;
        precise float qb = pb + g;
        res.q = with_component(with_component(p, a, qa), b, qb);
        res.ds = with_component(with_component(vec3(0.0), a, df), b, dg);
    } else if (kind == KIND_PINCH) {
        // v[0] = (zmin, zmax): the bend's (ymin, ymax) slots.
        if (ymin <= s && s <= ymax) {
            precise float qa = f * pa;
            precise float qb = f * pb;
            precise float da = df * pa;
            precise float db = df * pb;
            res.q = with_component(with_component(p, a, qa), b, qb);
            res.a = with_entry(with_entry(mat3(1.0), a, a, f), b, b, f);
            res.ds = with_component(with_component(vec3(0.0), a, da), b, db);
        }
    } else if (kind == KIND_ENLT_TRANSLATION) {
        precise float q = component(p, app) + f;
        res.q = with_component(p, app, q);
        res.ds = with_component(vec3(0.0), app, df);
    } else {
        // KIND_ENLT_SCALING
        float pp = component(p, app);
        precise float q = f * pp;
        precise float dq = df * pp;
        res.q = with_component(p, app, q);
        res.a = with_entry(mat3(1.0), app, app, f);
        res.ds = with_component(vec3(0.0), app, dq);
    }
    return res;
}

StepResult drag_step(uint ri, vec3 m) {
    StepResult res;
    res.q = m;
    res.a = mat3(1.0);
    res.ds = vec3(0.0);
    uint kind = records[ri].kind;
    vec4 v0 = records[ri].v[0];
    vec4 v1 = records[ri].v[1];
    vec3 a = v0.xyz;
    float radius = v0.w;
    vec3 target = v1.xyz;
    precise vec3 diff = m - a;
    precise float d = sqrt(dot3(diff, diff));
    if (!(d < radius)) {
        return res;
    }
    precise float q = d / radius;
    precise float k;
    precise float dk;
    if (kind == KIND_DRAG_UNIFORM) {
        k = 1.0 - q;
        dk = -1.0 / radius;
    } else {
        float u = v1.w;
        float v = records[ri].v[2].x;
        precise float base = 1.0 - pow(q, u);
        k = pow(base, v);
        dk = -v * pow(base, v - 1.0) * u * pow(q, u - 1.0) / radius;
    }
    precise vec3 grad_k = d > 0.0 ? diff * (dk / d) : vec3(0.0);
    if (kind == KIND_DRAG_UNIFORM) {
        precise vec3 pull = target - a;
        precise vec3 q_out = m + pull * k;
        res.q = q_out;
        res.a = add_outer(mat3(1.0), pull, grad_k);
    } else {
        precise vec3 pull = target - m;
        precise vec3 q_out = m + pull * k;
        res.q = q_out;
        precise float diag = 1.0 - k;
        res.a = add_outer(mat3(diag), pull, grad_k);
    }
    return res;
}

void bernstein(int n, float s, out float b[16], out float db[16]) {
    precise float lower[16];
    for (int i = 0; i < 16; ++i) {
        b[i] = 0.0;
        lower[i] = 0.0;
        db[i] = 0.0;
    }
    b[0] = 1.0;
    for (int r = 1; r <= n; ++r) {
        if (r == n) {
            lower = b;
        }
        for (int i = r; i >= 1; --i) {
            precise float bi = s * b[i - 1] + (1.0 - s) * b[i];
            b[i] = bi;
        }
        precise float b0 = b[0] * (1.0 - s);
        b[0] = b0;
    }
    for (int i = 0; i <= n; ++i) {
        float left = i > 0 ? lower[i - 1] : 0.0;
        float right = i < n ? lower[i] : 0.0;
        precise float d = float(n) * (left - right);
        db[i] = d;
    }
}

vec3 local_coordinates(uint ri, vec3 p) {
    precise vec3 d = p - records[ri].v[0].xyz;
    return vec3(dot3(records[ri].v[1].xyz, d), dot3(records[ri].v[2].xyz, d), dot3(records[ri].v[3].xyz, d));
}

mat3 lattice_jacobian(uint ri, mat3 x) {
    vec3 gs = records[ri].v[1].xyz;
    vec3 gt = records[ri].v[2].xyz;
    vec3 gu = records[ri].v[3].xyz;
    precise vec3 c0 = x[0] * gs.x + x[1] * gt.x;
    c0 = c0 + x[2] * gu.x;
    precise vec3 c1 = x[0] * gs.y + x[1] * gt.y;
    c1 = c1 + x[2] * gu.y;
    precise vec3 c2 = x[0] * gs.z + x[1] * gt.z;
    c2 = c2 + x[2] * gu.z;
    return mat3(c0, c1, c2);
}

StepResult ffd_step(uint ri, vec3 p) {
    StepResult res;
    res.q = p;
    res.a = mat3(1.0);
    res.ds = vec3(0.0);
    vec3 l = local_coordinates(ri, p);
    if (!(l.x >= 0.0 && l.x <= 1.0 && l.y >= 0.0 && l.y <= 1.0 && l.z >= 0.0 && l.z <= 1.0)) {
        return res;
    }
    uvec4 ints = records[ri].ints;
    int nl = int(ints.x);
    int nm = int(ints.y);
    int nn = int(ints.z);
    float bs[16];
    float ds[16];
    float bt[16];
    float dt[16];
    float bu[16];
    float du[16];
    bernstein(nl, l.x, bs, ds);
    bernstein(nm, l.y, bt, dt);
    bernstein(nn, l.z, bu, du);
    precise vec3 x = vec3(0.0);
    precise vec3 xs = vec3(0.0);
    precise vec3 xt = vec3(0.0);
    precise vec3 xu = vec3(0.0);
    for (int i = 0; i <= nl; ++i) {
        for (int j = 0; j <= nm; ++j) {
            for (int k = 0; k <= nn; ++k) {
                uint idx = uint((i * (nm + 1) + j) * (nn + 1) + k);
                vec3 cp = datum3(ints.w + 3u * idx);
                x = x + cp * (bs[i] * bt[j] * bu[k]);
                xs = xs + cp * (ds[i] * bt[j] * bu[k]);
                xt = xt + cp * (bs[i] * dt[j] * bu[k]);
                xu = xu + cp * (bs[i] * bt[j] * du[k]);
            }
        }
    }
    res.q = x;
    res.a = lattice_jacobian(ri, mat3(xs, xt, xu));
    return res;
}

void cubic_basis(float w, out float nb[4], out float db[4]) {
    precise float v = 1.0 - w;
    precise float w2 = w * w;
    precise float w3 = w * w * w;
    precise float n0 = v * v * v / 6.0;
    precise float n1 = (3.0 * w3 - 6.0 * w2 + 4.0) / 6.0;
    precise float n2 = (-3.0 * w3 + 3.0 * w2 + 3.0 * w + 1.0) / 6.0;
    precise float n3 = w3 / 6.0;
    precise float d0 = -0.5 * v * v;
    precise float d1 = 0.5 * (3.0 * w2 - 4.0 * w);
    precise float d2 = 0.5 * (-3.0 * w2 + 2.0 * w + 1.0);
    precise float d3 = 0.5 * w2;
    nb = float[4](n0, n1, n2, n3);
    db = float[4](d0, d1, d2, d3);
}

void layers(int i, int last, out ivec2 index, out vec2 weight) {
    if (i < 0) {
        index = ivec2(0, 1);
        weight = vec2(2.0, -1.0);
    } else if (i > last) {
        index = ivec2(last, last - 1);
        weight = vec2(2.0, -1.0);
    } else {
        index = ivec2(i, i);
        weight = vec2(1.0, 0.0);
    }
}

vec3 grid_displacement(uint ri, int i, int j, int k) {
    uvec4 ints = records[ri].ints;
    int l = int(ints.x);
    int m = int(ints.y);
    int n = int(ints.z);
    int jw = j < 0 ? j + m : (j >= m ? j - m : j);
    ivec2 ii;
    vec2 wi;
    ivec2 kk;
    vec2 wk;
    layers(i, l, ii, wi);
    layers(k, n, kk, wk);
    precise vec3 d = vec3(0.0);
    for (int x = 0; x < 2; ++x) {
        for (int z = 0; z < 2; ++z) {
            precise float w = wi[x] * wk[z];
            if (w != 0.0) {
                uint idx = uint((ii[x] * m + jw) * (n + 1) + kk[z]);
                d = d + datum3(ints.w + 3u * idx) * w;
            }
        }
    }
    return d;
}

void grid_blend(uint ri, vec3 c, out vec3 d_out, out mat3 g_out) {
    uvec4 ints = records[ri].ints;
    int i0 = span_index(c.x, int(ints.x) - 1);
    int j0 = span_index(c.y, int(ints.y) - 1);
    int k0 = span_index(c.z, int(ints.z) - 1);
    float nr[4];
    float dr[4];
    float na[4];
    float da[4];
    float nh[4];
    float dh[4];
    cubic_basis(c.x - float(i0), nr, dr);
    cubic_basis(c.y - float(j0), na, da);
    cubic_basis(c.z - float(k0), nh, dh);
    precise vec3 d = vec3(0.0);
    precise vec3 g0 = vec3(0.0);
    precise vec3 g1 = vec3(0.0);
    precise vec3 g2 = vec3(0.0);
    [[dont_unroll]] for (int ii = 0; ii < 4; ++ii) {
        [[dont_unroll]] for (int jj = 0; jj < 4; ++jj) {
            [[dont_unroll]] for (int kk = 0; kk < 4; ++kk) {
                vec3 disp = grid_displacement(ri, i0 + ii - 1, j0 + jj - 1, k0 + kk - 1);
                d = d + disp * (nr[ii] * na[jj] * nh[kk]);
                g0 = g0 + disp * (dr[ii] * na[jj] * nh[kk]);
                g1 = g1 + disp * (nr[ii] * da[jj] * nh[kk]);
                g2 = g2 + disp * (nr[ii] * na[jj] * dh[kk]);
            }
        }
    }
    d_out = d;
    g_out = mat3(g0, g1, g2);
}

vec3 frame_world(uint ri, vec3 l) {
    precise vec3 r = records[ri].v[0].xyz + records[ri].v[4].xyz * l.x;
    r = r + records[ri].v[5].xyz * l.y;
    r = r + records[ri].v[6].xyz * l.z;
    return r;
}

StepResult cylindrical_step(uint ri, vec3 p) {
    StepResult res;
    res.q = p;
    res.a = mat3(1.0);
    res.ds = vec3(0.0);
    uvec4 ints = records[ri].ints;
    float l = float(ints.x);
    float m = float(ints.y);
    float n = float(ints.z);
    vec3 st = local_coordinates(ri, p);
    precise float r = sqrt(st.x * st.x + st.y * st.y);
    precise float alpha = (st.x == 0.0 && st.y == 0.0) ? 0.0 : atan(st.y, st.x);
    if (alpha < 0.0) {
        alpha += DEFORM_TAU;
    }
    precise float a = alpha * m / DEFORM_TAU;
    if (a >= m) {
        a -= m;
    }
    vec3 c = vec3(r, a, st.z);
    if (!(c.x <= l && c.z >= 0.0 && c.z <= n)) {
        return res;
    }
    vec3 d;
    mat3 g;
    grid_blend(ri, c, d, g);
    precise vec3 image = c + d;
    precise float phi_image = DEFORM_TAU * image.y / m;
    precise vec3 polar = vec3(image.x * cos(phi_image), image.x * sin(phi_image), image.z);
    res.q = frame_world(ri, polar);
    if (c.x == 0.0) {
        c = vec3(AXIS_RADIUS, 0.0, c.z);
        grid_blend(ri, c, d, g);
    }
    precise float per = m / DEFORM_TAU;
    precise float al = c.y / per;
    precise float phi = (c.y + d.y) / per;
    vec3 e_r = vec3(cos(al), sin(al), 0.0);
    vec3 e_alpha = vec3(-sin(al), cos(al), 0.0);
    vec3 e_rp = vec3(cos(phi), sin(phi), 0.0);
    vec3 e_phi = vec3(-sin(phi), cos(phi), 0.0);
    precise float r_image = c.x + d.x;
    precise float ratio = 1.0 + d.x / c.x;
    precise vec3 v1 = e_phi * (r_image / per);
    precise vec3 w1 = e_alpha * (per / c.x);
    vec3 v[3] = vec3[3](e_rp, v1, vec3(0.0, 0.0, 1.0));
    vec3 w[3] = vec3[3](e_r, w1, vec3(0.0, 0.0, 1.0));
    mat3 lm = mat3(0.0);
    for (int y = 0; y < 3; ++y) {
        for (int x = 0; x < 3; ++x) {
            precise float dg = g[x][y] + (x == y ? 1.0 : 0.0);
            if (x == 1 && y == 1) {
                precise vec3 u = e_phi * (ratio * dg);
                lm = add_outer(lm, u, e_alpha);
            } else {
                precise vec3 u = v[y] * dg;
                lm = add_outer(lm, u, w[x]);
            }
        }
    }
    mat3 edges = mat3(records[ri].v[4].xyz, records[ri].v[5].xyz, records[ri].v[6].xyz);
    res.a = lattice_jacobian(ri, mat_mul3(edges, lm));
    return res;
}

StepResult identity_step(vec3 p) {
    StepResult res;
    res.q = p;
    res.a = mat3(1.0);
    res.ds = vec3(0.0);
    return res;
}

StepResult deform_step(uint ri, vec3 p, vec3 r, out bool has_selection) {
    uint kind = records[ri].kind;
    has_selection = false;
#if (DEFORM_KINDS & DEFORM_GROUP_DRAG) != 0
    if (kind == KIND_DRAG_UNIFORM || kind == KIND_DRAG_CONVERGENT) {
        return drag_step(ri, p);
    }
#endif
#if (DEFORM_KINDS & DEFORM_GROUP_FFD) != 0
    if (kind == KIND_FFD) {
        return ffd_step(ri, p);
    }
#endif
#if (DEFORM_KINDS & DEFORM_GROUP_CYLINDRICAL) != 0
    if (kind == KIND_CYLINDRICAL_FFD) {
        return cylindrical_step(ri, p);
    }
#endif
#if (DEFORM_KINDS & DEFORM_GROUP_SELECTION) != 0
    has_selection = true;
    return selection_step(ri, p, component(r, records[ri].selection));
#else
    return identity_step(p);
#endif
}

vec3 deformed_normal(mat3 j, vec3 n) {
    mat3 cof = mat3(cross3(j[1], j[2]), cross3(j[2], j[0]), cross3(j[0], j[1]));
    precise vec3 m = mat_vec3(cof, n);
    precise float len2 = dot3(m, m);
    if (len2 > 0.0) {
        precise vec3 unit = m * (1.0 / sqrt(len2));
        return unit;
    }
    return vec3(0.0);
}

// Vertex p0 with normal n0 through records first .. first + count - 1, with the thesis' initial
// (r) and final (p) lists and the Jacobian of each.
void deform_vertex(uint first, uint count, vec3 p0, vec3 n0, out vec3 p_out, out vec3 n_out) {
    vec3 p = p0;
    vec3 r = p0;
    mat3 jp = mat3(1.0);
    mat3 jr = mat3(1.0);
    for (uint ri = first; ri < first + count; ++ri) {
        bool has_selection;
        StepResult res = deform_step(ri, p, r, has_selection);
        mat3 jn = mat_mul3(res.a, jp);
        if (has_selection) {
            uint sel = records[ri].selection;
            jn = add_outer(jn, res.ds, vec3(component(jr[0], sel), component(jr[1], sel), component(jr[2], sel)));
        }
        p = res.q;
        jp = jn;
        if ((records[ri].flags & FLAG_ACTUALIZE) != 0u) {
            r = p;
            jr = jp;
        }
    }
    p_out = p;
    n_out = deformed_normal(jp, n0);
}

#ifdef DEFORM_APPLY
// The deformation kernel (DESIGN §5). CPU twin: imsynth_kernel::deform::gpu::deform_vertices.
layout(local_size_x = 64) in;

// Packed xyz floats, three per vertex (no vec3 padding).
layout(std430, binding = 2) buffer Positions { float positions[]; };
layout(std430, binding = 3) buffer Normals { float normals[]; };

layout(push_constant) uniform Push {
    uint first_vertex;
    uint vertex_count;
    uint first_record;
    uint record_count;
    // Invocations per row of the dispatch (gl_NumWorkGroups.x * 64): large meshes use a 2D grid.
    uint row_width;
    uint has_normals;
    uint pad0;
    uint pad1;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * pc.row_width;
    if (i >= pc.vertex_count) {
        return;
    }
    uint v = 3u * (pc.first_vertex + i);
    vec3 p = vec3(positions[v], positions[v + 1u], positions[v + 2u]);
    vec3 n = pc.has_normals != 0u ? vec3(normals[v], normals[v + 1u], normals[v + 2u]) : vec3(0.0);
    vec3 q;
    vec3 m;
    deform_vertex(pc.first_record, pc.record_count, p, n, q, m);
    positions[v] = q.x;
    positions[v + 1u] = q.y;
    positions[v + 2u] = q.z;
    if (pc.has_normals != 0u) {
        normals[v] = m.x;
        normals[v + 1u] = m.y;
        normals[v + 2u] = m.z;
    }
}
#endif

#endif
