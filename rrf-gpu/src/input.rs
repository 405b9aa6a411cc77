//! What the compute shader reads per invocation, and the shader's entry
//! points.

use glam::Vec3;
use rrf_core::{Layout, data::Dataset};

/// Words before the material parameters in a pixel record:
/// `x_p.xyz, object, v.xyz, n.xyz`.
pub(crate) const PIXEL_HEAD: usize = 10;
/// Words before the material parameters in a sample record:
/// `x_p.xyz, object, v.xyz, l.xyz, n.xyz`.
pub(crate) const SAMPLE_HEAD: usize = 13;
/// The object word of a pixel that sees no geometry.
pub const NO_GEOMETRY: u32 = u32::MAX;
/// Invocations per workgroup.
pub(crate) const WORKGROUP: u32 = 64;

/// The entry points, appended to the model's generated library
/// (`rrf_core::wgsl::WgslModel::source`). One invocation per record; the number
/// of records is the length of the bound output range, so a frame can be
/// dispatched in chunks that each bind a range of the buffers.
pub(crate) const ENTRY_POINTS: &str = r"
// ---------------------------------------------------------------------------
// rrf::gpu entry points: one invocation per record of rrf_input.
//   pixel record (rrf_eval_pixels):   x_p.xyz, object, v.xyz, n.xyz, a[RRF_N_P]
//   sample record (rrf_eval_samples): x_p.xyz, object, v.xyz, l.xyz, n.xyz, a[RRF_N_P]
// f32 as bits; object 0xffffffff marks a pixel without geometry.
// ---------------------------------------------------------------------------
const RRF_PIXEL_WORDS: u32 = 10u + RRF_N_P;
const RRF_SAMPLE_WORDS: u32 = 13u + RRF_N_P;
const RRF_NO_GEOMETRY: u32 = 0xffffffffu;
const RRF_WORKGROUP: u32 = 64u;

@group(0) @binding(2) var<storage, read> rrf_input: array<u32>;
@group(0) @binding(3) var<storage, read_write> rrf_output: array<vec4<f32>>;

fn rrf_input_vec3(at: u32) -> vec3<f32> {
    return vec3<f32>(bitcast<f32>(rrf_input[at]), bitcast<f32>(rrf_input[at + 1u]), bitcast<f32>(rrf_input[at + 2u]));
}

fn rrf_input_params(at: u32) -> array<f32, RRF_N_A> {
    var a: array<f32, RRF_N_A>;
    for (var k = 0u; k < RRF_N_P; k++) {
        a[k] = bitcast<f32>(rrf_input[at + k]);
    }
    return a;
}

// Workgroups may be laid out in two dimensions when there are more than a
// dimension allows.
fn rrf_record(id: vec3<u32>, groups: vec3<u32>) -> u32 {
    return id.x + id.y * groups.x * RRF_WORKGROUP;
}

@compute @workgroup_size(RRF_WORKGROUP)
fn rrf_eval_pixels(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = rrf_record(id, groups);
    if (i >= arrayLength(&rrf_output)) {
        return;
    }
    let at = i * RRF_PIXEL_WORDS;
    let object = rrf_input[at + 3u];
    var rgb = vec3<f32>(0.0);
    if (object != RRF_NO_GEOMETRY) {
        let a = rrf_input_params(at + 10u);
        rgb = rrf_eval_lights(object, rrf_input_vec3(at), rrf_input_vec3(at + 4u), rrf_input_vec3(at + 7u), a);
    }
    rrf_output[i] = vec4<f32>(rgb, 0.0);
}

@compute @workgroup_size(RRF_WORKGROUP)
fn rrf_eval_samples(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = rrf_record(id, groups);
    if (i >= arrayLength(&rrf_output)) {
        return;
    }
    let at = i * RRF_SAMPLE_WORDS;
    let a = rrf_input_params(at + 13u);
    let rgb = rrf_eval(rrf_input[at + 3u], rrf_input_vec3(at), rrf_input_vec3(at + 4u), rrf_input_vec3(at + 7u),
                       rrf_input_vec3(at + 10u), a);
    rrf_output[i] = vec4<f32>(rgb, 0.0);
}
";

