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
    /// The identification cannot be run on this input.
    #[error("identification: {0}")]
    Identification(String),
    /// Reading or writing a file failed.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The simulated robot diverged or did not settle.
    #[error("simulation: {0}")]
    Simulation(String),
    /// A numerical kernel failed (e.g. an SVD did not converge).
    #[error("numerics: {0}")]
    Numerics(String),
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
    /// An I/O error on `file`.
    pub fn io(file: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            file: file.into(),
            source,
        }
    }
}
