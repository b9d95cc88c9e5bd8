//! Numerical homogenisation of grown textures: the membrane stiffness a Turing texture actually
//! has, against its orientation strength, as a [`TextureLaw`] for the continuous model
//! (`materials.micromechanics = "texture"`).
//!
//! Eq 7's rule of mixtures is the Voigt bound along the fibres: it assumes stiff fibres that run
//! the whole sheet. A Turing texture's patches are finite and meet end to end across soft gaps,
//! so along its fibre direction it is far softer than that. This module measures it:
//!
//! 1. **Cell.** A texture is grown by the pattern stage itself ([`crate::pattern::generate`],
//!    the scene's pitch, grid, model and seed) from the uniform field `a = s e1 e1` on a square
//!    of `periods` pitches with the stage's no-flux edges. Its even reflection across two edges
//!    is a solution of the same discrete equations on the torus (the field at angle 0 is
//!    symmetric under both reflections), so the reflected square of `2 periods` pitches is a
//!    periodic cell of a texture grown exactly as the sheet's is.
//!    A cell's stiffness along the fibres depends on where its stripes end, so `seeds` textures
//!    are grown per strength and their stiffnesses averaged.
//! 2. **Phases.** The cell is sampled `supersample` times per grid cell along each axis, stiff
//!    where the bilinear level set is positive (the rule of the textured pillow,
//!    [`crate::fem::pillow`]); the phases are the textured pillow's isotropic stiff laminate and
//!    soft base.
//! 3. **Periodic problem.** Bilinear plane-stress elements on the sampled pixels, periodic
//!    fluctuations `w` (one node held against translation), for each of the three unit
//!    macroscopic strains `E`: `K w = -f(E)`, one sparse Cholesky factorisation for the three.
//!    The mean stress gives `C_eff = d<S>/dE` column by column (Hill's average: the mean strain is
//!    `E` exactly because `w` is periodic).
//! 4. **Law.** Repeated at each strength of [`CellSettings::strengths`]; the fibre-frame
//!    `[Q11, Q22, Q12, Q66]` of each is the table that [`TextureLaw`] interpolates and turns to
//!    any fibre angle (the reaction-diffusion model is invariant under rotation, so one angle
//!    suffices).
//!
//! By the reflection symmetry the cell is orthotropic in its axes: `Q16` and `Q26` vanish up to
//! round-off and are reported ([`StrengthReport::shear_coupling`]) as a check.
//!
//! With `[homogenise.calibration]` the law also gets a fibre efficiency measured on textured
//! pillows of the scene's chamber ([`calibrate`]): what a periodic cell cannot see of a chamber
//! a few pitches wide.

pub mod calibrate;

use std::time::Instant;

use faer::Mat;
use faer::Side;
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::field::{Face, FaceField, Tensor2};
use crate::geom::RectMm;
use crate::material::{MaterialPair, Q3, TextureLaw, isotropic_q};
use crate::pattern::{FaceJob, PatternError, PatternSettings, TextureSource, generate};
use crate::progress::{Progress, Silent};

/// Version of the homogenisation; part of its cache key.
pub const HOMOGENISE_ALGORITHM: u32 = 1;

/// How the texture law is measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CellSettings {
    /// Side of the grown square in pitches; the periodic cell is twice that. Default 8.
    pub periods: f64,
    /// Samples per pattern cell along each axis. Default 2.
    pub supersample: usize,
    /// Textures grown per strength (seeds `pattern.seed`, `+1`, ...), their stiffnesses averaged:
    /// a cell's stiffness along the fibres depends on where its stripes end. Default 2.
    pub seeds: usize,
    /// Orientation strengths measured, ascending from 0 to 1. Default 0, 0.1, 0.25, 0.5, 0.75, 1.
    pub strengths: Vec<f64>,
    /// The fibre efficiency measured on the scene's pillows (none without the table).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibration: Option<calibrate::CalibrationSettings>,
}

impl Default for CellSettings {
    fn default() -> Self {
        Self {
            periods: 8.0,
            supersample: 2,
            seeds: 2,
            strengths: vec![0.0, 0.1, 0.25, 0.5, 0.75, 1.0],
            calibration: None,
        }
    }
}

