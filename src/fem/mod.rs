//! The inflation simulator: a geometrically nonlinear thin-shell model of the pillow, solved by
//! Newton's method with load stepping.
//!
//! # Model
//!
//! Equilibrium is a stationary point of the total potential `Pi(x) = U_m(x) + U_b(x) - p V(x)`:
//!
//! * **membrane** `U_m`: linear triangles, Total Lagrangian, Green-Lagrange strain from the
//!   deformation gradient of the flat reference, St. Venant-Kirchhoff with each triangle's
//!   plane-stress stiffness `Q` ([`crate::material`]) and thickness; optionally (the shell
//!   model's default) the fibre part of each anisotropic law averaged at the nodes instead, so
//!   that stiff fibres crossing the mesh lines do not lock the triangles ([`fibre`]);
//! * **bending** `U_b`: Kirchhoff-Love bending of each face, `1/2 A_T kappa^T D_T kappa` per
//!   triangle with the curvature of its quadratic patch and the triangle's 3 x 3 bending stiffness
//!   `D_T` (N mm; [`bending`] explains the element and the hinged seam). `D_T` comes with the
//!   section: `t^3/12 Q` for a plate of the material (the shell model), or a fabric's measured
//!   rigidity ([`pillow`]);
//! * **pressure** `-p V`: `V = 1/6 sum x1 . (x2 x x3)` over the outward triangles of the closed
//!   surface is the enclosed volume, so the follower load `p/6 (x2 - x1) x (x3 - x1)` per node is
//!   conservative and the tangent is symmetric.
//!
//! # Solver
//!
//! Direct steps in pressure: each target pressure is tried in one increment from the last
//! equilibrium (the first from the flat sheet with a slight outward bump), and an increment is
//! halved only where Newton does not converge (then grown again after an easy step; give up
//! below a minimum with a report of why). The damped Newton below is a descent method, so a
//! whole-target increment is a minimisation of the potential at that pressure from the last
//! state; small fixed increments through the slack sheet's inflation and the wrinkle patterns
//! that form on the way cost four to twelve times the Newton iterations and reach the same
//! equilibria on the continuous benchmark cases (BENCHMARKS.md), and stay selectable
//! ([`SolverSettings::stepped`]). The secant predictor is used between equilibria only, never
//! through the bumped start. Each increment is solved by full
//! Newton with Levenberg-Marquardt damping, `(K + mu D) dx = -R` with D the larger of `|K|`'s
//! diagonal and the pressure's load stiffness scale at each dof (`p` times a sixth of the
//! perimeters of the node's pressurised triangles: the volume's Hessian has no diagonal, so a
//! slack sheet's negative curvature under pressure is out of reach of K's diagonal), accepting
//! a step only if `Pi` decreases (or, at round-off level, the residual does): the tangent of a flat or wrinkling
//! sheet is singular or indefinite, and plain Newton stalls there. Cholesky of the damped tangent
//! fails unless it is positive definite, which makes every accepted direction a descent
//! direction; a failed factorisation raises `mu` fourfold, and the damping that cured it is kept
//! for [`SolverSettings::damping_hold`] accepted steps before it is lowered again (lowered at
//! once, it fails again about every other step on a wrinkling sheet). A direction whose full step
//! raises `Pi` is first searched backwards (the minimiser of the quadratic through `Pi(0)`,
//! `Pi'(0)` and the trial, at most [`SolverSettings::line_search`] times): energy evaluations
//! cost a fraction of the refactorisation a raised damping needs. `mu / 3` after a full step.
//! On a pillow clamped across its start, the part of each step that turns the pillow about the
//! clamp's edge is taken as the exact rotation (at most [`hinge::MAX_TURN`] per step) and the rest
//! as a straight move ([`hinge`]): only the faces' bending resists that turn, and straight steps
//! along it stretch the sheet, so they were cut to a tenth by the line search and crept about the
//! hinge for thousands of iterations on textured pillows. With `SolverSettings::twist` (the
//! scene's `solver = "twist"`, on textured pillows) the part left after that turn which twists
//! the pillow progressively beyond the clamp is taken as exact rotations too ([`hinge::Twist`]).
//! On textured pillows a full step that raises `Pi` is not cut back at once: the nodes it moves
//! most (at most a tenth of them, with two rings of neighbours) are first relaxed on their own at
//! the trial point, the rest held, by the same Newton on the sub-model of the elements around
//! them ([`eliminate`]: nonlinear elimination). A thin soft flap turning through a large angle
//! (the welded band outside a seam, a bare valve zone) is where Newton's quadratic model fails,
//! and the local solve follows its turn that the straight global step cannot; the relaxed point
//! is taken when its potential is below the last iterate's.
//! The sparse pattern is fixed, built once from the nodes' couplings (every two nodes that share
//! a triangle, a bending stencil or a nodal fibre couple all their free dofs; `pattern`), with
//! the place of every entry the assembly adds, so the assembly scatters into the matrix directly.
//! The tangent is symmetric and its Cholesky factorisation reads one side, so only the lower side
//! and the diagonal are stored and assembled: half of every element's block is computed (a
//! bending stencil's rows run in the order of its nodes' dofs, so each row's lower part is a
//! prefix), the factor is the same bit for bit, and the rare LU solve of an indefinite adjoint
//! mirrors it. faer's symbolic factorisation is computed once, in whichever of the approximate
//! minimum degree order and the band along the strip gives the smaller factor (`ordering`:
//! the band on the structured meshes, minimum degree on the refined textured ones), and every
//! iteration reuses it with the factor's storage and workspace (allocating them afresh cost a
//! sixth of a large solve's time). Converged when `|R| <= tol |f_p|` (f_p the pressure forces) or the
//! energy norm `|R . dx|` is at round-off. Every evaluation is checked for non-finite values; a
//! NaN is a failed step, never a result.
//!
//! [`Model::solve_from`] starts each pressure from a guess instead, a coarser mesh's solution
//! carried over by [`prolong`] (`fspa verify`'s nested meshes), and load-steps only where Newton
//! does not converge from there. [`levels::solve_coarse_first`] builds those guesses itself: the
//! same pillow on meshes three times as coarse, nested, solved first (the default for continuous
//! designs, `[simulation] start`).

