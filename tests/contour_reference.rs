//! The contour tracer against an independent reference: scikit-image's `find_contours` on the
//! same field, vertex for vertex (issue 3).

mod common;

use common::*;
use fspa::field::{Face, Tensor2};
use fspa::pattern::{FacePattern, GridSpec, TextureMetrics};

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
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn traced_rings_match_scikit_image_vertex_for_vertex() {
    // isolated blobs, an annulus (a ring with a hole) and an island in its hole, away from the edge
    let grid = GridSpec { nx: 140, ny: 90, hx: 0.7, hy: 0.45, x0: 12.0, y0: -3.0 };
    let bump =
        |x: f64, y: f64, cx: f64, cy: f64, s: f64| (-((x - cx).powi(2) + (y - cy).powi(2)) / (2.0 * s * s)).exp();
    let u: Vec<f32> = (0..grid.cells())
        .map(|k| {
            let (x, y) = grid.centre(k % grid.nx, k / grid.nx);
            let r = ((x - 50.0).powi(2) + (y - 17.0).powi(2)).sqrt();
            let annulus = (-((r - 9.0) / 2.5).powi(2)).exp();
            (annulus
                + bump(x, y, 50.0, 17.0, 1.2)
                + bump(x, y, 25.0, 10.0, 3.0)
                + 0.8 * bump(x, y, 90.0, 25.0, 4.0)
                + 0.7 * bump(x, y, 97.0, 28.0, 2.0)
                - 0.5) as f32
        })
        .collect();
    let stiff: Vec<u8> = u.iter().map(|&v| (v > 0.0) as u8).collect();
    let p = FacePattern {
        face: Face::Top,
        key: String::new(),
        method: "test".into(),
        grid,
        u: u.clone(),
        threshold: 0.0,
        stiff,
        active: vec![1; grid.cells()],
        orientation: vec![Tensor2::ZERO; grid.cells()],
        metrics: TextureMetrics {
            stiff_fraction: 0.0,
            period_mm: None,
            pitch_mm: 1.0,
            period_error: None,
            orientation_error_deg: None,
            expected_alignment: "none".into(),
        },
        run: None,
    };
    let rings = fspa::contour::trace(&p).rings;
    assert!(rings.len() >= 5, "{} rings", rings.len());
    let tmp = TempDir::new("contour-ref");
    let field: Vec<f64> = u.iter().map(|&v| v as f64).collect();
    let npy = tmp.path().join("field.npy");
    write_npy(&npy, &field, grid.ny, grid.nx);
    let doc = serde_json::json!({
        "x0": grid.x0, "y0": grid.y0, "hx": grid.hx, "hy": grid.hy,
        "rings": rings.iter().map(|r| r.iter().map(|q| [q.x, q.y]).collect::<Vec<_>>()).collect::<Vec<_>>(),
    });
    let jpath = tmp.path().join("rings.json");
    std::fs::write(&jpath, doc.to_string()).unwrap();
    let out: serde_json::Value =
        serde_json::from_str(&py("compare_contours.py", &[npy.to_str().unwrap(), "0.0", jpath.to_str().unwrap()]))
            .unwrap();
    assert_eq!(out["rings"].as_u64().unwrap() as usize, rings.len());
}
