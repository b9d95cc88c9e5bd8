//! The material model: a stiff/soft composite homogenised into a transversely isotropic solid
//! (eq 6 of the seed paper), rotated by the orientation tensor with the Advani-Tucker form
//! (eq 7), and reduced to plane stress for the shell.
//!
//! ```text
//! C^r_ijkl = B1 a_ij a_kl + B2 (a_ij d_kl + a_kl d_ij)
//!          + B3 (a_ik d_jl + a_il d_jk + a_jk d_il + a_jl d_ik) + B4 d_ij d_kl + B5 (d_ik d_jl + d_il d_jk)
//! B1 = C1111 + C2222 - 2 C1122 - 4 C1212,  B2 = C1122 - C2233,  B3 = C1212 + (C2233 - C2222) / 2,
//! B4 = C2233,  B5 = (C2222 - C2233) / 2        (fibre axis 1)
//! ```
//!
//! For a rank-one `a = p p` this is exactly the transversely isotropic tensor rotated to `p`;
//! for `a = 0` it is isotropic (lambda = B4, mu = B5); in between (trace < 1, the optimiser's
//! relaxation) it interpolates. The homogenisation law is a named setting: rule of mixtures
//! (Voigt along the fibre, Reuss across) or Halpin-Tsai (xi = 2 for E2, 1 for G12).
//!
//! Plane stress: `Q_ab = C_ab - C_a3 C_3b / C_33` over the in-plane Voigt components
//! (11, 22, 12), with engineering shear strain, so the energy density is `1/2 e^T Q e` with
//! `e = [E11, E22, 2 E12]`.
//!
//! A shell triangle that a texture's edge crosses holds both phases: [`laminate_q`] gives it the
//! stiffness of a fine laminate of the two with the interface's direction (strain along the
//! interface and the tractions across it continuous, the rest jumping between the layers): stiff
//! like a rule of mixtures along the edge, soft like the inverse rule across it. An
//! area-weighted mixture instead makes a half-covered triangle nearly as stiff as the patch in
//! every direction, which widens the patches by a fraction of a triangle along every edge.

pub mod law;

use std::sync::Arc;

use crate::field::Tensor2;
use serde::{Deserialize, Serialize};

pub use law::{CompositeLaw, FibreEfficiency, TextureLaw};

/// One isotropic constituent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Display name.
    pub name: String,
    /// Young's modulus, MPa.
    pub youngs_modulus_mpa: f64,
    /// Poisson's ratio. Default 0.49 (the paper's value for both materials).
    #[serde(default = "default_poisson")]
    pub poisson_ratio: f64,
    /// Thickness, mm.
    pub thickness_mm: f64,
    /// Bending rigidity, N mm (the plate bending stiffness D per unit width: moment per unit
    /// width over curvature), as a cantilever (ASTM D1388: `G = w c^3`) or KES-FB2 pure-bending
    /// test measures it. None: the plate value `E t^3 / (12 (1 - nu^2))` of a solid layer of the
    /// material ([`Material::rigidity`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bending_rigidity_nmm: Option<f64>,
}

fn default_poisson() -> f64 {
    0.49
}

impl Material {
    /// The plate bending stiffness of a solid layer of the material, `E t^3 / (12 (1 - nu^2))`,
    /// N mm.
    pub fn plate_rigidity(&self) -> f64 {
        self.youngs_modulus_mpa * self.thickness_mm.powi(3) / (12.0 * (1.0 - self.poisson_ratio.powi(2)))
    }

    /// The bending rigidity: the given one, else the plate value.
    pub fn rigidity(&self) -> f64 {
        self.bending_rigidity_nmm.unwrap_or_else(|| self.plate_rigidity())
    }
}

