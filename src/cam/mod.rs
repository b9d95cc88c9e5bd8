//! From a face's texture to the patches a workshop cuts.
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
//! The laser's cut plan of the placed patches is [`crate::laser`]'s.

use kurbo::Rect;
use serde::Serialize;

use crate::field::Face;
use crate::geom::RectMm;
use crate::geom::{Polygon, Ring, narrowest_width};
use crate::offset;
use crate::pattern::FacePattern;
use crate::scene::CamSettings;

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
         Fix: use a larger machine profile (the scene's `fabrication` section), or a smaller sheet or margin"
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
pub fn face_patches(p: &FacePattern, zone: &[Polygon], min_feature: f64, s: &CamSettings) -> FacePatches {
    let chord = s.chord_tolerance_mm;
    let min_area = s.min_patch_area_mm2.unwrap_or(2.0 * min_feature * min_feature);
    let zp = zone;
    let zone_area = offset::total_area(zp);
    let traced = crate::contour::trace(p);
    // The traced rings are simple, so they are simplified before the union (which is then
    // given far fewer vertices) rather than after.
    let thinned: Vec<Ring> = traced.rings.iter().map(|r| crate::geom::simplify_ring(r, chord)).collect();
    let simplified = offset::normalize_rings(&thinned);
    let clipped = offset::intersect(&simplified, zp);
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
    use crate::pattern::PatternSettings;
    use crate::pattern::{FaceJob, TextureSource, generate};
    use crate::progress::Silent;
    use kurbo::Point;

    fn zone() -> RectMm {
        RectMm { x0: 5.0, y0: 5.0, x1: 125.0, y1: 45.0 }
    }

    fn turing(deg: f64) -> FacePattern {
        let settings = PatternSettings::default();
        let src = TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(deg.to_radians(), 1.0)));
        let valve = Some(RectMm { x0: 5.0, y0: 20.0, x1: 17.0, y1: 30.0 });
        let job = FaceJob { face: Face::Top, source: &src, zone: zone(), valve, mask: None, settings: &settings };
        generate(&job, "k", &Silent).unwrap().0
    }

    #[test]
    fn polygon_area_matches_the_raster_fraction() {
        let p = turing(30.0);
        let valve = Some(RectMm { x0: 5.0, y0: 20.0, x1: 17.0, y1: 30.0 });
        let fp = face_patches(&p, &zone_polygon(&zone(), valve), 1.5, &CamSettings::default());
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
        let fp = face_patches(&p, &zone_polygon(&zone(), None), 1.5, &CamSettings::default());
        assert_eq!(fp.patches.len(), 1);
        // only the four corners are rounded by the opening
        assert!(fp.report.final_fraction > 0.999, "{:?}", fp.report);
        p.u.iter_mut().for_each(|v| *v = -10.0);
        p.stiff.iter_mut().for_each(|s| *s = 0);
        let fp = face_patches(&p, &zone_polygon(&zone(), None), 1.5, &CamSettings::default());
        assert!(fp.patches.is_empty());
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
