//! How fast an RRF evaluates, against the baselines that bound it: the
//! scalar `eval`, the fused SIMD batch evaluator on each instruction set,
//! the same network layer by layer through a GEMM library (the `gemm`
//! crate) on batches of 4096, and that library's sgemm throughput on this
//! machine. For 1 leaf and 64 leaves, random and image-coherent inputs, 1
//! and 2 threads, and a 1920×1080 frame with 1 and 4 lights.
//!
//! Run: `cargo run --release --example eval_speed` (add `-- --quick` for a
//! shorter run). It also writes `out/eval_speed/leaf.json` (the 1-leaf
//! model's weights and inputs) for `tools/eval_speed_peers.py`, which runs
//! ONNX Runtime and numpy on the same network.

#![allow(clippy::print_stdout)]

use std::time::Instant;

use rrf::glam::Vec3;
use rrf::rrf_core::model::fast_tanh;
use rrf::rrf_core::{Arithmetic, EvalOptions, Isa, Tanh};
use rrf::{Aabb, InputMask, KdTree, Layout, Leaf, MinMax, Mlp, Partition, PointLight, Rrf};

const HIDDEN: [usize; 2] = [20, 10];
const GEMM_BATCH: usize = 4096;

/// Uniform numbers from a seeded `rand` generator.
struct Gen(rand::rngs::StdRng);
impl Gen {
    fn new(seed: u64) -> Self {
        Gen(rand::SeedableRng::seed_from_u64(seed))
    }
    fn unit(&mut self) -> f32 {
        rand::RngExt::random(&mut self.0)
    }
    fn sym(&mut self) -> f32 {
        2.0 * self.unit() - 1.0
    }
}

fn leaf(layout: Layout, g: &mut Gen) -> Leaf {
    let dim = layout.dim();
    let n = Mlp::parameter_count(dim, &HIDDEN, 3);
    let params: Vec<f32> = (0..n).map(|_| g.sym()).collect();
    with_network(layout, Mlp::from_parameters(dim, &HIDDEN, 3, &params).unwrap())
}

fn with_network(layout: Layout, mlp: Mlp) -> Leaf {
    let dim = layout.dim();
    Leaf::new(
        InputMask::all(layout),
        MinMax::from_ranges(&vec![-1.0; dim], &vec![1.0; dim]).unwrap(),
        MinMax::from_ranges(&[0.0; 3], &[0.5; 3]).unwrap(),
        mlp,
    )
    .unwrap()
}

/// Two random 20-10 networks averaged as training stores an ensemble (the
/// default model): one 40 → 20 → 3 network whose middle layer is
/// block-diagonal (each member's 10 units read only its own 20), and the
/// output layer each member's weights halved.
fn ensemble_leaf(layout: Layout, g: &mut Gen) -> Leaf {
    let dim = layout.dim();
    let (h1, h2) = (2 * HIDDEN[0], 2 * HIDDEN[1]);
    let mut params: Vec<f32> = (0..h1 * dim + h1).map(|_| g.sym()).collect();
    for j in 0..h2 {
        params.extend((0..h1).map(|k| if (j < HIDDEN[1]) == (k < HIDDEN[0]) { g.sym() } else { 0.0 }));
    }
    params.extend((0..h2).map(|_| g.sym()));
    params.extend((0..3 * h2 + 3).map(|_| 0.5 * g.sym()));
    with_network(layout, Mlp::from_parameters(dim, &[h1, h2], 3, &params).unwrap())
}

/// Writes `out/eval_speed/leaf.json`: the 1-leaf model's network and
/// normalisation, and `rates` (what was measured), for
/// `tools/eval_speed_peers.py`. Returns the folder.
fn write_leaf_json(rrf: &Rrf, rates: serde_json::Value) -> std::io::Result<std::path::PathBuf> {
    let dir = std::path::PathBuf::from("out/eval_speed");
    std::fs::create_dir_all(&dir)?;
    let leaf = &rrf.tree().payloads()[0];
    let layers: Vec<serde_json::Value> = leaf
        .mlp()
        .layers()
        .iter()
        .map(|d| serde_json::json!({ "n_in": d.n_in(), "n_out": d.n_out(), "weights_row_major": d.weights_row_major(), "bias": d.bias() }))
        .collect();
    let mut doc = serde_json::json!({
        "input_gain": leaf.input_normalisation().gain(),
        "input_xoffset": leaf.input_normalisation().xoffset(),
        "output_gain": leaf.output_normalisation().gain(),
        "output_xoffset": leaf.output_normalisation().xoffset(),
        "layers": layers,
    });
    if let (Some(d), serde_json::Value::Object(r)) = (doc.as_object_mut(), rates) {
        d.extend(r);
    }
    std::fs::write(dir.join("leaf.json"), doc.to_string())?;
    Ok(dir)
}

