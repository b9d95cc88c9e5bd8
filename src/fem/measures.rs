//! The paper's measures of an inflated actuator, from the pillow mesh's node sets:
//!
//! * **end distance** (C-bend, Fig. 4): the distance between the centroids of the two end seams;
//! * **bending angle at the first inflection** (S-bend, Fig. 5): along the centreline (midpoints
//!   of the two long seams) the tangent angle in the best-fit plane of the centreline, at the
//!   first sign change of the curvature, measured from the tangent at the start;
//! * **twist angle** (twisting, Fig. 6): the rotation about the actuator's axis of the free end's
//!   seam (the vector from its y = 0 corner to its y = W corner), in degrees, counter-clockwise
//!   about +x;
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

/// Tangent angles (radians, unwrapped) of a polyline in its best-fit plane.
fn plane_angles(pts: &[[f64; 3]]) -> Vec<f64> {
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
    let mut e1 = col(idx[0]);
    // orient e1 along +x so angles are measured consistently
    if e1[0] < 0.0 {
        e1 = e1.map(|v| -v);
    }
    let mut e2 = col(idx[1]);
    // a fixed sign: the bending plane's second axis points up (+z), or across (+y) for an
    // in-plane bend
    let key = if e2[2].abs() > e2[1].abs() { e2[2] } else { e2[1] };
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
    let length = mesh.nodes[s.end_edge[0]][0] - mesh.nodes[s.start_edge[0]][0];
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
    let (vp, yp) = (proj(v), proj([0.0, 1.0, 0.0]));
    let cr = [yp[1] * vp[2] - yp[2] * vp[1], yp[2] * vp[0] - yp[0] * vp[2], yp[0] * vp[1] - yp[1] * vp[0]];
    let sin = cr[0] * axis[0] + cr[1] * axis[1] + cr[2] * axis[2];
    let cos = vp[0] * yp[0] + vp[1] * yp[1] + vp[2] * yp[2];
    let twist = sin.atan2(cos).to_degrees();
    let cl = centreline(mesh, x);
    let ang = plane_angles(&cl);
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
        volume_mm3: volume,
        max_strain: max_strain(mesh, x),
    }
}
