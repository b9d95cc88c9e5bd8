//! Stitch planning for the embroidery target: every stiff region of both faces filled with a
//! tatami fill, joined into one sequence of machine commands.
//!
//! * **Inside a region** ([`plan_region`]): optional underlay (rows at the fill angle + 90
//!   degrees, wider spacing, on the region inset), then the top layer (rows at the fill angle on
//!   the region grown by the pull compensation). Each layer is split into chains
//!   ([`tatami::chains`]); chains are sewn nearest first, and the travel between them runs inside
//!   the region, under rows still to be sewn ([`travel::TravelMap`]). Jumps are allowed between
//!   regions, never inside one. A region too thin for a single row falls back to a running stitch
//!   around its outline (reported).
//! * **Between regions** ([`plan_design`]): regions in nearest-neighbour order; a short move is a
//!   jump, a long one is tie-off, trim, jump, tie-in. The DST convention makes several
//!   consecutive jump records trim on most machines, so "short" is at most `trim_after_jumps - 1`
//!   records and at most `trim_distance_mm`.
//!
//! Everything here is in mm in the layout frame (y up); only the file writers know 0.1 mm.

pub mod tatami;
pub mod travel;

use kurbo::{Point, Rect};
use serde::Serialize;

use crate::field::Face;
use crate::geom::{Polygon, Ring, perimeter};
use crate::offset;
use tatami::{FillLayer, Frame, UvRegion, chain_entries, chains, sew_chain, subdivide};
use travel::TravelMap;

/// A machine command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Command {
    /// Needle penetration at the point.
    Stitch,
    /// Move with the needle up to the point.
    Jump,
    /// Cut the thread (at the current position).
    Trim,
    /// End of the design.
    End,
}

/// One command at an absolute position (mm, layout frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StitchCmd {
    pub at: Point,
    pub cmd: Command,
}

/// How the fill angle of each region is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FillAngle {
    /// The same angle (radians, layout frame) for every region.
    Fixed(f64),
    /// The mean fibre direction of the orientation field over the region.
    FollowField,
}

/// Everything the planner needs, from the scene and the thread and machine profiles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FillSettings {
    pub row_spacing: f64,
    pub stitch_length: f64,
    pub staggers: u32,
    pub min_stitch: f64,
    pub max_stitch: f64,
    pub max_jump: f64,
    pub trim_after_jumps: u32,
    pub running_stitch: f64,
    pub underlay: bool,
    pub underlay_spacing: f64,
    pub underlay_inset: f64,
    pub pull_compensation: f64,
    pub tie_stitches: u32,
    pub tie_length: f64,
    pub trim_distance: f64,
    pub travel_inset: f64,
    pub chord: f64,
}

/// A region to fill, in the layout frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub id: String,
    pub face: Face,
    pub shape: Polygon,
    /// Fill angle, radians, layout frame.
    pub angle: f64,
}

/// What was done to one region.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionReport {
    pub id: String,
    pub face: Face,
    pub angle_deg: f64,
    pub area_mm2: f64,
    pub rows: usize,
    pub chains: usize,
    pub stitches: usize,
    pub travel_stitches: usize,
    pub underlay_stitches: usize,
    /// Why the region was outlined instead of filled, if it was.
    pub fallback: Option<String>,
}

/// The full plan: commands in order and what each region got.
#[derive(Debug, Clone, PartialEq)]
pub struct StitchPlan {
    pub name: String,
    pub commands: Vec<StitchCmd>,
    /// The design's origin (centre of its extents), where the machine starts, layout frame.
    pub origin: Point,
    pub regions: Vec<RegionReport>,
    pub warnings: Vec<String>,
}

impl StitchPlan {
    /// Bounding box of every needle point and jump destination.
    pub fn extents(&self) -> Rect {
        crate::geom::bounds(
            self.commands.iter().filter(|c| matches!(c.cmd, Command::Stitch | Command::Jump)).map(|c| &c.at),
        )
        .unwrap_or(Rect::ZERO)
    }

