//! The facade exposes what a user needs from one import, and a model built
//! through it survives the model file.

use rrf::glam::Vec3;
use rrf::{Aabb, InputMask, Layout, Leaf, MinMax, Mlp, Rrf, SceneRrf};

#[test]
fn build_save_load_eval_through_the_facade() {
    let layout = Layout::new(0).unwrap();
    let mask = InputMask::new(layout.dim(), vec![0, 1, 2]).unwrap();
    let n = Mlp::parameter_count(3, &[5], 3);
    let params: Vec<f32> = (0..n).map(|i| (i as f32 * 0.3).cos()).collect();
    let leaf = Leaf::new(
        mask,
        MinMax::from_ranges(&[-1.0; 3], &[1.0; 3]).unwrap(),
        MinMax::from_ranges(&[0.0; 3], &[1.0; 3]).unwrap(),
        Mlp::from_parameters(3, &[5], 3, &params).unwrap(),
    )
    .unwrap();
    let rrf = Rrf::single(layout, Aabb::new(vec![-1.0; 12], vec![1.0; 12]).unwrap(), leaf).unwrap();
    let scene = SceneRrf::single(rrf);
    let dir = std::env::temp_dir().join(format!("rrf-facade-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("m.rrf");
    scene.save(&path).unwrap();
    let back = SceneRrf::load(&path).unwrap();
    let x = Vec3::new(0.2, -0.3, 0.4);
    assert_eq!(back.eval(0, x, Vec3::Z, Vec3::Y, Vec3::Y, &[]), scene.eval(0, x, Vec3::Z, Vec3::Y, Vec3::Y, &[]));
    std::fs::remove_dir_all(&dir).unwrap();
}
