//! The clamp's hinge: the rigid turn of the pillow about the edge of a clamped strip, taken
//! exactly in each Newton step.
//!
//! A pillow clamped across its start (`clamped-start`) is held by a strip whose inner edge is a
//! straight line of fixed nodes. Turning everything beyond that line rigidly about it strains no
//! triangle (every node off the line keeps its distance from every other, and the nodes on the
//! line lie on the axis); only the faces' bending across the line resists it, and a fabric's
//! bending rigidity is small. Where the two faces differ at the clamp (a texture's patches on one
//! face and the bare base on the other) their bending moments there do not balance until the
//! pillow has turned far about the line: on `samples/twist-stripes.toml`'s texture at 34 kPa by
//! 85 degrees (BENCHMARKS.md, "The clamp's hinge").
//!
//! Newton's step moves nodes along straight lines, so a turn of the pillow becomes a stretch of
//! it: the full step raises the energy, the line search cuts it to a tenth, and the solve creeps
//! about the hinge a fraction of a degree per iteration for thousands of iterations. Each step is
//! therefore split: its projection `theta t` onto the hinge's rotation field `t = w x (x - c)`
//! (least squares over the free nodes) is applied as the exact rotation by `theta` about the axis,
//! the rest as a translation before it. Near equilibrium `theta` vanishes and the step is
//! Newton's to second order, so the quadratic convergence stays.
//!
//! The hinge exists only where the fixed nodes next to free ones lie along a line (to within
//! [`MAX_OFFSET`]) and every other node is entirely free; otherwise (a 3-2-1 support, a clamp
//! edge that is not straight) there is none and the step is Newton's own.
//!
//! Beyond the hinge a clamped pillow also twists as a whole, each cross-section by more the
//! farther it is from the clamp; [`Twist`] takes that part of a step as exact rotations in the
//! same way (selectable, `SolverSettings::twist`).

use super::{cross, dot};

/// The largest turn about the hinge in one step, radians: the hinge's stiffness is the faces'
/// bending alone, so Newton's linear model of it asks for turns of whole revolutions; the
/// turn is limited like a trust region, the rest of the step taken in full.
pub const MAX_TURN: f64 = 0.2;

/// The largest root-mean-square distance of a clamp edge's nodes from their line, as a share of
/// its length, for the edge to be taken as a hinge.
pub const MAX_OFFSET: f64 = 0.05;

/// The line of fixed nodes a clamped strip turns about, and the nodes that turn.
#[derive(Debug, Clone)]
pub(super) struct Hinge {
    /// Fixed nodes that share a triangle with a free node.
    line: Vec<usize>,
    /// Nodes whose three components are all free.
    turning: Vec<usize>,
}

