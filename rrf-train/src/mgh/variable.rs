//! Moré–Garbow–Hillstrom problems 20–34: variable dimension.
//!
//! Moré, Garbow, Hillstrom (1981), ACM TOMS 7(1):17–41,
//! doi:10.1145/355934.355936.

// Index loops keep the paper's subscripts visible (f_i, x_j, t_i).
#![allow(clippy::needless_range_loop)]

use super::fixed::{Out, powell_singular};

const PENALTY_A: f64 = 1e-5;

/// Problems 20–34 with `n = x.len()` parameters and `m` residuals.
pub(crate) fn eval(id: usize, x: &[f64], m: usize, out: &mut Out<'_>) {
    let n = x.len();
    let nf = n as f64;
    match id {
        20 => {
            // Watson: t_i = i/29 for i = 1..29, then two extra residuals.
            for i in 0..29 {
                let t = (i + 1) as f64 / 29.0;
                let mut s1 = 0.0;
                let mut p = 1.0;
                for (j, &xj) in x.iter().enumerate().skip(1) {
                    s1 += j as f64 * xj * p;
                    p *= t;
                }
                let mut s2 = 0.0;
                let mut p = 1.0;
                for &xj in x {
                    s2 += xj * p;
                    p *= t;
                }
                out.dense_row(i, s1 - s2 * s2 - 1.0, |j| {
                    let tj = t.powi(j as i32);
                    let d1 = if j == 0 { 0.0 } else { j as f64 * t.powi(j as i32 - 1) };
                    d1 - 2.0 * s2 * tj
                });
            }
            out.row(29, x[0], &[(0, 1.0)]);
            out.row(30, x[1] - x[0] * x[0] - 1.0, &[(0, -2.0 * x[0]), (1, 1.0)]);
        }
        21 => {
            for k in 0..n / 2 {
                let (a, b) = (2 * k, 2 * k + 1);
                out.row(a, 10.0 * (x[b] - x[a] * x[a]), &[(a, -20.0 * x[a]), (b, 10.0)]);
                out.row(b, 1.0 - x[a], &[(a, -1.0)]);
            }
        }
        22 => {
            for k in 0..n / 4 {
                powell_singular(x, k, out);
            }
        }
        23 => {
            let sa = PENALTY_A.sqrt();
            for i in 0..n {
                out.row(i, sa * (x[i] - 1.0), &[(i, sa)]);
            }
            let s: f64 = x.iter().map(|v| v * v).sum();
            out.dense_row(n, s - 0.25, |j| 2.0 * x[j]);
        }
        24 => {
            let sa = PENALTY_A.sqrt();
            out.row(0, x[0] - 0.2, &[(0, 1.0)]);
            for i in 1..n {
                let y = ((i + 1) as f64 / 10.0).exp() + (i as f64 / 10.0).exp();
                let (ei, ep) = ((x[i] / 10.0).exp(), (x[i - 1] / 10.0).exp());
                out.row(i, sa * (ei + ep - y), &[(i, sa * ei / 10.0), (i - 1, sa * ep / 10.0)]);
            }
            for i in n..2 * n - 1 {
                let k = i - n + 1;
                let e = (x[k] / 10.0).exp();
                out.row(i, sa * (e - (-0.1f64).exp()), &[(k, sa * e / 10.0)]);
            }
            let s: f64 = x.iter().enumerate().map(|(j, v)| (nf - j as f64) * v * v).sum();
            out.dense_row(2 * n - 1, s - 1.0, |j| 2.0 * (nf - j as f64) * x[j]);
        }
        25 => {
            for i in 0..n {
                out.row(i, x[i] - 1.0, &[(i, 1.0)]);
            }
            let s: f64 = x.iter().enumerate().map(|(j, v)| (j + 1) as f64 * (v - 1.0)).sum();
            out.dense_row(n, s, |j| (j + 1) as f64);
            out.dense_row(n + 1, s * s, |j| 2.0 * s * (j + 1) as f64);
        }
        26 => {
            let sc: f64 = x.iter().map(|v| v.cos()).sum();
            for i in 0..n {
                let k = (i + 1) as f64;
                let (s, c) = x[i].sin_cos();
                out.dense_row(i, nf - sc + k * (1.0 - c) - s, |j| {
                    let base = x[j].sin();
                    if j == i { base + k * s - c } else { base }
                });
            }
        }
        27 => {
            let sum: f64 = x.iter().sum();
            for i in 0..n - 1 {
                out.dense_row(i, x[i] + sum - (nf + 1.0), |j| if j == i { 2.0 } else { 1.0 });
            }
            let prod: f64 = x.iter().product();
            out.dense_row(n - 1, prod - 1.0, |j| {
                x.iter().enumerate().filter(|&(k, _)| k != j).map(|(_, v)| v).product()
            });
        }
        28 => {
            let h = 1.0 / (nf + 1.0);
            for i in 0..n {
                let t = (i + 1) as f64 * h;
                let prev = if i > 0 { x[i - 1] } else { 0.0 };
                let next = if i + 1 < n { x[i + 1] } else { 0.0 };
                let u = x[i] + t + 1.0;
                let mut g = vec![(i, 2.0 + 1.5 * h * h * u * u)];
                if i > 0 {
                    g.push((i - 1, -1.0));
                }
                if i + 1 < n {
                    g.push((i + 1, -1.0));
                }
                out.row(i, 2.0 * x[i] - prev - next + h * h * u * u * u / 2.0, &g);
            }
        }
        29 => {
            let h = 1.0 / (nf + 1.0);
            let t = |j: usize| (j + 1) as f64 * h;
            let cube = |j: usize| (x[j] + t(j) + 1.0).powi(3);
            for i in 0..n {
                let ti = t(i);
                let left: f64 = (0..=i).map(|j| t(j) * cube(j)).sum();
                let right: f64 = (i + 1..n).map(|j| (1.0 - t(j)) * cube(j)).sum();
                let f = x[i] + h * ((1.0 - ti) * left + ti * right) / 2.0;
                out.dense_row(i, f, |j| {
                    let w = if j <= i { (1.0 - ti) * t(j) } else { ti * (1.0 - t(j)) };
                    let u = x[j] + t(j) + 1.0;
                    f64::from(u8::from(j == i)) + h * w * 3.0 * u * u / 2.0
                });
            }
        }
        30 => {
            for i in 0..n {
                let prev = if i > 0 { x[i - 1] } else { 0.0 };
                let next = if i + 1 < n { x[i + 1] } else { 0.0 };
                let mut g = vec![(i, 3.0 - 4.0 * x[i])];
                if i > 0 {
                    g.push((i - 1, -1.0));
                }
                if i + 1 < n {
                    g.push((i + 1, -2.0));
                }
                out.row(i, (3.0 - 2.0 * x[i]) * x[i] - prev - 2.0 * next + 1.0, &g);
            }
        }
        31 => {
            let (ml, mu) = (5, 1);
            for i in 0..n {
                let lo = i.saturating_sub(ml);
                let hi = (i + mu).min(n - 1);
                let mut f = x[i] * (2.0 + 5.0 * x[i] * x[i]) + 1.0;
                let mut g = vec![(i, 2.0 + 15.0 * x[i] * x[i])];
                for j in (lo..=hi).filter(|&j| j != i) {
                    f -= x[j] * (1.0 + x[j]);
                    g.push((j, -(1.0 + 2.0 * x[j])));
                }
                out.row(i, f, &g);
            }
        }
        32 => {
            let mf = m as f64;
            let s: f64 = x.iter().sum();
            for i in 0..m {
                let xi = if i < n { x[i] } else { 0.0 };
                out.dense_row(i, xi - 2.0 * s / mf - 1.0, |j| f64::from(u8::from(j == i)) - 2.0 / mf);
            }
        }
        33 => {
            let s: f64 = x.iter().enumerate().map(|(j, v)| (j + 1) as f64 * v).sum();
            for i in 0..m {
                let k = (i + 1) as f64;
                out.dense_row(i, k * s - 1.0, |j| k * (j + 1) as f64);
            }
        }
        34 => {
            let s: f64 = (1..n - 1).map(|j| (j + 1) as f64 * x[j]).sum();
            out.row(0, -1.0, &[]);
            for i in 1..m - 1 {
                let k = i as f64;
                out.dense_row(i, k * s - 1.0, |j| if j >= 1 && j < n - 1 { k * (j + 1) as f64 } else { 0.0 });
            }
            out.row(m - 1, -1.0, &[]);
        }
        _ => unreachable!("problem {id} is not a variable-dimension MGH problem"),
    }
}
