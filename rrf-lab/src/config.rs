//! The main job's sizes and its presets.

use std::path::PathBuf;

use glam::Vec3;
use rrf::TrainConfig;
use rrf::rrf_scene::ConfigDesign;

/// Sizes of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoConfig {
    /// The preset's name, for the report.
    pub name: String,
    /// The scene file.
    pub scene: PathBuf,
    /// Camera/light configurations of the training design.
    pub configs: usize,
    /// Directions (samples) per configuration.
    pub dirs: usize,
    /// Paths per training sample.
    pub extract_spp: u32,
    /// Whether extraction's path tracer uses light connections
    /// ([`rrf::rrf_scene::PathTracer::with_light_connections`]); the
    /// references and the error-against-time curve's first tracer never do.
    pub light_connections: bool,
    /// Partitioned training ([`TrainConfig::default`] is the default
    /// preset's). Its `build.seed` is replaced by [`Self::seed`].
    pub train: TrainConfig,
    /// Image width and height of the held-out renders.
    pub size: (u32, u32),
    /// Paths per pixel of each reference (two independent halves, whose
    /// difference estimates the reference's own noise).
    pub reference_spp: u32,
    /// The largest sample count of the error-against-time curve.
    pub curve_max_spp: u32,
    /// Held-out light positions (at least 3).
    pub lights: Vec<Vec3>,
    /// Radiant intensity of each light.
    pub intensity: Vec3,
    /// Seed of everything.
    pub seed: u64,
    /// How the configurations are placed (plain Latin hypercube by default).
    pub design: ConfigDesign,
    /// A second extraction pass where a first model's errors are; `None`:
    /// one pass.
    pub refine: Option<Refine>,
    /// A minimum of samples per object, topped up after extraction
    /// ([`ObjectMinimum`]); `None`: none.
    pub object_minimum: Option<ObjectMinimum>,
    /// Whether the held-out indirect references may be read from the
    /// scene's `references/` directory (rendered beforehand at more paths
    /// by `cargo run --release -p rrf-lab --example references`) when it
    /// holds the same renders with at least [`Self::reference_spp`] paths;
    /// otherwise, and for any other scene or configuration, they are
    /// rendered.
    pub stored_references: bool,
}

/// Samples per object at least: after extraction, every object with fewer
/// than `samples` samples gets more at its own visible points
/// ([`rrf::rrf_scene::extract_where`] with a quota per object,
/// configurations drawn uniformly from the scene's regions with a seed of
/// their own, at most `max_configurations` of them). Small objects that a
/// uniform sphere of directions barely sees then get a network instead of
/// their targets' mean (`docs/experiments.md`, "A minimum of samples per
/// object"). It reads the training samples' counts only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObjectMinimum {
    /// Samples each object should have.
    pub samples: usize,
    /// Configurations the top-up may draw (each casts `dirs` rays).
    pub max_configurations: usize,
}

/// Samples where the error is ([`crate::refine_targets`]): `configs` is
/// split into a first pass of `1 − fraction` of them, a pilot model
/// ([`crate::pilot_config`]) is trained on it, and a second pass adds
/// `fraction` × the samples a one-pass run would have, shared among the
/// pilot's leaves by their validation errors. Training then fits the
/// samples of both passes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refine {
    /// The second pass's share of the samples (in `(0, 1)`).
    pub fraction: f64,
    /// Levenberg-Marquardt iterations per fit of the pilot.
    pub pilot_iterations: usize,
    /// Leaves get samples in proportion to samples × error^`power`.
    pub power: f64,
}

/// Held-out light positions: none lies on the Latin hypercube of the
/// training design (a continuous draw hits a given point with probability
/// zero); they sit near the ceiling, beside the tall block and low between
/// the blocks, all outside the geometry ([`crate::run`] checks).
fn held_out_lights() -> Vec<Vec3> {
    vec![Vec3::new(0.3, 0.6, -0.2), Vec3::new(-0.5, 0.0, 0.4), Vec3::new(0.5, -0.55, -0.45)]
}

impl DemoConfig {
    /// The default preset: about 4 minutes on two cores.
    #[must_use]
    pub fn default_preset(scene: impl Into<PathBuf>) -> Self {
        Self {
            name: "default".into(),
            scene: scene.into(),
            configs: 8192,
            dirs: 24,
            // 768 paths per sample was no robust gain for 70 s more.
            extract_spp: 384,
            light_connections: true,
            // Every choice of rrf-train's defaults was measured against its
            // alternatives here (`docs/experiments.md`, "The default preset").
            train: TrainConfig::default(),
            size: (64, 64),
            reference_spp: 4096,
            curve_max_spp: 1024,
            lights: held_out_lights(),
            intensity: Vec3::splat(10.0),
            seed: 1,
            design: ConfigDesign::Plain,
            refine: None,
            object_minimum: None,
            stored_references: true,
        }
    }

