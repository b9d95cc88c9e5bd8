//! Newton's method with damping and a line search, load stepping, nested starts and the
//! relaxation of a stiffened path: the [`Model`]'s solver (the module docs of [`super`] explain
//! the strategy).

use std::time::Instant;

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMatRef, Triplet};
use faer::{Conj, Mat, MatMut, Par, Side};

use super::{Equilibrium, Model, SolveError, SolveReport, SolverSettings, StepReport, hinge, ordering};
use crate::progress::Progress;

/// The tangent's sparse Cholesky factor: the symbolic analysis (once per model, in whichever
/// of faer's approximate minimum degree order and the band of reverse Cuthill-McKee gives the
/// smaller factor, [`ordering`]), the factor's values and the workspace, allocated once and
/// reused by every factorisation (a fresh factor per Newton iteration spends its time faulting
/// in and zeroing pages: BENCHMARKS.md, "Factor storage").
pub(super) struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    stack: MemBuffer,
}

impl Factor {
    /// Analyses the pattern of `a` (the tangent's lower side and diagonal).
    fn new(a: SymbolicSparseColMatRef<'_, usize>) -> Result<Factor, String> {
        let amd = factorize_symbolic_cholesky(a, Side::Lower, SymmetricOrdering::Amd, Default::default())
            .map_err(|e| format!("{e:?}"))?;
        let order = ordering::rcm(&ordering::Graph::from_lower(a.nrows(), a.col_ptr(), a.row_idx()));
        let inverse = ordering::inverse(&order);
        let perm = faer::perm::PermRef::new_checked(&order, &inverse, order.len());
        let band = factorize_symbolic_cholesky(a, Side::Lower, SymmetricOrdering::Custom(perm), Default::default())
            .map_err(|e| format!("{e:?}"))?;
        let symbolic = if band.len_val() < amd.len_val() { band } else { amd };
        let (values, stack) = Self::storage(&symbolic)?;
        Ok(Factor { symbolic, values, stack })
    }

    fn storage(symbolic: &SymbolicCholesky<usize>) -> Result<(Vec<f64>, MemBuffer), String> {
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let stack = MemBuffer::try_new(req).map_err(|_| "out of memory for the factor's workspace".to_string())?;
        Ok((vec![0.0; symbolic.len_val()], stack))
    }

    /// Fresh storage for the next factorisation (the previous behaviour, for comparison).
    fn renew(&mut self) -> Result<(), String> {
        (self.values, self.stack) = (Vec::new(), MemBuffer::new(StackReq::EMPTY));
        (self.values, self.stack) = Self::storage(&self.symbolic)?;
        Ok(())
    }

    /// The numeric factorisation of `a` (the analysed pattern), or why it is not positive definite.
    fn factorize(&mut self, a: SparseColMatRef<'_, usize, f64>) -> Result<(), String> {
        self.symbolic
            .factorize_numeric_llt(
                &mut self.values,
                a,
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut self.stack),
                Default::default(),
            )
            .map(|_| ())
            .map_err(|e| format!("{e:?}"))
    }

    /// Solves with the last factorisation in place.
    fn solve_in_place(&mut self, rhs: MatMut<'_, f64>) {
        faer::sparse::linalg::cholesky::LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            rhs,
            Par::Seq,
            MemStack::new(&mut self.stack),
        );
    }
}

/// The symmetric matrix whose lower side (and diagonal) `lower` holds, both sides stored.
fn full_matrix(lower: SparseColMatRef<'_, usize, f64>) -> Result<SparseColMat<usize, f64>, String> {
    let (cp, ri, v) = (lower.symbolic().col_ptr(), lower.symbolic().row_idx(), lower.val());
    let mut entries = Vec::with_capacity(2 * v.len());
    for c in 0..lower.ncols() {
        for e in cp[c]..cp[c + 1] {
            entries.push(Triplet::new(ri[e], c, v[e]));
            if ri[e] != c {
                entries.push(Triplet::new(c, ri[e], v[e]));
            }
        }
    }
    SparseColMat::try_new_from_triplets(lower.nrows(), lower.ncols(), &entries).map_err(|e| format!("{e:?}"))
}

/// The state of a load path: the last equilibrium and the one before it (for the secant
/// predictor), the next increment and the damping that last worked.
struct Path {
    x: Vec<[f64; 3]>,
    p: f64,
    prev: Option<(Vec<[f64; 3]>, f64)>,
    dp: f64,
    mu: f64,
}

