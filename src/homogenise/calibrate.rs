//! The texture law's fibre efficiency, measured on textured pillows of the scene's own chamber
//! (`[homogenise.calibration]`).
//!
//! A periodic cell measures an unbounded texture. On a pillow the texture's patches cross a
//! chamber a few pitches wide and end at its seams; uniform +-theta textures as cut twist less
//! than the cell's law says, by a factor that grows with the angle to the chamber's axis (1.0 at
//! 30 degrees to 2.1 at 75 on the samples' 30 mm chamber; BENCHMARKS.md, "The twist against the
//! fibre angle"). Exact stripes, a finer pitch and a finer mesh do not close it, while a softer
//! fibre in the continuous model does, and the softening measured on a 150 mm pillow carries
//! over to the 300 mm sample. So the correction is measured, for each angle `theta` of
//! [`CalibrationSettings::angles_deg`], as the efficiency `eta` by which the continuous model's
//! fibre must be scaled ([`crate::material::FibreEfficiency`]) to do what the texture does:
//!
//! 1. **Textured pillow.** The pattern stage grows the Turing texture of the uniform field at
//!    `+theta` (top face) and `-theta` (bottom) at strength 1 on a pillow of the scene's width,
//!    seal band, materials and pitch, [`CalibrationSettings::length_mm`] long, without a valve,
//!    held at its start; it is solved as cut at the pressure, on a mesh of pitch / 2 refined to
//!    pitch / 8 at the patches' edges (the finest of verify's coarser triple, within 0.3 % of
//!    the default meshes' twist on samples/twist-stripes.toml).
//! 2. **Measure.** The twist, or at 0 and 90 degrees (where a +-theta pillow does not twist) the
//!    free end's axial shortening.
//! 3. **Efficiency.** The continuous pillow (the scene's mesh) with the law's fibre scaled by a
//!    constant `eta`. Where the cell's law (`eta` = 1) is within [`CalibrationSettings::tolerance`]
//!    of the texture, the textured pillow's own mesh error, it stays: a measure that hardly
//!    moves with the fibre (the shortening at 0 degrees, the twist at 30) would otherwise be
//!    matched by an extreme `eta` that every other response pays for. Else `ln eta` is stepped
//!    by 1 from 0 toward the textured measure until the difference changes sign, then the root
//!    is refined by the Illinois variant of regula falsi to a tenth of the tolerance. Where no
//!    step within `eta` in [`ETA_MIN`, `ETA_MAX`] brackets it, the closest is kept and the
//!    report says so.
//!
//! The angles are independent and run two at a time on rayon's pool; each one's arithmetic does
//! not depend on the threads.

use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::HomogeniseError;
use crate::fem::SolverSettings;
use crate::fem::measures::{Measures, measure};
use crate::fem::pillow::{FaceDesign, PillowSpec, build};
use crate::field::{Face, FaceField, Tensor2};
use crate::material::{FibreEfficiency, TextureLaw};
use crate::pattern::{FaceJob, PatternSettings, TextureSource, generate};
use crate::progress::{Progress, Silent};

/// The efficiencies the search stays within.
pub const ETA_MIN: f64 = 2e-3;
pub const ETA_MAX: f64 = 4.0;

/// How the fibre efficiency is measured (`[homogenise.calibration]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationSettings {
    /// Fibre angles to the sheet's x axis, degrees, each in [0, 90]. Default 0, 30, 40, 45, 50,
    /// 55, 60, 75, 90: dense where the textured twist peaks, since an optimiser seeks out the
    /// angles between the measured ones where the interpolated law is kindest (with 0, 30, 45,
    /// 60, 90 the twist sample's texture kept 89-92 % of its design, with these 95-98 %).
    pub angles_deg: Vec<f64>,
    /// Length of the calibration pillows, mm (the sheet's when that is shorter). Default 150.
    pub length_mm: f64,
    /// The pressure, kPa. Default: the middle of the simulation's pressures.
    pub pressure_kpa: Option<f64>,
    /// A difference between the cell's law and the texture below this share of the textured
    /// measure is left uncorrected (`eta` = 1). Default 0.03, the estimated mesh error of the
    /// textured pillows' mesh (BENCHMARKS.md, "The samples with this version's model").
    pub tolerance: f64,
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        Self {
            angles_deg: vec![0.0, 30.0, 40.0, 45.0, 50.0, 55.0, 60.0, 75.0, 90.0],
            length_mm: 150.0,
            pressure_kpa: None,
            tolerance: 0.03,
        }
    }
}

