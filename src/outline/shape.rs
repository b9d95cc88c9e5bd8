//! The sheet as a shape: its outline, the seal band's inner edge (the chamber), the texture zone,
//! the valve and how the two faces are joined, in the sheet frame (mm, y up, seen from the top
//! face).
//!
//! Every stage that draws or masks the sheet reads a [`SheetShape`]: the pattern stage grows the
//! texture only at cells whose centre lies in [`SheetShape::zone`], the CAM stage clips the traced
//! patches to it, and the layout places the faces' outlines, seal bands, valve and fold from it.
//! A rectangle of `length_mm` x `width_mm` is the case whose zone and valve are axis rectangles
//! ([`SheetShape::rect`]); an outline drawn as such a rectangle gives the same shape.
//!
//! **Frame.** An outline sheet's frame is its drawing's (mm, y up, as [`super`] reads it): the
//! points the scene gives on the outline (`valve.at_mm`, `fold_at_mm`) and orientation files are
//! in the drawing's coordinates. (The layout places the faces wherever they lie.)
//!
//! **Valve.** The valve sits at a point on the outline: the zone is the chamber's part of a
//! rectangle reaching `length_mm` past the seal band along the inward normal of the outline's
//! edge there, and `width_mm` wide along the edge (beside a concave stretch the chamber comes
//! nearer than the band to the tangent, and the zone then takes the inlet's overlap with it too);
//! the inlet is the same width through the seal band. The straight stretch of outline it sits on
//! (on a curve, the inlet's width of the tangent) is the clamped support of the shell model.
//!
//! **Axis.** An outline sheet's measures run along the actuator's axis, from the valve to the
//! tip ([`super::axis`]); a sheet of length and width has +x.
//!
//! **Assembly.** `Fold` (the paper's): one TPU sheet carries both faces, mirror images across a
//! straight edge of the outline that the whole outline lies on one side of; that edge is folded,
//! not sealed. `TwoSheets`: top and bottom are cut separately and sealed all round.

use std::path::Path;

use kurbo::{Point, Vec2};
use serde::{Deserialize, Serialize};

use super::{Outline, OutlineError, invalid};
use crate::geom::{Polygon, RectMm, Ring, perimeter, rect_ring};

/// How the two faces are joined into a pillow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Assembly {
    /// One sheet folded along a straight edge of the outline (the fold closes that edge).
    #[default]
    Fold,
    /// Two sheets, sealed all round.
    TwoSheets,
}

impl Assembly {
    pub fn name(self) -> &'static str {
        match self {
            Assembly::Fold => "fold",
            Assembly::TwoSheets => "two-sheets",
        }
    }
}

/// The valve: a zone kept free of texture and the inlet through the seal band.
#[derive(Debug, Clone, PartialEq)]
pub struct ValveShape {
    /// The valve zone inside the chamber (counter-clockwise).
    pub zone: Ring,
    /// The inlet channel through the seal band, from the outline to the valve zone.
    pub inlet: Ring,
    /// Where the valve's axis crosses the outline.
    pub at: Point,
    /// The clamped support: the straight stretch of the outline the valve sits on, or the
    /// inlet's width across a curved outline, counter-clockwise.
    pub edge: [Point; 2],
}

/// The axis rectangles of a rectangular sheet.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RectSheet {
    pub length_mm: f64,
    pub width_mm: f64,
    /// The texture zone (the sheet inside the seal band), valve not cut out.
    pub zone: RectMm,
    pub valve: Option<RectMm>,
}

