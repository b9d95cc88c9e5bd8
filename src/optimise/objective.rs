//! Objectives as sums of squares of linear functionals of the inflated positions.
//!
//! Every objective of the paper is (or is written here as) a least-squares distance
//!
//! ```text
//! J(x) = 1/2 sum_i w_i (l_i . x - t_i)^2 / s^2
//! ```
//!
//! where each `l_i` is a sparse combination of nodal coordinates, `t_i` its target and `s` a
//! length scale of the objective (so that J is dimensionless and about 1 for an unmet target):
//!
//! * **C-bend**: the three components of `c_end - c_start` (the centroids of the two end seams)
//!   with target 0, scale L: the end edges brought together. The half square is used instead of
//!   the paper's plain norm, which is not differentiable at zero.
//! * **S-bend**: along the deflection axis n, the centreline points at L/3 and 2L/3 deflected by
//!   `+delta` and `-delta` from the start centroid, the end centroid by 0; scale `delta`.
//! * **Twist**: the two corners of the free end's seam moved, in the plane across the actuator's
//!   axis (y-z on a sheet along x, [`crate::mesh::Frame`]), to their
//!   positions turned by the wanted angle about the axis through the end's centre
//!   (x is left free: the end shortens as it likes); scale W / 2.
//! * **Targets**: each chosen node's displacement components, weighted; scale 1 mm.
//!
//! Because each term is linear in x, `dJ/dx = sum_i w_i r_i l_i / s^2` is exact and cheap.
//!
//! One objective is not linear in x: **bend**, the bend angle about a stated axis
//! ([`crate::fem::measures::BendChords`]: the turn between two chords of the centreline, away
//! from the end caps), `J = 1/2 ((theta - theta_t) / theta_t)^2`, 0.5 for the flat sheet. It
//! asks for the bend itself, where the C-bend's end gap is met by shortening as well: a 300 mm
//! pillow bent uniformly by 27 degrees closes its gap by less than 1 % of its length.

use crate::fem::measures::BendChords;
use crate::mesh::Mesh;
use crate::scene::{ObjectiveKind, OptimisationSettings};

/// One linear functional `l . x` with its target and weight.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// (node, component, coefficient).
    pub coefficients: Vec<(usize, usize, f64)>,
    pub target: f64,
    pub weight: f64,
    /// What the term measures, for reports.
    pub label: String,
}

/// A bend angle with its target: `1/2 w ((theta - target) / scale)^2`, radians.
#[derive(Debug, Clone, PartialEq)]
pub struct AngleTerm {
    pub chords: BendChords,
    pub target: f64,
    pub scale: f64,
    pub weight: f64,
    pub label: String,
}

/// A least-squares objective.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    pub terms: Vec<Term>,
    /// Length scale s, mm.
    pub scale: f64,
    /// Bend angles (the `bend` objective).
    pub angles: Vec<AngleTerm>,
}

fn mean_of(nodes: &[usize], comp: usize, sign: f64) -> Vec<(usize, usize, f64)> {
    let w = sign / nodes.len() as f64;
    nodes.iter().map(|&n| (n, comp, w)).collect()
}

/// The mean of `nodes` along the direction `e` (its zero components left out).
fn mean_along(nodes: &[usize], e: [f64; 3], sign: f64) -> Vec<(usize, usize, f64)> {
    let w = sign / nodes.len() as f64;
    nodes.iter().flat_map(|&n| (0..3).filter(move |&c| e[c] != 0.0).map(move |c| (n, c, w * e[c]))).collect()
}

/// The node nearest to the sheet point (x, y) among `candidates`.
fn nearest(mesh: &Mesh, candidates: impl Iterator<Item = usize>, x: f64, y: f64) -> Option<usize> {
    candidates.min_by(|&a, &b| {
        let d = |k: usize| (mesh.nodes[k][0] - x).powi(2) + (mesh.nodes[k][1] - y).powi(2);
        d(a).total_cmp(&d(b))
    })
}

/// The centreline point at `share` of the way along the centre line: the mean of the top and
/// bottom centre nodes nearest to it.
fn centre_point(mesh: &Mesh, share: f64) -> Vec<usize> {
    let s = &mesh.sets;
    let f = s.frame;
    let (a0, a1) = (f.along(mesh.nodes[s.centre_top[0]]), f.along(mesh.nodes[*s.centre_top.last().unwrap_or(&0)]));
    let want = a0 + share * (a1 - a0);
    let pick = |set: &[usize]| {
        let across = f.across(mesh.nodes[set[0]]);
        set.iter().copied().min_by(|&a, &b| {
            let d = |k: usize| (f.along(mesh.nodes[k]) - want).powi(2) + (f.across(mesh.nodes[k]) - across).powi(2);
            d(a).total_cmp(&d(b))
        })
    };
    let mut out: Vec<usize> = [pick(&s.centre_top), pick(&s.centre_bottom)].into_iter().flatten().collect();
    out.dedup();
    out
}

