//! Tests of the optimiser: gradients against finite differences, the objectives' descent and
//! the starts.

use super::*;
use crate::fem::pillow::Boundary;
use crate::scene::{MaterialPreset, ObjectiveKind, TargetPoint};

fn problem(kind: ObjectiveKind, boundary: Boundary, tied: bool) -> OptimisationProblem<'static> {
    problem_in(kind, boundary, tied, ShellModel::Fabric)
}

fn problem_in(kind: ObjectiveKind, boundary: Boundary, tied: bool, model: ShellModel) -> OptimisationProblem<'static> {
    let (stiff, soft) = MaterialPreset::DyneemaTpu.materials();
    let (l, w) = (60.0, 20.0);
    let mut settings = OptimisationSettings { objective: kind, pressures_kpa: vec![8.0, 12.0], ..Default::default() };
    settings.twist_deg = 30.0;
    settings.deflection_mm = Some(3.0);
    settings.targets.push(TargetPoint {
        at_mm: [40.0, 10.0],
        face: Face::Top,
        displacement_mm: [0.0, 1.0, 4.0],
        weights: [1.0, 1.0, 1.0],
    });
    OptimisationProblem {
        pillow: PillowSpec { model, ..PillowSpec::preset(l, w, 5.0, 5.0, boundary, (stiff, soft)) },
        solver: SolverSettings { tol: 1e-13, ..Default::default() },
        settings,
        roles: [Role::Designed, if tied { Role::Tied } else { Role::Designed }],
        filter_radius_mm: 8.0,
        spacing_mm: 5.0,
        initial: None,
    }
}

/// A design with variation everywhere (no symmetry to hide an error).
fn varied(ev: &Evaluator) -> Vec<f64> {
    (0..ev.variables()).map(|i| 0.6 * ((i as f64 * 0.77).sin()) + 0.1).collect()
}

/// The adjoint gradient against central differences of the objective, for a few variables.
fn check_gradient(p: &OptimisationProblem) -> f64 {
    let mut ev = Evaluator::new(p).unwrap();
    let x = varied(&ev);
    let base = ev.evaluate(&x).unwrap();
    let n = ev.variables();
    let gmax = base.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    // the largest components and a few others
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| base.gradient[b].abs().total_cmp(&base.gradient[a].abs()));
    let mut pick: Vec<usize> = idx[..4].to_vec();
    pick.extend([n / 3, n / 2 + 1]);
    // equilibria converged to 1e-13 (relative residual): the step 3e-4 balances truncation
    // (h^2) against the solve's noise (1/h; with the texture law, 4e-5 of the largest component
    // at 1e-4 and 6e-5 at 3e-5)
    let h = 3e-4;
    let mut worst: f64 = 0.0;
    for &i in &pick {
        let mut xp = x.clone();
        xp[i] += h;
        let jp = ev.evaluate(&xp).unwrap().objective;
        let mut xm = x.clone();
        xm[i] -= h;
        let jm = ev.evaluate(&xm).unwrap().objective;
        ev.evaluate(&x).unwrap();
        let fd = (jp - jm) / (2.0 * h);
        let err = (fd - base.gradient[i]).abs() / gmax;
        worst = worst.max(err);
        assert!(err < 1e-5, "variable {i}: adjoint {} vs central difference {fd} (max |g| {gmax})", base.gradient[i]);
    }
    worst
}

#[test]
fn adjoint_gradients_match_central_differences_for_every_objective() {
    for (kind, boundary, tied) in [
        (ObjectiveKind::CBend, Boundary::Free, false),
        (ObjectiveKind::SBend, Boundary::Free, false),
        (ObjectiveKind::Twist, Boundary::ClampedStart { length_mm: 5.0 }, false),
        (ObjectiveKind::Targets, Boundary::Free, true),
        (ObjectiveKind::Bend, Boundary::Free, false),
    ] {
        let worst = check_gradient(&problem(kind, boundary, tied));
        eprintln!("{kind:?}: largest relative gradient error {worst:.2e}");
    }
}