/// Nonlinear elimination's nodes ([`super::eliminate`]): those a failed full step moves at
/// least this share of its largest move, at most this share of the nodes (the largest moves),
/// and this many rings of their neighbours.
const ELIMINATE_SHARE: f64 = 0.3;
const ELIMINATE_NODES: f64 = 0.1;
const ELIMINATE_RINGS: usize = 2;

/// Below this bending rigidity (N mm) a face is limper than any woven fabric: cantilever
/// (ASTM D1388) and KES-FB2 tests give 1e-3 to 1e-1 N mm (docs/scene.md).
pub const LIMP_RIGIDITY_NMM: f64 = 1e-3;

/// The load path's failure at `p_kpa` with the last attempt's residual, naming a face's bending
/// rigidity where it is below [`LIMP_RIGIDITY_NMM`]: with next to nothing resisting its
/// out-of-plane modes, its wrinkles have no scale the mesh can resolve.
fn no_convergence(
    model: &Model,
    p_kpa: f64,
    step_kpa: f64,
    report: &SolveReport,
    step: &StepReport,
    mut why: String,
) -> SolveError {
    if let Some(d) = model.softest_bending().filter(|d| *d < LIMP_RIGIDITY_NMM) {
        why.push_str(&format!(
            "; the limpest face bends with a rigidity of {d:.2e} N mm, below the {LIMP_RIGIDITY_NMM:.0e} N mm of \
             the limpest woven fabrics, so almost nothing holds its wrinkles at the mesh's scale: give its \
             material a measured bending_rigidity_nmm"
        ));
    }
    SolveError::NoConvergence {
        p_kpa,
        step_kpa,
        iterations: report.newton_iterations,
        residual: step.residual,
        reference: step.reference,
        why,
    }
}

/// The report of one Newton solve at pressure `p` (MPa).
fn step_report(
    p: f64,
    converged: bool,
    iterations: usize,
    rejected_steps: usize,
    residual: f64,
    reference: f64,
    final_mu: f64,
) -> StepReport {
    StepReport { p_kpa: p * 1e3, converged, iterations, rejected_steps, residual, reference, final_mu }
}

impl Model {
    /// Solves `(K + mu D) dx = -r` where `k` holds K's CSC values and D is diagonal: at each dof
    /// the largest of K's absolute diagonal, 1e-6 of its largest entry and the scale of the
    /// pressure `p`'s (MPa) load stiffness there, `p` times a sixth of the perimeters of the
    /// pressurised triangles around the node. The volume's Hessian has no diagonal (the volume is
    /// linear in each node's position), so where the membrane is slack or wrinkled its negative
    /// curvature is off the diagonal of K, and damping by K's diagonal alone needed `mu` of ten
    /// and more to make the tangent positive definite there (a crawl of short steps on verify's
    /// finest textured meshes; BENCHMARKS.md, "The clamp's hinge").
    pub(super) fn damped_solve(
        &mut self,
        k: &[f64],
        r: &[f64],
        mu: f64,
        p: f64,
        positive_definite: bool,
        report: &mut SolveReport,
    ) -> Result<Vec<f64>, String> {
        let n = self.nfree;
        let mut vals = k.to_vec();
        let dmax = self.diag_slot.iter().fold(0.0f64, |m, &d| m.max(k[d].abs()));
        for (&d, &reach) in self.diag_slot.iter().zip(&self.reach) {
            vals[d] += mu * k[d].abs().max(1e-6 * dmax).max(p.abs() * reach).max(1e-12);
        }
        let t0 = Instant::now();
        let mat = SparseColMatRef::<usize, f64>::new(self.symbolic.as_ref(), &vals);
        let mut rhs = Mat::<f64>::from_fn(n, 1, |i, _| -r[i]);
        if positive_definite {
            // Cholesky: fails (and the caller raises the damping) unless K + mu D is positive
            // definite, which makes every accepted direction a descent direction
            let f = match &mut self.llt {
                Some(f) => f,
                slot => {
                    let f = slot.insert(Factor::new(mat.symbolic())?);
                    report.symbolic_seconds += t0.elapsed().as_secs_f64();
                    f
                }
            };
            let t0 = Instant::now();
            report.factor_entries = f.values.len();
            if !self.reuse_factor {
                f.renew()?;
            }
            let ok = f.factorize(mat);
            report.factorizations += 1;
            report.factor_seconds += t0.elapsed().as_secs_f64();
            if let Err(e) = ok {
                report.failed_factor_seconds += t0.elapsed().as_secs_f64();
                return Err(format!("not positive definite ({e})"));
            }
            let t1 = Instant::now();
            f.solve_in_place(rhs.as_mut());
            report.solve_seconds += t1.elapsed().as_secs_f64();
        } else {
            // LU reads the whole matrix: the lower side mirrored
            let full = full_matrix(mat)?;
            let sym = match &self.symbolic_lu {
                Some(sym) => sym.clone(),
                None => {
                    let sym = SymbolicLu::try_new(full.symbolic()).map_err(|e| format!("{e:?}"))?;
                    self.symbolic_lu.insert(sym).clone()
                }
            };
            let lu = Lu::try_new_with_symbolic(sym, full.as_ref()).map_err(|e| format!("singular tangent ({e:?})"))?;
            report.factorizations += 1;
            report.factor_seconds += t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            lu.solve_in_place(rhs.as_mut());
            report.solve_seconds += t1.elapsed().as_secs_f64();
        }
        let dx: Vec<f64> = (0..n).map(|i| rhs[(i, 0)]).collect();
        if dx.iter().any(|v| !v.is_finite()) {
            return Err("the linear solve produced non-finite values".into());
        }
        Ok(dx)
    }

