//! PNG previews (tiny-skia): the binary texture, and the orientation field as a colour map (hue =
//! fibre angle, saturation = anisotropy) with short glyphs along the fibres. Images have y up like
//! the sheet: the top image row is the sheet's largest y.

use tiny_skia::{Paint, PathBuilder, Pixmap, PremultipliedColorU8, Stroke, Transform};

use crate::pattern::FacePattern;

/// Longest image side, pixels.
const MAX_SIDE: f64 = 1600.0;
/// Largest scale, pixels per mm.
const MAX_PX_PER_MM: f64 = 4.0;

fn scale(p: &FacePattern) -> (f64, u32, u32) {
    let (wmm, hmm) = (p.grid.nx as f64 * p.grid.hx, p.grid.ny as f64 * p.grid.hy);
    let s = MAX_PX_PER_MM.min(MAX_SIDE / wmm.max(hmm));
    (s, (wmm * s).ceil().max(1.0) as u32, (hmm * s).ceil().max(1.0) as u32)
}

fn cell_at(p: &FacePattern, s: f64, px: u32, py: u32, h: u32) -> usize {
    let x = (px as f64 + 0.5) / s;
    let y = ((h - 1 - py) as f64 + 0.5) / s;
    let i = ((x / p.grid.hx) as usize).min(p.grid.nx - 1);
    let j = ((y / p.grid.hy) as usize).min(p.grid.ny - 1);
    j * p.grid.nx + i
}

fn encode(pm: &Pixmap) -> Vec<u8> {
    pm.encode_png().expect("encoding an in-memory pixmap cannot fail")
}

/// Black = stiff, white = soft, grey = valve zone.
pub fn texture_png(p: &FacePattern) -> Vec<u8> {
    let (s, w, h) = scale(p);
    let mut pm = Pixmap::new(w, h).expect("non-empty image");
    let px = pm.pixels_mut();
    for py in 0..h {
        for qx in 0..w {
            let k = cell_at(p, s, qx, py, h);
            let v = if p.active[k] == 0 {
                200
            } else if p.stiff[k] != 0 {
                20
            } else {
                255
            };
            px[(py * w + qx) as usize] = PremultipliedColorU8::from_rgba(v, v, v, 255).expect("opaque");
        }
    }
    encode(&pm)
}

fn hsv(h: f64, s: f64, v: f64) -> (u8, u8, u8) {
    let c = v * s;
    let hp = (h.rem_euclid(360.0)) / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let q = |t: f64| ((t + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    (q(r), q(g), q(b))
}

/// Hue = fibre angle (0 deg red, 45 deg yellow-green, 90 deg cyan, -45 deg violet), saturation =
/// anisotropy, with a black glyph along the fibre every `pitch_mm`.
pub fn orientation_png(p: &FacePattern, pitch_mm: f64) -> Vec<u8> {
    let (s, w, h) = scale(p);
    let mut pm = Pixmap::new(w, h).expect("non-empty image");
    {
        let px = pm.pixels_mut();
        for py in 0..h {
            for qx in 0..w {
                let k = cell_at(p, s, qx, py, h);
                let t = p.orientation[k];
                let (r, g, b) = if p.active[k] == 0 {
                    (200, 200, 200)
                } else {
                    hsv(2.0 * t.angle().to_degrees(), t.anisotropy().clamp(0.0, 1.0), 0.95)
                };
                px[(py * w + qx) as usize] = PremultipliedColorU8::from_rgba(r, g, b, 255).expect("opaque");
            }
        }
    }
    let mut paint = Paint::default();
    paint.set_color_rgba8(0, 0, 0, 255);
    paint.anti_alias = true;
    let stroke = Stroke { width: (0.12 * pitch_mm * s).clamp(1.0, 4.0) as f32, ..Stroke::default() };
    let (wmm, hmm) = (p.grid.nx as f64 * p.grid.hx, p.grid.ny as f64 * p.grid.hy);
    let mut pb = PathBuilder::new();
    let mut y = 0.5 * pitch_mm;
    while y < hmm {
        let mut x = 0.5 * pitch_mm;
        while x < wmm {
            let i = ((x / p.grid.hx) as usize).min(p.grid.nx - 1);
            let j = ((y / p.grid.hy) as usize).min(p.grid.ny - 1);
            let k = j * p.grid.nx + i;
            let t = p.orientation[k];
            let len = 0.4 * pitch_mm * t.anisotropy().clamp(0.0, 1.0);
            if p.active[k] != 0 && len > 0.02 * pitch_mm {
                let (sn, cs) = t.angle().sin_cos();
                let (x0, y0) = (x - len * cs, y - len * sn);
                let (x1, y1) = (x + len * cs, y + len * sn);
                pb.move_to((x0 * s) as f32, (h as f64 - y0 * s) as f32);
                pb.line_to((x1 * s) as f32, (h as f64 - y1 * s) as f32);
            }
            x += pitch_mm;
        }
        y += pitch_mm;
    }
    if let Some(path) = pb.finish() {
        pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
    encode(&pm)
}

/// The orientation field of a grid (the optimiser's result) over its extent, coloured as
/// [`orientation_png`] with a glyph every `pitch_mm`.
pub fn field_png(g: &crate::field::GridField, pitch_mm: f64) -> Vec<u8> {
    let (wmm, hmm) = (((g.nx - 1) as f64 * g.dx).max(1.0), ((g.ny - 1) as f64 * g.dy).max(1.0));
    let s = MAX_PX_PER_MM.min(MAX_SIDE / wmm.max(hmm));
    let (w, h) = ((wmm * s).ceil().max(1.0) as u32, (hmm * s).ceil().max(1.0) as u32);
    let mut pm = Pixmap::new(w, h).expect("non-empty image");
    let at = |x: f64, y: f64| g.at(g.x0 + x, g.y0 + y);
    {
        let px = pm.pixels_mut();
        for py in 0..h {
            for qx in 0..w {
                let t = at((qx as f64 + 0.5) / s, ((h - 1 - py) as f64 + 0.5) / s);
                let (r, gg, b) = hsv(2.0 * t.angle().to_degrees(), t.anisotropy().clamp(0.0, 1.0), 0.95);
                px[(py * w + qx) as usize] = PremultipliedColorU8::from_rgba(r, gg, b, 255).expect("opaque");
            }
        }
    }
    let mut paint = Paint::default();
    paint.set_color_rgba8(0, 0, 0, 255);
    paint.anti_alias = true;
    let stroke = Stroke { width: (0.12 * pitch_mm * s).clamp(1.0, 4.0) as f32, ..Stroke::default() };
    let mut pb = PathBuilder::new();
    let mut y = 0.5 * pitch_mm.min(hmm);
    while y < hmm {
        let mut x = 0.5 * pitch_mm.min(wmm);
        while x < wmm {
            let t = at(x, y);
            let len = 0.4 * pitch_mm * t.anisotropy().clamp(0.0, 1.0);
            if len > 0.02 * pitch_mm {
                let (sn, cs) = t.angle().sin_cos();
                pb.move_to(((x - len * cs) * s) as f32, (h as f64 - (y - len * sn) * s) as f32);
                pb.line_to(((x + len * cs) * s) as f32, (h as f64 - (y + len * sn) * s) as f32);
            }
            x += pitch_mm;
        }
        y += pitch_mm;
    }
    if let Some(path) = pb.finish() {
        pm.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
    encode(&pm)
}
