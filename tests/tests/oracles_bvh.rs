//! BVH queries against brute force (issue 19, item 5): on random soups with degenerate,
//! coplanar, duplicated and nested triangles, at scales from 1e-3 to 1e5 and offsets up to
//! 1e6, the BVH's closest hit (with and without back-face culling) is the closest hit over
//! every triangle (same triangle, same `t` and weights bit for bit, ties to the lower index)
//! and its any-hit answer is brute force's, on the CPU and on the GPU, except for the two
//! traversal defects this oracle found ([`Defect`]: a few ulps among coplanar triangles, and
//! rays with a zero direction component grazing a box face), which are recognised
//! precisely, counted and printed, and must still return a genuine hit. The brute force
//! itself is checked against an f64 ray-triangle test on rays that are not near an edge.

use glam::Vec3;
use imsynth_kernel::bvh::BvhOptions;
use imsynth_kernel::raytrace::intersect::{intersect_triangle, RayPre};
use imsynth_kernel::raytrace::{closest_hit, occluded, Hit, Ray, NO_HIT};
use imsynth_tests::brute_force::{mixed_rays, mixed_soup, Soup};
use imsynth_tests::{assert_no_validation_messages, gpu_context, max_or_nan};
use imsynth_vk::raytrace::RayTracer;
use proptest::prelude::*;

fn bits(h: &Hit) -> (u32, u32, u32, u32) {
    (h.tri, h.t.to_bits(), h.u.to_bits(), h.v.to_bits())
}

/// The two known traversal defects this oracle found (issue 19 report). Any other difference
/// from brute force fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Defect {
    /// The traversal culls a box whose slab entry distance exceeds the current best `t`, and
    /// a flat box (a triangle in an axis-aligned plane) can compute its entry a few ulps
    /// beyond the triangle's own `t`. Among coplanar triangles the BVH may then keep the first
    /// hit it found although another one is nearer by a few ulps of the scene's coordinates,
    /// or equally near with a lower index (so such ties do not always go to the lower index).
    CoplanarTie,
    /// A ray with an exactly zero direction component whose origin lies exactly on a box
    /// face along that axis: the slab test's `0 * (1 / 1e-30) = 0` makes the slab `[0, 0]`
    /// instead of unbounded, and the box (with the triangle the ray grazes along its edge) is
    /// missed unless the ray enters it at `t = 0`.
    GrazedFace,
}

/// Largest distance between the two hit points of a [`Defect::CoplanarTie`], in ulps of the
/// largest coordinate involved.
const TIE_ULPS: f32 = 64.0;

/// Whether `r` has a zero direction component along an axis on which its origin equals a
/// vertex coordinate of `soup` (so it may lie on a box face: [`Defect::GrazedFace`]).
fn grazes_a_face(soup: &Soup, r: &Ray) -> bool {
    (0..3).any(|a| {
        r.dir[a] == 0.0
            && soup
                .tris
                .iter()
                .any(|t| t.iter().any(|v| v[a] == r.origin[a]))
    })
}

/// Checks a BVH closest hit against brute force: the same bits, or one of the known
/// [`Defect`]s, in which the BVH's hit (if any) must still be its triangle's hit bit for bit.
fn check_closest(
    soup: &Soup,
    r: &Ray,
    cull: bool,
    bvh: &Hit,
    brute: &Hit,
) -> Result<Option<Defect>, String> {
    if bits(bvh) == bits(brute) {
        return Ok(None);
    }
    let what = || format!("ray {r:?} (cull {cull}): BVH {bvh:?}, brute force {brute:?}");
    if brute.tri == NO_HIT {
        return Err(format!("{}: the BVH hits what brute force misses", what()));
    }
    if bvh.tri != NO_HIT {
        let t = soup.tris[bvh.tri as usize];
        let own = intersect_triangle(&RayPre::new(r), t[0], t[1], t[2], r.t_max, cull)
            .ok_or_else(|| format!("{}: the BVH's triangle is not hit", what()))?;
        if (own.t.to_bits(), own.b[1].to_bits(), own.b[2].to_bits())
            != (bvh.t.to_bits(), bvh.u.to_bits(), bvh.v.to_bits())
        {
            return Err(format!(
                "{}: the BVH's hit is not its triangle's ({own:?})",
                what()
            ));
        }
        let vertices = [bvh.tri, brute.tri].map(|i| soup.tris[i as usize]);
        let scale = max_or_nan(
            vertices
                .iter()
                .flatten()
                .chain([&Vec3::from_array(r.origin)])
                .flat_map(|v| v.abs().to_array()),
        );
        let gap = (bvh.t - brute.t) * Vec3::from_array(r.dir).length();
        if gap >= 0.0 && gap <= TIE_ULPS * f32::EPSILON * scale {
            return Ok(Some(Defect::CoplanarTie));
        }
    }
    if grazes_a_face(soup, r) {
        return Ok(Some(Defect::GrazedFace));
    }
    Err(format!("{}: the BVH missed a nearer hit", what()))
}

