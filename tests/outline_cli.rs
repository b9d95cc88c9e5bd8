//! Sheet outlines from SVG and DXF files written by an independent program (ezdxf), read by
//! `fspa inspect`: the geometry against the exact figure, units, and every refusal.

mod common;
use common::*;

fn inspect(file: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["inspect", file.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    fspa(&args)
}

fn summary(o: std::process::Output) -> serde_json::Value {
    let out = ok(o);
    let start = out.find('{').expect("a JSON summary");
    serde_json::from_str(&out[start..]).unwrap()
}

#[test]
fn outlines_written_by_ezdxf_and_as_svg_read_back_as_the_exact_finger() {
    let tmp = TempDir::new("outline");
    let exact: serde_json::Value =
        serde_json::from_str(&py("write_outlines.py", &[tmp.path().to_str().unwrap()])).unwrap();
    let area = exact["area_mm2"].as_f64().unwrap();
    let arc = exact["arc_length_mm"].as_f64().unwrap();
    let tol = 0.05;
    let mut rings = Vec::new();
    for name in ["finger-mm.dxf", "finger-in.dxf", "finger-polyline.dxf", "finger.svg"] {
        let s = summary(inspect(&tmp.path().join(name), &["--seal-band-mm", "5"]));
        // symmetric about y = 20: the principal axis along x, the centroid on the line
        assert!(s["principal_axis_deg"].as_f64().unwrap().abs() < 1e-6, "{name}: {}", s["principal_axis_deg"]);
        assert!((s["centroid_mm"][1].as_f64().unwrap() - 20.0).abs() < 1e-6, "{name}: {}", s["centroid_mm"]);
        let a = s["area_mm2"].as_f64().unwrap();
        // the tip's polygon is inscribed in its arc, within the tolerance
        assert!(a < area + 1e-6 && area - a < tol * arc, "{name}: area {a} against {area}");
        for (got, want) in s["bounds_mm"].as_array().unwrap().iter().zip(exact["bounds_mm"].as_array().unwrap()) {
            assert!((got.as_f64().unwrap() - want.as_f64().unwrap()).abs() < tol, "{name}: bounds {}", s["bounds_mm"]);
        }
        // chords of sagitta tol on an arc of radius r fall short of it by about arc tol / (3 r)
        let p = s["perimeter_mm"].as_f64().unwrap();
        let short = exact["perimeter_mm"].as_f64().unwrap() - p;
        assert!(short > -1e-9 && short < 1.2 * arc * tol / (3.0 * 10.0), "{name}: perimeter {p}");
        // the texture zone, the finger 5 mm in from every edge: for a convex outline the area
        // less band x perimeter, plus band^2 x (sum of tan(half exterior angle)), here between
        // 0 and 8 band^2
        let zone = s["texture_zone_mm2"].as_f64().unwrap();
        let base = a - 5.0 * p;
        assert!(zone > base && zone < base + 8.0 * 25.0, "{name}: zone {zone} against {base}");
        assert_eq!(s["units"], if name.ends_with("-in.dxf") { "in" } else { "mm" }, "{name}");
        rings.push((name, a));
    }
    // the three DXF files describe one polygon; the SVG's arc is flattened by another rule,
    // within the same tolerance
    for (name, a) in &rings {
        let same = if name.ends_with(".dxf") { 1e-6 } else { tol * arc };
        assert!((a - rings[0].1).abs() < same, "{name}: {a} against {}", rings[0].1);
    }
    // a finer tolerance gets closer
    // three lobes: equal principal moments, no principal axis
    let t = summary(inspect(&root().join("samples/trefoil.svg"), &[]));
    assert!(t["principal_axis_deg"].is_null(), "{t}");
    let m = t["principal_moments_mm4"].as_array().unwrap();
    assert!((m[0].as_f64().unwrap() / m[1].as_f64().unwrap() - 1.0).abs() < 1e-3, "{t}");
    let fine = summary(inspect(&tmp.path().join("finger-mm.dxf"), &["--tolerance-mm", "0.001"]));
    assert!(area - fine["area_mm2"].as_f64().unwrap() < 0.001 * arc);

    // refusals: exit code 2, the file named, the fix given, nothing on stdout
    for (name, extra, want) in [
        ("finger-unitless.dxf", &[][..], "states no units"),
        ("finger-open.dxf", &[], "is open"),
        ("crossing.dxf", &[], "crosses itself"),
        ("two.dxf", &[], "holds 2 paths"),
        ("lines.dxf", &[], "LINE entities"),
        ("finger-mm.dxf", &["--seal-band-mm", "12"], "narrower than twice the seal band"),
        ("finger-mm.dxf", &["--tolerance-mm", "0"], "tolerance"),
    ] {
        let o = inspect(&tmp.path().join(name), extra);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(want) && e.contains(name), "{name}: {e}");
        assert!(!stdout(&o).contains("area_mm2"), "{name}: a summary was printed");
    }
    // the scene's word (here the flag) makes a unitless drawing mm
    let s = summary(inspect(&tmp.path().join("finger-unitless.dxf"), &["--assume-mm"]));
    assert_eq!(s["units"], "mm (assumed)");
    assert!((s["area_mm2"].as_f64().unwrap() - rings[0].1).abs() < 1e-9);
}