/// The axis of a hinge in one state: a point on it and its unit direction.
#[derive(Debug, Clone, Copy)]
pub(super) struct Axis {
    c: [f64; 3],
    w: [f64; 3],
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The rotation field `s_k w x (x_k - c)` about `axis` at `x` over the free dofs, for each node
/// `k` with its share `s_k` (zero elsewhere).
fn rotation_field(
    axis: &Axis,
    nodes: impl Iterator<Item = (usize, f64)>,
    x: &[[f64; 3]],
    free: &[Option<usize>],
    nfree: usize,
) -> Vec<f64> {
    let mut t = vec![0.0; nfree];
    for (k, s) in nodes {
        let v = cross(axis.w, sub(x[k], axis.c));
        for i in 0..3 {
            if let Some(d) = free[3 * k + i] {
                t[d] = s * v[i];
            }
        }
    }
    t
}

/// Turns each node `k` (all three of its dofs free in `u`) about `axis` by `theta` times its
/// share `s_k` (radians, right-handed), in place.
fn rotate(axis: &Axis, theta: f64, nodes: impl Iterator<Item = (usize, f64)>, u: &mut [f64], free: &[Option<usize>]) {
    for (k, share) in nodes {
        let (Some(i0), Some(i1), Some(i2)) = (free[3 * k], free[3 * k + 1], free[3 * k + 2]) else { continue };
        let (s, c) = (share * theta).sin_cos();
        let r = sub([u[i0], u[i1], u[i2]], axis.c);
        // Rodrigues: r cos + (w x r) sin + w (w . r)(1 - cos)
        let (wr, wd) = (cross(axis.w, r), dot(axis.w, r) * (1.0 - c));
        let p: [f64; 3] = std::array::from_fn(|i| axis.c[i] + r[i] * c + wr[i] * s + axis.w[i] * wd);
        (u[i0], u[i1], u[i2]) = (p[0], p[1], p[2]);
    }
}

impl Hinge {
    /// The hinge of a mesh with the free dofs `free` (3 per node), if its supports make one.
    pub(super) fn detect(tris: &[[usize; 3]], nodes: &[[f64; 3]], free: &[Option<usize>]) -> Option<Hinge> {
        let n = nodes.len();
        let free_count = |k: usize| (0..3).filter(|&i| free[3 * k + i].is_some()).count();
        if (0..n).any(|k| !matches!(free_count(k), 0 | 3)) {
            return None;
        }
        let mut on_line = vec![false; n];
        for t in tris {
            if t.iter().any(|&k| free_count(k) == 3) {
                for &k in t {
                    if free_count(k) == 0 {
                        on_line[k] = true;
                    }
                }
            }
        }
        let line: Vec<usize> = (0..n).filter(|&k| on_line[k]).collect();
        let turning: Vec<usize> = (0..n).filter(|&k| free_count(k) == 3).collect();
        let hinge = Hinge { line, turning };
        hinge.axis(nodes).map(|_| hinge)
    }

    /// The least-squares line through the line's nodes at positions `x` (the principal axis of
    /// their spread), or None when they are fewer than two, coincide, or lie farther than
    /// [`MAX_OFFSET`] of the line's length from it (root mean square): a refined mesh's clamp edge
    /// is a straight line only to within its triangles' size, and the turn about the line is
    /// then nearly rigid, which is all the split step needs (the line search judges each step).
    pub(super) fn axis(&self, x: &[[f64; 3]]) -> Option<Axis> {
        let n = self.line.len();
        if n < 2 {
            return None;
        }
        let c: [f64; 3] = std::array::from_fn(|i| self.line.iter().map(|&k| x[k][i]).sum::<f64>() / n as f64);
        let mut m = [[0.0; 3]; 3];
        for &k in &self.line {
            let r = sub(x[k], c);
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] += r[i] * r[j];
                }
            }
        }
        // the principal direction by power iteration from the farthest node's direction
        let far =
            self.line.iter().map(|&k| sub(x[k], c)).fold([0.0; 3], |b, r| if dot(r, r) > dot(b, b) { r } else { b });
        let mut w = far;
        for _ in 0..100 {
            let v: [f64; 3] = std::array::from_fn(|i| dot(m[i], w));
            let l = dot(v, v).sqrt();
            if !(l > 0.0) || !l.is_finite() {
                return None;
            }
            w = v.map(|a| a / l);
        }
        let (lo, hi) = self
            .line
            .iter()
            .map(|&k| dot(sub(x[k], c), w))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| (a.min(t), b.max(t)));
        let len = hi - lo;
        let off2: f64 = self
            .line
            .iter()
            .map(|&k| {
                let r = cross(w, sub(x[k], c));
                dot(r, r)
            })
            .sum::<f64>()
            / n as f64;
        (len > 0.0 && off2.sqrt() <= MAX_OFFSET * len).then_some(Axis { c, w })
    }

    /// The hinge's rotation field at `x` over the free dofs: `w x (x - c)` at each turning node.
    pub(super) fn field(&self, axis: &Axis, x: &[[f64; 3]], free: &[Option<usize>], nfree: usize) -> Vec<f64> {
        rotation_field(axis, self.turning.iter().map(|&k| (k, 1.0)), x, free, nfree)
    }

    /// Turns the turning nodes of the free dofs `u` by `theta` (radians, right-handed about the
    /// axis), in place.
    pub(super) fn turn(&self, axis: &Axis, theta: f64, u: &mut [f64], free: &[Option<usize>]) {
        rotate(axis, theta, self.turning.iter().map(|&k| (k, 1.0)), u, free);
    }
}

