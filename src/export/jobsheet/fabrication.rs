//! The job sheet's machine sections: the laser cut, the heat press and seal, the embroidery.
//! Every number comes from the same outcome the machine files were written from.

use crate::export::drawing::{DrawingWriter, SvgWriter};
use crate::export::outputs::file_stem;
use crate::export::stitches::{StitchWriter, SvgPreview};
use crate::field::Face;
use crate::geom::drawing::Drawing;
use crate::layout::ProcessRecord;
use crate::pipeline::{CamOutcome, EmbroideryOutcome, LaserOutcome, Plan, PressOutcome};

use super::html::{esc, facts, figure, file, img, num, table};
use super::{Section, fit};

/// A drawing at the largest scale that fits the page, with a caption that states the scale.
fn drawing_figure(d: &Drawing, alt: &str, what: &str) -> String {
    let w = d.page.width();
    let (shown, scale) = fit(w);
    // Hairlines and 1.6 mm patch IDs that a 1:1 print shows are lost at a reduced scale: on
    // the page every line is at least 0.3 mm wide and every text 1.6 mm high (the files
    // themselves keep theirs).
    let mut shown_d = d.clone();
    for l in &mut shown_d.layers {
        l.stroke_mm = l.stroke_mm.max(0.3 / scale);
    }
    for e in &mut shown_d.entities {
        if let crate::geom::drawing::Shape::Text { height, .. } = &mut e.shape {
            *height = height.max(1.6 / scale);
        }
    }
    let image = img("image/svg+xml", &SvgWriter.write(&shown_d), alt, &format!("width:{shown:.1}mm"));
    let scale_text = if scale > 0.999 {
        "shown at 100 %".to_string()
    } else {
        format!(
            "shown at {} % (1 : {}); a 50 mm length measures {} mm here",
            num(100.0 * scale, 0),
            num(1.0 / scale, 2),
            num(50.0 * scale, 1)
        )
    };
    figure(&image, &format!("{what}, {} \u{00d7} {} mm, {scale_text}", num(w, 0), num(d.page.height(), 0)))
}

/// The drawing's layers as a colour legend.
fn legend(d: &Drawing) -> String {
    let rows: Vec<Vec<String>> = d
        .layers
        .iter()
        .filter(|l| d.entities.iter().any(|e| d.layers.get(e.layer).is_some_and(|x| x.name == l.name)))
        .map(|l| {
            let (r, g, b) = l.rgb;
            vec![
                format!("<span class=\"swatch\" style=\"background:#{r:02x}{g:02x}{b:02x}\"></span>"),
                format!("<code class=\"nowrap\">{}</code>", esc(&l.name)),
                esc(&l.purpose),
            ]
        })
        .collect();
    table("legend", &["", "layer", "what it is"], &rows)
}

/// The laser section.
pub fn laser(plan: &Plan, c: &CamOutcome, l: &LaserOutcome) -> Section {
    let j = &l.job;
    let m = &plan.machines.laser;
    let stem = file_stem(&plan.name);
    let inner = j.cuts.iter().filter(|c| c.inner).count();
    let ext = l.drawing.extents();
    let patches = |f: Face| c.faces.iter().filter(|p| p.face == f).map(|p| p.report.patches).sum::<usize>();
    let mut body = drawing_figure(&l.drawing, "laser cut layout", "Cut layout of the Dyneema sheet");
    body += "<div class=\"cols\">";
    body += &facts(&[
        (
            "Cut file",
            format!("{} (also {})", file(&format!("laser/{stem}-cut.dxf")), file(&format!("laser/{stem}-cut.svg"))),
        ),
        ("Machine", esc(&m.name)),
        (
            "Bed",
            format!(
                "{} \u{00d7} {} mm; job {} \u{00d7} {} mm",
                num(m.bed_length_mm, 0),
                num(m.bed_width_mm, 0),
                num(ext.width(), 1),
                num(ext.height(), 1)
            ),
        ),
        ("Kerf", format!("{} mm (offset already applied to every cut)", num(j.kerf_mm, 3))),
        ("Smallest feature", format!("{} mm", num(m.min_feature_mm, 2))),
        ("Patches", format!("{} top, {} bottom", patches(Face::Top), patches(Face::Bottom))),
        ("Cuts", format!("{}: {} inner, then {} outer", j.cuts.len(), inner, j.cuts.len() - inner)),
        ("Cut length", format!("{} m", num(j.cut_length_mm / 1000.0, 2))),
        ("Travel", format!("{} m (unordered: {} m)", num(j.travel_mm / 1000.0, 2), num(j.naive_travel_mm / 1000.0, 2))),
    ]);
    body += &legend(&l.drawing);
    body += "</div>";
    Section { id: "laser", title: "Laser", body }
}

