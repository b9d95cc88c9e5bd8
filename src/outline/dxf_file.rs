//! The DXF reader: LWPOLYLINE and POLYLINE entities of the model space with their bulge arcs,
//! in the unit of the header's `$INSUNITS` (see the module documentation of
//! [`crate::outline`]). Other drawn entities (LINE, ARC, CIRCLE, SPLINE, ...) are not joined into
//! an outline: a file with them and no polyline is refused with the fix.

use std::path::Path;

use dxf::entities::EntityType;
use dxf::enums::Units;
use kurbo::Point;

use super::{Outline, OutlineError, OutlineOptions, RawPath, invalid, single_outline, unstated_units};

/// mm per drawing unit and its name; None for a unitless drawing.
fn units_mm(u: Units) -> Option<(f64, &'static str)> {
    Some(match u {
        Units::Millimeters => (1.0, "mm"),
        Units::Centimeters => (10.0, "cm"),
        Units::Decimeters => (100.0, "dm"),
        Units::Meters => (1000.0, "m"),
        Units::Inches => (25.4, "in"),
        Units::Feet => (304.8, "ft"),
        Units::Mils => (0.0254, "mil"),
        Units::Microns => (1e-3, "um"),
        Units::USSurveyInch => (25.4 * 1.000_002, "US survey in"),
        Units::USSurveyFeet => (304.8 * 1.000_002, "US survey ft"),
        _ => return None,
    })
}

/// The polygon of a bulge arc from `p` to `q` (bulge `b` = tan of a quarter of the included
/// angle, positive counter-clockwise), without `p`, within `tol` of the arc.
pub(crate) fn bulge_points(p: Point, q: Point, b: f64, tol: f64, out: &mut Vec<Point>) {
    let c = p.distance(q);
    if b.abs() < 1e-12 || c == 0.0 {
        out.push(q);
        return;
    }
    let theta = 4.0 * b.atan();
    let r = c / (2.0 * (0.5 * theta).sin().abs());
    // the centre is on the left of p -> q for a counter-clockwise arc under a half turn
    let m = p.midpoint(q);
    let left = kurbo::Vec2::new(-(q.y - p.y), q.x - p.x) / c;
    let centre = m + left * (0.5 * c / (0.5 * theta).tan());
    // segments so that the sagitta r (1 - cos(step / 2)) stays within tol
    let step_max = if tol >= r { std::f64::consts::PI } else { 2.0 * (1.0 - tol / r).acos() };
    let n = ((theta.abs() / step_max).ceil() as usize).clamp(1, 100_000);
    let a0 = (p.y - centre.y).atan2(p.x - centre.x);
    for k in 1..n {
        let a = a0 + theta * k as f64 / n as f64;
        out.push(Point::new(centre.x + r * a.cos(), centre.y + r * a.sin()));
    }
    out.push(q);
}

/// A polyline's vertices (x, y, bulge to the next) as a path in mm.
fn polyline(vertices: &[(f64, f64, f64)], closed: bool, scale: f64, tol: f64) -> RawPath {
    let mut points = Vec::new();
    let n = vertices.len();
    let pt = |i: usize| Point::new(vertices[i].0 * scale, vertices[i].1 * scale);
    if n > 0 {
        points.push(pt(0));
    }
    let segments = if closed { n } else { n.saturating_sub(1) };
    for i in 0..segments {
        bulge_points(pt(i), pt((i + 1) % n), vertices[i].2, tol, &mut points);
    }
    if closed && n > 1 {
        // the closing segment ended back at the first vertex
        points.pop();
    }
    RawPath { points, closed }
}

