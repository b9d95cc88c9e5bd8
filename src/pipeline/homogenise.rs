//! The texture law of a scene (`materials.micromechanics = "texture"`): measured on cells grown
//! with the scene's pattern settings and materials ([`crate::homogenise`]), or reused, and put
//! into the plan, so that every continuous model the later stages build (the optimiser's,
//! simulate's, verify's design) uses it. Cached by exactly what it depends on: the pattern
//! settings, the materials and the cell settings, not the sheet or the fields.

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::error::Result;
use crate::homogenise::{HOMOGENISE_ALGORITHM, LawReport, texture_law};
use crate::material::{Micromechanics, TextureLaw};
use crate::progress::Progress;

use super::{Cache, Plan, Provenance, key_of};

/// A stored texture law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LawState {
    pub key: String,
    pub law: TextureLaw,
    pub report: LawReport,
}

/// The law with where it came from.
#[derive(Debug, Clone)]
pub struct LawOutcome {
    pub state: LawState,
    pub provenance: Provenance,
}

/// The cache key of the scene's texture law.
pub fn law_key(plan: &Plan) -> String {
    let s = &plan.scene;
    key_of(&json!({
        "stage": "homogenise", "algorithm": HOMOGENISE_ALGORITHM, "pattern": s.pattern,
        "materials": s.materials.resolve(), "cell": s.homogenise.clone().unwrap_or_default(),
    }))
}

/// Measures (or reuses) the texture law when the scene asks for it and puts it into `plan`;
/// None when the scene uses another law, or when `compute` is false and the cache does not hold
/// it.
pub fn run_homogenisation(
    plan: &mut Plan,
    cache: &dyn Cache<LawState>,
    compute: bool,
    progress: &dyn Progress,
) -> Result<Option<LawOutcome>> {
    if plan.scene.materials.micromechanics != Micromechanics::Texture {
        return Ok(None);
    }
    let key = law_key(plan);
    let (state, provenance) = match cache.lookup(&key) {
        Some(st) => (st, Provenance::Cached),
        None if !compute => return Ok(None),
        None => {
            let t0 = Instant::now();
            let s = &plan.scene;
            let (law, report) =
                texture_law(&s.pattern, &s.materials.resolve(), &s.homogenise.clone().unwrap_or_default(), progress)?;
            (LawState { key, law, report }, Provenance::Computed { seconds: t0.elapsed().as_secs_f64() })
        }
    };
    plan.texture_law = Some(Arc::new(state.law.clone()));
    Ok(Some(LawOutcome { state, provenance }))
}
