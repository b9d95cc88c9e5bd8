//! Triangle meshes for the shell model: the two-face pillow, and the plates and disks the
//! verification tests use.
//!
//! The pillow is the flat sheet meshed twice, top and bottom, on the same grid (each face's cells
//! split by its own [`Diagonals`], the same for both by default); the nodes on the outline (the
//! seam) belong to both faces. Top triangles are counter-clockwise seen
//! from +z and bottom triangles clockwise, so every normal points out of the pillow and the
//! enclosed volume `V = 1/6 sum x1 . (x2 x x3)` is positive once it inflates.
//!
//! The triangulation is a "union jack": every quad is split along a diagonal chosen so the mesh is
//! mirror-symmetric about both centre lines. (A mesh whose diagonals all run one way makes a
//! symmetric, isotropic pillow drift sideways by millimetres.) Cell counts are rounded to even
//! numbers for that symmetry. The diagonals run away from the centre, so the node where the
//! centre lines cross has four neighbours and every other interior node six, but for the one next
//! to each corner of the chamber (seven: the corner cell's diagonal runs from the corner, or its
//! corner triangle would have all three nodes on the seam). Run toward the centre, that
//! node has eight, and the rotation-free bending (its curvatures fitted over each triangle's
//! patch) with the pressure's nodal share of the faceted surface makes a node of more than six
//! triangles stand out of the inflated face: at 0.5 kPa, with the fibres across a 300 x 40 mm
//! pillow, the centre stood 4.5 % above its neighbours at h = 1.25 mm, the mid-length height
//! read there 8 % above CalculiX's and the cross-section's elastica, converging as h^0.8; with
//! four neighbours it sits 0.5 % below them, and the height is within 0.65 % of both
//! (BENCHMARKS.md, "Code verification in bending").
//!
//! Bending acts at the interior vertices of each face ([`crate::fem`]); the seam folds freely.
//!
//! # Local refinement
//!
//! [`Mesh::bisect`] refines marked triangles by conforming longest-edge bisection (Rivara): a
//! triangle is split from the midpoint of its longest edge to the opposite corner, and every
//! triangle that shares a split edge splits its own longest edge too, so no node ever hangs on an
//! edge. The union jack's right isosceles triangles stay similar to themselves under it (the
//! hypotenuse is split; each child's hypotenuse is a leg of its parent), so repeated rounds grade
//! the mesh without degrading it. Seam edges are shared by the two faces, so a split seam edge
//! splits both faces' triangles at one shared node and the surface stays closed. New nodes are
//! appended: the named node sets keep the base grid's nodes, and [`Mesh::cells`] the base grid.
//! Children inherit their parent's zone; [`Mesh::assign_zones`] gives them their own.

pub mod outline;

use crate::field::Face;
use crate::geom::RectMm;

pub use outline::{OutlineMeshError, pillow_outline};

/// The seal band's width of an `l` x `w` mm sheet whose chamber is `texture`: the narrowest
/// margin around it.
pub fn seal_band_mm(l: f64, w: f64, texture: &RectMm) -> f64 {
    texture.x0.min(texture.y0).min(l - texture.x1).min(w - texture.y1).max(0.0)
}

/// Whether a seal band `seal` mm wide is meshed (a fin of rows of triangles) on triangles of
/// `h` mm: from a quarter of a triangle up; a narrower band is none, and the faces meet at the
/// sheet's outline.
pub fn seal_band_meshed(seal: f64, h: f64) -> bool {
    seal >= 0.25 * h && seal > 1e-9
}

/// How a structured mesh splits its cells into triangles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Diagonals {
    /// Mirror-symmetric about both centre lines, the diagonals running away from the centre
    /// (the module documentation): the mesh of every design whose material is mirror-symmetric
    /// too (bare, fibres along or across the sheet).
    #[default]
    UnionJack,
    /// Every cell split from its lower left to its upper right corner (at 45 degrees on square
    /// cells), but for the chamber's corner cells, whose diagonal runs from the corner: the mesh
    /// is symmetric under a half turn, as a +45 degree fibre composite is, and every triangle has
    /// an edge along those fibres, so the linear triangles' membrane does not lock there
    /// (BENCHMARKS.md, "Code verification at 45 degrees").
    Rising,
    /// The mirror image of `Rising`: diagonals from the lower right to the upper left (-45 degrees).
    Falling,
}

impl Diagonals {
    pub fn name(self) -> &'static str {
        match self {
            Diagonals::UnionJack => "union-jack",
            Diagonals::Rising => "rising",
            Diagonals::Falling => "falling",
        }
    }
}

/// Each face's [`Diagonals`]: the two faces' interior nodes are their own, so each can follow
/// its own fibres (a +-45 degree helix: the top face `rising`, the bottom `falling`). The seal
/// band, meshed once, takes the top face's. In a scene, one name for both faces or a pair
/// `[top, bottom]`; written back as one name where the two agree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FaceDiagonals {
    pub top: Diagonals,
    pub bottom: Diagonals,
}

impl FaceDiagonals {
    /// The diagonals of `face`.
    pub fn of(self, face: Face) -> Diagonals {
        if face == Face::Top { self.top } else { self.bottom }
    }

    /// Whether either face departs from the union jack.
    pub fn is_union_jack(&self) -> bool {
        self.top == Diagonals::UnionJack && self.bottom == Diagonals::UnionJack
    }