mod assemble;
pub mod bending;
mod eliminate;
pub mod fibre;
mod hinge;
pub mod levels;
pub mod limits;
pub mod measures;
mod ordering;
pub mod pillow;
pub mod prolong;
mod report;
mod solver;
pub mod tension;

pub use report::{SolveReport, SolverSettings, StepReport};

use faer::sparse::SymbolicSparseColMat;
use faer::sparse::linalg::solvers::SymbolicLu;

use crate::material::Q3;
use crate::mesh::Mesh;

/// The solver could not reach equilibrium.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    #[error(
        "the inflation did not converge at {p_kpa:.3} kPa: the pressure step was cut back to {step_kpa:.2e} kPa \
         (the minimum) after {iterations} Newton iterations; last residual {residual:.3e} of {reference:.3e}; {why}. \
         Fix: refine the mesh, lower the pressure, or reduce the stiffness contrast"
    )]
    NoConvergence { p_kpa: f64, step_kpa: f64, iterations: usize, residual: f64, reference: f64, why: String },
    #[error("the linear solver failed: {0}")]
    Linear(String),
    #[error("the shell model cannot be built: {0}")]
    Model(String),
}

/// Per-triangle material: plane-stress stiffness (MPa), thickness (mm) and bending stiffness
/// (N mm, the plate's `D` matrix in the Voigt order of the curvature `(k11, k22, 2 k12)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    pub q: Q3,
    pub thickness: f64,
    pub d: Q3,
}

impl Section {
    /// A plate of the material: `D = t^3 / 12 Q`.
    pub fn plate(q: Q3, thickness: f64) -> Section {
        Section { q, thickness, d: plate_bending(&q, thickness) }
    }
}

/// The bending stiffness of a plate of plane-stress stiffness `q` and thickness `t`: `t^3/12 Q`.
pub fn plate_bending(q: &Q3, t: f64) -> Q3 {
    q.map(|r| r.map(|v| v * t.powi(3) / 12.0))
}

/// A converged state.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    pub p_kpa: f64,
    pub x: Vec<[f64; 3]>,
    pub volume: f64,
}

/// Precomputed reference data of one triangle.
#[derive(Debug, Clone, Copy)]
struct TriRef {
    n: [usize; 3],
    area: f64,
    /// Gradients of the linear shape functions in the reference plane.
    g: [[f64; 2]; 3],
    section: Section,
    /// The law the triangle's own membrane energy uses: the section's, or its rest after the
    /// fibre part went to the nodes ([`fibre`]).
    qm: Q3,
    /// The fibre part averaged at the nodes.
    fib: Option<fibre::Fibre>,
    /// Part of the closed surface the pressure acts on (not a welded seal band).
    pressurised: bool,
}

