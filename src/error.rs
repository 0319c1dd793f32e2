//! Error types. Input errors name the file, the line where known, the field, its value and
//! the allowed range; the command line maps them to exit code 2.

use std::fmt;

/// A problem with user input (scene, material, grading or data file).
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// File the value came from.
    pub file: String,
    /// 1-based line, if known.
    pub line: Option<usize>,
    /// Field or column name (dotted path for nested keys).
    pub field: String,
    /// The offending value as written (or a description).
    pub value: String,
    /// What would have been accepted.
    pub allowed: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        // A value with a line break or another control character is shown escaped, so
        // that the message stays one line.
        let value: String = self
            .value
            .chars()
            .map(|c| {
                if c.is_control() {
                    c.escape_default().to_string()
                } else {
                    c.to_string()
                }
            })
            .collect();
        write!(f, ": field `{}` = {value}: {}", self.field, self.allowed)
    }
}

impl std::error::Error for InputError {}

/// Classified reasons a simulation cannot produce a result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SimFailure {
    /// Non-finite or exploding state: the time step is too large for the stiffness.
    UnstableTimeStep,
    /// Kinetic energy grew far beyond the work put in.
    EnergyBlowUp,
    /// The packing has no load-bearing bonded network.
    NoContactNetwork,
    /// The discs could not be packed to the requested porosity within the overlap tolerance.
    PackingFailed,
    /// The test was too fast for the beam: the rising branch has too few recorded points for
    /// a modulus (the load is an impact response, not a quasi-static one).
    NotQuasiStatic,
    /// The quasi-static solver found no equilibrium where the test needs one (for example
    /// at a cyclic test's trough load).
    NoStaticEquilibrium,
    /// A measured quantity (load, deflection, modulus) came out as NaN or infinite.
    NonFiniteResult,
}

impl fmt::Display for SimFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            SimFailure::UnstableTimeStep => "unstable_time_step",
            SimFailure::EnergyBlowUp => "energy_blow_up",
            SimFailure::NoContactNetwork => "no_contact_network",
            SimFailure::PackingFailed => "packing_failed",
            SimFailure::NotQuasiStatic => "not_quasi_static",
            SimFailure::NoStaticEquilibrium => "no_static_equilibrium",
            SimFailure::NonFiniteResult => "non_finite_result",
        };
        f.write_str(s)
    }
}

/// Any error of the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad user input.
    #[error("{0}")]
    Input(#[from] InputError),
    /// A simulation that stopped for a classified numerical or physical reason.
    #[error("{kind}: {message}")]
    Simulation {
        /// The class of failure.
        kind: SimFailure,
        /// Details.
        message: String,
    },
    /// File system errors.
    #[error("{path}: {source}")]
    Io {
        /// The path concerned.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A figure could not be drawn (plot back-end).
    #[error("figure: {0}")]
    Plot(String),
    /// A result could not be written or read as JSON.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A scene could not be written as TOML.
    #[error("TOML: {0}")]
    Toml(#[from] toml::ser::Error),
    /// A table could not be built from data files (polars).
    #[error("{file}: {message}")]
    Table {
        /// The data file.
        file: String,
        /// What polars reported.
        message: String,
    },
    /// The worker threads could not be started.
    #[error("cannot start {threads} worker threads: {message}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// What the thread pool reported.
        message: String,
    },
    /// A stored record (run database, cache) is not what this version wrote.
    #[error("{file}: {message}")]
    Record {
        /// The file holding it.
        file: String,
        /// What is wrong with it.
        message: String,
    },
    /// A fault of the program itself (a poisoned lock, a call with the wrong kind of
    /// scene): a bug to report, not something the input can fix.
    #[error("internal error: {0}")]
    Internal(String),
    /// A calibration search cannot go on (too few feasible points for a surrogate).
    #[error("calibration: {0}")]
    Search(String),
    /// A benchmark child process failed.
    #[error("benchmark: {0}")]
    Bench(String),
    /// Every run a command made failed: it has no result to report.
    #[error("{0}")]
    Failed(String),
    /// A batch scheduler (Slurm) refused a job, or tasks of a job array left no result.
    #[error("slurm: {0}")]
    Cluster(String),
}

impl Error {
    /// Wraps an I/O error with its path.
    pub fn io(path: impl AsRef<std::path::Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().display().to_string(),
            source,
        }
    }

    /// A classified simulation failure.
    pub fn sim(kind: SimFailure, message: impl Into<String>) -> Self {
        Error::Simulation {
            kind,
            message: message.into(),
        }
    }

    /// True for errors caused by user input (exit code 2).
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input(_))
    }

    /// An internal fault (a bug): a poisoned lock or a call that breaks the library's
    /// contract.
    pub fn internal(what: impl Into<String>) -> Self {
        Error::Internal(what.into())
    }
}

/// Result alias of the library.
pub type Result<T> = std::result::Result<T, Error>;
