//! Stitch files: Tajima DST and Melco EXP writers and readers, and the stitch previews, every
//! format one implementation of [`StitchWriter`].
//!
//! Units are 0.1 mm, y up, relative to the design's origin (the centre of its extents, where the
//! machine starts). Positions are rounded to the 0.1 mm grid as absolute coordinates and every
//! record moves between two rounded positions, so rounding never accumulates (the error of any
//! needle point is at most 0.05 mm per axis).
//!
//! **DST** ([`DstWriter`]): a 512-byte header (`LA`, `ST` = records including END, `CO`, extents
//! `+X -X +Y -Y` in the file's y-up frame, `AX AY` = end point relative to the start, `MX MY PD`),
//! then 3-byte records, each axis in balanced ternary (digits -1, 0, 1 at weights 1, 3, 9, 27,
//! 81, so at most 121 units per record), byte 2 carrying the jump and colour-change flags. Longer
//! moves become `max(ceil(|dx|/121), ceil(|dy|/121))` equal records. DST has no trim: a trim is a
//! run of `trim_after_jumps` jumps summing to zero (`+2,+2  -4,-4  +2,+2`), which machines trim on.
//! END is `00 00 F3`.
//!
//! **EXP** ([`ExpWriter`]): 2-byte signed stitches (limit +-127, never -128: 0x80 escapes),
//! `80 04 dx dy` jumps, `80 80 07 00` trims, `80 01 00 00` stops; no header, no end marker.

use kurbo::Point;
use serde::Serialize;

use crate::stitch::{Command, StitchPlan};

/// An output format for stitch plans.
pub trait StitchWriter {
    fn extension(&self) -> &'static str;
    fn write(&self, plan: &StitchPlan) -> Vec<u8>;
}

/// Commands on the 0.1 mm grid, absolute, relative to the design origin.
pub fn quantise(plan: &StitchPlan) -> Vec<(Command, i32, i32)> {
    let q = |p: Point| (((p.x - plan.origin.x) * 10.0).round() as i32, ((p.y - plan.origin.y) * 10.0).round() as i32);
    plan.commands
        .iter()
        .map(|c| {
            let (x, y) = q(c.at);
            (c.cmd, x, y)
        })
        .collect()
}

/// Splits a move into `n` records of at most `limit` units per axis, summing exactly.
fn split(dx: i32, dy: i32, limit: i32) -> Vec<(i32, i32)> {
    let n = ((dx.abs() + limit - 1) / limit).max((dy.abs() + limit - 1) / limit).max(1);
    (0..n)
        .map(|i| {
            let part = |d: i32| ((d as i64 * (i as i64 + 1)) / n as i64 - (d as i64 * i as i64) / n as i64) as i32;
            (part(dx), part(dy))
        })
        .collect()
}

/// Balanced-ternary digits of `v` (|v| <= 121) at weights 1, 3, 9, 27, 81.
fn ternary(mut v: i32) -> [i32; 5] {
    let mut d = [0; 5];
    for slot in d.iter_mut() {
        let mut r = v.rem_euclid(3);
        if r == 2 {
            r = -1;
        }
        *slot = r;
        v = (v - r) / 3;
    }
    d
}

fn dst_record(dx: i32, dy: i32, jump: bool) -> [u8; 3] {
    let (x, y) = (ternary(dx), ternary(dy));
    let bit = |cond: bool, b: u8| if cond { 1u8 << b } else { 0 };
    let b0 = bit(y[0] == 1, 7)
        | bit(y[0] == -1, 6)
        | bit(y[2] == 1, 5)
        | bit(y[2] == -1, 4)
        | bit(x[2] == -1, 3)
        | bit(x[2] == 1, 2)
        | bit(x[0] == -1, 1)
        | bit(x[0] == 1, 0);
    let b1 = bit(y[1] == 1, 7)
        | bit(y[1] == -1, 6)
        | bit(y[3] == 1, 5)
        | bit(y[3] == -1, 4)
        | bit(x[3] == -1, 3)
        | bit(x[3] == 1, 2)
        | bit(x[1] == -1, 1)
        | bit(x[1] == 1, 0);
    let b2 = 0x03 | bit(jump, 7) | bit(y[4] == 1, 5) | bit(y[4] == -1, 4) | bit(x[4] == -1, 3) | bit(x[4] == 1, 2);
    [b0, b1, b2]
}

