//! Tests of the shell model: finite-difference gradients and tangents, rigid motions, plate
//! bending in every direction, Hencky's clamped disk and its observed order.

use super::*;
use crate::material::isotropic_q;
use crate::progress::Silent;

fn iso(e: f64, t: f64) -> Section {
    Section::plate(isotropic_q(e, 0.3), t)
}

#[test]
fn gradient_and_tangent_match_finite_differences() {
    let mesh = Mesh::plate(10.0, 6.0, 4, 2);
    let n = mesh.tris.len();
    let m = Model::new(mesh, &vec![iso(10.0, 0.3); n], &[0], &[], true).unwrap();
    // a generic curved, stretched state
    let x: Vec<[f64; 3]> = m
        .mesh
        .nodes
        .iter()
        .map(|p| [1.05 * p[0] + 0.1 * p[1], 0.97 * p[1], 0.3 * (p[0] * 0.4).sin() + 0.05 * p[1] * p[1]])
        .collect();
    let p = 5.0;
    let (_, g) = m.gradient(&x, p);
    let u = m.unknowns_of(&x);
    let h = 1e-6;
    for k in (0..u.len()).step_by(3) {
        let mut up = u.clone();
        up[k] += h;
        let mut dn = u.clone();
        dn[k] -= h;
        let (ep, gp) = m.gradient(&m.with_unknowns(&x, &up), p);
        let (em, gm) = m.gradient(&m.with_unknowns(&x, &dn), p);
        let fd = (ep - em) / (2.0 * h);
        assert!((fd - g[k]).abs() <= 1e-6 * g[k].abs().max(1e-3), "grad {k}: {fd} vs {}", g[k]);
        let kd = m.dense_tangent(&x, p);
        for j in 0..u.len() {
            let fdk = (gp[j] - gm[j]) / (2.0 * h);
            assert!((fdk - kd[j][k]).abs() <= 1e-5 * kd[j][k].abs().max(1e-2), "K[{j}][{k}]: {fdk} vs {}", kd[j][k]);
        }
    }
}

#[test]
fn rigid_motions_cost_nothing_and_a_patch_test_passes() {
    let mesh = Mesh::plate(10.0, 6.0, 6, 4);
    let n = mesh.tris.len();
    let m = Model::new(mesh, &vec![iso(10.0, 0.3); n], &[], &[], true).unwrap();
    // rigid rotation + translation: zero energy, zero gradient
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    let x: Vec<[f64; 3]> =
        m.mesh.nodes.iter().map(|p| [c * p[0] - s * p[2] + 1.0, p[1] - 2.0, s * p[0] + c * p[2] + 3.0]).collect();
    let (e, g) = m.gradient(&x, 0.0);
    assert!(e.abs() < 1e-18 && g.iter().all(|v| v.abs() < 1e-12), "{e}");
    // homogeneous stretch: every interior node in equilibrium (membrane patch test)
    let x: Vec<[f64; 3]> = m.mesh.nodes.iter().map(|p| [1.02 * p[0] + 0.01 * p[1], 0.99 * p[1], 0.0]).collect();
    let (_, g) = m.gradient(&x, 0.0);
    let interior: Vec<usize> = (0..m.mesh.nodes.len())
        .filter(|&k| {
            let p = m.mesh.nodes[k];
            p[0] > 1e-9 && p[0] < 10.0 - 1e-9 && p[1] > 1e-9 && p[1] < 6.0 - 1e-9
        })
        .collect();
    for k in interior {
        for i in 0..3 {
            assert!(g[3 * k + i].abs() < 1e-12, "node {k}: {}", g[3 * k + i]);
        }
    }
}