/// The bending rigidity of a stiff patch bonded on the soft base, N mm: the two layers bend about
/// their common neutral plane (parallel-axis theorem), each with its own rigidity, plus the
/// membrane stiffnesses `(E t)` of the layers at their distance `d = (t_s + t_m) / 2` apart:
///
/// ```text
/// D = D_s + D_m + (E t)_s (E t)_m / ((E t)_s + (E t)_m) d^2
/// ```
///
/// With plate rigidities for both layers this is the exact bending stiffness of a bonded
/// two-layer plate (without the membrane-bending coupling of its offset neutral plane). A fabric
/// patch bends by the sliding of its fibres, so its measured rigidity replaces `E t^3 / 12`,
/// while it still carries the bonded base's membrane force at the offset.
pub fn laminate_rigidity(stiff: &Material, soft: &Material) -> f64 {
    let (es, em) = (stiff.youngs_modulus_mpa * stiff.thickness_mm, soft.youngs_modulus_mpa * soft.thickness_mm);
    let d = 0.5 * (stiff.thickness_mm + soft.thickness_mm);
    stiff.rigidity() + soft.rigidity() + es * em / (es + em) * d * d
}

/// The bending stiffness matrix (N mm, Voigt order of the curvature `(k11, k22, 2 k12)`) of an
/// isotropic plate of rigidity `d` and Poisson's ratio `nu`.
pub fn isotropic_bending(d: f64, nu: f64) -> Q3 {
    [[d, nu * d, 0.0], [nu * d, d, 0.0], [0.0, 0.0, 0.5 * (1.0 - nu) * d]]
}

/// Homogenisation law for the stiff/soft composite.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Micromechanics {
    /// Voigt along the fibre, Reuss across it.
    #[default]
    RuleOfMixtures,
    /// Halpin-Tsai with xi = 2 for E2 and xi = 1 for G12.
    HalpinTsai,
    /// Measured on textures grown with the scene's pattern settings ([`TextureLaw`], computed by
    /// [`crate::homogenise`]).
    Texture,
}

/// The resolved material pair.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaterialPair {
    pub stiff: Material,
    pub soft: Material,
    pub stiff_fraction: f64,
    pub micromechanics: Micromechanics,
    /// The measured texture law, present when `micromechanics` is `Texture`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub texture_law: Option<Arc<TextureLaw>>,
}

impl MaterialPair {
    /// The stiff phase's effective modulus in a shell of the base's thickness: the patch and the
    /// base under it stretch together, `(E_s t_s + E_m t_m) / t_m`.
    pub fn stiff_modulus(&self) -> f64 {
        (self.stiff.youngs_modulus_mpa * self.stiff.thickness_mm
            + self.soft.youngs_modulus_mpa * self.soft.thickness_mm)
            / self.soft.thickness_mm
    }

    /// The law of a continuous design's triangles at stiff fraction `vf`: the measured texture
    /// law where the pair has one, else eq 7 with the pair's micromechanics (rule of mixtures
    /// when the texture law is asked for but absent; [`crate::fem::pillow::build`] refuses that
    /// case before any triangle is made).
    pub fn law(&self, vf: f64) -> CompositeLaw {
        if let (Micromechanics::Texture, Some(t)) = (self.micromechanics, &self.texture_law) {
            return CompositeLaw::Texture(t.clone());
        }
        let rule = if self.micromechanics == Micromechanics::HalpinTsai {
            Micromechanics::HalpinTsai
        } else {
            Micromechanics::RuleOfMixtures
        };
        CompositeLaw::Eq7(
            composite(
                self.stiff_modulus(),
                self.stiff.poisson_ratio,
                self.soft.youngs_modulus_mpa,
                self.soft.poisson_ratio,
                vf,
                rule,
            )
            .coefficients(),
        )
    }
}

/// A transversely isotropic material, fibre axis 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransverselyIsotropic {
    pub e1: f64,
    pub e2: f64,
    pub nu12: f64,
    pub nu23: f64,
    pub g12: f64,
}

