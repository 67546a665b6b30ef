//! Every size parameter of the kernel's mesh, surface, sweep, terrain and image constructors,
//! fed values up to `u32::MAX` (issue 11 item 4): each call returns `Ok` or a clean `Err`,
//! never panics, and never asks the allocator for more than the host memory budget — the
//! refusal comes before the allocation. A counting global allocator records the largest
//! single request; this file is its own test binary, so the process-wide budget set here
//! (`imsynth_kernel::memory::set_budget`) reaches no other test.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{DVec2, DVec3};
use imsynth_kernel::curve::{BSplineCurve2, KnotKind};
use imsynth_kernel::image::{run_chain, AnyImage, ImageF32, ImageU8, Op};
use imsynth_kernel::memory;
use imsynth_kernel::mesh::{cone, cylinder, sphere, subdivided_cube, torus};
use imsynth_kernel::surface::{
    bezier_surface_mesh, bilinear_mesh, bspline_surface_mesh, revolution_mesh, ruled_mesh, Axis,
    ConicalSweep, RotationalSweep, TranslationalSweep,
};
use imsynth_kernel::terrain::{fractal_heightfield, fractal_mountain, tin_mesh, Subdivision};
use proptest::prelude::*;

/// The allocator's largest single request so far, in bytes.
static LARGEST: AtomicUsize = AtomicUsize::new(0);

/// [`System`], recording the largest request.
struct Counting;

// SAFETY: every call is forwarded unchanged to `System`, which upholds `GlobalAlloc`'s
// contract; the counter only observes the layout.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc` is passed on unchanged.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: as `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        // SAFETY: as `alloc`; `ptr` came from `System` with `layout`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The budget of every test here: 8 MiB, so that everything accepted is also fast to build.
const BUDGET: u64 = 8 << 20;

/// Largest single allocation allowed: the budget, doubled for a vector's growth (the
/// estimates count final sizes; `Vec::push` may reserve up to twice as much).
const LARGEST_ALLOWED: usize = 2 * BUDGET as usize;

/// Sets the budget and checks that nothing so far allocated more than it allows.
fn under_budget<T>(call: impl FnOnce() -> T) -> T {
    memory::set_budget(BUDGET);
    let out = call();
    let largest = LARGEST.load(Ordering::Relaxed);
    assert!(
        largest <= LARGEST_ALLOWED,
        "an allocation of {largest} bytes, over {LARGEST_ALLOWED}"
    );
    out
}

/// A size parameter: anything up to `u32::MAX`, with the small values where meshes are built
/// and the edges (`0`, `1`, `u32::MAX`) drawn often.
fn size() -> impl Strategy<Value = u32> {
    prop_oneof![
        2 => 0u32..40,
        2 => any::<u32>(),
        1 => (0u32..32).prop_map(|b| 1 << b),
        1 => Just(u32::MAX),
        1 => Just(u32::MAX - 1),
    ]
}

/// A `usize` count (orders, control-grid counts, TIN vertices) up to `u32::MAX`.
fn count() -> impl Strategy<Value = usize> {
    size().prop_map(|n| n as usize)
}

fn corners() -> [DVec3; 4] {
    [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.3)]
}

fn grid(n: usize) -> Vec<DVec3> {
    (0..n * n)
        .map(|k| DVec3::new((k % n) as f64, ((k * 7) % 5) as f64 * 0.1, (k / n) as f64))
        .collect()
}

