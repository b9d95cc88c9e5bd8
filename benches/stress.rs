//! The stress matrix (run: `cargo bench --bench stress`), printed as the Markdown table of
//! BENCHMARKS.md. Every case is a scene run through the `fspa` binary exactly as a user would:
//! stiffness contrast 1 to 10^4, pressure up to the model's failure, meshes coarse to fine, RD time
//! steps up to and past the stability limit, orientation fields with defects and
//! discontinuities, tiny and huge sheets. A case passes when it either succeeds or fails with a
//! specific message (exit code 2-4, never a panic's 101), and when no output file holds a NaN or
//! an infinity.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

struct Case {
    group: &'static str,
    label: String,
    scene: String,
    /// Orientation field CSV written next to the scene as `field.csv`.
    csv: Option<String>,
    command: &'static [&'static str],
}

const SMALL: &str = r#"version = 1
[sheet]
length_mm = 100
width_mm = 24
seal_band_mm = 4
[sheet.valve]
end = "none"
"#;

fn contrast_scene(c: f64, sim: &str) -> String {
    // the laminate modulus is (E_f t_f + E_m t_m) / t_m: contrast c = 1 + E_f t_f / (E_m t_m)
    let (ef, tf) = if c > 1.0 { ((c - 1.0) * 10.0, 0.3) } else { (10.01, 0.03) };
    format!(
        "{SMALL}[materials]\n[materials.stiff]\nname = \"stiff\"\nyoungs_modulus_mpa = {ef}\nthickness_mm = {tf}\n\
         [materials.soft]\nname = \"soft\"\nyoungs_modulus_mpa = 10\nthickness_mm = 0.3\n\
         [orientation.top]\nkind = \"uniform\"\nangle_deg = 30\n[orientation.bottom]\nkind = \"bare\"\n\
         [pattern]\npitch_mm = 8\n[simulation]\nmesh_size_mm = 2\npressures_kpa = [10, 20, 30]\n{sim}"
    )
}

fn field_csv(f: impl Fn(f64, f64) -> (f64, f64)) -> String {
    let mut s = String::from("x_mm,y_mm,angle_deg,strength\n");
    let mut x = 0.0;
    while x <= 100.0 + 1e-9 {
        let mut y = 0.0;
        while y <= 40.0 + 1e-9 {
            let (a, st) = f(x, y);
            s += &format!("{x},{y},{a:.6},{st:.6}\n");
            y += 2.0;
        }
        x += 2.0;
    }
    s
}

