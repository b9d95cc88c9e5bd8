use super::cards::shell_solid;
use super::*;
use crate::material::rotated;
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
    let b = crate::material::composite(6676.7, 0.49, 10.0, 0.49, 0.5, crate::material::Micromechanics::RuleOfMixtures)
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
    helix_banded(0.05, angle_bottom, half)
}

/// [`helix`] with a seal band `seal` mm wide (meshed from 1.25 mm), the clamp as fspa's: the
/// strip of the band's width, at least a cell.
fn helix_banded(seal: f64, angle_bottom: f64, half: Option<Half>) -> (Mesh, Result<String, Refused>) {
    let zone = crate::geom::RectMm { x0: seal, y0: seal, x1: 40.0 - seal, y1: 20.0 - seal };
    let diagonals = crate::mesh::FaceDiagonals {
        top: crate::mesh::Diagonals::Rising,
        bottom: if angle_bottom < 0.0 { crate::mesh::Diagonals::Falling } else { crate::mesh::Diagonals::Rising },
    };
    let mesh = Mesh::pillow_with(40.0, 20.0, 5.0, &zone, None, diagonals);
    let b = crate::material::composite(6676.7, 0.49, 10.0, 0.49, 0.5, crate::material::Micromechanics::RuleOfMixtures)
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
    let fixed: Vec<usize> = (0..mesh.nodes.len()).filter(|&k| mesh.nodes[k][0] <= seal.max(5.0) + 1e-9).collect();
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

/// The deck's S8R elements: each quadrilateral's id (that of the first of its two triangles),
/// then its nodes.
fn s8r_rows(deck: &str) -> Vec<Vec<usize>> {
    deck.split("*ELEMENT, TYPE=S8R, ELSET=EALL\n")
        .nth(1)
        .unwrap()
        .split('*')
        .next()
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .collect()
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
    // every seam node off the clamp (corner or midside, x > 5 on y = 0, y = 20 or x = 40)
    // is in one tie per displacement with its image (x, 20 - y): u_x equal, u_y and u_z
    // opposite; the one on the centre line (40, 10) is held there
    let seam: Vec<usize> = nodes
        .iter()
        .filter(|(_, p)| {
            p[0] > 5.0 + 1e-9 && (p[1].abs() < 1e-9 || (p[1] - 20.0).abs() < 1e-9 || (p[0] - 40.0).abs() < 1e-9)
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
    let rows = s8r_rows(&deck);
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
            assert!(clamped(a) && clamped(b) && mine.is_empty() && nodes[&b][0] <= 5.0 + 1e-9);
        } else {
            assert_eq!(mine.iter().map(|t| t.1).collect::<Vec<_>>(), vec![1, 2, 3], "{a} {b} {:?}", nodes[&b]);
            assert!(mine.iter().all(|t| t.3 == -1.0));
        }
    }
    // corners and midside nodes all round the 40 x 20 mm outline at 5 mm
    assert_eq!(pairs, 2 * 2 * (40 / 5 + 20 / 5), "{pairs}");
    // the clamp's strip (x <= 5 mm) holds the start edge's 9 and 2 more on each side
    assert_eq!(ties.len(), 3 * (pairs - (2 * 20 / 5 + 1) - 4));
    assert!(ties.iter().all(|t| t.1 <= 3));
}

#[test]
fn a_clamp_holds_the_rotations_of_the_surface_it_grips_not_of_a_face_at_its_edge() {
    // a 5 mm meshed seal band, the start's strip of it clamped
    let (mesh, deck) = helix_banded(5.0, -45.0, None);
    let deck = deck.unwrap();
    let (nodes, ties, held) = parts(&deck);
    let rows = s8r_rows(&deck);
    // each deck node's bending group (a copy belongs to one group)
    let mut group: BTreeMap<usize, u8> = BTreeMap::new();
    for r in &rows {
        let g = mesh.tris[r[0] - 1].bending_group();
        for &v in &r[1..] {
            assert_eq!(*group.entry(v).or_insert(g), g, "node {v} in two groups");
        }
    }
    let dofs = |n: usize| held.iter().find(|h| h[0] == n).map(|h| (h[1], h[2]));
    let band = crate::mesh::Tri::bending_group(mesh.tris.iter().find(|t| t.zone == crate::mesh::Zone::Seal).unwrap());
    let (mut gripped, mut folding) = (0, 0);
    for (&n, p) in &nodes {
        if p[0] > 5.0 + 1e-9 || !group.contains_key(&n) {
            continue;
        }
        if group[&n] == band {
            // the band's strip: all six held
            assert_eq!(dofs(n), Some((1, 6)), "band node {n} at {p:?}");
            gripped += 1;
        } else {
            // the faces meet the clamped band at the seam x = 5 mm only, held there in place
            // but free to fold out of the weld
            assert!((p[0] - 5.0).abs() < 1e-9, "face node {n} at {p:?} inside the clamp");
            assert_eq!(dofs(n), Some((1, 3)), "face node {n} at {p:?}");
            folding += 1;
        }
    }
    // the band's strip: 2 x 5 corners and 4 + 4 + 5 midside nodes; each face's seam across the
    // start between the band's sides, 3 corners and 2 midside nodes
    assert_eq!((gripped, folding), (23, 2 * 5));
    assert!(ties.iter().all(|t| t.1 <= 3));
}
