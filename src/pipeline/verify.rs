//! Closing the loop: the texture as fabricated against the design it came from.
//!
//! The optimiser (and any continuous orientation field) works with a homogenised composite: at
//! every point a stiff fraction along a direction. What is fabricated is a binary texture, stiff
//! patches on a soft base. [`verify`] simulates, with the same shell model, materials, boundary
//! and pressures:
//!
//! * **continuous**: the design as the optimiser saw it (the scene's `[simulation]` mesh);
//! * **texture**: the binarised texture, stiff or soft per triangle, on a mesh of
//!   `verify.texture_mesh_mm` (default a quarter of the pitch: two triangles across a stripe);
//!   refined toward every stiff/soft interface down to `verify.texture_edge_mm` (default a
//!   sixteenth of the pitch; [`crate::fem::pillow::pillow_mesh`]), where the soft base bends in
//!   boundary layers a fraction of a millimetre wide;
//! * **texture, coarse meshes**: the same on meshes twice and four times as coarse (base and
//!   edges alike), so that the report can estimate the textured result's discretisation error
//!   from the three: observed order, Richardson extrapolation and Roache's grid convergence
//!   index ([`mesh_estimate`]); above `verify.max_mesh_error` it warns;
//! * **stripes**: the paper's classical design with the same materials, as fabricated
//!   (transverse stripes on the top face and a bare bottom for bending; +-45 degree stripes for
//!   twisting), at the scene's pitch.
//!
//! Each case gives the paper's measures at every pressure, the objective when the scene has one,
//! and its *performance*: the quantity the design is for (the bending angle of a C-bend, the
//! turning of the centreline between its ends, the twist angle, the bending angle at the S-bend's inflection, or the reduction of the
//! objective from the flat sheet for target points). The texture's **retention** is its
//! performance over the continuous design's, per pressure; below `verify.min_retention` the
//! report warns (pitch too coarse for the field, too many defects).
//!
//! A case whose inflation fails is reported with the pressures it reached and the solver's
//! reason; the others still run.
//!
//! The cases are independent, so they are solved two at a time, the costliest first
//! ([`concurrently`]): a textured case's Newton iterations spend most of their time in the
//! sparse Cholesky factorisation, which runs on one thread (faer's parallel factorisation was
//! three to five times slower per factorisation on the 2-core machine the benchmarks run on:
//! BENCHMARKS.md), so a second case keeps the other core busy. Each case's arithmetic is the
//! same on any number of threads, so are the outputs. With `verify.start = "nested"` every
//! case starts from the one before and they run in turn; with `"design"` the chain begins at the
//! continuous design's equilibrium.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{Cache, FaceOutcome, OwnedDesign, Plan, Provenance, Warning, face_designs};
use crate::error::Result;
use crate::fem::SolverSettings;
use crate::fem::measures::{Measures, measure};
use crate::fem::pillow::{Boundary, FaceDesign, PillowSpec, build};
use crate::field::Face;
use crate::optimise::objective::Objective;
use crate::pattern::{self, FaceJob, FacePattern, TextureSource};
use crate::progress::Progress;
use crate::scene::{Baseline, ObjectiveKind, SimDesign, SimulationSettings, VerifyStart};

/// Version of the verification; part of its cache key (8: a mesh-error warning names a branch
/// jump between the meshes; 9: a texture whose measure has the other sign from its design's is
/// said to work against it).
pub const VERIFY_ALGORITHM: u32 = 9;

/// The quantity a design is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Performance {
    /// Total turning of the centreline between its ends, degrees (C-bend: the bending angle;
    /// the end distance mixes bending with the axial shortening and stretching of the faces).
    Bending,
    /// Twist of the free end, degrees.
    Twist,
    /// Bending angle at the first inflection, degrees, magnitude (S-bend; 0 without one).
    Inflection,
    /// `J(flat) - J`, the objective's reduction from the flat sheet (target points).
    ObjectiveReduction,
}

impl Performance {
    pub fn label(self) -> &'static str {
        match self {
            Performance::Bending => "bend angle (chords over 0.1-0.3 L and 0.7-0.9 L), deg",
            Performance::Twist => "twist angle, deg",
            Performance::Inflection => "bending angle at the inflection, deg",
            Performance::ObjectiveReduction => "objective reduction from the flat sheet",
        }
    }

    /// The name alone, for sentences.
    pub fn name(self) -> &'static str {
        match self {
            Performance::Bending => "bending angle",
            Performance::Twist => "twist angle",
            Performance::Inflection => "bending angle at the inflection",
            Performance::ObjectiveReduction => "objective reduction",
        }
    }

    fn of(self, m: &Measures, objective: Option<f64>, flat: Option<f64>) -> f64 {
        match self {
            Performance::Bending => m.bend_angle_deg,
            Performance::Twist => m.twist_deg,
            Performance::Inflection => m.inflection_angle_deg.map(f64::abs).unwrap_or(0.0),
            Performance::ObjectiveReduction => match (flat, objective) {
                (Some(f), Some(j)) => f - j,
                _ => 0.0,
            },
        }
    }
}

/// What a case simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CaseKind {
    Continuous,
    Texture,
    TextureCoarse,
    TextureCoarser,
    Stripes,
}

