//! Orientation optimisation: the orientation field of each face that makes the pillow inflate
//! into the target shape (the seed paper's Theory section).
//!
//! The design is the field of in-plane orientation tensors of each designed face, held at the
//! nodes of a regular grid over the texture zone ([`design`]: box-bounded variables, a hat
//! filter, a map that meets the rank-one and trace constraints exactly). A triangle of a designed
//! face is the homogenised composite of eq 7 at the interpolated tensor (the *continuous* model
//! of [`crate::fem::pillow`]); faces that are not designed keep their scene design; a bottom face
//! that is `same-as-top` shares the top face's variables (the symmetric C- and S-bend designs).
//!
//! Each evaluation:
//! 1. filters and maps the variables, sets every designed triangle's stiffness `Q(a_T)` and its
//!    exact derivative `dQ/da` ([`crate::material::q_and_dq`]);
//! 2. solves the inflation at each design pressure by Newton, warm-started from the previous
//!    design's equilibrium, or the one before it where the new design's residual is smaller there
//!    (MMA often swings a mode back and forth), a full load-stepped solve from the flat sheet only
//!    when that fails;
//! 3. evaluates the least-squares objective ([`objective`]) and, per pressure, solves the adjoint
//!    system `K lambda = dJ/du` with the equilibrium tangent;
//! 4. assembles `dJ/dQ_T = -d(lambda^T R)/dQ_T` and `dJ/dD_T` (bending) per triangle
//!    ([`crate::fem::Model::section_sensitivity`]) and takes them back through `dQ/da`, the
//!    interpolation, the map and the filter (all linear or differentiated exactly).
//!
//! The design is updated by MMA ([`mma`], generic, with one inactive constraint) inside the box
//! `[-1, 1]` and a move limit. A design whose inflation does not converge, or that raises the
//! objective (an overshoot, or a jump of the warm-started equilibrium to another branch — the
//! twisting pillow has several), is not taken: the step is halved toward the last good design,
//! from its equilibrium, up to five times, and the move limit halved for the iterations after.
//! A step that still fails stops the run (with the solver's reason, or as "no descent"). The stopping rule: the objective changed by less than `tolerance` (relative)
//! over the last five iterations, or `max_iterations` reached. The design change is recorded but
//! not part of the rule: the optimum has flat directions (fibre angles where the objective hardly
//! depends on them) along which MMA keeps moving at its move limit.

pub mod design;
pub mod mma;
pub mod objective;

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::fem::measures::{Measures, measure};
use crate::fem::pillow::{FaceDesign, PillowSpec, ShellModel, build, sections};
use crate::fem::{Model, Section, SolveError, SolveReport, SolverSettings, plate_bending};
use crate::field::{Face, FaceField, GridField, Tensor2};
use crate::material::{CompositeLaw, Q3};
use crate::mesh::Zone;
use crate::progress::{Progress, Silent};
use crate::scene::{ObjectiveKind, OptimisationSettings};

use design::{DesignGrid, Filter};
use mma::{Evaluation, Mma, MmaSettings};
use objective::Objective;

/// Iterations over which the stopping rule compares the objective.
pub const WINDOW: usize = 5;
/// Rounds of optimisation after the first that start from the optimum's equilibrium inflated from
/// the flat sheet, when that differs from the warm-started one.
pub const FLAT_ROUNDS: usize = 2;

/// How far (relative) the optimum's objective from the flat sheet may differ from the
/// warm-started one's and still be the same equilibrium.
pub const FLAT_MATCH: f64 = 1e-6;

/// How far (mm) any node of the optimum's equilibrium from the flat sheet may lie from the
/// warm-started one's and still be the same equilibrium: near a met target J is so small that
/// its relative difference is the solvers' tolerance, not another state (the trefoil's optimum,
/// J 1.2925e-8 warm against 1.2926e-8 from flat, the bend equal to 1e-6 degree).
pub const FLAT_STATE_MM: f64 = 1e-3;

fn yes() -> bool {
    true
}

/// Halvings of a step that fails (inflation not converged, or objective raised) before giving up.
pub const MAX_BACKTRACKS: usize = 5;

/// What a face is in the optimisation.
#[derive(Debug, Clone)]
pub enum Role<'a> {
    /// Its field is designed (its own variables).
    Designed,
    /// It shares the top face's variables (bottom face only).
    Tied,
    /// It keeps this design.
    Fixed(FaceDesign<'a>),
}

