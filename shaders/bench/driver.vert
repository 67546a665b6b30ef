#version 460
// Benchmark only: the device's own rasterizer draws the same world-space triangles as the
// compute z-buffer (imsynth profile zbuffer), with the same view-projection.
layout(location = 0) in vec3 position;
layout(push_constant) uniform Push { mat4 view_proj; } pc;

void main() {
    gl_Position = pc.view_proj * vec4(position, 1.0);
}
