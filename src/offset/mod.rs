//! The only module that talks to Clipper2 (the `clipper2` crate): boolean operations and offsets
//! on polygons with holes, each with an explicit tolerance in mm.
//!
//! Clipper2 works on an integer grid; the `Milli` scaler puts it at 1 um, far below every
//! fabrication tolerance. Two defects of the crate, found by trying it, shape this module:
//! `inflate`'s miter limit is multiplied by the scaler (so only round joins are used here, which
//! have none), and its `flip_y`/`scale` act on each ring about its own centre (so mirroring is
//! done in [`crate::geom`], exactly, never here). Every result goes through [`normalize`]: a
//! NonZero union that returns outer rings counter-clockwise and holes clockwise, then nesting.
//!
//! The manufacturability steps:
//! * **opening** (`inset r`, then `outset r`, r = smallest feature / 2) removes islands and necks
//!   narrower than the smallest feature the process can make;
//! * **small holes** are filled when an opening of the hole itself (as a region) leaves nothing:
//!   the laser cannot cut a hole narrower than the smallest feature everywhere;
//! * **clipping** intersects with the texture zone (the sheet inside the seal band, minus the
//!   valve zone);
//! * **kerf compensation** grows the kept part (the Dyneema patch) by kerf / 2: outlines grow,
//!   holes shrink.

use clipper2::{EndType, FillRule, JoinType, Milli, Paths};
use kurbo::Point;

use crate::geom::{Polygon, Ring, nest, signed_area, simplify_ring};

/// Resolution of the integer grid Clipper2 computes on, mm.
pub const GRID_MM: f64 = 1e-3;

fn to_paths(polys: &[Polygon]) -> Paths<Milli> {
    let v: Vec<Vec<(f64, f64)>> = polys
        .iter()
        .flat_map(|p| std::iter::once(&p.outer).chain(&p.holes))
        .map(|r| r.iter().map(|q| (q.x, q.y)).collect())
        .collect();
    v.into()
}

fn rings_to_paths(rings: &[Ring]) -> Paths<Milli> {
    let v: Vec<Vec<(f64, f64)>> = rings.iter().map(|r| r.iter().map(|q| (q.x, q.y)).collect()).collect();
    v.into()
}

fn from_paths(paths: Paths<Milli>) -> Vec<Polygon> {
    let v: Vec<Vec<(f64, f64)>> = paths.into();
    let rings: Vec<Ring> = v
        .into_iter()
        .map(|r| r.into_iter().map(|(x, y)| Point::new(x, y)).collect::<Ring>())
        .filter(|r: &Ring| r.len() >= 3 && signed_area(r).abs() > GRID_MM * GRID_MM)
        .collect();
    let mut polys = nest(rings);
    // deterministic order: by lower-left corner of the bounding box
    polys.sort_by(|a, b| {
        let (ba, bb) = (a.bbox(), b.bbox());
        (ba.y0, ba.x0, a.area()).partial_cmp(&(bb.y0, bb.x0, b.area())).unwrap_or(std::cmp::Ordering::Equal)
    });
    polys
}

/// Union of arbitrary rings under the NonZero rule (rings of either orientation; holes must be
/// oriented opposite to their outline), returned as clean polygons with holes.
pub fn normalize_rings(rings: &[Ring]) -> Vec<Polygon> {
    if rings.is_empty() {
        return Vec::new();
    }
    match clipper2::union::<Milli>(rings_to_paths(rings), Paths::<Milli>::new(vec![]), FillRule::NonZero) {
        Ok(p) => from_paths(p),
        Err(_) => Vec::new(),
    }
}

/// Re-normalises polygons (removes overlaps, fixes orientation and nesting).
pub fn normalize(polys: &[Polygon]) -> Vec<Polygon> {
    if polys.is_empty() {
        return Vec::new();
    }
    match clipper2::union::<Milli>(to_paths(polys), Paths::<Milli>::new(vec![]), FillRule::NonZero) {
        Ok(p) => from_paths(p),
        Err(_) => Vec::new(),
    }
}

