#version 460
// Whitted ray tracing, one invocation per pixel (DESIGN §4; course VIII.4.4, IX.7.2): the
// primary ray through the pixel centre, one shadow ray per contributing light, mirror
// reflection and Snell refraction weighted by the exact Fresnel reflectance, followed with an
// explicit depth-first stack. The rules and the combination formula are documented in the CPU
// twin: imsynth_kernel::raytrace::whitted (same names, same operations in the same order).
#include "gpu_scene.glsl"
#include "transform.glsl"
#define RT_NODES_BINDING 2
#define RT_TRIS_BINDING 3
#include "raytrace.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 0) readonly buffer Scene { SceneParams scene; };
layout(std430, binding = 1) readonly buffer Params { TraceParams params; };
layout(std430, binding = 4) readonly buffer Positions { float positions[]; };
layout(std430, binding = 5) readonly buffer Normals { float normals[]; };
layout(std430, binding = 6) readonly buffer Uvs { float uvs[]; };
layout(std430, binding = 7) readonly buffer Indices { uint indices[]; };
layout(std430, binding = 8) readonly buffer Tris { TriInfo tris[]; };
layout(std430, binding = 9) readonly buffer Materials { GpuMaterial materials[]; };
layout(std430, binding = 10) readonly buffer RtMaterials { RtMaterial rt_materials[]; };
layout(std430, binding = 11) readonly buffer Lights { GpuLight lights[]; };
layout(std430, binding = 12) readonly buffer Texels { vec4 texels[]; };
layout(std430, binding = 13) writeonly buffer OutColor { vec4 out_color[]; };
layout(std430, binding = 14) writeonly buffer OutNormalDepth { vec4 out_normal_depth[]; };
layout(std430, binding = 15) writeonly buffer OutIds { uvec2 out_ids[]; };

#include "shade.glsl"

const uint MAX_TRACE_DEPTH = 8u;
const uint RAY_STACK = MAX_TRACE_DEPTH + 1u;

// Narrows (t_min, t_max] to a + t b >= 0 (a and b affine in the pixel index).
void clip_to_plane(vec4 pa, vec4 pb, float x, float y, inout float t_min, inout float t_max) {
    precise float a = (pa.x + x * pa.y) + y * pa.z;
    precise float b = (pb.x + x * pb.y) + y * pb.z;
    precise float t = -a / b;
    if (b > 0.0) {
        t_min = max(t_min, t);
    } else if (b < 0.0) {
        t_max = min(t_max, t);
    } else if (a < 0.0) {
        t_min = FLT_MAX;
        t_max = -FLT_MAX;
    }
}

// The primary ray through the centre of pixel (x, y), affine in the pixel index, clipped to the
// near and far planes (coefficients computed in f64 on the CPU: whitted::primary_rays).
Ray camera_ray(uint x, uint y) {
    float fx = float(x);
    float fy = float(y);
    precise vec3 o = (params.ray_origin.xyz + params.origin_dx.xyz * fx) + params.origin_dy.xyz * fy;
    precise vec3 d = (params.ray_dir.xyz + params.dir_dx.xyz * fx) + params.dir_dy.xyz * fy;
    float t_min = -FLT_MAX;
    float t_max = infinity();
    clip_to_plane(params.near_a, params.near_b, fx, fy, t_min, t_max);
    clip_to_plane(params.far_a, params.far_b, fx, fy, t_min, t_max);
    return Ray(o, t_min, d, t_max);
}

vec3 offset_ray(vec3 p, vec3 n) {
    const float ORIGIN = 1.0 / 32.0;
    const float FLOAT_SCALE = 1.0 / 65536.0;
    const float INT_SCALE = 256.0;
    precise vec3 scaled = INT_SCALE * n;
    ivec3 of_i = ivec3(scaled);
    ivec3 bits = floatBitsToInt(p);
    vec3 p_i = intBitsToFloat(ivec3(
        bits.x + (p.x < 0.0 ? -of_i.x : of_i.x),
        bits.y + (p.y < 0.0 ? -of_i.y : of_i.y),
        bits.z + (p.z < 0.0 ? -of_i.z : of_i.z)));
    precise vec3 q = p + FLOAT_SCALE * n;
    return vec3(abs(p.x) < ORIGIN ? q.x : p_i.x, abs(p.y) < ORIGIN ? q.y : p_i.y, abs(p.z) < ORIGIN ? q.z : p_i.z);
}

Ray spawn_ray(vec3 p, vec3 face, vec3 dir, float t_max) {
    vec3 side = dot(face, dir) >= 0.0 ? face : -face;
    return Ray(offset_ray(p, side), 0.0, dir, t_max);
}

