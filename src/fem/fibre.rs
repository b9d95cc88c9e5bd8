//! The fibres' stretch averaged at the nodes: a membrane of linear triangles that does not lock
//! when stiff fibres cross the mesh lines.
//!
//! # Why
//!
//! A faceted surface bends only by folding along mesh lines, and a surface whose fibres are
//! some 500 times stiffer than the matrix can bend without stretching them only in the ways
//! that keep them straight and unstretched: where it is doubly curved (a pillow's ends), about
//! lines along the fibres. With fibres at 45 degrees on the union jack half the triangles have
//! no edge along them; at 30 degrees none has. There each triangle's constant fibre strain is
//! one more constraint on the bent surface, two per node, and the membrane locks. Measured on a
//! free 80 x 40 mm pillow at 45 degrees and 0.1 kPa (BENCHMARKS.md, "Code verification in
//! bending"), the one-face height converged from below at order 0.7 (1.245 / 1.399 / 1.495 mm
//! at 2.5 / 1.25 / 0.625 mm, where CalculiX's quadratic shells gave 1.444 / 1.528 / 1.550),
//! while at 0 and 90 degrees, where every triangle has an edge along the fibres, the two codes
//! agreed within 0.2 % at 1.25 mm. With the fibres averaged at the nodes: 1.515 / 1.534 /
//! 1.542 mm.
//!
//! # How
//!
//! Each triangle's plane-stress law is split into a fibre part and the rest,
//! `Q = k v v^T + Q_rest`, with `v = [a1^2, a2^2, a1 a2]` the fibre direction a (the direction
//! of the largest uniaxial modulus `E(a) = 1 / (v^T Q^-1 v)`) in the Voigt order of the strain,
//! and `k = E(a) - E(a_perp)`: the rest keeps the modulus across the fibres along them too, and
//! is positive definite (the smallest modulus over all directions would do as well, but an
//! orthotropic law has two equal minima, and their maximum is not differentiable). The rest
//! stays on the triangle; the fibre part's strain `eps_T = v^T e_T` is averaged at each node
//! over the triangles of one surface around it, weighted by their shares `A_T t_T k_T / 3`, and
//! its energy is `1/2 K_n eps_n^2` with `K_n` the sum of the shares: one constraint per node
//! instead of two, as the average nodal pressure of Bonet & Burton (1998) does for
//! incompressibility. A uniform strain gives every triangle's own energy back exactly. In the tension-field model the fibres carry no
//! compression: a node's average below zero keeps the model's residual share of its energy.
//! The two faces, and the seal band, are separate surfaces: a seam node has one average per face.

use crate::material::Q3;
use crate::mesh::Mesh;

/// The fibre part of one triangle's law: its direction in the strain's Voigt order and its
/// stiffness (MPa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fibre {
    pub v: [f64; 3],
    pub k: f64,
    /// The direction (rad) of the law's largest uniaxial modulus and that modulus; the modulus
    /// across it.
    pub stiffest: (f64, f64),
    pub across: f64,
}

/// Below this share of the largest uniaxial modulus a law is taken as isotropic: no fibre part.
const ISOTROPIC: f64 = 1e-6;

fn inverse(q: &Q3) -> Option<Q3> {
    let m = nalgebra::Matrix3::from_fn(|i, j| q[i][j]);
    let i = m.try_inverse()?;
    Some(std::array::from_fn(|r| std::array::from_fn(|c| i[(r, c)])))
}

fn voigt(theta: f64) -> [f64; 3] {
    let (s, c) = theta.sin_cos();
    [c * c, s * s, c * s]
}

fn compliance_along(ci: &Q3, theta: f64) -> f64 {
    let v = voigt(theta);
    (0..3).map(|i| (0..3).map(|j| v[i] * ci[i][j] * v[j]).sum::<f64>()).sum()
}

/// The fibre part of the law `q` and the rest, `q - k v v^T`; `None` for an isotropic (or
/// singular) law.
pub fn split(q: &Q3) -> Option<(Fibre, Q3)> {
    let ci = inverse(q)?;
    // the uniaxial compliance is a trigonometric polynomial of degree 4 in the angle: sampled
    // every half degree, then the best sample refined by golden sections
    let samples = 360;
    let at = |k: usize| std::f64::consts::PI * k as f64 / samples as f64;
    let c: Vec<f64> = (0..samples).map(|k| compliance_along(&ci, at(k))).collect();
    let (kmin, _) = c.iter().enumerate().fold((0, f64::MAX), |b, (k, &v)| if v < b.1 { (k, v) } else { b });
    let theta = stationary(&ci, at(kmin));
    let across = theta + std::f64::consts::FRAC_PI_2;
    let (emax, emin) = (1.0 / compliance_along(&ci, theta), 1.0 / compliance_along(&ci, across));
    let k = emax - emin;
    if !(k > ISOTROPIC * emax) || !k.is_finite() {
        return None;
    }
    let v = voigt(theta);
    let rest = std::array::from_fn(|i| std::array::from_fn(|j| q[i][j] - k * v[i] * v[j]));
    Some((Fibre { v, k, stiffest: (theta, emax), across: emin }, rest))
}

