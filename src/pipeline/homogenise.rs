//! The texture law of a scene (`materials.micromechanics = "texture"`): measured on cells grown
//! with the scene's pattern settings and materials ([`crate::homogenise`]), or reused, and put
//! into the plan, so that every continuous model the later stages build (the optimiser's,
//! simulate's, verify's design) uses it. Cached by exactly what it depends on: the pattern
//! settings, the materials and the cell settings, not the sheet or the fields; with
//! `[homogenise.calibration]` also the sheet and the shell model, on whose pillows the fibre
//! efficiency is measured ([`crate::homogenise::calibrate`]).

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::error::Result;
use crate::homogenise::calibrate::{CalibrationPillow, CalibrationSettings, calibrate};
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
    let cell = s.homogenise.clone().unwrap_or_default();
    let pillow = cell.calibration.as_ref().map(|_| {
        let sim = super::optimisation_model(s);
        json!({"sheet": [s.sheet.length_mm, s.sheet.width_mm, s.sheet.seal_band_mm], "simulation": sim,
            "algorithm": CALIBRATION_ALGORITHM})
    });
    key_of(&json!({
        "stage": "homogenise", "algorithm": HOMOGENISE_ALGORITHM, "pattern": s.pattern,
        "materials": s.materials.resolve(), "cell": cell, "pillow": pillow,
    }))
}

/// Version of the fibre efficiency's measurement; part of the law's key when it is measured.
pub const CALIBRATION_ALGORITHM: u32 = 1;

/// The calibration pillow of a scene: its width, seal band and materials, `length_mm` long (the
/// sheet's when shorter), no valve, held at its start, the optimiser's shell model and mesh.
fn calibration_pillow(plan: &Plan, c: &CalibrationSettings, law: &TextureLaw) -> CalibrationPillow {
    use crate::fem::pillow::Boundary;
    let s = &plan.scene;
    let sim = super::optimisation_model(s);
    let mut spec = super::pillow_spec(plan, &sim);
    let (l, w, seal) = (c.length_mm.min(s.sheet.length_mm), s.sheet.width_mm, s.sheet.seal_band_mm);
    spec.length_mm = l;
    spec.zone = crate::geom::RectMm { x0: seal, y0: seal, x1: l - seal, y1: w - seal };
    spec.valve = None;
    spec.outline = None;
    spec.boundary = Boundary::ClampedStart { length_mm: seal.max(sim.mesh_size_mm) };
    spec.materials.texture_law = Some(Arc::new(law.clone()));
    let mut p = sim.pressures_kpa.clone();
    p.sort_by(f64::total_cmp);
    let pressure = c.pressure_kpa.unwrap_or_else(|| p.get(p.len() / 2).copied().unwrap_or(20.0));
    let solver = super::solver_settings(&sim);
    CalibrationPillow {
        spec,
        pattern: s.pattern.clone(),
        textured_solver: solver.with_elimination(),
        solver,
        pressure_kpa: pressure,
    }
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
            let cell = s.homogenise.clone().unwrap_or_default();
            let (mut law, mut report) = texture_law(&s.pattern, &s.materials.resolve(), &cell, progress)?;
            if let Some(c) = &cell.calibration {
                let pillow = calibration_pillow(plan, c, &law);
                let (efficiency, r) = calibrate(&pillow, &law, c, progress)?;
                law.efficiency = Some(efficiency);
                report.calibration = Some(r);
            }
            (LawState { key, law, report }, Provenance::Computed { seconds: t0.elapsed().as_secs_f64() })
        }
    };
    plan.texture_law = Some(Arc::new(state.law.clone()));
    Ok(Some(LawOutcome { state, provenance }))
}
