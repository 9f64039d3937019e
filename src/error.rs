//! Error types of the library. The CLI wraps them with `anyhow`.

use thiserror::Error;

/// Everything that can go wrong in calbench's library code.
///
/// Every variant carries enough context (file, line, column, key) for a
/// one-line message that tells the user what to fix.
#[derive(Debug, Error)]
pub enum Error {
    /// A robot description (TOML or URDF) is malformed or not modelable.
    #[error("{file}: {message}")]
    Description {
        /// The file that holds the description (or `<memory>`).
        file: String,
        /// What is wrong, naming the key or joint.
        message: String,
    },
    /// A measurement file is malformed.
    #[error("{file}:{line}: {message}")]
    Data {
        /// The CSV file.
        file: String,
        /// 1-based line number (the header is line 1); 0 for the whole file.
        line: usize,
        /// What is wrong, naming the column.
        message: String,
    },
    /// A command-line option or setting has a value that is not one of its
    /// choices (the message names the option).
    #[error("{0}")]
    Option(String),
    /// An argument of the front door ([`crate::api`]) has the wrong shape or
    /// a value that is not finite (the message names the argument).
    #[error("{0}")]
    Input(String),
    /// The identification cannot be run on this input.
    #[error("identification: {0}")]
    Identification(String),
    /// The identification ran and its result was refused as implausible (a
    /// correction far beyond what a tolerance explains): a failed
    /// calibration, reported as such (`report.json` marked failed).
    #[error("identification: {0}")]
    Refused(String),
    /// Reading or writing a file failed. The OS error is part of the
    /// message, not a separate cause, so it is printed once.
    #[error("{file}: {error}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        error: std::io::Error,
    },
    /// The stored results of a run (shards, their manifests, the progress of
    /// an interrupted run) do not fit together or cannot be read.
    #[error("{file}: {message}")]
    Run {
        /// The directory or file.
        file: String,
        /// What does not fit.
        message: String,
    },
    /// The simulated robot diverged or did not settle.
    #[error("simulation: {0}")]
    Simulation(String),
    /// The model cannot do what was asked of it: an inverse kinematics
    /// without a solution, a closed form that does not apply, a singular
    /// gear matrix (the message says which).
    #[error("model: {0}")]
    Model(String),
    /// Off-line compensation failed.
    #[error("compensation: {0}")]
    Compensation(String),
    /// An output (JSON, SVG) could not be rendered.
    #[error("output: {0}")]
    Output(String),
    /// The worker threads could not be started.
    #[error("thread pool: {0}")]
    Threads(String),
    /// A numerical kernel failed (e.g. an SVD did not converge).
    #[error("numerics: {0}")]
    Numerics(String),
    /// The caller asked the work to stop ([`crate::watch::Watch::cancelled`]):
    /// it stopped between two units of work, nothing was written.
    #[error("interrupted: {0}")]
    Cancelled(String),
    /// An error of one part of a larger input (a campaign's cell): `what:
    /// the error`.
    #[error("{what}: {inner}")]
    Within {
        /// The part (e.g. `campaign F cell c0`).
        what: String,
        /// The part's error (printed in this one's message, not as a
        /// separate cause, so it is printed once).
        inner: Box<Error>,
    },
}

/// Result alias for calbench.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A description error for `file`.
    pub fn description(file: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Description {
            file: file.into(),
            message: message.into(),
        }
    }
    /// A data error at `file:line`.
    pub fn data(file: impl Into<String>, line: usize, message: impl Into<String>) -> Self {
        Error::Data {
            file: file.into(),
            line,
            message: message.into(),
        }
    }
    /// The same error, its message prefixed with `what` (e.g. `robot 3`):
    /// the kind is kept.
    pub fn context(self, what: &str) -> Self {
        match self {
            Error::Description { file, message } => Error::Description {
                file,
                message: format!("{what}: {message}"),
            },
            Error::Data {
                file,
                line,
                message,
            } => Error::Data {
                file,
                line,
                message: format!("{what}: {message}"),
            },
            Error::Option(m) => Error::Option(format!("{what}: {m}")),
            Error::Input(m) => Error::Input(format!("{what}: {m}")),
            Error::Identification(m) => Error::Identification(format!("{what}: {m}")),
            Error::Refused(m) => Error::Refused(format!("{what}: {m}")),
            Error::Io { file, error } => Error::Io {
                file: format!("{what}: {file}"),
                error,
            },
            Error::Run { file, message } => Error::Run {
                file,
                message: format!("{what}: {message}"),
            },
            Error::Simulation(m) => Error::Simulation(format!("{what}: {m}")),
            Error::Model(m) => Error::Model(format!("{what}: {m}")),
            Error::Compensation(m) => Error::Compensation(format!("{what}: {m}")),
            Error::Output(m) => Error::Output(format!("{what}: {m}")),
            Error::Threads(m) => Error::Threads(format!("{what}: {m}")),
            Error::Numerics(m) => Error::Numerics(format!("{what}: {m}")),
            Error::Cancelled(m) => Error::Cancelled(format!("{what}: {m}")),
            Error::Within { what: w, inner } => Error::Within {
                what: format!("{what}: {w}"),
                inner,
            },
        }
    }

    /// `e` as the error of part `what` of a larger input.
    pub fn within(what: impl Into<String>, e: Error) -> Self {
        Error::Within {
            what: what.into(),
            inner: Box::new(e),
        }
    }

    /// The innermost error (through [`Error::Within`]): what kind of error
    /// it is.
    pub fn innermost(&self) -> &Error {
        match self {
            Error::Within { inner, .. } => inner.innermost(),
            e => e,
        }
    }

    /// A run-results error on `file`.
    pub fn run(file: impl std::fmt::Display, message: impl Into<String>) -> Self {
        Error::Run {
            file: file.to_string(),
            message: message.into(),
        }
    }

    /// An I/O error on `file`.
    pub fn io(file: impl Into<String>, error: std::io::Error) -> Self {
        Error::Io {
            file: file.into(),
            error,
        }
    }
}
