//! Bounding volume hierarchy over triangles for the ray tracer (DESIGN §4, course VIII.4.4:
//! the only geometric query ray tracing needs is "which object does this half-line meet
//! first", and a BVH answers it in about `O(log n)` box and triangle tests).
//!
//! Build: top-down binned SAH (Wald 2007, "On fast construction of SAH-based bounding volume
//! hierarchies"). A range of triangles is split along one of the three axes at one of
//! `bins - 1` planes between centroid bins, choosing the split that minimises the surface area
//! heuristic
//! `C = C_trav + C_isect (A(L) n_L + A(R) n_R) / A(N)` (MacDonald and Booth 1990); it becomes
//! a leaf when `C_isect n <= C` and `n <= max_leaf_size`, and is always split while
//! `n > max_leaf_size` (the leaf-size limit). Below depth [`SAH_DEPTH_LIMIT`] the builder
//! falls back to object-median splits, so the depth never exceeds [`MAX_DEPTH`] and the GPU's
//! fixed traversal stack ([`TRAVERSAL_STACK`] entries) cannot overflow.
//!
//! Layout: the binary tree is flattened in depth-first order into [`BvhNode`]s that hold both
//! children's boxes (Aila and Laine 2009, "Understanding the efficiency of ray traversal on
//! GPUs"), so one 64-byte fetch gives everything needed to test and order the two children.
//! Leaves are not nodes: a child word with [`child::LEAF`] set names a contiguous run of
//! triangles in [`Bvh::order`]. Node 0 is the root; a tree that is a single leaf (or empty)
//! still has one root node whose second child is an empty leaf with an inverted box.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// Most triangles in a leaf (the count is packed into four bits of the child word).
pub const MAX_LEAF_SIZE: u32 = 15;

/// Most triangles a BVH indexes (the first index is packed into 27 bits of the child word).
pub const MAX_TRIANGLES: usize = 1 << 27;

/// Depth from which the builder splits at the object median instead of by SAH.
pub const SAH_DEPTH_LIMIT: u32 = 32;

/// Largest possible tree depth (root at depth 0, leaves counted): the SAH part is at most
/// [`SAH_DEPTH_LIMIT`] deep and median splits of at most `2^27` triangles add at most 27.
pub const MAX_DEPTH: u32 = SAH_DEPTH_LIMIT + 27;

/// Entries of the traversal stack (CPU and GPU): ordered traversal pushes at most one entry
/// per level, and no tree is deeper than [`MAX_DEPTH`].
pub const TRAVERSAL_STACK: usize = 64;

/// Child words of a [`BvhNode`]: an internal child is the index of its node; a leaf child has
/// bit 31 set, its triangle count in bits 27..31 and its first slot of [`Bvh::order`] in bits
/// 0..27. Mirrors `CHILD_*` in `shaders/raytrace/raytrace.glsl`.
pub mod child {
    /// Leaf flag.
    pub const LEAF: u32 = 1 << 31;
    /// Shift of the triangle count.
    pub const COUNT_SHIFT: u32 = 27;
    /// Mask of the first triangle slot.
    pub const FIRST_MASK: u32 = (1 << COUNT_SHIFT) - 1;

    /// The child word of a leaf over slots `first .. first + count` (`count <= 15`).
    #[must_use]
    pub fn leaf(first: u32, count: u32) -> u32 {
        LEAF | (count << COUNT_SHIFT) | (first & FIRST_MASK)
    }

    /// Whether a child word names a leaf.
    #[must_use]
    pub fn is_leaf(word: u32) -> bool {
        word & LEAF != 0
    }

    /// First triangle slot of a leaf word.
    #[must_use]
    pub fn first(word: u32) -> u32 {
        word & FIRST_MASK
    }

    /// Triangle count of a leaf word.
    #[must_use]
    pub fn count(word: u32) -> u32 {
        (word & !LEAF) >> COUNT_SHIFT
    }
}

