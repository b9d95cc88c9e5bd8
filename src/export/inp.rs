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
//! Each material card is in its shell's local axes, as CalculiX reads it (1 the projection of x,
//! 2 = normal x 1): the bottom face's normal points down, so its cards are written reflected (a
//! deck with the sheet's axes on both faces turned the +-45 degree helix into a pillow with +45
//! degree fibres on both faces, which shifts sideways and does not twist).
//!
//! CalculiX turns nodes where shell normals differ by more than 20 degrees into rigid knots, which
//! a node shared by a two-face pillow's faces is. fspa's faces fold freely at the seam, so each
//! bending group (a face's chamber, the seal band) gets its own nodes there, tied in displacement
//! only ([`write`]). For symmetric designs a half deck is half the work ([`Half`]): the top face
//! with the seam held at z = 0 for a design symmetric about the mid-plane (both faces alike), or
//! the top face with each seam node tied to its image for one symmetric under the half turn about
//! the sheet's centre line (the helix).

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
    /// A half model of a symmetric pillow, or both faces.
    pub half: Option<Half>,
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

/// Why a deck cannot be written: the option that asked for it, what stands in the way, and the fix.
#[derive(Debug)]
pub struct Refused {
    pub option: &'static str,
    pub why: String,
    pub fix: &'static str,
}

impl Refused {
    fn half(half: Half, why: String) -> Self {
        let fix = match half {
            Half::Mirror => "export both faces (leave out --half), or make the design symmetric",
            Half::Turn => "export both faces (leave out --half-turn), or make the design symmetric",
        };
        Refused { option: half.flag(), why, fix }
    }
}

/// Which half of a symmetric pillow a half deck models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Half {
    /// The mirror image about the mid-plane: both faces of one material, the top face written,
    /// its seam held at z = 0.
    Mirror,
    /// The half turn about the sheet's centre line (y = the middle of the sheet, z = 0): the
    /// bottom face the top's image turned over that line, its fibres at minus the top's angle
    /// (the +-45 degree helix). The top face written, and each seam node tied to its image across
    /// the line by `u(image) = R u(node)`, R the half turn (`u_x` equal, `u_y` and `u_z` opposite).
    Turn,
}

impl Half {
    /// The option of `fspa export` that asks for it.
    pub fn flag(self) -> &'static str {
        match self {
            Half::Mirror => "--half",
            Half::Turn => "--half-turn",
        }
    }

    /// The deck's file-name suffix.
    pub fn suffix(self) -> &'static str {
        match self {
            Half::Mirror => "-half",
            Half::Turn => "-half-turn",
        }
    }
}

/// A material's mirror image across the x axis (fibres at minus their angle).
fn reflected(m: &ElementMaterial) -> ElementMaterial {
    match m {
        ElementMaterial::Isotropic { .. } => m.clone(),
        ElementMaterial::Composite { law, a, vf } => ElementMaterial::Composite {
            law: law.clone(),
            a: crate::field::Tensor2 { a11: a.a11, a12: -a.a12, a22: a.a22 },
            vf: *vf,
        },
        ElementMaterial::Laminate { phi, theta, q } => {
            // the shear's couplings to the two stretches change sign
            let mut q = *q;
            for (i, j) in [(0, 2), (1, 2), (2, 0), (2, 1)] {
                q[i][j] = -q[i][j];
            }
            ElementMaterial::Laminate { phi: *phi, theta: -theta, q }
        }
    }
}

/// The sheet's centre line across which the half turn maps the faces: the middle of the nodes'
/// extent in y.
fn centre_line_y(mesh: &Mesh) -> f64 {
    let (lo, hi) = mesh.nodes.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p[1]), h.max(p[1])));
    0.5 * (lo + hi)
}

/// A point's key for finding its image: micrometres.
fn key(x: f64, y: f64) -> (i64, i64) {
    ((x * 1e6).round() as i64, (y * 1e6).round() as i64)
}