/// The homogenisation could not produce a law.
#[derive(Debug, thiserror::Error)]
pub enum HomogeniseError {
    #[error("growing the texture law's cell at strength {strength}: {source}")]
    Pattern { strength: f64, source: PatternError },
    #[error("`homogenise.{field}` {why}. Fix: leave `[homogenise]` out to use the defaults")]
    Settings { field: &'static str, why: String },
    #[error("the texture law's cell problem failed at strength {strength}: {why}")]
    Solve { strength: f64, why: String },
    #[error(
        "the texture law's fibre efficiency at {angle_deg} degrees could not be measured: {why}. Fix: leave \
         `[homogenise.calibration]` out, or lower its `pressure_kpa`"
    )]
    Calibration { angle_deg: f64, why: String },
}

/// A periodic two-phase pixel image.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub nx: usize,
    pub ny: usize,
    /// Pixel size, mm.
    pub hx: f64,
    pub hy: f64,
    /// Row-major, x fastest.
    pub stiff: Vec<bool>,
}

impl Cell {
    /// Share of stiff pixels.
    pub fn stiff_share(&self) -> f64 {
        self.stiff.iter().filter(|&&b| b).count() as f64 / self.stiff.len().max(1) as f64
    }
}

/// What one strength's cell gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrengthReport {
    pub strength: f64,
    /// Effective plane-stress stiffness in the cell's axes (MPa, engineering shear).
    pub q: Q3,
    /// `max(|Q16|, |Q26|) / Q11`: zero by the cell's symmetry, up to round-off.
    pub shear_coupling: f64,
    pub stiff_share: f64,
    /// The longest reaction-diffusion run's simulated time and whether every run settled.
    pub simulated_time: f64,
    pub settled: bool,
    pub dofs: usize,
}

/// The law and how it was measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LawReport {
    pub cell_mm: f64,
    pub pixels: usize,
    pub strengths: Vec<StrengthReport>,
    /// The rule of mixtures' stiffness along and across the fibre at strength 1, MPa (eq 7 at the
    /// same stiff fraction), for comparison.
    pub rule_of_mixtures: [f64; 2],
    /// The fibre efficiency's measurement, when the scene asked for it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<calibrate::CalibrationReport>,
    /// Wall time, seconds (not part of any output file).
    #[serde(skip)]
    pub seconds: f64,
}

impl CellSettings {
    /// Checks the settings, naming the field.
    pub fn check(&self) -> Result<(), HomogeniseError> {
        let bad = |field, why| Err(HomogeniseError::Settings { field, why });
        if !(self.periods.is_finite() && (2.0..=20.0).contains(&self.periods)) {
            return bad("periods", format!("is {}, outside 2..20", self.periods));
        }
        if !(1..=8).contains(&self.seeds) {
            return bad("seeds", format!("is {}, outside 1..8", self.seeds));
        }
        if !(1..=4).contains(&self.supersample) {
            return bad("supersample", format!("is {}, outside 1..4", self.supersample));
        }
        let s = &self.strengths;
        if s.len() < 2 || s[0] != 0.0 || s[s.len() - 1] != 1.0 || s.windows(2).any(|w| w[1] <= w[0]) {
            return bad("strengths", format!("is {s:?}: it must ascend from 0 to 1 with at least two values"));
        }
        if let Some(c) = &self.calibration {
            c.check()?;
        }
        Ok(())
    }
}

/// Grows the periodic cell of a texture at strength `s` (see the module docs).
pub fn grow_cell(
    pattern: &PatternSettings,
    cell: &CellSettings,
    s: f64,
    progress: &dyn Progress,
) -> Result<(Cell, f64, bool), HomogeniseError> {
    let side = cell.periods * pattern.pitch_mm;
    let source = TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(0.0, s)));
    let job = FaceJob {
        face: Face::Top,
        source: &source,
        zone: RectMm { x0: 0.0, y0: 0.0, x1: side, y1: side },
        valve: None,
        mask: None,
        settings: pattern,
    };
    let (p, _) = generate(&job, "texture-law-cell", progress)
        .map_err(|source| HomogeniseError::Pattern { strength: s, source })?;
    let g = p.grid;
    let (mx, my) = (2 * g.nx, 2 * g.ny);
    // the even reflection: cell-centred values mirrored across x = side and y = side
    let refl = |i: usize, n: usize| if i < n { i } else { 2 * n - 1 - i };
    let level = |i: usize, j: usize| -> f64 {
        let (i, j) = (refl(i % mx, g.nx), refl(j % my, g.ny));
        f64::from(p.u[j * g.nx + i]) - f64::from(p.threshold)
    };
    let k = cell.supersample;
    let (nx, ny) = (mx * k, my * k);
    let mut stiff = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        // position in cell-centre coordinates (periodic bilinear interpolation)
        let t = (j as f64 + 0.5) / k as f64 - 0.5;
        let (j0, ft) = (t.floor(), t - t.floor());
        let j0 = (j0 as isize).rem_euclid(my as isize) as usize;
        for i in 0..nx {
            let sx = (i as f64 + 0.5) / k as f64 - 0.5;
            let (i0, fs) = (sx.floor(), sx - sx.floor());
            let i0 = (i0 as isize).rem_euclid(mx as isize) as usize;
            let v = (1.0 - ft) * ((1.0 - fs) * level(i0, j0) + fs * level(i0 + 1, j0))
                + ft * ((1.0 - fs) * level(i0, j0 + 1) + fs * level(i0 + 1, j0 + 1));
            stiff.push(v > 0.0);
        }
    }
    let run = p.run.as_ref();
    Ok((
        Cell { nx, ny, hx: g.hx / k as f64, hy: g.hy / k as f64, stiff },
        run.map_or(0.0, |r| r.simulated_time),
        run.is_some_and(|r| r.settled),
    ))
}

