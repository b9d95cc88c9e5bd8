//! What "accurate" means for a texture, measured on the binarised pattern:
//!
//! * **stiff fraction** inside the texture (target 0.5 after median binarisation);
//! * **dominant period**: the peak of the radially summed power spectrum of the zero-mean binary
//!   texture (Hann window, zero padding), refined by the power-weighted centroid of the peak shell;
//! * **orientation error**: the local stripe direction from the structure tensor of the binary
//!   texture, smoothed by a Gaussian of sigma = pitch / 2, against the fibre direction of the input
//!   field, weighted by the field's anisotropy (`lambda1 - lambda2` of `a`). The stripes are
//!   expected parallel to the fibre when `l_u > l_v`, perpendicular when `l_u < l_v`.

use serde::{Deserialize, Serialize};

use crate::field::Tensor2;
use crate::numerics::fft::{C64, fft2};
use crate::numerics::filter::gaussian_masked;
use crate::units::wrap_axial;

/// A binary texture on a grid, with the mask of cells that belong to the texture.
pub struct BinaryView<'a> {
    pub nx: usize,
    pub ny: usize,
    pub hx: f64,
    pub hy: f64,
    pub stiff: &'a [u8],
    pub active: &'a [u8],
}

/// Texture quality figures (deterministic: no timing here).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TextureMetrics {
    /// Stiff share of the active cells.
    pub stiff_fraction: f64,
    /// Dominant period, mm (`None` for an empty or uniform texture).
    pub period_mm: Option<f64>,
    /// Requested pitch, mm.
    pub pitch_mm: f64,
    /// `period_mm / pitch_mm - 1`.
    pub period_error: Option<f64>,
    /// Mean absolute angle between the stripes and the expected direction, degrees, weighted by
    /// the field's anisotropy (`None` where the field is isotropic everywhere).
    pub orientation_error_deg: Option<f64>,
    /// The expected relation of stripes to fibres: "parallel", "perpendicular" or "none".
    pub expected_alignment: String,
}

/// Stiff share of the active cells.
pub fn stiff_fraction(b: &BinaryView) -> f64 {
    let (mut s, mut n) = (0usize, 0usize);
    for (x, a) in b.stiff.iter().zip(b.active) {
        if *a != 0 {
            n += 1;
            s += (*x != 0) as usize;
        }
    }
    if n == 0 { 0.0 } else { s as f64 / n as f64 }
}

