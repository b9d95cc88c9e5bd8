//! Radix-2 complex FFT (iterative Cooley-Tukey) and its 2-D form, enough for power spectra of
//! textures. Sizes must be powers of two; callers zero-pad.

use std::f64::consts::PI;

/// A complex number as (re, im).
pub type C64 = (f64, f64);

/// In-place forward FFT (`sign = -1`) or unnormalised inverse (`sign = +1`) of a power-of-two slice.
pub fn fft_in_place(data: &mut [C64], sign: f64) {
    let n = data.len();
    assert!(n.is_power_of_two(), "fft length {n} is not a power of two");
    let mut j = 0usize;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            data.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = sign * 2.0 * PI / len as f64;
        let (ws, wc) = ang.sin_cos();
        for start in (0..n).step_by(len) {
            let (mut wr, mut wi) = (1.0, 0.0);
            for k in 0..len / 2 {
                let (ar, ai) = data[start + k];
                let (br, bi) = data[start + k + len / 2];
                let (tr, ti) = (br * wr - bi * wi, br * wi + bi * wr);
                data[start + k] = (ar + tr, ai + ti);
                data[start + k + len / 2] = (ar - tr, ai - ti);
                let nwr = wr * wc - wi * ws;
                wi = wr * ws + wi * wc;
                wr = nwr;
            }
        }
        len <<= 1;
    }
}

/// 2-D forward FFT of a row-major `nx` x `ny` array (both powers of two).
pub fn fft2(data: &mut [C64], nx: usize, ny: usize) {
    assert_eq!(data.len(), nx * ny);
    for row in data.chunks_mut(nx) {
        fft_in_place(row, -1.0);
    }
    let mut col = vec![(0.0, 0.0); ny];
    for i in 0..nx {
        for j in 0..ny {
            col[j] = data[j * nx + i];
        }
        fft_in_place(&mut col, -1.0);
        for j in 0..ny {
            data[j * nx + i] = col[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dft(x: &[C64]) -> Vec<C64> {
        let n = x.len();
        (0..n)
            .map(|k| {
                x.iter().enumerate().fold((0.0, 0.0), |acc, (t, &(r, i))| {
                    let a = -2.0 * PI * (k * t) as f64 / n as f64;
                    (acc.0 + r * a.cos() - i * a.sin(), acc.1 + r * a.sin() + i * a.cos())
                })
            })
            .collect()
    }

    #[test]
    fn matches_direct_dft_and_inverts() {
        let x: Vec<C64> = (0..64).map(|k| (((k * 13) % 7) as f64 - 3.0, ((k * 5) % 3) as f64)).collect();
        let mut y = x.clone();
        fft_in_place(&mut y, -1.0);
        for (a, b) in y.iter().zip(dft(&x)) {
            assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9);
        }
        fft_in_place(&mut y, 1.0);
        for (a, b) in y.iter().zip(&x) {
            assert!((a.0 / 64.0 - b.0).abs() < 1e-12 && (a.1 / 64.0 - b.1).abs() < 1e-12);
        }
    }

    #[test]
    fn plane_wave_lands_in_one_bin() {
        let (nx, ny) = (32, 16);
        let mut d: Vec<C64> = (0..nx * ny)
            .map(|k| ((2.0 * PI * (3.0 * (k % nx) as f64 / nx as f64 + 2.0 * (k / nx) as f64 / ny as f64)).cos(), 0.0))
            .collect();
        fft2(&mut d, nx, ny);
        let p = |i: usize, j: usize| d[j * nx + i].0.hypot(d[j * nx + i].1);
        assert!((p(3, 2) - (nx * ny) as f64 / 2.0).abs() < 1e-6);
        assert!((p(nx - 3, ny - 2) - (nx * ny) as f64 / 2.0).abs() < 1e-6);
        assert!(p(1, 1) < 1e-6);
    }
}