fn defect_scene() -> String {
    r#"version = 1
[sheet]
length_mm = 100
width_mm = 40
seal_band_mm = 4
[orientation.top]
kind = "file"
path = "field.csv"
[orientation.bottom]
kind = "same-as-top"
[pattern]
pitch_mm = 8
[fabrication]
targets = ["laser", "heatpress"]
[simulation]
mesh_size_mm = 4
pressures_kpa = [20, 40]
"#
    .to_string()
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for c in [1.0, 10.0, 100.0, 1000.0, 7000.0, 10000.0] {
        out.push(Case {
            group: "contrast",
            label: format!("{} : 1, texture as fabricated, 2 mm mesh", if c > 1.0 { c } else { 1.1 }),
            scene: contrast_scene(c, ""),
            csv: None,
            command: &["simulate", "--texture"],
        });
        out.push(Case {
            group: "contrast",
            label: format!("{} : 1, continuous (homogenised)", if c > 1.0 { c } else { 1.1 }),
            scene: contrast_scene(c, ""),
            csv: None,
            command: &["simulate"],
        });
    }
    let bare = |p: &str, extra: &str| {
        format!(
            "{SMALL}[orientation.top]\nkind = \"bare\"\n[orientation.bottom]\nkind = \"bare\"\n[simulation]\nmesh_size_mm = 4\npressures_kpa = [{p}]\n{extra}"
        )
    };
    let ladder = "25, 50, 100, 200, 400, 800, 1600, 2000";
    out.push(Case {
        group: "pressure",
        label: format!("bare pillow, free, {ladder} kPa"),
        scene: bare(ladder, ""),
        csv: None,
        command: &["simulate"],
    });
    out.push(Case {
        group: "pressure",
        label: format!("+-45 deg helix, clamped, {ladder} kPa"),
        scene: format!(
            "{SMALL}[orientation.top]\nkind = \"uniform\"\nangle_deg = 45\n[orientation.bottom]\nkind = \"uniform\"\nangle_deg = -45\n[pattern]\npitch_mm = 8\n[simulation]\nmesh_size_mm = 4\nboundary = \"clamped-start\"\npressures_kpa = [{ladder}]\n"
        ),
        csv: None,
        command: &["simulate"],
    });
    for h in ["12", "6", "3", "1.5", "0.75", "0.1"] {
        out.push(Case {
            group: "mesh",
            label: format!("bare pillow, {h} mm mesh, 30 kPa"),
            scene: bare("30", "").replace("mesh_size_mm = 4", &format!("mesh_size_mm = {h}")),
            csv: None,
            command: &["simulate"],
        });
    }
    for cfl in ["0.5", "0.9", "0.99", "1.0", "1.5", "10"] {
        out.push(Case {
            group: "RD time step",
            label: format!("cfl = {cfl} of the stability limit"),
            scene: format!(
                "{SMALL}[orientation.top]\nkind = \"uniform\"\nangle_deg = 30\n[pattern]\npitch_mm = 8\ncfl = {cfl}\n"
            ),
            csv: None,
            command: &["pattern"],
        });
    }
    let (xc, yc) = (50.0, 20.0);
    let fields: Vec<(&str, Box<dyn Fn(f64, f64) -> (f64, f64)>)> = vec![
        ("+1/2 disclination at the centre", Box::new(move |x, y| (0.5 * (y - yc).atan2(x - xc).to_degrees(), 1.0))),
        ("-1/2 disclination at the centre", Box::new(move |x, y| (-0.5 * (y - yc).atan2(x - xc).to_degrees(), 1.0))),
        ("0 / 90 deg jump at mid length", Box::new(|x, _| (if x < 50.0 { 0.0 } else { 90.0 }, 1.0))),
        (
            "isotropic hole (strength 0) in a 45 deg field",
            Box::new(move |x, y| (45.0, if (x - xc).hypot(y - yc) < 12.0 { 0.0 } else { 1.0 })),
        ),
        (
            "random angle at every node",
            Box::new(|x, y| {
                let h = ((x * 12.9898 + y * 78.233).sin() * 43758.5453).fract().abs();
                (180.0 * h - 90.0, 1.0)
            }),
        ),
    ];
    for (label, f) in fields {
        out.push(Case {
            group: "defect field",
            label: format!("{label}: texture, laser, heat press, inflation"),
            scene: defect_scene(),
            csv: Some(field_csv(f)),
            command: &["run"],
        });
    }
    out.push(Case {
        group: "defect field",
        label: "random angles: Kevlar embroidery".into(),
        scene: defect_scene()
            .replace("[orientation.top]", "[materials]\npreset = \"kevlar-spandex\"\n[orientation.top]")
            .replace("targets = [\"laser\", \"heatpress\"]", "targets = [\"embroidery\"]"),
        csv: Some(field_csv(|x, y| {
            (180.0 * ((x * 12.9898 + y * 78.233).sin() * 43758.5453).fract().abs() - 90.0, 1.0)
        })),
        command: &["run"],
    });
    let sheet = |l: f64, w: f64, seal: f64, pitch: f64, targets: &str| {
        format!(
            "version = 1\n[sheet]\nlength_mm = {l}\nwidth_mm = {w}\nseal_band_mm = {seal}\n[sheet.valve]\nend = \"none\"\n\
             [orientation.top]\nkind = \"uniform\"\nangle_deg = 30\n[pattern]\npitch_mm = {pitch}\n[fabrication]\ntargets = [{targets}]\n"
        )
    };
    out.push(Case {
        group: "sheet size",
        label: "smallest sheet, 20 x 10 mm, 1 mm seal band, 3.2 mm pitch, laser".into(),
        scene: sheet(20.0, 10.0, 1.0, 3.2, "\"laser\""),
        csv: None,
        command: &["run"],
    });
    out.push(Case {
        group: "sheet size",
        label: "20 x 10 mm sheet, 5 mm seal band (nothing inside)".into(),
        scene: sheet(20.0, 10.0, 5.0, 2.0, "\"laser\""),
        csv: None,
        command: &["run"],
    });
    out.push(Case {
        group: "sheet size",
        label: "1500 x 600 mm sheet (bigger than the laser bed)".into(),
        scene: sheet(1500.0, 600.0, 6.0, 10.0, "\"laser\""),
        csv: None,
        command: &["run"],
    });
    out.push(Case {
        group: "sheet size",
        label: "sheet below the smallest, 12 x 6 mm".into(),
        scene: sheet(12.0, 6.0, 1.0, 2.0, ""),
        csv: None,
        command: &["pattern"],
    });
    out.push(Case {
        group: "sheet size",
        label: "1500 x 600 mm sheet, texture only".into(),
        scene: sheet(1500.0, 600.0, 6.0, 10.0, ""),
        csv: None,
        command: &["pattern"],
    });
    out.push(Case {
        group: "sheet size",
        label: "largest sheet, 5 x 2 m, 2 mm pitch (memory)".into(),
        scene: sheet(5000.0, 2000.0, 6.0, 2.0, ""),
        csv: None,
        command: &["pattern"],
    });
    out
}

