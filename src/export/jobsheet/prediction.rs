//! The job sheet's prediction: the inflated shape at each pressure from three views, the
//! interactive 3D view, the measures against pressure and, when verify ran, its table and plot.
//!
//! The 3D view's data is the simulation's mesh and its deformed positions at every pressure,
//! as integers in 0.01 mm (exact to the plotted resolution, a third of the size of decimals)
//! in an inline JSON block the viewer script reads; no number on the page can be `NaN`
//! because the solver never returns one and a non-finite coordinate is written as 0.

use crate::export::outputs::simulation::{design_name, measures_svg, model};
use crate::export::outputs::verification::verification_svg;
use crate::export::shape::{OBLIQUE, PLAN, SIDE, render_views_png};
use crate::field::Face;
use crate::pipeline::verify::Verification;
use crate::pipeline::{Plan, SimOutcome};

use super::Section;
use super::html::{capitalise, esc, figure, img, num, opt, table};

/// Above this many triangles the 3D view carries the highest pressure only (page size).
const VIEWER_ALL_FRAMES_MAX_TRIANGLES: usize = 40_000;

/// The shell model in words, from the same description simulation.json carries.
fn model_text(plan: &Plan) -> String {
    let m = model(plan);
    let name = m["name"].as_str().unwrap_or("");
    match m.get("bending_rigidity_nmm") {
        Some(b) => format!(
            "{name} model: {} membrane; bending rigidity stiff {} N mm, soft {} N mm, patch on base {} N mm, seal band {} N mm",
            esc(m["membrane"].as_str().unwrap_or("")),
            num(b["stiff"].as_f64().unwrap_or(f64::NAN), 4),
            num(b["soft"].as_f64().unwrap_or(f64::NAN), 4),
            num(b["patch_on_base"].as_f64().unwrap_or(f64::NAN), 4),
            num(b["seal_band"].as_f64().unwrap_or(f64::NAN), 4),
        ),
        None => format!(
            "{name} model: {} membrane; {} bending",
            esc(m["membrane"].as_str().unwrap_or("")),
            esc(m["bending"].as_str().unwrap_or(""))
        ),
    }
}

/// The mesh and the positions at every pressure as the viewer's JSON.
fn viewer_data(sim: &SimOutcome) -> String {
    let mesh = &sim.mesh;
    let st = &sim.state;
    let frames: Vec<usize> = if mesh.tris.len() > VIEWER_ALL_FRAMES_MAX_TRIANGLES {
        st.positions.len().checked_sub(1).into_iter().collect()
    } else {
        (0..st.positions.len()).collect()
    };
    let mut s = String::from("{\"unit\":0.01,\"tris\":[");
    let tri: Vec<String> = mesh.tris.iter().flat_map(|t| t.n.iter().map(|i| i.to_string())).collect();
    s += &tri.join(",");
    s += "],\"face\":[";
    let face: Vec<&str> = mesh.tris.iter().map(|t| if t.face == Face::Top { "0" } else { "1" }).collect();
    s += &face.join(",");
    s += "],\"frames\":[";
    let mut first = true;
    for k in frames {
        if !first {
            s.push(',');
        }
        first = false;
        let coords: Vec<String> = st.positions[k]
            .iter()
            .flat_map(|p| {
                p.iter().map(|v| if v.is_finite() { ((v * 100.0).round() as i64).to_string() } else { "0".into() })
            })
            .collect();
        s += &format!("{{\"p\":{},\"x\":[{}]}}", num(st.pressures_kpa[k], 3), coords.join(","));
    }
    s += "]}";
    s
}

/// The interactive view: a canvas, its controls and the data block.
fn viewer(sim: &SimOutcome) -> String {
    let mut s = String::from("<div class=\"viewer\" id=\"viewer\">");
    s += "<canvas id=\"fspa-view\" width=\"1400\" height=\"640\" aria-label=\"inflated shape, drag to rotate\"></canvas>";
    s += "<div class=\"viewer-controls\"><span>Pressure:</span><span id=\"fspa-frames\"></span>";
    s += "<span>View:</span><button type=\"button\" data-view=\"oblique\">oblique</button>";
    s += "<button type=\"button\" data-view=\"plan\">plan</button><button type=\"button\" data-view=\"side\">side</button>";
    s += "<button type=\"button\" data-view=\"end\">end</button>";
    s += "<span class=\"hint\">drag to rotate, wheel to zoom; blue top face, orange bottom face</span></div>";
    s += &format!("<script type=\"application/json\" id=\"fspa-mesh\">{}</script>", viewer_data(sim));
    s += "</div>";
    s
}