/// One simulated case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    pub kind: CaseKind,
    pub label: String,
    pub mesh_mm: f64,
    /// Smallest triangle along the texture's edges when the mesh is refined there.
    pub edge_mesh_mm: Option<f64>,
    pub dofs: usize,
    /// Measures at each pressure reached (all of them unless `failure`).
    pub measures: Vec<Measures>,
    /// The scene's objective at each pressure reached (scenes with `[optimisation]`).
    pub objective: Option<Vec<f64>>,
    pub performance: Vec<f64>,
    /// Stiff share of the designed triangles' area (texture and stripes cases).
    pub stiff_area_share: Option<f64>,
    pub newton_iterations: usize,
    /// The case whose solution, carried onto this mesh, started each pressure's Newton solve
    /// (`verify.start = "nested"` or `"design"`); None: load-stepped from the flat sheet.
    #[serde(default)]
    pub started_from: Option<String>,
    /// Wall time (kept out of the output files, which must not depend on the machine; report.json has it).
    #[serde(skip)]
    pub seconds: f64,
    /// Why the inflation stopped before the last pressure.
    pub failure: Option<String>,
}

/// The verification's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verification {
    pub key: String,
    pub pressures_kpa: Vec<f64>,
    pub performance: Performance,
    pub baseline: Baseline,
    pub cases: Vec<Case>,
    /// Texture performance / continuous performance, per pressure both reached.
    pub retention: Vec<f64>,
    /// Stripes performance / continuous performance, per pressure both reached.
    pub baseline_ratio: Vec<f64>,
    /// |texture(h) - texture(2h)| / |texture(h)|, per pressure both reached.
    pub mesh_change: Vec<f64>,
    /// The textured result's discretisation error from its three meshes, per pressure all
    /// three reached ([`mesh_estimate`]).
    pub mesh_error: Vec<MeshEstimate>,
    pub warnings: Vec<Warning>,
    /// The continuous design's law (eq 7's rule of mixtures, Halpin-Tsai, or the measured
    /// texture law): what the retention is measured against.
    #[serde(default)]
    pub design_law: crate::material::Micromechanics,
}

/// The discretisation error of a result computed on three meshes, each twice as fine as the
/// next.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshEstimate {
    pub p_kpa: f64,
    /// Observed order of convergence; None when the results do not converge monotonically
    /// (they oscillate, or the change grows with refinement).
    pub order: Option<f64>,
    /// Richardson's extrapolation to a mesh of size zero, when the order is at least 0.5.
    pub extrapolated: Option<f64>,
    /// Estimated error of the finest mesh's result, in the performance's unit.
    pub error: f64,
    /// `error / max(|finest result|, |reference|)` (0 when both are 0): the reference is the
    /// continuous design's performance, so a texture that keeps little of its design is rated by
    /// what the report is about, the share it keeps.
    pub relative_error: f64,
}

/// Richardson extrapolation with Roache's grid convergence index (the ASME procedure of Celik
/// et al. 2008) for results `f1`, `f2`, `f3` on meshes of size h, 2h and 4h:
/// the observed order `p = ln((f3 - f2) / (f2 - f1)) / ln 2`, the extrapolation
/// `f1 + (f1 - f2) / (2^p - 1)` and the error `Fs |f2 - f1| / (2^p - 1)` with the safety factor
/// `Fs = 1.25`, relative to the larger of `|f1|` and `|reference|`. Outside the asymptotic range the estimate turns conservative: an order below 0.5
/// or none at all (non-monotone results) is replaced by 1 with `Fs = 3` and nothing is
/// extrapolated; an order above 2 is capped at 2.
pub fn mesh_estimate(p_kpa: f64, f1: f64, f2: f64, f3: f64, reference: f64) -> MeshEstimate {
    let (e21, e32) = (f2 - f1, f3 - f2);
    let scale = f1.abs().max(f2.abs()).max(f3.abs());
    let relative = |e: f64| share(e, f1.abs().max(reference.abs()));
    if e21.abs() <= 1e-12 * scale || scale == 0.0 {
        // the two finer meshes agree to round-off
        return MeshEstimate {
            p_kpa,
            order: None,
            extrapolated: Some(f1),
            error: e21.abs(),
            relative_error: relative(e21.abs()),
        };
    }
    let ratio = e32 / e21;
    let order = (ratio > 1.0).then(|| ratio.ln() / std::f64::consts::LN_2);
    let (p, fs, extrapolate) = match order {
        Some(p) if p >= 0.5 => (p.min(2.0), 1.25, true),
        _ => (1.0, 3.0, false),
    };
    let d = 2f64.powf(p) - 1.0;
    let error = fs * e21.abs() / d;
    MeshEstimate {
        p_kpa,
        order,
        extrapolated: extrapolate.then(|| f1 + (f1 - f2) / d),
        error,
        relative_error: relative(error),
    }
}

