//! Seeded random samples shared by the integration tests.

use rrf_core::Layout;
use rrf_core::data::{Dataset, Sample};
use rrf_core::glam::Vec3;

/// Uniform numbers from a seeded `rand` generator.
pub struct Gen(rand::rngs::StdRng);

impl Gen {
    pub fn new(seed: u64) -> Self {
        Gen(rand::SeedableRng::seed_from_u64(seed))
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        rand::RngExt::random(&mut self.0)
    }
    /// Uniform in [-1, 1).
    pub fn sym(&mut self) -> f32 {
        2.0 * self.unit() - 1.0
    }
    pub fn v3(&mut self) -> Vec3 {
        Vec3::new(self.sym(), self.sym(), self.sym())
    }
    /// A sample of `object` with every input uniform (three material
    /// parameters in [0, 1)) and zero radiance.
    pub fn sample(&mut self, object: u32) -> Sample {
        Sample {
            object,
            x_p: self.v3(),
            v: self.v3(),
            l: self.v3(),
            n: self.v3(),
            a: vec![self.unit(), self.unit(), self.unit()],
            rgb: Vec3::ZERO,
            var: None,
        }
    }
}

/// `n` random samples of object 0 (three material parameters), seeded by
/// `seed`, with radiance `rgb` of the sample.
pub fn random_dataset(n: usize, seed: u64, rgb: impl Fn(&Sample) -> Vec3) -> Dataset {
    let mut g = Gen::new(seed);
    let mut d = Dataset::new(Layout::new(3).unwrap(), false);
    for _ in 0..n {
        let mut s = g.sample(0);
        s.rgb = rgb(&s);
        d.push(&s).unwrap();
    }
    d
}