/// The outline in a DXF drawing (ASCII or binary).
pub fn outline_from_dxf(bytes: &[u8], path: &Path, opts: &OutlineOptions) -> Result<Outline, OutlineError> {
    let drawing = dxf::Drawing::load(&mut std::io::Cursor::new(bytes))
        .map_err(|e| invalid(path, format!("cannot be read as DXF: {e}"), "save the outline as DXF (R12 or later)"))?;
    let (scale, units) = match units_mm(drawing.header.default_drawing_units) {
        Some((s, name)) => (s, name.to_string()),
        None => unstated_units(
            path,
            opts,
            "$INSUNITS is unitless or missing",
            "save it with drawing units mm (AutoCAD: UNITS, insertion scale millimeters; LibreCAD: Drawing Preferences, units)",
        )?,
    };
    let mut paths = Vec::new();
    let mut others: Vec<&'static str> = Vec::new();
    for e in drawing.entities() {
        if e.common.is_in_paper_space {
            continue;
        }
        match &e.specific {
            EntityType::LwPolyline(l) => {
                let v: Vec<_> = l.vertices.iter().map(|v| (v.x, v.y, v.bulge)).collect();
                paths.push(polyline(&v, l.is_closed(), scale, opts.tolerance_mm));
            }
            EntityType::Polyline(l) => {
                let v: Vec<_> = l.vertices().map(|v| (v.location.x, v.location.y, v.bulge)).collect();
                paths.push(polyline(&v, l.is_closed(), scale, opts.tolerance_mm));
            }
            EntityType::Line(_) => others.push("LINE"),
            EntityType::Arc(_) => others.push("ARC"),
            EntityType::Circle(_) => others.push("CIRCLE"),
            EntityType::Ellipse(_) => others.push("ELLIPSE"),
            EntityType::Spline(_) => others.push("SPLINE"),
            _ => {}
        }
    }
    if paths.is_empty() && !others.is_empty() {
        others.sort_unstable();
        others.dedup();
        return Err(invalid(
            path,
            format!("draws its outline with {} entities, not one polyline", others.join(", ")),
            "join them into one closed polyline (AutoCAD: PEDIT, Join; LibreCAD: Polyline from existing segments; Inkscape's DXF export writes LWPOLYLINE)",
        ));
    }
    single_outline(paths, path, units, opts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bulge_arcs_stay_within_the_tolerance() {
        // a half circle of radius 10 from (0, 0) to (20, 0), counter-clockwise (bulge 1): below
        // the chord, through (10, -10)
        let mut pts = Vec::new();
        bulge_points(Point::new(0.0, 0.0), Point::new(20.0, 0.0), 1.0, 0.01, &mut pts);
        assert_eq!(*pts.last().unwrap(), Point::new(20.0, 0.0));
        assert!(pts.iter().any(|p| (p.y + 10.0).abs() < 0.01));
        for w in std::iter::once(Point::new(0.0, 0.0)).chain(pts.iter().copied()).collect::<Vec<_>>().windows(2) {
            let m = w[0].midpoint(w[1]);
            let r = ((m.x - 10.0).powi(2) + m.y.powi(2)).sqrt();
            assert!(10.0 - r <= 0.01 + 1e-12 && r <= 10.0 + 1e-12, "sagitta {}", 10.0 - r);
        }
        // a quarter arc clockwise (bulge -tan(pi/8)) from (0, 0) to (10, 10): centre (10, 0)
        let mut q = Vec::new();
        bulge_points(Point::new(0.0, 0.0), Point::new(10.0, 10.0), -(std::f64::consts::PI / 8.0).tan(), 0.001, &mut q);
        for p in &q {
            let r = ((p.x - 10.0).powi(2) + p.y.powi(2)).sqrt();
            assert!((r - 10.0).abs() < 1e-9, "{p:?}");
        }
    }

    #[test]
    fn a_closed_lightweight_polyline_with_rounded_ends_reads_back() {
        // a stadium 100 x 20 mm drawn by the dxf crate: two straight sides, two half-circle bulges
        let mut d = dxf::Drawing::new();
        // $INSUNITS is written from R2000 on
        d.header.version = dxf::enums::AcadVersion::R2000;
        d.header.default_drawing_units = Units::Millimeters;
        let mut l = dxf::entities::LwPolyline::default();
        for (x, y, b) in [(10.0, 0.0, 0.0), (90.0, 0.0, 1.0), (90.0, 20.0, 0.0), (10.0, 20.0, 1.0)] {
            l.vertices.push(dxf::LwPolylineVertex { x, y, bulge: b, ..Default::default() });
        }
        l.set_is_closed(true);
        d.add_entity(dxf::entities::Entity::new(EntityType::LwPolyline(l)));
        let mut bytes = Vec::new();
        d.save(&mut bytes).unwrap();
        let o = outline_from_dxf(&bytes, Path::new("stadium.dxf"), &OutlineOptions::default()).unwrap();
        let exact = 80.0 * 20.0 + std::f64::consts::PI * 100.0;
        assert!(o.area() < exact && exact - o.area() < 0.05 * o.perimeter(), "{} vs {exact}", o.area());
        assert_eq!(o.units, "mm");
        let b = o.bounds();
        assert!((b[0] - 0.0).abs() < 0.05 && (b[2] - 100.0).abs() < 0.05, "{b:?}");

        // the same without units is refused, and read when the scene states mm
        d.header.default_drawing_units = Units::Unitless;
        let mut bytes = Vec::new();
        d.save(&mut bytes).unwrap();
        let e = outline_from_dxf(&bytes, Path::new("stadium.dxf"), &OutlineOptions::default()).unwrap_err().to_string();
        assert!(e.contains("states no units") && e.contains("--assume-mm"), "{e}");
        let o2 = outline_from_dxf(
            &bytes,
            Path::new("stadium.dxf"),
            &OutlineOptions { assume_mm: true, ..Default::default() },
        )
        .unwrap();
        assert_eq!(o2.ring, o.ring);
    }

    #[test]
    fn lines_instead_of_a_polyline_are_refused_with_the_fix() {
        let mut d = dxf::Drawing::new();
        // $INSUNITS is written from R2000 on
        d.header.version = dxf::enums::AcadVersion::R2000;
        d.header.default_drawing_units = Units::Millimeters;
        for (a, b) in [((0.0, 0.0), (10.0, 0.0)), ((10.0, 0.0), (10.0, 10.0)), ((10.0, 10.0), (0.0, 0.0))] {
            let l = dxf::entities::Line::new(dxf::Point::new(a.0, a.1, 0.0), dxf::Point::new(b.0, b.1, 0.0));
            d.add_entity(dxf::entities::Entity::new(EntityType::Line(l)));
        }
        let mut bytes = Vec::new();
        d.save(&mut bytes).unwrap();
        let e = outline_from_dxf(&bytes, Path::new("t.dxf"), &OutlineOptions::default()).unwrap_err().to_string();
        assert!(e.contains("LINE entities") && e.contains("PEDIT"), "{e}");
        let e = outline_from_dxf(b"not a dxf", Path::new("t.dxf"), &OutlineOptions::default()).unwrap_err().to_string();
        assert!(e.starts_with("t.dxf: "), "{e}");
    }
}
