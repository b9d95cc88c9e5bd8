//! The scene document's types: one struct per TOML section, every field with its unit in the
//! name and its default documented where it is defined (and in docs/scene.md). Strict: unknown
//! keys are refused (`deny_unknown_fields`). Stage settings that a stage owns (the pattern's
//! `[pattern]`, the constituents of `[materials]`) are embedded from that stage.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::fem::pillow::{Membrane, ShellModel};
use crate::material::{Material, Micromechanics};
use crate::mesh::FaceDiagonals;
use crate::pattern::PatternSettings;

use super::MaterialPreset;

/// The whole scene, as written by the user (defaults filled in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Schema version; must be 1.
    pub version: i64,
    /// Name used in reports and in machine-file headers. Default: the scene file's stem.
    #[serde(default)]
    pub name: Option<String>,
    /// Output folder, relative to the scene file. Default: `out/<name>` next to the scene file.
    #[serde(default)]
    pub output: Option<PathBuf>,
    /// The flat sheet of one face of the actuator.
    pub sheet: Sheet,
    /// The stiff and soft materials.
    #[serde(default)]
    pub materials: Materials,
    /// Where the fibre orientation field of each face comes from.
    pub orientation: Orientation,
    /// Settings of the Turing-pattern stage.
    #[serde(default)]
    pub pattern: PatternSettings,
    /// Which machine files to produce, and with which machine profiles.
    #[serde(default)]
    pub fabrication: Fabrication,
    /// Settings of the geometry and machine-file stages.
    #[serde(default)]
    pub cam: CamSettings,
    /// Settings of the embroidery target (the thread and machine come from their profiles).
    #[serde(default)]
    pub embroidery: EmbroiderySettings,
    /// The inflation simulation; when present, `fspa run` simulates the design too.
    #[serde(default)]
    pub simulation: Option<SimulationSettings>,
    /// The orientation optimisation; needed when a face's orientation is `optimise`.
    #[serde(default, alias = "optimization")]
    pub optimisation: Option<OptimisationSettings>,
    /// Settings of `fspa verify` (the texture as fabricated against the continuous design and
    /// the classical stripes); when present, `fspa run` verifies too. `fspa verify` without it
    /// uses the defaults.
    #[serde(default)]
    pub verify: Option<VerifySettings>,
    /// How the texture law (`materials.micromechanics = "texture"`) is measured: the cell and the
    /// strengths. Defaults when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub homogenise: Option<crate::homogenise::CellSettings>,
}

/// The classical stripe design `fspa verify` compares against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Baseline {
    /// From the objective: `c-bend` for the C-bend, `twist` for twisting, none otherwise; for a
    /// scene without optimisation, `c-bend` when its bottom face is bare, `twist` otherwise.
    #[default]
    Auto,
    /// Transverse stripes on the top face, bare bottom face (the paper's C-bend baseline).
    CBend,
    /// Stripes at +45 degrees on the top face and -45 on the bottom (the paper's twisting baseline).
    Twist,
    /// No baseline.
    None,
}

/// How `fspa verify` starts the textured pillows' solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum VerifyStart {
    /// Coarsest mesh first, each finer mesh started at every pressure from the next coarser
    /// one's equilibrium (the stripes from the texture's), load stepping only where Newton does
    /// not converge from there. Faster where it converges, but a textured pillow has several
    /// equilibria and the one reached this way need not be the load path's (BENCHMARKS.md).
    Nested,
    /// As `Nested`, with the coarsest texture started from the continuous design's equilibrium:
    /// whether the texture holds the shape its design inflates to. Where the load path from the
    /// flat sheet crawls or stops (samples/trefoil.toml's texture), this one can reach the
    /// pressures, but it answers another question and can reach another equilibrium
    /// (BENCHMARKS.md, "Newton on the textured trefoil").
    Design,
    /// Every case load-stepped from the flat sheet, as the actuator is inflated.
    #[default]
    Flat,
}

