//! The Turing-pattern stage: from a face's orientation field to a binarised texture.
//!
//! [`generate`] takes a [`FaceJob`] (the texture zone, the source and the settings) and returns a
//! [`FacePattern`]: a level-set field `u` on a regular grid with its threshold, the binary
//! stiff/soft map (stiff where `u > threshold`), the orientation tensor per cell, quality metrics
//! and a run summary. Three sources:
//!
//! * **Turing** — anisotropic reaction-diffusion ([`model`], [`stepper`]) from seeded noise, run
//!   until the binarised texture stops changing (a stated criterion with a time cap), binarised
//!   at the median of U so the stiff fraction is exactly one half;
//! * **Stripes** — the paper's classical design drawn exactly: `u` is the signed distance to the
//!   nearest stripe edge, so contours traced from it are straight to rounding;
//! * **Bare** — no stiff material.
//!
//! Grid: the texture zone (sheet inside the seal band) is divided into `nx` x `ny` cells of
//! `hx` x `hy` mm, with `h ~ pitch / cells_per_pitch` and the cell counts rounded so the grid covers
//! the zone exactly; cells whose centre lies in the valve zone are inactive (no-flux around them).
//! The length scale `w` follows from the pitch through the dispersion relation
//! ([`KondoParams::w_for_pitch`]).

pub mod metrics;
pub mod model;
pub mod settings;
pub mod stepper;

use std::time::Instant;

use serde::{Deserialize, Serialize};

pub use metrics::TextureMetrics;
pub use model::{KondoParams, LinearAnalysis};
pub use settings::{PatternSettings, Settle};

use crate::field::{Face, FaceField, Tensor2};
use crate::geom::{Polygon, RectMm};
use crate::numerics::median_split;
use crate::numerics::rng::SplitMix64;
use crate::outline::SheetShape;
use crate::progress::Progress;
use metrics::BinaryView;
use stepper::Stepper;

/// Version of the pattern algorithm; part of every cache key, bumped when results change.
pub const PATTERN_ALGORITHM: u32 = 1;

/// The pattern stage could not produce a texture.
#[derive(Debug, thiserror::Error)]
pub enum PatternError {
    #[error(
        "the {face} face's reaction-diffusion model is invalid: {why}. Fix: leave `pattern.model` out to use the corrected defaults"
    )]
    Model { face: &'static str, why: String },
    #[error(
        "the {face} face's reaction-diffusion run produced a non-finite value at t = {time:.1} (dt = {dt:.4}, stability limit {limit:.4}). \
         Fix: lower `pattern.cfl`"
    )]
    NonFinite { face: &'static str, time: f64, dt: f64, limit: f64 },
    #[error(
        "the {face} face's texture zone has no cells outside the valve zone. Fix: shorten `sheet.valve.length_mm` or enlarge the sheet"
    )]
    EmptyZone { face: &'static str },
}

impl PatternError {
    /// True when the cause is the user's input rather than the numerics.
    pub fn is_input_error(&self) -> bool {
        !matches!(self, PatternError::NonFinite { .. })
    }
}

/// A regular grid over the texture zone: cell (i, j) has its centre at
/// `(x0 + (i + 0.5) hx, y0 + (j + 0.5) hy)` in sheet coordinates (mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    pub nx: usize,
    pub ny: usize,
    pub hx: f64,
    pub hy: f64,
    pub x0: f64,
    pub y0: f64,
}

impl GridSpec {
    /// Covers `zone` exactly with cells close to `h` mm square.
    pub fn covering(zone: &RectMm, h: f64) -> Self {
        let nx = ((zone.width() / h).round() as usize).max(4);
        let ny = ((zone.height() / h).round() as usize).max(4);
        Self { nx, ny, hx: zone.width() / nx as f64, hy: zone.height() / ny as f64, x0: zone.x0, y0: zone.y0 }
    }

    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }

    pub fn centre(&self, i: usize, j: usize) -> (f64, f64) {
        (self.x0 + (i as f64 + 0.5) * self.hx, self.y0 + (j as f64 + 0.5) * self.hy)
    }

    pub fn corner(&self, i: usize, j: usize) -> (f64, f64) {
        (self.x0 + i as f64 * self.hx, self.y0 + j as f64 * self.hy)
    }
}

