//! The operator's job sheet (`jobsheet.html`): one self-contained page that carries the whole
//! actuator from the orientation field to the inflated shape, for the people at the laser, the
//! heat press, the sealer and the embroidery machine.
//!
//! Design:
//! - **One file, nothing fetched.** Images are data URIs (the same PNG and SVG bytes the
//!   stage files hold), the CSS and the 3D viewer's script are inline ([`STYLE`], [`VIEWER`]),
//!   and the page names no font, script or image on the network. It opens from a USB stick on
//!   a workshop PC without a connection.
//! - **Sections follow the stages that ran.** Each section is a pure function of one stage's
//!   outcome; a stage that did not run (or is not a target of the scene) gets a line in the
//!   contents box that says which command adds it, instead of an empty section. The simulation
//!   and verification of an earlier command appear when the output folder's cache holds them
//!   for exactly these inputs ([`crate::pipeline::Request::reuse`]), so `fspa cam` updates the
//!   sheet without solving anything and never shows a stale prediction.
//! - **Prints on A4 at 100 %.** The page is 186 mm wide on screen and paper (A4 less 12 mm
//!   margins). Drawings that are wider are shown at a stated scale, with the length their
//!   50 mm scale bar measures on the page; the cut and press files themselves stay 1:1.
//! - **Deterministic.** No clock and no path of the machine: identical inputs give a
//!   byte-identical page. Provenance is the fspa version and the SHA-256 of every input
//!   ([`crate::pipeline::InputDigest`]).
//!
//! Files: [`html`] (escaping, numbers, tables, images), [`fabrication`] (laser, heat press and
//! seal, embroidery), [`prediction`] (inflated shapes, the 3D view, measures, verification).

pub mod fabrication;
pub mod html;
pub mod prediction;

use crate::export::png;
use crate::pipeline::{Outcomes, Plan, Warning};
use crate::scene::Target;

pub use html::Written;
use html::{capitalise, esc, facts, figure, img, num};

/// The page's style sheet (screen and print).
pub const STYLE: &str = include_str!("sheet.css");
/// The 3D viewer: a canvas renderer with mouse rotation, no libraries.
pub const VIEWER: &str = include_str!("viewer.js");

/// Width of the printable area of an A4 page with 12 mm margins, mm.
pub const CONTENT_WIDTH_MM: f64 = 186.0;

/// A section of the page: its anchor, title and body (HTML).
pub struct Section {
    pub id: &'static str,
    pub title: &'static str,
    pub body: String,
}

/// What the sheet does not show, and the command that adds it.
struct Missing {
    title: &'static str,
    why: String,
}

/// The anchors of the sections the sheet of these outcomes has, in order (for the console
/// summary; the page builds the same list).
pub fn section_ids(o: &Outcomes) -> Vec<&'static str> {
    let mut ids = vec!["design"];
    if o.cam.as_ref().is_some_and(|c| c.laser.is_some()) {
        ids.push("laser");
    }
    if o.cam.as_ref().is_some_and(|c| c.press.is_some()) {
        ids.push("press");
    }
    if o.embroidery.is_some() {
        ids.push("embroidery");
    }
    match (&o.simulation, &o.verification) {
        (Some(_), _) => ids.push("prediction"),
        (None, Some(_)) => ids.push("verification"),
        (None, None) => {}
    }
    ids
}