/// A ready-to-run orientation optimisation.
#[derive(Debug, Clone)]
pub struct OptimisationProblem<'a> {
    pub pillow: PillowSpec,
    pub solver: SolverSettings,
    pub settings: OptimisationSettings,
    /// Roles of the top and bottom faces.
    pub roles: [Role<'a>; 2],
    /// Hat filter radius, mm.
    pub filter_radius_mm: f64,
    /// Design grid spacing, mm.
    pub spacing_mm: f64,
    /// Start from these variables (an earlier optimum, [`Optimised::variables`]) instead of the
    /// uniform starts.
    pub initial: Option<Vec<f64>>,
}

/// The optimisation failed.
#[derive(Debug, thiserror::Error)]
pub enum OptimiseError {
    #[error("the initial design's inflation failed: {0}")]
    Initial(SolveError),
    #[error(
        "at design iteration {iteration} the inflation failed for the new design and for {backtracks} smaller steps toward the last good one ({source}). \
         The last good design (objective {objective:.4e}) is not written. Fix: lower optimisation.move_limit, widen optimisation.filter_radius_mm, or lower the pressure"
    )]
    Stalled { iteration: usize, backtracks: usize, objective: f64, source: SolveError },
    #[error(
        "no triangle of the mesh is designed (the texture zone is empty?). Fix: check sheet.seal_band_mm and the valve size"
    )]
    NothingToDesign,
    #[error(
        "the optimisation produced a value that is not a finite number at iteration {0}. Fix: lower optimisation.move_limit"
    )]
    NonFinite(usize),
    #[error(
        "the design pressures {0:?} kPa are not usable: the optimiser needs at least one, each finite and above 0. Fix: set optimisation.pressures_kpa, e.g. [41]"
    )]
    NoPressures(Vec<f64>),
}

/// One design iteration's record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    pub iteration: usize,
    /// Objective J (sum over the design pressures).
    pub objective: f64,
    /// The (inactive) constraint's value as MMA saw it.
    pub constraint: f64,
    /// Largest change of a design variable from the previous iteration.
    pub change: f64,
    /// Newton iterations of the forward solves.
    pub newton_iterations: usize,
    /// Steps halved because the inflation did not converge.
    pub backtracks: usize,
    /// The row's design is the previous row's (`change` 0), inflated again from the flat sheet
    /// to the equilibrium the optimisation goes on from (the two differed: another equilibrium).
    #[serde(default)]
    pub from_flat: bool,
    /// Wall time (kept out of the output files, which must not depend on the machine; report.json has it).
    #[serde(skip)]
    pub forward_seconds: f64,
    #[serde(skip)]
    pub adjoint_seconds: f64,
    /// The paper's measures at the highest design pressure.
    pub measures: Measures,
}

/// How the run went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimisationReport {
    pub variables: usize,
    pub designed_triangles: usize,
    pub dofs: usize,
    pub iterations: usize,
    pub converged: bool,
    pub stop_reason: String,
    pub initial_objective: f64,
    pub final_objective: f64,
    pub forward_solves: usize,
    /// Forward solves that needed a full load-stepped solve (the warm start failed).
    pub cold_restarts: usize,
    pub adjoint_solves: usize,
    /// The starting designs tried ([`starts`]), with their objective; the run starts from the
    /// best of them.
    #[serde(default)]
    pub starts: Vec<Start>,
    /// Which of `starts` the run started from.
    #[serde(default)]
    pub start: usize,
    /// Times the optimum, inflated again from the flat sheet, reached another equilibrium than
    /// the one the warm-started solves had followed, and the optimisation went on from that one
    /// (at most [`FLAT_ROUNDS`]).
    #[serde(default)]
    pub flat_restarts: usize,
    /// Whether the reported optimum is the equilibrium that inflation from the flat sheet reaches
    /// (the one `simulate` finds). False only when it still was not after the last round.
    #[serde(default = "yes")]
    pub from_flat: bool,
    /// Wall time (kept out of the output files, which must not depend on the machine; report.json has it).
    #[serde(skip)]
    pub forward_seconds: f64,
    #[serde(skip)]
    pub adjoint_seconds: f64,
    #[serde(skip)]
    pub total_seconds: f64,
    /// Where the forward solves' work went, every evaluation counted (the halved steps' too):
    /// the warm-started re-solves and the solves from the flat sheet (the starts, the optimum's
    /// check and any warm start that failed).
    #[serde(skip)]
    pub warm: SolveReport,
    #[serde(skip)]
    pub cold: SolveReport,
    /// Warm-started solves that started from the equilibrium of the design before the last
    /// ([`Evaluator::start_of`]).
    #[serde(default)]
    pub earlier_starts: usize,
}

