//! The embroidery target: both faces' stiff regions, on the folded-sheet layout, filled with
//! tatami for the embroidery machine.

use crate::cam::{self, FacePatches};
use crate::error::{Error, Result};
use crate::field::Tensor2;
use crate::layout;
use crate::pattern::FacePattern;
use crate::scene::Target;

use super::{FaceOutcome, Plan, Warning};

/// The embroidery target's result.
#[derive(Debug, Clone)]
pub struct EmbroideryOutcome {
    pub faces: Vec<FacePatches>,
    pub plan: crate::stitch::StitchPlan,
    pub worksheet: crate::stitch::Worksheet,
    pub warnings: Vec<Warning>,
}

/// Mean orientation tensor of a pattern over a polygon (sheet frame); the nearest cell's when no
/// cell centre falls inside.
fn mean_tensor(p: &FacePattern, poly: &crate::geom::Polygon) -> Tensor2 {
    let g = &p.grid;
    let b = poly.bbox();
    let i0 = (((b.x0 - g.x0) / g.hx).floor().max(0.0) as usize).min(g.nx - 1);
    let i1 = (((b.x1 - g.x0) / g.hx).ceil().max(0.0) as usize).min(g.nx - 1);
    let j0 = (((b.y0 - g.y0) / g.hy).floor().max(0.0) as usize).min(g.ny - 1);
    let j1 = (((b.y1 - g.y0) / g.hy).ceil().max(0.0) as usize).min(g.ny - 1);
    let mut acc = Tensor2::ZERO;
    let mut n = 0usize;
    for j in j0..=j1 {
        for i in i0..=i1 {
            let (x, y) = g.centre(i, j);
            if poly.contains(kurbo::Point::new(x, y)) {
                acc = acc.add(&p.orientation[j * g.nx + i]);
                n += 1;
            }
        }
    }
    if n > 0 {
        acc.scale(1.0 / n as f64)
    } else {
        let c = poly.label_point();
        let i = (((c.x - g.x0) / g.hx).max(0.0) as usize).min(g.nx - 1);
        let j = (((c.y - g.y0) / g.hy).max(0.0) as usize).min(g.ny - 1);
        p.orientation[j * g.nx + i]
    }
}

/// Plans the embroidery of both faces' stiff regions on the folded-sheet layout.
pub fn run_embroidery(plan: &Plan, patterns: &[FaceOutcome]) -> Result<Option<EmbroideryOutcome>> {
    if !plan.targets.contains(&Target::Embroidery) {
        return Ok(None);
    }
    use crate::stitch::{FillSettings, Region, WorksheetSettings, plan_design, worksheet};
    let s = &plan.scene;
    let (th, mc, e) = (&plan.machines.thread, &plan.machines.embroidery, &s.embroidery);
    let faces: Vec<FacePatches> =
        patterns.iter().map(|o| cam::face_patches(&o.pattern, &plan.shape.zone, th.min_feature_mm, &s.cam)).collect();
    if faces.iter().all(|f| f.patches.is_empty()) {
        return Err(Error::Cam(cam::CamError::NothingToEmbroider {
            scene: plan.scene_path.display().to_string(),
            min_feature_mm: th.min_feature_mm,
        }));
    }
    let layout = layout::sheet_layout(&plan.shape, &faces, &s.cam);
    let regions: Vec<Region> = layout
        .patches
        .iter()
        .map(|pp| {
            // back to the sheet frame of its face
            let local = layout.frame.unplace(pp.face, &pp.shape);
            let sheet_angle = match e.fill_angle_deg {
                Some(a) => a.to_radians(),
                None => {
                    let pat =
                        &patterns.iter().find(|o| o.pattern.face == pp.face).expect("both faces have patterns").pattern;
                    let t = mean_tensor(pat, &local);
                    if t.anisotropy() > 0.05 { t.angle() } else { 0.0 }
                }
            };
            // the layout turns both faces and mirrors the bottom one, and so their angles
            let angle = layout.frame.angle_to_layout(pp.face, sheet_angle);
            Region { id: pp.id.clone(), face: pp.face, shape: pp.shape.clone(), angle }
        })
        .collect();
    let fill = FillSettings {
        row_spacing: th.row_spacing_mm,
        stitch_length: th.stitch_length_mm.min(mc.max_stitch_mm),
        staggers: e.staggers,
        min_stitch: e.min_stitch_mm,
        max_stitch: mc.max_stitch_mm,
        max_jump: mc.max_jump_mm,
        trim_after_jumps: mc.trim_after_jumps,
        running_stitch: e.running_stitch_mm.min(mc.max_stitch_mm),
        underlay: e.underlay,
        underlay_spacing: e.underlay_spacing_factor * th.row_spacing_mm,
        underlay_inset: e.underlay_inset_mm,
        pull_compensation: e.pull_compensation_mm,
        tie_stitches: e.tie_stitches,
        tie_length: e.tie_length_mm,
        trim_distance: e.trim_distance_mm,
        travel_inset: 0.5 * th.row_spacing_mm,
        chord: s.cam.chord_tolerance_mm,
    };
    let stitch_plan = plan_design(&plan.name, &regions, &fill);
    let ext = stitch_plan.extents();
    cam::check_fits("embroidery design", "embroidery machine", &mc.name, ext, mc.field_length_mm, mc.field_width_mm)?;
    let ws = worksheet(
        &stitch_plan,
        &WorksheetSettings {
            speed_spm: mc.speed_spm.min(th.speed_spm),
            fabric_thickness_mm: s.materials.resolve().soft.thickness_mm,
            tail_mm: th.trim_tail_mm,
            waste: 0.12,
            trim_seconds: mc.trim_seconds,
            field_mm: [mc.field_length_mm, mc.field_width_mm],
        },
    );
    let warnings = stitch_plan
        .warnings
        .iter()
        .map(|w| Warning { message: w.clone(), remedy: "check the stitch preview".into() })
        .collect();
    Ok(Some(EmbroideryOutcome { faces, plan: stitch_plan, worksheet: ws, warnings }))
}
