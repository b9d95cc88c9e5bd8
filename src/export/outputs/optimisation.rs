//! `optimise/`: the optimiser's state (its cache), the optimised field (JSON in the format the
//! pattern stage reads, PNG previews), its history (CSV, SVG), the optimised shapes and the report.

use serde_json::json;

use crate::export::csv::{Table, opt};
use crate::export::plot::{Panel, Series, panels_svg};
use crate::export::{png, shape};
use crate::field::{Face, GridField};
use crate::optimise::Iteration;
use crate::pipeline::{OptOutcome, Plan};
use crate::scene::ObjectiveKind;

use super::{Files, pretty};

/// The history, one row per iteration.
pub fn history_csv(history: &[Iteration]) -> String {
    let table = Table::<&Iteration>::new()
        .col("iteration", |h| h.iteration.to_string())
        .col("objective", |h| format!("{:.9e}", h.objective))
        .col("constraint", |h| h.constraint.to_string())
        .col("change", |h| format!("{:.6}", h.change))
        .col("end_distance_mm", |h| format!("{:.6}", h.measures.end_distance_mm))
        .col("twist_deg", |h| format!("{:.6}", h.measures.twist_deg))
        .col("inflection_angle_deg", |h| opt(h.measures.inflection_angle_deg, 6))
        .col("bend_angle_deg", |h| format!("{:.6}", h.measures.bend_angle_deg))
        .col("inflation_height_mm", |h| format!("{:.6}", h.measures.inflation_height_mm))
        .col("newton_iterations", |h| h.newton_iterations.to_string())
        .col("backtracks", |h| h.backtracks.to_string())
        .col("from_flat", |h| h.from_flat.to_string());
    table.write(history)
}

/// The rounds of space mapping, one row each.
pub fn space_mapping_csv(rounds: &[crate::pipeline::optimise::SpaceMappingRound]) -> String {
    let table = Table::<&crate::pipeline::optimise::SpaceMappingRound>::new()
        .col("round", |r| r.round.to_string())
        .col("target_deg", |r| format!("{:.6}", r.target_deg))
        .col("continuous_deg", |r| format!("{:.6}", r.continuous_deg))
        .col("texture_deg", |r| format!("{:.6}", r.texture_deg))
        .col("texture_dofs", |r| r.texture_dofs.to_string())
        .col("texture_newton_iterations", |r| r.texture_newton_iterations.to_string());
    table.write(rounds)
}

/// A quantity of an optimisation iteration, for the history plot.
type IterationMeasure = Box<dyn Fn(&Iteration) -> Option<f64>>;

/// The optimisation's files.
pub fn files(plan: &Plan, o: &OptOutcome) -> Files {
    let r = &o.state.result;
    let rep = &r.report;
    let mut out = Files::new();
    out.push(("optimise/state.json".into(), serde_json::to_vec(&o.state).expect("plain data serialises")));
    let faces: Vec<(Face, &GridField)> = Face::BOTH.iter().filter_map(|&f| r.field(f).map(|g| (f, g))).collect();
    out.push(("optimise/orientation.json".into(), crate::field::grid_to_json(&faces).into_bytes()));
    for (f, g) in &faces {
        out.push((format!("optimise/{}-orientation.png", f.name()), png::field_png(g, plan.scene.pattern.pitch_mm)));
    }
    out.push(("optimise/history.csv".into(), history_csv(&r.history).into_bytes()));
    if !o.state.space_mapping.is_empty() {
        out.push(("optimise/space-mapping.csv".into(), space_mapping_csv(&o.state.space_mapping).into_bytes()));
    }
    let series = |label: &str, f: &dyn Fn(&Iteration) -> Option<f64>| Series {
        label: label.into(),
        points: r.history.iter().map(|h| (h.iteration as f64, f(h).unwrap_or(f64::NAN))).collect(),
    };
    let pmax = r.pressures_kpa.last().copied().unwrap_or(0.0);
    let objective = o.settings.objective;
    let (measure_title, measure): (String, IterationMeasure) = match objective {
        ObjectiveKind::Twist => (format!("Twist at {pmax} kPa, degrees"), Box::new(|h| Some(h.measures.twist_deg))),
        ObjectiveKind::SBend => {
            (format!("Bending angle at the inflection, {pmax} kPa"), Box::new(|h| h.measures.inflection_angle_deg))
        }
        ObjectiveKind::Bend => {
            (format!("Bend angle about y at {pmax} kPa, degrees"), Box::new(|h| Some(h.measures.bend_angle_deg)))
        }
        _ => (format!("End distance at {pmax} kPa, mm"), Box::new(|h| Some(h.measures.end_distance_mm))),
    };
    let panels = vec![
        Panel {
            title: "Objective J".into(),
            x_label: "iteration".into(),
            y_label: "J".into(),
            series: vec![series(objective.name(), &|h| Some(h.objective))],
        },
        Panel {
            title: "Largest change of a variable".into(),
            x_label: "iteration".into(),
            y_label: "change".into(),
            series: vec![series("max |dx|", &|h| (h.iteration > 0).then_some(h.change))],
        },
        Panel {
            title: measure_title,
            x_label: "iteration".into(),
            y_label: "".into(),
            series: vec![series(objective.name(), &*measure)],
        },
        Panel {
            title: "Inflation height, mm".into(),
            x_label: "iteration".into(),
            y_label: "mm".into(),
            series: vec![series(objective.name(), &|h| Some(h.measures.inflation_height_mm))],
        },
    ];
    out.push((
        "optimise/history.svg".into(),
        panels_svg(&format!("{}: optimisation for {}", plan.name, objective.name()), &panels),
    ));
    for (x, p) in r.positions.iter().zip(&r.pressures_kpa) {
        let title = format!("{} optimised for {} at {p} kPa", plan.name, objective.name());
        out.push((format!("optimise/shape-{p}kPa.vtk"), shape::vtk(&o.mesh, x, &title, &o.stiffness_x)));
        out.push((format!("optimise/shape-{p}kPa.obj"), shape::obj(&o.mesh, x, &title)));
    }
    if let Some(x) = r.positions.last() {
        out.push(("optimise/shape.png".into(), shape::render_png(&o.mesh, x, 1200)));
    }
    let report = json!({
        "scene": plan.name, "objective": objective.name(), "key": o.state.key, "pressures_kpa": r.pressures_kpa,
        "report": rep, "initial_measures": r.history.first().map(|h| &h.measures), "measures": o.measures,
        "settings": o.settings,
    });
    out.push(("optimise/optimisation.json".into(), pretty(&report)));
    out
}

/// The optimisation stage's summary.
pub fn stage(o: &OptOutcome) -> serde_json::Value {
    let rep = &o.state.result.report;
    let work = |w: &crate::fem::SolveReport| {
        json!({"newton_iterations": w.newton_iterations, "factorizations": w.factorizations,
            "trial_points": w.trial_points, "coarse_newton_iterations": w.coarse_newton_iterations,
            "seconds": {"assembly": w.assemble_seconds, "factorizations": w.factor_seconds,
                "failed_factorizations": w.failed_factor_seconds, "trial_points": w.trial_seconds,
                "triangular_solves": w.solve_seconds, "total": w.total_seconds}})
    };
    json!({"provenance": o.provenance, "report": rep, "measures": o.measures, "space_mapping": o.state.space_mapping,
        "forward_work": {"warm": work(&rep.warm), "cold": work(&rep.cold)},
        "seconds": {"forward": rep.forward_seconds, "adjoint": rep.adjoint_seconds, "total": rep.total_seconds}})
}
