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
//! One `*STEP, NLGEOM` per pressure. Supports as in fspa (3-2-1 or clamped end; a clamp also
//! holds the rotations of the surfaces it grips, not of one that only meets its edge).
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

mod cards;
mod cells;
mod half;
#[cfg(test)]
mod tests;

use cards::material_card;
use cells::cells;
pub use half::Half;
use half::{centre_line_y, check_symmetry, key, reflected};

use crate::fem::pillow::ElementMaterial;
use crate::field::Face;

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
    // A clamp holds the rotations only of the surfaces it grips: the nodes of elements whose every
    // node is held. A surface that meets the clamped strip along its edge only (a face at the
    // seam of a clamped seal band) keeps its rotations there, as in fspa's shells, where a face's
    // bending patch takes no slope from another surface: the face folds out of the clamped weld
    // as out of the weld everywhere else. Clamping those copies too stiffened the start of a
    // pillow with a meshed band (the helix's twist 0.65 degree low all along its length).
    let gripped: BTreeSet<usize> = {
        let origin: BTreeMap<usize, usize> = copies.iter().map(|&(c, o)| (c, o)).collect();
        let rigid: BTreeSet<usize> = held.iter().filter(|h| h.2 == 6).map(|h| h.0).collect();
        elements
            .iter()
            .filter(|(_, n, _)| n.iter().all(|v| rigid.contains(origin.get(v).unwrap_or(v))))
            .flat_map(|(_, n, _)| n.iter().copied())
            .collect()
    };
    // every support on a node holds its copies too (their rotations where their surface is gripped)
    let with_copies: Vec<(usize, usize, usize)> = held
        .iter()
        .flat_map(|&(n, a, b)| std::iter::once(n).chain(copies_of(n)).map(move |v| (v, a, b)))
        .map(|(v, a, b)| (v, a, if b == 6 && !gripped.contains(&v) { 3 } else { b }))
        .collect();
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
