//! A bounding volume hierarchy over triangles, built with the binned surface
//! area heuristic.
//!
//! Written here rather than taken from the `bvh` crate because that crate's
//! queries return every candidate whose box the ray crosses (allocating a
//! vector per query) with no closest-hit cut-off, and work in nalgebra
//! types; a path tracer needs an allocation-free closest-hit and any-hit
//! traversal in glam types (`obvhs`, measured in `docs/experiments.md`,
//! has slower closest hits on the breakfast room). Build after Wald, "On
//! fast Construction of SAH-based Bounding Volume Hierarchies", IEEE RT
//! 2007 (binned SAH, here over all three axes), the binary tree then
//! collapsed into 4-wide nodes (Wald, Benthin and Boulos, "Getting Rid of
//! Packets", IEEE RT 2008) stored depth first; traversal tests a node's
//! four boxes at once and visits them nearest first, and a leaf's
//! triangles four at a time (the SAH counts a leaf's cost in such blocks).

use glam::{Vec3, Vec4};

use crate::ray::{Ray, ShearedRay, Tri4, TriangleHit};

const BINS: usize = 16;
/// Triangles tested at once ([`Tri4`]); leaves hold a multiple of them.
const LANES: usize = 4;
/// A leaf's triangles unless the SAH splits it further: one [`Tri4`].
const MAX_LEAF: usize = LANES;
/// Binary levels after which a node becomes a leaf (unless it holds more
/// than a leaf can count: then 16 more levels at most).
const MAX_DEPTH: usize = 64;
/// Traversal stack on the thread's stack: enough for 4-wide trees of depth
/// 21 (deeper ones, which only pathological inputs build, get one on the
/// heap).
const SMALL_STACK: usize = 64;
/// Subtrees of at least this many triangles build their two halves in
/// parallel.
const PARALLEL: usize = 4096;

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Bounds {
    /// The empty box (contains nothing; the identity of [`Bounds::union`]).
    pub const EMPTY: Self = Self { min: Vec3::INFINITY, max: Vec3::NEG_INFINITY };

    /// The smallest box containing `self` and `p`.
    #[inline]
    #[must_use]
    pub fn with_point(self, p: Vec3) -> Self {
        Self { min: self.min.min(p), max: self.max.max(p) }
    }

    /// The smallest box containing both.
    #[inline]
    #[must_use]
    pub fn union(self, o: Self) -> Self {
        Self { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    /// Surface area (0 for an empty box).
    #[inline]
    #[must_use]
    pub fn area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// The centre.
    #[inline]
    #[must_use]
    pub fn centre(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }
}

/// Four children's boxes, one coordinate per vector (lane `k` is child
/// `k`), so that one ray meets all four in a few SIMD instructions, and
/// what each child is.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Node {
    /// Lower corners: x, y and z of the four children.
    lo: [Vec4; 3],
    /// Upper corners.
    hi: [Vec4; 3],
    /// An interior child's node index, or a leaf child's first block of
    /// four triangles.
    child: [u32; 4],
    /// A leaf child's number of blocks, 0 for an interior child.
    count: [u16; 4],
    /// Bit `k` set when child `k` exists.
    mask: u32,
}

/// The closest hit found by [`Bvh::intersect`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Index of the triangle in the order given to [`Bvh::build`].
    pub triangle: u32,
    /// Ray parameter and barycentric coordinates.
    pub at: TriangleHit,
}

/// A 4-wide BVH that owns a copy of the triangles in traversal order, in
/// blocks of four that a leaf tests at once.
///
/// Built as a binary SAH tree (subtrees of 4096 triangles or more in
/// parallel on the current rayon pool; the result does not depend on the
/// thread count)
/// and collapsed into nodes of up to four children, opening the child of
/// largest surface area first (the collapse of Wald, Benthin and Boulos,
/// "Getting Rid of Packets", IEEE RT 2008). Traversal tests a node's four
/// boxes at once and visits the children nearest first.
#[derive(Debug, Clone)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// The leaves' triangles, four to a block (a leaf's last block repeats
    /// its first triangle in the lanes it does not fill).
    blocks: Vec<Tri4>,
    /// The triangle of each block lane, in the order given to [`Bvh::build`].
    ids: Vec<[u32; LANES]>,
    /// Number of triangles.
    len: usize,
    bounds: Bounds,
    /// Levels of 4-wide nodes (1 for the root alone).
    depth: usize,
}

