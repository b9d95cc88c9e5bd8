//! End-to-end tests of `fspa verify` (issue 7): the texture as fabricated against the continuous
//! design and the classical stripes; every number in the report recomputed from its parts;
//! warnings; caching; bad input.

mod common;

use common::*;

/// A small optimised twisting actuator (fast enough for CI) with `extra` appended.
fn twist_scene(extra: &str) -> String {
    format!(
        r#"version = 1
name = "small-twist"
[sheet]
length_mm = 120
width_mm = 24
seal_band_mm = 4
[sheet.valve]
end = "none"
[orientation.top]
kind = "optimise"
[orientation.bottom]
kind = "optimise"
[pattern]
pitch_mm = 8
[simulation]
mesh_size_mm = 4
boundary = "clamped-start"
[optimisation]
objective = "twist"
twist_deg = 60
pressures_kpa = [30]
max_iterations = 6
[verify]
pressures_kpa = [20, 30]
texture_edge_mm = 2
{extra}
"#
    )
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn verify_reports_every_case_and_the_shares_it_claims() {
    let tmp = TempDir::new("verify");
    let scene = write_scene(tmp.path(), "t.toml", &twist_scene("min_retention = 1.0"));
    let out = tmp.path().join("out");
    let o = fspa(&["verify", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let v = json(&out.join("verify/verification.json"));
    let kinds: Vec<&str> = v["cases"].as_array().unwrap().iter().map(|c| c["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["continuous", "texture", "texture-coarse", "texture-coarser", "stripes"]);
    let cases = v["cases"].as_array().unwrap();
    let mesh: Vec<f64> = cases.iter().map(|c| f(&c["mesh_mm"])).collect();
    assert_eq!(
        mesh,
        [4.0, 2.0, 4.0, 8.0, 2.0],
        "texture mesh defaults to pitch / 4, the check meshes 2 and 4 times that"
    );
    let perf = |i: usize| -> Vec<f64> { cases[i]["performance"].as_array().unwrap().iter().map(f).collect() };
    for (i, c) in cases.iter().enumerate() {
        assert!(c["failure"].is_null(), "{c}");
        assert_eq!(c["measures"].as_array().unwrap().len(), 2);
        // the performance of a twisting design is its twist angle
        for (m, p) in c["measures"].as_array().unwrap().iter().zip(perf(i)) {
            assert_eq!(f(&m["twist_deg"]), p);
        }
        assert!(c["objective"].as_array().unwrap().iter().all(|j| f(j).is_finite() && f(j) >= 0.0));
    }
    // the optimised design twists the intended way, and harder at the higher pressure
    assert!(perf(0)[1] > perf(0)[0] && perf(0)[0] > 1.0, "{:?}", perf(0));
    for k in 0..2 {
        assert!((f(&v["retention"][k]) - perf(1)[k] / perf(0)[k]).abs() < 1e-12);
        assert!((f(&v["baseline_ratio"][k]) - perf(4)[k] / perf(0)[k]).abs() < 1e-12);
        assert!((f(&v["mesh_change"][k]) - (perf(1)[k] - perf(2)[k]).abs() / perf(1)[k].abs()).abs() < 1e-12);
        // the mesh error from the three textured meshes, recomputed: observed order, then
        // Roache's index with Fs = 1.25 (order >= 0.5) or the conservative Fs = 3 at order 1
        let e = &v["mesh_error"][k];
        let (f1, f2, f3) = (perf(1)[k], perf(2)[k], perf(3)[k]);
        let ratio = (f3 - f2) / (f2 - f1);
        let order = (ratio > 1.0).then(|| ratio.ln() / 2f64.ln());
        assert_eq!(e["order"].as_f64(), order, "{e}");
        let (p, fs) = match order {
            Some(p) if p >= 0.5 => (p.min(2.0), 1.25),
            _ => (1.0, 3.0),
        };
        let error = fs * (f2 - f1).abs() / (2f64.powf(p) - 1.0);
        assert!((f(&e["error"]) - error).abs() < 1e-9 * (1.0 + error), "{e} vs {error}");
        let rel = error / f1.abs().max(perf(0)[k].abs());
        assert!((f(&e["relative_error"]) - rel).abs() < 1e-9 * (1.0 + rel), "{e}");
        assert_eq!(e["extrapolated"].is_null(), !order.is_some_and(|p| p >= 0.5));
    }
    // textures are binarised at half stiff, the stripes exactly so
    let share = |i: usize| f(&cases[i]["stiff_area_share"]);
    assert!((share(1) - 0.5).abs() < 0.08 && (share(4) - 0.5).abs() < 0.05, "{} {}", share(1), share(4));
    assert!(cases[0]["stiff_area_share"].is_null());
    // min_retention = 1 makes any loss a warning, with the remedy
    assert!(err.contains("the texture keeps only") && err.contains("pattern.pitch_mm"), "{err}");
    let table = Csv::read(&out.join("verify/verification.csv"));
    assert_eq!(table.rows.len(), 5 * 2);
    assert_eq!(table.cell(0, "case"), "Continuous");
    assert!(table.numbers("max_strain").iter().all(|e| e.is_finite() && *e > 0.0));
    let csv = std::fs::read_to_string(out.join("verify/verification.csv")).unwrap();
    let lower = csv.to_lowercase();
    assert!(!lower.split(|c: char| !c.is_ascii_alphanumeric()).any(|w| w == "nan" || w == "inf"), "{csv}");
    let svg = std::fs::read_to_string(out.join("verify/verification.svg")).unwrap();
    assert!(svg.contains("texture as fabricated") && svg.contains("+-45 deg stripes"));
    let report = json(&out.join("report.json"));
    assert!(report["stages"]["verify"]["provenance"]["computed"].is_object());

    // a rerun reuses it; a new CAM setting does too; a new texture seed does not
    ok(fspa(&["-q", "verify", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    assert_eq!(json(&out.join("report.json"))["stages"]["verify"]["provenance"], "cached");
    let cam = twist_scene("min_retention = 1.0\n[cam]\nsheet_margin_mm = 7");
    write_scene(tmp.path(), "t.toml", &cam);
    ok(fspa(&["-q", "verify", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    assert_eq!(json(&out.join("report.json"))["stages"]["verify"]["provenance"], "cached");
    write_scene(
        tmp.path(),
        "t.toml",
        &twist_scene("min_retention = 0.0").replace("pitch_mm = 8", "pitch_mm = 8\nseed = 2"),
    );
    let o = fspa(&["verify", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success());
    assert!(json(&out.join("report.json"))["stages"]["verify"]["provenance"]["computed"].is_object());
    // with min_retention = 0 only a texture that works against its design (negative share) warns
    let v = json(&out.join("verify/verification.json"));
    let worst = v["retention"].as_array().unwrap().iter().map(f).fold(f64::INFINITY, f64::min);
    assert_eq!(stderr(&o).contains("the texture works against its design"), worst < 0.0, "{worst}: {}", stderr(&o));
    assert!(!stderr(&o).contains("the texture keeps only"), "{}", stderr(&o));

    // identical inputs, byte-identical outputs (wall times live in report.json only), also with
    // one thread, where the cases are solved one after the other instead of two at a time
    let again = tmp.path().join("again");
    ok(fspa_env(
        &["-q", "verify", scene.to_str().unwrap(), "--out", again.to_str().unwrap(), "--force"],
        &[("RAYON_NUM_THREADS", "1")],
    ));
    let files = files_below(&out);
    assert_eq!(files, files_below(&again));
    for f in files.iter().filter(|f| !f.ends_with("report.json")) {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{} differs",
            f.display()
        );
    }
    assert!(json(&again.join("report.json"))["stages"]["verify"]["case_seconds"][1].as_f64().unwrap() > 0.0);
}

/// `verify.start = "nested"` and `"design"`: every textured case is started from the one before
/// (coarsest first, the stripes from the finest texture), the coarsest from the flat sheet or
/// from the continuous design's equilibrium; every case reaches every pressure, and the
/// continuous case is the same either way.
#[test]
fn nested_and_design_starts_chain_the_cases_from_the_flat_sheet_or_the_design() {
    let tmp = TempDir::new("verify-start");
    let mut continuous = Vec::new();
    for (mode, from_design) in [("nested", false), ("design", true)] {
        let scene = write_scene(tmp.path(), &format!("{mode}.toml"), &twist_scene(&format!("start = \"{mode}\"")));
        let out = tmp.path().join(mode);
        ok(fspa(&["-q", "verify", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
        let v = json(&out.join("verify/verification.json"));
        let cases = v["cases"].as_array().unwrap();
        let case = |kind: &str| cases.iter().find(|c| c["kind"] == kind).unwrap_or_else(|| panic!("{kind}: {v}"));
        let label = |kind: &str| case(kind)["label"].as_str().map(str::to_string);
        let from = |kind: &str| case(kind)["started_from"].as_str().map(str::to_string);
        assert_eq!(from("continuous"), None, "{mode}");
        assert_eq!(from("texture-coarser"), if from_design { label("continuous") } else { None }, "{mode}");
        assert_eq!(from("texture-coarse"), label("texture-coarser"), "{mode}");
        assert_eq!(from("texture"), label("texture-coarse"), "{mode}");
        assert_eq!(from("stripes"), label("texture"), "{mode}");
        for c in cases {
            assert!(c["failure"].is_null(), "{mode}: {c}");
            let p: Vec<f64> = c["performance"].as_array().unwrap().iter().map(f).collect();
            assert!(p.len() == 2 && p.iter().all(|x| x.is_finite()), "{mode}: {c}");
        }
        continuous.push(case("continuous")["measures"].clone());
    }
    assert_eq!(continuous[0], continuous[1]);
}

/// Transverse stripes on the top face, a bare bottom: the classical C-bend, `length_mm` long,
/// verified at 20 kPa with `verify_extra` in its `[verify]` section.
fn stripes_scene(length_mm: u32, verify_extra: &str) -> String {
    format!(
        "version = 1\n[sheet]\nlength_mm = {length_mm}\nwidth_mm = 24\nseal_band_mm = 4\n[sheet.valve]\nend = \"none\"\n\
         [orientation.top]\nkind = \"stripes\"\nangle_deg = 90\n[orientation.bottom]\nkind = \"bare\"\n\
         [pattern]\npitch_mm = 8\n[simulation]\nmesh_size_mm = 4\n[verify]\npressures_kpa = [20]\n{verify_extra}"
    )
}

#[test]
fn a_classical_scene_is_its_own_baseline() {
    let tmp = TempDir::new("verify-stripes");
    let text = &stripes_scene(100, "texture_edge_mm = 2\n");
    let scene = write_scene(tmp.path(), "c.toml", text);
    let out = tmp.path().join("out");
    ok(fspa(&["-q", "verify", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let v = json(&out.join("verify/verification.json"));
    assert_eq!(v["baseline"], "c-bend");
    assert_eq!(v["performance"], "bending");
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 5);
    // the stripes case is the scene's texture: same numbers, not simulated twice
    assert_eq!(cases[4]["measures"], cases[1]["measures"]);
    assert!(cases[4]["label"].as_str().unwrap().contains("the scene's texture"));
    assert!((f(&v["baseline_ratio"][0]) - f(&v["retention"][0])).abs() < 1e-15);
    // the classical C-bend bends into a C, the striped face outside (its gaps stretch along the
    // axis while the bare face's hoop tension cancels its axial strain: BENCHMARKS.md, "The
    // classical C-bend's mechanism"), continuous and as cut on the finest mesh and the first
    // check mesh (measured -3.74, -1.80 and -2.53 degrees); the coarsest, 8 mm, is the pitch
    // itself, one triangle across a stripe, and does not bend (+0.07)
    for c in &cases[..3] {
        let bend = f(&c["performance"][0]);
        assert!(bend < -1.0, "{}: bend angle {bend} deg", c["label"]);
    }

    // `fspa run` verifies a scene with a [verify] section (reusing this result), and not one without
    let run_out = tmp.path().join("run");
    std::fs::create_dir_all(&run_out).unwrap();
    std::fs::copy(out.join("verify/verification.json"), {
        std::fs::create_dir_all(run_out.join("verify")).unwrap();
        run_out.join("verify/verification.json")
    })
    .unwrap();
    ok(fspa(&["-q", "run", scene.to_str().unwrap(), "--out", run_out.to_str().unwrap()]));
    assert_eq!(json(&run_out.join("report.json"))["stages"]["verify"]["provenance"], "cached");
    // the job sheet of `fspa verify` carries the verification on its own; that of `fspa run`
    // puts it under the prediction, beside the simulated shape
    check_jobsheet(&out.join("jobsheet.html"), &["design", "verification"], false);
    check_jobsheet(&run_out.join("jobsheet.html"), &["design", "prediction"], true);
    let page = std::fs::read_to_string(run_out.join("jobsheet.html")).unwrap();
    let retention = format!("<b>{:.1} %</b>", 100.0 * f(&v["retention"][0]));
    assert!(page.contains("Verification: the texture as cut") && page.contains(&retention), "retention {retention}");
    let plain = write_scene(
        tmp.path(),
        "plain.toml",
        &text.replace("[verify]\npressures_kpa = [20]\ntexture_edge_mm = 2\n", ""),
    );
    let plain_out = tmp.path().join("plain");
    ok(fspa(&["-q", "run", plain.to_str().unwrap(), "--out", plain_out.to_str().unwrap()]));
    assert!(json(&plain_out.join("report.json"))["stages"]["verify"].is_null());
    assert!(!plain_out.join("verify").exists());
}

#[test]
fn edge_refined_textures_are_finer_along_the_patches_only() {
    let tmp = TempDir::new("verify-edges");
    let text = stripes_scene(64, "baseline = \"none\"\n");
    let run = |name: &str, extra: &str| {
        let scene = write_scene(tmp.path(), &format!("{name}.toml"), &format!("{text}{extra}"));
        let out = tmp.path().join(name);
        let o = fspa(&["verify", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        (json(&out.join("verify/verification.json")), stderr(&o))
    };
    let (uniform, _) = run("uniform", "texture_edge_mm = 2\n");
    // the default: a sixteenth of the pitch
    let (refined, err) = run("refined", "");
    let dofs = |v: &serde_json::Value, i: usize| v["cases"][i]["dofs"].as_u64().unwrap();
    // texture, coarse, coarser: refined to 0.5, 1 and 2 mm at the edges on 2, 4 and 8 mm meshes
    for (i, e) in [(1, 0.5), (2, 1.0), (3, 2.0)] {
        assert_eq!(refined["cases"][i]["edge_mesh_mm"].as_f64(), Some(e));
        assert!(uniform["cases"][i]["edge_mesh_mm"].is_null());
        assert!(dofs(&refined, i) > dofs(&uniform, i), "{i}");
    }
    // refinement only where the phases meet (and not on the bare bottom face): far fewer dofs
    // than a uniform 0.5 mm mesh of both faces
    let uniform_fine = 3 * 2 * (64 * 2 + 1) * (24 * 2 + 1);
    assert!(10 * dofs(&refined, 1) < 6 * uniform_fine, "{} vs {uniform_fine}", dofs(&refined, 1));
    // the stiff share is the stripes' on every mesh
    for i in 1..4 {
        let share = refined["cases"][i]["stiff_area_share"].as_f64().unwrap();
        assert!((share - 0.5).abs() < 0.02, "{i}: {share}");
    }
    assert!(err.contains("at edges") && err.contains("texture mesh error"), "{err}");
}

#[test]
fn the_default_refinement_of_a_large_sheet_is_refused_by_verify_only() {
    let tmp = TempDir::new("verify-large");
    let text = "version = 1\n[sheet]\nlength_mm = 600\nwidth_mm = 300\n[orientation.top]\nkind = \"stripes\"\n\
                angle_deg = 45\n[orientation.bottom]\nkind = \"stripes\"\nangle_deg = -45\n[pattern]\npitch_mm = 8\n";
    let scene = write_scene(tmp.path(), "large.toml", text);
    let out = tmp.path().join("out");
    let o = fspa(&["verify", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("verify.texture_edge_mm") && stderr(&o).contains("use at least"), "{}", stderr(&o));
    assert!(!out.exists());
    // the other commands do not verify and do not mind
    let o = fspa(&["check", scene.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_verify_settings_are_refused() {
    for (extra, field) in [
        ("texture_mesh_mm = -1", "verify.texture_mesh_mm"),
        ("texture_mesh_mm = 7", "verify.texture_mesh_mm"),
        ("texture_edge_mm = 3", "verify.texture_edge_mm"),
        ("texture_edge_mm = 0.001", "verify.texture_edge_mm"),
        ("texture_edge_mm = 0.03", "verify.texture_edge_mm"),
        ("max_mesh_change = 0.1", "max_mesh_change"),
        ("min_retention = 1.5", "verify.min_retention"),
        ("pressures_kpa = []", "verify.pressures_kpa"),
        ("baseline = \"zigzag\"", "baseline"),
    ] {
        let tmp = TempDir::new("verify-bad");
        let text = twist_scene("")
            .replace("[verify]\npressures_kpa = [20, 30]\ntexture_edge_mm = 2", &format!("[verify]\n{extra}"));
        let scene = write_scene(tmp.path(), "bad.toml", &text);
        let out = tmp.path().join("out");
        let o = fspa(&["verify", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{extra}: {}", stderr(&o));
        assert!(stderr(&o).contains(field), "{extra}: {}", stderr(&o));
        assert!(!out.exists(), "{extra}: something was written");
    }
}
