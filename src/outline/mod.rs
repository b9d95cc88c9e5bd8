//! Sheet outlines read from drawings: one closed path in an SVG or DXF file, flattened to a
//! polygon in mm.
//!
//! The readers are functions of the file's contents (the CLI reads the bytes), each returning
//! an [`Outline`] or an [`OutlineError`] that names the file, what is wrong and the fix.
//!
//! **Units.** A drawing's coordinates become mm only by a unit the file states: an SVG's root
//! `width`/`height` in an absolute unit (mm, cm, in, pt, pc, Q) with its `viewBox`, a DXF's
//! `$INSUNITS`. A file without one is refused unless the reader is told to take its units as mm
//! ([`OutlineOptions::assume_mm`], which a scene sets only explicitly).
//!
//! **Frame.** fspa's axes are y up. DXF coordinates are taken as they are; an SVG's (y down) are
//! mirrored about its page: `x = (x_svg - vb_x) s`, `y = (vb_y + vb_h - y_svg) s`, the page's
//! bottom-left corner at the origin.
//!
//! **Curves.** SVG lines, quadratic and cubic Béziers and elliptical arcs (kurbo's path parser
//! turns arcs into cubics) and DXF bulge arcs are flattened so that no point of the curve is
//! farther than [`OutlineOptions::tolerance_mm`] from the polygon.
//!
//! **What a valid outline is** (checked by [`check_ring`]): exactly one path, closed (an
//! explicit close or its ends within the tolerance), at least three distinct vertices, a
//! positive area and no edge crossing or touching another except its neighbours at their shared
//! vertex. The ring is returned counter-clockwise (the geometry module's convention) with no
//! repeated vertex.

pub mod axis;
mod dxf_file;
pub mod shape;
mod svg_file;

pub use axis::{ActuatorAxis, AxisSpec, actuator_axis};
pub use dxf_file::outline_from_dxf;
pub use shape::{Assembly, RectSheet, ShapeSpec, SheetShape, ValveShape, ValveSpec, sheet_shape};
pub use svg_file::outline_from_svg;

use std::path::{Path, PathBuf};

use kurbo::Point;

pub use crate::geom::distance_to_ring;
use crate::geom::{Polygon, Ring, perimeter, signed_area};

/// How to read an outline file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutlineOptions {
    /// Largest distance between a curve and its flattened polygon, mm (> 0).
    pub tolerance_mm: f64,
    /// Take a file that states no unit as being in mm.
    pub assume_mm: bool,
}

impl Default for OutlineOptions {
    fn default() -> Self {
        Self { tolerance_mm: 0.05, assume_mm: false }
    }
}

/// A sheet's outline: a simple polygon, counter-clockwise, in mm, y up.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    pub ring: Ring,
    /// The unit the file's coordinates were read in, as stated ("mm", "in", ... or "mm
    /// (assumed)").
    pub units: String,
}

impl Outline {
    pub fn area(&self) -> f64 {
        signed_area(&self.ring)
    }
    pub fn perimeter(&self) -> f64 {
        perimeter(&self.ring)
    }
    /// `[x0, y0, x1, y1]`.
    pub fn bounds(&self) -> [f64; 4] {
        self.ring.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, p| {
            [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)]
        })
    }
}

/// An outline file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum OutlineError {
    #[error("{}: {what} ({fix})", path.display())]
    Invalid { path: PathBuf, what: String, fix: String },
}

/// The outline in a file's bytes, read by its extension (`.svg` or `.dxf`, any case).
pub fn outline_from_file(bytes: &[u8], path: &Path, opts: &OutlineOptions) -> Result<Outline, OutlineError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "svg" => {
            let text =
                std::str::from_utf8(bytes).map_err(|_| invalid(path, "is not UTF-8 text", "save the SVG as UTF-8"))?;
            outline_from_svg(text, path, opts)
        }
        "dxf" => outline_from_dxf(bytes, path, opts),
        _ => Err(invalid(path, "is neither an .svg nor a .dxf file", "give the outline as SVG or DXF")),
    }
}

