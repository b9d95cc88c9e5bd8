//! Tension-field (relaxed) membrane energy: a membrane cannot carry compression; it wrinkles.
//!
//! The relaxed energy of a St. Venant-Kirchhoff membrane with any positive-definite plane-stress
//! stiffness Q is `W_r(e) = min_{A >= 0} W(e + A)` over positive semi-definite "wrinkling strains"
//! A (Voigt `e = [E11, E22, 2 E12]`, `W(e) = 1/2 e^T Q e`). The minimiser is unique and gives three
//! states:
//!
//! * **taut** (`A = 0`): the stress `S = Q e` is positive semi-definite;
//! * **slack** (`A = -e`): the strain is negative semi-definite, no stress at all;
//! * **wrinkled** (`A = beta n n^T`, rank one): for a wrinkle direction n (angle phi) the best
//!   `beta = -sigma_n / q` with `v = [n1^2, n2^2, 2 n1 n2]`, `c = Q v`, `q = v^T Q v`,
//!   `sigma_n = c^T e`, leaving `g(e, phi) = W(e) - 1/2 sigma_n^2 / q`; phi maximises
//!   `h = sigma_n^2 / q` over the directions with `sigma_n < 0`.
//!
//! Derivatives follow from the envelope theorem: the stress is `dW_r/de = Q (e + A)` in every
//! state; in the wrinkled state the exact tangent is
//! `g_ee - g_ephi g_ephi^T / g_phiphi` with `g_ee = Q - c c^T / q` and the phi-derivatives written
//! out below, so Newton keeps its quadratic convergence. The energy is C^1 across the states.
//!
//! A slack sheet has no in-plane stiffness at all (a flat pillow is slack everywhere), so the
//! model adds `residual` times the full energy: the small compressive stiffness a wrinkled sheet
//! keeps through its bending (1e-3 by default, [`RESIDUAL`]).

//!
//! # The collapse of an element's area
//!
//! Neither the relaxed energy (zero when slack) nor the residual share of St. Venant-Kirchhoff's
//! (finite at zero area) resists a triangle's area shrinking to nothing, and on verify's finest
//! textured meshes a crushed seal-band triangle did: samples/c-bend.toml's texture at 2.5 / 0.625
//! mm stopped with a band triangle pressed to 1 % of its area, its three nodes carrying all but
//! 0.02 % of the residual (the rotation-free bending divides by the area). A real sheet wrinkles
//! at a scale finer than the mesh long before that. So every triangle whose area ratio
//! `J = |F1 x F2|` (deformed over reference area) falls below [`COLLAPSE_RATIO`] adds the barrier
//! `B(J) = k (J_c - J)^3 / J` per reference volume ([`collapse`]), with `k` the larger of the
//! membrane's two axial stiffnesses: zero with its first two derivatives at `J_c`, so the energy
//! stays C^2, and never active in the wrinkling range above it. It grows without bound as the
//! area vanishes: the cubic `k (J_c - J)^3` it replaced resists with a force that stays finite at
//! `J = 0`, and on samples/finger.toml's default mesh the faces' bending crushed a triangle
//! through it to `J = 1.6e-4`, where its normal turns with every move of its nodes and Newton
//! stalls (BENCHMARKS.md, "The finger, end to end"). Its tangent keeps the convex part
//! `B'' dJ dJ^T` only: the area's own second derivative, times `B' < 0`, is singular as the area
//! vanishes. The gradient is exact, so Newton converges to the same equilibrium (BENCHMARKS.md,
//! "The samples' finest textured meshes").

use crate::material::Q3;

/// Share of the full (unrelaxed) energy kept in compression.
pub const RESIDUAL: f64 = 1e-3;

/// The area ratio below which a triangle's membrane resists the collapse of its area.
pub const COLLAPSE_RATIO: f64 = 0.2;

/// The collapse barrier of a triangle whose area ratio is `ratio`, `scale` its stiffness times its
/// reference volume (N mm): the energy and its first and second derivatives in the ratio, or None
/// above [`COLLAPSE_RATIO`] (and at an exactly vanished area, whose normal is undefined).
pub fn collapse(ratio: f64, scale: f64) -> Option<(f64, f64, f64)> {
    (ratio < COLLAPSE_RATIO && ratio > 0.0).then(|| {
        let (d, j) = (COLLAPSE_RATIO - ratio, ratio);
        let (d2, d3) = (d * d, d * d * d);
        (
            scale * d3 / j,
            -scale * (3.0 * d2 / j + d3 / (j * j)),
            scale * (6.0 * d / j + 6.0 * d2 / (j * j) + 2.0 * d3 / (j * j * j)),
        )
    })
}