/// Settings of `fspa verify`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VerifySettings {
    /// Pressures, kPa. Default: the paper's, 27/41/55 (bending) or 34/48/62 (twisting).
    pub pressures_kpa: Option<Vec<f64>>,
    /// Classical design to compare with. Default `auto`.
    pub baseline: Baseline,
    /// Triangle size of the textured pillows' mesh, mm. Default: a quarter of `pattern.pitch_mm`
    /// (two triangles across a stripe); a mesh twice as coarse is run too, to show the result
    /// does not depend on it.
    pub texture_mesh_mm: Option<f64>,
    /// Smallest triangle along the texture's edges, mm: the textured meshes are refined toward
    /// every stiff/soft interface down to this size (the check meshes to two and four times it).
    /// Default: a sixteenth of `pattern.pitch_mm`; equal to `texture_mesh_mm`: no refinement.
    pub texture_edge_mm: Option<f64>,
    /// Warn when the texture keeps less than this share of the continuous design's performance.
    /// Default 0.8.
    pub min_retention: f64,
    /// Warn when the textured result's estimated discretisation error (from its three meshes)
    /// exceeds this share of the larger of it and the continuous design's. Default 0.1.
    pub max_mesh_error: f64,
    /// How the textured solves start. Default `nested`.
    pub start: VerifyStart,
}

impl Default for VerifySettings {
    fn default() -> Self {
        Self {
            pressures_kpa: None,
            baseline: Baseline::Auto,
            texture_mesh_mm: None,
            texture_edge_mm: None,
            min_retention: 0.8,
            max_mesh_error: 0.1,
            start: VerifyStart::Flat,
        }
    }
}

/// What the optimiser asks of the inflated pillow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectiveKind {
    /// Bring the two end edges together (the paper's C-bend).
    #[default]
    CBend,
    /// Deflect the points at one and two thirds of the length to opposite sides, keeping the
    /// free end on the axis (the paper's S-bend).
    SBend,
    /// Turn the free end about the axis, the start end clamped (the paper's twisting case).
    Twist,
    /// Move chosen points to chosen displacements (`optimisation.targets`).
    Targets,
    /// Bend by `optimisation.bend_deg` about `optimisation.bend_axis` (the bend angle of
    /// [`crate::fem::measures::BendChords`]).
    Bend,
}

impl ObjectiveKind {
    pub fn name(self) -> &'static str {
        match self {
            ObjectiveKind::CBend => "c-bend",
            ObjectiveKind::SBend => "s-bend",
            ObjectiveKind::Twist => "twist",
            ObjectiveKind::Targets => "targets",
            ObjectiveKind::Bend => "bend",
        }
    }
}

/// An axis of the sheet's frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Axis {
    X,
    Y,
    #[default]
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// One point of the target-points objective.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetPoint {
    /// Where the point is on the flat sheet, mm from the sheet corner (the nearest mesh node is used).
    pub at_mm: [f64; 2],
    /// Which face the point is on. Default top.
    #[serde(default = "top_face")]
    pub face: crate::field::Face,
    /// The wanted displacement after inflation, mm.
    pub displacement_mm: [f64; 3],
    /// Weight of each component (0 leaves that component free). Default [1, 1, 1].
    #[serde(default = "unit_weights")]
    pub weights: [f64; 3],
}

fn top_face() -> crate::field::Face {
    crate::field::Face::Top
}
fn unit_weights() -> [f64; 3] {
    [1.0, 1.0, 1.0]
}

