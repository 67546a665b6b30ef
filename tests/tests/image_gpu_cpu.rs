//! Image operations on the GPU (`imsynth_vk::image`, `shaders/image/`) against the CPU
//! reference (`imsynth_kernel::image`): every op of the chain, on 8-bit and f32 images of 1 and
//! 3 channels, with odd widths (the 4-pixel groups of a row end inside the padding). Every
//! 8-bit and integer output (labels, component statistics, Otsu's threshold) must be equal;
//! f32 outputs within `F32_TOLERANCE`. Chains of several ops run in one submission (fused
//! pointwise passes included). Validation stays clean.

use imsynth_kernel::image::{run_chain_with, AnyImage, ImageF32, ImageU8, Op};
use imsynth_tests::{assert_no_validation_messages, gpu_context, gpu_context_with};
use imsynth_vk::image::{GpuImageError, ImageGpu};
use imsynth_vk::Validation;

/// f32 outputs: `|gpu - cpu| <= F32_TOLERANCE * max(1, |cpu|)`. The kernels evaluate the same
/// f32 operations in the same order (`precise`, no contraction); what differs is the driver's
/// `atan2` (Sobel direction, in degrees: the tolerance is scaled by 360 there) and the order of
/// the summation of separable filters, which the GPU keeps but the driver may vectorise.
const F32_TOLERANCE: f32 = 1e-5;

/// A deterministic generator (splitmix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1_u64 << 24) as f32
    }

    /// Uniform noise.
    fn noise_u8(&mut self, w: u32, h: u32, c: u32) -> ImageU8 {
        ImageU8::from_fn(w, h, c, |_, _, _| (self.next() >> 56) as u8).unwrap()
    }

    /// Smooth blobs and edges with some noise: what thresholds, Canny and labelling see.
    fn scene_u8(&mut self, w: u32, h: u32, c: u32) -> ImageU8 {
        let discs: Vec<(f32, f32, f32, f32)> = (0..6)
            .map(|_| {
                (
                    self.unit() * w as f32,
                    self.unit() * h as f32,
                    3.0 + self.unit() * 12.0,
                    40.0 + self.unit() * 200.0,
                )
            })
            .collect();
        ImageU8::from_fn(w, h, c, |x, y, ch| {
            let mut v = 30.0 + x as f32 * 0.5 + ch as f32 * 10.0;
            for &(cx, cy, r, level) in &discs {
                if (x as f32 - cx).hypot(y as f32 - cy) < r {
                    v = level;
                }
            }
            (v + (self.next() >> 61) as f32).min(255.0) as u8
        })
        .unwrap()
    }

    fn unit_f32(&mut self, w: u32, h: u32, c: u32) -> ImageF32 {
        ImageF32::from_fn(w, h, c, |_, _, _| self.unit()).unwrap()
    }
}

fn ops(chain: &[(&str, &[&str])]) -> Vec<Op> {
    chain
        .iter()
        .map(|(name, args)| Op::parse(name, args).unwrap_or_else(|e| panic!("{name}: {e}")))
        .collect()
}

fn describe(chain: &[(&str, &[&str])]) -> String {
    chain
        .iter()
        .map(|(n, a)| format!("{n} {}", a.join(" ")))
        .collect::<Vec<_>>()
        .join(" | ")
}