/// Axis-aligned bounding box. The empty box has `min = +MAX` and `max = -MAX` (inverted), so
/// growing it by any point gives that point's box and ray tests against it always miss.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty (inverted) box.
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::MAX),
        max: Vec3::splat(-f32::MAX),
    };

    /// The box of a triangle.
    #[must_use]
    pub fn of_triangle(t: &[Vec3; 3]) -> Aabb {
        Aabb {
            min: t[0].min(t[1]).min(t[2]),
            max: t[0].max(t[1]).max(t[2]),
        }
    }

    /// The smallest box holding both.
    #[must_use]
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// The smallest box holding `self` and `p`.
    #[must_use]
    pub fn grow(self, p: Vec3) -> Aabb {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// Whether the box holds no point.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// Surface area `2 (dx dy + dy dz + dz dx)` in f64; 0 for the empty box.
    #[must_use]
    pub fn area(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        let d = (self.max - self.min).as_dvec3();
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// Whether `p` lies in the closed box.
    #[must_use]
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
}

/// A flattened internal node holding both children's boxes (GLSL `BvhNode` in
/// `shaders/raytrace/raytrace.glsl`, std430, 64 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct BvhNode {
    /// Left child's box, smallest corner.
    pub left_min: [f32; 3],
    /// Left child word (see [`child`]).
    pub left: u32,
    /// Left child's box, largest corner.
    pub left_max: [f32; 3],
    /// Right child word.
    pub right: u32,
    /// Right child's box, smallest corner.
    pub right_min: [f32; 3],
    /// Padding.
    pub pad0: u32,
    /// Right child's box, largest corner.
    pub right_max: [f32; 3],
    /// Padding.
    pub pad1: u32,
}

impl BvhNode {
    /// Box of child `side` (0 left, 1 right).
    #[must_use]
    pub fn child_box(&self, side: usize) -> Aabb {
        let (lo, hi) = if side == 0 {
            (self.left_min, self.left_max)
        } else {
            (self.right_min, self.right_max)
        };
        Aabb {
            min: Vec3::from_array(lo),
            max: Vec3::from_array(hi),
        }
    }
}

/// Build parameters, with the usual defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhOptions {
    /// Leaf-size limit, 1 ..= [`MAX_LEAF_SIZE`] (default 4).
    pub max_leaf_size: u32,
    /// Centroid bins per axis, 2 ..= 256 (default 32).
    pub bins: u32,
    /// SAH cost of one traversal step, relative to one triangle test (default 1).
    pub traversal_cost: f32,
    /// SAH cost of one ray-triangle test (default 1).
    pub intersection_cost: f32,
}

impl Default for BvhOptions {
    fn default() -> Self {
        Self {
            max_leaf_size: 4,
            bins: 32,
            traversal_cost: 1.0,
            intersection_cost: 1.0,
        }
    }
}

/// Statistics of a built tree.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BvhStats {
    /// SAH cost of the whole tree:
    /// `sum over internal nodes C_trav A(n) / A(root) + sum over leaves C_isect n_leaf A(leaf) / A(root)`.
    pub sah_cost: f64,
    /// Depth of the deepest leaf (the root's children have depth 1).
    pub depth: u32,
    /// Internal nodes (the length of [`Bvh::nodes`]).
    pub nodes: u32,
    /// Non-empty leaves.
    pub leaves: u32,
    /// Most triangles in one leaf.
    pub max_leaf_triangles: u32,
    /// Triangles indexed.
    pub triangles: u32,
    /// Wall-clock build time in seconds (measured by [`build`] with `std::time`).
    pub build_seconds: f64,
}

/// A built, flattened BVH.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    /// Internal nodes, root first.
    pub nodes: Vec<BvhNode>,
    /// The scene triangle index stored in each leaf slot: leaf `(first, count)` holds
    /// triangles `order[first .. first + count]`.
    pub order: Vec<u32>,
    /// Statistics.
    pub stats: BvhStats,
}

/// Why a BVH cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BvhError {
    /// More triangles than the child words can address.
    #[error("{count} triangles exceed the BVH limit of {limit}")]
    TooManyTriangles {
        /// Triangles given.
        count: usize,
        /// [`MAX_TRIANGLES`].
        limit: usize,
    },
    /// A triangle has a vertex that is not finite.
    #[error("triangle {triangle} has a vertex that is not finite")]
    NonFinite {
        /// The triangle.
        triangle: usize,
    },
    /// A build option is out of its range.
    #[error("BVH option {what} = {value} is outside {range}")]
    Option {
        /// The option.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The accepted range.
        range: &'static str,
    },
}

