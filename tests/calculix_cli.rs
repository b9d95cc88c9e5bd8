//! Code verification of the shell model against CalculiX (issue 11), reduced to fit the CI: two
//! 300 x 40 mm free half pillows at a 2.5 mm mesh, inflating by bending (no face buckles, so the
//! static procedure converges): fibres across the width at 0.5 kPa, and at 45 degrees at 0.1 kPa.
//! The decks `fspa export --format inp --half --procedure static` writes must run to completion in
//! CalculiX (Debian's calculix-ccx, installed by tests/run.sh); at 90 degrees both codes'
//! one-face heights must agree with each other and with the cross-section's elastica within
//! 0.5 %, and fspa's shortening at this mesh must lie within 1.5 % of CalculiX's at 0.625 mm
//! (0.26369 mm, a number of the benchmark: CalculiX's quadratic shells are still 5 % short of it
//! at 2.5 mm, and that is asserted too); at 45 degrees the heights within 1 % (6 % apart when
//! the deck binned the fibre angle by 2 degrees). A 40 x 40 mm pillow at 45 degrees, whose ends
//! bend in two directions, checks the other end of the comparison: fspa's mesh with its diagonals
//! along the fibres against CalculiX's S8R. The converged comparison is the benchmark `python3
//! benches/calculix.py` (BENCHMARKS.md, "Code verification in bending" and "Code verification at
//! 45 degrees").

mod common;

use common::elastica::{elastica_height, fibre_modulus};
use common::*;

/// Whether CalculiX is there (or the suite was told to go without it, FSPA_CCX_SKIP).
fn calculix() -> bool {
    installed("/usr/bin/ccx", "FSPA_CCX_SKIP", "the CalculiX comparison", "calculix-ccx")
}

#[test]
fn the_half_deck_runs_in_calculix_and_agrees_with_the_shell_model_and_the_elastica() {
    if !calculix() {
        return;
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
            "90@0.5,45@0.1",
            "--meshes",
            "2.5",
            "--boundary",
            "free",
            "--procedure",
            "static",
            "--keep",
            work.to_str().unwrap(),
            "--json",
            out.to_str().unwrap(),
        ],
    );
    let rows = json(&out);
    for row in rows.as_array().unwrap() {
        assert_eq!(row["note"], "", "{row}");
    }
    let at = |k: usize, m: &str| (rows[k]["fspa"][m].as_f64().unwrap(), rows[k]["ccx"][m].as_f64().unwrap());
    let reference = elastica_height(fibre_modulus() * 0.3f64.powi(3) / 12.0, 0.5e-3, 40.0);
    let (hf, hc) = at(0, "height");
    // measured at this mesh: fspa 2.147 mm, CalculiX 2.145 mm (its quadratic shells converged
    // to 0.05 %), the elastica 2.149 mm
    assert!((hf - hc).abs() / hc < 0.005, "one-face height {}", rows[0]);
    assert!((hc - reference).abs() / reference < 0.005, "CalculiX {hc} mm against the elastica's {reference} mm");
    assert!((hf - reference).abs() / reference < 0.005, "fspa {hf} mm against the elastica's {reference} mm");
    // the free end's centre at 2.5 mm: fspa 0.2630 mm (nodal fibres; 0.2549 with the membrane
    // of triangles), CalculiX 0.2503 mm; at 0.625 mm fspa 0.2652, CalculiX 0.26369, each code's
    // last change 0.3 / 1.0 %
    let converged = 0.26369;
    let (sf, sc) = at(0, "shortening");
    assert!((sf - converged).abs() / converged < 0.015, "fspa's shortening {sf} mm at 2.5 mm: {}", rows[0]);
    assert!((sc - converged).abs() / converged < 0.06, "CalculiX's shortening {sc} mm at 2.5 mm: {}", rows[0]);
    // the mirror-symmetric pillow does not shift sideways
    let (yf, yc) = at(0, "sideways");
    assert!(yf.abs() < 1e-6 && yc.abs() < 1e-6, "{}", rows[0]);
    // 45 degrees: fspa 1.705 mm (1.708 with the membrane of triangles), CalculiX 1.698 mm
    let (hf, hc) = at(1, "height");
    assert!(hf > 1.6 && (hf - hc).abs() / hc < 0.01, "one-face height at 45 degrees {}", rows[1]);
}