type B = SMatrix<f64, 3, 8>;

/// The strain-displacement matrices of a bilinear `hx` x `hy` element at its 2 x 2 Gauss points
/// (nodes counter-clockwise from the lower left; dofs x, y per node).
fn gauss_b(hx: f64, hy: f64) -> [B; 4] {
    let g = 1.0 / 3f64.sqrt();
    let pts = [(-g, -g), (g, -g), (g, g), (-g, g)];
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    pts.map(|(xi, eta)| {
        let mut b = B::zeros();
        for (a, &(ca, da)) in corners.iter().enumerate() {
            let dx = 0.25 * ca * (1.0 + da * eta) * 2.0 / hx;
            let dy = 0.25 * da * (1.0 + ca * xi) * 2.0 / hy;
            b[(0, 2 * a)] = dx;
            b[(1, 2 * a + 1)] = dy;
            b[(2, 2 * a)] = dy;
            b[(2, 2 * a + 1)] = dx;
        }
        b
    })
}

/// The effective plane-stress stiffness of the periodic `cell` with phases `qs` (stiff) and `qm`.
pub fn effective_q(cell: &Cell, qs: &Q3, qm: &Q3) -> Result<Q3, String> {
    let (nx, ny) = (cell.nx, cell.ny);
    if nx < 2 || ny < 2 || cell.stiff.len() != nx * ny {
        return Err(format!("a {nx} x {ny} cell is too small"));
    }
    let bs = gauss_b(cell.hx, cell.hy);
    let w = 0.25 * cell.hx * cell.hy;
    let qm3 = |q: &Q3| SMatrix::<f64, 3, 3>::from_fn(|i, j| q[i][j]);
    let phases = [qm3(qm), qm3(qs)];
    let ke = phases.map(|q| bs.iter().fold(SMatrix::<f64, 8, 8>::zeros(), |acc, b| acc + b.transpose() * q * b * w));
    let bint: B = bs.iter().fold(B::zeros(), |acc, b| acc + b * w);
    // an element's load for the three unit strains, f = -int B^T Q E, per phase
    let loads = phases.map(|q| -(bint.transpose() * q));
    let node = |i: usize, j: usize| (j % ny) * nx + (i % nx);
    let elem_nodes = |i: usize, j: usize| [node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)];
    // node 0 is held: dof d of the others is d - 2
    let n = 2 * nx * ny - 2;
    let dof = |nd: usize, c: usize| (2 * nd + c).checked_sub(2);
    let mut trips = Vec::with_capacity(64 * nx * ny);
    let mut rhs = Mat::<f64>::zeros(n, 3);
    for j in 0..ny {
        for i in 0..nx {
            let p = usize::from(cell.stiff[j * nx + i]);
            let nodes = elem_nodes(i, j);
            let (k, f) = (&ke[p], &loads[p]);
            for a in 0..8 {
                let Some(r) = dof(nodes[a / 2], a % 2) else { continue };
                for e in 0..3 {
                    rhs[(r, e)] += f[(a, e)];
                }
                for b in 0..8 {
                    if let Some(c) = dof(nodes[b / 2], b % 2)
                        && c <= r
                    {
                        trips.push(Triplet::new(r, c, k[(a, b)]));
                    }
                }
            }
        }
    }
    let k = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trips).map_err(|e| format!("{e:?}"))?;
    let llt =
        k.sp_cholesky(Side::Lower).map_err(|e| format!("the cell's stiffness is not positive definite ({e:?})"))?;
    llt.solve_in_place(rhs.as_mut());
    if (0..n).any(|i| (0..3).any(|e| !rhs[(i, e)].is_finite())) {
        return Err("the cell's solution is not finite".into());
    }
    // the mean stress of each unit strain
    let area = nx as f64 * cell.hx * ny as f64 * cell.hy;
    let mut q = [[0.0; 3]; 3];
    for j in 0..ny {
        for i in 0..nx {
            let p = usize::from(cell.stiff[j * nx + i]);
            let nodes = elem_nodes(i, j);
            for e in 0..3 {
                let ue = SVector::<f64, 8>::from_fn(|a, _| dof(nodes[a / 2], a % 2).map_or(0.0, |d| rhs[(d, e)]));
                let mut strain = bint * ue;
                strain[e] += cell.hx * cell.hy;
                let stress = phases[p] * strain;
                for r in 0..3 {
                    q[r][e] += stress[r] / area;
                }
            }
        }
    }
    // symmetrise round-off
    Ok(std::array::from_fn(|i| std::array::from_fn(|j| 0.5 * (q[i][j] + q[j][i]))))
}

