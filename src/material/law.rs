//! The composite laws a continuous design's triangle takes its membrane stiffness from: eq 7's
//! rotated transversely isotropic solid, or a table measured on grown textures
//! ([`TextureLaw`], from [`crate::homogenise`]).
//!
//! # The texture law
//!
//! A texture grown from the uniform field `a = s p p` (fibre direction `p`, strength `s`) is
//! orthotropic in the frame of `p`; its plane-stress stiffness `Q'(s)` (Q11 along `p`, Q22
//! across, Q12, Q66 with engineering shear) is measured at a few strengths. Turned to the angle
//! `theta` of `p` it is (the invariants of Tsai and Pagano)
//!
//! ```text
//! Q11 = U1 + U2 cos 2t + U3 cos 4t      Q16 = U2/2 sin 2t + U3 sin 4t
//! Q22 = U1 - U2 cos 2t + U3 cos 4t      Q26 = U2/2 sin 2t - U3 sin 4t
//! Q12 = U4 - U3 cos 4t                  Q66 = U5 - U3 cos 4t
//! ```
//!
//! and with `X = a11 - a22 = s cos 2t`, `Y = 2 a12 = s sin 2t`, `s = tr a`:
//! `U2 cos 2t = (U2 / s) X`, `U3 cos 4t = (U3 / s^2) (X^2 - Y^2)`, `U3 sin 4t = (U3 / s^2) 2 X Y`.
//! The law interpolates the invariants `U1 .. U5` in `s` (piecewise cubic Hermite with centred
//! slopes: C1, exact at the measured strengths, and linear in the measured values, so each
//! fibre-frame component is the interpolant of its own measurements) and uses `g2 = U2 / s`,
//! `g3 = U3 / s^2`, so Q is a smooth function of the tensor's components with an exact
//! derivative, as the optimiser's adjoint needs. Below the smallest measured nonzero strength
//! `g2` and `g3` are held at their values there (their terms vanish with `s` anyway).
//!
//! # The fibre efficiency measured on pillows
//!
//! A periodic cell measures an unbounded texture. On a pillow the patches cross a chamber a few
//! pitches wide and end at its seams, and the textured twist of uniform +-theta designs falls
//! short of what the cell's law promises by a factor that grows with the angle to the chamber's
//! axis (BENCHMARKS.md, "The twist against the fibre angle"). [`FibreEfficiency`] carries a
//! correction measured on textured pillows of the scene's own chamber
//! ([`crate::homogenise::calibrate`]): the stiffness along the fibre above the soft base's is
//! scaled by an efficiency `eta` that depends on the fibre's angle to the sheet's x axis: the
//! fibre's excess over the across direction, `Q'11 - Q'22 = 2 U2`, becomes `eta` times itself,
//!
//! ```text
//! Q = Q_law + (eta - 1) 2 g2 b b^T / s,   b = (a11, a22, a12) = s t1,   eta = exp(H(X / s)),
//! ```
//!
//! `t1` the fibre-frame strain's row along the fibre (`Q'11` in any axes) and `H` the monotone
//! piecewise cubic interpolant of the measured `ln eta` over `X / s = cos 2 theta`. At any strength
//! the fibre-frame `Q'11` becomes `Q'22 + eta (Q'11 - Q'22)` and the other entries stay the
//! cell's: a partly aligned texture's fibres lose what an aligned one's do (a correction that
//! faded with the strength would hand the optimiser designs of lower strength that escape it).
//! It vanishes with `s` (the excess does), is even in theta (a +theta and a -theta fibre are
//! alike on a symmetric chamber) and is smooth but at `s = 0`, where it is continuous. It is not
//! frame-invariant: it belongs to the chamber it was
//! measured on, whose axis is the sheet's x axis.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{Q3, q_and_dq, q_of};
use crate::field::Tensor2;

