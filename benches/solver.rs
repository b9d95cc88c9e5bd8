//! The nonlinear solver's variants against the previous one, in one run (run:
//! `cargo bench --bench solver`, or `cargo bench --bench solver -- quick` without the two
//! textured cases of 11 793 and 12 513 dofs). Every case is solved with every variant; the table gives Newton
//! iterations (factorisations), energy evaluations, wall time, its ratio against the previous
//! solver on the same case, and the measures, so that a faster variant that lands on another
//! equilibrium shows.
//!
//! Variants: `previous` (Levenberg-Marquardt damping only, lowered after every accepted step),
//! `line search` (backtracking along a step that raised the energy before raising the damping),
//! `hold` (the damping that made an indefinite tangent positive definite kept for two more
//! steps), both, and on top of both a loosely converged load path between the target pressures
//! (with a bolder increment growth) or a compression-stiffened one; `stepped` is the default
//! Newton on the load path of small increments (the default until direct steps), `default` the
//! solver's default settings (each target pressure in one increment, halved where it fails, each
//! step's turn about the clamp's edge taken as a rotation, the damping floored at the pressure's
//! load stiffness), beside it without that rotation and without that floor.
//! `only=word,word` keeps the variants whose names hold one of the words.

mod common;

use std::time::Instant;

use fspa::fem::SolverSettings;
use fspa::fem::measures::measure;
use fspa::fem::pillow::{Boundary, build};
use fspa::material::MaterialPair;
use fspa::progress::Silent;
use fspa::scene::MaterialPreset;

use common::{Design, Faces};

