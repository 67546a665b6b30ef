//! Ray queries by brute force, the oracle of the BVH (issue 19, item 5): every triangle is
//! tested, in scene order, with the kernel's watertight triangle test, so a BVH query must
//! return exactly the same triangle, `t` and weights (closest hit, ties to the lower scene
//! index) and the same any-hit answer whatever the tree looks like. Plus the random scenes it
//! runs on: triangle soups with degenerate, coplanar, duplicated and nested triangles, at any
//! scale and offset.

use glam::Vec3;
use imsynth_kernel::bvh::{build, Bvh, BvhOptions};
use imsynth_kernel::raytrace::intersect::{intersect_triangle, Accel, RayPre};
use imsynth_kernel::raytrace::{Hit, Ray, RtTriangle, NO_HIT};

/// A BVH over a triangle soup with the triangles in leaf order, as the renderers store them.
#[derive(Clone, Debug)]
pub struct Soup {
    /// The triangles in scene order.
    pub tris: Vec<[Vec3; 3]>,
    /// The built tree.
    pub bvh: Bvh,
    /// The triangles in leaf order.
    pub ordered: Vec<RtTriangle>,
}

impl Soup {
    /// Builds the BVH of `tris` with `options`.
    #[must_use]
    pub fn new(tris: Vec<[Vec3; 3]>, options: &BvhOptions) -> Self {
        let bvh = build(&tris, options).expect("BVH of finite triangles");
        let ordered = RtTriangle::in_leaf_order(&tris, &bvh.order);
        Self { tris, bvh, ordered }
    }

    /// The tree and its triangles.
    #[must_use]
    pub fn accel(&self) -> Accel<'_> {
        Accel {
            nodes: &self.bvh.nodes,
            triangles: &self.ordered,
        }
    }

    /// The closest hit of `ray` over every triangle (back faces skipped when `cull`); ties in
    /// `t` go to the lower scene index.
    #[must_use]
    pub fn closest(&self, ray: &Ray, cull: bool) -> Hit {
        let mut best = Hit {
            t: ray.t_max,
            u: 0.0,
            v: 0.0,
            tri: NO_HIT,
        };
        let r = RayPre::new(ray);
        if !r.valid {
            return best;
        }
        for (i, t) in self.tris.iter().enumerate() {
            if let Some(h) = intersect_triangle(&r, t[0], t[1], t[2], ray.t_max, cull) {
                if h.t < best.t || (h.t == best.t && (i as u32) < best.tri) {
                    best = Hit {
                        t: h.t,
                        u: h.b[1],
                        v: h.b[2],
                        tri: i as u32,
                    };
                }
            }
        }
        best
    }

    /// Whether any triangle cuts `ray`.
    #[must_use]
    pub fn any(&self, ray: &Ray) -> bool {
        let r = RayPre::new(ray);
        r.valid
            && self
                .tris
                .iter()
                .any(|t| intersect_triangle(&r, t[0], t[1], t[2], ray.t_max, false).is_some())
    }
}

/// A deterministic xorshift stream of numbers in `[0, 1)`.
#[derive(Clone, Debug)]
pub struct Stream(u32);

impl Stream {
    /// A stream from `seed` (0 is replaced by 1).
    #[must_use]
    pub fn new(seed: u32) -> Self {
        Self(seed.max(1))
    }

    /// The next number in `[0, 1)`.
    pub fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / (1 << 24) as f32
    }

    /// The next number in `[-1, 1)`.
    pub fn signed(&mut self) -> f32 {
        self.unit() * 2.0 - 1.0
    }

    /// A point in the cube `[-1, 1)^3`.
    pub fn point(&mut self) -> Vec3 {
        Vec3::new(self.signed(), self.signed(), self.signed())
    }

    /// An index below `n`.
    pub fn below(&mut self, n: u32) -> u32 {
        ((self.unit() * n as f32) as u32).min(n - 1)
    }
}

/// `n` triangles in the cube `offset + scale [-1, 1]^3`, of every kind a BVH must handle:
/// small and large triangles, degenerate ones (a repeated vertex, three collinear points, a
/// point), several coplanar triangles in the plane `z = offset.z + scale c`, exact duplicates
/// of earlier triangles, and triangles nested inside the box of an earlier, larger one.
#[must_use]
pub fn mixed_soup(seed: u32, n: usize, scale: f32, offset: Vec3) -> Vec<[Vec3; 3]> {
    let mut s = Stream::new(seed);
    let plane_z = s.signed() * 0.8;
    let mut tris: Vec<[Vec3; 3]> = Vec::with_capacity(n);
    for _ in 0..n {
        let c = s.point();
        let size = if s.unit() < 0.2 { 1.0 } else { 0.15 };
        let mut t = [c, c + s.point() * size, c + s.point() * size];
        match s.below(9) {
            0 => t[2] = t[1],
            1 => t[2] = t[0] + (t[1] - t[0]) * s.unit(),
            2 => t = [c; 3],
            3 | 4 => {
                for v in &mut t {
                    v.z = plane_z;
                }
            }
            5 if !tris.is_empty() => {
                let k = s.below(tris.len() as u32) as usize;
                tris.push(tris[k]);
                continue;
            }
            6 if !tris.is_empty() => {
                // Inside the box of an earlier triangle.
                let k = s.below(tris.len() as u32) as usize;
                let o = tris[k];
                let lo = o[0].min(o[1]).min(o[2]);
                let hi = o[0].max(o[1]).max(o[2]);
                let inside =
                    |s: &mut Stream| lo + (hi - lo) * Vec3::new(s.unit(), s.unit(), s.unit());
                t = [inside(&mut s), inside(&mut s), inside(&mut s)];
            }
            _ => {}
        }
        tris.push(t);
    }
    tris.into_iter()
        .map(|t| t.map(|v| offset + v * scale))
        .collect()
}

/// `n` rays into the cube of [`mixed_soup`]: from inside and outside it, towards random
/// points and along the axes (zero direction components), with finite and infinite `t_max`
/// and a positive `t_min` on some.
#[must_use]
pub fn mixed_rays(seed: u32, n: usize, scale: f32, offset: Vec3) -> Vec<Ray> {
    let mut s = Stream::new(seed ^ 0x5bd1_e995);
    (0..n)
        .map(|k| {
            let o = s.point() * if k % 2 == 0 { 1.0 } else { 3.0 };
            let mut d = s.point() - o * 0.5;
            if k % 5 == 0 {
                let axis = s.below(3) as usize;
                let sign = if s.unit() < 0.5 { -1.0 } else { 1.0 };
                d = Vec3::ZERO;
                d[axis] = sign;
            }
            Ray {
                origin: (offset + o * scale).to_array(),
                t_min: if k % 7 == 0 { 0.3 } else { 0.0 },
                dir: (d * scale).to_array(),
                t_max: if k % 3 == 0 { 1.5 } else { f32::INFINITY },
            }
        })
        .collect()
}
