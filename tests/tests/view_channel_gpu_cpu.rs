//! The viewer's channel conversion on the GPU (`shaders/present/`,
//! `imsynth_vk::present::ChannelPass`) against its f32 CPU twin
//! `imsynth_scene::view::channel::channel_rgba8`, on the default scene rendered by both
//! renderers and read back: ids exactly, the other channels within one 8-bit step (the shader's
//! `pow` and rounding are not bit-identical to Rust's), in both texel orders.

use imsynth_kernel::framebuffer::Channel;
use imsynth_scene::format::{default_scene, Overrides};
use imsynth_scene::render::{Renderer, Renderers};
use imsynth_scene::view::channel::channel_rgba8;
use imsynth_tests::{assert_no_validation_messages, gpu_context, gpu_context_with};
use imsynth_vk::present::{ChannelPass, TexelOrder};
use imsynth_vk::{Batch, Buffer, Context, MemoryLocation, Validation};

#[test]
fn gpu_channels_equal_their_cpu_twin() {
    check(&gpu_context(), 61, 43);
}

#[test]
fn present_kernels_are_clean_under_gpu_assisted_validation() {
    // depth_range.comp and channel.comp with every buffer access bounds-checked.
    check(&gpu_context_with(Validation::GpuAssisted), 16, 12);
}

/// Every channel of the default scene at `width x height`, by both renderers, in both texel
/// orders: the GPU conversion against its CPU twin.
fn check(ctx: &Context, width: u32, height: u32) {
    let overrides = Overrides {
        width: Some(width),
        height: Some(height),
        ..Overrides::default()
    };
    let scene = default_scene(&overrides).unwrap().scene;
    let renderers = Renderers::new(Some(ctx));
    let pass = ChannelPass::new(ctx).unwrap();
    let range = Buffer::new(ctx, "test.depth_range", 8, MemoryLocation::GpuOnly).unwrap();
    let n = u64::from(width * height);
    let texels = Buffer::new(ctx, "test.texels", 4 * n, MemoryLocation::GpuToCpu).unwrap();
    for renderer in [Renderer::Zbuffer, Renderer::Raytrace] {
        let image = renderers
            .render_to_device(&scene, renderer, &Default::default())
            .unwrap();
        let framebuffer = image.read().unwrap();
        assert!(framebuffer.id.contains(&0) && framebuffer.id.iter().any(|&i| i > 0));
        for channel in Channel::ALL {
            let want = channel_rgba8(&framebuffer, channel);
            for order in [TexelOrder::Rgba, TexelOrder::Bgra] {
                let mut batch = Batch::new(ctx, "test.channel").unwrap();
                pass.record(&mut batch, &image, channel, order, &range, &texels)
                    .unwrap();
                batch.submit().unwrap();
                let mut got: Vec<u8> = texels.read(n as usize * 4).unwrap();
                if order == TexelOrder::Bgra {
                    got.chunks_exact_mut(4).for_each(|t| t.swap(0, 2));
                }
                let exact = matches!(channel, Channel::Id | Channel::Prim);
                let worst = got
                    .iter()
                    .zip(&want)
                    .map(|(g, w)| g.abs_diff(*w))
                    .max()
                    .unwrap();
                let what = format!("{renderer:?} {} {order:?}", channel.name());
                assert!(worst <= u8::from(!exact), "{what}: off by {worst}");
                // Mostly exact: only rounding ties may differ.
                let off = got.iter().zip(&want).filter(|(g, w)| g != w).count();
                assert!(off * 100 <= want.len(), "{what}: {off} bytes differ");
            }
        }
    }
    assert_no_validation_messages(ctx);
}