    /// As the scene writes it: one name, or `top / bottom`.
    pub fn name(self) -> String {
        if self.top == self.bottom {
            self.top.name().into()
        } else {
            format!("{} / {}", self.top.name(), self.bottom.name())
        }
    }
}

impl From<Diagonals> for FaceDiagonals {
    fn from(d: Diagonals) -> Self {
        FaceDiagonals { top: d, bottom: d }
    }
}

impl serde::Serialize for FaceDiagonals {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.top == self.bottom { self.top.serialize(s) } else { [self.top, self.bottom].serialize(s) }
    }
}

impl<'de> serde::Deserialize<'de> for FaceDiagonals {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        #[serde(untagged)]
        enum Either {
            Both(Diagonals),
            Faces([Diagonals; 2]),
        }
        match Either::deserialize(d).map_err(|_| {
            serde::de::Error::custom("expected `union-jack`, `rising` or `falling`, or a pair of them `[top, bottom]`")
        })? {
            Either::Both(b) => Ok(b.into()),
            Either::Faces([top, bottom]) => Ok(FaceDiagonals { top, bottom }),
        }
    }
}

/// Whether cell (i, j) of an `nx` x `ny` grid is split along its rising diagonal (from its
/// corner (i, j) to (i + 1, j + 1)). On the union jack the diagonals run away from the sheet's
/// centre; in a `corner` cell of the meshed region the diagonal runs from the corner, whatever
/// the rule (the module documentation gives both reasons).
fn rising_diagonal(i: usize, j: usize, nx: usize, ny: usize, corner: bool, diagonals: Diagonals) -> bool {
    let away = ((2 * i < nx) != (2 * j < ny)) != corner;
    match diagonals {
        _ if corner => away,
        Diagonals::UnionJack => away,
        Diagonals::Rising => true,
        Diagonals::Falling => false,
    }
}

/// Where a triangle lies on the sheet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Zone {
    /// Inside the texture zone: its material comes from the design.
    Texture,
    /// The valve zone, or a seal band too narrow to mesh: bare soft material of one face.
    Bare,
    /// The seal band: the two faces welded together, meshed once (face `Top` by convention),
    /// flat and not pressurised.
    Seal,
}

/// The zone of the sheet point (x, y): inside the texture zone and outside the valve zone, or not.
pub fn zone_at(texture: &RectMm, valve: Option<RectMm>, x: f64, y: f64) -> Zone {
    if texture.contains(x, y) && !valve.is_some_and(|v| v.contains(x, y)) { Zone::Texture } else { Zone::Bare }
}

/// A triangle: node indices (outward orientation), face and zone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tri {
    pub n: [usize; 3],
    pub face: Face,
    pub zone: Zone,
}

impl Tri {
    /// The surface the triangle bends with: a face's chamber (0 bottom, 1 top) or the welded seal
    /// band (3). The shells bend within one and fold freely where two meet (the seam).
    pub fn bending_group(&self) -> u8 {
        u8::from(self.face == Face::Top) + 2 * u8::from(self.zone == Zone::Seal)
    }
}

/// Named node sets.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NodeSets {
    /// Seam nodes on the end x = 0, by increasing y.
    pub start_edge: Vec<usize>,
    /// Seam nodes on the end x = L, by increasing y.
    pub end_edge: Vec<usize>,
    /// Seam nodes on the long edge y = 0 and y = W, by increasing x.
    pub near_edge: Vec<usize>,
    pub far_edge: Vec<usize>,
    /// Top and bottom nodes on the centre line y = W / 2, by increasing x (seam nodes at the ends).
    pub centre_top: Vec<usize>,
    pub centre_bottom: Vec<usize>,
    /// The frame the sets and the measures are taken in.
    pub frame: Frame,
}

/// The actuator's frame on the sheet: its axis (a unit vector in the sheet's plane, from the
/// start toward the tip; +x for a sheet of length and width) and, on an outline sheet, the
/// stretch of outline a clamped start holds (the valve's edge).
///
/// "Along" is the component on the axis, "across" the one on the axis turned a quarter turn
/// counter-clockwise (+y for the +x axis). Both are written so that the +x axis gives x and y
/// bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub axis: [f64; 2],
    pub clamp_edge: Option<[[f64; 2]; 2]>,
}

impl Default for Frame {
    fn default() -> Self {
        Frame { axis: [1.0, 0.0], clamp_edge: None }
    }
}

impl Frame {
    /// The axis as a 3-vector.
    pub fn along3(&self) -> [f64; 3] {
        [self.axis[0], self.axis[1], 0.0]
    }

    /// The in-plane direction across the axis as a 3-vector.
    pub fn across3(&self) -> [f64; 3] {
        [-self.axis[1], self.axis[0], 0.0]
    }

    /// The component of a sheet point along the axis.
    pub fn along(&self, p: [f64; 3]) -> f64 {
        p[0] * self.axis[0] + p[1] * self.axis[1]
    }

    /// The component of a sheet point across the axis.
    pub fn across(&self, p: [f64; 3]) -> f64 {
        -p[0] * self.axis[1] + p[1] * self.axis[0]
    }
}

/// A triangle mesh with its reference (flat) configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Reference positions, mm.
    pub nodes: Vec<[f64; 3]>,
    pub tris: Vec<Tri>,
    pub sets: NodeSets,
    /// Grid size of structured meshes (cells along x and y), for reports.
    pub cells: (usize, usize),
}