/// The scale and unit name of a drawing that states no unit: mm when the reader was told so,
/// else the refusal, `what` saying what is missing and `how` how to state it in the drawing.
pub(crate) fn unstated_units(
    path: &Path,
    opts: &OutlineOptions,
    what: &str,
    how: &str,
) -> Result<(f64, String), OutlineError> {
    if opts.assume_mm {
        return Ok((1.0, "mm (assumed)".to_string()));
    }
    Err(invalid(
        path,
        format!("states no units: {what}"),
        format!(
            "{how}, or, if its numbers are mm, say so (scene: sheet.outline_units = \"mm\"; fspa inspect: --assume-mm)"
        ),
    ))
}

pub(crate) fn invalid(path: &Path, what: impl Into<String>, fix: impl Into<String>) -> OutlineError {
    OutlineError::Invalid { path: path.to_path_buf(), what: what.into(), fix: fix.into() }
}

/// One path as read from a file, before the checks: its vertices and whether the file closed it.
pub(crate) struct RawPath {
    pub points: Vec<Point>,
    pub closed: bool,
}

/// The one path of a file made into a valid outline ring (see the module documentation).
pub(crate) fn single_outline(
    paths: Vec<RawPath>,
    path: &Path,
    units: String,
    opts: &OutlineOptions,
) -> Result<Outline, OutlineError> {
    let join_fix = "keep one closed path: join the pieces into one (Inkscape: Path > Combine then Join nodes; a CAD program's join or PEDIT command) and delete the others";
    let mut paths: Vec<RawPath> = paths.into_iter().filter(|p| p.points.len() > 1).collect();
    match paths.len() {
        0 => {
            return Err(invalid(
                path,
                "holds no path",
                "draw the outline as one closed path (SVG <path>, <polygon> or <rect>; DXF LWPOLYLINE or POLYLINE)",
            ));
        }
        1 => {}
        n => return Err(invalid(path, format!("holds {n} paths; an outline is one"), join_fix)),
    }
    let RawPath { mut points, closed } = paths.remove(0);
    let tol = opts.tolerance_mm;
    let (first, last) = (points[0], points[points.len() - 1]);
    if !closed && first.distance(last) > tol {
        return Err(invalid(
            path,
            format!(
                "its path is open: it starts at ({:.3}, {:.3}) mm and ends at ({:.3}, {:.3}) mm",
                first.x, first.y, last.x, last.y
            ),
            "close the path (SVG: end it with Z; DXF: set the polyline's closed flag)",
        ));
    }
    if first.distance(last) <= tol && points.len() > 1 {
        points.pop();
    }
    let ring = check_ring(points, path, tol)?;
    Ok(Outline { ring, units })
}

/// The texture zone of a sheet of this outline: the outline offset inwards by the seal band
/// (round joins, Clipper2), which must be one piece, with every vertex of the outline within
/// twice the band of it. A part of the sheet narrower than twice the band has no room for
/// texture and its two seals overlap; the check refuses such a part when it is longer than
/// about the band, and corners sharper than 60 degrees (whose tip is farther than 2 band from
/// the zone).
pub fn texture_zone(outline: &Outline, band_mm: f64, path: &Path) -> Result<Polygon, OutlineError> {
    let sheet = Polygon { outer: outline.ring.clone(), holes: Vec::new() };
    let chord = (0.01 * band_mm).clamp(1e-3, 0.05);
    let mut parts = crate::offset::offset(&[sheet], -band_mm, chord);
    let fix = format!("widen the outline there to more than {:.1} mm, or narrow sheet.seal_band_mm", 2.0 * band_mm);
    let zone = match (parts.pop(), parts.len()) {
        (Some(zone), 0) => zone,
        (None, _) => {
            return Err(invalid(
                path,
                format!("is nowhere wider than twice the seal band ({:.1} mm)", 2.0 * band_mm),
                fix,
            ));
        }
        (Some(_), n) => {
            return Err(invalid(
                path,
                format!(
                    "splits into {} parts inside the seal band: it is narrower than {:.1} mm between them",
                    n + 1,
                    2.0 * band_mm
                ),
                fix,
            ));
        }
    };
    if let Some((p, d)) = outline
        .ring
        .iter()
        .map(|&p| (p, distance_to_ring(p, &zone.outer)))
        .filter(|&(p, _)| !crate::geom::point_in_ring(p, &zone.outer))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        && d > (2.0 * band_mm * (1.0 + 1e-6)).max(0.01)
    {
        return Err(invalid(
            path,
            format!(
                "is narrower than twice the seal band ({:.1} mm) near ({:.2}, {:.2}) mm: that point is {:.1} mm from the texture zone",
                2.0 * band_mm,
                p.x,
                p.y,
                d
            ),
            fix,
        ));
    }
    Ok(zone)
}