/// Text output files holding a NaN or infinity.
fn non_finite_files(dir: &Path) -> Vec<String> {
    let mut bad = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else { continue };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            if !["json", "csv", "svg", "dxf", "vtk", "obj"].contains(&ext) {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            let lower = text.to_lowercase();
            let has = |w: &str| {
                lower.match_indices(w).any(|(i, _)| {
                    let before = lower[..i].chars().last().is_none_or(|c| !c.is_ascii_alphabetic());
                    let after = lower[i + w.len()..].chars().next().is_none_or(|c| !c.is_ascii_alphabetic());
                    before && after
                })
            };
            if has("nan") || has("inf") || has("infinity") {
                bad.push(p.strip_prefix(dir).unwrap_or(&p).display().to_string());
            }
        }
    }
    bad
}

fn summary(out: &Path, command: &str) -> String {
    let Ok(text) = std::fs::read_to_string(out.join("report.json")) else { return String::new() };
    let r: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let st = &r["stages"];
    let mut parts = Vec::new();
    if let Some(m) = st["simulate"]["measures"].as_array().and_then(|m| m.last()) {
        parts.push(format!(
            "{} kPa: height {:.1} mm, twist {:+.1} deg, strain {:.2}; {} Newton its",
            m["p_kpa"],
            m["inflation_height_mm"].as_f64().unwrap_or(f64::NAN),
            m["twist_deg"].as_f64().unwrap_or(f64::NAN),
            m["max_strain"].as_f64().unwrap_or(f64::NAN),
            st["simulate"]["newton_iterations"]
        ));
    }
    if (command == "pattern" || command == "run")
        && let Some(f) = st["pattern"]["faces"].as_array().and_then(|f| f.first())
    {
        let m = &f["metrics"];
        parts.push(format!(
            "stiff {:.3}, period {}",
            m["stiff_fraction"].as_f64().unwrap_or(f64::NAN),
            m["period_mm"].as_f64().map(|p| format!("{p:.2} mm")).unwrap_or_else(|| "-".into())
        ));
    }
    if let Some(c) = st["cam"]["faces"].as_array().and_then(|f| f.first()) {
        parts.push(format!("{} patches", c["patches"]));
    }
    if let Some(w) = st["embroidery"]["worksheet"].as_object() {
        parts.push(format!("{} stitches", w["stitches"]));
    }
    let warnings = r["warnings"].as_array().map(|w| w.len()).unwrap_or(0);
    if warnings > 0 {
        let first = r["warnings"][0]["message"].as_str().unwrap_or("");
        parts.push(format!("{warnings} warning(s): {}", shorten(first, 90)));
    }
    parts.join("; ")
}

fn shorten(s: &str, n: usize) -> String {
    let s = s.replace('|', "/").replace('\n', " ");
    if s.chars().count() <= n { s } else { format!("{}...", s.chars().take(n).collect::<String>()) }
}

fn main() {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_fspa"));
    let base = std::env::temp_dir().join(format!("fspa-stress-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    println!("| group | case | command | exit | s | outcome | NaN-free |");
    println!("|---|---|---|---|---|---|---|");
    let (mut passed, mut total) = (0, 0);
    for (i, c) in cases().iter().enumerate() {
        let dir = base.join(format!("case{i:02}"));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let scene = dir.join("scene.toml");
        std::fs::write(&scene, &c.scene).expect("write scene");
        if let Some(csv) = &c.csv {
            std::fs::write(dir.join("field.csv"), csv).expect("write field");
        }
        let out = dir.join("out");
        let t0 = Instant::now();
        let mut args: Vec<&str> = vec!["-q", c.command[0], scene.to_str().expect("utf-8 path"), "--out"];
        args.push(out.to_str().expect("utf-8 path"));
        args.extend(&c.command[1..]);
        let o = Command::new(&exe).args(&args).output().expect("run fspa");
        let secs = t0.elapsed().as_secs_f64();
        let code = o.status.code().unwrap_or(-1);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let outcome = if code == 0 {
            summary(&out, c.command[0])
        } else {
            // the scene's first problem, else the message's first line
            let line = stderr
                .lines()
                .find(|l| l.trim_start().starts_with("- "))
                .or_else(|| stderr.lines().find(|l| !l.trim().is_empty()))
                .unwrap_or("");
            shorten(line.trim_start().trim_start_matches("- "), 170)
        };
        let bad = non_finite_files(&out);
        let ok = (code == 0 || (2..=4).contains(&code)) && bad.is_empty() && !stderr.contains("panicked");
        total += 1;
        passed += ok as usize;
        println!(
            "| {} | {} | `fspa {}` | {} | {:.1} | {} | {} |",
            c.group,
            c.label,
            c.command.join(" "),
            code,
            secs,
            outcome,
            if bad.is_empty() { "yes".to_string() } else { format!("NO: {}", bad.join(", ")) }
        );
    }
    println!("\n{passed} of {total} cases converged or failed with a specific message, with finite outputs.");
    let _ = std::fs::remove_dir_all(&base);
    if passed != total {
        std::process::exit(1);
    }
}
