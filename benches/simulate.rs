//! Benchmarks of the inflation simulator (run: `cargo bench --bench simulate`), printed as the
//! Markdown tables of BENCHMARKS.md: a mesh refinement study (solve time against the error of the
//! measured quantities, against a Richardson-extrapolated reference), with time per Newton
//! iteration and per factorisation.

use std::time::Instant;

use fspa::fem::SolverSettings;
use fspa::fem::measures::measure;
use fspa::fem::pillow::{Boundary, FaceDesign, PillowSpec, build};
use fspa::field::{FaceField, Tensor2};
use fspa::geom::RectMm;
use fspa::material::MaterialPair;
use fspa::progress::Silent;
use fspa::scene::MaterialPreset;

struct Case {
    name: &'static str,
    boundary: Boundary,
    top: Option<f64>,
    bottom: Option<f64>,
    p: f64,
}

fn main() {
    let (stiff, soft) = MaterialPreset::DyneemaTpu.materials();
    let materials =
        MaterialPair { stiff, soft, stiff_fraction: 0.5, micromechanics: Default::default(), texture_law: None };
    let cases = [
        Case {
            name: "bare TPU pillow 300 x 40, end clamped, 20 kPa",
            boundary: Boundary::ClampedStart { length_mm: 5.0 },
            top: None,
            bottom: None,
            p: 20.0,
        },
        Case {
            name: "+-45 deg helix (twisting), 300 x 40, end clamped, 48 kPa",
            boundary: Boundary::ClampedStart { length_mm: 5.0 },
            top: Some(45.0),
            bottom: Some(-45.0),
            p: 48.0,
        },
    ];
    let hs = [10.0, 7.5, 5.0, 3.75, 2.5];
    for case in &cases {
        println!("### {}\n", case.name);
        println!(
            "| mesh mm | dofs | increments | Newton its | factorisations | total s | ms / iteration | ms / factorisation | height mm | shortening mm | twist deg |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        let mut rows = Vec::new();
        for &h in &hs {
            let spec = PillowSpec {
                length_mm: 300.0,
                width_mm: 40.0,
                mesh_size_mm: h,
                zone: RectMm { x0: 5.0, y0: 5.0, x1: 295.0, y1: 35.0 },
                valve: None,
                materials: materials.clone(),
                boundary: case.boundary,
                bending: true,
                model: fspa::fem::pillow::ShellModel::Fabric,
                membrane: None,
                texture_edge_mm: None,
                outline: None,
                diagonals: Default::default(),
            };
            let ft = case.top.map(|a| FaceField::Uniform(Tensor2::from_angle(a.to_radians(), 1.0)));
            let fb = case.bottom.map(|a| FaceField::Uniform(Tensor2::from_angle(a.to_radians(), 1.0)));
            fn d(f: &Option<FaceField>) -> FaceDesign<'_> {
                match f {
                    Some(f) => FaceDesign::Continuous { field: f, vf: 0.5 },
                    None => FaceDesign::Bare,
                }
            }
            let (dt, db) = (d(&ft), d(&fb));
            let t0 = Instant::now();
            let (mut m, start) = build(&spec, &dt, &db).expect("model");
            let (eq, rep) = m
                .solve(&[case.p], &SolverSettings { max_step_kpa: 10.0, ..Default::default() }, &start, &Silent)
                .map_err(|e| e.0)
                .expect("converges");
            let total = t0.elapsed().as_secs_f64();
            let ms = measure(&m.mesh, &eq[0].x, case.p, eq[0].volume);
            println!(
                "| {h} | {} | {} | {} | {} | {:.2} | {:.1} | {:.1} | {:.3} | {:.3} | {:+.2} |",
                rep.dofs,
                rep.steps.len(),
                rep.newton_iterations,
                rep.factorizations,
                total,
                1e3 * total / rep.newton_iterations.max(1) as f64,
                1e3 * rep.factor_seconds / rep.factorizations.max(1) as f64,
                ms.inflation_height_mm,
                ms.axial_shortening_mm,
                ms.twist_deg
            );
            rows.push((h, total, ms.inflation_height_mm, ms.axial_shortening_mm, ms.twist_deg));
        }
        // Richardson extrapolation from h = 10, 5, 2.5 (refinement ratio 2; observed order from the three)
        let pick = |h: f64| rows.iter().find(|r| (r.0 - h).abs() < 1e-9).copied().expect("mesh in the sweep");
        let (r1, r2, r3) = (pick(10.0), pick(5.0), pick(2.5));
        let richardson = |a: f64, b: f64, c: f64| {
            let order = ((a - b) / (b - c)).abs().log2();
            (c + (c - b) / (2f64.powf(order) - 1.0), order)
        };
        let (hr, ho) = richardson(r1.2, r2.2, r3.2);
        let (sr, so) = richardson(r1.3, r2.3, r3.3);
        let (tr, to) = richardson(r1.4, r2.4, r3.4);
        println!(
            "\nRichardson reference (h = 10, 5, 2.5): height {hr:.3} mm (observed order {ho:.2}), shortening {sr:.3} mm (order {so:.2}), twist {tr:+.2} deg (order {to:.2}).\n"
        );
        println!("| mesh mm | total s | height error | shortening error | twist error |\n|---|---|---|---|---|");
        for r in &rows {
            let te = if tr.abs() > 1e-6 { format!("{:+.2} %", 100.0 * (r.4 / tr - 1.0)) } else { "-".into() };
            println!(
                "| {} | {:.2} | {:+.2} % | {:+.2} % | {te} |",
                r.0,
                r.1,
                100.0 * (r.2 / hr - 1.0),
                100.0 * (r.3 / sr - 1.0)
            );
        }
        println!();
    }

    load_steps(&materials);
}