struct Item {
    bounds: Bounds,
    centre: Vec3,
    id: u32,
}

/// The binary tree the builder makes, over a contiguous range of the items.
enum Tree {
    Leaf { bounds: Bounds, start: u32, count: u16 },
    Node { bounds: Bounds, kids: Box<(Tree, Tree)> },
}

impl Tree {
    fn bounds(&self) -> &Bounds {
        match self {
            Tree::Leaf { bounds, .. } | Tree::Node { bounds, .. } => bounds,
        }
    }
}

/// A child waiting on the traversal stack: what [`Node::child`] and
/// [`Node::count`] say of it, and where the ray enters its box.
#[derive(Debug, Clone, Copy, Default)]
struct Entry {
    child: u32,
    count: u16,
    near: f32,
}

impl Bvh {
    /// Builds the hierarchy over `triangles` (vertex positions).
    #[must_use]
    pub fn build(triangles: &[[Vec3; 3]]) -> Self {
        let mut items: Vec<Item> = triangles
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let bounds = Bounds::EMPTY.with_point(t[0]).with_point(t[1]).with_point(t[2]);
                Item { bounds, centre: bounds.centre(), id: i as u32 }
            })
            .collect();
        let mut bvh = Self {
            nodes: Vec::new(),
            blocks: Vec::new(),
            ids: Vec::new(),
            len: triangles.len(),
            bounds: Bounds::EMPTY,
            depth: 0,
        };
        if items.is_empty() {
            return bvh;
        }
        let tree = build_tree(&mut items, 0, 0);
        bvh.bounds = *tree.bounds();
        bvh.nodes.reserve(items.len() / 4);
        bvh.blocks.reserve(items.len() / 3);
        bvh.ids.reserve(items.len() / 3);
        let order: Vec<u32> = items.iter().map(|it| it.id).collect();
        let mut leaves = Leaves { order: &order, triangles, blocks: &mut bvh.blocks, ids: &mut bvh.ids };
        bvh.depth = collapse(&tree, &mut bvh.nodes, &mut leaves).1;
        bvh
    }

    /// Number of triangles.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Number of (4-wide) nodes.
    #[must_use]
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Whether there are no triangles.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The box around everything.
    #[must_use]
    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    /// The closest hit with `0 < t < t_max`.
    #[must_use]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_max = t_max;
        self.traverse(ray, t_max, |sheared, block| {
            if let Some((lane, at)) = sheared.intersect4(&self.blocks[block], t_max) {
                t_max = at.t;
                best = Some(Hit { triangle: self.ids[block][lane], at });
            }
            (t_max, false)
        });
        best
    }

    /// Whether anything lies on the ray with `0 < t < t_max` (shadow rays).
    #[must_use]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        let mut hit = false;
        self.traverse(ray, t_max, |sheared, block| {
            hit = sheared.hits4(&self.blocks[block], t_max);
            (t_max, hit)
        });
        hit
    }

    /// Visits the blocks of every leaf whose box the ray enters before
    /// `t_max`, nearest box first. `visit(ray, block)` returns the current
    /// `t_max` and whether to stop.
    #[inline]
    fn traverse(&self, ray: &Ray, t_max: f32, visit: impl FnMut(&ShearedRay, usize) -> (f32, bool)) {
        if self.nodes.is_empty() {
            return;
        }
        // A 4-wide level pops one entry and pushes at most three.
        let need = 3 * self.depth + 1;
        if need <= SMALL_STACK {
            self.traverse_with(&mut [Entry::default(); SMALL_STACK], ray, t_max, visit);
        } else {
            self.traverse_with(&mut vec![Entry::default(); need], ray, t_max, visit);
        }
    }

    #[inline]
    fn traverse_with(
        &self,
        stack: &mut [Entry],
        ray: &Ray,
        t_max: f32,
        mut visit: impl FnMut(&ShearedRay, usize) -> (f32, bool),
    ) {
        let sheared = ShearedRay::new(ray);
        let inv = ray.dir.recip();
        let o = [Vec4::splat(ray.origin.x), Vec4::splat(ray.origin.y), Vec4::splat(ray.origin.z)];
        let inv = [Vec4::splat(inv.x), Vec4::splat(inv.y), Vec4::splat(inv.z)];
        let mut t_max = t_max;
        let mut top = 0usize;
        let mut current = Entry::default();
        loop {
            if current.count > 0 {
                let start = current.child as usize;
                for block in start..start + usize::from(current.count) {
                    let (t, stop) = visit(&sheared, block);
                    if stop {
                        return;
                    }
                    t_max = t;
                }
            } else {
                let node = &self.nodes[current.child as usize];
                // The slab test of each box: min/max written so that a NaN
                // from 0·∞ (a ray in a slab plane) never rejects the box.
                let t0 = |a: usize| (node.lo[a] - o[a]) * inv[a];
                let t1 = |a: usize| (node.hi[a] - o[a]) * inv[a];
                let (x0, x1, y0, y1, z0, z1) = (t0(0), t1(0), t0(1), t1(1), t0(2), t1(2));
                let near = x0.min(x1).max(y0.min(y1)).max(z0.min(z1)).max(Vec4::ZERO);
                let far = x0.max(x1).min(y0.max(y1)).min(z0.max(z1)).min(Vec4::splat(t_max));
                // Robust slab test: widen far by 2γ(3) (Ize, "Robust BVH
                // Ray Traversal", JCGT 2(2), 2013).
                let mut hits = near.cmple(far * WIDEN).bitmask() & node.mask;
                if hits != 0 {
                    let nears = near.to_array();
                    let entry = |k: usize| Entry { child: node.child[k], count: node.count[k], near: nears[k] };
                    let k = hits.trailing_zeros() as usize;
                    hits &= hits - 1;
                    if hits == 0 {
                        // One child: go on with it.
                        current = entry(k);
                        continue;
                    }
                    // Several: their memory is fetched while they are
                    // sorted by entry distance, nearest first.
                    self.prefetch(entry(k));
                    let mut rest = hits;
                    while rest != 0 {
                        self.prefetch(entry(rest.trailing_zeros() as usize));
                        rest &= rest - 1;
                    }
                    let mut sorted = [entry(k); 4];
                    let mut n = 1;
                    while hits != 0 {
                        let e = entry(hits.trailing_zeros() as usize);
                        hits &= hits - 1;
                        let mut j = n;
                        while j > 0 && sorted[j - 1].near > e.near {
                            sorted[j] = sorted[j - 1];
                            j -= 1;
                        }
                        sorted[j] = e;
                        n += 1;
                    }
                    // The others go on the stack, farthest at the bottom.
                    for e in sorted[1..n].iter().rev() {
                        stack[top] = *e;
                        top += 1;
                    }
                    current = sorted[0];
                    continue;
                }
            }
            // The next entry that the ray may still reach before t_max.
            loop {
                if top == 0 {
                    return;
                }
                top -= 1;
                if stack[top].near <= t_max * WIDEN {
                    current = stack[top];
                    break;
                }
            }
        }
    }
}

