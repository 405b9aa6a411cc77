//! Random models and datasets for the integration tests, generated from a
//! seed with a small SplitMix64 generator (so `rrf-core` needs no RNG crate,
//! and proptest only chooses seeds and shapes).

#![allow(dead_code)]

pub mod golden;

use rrf_core::glam::Vec3;
use rrf_core::{
    EvalOptions, Layout, Rrf, SceneRrf,
    data::{Dataset, Sample},
    model::{InputMask, Leaf, LeafStats, MaterialParam, MinMax, Mlp, OutputEncoding},
    rrf_kdtree::{Aabb, KdTree, Node, Partition},
};

/// SplitMix64 (Steele, Lea, Flood 2014).
pub struct Gen(u64);

impl Gen {
    pub fn new(seed: u64) -> Self {
        Gen(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// A random leaf for a layout: a random subset of columns, random ranges and
/// a random network of 1 to 3 hidden layers.
pub fn random_leaf(g: &mut Gen, layout: Layout) -> Leaf {
    let kept: Vec<usize> = (0..layout.dim()).filter(|_| g.unit() < 0.7).collect();
    let lo: Vec<f32> = kept.iter().map(|_| g.range(-2.0, 1.0)).collect();
    let hi: Vec<f32> = lo.iter().map(|&l| l + g.range(0.1, 3.0)).collect();
    let input = MinMax::from_ranges(&lo, &hi).unwrap();
    let olo: Vec<f32> = (0..3).map(|_| g.range(-0.1, 0.5)).collect();
    let ohi: Vec<f32> = olo.iter().map(|&l| l + g.range(0.01, 2.0)).collect();
    let output = MinMax::from_ranges(&olo, &ohi).unwrap();
    let mlp = if g.unit() < 0.3 {
        random_ensemble(g, kept.len())
    } else {
        let hidden: Vec<usize> = (0..1 + g.below(3)).map(|_| 1 + g.below(24)).collect();
        let n = Mlp::parameter_count(kept.len(), &hidden, 3);
        let params: Vec<f32> = (0..n).map(|_| g.range(-2.0, 2.0)).collect();
        Mlp::from_parameters(kept.len(), &hidden, 3, &params).unwrap()
    };
    // Half the leaves decode their outputs as a power, as trained models do by default.
    let encoding =
        [OutputEncoding::Linear, OutputEncoding::Linear, OutputEncoding::Sqrt, OutputEncoding::Cbrt][g.below(4)];
    Leaf::new(InputMask::new(layout.dim(), kept).unwrap(), input, output, mlp)
        .unwrap()
        .with_output_encoding(encoding)
        .unwrap()
}

/// The network of 2 or 3 averaged members, as training merges an ensemble:
/// hidden layers side by side, each member's units reading only its own
/// units below (block-diagonal weights, exact zeros elsewhere), some rows
/// and biases zero or −0 so that sums of zeros occur.
pub fn random_ensemble(g: &mut Gen, n_in: usize) -> Mlp {
    let k = 2 + g.below(2);
    let member: Vec<usize> = (0..1 + g.below(2)).map(|_| 1 + g.below(12)).collect();
    let hidden: Vec<usize> = member.iter().map(|&h| h * k).collect();
    let mut widths = vec![n_in];
    widths.extend(&hidden);
    widths.push(3);
    let mut params = Vec::new();
    for l in 0..widths.len() - 1 {
        let (w_in, w_out) = (widths[l], widths[l + 1]);
        let last = l + 2 == widths.len();
        // Member of an input and of an output (the first layer's inputs and
        // the last layer's outputs are shared by all).
        let of_in = |i: usize| if l == 0 { None } else { Some(i / (w_in / k)) };
        let of_out = |j: usize| if last { None } else { Some(j / (w_out / k)) };
        for j in 0..w_out {
            let zero_row = g.unit() < 0.1;
            for i in 0..w_in {
                let shared = of_in(i).is_none() || of_out(j).is_none() || of_in(i) == of_out(j);
                let w = if shared && !zero_row {
                    g.range(-2.0, 2.0)
                } else if g.unit() < 0.5 {
                    -0.0
                } else {
                    0.0
                };
                params.push(w);
            }
        }
        for _ in 0..w_out {
            params.push(if g.unit() < 0.2 { -0.0 } else { g.range(-1.0, 1.0) });
        }
    }
    Mlp::from_parameters(n_in, &hidden, 3, &params).unwrap()
}

/// `leaf.eval_raw(options, raw)` transcribed with every product of every
/// layer added, zero weights included, in input order (the evaluators
/// before they skipped an ensemble's zero blocks).
pub fn dense_eval(leaf: &Leaf, options: EvalOptions, raw: &[f32]) -> Vec3 {
    let (input, output) = (leaf.input_normalisation(), leaf.output_normalisation());
    // `max` then `min`, not `clamp`: a NaN input reads as −1, as in the evaluators.
    #[allow(clippy::manual_clamp)]
    let mut act: Vec<f32> =
        leaf.mask().kept().enumerate().map(|(i, k)| input.apply(i, raw[k]).unwrap().max(-1.0).min(1.0)).collect();
    let layers = leaf.mlp().layers();
    for (l, d) in layers.iter().enumerate() {
        act = (0..d.n_out())
            .map(|j| {
                let mut acc = d.bias()[j];
                for (k, &x) in act.iter().enumerate() {
                    acc = options.arithmetic.mul_add(d.weight(j, k).unwrap(), x, acc);
                }
                if l + 1 < layers.len() { options.tanh.apply(acc, options.arithmetic) } else { acc }
            })
            .collect();
    }
    // Decoded as model-format.md, Part 3, step 7 says (not through `OutputEncoding::decode`).
    let decode = |u: f32| {
        let z = if u > 0.0 { u } else { 0.0 };
        match leaf.output_encoding() {
            OutputEncoding::Linear => u,
            OutputEncoding::Sqrt => z * z,
            OutputEncoding::Cbrt => z * z * z,
        }
    };
    Vec3::new(
        decode(output.reverse(0, act[0]).unwrap()),
        decode(output.reverse(1, act[1]).unwrap()),
        decode(output.reverse(2, act[2]).unwrap()),
    )
}

fn random_partition(g: &mut Gen, layout: Layout, depth: usize) -> Partition<Leaf> {
    if depth == 0 || g.unit() < 0.35 {
        return Partition::Leaf(random_leaf(g, layout));
    }
    let dim = g.below(layout.dim());
    let value = g.range(-1.5, 1.5);
    let below = random_partition(g, layout, depth - 1);
    let above = random_partition(g, layout, depth - 1);
    Partition::split(dim, value, below, above)
}

/// A random RRF with up to `2^max_depth` leaves.
pub fn random_rrf(seed: u64, n_p: usize, max_depth: usize) -> Rrf {
    let mut g = Gen::new(seed);
    let layout = Layout::new(n_p).unwrap();
    let bounds = Aabb::new(vec![-1.0; layout.dim()], vec![1.0; layout.dim()]).unwrap();
    let tree = KdTree::from_partition(bounds, random_partition(&mut g, layout, max_depth)).unwrap();
    Rrf::new(layout, tree).unwrap()
}

/// A random scene model with `objects` objects (ids 0, 3, 6, ...).
pub fn random_scene(seed: u64, n_p: usize, objects: u32) -> SceneRrf {
    let layout = Layout::new(n_p).unwrap();
    SceneRrf::new(layout, (0..objects).map(|o| (o * 3, random_rrf(seed.wrapping_add(u64::from(o) * 7919), n_p, 3))))
        .unwrap()
}

/// `scene` with a view anchor, drawn from `seed` in [-2, 2)³, on every
/// other object (ids 3, 9, …) whose kd-tree does not split on a view
/// coordinate, so that anchored and plain objects mix. (Evaluators that
/// round the anchored direction differently, a GPU's, may send a point
/// within an ulp of such a split to the other leaf: not an error, but not
/// within a tolerance either.)
pub fn with_anchors(scene: SceneRrf, seed: u64) -> SceneRrf {
    let mut g = Gen::new(seed ^ 0xa5c4);
    let view = (Layout::VIEW as u32)..(Layout::VIEW as u32 + 3);
    let splits_view =
        |r: &Rrf| r.tree().nodes().iter().any(|n| matches!(n, Node::Split { dim, .. } if view.contains(dim)));
    let ids: Vec<u32> = scene.objects().filter(|(id, r)| id % 6 == 3 && !splits_view(r)).map(|(id, _)| id).collect();
    ids.into_iter().fold(scene, |s, id| {
        let c = Vec3::new(g.range(-2.0, 2.0), g.range(-2.0, 2.0), g.range(-2.0, 2.0));
        s.with_view_anchor(id, Some(c)).unwrap()
    })
}

/// A random dataset with values in [-1.5, 1.5).
pub fn random_dataset(seed: u64, n_p: usize, len: usize, objects: Option<u32>) -> Dataset {
    let mut g = Gen::new(seed);
    let layout = Layout::new(n_p).unwrap();
    let mut d = Dataset::new(layout, objects.is_some());
    let v3 = |g: &mut Gen| Vec3::new(g.range(-1.5, 1.5), g.range(-1.5, 1.5), g.range(-1.5, 1.5));
    for _ in 0..len {
        let s = Sample {
            object: objects.map_or(0, |n| g.below(n as usize) as u32 * 3),
            x_p: v3(&mut g),
            v: v3(&mut g),
            l: v3(&mut g),
            n: v3(&mut g),
            a: (0..n_p).map(|_| g.range(-1.5, 1.5)).collect(),
            rgb: v3(&mut g),
            var: None,
        };
        d.push(&s).unwrap();
    }
    d
}

/// `d` with a random variance per target in [0, 2) (some exactly 0).
pub fn with_random_variance(d: Dataset, seed: u64) -> Dataset {
    let mut g = Gen::new(seed ^ 0x5eed);
    let mut column =
        || (0..d.len()).map(|_| if g.below(4) == 0 { 0.0 } else { g.range(0.0, 2.0) }).collect::<Vec<f32>>();
    let v = [column(), column(), column()];
    d.with_variance(v).unwrap()
}

/// `scene` with random object names (for some of its objects and one
/// without a model, some not ASCII) and material parameter descriptions.
pub fn with_random_metadata(scene: SceneRrf, seed: u64) -> SceneRrf {
    let mut g = Gen::new(seed ^ 0xa11ce);
    let words = ["floor", "wall", "Wand (hinten)", "mur — fond", "lamp", "glänzend", "x"];
    let pick = |g: &mut Gen| words[g.below(words.len())].to_owned();
    let mut names: Vec<(u32, String)> = Vec::new();
    for (id, _) in scene.objects() {
        if g.below(3) > 0 {
            names.push((id, pick(&mut g)));
        }
    }
    names.push((1000 + g.below(5) as u32, pick(&mut g)));
    let n_p = scene.layout().n_p();
    let params = (0..n_p)
        .map(|k| {
            MaterialParam::new(
                format!("p{k}_{}", g.below(100)),
                if g.below(2) == 0 { String::new() } else { pick(&mut g) },
            )
        })
        .collect();
    scene.with_object_names(names).unwrap().with_material_params(params).unwrap()
}

/// Training statistics for the leaves of `rrf`, with every optional value
/// both present and absent, zeros, both budget flags and varied stop texts.
pub fn random_leaf_stats(g: &mut Gen, rrf: &Rrf) -> Vec<LeafStats> {
    let stops = ["Converged", "MaxDepth", "MinSamples", "TimeBudget", "x", "Some_reason-2!"];
    (0..rrf.tree().leaf_count())
        .map(|_| {
            let samples = g.next_u64() >> (g.below(64) as u32);
            let validation_samples = if g.below(4) == 0 { 0 } else { samples / (1 + g.below(5) as u64) };
            let error = |g: &mut Gen| if g.below(5) == 0 { 0.0 } else { f64::from(g.range(0.0, 2.0)) / 7.0 };
            let with_validation = validation_samples > 0;
            LeafStats {
                samples,
                validation_samples,
                train_error: error(g),
                validation_error: (with_validation && g.below(4) > 0).then(|| error(g)),
                noise_floor: (with_validation && g.below(2) > 0).then(|| error(g)),
                stop: stops[g.below(stops.len())].to_owned(),
                budget_cut: g.below(3) == 0,
            }
        })
        .collect()
}

/// `scene` with random training statistics for some of its objects.
pub fn with_random_stats(scene: SceneRrf, seed: u64) -> SceneRrf {
    let mut g = Gen::new(seed ^ 0x57a75);
    let mut out = scene.clone();
    for (id, rrf) in scene.objects() {
        if g.below(4) > 0 {
            out = out.with_leaf_stats(id, random_leaf_stats(&mut g, rrf)).unwrap();
        }
    }
    out
}
