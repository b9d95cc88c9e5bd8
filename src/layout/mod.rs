//! The flat layout of the heat-bonding method, and the drawings made from it.
//!
//! One TPU sheet carries both faces side by side, mirror images across a fold line along the
//! actuator's length:
//!
//! ```text
//!   y ^  +--------------------------------------+   sheet margin m all round
//!     |  |  bottom face, mirrored (y -> 2W - y) |   seal band on the far edge and both ends
//!     |  |- - - - - - - fold  (y = m + W) - - - |   no seal: the fold closes this edge
//!     |  |  top face                            |   seal band on the near edge and both ends
//!     |  +--------------------------------------+
//!     +------------------------------------------> x (actuator axis)
//! ```
//!
//! Sheet coordinates (x along the length, y across, seen from the top face) map to the layout by
//! `top: (x, y) -> (x + m, y + m)` and `bottom: (x, y) -> (x + m, m + 2W - y)`. Folding the sheet
//! along the fold line reflects the bottom half back onto the top half, so a bottom patch at
//! sheet position (x, y) lands exactly under the top face's (x, y): for twisting designs, whose
//! faces differ, each face still lands where the design puts it. The reflection only changes y as
//! `2 axis - y`, so it is exact, and it reverses ring order to keep orientations.
//!
//! The laser file and the heat-press drawing share this frame and its registration marks: three
//! circles and one triangle in the corners of the margin (asymmetric, so the cut sheet cannot be
//! placed rotated or flipped without the marks disagreeing).

use kurbo::{Point, Rect};
use serde::Serialize;

use crate::cam::FacePatches;
use crate::field::Face;
use crate::geom::drawing::{Anchor, Drawing, Layer, Shape};
use crate::geom::{Polygon, Ring, rect_ring};
use crate::machine::Machines;
use crate::scene::{CamSettings, Sheet, ValveEnd};

/// A patch placed on the layout.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedPatch {
    /// `T1`, `T2`, ... on the top face, `B1`, ... on the bottom face, left to right.
    pub id: String,
    pub face: Face,
    /// Nominal outline (before kerf), layout frame.
    pub shape: Polygon,
}

/// Shape of a registration mark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MarkKind {
    Circle,
    Triangle,
}

/// A registration mark, as a closed outline.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    pub kind: MarkKind,
    pub centre: Point,
    pub ring: Ring,
}

/// The whole TPU sheet in the layout frame (origin at its lower-left corner).
#[derive(Debug, Clone, PartialEq)]
pub struct SheetLayout {
    pub sheet: Rect,
    pub margin: f64,
    /// Face rectangles: [top, bottom].
    pub faces: [Rect; 2],
    pub fold_y: f64,
    /// Seal bands to be welded (three open edges of the pillow, on both halves).
    pub seals: Vec<Rect>,
    /// Valve zones (both faces) and the inlet channels through the end seal.
    pub valves: Vec<Rect>,
    pub inlets: Vec<Rect>,
    pub patches: Vec<PlacedPatch>,
    pub marks: Vec<Mark>,
    /// Length and width of the actuator, mm.
    pub length: f64,
    pub width: f64,
}

fn circle(c: Point, r: f64, n: usize) -> Ring {
    (0..n).map(|k| c + kurbo::Vec2::from_angle(std::f64::consts::TAU * k as f64 / n as f64) * r).collect()
}