/// `a` intersected with `b`.
pub fn intersect(a: &[Polygon], b: &[Polygon]) -> Vec<Polygon> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    match clipper2::intersect::<Milli>(to_paths(a), to_paths(b), FillRule::NonZero) {
        Ok(p) => from_paths(p),
        Err(_) => Vec::new(),
    }
}

/// `a` minus `b`.
pub fn difference(a: &[Polygon], b: &[Polygon]) -> Vec<Polygon> {
    if a.is_empty() {
        return Vec::new();
    }
    if b.is_empty() {
        return normalize(a);
    }
    match clipper2::difference::<Milli>(to_paths(a), to_paths(b), FillRule::NonZero) {
        Ok(p) => from_paths(p),
        Err(_) => Vec::new(),
    }
}

/// Offsets by `delta` mm (positive grows) with round joins, then simplifies the arcs back to
/// `chord_mm` (the arcs Clipper2 emits are much finer than any fabrication tolerance).
pub fn offset(polys: &[Polygon], delta: f64, chord_mm: f64) -> Vec<Polygon> {
    if polys.is_empty() {
        return Vec::new();
    }
    if delta == 0.0 {
        return normalize(polys);
    }
    let out = clipper2::inflate::<Milli>(to_paths(polys), delta, JoinType::Round, EndType::Polygon, 0.0);
    let polys = from_paths(out);
    simplify(&polys, chord_mm)
}

/// Simplifies every ring to a chord error of `chord_mm`, then re-normalises (simplification can
/// make a ring touch itself).
pub fn simplify(polys: &[Polygon], chord_mm: f64) -> Vec<Polygon> {
    let s: Vec<Polygon> = polys
        .iter()
        .map(|p| Polygon {
            outer: simplify_ring(&p.outer, chord_mm),
            holes: p.holes.iter().map(|h| simplify_ring(h, chord_mm)).collect(),
        })
        .collect();
    normalize(&s)
}

/// Morphological opening by radius `r`: removes every part narrower than `2 r`.
pub fn opening(polys: &[Polygon], r: f64, chord_mm: f64) -> Vec<Polygon> {
    // The result may exceed the input by the grid's round-off (1 um); intersecting it with the
    // input to remove that would leave micro-steps along every edge, so it is left as is.
    let inner = offset(polys, -r, chord_mm * 0.5);
    offset(&inner, r, chord_mm * 0.5)
}

/// Counts and fills the holes of `polys` that are narrower than `2 r` everywhere. Returns the
/// polygons and the number of holes filled.
pub fn fill_small_holes(polys: &[Polygon], r: f64, chord_mm: f64) -> (Vec<Polygon>, usize) {
    let mut filled = 0;
    let out: Vec<Polygon> = polys
        .iter()
        .map(|p| {
            let holes: Vec<Ring> = p
                .holes
                .iter()
                .filter(|h| {
                    let region = Polygon { outer: h.iter().rev().copied().collect(), holes: vec![] };
                    let survives = !offset(&[region], -r, chord_mm).is_empty();
                    if !survives {
                        filled += 1;
                    }
                    survives
                })
                .cloned()
                .collect();
            Polygon { outer: p.outer.clone(), holes }
        })
        .collect();
    (normalize(&out), filled)
}

/// A rectangle as a polygon.
pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
    Polygon {
        outer: vec![Point::new(x0, y0), Point::new(x1, y0), Point::new(x1, y1), Point::new(x0, y1)],
        holes: vec![],
    }
}

