//! From a face's texture to the patches a workshop cuts, and the laser's cut plan.
//!
//! [`face_patches`] turns a [`FacePattern`] into clean, manufacturable polygons in sheet
//! coordinates (mm), in this order, each step with an explicit tolerance:
//!
//! 1. trace the level set of the smooth field ([`crate::contour`]), normalise to polygons with
//!    holes and simplify to the chord tolerance;
//! 2. clip to the texture zone (the sheet inside the seal band, minus the valve zone);
//! 3. open by half the smallest feature (removes islands and necks the process cannot make);
//! 4. fill holes narrower than the smallest feature everywhere;
//! 5. drop patches smaller than the minimum patch area.
//!
//! Clipping comes before the opening so that slivers cut off at the zone edge are removed too.
//! Every step's effect is counted in a [`FaceCamReport`].
//!
//! [`laser_job`] grows the placed patches by kerf / 2 (the Dyneema patch is the part kept) and
//! orders the cuts: everything inside a hole before the hole, holes before their outline (a
//! naive driver cuts in file order, and a part that drops out before its holes are cut is
//! ruined), parts by nearest neighbour from the origin, each ring entered at the vertex nearest
//! the head. The travel is reported against the unordered file order measured on the same rings.

use kurbo::{Point, Rect};
use serde::Serialize;

use crate::field::Face;
use crate::geom::{Polygon, Ring, narrowest_width, point_in_ring};
use crate::layout::SheetLayout;
use crate::offset;
use crate::pattern::FacePattern;
use crate::scene::{CamSettings, RectMm};

/// The CAM stage cannot make a file that a machine would accept.
#[derive(Debug, thiserror::Error)]
pub enum CamError {
    #[error(
        "{scene}: nothing to cut: neither face has stiff material left after removing features narrower than {min_feature_mm} mm. \
         Fix: check the textures (pattern/*.png), raise `pattern.pitch_mm`, or use a machine profile with a smaller `min_feature_mm`"
    )]
    NothingToCut { scene: String, min_feature_mm: f64 },
    #[error(
        "{scene}: nothing to embroider: neither face has a stiff region at least {min_feature_mm} mm wide. \
         Fix: check the textures (pattern/*.png), raise `pattern.pitch_mm`, or use a thread profile with a smaller `min_feature_mm`"
    )]
    NothingToEmbroider { scene: String, min_feature_mm: f64 },
    #[error(
        "the {what} is {w:.1} x {h:.1} mm but {machine} `{name}` takes {lw:.1} x {lh:.1} mm: {over}. \
         Fix: use a larger machine profile (--machine or `fabrication`), or a smaller sheet or margin"
    )]
    TooLarge { what: &'static str, machine: &'static str, name: String, w: f64, h: f64, lw: f64, lh: f64, over: String },
}

/// What the cleanup of one face did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceCamReport {
    pub face: Face,
    /// Rings and vertices straight from the contour tracer.
    pub traced_rings: usize,
    pub traced_vertices: usize,
    /// Vertices after simplification to the chord tolerance.
    pub simplified_vertices: usize,
    pub chord_tolerance_mm: f64,
    /// Stiff share of the zone: binary raster, traced outlines (clipped), final patches.
    pub raster_fraction: f64,
    pub traced_fraction: f64,
    pub final_fraction: f64,
    /// Area of the texture zone (sheet inside the seal band, minus the valve zone), mm^2.
    pub zone_area_mm2: f64,
    pub area_traced_mm2: f64,
    pub area_after_mm2: f64,
    /// Patches removed entirely by the opening (narrower than the smallest feature everywhere).
    pub islands_removed: usize,
    /// Extra parts created where the opening cut a neck.
    pub split_at_necks: usize,
    pub holes_filled: usize,
    pub small_patches_removed: usize,
    pub min_feature_mm: f64,
    pub min_patch_area_mm2: f64,
    /// Narrowest material width measured in the final patches (capped at 10 mm; none without
    /// patches).
    pub narrowest_feature_mm: Option<f64>,
    pub patches: usize,
    pub holes: usize,
    pub vertices: usize,
}