/// Runs `chain` on both backends and compares everything they return.
fn compare(
    gpu: &ImageGpu<'_>,
    chain: &[(&str, &[&str])],
    input: &AnyImage,
    operands: &[(&str, &AnyImage)],
) {
    let what = format!("{} on {}", describe(chain), input.shape());
    let ops = ops(chain);
    let cpu = run_chain_with(&ops, input, operands).unwrap_or_else(|e| panic!("{what}: cpu: {e}"));
    let out = gpu
        .run_chain_with(&ops, input, operands)
        .unwrap_or_else(|e| panic!("{what}: gpu: {e}"));
    assert_eq!(out.threshold, cpu.threshold, "{what}: Otsu threshold");
    assert_eq!(out.components, cpu.components, "{what}: components");
    assert_eq!(out.image.shape(), cpu.image.shape(), "{what}: shape");
    match (&out.image, &cpu.image) {
        (AnyImage::U8(g), AnyImage::U8(c)) => {
            let bad = g.data().iter().zip(c.data()).position(|(a, b)| a != b);
            if let Some(i) = bad {
                let ch = c.channels() as usize;
                let (x, y) = ((i / ch) % c.width() as usize, i / ch / c.width() as usize);
                panic!(
                    "{what}: 8-bit sample {i} (x {x}, y {y}, channel {}): gpu {} cpu {}",
                    i % ch,
                    g.data()[i],
                    c.data()[i]
                );
            }
        }
        (AnyImage::U32(g), AnyImage::U32(c)) => assert_eq!(g, c, "{what}: labels"),
        (AnyImage::F32(g), AnyImage::F32(c)) => {
            let angle = chain.iter().any(|(_, a)| a.contains(&"output=dir"));
            let tol = F32_TOLERANCE * if angle { 360.0 } else { 1.0 };
            for (i, (&a, &b)) in g.data().iter().zip(c.data()).enumerate() {
                let ok = (a.is_nan() && b.is_nan()) || (a - b).abs() <= tol * b.abs().max(1.0);
                assert!(ok, "{what}: f32 sample {i}: gpu {a} cpu {b}");
            }
        }
        (g, c) => panic!("{what}: gpu {} cpu {}", g.shape(), c.shape()),
    }
}

/// The images each family is run on: 8-bit grey and RGB (noise and scenes), f32 grey and RGB.
fn inputs(rng: &mut Rng) -> Vec<AnyImage> {
    vec![
        AnyImage::U8(rng.noise_u8(37, 23, 1)),
        AnyImage::U8(rng.scene_u8(53, 41, 1)),
        AnyImage::U8(rng.noise_u8(29, 17, 3)),
        AnyImage::F32(rng.unit_f32(31, 19, 1)),
        AnyImage::F32(rng.unit_f32(21, 13, 3)),
    ]
}

/// Runs every chain on every input where the CPU accepts it (at least `min_runs` runs, so
/// a family cannot pass by being refused everywhere) and checks that the GPU refuses the
/// others with the CPU's error.
fn run_family(seed: u64, chains: &[&[(&str, &[&str])]], min_runs: usize) {
    let ctx = gpu_context();
    let gpu = ImageGpu::new(&ctx);
    let mut rng = Rng(seed);
    let images = inputs(&mut rng);
    let mut runs = 0;
    for chain in chains {
        for input in &images {
            let ops = ops(chain);
            let extra = AnyImage::clone(input);
            let operands = [("other", &extra)];
            match run_chain_with(&ops, input, &operands) {
                Ok(_) => {
                    compare(&gpu, chain, input, &operands);
                    runs += 1;
                }
                Err(cpu) => match gpu.run_chain_with(&ops, input, &operands) {
                    Err(GpuImageError::Image(g)) => assert_eq!(g, cpu, "{}", describe(chain)),
                    other => panic!(
                        "{} on {}: cpu refused ({cpu}), gpu gave {other:?}",
                        describe(chain),
                        input.shape()
                    ),
                },
            }
        }
    }
    assert!(runs >= min_runs, "only {runs} chains ran");
    assert_no_validation_messages(&ctx);
}

#[test]
fn colour_conversions_gpu_equal_cpu() {
    run_family(
        1,
        &[
            &[("gray", &[])],
            &[("hsv", &[])],
            &[("yuv", &[])],
            &[("hsv", &[]), ("rgb", &["from=hsv"])],
            &[("yuv", &[]), ("rgb", &["from=yuv"])],
            &[("gray", &[]), ("rgb", &["from=gray"])],
        ],
        12,
    );
}

#[test]
fn arithmetic_and_logic_gpu_equal_cpu() {
    run_family(
        2,
        &[
            &[("add", &["value=37.5"])],
            &[("add", &["image=other", "alpha=0.25", "beta=0.5", "gamma=3"])],
            &[("sub", &["value=100"])],
            &[("sub", &["image=input"])],
            &[("mul", &["value=1.7"])],
            &[("mul", &["image=other", "scale=0.01"])],
            &[("div", &["value=0"])],
            &[("div", &["image=other", "scale=50"])],
            &[
                ("add", &["value=-20"]),
                ("div", &["image=input", "scale=200"]),
            ],
            &[("and", &["value=170"])],
            &[("or", &["image=other"])],
            &[("xor", &["value=15"])],
            &[("not", &[])],
            &[("not", &[]), ("xor", &["image=input"])],
        ],
        40,
    );
}

