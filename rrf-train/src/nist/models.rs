//! The 27 NIST StRD nonlinear regression models with analytic gradients.
//!
//! Definitions from the NIST Statistical Reference Datasets, nonlinear
//! regression (<https://www.itl.nist.gov/div898/strd/nls/nls_main.shtml>);
//! the list and formulas are in `tests/data/nist/MODELS.md`.

use std::f64::consts::PI;

/// One of the 27 NIST StRD nonlinear regression models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)] // each variant is the NIST data set of the same name
pub enum NistModel {
    Bennett5,
    BoxBOD,
    Chwirut1,
    Chwirut2,
    DanWood,
    Enso,
    Eckerle4,
    Gauss1,
    Gauss2,
    Gauss3,
    Hahn1,
    Kirby2,
    Lanczos1,
    Lanczos2,
    Lanczos3,
    Mgh09,
    Mgh10,
    Mgh17,
    Misra1a,
    Misra1b,
    Misra1c,
    Misra1d,
    Nelson,
    Rat42,
    Rat43,
    Roszman1,
    Thurber,
}

impl NistModel {
    /// All 27 models.
    pub const ALL: [NistModel; 27] = [
        NistModel::Bennett5,
        NistModel::BoxBOD,
        NistModel::Chwirut1,
        NistModel::Chwirut2,
        NistModel::DanWood,
        NistModel::Enso,
        NistModel::Eckerle4,
        NistModel::Gauss1,
        NistModel::Gauss2,
        NistModel::Gauss3,
        NistModel::Hahn1,
        NistModel::Kirby2,
        NistModel::Lanczos1,
        NistModel::Lanczos2,
        NistModel::Lanczos3,
        NistModel::Mgh09,
        NistModel::Mgh10,
        NistModel::Mgh17,
        NistModel::Misra1a,
        NistModel::Misra1b,
        NistModel::Misra1c,
        NistModel::Misra1d,
        NistModel::Nelson,
        NistModel::Rat42,
        NistModel::Rat43,
        NistModel::Roszman1,
        NistModel::Thurber,
    ];

    /// The data set's name as NIST spells it (`"MGH09"`, `"ENSO"`).
    #[must_use]
    pub fn name(self) -> &'static str {
        use NistModel::*;
        match self {
            Bennett5 => "Bennett5",
            BoxBOD => "BoxBOD",
            Chwirut1 => "Chwirut1",
            Chwirut2 => "Chwirut2",
            DanWood => "DanWood",
            Enso => "ENSO",
            Eckerle4 => "Eckerle4",
            Gauss1 => "Gauss1",
            Gauss2 => "Gauss2",
            Gauss3 => "Gauss3",
            Hahn1 => "Hahn1",
            Kirby2 => "Kirby2",
            Lanczos1 => "Lanczos1",
            Lanczos2 => "Lanczos2",
            Lanczos3 => "Lanczos3",
            Mgh09 => "MGH09",
            Mgh10 => "MGH10",
            Mgh17 => "MGH17",
            Misra1a => "Misra1a",
            Misra1b => "Misra1b",
            Misra1c => "Misra1c",
            Misra1d => "Misra1d",
            Nelson => "Nelson",
            Rat42 => "Rat42",
            Rat43 => "Rat43",
            Roszman1 => "Roszman1",
            Thurber => "Thurber",
        }
    }

    /// The model of a data set name (case-insensitive).
    #[must_use]
    pub fn from_name(name: &str) -> Option<NistModel> {
        Self::ALL.into_iter().find(|m| m.name().eq_ignore_ascii_case(name))
    }

    /// Number of parameters.
    #[must_use]
    pub fn parameter_count(self) -> usize {
        use NistModel::*;
        match self {
            BoxBOD | DanWood | Misra1a | Misra1b | Misra1c | Misra1d => 2,
            Bennett5 | Chwirut1 | Chwirut2 | Eckerle4 | Mgh10 | Nelson | Rat42 => 3,
            Mgh09 | Rat43 | Roszman1 => 4,
            Kirby2 | Mgh17 => 5,
            Lanczos1 | Lanczos2 | Lanczos3 => 6,
            Hahn1 | Thurber => 7,
            Gauss1 | Gauss2 | Gauss3 => 8,
            Enso => 9,
        }
    }

    /// Number of predictor columns (2 for Nelson, 1 otherwise).
    #[must_use]
    pub fn predictor_count(self) -> usize {
        if self == NistModel::Nelson { 2 } else { 1 }
    }

    /// Whether the response is fitted on a log scale (Nelson:
    /// `log[y] = b1 − b2·x1·exp[−b3·x2]`).
    #[must_use]
    pub fn log_response(self) -> bool {
        self == NistModel::Nelson
    }

    /// The model value at predictors `x` and parameters `b`; writes
    /// `∂f/∂b` into `grad` when it is given.
    pub fn eval(self, b: &[f64], x: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let mut scratch = [0.0; 9];
        let g: &mut [f64] = match grad {
            Some(g) => g,
            None => &mut scratch[..self.parameter_count()],
        };
        eval_model(self, b, x, g)
    }
}