/// What the scene is for, and so which baseline, performance and pressures apply.
fn purpose(plan: &Plan) -> (Baseline, Performance, Vec<f64>) {
    let s = &plan.scene;
    let objective = s.optimisation.as_ref().map(|o| o.objective);
    let bottom_bare = plan.faces[1].source == TextureSource::Bare;
    let bend_about_y = s.optimisation.as_ref().is_some_and(|o| o.bend_axis == crate::scene::Axis::Y);
    let baseline = match (s.verify_settings().baseline, objective) {
        (Baseline::Auto, Some(ObjectiveKind::CBend)) => Baseline::CBend,
        (Baseline::Auto, Some(ObjectiveKind::Bend)) if bend_about_y => Baseline::CBend,
        (Baseline::Auto, Some(ObjectiveKind::Twist)) => Baseline::Twist,
        (Baseline::Auto, Some(_)) => Baseline::None,
        (Baseline::Auto, None) if bottom_bare => Baseline::CBend,
        (Baseline::Auto, None) => Baseline::Twist,
        (b, _) => b,
    };
    let performance = match objective {
        Some(ObjectiveKind::CBend) => Performance::Bending,
        Some(ObjectiveKind::Bend) if bend_about_y => Performance::Bending,
        Some(ObjectiveKind::Bend) => Performance::ObjectiveReduction,
        Some(ObjectiveKind::Twist) => Performance::Twist,
        Some(ObjectiveKind::SBend) => Performance::Inflection,
        Some(ObjectiveKind::Targets) => Performance::ObjectiveReduction,
        None if baseline == Baseline::Twist => Performance::Twist,
        None => Performance::Bending,
    };
    let twisting = performance == Performance::Twist;
    let pressures = s
        .verify_settings()
        .pressures_kpa
        .unwrap_or_else(|| if twisting { vec![34.0, 48.0, 62.0] } else { vec![27.0, 41.0, 55.0] });
    (baseline, performance, pressures)
}

/// The triangle size of the textured pillows.
pub fn texture_mesh_mm(plan: &Plan) -> f64 {
    plan.scene.verify_meshes().0
}

/// The classical stripe textures of a baseline at the scene's pitch (None: no texture).
fn stripe_textures(plan: &Plan, baseline: Baseline, progress: &dyn Progress) -> Result<Option<[FacePattern; 2]>> {
    let angles: [Option<f64>; 2] = match baseline {
        Baseline::CBend => [Some(90.0), None],
        Baseline::Twist => [Some(45.0), Some(-45.0)],
        Baseline::None | Baseline::Auto => return Ok(None),
    };
    let pitch = plan.scene.pattern.pitch_mm;
    let stripes = |face: Face, angle: Option<f64>| -> Result<FacePattern> {
        let source = match angle {
            Some(a) => TextureSource::Stripes { angle: f64::to_radians(a), pitch_mm: pitch, duty: 0.5, phase_mm: 0.0 },
            None => TextureSource::Bare,
        };
        let job = FaceJob::on(&plan.shape, face, &source, &plan.scene.pattern);
        Ok(pattern::generate(&job, "verify-stripes", progress)?.0)
    };
    Ok(Some([stripes(Face::Top, angles[0])?, stripes(Face::Bottom, angles[1])?]))
}

/// The stiff share of the textured triangles' area.
fn stiff_share(mesh: &crate::mesh::Mesh, designs: &[FaceDesign; 2]) -> Option<f64> {
    use crate::mesh::Zone;
    if !designs.iter().any(|d| matches!(d, FaceDesign::Texture(_))) {
        return None;
    }
    let shares = crate::fem::pillow::phase_shares(mesh, &designs[0], &designs[1]);
    let (mut stiff, mut total) = (0.0, 0.0);
    for (t, phi) in mesh.tris.iter().zip(shares) {
        let i = if t.face == Face::Top { 0 } else { 1 };
        if t.zone != Zone::Texture || !matches!(designs[i], FaceDesign::Texture(_)) {
            continue;
        }
        let a = mesh.ref_area(t).abs();
        total += a;
        stiff += a * phi;
    }
    (total > 0.0).then_some(stiff / total)
}

struct CaseSpec<'a> {
    kind: CaseKind,
    label: String,
    mesh_mm: f64,
    edge_mm: Option<f64>,
    designs: [FaceDesign<'a>; 2],
    /// Solved from the coarser meshes' equilibria ([`crate::fem::levels`]) rather than the flat
    /// sheet: the continuous design where the scene's `simulation.start` says so, as `fspa
    /// simulate` solves it.
    coarse_start: bool,
}

/// A solved case's mesh and equilibria, to start a finer one from.
struct Solved {
    label: String,
    mesh: crate::mesh::Mesh,
    equilibria: Vec<crate::fem::Equilibrium>,
}

/// The cases solved two at a time (on a machine with two or more threads in rayon's pool), the
/// costliest first: the finest meshes, then the coarser ones, then the continuous design. Each
/// case is independent and its arithmetic does not depend on the threads, so the results are
/// those of one case after the other; the wall time is about that of the longest case, or of
/// half the work, whichever is more. Peak memory is that of the two largest cases together.
/// Returns each case's result with its index in `specs`, in the order of `specs`.
fn concurrently<T: Send>(
    specs: &[CaseSpec<'_>],
    run: impl Fn(usize, &dyn Progress) -> Result<T> + Sync,
    progress: &dyn Progress,
) -> Vec<(usize, Result<T>)> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    // the costliest first: the finer the mesh at the edges, the more dofs
    let mut order: Vec<usize> = (0..specs.len()).collect();
    let cost = |c: &CaseSpec| match c.kind {
        CaseKind::Continuous => f64::INFINITY,
        _ => c.edge_mm.unwrap_or(c.mesh_mm) * c.mesh_mm,
    };
    order.sort_by(|&a, &b| cost(&specs[a]).total_cmp(&cost(&specs[b])));
    let workers = rayon::current_num_threads().clamp(1, 2);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let out: Mutex<Vec<(usize, Result<T>)>> = Mutex::new(Vec::new());
    progress.begin("verification", specs.len() as u64);
    let work = || {
        loop {
            let k = next.fetch_add(1, Ordering::SeqCst);
            let Some(&i) = order.get(k) else { break };
            let p = CaseProgress { inner: progress, label: &specs[i].label, done: &done };
            let r = run(i, &p);
            let n = done.fetch_add(1, Ordering::SeqCst) + 1;
            progress.set(n as u64, &format!("{} done", specs[i].label));
            if let Ok(mut o) = out.lock() {
                o.push((i, r));
            }
        }
    };
    if workers > 1 {
        rayon::scope(|s| {
            for _ in 0..workers {
                s.spawn(|_| work());
            }
        });
    } else {
        work();
    }
    progress.finish();
    let mut out = out.into_inner().unwrap_or_else(|e| e.into_inner());
    out.sort_by_key(|(i, _)| *i);
    out
}