/// How a face's texture is made.
#[derive(Debug, Clone, PartialEq)]
pub enum TextureSource {
    /// Reaction-diffusion driven by the orientation field.
    Turing(FaceField),
    /// Straight stripes along `angle` (radians), period `pitch_mm`, stiff share `duty`.
    Stripes { angle: f64, pitch_mm: f64, duty: f64, phase_mm: f64 },
    /// No texture.
    Bare,
}

impl TextureSource {
    pub fn method(&self) -> &'static str {
        match self {
            TextureSource::Turing(_) => "turing",
            TextureSource::Stripes { .. } => "stripes",
            TextureSource::Bare => "bare",
        }
    }
}

/// Everything one face's pattern depends on.
#[derive(Debug, Clone)]
pub struct FaceJob<'a> {
    pub face: Face,
    pub source: &'a TextureSource,
    /// Texture zone (sheet inside the seal band).
    pub zone: RectMm,
    /// Valve zone, kept free of texture.
    pub valve: Option<RectMm>,
    /// An outline sheet's texture zone: only cells whose centre lies in it are active (the
    /// valve rectangle is then not used).
    pub mask: Option<&'a [Polygon]>,
    pub settings: &'a PatternSettings,
}

impl<'a> FaceJob<'a> {
    /// The job of one face on a sheet: its zone's bounding box, and the zone as a mask unless it
    /// is a rectangle.
    pub fn on(shape: &'a SheetShape, face: Face, source: &'a TextureSource, settings: &'a PatternSettings) -> Self {
        FaceJob {
            face,
            source,
            zone: shape.zone_box,
            valve: shape.rect.and_then(|r| r.valve),
            mask: shape.rect.is_none().then_some(&shape.zone[..]),
            settings,
        }
    }

    pub fn grid(&self) -> GridSpec {
        GridSpec::covering(&self.zone, self.settings.pitch_mm / self.settings.cells_per_pitch)
    }

    /// Memory the stage needs for this face, bytes (state, tensors, outputs, metric buffers and
    /// the FFT of the resampled texture).
    pub fn memory_estimate(&self) -> u64 {
        let g = self.grid();
        let cells = ((g.nx + 2) * (g.ny + 2)) as u64;
        let fft_n = (2 * ((g.nx.max(g.ny) as f64 / (self.settings.cells_per_pitch / 6.0).max(1.0)) as u64 + 2))
            .next_power_of_two()
            .max(16);
        cells * 200 + fft_n * fft_n * 16
    }
}

/// Deterministic summary of the reaction-diffusion run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Length scale w, mm.
    pub w_mm: f64,
    /// Time step and the explicit stability limit, model time units.
    pub dt: f64,
    pub stability_limit: f64,
    pub steps: u64,
    pub simulated_time: f64,
    /// Whether the settling criterion was met before the time cap.
    pub settled: bool,
    /// Cells changing phase per 100 time units (fraction), at each check: (time, rate).
    pub flip_history: Vec<(f64, f64)>,
}

/// A face's texture: the level-set field, the binary map and what was measured.
#[derive(Debug, Clone, PartialEq)]
pub struct FacePattern {
    pub face: Face,
    /// Cache key of the inputs this pattern was made from.
    pub key: String,
    /// "turing", "stripes" or "bare".
    pub method: String,
    pub grid: GridSpec,
    /// Level-set field per cell (row-major, x fastest); stiff where `u > threshold`.
    pub u: Vec<f32>,
    pub threshold: f32,
    /// 1 = stiff, 0 = soft.
    pub stiff: Vec<u8>,
    /// 1 = texture cell, 0 = valve zone.
    pub active: Vec<u8>,
    /// Orientation tensor at each cell centre.
    pub orientation: Vec<Tensor2>,
    pub metrics: TextureMetrics,
    /// Present for Turing textures.
    pub run: Option<RunSummary>,
}