    pub fn count(&self, cmd: Command) -> usize {
        self.commands.iter().filter(|c| c.cmd == cmd).count()
    }
}

/// The needle points of one region, in order, and its report.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionFill {
    pub points: Vec<Point>,
    pub report: RegionReport,
}

fn push_run(points: &mut Vec<Point>, path: &[Point], to: Point, step: f64) {
    let mut cur = *points.last().expect("a run continues from a point");
    for &q in path.iter().chain(std::iter::once(&to)) {
        if q.distance(cur) > 1e-9 {
            points.extend(subdivide(cur, q, step));
            cur = q;
        }
    }
}

/// Fills one layer of a region into `points`, starting from the last point (or at the chain
/// entry nearest `hint` when `points` is empty). Returns (rows, chains, travel stitches).
fn fill_layer(
    shape: &Polygon,
    layer: &FillLayer,
    s: &FillSettings,
    hint: Point,
    points: &mut Vec<Point>,
) -> (usize, usize, usize) {
    let frame = Frame::new(layer.angle);
    let uv = UvRegion::new(shape, &frame);
    let (vlo, vhi) = uv.v_range();
    if vhi - vlo < layer.spacing {
        // narrower across the rows than one row spacing: no rows (the caller outlines it)
        return (0, 0, 0);
    }
    let rows = uv.segments(layer.spacing, layer.min_stitch.max(0.5 * layer.spacing));
    let nrows = rows.iter().map(Vec::len).sum();
    let cs = chains(&rows);
    if cs.is_empty() {
        return (0, 0, 0);
    }
    let cell = (0.5 * layer.spacing).clamp(0.1, 0.3);
    let mut map = TravelMap::new(&uv, frame, cell, s.travel_inset);
    if !map.has_inside() {
        map = TravelMap::new(&uv, frame, cell, 0.0);
    }
    let mut loose = TravelMap::new(&uv, frame, cell, 0.0);
    for (i, c) in cs.iter().enumerate() {
        map.mark_chain(c, layer.spacing, i);
        loose.mark_chain(c, layer.spacing, i);
    }
    let mut sewn = vec![false; cs.len()];
    let mut travel = 0;
    for _ in 0..cs.len() {
        let here = points.last().copied().unwrap_or(hint);
        // nearest unsewn chain entry
        let mut best: Option<(f64, usize, bool, bool, Point)> = None;
        for (i, c) in cs.iter().enumerate() {
            if sewn[i] {
                continue;
            }
            for (p, rev, left) in chain_entries(c, layer.spacing) {
                let w = frame.to_xy(p);
                let d = w.distance(here);
                if best.is_none_or(|b| d < b.0) {
                    best = Some((d, i, rev, left, w));
                }
            }
        }
        let Some((_, i, rev, left, start)) = best else { break };
        let pts = sew_chain(&uv, &frame, &cs[i], layer, rev, left);
        if points.is_empty() {
            points.extend(pts);
        } else {
            let before = points.len();
            let path = map.path(here, start, &sewn).or_else(|| loose.path(here, start, &sewn)).unwrap_or_default();
            push_run(points, &path, start, s.running_stitch);
            travel += points.len() - before;
            // the chain's first point is the travel's last
            points.extend(pts.into_iter().skip(1));
        }
        sewn[i] = true;
    }
    (nrows, cs.len(), travel)
}