/// A uniform starting design: the fibre angle of each face and the alignment strength.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Start {
    pub angles_deg: [f64; 2],
    pub strength: f64,
    /// The objective of the start (None: its inflation did not converge).
    pub objective: Option<f64>,
}

/// The starting designs of an optimisation. A gradient method stops in the local optimum of its
/// start, so a run that begins from one arbitrary design can end in one that a simple design
/// beats. Unless the scene gives `initial_angle_deg`, the run also evaluates the simple designs a
/// designer would try first, fully aligned: for a bend, fibres along the axis on one face and
/// across it on the other (both ways round), and for a twist the +-45 degree helix (both
/// handednesses); it starts from the best. Since no accepted step raises the objective, the
/// optimum is at least as good as each of them.
pub fn starts(settings: &OptimisationSettings) -> Vec<([f64; 2], f64)> {
    let first = (settings.initial_angles(), settings.initial_strength);
    if settings.initial_angle_deg.is_some() {
        return vec![first];
    }
    let simple: &[[f64; 2]] = match settings.objective {
        ObjectiveKind::CBend | ObjectiveKind::Bend | ObjectiveKind::SBend => &[[0.0, 90.0], [90.0, 0.0]],
        ObjectiveKind::Twist => &[[45.0, -45.0], [-45.0, 45.0]],
        ObjectiveKind::Targets => &[],
    };
    std::iter::once(first).chain(simple.iter().map(|&a| (a, SIMPLE_STRENGTH))).collect()
}

/// The alignment of the simple starting designs (just inside the design space's bound of 1).
const SIMPLE_STRENGTH: f64 = 0.95;

/// The optimised design and its inflation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Optimised {
    /// The optimised field of each face (None for a face that was not designed).
    pub fields: [Option<GridField>; 2],
    pub history: Vec<Iteration>,
    pub report: OptimisationReport,
    pub pressures_kpa: Vec<f64>,
    /// Equilibria of the optimised design at each pressure.
    pub positions: Vec<Vec<[f64; 3]>>,
    pub volumes: Vec<f64>,
    /// The optimised design variables (a later optimisation's start).
    #[serde(default)]
    pub variables: Vec<f64>,
}

impl Optimised {
    pub fn field(&self, face: Face) -> Option<&GridField> {
        self.fields[if face == Face::Top { 0 } else { 1 }].as_ref()
    }
}

/// One designed triangle: its index, variable slot and interpolation weights on the grid.
struct DesignedTri {
    tri: usize,
    slot: usize,
    weights: [(usize, f64); 4],
}

/// The result of one evaluation.
pub struct Evaluated {
    pub objective: f64,
    pub gradient: Vec<f64>,
    pub positions: Vec<Vec<[f64; 3]>>,
    pub newton_iterations: usize,
    pub cold_restart: bool,
    pub forward_seconds: f64,
    pub adjoint_seconds: f64,
}

/// The model, the objective and the design maps: evaluates J and dJ/dx.
pub struct Evaluator {
    pub model: Model,
    start: Vec<[f64; 3]>,
    pub objective: Objective,
    pub grid: DesignGrid,
    filter: Filter,
    slots: usize,
    tris: Vec<DesignedTri>,
    base: Vec<Section>,
    law: CompositeLaw,
    thickness: f64,
    /// The bending stiffness follows the membrane's (`t^3/12 Q`, the shell model).
    plate: bool,
    pressures: Vec<f64>,
    solver: SolverSettings,
    /// Equilibria of the last evaluated design (warm starts).
    warm: Option<Vec<Vec<[f64; 3]>>>,
    /// The equilibria of the design before it (a second candidate start), and how often a warm
    /// start took it.
    earlier: Option<Vec<Vec<[f64; 3]>>>,
    pub earlier_starts: usize,
    /// The work of every forward solve so far: warm-started re-solves, and solves from the flat
    /// sheet (only counts and wall times are kept: `steps` stays empty).
    pub warm_work: SolveReport,
    pub cold_work: SolveReport,
}