/// Membrane state of one element.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Taut,
    Wrinkled,
    Slack,
}

fn mv(q: &Q3, v: &[f64; 3]) -> [f64; 3] {
    [
        q[0][0] * v[0] + q[0][1] * v[1] + q[0][2] * v[2],
        q[1][0] * v[0] + q[1][1] * v[1] + q[1][2] * v[2],
        q[2][0] * v[0] + q[2][1] * v[1] + q[2][2] * v[2],
    ]
}

fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Eigenvalues of the symmetric 2x2 tensor of a Voigt vector (`shear_factor` 1 for stresses,
/// 0.5 for engineering strains).
fn eig(v: &[f64; 3], shear_factor: f64) -> (f64, f64) {
    let (a, b, c) = (v[0], v[1], shear_factor * v[2]);
    let m = 0.5 * (a + b);
    let r = (0.25 * (a - b).powi(2) + c * c).sqrt();
    (m + r, m - r)
}

struct Dir {
    sigma: f64,
    q: f64,
    c: [f64; 3],
}

fn dir_terms(qm: &Q3, s: &[f64; 3], phi: f64) -> (Dir, [f64; 3], [f64; 3], [f64; 3]) {
    let (sn, cs) = phi.sin_cos();
    let v = [cs * cs, sn * sn, 2.0 * cs * sn];
    let (s2, c2) = (2.0 * phi).sin_cos();
    let v1 = [-s2, s2, 2.0 * c2];
    let v2 = [-2.0 * c2, 2.0 * c2, -4.0 * s2];
    let c = mv(qm, &v);
    let d = Dir { sigma: dot3(&v, s), q: dot3(&v, &c), c };
    (d, v, v1, v2)
}

/// `sigma_n` and `q` of the direction `psi = 2 phi` as trigonometric polynomials:
/// `sigma = s0 + s1 cos + s2 sin`, `q = q0 + q1 cos + q2 sin + q11 cos^2 + q12 cos sin + q22 sin^2`.
struct Trig {
    s: [f64; 3],
    q: [f64; 6],
}

impl Trig {
    fn new(qm: &Q3, stress: &[f64; 3]) -> Trig {
        let a = [[0.5, 0.5, 0.0], [0.5, -0.5, 0.0], [0.0, 0.0, 1.0]];
        let qa = a.map(|ai| mv(qm, &ai));
        let qq = |i: usize, j: usize| dot3(&a[i], &qa[j]);
        Trig {
            s: [dot3(&a[0], stress), dot3(&a[1], stress), dot3(&a[2], stress)],
            q: [qq(0, 0), 2.0 * qq(0, 1), 2.0 * qq(0, 2), qq(1, 1), 2.0 * qq(1, 2), qq(2, 2)],
        }
    }

    fn sigma(&self, c: f64, s: f64) -> (f64, f64, f64) {
        let [s0, s1, s2] = self.s;
        (s0 + s1 * c + s2 * s, -s1 * s + s2 * c, -s1 * c - s2 * s)
    }

    fn qd(&self, c: f64, s: f64) -> (f64, f64, f64) {
        let [q0, q1, q2, q11, q12, q22] = self.q;
        let (c2, s2) = (c * c - s * s, 2.0 * s * c);
        let q = q0 + q1 * c + q2 * s + q11 * c * c + q12 * c * s + q22 * s * s;
        // cos^2 = (1 + cos 2)/2, cos sin = sin 2 / 2, sin^2 = (1 - cos 2)/2
        let d1 = -q1 * s + q2 * c - q11 * s2 + q12 * c2 + q22 * s2;
        let d2 = -q1 * c - q2 * s - 2.0 * q11 * c2 - 2.0 * q12 * s2 + 2.0 * q22 * c2;
        (q, d1, d2)
    }

    /// h = sigma^2 / q where sigma < 0, else 0.
    fn h(&self, c: f64, s: f64) -> f64 {
        let (sg, _, _) = self.sigma(c, s);
        if sg < 0.0 { sg * sg / self.qd(c, s).0 } else { 0.0 }
    }

    /// `g = 2 sigma' q - sigma q'` (zero where h is stationary) and its derivative.
    fn stationarity(&self, c: f64, s: f64) -> (f64, f64) {
        let (sg, sg1, sg2) = self.sigma(c, s);
        let (q, q1, q2) = self.qd(c, s);
        (2.0 * sg1 * q - sg * q1, 2.0 * sg2 * q + sg1 * q1 - sg * q2)
    }
}

/// `(sin, cos)` of `psi = 2 phi` for the 180 directions phi = 0, 1, ..., 179 degrees.
fn scan_table() -> &'static [(f64, f64); 180] {
    static TABLE: std::sync::OnceLock<[(f64, f64); 180]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|k| (2.0 * std::f64::consts::PI * k as f64 / 180.0).sin_cos()))
}

