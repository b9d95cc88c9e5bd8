//! The texture law (`materials.micromechanics = "texture"`, issue 13) through the CLI: measured,
//! written, reused, used by the continuous model, and its bad input refused.

mod common;

use common::*;

/// A twisting pillow with Turing textures at +-45 degrees; `law` is the micromechanics, and the
/// law's cell is kept small (4 pitches grown, one seed, no sub-sampling) so the test is quick:
/// the defaults are measured in BENCHMARKS.md.
fn scene(law: &str) -> String {
    format!(
        "version = 1\n[sheet]\nlength_mm = 120\nwidth_mm = 40\nseal_band_mm = 4\n[sheet.valve]\nend = \"none\"\n\
         [materials]\nmicromechanics = \"{law}\"\n\
         [orientation.top]\nkind = \"uniform\"\nangle_deg = 45\n[orientation.bottom]\nkind = \"uniform\"\nangle_deg = -45\n\
         [pattern]\npitch_mm = 8\n\
         [simulation]\nmesh_size_mm = 5\nboundary = \"clamped-start\"\npressures_kpa = [20]\n\
         [homogenise]\nperiods = 4\nseeds = 1\nsupersample = 1\n"
    )
}

#[test]
fn the_texture_law_is_measured_written_reused_and_softens_the_design() {
    let tmp = TempDir::new("law");
    let (law_out, rom_out) = (tmp.path().join("law"), tmp.path().join("rom"));
    let law_scene = write_scene(tmp.path(), "law.toml", &scene("texture"));
    let rom_scene = write_scene(tmp.path(), "rom.toml", &scene("rule-of-mixtures"));
    ok(fspa(&["-q", "simulate", law_scene.to_str().unwrap(), "--out", law_out.to_str().unwrap()]));
    ok(fspa(&["-q", "simulate", rom_scene.to_str().unwrap(), "--out", rom_out.to_str().unwrap()]));
    assert!(!rom_out.join("homogenise").exists(), "no law without micromechanics = texture");
    let csv = Csv::read(&law_out.join("homogenise/law.csv"));
    assert_eq!(csv.numbers("strength"), vec![0.0, 0.1, 0.25, 0.5, 0.75, 1.0]);
    let (q11, q22) = (csv.numbers("q11_mpa"), csv.numbers("q22_mpa"));
    // Dyneema/TPU: the stiff laminate 3348 MPa along the fibres by the rule of mixtures (eq 7),
    // 20 across; a grown texture is far stiffer along its stripes than across them, isotropic
    // at strength 0, and below the Voigt bound along them
    let last = q11.len() - 1;
    assert!(q11[last] > 1000.0 && q11[last] < 3348.0, "{q11:?}");
    assert!(q22[last] > 20.0 && q22[last] < 40.0, "{q22:?}");
    assert!(q11[0] / q22[0] < 3.0 && q11[0] / q22[0] > 1.0 / 3.0, "{q11:?} {q22:?}");
    assert!(csv.numbers("shear_coupling").iter().all(|c| *c < 1e-10), "the mirrored cell is orthotropic");
    assert!(csv.numbers("stiff_share").iter().all(|s| (s - 0.5).abs() < 0.03));
    // the softer law twists the pillow less than eq 7 at the same pressure
    let twist = |out: &std::path::Path| Csv::read(&out.join("simulate/measures.csv")).numbers("twist_deg")[0];
    let (tl, tr) = (twist(&law_out), twist(&rom_out));
    assert!(tl > 3.0 && tl < 0.95 * tr, "texture law {tl} deg, rule of mixtures {tr} deg");
    let r = json(&law_out.join("report.json"));
    assert!(r["stages"]["homogenise"]["provenance"]["computed"].is_object(), "{r}");
    // a rerun reuses the law and the simulation, and writes the same bytes
    let before = std::fs::read(law_out.join("homogenise/law.json")).unwrap();
    ok(fspa(&["-q", "simulate", law_scene.to_str().unwrap(), "--out", law_out.to_str().unwrap()]));
    let r = json(&law_out.join("report.json"));
    assert_eq!(r["stages"]["homogenise"]["provenance"], "cached", "{r}");
    assert_eq!(r["stages"]["simulate"]["provenance"], "cached", "{r}");
    assert_eq!(std::fs::read(law_out.join("homogenise/law.json")).unwrap(), before);
    // a change of the law's cell changes the law, and with it the simulation
    let other = write_scene(tmp.path(), "law2.toml", &scene("texture").replace("seeds = 1", "seeds = 2"));
    ok(fspa(&["-q", "simulate", other.to_str().unwrap(), "--out", law_out.to_str().unwrap()]));
    let r = json(&law_out.join("report.json"));
    assert!(r["stages"]["simulate"]["provenance"]["computed"].is_object(), "{r}");
}

