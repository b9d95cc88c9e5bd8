//! `homogenise/`: the texture law (`law.json`, also its cache) and its table (`law.csv`): the
//! effective stiffness of the grown cells at each strength beside the rule of mixtures; with a
//! calibration, its fibre efficiency per angle (`calibration.csv`).

use serde_json::json;

use crate::export::csv::Table;
use crate::homogenise::StrengthReport;
use crate::homogenise::calibrate::{AngleReport, CalibrationMeasure};
use crate::pipeline::LawOutcome;

use super::Files;

/// One row per measured strength.
pub fn law_csv(rows: &[StrengthReport]) -> String {
    let table = Table::<&StrengthReport>::new()
        .col("strength", |r| format!("{:.4}", r.strength))
        .col("q11_mpa", |r| format!("{:.6}", r.q[0][0]))
        .col("q22_mpa", |r| format!("{:.6}", r.q[1][1]))
        .col("q12_mpa", |r| format!("{:.6}", r.q[0][1]))
        .col("q66_mpa", |r| format!("{:.6}", r.q[2][2]))
        .col("shear_coupling", |r| format!("{:.3e}", r.shear_coupling))
        .col("stiff_share", |r| format!("{:.6}", r.stiff_share))
        .col("settled", |r| r.settled.to_string())
        .col("dofs", |r| r.dofs.to_string());
    table.write(rows)
}

/// One row per calibrated angle: the measure of the texture as cut, of the cell's law and of the
/// calibrated law, and the efficiency.
pub fn calibration_csv(rows: &[AngleReport]) -> String {
    let table = Table::<&AngleReport>::new()
        .col("angle_deg", |r| format!("{:.3}", r.angle_deg))
        .col("measure", |r| {
            match r.measure {
                CalibrationMeasure::Twist => "twist_deg",
                CalibrationMeasure::Shortening => "shortening_mm",
            }
            .into()
        })
        .col("textured", |r| format!("{:.6}", r.textured))
        .col("law", |r| format!("{:.6}", r.law))
        .col("calibrated", |r| format!("{:.6}", r.calibrated))
        .col("eta", |r| format!("{:.6e}", r.eta))
        .col("bracketed", |r| r.bracketed.to_string())
        .col("solves", |r| r.solves.to_string())
        .col("textured_dofs", |r| r.textured_dofs.to_string())
        .col("textured_newton_iterations", |r| r.textured_newton_iterations.to_string());
    table.write(rows)
}

/// The texture law's files.
pub fn files(o: &LawOutcome) -> Files {
    let mut f: Files = vec![
        ("homogenise/law.json".into(), serde_json::to_vec(&o.state).expect("plain data serialises")),
        ("homogenise/law.csv".into(), law_csv(&o.state.report.strengths).into_bytes()),
    ];
    if let Some(c) = &o.state.report.calibration {
        f.push(("homogenise/calibration.csv".into(), calibration_csv(&c.angles).into_bytes()));
    }
    f
}

/// The stage summary for `report.json`.
pub fn stage(o: &LawOutcome) -> serde_json::Value {
    let r = &o.state.report;
    json!({"provenance": o.provenance, "cell_mm": r.cell_mm, "pixels": r.pixels,
        "rule_of_mixtures_mpa": r.rule_of_mixtures, "strengths": r.strengths, "calibration": r.calibration})
}
