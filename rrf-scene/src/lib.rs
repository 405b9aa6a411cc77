//! Scenes, BRDFs, ray casting, an indirect-only path tracer and reference
//! renders for radiance regression functions.
//!
//! This crate is the project's reference data source and reference
//! renderer (DESIGN §2):
//! - scene files ([`SceneFile::load`]: JSON + OBJ/MTL, DESIGN §4, or a
//!   Mitsuba 3 XML subset, [`mitsuba`]), point
//!   lights ([`rrf_core::PointLight`]), materials ([`Bsdf`]: [`Lambert`],
//!   [`BurleyGgx`]; one- or two-sided, [`Material`]) and image textures of
//!   their albedo ([`Texture`]: PNG, JPEG, EXR), looked up at each point
//!   ([`Scene::bsdf_at`], [`Scene::params_at`]) in extraction and renders;
//! - ray casting with a SAH [`Bvh`] and the watertight ray–triangle test;
//! - cameras ([`PinholeCamera`], DESIGN §3, and [`SphericalCamera`]);
//! - direct shading ([`direct_light`]), the term a renderer adds to an RRF's
//!   indirect prediction, and the G-buffer ([`GBuffer`]) of the points seen
//!   through the pixel centres, with its direct term and its RRF inputs
//!   ([`GBuffer::inputs`]);
//! - the path tracer ([`PathTracer`]) in [`Mode::Full`], [`Mode::Direct`] and
//!   [`Mode::Indirect`], optionally with light connections combined by
//!   multiple importance sampling ([`PathTracer::with_light_connections`],
//!   the extraction's default: less variance where lights are close to
//!   surfaces), and parallel, seed-reproducible rendering ([`render`]);
//! - images ([`Image`]: `.pfm`, `.exr`, sRGB `.png`) and their relative L2
//!   error ([`relative_l2`]);
//! - extraction of training samples (the seed's §2.1, [`extract_scene`]):
//!   camera/light configurations from a Latin hypercube over the scene's
//!   regions ([`lhs_configurations`], `rrf-sampling`), positions inside
//!   closed geometry detected and replaced ([`replace_inside`]), directions
//!   around each camera from a selectable uniform sphere sampler
//!   ([`SphereMethod`]: Marsaglia, Cook, Muller), and the indirect radiance
//!   of a unit-intensity light at each visible point ([`extract`]) into an
//!   [`rrf_core::data::Dataset`] with object ids.
//!
//! ```
//! use rrf_scene::{Mode, RenderSettings, SceneFile, render};
//!
//! let file = SceneFile::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.json"))?;
//! let camera = file.camera.with_size(8, 8)?;
//! let settings = RenderSettings { spp: 4, mode: Mode::Indirect, ..Default::default() };
//! let image = render(&file.scene, &camera, &settings, &|_| {})?;
//! assert!(image.pixels().iter().all(|p| p.is_finite() && p.min_element() >= 0.0));
//!
//! // Training samples: 4 configurations x 16 directions x 8 paths.
//! let settings = rrf_scene::ExtractSettings { dirs: 16, spp: 8, ..Default::default() };
//! let (samples, report) = rrf_scene::extract_scene(&file, 4, rrf_scene::SphereMethod::Marsaglia, &settings, &|_| {})?;
//! assert_eq!(samples.len() + report.misses, 64);
//! # Ok::<(), rrf_scene::SceneError>(())
//! ```
//!
//! # Conventions
//! DESIGN §3: right-handed, `v` from the surface toward the viewer, the
//! shading normal `n` on the viewer's side (decided by the shading normal
//! itself, as Mitsuba 3 does, [`SurfacePoint`]), point lights of radiant
//! intensity `I` (irradiance `I cos θ / d²`), Lambert BRDF `albedo / π`.
//! Materials are two-sided unless a Mitsuba file says otherwise. Path depth
//! counts segments as Mitsuba 3 does.
//!
//! # Validation
//! - Analytic (`tests/analytic.rs`): a point-light white furnace (closed
//!   box of albedo 1: every bounce order carries the light's whole power,
//!   `∫ L_ind dA = (D − 2)·4I` for `max_depth = D`); a point light in a
//!   closed Lambertian sphere (uniform indirect radiance
//!   `Σ_k ρ^k I / (π R²)`, with and without Russian roulette); exact direct
//!   light. `tests/render.rs`: `Full = Direct + Indirect` path by path and,
//!   with independent paths, within noise; identical images on 1 and 2
//!   threads.
//! - BRDFs (`tests/bsdf.rs`): reciprocity, directional albedo ≤ 1, χ² tests
//!   of every importance sampler against its pdf.
//! - Against Mitsuba 3 (`tools/compare_mitsuba.py`, the Cornell box of
//!   `scenes/cornell`): the indirect images agree within their noise,
//!   1.2 % relative L2 at 16384 spp (`docs/experiments.md` has the
//!   numbers and the speed comparison); `tools/compare_mitsuba_xml.py`
//!   does the same from one Mitsuba XML file (the breakfast room, the
//!   textured Cornell box) and `tools/check_bitmap_mitsuba.py` checks the
//!   texture lookups. Textures and one-sided materials: `tests/textures.rs`.
//!
//! # Cargo features
//! None. Rendering and extraction are parallel with rayon; results depend
//! only on the seed, never on the number of threads.

mod bsdf;
mod bvh;
mod camera;
mod direct;
mod error;
mod estimate;
mod extract;
mod frame;
mod gbuffer;
mod image;
mod integrator;
mod load;
mod mesh;
pub mod microfacet;
pub mod mitsuba;
mod obj;
mod pixels;
mod ply;
mod ray;
mod render;
pub mod rng;
mod scene;
mod scene_file;
mod targeted;
mod texture;
pub mod warp;

pub use bsdf::{BURLEY_GGX_PARAMS, Bsdf, BsdfSample, BurleyGgx, LAMBERT_PARAMS, Lambert, MIN_ROUGHNESS};
pub use bvh::{Bounds, Bvh, Hit};
pub use camera::{PinholeCamera, SphericalCamera};
pub use direct::direct_light;
pub use error::{Result, SceneError};
pub use extract::{
    ConfigDesign, Configuration, ExtractReport, ExtractSettings, InsideTest, SphereMethod, designed_configurations,
    extract, extract_scene, is_inside, lhs_configurations, replace_inside,
};
pub use frame::Frame;
pub use gbuffer::{GBuffer, PixelInputs};
pub use image::{Image, MAX_IMAGE_PIXELS, relative_l2, srgb_encode};
pub use integrator::{Mode, PathTracer};
pub use mesh::{RAY_EPSILON, SurfacePoint, Triangle};
pub use obj::{MtlMaterial, ObjMesh, load_obj};
pub use pixels::{PixelReport, PixelSettings, extract_pixels, lhs_light_positions};
pub use ply::load_ply;
pub use ray::{Ray, ShearedRay, TriangleHit};
pub use render::{PixelFilter, RenderSettings, edge_pixels, render};
pub use scene::{Material, Scene};
pub use scene_file::{ReconstructionFilter, Substitution};
pub use scene_file::{Region, SceneFile};
pub use targeted::{TargetedReport, extract_where};
pub use texture::{Texture, TextureFilter, WrapMode, srgb_to_linear};
