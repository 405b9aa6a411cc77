//! The values of the golden files in `tests/data/golden/`, built from fixed
//! numbers (no RNG, no transcendental functions: every value is an exact
//! integer ratio rounded once, so it is the same on every machine).
//!
//! Shared by the generator `examples/write_golden.rs` (through `#[path]`)
//! and the tests `tests/golden.rs`, which compare the checked-in files with
//! what these values encode to. Changing anything here changes the golden
//! files, which takes a format version bump (see docs/model-format.md).

#![allow(dead_code)]

use rrf_core::glam::Vec3;
use rrf_core::{
    Arithmetic, EvalOptions, Layout, Rrf, SceneRrf, Tanh,
    data::{Dataset, Sample},
    model::{InputMask, Leaf, MaterialParam, MinMax, Mlp},
    rrf_kdtree::{Aabb, KdTree, Partition},
};

/// Material parameters of the golden model: an RGB albedo.
pub const N_P: usize = 3;
/// Hidden layer widths of every golden network.
pub const HIDDEN: [usize; 2] = [5, 4];
/// The object with the two-leaf tree.
pub const FLOOR: u32 = 2;
/// The object with one leaf.
pub const WALL: u32 = 5;
/// The split of the floor's tree: `px < 0.25` below, the rest above.
pub const SPLIT_DIM: usize = 0;
/// See [`SPLIT_DIM`].
pub const SPLIT_VALUE: f32 = 0.25;

/// A fixed value in `[-1, 1]`: `(h − 1000)/1000` for a hash `h` of
/// `(stream, i)` in `0..=2000`.
pub fn fixed(stream: u64, i: usize) -> f32 {
    let h = (stream.wrapping_mul(1_000_003).wrapping_add((i as u64).wrapping_mul(2_654_435_761))) % 2001;
    (h as f32 - 1000.0) / 1000.0
}

fn layout() -> Layout {
    Layout::new(N_P).unwrap()
}

/// A leaf reading the raw columns `kept`, with input ranges `[lo, hi]`
/// per kept column and network parameters from `stream`.
fn leaf(stream: u64, kept: &[usize], lo: &[f32], hi: &[f32], output: MinMax) -> Leaf {
    let n = Mlp::parameter_count(kept.len(), &HIDDEN, 3);
    let params: Vec<f32> = (0..n).map(|i| fixed(stream, i) * 0.75).collect();
    let mlp = Mlp::from_parameters(kept.len(), &HIDDEN, 3, &params).unwrap();
    Leaf::new(InputMask::new(layout().dim(), kept.to_vec()).unwrap(), MinMax::from_ranges(lo, hi).unwrap(), output, mlp)
        .unwrap()
}

/// The floor's leaf for `px < 0.25`: `py` and the normal are dropped (the
/// floor is flat), and so is `a1`.
pub fn floor_below() -> Leaf {
    // px pz vx vy vz lx ly lz a0 a2
    let kept = [0, 2, 3, 4, 5, 6, 7, 8, 12, 14];
    let lo = [-1.0, -1.0, -1.0, 0.0, -1.0, -0.5, 0.9, -0.5, 0.0, 0.0];
    let hi = [0.25, 1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 0.5, 1.0, 1.0];
    leaf(11, &kept, &lo, &hi, MinMax::from_ranges(&[0.0, 0.0, 0.0], &[0.5, 0.4, 0.3]).unwrap())
}

/// The floor's leaf for `px >= 0.25`; its blue output is not scaled (the
/// identity map `mapminmax` gives a constant channel: gain 1, xoffset −1).
pub fn floor_above() -> Leaf {
    // px pz vx vy vz lx ly lz a0 a1 a2
    let kept = [0, 2, 3, 4, 5, 6, 7, 8, 12, 13, 14];
    let lo = [0.25, -1.0, -1.0, 0.0, -1.0, -0.5, 0.9, -0.5, 0.0, 0.0, 0.0];
    let hi = [1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 0.5, 1.0, 1.0, 1.0];
    leaf(12, &kept, &lo, &hi, MinMax::new(vec![0.0, 0.0625, -1.0], vec![4.0, 5.0, 1.0]).unwrap())
}