/// The checklist of the paper's fabrication steps, with tick boxes.
fn checklist(r: &ProcessRecord) -> String {
    let mut s = String::from("<ol class=\"checklist\">");
    for (i, step) in r.checklist.iter().enumerate() {
        s += &format!("<li><label><input type=\"checkbox\" id=\"step{}\"> {}</label></li>", i + 1, esc(step));
    }
    s += "</ol>";
    s
}

/// The heat-press and seal section.
pub fn press(plan: &Plan, p: &PressOutcome) -> Section {
    let r = &p.record;
    let stem = file_stem(&plan.name);
    let mut body =
        drawing_figure(&p.drawing, "heat-press and seal layout with patch IDs", "Heat-press and seal layout");
    body += &format!(
        "<p class=\"note\">For the template, print {} at 100 % (its 50 mm scale bar must measure 50 mm).</p>",
        file(&format!("heatpress/{stem}-layout.svg"))
    );
    let h = &r.heat_press;
    let sealing = &r.seal;
    let seams: Vec<String> = sealing.seams.iter().map(|(n, l)| format!("{} {} mm", esc(n), num(*l, 0))).collect();
    body += "<div class=\"cols\">";
    body += &format!(
        "<div><h3>Heat press</h3>{}</div>",
        facts(&[
            ("Machine", esc(&h.machine)),
            ("Temperature", format!("<b>{} \u{00b0}C</b>", num(h.temperature_c, 0))),
            ("Pressure", format!("<b>{} kPa</b>", num(h.pressure_kpa, 1))),
            ("Time", format!("<b>{} s</b>", num(h.time_s, 0))),
            ("Pressed area", format!("{} \u{00d7} {} mm", num(h.pressed_area_mm[0], 0), num(h.pressed_area_mm[1], 0))),
        ])
    );
    body += &format!(
        "<div><h3>Seal</h3>{}</div>",
        facts(&[
            ("Machine", esc(&sealing.machine)),
            ("Temperature", format!("<b>{} \u{00b0}C</b>", num(sealing.temperature_c, 0))),
            ("Time", format!("<b>{} s</b>", num(sealing.time_s, 0))),
            ("Seal band", format!("{} mm", num(sealing.seal_band_mm, 1))),
            ("Seams", seams.join(", ")),
            ("Passes, longest seam", sealing.passes_longest_seam.to_string()),
        ])
    );
    body += "</div>";
    if !r.cautions.is_empty() {
        body += "<div class=\"caution\"><b>Caution.</b><ul>";
        for c in &r.cautions {
            body += &format!("<li>{}</li>", esc(c));
        }
        body += "</ul></div>";
    }
    body += "<h3>Steps (press, fold, seal, valve)</h3>";
    body += &checklist(r);
    let rows: Vec<Vec<String>> =
        r.patches.iter().map(|p| vec![esc(&p.id), esc(p.face.name()), num(p.area_mm2, 1)]).collect();
    body += &format!(
        "<h3>Patches ({})</h3><div class=\"patches\">{}</div>",
        r.patches.len(),
        table("patch-list", &["ID", "face", "area, mm\u{00b2}"], &rows)
    );
    Section { id: "press", title: "Heat press and seal", body }
}

