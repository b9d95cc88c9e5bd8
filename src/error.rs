//! [`Error`]: every error that can stop an fspa command, one variant per stage that raises it.
//!
//! Each stage owns its error type (the scene's [`SceneError`], the solver's
//! [`crate::fem::SolveError`], ...) and names what went wrong in the user's terms: the file, the
//! field, the value, and how to fix it. This module only gathers them, so it sits above the
//! stages; the vocabulary they share sits below them ([`crate::problem`], [`crate::io`]).
//! What an error means to the process (its exit code) is decided at the command-line boundary,
//! in [`crate::cli`].

pub use crate::cam::CamError;
pub use crate::field::FieldError;
pub use crate::io::IoError;
pub use crate::machine::MachineError;
pub use crate::pattern::PatternError;
pub use crate::scene::SceneError;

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
    StitchFile(#[from] crate::stitchfile::StitchFileError),
    #[error(transparent)]
    Outline(#[from] crate::outline::OutlineError),
    #[error(transparent)]
    Simulation(#[from] crate::fem::SolveError),
    #[error(transparent)]
    Homogenise(#[from] crate::homogenise::HomogeniseError),
    #[error(transparent)]
    Optimisation(#[from] crate::optimise::OptimiseError),
    #[error(transparent)]
    Io(#[from] IoError),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