fn check_options(o: &BvhOptions) -> Result<(), BvhError> {
    let bad = |what, value: f64, range| Err(BvhError::Option { what, value, range });
    if !(1..=MAX_LEAF_SIZE).contains(&o.max_leaf_size) {
        return bad("max_leaf_size", f64::from(o.max_leaf_size), "1..=15");
    }
    if !(2..=256).contains(&o.bins) {
        return bad("bins", f64::from(o.bins), "2..=256");
    }
    for (what, v) in [
        ("traversal_cost", o.traversal_cost),
        ("intersection_cost", o.intersection_cost),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return bad(what, f64::from(v), "finite and > 0");
        }
    }
    Ok(())
}

/// A node of the binary tree before flattening.
enum BuildNode {
    Leaf { first: u32, count: u32 },
    Inner { children: [usize; 2] },
}

/// Per-triangle data of the build.
struct Prims {
    bounds: Vec<Aabb>,
    centroids: Vec<Vec3>,
}

/// One SAH split candidate.
#[derive(Clone, Copy)]
struct Split {
    cost: f64,
    axis: usize,
    bin: usize,
}

/// The best binned-SAH split of `refs` (centroids inside `cbox`), or `None` when every axis
/// has zero centroid extent.
fn best_split(
    prims: &Prims,
    refs: &[u32],
    cbox: Aabb,
    node_area: f64,
    o: &BvhOptions,
) -> Option<Split> {
    let k = o.bins as usize;
    let mut best: Option<Split> = None;
    for axis in 0..3 {
        let (lo, hi) = (cbox.min[axis], cbox.max[axis]);
        // Centroids are finite (checked by `build`), so this also covers zero extent.
        if hi <= lo {
            continue;
        }
        let scale = k as f32 / (hi - lo);
        let mut counts = vec![0_u32; k];
        let mut boxes = vec![Aabb::EMPTY; k];
        for &r in refs {
            let b = bin_of(prims.centroids[r as usize][axis], lo, scale, k);
            counts[b] += 1;
            boxes[b] = boxes[b].union(prims.bounds[r as usize]);
        }
        // Sweep from the right: area and count of bins b.. for every split plane b.
        let mut right_area = vec![0.0_f64; k];
        let mut right_count = vec![0_u32; k];
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for b in (1..k).rev() {
            acc = acc.union(boxes[b]);
            n += counts[b];
            right_area[b] = acc.area();
            right_count[b] = n;
        }
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for b in 1..k {
            acc = acc.union(boxes[b - 1]);
            n += counts[b - 1];
            if n == 0 || right_count[b] == 0 {
                continue;
            }
            let cost = f64::from(o.traversal_cost)
                + f64::from(o.intersection_cost)
                    * (acc.area() * f64::from(n) + right_area[b] * f64::from(right_count[b]))
                    / node_area.max(f64::MIN_POSITIVE);
            if best.is_none_or(|s| cost < s.cost) {
                best = Some(Split { cost, axis, bin: b });
            }
        }
    }
    best
}

fn bin_of(c: f32, lo: f32, scale: f32, k: usize) -> usize {
    (((c - lo) * scale) as usize).min(k - 1)
}

/// Splits `refs` in two non-empty halves; returns the size of the first.
fn partition(
    prims: &Prims,
    refs: &mut [u32],
    cbox: Aabb,
    split: Option<Split>,
    o: &BvhOptions,
) -> usize {
    if let Some(s) = split {
        let (lo, hi) = (cbox.min[s.axis], cbox.max[s.axis]);
        let scale = o.bins as f32 / (hi - lo);
        let mut i = 0;
        for j in 0..refs.len() {
            if bin_of(
                prims.centroids[refs[j] as usize][s.axis],
                lo,
                scale,
                o.bins as usize,
            ) < s.bin
            {
                refs.swap(i, j);
                i += 1;
            }
        }
        return i;
    }
    // Object median along the widest centroid axis (ties broken by triangle index, so the
    // result does not depend on the order of the range).
    let extent = cbox.max - cbox.min;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = refs.len() / 2;
    refs.select_nth_unstable_by(mid, |&a, &b| {
        let (ca, cb) = (
            prims.centroids[a as usize][axis],
            prims.centroids[b as usize][axis],
        );
        ca.total_cmp(&cb).then(a.cmp(&b))
    });
    mid
}