/// The outline's `[x0, y0, x1, y1]` when it is a rectangle with edges along x and y (vertices
/// within `tol` of a straight edge between its neighbours do not count as corners).
pub fn axis_rectangle(outline: &Outline, tol: f64) -> Option<[f64; 4]> {
    let r = &outline.ring;
    let n = r.len();
    let corners: Vec<Point> = (0..n)
        .filter(|&i| {
            let (a, p, b) = (r[(i + n - 1) % n], r[i], r[(i + 1) % n]);
            distance_to_ring(p, &[a, b]) > tol
        })
        .map(|i| r[i])
        .collect();
    if corners.len() != 4 {
        return None;
    }
    let along_axes = (0..4).all(|i| {
        let (a, b) = (corners[i], corners[(i + 1) % 4]);
        (a.x - b.x).abs() <= tol || (a.y - b.y).abs() <= tol
    });
    along_axes.then(|| outline.bounds())
}

/// Removes repeated vertices (closer than `tol` / 100), checks the ring is simple and has an
/// area, and orients it counter-clockwise.
pub fn check_ring(points: Vec<Point>, path: &Path, tol: f64) -> Result<Ring, OutlineError> {
    let eps = (tol * 1e-2).max(1e-9);
    let mut ring: Ring = Vec::with_capacity(points.len());
    for p in points {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(invalid(path, "has a coordinate that is not a finite number", "fix the drawing's coordinates"));
        }
        if ring.last().is_none_or(|q: &Point| q.distance(p) > eps) {
            ring.push(p);
        }
    }
    while ring.len() > 1 && ring[0].distance(ring[ring.len() - 1]) <= eps {
        ring.pop();
    }
    if ring.len() < 3 {
        return Err(invalid(
            path,
            "its path has fewer than three distinct points",
            "draw the outline as a closed area",
        ));
    }
    if let Some(at) = self_intersection(&ring) {
        return Err(invalid(
            path,
            format!("its path crosses itself near ({:.3}, {:.3}) mm", at.x, at.y),
            "redraw the outline so that it does not cross or touch itself",
        ));
    }
    let area = signed_area(&ring);
    let scale = perimeter(&ring);
    if area.abs() <= 1e-9 * scale * scale {
        return Err(invalid(path, "its path encloses no area", "draw the outline as a closed area"));
    }
    if area < 0.0 {
        ring.reverse();
    }
    Ok(ring)
}

/// The first point where two non-adjacent edges of the ring meet or touch, if any (edges swept
/// in order of their smallest x).
pub fn self_intersection(ring: &[Point]) -> Option<Point> {
    let n = ring.len();
    let edge = |i: usize| (ring[i], ring[(i + 1) % n]);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        let (pa, qa) = edge(a);
        let (pb, qb) = edge(b);
        pa.x.min(qa.x).total_cmp(&pb.x.min(qb.x)).then(a.cmp(&b))
    });
    let mut active: Vec<usize> = Vec::new();
    for &i in &order {
        let (p, q) = edge(i);
        let x0 = p.x.min(q.x);
        active.retain(|&j| {
            let (a, b) = edge(j);
            a.x.max(b.x) >= x0
        });
        for &j in &active {
            let adjacent = (i + 1) % n == j || (j + 1) % n == i;
            let (a, b) = edge(j);
            if adjacent {
                // neighbours share one vertex; they meet elsewhere only when they overlap
                // (folding back along each other)
                if n > 3 && collinear_overlap(p, q, a, b) {
                    return Some(if (i + 1) % n == j { q } else { p });
                }
                continue;
            }
            if let Some(x) = segments_meet(p, q, a, b) {
                return Some(x);
            }
        }
        active.push(i);
    }
    None
}

