#version 460
// Vertex stage of the compute z-buffer (DESIGN §3.1): object-space positions to clip space.
// CPU twin: imsynth_kernel::zbuffer::vertex::transform_vertices.
#include "transform.glsl"

layout(local_size_x = 64) in;

// Positions as packed xyz floats (no vec3 padding): 3 floats per vertex.
layout(std430, binding = 0) readonly buffer Positions { float positions[]; };
layout(std430, binding = 1) writeonly buffer Clip { vec4 clip[]; };

layout(push_constant) uniform Push {
    mat4 model_view_projection;
    uint vertex_count;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.vertex_count) {
        return;
    }
    vec4 p = vec4(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2], 1.0);
    clip[i] = mat_mul(pc.model_view_projection, p);
}