/// The first and second derivatives of the Voigt direction `v(theta)`.
fn voigt_derivatives(theta: f64) -> ([f64; 3], [f64; 3]) {
    let (s2, c2) = (2.0 * theta).sin_cos();
    ([-s2, s2, c2], [-2.0 * c2, 2.0 * c2, -2.0 * s2])
}

fn quad(a: &[f64; 3], m: &Q3, b: &[f64; 3]) -> f64 {
    (0..3).map(|i| (0..3).map(|j| a[i] * m[i][j] * b[j]).sum::<f64>()).sum()
}

/// The compliance's first and second derivatives along the angle.
fn compliance_derivatives(ci: &Q3, theta: f64) -> (f64, f64) {
    let v = voigt(theta);
    let (d1, d2) = voigt_derivatives(theta);
    (2.0 * quad(&d1, ci, &v), 2.0 * (quad(&d2, ci, &v) + quad(&d1, ci, &d1)))
}

/// The stationary angle of the uniaxial compliance next to `theta` (Newton, from a sample half
/// a degree from it, to round-off).
fn stationary(ci: &Q3, mut theta: f64) -> f64 {
    for _ in 0..30 {
        let (d1, d2) = compliance_derivatives(ci, theta);
        if d2 == 0.0 {
            break;
        }
        let step = (d1 / d2).clamp(-0.01, 0.01);
        theta -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    theta
}

/// `dL/dQ` of a triangle whose law `q` was split into `fib` and a rest, from `dL/dQ_rest`
/// (`g_rest`, symmetric), `dL/dk` and `dL/dv`: the split's own derivatives (the moduli's by the
/// envelope theorem, the stiffest direction's by its stationarity) chained in.
pub fn sensitivity(q: &Q3, fib: &Fibre, g_rest: &Q3, l_k: f64, l_v: [f64; 3]) -> Q3 {
    let Some(ci) = inverse(q) else { return *g_rest };
    let v = fib.v;
    let k = fib.k;
    let gv: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| g_rest[i][j] * v[j]).sum());
    // dL = G_rest : dQ + alpha dk + beta . dv
    let alpha = l_k - (0..3).map(|i| v[i] * gv[i]).sum::<f64>();
    let beta: [f64; 3] = std::array::from_fn(|i| l_v[i] - 2.0 * k * gv[i]);
    let mv = |m: &Q3, a: &[f64; 3]| -> [f64; 3] { std::array::from_fn(|i| (0..3).map(|j| m[i][j] * a[j]).sum()) };
    // dE = E^2 (u^T dQ u - c'(theta) dtheta) with u = C v(theta); c' = 0 at the stiffest
    // direction, which turns by dtheta = 2 (C v')^T dQ (C v) / c''
    let (t1, e1) = fib.stiffest;
    let (t2, e2) = (t1 + std::f64::consts::FRAC_PI_2, fib.across);
    let u1 = mv(&ci, &voigt(t1));
    let u2 = mv(&ci, &voigt(t2));
    let (d1, _) = voigt_derivatives(t1);
    let w1 = mv(&ci, &d1);
    let (_, c2) = compliance_derivatives(&ci, t1);
    let (slope_across, _) = compliance_derivatives(&ci, t2);
    let along = (0..3).map(|i| beta[i] * d1[i]).sum::<f64>() + alpha * e2 * e2 * slope_across;
    let turn = if c2 != 0.0 { along * 2.0 / c2 } else { 0.0 };
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            g_rest[i][j]
                + alpha * (e1 * e1 * u1[i] * u1[j] - e2 * e2 * u2[i] * u2[j])
                + turn * 0.5 * (w1[i] * u1[j] + u1[i] * w1[j])
        })
    })
}

/// One node's average over the triangles of one surface around it.
#[derive(Debug, Clone)]
pub struct NodeFibre {
    /// The stencil: every node of those triangles.
    pub nodes: Vec<usize>,
    /// (triangle, its weight in the average, its corners' places in `nodes`).
    pub tris: Vec<(usize, f64, [usize; 3])>,
    /// `K_n`, N mm (the sum of the triangles' shares `A t k / 3`).
    pub stiff: f64,
}