/// The pillow's progressive twist beyond a clamp: each turning node turned about the line from
/// the clamp's edge to the free end by the twist times its share of the distance from the clamp
/// (its reference distance from the hinge's line over the farthest node's).
///
/// A clamped textured pillow twists, and bends sideways, as a whole: on
/// `samples/twist-stripes.toml`'s texture at 34 kPa the slow phase of Newton's solve is 25
/// steps in one direction, half of each step's squared length this twist (BENCHMARKS.md, "The
/// pillow's twist as a rotation"). A straight step turns each cross-section by a tangent, not
/// an arc, and so stretches it in proportion to the square of the turn: the line search then
/// holds the twist to a degree or two per step. As with the hinge, each step's projection onto
/// the twist's field `s_k w x (x_k - c)` (least squares over the turning nodes, after the
/// hinge's turn is taken out) is taken as the exact rotations, the rest as a translation
/// before them. Near equilibrium the projection vanishes and the step is Newton's to second
/// order.
#[derive(Debug, Clone)]
pub(super) struct Twist {
    /// Each turning node with its share of the twist, in `[0, 1]`.
    share: Vec<(usize, f64)>,
    /// The turning nodes farthest from the clamp (a share above [`Twist::END`]): the free end.
    end: Vec<usize>,
}

impl Twist {
    /// Shares above this mark the free end whose centre the twist's axis runs to.
    const END: f64 = 0.99;

    /// The twist of a model with the clamp's `hinge`, from the reference positions `nodes`.
    pub(super) fn of(hinge: &Hinge, nodes: &[[f64; 3]]) -> Option<Twist> {
        let axis = hinge.axis(nodes)?;
        let dist = |k: usize| {
            let r = cross(axis.w, sub(nodes[k], axis.c));
            dot(r, r).sqrt()
        };
        let far = hinge.turning.iter().map(|&k| dist(k)).fold(0.0f64, f64::max);
        if far.is_nan() || far <= 0.0 {
            return None;
        }
        let share: Vec<(usize, f64)> = hinge.turning.iter().map(|&k| (k, dist(k) / far)).collect();
        let end: Vec<usize> = share.iter().filter(|(_, s)| *s > Self::END).map(|&(k, _)| k).collect();
        (!end.is_empty()).then_some(Twist { share, end })
    }

    /// The twist's axis at `x`: from the middle of the hinge's line (`hinge_axis.c`) to the centre
    /// of the free end's nodes.
    pub(super) fn axis(&self, hinge_axis: &Axis, x: &[[f64; 3]]) -> Option<Axis> {
        let n = self.end.len() as f64;
        let e: [f64; 3] = std::array::from_fn(|i| self.end.iter().map(|&k| x[k][i]).sum::<f64>() / n);
        let d = sub(e, hinge_axis.c);
        let l = dot(d, d).sqrt();
        (l > 0.0 && l.is_finite()).then(|| Axis { c: hinge_axis.c, w: d.map(|v| v / l) })
    }

    /// The twist's field at `x` over the free dofs: `s_k w x (x_k - c)` at each turning node.
    pub(super) fn field(&self, axis: &Axis, x: &[[f64; 3]], free: &[Option<usize>], nfree: usize) -> Vec<f64> {
        rotation_field(axis, self.share.iter().copied(), x, free, nfree)
    }

