//! Nonlinear elimination: the few nodes where Newton's quadratic model fails solved on their own.
//!
//! A textured pillow's slow Newton phase is local: a thin soft flap (the welded band outside a
//! seam, the bare valve zone, a crushed soft gap) turns through a large angle with little to
//! resist it, and the line search cuts every global step to a tenth because the flap's energy is
//! far from quadratic along it, while the rest of the sheet would take the full step
//! (BENCHMARKS.md, "Newton's steps on the finest textured meshes"). So where a full step raises
//! the potential, the nodes that step moves most ([`Model::largest_moves`]: at least a share of
//! the largest move, at most a tenth of the nodes, with two rings of neighbours) are first relaxed
//! at the trial point with every other node held where it is: a Newton descent on the sub-model
//! of the elements that touch them ([`Model::local`]), whose potential differs from the whole
//! pillow's by a constant, so every accepted local step lowers the global potential too. The
//! relaxed point is the next iterate when its potential is below the last one's; otherwise the
//! step is cut back as before (Cai and Li's nonlinear elimination, 2011). The pipeline uses it on
//! textured pillows only (BENCHMARKS.md, "Nonlinear elimination": on continuous designs it led
//! to other equilibria).

use super::{Model, Parts, SolveError, SolveReport, SolverSettings, TriRef};
use crate::mesh::Mesh;

/// Newton iterations a local solve may take.
const LOCAL_ITERATIONS: usize = 30;

impl Model {
    /// The sub-model of every element that touches a node of `marked`, with the free dofs of
    /// the marked nodes its only unknowns (every other node held at the positions it is given).
    /// Node numbers are the whole model's, so a sub-model works on the whole model's positions.
    pub(super) fn local(&self, marked: &[bool]) -> Result<Model, SolveError> {
        let touches = |nodes: &[usize]| nodes.iter().any(|&n| marked[n]);
        let mut keep_tri: Vec<bool> = self.tris.iter().map(|t| touches(&t.n)).collect();
        let fibres: Vec<usize> = (0..self.fibres.len()).filter(|&f| touches(&self.fibres[f].nodes)).collect();
        for &f in &fibres {
            for &(ti, _, _) in &self.fibres[f].tris {
                keep_tri[ti] = true;
            }
        }
        let mut new_index = vec![usize::MAX; self.tris.len()];
        let mut tris: Vec<TriRef> = Vec::new();
        let mut mesh_tris = Vec::new();
        for (t, keep) in keep_tri.iter().enumerate() {
            if *keep {
                new_index[t] = tris.len();
                tris.push(self.tris[t]);
                mesh_tris.push(self.mesh.tris[t]);
            }
        }
        let (patches, bend): (Vec<_>, Vec<_>) = self
            .patches
            .iter()
            .zip(&self.bend)
            .filter(|(p, _)| touches(&p.nodes))
            .map(|(p, b)| (p.clone(), *b))
            .unzip();
        let fibres: Vec<super::fibre::NodeFibre> = fibres
            .iter()
            .map(|&f| {
                let mut nf = self.fibres[f].clone();
                for t in nf.tris.iter_mut() {
                    t.0 = new_index[t.0];
                }
                nf
            })
            .collect();
        let mut free = vec![None; self.free.len()];
        let mut k = 0;
        for (d, f) in self.free.iter().enumerate() {
            if f.is_some() && marked[d / 3] {
                free[d] = Some(k);
                k += 1;
            }
        }
        let mesh =
            Mesh { nodes: self.mesh.nodes.clone(), tris: mesh_tris, sets: Default::default(), cells: self.mesh.cells };
        let mut reach = vec![0.0; k];
        for (d, f) in free.iter().enumerate() {
            if let (Some(l), Some(g)) = (f, self.free[d]) {
                reach[*l] = self.reach[g];
            }
        }
        let mut sub = Model::from_parts(Parts {
            mesh,
            tris,
            patches,
            bend,
            fibres,
            nodal_fibres: self.nodal_fibres,
            free,
            nfree: k,
            hinge: None,
            reach,
        })?;
        sub.relax = self.relax;
        sub.residual = self.residual;
        Ok(sub)
    }

    /// The nodes whose step `dx` (over the free dofs) moves them at least `share` of the largest
    /// move, at most the `most` share of all nodes (those of the largest moves), grown by
    /// `rings` rings of neighbours (nodes that share a triangle).
    pub(super) fn largest_moves(&self, dx: &[f64], share: f64, most: f64, rings: usize) -> Vec<bool> {
        let nodes = self.mesh.nodes.len();
        let mut len = vec![0.0f64; nodes];
        for (d, f) in self.free.iter().enumerate() {
            if let Some(k) = f {
                len[d / 3] += dx[*k] * dx[*k];
            }
        }
        let max = len.iter().fold(0.0f64, |a, &b| a.max(b));
        // the move of the node ranked `most * nodes` from the largest (a selection, not a sort)
        let rank = (most * nodes as f64) as usize;
        let mut moves = len.clone();
        let ranked = if rank < nodes { *moves.select_nth_unstable_by(rank, |a, b| b.total_cmp(a)).1 } else { 0.0 };
        let cut = (share * share * max).max(ranked);
        let mut marked: Vec<bool> = len.iter().map(|&l| l > 0.0 && l >= cut).collect();
        for _ in 0..rings {
            let before = marked.clone();
            for t in &self.mesh.tris {
                if t.n.iter().any(|&n| before[n]) {
                    for &n in &t.n {
                        marked[n] = true;
                    }
                }
            }
        }
        marked
    }