/// Whether the pillow is symmetric as `half` asks: every top chamber triangle has a bottom one
/// at its image, of the image's material. Says where it is not.
fn check_symmetry(m: &InpModel, half: Half) -> Result<(), String> {
    let mesh = m.mesh;
    let centroid = |t: &crate::mesh::Tri| {
        let c = t.n.map(|k| mesh.nodes[k]);
        ((c[0][0] + c[1][0] + c[2][0]) / 3.0, (c[0][1] + c[1][1] + c[2][1]) / 3.0)
    };
    let chamber = |t: &crate::mesh::Tri, f: Face| t.face == f && t.zone != crate::mesh::Zone::Seal;
    let bottom: BTreeMap<(i64, i64), usize> = mesh
        .tris
        .iter()
        .enumerate()
        .filter(|(_, t)| chamber(t, Face::Bottom))
        .map(|(i, t)| {
            let (x, y) = centroid(t);
            (key(x, y), i)
        })
        .collect();
    let yc = centre_line_y(mesh);
    for (i, t) in mesh.tris.iter().enumerate().filter(|(_, t)| chamber(t, Face::Top)) {
        let (x, y) = centroid(t);
        let (image, want) = match half {
            Half::Mirror => ((x, y), material_card(&m.materials[i]).0),
            Half::Turn => ((x, 2.0 * yc - y), material_card(&reflected(&m.materials[i])).0),
        };
        let Some(&j) = bottom.get(&key(image.0, image.1)) else {
            return Err(format!(
                "the bottom face's mesh is not the top's image at ({x:.3}, {y:.3}) mm{}",
                if half == Half::Turn {
                    " (the half turn needs diagonals = \"union-jack\" or [\"rising\", \"falling\"])"
                } else {
                    ""
                }
            ));
        };
        let got = material_card(&m.materials[j]).0;
        if got != want {
            return Err(format!(
                "the top face's triangle at ({x:.3}, {y:.3}) mm is {} and its image on the bottom face {got}, not {want}",
                material_card(&m.materials[i]).0
            ));
        }
    }
    Ok(())
}

