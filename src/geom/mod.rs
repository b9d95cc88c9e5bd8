//! The geometric vocabulary of the CAM stages: rings, polygons with holes, and the measurements
//! and transforms the fabrication files need, in mm with y up.
//!
//! Invariants (established by [`crate::offset::normalize`] and kept by every transform here):
//! a [`Ring`] is closed implicitly (the first vertex is not repeated) and has no zero-length edge;
//! a [`Polygon`]'s outer ring is counter-clockwise (positive area) and its holes are clockwise, so
//! the material is always on the left of every edge. Mirroring reverses vertex order to keep this.

pub mod drawing;

use kurbo::{Point, Rect, Vec2};

/// A rectangle in mm: `[x0, x1] x [y0, y1]`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RectMm {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl RectMm {
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

/// A closed ring of vertices, first vertex not repeated.
pub type Ring = Vec<Point>;

/// A polygon with holes (outer counter-clockwise, holes clockwise).
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    pub outer: Ring,
    pub holes: Vec<Ring>,
}

/// The corners of a rectangle as a counter-clockwise ring.
pub fn rect_ring(r: Rect) -> Ring {
    vec![Point::new(r.x0, r.y0), Point::new(r.x1, r.y0), Point::new(r.x1, r.y1), Point::new(r.x0, r.y1)]
}

/// Distance from `p` to the nearest edge of a ring.
pub fn distance_to_ring(p: Point, ring: &[Point]) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            let ab = b - a;
            let t = ((p - a).dot(ab) / ab.hypot2().max(1e-300)).clamp(0.0, 1.0);
            p.distance(a + ab * t)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Signed area (positive for counter-clockwise), shoelace formula.
pub fn signed_area(r: &[Point]) -> f64 {
    let n = r.len();
    if n < 3 {
        return 0.0;
    }
    let mut a = 0.0;
    for i in 0..n {
        let (p, q) = (r[i], r[(i + 1) % n]);
        a += p.x * q.y - q.x * p.y;
    }
    0.5 * a
}

/// Length of the closed ring.
pub fn perimeter(r: &[Point]) -> f64 {
    let n = r.len();
    (0..n).map(|i| r[i].distance(r[(i + 1) % n])).sum()
}