/// Builds the layout of both faces' patches on one sheet.
pub fn sheet_layout(sheet: &Sheet, faces: &[FacePatches], s: &CamSettings) -> SheetLayout {
    let (l, w, m, sb) = (sheet.length_mm, sheet.width_mm, s.sheet_margin_mm, sheet.seal_band_mm);
    let top_rect = Rect::new(m, m, m + l, m + w);
    let bottom_rect = Rect::new(m, m + w, m + l, m + 2.0 * w);
    let page = Rect::new(0.0, 0.0, l + 2.0 * m, 2.0 * w + 2.0 * m);
    let place = |face: Face, p: &Polygon| -> Polygon {
        match face {
            Face::Top => p.map(|q| Point::new(q.x + m, q.y + m)),
            Face::Bottom => p.mirror_y(w).map(|q| Point::new(q.x + m, q.y + m)),
        }
    };
    let mut patches = Vec::new();
    for fp in faces {
        let mut placed: Vec<Polygon> = fp.patches.iter().map(|p| place(fp.face, p)).collect();
        placed.sort_by(|a, b| {
            let (pa, pb) = (a.label_point(), b.label_point());
            (pa.x, pa.y).partial_cmp(&(pb.x, pb.y)).unwrap_or(std::cmp::Ordering::Equal)
        });
        let prefix = if fp.face == Face::Top { "T" } else { "B" };
        for (k, shape) in placed.into_iter().enumerate() {
            patches.push(PlacedPatch { id: format!("{prefix}{}", k + 1), face: fp.face, shape });
        }
    }
    // seal bands: both ends of both halves, the top half's near edge, the bottom half's far edge
    let seals = vec![
        Rect::new(m, m, m + sb, m + 2.0 * w),
        Rect::new(m + l - sb, m, m + l, m + 2.0 * w),
        Rect::new(m + sb, m, m + l - sb, m + sb),
        Rect::new(m + sb, m + 2.0 * w - sb, m + l - sb, m + 2.0 * w),
    ];
    let mut valves = Vec::new();
    let mut inlets = Vec::new();
    if let Some(v) = sheet.valve_zone() {
        let top = Rect::new(v.x0 + m, v.y0 + m, v.x1 + m, v.y1 + m);
        let bottom = Rect::new(v.x0 + m, m + 2.0 * w - v.y1, v.x1 + m, m + 2.0 * w - v.y0);
        valves.push(top);
        valves.push(bottom);
        let (ix0, ix1) = match sheet.valve.end {
            ValveEnd::End => (m + l - sb, m + l),
            _ => (m, m + sb),
        };
        inlets.push(Rect::new(ix0, top.y0, ix1, top.y1));
        inlets.push(Rect::new(ix0, bottom.y0, ix1, bottom.y1));
    }
    let ms = s.mark_size_mm;
    let (cx0, cy0, cx1, cy1) = (0.5 * m, 0.5 * m, page.x1 - 0.5 * m, page.y1 - 0.5 * m);
    let tri = |c: Point| -> Ring {
        let r = 0.6 * ms;
        (0..3)
            .map(|k| {
                c + kurbo::Vec2::from_angle(std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU * k as f64 / 3.0) * r
            })
            .collect()
    };
    let marks = vec![
        Mark { kind: MarkKind::Circle, centre: Point::new(cx0, cy0), ring: circle(Point::new(cx0, cy0), 0.5 * ms, 48) },
        Mark { kind: MarkKind::Circle, centre: Point::new(cx1, cy0), ring: circle(Point::new(cx1, cy0), 0.5 * ms, 48) },
        Mark { kind: MarkKind::Circle, centre: Point::new(cx0, cy1), ring: circle(Point::new(cx0, cy1), 0.5 * ms, 48) },
        Mark { kind: MarkKind::Triangle, centre: Point::new(cx1, cy1), ring: tri(Point::new(cx1, cy1)) },
    ];
    SheetLayout {
        sheet: page,
        margin: m,
        faces: [top_rect, bottom_rect],
        fold_y: m + w,
        seals,
        valves,
        inlets,
        patches,
        marks,
        length: l,
        width: w,
    }
}

impl SheetLayout {
    /// Bounding box of every patch (the area the press must cover).
    pub fn patch_extent(&self) -> Option<Rect> {
        crate::geom::bounds(self.patches.iter().flat_map(|p| p.shape.outer.iter()))
    }
}

