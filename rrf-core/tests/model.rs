//! Construction rules of leaves and scene models, a pinned output, and
//! dataset evaluation.

mod common;

use rrf_core::glam::Vec3;
use rrf_core::{
    Arithmetic, CoreError, EvalOptions, Layout, Rrf, SceneRrf, Tanh,
    data::{Dataset, Sample, relative_l2},
    model::{InputMask, Leaf, MaterialParam, MinMax, Mlp, OutputEncoding},
    rrf_kdtree::{Aabb, KdTree, Partition},
};

/// The fixed model of the value-stability test: 15 → 20 → 10 → 3 over the
/// full Lambertian layout, parameters from a formula.
fn fixed_rrf() -> Rrf {
    let layout = Layout::new(3).unwrap();
    let dim = layout.dim();
    let n = Mlp::parameter_count(dim, &[20, 10], 3);
    let params: Vec<f32> = (0..n).map(|i| ((i as f32) * 0.7).sin() * 0.6).collect();
    let mlp = Mlp::from_parameters(dim, &[20, 10], 3, &params).unwrap();
    let lo: Vec<f32> = (0..dim).map(|k| -1.0 - 0.05 * k as f32).collect();
    let hi: Vec<f32> = (0..dim).map(|k| 1.0 + 0.1 * k as f32).collect();
    let leaf = Leaf::new(
        InputMask::all(layout),
        MinMax::from_ranges(&lo, &hi).unwrap(),
        MinMax::from_ranges(&[0.0, 0.0, 0.0], &[0.5, 0.4, 0.3]).unwrap(),
        mlp,
    )
    .unwrap();
    Rrf::single(layout, Aabb::new(lo, hi).unwrap(), leaf).unwrap()
}

