//! Inputs over the device's limits are refused with the limit they exceed, before anything is
//! allocated; nothing is clipped silently.

use glam::{DVec3, Vec3};
use imsynth_kernel::scene::ShadingMode;
use imsynth_tests::{
    assert_no_validation_messages, gpu_context, perspective_camera, scene_with, triangle_soup,
};
use imsynth_vk::zbuffer::ZBuffer;
use imsynth_vk::VkError;

#[test]
fn image_larger_than_the_device_allows_is_a_limit_error() {
    let ctx = gpu_context();
    let side = 16384;
    let cam = perspective_camera(
        DVec3::new(0.0, 0.0, 3.0),
        DVec3::ZERO,
        60.0,
        side,
        side,
        0.1,
        10.0,
    );
    let tri = triangle_soup(&[[
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ]]);
    let scene = scene_with(cam, side, side, vec![(tri, ShadingMode::Flat)]);
    let err = ZBuffer::new(&ctx)
        .expect("pipelines")
        .render(&scene)
        .expect_err("16384^2 exceeds lavapipe's 128 MiB binding range");
    match &err {
        VkError::Limit {
            value,
            limit,
            limit_name,
            ..
        } => {
            assert!(value > limit, "{err}");
            assert_eq!(*limit, ctx.info().max_storage_buffer_range);
            assert_eq!(*limit_name, "maxStorageBufferRange");
        }
        other => panic!("expected a limit error, got {other}"),
    }
    assert!(err.to_string().contains("visibility buffer"), "{err}");
    assert_no_validation_messages(&ctx);
}
