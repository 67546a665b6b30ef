//! The Data Matrix reader's front end on the GPU (`imsynth_vk::image::ImageGpu` as
//! `imsynth_kernel::dmc::FrontEnd`) against the CPU reference (`imsynth_kernel::dmc::Cpu`):
//! the smoothing, threshold, closing and labelling of rendered symbols are equal pixel for pixel, so the
//! whole reading (corners, control points, surface, H, module matrix, text), or the error
//! where the reader fails, is the same. Validation stays clean.

use imsynth_kernel::dmc::localise::{close, label, threshold};
use imsynth_kernel::dmc::{
    generate, read_with, Cpu, Degradations, GenerateOptions, ReadOptions, Reading, Style,
    SurfaceKind,
};
use imsynth_kernel::dmc::{GreyImage, SurfaceChoice};
use imsynth_tests::{assert_no_validation_messages, gpu_context};
use imsynth_vk::image::ImageGpu;

/// Rendered symbols: a plane, a cylinder and a sphere the reader reads, dots on a cylinder,
/// and a noisy sphere it does not (the failure must be the same too).
fn cases() -> Vec<GenerateOptions> {
    let base = |surface, arc, style, seed| GenerateOptions {
        text: format!("GPU-{seed}"),
        surface,
        arc,
        style,
        view_angle_deg: 25.0,
        width: 256,
        height: 256,
        seed,
        ..GenerateOptions::default()
    };
    let mut noisy = base(SurfaceKind::Sphere, 0.8, Style::Square, 5);
    noisy.degrade = Degradations {
        noise: 8.0,
        ..Degradations::default()
    };
    vec![
        base(SurfaceKind::Plane, 1.0, Style::Square, 1),
        base(SurfaceKind::Cylinder, 0.8, Style::Square, 2),
        base(SurfaceKind::Sphere, 0.4, Style::Square, 3),
        base(SurfaceKind::Cylinder, 0.8, Style::Dot, 4),
        noisy,
    ]
}

/// A reading without its timings (which differ run to run).
fn untimed(r: Result<Reading, impl std::fmt::Display>) -> Result<Reading, String> {
    r.map(|mut r| {
        r.timings.clear();
        r
    })
    .map_err(|e| e.to_string())
}

#[test]
fn the_front_end_images_are_equal() {
    let ctx = gpu_context();
    let gpu = ImageGpu::new(&ctx);
    for opts in cases() {
        let (image, _) = generate(&opts).expect("generate");
        let GreyImage { width, height, .. } = image;
        let block = ((width.min(height) / 4) | 1).max(3);
        let (cpu_mask, gpu_mask) = (
            threshold(&Cpu, &image, 0.7, block, 8.0).expect("cpu threshold"),
            threshold(&gpu, &image, 0.7, block, 8.0).expect("gpu threshold"),
        );
        let set = cpu_mask.set.iter().filter(|&&s| s).count();
        assert!(
            set > 0 && set < cpu_mask.set.len(),
            "{}: {set} dark pixels",
            opts.text
        );
        assert_eq!(cpu_mask, gpu_mask, "{}: threshold", opts.text);
        let (cpu_closed, gpu_closed) = (
            close(&Cpu, &cpu_mask, 7).expect("cpu close"),
            close(&gpu, &cpu_mask, 7).expect("gpu close"),
        );
        assert_eq!(cpu_closed, gpu_closed, "{}: close", opts.text);
        let (cpu_labels, gpu_labels) = (
            label(&Cpu, &cpu_closed).expect("cpu label"),
            label(&gpu, &cpu_closed).expect("gpu label"),
        );
        assert!(cpu_labels.iter().any(|&l| l > 0));
        assert_eq!(cpu_labels, gpu_labels, "{}: labels", opts.text);
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn readings_with_either_front_end_are_the_same() {
    let ctx = gpu_context();
    let gpu = ImageGpu::new(&ctx);
    let mut read = 0;
    for opts in cases() {
        let (image, truth) = generate(&opts).expect("generate");
        let o = ReadOptions::new(truth.radius, truth.symbol_size, SurfaceChoice::Auto);
        let cpu_reading = untimed(read_with(&image, &o, &Cpu));
        let gpu_reading = untimed(read_with(&image, &o, &gpu));
        match &cpu_reading {
            Ok(r) => read += usize::from(r.text == truth.text),
            Err(e) => eprintln!("{}: {e}", opts.text),
        }
        assert_eq!(cpu_reading, gpu_reading, "{}", opts.text);
    }
    // The comparison covers successful readings, not only equal failures.
    assert!(read >= 2, "only {read} of the cases were read");
    assert_no_validation_messages(&ctx);
}