impl Bvh {
    /// Asks for the cache line that visiting `e` reads first (a hint: a
    /// traversal of a tree larger than the cache waits mostly on memory).
    #[inline(always)]
    fn prefetch(&self, e: Entry) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let p: *const i8 = if e.count > 0 {
                self.blocks.as_ptr().wrapping_add(e.child as usize).cast()
            } else {
                self.nodes.as_ptr().wrapping_add(e.child as usize).cast()
            };
            // SAFETY: a prefetch reads nothing and cannot fault, whatever the address.
            #[allow(unsafe_code)]
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(p);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = e;
    }
}

/// `1 + 2γ(3)`, the robust slab test's widening of the exit distance.
const WIDEN: f32 = 1.0 + 2.0 * 3.0 * f32::EPSILON;

/// The binary SAH tree over `items` (reordered in place), whose first item
/// is item `start` of the whole list, at `depth`.
fn build_tree(items: &mut [Item], start: usize, depth: usize) -> Tree {
    let bounds = items.iter().fold(Bounds::EMPTY, |b, it| b.union(it.bounds));
    let n = items.len();
    let split = if n <= MAX_LEAF {
        None
    } else if depth + 1 >= MAX_DEPTH {
        // Deep enough: a leaf, unless too large for one (then halves, which
        // reach a leaf within 16 more levels for any u32 count).
        (n > usize::from(u16::MAX)).then_some(n / 2)
    } else {
        sah_split(items, &bounds)
    };
    let Some(mid) = split else {
        return Tree::Leaf { bounds, start: start as u32, count: n as u16 };
    };
    let (left, right) = items.split_at_mut(mid);
    let (a, b) = if n >= PARALLEL {
        rayon::join(|| build_tree(left, start, depth + 1), || build_tree(right, start + mid, depth + 1))
    } else {
        (build_tree(left, start, depth + 1), build_tree(right, start + mid, depth + 1))
    };
    Tree::Node { bounds, kids: Box::new((a, b)) }
}