/// The job sheet of a run's outcomes, as bytes.
pub fn page(plan: &Plan, o: &Outcomes, written: &Written) -> Vec<u8> {
    let scene_file = plan.scene_path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut sections = vec![design(plan, o, written)];
    let mut missing = Vec::new();
    let wants = |t: Target| plan.scene.fabrication.targets.contains(&t);
    let absent = |t: Target, what: &'static str| Missing {
        title: what,
        why: if wants(t) {
            format!("run <code>fspa cam --target {} {}</code> or <code>fspa run</code>", t.name(), esc(&scene_file))
        } else {
            format!("not a target of this scene (<code>[fabrication] targets</code>)")
        },
    };
    match o.cam.as_ref().and_then(|c| c.laser.as_ref().map(|l| (c, l))) {
        Some((c, l)) => sections.push(fabrication::laser(plan, c, l)),
        None => missing.push(absent(Target::Laser, "Laser")),
    }
    match o.cam.as_ref().and_then(|c| c.press.as_ref()) {
        Some(p) => sections.push(fabrication::press(plan, p)),
        None => missing.push(absent(Target::Heatpress, "Heat press and seal")),
    }
    match &o.embroidery {
        Some(e) => sections.push(fabrication::embroidery(plan, e, written)),
        None => missing.push(absent(Target::Embroidery, "Embroidery")),
    }
    match &o.simulation {
        Some(s) => sections.push(prediction::prediction(plan, s, o.verification.as_ref().map(|v| &v.0), written)),
        None => missing.push(Missing {
            title: "Prediction",
            why: if plan.scene.simulation.is_some() {
                format!("run <code>fspa simulate {}</code> or <code>fspa run</code>", esc(&scene_file))
            } else {
                "the scene has no <code>[simulation]</code> section".into()
            },
        }),
    }
    if o.simulation.is_none()
        && let Some((v, _)) = &o.verification
    {
        sections.push(prediction::verification_only(plan, v, written));
    }
    debug_assert_eq!(sections.iter().map(|s| s.id).collect::<Vec<_>>(), section_ids(o));
    let mut warnings = plan.warnings.clone();
    warnings.extend(o.warnings.iter().cloned());
    let mut s = String::from("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    s += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
    s += &format!("<title>{} \u{2013} fspa job sheet</title>\n", esc(&plan.name));
    s += &format!("<style>\n{STYLE}</style>\n</head>\n<body>\n");
    s += &header(plan, &scene_file, &warnings, &sections, &missing);
    for sec in &sections {
        s += &format!("<section id=\"{}\">\n<h2>{}</h2>\n{}\n</section>\n", sec.id, esc(sec.title), sec.body);
    }
    s += "<footer>fspa ";
    s += env!("CARGO_PKG_VERSION");
    s += " \u{00b7} every figure on this page comes from the files beside it in the output folder</footer>\n";
    if o.simulation.is_some() {
        s += &format!("<script>\n{VIEWER}</script>\n");
    }
    s += "</body>\n</html>\n";
    s.into_bytes()
}

/// The header: what the sheet is of, where it came from, the warnings and the contents.
fn header(plan: &Plan, scene_file: &str, warnings: &[Warning], sections: &[Section], missing: &[Missing]) -> String {
    let mut s = format!("<header>\n<h1>{} <span class=\"sub\">job sheet</span></h1>\n", esc(&plan.name));
    let sheet = &plan.scene.sheet;
    let pair = plan.scene.materials.resolve();
    s += &facts(&[
        ("Scene", html::file(scene_file)),
        (
            "Pillow",
            match (&sheet.outline, plan.shape.rect.is_none()) {
                (Some(file), true) => format!(
                    "outline {} ({} \u{00d7} {} mm across), seal band {} mm, {}",
                    html::file(&file.display().to_string()),
                    num(sheet.length_mm, 1),
                    num(sheet.width_mm, 1),
                    num(sheet.seal_band_mm, 1),
                    plan.shape.assembly.name()
                ),
                _ => format!(
                    "{} \u{00d7} {} mm, seal band {} mm",
                    num(sheet.length_mm, 1),
                    num(sheet.width_mm, 1),
                    num(sheet.seal_band_mm, 1)
                ),
            },
        ),
        (
            "Materials",
            format!(
                "stiff {} on soft {}, {}",
                esc(&pair.stiff.name),
                esc(&pair.soft.name),
                match pair.micromechanics {
                    crate::material::Micromechanics::RuleOfMixtures => "design law: rule of mixtures (eq 7)",
                    crate::material::Micromechanics::HalpinTsai => "design law: Halpin-Tsai",
                    crate::material::Micromechanics::Texture
                        if plan.texture_law.as_ref().is_some_and(|l| l.efficiency.is_some()) =>
                        "design law: measured on grown textures and on textured pillows of this chamber \
                         (homogenise/law.csv, homogenise/calibration.csv)",
                    crate::material::Micromechanics::Texture =>
                        "design law: measured on grown textures (homogenise/law.csv)",
                }
            ),
        ),
        ("Made by", format!("fspa {}", env!("CARGO_PKG_VERSION"))),
    ]);
    s += "<details class=\"inputs\" open><summary>Input digests (SHA-256)</summary><table class=\"digests\"><tbody>";
    for i in &plan.inputs {
        s += &format!("<tr><td>{}</td><td><code>{}</code></td></tr>", esc(&i.name), esc(&i.sha256));
    }
    s += "</tbody></table></details>\n";
    if !warnings.is_empty() {
        s += "<div class=\"warnings\" role=\"alert\"><h3>Warnings</h3><ul>";
        for w in warnings {
            s += &format!("<li>{} <span class=\"remedy\">\u{2192} {}</span></li>", esc(&w.message), esc(&w.remedy));
        }
        s += "</ul></div>\n";
    }
    s += "<nav class=\"contents\"><h3>On this sheet</h3><ol>";
    for sec in sections {
        s += &format!("<li><a href=\"#{}\">{}</a></li>", sec.id, esc(sec.title));
    }
    s += "</ol>";
    if !missing.is_empty() {
        s += "<p class=\"missing-title\">Not on this sheet:</p><ul class=\"missing\">";
        for m in missing {
            s += &format!("<li><b>{}</b>: {}</li>", esc(m.title), m.why);
        }
        s += "</ul>";
    }
    s += "</nav>\n</header>\n";
    s
}

