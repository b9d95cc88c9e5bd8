//! The inflation simulation of a scene: its shell model (mesh, materials, supports, solver
//! settings) built from the scene, solved or reused, and measured.

use std::time::Instant;

use serde::Serialize;
use serde_json::json;

use crate::error::{Error, Result};
use crate::field::{FaceField, Tensor2};
use crate::pattern::{FacePattern, TextureSource};
use crate::progress::Progress;

use super::{Cache, FaceOutcome, Plan, Provenance, Warning, key_of};

/// Version of the simulation; part of its cache key (and the optimiser's and verification's).
/// 8: the union jack's diagonals run away from the sheet's centre; 9: the bending curvature in
/// divergence form; 10: the shell model's fibres averaged at the nodes; 11: nonlinear elimination
/// on textured pillows; 12: the texture law's invariants interpolated as measured (its shear
/// between the measured strengths); 13: a triangle's membrane resists the collapse of its area;
/// 14: that barrier grows without bound as the area vanishes.
pub const SIMULATION_ALGORITHM: u32 = 14;
/// Version of the textured pillow's model (level set, laminate edge triangles, edge
/// refinement); part of the simulation's and the verification's cache keys.
pub const TEXTURE_MODEL: u32 = 2;

/// A stored simulation result.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SimState {
    pub key: String,
    pub pressures_kpa: Vec<f64>,
    pub positions: Vec<Vec<[f64; 3]>>,
    pub volumes: Vec<f64>,
    pub report: crate::fem::SolveReport,
}

/// The simulation's result.
#[derive(Debug, Clone)]
pub struct SimOutcome {
    pub state: SimState,
    pub mesh: crate::mesh::Mesh,
    pub measures: Vec<crate::fem::measures::Measures>,
    /// Membrane stiffness along x of every triangle (Q11), MPa, for the VTK files.
    pub stiffness_x: Vec<f64>,
    pub design: crate::scene::SimDesign,
    pub provenance: Provenance,
}

/// The Newton solver's settings from a scene's `[simulation]`.
pub fn solver_settings(sim: &crate::scene::SimulationSettings) -> crate::fem::SolverSettings {
    let s = crate::fem::SolverSettings {
        tol: sim.tolerance,
        max_iterations: sim.max_iterations,
        initial_step_kpa: sim.initial_step_kpa,
        max_step_kpa: sim.max_step_kpa,
        bending: sim.bending,
        ..Default::default()
    };
    // nonlinear elimination on textured pillows: their thin soft flaps stall Newton's line
    // search; continuous designs keep the plain Newton (BENCHMARKS.md, "Nonlinear elimination");
    // `twist` takes their progressive twist as a rotation too (BENCHMARKS.md, "The pillow's
    // twist as a rotation")
    let textured = sim.design == crate::scene::SimDesign::Texture;
    match sim.solver {
        crate::scene::SolverStrategy::Default if textured => s.with_elimination(),
        crate::scene::SolverStrategy::Twist if textured => s.with_elimination().with_twist(),
        crate::scene::SolverStrategy::Stepped if textured => s.stepped().with_elimination(),
        crate::scene::SolverStrategy::Default
        | crate::scene::SolverStrategy::NoElimination
        | crate::scene::SolverStrategy::Twist => s,
        crate::scene::SolverStrategy::Stepped => s.stepped(),
        crate::scene::SolverStrategy::Previous => s.previous(),
    }
}

/// Whether the shell model can take an outline sheet: it needs the actuator's axis (a straight
/// line from the valve to the tip inside the chamber, [`crate::outline::axis`]) and a mesh whose
/// stations along it find the outline on both sides. Tried on a coarse mesh (milliseconds).
pub fn outline_model_check(shape: &crate::outline::SheetShape) -> std::result::Result<(), String> {
    let b = shape.bounds();
    let h = (b.width().min(b.height()) / 10.0).max(shape.seal_band_mm);
    let chamber = (shape.seal_band_mm > 0.0).then_some(&shape.chamber.outer[..]);
    let a = shape.axis.as_ref().map_err(Clone::clone)?;
    let axis = crate::mesh::outline::OutlineAxis {
        start: a.start,
        tip: a.tip,
        dir: a.dir,
        clamp: shape.valve.as_ref().map(|v| v.edge),
    };
    crate::mesh::pillow_outline(&shape.outline, chamber, h, &|_, _| crate::mesh::Zone::Texture, &axis)
        .map_err(|e| e.0)?;
    Ok(())
}

