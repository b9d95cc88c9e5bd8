//! The pillow model as an Abaqus/CalculiX input deck, so the simulation can be checked with an
//! independent nonlinear FE code.
//!
//! Shells S6 (six-node triangles: our linear triangles with a node added at each edge midpoint;
//! CalculiX expands them to solids), thickness of the soft base. On a rectangle's structured
//! mesh `Element::S8r` pairs the two triangles of each cell (they share its diagonal, the longest
//! edge of both) into the cell's eight-node quadrilateral, CalculiX's S8R: the same shell
//! equations with reduced integration, which converge on meshes far coarser than S6's, whose
//! expanded wedges lock in transverse shear (BENCHMARKS.md, "Code verification at 45 degrees").
//! Every material is an `*ELASTIC, TYPE=ANISO` card of the solid whose plane-stress reduction is
//! the model's law and nothing else ([`shell_solid`]): CalculiX's expanded solids then solve the
//! equations of fspa's Kirchhoff-Love shells. The constants are in the global axes (the sheet's
//! axes; CalculiX keeps them attached to the material under `NLGEOM`), one material per
//! 0.01-degree bin of the fibre angle and 0.001 bin of the alignment.
//! Pressure: `*DLOAD, P` follows the deformed surface under `NLGEOM`; CalculiX 2.20 pushes a
//! positive `P` on a shell along its normal (checked: a half pillow with P < 0 inflated inward),
//! and the normals point out of the pillow, so the internal pressure is written positive.
//! One `*STEP, NLGEOM` per pressure. Supports as in fspa (3-2-1 or clamped end; clamped shell
//! nodes also lose their rotations).
//!
//! CalculiX turns nodes where shell normals differ by more than 20 degrees into rigid knots, which
//! the seam of a two-face pillow is. For designs symmetric about the mid-plane (both faces alike)
//! `half` writes the top face only with the seam held at z = 0, the check the CalculiX notes
//! recommend.

use std::collections::BTreeMap;

use crate::fem::pillow::ElementMaterial;
use crate::field::Face;
use crate::material::{plane_stress, rotated};
use crate::mesh::Mesh;

/// What the deck contains.
pub struct InpModel<'a> {
    pub title: String,
    pub mesh: &'a Mesh,
    pub materials: &'a [ElementMaterial],
    pub thickness_mm: f64,
    pub fixed_nodes: &'a [usize],
    pub fixed_dofs: &'a [(usize, usize)],
    /// Clamped (rotations fixed too) rather than pinned supports.
    pub clamped: bool,
    pub pressures_kpa: &'a [f64],
    pub half: bool,
    pub procedure: Procedure,
    pub element: Element,
}

/// The deck's shell element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Element {
    /// Six-node triangles on fspa's own triangles.
    S6,
    /// Eight-node quadrilaterals with reduced integration on the structured mesh's cells (each
    /// pair of triangles across a cell's diagonal): a rectangle's mesh without texture
    /// refinement, each cell of one material.
    S8r,
}

/// How the deck loads the pillow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Procedure {
    /// Implicit dynamics (Hilber-Hughes-Taylor, alpha = -0.3) over one unit of time per
    /// pressure: the pressure ramps over 0.8 and holds for 0.2, with a density of
    /// [`QUASI_STATIC_DENSITY`]. Inertia and the numerical damping carry the solution through
    /// the wrinkling bifurcations a static Newton cannot pass, and the hold lets it settle.
    QuasiStatic,
    /// `*STATIC` with automatic increments: fast, but stops ("increment size smaller than
    /// minimum") where the compressed sheet buckles, as the composite pillows do.
    Static,
}

/// Density of every material in the quasi-static deck, t/mm^3 (that of TPU; the result does
/// not depend on it as long as the ramp is slow against the pillow's lowest period, about a
/// millisecond).
pub const QUASI_STATIC_DENSITY: f64 = 1.2e-9;