/// The twist-stripes-small sheet (120 x 24 mm) with the laser target, from `length_mm` and
/// `width_mm` or from `outline`.
fn scene(sheet: &str) -> String {
    format!(
        "version = 1\nname = \"rect\"\n[sheet]\n{sheet}\nseal_band_mm = 4\n[sheet.valve]\nend = \"none\"\n\
         [orientation.top]\nkind = \"stripes\"\nangle_deg = 45\n[orientation.bottom]\nkind = \"stripes\"\nangle_deg = -45\n\
         [pattern]\npitch_mm = 8\n[fabrication]\ntargets = [\"laser\"]\n"
    )
}

#[test]
fn a_rectangular_outline_file_gives_the_same_outputs_as_its_length_and_width() {
    let tmp = TempDir::new("outline-rect");
    py("write_outlines.py", &[tmp.path().to_str().unwrap()]);
    let dims = write_scene(tmp.path(), "dims.toml", &scene("length_mm = 120\nwidth_mm = 24"));
    let file = write_scene(tmp.path(), "file.toml", &scene("outline = \"rect.dxf\""));
    let (a, b) = (tmp.path().join("out-dims"), tmp.path().join("out-file"));
    ok(fspa(&["run", dims.to_str().unwrap(), "--out", a.to_str().unwrap()]));
    ok(fspa(&["run", file.to_str().unwrap(), "--out", b.to_str().unwrap()]));
    let files = files_below(&a);
    assert_eq!(files, files_below(&b));
    assert!(files.iter().any(|f| f.extension().is_some_and(|e| e == "dxf")), "{files:?}");
    for f in &files {
        let name = f.to_string_lossy();
        // report.json has wall times, the job sheet lists the inputs (the outline file among them)
        if name.ends_with("report.json") || name.ends_with("jobsheet.html") {
            continue;
        }
        assert!(std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(), "{name} differs");
    }
    let sheet = std::fs::read_to_string(b.join("jobsheet.html")).unwrap();
    assert!(sheet.contains("rect.dxf"), "the outline is one of the run's inputs");

    // refused before anything is written, naming the field or the file and the fix
    for (sheet, want, code) in [
        ("outline = \"rect.dxf\"\nlength_mm = 120", "give either the outline or the length and width", 2),
        ("outline = \"finger-mm.dxf\"\nfold_at_mm = [90, 90]", "no straight edge through sheet.fold_at_mm", 2),
        ("outline = \"finger-unitless.dxf\"", "sheet.outline_units", 2),
        ("outline = \"missing.dxf\"", "missing.dxf", 1),
        ("outline = \"rect.png\"", "not an .svg or .dxf file", 2),
        ("outline = \"rect.dxf\"\noutline_tolerance_mm = 0", "sheet.outline_tolerance_mm", 2),
        ("width_mm = 24", "sheet.length_mm", 2),
        ("length_mm = 120\nwidth_mm = 24\nfold_at_mm = [60, 24]", "sheet.fold_at_mm", 2),
    ] {
        let sc = write_scene(tmp.path(), "bad.toml", &scene(sheet));
        let out = tmp.path().join("out-bad");
        let o = fspa(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(code), "{sheet}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{sheet}: {}", stderr(&o));
        assert!(!out.exists(), "{sheet}: something was written");
    }
    // the scene's word makes a unitless drawing mm
    let sc =
        write_scene(tmp.path(), "unitless.toml", &scene("outline = \"finger-unitless.dxf\"\noutline_units = \"mm\""));
    ok(fspa(&["check", sc.to_str().unwrap()]));
}

