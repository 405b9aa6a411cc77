//! Whether a dataset's view directions all come from one eye: samples
//! rendered per pixel through one fixed camera (a user's own renderer, the
//! per-pixel extraction), for which the view direction is a function of the
//! position.

use nalgebra::{Matrix3, Vector3};
use rrf_core::Layout;
use rrf_core::data::Dataset;
use rrf_core::glam::Vec3;

/// The largest distance, relative to the positions' extent, at which a
/// sample's view ray may pass the eye: f32 rounding of rays and hit points
/// stays near 1e-6, one sample from another camera is far above.
const RAY_TOLERANCE: f64 = 1e-4;
/// The most a view direction's length may differ from 1.
const UNIT_TOLERANCE: f64 = 1e-3;
/// The least spread of the view directions (smallest eigenvalue of the mean
/// of `I − v vᵀ`; a 1°-wide bundle has about 1e-4): below, the eye's distance
/// along the rays is not determined.
const MIN_SPREAD: f64 = 1e-5;

/// The point every sample's view ray `x_p + t·v` (`t > 0`) passes through,
/// where there is one: the least-squares point of the rays, accepted when
/// every ray passes within `1e-4` of the positions' extent of it, ahead of
/// its surface point, with unit `v`. `None` for fewer than 3 samples, for
/// parallel rays and for directions drawn at random (the main job's).
///
/// A model trained on such samples may read the direction toward this eye
/// in place of `v` ([`rrf_core::Rrf::with_view_anchor`]): the same values on
/// its training samples, and from any other camera still a function of the
/// position alone, where a network that reads `v` would be fed directions it
/// never saw.
#[must_use]
pub fn common_eye(dataset: &Dataset) -> Option<Vec3> {
    let n = dataset.len();
    if n < 3 {
        return None;
    }
    let column = |k: usize| dataset.input(k).unwrap_or(&[]);
    let (p, v) = ([0, 1, 2].map(|a| column(Layout::POSITION + a)), [0, 1, 2].map(|a| column(Layout::VIEW + a)));
    let at = |c: &[&[f32]; 3], i: usize| Vector3::new(f64::from(c[0][i]), f64::from(c[1][i]), f64::from(c[2][i]));
    let (mut a, mut b) = (Matrix3::<f64>::zeros(), Vector3::<f64>::zeros());
    let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
    for i in 0..n {
        let (x, d) = (at(&p, i), at(&v, i));
        if (d.norm() - 1.0).abs() > UNIT_TOLERANCE {
            return None;
        }
        let d = d.normalize();
        let project = Matrix3::identity() - d * d.transpose();
        a += project;
        b += project * x;
        lo = lo.inf(&x);
        hi = hi.sup(&x);
    }
    let eigen = (a / n as f64).symmetric_eigenvalues();
    if eigen.min() < MIN_SPREAD {
        return None;
    }
    let eye = a.lu().solve(&b)?;
    let tolerance = RAY_TOLERANCE * (hi - lo).norm().max(f64::MIN_POSITIVE);
    for i in 0..n {
        let (x, d) = (at(&p, i), at(&v, i).normalize());
        let to_eye = eye - x;
        if to_eye.dot(&d) <= 0.0 || (to_eye - d * to_eye.dot(&d)).norm() > tolerance {
            return None;
        }
    }
    let eye = Vec3::new(eye.x as f32, eye.y as f32, eye.z as f32);
    eye.is_finite().then_some(eye)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rrf_core::data::Sample;

    /// Samples on the plane `y = 0` seen from `eye`, or with directions `dir(i)`.
    fn samples(n: usize, view: impl Fn(Vec3, usize) -> Vec3) -> Dataset {
        let mut data = Dataset::new(Layout::new(1).unwrap(), false);
        for i in 0..n {
            let x_p = Vec3::new((i % 17) as f32 * 0.1 - 0.8, 0.0, (i / 17) as f32 * 0.1 - 0.8);
            let s = Sample {
                object: 0,
                x_p,
                v: view(x_p, i),
                l: Vec3::Y,
                n: Vec3::Y,
                a: vec![0.5],
                rgb: Vec3::splat(0.1),
                var: None,
            };
            data.push(&s).unwrap();
        }
        data
    }

    #[test]
    fn one_camera_is_found_and_others_are_not() {
        let eye = Vec3::new(0.3, 2.5, 3.9);
        let found = common_eye(&samples(289, |x, _| (eye - x).normalize())).unwrap();
        assert!((found - eye).length() < 1e-4, "{found}");
        // Directions at random (the main job's), two cameras, the eye behind the surface, too few rows.
        let random = |_: Vec3, i: usize| {
            let t = i as f32 * 2.399;
            Vec3::new(t.cos() * 0.6, 0.5 + 0.3 * (t * 0.7).sin(), t.sin() * 0.6).normalize()
        };
        assert_eq!(common_eye(&samples(289, random)), None);
        let other = Vec3::new(-1.0, 2.0, 3.0);
        assert_eq!(common_eye(&samples(289, |x, i| (if i % 2 == 0 { eye } else { other } - x).normalize())), None);
        assert_eq!(common_eye(&samples(289, |x, _| (x - eye).normalize())), None);
        assert_eq!(common_eye(&samples(2, |x, _| (eye - x).normalize())), None);
        // One ray off by 1 % of the extent, unnormalised or parallel directions.
        let off = |x: Vec3, i: usize| (eye + if i == 100 { Vec3::X * 0.02 } else { Vec3::ZERO } - x).normalize();
        assert_eq!(common_eye(&samples(289, off)), None);
        assert_eq!(common_eye(&samples(289, |x, _| (eye - x).normalize() * 2.0)), None);
        assert_eq!(common_eye(&samples(289, |_, _| Vec3::Y)), None);
    }

    #[test]
    fn auto_anchors_diffuse_samples_of_one_eye_and_leaves_others_out() {
        use crate::{TrainConfig, ViewInput};
        use rrf_core::model::MaterialParam;
        let eye = Vec3::new(0.3, 2.5, 3.9);
        let diffuse =
            |d: Dataset| d.with_material_params(vec![MaterialParam::new("albedo", "diffuse albedo")]).unwrap();
        let one = diffuse(samples(289, |x, _| (eye - x).normalize()));
        let random = diffuse(samples(289, |_, i| Vec3::new((i as f32).cos(), 1.0, (i as f32 * 0.7).sin()).normalize()));
        let mut config = TrainConfig::default();
        assert!(config.view_anchor(&one).is_some() && !config.ignores_view(&one));
        assert!(config.view_anchor(&random).is_none() && config.ignores_view(&random));
        for view in [ViewInput::Keep, ViewInput::Ignore] {
            config.view = view;
            assert_eq!(config.view_anchor(&one), None);
            assert_eq!(config.ignores_view(&one), view == ViewInput::Ignore);
        }
    }
}