/// The sheet's geometry (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct SheetShape {
    /// The outline, counter-clockwise.
    pub outline: Ring,
    pub seal_band_mm: f64,
    /// The outline inset by the seal band.
    pub chamber: Polygon,
    /// The texture zone: the chamber without the valve zone.
    pub zone: Vec<Polygon>,
    /// The chamber's bounding box: what the texture grid covers.
    pub zone_box: RectMm,
    pub valve: Option<ValveShape>,
    pub assembly: Assembly,
    /// The fold line for [`Assembly::Fold`]: a straight edge of the outline, counter-clockwise.
    pub fold: Option<[Point; 2]>,
    /// Present for rectangles of `length_mm` x `width_mm` (at the origin).
    pub rect: Option<RectSheet>,
    /// The actuator's axis, which the shell model's measures run along, or why the outline has
    /// none ([`super::axis`]; only the shell model needs it).
    pub axis: Result<super::ActuatorAxis, String>,
}

/// Where the scene puts the valve on an outline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveSpec {
    /// A point on the outline, the drawing's coordinates, mm.
    pub at: Point,
    pub length_mm: f64,
    pub width_mm: f64,
}

/// What a scene says about an outline sheet beyond the outline itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeSpec {
    pub seal_band_mm: f64,
    pub valve: Option<ValveSpec>,
    pub assembly: Assembly,
    /// A point on the fold edge, the drawing's coordinates (None: the longest straight edge
    /// the outline lies on one side of, away from the valve).
    pub fold_at: Option<Point>,
    /// The actuator's tip (`sheet.tip_mm`, a point on the outline) and axis (`sheet.axis`).
    pub axis: super::AxisSpec,
}

/// How far a point given on the outline may lie from it, mm.
pub const ON_OUTLINE_MM: f64 = 0.5;

/// How far the outline may reach across its fold line, mm (the folded faces then overlap by
/// that much at most).
pub const FOLD_OVERLAP_MM: f64 = 0.05;

impl SheetShape {
    /// A rectangle of `length_mm` x `width_mm` with its texture zone and valve rectangles; the
    /// valve's inlet crosses the end it sits at (`at_start`). The fold is the far long edge
    /// (y = width).
    pub fn rectangle(r: RectSheet, at_start: bool, assembly: Assembly) -> Self {
        let (l, w) = (r.length_mm, r.width_mm);
        let outline = rect_ring(kurbo::Rect::new(0.0, 0.0, l, w));
        let z = r.zone;
        let chamber = crate::offset::rect(z.x0, z.y0, z.x1, z.y1);
        let zone = match r.valve {
            Some(v) => crate::offset::difference(
                std::slice::from_ref(&chamber),
                &[crate::offset::rect(v.x0, v.y0, v.x1, v.y1)],
            ),
            None => vec![chamber.clone()],
        };
        let valve = r.valve.map(|v| {
            let (ix0, ix1, x) = if at_start { (0.0, z.x0, 0.0) } else { (z.x1, l, l) };
            let edge = if at_start {
                [Point::new(0.0, w), Point::new(0.0, 0.0)]
            } else {
                [Point::new(l, 0.0), Point::new(l, w)]
            };
            ValveShape {
                zone: rect_ring(kurbo::Rect::new(v.x0, v.y0, v.x1, v.y1)),
                inlet: rect_ring(kurbo::Rect::new(ix0, v.y0, ix1, v.y1)),
                at: Point::new(x, 0.5 * (v.y0 + v.y1)),
                edge,
            }
        });
        let fold = (assembly == Assembly::Fold).then_some([Point::new(l, w), Point::new(0.0, w)]);
        let axis = Ok(super::ActuatorAxis {
            start: Point::new(0.0, 0.5 * w),
            tip: Point::new(l, 0.5 * w),
            dir: Vec2::new(1.0, 0.0),
        });
        SheetShape {
            outline,
            seal_band_mm: z.x0,
            chamber,
            zone,
            zone_box: z,
            valve,
            assembly,
            fold,
            rect: Some(r),
            axis,
        }
    }

