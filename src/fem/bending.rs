//! Kirchhoff-Love bending of the faces: a rotation-free triangle whose curvature comes from the
//! quadratic surfaces through each triangle's own three nodes and the three opposite ones across
//! its edges (the patch of the "basic shell triangle" of Oñate & Zárate 2000, here with an exact
//! quadratic fit), taken through the divergence theorem over the triangle's edges.
//!
//! # Curvature
//!
//! For a triangle T of the flat reference with reference coordinates X, the quadratic
//! `f(X) = c0 + c1 X + c2 Y + c3 X^2 + c4 X Y + c5 Y^2` through the six patch points is fitted
//! once (a 6 x 6 Vandermonde system, exact for every quadratic surface on any mesh). The second
//! derivatives of the position averaged over T are, by the divergence theorem, an integral over
//! its edges of the gradient: `(1 / A_T) sum_e l_e sym(grad x(m_e) (x) nu_e)`, with `m_e` the
//! edge's midpoint and `nu_e` its outward normal (exact for quadratic x: the gradient is linear
//! along the edge). The gradient at `m_e` is the mean of the two fits of the triangles that share
//! the edge (T's own on the seam, or where either patch has a ghost point), so the edge's two
//! contributions cancel in the sum over the triangles around every interior node: a constant
//! moment puts no force on any node, on any mesh (the patch test in the forces). The fit's own
//! second derivatives, the earlier curvature, are exact for quadratics too but fail that test at
//! every node of other than six triangles: an unstructured mesh inflating by bending stood 21-24 %
//! high, moving away from the solution as it was refined (BENCHMARKS.md, "Code verification in
//! bending"); this form converges to the elastica there within 0.2 %. It gives weights `w_k` over
//! the stencil (T's patch and its neighbours', up to about fifteen nodes) with
//! `d^2 x / dX_a dX_b = sum_k w_k^ab x_k` for every coordinate of the deformed positions x. The
//! bending strain is the change of the second fundamental form from the flat reference, constant
//! on the triangle:
//!
//! ```text
//! kappa = [k11, k22, 2 k12],   k_ab = n . sum_k w_k^ab x_k,   n = the unit normal of T now
//! ```
//!
//! invariant under rigid motions (n turns with the triangle) and exact in large rotations, and the
//! energy is `U_T = 1/2 A_T kappa^T D kappa` with the triangle's bending stiffness D (N mm; 3 x 3,
//! anisotropic: `t^3/12 Q` for a plate of the material, or a fabric's measured rigidity), the
//! Kirchhoff-Love energy CalculiX's thin shells solve. Gradient and Hessian are exact
//! (the second derivatives of the normal included), so Newton converges quadratically.
//!
//! # Edges without a neighbour (the seam)
//!
//! A triangle on a face's boundary misses the patch point across that edge. It is placed at the
//! reflection of the triangle's third vertex (the parallelogram point) for the fit, and its height
//! `zeta = n . x_ghost` is left free: the curvature is `kappa0 + zeta g` with `g` the ghost's
//! weights, and minimising the energy over `zeta` (static condensation) leaves
//! `D' = D - D g (g^T D g)^-1 g^T D`. The mode the ghost controls carries no moment, which is the
//! natural condition of a hinged edge, `M_nn = 0`: the seam folds freely, as the seam of a pillow
//! (and the seam of CalculiX's half model, held at z = 0 with its rotations free) does. Because
//! the ghost's position enters only through the free `zeta`, the stencil drops it entirely.
//! Supports are the nodes held fixed: a clamped band's fixed nodes are patch points of the
//! triangles next to it, which clamps the slope there. The welded seal band is a surface of its
//! own: the faces meet it at a hinge, as they fold away from the weld, and the band continues
//! into the mean of the two faces across the seam (its patch point there is the mean of the two
//! opposite vertices, a linear combination, so the curvature stays linear in the positions): the
//! weld stays in the surface that bisects the faces instead of flapping about the seam.

