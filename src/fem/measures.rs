//! The paper's measures of an inflated actuator, from the pillow mesh's node sets, in the
//! actuator's frame ([`crate::mesh::Frame`]: its axis is +x on a sheet of length and width, the
//! straight line from the valve to the tip on an outline, [`crate::outline::axis`]; "across" is
//! the axis turned a quarter turn counter-clockwise in the sheet's plane, y for +x):
//!
//! * **end distance** (C-bend, Fig. 4): the distance between the centroids of the two end seams;
//! * **bending angle at the first inflection** (S-bend, Fig. 5): along the centreline (midpoints
//!   of the two long seams) the tangent angle in the best-fit plane of the centreline, at the
//!   first sign change of the curvature, measured from the tangent at the start;
//! * **twist angle** (twisting, Fig. 6): the rotation about the actuator's axis of the free end's
//!   seam (the vector from its first to its last node across the axis), in degrees,
//!   counter-clockwise about the axis;
//! * **bend angle** (the `bend` objective, and verify's C-bend): the turn, about the direction
//!   across the axis (positive toward the top face), between the centreline's chords over the
//!   second and the ninth tenth of the length, divided by 0.6: exact for a circular arc, which
//!   turns by that angle between its end tangents; the end caps and the valve, whose local kinks
//!   dominate the end tangents, stay out of it ([`BendChords`]);
//! * inflation height (top-bottom distance at mid length) and axial shortening (L minus the end
//!   distance), which drive all three.

use serde::Serialize;

use crate::mesh::Mesh;

/// The measures of one state.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Measures {
    pub p_kpa: f64,
    pub end_distance_mm: f64,
    pub axial_shortening_mm: f64,
    pub inflation_height_mm: f64,
    pub twist_deg: f64,
    /// None when the centreline has no inflection.
    pub inflection_angle_deg: Option<f64>,
    /// Total turning of the centreline between its ends, degrees.
    pub end_tangent_turn_deg: f64,
    /// The bend about the direction across the actuator's axis ([`BendChords`]), degrees,
    /// positive toward the top face.
    #[serde(default)]
    pub bend_angle_deg: f64,
    pub volume_mm3: f64,
    /// Largest principal Green-Lagrange strain of any triangle (St. Venant-Kirchhoff is a
    /// moderate-strain law: above about 0.3 the model's numbers should not be trusted).
    pub max_strain: f64,
}

impl Measures {
    /// The flat, uninflated sheet of length `length_mm` (pressure 0).
    pub fn flat(length_mm: f64) -> Self {
        Measures {
            p_kpa: 0.0,
            end_distance_mm: length_mm,
            axial_shortening_mm: 0.0,
            inflation_height_mm: 0.0,
            twist_deg: 0.0,
            inflection_angle_deg: None,
            end_tangent_turn_deg: 0.0,
            bend_angle_deg: 0.0,
            volume_mm3: 0.0,
            max_strain: 0.0,
        }
    }
}

/// Largest principal Green-Lagrange strain over the triangles.
pub fn max_strain(mesh: &Mesh, x: &[[f64; 3]]) -> f64 {
    let mut worst = 0.0f64;
    for t in &mesh.tris {
        let [a, b, c] = t.n.map(|k| mesh.nodes[k]);
        let (e1, e2) = ([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]);
        let det = e1[0] * e2[1] - e1[1] * e2[0];
        if det.abs() < 1e-300 {
            continue;
        }
        let inv = [[e2[1] / det, -e2[0] / det], [-e1[1] / det, e1[0] / det]];
        let [xa, xb, xc] = t.n.map(|k| x[k]);
        let (d1, d2) = ([xb[0] - xa[0], xb[1] - xa[1], xb[2] - xa[2]], [xc[0] - xa[0], xc[1] - xa[1], xc[2] - xa[2]]);
        // F = [d1 d2] Dm^-1: columns f1 = d1 inv00 + d2 inv10, f2 = d1 inv01 + d2 inv11
        let f1: [f64; 3] = std::array::from_fn(|i| d1[i] * inv[0][0] + d2[i] * inv[1][0]);
        let f2: [f64; 3] = std::array::from_fn(|i| d1[i] * inv[0][1] + d2[i] * inv[1][1]);
        let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        let (e11, e22, e12) = (0.5 * (dot(f1, f1) - 1.0), 0.5 * (dot(f2, f2) - 1.0), 0.5 * dot(f1, f2));
        let m = 0.5 * (e11 + e22);
        let r = (0.25 * (e11 - e22).powi(2) + e12 * e12).sqrt();
        worst = worst.max(m + r);
    }
    worst
}