/// The wall's only leaf: `pz` (the wall is at z = −1) is dropped.
pub fn wall_leaf() -> Leaf {
    // px py vx vy vz lx ly lz nx ny nz a0 a1 a2
    let kept = [0, 1, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14];
    let lo = [-1.0, -1.0, -1.0, -1.0, 0.0, -0.5, 0.9, -0.5, -0.1, -0.1, 0.9, 0.0, 0.0, 0.0];
    let hi = [1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 0.5, 0.1, 0.1, 1.0, 1.0, 1.0, 1.0];
    leaf(13, &kept, &lo, &hi, MinMax::from_ranges(&[0.0, 0.0, 0.0], &[0.25, 0.25, 0.5]).unwrap())
}

/// The raw-input box of the floor's samples.
pub fn floor_bounds() -> Aabb {
    let min = vec![-1.0, -1.0, -1.0, -1.0, 0.0, -1.0, -0.5, 0.9, -0.5, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
    let max = vec![1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 0.5, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0];
    Aabb::new(min, max).unwrap()
}

/// The raw-input box of the wall's samples.
pub fn wall_bounds() -> Aabb {
    let min = vec![-1.0, -1.0, -1.0, -1.0, -1.0, 0.0, -0.5, 0.9, -0.5, -0.1, -0.1, 0.9, 0.0, 0.0, 0.0];
    let max = vec![1.0, 1.0, -1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 0.5, 0.1, 0.1, 1.0, 1.0, 1.0, 1.0];
    Aabb::new(min, max).unwrap()
}

/// The floor's RRF: two leaves split on `px` at 0.25.
pub fn floor_rrf() -> Rrf {
    let tree = KdTree::from_partition(
        floor_bounds(),
        Partition::split(SPLIT_DIM, SPLIT_VALUE, Partition::Leaf(floor_below()), Partition::Leaf(floor_above())),
    )
    .unwrap();
    Rrf::new(layout(), tree).unwrap()
}

/// The wall's RRF: one leaf.
pub fn wall_rrf() -> Rrf {
    Rrf::single(layout(), wall_bounds(), wall_leaf()).unwrap()
}

/// The golden model without metadata: what a format-1 file can hold.
pub fn scene_plain() -> SceneRrf {
    SceneRrf::new(layout(), [(FLOOR, floor_rrf()), (WALL, wall_rrf())]).unwrap()
}

/// The object names of the golden model and samples (one not ASCII).
pub fn object_names() -> Vec<(u32, &'static str)> {
    vec![(FLOOR, "floor"), (WALL, "mur du fond — back wall")]
}

/// The material parameters of the golden model and samples.
pub fn material_params() -> Vec<MaterialParam> {
    vec![
        MaterialParam::new("albedo_r", "diffuse albedo, red (linear, 0..1)"),
        MaterialParam::new("albedo_g", "diffuse albedo, green"),
        MaterialParam::new("albedo_b", "diffuse albedo, blue"),
    ]
}

/// The golden model: `model-v2.rrf`.
pub fn scene() -> SceneRrf {
    scene_plain().with_object_names(object_names()).unwrap().with_material_params(material_params()).unwrap()
}

/// Number of golden samples.
pub const SAMPLES: usize = 36;

/// Sample `i` of the golden samples: floor samples (even `i` below 24) and
/// wall samples, with inputs inside and outside the leaves' ranges, some
/// exactly on the floor's split and some just below it.
pub fn sample(i: usize) -> Sample {
    let s = i as u64;
    let f = |k: u64| fixed(100 + s, k as usize);
    // Up to 1.5 times the training range on every side.
    let wide = |k: u64| f(k) * 1.5;
    let object = if i < 24 { FLOOR } else { WALL };
    let (x_p, n) = if object == FLOOR {
        let px = match i {
            0 | 1 => SPLIT_VALUE,
            2 => f32::from_bits(SPLIT_VALUE.to_bits() - 1), // the f32 just below
            3 => -1.0,
            _ => wide(0),
        };
        (Vec3::new(px, -1.0, wide(1)), Vec3::Y)
    } else {
        (Vec3::new(wide(0), wide(1), -1.0), Vec3::new(f(2) * 0.1, f(3) * 0.1, 1.0))
    };
    let v = Vec3::new(wide(4), f(5).abs(), wide(6));
    let l = Vec3::new(wide(7) * 0.5, 0.9 + f(8).abs() * 0.1, wide(9) * 0.5);
    let a = vec![f(10).abs(), f(11).abs() * 1.25, f(12).abs()];
    let rgb = Vec3::new(f(13).abs() * 0.5, f(14).abs() * 0.4, f(15).abs() * 0.3);
    Sample { object, x_p, v, l, n, a, rgb, var: None }
}

/// The variance of sample `i` (some exactly 0).
pub fn variance(i: usize) -> Vec3 {
    let f = |k: usize| fixed(300 + i as u64, k).abs() * 0.01;
    Vec3::new(if i.is_multiple_of(5) { 0.0 } else { f(0) }, f(1), f(2))
}

/// The golden samples without variance or metadata: what a format-1 binary
/// sample file can hold.
pub fn samples_plain() -> Dataset {
    let mut d = Dataset::new(layout(), true);
    for i in 0..SAMPLES {
        d.push(&sample(i)).unwrap();
    }
    d
}

/// The golden samples with variance and metadata: `samples-v2.bin`, and
/// `samples.csv` (which has no metadata).
pub fn samples() -> Dataset {
    let mut d = Dataset::new(layout(), true).with_variance([vec![], vec![], vec![]]).unwrap();
    for i in 0..SAMPLES {
        d.push(&Sample { var: Some(variance(i)), ..sample(i) }).unwrap();
    }
    d.with_object_names(object_names()).unwrap().with_material_params(material_params()).unwrap()
}

/// The golden model's evaluation of every golden sample, with the exact
/// `tanh` and separate multiply-adds: `expected-eval.csv`. It depends on the
/// platform's `tanhf` (glibc's is within 2 ulp, not correctly rounded), so it is
/// compared within a tolerance, never byte for byte.
pub fn expected_eval() -> Vec<(u32, Vec3)> {
    let model = scene();
    let data = samples();
    (0..data.len())
        .map(|i| {
            let s = data.sample(i).unwrap();
            let rrf = model.get(s.object).unwrap().clone().with_options(EvalOptions {
                tanh: Tanh::Exact,
                arithmetic: Arithmetic::Separate,
                ..EvalOptions::default()
            });
            (s.object, rrf.eval(s.x_p, s.v, s.l, s.n, &s.a))
        })
        .collect()
}

/// `expected-eval.csv` as text: `object,r,g,b`, one row per golden sample,
/// each value in the shortest form that reads back to the same f32.
pub fn expected_eval_csv(rows: &[(u32, Vec3)]) -> String {
    let mut out = String::from("object,r,g,b\n");
    for (object, rgb) in rows {
        out.push_str(&format!("{object},{:?},{:?},{:?}\n", rgb.x, rgb.y, rgb.z));
    }
    out
}

/// The tiny model of the worked example in docs/model-format.md
/// (`tiny-v2.rrf`): `n_p = 1`, one object (id 7, "box") with one leaf that
/// reads only `px`, a network 1 → 1 (tanh) → 3 (identity).
pub fn tiny_scene() -> SceneRrf {
    let layout = Layout::new(1).unwrap();
    let dim = layout.dim();
    let mask = InputMask::new(dim, vec![0]).unwrap();
    let input = MinMax::new(vec![-1.0], vec![1.0]).unwrap();
    let output = MinMax::new(vec![0.0, 0.0, 0.0], vec![2.0, 4.0, 1.0]).unwrap();
    let params = [2.0, 0.5, 0.5, -0.25, 1.0, 0.25, 0.5, 0.0];
    let mlp = Mlp::from_parameters(1, &[1], 3, &params).unwrap();
    let leaf = Leaf::new(mask, input, output, mlp).unwrap();
    let bounds = Aabb::new(vec![-1.0; dim], vec![1.0; dim]).unwrap();
    SceneRrf::new(layout, [(7, Rrf::single(layout, bounds, leaf).unwrap())])
        .unwrap()
        .with_object_names([(7, "box")])
        .unwrap()
        .with_material_params(vec![MaterialParam::new("a0", "albedo")])
        .unwrap()
}