#[test]
fn filters_gpu_equal_cpu() {
    run_family(
        3,
        &[
            &[("gaussian", &["sigma=2"])],
            &[("gaussian", &["sigma=0.8", "ksize=5", "border=replicate"])],
            &[(
                "gaussian",
                &["sigma=1.5", "border=constant", "border_value=9"],
            )],
            &[("gaussian", &["sigma=1.2", "border=reflect"])],
            &[("box", &[])],
            &[("box", &["ksize=7", "border=constant"])],
            &[("median", &[])],
            &[("median", &["ksize=5"])],
        ],
        30,
    );
}

#[test]
fn sobel_laplacian_and_canny_gpu_equal_cpu() {
    run_family(
        4,
        &[
            &[("sobel", &["output=dx"])],
            &[("sobel", &["output=dy", "border=replicate"])],
            &[("sobel", &["norm=l1"])],
            &[("sobel", &[])],
            &[("sobel", &["output=dir"])],
            &[("sobel", &["output=dx", "depth=f32"])],
            &[("sobel", &["depth=u8"])],
            &[("laplacian", &[])],
            &[("laplacian", &["neighbours=8", "depth=f32"])],
            &[("canny", &["low=50", "high=150"])],
            &[("canny", &["low=30", "high=90", "l2=true"])],
            &[("canny", &["low=0.2", "high=0.6"])],
            &[
                ("gaussian", &["sigma=1"]),
                ("canny", &["low=20", "high=60"]),
            ],
        ],
        35,
    );
}

#[test]
fn thresholds_gpu_equal_cpu() {
    run_family(
        5,
        &[
            &[("threshold", &["thresh=127.5"])],
            &[(
                "threshold",
                &["thresh=0.4", "type=binary_inv", "maxval=200"],
            )],
            &[("threshold", &["thresh=90", "type=trunc"])],
            &[("threshold", &["thresh=0.5", "type=tozero"])],
            &[("threshold", &["thresh=60", "type=tozero_inv"])],
            &[("multi_threshold", &["thresholds=0.3,60,128"])],
            &[("multi_threshold", &["thresholds=100", "levels=7,99"])],
            &[("otsu", &[])],
            &[
                ("gaussian", &["sigma=1"]),
                ("otsu", &["invert=true", "maxval=9"]),
            ],
            &[("adaptive_threshold", &[])],
            &[(
                "adaptive_threshold",
                &["method=gaussian", "block=7", "c=-3.5"],
            )],
            &[("adaptive_threshold", &["block=15", "c=4", "invert=true"])],
            &[("gray", &[]), ("otsu", &[])],
        ],
        30,
    );
}

#[test]
fn histogram_mappings_gpu_equal_cpu() {
    run_family(
        6,
        &[
            &[("normalize", &[])],
            &[("normalize", &["alpha=10", "beta=100", "depth=u8"])],
            &[("normalize", &["depth=f32"])],
            &[("equalize", &[])],
            &[
                ("gray", &[]),
                ("equalize", &[]),
                ("threshold", &["thresh=128"]),
            ],
            &[("normalize", &["depth=u8"]), ("equalize", &[])],
        ],
        15,
    );
}

#[test]
fn morphology_gpu_equal_cpu() {
    run_family(
        7,
        &[
            &[("erode", &[])],
            &[("dilate", &["shape=cross", "ksize=5"])],
            &[("open", &["shape=ellipse", "ksize=7"])],
            &[("close", &["ksize=5"])],
            &[
                ("threshold", &["thresh=128"]),
                ("close", &["shape=ellipse", "ksize=3"]),
            ],
            &[("dilate", &["ksize=1"])],
        ],
        25,
    );
}