impl CalibrationSettings {
    /// Checks the settings, naming the field (under `homogenise.calibration`).
    pub fn check(&self) -> Result<(), HomogeniseError> {
        let bad = |field, why| Err(HomogeniseError::Settings { field, why });
        let a = &self.angles_deg;
        if a.is_empty() || a.len() > 19 || a.iter().any(|v| !(v.is_finite() && (0.0..=90.0).contains(v))) {
            return bad("calibration.angles_deg", format!("is {a:?}: give 1 to 19 angles, each from 0 to 90 degrees"));
        }
        let mut sorted = a.clone();
        sorted.sort_by(f64::total_cmp);
        if sorted.windows(2).any(|w| w[1] - w[0] < 1.0) {
            return bad("calibration.angles_deg", format!("is {a:?}: the angles must differ by at least a degree"));
        }
        if !(self.length_mm.is_finite() && (20.0..=2000.0).contains(&self.length_mm)) {
            return bad("calibration.length_mm", format!("is {}, outside 20..2000 mm", self.length_mm));
        }
        if !(self.tolerance.is_finite() && (1e-3..=0.5).contains(&self.tolerance)) {
            return bad("calibration.tolerance", format!("is {}, outside 0.001..0.5", self.tolerance));
        }
        if let Some(p) = self.pressure_kpa
            && !(p.is_finite() && p > 0.0 && p <= 2000.0)
        {
            return bad("calibration.pressure_kpa", format!("is {p}, outside (0, 2000] kPa"));
        }
        Ok(())
    }
}

/// The calibration pillow and how it is solved, from the scene.
#[derive(Debug, Clone)]
pub struct CalibrationPillow {
    /// The pillow: the calibration length, no valve, held at its start, the scene's mesh and
    /// model; its materials' texture law is replaced by each trial's.
    pub spec: PillowSpec,
    pub pattern: PatternSettings,
    /// The continuous pillows' solver, and the textured one's (nonlinear elimination).
    pub solver: SolverSettings,
    pub textured_solver: SolverSettings,
    pub pressure_kpa: f64,
}

/// Which measure an angle is calibrated on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CalibrationMeasure {
    /// Twist angle, degrees.
    Twist,
    /// Free end's axial shortening, mm.
    Shortening,
}

impl CalibrationMeasure {
    fn of(self, m: &Measures) -> f64 {
        match self {
            CalibrationMeasure::Twist => m.twist_deg,
            CalibrationMeasure::Shortening => m.axial_shortening_mm,
        }
    }
}

/// What one angle gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AngleReport {
    pub angle_deg: f64,
    pub measure: CalibrationMeasure,
    /// The texture as cut.
    pub textured: f64,
    /// The continuous pillow with the cell's law (eta = 1).
    pub law: f64,
    /// The continuous pillow with the efficiency found.
    pub calibrated: f64,
    pub eta: f64,
    /// Whether a sign change bracketed the efficiency (else the closest trial is kept).
    pub bracketed: bool,
    /// Continuous solves the search took.
    pub solves: usize,
    pub textured_dofs: usize,
    pub textured_newton_iterations: usize,
    /// The textured pillow's stiff area share on each face.
    pub stiff_share: [f64; 2],
}

/// The calibration and how it was measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationReport {
    pub length_mm: f64,
    pub width_mm: f64,
    pub pressure_kpa: f64,
    pub textured_mesh_mm: [f64; 2],
    pub angles: Vec<AngleReport>,
    /// Wall time, seconds (not part of any output file).
    #[serde(skip)]
    pub seconds: f64,
}