/// A texture's measured membrane stiffness against its orientation strength.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TextureLaw {
    /// The strengths measured, ascending, the first 0.
    pub strengths: Vec<f64>,
    /// The texture's stiffness in its fibre frame at each strength, MPa in a shell of the soft
    /// base's thickness: `[Q11, Q22, Q12, Q66]` (1 along the fibre, engineering shear).
    pub q: Vec<[f64; 4]>,
    /// The fibre efficiency measured on the scene's pillows, when it was asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<FibreEfficiency>,
}

/// The fibre efficiency `eta` against the fibre's angle to the sheet's x axis (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FibreEfficiency {
    /// `cos 2 theta` of the measured angles, ascending (90 degrees is -1, 0 degrees 1).
    pub cos2: Vec<f64>,
    /// `ln eta` at each.
    pub ln_eta: Vec<f64>,
    /// The soft base's Q11, MPa (for the report: the floor of a fibre's stiffness).
    pub soft_q11: f64,
}

impl FibreEfficiency {
    /// One efficiency at every angle.
    pub fn constant(eta: f64, soft_q11: f64) -> Self {
        FibreEfficiency { cos2: vec![0.0], ln_eta: vec![eta.ln()], soft_q11 }
    }

    /// `eta` at the fibre angle `theta` (radians from x).
    pub fn at(&self, theta: f64) -> f64 {
        pchip(&self.cos2, &self.ln_eta, (2.0 * theta).cos()).0.exp()
    }

    /// Checks the table: ascending angles in [-1, 1], finite values.
    pub fn check(&self) -> Result<(), String> {
        if self.cos2.is_empty() || self.cos2.len() != self.ln_eta.len() {
            return Err(format!("{} angles for {} efficiencies", self.cos2.len(), self.ln_eta.len()));
        }
        if self.cos2.windows(2).any(|w| w[1] <= w[0]) || self.cos2.iter().any(|c| !(-1.0..=1.0).contains(c)) {
            return Err("the angles' cos 2 theta must ascend within [-1, 1]".into());
        }
        if self.ln_eta.iter().any(|v| !v.is_finite()) || !(self.soft_q11.is_finite() && self.soft_q11 > 0.0) {
            return Err("an efficiency or the soft base's stiffness is not finite".into());
        }
        Ok(())
    }
}

/// The composite law of a continuous triangle.
#[derive(Debug, Clone, PartialEq)]
pub enum CompositeLaw {
    /// Eq 7 with these Advani-Tucker coefficients.
    Eq7([f64; 5]),
    /// The measured texture law.
    Texture(Arc<TextureLaw>),
}

impl CompositeLaw {
    /// Plane-stress stiffness at orientation `a`.
    pub fn q(&self, a: &Tensor2) -> Q3 {
        match self {
            CompositeLaw::Eq7(b) => q_of(b, a),
            CompositeLaw::Texture(t) => t.q_and_dq(a).0,
        }
    }

    /// Q and its derivatives with respect to (a11, a12, a22).
    pub fn q_and_dq(&self, a: &Tensor2) -> (Q3, [Q3; 3]) {
        match self {
            CompositeLaw::Eq7(b) => q_and_dq(b, a),
            CompositeLaw::Texture(t) => t.q_and_dq(a),
        }
    }
}

/// The Tsai-Pagano invariants `[U1, U2, U3, U4, U5]` of an orthotropic `[Q11, Q22, Q12, Q66]`.
pub fn invariants(q: &[f64; 4]) -> [f64; 5] {
    let [q11, q22, q12, q66] = *q;
    [
        (3.0 * q11 + 3.0 * q22 + 2.0 * q12 + 4.0 * q66) / 8.0,
        (q11 - q22) / 2.0,
        (q11 + q22 - 2.0 * q12 - 4.0 * q66) / 8.0,
        (q11 + q22 + 6.0 * q12 - 4.0 * q66) / 8.0,
        (q11 + q22 - 2.0 * q12 + 4.0 * q66) / 8.0,
    ]
}

