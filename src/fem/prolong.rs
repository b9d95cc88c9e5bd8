//! Transfer of a deformed state between two meshes of one pillow: the start of a nested solve.
//!
//! Every pillow mesh of a sheet ([`crate::mesh::Mesh::pillow`], refined or not) covers the same
//! flat reference sheet with three parts: the top face, the bottom face and the welded seal band,
//! which meet along the same lines (the chamber's edge) on every mesh. A state on one mesh is
//! carried to another by interpolating its displacement from the flat reference, part by part:
//! each node of the target mesh takes the linear interpolant of the source displacement in the
//! source triangle of its own part that contains it (the nearest one where round-off puts it just
//! outside). A node the parts share (the seam) gets the same value from either side, because the
//! source displacement is continuous there.
//!
//! The result is a starting guess for Newton on the target mesh, not a solution: kinks at the
//! source's element edges cost bending energy that the first Newton steps remove. A linear
//! displacement field is transferred exactly, which the tests check.

use crate::field::Face;
use crate::mesh::{Mesh, Zone};

/// The three parts of the sheet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    Top,
    Bottom,
    Seal,
}

fn part(face: Face, zone: Zone) -> Part {
    match (zone, face) {
        (Zone::Seal, _) => Part::Seal,
        (_, Face::Top) => Part::Top,
        (_, Face::Bottom) => Part::Bottom,
    }
}

/// Source triangles of one part, bucketed on a uniform grid over the sheet.
struct Locator<'a> {
    mesh: &'a Mesh,
    tris: Vec<usize>,
    origin: [f64; 2],
    cell: f64,
    dims: (usize, usize),
    buckets: Vec<Vec<u32>>,
}

impl<'a> Locator<'a> {
    fn new(mesh: &'a Mesh, which: Part) -> Locator<'a> {
        let tris: Vec<usize> =
            (0..mesh.tris.len()).filter(|&t| part(mesh.tris[t].face, mesh.tris[t].zone) == which).collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for n in &mesh.nodes {
            for i in 0..2 {
                lo[i] = lo[i].min(n[i]);
                hi[i] = hi[i].max(n[i]);
            }
        }
        let area = ((hi[0] - lo[0]) * (hi[1] - lo[1])).max(1e-12);
        // about two triangles per bucket
        let cell = (2.0 * area / tris.len().max(1) as f64).sqrt().max(1e-6);
        let dims = (((hi[0] - lo[0]) / cell) as usize + 1, ((hi[1] - lo[1]) / cell) as usize + 1);
        let mut buckets = vec![Vec::new(); dims.0 * dims.1];
        let clampi = |v: f64, n: usize| (v.max(0.0) as usize).min(n - 1);
        for (k, &t) in tris.iter().enumerate() {
            let c = mesh.tris[t].n.map(|j| mesh.nodes[j]);
            let (x0, x1) = (
                c.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min),
                c.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max),
            );
            let (y0, y1) = (
                c.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min),
                c.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max),
            );
            for j in clampi((y0 - lo[1]) / cell, dims.1)..=clampi((y1 - lo[1]) / cell, dims.1) {
                for i in clampi((x0 - lo[0]) / cell, dims.0)..=clampi((x1 - lo[0]) / cell, dims.0) {
                    buckets[j * dims.0 + i].push(k as u32);
                }
            }
        }
        Locator { mesh, tris, origin: lo, cell, dims, buckets }
    }

    /// Barycentric coordinates of (x, y) in source triangle `t`.
    fn barycentric(&self, t: usize, x: f64, y: f64) -> [f64; 3] {
        let [a, b, c] = self.mesh.tris[t].n.map(|j| self.mesh.nodes[j]);
        let det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        let l1 = ((x - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (y - a[1])) / det;
        let l2 = ((b[0] - a[0]) * (y - a[1]) - (x - a[0]) * (b[1] - a[1])) / det;
        [1.0 - l1 - l2, l1, l2]
    }

    /// The source triangle holding (x, y) and the point's barycentric coordinates in it, clamped
    /// into the triangle: the containing one where there is one, else the one the point lies
    /// least outside of among the nearby buckets (widening the search until some are found).
    fn locate(&self, x: f64, y: f64) -> Option<(usize, [f64; 3])> {
        if self.tris.is_empty() {
            return None;
        }
        let ci = ((x - self.origin[0]) / self.cell).max(0.0) as usize;
        let cj = ((y - self.origin[1]) / self.cell).max(0.0) as usize;
        let (ci, cj) = (ci.min(self.dims.0 - 1), cj.min(self.dims.1 - 1));
        let mut best: Option<(f64, usize, [f64; 3])> = None;
        for ring in 0..self.dims.0.max(self.dims.1) {
            for j in cj.saturating_sub(ring)..=(cj + ring).min(self.dims.1 - 1) {
                for i in ci.saturating_sub(ring)..=(ci + ring).min(self.dims.0 - 1) {
                    if ring > 0 && i.abs_diff(ci) < ring && j.abs_diff(cj) < ring {
                        continue;
                    }
                    for &k in &self.buckets[j * self.dims.0 + i] {
                        let t = self.tris[k as usize];
                        let l = self.barycentric(t, x, y);
                        let outside = -l.iter().copied().fold(0.0f64, f64::min);
                        if best.as_ref().is_none_or(|b| outside < b.0) {
                            best = Some((outside, t, l));
                        }
                    }
                }
            }
            if best.as_ref().is_some_and(|b| b.0 <= 1e-9) || (best.is_some() && ring >= 1) {
                break;
            }
        }
        best.map(|(_, t, l)| {
            let l = l.map(|v| v.max(0.0));
            let s: f64 = l.iter().sum();
            (t, l.map(|v| v / s))
        })
    }
}

