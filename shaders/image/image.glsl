// Shared definitions of the image kernels (course chapter I, DESIGN §10): the push-constant
// block, sample formats, OpenCV's border rule and 8-bit rounding. CPU twins in
// kernel/src/image/ (types.rs for the border and rounding, gpu.rs for the layout).
#ifndef IMSYNTH_IMAGE_GLSL
#define IMSYNTH_IMAGE_GLSL

#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

// Rust twin: imsynth_kernel::image::gpu::ImagePush (32 words, 128 bytes).
struct Push {
    uint width;
    uint height;
    uint channels;
    uint pitch;
    uint src_format;
    uint dst_format;
    uint dst_channels;
    uint mode;
    uint ksize;
    uint border;
    float border_value;
    uint count;
    uint row_width;
    uint p[19];
};

layout(push_constant) uniform PushWords {
    uint words[32];
} push_words;

// The push constants, copied by load_push() at the start of every main().
Push pc;

// Copies the push constants into `pc` through an index the compiler cannot see is 0
// (gl_NumWorkGroups.z - 1: every image dispatch is one layer deep). Lavapipe (Mesa 22.3)
// otherwise "inlines" push-constant words that control branches and loops: it compiles a
// variant of the shader for every new set of values (image size, channel count, op count)
// when the dispatch runs, which for the larger kernels takes tens of seconds on a loaded
// 2-core machine and is charged to the fence wait. Loads at an unknown offset are never
// inlined, so each kernel is compiled once, when its pipeline is created.
void load_push() {
    uint z = gl_NumWorkGroups.z - 1u;
    pc.width = push_words.words[z + 0u];
    pc.height = push_words.words[z + 1u];
    pc.channels = push_words.words[z + 2u];
    pc.pitch = push_words.words[z + 3u];
    pc.src_format = push_words.words[z + 4u];
    pc.dst_format = push_words.words[z + 5u];
    pc.dst_channels = push_words.words[z + 6u];
    pc.mode = push_words.words[z + 7u];
    pc.ksize = push_words.words[z + 8u];
    pc.border = push_words.words[z + 9u];
    pc.border_value = uintBitsToFloat(push_words.words[z + 10u]);
    pc.count = push_words.words[z + 11u];
    pc.row_width = push_words.words[z + 12u];
    for (uint i = 0u; i < 19u; ++i) {
        pc.p[i] = push_words.words[z + 13u + i];
    }
}

// Sample formats (imsynth_kernel::image::gpu::format).
#define FORMAT_U8 0u
#define FORMAT_F32 1u
#define FORMAT_U32 2u

// Border codes (imsynth_kernel::image::Border::code).
#define BORDER_REFLECT101 0u
#define BORDER_REFLECT 1u
#define BORDER_REPLICATE 2u
#define BORDER_CONSTANT 3u

// The invocation index of a 1D job laid out on a 2D grid of workgroups (rows of
// pc.row_width invocations).
uint job_index() {
    return gl_GlobalInvocationID.y * pc.row_width + gl_GlobalInvocationID.x;
}

// Words of one image row: rows hold pc.pitch pixels (a multiple of 4); 8-bit samples are
// packed four to a word, little end first.
uint row_words(uint format, uint channels) {
    return format == FORMAT_U8 ? pc.pitch * channels / 4u : pc.pitch * channels;
}

// OpenCV's borderInterpolate: the index position p of a row of len reads, -1 for the constant.
// Twin: imsynth_kernel::image::Border::index.
int border_index(int p, int len, uint border) {
    if (p >= 0 && p < len) {
        return p;
    }
    if (border == BORDER_CONSTANT) {
        return -1;
    }
    if (border == BORDER_REPLICATE) {
        return p < 0 ? 0 : len - 1;
    }
    if (len == 1) {
        return 0;
    }
    int delta = border == BORDER_REFLECT101 ? 1 : 0;
    while (p < 0 || p >= len) {
        p = p < 0 ? -p - 1 + delta : len - 1 - (p - len) - delta;
    }
    return p;
}

// saturate_cast<uchar>(float): round half to even, clamp, NaN to 0. Twin: types::saturate_u8.
uint saturate_u8(float v) {
    if (isnan(v)) {
        return 0u;
    }
    return uint(clamp(roundEven(v), 0.0, 255.0));
}

uint saturate_u8_int(int v) {
    return uint(clamp(v, 0, 255));
}

// The byte at sample index b of a packed row starting at word `base`.
#define BYTE_AT(buf, base, b) ((buf[(base) + ((b) >> 2)] >> (8u * ((b) & 3u))) & 255u)

#endif
