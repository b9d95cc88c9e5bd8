//! The laser and heat-press targets: both faces polygonised, laid out on one sheet, and the cut
//! plan and drawings made from it.

use crate::cam::{self, FacePatches};
use crate::error::{Error, Result};
use crate::geom::drawing::Drawing;
use crate::laser::{self, LaserJob};
use crate::layout::{self, ProcessRecord, SheetLayout};
use crate::scene::Target;

use super::{FaceOutcome, Plan, Warning};

/// The laser target's result.
#[derive(Debug, Clone)]
pub struct LaserOutcome {
    pub job: LaserJob,
    pub drawing: Drawing,
}

/// The heat-press target's result.
#[derive(Debug, Clone)]
pub struct PressOutcome {
    pub drawing: Drawing,
    pub record: ProcessRecord,
}

/// The geometry and machine-file stages' results.
#[derive(Debug, Clone)]
pub struct CamOutcome {
    pub faces: Vec<FacePatches>,
    pub layout: SheetLayout,
    pub laser: Option<LaserOutcome>,
    pub press: Option<PressOutcome>,
    pub warnings: Vec<Warning>,
}

/// Polygonises both faces and builds the laser and heat-press targets the plan asks for.
pub fn run_cam(plan: &Plan, patterns: &[FaceOutcome]) -> Result<Option<CamOutcome>> {
    let wants_laser = plan.targets.contains(&Target::Laser);
    let wants_press = plan.targets.contains(&Target::Heatpress);
    if !wants_laser && !wants_press {
        return Ok(None);
    }
    let s = &plan.scene;
    let min_feature = plan.machines.laser.min_feature_mm;
    let faces: Vec<FacePatches> =
        patterns.iter().map(|o| cam::face_patches(&o.pattern, &plan.shape.zone, min_feature, &s.cam)).collect();
    if faces.iter().all(|f| f.patches.is_empty()) {
        return Err(Error::Cam(cam::CamError::NothingToCut {
            scene: plan.scene_path.display().to_string(),
            min_feature_mm: min_feature,
        }));
    }
    let mut warnings = Vec::new();
    for f in &faces {
        let r = &f.report;
        if r.final_fraction > 0.98 {
            warnings.push(Warning {
                message: format!(
                    "the {} face is stiff almost everywhere ({:.1} % of the texture zone): one patch covers it",
                    f.face.name(),
                    100.0 * r.final_fraction
                ),
                remedy: "check the texture (pattern/*.png); a texture needs soft channels to work".into(),
            });
        }
        if (r.final_fraction - r.raster_fraction).abs() > 0.05 && r.raster_fraction > 0.0 {
            warnings.push(Warning {
                message: format!(
                    "cleaning the {} face for the laser changed its stiff fraction from {:.3} to {:.3}",
                    f.face.name(),
                    r.raster_fraction,
                    r.final_fraction
                ),
                remedy: "the pitch is close to the smallest feature; raise `pattern.pitch_mm`".into(),
            });
        }
    }
    let layout = layout::sheet_layout(&plan.shape, &faces, &s.cam);
    let laser = wants_laser.then(|| {
        let job = laser::laser_job(&layout, plan.machines.laser.kerf_mm, s.cam.chord_tolerance_mm);
        let drawing = laser::laser_drawing(&plan.name, &layout, &job);
        LaserOutcome { job, drawing }
    });
    let press = wants_press.then(|| PressOutcome {
        drawing: layout::press_drawing(&plan.name, &layout, &plan.machines),
        record: layout::process_record(&plan.name, &layout, &plan.machines, s.sheet.seal_band_mm),
    });
    if wants_press {
        let longest = layout.seams.iter().filter(|m| m.straight).map(|m| m.length_mm).fold(0.0, f64::max);
        if longest > plan.machines.sealer.bar_length_mm {
            warnings.push(Warning {
                message: format!(
                    "the longest seam ({longest:.0} mm) is longer than the sealer bar ({:.0} mm)",
                    plan.machines.sealer.bar_length_mm
                ),
                remedy: "seal it in overlapping passes (the process record gives the count)".into(),
            });
        }
    }
    Ok(Some(CamOutcome { faces, layout, laser, press, warnings }))
}