struct Case {
    name: &'static str,
    l: f64,
    w: f64,
    seal: f64,
    h: f64,
    edge: Option<f64>,
    boundary: Boundary,
    top: Design,
    bottom: Design,
    p: Vec<f64>,
    heavy: bool,
    /// Texture pitch, mm.
    pitch: f64,
    /// Smallest increment (kPa) before a variant gives up on this case: bounds a stalling
    /// variant's run.
    min_step_kpa: Option<f64>,
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let (stiff, soft) = MaterialPreset::DyneemaTpu.materials();
    let materials =
        MaterialPair { stiff, soft, stiff_fraction: 0.5, micromechanics: Default::default(), texture_law: None };
    let clamp = Boundary::ClampedStart { length_mm: 5.0 };
    let cases = [
        Case {
            name: "bare pillow 300 x 40, 5 mm, clamped, 20 kPa",
            l: 300.0,
            w: 40.0,
            seal: 5.0,
            h: 5.0,
            edge: None,
            boundary: clamp,
            top: Design::Bare,
            bottom: Design::Bare,
            p: vec![20.0],
            heavy: false,
            pitch: 8.0,
            min_step_kpa: None,
        },
        Case {
            name: "+-45 deg helix 300 x 40, 5 mm, clamped, 34/48/62 kPa",
            l: 300.0,
            w: 40.0,
            seal: 5.0,
            h: 5.0,
            edge: None,
            boundary: clamp,
            top: Design::Uniform(45.0),
            bottom: Design::Uniform(-45.0),
            p: vec![34.0, 48.0, 62.0],
            heavy: false,
            pitch: 8.0,
            min_step_kpa: None,
        },
        Case {
            name: "axial top, transverse bottom 300 x 40, 5 mm, free, 27/41/55 kPa",
            l: 300.0,
            w: 40.0,
            seal: 5.0,
            h: 5.0,
            edge: None,
            boundary: Boundary::Free,
            top: Design::Uniform(0.0),
            bottom: Design::Uniform(90.0),
            p: vec![27.0, 41.0, 55.0],
            heavy: false,
            pitch: 8.0,
            min_step_kpa: None,
        },
        Case {
            name: "+-45 deg stripes as cut 120 x 24, 8 mm pitch, 8 mm mesh, 2 mm edges, clamped, 20/30 kPa",
            l: 120.0,
            w: 24.0,
            seal: 4.0,
            h: 8.0,
            edge: Some(2.0),
            boundary: clamp,
            top: Design::Stripes(45.0),
            bottom: Design::Stripes(-45.0),
            p: vec![20.0, 30.0],
            heavy: false,
            pitch: 8.0,
            min_step_kpa: None,
        },
        Case {
            name: "+-45 deg stripes as cut 120 x 24, 8 mm pitch, 4 mm mesh, 1 mm edges, clamped, 20/30 kPa",
            l: 120.0,
            w: 24.0,
            seal: 4.0,
            h: 4.0,
            edge: Some(1.0),
            boundary: clamp,
            top: Design::Stripes(45.0),
            bottom: Design::Stripes(-45.0),
            p: vec![20.0, 30.0],
            heavy: true,
            pitch: 8.0,
            min_step_kpa: None,
        },
        Case {
            name: "+-45 deg stripes as cut 300 x 40, 10 mm pitch, 10 mm mesh, 2.5 mm edges, clamped over 10 mm, 34 kPa",
            l: 300.0,
            w: 40.0,
            seal: 5.0,
            h: 10.0,
            edge: Some(2.5),
            boundary: Boundary::ClampedStart { length_mm: 10.0 },
            top: Design::Stripes(45.0),
            bottom: Design::Stripes(-45.0),
            p: vec![34.0],
            heavy: true,
            pitch: 10.0,
            min_step_kpa: Some(4.0),
        },
    ];
    let previous = SolverSettings::default().previous();
    let both = SolverSettings { line_search: 3, damping_hold: 2, ..previous };
    let variants = [
        ("previous", previous),
        ("line search", SolverSettings { line_search: 3, ..previous }),
        ("hold", SolverSettings { damping_hold: 2, ..previous }),
        ("line search + hold", both),
        ("+ loose path (1e-4)", SolverSettings { path_tol: 1e-4, ..both }),
        ("+ loose path (1e-4), grow after 10", SolverSettings { path_tol: 1e-4, easy_iterations: 10, ..both }),
        ("+ stiffened path (0.01)", SolverSettings { path_residual: 0.01, ..both }),
        ("+ loose path (1e-3)", SolverSettings { path_tol: 1e-3, ..both }),
        ("+ loose (1e-4) and stiffened (0.01) path", SolverSettings { path_tol: 1e-4, path_residual: 0.01, ..both }),
        ("stepped", SolverSettings::default().stepped()),
        ("default without the hinge's rotation", SolverSettings { hinge: false, ..SolverSettings::default() }),
        (
            "default without the pressure's damping floor",
            SolverSettings { pressure_damping: false, ..SolverSettings::default() },
        ),
        ("default", SolverSettings::default()),
    ];
    // `only=a,b`: the variants whose names contain one of the words (the previous one always)
    let only: Option<Vec<String>> =
        std::env::args().find_map(|a| a.strip_prefix("only=").map(|v| v.split(',').map(str::to_string).collect()));
    let variants: Vec<_> = variants
        .into_iter()
        .filter(|(n, _)| *n == "previous" || only.as_ref().is_none_or(|o| o.iter().any(|w| n.contains(w.as_str()))))
        .collect();
    println!(
        "| case | variant | dofs | Newton its | energy evaluations | cut-backs | s | time / previous | height mm (last p) | twist deg | end turn deg |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for case in cases.iter().filter(|c| !(quick && c.heavy)) {
        let faces = Faces::new(
            case.l,
            case.w,
            case.seal,
            case.h,
            case.edge,
            case.boundary,
            &materials,
            [&case.top, &case.bottom],
            case.pitch,
        );
        let spec = &faces.spec;
        let design = |i: usize| faces.design(i);
        let mut base = None;
        for (name, settings) in &variants {
            let t0 = Instant::now();
            let (mut m, start) = build(spec, &design(0), &design(1)).expect("model");
            let settings =
                &SolverSettings { min_step_kpa: case.min_step_kpa.unwrap_or(settings.min_step_kpa), ..*settings };
            let out = m.solve(&case.p, settings, &start, &Silent);
            let secs = t0.elapsed().as_secs_f64();
            let ratio = match base {
                None => {
                    base = Some(secs);
                    "1".to_string()
                }
                Some(b) => format!("{:.2}", secs / b),
            };
            match out {
                Ok((eq, rep)) => {
                    let ms: Vec<_> = eq.iter().map(|e| measure(&m.mesh, &e.x, e.p_kpa, e.volume)).collect();
                    let last = ms.last().expect("a pressure");
                    let list = |f: &dyn Fn(&fspa::fem::measures::Measures) -> f64| {
                        ms.iter().map(|m| format!("{:.2}", f(m))).collect::<Vec<_>>().join(" / ")
                    };
                    println!(
                        "| {} | {name} | {} | {} | {} | {} | {secs:.2} | {ratio} | {:.3} | {} | {} |",
                        case.name,
                        rep.dofs,
                        rep.newton_iterations,
                        rep.trial_points,
                        rep.cutbacks,
                        last.inflation_height_mm,
                        list(&|m| m.twist_deg),
                        list(&|m| m.end_tangent_turn_deg),
                    );
                }
                Err((e, rep)) => println!(
                    "| {} | {name} | {} | {} | {} | {} | {secs:.2} | {ratio} | failed: {} | | |",
                    case.name,
                    rep.dofs,
                    rep.newton_iterations,
                    rep.trial_points,
                    rep.cutbacks,
                    e.to_string().chars().take(90).collect::<String>()
                ),
            }
        }
    }
}
