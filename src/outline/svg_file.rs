//! The SVG reader: every drawn shape (`path`, `polygon`, `polyline`, `line`, `rect`, `circle`,
//! `ellipse`) outside `defs`, `clipPath`, `mask`, `marker`, `pattern` and `symbol`, with its
//! ancestors' and its own `transform`, mapped to mm by the root element's stated size and
//! `viewBox` (see the module documentation of [`crate::outline`]).

use std::path::Path;

use kurbo::{Affine, BezPath, Circle, Ellipse, PathEl, Point, Rect, RoundedRect, Shape, SvgArc};
use svg::node::element::tag::Type;
use svg::parser::Event;

use super::{Outline, OutlineError, OutlineOptions, RawPath, invalid, single_outline, unstated_units};

/// Tolerance of an arc's cubic approximation relative to its radius: far below any flattening
/// tolerance, so that the flattening's is the only error that counts (cubics approximate a
/// quarter circle to 2.7e-4 of its radius; the error falls with the sixth power of the angle).
const CURVE: f64 = 1e-7;

/// Containers whose contents are not drawn where they stand.
const HIDDEN: [&str; 6] = ["defs", "clipPath", "mask", "marker", "pattern", "symbol"];

/// mm per unit of an absolute CSS length unit; None for px, % and no unit.
fn unit_mm(unit: &str) -> Option<f64> {
    match unit {
        "mm" => Some(1.0),
        "cm" => Some(10.0),
        "in" => Some(25.4),
        "pt" => Some(25.4 / 72.0),
        "pc" => Some(25.4 / 6.0),
        "Q" | "q" => Some(0.25),
        _ => None,
    }
}

/// A length attribute: its number and unit.
fn length(v: &str) -> Option<(f64, String)> {
    let v = v.trim();
    // the unit is the trailing run of letters (or %), so an exponent (1.5e2mm) stays in the number
    let num = v.trim_end_matches(|c: char| c.is_ascii_alphabetic() || c == '%');
    let unit = &v[num.len()..];
    let x: f64 = num.trim().parse().ok()?;
    x.is_finite().then(|| (x, unit.trim().to_string()))
}

fn numbers(v: &str) -> Option<Vec<f64>> {
    v.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect()
}

/// An SVG transform list (`matrix`, `translate`, `scale`, `rotate`, `skewX`, `skewY`).
fn transform(v: &str) -> Option<Affine> {
    let mut a = Affine::IDENTITY;
    let mut rest = v.trim();
    while !rest.is_empty() {
        let open = rest.find('(')?;
        let close = rest.find(')')?;
        let name = rest[..open].trim().trim_start_matches(',').trim();
        let args = numbers(&rest[open + 1..close])?;
        let t = match (name, args.as_slice()) {
            ("matrix", [a, b, c, d, e, f]) => Affine::new([*a, *b, *c, *d, *e, *f]),
            ("translate", [x]) => Affine::translate((*x, 0.0)),
            ("translate", [x, y]) => Affine::translate((*x, *y)),
            ("scale", [s]) => Affine::scale(*s),
            ("scale", [x, y]) => Affine::scale_non_uniform(*x, *y),
            ("rotate", [deg]) => Affine::rotate(deg.to_radians()),
            ("rotate", [deg, cx, cy]) => Affine::rotate_about(deg.to_radians(), Point::new(*cx, *cy)),
            ("skewX", [deg]) => Affine::skew(deg.to_radians().tan(), 0.0),
            ("skewY", [deg]) => Affine::skew(0.0, deg.to_radians().tan()),
            _ => return None,
        };
        a *= t;
        rest = rest[close + 1..].trim_start();
    }
    Some(a)
}