/// The pillow's measures at the one pressure.
fn solve_one(
    spec: &PillowSpec,
    top: &FaceDesign,
    bottom: &FaceDesign,
    solver: &SolverSettings,
    p: f64,
) -> Result<(Measures, usize, usize), String> {
    let (mut model, start) = build(spec, top, bottom).map_err(|e| e.to_string())?;
    let dofs = model.dofs();
    let (eqs, report) = model.solve(&[p], solver, &start, &Silent).map_err(|(e, _)| e.to_string())?;
    let e = eqs.last().ok_or("no equilibrium")?;
    Ok((measure(&model.mesh, &e.x, e.p_kpa, e.volume), dofs, report.newton_iterations))
}

/// Stiff area share of a pattern's active cells.
fn share(p: &crate::pattern::FacePattern) -> f64 {
    let active = p.active.iter().filter(|&&a| a != 0).count().max(1);
    p.stiff.iter().zip(&p.active).filter(|(s, a)| **s != 0 && **a != 0).count() as f64 / active as f64
}

/// Calibrates one angle (module docs).
fn one_angle(
    c: &CalibrationPillow,
    settings: &CalibrationSettings,
    law: &TextureLaw,
    soft_q11: f64,
    deg: f64,
) -> Result<AngleReport, HomogeniseError> {
    let fail = |why: String| HomogeniseError::Calibration { angle_deg: deg, why };
    let theta = deg.to_radians();
    let measure =
        if (2.0 * theta).sin().abs() > 0.1 { CalibrationMeasure::Twist } else { CalibrationMeasure::Shortening };
    let fields =
        [FaceField::Uniform(Tensor2::from_angle(theta, 1.0)), FaceField::Uniform(Tensor2::from_angle(-theta, 1.0))];
    let grow = |face: Face, field: &FaceField| {
        let source = TextureSource::Turing(field.clone());
        let job = FaceJob { face, source: &source, zone: c.spec.zone, valve: None, mask: None, settings: &c.pattern };
        generate(&job, "calibration", &Silent).map(|(p, _)| p).map_err(|e| fail(e.to_string()))
    };
    let (top, bottom) = (grow(Face::Top, &fields[0])?, grow(Face::Bottom, &fields[1])?);
    let pitch = c.pattern.pitch_mm;
    let tex_spec = PillowSpec { mesh_size_mm: 0.5 * pitch, texture_edge_mm: Some(0.125 * pitch), ..c.spec.clone() };
    let (m, dofs, newton) = solve_one(
        &tex_spec,
        &FaceDesign::Texture(&top),
        &FaceDesign::Texture(&bottom),
        &c.textured_solver,
        c.pressure_kpa,
    )
    .map_err(|why| fail(format!("the textured pillow: {why}")))?;
    let target = measure.of(&m);
    let vf = c.spec.materials.stiff_fraction;
    let mut solves = 0;
    let mut continuous = |ln_eta: f64| -> Result<f64, HomogeniseError> {
        solves += 1;
        let trial = TextureLaw { efficiency: Some(FibreEfficiency::constant(ln_eta.exp(), soft_q11)), ..law.clone() };
        let materials =
            crate::material::MaterialPair { texture_law: Some(Arc::new(trial)), ..c.spec.materials.clone() };
        let spec = PillowSpec { materials, texture_edge_mm: None, ..c.spec.clone() };
        let [t, b] = [0, 1].map(|k| FaceDesign::Continuous { field: &fields[k], vf });
        solve_one(&spec, &t, &b, &c.solver, c.pressure_kpa)
            .map(|(m, _, _)| measure.of(&m))
            .map_err(|why| fail(format!("the continuous pillow at eta {:.4}: {why}", ln_eta.exp())))
    };
    // differences within the textured pillow's own error are left alone; a correction is
    // refined to a tenth of that
    let tol = 0.1 * settings.tolerance * target.abs().max(1e-3);
    let (lo, hi) = (ETA_MIN.ln(), ETA_MAX.ln());
    let law_value = continuous(0.0)?;
    let g0 = law_value - target;
    let mut best: (f64, f64) = (0.0, law_value);
    let mut bracket = None;
    if g0.abs() > 10.0 * tol {
        // the measure grows with the fibre's stiffness where it matters: step toward the target
        // first, then the other way
        let first: f64 = if g0 > 0.0 { -1.0 } else { 1.0 };
        'dirs: for dir in [first, -first] {
            let (mut u0, mut ga): (f64, f64) = (0.0, g0);
            loop {
                let u = (u0 + dir).clamp(lo, hi);
                if (u - u0).abs() < 1e-9 {
                    break;
                }
                let v = continuous(u)?;
                let g = v - target;
                if g.abs() < (best.1 - target).abs() {
                    best = (u, v);
                }
                if g.signum() != ga.signum() || g.abs() <= tol {
                    bracket = Some(((u0, ga), (u, g)));
                    break 'dirs;
                }
                (u0, ga) = (u, g);
            }
        }
    }
    let mut bracketed = g0.abs() <= 10.0 * tol;
    if let Some(((mut a, mut ga), (mut b, mut gb))) = bracket {
        bracketed = true;
        // Illinois regula falsi in ln eta
        let mut side = 0i8;
        for _ in 0..8 {
            if gb.abs() <= tol || (gb - ga).abs() < 1e-12 * gb.abs().max(1e-12) {
                break;
            }
            let u = b - gb * (b - a) / (gb - ga);
            let v = continuous(u)?;
            let g = v - target;
            if g.abs() < (best.1 - target).abs() {
                best = (u, v);
            }
            if g.signum() == gb.signum() {
                // the new point replaces b; a stays: halve a's weight when it stayed twice
                if side == -1 {
                    ga *= 0.5;
                }
                side = -1;
            } else {
                (a, ga) = (b, gb);
                side = 1;
            }
            (b, gb) = (u, g);
        }
    }
    Ok(AngleReport {
        angle_deg: deg,
        measure,
        textured: target,
        law: law_value,
        calibrated: best.1,
        eta: best.0.exp(),
        bracketed,
        solves,
        textured_dofs: dofs,
        textured_newton_iterations: newton,
        stiff_share: [share(&top), share(&bottom)],
    })
}

