//! The shell model in bending against an analytic reference: a long pillow whose fibres run
//! across its width, at a pressure so low that it inflates by bending (one-face height seven
//! sheet thicknesses), has at mid length the cross-section of the pressurised inextensible
//! elastica. Its hinged ends sit on the seam, free to draw together; its rigidity is the plate's
//! `t^3 / 12` times the composite's plane-stress modulus along the fibres. The elastica is solved
//! by shooting, independently of fspa (tests/common/elastica.rs; BENCHMARKS.md, "Code
//! verification in bending": fspa, CalculiX and this reference agree within 0.1 % at 1.25 mm).
//! And the membrane's fibres where they cross the mesh lines: a short pillow at 45 degrees
//! against CalculiX's height, and an outline mesh against the structured one, each with the
//! fibres averaged at the nodes (the shell model's default) and with each triangle's whole law,
//! which locks.

mod common;

use common::elastica::{elastica_height, fibre_modulus};
use common::*;

/// `fspa simulate` of a free or start-clamped shell pillow, both faces of the composite at one
/// fibre angle, and its simulation.json.
struct Pillow<'a> {
    /// the sheet: `length_mm` x 40 mm, or with `outline` the constrained Delaunay mesh of that
    /// rectangle drawn in an SVG (its tip given, so that the outline is meshed)
    outline: bool,
    length_mm: f64,
    angle_deg: f64,
    mesh_mm: f64,
    kpa: f64,
    boundary: &'a str,
    /// further `[simulation]` lines
    extra: &'a str,
}