/// SVG path data (`d`) as a Bézier path: every command, absolute and relative, implicit
/// repetitions, smooth curves, and elliptical arcs turned into cubics within [`CURVE`].
fn path_data(d: &str) -> Result<BezPath, String> {
    let b = d.as_bytes();
    let mut i = 0usize;
    let skip = |i: &mut usize| {
        while *i < b.len() && (b[*i].is_ascii_whitespace() || b[*i] == b',') {
            *i += 1;
        }
    };
    let number = |i: &mut usize| -> Result<f64, String> {
        skip(i);
        let start = *i;
        if *i < b.len() && (b[*i] == b'+' || b[*i] == b'-') {
            *i += 1;
        }
        let mut dot = false;
        while *i < b.len() && (b[*i].is_ascii_digit() || (b[*i] == b'.' && !dot)) {
            dot |= b[*i] == b'.';
            *i += 1;
        }
        if *i < b.len() && (b[*i] == b'e' || b[*i] == b'E') {
            let save = *i;
            *i += 1;
            if *i < b.len() && (b[*i] == b'+' || b[*i] == b'-') {
                *i += 1;
            }
            if *i < b.len() && b[*i].is_ascii_digit() {
                while *i < b.len() && b[*i].is_ascii_digit() {
                    *i += 1;
                }
            } else {
                *i = save;
            }
        }
        d[start..*i]
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("a number expected at byte {start}"))
    };
    let flag = |i: &mut usize| -> Result<bool, String> {
        skip(i);
        match b.get(*i) {
            Some(b'0') => {
                *i += 1;
                Ok(false)
            }
            Some(b'1') => {
                *i += 1;
                Ok(true)
            }
            _ => Err(format!("an arc flag (0 or 1) expected at byte {i}")),
        }
    };
    let mut bp = BezPath::new();
    let (mut cur, mut start) = (Point::ZERO, Point::ZERO);
    // the last command's control point, for the smooth curves (S/T reflect it)
    let mut last_cubic: Option<Point> = None;
    let mut last_quad: Option<Point> = None;
    let mut cmd = 0u8;
    loop {
        skip(&mut i);
        if i >= b.len() {
            break;
        }
        if b[i].is_ascii_alphabetic() {
            cmd = b[i];
            i += 1;
        } else if cmd == 0 || cmd.eq_ignore_ascii_case(&b'z') {
            return Err(format!("a command expected at byte {i}"));
        }
        let rel = cmd.is_ascii_lowercase();
        let at = |x: f64, y: f64, cur: Point| if rel { Point::new(cur.x + x, cur.y + y) } else { Point::new(x, y) };
        let (mut nc, mut nq) = (None, None);
        match cmd.to_ascii_uppercase() {
            b'M' => {
                let p = at(number(&mut i)?, number(&mut i)?, cur);
                bp.move_to(p);
                (cur, start) = (p, p);
                // further pairs are lines
                cmd = if rel { b'l' } else { b'L' };
            }
            b'L' => {
                cur = at(number(&mut i)?, number(&mut i)?, cur);
                bp.line_to(cur);
            }
            b'H' => {
                let x = number(&mut i)?;
                cur = Point::new(if rel { cur.x + x } else { x }, cur.y);
                bp.line_to(cur);
            }
            b'V' => {
                let y = number(&mut i)?;
                cur = Point::new(cur.x, if rel { cur.y + y } else { y });
                bp.line_to(cur);
            }
            b'C' | b'S' => {
                let p1 = if cmd.eq_ignore_ascii_case(&b'c') {
                    at(number(&mut i)?, number(&mut i)?, cur)
                } else {
                    last_cubic.map_or(cur, |c| Point::new(2.0 * cur.x - c.x, 2.0 * cur.y - c.y))
                };
                let p2 = at(number(&mut i)?, number(&mut i)?, cur);
                let p3 = at(number(&mut i)?, number(&mut i)?, cur);
                bp.curve_to(p1, p2, p3);
                (cur, nc) = (p3, Some(p2));
            }
            b'Q' | b'T' => {
                let p1 = if cmd.eq_ignore_ascii_case(&b'q') {
                    at(number(&mut i)?, number(&mut i)?, cur)
                } else {
                    last_quad.map_or(cur, |c| Point::new(2.0 * cur.x - c.x, 2.0 * cur.y - c.y))
                };
                let p2 = at(number(&mut i)?, number(&mut i)?, cur);
                bp.quad_to(p1, p2);
                (cur, nq) = (p2, Some(p1));
            }
            b'A' => {
                let (rx, ry) = (number(&mut i)?.abs(), number(&mut i)?.abs());
                let rot = number(&mut i)?.to_radians();
                let (large_arc, sweep) = (flag(&mut i)?, flag(&mut i)?);
                let to = at(number(&mut i)?, number(&mut i)?, cur);
                let arc = SvgArc { from: cur, to, radii: kurbo::Vec2::new(rx, ry), x_rotation: rot, large_arc, sweep };
                match kurbo::Arc::from_svg_arc(&arc) {
                    Some(a) => a.to_cubic_beziers(CURVE * rx.max(ry), |p1, p2, p3| bp.curve_to(p1, p2, p3)),
                    None => bp.line_to(to),
                }
                cur = to;
            }
            b'Z' => {
                bp.close_path();
                cur = start;
            }
            _ => return Err(format!("unknown command `{}`", cmd as char)),
        }
        last_cubic = nc;
        last_quad = nq;
    }
    Ok(bp)
}

