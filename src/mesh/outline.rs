//! The two-face pillow of a sheet of any outline: a constrained Delaunay triangulation with
//! refinement (spade), meshed in two parts that share their boundary.
//!
//! * The **seal band** (between the outline and the chamber, the outline inset by the seal band)
//!   is one triangulation constrained by both rings, meshed once ([`Zone::Seal`]).
//! * The **chamber** is a second triangulation constrained by the chamber ring, meshed for both
//!   faces: its interior nodes are duplicated, the ring's nodes (the seam) are shared with the
//!   band and between the faces.
//!
//! Both are refined to a smallest angle of [`MIN_ANGLE_DEG`] and an area of at most `h^2 / 2`
//! (the union jack's triangles at cell size `h`), with their constraint edges kept as given: the rings are
//! sampled every `h` or less beforehand, so the two parts meet node to node.
//!
//! **Stations.** The measures of [`crate::fem::measures`] read node sets made along the
//! actuator's axis ([`OutlineAxis`], from the start to the tip): pairs of outline nodes across it
//! (the long seams), the centre line, the two ends. Stations every `h` along the axis put an
//! outline node where the line across the axis there first meets the outline on either side of
//! it (`near_edge`, `far_edge`; an outline a line across crosses more often, such as a
//! three-lobed one, keeps the section around the axis), a centre node half way between
//! (`centre_top`, `centre_bottom`). The ends are the outline's nodes on a straight end across the
//! axis, or else those beyond the first station within the valve's edge and those beyond the
//! last station within its section. The mesh is built in the axis frame and turned back, which
//! for the +x axis is the identity bit for bit; [`NodeSets::frame`] keeps the axis and the
//! clamped valve edge.

use std::collections::HashMap;

use kurbo::Point;
use spade::{AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation};

use super::{Frame, Mesh, NodeSets, Tri, Zone};
use crate::field::Face;
use crate::geom::{distance_to_ring, point_in_ring, signed_area, simplify_ring};

/// The smallest angle the refinement aims for, degrees.
pub const MIN_ANGLE_DEG: f64 = 25.0;

/// Why an outline cannot be meshed.
#[derive(Debug, Clone, PartialEq)]
pub struct OutlineMeshError(pub String);

/// A station's nodes: the outline nodes below and above it, and the centre point between them.
struct Station {
    near: usize,
    far: usize,
    centre: Point,
}

/// A sampled outline: its points, each station's node below and above, and the nodes at the
/// middle of vertical end edges.
type SampledOutline = (Vec<Point>, Vec<[usize; 2]>, [Option<usize>; 2]);

