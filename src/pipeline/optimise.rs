//! The orientation optimisation of a scene's designed faces: its problem built from the scene,
//! solved or reused, and the optimised fields put into the plan.

use std::time::Instant;

use serde::Serialize;
use serde_json::json;

use crate::error::Result;
use crate::field::{Face, FaceField};
use crate::pattern::TextureSource;
use crate::progress::Progress;
use crate::scene::{FaceSource, Scene};

use super::plan::{Warning, field_key_of, turing_desc};
use super::simulate::sim_error;
use super::{Cache, Plan, Provenance, SIMULATION_ALGORITHM, face_designs, key_of, pillow_spec, solver_settings};

/// Version of the optimiser; part of its cache key.
pub const OPTIMISATION_ALGORITHM: u32 = 8;

/// A stored optimisation result.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct OptState {
    pub key: String,
    pub result: crate::optimise::Optimised,
    /// The rounds of output space mapping, when the scene asks for them.
    #[serde(default)]
    pub space_mapping: Vec<SpaceMappingRound>,
}

/// One round of output space mapping: the design optimised for `target_deg` in the continuous
/// model, its angle there and as its texture (both at the highest design pressure).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SpaceMappingRound {
    pub round: usize,
    /// The target the optimiser was given (the scene's, shifted by the last round's difference).
    pub target_deg: f64,
    pub continuous_deg: f64,
    pub texture_deg: f64,
    /// The textured pillow's size and solve.
    pub texture_dofs: usize,
    pub texture_newton_iterations: usize,
}

/// The optimisation's result with what is needed to report it.
#[derive(Debug, Clone)]
pub struct OptOutcome {
    pub state: OptState,
    pub mesh: crate::mesh::Mesh,
    /// The paper's measures of the optimised design at each design pressure.
    pub measures: Vec<crate::fem::measures::Measures>,
    pub stiffness_x: Vec<f64>,
    pub settings: crate::scene::OptimisationSettings,
    pub provenance: Provenance,
}

/// Warnings about an optimisation: an optimum that inflation from the flat sheet does not reach.
pub fn optimisation_warnings(o: &OptOutcome) -> Vec<Warning> {
    let r = &o.state.result.report;
    if r.from_flat {
        return Vec::new();
    }
    vec![Warning {
        message: format!(
            "the optimum's equilibrium is not the one inflation from the flat sheet reaches (after {} more round(s) of optimisation from that one): `fspa simulate` inflates the design to another shape",
            r.flat_restarts
        ),
        remedy: "simulate the design and compare; try another start (optimisation.initial_angle_deg) or a larger clamp"
            .into(),
    }]
}

/// The shell model settings the optimiser uses: the scene's `[simulation]` (defaults when absent).
pub fn optimisation_model(scene: &Scene) -> crate::scene::SimulationSettings {
    // the optimiser's designs are continuous: a textured mesh's refinement is not its business
    crate::scene::SimulationSettings { texture_edge_mm: None, ..scene.simulation.clone().unwrap_or_default() }
}

/// The optimiser's model of a scene: its settings and pillow (clamped at the start for twisting,
/// whatever the scene's support: a free twisting pillow has no reference to twist against).
pub fn optimisation_pillow(plan: &Plan) -> (crate::scene::SimulationSettings, crate::fem::pillow::PillowSpec) {
    use crate::fem::pillow::Boundary;
    let s = &plan.scene;
    let sim = optimisation_model(s);
    let mut pillow = pillow_spec(plan, &sim);
    if s.optimisation.as_ref().is_some_and(|o| o.objective == crate::scene::ObjectiveKind::Twist) {
        pillow.boundary = Boundary::ClampedStart { length_mm: s.sheet.seal_band_mm.max(sim.mesh_size_mm) };
    }
    (sim, pillow)
}

