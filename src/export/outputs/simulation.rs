//! `simulate/`: the simulation's state (its cache), the paper's measures against pressure (CSV,
//! SVG), the inflated shapes (VTK, OBJ, PNG) and the report.

use serde_json::json;

use crate::export::csv::{Table, opt};
use crate::export::plot::{Panel, Series, panels_svg};
use crate::export::shape;
use crate::fem::measures::Measures;
use crate::pipeline::{Plan, SimOutcome};
use crate::scene::SimDesign;

use super::{Files, pretty};

/// The measures, one row per pressure (docs/formats.md lists the columns).
pub fn measures_csv(measures: &[Measures]) -> String {
    let table = Table::<&Measures>::new()
        .col("p_kpa", |m| m.p_kpa.to_string())
        .col("end_distance_mm", |m| format!("{:.6}", m.end_distance_mm))
        .col("axial_shortening_mm", |m| format!("{:.6}", m.axial_shortening_mm))
        .col("inflation_height_mm", |m| format!("{:.6}", m.inflation_height_mm))
        .col("twist_deg", |m| format!("{:.6}", m.twist_deg))
        .col("inflection_angle_deg", |m| opt(m.inflection_angle_deg, 6))
        .col("end_tangent_turn_deg", |m| format!("{:.6}", m.end_tangent_turn_deg))
        .col("bend_angle_deg", |m| format!("{:.6}", m.bend_angle_deg))
        .col("volume_mm3", |m| format!("{:.3}", m.volume_mm3))
        .col("max_strain", |m| format!("{:.6}", m.max_strain));
    table.write(measures)
}

/// How a design is named in titles.
pub fn design_name(d: SimDesign) -> &'static str {
    match d {
        SimDesign::Continuous => "continuous field",
        SimDesign::Texture => "texture as fabricated",
    }
}

/// The paper's measures against pressure, four panels (simulate/measures.svg).
pub fn measures_svg(plan: &Plan, sim: &SimOutcome) -> Vec<u8> {
    let flat = Measures::flat(plan.scene.sheet.length_mm);
    let design = design_name(sim.design);
    let series = |f: &dyn Fn(&Measures) -> Option<f64>, label: &str| Series {
        label: label.into(),
        points: std::iter::once((0.0, f(&flat).unwrap_or(f64::NAN)))
            .chain(sim.measures.iter().map(|m| (m.p_kpa, f(m).unwrap_or(f64::NAN))))
            .collect(),
    };
    let panels = vec![
        Panel {
            title: "End distance (C-bend)".into(),
            x_label: "pressure, kPa".into(),
            y_label: "mm".into(),
            series: vec![series(&|m| Some(m.end_distance_mm), design)],
        },
        Panel {
            title: "Twist of the free end".into(),
            x_label: "pressure, kPa".into(),
            y_label: "degrees".into(),
            series: vec![series(&|m| Some(m.twist_deg), design)],
        },
        Panel {
            title: "Bending angle at the first inflection (S-bend)".into(),
            x_label: "pressure, kPa".into(),
            y_label: "degrees".into(),
            series: vec![series(&|m| m.inflection_angle_deg, design)],
        },
        Panel {
            title: "Inflation height".into(),
            x_label: "pressure, kPa".into(),
            y_label: "mm".into(),
            series: vec![series(&|m| Some(m.inflation_height_mm), design)],
        },
    ];
    panels_svg(&format!("{}: inflation ({design})", plan.name), &panels)
}

/// The simulation's files.
pub fn files(plan: &Plan, sim: &SimOutcome) -> Files {
    let st = &sim.state;
    let mut out = Files::new();
    out.push(("simulate/state.json".into(), serde_json::to_vec(st).expect("plain data serialises")));
    out.push(("simulate/measures.csv".into(), measures_csv(&sim.measures).into_bytes()));
    let design = design_name(sim.design);
    out.push(("simulate/measures.svg".into(), measures_svg(plan, sim)));
    for (x, p) in st.positions.iter().zip(&st.pressures_kpa) {
        let tag = format!("{p}kPa");
        let title = format!("{} at {p} kPa ({design})", plan.name);
        out.push((format!("simulate/shape-{tag}.vtk"), shape::vtk(&sim.mesh, x, &title, &sim.stiffness_x)));
        out.push((format!("simulate/shape-{tag}.obj"), shape::obj(&sim.mesh, x, &title)));
    }
    if let Some(x) = st.positions.last() {
        out.push(("simulate/shape.png".into(), shape::render_png(&sim.mesh, x, 1200)));
    }
    let report = json!({"scene": plan.name, "design": sim.design, "model": model(plan), "key": st.key, "mesh": {"nodes": sim.mesh.nodes.len(), "triangles": sim.mesh.tris.len(), "cells": sim.mesh.cells}, "measures": sim.measures, "solve": st.report});
    out.push(("simulate/simulation.json".into(), pretty(&report)));
    out
}

/// The simulation stage's summary.
pub fn stage(sim: &SimOutcome) -> serde_json::Value {
    let r = &sim.state.report;
    json!({"provenance": sim.provenance, "measures": sim.measures, "dofs": r.dofs, "newton_iterations": r.newton_iterations,
        "solver": {"factorizations": r.factorizations, "trial_points": r.trial_points, "backtracks": r.backtracks, "cutbacks": r.cutbacks, "increments": r.steps.len(),
            "coarse_dofs": r.coarse_dofs, "coarse_newton_iterations": r.coarse_newton_iterations,
            "local_solves": r.local_solves, "local_newton_iterations": r.local_iterations},
        "seconds": {"assemble": r.assemble_seconds, "trial_points": r.trial_seconds, "symbolic": r.symbolic_seconds, "factor": r.factor_seconds, "failed_factor": r.failed_factor_seconds, "solve": r.solve_seconds, "coarse": r.coarse_seconds, "local": r.local_seconds, "total": r.total_seconds}})
}

/// The shell model and the bending rigidities it used (N mm), each with where it came from.
pub fn model(plan: &Plan) -> serde_json::Value {
    use crate::fem::pillow::ShellModel;
    use crate::material::laminate_rigidity;
    let m = plan.scene.simulation.as_ref().map(|s| s.model).unwrap_or_default();
    let membrane = plan
        .scene
        .simulation
        .as_ref()
        .and_then(|s| s.membrane)
        .unwrap_or(crate::fem::pillow::Membrane::default_for(m))
        .name();
    let pair = plan.scene.materials.resolve();
    let source = |x: &crate::material::Material| {
        if x.bending_rigidity_nmm.is_some() { "bending_rigidity_nmm" } else { "plate value E t^3 / (12 (1 - nu^2))" }
    };
    match m {
        ShellModel::Fabric => json!({
            "name": m.name(),
            "membrane": "tension field",
            "fibres": membrane,
            "bending_rigidity_nmm": {
                "stiff": pair.stiff.rigidity(),
                "stiff_source": source(&pair.stiff),
                "soft": pair.soft.rigidity(),
                "soft_source": source(&pair.soft),
                "patch_on_base": laminate_rigidity(&pair.stiff, &pair.soft),
                "seal_band": laminate_rigidity(&pair.soft, &pair.soft),
            },
        }),
        ShellModel::Shell => json!({
            "name": m.name(),
            "membrane": "full (compression loads the sheet)",
            "fibres": membrane,
            "bending": "plate, t^3 / 12 Q of each triangle's material",
        }),
    }
}