/// The outline sampled every `h` or less, with a node at each station's crossing (index into
/// the result per station and side) and at the middle of vertical end edges.
fn sample_outline(
    r: &[Point],
    xs: &[f64],
    h: f64,
    axis_y: &dyn Fn(f64) -> f64,
) -> Result<SampledOutline, OutlineMeshError> {
    let n = r.len();
    let (x0, x1) = (xs[0], xs[xs.len() - 1]);
    // split points per edge: (parameter, tag) with tag = station index * 2 + side, or an end's
    // middle (usize::MAX - end)
    let mut splits: Vec<Vec<(f64, usize)>> = vec![Vec::new(); n];
    let mut crossings: Vec<Vec<(f64, usize, f64)>> = vec![Vec::new(); xs.len()];
    for i in 0..n {
        let (a, b) = (r[i], r[(i + 1) % n]);
        for (k, &x) in xs.iter().enumerate().skip(1).take(xs.len() - 2) {
            // half-open so a vertex exactly at x counts once
            if (a.x < x && b.x >= x) || (b.x < x && a.x >= x) {
                let t = (x - a.x) / (b.x - a.x);
                // a crossing near a vertex is the vertex (no sliver between them)
                let len = a.distance(b);
                let t = if t * len < 0.3 * h {
                    0.0
                } else if (1.0 - t) * len < 0.3 * h {
                    1.0
                } else {
                    t
                };
                crossings[k].push((a.y + t * (b.y - a.y), i, t));
            }
        }
        for (end, x) in [(0usize, x0), (1, x1)] {
            if (a.x - x).abs() < 1e-9 && (b.x - x).abs() < 1e-9 {
                splits[i].push((0.5, usize::MAX - end));
            }
        }
    }
    for (k, c) in crossings.iter().enumerate().skip(1).take(xs.len() - 2) {
        // the station's section: the outline's nearest crossings below and above the axis
        let y = axis_y(xs[k]);
        let below = c.iter().filter(|q| q.0 < y).max_by(|p, q| p.0.total_cmp(&q.0));
        let above = c.iter().filter(|q| q.0 > y).min_by(|p, q| p.0.total_cmp(&q.0));
        let (Some(&(_, i0, t0)), Some(&(_, i1, t1))) = (below, above) else {
            return Err(OutlineMeshError(format!(
                "the actuator's axis at {:.2} mm along it has the outline on one side only",
                xs[k]
            )));
        };
        splits[i0].push((t0, 2 * k));
        splits[i1].push((t1, 2 * k + 1));
    }
    let mut out: Vec<Point> = Vec::new();
    let mut at = vec![[usize::MAX; 2]; xs.len()];
    let mut mids = [None, None];
    for i in 0..n {
        let (a, b) = (r[i], r[(i + 1) % n]);
        let mut s = splits[i].clone();
        s.sort_by(|p, q| p.0.total_cmp(&q.0));
        let mut stops: Vec<(f64, Option<usize>)> = vec![(0.0, None)];
        for (t, tag) in s {
            stops.push((t.clamp(0.0, 1.0), Some(tag)));
        }
        stops.push((1.0, None));
        for w in stops.windows(2) {
            let ((t0, tag0), (t1, _)) = (w[0], w[1]);
            let p0 = a + (b - a) * t0;
            if t0 < 1.0 - 1e-12 || tag0.is_some() {
                // a split at a vertex is the vertex
                if out.last().is_none_or(|q: &Point| q.distance(p0) > 1e-9) {
                    out.push(p0);
                }
                let idx = out.len() - 1;
                match tag0 {
                    Some(t) if t >= usize::MAX - 1 => mids[usize::MAX - t] = Some(idx),
                    Some(t) => at[t / 2][t % 2] = idx,
                    None => {}
                }
            }
            let len = (t1 - t0) * a.distance(b);
            let m = (len / h).ceil().max(1.0) as usize;
            for j in 1..m {
                out.push(a + (b - a) * (t0 + (t1 - t0) * j as f64 / m as f64));
            }
        }
    }
    // drop a closing duplicate
    if out.len() > 1 && out[0].distance(out[out.len() - 1]) < 1e-9 {
        out.pop();
    }
    Ok((out, at, mids))
}

/// A ring sampled every `h` or less (its own vertices kept).
fn sample_ring(r: &[Point], h: f64) -> Vec<Point> {
    let n = r.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (r[i], r[(i + 1) % n]);
        let m = (a.distance(b) / h).ceil().max(1.0) as usize;
        for j in 0..m {
            out.push(a + (b - a) * (j as f64 / m as f64));
        }
    }
    out
}

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// A refined triangulation of the region inside the odd-winding parts of `rings`, plus free
/// `points`; returns its vertices and triangles (counter-clockwise).
fn triangulate(
    rings: &[&[Point]],
    points: &[Point],
    h: f64,
) -> Result<(Vec<Point>, Vec<[usize; 3]>), OutlineMeshError> {
    let err = |e: spade::InsertionError| OutlineMeshError(format!("the triangulation failed: {e:?}"));
    let mut cdt = Cdt::new();
    for r in rings {
        let hs: Vec<_> = r.iter().map(|p| cdt.insert(Point2::new(p.x, p.y))).collect::<Result<_, _>>().map_err(err)?;
        for i in 0..hs.len() {
            let (a, b) = (hs[i], hs[(i + 1) % hs.len()]);
            if a != b && !cdt.can_add_constraint(a, b) {
                return Err(OutlineMeshError("a ring of the mesh crosses another".into()));
            }
            cdt.add_constraint(a, b);
        }
    }
    for p in points {
        cdt.insert(Point2::new(p.x, p.y)).map_err(err)?;
    }
    // about the union jack's node density at cell size h (see the module documentation)
    let area = h * h;
    let limit =
        50 * cdt.num_vertices() + 20 * ((rings.iter().map(|r| signed_area(r).abs()).sum::<f64>() / area) as usize);
    let result = cdt.refine(
        RefinementParameters::<f64>::new()
            .with_angle_limit(AngleLimit::from_deg(MIN_ANGLE_DEG))
            .with_max_allowed_area(area)
            .with_max_additional_vertices(limit)
            .keep_constraint_edges()
            .exclude_outer_faces(true),
    );
    if !result.refinement_complete {
        return Err(OutlineMeshError(format!("the refinement needed more than {limit} vertices")));
    }
    let excluded: std::collections::HashSet<_> = result.excluded_faces.into_iter().collect();
    let verts: Vec<Point> = cdt.vertices().map(|v| Point::new(v.position().x, v.position().y)).collect();
    let tris: Vec<[usize; 3]> = cdt
        .inner_faces()
        .filter(|f| !excluded.contains(&f.fix()))
        .map(|f| f.vertices().map(|v| v.fix().index()))
        .collect();
    Ok((verts, tris))
}