impl Objective {
    /// The scene's objective on the pillow mesh (a target point picks the nearest node of its
    /// face; seam nodes belong to both faces).
    pub fn of(settings: &OptimisationSettings, mesh: &Mesh, length: f64) -> Self {
        let s = &mesh.sets;
        let term = |coefficients, target, label: String| Term { coefficients, target, weight: 1.0, label };
        match settings.objective {
            ObjectiveKind::CBend => Objective {
                terms: (0..3)
                    .map(|c| {
                        let mut l = mean_of(&s.end_edge, c, 1.0);
                        l.extend(mean_of(&s.start_edge, c, -1.0));
                        term(l, 0.0, format!("end gap {}", ["x", "y", "z"][c]))
                    })
                    .collect(),
                scale: length,
                angles: Vec::new(),
            },
            ObjectiveKind::Bend => {
                let target = settings.bend_deg.to_radians();
                Objective {
                    terms: Vec::new(),
                    scale: 1.0,
                    angles: vec![AngleTerm {
                        chords: BendChords::of(mesh, settings.bend_axis.index()),
                        target,
                        scale: target.abs().max(1e-6),
                        weight: 1.0,
                        label: format!("bend about {}", ["x", "y", "z"][settings.bend_axis.index()]),
                    }],
                }
            }
            ObjectiveKind::SBend => {
                let delta = settings.deflection_mm.unwrap_or(0.1 * length);
                let e = match settings.deflection_axis.index() {
                    0 => s.frame.along3(),
                    1 => s.frame.across3(),
                    _ => [0.0, 0.0, 1.0],
                };
                let defl = |nodes: &[usize], target: f64, label: &str| {
                    let mut l = mean_along(nodes, e, 1.0);
                    l.extend(mean_along(&s.start_edge, e, -1.0));
                    term(l, target, label.to_string())
                };
                Objective {
                    terms: vec![
                        defl(&centre_point(mesh, 1.0 / 3.0), delta, "deflection at L/3"),
                        defl(&centre_point(mesh, 2.0 / 3.0), -delta, "deflection at 2L/3"),
                        defl(&s.end_edge, 0.0, "deflection of the end"),
                    ],
                    scale: delta,
                    angles: Vec::new(),
                }
            }
            ObjectiveKind::Twist => {
                let phi = settings.twist_deg.to_radians();
                let (a, b) = (s.end_edge[0], *s.end_edge.last().expect("non-empty edge"));
                // across the axis (y on a sheet of length and width): corner a at y = 0 turns
                // to (W/2 - W/2 cos phi, -W/2 sin phi), b symmetrically
                let (f, across) = (s.frame, s.frame.across3());
                let (ya, yb) = (f.across(mesh.nodes[a]), f.across(mesh.nodes[b]));
                let (centre, half) = (0.5 * (ya + yb), 0.5 * (yb - ya));
                let mut terms = Vec::new();
                for (node, sign, name) in [(a, -1.0, "near"), (b, 1.0, "far")] {
                    let l = mean_along(&[node], across, 1.0);
                    terms.push(term(l, centre + sign * half * phi.cos(), format!("{name} corner across")));
                    terms.push(term(vec![(node, 2, 1.0)], sign * half * phi.sin(), format!("{name} corner z")));
                }
                Objective { terms, scale: half, angles: Vec::new() }
            }
            ObjectiveKind::Targets => {
                let mut terms = Vec::new();
                let faces = mesh.node_faces();
                let faces = &faces;
                let of_face = |f: Option<crate::field::Face>| (0..faces.len()).filter(move |&k| faces[k] == f);
                for (i, t) in settings.targets.iter().enumerate() {
                    let candidates: Vec<usize> = match t.face {
                        crate::field::Face::Top => {
                            (0..faces.len()).filter(|&k| faces[k] != Some(crate::field::Face::Bottom)).collect()
                        }
                        crate::field::Face::Bottom => of_face(Some(t.face)).chain(of_face(None)).collect(),
                    };
                    let Some(n) = nearest(mesh, candidates.into_iter(), t.at_mm[0], t.at_mm[1]) else { continue };
                    for c in 0..3 {
                        if t.weights[c] > 0.0 {
                            terms.push(Term {
                                coefficients: vec![(n, c, 1.0)],
                                target: mesh.nodes[n][c] + t.displacement_mm[c],
                                weight: t.weights[c],
                                label: format!("target {i} {}", ["x", "y", "z"][c]),
                            });
                        }
                    }
                }
                Objective { terms, scale: 1.0, angles: Vec::new() }
            }
        }
    }