/// Dominant period in mm of the binary texture (None if the texture has no contrast).
pub fn dominant_period(b: &BinaryView, pitch_mm: f64) -> Option<f64> {
    // Resample to about pitch/6 per sample (box average), which keeps the fundamental and bounds
    // the FFT size whatever the simulation grid.
    let fx = ((pitch_mm / 6.0) / b.hx).floor().max(1.0) as usize;
    let fy = ((pitch_mm / 6.0) / b.hy).floor().max(1.0) as usize;
    let (mx, my) = (b.nx / fx, b.ny / fy);
    if mx < 4 || my < 4 {
        return None;
    }
    let (hx, hy) = (b.hx * fx as f64, b.hy * fy as f64);
    let mut field = vec![0.0f64; mx * my];
    let mut weight = vec![0.0f64; mx * my];
    for j in 0..my * fy {
        for i in 0..mx * fx {
            let k = j * b.nx + i;
            if b.active[k] != 0 {
                let q = (j / fy) * mx + i / fx;
                field[q] += if b.stiff[k] != 0 { 1.0 } else { -1.0 };
                weight[q] += 1.0;
            }
        }
    }
    let (mut sum, mut wsum) = (0.0, 0.0);
    for (f, w) in field.iter_mut().zip(&weight) {
        if *w > 0.0 {
            *f /= *w;
            sum += *f;
            wsum += 1.0;
        }
    }
    if wsum == 0.0 {
        return None;
    }
    let mean = sum / wsum;
    let n = mx.max(my).next_power_of_two().max(16);
    let mut data: Vec<C64> = vec![(0.0, 0.0); n * n];
    let hann = |k: usize, m: usize| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * (k as f64 + 0.5) / m as f64).cos();
    let mut energy = 0.0;
    for j in 0..my {
        for i in 0..mx {
            let q = j * mx + i;
            if weight[q] > 0.0 {
                let val = (field[q] - mean) * hann(i, mx) * hann(j, my);
                energy += val * val;
                data[j * n + i] = (val, 0.0);
            }
        }
    }
    if energy < 1e-12 {
        return None;
    }
    fft2(&mut data, n, n);
    // Radial shells of width dk = 1 / (n max(hx, hy)) in cycles per mm.
    let dk = 1.0 / (n as f64 * hx.max(hy));
    let nbins = n;
    let mut shell = vec![0.0f64; nbins];
    let mut shell_k = vec![0.0f64; nbins];
    for j in 0..n {
        let ky = (if j <= n / 2 { j as f64 } else { j as f64 - n as f64 }) / (n as f64 * hy);
        for i in 0..n {
            let kx = (if i <= n / 2 { i as f64 } else { i as f64 - n as f64 }) / (n as f64 * hx);
            let k = kx.hypot(ky);
            let bin = (k / dk).round() as usize;
            if bin == 0 || bin >= nbins {
                continue;
            }
            let (re, im) = data[j * n + i];
            let p = re * re + im * im;
            shell[bin] += p;
            shell_k[bin] += p * k;
        }
    }
    // Ignore wavelengths longer than 4 pitches (the window's own leakage).
    let kmin = 1.0 / (4.0 * pitch_mm);
    let (mut best, mut peak) = (0usize, 0.0);
    for (bin, &p) in shell.iter().enumerate() {
        if bin as f64 * dk >= kmin && p > peak {
            peak = p;
            best = bin;
        }
    }
    if peak <= 0.0 {
        return None;
    }
    // Power-weighted centroid over the contiguous shells above half the peak.
    let (mut lo, mut hi) = (best, best);
    while lo > 1 && shell[lo - 1] > 0.5 * peak {
        lo -= 1;
    }
    while hi + 1 < nbins && shell[hi + 1] > 0.5 * peak {
        hi += 1;
    }
    let (p, pk): (f64, f64) = (lo..=hi).map(|b| (shell[b], shell_k[b])).fold((0.0, 0.0), |a, x| (a.0 + x.0, a.1 + x.1));
    (pk > 0.0).then(|| p / pk)
}

/// Local stripe direction (radians, axial) at every cell from the structure tensor of the
/// binary texture, smoothed with sigma = `sigma_mm`; returns (angle, coherence) per cell, with
/// coherence 0 where undefined.
pub fn stripe_directions(b: &BinaryView, sigma_mm: f64) -> Vec<(f64, f64)> {
    let (nx, ny) = (b.nx, b.ny);
    let mut mask = vec![false; nx * ny];
    let raw: Vec<f64> = (0..nx * ny)
        .map(|k| {
            mask[k] = b.active[k] != 0;
            if b.stiff[k] != 0 { 1.0 } else { -1.0 }
        })
        .collect();
    // Inner scale: derivative-of-Gaussian gradients of the binary texture, which removes the
    // staircase bias of pixel edges (a raw binary edge has only axis-aligned gradients).
    let inner = (sigma_mm / 4.0).max(b.hx.max(b.hy));
    let val = gaussian_masked(&raw, &mask, nx, ny, inner / b.hx, inner / b.hy);
    let act = |i: usize, j: usize| mask[j * nx + i];
    let val = |i: usize, j: usize| val[j * nx + i];
    let (mut jxx, mut jxy, mut jyy) = (vec![0.0; nx * ny], vec![0.0; nx * ny], vec![0.0; nx * ny]);
    for j in 0..ny {
        for i in 0..nx {
            if !act(i, j) {
                continue;
            }
            // one-sided differences where a neighbour is outside the texture
            let gx = match (i > 0 && act(i - 1, j), i + 1 < nx && act(i + 1, j)) {
                (true, true) => (val(i + 1, j) - val(i - 1, j)) / (2.0 * b.hx),
                (false, true) => (val(i + 1, j) - val(i, j)) / b.hx,
                (true, false) => (val(i, j) - val(i - 1, j)) / b.hx,
                _ => 0.0,
            };
            let gy = match (j > 0 && act(i, j - 1), j + 1 < ny && act(i, j + 1)) {
                (true, true) => (val(i, j + 1) - val(i, j - 1)) / (2.0 * b.hy),
                (false, true) => (val(i, j + 1) - val(i, j)) / b.hy,
                (true, false) => (val(i, j) - val(i, j - 1)) / b.hy,
                _ => 0.0,
            };
            let k = j * nx + i;
            jxx[k] = gx * gx;
            jxy[k] = gx * gy;
            jyy[k] = gy * gy;
        }
    }
    let (sx, sy) = (sigma_mm / b.hx, sigma_mm / b.hy);
    let (sxx, sxy, syy) = (
        gaussian_masked(&jxx, &mask, nx, ny, sx, sy),
        gaussian_masked(&jxy, &mask, nx, ny, sx, sy),
        gaussian_masked(&jyy, &mask, nx, ny, sx, sy),
    );
    (0..nx * ny)
        .map(|k| {
            if !mask[k] {
                return (0.0, 0.0);
            }
            let (a, c, d) = (sxx[k], sxy[k], syy[k]);
            let tr = a + d;
            if tr <= 1e-12 {
                return (0.0, 0.0);
            }
            let gradient_angle = 0.5 * (2.0 * c).atan2(a - d);
            let coherence = ((a - d).powi(2) + 4.0 * c * c).sqrt() / tr;
            (wrap_axial(gradient_angle + std::f64::consts::FRAC_PI_2), coherence)
        })
        .collect()
}

