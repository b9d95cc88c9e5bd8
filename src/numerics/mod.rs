//! Small numeric kernels shared by the stages: a seeded random generator, an FFT, separable
//! Gaussian smoothing on a masked grid, and order statistics. Each is tested against a direct
//! (slow) definition.

pub mod fft;
pub mod filter;
pub mod rng;

/// The value that splits `values` in two equal halves: the midpoint of the two central order
/// statistics. `values` is reordered. Returns `None` for an empty slice or non-finite data.
pub fn median_split(values: &mut [f32]) -> Option<f32> {
    let n = values.len();
    if n == 0 || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    if n == 1 {
        return Some(values[0]);
    }
    let k = n / 2;
    let (lo, hi, _) = values.select_nth_unstable_by(k, f32::total_cmp);
    let hi = *hi;
    let lo_max = lo.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    if n.is_multiple_of(2) { Some(0.5 * (lo_max + hi)) } else { Some(hi) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_split_halves() {
        let mut v: Vec<f32> = (0..1000).map(|k| ((k * 7919) % 1000) as f32).collect();
        let m = median_split(&mut v.clone()).unwrap();
        assert_eq!(v.iter().filter(|&&x| x > m).count(), 500);
        v.push(f32::NAN);
        assert!(median_split(&mut v).is_none());
    }
}