/// A free 40 x 40 mm pillow of fibres at 45 degrees, 0.1 kPa: its ends, most of it, bend in two
/// directions, where the linear triangles' membrane locks on the union jack (2.7 % low at
/// 0.3125 mm, still rising). With the diagonals along the fibres (`diagonals = "rising"`) fspa
/// converges from above and CalculiX's S8R (the deck's triangles paired into its cells' quadratic
/// quadrilaterals) from below, to the same pillow. A halving short of the benchmark's finest
/// meshes, fspa at 0.625 mm must stand above CalculiX at 1.25 mm by less than 1 % in height and
/// 2 % in shortening (the 2 %; both at 0.3125 mm they are 0.10 and 0.15 % apart).
#[test]
fn at_45_degrees_fibre_aligned_triangles_and_calculix_s8r_meet_from_either_side() {
    if !calculix() {
        return;
    }
    let tmp = TempDir::new("ccx45");
    let run = |mesh: &str, ccx: &str, element: &str, tag: &str| {
        bench_row(
            &tmp,
            tag,
            &[
                "--cases",
                "45@0.1",
                "--length",
                "40",
                "--meshes",
                mesh,
                "--boundary",
                "free",
                "--procedure",
                "static",
                "--diagonals",
                "rising",
                "--element",
                element,
                "--ccx",
                ccx,
            ],
        )
    };
    // CalculiX's S8R at 1.25 mm, fspa at 0.625 mm (each a halving short of the benchmark's
    // finest, 28 and 6 s)
    let c = run("1.25", "ccx", "s8r", "s8r");
    assert_eq!(c["note"], "", "{c}");
    let f = run("0.625", "/bin/false", "s6", "fspa");
    let v = |r: &serde_json::Value, code: &str, m: &str| r[code][m].as_f64().unwrap();
    // measured: fspa 0.72199 / 0.017023 mm at 0.625 mm (0.71911 / 0.016879 at 0.3125),
    // CalculiX 0.716507 / 0.016756 at 1.25 mm (0.718045 / 0.016835 at 0.625)
    for (m, apart) in [("height", 0.01), ("shortening", 0.02)] {
        let (a, b) = (v(&f, "fspa", m), v(&c, "ccx", m));
        assert!(a > b && (a - b) / b < apart, "{m}: fspa {a} above CalculiX {b} by less than {apart}: {f} {c}");
    }
}

/// The +-45 degree helix (80 x 40 mm, +45 degree fibres on the top face and -45 on the bottom,
/// start clamped, 0.1 kPa), the one case of the four measures that twists: CalculiX's S8R at
/// 5 mm on both decks that model it, the half turn (`--half-turn`: the top face, each seam node
/// tied to its image across the centre line) and both faces (each face its own seam nodes, tied
/// in displacement; the bottom face's cards in its own axes, whose y is reversed). The two decks
/// must agree with each other to 0.1 % and with fspa at the same mesh (each face's triangles along
/// its fibres) within 2 % on twist and shortening and 3 % on height. Before the bottom face's cards were
/// written in its own axes, the deck of both faces did not twist at all (CalculiX read the
/// bottom's -45 degrees as +45: a pillow that shifts sideways). The converged comparison is the
/// benchmark (BENCHMARKS.md, "Code verification of the twist").
#[test]
fn the_helix_twists_alike_in_fspa_and_in_both_of_calculix_s_decks() {
    if !calculix() {
        return;
    }
    let tmp = TempDir::new("ccx-helix");
    let run = |deck: &str| helix_row(&tmp, deck, "0.1", "5", deck);
    let (half, full) = (run("half"), run("full"));
    let v = |r: &serde_json::Value, code: &str, m: &str| r[code][m].as_f64().unwrap();
    // measured: twist 3.963 degrees in fspa, 3.933 in both decks; height 1.287 / 1.256 mm;
    // shortening -0.02401 / -0.02416 mm (the clamped helix lengthens)
    assert!(v(&full, "ccx", "twist") > 3.0, "the deck of both faces twists: {full}");
    for m in ["twist", "twist_quarter", "height", "shortening"] {
        let (a, b) = (v(&half, "ccx", m), v(&full, "ccx", m));
        assert!((a - b).abs() <= 1e-3 * b.abs(), "{m}: the half turn's {a} against both faces' {b}");
    }
    // (the clamped S8R deck's height converges from below: 1.256 / 1.302 mm at 5 / 2.5 mm, and
    // is 2.4 % below fspa's here)
    for (m, apart) in [("twist", 0.02), ("shortening", 0.02), ("height", 0.03)] {
        let (a, b) = (v(&half, "fspa", m), v(&half, "ccx", m));
        assert!((a - b).abs() <= apart * b.abs(), "{m}: fspa {a} against CalculiX {b}: {half}");
    }
    // no sideways shift: the half turn maps it to minus itself
    assert!(v(&half, "fspa", "sideways").abs() < 1e-6 && v(&full, "ccx", "sideways").abs() < 1e-4, "{full}");
}

