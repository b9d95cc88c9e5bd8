//! Nested starts for a textured pillow's meshes (run: `cargo bench --bench nested`, or
//! `cargo bench --bench nested -- quick` with the finest mesh started from the coarser one only).
//!
//! The case is verify's: +45 / -45 degree stripes as cut, 8 mm pitch, 120 x 24 mm, 4 mm seal
//! band, start clamped, 20 and 30 kPa, on the meshes 8 mm / 2 mm edges, 4 / 1 and 2 / 0.5. Each
//! mesh is solved load-stepped from the flat sheet (`flat`) and started from the next coarser
//! mesh's equilibria carried over by `fem::prolong`, either with the model's own membrane
//! residual in the first solve (`nested`) or with a compression-stiffened one relaxed afterwards
//! (`nested, stiffened 0.01`; each finer mesh starts from this one's states). The table gives Newton iterations, wall time, its ratio
//! against `flat` on the same mesh in the same run, how the start from the coarser mesh went
//! (iterations of the first target's solve, and whether load stepping had to take over), and
//! the measures, so that a start that lands on another equilibrium shows.

mod common;

use std::time::Instant;

use fspa::fem::SolverSettings;
use fspa::fem::measures::measure;
use fspa::fem::pillow::{Boundary, build};
use fspa::fem::prolong::prolong;
use fspa::material::MaterialPair;
use fspa::mesh::Mesh;
use fspa::progress::Silent;
use fspa::scene::MaterialPreset;

use common::{Design, Faces};

struct Level {
    mesh: Mesh,
    eqs: Vec<Vec<[f64; 3]>>,
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let (stiff, soft) = MaterialPreset::DyneemaTpu.materials();
    let materials =
        MaterialPair { stiff, soft, stiff_fraction: 0.5, micromechanics: Default::default(), texture_law: None };
    let (l, w, seal) = (120.0, 24.0, 4.0);
    let pressures = [20.0, 30.0];
    let default = SolverSettings::default();
    let stiffened = SolverSettings { guess_residual: 0.01, ..default };
    println!(
        "| mesh | start | dofs | Newton its | s | time / flat | from the coarser mesh | height mm (30 kPa) | twist deg | end turn deg |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut coarser: Option<Level> = None;
    for (h, edge) in [(8.0, 2.0), (4.0, 1.0), (2.0, 0.5)] {
        let faces = Faces::new(
            l,
            w,
            seal,
            h,
            Some(edge),
            Boundary::ClampedStart { length_mm: 5.0 },
            &materials,
            [&Design::Stripes(45.0), &Design::Stripes(-45.0)],
            8.0,
        );
        let mut runs: Vec<(&str, SolverSettings, bool)> = Vec::new();
        let finest = h < 3.0;
        if coarser.is_some() {
            runs.push(("nested, stiffened 0.01", stiffened, true));
        }
        if !(quick && finest) {
            if coarser.is_some() {
                runs.push(("nested", default, true));
            }
            runs.push(("flat", default, false));
        }
        let mut base = None;
        let mut rows: Vec<(f64, String)> = Vec::new();
        let mut next: Option<Level> = None;
        for (name, settings, from_coarser) in runs {
            let t0 = Instant::now();
            let (mut m, start) = build(&faces.spec, &faces.design(0), &faces.design(1)).expect("model");
            let guesses: Option<Vec<Vec<[f64; 3]>>> = match (&coarser, from_coarser) {
                (Some(c), true) => Some(c.eqs.iter().map(|x| prolong(&c.mesh, x, &m.mesh)).collect()),
                _ => None,
            };
            let out = m.solve_from(&pressures, guesses.as_deref(), &settings, &start, &Silent);
            let secs = t0.elapsed().as_secs_f64();
            if name == "flat" {
                base = Some(secs);
            }
            // the ratio against flat, which runs last: filled in when the mesh is done
            let ratio = "RATIO";
            let label = format!("{h} mm, {edge} mm edges");
            match out {
                Ok((eq, rep)) => {
                    let how = if from_coarser {
                        let first = rep.steps.first().map(|s| s.iterations).unwrap_or(0);
                        if rep.cutbacks > 0 {
                            format!("{first} its, then load stepping")
                        } else {
                            format!("{first} its")
                        }
                    } else {
                        "-".to_string()
                    };
                    let ms: Vec<_> = eq.iter().map(|e| measure(&m.mesh, &e.x, e.p_kpa, e.volume)).collect();
                    let list = |f: &dyn Fn(&fspa::fem::measures::Measures) -> f64| {
                        ms.iter().map(|m| format!("{:.2}", f(m))).collect::<Vec<_>>().join(" / ")
                    };
                    rows.push((
                        secs,
                        format!(
                            "| {label} | {name} | {} | {} | {secs:.1} | {ratio} | {how} | {:.3} | {} | {} |",
                            rep.dofs,
                            rep.newton_iterations,
                            ms.last().map_or(f64::NAN, |m| m.inflation_height_mm),
                            list(&|m| m.twist_deg),
                            list(&|m| m.end_tangent_turn_deg),
                        ),
                    ));
                    eprintln!("{}", rows.last().map_or("", |r| r.1.as_str()));
                    // the next mesh starts from the nested solution where there is one (as verify does)
                    if name.starts_with("nested, stiffened") || next.is_none() {
                        next = Some(Level { mesh: m.mesh.clone(), eqs: eq.into_iter().map(|e| e.x).collect() });
                    }
                }
                Err((e, rep)) => rows.push((
                    secs,
                    format!(
                        "| {label} | {name} | {} | {} | {secs:.1} | {ratio} | | failed: {} | | |",
                        rep.dofs,
                        rep.newton_iterations,
                        e.to_string().chars().take(90).collect::<String>()
                    ),
                )),
            }
        }
        for (secs, row) in rows {
            let ratio = base.map_or("-".to_string(), |b| format!("{:.2}", secs / b));
            println!("{}", row.replace("RATIO", &ratio));
        }
        coarser = next;
    }
}
