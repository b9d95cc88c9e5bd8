//! Typed errors, one enum per concern, gathered in [`Error`].
//!
//! Every error names what went wrong in the user's terms (the file, the field, the value) and says
//! how to fix it. Stages return their own error type; the CLI maps [`Error::exit_code`] to the
//! process exit status:
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | an input/output failure (a file could not be read or written) |
//! | 2 | bad input: a scene, an orientation file or a machine profile that fails validation |
//! | 3 | a numerical stage could not produce a trustworthy result |
//! | 4 | the scene asks for a capability this version does not have |

use std::fmt;
use std::path::PathBuf;

pub use crate::cam::CamError;
pub use crate::field::FieldError;
pub use crate::machine::MachineError;
pub use crate::pattern::PatternError;
pub use crate::scene::SceneError;

/// One problem found while validating a user file: the field, what is wrong, and the fix.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Dotted path of the offending field, e.g. `sheet.length_mm`.
    pub field: String,
    /// What is wrong with the value given.
    pub problem: String,
    /// What to write instead.
    pub fix: String,
}

impl Problem {
    pub fn new(field: impl Into<String>, problem: impl Into<String>, fix: impl Into<String>) -> Self {
        Self { field: field.into(), problem: problem.into(), fix: fix.into() }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}. Fix: {}", self.field, self.problem, self.fix)
    }
}

/// A list of problems, displayed one per line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Problems(pub Vec<Problem>);

impl Problems {
    pub fn push(&mut self, field: impl Into<String>, problem: impl Into<String>, fix: impl Into<String>) {
        self.0.push(Problem::new(field, problem, fix));
    }
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    pub fn len(&self) -> usize {
        self.0.len()
    }
}

impl fmt::Display for Problems {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "  - {p}")?;
        }
        Ok(())
    }
}

/// A file could not be read or written.
#[derive(Debug, thiserror::Error)]
#[error("cannot {action} {}: {source}", path.display())]
pub struct IoError {
    pub action: &'static str,
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

impl IoError {
    pub fn new(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self { action, path: path.into(), source }
    }
}

/// Everything that can stop an fspa command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Machine(#[from] MachineError),
    #[error(transparent)]
    Field(#[from] FieldError),
    #[error(transparent)]
    Pattern(#[from] PatternError),
    #[error(transparent)]
    Cam(#[from] CamError),
    #[error(transparent)]
    StitchFile(#[from] crate::export::stitches::StitchFileError),
    #[error(transparent)]
    Simulation(#[from] crate::fem::SolveError),
    #[error(transparent)]
    Optimisation(#[from] crate::optimize::OptimiseError),
    #[error(transparent)]
    Io(#[from] IoError),
    /// The scene asks for a stage this version of fspa does not contain.
    #[error("{what} is not available in this version of fspa. Fix: {fix}")]
    Unavailable { what: String, fix: String },
}

impl Error {
    /// The process exit status for this error (see the module documentation).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Io(_) => 1,
            Error::Scene(SceneError::Read { .. }) | Error::Field(FieldError::Read { .. }) => 1,
            Error::Scene(_) | Error::Machine(_) | Error::Field(_) => 2,
            Error::Pattern(e) if e.is_input_error() => 2,
            Error::Pattern(_) => 3,
            Error::Cam(_) => 2,
            Error::StitchFile(_) => 2,
            Error::Simulation(_) | Error::Optimisation(_) => 3,
            Error::Unavailable { .. } => 4,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