/// Measures the fibre efficiency of `law` on `pillow` at the settings' angles (module docs).
pub fn calibrate(
    pillow: &CalibrationPillow,
    law: &TextureLaw,
    settings: &CalibrationSettings,
    progress: &dyn Progress,
) -> Result<(FibreEfficiency, CalibrationReport), HomogeniseError> {
    let t0 = Instant::now();
    let m = &pillow.spec.materials;
    let nu = m.soft.poisson_ratio;
    let soft_q11 = m.soft.youngs_modulus_mpa / (1.0 - nu * nu);
    let angles_deg = &settings.angles_deg;
    progress.begin("fibre efficiency", angles_deg.len() as u64);
    let done = std::sync::atomic::AtomicU64::new(0);
    let mut angles: Vec<AngleReport> = angles_deg
        .par_iter()
        .with_max_len(1)
        .map(|&deg| {
            let r = one_angle(pillow, settings, law, soft_q11, deg);
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if let Ok(a) = &r {
                progress.set(k, &format!("{:.0} deg: eta {:.4} ({} solves)", a.angle_deg, a.eta, a.solves));
            }
            r
        })
        .collect::<Result<_, _>>()?;
    progress.finish();
    // ascending in cos 2 theta: from 90 degrees to 0
    angles.sort_by(|a, b| b.angle_deg.total_cmp(&a.angle_deg));
    let efficiency = FibreEfficiency {
        cos2: angles.iter().map(|a| (2.0 * a.angle_deg.to_radians()).cos()).collect(),
        ln_eta: angles.iter().map(|a| a.eta.ln()).collect(),
        soft_q11,
    };
    efficiency.check().map_err(|why| HomogeniseError::Calibration { angle_deg: f64::NAN, why })?;
    angles.reverse();
    let pitch = pillow.pattern.pitch_mm;
    Ok((
        efficiency,
        CalibrationReport {
            length_mm: pillow.spec.length_mm,
            width_mm: pillow.spec.width_mm,
            pressure_kpa: pillow.pressure_kpa,
            textured_mesh_mm: [0.5 * pitch, 0.125 * pitch],
            angles,
            seconds: t0.elapsed().as_secs_f64(),
        },
    ))
}