impl TriRef {
    /// The columns `sum_a v_a g_a1` and `sum_a v_a g_a2` of a nodal vector field's gradient in
    /// the reference plane (`value(node, component)`): the deformation gradient for positions.
    fn columns(&self, value: impl Fn(usize, usize) -> f64) -> ([f64; 3], [f64; 3]) {
        let (mut c1, mut c2) = ([0.0; 3], [0.0; 3]);
        for a in 0..3 {
            for i in 0..3 {
                let v = value(self.n[a], i);
                c1[i] += v * self.g[a][0];
                c2[i] += v * self.g[a][1];
            }
        }
        (c1, c2)
    }
}

/// Green-Lagrange membrane strain `[e11, e22, 2 e12]` from the deformation gradient's columns.
fn green(f1: [f64; 3], f2: [f64; 3]) -> [f64; 3] {
    [0.5 * (dot(f1, f1) - 1.0), 0.5 * (dot(f2, f2) - 1.0), dot(f1, f2)]
}

/// What a [`Model`] is built from (its elements, supports and the clamp's hinge).
struct Parts {
    mesh: Mesh,
    tris: Vec<TriRef>,
    patches: Vec<bending::Patch>,
    bend: Vec<(Q3, Q3)>,
    fibres: Vec<fibre::NodeFibre>,
    nodal_fibres: bool,
    free: Vec<Option<usize>>,
    nfree: usize,
    hinge: Option<hinge::Hinge>,
    reach: Vec<f64>,
}