/// The heat-press and seal layout: an annotated 1:1 drawing for the operator.
pub fn press_drawing(name: &str, layout: &SheetLayout, machines: &Machines) -> Drawing {
    let notes_h = 46.0;
    let page = Rect::new(layout.sheet.x0, layout.sheet.y0 - notes_h, layout.sheet.x1.max(190.0), layout.sheet.y1);
    let mut d = Drawing::new(format!("{name}: heat-press and seal layout (print at 100 %)"), page);
    let sheet = d.layer(Layer::new("SHEET", 7, (0, 0, 0), None, 0.3, 0.0, "TPU sheet outline"));
    let faces = d.layer(Layer::new("FACES", 8, (140, 140, 140), None, 0.15, 0.0, "outlines of the two faces"));
    let seal = d.layer(Layer::new(
        "SEAL",
        30,
        (255, 128, 0),
        Some(((255, 160, 60), 0.35)),
        0.1,
        0.0,
        "seal bands: impulse-seal after folding",
    ));
    let valve = d.layer(Layer::new(
        "VALVE",
        6,
        (160, 0, 160),
        Some(((200, 120, 200), 0.35)),
        0.15,
        0.0,
        "valve zone and inlet: keep free of patches",
    ));
    let fold = d.layer(Layer::new("FOLD", 5, (0, 0, 255), None, 0.3, 4.0, "fold line"));
    let patches = d.layer(Layer::new(
        "PATCHES",
        250,
        (40, 40, 40),
        Some(((60, 60, 60), 0.55)),
        0.1,
        0.0,
        "Dyneema patch placement (nominal outlines)",
    ));
    let ids = d.layer(Layer::new("PATCH_IDS", 1, (200, 0, 0), None, 0.1, 0.0, "patch identifiers"));
    let marks =
        d.layer(Layer::new("MARKS", 3, (0, 160, 0), None, 0.2, 0.0, "registration marks, shared with the laser file"));
    let scale =
        d.layer(Layer::new("SCALE", 7, (0, 0, 0), None, 0.25, 0.0, "scale bar: check it measures 50 mm on the print"));
    let notes = d.layer(Layer::new("NOTES", 7, (0, 0, 0), None, 0.1, 0.0, "process notes"));
    d.push(sheet, Shape::Polyline { points: rect_ring(layout.sheet), closed: true });
    for f in &layout.faces {
        d.push(faces, Shape::Polyline { points: rect_ring(*f), closed: true });
    }
    for s in &layout.seals {
        d.push(seal, Shape::Region { rings: vec![rect_ring(*s)] });
    }
    for v in layout.valves.iter().chain(&layout.inlets) {
        d.push(valve, Shape::Region { rings: vec![rect_ring(*v)] });
    }
    d.push(
        fold,
        Shape::Polyline {
            points: vec![Point::new(layout.sheet.x0, layout.fold_y), Point::new(layout.sheet.x1, layout.fold_y)],
            closed: false,
        },
    );
    let m = layout.margin;
    d.push(
        notes,
        Shape::Text {
            at: Point::new(m + 2.0, layout.fold_y + 1.0),
            height: 2.0,
            text: "FOLD".into(),
            anchor: Anchor::Left,
        },
    );
    d.push(
        notes,
        Shape::Text { at: Point::new(m + 2.0, m + 1.0), height: 2.0, text: "TOP face".into(), anchor: Anchor::Left },
    );
    d.push(
        notes,
        Shape::Text {
            at: Point::new(m + 2.0, layout.faces[1].y1 - 3.0),
            height: 2.0,
            text: "BOTTOM face (mirrored)".into(),
            anchor: Anchor::Left,
        },
    );
    for p in &layout.patches {
        let mut rings = vec![p.shape.outer.clone()];
        rings.extend(p.shape.holes.iter().cloned());
        d.push(patches, Shape::Region { rings });
    }
    for p in &layout.patches {
        d.push(
            ids,
            Shape::Text {
                at: p.shape.label_point() - kurbo::Vec2::new(0.0, 0.6),
                height: 1.6,
                text: p.id.clone(),
                anchor: Anchor::Centre,
            },
        );
    }
    for mk in &layout.marks {
        d.push(marks, Shape::Polyline { points: mk.ring.clone(), closed: true });
    }
    // scale bar: 50 mm with 10 mm ticks, below the sheet
    let (sx, sy) = (m, layout.sheet.y0 - 8.0);
    d.push(scale, Shape::Polyline { points: vec![Point::new(sx, sy), Point::new(sx + 50.0, sy)], closed: false });
    for k in 0..=5 {
        let x = sx + 10.0 * k as f64;
        let t = if k % 5 == 0 { 3.0 } else { 1.5 };
        d.push(scale, Shape::Polyline { points: vec![Point::new(x, sy), Point::new(x, sy + t)], closed: false });
    }
    d.push(
        scale,
        Shape::Text { at: Point::new(sx + 53.0, sy), height: 2.5, text: "50 mm".into(), anchor: Anchor::Left },
    );
    let hp = &machines.heat_press;
    let se = &machines.sealer;
    let lines = [
        format!("{name} - heat-press and seal layout, 1:1 (mm). Patches: {}", layout.patches.len()),
        format!("Heat press ({}): {} C, {} kPa, {} s", hp.name, hp.temperature_c, hp.pressure_kpa, hp.time_s),
        format!("Seal ({}): {} C, {} s on the orange bands, valve in the inlet", se.name, se.temperature_c, se.time_s),
        "Align the cut sheet by its marks: three circles, triangle top right.".to_string(),
        "Caution: UHMWPE (Dyneema) softens near TPU welding temperatures; do not exceed the tested press temperature."
            .to_string(),
    ];
    for (k, t) in lines.iter().enumerate() {
        d.push(
            notes,
            Shape::Text {
                at: Point::new(m, layout.sheet.y0 - 16.0 - 6.0 * k as f64),
                height: 2.5,
                text: t.clone(),
                anchor: Anchor::Left,
            },
        );
    }
    d
}

