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

use super::plan::{field_key_of, turing_desc};
use super::simulate::sim_error;
use super::{Cache, Plan, Provenance, SIMULATION_ALGORITHM, face_designs, key_of, pillow_spec, solver_settings};

/// Version of the optimiser; part of its cache key.
pub const OPTIMISATION_ALGORITHM: u32 = 3;

/// A stored optimisation result.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct OptState {
    pub key: String,
    pub result: crate::optimise::Optimised,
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
        "sheet": s.sheet, "materials": plan.materials(), "settings": settings, "model": sim,
        "clamped": matches!(pillow.boundary, Boundary::ClampedStart { .. }), "tied": tied, "fixed": fixed,
        "filter_radius_mm": filter_radius_mm, "spacing_mm": spacing_mm, "zone": plan.zone, "valve": plan.valve,
    }));
    let solver = solver_settings(&sim);
    let problem = OptimisationProblem {
        pillow: pillow.clone(),
        solver,
        settings: settings.clone(),
        roles,
        filter_radius_mm,
        spacing_mm,
    };
    let (state, provenance) = match cache.lookup(&key) {
        Some(st) => (st, Provenance::Cached),
        None => {
            let t0 = Instant::now();
            let result = optimise(&problem, progress)?;
            (OptState { key, result }, Provenance::Computed { seconds: t0.elapsed().as_secs_f64() })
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
        let desc = turing_desc(&plan.scene, json!({"optimised": o.state.key, "face": slot}));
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