use nalgebra::{Matrix3, Matrix6, Vector3};

use crate::material::Q3;
use crate::mesh::Mesh;

/// One triangle's bending stencil.
#[derive(Debug, Clone)]
pub struct Patch {
    /// The triangle (mesh index).
    pub tri: usize,
    /// Stencil nodes: the triangle's three in its order, then the other points of its own fit and
    /// of its neighbours' fits (the edge midpoints' gradients).
    pub nodes: Vec<usize>,
    /// Per stencil node, the weights of `(k11, k22, 2 k12)`.
    pub w: Vec<[f64; 3]>,
    /// The curvature directions of the missing (ghost) patch points: free at a hinged edge.
    pub free: Vec<[f64; 3]>,
    /// Reference area, mm^2.
    pub area: f64,
    /// The stencil positions in the order of their nodes' indices (the tangent's order of dofs):
    /// the block of the stencil is assembled row by row in this order, so that the part of each
    /// row on the tangent's lower side is a prefix ([`crate::fem`]'s assembly).
    pub order: Vec<usize>,
}

/// The patch of every triangle of the mesh; Err with the triangle when its six patch points
/// lie on a conic (the fit is singular), which no mesh fspa builds does.
pub fn patches(mesh: &Mesh) -> Result<Vec<Patch>, String> {
    use std::collections::HashMap;
    // (face, edge) -> the triangles on it; the welded seal band is a surface of its own (the
    // faces meet it at a hinge)
    let group = crate::mesh::Tri::bending_group;
    let mut by_edge: HashMap<(u8, usize, usize), Vec<usize>> = HashMap::new();
    for (t, tr) in mesh.tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tr.n[(k + 1) % 3], tr.n[(k + 2) % 3]);
            by_edge.entry((group(tr), a.min(b), a.max(b))).or_default().push(t);
        }
    }
    let xy = |k: usize| [mesh.nodes[k][0], mesh.nodes[k][1]];
    let mut around: Vec<Vec<usize>> = vec![Vec::new(); mesh.nodes.len()];
    for (t, tr) in mesh.tris.iter().enumerate() {
        for &k in &tr.n {
            around[k].push(t);
        }
    }
    let mut fits = Vec::with_capacity(mesh.tris.len());
    for (t, tr) in mesh.tris.iter().enumerate() {
        let p: [[f64; 2]; 3] = tr.n.map(xy);
        let area = 0.5 * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1])).abs();
        let c = [(p[0][0] + p[1][0] + p[2][0]) / 3.0, (p[0][1] + p[1][1] + p[2][1]) / 3.0];
        let s = area.sqrt().max(1e-300);
        let mut pts: Vec<[f64; 2]> = p.to_vec();
        // per patch point: the nodes (with weights) whose positions it is, or none (a ghost)
        let mut who: Vec<Vec<(usize, f64)>> = tr.n.iter().map(|&k| vec![(k, 1.0)]).collect();
        let seal = tr.zone == crate::mesh::Zone::Seal;
        for k in 0..3 {
            let (a, b) = (tr.n[(k + 1) % 3], tr.n[(k + 2) % 3]);
            let edge = (a.min(b), a.max(b));
            let opposite = |g: u8| {
                by_edge.get(&(g, edge.0, edge.1)).and_then(|on| {
                    on.iter()
                        .copied()
                        .find(|&u| u != t)
                        .and_then(|u| mesh.tris[u].n.iter().copied().find(|&m| m != a && m != b))
                })
            };
            // a seal-band triangle on the seam continues into the mean of the two faces it is
            // welded to (the weld stays in their bisecting surface)
            let across: Vec<usize> = match (seal, opposite(group(tr))) {
                (_, Some(o)) => vec![o],
                (true, None) => [opposite(1), opposite(0)].into_iter().flatten().collect(),
                (false, None) => Vec::new(),
            };
            if across.is_empty() {
                let (pa, pb, pk) = (xy(a), xy(b), p[k]);
                pts.push([pa[0] + pb[0] - pk[0], pa[1] + pb[1] - pk[1]]);
                who.push(Vec::new());
            } else {
                let wgt = 1.0 / across.len() as f64;
                let q = across.iter().fold([0.0, 0.0], |s, &o| [s[0] + wgt * xy(o)[0], s[1] + wgt * xy(o)[1]]);
                pts.push(q);
                who.push(across.iter().map(|&o| (o, wgt)).collect());
            }
        }
        let mono = |q: &[f64; 2]| {
            let (x, y) = ((q[0] - c[0]) / s, (q[1] - c[1]) / s);
            [1.0, x, y, x * x, x * y, y * y]
        };
        let v = Matrix6::from_fn(|r, col| mono(&pts[r])[col]);
        let sv = v.singular_values();
        let (smax, smin) = (sv.max(), sv.min());
        // rows of the fit: inv[(coefficient, point)]
        let inv: nalgebra::DMatrix<f64> = if smin > 1e-3 * smax {
            let i6 = v.try_inverse().ok_or_else(|| format!("triangle {t}: its bending patch is singular"))?;
            nalgebra::DMatrix::from_fn(6, 6, |r, col| i6[(r, col)])
        } else {
            // the six points lie (nearly) on a conic, as they can on a graded mesh: add the
            // vertices of every triangle around the three corners and fit by least squares (still
            // exact for quadratic surfaces)
            for &k in &tr.n {
                for &u in &around[k] {
                    for &m in &mesh.tris[u].n {
                        if group(&mesh.tris[u]) == group(tr) && !who.iter().any(|w| w.len() == 1 && w[0].0 == m) {
                            pts.push(xy(m));
                            who.push(vec![(m, 1.0)]);
                        }
                    }
                }
            }
            let a = nalgebra::DMatrix::from_fn(pts.len(), 6, |r, col| mono(&pts[r])[col]);
            let ata = a.transpose() * &a;
            let ai =
                ata.try_inverse().ok_or_else(|| format!("triangle {t}: its bending patch points lie on a conic"))?;
            ai * a.transpose()
        };
        fits.push(Fit { who, inv, c, s, area });
    }
    let mut out = Vec::with_capacity(mesh.tris.len());
    for (t, tr) in mesh.tris.iter().enumerate() {
        let f = &fits[t];
        let mut patch = Patch {
            tri: t,
            nodes: tr.n.to_vec(),
            w: vec![[0.0; 3]; 3],
            free: Vec::new(),
            area: f.area,
            order: Vec::new(),
        };
        // adds `w` to the weights of the positions `who` stands for (a ghost: a free direction)
        let add = |patch: &mut Patch, who: &[(usize, f64)], w: [f64; 3], ghost: &mut Option<usize>| {
            if who.is_empty() {
                match ghost {
                    Some(i) => (0..3).for_each(|c| patch.free[*i][c] += w[c]),
                    None => {
                        *ghost = Some(patch.free.len());
                        patch.free.push(w);
                    }
                }
            }
            for &(k, fk) in who {
                let wk = w.map(|v| fk * v);
                match patch.nodes.iter().position(|&m| m == k) {
                    Some(i) => (0..3).for_each(|c| patch.w[i][c] += wk[c]),
                    None => {
                        patch.nodes.push(k);
                        patch.w.push(wk);
                    }
                }
            }
        };
        // kappa = (1 / A) sum over the edges of l_e sym(nu_e (x) grad x at the midpoint), the
        // midpoint's gradient shared with the triangle across (both fits averaged) where
        // neither has a ghost
        let centre =
            [0, 1, 2].iter().fold([0.0, 0.0], |a, &k| [a[0] + xy(tr.n[k])[0] / 3.0, a[1] + xy(tr.n[k])[1] / 3.0]);
        let mut ghosts: Vec<Option<usize>> = vec![None; f.who.len()];
        for k in 0..3 {
            let (a, b) = (tr.n[(k + 1) % 3], tr.n[(k + 2) % 3]);
            let (pa, pb) = (xy(a), xy(b));
            let m = [0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1])];
            let l = ((pb[0] - pa[0]).powi(2) + (pb[1] - pa[1]).powi(2)).sqrt();
            let mut nu = [(pb[1] - pa[1]) / l, -(pb[0] - pa[0]) / l];
            if nu[0] * (m[0] - centre[0]) + nu[1] * (m[1] - centre[1]) < 0.0 {
                nu = [-nu[0], -nu[1]];
            }
            let across = by_edge
                .get(&(group(tr), a.min(b), a.max(b)))
                .and_then(|on| on.iter().copied().find(|&u| u != t))
                .filter(|&u| !f.has_ghost() && !fits[u].has_ghost());
            let share = if across.is_some() { 0.5 } else { 1.0 };
            let scale = share * l / f.area.max(1e-300);
            let term =
                |g: [f64; 2]| [scale * nu[0] * g[0], scale * nu[1] * g[1], scale * (nu[1] * g[0] + nu[0] * g[1])];
            for (r, who) in f.who.iter().enumerate() {
                add(&mut patch, who, term(f.gradient(r, m)), &mut ghosts[r]);
            }
            if let Some(u) = across {
                for (r, who) in fits[u].who.iter().enumerate() {
                    add(&mut patch, who, term(fits[u].gradient(r, m)), &mut None);
                }
            }
        }
        patch.order = (0..patch.nodes.len()).collect();
        patch.order.sort_by_key(|&q| patch.nodes[q]);
        out.push(patch);
    }
    Ok(out)
}

