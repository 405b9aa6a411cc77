//! Moré–Garbow–Hillstrom problems 1–19, 35: fixed dimensions (or data).
//!
//! Moré, Garbow, Hillstrom (1981), "Testing unconstrained optimization
//! software", ACM TOMS 7(1):17–41, doi:10.1145/355934.355936. Each function
//! writes the residuals `f_i(x)` and, when asked, the Jacobian.

// Index loops keep the paper's subscripts visible (f_i, x_j, t_i).
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;

use nalgebra::DMatrix;

/// Residuals and, optionally, the Jacobian.
pub(crate) struct Out<'a> {
    pub(crate) e: &'a mut [f64],
    pub(crate) j: Option<&'a mut DMatrix<f64>>,
}

impl Out<'_> {
    /// Sets `f_i` and its partial derivatives (pairs of column and value;
    /// other entries of the row are zero).
    pub(crate) fn row(&mut self, i: usize, f: f64, grad: &[(usize, f64)]) {
        self.e[i] = f;
        if let Some(j) = self.j.as_deref_mut() {
            j.row_mut(i).fill(0.0);
            for &(c, v) in grad {
                j[(i, c)] = v;
            }
        }
    }

    /// Sets `f_i` and its full gradient.
    pub(crate) fn dense_row(&mut self, i: usize, f: f64, grad: impl Fn(usize) -> f64) {
        self.e[i] = f;
        if let Some(j) = self.j.as_deref_mut() {
            for c in 0..j.ncols() {
                j[(i, c)] = grad(c);
            }
        }
    }
}

const BARD_Y: [f64; 15] = [0.14, 0.18, 0.22, 0.25, 0.29, 0.32, 0.35, 0.39, 0.37, 0.58, 0.73, 0.96, 1.34, 2.10, 4.39];
const GAUSSIAN_Y: [f64; 15] = [
    0.0009, 0.0044, 0.0175, 0.0540, 0.1295, 0.2420, 0.3521, 0.3989, 0.3521, 0.2420, 0.1295, 0.0540, 0.0175, 0.0044,
    0.0009,
];
const MEYER_Y: [f64; 16] = [
    34780.0, 28610.0, 23650.0, 19630.0, 16370.0, 13720.0, 11540.0, 9744.0, 8261.0, 7030.0, 6005.0, 5147.0, 4427.0,
    3820.0, 3307.0, 2872.0,
];
const KOWALIK_Y: [f64; 11] = [0.1957, 0.1947, 0.1735, 0.1600, 0.0844, 0.0627, 0.0456, 0.0342, 0.0323, 0.0235, 0.0246];
const KOWALIK_U: [f64; 11] = [4.0, 2.0, 1.0, 0.5, 0.25, 0.167, 0.125, 0.1, 0.0833, 0.0714, 0.0625];
const OSBORNE1_Y: [f64; 33] = [
    0.844, 0.908, 0.932, 0.936, 0.925, 0.908, 0.881, 0.850, 0.818, 0.784, 0.751, 0.718, 0.685, 0.658, 0.628, 0.603,
    0.580, 0.558, 0.538, 0.522, 0.506, 0.490, 0.478, 0.467, 0.457, 0.448, 0.438, 0.431, 0.424, 0.420, 0.414, 0.411,
    0.406,
];
pub(crate) const OSBORNE2_Y: [f64; 65] = [
    1.366, 1.191, 1.112, 1.013, 0.991, 0.885, 0.831, 0.847, 0.786, 0.725, 0.746, 0.679, 0.608, 0.655, 0.616, 0.606,
    0.602, 0.626, 0.651, 0.724, 0.649, 0.649, 0.694, 0.644, 0.624, 0.661, 0.612, 0.558, 0.533, 0.495, 0.500, 0.423,
    0.395, 0.375, 0.372, 0.391, 0.396, 0.405, 0.428, 0.429, 0.523, 0.562, 0.607, 0.653, 0.672, 0.708, 0.633, 0.668,
    0.645, 0.632, 0.591, 0.559, 0.597, 0.625, 0.739, 0.710, 0.729, 0.720, 0.636, 0.581, 0.428, 0.292, 0.162, 0.098,
    0.054,
];

