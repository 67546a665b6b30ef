#version 460
// Deformation stage (course chapter V, thesis 2.4, DESIGN §5): one invocation per vertex applies
// every record of a stack, in order, to the position and accumulates the Jacobian for Barr's
// normal normalize(det(J) J^-T n); positions and normals are deformed in place.
// CPU twin: imsynth_kernel::deform::gpu::deform_vertices (and deform_vertex).
#include "deform.glsl"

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
