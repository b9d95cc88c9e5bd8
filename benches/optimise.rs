//! Benchmarks of the orientation optimiser (run: `cargo bench --bench optimise`), printed as the
//! Markdown table of BENCHMARKS.md: each of the paper's three samples optimised from its scene
//! (wall time, iterations, objective, time per forward solve and per adjoint), and the warm start
//! against its baseline, a cold load-stepped solve of the same final design from the flat sheet,
//! measured in the same run.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use fspa::fem::pillow::{FaceDesign, build};
use fspa::field::FaceField;
use fspa::machine::Machines;
use fspa::pipeline::{self, Limits, NoCache};
use fspa::progress::Silent;

fn main() {
    println!(
        "| sample | variables | dofs | iterations | stop | J start | J end | measure start -> end | wall s | forward ms (warm) | adjoint ms | cold solve ms | cold / warm |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for name in ["c-bend", "s-bend", "twist"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples").join(format!("{name}.toml"));
        let text = std::fs::read_to_string(&path).expect("sample");
        let scene = fspa::scene::parse(&text, &path).expect("valid sample");
        let plan = pipeline::plan(scene, None, &path, &BTreeMap::new(), Machines::defaults(), Limits::default(), &[])
            .expect("plan");
        let t0 = Instant::now();
        let o = pipeline::run_optimisation(&plan, &NoCache, &Silent).expect("optimises").expect("an optimised face");
        let wall = t0.elapsed().as_secs_f64();
        let r = &o.state.result;
        let rep = &r.report;
        // forward solves after the first are warm-started; the first is cold
        let evaluations = r.history.len() as f64;
        let warm_ms =
            1e3 * r.history.iter().skip(1).map(|h| h.forward_seconds).sum::<f64>() / (evaluations - 1.0).max(1.0);
        let adjoint_ms = 1e3 * rep.adjoint_seconds / evaluations;
        // the baseline: the final design solved cold, from the flat sheet with load stepping
        let sim = pipeline::optimisation_model(&plan.scene);
        let mut spec = pipeline::pillow_spec(&plan, &sim);
        if o.settings.objective == fspa::scene::ObjectiveKind::Twist {
            spec.boundary = fspa::fem::pillow::Boundary::ClampedStart {
                length_mm: plan.scene.sheet.seal_band_mm.max(sim.mesh_size_mm),
            };
        }
        let fields: Vec<FaceField> =
            r.fields.iter().map(|f| FaceField::Grid(f.clone().expect("both faces designed"))).collect();
        let vf = plan.scene.materials.stiff_fraction;
        let (mut model, start) = build(
            &spec,
            &FaceDesign::Continuous { field: &fields[0], vf },
            &FaceDesign::Continuous { field: &fields[1], vf },
        )
        .expect("model");
        let settings = fspa::pipeline::solver_settings(&sim);
        let t1 = Instant::now();
        model.solve(&r.pressures_kpa, &settings, &start, &Silent).map_err(|e| e.0).expect("cold solve");
        let cold_ms = 1e3 * t1.elapsed().as_secs_f64();
        let (first, last) = (&r.history[0].measures, &r.history.last().expect("history").measures);
        let measure = match o.settings.objective {
            fspa::scene::ObjectiveKind::Twist => format!("twist {:.1} -> {:.1} deg", first.twist_deg, last.twist_deg),
            fspa::scene::ObjectiveKind::SBend => format!(
                "inflection {} -> {:.1} deg",
                first.inflection_angle_deg.map(|v| format!("{v:.1}")).unwrap_or_else(|| "none".into()),
                last.inflection_angle_deg.unwrap_or(f64::NAN)
            ),
            _ => format!("end distance {:.1} -> {:.1} mm", first.end_distance_mm, last.end_distance_mm),
        };
        println!(
            "| {name} | {} | {} | {} | {} | {:.4} | {:.4} | {measure} | {wall:.1} | {warm_ms:.0} | {adjoint_ms:.0} | {cold_ms:.0} | {:.1} |",
            rep.variables,
            rep.dofs,
            rep.iterations,
            if rep.converged { rep.stop_reason.split(':').next().unwrap_or("") } else { "iteration limit" },
            rep.initial_objective,
            rep.final_objective,
            cold_ms / warm_ms
        );
    }
}