fn ulps(a: f32, b: f32) -> u32 {
    (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32
}

/// Pinned, in both arithmetics (each gives the same bits on every CPU), so
/// that an accidental change of the arithmetic (operation order,
/// normalisation, clamping) is caught. Two ULPs of slack allow for a
/// platform `tanhf` that rounds differently; the values were also checked
/// against an f64 evaluation (below).
#[test]
fn value_stability() {
    let rrf = fixed_rrf().with_options(EvalOptions { tanh: Tanh::Exact, ..EvalOptions::default() });
    let inputs = [
        (Vec3::new(0.1, -0.2, 0.3), Vec3::new(0.0, 0.6, 0.8), Vec3::new(0.2, 0.55, 0.1), Vec3::Y, [0.7, 0.6, 0.5]),
        (Vec3::new(-0.9, 0.9, 0.0), Vec3::Z, Vec3::new(-0.5, 0.0, 0.4), Vec3::X, [0.1, 0.9, 0.2]),
        (Vec3::splat(5.0), -Vec3::Z, Vec3::splat(-5.0), -Vec3::Y, [2.0, -2.0, 0.0]),
    ];
    for (arithmetic, tanh, pinned) in [
        (Arithmetic::Separate, Tanh::Exact, PINNED),
        (Arithmetic::Separate, Tanh::Fast, PINNED_FAST),
        (Arithmetic::Fused, Tanh::Exact, PINNED_FUSED),
        (Arithmetic::Fused, Tanh::Fast, PINNED_FAST_FUSED),
    ] {
        let rrf = rrf.clone().with_options(EvalOptions { tanh, arithmetic, ..EvalOptions::default() });
        for ((x, v, l, n, a), want) in inputs.iter().zip(pinned) {
            let got = rrf.eval(*x, *v, *l, *n, a);
            for c in 0..3 {
                assert!(
                    ulps(got[c], f32::from_bits(want[c])) <= 2,
                    "channel {c}: got {} ({:#x}), pinned {} ({:#x})",
                    got[c],
                    got[c].to_bits(),
                    f32::from_bits(want[c]),
                    want[c]
                );
            }
            let reference = f64_eval(&rrf, &[x.to_array(), v.to_array(), l.to_array(), n.to_array(), *a].concat());
            for c in 0..3 {
                assert!((f64::from(got[c]) - reference[c]).abs() < 1e-5, "{} vs {}", got[c], reference[c]);
            }
        }
    }
}

/// Recorded from this implementation on x86-64 Linux (glibc `tanhf`): the
/// values are 0.33900884, 0.105132, -0.010690999; 0.2996006, 0.104327545,
/// 0.012044228; 0.5247754, 0.19452016, -0.021066016.
const PINNED: [[u32; 3]; 3] = [
    [0x3ead_9291, 0x3dd7_4f72, 0xbc2f_294d],
    [0x3e99_6540, 0x3dd5_a9ae, 0x3c45_5527],
    [0x3f06_57ae, 0x3e47_304b, 0xbcac_92a3],
];

/// The same with [`Tanh::Fast`] (0.33900875, 0.10513195, -0.010690999;
/// 0.2996005, 0.104327485, 0.012044228; 0.5247754, 0.19452007, -0.021066105).
const PINNED_FAST: [[u32; 3]; 3] = [
    [0x3ead_928e, 0x3dd7_4f6b, 0xbc2f_294d],
    [0x3e99_653d, 0x3dd5_a9a6, 0x3c45_5527],
    [0x3f06_57ae, 0x3e47_3045, 0xbcac_92d3],
];

/// [`PINNED`] with fused multiply-adds (0.33900884, 0.105132, -0.010691035;
/// 0.2996006, 0.10432754, 0.012044218; 0.52477545, 0.19452015, -0.021066034).
const PINNED_FUSED: [[u32; 3]; 3] = [
    [0x3ead_9291, 0x3dd7_4f72, 0xbc2f_2973],
    [0x3e99_6540, 0x3dd5_a9ad, 0x3c45_551d],
    [0x3f06_57af, 0x3e47_304a, 0xbcac_92ad],
];

/// [`PINNED_FAST`] with fused multiply-adds (0.33900878, 0.10513191,
/// -0.010691035; 0.29960054, 0.1043275, 0.012044228; 0.5247754, 0.19452009,
/// -0.021066088).
const PINNED_FAST_FUSED: [[u32; 3]; 3] = [
    [0x3ead_928f, 0x3dd7_4f66, 0xbc2f_2973],
    [0x3e99_653e, 0x3dd5_a9a8, 0x3c45_5527],
    [0x3f06_57ae, 0x3e47_3046, 0xbcac_92ca],
];

/// The leaf evaluated in f64 from its stored f32 parameters.
fn f64_eval(rrf: &Rrf, raw: &[f32]) -> [f64; 3] {
    let leaf = &rrf.tree().payloads()[0];
    let norm = leaf.input_normalisation();
    let mut x: Vec<f64> = leaf
        .mask()
        .kept()
        .enumerate()
        .map(|(i, k)| {
            let y = f64::from(norm.gain()[i]) * (f64::from(raw[k]) - f64::from(norm.xoffset()[i])) - 1.0;
            y.clamp(-1.0, 1.0)
        })
        .collect();
    let layers = leaf.mlp().layers();
    for (li, l) in layers.iter().enumerate() {
        x = (0..l.n_out())
            .map(|j| {
                let s = f64::from(l.bias()[j])
                    + (0..l.n_in()).map(|k| f64::from(l.weight(j, k).unwrap()) * x[k]).sum::<f64>();
                if li + 1 < layers.len() { s.tanh() } else { s }
            })
            .collect();
    }
    let out = leaf.output_normalisation();
    [0, 1, 2].map(|c| (x[c] + 1.0) / f64::from(out.gain()[c]) + f64::from(out.xoffset()[c]))
}

#[test]
fn leaves_check_their_parts() {
    let layout = Layout::new(0).unwrap();
    let mask = InputMask::new(layout.dim(), vec![0, 1]).unwrap();
    let two = MinMax::from_ranges(&[0.0, 0.0], &[1.0, 1.0]).unwrap();
    let rgb = MinMax::from_ranges(&[0.0; 3], &[1.0; 3]).unwrap();
    let mlp = |n_in, n_out| Mlp::zeros(n_in, &[4], n_out).unwrap();
    assert!(Leaf::new(mask.clone(), two.clone(), rgb.clone(), mlp(2, 3)).is_ok());
    assert!(matches!(
        Leaf::new(mask.clone(), two.clone(), rgb.clone(), mlp(3, 3)),
        Err(CoreError::DimensionMismatch { .. })
    ));
    assert!(Leaf::new(mask.clone(), two.clone(), rgb.clone(), mlp(2, 2)).is_err());
    assert!(Leaf::new(mask.clone(), rgb.clone(), rgb.clone(), mlp(2, 3)).is_err());
    assert!(Leaf::new(mask.clone(), two.clone(), two.clone(), mlp(2, 3)).is_err());
    // Outputs that could overflow f32 after de-normalisation are refused.
    let tiny_gain = MinMax::new(vec![0.0; 3], vec![1e-37; 3]).unwrap();
    let big = Mlp::from_parameters(2, &[], 3, &[1.0; 9]).unwrap();
    let e = Leaf::new(mask.clone(), two.clone(), tiny_gain, big).unwrap_err();
    assert!(e.to_string().contains("output 0"), "{e}");
    // A bound that fits linearly but not once squared: |output| ≤ (9 + 1)/1e-18 = 1e19, squared 1e38.
    let small_gain = MinMax::new(vec![0.0; 3], vec![1e-18; 3]).unwrap();
    let linear = Leaf::new(mask.clone(), two.clone(), small_gain, Mlp::from_parameters(2, &[], 3, &[3.0; 9]).unwrap());
    let e = linear.unwrap().with_output_encoding(OutputEncoding::Sqrt).unwrap_err();
    assert!(e.to_string().contains("output 0 can reach 9.99"), "{e}");
    // A leaf's mask must have the RRF's dimension.
    let leaf = Leaf::new(mask, two, rgb, mlp(2, 3)).unwrap();
    let bounds = Aabb::new(vec![0.0; 12], vec![1.0; 12]).unwrap();
    assert!(Rrf::single(Layout::new(1).unwrap(), bounds.clone(), leaf.clone()).is_err());
    let wrong_tree = KdTree::single(Aabb::new(vec![0.0; 13], vec![1.0; 13]).unwrap(), leaf.clone());
    assert!(Rrf::new(layout, wrong_tree).is_err());
    assert!(Rrf::single(layout, bounds, leaf).is_ok());
}

#[test]
fn scenes_check_ids_and_layouts() {
    let a = common::random_rrf(1, 2, 1);
    let b = common::random_rrf(2, 2, 1);
    let c = common::random_rrf(3, 1, 1);
    let layout = Layout::new(2).unwrap();
    let s = SceneRrf::new(layout, [(9, a.clone()), (4, b.clone())]).unwrap();
    assert_eq!(s.objects().map(|(id, _)| id).collect::<Vec<_>>(), vec![4, 9]);
    assert_eq!(s.get(9), Some(&a));
    assert!(s.get(5).is_none());
    assert!(s.eval(5, Vec3::ZERO, Vec3::Z, Vec3::Y, Vec3::Y, &[]).is_none());
    assert_eq!(s.n_params(), a.n_params() + b.n_params());
    assert_eq!(s.leaf_count(), a.tree().leaf_count() + b.tree().leaf_count());
    let e = SceneRrf::new(layout, [(1, a.clone()), (1, b)]).unwrap_err();
    assert!(e.to_string().contains("object id 1"), "{e}");
    assert!(SceneRrf::new(layout, [(1, a), (2, c)]).is_err());
}

#[test]
fn predict_and_evaluate_per_object() {
    let scene = common::random_scene(77, 1, 3);
    let data = common::random_dataset(78, 1, 200, Some(3));
    let predicted = scene.predict(&data).unwrap();
    for (i, p) in predicted.iter().enumerate() {
        let s = data.sample(i).unwrap();
        assert_eq!(*p, scene.eval(s.object, s.x_p, s.v, s.l, s.n, &s.a).unwrap());
    }
    let report = scene.evaluate(&data).unwrap();
    let reference: Vec<Vec3> = (0..data.len()).map(|i| data.target_rgb(i).unwrap()).collect();
    let overall = relative_l2(&predicted, &reference).unwrap();
    assert!((report.overall.value() - overall).abs() < 1e-12);
    assert_eq!(report.per_object.len(), 3);
    assert_eq!(report.per_object.values().map(|r| r.count).sum::<usize>(), 200);
    // An object without a model is an error naming it.
    let mut other = Dataset::new(Layout::new(1).unwrap(), true);
    other
        .push(&Sample {
            object: 1,
            x_p: Vec3::ZERO,
            v: Vec3::Z,
            l: Vec3::Y,
            n: Vec3::Y,
            a: vec![0.5],
            rgb: Vec3::ONE,
            var: None,
        })
        .unwrap();
    assert!(matches!(scene.predict(&other), Err(CoreError::UnknownObject { object: 1 })));
    assert!(scene.predict(&common::random_dataset(1, 2, 3, None)).is_err());
}

#[test]
fn a_partitioned_rrf_routes_to_the_right_leaf() {
    let layout = Layout::new(0).unwrap();
    let mut g = common::Gen::new(5);
    let left = common::random_leaf(&mut g, layout);
    let right = common::random_leaf(&mut g, layout);
    let bounds = Aabb::new(vec![-1.0; 12], vec![1.0; 12]).unwrap();
    // Split on the light's x coordinate (index 6).
    let tree = KdTree::from_partition(
        bounds,
        Partition::split(6, 0.0, Partition::Leaf(left.clone()), Partition::Leaf(right.clone())),
    )
    .unwrap();
    let rrf = Rrf::new(layout, tree).unwrap();
    let raw = |lx: f32| {
        let mut r = vec![0.1f32; 12];
        r[6] = lx;
        r
    };
    for lx in [-0.5f32, 0.0, 0.5] {
        let r = raw(lx);
        let want = if lx < 0.0 { &left } else { &right }.eval_raw(rrf.options(), &r).unwrap();
        let v = |k: usize| Vec3::from_slice(&r[k..k + 3]);
        assert_eq!(rrf.eval(v(0), v(3), v(6), v(9), &[]), want);
    }
}

#[test]
fn scene_metadata_defaults_and_validation() {
    let scene = common::random_scene(3, 2, 2);
    assert_eq!(scene.material_params(), &[MaterialParam::new("a0", ""), MaterialParam::new("a1", "")]);
    assert_eq!(scene.object_name(0), None);
    assert_eq!(scene.object_names().len(), 0);
    let named = scene
        .clone()
        .with_object_names([(3, "back wall"), (0, "floor"), (9, "lamp, no model"), (4, "")])
        .unwrap()
        .with_material_params(vec![MaterialParam::new("rho", "albedo"), MaterialParam::new("s", "")])
        .unwrap();
    assert_eq!(named.object_name(0), Some("floor"));
    assert_eq!(named.object_name(4), None);
    assert_eq!(named.object_names().map(|(id, _)| id).collect::<Vec<_>>(), vec![0, 3, 9]);
    assert_eq!(named.material_params()[0].meaning, "albedo");
    assert_ne!(named, scene);
    // Evaluation does not depend on metadata.
    let a = [0.5, 0.5];
    assert_eq!(
        named.eval(3, Vec3::ONE, Vec3::Y, Vec3::Y, Vec3::Y, &a),
        scene.eval(3, Vec3::ONE, Vec3::Y, Vec3::Y, Vec3::Y, &a)
    );
    for bad in [vec![(1, "a\nb")], vec![(1, "x"), (1, "y")], vec![(2, &*"n".repeat(256))]] {
        let e = scene.clone().with_object_names(bad).unwrap_err();
        assert!(matches!(e, CoreError::InvalidParameter { .. }), "{e}");
    }
    let e = scene.clone().with_material_params(vec![MaterialParam::default_for(0)]).unwrap_err();
    assert!(matches!(e, CoreError::DimensionMismatch { expected: 2, found: 1, .. }), "{e}");
    let same = vec![MaterialParam::new("x", ""), MaterialParam::new("x", "")];
    assert!(scene.clone().with_material_params(same).is_err());
    let empty = vec![MaterialParam::new("", ""), MaterialParam::new("x", "")];
    assert!(scene.clone().with_material_params(empty).is_err());
    let tab = vec![MaterialParam::new("x", "a\tb"), MaterialParam::new("y", "")];
    assert!(scene.with_material_params(tab).is_err());
}