/// Side of the square sgemm whose rate the kernel is compared with.
const SGEMM_SIDE: usize = 1024;

/// The fastest call of each, over `rounds` alternating rounds: the gemm
/// crate's sgemm of side [`SGEMM_SIDE`], `rrf.eval_batch` on all of
/// `columns` and on their first 4096 samples, and `other.eval_batch` on all
/// of them (infinite without `other`). On a shared machine contention comes
/// in bursts that an average absorbs unevenly, while the fastest call of
/// each is what the code can do.
fn fastest_calls(rounds: usize, rrf: &Rrf, other: Option<&Rrf>, columns: &[&[f32]]) -> [f64; 4] {
    let n = columns[0].len();
    let tile: Vec<&[f32]> = columns.iter().map(|c| &c[..4096]).collect();
    let mut out = vec![Vec3::ZERO; n];
    let big = SGEMM_SIDE;
    let a = vec![0.5f32; big * big];
    let mut c = vec![0.0f32; big * big];
    let mut t = [f64::INFINITY; 4];
    for _ in 0..rounds {
        t[0] = t[0].min(best_call(5, || sgemm(big, big, big, &a, &a, &mut c)));
        t[1] = t[1].min(best_call(40, || rrf.eval_batch(columns, &mut out).unwrap()));
        t[2] = t[2].min(best_call(400, || rrf.eval_batch(&tile, &mut out[..4096]).unwrap()));
        if let Some(o) = other {
            t[3] = t[3].min(best_call(40, || o.eval_batch(columns, &mut out).unwrap()));
        }
    }
    t
}

/// `--rates`: the 1-leaf model's batch rate at 65 536 random samples and
/// on batches of 4096 (inputs in cache), and the gemm crate's sgemm rate,
/// the fastest call of each over alternating rounds, printed as one JSON
/// line (for `tools/eval_speed_peers.py`, which alternates it with ONNX
/// Runtime and numpy); also writes `leaf.json`.
fn rates(random: &[Vec<f32>]) -> Result<(), Box<dyn std::error::Error>> {
    let rrf = model(1);
    let n = random[0].len();
    let r = refs(random);
    let [t_gemm, t_batch, t_tile, _] = fastest_calls(5, &rrf, None, &r);
    let doc = serde_json::json!({
        "isa": format!("{:?}", Isa::best()),
        "arithmetic": format!("{:?}", Arithmetic::native()),
        "macs_per_sample": macs_per_sample(rrf.layout().dim()),
        "batch_65536_samples_per_second": n as f64 / t_batch,
        "batch_4096_samples_per_second": 4096.0 / t_tile,
        "gemm_crate_sgemm_macs_per_second": SGEMM_SIDE.pow(3) as f64 / t_gemm,
    });
    write_leaf_json(&rrf, doc.clone())?;
    println!("{doc}");
    Ok(())
}

