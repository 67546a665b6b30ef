//! The benchmark's driver-rasterizer reference runs clean under validation and sees the same
//! triangles as the compute z-buffer on nearly every pixel (the two differ only where their
//! depth interpolation or edge tie-breaking differ).

use glam::DVec3;
use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::mesh::sphere;
use imsynth_kernel::scene::ShadingMode;
use imsynth_tests::{assert_no_validation_messages, gpu_context, perspective_camera, scene_with};
use imsynth_vk::driver_raster::DriverRaster;
use imsynth_vk::zbuffer::ZBuffer;

#[test]
fn driver_rasterizer_agrees_with_compute_prim() {
    let ctx = gpu_context();
    let cam = perspective_camera(
        DVec3::new(0.3, 0.4, 3.0),
        DVec3::ZERO,
        50.0,
        160,
        120,
        0.1,
        50.0,
    );
    let scene = scene_with(
        cam,
        160,
        120,
        vec![(
            sphere(DVec3::ZERO, 1.0, 24, 32).expect("sphere"),
            ShadingMode::Phong,
        )],
    );
    let p = prepare(&scene).expect("prepare");
    let driver = DriverRaster::new(&ctx).expect("pipeline");
    let run = driver
        .run(&p.positions, &p.indices, &p.params.view_proj, 160, 120, 3)
        .expect("draw");
    assert_eq!(run.times_ns.len(), 3);
    assert!(run.times_ns.iter().all(|t| *t > 0.0), "{:?}", run.times_ns);
    let compute = ZBuffer::new(&ctx)
        .expect("zbuffer")
        .render(&scene)
        .expect("render")
        .framebuffer;
    let covered = compute.prim.iter().filter(|&&p| p != 0).count();
    assert!(covered > 5000, "{covered}");
    let same = run
        .prim
        .iter()
        .zip(&compute.prim)
        .filter(|(a, b)| a == b)
        .count();
    let share = same as f64 / run.prim.len() as f64;
    assert!(
        share > 0.99,
        "driver and compute agree on {:.4} of pixels",
        share
    );
    assert_no_validation_messages(&ctx);
}
