//! The laser's cut plan and cut file, from the heat-press layout's placed patches.
//!
//! [`laser_job`] grows the placed patches by kerf / 2 (the Dyneema patch is the part kept) and
//! orders the cuts: everything inside a hole before the hole, holes before their outline (a
//! naive driver cuts in file order, and a part that drops out before its holes are cut is
//! ruined), parts by nearest neighbour from the origin, each ring entered at the vertex nearest
//! the head. The travel is reported against the unordered file order measured on the same rings.
//! [`laser_drawing`] draws the cuts in that order on the layout's frame, with its registration
//! marks.

use kurbo::Point;

use crate::geom::drawing::{Drawing, Layer, Shape};
use crate::geom::{Polygon, Ring, point_in_ring, rect_ring};
use crate::layout::SheetLayout;
use crate::offset;

/// One closed cut.
#[derive(Debug, Clone, PartialEq)]
pub struct Cut {
    pub ring: Ring,
    /// A hole (inner cut) rather than an outline.
    pub inner: bool,
    /// Nesting depth: 0 for an outline, 1 for its holes, 2 for a part inside a hole, ...
    pub depth: usize,
}

/// The laser's cut plan in the layout frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserJob {
    pub cuts: Vec<Cut>,
    pub kerf_mm: f64,
    /// Head travel between cuts (from the origin), mm, in the planned order ...
    pub travel_mm: f64,
    /// ... and in the unplanned order of the same rings.
    pub naive_travel_mm: f64,
    /// Total cut length, mm.
    pub cut_length_mm: f64,
}

fn rotate_to_nearest(r: &Ring, head: Point) -> Ring {
    let k = (0..r.len()).min_by(|&a, &b| r[a].distance(head).total_cmp(&r[b].distance(head))).unwrap_or(0);
    r[k..].iter().chain(&r[..k]).copied().collect()
}

fn ring_distance(r: &Ring, head: Point) -> f64 {
    r.iter().map(|p| p.distance(head)).fold(f64::INFINITY, f64::min)
}

/// Plans the laser cuts of the placed patches (kerf-compensated).
pub fn laser_job(layout: &SheetLayout, kerf: f64, chord: f64) -> LaserJob {
    let nominal: Vec<Polygon> = layout.patches.iter().map(|p| p.shape.clone()).collect();
    let grown = offset::offset(&nominal, 0.5 * kerf, chord);
    // containment: parent[i] = the smallest polygon with a hole containing polygon i
    let n = grown.len();
    let mut parent: Vec<Option<(usize, usize)>> = vec![None; n];
    for i in 0..n {
        let probe = grown[i].outer[0];
        let mut best: Option<(usize, usize, f64)> = None;
        for (j, q) in grown.iter().enumerate() {
            if i == j || !point_in_ring(probe, &q.outer) {
                continue;
            }
            if let Some(h) = q.holes.iter().position(|h| point_in_ring(probe, h)) {
                let a = q.area();
                if best.is_none_or(|b| a < b.2) {
                    best = Some((j, h, a));
                }
            }
        }
        parent[i] = best.map(|b| (b.0, b.1));
    }
    let mut cuts = Vec::new();
    let mut head = Point::ORIGIN;
    let mut travel = 0.0;
    // Emits polygon `i` and everything inside it.
    fn emit(
        i: usize,
        depth: usize,
        grown: &[Polygon],
        parent: &[Option<(usize, usize)>],
        cuts: &mut Vec<Cut>,
        head: &mut Point,
        travel: &mut f64,
    ) {
        let mut holes: Vec<usize> = (0..grown[i].holes.len()).collect();
        while !holes.is_empty() {
            let k = (0..holes.len())
                .min_by(|&a, &b| {
                    ring_distance(&grown[i].holes[holes[a]], *head)
                        .total_cmp(&ring_distance(&grown[i].holes[holes[b]], *head))
                })
                .unwrap_or(0);
            let h = holes.swap_remove(k);
            // parts inside this hole first, nearest first
            let mut inside: Vec<usize> = (0..grown.len()).filter(|&c| parent[c] == Some((i, h))).collect();
            while !inside.is_empty() {
                let m = (0..inside.len())
                    .min_by(|&a, &b| {
                        ring_distance(&grown[inside[a]].outer, *head)
                            .total_cmp(&ring_distance(&grown[inside[b]].outer, *head))
                    })
                    .unwrap_or(0);
                let c = inside.swap_remove(m);
                emit(c, depth + 2, grown, parent, cuts, head, travel);
            }
            let ring = rotate_to_nearest(&grown[i].holes[h], *head);
            *travel += ring[0].distance(*head);
            *head = ring[0];
            cuts.push(Cut { ring, inner: true, depth: depth + 1 });
        }
        let ring = rotate_to_nearest(&grown[i].outer, *head);
        *travel += ring[0].distance(*head);
        *head = ring[0];
        cuts.push(Cut { ring, inner: false, depth });
    }
    let mut top: Vec<usize> = (0..n).filter(|&i| parent[i].is_none()).collect();
    while !top.is_empty() {
        let m = (0..top.len())
            .min_by(|&a, &b| {
                ring_distance(&grown[top[a]].outer, head).total_cmp(&ring_distance(&grown[top[b]].outer, head))
            })
            .unwrap_or(0);
        let i = top.swap_remove(m);
        emit(i, 0, &grown, &parent, &mut cuts, &mut head, &mut travel);
    }
    // the unplanned order: polygons as produced, outline then holes, from each ring's first vertex
    let mut naive = 0.0;
    let mut h = Point::ORIGIN;
    for q in &grown {
        for r in std::iter::once(&q.outer).chain(&q.holes) {
            naive += r[0].distance(h);
            h = r[0];
        }
    }
    let cut_length = cuts.iter().map(|c| crate::geom::perimeter(&c.ring)).sum();
    LaserJob { cuts, kerf_mm: kerf, travel_mm: travel, naive_travel_mm: naive, cut_length_mm: cut_length }
}