/// The outline in an SVG document.
pub fn outline_from_svg(text: &str, path: &Path, opts: &OutlineOptions) -> Result<Outline, OutlineError> {
    let parser = svg::read(text)
        .map_err(|e| invalid(path, format!("cannot be read as SVG: {e}"), "save the outline as plain SVG"))?;
    let mut stack: Vec<(String, Affine)> = Vec::new();
    let mut hidden = 0usize;
    let mut page: Option<Affine> = None;
    let mut units = String::new();
    let mut shapes: Vec<(BezPath, Affine, String)> = Vec::new();
    for event in parser {
        let (name, kind, attrs) = match event {
            Event::Tag(name, kind, attrs) => (name, kind, attrs),
            Event::Error(e) => {
                return Err(invalid(path, format!("is not well-formed SVG: {e}"), "save the outline as plain SVG"));
            }
            _ => continue,
        };
        if kind == Type::End {
            if let Some((open, _)) = stack.pop() {
                if HIDDEN.contains(&open.as_str()) {
                    hidden = hidden.saturating_sub(1);
                }
            }
            continue;
        }
        let get = |k: &str| attrs.get(k).map(|v| v.to_string());
        let parent = stack.last().map_or(Affine::IDENTITY, |(_, a)| *a);
        let own = match get("transform") {
            Some(t) => transform(&t).ok_or_else(|| {
                invalid(
                    path,
                    format!("has a <{name}> transform it cannot read: `{t}`"),
                    "flatten the transforms (Inkscape: Path > Object to Path, with transforms applied)",
                )
            })?,
            None => Affine::IDENTITY,
        };
        let ctm = parent * own;
        if name == "svg" && page.is_none() {
            let (p, u) = page_transform(&get("width"), &get("height"), &get("viewBox"), path, opts)?;
            page = Some(p);
            units = u;
        }
        if kind == Type::Start {
            stack.push((name.to_string(), ctm));
            if HIDDEN.contains(&name) {
                hidden += 1;
            }
        }
        if hidden > 0 {
            continue;
        }
        let num = |k: &str| -> Result<f64, OutlineError> {
            match get(k) {
                None => Ok(0.0),
                Some(v) => match length(&v) {
                    Some((x, u)) if u.is_empty() || u == "px" => Ok(x),
                    _ => Err(invalid(
                        path,
                        format!("has a <{name}> {k} it cannot read: `{v}`"),
                        "give plain numbers in the drawing's user units",
                    )),
                },
            }
        };
        let shape: Option<BezPath> = match name {
            "path" => {
                let d = get("d").unwrap_or_default();
                Some(path_data(&d).map_err(|e| {
                    invalid(path, format!("has a <path> whose d cannot be read ({e})"), "save the outline as plain SVG")
                })?)
            }
            "polygon" | "polyline" => {
                let v = numbers(&get("points").unwrap_or_default()).filter(|v| v.len() % 2 == 0).ok_or_else(|| {
                    invalid(path, format!("has a <{name}> whose points cannot be read"), "give the points as x,y pairs")
                })?;
                let mut bp = BezPath::new();
                for (i, xy) in v.chunks(2).enumerate() {
                    if i == 0 { bp.move_to((xy[0], xy[1])) } else { bp.line_to((xy[0], xy[1])) }
                }
                if name == "polygon" && !v.is_empty() {
                    bp.close_path();
                }
                Some(bp)
            }
            "line" => {
                let mut bp = BezPath::new();
                bp.move_to((num("x1")?, num("y1")?));
                bp.line_to((num("x2")?, num("y2")?));
                Some(bp)
            }
            "rect" => {
                let r = Rect::new(num("x")?, num("y")?, num("x")? + num("width")?, num("y")? + num("height")?);
                let rx = num("rx")?.max(num("ry")?);
                Some(if rx > 0.0 { RoundedRect::from_rect(r, rx).to_path(CURVE * rx) } else { r.to_path(1.0) })
            }
            "circle" => {
                let r = num("r")?;
                Some(Circle::new((num("cx")?, num("cy")?), r).to_path(CURVE * r))
            }
            "ellipse" => {
                let (rx, ry) = (num("rx")?, num("ry")?);
                Some(Ellipse::new((num("cx")?, num("cy")?), (rx, ry), 0.0).to_path(CURVE * rx.max(ry)))
            }
            _ => None,
        };
        if let Some(s) = shape {
            shapes.push((s, ctm, name.to_string()));
        }
    }
    let Some(page) = page else {
        return Err(invalid(path, "has no <svg> root element", "save the outline as SVG"));
    };
    let mut paths = Vec::new();
    for (shape, ctm, _) in shapes {
        let mut mm = shape;
        mm.apply_affine(page * ctm);
        let mut current: Option<RawPath> = None;
        kurbo::flatten(mm.iter(), opts.tolerance_mm, |el| match el {
            PathEl::MoveTo(p) => {
                paths.extend(current.take());
                current = Some(RawPath { points: vec![p], closed: false });
            }
            PathEl::LineTo(p) => {
                if let Some(c) = current.as_mut() {
                    c.points.push(p);
                }
            }
            PathEl::ClosePath => {
                if let Some(c) = current.as_mut() {
                    c.closed = true;
                }
            }
            _ => {}
        });
        paths.extend(current.take());
    }
    single_outline(paths, path, units, opts)
}