    /// Whether the sheet point (x, y) is in the texture zone (inside the chamber, outside the
    /// valve zone).
    pub fn in_zone(&self, x: f64, y: f64) -> bool {
        match &self.rect {
            Some(r) => r.zone.contains(x, y) && !r.valve.is_some_and(|v| v.contains(x, y)),
            None => {
                let p = Point::new(x, y);
                self.zone.iter().any(|z| z.contains(p))
            }
        }
    }

    /// The sheet's bounding box (its length along x and width along y are its size).
    pub fn bounds(&self) -> kurbo::Rect {
        crate::geom::bounds(&self.outline).unwrap_or(kurbo::Rect::ZERO)
    }

    /// The pieces of outline to seal: the whole outline for two sheets, all but the fold edge
    /// for a fold, split at corners sharper than 20 degrees; each with its length and whether
    /// it is straight (a sealing bar) or curved (a contour die or hand sealer).
    pub fn seams(&self) -> Vec<Seam> {
        let r = &self.outline;
        let n = r.len();
        // start the walk at the fold's end (or at a corner) so no seam wraps round the start
        let start = match self.fold {
            Some([_, b]) => (0..n).find(|&i| r[i] == b).unwrap_or(0),
            None => (0..n).max_by(|&a, &b| turn(r, a).abs().total_cmp(&turn(r, b).abs())).unwrap_or(0),
        };
        let mut seams = Vec::new();
        let mut cur: Vec<Point> = vec![r[start]];
        for k in 1..=n {
            let i = (start + k) % n;
            let prev = r[(start + k - 1) % n];
            if let Some([a, b]) = self.fold
                && prev == a
                && r[i] == b
            {
                // the fold edge: not sealed
                if cur.len() > 1 {
                    seams.push(Seam::of(&cur, self.valve.as_ref()));
                }
                cur = vec![r[i]];
                continue;
            }
            cur.push(r[i]);
            if turn(r, i).abs() > 20f64.to_radians() || k == n {
                if cur.len() > 1 {
                    seams.push(Seam::of(&cur, self.valve.as_ref()));
                }
                cur = vec![r[i]];
            }
        }
        seams
    }
}

/// One piece of seal along the outline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Seam {
    pub length_mm: f64,
    pub straight: bool,
    /// The valve's inlet crosses it.
    pub valve: bool,
}

impl Seam {
    fn of(points: &[Point], valve: Option<&ValveShape>) -> Self {
        let length_mm = points.windows(2).map(|w| w[0].distance(w[1])).sum();
        let straight = points.len() == 2
            || points.iter().all(|p| distance_to_segment(*p, points[0], points[points.len() - 1]) < 1e-6);
        let valve = valve.is_some_and(|v| points.windows(2).any(|w| distance_to_segment(v.at, w[0], w[1]) < 1e-6));
        Seam { length_mm, straight, valve }
    }
}

/// The turn at vertex `i` of a ring, radians (positive to the left).
fn turn(r: &[Point], i: usize) -> f64 {
    let n = r.len();
    let (a, p, b) = (r[(i + n - 1) % n], r[i], r[(i + 1) % n]);
    let (u, v) = (p - a, b - p);
    u.cross(v).atan2(u.dot(v))
}

fn distance_to_segment(p: Point, a: Point, b: Point) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.hypot2().max(1e-300)).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}

/// The maximal straight stretches of a ring (consecutive edges turning by less than 0.05
/// degrees), as (first vertex, last vertex) indices, counter-clockwise.
fn straight_runs(r: &[Point]) -> Vec<(usize, usize)> {
    let n = r.len();
    let straight = |i: usize| turn(r, i).abs() < 0.05f64.to_radians();
    let Some(first) = (0..n).find(|&i| !straight(i)) else {
        return Vec::new();
    };
    let mut runs = Vec::new();
    let mut s = first;
    for k in 1..=n {
        let i = (first + k) % n;
        if !straight(i) {
            runs.push((s, i));
            s = i;
        }
    }
    runs
}