/// The frame and batch rates of averaged ensembles: 1 leaf and 64 leaves
/// (midpoint splits of x_p as [`model`]) of [`ensemble_leaf`] networks.
fn ensembles(quick: bool, random: &[Vec<f32>], coherent: &[Vec<f32>], w: usize, h: usize) {
    let layout = Layout::new(3).unwrap();
    let dim = layout.dim();
    let mut g = Gen::new(11);
    let single = ensemble_leaf(layout, &mut g);
    let dense = single.mlp().layers().iter().map(|d| d.n_in() * d.n_out()).sum::<usize>();
    let zeros = single.mlp().layers()[1].n_in() * single.mlp().layers()[1].n_out() / 2;
    println!(
        "\nAveraged ensembles (2 x 20-10 stored as one 15 -> 40 -> 20 -> 3 network, block-diagonal middle \
         layer): {dense} multiply-adds per sample as a dense network, {} without the zero blocks",
        dense - zeros
    );
    let bounds = Aabb::new(vec![-1.0; dim], vec![1.0; dim]).unwrap();
    let one = Rrf::single(layout, bounds.clone(), single).unwrap();
    let mut leaves = Vec::new();
    for _ in 0..64 {
        leaves.push(ensemble_leaf(layout, &mut g));
    }
    let mut it = leaves.into_iter();
    let p = split_leaves(&mut it, 6, 0, [-1.0; 3], [1.0; 3]);
    let many = Rrf::new(layout, KdTree::from_partition(bounds, p).unwrap()).unwrap();
    let rr = refs(random);
    let mut out = vec![Vec3::ZERO; random[0].len()];
    let t = time(quick, || one.eval_batch(&rr, &mut out).unwrap());
    println!("  eval_batch, 1 leaf, random inputs, 1 thread: {:.2} M samples/s", out.len() as f64 / t / 1e6);
    let light_cols = without_light_columns(coherent);
    let lr = refs(&light_cols);
    let light = [PointLight { position: Vec3::new(-0.2, 0.55, 0.1), intensity: Vec3::splat(10.0) }];
    let mut frame = vec![Vec3::ZERO; w * h];
    for (name, rrf) in [("1 leaf", &one), ("64 leaf", &many)] {
        let (t1, t2) = frame_times(quick, rrf, &lr, &light, &mut frame);
        println!(
            "  {w}x{h} frame, {name} ensemble model, 1 light: {:>6.1} ms (1 thread), {:>6.1} ms (2 threads)",
            t1 * 1e3,
            t2 * 1e3
        );
    }
}

/// The G-buffer columns with the three light-position columns emptied, as
/// `eval_lights_batch` takes them.
fn without_light_columns(columns: &[Vec<f32>]) -> Vec<Vec<f32>> {
    let mut c = columns.to_vec();
    for col in &mut c[Layout::LIGHT..Layout::LIGHT + 3] {
        col.clear();
    }
    c
}

/// Seconds per `eval_lights_batch` of the whole frame on 1 thread, and on
/// 2 threads each taking half of the pixels.
fn frame_times(quick: bool, rrf: &Rrf, cols: &[&[f32]], lights: &[PointLight], out: &mut [Vec3]) -> (f64, f64) {
    let t1 = time(quick, || rrf.eval_lights_batch(cols, lights, out).unwrap());
    let half = out.len() / 2;
    let p2 = pool(2);
    let (lo, hi) = out.split_at_mut(half);
    let lo_cols: Vec<&[f32]> = cols.iter().map(|c| if c.is_empty() { *c } else { &c[..half] }).collect();
    let hi_cols: Vec<&[f32]> = cols.iter().map(|c| if c.is_empty() { *c } else { &c[half..] }).collect();
    let t2 = time(quick, || {
        p2.install(|| {
            rayon::join(
                || rrf.eval_lights_batch(&lo_cols, lights, lo).unwrap(),
                || rrf.eval_lights_batch(&hi_cols, lights, hi).unwrap(),
            )
        });
    });
    (t1, t2)
}

/// Midpoint splits of x_p over the box, cycling x, y, z, down to `depth`,
/// with the leaves taken in order from `leaves`.
fn split_leaves(
    leaves: &mut impl Iterator<Item = Leaf>,
    depth: usize,
    level: usize,
    lo: [f32; 3],
    hi: [f32; 3],
) -> Partition<Leaf> {
    if level == depth {
        return Partition::Leaf(leaves.next().unwrap());
    }
    let d = level % 3;
    let mid = 0.5 * (lo[d] + hi[d]);
    let (mut h, mut l) = (hi, lo);
    h[d] = mid;
    l[d] = mid;
    let below = split_leaves(leaves, depth, level + 1, lo, h);
    let above = split_leaves(leaves, depth, level + 1, l, hi);
    Partition::split(d, mid, below, above)
}

