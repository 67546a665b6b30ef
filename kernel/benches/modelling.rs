//! Modelling benchmarks: curve and surface evaluation rates, fractal terrain generation, and
//! greedy Delaunay terrain simplification against grid size and tolerance.
//!
//! Run with `cargo bench -p imsynth-kernel --bench modelling` (add `-- quick` to skip the
//! 4097^2 grid). A plain `main` timed with `std::time::Instant` (criterion is not a workspace
//! dependency); inputs are built outside the timed regions, and each rate is the best of 5 runs.

use std::hint::black_box;
use std::time::{Duration, Instant};

use glam::{DVec2, DVec3};
use imsynth_kernel::curve::KnotVector;
use imsynth_kernel::curve::{BSplineCurve3, BezierCurve3};
use imsynth_kernel::surface::{tessellate, BSplineSurface, ParametricSurface};
use imsynth_kernel::terrain::{fractal_heightfield, greedy_tin, Subdivision};

/// Best wall time of `runs` calls of `f`.
fn best_of(runs: usize, mut f: impl FnMut()) -> Duration {
    (0..runs)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed()
        })
        .min()
        .unwrap_or_default()
}

/// Evaluations per second of `eval` over `count` parameters in `[0, 1]`.
fn rate(count: usize, mut eval: impl FnMut(f64) -> DVec3) -> f64 {
    let time = best_of(5, || {
        let mut acc = DVec3::ZERO;
        for i in 0..count {
            acc += eval(i as f64 / (count - 1) as f64);
        }
        black_box(acc);
    });
    count as f64 / time.as_secs_f64()
}

/// Deterministic pseudo-random control points (a simple LCG; the values do not matter).
fn points(count: usize) -> Vec<DVec3> {
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 10.0
    };
    (0..count)
        .map(|_| DVec3::new(next(), next(), next()))
        .collect()
}

fn curves() {
    println!("## Curve evaluation (points per second, best of 5)\n");
    println!("| curve | method | evaluations/s |");
    println!("|---|---|---:|");
    let n = 200_000;
    for degree in [3usize, 10] {
        let c = BezierCurve3::new(points(degree + 1)).expect("valid");
        println!(
            "| Bezier degree {degree} | de Casteljau | {:.3e} |",
            rate(n, |t| c.point(t))
        );
        println!(
            "| Bezier degree {degree} | Bernstein sum | {:.3e} |",
            rate(n, |t| c.point_bernstein(t))
        );
        println!(
            "| Bezier degree {degree} | 1st derivative (hodograph) | {:.3e} |",
            rate(n, |t| c.derivative(t, 1))
        );
    }
    let b = BSplineCurve3::open_uniform(points(50), 4).expect("valid");
    let (a, e) = b.domain();
    let at = |t: f64| a + (e - a) * t;
    println!(
        "| B-spline cubic, 50 points | de Boor | {:.3e} |",
        rate(n, |t| b.point(at(t)).unwrap_or_default())
    );
    println!(
        "| B-spline cubic, 50 points | basis sum (Cox-de Boor recursion) | {:.3e} |",
        rate(n / 20, |t| b.point_basis_sum(at(t)).unwrap_or_default())
    );
    println!(
        "| B-spline cubic, 50 points | point + 2 derivatives (A2.3) | {:.3e} |",
        rate(n, |t| b
            .derivatives(at(t), 2)
            .map(|d| d[0] + d[1] + d[2])
            .unwrap_or_default())
    );
    println!();
}

fn surfaces() {
    println!("## Surface evaluation\n");
    println!("| surface | operation | rate |");
    println!("|---|---|---:|");
    let s = BSplineSurface::new(
        points(100),
        KnotVector::open_uniform(4, 10).expect("valid"),
        KnotVector::open_uniform(4, 10).expect("valid"),
    )
    .expect("valid");
    let d = s.domain();
    let n = 200_000;
    let r = rate(n, |t| {
        let u = d.s.0 + (d.s.1 - d.s.0) * t;
        let v = d.t.0 + (d.t.1 - d.t.0) * (1.0 - t);
        s.evaluate(u, v)
            .map(|p| p.position + p.ds + p.dt)
            .unwrap_or_default()
    });
    println!("| bicubic B-spline, 10x10 points | point + both partials | {r:.3e} /s |");
    let time = best_of(5, || {
        black_box(tessellate(&s, 256, 256).expect("valid"));
    });
    println!("| bicubic B-spline, 10x10 points | tessellate 256x256 (66049 vertices, normals) | {:.1} ms |", time.as_secs_f64() * 1e3);
    println!();
}

fn terrains(sizes: &[u32]) {
    println!("## Fractal terrain and greedy Delaunay simplification\n");
    println!(
        "Diamond-square, amplitude 1000, Hurst 0.8, seed 1; epsilon is the vertical tolerance."
    );
    println!("One run each (release build).\n");
    println!("| grid | generate | epsilon | TIN time | vertices | triangles | grid triangles | ratio | max error |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &levels in sizes {
        let side = (1u64 << levels) + 1;
        let start = Instant::now();
        let field = fractal_heightfield(
            levels,
            DVec2::splat(10_000.0),
            1000.0,
            0.8,
            1,
            Subdivision::DiamondSquare,
        )
        .expect("valid");
        let generate = start.elapsed();
        let grid_triangles = 2 * (side - 1) * (side - 1);
        // (epsilon 2 on the 4097^2 grid needs over a million vertices; left out.)
        let epsilons: &[f64] = if levels >= 12 {
            &[20.0, 10.0, 5.0]
        } else {
            &[20.0, 10.0, 5.0, 2.0]
        };
        for &eps in epsilons {
            let start = Instant::now();
            let tin = greedy_tin(&field, eps, usize::MAX).expect("valid");
            let time = start.elapsed();
            let triangles = tin.triangles().len() as u64;
            println!(
                "| {side}^2 | {:.0} ms | {eps} | {:.2} s | {} | {} | {} | {:.1}x | {:.3} |",
                generate.as_secs_f64() * 1e3,
                time.as_secs_f64(),
                tin.vertices().len(),
                triangles,
                grid_triangles,
                grid_triangles as f64 / triangles as f64,
                tin.max_error()
            );
        }
    }
    println!();
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    curves();
    surfaces();
    terrains(if quick { &[8, 10] } else { &[8, 10, 12] });
}
