//! Fill-reducing orders of the tangent's unknowns for its sparse Cholesky factor.
//!
//! The factor's cost is set by the order of the unknowns. faer's approximate minimum degree
//! (AMD) is the general choice, but the pillows are long strips: a tube of two faces, a few
//! triangles round and tens to hundreds along. Its bending stencils couple every node with two
//! rings of neighbours, so a cross-section of the strip is a separator a few rows thick. Orders
//! that use that structure, from the matrix's graph alone (no coordinates):
//!
//! * reverse Cuthill-McKee ([`rcm`]): breadth-first from a pseudo-peripheral unknown (one end of
//!   the strip), so that the factor is a band as wide as a cross-section's couplings. On the
//!   5 mm meshes of the 300 x 40 mm samples its factor has a quarter fewer entries than AMD's
//!   (357 615 against 471 582 on the 2448-dof helix) and factorises in 0.8 of the time.
//!   On the textured meshes, refined toward every patch edge, the band is wide where the mesh is
//!   fine and AMD's factor is half as large (18.1 against 38.6 million entries at 35 523 dofs);
//! * a nested dissection by breadth-first level separators was measured and dropped: in this
//!   graph, where a level is several rows of nodes thick, its factors were 1.9 (the helix) and
//!   2.0 (the textured mesh) times AMD's.
//!
//! The solver analyses both symbolic factors and keeps the one with fewer entries (`Factor` in
//! the solver); the order depends on the pattern only, so it is the same on any machine and with
//! any number of threads.

/// The symmetric pattern's graph, without the diagonal, in compressed rows.
pub struct Graph {
    start: Vec<usize>,
    adj: Vec<u32>,
}

impl Graph {
    /// From the lower side of a symmetric pattern in compressed columns (`col_ptr`, `row_idx`).
    pub fn from_lower(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Graph {
        let mut deg = vec![0usize; n];
        for c in 0..n {
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                if r != c {
                    deg[r] += 1;
                    deg[c] += 1;
                }
            }
        }
        let mut start = vec![0usize; n + 1];
        for v in 0..n {
            start[v + 1] = start[v] + deg[v];
        }
        let mut fill = start[..n].to_vec();
        let mut adj = vec![0u32; start[n]];
        for c in 0..n {
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                if r != c {
                    adj[fill[r]] = c as u32;
                    fill[r] += 1;
                    adj[fill[c]] = r as u32;
                    fill[c] += 1;
                }
            }
        }
        Graph { start, adj }
    }

    pub fn len(&self) -> usize {
        self.start.len() - 1
    }

    fn neighbours(&self, v: usize) -> impl Iterator<Item = usize> + '_ {
        self.adj[self.start[v]..self.start[v + 1]].iter().map(|&u| u as usize)
    }

    fn degree(&self, v: usize) -> usize {
        self.start[v + 1] - self.start[v]
    }
}

/// Breadth-first levels of one component.
struct Levels {
    /// The unknowns in breadth-first order.
    order: Vec<usize>,
    /// Where each level starts in `order`, and the end.
    bounds: Vec<usize>,
}

/// Breadth-first search from `root`, neighbours taken in increasing degree (Cuthill-McKee's
/// rule); `seen[v] == stamp` marks the unknowns reached.
fn levels(g: &Graph, root: usize, seen: &mut [u32], stamp: u32) -> Levels {
    let mut order = vec![root];
    let mut bounds = vec![0, 1];
    seen[root] = stamp;
    let mut next = Vec::new();
    loop {
        let (a, b) = (bounds[bounds.len() - 2], bounds[bounds.len() - 1]);
        for i in a..b {
            next.clear();
            next.extend(g.neighbours(order[i]).filter(|&u| seen[u] != stamp));
            next.sort_by_key(|&u| (g.degree(u), u));
            for &u in &next {
                if seen[u] != stamp {
                    seen[u] = stamp;
                    order.push(u);
                }
            }
        }
        if order.len() == b {
            break;
        }
        bounds.push(order.len());
    }
    Levels { order, bounds }
}

/// Reverse Cuthill-McKee: `order[k]` is the unknown placed k-th. Each component is searched
/// from a pseudo-peripheral unknown (George and Liu: from the last level's unknown of least
/// degree while the depth grows, at most four sweeps).
pub fn rcm(g: &Graph) -> Vec<usize> {
    let n = g.len();
    let mut seen = vec![0u32; n];
    let mut stamp = 0;
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    for v in 0..n {
        if placed[v] {
            continue;
        }
        stamp += 1;
        let mut lv = levels(g, v, &mut seen, stamp);
        for _ in 0..4 {
            let last = &lv.order[lv.bounds[lv.bounds.len() - 2]..];
            let far = *last.iter().min_by_key(|&&u| (g.degree(u), u)).unwrap_or(&v);
            stamp += 1;
            let next = levels(g, far, &mut seen, stamp);
            if next.bounds.len() <= lv.bounds.len() {
                break;
            }
            lv = next;
        }
        for &u in &lv.order {
            placed[u] = true;
        }
        order.extend(lv.order);
    }
    order.reverse();
    order
}