    /// Newton-LM at pressure `p` (MPa) from `x`. Returns the converged positions or the report
    /// of the failed attempt.
    pub(super) fn newton(
        &mut self,
        x0: &[[f64; 3]],
        p: f64,
        mu0: f64,
        s: &SolverSettings,
        report: &mut SolveReport,
    ) -> (Option<Vec<[f64; 3]>>, StepReport) {
        let (x, step) = self.descend(x0, p, mu0, s, report);
        (step.converged.then_some(x), step)
    }

    /// [`Model::newton`]'s descent: the last iterate (converged or not, of no higher energy
    /// than `x0`) and the report.
    pub(super) fn descend(
        &mut self,
        x0: &[[f64; 3]],
        p: f64,
        mu0: f64,
        s: &SolverSettings,
        report: &mut SolveReport,
    ) -> (Vec<[f64; 3]>, StepReport) {
        let mut u = self.unknowns(x0);
        let mut x = x0.to_vec();
        let mut mu = mu0;
        let mut rejected = 0;
        // successful steps to take at the present damping before lowering it again after the
        // tangent was found indefinite (lowering it at once fails again half of the time)
        let mut hold = 0usize;
        let t0 = Instant::now();
        let (mut energy, mut grad, mut vals, mut fref) = self.evaluate(&x, p, true);
        report.assemble_seconds += t0.elapsed().as_secs_f64();
        let mut it = 0;
        let mut last_res = f64::INFINITY;
        let mut stale = false;
        // the clamp's hinge: its axis stays where the fixed nodes hold it
        let hinge = if s.hinge { self.hinge.clone() } else { None };
        let axis = hinge.as_ref().and_then(|h| h.axis(x0));
        // the pillow's progressive twist beyond it: its axis moves with the free end
        let twist = if s.hinge && s.twist { self.twist.clone() } else { None };
        while it < s.max_iterations {
            let res = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
            last_res = res;
            let reference = fref.max(1e-12);
            if !res.is_finite() || !energy.is_finite() {
                break;
            }
            if res <= s.tol * reference {
                return (x, step_report(p, true, it, rejected, res, reference, mu));
            }
            if stale {
                let t1 = Instant::now();
                vals = self.evaluate(&x, p, true).2;
                report.assemble_seconds += t1.elapsed().as_secs_f64();
                stale = false;
            }
            it += 1;
            report.newton_iterations += 1;
            let dx = match self.damped_solve(&vals, &grad, mu, if s.pressure_damping { p } else { 0.0 }, true, report) {
                Ok(d) => d,
                Err(_) => {
                    mu = (mu * 4.0).max(1e-8);
                    hold = s.damping_hold;
                    rejected += 1;
                    if mu > 1e12 {
                        break;
                    }
                    continue;
                }
            };
            let energy_norm = grad.iter().zip(&dx).map(|(g, d)| g * d).sum::<f64>().abs();
            let slope = grad.iter().zip(&dx).map(|(g, d)| g * d).sum::<f64>();
            let scale = energy.abs().max(1e-30);
            // the full step, then (when it raises the energy) backtracking along it: energy
            // evaluations are far cheaper than the refactorisations a raised damping costs
            let mut alpha = 1.0;
            let mut accepted = None;
            // the step's turn about the hinge, `theta t`, taken as the rotation by theta (at
            // most the largest turn: the path's slope at the start is then R . (dx - (theta -
            // turn) t))
            let turn = hinge.as_ref().zip(axis.as_ref()).and_then(|(h, a)| {
                let t = h.field(a, &x, &self.free, self.nfree);
                let tt: f64 = t.iter().map(|v| v * v).sum();
                let theta = t.iter().zip(&dx).map(|(a, b)| a * b).sum::<f64>() / tt;
                (tt > 0.0 && theta.is_finite() && theta != 0.0).then_some((h, a, t, theta))
            });
            // the step's progressive twist (after the hinge's turn), `phi s`, taken as the exact
            // rotations by phi at the free end ([`hinge::Twist`])
            let twisting = twist.as_ref().zip(axis.as_ref()).and_then(|(tw, ha)| {
                let ta = tw.axis(ha, &x)?;
                let f = tw.field(&ta, &x, &self.free, self.nfree);
                let ff: f64 = f.iter().map(|v| v * v).sum();
                let rest: f64 = match &turn {
                    Some((_, _, t, theta)) => {
                        f.iter().zip(dx.iter().zip(t)).map(|(f, (d, t))| f * (d - theta * t)).sum()
                    }
                    None => f.iter().zip(&dx).map(|(f, d)| f * d).sum(),
                };
                let phi = rest / ff;
                (ff > 0.0 && phi.is_finite() && phi != 0.0).then_some((tw, ta, f, phi))
            });
            let slope = match &turn {
                Some((_, _, t, theta)) => {
                    let cut = theta - theta.clamp(-hinge::MAX_TURN, hinge::MAX_TURN);
                    slope - cut * grad.iter().zip(t).map(|(g, t)| g * t).sum::<f64>()
                }
                None => slope,
            };
            // the step's straight part, the nodes it moves most relaxed on their own after a cut
            let straight: Option<Vec<f64>> = s.elimination.then(|| match &turn {
                Some((_, _, t, theta)) => dx.iter().zip(t).map(|(d, t)| d - theta * t).collect(),
                None => dx.clone(),
            });
            for attempt in 0..=s.line_search {
                let mut un: Vec<f64> = match &turn {
                    Some((_, _, t, theta)) => {
                        u.iter().zip(&dx).zip(t).map(|((u, d), t)| u + alpha * (d - theta * t)).collect()
                    }
                    None => u.iter().zip(&dx).map(|(a, b)| a + alpha * b).collect(),
                };
                if let Some((tw, ta, f, phi)) = &twisting {
                    un.iter_mut().zip(f).for_each(|(u, f)| *u -= alpha * phi * f);
                    tw.turn(ta, alpha * phi, &mut un, &self.free);
                }
                if let Some((h, a, _, theta)) = &turn {
                    h.turn(a, alpha * theta.clamp(-hinge::MAX_TURN, hinge::MAX_TURN), &mut un, &self.free);
                }
                let xn = self.positions(&x, &un);
                let t1 = Instant::now();
                // the trial point's energy and residual only: the tangent is assembled once the
                // step is accepted (rejected steps are common while the sheet wrinkles)
                let (en, gn, _, fn_) = self.evaluate(&xn, p, false);
                report.trial_seconds += t1.elapsed().as_secs_f64();
                report.trial_points += 1;
                let resn = gn.iter().map(|g| g * g).sum::<f64>().sqrt();
                let ok = en.is_finite()
                    && resn.is_finite()
                    && if attempt == 0 {
                        en < energy - 1e-15 * scale || (en <= energy + 1e-12 * scale && resn < res)
                    } else {
                        en <= energy + 1e-4 * alpha * slope.min(0.0) && en < energy - 1e-15 * scale
                    };
                if ok {
                    accepted = Some((un, xn, en, gn, fn_, resn));
                    break;
                }
                // the full step raised the energy: relax the nodes it moves most at the trial
                // point before cutting it ([`super::eliminate`])
                if let Some(dxs) = straight.as_ref().filter(|_| attempt == 0 && en.is_finite()) {
                    let marked = self.largest_moves(dxs, ELIMINATE_SHARE, ELIMINATE_NODES, ELIMINATE_RINGS);
                    if let Some(xl) = self.eliminate(&xn, p, &marked, 1e-2 * res, s, report) {
                        let (el, gl, _, fl) = self.evaluate(&xl, p, false);
                        report.trial_points += 1;
                        let resl = gl.iter().map(|g| g * g).sum::<f64>().sqrt();
                        if el.is_finite() && resl.is_finite() && el < energy - 1e-15 * scale {
                            accepted = Some((self.unknowns(&xl), xl, el, gl, fl, resl));
                            break;
                        }
                    }
                }
                if attempt == s.line_search || !en.is_finite() || slope >= 0.0 {
                    break;
                }
                // minimiser of the quadratic through E(0), E'(0) and E(alpha), kept in [0.1, 0.5] alpha
                let c = (en - energy - alpha * slope) / (alpha * alpha);
                let next = if c > 0.0 { -slope / (2.0 * c) } else { 0.5 * alpha };
                alpha = next.clamp(0.1 * alpha, 0.5 * alpha);
            }
            if let Some((un, xn, en, gn, fn_, resn)) = accepted {
                if let Some((_, _, _, theta)) = &turn {
                    report.hinge_steps += 1;
                    report.hinge_turn_deg += (alpha * theta.abs().min(hinge::MAX_TURN)).to_degrees();
                }
                u = un;
                x = xn;
                energy = en;
                grad = gn;
                fref = fn_;
                stale = true;
                if hold > 0 {
                    hold -= 1;
                } else if alpha == 1.0 {
                    mu = (mu / 3.0).max(1e-12);
                } else {
                    report.backtracks += 1;
                }
                if energy_norm < 1e-20 * scale.max(1.0) && resn <= 1e3 * s.tol * fref.max(1e-12) {
                    return (x, step_report(p, true, it, rejected, resn, fref, mu));
                }
            } else {
                mu = (mu * 4.0).max(1e-8);
                rejected += 1;
                if mu > 1e12 {
                    break;
                }
            }
        }
        (x, step_report(p, false, it, rejected, last_res, fref, mu))
    }