/// The homogenised constants of a composite of `vf` stiff (`ef`, `nuf`) in soft (`em`, `num`).
pub fn composite(ef: f64, nuf: f64, em: f64, num: f64, vf: f64, law: Micromechanics) -> TransverselyIsotropic {
    let vm = 1.0 - vf;
    let gf = ef / (2.0 * (1.0 + nuf));
    let gm = em / (2.0 * (1.0 + num));
    let e1 = vf * ef + vm * em;
    let nu12 = vf * nuf + vm * num;
    let (e2, g12) = match law {
        Micromechanics::RuleOfMixtures | Micromechanics::Texture => {
            (1.0 / (vf / ef + vm / em), 1.0 / (vf / gf + vm / gm))
        }
        Micromechanics::HalpinTsai => {
            let ht = |pf: f64, pm: f64, xi: f64| {
                let eta = (pf / pm - 1.0) / (pf / pm + xi);
                pm * (1.0 + xi * eta * vf) / (1.0 - eta * vf)
            };
            (ht(ef, em, 2.0), ht(gf, gm, 1.0))
        }
    };
    TransverselyIsotropic { e1, e2, nu12, nu23: 0.49, g12 }
}

/// A 6x6 matrix in Voigt order (11, 22, 33, 23, 13, 12) with tensor (not engineering) shear
/// components: `C[I][J] = C_ijkl`.
pub type Voigt6 = [[f64; 6]; 6];

const PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

/// Inverse of a 3x3 matrix (the compliance of a physical material is always invertible; a
/// singular one here means the constants are not physical and yields non-finite values, which
/// the scene validation prevents).
fn inverse3(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let a = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
    let inv = a.try_inverse().unwrap_or_else(|| nalgebra::Matrix3::from_element(f64::NAN));
    std::array::from_fn(|i| std::array::from_fn(|j| inv[(i, j)]))
}

impl TransverselyIsotropic {
    /// The stiffness tensor C^t (fibre axis 1).
    pub fn stiffness(&self) -> Voigt6 {
        let TransverselyIsotropic { e1, e2, nu12, nu23, g12 } = *self;
        let s = [
            [1.0 / e1, -nu12 / e1, -nu12 / e1],
            [-nu12 / e1, 1.0 / e2, -nu23 / e2],
            [-nu12 / e1, -nu23 / e2, 1.0 / e2],
        ];
        let c = inverse3(s);
        let g23 = e2 / (2.0 * (1.0 + nu23));
        let mut out = [[0.0; 6]; 6];
        for i in 0..3 {
            for j in 0..3 {
                out[i][j] = c[i][j];
            }
        }
        out[3][3] = g23;
        out[4][4] = g12;
        out[5][5] = g12;
        out
    }

    /// The Advani-Tucker coefficients B1..B5 of eq 7.
    pub fn coefficients(&self) -> [f64; 5] {
        let c = self.stiffness();
        let (c1111, c1122, c2222, c2233, c1212) = (c[0][0], c[0][1], c[1][1], c[1][2], c[5][5]);
        [
            c1111 + c2222 - 2.0 * c1122 - 4.0 * c1212,
            c1122 - c2233,
            c1212 + 0.5 * (c2233 - c2222),
            c2233,
            0.5 * (c2222 - c2233),
        ]
    }
}

/// Eq 7: the stiffness rotated by a (3x3, symmetric) orientation tensor.
pub fn rotated(b: &[f64; 5], a: &[[f64; 3]; 3]) -> Voigt6 {
    let d = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
    let mut out = [[0.0; 6]; 6];
    for (p, &(i, j)) in PAIRS.iter().enumerate() {
        for (q, &(k, l)) in PAIRS.iter().enumerate() {
            out[p][q] = b[0] * a[i][j] * a[k][l]
                + b[1] * (a[i][j] * d(k, l) + a[k][l] * d(i, j))
                + b[2] * (a[i][k] * d(j, l) + a[i][l] * d(j, k) + a[j][k] * d(i, l) + a[j][l] * d(i, k))
                + b[3] * d(i, j) * d(k, l)
                + b[4] * (d(i, k) * d(j, l) + d(i, l) * d(j, k));
        }
    }
    out
}

