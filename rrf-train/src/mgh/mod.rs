//! The Moré–Garbow–Hillstrom least-squares test problems 1–35.
//!
//! Moré, Garbow, Hillstrom (1981), "Testing unconstrained optimization
//! software", ACM TOMS 7(1):17–41, doi:10.1145/355934.355936, in residual
//! form with analytic Jacobians. [`MghProblem::catalogue`] lists the 38
//! configurations of the usual protocol (Watson with n = 6, 9, 12;
//! Chebyquad with n = 8, 9); run each from `x₀`, `10·x₀` and `100·x₀`
//! ([`MghProblem::start`]) for 114 runs. The known minima are those of
//! `tests/data/mgh/README.md`.

mod fixed;
mod variable;

use nalgebra::DMatrix;

use crate::LeastSquaresProblem;
use fixed::Out;

/// One MGH problem at a fixed dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct MghProblem {
    /// Number in the 1981 paper (1–35).
    pub number: usize,
    /// Name in the paper.
    pub name: &'static str,
    /// Parameters.
    pub n: usize,
    /// Residuals.
    pub m: usize,
    /// The standard start `x₀`.
    pub x0: Vec<f64>,
    /// The global minimum of `F = Σ f_i²` (the first entry) and other known
    /// local minima.
    pub minima: Vec<f64>,
}

/// Relative accuracy of `F` that counts as solved (4 correct digits), and
/// the absolute bound on `F` where the minimum is 0.
pub const SOLVED_TOLERANCE: f64 = 1e-4;

impl MghProblem {
    fn new(number: usize, name: &'static str, n: usize, m: usize, x0: Vec<f64>, minima: &[f64]) -> Self {
        Self { number, name, n, m, x0, minima: minima.to_vec() }
    }