/// Builds the shape of an outline sheet (see the module documentation); `path` names the
/// outline file in errors.
pub fn sheet_shape(outline: &Outline, spec: &ShapeSpec, path: &Path) -> Result<SheetShape, OutlineError> {
    let ring = &outline.ring;
    let chamber = super::texture_zone(outline, spec.seal_band_mm, path)?;
    let sb = spec.seal_band_mm;
    let runs = straight_runs(ring);
    let n = ring.len();
    // the run of the outline a point lies on: (run, foot point, distance)
    let locate = |p: Point| -> (Option<(usize, usize)>, usize, Point, f64) {
        let (mut best, mut foot, mut d) = (0usize, p, f64::INFINITY);
        for i in 0..n {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            let ab = b - a;
            let t = ((p - a).dot(ab) / ab.hypot2().max(1e-300)).clamp(0.0, 1.0);
            let q = a + ab * t;
            if p.distance(q) < d {
                (best, foot, d) = (i, q, p.distance(q));
            }
        }
        let within = |&&(s, e): &&(usize, usize)| {
            let len = (e + n - s) % n;
            (best + n - s) % n < len.max(1)
        };
        (runs.iter().find(within).copied(), best, foot, d)
    };
    let fmt = |p: Point| format!("({:.2}, {:.2})", p.x, p.y);
    let valve = match spec.valve {
        None => None,
        Some(v) => {
            let at = v.at;
            let (run, seg, foot, d) = locate(at);
            if d > ON_OUTLINE_MM {
                return Err(invalid(
                    path,
                    format!(
                        "does not pass through the valve point sheet.valve.at_mm = {} (it is {d:.2} mm away)",
                        fmt(at)
                    ),
                    format!("put sheet.valve.at_mm on the outline (within {ON_OUTLINE_MM} mm), e.g. {}", fmt(foot)),
                ));
            }
            let (a, b) = (ring[seg], ring[(seg + 1) % n]);
            // the edge's direction, or at a vertex the mean of its two edges'
            let t = if foot.distance(a) < 1e-9 || foot.distance(b) < 1e-9 {
                let k = if foot.distance(a) < 1e-9 { seg } else { (seg + 1) % n };
                let (p, q) = (ring[(k + n - 1) % n], ring[(k + 1) % n]);
                ((ring[k] - p).normalize() + (q - ring[k]).normalize()).normalize()
            } else {
                (b - a).normalize()
            };
            let nrm = Vec2::new(-t.y, t.x);
            let half = 0.5 * v.width_mm;
            let rect = |d0: f64, d1: f64| -> Ring {
                vec![
                    foot + nrm * d0 - t * half,
                    foot + nrm * d0 + t * half,
                    foot + nrm * d1 + t * half,
                    foot + nrm * d1 - t * half,
                ]
            };
            // from the tangent line, not the band's depth: beside a concave stretch (a valley)
            // the chamber comes nearer than the band's width to it, and the zone then covers
            // the inlet's overlap with the chamber too
            let cut = crate::offset::intersect(
                std::slice::from_ref(&chamber),
                &[Polygon { outer: rect(0.0, sb + v.length_mm), holes: Vec::new() }],
            );
            let Some(zone) = cut.into_iter().max_by(|p, q| p.area().total_cmp(&q.area())) else {
                return Err(invalid(
                    path,
                    format!("has no room for the valve at {} inside the seal band", fmt(at)),
                    "move sheet.valve.at_mm to a wider part of the outline",
                ));
            };
            // clamped: the straight stretch of outline the valve sits on, or on a curve the
            // inlet's width of it
            let edge = match run {
                Some((s, e)) if !(e + n - s).is_multiple_of(n) && ring[s].distance(ring[e]) >= v.width_mm => {
                    [ring[s], ring[e]]
                }
                _ => [foot - t * half, foot + t * half],
            };
            // the inlet through the seal band, inside the outline (a curved one recedes from
            // the tangent at its ends)
            let sheet = Polygon { outer: ring.clone(), holes: Vec::new() };
            let inlet = crate::offset::intersect(&[sheet], &[Polygon { outer: rect(-1.0, sb), holes: Vec::new() }])
                .into_iter()
                .max_by(|p, q| p.area().total_cmp(&q.area()))
                .map_or_else(|| rect(0.0, sb), |p| p.outer);
            Some(ValveShape { zone: zone.outer, inlet, at: foot, edge })
        }
    };
    let fold = match spec.assembly {
        Assembly::TwoSheets => None,
        Assembly::Fold => {
            // the outline must lie on the inner side of the fold line (a supporting line), up to
            // FOLD_OVERLAP_MM (a side meeting a rounded tip at an angle dips that little)
            let supporting = |s: usize, e: usize| {
                let (a, b) = (ring[s], ring[e]);
                let t = (b - a).normalize();
                ring.iter().all(|p| t.cross(*p - a) > -FOLD_OVERLAP_MM)
            };
            let holds_valve = |s: usize, e: usize| {
                valve.as_ref().is_some_and(|v| {
                    let len = (e + n - s) % n;
                    (0..len).any(|k| distance_to_segment(v.at, ring[(s + k) % n], ring[(s + k + 1) % n]) < 1e-6)
                })
            };
            let length = |s: usize, e: usize| ring[s].distance(ring[e]);
            let chosen = match spec.fold_at {
                Some(p) => {
                    let (run, _, foot, d) = locate(p);
                    let Some((s, e)) = run.filter(|_| d <= ON_OUTLINE_MM) else {
                        return Err(invalid(
                            path,
                            format!("has no straight edge through sheet.fold_at_mm = {} ({d:.2} mm away)", fmt(p)),
                            format!("put sheet.fold_at_mm on a straight edge of the outline, e.g. {}", fmt(foot)),
                        ));
                    };
                    if !supporting(s, e) {
                        return Err(invalid(
                            path,
                            format!(
                                "lies on both sides of the fold edge from {} to {}: the folded face would overlap itself",
                                fmt(ring[s]),
                                fmt(ring[e])
                            ),
                            "fold along an edge the whole outline lies on one side of, or use sheet.assembly = \"two-sheets\"",
                        ));
                    }
                    if holds_valve(s, e) {
                        return Err(invalid(
                            path,
                            "has the valve on the fold edge, which is folded, not sealed".to_string(),
                            "move sheet.valve.at_mm or sheet.fold_at_mm to another edge",
                        ));
                    }
                    (s, e)
                }
                None => {
                    let best = runs
                        .iter()
                        .copied()
                        .filter(|&(s, e)| supporting(s, e) && !holds_valve(s, e) && length(s, e) >= 4.0 * sb)
                        .max_by(|a, b| length(a.0, a.1).total_cmp(&length(b.0, b.1)));
                    let Some(best) = best else {
                        return Err(invalid(
                            path,
                            "has no straight edge to fold along (one the whole outline lies on one side of, away from the valve, at least 4 seal bands long)".to_string(),
                            "use sheet.assembly = \"two-sheets\", or draw a straight edge",
                        ));
                    };
                    best
                }
            };
            Some([ring[chosen.0], ring[chosen.1]])
        }
    };
    let zone = match &valve {
        Some(v) => crate::offset::difference(
            std::slice::from_ref(&chamber),
            &[Polygon { outer: v.zone.clone(), holes: Vec::new() }],
        ),
        None => vec![chamber.clone()],
    };
    let b = chamber.bbox();
    let mut axis_spec = spec.axis;
    if let Some(t) = axis_spec.tip {
        let (_, _, foot, d) = locate(t);
        if d > ON_OUTLINE_MM {
            return Err(invalid(
                path,
                format!("does not pass through the tip sheet.tip_mm = {} (it is {d:.2} mm away)", fmt(t)),
                format!("put sheet.tip_mm on the outline (within {ON_OUTLINE_MM} mm), e.g. {}", fmt(foot)),
            ));
        }
        axis_spec.tip = Some(foot);
    }
    let axis = super::actuator_axis(ring, &chamber, sb, valve.as_ref().map(|v| v.at), &axis_spec);
    Ok(SheetShape {
        outline: ring.clone(),
        seal_band_mm: sb,
        chamber,
        zone,
        zone_box: RectMm { x0: b.x0, y0: b.y0, x1: b.x1, y1: b.y1 },
        valve,
        assembly: spec.assembly,
        fold,
        rect: None,
        axis,
    })
}