/// Plane-stress stiffness (Voigt 11, 22, 12; engineering shear strain), MPa.
pub type Q3 = [[f64; 3]; 3];

/// Reduces a 3-D stiffness to plane stress (sigma_33 = 0; the out-of-plane shears decouple for
/// an in-plane orientation tensor).
pub fn plane_stress(c: &Voigt6) -> Q3 {
    let idx = [0usize, 1, 5];
    let mut q = [[0.0; 3]; 3];
    for (a, &i) in idx.iter().enumerate() {
        for (b, &j) in idx.iter().enumerate() {
            q[a][b] = c[i][j] - c[i][2] * c[2][j] / c[2][2];
        }
    }
    q
}

/// Plane-stress stiffness of an isotropic material.
pub fn isotropic_q(e: f64, nu: f64) -> Q3 {
    let f = e / (1.0 - nu * nu);
    [[f, f * nu, 0.0], [f * nu, f, 0.0], [0.0, 0.0, 0.5 * e / (1.0 + nu)]]
}

/// The in-plane orientation tensor as a 3x3 tensor.
pub fn in_plane(a: &Tensor2) -> [[f64; 3]; 3] {
    [[a.a11, a.a12, 0.0], [a.a12, a.a22, 0.0], [0.0, 0.0, 0.0]]
}

/// Plane-stress stiffness of the composite at orientation `a`.
pub fn q_of(b: &[f64; 5], a: &Tensor2) -> Q3 {
    plane_stress(&rotated(b, &in_plane(a)))
}

/// Q and its derivatives with respect to the in-plane orientation components (a11, a12, a22),
/// exactly (eq 7 is quadratic in a; the plane-stress reduction is differentiated by the quotient
/// rule). `a12` stands for both off-diagonal entries.
pub fn q_and_dq(b: &[f64; 5], a: &Tensor2) -> (Q3, [Q3; 3]) {
    let a3 = in_plane(a);
    let c = rotated(b, &a3);
    let d = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
    // dC/da for the three in-plane components: derivative of eq 7 with respect to a_mn (and a_nm)
    let dc = |comp: usize| -> Voigt6 {
        let mut da = [[0.0; 3]; 3];
        match comp {
            0 => da[0][0] = 1.0,
            1 => {
                da[0][1] = 1.0;
                da[1][0] = 1.0;
            }
            _ => da[1][1] = 1.0,
        }
        let mut out = [[0.0; 6]; 6];
        for (p, &(i, j)) in PAIRS.iter().enumerate() {
            for (q, &(k, l)) in PAIRS.iter().enumerate() {
                out[p][q] = b[0] * (da[i][j] * a3[k][l] + a3[i][j] * da[k][l])
                    + b[1] * (da[i][j] * d(k, l) + da[k][l] * d(i, j))
                    + b[2] * (da[i][k] * d(j, l) + da[i][l] * d(j, k) + da[j][k] * d(i, l) + da[j][l] * d(i, k));
            }
        }
        out
    };
    let idx = [0usize, 1, 5];
    let q = plane_stress(&c);
    let mut dq = [[[0.0; 3]; 3]; 3];
    for (comp, slot) in dq.iter_mut().enumerate() {
        let g = dc(comp);
        for (x, &i) in idx.iter().enumerate() {
            for (y, &j) in idx.iter().enumerate() {
                slot[x][y] = g[i][j] - (g[i][2] * c[2][j] + c[i][2] * g[2][j]) / c[2][2]
                    + c[i][2] * c[2][j] * g[2][2] / (c[2][2] * c[2][2]);
            }
        }
    }
    (q, dq)
}

/// The strain transformation to axes turned by `theta`: `e' = T e` (engineering shear), so that
/// a stiffness given in the turned axes is `Q = T^T Q' T` in the original ones.
pub(crate) fn strain_rotation(theta: f64) -> nalgebra::Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    nalgebra::Matrix3::new(c * c, s * s, c * s, s * s, c * c, -c * s, -2.0 * c * s, 2.0 * c * s, c * c - s * s)
}

