//! Code verification of the shell model against CalculiX (issue 11), reduced to fit the CI:
//! the bare TPU half pillow at a 10 mm mesh, exported by `fspa export --format inp --half
//! --procedure static` (the bare pillow does not buckle, so the fast static procedure passes), must
//! run to completion in CalculiX (Debian's calculix-ccx, installed by tests/run.sh), and the two
//! codes' measures must agree as closely as this coarse mesh allows. The converged comparison
//! of all four cases is the benchmark `python3 benches/calculix.py` (BENCHMARKS.md).

mod common;

use common::*;

#[test]
fn the_half_deck_runs_in_calculix_and_agrees_with_the_shell_model() {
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
            "bare",
            "--meshes",
            "10",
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
    let rel = |k: &str| {
        let (a, b) = (f[k].as_f64().unwrap(), c[k].as_f64().unwrap());
        (a - b).abs() / b.abs()
    };
    // measured at this mesh: height 14.43 / 14.09 mm (2.4 %), shortening 4.64 / 5.15 mm (10 %)
    assert!(rel("height") < 0.04, "one-face height {row}");
    assert!(rel("shortening") < 0.15, "free-end shortening {row}");
    assert!(f["sideways"].as_f64().unwrap().abs() < 1e-6 && c["sideways"].as_f64().unwrap().abs() < 1e-6, "{row}");
}
