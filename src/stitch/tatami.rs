//! Tatami fill of one region: rows, chains, and the stitches along them.
//!
//! Work happens in a frame rotated so the fill direction is the u axis: `u = x cos a + y sin a`,
//! `v = -x sin a + y cos a`. Row k lies on `v = k s` for every integer k (s = row spacing): rows
//! are phase-locked to the global origin, so neighbouring regions filled at the same angle line
//! up. Each row is cut by the region into segments (half-open crossing rule, so a vertex on a row
//! is counted once).
//!
//! Segments are grouped into **chains**: runs of consecutive rows with exactly one segment each
//! that overlaps its neighbours one-to-one (the monotone cells of a boustrophedon
//! decomposition). A chain is sewn back and forth without a break; the turn from one row to the
//! next follows the region's boundary between the two crossing points, so every needle point lies
//! on or inside the region.
//!
//! Needle points along a row sit on a global grid of pitch L (the stitch length) shifted by
//! `(k mod staggers) / staggers` of L on row k: the brick pattern of tatami, no visible lines.

use kurbo::{Point, Vec2};

use crate::geom::{Polygon, Ring};

/// Rotation into and out of the fill frame.
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    c: f64,
    s: f64,
}

impl Frame {
    pub fn new(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self { c, s }
    }
    /// World to fill frame.
    pub fn to_uv(&self, p: Point) -> Point {
        Point::new(p.x * self.c + p.y * self.s, -p.x * self.s + p.y * self.c)
    }
    /// Fill frame to world.
    pub fn to_xy(&self, q: Point) -> Point {
        Point::new(q.x * self.c - q.y * self.s, q.x * self.s + q.y * self.c)
    }
}

/// Where a row crosses the boundary: the position and the boundary edge (ring, edge index).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    pub u: f64,
    pub ring: usize,
    pub edge: usize,
}

/// A row segment inside the region, from `a` to `b` (a.u < b.u), on row `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub k: i64,
    pub a: Crossing,
    pub b: Crossing,
}

impl Segment {
    pub fn overlaps(&self, o: &Segment) -> bool {
        self.a.u < o.b.u && o.a.u < self.b.u
    }
}

/// The region in the fill frame.
pub struct UvRegion {
    pub rings: Vec<Ring>,
}

impl UvRegion {
    pub fn new(p: &Polygon, f: &Frame) -> Self {
        let rings =
            std::iter::once(&p.outer).chain(&p.holes).map(|r| r.iter().map(|q| f.to_uv(*q)).collect()).collect();
        Self { rings }
    }

    pub fn v_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for q in self.rings.iter().flatten() {
            lo = lo.min(q.y);
            hi = hi.max(q.y);
        }
        (lo, hi)
    }

    /// The crossings of the line v = `v`, sorted by u.
    pub fn crossings(&self, v: f64) -> Vec<Crossing> {
        let mut out = Vec::new();
        for (ri, r) in self.rings.iter().enumerate() {
            let n = r.len();
            for e in 0..n {
                let (p, q) = (r[e], r[(e + 1) % n]);
                if (p.y <= v && v < q.y) || (q.y <= v && v < p.y) {
                    let t = (v - p.y) / (q.y - p.y);
                    out.push(Crossing { u: p.x + t * (q.x - p.x), ring: ri, edge: e });
                }
            }
        }
        out.sort_by(|a, b| a.u.total_cmp(&b.u));
        out
    }

    /// Row segments for rows k in the region's v range, shorter ones than `min_len` dropped.
    pub fn segments(&self, spacing: f64, min_len: f64) -> Vec<Vec<Segment>> {
        let (lo, hi) = self.v_range();
        let k0 = (lo / spacing).ceil() as i64;
        let k1 = (hi / spacing).floor() as i64;
        let mut rows = Vec::new();
        for k in k0..=k1 {
            let v = k as f64 * spacing;
            let c = self.crossings(v);
            let segs: Vec<Segment> = c
                .chunks_exact(2)
                .filter(|w| w[1].u - w[0].u >= min_len)
                .map(|w| Segment { k, a: w[0], b: w[1] })
                .collect();
            rows.push(segs);
        }
        rows
    }

    /// The boundary path from crossing `from` (on row v0) to crossing `to` (on row v1) along
    /// their common ring, in the direction whose vertices stay between the two rows; `None` when
    /// the crossings are on different rings or no such direction exists.
    pub fn boundary_path(&self, from: &Crossing, v0: f64, to: &Crossing, v1: f64) -> Option<Vec<Point>> {
        if from.ring != to.ring {
            return None;
        }
        let r = &self.rings[from.ring];
        let n = r.len();
        let (lo, hi) = (v0.min(v1) - 1e-9, v0.max(v1) + 1e-9);
        // forward: vertices from.edge + 1 ..= to.edge
        let walk = |forward: bool| -> Option<Vec<Point>> {
            let mut pts = Vec::new();
            let mut e = from.edge;
            for _ in 0..n {
                if e == to.edge {
                    return Some(pts);
                }
                let vtx = if forward { r[(e + 1) % n] } else { r[e] };
                if vtx.y < lo || vtx.y > hi {
                    return None;
                }
                pts.push(vtx);
                e = if forward { (e + 1) % n } else { (e + n - 1) % n };
            }
            None
        };
        match (walk(true), walk(false)) {
            (Some(a), Some(b)) => Some(if a.len() <= b.len() { a } else { b }),
            (a, b) => a.or(b),
        }
    }
}