    /// The 38 configurations of the usual protocol, in the paper's order.
    #[must_use]
    pub fn catalogue() -> Vec<MghProblem> {
        let constant = |n: usize, v: f64| vec![v; n];
        let mut out = vec![
            Self::new(1, "Rosenbrock", 2, 2, vec![-1.2, 1.0], &[0.0]),
            Self::new(2, "Freudenstein-Roth", 2, 2, vec![0.5, -2.0], &[0.0, 48.984_253_679_240_0]),
            Self::new(3, "Powell badly scaled", 2, 2, vec![0.0, 1.0], &[0.0]),
            Self::new(4, "Brown badly scaled", 2, 3, vec![1.0, 1.0], &[0.0]),
            Self::new(5, "Beale", 2, 3, vec![1.0, 1.0], &[0.0]),
            Self::new(6, "Jennrich-Sampson", 2, 10, vec![0.3, 0.4], &[124.362_182_355_614_8]),
            Self::new(7, "Helical valley", 3, 3, vec![-1.0, 0.0, 0.0], &[0.0]),
            Self::new(8, "Bard", 3, 15, vec![1.0, 1.0, 1.0], &[8.214_877_306_578_963e-3, 17.428_693_33]),
            Self::new(9, "Gaussian", 3, 15, vec![0.4, 1.0, 0.0], &[1.127_932_769_618_72e-8]),
            Self::new(10, "Meyer", 3, 16, vec![0.02, 4000.0, 250.0], &[87.945_855_170_538_83]),
            Self::new(11, "Gulf research and development", 3, 99, vec![5.0, 2.5, 0.15], &[0.0]),
            Self::new(12, "Box three-dimensional", 3, 10, vec![0.0, 10.0, 20.0], &[0.0]),
            Self::new(13, "Powell singular", 4, 4, vec![3.0, -1.0, 0.0, 1.0], &[0.0]),
            Self::new(14, "Wood", 4, 6, vec![-3.0, -1.0, -3.0, -1.0], &[0.0]),
            Self::new(
                15,
                "Kowalik-Osborne",
                4,
                11,
                vec![0.25, 0.39, 0.415, 0.39],
                &[3.075_056_038_492_37e-4, 1.027_34e-3],
            ),
            Self::new(16, "Brown-Dennis", 4, 20, vec![25.0, 5.0, -5.0, -1.0], &[85_822.201_626_356_28]),
            Self::new(17, "Osborne 1", 5, 33, vec![0.5, 1.5, -1.0, 0.01, 0.02], &[5.464_894_697_482_687e-5]),
            Self::new(18, "Biggs EXP6", 6, 13, vec![1.0, 2.0, 1.0, 1.0, 1.0, 1.0], &[0.0, 5.655_65e-3]),
            Self::new(
                19,
                "Osborne 2",
                11,
                65,
                vec![1.3, 0.65, 0.65, 0.7, 0.6, 3.0, 5.0, 7.0, 2.0, 4.5, 5.5],
                &[4.013_77e-2],
            ),
        ];
        for (n, f) in [(6, 2.287_670_053_552_372e-3), (9, 1.399_76e-6), (12, 4.722_38e-10)] {
            out.push(Self::new(20, "Watson", n, 31, vec![0.0; n], &[f]));
        }
        let ext_rosenbrock = (0..10).map(|j| if j % 2 == 0 { -1.2 } else { 1.0 }).collect();
        out.push(Self::new(21, "Extended Rosenbrock", 10, 10, ext_rosenbrock, &[0.0]));
        let ext_powell = (0..12).map(|j| [3.0, -1.0, 0.0, 1.0][j % 4]).collect();
        out.push(Self::new(22, "Extended Powell singular", 12, 12, ext_powell, &[0.0]));
        out.push(Self::new(23, "Penalty I", 10, 11, (1..=10).map(f64::from).collect(), &[7.087_651_467_090_38e-5]));
        out.push(Self::new(24, "Penalty II", 4, 8, constant(4, 0.5), &[9.376_293_007_355_44e-6]));
        out.push(Self::new(
            25,
            "Variably dimensioned",
            10,
            12,
            (1..=10).map(|j| 1.0 - f64::from(j) / 10.0).collect(),
            &[0.0],
        ));
        out.push(Self::new(26, "Trigonometric", 10, 10, constant(10, 0.1), &[0.0, 2.795_056_122e-5]));
        out.push(Self::new(27, "Brown almost-linear", 10, 10, constant(10, 0.5), &[0.0, 1.0]));
        let boundary: Vec<f64> = (1..=10)
            .map(|j| {
                let t = f64::from(j) / 11.0;
                t * (t - 1.0)
            })
            .collect();
        out.push(Self::new(28, "Discrete boundary value", 10, 10, boundary.clone(), &[0.0]));
        out.push(Self::new(29, "Discrete integral equation", 10, 10, boundary, &[0.0]));
        out.push(Self::new(30, "Broyden tridiagonal", 10, 10, constant(10, -1.0), &[0.0]));
        out.push(Self::new(31, "Broyden banded", 10, 10, constant(10, -1.0), &[0.0]));
        let (n, m) = (5usize, 10usize);
        let mf = m as f64;
        out.push(Self::new(32, "Linear full rank", n, m, constant(n, 1.0), &[(m - n) as f64]));
        out.push(Self::new(33, "Linear rank 1", n, m, constant(n, 1.0), &[mf * (mf - 1.0) / (2.0 * (2.0 * mf + 1.0))]));
        out.push(Self::new(
            34,
            "Linear rank 1 with zero columns and rows",
            n,
            m,
            constant(n, 1.0),
            &[(mf * mf + 3.0 * mf - 6.0) / (2.0 * (2.0 * mf - 3.0))],
        ));
        for (n, f) in [(8usize, 3.516_873_725_677e-3), (9, 0.0)] {
            let x0 = (1..=n).map(|j| j as f64 / (n + 1) as f64).collect();
            out.push(Self::new(35, "Chebyquad", n, n, x0, &[f]));
        }
        out
    }

    /// The start `factor·x₀`; for a zero `x₀` (Watson), `factor·1` when
    /// `factor ≠ 1` (the MINPACK test driver's rule).
    #[must_use]
    pub fn start(&self, factor: f64) -> Vec<f64> {
        if factor != 1.0 && self.x0.iter().all(|&v| v == 0.0) {
            vec![factor; self.n]
        } else {
            self.x0.iter().map(|v| factor * v).collect()
        }
    }

    /// The global minimum `F*`.
    #[must_use]
    pub fn minimum(&self) -> f64 {
        self.minima[0]
    }