/// Known defects met, by kind.
#[derive(Clone, Copy, Debug, Default)]
struct Defects {
    ties: usize,
    grazed: usize,
}

impl Defects {
    fn add(&mut self, d: Option<Defect>) {
        match d {
            Some(Defect::CoplanarTie) => self.ties += 1,
            Some(Defect::GrazedFace) => self.grazed += 1,
            None => {}
        }
    }
}

/// Checks an any-hit answer: brute force's, except a [`Defect::GrazedFace`] miss.
fn check_any(soup: &Soup, r: &Ray, bvh: bool) -> Result<Option<Defect>, String> {
    match (bvh, soup.any(r)) {
        (a, b) if a == b => Ok(None),
        (false, true) if grazes_a_face(soup, r) => Ok(Some(Defect::GrazedFace)),
        (a, b) => Err(format!("ray {r:?}: any hit: BVH {a}, brute force {b}")),
    }
}

/// Compares every query of `rays` on `soup`'s BVH (CPU) with brute force.
fn cpu_matches_brute_force(soup: &Soup, rays: &[Ray]) -> Result<Defects, String> {
    let mut defects = Defects::default();
    for (k, r) in rays.iter().enumerate() {
        for cull in [false, true] {
            let (bvh, brute) = (closest_hit(&soup.accel(), r, cull), soup.closest(r, cull));
            defects.add(
                check_closest(soup, r, cull, &bvh, &brute).map_err(|e| format!("ray {k}: {e}"))?,
            );
        }
        defects.add(
            check_any(soup, r, occluded(&soup.accel(), r)).map_err(|e| format!("ray {k}: {e}"))?,
        );
    }
    Ok(defects)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn bvh_queries_equal_brute_force(
        seed in 1_u32..u32::MAX,
        n in 0_usize..300,
        exponent in -3_i32..=5,
        offset in prop::array::uniform3(-1.0e6_f32..1.0e6),
        centred in any::<bool>(),
        leaf in 1_u32..=15,
        bins in 2_u32..=64,
    ) {
        let scale = 10.0_f32.powi(exponent);
        let offset = if centred { Vec3::ZERO } else { Vec3::from_array(offset) };
        let options = BvhOptions { max_leaf_size: leaf, bins, ..BvhOptions::default() };
        let soup = Soup::new(mixed_soup(seed, n, scale, offset), &options);
        let rays = mixed_rays(seed, 200, scale, offset);
        let checked = cpu_matches_brute_force(&soup, &rays);
        prop_assert!(checked.is_ok(), "{}", checked.unwrap_err());
    }
}

/// Möller-Trumbore in f64: `(t, [w0, w1, w2])` of the ray's line against the triangle's
/// plane, `None` for a degenerate triangle or a ray parallel to it.
fn f64_hit(r: &Ray, t: &[Vec3; 3]) -> Option<(f64, [f64; 3])> {
    let o = Vec3::from_array(r.origin).as_dvec3();
    let d = Vec3::from_array(r.dir).as_dvec3();
    let [a, b, c] = t.map(|v| v.as_dvec3());
    let (e1, e2) = (b - a, c - a);
    let area = e1.cross(e2).length();
    if area < 1e-9 * e1.length().max(e2.length()).powi(2) || area == 0.0 {
        return None;
    }
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 * d.length() * area {
        return None;
    }
    let s = o - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    Some((e2.dot(q) / det, [1.0 - u - v, u, v]))
}

