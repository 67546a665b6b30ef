// Local illumination and texturing. CPU twin: imsynth_kernel::shade (illuminate,
// sample_bilinear) and imsynth_kernel::zbuffer::resolve (view_vector).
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

#endif