fn ddot(a: &Q3, b: &Q3) -> f64 {
    (0..3).flat_map(|i| (0..3).map(move |j| (i, j))).map(|(i, j)| a[i][j] * b[i][j]).sum()
}

impl Evaluator {
    /// Builds the model of `problem` (designed faces start as a uniform placeholder).
    pub fn new(problem: &OptimisationProblem) -> Result<Self, OptimiseError> {
        let placeholder = FaceField::Uniform(Tensor2::from_angle(0.0, 0.5));
        let m = &problem.pillow.materials;
        let vf = m.stiff_fraction;
        let design_of = |r: usize| match &problem.roles[r] {
            Role::Fixed(d) => d.clone(),
            _ => FaceDesign::Continuous { field: &placeholder, vf },
        };
        let (top, bottom) = (design_of(0), design_of(1));
        let (model, start) = build(&problem.pillow, &top, &bottom).map_err(OptimiseError::Initial)?;
        let thickness = m.soft.thickness_mm;
        let base: Vec<Section> = sections(&model.mesh, &problem.pillow, &top, &bottom);
        // the shell model's bending follows the design (D = t^3/12 Q); the fabric model's is the
        // phases' mixture, whatever the orientation
        let plate = problem.pillow.model == ShellModel::Shell;
        let law = m.law(vf);
        let grid = DesignGrid::over(&problem.pillow.zone, problem.spacing_mm);
        let lookup = grid.field(vec![Tensor2::ZERO; grid.len()]);
        let slot_of = |face: Face| -> Option<usize> {
            match (face, &problem.roles[0], &problem.roles[1]) {
                (Face::Top, Role::Designed, _) => Some(0),
                (Face::Bottom, _, Role::Tied) => Some(0),
                (Face::Bottom, Role::Designed, Role::Designed) => Some(1),
                (Face::Bottom, _, Role::Designed) => Some(0),
                _ => None,
            }
        };
        let slots = [Face::Top, Face::Bottom].iter().filter_map(|&f| slot_of(f)).max().map_or(0, |s| s + 1);
        let tris: Vec<DesignedTri> = model
            .mesh
            .tris
            .iter()
            .enumerate()
            .filter(|(_, t)| t.zone == Zone::Texture)
            .filter_map(|(i, t)| {
                let slot = slot_of(t.face)?;
                let c = t.n.map(|k| model.mesh.nodes[k]);
                let (x, y) = ((c[0][0] + c[1][0] + c[2][0]) / 3.0, (c[0][1] + c[1][1] + c[2][1]) / 3.0);
                Some(DesignedTri { tri: i, slot, weights: lookup.weights(x, y) })
            })
            .collect();
        if tris.is_empty() {
            return Err(OptimiseError::NothingToDesign);
        }
        let objective = Objective::of(&problem.settings, &model.mesh, problem.pillow.actuator_length_mm());
        let mut pressures = problem.settings.pressures_kpa.clone();
        if pressures.is_empty() || pressures.iter().any(|p| !(p.is_finite() && *p > 0.0)) {
            return Err(OptimiseError::NoPressures(pressures));
        }
        pressures.sort_by(f64::total_cmp);
        pressures.dedup();
        Ok(Self {
            model,
            start,
            objective,
            filter: Filter::new(&grid, problem.filter_radius_mm),
            grid,
            slots,
            tris,
            base,
            law,
            thickness,
            plate,
            pressures,
            solver: problem.solver,
            warm: None,
            earlier: None,
            earlier_starts: 0,
            warm_work: SolveReport::default(),
            cold_work: SolveReport::default(),
        })
    }

    /// Number of design variables.
    pub fn variables(&self) -> usize {
        2 * self.grid.len() * self.slots
    }

    pub fn designed_triangles(&self) -> usize {
        self.tris.len()
    }

    pub fn pressures(&self) -> &[f64] {
        &self.pressures
    }