impl Mesh {
    /// The two-face pillow of an `l` x `w` mm sheet with cells of about `h` mm. `texture` is the
    /// texture zone, the sheet inside the seal band: the inflating chamber. Triangles whose centroid
    /// lies inside `valve` are bare.
    ///
    /// The seal band (the sheet outside `texture`, as wide as `texture.x0`) is where the two faces
    /// are welded together: rows of cells all round, as many as make them no wider than `h`, meshed
    /// once ([`Zone::Seal`]), flat between the faces, not pressurised; the faces meet it at the
    /// chamber's edge. A band narrower than a quarter of a cell is no band: the faces then meet at
    /// the sheet's outline. The band's rows refine with the mesh: a band of one row whatever the
    /// mesh, with no interior vertex for its rotation-free bending to bend at, left the 5 mm
    /// band's helix 5 % below CalculiX's height at every mesh (BENCHMARKS.md, "Code verification
    /// of the twist").
    pub fn pillow(l: f64, w: f64, h: f64, texture: &RectMm, valve: Option<RectMm>) -> Mesh {
        Mesh::pillow_with(l, w, h, texture, valve, Diagonals::UnionJack)
    }

    /// [`Mesh::pillow`] with each face's cells split by its `diagonals`.
    pub fn pillow_with(
        l: f64,
        w: f64,
        h: f64,
        texture: &RectMm,
        valve: Option<RectMm>,
        diagonals: impl Into<FaceDiagonals>,
    ) -> Mesh {
        let diagonals: FaceDiagonals = diagonals.into();
        let even = |n: f64| ((n / 2.0).round() as usize * 2).max(2);
        let seal = seal_band_mm(l, w, texture);
        let fin = seal_band_meshed(seal, h);
        // rows of cells across the seal band: cells no wider than the chamber's
        let band = if fin { ((seal / h) - 1e-9).ceil().max(1.0) as usize } else { 0 };
        // grid lines: the chamber uniform, the seal band `band` cells wide on each side
        let lines = |len: f64| -> Vec<f64> {
            if fin {
                let n = even((len - 2.0 * seal) / h);
                let d = (len - 2.0 * seal) / n as f64;
                let b = seal / band as f64;
                (0..band)
                    .map(|k| k as f64 * b)
                    .chain((0..=n).map(|i| seal + i as f64 * d))
                    .chain((1..=band).map(|k| if k == band { len } else { len - seal + k as f64 * b }))
                    .collect()
            } else {
                let n = even(len / h);
                (0..=n).map(|i| i as f64 * len / n as f64).collect()
            }
        };
        let (xs, ys) = (lines(l), lines(w));
        let (nx, ny) = (xs.len() - 1, ys.len() - 1);
        let mut nodes = Vec::new();
        for &y in &ys {
            for &x in &xs {
                nodes.push([x, y, 0.0]);
            }
        }
        let top = |i: usize, j: usize| j * (nx + 1) + i;
        // the chamber's interior grid nodes: one node per face; the rest (outline, seal band and
        // the chamber's edge) are shared
        let interior = |i: usize, j: usize| i > band && j > band && i < nx - band && j < ny - band;
        let mut bottom_index = vec![usize::MAX; (nx + 1) * (ny + 1)];
        for j in 0..=ny {
            for i in 0..=nx {
                bottom_index[top(i, j)] = if interior(i, j) {
                    nodes.push([xs[i], ys[j], 0.0]);
                    nodes.len() - 1
                } else {
                    top(i, j)
                };
            }
        }
        let bottom = |i: usize, j: usize| bottom_index[top(i, j)];
        let seal_cell = |i: usize, j: usize| fin && (i < band || j < band || i + band >= nx || j + band >= ny);
        let zone_of = |c: (f64, f64)| zone_at(texture, valve, c.0, c.1);
        let mut tris = Vec::new();
        // the chamber's first and last cells each way (inside the seal band's ring)
        let edge_cell = |i: usize, n: usize| i == band || i + band + 1 == n;
        let cell_pair = |i: usize, j: usize, id: &dyn Fn(usize, usize) -> usize, face: Face| {
            let (p00, p10, p11, p01) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            // away from the centre, except in the chamber's corner cells, whose diagonal runs from
            // the corner (away from it, the corner triangle would have its three nodes on the seam,
            // shared by both faces)
            let corner = edge_cell(i, nx) && edge_cell(j, ny);
            let diag = rising_diagonal(i, j, nx, ny, corner, diagonals.of(face));
            if diag { [[p00, p10, p11], [p00, p11, p01]] } else { [[p00, p10, p01], [p10, p11, p01]] }
        };
        for face in Face::BOTH {
            let id = |i: usize, j: usize| if face == Face::Top { top(i, j) } else { bottom(i, j) };
            for j in 0..ny {
                for i in 0..nx {
                    if seal_cell(i, j) {
                        continue;
                    }
                    for t in cell_pair(i, j, &id, face) {
                        let c = (
                            (nodes[t[0]][0] + nodes[t[1]][0] + nodes[t[2]][0]) / 3.0,
                            (nodes[t[0]][1] + nodes[t[1]][1] + nodes[t[2]][1]) / 3.0,
                        );
                        let n = if face == Face::Top { t } else { [t[0], t[2], t[1]] };
                        tris.push(Tri { n, face, zone: zone_of(c) });
                    }
                }
            }
        }
        for j in 0..ny {
            for i in 0..nx {
                if seal_cell(i, j) {
                    for n in cell_pair(i, j, &top, Face::Top) {
                        tris.push(Tri { n, face: Face::Top, zone: Zone::Seal });
                    }
                }
            }
        }
        let sets = NodeSets {
            start_edge: (0..=ny).map(|j| top(0, j)).collect(),
            end_edge: (0..=ny).map(|j| top(nx, j)).collect(),
            near_edge: (0..=nx).map(|i| top(i, 0)).collect(),
            far_edge: (0..=nx).map(|i| top(i, ny)).collect(),
            centre_top: (0..=nx).map(|i| top(i, ny / 2)).collect(),
            centre_bottom: (0..=nx).map(|i| bottom(i, ny / 2)).collect(),
            frame: Frame::default(),
        };
        Mesh { nodes, tris, sets, cells: (nx, ny) }
    }

