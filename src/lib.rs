//! fspa: a fabrication toolchain for fabric soft pneumatic actuators whose motion is programmed
//! by a Turing-pattern texture.
//!
//! The pipeline runs stages as functions between typed artifacts:
//!
//! ```text
//! Scene ──plan──> Plan ──pattern──> FacePattern (per face) ──cam──> FacePatches ──layout──> SheetLayout
//!                                                                        └──> LaserJob, Drawing ──> DXF, SVG
//! ```
//!
//! * [`scene`] — the versioned, strictly checked scene schema;
//! * [`machine`] — machine and thread profiles (`machines/*.toml`);
//! * [`field`] — orientation tensor fields and their file formats;
//! * [`pattern`] — anisotropic reaction-diffusion, binarisation and texture metrics;
//! * [`contour`], [`geom`], [`offset`] — level-set tracing, polygons, Clipper2 booleans/offsets;
//! * [`cam`] — manufacturable patches and the laser's cut plan; [`layout`] — the heat-press sheet;
//! * [`stitch`] — tatami fill planning for the embroidery target (DST/EXP in [`export`]);
//! * [`pipeline`] — planning, cache keys, stage order (no I/O);
//! * [`export`] — file formats as pure functions to bytes (one writer trait for drawings);
//! * [`cli`] — the `fspa` command, the only module that touches files.
//!
//! Units: millimetres, radians inside (degrees at file boundaries), kPa and MPa; x along the
//! actuator, y across it, y up, seen from the top face ([`units`]).

pub mod cam;
pub mod cli;
pub mod contour;
pub mod error;
pub mod export;
pub mod fem;
pub mod field;
pub mod geom;
pub mod homogenise;
pub mod io;
pub mod laser;
pub mod layout;
pub mod machine;
pub mod material;
pub mod mesh;
pub mod numerics;
pub mod offset;
pub mod optimise;
pub mod outline;
pub mod pattern;
pub mod pipeline;
pub mod problem;
pub mod progress;
pub mod scene;
pub mod stitch;
pub mod stitchfile;
pub mod units;

pub use error::{Error, Result};
