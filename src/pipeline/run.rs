//! The stages a command asks for, in order (the texture law first when the scene uses it), as one function from a plan to its outcomes.

use crate::error::Result;
use crate::pattern::FacePattern;
use crate::progress::Progress;
use crate::scene::SimulationSettings;

use super::verify::{Verification, verify, verify_key};
use super::{
    CamOutcome, EmbroideryOutcome, FaceOutcome, LawOutcome, LawState, OptOutcome, OptState, Plan, Provenance,
    SimOutcome, SimState, Warning, apply_optimised, cached_simulation, pattern_warnings, run_cam, run_embroidery,
    run_homogenisation, run_optimisation, run_patterns, run_simulation, simulation_warnings,
};

/// What a command runs beyond the optimisation (which runs whenever a face is `optimise`).
#[derive(Debug, Clone, Default)]
pub struct Request {
    /// The texture stage, and with it every machine-file target of the plan.
    pub patterns: bool,
    /// The simulation, with these settings.
    pub simulate: Option<SimulationSettings>,
    /// The verification (texture against design and stripes).
    pub verify: bool,
    /// The scene's simulation and verification, where not asked for, taken from the cache when
    /// it holds them for exactly these inputs (nothing is solved): what the job sheet shows of
    /// earlier commands.
    pub reuse: bool,
}

/// A cache of every stage's results.
pub trait StageCache:
    super::Cache<FacePattern>
    + super::Cache<SimState>
    + super::Cache<OptState>
    + super::Cache<Verification>
    + super::Cache<LawState>
{
}

impl<C> StageCache for C where
    C: super::Cache<FacePattern>
        + super::Cache<SimState>
        + super::Cache<OptState>
        + super::Cache<Verification>
        + super::Cache<LawState>
{
}

/// Every stage's result, None (or empty) for the stages that did not run.
#[derive(Debug, Clone)]
pub struct Outcomes {
    /// The texture law (scenes with `materials.micromechanics = "texture"`).
    pub homogenisation: Option<LawOutcome>,
    pub optimisation: Option<OptOutcome>,
    pub patterns: Vec<FaceOutcome>,
    pub cam: Option<CamOutcome>,
    pub embroidery: Option<EmbroideryOutcome>,
    pub simulation: Option<SimOutcome>,
    pub verification: Option<(Verification, Provenance)>,
    /// Warnings the stages raised (the plan's own are in [`Plan::warnings`]).
    pub warnings: Vec<Warning>,
}

/// What the run needs of the texture law: it is measured where the run builds a continuous model
/// (an optimised face, a continuous simulation, the verification), and only looked up where it
/// merely keys a result the job sheet reuses (a reused simulation or verification: without the
/// stored law there is nothing stored to reuse).
fn law_need(plan: &Plan, request: &Request) -> Option<bool> {
    use crate::scene::SimDesign;
    let optimised = plan.faces.iter().any(|f| f.optimised);
    let continuous = |s: &SimulationSettings| s.design == SimDesign::Continuous;
    if optimised || request.verify || request.simulate.as_ref().is_some_and(continuous) {
        Some(true)
    } else if request.reuse && (plan.scene.simulation.as_ref().is_some_and(continuous) || plan.scene.verify.is_some()) {
        Some(false)
    } else {
        None
    }
}

/// Runs the optimisation (when a face is designed; its fields then go into `plan`), then the
/// stages `request` asks for, reusing what `cache` holds.
pub fn run(plan: &mut Plan, request: &Request, cache: &impl StageCache, progress: &dyn Progress) -> Result<Outcomes> {
    let homogenisation = match law_need(plan, request) {
        Some(compute) => run_homogenisation(plan, cache, compute, progress)?,
        None => None,
    };
    let optimisation = run_optimisation(plan, cache, progress)?;
    if let Some(o) = &optimisation {
        apply_optimised(plan, o);
    }
    let patterns = if request.patterns { run_patterns(plan, cache, progress)? } else { Vec::new() };
    let mut warnings = pattern_warnings(&patterns);
    if let Some(o) = &optimisation {
        warnings.extend(super::optimisation_warnings(o));
    }
    let cam = run_cam(plan, &patterns)?;
    if let Some(c) = &cam {
        warnings.extend(c.warnings.iter().cloned());
    }
    let embroidery = run_embroidery(plan, &patterns)?;
    if let Some(e) = &embroidery {
        warnings.extend(e.warnings.iter().cloned());
    }
    let simulation = match (&request.simulate, &plan.scene.simulation) {
        (Some(s), _) => {
            let r = run_simulation(plan, Some(&patterns), s, cache, progress)?;
            warnings.extend(simulation_warnings(&r));
            Some(r)
        }
        (None, Some(s)) if request.reuse && !patterns.is_empty() => cached_simulation(plan, Some(&patterns), s, cache)?,
        (None, _) => None,
    };
    let verification = if request.verify {
        let v = verify(plan, &patterns, cache, progress)?;
        warnings.extend(v.0.warnings.iter().cloned());
        Some(v)
    } else if request.reuse && plan.scene.verify.is_some() && !patterns.is_empty() {
        let cached: Option<Verification> = cache.lookup(&verify_key(plan));
        cached.map(|v| (v, Provenance::Cached))
    } else {
        None
    };
    Ok(Outcomes { homogenisation, optimisation, patterns, cam, embroidery, simulation, verification, warnings })
}
