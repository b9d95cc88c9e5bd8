//! The actuator's axis on an outline sheet: the straight line from its start to its tip that the
//! shell model's measures run along.
//!
//! Bend is the turn of the centreline about the direction across the axis (in the sheet's
//! plane), twist the turn of the tip's seam about the axis, shortening the change of the distance
//! from the start's seam to the tip's ([`crate::fem::measures`]). On a sheet of length and width
//! the axis is +x from the middle of the start end to the middle of the far end.
//!
//! On an outline:
//! * the **start** is the valve's point on the outline (the clamped end); without a valve, where
//!   the line through the outline's centroid along the axis first meets the outline;
//! * the **direction** is `sheet.axis` as given, or toward `sheet.tip_mm` from the start, or
//!   else the outline's principal axis of inertia (the direction it is longest in), turned to
//!   point from the start toward the centroid; snapped to x or y within 1e-9 rad, so an outline
//!   symmetric about a line along x gets exactly +x. An outline about as long every way (a
//!   circle, a three-lobed one: principal moments within 2 %) has no principal axis, and the
//!   scene must name the tip or the axis;
//! * the **tip** is `sheet.tip_mm` (a point on the outline), or the outline's vertex farthest
//!   along the axis (of those, the nearest to the axis line).
//!
//! The axis must run inside the chamber from the seal band at the start to the one at the tip:
//! the centreline's stations lie on it.

use kurbo::{Point, Vec2};

use crate::geom::{Polygon, Ring, point_in_ring};

/// The actuator's axis (see the module documentation), the drawing's coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorAxis {
    pub start: Point,
    pub tip: Point,
    /// Unit direction from the start toward the tip.
    pub dir: Vec2,
}

/// What the scene says of the axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisSpec {
    /// `sheet.tip_mm`, already on the outline.
    pub tip: Option<Point>,
    /// `sheet.axis`, any length.
    pub dir: Option<Vec2>,
}

/// How close to isotropic (the spread of the principal moments over their sum) an outline may
/// be and still have a principal axis.
pub const ISOTROPIC_SHARE: f64 = 0.02;

/// The area moments of a ring about its centroid: (centroid, [Sxx, Syy, Sxy]).
pub fn area_moments(ring: &[Point]) -> (Point, [f64; 3]) {
    let n = ring.len();
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (p, q) = (ring[i], ring[(i + 1) % n]);
        let c = p.x * q.y - q.x * p.y;
        a += 0.5 * c;
        cx += (p.x + q.x) * c / 6.0;
        cy += (p.y + q.y) * c / 6.0;
    }
    let a = if a.abs() < 1e-300 { 1e-300 } else { a };
    let centroid = Point::new(cx / a, cy / a);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (p, q) = (ring[i] - centroid, ring[(i + 1) % n] - centroid);
        let c = p.x * q.y - q.x * p.y;
        sxx += c * (p.x * p.x + p.x * q.x + q.x * q.x) / 12.0;
        syy += c * (p.y * p.y + p.y * q.y + q.y * q.y) / 12.0;
        sxy += c * (p.x * q.y + 2.0 * p.x * p.y + 2.0 * q.x * q.y + q.x * p.y) / 24.0;
    }
    let s = if a < 0.0 { -1.0 } else { 1.0 };
    (centroid, [s * sxx, s * syy, s * sxy])
}