fn cross(o: Point, a: Point, b: Point) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

fn on_segment(p: Point, a: Point, b: Point) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Where segments pq and ab meet (a touching end included), if they do.
fn segments_meet(p: Point, q: Point, a: Point, b: Point) -> Option<Point> {
    let d1 = cross(a, b, p);
    let d2 = cross(a, b, q);
    let d3 = cross(p, q, a);
    let d4 = cross(p, q, b);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        let t = d1 / (d1 - d2);
        return Some(Point::new(p.x + t * (q.x - p.x), p.y + t * (q.y - p.y)));
    }
    for (c, x, s0, s1) in [(d1, p, a, b), (d2, q, a, b), (d3, a, p, q), (d4, b, p, q)] {
        if c == 0.0 && on_segment(x, s0, s1) {
            return Some(x);
        }
    }
    None
}

/// Whether two edges that share a vertex run back along each other.
fn collinear_overlap(p: Point, q: Point, a: Point, b: Point) -> bool {
    let len = (q - p).hypot() * (b - a).hypot();
    let collinear = cross(p, q, a).abs() <= 1e-12 * len && cross(p, q, b).abs() <= 1e-12 * len;
    collinear && (q - p).dot(b - a) < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[(f64, f64)]) -> Vec<Point> {
        v.iter().map(|&(x, y)| Point::new(x, y)).collect()
    }

    #[test]
    fn a_clockwise_square_is_returned_counter_clockwise() {
        let r =
            check_ring(pts(&[(0.0, 0.0), (0.0, 10.0), (10.0, 10.0), (10.0, 0.0)]), Path::new("a.svg"), 0.05).unwrap();
        assert!((signed_area(&r) - 100.0).abs() < 1e-12);
    }

    #[test]
    fn a_figure_eight_is_refused_where_it_crosses() {
        let e = check_ring(pts(&[(0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)]), Path::new("a.svg"), 0.05)
            .unwrap_err()
            .to_string();
        assert!(e.contains("crosses itself near (5.000, 5.000) mm"), "{e}");
        assert!(e.starts_with("a.svg: "), "{e}");
    }

    #[test]
    fn a_ring_touching_itself_at_a_vertex_is_refused() {
        // a bow tie whose two loops share the vertex (5, 5)
        let r = pts(&[(0.0, 0.0), (5.0, 5.0), (10.0, 0.0), (10.0, 10.0), (5.0, 5.0), (0.0, 10.0)]);
        assert!(self_intersection(&r).is_some());
    }

    #[test]
    fn a_spike_folding_back_on_its_edge_is_refused() {
        let r = pts(&[(0.0, 0.0), (10.0, 0.0), (10.0, 5.0), (15.0, 5.0), (12.0, 5.0), (10.0, 10.0), (0.0, 10.0)]);
        assert!(self_intersection(&r).is_some());
    }

    #[test]
    fn many_vertex_simple_rings_pass() {
        // a 2000-gon and a comb with 200 teeth
        let circle: Vec<Point> = (0..2000)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 2000.0;
                Point::new(50.0 * a.cos(), 50.0 * a.sin())
            })
            .collect();
        assert!(self_intersection(&circle).is_none());
        let mut comb = vec![Point::new(0.0, 0.0)];
        for k in 0..200 {
            let x = k as f64 * 2.0;
            comb.extend([
                Point::new(x + 0.5, 0.0),
                Point::new(x + 0.5, 10.0),
                Point::new(x + 1.5, 10.0),
                Point::new(x + 1.5, 0.0),
            ]);
        }
        comb.extend([Point::new(400.0, 0.0), Point::new(400.0, -5.0), Point::new(0.0, -5.0)]);
        assert!(self_intersection(&comb).is_none());
        // and the comb with one tooth bent over its neighbour
        comb[10] = Point::new(comb[10].x + 3.0, comb[10].y);
        assert!(self_intersection(&comb).is_some());
    }

    #[test]
    fn the_texture_zone_is_the_outline_inside_the_seal_band() {
        let p = Path::new("o.svg");
        let rect = Outline { ring: pts(&[(0.0, 0.0), (300.0, 0.0), (300.0, 40.0), (0.0, 40.0)]), units: "mm".into() };
        let z = texture_zone(&rect, 6.0, p).unwrap();
        assert!((signed_area(&z.outer) - 288.0 * 28.0).abs() < 1e-3, "{}", signed_area(&z.outer));
        // no band: the zone is the outline itself
        let z = texture_zone(&rect, 0.0, p).unwrap();
        assert!((signed_area(&z.outer) - 300.0 * 40.0).abs() < 1e-3);
        // a dumbbell whose 10 mm neck is narrower than twice a 6 mm band splits
        let bell = Outline {
            ring: pts(&[
                (0.0, 0.0),
                (40.0, 0.0),
                (40.0, 15.0),
                (60.0, 15.0),
                (60.0, 0.0),
                (100.0, 0.0),
                (100.0, 40.0),
                (60.0, 40.0),
                (60.0, 25.0),
                (40.0, 25.0),
                (40.0, 40.0),
                (0.0, 40.0),
            ]),
            units: "mm".into(),
        };
        let e = texture_zone(&bell, 6.0, p).unwrap_err().to_string();
        assert!(e.contains("splits into 2 parts") && e.contains("12.0 mm"), "{e}");
        assert!(texture_zone(&bell, 4.0, p).is_ok());
        // a 6 mm wide, 30 mm long tab on a square vanishes inside a 4 mm band
        let tab = Outline {
            ring: pts(&[
                (0.0, 0.0),
                (40.0, 0.0),
                (40.0, 17.0),
                (70.0, 17.0),
                (70.0, 23.0),
                (40.0, 23.0),
                (40.0, 40.0),
                (0.0, 40.0),
            ]),
            units: "mm".into(),
        };
        let e = texture_zone(&tab, 4.0, p).unwrap_err().to_string();
        assert!(e.contains("near (70.00,"), "{e}");
        // a sheet thinner than the band everywhere
        let thin = Outline { ring: pts(&[(0.0, 0.0), (100.0, 0.0), (100.0, 5.0), (0.0, 5.0)]), units: "mm".into() };
        assert!(texture_zone(&thin, 4.0, p).unwrap_err().to_string().contains("nowhere wider"));
    }

    #[test]
    fn axis_aligned_rectangles_are_recognised_with_extra_vertices_on_their_edges() {
        let o = |v: &[(f64, f64)]| Outline { ring: pts(v), units: "mm".into() };
        let r = o(&[(50.0, 30.0), (110.0, 30.0), (170.0, 30.0), (170.0, 54.0), (50.0, 54.0)]);
        assert_eq!(axis_rectangle(&r, 0.05), Some([50.0, 30.0, 170.0, 54.0]));
        assert_eq!(axis_rectangle(&o(&[(0.0, 0.0), (10.0, 1.0), (10.0, 5.0), (0.0, 5.0)]), 0.05), None);
        assert_eq!(axis_rectangle(&o(&[(0.0, 0.0), (10.0, 0.0), (5.0, 5.0)]), 0.05), None);
        // rotated by 30 degrees
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let rot: Vec<(f64, f64)> = [(0.0, 0.0), (10.0, 0.0), (10.0, 5.0), (0.0, 5.0)]
            .iter()
            .map(|&(x, y)| (c * x - s * y, s * x + c * y))
            .collect();
        assert_eq!(axis_rectangle(&o(&rot), 0.05), None);
    }

    #[test]
    fn degenerate_rings_are_refused() {
        let p = Path::new("a.dxf");
        assert!(
            check_ring(pts(&[(0.0, 0.0), (1.0, 0.0)]), p, 0.05).unwrap_err().to_string().contains("fewer than three")
        );
        assert!(
            check_ring(pts(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]), p, 0.05)
                .unwrap_err()
                .to_string()
                .contains("no area")
        );
        assert!(
            check_ring(pts(&[(0.0, 0.0), (1.0, f64::NAN), (2.0, 1.0)]), p, 0.05)
                .unwrap_err()
                .to_string()
                .contains("finite")
        );
    }
}
