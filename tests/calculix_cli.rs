//! Code verification of the shell model against CalculiX (issue 11), reduced to fit the CI: a
//! 300 x 40 mm half pillow of fibres across its width at 0.5 kPa, where it inflates by bending
//! (no face buckles, so the static procedure converges), at a 2.5 mm mesh. The deck `fspa export
//! --format inp --half --procedure static` writes must run to completion in CalculiX (Debian's
//! calculix-ccx, installed by tests/run.sh), and both codes' one-face heights must agree with each
//! other and with the cross-section's elastica within 0.5 %. The converged
//! comparison is the benchmark `python3 benches/calculix.py` (BENCHMARKS.md, "Code verification
//! in bending").

mod common;

use common::elastica::{elastica_height, fibre_modulus};
use common::*;

#[test]
fn the_half_deck_runs_in_calculix_and_agrees_with_the_shell_model_and_the_elastica() {
    if !std::path::Path::new("/usr/bin/ccx").exists() {
        match std::env::var("FSPA_CCX_SKIP") {
            Ok(why) => {
                println!("SKIPPED: the CalculiX comparison: {why}");
                eprintln!("SKIPPED: the CalculiX comparison: {why}");
                return;
            }
            Err(_) => {
                panic!("/usr/bin/ccx is missing: run the suite with `sh tests/run.sh`, which installs calculix-ccx")
            }
        }
    }
    let tmp = TempDir::new("ccx");
    let out = tmp.path().join("rows.json");
    let work = tmp.path().join("work");
    let script = root().join("benches/calculix.py");
    py_path(
        &script,
        &[
            "--fspa",
            env!("CARGO_BIN_EXE_fspa"),
            "--cases",
            "90@0.5",
            "--meshes",
            "2.5",
            "--procedure",
            "static",
            "--keep",
            work.to_str().unwrap(),
            "--json",
            out.to_str().unwrap(),
        ],
    );
    let rows = json(&out);
    let row = &rows[0];
    assert_eq!(row["note"], "", "{row}");
    let (f, c) = (&row["fspa"], &row["ccx"]);
    let reference = elastica_height(fibre_modulus() * 0.3f64.powi(3) / 12.0, 0.5e-3, 40.0);
    let (hf, hc) = (f["height"].as_f64().unwrap(), c["height"].as_f64().unwrap());
    // measured at this mesh: fspa 2.147 mm, CalculiX 2.146 mm (its quadratic shells converged
    // to 0.05 %), the elastica 2.149 mm
    assert!((hf - hc).abs() / hc < 0.005, "one-face height {row}");
    assert!((hc - reference).abs() / reference < 0.005, "CalculiX {hc} mm against the elastica's {reference} mm");
    assert!((hf - reference).abs() / reference < 0.005, "fspa {hf} mm against the elastica's {reference} mm");
    // the mirror-symmetric pillow does not shift sideways
    assert!(f["sideways"].as_f64().unwrap().abs() < 1e-6 && c["sideways"].as_f64().unwrap().abs() < 1e-6, "{row}");
}