/// Runs the orientation optimisation when a face's orientation is `optimise` (None otherwise),
/// reusing a cached result when nothing it depends on changed: the sheet, materials, the
/// optimisation and model settings, and the designs of the faces that are not optimised. The
/// pattern, CAM and embroidery settings are not among them.
pub fn run_optimisation(
    plan: &Plan,
    cache: &dyn Cache<OptState>,
    progress: &dyn Progress,
) -> Result<Option<OptOutcome>> {
    use crate::fem::pillow::{Boundary, build};
    use crate::optimise::{OptimisationProblem, Role, optimise};
    if !plan.faces.iter().any(|f| f.optimised) {
        return Ok(None);
    }
    let s = &plan.scene;
    let settings = s.optimisation.clone().expect("validated: an optimised face has [optimisation]");
    let (sim, pillow) = optimisation_pillow(plan);
    let continuous = crate::scene::SimulationSettings { design: crate::scene::SimDesign::Continuous, ..sim.clone() };
    let owned = face_designs(plan, None, &continuous);
    let tied = s.orientation.bottom == FaceSource::SameAsTop;
    let roles: Vec<Role> = plan
        .faces
        .iter()
        .zip(&owned)
        .map(|(f, d)| match (f.face, f.optimised) {
            (Face::Bottom, true) if tied => Role::Tied,
            (_, true) => Role::Designed,
            (_, false) => Role::Fixed(d.as_design()),
        })
        .collect();
    let roles: [Role; 2] = [roles[0].clone(), roles[1].clone()];
    let filter_radius_mm = settings.filter_radius_mm.unwrap_or(s.pattern.pitch_mm);
    let spacing_mm = settings.design_spacing_mm.unwrap_or(sim.mesh_size_mm);
    let fixed: Vec<Option<&str>> = plan.faces.iter().map(|f| (!f.optimised).then_some(f.field_key.as_str())).collect();
    let key = key_of(&json!({
        "stage": "optimise", "algorithm": OPTIMISATION_ALGORITHM, "simulation": SIMULATION_ALGORITHM,
        "sheet": plan.sheet_key(), "materials": plan.materials(), "settings": settings, "model": sim,
        "clamped": matches!(pillow.boundary, Boundary::ClampedStart { .. }), "tied": tied, "fixed": fixed,
        "filter_radius_mm": filter_radius_mm, "spacing_mm": spacing_mm, "zone": plan.zone, "valve": plan.valve,
        // space mapping solves the grown texture: the pattern settings are its inputs too
        "pattern": (settings.space_mapping_rounds > 0).then_some(&s.pattern),
    }));
    // the optimiser's solves (its space mapping's textured ones too) keep the plain Newton
    let solver = crate::fem::SolverSettings { elimination: false, twist: false, ..solver_settings(&sim) };
    let problem = OptimisationProblem {
        pillow: pillow.clone(),
        solver,
        settings: settings.clone(),
        roles,
        filter_radius_mm,
        spacing_mm,
        initial: None,
    };
    let (state, provenance) = match cache.lookup(&key) {
        Some(st) => (st, Provenance::Cached),
        None => {
            let t0 = Instant::now();
            let (result, space_mapping) = if settings.space_mapping_rounds > 0 {
                space_map(plan, problem.clone(), &sim, progress)?
            } else {
                (optimise(&problem, progress)?, Vec::new())
            };
            (OptState { key, result, space_mapping }, Provenance::Computed { seconds: t0.elapsed().as_secs_f64() })
        }
    };
    // the optimised design's model, for the measures and shapes
    let fields: Vec<Option<FaceField>> = state.result.fields.iter().map(|f| f.clone().map(FaceField::Grid)).collect();
    let vf = s.materials.stiff_fraction;
    let designs: Vec<crate::fem::pillow::FaceDesign> = (0..2)
        .map(|i| match (&fields[i], &problem.roles[i]) {
            (Some(f), _) => crate::fem::pillow::FaceDesign::Continuous { field: f, vf },
            (None, Role::Fixed(d)) => d.clone(),
            (None, _) => crate::fem::pillow::FaceDesign::Bare,
        })
        .collect();
    let (model, _) = build(&pillow, &designs[0], &designs[1]).map_err(sim_error)?;
    let r = &state.result;
    let measures = r
        .positions
        .iter()
        .zip(&r.pressures_kpa)
        .zip(&r.volumes)
        .map(|((x, p), v)| crate::fem::measures::measure(&model.mesh, x, *p, *v))
        .collect();
    Ok(Some(OptOutcome {
        stiffness_x: model.stiffness_x(),
        mesh: model.mesh.clone(),
        measures,
        settings,
        state,
        provenance,
    }))
}

/// Puts the optimised fields into the plan: each optimised face's texture grows along its field
/// (a tied bottom face shares the top face's field, key and texture).
pub fn apply_optimised(plan: &mut Plan, o: &OptOutcome) {
    for f in plan.faces.iter_mut().filter(|f| f.optimised) {
        let Some(grid) = o.state.result.field(f.face) else { continue };
        let same_as_top = f.face == Face::Bottom && plan.scene.orientation.bottom == FaceSource::SameAsTop;
        let slot = if same_as_top { Face::Top } else { f.face };
        let desc = turing_desc(&plan.scene, &plan.shape, json!({"optimised": o.state.key, "face": slot}));
        f.source = TextureSource::Turing(FaceField::Grid(grid.clone()));
        f.key = key_of(&desc);
        f.field_key = field_key_of(&desc);
        f.origin = format!(
            "optimised for {} ({} iterations, objective {:.3e} from {:.3e})",
            o.settings.objective.name(),
            o.state.result.report.iterations,
            o.state.result.report.final_objective,
            o.state.result.report.initial_objective
        );
    }
}

/// The angle of `measures` the objective targets (bend about y, or twist).
fn objective_angle(settings: &crate::scene::OptimisationSettings, m: &crate::fem::measures::Measures) -> f64 {
    match settings.objective {
        crate::scene::ObjectiveKind::Twist => m.twist_deg,
        _ => m.bend_angle_deg,
    }
}

