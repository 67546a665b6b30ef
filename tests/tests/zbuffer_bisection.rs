//! Stage bisection (`imsynth render --gpu-from STAGE`): the CPU reference runs the z-buffer's
//! stages before STAGE and the GPU kernels the rest. Every split point must give the same
//! visibility buffer as the all-GPU and the all-CPU runs, and the same image within the
//! shading tolerance, on the near-clip reference scene (triangles clipped against the near
//! plane) and the deep-stack scene (the tile pass's culling).

use std::path::Path;

use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::scene::Scene;
use imsynth_kernel::zbuffer::{cpu_before, render_stages, Stage};
use imsynth_scene::format::{load_scene, Overrides};
use imsynth_tests::{
    assert_framebuffers_match, assert_no_validation_messages, deep_stack_scene, gpu_context,
};
use imsynth_vk::zbuffer::ZBuffer;
use imsynth_vk::SceneBuffers;

fn every_split_point_agrees(scene: &Scene) {
    let ctx = gpu_context();
    let zb = ZBuffer::new(&ctx).expect("pipelines").keep_visibility(true);
    let cpu = render_stages(scene).expect("CPU render");
    let prepared = prepare(scene).expect("prepare");
    let all_gpu = zb.render(scene).expect("GPU render");
    assert_eq!(all_gpu.visibility.as_deref(), Some(cpu.vis.as_slice()));
    assert!(
        cpu.vis.iter().any(|&v| v != u64::MAX),
        "the scene covers pixels"
    );
    for start in Stage::ALL {
        let handoff = cpu_before(&prepared, start);
        let mut buffers = SceneBuffers::upload(&ctx, &prepared).expect("upload");
        let split = zb
            .render_from(&mut buffers, start, &handoff)
            .unwrap_or_else(|e| panic!("GPU from {}: {e}", start.name()));
        let vis = split.visibility.as_ref().expect("kept");
        let differ = vis.iter().zip(&cpu.vis).filter(|(a, b)| a != b).count();
        assert_eq!(
            differ,
            0,
            "GPU from {}: visibility differs from the CPU's on {differ} pixels",
            start.name()
        );
        assert_eq!(
            split.framebuffer.prim,
            all_gpu.framebuffer.prim,
            "{}",
            start.name()
        );
        assert_framebuffers_match(&split.framebuffer, &cpu.framebuffer);
        // The dispatches of the stages the CPU ran are not recorded.
        let ran = |label: &str| split.timings.iter().any(|t| t.label.starts_with(label));
        for stage in Stage::ALL {
            let label = format!("zbuffer.{}", stage.name());
            assert_eq!(
                ran(&label),
                stage >= start,
                "{label} when starting at {}",
                start.name()
            );
        }
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn every_split_point_agrees_on_the_near_clip_scene() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/near_clip.toml");
    let loaded = load_scene(&path, &Overrides::default()).expect("scene");
    every_split_point_agrees(&loaded.scene);
}

#[test]
fn every_split_point_agrees_on_the_deep_stack_scene() {
    every_split_point_agrees(&deep_stack_scene());
}

#[test]
fn a_split_without_the_cpu_outputs_it_needs_is_refused() {
    let ctx = gpu_context();
    let zb = ZBuffer::new(&ctx).expect("pipelines");
    let prepared = prepare(&deep_stack_scene()).expect("prepare");
    let mut buffers = SceneBuffers::upload(&ctx, &prepared).expect("upload");
    for start in [Stage::Clip, Stage::Raster, Stage::Resolve] {
        let e = zb
            .render_from(&mut buffers, start, &cpu_before(&prepared, Stage::Vertex))
            .expect_err("no handoff");
        assert!(e.to_string().contains(start.name()), "{e}");
    }
    assert_no_validation_messages(&ctx);
}