/// Plane-stress stiffness of a laminate of phases `qa` (share `phi_a`) and `qb` whose layers run
/// along the in-plane direction at angle `theta` (radians from x). In the layers' axes (1 along
/// them, 2 across) the strain `e_t = E11` and the tractions `s_n = (S22, S12)` are the same in
/// both phases, the strains `e_n = (E22, 2 E12)` and the stress `S11` jump; averaging over the
/// phases with `Q = [[A, B], [B^T, C]]` in that split:
///
/// ```text
/// M = <C^-1>,  N = <C^-1 B^T>,  P = <A - B C^-1 B^T>
/// Q_nn = M^-1,  Q_tn = N^T M^-1,  Q_tt = P + N^T M^-1 N
/// ```
///
/// (`<.>` the share-weighted mean). One phase alone gives that phase back.
pub fn laminate_q(qa: &Q3, qb: &Q3, phi_a: f64, theta: f64) -> Q3 {
    use nalgebra::{Matrix2, Matrix3, RowVector2, Vector2};
    let t = strain_rotation(theta);
    // the phases in the layers' axes: e = T^-1 e' = T(-theta) e'
    let back = strain_rotation(-theta);
    let local = |q: &Q3| back.transpose() * Matrix3::from_fn(|i, j| q[i][j]) * back;
    let (mut m, mut n, mut p) = (Matrix2::zeros(), Vector2::zeros(), 0.0);
    for (q, w) in [(local(qa), phi_a), (local(qb), 1.0 - phi_a)] {
        let a = q[(0, 0)];
        let b = RowVector2::new(q[(0, 1)], q[(0, 2)]);
        let c = Matrix2::new(q[(1, 1)], q[(1, 2)], q[(2, 1)], q[(2, 2)]);
        let ci = c.try_inverse().unwrap_or_else(|| Matrix2::from_element(f64::NAN));
        m += w * ci;
        n += w * ci * b.transpose();
        p += w * (a - (b * ci * b.transpose())[(0, 0)]);
    }
    let mi = m.try_inverse().unwrap_or_else(|| Matrix2::from_element(f64::NAN));
    let tn = n.transpose() * mi;
    let tt = p + (tn * n)[(0, 0)];
    let ql = Matrix3::new(tt, tn[0], tn[1], tn[0], mi[(0, 0)], mi[(0, 1)], tn[1], mi[(1, 0)], mi[(1, 1)]);
    let q = t.transpose() * ql * t;
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            // symmetrise round-off
            *v = 0.5 * (q[(i, j)] + q[(j, i)]);
        }
    }
    out
}