/// An outline's principal axes: its centroid, its principal moments (largest first, mm^4) and
/// the direction of the larger one (snapped to x or y within 1e-9 rad, x >= 0), or None when the
/// moments are within [`ISOTROPIC_SHARE`] of each other.
pub fn principal_axis(ring: &[Point]) -> (Point, [f64; 2], Option<Vec2>) {
    let (centroid, [sxx, syy, sxy]) = area_moments(ring);
    let spread = ((sxx - syy).powi(2) + 4.0 * sxy * sxy).sqrt();
    let moments = [0.5 * (sxx + syy + spread), 0.5 * (sxx + syy - spread)];
    if spread <= ISOTROPIC_SHARE * (sxx + syy) {
        return (centroid, moments, None);
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    (centroid, moments, Some(snap(Vec2::new(theta.cos(), theta.sin()))))
}

/// A unit direction, snapped to x or y within 1e-9 rad.
fn snap(d: Vec2) -> Vec2 {
    let d = d.normalize();
    if d.y.abs() < 1e-9 {
        Vec2::new(d.x.signum(), 0.0)
    } else if d.x.abs() < 1e-9 {
        Vec2::new(0.0, d.y.signum())
    } else {
        d
    }
}

fn fmt(p: Point) -> String {
    format!("({:.2}, {:.2})", p.x, p.y)
}

/// Where the line `from + s dir` meets the ring: every crossing's s.
fn crossings(ring: &[Point], from: Point, dir: Vec2) -> Vec<f64> {
    let n = ring.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        let e = b - a;
        let den = dir.cross(e);
        if den.abs() < 1e-300 {
            continue;
        }
        // from + s dir = a + t e
        let w = a - from;
        let (s, t) = (w.cross(e) / den, w.cross(dir) / den);
        if (0.0..1.0).contains(&t) {
            out.push(s);
        }
    }
    out
}

