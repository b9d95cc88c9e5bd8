//! Coarse-mesh starts: a pillow solved first on a mesh three times as coarse, its equilibria
//! carried over ([`super::prolong`]) as the starts of the solve on the requested mesh.
//!
//! Inflating a continuous design from the flat sheet takes 50 to 300 Newton iterations on the
//! default 5 mm mesh, most of them spent while the sheet finds its shape: the cross-sections
//! round, the pillow twists or bends through tens of degrees, the seal fins turn with it. A mesh
//! three times as coarse has a ninth of the unknowns and goes through the same phases at a few
//! milliseconds per iteration; from its equilibrium carried over, the fine mesh needs only the
//! iterations that remove the coarse mesh's discretisation error (BENCHMARKS.md, "Coarse-mesh
//! starts"). The levels nest: the coarse mesh is itself started from one three times coarser
//! while that still resolves the sheet ([`coarse_mesh_mm`]).
//!
//! Where the fine mesh does not converge from the carried state at some pressure, the solve
//! load-steps there from the flat sheet as before ([`Model::solve_from`]), so the start changes
//! the work, not what can be solved. On the continuous samples both starts reach the same
//! equilibria (every measure within 2e-6), except where a design has two at a pressure:
//! samples/s-bend.toml's optimum at 27 and 41 kPa (on the union jack whose diagonals ran toward
//! the centre), where the coarse start reached the one the optimiser designed on and the flat
//! load path the other. A binarised texture has several
//! far more often, and a solve started from a coarser mesh can reach another than the load path
//! from the flat sheet does (BENCHMARKS.md, "Nested starts"): the pipeline starts textures from
//! the flat sheet unless a scene asks otherwise.

use std::time::Instant;

use super::pillow::{FaceDesign, PillowSpec, build};
use super::{Equilibrium, Model, SolveError, SolveReport, SolverSettings, prolong};
use crate::mesh::seal_band_meshed;
use crate::progress::{Progress, Silent};

/// How much coarser each level is than the one it starts.
pub const RATIO: f64 = 3.0;

/// A coarse level is solved only with at most `1 / MAX_SHARE` of the unknowns of the mesh it
/// starts: an outline mesh keeps its boundary's resolution when coarsened, and a level nearly as
/// large as the next costs as much as it saves (BENCHMARKS.md).
const MAX_SHARE: usize = 4;

/// The size of the next coarser level's triangles, or None when a mesh that coarse would no
/// longer resolve the sheet: at least two triangles across the chamber's narrower side, and the
/// seal band still meshed where the fine mesh has one (a band narrower than a quarter of a
/// triangle is none, [`crate::mesh::Mesh::pillow`]), so that every part of the fine mesh has its
/// counterpart to carry the state from.
pub fn coarse_mesh_mm(spec: &PillowSpec) -> Option<f64> {
    let h = spec.mesh_size_mm;
    let coarse = RATIO * h;
    let (chamber, seal) = match spec.outline.as_deref() {
        Some(s) => (s.zone_box.width().min(s.zone_box.height()), s.seal_band_mm),
        None => {
            let z = &spec.zone;
            (z.width().min(z.height()), crate::mesh::seal_band_mm(spec.length_mm, spec.width_mm, z))
        }
    };
    let band_kept = !seal_band_meshed(seal, h) || seal_band_meshed(seal, coarse);
    (coarse <= 0.5 * chamber && band_kept).then_some(coarse)
}

/// Solves `model` (built from `spec` and the faces' designs) at every pressure of `targets_kpa`,
/// each started from the equilibrium of the next coarser level ([`coarse_mesh_mm`]) where there
/// is one. The coarse levels' unknowns, Newton iterations and time are added to the report
/// (`coarse_dofs`, `coarse_newton_iterations`, `coarse_seconds`; `total_seconds` includes
/// them). A coarse level that fails leaves its pressures to the fine mesh's own load path.
#[allow(clippy::result_large_err, clippy::too_many_arguments)]
pub fn solve_coarse_first(
    spec: &PillowSpec,
    top: &FaceDesign,
    bottom: &FaceDesign,
    model: &mut Model,
    start: &[[f64; 3]],
    targets_kpa: &[f64],
    s: &SolverSettings,
    progress: &dyn Progress,
) -> Result<(Vec<Equilibrium>, SolveReport), (SolveError, SolveReport)> {
    let t0 = Instant::now();
    let coarse = coarse_level(spec, top, bottom, model.dofs(), targets_kpa, s);
    let coarse_seconds = t0.elapsed().as_secs_f64();
    let guesses: Option<Vec<Vec<[f64; 3]>>> = coarse
        .as_ref()
        .map(|c| c.equilibria.iter().map(|e| prolong::prolong(&c.model.mesh, &e.x, &model.mesh)).collect());
    let mut result = model.solve_from(targets_kpa, guesses.as_deref(), s, start, progress);
    let r = match &mut result {
        Ok((_, r)) | Err((_, r)) => r,
    };
    if let Some(c) = &coarse {
        r.coarse_dofs = c.dofs;
        r.coarse_newton_iterations = c.newton_iterations;
    }
    r.coarse_seconds = coarse_seconds;
    r.total_seconds += coarse_seconds;
    result
}

/// A coarse level's solution.
struct Level {
    model: Model,
    equilibria: Vec<Equilibrium>,
    /// Unknowns and Newton iterations of this level and every coarser one.
    dofs: usize,
    newton_iterations: usize,
}