/// One case's progress (concurrent or in turn): its solver's messages, named by the case, under the
/// verification's count of cases done (the progress shows one task at a time).
struct CaseProgress<'a> {
    inner: &'a dyn Progress,
    label: &'a str,
    done: &'a std::sync::atomic::AtomicUsize,
}

impl Progress for CaseProgress<'_> {
    fn begin(&self, _: &str, _: u64) {}
    fn set(&self, _: u64, message: &str) {
        let done = self.done.load(std::sync::atomic::Ordering::SeqCst) as u64;
        self.inner.set(done, &format!("{}: {message}", self.label));
    }
    fn finish(&self) {}
}

#[allow(clippy::too_many_arguments)]
fn run_case(
    plan: &Plan,
    c: &CaseSpec,
    spec: &PillowSpec,
    solver: &SolverSettings,
    pressures: &[f64],
    performance: Performance,
    from: Option<&Solved>,
    progress: &dyn Progress,
) -> Result<(Case, Solved)> {
    let t0 = Instant::now();
    let textured = c.kind != CaseKind::Continuous;
    let solver =
        &SolverSettings { elimination: solver.elimination && textured, twist: solver.twist && textured, ..*solver };
    let spec = PillowSpec { mesh_size_mm: c.mesh_mm, texture_edge_mm: c.edge_mm, ..spec.clone() };
    let (mut model, start) = build(&spec, &c.designs[0], &c.designs[1]).map_err(crate::error::Error::Simulation)?;
    let dofs = model.dofs();
    // the coarser solution at each pressure, carried onto this mesh (a prefix of the pressures
    // when that solve stopped early)
    let guesses: Option<Vec<Vec<[f64; 3]>>> = from.map(|f| {
        pressures
            .iter()
            .map_while(|p| f.equilibria.iter().find(|e| (e.p_kpa - p).abs() < 1e-9))
            .map(|e| crate::fem::prolong::prolong(&f.mesh, &e.x, &model.mesh))
            .collect()
    });
    let solved = if c.coarse_start && guesses.is_none() {
        let [top, bottom] = &c.designs;
        crate::fem::levels::solve_coarse_first(&spec, top, bottom, &mut model, &start, pressures, solver, progress)
    } else {
        model.solve_from(pressures, guesses.as_deref(), solver, &start, progress)
    };
    let (eqs, report, failure) = match solved {
        Ok((eqs, r)) => (eqs, r, None),
        Err((e, r)) => {
            // keep the pressures below the failure
            let below: Vec<f64> = match &e {
                crate::fem::SolveError::NoConvergence { p_kpa, .. } => {
                    pressures.iter().copied().filter(|p| p < p_kpa).collect()
                }
                _ => Vec::new(),
            };
            let eqs = if below.is_empty() {
                Vec::new()
            } else {
                model.solve(&below, solver, &start, progress).map(|(eqs, _)| eqs).unwrap_or_default()
            };
            (eqs, r, Some(e.to_string()))
        }
    };
    let s = &plan.scene;
    let objective = s.optimisation.as_ref().map(|o| Objective::of(o, &model.mesh, spec.actuator_length_mm()));
    let flat = objective.as_ref().map(|o| o.value(&model.mesh.nodes));
    let measures: Vec<Measures> = eqs.iter().map(|e| measure(&model.mesh, &e.x, e.p_kpa, e.volume)).collect();
    let values: Option<Vec<f64>> = objective.as_ref().map(|o| eqs.iter().map(|e| o.value(&e.x)).collect());
    let perf =
        measures.iter().enumerate().map(|(i, m)| performance.of(m, values.as_ref().map(|v| v[i]), flat)).collect();
    let case = Case {
        kind: c.kind,
        label: c.label.clone(),
        mesh_mm: c.mesh_mm,
        edge_mesh_mm: c.edge_mm,
        dofs,
        measures,
        objective: values,
        performance: perf,
        stiff_area_share: stiff_share(&model.mesh, &c.designs),
        newton_iterations: report.newton_iterations,
        started_from: from.map(|f| f.label.clone()),
        seconds: t0.elapsed().as_secs_f64(),
        failure,
    };
    Ok((case, Solved { label: c.label.clone(), mesh: model.mesh, equilibria: eqs }))
}

fn pair<'a>(v: &'a [OwnedDesign<'_>]) -> [FaceDesign<'a>; 2] {
    [v[0].as_design(), v[1].as_design()]
}

fn stripe_design(p: &FacePattern) -> FaceDesign<'_> {
    if p.stiff.iter().any(|&v| v != 0) { FaceDesign::Texture(p) } else { FaceDesign::Bare }
}

impl Case {
    /// The performance at pressure `p` (kPa), if the case reached it.
    fn performance_at(&self, p: f64) -> Option<f64> {
        self.measures.iter().position(|m| (m.p_kpa - p).abs() < 1e-9).map(|k| self.performance[k])
    }
}