/// 2^depth leaves: midpoint splits of x_p over [-1, 1]^3 ([`split_leaves`]).
fn model(leaves: usize) -> Rrf {
    let layout = Layout::new(3).unwrap();
    let dim = layout.dim();
    let mut g = Gen::new(7);
    let depth = leaves.trailing_zeros() as usize;
    let p = split_leaves(&mut std::iter::from_fn(|| Some(leaf(layout, &mut g))), depth, 0, [-1.0; 3], [1.0; 3]);
    Rrf::new(layout, KdTree::from_partition(Aabb::new(vec![-1.0; dim], vec![1.0; dim]).unwrap(), p).unwrap()).unwrap()
}

/// Independent uniform attributes in [-1, 1].
fn random_inputs(n: usize, dim: usize) -> Vec<Vec<f32>> {
    let mut g = Gen::new(99);
    (0..dim).map(|_| (0..n).map(|_| g.sym()).collect()).collect()
}

/// A 1920×1080 G-buffer: positions sweep the image smoothly, one material,
/// a fixed light; neighbouring pixels share leaves.
fn coherent_inputs(w: usize, h: usize, dim: usize) -> Vec<Vec<f32>> {
    let mut c = vec![vec![0.0f32; w * h]; dim];
    for j in 0..h {
        for i in 0..w {
            let p = j * w + i;
            let (x, y) = (2.0 * (i as f32 + 0.5) / w as f32 - 1.0, 1.0 - 2.0 * (j as f32 + 0.5) / h as f32);
            let z = 0.6 * (3.0 * x).sin() * (2.0 * y).cos();
            let v = Vec3::new(-x, -y, 2.0).normalize();
            let vals = [x, y, z, v.x, v.y, v.z, 0.2, 0.55, 0.1, 0.0, 0.0, 1.0, 0.7, 0.6, 0.5];
            for (k, &val) in vals.iter().enumerate() {
                c[k][p] = val;
            }
        }
    }
    c
}

