// Local illumination, texturing and shade_surface, the one shading function of both renderers
// (course IX: flat, Gouraud, Phong). CPU twin: imsynth_kernel::shade (same names, same
// operations in the same order).
//
// The including shader declares the scene's bindings under these names: `scene`
// (SceneParams), `positions[]`, `normals[]`, `uvs[]` (floats), `indices[]`, `tris[]`,
// `materials[]`, `lights[]`, `texels[]` (vec4), and defines
//     bool light_reaches(GpuLight light, vec3 p, vec3 face);
// (the z-buffer: always true; the ray tracer: its shadow ray from the hit point p is clear).
#ifndef IMSYNTH_SHADE_GLSL
#define IMSYNTH_SHADE_GLSL

#include "gpu_scene.glsl"

struct Lighting {
    vec3 diffuse;
    vec3 specular;
};

vec3 normalize_or_zero(vec3 v) {
    float len = length(v);
    return len > 0.0 ? v * (1.0 / len) : vec3(0.0);
}

vec3 view_vector(vec4 eye, vec3 p) {
    return eye.w == 0.0 ? eye.xyz : normalize_or_zero(eye.xyz - p);
}

// The ambient term Ka Ia of the course's model (IX.4).
Lighting ambient_term(GpuMaterial m, vec3 ambient) {
    Lighting out_l;
    out_l.diffuse = ambient * m.ka;
    out_l.specular = vec3(0.0);
    return out_l;
}

// One light's term att Ip (Kd max(0, N.L) + Ks max(0, R.V)^n) (IX.5-IX.6), R = 2 (N.L) N - L;
// point and spot lights attenuate by min(1, 1 / (c + l d + q d^2)), spot lights by
// cos(a)^exponent inside the cone and 0 outside it.
Lighting light_term(GpuLight light, GpuMaterial m, vec3 p, vec3 n, vec3 v) {
    Lighting out_l;
    out_l.diffuse = vec3(0.0);
    out_l.specular = vec3(0.0);
    vec3 l = -light.direction.xyz;
    float att = 1.0;
    bool lit = true;
    if (light.kind != LIGHT_DIRECTIONAL) {
        vec3 d = light.position.xyz - p;
        float dist = length(d);
        vec4 a = light.attenuation_cutoff;
        lit = dist > 0.0;
        l = d / dist;
        att = min(1.0 / (a.x + a.y * dist + a.z * dist * dist), 1.0);
    }
    if (lit && light.kind == LIGHT_SPOT) {
        float cos_a = dot(-l, light.direction.xyz);
        lit = cos_a >= light.attenuation_cutoff.w;
        att *= pow(max(cos_a, 0.0), light.exponent);
    }
    float n_dot_l = dot(n, l);
    if (lit && n_dot_l > 0.0 && !isinf(att) && !isnan(att)) {
        vec3 ip = light.color.xyz * att;
        out_l.diffuse = ip * (m.kd * n_dot_l);
        vec3 r = n * (2.0 * n_dot_l) - l;
        float r_dot_v = max(dot(r, v), 0.0);
        out_l.specular = ip * (m.ks * pow(r_dot_v, m.shininess));
    }
    return out_l;
}

// Bilinear lookup with repeat; texel (i, j) is centred at ((i + 0.5) / w, (j + 0.5) / h).
// Expects `texels[]` (vec4) declared by the including shader.
vec3 sample_bilinear(uint offset, uint width, uint height, float u, float v) {
    float x = u * float(width) - 0.5;
    float y = v * float(height) - 0.5;
    float x0 = floor(x);
    float y0 = floor(y);
    float fx = x - x0;
    float fy = y - y0;
    int w = int(width);
    int h = int(height);
    uint i0 = uint(((int(x0) % w) + w) % w);
    uint i1 = uint(((int(x0 + 1.0) % w) + w) % w);
    uint j0 = uint(((int(y0) % h) + h) % h);
    uint j1 = uint(((int(y0 + 1.0) % h) + h) % h);
    vec3 top = texels[offset + j0 * width + i0].xyz * (1.0 - fx) + texels[offset + j0 * width + i1].xyz * fx;
    vec3 bottom = texels[offset + j1 * width + i0].xyz * (1.0 - fx) + texels[offset + j1 * width + i1].xyz * fx;
    return top * (1.0 - fy) + bottom * fy;
}

bool light_reaches(GpuLight light, vec3 p, vec3 face);

vec3 position_at(uint i) { return vec3(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]); }
vec3 normal_at(uint i) { return vec3(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]); }
vec2 uv_at(uint i) { return vec2(uvs[2 * i], uvs[2 * i + 1]); }

// The unit view vector at q: towards the eye (the z-buffer and primary rays) or -d for a
// secondary ray travelling along d.
vec3 view_at(bool from_eye, vec3 d, vec3 q) {
    return from_eye ? view_vector(scene.eye, q) : -d;
}