/// The discretised model: mesh, sections, constraints.
pub struct Model {
    pub mesh: Mesh,
    tris: Vec<TriRef>,
    /// Bending stencils ([`bending::Patch`]) and, per stencil, its triangle's stiffness with the
    /// hinge modes condensed out and the map that takes sensitivities back through that.
    patches: Vec<bending::Patch>,
    bend: Vec<(Q3, Q3)>,
    /// The fibres' stretch averaged at the nodes ([`fibre`]); empty with per-triangle fibres.
    fibres: Vec<fibre::NodeFibre>,
    nodal_fibres: bool,
    /// Free index of each dof (3 per node), or None when fixed.
    free: Vec<Option<usize>>,
    nfree: usize,
    /// Fixed positions (for fixed dofs the reference, possibly displaced).
    /// The tangent's sparsity (CSC, its lower side and the diagonal), built once.
    symbolic: SymbolicSparseColMat<usize>,
    /// Per assembled entry (triangle blocks, then bending stencils, in `pattern` order) its
    /// position among the CSC values: assembly scatters into the matrix directly.
    slot: Vec<u32>,
    /// The CSC position of each diagonal entry (for the damping).
    diag_slot: Vec<usize>,
    symbolic_lu: Option<SymbolicLu<usize>>,
    /// The damped tangent's Cholesky factor, its analysis and storage reused by every iteration.
    llt: Option<solver::Factor>,
    /// Keep the factor's storage from one factorisation to the next (the default; off: a fresh
    /// factor per iteration, the previous behaviour, kept for comparison).
    reuse_factor: bool,
    /// Tension-field (relaxed) membrane: compression wrinkles instead of buckling.
    relax: bool,
    /// Share of the full membrane energy a relaxed membrane keeps in compression: the model's
    /// [`tension::RESIDUAL`], raised only along a compression-stiffened load path.
    residual: f64,
    /// The clamp's hinge, where the supports make one ([`hinge`]).
    hinge: Option<hinge::Hinge>,
    /// The pillow's progressive twist beyond the hinge ([`hinge::Twist`]).
    twist: Option<hinge::Twist>,
    /// Per free dof, a sixth of the reference perimeters of the pressurised triangles around its
    /// node (mm): times the pressure, the scale of the pressure's load stiffness at that dof, the
    /// damping's floor there ([`Model::damped_solve`]).
    reach: Vec<f64>,
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Splits every triangle's law into its fibre part and the rest ([`fibre::split`]) and returns
/// the node averages of the fibre parts.
fn node_fibres(mesh: &Mesh, tris: &mut [TriRef]) -> Vec<fibre::NodeFibre> {
    let mut parts = Vec::with_capacity(tris.len());
    for t in tris.iter_mut() {
        match fibre::split(&t.section.q) {
            Some((f, rest)) => {
                t.qm = rest;
                t.fib = Some(f);
            }
            None => {
                t.qm = t.section.q;
                t.fib = None;
            }
        }
        parts.push(t.fib);
    }
    let at: Vec<f64> = tris.iter().map(|t| t.area * t.section.thickness).collect();
    let group = |t: usize| mesh.tris[t].bending_group();
    fibre::averages(mesh, &parts, &at, group)
}

/// Whether the tangent's entry in row `r` and column `c` (free indices) is assembled: the lower
/// side and the diagonal of the symmetric tangent, all that its Cholesky factorisation reads.
/// Half the entries of each element's block are computed and added (BENCHMARKS.md, "The
/// tangent's lower side").
#[inline]
pub(super) fn is_lower(r: usize, c: usize) -> bool {
    r >= c
}

/// The tangent's sparsity and where each assembled entry goes in it. Every two nodes that share
/// a triangle, a bending stencil or a nodal fibre couple all their free dofs, so the pattern is
/// built from the nodes' couplings (each node's sorted neighbours, and per neighbour the count of
/// free dofs before it) and the CSC position of an entry is found once per pair of nodes, not
/// once per entry: no list of all assembled entries is sorted, which on verify's finest textured
/// meshes (some 50 million entries) cost seconds and most of the solve's peak memory.
///
/// Returns the CSC pattern (the lower side with the diagonal, rows sorted), the position of
/// every assembled entry in the assembly's order (triangles, then bending stencils, then fibres;
/// per element the rows and columns of its free dofs, node by node, of each pair of dofs the one
/// whose row lies on or below the diagonal: [`is_lower`]) and the position of every diagonal
/// entry.
fn pattern(
    mesh: &Mesh,
    patches: &[bending::Patch],
    fibres: &[fibre::NodeFibre],
    free: &[Option<usize>],
    k: usize,
) -> Result<(SymbolicSparseColMat<usize>, Vec<u32>, Vec<usize>), SolveError> {
    // (a stencil's nodes in its assembly order, [`bending::Patch::order`])
    let sorted: Vec<Vec<usize>> = patches.iter().map(|p| p.order.iter().map(|&q| p.nodes[q]).collect()).collect();
    let elements = || {
        mesh.tris
            .iter()
            .map(|t| &t.n[..])
            .chain(sorted.iter().map(|n| &n[..]))
            .chain(fibres.iter().map(|f| &f.nodes[..]))
    };
    let nodes = mesh.nodes.len();
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); nodes];
    for (a, list) in adj.iter_mut().enumerate() {
        list.push(a as u32);
    }
    for e in elements() {
        for &a in e {
            adj[a].extend(e.iter().map(|&b| b as u32));
        }
    }
    let nfree = |n: usize| (0..3).filter(|&i| free[3 * n + i].is_some()).count();
    // per node, its neighbours' running count of free dofs (the offset of each in a column)
    let mut before: Vec<Vec<u32>> = Vec::with_capacity(nodes);
    for list in adj.iter_mut() {
        list.sort_unstable();
        list.dedup();
        let mut acc = 0u32;
        before.push(
            list.iter()
                .map(|&b| {
                    let o = acc;
                    acc += nfree(b as usize) as u32;
                    o
                })
                .collect(),
        );
    }
    // columns in free-dof order: the dofs' free indices rise with (node, component). The
    // tangent is symmetric and the factorisation reads its lower side only, so a column holds
    // the rows from its own dof down: `skip[c]`, the rows of column c's full list above it
    let mut col_ptr = Vec::with_capacity(k + 1);
    col_ptr.push(0usize);
    let mut row_idx = Vec::new();
    let mut skip = Vec::with_capacity(k);
    for (d, f) in free.iter().enumerate() {
        let Some(c) = *f else { continue };
        let b = d / 3;
        let mut above = 0u32;
        for &a in &adj[b] {
            for r in (0..3).filter_map(|i| free[3 * a as usize + i]) {
                if is_lower(r, c) {
                    row_idx.push(r);
                } else {
                    above += 1;
                }
            }
        }
        skip.push(above);
        col_ptr.push(row_idx.len());
    }
    if row_idx.len() > u32::MAX as usize {
        return Err(SolveError::Linear(format!("the tangent has {} entries, more than 2^32", row_idx.len())));
    }
    let symbolic = SymbolicSparseColMat::new_checked(k, k, col_ptr, None, row_idx);
    let (cp, ri) = (symbolic.col_ptr(), symbolic.row_idx());
    // the position of row dof (a, i) in the column of free dof c (at node b)
    let rank = |a: usize, i: usize| (0..i).filter(|&q| free[3 * a + q].is_some()).count();
    let mut slot = Vec::new();
    for e in elements() {
        for &a in e {
            for i in 0..3 {
                if free[3 * a + i].is_none() {
                    continue;
                }
                let ra = rank(a, i) as u32;
                for &b in e {
                    // a is b's neighbour by construction
                    let q = adj[b].binary_search(&(a as u32)).map_err(|_| {
                        SolveError::Linear(format!("nodes {a} and {b} share an element but not the pattern"))
                    })?;
                    let off = before[b][q] + ra;
                    for j in 0..3 {
                        if let Some(c) = free[3 * b + j] {
                            // the upper side's entries are not assembled
                            if off >= skip[c] {
                                slot.push((cp[c] as u32) + off - skip[c]);
                            }
                        }
                    }
                }
            }
        }
    }
    let diag_slot = (0..k)
        .map(|c| {
            // (the first entry of its column)
            let (lo, hi) = (cp[c], cp[c + 1]);
            ri[lo..hi]
                .binary_search(&c)
                .map(|q| lo + q)
                .map_err(|_| SolveError::Linear(format!("no diagonal entry at dof {c}")))
        })
        .collect::<Result<Vec<usize>, SolveError>>()?;
    Ok((symbolic, slot, diag_slot))
}