/// The measures at each pressure.
fn measures_table(sim: &SimOutcome) -> String {
    let rows: Vec<Vec<String>> = sim
        .measures
        .iter()
        .map(|m| {
            vec![
                num(m.p_kpa, 1),
                num(m.inflation_height_mm, 2),
                num(m.end_distance_mm, 2),
                num(m.axial_shortening_mm, 2),
                num(m.bend_angle_deg, 2),
                num(m.twist_deg, 2),
                opt(m.inflection_angle_deg, 2),
                num(100.0 * m.max_strain, 1),
            ]
        })
        .collect();
    table(
        "measures",
        &[
            "p, kPa",
            "height, mm",
            "end distance, mm",
            "shortening, mm",
            "bend angle, deg",
            "twist, deg",
            "inflection angle, deg",
            "max strain, %",
        ],
        &rows,
    )
}

/// The prediction section (with the verification when it ran).
pub fn prediction(
    plan: &Plan,
    sim: &SimOutcome,
    verification: Option<&Verification>,
    written: &super::Written,
) -> Section {
    let r = &sim.state.report;
    let mut body = format!(
        "<p>{} design; {}. Mesh: {} nodes, {} triangles, {} unknowns; {} Newton iterations.</p>",
        esc(&capitalise(design_name(sim.design))),
        model_text(plan),
        sim.mesh.nodes.len(),
        sim.mesh.tris.len(),
        r.dofs,
        r.newton_iterations
    );
    body += &measures_table(sim);
    body += &viewer(sim);
    body += "<div class=\"shapes\">";
    for (x, p) in sim.state.positions.iter().zip(&sim.state.pressures_kpa) {
        let png = render_views_png(&sim.mesh, x, 640, &[OBLIQUE, PLAN, SIDE]);
        body += &figure(
            &img("image/png", &png, &format!("inflated shape at {p} kPa"), "width:100%"),
            &format!("{} kPa: oblique, plan (from above) and side (from the front) at one scale", num(*p, 1)),
        );
    }
    body += "</div>";
    body += &figure(
        &img(
            "image/svg+xml",
            &written.get("simulate/measures.svg", || measures_svg(plan, sim)),
            "measures against pressure",
            "width:100%",
        ),
        "Measures against pressure",
    );
    if let Some(v) = verification {
        body += &verification_body(plan, v, written);
    }
    Section { id: "prediction", title: "Prediction", body }
}

/// A section for a verification without a simulation on the sheet.
pub fn verification_only(plan: &Plan, v: &Verification, written: &super::Written) -> Section {
    Section { id: "verification", title: "Verification", body: verification_body(plan, v, written) }
}

/// The verification: retention, mesh error, every case, the plot.
fn verification_body(plan: &Plan, v: &Verification, written: &super::Written) -> String {
    let mut s = format!(
        "<h3>Verification: the texture as cut against its design</h3><p>Performance: {}.</p>",
        esc(v.performance.label())
    );
    let mut head: Vec<String> = vec!["case".into(), "mesh, mm".into(), "unknowns".into()];
    head.extend(v.pressures_kpa.iter().map(|p| format!("{} kPa", num(*p, 0))));
    let rows: Vec<Vec<String>> = v
        .cases
        .iter()
        .map(|c| {
            let mut r = vec![
                esc(&c.label),
                match c.edge_mesh_mm {
                    Some(e) => format!("{} (edges {})", num(c.mesh_mm, 2), num(e, 2)),
                    None => num(c.mesh_mm, 2),
                },
                c.dofs.to_string(),
            ];
            r.extend(
                (0..v.pressures_kpa.len())
                    .map(|i| c.performance.get(i).map(|x| num(*x, 3)).unwrap_or_else(|| "not reached".into())),
            );
            r
        })
        .collect();
    let tail = |label: &str, vals: Vec<String>| {
        let mut r = vec![format!("<b>{}</b>", esc(label)), String::new(), String::new()];
        r.extend(vals);
        r
    };
    let mut rows = rows;
    rows.push(tail(
        "retention (texture / design)",
        v.retention.iter().map(|x| format!("<b>{} %</b>", num(100.0 * x, 1))).collect(),
    ));
    rows.push(tail("stripes / design", v.baseline_ratio.iter().map(|x| format!("{} %", num(100.0 * x, 1))).collect()));
    rows.push(tail(
        "mesh error of the texture",
        v.mesh_error.iter().map(|e| format!("{} %", num(100.0 * e.relative_error, 1))).collect(),
    ));
    let head: Vec<&str> = head.iter().map(String::as_str).collect();
    s += &table("verify", &head, &rows);
    s += &figure(
        &img(
            "image/svg+xml",
            &written.get("verify/verification.svg", || verification_svg(plan, v)),
            "verification plot",
            "width:100%",
        ),
        "Design, texture and classical stripes against pressure",
    );
    s
}