/// Piecewise cubic Hermite interpolation through `(xs[i], y(i))` with centred (one-sided at
/// the ends) slopes, held constant outside: the value and its derivative at `x`. The values come
/// from a function so that a lookup on the optimiser's hot path allocates nothing.
fn hermite(xs: &[f64], y: impl Fn(usize) -> f64, x: f64) -> (f64, f64) {
    let n = xs.len();
    if n == 1 || x <= xs[0] {
        return (y(0), 0.0);
    }
    if x >= xs[n - 1] {
        return (y(n - 1), 0.0);
    }
    let slope = |i: usize| -> f64 {
        if i == 0 {
            (y(1) - y(0)) / (xs[1] - xs[0])
        } else if i == n - 1 {
            (y(n - 1) - y(n - 2)) / (xs[n - 1] - xs[n - 2])
        } else {
            (y(i + 1) - y(i - 1)) / (xs[i + 1] - xs[i - 1])
        }
    };
    let k = xs.windows(2).position(|w| x < w[1]).unwrap_or(n - 2);
    let h = xs[k + 1] - xs[k];
    cubic(y(k), y(k + 1), slope(k), slope(k + 1), (x - xs[k]) / h, h)
}

/// The cubic Hermite segment of width `h` from `y0` (slope `s0`) to `y1` (slope `s1`) at the
/// share `t` of it: its value and its derivative.
fn cubic(y0: f64, y1: f64, s0: f64, s1: f64, t: f64, h: f64) -> (f64, f64) {
    let (m0, m1) = (s0 * h, s1 * h);
    let (t2, t3) = (t * t, t * t * t);
    let v = (2.0 * t3 - 3.0 * t2 + 1.0) * y0 + (t3 - 2.0 * t2 + t) * m0 + (-2.0 * t3 + 3.0 * t2) * y1 + (t3 - t2) * m1;
    let dv = ((6.0 * t2 - 6.0 * t) * y0
        + (3.0 * t2 - 4.0 * t + 1.0) * m0
        + (-6.0 * t2 + 6.0 * t) * y1
        + (3.0 * t2 - 2.0 * t) * m1)
        / h;
    (v, dv)
}

/// Monotone piecewise cubic Hermite interpolation (Fritsch and Carlson's slopes: zero where the
/// neighbouring secants differ in sign, else their weighted harmonic mean), held constant
/// outside: the value and its derivative at `x`. Unlike centred slopes it does not overshoot
/// between two equal values next to a step.
fn pchip(xs: &[f64], ys: &[f64], x: f64) -> (f64, f64) {
    let n = xs.len();
    if n == 1 || x <= xs[0] {
        return (ys[0], 0.0);
    }
    if x >= xs[n - 1] {
        return (ys[n - 1], 0.0);
    }
    let h = |i: usize| xs[i + 1] - xs[i];
    let d = |i: usize| (ys[i + 1] - ys[i]) / h(i);
    let slope = |i: usize| -> f64 {
        if i == 0 {
            d(0)
        } else if i == n - 1 {
            d(n - 2)
        } else {
            let (a, b) = (d(i - 1), d(i));
            if a * b <= 0.0 {
                0.0
            } else {
                let (w1, w2) = (2.0 * h(i) + h(i - 1), h(i) + 2.0 * h(i - 1));
                (w1 + w2) / (w1 / a + w2 / b)
            }
        }
    };
    let k = xs.windows(2).position(|w| x < w[1]).unwrap_or(n - 2);
    cubic(ys[k], ys[k + 1], slope(k), slope(k + 1), (x - xs[k]) / h(k), h(k))
}

impl TextureLaw {
    /// Checks the table's shape: at least two strengths, ascending from 0 to 1, finite values.
    pub fn check(&self) -> Result<(), String> {
        let s = &self.strengths;
        if s.len() < 2 || s.len() != self.q.len() {
            return Err(format!("{} strengths for {} stiffnesses (at least 2 needed)", s.len(), self.q.len()));
        }
        if s[0] != 0.0 || (s[s.len() - 1] - 1.0).abs() > 1e-12 || s.windows(2).any(|w| w[1] <= w[0]) {
            return Err("the strengths must ascend from 0 to 1".into());
        }
        if self.q.iter().flatten().any(|v| !v.is_finite())
            || self.q.iter().any(|q| q[0] <= 0.0 || q[1] <= 0.0 || q[3] <= 0.0)
        {
            return Err("a stiffness is not finite and positive".into());
        }
        Ok(())
    }