/// Which entry point a [`GpuInput`] feeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// G-buffer pixels, evaluated under the dispatch's lights.
    Pixels,
    /// Samples with their own light position, one unit light each.
    Samples,
}

impl Kind {
    pub(crate) fn entry_point(self) -> &'static str {
        match self {
            Kind::Pixels => "rrf_eval_pixels",
            Kind::Samples => "rrf_eval_samples",
        }
    }
}

/// Points to evaluate on the GPU, packed as the shader reads them.
///
/// Either G-buffer pixels ([`GpuInput::pixels`], [`GpuInput::push_pixel`]:
/// `x_p`, `v`, `n`, `a` and the object id, evaluated under the lights of
/// [`crate::GpuRrf::dispatch`]) or samples with their own light
/// position ([`GpuInput::samples`], [`GpuInput::push_sample`],
/// [`GpuInput::from_dataset`]: one unit-intensity light each). A record of
/// the other kind is not appended, and the input is then refused by
/// [`crate::GpuRrf::upload`] ([`crate::GpuError::WrongRecord`]).
#[derive(Debug, Clone, PartialEq)]
pub struct GpuInput {
    pub(crate) words: Vec<u32>,
    pub(crate) n_p: usize,
    pub(crate) kind: Kind,
    /// Records of the other kind pushed (and dropped).
    pub(crate) wrong: usize,
}

impl GpuInput {
    /// No pixels yet, for a model with `n_p` material parameters.
    #[must_use]
    pub fn pixels(n_p: usize) -> Self {
        Self { words: Vec::new(), n_p, kind: Kind::Pixels, wrong: 0 }
    }

    /// Appends a pixel: its object id (`None` where it sees no geometry),
    /// position, unit direction toward the viewer, shading normal and
    /// material parameters (missing ones read as 0, extra ones are ignored,
    /// as in `Rrf::eval`).
    pub fn push_pixel(&mut self, object: Option<u32>, x_p: Vec3, v: Vec3, n: Vec3, a: &[f32]) {
        if self.kind != Kind::Pixels {
            self.wrong += 1;
            return;
        }
        let object = object.unwrap_or(NO_GEOMETRY);
        self.words.extend(x_p.to_array().map(f32::to_bits));
        self.words.push(object);
        self.words.extend(v.to_array().into_iter().chain(n.to_array()).map(f32::to_bits));
        self.push_params(a);
    }

    /// Makes room for `records` more records.
    pub fn reserve(&mut self, records: usize) {
        self.words.reserve(records.saturating_mul(self.stride()));
    }

    fn push_params(&mut self, a: &[f32]) {
        self.words.extend((0..self.n_p).map(|k| a.get(k).copied().unwrap_or(0.0).to_bits()));
    }

    /// No samples yet, for a model with `n_p` material parameters.
    #[must_use]
    pub fn samples(n_p: usize) -> Self {
        Self { words: Vec::new(), n_p, kind: Kind::Samples, wrong: 0 }
    }

    /// Appends a sample: `SceneRrf::eval(object, x_p, v, l, n, a)` for one
    /// unit-intensity light at `l` (missing parameters read as 0).
    pub fn push_sample(&mut self, object: u32, x_p: Vec3, v: Vec3, l: Vec3, n: Vec3, a: &[f32]) {
        if self.kind != Kind::Samples {
            self.wrong += 1;
            return;
        }
        self.words.extend(x_p.to_array().map(f32::to_bits));
        self.words.push(object);
        self.words.extend([v, l, n].iter().flat_map(|u| u.to_array()).map(f32::to_bits));
        self.push_params(a);
    }