fn rational(b: &[f64], x: f64, n_num: usize, g: &mut [f64]) -> f64 {
    let mut num = 0.0;
    let mut p = 1.0;
    for &bk in &b[..n_num] {
        num += bk * p;
        p *= x;
    }
    let mut den = 1.0;
    let mut p = x;
    for &bk in &b[n_num..] {
        den += bk * p;
        p *= x;
    }
    let f = num / den;
    let mut p = 1.0;
    for gk in &mut g[..n_num] {
        *gk = p / den;
        p *= x;
    }
    let mut p = x;
    for gk in &mut g[n_num..] {
        *gk = -f * p / den;
        p *= x;
    }
    f
}

fn gaussians(b: &[f64], x: f64, g: &mut [f64]) -> f64 {
    let e = (-b[1] * x).exp();
    g[0] = e;
    g[1] = -b[0] * x * e;
    let mut f = b[0] * e;
    for k in [2, 5] {
        let (a, c, w) = (b[k], b[k + 1], b[k + 2]);
        let z = x - c;
        let e = (-z * z / (w * w)).exp();
        g[k] = e;
        g[k + 1] = a * e * 2.0 * z / (w * w);
        g[k + 2] = a * e * 2.0 * z * z / (w * w * w);
        f += a * e;
    }
    f
}

