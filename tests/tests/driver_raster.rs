//! The benchmark's driver-rasterizer reference runs clean under validation, follows the same
//! top-left fill rule as the compute z-buffer (checked against the exact oracle of
//! `imsynth_tests::fill_rule`; Vulkan itself only requires a shared edge's samples to be
//! covered once, lavapipe's rule is top-left in Vulkan's y-down framebuffer, like ours), and
//! sees the same triangles as the compute z-buffer: on every pixel of a mesh whose edges run
//! through pixel centres, and on all but [`MAX_SPHERE_DIFFERENCES`] pixels of a sphere (where
//! only depth interpolation near the silhouette may differ; lavapipe differs on none).
//!
//! Both need a device with at least 8 sub-pixel bits (`subPixelPrecisionBits`), the compute
//! z-buffer's snapping.

use glam::DVec3;
use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::mesh::sphere;
use imsynth_kernel::scene::ShadingMode;
use imsynth_tests::fill_rule::{
    fan, fixed, grid_triangles, pixel_scene, shared_edges, top_left_covers, PixelTri,
};
use imsynth_tests::{assert_no_validation_messages, gpu_context, perspective_camera, scene_with};

/// Image side of the fill-rule configurations.
const SIZE: u32 = 32;

/// Pixels of the 160 x 120 sphere where the driver may show another triangle than the compute
/// z-buffer (0.05%; lavapipe: 0). It used to be 1% of the pixels, which would hide a fill-rule
/// error; ties on this sphere are rare, so the tie mesh below is the fill-rule check.
const MAX_SPHERE_DIFFERENCES: usize = 10;

/// Fails unless the device snaps to at least 8 sub-pixel bits, as the compute z-buffer does.
fn assert_subpixel_bits(ctx: &imsynth_vk::Context) {
    // SAFETY: the physical device belongs to the context's live instance.
    let limits = unsafe {
        ctx.instance()
            .get_physical_device_properties(ctx.physical_device())
    }
    .limits;
    assert!(
        limits.sub_pixel_precision_bits >= 8,
        "{}: {} sub-pixel bits, the comparison needs 8",
        ctx.info(),
        limits.sub_pixel_precision_bits
    );
}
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
    let differ = run.prim.len() - same;
    eprintln!(
        "driver and compute differ on {differ} of {} pixels",
        run.prim.len()
    );
    assert!(
        differ <= MAX_SPHERE_DIFFERENCES,
        "driver and compute differ on {differ} of {} pixels",
        run.prim.len()
    );
    assert_no_validation_messages(&ctx);
}

/// The pixels the device's own rasterizer covers when it draws `t` alone.
fn driver_covered(driver: &DriverRaster<'_>, t: &PixelTri) -> Vec<[i32; 2]> {
    let p = prepare(&pixel_scene(SIZE, SIZE, std::slice::from_ref(t))).expect("prepare");
    let run = driver
        .run(&p.positions, &p.indices, &p.params.view_proj, SIZE, SIZE, 1)
        .expect("draw");
    (0..SIZE as i32)
        .flat_map(|y| (0..SIZE as i32).map(move |x| [x, y]))
        .filter(|q| run.prim[(q[1] * SIZE as i32 + q[0]) as usize] != 0)
        .collect()
}

#[test]
fn driver_rasterizer_follows_the_top_left_rule() {
    let ctx = gpu_context();
    assert_subpixel_bits(&ctx);
    let driver = DriverRaster::new(&ctx).expect("pipeline");
    let mut tris: Vec<PixelTri> = shared_edges().iter().flat_map(|e| e.tris).collect();
    tris.extend(fan());
    tris.extend(grid_triangles(40, 0x2545_f491));
    let mut wrong = Vec::new();
    for t in &tris {
        let v = fixed(t);
        let want: Vec<[i32; 2]> = (0..SIZE as i32)
            .flat_map(|y| (0..SIZE as i32).map(move |x| [x, y]))
            .filter(|q| top_left_covers(&v, q[0], q[1]))
            .collect();
        let got = driver_covered(&driver, t);
        if got != want {
            wrong.push(format!(
                "{t:?}: driver {} pixels, oracle {}",
                got.len(),
                want.len()
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert_no_validation_messages(&ctx);
}

/// A mesh over the image whose edges all run through pixel centres: 4 x 4 pixel cells with
/// corners on pixel centres (from -3.5 to 36.5, beyond the image on every side), each split
/// into four triangles at its centre (also a pixel centre), so every centre on a cell's border
/// or diagonal is a tie the fill rule decides.
fn tie_mesh() -> Vec<PixelTri> {
    let mut tris = Vec::new();
    for j in 0..10 {
        for i in 0..10 {
            let (x0, y0) = (i as f32 * 4.0 - 3.5, j as f32 * 4.0 - 3.5);
            let (x1, y1) = (x0 + 4.0, y0 + 4.0);
            let c = [x0 + 2.0, y0 + 2.0];
            let [a, b, d, e] = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
            tris.extend([[a, b, c], [b, d, c], [d, e, c], [e, a, c]]);
        }
    }
    tris
}

#[test]
fn driver_and_compute_agree_on_every_tie() {
    let ctx = gpu_context();
    assert_subpixel_bits(&ctx);
    let scene = pixel_scene(SIZE, SIZE, &tie_mesh());
    let p = prepare(&scene).expect("prepare");
    let run = DriverRaster::new(&ctx)
        .expect("pipeline")
        .run(&p.positions, &p.indices, &p.params.view_proj, SIZE, SIZE, 1)
        .expect("draw");
    let compute = ZBuffer::new(&ctx)
        .expect("zbuffer")
        .render(&scene)
        .expect("render")
        .framebuffer;
    // The mesh reaches beyond the image, so every pixel shows a triangle.
    assert!(
        compute.prim.iter().all(|&q| q != 0),
        "the mesh covers the image"
    );
    let differ = run
        .prim
        .iter()
        .zip(&compute.prim)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "driver and compute differ on {differ} pixels");
    assert_no_validation_messages(&ctx);
}