/// Tajima DST.
pub struct DstWriter {
    /// Jump records in a trim run (the machine's trim threshold).
    pub trim_after_jumps: u32,
}

/// The zero-sum jump run that makes a DST trim: +2, -4, +4, ..., closing with +-2.
fn trim_run(n: u32) -> Vec<(i32, i32)> {
    let n = n.max(2) as usize;
    let mut out = vec![(2, 2)];
    let mut sum = 2;
    for i in 1..n - 1 {
        let d = if i % 2 == 1 { -4 } else { 4 };
        out.push((d, d));
        sum += d;
    }
    out.push((-sum, -sum));
    out
}

impl StitchWriter for DstWriter {
    fn extension(&self) -> &'static str {
        "dst"
    }

    fn write(&self, plan: &StitchPlan) -> Vec<u8> {
        let mut recs: Vec<[u8; 3]> = Vec::new();
        let (mut cx, mut cy) = (0i32, 0i32);
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (0, 0, 0, 0);
        // fspa designs are one thread: no colour changes
        let colours = 0;
        for (cmd, x, y) in quantise(plan) {
            match cmd {
                Command::Stitch | Command::Jump => {
                    for (dx, dy) in split(x - cx, y - cy, 121) {
                        recs.push(dst_record(dx, dy, cmd == Command::Jump));
                        cx += dx;
                        cy += dy;
                        xmin = xmin.min(cx);
                        xmax = xmax.max(cx);
                        ymin = ymin.min(cy);
                        ymax = ymax.max(cy);
                    }
                }
                Command::Trim => {
                    for (dx, dy) in trim_run(self.trim_after_jumps) {
                        recs.push(dst_record(dx, dy, true));
                    }
                }
                Command::End => {}
            }
        }
        if plan.commands.iter().any(|c| c.cmd == Command::End) {
            recs.push([0x00, 0x00, 0xF3]);
        }
        let name: String = plan.name.chars().filter(|c| c.is_ascii_graphic() || *c == ' ').take(16).collect();
        let sign = |v: i32| if v < 0 { '-' } else { '+' };
        let mut h = String::new();
        h += &format!("LA:{name:<16}\r");
        h += &format!("ST:{:>7}\r", recs.len());
        h += &format!("CO:{colours:>3}\r");
        h += &format!("+X:{xmax:>5}\r-X:{:>5}\r+Y:{ymax:>5}\r-Y:{:>5}\r", xmin.abs(), ymin.abs());
        h += &format!("AX:{}{:>5}\rAY:{}{:>5}\r", sign(cx), cx.abs(), sign(cy), cy.abs());
        h += "MX:+    0\rMY:+    0\rPD:******\r";
        let mut out = h.into_bytes();
        out.push(0x1A);
        out.resize(512, b' ');
        for r in recs {
            out.extend_from_slice(&r);
        }
        out
    }
}

/// Melco EXP.
pub struct ExpWriter;

impl StitchWriter for ExpWriter {
    fn extension(&self) -> &'static str {
        "exp"
    }

    fn write(&self, plan: &StitchPlan) -> Vec<u8> {
        let mut out = Vec::new();
        let (mut cx, mut cy) = (0i32, 0i32);
        for (cmd, x, y) in quantise(plan) {
            match cmd {
                Command::Stitch | Command::Jump => {
                    for (dx, dy) in split(x - cx, y - cy, 127) {
                        if cmd == Command::Jump {
                            out.extend_from_slice(&[0x80, 0x04]);
                        }
                        out.push(dx as i8 as u8);
                        out.push(dy as i8 as u8);
                        cx += dx;
                        cy += dy;
                    }
                }
                Command::Trim => out.extend_from_slice(&[0x80, 0x80, 0x07, 0x00]),
                Command::End => {}
            }
        }
        out
    }
}

/// A decoded record: the command and the position after it (0.1 mm, y up, from the start).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Decoded {
    pub cmd: DecodedCmd,
    pub x: i32,
    pub y: i32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DecodedCmd {
    Stitch,
    Jump,
    Trim,
    ColourChange,
    End,
}

/// A stitch file could not be read.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {message}. Fix: give a Tajima DST (.dst) or Melco EXP (.exp) file")]
pub struct StitchFileError {
    pub file: String,
    pub message: String,
}