/// The laser cut file: marks first, then the cuts in planned order (inner cuts before their
/// outlines), then the reference outlines (not to be cut).
pub fn laser_drawing(name: &str, layout: &SheetLayout, job: &LaserJob) -> Drawing {
    let mut d =
        Drawing::new(format!("{name}: Dyneema patches, laser cut (kerf {} mm compensated)", job.kerf_mm), layout.sheet);
    let marks = d.layer(Layer::new(
        "MARKS",
        3,
        (0, 160, 0),
        None,
        0.1,
        0.0,
        "registration marks: score or cut, shared with the heat-press layout",
    ));
    let inner = d.layer(Layer::new("CUT_INNER", 5, (0, 0, 255), None, 0.1, 0.0, "inner cuts (holes): cut first"));
    let outer = d.layer(Layer::new(
        "CUT_OUTER",
        1,
        (255, 0, 0),
        None,
        0.1,
        0.0,
        "outlines of the patches: cut after their holes",
    ));
    let refl = d.layer(Layer::new(
        "REFERENCE",
        8,
        (150, 150, 150),
        None,
        0.1,
        2.0,
        "TPU sheet, faces and fold line: reference only, do not cut",
    ));
    for mk in &layout.marks {
        d.push(marks, Shape::Polyline { points: mk.ring.clone(), closed: true });
    }
    for c in &job.cuts {
        d.push(if c.inner { inner } else { outer }, Shape::Polyline { points: c.ring.clone(), closed: true });
    }
    d.push(refl, Shape::Polyline { points: rect_ring(layout.sheet), closed: true });
    for f in &layout.faces {
        d.push(refl, Shape::Polyline { points: f.clone(), closed: true });
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Face;
    use crate::scene::CamSettings;

    #[test]
    fn parts_inside_holes_are_cut_first_then_holes_then_outlines() {
        use crate::layout::{PlacedPatch, sheet_layout};
        use crate::scene::Sheet;
        // an annulus (outer radius 15, hole radius 8) with an island (radius 4) in its hole
        let circle = |r: f64, ccw: bool| -> Ring {
            let mut v: Ring = (0..64)
                .map(|k| Point::new(60.0 + r * (k as f64 * 0.09817).cos(), 30.0 + r * (k as f64 * 0.09817).sin()))
                .collect();
            if !ccw {
                v.reverse();
            }
            v
        };
        let annulus = Polygon { outer: circle(15.0, true), holes: vec![circle(8.0, false)] };
        let island = Polygon { outer: circle(4.0, true), holes: vec![] };
        let sheet = Sheet::rectangle(150.0, 60.0, 5.0).rect_shape();
        let mut l = sheet_layout(&sheet, &[], &CamSettings::default());
        l.patches = vec![
            PlacedPatch { id: "T1".into(), face: Face::Top, shape: annulus },
            PlacedPatch { id: "T2".into(), face: Face::Top, shape: island },
        ];
        let job = laser_job(&l, 0.2, 0.01);
        assert_eq!(job.cuts.len(), 3);
        let radius =
            |c: &Cut| c.ring.iter().map(|p| p.distance(Point::new(60.0, 30.0))).sum::<f64>() / c.ring.len() as f64;
        let r: Vec<f64> = job.cuts.iter().map(radius).collect();
        // island outline (4 + kerf/2), then the hole (8 - kerf/2), then the outline (15 + kerf/2)
        assert!((r[0] - 4.1).abs() < 0.01 && (r[1] - 7.9).abs() < 0.01 && (r[2] - 15.1).abs() < 0.01, "{r:?}");
        assert!(!job.cuts[0].inner && job.cuts[1].inner && !job.cuts[2].inner);
        assert_eq!((job.cuts[0].depth, job.cuts[1].depth, job.cuts[2].depth), (2, 1, 0));
        assert!(job.travel_mm <= job.naive_travel_mm + 1e-9);
    }
}