/// The pillow specification of a scene.
pub fn pillow_spec(plan: &Plan, sim: &crate::scene::SimulationSettings) -> crate::fem::pillow::PillowSpec {
    use crate::fem::pillow::{Boundary, PillowSpec};
    let s = &plan.scene;
    PillowSpec {
        length_mm: s.sheet.length_mm,
        width_mm: s.sheet.width_mm,
        mesh_size_mm: sim.mesh_size_mm,
        zone: plan.zone,
        valve: plan.valve,
        materials: plan.materials(),
        boundary: match sim.boundary {
            crate::scene::SimBoundary::Free => Boundary::Free,
            crate::scene::SimBoundary::ClampedStart => {
                Boundary::ClampedStart { length_mm: s.sheet.seal_band_mm.max(sim.mesh_size_mm) }
            }
        },
        bending: sim.bending,
        model: sim.model,
        membrane: sim.membrane,
        texture_edge_mm: sim.texture_edge_mm,
        outline: plan.shape.rect.is_none().then(|| std::sync::Arc::new(plan.shape.clone())),
        diagonals: sim.diagonals,
    }
}

/// A face design that owns its field (stripes become a uniform field at their duty).
pub enum OwnedDesign<'a> {
    Continuous { field: std::borrow::Cow<'a, FaceField>, vf: f64 },
    Texture(&'a FacePattern),
    Bare,
}

impl OwnedDesign<'_> {
    pub fn as_design(&self) -> crate::fem::pillow::FaceDesign<'_> {
        use crate::fem::pillow::FaceDesign;
        match self {
            OwnedDesign::Continuous { field, vf } => FaceDesign::Continuous { field: field.as_ref(), vf: *vf },
            OwnedDesign::Texture(p) => FaceDesign::Texture(p),
            OwnedDesign::Bare => FaceDesign::Bare,
        }
    }
}

/// What each face is made of for the simulation: the continuous field (stripes homogenised at
/// their duty), or the binarised texture.
pub fn face_designs<'a>(
    plan: &'a Plan,
    patterns: Option<&'a [FaceOutcome]>,
    sim: &crate::scene::SimulationSettings,
) -> Vec<OwnedDesign<'a>> {
    use crate::scene::SimDesign;
    use std::borrow::Cow;
    plan.faces
        .iter()
        .enumerate()
        .map(|(i, f)| match (sim.design, &f.source) {
            (_, TextureSource::Bare) => OwnedDesign::Bare,
            (SimDesign::Continuous, TextureSource::Turing(field)) => {
                OwnedDesign::Continuous { field: Cow::Borrowed(field), vf: plan.scene.materials.stiff_fraction }
            }
            (SimDesign::Continuous, TextureSource::Stripes { angle, duty, .. }) => OwnedDesign::Continuous {
                field: Cow::Owned(FaceField::Uniform(Tensor2::from_angle(*angle, 1.0))),
                vf: *duty,
            },
            (SimDesign::Texture, _) => match patterns {
                Some(p) => OwnedDesign::Texture(&p[i].pattern),
                None => OwnedDesign::Bare,
            },
        })
        .collect()
}

/// A simulation's model built from the plan, before it is solved or looked up, with the pillow
/// and the faces' designs it was built from (a coarse-mesh start builds coarser models of them).
struct Prepared<'a> {
    key: String,
    spec: crate::fem::pillow::PillowSpec,
    owned: Vec<OwnedDesign<'a>>,
    model: crate::fem::Model,
    start: Vec<[f64; 3]>,
    stiffness_x: Vec<f64>,
    targets: Vec<f64>,
    design: crate::scene::SimDesign,
}

impl<'a> Prepared<'a> {
    fn new(
        plan: &'a Plan,
        patterns: Option<&'a [FaceOutcome]>,
        sim: &crate::scene::SimulationSettings,
    ) -> Result<Self> {
        use crate::fem::pillow::{FaceDesign, build};
        use crate::scene::SimDesign;
        let spec = pillow_spec(plan, sim);
        let design_keys: Vec<&str> = match sim.design {
            SimDesign::Continuous => plan.faces.iter().map(|f| f.field_key.as_str()).collect(),
            SimDesign::Texture => plan.faces.iter().map(|f| f.key.as_str()).collect(),
        };
        let key = key_of(&json!({
            "stage": "simulate", "algorithm": SIMULATION_ALGORITHM, "texture_model": TEXTURE_MODEL, "sheet": plan.sheet_key(), "materials": plan.materials(),
            "settings": sim, "faces": design_keys, "zone": plan.zone, "valve": plan.valve,
        }));
        let owned = face_designs(plan, patterns, sim);
        let designs: Vec<FaceDesign> = owned.iter().map(|d| d.as_design()).collect();
        let (model, start) = build(&spec, &designs[0], &designs[1]).map_err(sim_error)?;
        let stiffness_x = model.stiffness_x();
        let mut targets = sim.pressures_kpa.clone();
        targets.sort_by(f64::total_cmp);
        targets.dedup();
        Ok(Prepared { key, spec, owned, model, start, stiffness_x, targets, design: sim.design })
    }