    /// The value of each term's functional at `x`.
    pub fn functionals(&self, x: &[[f64; 3]]) -> Vec<f64> {
        self.terms.iter().map(|t| t.coefficients.iter().map(|&(n, c, k)| k * x[n][c]).sum()).collect()
    }

    /// J at `x`.
    pub fn value(&self, x: &[[f64; 3]]) -> f64 {
        let s2 = self.scale * self.scale;
        let linear: f64 =
            self.terms.iter().zip(self.functionals(x)).map(|(t, l)| 0.5 * t.weight * (l - t.target).powi(2) / s2).sum();
        let angles: f64 =
            self.angles.iter().map(|a| 0.5 * a.weight * ((a.chords.angle(x) - a.target) / a.scale).powi(2)).sum();
        linear + angles
    }

    /// dJ/dx per node and component.
    pub fn gradient(&self, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let s2 = self.scale * self.scale;
        let mut g = vec![[0.0; 3]; x.len()];
        for (t, l) in self.terms.iter().zip(self.functionals(x)) {
            let r = t.weight * (l - t.target) / s2;
            for &(n, c, k) in &t.coefficients {
                g[n][c] += r * k;
            }
        }
        for a in &self.angles {
            let r = a.weight * (a.chords.angle(x) - a.target) / (a.scale * a.scale);
            for (n, c, k) in a.chords.gradient(x) {
                g[n][c] += r * k;
            }
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::RectMm;

    #[test]
    fn the_gradient_matches_finite_differences_and_the_c_bend_measures_the_gap() {
        let mesh = Mesh::pillow(100.0, 20.0, 5.0, &RectMm { x0: 5.0, y0: 5.0, x1: 95.0, y1: 15.0 }, None);
        for kind in [
            ObjectiveKind::CBend,
            ObjectiveKind::SBend,
            ObjectiveKind::Twist,
            ObjectiveKind::Targets,
            ObjectiveKind::Bend,
        ] {
            let mut s = OptimisationSettings { objective: kind, ..Default::default() };
            s.targets.push(crate::scene::TargetPoint {
                at_mm: [50.0, 10.0],
                face: crate::field::Face::Bottom,
                displacement_mm: [0.0, 0.0, -5.0],
                weights: [0.0, 1.0, 1.0],
            });
            let o = Objective::of(&s, &mesh, 100.0);
            assert!(!o.terms.is_empty() || !o.angles.is_empty(), "{kind:?}");
            let x: Vec<[f64; 3]> =
                mesh.nodes.iter().map(|p| [p[0] * 0.9, p[1] + 0.01 * p[0], 3.0 * (p[0] / 30.0).sin()]).collect();
            let g = o.gradient(&x);
            let h = 1e-5;
            let chord_node = mesh.sets.far_edge[mesh.sets.far_edge.len() / 4];
            for n in [0, 7, mesh.nodes.len() - 1, mesh.sets.end_edge[0], chord_node, mesh.sets.near_edge[2]] {
                for c in 0..3 {
                    let mut xp = x.clone();
                    xp[n][c] += h;
                    let mut xm = x.clone();
                    xm[n][c] -= h;
                    let fd = (o.value(&xp) - o.value(&xm)) / (2.0 * h);
                    assert!((fd - g[n][c]).abs() < 1e-8 * (1.0 + fd.abs()), "{kind:?} {n} {c}: {fd} vs {}", g[n][c]);
                }
            }
        }
        let o = Objective::of(&OptimisationSettings::default(), &mesh, 100.0);
        // the flat sheet: the gap is the length, J = 1/2
        assert!((o.value(&mesh.nodes) - 0.5).abs() < 1e-12);
        // the bend: J = 1/2 flat, 0 at the wanted bend
        let s = OptimisationSettings { objective: ObjectiveKind::Bend, bend_deg: 60.0, ..Default::default() };
        let o = Objective::of(&s, &mesh, 100.0);
        assert!((o.value(&mesh.nodes) - 0.5).abs() < 1e-12);
        let r = 100.0 / 60f64.to_radians();
        let bent: Vec<[f64; 3]> =
            mesh.nodes.iter().map(|p| [r * (p[0] / r).sin(), p[1], r * (1.0 - (p[0] / r).cos())]).collect();
        assert!(o.value(&bent) < 1e-20, "{}", o.value(&bent));
    }
}