impl FacePattern {
    pub fn binary_view(&self) -> BinaryView<'_> {
        BinaryView {
            nx: self.grid.nx,
            ny: self.grid.ny,
            hx: self.grid.hx,
            hy: self.grid.hy,
            stiff: &self.stiff,
            active: &self.active,
        }
    }
}

fn active_mask(grid: &GridSpec, valve: Option<RectMm>, mask: Option<&[Polygon]>) -> Vec<u8> {
    let mut m = vec![1u8; grid.cells()];
    if let Some(zone) = mask {
        let boxes: Vec<kurbo::Rect> = zone.iter().map(Polygon::bbox).collect();
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                let (x, y) = grid.centre(i, j);
                let p = kurbo::Point::new(x, y);
                let inside = zone.iter().zip(&boxes).any(|(z, b)| b.contains(p) && z.contains(p));
                m[j * grid.nx + i] = u8::from(inside);
            }
        }
    } else if let Some(v) = valve {
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                let (x, y) = grid.centre(i, j);
                if v.contains(x, y) {
                    m[j * grid.nx + i] = 0;
                }
            }
        }
    }
    m
}

fn expected_offset(p: &KondoParams) -> Option<(f64, &'static str)> {
    if (p.l_u - p.l_v).abs() < 1e-12 {
        None
    } else if p.l_u > p.l_v {
        Some((0.0, "parallel"))
    } else {
        Some((std::f64::consts::FRAC_PI_2, "perpendicular"))
    }
}