#[test]
fn adjoint_gradients_match_central_differences_with_the_texture_law() {
    // a law of the shape the homogenisation measures: the design's stiffness depends on
    // the tensor through the interpolated table, not eq 7
    // and the same law with a fibre efficiency measured on pillows, which depends on the
    // fibre's angle to the sheet's axis as well
    let law = crate::material::law::example();
    let calibrated = crate::material::TextureLaw {
        efficiency: Some(crate::material::FibreEfficiency {
            cos2: vec![-1.0, -0.5, 0.0, 0.5, 1.0],
            ln_eta: vec![-2.0, -3.0, -2.5, -0.5, 0.0],
            soft_q11: 13.2,
        }),
        ..law.clone()
    };
    for (law, kind, boundary) in [
        (&law, ObjectiveKind::Bend, Boundary::Free),
        (&law, ObjectiveKind::Twist, Boundary::ClampedStart { length_mm: 5.0 }),
        (&calibrated, ObjectiveKind::Twist, Boundary::ClampedStart { length_mm: 5.0 }),
    ] {
        let mut p = problem(kind, boundary, false);
        p.pillow.materials.micromechanics = crate::material::Micromechanics::Texture;
        p.pillow.materials.texture_law = Some(std::sync::Arc::new(law.clone()));
        let worst = check_gradient(&p);
        eprintln!(
            "texture law {kind:?} (efficiency {}): largest relative gradient error {worst:.2e}",
            law.efficiency.is_some()
        );
    }
}

#[test]
fn adjoint_gradients_match_central_differences_in_the_shell_model() {
    // the shell model's bending follows the design (D = t^3/12 Q): its sensitivity is in
    // the gradient too
    for (kind, boundary, tied) in [
        (ObjectiveKind::CBend, Boundary::Free, false),
        (ObjectiveKind::Twist, Boundary::ClampedStart { length_mm: 5.0 }, false),
    ] {
        let worst = check_gradient(&problem_in(kind, boundary, tied, ShellModel::Shell));
        eprintln!("shell {kind:?}: largest relative gradient error {worst:.2e}");
    }
}

#[test]
fn a_short_c_bend_run_lowers_the_objective() {
    let mut p = problem(ObjectiveKind::CBend, Boundary::Free, false);
    p.settings.max_iterations = 6;
    p.settings.pressures_kpa = vec![12.0];
    p.solver.tol = 1e-8;
    let o = optimise(&p, &Silent).unwrap();
    // the homogenised C-bend of this short pillow, with its welded seal band, is weak: 1.0 %
    // in six iterations
    assert!(o.report.final_objective < 0.995 * o.report.initial_objective, "{:?}", o.report);
    assert!(o.fields[0].is_some() && o.fields[1].is_some());
    for f in o.fields.iter().flatten() {
        assert!(f.values.iter().all(|t| t.check(1e-9).is_ok()));
    }
    assert_eq!(o.history.len(), o.report.iterations + 1);
    // the work profile counts every forward solve: the start and the optimum's check from the
    // flat sheet, every accepted design's warm re-solve (and any halved step's)
    let (warm, cold) = (&o.report.warm, &o.report.cold);
    let accepted: usize = o.history.iter().skip(1).map(|h| h.newton_iterations).sum();
    assert!(warm.newton_iterations >= accepted && accepted > 0, "{warm:?} against {accepted}");
    assert!(cold.newton_iterations >= o.history[0].newton_iterations && cold.factorizations > 0, "{cold:?}");
    for w in [warm, cold] {
        let parts = w.assemble_seconds + w.factor_seconds + w.trial_seconds + w.solve_seconds;
        assert!(parts > 0.0 && parts <= w.total_seconds * (1.0 + 1e-9), "{w:?}");
    }
}

#[test]
fn a_short_bend_run_bends_the_pillow_toward_its_target() {
    let mut p = problem(ObjectiveKind::Bend, Boundary::Free, false);
    p.settings.bend_deg = 60.0;
    p.settings.max_iterations = 6;
    p.settings.pressures_kpa = vec![12.0];
    p.solver.tol = 1e-8;
    let o = optimise(&p, &Silent).unwrap();
    let (first, last) = (&o.history[0].measures, &o.history[o.history.len() - 1].measures);
    // it starts from the best of the three starts, the axial/transverse design here
    let js: Vec<f64> = o.report.starts.iter().filter_map(|s| s.objective).collect();
    assert_eq!(js.len(), 3, "{:?}", o.report);
    assert_eq!(o.report.initial_objective, js.iter().copied().fold(f64::INFINITY, f64::min));
    assert!(o.report.final_objective < 0.95 * o.report.initial_objective, "{:?}", o.report);
    assert!(last.bend_angle_deg > first.bend_angle_deg + 1.0, "{} -> {}", first.bend_angle_deg, last.bend_angle_deg);
}