/// The design: each face's orientation field and texture, and the optimisation if it ran.
fn design(plan: &Plan, o: &Outcomes, written: &Written) -> Section {
    let mut body = String::new();
    if let Some(opt) = &o.optimisation {
        let r = &opt.state.result.report;
        body += &format!(
            "<p>Orientation field optimised for <b>{}</b> at {} kPa: objective {} \u{2192} {} in {} iterations, {}; stopped by: {}.</p>",
            esc(opt.settings.objective.name()),
            opt.state.result.pressures_kpa.iter().map(|p| num(*p, 0)).collect::<Vec<_>>().join(", "),
            num(r.initial_objective, 4),
            num(r.final_objective, 4),
            r.iterations,
            if r.converged { "converged" } else { "not converged" },
            esc(&r.stop_reason)
        );
    }
    body += "<div class=\"faces\">";
    for f in &o.patterns {
        let p = &f.pattern;
        let m = &p.metrics;
        let plan_face = plan.faces.iter().find(|pf| pf.face == p.face);
        let origin = plan_face.map(|pf| pf.origin.as_str()).unwrap_or("");
        let orient = img(
            "image/png",
            &written.get(&format!("pattern/{}-orientation.png", p.face.name()), || {
                png::orientation_png(p, plan.scene.pattern.pitch_mm)
            }),
            &format!("{} face: orientation field", p.face.name()),
            "width:100%",
        );
        let texture = img(
            "image/png",
            &written.get(&format!("pattern/{}.png", p.face.name()), || png::texture_png(p)),
            &format!("{} face: texture", p.face.name()),
            "width:100%;image-rendering:pixelated",
        );
        body += &format!(
            "<div class=\"face\"><h3>{} face</h3>{}{}{}</div>",
            esc(&capitalise(p.face.name())),
            figure(&orient, "orientation field (stiff direction)"),
            figure(&texture, "texture: black = stiff patch"),
            facts(&[
                ("Method", esc(&p.method)),
                ("Field", esc(origin)),
                ("Stiff share", format!("{} %", num(100.0 * m.stiff_fraction, 1))),
                ("Period", format!("{} mm (pitch {} mm)", html::opt(m.period_mm, 2), num(m.pitch_mm, 2))),
                ("Alignment error", format!("{} deg", html::opt(m.orientation_error_deg, 1))),
            ])
        );
    }
    body += "</div>";
    Section { id: "design", title: "Design", body }
}

/// The display width (mm) and scale (page mm per real mm) of a drawing `width_mm` wide.
pub fn fit(width_mm: f64) -> (f64, f64) {
    let w = width_mm.min(CONTENT_WIDTH_MM).max(1.0);
    (w, w / width_mm.max(1e-9))
}

#[cfg(test)]
mod tests {
    use super::fit;

    #[test]
    fn drawings_wider_than_the_page_are_scaled_to_fit_and_others_kept_at_full_size() {
        assert_eq!(fit(100.0), (100.0, 1.0));
        let (w, s) = fit(372.0);
        assert_eq!(w, 186.0);
        assert!((s - 0.5).abs() < 1e-12);
    }
}
