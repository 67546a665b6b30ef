#version 460
// Face normals of a placed deformed object (DESIGN §5), after vertices.comp: one invocation
// per triangle writes the unit normal (b - a) x (c - a) of its placed world positions into its
// TriInfo. CPU twin: imsynth_kernel::place::place_faces.
#include "gpu_scene.glsl"
#include "place.glsl"

layout(std430, binding = 1) readonly buffer Positions { float positions[]; };
layout(std430, binding = 2) readonly buffer Indices { uint indices[]; };
layout(std430, binding = 3) buffer Tris { TriInfo tris[]; };

vec3 vertex(uint i) {
    return vec3(positions[3u * i], positions[3u * i + 1u], positions[3u * i + 2u]);
}

// Twin: place::face_normal.
vec3 face_normal(vec3 a, vec3 b, vec3 c) {
    precise vec3 e = b - a;
    precise vec3 f = c - a;
    precise vec3 n = vec3(e.y * f.z - e.z * f.y, e.z * f.x - e.x * f.z, e.x * f.y - e.y * f.x);
    return unit(n);
}

void main() {
    uint t = invocation();
    PlaceObject o = objects[pc.object];
    if (t >= o.triangle_count) {
        return;
    }
    uint k = 3u * (o.first_triangle + t);
    vec3 n = face_normal(vertex(indices[k]), vertex(indices[k + 1u]), vertex(indices[k + 2u]));
    tris[o.first_triangle + t].face_normal = vec4(n, 0.0);
}