/// The optimised design grown into its texture and inflated at the highest design pressure (the
/// optimiser's pillow, refined toward the patches' edges): its objective angle, dofs and Newton
/// iterations.
fn texture_angle(
    plan: &Plan,
    problem: &crate::optimise::OptimisationProblem,
    result: &crate::optimise::Optimised,
    sim: &crate::scene::SimulationSettings,
    round: usize,
    progress: &dyn Progress,
) -> Result<(f64, usize, usize)> {
    use crate::scene::{SimDesign, SimulationSettings};
    let mut grown = plan.clone();
    let same_as_top = plan.scene.orientation.bottom == FaceSource::SameAsTop;
    for f in grown.faces.iter_mut().filter(|f| f.optimised) {
        let Some(grid) = result.field(f.face) else { continue };
        let slot = if f.face == Face::Bottom && same_as_top { Face::Top } else { f.face };
        f.source = TextureSource::Turing(FaceField::Grid(grid.clone()));
        f.key = key_of(&turing_desc(&plan.scene, &plan.shape, json!({"space mapping round": round, "face": slot})));
    }
    let patterns = super::run_patterns(&grown, &super::NoCache, progress)?;
    let edge = problem.settings.space_mapping_edge_mm.unwrap_or(plan.scene.pattern.pitch_mm / 8.0);
    let textured = SimulationSettings { design: SimDesign::Texture, texture_edge_mm: Some(edge), ..sim.clone() };
    let owned = face_designs(&grown, Some(&patterns), &textured);
    let designs: Vec<crate::fem::pillow::FaceDesign> = owned.iter().map(|d| d.as_design()).collect();
    let spec = crate::fem::pillow::PillowSpec { texture_edge_mm: Some(edge), ..problem.pillow.clone() };
    let (mut model, start) = crate::fem::pillow::build(&spec, &designs[0], &designs[1]).map_err(sim_error)?;
    let pmax = result.pressures_kpa.iter().copied().fold(0.0, f64::max);
    let (eqs, report) = model.solve(&[pmax], &problem.solver, &start, progress).map_err(|(e, _)| sim_error(e))?;
    let e = &eqs[0];
    let m = crate::fem::measures::measure(&model.mesh, &e.x, pmax, e.volume);
    Ok((objective_angle(&problem.settings, &m), model.dofs(), report.newton_iterations))
}

/// Output space mapping (Bandler et al. 1994; Koziel, Bandler and Madsen 2006): the continuous
/// model is the cheap one, the grown texture's pillow the fine one. Each round solves the
/// texture of the last optimum and shifts the optimiser's target by the difference between the
/// texture's angle and the continuous design's, `t_{k+1} = t_0 - (theta_tex(x_k) - theta_cont(x_k))`,
/// then optimises again from that optimum: where the two models differ by an offset that
/// changes slowly with the design, the texture of the final design meets the scene's target.
/// Returns the final optimum and every round (the last one's texture solved too).
fn space_map(
    plan: &Plan,
    mut problem: crate::optimise::OptimisationProblem,
    sim: &crate::scene::SimulationSettings,
    progress: &dyn Progress,
) -> Result<(crate::optimise::Optimised, Vec<SpaceMappingRound>)> {
    use crate::scene::ObjectiveKind;
    let rounds = problem.settings.space_mapping_rounds;
    let twist = problem.settings.objective == ObjectiveKind::Twist;
    let target0 = if twist { problem.settings.twist_deg } else { problem.settings.bend_deg };
    let mut target = target0;
    let mut result = crate::optimise::optimise(&problem, progress)?;
    let starts = (result.report.starts.clone(), result.report.start);
    let mut out = Vec::new();
    for round in 0..=rounds {
        let continuous = result.history.last().map_or(0.0, |h| objective_angle(&problem.settings, &h.measures));
        let (texture, dofs, its) = texture_angle(plan, &problem, &result, sim, round, progress)?;
        out.push(SpaceMappingRound {
            round,
            target_deg: target,
            continuous_deg: continuous,
            texture_deg: texture,
            texture_dofs: dofs,
            texture_newton_iterations: its,
        });
        if round == rounds {
            break;
        }
        // the shifted target, kept inside what the scene accepts (and off zero)
        target = (target0 - (texture - continuous)).clamp(-299.0, 299.0);
        if target.abs() < 1.0 {
            target = target0.signum();
        }
        if twist {
            problem.settings.twist_deg = target;
        } else {
            problem.settings.bend_deg = target;
        }
        problem.initial = Some(result.variables.clone());
        result = crate::optimise::optimise(&problem, progress)?;
    }
    // the first optimisation chose the start; the later ones start from the last optimum
    (result.report.starts, result.report.start) = starts;
    Ok((result, out))
}
