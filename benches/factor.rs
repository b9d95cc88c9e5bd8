//! The Cholesky factor's storage: a fresh factor allocated for every Newton iteration (the
//! previous behaviour) against one kept for the whole solve, in one run (run: `cargo bench
//! --bench factor`, or `cargo bench --bench factor -- quick` without the two largest cases).
//! Each case is solved from the flat sheet with the default solver both ways; the table gives
//! the factor's entries (its memory is 8 bytes each), the symbolic analysis, the time per
//! numeric factorisation, the Newton iterations, the wall time and its ratio against the fresh
//! factor, and the measures (the arithmetic is the same, so are the results). The largest case,
//! the +-45 degree stripes as cut on a 300 x 40 mm pillow at verify's default meshes, is only
//! factorised: its solve is capped at 12 Newton iterations.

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
    pitch: f64,
    top: Design,
    bottom: Design,
    p: Vec<f64>,
    /// Newton iterations allowed (a cap makes the case a factorisation timing only).
    cap: Option<usize>,
    heavy: bool,
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let (stiff, soft) = MaterialPreset::DyneemaTpu.materials();
    let materials =
        MaterialPair { stiff, soft, stiff_fraction: 0.5, micromechanics: Default::default(), texture_law: None };
    let case = |name, l, w, seal, h, edge, top, bottom, p: &[f64], cap, heavy| Case {
        name,
        l,
        w,
        seal,
        h,
        edge,
        pitch: if l > 200.0 { 10.0 } else { 8.0 },
        top,
        bottom,
        p: p.to_vec(),
        cap,
        heavy,
    };
    let cases = [
        case(
            "bare pillow 300 x 40, 5 mm, 20 kPa",
            300.0,
            40.0,
            5.0,
            5.0,
            None,
            Design::Bare,
            Design::Bare,
            &[20.0],
            None,
            false,
        ),
        case(
            "+-45 deg helix 300 x 40, 2.5 mm, 34/48/62 kPa",
            300.0,
            40.0,
            5.0,
            2.5,
            None,
            Design::Uniform(45.0),
            Design::Uniform(-45.0),
            &[34.0, 48.0, 62.0],
            None,
            false,
        ),
        case(
            "+-45 deg stripes as cut 120 x 24, 4 mm mesh, 1 mm edges, 20/30 kPa",
            120.0,
            24.0,
            4.0,
            4.0,
            Some(1.0),
            Design::Stripes(45.0),
            Design::Stripes(-45.0),
            &[20.0, 30.0],
            None,
            false,
        ),
        case(
            "+-45 deg stripes as cut 120 x 24, 2 mm mesh, 0.5 mm edges, 20/30 kPa",
            120.0,
            24.0,
            4.0,
            2.0,
            Some(0.5),
            Design::Stripes(45.0),
            Design::Stripes(-45.0),
            &[20.0, 30.0],
            None,
            true,
        ),
        case(
            "+-45 deg stripes as cut 300 x 40, 10 mm pitch, 2.5 mm mesh, 0.625 mm edges (12 Newton iterations)",
            300.0,
            40.0,
            5.0,
            2.5,
            Some(0.625),
            Design::Stripes(45.0),
            Design::Stripes(-45.0),
            &[34.0],
            Some(12),
            true,
        ),
    ];
    println!(
        "| case | factor | dofs | factor entries, M | symbolic s | s per factorisation | Newton its | s | time / fresh | height mm (last p) | twist deg |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for case in cases.iter().filter(|c| !(quick && c.heavy)) {
        let faces = Faces::new(
            case.l,
            case.w,
            case.seal,
            case.h,
            case.edge,
            Boundary::ClampedStart { length_mm: 5.0 },
            &materials,
            [&case.top, &case.bottom],
            case.pitch,
        );
        let spec = &faces.spec;
        let design = |i: usize| faces.design(i);
        let mut settings = SolverSettings::default();
        if let Some(cap) = case.cap {
            // one attempt at the target: the halved step lies below the minimum
            settings = SolverSettings { max_iterations: cap, min_step_kpa: case.p[0], ..settings };
        }
        let mut base = None;
        for (name, reuse) in [("fresh (previous)", false), ("reused", true)] {
            let t0 = Instant::now();
            let (mut m, start) = build(spec, &design(0), &design(1)).expect("model");
            m.set_factor_reuse(reuse);
            let out = m.solve(&case.p, &settings, &start, &Silent);
            let secs = t0.elapsed().as_secs_f64();
            let ratio = match base {
                None => {
                    base = Some(secs);
                    "1".to_string()
                }
                Some(b) => format!("{:.2}", secs / b),
            };
            let rep = match &out {
                Ok((_, r)) | Err((_, r)) => r.clone(),
            };
            let per = rep.factor_seconds / rep.factorizations.max(1) as f64;
            let head = format!(
                "| {} | {name} | {} | {:.2} | {:.3} | {per:.3} | {} | {secs:.2} | {ratio} |",
                case.name,
                rep.dofs,
                rep.factor_entries as f64 * 1e-6,
                rep.symbolic_seconds,
                rep.newton_iterations,
            );
            match out {
                Ok((eq, _)) => {
                    let ms: Vec<_> = eq.iter().map(|e| measure(&m.mesh, &e.x, e.p_kpa, e.volume)).collect();
                    let last = ms.last().expect("a pressure");
                    let twist = ms.iter().map(|m| format!("{:.3}", m.twist_deg)).collect::<Vec<_>>().join(" / ");
                    println!("{head} {:.4} | {twist} |", last.inflation_height_mm);
                }
                Err(_) if case.cap.is_some() => println!("{head} (capped) | |"),
                Err((e, _)) => println!("{head} failed: {} | |", e.to_string().chars().take(90).collect::<String>()),
            }
        }
    }
}
