//! The flat layout of the heat-bonding method, and the drawings made from it.
//!
//! One TPU sheet carries both faces. With the paper's **fold** assembly they are mirror images
//! across the fold line, a straight edge of the outline; the layout is turned by the smaller
//! angle that makes that line horizontal, the top face below or above it. For a rectangle (which folds along its far long edge,
//! y = W) the turn is none:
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
//! [`LayoutFrame`]: the turn, then for the bottom face the reflection `y -> 2 axis - y`, then the
//! shift that puts the margin round both faces. Folding the sheet along the fold line reflects
//! the bottom half back onto the top half, so a bottom patch at sheet position (x, y) lands
//! exactly under the top face's (x, y): for twisting designs, whose faces differ, each face still
//! lands where the design puts it. The reflection only changes y, so it is exact, and it reverses
//! ring order to keep orientations. With **two sheets** the bottom face is reflected the same way
//! across a line a margin above the top face (its outside up, as it is pressed) and the two are
//! cut apart along their outlines and sealed all round.
//!
//! The laser file and the heat-press drawing share this frame and its registration marks: three
//! circles and one triangle in the corners of the margin (asymmetric, so the cut sheet cannot be
//! placed rotated or flipped without the marks disagreeing).

use kurbo::{Point, Rect, Vec2};
use serde::Serialize;

use crate::cam::FacePatches;
use crate::field::Face;
use crate::geom::drawing::{Anchor, Drawing, Layer, Shape};
use crate::geom::{Polygon, Ring, rect_ring};
use crate::machine::Machines;
use crate::outline::{Assembly, SheetShape, shape::Seam};
use crate::scene::CamSettings;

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

/// The map from a face's sheet coordinates to the layout: a turn, the bottom face's reflection
/// across `y = axis_y`, a shift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayoutFrame {
    /// (cos, sin) of the turn; None for none (kept exact).
    turn: Option<(f64, f64)>,
    axis_y: f64,
    shift: Vec2,
}

impl LayoutFrame {
    fn turned(&self, p: Point) -> Point {
        match self.turn {
            Some((c, s)) => Point::new(c * p.x - s * p.y, s * p.x + c * p.y),
            None => p,
        }
    }

    /// A sheet point of `face` in the layout.
    pub fn to_layout(&self, face: Face, p: Point) -> Point {
        let q = self.turned(p);
        let q = if face == Face::Bottom { Point::new(q.x, 2.0 * self.axis_y - q.y) } else { q };
        Point::new(q.x + self.shift.x, q.y + self.shift.y)
    }

    /// A layout point of `face` back in its sheet coordinates.
    pub fn to_sheet(&self, face: Face, p: Point) -> Point {
        let q = Point::new(p.x - self.shift.x, p.y - self.shift.y);
        let q = if face == Face::Bottom { Point::new(q.x, 2.0 * self.axis_y - q.y) } else { q };
        match self.turn {
            Some((c, s)) => Point::new(c * q.x + s * q.y, -s * q.x + c * q.y),
            None => q,
        }
    }

    /// A direction of `face` (radians from the sheet's x axis) in the layout.
    pub fn angle_to_layout(&self, face: Face, a: f64) -> f64 {
        let turned = a + self.turn.map_or(0.0, |(c, s)| s.atan2(c));
        if face == Face::Bottom { -turned } else { turned }
    }

    /// A polygon of `face` in the layout, orientation kept.
    pub fn place(&self, face: Face, poly: &Polygon) -> Polygon {
        Self::map_face(face, poly, |p| self.to_layout(face, p))
    }

    /// A layout polygon of `face` back in its sheet coordinates, orientation kept.
    pub fn unplace(&self, face: Face, poly: &Polygon) -> Polygon {
        Self::map_face(face, poly, |p| self.to_sheet(face, p))
    }