    /// The interpolated `[U1, g2, g3, U4, U5]` and their derivatives in `s`.
    fn coefficients(&self, s: f64) -> ([f64; 5], [f64; 5]) {
        let u = |i: usize, comp: usize| invariants(&self.q[i])[comp];
        let (mut v, mut d) = ([0.0; 5], [0.0; 5]);
        // U1, U4, U5 over every strength
        for (slot, comp) in [(0usize, 0usize), (3, 3), (4, 4)] {
            (v[slot], d[slot]) = hermite(&self.strengths, |i| u(i, comp), s);
        }
        // g2 = U2 / s and g3 = U3 / s^2, of U2 and U3 interpolated over the nonzero strengths
        // (all but the first, 0), held below the smallest. Interpolating U2 and U3 themselves
        // makes every fibre-frame component the same interpolant of its measured values (the
        // invariants are linear in them); interpolating g2 and g3 instead put Q66 = U5 - U3,
        // a difference of two numbers 40 times as large, 80 % under its measured 7.2 MPa between
        // the strengths 0.75 and 1, a shear-soft texture the optimiser sought out.
        let skip = self.strengths.iter().take_while(|&&x| x <= 0.0).count();
        let xs = &self.strengths[skip..];
        let se = s.max(xs[0]);
        let (u2, du2) = hermite(xs, |i| u(i + skip, 1), se);
        let (u3, du3) = hermite(xs, |i| u(i + skip, 2), se);
        (v[1], v[2]) = (u2 / se, u3 / (se * se));
        if s > xs[0] {
            (d[1], d[2]) = (du2 / se - u2 / (se * se), du3 / (se * se) - 2.0 * u3 / (se * se * se));
        }
        (v, d)
    }

    /// Q at orientation `a` and its derivatives with respect to (a11, a12, a22) (`a12` standing
    /// for both off-diagonal entries, as in [`q_and_dq`]).
    pub fn q_and_dq(&self, a: &Tensor2) -> (Q3, [Q3; 3]) {
        let s = a.trace().max(0.0);
        let (c, dc) = self.coefficients(s);
        let [u1, g2, g3, u4, u5] = c;
        let (x, y) = (a.a11 - a.a22, 2.0 * a.a12);
        let (c4, s4) = (x * x - y * y, 2.0 * x * y);
        let q_at = |u1: f64, g2: f64, g3: f64, u4: f64, u5: f64, x: f64, y: f64, c4: f64, s4: f64| -> Q3 {
            let q11 = u1 + g2 * x + g3 * c4;
            let q22 = u1 - g2 * x + g3 * c4;
            let q12 = u4 - g3 * c4;
            let q66 = u5 - g3 * c4;
            let q16 = 0.5 * g2 * y + g3 * s4;
            let q26 = 0.5 * g2 * y - g3 * s4;
            [[q11, q12, q16], [q12, q22, q26], [q16, q26, q66]]
        };
        let q = q_at(u1, g2, g3, u4, u5, x, y, c4, s4);
        // d/ds through the coefficients (ds/da11 = ds/da22 = 1), and through X, Y directly
        let qs = q_at(dc[0], dc[1], dc[2], dc[3], dc[4], x, y, c4, s4);
        let qx = q_at(0.0, g2, g3, 0.0, 0.0, 1.0, 0.0, 2.0 * x, 2.0 * y);
        let qy = q_at(0.0, g2, g3, 0.0, 0.0, 0.0, 1.0, -2.0 * y, 2.0 * x);
        let comb = |fs: f64, fx: f64, fy: f64| -> Q3 {
            std::array::from_fn(|i| std::array::from_fn(|j| fs * qs[i][j] + fx * qx[i][j] + fy * qy[i][j]))
        };
        // a11: s + 1, X + 1; a12: Y + 2; a22: s + 1, X - 1
        let (mut q, mut dq) = (q, [comb(1.0, 1.0, 0.0), comb(0.0, 0.0, 2.0), comb(1.0, -1.0, 0.0)]);
        if let Some(e) = &self.efficiency
            && s > 1e-12
        {
            // the fibre's excess over the across direction, Q'11 - Q'22 = 2 U2 = 2 g2 s, scaled
            // by eta - 1 along the fibre: dQ = (eta - 1) 2 g2 b b^T / s, b = s t1
            let c = (x / s).clamp(-1.0, 1.0);
            let (h, dh) = pchip(&e.cos2, &e.ln_eta, c);
            let eta = h.exp();
            let b = [a.a11, a.a22, a.a12];
            let k = (eta - 1.0) * 2.0 * g2 / s;
            for i in 0..3 {
                for j in 0..3 {
                    q[i][j] += k * b[i] * b[j];
                }
            }
            // d/da11: ds = 1, dX = 1, db = e0; d/da12: db = e2; d/da22: ds = 1, dX = -1, db = e1
            for (comp, (ds, dx, unit)) in [(1.0, 1.0, 0usize), (0.0, 0.0, 2), (1.0, -1.0, 1)].into_iter().enumerate() {
                let dcos = (dx * s - x * ds) / (s * s);
                let dk = (eta * dh * dcos * 2.0 * g2 + (eta - 1.0) * 2.0 * dc[1] * ds) / s - k * ds / s;
                for i in 0..3 {
                    for j in 0..3 {
                        let dbb = if i == unit { b[j] } else { 0.0 } + if j == unit { b[i] } else { 0.0 };
                        dq[comp][i][j] += dk * b[i] * b[j] + k * dbb;
                    }
                }
            }
        }
        (q, dq)
    }
}