impl SheetShape {
    /// The outline's length, mm.
    pub fn perimeter(&self) -> f64 {
        perimeter(&self.outline)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn finger() -> Outline {
        // 200 mm long, 40 mm at x = 0 tapering to 20 mm, a half-circle tip of radius 10
        let mut ring = vec![Point::new(0.0, 0.0), Point::new(190.0, 10.0)];
        for k in 1..32 {
            let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * k as f64 / 32.0;
            ring.push(Point::new(190.0 + 10.0 * a.cos(), 20.0 + 10.0 * a.sin()));
        }
        ring.push(Point::new(190.0, 30.0));
        ring.push(Point::new(0.0, 40.0));
        let ring: Ring = ring.into_iter().map(|p| Point::new(p.x + 10.0, p.y + 5.0)).collect();
        Outline { ring, units: "mm".into() }
    }

    fn spec() -> ShapeSpec {
        ShapeSpec {
            seal_band_mm: 4.0,
            valve: Some(ValveSpec { at: Point::new(10.0, 25.0), length_mm: 12.0, width_mm: 10.0 }),
            assembly: Assembly::Fold,
            fold_at: None,
            axis: Default::default(),
        }
    }

    #[test]
    fn the_finger_keeps_its_drawing_frame_with_its_valve_and_fold() {
        let s = sheet_shape(&finger(), &spec(), Path::new("finger.dxf")).unwrap();
        let b = s.bounds();
        assert!((b.x0 - 10.0).abs() < 1e-9 && (b.width() - 200.0).abs() < 1e-9 && (b.height() - 40.0).abs() < 1e-9);
        let v = s.valve.as_ref().unwrap();
        assert!(v.at.distance(Point::new(10.0, 25.0)) < 1e-9);
        // the valve zone: x from 14 to 26, y 20..30 (the end edge is x = 10)
        let b = crate::geom::bounds(&v.zone).unwrap();
        assert!((b.x0 - 14.0).abs() < 1e-3 && (b.x1 - 26.0).abs() < 1e-3 && (b.y0 - 20.0).abs() < 1e-3, "{b:?}");
        assert_eq!(v.edge, [Point::new(10.0, 45.0), Point::new(10.0, 5.0)]);
        // the fold: one of the two slanted long edges (each 190.26 mm)
        let [a, b] = s.fold.unwrap();
        assert!((a.distance(b) - (190f64.hypot(10.0))).abs() < 1e-9);
        assert!(!s.in_zone(20.0, 25.0) && s.in_zone(40.0, 25.0) && !s.in_zone(40.0, 6.0));
        // the seams: two straight (the valve end and the other long edge), the tip curved
        let seams = s.seams();
        let total: f64 = seams.iter().map(|m| m.length_mm).sum();
        assert!((total + a.distance(b) - s.perimeter()).abs() < 1e-9);
        assert!(seams.iter().any(|m| m.valve && m.straight && (m.length_mm - 40.0).abs() < 1e-9), "{seams:?}");
        assert!(seams.iter().any(|m| !m.straight));
    }

    #[test]
    fn bad_valve_and_fold_points_are_refused_with_the_point() {
        let mut sp = spec();
        sp.valve = Some(ValveSpec { at: Point::new(15.0, 25.0), ..sp.valve.unwrap() });
        let e = sheet_shape(&finger(), &sp, Path::new("f.dxf")).unwrap_err().to_string();
        assert!(e.contains("valve point") && e.contains("(15.00, 25.00)") && e.contains("(10.00, 25.00)"), "{e}");
        let mut sp = spec();
        sp.fold_at = Some(Point::new(10.0, 25.0));
        let e = sheet_shape(&finger(), &sp, Path::new("f.dxf")).unwrap_err().to_string();
        assert!(e.contains("valve on the fold edge"), "{e}");
        sp.fold_at = Some(Point::new(110.0, 25.0));
        let e = sheet_shape(&finger(), &sp, Path::new("f.dxf")).unwrap_err().to_string();
        assert!(e.contains("no straight edge through"), "{e}");
    }

    #[test]
    fn a_concave_outline_folds_only_along_a_supporting_edge() {
        // an L: 100 x 20 foot and a 20 x 60 leg
        let ring = vec![
            Point::new(0.0, 0.0),
            Point::new(100.0, 0.0),
            Point::new(100.0, 20.0),
            Point::new(20.0, 20.0),
            Point::new(20.0, 80.0),
            Point::new(0.0, 80.0),
        ];
        let o = Outline { ring, units: "mm".into() };
        let sp = ShapeSpec {
            seal_band_mm: 3.0,
            valve: None,
            assembly: Assembly::Fold,
            fold_at: Some(Point::new(60.0, 20.0)),
            axis: Default::default(),
        };
        let e = sheet_shape(&o, &sp, Path::new("l.svg")).unwrap_err().to_string();
        assert!(e.contains("both sides of the fold edge"), "{e}");
        let found = sheet_shape(&o, &ShapeSpec { fold_at: None, ..sp }, Path::new("l.svg")).unwrap();
        // the longest supporting edge is the foot's bottom (100 mm)
        assert_eq!(found.fold.unwrap(), [Point::new(0.0, 0.0), Point::new(100.0, 0.0)]);
        let two = sheet_shape(&o, &ShapeSpec { assembly: Assembly::TwoSheets, ..sp }, Path::new("l.svg")).unwrap();
        assert!(two.fold.is_none());
        let total: f64 = two.seams().iter().map(|m| m.length_mm).sum();
        assert!((total - 360.0).abs() < 1e-9 && two.seams().len() == 6);
    }

    #[test]
    fn a_valve_on_a_curve_keeps_its_inlet_inside_and_clamps_its_width() {
        let ring: Ring = (0..96)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 96.0;
                Point::new(30.0 * a.cos(), 30.0 * a.sin())
            })
            .collect();
        let o = Outline { ring: ring.clone(), units: "mm".into() };
        let sp = ShapeSpec {
            seal_band_mm: 3.0,
            valve: Some(ValveSpec { at: Point::new(30.0, 0.0), length_mm: 8.0, width_mm: 6.0 }),
            assembly: Assembly::TwoSheets,
            fold_at: None,
            axis: Default::default(),
        };
        let s = sheet_shape(&o, &sp, Path::new("c.svg")).unwrap();
        let v = s.valve.unwrap();
        let inside =
            |p: &Point| crate::geom::point_in_ring(*p, &ring) || super::super::distance_to_ring(*p, &ring) < 1e-3;
        assert!(v.inlet.iter().all(inside), "{:?}", v.inlet);
        // at a vertex the normal is the mean of its edges': the zone is symmetric about y = 0
        let b = crate::geom::bounds(&v.zone).unwrap();
        assert!((b.y0 + b.y1).abs() < 1e-3 && (b.x1 - (30.0 - 3.0)).abs() < 0.1 && (b.x0 - 19.0).abs() < 1e-3, "{b:?}");
        // no straight stretch: the clamp is the inlet's width
        assert!((v.edge[0].distance(v.edge[1]) - 6.0).abs() < 1e-9);
    }
}
