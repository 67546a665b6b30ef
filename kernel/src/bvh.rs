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
//! Speed: the triangles' boxes and centroids move with the partition (contiguous passes), one
//! pass bins all three axes, the children's bounds are gathered while partitioning, the SAH
//! sweep skips planes next to empty bins (they never win), and the top levels' halves are
//! built on separate threads (`std::thread::scope`). None of this changes the tree: it is the
//! same node for node on any number of threads (`the_tree_does_not_depend_on_the_threads`).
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

/// One triangle during the build: its box, its centroid and its index, moved as the ranges
/// are partitioned, so every pass over a range reads contiguous memory.
#[derive(Clone, Copy)]
struct Prim {
    bounds: Aabb,
    centroid: Vec3,
    index: u32,
}

/// One SAH split candidate.
#[derive(Clone, Copy)]
struct Split {
    cost: f64,
    axis: usize,
    bin: usize,
}

/// The centroid bins of the three axes, reused from node to node.
struct Bins {
    counts: [Vec<u32>; 3],
    boxes: [Vec<Aabb>; 3],
    right_area: Vec<f64>,
    right_count: Vec<u32>,
}

impl Bins {
    fn new(k: usize) -> Self {
        Self {
            counts: std::array::from_fn(|_| vec![0; k]),
            boxes: std::array::from_fn(|_| vec![Aabb::EMPTY; k]),
            right_area: vec![0.0; k],
            right_count: vec![0; k],
        }
    }
}

