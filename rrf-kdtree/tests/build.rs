//! The stop-rule build, with a cheap fitter (the mean of the targets) on
//! synthetic piecewise-constant data.

use proptest::prelude::*;
use rrf_kdtree::{BuildConfig, BuildError, FitOutcome, Fitter, KdTree, LeafReport, Node, StopReason, build};

/// Fits a constant: the mean target of the node's even-indexed samples
/// (training), scored on those and on the odd-indexed ones (validation).
/// The fit records the node's seed so that seed derivation is tested too.
struct MeanFitter<'a> {
    targets: &'a [f64],
    min: usize,
    /// The noise floor the fits report on both sets.
    noise: f64,
    /// A dimension whose splits the fitter refuses.
    refuse: Option<usize>,
}

impl<'a> MeanFitter<'a> {
    fn new(targets: &'a [f64], min: usize) -> Self {
        Self { targets, min, noise: 0.0, refuse: None }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Constant {
    value: f64,
    seed: u64,
}

#[derive(Debug, thiserror::Error)]
#[error("no samples")]
struct NoSamples;

fn rel_err(values: impl Iterator<Item = f64> + Clone, c: f64) -> f64 {
    let num: f64 = values.clone().map(|y| (y - c) * (y - c)).sum();
    let den: f64 = values.map(|y| y * y).sum();
    if den > 0.0 { (num / den).sqrt() } else { 0.0 }
}

impl Fitter for MeanFitter<'_> {
    type Fit = Constant;
    type Error = NoSamples;
    fn min_samples(&self) -> usize {
        self.min
    }
    fn fit(&self, indices: &[usize], seed: u64) -> Result<FitOutcome<Constant>, NoSamples> {
        let train = indices.iter().step_by(2).map(|&i| self.targets[i]);
        let valid = indices.iter().skip(1).step_by(2).map(|&i| self.targets[i]);
        let n = train.clone().count();
        if n == 0 {
            return Err(NoSamples);
        }
        let value = train.clone().sum::<f64>() / n as f64;
        Ok(FitOutcome {
            fit: Constant { value, seed },
            train_error: rel_err(train, value),
            validation_error: rel_err(valid, value),
            train_noise: self.noise,
            validation_noise: self.noise,
        })
    }
    fn accepts_split(&self, dim: usize, _below: &[usize], _above: &[usize]) -> bool {
        self.refuse != Some(dim)
    }
}

/// A `side × side` grid of cell centres in the unit square.
fn grid(side: usize) -> Vec<Vec<f32>> {
    let c = |k: usize| (k as f32 + 0.5) / side as f32;
    let x0 = (0..side * side).map(|i| c(i % side)).collect();
    let x1 = (0..side * side).map(|i| c(i / side)).collect();
    vec![x0, x1]
}

fn refs(cols: &[Vec<f32>]) -> Vec<&[f32]> {
    cols.iter().map(Vec::as_slice).collect()
}

fn two_d_config() -> BuildConfig {
    BuildConfig { split_dims: vec![0, 1], ..BuildConfig::default() }
}

fn split_of(tree: &KdTree<Constant>, node: usize) -> Option<(u32, f32)> {
    match tree.nodes()[node] {
        Node::Split { dim, value, .. } => Some((dim, value)),
        Node::Leaf { .. } => None,
    }
}

#[test]
fn splits_exactly_where_the_data_need_it() {
    let cols = grid(16);
    // A step in x0 at the root box's midpoint.
    let targets: Vec<f64> = cols[0].iter().map(|&x| if x < 0.5 { 1.0 } else { 3.0 }).collect();
    let fitter = MeanFitter::new(&targets, 4);
    let (tree, report) = build(&refs(&cols), &fitter, &two_d_config()).unwrap();
    assert_eq!(tree.leaf_count(), 2);
    assert_eq!(split_of(&tree, 0), Some((0, 0.5)));
    assert!(report.leaves.iter().all(|l| l.stop == StopReason::Converged && l.samples == 128));
    assert_eq!(report.nodes_fitted, 3);

    // A second step in x1 only in the right half: the right child's box is
    // taller than wide, so it is cut across x1, and the left half stays whole.
    let targets: Vec<f64> = cols[0]
        .iter()
        .zip(&cols[1])
        .map(|(&x, &y)| {
            if x < 0.5 {
                1.0
            } else if y < 0.5 {
                3.0
            } else {
                5.0
            }
        })
        .collect();
    let fitter = MeanFitter::new(&targets, 4);
    let (tree, report) = build(&refs(&cols), &fitter, &two_d_config()).unwrap();
    assert_eq!(tree.leaf_count(), 3);
    assert_eq!(split_of(&tree, 0), Some((0, 0.5)));
    assert_eq!(split_of(&tree, 1), None);
    assert_eq!(split_of(&tree, 2), Some((1, 0.5)));
    let depths: Vec<usize> = report.leaves.iter().map(|l| l.depth).collect();
    assert_eq!(depths, vec![1, 2, 2]);
    assert_eq!(report.leaves[0].bounds.max()[0], 0.5);
    assert_eq!(report.leaves[2].bounds.min(), &[0.5, 0.5]);
}

#[test]
fn each_stop_rule_stops_where_it_should() {
    let cols = grid(16);
    let targets: Vec<f64> = cols[0]
        .iter()
        .zip(&cols[1])
        .map(|(&x, &y)| {
            if x < 0.5 {
                1.0
            } else if y < 0.5 {
                3.0
            } else {
                5.0
            }
        })
        .collect();
    let fitter = MeanFitter::new(&targets, 4);
    let r = refs(&cols);

    // Threshold: a loose one accepts the root.
    let (tree, report) = build(&r, &fitter, &BuildConfig { error_threshold: 0.9, ..two_d_config() }).unwrap();
    assert_eq!(tree.leaf_count(), 1);
    assert_eq!(report.leaves[0].stop, StopReason::Converged);

    // Depth: at most one split.
    let (tree, report) = build(&r, &fitter, &BuildConfig { max_depth: 1, ..two_d_config() }).unwrap();
    assert_eq!(tree.leaf_count(), 2);
    assert_eq!(report.leaves[0].stop, StopReason::Converged);
    assert_eq!(report.leaves[1].stop, StopReason::MaxDepth);
    assert!(report.leaves[1].validation_error > 0.05);

    // Minimum samples: the right half (128 samples) cannot be cut into two
    // halves of 65.
    let (tree, report) = build(&r, &fitter, &BuildConfig { min_samples: Some(65), ..two_d_config() }).unwrap();
    assert_eq!(tree.leaf_count(), 2);
    assert_eq!(report.leaves[1].stop, StopReason::MinSamples);
    // ... and the fitter's own minimum is the default.
    let strict = MeanFitter::new(&targets, 129);
    let (tree, report) = build(&r, &strict, &two_d_config()).unwrap();
    assert_eq!(tree.leaf_count(), 1);
    assert_eq!(report.leaves[0].stop, StopReason::MinSamples);

    // Split dimensions: only x1 may be cut, so the x0 step is never isolated.
    let (tree, report) =
        build(&r, &fitter, &BuildConfig { split_dims: vec![1], max_depth: 3, ..two_d_config() }).unwrap();
    assert!(tree.nodes().iter().all(|n| !matches!(n, Node::Split { dim: 0, .. })));
    assert!(report.leaves.iter().any(|l| l.stop != StopReason::Converged));

    // A spent time budget keeps the root.
    let (tree, report) =
        build(&r, &fitter, &BuildConfig { time_budget: Some(std::time::Duration::ZERO), ..two_d_config() }).unwrap();
    assert_eq!(tree.leaf_count(), 1);
    assert_eq!(report.leaves[0].stop, StopReason::TimeBudget);
}

/// The stop rule compares the errors less the targets' noise: a node whose
/// error is all noise is a leaf, one whose error exceeds its noise by more
/// than the threshold (in quadrature) is split.
#[test]
fn the_stop_rule_takes_the_targets_noise_out() {
    let cols = grid(16);
    let targets: Vec<f64> = cols[0].iter().map(|&x| if x < 0.5 { 1.0 } else { 3.0 }).collect();
    let r = refs(&cols);
    let plain = MeanFitter::new(&targets, 4);
    let (_, report) = build(&r, &plain, &two_d_config()).unwrap();
    assert_eq!(report.leaves.len(), 2);
    // Noise of the size of the root's whole error (|y − 2| = 1 against a
    // mean square of 5, as the mean of the even samples is 2): a leaf.
    let e = 0.2_f64.sqrt();
    assert!((rel_err(targets.iter().copied(), 2.0) - e).abs() < 1e-12);
    let noisy = MeanFitter { noise: e, ..MeanFitter::new(&targets, 4) };
    let (tree, report) = build(&r, &noisy, &two_d_config()).unwrap();
    assert_eq!(tree.leaf_count(), 1);
    assert_eq!(report.leaves[0].stop, StopReason::Converged);
    assert_eq!((report.leaves[0].train_noise, report.leaves[0].validation_noise), (e, e));
    // Noise a little below it leaves more than the threshold: split.
    let less = MeanFitter { noise: (e * e - 0.06 * 0.06).sqrt(), ..MeanFitter::new(&targets, 4) };
    assert_eq!(build(&r, &less, &two_d_config()).unwrap().0.leaf_count(), 2);
    assert!((rrf_kdtree::signal_error(0.5, 0.3) - 0.4).abs() < 1e-12);
    assert_eq!(rrf_kdtree::signal_error(0.3, 0.5), 0.0);
}

/// A split the fitter refuses is not made: the next side is tried.
#[test]
fn a_refused_split_tries_the_next_side() {
    let cols = grid(16);
    let targets: Vec<f64> = cols[0].iter().map(|&x| if x < 0.5 { 1.0 } else { 3.0 }).collect();
    let fitter = MeanFitter { refuse: Some(0), ..MeanFitter::new(&targets, 4) };
    let (tree, _) = build(&refs(&cols), &fitter, &BuildConfig { max_depth: 3, ..two_d_config() }).unwrap();
    assert!(tree.nodes().iter().all(|n| !matches!(n, Node::Split { dim: 0, .. })));
    assert!(tree.nodes().iter().any(|n| matches!(n, Node::Split { dim: 1, .. })));
}

/// Nodes above `max_leaf_samples` are split unfitted. Where no node of that
/// size would have converged, the tree is the same, with fewer fits; where
/// one would have, it is split anyway; a node that cannot be split is
/// fitted and kept whatever its size.
#[test]
fn max_leaf_samples_skips_the_fits_of_large_nodes() {
    let cols = grid(16);
    let r = refs(&cols);
    // Noisy targets: nothing converges, leaves stop at the minimum size.
    let noisy: Vec<f64> = (0..256u64).map(|i| 1.0 + ((i.wrapping_mul(0x9E37_79B9) >> 7) % 100) as f64 / 50.0).collect();
    let fitter = MeanFitter::new(&noisy, 16);
    let (all, all_report) = build(&r, &fitter, &two_d_config()).unwrap();
    let config = BuildConfig { max_leaf_samples: Some(31), ..two_d_config() };
    let (skipped, report) = build(&r, &fitter, &config).unwrap();
    assert_eq!(all, skipped, "the same tree, the same fits and seeds");
    let strip = |ls: &[LeafReport]| ls.iter().map(|l| LeafReport { seconds: 0.0, ..l.clone() }).collect::<Vec<_>>();
    assert_eq!(strip(&all_report.leaves), strip(&report.leaves));
    assert_eq!(all_report.nodes_fitted, 2 * all.leaf_count() - 1);
    assert_eq!(report.nodes_fitted, all.leaf_count(), "only the leaves are fitted");

    // A constant converges at the root, yet a root above the bound is split.
    let flat = vec![2.0; 256];
    let fitter = MeanFitter::new(&flat, 16);
    let (tree, report) = build(&r, &fitter, &BuildConfig { max_leaf_samples: Some(100), ..two_d_config() }).unwrap();
    assert_eq!(tree.leaf_count(), 4);
    assert!(report.leaves.iter().all(|l| l.samples <= 100 && l.stop == StopReason::Converged));
    assert_eq!(report.nodes_fitted, 4);

    // Unsplittable nodes are fitted whatever their size: at the depth limit,
    // below twice the minimum, and out of time.
    for config in [
        BuildConfig { max_leaf_samples: Some(1), max_depth: 1, ..two_d_config() },
        BuildConfig { max_leaf_samples: Some(1), min_samples: Some(129), ..two_d_config() },
        BuildConfig { max_leaf_samples: Some(1), time_budget: Some(std::time::Duration::ZERO), ..two_d_config() },
    ] {
        let (tree, report) = build(&r, &fitter, &config).unwrap();
        assert_eq!(report.nodes_fitted, tree.leaf_count());
        assert!(report.leaves.iter().all(|l| l.samples >= 128), "{:?}", report.leaves);
    }
}

#[test]
fn empty_halves_and_duplicate_points_do_not_panic() {
    // All points but one in a corner: the first cuts leave nearly empty
    // halves, so other sides are tried.
    let mut x0: Vec<f32> = (0..50).map(|i| i as f32 * 0.001).collect();
    let mut x1: Vec<f32> = (0..50).map(|i| (i % 7) as f32 * 0.001).collect();
    x0.push(1.0);
    x1.push(1.0);
    let targets: Vec<f64> = (0..51).map(|i| 1.0 + i as f64).collect();
    let cols = vec![x0, x1];
    let fitter = MeanFitter::new(&targets, 3);
    let (tree, report) = build(&refs(&cols), &fitter, &two_d_config()).unwrap();
    assert!(report.leaves.iter().all(|l| l.samples >= 3));
    assert_eq!(report.leaves.iter().map(|l| l.samples).sum::<usize>(), 51);
    assert_eq!(tree.leaf_count(), report.leaves.len());

    // Identical points cannot be split at all.
    let same = vec![vec![0.25f32; 40], vec![0.75f32; 40]];
    let t: Vec<f64> = (0..40).map(|i| i as f64).collect();
    let fitter = MeanFitter::new(&t, 2);
    let (tree, report) = build(&refs(&same), &fitter, &two_d_config()).unwrap();
    assert_eq!(tree.leaf_count(), 1);
    assert_eq!(report.leaves[0].stop, StopReason::MinSamples);

    // Two clusters of duplicates with different targets are separated.
    let pts = vec![(0..40).map(|i| if i < 20 { 0.0 } else { 1.0 }).collect::<Vec<f32>>(), vec![0.0; 40]];
    let t: Vec<f64> = (0..40).map(|i| if i < 20 { 2.0 } else { 7.0 }).collect();
    let fitter = MeanFitter::new(&t, 2);
    let (tree, report) = build(&refs(&pts), &fitter, &two_d_config()).unwrap();
    assert_eq!(tree.leaf_count(), 2);
    assert!(report.leaves.iter().all(|l| l.stop == StopReason::Converged));
}

#[test]
fn bad_input_is_an_error() {
    let t = [1.0f64; 4];
    let fitter = MeanFitter::new(&t, 1);
    let ok = vec![vec![0.0f32, 1.0, 2.0, 3.0]];
    assert!(build(&refs(&[]), &fitter, &BuildConfig::default()).is_err());
    assert!(matches!(
        build(&refs(&ok), &fitter, &BuildConfig::default()),
        Err(BuildError::Config { parameter: "split_dims", .. })
    ));
    let one_d = BuildConfig { split_dims: vec![0], ..BuildConfig::default() };
    assert!(build(&refs(&ok), &fitter, &one_d).is_ok());
    let nan = vec![vec![0.0f32, f32::NAN, 2.0, 3.0]];
    assert!(matches!(build(&refs(&nan), &fitter, &one_d), Err(BuildError::Tree(_))));
    let ragged = vec![vec![0.0f32; 4], vec![0.0; 3]];
    assert!(build(&refs(&ragged), &fitter, &BuildConfig { split_dims: vec![0, 1], ..BuildConfig::default() }).is_err());
    let empty = vec![Vec::<f32>::new()];
    assert!(build(&refs(&empty), &fitter, &one_d).is_err());
    assert!(build(&refs(&ok), &fitter, &BuildConfig { error_threshold: f64::NAN, ..one_d.clone() }).is_err());
    // A fitter error names the node.
    let t1 = [1.0f64; 1];
    let fitter = MeanFitter::new(&t1, 1);
    let e = build(&refs(&[vec![0.5f32]]), &fitter, &one_d);
    assert!(e.is_ok(), "one sample is enough for the mean fitter");
    let e = build(&refs(&[vec![]; 1]), &fitter, &one_d).unwrap_err();
    assert!(e.to_string().contains("no points"), "{e}");
}

/// Random points with a random piecewise-constant target of a few steps.
fn random_problem() -> impl Strategy<Value = (Vec<Vec<f32>>, Vec<f64>)> {
    (10usize..300, prop::collection::vec((0usize..3, 0.0f32..1.0, 0.5f64..5.0), 0..4)).prop_flat_map(|(n, steps)| {
        prop::collection::vec(
            prop::collection::vec(prop_oneof![3 => 0.0f32..1.0, 1 => (0u8..4).prop_map(|k| f32::from(k) / 4.0)], n),
            3,
        )
        .prop_map(move |cols| {
            let targets = (0..cols[0].len())
                .map(|i| 1.0 + steps.iter().map(|&(d, t, h)| if cols[d][i] < t { h } else { 0.0 }).sum::<f64>())
                .collect();
            (cols, targets)
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Lookups on the built tree agree with a scan of the leaf cells, and
    /// each leaf's reported samples are exactly the training points that a
    /// lookup sends to it.
    #[test]
    fn built_trees_route_like_a_brute_force_scan((cols, targets) in random_problem(), min in 1usize..6, queries in prop::collection::vec(prop::collection::vec(-0.5f32..1.5, 3), 20)) {
        let fitter = MeanFitter::new(&targets, min);
        let config = BuildConfig { split_dims: vec![0, 1, 2], max_depth: 8, ..BuildConfig::default() };
        let (tree, report) = build(&refs(&cols), &fitter, &config).unwrap();
        let leaves = tree.leaves();
        prop_assert_eq!(leaves.len(), report.leaves.len());
        let mut counts = vec![0usize; leaves.len()];
        for ((&a, &b), &c) in cols[0].iter().zip(&cols[1]).zip(&cols[2]) {
            let p = [a, b, c];
            let leaf = tree.find_index(&p).unwrap();
            counts[leaf] += 1;
            prop_assert!(report.leaves[leaf].bounds.contains(&p));
        }
        for (leaf, rep) in report.leaves.iter().enumerate() {
            prop_assert_eq!(rep.samples, counts[leaf]);
            prop_assert!(rep.samples >= min);
            prop_assert_eq!(rep.depth, leaves[leaf].depth);
        }
        for q in &queries {
            let hits: Vec<usize> = leaves.iter().filter(|l| l.cell.contains(q)).map(|l| l.payload).collect();
            prop_assert_eq!(hits.len(), 1);
            prop_assert_eq!(tree.find_index(q).unwrap(), hits[0]);
        }
    }
}

#[cfg(feature = "rayon")]
#[test]
fn the_tree_does_not_depend_on_the_thread_count() {
    let cols = grid(32);
    let targets: Vec<f64> = cols[0]
        .iter()
        .zip(&cols[1])
        .map(|(&x, &y)| 1.0 + (7.0 * x).floor() as f64 + (5.0 * y * y).floor() as f64)
        .collect();
    let fitter = MeanFitter::new(&targets, 4);
    let config = BuildConfig { seed: 99, ..two_d_config() };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| build(&refs(&cols), &fitter, &config).unwrap())
    };
    let (t1, r1) = run(1);
    let (t2, r2) = run(2);
    assert!(t1.leaf_count() > 8);
    assert_eq!(t1, t2);
    let strip = |r: &rrf_kdtree::BuildReport| {
        r.leaves.iter().map(|l| (l.depth, l.samples, l.stop, l.bounds.clone())).collect::<Vec<_>>()
    };
    assert_eq!(strip(&r1), strip(&r2));
    // Every leaf got its own seed.
    let mut seeds: Vec<u64> = t1.payloads().iter().map(|c| c.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len(), t1.leaf_count());
}

/// A [`MeanFitter`] that records every `leaf_done` call.
struct Recording<'a> {
    inner: MeanFitter<'a>,
    done: std::sync::Mutex<Vec<(usize, usize)>>,
}

impl Fitter for Recording<'_> {
    type Fit = Constant;
    type Error = NoSamples;
    fn min_samples(&self) -> usize {
        self.inner.min_samples()
    }
    fn fit(&self, indices: &[usize], seed: u64) -> Result<FitOutcome<Constant>, NoSamples> {
        self.inner.fit(indices, seed)
    }
    fn leaf_done(&self, report: &LeafReport) {
        self.done.lock().unwrap().push((report.depth, report.samples));
    }
}

/// Progress: every leaf is reported once, and their samples add up to all.
#[test]
fn every_leaf_is_reported_done_once() {
    let cols = grid(16);
    let targets: Vec<f64> = cols[0].iter().zip(&cols[1]).map(|(&x, &y)| 1.0 + f64::from(x * 3.0 + y * y)).collect();
    let fitter = Recording { inner: MeanFitter::new(&targets, 8), done: Default::default() };
    let config = BuildConfig { max_depth: 4, ..two_d_config() };
    let (tree, report) = build(&refs(&cols), &fitter, &config).unwrap();
    let mut done = fitter.done.into_inner().unwrap();
    let mut expected: Vec<(usize, usize)> = report.leaves.iter().map(|l| (l.depth, l.samples)).collect();
    done.sort_unstable();
    expected.sort_unstable();
    assert!(tree.leaf_count() > 1);
    assert_eq!(done, expected);
    assert_eq!(done.iter().map(|d| d.1).sum::<usize>(), 256);
}

/// `split_at` moves every cut to that fraction of its side: on a 16×16 grid
/// with a step at x0 = 0.25, cutting at a quarter isolates the step in one
/// split where midpoints need two; values outside (0, 1) are refused.
#[test]
fn split_at_moves_the_cuts_along_their_sides() {
    let cols = grid(16);
    let targets: Vec<f64> = cols[0].iter().map(|&x| if x < 0.25 { 1.0 } else { 3.0 }).collect();
    let r = refs(&cols);
    let fitter = MeanFitter::new(&targets, 4);
    let (mid, _) = build(&r, &fitter, &two_d_config()).unwrap();
    let (quarter, report) = build(&r, &fitter, &BuildConfig { split_at: 0.25, ..two_d_config() }).unwrap();
    assert_eq!(quarter.leaf_count(), 2, "one cut at the step");
    assert!(mid.leaf_count() > 2, "midpoints reach the step in two cuts");
    let Node::Split { dim, value, .. } = quarter.nodes()[0] else { panic!("the root is split") };
    // The grid's bounding box is [1/32, 31/32] on each axis.
    let (lo, hi) = (0.5_f32 / 16.0, 15.5_f32 / 16.0);
    assert_eq!(dim, 0);
    assert!((value - (lo + 0.25 * (hi - lo))).abs() < 1e-6, "{value}");
    assert!(report.leaves.iter().all(|l| l.stop == StopReason::Converged));
    for bad in [0.0, 1.0, -0.1, f64::NAN] {
        let err = build(&r, &fitter, &BuildConfig { split_at: bad, ..two_d_config() }).unwrap_err();
        assert!(matches!(err, BuildError::Config { parameter: "split_at", .. }), "{bad}: {err}");
    }
}