/// Relaxed energy density, stress and tangent at engineering strain `e`.
pub fn relaxed(qm: &Q3, e: &[f64; 3]) -> (f64, [f64; 3], [[f64; 3]; 3], State) {
    let s = mv(qm, e);
    let w = 0.5 * dot3(e, &s);
    let (_, smin) = eig(&s, 1.0);
    if smin >= 0.0 {
        return (w, s, *qm, State::Taut);
    }
    let (emax, _) = eig(e, 0.5);
    if emax <= 0.0 {
        return (0.0, [0.0; 3], [[0.0; 3]; 3], State::Slack);
    }
    // wrinkle direction: maximise h over phi. With psi = 2 phi, v = a0 + a1 cos psi + a2 sin psi,
    // so sigma_n is a first-order and q a second-order trigonometric polynomial in psi: scan a
    // table of 180 directions (one degree of phi) with a few flops each, then polish the best by
    // Newton on the stationarity condition, bracketed by the scan's neighbours
    let tp = Trig::new(qm, &s);
    // the most compressive principal direction of the stress, where sigma_n < 0 for certain
    let smin_dir = 0.5 * (2.0 * s[2]).atan2(s[0] - s[1]) + std::f64::consts::FRAC_PI_2;
    let (c0, s0) = (2.0 * smin_dir).sin_cos();
    let mut best = (tp.h(s0, c0), smin_dir);
    for (k, &(sn, cs)) in scan_table().iter().enumerate() {
        let h = tp.h(cs, sn);
        if h > best.0 {
            best = (h, std::f64::consts::PI * k as f64 / 180.0);
        }
    }
    let step = std::f64::consts::PI / 180.0;
    let (lo, hi) = (2.0 * (best.1 - step), 2.0 * (best.1 + step));
    let mut psi = 2.0 * best.1;
    for _ in 0..30 {
        let (sn, cs) = psi.sin_cos();
        let (g, g1) = tp.stationarity(cs, sn);
        if g1 == 0.0 || !g.is_finite() || !g1.is_finite() {
            break;
        }
        let next = (psi - g / g1).clamp(lo, hi);
        let done = (next - psi).abs() < 1e-15;
        psi = next;
        if done {
            break;
        }
    }
    // keep the polished direction only if it is no worse than the scan's best
    let (sn, cs) = psi.sin_cos();
    if tp.h(cs, sn) >= best.0 {
        best = (tp.h(cs, sn), 0.5 * psi);
    }
    let mut phi = best.1;
    let derivs = |phi: f64| {
        let (d, _v, v1, v2) = dir_terms(qm, &s, phi);
        let (sg, q) = (d.sigma, d.q);
        let (sg1, sg2) = (dot3(&v1, &s), dot3(&v2, &s));
        let qv1 = mv(qm, &v1);
        let q1 = 2.0 * dot3(&v1, &d.c);
        let q2 = 2.0 * (dot3(&v2, &d.c) + dot3(&v1, &qv1));
        let h1 = 2.0 * sg * sg1 / q - sg * sg * q1 / (q * q);
        let h2 = 2.0 * (sg1 * sg1 + sg * sg2) / q - 4.0 * sg * sg1 * q1 / (q * q) - sg * sg * q2 / (q * q)
            + 2.0 * sg * sg * q1 * q1 / (q * q * q);
        (d, v1, qv1, sg1, q1, h1, h2)
    };
    for _ in 0..4 {
        let (_, _, _, _, _, h1, h2) = derivs(phi);
        if h2 >= 0.0 || !h1.is_finite() {
            break;
        }
        let dphi = -h1 / h2;
        if dphi.abs() > 1e-3 {
            break;
        }
        phi += dphi;
    }
    let (d, _v1, qv1, sg1, q1, _h1, h2) = derivs(phi);
    if d.sigma >= 0.0 {
        // no compressive direction after all (round-off at the taut boundary)
        return (w, s, *qm, State::Taut);
    }
    let beta = -d.sigma / d.q;
    // relaxed stress S = Q (e + beta v) = s + beta c
    let stress = [s[0] + beta * d.c[0], s[1] + beta * d.c[1], s[2] + beta * d.c[2]];
    let wr = w - 0.5 * d.sigma * d.sigma / d.q;
    // tangent: g_ee - m m^T / g_pp
    let (sg, q) = (d.sigma, d.q);
    let mut t = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = qm[i][j] - d.c[i] * d.c[j] / q;
        }
    }
    let gpp = -0.5 * h2;
    if gpp > 1e-14 * q {
        // m = d/de (dg/dphi) = -1/2 dh'/de, dh'/de = 2 (sg1 c + sg Q v1) / q - 2 sg q1 c / q^2
        let m: [f64; 3] =
            std::array::from_fn(|i| -0.5 * (2.0 * (sg1 * d.c[i] + sg * qv1[i]) / q - 2.0 * sg * q1 * d.c[i] / (q * q)));
        for i in 0..3 {
            for j in 0..3 {
                t[i][j] -= m[i] * m[j] / gpp;
            }
        }
    }
    (wr, stress, t, State::Wrinkled)
}