    /// Better numbers, in about 18 minutes on two cores (its held-out
    /// references are stored, `references/quality/`): twice the
    /// configurations at 2048 paths per sample, deeper trees, 96×96
    /// references of 16 384 paths; leaves as the default's (two networks
    /// averaged, 6 samples per weight).
    #[must_use]
    pub fn quality(scene: impl Into<PathBuf>) -> Self {
        let mut c = Self::default_preset(scene);
        c.name = "quality".into();
        c.configs = 16384;
        c.extract_spp = 2048;
        c.train.build.max_depth = 8;
        c.size = (96, 96);
        c.reference_spp = 16384;
        c.curve_max_spp = 4096;
        c
    }

    /// The breakfast room (`scenes/breakfast-room/scene.xml`, 53 objects,
    /// 269 538 triangles): 16384 configurations × 32 directions × 128 paths
    /// (4096 in the first run, `docs/experiments.md`), 160×120 renders
    /// through the file's camera, references of 1024 paths, three held-out
    /// lights of intensity 50 above and around the table (none in the
    /// design: a continuous draw hits a point with probability zero), and
    /// at least 3000 samples per object where 2 M configurations find them
    /// ([`ObjectMinimum`]: its small objects are barely seen otherwise).
    #[must_use]
    pub fn room(scene: impl Into<PathBuf>) -> Self {
        let mut c = Self::default_preset(scene);
        c.name = "room".into();
        c.configs = 16384;
        c.dirs = 32;
        c.extract_spp = 128;
        c.size = (160, 120);
        c.reference_spp = 1024;
        c.curve_max_spp = 256;
        c.lights = vec![Vec3::new(1.0, 3.5, 2.0), Vec3::new(-2.5, 4.5, 0.0), Vec3::new(2.0, 2.0, 4.5)];
        c.intensity = Vec3::splat(50.0);
        c.object_minimum = Some(ObjectMinimum { samples: 3000, max_configurations: 2_000_000 });
        c
    }

    /// A run of a few seconds, for the integration test.
    #[must_use]
    pub fn tiny(scene: impl Into<PathBuf>) -> Self {
        let mut c = Self::default_preset(scene);
        c.name = "tiny".into();
        c.configs = 512;
        c.dirs = 8;
        c.extract_spp = 32;
        let solver = c.train.leaf.solver().clone().with_max_iterations(30);
        c.train.leaf = c.train.leaf.clone().with_hidden(&[8]).with_solver(solver);
        c.train.build.min_samples = Some(400);
        c.train.build.max_depth = 2;
        c.size = (24, 24);
        c.reference_spp = 256;
        c.curve_max_spp = 128;
        c
    }

    /// The configuration `name` (`default`, `quality`, `tiny` or `room`), `None`
    /// for another name.
    #[must_use]
    pub fn preset(name: &str, scene: impl Into<PathBuf>) -> Option<Self> {
        match name {
            "default" => Some(Self::default_preset(scene)),
            "quality" => Some(Self::quality(scene)),
            "tiny" => Some(Self::tiny(scene)),
            "room" => Some(Self::room(scene)),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_differ_where_they_say() {
        let d = DemoConfig::default_preset("s.json");
        assert_eq!(d.train.build.split_dims, vec![0, 1, 2, 6, 7, 8, 9, 10, 11]);
        assert_eq!((d.train.leaf.ensemble(), d.train.samples_per_weight, d.train.build.max_depth), (2, 6, 6));
        let q = DemoConfig::quality("s.json");
        assert_eq!((q.train.build.max_depth, q.train.leaf.hidden()), (8, &[20, 10][..]));
        let t = DemoConfig::tiny("s.json");
        assert_eq!((t.train.leaf.hidden(), t.train.build.min_samples), (&[8][..], Some(400)));
        assert_eq!(t.train.leaf.solver().max_iterations(), 30);
        assert_eq!(DemoConfig::preset("quality", "s.json"), Some(q));
        assert!(DemoConfig::preset("fast", "s.json").is_none());
        let r = DemoConfig::preset("room", "scene.xml").unwrap();
        assert_eq!((r.size, r.lights.len(), r.intensity), ((160, 120), 3, Vec3::splat(50.0)));
    }
}
