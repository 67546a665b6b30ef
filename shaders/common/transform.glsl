// Shared matrix helpers. CPU twin: imsynth_kernel::zbuffer::vertex (same operation order).
#ifndef IMSYNTH_TRANSFORM_GLSL
#define IMSYNTH_TRANSFORM_GLSL

// M * p for a column-major matrix, summed column by column left to right:
// ((c0 * x + c1 * y) + c2 * z) + c3 * w, without fused multiply-add.
vec4 mat_mul(mat4 m, vec4 p) {
    precise vec4 r = m[0] * p.x;
    r = r + m[1] * p.y;
    r = r + m[2] * p.z;
    r = r + m[3] * p.w;
    return r;
}

#endif