fn measure(
    grid: &GridSpec,
    stiff: &[u8],
    active: &[u8],
    orientation: &[Tensor2],
    pitch: f64,
    align: Option<(f64, &'static str)>,
) -> TextureMetrics {
    let b = BinaryView { nx: grid.nx, ny: grid.ny, hx: grid.hx, hy: grid.hy, stiff, active };
    let frac = metrics::stiff_fraction(&b);
    let period = if frac > 0.0 && frac < 1.0 { metrics::dominant_period(&b, pitch) } else { None };
    let orient = match align {
        Some((offset, _)) if period.is_some() => metrics::orientation_error(&b, orientation, pitch / 2.0, offset),
        _ => None,
    };
    TextureMetrics {
        stiff_fraction: frac,
        period_mm: period,
        pitch_mm: pitch,
        period_error: period.map(|p| p / pitch - 1.0),
        orientation_error_deg: orient,
        expected_alignment: align.map(|a| a.1).unwrap_or("none").to_string(),
    }
}

/// Makes the texture of one face. `key` is stored in the result (see the pipeline's cache).
pub fn generate(job: &FaceJob, key: &str, progress: &dyn Progress) -> Result<(FacePattern, f64), PatternError> {
    let t0 = Instant::now();
    let grid = job.grid();
    let active = active_mask(&grid, job.valve, job.mask);
    let face = job.face.name();
    if !active.contains(&1) {
        return Err(PatternError::EmptyZone { face });
    }
    let s = job.settings;
    let pattern = match job.source {
        TextureSource::Bare => {
            let n = grid.cells();
            let stiff = vec![0u8; n];
            let orientation = vec![Tensor2::ZERO; n];
            let metrics = measure(&grid, &stiff, &active, &orientation, s.pitch_mm, None);
            FacePattern {
                face: job.face,
                key: key.into(),
                method: "bare".into(),
                grid,
                u: vec![-1.0; n],
                threshold: 0.0,
                stiff,
                active,
                orientation,
                metrics,
                run: None,
            }
        }
        TextureSource::Stripes { angle, pitch_mm, duty, phase_mm } => {
            let (sn, cs) = angle.sin_cos();
            let (mut u, mut stiff) = (Vec::with_capacity(grid.cells()), Vec::with_capacity(grid.cells()));
            for j in 0..grid.ny {
                for i in 0..grid.nx {
                    let (x, y) = grid.centre(i, j);
                    // Signed offset from the nearest stripe centre, in [-pitch/2, pitch/2).
                    let off = (-sn * x + cs * y - phase_mm + 0.5 * pitch_mm).rem_euclid(*pitch_mm) - 0.5 * pitch_mm;
                    let half = 0.5 * duty * pitch_mm;
                    let val = (half - off.abs()) as f32;
                    // Half-open rule [-half, half): a cell centre exactly on an edge counts on one
                    // side only, so the raster's stiff share is exact when edges meet cell centres.
                    let on = active[j * grid.nx + i] != 0 && off >= -half && off < half;
                    u.push(if active[j * grid.nx + i] != 0 { val } else { -(*pitch_mm as f32) });
                    stiff.push(on as u8);
                }
            }
            let orientation = vec![Tensor2::from_angle(*angle, 1.0); grid.cells()];
            let metrics = measure(&grid, &stiff, &active, &orientation, *pitch_mm, Some((0.0, "parallel")));
            FacePattern {
                face: job.face,
                key: key.into(),
                method: "stripes".into(),
                grid,
                u,
                threshold: 0.0,
                stiff,
                active,
                orientation,
                metrics,
                run: None,
            }
        }
        TextureSource::Turing(field) => turing(job, &grid, active, field, key, progress)?,
    };
    Ok((pattern, t0.elapsed().as_secs_f64()))
}

fn turing(
    job: &FaceJob,
    grid: &GridSpec,
    active: Vec<u8>,
    field: &FaceField,
    key: &str,
    progress: &dyn Progress,
) -> Result<FacePattern, PatternError> {
    let s = job.settings;
    let face = job.face.name();
    let p = s.model;
    let la = p.linear_analysis().map_err(|why| PatternError::Model { face, why })?;
    let w = p.w_for_pitch(s.pitch_mm).map_err(|why| PatternError::Model { face, why })?;
    let (nx, ny) = (grid.nx, grid.ny);
    let orientation: Vec<Tensor2> =
        (0..grid.cells()).map(|k| grid.centre(k % nx, k / nx)).map(|(x, y)| field.at(x, y)).collect();
    let mut st = Stepper::new(
        nx,
        ny,
        grid.hx,
        grid.hy,
        |i, j| active[j * nx + i] != 0,
        |i, j| {
            let (x, y) = grid.corner(i, j);
            field.at(x, y)
        },
        p.diffusivities(w),
        p,
    );
    let limit = st.stability_limit();
    st.set_dt(s.cfl * limit).map_err(|lim| PatternError::NonFinite { face, time: 0.0, dt: s.cfl * lim, limit: lim })?;
    let dt = st.dt();
    let mut rng = SplitMix64::new(s.seed);
    let noise: Vec<f32> = (0..grid.cells()).map(|_| rng.next_signed() as f32).collect();
    let (u0, v0) = (la.u0 as f32, la.v0 as f32);
    let amp = s.noise as f32;
    st.set_state(|i, j| (u0 * (1.0 + amp * noise[j * nx + i]), v0));

    let n_active = active.iter().filter(|&&a| a != 0).count();
    let binarise = |u: &[f32]| -> (Vec<u8>, f32) {
        let mut vals: Vec<f32> = u.iter().zip(&active).filter(|(_, a)| **a != 0).map(|(v, _)| *v).collect();
        let thr = median_split(&mut vals).unwrap_or(0.0);
        (u.iter().zip(&active).map(|(v, a)| (*a != 0 && *v > thr) as u8).collect(), thr)
    };
    let check_steps = ((s.settle.check_every / dt).round() as u64).max(1);
    let max_steps = (s.settle.max_time / dt).ceil() as u64;
    let (mut prev, _) = binarise(&st.u_active());
    let mut steps = 0u64;
    let mut history = Vec::new();
    let mut settled = false;
    progress.begin(&format!("{face} face: reaction-diffusion"), max_steps);
    while steps < max_steps {
        let n = check_steps.min(max_steps - steps);
        st.run(n as usize, true);
        steps += n;
        let t = steps as f64 * dt;
        if !st.is_finite() {
            progress.finish();
            return Err(PatternError::NonFinite { face, time: t, dt, limit });
        }
        let (cur, _) = binarise(&st.u_active());
        let flips = cur.iter().zip(&prev).filter(|(a, b)| a != b).count();
        let rate = flips as f64 / n_active as f64 * (100.0 / (n as f64 * dt));
        history.push((t, rate));
        prev = cur;
        progress.set(steps, &format!("t = {t:.0}, {:.3} % flips / 100 t", 100.0 * rate));
        if t >= s.settle.min_time && rate < s.settle.flip_tolerance {
            settled = true;
            break;
        }
    }
    progress.finish();
    let u = st.u_active();
    let (stiff, threshold) = binarise(&u);
    let metrics = measure(grid, &stiff, &active, &orientation, s.pitch_mm, expected_offset(&p));
    Ok(FacePattern {
        face: job.face,
        key: key.into(),
        method: "turing".into(),
        grid: *grid,
        u,
        threshold,
        stiff,
        active,
        orientation,
        metrics,
        run: Some(RunSummary {
            w_mm: w,
            dt,
            stability_limit: limit,
            steps,
            simulated_time: steps as f64 * dt,
            settled,
            flip_history: history,
        }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;

    fn zone() -> RectMm {
        RectMm { x0: 6.0, y0: 6.0, x1: 126.0, y1: 66.0 }
    }

    #[test]
    fn uniform_field_grows_aligned_stripes_at_the_pitch() {
        let settings = PatternSettings::default();
        for deg in [0.0f64, 90.0, 45.0] {
            let src = TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(deg.to_radians(), 1.0)));
            let job =
                FaceJob { face: Face::Top, source: &src, zone: zone(), valve: None, mask: None, settings: &settings };
            let (p, _) = generate(&job, "k", &Silent).unwrap();
            let m = &p.metrics;
            assert!((m.stiff_fraction - 0.5).abs() < 0.005, "{m:?}");
            assert!(m.period_error.unwrap().abs() < 0.12, "{m:?}");
            assert!(m.orientation_error_deg.unwrap() < 10.0, "{deg}: {m:?}");
            assert!(p.u.iter().all(|v| v.is_finite()));
            // concentrations stay physical: U >= 0 wherever the texture is
            let umin =
                p.u.iter().zip(&p.active).filter(|(_, a)| **a != 0).map(|(u, _)| *u).fold(f32::INFINITY, f32::min);
            assert!(umin >= 0.0, "U went negative: {umin}");
        }
    }

    #[test]
    fn stripes_are_exact() {
        let settings = PatternSettings::default();
        let src = TextureSource::Stripes { angle: 90f64.to_radians(), pitch_mm: 10.0, duty: 0.5, phase_mm: 0.0 };
        let job = FaceJob { face: Face::Top, source: &src, zone: zone(), valve: None, mask: None, settings: &settings };
        let (p, _) = generate(&job, "k", &Silent).unwrap();
        assert!((p.metrics.stiff_fraction - 0.5).abs() < 0.01);
        assert!(p.metrics.period_error.unwrap().abs() < 0.03, "{:?}", p.metrics);
        assert!(p.metrics.orientation_error_deg.unwrap() < 1.0);
    }

    #[test]
    fn same_inputs_same_bits() {
        let settings = PatternSettings {
            settle: crate::pattern::Settle { max_time: 300.0, ..Default::default() },
            ..Default::default()
        };
        let src = TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(0.3, 1.0)));
        let valve = Some(RectMm { x0: 6.0, y0: 30.0, x1: 20.0, y1: 42.0 });
        let job = FaceJob { face: Face::Top, source: &src, zone: zone(), valve, mask: None, settings: &settings };
        let (a, _) = generate(&job, "k", &Silent).unwrap();
        let (b, _) = generate(&job, "k", &Silent).unwrap();
        assert_eq!(a, b);
        assert!(a.active.contains(&0), "valve cells are inactive");
        assert!(a.stiff.iter().zip(&a.active).all(|(s, a)| *a != 0 || *s == 0), "no stiff cell in the valve zone");
    }
}