fn centroid(x: &[[f64; 3]], set: &[usize]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for &k in set {
        for i in 0..3 {
            c[i] += x[k][i];
        }
    }
    c.map(|v| v / set.len().max(1) as f64)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Centreline points: midpoints of the two long seams, by increasing x.
pub fn centreline(mesh: &Mesh, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
    mesh.sets
        .near_edge
        .iter()
        .zip(&mesh.sets.far_edge)
        .map(|(&a, &b)| [0.5 * (x[a][0] + x[b][0]), 0.5 * (x[a][1] + x[b][1]), 0.5 * (x[a][2] + x[b][2])])
        .collect()
}

/// The share of the length between the midpoints of the bend angle's two chords: a circular arc
/// turns by `ARC_SHARE` of its end-to-end angle between them.
const ARC_SHARE: f64 = 0.6;

/// The bend angle's two chords of the centreline, each the difference of two centreline points
/// (the midpoints of the long seams' nodes nearest to 0.1 L and 0.3 L, and to 0.7 L and 0.9 L), and
/// the plane it is measured in: the one normal to `axis` (1: across the actuator's axis, y for
/// +x, the bend out of the sheet's plane, positive toward +z, the top face; 2: z, in the plane,
/// positive toward the direction across).
#[derive(Debug, Clone, PartialEq)]
pub struct BendChords {
    /// Seam node pairs of the four centreline points, in chord order.
    pub points: [(usize, usize); 4],
    pub axis: usize,
    /// The directions of a chord's two components: the actuator's axis, and the bend plane's
    /// other direction (the sheet's normal for a bend about the axis across, the direction
    /// across for one about the normal).
    pub plane: [[f64; 3]; 2],
}

impl BendChords {
    pub fn of(mesh: &Mesh, axis: usize) -> Self {
        let (near, far) = (&mesh.sets.near_edge, &mesh.sets.far_edge);
        let frame = mesh.sets.frame;
        let x = |i: usize| frame.along(mesh.nodes[near[i]]);
        let (x0, x1) = (x(0), x(near.len() - 1));
        let at = |share: f64| {
            let want = x0 + share * (x1 - x0);
            let i = (0..near.len()).min_by(|&a, &b| (x(a) - want).abs().total_cmp(&(x(b) - want).abs())).unwrap_or(0);
            (near[i], far[i])
        };
        let other = if axis == 1 { [0.0, 0.0, 1.0] } else { frame.across3() };
        BendChords { points: [at(0.1), at(0.3), at(0.7), at(0.9)], axis, plane: [frame.along3(), other] }
    }

    /// The chord's components in the bend plane (along the actuator's axis, and the other).
    fn chord(&self, x: &[[f64; 3]], k: usize) -> [f64; 2] {
        let ((a0, b0), (a1, b1)) = (self.points[2 * k], self.points[2 * k + 1]);
        let d: [f64; 3] = std::array::from_fn(|c| 0.5 * (x[a1][c] + x[b1][c] - x[a0][c] - x[b0][c]));
        let on = |e: [f64; 3]| d[0] * e[0] + d[1] * e[1] + d[2] * e[2];
        [on(self.plane[0]), on(self.plane[1])]
    }

    /// The bend angle, radians.
    pub fn angle(&self, x: &[[f64; 3]]) -> f64 {
        let (u, v) = (self.chord(x, 0), self.chord(x, 1));
        // the turn from u to v, in (-pi, pi]
        let turn = (u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1]);
        turn / ARC_SHARE
    }

    /// d angle / dx, as (node, component, coefficient).
    pub fn gradient(&self, x: &[[f64; 3]]) -> Vec<(usize, usize, f64)> {
        let [e, q] = self.plane;
        let mut out = Vec::with_capacity(24);
        for (k, sign) in [(0usize, -1.0), (1, 1.0)] {
            // d atan2(c_q, c_x) = (-c_q, c_x) / |c|^2 . dc
            let c = self.chord(x, k);
            let n2 = (c[0] * c[0] + c[1] * c[1]).max(1e-300);
            let (gx, gq) = (sign * -c[1] / n2 / ARC_SHARE, sign * c[0] / n2 / ARC_SHARE);
            let ((a0, b0), (a1, b1)) = (self.points[2 * k], self.points[2 * k + 1]);
            for (node, s) in [(a0, -0.5), (b0, -0.5), (a1, 0.5), (b1, 0.5)] {
                for c in (0..3).filter(|&c| e[c] != 0.0 || q[c] != 0.0) {
                    out.push((node, c, s * (gx * e[c] + gq * q[c])));
                }
            }
        }
        out
    }
}