/// Builds a BVH over `triangles` (world-space vertices).
///
/// # Errors
/// Invalid options, a non-finite vertex, or more than [`MAX_TRIANGLES`] triangles.
pub fn build(triangles: &[[Vec3; 3]], options: &BvhOptions) -> Result<Bvh, BvhError> {
    let start = std::time::Instant::now();
    check_options(options)?;
    if triangles.len() > MAX_TRIANGLES {
        return Err(BvhError::TooManyTriangles {
            count: triangles.len(),
            limit: MAX_TRIANGLES,
        });
    }
    if let Some(t) = triangles
        .iter()
        .position(|t| t.iter().any(|v| !v.is_finite()))
    {
        return Err(BvhError::NonFinite { triangle: t });
    }
    let bounds: Vec<Aabb> = triangles.iter().map(Aabb::of_triangle).collect();
    let centroids: Vec<Vec3> = bounds.iter().map(|b| (b.min + b.max) * 0.5).collect();
    let prims = Prims { bounds, centroids };
    let mut refs: Vec<u32> = (0..triangles.len() as u32).collect();

    // Top-down build with an explicit work list: (node slot, first, end, depth).
    let mut tree: Vec<BuildNode> = vec![BuildNode::Leaf { first: 0, count: 0 }];
    let mut boxes: Vec<Aabb> = vec![Aabb::EMPTY];
    let mut work = vec![(0_usize, 0_usize, refs.len(), 0_u32)];
    while let Some((slot, first, end, depth)) = work.pop() {
        let range = &mut refs[first..end];
        let (bbox, cbox) = range.iter().fold((Aabb::EMPTY, Aabb::EMPTY), |(b, c), &r| {
            (
                b.union(prims.bounds[r as usize]),
                c.grow(prims.centroids[r as usize]),
            )
        });
        boxes[slot] = bbox;
        let n = range.len();
        let leaf_cost = f64::from(options.intersection_cost) * n as f64;
        let split = if depth < SAH_DEPTH_LIMIT {
            best_split(&prims, range, cbox, bbox.area(), options)
        } else {
            None
        };
        let fits = n <= options.max_leaf_size as usize;
        let leaf = n <= 1 || (fits && split.is_none_or(|s| leaf_cost <= s.cost));
        if leaf {
            tree[slot] = BuildNode::Leaf {
                first: first as u32,
                count: n as u32,
            };
            continue;
        }
        let mid = first + partition(&prims, range, cbox, split, options);
        let children = [tree.len(), tree.len() + 1];
        tree.extend([
            BuildNode::Leaf { first: 0, count: 0 },
            BuildNode::Leaf { first: 0, count: 0 },
        ]);
        boxes.extend([Aabb::EMPTY, Aabb::EMPTY]);
        tree[slot] = BuildNode::Inner { children };
        work.push((children[1], mid, end, depth + 1));
        work.push((children[0], first, mid, depth + 1));
    }
    let mut bvh = flatten(&tree, &boxes, options);
    bvh.order = refs;
    bvh.stats.triangles = triangles.len() as u32;
    bvh.stats.build_seconds = start.elapsed().as_secs_f64();
    Ok(bvh)
}