/// Settings of the orientation optimisation. The shell model (mesh, bending, tolerances, and
/// the support for the C- and S-bend) comes from `[simulation]` (its defaults when absent); the
/// twist is always optimised with the start end clamped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimisationSettings {
    /// What to optimise for. Default `c-bend`.
    pub objective: ObjectiveKind,
    /// Pressures the objective is evaluated at (summed), kPa. Default [41].
    pub pressures_kpa: Vec<f64>,
    /// The S-bend's deflection direction: `z` (out of the sheet's plane) or `y` (in it, for
    /// faces tied by symmetry). Default `z`.
    pub deflection_axis: Axis,
    /// The S-bend's wanted deflection of the third points, mm. Default: a tenth of the length.
    pub deflection_mm: Option<f64>,
    /// The wanted twist of the free end, degrees (positive: counter-clockwise seen from the free
    /// end). Default 90.
    pub twist_deg: f64,
    /// The points of the `targets` objective.
    pub targets: Vec<TargetPoint>,
    /// The `bend` objective's wanted bend angle, degrees, positive toward the top face (about
    /// y) or toward +y (about z). Default 90.
    pub bend_deg: f64,
    /// The axis the `bend` objective bends about: `y` (out of the sheet's plane, the paper's C)
    /// or `z` (in it). Default `y`.
    pub bend_axis: Axis,
    /// Radius of the linear (hat) smoothing filter of the design, mm. Default: `pattern.pitch_mm`.
    pub filter_radius_mm: Option<f64>,
    /// Spacing of the design grid, mm. Default: `simulation.mesh_size_mm`.
    pub design_spacing_mm: Option<f64>,
    /// Starting fibre angle of the top and bottom faces, degrees. Default by objective:
    /// c-bend and s-bend [60, 30], twist [20, -20], targets [0, 0].
    pub initial_angle_deg: Option<[f64; 2]>,
    /// Starting alignment |v|^2 (the trace of the orientation tensor), 0..1. Default 0.5.
    pub initial_strength: f64,
    /// Most design iterations. Default 40.
    pub max_iterations: usize,
    /// MMA move limit, a share of each variable's range [-1, 1]. Default 0.1.
    pub move_limit: f64,
    /// Stop when the objective changed by less than this share over the last five iterations.
    /// Default 1e-3.
    pub tolerance: f64,
    /// Rounds of output space mapping (bend and twist objectives): after each optimisation the
    /// optimised field is grown into its texture, the textured pillow is solved, and the
    /// optimiser's target is shifted by the difference between the texture's and the
    /// continuous design's angle at the highest design pressure. Default 0 (none), at most 5.
    #[serde(skip_serializing_if = "is_zero")]
    pub space_mapping_rounds: usize,
    /// Smallest triangle of the space mapping's textured pillow toward the patches' edges, mm.
    /// Default `pattern.pitch_mm / 8`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub space_mapping_edge_mm: Option<f64>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl Default for OptimisationSettings {
    fn default() -> Self {
        Self {
            objective: ObjectiveKind::CBend,
            pressures_kpa: vec![41.0],
            deflection_axis: Axis::Z,
            deflection_mm: None,
            twist_deg: 90.0,
            targets: Vec::new(),
            bend_deg: 90.0,
            bend_axis: Axis::Y,
            filter_radius_mm: None,
            design_spacing_mm: None,
            initial_angle_deg: None,
            initial_strength: 0.5,
            max_iterations: 40,
            move_limit: 0.1,
            tolerance: 1e-3,
            space_mapping_rounds: 0,
            space_mapping_edge_mm: None,
        }
    }
}

impl OptimisationSettings {
    /// The starting angles of the top and bottom faces, degrees.
    pub fn initial_angles(&self) -> [f64; 2] {
        self.initial_angle_deg.unwrap_or(match self.objective {
            ObjectiveKind::CBend | ObjectiveKind::SBend | ObjectiveKind::Bend => [60.0, 30.0],
            ObjectiveKind::Twist => [20.0, -20.0],
            ObjectiveKind::Targets => [0.0, 0.0],
        })
    }
}

/// How the simulated pillow is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SimBoundary {
    /// Free (rigid motions removed by a 3-2-1 support at three seam corners).
    #[default]
    Free,
    /// The valve end (x = 0) clamped over the seal band, as for the twisting case.
    ClampedStart,
}

/// Which version of the design the simulation sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SimDesign {
    /// The homogenised composite along the orientation field (the optimiser's model).
    #[default]
    Continuous,
    /// The binarised texture as fabricated: stiff or soft per triangle.
    Texture,
}

/// The Newton solver's strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SolverStrategy {
    /// Each target pressure in one increment from the last equilibrium (the first from the
    /// bumped flat sheet), halved only where Newton does not converge; backtracking along a step
    /// that raises the energy before raising the damping, and the damping that cured an
    /// indefinite tangent kept for two more steps.
    #[default]
    Default,
    /// The default's Newton on a load path of small increments (`initial_step_kpa`, grown to
    /// at most `max_step_kpa`), for comparison (BENCHMARKS.md).
    Stepped,
    /// The solver before the line search and the damping hold (damping only, small
    /// increments), for comparison (BENCHMARKS.md).
    Previous,
    /// The default without nonlinear elimination (a full step that raises the energy is only
    /// cut back), for comparison (BENCHMARKS.md).
    NoElimination,
    /// The default with, on a clamped textured pillow, the part of each step that twists the
    /// pillow progressively beyond the clamp taken as the exact rotations (BENCHMARKS.md, "The
    /// pillow's twist as a rotation").
    Twist,
}

