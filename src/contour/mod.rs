//! Isocontours of a face's texture: the level set `u = threshold` of the pattern's smooth field,
//! traced by marching squares with linear interpolation (the `contour` crate, a d3-contour port
//! that matches scikit-image's `find_contours` vertex for vertex), in mm.
//!
//! Tracing the smooth field rather than the binary raster gives sub-cell accurate outlines (the
//! raster's staircase is gone). Two details make the outlines exact at the texture zone's edge:
//! the field is extended by one cell beyond the grid (edge values replicated) and into the
//! inactive valve cells (nearest active value), so a stiff region that meets the edge is traced
//! past it and then clipped exactly to the zone by [`crate::offset`]; and the crate's ring
//! orientation (outer rings clockwise in y-up) is normalised there too.

use contour::ContourBuilder;
use kurbo::Point;

use crate::geom::Ring;
use crate::pattern::FacePattern;

/// The field extended by one cell on every side, with inactive cells filled from their nearest
/// active neighbours (breadth-first), as f64.
pub fn extended_field(p: &FacePattern) -> (Vec<f64>, usize, usize) {
    let (nx, ny) = (p.grid.nx, p.grid.ny);
    let mut val: Vec<f64> = p.u.iter().map(|&v| v as f64).collect();
    let mut known: Vec<bool> = p.active.iter().map(|&a| a != 0).collect();
    let mut frontier: Vec<usize> = (0..nx * ny).filter(|&k| known[k]).collect();
    while frontier.len() < nx * ny && !frontier.is_empty() {
        let mut next = Vec::new();
        let mut updates: Vec<(usize, f64)> = Vec::new();
        for k in 0..nx * ny {
            if known[k] {
                continue;
            }
            let (i, j) = (k % nx, k / nx);
            let mut acc = (0.0, 0usize);
            for (di, dj) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                let (a, b) = (i as i64 + di, j as i64 + dj);
                if a >= 0 && b >= 0 && (a as usize) < nx && (b as usize) < ny {
                    let q = b as usize * nx + a as usize;
                    if known[q] {
                        acc = (acc.0 + val[q], acc.1 + 1);
                    }
                }
            }
            if acc.1 > 0 {
                updates.push((k, acc.0 / acc.1 as f64));
            }
        }
        if updates.is_empty() {
            break;
        }
        for (k, v) in updates {
            val[k] = v;
            known[k] = true;
            next.push(k);
        }
        frontier.extend(next);
    }
    let (ex, ey) = (nx + 2, ny + 2);
    let mut out = vec![0.0; ex * ey];
    for j in 0..ey {
        let sj = j.saturating_sub(1).min(ny - 1);
        for i in 0..ex {
            let si = i.saturating_sub(1).min(nx - 1);
            out[j * ex + i] = val[sj * nx + si];
        }
    }
    (out, ex, ey)
}

/// Traces the stiff regions (`u > threshold`) of a face pattern into rings in sheet coordinates
/// (mm). Ring orientation: outer boundaries and holes alternate; normalise before use.
pub fn trace(p: &FacePattern) -> TracedRings {
    if !p.stiff.contains(&1) {
        return TracedRings::default();
    }
    let (field, ex, ey) = extended_field(p);
    // The contour crate puts sample i at coordinate i + 0.5; extended sample i is grid cell
    // i - 1, whose centre is at x0 + (i - 0.5) hx. So x = x0 + (c - 1) hx.
    let builder = ContourBuilder::new(ex, ey, true)
        .x_origin(p.grid.x0 - p.grid.hx)
        .y_origin(p.grid.y0 - p.grid.hy)
        .x_step(p.grid.hx)
        .y_step(p.grid.hy);
    let Ok(contours) = builder.contours(&field, &[p.threshold as f64]) else {
        return TracedRings::default();
    };
    let mut rings = Vec::new();
    for c in contours {
        for poly in c.geometry().0.iter() {
            for ls in std::iter::once(poly.exterior()).chain(poly.interiors()) {
                let mut r: Ring = ls.0.iter().map(|q| Point::new(q.x, q.y)).collect();
                // the crate repeats the first vertex at the end
                if r.len() > 1 && r.first() == r.last() {
                    r.pop();
                }
                r.dedup();
                if r.len() >= 3 {
                    rings.push(r);
                }
            }
        }
    }
    TracedRings { rings }
}

/// Traced rings, before normalisation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TracedRings {
    pub rings: Vec<Ring>,
}

impl TracedRings {
    pub fn vertex_count(&self) -> usize {
        self.rings.iter().map(Vec::len).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{Face, Tensor2};
    use crate::geom::signed_area;
    use crate::pattern::{GridSpec, TextureMetrics};

    fn pattern(nx: usize, ny: usize, f: impl Fn(f64, f64) -> f32) -> FacePattern {
        let grid = GridSpec { nx, ny, hx: 0.5, hy: 0.25, x0: 3.0, y0: 7.0 };
        let u: Vec<f32> = (0..nx * ny).map(|k| grid.centre(k % nx, k / nx)).map(|(x, y)| f(x, y)).collect();
        let stiff = u.iter().map(|&v| (v > 0.0) as u8).collect();
        FacePattern {
            face: Face::Top,
            key: String::new(),
            method: "test".into(),
            grid,
            u,
            threshold: 0.0,
            stiff,
            active: vec![1; nx * ny],
            orientation: vec![Tensor2::ZERO; nx * ny],
            metrics: TextureMetrics {
                stiff_fraction: 0.0,
                period_mm: None,
                pitch_mm: 1.0,
                period_error: None,
                orientation_error_deg: None,
                expected_alignment: "none".into(),
            },
            run: None,
        }
    }

    #[test]
    fn a_disc_is_traced_at_its_true_radius_and_position() {
        // u = 2 - distance to (10, 12): the level set u = 0 is a circle of radius 2
        let p = pattern(30, 40, |x, y| (2.0 - ((x - 10.0).powi(2) + (y - 12.0).powi(2)).sqrt()) as f32);
        let t = trace(&p);
        assert_eq!(t.rings.len(), 1);
        let r = &t.rings[0];
        let cx = r.iter().map(|q| q.x).sum::<f64>() / r.len() as f64;
        let cy = r.iter().map(|q| q.y).sum::<f64>() / r.len() as f64;
        assert!((cx - 10.0).abs() < 0.01 && (cy - 12.0).abs() < 0.01, "centre ({cx}, {cy})");
        for q in r {
            let d = ((q.x - 10.0).powi(2) + (q.y - 12.0).powi(2)).sqrt();
            assert!((d - 2.0).abs() < 0.02, "radius {d}");
        }
        let area = signed_area(r).abs();
        assert!((area / (std::f64::consts::PI * 4.0) - 1.0).abs() < 0.01, "area {area}");
    }

    #[test]
    fn regions_touching_the_edge_are_traced_past_it() {
        // stiff for x < 5 (zone x from 3 to 18): the outline must extend beyond x = 3
        let p = pattern(30, 8, |x, _| (5.0 - x) as f32);
        let t = trace(&p);
        assert_eq!(t.rings.len(), 1);
        let xmin = t.rings[0].iter().map(|q| q.x).fold(f64::INFINITY, f64::min);
        let xmax = t.rings[0].iter().map(|q| q.x).fold(f64::NEG_INFINITY, f64::max);
        assert!(xmin < 3.0, "{xmin}");
        assert!((xmax - 5.0).abs() < 1e-9, "linear field traced exactly: {xmax}");
    }
}