/// Process record of the heat-press and seal steps (written as JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProcessRecord {
    pub scene: String,
    pub sheet_mm: [f64; 2],
    pub margin_mm: f64,
    pub fold_line_y_mm: f64,
    pub heat_press: PressStep,
    pub seal: SealStep,
    pub patches: Vec<PatchRecord>,
    pub registration_marks: Vec<MarkRecord>,
    pub checklist: Vec<String>,
    pub cautions: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PressStep {
    pub machine: String,
    pub temperature_c: f64,
    pub pressure_kpa: f64,
    pub time_s: f64,
    /// Area the platen must cover (bounding box of the patches), mm.
    pub pressed_area_mm: [f64; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SealStep {
    pub machine: String,
    pub temperature_c: f64,
    pub time_s: f64,
    pub seal_band_mm: f64,
    /// Seams to weld after folding, with their lengths, mm.
    pub seams: Vec<(String, f64)>,
    /// Passes of the sealing bar for the longest seam.
    pub passes_longest_seam: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PatchRecord {
    pub id: String,
    pub face: Face,
    pub area_mm2: f64,
    pub label_mm: [f64; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarkRecord {
    pub kind: MarkKind,
    pub centre_mm: [f64; 2],
}

/// The process record for the operator.
pub fn process_record(name: &str, layout: &SheetLayout, machines: &Machines, seal_band: f64) -> ProcessRecord {
    let hp = &machines.heat_press;
    let se = &machines.sealer;
    let ext = layout.patch_extent().unwrap_or(Rect::ZERO);
    let seams = vec![
        ("valve end".to_string(), layout.width),
        ("far end".to_string(), layout.width),
        ("open long edge".to_string(), layout.length),
    ];
    let longest = seams.iter().map(|s| s.1).fold(0.0, f64::max);
    ProcessRecord {
        scene: name.into(),
        sheet_mm: [layout.sheet.width(), layout.sheet.height()],
        margin_mm: layout.margin,
        fold_line_y_mm: layout.fold_y,
        heat_press: PressStep {
            machine: hp.name.clone(),
            temperature_c: hp.temperature_c,
            pressure_kpa: hp.pressure_kpa,
            time_s: hp.time_s,
            pressed_area_mm: [ext.width(), ext.height()],
        },
        seal: SealStep {
            machine: se.name.clone(),
            temperature_c: se.temperature_c,
            time_s: se.time_s,
            seal_band_mm: seal_band,
            seams,
            passes_longest_seam: (longest / se.bar_length_mm).ceil().max(1.0) as usize,
        },
        patches: layout
            .patches
            .iter()
            .map(|p| {
                let l = p.shape.label_point();
                PatchRecord { id: p.id.clone(), face: p.face, area_mm2: p.shape.area(), label_mm: [l.x, l.y] }
            })
            .collect(),
        registration_marks: layout.marks.iter().map(|m| MarkRecord { kind: m.kind, centre_mm: [m.centre.x, m.centre.y] }).collect(),
        checklist: vec![
            "Print the layout at 100 %; the scale bar must measure 50 mm.".into(),
            "Cut the Dyneema sheet from the laser file, marks included; weed the waste, keep the patches on the transfer film.".into(),
            "Lay the TPU sheet on the print; place the cut sheet so its three circles and the triangle sit on the printed marks.".into(),
            "Check every patch ID on the print has its patch, and no patch lies on a seal band or the valve zone.".into(),
            format!("Press at {} C, {} kPa for {} s; cool, peel the transfer film, check the patch edges have bonded.", hp.temperature_c, hp.pressure_kpa, hp.time_s),
            "Fold along the fold line, patches outside; check the two faces' outlines coincide.".into(),
            format!("Insert the valve at the inlet; seal the three open edges at {} C for {} s.", se.temperature_c, se.time_s),
            "Leak-test at low pressure before the first full inflation.".into(),
        ],
        cautions: vec![
            "TPU welding temperatures are close to where UHMWPE (Dyneema) softens (about 145 C, unconfirmed): do not exceed the tested press temperature.".into(),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cam::FaceCamReport;
    use crate::geom::signed_area;

    fn report(face: Face) -> FaceCamReport {
        FaceCamReport {
            face,
            traced_rings: 0,
            traced_vertices: 0,
            simplified_vertices: 0,
            chord_tolerance_mm: 0.03,
            raster_fraction: 0.0,
            traced_fraction: 0.0,
            final_fraction: 0.0,
            zone_area_mm2: 1.0,
            area_traced_mm2: 0.0,
            area_after_mm2: 0.0,
            islands_removed: 0,
            split_at_necks: 0,
            holes_filled: 0,
            small_patches_removed: 0,
            min_feature_mm: 1.0,
            min_patch_area_mm2: 1.0,
            narrowest_feature_mm: Some(1.0),
            patches: 1,
            holes: 0,
            vertices: 4,
        }
    }

    #[test]
    fn folding_the_layout_puts_each_bottom_patch_under_its_design_position() {
        let sheet = Sheet::rectangle(200.0, 40.0, 5.0);
        // an asymmetric patch on each face (as in a twisting design)
        let tri = Polygon {
            outer: vec![Point::new(20.0, 10.0), Point::new(50.0, 12.0), Point::new(30.0, 30.0)],
            holes: vec![],
        };
        let faces = [
            FacePatches { face: Face::Top, patches: vec![tri.clone()], report: report(Face::Top) },
            FacePatches { face: Face::Bottom, patches: vec![tri.clone()], report: report(Face::Bottom) },
        ];
        let s = CamSettings::default();
        let l = sheet_layout(&sheet, &faces, &s);
        let m = s.sheet_margin_mm;
        let bottom = l.patches.iter().find(|p| p.face == Face::Bottom).unwrap();
        assert!(signed_area(&bottom.shape.outer) > 0.0, "orientation kept");
        // fold: reflect across the fold line, then back to sheet coordinates
        let folded = bottom.shape.mirror_y(l.fold_y).map(|q| Point::new(q.x - m, q.y - m));
        let mut a = folded.outer.clone();
        let mut b = tri.outer.clone();
        a.sort_by(|p, q| (p.x, p.y).partial_cmp(&(q.x, q.y)).unwrap());
        b.sort_by(|p, q| (p.x, p.y).partial_cmp(&(q.x, q.y)).unwrap());
        for (p, q) in a.iter().zip(&b) {
            assert!(p.distance(*q) < 1e-12, "{p:?} vs {q:?}");
        }
        assert_eq!(l.marks.len(), 4);
        assert_eq!(l.marks.iter().filter(|m| m.kind == MarkKind::Triangle).count(), 1);
    }
}