impl Model {
    /// Builds the model. `sections[t]` is triangle t's material; `fixed[node]` marks nodes held at
    /// their reference position (all three components); `fixed_dofs` adds single components.
    pub fn new(
        mesh: Mesh,
        sections: &[Section],
        fixed_nodes: &[usize],
        fixed_dofs: &[(usize, usize)],
        bending: bool,
    ) -> Result<Model, SolveError> {
        Model::with_membrane(mesh, sections, fixed_nodes, fixed_dofs, bending, false)
    }

    /// As [`Model::new`], with the fibre part of every anisotropic law averaged at the nodes
    /// when `nodal_fibres` ([`fibre`]).
    pub fn with_membrane(
        mesh: Mesh,
        sections: &[Section],
        fixed_nodes: &[usize],
        fixed_dofs: &[(usize, usize)],
        bending: bool,
        nodal_fibres: bool,
    ) -> Result<Model, SolveError> {
        let mut tris = Vec::with_capacity(mesh.tris.len());
        for (t, s) in mesh.tris.iter().zip(sections) {
            let [a, b, c] = t.n.map(|k| mesh.nodes[k]);
            // reference plane coordinates: the sheet's (x, y)
            let (e1, e2) = ([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]);
            let det = e1[0] * e2[1] - e1[1] * e2[0];
            // Dm^-1 rows give the gradients of N2, N3
            let inv = [[e2[1] / det, -e2[0] / det], [-e1[1] / det, e1[0] / det]];
            let g2 = inv[0];
            let g3 = inv[1];
            let g1 = [-g2[0] - g3[0], -g2[1] - g3[1]];
            tris.push(TriRef {
                n: t.n,
                area: 0.5 * det.abs(),
                g: [g1, g2, g3],
                section: *s,
                qm: s.q,
                fib: None,
                pressurised: t.zone != crate::mesh::Zone::Seal,
            });
        }
        // bending stencils: every triangle's quadratic patch
        let patches = if bending { bending::patches(&mesh).map_err(SolveError::Linear)? } else { Vec::new() };
        let bend = patches.iter().map(|p| bending::condensed(&tris[p.tri].section.d, &p.free)).collect();
        let mut free = vec![Some(0usize); 3 * mesh.nodes.len()];
        for &n in fixed_nodes {
            for i in 0..3 {
                free[3 * n + i] = None;
            }
        }
        for &(n, i) in fixed_dofs {
            free[3 * n + i] = None;
        }
        let mut k = 0;
        for f in free.iter_mut() {
            if f.is_some() {
                *f = Some(k);
                k += 1;
            }
        }
        let fibres = if nodal_fibres { node_fibres(&mesh, &mut tris) } else { Vec::new() };
        let corners: Vec<[usize; 3]> = mesh.tris.iter().map(|t| t.n).collect();
        let hinge = hinge::Hinge::detect(&corners, &mesh.nodes, &free);
        let mut reach = vec![0.0; k];
        for t in tris.iter().filter(|t| t.pressurised) {
            let [a, b, c] = t.n.map(|n| mesh.nodes[n]);
            let len = |p: [f64; 3], q: [f64; 3]| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            let per = len(a, b) + len(b, c) + len(c, a);
            for &n in &t.n {
                for i in 0..3 {
                    if let Some(d) = free[3 * n + i] {
                        reach[d] += per / 6.0;
                    }
                }
            }
        }
        Model::from_parts(Parts { mesh, tris, patches, bend, fibres, nodal_fibres, free, nfree: k, hinge, reach })
    }