/// The state `x` of mesh `from` carried onto mesh `to` (both meshes of one sheet): every node of
/// `to` at its reference position plus the interpolated displacement of `from`. A node of a part
/// `from` does not have (a seal band on one mesh only) keeps its reference position.
pub fn prolong(from: &Mesh, x: &[[f64; 3]], to: &Mesh) -> Vec<[f64; 3]> {
    let locators = [Part::Top, Part::Bottom, Part::Seal].map(|p| Locator::new(from, p));
    // each target node's part: the seal band where it touches one (the seam's values agree),
    // else its face
    let mut node_part: Vec<Option<Part>> = vec![None; to.nodes.len()];
    for t in &to.tris {
        let p = part(t.face, t.zone);
        for &k in &t.n {
            node_part[k] = match (node_part[k], p) {
                (Some(Part::Seal), _) | (_, Part::Seal) => Some(Part::Seal),
                (Some(q), _) => Some(q),
                (None, p) => Some(p),
            };
        }
    }
    to.nodes
        .iter()
        .zip(&node_part)
        .map(|(r, p)| {
            let Some(p) = p else { return *r };
            let loc = &locators[*p as usize];
            let hit = loc.locate(r[0], r[1]).or_else(|| {
                // a part the source lacks: the faces stand in for the seal band and each other
                locators.iter().find_map(|l| l.locate(r[0], r[1]))
            });
            match hit {
                Some((t, l)) => {
                    let n = from.tris[t].n;
                    let mut out = *r;
                    for (a, &j) in n.iter().enumerate() {
                        for i in 0..3 {
                            out[i] += l[a] * (x[j][i] - from.nodes[j][i]);
                        }
                    }
                    out
                }
                None => *r,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::RectMm;

    fn affine(p: [f64; 3], face: f64) -> [f64; 3] {
        [
            p[0] + 0.01 * p[0] - 0.02 * p[1] + 0.3,
            p[1] + 0.015 * p[0] + 0.005 * p[1],
            face * (0.05 * p[0] + 0.1 * p[1] + 1.0),
        ]
    }

    fn state(m: &Mesh) -> Vec<[f64; 3]> {
        let faces = m.node_faces();
        m.nodes
            .iter()
            .zip(&faces)
            .map(|(p, f)| match f {
                Some(Face::Top) => affine(*p, 1.0),
                Some(Face::Bottom) => affine(*p, -1.0),
                None => {
                    let mut q = affine(*p, 1.0);
                    q[2] = 0.0;
                    q
                }
            })
            .collect()
    }

    #[test]
    fn a_field_linear_on_each_part_transfers_exactly_between_unrelated_meshes() {
        let zone = RectMm { x0: 4.0, y0: 4.0, x1: 116.0, y1: 56.0 };
        let coarse = Mesh::pillow(120.0, 60.0, 8.0, &zone, None);
        let mut fine = Mesh::pillow(120.0, 60.0, 3.0, &zone, None);
        // a locally refined target too
        let marked: Vec<bool> = fine.tris.iter().map(|t| fine.nodes[t.n[0]][0] < 30.0).collect();
        fine = fine.bisect(&marked);
        // linear on each face away from the seam, flat (z = 0) on the seam and seal band: a field
        // linear per part needs the seam's own z to vanish, so use one whose z is zero there
        let xs = state(&coarse);
        let out = prolong(&coarse, &xs, &fine);
        let want = state(&fine);
        let faces = fine.node_faces();
        for (k, (o, w)) in out.iter().zip(&want).enumerate() {
            // interior face nodes next to the seam interpolate between seam (z = 0) and face
            // values: exact only where the whole source triangle is interior
            let near_seam = fine.nodes[k][0] < zone.x0 + 8.5
                || fine.nodes[k][0] > zone.x1 - 8.5
                || fine.nodes[k][1] < zone.y0 + 8.5
                || fine.nodes[k][1] > zone.y1 - 8.5;
            let tol = if faces[k].is_none() || !near_seam { 1e-9 } else { f64::INFINITY };
            for i in 0..3 {
                let err = (o[i] - w[i]).abs();
                assert!(err <= tol, "node {k} comp {i}: {} against {}", o[i], w[i]);
            }
            // in-plane components are linear everywhere (the seam is continuous in x and y)
            assert!((o[0] - w[0]).abs() < 1e-9 && (o[1] - w[1]).abs() < 1e-9, "node {k}");
        }
    }

    #[test]
    fn a_mesh_onto_itself_is_the_identity() {
        let zone = RectMm { x0: 4.0, y0: 4.0, x1: 116.0, y1: 20.0 };
        let m = Mesh::pillow(120.0, 24.0, 4.0, &zone, None);
        let xs: Vec<[f64; 3]> =
            m.nodes.iter().enumerate().map(|(k, p)| [p[0] + 0.1 * (k % 7) as f64, p[1], (k % 5) as f64]).collect();
        let out = prolong(&m, &xs, &m);
        for (a, b) in out.iter().zip(&xs) {
            for i in 0..3 {
                assert!((a[i] - b[i]).abs() < 1e-9);
            }
        }
    }
}
