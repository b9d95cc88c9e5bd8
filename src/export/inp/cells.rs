//! The S8R deck's quadrilaterals: a structured mesh's cells from its pairs of triangles.

use std::collections::BTreeMap;

use crate::mesh::Mesh;

/// The S6 elements paired into S8R quadrilaterals across each cell's diagonal (the longest edge
/// of both its triangles), numbered by the first of each pair, with the diagonals' midside nodes
/// (which no quadrilateral uses). `corners` are each element's mesh nodes.
#[allow(clippy::type_complexity)]
pub(super) fn cells(
    mesh: &Mesh,
    elements: &[(usize, [usize; 6], String)],
    corners: &[[usize; 3]],
) -> Result<(Vec<(usize, Vec<usize>, String)>, std::collections::BTreeSet<usize>), String> {
    let refuse = |why: String| Err(format!("needs a structured mesh whose cells are each of one material, but {why}"));
    let len2 = |a: usize, b: usize| {
        let (p, q) = (mesh.nodes[a], mesh.nodes[b]);
        (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)
    };
    // each element's diagonal: its longest edge, as local corner indices (k, k + 1)
    let mut by_diagonal: BTreeMap<(usize, usize), Vec<(usize, usize)>> = BTreeMap::new();
    for (i, c) in corners.iter().enumerate() {
        let k = (0..3).max_by(|&a, &b| len2(c[a], c[(a + 1) % 3]).total_cmp(&len2(c[b], c[(b + 1) % 3]))).unwrap_or(0);
        let (a, b) = (c[k], c[(k + 1) % 3]);
        by_diagonal.entry((a.min(b), a.max(b))).or_default().push((i, k));
    }
    let mut quads = Vec::new();
    let mut unused = std::collections::BTreeSet::new();
    for pair in by_diagonal.values() {
        let &[(i, k), (j, _)] = pair.as_slice() else {
            return refuse(format!(
                "a triangle's longest edge is shared by {} triangles (not a grid's cell)",
                pair.len()
            ));
        };
        let ((ea, na, ma), (_, nb, mb)) = (&elements[i], &elements[j]);
        if ma != mb {
            return refuse(format!(
                "a cell holds the materials {ma} and {mb} (a valve's or a texture's edge crosses it)"
            ));
        }
        // a's corners turned so that its diagonal is (c2, c0): the quad runs c0, c1, c2 and b's
        // third corner, in a's orientation
        let r = (k + 1) % 3;
        let c = [na[r], na[(r + 1) % 3], na[(r + 2) % 3]];
        let m = [na[3 + r], na[3 + (r + 1) % 3]];
        unused.insert(na[3 + (r + 2) % 3]);
        let opposite = nb[..3].iter().copied().find(|v| *v != c[0] && *v != c[2]).unwrap_or(c[0]);
        let mid_of = |u: usize, v: usize| {
            (0..3)
                .find(|&q| (nb[q] == u && nb[(q + 1) % 3] == v) || (nb[q] == v && nb[(q + 1) % 3] == u))
                .map(|q| nb[3 + q])
        };
        let (Some(m2), Some(m3)) = (mid_of(c[2], opposite), mid_of(opposite, c[0])) else {
            return refuse("two triangles across an edge do not make a quadrilateral".into());
        };
        quads.push((*ea, vec![c[0], c[1], c[2], opposite, m[0], m[1], m2, m3], ma.clone()));
    }
    quads.sort_by_key(|q| q.0);
    Ok((quads, unused))
}
