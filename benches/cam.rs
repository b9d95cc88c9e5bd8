//! Benchmarks of the polygonisation and laser target (run: `cargo bench --bench cam`), printed as
//! the Markdown tables of BENCHMARKS.md:
//!
//! 1. contour tracing (marching squares of the level set) against grid size, against
//!    scikit-image's `find_contours` on the same raster in the same run (when `FSPA_PYTHON` points
//!    at a Python with scikit-image: `pip install -r benches/requirements.txt`);
//! 2. the whole laser target for both faces (tracing, cleanup, layout, cut plan, DXF bytes)
//!    against grid size;
//! 3. the cleanup's accuracy: traced area against the raster's stiff fraction, as the chord
//!    tolerance varies.

use std::process::Command;
use std::time::Instant;

use fspa::cam::face_patches;
use fspa::export::drawing::{DrawingWriter, DxfWriter};
use fspa::field::{Face, FaceField, Tensor2};
use fspa::laser::{laser_drawing, laser_job};
use fspa::layout::sheet_layout;
use fspa::pattern::PatternSettings;
use fspa::pattern::{FaceJob, FacePattern, TextureSource, generate};
use fspa::progress::Silent;
use fspa::scene::{CamSettings, Sheet};

fn best_of<T, F: FnMut() -> T>(n: usize, mut f: F) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..n {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("n >= 1"))
}

fn pattern(sheet: &Sheet, cpp: f64) -> FacePattern {
    let settings = PatternSettings { cells_per_pitch: cpp, ..Default::default() };
    let src = TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(0.5, 0.7)));
    let job = FaceJob {
        face: Face::Top,
        source: &src,
        zone: sheet.texture_zone(),
        valve: sheet.valve_zone(),
        mask: None,
        settings: &settings,
    };
    generate(&job, "bench", &Silent).expect("pattern").0
}

/// Writes a little-endian f64 2-D array as .npy.
fn write_npy(path: &std::path::Path, data: &[f64], ny: usize, nx: usize) {
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({ny}, {nx}), }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for v in data {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    std::fs::write(path, bytes).expect("write npy");
}

fn main() {
    let python = std::env::var("FSPA_PYTHON").ok();
    let sheets =
        [("300 x 80", Sheet::rectangle(300.0, 80.0, 6.0)), ("1000 x 400", Sheet::rectangle(1000.0, 400.0, 6.0))];
    println!("### Contour tracing against grid size (uniform field at 28.6 deg, strength 0.7, 10 mm pitch)\n");
    println!(
        "| sheet mm | cells/pitch | raster | rings / vertices | skimage pieces / vertices | fspa trace ms | contour crate alone ms | scikit-image find_contours ms | skimage / crate |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut laser_rows = Vec::new();
    for (name, sheet) in &sheets {
        let cpps: &[f64] = if sheet.length_mm > 500.0 { &[10.0] } else { &[6.0, 10.0, 16.0, 24.0] };
        for &cpp in cpps {
            let p = pattern(sheet, cpp);
            let (t_trace, rings) = best_of(5, || fspa::contour::trace(&p));
            let (field, ex, ey) = fspa::contour::extended_field(&p);
            let builder = contour::ContourBuilder::new(ex, ey, true);
            let (t_crate, _) = best_of(5, || builder.contours(&field, &[p.threshold as f64]).expect("contours"));
            let sk = python.as_ref().map(|py| {
                let path = std::env::temp_dir().join(format!("fspa-bench-{}.npy", std::process::id()));
                write_npy(&path, &field, ey, ex);
                let o = Command::new(py)
                    .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/benches/skimage_contours.py"))
                    .arg(&path)
                    .arg(format!("{}", p.threshold as f64))
                    .output()
                    .expect("run python");
                let _ = std::fs::remove_file(&path);
                let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or(serde_json::Value::Null);
                v["seconds"]
                    .as_f64()
                    .map(|s| (s, v["contours"].as_u64().unwrap_or(0), v["vertices"].as_u64().unwrap_or(0)))
            });
            let (sk_ms, ratio, sk_counts) = match sk.flatten() {
                Some((s, c, v)) => (format!("{:.2}", 1e3 * s), format!("{:.1}", s / t_crate), format!("{c} / {v}")),
                None => ("(set FSPA_PYTHON)".into(), "-".into(), "-".into()),
            };
            println!(
                "| {name} | {cpp} | {} x {} | {} / {} | {sk_counts} | {:.2} | {:.2} | {sk_ms} | {ratio} |",
                p.grid.nx,
                p.grid.ny,
                rings.rings.len(),
                rings.vertex_count(),
                1e3 * t_trace,
                1e3 * t_crate
            );
            laser_rows.push((name.to_string(), cpp, sheet.clone(), p));
        }
    }

    println!(
        "\n### The whole laser target against grid size (both faces: tracing, cleanup, layout, cut plan, DXF bytes)\n"
    );
    println!(
        "| sheet mm | cells/pitch | patches | cuts | DXF KiB | face cleanup ms | layout + cut plan + DXF ms | total ms | stiff fraction raster / final |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let settings = CamSettings::default();
    for (name, cpp, sheet, p) in &laser_rows {
        let mut bottom = p.clone();
        bottom.face = Face::Bottom;
        let zone = sheet.rect_shape().zone;
        let (t_faces, faces) =
            best_of(3, || vec![face_patches(p, &zone, 1.5, &settings), face_patches(&bottom, &zone, 1.5, &settings)]);
        let (t_rest, (cuts, bytes)) = best_of(3, || {
            let layout = sheet_layout(&sheet.rect_shape(), &faces, &settings);
            let job = laser_job(&layout, 0.2, settings.chord_tolerance_mm);
            let d = laser_drawing("bench", &layout, &job);
            (job.cuts.len(), DxfWriter.write(&d).len())
        });
        println!(
            "| {name} | {cpp} | {} | {cuts} | {:.0} | {:.1} | {:.1} | {:.1} | {:.4} / {:.4} |",
            faces[0].patches.len() + faces[1].patches.len(),
            bytes as f64 / 1024.0,
            1e3 * t_faces,
            1e3 * t_rest,
            1e3 * (t_faces + t_rest),
            faces[0].report.raster_fraction,
            faces[0].report.final_fraction
        );
    }

    println!("\n### Chord tolerance against outline accuracy (300 x 80 sheet, 10 cells per pitch)\n");
    println!("| chord tolerance mm | vertices | cleanup ms | traced fraction - raster fraction | final fraction |");
    println!("|---|---|---|---|---|");
    let (_, _, sheet, p) = &laser_rows[1];
    for chord in [0.005, 0.01, 0.03, 0.1, 0.3] {
        let s = CamSettings { chord_tolerance_mm: chord, ..Default::default() };
        let (t, f) = best_of(3, || face_patches(p, &sheet.rect_shape().zone, 1.5, &s));
        let r = &f.report;
        println!(
            "| {chord} | {} | {:.1} | {:+.5} | {:.4} |",
            r.vertices,
            1e3 * t,
            r.traced_fraction - r.raster_fraction,
            r.final_fraction
        );
    }
}