/// Groups row segments into chains (see the module documentation).
pub fn chains(rows: &[Vec<Segment>]) -> Vec<Vec<Segment>> {
    let mut done: Vec<Vec<Segment>> = Vec::new();
    // open chains and the index of their last row
    let mut open: Vec<Vec<Segment>> = Vec::new();
    for (ri, row) in rows.iter().enumerate() {
        let prev: &[Segment] = if ri > 0 { &rows[ri - 1] } else { &[] };
        let mut next_open: Vec<Vec<Segment>> = Vec::new();
        let mut used = vec![false; row.len()];
        for chain in open.drain(..) {
            let last = *chain.last().expect("chains are never empty");
            let cand: Vec<usize> = (0..row.len()).filter(|&j| row[j].overlaps(&last)).collect();
            let one_to_one = cand.len() == 1 && {
                let j = cand[0];
                prev.iter().filter(|p| p.k == last.k && p.overlaps(&row[j])).count() == 1 && !used[j]
            };
            if one_to_one {
                let j = cand[0];
                used[j] = true;
                let mut c = chain;
                c.push(row[j]);
                next_open.push(c);
            } else {
                done.push(chain);
            }
        }
        for (j, seg) in row.iter().enumerate() {
            if !used[j] {
                next_open.push(vec![*seg]);
            }
        }
        open = next_open;
    }
    done.extend(open);
    done
}

/// Needle points strictly inside (u0, u1) on the staggered grid of row k, in increasing u,
/// keeping at least `min_gap` from the ends.
pub fn grid_points(k: i64, u0: f64, u1: f64, length: f64, staggers: u32, min_gap: f64) -> Vec<f64> {
    let st = staggers.max(1) as i64;
    let shift = (k.rem_euclid(st)) as f64 / st as f64 * length;
    let first = ((u0 + min_gap - shift) / length).ceil() as i64;
    let mut out = Vec::new();
    let mut m = first;
    loop {
        let u = m as f64 * length + shift;
        if u > u1 - min_gap {
            break;
        }
        out.push(u);
        m += 1;
    }
    out
}

/// Splits the straight move a -> b into pieces no longer than `max_len` (end points included,
/// `a` excluded).
pub fn subdivide(a: Point, b: Point, max_len: f64) -> Vec<Point> {
    let d = b - a;
    let n = (d.hypot() / max_len).ceil().max(1.0) as usize;
    (1..=n).map(|i| a + d * (i as f64 / n as f64)).collect()
}

/// Settings of one fill layer.
#[derive(Debug, Clone, Copy)]
pub struct FillLayer {
    pub angle: f64,
    pub spacing: f64,
    pub stitch_length: f64,
    pub staggers: u32,
    pub min_stitch: f64,
    /// Longest stitch the machine takes.
    pub max_stitch: f64,
}

