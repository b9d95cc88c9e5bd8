//! `verify/`: the verification's cases and comparisons (JSON), one row per case and pressure
//! (CSV), and the plots of the measures against pressure (SVG).

use serde_json::json;

use crate::export::csv::{Table, opt};
use crate::export::plot::{Panel, Series, panels_svg};
use crate::pipeline::verify::{Case, Verification};
use crate::pipeline::{Plan, Provenance};

use super::{Files, pretty};

/// One row per case and pressure (docs/formats.md lists the columns).
pub fn verification_csv(v: &Verification) -> String {
    type Row<'a> = (&'a Case, usize);
    let table = Table::<Row>::new()
        .col("case", |r| format!("{:?}", r.0.kind))
        .col("mesh_mm", |r| r.0.mesh_mm.to_string())
        .col("edge_mesh_mm", |r| r.0.edge_mesh_mm.map(|e| e.to_string()).unwrap_or_default())
        .col("dofs", |r| r.0.dofs.to_string())
        .col("p_kpa", |r| r.0.measures[r.1].p_kpa.to_string())
        .col("performance", |r| format!("{:.6}", r.0.performance[r.1]))
        .col("objective", |r| r.0.objective.as_ref().map(|o| format!("{:.6e}", o[r.1])).unwrap_or_default())
        .col("end_distance_mm", |r| format!("{:.6}", r.0.measures[r.1].end_distance_mm))
        .col("end_tangent_turn_deg", |r| format!("{:.6}", r.0.measures[r.1].end_tangent_turn_deg))
        .col("bend_angle_deg", |r| format!("{:.6}", r.0.measures[r.1].bend_angle_deg))
        .col("twist_deg", |r| format!("{:.6}", r.0.measures[r.1].twist_deg))
        .col("inflection_angle_deg", |r| opt(r.0.measures[r.1].inflection_angle_deg, 6))
        .col("inflation_height_mm", |r| format!("{:.6}", r.0.measures[r.1].inflation_height_mm))
        .col("max_strain", |r| format!("{:.6}", r.0.measures[r.1].max_strain));
    table.write(v.cases.iter().flat_map(|c| (0..c.measures.len()).map(move |i| (c, i))))
}

/// The measures of every case against pressure (verify/verification.svg).
pub fn verification_svg(plan: &Plan, v: &Verification) -> Vec<u8> {
    let series = |f: &dyn Fn(&Case, usize) -> f64| -> Vec<Series> {
        v.cases
            .iter()
            .map(|c| Series {
                label: c.label.clone(),
                points: c.measures.iter().enumerate().map(|(i, m)| (m.p_kpa, f(c, i))).collect(),
            })
            .collect()
    };
    let mut panels = vec![Panel {
        title: v.performance.label().to_string(),
        x_label: "pressure, kPa".into(),
        y_label: String::new(),
        series: series(&|c, i| c.performance[i]),
    }];
    if v.cases.iter().any(|c| c.objective.is_some()) {
        panels.push(Panel {
            title: "objective J".into(),
            x_label: "pressure, kPa".into(),
            y_label: String::new(),
            series: series(&|c, i| c.objective.as_ref().map(|o| o[i]).unwrap_or(f64::NAN)),
        });
    }
    panels.push(Panel {
        title: "end distance".into(),
        x_label: "pressure, kPa".into(),
        y_label: "mm".into(),
        series: series(&|c, i| c.measures[i].end_distance_mm),
    });
    panels.push(Panel {
        title: "twist of the free end".into(),
        x_label: "pressure, kPa".into(),
        y_label: "degrees".into(),
        series: series(&|c, i| c.measures[i].twist_deg),
    });
    panels_svg(&format!("{}: design, texture and classical stripes", plan.name), &panels)
}

/// The verification's files.
pub fn files(plan: &Plan, v: &Verification) -> Files {
    let mut out = Files::new();
    out.push(("verify/verification.json".into(), pretty(v)));
    out.push(("verify/verification.csv".into(), verification_csv(v).into_bytes()));
    out.push(("verify/verification.svg".into(), verification_svg(plan, v)));
    out
}

/// The verification stage's summary.
pub fn stage(v: &Verification, provenance: Provenance) -> serde_json::Value {
    json!({"provenance": provenance, "key": v.key, "performance": v.performance, "retention": v.retention,
        "baseline_ratio": v.baseline_ratio, "mesh_change": v.mesh_change, "mesh_error": v.mesh_error,
        "case_seconds": v.cases.iter().map(|c| c.seconds).collect::<Vec<_>>()})
}