/// The actuator's axis on an outline and the clamped stretch of it, the drawing's coordinates
/// ([`crate::outline::axis`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutlineAxis {
    /// The start (the valve's point on the outline) and the tip.
    pub start: Point,
    pub tip: Point,
    /// Unit direction from the start toward the tip.
    pub dir: kurbo::Vec2,
    /// The valve's edge, which a clamped start holds.
    pub clamp: Option<[Point; 2]>,
}

impl OutlineAxis {
    /// The +x axis from `start` to `tip` (on a line along x), no clamp.
    pub fn along(start: Point, tip: Point) -> Self {
        OutlineAxis { start, tip, dir: kurbo::Vec2::new(1.0, 0.0), clamp: None }
    }
}

/// The pillow of an outline (counter-clockwise) with its chamber ring, cells of about `h`;
/// `zone_of` gives a chamber triangle's zone from its centroid. `chamber` None: no seal band,
/// the faces meet at the outline. The stations run along `axis`.
pub fn pillow_outline(
    outline: &[Point],
    chamber: Option<&[Point]>,
    h: f64,
    zone_of: &dyn Fn(f64, f64) -> Zone,
    axis: &OutlineAxis,
) -> Result<Mesh, OutlineMeshError> {
    // everything below is in the axis frame (x' along the axis, y' across it), turned back at
    // the end; the +x axis is the identity bit for bit
    let d = axis.dir;
    let to = |p: Point| Point::new(p.x * d.x + p.y * d.y, -p.x * d.y + p.y * d.x);
    let back = |q: Point| Point::new(q.x * d.x - q.y * d.y, q.x * d.y + q.y * d.x);
    let simple = |r: &[Point]| -> Vec<Point> {
        let turned: Vec<Point> = r.iter().map(|&p| to(p)).collect();
        simplify_ring(&turned, (0.02 * h).min(0.1))
    };
    let outline = simple(outline);
    // the stations run from the start to the tip as given (the simplified outline may recede
    // from them by its tolerance)
    let (start, tip) = (to(axis.start), to(axis.tip));
    let (x0, x1) = (start.x, tip.x);
    if !(x1 - x0 > h) {
        return Err(OutlineMeshError(format!(
            "the tip lies {:.2} mm from the start along the axis, not beyond one cell ({h} mm)",
            x1 - x0
        )));
    }
    let nst = ((x1 - x0) / h).round().max(4.0) as usize;
    let xs: Vec<f64> = (0..=nst).map(|k| x0 + (x1 - x0) * k as f64 / nst as f64).collect();
    let axis_y = |x: f64| start.y + (tip.y - start.y) * (x - x0) / (x1 - x0);
    // the rings are sampled no coarser than the band is wide, so its triangles keep their shape
    let chamber: Option<Vec<Point>> = chamber.map(simple);
    let band_width =
        chamber.as_ref().map_or(h, |c| outline.iter().map(|&p| distance_to_ring(p, c)).fold(f64::INFINITY, f64::min));
    let hr = h.min(band_width.max(0.25 * h));
    let (ring, at, mids) = sample_outline(&outline, &xs, hr, &axis_y)?;
    let chamber_ring: Vec<Point> = match &chamber {
        Some(c) => sample_ring(c, hr),
        None => ring.clone(),
    };
    let clamp = axis.clamp.map(|e| e.map(to));
    // the ends: the outline's nodes on a straight end across the axis, or those beyond the
    // first / last station next to the start / tip (at the start within the valve's edge, at
    // the tip within the last station's section), by increasing y'
    let m = ring.len();
    let nearest_node =
        |p: Point| (0..m).min_by(|&a, &b| ring[a].distance(p).total_cmp(&ring[b].distance(p))).unwrap_or(0);
    let walk = |from: usize, keep: &dyn Fn(Point) -> bool| -> Vec<usize> {
        let mut v = vec![from];
        for step in [1, m - 1] {
            let mut k = (from + step) % m;
            while k != from && !v.contains(&k) && keep(ring[k]) {
                v.push(k);
                k = (k + step) % m;
            }
        }
        v.sort_by(|&a, &b| ring[a].y.total_cmp(&ring[b].y));
        v
    };
    let (first, last) = (nearest_node(start), nearest_node(tip));
    let at_start = walk(first, &|p| (p.x - x0).abs() < 1e-9);
    let at_end = walk(last, &|p| (p.x - x1).abs() < 1e-9);
    let within_clamp = |p: Point| {
        clamp.is_none_or(|[a, b]| {
            let t = (p - a).dot(b - a) / (b - a).hypot2().max(1e-300);
            (-1e-9..=1.0 + 1e-9).contains(&t)
        })
    };
    let start_edge =
        if at_start.len() >= 2 { at_start.clone() } else { walk(first, &|p| p.x <= xs[1] + 1e-9 && within_clamp(p)) };
    let end_edge = if at_end.len() >= 2 {
        at_end.clone()
    } else {
        let [a, b] = at[nst - 1];
        let (ya, yb) = (ring[a].y, ring[b].y);
        walk(last, &|p| p.x >= xs[nst - 1] - 1e-9 && p.y >= ya - 1e-9 && p.y <= yb + 1e-9)
    };
    // an end station: the lowest and highest node at that x (one node for a pointed or rounded
    // end), the centre the middle of a straight end edge
    let end_station = |e: &[usize], mid: Option<usize>| -> Station {
        let (near, far) = (e[0], e[e.len() - 1]);
        let centre = match mid {
            Some(m) => ring[m],
            None => Point::new(0.5 * (ring[near].x + ring[far].x), 0.5 * (ring[near].y + ring[far].y)),
        };
        Station { near, far, centre }
    };
    let mut stations = vec![end_station(&at_start, mids[0])];
    for a in at.iter().skip(1).take(nst - 1) {
        let (p, q) = (ring[a[0]], ring[a[1]]);
        stations.push(Station { near: a[0], far: a[1], centre: Point::new(0.5 * (p.x + q.x), 0.5 * (p.y + q.y)) });
    }
    stations.push(end_station(&at_end, mids[1]));
    // centre points inside the chamber (or the band), clear of the rings
    let clear = |p: Point| distance_to_ring(p, &ring) > 0.4 * h && distance_to_ring(p, &chamber_ring) > 0.4 * h;
    let interior: Vec<Point> = stations[1..nst].iter().map(|s| s.centre).filter(|&c| clear(c)).collect();
    let (in_chamber, in_band): (Vec<Point>, Vec<Point>) =
        interior.iter().partition(|&&c| chamber.is_none() || point_in_ring(c, &chamber_ring));
    // the two triangulations
    let (cv, ct) = triangulate(&[&chamber_ring], &in_chamber, h)?;
    let band = match &chamber {
        Some(_) => Some(triangulate(&[&ring, &chamber_ring], &in_band, h)?),
        None => None,
    };
    // global nodes: the outline ring, the chamber ring (if a band), the band's other vertices,
    // then the chamber's other vertices for the top face and again for the bottom
    let key = |p: Point| (p.x.to_bits(), p.y.to_bits());
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    let mut index: HashMap<(u64, u64), usize> = HashMap::new();
    let mut add = |p: Point, nodes: &mut Vec<[f64; 3]>| -> usize {
        *index.entry(key(p)).or_insert_with(|| {
            nodes.push([p.x, p.y, 0.0]);
            nodes.len() - 1
        })
    };
    for &p in ring.iter().chain(if chamber.is_some() { chamber_ring.iter() } else { [].iter() }) {
        add(p, &mut nodes);
    }
    let seam: std::collections::HashSet<(u64, u64)> = chamber_ring.iter().map(|&p| key(p)).collect();
    let mut tris = Vec::new();
    if let Some((bv, bt)) = &band {
        let ids: Vec<usize> = bv.iter().map(|&p| add(p, &mut nodes)).collect();
        for t in bt {
            tris.push(Tri { n: t.map(|k| ids[k]), face: Face::Top, zone: Zone::Seal });
        }
    }
    let top: Vec<usize> = cv.iter().map(|&p| add(p, &mut nodes)).collect();
    let bottom: Vec<usize> = cv
        .iter()
        .zip(&top)
        .map(|(&p, &t)| {
            if seam.contains(&key(p)) {
                t
            } else {
                nodes.push([p.x, p.y, 0.0]);
                nodes.len() - 1
            }
        })
        .collect();
    for face in Face::BOTH {
        for t in &ct {
            let c = t.map(|k| cv[k]);
            let g = back(Point::new((c[0].x + c[1].x + c[2].x) / 3.0, (c[0].y + c[1].y + c[2].y) / 3.0));
            let zone = zone_of(g.x, g.y);
            let n = match face {
                Face::Top => t.map(|k| top[k]),
                Face::Bottom => [bottom[t[0]], bottom[t[2]], bottom[t[1]]],
            };
            tris.push(Tri { n, face, zone });
        }
    }
    // centre nodes per station: a chamber point's two copies, a band or ring point's one node
    let chamber_vertex: HashMap<(u64, u64), usize> = cv.iter().enumerate().map(|(k, &p)| (key(p), k)).collect();
    let find_top = |p: Point| chamber_vertex.get(&key(p)).map(|&k| (top[k], bottom[k]));
    let mut centre_top = Vec::new();
    let mut centre_bottom = Vec::new();
    for (k, s) in stations.iter().enumerate() {
        let pair = if k == 0 || k == nst {
            index.get(&key(s.centre)).map(|&i| (i, i))
        } else {
            find_top(s.centre).or_else(|| index.get(&key(s.centre)).map(|&i| (i, i)))
        };
        if let Some((t, b)) = pair {
            centre_top.push(t);
            centre_bottom.push(b);
        }
    }
    // the outline's ring indices are its first nodes
    let sets = NodeSets {
        start_edge,
        end_edge,
        near_edge: stations.iter().map(|s| s.near).collect(),
        far_edge: stations.iter().map(|s| s.far).collect(),
        centre_top,
        centre_bottom,
        frame: Frame::default(),
    };
    // counter-clockwise top triangles, and no node that no triangle uses (a refinement may
    // leave vertices in the excluded faces)
    for t in tris.iter_mut() {
        let [a, b, c] = t.n.map(|k| nodes[k]);
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        let up = t.face == Face::Top;
        if (area > 0.0) != up {
            t.n.swap(1, 2);
        }
    }
    let mut used = vec![usize::MAX; nodes.len()];
    let mut kept = Vec::new();
    for t in &tris {
        for &k in &t.n {
            if used[k] == usize::MAX {
                used[k] = 0;
            }
        }
    }
    for (k, u) in used.iter_mut().enumerate() {
        if *u == 0 {
            *u = kept.len();
            kept.push(nodes[k]);
        }
    }
    let remap = |v: &[usize]| -> Result<Vec<usize>, OutlineMeshError> {
        v.iter()
            .map(|&k| match used[k] {
                usize::MAX => Err(OutlineMeshError("a measuring node is in no triangle".into())),
                u => Ok(u),
            })
            .collect()
    };
    let sets = NodeSets {
        start_edge: remap(&sets.start_edge)?,
        end_edge: remap(&sets.end_edge)?,
        near_edge: remap(&sets.near_edge)?,
        far_edge: remap(&sets.far_edge)?,
        centre_top: remap(&sets.centre_top)?,
        centre_bottom: remap(&sets.centre_bottom)?,
        frame: sets.frame,
    };
    for t in tris.iter_mut() {
        t.n = t.n.map(|k| used[k]);
    }
    let nodes: Vec<[f64; 3]> = kept
        .into_iter()
        .map(|p| {
            let q = back(Point::new(p[0], p[1]));
            [q.x, q.y, 0.0]
        })
        .collect();
    let frame = Frame { axis: [d.x, d.y], clamp_edge: axis.clamp.map(|e| e.map(|p| [p.x, p.y])) };
    Ok(Mesh { nodes, tris, sets: NodeSets { frame, ..sets }, cells: (0, 0) })
}