/// A decoded stitch file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StitchFile {
    pub format: &'static str,
    /// DST header fields (name, value) in file order.
    pub header: Vec<(String, String)>,
    pub records: Vec<Decoded>,
    /// Bytes after the END record (DST) that were ignored.
    pub trailing_bytes: usize,
    pub has_end: bool,
}

fn unternary(b0: u8, b1: u8, b2: u8) -> (i32, i32) {
    let b = |v: u8, k: u8| ((v >> k) & 1) as i32;
    let x = b(b0, 0) - b(b0, 1)
        + 9 * (b(b0, 2) - b(b0, 3))
        + 3 * (b(b1, 0) - b(b1, 1))
        + 27 * (b(b1, 2) - b(b1, 3))
        + 81 * (b(b2, 2) - b(b2, 3));
    let y = b(b0, 7) - b(b0, 6)
        + 9 * (b(b0, 5) - b(b0, 4))
        + 3 * (b(b1, 7) - b(b1, 6))
        + 27 * (b(b1, 5) - b(b1, 4))
        + 81 * (b(b2, 5) - b(b2, 4));
    (x, y)
}

/// Reads a DST file.
pub fn read_dst(bytes: &[u8], file: &str) -> Result<StitchFile, StitchFileError> {
    let err = |m: &str| StitchFileError { file: file.into(), message: m.into() };
    if bytes.len() < 512 {
        return Err(err("shorter than the 512-byte DST header"));
    }
    let head = &bytes[..512];
    let mut header = Vec::new();
    for field in head.split(|&c| c == b'\r') {
        let t = String::from_utf8_lossy(field);
        if let Some((k, v)) = t.split_once(':') {
            let k = k.trim_matches(|c: char| c == '\u{1a}' || c.is_whitespace());
            if k.len() == 2 && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '+' || c == '-') {
                header.push((k.to_string(), v.trim_end().to_string()));
            }
        }
    }
    if !header.iter().any(|(k, _)| k == "LA") {
        return Err(err("no `LA:` field in the header: not a DST file"));
    }
    let body = &bytes[512..];
    let mut records = Vec::new();
    let (mut x, mut y) = (0i32, 0i32);
    let mut has_end = false;
    let mut used = 0;
    for r in body.chunks(3) {
        if r.len() < 3 {
            break;
        }
        used += 3;
        if r[2] & 0xF3 == 0xF3 {
            records.push(Decoded { cmd: DecodedCmd::End, x, y });
            has_end = true;
            break;
        }
        let (dx, dy) = unternary(r[0], r[1], r[2]);
        x = x.saturating_add(dx);
        y = y.saturating_add(dy);
        let cmd = if r[2] & 0xC3 == 0xC3 {
            DecodedCmd::ColourChange
        } else if r[2] & 0x80 != 0 {
            DecodedCmd::Jump
        } else {
            DecodedCmd::Stitch
        };
        records.push(Decoded { cmd, x, y });
    }
    Ok(StitchFile { format: "dst", header, records, trailing_bytes: body.len() - used, has_end })
}

/// Reads an EXP file.
pub fn read_exp(bytes: &[u8], file: &str) -> Result<StitchFile, StitchFileError> {
    let mut records = Vec::new();
    let (mut x, mut y) = (0i32, 0i32);
    let mut i = 0;
    while i + 1 < bytes.len() {
        if bytes[i] == 0x80 {
            if i + 3 >= bytes.len() {
                return Err(StitchFileError { file: file.into(), message: format!("truncated escape at byte {i}") });
            }
            let code = bytes[i + 1];
            let (a, b) = (bytes.get(i + 2).copied().unwrap_or(0), bytes.get(i + 3).copied().unwrap_or(0));
            match code {
                0x04 => {
                    x = x.saturating_add(a as i8 as i32);
                    y = y.saturating_add(b as i8 as i32);
                    records.push(Decoded { cmd: DecodedCmd::Jump, x, y });
                }
                0x80 => records.push(Decoded { cmd: DecodedCmd::Trim, x, y }),
                0x01 => records.push(Decoded { cmd: DecodedCmd::ColourChange, x, y }),
                0x02 => {}
                other => {
                    return Err(StitchFileError {
                        file: file.into(),
                        message: format!("unknown escape 0x80 0x{other:02x} at byte {i}"),
                    });
                }
            }
            i += 4;
        } else {
            x = x.saturating_add(bytes[i] as i8 as i32);
            y = y.saturating_add(bytes[i + 1] as i8 as i32);
            records.push(Decoded { cmd: DecodedCmd::Stitch, x, y });
            i += 2;
        }
    }
    Ok(StitchFile {
        format: "exp",
        header: Vec::new(),
        records,
        trailing_bytes: bytes.len() - i.min(bytes.len()),
        has_end: false,
    })
}