#[test]
fn cylindrical_bending_energy_matches_the_plate_theory_in_every_direction() {
    // wrap a plate onto a cylinder of radius R about an axis at angle phi: away from the free
    // edges every triangle holds 1/2 (v^T D v) / R^2 per unit area, v = (c^2, s^2, 2 c s) the
    // curvature's direction, for an anisotropic D too (a fibre composite at 30 degrees)
    let (l, w, r) = (20.0, 10.0, 40.0);
    let b = crate::material::composite(4000.0, 0.3, 10.0, 0.45, 0.5, Default::default()).coefficients();
    let q = crate::material::q_of(&b, &crate::field::Tensor2::from_angle(0.5, 1.0));
    let sec = Section::plate(q, 0.3);
    for phi in [0.0f64, 0.5, std::f64::consts::FRAC_PI_4, 1.2, std::f64::consts::FRAC_PI_2] {
        let mesh = Mesh::plate(l, w, 40, 20);
        let (c, s) = (phi.cos(), phi.sin());
        let x: Vec<[f64; 3]> = mesh
            .nodes
            .iter()
            .map(|p| {
                let (u, v) = (c * p[0] + s * p[1], -s * p[0] + c * p[1]);
                let (uu, z) = (r * (u / r).sin(), r * (1.0 - (u / r).cos()));
                [c * uu - s * v, s * uu + c * v, z]
            })
            .collect();
        let d = sec.d;
        let v = [c * c, s * s, 2.0 * c * s];
        let dv: f64 = (0..3).map(|i| (0..3).map(|j| v[i] * d[i][j] * v[j]).sum::<f64>()).sum();
        let (mut e, mut area) = (0.0, 0.0);
        for p in bending::patches(&mesh).unwrap().iter().filter(|p| p.free.is_empty()) {
            let k = bending::kinematics(p, &x, false).kappa;
            e += 0.5 * p.area * (0..3).map(|i| (0..3).map(|j| k[i] * d[i][j] * k[j]).sum::<f64>()).sum::<f64>();
            area += p.area;
        }
        let want = 0.5 * dv / (r * r) * area;
        assert!((e / want - 1.0).abs() < 0.01, "phi {phi}: {e} vs {want}");
    }
}

#[test]
fn a_clamped_disk_matches_hencky() {
    // Foppl-Hencky: w0 = K(nu) a (p a / E t)^(1/3), K(0.49) = 0.5982
    let (a, e, t, nu) = (50.0, 10.0, 0.3, 0.49);
    let mesh = Mesh::disk(a, 16);
    let rim = mesh.sets.near_edge.clone();
    let n = mesh.tris.len();
    let mut m = Model::new(mesh, &vec![Section::plate(isotropic_q(e, nu), t); n], &rim, &[], false).unwrap();
    let p_kpa = 1.0;
    let s = SolverSettings { initial_step_kpa: 0.25, bending: false, ..Default::default() };
    let start = m.bumped_start(1e-3 * a, &vec![1; m.mesh.nodes.len()]);
    let (eq, rep) = m.solve(&[p_kpa], &s, &start, &Silent).map_err(|e| e.0).unwrap();
    let w0 = eq[0].x[0][2];
    let hencky = 0.5982 * a * (p_kpa * 1e-3 * a / (e * t)).cbrt();
    assert!((w0 / hencky - 1.0).abs() < 0.02, "centre deflection {w0} vs Hencky {hencky} ({rep:?})");
}