/// Problems 1–19 and 35; `m` is the number of residuals where the problem
/// allows a choice.
pub(crate) fn eval(id: usize, x: &[f64], m: usize, out: &mut Out<'_>) {
    match id {
        1 => {
            out.row(0, 10.0 * (x[1] - x[0] * x[0]), &[(0, -20.0 * x[0]), (1, 10.0)]);
            out.row(1, 1.0 - x[0], &[(0, -1.0)]);
        }
        2 => {
            let (a, b) = (x[0], x[1]);
            out.row(0, -13.0 + a + ((5.0 - b) * b - 2.0) * b, &[(0, 1.0), (1, 10.0 * b - 3.0 * b * b - 2.0)]);
            out.row(1, -29.0 + a + ((b + 1.0) * b - 14.0) * b, &[(0, 1.0), (1, 3.0 * b * b + 2.0 * b - 14.0)]);
        }
        3 => {
            out.row(0, 1e4 * x[0] * x[1] - 1.0, &[(0, 1e4 * x[1]), (1, 1e4 * x[0])]);
            let (e0, e1) = ((-x[0]).exp(), (-x[1]).exp());
            out.row(1, e0 + e1 - 1.0001, &[(0, -e0), (1, -e1)]);
        }
        4 => {
            out.row(0, x[0] - 1e6, &[(0, 1.0)]);
            out.row(1, x[1] - 2e-6, &[(1, 1.0)]);
            out.row(2, x[0] * x[1] - 2.0, &[(0, x[1]), (1, x[0])]);
        }
        5 => {
            for (i, y) in [1.5, 2.25, 2.625].into_iter().enumerate() {
                let k = (i + 1) as i32;
                let p = x[1].powi(k);
                out.row(i, y - x[0] * (1.0 - p), &[(0, -(1.0 - p)), (1, x[0] * f64::from(k) * x[1].powi(k - 1))]);
            }
        }
        6 => {
            for i in 0..m {
                let t = (i + 1) as f64;
                let (e0, e1) = ((t * x[0]).exp(), (t * x[1]).exp());
                out.row(i, 2.0 + 2.0 * t - (e0 + e1), &[(0, -t * e0), (1, -t * e1)]);
            }
        }
        7 => {
            let r2 = x[0] * x[0] + x[1] * x[1];
            let r = r2.sqrt();
            let theta = if x[0] > 0.0 {
                (x[1] / x[0]).atan() / (2.0 * PI)
            } else if x[0] < 0.0 {
                (x[1] / x[0]).atan() / (2.0 * PI) + 0.5
            } else {
                0.25f64.copysign(x[1])
            };
            let (d0, d1) = (-x[1] / (2.0 * PI * r2), x[0] / (2.0 * PI * r2));
            out.row(0, 10.0 * (x[2] - 10.0 * theta), &[(0, -100.0 * d0), (1, -100.0 * d1), (2, 10.0)]);
            out.row(1, 10.0 * (r - 1.0), &[(0, 10.0 * x[0] / r), (1, 10.0 * x[1] / r)]);
            out.row(2, x[2], &[(2, 1.0)]);
        }
        8 => {
            for (i, y) in BARD_Y.into_iter().enumerate() {
                let u = (i + 1) as f64;
                let v = 16.0 - u;
                let w = u.min(v);
                let d = v * x[1] + w * x[2];
                out.row(i, y - (x[0] + u / d), &[(0, -1.0), (1, u * v / (d * d)), (2, u * w / (d * d))]);
            }
        }
        9 => {
            for (i, y) in GAUSSIAN_Y.into_iter().enumerate() {
                let t = (8.0 - (i + 1) as f64) / 2.0;
                let z = t - x[2];
                let e = (-x[1] * z * z / 2.0).exp();
                out.row(i, x[0] * e - y, &[(0, e), (1, -x[0] * e * z * z / 2.0), (2, x[0] * e * x[1] * z)]);
            }
        }
        10 => {
            for (i, y) in MEYER_Y.into_iter().enumerate() {
                let t = 45.0 + 5.0 * (i + 1) as f64;
                let u = t + x[2];
                let e = (x[1] / u).exp();
                out.row(i, x[0] * e - y, &[(0, e), (1, x[0] * e / u), (2, -x[0] * e * x[1] / (u * u))]);
            }
        }
        11 => {
            for i in 0..m {
                let t = (i + 1) as f64 / 100.0;
                let y = 25.0 + (-50.0 * t.ln()).powf(2.0 / 3.0);
                let d = y - x[1];
                let a = d.abs();
                let p = a.powf(x[2]);
                let e = (-p / x[0]).exp();
                // At a = 0 the derivatives of a^x3 in x2 and x3 vanish (x3 > 0).
                let (dp2, dp3) = if a > 0.0 { (-x[2] * p / a * d.signum(), p * a.ln()) } else { (0.0, 0.0) };
                out.row(i, e - t, &[(0, e * p / (x[0] * x[0])), (1, -e * dp2 / x[0]), (2, -e * dp3 / x[0])]);
            }
        }
        12 => {
            for i in 0..m {
                let t = 0.1 * (i + 1) as f64;
                let (e0, e1) = ((-t * x[0]).exp(), (-t * x[1]).exp());
                let c = (-t).exp() - (-10.0 * t).exp();
                out.row(i, e0 - e1 - x[2] * c, &[(0, -t * e0), (1, t * e1), (2, -c)]);
            }
        }
        13 => powell_singular(x, 0, out),
        14 => {
            let (s90, s10) = (90f64.sqrt(), 10f64.sqrt());
            out.row(0, 10.0 * (x[1] - x[0] * x[0]), &[(0, -20.0 * x[0]), (1, 10.0)]);
            out.row(1, 1.0 - x[0], &[(0, -1.0)]);
            out.row(2, s90 * (x[3] - x[2] * x[2]), &[(2, -2.0 * s90 * x[2]), (3, s90)]);
            out.row(3, 1.0 - x[2], &[(2, -1.0)]);
            out.row(4, s10 * (x[1] + x[3] - 2.0), &[(1, s10), (3, s10)]);
            out.row(5, (x[1] - x[3]) / s10, &[(1, 1.0 / s10), (3, -1.0 / s10)]);
        }
        15 => {
            for (i, (y, u)) in KOWALIK_Y.into_iter().zip(KOWALIK_U).enumerate() {
                let num = u * u + u * x[1];
                let den = u * u + u * x[2] + x[3];
                let f = x[0] * num / den;
                out.row(i, y - f, &[(0, -num / den), (1, -x[0] * u / den), (2, f * u / den), (3, f / den)]);
            }
        }
        16 => {
            for i in 0..m {
                let t = (i + 1) as f64 / 5.0;
                let (s, c) = t.sin_cos();
                let a = x[0] + t * x[1] - t.exp();
                let b = x[2] + x[3] * s - c;
                out.row(i, a * a + b * b, &[(0, 2.0 * a), (1, 2.0 * a * t), (2, 2.0 * b), (3, 2.0 * b * s)]);
            }
        }
        17 => {
            for (i, y) in OSBORNE1_Y.into_iter().enumerate() {
                let t = 10.0 * i as f64;
                let (e4, e5) = ((-t * x[3]).exp(), (-t * x[4]).exp());
                out.row(
                    i,
                    y - (x[0] + x[1] * e4 + x[2] * e5),
                    &[(0, -1.0), (1, -e4), (2, -e5), (3, x[1] * t * e4), (4, x[2] * t * e5)],
                );
            }
        }
        18 => {
            for i in 0..m {
                let t = 0.1 * (i + 1) as f64;
                let y = (-t).exp() - 5.0 * (-10.0 * t).exp() + 3.0 * (-4.0 * t).exp();
                let (e1, e2, e5) = ((-t * x[0]).exp(), (-t * x[1]).exp(), (-t * x[4]).exp());
                out.row(
                    i,
                    x[2] * e1 - x[3] * e2 + x[5] * e5 - y,
                    &[(0, -t * x[2] * e1), (1, t * x[3] * e2), (2, e1), (3, -e2), (4, -t * x[5] * e5), (5, e5)],
                );
            }
        }
        19 => {
            for (i, y) in OSBORNE2_Y.into_iter().enumerate() {
                let t = i as f64 / 10.0;
                let e = (-t * x[4]).exp();
                let mut g = x[0] * e;
                let mut grad = vec![(0, -e), (4, x[0] * t * e)];
                for k in 0..3 {
                    let (a, w, c) = (x[1 + k], x[5 + k], x[8 + k]);
                    let z = t - c;
                    let ek = (-z * z * w).exp();
                    g += a * ek;
                    grad.push((1 + k, -ek));
                    grad.push((5 + k, a * z * z * ek));
                    grad.push((8 + k, -2.0 * a * ek * z * w));
                }
                out.row(i, y - g, &grad);
            }
        }
        35 => chebyquad(x, m, out),
        _ => unreachable!("problem {id} is not a fixed-size MGH problem"),
    }
}

