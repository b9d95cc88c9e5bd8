//! Assembly of the potential, its gradient and its tangent, in parallel and deterministically.
//!
//! Every element's contributions (energy terms, gradient and pressure-force entries, tangent
//! values in `pattern` order) are computed by independent tasks of [`TASK`] elements on rayon's
//! pool, and then added into the global vectors by one thread in element order, exactly as a
//! serial loop adds them. Floating-point addition is not associative, so this order, not the
//! number of threads, fixes the result: the assembly is bit-identical on one core or many, and so
//! is everything downstream (identical inputs give identical files). Tasks are run [`BLOCK`] at a
//! time, which bounds the contributions held at once (a bending stencil's block has up to
//! 18 x 18 entries).

use rayon::prelude::*;

use super::{Model, bending, cross, dot, green, is_lower, tension};

/// Elements per parallel task.
const TASK: usize = 256;
/// Tasks whose contributions are held at once.
const BLOCK: usize = 16;

/// One task's contributions, in element order.
#[derive(Default)]
struct Part {
    energy: Vec<f64>,
    /// (free dof, gradient contribution).
    grad: Vec<(usize, f64)>,
    /// (free dof, pressure-force contribution).
    pforce: Vec<(usize, f64)>,
    /// Tangent values, in the order of the model's `slot` map.
    hess: Vec<f64>,
}

/// The global sums.
struct Sums<'a> {
    energy: f64,
    grad: Vec<f64>,
    pforce: Vec<f64>,
    vals: Vec<f64>,
    next: usize,
    slot: &'a [u32],
}

impl Sums<'_> {
    fn add(&mut self, part: Part) {
        for e in part.energy {
            self.energy += e;
        }
        for (r, g) in part.grad {
            self.grad[r] += g;
        }
        for (r, f) in part.pforce {
            self.pforce[r] += f;
        }
        for v in part.hess {
            self.vals[self.slot[self.next] as usize] += v;
            self.next += 1;
        }
    }

    /// Runs `task` over `0..n` in tasks of [`TASK`] elements, [`BLOCK`] tasks at a time in
    /// parallel, and adds their parts in order.
    fn run(&mut self, n: usize, task: impl Fn(std::ops::Range<usize>) -> Part + Sync) {
        let mut start = 0;
        while start < n {
            let ranges: Vec<std::ops::Range<usize>> = (0..BLOCK)
                .map(|k| (start + k * TASK).min(n)..(start + (k + 1) * TASK).min(n))
                .filter(|r| !r.is_empty())
                .collect();
            start = (start + BLOCK * TASK).min(n);
            let parts: Vec<Part> = if ranges.len() > 1 {
                ranges.into_par_iter().map(&task).collect()
            } else {
                ranges.into_iter().map(&task).collect()
            };
            for part in parts {
                self.add(part);
            }
        }
    }
}

impl Model {
    /// Energy, gradient over free dofs, (optionally) the matrix values in pattern order, and the
    /// norm of the pressure forces.
    pub(super) fn evaluate(&self, x: &[[f64; 3]], p: f64, hessian: bool) -> (f64, Vec<f64>, Vec<f64>, f64) {
        let mut sums = Sums {
            energy: 0.0,
            grad: vec![0.0; self.nfree],
            pforce: vec![0.0; self.nfree],
            vals: if hessian { vec![0.0; self.symbolic.compute_nnz()] } else { Vec::new() },
            next: 0,
            slot: &self.slot,
        };
        sums.run(self.tris.len(), |r| self.membrane_part(r, x, p, hessian));
        sums.run(self.patches.len(), |r| self.bending_part(r, x, hessian));
        sums.run(self.fibres.len(), |r| self.fibre_part(r, x, hessian));
        debug_assert!(!hessian || sums.next == self.slot.len());
        let fref = sums.pforce.iter().map(|v| v * v).sum::<f64>().sqrt();
        (sums.energy, sums.grad, sums.vals, fref)
    }