/// `(p, a's performance, b's performance)` at each pressure `p` (kPa) both cases reached, in
/// `a`'s order.
fn paired<'a>(a: &'a Case, b: &'a Case) -> impl Iterator<Item = (f64, f64, f64)> + 'a {
    a.measures.iter().zip(&a.performance).filter_map(|(m, &pa)| Some((m.p_kpa, pa, b.performance_at(m.p_kpa)?)))
}

/// `f(a, b)` of the two cases' performances at the pressures both reached (with [`share`] the
/// ratio `a / b`, NaN-free: a zero denominator gives 0).
fn ratios(a: &Case, b: &Case, f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
    paired(a, b).map(|(_, pa, pb)| f(pa, pb)).collect()
}

/// The warning when the texture keeps less of its design's performance than `min_retention`
/// at some pressure, or None. A texture whose measure has the other sign from its design's works
/// against it, which is not a matter of degree: the message says so, with both figures at that
/// pressure, and the remedy points at the shapes and at the design's start rather than at the
/// homogenised model's overstatement.
fn retention_warning(tex: &Case, cont: &Case, min_retention: f64, name: &str) -> Option<Warning> {
    let worst = paired(tex, cont).map(|(p, t, c)| (share(t, c), p, t, c)).min_by(|a, b| a.0.total_cmp(&b.0))?;
    let (kept, p, t, c) = worst;
    if !kept.is_finite() || kept >= min_retention {
        return None;
    }
    let limit = format!("verify.min_retention = {:.0} %", 100.0 * min_retention);
    if kept < 0.0 {
        return Some(Warning {
            message: format!(
                "the texture works against its design: at {p} kPa its {name} is {t:+.2} where the continuous design's is {c:+.2}, so it keeps {:.0} % ({limit})",
                100.0 * kept
            ),
            remedy: "the texture as cut reaches another mechanism or another equilibrium than its homogenised design: compare their shapes (verify/verification.json, simulate/), start the textures from the design's shape (verify.start = \"design\") to see whether the texture holds it, and compare designs by their textured figures".into(),
        });
    }
    Some(Warning {
        message: format!("the texture keeps only {:.0} % of the continuous design's {name} ({limit})", 100.0 * kept),
        // measured on the samples (BENCHMARKS.md, "The twist against the fibre angle" and
        // "The samples with this version's model"): halving the pitch or tripling the filter
        // radius moved the textured figures by under 7 %, while the homogenised models
        // overstated them by up to several times
        remedy: "expect the texture's figures rather than the continuous design's: the homogenised model overstates what the texture does, and a wider optimisation.filter_radius_mm or a finer pattern.pitch_mm moved the measured textured figures by under 7 % (BENCHMARKS.md, \"The twist against the fibre angle\"); compare designs by their textured figures and the stripes baseline, and check the texture's defects in pattern/".into(),
    })
}

/// [`mesh_estimate`] at every pressure the three cases reached, relative to the reference case
/// where it reached the pressure too.
fn mesh_estimates(fine: &Case, medium: &Case, coarse: &Case, reference: &Case) -> Vec<MeshEstimate> {
    let at = Case::performance_at;
    fine.measures
        .iter()
        .zip(&fine.performance)
        .filter_map(|(m, &f1)| {
            let r = at(reference, m.p_kpa).unwrap_or(0.0);
            Some(mesh_estimate(m.p_kpa, f1, at(medium, m.p_kpa)?, at(coarse, m.p_kpa)?, r))
        })
        .collect()
}

/// The first pressure at which the textured meshes' performances differ in sign, each beyond
/// a twentieth of the design's (smaller values are the measure's noise about zero), written
/// with the three values, finest first: the meshes then reached different equilibria.
fn branch_jump(fine: &Case, medium: &Case, coarse: &Case, reference: &Case) -> Option<String> {
    let at = Case::performance_at;
    fine.measures.iter().zip(&fine.performance).find_map(|(m, &f)| {
        let (b, c) = (at(medium, m.p_kpa)?, at(coarse, m.p_kpa)?);
        let noise = 0.05 * at(reference, m.p_kpa).unwrap_or(0.0).abs();
        let (pos, neg) = ([f, b, c].iter().any(|&v| v > noise), [f, b, c].iter().any(|&v| v < -noise));
        (pos && neg).then(|| format!("{} kPa ({f:+.2}, {b:+.2}, {c:+.2} on the finest to the coarsest mesh)", m.p_kpa))
    })
}

fn share(a: f64, b: f64) -> f64 {
    if b.abs() > 1e-12 { a / b } else { 0.0 }
}

/// The verification's cache key: everything the cases depend on.
pub fn verify_key(plan: &Plan) -> String {
    let s = &plan.scene;
    let (sim, spec) = super::optimisation_pillow(plan);
    let faces: Vec<(&str, &str)> = plan.faces.iter().map(|f| (f.field_key.as_str(), f.key.as_str())).collect();
    super::key_of(&serde_json::json!({
        "stage": "verify", "algorithm": VERIFY_ALGORITHM, "simulation": super::SIMULATION_ALGORITHM, "texture_model": super::TEXTURE_MODEL,
        "sheet": plan.sheet_key(), "materials": plan.materials(), "model": sim, "verify": s.verify_settings(),
        "pattern": s.pattern, "faces": faces, "optimisation": s.optimisation,
        "clamped": matches!(spec.boundary, Boundary::ClampedStart { .. }),
    }))
}