    /// The uniform design at `angles_deg` (top, bottom slot) and alignment `strength`.
    pub fn uniform(&self, angles_deg: [f64; 2], strength: f64) -> Vec<f64> {
        let n = self.grid.len();
        let mut x = Vec::with_capacity(self.variables());
        for s in 0..self.slots {
            let [a, b] = design::variables_of(angles_deg[s.min(1)].to_radians(), strength);
            for _ in 0..n {
                x.push(a);
                x.push(b);
            }
        }
        x
    }

    /// Filtered variables and nodal tensors (with their derivatives) of each slot.
    fn nodal(&self, x: &[f64]) -> Vec<(Vec<Tensor2>, Vec<[[f64; 3]; 2]>)> {
        let n2 = 2 * self.grid.len();
        (0..self.slots)
            .map(|s| {
                let xt = self.filter.apply(&x[s * n2..(s + 1) * n2]);
                xt.chunks(2).map(|p| design::tensor(p[0], p[1])).unzip()
            })
            .collect()
    }

    /// The optimised field of each slot at `x`.
    pub fn fields(&self, x: &[f64]) -> Vec<GridField> {
        self.nodal(x).into_iter().map(|(a, _)| self.grid.field(a)).collect()
    }

    /// Solves the inflation of design `x` at every pressure: warm-started Newton from the last
    /// design's equilibria (or the one before's, [`Evaluator::start_of`]), else a load-stepped
    /// solve from the flat sheet.
    fn forward(&mut self) -> Result<(Vec<Vec<[f64; 3]>>, usize, bool), SolveError> {
        if let Some(warm) = self.warm.clone() {
            let mut out = Vec::with_capacity(self.pressures.len());
            let mut iters = 0;
            for (i, (p, x0)) in self.pressures.clone().iter().zip(warm).enumerate() {
                let x0 = self.start_of(i, x0, *p);
                let before = self.warm_work.newton_iterations;
                let x = self.model.resolve(&x0, *p, &self.solver, &mut self.warm_work);
                iters += self.warm_work.newton_iterations - before;
                match x {
                    Some(x) => out.push(x),
                    None => break,
                }
            }
            if out.len() == self.pressures.len() {
                return Ok((out, iters, false));
            }
        }
        let solved = self.model.solve(&self.pressures, &self.solver, &self.start, &Silent);
        let report = match &solved {
            Ok((_, r)) | Err((_, r)) => r,
        };
        self.cold_work.add_work(report);
        let (eqs, report) = solved.map_err(|(e, _)| e)?;
        Ok((eqs.into_iter().map(|e| e.x).collect(), report.newton_iterations, true))
    }

    /// The warm start at the `i`-th pressure `p_kpa`: the last design's equilibrium `last`, or
    /// the one before's where the new design's residual is smaller there. MMA's steps often
    /// swing a mode the objective hardly sees back and forth (the C-bend's twist changes sign
    /// from one iteration to the next), and the design two steps back is then the nearer one:
    /// over the samples' optimisations the accepted designs' Newton iterations fell to 0.49-0.90
    /// of the last equilibrium's alone, at the same optima (BENCHMARKS.md, "The optimiser's
    /// forward solves").
    fn start_of(&mut self, i: usize, last: Vec<[f64; 3]>, p_kpa: f64) -> Vec<[f64; 3]> {
        let Some(before) = self.earlier.as_ref().map(|e| e[i].clone()) else { return last };
        let t0 = Instant::now();
        let residual = |x: &[[f64; 3]]| self.model.gradient(x, p_kpa).1.iter().map(|g| g * g).sum::<f64>();
        let nearer = residual(&before) < residual(&last);
        self.warm_work.trial_points += 2;
        self.warm_work.trial_seconds += t0.elapsed().as_secs_f64();
        self.warm_work.total_seconds += t0.elapsed().as_secs_f64();
        if nearer {
            self.earlier_starts += 1;
            before
        } else {
            last
        }
    }

