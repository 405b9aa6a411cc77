//! The CLI's error: its one-line message and, from its kind, the exit
//! status.
//!
//! There is deliberately no `From<String>` (or from any library error):
//! every place that can fail says which kind its failure is, with
//! [`ResultExt::or_input`] or [`ResultExt::or_run`], or by matching the
//! library error's variants.

use std::fmt;

/// What went wrong, and so the exit status.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CliError {
    /// Exit status 2: the user must fix how the command was called or what it
    /// was given (an invalid flag value, an input file that cannot be read
    /// or parsed, a model and samples that do not fit together, an output
    /// path in a missing directory, a request the data cannot satisfy such as
    /// a network with more weights than a leaf has samples).
    Input(String),
    /// Exit status 1: the run failed after its inputs were accepted (training
    /// or a render failing, writing an output file or stdout failing, the GPU
    /// failing).
    Run(String),
}

/// `Result` with [`CliError`].
pub type CliResult<T> = Result<T, CliError>;

impl CliError {
    /// Exit status of [`CliError::Input`], as clap's own usage errors.
    pub const INPUT_STATUS: u8 = 2;
    /// Exit status of [`CliError::Run`].
    pub const RUN_STATUS: u8 = 1;

    /// An input error.
    pub fn input(message: impl Into<String>) -> Self {
        CliError::Input(message.into())
    }

    /// A run-time failure.
    pub fn run(message: impl Into<String>) -> Self {
        CliError::Run(message.into())
    }

    /// The process exit status for this error.
    pub fn status(&self) -> u8 {
        match self {
            CliError::Input(_) => Self::INPUT_STATUS,
            CliError::Run(_) => Self::RUN_STATUS,
        }
    }

    /// The message, on one line.
    pub fn message(&self) -> String {
        match self {
            CliError::Input(m) | CliError::Run(m) => m.replace('\n', " "),
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message())
    }
}

/// Classifies any displayable error at the place it arises.
pub trait ResultExt<T> {
    /// The error as [`CliError::Input`] (exit status 2).
    fn or_input(self) -> CliResult<T>;
    /// The error as [`CliError::Run`] (exit status 1).
    fn or_run(self) -> CliResult<T>;
}

impl<T, E: fmt::Display> ResultExt<T> for Result<T, E> {
    fn or_input(self) -> CliResult<T> {
        self.map_err(|e| CliError::Input(e.to_string()))
    }

    fn or_run(self) -> CliResult<T> {
        self.map_err(|e| CliError::Run(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_give_the_documented_statuses() {
        assert_eq!(CliError::input("x").status(), 2);
        assert_eq!(CliError::run("x").status(), 1);
        let e: CliResult<()> = Err::<(), _>("bad\nvalue").or_input();
        assert_eq!(e, Err(CliError::Input("bad\nvalue".into())));
        assert_eq!(e.unwrap_err().message(), "bad value");
        let e = Err::<(), _>(std::fmt::Error).or_run().unwrap_err();
        assert_eq!(e.status(), 1);
        assert_eq!(e.to_string(), std::fmt::Error.to_string());
    }
}