Ray shadow_ray(vec3 p, vec3 face, GpuLight light) {
    if (light.kind == LIGHT_DIRECTIONAL) {
        return spawn_ray(p, face, -light.direction.xyz, infinity());
    }
    precise vec3 to_light = light.position.xyz - p;
    vec3 side = dot(face, to_light) >= 0.0 ? face : -face;
    vec3 o = offset_ray(p, side);
    precise vec3 d = light.position.xyz - o;
    return Ray(o, 0.0, d, 1.0);
}

// A light reaches a hit point where its shadow ray is clear.
bool light_reaches(GpuLight light, vec3 p, vec3 face) {
    return params.shadows == 0u || !occluded(shadow_ray(p, face, light));
}

// Exact unpolarised Fresnel reflectance; refracted direction in `refracted` unless total
// internal reflection (then the reflectance is 1 and the result false).
bool fresnel_refract(vec3 d, vec3 n, float eta, out float fr, out vec3 refracted) {
    refracted = vec3(0.0);
    float cos_i = -dot(d, n);
    precise float sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) {
        fr = 1.0;
        return false;
    }
    float cos_t = sqrt(1.0 - sin2_t);
    precise float rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    precise float rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    precise float f = 0.5 * (rs * rs + rp * rp);
    fr = f;
    refracted = d * eta + n * (eta * cos_i - cos_t);
    return true;
}

void main() {
    uvec2 pix = gl_GlobalInvocationID.xy;
    if (pix.x >= scene.width || pix.y >= scene.height) {
        return;
    }
    uint i = pix.y * scene.width + pix.x;
    Ray ray0 = camera_ray(pix.x, pix.y);
    Hit hit0 = closest_hit(ray0, scene.cull_backfaces != 0u);
    if (hit0.tri == NO_HIT) {
        out_color[i] = scene.background;
        out_normal_depth[i] = vec4(0.0, 0.0, 0.0, infinity());
        out_ids[i] = uvec2(0u);
        return;
    }
    vec3 background = scene.background.xyz;
    Ray stack_ray[RAY_STACK];
    vec3 stack_weight[RAY_STACK];
    uint stack_depth[RAY_STACK];
    stack_ray[0] = ray0;
    stack_weight[0] = vec3(1.0);
    stack_depth[0] = 0u;
    uint sp = 1u;
    vec3 color = vec3(0.0);
    bool primary = true;
    vec4 normal_depth = vec4(0.0);
    uvec2 ids = uvec2(0u);
    while (sp > 0u) {
        sp -= 1u;
        Ray ray = stack_ray[sp];
        vec3 weight = stack_weight[sp];
        uint depth = stack_depth[sp];
        vec3 d = normalize_or_zero(ray.dir);
        Hit hit = primary ? hit0 : closest_hit(ray, false);
        if (hit.tri == NO_HIT) {
            color += weight * background;
            continue;
        }
        Shaded s = shade_surface(hit.tri, vec3(1.0 - hit.u - hit.v, hit.u, hit.v), primary, d);
        if (primary) {
            vec4 view_p = mat_mul(scene.view, vec4(s.p, 1.0));
            normal_depth = vec4(s.normal, -view_p.z);
            ids = uvec2(tris[hit.tri].object + 1u, hit.tri + 1u);
            primary = false;
        }
        RtMaterial m = rt_materials[tris[hit.tri].material];
        float kr = m.reflectivity;
        float kt = m.transparency;
        precise float local_w = (1.0 - kr) - kt;
        color += weight * (s.color * local_w);
        if (depth >= params.max_depth || (kr <= 0.0 && kt <= 0.0)) {
            continue;
        }
        vec3 n = dot(d, s.normal) < 0.0 ? s.normal : (dot(d, s.face) < 0.0 ? s.face : -s.face);
        float cos_i = -dot(d, n);
        vec3 reflected = d + n * (2.0 * cos_i);
        float fr = 0.0;
        if (kt > 0.0) {
            float eta = dot(d, s.face) < 0.0 ? 1.0 / m.ior : m.ior;
            vec3 refracted;
            bool through = fresnel_refract(d, n, eta, fr, refracted);
            if (through) {
                vec3 w = weight * (kt * (1.0 - fr));
                if (w != vec3(0.0)) {
                    stack_ray[sp] = spawn_ray(s.p, s.face, refracted, infinity());
                    stack_weight[sp] = w;
                    stack_depth[sp] = depth + 1u;
                    sp += 1u;
                }
            }
        }
        vec3 w = weight * (kr + kt * fr);
        if (w != vec3(0.0)) {
            stack_ray[sp] = spawn_ray(s.p, s.face, reflected, infinity());
            stack_weight[sp] = w;
            stack_depth[sp] = depth + 1u;
            sp += 1u;
        }
    }
    out_color[i] = vec4(color, 1.0);
    out_normal_depth[i] = normal_depth;
    out_ids[i] = ids;
}
