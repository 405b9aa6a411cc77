//! A bounding volume hierarchy over triangles, built with the binned surface
//! area heuristic.
//!
//! Written here rather than taken from the `bvh` crate because that crate's
//! queries return every candidate whose box the ray crosses (allocating a
//! vector per query) with no closest-hit cut-off, and work in nalgebra
//! types; a path tracer needs an allocation-free closest-hit and any-hit
//! traversal in glam types. Build after Wald, "On fast Construction of
//! SAH-based Bounding Volume Hierarchies", IEEE RT 2007 (binned SAH);
//! layout and traversal after pbrt-v4 §7.3 (depth-first flattened nodes,
//! near child first).

use glam::{Vec3, Vec3A};

use crate::ray::{Ray, ShearedRay, TriangleHit};

const BINS: usize = 12;
const MAX_LEAF: usize = 2;
const STACK: usize = 64;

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

/// A node's box in SIMD form for traversal.
#[derive(Debug, Clone, Copy)]
struct Slab {
    min: Vec3A,
    max: Vec3A,
}

impl Slab {
    /// Slab test: whether the ray enters the box before `t_max`.
    #[inline]
    fn hit(&self, o: Vec3A, inv_dir: Vec3A, t_max: f32) -> bool {
        let t0 = (self.min - o) * inv_dir;
        let t1 = (self.max - o) * inv_dir;
        // min/max written so that a NaN from 0·∞ (ray in a slab plane)
        // never rejects the box.
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element().min(t_max);
        // Robust slab test: widen far by 2γ(3) (Ize, "Robust BVH Ray
        // Traversal", JCGT 2(2), 2013).
        near <= far * (1.0 + 2.0 * 3.0 * f32::EPSILON)
    }
}

#[derive(Debug, Clone, Copy)]
struct Node {
    bounds: Slab,
    /// Leaf: first triangle; interior: index of the second child (the first
    /// follows the node).
    offset: u32,
    /// Number of triangles, 0 for an interior node.
    count: u16,
    axis: u8,
}

/// The closest hit found by [`Bvh::intersect`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Index of the triangle in the order given to [`Bvh::build`].
    pub triangle: u32,
    /// Ray parameter and barycentric coordinates.
    pub at: TriangleHit,
}

/// A BVH that owns a copy of the triangles in traversal order.
#[derive(Debug, Clone)]
pub struct Bvh {
    nodes: Vec<Node>,
    triangles: Vec<[Vec3; 3]>,
    ids: Vec<u32>,
}