/// Statistics of a stitch file (what `fspa inspect` prints).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StitchStats {
    pub format: &'static str,
    pub records: usize,
    pub stitches: usize,
    pub jumps: usize,
    pub trims: usize,
    /// Runs of at least `trim_after` consecutive jump records (machines trim on these in DST).
    pub jump_runs_that_trim: usize,
    pub colour_changes: usize,
    pub has_end: bool,
    /// Extents relative to the start, 0.1 mm: [min x, max x, min y, max y].
    pub bounds: [i32; 4],
    pub end_point: [i32; 2],
    pub longest_stitch_mm: f64,
    pub sewn_length_mm: f64,
    pub largest_record_move: i32,
    pub header: Vec<(String, String)>,
    /// Disagreements between the DST header and the records.
    pub header_mismatches: Vec<String>,
}

/// Computes the statistics of a decoded file.
pub fn stats(f: &StitchFile, trim_after: usize) -> StitchStats {
    let (mut bx0, mut bx1, mut by0, mut by1) = (0, 0, 0, 0);
    let (mut px, mut py) = (0, 0);
    let mut longest: f64 = 0.0;
    let mut sewn = 0.0;
    let mut largest = 0;
    let mut run = 0;
    let mut runs = 0;
    let mut last_needle: Option<(i32, i32)> = None;
    for r in &f.records {
        largest = largest.max((r.x - px).abs()).max((r.y - py).abs());
        match r.cmd {
            DecodedCmd::Jump => {
                run += 1;
                if run == trim_after {
                    runs += 1;
                }
            }
            _ => run = 0,
        }
        if matches!(r.cmd, DecodedCmd::Stitch | DecodedCmd::Jump) {
            bx0 = bx0.min(r.x);
            bx1 = bx1.max(r.x);
            by0 = by0.min(r.y);
            by1 = by1.max(r.y);
        }
        if r.cmd == DecodedCmd::Stitch {
            if let Some((lx, ly)) = last_needle {
                let l = (((r.x - lx).pow(2) + (r.y - ly).pow(2)) as f64).sqrt() / 10.0;
                longest = longest.max(l);
                sewn += l;
            }
            last_needle = Some((r.x, r.y));
        } else if matches!(r.cmd, DecodedCmd::Jump | DecodedCmd::Trim | DecodedCmd::ColourChange) {
            last_needle = if r.cmd == DecodedCmd::Jump { None } else { last_needle };
        }
        px = r.x;
        py = r.y;
    }
    let count = |c: DecodedCmd| f.records.iter().filter(|r| r.cmd == c).count();
    // needle-point extents: a DST header's extents cover these and at most every record
    let (mut nx0, mut nx1, mut ny0, mut ny1) = (0, 0, 0, 0);
    for r in f.records.iter().filter(|r| r.cmd == DecodedCmd::Stitch) {
        nx0 = nx0.min(r.x);
        nx1 = nx1.max(r.x);
        ny0 = ny0.min(r.y);
        ny1 = ny1.max(r.y);
    }
    let mut mismatches = Vec::new();
    if f.format == "dst" {
        let get = |k: &str| f.header.iter().find(|(n, _)| n == k).map(|(_, v)| v.replace(' ', ""));
        let num = |k: &str| get(k).and_then(|v| v.parse::<i64>().ok());
        // (field, lowest accepted, highest accepted)
        let checks: [(&str, i64, i64); 7] = [
            ("ST", f.records.len() as i64, f.records.len() as i64),
            ("CO", count(DecodedCmd::ColourChange) as i64, count(DecodedCmd::ColourChange) as i64),
            ("+X", nx1 as i64, bx1 as i64),
            ("-X", nx0.abs() as i64, bx0.abs() as i64),
            ("+Y", ny1 as i64, by1 as i64),
            ("-Y", ny0.abs() as i64, by0.abs() as i64),
            ("AX", px as i64, px as i64),
        ];
        for (k, lo, hi) in checks {
            match num(k) {
                Some(v) if (lo..=hi).contains(&v) => {}
                Some(v) if lo == hi => mismatches.push(format!("{k} says {v}, the records give {lo}")),
                Some(v) => mismatches.push(format!("{k} says {v}, the records give {lo} to {hi}")),
                None => mismatches.push(format!("{k} is missing or not a number")),
            }
        }
        if num("AY") != Some(py as i64) {
            mismatches.push(format!("AY says {:?}, the records give {py}", num("AY")));
        }
    }
    StitchStats {
        format: f.format,
        records: f.records.len(),
        stitches: count(DecodedCmd::Stitch),
        jumps: count(DecodedCmd::Jump),
        trims: count(DecodedCmd::Trim),
        jump_runs_that_trim: runs,
        colour_changes: count(DecodedCmd::ColourChange),
        has_end: f.has_end,
        bounds: [bx0, bx1, by0, by1],
        end_point: [px, py],
        longest_stitch_mm: longest,
        sewn_length_mm: sewn,
        largest_record_move: largest,
        header: f.header.clone(),
        header_mismatches: mismatches,
    }
}