fn eval_model(m: NistModel, b: &[f64], xs: &[f64], g: &mut [f64]) -> f64 {
    use NistModel::*;
    let x = xs[0];
    match m {
        Bennett5 => {
            let u = b[1] + x;
            let p = -1.0 / b[2];
            let up = u.powf(p);
            g[0] = up;
            g[1] = b[0] * p * up / u;
            g[2] = b[0] * up * u.ln() / (b[2] * b[2]);
            b[0] * up
        }
        BoxBOD | Misra1a => {
            let e = (-b[1] * x).exp();
            g[0] = 1.0 - e;
            g[1] = b[0] * x * e;
            b[0] * (1.0 - e)
        }
        Chwirut1 | Chwirut2 => {
            let den = b[1] + b[2] * x;
            let f = (-b[0] * x).exp() / den;
            g[0] = -x * f;
            g[1] = -f / den;
            g[2] = -x * f / den;
            f
        }
        DanWood => {
            let p = x.powf(b[1]);
            g[0] = p;
            g[1] = b[0] * p * x.ln();
            b[0] * p
        }
        Enso => {
            let t = 2.0 * PI * x;
            let (s12, c12) = (t / 12.0).sin_cos();
            g[0] = 1.0;
            g[1] = c12;
            g[2] = s12;
            let mut f = b[0] + b[1] * c12 + b[2] * s12;
            for k in [3, 6] {
                let (s, c) = (t / b[k]).sin_cos();
                let dtheta = -t / (b[k] * b[k]);
                g[k] = (-b[k + 1] * s + b[k + 2] * c) * dtheta;
                g[k + 1] = c;
                g[k + 2] = s;
                f += b[k + 1] * c + b[k + 2] * s;
            }
            f
        }
        Eckerle4 => {
            let z = (x - b[2]) / b[1];
            let e = (-0.5 * z * z).exp();
            g[0] = e / b[1];
            g[1] = b[0] * e / (b[1] * b[1]) * (z * z - 1.0);
            g[2] = b[0] / b[1] * e * z / b[1];
            b[0] / b[1] * e
        }
        Gauss1 | Gauss2 | Gauss3 => gaussians(b, x, g),
        Hahn1 | Thurber => rational(b, x, 4, g),
        Kirby2 => rational(b, x, 3, g),
        Lanczos1 | Lanczos2 | Lanczos3 => {
            let mut f = 0.0;
            for k in [0, 2, 4] {
                let e = (-b[k + 1] * x).exp();
                g[k] = e;
                g[k + 1] = -b[k] * x * e;
                f += b[k] * e;
            }
            f
        }
        Mgh09 => {
            let num = x * x + x * b[1];
            let den = x * x + x * b[2] + b[3];
            let f = b[0] * num / den;
            g[0] = num / den;
            g[1] = b[0] * x / den;
            g[2] = -f * x / den;
            g[3] = -f / den;
            f
        }
        Mgh10 => {
            let u = x + b[2];
            let e = (b[1] / u).exp();
            g[0] = e;
            g[1] = b[0] * e / u;
            g[2] = -b[0] * e * b[1] / (u * u);
            b[0] * e
        }
        Mgh17 => {
            let e4 = (-x * b[3]).exp();
            let e5 = (-x * b[4]).exp();
            g[0] = 1.0;
            g[1] = e4;
            g[2] = e5;
            g[3] = -b[1] * x * e4;
            g[4] = -b[2] * x * e5;
            b[0] + b[1] * e4 + b[2] * e5
        }
        Misra1b => {
            let u = 1.0 + b[1] * x / 2.0;
            g[0] = 1.0 - 1.0 / (u * u);
            g[1] = b[0] * x / (u * u * u);
            b[0] * (1.0 - 1.0 / (u * u))
        }
        Misra1c => {
            let u = 1.0 + 2.0 * b[1] * x;
            let r = 1.0 / u.sqrt();
            g[0] = 1.0 - r;
            g[1] = b[0] * x * r / u;
            b[0] * (1.0 - r)
        }
        Misra1d => {
            let u = 1.0 + b[1] * x;
            g[0] = b[1] * x / u;
            g[1] = b[0] * x / (u * u);
            b[0] * b[1] * x / u
        }
        Nelson => {
            let (x1, x2) = (xs[0], xs[1]);
            let e = (-b[2] * x2).exp();
            g[0] = 1.0;
            g[1] = -x1 * e;
            g[2] = b[1] * x1 * x2 * e;
            b[0] - b[1] * x1 * e
        }
        Rat42 => {
            let e = (b[1] - b[2] * x).exp();
            let u = 1.0 + e;
            g[0] = 1.0 / u;
            g[1] = -b[0] * e / (u * u);
            g[2] = b[0] * x * e / (u * u);
            b[0] / u
        }
        Rat43 => {
            let e = (b[1] - b[2] * x).exp();
            let u = 1.0 + e;
            let p = u.powf(-1.0 / b[3]);
            let dfdu = -b[0] * p / (b[3] * u);
            g[0] = p;
            g[1] = dfdu * e;
            g[2] = -dfdu * x * e;
            g[3] = b[0] * p * u.ln() / (b[3] * b[3]);
            b[0] * p
        }
        Roszman1 => {
            // atan(b3/(x − b4)), not atan2: NIST's certified values use the
            // principal branch.
            let d = x - b[3];
            let w = b[2] / d;
            let s = 1.0 / (PI * (1.0 + w * w));
            g[0] = 1.0;
            g[1] = -x;
            g[2] = -s / d;
            g[3] = -s * b[2] / (d * d);
            b[0] - b[1] * x - w.atan() / PI
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gradients against central differences at a generic point of each
    /// model (parameters near NIST's certified magnitudes, so that every
    /// term matters).
    #[test]
    fn gradients_match_central_differences() {
        let points: &[(NistModel, &[f64], &[f64])] = &[
            (NistModel::Bennett5, &[-2500.0, 46.7, 0.93], &[9.3]),
            (NistModel::BoxBOD, &[213.0, 0.55], &[3.0]),
            (NistModel::Chwirut1, &[0.19, 0.0061, 0.0105], &[2.5]),
            (NistModel::DanWood, &[0.77, 3.86], &[1.6]),
            (NistModel::Enso, &[10.5, 3.08, 0.53, 44.3, -1.62, 0.53, 26.9, 0.21, 1.5], &[7.0]),
            (NistModel::Eckerle4, &[1.55, 4.09, 451.5], &[447.0]),
            (NistModel::Gauss1, &[98.8, 0.011, 100.5, 120.0, 23.1, 71.99, 178.9, 18.4], &[150.0]),
            (NistModel::Hahn1, &[1.08, -0.12, 0.004, -1.4e-6, -5.8e-3, 2.4e-4, -1.2e-7], &[120.0]),
            (NistModel::Kirby2, &[1.67, -0.139, 0.0026, -0.0017, 2.2e-5], &[40.0]),
            (NistModel::Lanczos1, &[0.095, 1.0, 0.86, 3.0, 1.56, 5.0], &[0.45]),
            (NistModel::Mgh09, &[0.19, 0.19, 0.12, 0.136], &[0.5]),
            (NistModel::Mgh10, &[0.0056, 6181.3, 345.2], &[70.0]),
            (NistModel::Mgh17, &[0.375, 1.94, -1.46, 0.0129, 0.0221], &[100.0]),
            (NistModel::Misra1b, &[337.9, 0.00039], &[300.0]),
            (NistModel::Misra1c, &[636.4, 0.00021], &[300.0]),
            (NistModel::Misra1d, &[437.4, 0.0003], &[300.0]),
            (NistModel::Nelson, &[2.59, 5.6e-9, -0.057], &[1.0, 180.0]),
            (NistModel::Rat42, &[72.5, 2.62, 0.067], &[30.0]),
            (NistModel::Rat43, &[699.6, 5.28, 0.76, 1.28], &[7.0]),
            (NistModel::Roszman1, &[0.2, -6.2e-6, 1204.5, -181.3], &[-3000.0]),
            (NistModel::Thurber, &[1288.1, 1491.1, 583.2, 75.4, 0.97, 0.40, 0.05], &[-1.5]),
        ];
        for &(m, b, x) in points {
            let n = m.parameter_count();
            assert_eq!(b.len(), n, "{m:?}");
            let mut g = vec![0.0; n];
            m.eval(b, x, Some(&mut g));
            for j in 0..n {
                let h = 1e-5 * b[j].abs().max(1e-12);
                let mut bp = b.to_vec();
                bp[j] += h;
                let fp = m.eval(&bp, x, None);
                bp[j] = b[j] - h;
                let fm = m.eval(&bp, x, None);
                let num = (fp - fm) / (2.0 * h);
                let tol = 1e-6 * num.abs().max(1e-9 * m.eval(b, x, None).abs() / b[j].abs().max(1e-300));
                assert!((g[j] - num).abs() <= tol, "{m:?} b{}: analytic {} numeric {num}", j + 1, g[j]);
            }
        }
        assert_eq!(NistModel::from_name("enso"), Some(NistModel::Enso));
        assert_eq!(NistModel::from_name("Bennett6"), None);
        assert_eq!(NistModel::ALL.iter().filter(|m| m.predictor_count() == 2).count(), 1);
    }
}