/// A table of the shape the homogenisation measures (for the tests of this module and of the
/// optimiser's adjoint).
#[cfg(test)]
pub(crate) fn example() -> TextureLaw {
    TextureLaw {
        strengths: vec![0.0, 0.25, 0.5, 0.75, 1.0],
        q: vec![
            [60.0, 60.0, 25.0, 17.5],
            [80.0, 50.0, 24.0, 17.0],
            [130.0, 42.0, 22.0, 16.0],
            [220.0, 36.0, 20.0, 15.0],
            [400.0, 30.0, 18.0, 14.0],
        ],
        efficiency: None,
    }
}

/// Asserts that `law`'s Q is its `q_and_dq`'s, and its derivative that of central differences
/// (step 1e-6, relative 1e-5), at each of `points`.
#[cfg(test)]
pub(crate) fn assert_derivative(law: &CompositeLaw, points: &[Tensor2]) {
    for &a in points {
        let (q, dq) = law.q_and_dq(&a);
        assert_eq!(q, law.q(&a));
        let h = 1e-6;
        for (comp, dqc) in dq.iter().enumerate() {
            let bump = |e: f64| {
                let mut t = a;
                match comp {
                    0 => t.a11 += e,
                    1 => t.a12 += e,
                    _ => t.a22 += e,
                }
                law.q(&t)
            };
            let (qp, qm) = (bump(h), bump(-h));
            for i in 0..3 {
                for j in 0..3 {
                    let fd = (qp[i][j] - qm[i][j]) / (2.0 * h);
                    assert!(
                        (fd - dqc[i][j]).abs() < 1e-5 * (1.0 + fd.abs()),
                        "{a:?} comp {comp} ({i},{j}): {fd} vs {}",
                        dqc[i][j]
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::strain_rotation;

    #[test]
    fn the_law_is_the_measured_stiffness_turned_to_the_fibre() {
        let l = example();
        l.check().unwrap();
        for (k, &s) in l.strengths.iter().enumerate().skip(1) {
            for theta in [0.0, 0.4, 1.1, -0.8, std::f64::consts::FRAC_PI_2] {
                let (q, _) = l.q_and_dq(&Tensor2::from_angle(theta, s));
                let [q11, q22, q12, q66] = l.q[k];
                let local = nalgebra::Matrix3::new(q11, q12, 0.0, q12, q22, 0.0, 0.0, 0.0, q66);
                // a stiffness in axes turned by theta: Q = T^T Q' T
                let t = strain_rotation(theta);
                let want = t.transpose() * local * t;
                for i in 0..3 {
                    for j in 0..3 {
                        assert!(
                            (q[i][j] - want[(i, j)]).abs() < 1e-9 * q11,
                            "s {s} theta {theta} ({i},{j}) {q:?} {want}"
                        );
                    }
                }
            }
        }
        // isotropic at s = 0 when the measured texture is
        let (q0, _) = l.q_and_dq(&Tensor2::ZERO);
        assert!((q0[0][0] - 60.0).abs() < 1e-12 && q0[0][2].abs() < 1e-12);
    }

    #[test]
    fn the_derivative_matches_finite_differences() {
        let l = CompositeLaw::Texture(Arc::new(example()));
        assert_derivative(
            &l,
            &[Tensor2::from_angle(0.3, 0.9), Tensor2::from_angle(-1.2, 0.4), Tensor2::from_angle(2.0, 0.62)],
        );
    }

    #[test]
    fn the_efficiency_scales_the_fibres_excess_and_keeps_an_exact_derivative() {
        let e = FibreEfficiency {
            cos2: vec![-1.0, -0.5, 0.0, 0.5, 1.0],
            ln_eta: vec![-3.0, -2.5, -1.5, -0.2, 0.1],
            soft_q11: 13.0,
        };
        assert_eq!(e.check(), Ok(()));
        let l = TextureLaw { efficiency: Some(e.clone()), ..example() };
        // at strength 1 and a measured angle: the fibre-frame Q11 is Q22 plus eta of the excess,
        // the rest as measured
        for deg in [0.0f64, 30.0, 45.0, 60.0, 90.0] {
            let theta = deg.to_radians();
            let eta = e.at(theta);
            let (q, _) = l.q_and_dq(&Tensor2::from_angle(theta, 1.0));
            let [q11, q22, q12, q66] = l.q[4];
            let local = nalgebra::Matrix3::new(q22 + eta * (q11 - q22), q12, 0.0, q12, q22, 0.0, 0.0, 0.0, q66);
            let t = strain_rotation(theta);
            let want = t.transpose() * local * t;
            for i in 0..3 {
                for j in 0..3 {
                    assert!((q[i][j] - want[(i, j)]).abs() < 1e-9 * q11, "{deg} ({i},{j}) {q:?} {want}");
                }
            }
        }
        assert!(
            (e.at(0.0) - 0.1f64.exp()).abs() < 1e-12
                && (e.at(std::f64::consts::FRAC_PI_4) - (-1.5f64).exp()).abs() < 1e-12
        );
        // between equal neighbours next to a step it stays flat (no overshoot)
        let flat =
            FibreEfficiency { cos2: vec![-1.0, 0.0, 0.5, 1.0], ln_eta: vec![-3.0, -3.0, 0.0, 0.0], soft_q11: 13.0 };
        for k in 0..=40 {
            let v = flat.at(f64::from(k) * std::f64::consts::FRAC_PI_2 / 40.0);
            assert!(v <= 1.0 + 1e-12 && v >= (-3.0f64).exp() - 1e-12, "{k}: {v}");
        }
        // none at strength 0, and an exact derivative everywhere, the angle's too
        assert_eq!(l.q_and_dq(&Tensor2::ZERO).0, example().q_and_dq(&Tensor2::ZERO).0);
        let c = CompositeLaw::Texture(Arc::new(l));
        assert_derivative(
            &c,
            &[
                Tensor2::from_angle(0.3, 0.9),
                Tensor2::from_angle(-1.2, 0.4),
                Tensor2::from_angle(2.0, 0.62),
                Tensor2::from_angle(0.05, 0.97),
                Tensor2::from_angle(0.8, 0.02),
            ],
        );
    }

    #[test]
    fn a_bad_table_is_refused() {
        let mut l = example();
        l.strengths[4] = 0.9;
        assert!(l.check().is_err());
        let mut l = example();
        l.q[2][0] = f64::NAN;
        assert!(l.check().is_err());
    }
}