/// The clean patches of one face, in sheet coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct FacePatches {
    pub face: Face,
    pub patches: Vec<Polygon>,
    pub report: FaceCamReport,
}

/// The texture zone as a polygon: the zone rectangle minus the valve rectangle.
pub fn zone_polygon(zone: &RectMm, valve: Option<RectMm>) -> Vec<Polygon> {
    let z = offset::rect(zone.x0, zone.y0, zone.x1, zone.y1);
    match valve {
        Some(v) => offset::difference(&[z], &[offset::rect(v.x0, v.y0, v.x1, v.y1)]),
        None => vec![z],
    }
}

/// Cleans one face's texture into manufacturable patches (see the module documentation).
pub fn face_patches(
    p: &FacePattern,
    zone: &RectMm,
    valve: Option<RectMm>,
    min_feature: f64,
    s: &CamSettings,
) -> FacePatches {
    let chord = s.chord_tolerance_mm;
    let min_area = s.min_patch_area_mm2.unwrap_or(2.0 * min_feature * min_feature);
    let zp = zone_polygon(zone, valve);
    let zone_area = offset::total_area(&zp);
    let traced = crate::contour::trace(p);
    // The traced rings are simple, so they are simplified before the union (which is then
    // given far fewer vertices) rather than after.
    let thinned: Vec<Ring> = traced.rings.iter().map(|r| crate::geom::simplify_ring(r, chord)).collect();
    let simplified = offset::normalize_rings(&thinned);
    let clipped = offset::intersect(&simplified, &zp);
    let area_traced = offset::total_area(&clipped);
    let r = 0.5 * min_feature;
    let opened = offset::opening(&clipped, r, chord);
    // Each opened part lies inside exactly one clipped part (the opening only removes material):
    // a clipped part survived when it contains an interior point of some opened part.
    let boxes: Vec<Rect> = clipped.iter().map(Polygon::bbox).collect();
    let mut survived = vec![false; clipped.len()];
    for o in &opened {
        let q = o.label_point();
        if let Some(k) =
            (0..clipped.len()).find(|&k| boxes[k].inflate(1e-6, 1e-6).contains(q) && clipped[k].contains(q))
        {
            survived[k] = true;
        }
    }
    let survivors = survived.iter().filter(|s| **s).count();
    let (filled, holes_filled) = offset::fill_small_holes(&opened, r, chord);
    let filled = offset::simplify(&filled, chord);
    let before = filled.len();
    let patches: Vec<Polygon> = filled.into_iter().filter(|q| q.area() >= min_area).collect();
    let area_after = offset::total_area(&patches);
    let report = FaceCamReport {
        face: p.face,
        traced_rings: traced.rings.len(),
        traced_vertices: traced.vertex_count(),
        simplified_vertices: simplified.iter().map(Polygon::vertex_count).sum(),
        chord_tolerance_mm: chord,
        raster_fraction: p.metrics.stiff_fraction,
        traced_fraction: (area_traced / zone_area).max(0.0),
        final_fraction: (area_after / zone_area).max(0.0),
        zone_area_mm2: zone_area,
        area_traced_mm2: area_traced,
        area_after_mm2: area_after,
        islands_removed: clipped.len() - survivors,
        split_at_necks: opened.len().saturating_sub(survivors),
        holes_filled,
        small_patches_removed: before - patches.len(),
        min_feature_mm: min_feature,
        min_patch_area_mm2: min_area,
        narrowest_feature_mm: (!patches.is_empty()).then(|| narrowest_width(&patches, 10.0)),
        patches: patches.len(),
        holes: patches.iter().map(|q| q.holes.len()).sum(),
        vertices: patches.iter().map(Polygon::vertex_count).sum(),
    };
    FacePatches { face: p.face, patches, report }
}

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