/// The load-stepping knobs (largest increment, residual tolerance) against the error of the
/// result, on the helix at the default 5 mm mesh; reference: increments of 1 kPa, tolerance 1e-12.
fn load_steps(materials: &MaterialPair) {
    let spec = PillowSpec {
        length_mm: 300.0,
        width_mm: 40.0,
        mesh_size_mm: 5.0,
        zone: RectMm { x0: 5.0, y0: 5.0, x1: 295.0, y1: 35.0 },
        valve: None,
        materials: materials.clone(),
        boundary: Boundary::ClampedStart { length_mm: 5.0 },
        bending: true,
        model: fspa::fem::pillow::ShellModel::Fabric,
        membrane: None,
        texture_edge_mm: None,
        outline: None,
        diagonals: Default::default(),
    };
    let (ft, fb) = (
        FaceField::Uniform(Tensor2::from_angle(45f64.to_radians(), 1.0)),
        FaceField::Uniform(Tensor2::from_angle(-45f64.to_radians(), 1.0)),
    );
    let (dt, db) = (FaceDesign::Continuous { field: &ft, vf: 0.5 }, FaceDesign::Continuous { field: &fb, vf: 0.5 });
    let p = 48.0;
    let run = |max_step: f64, tol: f64| {
        let t0 = Instant::now();
        let (mut m, start) = build(&spec, &dt, &db).expect("model");
        let s = SolverSettings { max_step_kpa: max_step, tol, ..Default::default() };
        let r = m.solve(&[p], &s, &start, &Silent);
        let secs = t0.elapsed().as_secs_f64();
        match r {
            Ok((eq, rep)) => {
                let ms = measure(&m.mesh, &eq[0].x, p, eq[0].volume);
                Some((secs, rep.steps.len(), rep.cutbacks, rep.newton_iterations, ms.twist_deg, ms.inflation_height_mm))
            }
            Err(_) => None,
        }
    };
    let reference = run(1.0, 1e-12).expect("reference converges");
    println!(
        "### Load stepping: +-45 deg helix, 300 x 40, 5 mm mesh, 48 kPa (reference: 1 kPa increments, tolerance 1e-12: twist {:+.4} deg, height {:.4} mm)\n",
        reference.4, reference.5
    );
    println!(
        "| max increment kPa | tolerance | increments | cut back | Newton its | total s | twist error deg | height error mm |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (dp, tol) in [
        (1.0, 1e-8),
        (2.0, 1e-8),
        (5.0, 1e-8),
        (10.0, 1e-8),
        (20.0, 1e-8),
        (48.0, 1e-8),
        (5.0, 1e-4),
        (5.0, 1e-6),
        (5.0, 1e-10),
    ] {
        let mark = if dp == 5.0 && tol == 1e-8 { " (default)" } else { "" };
        match run(dp, tol) {
            Some((secs, incs, cuts, its, tw, ht)) => println!(
                "| {dp}{mark} | {tol:.0e} | {incs} | {cuts} | {its} | {secs:.2} | {:.1e} | {:.1e} |",
                (tw - reference.4).abs(),
                (ht - reference.5).abs()
            ),
            None => println!("| {dp}{mark} | {tol:.0e} | - | - | - | - | failed | failed |"),
        }
    }
    println!();
}
