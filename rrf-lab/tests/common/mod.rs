//! Helpers shared by rrf-lab's integration tests.

use std::path::Path;

use glam::Vec3;
use rrf_lab::{DemoConfig, Quiet, run};

/// Runs `config` again with other held-out lights into `dir/b` and checks
/// that its samples and model are those of the run in `dir/a`, byte for
/// byte: nothing that shapes the model read the held-out set.
pub fn assert_independent_of_held_out_lights(config: &DemoConfig, dir: &Path) {
    let mut other = config.clone();
    other.lights = vec![Vec3::new(0.1, 0.5, 0.1), Vec3::new(-0.6, 0.7, 0.6), Vec3::new(0.4, 0.3, 0.5)];
    run(&other, &dir.join("b"), &Quiet).unwrap();
    for file in ["samples.csv", "model.rrf"] {
        let (a, b) =
            (std::fs::read(dir.join("a").join(file)).unwrap(), std::fs::read(dir.join("b").join(file)).unwrap());
        assert!(a == b, "{file} depends on the held-out lights");
    }
}
