//! The NIST StRD nonlinear regression problems: file parser, models, and
//! the log relative error (LRE) used to grade a fit.
//!
//! McCullough (1999), "Assessing the reliability of statistical software:
//! Part II", The American Statistician 53(2), doi:10.1080/00031305.1999.10474443,
//! introduced grading by LRE from both NIST start points.

mod models;

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;

pub use models::NistModel;

use crate::error::{Result, TrainError};
use crate::{LeastSquaresProblem, LevenbergMarquardt, Report};

/// Largest LRE reported: NIST's certified values carry 11 significant
/// digits.
pub const LRE_CAP: f64 = 11.0;

/// `−log10(|estimate − certified| / |certified|)`, in `[0, LRE_CAP]`
/// (`|estimate − certified|` alone when `certified` is 0); 0 for a
/// non-finite estimate.
#[must_use]
pub fn lre(estimate: f64, certified: f64) -> f64 {
    if !estimate.is_finite() {
        return 0.0;
    }
    let err = (estimate - certified).abs();
    if err == 0.0 {
        return LRE_CAP;
    }
    let rel = if certified == 0.0 { err } else { err / certified.abs() };
    (-rel.log10()).clamp(0.0, LRE_CAP)
}

/// One NIST StRD data set: model, the two start points, certified values
/// and data.
#[derive(Debug, Clone, PartialEq)]
pub struct NistProblem {
    /// The model.
    pub model: NistModel,
    /// Start 1 and start 2.
    pub starts: [Vec<f64>; 2],
    /// Certified parameter values.
    pub certified: Vec<f64>,
    /// Certified standard deviations of the parameters.
    pub certified_std_dev: Vec<f64>,
    /// Certified residual sum of squares.
    pub certified_rss: f64,
    /// Predictors, one row per observation (`model.predictor_count()`
    /// columns).
    pub x: Vec<Vec<f64>>,
    /// Responses.
    pub y: Vec<f64>,
}

/// The grade of one fit.
#[derive(Debug, Clone, PartialEq)]
pub struct NistOutcome {
    /// Start point used (1 or 2).
    pub start: usize,
    /// The fitted parameters.
    pub params: Vec<f64>,
    /// Smallest parameter LRE.
    pub lre_params: f64,
    /// LRE of the residual sum of squares.
    pub lre_rss: f64,
    /// The solver's report.
    pub report: Report,
}

fn format_error(path: &Path, line: usize, reason: impl Into<String>) -> TrainError {
    TrainError::NistFormat { path: path.to_path_buf(), line, reason: reason.into() }
}

fn number(tok: &str, path: &Path, line: usize) -> Result<f64> {
    tok.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format_error(path, line, format!("`{tok}` is not a finite number")))
}

