#version 460
// Benchmark only: writes the triangle index + 1 (the compute z-buffer's `prim`) with the
// fixed-function depth test keeping the nearest fragment.
layout(location = 0) out uint prim;

void main() {
    prim = uint(gl_PrimitiveID) + 1u;
}
