//! The Rust #[repr(C)] structs of `kernel::gpu_scene::layout` and `kernel::zbuffer::layout` and
//! their GLSL twins in `shaders/common/gpu_scene.glsl` and `shaders/zbuffer/zbuffer.glsl` agree on every field offset: the GPU reads one of each,
//! written from Rust with a distinct word in every 32-bit slot, and writes the fields back in
//! declaration order. Padding is skipped on purpose: only named fields are compared.

use imsynth_kernel::bvh::BvhNode;
use imsynth_kernel::deform::gpu::GpuRecord;
use imsynth_kernel::gpu_scene::layout::{GpuLight, GpuMaterial, SceneParams, TriInfo};
use imsynth_kernel::raytrace::layout::{Hit, Ray, RtMaterial, RtTriangle, TraceParams};
use imsynth_kernel::zbuffer::layout::{SetupTri, SubTri};
use imsynth_tests::{assert_no_validation_messages, gpu_context};
use imsynth_vk::{Batch, Buffer, ComputePipeline, MemoryLocation};

/// A value whose every 32-bit word is distinct: word i holds `base + i`.
fn numbered<T: bytemuck::Pod>(base: u32) -> T {
    let words: Vec<u32> = (0..std::mem::size_of::<T>() as u32 / 4)
        .map(|i| base + i)
        .collect();
    bytemuck::pod_read_unaligned(bytemuck::cast_slice(&words))
}

fn words_of<T: bytemuck::Pod>(v: &T) -> Vec<u32> {
    bytemuck::cast_slice(bytemuck::bytes_of(v)).to_vec()
}

#[test]
fn shared_structs_have_the_same_layout_in_glsl() {
    let ctx = gpu_context();
    let frame: SceneParams = numbered(1000);
    let tri: TriInfo = numbered(2000);
    let material: GpuMaterial = numbered(3000);
    let light: GpuLight = numbered(4000);
    let sub: SubTri = numbered(5000);
    let setup: SetupTri = numbered(6000);
    let node: BvhNode = numbered(7000);
    let rt_tri: RtTriangle = numbered(8000);
    let rt_material: RtMaterial = numbered(9000);
    let trace_params: TraceParams = numbered(10_000);
    let ray: Ray = numbered(11_000);
    let hit: Hit = numbered(12_000);
    let record: GpuRecord = numbered(13_000);
    let b = [
        Buffer::from_slice(&ctx, "frames", &[frame]).expect("buffer"),
        Buffer::from_slice(&ctx, "tris", &[tri]).expect("buffer"),
        Buffer::from_slice(&ctx, "materials", &[material]).expect("buffer"),
        Buffer::from_slice(&ctx, "lights", &[light]).expect("buffer"),
        Buffer::from_slice(&ctx, "subs", &[sub]).expect("buffer"),
        Buffer::from_slice(&ctx, "setups", &[setup]).expect("buffer"),
        Buffer::from_slice(&ctx, "nodes", &[node]).expect("buffer"),
        Buffer::from_slice(&ctx, "rt_tris", &[rt_tri]).expect("buffer"),
        Buffer::from_slice(&ctx, "rt_materials", &[rt_material]).expect("buffer"),
        Buffer::from_slice(&ctx, "trace_params", &[trace_params]).expect("buffer"),
        Buffer::from_slice(&ctx, "rays", &[ray]).expect("buffer"),
        Buffer::from_slice(&ctx, "hits", &[hit]).expect("buffer"),
        Buffer::from_slice(&ctx, "records", &[record]).expect("buffer"),
        Buffer::from_slice(&ctx, "data", &[0.0f32]).expect("buffer"),
    ];
    let out = Buffer::new(&ctx, "words", 4096, MemoryLocation::GpuToCpu).expect("buffer");
    let pipeline =
        ComputePipeline::new(&ctx, "test.layout", imsynth_vk::shaders::TEST_LAYOUT, 15, 0)
            .expect("pipeline");
    let mut batch = Batch::new(&ctx, "layout").expect("batch");
    batch
        .dispatch(
            &pipeline,
            &[
                &b[0], &b[1], &b[2], &b[3], &b[4], &b[5], &out, &b[6], &b[7], &b[8], &b[9], &b[10],
                &b[11], &b[12], &b[13],
            ],
            &[],
            [1, 1, 1],
            "test.layout",
        )
        .expect("dispatch");
    batch.submit().expect("submit");

    // Every field in declaration order; the pads are fields in GLSL too, so each struct is
    // compared whole.
    let mut expected = Vec::new();
    expected.extend(words_of(&frame));
    expected.extend(words_of(&tri));
    expected.extend(words_of(&material));
    expected.extend(words_of(&light));
    expected.extend(words_of(&sub));
    expected.extend(words_of(&setup));
    expected.extend(words_of(&node));
    expected.extend(words_of(&rt_tri));
    expected.extend(words_of(&rt_material));
    expected.extend(words_of(&trace_params));
    expected.extend(words_of(&ray));
    expected.extend(words_of(&hit));
    expected.extend(words_of(&record));
    let got: Vec<u32> = out.read(expected.len()).expect("read");
    assert_eq!(got, expected);
    assert_no_validation_messages(&ctx);
}