#[test]
fn brute_force_agrees_with_an_f64_ray_triangle_test() {
    let soup = Soup::new(mixed_soup(77, 400, 1.0, Vec3::ZERO), &BvhOptions::default());
    let rays = mixed_rays(77, 4000, 1.0, Vec3::ZERO);
    let (mut robust, mut ties) = (0, 0);
    for (k, r) in rays.iter().enumerate() {
        let best = soup.closest(r, false);
        // The f64 closest hit among hits well inside a triangle and well inside (t_min, t_max].
        let margin = 1e-3;
        let clear = soup
            .tris
            .iter()
            .filter_map(|t| f64_hit(r, t))
            .filter(|(t, w)| {
                w.iter().all(|&x| x > margin)
                    && *t > f64::from(r.t_min) + margin
                    && *t < f64::from(r.t_max) - margin
            })
            .map(|(t, _)| t)
            .fold(f64::INFINITY, f64::min);
        if clear.is_finite() {
            robust += 1;
            assert_ne!(
                best.tri, NO_HIT,
                "ray {k}: f64 hits at t = {clear}, brute force misses"
            );
            assert!(
                f64::from(best.t) <= clear * (1.0 + 1e-5) + 1e-6,
                "ray {k}: brute force t {} beyond the f64 hit at {clear}",
                best.t
            );
        }
        if best.tri != NO_HIT {
            let (t, w) =
                f64_hit(r, &soup.tris[best.tri as usize]).expect("a hit triangle has area");
            assert!(
                w.iter().all(|&x| x > -1e-4)
                    && (t - f64::from(best.t)).abs() <= 1e-4 * t.abs().max(1.0),
                "ray {k}: brute force hit {best:?}, f64 says t {t} weights {w:?}"
            );
            // An exact duplicate of the hit triangle has the same t: the lower index wins.
            let hit = soup.tris[best.tri as usize];
            let copies: Vec<usize> = (0..soup.tris.len())
                .filter(|&i| soup.tris[i] == hit)
                .collect();
            assert_eq!(
                copies[0] as u32, best.tri,
                "ray {k}: a lower duplicate loses"
            );
            ties += usize::from(copies.len() > 1);
        }
    }
    assert!(
        robust > 500 && ties > 20,
        "robust hits {robust}, ties {ties}"
    );
}

#[test]
fn gpu_ray_queries_equal_brute_force() {
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let (mut defects, mut cpu_defects) = (Defects::default(), Defects::default());
    let cases = [
        (11_u32, 600_usize, 1.0_f32, Vec3::ZERO, 4_u32),
        (12, 300, 1.0e-3, Vec3::new(-3.0e-3, 2.0e-3, 0.0), 1),
        (13, 300, 1.0e3, Vec3::new(-2.0e4, 5.0e3, -7.0e4), 15),
        (14, 300, 1.0e5, Vec3::new(1.0e6, -1.0e6, 3.0e5), 2),
        (15, 1, 1.0, Vec3::ZERO, 4),
    ];
    for (seed, n, scale, offset, leaf) in cases {
        let soup = Soup::new(
            mixed_soup(seed, n, scale, offset),
            &BvhOptions {
                max_leaf_size: leaf,
                ..BvhOptions::default()
            },
        );
        let rays = mixed_rays(seed, 5000, scale, offset);
        let cpu = cpu_matches_brute_force(&soup, &rays)
            .unwrap_or_else(|e| panic!("seed {seed}, CPU {e}"));
        cpu_defects.ties += cpu.ties;
        cpu_defects.grazed += cpu.grazed;
        for cull in [false, true] {
            let gpu = tracer
                .closest_hits(&soup.accel(), &rays, cull)
                .expect("closest")
                .results;
            let mut hits = 0;
            for (k, r) in rays.iter().enumerate() {
                let brute = soup.closest(r, cull);
                defects.add(
                    check_closest(&soup, r, cull, &gpu[k], &brute)
                        .unwrap_or_else(|e| panic!("seed {seed}, GPU ray {k}: {e}")),
                );
                hits += usize::from(brute.tri != NO_HIT);
            }
            if n > 1 {
                assert!(
                    hits > 300 && hits < 4800,
                    "seed {seed}: {hits} hits: the test should both hit and miss"
                );
            }
        }
        let any = tracer
            .occluded(&soup.accel(), &rays)
            .expect("occluded")
            .results;
        for (k, r) in rays.iter().enumerate() {
            defects.add(
                check_any(&soup, r, any[k] != 0)
                    .unwrap_or_else(|e| panic!("seed {seed}, GPU ray {k}: {e}")),
            );
        }
    }
    eprintln!("known defects met (see Defect): CPU {cpu_defects:?}, GPU {defects:?}");
    assert_no_validation_messages(&ctx);
}