/// Plans one region's stitches, entering near `hint`.
pub fn plan_region(r: &Region, s: &FillSettings, hint: Point) -> RegionFill {
    let mut points = Vec::new();
    let mut underlay_stitches = 0;
    let mut travel = 0;
    if s.underlay {
        let inner = offset::offset(std::slice::from_ref(&r.shape), -s.underlay_inset, s.chord);
        let layer = FillLayer {
            angle: r.angle + std::f64::consts::FRAC_PI_2,
            spacing: s.underlay_spacing,
            stitch_length: s.stitch_length,
            staggers: 1,
            min_stitch: s.min_stitch,
            max_stitch: s.max_stitch,
        };
        for part in &inner {
            let (_, _, t) = fill_layer(part, &layer, s, hint, &mut points);
            travel += t;
        }
        underlay_stitches = points.len();
    }
    let top = if s.pull_compensation > 0.0 {
        offset::offset(std::slice::from_ref(&r.shape), s.pull_compensation, s.chord)
    } else {
        vec![r.shape.clone()]
    };
    let layer = FillLayer {
        angle: r.angle,
        spacing: s.row_spacing,
        stitch_length: s.stitch_length,
        staggers: s.staggers,
        min_stitch: s.min_stitch,
        max_stitch: s.max_stitch,
    };
    let (mut rows, mut nchains) = (0, 0);
    let frame = Frame::new(r.angle);
    for part in &top {
        let before = points.len();
        let (nr, nc, t) = if points.is_empty() {
            fill_layer(part, &layer, s, hint, &mut points)
        } else {
            // travel from the underlay's end to the nearest top-layer chain, inside the region
            let here = *points.last().expect("non-empty");
            let mut tmp = Vec::new();
            let res = fill_layer(part, &layer, s, here, &mut tmp);
            if let Some(&start) = tmp.first() {
                let uv = UvRegion::new(part, &frame);
                let map = TravelMap::new(&uv, frame, 0.25, 0.0);
                let path = map.path(here, start, &[]).unwrap_or_default();
                push_run(&mut points, &path, start, s.running_stitch);
                points.extend(tmp.into_iter().skip(1));
            }
            res
        };
        rows += nr;
        nchains += nc;
        travel += t;
        let _ = before;
    }
    let mut fallback = None;
    if rows == 0 {
        // too thin for one row: a running stitch round the outline, inset by half a row
        let inset = offset::offset(std::slice::from_ref(&r.shape), -0.25 * s.row_spacing, s.chord);
        let ring: Ring = inset.first().map(|p| p.outer.clone()).unwrap_or_else(|| r.shape.outer.clone());
        let k = (0..ring.len()).min_by(|&a, &b| ring[a].distance(hint).total_cmp(&ring[b].distance(hint))).unwrap_or(0);
        let start = ring[k];
        points.push(start);
        let rotated: Vec<Point> = ring[k + 1..].iter().chain(&ring[..k]).copied().collect();
        push_run(&mut points, &rotated, start, s.running_stitch);
        fallback = Some(format!(
            "region {} is thinner than one row ({} mm): outlined with a running stitch ({:.0} mm of outline)",
            r.id,
            s.row_spacing,
            perimeter(&ring)
        ));
    }
    let report = RegionReport {
        id: r.id.clone(),
        face: r.face,
        angle_deg: crate::units::wrap_axial(r.angle).to_degrees(),
        area_mm2: r.shape.area(),
        rows,
        chains: nchains,
        stitches: points.len(),
        travel_stitches: travel,
        underlay_stitches,
        fallback,
    };
    RegionFill { points, report }
}

/// Tie stitches at `p`: small back-and-forth stitches towards `q` (the neighbouring stitch),
/// ending at `p`.
fn tie(p: Point, q: Option<Point>, n: u32, len: f64) -> Vec<Point> {
    let Some(q) = q.filter(|q| q.distance(p) > 1e-6) else { return Vec::new() };
    let d = (q - p).normalize() * len.min(p.distance(q));
    let mut out: Vec<Point> = (0..n).map(|i| if i % 2 == 0 { p + d } else { p }).collect();
    if n % 2 == 1 {
        out.push(p);
    }
    out
}

/// The last stitch and the last earlier stitch at a different position.
fn last_two(commands: &[StitchCmd]) -> Option<(Point, Option<Point>)> {
    let mut it = commands.iter().rev().filter(|c| c.cmd == Command::Stitch).map(|c| c.at);
    let last = it.next()?;
    Some((last, it.find(|q| q.distance(last) > 1e-6)))
}