/// The helix of the test above with a 5 mm welded seal band, meshed (two rows of cells at
/// 2.5 mm, the start's strip of it clamped), CalculiX's deck of both faces: the band its own
/// surface, tied to both chambers in displacement. Measured on the chamber (its end seam
/// x = 75 mm, the twist's chord from y = 5 to 35 mm, the height over the chamber's nodes), twist
/// and shortening must agree within 1.5 % and the height within 2.5 % (measured: twist
/// 6.551 / 6.509 degrees, shortening -0.02269 / -0.02285 mm, height 0.9254 / 0.9441 mm, the
/// heights approaching each other from either side as the meshes are refined). Until the deck
/// held the rotations only of the surface the clamp grips, it clamped the faces' slope at the
/// band's inner seam too, and CalculiX's twist stood 10 % below fspa's; while fspa meshed the
/// band in one row at every mesh, its height stood 4.7 % below CalculiX's here. The converged
/// comparison is the benchmark (BENCHMARKS.md, "Code verification of the twist").
#[test]
fn with_a_meshed_seal_band_the_helix_twists_alike_in_fspa_and_calculix() {
    if !calculix() {
        return;
    }
    let tmp = TempDir::new("ccx-helix-band");
    let row = helix_row(&tmp, "band", "5", "2.5", "full");
    let v = |code: &str, m: &str| row[code][m].as_f64().unwrap();
    assert!(v("ccx", "twist") > 5.0, "the banded helix twists: {row}");
    for (m, apart) in [("twist", 0.015), ("shortening", 0.015), ("height", 0.025)] {
        let (a, b) = (v("fspa", m), v("ccx", m));
        assert!((a - b).abs() <= apart * b.abs(), "{m}: fspa {a} against CalculiX {b}: {row}");
    }
}

/// benches/calculix.py's row for the helix (80 x 40 mm, 0.1 kPa, static, per-face diagonals, S8R)
/// with a seal band `seal` mm wide at mesh `mesh` mm on CalculiX's `deck` (`half` for the half
/// turn, `full` for both faces), its work kept under `tmp`/`tag`; the row must carry no note.
fn helix_row(tmp: &TempDir, tag: &str, seal: &str, mesh: &str, deck: &str) -> serde_json::Value {
    let row = bench_row(
        tmp,
        tag,
        &[
            "--cases",
            "helix@0.1",
            "--length",
            "80",
            "--seal",
            seal,
            "--meshes",
            mesh,
            "--procedure",
            "static",
            "--diagonals",
            "per-face",
            "--element",
            "s8r",
            "--deck",
            deck,
        ],
    );
    assert_eq!(row["note"], "", "{row}");
    row
}

/// benches/calculix.py's first row for `args` (the cases, meshes, supports and codes), with
/// this build's fspa and the work kept under `tmp`/`tag`.
fn bench_row(tmp: &TempDir, tag: &str, args: &[&str]) -> serde_json::Value {
    let out = tmp.path().join(format!("{tag}.json"));
    let keep = tmp.path().join(tag);
    let mut all =
        vec!["--fspa", env!("CARGO_BIN_EXE_fspa"), "--keep", keep.to_str().unwrap(), "--json", out.to_str().unwrap()];
    all.extend_from_slice(args);
    py_path(&root().join("benches/calculix.py"), &all);
    json(&out)[0].clone()
}

/// The bend angle, on a pillow whose bend runs along its length: 160 x 20 mm, free (the 3-2-1
/// support), 0.1 kPa, fibres along the sheet on the top face and a bare bottom (the classical
/// C-bend's faces as continua), CalculiX's S8R deck of both faces at 2.5 mm (within 0.2 % of its
/// bend at 1.25 mm) against fspa at 1.25 mm. The chords (16-48 and 112-144 mm) lie clear of the
/// end caps, and the bend is read at exactly 0.1, 0.3, 0.7 and 0.9 L (the seams interpolated),
/// so the measure does not move with the nodes. Height, shortening and bend must agree within
/// 2 % (measured: height 1.749 / 1.729 mm, shortening 0.05281 / 0.05341 mm, bend 5.457 / 5.370
/// degrees), and CalculiX's pillow must not twist (the mirror symmetry about the centre line:
/// the 0 / 90 degree pillow's deck twisted by 1.2 degrees at this size, its hoop-stiff face
/// leaving the twist nearly free). The converged comparison is the benchmark (BENCHMARKS.md,
/// "Code verification of the bend angle").
#[test]
fn a_free_pillow_bends_alike_in_fspa_and_calculix() {
    if !calculix() {
        return;
    }
    let tmp = TempDir::new("ccx-bend");
    let run = |mesh: &str, ccx: &str, tag: &str| {
        bench_row(
            &tmp,
            tag,
            &[
                "--cases",
                "axial-bare@0.1",
                "--length",
                "160",
                "--width",
                "20",
                "--meshes",
                mesh,
                "--boundary",
                "free",
                "--procedure",
                "static",
                "--element",
                "s8r",
                "--ccx",
                ccx,
            ],
        )
    };
    let c = run("2.5", "ccx", "ccx");
    assert_eq!(c["note"], "", "{c}");
    let f = run("1.25", "/bin/false", "fspa");
    let v = |r: &serde_json::Value, code: &str, m: &str| r[code][m].as_f64().unwrap();
    assert!(v(&c, "ccx", "bend_exact") > 4.0, "the pillow bends toward its fibred face: {c}");
    assert!(v(&c, "ccx", "twist").abs() < 0.05, "no twist by the mirror symmetry: {c}");
    for m in ["height", "shortening", "bend_exact"] {
        let (a, b) = (v(&f, "fspa", m), v(&c, "ccx", m));
        assert!((a - b).abs() <= 0.02 * b.abs(), "{m}: fspa {a} against CalculiX {b}: {f} {c}");
    }
}