    /// Whether a final `F` counts as solved: within 4 correct digits of
    /// `F*`, or `F ≤ 1e-4` where `F* = 0`. NaN is never solved.
    #[must_use]
    pub fn solved(&self, cost: f64) -> bool {
        let f = self.minimum();
        if f == 0.0 { cost <= SOLVED_TOLERANCE } else { (cost - f).abs() <= SOLVED_TOLERANCE * f }
    }

    fn eval(&self, x: &[f64], out: &mut Out<'_>) {
        if (20..=34).contains(&self.number) {
            variable::eval(self.number, x, self.m, out);
        } else {
            fixed::eval(self.number, x, self.m, out);
        }
    }
}

impl LeastSquaresProblem for MghProblem {
    fn parameter_count(&self) -> usize {
        self.n
    }

    fn residual_count(&self) -> usize {
        self.m
    }

    fn residuals(&mut self, x: &[f64], e: &mut [f64]) {
        self.eval(x, &mut Out { e, j: None });
    }

    fn jacobian(&mut self, x: &[f64], j: &mut DMatrix<f64>) {
        let mut e = vec![0.0; self.m];
        self.eval(x, &mut Out { e: &mut e, j: Some(j) });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{max_relative_difference, numerical_jacobian};

    #[test]
    fn catalogue_has_the_protocol_s_114_runs() {
        let c = MghProblem::catalogue();
        assert_eq!(c.len() * 3, 114);
        assert_eq!(c.iter().map(|p| p.number).collect::<std::collections::BTreeSet<_>>().len(), 35);
        for p in &c {
            assert_eq!(p.x0.len(), p.n, "{}", p.name);
            assert!(p.m >= p.n, "{}", p.name);
        }
        let watson = c.iter().find(|p| p.number == 20).unwrap();
        assert_eq!(watson.start(10.0), vec![10.0; 6]);
        assert_eq!(c[0].start(100.0), vec![-120.0, 100.0]);
    }

    /// Every analytic Jacobian against central differences at x₀ and at a
    /// perturbed point (where no entry is structurally special).
    #[test]
    fn jacobians_match_central_differences() {
        for mut p in MghProblem::catalogue() {
            for shift in [0.0, 0.137] {
                let x: Vec<f64> = p.x0.iter().enumerate().map(|(i, v)| v + shift * (1.0 + 0.3 * i as f64)).collect();
                let num = numerical_jacobian(&mut p, &x).unwrap();
                let mut ana = DMatrix::zeros(p.m, p.n);
                p.jacobian(&x, &mut ana);
                let scale = num.amax().max(1e-300) * 1e-7;
                let d = max_relative_difference(&ana, &num, scale);
                // 1e-4: central differences lose digits to cancellation
                // where residuals are large (Brown badly scaled's x1 − 1e6);
                // a wrong derivative is off by O(1).
                assert!(d < 1e-4, "{} #{} n={} shift {shift}: {d:e}", p.name, p.number, p.n);
            }
        }
    }

    /// The known minima are where they should be: F at published
    /// minimisers.
    #[test]
    fn residuals_vanish_at_known_zero_minimisers() {
        let at = |number: usize, x: &[f64]| {
            let mut p = MghProblem::catalogue().into_iter().find(|p| p.number == number && p.n == x.len()).unwrap();
            let mut e = vec![0.0; p.m];
            p.residuals(x, &mut e);
            e.iter().map(|v| v * v).sum::<f64>()
        };
        assert_eq!(at(1, &[1.0, 1.0]), 0.0);
        assert!(at(2, &[5.0, 4.0]) < 1e-20);
        assert!(at(4, &[1e6, 2e-6]) < 1e-20);
        assert!(at(5, &[3.0, 0.5]) < 1e-20);
        assert!(at(7, &[1.0, 0.0, 0.0]) < 1e-20);
        assert!(at(11, &[50.0, 25.0, 1.5]) < 1e-20);
        assert!(at(12, &[1.0, 10.0, 1.0]) < 1e-20);
        assert!(at(14, &[1.0; 4]) < 1e-20);
        assert!(at(18, &[1.0, 10.0, 1.0, 5.0, 4.0, 3.0]) < 1e-20);
        assert!(at(25, &[1.0; 10]) < 1e-20);
        assert!(at(27, &[1.0; 10]) < 1e-20);
    }
}
