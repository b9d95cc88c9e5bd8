//! A reduced stress matrix for CI (the full one is `cargo bench --bench stress`, summarised in
//! BENCHMARKS.md): extreme pressure and contrast, defect fields through every target, a time step
//! past the stability limit. Each case succeeds or fails with a specific message, and no output
//! file holds a NaN or an infinity.

mod common;

use common::*;

/// Text outputs that hold a non-finite number.
fn non_finite(dir: &std::path::Path) -> Vec<String> {
    files_below(dir)
        .into_iter()
        .filter(|f| {
            ["json", "csv", "svg", "dxf", "vtk", "obj"].contains(&f.extension().and_then(|e| e.to_str()).unwrap_or(""))
        })
        .filter(|f| {
            let t = std::fs::read_to_string(dir.join(f)).unwrap_or_default().to_lowercase();
            t.split(|c: char| !c.is_ascii_alphanumeric()).any(|w| w == "nan" || w == "inf" || w == "infinity")
        })
        .map(|f| f.display().to_string())
        .collect()
}

fn run_case(tag: &str, scene: &str, csv: Option<String>, args: &[&str]) -> (std::process::Output, TempDir) {
    let tmp = TempDir::new(tag);
    let path = write_scene(tmp.path(), "s.toml", scene);
    if let Some(c) = csv {
        std::fs::write(tmp.path().join("field.csv"), c).unwrap();
    }
    let out = tmp.path().join("out");
    let mut a = vec![args[0], path.to_str().unwrap(), "--out", out.to_str().unwrap()];
    a.extend(&args[1..]);
    let o = fspa(&a);
    assert!(!stderr(&o).contains("panicked"), "{tag}: {}", stderr(&o));
    assert!(non_finite(&out).is_empty(), "{tag}: non-finite numbers in {:?}", non_finite(&out));
    (o, tmp)
}

const SMALL: &str =
    "version = 1\n[sheet]\nlength_mm = 80\nwidth_mm = 24\nseal_band_mm = 4\n[sheet.valve]\nend = \"none\"\n";

#[test]
fn the_highest_accepted_pressure_converges_with_strain_warnings() {
    let scene = format!(
        "{SMALL}[orientation.top]\nkind = \"uniform\"\nangle_deg = 45\n[orientation.bottom]\nkind = \"uniform\"\nangle_deg = -45\n\
         [pattern]\npitch_mm = 8\n[simulation]\nmesh_size_mm = 4\nboundary = \"clamped-start\"\npressures_kpa = [50, 500, 2000]\n"
    );
    let (o, _t) = run_case("stress-pressure", &scene, None, &["simulate"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("past the range of the St. Venant-Kirchhoff law"), "{err}");
}

#[test]
fn a_ten_thousand_to_one_texture_inflates() {
    let scene = format!(
        "{SMALL}[materials]\n[materials.stiff]\nname = \"stiff\"\nyoungs_modulus_mpa = 99990\nthickness_mm = 0.3\n\
         [materials.soft]\nname = \"soft\"\nyoungs_modulus_mpa = 10\nthickness_mm = 0.3\n\
         [orientation.top]\nkind = \"uniform\"\nangle_deg = 30\n[orientation.bottom]\nkind = \"bare\"\n\
         [pattern]\npitch_mm = 8\n[simulation]\nmesh_size_mm = 2\npressures_kpa = [10, 30]\n"
    );
    let (o, t) = run_case("stress-contrast", &scene, None, &["simulate", "--texture"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = json(&t.path().join("out/simulate/simulation.json"));
    assert_eq!(m["measures"].as_array().unwrap().len(), 2);
}

#[test]
fn defect_fields_go_through_every_target() {
    let scene = "version = 1\n[sheet]\nlength_mm = 100\nwidth_mm = 40\nseal_band_mm = 4\n[materials]\npreset = \"kevlar-spandex\"\n\
                 [orientation.top]\nkind = \"file\"\npath = \"field.csv\"\n[pattern]\npitch_mm = 8\n\
                 [fabrication]\ntargets = [\"embroidery\"]\n[simulation]\nmesh_size_mm = 4\npressures_kpa = [20]\n";
    type Field = fn(f64, f64) -> f64;
    let fields: [(&str, Field); 3] = [
        ("minus-half", |x, y| -0.5 * (y - 20.0).atan2(x - 50.0).to_degrees()),
        ("jump", |x, _| if x < 50.0 { 0.0 } else { 90.0 }),
        ("random", |x, y| 180.0 * ((x * 12.9898 + y * 78.233).sin() * 43758.5453).fract().abs() - 90.0),
    ];
    for (tag, f) in fields {
        let mut csv = String::from("x_mm,y_mm,angle_deg\n");
        for i in 0..=50 {
            for j in 0..=20 {
                let (x, y) = (2.0 * i as f64, 2.0 * j as f64);
                csv += &format!("{x},{y},{:.6}\n", f(x, y));
            }
        }
        let (o, t) = run_case(tag, scene, Some(csv), &["run"]);
        assert!(o.status.success(), "{tag}: {}", stderr(&o));
        assert!(t.path().join("out/embroidery/s.dst").exists(), "{tag}");
    }
}

#[test]
fn a_time_step_past_the_stability_limit_is_refused() {
    let scene = format!("{SMALL}[orientation.top]\nkind = \"uniform\"\nangle_deg = 30\n[pattern]\ncfl = 1.5\n");
    let (o, t) = run_case("stress-cfl", &scene, None, &["pattern"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("pattern.cfl") && stderr(&o).contains("stability limit"), "{}", stderr(&o));
    assert!(!t.path().join("out").exists());
}