/// Where the inflation's Newton solves start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SimStart {
    /// `coarse` for a continuous design, `flat` for a binarised texture (which can have several
    /// equilibria at a pressure, and the load path from the flat sheet is the actuator's).
    #[default]
    Auto,
    /// Every pressure reached by the load path from the flat sheet.
    Flat,
    /// Each pressure started from the equilibrium on a mesh three times as coarse (itself
    /// started so while the sheet stays resolved), from the flat sheet where Newton does not
    /// converge from there ([`crate::fem::levels`]).
    Coarse,
}

impl SimStart {
    /// Whether a solve of this design starts from the coarser meshes.
    pub fn coarse(self, design: SimDesign) -> bool {
        match self {
            SimStart::Auto => design == SimDesign::Continuous,
            SimStart::Flat => false,
            SimStart::Coarse => true,
        }
    }
}

/// Settings of the inflation simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSettings {
    /// Triangle size of the shell mesh, mm. Default 5.
    pub mesh_size_mm: f64,
    /// Pressures to report, kPa (the solver steps through them in order). Default [10, 20, 30].
    pub pressures_kpa: Vec<f64>,
    /// Support. Default `free`.
    pub boundary: SimBoundary,
    /// Continuous field or binarised texture. Default `continuous`.
    pub design: SimDesign,
    /// With `design = "texture"`: refine the mesh toward the texture's edges down to triangles
    /// of this size, mm. Default: none (the uniform mesh).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub texture_edge_mm: Option<f64>,
    /// The faces' physics: `fabric` (a tension-field membrane, bending from the materials'
    /// rigidities) or `shell` (the thin shells CalculiX solves: full membrane stiffness in
    /// compression, plate bending `t^3/12 Q` of the rotated material). Default `fabric`.
    pub model: ShellModel,
    /// How the membrane carries the fibres: `nodal-fibres` (the fibre part of the law averaged
    /// at the nodes, which does not lock) or `triangles` (each triangle's whole law on its own
    /// strain). Default: `nodal-fibres` for the shell model, `triangles` for the fabric model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub membrane: Option<Membrane>,
    /// How a rectangle's mesh splits its cells: `union-jack` (mirror-symmetric), `rising` or
    /// `falling` (every diagonal at +45 or -45 degrees on square cells: along the fibres of a
    /// +-45 degree composite, whose membrane then does not lock), for both faces or per face as
    /// `[top, bottom]`. Default `union-jack`.
    #[serde(skip_serializing_if = "FaceDiagonals::is_union_jack")]
    pub diagonals: FaceDiagonals,
    /// Include the bending energy. Default true.
    pub bending: bool,
    /// Relative residual tolerance. Default 1e-8.
    pub tolerance: f64,
    /// First pressure increment, kPa. Default 1.
    pub initial_step_kpa: f64,
    /// Largest pressure increment, kPa. Default 5.
    pub max_step_kpa: f64,
    /// Newton iterations per increment before it is cut back. Default 200.
    pub max_iterations: usize,
    /// The Newton solver's strategy: `default`, `stepped`, `previous`, `no-elimination` or
    /// `twist`.
    /// Default `default`.
    pub solver: SolverStrategy,
    /// Where the solves start: `auto`, `flat` or `coarse`. Default `auto`.
    pub start: SimStart,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        Self {
            mesh_size_mm: 5.0,
            pressures_kpa: vec![10.0, 20.0, 30.0],
            boundary: SimBoundary::Free,
            design: SimDesign::Continuous,
            texture_edge_mm: None,
            model: ShellModel::Fabric,
            membrane: None,
            diagonals: FaceDiagonals::default(),
            bending: true,
            tolerance: 1e-8,
            initial_step_kpa: 1.0,
            max_step_kpa: 5.0,
            max_iterations: 200,
            solver: SolverStrategy::Default,
            start: SimStart::Auto,
        }
    }
}