impl NistProblem {
    /// Reads a NIST `.dat` file.
    ///
    /// # Errors
    /// [`TrainError::Io`] when it cannot be read, otherwise as
    /// [`NistProblem::parse`].
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| TrainError::Io { path: path.into(), source })?;
        Self::parse(&text, path)
    }

    /// Parses the text of a NIST `.dat` file; `path` names it in errors.
    ///
    /// # Errors
    /// [`TrainError::NistFormat`] with the line of the first problem: an
    /// unknown data set name, a parameter line or data row that does not
    /// parse, or counts that disagree with the model or with the file's
    /// "Number of Observations".
    pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Self> {
        let path: PathBuf = path.as_ref().into();
        let mut model = None;
        let mut params: Vec<[f64; 4]> = Vec::new();
        let mut rss = None;
        let mut observations = None;
        let mut in_data = false;
        let mut x = Vec::new();
        let mut y = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let t = raw.trim();
            if in_data {
                if t.is_empty() {
                    continue;
                }
                let m: NistModel = model.ok_or_else(|| format_error(&path, line, "data before the dataset name"))?;
                let toks: Vec<&str> = t.split_whitespace().collect();
                if toks.len() != 1 + m.predictor_count() {
                    return Err(format_error(
                        &path,
                        line,
                        format!("expected {} columns, found {}", 1 + m.predictor_count(), toks.len()),
                    ));
                }
                let mut row = Vec::with_capacity(toks.len());
                for tok in &toks {
                    row.push(number(tok, &path, line)?);
                }
                y.push(row[0]);
                x.push(row[1..].to_vec());
            } else if let Some(rest) = t.strip_prefix("Dataset Name:") {
                let name = rest.split_whitespace().next().unwrap_or("");
                model = Some(
                    NistModel::from_name(name)
                        .ok_or_else(|| format_error(&path, line, format!("unknown dataset `{name}`")))?,
                );
            } else if let Some(rest) = t.strip_prefix("Residual Sum of Squares:") {
                rss = Some(number(rest.trim(), &path, line)?);
            } else if let Some(rest) = t.strip_prefix("Number of Observations:") {
                let v = number(rest.trim(), &path, line)?;
                observations = Some(v as usize);
            } else if let Some(rest) = t.strip_prefix("Data:") {
                // The data header names its columns (`y  x` or `y  x1  x2`);
                // the earlier "Data: 1 Response" description line does not.
                let toks: Vec<&str> = rest.split_whitespace().collect();
                if !toks.is_empty()
                    && toks.iter().all(|s| s.chars().all(|c| c.is_ascii_alphanumeric()) && s.starts_with(['x', 'y']))
                {
                    in_data = true;
                }
            } else if let Some((lhs, rhs)) = t.split_once('=')
                && let Some(k) = lhs.trim().strip_prefix('b').and_then(|k| k.parse::<usize>().ok())
            {
                let toks: Vec<&str> = rhs.split_whitespace().collect();
                if toks.len() != 4 {
                    return Err(format_error(
                        &path,
                        line,
                        format!("parameter b{k}: expected 4 values, found {}", toks.len()),
                    ));
                }
                if k != params.len() + 1 {
                    return Err(format_error(&path, line, format!("parameter b{k} out of order")));
                }
                let mut v = [0.0; 4];
                for (slot, tok) in v.iter_mut().zip(&toks) {
                    *slot = number(tok, &path, line)?;
                }
                params.push(v);
            }
        }
        let model = model.ok_or_else(|| format_error(&path, 0, "no `Dataset Name:` line"))?;
        if params.len() != model.parameter_count() {
            return Err(format_error(
                &path,
                0,
                format!("{} has {} parameters, the file lists {}", model.name(), model.parameter_count(), params.len()),
            ));
        }
        let certified_rss = rss.ok_or_else(|| format_error(&path, 0, "no `Residual Sum of Squares:` line"))?;
        if observations != Some(y.len()) || y.is_empty() {
            return Err(format_error(
                &path,
                0,
                format!("{} data rows, but `Number of Observations:` says {observations:?}", y.len()),
            ));
        }
        Ok(Self {
            model,
            starts: [params.iter().map(|p| p[0]).collect(), params.iter().map(|p| p[1]).collect()],
            certified: params.iter().map(|p| p[2]).collect(),
            certified_std_dev: params.iter().map(|p| p[3]).collect(),
            certified_rss,
            x,
            y,
        })
    }

    /// The data set's name.
    #[must_use]
    pub fn name(&self) -> &'static str {
        self.model.name()
    }

    /// Fits from start `start` (1 or 2) and grades the result.
    ///
    /// # Errors
    /// [`TrainError::InvalidParameter`] for a start other than 1 or 2 or an
    /// invalid solver configuration.
    pub fn fit(&mut self, solver: &LevenbergMarquardt, start: usize) -> Result<NistOutcome> {
        let ones = vec![1.0; self.parameter_count()];
        self.fit_scaled(solver, start, &ones)
    }

    /// [`fit`](Self::fit) of the same problem with its parameters rescaled:
    /// the solver sees `q = p / scale` (so the model's columns are
    /// multiplied by `scale`, and the start is divided by it), and the
    /// result `scale ⊙ q` is graded against the certified values. A
    /// scale-invariant method gives the same LRE for every scale.
    ///
    /// # Errors
    /// As [`fit`](Self::fit); [`TrainError::InvalidParameter`] for a scale
    /// of the wrong length or with a zero or non-finite entry.
    pub fn fit_scaled(&mut self, solver: &LevenbergMarquardt, start: usize, scale: &[f64]) -> Result<NistOutcome> {
        if !(1..=2).contains(&start) {
            return Err(TrainError::InvalidParameter {
                parameter: "start",
                value: start.to_string(),
                reason: "NIST files have starts 1 and 2",
            });
        }
        if scale.len() != self.parameter_count() || scale.iter().any(|s| *s == 0.0 || !s.is_finite()) {
            return Err(TrainError::InvalidParameter {
                parameter: "scale",
                value: format!("{scale:?}"),
                reason: "one finite, non-zero factor per parameter",
            });
        }
        let initial: Vec<f64> = self.starts[start - 1].iter().zip(scale).map(|(p, s)| p / s).collect();
        let mut scaled = Scaled { problem: self, scale, p: vec![0.0; scale.len()] };
        let (q, report) = solver.minimize(&mut scaled, &initial)?;
        let params: Vec<f64> = q.iter().zip(scale).map(|(q, s)| q * s).collect();
        let lre_params = params.iter().zip(&self.certified).map(|(&p, &c)| lre(p, c)).fold(LRE_CAP, f64::min);
        let lre_rss = lre(report.cost, self.certified_rss);
        Ok(NistOutcome { start, params, lre_params, lre_rss, report })
    }
}

/// A problem seen through `p = scale ⊙ q`.
struct Scaled<'a> {
    problem: &'a mut NistProblem,
    scale: &'a [f64],
    p: Vec<f64>,
}