/// Where [`collapse`] puts the leaves' triangles.
struct Leaves<'a> {
    /// The builder's item order: item `i` is triangle `order[i]`.
    order: &'a [u32],
    triangles: &'a [[Vec3; 3]],
    blocks: &'a mut Vec<Tri4>,
    ids: &'a mut Vec<[u32; LANES]>,
}

impl Leaves<'_> {
    /// Appends the blocks of items `start..start + count`; returns the
    /// first block's index and the number of blocks.
    fn push(&mut self, start: u32, count: u16) -> (u32, u16) {
        let first = self.blocks.len() as u32;
        let items = &self.order[start as usize..start as usize + usize::from(count)];
        for chunk in items.chunks(LANES) {
            // Lanes past the last triangle repeat the first.
            let ids: [u32; LANES] = std::array::from_fn(|k| chunk.get(k).copied().unwrap_or(chunk[0]));
            self.blocks.push(Tri4::new(&ids.map(|i| self.triangles[i as usize])));
            self.ids.push(ids);
        }
        (first, (self.blocks.len() as u32 - first) as u16)
    }
}

/// Appends the 4-wide node for `tree` and those below it, depth first
/// (and their leaves' blocks to `leaves`); returns its index and the
/// number of levels from it down.
fn collapse(tree: &Tree, nodes: &mut Vec<Node>, leaves: &mut Leaves<'_>) -> (u32, usize) {
    let index = nodes.len();
    let empty = Vec4::ZERO;
    nodes.push(Node { lo: [empty; 3], hi: [empty; 3], child: [0; 4], count: [0; 4], mask: 0 });
    let mut kids: [&Tree; 4] = [tree; 4];
    let mut n = 1;
    if let Tree::Node { kids: k, .. } = tree {
        (kids[0], kids[1], n) = (&k.0, &k.1, 2);
    }
    // Open the interior child of largest area until there are four.
    while n < 4 {
        let widest = (0..n)
            .filter(|&i| matches!(kids[i], Tree::Node { .. }))
            .max_by(|&i, &j| kids[i].bounds().area().total_cmp(&kids[j].bounds().area()));
        let Some(i) = widest else { break };
        let Tree::Node { kids: k, .. } = kids[i] else { unreachable!("filtered to interior children") };
        kids[i] = &k.0;
        kids[n] = &k.1;
        n += 1;
    }
    let mut node = nodes[index];
    let mut depth = 1;
    let (mut lo, mut hi) = ([[0.0f32; 4]; 3], [[0.0f32; 4]; 3]);
    for (k, kid) in kids.iter().enumerate().take(n) {
        let b = kid.bounds();
        for a in 0..3 {
            lo[a][k] = b.min[a];
            hi[a][k] = b.max[a];
        }
        match kid {
            Tree::Leaf { start, count, .. } => {
                (node.child[k], node.count[k]) = leaves.push(*start, *count);
            }
            Tree::Node { .. } => {
                let (child, below) = collapse(kid, nodes, leaves);
                node.child[k] = child;
                depth = depth.max(below + 1);
            }
        }
        node.mask |= 1 << k;
    }
    node.lo = lo.map(Vec4::from_array);
    node.hi = hi.map(Vec4::from_array);
    nodes[index] = node;
    (index as u32, depth)
}

/// A 4-wide node's box test against one leaf block's test, in the SAH
/// (measured on the breakfast room: 0.02–0.3 render alike, 0.6 slower).
const NODE_COST: f32 = 0.125;

/// Blocks of four that `n` triangles fill: the SAH counts the cost of a
/// leaf in block tests.
#[inline]
fn blocks(n: usize) -> f32 {
    n.div_ceil(LANES) as f32
}