/// Fill settings of the embroidery target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmbroiderySettings {
    /// Fill angle, degrees from the x axis, seen from the top face; leave it out to follow the
    /// orientation field (each region filled along its mean fibre direction). Default: follow.
    pub fill_angle_deg: Option<f64>,
    /// Stagger period of the tatami needle points, rows. Default 4.
    pub staggers: u32,
    /// Sew an underlay (rows at the fill angle + 90 degrees) first. Default false.
    pub underlay: bool,
    /// Underlay row spacing as a multiple of the thread's row spacing. Default 3.
    pub underlay_spacing_factor: f64,
    /// Inset of the underlay from the region's edge, mm. Default 0.5.
    pub underlay_inset_mm: f64,
    /// Pull compensation: the top layer's region is grown by this much, mm. Default 0.
    pub pull_compensation_mm: f64,
    /// Tie-in and tie-off stitches at every trim. Default 3.
    pub tie_stitches: u32,
    /// Length of a tie stitch, mm. Default 0.8.
    pub tie_length_mm: f64,
    /// Moves between regions longer than this are trimmed; shorter ones are jumps, mm. Default 10.
    pub trim_distance_mm: f64,
    /// Length of travel (running) stitches inside a region, mm. Default 2.5.
    pub running_stitch_mm: f64,
    /// Shortest stitch at the end of a row, mm. Default 0.5.
    pub min_stitch_mm: f64,
}

impl Default for EmbroiderySettings {
    fn default() -> Self {
        Self {
            fill_angle_deg: None,
            staggers: 4,
            underlay: false,
            underlay_spacing_factor: 3.0,
            underlay_inset_mm: 0.5,
            pull_compensation_mm: 0.0,
            tie_stitches: 3,
            tie_length_mm: 0.8,
            trim_distance_mm: 10.0,
            running_stitch_mm: 2.5,
            min_stitch_mm: 0.5,
        }
    }
}

/// Settings of the polygonisation, laser and heat-press stages (machine capabilities such as
/// kerf and smallest feature come from the machine profiles).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CamSettings {
    /// Largest distance a simplified outline may deviate from the traced one, mm. Default 0.03.
    pub chord_tolerance_mm: f64,
    /// Bare TPU around the two faces on the heat-press sheet, mm (holds the registration
    /// marks). Default 15.
    pub sheet_margin_mm: f64,
    /// Size of the registration marks, mm. Default 4.
    pub mark_size_mm: f64,
    /// Patches smaller than this are dropped (too small to place), mm^2. Default: twice the
    /// square of the laser profile's smallest feature.
    pub min_patch_area_mm2: Option<f64>,
}

impl Default for CamSettings {
    fn default() -> Self {
        Self { chord_tolerance_mm: 0.03, sheet_margin_mm: 15.0, mark_size_mm: 4.0, min_patch_area_mm2: None }
    }
}

