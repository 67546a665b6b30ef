#version 460
// Deformation stage (course chapter V, thesis 2.4, DESIGN §5), variant for cylindrical FFD grids only: one
// invocation per vertex applies every record of a stack in order and deforms positions and
// normals in place. The kernel is shaders/deform/deform.glsl's main(); CPU twin:
// imsynth_kernel::deform::gpu::deform_vertices.
#define DEFORM_KINDS DEFORM_GROUP_CYLINDRICAL
#define DEFORM_APPLY
#include "deform.glsl"