/// The planned commands as CSV (`command,x_mm,y_mm`, layout frame, y up), with the design
/// origin in a comment: what the DST and EXP files encode, before rounding to 0.1 mm.
pub struct CsvPlan;

impl StitchWriter for CsvPlan {
    fn extension(&self) -> &'static str {
        "csv"
    }

    fn write(&self, plan: &StitchPlan) -> Vec<u8> {
        let mut s = format!(
            "# fspa stitch plan of {}; design origin (machine start) at x_mm = {:.6}, y_mm = {:.6}\ncommand,x_mm,y_mm\n",
            plan.name, plan.origin.x, plan.origin.y
        );
        for c in &plan.commands {
            let name = match c.cmd {
                Command::Stitch => "stitch",
                Command::Jump => "jump",
                Command::Trim => "trim",
                Command::End => "end",
            };
            s += &format!("{name},{:.6},{:.6}\n", c.at.x, c.at.y);
        }
        s.into_bytes()
    }
}

/// The stitch preview as SVG (the `svg` crate: a preview, f32 precision is plenty): stitches as
/// lines, jumps dashed grey, trims as red crosses, the origin as a blue cross.
pub struct SvgPreview;

impl StitchWriter for SvgPreview {
    fn extension(&self) -> &'static str {
        "svg"
    }

    fn write(&self, plan: &StitchPlan) -> Vec<u8> {
        use svg::node::element::{Line, Path, Rectangle, Title, path::Data};
        let e = plan.extents();
        let pad = 5.0;
        let (w, h) = (e.width() + 2.0 * pad, e.height() + 2.0 * pad);
        let tx = |p: Point| ((p.x - e.x0 + pad) as f32, (e.y1 + pad - p.y) as f32);
        let mut doc = svg::Document::new()
            .set("width", format!("{w:.1}mm"))
            .set("height", format!("{h:.1}mm"))
            .set("viewBox", (0.0, 0.0, w as f32, h as f32))
            .add(Title::new(format!("{}: stitch preview", plan.name)))
            .add(Rectangle::new().set("width", w as f32).set("height", h as f32).set("fill", "#fdfbf7"));
        let mut data = Data::new();
        let mut pen_down = false;
        let mut prev: Option<Point> = None;
        let mut jumps = Vec::new();
        let mut trims = Vec::new();
        for c in &plan.commands {
            match c.cmd {
                Command::Stitch => {
                    if pen_down {
                        data = data.line_to(tx(c.at));
                    } else {
                        data = data.move_to(tx(c.at));
                        pen_down = true;
                    }
                }
                Command::Jump => {
                    if let Some(p) = prev {
                        jumps.push((p, c.at));
                    }
                    pen_down = false;
                }
                Command::Trim => {
                    trims.push(c.at);
                    pen_down = false;
                }
                Command::End => {}
            }
            prev = Some(c.at);
        }
        doc = doc.add(
            Path::new()
                .set("d", data)
                .set("fill", "none")
                .set("stroke", "#c9a227")
                .set("stroke-width", 0.25)
                .set("stroke-linejoin", "round"),
        );
        for (a, b) in jumps {
            let (p, q) = (tx(a), tx(b));
            doc = doc.add(
                Line::new()
                    .set("x1", p.0)
                    .set("y1", p.1)
                    .set("x2", q.0)
                    .set("y2", q.1)
                    .set("stroke", "#888")
                    .set("stroke-width", 0.2)
                    .set("stroke-dasharray", "1 0.7"),
            );
        }
        for t in trims {
            let (x, y) = tx(t);
            for (dx, dy) in [(1.0f32, 1.0f32), (1.0, -1.0)] {
                doc = doc.add(
                    Line::new()
                        .set("x1", x - dx)
                        .set("y1", y - dy)
                        .set("x2", x + dx)
                        .set("y2", y + dy)
                        .set("stroke", "#d00")
                        .set("stroke-width", 0.3),
                );
            }
        }
        let (ox, oy) = tx(plan.origin);
        doc = doc.add(
            Line::new()
                .set("x1", ox - 3.0)
                .set("y1", oy)
                .set("x2", ox + 3.0)
                .set("y2", oy)
                .set("stroke", "#06c")
                .set("stroke-width", 0.3),
        );
        doc = doc.add(
            Line::new()
                .set("x1", ox)
                .set("y1", oy - 3.0)
                .set("x2", ox)
                .set("y2", oy + 3.0)
                .set("stroke", "#06c")
                .set("stroke-width", 0.3),
        );
        doc.to_string().into_bytes()
    }
}