    /// The samples of a dataset (their targets are not read); samples
    /// without an object column belong to object 0.
    #[must_use]
    pub fn from_dataset(data: &Dataset) -> Self {
        let n_p = data.layout().n_p();
        let columns = data.input_columns();
        let mut input = Self::samples(n_p);
        input.words.reserve(data.len() * (SAMPLE_HEAD + n_p));
        let mut a = vec![0.0; n_p];
        (0..data.len()).for_each(|i| {
            let v3 = |k: usize| Vec3::new(columns[k][i], columns[k + 1][i], columns[k + 2][i]);
            for (k, x) in a.iter_mut().enumerate() {
                *x = columns[Layout::PARAMS + k][i];
            }
            let (x_p, v, l, n) = (v3(Layout::POSITION), v3(Layout::VIEW), v3(Layout::LIGHT), v3(Layout::NORMAL));
            input.push_sample(data.object(i), x_p, v, l, n, &a);
        });
        input
    }

    /// Words per record.
    pub(crate) fn stride(&self) -> usize {
        self.n_p
            + match self.kind {
                Kind::Pixels => PIXEL_HEAD,
                Kind::Samples => SAMPLE_HEAD,
            }
    }

    /// Number of records.
    #[must_use]
    pub fn len(&self) -> usize {
        self.words.len() / self.stride()
    }

    /// Whether there are no records.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.words.is_empty()
    }

    /// Number of material parameters per record.
    #[must_use]
    pub fn n_p(&self) -> usize {
        self.n_p
    }

    pub(crate) fn bytes(&self) -> Vec<u8> {
        self.words.iter().flat_map(|w| w.to_le_bytes()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rrf_core::data::Sample;

    #[test]
    fn records_are_laid_out_as_the_shader_reads_them() {
        let mut p = GpuInput::pixels(2);
        p.push_pixel(Some(5), Vec3::new(1.0, 2.0, 3.0), Vec3::X, Vec3::Y, &[0.5]);
        p.push_pixel(None, Vec3::ZERO, Vec3::Z, Vec3::ZERO, &[1.0, 2.0, 3.0]);
        assert_eq!((p.len(), p.stride()), (2, 12));
        let f = |x: f32| x.to_bits();
        assert_eq!(p.words[..12], [f(1.0), f(2.0), f(3.0), 5, f(1.0), 0, 0, 0, f(1.0), 0, f(0.5), 0]);
        assert_eq!(p.words[15], NO_GEOMETRY);
        assert_eq!(p.words[22..24], [f(1.0), f(2.0)]);

        let mut d = Dataset::new(Layout::new(1).unwrap(), true);
        let s = Sample {
            object: 4,
            x_p: Vec3::new(1.0, 2.0, 3.0),
            v: Vec3::splat(4.0),
            l: Vec3::splat(5.0),
            n: Vec3::splat(6.0),
            a: vec![7.0],
            rgb: Vec3::ZERO,
            var: None,
        };
        d.push(&s).unwrap();
        let q = GpuInput::from_dataset(&d);
        assert_eq!((q.len(), q.stride()), (1, 14));
        let expected: Vec<u32> = [1.0, 2.0, 3.0].map(f).into_iter().chain([4]).chain([4.0f32; 3].map(f)).collect();
        assert_eq!(q.words[..7], expected[..]);
        assert_eq!(q.words[7..], [5.0, 5.0, 5.0, 6.0, 6.0, 6.0, 7.0].map(f));
    }

    #[test]
    fn records_of_the_other_kind_are_not_appended_but_counted() {
        let mut p = GpuInput::pixels(1);
        p.push_pixel(Some(1), Vec3::X, Vec3::Y, Vec3::Z, &[0.5]);
        p.push_sample(1, Vec3::X, Vec3::Y, Vec3::Y, Vec3::Z, &[0.5]);
        assert_eq!((p.len(), p.wrong), (1, 1));
        let mut q = GpuInput::samples(1);
        q.push_pixel(None, Vec3::X, Vec3::Y, Vec3::Z, &[]);
        assert_eq!((q.len(), q.wrong, q.is_empty()), (0, 1, true));
    }
}