    /// Inflates from the reference state through every pressure in `targets_kpa` (ascending),
    /// returning the equilibrium at each.
    // the report comes back with the error as with the result (a solver returns its report):
    // it is a few hundred bytes once per solve
    #[allow(clippy::result_large_err)]
    pub fn solve(
        &mut self,
        targets_kpa: &[f64],
        s: &SolverSettings,
        start: &[[f64; 3]],
        progress: &dyn Progress,
    ) -> Result<(Vec<Equilibrium>, SolveReport), (SolveError, SolveReport)> {
        self.solve_from(targets_kpa, None, s, start, progress)
    }

    /// As [`Model::solve`], with a guess of the equilibrium at each target pressure (`guesses[i]`
    /// for the i-th smallest target; a coarser mesh's solution carried over by
    /// [`prolong::prolong`]): each target is first tried by Newton straight from its guess (for
    /// at most [`SolverSettings::guess_iterations`]), and only where that fails reached by load
    /// stepping from the last state of the load path.
    ///
    /// With [`SolverSettings::path_residual`] above the model's residual (a relaxed membrane
    /// only), the load path is followed with that share of the full membrane energy kept in
    /// compression, and each target's state is then relaxed to the model at the fixed target
    /// pressure, the residual lowered tenfold per Newton solve: only the reported states are the
    /// model's equilibria, the path between them is a stiffer membrane's.
    #[allow(clippy::result_large_err)]
    pub fn solve_from(
        &mut self,
        targets_kpa: &[f64],
        guesses: Option<&[Vec<[f64; 3]>]>,
        s: &SolverSettings,
        start: &[[f64; 3]],
        progress: &dyn Progress,
    ) -> Result<(Vec<Equilibrium>, SolveReport), (SolveError, SolveReport)> {
        let t0 = Instant::now();
        let mut report = SolveReport { dofs: self.nfree, ..Default::default() };
        let mut targets: Vec<f64> = targets_kpa.to_vec();
        targets.sort_by(f64::total_cmp);
        let pmax = targets.last().copied().unwrap_or(0.0);
        let model_residual = self.residual;
        let path_residual = if self.relax { s.path_residual.max(model_residual) } else { model_residual };
        let mut path =
            Path { x: start.to_vec(), p: 0.0, prev: None, dp: s.initial_step_kpa.min(pmax.max(1e-9)), mu: 1e-6 };
        let mut out = Vec::new();
        progress.begin("inflation", (pmax * 1000.0) as u64);
        let fail = |e: SolveError, mut report: SolveReport, progress: &dyn Progress| {
            progress.finish();
            report.total_seconds = t0.elapsed().as_secs_f64();
            Err((e, report))
        };
        for (ti, &target) in targets.iter().enumerate() {
            if let Some(g) = guesses.and_then(|g| g.get(ti)).filter(|g| g.len() == start.len()) {
                self.residual = model_residual;
                // supported dofs stay where the start holds them
                let guess = self.positions(start, &self.unknowns(g));
                let settings = SolverSettings { max_iterations: s.guess_iterations.min(s.max_iterations), ..*s };
                let guess_residual = if self.relax { s.guess_residual.max(model_residual) } else { model_residual };
                self.residual = guess_residual;
                let (mut res, step) = self.newton(&guess, target * 1e-3, 1e-6, &settings, &mut report);
                let iters = step.iterations;
                report.steps.push(step);
                if guess_residual > model_residual {
                    res = res.and_then(|x| {
                        self.relax_to(&x, target, guess_residual, model_residual, &settings, &mut report).ok()
                    });
                    self.residual = model_residual;
                }
                if let Some(x) = res {
                    progress.set(
                        (target * 1000.0) as u64,
                        &format!("{target:.2} kPa from the coarser mesh, {iters} iterations"),
                    );
                    out.push(Equilibrium { p_kpa: target, volume: self.volume(&x), x });
                    continue;
                }
                report.cutbacks += 1;
                progress.set(
                    (path.p * 1000.0) as u64,
                    &format!("{target:.2} kPa not reached from the coarser mesh in {iters} iterations: load stepping"),
                );
            }
            self.residual = path_residual;
            if let Err(e) = self.advance(&mut path, target, s, &mut report, progress) {
                self.residual = model_residual;
                return fail(e, report, progress);
            }
            let mut x = path.x.clone();
            if path_residual > model_residual {
                match self.relax_to(&x, target, path_residual, model_residual, s, &mut report) {
                    Ok(xr) => x = xr,
                    Err(e) => {
                        self.residual = model_residual;
                        return fail(e, report, progress);
                    }
                }
            }
            self.residual = model_residual;
            out.push(Equilibrium { p_kpa: target, volume: self.volume(&x), x });
        }
        self.residual = model_residual;
        progress.finish();
        report.total_seconds = t0.elapsed().as_secs_f64();
        Ok((out, report))
    }