/// Plans the whole design: regions in nearest-neighbour order, joined by jumps or trims.
pub fn plan_design(name: &str, regions: &[Region], s: &FillSettings) -> StitchPlan {
    let all = crate::geom::bounds(regions.iter().flat_map(|r| r.shape.outer.iter())).unwrap_or(Rect::ZERO);
    let origin = all.center();
    let mut commands = Vec::new();
    let mut reports = Vec::new();
    let mut warnings = Vec::new();
    let mut done = vec![false; regions.len()];
    let mut here = origin;
    let mut threaded = false;
    let short = s.trim_distance.min((s.trim_after_jumps.max(1) - 1) as f64 * s.max_jump);
    for _ in 0..regions.len() {
        let next = (0..regions.len()).filter(|&i| !done[i]).min_by(|&a, &b| {
            let da = regions[a].shape.outer.iter().map(|p| p.distance(here)).fold(f64::INFINITY, f64::min);
            let db = regions[b].shape.outer.iter().map(|p| p.distance(here)).fold(f64::INFINITY, f64::min);
            da.total_cmp(&db).then(a.cmp(&b))
        });
        let Some(i) = next else { break };
        done[i] = true;
        let fill = plan_region(&regions[i], s, here);
        if let Some(w) = &fill.report.fallback {
            warnings.push(w.clone());
        }
        if fill.points.is_empty() {
            warnings.push(format!("region {} received no stitches and was skipped", regions[i].id));
            reports.push(fill.report);
            continue;
        }
        let start = fill.points[0];
        let d = start.distance(here);
        if threaded && d > short {
            if let Some((p, q)) = last_two(&commands) {
                for t in tie(p, q, s.tie_stitches, s.tie_length) {
                    commands.push(StitchCmd { at: t, cmd: Command::Stitch });
                }
            }
            commands.push(StitchCmd { at: here, cmd: Command::Trim });
            threaded = false;
        }
        if d > 1e-9 {
            commands.push(StitchCmd { at: start, cmd: Command::Jump });
        }
        commands.push(StitchCmd { at: start, cmd: Command::Stitch });
        if !threaded {
            let q = fill.points.iter().skip(1).find(|q| q.distance(start) > 1e-6).copied();
            for t in tie(start, q, s.tie_stitches, s.tie_length) {
                commands.push(StitchCmd { at: t, cmd: Command::Stitch });
            }
        }
        for p in fill.points.iter().skip(1) {
            commands.push(StitchCmd { at: *p, cmd: Command::Stitch });
        }
        threaded = true;
        here = *fill.points.last().expect("non-empty");
        reports.push(fill.report);
    }
    if threaded {
        if let Some((p, q)) = last_two(&commands) {
            for t in tie(p, q, s.tie_stitches, s.tie_length) {
                commands.push(StitchCmd { at: t, cmd: Command::Stitch });
            }
        }
        commands.push(StitchCmd { at: here, cmd: Command::Trim });
    }
    commands.push(StitchCmd { at: here, cmd: Command::End });
    StitchPlan { name: name.into(), commands, origin, regions: reports, warnings }
}

/// The operator's worksheet for a plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Worksheet {
    pub design: String,
    pub stitches: usize,
    pub jumps: usize,
    pub trims: usize,
    pub colour_changes: usize,
    pub regions: usize,
    pub regions_outlined: usize,
    /// Design size, mm, and the machine's field.
    pub extents_mm: [f64; 2],
    pub field_mm: [f64; 2],
    /// Where the design's origin (the machine's start point) sits on the layout, mm.
    pub origin_mm: [f64; 2],
    pub longest_stitch_mm: f64,
    pub sewn_length_mm: f64,
    pub speed_spm: f64,
    pub run_time_min: f64,
    pub needle_thread_m: f64,
    pub bobbin_thread_m: f64,
}

/// Thread and time figures: lockstitch thread ~ 2 (L + T) per stitch (L stitch length, T fabric
/// thickness), 2/3 needle and 1/3 bobbin, a tail per trim, plus a waste share; run time at the
/// speed plus a fixed time per trim.
pub struct WorksheetSettings {
    pub speed_spm: f64,
    pub fabric_thickness_mm: f64,
    pub tail_mm: f64,
    pub waste: f64,
    pub trim_seconds: f64,
    pub field_mm: [f64; 2],
}