bool is_zero(Lighting l) {
    return all(equal(l.diffuse, vec3(0.0))) && all(equal(l.specular, vec3(0.0)));
}

void add(inout Lighting a, Lighting c) {
    a.diffuse += c.diffuse;
    a.specular += c.specular;
}

// The ambient term and every light that reaches p, at q with normal n. The bound is read
// before the loop: GPU-assisted validation instruments buffer reads in a loop condition into
// a CFG that Mesa 22.3's SPIR-V parser rejects ("Invalid back or cross-edge in the CFG").
Lighting lit_at(GpuMaterial m, vec3 q, vec3 n, vec3 v, vec3 p, vec3 face) {
    Lighting acc = ambient_term(m, scene.ambient.xyz);
    uint light_count = scene.light_count;
    for (uint k = 0u; k < light_count; ++k) {
        Lighting c = light_term(lights[k], m, q, n, v);
        if (!is_zero(c) && light_reaches(lights[k], p, face)) {
            add(acc, c);
        }
    }
    return acc;
}

struct Shaded {
    vec3 p;      // the point
    vec3 normal; // shading normal, turned towards the viewer
    vec3 face;   // the triangle's unit geometric normal, as stored
    vec3 color;  // base * diffuse + specular
};

// Shades triangle `tri` at barycentrics b: flat (face normal, lit at the centroid), Gouraud
// (vertices lit, lighting interpolated) or Phong (normal interpolated, lit at the point).
Shaded shade_surface(uint tri, vec3 b, bool from_eye, vec3 d) {
    uvec3 idx = uvec3(indices[3 * tri], indices[3 * tri + 1], indices[3 * tri + 2]);
    vec3 pos0 = position_at(idx.x), pos1 = position_at(idx.y), pos2 = position_at(idx.z);
    vec3 n0 = normal_at(idx.x), n1 = normal_at(idx.y), n2 = normal_at(idx.z);
    TriInfo info = tris[tri];
    GpuMaterial material = materials[info.material];
    vec3 p = pos0 * b.x + pos1 * b.y + pos2 * b.z;
    vec3 face = info.face_normal.xyz;
    float s = dot(face, view_at(from_eye, d, p)) < 0.0 ? -1.0 : 1.0;
    vec3 smooth_n = normalize_or_zero(n0 * b.x + n1 * b.y + n2 * b.z);
    smooth_n = (smooth_n == vec3(0.0) ? face : smooth_n) * s;
    Lighting lit;
    vec3 normal;
    if (info.shading == 0u) {
        vec3 face_mid = (pos0 + pos1 + pos2) * (1.0 / 3.0);
        normal = face * s;
        lit = lit_at(material, face_mid, normal, view_at(from_eye, d, face_mid), p, face);
    } else if (info.shading == 1u) {
        vec3 vn0 = (n0 == vec3(0.0) ? face : n0) * s;
        vec3 vn1 = (n1 == vec3(0.0) ? face : n1) * s;
        vec3 vn2 = (n2 == vec3(0.0) ? face : n2) * s;
        Lighting l0 = ambient_term(material, scene.ambient.xyz);
        Lighting l1 = l0;
        Lighting l2 = l0;
        uint light_count = scene.light_count;
        for (uint k = 0u; k < light_count; ++k) {
            Lighting c0 = light_term(lights[k], material, pos0, vn0, view_at(from_eye, d, pos0));
            Lighting c1 = light_term(lights[k], material, pos1, vn1, view_at(from_eye, d, pos1));
            Lighting c2 = light_term(lights[k], material, pos2, vn2, view_at(from_eye, d, pos2));
            if (!(is_zero(c0) && is_zero(c1) && is_zero(c2)) && light_reaches(lights[k], p, face)) {
                add(l0, c0);
                add(l1, c1);
                add(l2, c2);
            }
        }
        lit.diffuse = l0.diffuse * b.x + l1.diffuse * b.y + l2.diffuse * b.z;
        lit.specular = l0.specular * b.x + l1.specular * b.y + l2.specular * b.z;
        normal = smooth_n;
    } else {
        normal = smooth_n;
        lit = lit_at(material, p, normal, view_at(from_eye, d, p), p, face);
    }
    vec3 base = material.color.xyz;
    if (material.has_texture != 0u) {
        vec2 st = uv_at(idx.x) * b.x + uv_at(idx.y) * b.y + uv_at(idx.z) * b.z;
        base = sample_bilinear(material.tex_offset, material.tex_width, material.tex_height, st.x, st.y);
    }
    Shaded srf;
    srf.p = p;
    srf.normal = normal;
    srf.face = face;
    srf.color = base * lit.diffuse + lit.specular;
    return srf;
}

#endif