/// Tangent angles (radians, unwrapped) of a polyline in its best-fit plane, measured from the
/// frame's axis.
fn plane_angles(pts: &[[f64; 3]], frame: &crate::mesh::Frame) -> Vec<f64> {
    let n = pts.len();
    let c = centroid(pts, &(0..n).collect::<Vec<_>>());
    // the best-fit plane: the two principal directions of the covariance
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for p in pts {
        let d = nalgebra::Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    if eig.eigenvalues[idx[1]] <= 1e-18 * eig.eigenvalues[idx[0]].max(1e-300) {
        // a straight centreline: no plane, no turning
        return vec![0.0; n.saturating_sub(1)];
    }
    let col = |k: usize| [eig.eigenvectors[(0, k)], eig.eigenvectors[(1, k)], eig.eigenvectors[(2, k)]];
    let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let mut e1 = col(idx[0]);
    // orient e1 along the axis so angles are measured consistently
    if dot(e1, frame.along3()) < 0.0 {
        e1 = e1.map(|v| -v);
    }
    let mut e2 = col(idx[1]);
    // a fixed sign: the bending plane's second axis points up (+z), or across the axis for an
    // in-plane bend
    let across = dot(e2, frame.across3());
    let key = if e2[2].abs() > across.abs() { e2[2] } else { across };
    if key < 0.0 {
        e2 = e2.map(|v| -v);
    }
    let mut out = Vec::new();
    let mut prev: Option<f64> = None;
    for w in pts.windows(2) {
        let t = [w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]];
        let mut a = (t[0] * e2[0] + t[1] * e2[1] + t[2] * e2[2]).atan2(t[0] * e1[0] + t[1] * e1[1] + t[2] * e1[2]);
        if let Some(p) = prev {
            while a - p > std::f64::consts::PI {
                a -= std::f64::consts::TAU;
            }
            while a - p < -std::f64::consts::PI {
                a += std::f64::consts::TAU;
            }
        }
        prev = Some(a);
        out.push(a);
    }
    out
}