/// Seconds per call: the best of 3 rounds of enough calls to last 0.2 s
/// (0.05 s with --quick).
fn time(quick: bool, mut f: impl FnMut()) -> f64 {
    f();
    let target = if quick { 0.05 } else { 0.2 };
    let t = Instant::now();
    let mut calls = 0;
    while t.elapsed().as_secs_f64() < target {
        f();
        calls += 1;
    }
    let calls = calls.max(1);
    (0..3)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..calls {
                f();
            }
            t.elapsed().as_secs_f64() / calls as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// Seconds of the fastest of `n` single calls.
fn best_call(n: usize, mut f: impl FnMut()) -> f64 {
    f();
    (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn refs(c: &[Vec<f32>]) -> Vec<&[f32]> {
    c.iter().map(Vec::as_slice).collect()
}

fn macs_per_sample(dim: usize) -> usize {
    let mut prev = dim;
    let mut m = 0;
    for &h in HIDDEN.iter().chain(&[3]) {
        m += prev * h;
        prev = h;
    }
    m
}

/// Row-major `c (m×n) = a (m×k) · b (k×n)` through the `gemm` crate.
fn sgemm(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n);
    #[allow(unsafe_code)]
    // SAFETY: the asserts above bound every access the strides describe.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr(),
            1,
            n as isize,
            false,
            a.as_ptr(),
            1,
            k as isize,
            b.as_ptr(),
            1,
            n as isize,
            0.0f32,
            1.0f32,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

/// The 1-leaf model evaluated layer by layer with GEMM on a batch:
/// normalise (sample-major matrix), then per layer `H = X Wᵀ`, add bias,
/// `tanh`; de-normalise.
struct GemmEval {
    layers: Vec<(usize, usize, Vec<f32>, Vec<f32>)>, // (n_in, n_out, Wᵀ row-major n_in×n_out, bias)
    bufs: [Vec<f32>; 2],
    x: Vec<f32>,
}

impl GemmEval {
    fn new(leaf: &Leaf) -> Self {
        let layers = leaf
            .mlp()
            .layers()
            .iter()
            .map(|d| {
                let w = d.weights_row_major();
                let mut wt = vec![0.0; d.n_in() * d.n_out()];
                for j in 0..d.n_out() {
                    for k in 0..d.n_in() {
                        wt[k * d.n_out() + j] = w[j * d.n_in() + k];
                    }
                }
                (d.n_in(), d.n_out(), wt, d.bias().to_vec())
            })
            .collect();
        Self { layers, bufs: [vec![0.0; GEMM_BATCH * 32], vec![0.0; GEMM_BATCH * 32]], x: vec![0.0; GEMM_BATCH * 16] }
    }

    fn run(&mut self, leaf: &Leaf, cols: &[&[f32]], out: &mut [Vec3]) {
        let norm = leaf.input_normalisation();
        let dim = cols.len();
        for (s, chunk) in out.chunks_mut(GEMM_BATCH).enumerate() {
            let m = chunk.len();
            let start = s * GEMM_BATCH;
            for (k, col) in cols.iter().enumerate() {
                let (g, o) = (norm.gain()[k], norm.xoffset()[k]);
                for i in 0..m {
                    self.x[i * dim + k] = (g * (col[start + i] - o) - 1.0).clamp(-1.0, 1.0);
                }
            }
            let last = self.layers.len() - 1;
            for (li, (n_in, n_out, wt, b)) in self.layers.iter().enumerate() {
                let [b0, b1] = &mut self.bufs;
                let (src, dst): (&[f32], &mut [f32]) = if li == 0 {
                    (&self.x, b0)
                } else if li % 2 == 1 {
                    (b0, b1)
                } else {
                    (b1, b0)
                };
                sgemm(m, *n_in, *n_out, src, wt, dst);
                for row in dst[..m * n_out].chunks_exact_mut(*n_out) {
                    for (v, &bias) in row.iter_mut().zip(b) {
                        *v += bias;
                        if li < last {
                            *v = fast_tanh(*v, Arithmetic::native());
                        }
                    }
                }
            }
            let res = if last.is_multiple_of(2) { &self.bufs[0] } else { &self.bufs[1] };
            let on = leaf.output_normalisation();
            for (i, o) in chunk.iter_mut().enumerate() {
                let r = |c: usize| (res[i * 3 + c] + 1.0) / on.gain()[c] + on.xoffset()[c];
                *o = Vec3::new(r(0), r(1), r(2));
            }
        }
    }
}

fn scalar_pass(rrf: &Rrf, cols: &[&[f32]], out: &mut [Vec3]) {
    for (i, o) in out.iter_mut().enumerate() {
        let v = |k: usize| Vec3::new(cols[k][i], cols[k + 1][i], cols[k + 2][i]);
        *o = rrf.eval(v(0), v(3), v(6), v(9), &[cols[12][i], cols[13][i], cols[14][i]]);
    }
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    let layout = Layout::new(3)?;
    let dim = layout.dim();
    let macs = macs_per_sample(dim) as f64;
    let n = 1 << 16;
    let (w, h) = (1920, 1080);
    let random = random_inputs(n, dim);
    let coherent = coherent_inputs(w, h, dim);
    if std::env::args().any(|a| a == "--rates") {
        return rates(&random);
    }
    if std::env::args().any(|a| a == "--ensembles") {
        ensembles(quick, &random, &coherent, w, h);
        return Ok(());
    }
    let models = [(1usize, model(1)), (64, model(64))];
    println!(
        "RRF evaluation speed, 15 → 20 → 10 → 3 ({macs} multiply-adds per sample), best ISA {:?}, arithmetic {:?}",
        Isa::best(),
        Arithmetic::native()
    );
    println!("CPU instruction sets available: {:?}\n", Isa::available());

    // (d) sgemm throughput of the GEMM library.
    let big = SGEMM_SIDE;
    let a = vec![0.5f32; big * big];
    let mut c = vec![0.0f32; big * big];
    let t_big = time(quick, || sgemm(big, big, big, &a, &a, &mut c));
    let sgemm_rate = (big * big * big) as f64 / t_big;
    let layer_rates: Vec<(String, f64)> = [(dim, 20), (20, 10), (10, 3)]
        .iter()
        .map(|&(k, nn)| {
            let a = vec![0.5f32; GEMM_BATCH * k];
            let b = vec![0.5f32; k * nn];
            let mut c = vec![0.0f32; GEMM_BATCH * nn];
            let t = time(quick, || sgemm(GEMM_BATCH, k, nn, &a, &b, &mut c));
            (format!("{GEMM_BATCH}x{k}x{nn}"), (GEMM_BATCH * k * nn) as f64 / t)
        })
        .collect();
    println!("sgemm (gemm crate, 1 thread): {:.1} GMAC/s at 1024³", sgemm_rate / 1e9);
    for (shape, r) in &layer_rates {
        println!("  on the network's layer shape {shape}: {:.1} GMAC/s", r / 1e9);
    }
    println!();

    println!("{:<44} {:>12} {:>10} {:>12}", "evaluator (1 thread unless stated)", "Msamples/s", "GMAC/s", "% of sgemm");
    let row = |name: &str, sps: f64| {
        println!(
            "{name:<44} {:>12.2} {:>10.2} {:>11.1}%",
            sps / 1e6,
            sps * macs / 1e9,
            100.0 * sps * macs / sgemm_rate
        );
    };
    let mut batch_1leaf = 0.0;
    let mut scalar_1leaf = 0.0;
    let mut gemm_1leaf = 0.0;
    let mut out = vec![Vec3::ZERO; w * h];
    for (leaves, rrf) in &models {
        for (input_name, cols) in [("random", &random), ("coherent", &coherent)] {
            let r = refs(cols);
            let len = r[0].len();
            let o = &mut out[..len];
            let tag = format!("{leaves} leaf{}, {input_name}", if *leaves == 1 { "" } else { "s" });
            for tanh in [Tanh::Fast, Tanh::Exact] {
                let m = rrf.clone().with_options(EvalOptions { tanh, ..rrf.options() });
                let t = time(quick, || scalar_pass(&m, &r, o));
                row(&format!("(a) eval, {tanh:?} tanh, {tag}"), len as f64 / t);
                if *leaves == 1 && tanh == Tanh::Fast && input_name == "random" {
                    scalar_1leaf = len as f64 / t;
                }
            }
            for isa in Isa::available() {
                let on_isa = rrf.clone().with_options(EvalOptions { isa, ..rrf.options() });
                let t = time(quick, || on_isa.eval_batch(&r, o).unwrap());
                row(&format!("(b) eval_batch {isa:?}, {tag}"), len as f64 / t);
                if *leaves == 1 && isa == Isa::best() && input_name == "random" {
                    batch_1leaf = len as f64 / t;
                }
            }
            let exact = rrf.clone().with_options(EvalOptions { tanh: Tanh::Exact, ..rrf.options() });
            let t = time(quick, || exact.eval_batch(&r, o).unwrap());
            row(&format!("(b) eval_batch, Exact tanh, {tag}"), len as f64 / t);
            for threads in [1, 2] {
                let p = pool(threads);
                let t = time(quick, || p.install(|| rrf.eval_batch_par(&r, o).unwrap()));
                row(&format!("(b) eval_batch_par, {threads} thread(s), {tag}"), len as f64 / t);
            }
            if *leaves == 1 {
                let mut g = GemmEval::new(&rrf.tree().payloads()[0]);
                let leaf = &rrf.tree().payloads()[0];
                let t = time(quick, || g.run(leaf, &r, o));
                row(&format!("(c) layer-by-layer gemm, batch {GEMM_BATCH}, {tag}"), len as f64 / t);
                if input_name == "random" {
                    gemm_1leaf = len as f64 / t;
                }
            }
        }
    }

    // The cost of grouping samples by leaf: random inputs over 64 leaves,
    // as given and sorted by leaf beforehand.
    let rrf64 = &models[1].1;
    let r = refs(&random);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| rrf64.tree().find_index_by(|d| random[d][i]));
    let sorted: Vec<Vec<f32>> = random.iter().map(|c| order.iter().map(|&i| c[i]).collect()).collect();
    let rs = refs(&sorted);
    let o = &mut out[..n];
    let t_random = time(quick, || rrf64.eval_batch(&r, o).unwrap());
    let t_sorted = time(quick, || rrf64.eval_batch(&rs, o).unwrap());
    println!(
        "\ngrouping by leaf (64 leaves, random inputs): {:.1} ns/sample as given, {:.1} ns/sample pre-sorted by leaf: \
         grouping costs {:.1} ns/sample ({:.0} % of the batch time)",
        t_random / n as f64 * 1e9,
        t_sorted / n as f64 * 1e9,
        (t_random - t_sorted) / n as f64 * 1e9,
        100.0 * (t_random - t_sorted) / t_random
    );

    // The leaf lookup inside the grouping: one point at a time, and eight
    // points in lockstep (what eval_batch uses).
    let mut leaf_ix = vec![0u32; n];
    let t_one = time(quick, || {
        for (i, l) in leaf_ix.iter_mut().enumerate() {
            *l = rrf64.tree().find_index_by(|d| random[d][i]) as u32;
        }
    });
    let t_many = time(quick, || rrf64.tree().find_indices_by(&mut leaf_ix, |i, d| random[d][i]));
    println!(
        "leaf lookup (64 leaves, depth 6): {:.1} ns/sample one at a time (find_index_by), {:.1} ns/sample \
         eight in lockstep (find_indices_by)",
        t_one / n as f64 * 1e9,
        t_many / n as f64 * 1e9
    );

    // A 1920×1080 frame with 1 and 4 lights, 1 and 2 threads.
    println!("\n1920×1080 frame (coherent G-buffer), eval_lights_batch:");
    let light_cols = without_light_columns(&coherent);
    let lr = refs(&light_cols);
    let lights: Vec<PointLight> = (0..4)
        .map(|k| PointLight { position: Vec3::new(-0.6 + 0.4 * k as f32, 0.55, 0.1), intensity: Vec3::splat(10.0) })
        .collect();
    for (leaves, rrf) in &models {
        for count in [1usize, 4] {
            let (t1, t2) = frame_times(quick, rrf, &lr, &lights[..count], &mut out);
            println!(
                "  {leaves:>2} leaf model, {count} light(s): {:>6.1} ms (1 thread), {:>6.1} ms (2 threads)",
                t1 * 1e3,
                t2 * 1e3
            );
        }
    }

    // The targets, measured again as the fastest single call of many, with
    // sgemm and the batch evaluator alternated over several rounds.
    let rrf1 = &models[0].1;
    let arithmetic = match Arithmetic::native() {
        Arithmetic::Fused => Arithmetic::Separate,
        Arithmetic::Separate => Arithmetic::Fused,
    };
    let other = rrf1.clone().with_options(EvalOptions { arithmetic, ..rrf1.options() });
    let rounds = if quick { 2 } else { 5 };
    let [t_gemm, t_batch, t_tile, t_other] = fastest_calls(rounds, rrf1, Some(&other), &refs(&random));
    let gemm_best = SGEMM_SIDE.pow(3) as f64 / t_gemm;
    let pct = |samples: f64, t: f64| 100.0 * samples / t * macs / gemm_best;
    println!("\nTargets (issue 8), 1 leaf, random inputs, 1 thread:");
    println!(
        "  fastest call of each, {rounds} alternating rounds: sgemm {:.1} GMAC/s; batch {:.2} M samples/s on 65536 \
         samples, {:.2} M/s on batches of 4096 (inputs in cache)",
        gemm_best / 1e9,
        n as f64 / t_batch / 1e6,
        4096.0 / t_tile / 1e6
    );
    println!(
        "  batch MAC rate / sgemm MAC rate: {:.1} % on 65536 samples, {:.1} % on batches of 4096 (target >= 50 %)",
        pct(n as f64, t_batch),
        pct(4096.0, t_tile)
    );
    println!(
        "  {:?} multiply-adds: {:.1} % of sgemm ({:.2}x the {:?} native ones' time)",
        other.options().arithmetic,
        pct(n as f64, t_other),
        t_other / t_batch,
        Arithmetic::native()
    );
    println!(
        "  (the table above, 0.2 s rounds: batch {:.1} % of its first sgemm)",
        100.0 * batch_1leaf * macs / sgemm_rate
    );
    println!("  batch / scalar eval: {:.1}x (target >= 4x)", batch_1leaf / scalar_1leaf);
    println!("  batch / layer-by-layer gemm: {:.1}x", batch_1leaf / gemm_1leaf);

    // Weights and inputs for tools/eval_speed_peers.py.
    let rates = serde_json::json!({
        "rrf_batch_samples_per_second": batch_1leaf,
        "rrf_scalar_samples_per_second": scalar_1leaf,
        "gemm_samples_per_second": gemm_1leaf,
        "sgemm_macs_per_second": sgemm_rate,
    });
    let dir = write_leaf_json(&models[0].1, rates)?;
    println!("\nwrote {}", dir.join("leaf.json").display());
    Ok(())
}
