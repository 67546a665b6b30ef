// Placement of deformed objects (DESIGN §5), shared by vertices.comp and faces.comp. CPU twin:
// imsynth_kernel::place (the same operations in the same order, `precise` so that nothing is
// fused or reordered).
#ifndef IMSYNTH_PLACE_GLSL
#define IMSYNTH_PLACE_GLSL

#include "transform.glsl"

// Matches imsynth_kernel::place::PlaceObject (std430, 144 bytes).
struct PlaceObject {
    mat4 model;
    mat4 normal;
    uint first_vertex;
    uint vertex_count;
    uint first_triangle;
    uint triangle_count;
};

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Objects { PlaceObject objects[]; };

// Matches imsynth_vk::place::PlacePush.
layout(push_constant) uniform Push {
    uint object;
    uint row_width;
    // imsynth_kernel::scene::MAX_COORDINATE: vertices.comp flags a vertex placed beyond it.
    float max_coordinate;
} pc;

// The invocation's index in a 1D or 2D grid of workgroups.
uint invocation() {
    return gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * pc.row_width;
}

// v / |v|, zero for a zero or overflowing vector (twin: place::unit).
vec3 unit(vec3 v) {
    precise float len2 = v.x * v.x + v.y * v.y + v.z * v.z;
    if (len2 > 0.0 && !isinf(len2)) {
        precise float r = 1.0 / sqrt(len2);
        precise vec3 u = v * r;
        return u;
    }
    return vec3(0.0);
}

#endif