struct Item {
    bounds: Bounds,
    centre: Vec3,
    id: u32,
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
        let mut bvh = Self { nodes: Vec::with_capacity(2 * items.len()), triangles: Vec::new(), ids: Vec::new() };
        if !items.is_empty() {
            bvh.build_node(&mut items, 0);
        }
        bvh.triangles = bvh.ids.iter().map(|&i| triangles[i as usize]).collect();
        bvh
    }

    fn build_node(&mut self, items: &mut [Item], depth: usize) -> usize {
        let index = self.nodes.len();
        let bounds = items.iter().fold(Bounds::EMPTY, |b, it| b.union(it.bounds));
        let slab = Slab { min: bounds.min.into(), max: bounds.max.into() };
        self.nodes.push(Node { bounds: slab, offset: 0, count: 0, axis: 0 });
        let split = if items.len() <= MAX_LEAF || depth + 1 >= STACK { None } else { sah_split(items, &bounds) };
        match split {
            None => {
                self.nodes[index].offset = self.ids.len() as u32;
                self.nodes[index].count = items.len() as u16;
                self.ids.extend(items.iter().map(|it| it.id));
            }
            Some((axis, mid)) => {
                let (left, right) = items.split_at_mut(mid);
                self.build_node(left, depth + 1);
                let second = self.build_node(right, depth + 1);
                self.nodes[index].offset = second as u32;
                self.nodes[index].axis = axis as u8;
            }
        }
        index
    }

    /// Number of triangles.
    #[must_use]
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Number of nodes (interior and leaves).
    #[must_use]
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Whether there are no triangles.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The box around everything.
    #[must_use]
    pub fn bounds(&self) -> Bounds {
        self.nodes.first().map_or(Bounds::EMPTY, |n| Bounds { min: n.bounds.min.into(), max: n.bounds.max.into() })
    }

    /// The closest hit with `0 < t < t_max`.
    #[must_use]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_max = t_max;
        self.traverse(ray, |sheared, slot| {
            if let Some(at) = sheared.intersect(&self.triangles[slot], t_max) {
                t_max = at.t;
                best = Some(Hit { triangle: self.ids[slot], at });
            }
            (t_max, false)
        });
        best
    }

    /// Whether anything lies on the ray with `0 < t < t_max` (shadow rays).
    #[must_use]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        let mut hit = false;
        self.traverse(ray, |sheared, slot| {
            hit = sheared.intersect(&self.triangles[slot], t_max).is_some();
            (t_max, hit)
        });
        hit
    }

    /// Visits the triangles of every leaf the ray reaches, near child first.
    /// `visit(ray, slot)` returns the current `t_max` and whether to stop.
    #[inline]
    fn traverse(&self, ray: &Ray, mut visit: impl FnMut(&ShearedRay, usize) -> (f32, bool)) {
        if self.nodes.is_empty() {
            return;
        }
        let sheared = ShearedRay::new(ray);
        let inv_dir = Vec3A::from(ray.dir.recip());
        let origin = Vec3A::from(ray.origin);
        let negative = [inv_dir.x < 0.0, inv_dir.y < 0.0, inv_dir.z < 0.0];
        let mut t_max = f32::INFINITY;
        let mut stack = [0u32; STACK];
        let mut top = 0usize;
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            if node.bounds.hit(origin, inv_dir, t_max) {
                if node.count > 0 {
                    let start = node.offset as usize;
                    for slot in start..start + usize::from(node.count) {
                        let (t, stop) = visit(&sheared, slot);
                        if stop {
                            return;
                        }
                        t_max = t;
                    }
                } else {
                    let (near, far) = if negative[usize::from(node.axis)] {
                        (node.offset as usize, current + 1)
                    } else {
                        (current + 1, node.offset as usize)
                    };
                    stack[top] = far as u32;
                    top += 1;
                    current = near;
                    continue;
                }
            }
            if top == 0 {
                return;
            }
            top -= 1;
            current = stack[top] as usize;
        }
    }
}

/// The best binned-SAH split of `items` (reordered in place), as the axis and
/// the number of items on the left; `None` when a leaf is cheaper.
fn sah_split(items: &mut [Item], bounds: &Bounds) -> Option<(usize, usize)> {
    let cb = items.iter().fold(Bounds::EMPTY, |b, it| b.with_point(it.centre));
    let extent = cb.max - cb.min;
    let axis = if extent.x > extent.y && extent.x > extent.z {
        0
    } else if extent.y > extent.z {
        1
    } else {
        2
    };
    if extent[axis] <= 0.0 {
        // All centroids coincide: split in the middle of the list.
        return (items.len() > MAX_LEAF).then_some((axis, items.len() / 2));
    }
    let bin_of = |c: Vec3| (((c[axis] - cb.min[axis]) / extent[axis] * BINS as f32) as usize).min(BINS - 1);
    let mut counts = [0usize; BINS];
    let mut boxes = [Bounds::EMPTY; BINS];
    for it in items.iter() {
        let b = bin_of(it.centre);
        counts[b] += 1;
        boxes[b] = boxes[b].union(it.bounds);
    }
    // Cost of splitting after bin k: left area · left count + right area · right count.
    let mut best = (f32::INFINITY, 0usize);
    let mut left_box = Bounds::EMPTY;
    let mut left_n = 0;
    for k in 0..BINS - 1 {
        left_box = left_box.union(boxes[k]);
        left_n += counts[k];
        let (right_box, right_n) =
            (k + 1..BINS).fold((Bounds::EMPTY, 0), |(b, n), j| (b.union(boxes[j]), n + counts[j]));
        if left_n == 0 || right_n == 0 {
            continue;
        }
        let cost = left_box.area() * left_n as f32 + right_box.area() * right_n as f32;
        if cost < best.0 {
            best = (cost, k);
        }
    }
    // Traversal costs about an eighth of a triangle test per box; a small
    // node whose best split does not pay for itself stays a leaf.
    if !best.0.is_finite() {
        return Some((axis, items.len() / 2));
    }
    let split_cost = 0.125 + best.0 / bounds.area().max(f32::MIN_POSITIVE);
    if split_cost >= items.len() as f32 && items.len() <= 4 * MAX_LEAF {
        return None;
    }
    let mut mid = 0;
    for i in 0..items.len() {
        if bin_of(items[i].centre) <= best.1 {
            items.swap(i, mid);
            mid += 1;
        }
    }
    Some((axis, mid))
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