    /// The cached state of exactly this model, if the cache holds it.
    fn lookup(&self, cache: &dyn Cache<SimState>) -> Option<SimState> {
        cache.lookup(&self.key).filter(|st| {
            st.positions.len() == self.targets.len()
                && st.positions.iter().all(|p| p.len() == self.model.mesh.nodes.len())
        })
    }

    fn outcome(self, state: SimState, provenance: Provenance) -> SimOutcome {
        let measures = state
            .positions
            .iter()
            .zip(&state.pressures_kpa)
            .zip(&state.volumes)
            .map(|((x, p), v)| crate::fem::measures::measure(&self.model.mesh, x, *p, *v))
            .collect();
        SimOutcome {
            state,
            mesh: self.model.mesh,
            measures,
            stiffness_x: self.stiffness_x,
            design: self.design,
            provenance,
        }
    }
}

/// Simulates the inflation of the design (continuous or as textured), reusing a cached result
/// when nothing it depends on changed.
pub fn run_simulation(
    plan: &Plan,
    patterns: Option<&[FaceOutcome]>,
    sim: &crate::scene::SimulationSettings,
    cache: &dyn Cache<SimState>,
    progress: &dyn Progress,
) -> Result<SimOutcome> {
    let mut prep = Prepared::new(plan, patterns, sim)?;
    if let Some(st) = prep.lookup(cache) {
        return Ok(prep.outcome(st, Provenance::Cached));
    }
    let t0 = Instant::now();
    let settings = solver_settings(sim);
    let solved = if sim.start.coarse(sim.design) {
        let Prepared { spec, owned, model, start, targets, .. } = &mut prep;
        let designs: Vec<crate::fem::pillow::FaceDesign> = owned.iter().map(|d| d.as_design()).collect();
        crate::fem::levels::solve_coarse_first(
            spec,
            &designs[0],
            &designs[1],
            model,
            start,
            targets,
            &settings,
            progress,
        )
    } else {
        prep.model.solve(&prep.targets, &settings, &prep.start, progress)
    };
    let (eqs, report) = solved.map_err(|(e, _)| sim_error(e))?;
    let st = SimState {
        key: prep.key.clone(),
        pressures_kpa: eqs.iter().map(|e| e.p_kpa).collect(),
        volumes: eqs.iter().map(|e| e.volume).collect(),
        positions: eqs.into_iter().map(|e| e.x).collect(),
        report,
    };
    Ok(prep.outcome(st, Provenance::Computed { seconds: t0.elapsed().as_secs_f64() }))
}

/// The simulation's result when `cache` holds it for exactly these inputs; nothing is solved
/// (the job sheet shows a prediction an earlier command computed, never a stale one).
pub fn cached_simulation(
    plan: &Plan,
    patterns: Option<&[FaceOutcome]>,
    sim: &crate::scene::SimulationSettings,
    cache: &dyn Cache<SimState>,
) -> Result<Option<SimOutcome>> {
    let prep = Prepared::new(plan, patterns, sim)?;
    Ok(prep.lookup(cache).map(|st| prep.outcome(st, Provenance::Cached)))
}

/// Warnings about a simulation (strains past the material law's range).
pub fn simulation_warnings(sim: &SimOutcome) -> Vec<Warning> {
    sim.measures
        .iter()
        .filter(|m| m.max_strain > 0.3)
        .map(|m| Warning {
            message: format!(
                "at {} kPa the largest strain is {:.0} %, past the range of the St. Venant-Kirchhoff law (about 30 %)",
                m.p_kpa,
                100.0 * m.max_strain
            ),
            remedy: "treat the shape at this pressure as qualitative, or lower the pressure".into(),
        })
        .collect()
}

pub(super) fn sim_error(e: crate::fem::SolveError) -> Error {
    Error::Simulation(e)
}