/// The material bin of an element: a stable name and the deck's definition.
fn material_card(m: &ElementMaterial) -> (String, String) {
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
fn shell_solid(q: &crate::material::Q3) -> crate::material::Voigt6 {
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
fn aniso_card(c: &crate::material::Voigt6) -> String {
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

/// Writes the deck, or says why the mesh cannot be written with the element asked for.
pub fn write(m: &InpModel) -> Result<Vec<u8>, String> {
    let mesh = m.mesh;
    let keep = |t: &crate::mesh::Tri| !m.half || t.face == Face::Top;
    // nodes in use, numbered from 1; midside nodes after the corners
    let mut used = vec![false; mesh.nodes.len()];
    for t in mesh.tris.iter().filter(|t| keep(t)) {
        for &n in &t.n {
            used[n] = true;
        }
    }
    let mut id = vec![0usize; mesh.nodes.len()];
    let mut next = 1;
    let mut s = format!(
        "** {}\n** written by fspa; units mm, N, MPa; pressures in MPa (kPa / 1000)\n*HEADING\n{}\n*NODE, NSET=NALL\n",
        m.title, m.title
    );
    for (k, p) in mesh.nodes.iter().enumerate() {
        if used[k] {
            id[k] = next;
            s += &format!("{next}, {:.9}, {:.9}, {:.9}\n", p[0], p[1], p[2]);
            next += 1;
        }
    }
    let mut mid: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut midnodes: Vec<(usize, [f64; 3])> = Vec::new();
    let mut elements: Vec<(usize, [usize; 6], String)> = Vec::new();
    let mut corners: Vec<[usize; 3]> = Vec::new();
    let mut cards: BTreeMap<String, String> = BTreeMap::new();
    for (ti, t) in mesh.tris.iter().enumerate() {
        if !keep(t) {
            continue;
        }
        let mut mids = [0usize; 3];
        for k in 0..3 {
            let (a, b) = (t.n[k], t.n[(k + 1) % 3]);
            let key = (a.min(b), a.max(b));
            let nid = *mid.entry(key).or_insert_with(|| {
                let (p, q) = (mesh.nodes[a], mesh.nodes[b]);
                midnodes.push((next, [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]), 0.5 * (p[2] + q[2])]));
                next += 1;
                next - 1
            });
            mids[k] = nid;
        }
        let (mut name, card) = material_card(&m.materials[ti]);
        if t.zone == crate::mesh::Zone::Seal {
            // the welded seal band: both layers (the half model holds one of them)
            name += "_SEAL";
        }
        cards.entry(name.clone()).or_insert(card);
        elements.push((elements.len() + 1, [id[t.n[0]], id[t.n[1]], id[t.n[2]], mids[0], mids[1], mids[2]], name));
        corners.push(t.n);
    }
    // S8R: the cells' quadrilaterals, their diagonals' midside nodes left out
    let (quads, unused) = match m.element {
        Element::S6 => (None, std::collections::BTreeSet::new()),
        Element::S8r => {
            let (q, unused) = cells(mesh, &elements, &corners)?;
            (Some(q), unused)
        }
    };
    for (n, p) in midnodes.iter().filter(|(n, _)| !unused.contains(n)) {
        s += &format!("{n}, {:.9}, {:.9}, {:.9}\n", p[0], p[1], p[2]);
    }
    let elements: Vec<(usize, Vec<usize>, String)> = match quads {
        None => elements.into_iter().map(|(e, n, name)| (e, n.to_vec(), name)).collect(),
        Some(q) => q,
    };
    s += &format!("*ELEMENT, TYPE={}, ELSET=EALL\n", if m.element == Element::S6 { "S6" } else { "S8R" });
    for (e, n, _) in &elements {
        let n: Vec<String> = n.iter().map(|v| v.to_string()).collect();
        s += &format!("{e}, {}\n", n.join(", "));
    }
    // the elements of each material, in one pass (a textured deck has a material per few elements)
    let mut sets: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for (e, _, name) in &elements {
        sets.entry(name.as_str()).or_default().push(e.to_string());
    }
    for (name, ids) in &sets {
        s += &format!("*ELSET, ELSET=E_{name}\n");
        for chunk in ids.chunks(16) {
            s += &chunk.join(", ");
            s += "\n";
        }
    }
    let density = match m.procedure {
        Procedure::QuasiStatic => format!("*DENSITY\n{QUASI_STATIC_DENSITY:.3e}\n"),
        Procedure::Static => String::new(),
    };
    for (name, card) in &cards {
        let t = if name.ends_with("_SEAL") && !m.half { 2.0 * m.thickness_mm } else { m.thickness_mm };
        s += &format!(
            "*MATERIAL, NAME={name}\n{card}{density}*SHELL SECTION, ELSET=E_{name}, MATERIAL={name}\n{t:.6}\n"
        );
    }
    // A support along an edge holds the edge's midside node too: an S6 edge whose corners are
    // held but whose midside node is free bends between them, a hinge fspa's model does not have.
    let mids_between = |set: &std::collections::BTreeSet<usize>| -> Vec<usize> {
        mid.iter()
            .filter(|((a, b), n)| set.contains(a) && set.contains(b) && !unused.contains(n))
            .map(|(_, &n)| n)
            .collect()
    };
    s += "*BOUNDARY\n";
    let fixed: std::collections::BTreeSet<usize> = m.fixed_nodes.iter().copied().filter(|&n| used[n]).collect();
    let last = if m.clamped { 6 } else { 3 };
    for &n in &fixed {
        s += &format!("{}, 1, {last}\n", id[n]);
    }
    for n in mids_between(&fixed) {
        s += &format!("{n}, 1, {last}\n");
    }
    for c in 0..3 {
        let held: std::collections::BTreeSet<usize> =
            m.fixed_dofs.iter().filter(|&&(n, k)| k == c && used[n]).map(|&(n, _)| n).collect();
        for &n in &held {
            s += &format!("{}, {}, {}\n", id[n], c + 1, c + 1);
        }
        for n in mids_between(&held) {
            s += &format!("{n}, {}, {}\n", c + 1, c + 1);
        }
    }
    if m.half {
        // the seam held in the mid-plane at its corner nodes
        let seam: std::collections::BTreeSet<usize> = mesh
            .sets
            .start_edge
            .iter()
            .chain(&mesh.sets.end_edge)
            .chain(&mesh.sets.near_edge)
            .chain(&mesh.sets.far_edge)
            .copied()
            .filter(|&n| used[n])
            .collect();
        for &n in &seam {
            s += &format!("{}, 3, 3\n", id[n]);
        }
        // The seam's midside nodes stay free: holding them too (the exact symmetry condition)
        // makes CalculiX 2.20 stop at 10.6 % of 20 kPa on the bare pillow ("too many
        // cutbacks"), while the corners alone converge to the same measures as the mesh is
        // refined (BENCHMARKS.md, "Code verification against CalculiX").
    }
    let mut ps: Vec<f64> = m.pressures_kpa.to_vec();
    ps.sort_by(f64::total_cmp);
    let pmax = ps.last().copied().unwrap_or(0.0).max(1e-12);
    if m.procedure == Procedure::QuasiStatic {
        // one amplitude over the total time: step k ramps from the previous pressure to its own
        // over 0.8 and holds it for 0.2
        // (four time-value pairs per line, the card's limit)
        s += "*AMPLITUDE, NAME=PRESSURE, TIME=TOTAL TIME\n";
        let mut pairs = vec![(0.0, 0.0)];
        for (k, p) in ps.iter().enumerate() {
            pairs.push((k as f64 + 0.8, p / pmax));
            pairs.push((k as f64 + 1.0, p / pmax));
        }
        for line in pairs.chunks(4) {
            let v: Vec<String> = line.iter().map(|(t, a)| format!("{t:.3}, {a:.9e}")).collect();
            s += &v.join(", ");
            s += "\n";
        }
    }
    for (k, p) in ps.iter().enumerate() {
        match m.procedure {
            Procedure::Static => {
                s += &format!(
                    "** pressure {p} kPa\n*STEP, NLGEOM, INC=1000\n*STATIC\n0.05, 1.0, 1e-6, 0.25\n*DLOAD{}\nEALL, P, {:.9e}\n",
                    if k == 0 { "" } else { ", OP=NEW" },
                    p * 1e-3
                )
            }
            Procedure::QuasiStatic => {
                s += &format!(
                    "** pressure {p} kPa (ramp and hold)\n*STEP, NLGEOM, INC=100000\n*DYNAMIC, ALPHA=-0.3\n0.01, 1.0, 1e-8, 0.05\n*DLOAD, AMPLITUDE=PRESSURE\nEALL, P, {:.9e}\n",
                    pmax * 1e-3
                )
            }
        }
        s += "*NODE PRINT, NSET=NALL\nU\n*NODE FILE, OUTPUT=2D\nU\n*END STEP\n";
    }
    Ok(s.into_bytes())
}

/// The S6 elements paired into S8R quadrilaterals across each cell's diagonal (the longest edge
/// of both its triangles), numbered by the first of each pair, with the diagonals' midside nodes
/// (which no quadrilateral uses). `corners` are each element's mesh nodes.
#[allow(clippy::type_complexity)]
fn cells(
    mesh: &Mesh,
    elements: &[(usize, [usize; 6], String)],
    corners: &[[usize; 3]],
) -> Result<(Vec<(usize, Vec<usize>, String)>, std::collections::BTreeSet<usize>), String> {
    let refuse = |why: String| Err(format!("needs a structured mesh whose cells are each of one material, but {why}"));
    let len2 = |a: usize, b: usize| {
        let (p, q) = (mesh.nodes[a], mesh.nodes[b]);
        (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)
    };
    // each element's diagonal: its longest edge, as local corner indices (k, k + 1)
    let mut by_diagonal: BTreeMap<(usize, usize), Vec<(usize, usize)>> = BTreeMap::new();
    for (i, c) in corners.iter().enumerate() {
        let k = (0..3).max_by(|&a, &b| len2(c[a], c[(a + 1) % 3]).total_cmp(&len2(c[b], c[(b + 1) % 3]))).unwrap_or(0);
        let (a, b) = (c[k], c[(k + 1) % 3]);
        by_diagonal.entry((a.min(b), a.max(b))).or_default().push((i, k));
    }
    let mut quads = Vec::new();
    let mut unused = std::collections::BTreeSet::new();
    for pair in by_diagonal.values() {
        let &[(i, k), (j, _)] = pair.as_slice() else {
            return refuse(format!(
                "a triangle's longest edge is shared by {} triangles (not a grid's cell)",
                pair.len()
            ));
        };
        let ((ea, na, ma), (_, nb, mb)) = (&elements[i], &elements[j]);
        if ma != mb {
            return refuse(format!(
                "a cell holds the materials {ma} and {mb} (a valve's or a texture's edge crosses it)"
            ));
        }
        // a's corners turned so that its diagonal is (c2, c0): the quad runs c0, c1, c2 and b's
        // third corner, in a's orientation
        let r = (k + 1) % 3;
        let c = [na[r], na[(r + 1) % 3], na[(r + 2) % 3]];
        let m = [na[3 + r], na[3 + (r + 1) % 3]];
        unused.insert(na[3 + (r + 2) % 3]);
        let opposite = nb[..3].iter().copied().find(|v| *v != c[0] && *v != c[2]).unwrap_or(c[0]);
        let mid_of = |u: usize, v: usize| {
            (0..3)
                .find(|&q| (nb[q] == u && nb[(q + 1) % 3] == v) || (nb[q] == v && nb[(q + 1) % 3] == u))
                .map(|q| nb[3 + q])
        };
        let (Some(m2), Some(m3)) = (mid_of(c[2], opposite), mid_of(opposite, c[0])) else {
            return refuse("two triangles across an edge do not make a quadrilateral".into());
        };
        quads.push((*ea, vec![c[0], c[1], c[2], opposite, m[0], m[1], m2, m3], ma.clone()));
    }
    quads.sort_by_key(|q| q.0);
    Ok((quads, unused))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{isotropic_q, laminate_q, plane_stress};

    #[test]
    fn a_laminate_card_reduces_to_its_plane_stress_stiffness() {
        let q = laminate_q(&isotropic_q(3500.0, 0.3), &isotropic_q(10.0, 0.49), 0.3, 0.7);
        let c = shell_solid(&q);
        let back = plane_stress(&c);
        for i in 0..3 {
            for j in 0..3 {
                assert!((back[i][j] - q[i][j]).abs() < 1e-9 * q[0][0], "{i} {j}");
            }
        }
        // positive definite: a solid material CalculiX accepts
        let m = nalgebra::Matrix6::from_fn(|i, j| c[i][j]);
        assert!(m.symmetric_eigenvalues().iter().all(|&l| l > 0.0));
        let (name, card) = material_card(&ElementMaterial::Laminate { phi: 0.3, theta: 0.7, q });
        assert_eq!(name, "LAM_A13011_P300");
        assert!(card.starts_with("*ELASTIC, TYPE=ANISO\n") && card.lines().count() == 4, "{card}");
    }

    #[test]
    fn the_composite_card_is_the_plane_stress_shell_law_uncoupled_from_the_thickness() {
        let b =
            crate::material::composite(6676.7, 0.49, 10.0, 0.49, 0.5, crate::material::Micromechanics::RuleOfMixtures)
                .coefficients();
        let t = crate::field::Tensor2::from_angle(1.1, 1.0);
        let c = rotated(&b, &crate::material::in_plane(&t));
        let k = shell_solid(&plane_stress(&c));
        // the membrane law is the model's
        let (q, qk) = (plane_stress(&c), plane_stress(&k));
        for i in 0..3 {
            for j in 0..3 {
                assert!((q[i][j] - qk[i][j]).abs() < 1e-9 * q[0][0], "{i} {j}");
            }
        }
        // the material's own solid couples the thickness strain to the in-plane ones (about
        // half its through-thickness stiffness) and shears softly (about 7 MPa against 3300
        // along the fibres); the deck's solid does neither
        assert!(c[0][2].abs().max(c[1][2].abs()) > 0.4 * c[2][2] && c[3][3].max(c[4][4]) < 10.0, "{c:?}");
        for i in [0, 1, 3, 4, 5] {
            assert_eq!(k[i][2], 0.0, "{i}");
        }
        assert!((k[3][3] - q[0][0].max(q[1][1]) / 2.6).abs() < 1e-9 * k[3][3] && k[4][4] == k[3][3] && k[3][4] == 0.0);
        let m = nalgebra::Matrix6::from_fn(|i, j| k[i][j]);
        assert!(m.symmetric_eigenvalues().iter().all(|&l| l > 0.0));
        // and a material bin per 0.01 degree: 45 degrees stays 45 (2-degree bins made it 46)
        let law = crate::material::CompositeLaw::Eq7(b);
        let a = crate::field::Tensor2::from_angle(45f64.to_radians(), 1.0);
        let (name, _) = material_card(&ElementMaterial::Composite { law, a, vf: 0.5 });
        assert_eq!(name, "COMP_A13500_S1000");
    }

    #[test]
    fn an_s8r_deck_pairs_each_cell_s_triangles_and_refuses_a_cell_of_two_materials() {
        let zone = crate::geom::RectMm { x0: 0.05, y0: 0.05, x1: 39.95, y1: 19.95 };
        for diagonals in [crate::mesh::Diagonals::UnionJack, crate::mesh::Diagonals::Rising] {
            let mesh = Mesh::pillow_with(40.0, 20.0, 5.0, &zone, None, diagonals);
            let mut mats = vec![ElementMaterial::Isotropic { e: 10.0, nu: 0.49, phi: 0.0 }; mesh.tris.len()];
            let model = |mats: &[ElementMaterial], element| {
                write(&InpModel {
                    title: "t".into(),
                    mesh: &mesh,
                    materials: mats,
                    thickness_mm: 0.3,
                    fixed_nodes: &[],
                    fixed_dofs: &[],
                    clamped: false,
                    pressures_kpa: &[1.0],
                    half: true,
                    procedure: Procedure::Static,
                    element,
                })
            };
            let deck = String::from_utf8(model(&mats, Element::S8r).unwrap()).unwrap();
            let lines: Vec<&str> = deck.lines().collect();
            let block = |head: &str| -> Vec<Vec<f64>> {
                let at = lines.iter().position(|l| l.starts_with(head)).unwrap() + 1;
                lines[at..]
                    .iter()
                    .take_while(|l| !l.starts_with('*'))
                    .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
                    .collect()
            };
            let nodes: std::collections::BTreeMap<usize, [f64; 2]> =
                block("*NODE").iter().map(|r| (r[0] as usize, [r[1], r[2]])).collect();
            let quads = block("*ELEMENT, TYPE=S8R");
            let top = mesh.tris.iter().filter(|t| t.face == Face::Top).count();
            assert_eq!(quads.len(), top / 2, "{diagonals:?}");
            let mut referenced = std::collections::BTreeSet::new();
            for q in &quads {
                let n: Vec<usize> = q[1..].iter().map(|&v| v as usize).collect();
                assert_eq!(n.len(), 8);
                let p: Vec<[f64; 2]> = n.iter().map(|k| nodes[k]).collect();
                // the corners of one 5 mm cell, counter-clockwise, and each midside node halfway
                let area = 0.5 * (0..4).map(|i| p[i][0] * p[(i + 1) % 4][1] - p[(i + 1) % 4][0] * p[i][1]).sum::<f64>();
                assert!((area - 25.0).abs() < 1e-9, "{diagonals:?}: {p:?}");
                for i in 0..4 {
                    let (a, b, m) = (p[i], p[(i + 1) % 4], p[4 + i]);
                    assert!((m[0] - 0.5 * (a[0] + b[0])).abs() < 1e-9 && (m[1] - 0.5 * (a[1] + b[1])).abs() < 1e-9);
                }
                referenced.extend(n);
            }
            // no node without an element: the diagonals' midside nodes are left out
            assert_eq!(referenced.len(), nodes.len(), "{diagonals:?}");
            // a cell whose two triangles differ is refused, with why
            let first_top = mesh.tris.iter().position(|t| t.face == Face::Top).unwrap();
            mats[first_top] = ElementMaterial::Isotropic { e: 20.0, nu: 0.49, phi: 1.0 };
            let why = model(&mats, Element::S8r).unwrap_err();
            assert!(why.contains("one material") && why.contains("holds the materials"), "{why}");
            assert!(model(&mats, Element::S6).is_ok());
        }
    }
}