/// The textured pillow's two phases: the stiff laminate and the soft base, isotropic, in a shell
/// of the base's thickness.
pub fn phases(m: &MaterialPair) -> (Q3, Q3) {
    (
        isotropic_q(m.stiff_modulus(), m.stiff.poisson_ratio),
        isotropic_q(m.soft.youngs_modulus_mpa, m.soft.poisson_ratio),
    )
}

/// Measures the texture law of `pattern` and `materials` (see the module docs).
pub fn texture_law(
    pattern: &PatternSettings,
    materials: &MaterialPair,
    cell: &CellSettings,
    progress: &dyn Progress,
) -> Result<(TextureLaw, LawReport), HomogeniseError> {
    cell.check()?;
    let t0 = Instant::now();
    let (qs, qm) = phases(materials);
    progress.begin("texture law", cell.strengths.len() as u64);
    let mut reports = Vec::new();
    let mut pixels = 0;
    for (k, &s) in cell.strengths.iter().enumerate() {
        let mut q = [[0.0; 3]; 3];
        let (mut time, mut settled, mut share, mut dofs) = (0.0f64, true, 0.0, 0);
        for seed in 0..cell.seeds {
            let ps = PatternSettings { seed: pattern.seed.wrapping_add(seed as u64), ..pattern.clone() };
            let (c, t, set) = grow_cell(&ps, cell, s, &Silent)?;
            pixels = c.stiff.len();
            let qk = effective_q(&c, &qs, &qm).map_err(|why| HomogeniseError::Solve { strength: s, why })?;
            let w = 1.0 / cell.seeds as f64;
            for i in 0..3 {
                for j in 0..3 {
                    q[i][j] += w * qk[i][j];
                }
            }
            time = time.max(t);
            settled &= set;
            share += w * c.stiff_share();
            dofs = 2 * c.stiff.len() - 2;
        }
        let shear_coupling = q[0][2].abs().max(q[1][2].abs()) / q[0][0].abs().max(1e-300);
        progress.set(
            k as u64 + 1,
            &format!("strength {s:.2}: Q11 {:.1}, Q22 {:.1}, Q66 {:.1} MPa", q[0][0], q[1][1], q[2][2]),
        );
        reports.push(StrengthReport {
            strength: s,
            q,
            shear_coupling,
            stiff_share: share,
            simulated_time: time,
            settled,
            dofs,
        });
    }
    progress.finish();
    let law = TextureLaw {
        strengths: cell.strengths.clone(),
        q: reports.iter().map(|r| [r.q[0][0], r.q[1][1], r.q[0][1], r.q[2][2]]).collect(),
        efficiency: None,
    };
    law.check().map_err(|why| HomogeniseError::Solve { strength: 1.0, why })?;
    let rom = materials.law(materials.stiff_fraction).q(&Tensor2::from_angle(0.0, 1.0));
    Ok((
        law,
        LawReport {
            cell_mm: 2.0 * cell.periods * pattern.pitch_mm,
            pixels,
            strengths: reports,
            rule_of_mixtures: [rom[0][0], rom[1][1]],
            calibration: None,
            seconds: t0.elapsed().as_secs_f64(),
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::laminate_q;

    #[test]
    fn a_uniform_cell_is_its_material() {
        let q = isotropic_q(100.0, 0.3);
        let cell = Cell { nx: 6, ny: 5, hx: 0.7, hy: 0.4, stiff: vec![true; 30] };
        let e = effective_q(&cell, &q, &isotropic_q(1.0, 0.49)).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                assert!((e[i][j] - q[i][j]).abs() < 1e-9 * q[0][0], "{e:?}");
            }
        }
    }

    #[test]
    fn layers_give_the_exact_laminate() {
        // stripes along x, two rows stiff, three soft: the bilinear field holds the exact
        // piecewise-constant strain, so the cell is the laminate's stiffness to round-off
        let (qs, qm) = (isotropic_q(3500.0, 0.3), isotropic_q(10.0, 0.49));
        let (nx, ny) = (4, 10);
        let stiff: Vec<bool> = (0..nx * ny).map(|k| (k / nx) % 5 < 2).collect();
        let cell = Cell { nx, ny, hx: 1.0, hy: 0.5, stiff };
        let e = effective_q(&cell, &qs, &qm).unwrap();
        let want = laminate_q(&qs, &qm, 0.4, 0.0);
        for i in 0..3 {
            for j in 0..3 {
                assert!((e[i][j] - want[i][j]).abs() < 1e-8 * want[0][0], "({i},{j}) {e:?} vs {want:?}");
            }
        }
        // and turned a quarter turn (layers along y) it is the laminate at 90 degrees
        let stiff: Vec<bool> = (0..ny * nx).map(|k| (k % ny) % 5 < 2).collect();
        let cell = Cell { nx: ny, ny: nx, hx: 0.5, hy: 1.0, stiff };
        let e = effective_q(&cell, &qs, &qm).unwrap();
        let want = laminate_q(&qs, &qm, 0.4, std::f64::consts::FRAC_PI_2);
        for i in 0..3 {
            for j in 0..3 {
                assert!((e[i][j] - want[i][j]).abs() < 1e-8 * want[0][0], "({i},{j}) {e:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn an_inclusion_lies_between_the_bounds() {
        // a square stiff inclusion: between Reuss and Voigt, and symmetric in x and y
        let (qs, qm) = (isotropic_q(1000.0, 0.3), isotropic_q(10.0, 0.45));
        let n = 12;
        let stiff: Vec<bool> = (0..n * n).map(|k| (3..9).contains(&(k % n)) && (3..9).contains(&(k / n))).collect();
        let cell = Cell { nx: n, ny: n, hx: 1.0, hy: 1.0, stiff };
        let e = effective_q(&cell, &qs, &qm).unwrap();
        let phi = cell.stiff_share();
        let voigt = phi * qs[0][0] + (1.0 - phi) * qm[0][0];
        assert!(e[0][0] < voigt && e[0][0] > qm[0][0], "{e:?}");
        assert!((e[0][0] - e[1][1]).abs() < 1e-9 * e[0][0] && e[0][2].abs() < 1e-9 * e[0][0]);
    }

    #[test]
    fn bad_settings_are_refused() {
        let c = CellSettings { strengths: vec![0.0, 0.5], ..Default::default() };
        assert!(c.check().unwrap_err().to_string().contains("strengths"));
        let c = CellSettings { periods: 1.0, ..Default::default() };
        assert!(c.check().unwrap_err().to_string().contains("periods"));
        let bad = |c: calibrate::CalibrationSettings| {
            CellSettings { calibration: Some(c), ..Default::default() }.check().unwrap_err().to_string()
        };
        let d = calibrate::CalibrationSettings::default;
        assert!(bad(calibrate::CalibrationSettings { angles_deg: vec![], ..d() }).contains("calibration.angles_deg"));
        assert!(bad(calibrate::CalibrationSettings { angles_deg: vec![f64::NAN], ..d() }).contains("angles_deg"));
        assert!(bad(calibrate::CalibrationSettings { length_mm: 5.0, ..d() }).contains("calibration.length_mm"));
        assert!(bad(calibrate::CalibrationSettings { pressure_kpa: Some(0.0), ..d() }).contains("pressure_kpa"));
        assert!(CellSettings { calibration: Some(d()), ..Default::default() }.check().is_ok());
    }
}