/// The equilibria on the next coarser mesh at the pressures of `targets_kpa` (a prefix of them
/// where its solve stopped early), itself started from its own coarser level; None without a
/// coarser level or when it reached none of them.
fn coarse_level(
    spec: &PillowSpec,
    top: &FaceDesign,
    bottom: &FaceDesign,
    fine_dofs: usize,
    targets_kpa: &[f64],
    s: &SolverSettings,
) -> Option<Level> {
    let h = coarse_mesh_mm(spec)?;
    // a refined texture's edges coarsened alike, as verify's check meshes are
    let spec = PillowSpec { mesh_size_mm: h, texture_edge_mm: spec.texture_edge_mm.map(|e| RATIO * e), ..spec.clone() };
    let (mut model, start) = build(&spec, top, bottom).ok()?;
    if model.dofs() * MAX_SHARE > fine_dofs {
        return None;
    }
    let below = coarse_level(&spec, top, bottom, model.dofs(), targets_kpa, s);
    let guesses: Option<Vec<Vec<[f64; 3]>>> = below
        .as_ref()
        .map(|c| c.equilibria.iter().map(|e| prolong::prolong(&c.model.mesh, &e.x, &model.mesh)).collect());
    let (equilibria, report) = match model.solve_from(targets_kpa, guesses.as_deref(), s, &start, &Silent) {
        Ok(ok) => ok,
        Err((SolveError::NoConvergence { p_kpa, .. }, _)) => {
            // the pressures below the failure, to start those of the fine mesh
            let reached: Vec<f64> = targets_kpa.iter().copied().filter(|&p| p < p_kpa).collect();
            if reached.is_empty() {
                return None;
            }
            model.solve(&reached, s, &start, &Silent).ok()?
        }
        Err(_) => return None,
    };
    let (dofs, its) = below.map_or((0, 0), |b| (b.dofs, b.newton_iterations));
    Some(Level { model, equilibria, dofs: dofs + report.dofs, newton_iterations: its + report.newton_iterations })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::measures::measure;
    use crate::fem::pillow::Boundary;
    use crate::field::{FaceField, Tensor2};

    fn spec(h: f64) -> PillowSpec {
        PillowSpec::preset(
            300.0,
            40.0,
            h,
            5.0,
            Boundary::ClampedStart { length_mm: 5.0 },
            crate::scene::MaterialPreset::DyneemaTpu.materials(),
        )
    }

    #[test]
    fn a_level_needs_two_triangles_across_the_chamber_and_keeps_the_seal_band() {
        // chamber 30 mm wide: 15 mm triangles are the coarsest
        assert_eq!(coarse_mesh_mm(&spec(5.0)), Some(15.0));
        assert_eq!(coarse_mesh_mm(&spec(6.0)), None);
        // a 5 mm band is no band on 20 mm triangles (a quarter of a triangle)
        let mut wide = spec(2.5);
        wide.width_mm = 200.0;
        wide.zone.y1 = 195.0;
        assert_eq!(coarse_mesh_mm(&wide), Some(7.5));
        let s = PillowSpec { mesh_size_mm: 7.0, ..wide };
        assert_eq!(coarse_mesh_mm(&s), None, "21 mm triangles would lose the 5 mm band");
    }

    /// The continuous ±45 degree helix (300 x 40 mm, 48 kPa) reaches the flat start's equilibrium from the coarse
    /// mesh's, with fewer Newton iterations on the fine mesh.
    #[test]
    fn the_coarse_start_reaches_the_flat_starts_equilibrium_in_fewer_fine_iterations() {
        let sp = spec(5.0);
        let (top, bottom) = (
            FaceField::Uniform(Tensor2::from_angle(45f64.to_radians(), 0.9)),
            FaceField::Uniform(Tensor2::from_angle(-45f64.to_radians(), 0.9)),
        );
        let (top, bottom) =
            (FaceDesign::Continuous { field: &top, vf: 0.5 }, FaceDesign::Continuous { field: &bottom, vf: 0.5 });
        let s = SolverSettings::default();
        let targets = [48.0];
        let (mut flat_model, start) = build(&sp, &top, &bottom).expect("the pillow builds");
        let (flat, flat_report) = flat_model.solve(&targets, &s, &start, &Silent).expect("the flat start converges");
        let (mut model, start) = build(&sp, &top, &bottom).expect("the pillow builds");
        let (coarse, report) = solve_coarse_first(&sp, &top, &bottom, &mut model, &start, &targets, &s, &Silent)
            .expect("the coarse start converges");
        assert!(report.coarse_dofs > 0 && report.coarse_dofs * MAX_SHARE <= report.dofs, "{report:?}");
        assert!(report.coarse_newton_iterations > 0);
        for (a, b) in flat.iter().zip(&coarse) {
            let (ma, mb) =
                (measure(&model.mesh, &a.x, a.p_kpa, a.volume), measure(&model.mesh, &b.x, b.p_kpa, b.volume));
            assert!(ma.twist_deg.abs() > 5.0, "the helix twists: {ma:?}");
            for (u, v) in [
                (ma.twist_deg, mb.twist_deg),
                (ma.inflation_height_mm, mb.inflation_height_mm),
                (ma.end_distance_mm, mb.end_distance_mm),
            ] {
                assert!((u - v).abs() < 1e-5 * u.abs().max(1.0), "{ma:?} against {mb:?}");
            }
        }
        assert!(
            2 * report.newton_iterations < flat_report.newton_iterations,
            "{} fine iterations from the coarse mesh against {} from flat",
            report.newton_iterations,
            flat_report.newton_iterations
        );
    }
}