#[test]
fn hencky_deflection_converges_with_an_observed_order() {
    // p a / (E t) = 8e-3, inside the Foppl-Hencky range (<= 1e-2)
    let (a, e, t, nu, p_kpa): (f64, f64, f64, f64, f64) = (50.0, 10.0, 0.3, 0.49, 0.5);
    let hencky = 0.5982 * a * (p_kpa * 1e-3 * a / (e * t)).cbrt();
    let mut w = Vec::new();
    for rings in [4, 8, 16, 32] {
        let mesh = Mesh::disk(a, rings);
        let rim = mesh.sets.near_edge.clone();
        let n = mesh.tris.len();
        let mut m = Model::new(mesh, &vec![Section::plate(isotropic_q(e, nu), t); n], &rim, &[], false).unwrap();
        let s = SolverSettings { initial_step_kpa: 0.125, bending: false, ..Default::default() };
        let start = m.bumped_start(1e-3 * a, &vec![1; m.mesh.nodes.len()]);
        let (eq, _) = m.solve(&[p_kpa], &s, &start, &Silent).map_err(|e| e.0).unwrap();
        w.push(eq[0].x[0][2]);
    }
    // self-convergence against the finest mesh, and agreement with Hencky there
    let errs: Vec<f64> = w[..3].iter().map(|v| (v - w[3]).abs()).collect();
    let orders: Vec<f64> = errs.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    assert!(orders.iter().all(|o| *o > 1.5 && *o < 3.0), "observed orders {orders:?} (deflections {w:?})");
    assert!((w[3] / hencky - 1.0).abs() < 0.01, "finest {} vs Hencky {hencky}", w[3]);
}

#[test]
fn the_damping_is_floored_at_the_pressures_load_stiffness() {
    // (K + mu D) dx = -r with D the largest of |K_ii|, 1e-6 max |K_jj| and p times a sixth of the
    // perimeters of the node's pressurised triangles, D computed here independently. On this
    // soft, curved, pressurised plate the tangent is indefinite and damping by its diagonal alone
    // (mu = 1) does not make it positive definite; floored at the pressure's scale it does.
    let mesh = Mesh::plate(10.0, 6.0, 4, 2);
    let n = mesh.tris.len();
    let mut m = Model::new(mesh, &vec![iso(0.1, 0.3); n], &[0], &[], true).unwrap();
    let x: Vec<[f64; 3]> =
        m.mesh.nodes.iter().map(|p| [1.05 * p[0] + 0.1 * p[1], 1.02 * p[1], 0.3 * (p[0] * 0.4).sin()]).collect();
    let (p, mu) = (0.05, 1.0);
    let (_, g, vals, _) = m.evaluate(&x, p, true);
    let kd = m.dense_tangent(&x, p * 1e3);
    let mut perimeter = vec![0.0; m.mesh.nodes.len()];
    for t in &m.mesh.tris {
        let q = t.n.map(|k| m.mesh.nodes[k]);
        let len = |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let per = len(q[0], q[1]) + len(q[1], q[2]) + len(q[2], q[0]);
        assert!(t.zone != crate::mesh::Zone::Seal);
        for &k in &t.n {
            perimeter[k] += per;
        }
    }
    let nf = g.len();
    let dmax = (0..nf).map(|i| kd[i][i].abs()).fold(0.0, f64::max);
    let node_of: Vec<usize> =
        (0..3 * m.mesh.nodes.len()).filter(|&d| m.free_index(d / 3, d % 3).is_some()).map(|d| d / 3).collect();
    let floor = |i: usize| p * perimeter[node_of[i]] / 6.0;
    assert!((0..nf).any(|i| floor(i) > kd[i][i].abs()), "the floor is active somewhere in this case");
    let mut rep = SolveReport::default();
    assert!(m.damped_solve(&vals, &g, mu, 0.0, true, &mut rep).is_err(), "indefinite without the floor");
    let dx = m.damped_solve(&vals, &g, mu, p, true, &mut rep).unwrap();
    let gmax = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for i in 0..nf {
        let d = kd[i][i].abs().max(1e-6 * dmax).max(floor(i)).max(1e-12);
        let lhs: f64 = (0..nf).map(|j| kd[i][j] * dx[j]).sum::<f64>() + mu * d * dx[i];
        assert!((lhs + g[i]).abs() <= 1e-9 * gmax, "row {i}: {lhs} against {}", -g[i]);
    }
}