    /// A single flat face (a plate) of `l` x `w` mm, `nx` x `ny` cells (union jack), normals +z.
    pub fn plate(l: f64, w: f64, nx: usize, ny: usize) -> Mesh {
        let mut nodes = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push([i as f64 * l / nx as f64, j as f64 * w / ny as f64, 0.0]);
            }
        }
        let id = |i: usize, j: usize| j * (nx + 1) + i;
        let mut tris = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let (p00, p10, p11, p01) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                let corner = (i == 0 || i + 1 == nx) && (j == 0 || j + 1 == ny);
                let diag = rising_diagonal(i, j, nx, ny, corner, Diagonals::UnionJack);
                let pair = if diag { [[p00, p10, p11], [p00, p11, p01]] } else { [[p00, p10, p01], [p10, p11, p01]] };
                for n in pair {
                    tris.push(Tri { n, face: Face::Top, zone: Zone::Texture });
                }
            }
        }
        let sets = NodeSets {
            start_edge: (0..=ny).map(|j| id(0, j)).collect(),
            end_edge: (0..=ny).map(|j| id(nx, j)).collect(),
            near_edge: (0..=nx).map(|i| id(i, 0)).collect(),
            far_edge: (0..=nx).map(|i| id(i, ny)).collect(),
            centre_top: (0..=nx).map(|i| id(i, ny / 2)).collect(),
            centre_bottom: Vec::new(),
            frame: Frame::default(),
        };
        Mesh { nodes, tris, sets, cells: (nx, ny) }
    }

    /// A disk of radius `r` from concentric rings (`rings` rings, 6 k nodes on ring k), normals
    /// +z; `near_edge` holds the rim.
    pub fn disk(r: f64, rings: usize) -> Mesh {
        let mut nodes = vec![[0.0, 0.0, 0.0]];
        let mut ring_start = vec![0usize];
        for k in 1..=rings {
            ring_start.push(nodes.len());
            let n = 6 * k;
            for m in 0..n {
                let t = std::f64::consts::TAU * m as f64 / n as f64;
                let rr = r * k as f64 / rings as f64;
                nodes.push([rr * t.cos(), rr * t.sin(), 0.0]);
            }
        }
        let ring = |k: usize, m: usize| if k == 0 { 0 } else { ring_start[k] + m % (6 * k) };
        let mut tris = Vec::new();
        for k in 1..=rings {
            // between ring k-1 (6(k-1) nodes) and ring k (6k nodes), sextant by sextant
            for s in 0..6 {
                for m in 0..k {
                    let outer = s * k + m;
                    let inner = s * (k - 1) + m;
                    tris.push(Tri {
                        n: [ring(k - 1, inner), ring(k, outer), ring(k, outer + 1)],
                        face: Face::Top,
                        zone: Zone::Texture,
                    });
                    if m + 1 < k {
                        tris.push(Tri {
                            n: [ring(k - 1, inner), ring(k, outer + 1), ring(k - 1, inner + 1)],
                            face: Face::Top,
                            zone: Zone::Texture,
                        });
                    }
                }
            }
        }
        let sets = NodeSets { near_edge: (0..6 * rings).map(|m| ring(rings, m)).collect(), ..Default::default() };
        Mesh { nodes, tris, sets, cells: (rings, rings) }
    }

    /// Gives every triangle the zone of its centroid ([`zone_at`]): after [`Mesh::bisect`], whose
    /// children inherit their parent's zone, so that refinement resolves the texture zone's edge
    /// too.
    pub fn assign_zones(&mut self, texture: &RectMm, valve: Option<RectMm>) {
        self.assign_zones_by(&|x, y| zone_at(texture, valve, x, y));
    }

    /// [`Mesh::assign_zones`] by any rule for the zone of a chamber point.
    pub fn assign_zones_by(&mut self, zone_of: &dyn Fn(f64, f64) -> Zone) {
        for i in 0..self.tris.len() {
            if self.tris[i].zone == Zone::Seal {
                continue;
            }
            let c = self.tris[i].n.map(|k| self.nodes[k]);
            let (x, y) = ((c[0][0] + c[1][0] + c[2][0]) / 3.0, (c[0][1] + c[1][1] + c[2][1]) / 3.0);
            self.tris[i].zone = zone_of(x, y);
        }
    }

    /// Which face each node belongs to: `Some(face)` for a node of one face's triangles only,
    /// `None` for a seam node (in triangles of both faces) or an unused one.
    pub fn node_faces(&self) -> Vec<Option<Face>> {
        let mut seen = vec![(false, false); self.nodes.len()];
        for t in &self.tris {
            for &k in &t.n {
                // the welded seal band belongs to both faces
                if t.face == Face::Top || t.zone == Zone::Seal {
                    seen[k].0 = true;
                }
                if t.face == Face::Bottom || t.zone == Zone::Seal {
                    seen[k].1 = true;
                }
            }
        }
        seen.into_iter()
            .map(|s| match s {
                (true, false) => Some(Face::Top),
                (false, true) => Some(Face::Bottom),
                _ => None,
            })
            .collect()
    }

    /// The shortest edge of triangle `t` in the reference plane, mm.
    pub fn shortest_edge(&self, t: &Tri) -> f64 {
        (0..3).map(|k| self.edge_length(t.n[k], t.n[(k + 1) % 3])).fold(f64::INFINITY, f64::min)
    }

    fn edge_length(&self, a: usize, b: usize) -> f64 {
        let (p, q) = (self.nodes[a], self.nodes[b]);
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
    }

    /// The longest edge of a triangle as a sorted node pair (ties broken by the node numbers, so
    /// that the choice is the same from either side of an edge and from run to run).
    fn longest_edge(&self, n: [usize; 3]) -> (usize, usize) {
        let key = |k: usize| {
            let (a, b) = (n[k], n[(k + 1) % 3]);
            (self.edge_length(a, b), a.min(b), a.max(b))
        };
        let best = (0..3).map(key).max_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
        let (_, a, b) = best.unwrap_or((0.0, n[0], n[1]));
        (a, b)
    }

    /// One round of conforming longest-edge bisection: every triangle with `marked[t]` is split
    /// at least once, and its neighbours as far as conformity needs. Children keep their parent's
    /// face, zone and orientation; new nodes (edge midpoints) are appended in a fixed order.
    pub fn bisect(&self, marked: &[bool]) -> Mesh {
        use std::collections::{BTreeMap, BTreeSet};
        let edges_of = |n: [usize; 3]| (0..3).map(move |k| (n[k].min(n[(k + 1) % 3]), n[k].max(n[(k + 1) % 3])));
        let longest: Vec<(usize, usize)> = self.tris.iter().map(|t| self.longest_edge(t.n)).collect();
        let mut split: BTreeSet<(usize, usize)> = self
            .tris
            .iter()
            .enumerate()
            .filter(|&(i, _)| marked.get(i) == Some(&true))
            .map(|(i, _)| longest[i])
            .collect();
        // closure: a triangle with any split edge splits its longest one
        loop {
            let before = split.len();
            for (i, t) in self.tris.iter().enumerate() {
                if !split.contains(&longest[i]) && edges_of(t.n).any(|e| split.contains(&e)) {
                    split.insert(longest[i]);
                }
            }
            if split.len() == before {
                break;
            }
        }
        let mut nodes = self.nodes.clone();
        let mut mid: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        for &(a, b) in &split {
            let (p, q) = (self.nodes[a], self.nodes[b]);
            nodes.push([0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]), 0.5 * (p[2] + q[2])]);
            mid.insert((a, b), nodes.len() - 1);
        }
        let mut tris = Vec::with_capacity(self.tris.len() + 3 * split.len());
        let mut stack = Vec::new();
        for t in &self.tris {
            stack.push(t.n);
            while let Some(n) = stack.pop() {
                // the longest of this (sub)triangle's split edges; new edges are never split
                let cut = (0..3)
                    .filter(|&k| mid.contains_key(&(n[k].min(n[(k + 1) % 3]), n[k].max(n[(k + 1) % 3]))))
                    .max_by(|&i, &j| {
                        let len = |k: usize| {
                            let (p, q) = (nodes[n[k]], nodes[n[(k + 1) % 3]]);
                            (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)
                        };
                        len(i).total_cmp(&len(j)).then(j.cmp(&i))
                    });
                match cut {
                    None => tris.push(Tri { n, ..*t }),
                    Some(k) => {
                        let (a, b, c) = (n[k], n[(k + 1) % 3], n[(k + 2) % 3]);
                        let m = mid[&(a.min(b), a.max(b))];
                        stack.push([m, b, c]);
                        stack.push([a, m, c]);
                    }
                }
            }
        }
        Mesh { nodes, tris, sets: self.sets.clone(), cells: self.cells }
    }

    /// Signed area of triangle `t` in the reference (xy) plane.
    pub fn ref_area(&self, t: &Tri) -> f64 {
        let [a, b, c] = t.n.map(|k| self.nodes[k]);
        0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rising_and_falling_diagonals_follow_the_fibres_and_keep_the_half_turn() {
        let z = RectMm { x0: 5.0, y0: 5.0, x1: 95.0, y1: 25.0 };
        for d in [Diagonals::Rising, Diagonals::Falling] {
            let m = Mesh::pillow_with(100.0, 30.0, 5.0, &z, None, d);
            assert_closed_and_oriented(&m);
            assert_eq!(m.tris.len(), Mesh::pillow(100.0, 30.0, 5.0, &z, None).tris.len());
            let seam = |k: usize| {
                let p = m.nodes[k];
                (p[0] - 5.0).abs() < 1e-9
                    || (p[0] - 95.0).abs() < 1e-9
                    || (p[1] - 5.0).abs() < 1e-9
                    || (p[1] - 25.0).abs() < 1e-9
            };
            let (mut along, mut chamber) = (0, 0);
            for t in m.tris.iter().filter(|t| t.zone != Zone::Seal) {
                chamber += 1;
                // no chamber triangle has its three nodes on the seam (the corner cells' rule)
                assert!(!t.n.iter().all(|&k| seam(k)), "{d:?}: {:?}", t.n.map(|k| m.nodes[k]));
                // the triangle's diagonal edge runs at +45 (rising) or -45 degrees (falling)
                let sign = if d == Diagonals::Rising { 1.0 } else { -1.0 };
                along += usize::from((0..3).any(|e| {
                    let (a, b) = (m.nodes[t.n[e]], m.nodes[t.n[(e + 1) % 3]]);
                    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                    dx.abs() > 1e-9 && (dy / dx - sign).abs() < 1e-9
                }));
            }
            // every chamber triangle but those of the two corner cells against the diagonals
            assert_eq!(along, chamber - 8, "{d:?}");
            // symmetric under the half turn about the sheet's centre, as a +-45 degree composite is
            let key = |t: &Tri, turn: bool| {
                let mut c: Vec<(i64, i64)> =
                    t.n.iter()
                        .map(|&k| {
                            let [x, y, _] = m.nodes[k];
                            let (x, y) = if turn { (100.0 - x, 30.0 - y) } else { (x, y) };
                            ((x * 1e6).round() as i64, (y * 1e6).round() as i64)
                        })
                        .collect();
                c.sort();
                (t.face == Face::Top, c)
            };
            let all: std::collections::HashSet<_> = m.tris.iter().map(|t| key(t, false)).collect();
            assert!(m.tris.iter().all(|t| all.contains(&key(t, true))), "{d:?}: the half turn");
        }
    }

    #[test]
    fn each_face_can_follow_its_own_fibres() {
        // a +-45 degree helix: the top face's diagonals rising, the bottom face's falling
        let z = RectMm { x0: 5.0, y0: 5.0, x1: 95.0, y1: 25.0 };
        let helix = FaceDiagonals { top: Diagonals::Rising, bottom: Diagonals::Falling };
        let m = Mesh::pillow_with(100.0, 30.0, 5.0, &z, None, helix);
        assert_closed_and_oriented(&m);
        let slope = |t: &Tri, sign: f64| {
            (0..3).any(|e| {
                let (a, b) = (m.nodes[t.n[e]], m.nodes[t.n[(e + 1) % 3]]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                dx.abs() > 1e-9 && (dy / dx - sign).abs() < 1e-9
            })
        };
        for (face, sign) in [(Face::Top, 1.0), (Face::Bottom, -1.0)] {
            let chamber: Vec<&Tri> = m.tris.iter().filter(|t| t.face == face && t.zone != Zone::Seal).collect();
            let along = chamber.iter().filter(|t| slope(t, sign)).count();
            // every triangle but those of the two corner cells against the face's diagonals
            assert_eq!(along, chamber.len() - 4, "{face:?}");
        }
        // the seal band, meshed once, is the top face's; each face is the single-rule mesh's face
        let faces = |m: &Mesh, f: Face| m.tris.iter().filter(|t| t.face == f && t.zone != Zone::Seal).count();
        let rising = Mesh::pillow_with(100.0, 30.0, 5.0, &z, None, Diagonals::Rising);
        assert_eq!(m.tris.len(), rising.tris.len());
        assert_eq!(faces(&m, Face::Bottom), faces(&rising, Face::Bottom));
        // one name for both faces, a pair for two, and back
        let parse = |s: &str| toml::from_str::<std::collections::BTreeMap<String, FaceDiagonals>>(s).map(|m| m["d"]);
        assert_eq!(parse("d = \"rising\"").unwrap(), Diagonals::Rising.into());
        assert_eq!(parse("d = [\"rising\", \"falling\"]").unwrap(), helix);
        let e = parse("d = [\"rising\"]").unwrap_err().to_string();
        assert!(e.contains("a pair of them `[top, bottom]`"), "{e}");
        assert!(parse("d = \"diagonal\"").is_err());
        assert_eq!(serde_json::to_string(&helix).unwrap(), "[\"rising\",\"falling\"]");
        assert_eq!(serde_json::to_string(&FaceDiagonals::from(Diagonals::Falling)).unwrap(), "\"falling\"");
        assert_eq!(helix.name(), "rising / falling");
    }

    #[test]
    fn the_seal_band_is_meshed_in_rows_no_wider_than_the_cells() {
        let z = RectMm { x0: 5.0, y0: 5.0, x1: 75.0, y1: 35.0 };
        for (h, rows) in [(5.0, 1), (2.5, 2), (1.25, 4), (2.0, 3)] {
            let m = Mesh::pillow(80.0, 40.0, h, &z, None);
            let (nx, ny) = m.cells;
            // the band's grid lines: `rows` even cells across it on each side
            let xs: Vec<f64> = (0..=nx).map(|i| m.nodes[i][0]).collect();
            let band: Vec<f64> = xs.iter().copied().filter(|&x| x < 5.0 - 1e-9).collect();
            assert_eq!(band.len(), rows, "h = {h}: {xs:?}");
            for (k, x) in band.iter().enumerate() {
                assert!((x - 5.0 * k as f64 / rows as f64).abs() < 1e-9, "{xs:?}");
            }
            assert!(xs.iter().filter(|&&x| x > 75.0 + 1e-9).count() == rows && xs[nx] == 80.0);
            let seal: Vec<&Tri> = m.tris.iter().filter(|t| t.zone == Zone::Seal).collect();
            let area: f64 = seal.iter().map(|t| m.ref_area(t)).sum();
            assert!((area - (80.0 * 40.0 - 70.0 * 30.0)).abs() < 1e-9, "{area}");
            // every band triangle lies in the band, and each face's chamber inside the seam
            for t in &m.tris {
                let c = [0, 1].map(|a| t.n.iter().map(|&k| m.nodes[k][a]).sum::<f64>() / 3.0);
                let inside = c[0] > 5.0 && c[0] < 75.0 && c[1] > 5.0 && c[1] < 35.0;
                assert_eq!(inside, t.zone != Zone::Seal, "h = {h}: {c:?}");
            }
            // the cells: the chamber's and the band's rows on both sides
            let chamber = |len: f64| ((len / h / 2.0).round() as usize * 2).max(2);
            assert_eq!((nx, ny), (chamber(70.0) + 2 * rows, chamber(30.0) + 2 * rows));
            assert_closed_and_oriented(&m);
        }
    }

    #[test]
    fn pillow_shares_the_seam_and_is_symmetric() {
        let z = RectMm { x0: 5.0, y0: 5.0, x1: 95.0, y1: 25.0 };
        let m = Mesh::pillow(100.0, 30.0, 5.0, &z, None);
        let (nx, ny) = m.cells;
        // the chamber's 18 x 4 cells and the seal band's row of cells all round
        assert_eq!((nx, ny), (20, 6));
        assert_eq!(m.nodes.len(), (nx + 1) * (ny + 1) + 17 * 3);
        let seal = m.tris.iter().filter(|t| t.zone == Zone::Seal).count();
        assert_eq!(seal, 2 * (nx * ny - 18 * 4));
        assert_eq!(m.tris.len(), 4 * 18 * 4 + seal);
        // orientation: top areas positive, bottom negative; the faces cover the chamber, the
        // seal band is meshed once
        let area =
            |f: Face, z: Zone| m.tris.iter().filter(|t| t.face == f && t.zone == z).map(|t| m.ref_area(t)).sum::<f64>();
        let chamber = |f: Face| area(f, Zone::Texture) + area(f, Zone::Bare);
        assert!((chamber(Face::Top) - 1800.0).abs() < 1e-9 && (chamber(Face::Bottom) + 1800.0).abs() < 1e-9);
        assert!((area(Face::Top, Zone::Seal) - 1200.0).abs() < 1e-9);
        // the pressurised faces close: every edge in exactly two of them
        assert_closed_and_oriented(&m);
        // the seal band's nodes belong to both faces; the chamber's interior nodes to one
        let faces = m.node_faces();
        for (k, p) in m.nodes.iter().enumerate() {
            let inside = p[0] > 5.0 + 1e-9 && p[0] < 95.0 - 1e-9 && p[1] > 5.0 + 1e-9 && p[1] < 25.0 - 1e-9;
            assert_eq!(faces[k].is_some(), inside, "node {k} at {p:?}");
        }
        // mirror symmetry of the mesh about x = L/2: every triangle has its mirror image
        let key = |t: &Tri, mirror: bool| {
            let mut c: Vec<(i64, i64)> =
                t.n.iter()
                    .map(|&k| {
                        let x = if mirror { 100.0 - m.nodes[k][0] } else { m.nodes[k][0] };
                        ((x * 1e6).round() as i64, (m.nodes[k][1] * 1e6).round() as i64)
                    })
                    .collect();
            c.sort();
            (t.face == Face::Top, c)
        };
        let all: std::collections::HashSet<_> = m.tris.iter().map(|t| key(t, false)).collect();
        assert!(m.tris.iter().all(|t| all.contains(&key(t, true))), "the mesh is mirror-symmetric");
        assert!(m.tris.iter().any(|t| t.zone == Zone::Texture));
        // the diagonals run away from the centre: no interior node of a face has more than six
        // triangles (the crossing of the centre lines has four) but the four next to the
        // chamber's corners (seven)
        let mut around = vec![0usize; m.nodes.len()];
        for t in m.tris.iter().filter(|t| t.face == Face::Top && t.zone != Zone::Seal) {
            for &k in &t.n {
                around[k] += 1;
            }
        }
        let at =
            |x: f64, y: f64| m.nodes.iter().position(|p| (p[0] - x).abs() < 1e-9 && (p[1] - y).abs() < 1e-9).unwrap();
        assert_eq!(around[at(50.0, 15.0)], 4);
        let (dx, dy) = (90.0 / 18.0, 20.0 / 4.0);
        let sevens =
            [at(5.0 + dx, 5.0 + dy), at(95.0 - dx, 5.0 + dy), at(5.0 + dx, 25.0 - dy), at(95.0 - dx, 25.0 - dy)];
        for (k, &n) in around.iter().enumerate() {
            assert!(n <= 6 || (n == 7 && sevens.contains(&k)), "node {k} at {:?}: {n} triangles", m.nodes[k]);
        }
        // a seal band narrower than a quarter of a cell is none: the faces meet at the outline
        let thin = Mesh::pillow(100.0, 30.0, 5.0, &RectMm { x0: 0.1, y0: 0.1, x1: 99.9, y1: 29.9 }, None);
        assert!(thin.tris.iter().all(|t| t.zone != Zone::Seal) && thin.cells == (20, 6));
        assert_closed_and_oriented(&thin);
    }

    /// Every edge of a closed pillow is in exactly two triangles, and the two use it in opposite
    /// directions (consistent orientation, no hanging node).
    fn assert_closed_and_oriented(m: &Mesh) {
        use std::collections::HashMap;
        let mut count: HashMap<(usize, usize), i32> = HashMap::new();
        for t in m.tris.iter().filter(|t| t.zone != Zone::Seal) {
            for k in 0..3 {
                *count.entry((t.n[k], t.n[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &c) in &count {
            assert_eq!(c, 1, "edge {a}-{b} used {c} times in one direction");
            assert_eq!(count.get(&(b, a)), Some(&1), "edge {a}-{b} has no opposite use: a hanging node");
        }
    }

    #[test]
    fn bisection_refines_conformingly_and_keeps_the_triangles_similar() {
        let z = RectMm { x0: 5.0, y0: 5.0, x1: 55.0, y1: 15.0 };
        let mut m = Mesh::pillow(60.0, 20.0, 5.0, &z, Some(RectMm { x0: 50.0, y0: 5.0, x1: 55.0, y1: 15.0 }));
        let (nodes0, sets0) = (m.nodes.clone(), m.sets.clone());
        let area = |m: &Mesh, f: Face| m.tris.iter().filter(|t| t.face == f).map(|t| m.ref_area(t)).sum::<f64>();
        let bare = |m: &Mesh| m.tris.iter().filter(|t| t.zone == Zone::Bare).map(|t| m.ref_area(t).abs()).sum::<f64>();
        let bare0 = bare(&m);
        for round in 0..6 {
            // refine near a diagonal line on the top face, and one seam corner region on both
            let marked: Vec<bool> = m
                .tris
                .iter()
                .map(|t| {
                    let c = t.n.map(|k| m.nodes[k]);
                    let (x, y) = ((c[0][0] + c[1][0] + c[2][0]) / 3.0, (c[0][1] + c[1][1] + c[2][1]) / 3.0);
                    (t.face == Face::Top && (x - 2.0 * y - 10.0).abs() < 3.0) || (x < 3.0 && y < 3.0)
                })
                .collect();
            let before = m.tris.len();
            m = m.bisect(&marked);
            assert!(m.tris.len() > before, "round {round} refined nothing");
            assert_closed_and_oriented(&m);
            assert!((area(&m, Face::Top) - 1200.0).abs() < 1e-9 && (area(&m, Face::Bottom) + 500.0).abs() < 1e-9);
            assert!((bare(&m) - bare0).abs() < 1e-9, "zones are inherited");
            // right isosceles triangles stay right isosceles: the smallest angle is 45 degrees
            for t in &m.tris {
                let p = t.n.map(|k| m.nodes[k]);
                let l: Vec<f64> = (0..3)
                    .map(|k| ((p[k][0] - p[(k + 1) % 3][0]).powi(2) + (p[k][1] - p[(k + 1) % 3][1]).powi(2)).sqrt())
                    .collect();
                let (lo, hi) = (l.iter().cloned().fold(f64::INFINITY, f64::min), l.iter().cloned().fold(0.0, f64::max));
                assert!((hi / lo - std::f64::consts::SQRT_2).abs() < 1e-9, "{l:?}");
            }
        }
        // the base nodes and the named sets are kept; the refined corner added seam nodes,
        // which belong to both faces
        assert_eq!(&m.nodes[..nodes0.len()], &nodes0[..]);
        assert_eq!(m.sets, sets0);
        let faces = m.node_faces();
        let seam_new = (nodes0.len()..m.nodes.len()).filter(|&k| m.nodes[k][0] == 0.0 || m.nodes[k][1] == 0.0);
        let mut any = false;
        for k in seam_new {
            any = true;
            assert_eq!(faces[k], None, "node {k} on the outline is a seam node");
        }
        assert!(any, "the corner region's seam edges were split");
        assert!(m.shortest_edge(&m.tris[m.tris.len() / 2]) > 0.0);
        // children take the zone of their own centroid: the texture zone's edge is resolved as
        // the mesh is refined (here a zone whose edges fall inside the 5 mm cells): at every
        // round the triangles given the wrong zone make a strip along the zone's edge (both
        // faces) narrower than half a cell, and after six rounds (cells of 0.6 mm) it is a third
        // of the first rounds' worst (inherited zones would keep the first assignment's error)
        let z2 = RectMm { x0: 7.3, y0: 7.1, x1: 52.9, y1: 12.7 };
        let mut r = Mesh::pillow(60.0, 20.0, 5.0, &RectMm { x0: 0.5, y0: 0.5, x1: 59.5, y1: 19.5 }, None);
        r.assign_zones(&z2, None);
        let exact = 2.0 * (1200.0 - 45.6 * 5.6);
        let perimeter = 2.0 * 2.0 * (45.6 + 5.6);
        let mut errors = Vec::new();
        for round in 0..6 {
            r = r.bisect(&vec![true; r.tris.len()]);
            r.assign_zones(&z2, None);
            let h = (2.0 * 2400.0 / r.tris.len() as f64).sqrt();
            let error = (bare(&r) - exact).abs();
            assert!(error < 0.5 * h * perimeter, "round {round}: {error} mm^2 with cells of {h} mm");
            errors.push(error);
        }
        assert!(errors[5] < errors[0].max(errors[1]) / 3.0, "{errors:?}");
        // identical inputs, identical meshes
        let again = Mesh::pillow(60.0, 20.0, 5.0, &z, None);
        assert_eq!(again.bisect(&vec![true; again.tris.len()]), again.bisect(&vec![true; again.tris.len()]));
    }

    #[test]
    fn disk_tiles_the_circle() {
        let m = Mesh::disk(10.0, 8);
        let a: f64 = m.tris.iter().map(|t| m.ref_area(t)).sum();
        let exact = std::f64::consts::PI * 100.0;
        assert!(a > 0.98 * exact && a < exact);
        assert!(m.tris.iter().all(|t| m.ref_area(t) > 0.0));
        assert_eq!(m.sets.near_edge.len(), 48);
    }
}