/// `e^T Q e` for the unit uniaxial strain along the in-plane unit vector n: the stiffness in that
/// direction (used for direction-dependent bending).
pub fn directional(q: &Q3, n: (f64, f64)) -> f64 {
    let e = [n.0 * n.0, n.1 * n.1, 2.0 * n.0 * n.1];
    let mut s = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            s += e[i] * q[i][j] * e[j];
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn energy(q: &Q3, e: [f64; 3]) -> f64 {
        (0..3).map(|i| (0..3).map(|j| e[i] * q[i][j] * e[j]).sum::<f64>()).sum()
    }

    #[test]
    fn a_laminate_is_stiff_along_its_layers_and_soft_across_them() {
        let (qs, qm) = (isotropic_q(3500.0, 0.3), isotropic_q(10.0, 0.49));
        let phi = 0.5;
        // one phase alone is that phase, at any angle
        for th in [0.0, 0.4, 1.3] {
            for (i, row) in laminate_q(&qs, &qm, 1.0, th).iter().enumerate() {
                for (j, v) in row.iter().enumerate() {
                    assert!((v - qs[i][j]).abs() < 1e-9 * qs[0][0], "{th} {i} {j}");
                }
            }
        }
        // layers along x, phases without Poisson coupling: stress across the layers is carried in
        // series (Reuss), strain along them is shared (Voigt), shear is in series
        let (qs0, qm0) = (isotropic_q(3500.0, 0.0), isotropic_q(10.0, 0.0));
        let q = laminate_q(&qs0, &qm0, phi, 0.0);
        let compliance = |q: &Q3| nalgebra::Matrix3::from_fn(|i, j| q[i][j]).try_inverse().unwrap();
        let e_across = 1.0 / compliance(&q)[(1, 1)];
        let reuss = 1.0 / (phi / 3500.0 + (1.0 - phi) / 10.0);
        assert!((e_across / reuss - 1.0).abs() < 1e-9, "{e_across} vs {reuss}");
        let e_along = 1.0 / compliance(&q)[(0, 0)];
        let voigt = phi * 3500.0 + (1.0 - phi) * 10.0;
        assert!((e_along / voigt - 1.0).abs() < 1e-9, "{e_along} vs {voigt}");
        // shear across the layers is in series too
        let g = |e: f64, nu: f64| 0.5 * e / (1.0 + nu);
        let g_series = 1.0 / (phi / g(3500.0, 0.0) + (1.0 - phi) / g(10.0, 0.0));
        assert!((q[2][2] / g_series - 1.0).abs() < 1e-9);
        // turning the layers turns the stiffness; with Poisson coupling the laminate's energy
        // lies below the rule of mixtures' (the layers relax)
        let turned = laminate_q(&qs0, &qm0, phi, std::f64::consts::FRAC_PI_2);
        assert!((turned[0][0] - q[1][1]).abs() < 1e-9 * q[0][0] && (turned[1][1] - q[0][0]).abs() < 1e-9 * q[0][0]);
        let qv: Q3 = std::array::from_fn(|i| std::array::from_fn(|j| phi * qs[i][j] + (1.0 - phi) * qm[i][j]));
        for th in [0.0, 0.3, 0.9, 2.0] {
            let q = laminate_q(&qs, &qm, phi, th);
            for e in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, -0.2, 0.5], [1.0, 1.0, 0.0]] {
                let w = energy(&q, e);
                assert!(w > 0.0 && w <= energy(&qv, e) * (1.0 + 1e-9), "{th} {e:?}");
            }
        }
    }

    fn dyneema_tpu() -> TransverselyIsotropic {
        composite(8000.0, 0.49, 10.0, 0.49, 0.5, Micromechanics::RuleOfMixtures)
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn constants_and_coefficients_match_the_spec() {
        let m = dyneema_tpu();
        assert!(close(m.e1, 4005.0, 1e-9) && close(m.e2, 19.975, 1e-3) && close(m.g12, 6.703, 1e-3), "{m:?}");
        let c = m.stiffness();
        assert!(close(c[0][0], 4023.897, 1e-3), "{}", c[0][0]);
        assert!(close(c[0][1], 19.282, 1e-3), "{}", c[0][1]);
        assert!(close(c[1][1], 26.379, 1e-3), "{}", c[1][1]);
        assert!(close(c[1][2], 12.973, 1e-3), "{}", c[1][2]);
        assert!(close(c[3][3], 0.5 * (c[1][1] - c[1][2]), 1e-12));
        let b = m.coefficients();
        for (x, y) in b.iter().zip([3984.899, 6.3095, 0.0, 12.9727, 6.7030]) {
            assert!(close(*x, y, 2e-3), "{b:?}");
        }
        let q = q_of(&b, &Tensor2::from_angle(0.0, 1.0));
        assert!(
            close(q[0][0], 4009.80, 0.01)
                && close(q[1][1], 20.00, 0.01)
                && close(q[0][1], 9.80, 0.01)
                && close(q[2][2], 6.70, 0.01),
            "{q:?}"
        );
        let ht = composite(8000.0, 0.49, 10.0, 0.49, 0.5, Micromechanics::HalpinTsai);
        assert!(close(ht.e2, 39.78, 0.01) && close(ht.g12, 10.03, 0.01), "{ht:?}");
    }

    /// Rotates a Voigt6 tensor by the rotation R about z by theta.
    fn rotate_tensor(c: &Voigt6, theta: f64) -> Voigt6 {
        let (s, co) = theta.sin_cos();
        let r = [[co, -s, 0.0], [s, co, 0.0], [0.0, 0.0, 1.0]];
        let full = |i: usize, j: usize, k: usize, l: usize| -> f64 {
            let p = PAIRS.iter().position(|&(a, b)| (a, b) == (i.min(j), i.max(j))).unwrap();
            let q = PAIRS.iter().position(|&(a, b)| (a, b) == (k.min(l), k.max(l))).unwrap();
            c[p][q]
        };
        let mut out = [[0.0; 6]; 6];
        for (p, &(i, j)) in PAIRS.iter().enumerate() {
            for (q, &(k, l)) in PAIRS.iter().enumerate() {
                let mut acc = 0.0;
                for a in 0..3 {
                    for b in 0..3 {
                        for cc in 0..3 {
                            for d in 0..3 {
                                acc += r[i][a] * r[j][b] * r[k][cc] * r[l][d] * full(a, b, cc, d);
                            }
                        }
                    }
                }
                out[p][q] = acc;
            }
        }
        out
    }

    #[test]
    fn eq7_reproduces_the_tensor_and_its_rotations_and_is_isotropic_at_zero() {
        let m = dyneema_tpu();
        let (ct, b) = (m.stiffness(), m.coefficients());
        let e1 = [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
        let cr = rotated(&b, &e1);
        for i in 0..6 {
            for j in 0..6 {
                assert!((cr[i][j] - ct[i][j]).abs() < 1e-9 * ct[0][0], "({i},{j}) {} vs {}", cr[i][j], ct[i][j]);
            }
        }
        for theta in [0.3, 1.0, 2.2, -0.7] {
            let a = in_plane(&Tensor2::from_angle(theta, 1.0));
            let cr = rotated(&b, &a);
            let want = rotate_tensor(&ct, theta);
            for i in 0..6 {
                for j in 0..6 {
                    assert!((cr[i][j] - want[i][j]).abs() < 1e-9 * ct[0][0], "theta {theta} ({i},{j})");
                }
            }
        }
        let iso = rotated(&b, &[[0.0; 3]; 3]);
        let (lambda, mu) = (b[3], b[4]);
        for i in 0..3 {
            for j in 0..3 {
                let want = lambda + if i == j { 2.0 * mu } else { 0.0 };
                assert!((iso[i][j] - want).abs() < 1e-12);
            }
            assert!((iso[i + 3][i + 3] - mu).abs() < 1e-12);
        }
    }

    #[test]
    fn dq_matches_finite_differences() {
        let b = dyneema_tpu().coefficients();
        let points =
            [Tensor2::from_angle(0.3, 1.0), Tensor2::from_angle(-1.1, 0.55), Tensor2 { a11: 0.2, a12: 0.05, a22: 0.3 }];
        for a in &points {
            assert_eq!(q_and_dq(&b, a).0, q_of(&b, a));
        }
        law::assert_derivative(&CompositeLaw::Eq7(b), &points);
    }

    #[test]
    fn plane_stress_of_an_isotropic_solid() {
        let (e, nu) = (10.0, 0.3);
        let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        let mu = e / (2.0 * (1.0 + nu));
        let c = rotated(&[0.0, 0.0, 0.0, lambda, mu], &[[0.0; 3]; 3]);
        let q = plane_stress(&c);
        let want = isotropic_q(e, nu);
        for i in 0..3 {
            for j in 0..3 {
                assert!((q[i][j] - want[i][j]).abs() < 1e-12, "{q:?}");
            }
        }
        assert!((directional(&want, (1.0, 0.0)) - want[0][0]).abs() < 1e-12);
    }
}