    /// The model of its elements and supports: the tangent's pattern built, no factor yet, the
    /// tension-field membrane.
    fn from_parts(p: Parts) -> Result<Model, SolveError> {
        let (symbolic, slot, diag_slot) = pattern(&p.mesh, &p.patches, &p.fibres, &p.free, p.nfree)?;
        let twist = p.hinge.as_ref().and_then(|h| hinge::Twist::of(h, &p.mesh.nodes));
        Ok(Model {
            mesh: p.mesh,
            tris: p.tris,
            patches: p.patches,
            bend: p.bend,
            fibres: p.fibres,
            nodal_fibres: p.nodal_fibres,
            free: p.free,
            nfree: p.nfree,
            symbolic,
            slot,
            diag_slot,
            symbolic_lu: None,
            llt: None,
            reuse_factor: true,
            relax: true,
            residual: tension::RESIDUAL,
            twist,
            hinge: p.hinge,
            reach: p.reach,
        })
    }

    pub fn dofs(&self) -> usize {
        self.nfree
    }

    /// The smallest bending rigidity of any triangle (N mm: the smaller diagonal entry of its
    /// `D`), or None where the model has no bending.
    pub fn softest_bending(&self) -> Option<f64> {
        if self.patches.is_empty() {
            return None;
        }
        self.tris.iter().map(|t| t.section.d[0][0].min(t.section.d[1][1])).reduce(f64::min)
    }

    /// Keeps the Cholesky factor's storage between factorisations (true, the default) or
    /// allocates a fresh one for each (the previous behaviour, for the benchmark).
    pub fn set_factor_reuse(&mut self, reuse: bool) {
        self.reuse_factor = reuse;
    }

    /// Replaces every triangle's section (a new design on the same mesh): the sparse pattern and
    /// its symbolic factorisation are kept.
    pub fn set_sections(&mut self, sections: &[Section]) {
        for (t, s) in self.tris.iter_mut().zip(sections) {
            t.section = *s;
            t.qm = s.q;
            t.fib = None;
        }
        if self.nodal_fibres {
            let fresh = node_fibres(&self.mesh, &mut self.tris);
            // the same stencils (every triangle of a surface around a node), new weights
            for (f, n) in self.fibres.iter_mut().zip(fresh) {
                *f = n;
            }
        }
        for (p, b) in self.patches.iter().zip(self.bend.iter_mut()) {
            *b = bending::condensed(&self.tris[p.tri].section.d, &p.free);
        }
    }

    /// Solves `K lambda = rhs` with the (undamped) tangent at `x`: the adjoint system. Cholesky
    /// when K is positive definite (a stable equilibrium), LU otherwise.
    pub fn adjoint(&mut self, x: &[[f64; 3]], p_kpa: f64, rhs: &[f64]) -> Result<Vec<f64>, SolveError> {
        let (_, _, vals, _) = self.evaluate(x, p_kpa * 1e-3, true);
        let neg: Vec<f64> = rhs.iter().map(|v| -v).collect();
        let mut rep = SolveReport::default();
        match self.damped_solve(&vals, &neg, 0.0, 0.0, true, &mut rep) {
            Ok(l) => Ok(l),
            Err(_) => self.damped_solve(&vals, &neg, 0.0, 0.0, false, &mut rep).map_err(SolveError::Linear),
        }
    }