/// Total area of a set of polygons.
pub fn total_area(polys: &[Polygon]) -> f64 {
    polys.iter().map(Polygon::area).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::narrowest_width;
    use proptest::prelude::*;

    #[test]
    fn normalize_orients_and_nests() {
        // a clockwise square with a counter-clockwise hole
        let mut outer = rect(0.0, 0.0, 10.0, 10.0).outer;
        outer.reverse();
        let hole = rect(3.0, 3.0, 6.0, 6.0).outer;
        let p = normalize_rings(&[outer, hole]);
        assert_eq!(p.len(), 1);
        assert!(signed_area(&p[0].outer) > 0.0);
        assert_eq!(p[0].holes.len(), 1);
        assert!(signed_area(&p[0].holes[0]) < 0.0);
        assert!((p[0].area() - 91.0).abs() < 1e-6);
    }

    #[test]
    fn opening_removes_narrow_parts_only() {
        let wide = rect(0.0, 0.0, 20.0, 5.0);
        let thin = rect(0.0, 10.0, 20.0, 10.8);
        let out = opening(&[wide.clone(), thin], 0.5, 0.01);
        assert_eq!(out.len(), 1);
        // the wide bar loses only its corners' roundings
        // it loses the four corners' roundings (r^2 (1 - pi/4) each), plus at most the
        // simplification's chord error (0.005 mm) and the grid's rounding along the perimeter
        let lost = wide.area() - total_area(&out);
        let corners = 4.0 * 0.25 * (1.0 - std::f64::consts::PI / 4.0);
        assert!(lost >= corners - 0.01 && lost <= corners + wide.perimeter() * (0.005 + 2.0 * GRID_MM), "{lost}");
    }

    #[test]
    fn small_holes_are_filled() {
        let mut small = rect(2.0, 2.0, 2.6, 4.0).outer;
        small.reverse();
        let mut big = rect(5.0, 2.0, 8.0, 5.0).outer;
        big.reverse();
        let p = Polygon { outer: rect(0.0, 0.0, 10.0, 10.0).outer, holes: vec![small, big] };
        let (out, n) = fill_small_holes(&[p], 0.5, 0.01);
        assert_eq!(n, 1);
        assert_eq!(out[0].holes.len(), 1);
    }

    proptest! {
        /// Kerf compensation changes the area by perimeter x kerf/2 (plus the round corners'
        /// pi (k/2)^2 per outer ring of a convex part), within the 1 um grid's rounding along the
        /// perimeter and the simplification's chord error.
        #[test]
        fn kerf_changes_area_by_perimeter_times_half_kerf(w in 3.0f64..40.0, h in 3.0f64..20.0, kerf in 0.05f64..0.4) {
            let p = rect(1.0, 2.0, 1.0 + w, 2.0 + h);
            let chord = 1e-4;
            let grown = offset(&[p.clone()], kerf / 2.0, chord);
            let d = total_area(&grown) - p.area();
            let want = p.perimeter() * kerf / 2.0 + std::f64::consts::PI * (kerf / 2.0).powi(2);
            let tol = p.perimeter() * (chord + 2.0 * GRID_MM);
            prop_assert!((d - want).abs() <= tol, "area change {} vs {} (tolerance {})", d, want, tol);
        }

        /// Nothing narrower than 2 r survives an opening by r.
        #[test]
        fn nothing_narrower_than_the_feature_survives(widths in proptest::collection::vec(0.2f64..4.0, 1..6), r in 0.3f64..1.0) {
            let bars: Vec<Polygon> = widths.iter().enumerate().map(|(k, w)| rect(0.0, k as f64 * 6.0, 30.0, k as f64 * 6.0 + w)).collect();
            let out = opening(&bars, r, 0.01);
            let survivors = widths.iter().filter(|w| **w >= 2.0 * r + 0.01).count();
            let removed = widths.iter().filter(|w| **w < 2.0 * r - 0.01).count();
            prop_assert!(out.len() >= survivors && out.len() <= widths.len() - removed);
            if !out.is_empty() {
                prop_assert!(narrowest_width(&out, 10.0) >= 2.0 * r - 0.02);
            }
        }
    }
}
