//! Separable Gaussian smoothing on a masked grid (normalised convolution: cells outside the mask
//! neither contribute nor dilute, so averages near an edge are not biased toward zero).

/// Smooths `values` (row-major `nx` x `ny`) with a Gaussian of standard deviation `sigma_x`,
/// `sigma_y` cells, using only cells where `mask` is true. Cells outside the mask get 0.
pub fn gaussian_masked(values: &[f64], mask: &[bool], nx: usize, ny: usize, sigma_x: f64, sigma_y: f64) -> Vec<f64> {
    let kernel = |sigma: f64| -> Vec<f64> {
        let r = (3.0 * sigma).ceil().max(1.0) as usize;
        (0..=2 * r).map(|k| (-((k as f64 - r as f64).powi(2)) / (2.0 * sigma * sigma)).exp()).collect()
    };
    let (kx, ky) = (kernel(sigma_x.max(1e-3)), kernel(sigma_y.max(1e-3)));
    let w: Vec<f64> = mask.iter().map(|&m| if m { 1.0 } else { 0.0 }).collect();
    let num: Vec<f64> = values.iter().zip(&w).map(|(v, w)| v * w).collect();
    let conv = |src: &[f64]| -> Vec<f64> {
        let rx = kx.len() / 2;
        let mut tmp = vec![0.0; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let mut s = 0.0;
                let lo = i.saturating_sub(rx);
                let hi = (i + rx).min(nx - 1);
                for ii in lo..=hi {
                    s += kx[ii + rx - i] * src[j * nx + ii];
                }
                tmp[j * nx + i] = s;
            }
        }
        let ry = ky.len() / 2;
        let mut out = vec![0.0; nx * ny];
        for j in 0..ny {
            let lo = j.saturating_sub(ry);
            let hi = (j + ry).min(ny - 1);
            for jj in lo..=hi {
                let k = ky[jj + ry - j];
                let (o, t) = (&mut out[j * nx..(j + 1) * nx], &tmp[jj * nx..(jj + 1) * nx]);
                for (a, b) in o.iter_mut().zip(t) {
                    *a += k * b;
                }
            }
        }
        out
    };
    let (n, d) = (conv(&num), conv(&w));
    n.iter().zip(&d).zip(mask).map(|((n, d), &m)| if m && *d > 1e-12 { n / d } else { 0.0 }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_stays_constant_up_to_the_mask_edge() {
        let (nx, ny) = (20, 10);
        let mask: Vec<bool> = (0..nx * ny).map(|k| k % nx < 15).collect();
        let v: Vec<f64> = mask.iter().map(|&m| if m { 2.5 } else { 99.0 }).collect();
        let s = gaussian_masked(&v, &mask, nx, ny, 2.0, 2.0);
        for (k, &m) in mask.iter().enumerate() {
            if m {
                assert!((s[k] - 2.5).abs() < 1e-12);
            } else {
                assert_eq!(s[k], 0.0);
            }
        }
    }

    #[test]
    fn smoothing_preserves_a_linear_ramp_in_the_interior() {
        let (nx, ny) = (40, 5);
        let mask = vec![true; nx * ny];
        let v: Vec<f64> = (0..nx * ny).map(|k| (k % nx) as f64).collect();
        let s = gaussian_masked(&v, &mask, nx, ny, 2.0, 1.0);
        assert!((s[2 * nx + 20] - 20.0).abs() < 1e-9);
    }
}