/// Computes the measures of state `x` (the `sets` of `mesh` must be a pillow's).
pub fn measure(mesh: &Mesh, x: &[[f64; 3]], p_kpa: f64, volume: f64) -> Measures {
    let s = &mesh.sets;
    let (a, b) = (centroid(x, &s.start_edge), centroid(x, &s.end_edge));
    let end_distance = dist(a, b);
    // the flat length: the same distance between the ends' centroids on the flat sheet
    let length = dist(centroid(&mesh.nodes, &s.start_edge), centroid(&mesh.nodes, &s.end_edge));
    let mid = s.centre_top.len() / 2;
    let height = if s.centre_bottom.is_empty() { 0.0 } else { dist(x[s.centre_top[mid]], x[s.centre_bottom[mid]]) };
    // twist: the free end's seam about the axis (start -> end centroid)
    let (e0, e1) = (x[s.end_edge[0]], x[*s.end_edge.last().expect("non-empty")]);
    let axis = {
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-300);
        d.map(|v| v / l)
    };
    let v = [e1[0] - e0[0], e1[1] - e0[1], e1[2] - e0[2]];
    // project onto the plane normal to the axis; the reference direction is y projected likewise
    let proj = |u: [f64; 3]| {
        let d = u[0] * axis[0] + u[1] * axis[1] + u[2] * axis[2];
        [u[0] - d * axis[0], u[1] - d * axis[1], u[2] - d * axis[2]]
    };
    let (vp, yp) = (proj(v), proj(s.frame.across3()));
    let cr = [yp[1] * vp[2] - yp[2] * vp[1], yp[2] * vp[0] - yp[0] * vp[2], yp[0] * vp[1] - yp[1] * vp[0]];
    let sin = cr[0] * axis[0] + cr[1] * axis[1] + cr[2] * axis[2];
    let cos = vp[0] * yp[0] + vp[1] * yp[1] + vp[2] * yp[2];
    let twist = sin.atan2(cos).to_degrees();
    let cl = centreline(mesh, x);
    let ang = plane_angles(&cl, &s.frame);
    // curvature sign along the centreline (smoothed over 3 segments), ignoring the noise floor
    let curv: Vec<f64> = ang.windows(2).map(|w| w[1] - w[0]).collect();
    let smooth: Vec<f64> =
        (0..curv.len()).map(|i| curv[i.saturating_sub(1)..(i + 2).min(curv.len())].iter().sum::<f64>()).collect();
    let floor = 1e-3 * smooth.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    let mut inflection = None;
    let mut last_sign = 0.0;
    for (i, c) in smooth.iter().enumerate() {
        if c.abs() <= floor {
            continue;
        }
        let sg = c.signum();
        if last_sign != 0.0 && sg != last_sign {
            inflection = Some((ang[i] - ang[0]).to_degrees());
            break;
        }
        last_sign = sg;
    }
    let turn = ang.last().zip(ang.first()).map(|(l, f)| (l - f).to_degrees()).unwrap_or(0.0);
    Measures {
        p_kpa,
        end_distance_mm: end_distance,
        axial_shortening_mm: length - end_distance,
        inflation_height_mm: height,
        twist_deg: twist,
        inflection_angle_deg: inflection,
        end_tangent_turn_deg: turn,
        bend_angle_deg: BendChords::of(mesh, 1).angle(x).to_degrees(),
        volume_mm3: volume,
        max_strain: max_strain(mesh, x),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::RectMm;

    fn arc(mesh: &Mesh, radius: f64, axis: usize) -> Vec<[f64; 3]> {
        let q = 3 - axis;
        mesh.nodes
            .iter()
            .map(|n| {
                let a = n[0] / radius;
                let mut p = *n;
                p[0] = radius * a.sin();
                p[q] += radius * (1.0 - a.cos());
                p
            })
            .collect()
    }

    #[test]
    fn the_bend_angle_of_a_circular_arc_is_its_turn_and_its_gradient_matches_finite_differences() {
        let mesh = Mesh::pillow(100.0, 20.0, 5.0, &RectMm { x0: 5.0, y0: 5.0, x1: 95.0, y1: 15.0 }, None);
        for (axis, turn_deg) in [(1, 90.0), (1, -40.0), (2, 25.0), (1, 200.0)] {
            let radius = 100.0 / f64::to_radians(turn_deg);
            let x = arc(&mesh, radius, axis);
            let chords = BendChords::of(&mesh, axis);
            let got = chords.angle(&x).to_degrees();
            assert!((got - turn_deg).abs() < 1e-9, "{got} for an arc of {turn_deg} about axis {axis}");
            let g = chords.gradient(&x);
            let mut dense = vec![[0.0; 3]; x.len()];
            for &(n, c, v) in &g {
                dense[n][c] += v;
            }
            for &(n, c, _) in &g {
                let h = 1e-6;
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[n][c] += h;
                xm[n][c] -= h;
                let fd = (chords.angle(&xp) - chords.angle(&xm)) / (2.0 * h);
                assert!((fd - dense[n][c]).abs() < 1e-7, "node {n} comp {c}: {fd} vs {}", dense[n][c]);
            }
        }
        // a flat sheet does not bend; the measure sees it as the full pillow's measure does
        let flat = mesh.nodes.clone();
        assert_eq!(BendChords::of(&mesh, 1).angle(&flat), 0.0);
        let m = measure(&mesh, &arc(&mesh, 100.0 / 1.0, 1), 10.0, 0.0);
        assert!((m.bend_angle_deg - 1f64.to_degrees()).abs() < 1e-9, "{m:?}");
    }
}
