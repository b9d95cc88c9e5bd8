//! The pipeline: the stages in order, what each depends on, and the cache keys that let a rerun
//! skip every stage whose inputs did not change. No file I/O here: the CLI reads the files a plan
//! needs ([`referenced_files`]), passes their text in, and provides the cache ([`Cache`]).
//!
//! Planning ([`plan()`]) does every check that needs more than the scene (referenced files,
//! machine profiles, memory) before anything is computed, so a bad input never leaves
//! half-written outputs. [`run`] then runs the stages a [`Request`] asks for, in order:
//!
//! ```text
//! homogenise ──> optimise ──> pattern (both faces) ──> cam (laser, heat press) ──> embroidery ──> simulate ──> verify
//! ```
//!
//! One file per stage: [`plan`](mod@plan), [`pattern`](mod@pattern), [`cam`](mod@cam),
//! [`embroidery`](mod@embroidery), [`simulate`](mod@simulate), [`optimise`](mod@optimise),
//! [`verify`](mod@verify); [`cache`] holds the one cache interface they share.
//!
//! Cache keys are SHA-256 digests of a canonical JSON description of exactly the inputs a stage
//! depends on, plus the stage's algorithm version. Two faces with the same key share one result
//! (the C- and S-bend faces are identical, so their texture is computed once).

pub mod cache;
pub mod cam;
pub mod embroidery;
pub mod homogenise;
pub mod optimise;
pub mod pattern;
pub mod plan;
mod run;
pub mod simulate;
pub mod verify;

pub use cache::{Cache, NoCache};
pub use cam::{CamOutcome, LaserOutcome, PressOutcome, run_cam};
pub use embroidery::{EmbroideryOutcome, run_embroidery};
pub use homogenise::{LawOutcome, LawState, law_key, run_homogenisation};
pub use optimise::{
    OPTIMISATION_ALGORITHM, OptOutcome, OptState, apply_optimised, optimisation_model, optimisation_pillow,
    optimisation_warnings, run_optimisation,
};
pub use pattern::{FaceOutcome, pattern_warnings, run_patterns};
pub use plan::{FacePlan, InputDigest, Limits, Plan, Provenance, Warning, key_of, plan, referenced_files};
pub use run::{Outcomes, Request, StageCache, run};
pub use simulate::{
    OwnedDesign, SIMULATION_ALGORITHM, SimOutcome, SimState, TEXTURE_MODEL, cached_simulation, face_designs,
    outline_model_check, pillow_spec, run_simulation, simulation_warnings, solver_settings,
};