pub fn worksheet(plan: &StitchPlan, w: &WorksheetSettings) -> Worksheet {
    let mut sewn = 0.0;
    let mut longest: f64 = 0.0;
    let mut thread = 0.0;
    let mut prev: Option<Point> = None;
    for c in &plan.commands {
        match c.cmd {
            Command::Stitch => {
                if let Some(p) = prev {
                    let l = p.distance(c.at);
                    sewn += l;
                    longest = longest.max(l);
                    thread += 2.0 * (l + w.fabric_thickness_mm);
                }
                prev = Some(c.at);
            }
            Command::Jump => prev = Some(c.at),
            Command::Trim => prev = None,
            Command::End => {}
        }
    }
    let trims = plan.count(Command::Trim);
    let total = (thread + trims as f64 * w.tail_mm) * (1.0 + w.waste);
    let stitches = plan.count(Command::Stitch);
    let e = plan.extents();
    Worksheet {
        design: plan.name.clone(),
        stitches,
        jumps: plan.count(Command::Jump),
        trims,
        colour_changes: 0,
        regions: plan.regions.len(),
        regions_outlined: plan.regions.iter().filter(|r| r.fallback.is_some()).count(),
        extents_mm: [e.width(), e.height()],
        field_mm: w.field_mm,
        origin_mm: [plan.origin.x, plan.origin.y],
        longest_stitch_mm: longest,
        sewn_length_mm: sewn,
        speed_spm: w.speed_spm,
        run_time_min: stitches as f64 / w.speed_spm + trims as f64 * w.trim_seconds / 60.0,
        needle_thread_m: total * 2.0 / 3.0 / 1000.0,
        bobbin_thread_m: total / 3.0 / 1000.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::offset::rect;

    pub fn settings_fn() -> FillSettings {
        settings()
    }

    pub fn settings() -> FillSettings {
        FillSettings {
            row_spacing: 0.7,
            stitch_length: 5.0,
            staggers: 4,
            min_stitch: 0.5,
            max_stitch: 12.1,
            max_jump: 12.1,
            trim_after_jumps: 3,
            running_stitch: 2.5,
            underlay: false,
            underlay_spacing: 2.1,
            underlay_inset: 0.5,
            pull_compensation: 0.0,
            tie_stitches: 3,
            tie_length: 0.8,
            trim_distance: 10.0,
            travel_inset: 0.4,
            chord: 0.02,
        }
    }

    fn y_shape() -> Polygon {
        // a fork: a stem and two arms, so the fill needs travel between chains
        let stem = rect(10.0, 0.0, 16.0, 20.0);
        let left = rect(0.0, 20.0, 11.0, 40.0);
        let right = rect(15.0, 20.0, 26.0, 40.0);
        offset::normalize(&[stem, left, right]).remove(0)
    }

    #[test]
    fn a_region_is_one_path_inside_it_with_no_long_stitches() {
        let s = settings();
        for angle in [0.0f64, 0.4, 1.2, std::f64::consts::FRAC_PI_2] {
            let r = Region { id: "T1".into(), face: Face::Top, shape: y_shape(), angle };
            let f = plan_region(&r, &s, Point::ORIGIN);
            assert!(f.report.rows > 10 && f.report.fallback.is_none(), "{:?}", f.report);
            for w in f.points.windows(2) {
                assert!(w[0].distance(w[1]) <= s.stitch_length + 1e-9, "stitch of {}", w[0].distance(w[1]));
            }
            let grown = offset::offset(std::slice::from_ref(&r.shape), 0.05, 0.001);
            for p in &f.points {
                assert!(grown.iter().any(|g| g.contains(*p)), "needle point {p:?} outside the region at angle {angle}");
            }
        }
    }

    #[test]
    fn rows_cover_the_region() {
        let s = settings();
        let r = Region { id: "T1".into(), face: Face::Top, shape: y_shape(), angle: 0.3 };
        let f = plan_region(&r, &s, Point::ORIGIN);
        // every sample point of the region lies within half a row spacing (plus a little) of a
        // stitch segment
        let segs: Vec<(Point, Point)> = f.points.windows(2).map(|w| (w[0], w[1])).collect();
        let (mut n, mut covered) = (0, 0);
        let b = r.shape.bbox();
        let mut y = b.y0 + 0.05;
        while y < b.y1 {
            let mut x = b.x0 + 0.05;
            while x < b.x1 {
                let p = Point::new(x, y);
                if r.shape.contains(p) {
                    n += 1;
                    let d = segs
                        .iter()
                        .map(|(a, c)| {
                            let ac = *c - *a;
                            let t = ((p - *a).dot(ac) / ac.hypot2().max(1e-12)).clamp(0.0, 1.0);
                            p.distance(*a + ac * t)
                        })
                        .fold(f64::INFINITY, f64::min);
                    if d <= 0.5 * s.row_spacing + 0.05 {
                        covered += 1;
                    }
                }
                x += 0.3;
            }
            y += 0.3;
        }
        assert!(covered as f64 / n as f64 > 0.98, "coverage {}", covered as f64 / n as f64);
    }

    /// Share of the region's sample points within half a row spacing (+ 0.05 mm) of a stitch.
    fn coverage(shape: &Polygon, points: &[Point], spacing: f64) -> f64 {
        let b = shape.bbox();
        let cell = 1.0;
        let nx = (b.width() / cell) as usize + 1;
        let ny = (b.height() / cell) as usize + 1;
        let mut grid: Vec<Vec<usize>> = vec![Vec::new(); nx * ny];
        for (k, w) in points.windows(2).enumerate() {
            let r = Rect::from_points(w[0], w[1]).inflate(spacing, spacing);
            let (i0, i1) =
                (((r.x0 - b.x0) / cell).max(0.0) as usize, (((r.x1 - b.x0) / cell).max(0.0) as usize).min(nx - 1));
            let (j0, j1) =
                (((r.y0 - b.y0) / cell).max(0.0) as usize, (((r.y1 - b.y0) / cell).max(0.0) as usize).min(ny - 1));
            for j in j0..=j1 {
                for i in i0..=i1 {
                    grid[j * nx + i].push(k);
                }
            }
        }
        let (mut n, mut hit) = (0, 0);
        let mut y = b.y0 + 0.2;
        while y < b.y1 {
            let mut x = b.x0 + 0.2;
            while x < b.x1 {
                let p = Point::new(x, y);
                if shape.contains(p) {
                    n += 1;
                    let (i, j) =
                        ((((x - b.x0) / cell) as usize).min(nx - 1), (((y - b.y0) / cell) as usize).min(ny - 1));
                    let near = grid[j * nx + i].iter().any(|&k| {
                        let (a, c) = (points[k], points[k + 1]);
                        let ac = c - a;
                        let t = ((p - a).dot(ac) / ac.hypot2().max(1e-12)).clamp(0.0, 1.0);
                        p.distance(a + ac * t) <= 0.5 * spacing + 0.05
                    });
                    hit += near as usize;
                }
                x += 0.4;
            }
            y += 0.4;
        }
        hit as f64 / n.max(1) as f64
    }

    #[test]
    fn real_texture_regions_are_covered_and_every_needle_point_is_inside() {
        use crate::field::{FaceField, Tensor2};
        use crate::geom::RectMm;
        use crate::pattern::PatternSettings;
        use crate::pattern::{FaceJob, TextureSource, generate};
        use crate::progress::Silent;
        use crate::scene::CamSettings;
        let settings = PatternSettings::default();
        let src = TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(0.5, 0.8)));
        let zone = RectMm { x0: 5.0, y0: 5.0, x1: 125.0, y1: 65.0 };
        let job = FaceJob { face: Face::Top, source: &src, zone, valve: None, mask: None, settings: &settings };
        let p = generate(&job, "k", &Silent).unwrap().0;
        let fp = crate::cam::face_patches(&p, &crate::cam::zone_polygon(&zone, None), 1.5, &CamSettings::default());
        assert!(fp.patches.len() >= 5);
        let s = FillSettings { pull_compensation: 0.1, underlay: true, ..settings_fn() };
        for (k, shape) in fp.patches.iter().enumerate() {
            for angle in [0.5, 0.5 + std::f64::consts::FRAC_PI_2] {
                let r = Region { id: format!("T{k}"), face: Face::Top, shape: shape.clone(), angle };
                let f = plan_region(&r, &s, Point::ORIGIN);
                // needle points: inside the region grown by the pull compensation (+ 0.05 mm)
                let grown = offset::offset(std::slice::from_ref(shape), s.pull_compensation + 0.05, 0.001);
                for q in &f.points {
                    assert!(grown.iter().any(|g| g.contains(*q)), "region {k}: needle point {q:?} outside");
                }
                for w in f.points.windows(2) {
                    assert!(w[0].distance(w[1]) <= s.stitch_length + 1e-9);
                }
                let c = coverage(shape, &f.points, s.row_spacing);
                assert!(c > 0.97, "region {k} at {angle}: coverage {c}");
            }
        }
    }

    #[test]
    fn a_region_thinner_than_a_row_is_outlined() {
        let s = settings();
        let r = Region { id: "T9".into(), face: Face::Top, shape: rect(0.0, 0.0, 30.0, 0.4), angle: 0.0 };
        let f = plan_region(&r, &s, Point::ORIGIN);
        assert!(f.report.fallback.is_some());
        assert!(f.points.len() > 10);
    }

    #[test]
    fn design_joins_regions_with_jumps_or_trims_and_ties() {
        let s = settings();
        let regions = vec![
            Region { id: "T1".into(), face: Face::Top, shape: rect(0.0, 0.0, 10.0, 5.0), angle: 0.0 },
            Region { id: "T2".into(), face: Face::Top, shape: rect(14.0, 0.0, 24.0, 5.0), angle: 0.0 },
            Region { id: "T3".into(), face: Face::Top, shape: rect(80.0, 0.0, 90.0, 5.0), angle: 0.0 },
        ];
        let p = plan_design("t", &regions, &s);
        assert_eq!(p.commands.last().unwrap().cmd, Command::End);
        // a move longer than the short-jump limit is always preceded by a trim, a shorter one never
        let short = s.trim_distance.min(2.0 * s.max_jump);
        let mut here = p.origin;
        let mut trimmed = true;
        let mut trims_between = 0;
        for c in &p.commands {
            match c.cmd {
                Command::Trim => trimmed = true,
                Command::Jump => {
                    let d = c.at.distance(here);
                    if !trimmed {
                        assert!(d <= short + 1e-9, "untrimmed jump of {d} mm");
                    } else if here != p.origin {
                        assert!(d > short, "needless trim before a {d} mm jump");
                        trims_between += 1;
                    }
                }
                Command::Stitch => trimmed = false,
                Command::End => {}
            }
            here = c.at;
        }
        assert!(trims_between >= 1, "the far region needs a trim");
        assert_eq!(p.count(Command::Trim), trims_between + 1, "and one trim at the end");
        // no jump between needle points of one region: every jump lands on a region's start
        for (i, c) in p.commands.iter().enumerate() {
            if c.cmd == Command::Jump {
                assert_eq!(p.commands[i + 1].cmd, Command::Stitch);
                assert!(p.commands[i + 1].at.distance(c.at) < 1e-12);
            }
        }
        let ws = worksheet(
            &p,
            &WorksheetSettings {
                speed_spm: 400.0,
                fabric_thickness_mm: 0.2,
                tail_mm: 15.0,
                waste: 0.12,
                trim_seconds: 3.0,
                field_mm: [400.0, 300.0],
            },
        );
        assert!(ws.longest_stitch_mm <= 5.0 + 1e-9);
        assert!(ws.run_time_min > 0.0 && ws.needle_thread_m > 2.0 * ws.bobbin_thread_m - 1e-9);
    }
}