    /// A point map of `face` applied to a polygon; the bottom face's maps mirror, so its rings
    /// are reversed to keep their orientation.
    fn map_face(face: Face, poly: &Polygon, f: impl Fn(Point) -> Point) -> Polygon {
        let ring = |r: &Ring| -> Ring {
            let mut out: Ring = r.iter().map(|p| f(*p)).collect();
            if face == Face::Bottom {
                out.reverse();
            }
            out
        };
        Polygon { outer: ring(&poly.outer), holes: poly.holes.iter().map(ring).collect() }
    }
}

/// The whole TPU sheet in the layout frame (origin at its lower-left corner).
#[derive(Debug, Clone, PartialEq)]
pub struct SheetLayout {
    pub sheet: Rect,
    pub margin: f64,
    pub frame: LayoutFrame,
    pub assembly: Assembly,
    /// The faces' outlines: [top, bottom].
    pub faces: [Ring; 2],
    /// The fold line, y in the layout (fold assembly).
    pub fold_y: Option<f64>,
    /// Seal bands to be welded (the outline's band on both faces, the fold edge's left out).
    pub seals: Vec<Polygon>,
    /// Valve zones (both faces) and the inlet channels through the seal band.
    pub valves: Vec<Ring>,
    pub inlets: Vec<Ring>,
    pub patches: Vec<PlacedPatch>,
    pub marks: Vec<Mark>,
    /// The pieces of outline to seal.
    pub seams: Vec<Seam>,
}

fn circle(c: Point, r: f64, n: usize) -> Ring {
    (0..n).map(|k| c + kurbo::Vec2::from_angle(std::f64::consts::TAU * k as f64 / n as f64) * r).collect()
}