/// The best binned-SAH split of `items` (reordered in place) over the three
/// axes, as the number of items on the left; `None` when a leaf is cheaper.
fn sah_split(items: &mut [Item], bounds: &Bounds) -> Option<usize> {
    let cb = items.iter().fold(Bounds::EMPTY, |b, it| b.with_point(it.centre));
    let extent = cb.max - cb.min;
    if extent.max_element() <= 0.0 {
        // All centroids coincide: split in the middle of the list.
        return (items.len() > MAX_LEAF).then_some(items.len() / 2);
    }
    let bin_of =
        |c: Vec3, axis: usize| (((c[axis] - cb.min[axis]) / extent[axis] * BINS as f32) as usize).min(BINS - 1);
    let mut counts = [[0usize; BINS]; 3];
    let mut boxes = [[Bounds::EMPTY; BINS]; 3];
    for it in items.iter() {
        for axis in 0..3 {
            if extent[axis] > 0.0 {
                let b = bin_of(it.centre, axis);
                counts[axis][b] += 1;
                boxes[axis][b] = boxes[axis][b].union(it.bounds);
            }
        }
    }
    // Cost of splitting after bin k: left area · left count + right area ·
    // right count, from a sweep from each end.
    let mut best = (f32::INFINITY, 0usize, 0usize);
    for axis in (0..3).filter(|&a| extent[a] > 0.0) {
        let (counts, boxes) = (&counts[axis], &boxes[axis]);
        let mut right = [(0.0f32, 0usize); BINS];
        let (mut right_box, mut right_n) = (Bounds::EMPTY, 0);
        for k in (1..BINS).rev() {
            right_box = right_box.union(boxes[k]);
            right_n += counts[k];
            right[k] = (right_box.area(), right_n);
        }
        let (mut left_box, mut left_n) = (Bounds::EMPTY, 0);
        for k in 0..BINS - 1 {
            left_box = left_box.union(boxes[k]);
            left_n += counts[k];
            let (right_area, right_n) = right[k + 1];
            if left_n == 0 || right_n == 0 {
                continue;
            }
            let cost = left_box.area() * blocks(left_n) + right_area * blocks(right_n);
            if cost < best.0 {
                best = (cost, axis, k);
            }
        }
    }
    // A small node whose best split does not pay for itself stays a leaf.
    if !best.0.is_finite() {
        return Some(items.len() / 2);
    }
    let split_cost = NODE_COST + best.0 / bounds.area().max(f32::MIN_POSITIVE);
    if split_cost >= blocks(items.len()) && items.len() <= 4 * MAX_LEAF {
        return None;
    }
    let (_, axis, last) = best;
    let mut mid = 0;
    for i in 0..items.len() {
        if bin_of(items[i].centre, axis) <= last {
            items.swap(i, mid);
            mid += 1;
        }
    }
    Some(mid)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::SmallRng;
    use rand::{RngExt, SeedableRng};

    fn random_triangles(n: usize, rng: &mut SmallRng) -> Vec<[Vec3; 3]> {
        let mut v = || Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        (0..n)
            .map(|_| {
                let c = v() * 2.0;
                [c + v() * 0.2, c + v() * 0.2, c + v() * 0.2]
            })
            .collect()
    }

    /// The BVH against a brute-force loop over all triangles.
    #[test]
    fn agrees_with_brute_force() {
        let mut rng = SmallRng::seed_from_u64(7);
        for n in [0, 1, 3, 17, 500] {
            let tris = random_triangles(n, &mut rng);
            let bvh = Bvh::build(&tris);
            assert_eq!(bvh.len(), n);
            for _ in 0..400 {
                let o =
                    Vec3::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
                let d =
                    Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                let ray = Ray::new(o, d);
                let t_max = rng.random_range(0.5..8.0);
                let sheared = ShearedRay::new(&ray);
                let brute = tris
                    .iter()
                    .enumerate()
                    .filter_map(|(i, t)| sheared.intersect(t, t_max).map(|h| (i as u32, h.t)))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                let got = bvh.intersect(&ray, t_max).map(|h| (h.triangle, h.at.t));
                assert_eq!(got, brute, "n = {n}, ray {ray:?}");
                assert_eq!(bvh.occluded(&ray, t_max), brute.is_some());
            }
        }
    }

    #[test]
    fn identical_triangles_still_build() {
        let t = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let bvh = Bvh::build(&vec![t; 40]);
        let hit = bvh.intersect(&Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z), 5.0).unwrap();
        assert!((hit.at.t - 1.0).abs() < 1e-6);
    }
}
