//! The solver's settings and the reports it returns: what each pressure increment and the
//! whole solve did (iterations, rejected steps, cut-backs, where the time went).

use serde::{Deserialize, Serialize};

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SolverSettings {
    /// Relative residual tolerance (against the pressure forces).
    pub tol: f64,
    /// Newton iterations allowed per increment.
    pub max_iterations: usize,
    /// First pressure increment, kPa.
    pub initial_step_kpa: f64,
    /// Smallest increment before giving up, kPa.
    pub min_step_kpa: f64,
    /// Largest increment, kPa.
    pub max_step_kpa: f64,
    /// Outward bump of the faces before the first increment, as a fraction of the smaller sheet
    /// dimension (a flat pillow has no stiffness against pressure).
    pub perturbation: f64,
    /// Include the bending energy.
    pub bending: bool,
    /// Backtracking steps along a Newton direction that raised the energy before the damping is
    /// raised instead (0: damping only).
    pub line_search: usize,
    /// Accepted steps at the damping that made an indefinite tangent positive definite before
    /// the damping is lowered again.
    pub damping_hold: usize,
    /// Newton iterations allowed from a coarser mesh's solution before load stepping instead.
    pub guess_iterations: usize,
    /// Share of the full membrane energy a tension-field membrane keeps in compression in the
    /// first solve from a coarser mesh's solution (the state is then relaxed to the model's
    /// share); at or below the model's share that solve is the model's own.
    pub guess_residual: f64,
    /// Share of the full membrane energy a tension-field membrane keeps in compression along the
    /// load path (each reported state is relaxed to the model's share at its pressure); at or
    /// below the model's share the path is the model's own.
    pub path_residual: f64,
    /// Relative residual tolerance of the load path's states between target pressures (each
    /// target is converged to `tol`); at or below `tol` (the default, 0), every state is
    /// converged to `tol`. Looser is faster but can lead the path to another equilibrium
    /// (BENCHMARKS.md: samples/c-bend.toml's optimum at 1e-3).
    pub path_tol: f64,
    /// An increment converged in at most this many accepted Newton steps grows the next one.
    pub easy_iterations: usize,
    /// Below this pressure step (kPa) a failing increment is taken as a snap-through: the
    /// pillow has passed a limit point of its load path (a wrinkle pattern giving way), where
    /// no nearby equilibrium exists, and Newton's descent at the next pressure is given
    /// `snap_iterations` to reach the state it jumps to. 0: never (the step is cut to
    /// `min_step_kpa`, then the solve fails).
    pub snap_below_kpa: f64,
    /// Newton iterations a snap-through's descent may take.
    pub snap_iterations: usize,
    /// Try each target pressure in one increment from the last equilibrium (from the bumped flat
    /// sheet for the first), halving it only where Newton does not converge, instead of
    /// stepping from `initial_step_kpa` by increments of at most `max_step_kpa`. The secant
    /// predictor is not taken from the flat start, which is no equilibrium.
    pub direct: bool,
    /// Take the part of each Newton step that turns the pillow about a clamp's hinge as the exact
    /// rotation ([`super::hinge`]); off: every step is a straight move of the nodes.
    pub hinge: bool,
    /// Floor the damping at each dof at the scale of the pressure's load stiffness there
    /// ([`super::Model`]'s damped solve); off: the tangent's diagonal alone.
    pub pressure_damping: bool,
    /// Nonlinear elimination: where a full Newton step raises the energy, relax the nodes it
    /// moves most on their own at the trial point before cutting the step back
    /// ([`super::eliminate`]); off (the default here): backtracking only. The pipeline turns it
    /// on for textured pillows.
    pub elimination: bool,
    /// Take the part of each Newton step (after the hinge's turn) that twists the pillow
    /// progressively beyond a clamp as the exact rotations ([`super::hinge::Twist`]); off (the
    /// default): a straight move. The pipeline turns it on for textured pillows with `[simulation]
    /// solver = "twist"`.
    pub twist: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tol: 1e-8,
            max_iterations: 200,
            initial_step_kpa: 1.0,
            min_step_kpa: 1e-4,
            max_step_kpa: 10.0,
            perturbation: 1e-3,
            bending: true,
            line_search: 3,
            damping_hold: 2,
            guess_iterations: 100,
            guess_residual: 0.0,
            path_residual: 0.0,
            easy_iterations: 6,
            path_tol: 0.0,
            snap_below_kpa: 0.05,
            snap_iterations: 4000,
            direct: true,
            hinge: true,
            pressure_damping: true,
            elimination: false,
            twist: false,
        }
    }
}