    /// Relaxes the `marked` nodes at pressure `p` (MPa) from `x` with the rest held, until their
    /// residual is at most `target` (N); returns the relaxed positions (never of higher energy),
    /// or None when the sub-model cannot be built or no local step was taken.
    pub(super) fn eliminate(
        &self,
        x: &[[f64; 3]],
        p: f64,
        marked: &[bool],
        target: f64,
        s: &SolverSettings,
        report: &mut SolveReport,
    ) -> Option<Vec<[f64; 3]>> {
        let t0 = std::time::Instant::now();
        let mut sub = self.local(marked).ok()?;
        if sub.nfree == 0 {
            return None;
        }
        let (_, _, _, fref) = sub.evaluate(x, p, false);
        let settings = SolverSettings {
            tol: (target / fref.max(1e-12)).max(s.tol),
            max_iterations: LOCAL_ITERATIONS,
            hinge: false,
            elimination: false,
            twist: false,
            ..*s
        };
        let mut local = SolveReport::default();
        let (xl, step) = sub.descend(x, p, 1e-6, &settings, &mut local);
        report.local_solves += 1;
        report.local_iterations += local.newton_iterations;
        report.local_seconds += t0.elapsed().as_secs_f64();
        (step.iterations > step.rejected_steps).then_some(xl)
    }
}

#[cfg(test)]
mod tests {
    use crate::fem::SolverSettings;
    use crate::fem::pillow::{Boundary, FaceDesign, PillowSpec, build};
    use crate::field::{FaceField, Tensor2};
    use crate::scene::MaterialPreset;

    /// A sub-model's potential differs from the whole pillow's by a constant over the moves of
    /// its nodes, its gradient is the whole gradient's restriction, and a local solve lowers the
    /// whole potential while moving the marked nodes only.
    #[test]
    fn a_sub_model_is_the_whole_pillow_with_the_rest_held() {
        let clamp = Boundary::ClampedStart { length_mm: 4.0 };
        let spec = PillowSpec::preset(60.0, 24.0, 4.0, 4.0, clamp, MaterialPreset::DyneemaTpu.materials());
        let field = FaceField::Uniform(Tensor2::from_angle(0.7, 0.9));
        let face = FaceDesign::Continuous { field: &field, vf: 0.5 };
        let (model, start) = build(&spec, &face, &face).unwrap();
        let x: Vec<[f64; 3]> = start
            .iter()
            .map(|p| [p[0] * 0.98 + 0.3 * (p[1] / 3.0).sin(), p[1] * 0.97, p[2] + 2.0 * (p[0] / 17.0).sin()])
            .collect();
        let marked: Vec<bool> = model.mesh.nodes.iter().map(|n| n[0] > 30.0 && n[0] < 45.0).collect();
        let sub = model.local(&marked).unwrap();
        assert!(sub.nfree > 0 && sub.nfree < model.nfree / 2, "{} of {}", sub.nfree, model.nfree);
        assert!(sub.tris.len() < model.tris.len() && sub.patches.len() < model.patches.len());
        let p = 0.02;
        let moved: Vec<[f64; 3]> = x
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let d: [f64; 3] = std::array::from_fn(|i| {
                    if sub.free[3 * k + i].is_some() { 0.2 * ((k * 3 + i) as f64).sin() } else { 0.0 }
                });
                [v[0] + d[0], v[1] + d[1], v[2] + d[2]]
            })
            .collect();
        let (e0, g0, _, _) = model.evaluate(&x, p, false);
        let (e1, _, _, _) = model.evaluate(&moved, p, false);
        let (s0, h0, _, _) = sub.evaluate(&x, p, false);
        let (s1, _, _, _) = sub.evaluate(&moved, p, false);
        assert!(((e1 - e0) - (s1 - s0)).abs() <= 1e-9 * e0.abs().max(1.0), "{} against {}", e1 - e0, s1 - s0);
        for (d, f) in sub.free.iter().enumerate() {
            if let Some(l) = f {
                let g = model.free[d].map(|k| g0[k]).unwrap();
                assert!((h0[*l] - g).abs() <= 1e-9 * g.abs().max(1e-6), "dof {d}: {} against {g}", h0[*l]);
            }
        }
        let mut report = crate::fem::SolveReport::default();
        let relaxed = model.eliminate(&x, p, &marked, 1e-6, &SolverSettings::default(), &mut report).unwrap();
        assert!(model.evaluate(&relaxed, p, false).0 < e0);
        assert!(report.local_solves == 1 && report.local_iterations > 0);
        for (k, (a, b)) in x.iter().zip(&relaxed).enumerate() {
            assert!(marked[k] || a == b, "node {k} moved: {a:?} -> {b:?}");
        }
    }
}