/// Powell's singular function on `x[4k..4k+4]`, residuals `4k..4k+4`.
pub(crate) fn powell_singular(x: &[f64], k: usize, out: &mut Out<'_>) {
    let b = 4 * k;
    let (s5, s10) = (5f64.sqrt(), 10f64.sqrt());
    let (a, bb, c, d) = (x[b], x[b + 1], x[b + 2], x[b + 3]);
    out.row(b, a + 10.0 * bb, &[(b, 1.0), (b + 1, 10.0)]);
    out.row(b + 1, s5 * (c - d), &[(b + 2, s5), (b + 3, -s5)]);
    let u = bb - 2.0 * c;
    out.row(b + 2, u * u, &[(b + 1, 2.0 * u), (b + 2, -4.0 * u)]);
    let v = a - d;
    out.row(b + 3, s10 * v * v, &[(b, 2.0 * s10 * v), (b + 3, -2.0 * s10 * v)]);
}

/// Chebyquad: `f_i = (1/n) Σ_j T_i(x_j) − ∫₀¹ T_i`, `T_i` the Chebyshev
/// polynomials shifted to [0, 1].
fn chebyquad(x: &[f64], m: usize, out: &mut Out<'_>) {
    let n = x.len();
    let nf = n as f64;
    // t[i][j] = T_{i+1}(x_j), dt[i][j] its derivative in x_j.
    let mut t = vec![vec![0.0; n]; m];
    let mut dt = vec![vec![0.0; n]; m];
    for (j, &xj) in x.iter().enumerate() {
        let y = 2.0 * xj - 1.0;
        let (mut t0, mut t1) = (1.0, y);
        let (mut d0, mut d1) = (0.0, 2.0);
        for i in 0..m {
            t[i][j] = t1;
            dt[i][j] = d1;
            let t2 = 2.0 * y * t1 - t0;
            let d2 = 4.0 * t1 + 2.0 * y * d1 - d0;
            (t0, t1, d0, d1) = (t1, t2, d1, d2);
        }
    }
    for i in 0..m {
        let k = (i + 1) as f64;
        let integral = if (i + 1) % 2 == 0 { -1.0 / (k * k - 1.0) } else { 0.0 };
        let f = t[i].iter().sum::<f64>() / nf - integral;
        out.dense_row(i, f, |j| dt[i][j] / nf);
    }
}