/// Writes the deck, or says why the mesh cannot be written with the element or the half asked
/// for.
///
/// Each bending group ([`crate::mesh::Tri::bending_group`]: a face's chamber, the welded seal
/// band) gets its own copies of
/// the nodes it shares with another, tied by `*EQUATION`s in the three displacements only: the
/// seams fold freely, as in fspa's shells, and CalculiX sees no node where shell normals meet at
/// an angle (it would make a rigid knot of it, turning the seam into a welded joint).
pub fn write(m: &InpModel) -> Result<Vec<u8>, Refused> {
    use std::collections::BTreeSet;
    let mesh = m.mesh;
    let seal = |t: &crate::mesh::Tri| t.zone == crate::mesh::Zone::Seal;
    if let Some(half) = m.half {
        if half == Half::Turn {
            if mesh.tris.iter().any(seal) {
                return Err(Refused {
                    option: half.flag(),
                    why: "the half turn needs a seal band too narrow to mesh: a meshed band is its own image \
                          across the centre line"
                        .into(),
                    fix: "set [sheet] seal_band_mm below a quarter of [simulation] mesh_size_mm, or export both \
                          faces (leave out --half-turn)",
                });
            }
            if !m.clamped || !m.fixed_dofs.is_empty() {
                return Err(Refused {
                    option: half.flag(),
                    why: "the half turn needs the start clamped".into(),
                    fix: "set [simulation] boundary = \"clamped-start\", or export both faces (leave out --half-turn)",
                });
            }
        }
        check_symmetry(m, half).map_err(|why| Refused::half(half, why))?;
    }
    let keep = |t: &crate::mesh::Tri| m.half.is_none() || t.face == Face::Top;
    // the groups each mesh node and edge belong to, over the whole pillow (bit g for group g)
    let mut node_groups = vec![0u8; mesh.nodes.len()];
    let mut edge_groups: BTreeMap<(usize, usize), u8> = BTreeMap::new();
    for t in &mesh.tris {
        for k in 0..3 {
            let (a, b) = (t.n[k], t.n[(k + 1) % 3]);
            node_groups[a] |= 1 << t.bending_group();
            *edge_groups.entry((a.min(b), a.max(b))).or_default() |= 1 << t.bending_group();
        }
    }
    // nodes in use, numbered from 1; midside nodes after the corners
    let mut used = vec![false; mesh.nodes.len()];
    for t in mesh.tris.iter().filter(|t| keep(t)) {
        for &n in &t.n {
            used[n] = true;
        }
    }
    let mut id = vec![0usize; mesh.nodes.len()];
    let mut next = 1;
    let mut coords: BTreeMap<usize, [f64; 3]> = BTreeMap::new();
    // the deck nodes on a seam between the two faces' chambers
    let mut seam: BTreeSet<usize> = BTreeSet::new();
    let chambers = 0b11u8;
    for (k, p) in mesh.nodes.iter().enumerate() {
        if used[k] {
            id[k] = next;
            coords.insert(next, *p);
            if node_groups[k] & chambers == chambers {
                seam.insert(next);
            }
            next += 1;
        }
    }
    let mut mid: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut midnodes: Vec<usize> = Vec::new();
    let mut elements: Vec<(usize, [usize; 6], String)> = Vec::new();
    let mut groups: Vec<u8> = Vec::new();
    let mut pressurised: Vec<bool> = Vec::new();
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
                coords.insert(next, [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]), 0.5 * (p[2] + q[2])]);
                if edge_groups[&key] & chambers == chambers {
                    seam.insert(next);
                }
                midnodes.push(next);
                next += 1;
                next - 1
            });
            mids[k] = nid;
        }
        // each shell's constants in its own axes: CalculiX (as Abaqus) reads a shell's material
        // in local axes, 1 the projection of x and 2 = normal x 1, so on the bottom face, whose
        // normal points down, 2 is -y and the material is written reflected
        let (mut name, card) = if t.face == Face::Bottom {
            material_card(&reflected(&m.materials[ti]))
        } else {
            material_card(&m.materials[ti])
        };
        if seal(t) {
            // the welded seal band: both layers (the half model holds one of them)
            name += "_SEAL";
        }
        cards.entry(name.clone()).or_insert(card);
        elements.push((elements.len() + 1, [id[t.n[0]], id[t.n[1]], id[t.n[2]], mids[0], mids[1], mids[2]], name));
        groups.push(t.bending_group());
        pressurised.push(!seal(t));
        corners.push(t.n);
    }
    // S8R: the cells' quadrilaterals, their diagonals' midside nodes left out
    let (quads, unused) = match m.element {
        Element::S6 => (None, BTreeSet::new()),
        Element::S8r => {
            let (q, unused) = cells(mesh, &elements, &corners).map_err(|why| Refused {
                option: "--element s8r",
                why,
                fix: "use --element s6 (the default); s8r takes a rectangle's sheet with a uniform continuous design or bare faces",
            })?;
            (Some(q), unused)
        }
    };
    let mut elements: Vec<(usize, Vec<usize>, String)> = match quads {
        None => elements.into_iter().map(|(e, n, name)| (e, n.to_vec(), name)).collect(),
        Some(q) => q,
    };
    // each group's own copies of the nodes it shares with another (the lowest group keeps the
    // node), numbered after the midside nodes
    let mut users: BTreeMap<usize, BTreeSet<u8>> = BTreeMap::new();
    for (e, n, _) in &elements {
        for &v in n {
            users.entry(v).or_default().insert(groups[e - 1]);
        }
    }
    let mut copy_of: BTreeMap<(usize, u8), usize> = BTreeMap::new();
    let mut copies: Vec<(usize, usize)> = Vec::new();
    for (&v, gs) in &users {
        for &g in gs.iter().skip(1) {
            copy_of.insert((v, g), next);
            copies.push((next, v));
            next += 1;
        }
    }
    for (e, n, _) in elements.iter_mut() {
        let g = groups[*e - 1];
        for v in n.iter_mut() {
            if let Some(&c) = copy_of.get(&(*v, g)) {
                *v = c;
            }
        }
    }
    let copies_of = |v: usize| copies.iter().filter(move |(_, o)| *o == v).map(|(c, _)| *c);
    let mut s = format!(
        "** {}\n** written by fspa; units mm, N, MPa; pressures in MPa (kPa / 1000)\n*HEADING\n{}\n*NODE, NSET=NALL\n",
        m.title, m.title
    );
    let node_line = |n: usize, p: [f64; 3]| format!("{n}, {:.9}, {:.9}, {:.9}\n", p[0], p[1], p[2]);
    for k in 0..mesh.nodes.len() {
        if used[k] {
            s += &node_line(id[k], coords[&id[k]]);
        }
    }
    for &n in midnodes.iter().filter(|n| !unused.contains(n)) {
        s += &node_line(n, coords[&n]);
    }
    for &(c, o) in &copies {
        s += &node_line(c, coords[&o]);
    }
    s += &format!("*ELEMENT, TYPE={}, ELSET=EALL\n", if m.element == Element::S6 { "S6" } else { "S8R" });
    for (e, n, _) in &elements {
        let n: Vec<String> = n.iter().map(|v| v.to_string()).collect();
        s += &format!("{e}, {}\n", n.join(", "));
    }
    let id_lines = |ids: &[String]| ids.chunks(16).map(|c| c.join(", ") + "\n").collect::<String>();
    // the elements of each material, in one pass (a textured deck has a material per few elements)
    let mut sets: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for (e, _, name) in &elements {
        sets.entry(name.as_str()).or_default().push(e.to_string());
    }
    for (name, ids) in &sets {
        s += &format!("*ELSET, ELSET=E_{name}\n{}", id_lines(ids));
    }
    // the pressure acts on the chambers; the welded seal band is not pressurised
    let loaded = if pressurised.iter().all(|&p| p) {
        "EALL"
    } else {
        let ids: Vec<String> =
            elements.iter().filter(|(e, _, _)| pressurised[e - 1]).map(|(e, _, _)| e.to_string()).collect();
        s += &format!("*ELSET, ELSET=ECHAMBER\n{}", id_lines(&ids));
        "ECHAMBER"
    };
    let density = match m.procedure {
        Procedure::QuasiStatic => format!("*DENSITY\n{QUASI_STATIC_DENSITY:.3e}\n"),
        Procedure::Static => String::new(),
    };
    for (name, card) in &cards {
        let t = if name.ends_with("_SEAL") && m.half.is_none() { 2.0 * m.thickness_mm } else { m.thickness_mm };
        s += &format!(
            "*MATERIAL, NAME={name}\n{card}{density}*SHELL SECTION, ELSET=E_{name}, MATERIAL={name}\n{t:.6}\n"
        );
    }
    // the supports, as (deck node, first dof, last dof)
    let mut held: Vec<(usize, usize, usize)> = Vec::new();
    // A support along an edge holds the edge's midside node too: an S6 edge whose corners are
    // held but whose midside node is free bends between them, a hinge fspa's model does not have.
    let mids_between = |set: &BTreeSet<usize>| -> Vec<usize> {
        mid.iter()
            .filter(|((a, b), n)| set.contains(a) && set.contains(b) && !unused.contains(n))
            .map(|(_, &n)| n)
            .collect()
    };
    let fixed: BTreeSet<usize> = m.fixed_nodes.iter().copied().filter(|&n| used[n]).collect();
    let last = if m.clamped { 6 } else { 3 };
    for &n in &fixed {
        held.push((id[n], 1, last));
    }
    for n in mids_between(&fixed) {
        held.push((n, 1, last));
    }
    for c in 0..3 {
        let dofs: BTreeSet<usize> = m.fixed_dofs.iter().filter(|&&(n, k)| k == c && used[n]).map(|&(n, _)| n).collect();
        for &n in &dofs {
            held.push((id[n], c + 1, c + 1));
        }
        for n in mids_between(&dofs) {
            held.push((n, c + 1, c + 1));
        }
    }
    if m.half == Some(Half::Mirror) {
        // the seam held in the mid-plane at its corner nodes
        let edges: BTreeSet<usize> = mesh
            .sets
            .start_edge
            .iter()
            .chain(&mesh.sets.end_edge)
            .chain(&mesh.sets.near_edge)
            .chain(&mesh.sets.far_edge)
            .copied()
            .filter(|&n| used[n])
            .collect();
        for &n in &edges {
            held.push((id[n], 3, 3));
        }
        // The seam's midside nodes stay free: holding them too (the exact symmetry condition)
        // makes CalculiX 2.20 stop at 10.6 % of 20 kPa on the bare pillow ("too many
        // cutbacks"), while the corners alone converge to the same measures as the mesh is
        // refined (BENCHMARKS.md, "Code verification against CalculiX").
    }
    // every support on a node holds its copies too
    let with_copies: Vec<(usize, usize, usize)> =
        held.iter().flat_map(|&(n, a, b)| std::iter::once(n).chain(copies_of(n)).map(move |v| (v, a, b))).collect();
    let mut spc: BTreeSet<(usize, usize)> =
        with_copies.iter().flat_map(|&(n, a, b)| (a..=b).map(move |d| (n, d))).collect();
    // the ties: each copy's displacements are its node's; under the half turn each seam node's
    // image moves as the node turned (u_x equal, u_y and u_z opposite), and a node on the centre
    // line stays on it
    let mut ties: Vec<(usize, usize, usize, f64)> = Vec::new();
    for &(c, o) in &copies {
        for d in 1..=3 {
            if !spc.contains(&(c, d)) {
                ties.push((c, o, d, -1.0));
            }
        }
    }
    let mut on_line: Vec<(usize, usize, usize)> = Vec::new();
    if m.half == Some(Half::Turn) {
        let yc = centre_line_y(mesh);
        let at: BTreeMap<(i64, i64), usize> =
            seam.iter().filter(|n| !unused.contains(n)).map(|&n| (key(coords[&n][0], coords[&n][1]), n)).collect();
        for &n in at.values() {
            let p = coords[&n];
            let Some(&img) = at.get(&key(p[0], 2.0 * yc - p[1])) else {
                return Err(Refused::half(
                    Half::Turn,
                    format!("the seam node at ({:.3}, {:.3}) mm has no image across the centre line", p[0], p[1]),
                ));
            };
            if img == n {
                for d in 2..=3 {
                    if spc.insert((n, d)) {
                        on_line.push((n, d, d));
                    }
                }
            } else if p[1] > yc {
                for d in 1..=3 {
                    match (spc.contains(&(n, d)), spc.contains(&(img, d))) {
                        (false, _) => ties.push((n, img, d, if d == 1 { -1.0 } else { 1.0 })),
                        (true, false) => ties.push((img, n, d, if d == 1 { -1.0 } else { 1.0 })),
                        (true, true) => {}
                    }
                }
            }
        }
    }
    s += "*BOUNDARY\n";
    for (n, a, b) in with_copies.iter().chain(&on_line) {
        s += &format!("{n}, {a}, {b}\n");
    }
    if !ties.is_empty() {
        s += "*EQUATION\n";
        for (dep, ind, d, c) in &ties {
            s += &format!("2\n{dep}, {d}, 1.0, {ind}, {d}, {c:.1}\n");
        }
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
                    "** pressure {p} kPa\n*STEP, NLGEOM, INC=1000\n*STATIC\n0.05, 1.0, 1e-6, 0.25\n*DLOAD{}\n{loaded}, P, {:.9e}\n",
                    if k == 0 { "" } else { ", OP=NEW" },
                    p * 1e-3
                )
            }
            Procedure::QuasiStatic => {
                s += &format!(
                    "** pressure {p} kPa (ramp and hold)\n*STEP, NLGEOM, INC=100000\n*DYNAMIC, ALPHA=-0.3\n0.01, 1.0, 1e-8, 0.05\n*DLOAD, AMPLITUDE=PRESSURE\n{loaded}, P, {:.9e}\n",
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
                    half: Some(Half::Mirror),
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
            // (its image on the bottom face too, or the mirror half is refused first)
            let image = mesh
                .tris
                .iter()
                .position(|t| {
                    t.face == Face::Bottom
                        && t.n.map(|k| mesh.nodes[k]) == {
                            let mut c = mesh.tris[first_top].n.map(|k| mesh.nodes[k]);
                            c.swap(1, 2);
                            c
                        }
                })
                .unwrap();
            mats[image] = mats[first_top].clone();
            let why = model(&mats, Element::S8r).unwrap_err().why;
            assert!(why.contains("one material") && why.contains("holds the materials"), "{why}");
            assert!(model(&mats, Element::S6).is_ok());
        }
    }

    /// A +-45 degree helix on the 40 x 20 mm sheet at 5 mm (each face's cells along its own
    /// fibres), start clamped: its mesh, the elements' materials and the deck.
    fn helix(angle_bottom: f64, half: Option<Half>) -> (Mesh, Result<String, Refused>) {
        let zone = crate::geom::RectMm { x0: 0.05, y0: 0.05, x1: 39.95, y1: 19.95 };
        let diagonals = crate::mesh::FaceDiagonals {
            top: crate::mesh::Diagonals::Rising,
            bottom: if angle_bottom < 0.0 { crate::mesh::Diagonals::Falling } else { crate::mesh::Diagonals::Rising },
        };
        let mesh = Mesh::pillow_with(40.0, 20.0, 5.0, &zone, None, diagonals);
        let b =
            crate::material::composite(6676.7, 0.49, 10.0, 0.49, 0.5, crate::material::Micromechanics::RuleOfMixtures)
                .coefficients();
        let mats: Vec<ElementMaterial> = mesh
            .tris
            .iter()
            .map(|t| {
                let deg: f64 = if t.face == Face::Top { 45.0 } else { angle_bottom };
                ElementMaterial::Composite {
                    law: crate::material::CompositeLaw::Eq7(b),
                    a: crate::field::Tensor2::from_angle(deg.to_radians(), 1.0),
                    vf: 0.5,
                }
            })
            .collect();
        let fixed: Vec<usize> = (0..mesh.nodes.len()).filter(|&k| mesh.nodes[k][0] < 1e-9).collect();
        let deck = write(&InpModel {
            title: "helix".into(),
            mesh: &mesh,
            materials: &mats,
            thickness_mm: 0.3,
            fixed_nodes: &fixed,
            fixed_dofs: &[],
            clamped: true,
            pressures_kpa: &[0.1],
            half,
            procedure: Procedure::Static,
            element: Element::S8r,
        })
        .map(|d| String::from_utf8(d).unwrap());
        (mesh, deck)
    }

    /// The deck's nodes (id -> x, y), its equations (dependent, its dof, independent, its
    /// coefficient) and its supports (node, first dof, last dof).
    #[allow(clippy::type_complexity)]
    fn parts(deck: &str) -> (BTreeMap<usize, [f64; 2]>, Vec<(usize, usize, usize, f64)>, Vec<[usize; 3]>) {
        let lines: Vec<&str> = deck.lines().collect();
        let block = |head: &str| -> Vec<Vec<f64>> {
            let Some(at) = lines.iter().position(|l| l.starts_with(head)) else { return vec![] };
            lines[at + 1..]
                .iter()
                .take_while(|l| !l.starts_with('*'))
                .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
                .collect()
        };
        let nodes = block("*NODE").iter().map(|r| (r[0] as usize, [r[1], r[2]])).collect();
        let eq = block("*EQUATION");
        let ties = eq
            .chunks(2)
            .map(|c| {
                assert_eq!(c[0], vec![2.0]);
                let r = &c[1];
                assert_eq!((r[1], r[2]), (r[4], 1.0), "{r:?}");
                (r[0] as usize, r[1] as usize, r[3] as usize, r[5])
            })
            .collect();
        let held = block("*BOUNDARY").iter().map(|r| [r[0] as usize, r[1] as usize, r[2] as usize]).collect();
        (nodes, ties, held)
    }

    #[test]
    fn a_half_turn_deck_ties_each_seam_node_to_its_image_across_the_centre_line() {
        let (mesh, deck) = helix(-45.0, Some(Half::Turn));
        let deck = deck.unwrap();
        let (nodes, ties, held) = parts(&deck);
        // the top face only: half the quadrilaterals, no copies
        let quads =
            deck.split("*ELEMENT, TYPE=S8R, ELSET=EALL\n").nth(1).unwrap().split('*').next().unwrap().lines().count();
        assert_eq!(quads, mesh.tris.iter().filter(|t| t.face == Face::Top).count() / 2);
        // every seam node off the clamp (corner or midside, x > 0 on y = 0, y = 20 or x = 40)
        // is in one tie per displacement with its image (x, 20 - y): u_x equal, u_y and u_z
        // opposite; the one on the centre line (40, 10) is held there
        let seam: Vec<usize> = nodes
            .iter()
            .filter(|(_, p)| {
                p[0] > 1e-9 && (p[1].abs() < 1e-9 || (p[1] - 20.0).abs() < 1e-9 || (p[0] - 40.0).abs() < 1e-9)
            })
            .map(|(&n, _)| n)
            .collect();
        assert_eq!(ties.len(), 3 * (seam.len() - 1) / 2, "{} seam nodes", seam.len());
        for &(dep, d, ind, c) in &ties {
            let (p, q) = (nodes[&dep], nodes[&ind]);
            assert!((p[0] - q[0]).abs() < 1e-9 && (p[1] + q[1] - 20.0).abs() < 1e-9 && p[1] > 10.0, "{p:?} {q:?}");
            assert_eq!(c, if d == 1 { -1.0 } else { 1.0 });
        }
        let tied: std::collections::BTreeSet<usize> = ties.iter().flat_map(|t| [t.0, t.2]).collect();
        assert!(seam.iter().all(|n| tied.contains(n) || nodes[n] == [40.0, 10.0]));
        let centre = nodes.iter().find(|(_, p)| **p == [40.0, 10.0]).map(|(&n, _)| n).unwrap();
        assert!(held.contains(&[centre, 2, 2]) && held.contains(&[centre, 3, 3]));
        // no dependent dof is held or tied twice
        let deps: std::collections::BTreeSet<(usize, usize)> = ties.iter().map(|t| (t.0, t.1)).collect();
        assert_eq!(deps.len(), ties.len());
        assert!(held.iter().all(|h| (h[1]..=h[2]).all(|d| !deps.contains(&(h[0], d)))));
        // a design without the half turn's symmetry (+45 on both faces) is refused, naming why;
        // the mirror half takes that one and refuses the helix
        let why = helix(45.0, Some(Half::Turn)).1.unwrap_err();
        assert!(why.option == "--half-turn" && why.why.contains("image on the bottom face"), "{}", why.why);
        assert!(helix(45.0, Some(Half::Mirror)).1.is_ok());
        assert!(helix(-45.0, Some(Half::Mirror)).1.is_err());
    }

    #[test]
    fn a_deck_of_both_faces_gives_each_face_its_own_seam_nodes_tied_in_displacement_only() {
        let (mesh, deck) = helix(-45.0, None);
        let deck = deck.unwrap();
        let (nodes, ties, held) = parts(&deck);
        // each quadrilateral's id (that of the first of its two triangles) and nodes
        let rows: Vec<Vec<usize>> = deck
            .split("*ELEMENT, TYPE=S8R, ELSET=EALL\n")
            .nth(1)
            .unwrap()
            .split('*')
            .next()
            .unwrap()
            .lines()
            .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), mesh.tris.len() / 2);
        // the top face's elements and the bottom's share no node
        let (top, bottom): (Vec<&Vec<usize>>, Vec<&Vec<usize>>) =
            rows.iter().partition(|r| mesh.tris[r[0] - 1].face == Face::Top);
        assert_eq!(top.len(), bottom.len());
        let of = |es: &[&Vec<usize>]| {
            es.iter().flat_map(|r| r[1..].iter().copied()).collect::<std::collections::BTreeSet<usize>>()
        };
        let (top, bottom) = (of(&top), of(&bottom));
        assert!(top.is_disjoint(&bottom));
        // where the faces meet (the seam), each has its own node at the same place, the two tied
        // in u_x, u_y, u_z (not in the rotations: the seam folds freely), unless the clamp holds
        // both
        let mut pairs = 0;
        let outline = |p: [f64; 2]| p[0].abs() < 1e-9 || p[1].abs() < 1e-9 || p[0] == 40.0 || p[1] == 20.0;
        for &b in bottom.iter().filter(|&&b| outline(nodes[&b])) {
            let Some(&a) = top.iter().find(|m| nodes[*m] == nodes[&b]) else { continue };
            pairs += 1;
            let clamped = |n: usize| held.iter().any(|h| h[0] == n && h[1..] == [1, 6]);
            let mine: Vec<_> = ties.iter().filter(|t| (t.0, t.2) == (a, b) || (t.0, t.2) == (b, a)).collect();
            if clamped(a) || clamped(b) {
                assert!(clamped(a) && clamped(b) && mine.is_empty() && nodes[&b][0] < 1e-9);
            } else {
                assert_eq!(mine.iter().map(|t| t.1).collect::<Vec<_>>(), vec![1, 2, 3], "{a} {b} {:?}", nodes[&b]);
                assert!(mine.iter().all(|t| t.3 == -1.0));
            }
        }
        // corners and midside nodes all round the 40 x 20 mm outline at 5 mm
        assert_eq!(pairs, 2 * 2 * (40 / 5 + 20 / 5), "{pairs}");
        assert_eq!(ties.len(), 3 * (pairs - (2 * 20 / 5 + 1)));
        assert!(ties.iter().all(|t| t.1 <= 3));
    }
}
