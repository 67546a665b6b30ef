//! The vertex stage on the GPU equals its CPU twin bit for bit, with validation clean.

use imsynth_kernel::zbuffer::vertex::{transform_vertices, Mat4Columns};
use imsynth_tests::{assert_no_validation_messages, gpu_context, gpu_context_with};
use imsynth_vk::zbuffer::vertex::VertexStage;
use imsynth_vk::Validation;

fn sample_matrix() -> Mat4Columns {
    [
        [1.2, 0.1, -0.3, 0.05],
        [-0.2, 0.9, 0.4, -0.01],
        [0.3, -0.5, 1.1, 0.7],
        [0.25, -1.5, 3.0, 1.3],
    ]
}

fn sample_positions(n: usize) -> Vec<f32> {
    // A deterministic spread of values with many mantissa bits set.
    (0..3 * n)
        .map(|i| ((i as f32) * 0.618_034).sin() * 7.3 + (i % 7) as f32 * 0.001)
        .collect()
}

fn check(validation: Validation, n: usize) {
    let ctx = gpu_context_with(validation);
    let stage = VertexStage::new(&ctx).expect("pipeline");
    let positions = sample_positions(n);
    let gpu = stage
        .run(&ctx, &sample_matrix(), &positions)
        .expect("GPU vertex stage");
    let cpu = transform_vertices(&sample_matrix(), &positions);
    assert_eq!(gpu.len(), n);
    for (i, (g, c)) in gpu.iter().zip(&cpu).enumerate() {
        assert_eq!(
            g.map(f32::to_bits),
            c.map(f32::to_bits),
            "vertex {i}: gpu {g:?} cpu {c:?}"
        );
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn vertex_stage_gpu_equals_cpu_bit_for_bit() {
    check(Validation::Standard, 1000);
}

#[test]
fn vertex_stage_is_clean_under_sync_validation() {
    check(Validation::Sync, 257);
}

#[test]
fn vertex_stage_is_clean_under_gpu_assisted_validation() {
    check(Validation::GpuAssisted, 65);
}

#[test]
fn context_reports_device_and_driver() {
    let ctx = gpu_context();
    let info = ctx.info();
    assert!(!info.name.is_empty() && !info.driver.is_empty(), "{info}");
    assert!(info.buffer_int64_atomics);
    assert!(
        info.max_storage_buffer_range >= 1 << 27,
        "{}",
        info.max_storage_buffer_range
    );
    assert_no_validation_messages(&ctx);
}

#[test]
fn validation_messages_are_counted() {
    use ash::vk;
    let ctx = gpu_context();
    // A buffer of size 0 violates VUID-VkBufferCreateInfo-size-00912.
    let info = vk::BufferCreateInfo::default()
        .size(0)
        .usage(vk::BufferUsageFlags::STORAGE_BUFFER);
    // SAFETY: deliberately invalid create info; the layer reports it and the buffer (if any) is
    // destroyed right away.
    unsafe {
        if let Ok(b) = ctx.device().create_buffer(&info, None) {
            ctx.device().destroy_buffer(b, None);
        }
    }
    assert!(
        ctx.validation().errors() >= 1,
        "the messenger must count the invalid call"
    );
    assert!(ctx
        .validation()
        .first_message()
        .unwrap_or_default()
        .contains("size"));
}
