//! The pattern stage of both faces: computed, reused from the cache, or shared with the other
//! face when their keys agree.

use crate::error::Result;
use crate::pattern::{self, FaceJob, FacePattern};
use crate::progress::Progress;

use super::{Cache, Plan, Provenance, Warning};

/// One face's pattern and where it came from.
#[derive(Debug, Clone)]
pub struct FaceOutcome {
    pub pattern: FacePattern,
    pub provenance: Provenance,
    pub origin: String,
}

/// Runs the pattern stage for both faces, reusing cached and shared results.
pub fn run_patterns(plan: &Plan, cache: &dyn Cache<FacePattern>, progress: &dyn Progress) -> Result<Vec<FaceOutcome>> {
    let mut out: Vec<FaceOutcome> = Vec::new();
    for fp in &plan.faces {
        if let Some(prev) = out.iter().find(|o| o.pattern.key == fp.key) {
            let mut pattern = prev.pattern.clone();
            pattern.face = fp.face;
            out.push(FaceOutcome {
                pattern,
                provenance: Provenance::SharedWith { face: prev.pattern.face },
                origin: fp.origin.clone(),
            });
            continue;
        }
        if let Some(mut p) = cache.lookup(&fp.key) {
            p.face = fp.face;
            out.push(FaceOutcome { pattern: p, provenance: Provenance::Cached, origin: fp.origin.clone() });
            continue;
        }
        let job = FaceJob::on(&plan.shape, fp.face, &fp.source, &plan.scene.pattern);
        let (pattern, seconds) = pattern::generate(&job, &fp.key, progress)?;
        out.push(FaceOutcome { pattern, provenance: Provenance::Computed { seconds }, origin: fp.origin.clone() });
    }
    Ok(out)
}

/// Warnings about finished patterns (not settled, period or fraction off target).
pub fn pattern_warnings(outcomes: &[FaceOutcome]) -> Vec<Warning> {
    let mut w = Vec::new();
    for o in outcomes {
        let p = &o.pattern;
        if let Some(run) = &p.run
            && !run.settled
        {
            w.push(Warning {
                message: format!(
                    "the {} face's texture did not settle by t = {:.0} (last flip rate {:.3} % per 100 t)",
                    p.face.name(),
                    run.simulated_time,
                    100.0 * run.flip_history.last().map(|x| x.1).unwrap_or(0.0)
                ),
                remedy: "raise `pattern.settle.max_time` or `pattern.settle.flip_tolerance`".into(),
            });
        }
        if let Some(e) = p.metrics.period_error
            && e.abs() > 0.15
        {
            w.push(Warning {
                message: format!(
                    "the {} face's texture period is {:+.0} % off the requested pitch",
                    p.face.name(),
                    100.0 * e
                ),
                remedy: "the sheet may be too small for the pitch; check the preview".into(),
            });
        }
    }
    w
}
