//! End-to-end tests of the inflation simulator through the CLI (issue 5): outputs, caching,
//! the texture mode, the CalculiX deck, and bad input.

mod common;

use common::*;

#[test]
fn a_twisting_sample_simulates_and_its_outputs_are_complete_and_cached() {
    let tmp = TempDir::new("sim");
    let out = tmp.path().join("out");
    ok(fspa(&["-q", "run", "samples/twist-stripes.toml", "--out", out.to_str().unwrap()]));
    let s = out.join("simulate");
    let csv = Csv::read(&s.join("measures.csv"));
    assert_eq!(csv.header.len(), 10, "docs/formats.md lists ten columns: {:?}", csv.header);
    let rows = &csv.rows;
    assert_eq!(rows.len(), 3);
    let twist = csv.numbers("twist_deg");
    assert!(csv.numbers("max_strain").iter().all(|e| *e > 0.0 && *e < 0.3), "{:?}", csv.numbers("max_strain"));
    assert!(twist[0].abs() > 10.0 && twist[2].abs() > twist[0].abs(), "the helix twists more with pressure: {twist:?}");
    for r in rows {
        for v in r.iter().filter(|v| !v.is_empty()) {
            assert!(v.parse::<f64>().unwrap().is_finite(), "{r:?}");
        }
    }
    for p in ["34", "48", "62"] {
        let (vtk, obj) = (s.join(format!("shape-{p}kPa.vtk")), s.join(format!("shape-{p}kPa.obj")));
        let text = std::fs::read_to_string(&vtk).unwrap();
        assert!(
            text.starts_with("# vtk DataFile Version 3.0")
                && text.contains("DATASET UNSTRUCTURED_GRID")
                && !text.contains("NaN")
                && !text.contains("inf")
        );
        // issue 14: meshio reads it (it refuses legacy POLYDATA), and it is the OBJ's surface
        let check: serde_json::Value =
            serde_json::from_str(&py("check_vtk.py", &[vtk.to_str().unwrap(), obj.to_str().unwrap()])).unwrap();
        let objt = std::fs::read_to_string(&obj).unwrap();
        let (nv, nf) = (
            objt.lines().filter(|l| l.starts_with("v ")).count(),
            objt.lines().filter(|l| l.starts_with("f ")).count(),
        );
        assert!(nv > 100 && nf > nv, "{nv} vertices, {nf} faces");
        assert_eq!(check["points"].as_u64().unwrap() as usize, nv);
        assert_eq!(check["triangles"].as_u64().unwrap() as usize, nf);
        assert!(check["max_displacement_mm"].as_f64().unwrap() > 10.0, "{check}");
    }
    assert_eq!(&std::fs::read(s.join("shape.png")).unwrap()[..4], b"\x89PNG");
    assert!(std::fs::read_to_string(s.join("measures.svg")).unwrap().contains("<svg"));
    let sim = json(&s.join("simulation.json"));
    assert!(sim["solve"]["newton_iterations"].as_u64().unwrap() > 0);
    let r = json(&out.join("report.json"));
    assert!(r["stages"]["simulate"]["provenance"]["computed"].is_object(), "{r}");
    // a rerun, and a change of a CAM setting only, reuse the simulation
    ok(fspa(&["-q", "run", "samples/twist-stripes.toml", "--out", out.to_str().unwrap()]));
    assert_eq!(json(&out.join("report.json"))["stages"]["simulate"]["provenance"], "cached");
    let text = std::fs::read_to_string(root().join("samples/twist-stripes.toml"))
        .unwrap()
        .replace("output = \"../out/twist-stripes\"\n", "");
    let scene = write_scene(tmp.path(), "t.toml", &format!("{text}\n[cam]\nchord_tolerance_mm = 0.01\n"));
    ok(fspa(&["-q", "run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let r = json(&out.join("report.json"));
    assert_eq!(r["stages"]["simulate"]["provenance"], "cached", "{r}");
    assert_eq!(r["stages"]["pattern"]["faces"][0]["provenance"], "cached");
}

#[test]
fn the_texture_as_fabricated_can_be_simulated() {
    let tmp = TempDir::new("sim-texture");
    let out = tmp.path().join("out");
    ok(fspa(&["-q", "simulate", "--texture", "samples/c-bend-stripes.toml", "--out", out.to_str().unwrap()]));
    let sim = json(&out.join("simulate/simulation.json"));
    assert_eq!(sim["design"], "texture");
    assert_eq!(sim["measures"].as_array().unwrap().len(), 3);
}

#[test]
fn a_textured_pillow_can_be_refined_along_its_edges() {
    let tmp = TempDir::new("sim-edges");
    let text = |extra: &str| {
        format!(
            "version = 1\n[sheet]\nlength_mm = 64\nwidth_mm = 24\nseal_band_mm = 4\n[sheet.valve]\nend = \"none\"\n\
             [orientation.top]\nkind = \"stripes\"\nangle_deg = 60\n[orientation.bottom]\nkind = \"bare\"\n\
             [pattern]\npitch_mm = 8\n[simulation]\nmesh_size_mm = 2\ndesign = \"texture\"\npressures_kpa = [20]\n{extra}"
        )
    };
    let run = |name: &str, extra: &str| {
        let scene = write_scene(tmp.path(), &format!("{name}.toml"), &text(extra));
        let out = tmp.path().join(name);
        ok(fspa(&["-q", "simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
        let report = json(&out.join("report.json"));
        (report["stages"]["simulate"]["dofs"].as_u64().unwrap(), json(&out.join("simulate/simulation.json")), scene)
    };
    let (uniform, _, _) = run("uniform", "");
    // 1 mm edges: with 0.5 mm the fabric model's solve stops at 15.6 kPa (BENCHMARKS.md, the
    // fabric model's solver profile)
    let (refined, sim, scene) = run("refined", "texture_edge_mm = 1\n");
    assert!(refined > 2 * uniform, "{refined} vs {uniform}");
    let m = &sim["measures"][0];
    assert!(m["inflation_height_mm"].as_f64().unwrap() > 5.0, "{m}");
    // the deck of the refined texture: the edge triangles are laminates
    let out = tmp.path().join("deck");
    ok(fspa(&["-q", "export", "--format", "inp", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let deck = std::fs::read_to_string(out.join("export/refined.inp")).unwrap();
    assert!(deck.contains("*MATERIAL, NAME=LAM_A"), "edge triangles as laminates");
    // refinement of a continuous design is refused, naming the field
    let bad =
        write_scene(tmp.path(), "bad.toml", &text("texture_edge_mm = 0.5\n").replace("design = \"texture\"\n", ""));
    let o = fspa(&["simulate", bad.to_str().unwrap(), "--out", tmp.path().join("bad").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("simulation.texture_edge_mm") && stderr(&o).contains("design"), "{}", stderr(&o));
}

#[test]
fn the_calculix_deck_holds_the_model() {
    let tmp = TempDir::new("inp");
    let out = tmp.path().join("out");
    ok(fspa(&["-q", "export", "--format", "inp", "samples/twist-stripes.toml", "--out", out.to_str().unwrap()]));
    let deck = std::fs::read_to_string(out.join("export/twist-stripes.inp")).unwrap();
    let section = |name: &str| {
        deck.split(name)
            .nth(1)
            .unwrap_or("")
            .split('*')
            .next()
            .unwrap_or("")
            .lines()
            .filter(|l| !l.trim().is_empty())
            .count()
    };
    let nodes = section("*NODE, NSET=NALL\n");
    let elements = section("*ELEMENT, TYPE=S6, ELSET=EALL\n");
    assert!(elements > 1000, "{elements}");
    // six-node triangles: every element line has an id and six nodes
    let first = deck.split("*ELEMENT, TYPE=S6, ELSET=EALL\n").nth(1).unwrap().lines().next().unwrap();
    assert_eq!(first.split(',').count(), 7, "{first}");
    assert!(nodes > elements / 2, "{nodes} nodes");
    // the stripes' composite (+45 degrees on the top face; the bottom's -45 in that face's own
    // axes, whose y is reversed, is the same card), the soft base and the welded seal band
    let materials: Vec<&str> = deck.lines().filter(|l| l.starts_with("*MATERIAL, NAME=")).collect();
    assert_eq!(
        materials,
        ["*MATERIAL, NAME=COMP_A13500_S1000", "*MATERIAL, NAME=ISO_10000_490", "*MATERIAL, NAME=ISO_10000_490_SEAL"]
    );
    // the band is not pressurised, and each face has its own seam nodes, tied in displacement
    assert!(deck.contains("*ELSET, ELSET=ECHAMBER\n") && deck.contains("ECHAMBER, P, 6.200000000e-2"));
    let ties = deck.split("*EQUATION\n").nth(1).unwrap().split('*').next().unwrap().lines().count() / 2;
    assert!(ties > 3 * 2 * (300 + 40) / 5, "{ties} ties");
    assert!(deck.contains("TYPE=ANISO") && deck.contains("*BOUNDARY") && deck.contains("*SHELL SECTION"));
    // every material is a plane-stress law with nothing coupled to the thickness strain
    // (CalculiX's expanded solids feel D1133, D2233 and D3312; fspa's shells do not)
    assert!(!deck.contains("*ELASTIC\n"), "isotropic materials as plane-stress cards too");
    for card in deck.split("*ELASTIC, TYPE=ANISO\n").skip(1) {
        let d: Vec<f64> =
            card.lines().take(3).flat_map(|l| l.split(',')).filter_map(|v| v.trim().parse().ok()).collect();
        assert_eq!(d.len(), 21, "{card}");
        assert!(d[3] == 0.0 && d[4] == 0.0 && d[8] == 0.0 && d[0] > 0.0 && d[5] > 0.0, "{d:?}");
    }
    assert_eq!(deck.matches("*STEP, NLGEOM").count(), 3);
    assert!(!deck.contains("EALL, P,"), "62 kPa as 0.062 MPa along the outward normal, on the chambers");
    // the default quasi-static procedure: implicit dynamics, one pressure amplitude over the
    // total time (ramp to 34, hold, ramp to 48, ...; at most four pairs per line), a density
    assert_eq!(deck.matches("*DYNAMIC, ALPHA=-0.3").count(), 3);
    assert_eq!(deck.matches("*DENSITY").count(), deck.matches("*MATERIAL").count());
    let amp: Vec<f64> = deck
        .split("*AMPLITUDE, NAME=PRESSURE, TIME=TOTAL TIME\n")
        .nth(1)
        .unwrap()
        .split('*')
        .next()
        .unwrap()
        .lines()
        .inspect(|l| assert!(l.split(',').count() <= 8, "{l}"))
        .flat_map(|l| l.split(',').map(|v| v.trim().parse::<f64>().unwrap()).collect::<Vec<_>>())
        .collect();
    let want = [0.0, 0.0, 0.8, 34.0 / 62.0, 1.0, 34.0 / 62.0, 1.8, 48.0 / 62.0, 2.0, 48.0 / 62.0, 2.8, 1.0, 3.0, 1.0];
    assert_eq!(amp.len(), want.len(), "{amp:?}");
    assert!(amp.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-6), "{amp:?}");
    ok(fspa(&["-q", "export", "samples/twist-stripes.toml", "--procedure", "static", "--out", out.to_str().unwrap()]));
    let st = std::fs::read_to_string(out.join("export/twist-stripes.inp")).unwrap();
    assert_eq!(st.matches("*STATIC").count(), 3);
    assert!(!st.contains("*DYNAMIC") && !st.contains("*DENSITY"));
    // a half deck of a design whose faces differ is refused, naming the triangle and the fix,
    // and nothing is written
    let o = fspa(&["export", "samples/c-bend-stripes.toml", "--half", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("`--half`") && stderr(&o).contains("its image on the bottom face"), "{}", stderr(&o));
    assert!(stderr(&o).contains("leave out --half"), "{}", stderr(&o));
    assert!(!out.join("export/c-bend-stripes-half.inp").exists());
    // --half-turn takes the helix, but not with a meshed seal band (twist-stripes' 5 mm)
    let o = fspa(&["export", "samples/twist-stripes.toml", "--half-turn", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("`--half-turn`") && stderr(&o).contains("seal_band_mm"), "{}", stderr(&o));
    // the two halves are one or the other
    let o = fspa(&["export", "samples/twist-stripes.toml", "--half", "--half-turn", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot be used with"), "{}", stderr(&o));
    // a half deck of quadrilateral cells (a uniform design without a valve, so every cell is of
    // one material): half as many elements as the triangles', eight nodes each
    let uniform = write_scene(
        tmp.path(),
        "u.toml",
        "version = 1\nname = \"u\"\n[sheet]\nlength_mm = 80\nwidth_mm = 40\nseal_band_mm = 0.1\n[sheet.valve]\nend = \"none\"\n\
         [orientation.top]\nkind = \"uniform\"\nangle_deg = 45\n[orientation.bottom]\nkind = \"same-as-top\"\n\
         [simulation]\nmodel = \"shell\"\nmesh_size_mm = 5\npressures_kpa = [0.1]\ndiagonals = \"rising\"\n",
    );
    let deck_of = |element: &str| {
        let dir = tmp.path().join(format!("u-{element}"));
        let (sc, d) = (uniform.to_str().unwrap(), dir.to_str().unwrap());
        ok(fspa(&["-q", "export", sc, "--half", "--procedure", "static", "--element", element, "--out", d]));
        std::fs::read_to_string(dir.join("export/u-half.inp")).unwrap()
    };
    let (half, quads) = (deck_of("s6"), deck_of("s8r"));
    assert!(half.contains(", 3, 3"), "the seam is held at z = 0");
    let count = |deck: &str, head: &str| {
        deck.split(head).nth(1).unwrap().split('*').next().unwrap().lines().filter(|l| !l.trim().is_empty()).count()
    };
    assert_eq!(2 * count(&quads, "*ELEMENT, TYPE=S8R, ELSET=EALL\n"), count(&half, "*ELEMENT, TYPE=S6, ELSET=EALL\n"));
    let first = quads.split("*ELEMENT, TYPE=S8R, ELSET=EALL\n").nth(1).unwrap().lines().next().unwrap();
    assert_eq!(first.split(',').count(), 9, "{first}");
    assert!(quads.contains("*BOUNDARY") && quads.contains("EALL, P, 1.000000000e-4"));
    // a textured pillow's refined mesh has no cells of one material: refused, nothing written
    let refused = tmp.path().join("refused");
    let o = fspa(&[
        "export",
        "samples/twist-stripes-small.toml",
        "--texture",
        "--element",
        "s8r",
        "--out",
        refused.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("`--element s8r`") && stderr(&o).contains("--element s6"), "{}", stderr(&o));
    assert!(!refused.join("export").exists(), "no deck written");
}

#[test]
fn bad_simulation_settings_are_refused() {
    let tmp = TempDir::new("sim-bad");
    let base = "version = 1\n[sheet]\nlength_mm = 200\nwidth_mm = 40\n[orientation.top]\nkind = \"uniform\"\nangle_deg = 0\n[simulation]\n";
    for (extra, field) in [
        ("mesh_size_mm = 30\n", "simulation.mesh_size_mm"),
        ("pressures_kpa = [-5]\n", "simulation.pressures_kpa[0]"),
        ("pressures_kpa = []\n", "simulation.pressures_kpa"),
        ("mesh_size_mm = 0.3\n", "simulation.mesh_size_mm"),
        ("boundary = \"pinned\"\n", "boundary"),
        ("diagonals = \"across\"\n", "diagonals"),
        ("diagonals = [\"rising\"]\n", "or a pair of them `[top, bottom]`"),
    ] {
        let scene = write_scene(tmp.path(), "s.toml", &format!("{base}{extra}"));
        let out = tmp.path().join("out");
        let o = fspa(&["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{extra}: {}", stderr(&o));
        assert!(stderr(&o).contains(field), "{extra}: {}", stderr(&o));
        assert!(!out.exists());
    }
}

#[test]
fn bending_rigidities_are_checked_and_a_missing_one_is_reported() {
    let tmp = TempDir::new("sim-rigidity");
    let base = "version = 1\n[sheet]\nlength_mm = 60\nwidth_mm = 20\nseal_band_mm = 3\n[orientation.top]\nkind = \"uniform\"\nangle_deg = 0\n\
                [simulation]\nmesh_size_mm = 4\npressures_kpa = [2]\nmodel = \"fabric\"\n\
                [materials.stiff]\nname = \"patch\"\nyoungs_modulus_mpa = 8000\nthickness_mm = 0.25\n";
    let soft =
        "[materials.soft]\nname = \"film\"\nyoungs_modulus_mpa = 10\nthickness_mm = 0.3\nbending_rigidity_nmm = 0.03\n";
    for (bad, what) in
        [("-0.1", "negative"), ("0", "zero"), ("1e9", "too large"), ("nan", "not a number"), ("inf", "infinite")]
    {
        let scene = write_scene(tmp.path(), "bad.toml", &format!("{base}bending_rigidity_nmm = {bad}\n{soft}"));
        let out = tmp.path().join("bad-out");
        let o = fspa(&["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{what}: {}", stderr(&o));
        assert!(stderr(&o).contains("materials.stiff.bending_rigidity_nmm"), "{what}: {}", stderr(&o));
        assert!(!out.exists(), "{what}: nothing is written");
    }
    // an unknown model: the line, the accepted names and nothing written
    let scene = write_scene(tmp.path(), "model.toml", &format!("{base}{soft}").replace("\"fabric\"", "\"plate\""));
    let out = tmp.path().join("model-out");
    let o = fspa(&["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("model = \"plate\"") && stderr(&o).contains("`fabric` or `shell`"), "{}", stderr(&o));
    assert!(!out.exists(), "nothing is written");
    // without the key the patch bends as a plate of its modulus, and the run says so
    let scene = write_scene(tmp.path(), "plate.toml", &format!("{base}{soft}"));
    let out = tmp.path().join("plate-out");
    let o = fspa(&["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("materials.stiff (patch) has no bending_rigidity_nmm")
            && !stderr(&o).contains("materials.soft"),
        "{}",
        stderr(&o)
    );
    let report = json(&out.join("report.json"));
    assert!(report.to_string().contains("has no bending_rigidity_nmm"), "{report}");
    // a face limper than any fabric (1e-6 N mm) still inflates to finite numbers (a solve that
    // fails names such a face: fem::tests), and nothing NaN reaches a file
    let text = format!("{base}bending_rigidity_nmm = 0.1\n{soft}[orientation.bottom]\nkind = \"bare\"\n")
        .replace("bending_rigidity_nmm = 0.03", "bending_rigidity_nmm = 1e-6")
        .replace("pressures_kpa = [2]", "pressures_kpa = [40]");
    let scene = write_scene(tmp.path(), "limp.toml", &text);
    let out = tmp.path().join("limp-out");
    let o = fspa(&["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("simulate/measures.csv")).unwrap();
    let data: String = csv.lines().skip(1).collect::<Vec<_>>().join("\n").to_lowercase();
    assert!(!data.contains("nan") && !data.contains("inf"), "{csv}");
    let height = Csv::read(&out.join("simulate/measures.csv")).at("p_kpa", "40", "inflation_height_mm");
    assert!(height > 5.0 && height < 20.0, "height {height} mm");
}

#[test]
fn a_textured_pillow_reaches_one_state_by_direct_and_small_steps() {
    // +-45 degree Turing textures on an 80 x 30 mm pillow, start clamped. With the curvature
    // from each triangle's own fit, near 7.8 kPa the wrinkle pattern gave way and no equilibrium
    // was left near the load path's; the solver took it as a snap-through (issue 12;
    // BENCHMARKS.md "Snap-through"). With the divergence-form curvature, which passes the patch
    // test on the refined (irregular) texture mesh, the load path meets no limit point up to
    // 15 kPa (nor with seeds 2-5, nor at 6 or 10 mm pitch): the snap came from the element. Both
    // solvers must reach the same state, the default's direct step with fewer iterations.
    let tmp = TempDir::new("sim-snap");
    let run = |solver: &str| {
        let scene = write_scene(
            tmp.path(),
            &format!("snap-{solver}.toml"),
            &format!(
                "version = 1\n[sheet]\nlength_mm = 80\nwidth_mm = 30\nseal_band_mm = 3\n[sheet.valve]\nend = \"none\"\n\
                 [orientation.top]\nkind = \"uniform\"\nangle_deg = 45\n[orientation.bottom]\nkind = \"uniform\"\nangle_deg = -45\n\
                 [pattern]\npitch_mm = 8\n[simulation]\nmesh_size_mm = 5\ndesign = \"texture\"\ntexture_edge_mm = 2\n\
                 boundary = \"clamped-start\"\npressures_kpa = [10]\nsolver = \"{solver}\"\n"
            ),
        );
        let out = tmp.path().join(solver);
        ok(fspa(&["-q", "simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
        let sim = json(&out.join("simulate/simulation.json"));
        let snaps: Vec<f64> = sim["solve"]["snaps"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let its = sim["solve"]["newton_iterations"].as_u64().unwrap();
        let m = Csv::read(&out.join("simulate/measures.csv"));
        (snaps, its, m.numbers("inflation_height_mm")[0], m.numbers("twist_deg")[0])
    };
    let (snaps, stepped_its, h, twist) = run("stepped");
    assert!(snaps.is_empty(), "{snaps:?}");
    assert!(h > 10.0 && h < 25.0, "{h}");
    let (snaps_d, direct_its, hd, twist_d) = run("default");
    assert!(snaps_d.is_empty(), "{snaps_d:?}");
    assert!((hd - h).abs() < 1e-3 * h && (twist_d - twist).abs() < 0.01, "{hd} / {twist_d} against {h} / {twist}");
    assert!(direct_its < stepped_its, "{direct_its} against {stepped_its}");
}

#[test]
fn a_textured_twisting_pillow_turns_about_its_clamp_and_converges() {
    // samples/twist-stripes.toml's stripes as cut, at verify's coarsest check mesh: the two faces'
    // patches differ at the clamp, and the pillow turns about the clamp's edge until their
    // bending moments there balance, by 85 degrees at 34 kPa. Straight Newton steps crept about
    // that hinge for thousands of iterations without converging; the solver takes each step's
    // turn as a rotation and converges in about 130 (BENCHMARKS.md, "The clamp's hinge").
    let tmp = TempDir::new("sim-hinge");
    let text = std::fs::read_to_string(root().join("samples/twist-stripes.toml"))
        .unwrap()
        .replace("output = \"../out/twist-stripes\"\n", "")
        .replace("mesh_size_mm = 5\n", "mesh_size_mm = 10\ndesign = \"texture\"\ntexture_edge_mm = 2.5\n")
        .replace("pressures_kpa = [34, 48, 62]", "pressures_kpa = [34]");
    assert!(text.contains("texture_edge_mm = 2.5") && text.contains("[34]"), "{text}");
    let scene = write_scene(tmp.path(), "twist-texture.toml", &text);
    let out = tmp.path().join("out");
    ok(fspa(&["-q", "simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let sim = json(&out.join("simulate/simulation.json"));
    let solve = &sim["solve"];
    let its = solve["newton_iterations"].as_u64().unwrap();
    assert!(its < 400, "{solve}");
    assert!(solve["hinge_steps"].as_u64().unwrap() > 20 && solve["hinge_turn_deg"].as_f64().unwrap() > 45.0, "{solve}");
    let m = Csv::read(&out.join("simulate/measures.csv"));
    // the turn shows in the end tangents; the twist about the pillow's own axis does not see it
    let (turn, twist) = (m.numbers("end_tangent_turn_deg")[0], m.numbers("twist_deg")[0]);
    assert!(turn.abs() > 45.0, "{turn}");
    assert!(twist > 35.0 && twist < 45.0, "{twist}");
}

#[test]
fn a_continuous_pillow_starts_from_the_coarser_mesh_and_reaches_the_flat_starts_shape() {
    // samples/twist-stripes.toml's continuous design (the +-45 degree helix at 34 kPa): by
    // default solved first on a mesh three times as coarse, whose equilibrium starts the 5 mm
    // mesh; the same measures as the load path from the flat sheet, fewer Newton iterations on
    // the fine mesh (BENCHMARKS.md, "Coarse-mesh starts")
    let tmp = TempDir::new("sim-coarse");
    let run = |start: &str| {
        let text = std::fs::read_to_string(root().join("samples/twist-stripes.toml"))
            .unwrap()
            .replace("output = \"../out/twist-stripes\"\n", "")
            .replace("pressures_kpa = [34, 48, 62]", &format!("pressures_kpa = [34]\n{start}"));
        assert!(text.contains("[34]"), "{text}");
        let scene = write_scene(tmp.path(), "helix.toml", &text);
        let out = tmp.path().join(if start.is_empty() { "default" } else { "other" });
        let o = fspa(&["-q", "simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        (o, out)
    };
    let (o, out) = run("");
    ok(o);
    let sim = json(&out.join("simulate/simulation.json"));
    let (coarse_dofs, coarse_its, its) = (
        sim["solve"]["coarse_dofs"].as_u64().unwrap(),
        sim["solve"]["coarse_newton_iterations"].as_u64().unwrap(),
        sim["solve"]["newton_iterations"].as_u64().unwrap(),
    );
    let dofs = sim["solve"]["dofs"].as_u64().unwrap();
    assert!(coarse_dofs > 0 && 4 * coarse_dofs <= dofs && coarse_its > 0, "{}", sim["solve"]);
    let m = Csv::read(&out.join("simulate/measures.csv"));
    let (o, flat_out) = run("start = \"flat\"");
    ok(o);
    let flat = json(&flat_out.join("simulate/simulation.json"));
    assert_eq!(flat["solve"]["coarse_dofs"].as_u64(), Some(0));
    let flat_its = flat["solve"]["newton_iterations"].as_u64().unwrap();
    assert!(its < flat_its, "{its} fine iterations from the coarse mesh against {flat_its} from flat");
    let mf = Csv::read(&flat_out.join("simulate/measures.csv"));
    for col in ["twist_deg", "inflation_height_mm", "end_distance_mm"] {
        let (a, b) = (m.numbers(col)[0], mf.numbers(col)[0]);
        assert!((a - b).abs() < 1e-5 * b.abs().max(1.0), "{col}: {a} against {b}");
    }
    assert!(m.numbers("twist_deg")[0] > 30.0);
    // an unknown start is refused, naming the field's values
    let (o, _) = run("start = \"warm\"");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("start") && stderr(&o).contains("coarse"), "{}", stderr(&o));
    // so is an unknown membrane
    let (o, _) = run("membrane = \"quadratic\"");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("membrane") && stderr(&o).contains("nodal-fibres"), "{}", stderr(&o));
}

#[test]
fn nonlinear_elimination_on_a_textured_pillow_reaches_the_plain_newtons_state() {
    // samples/twist-stripes-small.toml's +-45 degree stripes as cut on a 6 mm mesh refined to
    // 2 mm at their edges, at 20 and 30 kPa: where a full Newton step raises the energy, the
    // default solver relaxes the nodes that step moves most on their own before cutting it back
    // (BENCHMARKS.md, "Nonlinear elimination"). It must reach the plain Newton's equilibria; the
    // continuous design keeps the plain Newton.
    let tmp = TempDir::new("sim-elimination");
    let text = std::fs::read_to_string(root().join("samples/twist-stripes-small.toml")).unwrap();
    let run = |name: &str, extra: &str| {
        let scene = write_scene(
            tmp.path(),
            &format!("{name}.toml"),
            &text.replace("mesh_size_mm = 4\n", &format!("mesh_size_mm = 6\npressures_kpa = [20, 30]\n{extra}")),
        );
        let out = tmp.path().join(name);
        ok(fspa(&["-q", "simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]));
        let solve = json(&out.join("simulate/simulation.json"))["solve"].clone();
        let m = Csv::read(&out.join("simulate/measures.csv"));
        (solve, m.numbers("inflation_height_mm"), m.numbers("twist_deg"))
    };
    let texture = "design = \"texture\"\ntexture_edge_mm = 2\n";
    let (plain, h0, t0) = run("plain", &format!("{texture}solver = \"no-elimination\"\n"));
    let (elim, h1, t1) = run("default", texture);
    assert_eq!(plain["local_solves"].as_u64(), Some(0), "{plain}");
    assert!(elim["local_solves"].as_u64().unwrap() > 0 && elim["local_iterations"].as_u64().unwrap() > 0, "{elim}");
    assert!(h0.iter().all(|h| *h > 5.0) && t0[1] > t0[0] && t0[0] > 2.0, "{h0:?} {t0:?}");
    for i in 0..2 {
        assert!(
            (h1[i] - h0[i]).abs() < 1e-4 * h0[i] && (t1[i] - t0[i]).abs() < 1e-3,
            "{h1:?} {t1:?} against {h0:?} {t0:?}"
        );
    }
    let (continuous, _, _) = run("continuous", "");
    assert_eq!(continuous["local_solves"].as_u64(), Some(0), "{continuous}");
    // `solver = "twist"` takes the pillow's progressive twist beyond the clamp as a rotation
    // (BENCHMARKS.md, "The pillow's twist as a rotation"): the same equilibria, by other steps
    let (twist, h2, t2) = run("twist", &format!("{texture}solver = \"twist\"\n"));
    for i in 0..2 {
        assert!(
            (h2[i] - h1[i]).abs() < 1e-4 * h1[i] && (t2[i] - t1[i]).abs() < 1e-3,
            "{h2:?} {t2:?} against {h1:?} {t1:?}"
        );
    }
    // measured: 52 Newton iterations against 55
    assert_ne!(twist["newton_iterations"], elim["newton_iterations"], "{twist} against {elim}");
}