/// A rectangle drawn as an outline and meshed as one (constrained Delaunay, the fold given so
/// the outline path is taken) against the same sheet from `length_mm`/`width_mm` (the structured
/// union jack), both at 2 mm: the same pillow within the mesh error (BENCHMARKS.md, "Outline
/// meshes": at 1 mm the two are 1 % apart on twist and height, 0.2 % on volume).
#[test]
fn a_rectangle_meshed_as_an_outline_inflates_as_the_structured_mesh_does() {
    let tmp = TempDir::new("outline-mesh");
    py("write_outlines.py", &[tmp.path().to_str().unwrap()]);
    let scene = |sheet: &str| {
        format!(
            "version = 1\nname = \"eq\"\n[sheet]\n{sheet}\nseal_band_mm = 4\n[sheet.valve]\nend = \"none\"\n\
             [orientation.top]\nkind = \"uniform\"\nangle_deg = 45\n[orientation.bottom]\nkind = \"uniform\"\nangle_deg = -45\n\
             [simulation]\nmesh_size_mm = 2\nboundary = \"clamped-start\"\npressures_kpa = [30]\n"
        )
    };
    let mut rows = Vec::new();
    for (name, sheet) in
        [("dims", "length_mm = 120\nwidth_mm = 24"), ("file", "outline = \"rect.dxf\"\nfold_at_mm = [110, 54]")]
    {
        let sc = write_scene(tmp.path(), &format!("{name}.toml"), &scene(sheet));
        let out = tmp.path().join(format!("out-{name}"));
        ok(fspa(&["-q", "simulate", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]));
        let m = std::fs::read_to_string(out.join("simulate/measures.csv")).unwrap();
        let v: Vec<f64> = m.lines().nth(1).unwrap().split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect();
        rows.push(v);
    }
    // columns: 2 shortening, 3 height, 4 twist, 8 volume
    // (measured: 4.7 %, 1.9 %, 1.0 %, 0.8 %; shortening, 3 mm of 120, is the most sensitive)
    for (col, tol) in [(2, 0.06), (3, 0.03), (4, 0.03), (8, 0.015)] {
        let (a, b) = (rows[0][col], rows[1][col]);
        assert!((a - b).abs() <= tol * a.abs(), "column {col}: structured {a}, outline mesh {b}");
    }
    // the outline's content is an input of the model: a changed file under the same name is
    // solved again, not reused
    std::fs::copy(tmp.path().join("rect-short.dxf"), tmp.path().join("rect.dxf")).unwrap();
    let out = tmp.path().join("out-file");
    ok(fspa(&["-q", "simulate", tmp.path().join("file.toml").to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let report = json(&out.join("report.json"));
    assert!(report["stages"]["simulate"]["provenance"]["computed"].is_object(), "{}", report["stages"]["simulate"]);
    let end = report["stages"]["simulate"]["measures"][0]["end_distance_mm"].as_f64().unwrap();
    assert!((rows[1][1] - end - 10.0).abs() < 0.5, "end distance {end} against {}", rows[1][1]);
}

fn check_layout(layout: &std::path::Path, stitches: Option<&std::path::Path>) -> serde_json::Value {
    let mut args = vec![layout.to_str().unwrap()];
    if let Some(s) = stitches {
        args.extend(["--stitches", s.to_str().unwrap()]);
    }
    serde_json::from_str(&py("check_outline_layout.py", &args)).unwrap()
}

/// The two outline samples end to end: texture, laser, heat press and embroidery, every file
/// read back by ezdxf and pyembroidery, every patch and stitch inside its face's texture zone,
/// the fold mapping one face onto the other, the simulation, and the finger's verification.
#[test]
fn the_finger_and_the_trefoil_run_end_to_end_inside_their_outlines() {
    let tmp = TempDir::new("outline-samples");
    for (name, fold) in [("finger", true), ("trefoil", false)] {
        let scene = root().join(format!("samples/{name}.toml"));
        let out = tmp.path().join(name);
        ok(fspa(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
        let laser: serde_json::Value = serde_json::from_str(&py(
            "check_dxf.py",
            &[out.join(format!("laser/{name}-cut.dxf")).to_str().unwrap(), "--kind", "laser"],
        ))
        .unwrap();
        assert!(laser["cuts"].as_u64().unwrap() > 10, "{name}: {laser}");
        let layout_dxf = out.join(format!("heatpress/{name}-layout.dxf"));
        py("check_dxf.py", &[layout_dxf.to_str().unwrap(), "--kind", "layout"]);
        // the embroidery of the same design (its optimum and textures reused) shares the
        // layout's frame
        ok(fspa(&["cam", scene.to_str().unwrap(), "--target", "embroidery", "--out", out.to_str().unwrap()]));
        let e = out.join("embroidery");
        let csv = e.join(format!("{name}-stitches.csv"));
        let st: serde_json::Value = serde_json::from_str(&py(
            "check_stitches.py",
            &[
                csv.to_str().unwrap(),
                e.join(format!("{name}.dst")).to_str().unwrap(),
                e.join(format!("{name}.exp")).to_str().unwrap(),
                "12.1",
            ],
        ))
        .unwrap();
        assert!(st["max_deviation_mm"].as_f64().unwrap() <= 0.05 + 1e-9, "{name}: {st}");
        let c = check_layout(&layout_dxf, Some(&csv));
        // seal band 4 mm; the zone is the outline's inward offset, flattened to 0.04 mm
        assert_eq!(c["patches_outside"], 0, "{name}: {c}");
        assert!(c["patch_clearance_mm"].as_f64().unwrap() > 4.0 - 0.05, "{name}: {c}");
        assert_eq!(c["patch_vertices_in_valve"], 0, "{name}: {c}");
        assert_eq!(c["stitches_outside"], 0, "{name}: {c}");
        assert!(c["stitch_clearance_mm"].as_f64().unwrap() > 4.0 - 0.1, "{name}: {c}");
        let areas = c["face_area_mm2"].as_array().unwrap();
        assert!((areas[0].as_f64().unwrap() - areas[1].as_f64().unwrap()).abs() < 1e-6, "{name}: {c}");
        let process = json(&out.join(format!("heatpress/{name}-process.json")));
        if fold {
            assert!(c["fold_mismatch_mm"].as_f64().unwrap() < 1e-6, "{name}: {c}");
            assert_eq!(process["assembly"], "fold");
        } else {
            assert!(c["fold_y_mm"].is_null(), "{name}: {c}");
            assert_eq!(process["assembly"], "two-sheets");
        }
        // each sample is designed (both faces optimised on the outline's mesh) to curl toward
        // its top face about the direction across its axis, and its simulation, inflated from
        // the flat sheet, reaches the optimum's equilibrium
        let o = json(&out.join("optimise/optimisation.json"));
        assert_eq!(o["report"]["starts"].as_array().unwrap().len(), 3, "{o}");
        assert_eq!(o["report"]["from_flat"], true, "{name}: {}", o["report"]);
        // history.csv marks each re-inflation from the flat sheet: a row of the previous row's
        // design (no change), as many as the report's restarts
        let h = std::fs::read_to_string(out.join("optimise/history.csv")).unwrap();
        let rows: Vec<Vec<&str>> = h.lines().skip(1).map(|l| l.split(',').collect()).collect();
        let flat: Vec<usize> = (0..rows.len()).filter(|&k| rows[k].last() == Some(&"true")).collect();
        assert_eq!(flat.len() as u64, o["report"]["flat_restarts"].as_u64().unwrap(), "{name}: {h}");
        assert!(flat.iter().all(|&k| k > 0 && rows[k][3] == "0.000000"), "{name}: {h}");
        assert!(rows.iter().all(|r| r.last() == Some(&"true") || r.last() == Some(&"false")), "{name}: {h}");
        let (b0, b1) = (
            o["initial_measures"]["bend_angle_deg"].as_f64().unwrap(),
            o["measures"][0]["bend_angle_deg"].as_f64().unwrap(),
        );
        let m = std::fs::read_to_string(out.join("simulate/measures.csv")).unwrap();
        let bend: Vec<f64> = m.lines().skip(1).map(|l| l.split(',').nth(7).unwrap().parse().unwrap()).collect();
        assert!(m.lines().skip(1).all(|l| !l.contains("NaN")));
        assert!(bend.len() == 3 && (bend[1] - b1).abs() < 0.05, "{name}: simulated {bend:?}, optimum {b1}");
        if fold {
            // the finger: far more than the best simple start (axial top, transverse bottom,
            // 12.6 degrees at 41 kPa), growing with pressure
            assert!(b0 > 5.0 && b1 > 2.5 * b0, "bend {b0} -> {b1} deg");
            assert!(bend[1] > 30.0 && bend[0] < bend[1] && bend[1] < bend[2], "bend {bend:?}");
            // its scene verifies too: the texture as cut on three outline meshes, every case
            // at every pressure, bending toward the top face less than its design, with the
            // three meshes' error estimate (BENCHMARKS.md, "The finger, end to end")
            let v = json(&out.join("verify/verification.json"));
            let csv = std::fs::read_to_string(out.join("verify/verification.csv")).unwrap();
            let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
            // every number finite (the continuous case has no edge mesh)
            let finite = |f: &&str| f.is_empty() || f.parse::<f64>().is_ok_and(f64::is_finite);
            assert!(rows.iter().all(|r| r[1..].iter().all(finite)), "{csv}");
            let cases = ["Continuous", "Texture", "TextureCoarse", "TextureCoarser", "Stripes"];
            assert_eq!(rows.len(), 3 * cases.len(), "{csv}");
            for c in cases {
                assert_eq!(rows.iter().filter(|r| r[0] == c).count(), 3, "{c}: {csv}");
            }
            let perf = |case: &str| -> Vec<f64> {
                rows.iter().filter(|r| r[0] == case).map(|r| r[5].parse().unwrap()).collect()
            };
            let (cont, tex) = (perf("Continuous"), perf("Texture"));
            assert!(cont.iter().zip(&bend).all(|(c, b)| (c - b).abs() < 0.05), "{cont:?} against {bend:?}");
            let retention: Vec<f64> = v["retention"].as_array().unwrap().iter().map(|r| r.as_f64().unwrap()).collect();
            for k in 0..3 {
                assert!(tex[k] > 0.0 && tex[k] < cont[k], "{name}: texture {tex:?}, design {cont:?}");
                assert!((retention[k] - tex[k] / cont[k]).abs() < 1e-6, "{retention:?}");
                let e = v["mesh_error"][k]["relative_error"].as_f64().unwrap();
                assert!(e.is_finite() && e > 0.0 && e < 0.15, "{}", v["mesh_error"]);
            }
        } else {
            // the trefoil's lobe reaches the 90 degrees asked for
            assert!((b1 - 90.0).abs() < 2.0 && b1 > b0, "bend {b0} -> {b1} deg");
            // its scene verifies too, on uniform meshes: every case reaches every pressure; the
            // gripper has more than one equilibrium there, and where its three textured meshes
            // reach different ones (results of both signs) the report says so rather than
            // giving the spread as a discretisation error (BENCHMARKS.md, "The trefoil, end to
            // end")
            let v = json(&out.join("verify/verification.json"));
            let cases = v["cases"].as_array().unwrap();
            assert_eq!(cases.len(), 5, "{v}");
            for c in cases {
                assert!(c["failure"].is_null(), "{c}");
                assert_eq!(c["measures"].as_array().unwrap().len(), 3, "{c}");
            }
            let perf = |k: usize| -> Vec<f64> {
                cases[k]["performance"].as_array().unwrap().iter().map(|p| p.as_f64().unwrap()).collect()
            };
            assert!(perf(0).iter().zip(&bend).all(|(c, b)| (c - b).abs() < 0.05), "{:?} against {bend:?}", perf(0));
            let warnings = v["warnings"].to_string();
            let jumps = (0..3).any(|p| {
                let (t, noise) = ([perf(1)[p], perf(2)[p], perf(3)[p]], 0.05 * perf(0)[p].abs());
                t.iter().any(|&x| x > noise) && t.iter().any(|&x| x < -noise)
            });
            assert_eq!(jumps, warnings.contains("differ in sign"), "{:?}: {warnings}", (perf(1), perf(2), perf(3)));
        }
        // the stiff share of the zone as cut, as for the rectangles' textures
        let pat = json(&out.join("laser/laser.json"));
        for f in pat["faces"].as_array().unwrap() {
            let frac = f["final_fraction"].as_f64().unwrap();
            assert!(frac > 0.4 && frac < 0.55, "{name}: {f}");
        }
    }
}

/// Outline scenes refused before anything is computed or written, each naming the field or the
/// file and the fix.
#[test]
fn bad_outline_scenes_are_refused_with_nothing_written() {
    let tmp = TempDir::new("outline-bad");
    py("write_outlines.py", &[tmp.path().to_str().unwrap()]);
    std::fs::copy(root().join("samples/trefoil.svg"), tmp.path().join("trefoil.svg")).unwrap();
    let base = |sheet: &str, extra: &str| {
        format!(
            "version = 1\nname = \"f\"\n[sheet]\n{sheet}\n[orientation.top]\nkind = \"uniform\"\nangle_deg = 0\n\
             [pattern]\npitch_mm = 6\n[fabrication]\ntargets = [\"laser\", \"heatpress\"]\n{extra}"
        )
    };
    let finger = "outline = \"finger-mm.dxf\"\nseal_band_mm = 4";
    for (sheet, extra, want) in [
        (format!("{finger}\n[sheet.valve]\nat_mm = [3, 20]"), "", "does not pass through the valve point"),
        (finger.to_string(), "", "`sheet.valve.at_mm`: is missing"),
        (format!("{finger}\n[sheet.valve]\nat_mm = [90, 5]"), "[simulation]\n", "leaves the chamber"),
        (
            "outline = \"trefoil.svg\"\nassembly = \"two-sheets\"\n[sheet.valve]\nat_mm = [145, 75]".to_string(),
            "[simulation]\n",
            "no principal axis",
        ),
        (format!("{finger}\ntip_mm = [100, 30]\n[sheet.valve]\nat_mm = [0, 20]"), "", "does not pass through the tip"),
        (
            format!("{finger}\ntip_mm = [200, 20]\naxis = [1, 0]\n[sheet.valve]\nat_mm = [0, 20]"),
            "",
            "is given with sheet.tip_mm",
        ),
        (format!("{finger}\naxis = [0, 0]\n[sheet.valve]\nat_mm = [0, 20]"), "", "`sheet.axis`: is not a direction"),
        (
            "length_mm = 100\nwidth_mm = 30\ntip_mm = [100, 15]".to_string(),
            "",
            "`sheet.tip_mm`: is given for a sheet of length_mm",
        ),
        (
            "outline = \"trefoil.svg\"\n[sheet.valve]\nat_mm = [145, 75]".to_string(),
            "",
            "no straight edge to fold along",
        ),
        ("outline = \"finger-big.dxf\"\n[sheet.valve]\nat_mm = [0, 80]".to_string(), "", "too long"),
        (
            "outline = \"finger-mm.dxf\"\nseal_band_mm = 12\n[sheet.valve]\nat_mm = [0, 20]".to_string(),
            "",
            "narrower than twice the seal band",
        ),
        (format!("{finger}\nfold_at_mm = [180, 20]\n[sheet.valve]\nat_mm = [0, 20]"), "", "no straight edge through"),
        (format!("{finger}\nfold_at_mm = [0, 20]\n[sheet.valve]\nat_mm = [0, 20]"), "", "valve on the fold edge"),
        (format!("{finger}\n[sheet.valve]\nat_mm = [nan, 20]"), "", "sheet.valve.at_mm"),
        (
            format!("{finger}\n[sheet.valve]\nat_mm = [0, 20]"),
            "[simulation]\ndiagonals = \"rising\"\n",
            "`simulation.diagonals`",
        ),
    ] {
        let sc = write_scene(tmp.path(), "bad.toml", &base(&sheet, extra));
        let out = tmp.path().join("out-bad");
        let o = fspa(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{sheet}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{sheet}: {}", stderr(&o));
        assert!(!out.exists(), "{sheet}: something was written");
    }
}

/// `fspa verify` on an outline that lines across its axis cross four times (the trefoil): the
/// continuous design, its texture as cut on three meshes and the classical stripes all inflate
/// on the outline's mesh, and the continuous case is the simulation's equilibrium.
#[test]
fn the_trefoil_is_verified_and_simulated_along_its_axis() {
    let tmp = TempDir::new("outline-verify");
    std::fs::copy(root().join("samples/trefoil.svg"), tmp.path().join("trefoil.svg")).unwrap();
    let text = "version = 1\nname = \"t\"\noutput = \"out\"\n[sheet]\noutline = \"trefoil.svg\"\nseal_band_mm = 4\n\
                assembly = \"two-sheets\"\ntip_mm = [145, 75]\n[sheet.valve]\nat_mm = [55, 75]\nlength_mm = 10\nwidth_mm = 8\n\
                [orientation.top]\nkind = \"uniform\"\nangle_deg = 0\n[orientation.bottom]\nkind = \"uniform\"\nangle_deg = 90\n\
                [pattern]\npitch_mm = 8\n[simulation]\nmesh_size_mm = 5\nboundary = \"clamped-start\"\npressures_kpa = [20]\n\
                [verify]\npressures_kpa = [20]\ntexture_mesh_mm = 4\ntexture_edge_mm = 4\n";
    let scene = write_scene(tmp.path(), "t.toml", text);
    let out = tmp.path().join("out");
    ok(fspa(&["verify", scene.to_str().unwrap()]));
    let v = json(&out.join("verify/verification.json"));
    let cases = v["cases"].as_array().unwrap();
    let kinds: Vec<&str> = cases.iter().map(|c| c["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["continuous", "texture", "texture-coarse", "texture-coarser", "stripes"]);
    for c in cases {
        assert!(c["failure"].is_null(), "{c}");
        let m = &c["measures"][0];
        for k in ["bend_angle_deg", "twist_deg", "end_distance_mm", "inflation_height_mm"] {
            assert!(m[k].as_f64().is_some_and(f64::is_finite), "{k}: {c}");
        }
        // the chamber inflates (about 40 mm across the palm)
        assert!(m["inflation_height_mm"].as_f64().unwrap() > 5.0, "{c}");
    }
    // the continuous case is `fspa simulate`'s equilibrium of the same scene
    ok(fspa(&["simulate", scene.to_str().unwrap()]));
    let sim = std::fs::read_to_string(out.join("simulate/measures.csv")).unwrap();
    let row: Vec<f64> = sim.lines().nth(1).unwrap().split(',').map(|x| x.parse().unwrap()).collect();
    let cont = &cases[0]["measures"][0];
    assert!((row[7] - cont["bend_angle_deg"].as_f64().unwrap()).abs() < 1e-6, "{row:?} vs {cont}");
    assert!((row[1] - cont["end_distance_mm"].as_f64().unwrap()).abs() < 1e-6, "{row:?} vs {cont}");
}

/// A reader that stops early (`fspa inspect --json | head`) ends the output: no panic, and the
/// exit code of a good outline stays 0. The outline's 20 000 vertices make the JSON far larger
/// than a pipe's buffer, so the writes go on after the reader has gone.
#[test]
fn a_closed_output_pipe_ends_the_output_not_the_program() -> Result<(), String> {
    use std::io::Read;
    let tmp = TempDir::new("closed-pipe");
    let path = tmp.path().join("many.svg");
    let points: Vec<String> = (0..20000)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 20000.0;
            let r = 80.0 * (1.0 + 0.1 * (7.0 * a).sin());
            format!("{:.4},{:.4}", 100.0 + r * a.cos(), 100.0 + r * a.sin())
        })
        .collect();
    let svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="200mm" height="200mm" viewBox="0 0 200 200"><polygon points="{}"/></svg>"#,
        points.join(" ")
    );
    std::fs::write(&path, svg).map_err(|e| e.to_string())?;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_fspa"))
        .args(["-q", "inspect", path.to_str().ok_or("path")?, "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    let mut first = [0u8; 100];
    child.stdout.take().ok_or("no stdout")?.read_exact(&mut first).map_err(|e| e.to_string())?;
    // the pipe's read end is dropped here
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(first.starts_with(b"{"), "{}", String::from_utf8_lossy(&first));
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
    Ok(())
}