impl SolverSettings {
    /// The solver before the line search, the damping hold, the loose load path, the hinge's
    /// rotation and the pressure's damping floor: damping by the tangent's diagonal only, every
    /// increment converged to `tol` (kept for comparison).
    pub fn previous(self) -> Self {
        Self {
            line_search: 0,
            damping_hold: 0,
            path_tol: 0.0,
            path_residual: 0.0,
            snap_below_kpa: 0.0,
            direct: false,
            hinge: false,
            pressure_damping: false,
            elimination: false,
            twist: false,
            ..self
        }
    }

    /// With nonlinear elimination.
    pub fn with_elimination(self) -> Self {
        Self { elimination: true, ..self }
    }

    /// With the pillow's progressive twist taken as a rotation.
    pub fn with_twist(self) -> Self {
        Self { twist: true, ..self }
    }

    /// The load path of fixed small increments (`initial_step_kpa`, grown to at most
    /// `max_step_kpa`) instead of direct steps to each target (kept for comparison).
    pub fn stepped(self) -> Self {
        Self { direct: false, ..self }
    }
}

/// One attempted pressure increment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    pub p_kpa: f64,
    pub converged: bool,
    pub iterations: usize,
    pub rejected_steps: usize,
    pub residual: f64,
    pub reference: f64,
    pub final_mu: f64,
}

/// What the solver did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct SolveReport {
    pub dofs: usize,
    pub steps: Vec<StepReport>,
    pub cutbacks: usize,
    pub newton_iterations: usize,
    pub factorizations: usize,
    /// Energy evaluations of trial points, and the steps accepted after backtracking.
    #[serde(default)]
    pub trial_points: usize,
    #[serde(default)]
    pub backtracks: usize,
    /// Pressures (kPa) at which the load path snapped through a limit point
    /// ([`SolverSettings::snap_below_kpa`]).
    #[serde(default)]
    pub snaps: Vec<f64>,
    /// Accepted steps that turned the pillow about a clamp's hinge ([`super::hinge`]), and the
    /// sum of their turns' magnitudes in degrees.
    #[serde(default)]
    pub hinge_steps: usize,
    #[serde(default)]
    pub hinge_turn_deg: f64,
    /// Unknowns and Newton iterations of the coarser meshes solved first to start this one
    /// ([`super::levels`]; 0 without).
    #[serde(default)]
    pub coarse_dofs: usize,
    #[serde(default)]
    pub coarse_newton_iterations: usize,
    /// Local solves of nonlinear elimination ([`super::eliminate`]) and their Newton iterations
    /// (on the sub-models, not counted in `newton_iterations`).
    #[serde(default)]
    pub local_solves: usize,
    #[serde(default)]
    pub local_iterations: usize,
    /// Wall time of those local solves.
    #[serde(skip)]
    pub local_seconds: f64,
    /// Wall time of those coarser solves (part of `total_seconds`).
    #[serde(skip)]
    pub coarse_seconds: f64,
    /// Wall time (kept out of the output files, which must not depend on the machine; report.json has it).
    #[serde(skip)]
    pub assemble_seconds: f64,
    /// Energy and residual of trial points (without the tangent).
    #[serde(skip)]
    pub trial_seconds: f64,
    #[serde(skip)]
    pub factor_seconds: f64,
    /// The symbolic analysis (once per model), and the numeric factorisations that found the
    /// damped tangent indefinite (part of `factor_seconds`).
    #[serde(skip)]
    pub symbolic_seconds: f64,
    #[serde(skip)]
    pub failed_factor_seconds: f64,
    #[serde(skip)]
    pub solve_seconds: f64,
    /// Entries of the Cholesky factor (its memory is 8 bytes each; kept out of the output files
    /// with the times, as it depends on the fill-reducing order rather than on the result).
    #[serde(skip)]
    pub factor_entries: usize,
    #[serde(skip)]
    pub total_seconds: f64,
}

impl SolveReport {
    /// Adds the counts and wall times of `r` (a tally over several solves; the steps are not
    /// kept).
    pub fn add_work(&mut self, r: &SolveReport) {
        self.newton_iterations += r.newton_iterations;
        self.factorizations += r.factorizations;
        self.trial_points += r.trial_points;
        self.coarse_newton_iterations += r.coarse_newton_iterations;
        self.assemble_seconds += r.assemble_seconds;
        self.factor_seconds += r.factor_seconds;
        self.failed_factor_seconds += r.failed_factor_seconds;
        self.trial_seconds += r.trial_seconds;
        self.solve_seconds += r.solve_seconds;
        self.total_seconds += r.total_seconds;
    }
}