    /// The design sensitivity of `lambda^T R` at state `x`: for each triangle the 3x3 matrices
    /// with `d(lambda^T R)/dQ_ij` (membrane) and `d(lambda^T R)/dD_ij` (bending). `lambda` is
    /// over free dofs.
    #[allow(clippy::type_complexity)]
    pub fn section_sensitivity(&self, x: &[[f64; 3]], lambda: &[f64]) -> (Vec<[[f64; 3]; 3]>, Vec<[[f64; 3]; 3]>) {
        let lam = |node: usize, i: usize| self.free[3 * node + i].map(|k| lambda[k]).unwrap_or(0.0);
        let mut g_mem = Vec::with_capacity(self.tris.len());
        for t in &self.tris {
            let (f1, f2) = t.columns(|k, i| x[k][i]);
            let (d1, d2) = t.columns(lam);
            let e = green(f1, f2);
            let b = [dot(f1, d1), dot(f2, d2), dot(f1, d2) + dot(f2, d1)];
            let q = &t.qm;
            let w = t.area * t.section.thickness;
            let mut g = [[0.0; 3]; 3];
            let mut add = |u: &[f64; 3], v: &[f64; 3], k: f64| {
                for i in 0..3 {
                    for j in 0..3 {
                        g[i][j] += k * 0.5 * (u[i] * v[j] + v[i] * u[j]);
                    }
                }
            };
            if self.relax {
                let (_, sr, tr, _) = tension::relaxed(q, &e);
                let qi =
                    nalgebra::Matrix3::from_fn(|i, j| q[i][j]).try_inverse().unwrap_or_else(nalgebra::Matrix3::zeros);
                let sv = nalgebra::Vector3::new(sr[0], sr[1], sr[2]);
                let tb = nalgebra::Matrix3::from_fn(|i, j| tr[i][j]) * nalgebra::Vector3::new(b[0], b[1], b[2]);
                let (eel, dd) = (qi * sv, qi * tb);
                add(&[dd[0], dd[1], dd[2]], &[eel[0], eel[1], eel[2]], w);
                add(&b, &e, w * self.residual);
            } else {
                add(&b, &e, w);
            }
            g_mem.push(g);
        }
        if !self.fibres.is_empty() {
            self.fibre_sensitivity(x, &lam, &mut g_mem);
        }
        let mut g_bend = vec![[[0.0; 3]; 3]; self.tris.len()];
        for (p, (_, pm)) in self.patches.iter().zip(&self.bend) {
            // lambda^T R_b = A kappa^T D' (J lambda): d/dD' = A sym(kappa (J lambda)^T), then
            // back through the condensation, d/dD = P (d/dD') P^T
            let k = bending::kinematics(p, x, false);
            let mut jl = [0.0; 3];
            for (j, &node) in p.nodes.iter().enumerate() {
                for c in 0..3 {
                    let l = lam(node, c);
                    for (i, v) in jl.iter_mut().enumerate() {
                        *v += k.grad[j][i][c] * l;
                    }
                }
            }
            let gp = nalgebra::Matrix3::from_fn(|a, b| 0.5 * p.area * (k.kappa[a] * jl[b] + k.kappa[b] * jl[a]));
            let pmm = nalgebra::Matrix3::from_fn(|a, b| pm[a][b]);
            let g = pmm * gp * pmm.transpose();
            for a in 0..3 {
                for b in 0..3 {
                    g_bend[p.tri][a][b] += g[(a, b)];
                }
            }
        }
        (g_mem, g_bend)
    }

    /// Adds the node averages' share to the membrane sensitivities `g` (which hold
    /// `d(lambda^T R)/dQ_rest` of every triangle): `d/dk` and `d/dv` of each node's
    /// `f N^2 / (2 K)`, `N = sum_T s_T k_T eps_T`, `K = sum_T s_T k_T`, chained through each
    /// triangle's split ([`fibre::sensitivity`]).
    fn fibre_sensitivity(&self, x: &[[f64; 3]], lam: &dyn Fn(usize, usize) -> f64, g: &mut [[[f64; 3]; 3]]) {
        let mut l_k = vec![0.0; self.tris.len()];
        let mut l_v = vec![[0.0; 3]; self.tris.len()];
        for nf in &self.fibres {
            // per triangle: its share s k, its strain e, the strain's derivative b along lambda
            let mut rows = Vec::with_capacity(nf.tris.len());
            let (mut n, mut m) = (0.0, 0.0);
            for &(ti, _, _) in &nf.tris {
                let t = &self.tris[ti];
                let Some(fib) = t.fib else { continue };
                let (f1, f2) = t.columns(|k, i| x[k][i]);
                let (d1, d2) = t.columns(lam);
                let e = green(f1, f2);
                let b = [dot(f1, d1), dot(f2, d2), dot(f1, d2) + dot(f2, d1)];
                let s = t.area * t.section.thickness / 3.0;
                let (ve, vb) = (dot(fib.v, e), dot(fib.v, b));
                n += s * fib.k * ve;
                m += s * fib.k * vb;
                rows.push((ti, s, fib, e, b, ve, vb));
            }
            let kk = nf.stiff;
            if !(kk > 0.0) {
                continue;
            }
            let f = if self.relax && n < 0.0 { self.residual } else { 1.0 };
            // lambda^T R_n = f N M / K
            for (ti, s, fib, e, b, ve, vb) in rows {
                l_k[ti] += f * (s * ve * m / kk + n * s * vb / kk - n * m * s / (kk * kk));
                for c in 0..3 {
                    l_v[ti][c] += f * s * fib.k * (e[c] * m + n * b[c]) / kk;
                }
            }
        }
        for (t, (gt, (lk, lv))) in self.tris.iter().zip(g.iter_mut().zip(l_k.into_iter().zip(l_v))) {
            if let Some(fib) = &t.fib {
                *gt = fibre::sensitivity(&t.section.q, fib, gt, lk, lv);
            }
        }
    }

    /// Chooses the membrane law: tension-field relaxed (the default) or plain St. Venant-Kirchhoff.
    pub fn set_relaxed(&mut self, relax: bool) {
        self.relax = relax;
    }