#[test]
fn labelling_gpu_equal_cpu() {
    run_family(
        8,
        &[
            &[("threshold", &["thresh=128"]), ("label", &[])],
            &[
                ("threshold", &["thresh=100"]),
                ("label", &["connectivity=4"]),
            ],
            &[
                ("threshold", &["thresh=0.7"]),
                ("label", &["connectivity=8"]),
            ],
            &[("otsu", &[]), ("open", &[]), ("label", &[])],
            &[("label", &[])],
        ],
        10,
    );
}

#[test]
fn labelling_of_large_components_gpu_equal_cpu() {
    // Spirals and combs: components whose label must travel across the whole image, where
    // propagation needs many rounds.
    let ctx = gpu_context();
    let gpu = ImageGpu::new(&ctx);
    let (w, h) = (129, 97);
    let comb = ImageU8::from_fn(w, h, 1, |x, y, _| {
        let tooth = x % 4 == 0 || y == h - 1;
        let spiral = (x / 2 + y / 2) % 3 == 0;
        if tooth || (spiral && x > w / 2) {
            255
        } else {
            0
        }
    })
    .unwrap();
    for conn in ["connectivity=4", "connectivity=8"] {
        compare(
            &gpu,
            &[("label", &[conn])],
            &AnyImage::U8(comb.clone()),
            &[],
        );
    }
    let mut rng = Rng(81);
    let mask = rng.noise_u8(211, 157, 1);
    for conn in ["connectivity=4", "connectivity=8"] {
        compare(
            &gpu,
            &[("threshold", &["thresh=110"]), ("label", &[conn])],
            &AnyImage::U8(mask.clone()),
            &[],
        );
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn noise_gpu_equal_cpu() {
    run_family(
        9,
        &[
            &[("noise", &[])],
            &[("noise", &["sigma=0.1", "mean=0.05", "seed=77"])],
            &[("noise", &["kind=salt_pepper", "amount=0.2", "seed=3"])],
        ],
        12,
    );
}

#[test]
fn long_chains_gpu_equal_cpu() {
    run_family(
        10,
        &[
            &[
                ("gray", &[]),
                ("gaussian", &["sigma=1.5"]),
                ("adaptive_threshold", &["block=9"]),
                ("close", &["shape=cross"]),
                ("label", &["connectivity=4"]),
            ],
            &[
                ("noise", &["kind=salt_pepper", "amount=0.05", "seed=5"]),
                ("median", &[]),
                ("sobel", &["norm=l1", "depth=u8"]),
                ("otsu", &[]),
            ],
            &[
                ("hsv", &[]),
                ("threshold", &["thresh=0.3"]),
                ("rgb", &["from=hsv"]),
                ("gray", &[]),
                ("equalize", &[]),
            ],
        ],
        4,
    );
}

#[test]
fn image_kernels_are_clean_under_gpu_assisted_validation() {
    // Every kernel of shaders/image/ (pointwise, separable rows and columns, median, derivatives,
    // Canny, histogram, scan, min/max, morphology, labelling and union-find) with every buffer
    // access bounds-checked by the layer, on small images, and still equal to the CPU.
    let ctx = gpu_context_with(Validation::GpuAssisted);
    let gpu = ImageGpu::new(&ctx);
    let mut rng = Rng(12);
    let rgb = AnyImage::U8(rng.scene_u8(23, 15, 3));
    let grey = AnyImage::U8(rng.scene_u8(23, 15, 1));
    let unit = AnyImage::F32(rng.unit_f32(17, 11, 1));
    type Chain<'a> = &'a [(&'a str, &'a [&'a str])];
    let chains: [(Chain<'_>, &AnyImage); 4] = [
        (
            &[
                ("gray", &[]),
                ("gaussian", &["sigma=1"]),
                ("median", &[]),
                ("sobel", &["norm=l1", "depth=u8"]),
                ("otsu", &[]),
            ],
            &rgb,
        ),
        (&[("canny", &["low=20", "high=60"])], &grey),
        (
            &[
                ("equalize", &[]),
                ("adaptive_threshold", &["block=5"]),
                ("close", &["shape=ellipse", "ksize=3"]),
                ("label", &["connectivity=8"]),
            ],
            &grey,
        ),
        (&[("normalize", &["depth=u8"])], &unit),
    ];
    for (chain, input) in chains {
        compare(&gpu, chain, input, &[]);
    }
    assert_no_validation_messages(&ctx);
}