/// Checks that a `w` x `h` layout fits a `lw` x `lh` machine (either orientation).
pub fn check_fits(
    what: &'static str,
    machine: &'static str,
    name: &str,
    extent: Rect,
    lw: f64,
    lh: f64,
) -> Result<(), CamError> {
    let (w, h) = (extent.width(), extent.height());
    let fits = |a: f64, b: f64| w <= a + 1e-9 && h <= b + 1e-9;
    if fits(lw, lh) || fits(lh, lw) {
        return Ok(());
    }
    let mut over = Vec::new();
    if w > lw {
        over.push(format!("{:.1} mm too long", w - lw));
    }
    if h > lh {
        over.push(format!("{:.1} mm too wide", h - lh));
    }
    Err(CamError::TooLarge { what, machine, name: name.into(), w, h, lw, lh, over: over.join(" and ") })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{FaceField, Tensor2};
    use crate::pattern::{FaceJob, TextureSource, generate};
    use crate::progress::Silent;
    use crate::scene::PatternSettings;

    fn zone() -> RectMm {
        RectMm { x0: 5.0, y0: 5.0, x1: 125.0, y1: 45.0 }
    }

    fn turing(deg: f64) -> FacePattern {
        let settings = PatternSettings::default();
        let src = TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(deg.to_radians(), 1.0)));
        let valve = Some(RectMm { x0: 5.0, y0: 20.0, x1: 17.0, y1: 30.0 });
        let job = FaceJob { face: Face::Top, source: &src, zone: zone(), valve, settings: &settings };
        generate(&job, "k", &Silent).unwrap().0
    }

    #[test]
    fn polygon_area_matches_the_raster_fraction() {
        let p = turing(30.0);
        let valve = Some(RectMm { x0: 5.0, y0: 20.0, x1: 17.0, y1: 30.0 });
        let fp = face_patches(&p, &zone(), valve, 1.5, &CamSettings::default());
        let r = &fp.report;
        // the traced outline and the raster agree within the raster's own resolution
        assert!((r.traced_fraction - r.raster_fraction).abs() < 0.01, "{r:?}");
        assert!((r.final_fraction - 0.5).abs() < 0.03, "{r:?}");
        assert!(r.narrowest_feature_mm.unwrap() >= 1.5 - 0.02, "{r:?}");
        // nothing in the valve zone or outside the texture zone
        for q in &fp.patches {
            for v in q.outer.iter().chain(q.holes.iter().flatten()) {
                assert!(v.x >= 5.0 - 1e-6 && v.x <= 125.0 + 1e-6 && v.y >= 5.0 - 1e-6 && v.y <= 45.0 + 1e-6);
            }
            assert!(!q.contains(Point::new(10.0, 25.0)), "a patch covers the valve zone");
        }
    }

    #[test]
    fn an_all_stiff_pattern_gives_one_patch_and_an_empty_one_none() {
        let mut p = turing(0.0);
        p.u.iter_mut().for_each(|v| *v = 10.0);
        p.stiff.iter_mut().zip(&p.active).for_each(|(s, a)| *s = *a);
        let fp = face_patches(&p, &zone(), None, 1.5, &CamSettings::default());
        assert_eq!(fp.patches.len(), 1);
        // only the four corners are rounded by the opening
        assert!(fp.report.final_fraction > 0.999, "{:?}", fp.report);
        p.u.iter_mut().for_each(|v| *v = -10.0);
        p.stiff.iter_mut().for_each(|s| *s = 0);
        let fp = face_patches(&p, &zone(), None, 1.5, &CamSettings::default());
        assert!(fp.patches.is_empty());
    }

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
        let sheet = Sheet { length_mm: 150.0, width_mm: 60.0, seal_band_mm: 5.0, valve: Default::default() };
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

    #[test]
    fn oversize_layouts_say_by_how_much() {
        let e = check_fits("laser cut layout", "laser", "x", Rect::new(0.0, 0.0, 620.0, 110.0), 600.0, 400.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("20.0 mm too long"), "{e}");
        assert!(check_fits("a", "laser", "x", Rect::new(0.0, 0.0, 300.0, 500.0), 600.0, 400.0).is_ok(), "rotated fits");
    }
}