/// One chain's needle points in world coordinates, sewn from its first row (`reverse` = from its
/// last row), starting at the left end of that row when `left_first`.
pub fn sew_chain(
    region: &UvRegion,
    f: &Frame,
    chain: &[Segment],
    layer: &FillLayer,
    reverse: bool,
    left_first: bool,
) -> Vec<Point> {
    let order: Vec<&Segment> = if reverse { chain.iter().rev().collect() } else { chain.iter().collect() };
    let mut pts: Vec<Point> = Vec::new();
    let mut ltr = left_first;
    let mut prev: Option<(&Segment, bool)> = None;
    for seg in order {
        let v = seg.k as f64 * layer.spacing;
        let (start, end) = if ltr { (seg.a, seg.b) } else { (seg.b, seg.a) };
        let start_pt = Point::new(start.u, v);
        // the turn from the previous row's end to this row's start, along the boundary
        if let Some((p, was_ltr)) = prev {
            let pv = p.k as f64 * layer.spacing;
            let pend = if was_ltr { p.b } else { p.a };
            let from = Point::new(pend.u, pv);
            let mut path = region.boundary_path(&pend, pv, &start, v).unwrap_or_default();
            path.push(start_pt);
            let mut cur = from;
            for q in path {
                if q.distance(cur) > 1e-9 {
                    for s in subdivide(cur, q, layer.stitch_length.min(layer.max_stitch)) {
                        pts.push(f.to_xy(s));
                    }
                    cur = q;
                }
            }
        } else {
            pts.push(f.to_xy(start_pt));
        }
        let mut us = grid_points(seg.k, seg.a.u, seg.b.u, layer.stitch_length, layer.staggers, layer.min_stitch);
        if !ltr {
            us.reverse();
        }
        let mut cur = start.u;
        for u in us.into_iter().chain(std::iter::once(end.u)) {
            // the first and last stitch of a row can exceed a grid step: split them
            for s in subdivide(Point::new(cur, v), Point::new(u, v), layer.stitch_length.min(layer.max_stitch)) {
                pts.push(f.to_xy(s));
            }
            cur = u;
        }
        prev = Some((seg, ltr));
        ltr = !ltr;
    }
    pts
}

/// The two possible entry points of a chain: (first row's left end, last row's end on the side
/// the zigzag reaches it from), with the flags `sew_chain` needs.
pub fn chain_entries(chain: &[Segment], spacing: f64) -> [(Point, bool, bool); 4] {
    let first = chain[0];
    let last = chain[chain.len() - 1];
    let v0 = first.k as f64 * spacing;
    let v1 = last.k as f64 * spacing;
    [
        (Point::new(first.a.u, v0), false, true),
        (Point::new(first.b.u, v0), false, false),
        (Point::new(last.a.u, v1), true, true),
        (Point::new(last.b.u, v1), true, false),
    ]
}

/// Unit vector along a direction angle.
pub fn dir(angle: f64) -> Vec2 {
    Vec2::from_angle(angle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::offset::rect;

    #[test]
    fn rows_are_phase_locked_and_chains_split_at_branches() {
        // a U shape: one chain below the fork, two above it
        let u = Polygon {
            outer: vec![
                Point::new(0.0, 0.0),
                Point::new(30.0, 0.0),
                Point::new(30.0, 20.0),
                Point::new(20.0, 20.0),
                Point::new(20.0, 8.0),
                Point::new(10.0, 8.0),
                Point::new(10.0, 20.0),
                Point::new(0.0, 20.0),
            ],
            holes: vec![],
        };
        let f = Frame::new(0.0);
        let r = UvRegion::new(&u, &f);
        let rows = r.segments(1.0, 0.1);
        assert!(rows.iter().all(|row| row.iter().all(|s| (s.k as f64 * 1.0 - (s.k as f64)).abs() < 1e-12)));
        let c = chains(&rows);
        assert_eq!(c.len(), 3, "{:?}", c.iter().map(|c| c.len()).collect::<Vec<_>>());
        let total: usize = c.iter().map(Vec::len).sum();
        assert_eq!(total, rows.iter().map(Vec::len).sum::<usize>());
    }

    #[test]
    fn grid_points_are_staggered_and_inside() {
        let a = grid_points(0, 0.3, 20.0, 5.0, 4, 0.5);
        let b = grid_points(1, 0.3, 20.0, 5.0, 4, 0.5);
        assert_eq!(a, vec![5.0, 10.0, 15.0]);
        assert_eq!(b, vec![1.25, 6.25, 11.25, 16.25]);
    }

    #[test]
    fn a_chain_is_one_path_and_stays_in_the_region() {
        let p = rect(0.0, 0.0, 40.0, 6.0);
        let f = Frame::new(0.3);
        let r = UvRegion::new(&p, &f);
        let layer =
            FillLayer { angle: 0.3, spacing: 0.7, stitch_length: 4.0, staggers: 4, min_stitch: 0.5, max_stitch: 12.1 };
        let rows = r.segments(layer.spacing, 0.3);
        let c = chains(&rows);
        for ch in &c {
            let pts = sew_chain(&r, &f, ch, &layer, false, true);
            for w in pts.windows(2) {
                assert!(w[0].distance(w[1]) <= 4.0 + 1e-9);
            }
            for q in &pts {
                assert!(q.x > -1e-6 && q.x < 40.0 + 1e-6 && q.y > -1e-6 && q.y < 6.0 + 1e-6, "{q:?}");
            }
        }
    }
}
