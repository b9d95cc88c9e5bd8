//! Deformed shapes: legacy VTK (ParaView), Wavefront OBJ, and a shaded PNG rendering.

use tiny_skia::{FillRule, Paint, PathBuilder, Pixmap, Transform};

use crate::field::Face;
use crate::mesh::Mesh;

/// Legacy ASCII VTK UNSTRUCTURED_GRID (read by ParaView, VisIt and meshio): deformed points,
/// triangles (cell type 5), the displacement as point data and the face (0 top, 1 bottom) and
/// membrane stiffness along x as cell data.
pub fn vtk(mesh: &Mesh, x: &[[f64; 3]], title: &str, stiffness_x: &[f64]) -> Vec<u8> {
    let mut s = String::from("# vtk DataFile Version 3.0\n");
    s += &format!("{}\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS {} double\n", title.replace('\n', " "), x.len());
    for p in x {
        s += &format!("{:.9e} {:.9e} {:.9e}\n", p[0], p[1], p[2]);
    }
    s += &format!("CELLS {} {}\n", mesh.tris.len(), 4 * mesh.tris.len());
    for t in &mesh.tris {
        s += &format!("3 {} {} {}\n", t.n[0], t.n[1], t.n[2]);
    }
    s += &format!("CELL_TYPES {}\n", mesh.tris.len());
    for _ in &mesh.tris {
        s += "5\n";
    }
    s += &format!("POINT_DATA {}\nVECTORS displacement double\n", x.len());
    for (p, r) in x.iter().zip(&mesh.nodes) {
        s += &format!("{:.9e} {:.9e} {:.9e}\n", p[0] - r[0], p[1] - r[1], p[2] - r[2]);
    }
    s += &format!("CELL_DATA {}\nSCALARS face int 1\nLOOKUP_TABLE default\n", mesh.tris.len());
    for t in &mesh.tris {
        s += if t.face == Face::Top { "0\n" } else { "1\n" };
    }
    s += "SCALARS stiffness_x_mpa double 1\nLOOKUP_TABLE default\n";
    for v in stiffness_x {
        s += &format!("{v:.6e}\n");
    }
    s.into_bytes()
}

/// Wavefront OBJ of the deformed surface (top and bottom faces as groups).
pub fn obj(mesh: &Mesh, x: &[[f64; 3]], title: &str) -> Vec<u8> {
    let mut s = format!("# {title}\n# units: mm\n");
    for p in x {
        s += &format!("v {:.9} {:.9} {:.9}\n", p[0], p[1], p[2]);
    }
    for face in Face::BOTH {
        s += &format!("g {}\n", face.name());
        for t in mesh.tris.iter().filter(|t| t.face == face) {
            s += &format!("f {} {} {}\n", t.n[0] + 1, t.n[1] + 1, t.n[2] + 1);
        }
    }
    s.into_bytes()
}

/// The oblique view of [`render_png`]: azimuth and elevation, radians.
pub const OBLIQUE: (f64, f64) = (-0.6, 0.5);
/// The side view (x-z plane, seen from -y).
pub const SIDE: (f64, f64) = (0.0, 0.0);
/// The plan view (x-y plane, seen from above).
pub const PLAN: (f64, f64) = (0.0, std::f64::consts::FRAC_PI_2);

/// A shaded rendering: an oblique view above, the side view (x-z) below; top face blue, bottom
/// face orange, Lambert shading from a fixed light.
pub fn render_png(mesh: &Mesh, x: &[[f64; 3]], width: u32) -> Vec<u8> {
    render_views_png(mesh, x, width, &[OBLIQUE, SIDE])
}

/// A shaded rendering of the views given as (azimuth about z, elevation about x) in radians,
/// stacked from the top at one common scale (so lengths compare between the views).
pub fn render_views_png(mesh: &Mesh, x: &[[f64; 3]], width: u32, views: &[(f64, f64)]) -> Vec<u8> {
    let mut panels = Vec::new();
    for &(az, el) in views {
        // rotate about z by az, then tilt about x by el (elevation): screen = (X, Z) after rotation
        let (sa, ca) = az.sin_cos();
        let (se, ce) = el.sin_cos();
        let proj = |p: [f64; 3]| {
            let (x1, y1, z1) = (ca * p[0] - sa * p[1], sa * p[0] + ca * p[1], p[2]);
            let (y2, z2) = (ce * y1 - se * z1, se * y1 + ce * z1);
            // screen x, screen y (up), depth (toward the viewer is -y2)
            (x1, z2 + 0.0 * y2, y2)
        };
        let pts: Vec<(f64, f64, f64)> = x.iter().map(|p| proj(*p)).collect();
        panels.push(pts);
    }
    let mut boxes = Vec::new();
    for pts in &panels {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in pts {
            x0 = x0.min(p.0);
            x1 = x1.max(p.0);
            y0 = y0.min(p.1);
            y1 = y1.max(p.1);
        }
        boxes.push((x0, x1, y0, y1));
    }
    let span = boxes.iter().map(|b| b.1 - b.0).fold(1e-9, f64::max);
    let scale = (width as f64 - 40.0) / span;
    let heights: Vec<u32> = boxes.iter().map(|b| ((b.3 - b.2) * scale + 30.0).ceil() as u32).collect();
    let total_h: u32 = heights.iter().sum::<u32>().max(10);
    let mut pm = Pixmap::new(width, total_h).expect("non-empty image");
    pm.fill(tiny_skia::Color::from_rgba8(250, 250, 250, 255));
    let light = {
        let l = [0.3f64, -0.5, 0.8];
        let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        l.map(|v| v / n)
    };
    let mut yoff = 0.0;
    for (k, pts) in panels.iter().enumerate() {
        let b = boxes[k];
        let mut order: Vec<usize> = (0..mesh.tris.len()).collect();
        // painter's algorithm: farthest first (largest depth)
        let depth = |t: usize| mesh.tris[t].n.iter().map(|&i| pts[i].2).sum::<f64>();
        order.sort_by(|&a, &c| depth(c).total_cmp(&depth(a)));
        for t in order {
            let tr = &mesh.tris[t];
            let [a, bb, c] = tr.n.map(|i| x[i]);
            let (u, v) = ([bb[0] - a[0], bb[1] - a[1], bb[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]]);
            let nrm = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            let l = (nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]).sqrt().max(1e-300);
            let shade = 0.35 + 0.65 * ((nrm[0] * light[0] + nrm[1] * light[1] + nrm[2] * light[2]) / l).abs();
            let base = if tr.face == Face::Top { (70.0, 130.0, 200.0) } else { (230.0, 140.0, 60.0) };
            let col = |c: f64| (c * shade).clamp(0.0, 255.0) as u8;
            let mut paint = Paint::default();
            paint.set_color_rgba8(col(base.0), col(base.1), col(base.2), 255);
            paint.anti_alias = true;
            let sp =
                |i: usize| ((20.0 + (pts[i].0 - b.0) * scale) as f32, (yoff + 15.0 + (b.3 - pts[i].1) * scale) as f32);
            let mut pb = PathBuilder::new();
            let (p0, p1, p2) = (sp(tr.n[0]), sp(tr.n[1]), sp(tr.n[2]));
            pb.move_to(p0.0, p0.1);
            pb.line_to(p1.0, p1.1);
            pb.line_to(p2.0, p2.1);
            pb.close();
            if let Some(path) = pb.finish() {
                pm.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
            }
        }
        yoff += heights[k] as f64;
    }
    pm.encode_png().expect("encoding an in-memory pixmap cannot fail")
}