/// The axis of an outline sheet (`valve_at`: the valve's point on the outline), or why it has
/// none: the message says what to give.
pub fn actuator_axis(
    ring: &Ring,
    chamber: &Polygon,
    seal_band_mm: f64,
    valve_at: Option<Point>,
    spec: &AxisSpec,
) -> Result<ActuatorAxis, String> {
    let (centroid, moments, axis) = principal_axis(ring);
    let principal = || -> Result<Vec2, String> {
        axis.ok_or_else(|| {
            format!(
                "the outline has no principal axis (its principal moments differ by {:.1} %): name the actuator's tip with sheet.tip_mm = [x, y] (a point on the outline) or its axis with sheet.axis = [dx, dy]",
                100.0 * (moments[0] - moments[1]) / (moments[0] + moments[1]).max(1e-300)
            )
        })
    };
    let start_dir = |start: Point, d: Vec2| if d.dot(centroid - start) < 0.0 { -d } else { d };
    let (start, dir) = match (valve_at, spec.tip, spec.dir) {
        (Some(s), Some(t), None) => {
            if s.distance(t) < 1e-6 {
                return Err("sheet.tip_mm is the valve's point: give the tip at the other end of the actuator".into());
            }
            (s, (t - s).normalize())
        }
        (Some(s), _, Some(d)) => (s, snap(d)),
        (Some(s), None, None) => (s, start_dir(s, snap(principal()?))),
        (None, tip, given) => {
            let d = match given {
                Some(d) => snap(d),
                None => snap(principal()?),
            };
            let d = match tip {
                Some(t) if d.dot(t - centroid) < 0.0 => -d,
                _ => d,
            };
            let s = crossings(ring, centroid, d).into_iter().fold(f64::INFINITY, f64::min);
            if !s.is_finite() {
                return Err("the line through the outline's centroid along the axis meets no edge".into());
            }
            (centroid + d * s, d)
        }
    };
    let tip = match spec.tip {
        Some(t) => t,
        None => {
            let across = Vec2::new(-dir.y, dir.x);
            let key = |p: &Point| ((*p - start).dot(dir), -((*p - start).dot(across)).abs());
            *ring
                .iter()
                .max_by(|p, q| {
                    let (a, b) = (key(p), key(q));
                    a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1))
                })
                .ok_or("the outline has no vertices")?
        }
    };
    let length = (tip - start).dot(dir);
    if length <= 2.0 * seal_band_mm + 1.0 {
        return Err(format!(
            "the tip {} is {length:.2} mm from the start {} along the axis: name a tip at the actuator's far end (sheet.tip_mm)",
            fmt(tip),
            fmt(start)
        ));
    }
    // the stations: on the axis line, inside the chamber between the two seal bands
    let inside = |p: Point| point_in_ring(p, &chamber.outer) && !chamber.holes.iter().any(|h| point_in_ring(p, h));
    let lo = seal_band_mm + 0.5;
    let hi = length - seal_band_mm - 0.5;
    let steps = ((hi - lo).max(0.0)).ceil().max(1.0) as usize;
    for k in 0..=steps {
        let s = lo + (hi - lo) * k as f64 / steps as f64;
        let p = start + dir * s;
        if !inside(p) {
            return Err(format!(
                "the actuator's axis from {} to the tip {} leaves the chamber at {}: name a tip the straight line from the valve reaches inside the outline (sheet.tip_mm), or the axis (sheet.axis)",
                fmt(start),
                fmt(tip),
                fmt(p)
            ));
        }
    }
    Ok(ActuatorAxis { start, tip, dir })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(pts: &[(f64, f64)]) -> Ring {
        pts.iter().map(|&(x, y)| Point::new(x, y)).collect()
    }

    #[test]
    fn the_moments_of_a_rectangle_and_its_principal_axis() {
        let r = ring(&[(0.0, 0.0), (100.0, 0.0), (100.0, 20.0), (0.0, 20.0)]);
        let (c, [sxx, syy, sxy]) = area_moments(&r);
        assert!((c.x - 50.0).abs() < 1e-12 && (c.y - 10.0).abs() < 1e-12);
        assert!((sxx - 20.0 * 100f64.powi(3) / 12.0).abs() < 1e-6 * sxx);
        assert!((syy - 100.0 * 20f64.powi(3) / 12.0).abs() < 1e-6 * syy);
        assert!(sxy.abs() < 1e-6);
        let chamber = Polygon { outer: ring(&[(4.0, 4.0), (96.0, 4.0), (96.0, 16.0), (4.0, 16.0)]), holes: vec![] };
        let a = actuator_axis(&r, &chamber, 4.0, Some(Point::new(0.0, 10.0)), &AxisSpec::default()).unwrap();
        assert_eq!(a.dir, Vec2::new(1.0, 0.0));
        assert_eq!(a.start, Point::new(0.0, 10.0));
        assert_eq!(a.tip.x, 100.0);
        // the same sheet turned by 30 degrees: the axis turns with it
        let (s, co) = 30f64.to_radians().sin_cos();
        let turn = |p: &Point| Point::new(co * p.x - s * p.y, s * p.x + co * p.y);
        let r2: Ring = r.iter().map(turn).collect();
        let c2 = Polygon { outer: chamber.outer.iter().map(turn).collect(), holes: vec![] };
        let a2 = actuator_axis(&r2, &c2, 4.0, Some(turn(&Point::new(0.0, 10.0))), &AxisSpec::default()).unwrap();
        assert!((a2.dir.x - co).abs() < 1e-9 && (a2.dir.y - s).abs() < 1e-9, "{a2:?}");
    }

    #[test]
    fn a_square_has_no_principal_axis_and_an_axis_outside_the_chamber_is_refused() {
        let r = ring(&[(0.0, 0.0), (50.0, 0.0), (50.0, 50.0), (0.0, 50.0)]);
        let chamber = Polygon { outer: ring(&[(4.0, 4.0), (46.0, 4.0), (46.0, 46.0), (4.0, 46.0)]), holes: vec![] };
        let e = actuator_axis(&r, &chamber, 4.0, Some(Point::new(0.0, 25.0)), &AxisSpec::default()).unwrap_err();
        assert!(e.contains("no principal axis") && e.contains("sheet.tip_mm"), "{e}");
        let tip = AxisSpec { tip: Some(Point::new(50.0, 25.0)), dir: None };
        assert!(actuator_axis(&r, &chamber, 4.0, Some(Point::new(0.0, 25.0)), &tip).is_ok());
        // an L: from the end of one arm to the end of the other the line leaves the outline
        let l = ring(&[(0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (80.0, 100.0), (80.0, 20.0), (0.0, 20.0)]);
        let lc = Polygon {
            outer: ring(&[(4.0, 4.0), (96.0, 4.0), (96.0, 96.0), (84.0, 96.0), (84.0, 16.0), (4.0, 16.0)]),
            holes: vec![],
        };
        let spec = AxisSpec { tip: Some(Point::new(90.0, 100.0)), dir: None };
        let e = actuator_axis(&l, &lc, 4.0, Some(Point::new(0.0, 10.0)), &spec).unwrap_err();
        assert!(e.contains("leaves the chamber"), "{e}");
    }
}