/// Every node's averages, from the triangles' fibre parts and shares (`A_T t_T`); nodes with no
/// fibre around them get none. `group` separates the surfaces (the faces and the seal band).
pub fn averages(
    mesh: &Mesh,
    fibres: &[Option<Fibre>],
    area_thickness: &[f64],
    group: impl Fn(usize) -> u8,
) -> Vec<NodeFibre> {
    use std::collections::BTreeMap;
    let mut around: BTreeMap<(usize, u8), Vec<usize>> = BTreeMap::new();
    for (t, tr) in mesh.tris.iter().enumerate() {
        if fibres[t].is_some() {
            for &n in &tr.n {
                around.entry((n, group(t))).or_default().push(t);
            }
        }
    }
    let mut out = Vec::with_capacity(around.len());
    for (_, ts) in around {
        let share = |t: usize| area_thickness[t] * fibres[t].map_or(0.0, |f| f.k) / 3.0;
        let stiff: f64 = ts.iter().map(|&t| share(t)).sum();
        if !(stiff > 0.0) {
            continue;
        }
        let mut nodes: Vec<usize> = Vec::new();
        let mut tris = Vec::with_capacity(ts.len());
        for &t in &ts {
            let places = mesh.tris[t].n.map(|m| match nodes.iter().position(|&q| q == m) {
                Some(i) => i,
                None => {
                    nodes.push(m);
                    nodes.len() - 1
                }
            });
            tris.push((t, share(t) / stiff, places));
        }
        out.push(NodeFibre { nodes, tris, stiff });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::isotropic_q;

    /// The law `q1` of fibres along local 1, turned so the fibres point at `theta` from x.
    fn turned(q1: &Q3, theta: f64) -> Q3 {
        let (s, c) = theta.sin_cos();
        // global engineering strains to the local ones
        let t = [[c * c, s * s, c * s], [s * s, c * c, -c * s], [-2.0 * c * s, 2.0 * c * s, c * c - s * s]];
        std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..3).map(|a| (0..3).map(|b| t[a][i] * q1[a][b] * t[b][j]).sum::<f64>()).sum())
        })
    }

    #[test]
    fn the_split_finds_the_fibres_and_leaves_a_positive_definite_rest() {
        let q1 = [[3343.0, 6.5, 0.0], [6.5, 6.7, 0.0], [0.0, 0.0, 2.3]];
        for deg in [0.0f64, 30.0, 45.0, 90.0, 137.0] {
            let q = turned(&q1, deg.to_radians());
            let (f, rest) = split(&q).expect("anisotropic");
            let a = voigt(deg.to_radians());
            assert!((0..3).all(|i| (f.v[i] - a[i]).abs() < 1e-9), "{deg}: {:?} against {a:?}", f.v);
            let m = nalgebra::Matrix3::from_fn(|i, j| rest[i][j]);
            let ev = m.symmetric_eigen().eigenvalues;
            assert!(ev.min() > 0.0, "{deg}: {ev:?}");
            // the rest's modulus along the fibres is the law's across them
            let ci = inverse(&rest).unwrap();
            let e_rest = 1.0 / compliance_along(&ci, deg.to_radians());
            let across = 1.0 / compliance_along(&inverse(&q).unwrap(), (deg + 90.0).to_radians());
            assert!((e_rest - across).abs() < 1e-6 * across, "{deg}: {e_rest} against {across}");
            assert!(
                (f.k + across - 1.0 / compliance_along(&inverse(&q).unwrap(), deg.to_radians())).abs() < 1e-6 * f.k
            );
        }
        assert!(split(&isotropic_q(20.0, 0.49)).is_none());
    }

    #[test]
    fn the_splits_sensitivity_matches_finite_differences() {
        // L(Q) = G : Q_rest + l_k k + l_v . v for fixed G, l_k, l_v: its gradient is what
        // `sensitivity` chains
        let q1 = [[3343.0, 6.5, 0.0], [6.5, 6.7, 0.0], [0.0, 0.0, 2.3]];
        let q = turned(&q1, 0.7);
        let g = [[0.3, -0.2, 0.1], [-0.2, 0.7, 0.05], [0.1, 0.05, -0.4]];
        let (l_k, l_v) = (0.013, [1.7, -0.6, 2.2]);
        let l = |q: &Q3| {
            let (f, rest) = split(q).unwrap();
            let gr: f64 = (0..3).map(|i| (0..3).map(|j| g[i][j] * rest[i][j]).sum::<f64>()).sum();
            gr + l_k * f.k + (0..3).map(|i| l_v[i] * f.v[i]).sum::<f64>()
        };
        let (f, _) = split(&q).unwrap();
        let s = sensitivity(&q, &f, &g, l_k, l_v);
        for (i, j) in [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)] {
            // a symmetric perturbation of entries ij and ji
            let h = 1e-6 * q[i][j].abs().max(1.0);
            let bump = |sgn: f64| {
                let mut p = q;
                p[i][j] += sgn * h;
                if i != j {
                    p[j][i] += sgn * h;
                }
                l(&p)
            };
            let fd = (bump(1.0) - bump(-1.0)) / (2.0 * h);
            let an = if i == j { s[i][j] } else { s[i][j] + s[j][i] };
            assert!((fd - an).abs() <= 1e-5 * an.abs().max(1.0), "({i}, {j}): {fd} against {an}");
        }
    }
}
