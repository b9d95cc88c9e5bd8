//! Small line plots as SVG (the `svg` crate: a preview, f32 is plenty): one panel per quantity,
//! several series per panel, axes with round-number ticks.

use svg::Document;
use svg::node::element::{Line, Polyline, Rectangle, Text as SvgText};

/// One series of a panel.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title, axis labels and its series.
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

const COLOURS: [&str; 6] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf"];

/// Ticks at a 1-2-5 step between `lo` and `hi`, each with its label: as many decimals as the
/// step needs (0.6, never 0.6000000000000001) and never `-0`.
fn nice_ticks(lo: f64, hi: f64) -> Vec<(f64, String)> {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| span / s <= 6.0).unwrap_or(10.0 * mag);
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let k0 = (lo / step).ceil() as i64;
    let mut out = Vec::new();
    let mut k = k0;
    while (k as f64) * step <= hi + 1e-9 * step && out.len() < 50 {
        let t = k as f64 * step;
        let mut label = format!("{t:.decimals$}");
        if label.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
            label = label.trim_start_matches('-').to_string();
        }
        out.push((t, label));
        k += 1;
    }
    out
}

fn text(x: f32, y: f32, s: &str, size: f32, anchor: &str) -> SvgText {
    SvgText::new(s)
        .set("x", x)
        .set("y", y)
        .set("font-size", size)
        .set("font-family", "sans-serif")
        .set("text-anchor", anchor)
}

/// Renders panels side by side (two per row).
pub fn panels_svg(title: &str, panels: &[Panel]) -> Vec<u8> {
    let (pw, ph) = (360.0f32, 240.0f32);
    let cols = 2usize.min(panels.len().max(1));
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (pw * cols as f32, ph * rows as f32 + 30.0);
    let mut doc = Document::new().set("width", w).set("height", h).set("viewBox", (0.0, 0.0, w, h));
    doc = doc.add(Rectangle::new().set("width", w).set("height", h).set("fill", "white"));
    doc = doc.add(text(w / 2.0, 20.0, title, 14.0, "middle"));
    for (k, p) in panels.iter().enumerate() {
        let (ox, oy) = ((k % cols) as f32 * pw, 30.0 + (k / cols) as f32 * ph);
        let (l, r, t, b) = (ox + 55.0, ox + pw - 15.0, oy + 25.0, oy + ph - 40.0);
        let pts: Vec<(f64, f64)> = p
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|q| q.0.is_finite() && q.1.is_finite())
            .collect();
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for q in &pts {
            x0 = x0.min(q.0);
            x1 = x1.max(q.0);
            y0 = y0.min(q.1);
            y1 = y1.max(q.1);
        }
        if pts.is_empty() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        if (x1 - x0).abs() < 1e-12 {
            x0 -= 0.5;
            x1 += 0.5;
        }
        if (y1 - y0).abs() < 1e-12 * y1.abs().max(1.0) {
            let d = 0.5 * y1.abs().max(1.0);
            y0 -= d;
            y1 += d;
        }
        let pad = 0.05 * (y1 - y0);
        let (y0, y1) = (y0 - pad, y1 + pad);
        let sx = |x: f64| l + ((x - x0) / (x1 - x0)) as f32 * (r - l);
        let sy = |y: f64| b - ((y - y0) / (y1 - y0)) as f32 * (b - t);
        doc = doc.add(text((l + r) / 2.0, oy + 15.0, &p.title, 12.0, "middle"));
        doc = doc.add(
            Rectangle::new()
                .set("x", l)
                .set("y", t)
                .set("width", r - l)
                .set("height", b - t)
                .set("fill", "none")
                .set("stroke", "#444")
                .set("stroke-width", 1),
        );
        let (xt, yt) = if pts.is_empty() { (vec![], vec![]) } else { (nice_ticks(x0, x1), nice_ticks(y0, y1)) };
        for (tx, label) in xt {
            let x = sx(tx);
            doc = doc.add(Line::new().set("x1", x).set("y1", b).set("x2", x).set("y2", b + 4.0).set("stroke", "#444"));
            doc = doc.add(text(x, b + 15.0, &label, 9.0, "middle"));
        }
        for (ty, label) in yt {
            let y = sy(ty);
            doc = doc.add(Line::new().set("x1", l - 4.0).set("y1", y).set("x2", l).set("y2", y).set("stroke", "#444"));
            doc = doc.add(Line::new().set("x1", l).set("y1", y).set("x2", r).set("y2", y).set("stroke", "#eee"));
            doc = doc.add(text(l - 6.0, y + 3.0, &label, 9.0, "end"));
        }
        if pts.is_empty() {
            doc = doc.add(
                text((l + r) / 2.0, (t + b) / 2.0, "not defined for this shape", 10.0, "middle").set("fill", "#777"),
            );
        }
        doc = doc.add(text((l + r) / 2.0, b + 30.0, &p.x_label, 10.0, "middle"));
        doc = doc.add(
            text(ox + 12.0, (t + b) / 2.0, &p.y_label, 10.0, "middle")
                .set("transform", format!("rotate(-90 {} {})", ox + 12.0, (t + b) / 2.0)),
        );
        for (si, s) in p.series.iter().enumerate() {
            let c = COLOURS[si % COLOURS.len()];
            let coords: Vec<String> = s
                .points
                .iter()
                .filter(|q| q.0.is_finite() && q.1.is_finite())
                .map(|q| format!("{},{}", sx(q.0), sy(q.1)))
                .collect();
            doc = doc.add(
                Polyline::new()
                    .set("points", coords.join(" "))
                    .set("fill", "none")
                    .set("stroke", c)
                    .set("stroke-width", 1.8),
            );
            doc = doc.add(text(r - 4.0, t + 12.0 + 12.0 * si as f32, &s.label, 9.0, "end").set("fill", c));
        }
    }
    doc.to_string().into_bytes()
}

#[cfg(test)]
mod tests {
    use super::nice_ticks;

    #[test]
    fn tick_labels_have_the_steps_decimals_and_no_negative_zero() {
        let labels: Vec<String> = nice_ticks(-0.05, 1.05).into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let labels: Vec<String> = nice_ticks(-1.0, 21.0).into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["0", "5", "10", "15", "20"]);
        assert!(nice_ticks(-3e-17, 2.0).iter().all(|t| !t.1.starts_with("-0")));
    }
}
