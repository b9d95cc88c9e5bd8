//! The command line's definitions (clap): commands, their options and their help texts.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::scene::Target;

/// fspa: from a scene file to the machine files of a fabric soft pneumatic actuator.
///
/// A scene (TOML) describes the actuator: the sheet, the materials, the fibre orientation of each
/// face, the texture pitch and the machine files wanted. fspa grows a Turing-pattern texture that
/// follows the orientation field, and writes previews, data files and reports into the scene's
/// output folder. Stages whose inputs did not change since the last run are reused, not rerun.
#[derive(Debug, Parser)]
#[command(name = "fspa", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(flatten)]
    pub global: GlobalArgs,
    #[command(subcommand)]
    pub command: Command,
}

/// Options every command takes.
#[derive(Debug, Args, Clone)]
pub struct GlobalArgs {
    /// Print nothing but errors (no progress bars, no summary).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Print details of every stage (grid, time step, steps, cache keys).
    #[arg(short, long, global = true)]
    pub verbose: bool,
    /// Print a machine-readable JSON summary of what was done on standard output.
    #[arg(long, global = true)]
    pub json: bool,
}

/// Options of commands that run stages.
#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// The scene file (TOML). See samples/ for examples and docs/scene.md for every key.
    pub scene: PathBuf,
    /// Output folder (default: the scene's `output`, else `out/<name>` beside the scene).
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// Recompute every stage even when its inputs are unchanged.
    #[arg(long)]
    pub force: bool,
}

/// Input-deck formats of `fspa export`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// Abaqus / CalculiX .inp
    Inp,
}

/// A machine-file target on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TargetArg {
    /// Laser-cutter DXF and SVG of the Dyneema patches.
    Laser,
    /// Heat-press and seal layout (DXF, annotated SVG) and process record.
    Heatpress,
    /// Tatami-fill stitch files (DST, EXP), stitch preview and worksheet.
    Embroidery,
}

impl TargetArg {
    pub fn target(self) -> Target {
        match self {
            TargetArg::Laser => Target::Laser,
            TargetArg::Heatpress => Target::Heatpress,
            TargetArg::Embroidery => Target::Embroidery,
        }
    }
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run every stage the scene asks for: the texture of both faces, then every target in
    /// `fabrication.targets` (laser, heatpress).
    Run(RunArgs),
    /// Grow the Turing-pattern texture of both faces and write previews and data files.
    Pattern(RunArgs),
    /// Optimise the orientation field of the faces whose orientation is `optimise` (adjoint
    /// sensitivities, MMA) and write the field, its history and the optimised shape.
    #[command(name = "optimize", alias = "optimise")]
    Optimise(RunArgs),
    /// Make machine files: polygonise the texture (reused when unchanged) and write the target's
    /// files (`--target laser`: cut DXF/SVG; `--target heatpress`: layout and process record;
    /// `--target embroidery`: DST/EXP stitch files, preview and worksheet).
    Cam {
        #[command(flatten)]
        run: RunArgs,
        /// Which machine files to make (repeat for several).
        #[arg(short, long, required = true)]
        target: Vec<TargetArg>,
        /// Machine profile to use instead of the scene's for the (single) target: a name from
        /// machines/ or a path to a profile .toml.
        #[arg(short, long)]
        machine: Option<String>,
    },
    /// Simulate the inflation of the design (nonlinear shell model) and write the shapes, the
    /// paper's measures against pressure (CSV, SVG) and the solve report.
    Simulate {
        #[command(flatten)]
        run: RunArgs,
        /// Simulate the binarised texture as fabricated instead of the continuous field.
        #[arg(long)]
        texture: bool,
    },
    /// Check the texture as fabricated against the design it came from: simulate the continuous
    /// design, the binarised texture (on two meshes, to show it is resolved) and the paper's
    /// classical stripes at the paper's pressures; report the measures, the share of the design's
    /// performance the texture keeps, and warn when it loses too much.
    Verify(RunArgs),
    /// Write the simulation model as an input deck for another FE code (`--format inp`:
    /// Abaqus/CalculiX S6 shells, anisotropic materials, follower pressure, nonlinear steps).
    Export {
        #[command(flatten)]
        run: RunArgs,
        /// Deck format.
        #[arg(long, value_enum, default_value_t = ExportFormat::Inp)]
        format: ExportFormat,
        /// Top face only, seam held at z = 0, for designs symmetric about the mid-plane (both
        /// faces alike); a design without that symmetry is refused.
        #[arg(long, conflicts_with = "half_turn")]
        half: bool,
        /// Top face only, each seam node tied to its image across the sheet's centre line, for
        /// designs symmetric under the half turn about it (the bottom face the top's image, fibres
        /// at minus the top's angle: the +-45 degree helix); a design without it is refused.
        #[arg(long)]
        half_turn: bool,
        /// Export the binarised texture as fabricated instead of the continuous field.
        #[arg(long)]
        texture: bool,
        /// How CalculiX loads the pillow: `quasi-static` (implicit dynamics, slow ramp and hold,
        /// passes the wrinkling instabilities a static Newton stops at) or `static`.
        #[arg(long, value_enum, default_value_t = crate::export::inp::Procedure::QuasiStatic)]
        procedure: crate::export::inp::Procedure,
        /// The deck's shells: `s6` (fspa's triangles) or `s8r` (the quadrilateral cells of a
        /// rectangle's structured mesh, each of one material: converges on far coarser meshes).
        #[arg(long, value_enum, default_value_t = crate::export::inp::Element::S6)]
        element: crate::export::inp::Element,
    },
    /// Read a Tajima DST or Melco EXP stitch file (fspa's or any other) and print its statistics,
    /// or an SVG or DXF sheet outline and check it.
    Inspect {
        /// The stitch file (.dst or .exp) or outline (.svg or .dxf).
        file: PathBuf,
        /// Consecutive jump records a machine trims on (for counting DST trims).
        #[arg(long, default_value_t = 3)]
        trim_after: usize,
        /// Speed for the run-time estimate, stitches per minute.
        #[arg(long, default_value_t = 400.0)]
        speed: f64,
        /// Outline: the largest distance between a curve and its polygon, mm.
        #[arg(long, default_value_t = 0.05)]
        tolerance_mm: f64,
        /// Outline: take a drawing that states no unit as mm.
        #[arg(long)]
        assume_mm: bool,
        /// Outline: check it against this seal band width, mm.
        #[arg(long)]
        seal_band_mm: Option<f64>,
    },
    /// Check a scene (syntax, values, referenced files, machine profiles, memory) without running it.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
    },
}