/// The colour stops and the sewing order. Kevlar is sewn with one thread, so the plan has no
/// colour change and one stop; the order lists the runs of regions of one face, as sewn.
fn stops(plan: &Plan, e: &EmbroideryOutcome) -> String {
    let w = &e.worksheet;
    let rows = vec![vec![
        "1".to_string(),
        esc(&plan.machines.thread.name),
        format!("all {} regions", e.plan.regions.len()),
        w.stitches.to_string(),
        num(w.run_time_min, 1),
    ]];
    let mut s = table("stops", &["stop", "thread", "sews", "stitches", "minutes"], &rows);
    let mut runs: Vec<(Face, Vec<&str>)> = Vec::new();
    for r in &e.plan.regions {
        match runs.last_mut() {
            Some((f, ids)) if *f == r.face => ids.push(&r.id),
            _ => runs.push((r.face, vec![&r.id])),
        }
    }
    let order: Vec<String> = runs
        .iter()
        .map(|(f, ids)| match ids.as_slice() {
            [one] => format!("{} {}", f.name(), esc(one)),
            [a, .., b] => format!("{} {} \u{2026} {} ({})", f.name(), esc(a), esc(b), ids.len()),
            [] => String::new(),
        })
        .collect();
    s += &format!(
        "<p class=\"note\"><b>Sewing order</b> (regions of one face in a row): {}.</p>",
        order.join(" \u{2192} ")
    );
    s
}

/// The embroidery section.
pub fn embroidery(plan: &Plan, e: &EmbroideryOutcome, written: &super::Written) -> Section {
    let w = &e.worksheet;
    let m = &plan.machines.embroidery;
    let stem = file_stem(&plan.name);
    let ext = e.plan.extents();
    let (shown, scale) = fit(ext.width().max(1.0));
    let preview = written.get(&format!("embroidery/{stem}-preview.svg"), || SvgPreview.write(&e.plan));
    let image = img("image/svg+xml", &preview, "stitch preview", &format!("width:{shown:.1}mm"));
    let mut body = figure(
        &image,
        &format!(
            "Stitch preview, {} \u{00d7} {} mm, shown at {} %",
            num(w.extents_mm[0], 0),
            num(w.extents_mm[1], 0),
            num(100.0 * scale, 0)
        ),
    );
    body += &facts(&[
        (
            "Stitch files",
            format!(
                "{} (Tajima), {} (Melco)",
                file(&format!("embroidery/{stem}.dst")),
                file(&format!("embroidery/{stem}.exp"))
            ),
        ),
        ("Machine", esc(&m.name)),
        (
            "Hoop / field",
            format!(
                "{} \u{00d7} {} mm; design {} \u{00d7} {} mm",
                num(w.field_mm[0], 0),
                num(w.field_mm[1], 0),
                num(w.extents_mm[0], 1),
                num(w.extents_mm[1], 1)
            ),
        ),
        (
            "Start point",
            format!("design centre, at ({}, {}) mm on the layout", num(w.origin_mm[0], 1), num(w.origin_mm[1], 1)),
        ),
        (
            "Thread",
            format!(
                "{} ({} mm, rows {} mm, stitch {} mm)",
                esc(&plan.machines.thread.name),
                num(plan.machines.thread.thickness_mm, 2),
                num(plan.machines.thread.row_spacing_mm, 2),
                num(plan.machines.thread.stitch_length_mm, 1)
            ),
        ),
        ("Stitches", format!("<b>{}</b>", w.stitches)),
        ("Jumps / trims", format!("{} / {}", w.jumps, w.trims)),
        ("Colour changes", w.colour_changes.to_string()),
        ("Regions", format!("{} ({} outlined instead of filled)", w.regions, w.regions_outlined)),
        ("Run time", format!("<b>{} min</b> at {} stitches/min", num(w.run_time_min, 1), num(w.speed_spm, 0))),
        ("Needle thread", format!("{} m", num(w.needle_thread_m, 1))),
        ("Bobbin thread", format!("{} m", num(w.bobbin_thread_m, 1))),
        (
            "Longest stitch",
            format!("{} mm (machine limit {} mm)", num(w.longest_stitch_mm, 2), num(m.max_stitch_mm, 1)),
        ),
    ]);
    body += "<h3>Colour stops</h3>";
    body += &stops(plan, e);
    Section { id: "embroidery", title: "Embroidery", body }
}