    /// Twists the free dofs `u` by `theta` (radians at the free end, right-handed about the
    /// axis), in place: each turning node turned by its share of it.
    pub(super) fn turn(&self, axis: &Axis, theta: f64, u: &mut [f64], free: &[Option<usize>]) {
        rotate(axis, theta, self.share.iter().copied(), u, free);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A strip of two triangles per cell, nodes `3 i + j` at x = i = 0..=3, y = j = 0..=2, z = 0.
    fn strip() -> (Vec<[usize; 3]>, Vec<[f64; 3]>) {
        let nodes: Vec<[f64; 3]> = (0..4).flat_map(|i| (0..3).map(move |j| [i as f64, j as f64, 0.0])).collect();
        let tris = (0..3)
            .flat_map(|i| (0..2).map(move |j| 3 * i + j))
            .flat_map(|k| [[k, k + 3, k + 4], [k, k + 4, k + 1]])
            .collect();
        (tris, nodes)
    }

    /// The free dofs' values at the positions `nodes`.
    fn unknowns(nodes: &[[f64; 3]], free: &[Option<usize>]) -> Vec<f64> {
        (0..nodes.len() * 3).filter_map(|d| free[d].map(|_| nodes[d / 3][d % 3])).collect()
    }

    /// Node `k`'s position with the free dofs `u`, the rest where `nodes` holds them.
    fn position(nodes: &[[f64; 3]], free: &[Option<usize>], u: &[f64], k: usize) -> [f64; 3] {
        std::array::from_fn(|i| free[3 * k + i].map(|d| u[d]).unwrap_or(nodes[k][i]))
    }

    fn free_of(n: usize, fixed: &[usize], partial: &[(usize, usize)]) -> (Vec<Option<usize>>, usize) {
        let mut free = vec![Some(0); 3 * n];
        for &k in fixed {
            (0..3).for_each(|i| free[3 * k + i] = None);
        }
        for &(k, i) in partial {
            free[3 * k + i] = None;
        }
        let mut m = 0;
        for f in free.iter_mut().flatten() {
            *f = m;
            m += 1;
        }
        (free, m)
    }

    #[test]
    fn a_clamped_strip_turns_rigidly_about_its_clamp_edge() {
        let (tris, nodes) = strip();
        // clamp x <= 1: the line is the nodes at x = 1; nodes 0 to 2 share no triangle with a
        // free node
        let (free, m) = free_of(nodes.len(), &[0, 1, 2, 3, 4, 5], &[]);
        let h = Hinge::detect(&tris, &nodes, &free).expect("a straight clamp edge is a hinge");
        assert_eq!(h.line, vec![3, 4, 5]);
        let axis = h.axis(&nodes).expect("collinear");
        let mut u = unknowns(&nodes, &free);
        let u0 = u.clone();
        let theta = 0.7;
        h.turn(&axis, theta, &mut u, &free);
        let x = |u: &[f64], k: usize| position(&nodes, &free, u, k);
        // every distance between the line's and the free nodes is kept, and the far end has
        // turned by theta about the y axis
        for a in 3..nodes.len() {
            for b in 3..nodes.len() {
                let (d0, d1) = (sub(x(&u0, a), x(&u0, b)), sub(x(&u, a), x(&u, b)));
                assert!((dot(d0, d0).sqrt() - dot(d1, d1).sqrt()).abs() < 1e-12);
            }
        }
        let p = x(&u, 9);
        let angle = p[2].atan2(p[0] - 1.0).abs();
        assert!((angle - theta).abs() < 1e-12, "{angle}");
        // the field is the derivative of the turn at zero
        let t = h.field(&axis, &nodes, &free, m);
        let mut v = u0.clone();
        h.turn(&axis, 1e-6, &mut v, &free);
        for d in 0..m {
            assert!(((v[d] - u0[d]) / 1e-6 - t[d]).abs() < 1e-5, "dof {d}");
        }
    }

    #[test]
    fn no_hinge_without_a_straight_clamp_edge() {
        let (tris, mut nodes) = strip();
        // a 3-2-1 support fixes single components: no hinge
        let (free, _) = free_of(nodes.len(), &[0], &[(2, 2), (9, 1), (9, 2)]);
        assert!(Hinge::detect(&tris, &nodes, &free).is_none());
        // one fixed node next to free ones: no line
        let (free, _) = free_of(nodes.len(), &[0], &[]);
        assert!(Hinge::detect(&tris, &nodes, &free).is_none());
        // a bent clamp edge
        nodes[4][0] = 1.5;
        let (free, _) = free_of(nodes.len(), &[0, 1, 2, 3, 4, 5], &[]);
        assert!(Hinge::detect(&tris, &nodes, &free).is_none());
    }

    /// A 120 x 24 mm Dyneema-on-TPU pillow on a 4 mm mesh, clamped across its start (4 mm).
    fn clamped_pillow() -> crate::fem::pillow::PillowSpec {
        use crate::fem::pillow::{Boundary, PillowSpec};
        let materials = crate::scene::MaterialPreset::DyneemaTpu.materials();
        PillowSpec::preset(120.0, 24.0, 4.0, 4.0, Boundary::ClampedStart { length_mm: 4.0 }, materials)
    }

    /// A pillow clamped at its start whose faces differ there (fibres along the axis on the top
    /// face, the bare base below): its faces' bending moments at the clamp balance only after it
    /// has turned about the clamp's edge (and it bends like a C). The split step reaches the
    /// equilibrium the straight steps reach, in fewer iterations (32 against 64 here; the
    /// textured twisting pillows that turn by 85 degrees: BENCHMARKS.md, "The clamp's hinge").
    #[test]
    fn the_split_step_reaches_the_straight_steps_equilibrium_in_fewer_iterations() {
        use crate::fem::pillow::{FaceDesign, build};
        use crate::fem::{SolverSettings, measures::measure};
        use crate::field::{FaceField, Tensor2};
        use crate::progress::Silent;
        let sp = clamped_pillow();
        let field = FaceField::Uniform(Tensor2::from_angle(0.0, 0.9));
        let top = FaceDesign::Continuous { field: &field, vf: 0.5 };
        let p = 40.0;
        let run = |hinge: bool| {
            let (mut m, start) = build(&sp, &top, &FaceDesign::Bare).unwrap();
            assert!(m.hinge.is_some(), "the clamp's edge is a hinge");
            let s = SolverSettings { hinge, ..Default::default() };
            let (eq, rep) = m.solve(&[p], &s, &start, &Silent).map_err(|e| e.0).unwrap();
            let x = &eq[0].x;
            // the end seam's centroid seen from the clamp's edge, about y
            let e = &m.mesh.sets.end_edge;
            let c: [f64; 3] = std::array::from_fn(|i| e.iter().map(|&k| x[k][i]).sum::<f64>() / e.len() as f64);
            (measure(&m.mesh, x, p, eq[0].volume), c[2].atan2(c[0] - 4.0).to_degrees(), rep)
        };
        let (split, turn, srep) = run(true);
        let (straight, turn0, rep0) = run(false);
        assert!(turn.abs() > 2.0, "the pillow turns about the clamp: {turn} deg");
        // the same equilibrium to the solver's tolerance (measured 2.7e-6 deg apart)
        assert!((turn - turn0).abs() < 1e-5, "{turn} against {turn0}");
        for (a, b) in [
            (split.inflation_height_mm, straight.inflation_height_mm),
            (split.end_distance_mm, straight.end_distance_mm),
            (split.bend_angle_deg, straight.bend_angle_deg),
        ] {
            assert!((a - b).abs() < 1e-6 * b.abs().max(1.0), "{split:?} against {straight:?}");
        }
        assert!(srep.hinge_steps > 0 && rep0.hinge_steps == 0, "{srep:?}");
        // at most half
        assert!(
            2 * srep.newton_iterations <= rep0.newton_iterations,
            "{} against {}",
            srep.newton_iterations,
            rep0.newton_iterations
        );
    }

    #[test]
    fn the_twist_turns_each_node_by_its_share_about_the_line_to_the_free_end() -> Result<(), String> {
        let (tris, nodes) = strip();
        let (free, m) = free_of(nodes.len(), &[0, 1, 2, 3, 4, 5], &[]);
        let h = Hinge::detect(&tris, &nodes, &free).ok_or("a straight clamp edge is a hinge")?;
        let tw = Twist::of(&h, &nodes).ok_or("a twist beyond the hinge")?;
        // shares: the reference distance from the clamp's edge (x = 1) over the farthest's
        for &(k, s) in &tw.share {
            assert!((s - (nodes[k][0] - 1.0) / 2.0).abs() < 1e-12, "node {k}: {s}");
        }
        assert_eq!(tw.end, vec![9, 10, 11]);
        let ha = h.axis(&nodes).ok_or("collinear")?;
        let axis = tw.axis(&ha, &nodes).ok_or("the line from the clamp to the free end")?;
        assert!((axis.w[0] - 1.0).abs() < 1e-12 && (axis.c[1] - 1.0).abs() < 1e-12, "{axis:?}");
        let mut u = unknowns(&nodes, &free);
        let u0 = u.clone();
        let theta = 1.1;
        tw.turn(&axis, theta, &mut u, &free);
        let x = |u: &[f64], k: usize| position(&nodes, &free, u, k);
        // each node keeps its place along the axis and its distance from it, and turns about it
        // by its share of theta (the nodes on the axis, y = 1, stay)
        for (k, node) in nodes.iter().enumerate().skip(6) {
            let (a, b) = (x(&u0, k), x(&u, k));
            assert!((a[0] - b[0]).abs() < 1e-12);
            let (ra, rb) = ([a[1] - 1.0, a[2]], [b[1] - 1.0, b[2]]);
            assert!((ra[0].hypot(ra[1]) - rb[0].hypot(rb[1])).abs() < 1e-12, "node {k}");
            if ra[0].abs() > 0.0 {
                let turned = rb[1].atan2(rb[0]) - ra[1].atan2(ra[0]);
                let turned =
                    (turned + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
                let share = (node[0] - 1.0) / 2.0;
                assert!((turned - share * theta).abs() < 1e-12, "node {k}: {turned}");
            }
        }
        // the field is the derivative of the twist at zero
        let t = tw.field(&axis, &nodes, &free, m);
        let mut v = u0.clone();
        tw.turn(&axis, 1e-6, &mut v, &free);
        for d in 0..m {
            assert!(((v[d] - u0[d]) / 1e-6 - t[d]).abs() < 1e-5, "dof {d}");
        }
        Ok(())
    }

    /// A clamped helix (+-45 degree fibres) twists far: with its progressive twist taken as a
    /// rotation (`SolverSettings::twist`) the solve reaches the same equilibrium as the straight
    /// steps.
    #[test]
    fn the_twisted_step_reaches_the_straight_steps_equilibrium() -> Result<(), String> {
        use crate::fem::pillow::{FaceDesign, build};
        use crate::fem::{SolverSettings, measures::measure};
        use crate::field::{FaceField, Tensor2};
        use crate::progress::Silent;
        let sp = clamped_pillow();
        let (f1, f2) = (
            FaceField::Uniform(Tensor2::from_angle(0.25 * std::f64::consts::PI, 0.9)),
            FaceField::Uniform(Tensor2::from_angle(-0.25 * std::f64::consts::PI, 0.9)),
        );
        let (top, bottom) =
            (FaceDesign::Continuous { field: &f1, vf: 0.5 }, FaceDesign::Continuous { field: &f2, vf: 0.5 });
        let p = 30.0;
        let run = |twist: bool| -> Result<_, String> {
            let (mut m, start) = build(&sp, &top, &bottom).map_err(|e| e.to_string())?;
            if m.twist.is_none() {
                return Err("a clamped pillow has a twist beyond its hinge".into());
            }
            let s = SolverSettings { twist, ..Default::default() };
            let (eq, rep) = m.solve(&[p], &s, &start, &Silent).map_err(|e| e.0.to_string())?;
            Ok((measure(&m.mesh, &eq[0].x, p, eq[0].volume), rep))
        };
        let (twisted, trep) = run(true)?;
        let (straight, srep) = run(false)?;
        // measured: 26 Newton iterations against 34, the twists 5e-11 degrees apart
        if trep.newton_iterations > srep.newton_iterations {
            return Err(format!("{} Newton iterations against {}", trep.newton_iterations, srep.newton_iterations));
        }
        if straight.twist_deg.abs() < 5.0 {
            return Err(format!("the helix twists: {} deg", straight.twist_deg));
        }
        for (a, b) in [
            (twisted.twist_deg, straight.twist_deg),
            (twisted.inflation_height_mm, straight.inflation_height_mm),
            (twisted.end_distance_mm, straight.end_distance_mm),
        ] {
            if (a - b).abs() > 1e-6 * b.abs().max(1.0) {
                return Err(format!("{twisted:?} against {straight:?}"));
            }
        }
        Ok(())
    }
}
