#version 460
// Placement of a deformed object's vertices (DESIGN §5), after the deformation stage in the
// z-buffer's batch: one invocation per vertex moves the deformed object-space position and
// normal in the scene's arrays to world space in place (position through the model matrix,
// normal through its inverse transpose, normalized), and records the first vertex whose
// deformed position is not finite or whose placed position lies outside +-max_coordinate. CPU twin: imsynth_kernel::place::place_vertices.
#include "place.glsl"

layout(std430, binding = 1) buffer Positions { float positions[]; };
layout(std430, binding = 2) buffer Normals { float normals[]; };
// One slot per object: the smallest non-finite (or out of range) vertex index, u32::MAX when
// none.
layout(std430, binding = 3) buffer NonFinite { uint non_finite[]; };

void main() {
    uint i = invocation();
    PlaceObject o = objects[pc.object];
    if (i >= o.vertex_count) {
        return;
    }
    uint v = 3u * (o.first_vertex + i);
    vec3 p = vec3(positions[v], positions[v + 1u], positions[v + 2u]);
    vec3 n = vec3(normals[v], normals[v + 1u], normals[v + 2u]);
    vec4 q = mat_mul(o.model, vec4(p, 1.0));
    // NaN fails the comparison, so a placed NaN is flagged too.
    bool placed = all(lessThanEqual(abs(q.xyz), vec3(pc.max_coordinate)));
    if (any(isnan(p)) || any(isinf(p)) || !placed) {
        atomicMin(non_finite[pc.object], i);
    }
    vec4 m = mat_mul(o.normal, vec4(n, 0.0));
    vec3 u = unit(m.xyz);
    positions[v] = q.x;
    positions[v + 1u] = q.y;
    positions[v + 2u] = q.z;
    normals[v] = u.x;
    normals[v + 1u] = u.y;
    normals[v + 2u] = u.z;
}