#[test]
fn the_tangents_pattern_from_the_node_couplings_is_every_assembled_entry_once() {
    // a graded plate (stencils of 3 to 12 nodes), one node held wholly and single components of
    // two others: the pattern built from the nodes' couplings against the sorted list of every
    // entry the assembly adds, and each entry's position against its row and column
    let mesh = Mesh::plate(10.0, 6.0, 6, 4);
    let marked: Vec<bool> = (0..mesh.tris.len()).map(|t| t % 3 == 0).collect();
    let mesh = mesh.bisect(&marked);
    let n = mesh.tris.len();
    let m = Model::new(mesh, &vec![iso(10.0, 0.3); n], &[0], &[(5, 2), (9, 0)], true).unwrap();
    let mut entries = Vec::new();
    let elements = m
        .mesh
        .tris
        .iter()
        .map(|t| t.n.to_vec())
        .chain(m.patches.iter().map(|p| p.order.iter().map(|&q| p.nodes[q]).collect()))
        .collect::<Vec<_>>();
    assert!(elements.iter().any(|e| e.len() > 9), "some large stencils");
    for e in &elements {
        for &a in e {
            for i in 0..3 {
                let Some(r) = m.free[3 * a + i] else { continue };
                for &b in e {
                    for j in 0..3 {
                        if let Some(c) = m.free[3 * b + j].filter(|&c| super::is_lower(r, c)) {
                            entries.push((r, c));
                        }
                    }
                }
            }
        }
    }
    assert_eq!(entries.len(), m.slot.len());
    let (cp, ri) = (m.symbolic.col_ptr(), m.symbolic.row_idx());
    for (&(r, c), &s) in entries.iter().zip(&m.slot) {
        let s = s as usize;
        assert!(cp[c] <= s && s < cp[c + 1] && ri[s] == r, "entry ({r}, {c}) at {s}");
    }
    let mut unique: Vec<(usize, usize)> = entries.clone();
    unique.extend((0..m.nfree).map(|d| (d, d)));
    unique.sort_by_key(|&(r, c)| (c, r));
    unique.dedup();
    assert_eq!(unique.len(), ri.len(), "no entry the assembly never adds");
    for (d, &s) in m.diag_slot.iter().enumerate() {
        assert!(cp[d] <= s && s < cp[d + 1] && ri[s] == d);
    }
}

#[test]
fn a_failed_solve_names_a_face_limper_than_any_fabric_and_only_such_a_face() -> Result<(), String> {
    use super::pillow::{Boundary, FaceDesign, PillowSpec, build};
    use crate::material::Material;
    let layer = |name: &str, e: f64, t: f64, d: f64| Material {
        name: name.into(),
        youngs_modulus_mpa: e,
        poisson_ratio: 0.49,
        thickness_mm: t,
        bending_rigidity_nmm: Some(d),
    };
    for (d, limp) in [(1e-6, true), (0.03, false)] {
        let sp = PillowSpec::preset(
            60.0,
            20.0,
            4.0,
            3.0,
            Boundary::Free,
            (layer("patch", 8000.0, 0.25, 0.1), layer("film", 10.0, 0.3, d)),
        );
        let (mut m, start) = build(&sp, &FaceDesign::Bare, &FaceDesign::Bare).map_err(|e| e.to_string())?;
        // bare faces bend with the film's rigidity; the welded band (two plies) is far stiffer
        if m.softest_bending().is_none_or(|s| (s / d - 1.0).abs() > 1e-9) {
            return Err(format!("softest {:?} against the film's {d}", m.softest_bending()));
        }
        // one Newton iteration and no cut-back: the first increment fails, whatever the rigidity
        let st = SolverSettings { max_iterations: 1, min_step_kpa: 40.0, ..SolverSettings::default() };
        let msg = match m.solve(&[40.0], &st, &start, &Silent) {
            Ok(_) => return Err(format!("D = {d}: converged in one iteration")),
            Err((e, _)) => e.to_string(),
        };
        let named =
            msg.contains("limpest face bends with a rigidity of 1.00e-6 N mm") && msg.contains("bending_rigidity_nmm");
        if named != limp || !msg.contains("did not converge") || msg.contains("NaN") {
            return Err(format!("D = {d}: {msg}"));
        }
    }
    Ok(())
}