    /// J and dJ/dx at design `x`. On success the equilibria become the next warm start.
    pub fn evaluate(&mut self, x: &[f64]) -> Result<Evaluated, SolveError> {
        let nodal = self.nodal(x);
        let mut sections = self.base.clone();
        let mut dq = Vec::with_capacity(self.tris.len());
        for d in &self.tris {
            let a = d.weights.iter().fold(Tensor2::ZERO, |acc, &(k, w)| acc.add(&nodal[d.slot].0[k].scale(w)));
            let (q, dqa) = self.law.q_and_dq(&a);
            sections[d.tri].q = q;
            if self.plate {
                sections[d.tri].d = plate_bending(&q, self.thickness);
            }
            dq.push(dqa);
        }
        self.model.set_sections(&sections);
        let t0 = Instant::now();
        let (positions, newton_iterations, cold_restart) = self.forward()?;
        let forward_seconds = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let mut objective = 0.0;
        // dJ/da_T (a11, a12, a22) of every designed triangle
        let mut dja = vec![[0.0; 3]; self.tris.len()];
        for (xp, p) in positions.iter().zip(&self.pressures) {
            objective += self.objective.value(xp);
            let g = self.objective.gradient(xp);
            let mut rhs = vec![0.0; self.model.dofs()];
            for (n, gn) in g.iter().enumerate() {
                for (c, v) in gn.iter().enumerate() {
                    if let Some(i) = self.model.free_index(n, c) {
                        rhs[i] += v;
                    }
                }
            }
            let lambda = self.model.adjoint(xp, *p, &rhs)?;
            let (gm, gb) = self.model.section_sensitivity(xp, &lambda);
            for (e, d) in self.tris.iter().enumerate() {
                for c in 0..3 {
                    let bending =
                        if self.plate { ddot(&gb[d.tri], &plate_bending(&dq[e][c], self.thickness)) } else { 0.0 };
                    dja[e][c] -= ddot(&gm[d.tri], &dq[e][c]) + bending;
                }
            }
        }
        // back through the interpolation, the map and the filter
        let n = self.grid.len();
        let mut gradient = vec![0.0; self.variables()];
        for s in 0..self.slots {
            let mut djn = vec![[0.0; 3]; n];
            for (e, d) in self.tris.iter().enumerate().filter(|(_, d)| d.slot == s) {
                for &(k, w) in &d.weights {
                    for c in 0..3 {
                        djn[k][c] += w * dja[e][c];
                    }
                }
            }
            let mut gt = vec![0.0; 2 * n];
            for k in 0..n {
                let da = &nodal[s].1[k];
                for v in 0..2 {
                    gt[2 * k + v] = (0..3).map(|c| da[v][c] * djn[k][c]).sum();
                }
            }
            gradient[s * 2 * n..(s + 1) * 2 * n].copy_from_slice(&self.filter.apply_transpose(&gt));
        }
        let adjoint_seconds = t1.elapsed().as_secs_f64();
        self.earlier = self.warm.replace(positions.clone());
        Ok(Evaluated {
            objective,
            gradient,
            positions,
            newton_iterations,
            cold_restart,
            forward_seconds,
            adjoint_seconds,
        })
    }

    /// Sets the states the next evaluation starts from.
    pub fn set_warm(&mut self, positions: Vec<Vec<[f64; 3]>>) {
        self.warm = Some(positions);
        self.earlier = None;
    }

    /// The next evaluation load-steps from the flat sheet.
    pub fn clear_warm(&mut self) {
        self.warm = None;
        self.earlier = None;
    }

    /// The measures of state `x` at pressure `p`.
    pub fn measures(&self, x: &[[f64; 3]], p: f64) -> Measures {
        measure(&self.model.mesh, x, p, self.model.volume(x))
    }
}

