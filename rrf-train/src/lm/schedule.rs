//! Damping-parameter schedules: how λ changes between trial steps.

/// The smallest damping a schedule uses, so that repeated decreases cannot
/// reach 0 (from which multiplication could never recover).
pub(crate) const LAMBDA_MIN: f64 = 1e-290;

/// How the damping parameter λ moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Schedule {
    /// Marquardt (1963), "An algorithm for least-squares estimation of
    /// nonlinear parameters", SIAM J. Appl. Math. 11(2), doi:10.1137/0111030,
    /// as in DESIGN §1: try `λ/ν`, then `λ`; if both increase the cost,
    /// multiply λ by ν until it decreases. The λ of the accepted trial is
    /// kept.
    Marquardt {
        /// Factor ν > 1 (default 10).
        nu: f64,
    },
    /// MATLAB `trainlm` (Hagan & Menhaj 1994, "Training feedforward networks
    /// with the Marquardt algorithm", IEEE Trans. Neural Networks 5(6),
    /// doi:10.1109/72.329697): try μ; on failure multiply by `increase`
    /// until the cost decreases; after success multiply by `decrease`.
    Trainlm {
        /// Factor applied after an accepted step (`mu_dec`, default 0.1).
        decrease: f64,
        /// Factor applied after a rejected trial (`mu_inc`, default 10).
        increase: f64,
    },
    /// Nielsen (1999), "Damping parameter in Marquardt's method", IMM-REP
    /// 1999-05, DTU: with the gain ratio ρ = actual / predicted reduction,
    /// accept when ρ > 0 and set `λ ← λ·max(1/3, 1 − (2ρ − 1)³)`, `ν ← 2`;
    /// otherwise `λ ← λ·ν`, `ν ← 2ν`.
    Nielsen,
}

impl Default for Schedule {
    fn default() -> Self {
        Schedule::Marquardt { nu: 10.0 }
    }
}

impl Schedule {
    /// MATLAB `trainlm`'s factors.
    pub const TRAINLM: Schedule = Schedule::Trainlm { decrease: 0.1, increase: 10.0 };

    /// A short name for tables and file names.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Schedule::Marquardt { .. } => "marquardt",
            Schedule::Trainlm { .. } => "trainlm",
            Schedule::Nielsen => "nielsen",
        }
    }
}

/// The running state of a schedule over one fit.
#[derive(Debug, Clone)]
pub(crate) struct ScheduleState {
    schedule: Schedule,
    /// λ carried between iterations.
    lambda: f64,
    /// λ of the current trial.
    trial: f64,
    /// Trials so far in this iteration.
    stage: usize,
    /// Nielsen's ν.
    nu: f64,
}

impl ScheduleState {
    pub(crate) fn new(schedule: Schedule, lambda: f64) -> Self {
        Self { schedule, lambda, trial: lambda, stage: 0, nu: 2.0 }
    }

    /// λ carried to the next iteration.
    pub(crate) fn lambda(&self) -> f64 {
        self.lambda
    }

    /// λ of the first trial of an iteration.
    pub(crate) fn begin(&mut self) -> f64 {
        self.stage = 0;
        self.trial = match self.schedule {
            Schedule::Marquardt { nu } => self.lambda / nu,
            Schedule::Trainlm { .. } | Schedule::Nielsen => self.lambda,
        }
        .max(LAMBDA_MIN);
        self.trial
    }

    /// λ of the next trial after a rejected one.
    pub(crate) fn rejected(&mut self) -> f64 {
        self.stage += 1;
        self.trial = match self.schedule {
            Schedule::Marquardt { nu } => {
                if self.stage == 1 {
                    self.lambda.max(self.trial * nu)
                } else {
                    self.trial * nu
                }
            }
            Schedule::Trainlm { increase, .. } => self.trial * increase,
            Schedule::Nielsen => {
                let t = self.trial * self.nu;
                self.nu *= 2.0;
                t
            }
        };
        self.trial
    }

    /// Updates λ after the current trial was accepted with gain ratio `rho`.
    pub(crate) fn accepted(&mut self, rho: f64) {
        self.lambda = match self.schedule {
            Schedule::Marquardt { .. } => self.trial,
            Schedule::Trainlm { decrease, .. } => self.trial * decrease,
            Schedule::Nielsen => {
                self.nu = 2.0;
                let r = 2.0 * rho.clamp(0.0, 1.0) - 1.0;
                self.trial * (1.0 / 3.0f64).max(1.0 - r * r * r)
            }
        }
        .max(LAMBDA_MIN);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marquardt_tries_lambda_over_nu_then_lambda_then_grows() {
        let mut s = ScheduleState::new(Schedule::default(), 1.0);
        assert_eq!(s.begin(), 0.1);
        assert_eq!(s.rejected(), 1.0);
        assert_eq!(s.rejected(), 10.0);
        assert_eq!(s.rejected(), 100.0);
        s.accepted(0.5);
        assert_eq!(s.lambda(), 100.0);
        assert_eq!(s.begin(), 10.0);
        s.accepted(0.5);
        assert_eq!(s.lambda(), 10.0);
    }

    #[test]
    fn trainlm_matches_matlab() {
        let mut s = ScheduleState::new(Schedule::TRAINLM, 1e-3);
        assert_eq!(s.begin(), 1e-3);
        assert_eq!(s.rejected(), 1e-2);
        s.accepted(1.0);
        assert!((s.lambda() - 1e-3).abs() < 1e-18);
    }

    #[test]
    fn nielsen_grows_geometrically_and_shrinks_by_at_most_three() {
        let mut s = ScheduleState::new(Schedule::Nielsen, 1.0);
        assert_eq!(s.begin(), 1.0);
        assert_eq!(s.rejected(), 2.0);
        assert_eq!(s.rejected(), 8.0);
        s.accepted(1.0);
        assert!((s.lambda() - 8.0 / 3.0).abs() < 1e-15);
        s.begin();
        s.accepted(0.5);
        assert!((s.lambda() - 8.0 / 3.0).abs() < 1e-15);
        assert_eq!(s.rejected(), 16.0 / 3.0);
    }
}