/// Simulates the continuous design, its texture on two meshes and the classical stripes, and
/// compares them (see the module documentation). `patterns` are the faces' textures (from
/// [`super::run_patterns`], after the optimised field was applied).
pub fn verify(
    plan: &Plan,
    patterns: &[FaceOutcome],
    cache: &dyn Cache<Verification>,
    progress: &dyn Progress,
) -> Result<(Verification, Provenance)> {
    let t0 = Instant::now();
    let key = verify_key(plan);
    if let Some(v) = cache.lookup(&key) {
        return Ok((v, Provenance::Cached));
    }
    let s = &plan.scene;
    let (baseline, performance, mut pressures) = purpose(plan);
    pressures.sort_by(f64::total_cmp);
    pressures.dedup();
    let (sim, spec) = super::optimisation_pillow(plan);
    // the textured cases' solver (the continuous case's drops nonlinear elimination: run_case)
    let solver = super::solver_settings(&SimulationSettings { design: SimDesign::Texture, ..sim.clone() });
    let continuous = SimulationSettings { design: SimDesign::Continuous, ..sim.clone() };
    let owned: Vec<OwnedDesign> = face_designs(plan, None, &continuous);
    let textured = SimulationSettings { design: SimDesign::Texture, ..sim.clone() };
    let owned_tex: Vec<OwnedDesign> = face_designs(plan, Some(patterns), &textured);
    let stripes = stripe_textures(plan, baseline, progress)?;
    let h = texture_mesh_mm(plan);
    let edge = Some(s.verify_meshes().1).filter(|&e| e < h);
    let coarse_label = |f: f64| match edge {
        Some(e) => format!("texture, {} mm mesh, {} mm at edges", f * h, f * e),
        None => format!("texture, {} mm mesh", f * h),
    };
    // the texture on its mesh scaled by `f` (base and edges alike)
    let textured = |kind: CaseKind, f: f64, label: String| CaseSpec {
        kind,
        label,
        mesh_mm: f * h,
        edge_mm: edge.map(|e| f * e),
        designs: pair(&owned_tex),
        coarse_start: false,
    };
    let mut specs = vec![
        CaseSpec {
            kind: CaseKind::Continuous,
            label: "continuous design".into(),
            mesh_mm: sim.mesh_size_mm,
            edge_mm: None,
            designs: pair(&owned),
            coarse_start: sim.start.coarse(SimDesign::Continuous),
        },
        textured(CaseKind::Texture, 1.0, "texture as fabricated".into()),
        textured(CaseKind::TextureCoarse, 2.0, coarse_label(2.0)),
        textured(CaseKind::TextureCoarser, 4.0, coarse_label(4.0)),
    ];
    // a scene that is the classical design already: its texture case is the baseline
    let same = stripes.as_ref().is_some_and(|st| {
        st.iter()
            .zip(patterns)
            .all(|(a, b)| a.stiff == b.pattern.stiff || (!a.stiff.contains(&1) && !b.pattern.stiff.contains(&1)))
    });
    let baseline_label = match baseline {
        Baseline::CBend => "transverse stripes, bare bottom",
        _ => "+-45 deg stripes",
    };
    if let (Some(st), false) = (&stripes, same) {
        specs.push(CaseSpec {
            kind: CaseKind::Stripes,
            label: baseline_label.into(),
            mesh_mm: h,
            edge_mm: edge,
            designs: [stripe_design(&st[0]), stripe_design(&st[1])],
            coarse_start: false,
        });
    }
    let mut solved: Vec<Option<Case>> = vec![None; specs.len()];
    let start = s.verify_settings().start;
    if start != VerifyStart::Flat {
        // the textured meshes coarsest first, each started from the one before (the coarsest
        // from the flat sheet, or from the continuous design's equilibrium), the stripes from
        // the texture on the finest mesh
        let rank = |k: CaseKind| match k {
            CaseKind::Continuous => 0,
            CaseKind::TextureCoarser => 1,
            CaseKind::TextureCoarse => 2,
            CaseKind::Texture => 3,
            CaseKind::Stripes => 4,
        };
        let mut order: Vec<usize> = (0..specs.len()).collect();
        order.sort_by_key(|&i| rank(specs[i].kind));
        let mut last: Option<Solved> = None;
        let done = std::sync::atomic::AtomicUsize::new(0);
        progress.begin("verification", specs.len() as u64);
        for i in order {
            let c = &specs[i];
            let from = if c.kind != CaseKind::Continuous { last.as_ref() } else { None };
            let p = CaseProgress { inner: progress, label: &c.label, done: &done };
            let (case, sol) = run_case(plan, c, &spec, &solver, &pressures, performance, from, &p)?;
            let n = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            progress.set(n as u64, &format!("{} done", c.label));
            if c.kind != CaseKind::Continuous || start == VerifyStart::Design {
                last = Some(sol);
            }
            solved[i] = Some(case);
        }
        progress.finish();
    } else {
        let run = |i: usize, progress: &dyn Progress| {
            run_case(plan, &specs[i], &spec, &solver, &pressures, performance, None, progress).map(|(c, _)| c)
        };
        for (i, case) in concurrently(&specs, run, progress) {
            solved[i] = Some(case?);
        }
    }
    let mut cases: Vec<Case> = solved.into_iter().flatten().collect();
    if same {
        let mut c = cases.iter().find(|c| c.kind == CaseKind::Texture).expect("case").clone();
        c.kind = CaseKind::Stripes;
        c.label = format!("{baseline_label} (the scene's texture)");
        cases.push(c);
    }
    let find = |k: CaseKind| cases.iter().find(|c| c.kind == k);
    let (cont, tex, coarse, coarser) = (
        find(CaseKind::Continuous).expect("case"),
        find(CaseKind::Texture).expect("case"),
        find(CaseKind::TextureCoarse).expect("case"),
        find(CaseKind::TextureCoarser).expect("case"),
    );
    let retention = ratios(tex, cont, share);
    let baseline_ratio = find(CaseKind::Stripes).map(|b| ratios(b, cont, share)).unwrap_or_default();
    let mesh_change = ratios(tex, coarse, |a, b| share((a - b).abs(), a.abs()));
    let mesh_error = mesh_estimates(tex, coarse, coarser, cont);
    let mut warnings = Vec::new();
    for c in &cases {
        if let Some(f) = &c.failure {
            warnings.push(Warning {
                message: format!("the inflation of the {} stopped: {f}", c.label),
                remedy: "its numbers stop at the last pressure reached; lower the pressures or refine the mesh".into(),
            });
        }
    }
    warnings.extend(retention_warning(tex, cont, s.verify_settings().min_retention, performance.name()));
    let worst_error = mesh_error.iter().map(|e| e.relative_error).fold(0.0, f64::max);
    if worst_error > s.verify_settings().max_mesh_error {
        let orders: Vec<String> =
            mesh_error.iter().map(|e| e.order.map(|p| format!("{p:.2}")).unwrap_or_else(|| "none".into())).collect();
        warnings.push(Warning {
            message: format!(
                "the textured {}'s estimated mesh error is {:.0} % of the larger of it and the continuous design's (meshes of {h}, {} and {} mm{}; observed order {}; verify.max_mesh_error = {:.0} %)",
                performance.name(),
                100.0 * worst_error,
                2.0 * h,
                4.0 * h,
                edge.map(|e| format!(", refined to {e}, {} and {} mm at the edges", 2.0 * e, 4.0 * e)).unwrap_or_default(),
                orders.join(" / "),
                100.0 * s.verify_settings().max_mesh_error
            ),
            remedy: match branch_jump(tex, coarse, coarser, cont) {
                Some(jump) => format!(
                    "the three meshes' results differ in sign at {jump}: they reached different equilibria, and the texture has more than one at that pressure, so this is not a discretisation error that refining removes; compare the meshes' shapes, or start the textures from the design's shape (verify.start = \"design\") to see whether the texture holds it"
                ),
                None => "refine the texture's edges (lower verify.texture_edge_mm) or the mesh (verify.texture_mesh_mm)".into(),
            },
        });
    }
    let v = Verification {
        key,
        pressures_kpa: pressures,
        performance,
        baseline,
        cases,
        retention,
        baseline_ratio,
        mesh_change,
        mesh_error,
        warnings,
        design_law: plan.scene.materials.micromechanics,
    };
    Ok((v, Provenance::Computed { seconds: t0.elapsed().as_secs_f64() }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(kind: CaseKind, pressures: &[f64], perf: &[f64]) -> Case {
        let m = |p: f64| Measures { p_kpa: p, ..Measures::flat(0.0) };
        Case {
            kind,
            label: String::new(),
            mesh_mm: 1.0,
            edge_mesh_mm: None,
            dofs: 0,
            measures: pressures.iter().map(|&p| m(p)).collect(),
            objective: None,
            performance: perf.to_vec(),
            stiff_area_share: None,
            newton_iterations: 0,
            started_from: None,
            seconds: 0.0,
            failure: None,
        }
    }

    #[test]
    fn the_mesh_estimate_recovers_a_known_order_and_turns_conservative_outside_it() {
        // f(h) = 3 + c h^p on h = 1, 2, 4
        for (p, c) in [(2.0, 0.1), (1.0, -0.5), (0.7, 2.0)] {
            let f = |h: f64| 3.0 + c * f64::powf(h, p);
            let e = mesh_estimate(10.0, f(1.0), f(2.0), f(4.0), 0.0);
            assert!((e.order.unwrap() - p).abs() < 1e-9, "{p}: {e:?}");
            assert!((e.extrapolated.unwrap() - 3.0).abs() < 1e-9, "{p}: {e:?}");
            // the safety factor 1.25 over the true error c of the finest result
            assert!((e.error - 1.25 * c.abs()).abs() < 1e-9 && (e.relative_error - e.error / f(1.0)).abs() < 1e-12);
        }
        // oscillating results: no order, no extrapolation, three times the last change
        let e = mesh_estimate(10.0, 1.0, 2.0, 0.5, 0.0);
        assert_eq!((e.order, e.extrapolated), (None, None));
        assert!((e.error - 3.0).abs() < 1e-12);
        // a change that grows with refinement: not in the asymptotic range
        let e = mesh_estimate(10.0, 1.0, 3.0, 4.0, 0.0);
        assert_eq!((e.order, e.extrapolated), (None, None));
        assert!((e.error - 6.0).abs() < 1e-12);
        // a slow order below 0.5 is not extrapolated either
        let e = mesh_estimate(10.0, 4.57, 2.41, 0.03, 0.0);
        assert!(e.order.unwrap() < 0.5 && e.extrapolated.is_none() && (e.error - 3.0 * 2.16).abs() < 1e-9);
        // converged to round-off, and all zero: no division by zero
        let e = mesh_estimate(10.0, 2.0, 2.0, 2.0, 0.0);
        assert_eq!((e.error, e.relative_error, e.extrapolated), (0.0, 0.0, Some(2.0)));
        let e = mesh_estimate(10.0, 0.0, 0.0, 0.0, 0.0);
        assert!(e.error == 0.0 && e.relative_error == 0.0);
        // relative to the larger of the result and the reference (the continuous design)
        let e = mesh_estimate(10.0, 0.5, 0.7, 0.3, 5.0);
        assert!((e.error - 0.6).abs() < 1e-12 && (e.relative_error - 0.12).abs() < 1e-12, "{e:?}");
    }

    #[test]
    fn a_texture_below_its_retention_warns_and_one_against_its_design_says_so() -> Result<(), String> {
        let design = case(CaseKind::Continuous, &[27.0, 41.0], &[90.0, 80.0]);
        let low = case(CaseKind::Texture, &[27.0, 41.0], &[30.0, 60.0]);
        let w = retention_warning(&low, &design, 0.8, "bending angle").ok_or("no warning")?;
        assert!(
            w.message.starts_with("the texture keeps only 33 % of the continuous design's bending angle"),
            "{}",
            w.message
        );
        assert!(w.remedy.contains("pattern.pitch_mm"), "{}", w.remedy);
        assert!(retention_warning(&low, &design, 0.3, "bending angle").is_none());
        // samples/trefoil.toml: the texture curls the other way from its design
        let against = case(CaseKind::Texture, &[27.0, 41.0], &[-8.18, -6.5]);
        let w = retention_warning(&against, &design, 0.0, "bending angle").ok_or("no warning")?;
        assert!(w.message.starts_with("the texture works against its design: at 27 kPa its bending angle is -8.18 where the continuous design's is +90.00, so it keeps -9 %"), "{}", w.message);
        assert!(w.remedy.contains("verify.start = \"design\""), "{}", w.remedy);
        // a texture that reached no pressure of the design's warns of nothing here
        assert!(retention_warning(&case(CaseKind::Texture, &[10.0], &[1.0]), &design, 0.8, "bending angle").is_none());
        Ok(())
    }

    #[test]
    fn ratios_pair_pressures_and_never_divide_by_zero() {
        let a = case(CaseKind::Texture, &[10.0, 20.0], &[1.0, 3.0]);
        let b = case(CaseKind::Continuous, &[10.0, 20.0, 30.0], &[0.0, 4.0, 5.0]);
        assert_eq!(ratios(&a, &b, share), vec![0.0, 0.75]);
        // a case that failed before 20 kPa pairs only what it reached
        let c = case(CaseKind::Texture, &[10.0], &[2.0]);
        assert_eq!(ratios(&b, &c, share), vec![0.0]);
        assert_eq!(ratios(&a, &b, |x, y| share((x - y).abs(), x.abs())), vec![1.0, 1.0 / 3.0]);
    }

    #[test]
    fn a_branch_jump_is_meshes_that_differ_in_sign_beyond_the_noise() {
        let design = case(CaseKind::Continuous, &[27.0, 41.0], &[80.0, 90.0]);
        // samples/trefoil.toml on uniform 3 / 6 / 12 mm meshes at 41 kPa
        let fine = case(CaseKind::Texture, &[27.0, 41.0], &[30.0, -26.94]);
        let medium = case(CaseKind::TextureCoarse, &[27.0, 41.0], &[31.0, 81.24]);
        let coarse = case(CaseKind::TextureCoarser, &[27.0, 41.0], &[29.0, -42.91]);
        let jump = branch_jump(&fine, &medium, &coarse, &design).expect("a jump");
        assert!(jump.starts_with("41 kPa (-26.94, +81.24, -42.91"), "{jump}");
        // one sign, however far apart: a coarse mesh, not another branch
        let medium = case(CaseKind::TextureCoarse, &[27.0, 41.0], &[31.0, 2.0]);
        let coarse = case(CaseKind::TextureCoarser, &[27.0, 41.0], &[29.0, -3.0]);
        let far = case(CaseKind::Texture, &[27.0, 41.0], &[30.0, 26.94]);
        assert_eq!(branch_jump(&far, &medium, &coarse, &design), None, "within 5 % of the design's 90: noise");
        let coarse = case(CaseKind::TextureCoarser, &[27.0, 41.0], &[29.0, 60.0]);
        assert_eq!(branch_jump(&far, &medium, &coarse, &design), None);
        // a mesh that did not reach the pressure is left out
        let short = case(CaseKind::TextureCoarser, &[27.0], &[29.0]);
        assert_eq!(branch_jump(&fine, &medium, &short, &design), None);
    }

    #[test]
    fn performance_reads_the_measure_the_design_is_for() {
        let mut m = case(CaseKind::Texture, &[10.0], &[0.0]).measures.remove(0);
        m.end_tangent_turn_deg = 7.0;
        m.bend_angle_deg = 12.0;
        m.twist_deg = -30.0;
        assert_eq!(Performance::Bending.of(&m, None, None), 12.0);
        assert_eq!(Performance::Twist.of(&m, None, None), -30.0);
        assert_eq!(Performance::Inflection.of(&m, None, None), 0.0);
        m.inflection_angle_deg = Some(-20.0);
        assert_eq!(Performance::Inflection.of(&m, None, None), 20.0);
        assert_eq!(Performance::ObjectiveReduction.of(&m, Some(0.25), Some(1.0)), 0.75);
    }
}