/// The frame of a sheet's layout (see the module documentation).
fn layout_frame(shape: &SheetShape, margin: f64) -> LayoutFrame {
    let turn = shape.fold.and_then(|[a, b]| {
        // the smaller turn that makes the fold level: its inward normal to -y (the top face
        // below the fold) or to +y (above it)
        let t = b - a;
        let inward = Vec2::new(-t.y, t.x);
        let wrap = |x: f64| (x + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        let phi = inward.y.atan2(inward.x);
        let (below, above) = (wrap(-std::f64::consts::FRAC_PI_2 - phi), wrap(std::f64::consts::FRAC_PI_2 - phi));
        let angle = if below.abs() <= above.abs() + 1e-12 { below } else { above };
        let (s, c) = angle.sin_cos();
        (s.abs() > 1e-12 || c < 0.0).then_some((c, s))
    });
    let bare = LayoutFrame { turn, axis_y: 0.0, shift: Vec2::ZERO };
    let top =
        crate::geom::bounds(&shape.outline.iter().map(|p| bare.turned(*p)).collect::<Vec<_>>()).unwrap_or(Rect::ZERO);
    let axis_y = match shape.fold {
        Some([a, _]) => bare.turned(a).y,
        None => top.y1 + 0.5 * margin,
    };
    // the lower edge of both faces: the top's, or its reflection's across the axis
    let y_lo = top.y0.min(2.0 * axis_y - top.y1);
    LayoutFrame { turn, axis_y, shift: Vec2::new(margin - top.x0, margin - y_lo) }
}

/// Builds the layout of both faces' patches on one sheet.
pub fn sheet_layout(shape: &SheetShape, faces: &[FacePatches], s: &CamSettings) -> SheetLayout {
    let (m, sb) = (s.sheet_margin_mm, shape.seal_band_mm);
    let frame = layout_frame(shape, m);
    let outline = Polygon { outer: shape.outline.clone(), holes: Vec::new() };
    let placed_faces = [frame.place(Face::Top, &outline).outer, frame.place(Face::Bottom, &outline).outer];
    let both = crate::geom::bounds(placed_faces.iter().flatten()).unwrap_or(Rect::ZERO);
    let page = Rect::new(0.0, 0.0, both.x1 + m, both.y1 + m);
    let mut patches = Vec::new();
    for fp in faces {
        let mut placed: Vec<Polygon> = fp.patches.iter().map(|p| frame.place(fp.face, p)).collect();
        placed.sort_by(|a, b| {
            let (pa, pb) = (a.label_point(), b.label_point());
            (pa.x, pa.y).partial_cmp(&(pb.x, pb.y)).unwrap_or(std::cmp::Ordering::Equal)
        });
        let prefix = if fp.face == Face::Top { "T" } else { "B" };
        for (k, shape) in placed.into_iter().enumerate() {
            patches.push(PlacedPatch { id: format!("{prefix}{}", k + 1), face: fp.face, shape });
        }
    }
    // seal bands: the outline's band, less a strip along the fold edge (ends kept: they are
    // sealed across the fold)
    let band = crate::offset::difference(std::slice::from_ref(&outline), std::slice::from_ref(&shape.chamber));
    let band = match shape.fold {
        Some([a, b]) => {
            let t = (b - a).normalize();
            let inward = Vec2::new(-t.y, t.x);
            let (p, q) = (a + t * sb, b - t * sb);
            let strip = Polygon {
                outer: vec![p - inward, q - inward, q + inward * (sb + 1e-3), p + inward * (sb + 1e-3)],
                holes: Vec::new(),
            };
            crate::offset::difference(&band, &[strip])
        }
        None => band,
    };
    let mut seals = Vec::new();
    for face in Face::BOTH {
        seals.extend(band.iter().map(|p| frame.place(face, p)));
    }
    let mut valves = Vec::new();
    let mut inlets = Vec::new();
    if let Some(v) = &shape.valve {
        for face in Face::BOTH {
            let ring = |r: &Ring| frame.place(face, &Polygon { outer: r.clone(), holes: Vec::new() }).outer;
            valves.push(ring(&v.zone));
            inlets.push(ring(&v.inlet));
        }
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
        frame,
        assembly: shape.assembly,
        faces: placed_faces,
        fold_y: shape.fold.map(|_| frame.axis_y + frame.shift.y),
        seals,
        valves,
        inlets,
        patches,
        marks,
        seams: shape.seams(),
    }
}

impl SheetLayout {
    /// Bounding box of every patch (the area the press must cover).
    pub fn patch_extent(&self) -> Option<Rect> {
        crate::geom::bounds(self.patches.iter().flat_map(|p| p.shape.outer.iter()))
    }

    /// A face's outline's bounding box in the layout.
    pub fn face_box(&self, face: Face) -> Rect {
        let k = usize::from(face == Face::Bottom);
        crate::geom::bounds(&self.faces[k]).unwrap_or(Rect::ZERO)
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
    let fold = d.layer(Layer::new(
        "FOLD",
        5,
        (0, 0, 255),
        None,
        0.3,
        4.0,
        if layout.assembly == Assembly::Fold { "fold line" } else { "fold line (none: two sheets)" },
    ));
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
        d.push(faces, Shape::Polyline { points: f.clone(), closed: true });
    }
    for s in &layout.seals {
        let mut rings = vec![s.outer.clone()];
        rings.extend(s.holes.iter().cloned());
        d.push(seal, Shape::Region { rings });
    }
    for v in layout.valves.iter().chain(&layout.inlets) {
        d.push(valve, Shape::Region { rings: vec![v.clone()] });
    }
    let m = layout.margin;
    let (top, bottom) = (layout.face_box(Face::Top), layout.face_box(Face::Bottom));
    if let Some(fold_y) = layout.fold_y {
        d.push(
            fold,
            Shape::Polyline {
                points: vec![Point::new(layout.sheet.x0, fold_y), Point::new(layout.sheet.x1, fold_y)],
                closed: false,
            },
        );
        d.push(
            notes,
            Shape::Text {
                at: Point::new(m + 2.0, fold_y + 1.0),
                height: 2.0,
                text: "FOLD".into(),
                anchor: Anchor::Left,
            },
        );
    }
    // each face's label on its side away from the other face
    let top_below = top.y0 <= bottom.y0;
    let label = |b: Rect, low: bool, text: &str| Shape::Text {
        at: Point::new(b.x0 + 2.0, if low { b.y0 + 1.0 } else { b.y1 - 3.0 }),
        height: 2.0,
        text: text.into(),
        anchor: Anchor::Left,
    };
    d.push(notes, label(top, top_below, "TOP face"));
    d.push(notes, label(bottom, !top_below, "BOTTOM face (mirrored)"));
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
    /// `fold` or `two-sheets`.
    pub assembly: Assembly,
    /// The fold line's y on the layout (fold assembly).
    pub fold_line_y_mm: Option<f64>,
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
    /// Passes of the sealing bar for the longest straight seam.
    pub passes_longest_seam: usize,
    /// Length of curved seams (a contour die or hand sealer, not the bar), mm.
    pub curved_seam_mm: f64,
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
    let seams: Vec<(String, f64)> = layout
        .seams
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let kind = if s.straight { "straight" } else { "curved" };
            let valve = if s.valve { ", valve inlet" } else { "" };
            (format!("seam {} ({kind}{valve})", k + 1), s.length_mm)
        })
        .collect();
    let longest = layout.seams.iter().filter(|s| s.straight).map(|s| s.length_mm).fold(0.0, f64::max);
    let curved: f64 = layout.seams.iter().filter(|s| !s.straight).map(|s| s.length_mm).sum();
    let total: f64 = layout.seams.iter().map(|s| s.length_mm).sum();
    let join = match layout.assembly {
        Assembly::Fold => "Fold along the fold line, patches outside; check the two faces' outlines coincide.".to_string(),
        Assembly::TwoSheets => "Cut the two faces apart along their outlines; lay the bottom face under the top, patches outside, outlines coincident.".to_string(),
    };
    let mut seal_line = format!(
        "Insert the valve at the inlet; seal the {} open seams ({total:.0} mm) at {} C for {} s.",
        layout.seams.len(),
        se.temperature_c,
        se.time_s
    );
    if curved > 0.0 {
        seal_line.push_str(&format!(
            " {curved:.0} mm of them are curved: seal those with a contour die or a hand sealer, not the bar."
        ));
    }
    ProcessRecord {
        scene: name.into(),
        sheet_mm: [layout.sheet.width(), layout.sheet.height()],
        margin_mm: layout.margin,
        assembly: layout.assembly,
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
            curved_seam_mm: curved,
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
            join,
            seal_line,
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
        let sheet = crate::scene::Sheet::rectangle(200.0, 40.0, 5.0).rect_shape();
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
        let folded = bottom.shape.mirror_y(l.fold_y.unwrap()).map(|q| Point::new(q.x - m, q.y - m));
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

    fn sorted(mut r: Ring) -> Ring {
        r.sort_by(|p, q| (p.x, p.y).partial_cmp(&(q.x, q.y)).unwrap());
        r
    }

    #[test]
    fn a_slanted_fold_is_turned_level_and_folds_each_face_onto_the_other() {
        use crate::outline::{Outline, ShapeSpec, sheet_shape};
        // a trapezoid whose long slanted edge is the only supporting edge long enough to fold
        let ring = vec![Point::new(0.0, 0.0), Point::new(150.0, 20.0), Point::new(150.0, 45.0), Point::new(0.0, 40.0)];
        let o = Outline { ring, units: "mm".into() };
        let spec = ShapeSpec {
            seal_band_mm: 4.0,
            valve: None,
            assembly: Assembly::Fold,
            fold_at: Some(Point::new(75.0, 10.0)),
            axis: Default::default(),
        };
        let shape = sheet_shape(&o, &spec, std::path::Path::new("t.dxf")).unwrap();
        let tri = Polygon {
            outer: vec![Point::new(20.0, 10.0), Point::new(50.0, 14.0), Point::new(30.0, 30.0)],
            holes: vec![],
        };
        let faces = [
            FacePatches { face: Face::Top, patches: vec![tri.clone()], report: report(Face::Top) },
            FacePatches { face: Face::Bottom, patches: vec![tri.clone()], report: report(Face::Bottom) },
        ];
        let l = sheet_layout(&shape, &faces, &CamSettings::default());
        let fold_y = l.fold_y.unwrap();
        // the fold edge is level on the layout, the faces on either side of it: the edge's
        // inward normal points up, so the smaller turn (8 degrees) puts the top face above it
        let top = l.face_box(Face::Top);
        let bottom = l.face_box(Face::Bottom);
        assert!((top.y0 - fold_y).abs() < 1e-9 && (bottom.y1 - fold_y).abs() < 1e-9, "{top:?} {bottom:?} {fold_y}");
        let turn = l.frame.angle_to_layout(Face::Top, 0.0).to_degrees();
        assert!((turn + 20f64.atan2(150.0).to_degrees()).abs() < 1e-9, "turned by {turn} deg");
        // the layout's faces are the outline: the same area, both counter-clockwise
        for f in &l.faces {
            assert!((signed_area(f) - crate::geom::signed_area(&shape.outline)).abs() < 1e-9);
        }
        // folding (reflection across the fold line) puts the bottom patch on the top one
        let b = l.patches.iter().find(|p| p.face == Face::Bottom).unwrap();
        let t = l.patches.iter().find(|p| p.face == Face::Top).unwrap();
        for (p, q) in sorted(b.shape.mirror_y(fold_y).outer).iter().zip(sorted(t.shape.outer.clone()).iter()) {
            assert!(p.distance(*q) < 1e-9, "{p:?} vs {q:?}");
        }
        // and the frame maps layout points back to the sheet
        for (p, q) in sorted(l.frame.unplace(Face::Bottom, &b.shape).outer).iter().zip(sorted(tri.outer.clone()).iter())
        {
            assert!(p.distance(*q) < 1e-9);
        }
        // the seal band leaves the fold edge out: its area is the band's less the fold strip
        let band: f64 = l.seals.iter().map(Polygon::area).sum::<f64>() / 2.0;
        let full = crate::geom::signed_area(&shape.outline) - shape.chamber.area();
        let fold_len = shape.fold.map(|[a, b]| a.distance(b)).unwrap();
        assert!((full - band - 4.0 * (fold_len - 8.0)).abs() < 0.05 * fold_len, "band {band}, full {full}");
        // seams: the three other edges
        assert_eq!(l.seams.len(), 3);
        assert!(l.seams.iter().all(|s| s.straight));
    }

    #[test]
    fn two_sheets_are_laid_a_margin_apart_and_sealed_all_round() {
        let mut sheet = crate::scene::Sheet::rectangle(120.0, 30.0, 5.0);
        sheet.assembly = Assembly::TwoSheets;
        let shape = sheet.rect_shape();
        let s = CamSettings::default();
        let l = sheet_layout(&shape, &[], &s);
        assert!(l.fold_y.is_none());
        let (top, bottom) = (l.face_box(Face::Top), l.face_box(Face::Bottom));
        assert!((bottom.y0 - top.y1 - s.sheet_margin_mm).abs() < 1e-9);
        let band: f64 = l.seals.iter().map(Polygon::area).sum::<f64>() / 2.0;
        assert!((band - (120.0 * 30.0 - 110.0 * 20.0)).abs() < 1e-6, "{band}");
        let total: f64 = l.seams.iter().map(|m| m.length_mm).sum();
        assert!((total - 300.0).abs() < 1e-9 && l.seams.len() == 4);
        let r = process_record("x", &l, &Machines::defaults(), 5.0);
        assert_eq!(r.assembly, Assembly::TwoSheets);
        assert!(r.checklist.iter().any(|c| c.contains("Cut the two faces apart")));
    }
}