#[test]
fn a_texture_law_the_scene_cannot_use_is_refused_before_anything_is_written() {
    let tmp = TempDir::new("law-bad");
    let base = scene("texture");
    for (text, field) in [
        (base.replace("[materials]\n", "[materials]\nstiff_fraction = 0.3\n"), "materials.stiff_fraction"),
        (base.replace("width_mm = 40", "width_mm = 20"), "materials.micromechanics"),
        (base.replace("periods = 4", "periods = 1"), "homogenise.periods"),
        (base.replace("seeds = 1", "seeds = 0"), "homogenise.seeds"),
        (base.replace("supersample = 1", "supersample = 9"), "homogenise.supersample"),
        (format!("{base}strengths = [0.5, 1]\n"), "homogenise.strengths"),
        (base.replace("periods = 4", "period = 4"), "period"),
        (format!("{base}[homogenise.calibration]\nangles_deg = [95]\n"), "homogenise.calibration.angles_deg"),
        (format!("{base}[homogenise.calibration]\nangles_deg = [45, 45.5]\n"), "homogenise.calibration.angles_deg"),
        (format!("{base}[homogenise.calibration]\nlength_mm = 30\n"), "homogenise.calibration.length_mm"),
        (format!("{base}[homogenise.calibration]\npressure_kpa = -1\n"), "homogenise.calibration.pressure_kpa"),
        (format!("{}[homogenise.calibration]\n", scene("rule-of-mixtures")), "homogenise.calibration"),
    ] {
        let scene = write_scene(tmp.path(), "s.toml", &text);
        let out = tmp.path().join("out");
        let o = fspa(&["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{field}: {}", stderr(&o));
        assert!(stderr(&o).contains(field), "{field}: {}", stderr(&o));
        assert!(!out.exists(), "{field}: nothing is written");
    }
}

#[test]
fn the_fibre_efficiency_makes_the_continuous_pillow_twist_as_its_texture_does() {
    // the scene's own pillow (120 x 40 mm, no valve, held at its start) is the calibration's:
    // its +-45 degree texture grown and solved as cut at 20 kPa, then the continuous pillow
    // with the law's fibre scaled until it twists as far
    let tmp = TempDir::new("law-cal");
    let text = format!("{}[homogenise.calibration]\nangles_deg = [45]\n", scene("texture"));
    let s = write_scene(tmp.path(), "cal.toml", &text);
    let out = tmp.path().join("out");
    ok(fspa(&["-q", "simulate", s.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let csv = Csv::read(&out.join("homogenise/calibration.csv"));
    assert_eq!(csv.numbers("angle_deg"), vec![45.0]);
    assert_eq!((csv.cell(0, "measure"), csv.cell(0, "bracketed")), ("twist_deg", "true"));
    let at = |c: &str| csv.numbers(c)[0];
    let (tex, law, cal, eta) = (at("textured"), at("law"), at("calibrated"), at("eta"));
    // the cell's law twists further than the texture as cut; the efficiency closes the gap
    assert!(tex > 2.0 && law > 1.1 * tex, "texture {tex}, law {law}");
    assert!((cal - tex).abs() <= 0.01 * tex && eta > 0.002 && eta < 1.0, "texture {tex}, calibrated {cal}, eta {eta}");
    assert!(at("textured_dofs") > 5000.0, "the texture resolved: {}", at("textured_dofs"));
    // the scene's continuous design under the calibrated law is that pillow
    let twist = Csv::read(&out.join("simulate/measures.csv")).numbers("twist_deg")[0];
    assert!((twist - cal).abs() < 1e-3 * cal, "simulate {twist}, calibration {cal}");
    let r = json(&out.join("report.json"));
    assert_eq!(r["stages"]["homogenise"]["calibration"]["angles"][0]["angle_deg"], 45.0, "{r}");
}

#[test]
fn the_texture_law_sample_runs_at_its_defaults() {
    // samples/twist-texture-law.toml: the default cell (8 pitches grown, two seeds, two samples
    // per pattern cell); BENCHMARKS.md "The texture law" gives 2240-2840 MPa along the fibres at
    // strength 1 over cells, seeds and grids
    let tmp = TempDir::new("law-sample");
    let out = tmp.path().join("out");
    ok(fspa(&["-q", "simulate", "samples/twist-texture-law.toml", "--out", out.to_str().unwrap()]));
    let csv = Csv::read(&out.join("homogenise/law.csv"));
    let q11 = csv.numbers("q11_mpa");
    assert!(q11[5] > 2000.0 && q11[5] < 2900.0, "{q11:?}");
    assert!(csv.cell(0, "settled") == "true" && csv.numbers("dofs")[0] > 200_000.0);
    let twist = Csv::read(&out.join("simulate/measures.csv")).numbers("twist_deg");
    // eq 7 twists this pillow 15.3 / 22.0 degrees at 20 / 30 kPa, the law 11.9 / 17.1
    assert!(twist[0] > 10.0 && twist[0] < 14.0 && twist[1] > twist[0], "{twist:?}");
}