/// Even-odd point-in-ring test (points on the boundary may go either way).
pub fn point_in_ring(p: Point, r: &[Point]) -> bool {
    let n = r.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (r[i], r[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// Bounding box of a set of points (`None` when empty).
pub fn bounds<'a>(points: impl IntoIterator<Item = &'a Point>) -> Option<Rect> {
    let mut it = points.into_iter();
    let first = *it.next()?;
    let mut r = Rect::from_points(first, first);
    for p in it {
        r = r.union_pt(*p);
    }
    Some(r)
}

impl Polygon {
    /// Area of the outer ring minus the holes.
    pub fn area(&self) -> f64 {
        signed_area(&self.outer) + self.holes.iter().map(|h| signed_area(h)).sum::<f64>()
    }

    /// Total boundary length (outer and holes).
    pub fn perimeter(&self) -> f64 {
        perimeter(&self.outer) + self.holes.iter().map(|h| perimeter(h)).sum::<f64>()
    }

    pub fn contains(&self, p: Point) -> bool {
        point_in_ring(p, &self.outer) && !self.holes.iter().any(|h| point_in_ring(p, h))
    }

    pub fn bbox(&self) -> Rect {
        bounds(&self.outer).unwrap_or(Rect::ZERO)
    }

    pub fn vertex_count(&self) -> usize {
        self.outer.len() + self.holes.iter().map(Vec::len).sum::<usize>()
    }

    /// Applies a point map that preserves orientation.
    pub fn map(&self, f: impl Fn(Point) -> Point) -> Polygon {
        Polygon {
            outer: self.outer.iter().map(|p| f(*p)).collect(),
            holes: self.holes.iter().map(|h| h.iter().map(|p| f(*p)).collect()).collect(),
        }
    }

    /// Reflection across the horizontal line y = `axis_y`, vertex order reversed so the outer
    /// ring stays counter-clockwise. Exact: only y changes, as `2 axis_y - y`.
    pub fn mirror_y(&self, axis_y: f64) -> Polygon {
        let m = |r: &Ring| -> Ring { r.iter().rev().map(|p| Point::new(p.x, 2.0 * axis_y - p.y)).collect() };
        Polygon { outer: m(&self.outer), holes: self.holes.iter().map(m).collect() }
    }

    /// A point well inside the polygon for a label: the midpoint of the widest inside interval of
    /// a few horizontal scan lines.
    pub fn label_point(&self) -> Point {
        let b = self.bbox();
        let mut best = (f64::NEG_INFINITY, b.center());
        for k in 1..8 {
            let y = b.y0 + b.height() * k as f64 / 8.0;
            let mut xs = Vec::new();
            for r in std::iter::once(&self.outer).chain(&self.holes) {
                let n = r.len();
                for i in 0..n {
                    let (a, c) = (r[i], r[(i + 1) % n]);
                    if (a.y > y) != (c.y > y) {
                        xs.push(a.x + (y - a.y) * (c.x - a.x) / (c.y - a.y));
                    }
                }
            }
            xs.sort_by(f64::total_cmp);
            for w in xs.chunks_exact(2) {
                let width = w[1] - w[0];
                // prefer wide intervals near the middle line
                let score = width - 0.1 * (y - b.center().y).abs();
                if score > best.0 {
                    best = (score, Point::new(0.5 * (w[0] + w[1]), y));
                }
            }
        }
        best.1
    }
}

/// Ramer-Douglas-Peucker simplification of a closed ring: every removed vertex lies within
/// `tol` mm of the kept chord (chord error <= tol). Rings that would collapse keep >= 3 vertices.
pub fn simplify_ring(r: &[Point], tol: f64) -> Ring {
    let n = r.len();
    if n <= 4 {
        return r.to_vec();
    }
    // split at vertex 0 and the vertex farthest from it
    let far = (1..n).max_by(|&a, &b| r[0].distance(r[a]).total_cmp(&r[0].distance(r[b]))).unwrap_or(n / 2);
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[far] = true;
    fn rdp(r: &[Point], idx: &[usize], tol: f64, keep: &mut [bool]) {
        if idx.len() < 3 {
            return;
        }
        let (a, b) = (r[idx[0]], r[idx[idx.len() - 1]]);
        let ab = b - a;
        let len = ab.hypot();
        let (mut dmax, mut imax) = (0.0, 0);
        for (k, &i) in idx.iter().enumerate().take(idx.len() - 1).skip(1) {
            let ap = r[i] - a;
            let d = if len > 1e-15 { (ab.cross(ap)).abs() / len } else { ap.hypot() };
            if d > dmax {
                dmax = d;
                imax = k;
            }
        }
        if dmax > tol {
            keep[idx[imax]] = true;
            rdp(r, &idx[..=imax], tol, keep);
            rdp(r, &idx[imax..], tol, keep);
        }
    }
    let first: Vec<usize> = (0..=far).collect();
    let second: Vec<usize> = (far..n).chain(std::iter::once(0)).collect();
    rdp(r, &first, tol, &mut keep);
    rdp(r, &second, tol, &mut keep);
    let out: Ring = (0..n).filter(|&i| keep[i]).map(|i| r[i]).collect();
    if out.len() >= 3 { out } else { r.to_vec() }
}

/// Groups a flat list of rings (outer rings positive, holes negative) into polygons: each hole
/// goes to the smallest outer ring that contains it. Rings are expected not to cross.
pub fn nest(rings: Vec<Ring>) -> Vec<Polygon> {
    let (mut outers, mut holes): (Vec<(f64, Ring)>, Vec<Ring>) = (Vec::new(), Vec::new());
    for r in rings {
        let a = signed_area(&r);
        if a > 0.0 {
            outers.push((a, r));
        } else if a < 0.0 {
            holes.push(r);
        }
    }
    // smallest first, so the first container found is the tightest
    outers.sort_by(|a, b| a.0.total_cmp(&b.0));
    let boxes: Vec<Rect> = outers.iter().map(|(_, r)| bounds(r).unwrap_or(Rect::ZERO)).collect();
    let mut polys: Vec<Polygon> = outers.into_iter().map(|(_, r)| Polygon { outer: r, holes: Vec::new() }).collect();
    for h in holes {
        // a point strictly inside the hole region: the midpoint of its first edge, nudged inward
        // (the hole's interior is on its right, the ring being clockwise)
        let (a, b) = (h[0], h[1 % h.len()]);
        let d = b - a;
        let probe = a.midpoint(b) + Vec2::new(d.y, -d.x).normalize() * 1e-6;
        if let Some(k) = (0..polys.len()).find(|&k| boxes[k].contains(probe) && point_in_ring(probe, &polys[k].outer)) {
            polys[k].holes.push(h);
        }
    }
    polys
}

/// Local material width at the midpoint of every edge: the distance along the inward normal to
/// the nearest other edge, capped at `cap` mm. Returns the smallest width found (or `cap`).
pub fn narrowest_width(polys: &[Polygon], cap: f64) -> f64 {
    // segments, with the indices of their neighbours in the same ring (skipped: a ray from an
    // edge cannot meaningfully hit the edges it shares a vertex with)
    let mut segs: Vec<(Point, Point)> = Vec::new();
    let mut neighbours: Vec<(usize, usize)> = Vec::new();
    for r in polys.iter().flat_map(|p| std::iter::once(&p.outer).chain(&p.holes)) {
        let base = segs.len();
        let n = r.len();
        for i in 0..n {
            segs.push((r[i], r[(i + 1) % n]));
            neighbours.push((base + (i + n - 1) % n, base + (i + 1) % n));
        }
    }
    if segs.is_empty() {
        return cap;
    }
    let Some(bb) = bounds(segs.iter().map(|s| &s.0)) else { return cap };
    let cell = (cap / 2.0).max(1e-3);
    let nx = ((bb.width() / cell) as usize + 1).min(4096);
    let ny = ((bb.height() / cell) as usize + 1).min(4096);
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    let ci = |x: f64| (((x - bb.x0) / cell).max(0.0) as usize).min(nx - 1);
    let cj = |y: f64| (((y - bb.y0) / cell).max(0.0) as usize).min(ny - 1);
    for (k, (a, b)) in segs.iter().enumerate() {
        for j in cj(a.y.min(b.y))..=cj(a.y.max(b.y)) {
            for i in ci(a.x.min(b.x))..=ci(a.x.max(b.x)) {
                grid[j * nx + i].push(k as u32);
            }
        }
    }
    let mut best = cap;
    for (k, (a, b)) in segs.iter().enumerate() {
        let d = *b - *a;
        let len = d.hypot();
        if len < 1e-9 {
            continue;
        }
        let n = Vec2::new(-d.y, d.x) / len; // left = material side
        let p = a.midpoint(*b);
        let q = p + n * best;
        let mut seen: Vec<u32> = Vec::new();
        for j in cj(p.y.min(q.y))..=cj(p.y.max(q.y)) {
            for i in ci(p.x.min(q.x))..=ci(p.x.max(q.x)) {
                for &s in &grid[j * nx + i] {
                    if s as usize == k
                        || s as usize == neighbours[k].0
                        || s as usize == neighbours[k].1
                        || seen.contains(&s)
                    {
                        continue;
                    }
                    seen.push(s);
                    let (c, e) = segs[s as usize];
                    // ray p + t n against segment c + u (e - c)
                    let ce = e - c;
                    let den = n.cross(ce);
                    if den.abs() < 1e-15 {
                        continue;
                    }
                    let pc = c - p;
                    let t = pc.cross(ce) / den;
                    let u = pc.cross(n) / den;
                    if t > 1e-9 && t < best && (-1e-12..=1.0 + 1e-12).contains(&u) {
                        best = t;
                    }
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Ring {
        vec![Point::new(x0, y0), Point::new(x1, y0), Point::new(x1, y1), Point::new(x0, y1)]
    }

    #[test]
    fn area_perimeter_containment() {
        let mut h = rect(2.0, 2.0, 4.0, 4.0);
        h.reverse();
        let p = Polygon { outer: rect(0.0, 0.0, 10.0, 6.0), holes: vec![h] };
        assert_eq!(p.area(), 56.0);
        assert_eq!(p.perimeter(), 32.0 + 8.0);
        assert!(p.contains(Point::new(1.0, 1.0)) && !p.contains(Point::new(3.0, 3.0)));
        assert!(p.contains(p.label_point()));
    }

    #[test]
    fn mirroring_is_exact_and_keeps_orientation() {
        let p = Polygon { outer: rect(1.0, 2.0, 5.0, 3.5), holes: vec![] };
        let m = p.mirror_y(10.0);
        assert!(signed_area(&m.outer) > 0.0);
        assert_eq!(m.area(), p.area());
        assert_eq!(m.mirror_y(10.0), p.mirror_y(10.0).mirror_y(10.0));
        let back = m.mirror_y(10.0);
        // twice is the identity up to the starting vertex
        let mut a = back.outer.clone();
        a.sort_by(|p, q| (p.x, p.y).partial_cmp(&(q.x, q.y)).unwrap());
        let mut b = p.outer.clone();
        b.sort_by(|p, q| (p.x, p.y).partial_cmp(&(q.x, q.y)).unwrap());
        assert_eq!(a, b);
    }

    #[test]
    fn simplification_respects_the_chord_tolerance() {
        let n = 400;
        let circle: Ring = (0..n)
            .map(|k| {
                Point::new(
                    10.0 * (k as f64 * std::f64::consts::TAU / n as f64).cos(),
                    10.0 * (k as f64 * std::f64::consts::TAU / n as f64).sin(),
                )
            })
            .collect();
        for tol in [0.01, 0.05, 0.2] {
            let s = simplify_ring(&circle, tol);
            assert!(s.len() < n && s.len() >= 3);
            // every original vertex within tol of the simplified ring
            for p in &circle {
                let d = (0..s.len())
                    .map(|i| {
                        let (a, b) = (s[i], s[(i + 1) % s.len()]);
                        let ab = b - a;
                        let t = ((*p - a).dot(ab) / ab.hypot2()).clamp(0.0, 1.0);
                        p.distance(a + ab * t)
                    })
                    .fold(f64::INFINITY, f64::min);
                assert!(d <= tol + 1e-12, "{d} > {tol}");
            }
        }
    }

    #[test]
    fn nesting_assigns_holes_to_the_tightest_outer() {
        let mut hole = rect(1.0, 1.0, 9.0, 9.0);
        hole.reverse();
        let island = rect(3.0, 3.0, 7.0, 7.0);
        let mut hole2 = rect(4.0, 4.0, 6.0, 6.0);
        hole2.reverse();
        let polys = nest(vec![rect(0.0, 0.0, 10.0, 10.0), hole, island, hole2]);
        assert_eq!(polys.len(), 2);
        let small = polys.iter().find(|p| p.area() < 16.0).unwrap();
        assert_eq!(small.holes.len(), 1);
        assert_eq!(small.area(), 16.0 - 4.0);
    }

    #[test]
    fn narrowest_width_of_a_dumbbell() {
        // two 10 x 10 squares joined by a 1.5 mm neck
        let ring = vec![
            Point::new(0.0, 0.0),
            Point::new(10.0, 0.0),
            Point::new(10.0, 4.25),
            Point::new(15.0, 4.25),
            Point::new(15.0, 0.0),
            Point::new(25.0, 0.0),
            Point::new(25.0, 10.0),
            Point::new(15.0, 10.0),
            Point::new(15.0, 5.75),
            Point::new(10.0, 5.75),
            Point::new(10.0, 10.0),
            Point::new(0.0, 10.0),
        ];
        let w = narrowest_width(&[Polygon { outer: ring, holes: vec![] }], 20.0);
        assert!((w - 1.5).abs() < 1e-9, "{w}");
        let w = narrowest_width(&[Polygon { outer: rect(0.0, 0.0, 30.0, 3.0), holes: vec![] }], 20.0);
        assert!((w - 3.0).abs() < 1e-9, "{w}");
    }
}