#[test]
fn an_outline_actuators_length_scale_is_its_axis_not_its_extent() {
    use crate::outline::{Assembly, AxisSpec, Outline, ShapeSpec, ValveSpec, sheet_shape};
    use kurbo::Point;
    // a 200 x 30 mm strip turned by 30 degrees: x extent 188.2 mm, axis from valve to tip 200 mm
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let turn = |x: f64, y: f64| Point::new(100.0 + c * x - s * y, 100.0 + s * x + c * y);
    let outline = Outline {
        ring: vec![turn(0.0, 0.0), turn(200.0, 0.0), turn(200.0, 30.0), turn(0.0, 30.0)],
        units: "mm".into(),
    };
    let spec = ShapeSpec {
        seal_band_mm: 4.0,
        valve: Some(ValveSpec { at: turn(0.0, 15.0), length_mm: 10.0, width_mm: 8.0 }),
        assembly: Assembly::TwoSheets,
        fold_at: None,
        axis: AxisSpec { tip: Some(turn(200.0, 15.0)), dir: None },
    };
    let shape = sheet_shape(&outline, &spec, std::path::Path::new("strip.svg")).unwrap();
    let (stiff, soft) = MaterialPreset::DyneemaTpu.materials();
    let b = shape.bounds();
    let pillow = PillowSpec {
        length_mm: b.width(),
        width_mm: b.height(),
        outline: Some(std::sync::Arc::new(shape)),
        diagonals: Default::default(),
        ..PillowSpec::preset(b.width(), b.height(), 5.0, 4.0, Boundary::Free, (stiff, soft))
    };
    assert!((pillow.length_mm - 188.2).abs() < 0.1, "{}", pillow.length_mm);
    assert!((pillow.actuator_length_mm() - 200.0).abs() < 1e-9, "{}", pillow.actuator_length_mm());
    // the flat sheet's C-bend objective: the end seams' gap over the length, about 1/2
    let mesh = pillow.base_mesh().unwrap();
    let settings = OptimisationSettings { objective: ObjectiveKind::CBend, ..Default::default() };
    let j = Objective::of(&settings, &mesh, pillow.actuator_length_mm()).value(&mesh.nodes);
    assert!((j - 0.5).abs() < 0.02, "{j}");
}

#[test]
fn a_warm_start_takes_the_design_before_the_last_where_that_is_the_nearer_equilibrium() {
    // MMA swinging back: design a, then b, then a again. The last equilibrium is b's; a's own,
    // from two evaluations back, is where a's re-solve must start, and it is already converged
    let mut p = problem(ObjectiveKind::CBend, Boundary::Free, false);
    // the optimiser's tolerance (the gradient checks' 1e-13 is round-off, which a converged
    // state can need a few more iterations to meet again)
    p.solver.tol = 1e-8;
    let mut ev = Evaluator::new(&p).unwrap();
    let a = varied(&ev);
    let b: Vec<f64> = a.iter().map(|v| 0.8 * v).collect();
    let first = ev.evaluate(&a).unwrap();
    assert!(first.cold_restart);
    let second = ev.evaluate(&b).unwrap();
    assert!(!second.cold_restart && second.newton_iterations > 0 && ev.earlier_starts == 0);
    let again = ev.evaluate(&a).unwrap();
    assert_eq!(ev.earlier_starts, ev.pressures().len(), "one start per pressure from a's equilibrium");
    // (a converged state can stop at round-off, a little above the residual test: then one
    // Newton iteration per pressure confirms it, where b's equilibrium takes several)
    assert!(
        again.newton_iterations <= ev.pressures().len() && again.newton_iterations < second.newton_iterations,
        "a's own equilibrium needs at most one iteration per pressure: {} (b's took {})",
        again.newton_iterations,
        second.newton_iterations
    );
    assert!(
        (again.objective - first.objective).abs() <= 1e-9 * first.objective.abs(),
        "{} against {}",
        again.objective,
        first.objective
    );
}

#[test]
fn an_optimisation_without_usable_pressures_is_refused_by_name() -> Result<(), String> {
    for bad in [vec![], vec![41.0, f64::NAN], vec![0.0]] {
        let mut p = problem(ObjectiveKind::CBend, Boundary::Free, false);
        p.settings.pressures_kpa = bad.clone();
        let e = match super::optimise(&p, &crate::progress::Silent) {
            Err(e) => e,
            Ok(_) => return Err(format!("{bad:?} was accepted")),
        };
        assert!(matches!(e, OptimiseError::NoPressures(_)), "{bad:?}: {e}");
        assert!(e.to_string().contains("optimisation.pressures_kpa"), "{e}");
    }
    Ok(())
}