/// The inverse of an order: `inverse[v]` is the place of unknown `v`.
pub fn inverse(order: &[usize]) -> Vec<usize> {
    let mut inv = vec![0; order.len()];
    for (k, &v) in order.iter().enumerate() {
        inv[v] = k;
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pattern of a grid graph's lower side (5-point couplings).
    fn grid(nx: usize, ny: usize) -> (usize, Vec<usize>, Vec<usize>) {
        let n = nx * ny;
        let (mut cp, mut ri) = (vec![0], Vec::new());
        for c in 0..n {
            let (i, j) = (c % nx, c / nx);
            ri.push(c);
            if i + 1 < nx {
                ri.push(c + 1);
            }
            if j + 1 < ny {
                ri.push(c + nx);
            }
            cp.push(ri.len());
        }
        (n, cp, ri)
    }

    fn is_permutation(order: &[usize], n: usize) -> bool {
        let mut seen = vec![false; n];
        order.len() == n && order.iter().all(|&v| v < n && !std::mem::replace(&mut seen[v], true))
    }

    #[test]
    fn the_order_is_a_permutation_over_every_component() {
        // two grids side by side, not connected: two components
        let (n1, cp1, ri1) = grid(40, 7);
        let (n2, cp2, ri2) = grid(9, 30);
        let mut cp = cp1.clone();
        cp.extend(cp2[1..].iter().map(|&p| p + ri1.len()));
        let mut ri = ri1.clone();
        ri.extend(ri2.iter().map(|&r| r + n1));
        let g = Graph::from_lower(n1 + n2, &cp, &ri);
        assert!(is_permutation(&rcm(&g), n1 + n2));
    }

    #[test]
    fn a_strip_is_ordered_as_a_band_along_it() {
        // a 200 x 6 strip, numbered across its length first: the order runs along it, each
        // unknown's neighbours within two cross-sections (the numbering's own band is 200)
        let (n, cp, ri) = grid(200, 6);
        let g = Graph::from_lower(n, &cp, &ri);
        assert!(is_permutation(&rcm(&g), n));
        let inv = inverse(&rcm(&g));
        let band = (0..n).flat_map(|v| g.neighbours(v).map(move |u| (v, u))).map(|(v, u)| inv[v].abs_diff(inv[u]));
        assert!(band.max().unwrap_or(0) <= 12);
    }

    /// A long pillow's tangent is a strip's: the factor is the band's, smaller than the
    /// approximate minimum degree order's (this module).
    #[test]
    fn a_strip_pillows_factor_is_the_band_smaller_than_minimum_degree() -> Result<(), String> {
        use crate::fem::pillow::{Boundary, FaceDesign, PillowSpec, build};
        use crate::field::{FaceField, Tensor2};
        use faer::sparse::linalg::cholesky::{SymmetricOrdering, factorize_symbolic_cholesky};
        let clamp = Boundary::ClampedStart { length_mm: 5.0 };
        let sp = PillowSpec::preset(300.0, 40.0, 5.0, 5.0, clamp, crate::scene::MaterialPreset::DyneemaTpu.materials());
        // the +-45 degree helix
        let [top, bottom] =
            [1.0, -1.0].map(|s| FaceField::Uniform(Tensor2::from_angle(s * std::f64::consts::FRAC_PI_4, 0.9)));
        let (t, b) =
            (FaceDesign::Continuous { field: &top, vf: 0.5 }, FaceDesign::Continuous { field: &bottom, vf: 0.5 });
        let (mut m, start) = build(&sp, &t, &b).map_err(|e| e.to_string())?;
        let amd = factorize_symbolic_cholesky(
            m.symbolic.as_ref(),
            faer::Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|e| format!("{e:?}"))?
        .len_val();
        let (eq, rep) = m
            .solve(&[5.0], &crate::fem::SolverSettings::default(), &start, &crate::progress::Silent)
            .map_err(|e| e.0.to_string())?;
        assert!(eq[0].x.iter().flatten().all(|v| v.is_finite()));
        assert!(
            rep.factor_entries > 0 && (rep.factor_entries as f64) < 0.85 * amd as f64,
            "{} against {amd}",
            rep.factor_entries
        );
        Ok(())
    }
}