/// The best binned-SAH split of `prims` (centroids inside `cbox`), or `None` when every axis
/// has zero centroid extent. One pass bins the range on all three axes.
fn best_split(
    prims: &[Prim],
    cbox: Aabb,
    node_area: f64,
    o: &BvhOptions,
    bins: &mut Bins,
) -> Option<Split> {
    let k = o.bins as usize;
    // Centroids are finite (checked by `build`), so `hi <= lo` also covers zero extent.
    let live: [bool; 3] = std::array::from_fn(|a| cbox.max[a] > cbox.min[a]);
    let scale: [f32; 3] = std::array::from_fn(|a| k as f32 / (cbox.max[a] - cbox.min[a]));
    for axis in 0..3 {
        bins.counts[axis].fill(0);
        bins.boxes[axis].fill(Aabb::EMPTY);
    }
    for p in prims {
        for axis in 0..3 {
            if live[axis] {
                let b = bin_of(p.centroid[axis], cbox.min[axis], scale[axis], k);
                bins.counts[axis][b] += 1;
                bins.boxes[axis][b] = bins.boxes[axis][b].union(p.bounds);
            }
        }
    }
    let mut best: Option<Split> = None;
    for axis in (0..3).filter(|&a| live[a]) {
        let (counts, boxes) = (&bins.counts[axis], &bins.boxes[axis]);
        // Sweep from the right: area and count of bins b.. for every split plane b (an
        // empty bin changes neither, so its area is not recomputed).
        let (mut acc, mut n, mut area) = (Aabb::EMPTY, 0, 0.0);
        for b in (1..k).rev() {
            if counts[b] > 0 {
                acc = acc.union(boxes[b]);
                n += counts[b];
                area = acc.area();
            }
            bins.right_area[b] = area;
            bins.right_count[b] = n;
        }
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for b in 1..k {
            // The plane after an empty bin splits the range as the plane before it did, at
            // the same cost, which never wins a strict comparison: skip it.
            if counts[b - 1] == 0 {
                continue;
            }
            acc = acc.union(boxes[b - 1]);
            n += counts[b - 1];
            let right = bins.right_count[b];
            if right == 0 {
                continue;
            }
            let cost = f64::from(o.traversal_cost)
                + f64::from(o.intersection_cost)
                    * (acc.area() * f64::from(n) + bins.right_area[b] * f64::from(right))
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

/// The box and the centroid box of a range.
type Bounds = (Aabb, Aabb);

fn bounds_of(prims: &[Prim]) -> Bounds {
    prims.iter().fold((Aabb::EMPTY, Aabb::EMPTY), |(b, c), p| {
        (b.union(p.bounds), c.grow(p.centroid))
    })
}

/// Splits `prims` in two non-empty halves; returns the size of the first and the bounds of
/// both halves (gathered while partitioning, so the children need no pass of their own).
fn partition(
    prims: &mut [Prim],
    cbox: Aabb,
    split: Option<Split>,
    o: &BvhOptions,
) -> (usize, [Bounds; 2]) {
    if let Some(s) = split {
        let (lo, hi) = (cbox.min[s.axis], cbox.max[s.axis]);
        let scale = o.bins as f32 / (hi - lo);
        let mut i = 0;
        let mut sides = [(Aabb::EMPTY, Aabb::EMPTY); 2];
        for j in 0..prims.len() {
            let p = prims[j];
            let left = bin_of(p.centroid[s.axis], lo, scale, o.bins as usize) < s.bin;
            let side = &mut sides[usize::from(!left)];
            *side = (side.0.union(p.bounds), side.1.grow(p.centroid));
            if left {
                prims.swap(i, j);
                i += 1;
            }
        }
        return (i, sides);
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
    let mid = prims.len() / 2;
    prims.select_nth_unstable_by(mid, |a, b| {
        a.centroid[axis]
            .total_cmp(&b.centroid[axis])
            .then(a.index.cmp(&b.index))
    });
    let (left, right) = prims.split_at(mid);
    (mid, [bounds_of(left), bounds_of(right)])
}

/// The build's triangles: box, centroid and index of each.
fn prims_of(triangles: &[[Vec3; 3]]) -> Vec<Prim> {
    triangles
        .iter()
        .zip(0_u32..)
        .map(|(t, index)| {
            let bounds = Aabb::of_triangle(t);
            Prim {
                bounds,
                centroid: (bounds.min + bounds.max) * 0.5,
                index,
            }
        })
        .collect()
}

/// A subtree before flattening: its nodes (root first, children indices into the same list)
/// and their boxes.
type Subtree = (Vec<BuildNode>, Vec<Aabb>);

/// Ranges below this many triangles are built on one thread.
const PARALLEL_MIN: usize = 1 << 15;

/// Whether the range `prims` (at `depth`, with `bounds`) becomes a leaf (`None`) or is split:
/// then it is partitioned and the size of its first half and both halves' bounds are returned.
fn split_range(
    prims: &mut [Prim],
    depth: u32,
    (bbox, cbox): Bounds,
    o: &BvhOptions,
    bins: &mut Bins,
) -> Option<(usize, [Bounds; 2])> {
    let n = prims.len();
    let leaf_cost = f64::from(o.intersection_cost) * n as f64;
    let fits = n <= o.max_leaf_size as usize;
    // A range of one triangle is a leaf whatever the split would cost.
    let split = if depth < SAH_DEPTH_LIMIT && n > 1 {
        best_split(prims, cbox, bbox.area(), o, bins)
    } else {
        None
    };
    let leaf = n <= 1 || (fits && split.is_none_or(|s| leaf_cost <= s.cost));
    (!leaf).then(|| partition(prims, cbox, split, o))
}

/// The subtree of `prims` (slots `offset..` of the order), its top `parallel_levels` levels
/// split over two threads each. The tree does not depend on the number of threads: each
/// range is split by the same rule wherever it is built.
fn build_node(
    prims: &mut [Prim],
    offset: usize,
    depth: u32,
    bounds: Bounds,
    o: &BvhOptions,
    parallel_levels: u32,
) -> Subtree {
    if parallel_levels == 0 || prims.len() < PARALLEL_MIN {
        return build_serial(prims, offset, depth, bounds, o);
    }
    let mut bins = Bins::new(o.bins as usize);
    let Some((size, [lb, rb])) = split_range(prims, depth, bounds, o, &mut bins) else {
        return build_serial(prims, offset, depth, bounds, o);
    };
    let (left, right) = prims.split_at_mut(size);
    let ((lt, lbox), (rt, rbox)) = std::thread::scope(|scope| {
        let l = scope.spawn(|| build_node(left, offset, depth + 1, lb, o, parallel_levels - 1));
        let r = build_node(right, offset + size, depth + 1, rb, o, parallel_levels - 1);
        (l.join().unwrap_or_else(|e| std::panic::resume_unwind(e)), r)
    });
    // Graft: the root, then the left subtree's nodes, then the right one's, indices shifted.
    let shift = |nodes: Vec<BuildNode>, by: usize| {
        nodes.into_iter().map(move |node| match node {
            BuildNode::Inner { children } => BuildNode::Inner {
                children: children.map(|c| c + by),
            },
            leaf => leaf,
        })
    };
    let right_root = 1 + lt.len();
    let mut tree = vec![BuildNode::Inner {
        children: [1, right_root],
    }];
    tree.extend(shift(lt, 1));
    tree.extend(shift(rt, right_root));
    let mut boxes = vec![bounds.0];
    boxes.extend(lbox);
    boxes.extend(rbox);
    (tree, boxes)
}

/// The subtree of `prims` (slots `offset..` of the order) on this thread, top down with an
/// explicit work list.
fn build_serial(
    prims: &mut [Prim],
    offset: usize,
    depth: u32,
    bounds: Bounds,
    o: &BvhOptions,
) -> Subtree {
    let mut bins = Bins::new(o.bins as usize);
    let mut tree: Vec<BuildNode> = vec![BuildNode::Leaf { first: 0, count: 0 }];
    let mut boxes: Vec<Aabb> = vec![Aabb::EMPTY];
    // (node slot, first, end, depth, bounds), first and end relative to `prims`.
    let mut work = vec![(0_usize, 0_usize, prims.len(), depth, bounds)];
    while let Some((slot, first, end, depth, bounds)) = work.pop() {
        boxes[slot] = bounds.0;
        let Some((size, [left, right])) =
            split_range(&mut prims[first..end], depth, bounds, o, &mut bins)
        else {
            tree[slot] = BuildNode::Leaf {
                first: (offset + first) as u32,
                count: (end - first) as u32,
            };
            continue;
        };
        let mid = first + size;
        let children = [tree.len(), tree.len() + 1];
        tree.extend([
            BuildNode::Leaf { first: 0, count: 0 },
            BuildNode::Leaf { first: 0, count: 0 },
        ]);
        boxes.extend([Aabb::EMPTY, Aabb::EMPTY]);
        tree[slot] = BuildNode::Inner { children };
        work.push((children[1], mid, end, depth + 1, right));
        work.push((children[0], first, mid, depth + 1, left));
    }
    (tree, boxes)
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
    let mut prims = prims_of(triangles);
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    let bounds = bounds_of(&prims);
    let (tree, boxes) = build_node(
        &mut prims,
        0,
        0,
        bounds,
        options,
        threads.next_power_of_two().trailing_zeros(),
    );
    let mut bvh = flatten(&tree, &boxes, options);
    bvh.order = prims.iter().map(|p| p.index).collect();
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
    fn the_tree_does_not_depend_on_the_threads() {
        // Ranges of at least PARALLEL_MIN triangles are split over threads: two and four
        // threads' worth of levels give the tree and order of one thread, node for node.
        let tris = soup(3 * PARALLEL_MIN, 11, 1.0, Vec3::ZERO);
        let o = BvhOptions::default();
        let flat = |levels: u32| {
            let mut prims = prims_of(&tris);
            let bounds = bounds_of(&prims);
            let (tree, boxes) = build_node(&mut prims, 0, 0, bounds, &o, levels);
            let mut bvh = flatten(&tree, &boxes, &o);
            bvh.order = prims.iter().map(|p| p.index).collect();
            bvh
        };
        let one = flat(0);
        assert!(one.nodes.len() > 1000);
        for levels in [1, 2] {
            let many = flat(levels);
            assert_eq!(many.order, one.order, "{levels} levels");
            assert_eq!(many.nodes, one.nodes, "{levels} levels");
            assert_eq!(many.stats, one.stats, "{levels} levels");
        }
        assert_eq!(check_tree(&one, &tris).len(), tris.len());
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