impl Pillow<'_> {
    fn simulate(&self, dir: &std::path::Path, tag: &str) -> serde_json::Value {
        let Pillow { outline, length_mm, angle_deg, mesh_mm, kpa, boundary, extra } = self;
        let sheet = if *outline {
            std::fs::write(
                dir.join("rect.svg"),
                format!(
                    "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{length_mm}mm\" height=\"40mm\" \
                     viewBox=\"0 0 {length_mm} 40\"><path d=\"M 0,0 L {length_mm},0 L {length_mm},40 L 0,40 Z\"/></svg>\n"
                ),
            )
            .unwrap();
            format!("outline = \"rect.svg\"\nassembly = \"two-sheets\"\ntip_mm = [{length_mm}, 20]")
        } else {
            format!("length_mm = {length_mm}\nwidth_mm = 40")
        };
        let scene = write_scene(
            dir,
            &format!("{tag}.toml"),
            &format!(
                r#"version = 1
name = "pillow"
[sheet]
{sheet}
seal_band_mm = 0.1
[sheet.valve]
end = "none"
[orientation.top]
kind = "uniform"
angle_deg = {angle_deg}
[orientation.bottom]
kind = "same-as-top"
[simulation]
model = "shell"
mesh_size_mm = {mesh_mm}
pressures_kpa = [{kpa}]
boundary = "{boundary}"
{extra}
"#
            ),
        );
        let out = dir.join(format!("out-{tag}"));
        ok(fspa(&["-q", "simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
        json(&out.join("simulate/simulation.json"))
    }
}

fn height(dir: &std::path::Path, h: f64) -> f64 {
    let pillow = Pillow {
        outline: false,
        length_mm: 300.0,
        angle_deg: 90.0,
        mesh_mm: h,
        kpa: 0.5,
        boundary: "clamped-start",
        extra: "",
    };
    let sim = pillow.simulate(dir, &format!("across-{h}"));
    // both faces' separation at mid length: twice one face's height (mirror-symmetric pillow)
    0.5 * sim["measures"][0]["inflation_height_mm"].as_f64().unwrap()
}

#[test]
fn a_pillow_inflating_by_bending_has_the_elastica_s_height_at_mid_length() {
    let d = fibre_modulus() * 0.3f64.powi(3) / 12.0;
    let reference = elastica_height(d, 0.5e-3, 40.0);
    // the reference itself: between the hinged arc's flat start and a half circle
    assert!(reference > 2.0 && reference < 40.0 / std::f64::consts::PI, "{reference}");
    let tmp = TempDir::new("bending");
    let (coarse, fine) = (height(tmp.path(), 2.5), height(tmp.path(), 1.25));
    let err = |v: f64| (v - reference).abs() / reference;
    // measured: 2.1474 and 2.1487 mm against 2.1488 (0.06 and 0.005 %); with the curvature
    // from each fit's own second derivatives 2.105 and 2.135 mm (2.0 and 0.65 %), and with the
    // mesh's diagonals run toward the centre as well 2.509 and 2.324 mm (17 and 8 % high)
    assert!(err(fine) < 0.002, "h = 1.25 mm: {fine} mm against the elastica's {reference} mm");
    assert!(err(fine) < err(coarse), "converging: {coarse} -> {fine} mm, elastica {reference} mm");
}

/// One-face height at mid length of a free 80 x 40 mm shell pillow with its fibres at 45
/// degrees on both faces, at 0.1 kPa, and the fibre treatment the report names.
fn oblique(dir: &std::path::Path, h: f64, membrane: &str) -> (f64, String) {
    let pillow = Pillow {
        outline: false,
        length_mm: 80.0,
        angle_deg: 45.0,
        mesh_mm: h,
        kpa: 0.1,
        boundary: "free",
        extra: membrane,
    };
    let sim = pillow.simulate(dir, &format!("oblique-{h}-{}", membrane.len()));
    let fibres = sim["model"]["fibres"].as_str().unwrap_or("").to_string();
    (0.5 * sim["measures"][0]["inflation_height_mm"].as_f64().unwrap(), fibres)
}

#[test]
fn fibres_crossing_the_mesh_lines_do_not_lock_the_shell_model() {
    // CalculiX's quadratic shells on the same pillow: 1.444 / 1.528 / 1.550 mm at 2.5 / 1.25 /
    // 0.625 mm (BENCHMARKS.md, "Code verification in bending"); fspa with the fibres averaged
    // at the nodes 1.515 / 1.534 / 1.542 mm, with each triangle's whole law 1.245 / 1.399 /
    // 1.495 mm (half the union jack's triangles have no edge along the fibres, and there each
    // triangle's fibre stretch is a constraint on the bent surface)
    let reference = 1.550;
    let tmp = TempDir::new("oblique");
    let (nodal, fibres) = oblique(tmp.path(), 1.25, "");
    assert_eq!(fibres, "nodal-fibres", "the shell model's default");
    assert!((nodal - reference).abs() / reference < 0.02, "{nodal} mm against CalculiX's {reference} mm");
    let (locked, fibres) = oblique(tmp.path(), 1.25, "membrane = \"triangles\"");
    assert_eq!(fibres, "triangles");
    assert!(locked < 0.93 * reference, "{locked} mm: the triangles no longer lock?");
}

#[test]
fn nodal_fibres_keep_an_outline_mesh_from_locking() {
    // The 80 x 40 mm pillow with its fibres across, free, at 0.5 kPa, 1.25 mm: on the outline
    // mesh the fibres cross nearly every triangle's edges, and with each triangle's whole law its
    // shortening (fspa's own measure) was 8.8 % below the union jack's (0.17882 against 0.19608
    // mm); with the fibres averaged at the nodes 0.44 % (0.19521). BENCHMARKS.md, "On an outline
    // mesh" (there with CalculiX's measure: 0.28633 against CalculiX's 0.2900 mm at 0.625 mm).
    let tmp = TempDir::new("outline-locking");
    let run = |outline: bool, extra: &str, tag: &str| {
        let pillow =
            Pillow { outline, length_mm: 80.0, angle_deg: 90.0, mesh_mm: 1.25, kpa: 0.5, boundary: "free", extra };
        let sim = pillow.simulate(tmp.path(), tag);
        sim["measures"][0]["axial_shortening_mm"].as_f64().unwrap()
    };
    let structured = run(false, "", "structured");
    let nodal = run(true, "", "outline-nodal");
    let locked = run(true, "membrane = \"triangles\"", "outline-triangles");
    assert!(
        (nodal - structured).abs() / structured < 0.015,
        "outline {nodal} mm against the union jack's {structured} mm"
    );
    assert!(locked < 0.95 * structured, "{locked} mm: the outline mesh's triangles no longer lock?");
}