    /// Membrane and pressure contributions of triangles `range`.
    fn membrane_part(&self, range: std::ops::Range<usize>, x: &[[f64; 3]], p_kpa: f64, hessian: bool) -> Part {
        let count = range.len();
        let mut out = Part {
            energy: Vec::with_capacity(2 * count),
            grad: Vec::with_capacity(9 * count),
            pforce: Vec::with_capacity(9 * count),
            hess: Vec::with_capacity(if hessian { 81 * count } else { 0 }),
        };
        let free = &self.free;
        for t in &self.tris[range] {
            let xs = t.n.map(|k| x[k]);
            // deformation gradient columns F1 = sum x_a g_a1, F2 = sum x_a g_a2
            let (f1, f2) = t.columns(|k, i| x[k][i]);
            let e = green(f1, f2);
            let (wd, s, tangent) = tension::membrane(&t.qm, &e, self.relax, self.residual);
            let q = &tangent;
            let w = t.area * t.section.thickness;
            out.energy.push(w * wd);
            // B_a rows (Voigt) for node a: [g1 F1, g2 F2, g1 F2 + g2 F1]
            let b = |a: usize| -> [[f64; 3]; 3] {
                let (g1, g2) = (t.g[a][0], t.g[a][1]);
                [
                    [g1 * f1[0], g1 * f1[1], g1 * f1[2]],
                    [g2 * f2[0], g2 * f2[1], g2 * f2[2]],
                    [g1 * f2[0] + g2 * f1[0], g1 * f2[1] + g2 * f1[1], g1 * f2[2] + g2 * f1[2]],
                ]
            };
            let bs = [b(0), b(1), b(2)];
            // the area's collapse resisted ([`tension::collapse`]): dJ/dx_a = g_a1 F2 x n + g_a2 n x F1
            // for the area ratio J = |F1 x F2| and the normal n, and the barrier's dB/dJ, d2B/dJ2
            let mut dj = [[0.0f64; 3]; 3];
            let mut bar = (0.0f64, 0.0f64);
            let m = cross(f1, f2);
            let ratio = dot(m, m).sqrt();
            if let Some((energy, d1, d2)) = tension::collapse(ratio, w * t.qm[0][0].abs().max(t.qm[1][1].abs())) {
                let n = [m[0] / ratio, m[1] / ratio, m[2] / ratio];
                let (a2, b2) = (cross(f2, n), cross(n, f1));
                for (a, row) in dj.iter_mut().enumerate() {
                    for (i, v) in row.iter_mut().enumerate() {
                        *v = t.g[a][0] * a2[i] + t.g[a][1] * b2[i];
                    }
                }
                out.energy.push(energy);
                bar = (d1, d2);
            }
            // pressure: V_t = 1/6 x1 . (x2 x x3), on the closed surface only
            let p = if t.pressurised { p_kpa } else { 0.0 };
            let dv = [cross(xs[1], xs[2]), cross(xs[2], xs[0]), cross(xs[0], xs[1])];
            out.energy.push(-(p * dot(xs[0], dv[0]) / 6.0));
            for a in 0..3 {
                for i in 0..3 {
                    if let Some(r) = free[3 * t.n[a] + i] {
                        let fm = w * (bs[a][0][i] * s[0] + bs[a][1][i] * s[1] + bs[a][2][i] * s[2]) + bar.0 * dj[a][i];
                        let fp = p * dv[a][i] / 6.0;
                        out.grad.push((r, fm - fp));
                        out.pforce.push((r, fp));
                    }
                }
            }
            if !hessian {
                continue;
            }
            // skew matrix [v]x
            let skew = |v: [f64; 3]| [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
            for a in 0..3 {
                for i in 0..3 {
                    let Some(row) = free[3 * t.n[a] + i] else { continue };
                    for bb in 0..3 {
                        // pressure Hessian block d2V/dx_a dx_b = sign * [x_c]x / 6
                        let ph: [[f64; 3]; 3] = if a == bb {
                            [[0.0; 3]; 3]
                        } else {
                            let c = 3 - a - bb;
                            let m = skew(xs[c]);
                            let sign = if (bb + 3 - a) % 3 == 1 { -1.0 } else { 1.0 };
                            [
                                [sign * m[0][0], sign * m[0][1], sign * m[0][2]],
                                [sign * m[1][0], sign * m[1][1], sign * m[1][2]],
                                [sign * m[2][0], sign * m[2][1], sign * m[2][2]],
                            ]
                        };
                        let geo = w
                            * (t.g[a][0] * (s[0] * t.g[bb][0] + s[2] * t.g[bb][1])
                                + t.g[a][1] * (s[2] * t.g[bb][0] + s[1] * t.g[bb][1]));
                        for j in 0..3 {
                            match free[3 * t.n[bb] + j] {
                                Some(col) if is_lower(row, col) => {}
                                _ => continue,
                            }
                            let mut v = if i == j { geo } else { 0.0 };
                            for r in 0..3 {
                                let qb = q[r][0] * bs[bb][0][j] + q[r][1] * bs[bb][1][j] + q[r][2] * bs[bb][2][j];
                                v += w * bs[a][r][i] * qb;
                            }
                            v -= p * ph[i][j] / 6.0;
                            // the barrier's convex part only (see [`tension::collapse`])
                            v += bar.1 * dj[a][i] * dj[bb][j];
                            out.hess.push(v);
                        }
                    }
                }
            }
        }
        out
    }

    /// The fibres' node averages `range` ([`super::fibre`]): `1/2 K eps^2` with `eps` the
    /// weighted mean of the triangles' fibre strains `v^T e` (in the tension-field model a
    /// negative mean keeps the residual share).
    fn fibre_part(&self, range: std::ops::Range<usize>, x: &[[f64; 3]], hessian: bool) -> Part {
        let mut out = Part::default();
        let free = &self.free;
        let mut grad: Vec<[f64; 3]> = Vec::new();
        let mut geo: Vec<f64> = Vec::new();
        for nf in &self.fibres[range] {
            let m = nf.nodes.len();
            grad.clear();
            grad.resize(m, [0.0; 3]);
            geo.clear();
            if hessian {
                geo.resize(m * m, 0.0);
            }
            let mut eps = 0.0;
            for &(ti, w, places) in &nf.tris {
                let t = &self.tris[ti];
                let Some(fib) = t.fib else { continue };
                let v = fib.v;
                let (f1, f2) = t.columns(|k, i| x[k][i]);
                let e = green(f1, f2);
                eps += w * (v[0] * e[0] + v[1] * e[1] + v[2] * e[2]);
                for a in 0..3 {
                    let (g1, g2) = (t.g[a][0], t.g[a][1]);
                    let ga = &mut grad[places[a]];
                    for i in 0..3 {
                        ga[i] += w * (v[0] * g1 * f1[i] + v[1] * g2 * f2[i] + v[2] * (g1 * f2[i] + g2 * f1[i]));
                    }
                    if hessian {
                        for b in 0..3 {
                            let (h1, h2) = (t.g[b][0], t.g[b][1]);
                            geo[places[a] * m + places[b]] +=
                                w * (v[0] * g1 * h1 + v[1] * g2 * h2 + v[2] * (g1 * h2 + g2 * h1));
                        }
                    }
                }
            }
            let k = nf.stiff * if self.relax && eps < 0.0 { self.residual } else { 1.0 };
            out.energy.push(0.5 * k * eps * eps);
            for (j, &node) in nf.nodes.iter().enumerate() {
                for c in 0..3 {
                    if let Some(r) = free[3 * node + c] {
                        out.grad.push((r, k * eps * grad[j][c]));
                    }
                }
            }
            if !hessian {
                continue;
            }
            for (j, &nj) in nf.nodes.iter().enumerate() {
                for c in 0..3 {
                    let Some(row) = free[3 * nj + c] else { continue };
                    for (l, &nl) in nf.nodes.iter().enumerate() {
                        for c2 in 0..3 {
                            match free[3 * nl + c2] {
                                Some(col) if is_lower(row, col) => {}
                                _ => continue,
                            }
                            let mut v = k * grad[j][c] * grad[l][c2];
                            if c == c2 {
                                v += k * eps * geo[j * m + l];
                            }
                            out.hess.push(v);
                        }
                    }
                }
            }
        }
        out
    }

    /// Bending contributions of stencils `range`.
    fn bending_part(&self, range: std::ops::Range<usize>, x: &[[f64; 3]], hessian: bool) -> Part {
        let count = range.len();
        let mut out = Part {
            energy: Vec::with_capacity(count),
            // (a stencil has six nodes but on the sheet's edges and seams)
            grad: Vec::with_capacity(18 * count),
            pforce: Vec::new(),
            hess: Vec::with_capacity(if hessian { 324 * count } else { 0 }),
        };
        let free = &self.free;
        let mut k = bending::Kinematics::default();
        let (mut gb, mut cols, mut row) = (Vec::new(), Vec::new(), Vec::new());
        for (p, (dc, _)) in self.patches[range.clone()].iter().zip(&self.bend[range]) {
            bending::kinematics_into(p, x, hessian, &mut k);
            let m: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| dc[i][j] * k.kappa[j]).sum());
            out.energy.push(0.5 * p.area * (0..3).map(|i| m[i] * k.kappa[i]).sum::<f64>());
            for (j, &node) in p.nodes.iter().enumerate() {
                for c in 0..3 {
                    if let Some(r) = free[3 * node + c] {
                        out.grad.push((r, p.area * (0..3).map(|i| m[i] * k.grad[j][i][c]).sum::<f64>()));
                    }
                }
            }
            let Some(hs) = k.hess.as_ref().filter(|_| hessian) else { continue };
            let n = p.nodes.len();
            // the stencil's free dofs in the tangent's order (position in the block, free
            // index), and the curvature gradients by component over them: the lower side of a
            // row is then a prefix of them, and one pass over it
            cols.clear();
            for &l in &p.order {
                cols.extend((0..3).filter_map(|c| free[3 * p.nodes[l] + c].map(|f| (3 * l + c, f))));
            }
            let w = cols.len();
            gb.clear();
            gb.resize(3 * w, 0.0);
            for (q, &(d, _)) in cols.iter().enumerate() {
                for b in 0..3 {
                    gb[b * w + q] = k.grad[d / 3][b][d % 3];
                }
            }
            for &(dr, fr) in &cols {
                let (j, c) = (dr / 3, dr % 3);
                // D' J_l for this row's J_j: sum_ab D'_ab J[j][a][c] J[l][b][c2]
                let dj: [f64; 3] = std::array::from_fn(|b| (0..3).map(|a| dc[a][b] * k.grad[j][a][c]).sum());
                // the lower side of the tangent only (the row's own dof and those before it)
                let len = cols.partition_point(|&(_, f)| is_lower(fr, f));
                row.clear();
                row.extend((0..len).map(|q| {
                    let mut v = dj[0] * gb[q];
                    v += dj[1] * gb[w + q];
                    v += dj[2] * gb[2 * w + q];
                    v
                }));
                // the curvature's second derivative vanishes between two stencil nodes beyond
                // the triangle's own three (they enter it linearly), and a row beyond them reads
                // the own rows' blocks transposed ([`bending::Kinematics::second`])
                for (v, &(d, _)) in row.iter_mut().zip(&cols) {
                    let (l, c2) = (d / 3, d % 3);
                    if j < 3 {
                        for (mi, hi) in m.iter().zip(hs) {
                            *v += mi * hi[j * n + l].as_slice()[3 * c2 + c];
                        }
                    } else if l < 3 {
                        for (mi, hi) in m.iter().zip(hs) {
                            *v += mi * hi[l * n + j].as_slice()[3 * c + c2];
                        }
                    }
                }
                out.hess.extend(row.iter().map(|v| p.area * v));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use crate::fem::pillow::{Boundary, FaceDesign, Membrane, PillowSpec, ShellModel, build};
    use crate::field::{FaceField, Tensor2};
    use crate::mesh::Zone;
    use crate::scene::MaterialPreset;

    #[test]
    fn the_assembly_is_bit_identical_on_one_thread_and_on_several() {
        let clamp = Boundary::ClampedStart { length_mm: 4.0 };
        let spec = PillowSpec::preset(120.0, 30.0, 1.5, 4.0, clamp, MaterialPreset::DyneemaTpu.materials());
        let field = FaceField::Uniform(Tensor2::from_angle(0.7, 0.9));
        let face = FaceDesign::Continuous { field: &field, vf: 0.5 };
        let (model, start) = build(&spec, &face, &face).unwrap();
        assert!(model.tris.len() > super::TASK * super::BLOCK, "several blocks: {}", model.tris.len());
        // a wrinkled, inflated-looking state: every branch of the tension law is taken somewhere
        let x: Vec<[f64; 3]> = start
            .iter()
            .map(|p| [p[0] * 0.98 + 0.3 * (p[1] / 3.0).sin(), p[1] * 0.97, p[2] + 2.0 * (p[0] / 17.0).sin()])
            .collect();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| model.evaluate(&x, 20.0, true))
        };
        let (one, many) = (run(1), run(3));
        assert_eq!(one.0.to_bits(), many.0.to_bits());
        assert_eq!(one.3.to_bits(), many.3.to_bits());
        assert!(one.1.iter().zip(&many.1).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(one.2.iter().zip(&many.2).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(one.2.iter().any(|v| *v != 0.0) && one.1.iter().all(|v| v.is_finite()));
    }

    /// The 24 x 16 mm pillow of the finite-difference tests.
    fn small_spec(model: ShellModel, membrane: Membrane) -> PillowSpec {
        let preset = PillowSpec::preset(24.0, 16.0, 4.0, 4.0, Boundary::Free, MaterialPreset::DyneemaTpu.materials());
        PillowSpec { model, membrane: Some(membrane), ..preset }
    }

    /// A triangle crushed to a twentieth of its area: its collapse barrier is active, and the
    /// gradient at its nodes still matches central differences of the energy (the tangent keeps
    /// the barrier's convex part only, so it is not compared); crushed further, the energy grows
    /// without bound.
    #[test]
    fn a_crushed_triangle_resists_with_an_exact_gradient() -> Result<(), String> {
        let spec = small_spec(ShellModel::Fabric, Membrane::Triangles);
        let field = FaceField::Uniform(Tensor2::from_angle(0.4, 0.8));
        let (m, start) = build(&spec, &FaceDesign::Continuous { field: &field, vf: 0.5 }, &FaceDesign::Bare)
            .map_err(|e| e.to_string())?;
        let mut x: Vec<[f64; 3]> = start.iter().map(|p| [1.01 * p[0], 0.99 * p[1], 2.0 * p[2]]).collect();
        // an interior triangle of the top face: its third node moved to just off its opposite edge
        let t = m
            .tris
            .iter()
            .position(|t| t.n.iter().all(|&k| (0..3).all(|c| m.free_index(k, c).is_some())))
            .ok_or("no free triangle")?;
        let [a, b, c] = m.tris[t].n;
        let mid: [f64; 3] = std::array::from_fn(|i| 0.5 * (x[a][i] + x[b][i]));
        x[c] = std::array::from_fn(|i| mid[i] + 0.05 * (x[c][i] - mid[i]));
        let (f1, f2) = m.tris[t].columns(|k, i| x[k][i]);
        let area = super::dot(super::cross(f1, f2), super::cross(f1, f2)).sqrt();
        if !(area > 0.0 && area < super::tension::COLLAPSE_RATIO) {
            return Err(format!("area ratio {area} not in the barrier's range"));
        }
        let p_kpa = 5.0;
        let (_, g) = m.gradient(&x, p_kpa);
        let u = m.unknowns_of(&x);
        let h = 1e-6;
        let model = &m;
        let dofs: Vec<usize> =
            [a, b, c].iter().flat_map(|&k| (0..3).filter_map(move |i| model.free_index(k, i))).collect();
        let gmax = dofs.iter().fold(0.0f64, |acc, &k| acc.max(g[k].abs()));
        // the barrier's own force on the crushed node is far above the comparison's tolerance,
        // so an error in it would show
        let tr = &m.tris[t];
        let scale = tr.area * tr.section.thickness * tr.qm[0][0].abs().max(tr.qm[1][1].abs());
        let (_, d1, _) = super::tension::collapse(area, scale).ok_or("the barrier is not active")?;
        let mv = super::cross(f1, f2);
        let n = mv.map(|v| v / area);
        let (a2, b2) = (super::cross(f2, n), super::cross(n, f1));
        let push = (0..3).map(|i| (d1 * (tr.g[2][0] * a2[i] + tr.g[2][1] * b2[i])).powi(2)).sum::<f64>().sqrt();
        if push < 1e-2 * gmax {
            return Err(format!("the barrier's force {push} is lost in the gradient ({gmax})"));
        }
        for &k in &dofs {
            let (mut up, mut dn) = (u.clone(), u.clone());
            up[k] += h;
            dn[k] -= h;
            let fd = (m.gradient(&m.with_unknowns(&x, &up), p_kpa).0 - m.gradient(&m.with_unknowns(&x, &dn), p_kpa).0)
                / (2.0 * h);
            if (fd - g[k]).abs() > 1e-5 * gmax.max(1e-6) {
                return Err(format!("grad {k}: {fd} vs {}", g[k]));
            }
        }
        // crushed further, the pillow's energy grows without bound: as 1 / J once the barrier
        // dominates (the cubic it replaced stayed below k J_c^3)
        let crushed = |share: f64| {
            let mut y = x.clone();
            y[c] = std::array::from_fn(|i| mid[i] + share * (x[c][i] - mid[i]));
            m.gradient(&y, p_kpa).0
        };
        let (e3, e5, e7) = (crushed(1e-3), crushed(1e-5), crushed(1e-7));
        if !(e5 > 50.0 * e3.abs() && e7 > 90.0 * e5) {
            return Err(format!("energies {e3} / {e5} / {e7} at 1e-3 / 1e-5 / 1e-7 of the height"));
        }
        Ok(())
    }

    #[test]
    fn the_collapse_barrier_is_twice_continuous_at_its_ratio_and_absent_above() {
        use super::tension::{COLLAPSE_RATIO, collapse};
        assert!(collapse(COLLAPSE_RATIO + 1e-9, 1.0).is_none() && collapse(0.5, 1.0).is_none());
        assert!(collapse(0.0, 1.0).is_none(), "an exactly vanished area has no normal");
        // the energy and its first two derivatives vanish at the ratio as d^3, d^2 and d
        let (e, d1, d2) = collapse(COLLAPSE_RATIO - 1e-3, 2.0).unwrap_or((1.0, 1.0, 1.0));
        assert!(e > 0.0 && e < 1.1e-8 && d1 < 0.0 && d1 > -3.1e-5 && d2 > 0.0 && d2 < 6.1e-2);
        let (e4, d14, d24) = collapse(COLLAPSE_RATIO - 1e-4, 2.0).unwrap_or((1.0, 1.0, 1.0));
        assert!(e / e4 > 990.0 && d1 / d14 > 99.0 && d2 / d24 > 9.9);
        // and it grows without bound as the area vanishes: the force as 1 / J^2
        let (e6, d16, _) = collapse(1e-6, 1.0).unwrap_or((0.0, 0.0, 0.0));
        let (_, d17, _) = collapse(1e-7, 1.0).unwrap_or((0.0, 0.0, 0.0));
        assert!(e6 > 7e3 && d17 / d16 > 99.0 && d17 < -7e11);
        // derivatives against differences of the energy
        let (j, s) = (0.07, 3.0);
        let f = |r: f64| collapse(r, s).map_or(f64::NAN, |v| v.0);
        let df = |r: f64| collapse(r, s).map_or(f64::NAN, |v| v.1);
        let (_, d1, d2) = collapse(j, s).unwrap_or((0.0, 0.0, 0.0));
        assert!(((f(j + 1e-6) - f(j - 1e-6)) / 2e-6 - d1).abs() < 1e-6);
        assert!(((df(j + 1e-6) - df(j - 1e-6)) / 2e-6 - d2).abs() < 1e-6);
    }

    /// The whole pillow's gradient and tangent (membrane, patch bending with hinged seams, the
    /// welded seal band, pressure) against central differences of the energy, in both models.
    #[test]
    fn the_pillows_gradient_and_tangent_match_finite_differences() {
        let models = [ShellModel::Fabric, ShellModel::Shell];
        for (model, membrane) in models.into_iter().flat_map(|m| [(m, Membrane::Triangles), (m, Membrane::NodalFibres)])
        {
            let spec = small_spec(model, membrane);
            let field = FaceField::Uniform(Tensor2::from_angle(0.4, 0.8));
            let (m, start) =
                build(&spec, &FaceDesign::Continuous { field: &field, vf: 0.5 }, &FaceDesign::Bare).unwrap();
            assert!(m.mesh.tris.iter().any(|t| t.zone == Zone::Seal));
            // a generic inflated-looking state: the bump, stretched and sheared
            let x: Vec<[f64; 3]> = start
                .iter()
                .map(|p| [1.02 * p[0] + 0.01 * p[1], 0.98 * p[1] + 0.2 * (0.3 * p[0]).sin(), 3.0 * p[2] + 0.05 * p[0]])
                .collect();
            let p_kpa = 7.0;
            let (_, g) = m.gradient(&x, p_kpa);
            let u = m.unknowns_of(&x);
            let kd = m.dense_tangent(&x, p_kpa);
            let h = 1e-6;
            let gmax = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for k in (0..u.len()).step_by(7) {
                let (mut up, mut dn) = (u.clone(), u.clone());
                up[k] += h;
                dn[k] -= h;
                let (ep, gp) = m.gradient(&m.with_unknowns(&x, &up), p_kpa);
                let (em, gm) = m.gradient(&m.with_unknowns(&x, &dn), p_kpa);
                let fd = (ep - em) / (2.0 * h);
                assert!(
                    (fd - g[k]).abs() <= 1e-5 * gmax.max(1e-6),
                    "{model:?} {membrane:?} grad {k}: {fd} vs {}",
                    g[k]
                );
                let kmax = kd[k].iter().fold(0.0f64, |a, v| a.max(v.abs()));
                for j in 0..u.len() {
                    let fdk = (gp[j] - gm[j]) / (2.0 * h);
                    assert!(
                        (fdk - kd[j][k]).abs() <= 1e-5 * kmax.max(1e-6),
                        "{model:?} {membrane:?} K[{j}][{k}]: {fdk} vs {}",
                        kd[j][k]
                    );
                }
            }
        }
    }
}
