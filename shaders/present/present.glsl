// The viewer's picture (imsynth view, docs/viewer.md): one channel of a rendered image (the
// renderers' output buffers, vk/src/output.rs) as 8-bit texels for the swapchain, recorded by
// imsynth_vk::present::ChannelPass. The push block is ChannelPush there.

layout(push_constant) uniform Push {
    uint width;
    uint height;
    // CHANNEL_* below (imsynth_kernel::framebuffer::Channel).
    uint channel;
    // 1: the swapchain is BGRA (B in the low byte), 0: RGBA.
    uint bgra;
    // imsynth_kernel::framebuffer::ID_SPREAD.
    uint id_spread;
} pc;

const uint CHANNEL_COLOUR = 0u;
const uint CHANNEL_DEPTH = 1u;
const uint CHANNEL_NORMAL = 2u;
const uint CHANNEL_ID = 3u;
const uint CHANNEL_PRIM = 4u;

// Order-preserving keys of f32 bits b (as shaders/image/minmax.comp): b | 2^31 for b >= 0,
// ~b for negatives; the depth range holds [min key, ~max key], both reduced by atomicMin from
// words filled with ones.
uint depth_key(float f) {
    uint b = floatBitsToUint(f);
    return (b & 0x80000000u) != 0u ? ~b : b | 0x80000000u;
}

float depth_unkey(uint k) {
    return uintBitsToFloat((k & 0x80000000u) != 0u ? k & 0x7FFFFFFFu : ~k);
}

bool finite(float f) {
    return !isnan(f) && !isinf(f);
}