    /// Q11 (membrane stiffness along x, MPa) of every triangle.
    pub fn stiffness_x(&self) -> Vec<f64> {
        self.tris.iter().map(|t| t.section.q[0][0]).collect()
    }

    /// Enclosed volume of the surface at positions `x` (mm^3).
    pub fn volume(&self, x: &[[f64; 3]]) -> f64 {
        self.tris.iter().filter(|t| t.pressurised).map(|t| dot(x[t.n[0]], cross(x[t.n[1]], x[t.n[2]])) / 6.0).sum()
    }

    fn positions(&self, base: &[[f64; 3]], u: &[f64]) -> Vec<[f64; 3]> {
        let mut x = base.to_vec();
        for (d, f) in self.free.iter().enumerate() {
            if let Some(k) = f {
                x[d / 3][d % 3] = u[*k];
            }
        }
        x
    }

    fn unknowns(&self, x: &[[f64; 3]]) -> Vec<f64> {
        let mut u = vec![0.0; self.nfree];
        for (d, f) in self.free.iter().enumerate() {
            if let Some(k) = f {
                u[*k] = x[d / 3][d % 3];
            }
        }
        u
    }

    /// Re-solves at pressure `p_kpa` by Newton from a nearby state (a warm start after a small
    /// change of design). Returns the equilibrium (`None` when Newton does not converge from
    /// there); the work (iterations, factorisations, trial points and their times) is added to
    /// `report`.
    pub fn resolve(
        &mut self,
        x0: &[[f64; 3]],
        p_kpa: f64,
        s: &SolverSettings,
        report: &mut SolveReport,
    ) -> Option<Vec<[f64; 3]>> {
        let t0 = std::time::Instant::now();
        let (x, _) = self.newton(x0, p_kpa * 1e-3, 1e-8, s, report);
        report.total_seconds += t0.elapsed().as_secs_f64();
        x
    }

    /// The index among the unknowns of component `comp` of `node` (None when it is supported).
    pub fn free_index(&self, node: usize, comp: usize) -> Option<usize> {
        self.free[3 * node + comp]
    }

    /// The reference positions with each face bumped outward: `z = +- amplitude phi(x, y)` on the
    /// nodes that are free to move in z (a sine bubble over the sheet's bounding box).
    pub fn bumped_start(&self, amplitude: f64, faces_of_nodes: &[i8]) -> Vec<[f64; 3]> {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for n in &self.mesh.nodes {
            x0 = x0.min(n[0]);
            x1 = x1.max(n[0]);
            y0 = y0.min(n[1]);
            y1 = y1.max(n[1]);
        }
        self.mesh
            .nodes
            .iter()
            .enumerate()
            .map(|(k, n)| {
                let phi = (std::f64::consts::PI * (n[0] - x0) / (x1 - x0)).sin()
                    * (std::f64::consts::PI * (n[1] - y0) / (y1 - y0)).sin();
                let z = if self.free[3 * k + 2].is_some() { amplitude * phi * faces_of_nodes[k] as f64 } else { 0.0 };
                [n[0], n[1], n[2] + z]
            })
            .collect()
    }

    /// Energy gradient at `x` (for tests: finite-difference checks).
    pub fn gradient(&self, x: &[[f64; 3]], p_kpa: f64) -> (f64, Vec<f64>) {
        let (e, g, _, _) = self.evaluate(x, p_kpa * 1e-3, false);
        (e, g)
    }

    /// Dense tangent at `x` (for tests).
    pub fn dense_tangent(&self, x: &[[f64; 3]], p_kpa: f64) -> Vec<Vec<f64>> {
        let (_, _, vals, _) = self.evaluate(x, p_kpa * 1e-3, true);
        let n = self.nfree;
        let mut k = vec![vec![0.0; n]; n];
        let (cp, ri) = (self.symbolic.col_ptr(), self.symbolic.row_idx());
        for col in 0..n {
            for e in cp[col]..cp[col + 1] {
                k[ri[e]][col] += vals[e];
                if ri[e] != col {
                    k[col][ri[e]] += vals[e];
                }
            }
        }
        k
    }

    /// Positions from free unknowns (for tests).
    pub fn with_unknowns(&self, base: &[[f64; 3]], u: &[f64]) -> Vec<[f64; 3]> {
        self.positions(base, u)
    }

    pub fn unknowns_of(&self, x: &[[f64; 3]]) -> Vec<f64> {
        self.unknowns(x)
    }
}

#[cfg(test)]
mod tests;
