//! A renderer's view of the runtime model alone, without training: build a
//! partitioned RRF (hand-set weights, the paper's 15 → 20 → 10 → 3 network
//! per leaf), save it as a model file, load it back as a renderer would, and
//! evaluate a 1920×1080 G-buffer with `eval` and `eval_batch`, printing the
//! throughput of each.
//!
//! Run: `cargo run --release --example quickstart`

#![allow(clippy::print_stdout)]

use std::time::Instant;

use rrf::glam::Vec3;
use rrf::{Aabb, InputMask, KdTree, Layout, Leaf, MinMax, Mlp, Partition, Rrf, SceneRrf};

fn leaf(layout: Layout, seed: f32) -> Result<Leaf, rrf::CoreError> {
    let dim = layout.dim();
    let n = Mlp::parameter_count(dim, &Mlp::DEFAULT_HIDDEN, 3);
    let params: Vec<f32> = (0..n).map(|i| ((i as f32 + seed) * 0.7).sin() * 0.5).collect();
    Leaf::new(
        InputMask::all(layout),
        MinMax::from_ranges(&vec![-1.0; dim], &vec![1.0; dim])?,
        MinMax::from_ranges(&[0.0; 3], &[0.2; 3])?,
        Mlp::from_parameters(dim, &Mlp::DEFAULT_HIDDEN, 3, &params)?,
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let layout = Layout::new(3)?;
    let dim = layout.dim();
    // Four leaves: split on x_p.x, then on x_p.y.
    let tree = KdTree::from_partition(
        Aabb::new(vec![-1.0; dim], vec![1.0; dim])?,
        Partition::split(
            0,
            0.0,
            Partition::split(1, 0.0, Partition::Leaf(leaf(layout, 0.0)?), Partition::Leaf(leaf(layout, 1.0)?)),
            Partition::split(1, 0.0, Partition::Leaf(leaf(layout, 2.0)?), Partition::Leaf(leaf(layout, 3.0)?)),
        ),
    )?;
    let model = SceneRrf::single(Rrf::new(layout, tree)?);

    let dir = std::path::Path::new("out/quickstart");
    std::fs::create_dir_all(dir)?;
    let path = dir.join("model.rrf");
    model.save(&path)?;
    let loaded = SceneRrf::load(&path)?;
    assert_eq!(loaded, model);
    let rrf = loaded.get(0).ok_or("object 0 missing")?;
    println!(
        "model: {} leaves, {} weights, {} bytes on disk ({})",
        loaded.leaf_count(),
        loaded.n_params(),
        std::fs::metadata(&path)?.len(),
        path.display()
    );

    // A synthetic G-buffer: positions sweep the box, a fixed light.
    let (w, h) = (1920usize, 1080usize);
    let n = w * h;
    let mut columns = vec![vec![0.0f32; n]; dim];
    for j in 0..h {
        for i in 0..w {
            let p = j * w + i;
            columns[0][p] = 2.0 * (i as f32 + 0.5) / w as f32 - 1.0;
            columns[1][p] = 1.0 - 2.0 * (j as f32 + 0.5) / h as f32;
            columns[2][p] = -0.5;
            columns[5][p] = 1.0; // v = +z
            columns[7][p] = 0.9; // l = (0, 0.9, 0)
            columns[10][p] = 1.0; // n = +y
            columns[12][p] = 0.7;
            columns[13][p] = 0.6;
            columns[14][p] = 0.5;
        }
    }
    let refs: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
    let mut scalar = vec![Vec3::ZERO; n];
    let t = Instant::now();
    for (p, o) in scalar.iter_mut().enumerate() {
        let v = |k: usize| Vec3::new(refs[k][p], refs[k + 1][p], refs[k + 2][p]);
        *o = rrf.eval(v(0), v(3), v(6), v(9), &[refs[12][p], refs[13][p], refs[14][p]]);
    }
    let t_scalar = t.elapsed().as_secs_f64();
    let mut batch = vec![Vec3::ZERO; n];
    let t = Instant::now();
    rrf.eval_batch(&refs, &mut batch)?;
    let t_batch = t.elapsed().as_secs_f64();
    let identical =
        scalar.iter().zip(&batch).all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits));
    let mean = batch.iter().fold(Vec3::ZERO, |s, &x| s + x) / n as f32;

    println!("1920x1080 frame, one light, one thread:");
    println!("  {:<12} {:>10} {:>14}", "path", "ms/frame", "Msamples/s");
    println!("  {:<12} {:>10.1} {:>14.2}", "eval", t_scalar * 1e3, n as f64 / t_scalar / 1e6);
    println!("  {:<12} {:>10.1} {:>14.2}", "eval_batch", t_batch * 1e3, n as f64 / t_batch / 1e6);
    println!("  batch / scalar speed: {:.2}x; results bit-identical: {identical}", t_scalar / t_batch);
    println!("  mean indirect radiance: {mean:?}");
    Ok(())
}