impl Mesh {
    /// The smallest angle (degrees) and the largest aspect ratio (longest edge over the height
    /// on it, 2/sqrt(3) for an equilateral triangle) of the reference triangles.
    pub fn quality(&self) -> (f64, f64) {
        let mut min_angle = f64::INFINITY;
        let mut max_aspect = 0.0f64;
        for t in &self.tris {
            let p = t.n.map(|k| Point::new(self.nodes[k][0], self.nodes[k][1]));
            let l = [p[1].distance(p[2]), p[2].distance(p[0]), p[0].distance(p[1])];
            let area = 0.5 * ((p[1] - p[0]).cross(p[2] - p[0])).abs();
            for k in 0..3 {
                let (a, b, c) = (l[k], l[(k + 1) % 3], l[(k + 2) % 3]);
                let cos = ((b * b + c * c - a * a) / (2.0 * b * c)).clamp(-1.0, 1.0);
                min_angle = min_angle.min(cos.acos().to_degrees());
            }
            let longest = l.iter().cloned().fold(0.0, f64::max);
            max_aspect = max_aspect.max(longest * longest / (2.0 * area).max(1e-300));
        }
        (min_angle, max_aspect)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The finger of samples/finger.svg: 200 x 40 mm, sides tangent to a tip of radius 10.
    pub fn finger() -> Vec<Point> {
        let (c, r) = (Point::new(190.0, 20.0), 10.0);
        let tangent = |p: Point, side: f64| {
            let d = c - p;
            let a = d.y.atan2(d.x) + side * (r / d.hypot()).asin();
            p + kurbo::Vec2::from_angle(a) * (d.hypot2() - r * r).sqrt()
        };
        let (t1, t2) = (tangent(Point::ZERO, -1.0), tangent(Point::new(0.0, 40.0), 1.0));
        let (a1, a2) = ((t1 - c).atan2(), (t2 - c).atan2());
        let mut ring = vec![Point::ZERO, t1];
        for k in 1..24 {
            ring.push(c + kurbo::Vec2::from_angle(a1 + (a2 - a1) * k as f64 / 24.0) * r);
        }
        ring.extend([t2, Point::new(0.0, 40.0)]);
        ring
    }

    #[test]
    fn a_finger_is_meshed_with_quality_shared_seams_and_stations() {
        let outline = finger();
        let chamber =
            crate::offset::offset(&[crate::geom::Polygon { outer: outline.clone(), holes: vec![] }], -4.0, 0.04);
        let h = 5.0;
        let axis = OutlineAxis::along(Point::new(0.0, 20.0), Point::new(200.0, 20.0));
        let m = pillow_outline(&outline, Some(&chamber[0].outer), h, &|_, _| Zone::Texture, &axis).unwrap();
        let (angle, aspect) = m.quality();
        assert!(angle > 20.0 && aspect < 4.0, "smallest angle {angle}, aspect {aspect}");
        // areas: each face covers the chamber, the band the rest
        let area =
            |f: Face, z: Zone| m.tris.iter().filter(|t| t.face == f && t.zone == z).map(|t| m.ref_area(t)).sum::<f64>();
        let (full, inner) = (signed_area(&outline), chamber[0].area());
        assert!(
            (area(Face::Top, Zone::Texture) - inner).abs() < 0.01 * inner,
            "{} vs {inner}",
            area(Face::Top, Zone::Texture)
        );
        assert!((area(Face::Bottom, Zone::Texture) + inner).abs() < 0.01 * inner, "bottom triangles clockwise");
        assert!((area(Face::Top, Zone::Seal) - (full - inner)).abs() < 0.01 * (full - inner));
        // no unused node; seam nodes shared, interior nodes of one face
        let faces = m.node_faces();
        let mut used = vec![false; m.nodes.len()];
        m.tris.iter().for_each(|t| t.n.iter().for_each(|&k| used[k] = true));
        assert!(used.iter().all(|&u| u));
        let interior = faces.iter().filter(|f| f.is_some()).count();
        assert!(interior > 0 && interior % 2 == 0, "{interior} nodes of one face");
        // stations: pairs across the sheet by increasing x, the centre between them
        let s = &m.sets;
        assert_eq!(s.near_edge.len(), s.far_edge.len());
        assert_eq!(s.near_edge.len(), 41);
        for (k, (&a, &b)) in s.near_edge.iter().zip(&s.far_edge).enumerate().skip(1).take(39) {
            let (p, q) = (m.nodes[a], m.nodes[b]);
            // a crossing within 0.3 h of a vertex is the vertex (near the tip's tangent points)
            let tol = if k < 38 { 1e-9 } else { 1.5 };
            assert!(
                (p[0] - 5.0 * k as f64).abs() < tol && (q[0] - p[0]).abs() < 2.0 * tol && q[1] > p[1] + 10.0,
                "{k}"
            );
        }
        // the valve end is the straight edge at x = 0, the free end the tip beyond the last station
        assert!(s.start_edge.iter().all(|&k| m.nodes[k][0].abs() < 1e-9) && s.start_edge.len() >= 9);
        assert!(s.end_edge.iter().all(|&k| m.nodes[k][0] >= 195.0 - 1e-9));
        assert_eq!(s.centre_top.len(), s.centre_bottom.len());
        let mid = s.centre_top.len() / 2;
        assert_ne!(s.centre_top[mid], s.centre_bottom[mid], "the centre's two faces are apart");
        assert!((m.nodes[s.centre_top[mid]][1] - 20.0).abs() < 1e-6);
    }

    #[test]
    fn a_u_is_meshed_along_one_prong_with_the_section_around_the_axis_and_a_turned_finger_turns() {
        // a U: two prongs along x; the axis runs along the lower one
        let u = vec![
            Point::new(0.0, 0.0),
            Point::new(100.0, 0.0),
            Point::new(100.0, 20.0),
            Point::new(30.0, 20.0),
            Point::new(30.0, 40.0),
            Point::new(100.0, 40.0),
            Point::new(100.0, 60.0),
            Point::new(0.0, 60.0),
        ];
        let axis = OutlineAxis::along(Point::new(0.0, 10.0), Point::new(100.0, 10.0));
        let m = pillow_outline(&u, None, 5.0, &|_, _| Zone::Texture, &axis).unwrap();
        let s = &m.sets;
        for (k, (&a, &b)) in s.near_edge.iter().zip(&s.far_edge).enumerate().skip(1).take(s.near_edge.len() - 2) {
            let (p, q) = (m.nodes[a], m.nodes[b]);
            assert!(p[1].abs() < 1e-9, "station {k} starts at the prong's lower edge: {p:?}");
            let top = if p[0] <= 30.0 + 1e-9 { 60.0 } else { 20.0 };
            assert!((q[1] - top).abs() < 1e-9, "station {k} ends at the first edge above the axis: {q:?}");
        }
        assert!(s.end_edge.iter().all(|&k| m.nodes[k][0] > 100.0 - 1e-9 && m.nodes[k][1] <= 20.0 + 1e-9));
        // a tip at the start is refused, not divided by
        let same = OutlineAxis::along(Point::new(0.0, 10.0), Point::new(2.0, 10.0));
        assert!(pillow_outline(&u, None, 5.0, &|_, _| Zone::Texture, &same).is_err());
        // the finger turned by 30 degrees about the origin, its axis with it: the same mesh turned
        let (sn, cs) = 30f64.to_radians().sin_cos();
        let turn = |p: Point| Point::new(cs * p.x - sn * p.y, sn * p.x + cs * p.y);
        let f = finger();
        let straight = pillow_outline(
            &f,
            None,
            5.0,
            &|_, _| Zone::Texture,
            &OutlineAxis::along(Point::new(0.0, 20.0), Point::new(200.0, 20.0)),
        )
        .unwrap();
        let ft: Vec<Point> = f.iter().map(|&p| turn(p)).collect();
        let axis = OutlineAxis {
            start: turn(Point::new(0.0, 20.0)),
            tip: turn(Point::new(200.0, 20.0)),
            dir: kurbo::Vec2::new(cs, sn),
            clamp: None,
        };
        let turned = pillow_outline(&ft, None, 5.0, &|_, _| Zone::Texture, &axis).unwrap();
        assert_eq!(turned.sets.near_edge.len(), straight.sets.near_edge.len());
        assert_eq!(turned.sets.frame.axis, [cs, sn]);
        // (the rounded tip's arc is simplified to within 0.1 mm, and which of its near-equidistant
        // vertices the simplification keeps can differ at round-off: the last stations are left out)
        let n = straight.sets.near_edge.len();
        for (&a, &b) in turned.sets.near_edge.iter().zip(&straight.sets.near_edge).take(n - 4) {
            let (p, q) = (turned.nodes[a], turn(Point::new(straight.nodes[b][0], straight.nodes[b][1])));
            assert!((p[0] - q.x).abs() < 1e-6 && (p[1] - q.y).abs() < 1e-6, "{p:?} vs {q:?}");
        }
    }
}