/// The stitch preview as PNG (tiny-skia), same content as [`SvgPreview`].
pub struct PngPreview;

impl StitchWriter for PngPreview {
    fn extension(&self) -> &'static str {
        "png"
    }

    fn write(&self, plan: &StitchPlan) -> Vec<u8> {
        use tiny_skia::{Paint, PathBuilder, Pixmap, Stroke, StrokeDash, Transform};
        let e = plan.extents();
        let pad = 5.0;
        let s = (6.0f64).min(2400.0 / (e.width() + 2.0 * pad).max(e.height() + 2.0 * pad));
        let (w, h) = (
            ((e.width() + 2.0 * pad) * s).ceil().max(1.0) as u32,
            ((e.height() + 2.0 * pad) * s).ceil().max(1.0) as u32,
        );
        let mut pm = Pixmap::new(w, h).expect("non-empty image");
        pm.fill(tiny_skia::Color::from_rgba8(253, 251, 247, 255));
        let tx = |p: Point| (((p.x - e.x0 + pad) * s) as f32, ((e.y1 + pad - p.y) * s) as f32);
        let mut paint = Paint::default();
        paint.anti_alias = true;
        let mut stitches = PathBuilder::new();
        let mut jumps = PathBuilder::new();
        let mut trims = PathBuilder::new();
        let mut pen_down = false;
        let mut prev: Option<Point> = None;
        for c in &plan.commands {
            let (x, y) = tx(c.at);
            match c.cmd {
                Command::Stitch => {
                    if pen_down {
                        stitches.line_to(x, y);
                    } else {
                        stitches.move_to(x, y);
                        pen_down = true;
                    }
                }
                Command::Jump => {
                    if let Some(p) = prev {
                        let (a, b) = tx(p);
                        jumps.move_to(a, b);
                        jumps.line_to(x, y);
                    }
                    pen_down = false;
                }
                Command::Trim => {
                    let r = (1.2 * s) as f32;
                    trims.move_to(x - r, y - r);
                    trims.line_to(x + r, y + r);
                    trims.move_to(x - r, y + r);
                    trims.line_to(x + r, y - r);
                    pen_down = false;
                }
                Command::End => {}
            }
            prev = Some(c.at);
        }
        let width = (0.25 * s) as f32;
        if let Some(p) = stitches.finish() {
            paint.set_color_rgba8(201, 162, 39, 255);
            pm.stroke_path(&p, &paint, &Stroke { width, ..Stroke::default() }, Transform::identity(), None);
        }
        if let Some(p) = jumps.finish() {
            paint.set_color_rgba8(136, 136, 136, 255);
            let dash = StrokeDash::new(vec![(1.0 * s) as f32, (0.7 * s) as f32], 0.0);
            pm.stroke_path(
                &p,
                &paint,
                &Stroke { width: width.max(1.0), dash, ..Stroke::default() },
                Transform::identity(),
                None,
            );
        }
        if let Some(p) = trims.finish() {
            paint.set_color_rgba8(220, 0, 0, 255);
            pm.stroke_path(
                &p,
                &paint,
                &Stroke { width: (0.3 * s) as f32, ..Stroke::default() },
                Transform::identity(),
                None,
            );
        }
        pm.encode_png().expect("encoding an in-memory pixmap cannot fail")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stitch::StitchCmd;

    /// The known-good test vector: a 10 mm square, a trim, a 20 mm jump, two stitches.
    fn vector_plan() -> StitchPlan {
        let c = |x: f64, y: f64, cmd| StitchCmd { at: Point::new(x, y), cmd };
        StitchPlan {
            name: "TEST".into(),
            commands: vec![
                c(0.0, 0.0, Command::Stitch),
                c(10.0, 0.0, Command::Stitch),
                c(10.0, 10.0, Command::Stitch),
                c(0.0, 10.0, Command::Stitch),
                c(0.0, 0.0, Command::Stitch),
                c(0.0, 0.0, Command::Trim),
                c(20.0, 0.0, Command::Jump),
                c(20.0, 0.0, Command::Stitch),
                c(20.0, 5.0, Command::Stitch),
                c(20.0, 5.0, Command::End),
            ],
            origin: Point::ORIGIN,
            regions: vec![],
            warnings: vec![],
        }
    }

    fn hex(b: &[u8]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    #[test]
    fn dst_matches_the_known_good_vector_byte_for_byte() {
        let b = DstWriter { trim_after_jumps: 3 }.write(&vector_plan());
        assert_eq!(b.len(), 512 + 13 * 3);
        let head = String::from_utf8_lossy(&b[..125]).replace('\r', " ");
        assert_eq!(
            head,
            "LA:TEST             ST:     13 CO:  0 +X:  200 -X:    0 +Y:  100 -Y:    0 AX:+  200 AY:+   50 MX:+    0 MY:+    0 PD:****** \u{1a}"
        );
        assert!(b[125..512].iter().all(|&c| c == b' '));
        let recs: Vec<String> = b[512..].chunks(3).map(hex).collect();
        assert_eq!(
            recs.join(" "),
            "000003 090407 902023 06080b 601013 428183 424283 428183 090487 090487 000003 405023 0000f3"
        );
    }

    #[test]
    fn exp_of_the_vector_design() {
        let b = ExpWriter.write(&vector_plan());
        // as pyembroidery 1.5.1 writes this design (no stop record: the design has none)
        assert_eq!(
            hex(&b),
            "000064000064".to_string() + "9c00009c" + "80800700" + "80046400" + "80046400" + "0000" + "0032"
        );
    }

    #[test]
    fn ternary_roundtrip_and_splitting() {
        for dx in -121..=121 {
            for dy in [-121, -40, 0, 1, 121] {
                let r = dst_record(dx, dy, false);
                assert_eq!(unternary(r[0], r[1], r[2]), (dx, dy));
                assert_eq!(r[2] & 0x80, 0, "no jump bit on a stitch");
                assert_ne!(r[2] & 0xC3, 0xC3, "a stitch never looks like a colour change");
            }
        }
        let parts = split(250, -7, 121);
        assert_eq!(parts.len(), 3);
        assert_eq!(parts.iter().map(|p| p.0).sum::<i32>(), 250);
        assert_eq!(parts.iter().map(|p| p.1).sum::<i32>(), -7);
        assert!(parts.iter().all(|p| p.0.abs() <= 121));
        assert_eq!(trim_run(3), vec![(2, 2), (-4, -4), (2, 2)]);
        for n in 2..9 {
            let t = trim_run(n);
            assert_eq!(t.len(), n as usize);
            assert_eq!(t.iter().map(|p| p.0).sum::<i32>(), 0);
        }
    }

    #[test]
    fn readers_roundtrip_the_writers() {
        let p = vector_plan();
        let d = read_dst(&DstWriter { trim_after_jumps: 3 }.write(&p), "t.dst").unwrap();
        let st = stats(&d, 3);
        assert!(st.header_mismatches.is_empty(), "{:?}", st.header_mismatches);
        assert_eq!((st.stitches, st.jumps, st.jump_runs_that_trim), (7, 5, 1));
        let e = read_exp(&ExpWriter.write(&p), "t.exp").unwrap();
        let needles = |f: &StitchFile| {
            f.records.iter().filter(|r| r.cmd == DecodedCmd::Stitch).map(|r| (r.x, r.y)).collect::<Vec<_>>()
        };
        assert_eq!(needles(&d), needles(&e));
    }
}