impl Scaled<'_> {
    fn unscale(&mut self, q: &[f64]) {
        for ((p, q), s) in self.p.iter_mut().zip(q).zip(self.scale) {
            *p = q * s;
        }
    }
}

impl LeastSquaresProblem for Scaled<'_> {
    fn parameter_count(&self) -> usize {
        self.scale.len()
    }

    fn residual_count(&self) -> usize {
        self.problem.residual_count()
    }

    fn residuals(&mut self, q: &[f64], e: &mut [f64]) {
        self.unscale(q);
        self.problem.residuals(&self.p, e);
    }

    fn jacobian(&mut self, q: &[f64], j: &mut DMatrix<f64>) {
        self.unscale(q);
        self.problem.jacobian(&self.p, j);
        for (k, s) in self.scale.iter().enumerate() {
            j.column_mut(k).scale_mut(*s);
        }
    }
}

impl LeastSquaresProblem for NistProblem {
    fn parameter_count(&self) -> usize {
        self.model.parameter_count()
    }

    fn residual_count(&self) -> usize {
        self.y.len()
    }

    fn residuals(&mut self, b: &[f64], e: &mut [f64]) {
        let log = self.model.log_response();
        for ((ei, xi), &yi) in e.iter_mut().zip(&self.x).zip(&self.y) {
            let target = if log { yi.ln() } else { yi };
            *ei = self.model.eval(b, xi, None) - target;
        }
    }

    fn jacobian(&mut self, b: &[f64], j: &mut DMatrix<f64>) {
        let mut g = vec![0.0; self.model.parameter_count()];
        for (i, xi) in self.x.iter().enumerate() {
            self.model.eval(b, xi, Some(&mut g));
            for (k, &gk) in g.iter().enumerate() {
                j[(i, k)] = gk;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MISRA1A: &str = include_str!("../../tests/data/nist/Misra1a.dat");

    #[test]
    fn lre_definition() {
        assert_eq!(lre(1.0, 1.0), LRE_CAP);
        assert!((lre(1.0 + 1e-6, 1.0) - 6.0).abs() < 1e-6);
        assert_eq!(lre(f64::NAN, 1.0), 0.0);
        assert_eq!(lre(5.0, 1.0), 0.0);
    }

    #[test]
    fn parses_a_file() {
        let p = NistProblem::parse(MISRA1A, "Misra1a.dat").unwrap();
        assert_eq!(p.model, NistModel::Misra1a);
        assert_eq!(p.starts, [vec![500.0, 1e-4], vec![250.0, 5e-4]]);
        assert_eq!(p.certified, vec![2.3894212918E+02, 5.5015643181E-04]);
        assert_eq!(p.certified_rss, 1.2455138894E-01);
        assert_eq!(p.y.len(), 14);
        assert_eq!((p.y[0], p.x[0][0]), (10.07, 77.6));
    }

    /// A fast subset of the shipped problems, one per difficulty level and
    /// the two that plain LM fails from start 1 (BoxBOD, MGH09); the whole
    /// suite is `tests/nist.rs`.
    #[test]
    fn fast_subset_is_solved_from_both_starts() {
        let files = [
            ("Misra1a.dat", MISRA1A),
            ("DanWood.dat", include_str!("../../tests/data/nist/DanWood.dat")),
            ("BoxBOD.dat", include_str!("../../tests/data/nist/BoxBOD.dat")),
            ("MGH09.dat", include_str!("../../tests/data/nist/MGH09.dat")),
            ("Kirby2.dat", include_str!("../../tests/data/nist/Kirby2.dat")),
        ];
        let solver = LevenbergMarquardt::new();
        for (name, text) in files {
            let mut p = NistProblem::parse(text, name).unwrap();
            for start in 1..=2 {
                let o = p.fit(&solver, start).unwrap();
                assert!(o.report.was_successful(), "{name} start {start}: {:?}", o.report.termination);
                assert!(
                    o.lre_params >= 6.0 && o.lre_rss >= 6.0,
                    "{name} start {start}: {} {}",
                    o.lre_params,
                    o.lre_rss
                );
            }
        }
        assert!(NistProblem::parse(MISRA1A, "m").unwrap().fit(&solver, 3).is_err());
    }

    #[test]
    fn malformed_files_name_the_line() {
        let bad = MISRA1A.replace("0.0001      0.0005", "x.0001      0.0005");
        let e = NistProblem::parse(&bad, "m.dat").unwrap_err();
        assert!(matches!(e, TrainError::NistFormat { line: 42, .. }), "{e}");
        let short = MISRA1A.lines().take(70).collect::<Vec<_>>().join("\n");
        assert!(NistProblem::parse(&short, "m.dat").unwrap_err().to_string().contains("Number of Observations"));
        let unknown = MISRA1A.replace("Misra1a ", "Misra9z ");
        assert!(NistProblem::parse(&unknown, "m.dat").unwrap_err().to_string().contains("unknown dataset"));
    }
}