/// Runs the optimisation.
pub fn optimise(problem: &OptimisationProblem, progress: &dyn Progress) -> Result<Optimised, OptimiseError> {
    let t_all = Instant::now();
    let s = &problem.settings;
    let mut ev = Evaluator::new(problem)?;
    let nvar = ev.variables();
    let mut report = OptimisationReport {
        variables: nvar,
        designed_triangles: ev.designed_triangles(),
        dofs: ev.model.dofs(),
        iterations: 0,
        converged: false,
        stop_reason: String::new(),
        initial_objective: 0.0,
        final_objective: 0.0,
        forward_solves: 0,
        cold_restarts: 0,
        adjoint_solves: 0,
        starts: Vec::new(),
        start: 0,
        flat_restarts: 0,
        from_flat: true,
        forward_seconds: 0.0,
        adjoint_seconds: 0.0,
        total_seconds: 0.0,
        warm: SolveReport::default(),
        cold: SolveReport::default(),
        earlier_starts: 0,
    };
    let pmax = *ev.pressures().last().ok_or_else(|| OptimiseError::NoPressures(Vec::new()))?;
    let npress = ev.pressures().len();
    let tally = |r: &mut OptimisationReport, e: &Evaluated| {
        r.forward_solves += npress;
        r.adjoint_solves += npress;
        r.cold_restarts += e.cold_restart as usize;
        r.forward_seconds += e.forward_seconds;
        r.adjoint_seconds += e.adjoint_seconds;
    };
    progress.begin("optimisation", s.max_iterations as u64);
    // the starts, each solved from the flat sheet; the first must converge, the simple ones may not
    // (an earlier optimum given as the start replaces them)
    let given = problem.initial.as_ref().filter(|x0| x0.len() == nvar);
    let candidates = if given.is_some() { Vec::new() } else { starts(s) };
    let mut x = match (given, candidates.first()) {
        (Some(x0), _) => x0.clone(),
        (None, Some(&(angles, strength))) => ev.uniform(angles, strength),
        (None, None) => ev.uniform(s.initial_angles(), s.initial_strength),
    };
    let mut cur = ev.evaluate(&x).map_err(|e| {
        progress.finish();
        OptimiseError::Initial(e)
    })?;
    tally(&mut report, &cur);
    if let Some(&(angles, strength)) = candidates.first() {
        report.starts.push(Start { angles_deg: angles, strength, objective: Some(cur.objective) });
    }
    for (i, &(angles, strength)) in candidates.iter().enumerate().skip(1) {
        let xs = ev.uniform(angles, strength);
        ev.clear_warm();
        let objective = ev.evaluate(&xs).ok().map(|e| {
            tally(&mut report, &e);
            let j = e.objective;
            if j < cur.objective {
                report.start = i;
                (x, cur) = (xs, e);
            }
            j
        });
        report.starts.push(Start { angles_deg: angles, strength, objective });
    }
    ev.set_warm(cur.positions.clone());
    let j0 = cur.objective.max(1e-300);
    report.initial_objective = cur.objective;
    let record = |it: usize, e: &Evaluated, change: f64, backtracks: usize, ev: &Evaluator| Iteration {
        from_flat: false,
        iteration: it,
        objective: e.objective,
        constraint: -1.0,
        change,
        newton_iterations: e.newton_iterations,
        backtracks,
        forward_seconds: e.forward_seconds,
        adjoint_seconds: e.adjoint_seconds,
        measures: ev.measures(e.positions.last().expect("one pressure"), pmax),
    };
    let mut history = vec![record(0, &cur, 0.0, 0, &ev)];
    let mut it = 0;
    for round in 0..=FLAT_ROUNDS {
        let round_start = history.len() - 1;
        report.converged = false;
        let (lo, hi) = (vec![-1.0; nvar], vec![1.0; nvar]);
        let mut mma = Mma::new(lo, hi, &x, MmaSettings { move_limit: s.move_limit, ..Default::default() });
        // MMA sees J scaled to 10 at the start and one inactive constraint
        let scale = 10.0 / j0;
        for _ in 0..s.max_iterations {
            it += 1;
            let evaluation = Evaluation {
                f0: scale * cur.objective,
                df0: cur.gradient.iter().map(|g| scale * g).collect(),
                f: vec![-1.0],
                df: vec![vec![0.0; nvar]],
            };
            let mut xn = mma.step(&x, &evaluation);
            if xn.iter().any(|v| !v.is_finite()) {
                progress.finish();
                return Err(OptimiseError::NonFinite(it));
            }
            let mut backtracks = 0;
            let next = loop {
                let last = backtracks >= MAX_BACKTRACKS;
                match ev.evaluate(&xn) {
                    Ok(e)
                        if e.objective.is_finite() && e.gradient.iter().all(|g| g.is_finite())
                        // a step that raises the objective overshot (or jumped to another
                        // equilibrium branch): halve it, from the last good state
                        && (e.objective <= cur.objective * (1.0 + 1e-9) || last) =>
                    {
                        break e;
                    }
                    Ok(_) if last => {
                        progress.finish();
                        return Err(OptimiseError::NonFinite(it));
                    }
                    Err(e) if last => {
                        progress.finish();
                        return Err(OptimiseError::Stalled {
                            iteration: it,
                            backtracks,
                            objective: cur.objective,
                            source: e,
                        });
                    }
                    _ => {}
                }
                backtracks += 1;
                ev.set_warm(cur.positions.clone());
                xn.iter_mut().zip(&x).for_each(|(a, b)| *a = 0.5 * (*a + b));
            };
            if backtracks > 0 {
                // the move limit was too long for this stretch of the design space
                mma.settings.move_limit = (0.5 * mma.settings.move_limit).max(0.01 * s.move_limit);
            }
            if next.objective > cur.objective * (1.0 + 1e-9) {
                tally(&mut report, &next);
                // no step along MMA's direction lowers the objective: stay at the last good design
                ev.set_warm(cur.positions.clone());
                report.iterations = it;
                report.converged = true;
                report.stop_reason = format!(
                    "no descent: {MAX_BACKTRACKS} halvings of MMA's step did not lower the objective (a local optimum to within the solver's accuracy)"
                );
                break;
            }
            tally(&mut report, &next);
            let change = xn.iter().zip(&x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            x = xn;
            cur = next;
            history.push(record(it, &cur, change, backtracks, &ev));
            report.iterations = it;
            progress.set(
                it as u64,
                &format!("J = {:.4e} ({:.1} % of the start)", cur.objective, 100.0 * cur.objective / j0),
            );
            let n = history.len() - 1;
            if n >= round_start + WINDOW {
                let back = history[n - WINDOW].objective;
                if (back - cur.objective).abs() <= s.tolerance * cur.objective.abs().max(1e-12 * j0) {
                    report.converged = true;
                    report.stop_reason = format!(
                        "converged: the objective changed by less than {} (relative) over {WINDOW} iterations",
                        s.tolerance
                    );
                    break;
                }
            }
        }
        if !report.converged {
            report.stop_reason = format!("iteration limit ({} iterations)", s.max_iterations);
        }
        // the optimum as the actuator is inflated: from the flat sheet. The warm-started solves
        // follow the design's path, and a design with more than one equilibrium can leave the
        // one inflation reaches; then the optimisation goes on from that one.
        ev.clear_warm();
        let Ok(flat) = ev.evaluate(&x) else {
            // not reached from the flat sheet at all: the warm-started optimum stays, flagged
            report.from_flat = false;
            ev.set_warm(cur.positions.clone());
            break;
        };
        tally(&mut report, &flat);
        let moved = flat
            .positions
            .iter()
            .zip(&cur.positions)
            .flat_map(|(a, b)| a.iter().zip(b))
            .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]).hypot(a[2] - b[2]))
            .fold(0.0f64, f64::max);
        let same = (flat.objective - cur.objective).abs() <= FLAT_MATCH * cur.objective.abs().max(1e-12 * j0)
            || moved <= FLAT_STATE_MM;
        if same {
            report.from_flat = true;
            ev.set_warm(cur.positions.clone());
            break;
        }
        report.from_flat = false;
        if round == FLAT_ROUNDS {
            // the last round's optimum stays (the warm-started equilibrium), flagged
            ev.set_warm(cur.positions.clone());
            break;
        }
        report.flat_restarts += 1;
        ev.set_warm(flat.positions.clone());
        cur = flat;
        history.push(Iteration { from_flat: true, ..record(it, &cur, 0.0, 0, &ev) });
    }
    progress.finish();
    report.final_objective = cur.objective;
    report.total_seconds = t_all.elapsed().as_secs_f64();
    (report.warm, report.cold) = (ev.warm_work.clone(), ev.cold_work.clone());
    report.earlier_starts = ev.earlier_starts;
    let fields = ev.fields(&x);
    let field_of = |face: Face| -> Option<GridField> {
        match (face, &problem.roles[0], &problem.roles[1]) {
            (Face::Top, Role::Designed, _) => Some(fields[0].clone()),
            (Face::Bottom, _, Role::Tied) => Some(fields[0].clone()),
            (Face::Bottom, Role::Designed, Role::Designed) => Some(fields[1].clone()),
            (Face::Bottom, _, Role::Designed) => Some(fields[0].clone()),
            _ => None,
        }
    };
    let volumes = cur.positions.iter().map(|x| ev.model.volume(x)).collect();
    Ok(Optimised {
        fields: [field_of(Face::Top), field_of(Face::Bottom)],
        history,
        report,
        pressures_kpa: ev.pressures().to_vec(),
        positions: cur.positions,
        volumes,
        variables: x,
    })
}

#[cfg(test)]
mod tests;