/// The map from the document's user units to mm (y up, the page's bottom-left corner at the
/// origin) and the unit it was stated in.
fn page_transform(
    width: &Option<String>,
    height: &Option<String>,
    view_box: &Option<String>,
    path: &Path,
    opts: &OutlineOptions,
) -> Result<(Affine, String), OutlineError> {
    let abs = |v: &Option<String>| -> Option<(f64, String)> {
        let (x, u) = length(v.as_deref()?)?;
        unit_mm(&u).map(|f| (x * f, u))
    };
    let vb = match view_box {
        Some(v) => Some(numbers(v).filter(|n| n.len() == 4 && n[2] > 0.0 && n[3] > 0.0).ok_or_else(|| {
            invalid(path, format!("has a viewBox it cannot read: `{v}`"), "give four numbers: min-x min-y width height")
        })?),
        None => None,
    };
    let (w, h) = (abs(width), abs(height));
    // mm per user unit, and the unit as stated
    let (s, unit) = match (&vb, &w, &h) {
        (Some(vb), Some((wm, u)), hm) => {
            let s = wm / vb[2];
            if let Some((hm, _)) = hm {
                let sh = hm / vb[3];
                if (sh - s).abs() > 1e-6 * s {
                    return Err(invalid(
                        path,
                        format!("scales its viewBox unevenly ({:.6} mm per unit across, {:.6} up)", s, sh),
                        "give width and height in the viewBox's proportions",
                    ));
                }
            }
            (s, u.clone())
        }
        (Some(vb), None, Some((hm, u))) => (hm / vb[3], u.clone()),
        // without a viewBox user units are CSS pixels, 1/96 in
        (None, Some((_, u)), _) | (None, None, Some((_, u))) => (25.4 / 96.0, u.clone()),
        _ => unstated_units(
            path,
            opts,
            "its root <svg> has no width or height in mm, cm, in, pt or pc",
            "give the root element a width such as \"200mm\" with its viewBox (Inkscape: Document Properties, display units mm)",
        )?,
    };
    let (x0, top) = match &vb {
        Some(vb) => (vb[0], vb[1] + vb[3]),
        None => (0.0, h.as_ref().map_or(0.0, |(hm, _)| hm / s)),
    };
    Ok((Affine::new([s, 0.0, 0.0, -s, -x0 * s, top * s]), unit))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::signed_area;

    fn read(svg: &str) -> Result<Outline, OutlineError> {
        outline_from_svg(svg, Path::new("finger.svg"), &OutlineOptions::default())
    }

    #[test]
    fn a_rectangle_in_mm_maps_to_the_page_with_y_up() {
        let o = read(r#"<svg xmlns="http://www.w3.org/2000/svg" width="300mm" height="40mm" viewBox="0 0 300 40"><rect x="0" y="0" width="300" height="40"/></svg>"#).unwrap();
        assert!((o.area() - 12000.0).abs() < 1e-9);
        assert_eq!(o.bounds(), [0.0, 0.0, 300.0, 40.0]);
        assert_eq!(o.units, "mm");
    }

    #[test]
    fn lengths_keep_their_exponent_apart_from_their_unit() {
        assert_eq!(length("1.5e2mm"), Some((150.0, "mm".to_string())));
        assert_eq!(length(" 20 cm "), Some((20.0, "cm".to_string())));
        assert_eq!(length("100"), Some((100.0, String::new())));
        assert_eq!(length("50%"), Some((50.0, "%".to_string())));
        assert_eq!(length("mm"), None);
    }

    #[test]
    fn units_and_view_box_scale_the_drawing() {
        // 4 in wide over 400 user units: 0.254 mm per unit; a 100 x 50 unit rectangle at (100, 20)
        let o =
            read(r#"<svg width="4in" height="2in" viewBox="0 0 400 200"><path d="M100 20 h100 v50 h-100 Z"/></svg>"#)
                .unwrap();
        assert!((o.area() - 100.0 * 50.0 * 0.254 * 0.254).abs() < 1e-9);
        let b = o.bounds();
        assert!((b[0] - 25.4).abs() < 1e-9 && (b[3] - (200.0 - 20.0) * 0.254).abs() < 1e-9, "{b:?}");
    }

    #[test]
    fn arcs_and_curves_are_flattened_within_the_tolerance() {
        // a 20 mm-radius disc as two arcs, and a rounded-end finger with a cubic side
        let o = read(r#"<svg width="100mm" height="100mm" viewBox="0 0 100 100"><path d="M30 50 A20 20 0 0 1 70 50 A20 20 0 0 1 30 50 Z"/></svg>"#).unwrap();
        let exact = std::f64::consts::PI * 400.0;
        // an inscribed polygon within 0.05 mm of the circle: area short by at most perimeter * tol
        assert!(o.area() < exact && exact - o.area() < 2.0 * std::f64::consts::PI * 20.0 * 0.05, "{}", o.area());
        for p in &o.ring {
            let r = ((p.x - 50.0).powi(2) + (p.y - 50.0).powi(2)).sqrt();
            assert!((r - 20.0).abs() < 0.05 + 1e-9, "{r}");
        }
        let fine = outline_from_svg(
            r#"<svg width="100mm" height="100mm" viewBox="0 0 100 100"><circle cx="50" cy="50" r="20"/></svg>"#,
            Path::new("c.svg"),
            &OutlineOptions { tolerance_mm: 0.001, ..Default::default() },
        )
        .unwrap();
        assert!((fine.area() - exact).abs() < 2.0 * std::f64::consts::PI * 20.0 * 0.001, "{}", fine.area());
        assert!(fine.ring.len() > o.ring.len());
    }

    #[test]
    fn transforms_of_groups_and_elements_compose() {
        let o = read(r#"<svg width="100mm" height="100mm" viewBox="0 0 100 100"><g transform="translate(10,20)"><rect transform="scale(2)" x="0" y="0" width="5" height="5"/></g><defs><rect width="90" height="90"/></defs></svg>"#).unwrap();
        assert!((o.area() - 100.0).abs() < 1e-9);
        assert_eq!(o.bounds(), [10.0, 70.0, 20.0, 80.0]);
        assert!(signed_area(&o.ring) > 0.0);
    }

    #[test]
    fn bad_outlines_are_refused_with_the_fix() {
        let cases = [
            (r#"<svg viewBox="0 0 100 100"><rect width="10" height="10"/></svg>"#, "states no units"),
            (
                r#"<svg width="100px" height="100px" viewBox="0 0 100 100"><rect width="10" height="10"/></svg>"#,
                "states no units",
            ),
            (
                r#"<svg width="100mm" height="100mm" viewBox="0 0 100 100"><path d="M0 0 L10 0 L10 10"/></svg>"#,
                "is open",
            ),
            (
                r#"<svg width="100mm" height="100mm" viewBox="0 0 100 100"><rect width="10" height="10"/><rect x="20" width="10" height="10"/></svg>"#,
                "holds 2 paths",
            ),
            (
                r#"<svg width="100mm" height="100mm" viewBox="0 0 100 100"><path d="M0 0 L10 10 L10 0 L0 10 Z"/></svg>"#,
                "crosses itself",
            ),
            (
                r#"<svg width="100mm" height="100mm" viewBox="0 0 100 100"><path d="M0 0 h10 v10 Z M20 20 h5 v5 Z"/></svg>"#,
                "holds 2 paths",
            ),
            (r#"<svg width="100mm" height="100mm" viewBox="0 0 100 100"></svg>"#, "holds no path"),
            (
                r#"<svg width="100mm" height="50mm" viewBox="0 0 100 100"><rect width="10" height="10"/></svg>"#,
                "unevenly",
            ),
            (
                r#"<svg width="100mm" height="100mm" viewBox="0 0 100 100"><path d="M0 0 L10 0 Q"/></svg>"#,
                "cannot be read",
            ),
            (
                r#"<svg width="100mm" height="100mm" viewBox="0 0 100 100"><rect transform="perspective(3)" width="10" height="10"/></svg>"#,
                "transform it cannot read",
            ),
        ];
        for (svg, want) in cases {
            let e = read(svg).unwrap_err().to_string();
            assert!(e.contains(want) && e.starts_with("finger.svg: "), "{svg}: {e}");
        }
        // the scene's statement makes unitless numbers mm
        let o = outline_from_svg(
            r#"<svg viewBox="0 0 100 100"><rect width="10" height="20"/></svg>"#,
            Path::new("a.svg"),
            &OutlineOptions { assume_mm: true, ..Default::default() },
        )
        .unwrap();
        assert!((o.area() - 200.0).abs() < 1e-9);
        assert_eq!(o.units, "mm (assumed)");
    }
}