/// The model's membrane law: relaxed energy plus `residual` ([`RESIDUAL`] in the model) times
/// the full energy.
pub fn membrane(qm: &Q3, e: &[f64; 3], relax: bool, residual: f64) -> (f64, [f64; 3], [[f64; 3]; 3]) {
    let s = mv(qm, e);
    let w = 0.5 * dot3(e, &s);
    if !relax {
        return (w, s, *qm);
    }
    let (wr, sr, tr, _) = relaxed(qm, e);
    let k = residual;
    let stress = std::array::from_fn(|i| sr[i] + k * s[i]);
    let mut t = tr;
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] += k * qm[i][j];
        }
    }
    (wr + k * w, stress, t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Tensor2;
    use crate::material::Micromechanics;
    use crate::material::{composite, isotropic_q, q_of};

    fn materials() -> Vec<Q3> {
        let b = composite(8000.0, 0.49, 10.0, 0.49, 0.5, Micromechanics::RuleOfMixtures).coefficients();
        vec![
            isotropic_q(10.0, 0.49),
            isotropic_q(5.0, 0.2),
            q_of(&b, &Tensor2::from_angle(0.4, 1.0)),
            q_of(&b, &Tensor2::from_angle(1.3, 0.6)),
        ]
    }

    #[test]
    fn states_and_limits() {
        let q = isotropic_q(10.0, 0.3);
        assert_eq!(relaxed(&q, &[0.01, 0.02, 0.0]).3, State::Taut);
        assert_eq!(relaxed(&q, &[-0.01, -0.02, 0.001]).3, State::Slack);
        // uniaxial tension with lateral compression: a wrinkled, uniaxial state whose energy is
        // the 1-D one, 1/2 E e^2
        let (w, s, _, st) = relaxed(&q, &[0.01, -0.02, 0.0]);
        assert_eq!(st, State::Wrinkled);
        assert!((w - 0.5 * 10.0 * 0.01f64.powi(2)).abs() < 1e-12, "{w}");
        assert!((s[0] - 0.1).abs() < 1e-10 && s[1].abs() < 1e-10 && s[2].abs() < 1e-10, "{s:?}");
    }

    #[test]
    fn relaxed_energy_never_exceeds_the_full_one_and_its_derivatives_are_exact() {
        let mut seed = 1u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for q in materials() {
            for _ in 0..300 {
                let e = [0.03 * rnd(), 0.03 * rnd(), 0.03 * rnd()];
                let (wr, s, t, state) = relaxed(&q, &e);
                let full = 0.5 * dot3(&e, &mv(&q, &e));
                assert!(wr <= full + 1e-15 && wr >= -1e-18);
                // stress = dW/de and tangent = dS/de by central differences
                let h = 1e-7;
                for k in 0..3 {
                    let mut ep = e;
                    ep[k] += h;
                    let mut em = e;
                    em[k] -= h;
                    let (wp, sp, _, stp) = relaxed(&q, &ep);
                    let (wm, sm, _, stm) = relaxed(&q, &em);
                    let fd = (wp - wm) / (2.0 * h);
                    // relative to the material's stress scale at this strain
                    let scale = q[0][0].abs().max(q[1][1].abs()) * e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    assert!((fd - s[k]).abs() <= 1e-6 * scale, "{state:?}: dW/de{k} {fd} vs {}", s[k]);
                    if stp == state && stm == state {
                        for i in 0..3 {
                            let fdt = (sp[i] - sm[i]) / (2.0 * h);
                            assert!(
                                (fdt - t[i][k]).abs() <= 1e-5 * t[i][k].abs().max(q[0][0].abs() * 1e-3),
                                "{state:?}: T[{i}][{k}] {fdt} vs {}",
                                t[i][k]
                            );
                        }
                    }
                }
                // the relaxed stress carries no compression
                let (_, smin) = eig(&s, 1.0);
                assert!(smin >= -1e-9 * q[0][0], "{state:?}: compressive stress {smin}");
            }
        }
    }
}