/// The flat actuator: a rectangle, sealed along its edges, with a valve at one end.
///
/// Coordinates: x along the length (0 at the valve end when `valve.end = "start"`), y across the
/// width, both in mm, seen from the top face.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sheet {
    /// Length along the actuator axis, mm (or from `outline`).
    #[serde(default = "unset_mm")]
    pub length_mm: f64,
    /// Flat width across the actuator, mm (or from `outline`).
    #[serde(default = "unset_mm")]
    pub width_mm: f64,
    /// An SVG or DXF file holding the sheet's outline, one closed path (docs/formats.md),
    /// relative to the scene, instead of `length_mm` and `width_mm`. Its bounding box is moved
    /// to the origin; a rectangle with edges along x and y (and no `valve.at_mm` or
    /// `fold_at_mm`) is the sheet of its length and width.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outline: Option<std::path::PathBuf>,
    /// `"mm"`: an outline file that states no unit is read as mm. Default: such a file is
    /// refused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outline_units: Option<OutlineUnits>,
    /// Largest distance between the outline's curves and their polygon, mm. Default 0.05.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outline_tolerance_mm: Option<f64>,
    /// Width of the bare seal band along every edge, mm. Default 6.
    #[serde(default = "default_seal_band")]
    pub seal_band_mm: f64,
    /// The valve (inlet) zone, kept free of texture.
    #[serde(default)]
    pub valve: Valve,
    /// How the two faces are joined: `"fold"` (one sheet folded along a straight edge, the
    /// paper's) or `"two-sheets"` (cut separately, sealed all round). Default `fold`.
    #[serde(default)]
    pub assembly: crate::outline::Assembly,
    /// An outline sheet's fold edge, by a point on it in the drawing's coordinates, mm. Default:
    /// the longest straight edge the outline lies on one side of, away from the valve. (A
    /// rectangle folds along its far long edge, y = width.)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fold_at_mm: Option<[f64; 2]>,
    /// An outline sheet's tip, a point on the outline in the drawing's mm: the shell model's
    /// measures (bend, twist, shortening) run along the straight axis from the valve to it.
    /// Default: the outline's vertex farthest along `axis`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_mm: Option<[f64; 2]>,
    /// An outline sheet's axis direction [dx, dy], from the valve toward the tip. Default: toward
    /// `tip_mm`, or the outline's principal axis of inertia.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<[f64; 2]>,
}

/// A length the scene left out (NaN until an outline gives it, refused by validation otherwise).
fn unset_mm() -> f64 {
    f64::NAN
}

/// The unit a scene states for an outline file that states none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OutlineUnits {
    Mm,
}

fn default_seal_band() -> f64 {
    6.0
}

/// Which end of the sheet carries the valve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ValveEnd {
    /// At x = 0.
    Start,
    /// At x = length.
    End,
    /// No valve zone (the inlet is elsewhere, e.g. through a face).
    None,
}

/// A rectangle at one end of the sheet, inside the seal band, centred across the width.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Valve {
    /// Which end. Default `start`.
    pub end: ValveEnd,
    /// Extent along the length, measured from the seal band inwards, mm. Default 15.
    pub length_mm: f64,
    /// Extent across the width, centred, mm. Default 12.
    pub width_mm: f64,
    /// An outline sheet's valve: the point on the outline where its axis crosses it, in the
    /// drawing's coordinates, mm (instead of `end`). The zone reaches `length_mm` inwards from
    /// the seal band along the edge's inward normal and is `width_mm` wide along the edge.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at_mm: Option<[f64; 2]>,
}

impl Default for Valve {
    fn default() -> Self {
        Self { end: ValveEnd::Start, length_mm: 15.0, width_mm: 12.0, at_mm: None }
    }
}

/// The stiff and soft materials: a preset, or explicit values (which override the preset's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Materials {
    /// A named pair. Default `dyneema-tpu` when neither `stiff` nor `soft` is given.
    pub preset: Option<MaterialPreset>,
    /// The stiff reinforcement (overrides the preset's).
    pub stiff: Option<Material>,
    /// The soft matrix (overrides the preset's).
    pub soft: Option<Material>,
    /// Volume fraction of the stiff material in the texture. Default 0.5.
    pub stiff_fraction: f64,
    /// Homogenisation law. Default `rule-of-mixtures`.
    pub micromechanics: Micromechanics,
}

impl Default for Materials {
    fn default() -> Self {
        Self { preset: None, stiff: None, soft: None, stiff_fraction: 0.5, micromechanics: Micromechanics::default() }
    }
}

/// The orientation source of each face. `bottom` defaults to `same-as-top`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Orientation {
    pub top: FaceSource,
    #[serde(default = "same_as_top")]
    pub bottom: FaceSource,
}

fn same_as_top() -> FaceSource {
    FaceSource::SameAsTop
}

