//! Travel inside one region: a shortest path on a raster of the region (in the fill frame),
//! kept away from the edge and preferring cells under rows not sewn yet, so the travel stitches
//! end up hidden beneath the fill. Never a jump inside a region.
//!
//! The raster marks cells whose centre is inside the region, eroded by `inset` (cells closer to
//! the edge than that are avoided). A* over 8 neighbours; a step into a cell covered by a chain
//! still to be sewn costs its length, any other step 2.5 times its length (the heuristic, the
//! straight distance, stays admissible). The cell path is then pulled straight wherever a segment
//! stays on inside cells, and returned in world coordinates.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use kurbo::Point;

use super::tatami::{Frame, Segment, UvRegion};

/// Cost factor of travel outside rows still to be sewn.
const EXPOSED_COST: f64 = 2.5;

/// A raster of one region for travel planning.
pub struct TravelMap {
    frame: Frame,
    u0: f64,
    v0: f64,
    cell: f64,
    nu: usize,
    nv: usize,
    inside: Vec<bool>,
    /// Chain covering each cell (+1), 0 for none.
    owner: Vec<u32>,
}

#[derive(PartialEq)]
struct Node(f64, usize);

impl Eq for Node {}

impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Node {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

impl TravelMap {
    /// Rasterises `region` (already in the fill frame) at `cell` mm, eroded by `inset` mm.
    pub fn new(region: &UvRegion, frame: Frame, cell: f64, inset: f64) -> Self {
        let (mut ulo, mut uhi) = (f64::INFINITY, f64::NEG_INFINITY);
        for q in region.rings.iter().flatten() {
            ulo = ulo.min(q.x);
            uhi = uhi.max(q.x);
        }
        let (vlo, vhi) = region.v_range();
        let nu = (((uhi - ulo) / cell).ceil() as usize + 1).max(1);
        let nv = (((vhi - vlo) / cell).ceil() as usize + 1).max(1);
        let mut inside = vec![false; nu * nv];
        for j in 0..nv {
            let v = vlo + (j as f64 + 0.5) * cell;
            let c = region.crossings(v);
            for w in c.chunks_exact(2) {
                let i0 = (((w[0].u - ulo) / cell) - 0.5).ceil().max(0.0) as usize;
                let i1 = (((w[1].u - ulo) / cell) - 0.5).floor();
                if i1 < 0.0 {
                    continue;
                }
                for i in i0..=(i1 as usize).min(nu - 1) {
                    inside[j * nu + i] = true;
                }
            }
        }
        let erode = (inset / cell).round() as usize;
        for _ in 0..erode {
            let prev = inside.clone();
            for j in 0..nv {
                for i in 0..nu {
                    let k = j * nu + i;
                    if prev[k]
                        && (i == 0
                            || j == 0
                            || i + 1 == nu
                            || j + 1 == nv
                            || !prev[k - 1]
                            || !prev[k + 1]
                            || !prev[k - nu]
                            || !prev[k + nu])
                    {
                        inside[k] = false;
                    }
                }
            }
        }
        Self { frame, u0: ulo, v0: vlo, cell, nu, nv, inside, owner: vec![0; nu * nv] }
    }

    /// True when some cell is inside.
    pub fn has_inside(&self) -> bool {
        self.inside.contains(&true)
    }

    /// Records that chain `id` covers the band of each of its rows (half a spacing either side).
    pub fn mark_chain(&mut self, chain: &[Segment], spacing: f64, id: usize) {
        for s in chain {
            let v = s.k as f64 * spacing;
            let j0 = ((v - 0.5 * spacing - self.v0) / self.cell).floor().max(0.0) as usize;
            let j1 = (((v + 0.5 * spacing - self.v0) / self.cell).ceil().max(0.0) as usize).min(self.nv - 1);
            let i0 = ((s.a.u - self.u0) / self.cell).floor().max(0.0) as usize;
            let i1 = (((s.b.u - self.u0) / self.cell).ceil().max(0.0) as usize).min(self.nu - 1);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    self.owner[j * self.nu + i] = id as u32 + 1;
                }
            }
        }
    }

    fn cell_of(&self, q: Point) -> (i64, i64) {
        (((q.x - self.u0) / self.cell).floor() as i64, ((q.y - self.v0) / self.cell).floor() as i64)
    }

    fn centre(&self, k: usize) -> Point {
        Point::new(
            self.u0 + ((k % self.nu) as f64 + 0.5) * self.cell,
            self.v0 + ((k / self.nu) as f64 + 0.5) * self.cell,
        )
    }

    /// The inside cell nearest to `q` (fill frame).
    fn snap(&self, q: Point) -> Option<usize> {
        let (ci, cj) = self.cell_of(q);
        let rmax = self.nu.max(self.nv) as i64;
        for r in 0..=rmax {
            let mut best: Option<(f64, usize)> = None;
            for j in (cj - r)..=(cj + r) {
                for i in (ci - r)..=(ci + r) {
                    if (i - ci).abs() != r && (j - cj).abs() != r {
                        continue;
                    }
                    if i < 0 || j < 0 || i >= self.nu as i64 || j >= self.nv as i64 {
                        continue;
                    }
                    let k = j as usize * self.nu + i as usize;
                    if self.inside[k] {
                        let d = self.centre(k).distance(q);
                        if best.is_none_or(|b| d < b.0) {
                            best = Some((d, k));
                        }
                    }
                }
            }
            if let Some(b) = best {
                return Some(b.1);
            }
        }
        None
    }

    fn clear(&self, a: Point, b: Point) -> bool {
        let n = ((a.distance(b) / (0.5 * self.cell)).ceil() as usize).max(1);
        (0..=n).all(|s| {
            let q = a + (b - a) * (s as f64 / n as f64);
            let (i, j) = self.cell_of(q);
            i >= 0
                && j >= 0
                && (i as usize) < self.nu
                && (j as usize) < self.nv
                && self.inside[j as usize * self.nu + i as usize]
        })
    }

    /// Travel path from `from` to `to` (world coordinates), the points in between (both ends
    /// excluded). `sewn[c]` says chain c is sewn. `None` when the raster does not connect them.
    pub fn path(&self, from: Point, to: Point, sewn: &[bool]) -> Option<Vec<Point>> {
        let (a, b) = (self.frame.to_uv(from), self.frame.to_uv(to));
        if self.clear(a, b) {
            return Some(Vec::new());
        }
        let (s, g) = (self.snap(a)?, self.snap(b)?);
        let n = self.nu * self.nv;
        let mut dist = vec![f64::INFINITY; n];
        let mut came = vec![usize::MAX; n];
        let mut heap = BinaryHeap::new();
        let gc = self.centre(g);
        dist[s] = 0.0;
        heap.push(Node(self.centre(s).distance(gc), s));
        while let Some(Node(_, k)) = heap.pop() {
            if k == g {
                break;
            }
            let (i, j) = ((k % self.nu) as i64, (k / self.nu) as i64);
            for (di, dj) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)] {
                let (a2, b2) = (i + di, j + dj);
                if a2 < 0 || b2 < 0 || a2 >= self.nu as i64 || b2 >= self.nv as i64 {
                    continue;
                }
                let q = b2 as usize * self.nu + a2 as usize;
                if !self.inside[q] {
                    continue;
                }
                let len = if di != 0 && dj != 0 { std::f64::consts::SQRT_2 } else { 1.0 } * self.cell;
                let o = self.owner[q];
                let factor =
                    if o > 0 && !sewn.get(o as usize - 1).copied().unwrap_or(true) { 1.0 } else { EXPOSED_COST };
                let nd = dist[k] + len * factor;
                if nd < dist[q] {
                    dist[q] = nd;
                    came[q] = k;
                    heap.push(Node(nd + self.centre(q).distance(gc), q));
                }
            }
        }
        if !dist[g].is_finite() {
            return None;
        }
        let mut cells = vec![g];
        while *cells.last().expect("non-empty") != s {
            let c = came[*cells.last().expect("non-empty")];
            if c == usize::MAX {
                return None;
            }
            cells.push(c);
        }
        cells.reverse();
        let mut pts: Vec<Point> =
            std::iter::once(a).chain(cells.iter().map(|&k| self.centre(k))).chain(std::iter::once(b)).collect();
        // string pulling: keep only the points needed to stay on inside cells
        let mut out = Vec::new();
        let mut i = 0;
        while i + 1 < pts.len() {
            let mut j = pts.len() - 1;
            while j > i + 1 && !self.clear(pts[i], pts[j]) {
                j -= 1;
            }
            if j < pts.len() - 1 {
                out.push(pts[j]);
            }
            i = j;
        }
        pts.clear();
        Some(out.into_iter().map(|q| self.frame.to_xy(q)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Polygon;

    #[test]
    fn travel_goes_around_a_notch_and_stays_inside() {
        // a C shape: from one arm to the other the path must go round the back
        let c = Polygon {
            outer: vec![
                Point::new(0.0, 0.0),
                Point::new(20.0, 0.0),
                Point::new(20.0, 5.0),
                Point::new(5.0, 5.0),
                Point::new(5.0, 15.0),
                Point::new(20.0, 15.0),
                Point::new(20.0, 20.0),
                Point::new(0.0, 20.0),
            ],
            holes: vec![],
        };
        let f = Frame::new(0.0);
        let r = UvRegion::new(&c, &f);
        let m = TravelMap::new(&r, f, 0.25, 0.5);
        let p = m.path(Point::new(18.0, 2.5), Point::new(18.0, 17.5), &[]).unwrap();
        assert!(!p.is_empty());
        for q in &p {
            assert!(c.contains(*q), "{q:?} outside");
            assert!(q.x < 5.0 || q.y < 5.0 || q.y > 15.0);
        }
        // the straight case needs no intermediate points
        assert!(m.path(Point::new(2.0, 2.0), Point::new(2.0, 18.0), &[]).unwrap().is_empty());
    }
}