/// Flattens the binary tree depth first into two-box nodes and gathers the statistics.
fn flatten(tree: &[BuildNode], boxes: &[Aabb], o: &BvhOptions) -> Bvh {
    let mut bvh = Bvh::default();
    let root_area = boxes[0].area().max(f64::MIN_POSITIVE);
    let root_children = match tree[0] {
        BuildNode::Inner { children } => children,
        // A single leaf (or nothing): the root node holds it beside an empty leaf.
        BuildNode::Leaf { .. } => [0, usize::MAX],
    };
    // Work list of (internal build node's children, flat node index, depth of the children).
    bvh.nodes.push(BvhNode::default());
    let mut work = vec![(root_children, 0_usize, 1_u32)];
    bvh.stats.sah_cost = f64::from(o.traversal_cost) * boxes[0].area() / root_area;
    while let Some((children, flat, depth)) = work.pop() {
        let mut words = [0_u32; 2];
        let mut child_boxes = [Aabb::EMPTY; 2];
        for side in 0..2 {
            let c = children[side];
            if c == usize::MAX {
                words[side] = child::leaf(0, 0);
                continue;
            }
            child_boxes[side] = boxes[c];
            let area = boxes[c].area() / root_area;
            match tree[c] {
                BuildNode::Leaf { first, count } => {
                    words[side] = child::leaf(first, count);
                    if count > 0 {
                        bvh.stats.leaves += 1;
                        bvh.stats.depth = bvh.stats.depth.max(depth);
                        bvh.stats.max_leaf_triangles = bvh.stats.max_leaf_triangles.max(count);
                    }
                    bvh.stats.sah_cost += f64::from(o.intersection_cost) * f64::from(count) * area;
                }
                BuildNode::Inner { children: grand } => {
                    words[side] = bvh.nodes.len() as u32;
                    bvh.stats.sah_cost += f64::from(o.traversal_cost) * area;
                    bvh.nodes.push(BvhNode::default());
                    work.push((grand, words[side] as usize, depth + 1));
                }
            }
        }
        let [l, r] = child_boxes;
        bvh.nodes[flat] = BvhNode {
            left_min: l.min.to_array(),
            left: words[0],
            left_max: l.max.to_array(),
            right: words[1],
            right_min: r.min.to_array(),
            pad0: 0,
            right_max: r.max.to_array(),
            pad1: 0,
        };
    }
    bvh.stats.nodes = bvh.nodes.len() as u32;
    bvh
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `n` small triangles in the cube `offset + 10 scale [-1, 1]^3`.
    fn soup(n: usize, seed: u32, scale: f32, offset: Vec3) -> Vec<[Vec3; 3]> {
        let mut s = seed.max(1);
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            s as f32 / u32::MAX as f32 * 2.0 - 1.0
        };
        (0..n)
            .map(|_| {
                let c = Vec3::new(next(), next(), next()) * 10.0;
                [
                    c,
                    c + Vec3::new(next(), next(), next()) * 0.3,
                    c + Vec3::new(next(), next(), next()) * 0.3,
                ]
                .map(|v| offset + v * scale)
            })
            .collect()
    }

    /// Walks the tree and checks that every child box holds its triangles and sub-boxes;
    /// returns every slot reached.
    fn check_tree(bvh: &Bvh, tris: &[[Vec3; 3]]) -> Vec<u32> {
        let mut seen = Vec::new();
        let mut work = vec![0_u32];
        while let Some(n) = work.pop() {
            let node = bvh.nodes[n as usize];
            for (side, word) in [node.left, node.right].into_iter().enumerate() {
                let b = node.child_box(side);
                if child::is_leaf(word) {
                    for slot in child::first(word)..child::first(word) + child::count(word) {
                        seen.push(slot);
                        let t = &tris[bvh.order[slot as usize] as usize];
                        assert!(t.iter().all(|v| b.contains(*v)), "leaf box misses a vertex");
                    }
                } else {
                    let c = bvh.nodes[word as usize];
                    for s in 0..2 {
                        let cb = c.child_box(s);
                        assert!(
                            cb.is_empty() || (b.contains(cb.min) && b.contains(cb.max)),
                            "child box outside parent"
                        );
                    }
                    work.push(word);
                }
            }
        }
        seen
    }

    proptest! {
        // A case takes about a millisecond: 512 of them, at scales from 1e-4 to 1e6 and
        // offsets up to +-1e7 (where f32 quantizes the soup into coincident and degenerate
        // triangles).
        #![proptest_config(ProptestConfig::with_cases(512))]
        #[test]
        fn every_triangle_is_in_exactly_one_leaf_inside_its_box(
            n in 0_usize..600,
            seed in 1_u32..10_000,
            leaf in 1_u32..=15,
            exponent in -4_i32..=6,
            offset in prop::array::uniform3(-1.0e7_f32..1.0e7),
            centred in any::<bool>(),
        ) {
            let offset = if centred { Vec3::ZERO } else { Vec3::from_array(offset) };
            let tris = soup(n, seed, 10.0_f32.powi(exponent), offset);
            let bvh = build(&tris, &BvhOptions { max_leaf_size: leaf, ..BvhOptions::default() }).unwrap();
            let mut seen = check_tree(&bvh, &tris);
            seen.sort_unstable();
            prop_assert_eq!(seen, (0..n as u32).collect::<Vec<_>>());
            let mut order = bvh.order.clone();
            order.sort_unstable();
            prop_assert_eq!(order, (0..n as u32).collect::<Vec<_>>());
            prop_assert!(bvh.stats.max_leaf_triangles <= leaf);
            prop_assert!(bvh.stats.depth <= MAX_DEPTH);
        }
    }

    #[test]
    fn leaf_size_limit_holds_for_identical_triangles() {
        // Every centroid equal: no SAH split exists, the median fallback must still split.
        let t = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let bvh = build(&vec![t; 1000], &BvhOptions::default()).unwrap();
        assert!(bvh.stats.max_leaf_triangles <= 4);
        assert_eq!(check_tree(&bvh, &vec![t; 1000]).len(), 1000);
        assert!(bvh.stats.depth <= MAX_DEPTH);
    }

    #[test]
    fn depth_stays_bounded_for_a_geometric_series() {
        // Triangles at x = 2^-i: SAH peels one off per level; the median fallback caps depth.
        let tris: Vec<[Vec3; 3]> = (0..3000)
            .map(|i| {
                let x = 1.0e6 * 0.97_f32.powi(i);
                [
                    Vec3::new(x, 0.0, 0.0),
                    Vec3::new(x, 1.0, 0.0),
                    Vec3::new(x, 0.0, 1.0),
                ]
            })
            .collect();
        let bvh = build(
            &tris,
            &BvhOptions {
                max_leaf_size: 1,
                ..BvhOptions::default()
            },
        )
        .unwrap();
        assert!(bvh.stats.depth <= MAX_DEPTH, "{}", bvh.stats.depth);
        assert_eq!(check_tree(&bvh, &tris).len(), 3000);
    }

    #[test]
    fn sah_beats_a_single_leaf_and_counts_add_up() {
        let tris = soup(5000, 7, 1.0, Vec3::ZERO);
        let bvh = build(&tris, &BvhOptions::default()).unwrap();
        assert!(bvh.stats.sah_cost < 5000.0 / 20.0, "{}", bvh.stats.sah_cost);
        assert_eq!(bvh.stats.nodes as usize, bvh.nodes.len());
        // A full binary tree with L non-empty leaves has L - 1 internal nodes.
        assert_eq!(bvh.stats.leaves, bvh.stats.nodes + 1);
        assert_eq!(bvh.stats.triangles, 5000);
    }

    #[test]
    fn empty_and_single_triangle_trees_have_one_root() {
        let empty = build(&[], &BvhOptions::default()).unwrap();
        assert_eq!(empty.nodes.len(), 1);
        assert_eq!(
            (empty.nodes[0].left, empty.nodes[0].right),
            (child::leaf(0, 0), child::leaf(0, 0))
        );
        let one = build(&[[Vec3::ZERO, Vec3::X, Vec3::Y]], &BvhOptions::default()).unwrap();
        assert_eq!(one.nodes.len(), 1);
        assert_eq!(one.nodes[0].left, child::leaf(0, 1));
        assert!(one.nodes[0].child_box(1).is_empty());
    }

    #[test]
    fn bad_input_is_an_error() {
        let nan = [Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 0.0, 0.0)];
        assert_eq!(
            build(&[nan], &BvhOptions::default()),
            Err(BvhError::NonFinite { triangle: 0 })
        );
        for o in [
            BvhOptions {
                max_leaf_size: 0,
                ..BvhOptions::default()
            },
            BvhOptions {
                max_leaf_size: 16,
                ..BvhOptions::default()
            },
            BvhOptions {
                bins: 1,
                ..BvhOptions::default()
            },
            BvhOptions {
                traversal_cost: f32::NAN,
                ..BvhOptions::default()
            },
        ] {
            assert!(matches!(build(&[], &o), Err(BvhError::Option { .. })));
        }
    }

    #[test]
    fn child_words_round_trip() {
        let w = child::leaf(child::FIRST_MASK, MAX_LEAF_SIZE);
        assert!(child::is_leaf(w));
        assert_eq!(
            (child::first(w), child::count(w)),
            (child::FIRST_MASK, MAX_LEAF_SIZE)
        );
        assert!(!child::is_leaf(12345));
    }

    #[test]
    fn node_is_64_bytes() {
        assert_eq!(std::mem::size_of::<BvhNode>(), 64);
    }
}