/// A triangle's quadratic fit: the positions each patch point stands for (none: a ghost), the
/// fit's rows (coefficient, point) in the coordinates centred at `c` and scaled by `s`.
struct Fit {
    who: Vec<Vec<(usize, f64)>>,
    inv: nalgebra::DMatrix<f64>,
    c: [f64; 2],
    s: f64,
    area: f64,
}

impl Fit {
    fn has_ghost(&self) -> bool {
        self.who.iter().any(|w| w.is_empty())
    }

    /// Point `r`'s weights in the fit's gradient `(d1, d2)` at `q`.
    fn gradient(&self, r: usize, q: [f64; 2]) -> [f64; 2] {
        let (x, y) = ((q[0] - self.c[0]) / self.s, (q[1] - self.c[1]) / self.s);
        let i = &self.inv;
        [
            (i[(1, r)] + 2.0 * i[(3, r)] * x + i[(4, r)] * y) / self.s,
            (i[(2, r)] + i[(4, r)] * x + 2.0 * i[(5, r)] * y) / self.s,
        ]
    }
}

/// The stiffness left after the free (hinge) modes `G` are condensed out,
/// `D' = D - D G (G^T D G)^-1 G^T D` (see the module documentation), and the map `P` with
/// `D' = P^T D P`, `P = I - G (G^T D G)^-1 G^T D`, through which a sensitivity `dL/dD'` becomes
/// `dL/dD = P (dL/dD') P^T`.
pub fn condensed(d: &Q3, free: &[[f64; 3]]) -> (Q3, Q3) {
    let dm = Matrix3::from_fn(|i, j| d[i][j]);
    let mut pm = Matrix3::identity();
    if !free.is_empty() {
        let g = nalgebra::Matrix3xX::from_columns(&free.iter().map(|f| Vector3::from(*f)).collect::<Vec<_>>());
        let u = dm * &g;
        let s = g.transpose() * &u;
        match s.clone().try_inverse() {
            Some(inv) => pm -= &g * inv * u.transpose(),
            // every mode free: no stiffness left
            None => pm = Matrix3::zeros(),
        }
    }
    let out = pm.transpose() * dm * pm;
    // symmetric by construction; remove round-off asymmetry
    let sym = 0.5 * (out + out.transpose());
    let to = |m: &Matrix3<f64>| std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
    (to(&sym), to(&pm))
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The skew matrix `[a]x` with `[a]x b = a x b`.
fn skew(a: [f64; 3]) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

/// Curvature, its gradient and (optionally) the Hessians of its three components, of one patch at
/// positions `x`.
///
/// The assembly calls this for every triangle at every Newton iteration; [`kinematics_into`]
/// fills one value again and again (its buffers keep their capacity), since allocating and
/// zeroing them per call cost more than the arithmetic.
#[derive(Default)]
pub struct Kinematics {
    /// `(k11, k22, 2 k12)`.
    pub kappa: [f64; 3],
    /// `d kappa_i / d x_(node j)`, per stencil node.
    pub grad: Vec<[[f64; 3]; 3]>,
    /// `d^2 kappa_i / d x_j d x_l` as 3 x 3 blocks for the triangle's own nodes `j < 3`, row-major
    /// (`j * m + l` over the `m` stencil nodes `l`); set by a call that asked for it (a call
    /// without leaves it as it was). The other blocks follow: the Hessian is symmetric, so block
    /// (l, j) is block (j, l) transposed, and the blocks with `j, l >= 3` vanish, the other
    /// stencil nodes entering the curvature linearly ([`Kinematics::second`]).
    pub hess: Option<[Vec<Matrix3<f64>>; 3]>,
    /// The stencil nodes' positions.
    xs: Vec<[f64; 3]>,
}

impl Kinematics {
    /// The block `d^2 kappa_i / d x_j d x_l` of any two stencil nodes (zero without the Hessian).
    pub fn second(&self, i: usize, j: usize, l: usize) -> Matrix3<f64> {
        let Some(h) = self.hess.as_ref() else { return Matrix3::zeros() };
        let m = self.grad.len();
        if j < 3 {
            h[i][j * m + l]
        } else if l < 3 {
            h[i][l * m + j].transpose()
        } else {
            Matrix3::zeros()
        }
    }
}

/// The curvature of `patch` at positions `x` (see the module documentation), with its first and,
/// when `hessian`, second derivatives.
pub fn kinematics(patch: &Patch, x: &[[f64; 3]], hessian: bool) -> Kinematics {
    let mut k = Kinematics::default();
    kinematics_into(patch, x, hessian, &mut k);
    k
}

/// As [`kinematics`], into `out`, reusing its buffers.
pub fn kinematics_into(patch: &Patch, x: &[[f64; 3]], hessian: bool, out: &mut Kinematics) {
    let m = patch.nodes.len();
    out.xs.clear();
    out.xs.extend(patch.nodes.iter().map(|&k| x[k]));
    let xs = &out.xs[..];
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let nn = cross(sub(xs[1], xs[0]), sub(xs[2], xs[0]));
    let len = dot(nn, nn).sqrt().max(1e-300);
    let n = nn.map(|v| v / len);
    let nv = Vector3::from(n);
    let p = Matrix3::identity() - nv * nv.transpose();
    // edges opposite the central nodes: e_j = x_(j+2) - x_(j+1), dN/dx_j = [e_j]x
    let e: [[f64; 3]; 3] = std::array::from_fn(|j| sub(xs[(j + 2) % 3], xs[(j + 1) % 3]));
    let a: [Matrix3<f64>; 3] = std::array::from_fn(|j| p * skew(e[j]) / len);
    let mut kappa = [0.0; 3];
    let grad = &mut out.grad;
    grad.clear();
    grad.resize(m, [[0.0; 3]; 3]);
    let mut hess = if hessian {
        let h = out.hess.get_or_insert_with(Default::default);
        for hi in h.iter_mut() {
            hi.clear();
            hi.resize(3 * m, Matrix3::zeros());
        }
        Some(h)
    } else {
        None
    };
    for i in 0..3 {
        let mut v = [0.0; 3];
        for (xk, wk) in xs.iter().zip(&patch.w) {
            for c in 0..3 {
                v[c] += wk[i] * xk[c];
            }
        }
        kappa[i] = dot(n, v);
        let vv = Vector3::from(v);
        for j in 0..m {
            let mut g = nv * patch.w[j][i];
            if j < 3 {
                g += a[j].transpose() * vv;
            }
            grad[j][i] = [g[0], g[1], g[2]];
        }
        if let Some(h) = hess.as_mut() {
            let h = &mut h[i];
            // 2 dn . dv
            // (the rows of the own three nodes only: the rest are their transposes)
            for j in 0..3 {
                for l in 0..m {
                    let wl = patch.w[l][i];
                    h[j * m + l] += a[j].transpose() * wl;
                    if l < 3 {
                        h[l * m + j] += a[j] * wl;
                    }
                }
            }
            // d^2 n . v = dN^T M dN + (P v / |N|) . d^2 N
            let pv = p * vv;
            let mm = -(nv * pv.transpose() + pv * nv.transpose() + p * nv.dot(&vv)) / (len * len);
            for j in 0..3 {
                for l in 0..3 {
                    h[j * m + l] += skew(e[j]).transpose() * mm * skew(e[l]);
                }
            }
            let u = pv / len;
            let su = skew([u[0], u[1], u[2]]);
            for k in 0..3 {
                let l = (k + 1) % 3;
                h[k * m + l] -= su;
                h[l * m + k] += su;
            }
        }
    }
    out.kappa = kappa;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::isotropic_q;

    fn plate_d(e: f64, nu: f64, t: f64) -> Q3 {
        isotropic_q(e, nu).map(|r| r.map(|v| v * t.powi(3) / 12.0))
    }

    /// A plate with every third triangle bisected: graded, so some patches fall back to the
    /// least-squares fit.
    fn graded() -> Mesh {
        let mesh = Mesh::plate(10.0, 6.0, 6, 4);
        let marked: Vec<bool> = (0..mesh.tris.len()).map(|t| t % 3 == 0).collect();
        mesh.bisect(&marked)
    }

    #[test]
    fn a_constant_moment_puts_no_force_on_any_interior_node_of_an_irregular_mesh() {
        // the patch test in the forces: sum over the triangles of A_T w_i^T vanishes at every
        // node away from the boundary, whatever its number of triangles (the fit's own second
        // derivatives left (+2, +2) at a node of eight triangles and about -1.1 at five)
        let mesh = Mesh::plate(40.0, 40.0, 16, 16);
        let marked: Vec<bool> = (0..mesh.tris.len()).map(|t| t % 3 == 0 || t % 7 == 1).collect();
        let mesh = mesh.bisect(&marked);
        let mut valence = vec![0usize; mesh.nodes.len()];
        for t in &mesh.tris {
            t.n.iter().for_each(|&k| valence[k] += 1);
        }
        let mut sum = vec![[0.0f64; 3]; mesh.nodes.len()];
        for p in patches(&mesh).unwrap() {
            for (k, w) in p.nodes.iter().zip(&p.w) {
                (0..3).for_each(|c| sum[*k][c] += p.area * w[c]);
            }
        }
        let inner: Vec<usize> = (0..mesh.nodes.len())
            .filter(|&k| mesh.nodes[k][0].min(mesh.nodes[k][1]) > 10.0 && mesh.nodes[k][0].max(mesh.nodes[k][1]) < 30.0)
            .collect();
        assert!(inner.iter().any(|&k| valence[k] != 6) && inner.iter().any(|&k| valence[k] >= 8), "an irregular mesh");
        for &k in &inner {
            assert!(sum[k].iter().all(|v| v.abs() < 1e-9), "node {k} ({} triangles): {:?}", valence[k], sum[k]);
        }
    }

    #[test]
    fn reused_kinematics_storage_gives_the_fresh_result_bit_for_bit() {
        // a graded pillow: stencils of 6 nodes, fewer on the sheet's edges, more on the seam
        // (a seal-band triangle continues into both faces) and where the fit falls back to least
        // squares, filled one after the other into the same storage
        let zone = crate::geom::RectMm { x0: 4.0, y0: 4.0, x1: 36.0, y1: 16.0 };
        let pillow = Mesh::pillow(40.0, 20.0, 4.0, &zone, None);
        let marked: Vec<bool> = (0..pillow.tris.len()).map(|t| t % 3 == 0).collect();
        let mesh = pillow.bisect(&marked);
        let ps = patches(&mesh).unwrap();
        let sizes: std::collections::BTreeSet<usize> = ps.iter().map(|p| p.nodes.len()).collect();
        assert!(sizes.first() < Some(&6) && sizes.last() > Some(&6), "stencil sizes {sizes:?}");
        let x: Vec<[f64; 3]> = mesh
            .nodes
            .iter()
            .map(|p| [p[0] + 0.02 * p[1], p[1], 0.3 * (0.5 * p[0]).sin() + 0.02 * p[1] * p[1]])
            .collect();
        let mut k = Kinematics::default();
        for (i, pt) in ps.iter().enumerate() {
            // every third call without the Hessian: the next one must not see a stale one
            let hessian = i % 3 != 1;
            kinematics_into(pt, &x, hessian, &mut k);
            let fresh = kinematics(pt, &x, hessian);
            let bits =
                |g: &[[[f64; 3]; 3]]| -> Vec<u64> { g.iter().flatten().flatten().map(|v| v.to_bits()).collect() };
            assert_eq!(k.kappa.map(f64::to_bits), fresh.kappa.map(f64::to_bits));
            assert_eq!(bits(&k.grad), bits(&fresh.grad));
            if hessian {
                let hbits = |h: &Option<[Vec<Matrix3<f64>>; 3]>| -> Vec<u64> {
                    h.iter().flatten().flatten().flat_map(|b| b.iter().map(|v| v.to_bits())).collect()
                };
                assert_eq!(hbits(&k.hess), hbits(&fresh.hess));
                assert_eq!(k.hess.as_ref().map(|h| h[0].len()), Some(3 * pt.nodes.len()));
            }
        }
    }

    #[test]
    fn the_patch_curvature_is_exact_for_every_quadratic_surface() {
        // z = a x^2 + b x y + c y^2 on a graded mesh: interior triangles give (2a, 2c, 2b)
        let mesh = graded();
        let ps = patches(&mesh).unwrap();
        let (a, b, c) = (0.013, -0.021, 0.007);
        let x: Vec<[f64; 3]> =
            mesh.nodes.iter().map(|p| [p[0], p[1], a * p[0] * p[0] + b * p[0] * p[1] + c * p[1] * p[1]]).collect();
        let mut interior = 0;
        for pt in ps.iter().filter(|p| p.free.is_empty()) {
            interior += 1;
            let k = kinematics(pt, &x, false).kappa;
            // n . (2a, ...) with n close to z: compare with the exact second fundamental form
            let cen: [f64; 2] = {
                let n = mesh.tris[pt.tri].n;
                let s = n.iter().fold([0.0; 2], |s, &i| [s[0] + mesh.nodes[i][0], s[1] + mesh.nodes[i][1]]);
                [s[0] / 3.0, s[1] / 3.0]
            };
            let _ = cen;
            let nz = {
                let n = mesh.tris[pt.tri].n.map(|i| x[i]);
                let nn = cross(
                    [n[1][0] - n[0][0], n[1][1] - n[0][1], n[1][2] - n[0][2]],
                    [n[2][0] - n[0][0], n[2][1] - n[0][1], n[2][2] - n[0][2]],
                );
                nn[2] / dot(nn, nn).sqrt()
            };
            for (got, want) in k.iter().zip([2.0 * a, 2.0 * c, 2.0 * b]) {
                assert!((got - nz * want).abs() < 1e-9, "{k:?} vs {:?}", [2.0 * a, 2.0 * c, 2.0 * b]);
            }
        }
        assert!(interior > 20);
    }

    #[test]
    fn rigid_motions_bend_nothing() {
        let mesh = Mesh::plate(10.0, 6.0, 5, 3);
        let ps = patches(&mesh).unwrap();
        let (c, s) = (0.8f64.cos(), 0.8f64.sin());
        let x: Vec<[f64; 3]> =
            mesh.nodes.iter().map(|p| [c * p[0] - s * p[2] + 1.0, p[1] + 4.0, s * p[0] + c * p[2] - 2.0]).collect();
        let d = plate_d(10.0, 0.3, 0.3);
        for pt in &ps {
            let k = kinematics(pt, &x, false).kappa;
            let dk = condensed(&d, &pt.free).0;
            let e: f64 = (0..3).map(|i| (0..3).map(|j| k[i] * dk[i][j] * k[j]).sum::<f64>()).sum();
            assert!(e.abs() < 1e-18, "{k:?}");
        }
    }

    #[test]
    fn the_gradient_and_hessian_of_the_curvature_match_finite_differences() {
        let mesh = Mesh::plate(8.0, 5.0, 4, 3);
        let ps = patches(&mesh).unwrap();
        let x: Vec<[f64; 3]> = mesh
            .nodes
            .iter()
            .map(|p| {
                [1.03 * p[0] + 0.05 * p[1], 0.98 * p[1] + 0.02 * p[0], 0.4 * (0.5 * p[0]).sin() + 0.03 * p[1] * p[1]]
            })
            .collect();
        let h = 1e-6;
        for pt in ps.iter().step_by(5) {
            let k0 = kinematics(pt, &x, true);
            for (jl, &node) in pt.nodes.iter().enumerate() {
                for c in 0..3 {
                    let mut xp = x.clone();
                    xp[node][c] += h;
                    let mut xm = x.clone();
                    xm[node][c] -= h;
                    let (kp, km) = (kinematics(pt, &xp, false), kinematics(pt, &xm, false));
                    for i in 0..3 {
                        let fd = (kp.kappa[i] - km.kappa[i]) / (2.0 * h);
                        assert!(
                            (fd - k0.grad[jl][i][c]).abs() < 1e-6 * (1.0 + fd.abs()),
                            "grad {fd} vs {}",
                            k0.grad[jl][i][c]
                        );
                        for (j2, _) in pt.nodes.iter().enumerate() {
                            for c2 in 0..3 {
                                let fdh = (kp.grad[j2][i][c2] - km.grad[j2][i][c2]) / (2.0 * h);
                                let an = k0.second(i, j2, jl)[(c2, c)];
                                assert!((fdh - an).abs() < 1e-5 * (1.0 + fdh.abs()), "hess {fdh} vs {an}");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_hinged_edge_condenses_the_moment_across_it() {
        // a triangle on the edge y = 0: its ghost lies across that edge and controls k22 mostly
        let mesh = Mesh::plate(4.0, 4.0, 4, 4);
        let ps = patches(&mesh).unwrap();
        let d = plate_d(10.0, 0.3, 0.3);
        let edge = ps.iter().find(|p| {
            p.free.len() == 1 && {
                let n = mesh.tris[p.tri].n;
                n.iter().filter(|&&k| mesh.nodes[k][1] == 0.0).count() == 2
                    && n.iter().all(|&k| mesh.nodes[k][0] > 0.5 && mesh.nodes[k][0] < 3.5)
            }
        });
        let p = edge.expect("an edge triangle");
        let dc = condensed(&d, &p.free).0;
        // the condensed stiffness annihilates the free direction: D' g = 0
        let g = p.free[0];
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| dc[i][j] * g[j]).sum();
            assert!(r.abs() < 1e-12 * d[0][0], "{r}");
        }
        // bending along the edge (k11) keeps stiffness D11 - D12^2/D22 (M22 = 0): plate theory
        let want = d[0][0] - d[0][1] * d[0][1] / d[1][1];
        assert!((dc[0][0] / want - 1.0).abs() < 0.05, "{} vs {want}", dc[0][0]);
    }
}