/// Anisotropy-weighted mean absolute angle (degrees) between the stripes and the expected
/// direction (`offset` = 0 for parallel, pi/2 for perpendicular) of the field `a` (per cell).
pub fn orientation_error(b: &BinaryView, field: &[Tensor2], sigma_mm: f64, offset: f64) -> Option<f64> {
    let dirs = stripe_directions(b, sigma_mm);
    let (mut num, mut den) = (0.0, 0.0);
    for (k, (theta, coh)) in dirs.iter().enumerate() {
        if b.active[k] == 0 || *coh <= 0.0 {
            continue;
        }
        let w = field[k].anisotropy();
        if w <= 1e-9 {
            continue;
        }
        let d = wrap_axial(theta - field[k].angle() - offset).abs();
        num += w * d;
        den += w;
    }
    (den > 0.0).then(|| (num / den).to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ideal stripes of period `p` mm running at `deg` degrees.
    fn stripes(nx: usize, ny: usize, h: f64, p: f64, deg: f64) -> (Vec<u8>, Vec<u8>) {
        let (s, c) = deg.to_radians().sin_cos();
        let stiff = (0..nx * ny)
            .map(|k| {
                let (x, y) = (((k % nx) as f64 + 0.5) * h, ((k / nx) as f64 + 0.5) * h);
                let d = -s * x + c * y; // distance across the stripes
                ((d / p).rem_euclid(1.0) < 0.5) as u8
            })
            .collect();
        (stiff, vec![1u8; nx * ny])
    }

    #[test]
    fn period_and_direction_of_synthetic_stripes() {
        let (h, nx, ny) = (1.0, 288, 68);
        for (p, deg) in [(10.0, 0.0), (10.0, 90.0), (8.0, 45.0), (12.0, -30.0), (10.0, 10.0)] {
            let (stiff, active) = stripes(nx, ny, h, p, deg);
            let b = BinaryView { nx, ny, hx: h, hy: h, stiff: &stiff, active: &active };
            assert!((stiff_fraction(&b) - 0.5).abs() < 0.02);
            let per = dominant_period(&b, p).unwrap();
            assert!((per / p - 1.0).abs() < 0.03, "period {per} for {p} at {deg}");
            let field = vec![Tensor2::from_angle(deg.to_radians(), 1.0); nx * ny];
            let e = orientation_error(&b, &field, p / 2.0, 0.0).unwrap();
            assert!(e < 1.5, "orientation error {e} deg for stripes at {deg}");
            let wrong = vec![Tensor2::from_angle((deg + 30.0).to_radians(), 1.0); nx * ny];
            let e = orientation_error(&b, &wrong, p / 2.0, 0.0).unwrap();
            assert!((e - 30.0).abs() < 2.0, "a 30 degree offset measures {e}");
        }
    }

    #[test]
    fn uniform_texture_has_no_period() {
        let (nx, ny) = (50, 40);
        let stiff = vec![1u8; nx * ny];
        let active = vec![1u8; nx * ny];
        let b = BinaryView { nx, ny, hx: 1.0, hy: 1.0, stiff: &stiff, active: &active };
        assert_eq!(dominant_period(&b, 10.0), None);
        assert_eq!(stiff_fraction(&b), 1.0);
    }
}