    /// Load stepping along `path` up to `target` kPa (adaptive increments: grown after an easy
    /// step, halved after a failed one, an error below the minimum).
    fn advance(
        &mut self,
        path: &mut Path,
        target: f64,
        s: &SolverSettings,
        report: &mut SolveReport,
        progress: &dyn Progress,
    ) -> Result<(), SolveError> {
        if s.direct {
            path.dp = target - path.p;
        }
        while path.p < target - 1e-12 {
            let next = (path.p + path.dp).min(target);
            // secant predictor from the last two states of the path
            let guess: Vec<[f64; 3]> = match &path.prev {
                Some((xp, pp)) if path.p > *pp => {
                    let f = (next - path.p) / (path.p - pp);
                    path.x
                        .iter()
                        .zip(xp)
                        .map(|(a, b)| [a[0] + f * (a[0] - b[0]), a[1] + f * (a[1] - b[1]), a[2] + f * (a[2] - b[2])])
                        .collect()
                }
                _ => path.x.clone(),
            };
            // a state between targets is only the next one's start: converged to `path_tol`
            // where that is set looser than `tol` (by default it is not: a loosely converged
            // path can reach another equilibrium, BENCHMARKS.md)
            let loose = SolverSettings { tol: s.tol.max(s.path_tol), ..*s };
            let st = if next < target { &loose } else { s };
            let (mut res, mut step) = self.newton(&guess, next * 1e-3, path.mu, st, report);
            if res.is_none() && path.prev.is_some() {
                // the extrapolation can overshoot a change of shape: retry from the last state
                report.steps.push(step.clone());
                (res, step) = self.newton(&path.x, next * 1e-3, path.mu, st, report);
            }
            // start the next increment at the damping that last worked
            path.mu = (3.0 * step.final_mu).clamp(1e-10, 1e-2);
            let iters = step.iterations;
            report.steps.push(step.clone());
            match res {
                Some(xn) => {
                    let last = std::mem::replace(&mut path.x, xn);
                    // the flat start is no equilibrium: no secant through it for direct steps
                    path.prev = (!s.direct || path.p > 0.0).then_some((last, path.p));
                    path.p = next;
                    progress.set(
                        (path.p * 1000.0) as u64,
                        &format!("{:.2} kPa, {iters} iterations ({} rejected)", path.p, step.rejected_steps),
                    );
                    if iters - step.rejected_steps <= s.easy_iterations {
                        path.dp *= 1.5;
                    }
                    if !s.direct {
                        path.dp = path.dp.min(s.max_step_kpa);
                    }
                }
                None if path.dp < s.snap_below_kpa => {
                    // a limit point: no equilibrium near the last one at `next`; the pillow
                    // jumps, and Newton's descent from the last state finds where to
                    let snap = SolverSettings { max_iterations: s.snap_iterations.max(s.max_iterations), ..*st };
                    let (res, step) = self.newton(&path.x, next * 1e-3, path.mu, &snap, report);
                    report.steps.push(step.clone());
                    let Some(xn) = res else {
                        let why = format!(
                            "the load path reached a limit point (a snap-through) and Newton's descent did not settle in {} iterations",
                            snap.max_iterations
                        );
                        return Err(no_convergence(self, next, path.dp, report, &step, why));
                    };
                    report.snaps.push(next);
                    path.prev = None;
                    path.x = xn;
                    path.p = next;
                    path.dp = s.initial_step_kpa.min(s.max_step_kpa) * 0.5;
                    progress.set(
                        (path.p * 1000.0) as u64,
                        &format!("{next:.3} kPa: snapped through a limit point ({} iterations)", step.iterations),
                    );
                }
                None => {
                    report.cutbacks += 1;
                    path.dp *= 0.5;
                    progress.set(
                        (path.p * 1000.0) as u64,
                        &format!(
                            "{next:.3} kPa not reached in {} iterations ({} rejected, residual {:.2e} of {:.2e}): step cut to {:.3} kPa",
                            step.iterations, step.rejected_steps, step.residual, step.reference, path.dp
                        ),
                    );
                    if path.dp < s.min_step_kpa {
                        let why = if step.final_mu > 1e11 {
                            "no damped step lowered the energy (the tangent is strongly indefinite: wrinkling or a snap-through)".to_string()
                        } else {
                            format!("Newton did not reach the tolerance in {} iterations", s.max_iterations)
                        };
                        return Err(no_convergence(self, next, path.dp, report, &step, why));
                    }
                }
            }
        }
        Ok(())
    }