/// Where one face's texture comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FaceSource {
    /// One fibre angle everywhere; a Turing texture grows along it.
    Uniform {
        /// Fibre angle from the x axis (the actuator axis), counter-clockwise seen from the top, degrees.
        angle_deg: f64,
        /// Degree of alignment, the trace of the orientation tensor, 0 (isotropic) to 1. Default 1.
        #[serde(default = "one")]
        strength: f64,
    },
    /// The paper's classical design: straight stiff stripes, drawn directly (no reaction-diffusion).
    Stripes {
        /// Direction the stripes run in, from the x axis, degrees (90 = transverse).
        angle_deg: f64,
        /// Stripe period, mm. Default: `pattern.pitch_mm`.
        #[serde(default)]
        pitch_mm: Option<f64>,
        /// Stiff share of each period. Default 0.5.
        #[serde(default = "half")]
        duty: f64,
        /// Offset of the first stripe's centre from the origin along the stripe normal, mm. Default 0.
        #[serde(default)]
        phase_mm: f64,
    },
    /// A nodal or gridded field in fspa's orientation file format (CSV or JSON, docs/formats.md).
    File {
        /// Path to the file, relative to the scene file.
        path: PathBuf,
        /// Which face's records to read from a file that holds several. Default: this face's name.
        #[serde(default)]
        face: Option<String>,
    },
    /// The orientation optimiser's result.
    #[serde(alias = "optimize")]
    Optimise,
    /// The same source as the top face (the C- and S-bend designs are symmetric).
    SameAsTop,
    /// No texture on this face: soft material only.
    Bare,
}

fn one() -> f64 {
    1.0
}
fn half() -> f64 {
    0.5
}

impl FaceSource {
    pub fn kind(&self) -> &'static str {
        match self {
            FaceSource::Uniform { .. } => "uniform",
            FaceSource::Stripes { .. } => "stripes",
            FaceSource::File { .. } => "file",
            FaceSource::Optimise => "optimise",
            FaceSource::SameAsTop => "same-as-top",
            FaceSource::Bare => "bare",
        }
    }
}

/// A machine file the scene asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum Target {
    /// Laser-cutter DXF of the Dyneema patches.
    Laser,
    /// Heat-press and seal layout.
    Heatpress,
    /// Tatami-fill stitch files (DST, EXP).
    Embroidery,
}

impl Target {
    pub fn name(self) -> &'static str {
        match self {
            Target::Laser => "laser",
            Target::Heatpress => "heatpress",
            Target::Embroidery => "embroidery",
        }
    }
}

/// Fabrication targets and the machine profiles they use (names from `machines/`, or paths).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fabrication {
    /// Which machine files `fspa run` produces. Default: none.
    pub targets: Vec<Target>,
    /// Laser cutter profile. Default `generic-co2-laser`.
    pub laser: String,
    /// Heat press profile. Default `generic-heat-press`.
    pub heat_press: String,
    /// Impulse sealer profile. Default `impulse-sealer`.
    pub sealer: String,
    /// Embroidery machine profile. Default `zsk-sprint`.
    pub embroidery_machine: String,
    /// Thread profile. Default `kevlar-75tex`.
    pub thread: String,
}

impl Default for Fabrication {
    fn default() -> Self {
        Self {
            targets: Vec::new(),
            laser: "generic-co2-laser".into(),
            heat_press: "generic-heat-press".into(),
            sealer: "impulse-sealer".into(),
            embroidery_machine: "zsk-sprint".into(),
            thread: "kevlar-75tex".into(),
        }
    }
}

impl Scene {
    /// The scene's name: `name`, or the file stem of `path`.
    pub fn display_name(&self, path: &Path) -> String {
        self.name.clone().unwrap_or_else(|| {
            path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into())
        })
    }

    /// The verification settings (the defaults when the scene has no `[verify]`).
    pub fn verify_settings(&self) -> VerifySettings {
        self.verify.clone().unwrap_or_default()
    }

    /// The textured pillows' mesh of the verification: triangle size and the smallest triangle
    /// along the texture's edges (defaults a quarter and a sixteenth of the pitch; an edge size
    /// of the mesh size or more means no refinement).
    pub fn verify_meshes(&self) -> (f64, f64) {
        let v = self.verify_settings();
        let h = v.texture_mesh_mm.unwrap_or(self.pattern.pitch_mm / 4.0);
        (h, v.texture_edge_mm.unwrap_or(self.pattern.pitch_mm / 16.0).min(h))
    }

    /// Whether a face's orientation is the optimiser's.
    pub fn optimises(&self) -> bool {
        self.orientation.top == FaceSource::Optimise || self.orientation.bottom == FaceSource::Optimise
    }
}