fn closed_curve() -> BSplineCurve2 {
    let square = [
        DVec2::new(0.0, 0.0),
        DVec2::new(1.0, 0.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(0.0, 1.0),
    ];
    BSplineCurve2::periodic(&square, 3).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn primitives_refuse_sizes_before_allocating(a in size(), b in size(), c in size()) {
        under_budget(|| {
            let _ = subdivided_cube(DVec3::ZERO, 1.0, a, b, c);
            let _ = sphere(DVec3::ZERO, 1.0, a, b);
            let _ = cylinder(DVec3::ZERO, 1.0, 1.0, a, b);
            let _ = cone(DVec3::ZERO, 1.0, 1.0, a, b);
            let _ = torus(DVec3::ZERO, 0.5, 1.0, a, b);
        });
    }

    #[test]
    fn surfaces_refuse_sizes_before_allocating(
        du in size(), dv in size(), cu in count(), cv in count(), ou in count(), ov in count()
    ) {
        under_budget(|| {
            let _ = bilinear_mesh(corners(), du, dv);
            let _ = bezier_surface_mesh(grid(4), cu, cv, du, dv);
            let kind = KnotKind::OpenUniform;
            let _ = bspline_surface_mesh(grid(4), cu, cv, (ou, &kind), (ov, &KnotKind::Uniform), du, dv);
            let _ = bspline_surface_mesh(grid(4), 4, 4, (ou, &kind), (ov, &kind), du, dv);
            let curve: Vec<DVec3> = (0..5).map(|i| DVec3::new(1.0 + f64::from(i), f64::from(i), 0.0)).collect();
            let _ = ruled_mesh(curve.clone(), curve.iter().map(|p| *p + DVec3::Z).collect(), ou, &kind, du, dv);
            let _ = revolution_mesh(curve, ou, &KnotKind::Uniform, Axis::Y, du, dv);
        });
    }

    #[test]
    fn sweeps_refuse_sizes_before_allocating(ds in size(), dt in size(), order in count()) {
        under_budget(|| {
            let square = [DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
            let _ = BSplineCurve2::periodic(&square, order);
            let sweep = TranslationalSweep::new(closed_curve(), DVec3::Z, 1.0).unwrap();
            let _ = sweep.solid(ds, dt);
            let shifted = BSplineCurve2::periodic(&square.map(|p| p + DVec2::new(2.0, 0.0)), 3).unwrap();
            let _ = RotationalSweep::new(shifted, 1.0).unwrap().solid(ds, dt);
            let _ = ConicalSweep::new(closed_curve(), DVec3::new(0.5, 0.5, 2.0), 0.0).unwrap().solid(ds, dt);
        });
    }

    #[test]
    fn terrain_refuses_sizes_before_allocating(levels in size(), du in size(), dv in size(), max_vertices in count()) {
        under_budget(|| {
            if let Ok(field) = fractal_heightfield(levels, DVec2::ONE, 1.0, 0.5, 7, Subdivision::DiamondSquare) {
                let _ = field.to_mesh();
                let _ = tin_mesh(&field, 0.01, max_vertices);
            }
            let _ = fractal_mountain(corners(), du, dv, 1.0, 0.5, 7);
        });
    }

    #[test]
    fn images_and_kernel_sizes_refuse_before_allocating(w in size(), h in size(), ch in size(), k in size()) {
        under_budget(|| {
            let _ = ImageU8::filled(w, h, ch, 0);
            let _ = ImageF32::filled(w, h, ch, 0.0);
            let _ = ImageF32::from_fn(w, h, ch, |_, _, _| 0.0);
            let input = AnyImage::U8(ImageU8::filled(9, 7, 1, 128).unwrap());
            let k = k.to_string();
            for (name, args) in [
                ("gaussian", vec![format!("ksize={k}"), "sigma=1".into()]),
                ("gaussian", vec![format!("sigma={k}")]),
                ("box", vec![format!("ksize={k}")]),
                ("median", vec![format!("ksize={k}")]),
                ("erode", vec![format!("ksize={k}"), "shape=ellipse".into()]),
                ("adaptive_threshold", vec![format!("block={k}")]),
            ] {
                if let Ok(op) = Op::parse(name, &args) {
                    let _ = run_chain(&[op], &input);
                }
            }
        });
    }
}

#[test]
fn u32_max_divisions_are_refused_with_the_count_not_a_wrapped_zero() {
    under_budget(|| {
        // (2^32)^2 = 2^64 wrapped to 0 in u64 and passed the limit before (issue 11 item 4).
        let e = bilinear_mesh(corners(), u32::MAX, u32::MAX).unwrap_err();
        assert_eq!(
            e.to_string(),
            "18446744073709551616 vertices exceed the limit of 67108864"
        );
        // A huge B-spline order is refused, not allocated as knots.
        let e = revolution_mesh(
            vec![DVec3::X; 4],
            u32::MAX as usize,
            &KnotKind::Uniform,
            Axis::Y,
            4,
            4,
        )
        .unwrap_err();
        assert!(e.to_string().contains("order"), "{e}");
        // Within the vertex limit but over the budget: the bytes are named.
        let e = bilinear_mesh(corners(), 1 << 12, 1 << 12).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "a surface mesh of 16785409 vertices needs 1074266176 bytes (1.0 GiB) of host \
                 memory, over the budget of {BUDGET} bytes (8.0 MiB; IMSYNTH_MEMORY_BUDGET sets it)"
            )
        );
        // heightfield levels = 13: its heights alone are over the budget.
        let e = fractal_heightfield(13, DVec2::ONE, 1.0, 0.5, 7, Subdivision::DiamondSquare)
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("8193x8193 samples needs 537001992 bytes"),
            "{e}"
        );
    });
}