    /// The equilibrium at `p_kpa` of the model's membrane residual `to`, from the equilibrium `x`
    /// of residual `from`: Newton solves at the fixed pressure with the residual lowered tenfold
    /// each time (by its square root after a failure, at most four times).
    fn relax_to(
        &mut self,
        x: &[[f64; 3]],
        p_kpa: f64,
        from: f64,
        to: f64,
        s: &SolverSettings,
        report: &mut SolveReport,
    ) -> Result<Vec<[f64; 3]>, SolveError> {
        let mut x = x.to_vec();
        let mut r = from;
        let mut factor: f64 = 10.0;
        let mut failures = 0;
        while r > to * (1.0 + 1e-12) {
            let next = (r / factor).max(to);
            self.residual = next;
            let (res, step) = self.newton(&x, p_kpa * 1e-3, 1e-6, s, report);
            report.steps.push(step.clone());
            match res {
                Some(xn) => {
                    x = xn;
                    r = next;
                }
                None => {
                    failures += 1;
                    factor = factor.sqrt();
                    if failures > 4 {
                        let why = format!(
                            "relaxing the compression-stiffened path's state to the tension-field membrane failed at a residual share of {next:.1e}"
                        );
                        return Err(no_convergence(self, p_kpa, 0.0, report, &step, why));
                    }
                }
            }
        }
        Ok(x)
    }
}
