//! End-to-end tests of the operator's job sheet (issue 15): `fspa run` writes one
//! self-contained page of every stage that ran; `fspa cam` updates it with what it computed
//! and what the output folder already holds for the same inputs; the page parses in html5lib,
//! every inline image decodes, and headless Chromium shows it without errors or network
//! requests, rotates its 3D view and prints it on A4 (tests/python/check_jobsheet.py).

mod common;

use common::*;

/// The twisting stripes on a short pillow with every machine target and a coarse simulation.
fn scene(targets: &str) -> String {
    format!(
        r#"version = 1
name = "sheet-test"
[sheet]
length_mm = 160
width_mm = 40
[sheet.valve]
end = "start"
[orientation.top]
kind = "stripes"
angle_deg = 45
pitch_mm = 10
[orientation.bottom]
kind = "stripes"
angle_deg = -45
pitch_mm = 10
[pattern]
pitch_mm = 10
[fabrication]
targets = [{targets}]
[simulation]
mesh_size_mm = 6
pressures_kpa = [20, 40]
boundary = "clamped-start"
"#
    )
}

fn text(p: &std::path::Path) -> String {
    std::fs::read_to_string(p).unwrap()
}

#[test]
fn a_run_writes_one_page_of_every_stage_that_a_browser_shows_and_prints_on_a4() {
    let tmp = TempDir::new("jobsheet");
    let s = write_scene(tmp.path(), "sheet.toml", &scene(r#""laser", "heatpress", "embroidery""#));
    let out = tmp.path().join("out");
    ok(fspa(&["-q", "run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let page = out.join("jobsheet.html");
    let r = check_jobsheet(&page, &["design", "laser", "press", "embroidery", "prediction"], true);
    // design: 2 faces x (field, texture); laser, press and embroidery drawings; one shape per
    // pressure; the measures plot
    assert_eq!(r["png"], 4 + 2, "{r}");
    assert_eq!(r["svg"], 4, "{r}");
    let html = text(&page);
    // the numbers operators work from are the ones in the machine records
    let process = json(&out.join("heatpress/sheet-test-process.json"));
    let temp = process["heat_press"]["temperature_c"].as_f64().unwrap();
    assert!(html.contains(&format!("<b>{temp:.0} \u{00b0}C</b>")), "press temperature {temp} not on the page");
    for step in process["checklist"].as_array().unwrap() {
        let step = step.as_str().unwrap().replace('\'', "&#39;");
        assert!(html.contains(&step), "checklist step missing: {step}");
    }
    assert_eq!(html.matches("type=\"checkbox\"").count(), process["checklist"].as_array().unwrap().len());
    let work = json(&out.join("embroidery/sheet-test-worksheet.json"));
    assert!(html.contains(&format!("<b>{}</b>", work["stitches"])), "stitch count");
    let laser = json(&out.join("laser/laser.json"));
    let cut_m = laser["laser"]["cut_length_mm"].as_f64().unwrap() / 1000.0;
    assert!(html.contains(&format!("{cut_m:.2} m")), "cut length {cut_m:.2} m");
    let sim = json(&out.join("simulate/simulation.json"));
    let twist = sim["measures"][1]["twist_deg"].as_f64().unwrap();
    assert!(html.contains(&format!("<td>{twist:.2}</td>")), "twist {twist:.2} at 40 kPa");
    // provenance: the scene's digest, and no path or clock of this machine
    let digest = sha256_hex(&std::fs::read(&s).unwrap());
    assert!(html.contains(&digest), "the scene's SHA-256");
    assert!(!html.contains(tmp.path().to_str().unwrap()), "a machine path on the page");

    // identical inputs, another folder, another time zone, recomputed: the same bytes
    let again = tmp.path().join("again");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_fspa"))
        .args(["-q", "run", s.to_str().unwrap(), "--out", again.to_str().unwrap(), "--force"])
        .env("TZ", "Pacific/Kiritimati")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(&page).unwrap() == std::fs::read(again.join("jobsheet.html")).unwrap(), "not byte-identical");

    // `fspa cam --target laser` rewrites the page from what it computed and what the folder
    // holds for these inputs: the simulation (cached), not the press or embroidery it did not run
    ok(fspa(&["-q", "cam", "--target", "laser", s.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    check_jobsheet(&page, &["design", "laser", "prediction"], false);
    let html = text(&page);
    assert!(html.contains("fspa cam --target heatpress sheet.toml"), "the page says how to add the press");
    assert!(html.contains("fspa cam --target embroidery sheet.toml"), "the page says how to add the embroidery");
    let report = json(&out.join("report.json"));
    assert_eq!(report["stages"]["simulate"]["provenance"], "cached", "{report}");
}

#[test]
fn a_scene_without_simulation_or_targets_gets_a_sheet_of_its_design_that_says_what_is_missing() {
    let tmp = TempDir::new("jobsheet-plain");
    let text_of = scene("")
        .replace("[simulation]\nmesh_size_mm = 6\npressures_kpa = [20, 40]\nboundary = \"clamped-start\"\n", "");
    let s = write_scene(tmp.path(), "plain.toml", &text_of);
    let out = tmp.path().join("out");
    ok(fspa(&["-q", "pattern", s.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let page = out.join("jobsheet.html");
    check_jobsheet(&page, &["design"], false);
    let html = text(&page);
    assert!(html.contains("not a target of this scene"), "targets not asked for are named");
    assert!(html.contains("has no <code>[simulation]</code>"), "a missing simulation is named");
    assert!(!html.contains("<script>"), "no viewer script without a shape");

    // a stage's warning is in the highlighted box with its remedy: a seam longer than the bar
    // of a short sealer
    let sealer = std::fs::read_to_string(root().join("machines/impulse-sealer.toml"))
        .unwrap()
        .replace("bar_length_mm = 400.0", "bar_length_mm = 150.0")
        .replace("400 mm bar", "150 mm bar");
    std::fs::write(tmp.path().join("short-sealer.toml"), sealer).unwrap();
    let long = scene(r#""heatpress""#)
        .replace("targets = [", "sealer = \"short-sealer.toml\"\ntargets = [")
        .replace("[simulation]\nmesh_size_mm = 6\npressures_kpa = [20, 40]\nboundary = \"clamped-start\"\n", "");
    let s = write_scene(tmp.path(), "long.toml", &long);
    let out = tmp.path().join("long");
    ok(fspa(&["-q", "cam", "--target", "heatpress", s.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let page = out.join("jobsheet.html");
    check_jobsheet(&page, &["design", "press"], false);
    let html = text(&page);
    let box_start = html.find("<div class=\"warnings\"").expect("a warnings box");
    let warnings = &html[box_start..box_start + html[box_start..].find("</div>").unwrap()];
    assert!(warnings.contains("longer than the sealer bar (150 mm)"), "{warnings}");
    assert!(warnings.contains("class=\"remedy\""), "{warnings}");
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}
