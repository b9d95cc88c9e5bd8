//! The deck's material cards: each element's plane-stress law as the solid CalculiX's expanded
//! shells are given, binned by fibre angle and alignment.

use crate::fem::pillow::ElementMaterial;
use crate::material::{plane_stress, rotated};

/// The material bin of an element: a stable name and the deck's definition.
pub(super) fn material_card(m: &ElementMaterial) -> (String, String) {
    match m {
        ElementMaterial::Isotropic { e, nu, .. } => {
            // the plane-stress law of the material, as for the composites (an `*ELASTIC` solid of
            // `nu = 0.49` couples the thickness strain to the stretch: 0.4 % less shortening on
            // the bare pillow in bending)
            (
                format!("ISO_{}_{}", (e * 1e3).round() as i64, (nu * 1e3).round() as i64),
                aniso_card(&shell_solid(&crate::material::isotropic_q(*e, *nu))),
            )
        }
        ElementMaterial::Composite { law, a, .. } => {
            // bins of 0.01 degrees in direction and 0.001 in alignment: a rotated composite's
            // rigidity across a pillow changes by about 7 % per degree at 45 degrees (the fibre
            // term of D22), so a coarser bin would be a modelling error of the deck
            let ang = a.angle().to_degrees();
            let (ab, sb) = (bin(ang, ANGLE_BIN_DEG), bin(a.trace(), SHARE_BIN));
            let t = crate::field::Tensor2::from_angle(ab.to_radians(), sb);
            let card = match law {
                crate::material::CompositeLaw::Eq7(b) => {
                    aniso_card(&shell_solid(&plane_stress(&rotated(b, &crate::material::in_plane(&t)))))
                }
                crate::material::CompositeLaw::Texture(_) => aniso_card(&shell_solid(&law.q(&t))),
            };
            (format!("COMP_A{}_S{}", angle_key(ab), (sb / SHARE_BIN).round() as i64), card)
        }
        ElementMaterial::Laminate { phi, theta, q } => {
            // the same bins in share and direction (the first element's values)
            let ang = bin(theta.to_degrees(), ANGLE_BIN_DEG);
            (format!("LAM_A{}_P{}", angle_key(ang), (phi / SHARE_BIN).round() as i64), aniso_card(&shell_solid(q)))
        }
    }
}

/// Width of the deck's bins of the fibre direction, degrees.
const ANGLE_BIN_DEG: f64 = 0.01;
/// Width of the deck's bins of the alignment and the stiff share.
const SHARE_BIN: f64 = 0.001;

/// `x` rounded to its bin's centre.
fn bin(x: f64, width: f64) -> f64 {
    (x / width).round() * width
}

/// A direction's key in a material name: hundredths of a degree above -90, in 0..18000.
fn angle_key(deg: f64) -> i64 {
    (((deg + 90.0) / ANGLE_BIN_DEG).round() as i64).rem_euclid(18000)
}

/// The solid CalculiX's expanded shells are given for a plane-stress law `q`: `q` itself in the
/// plane, uncoupled from the thickness strain (`C13 = C23 = C36 = 0`), a through-thickness
/// stiffness `C33` of the largest in-plane modulus, and the transverse shears (23 and 13) of an
/// isotropic solid of that modulus, `max(C1111, C2222) / 2.6`. Its plane-stress reduction is `q`
/// exactly.
///
/// fspa's shells are Kirchhoff-Love plane-stress shells: no transverse shear deformation, and
/// the thickness free to change as the in-plane strains ask. CalculiX expands S6 into solids,
/// which shear by the material's own transverse moduli and whose thickness strain is that of one
/// element through the thickness. Both differences showed in the half pillows of fibres across
/// the width at 0.5 kPa (BENCHMARKS.md, "Code verification in bending"): the eq 7 composite's
/// transverse shear (6.7 MPa against 3343 MPa along the fibres, a ratio of 500) made the pillow
/// 2.2 % higher (2.194 against 2.147 mm at h = 1.25 mm), and its through-thickness Poisson
/// coupling (C1133 = 13.0, C2233 = 19.3 against C3333 = 26.4 MPa) stretched the long middle by
/// 1.74e-4 instead of the 1.13e-4 that the statics and fspa give, 9-15 % less shortening. With
/// this solid CalculiX's expanded shells solve the equations fspa's shells do; the remaining
/// difference of a solid, the transverse shear, is of order `(t / W)^2`, below 0.1 % for the
/// pillows fspa models.
pub(super) fn shell_solid(q: &crate::material::Q3) -> crate::material::Voigt6 {
    let e = q[0][0].max(q[1][1]);
    // our Voigt order (11, 22, 33, 23, 13, 12); plane-stress components (11, 22, 12) -> (0, 1, 5)
    let idx = [0usize, 1, 5];
    let mut c = [[0.0; 6]; 6];
    for (a, &i) in idx.iter().enumerate() {
        for (b, &j) in idx.iter().enumerate() {
            c[i][j] = q[a][b];
        }
    }
    c[2][2] = e;
    c[3][3] = e / 2.6;
    c[4][4] = e / 2.6;
    c
}

/// An `*ELASTIC, TYPE=ANISO` card of a 3-D stiffness in our Voigt order.
pub(super) fn aniso_card(c: &crate::material::Voigt6) -> String {
    // Voigt index of (i, j) in our order (11, 22, 33, 23, 13, 12)
    let v = |i: usize, j: usize| match (i.min(j), i.max(j)) {
        (0, 0) => 0,
        (1, 1) => 1,
        (2, 2) => 2,
        (1, 2) => 3,
        (0, 2) => 4,
        _ => 5,
    };
    let d = |i: usize, j: usize, k: usize, l: usize| c[v(i, j)][v(k, l)];
    // CalculiX order: D1111 D1122 D2222 D1133 D2233 D3333 D1112 D2212 / D3312 D1212 D1113
    // D2213 D3313 D1213 D1313 D1123 / D2223 D3323 D1223 D1323 D2323
    let vals = [
        d(0, 0, 0, 0),
        d(0, 0, 1, 1),
        d(1, 1, 1, 1),
        d(0, 0, 2, 2),
        d(1, 1, 2, 2),
        d(2, 2, 2, 2),
        d(0, 0, 0, 1),
        d(1, 1, 0, 1),
        d(2, 2, 0, 1),
        d(0, 1, 0, 1),
        d(0, 0, 0, 2),
        d(1, 1, 0, 2),
        d(2, 2, 0, 2),
        d(0, 1, 0, 2),
        d(0, 2, 0, 2),
        d(0, 0, 1, 2),
        d(1, 1, 1, 2),
        d(2, 2, 1, 2),
        d(0, 1, 1, 2),
        d(0, 2, 1, 2),
        d(1, 2, 1, 2),
    ];
    let f = |r: &[f64]| r.iter().map(|x| format!("{x:.6e}")).collect::<Vec<_>>().join(", ");
    format!("*ELASTIC, TYPE=ANISO\n{},\n{},\n{}\n", f(&vals[..8]), f(&vals[8..16]), f(&vals[16..]))
}
