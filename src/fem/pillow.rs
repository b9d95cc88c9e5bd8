//! The pillow model of a design: mesh, per-triangle material, boundary conditions and start.
//!
//! Materials (the [`crate::material`] law, the shell thickness being the soft base's `t_m`):
//! * the stiff phase is the laminate of patch and base, `E_s = (E_f t_f + E_m t_m) / t_m`, so
//!   that its membrane stiffness `E_s t_m` is the laminate's;
//! * a **continuous** face (the optimiser's view) is the homogenised composite of the stiff phase
//!   and the base at the texture's stiff fraction, rotated by the orientation tensor at each
//!   triangle's centroid (eq 7);
//! * a **texture** face (the design as fabricated) is stiff inside the texture's outline (the
//!   level set the CAM stage cuts, [`level`]): a triangle is the stiff or the soft phase, or,
//!   where the outline crosses it, the laminate of the two along the outline's direction with
//!   the stiff share of the triangle's area (the outline sampled at 16 points per triangle), so
//!   that the stiff area does not jump with the mesh and a half-covered triangle is not as stiff
//!   as the patch across the edge;
//! * seal band, valve zone and bare faces are the soft base.

use serde::{Deserialize, Serialize};

use crate::field::{Face, FaceField, Tensor2};
use crate::geom::RectMm;
use crate::material::{CompositeLaw, MaterialPair, Q3, isotropic_bending, isotropic_q, laminate_q, laminate_rigidity};
use crate::mesh::{Mesh, Zone};
use crate::outline::SheetShape;
use crate::pattern::FacePattern;

use super::{Model, Section, SolveError};

/// What one face is made of.
#[derive(Debug, Clone)]
pub enum FaceDesign<'a> {
    /// Homogenised composite along an orientation field, stiff fraction `vf`.
    Continuous { field: &'a FaceField, vf: f64 },
    /// Stiff where the binarised pattern is stiff.
    Texture(&'a FacePattern),
    /// Soft base only.
    Bare,
}

/// How the pillow is held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Boundary {
    /// Free, with the rigid motions removed by a statically determinate 3-2-1 support at three
    /// seam corners.
    Free,
    /// The start clamped over `length_mm` (both faces): the end x = 0 of a sheet of length and
    /// width, or what lies within `length_mm` of an outline's valve edge
    /// ([`crate::mesh::Frame::clamp_edge`]).
    ClampedStart { length_mm: f64 },
}

/// The physics of the faces ([`Section`]s): which membrane law and which bending stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ShellModel {
    /// The faces as fabrics: a tension-field membrane (compression wrinkles the sheet instead of
    /// loading it) and each material's bending rigidity ([`fabric_bending`]). The default.
    #[default]
    Fabric,
    /// The thin shells CalculiX's S6 and S8R elements solve: full membrane stiffness in
    /// compression and the anisotropic plate bending `D = t^3 / 12 Q` of the rotated material,
    /// so that the implementation can be verified against an independent code on identical
    /// equations. A shell carries compression until it buckles, so a pillow of it can have
    /// several equilibria: a warm-started and a load-stepped solve of one design may differ.
    Shell,
}

impl ShellModel {
    pub fn name(self) -> &'static str {
        match self {
            ShellModel::Fabric => "fabric",
            ShellModel::Shell => "shell",
        }
    }

    /// Whether the membrane is tension-field (relaxed).
    pub fn relaxed(self) -> bool {
        self == ShellModel::Fabric
    }
}

/// How the membrane carries the fibres' stretch ([`crate::fem::fibre`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Membrane {
    /// The fibre part of each triangle's law averaged at the nodes: linear triangles that do
    /// not lock where stiff fibres cross the mesh lines. Exact for the shell model's law; in the
    /// tension-field model the fibres and the rest of the sheet wrinkle separately, which is
    /// another (softer) relaxed law.
    NodalFibres,
    /// Each triangle's whole law on its own constant strain: locks where stiff fibres cross
    /// the mesh lines (BENCHMARKS.md, "Code verification in bending").
    Triangles,
}

impl Membrane {
    pub fn name(self) -> &'static str {
        match self {
            Membrane::NodalFibres => "nodal-fibres",
            Membrane::Triangles => "triangles",
        }
    }

    /// The model's default: nodal fibres for the shell model, triangles for the fabric model
    /// (whose tension-field law the split would change).
    pub fn default_for(model: ShellModel) -> Membrane {
        match model {
            ShellModel::Shell => Membrane::NodalFibres,
            ShellModel::Fabric => Membrane::Triangles,
        }
    }
}

/// Geometry and materials of a pillow.
#[derive(Debug, Clone)]
pub struct PillowSpec {
    pub length_mm: f64,
    pub width_mm: f64,
    pub mesh_size_mm: f64,
    pub zone: RectMm,
    pub valve: Option<RectMm>,
    pub materials: MaterialPair,
    pub boundary: Boundary,
    pub bending: bool,
    /// Membrane law and bending stiffness of the faces.
    pub model: ShellModel,
    /// How the membrane carries the fibres (None: the model's default, [`Membrane::default_for`]).
    pub membrane: Option<Membrane>,
    /// Refine textured faces along the texture's edges (stiff/soft interfaces, including where
    /// a patch meets the seal band) down to triangles of this size, mm ([`pillow_mesh`]). None:
    /// the uniform mesh of `mesh_size_mm`.
    pub texture_edge_mm: Option<f64>,
    /// A sheet of any outline (None: the rectangle of `length_mm` x `width_mm` and `zone`),
    /// meshed by [`crate::mesh::pillow_outline`].
    pub outline: Option<std::sync::Arc<SheetShape>>,
    /// How the rectangle's structured mesh splits its cells (an outline's mesh has no cells).
    pub diagonals: crate::mesh::FaceDiagonals,
}

impl PillowSpec {
    /// The membrane in use.
    pub fn membrane(&self) -> Membrane {
        self.membrane.unwrap_or(Membrane::default_for(self.model))
    }

    /// The actuator's length, the objectives' length scale: the axis from the valve to the tip
    /// on an outline sheet ([`crate::outline::axis`]), the sheet's length on a rectangle (and
    /// on an outline without an axis, which the shell model refuses before it gets here).
    pub fn actuator_length_mm(&self) -> f64 {
        match self.outline.as_deref().map(|s| &s.axis) {
            Some(Ok(a)) => a.start.distance(a.tip),
            _ => self.length_mm,
        }
    }

    /// The zone of a chamber point.
    pub fn zone_at(&self, x: f64, y: f64) -> Zone {
        match &self.outline {
            Some(s) => {
                if s.in_zone(x, y) {
                    Zone::Texture
                } else {
                    Zone::Bare
                }
            }
            None => crate::mesh::zone_at(&self.zone, self.valve, x, y),
        }
    }

    /// The unrefined mesh of the sheet.
    pub fn base_mesh(&self) -> Result<Mesh, SolveError> {
        match &self.outline {
            None => Ok(Mesh::pillow_with(
                self.length_mm,
                self.width_mm,
                self.mesh_size_mm,
                &self.zone,
                self.valve,
                self.diagonals,
            )),
            Some(s) => {
                let chamber =
                    crate::mesh::seal_band_meshed(s.seal_band_mm, self.mesh_size_mm).then_some(&s.chamber.outer[..]);
                let a =
                    s.axis.as_ref().map_err(|e| SolveError::Model(format!("the sheet's outline has no axis: {e}")))?;
                let axis = crate::mesh::outline::OutlineAxis {
                    start: a.start,
                    tip: a.tip,
                    dir: a.dir,
                    clamp: s.valve.as_ref().map(|v| v.edge),
                };
                crate::mesh::pillow_outline(&s.outline, chamber, self.mesh_size_mm, &|x, y| self.zone_at(x, y), &axis)
                    .map_err(|e| SolveError::Model(format!("the sheet's outline cannot be meshed: {}", e.0)))
            }
        }
    }
}

/// The stiff phase's effective modulus in a shell of the base's thickness.
pub fn stiff_modulus(m: &MaterialPair) -> f64 {
    m.stiff_modulus()
}

fn centroid(mesh: &Mesh, n: [usize; 3]) -> (f64, f64) {
    let c = n.map(|k| mesh.nodes[k]);
    ((c[0][0] + c[1][0] + c[2][0]) / 3.0, (c[0][1] + c[1][1] + c[2][1]) / 3.0)
}

/// What a triangle is made of.
#[derive(Debug, Clone, PartialEq)]
pub enum ElementMaterial {
    /// An isotropic material: the soft base (`phi` 0), the stiff laminate of a textured face
    /// (`phi` 1), or their area-weighted mixture with stiff share `phi`.
    Isotropic { e: f64, nu: f64, phi: f64 },
    /// The homogenised composite (eq 7 or the measured texture law) at orientation `a` and
    /// stiff fraction `vf`.
    Composite { law: CompositeLaw, a: Tensor2, vf: f64 },
    /// A textured triangle the texture's edge crosses: the laminate of the stiff phase (share
    /// `phi`) and the soft base with layers along `theta` (radians from x), stiffness `q`
    /// ([`crate::material::laminate_q`]).
    Laminate { phi: f64, theta: f64, q: Q3 },
}

impl ElementMaterial {
    /// Plane-stress stiffness.
    pub fn q(&self) -> Q3 {
        match self {
            ElementMaterial::Isotropic { e, nu, .. } => isotropic_q(*e, *nu),
            ElementMaterial::Composite { law, a, .. } => law.q(a),
            ElementMaterial::Laminate { q, .. } => *q,
        }
    }
}

/// Which phases a triangle holds, for its bending stiffness ([`fabric_bending`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    Soft,
    Stiff,
    /// The homogenised composite at stiff fraction `vf`.
    Composite {
        vf: f64,
    },
    /// A texture's edge: the laminate of share `phi` of the stiff phase along direction `theta`.
    Laminate {
        phi: f64,
        theta: f64,
    },
}

/// The bending stiffness (N mm) of a triangle of `phase` as fabrics: the soft base's rigidity
/// and the patch bonded on it ([`crate::material::laminate_rigidity`]), each an isotropic plate
/// with its material's Poisson's ratio; a texture's edge triangle the laminate of the two along the
/// edge (the rule of [`laminate_q`]: curvature along the edge and moments across it continuous);
/// the homogenised composite the stiff fraction's mixture `vf D_s + (1 - vf) D_m`, independent of
/// the orientation (fabric rigidities are small beside the membrane's work, and this keeps the
/// optimiser's design free of a bending law the texture cannot follow).
pub fn fabric_bending(m: &MaterialPair, phase: Phase) -> Q3 {
    let ds = isotropic_bending(laminate_rigidity(&m.stiff, &m.soft), m.stiff.poisson_ratio);
    let dm = isotropic_bending(m.soft.rigidity(), m.soft.poisson_ratio);
    match phase {
        Phase::Soft => dm,
        Phase::Stiff => ds,
        Phase::Composite { vf } => {
            std::array::from_fn(|i| std::array::from_fn(|j| vf * ds[i][j] + (1.0 - vf) * dm[i][j]))
        }
        Phase::Laminate { phi, theta } => laminate_q(&ds, &dm, phi, theta),
    }
}

impl ElementMaterial {
    /// The phases of this material ([`Phase`]).
    pub fn phase(&self) -> Phase {
        match self {
            ElementMaterial::Isotropic { phi, .. } if *phi <= 0.0 => Phase::Soft,
            ElementMaterial::Isotropic { phi, .. } if *phi >= 1.0 => Phase::Stiff,
            ElementMaterial::Isotropic { phi, .. } => Phase::Composite { vf: *phi },
            ElementMaterial::Composite { vf, .. } => Phase::Composite { vf: *vf },
            ElementMaterial::Laminate { phi, theta, .. } => Phase::Laminate { phi: *phi, theta: *theta },
        }
    }
}

/// The material of a face design at the sheet point (x, y).
pub fn material_at(design: &FaceDesign, m: &MaterialPair, x: f64, y: f64, zone: Zone) -> ElementMaterial {
    let soft = ElementMaterial::Isotropic { e: m.soft.youngs_modulus_mpa, nu: m.soft.poisson_ratio, phi: 0.0 };
    if zone != Zone::Texture {
        return soft;
    }
    let es = stiff_modulus(m);
    match design {
        FaceDesign::Bare => soft,
        FaceDesign::Continuous { field, vf } => {
            ElementMaterial::Composite { law: m.law(*vf), a: field.at(x, y), vf: *vf }
        }
        FaceDesign::Texture(p) => {
            if stiff_at(p, x, y) {
                ElementMaterial::Isotropic { e: es, nu: m.stiff.poisson_ratio, phi: 1.0 }
            } else {
                soft
            }
        }
    }
}

/// The fabricated texture's level-set function at the sheet point (x, y): the pattern's smooth
/// field minus its threshold, interpolated bilinearly between cell centres (stiff where it is
/// positive). Its zero set is the outline the CAM stage traces and cuts (marching squares
/// interpolates the same field linearly along cell edges), not the cells' staircase: a mesh finer
/// than the pattern's grid would otherwise resolve the steps of the raster instead of the
/// patches' edges. None next to the valve zone (inactive cells), where the nearest cell decides.
fn level(p: &FacePattern, x: f64, y: f64) -> Option<f64> {
    let g = &p.grid;
    let at = |i: usize, j: usize| j * g.nx + i;
    // the four cell centres around (x, y), clamped at the zone's edge
    let s = ((x - g.x0) / g.hx - 0.5).clamp(0.0, (g.nx - 1) as f64);
    let t = ((y - g.y0) / g.hy - 0.5).clamp(0.0, (g.ny - 1) as f64);
    let (i0, j0) = ((s.floor() as usize).min(g.nx.saturating_sub(2)), (t.floor() as usize).min(g.ny.saturating_sub(2)));
    let (i1, j1) = ((i0 + 1).min(g.nx - 1), (j0 + 1).min(g.ny - 1));
    let corners = [at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1)];
    if corners.iter().any(|&k| p.active[k] == 0) {
        return None;
    }
    let (fs, ft) = (s - i0 as f64, t - j0 as f64);
    let u = |k: usize| f64::from(p.u[corners[k]]);
    let v = (1.0 - ft) * ((1.0 - fs) * u(0) + fs * u(1)) + ft * ((1.0 - fs) * u(2) + fs * u(3));
    Some(v - f64::from(p.threshold))
}

/// Whether the fabricated texture is stiff at the sheet point (x, y) (see [`level`]).
fn stiff_at(p: &FacePattern, x: f64, y: f64) -> bool {
    match level(p, x, y) {
        Some(v) => v > 0.0,
        None => {
            let g = &p.grid;
            let cell = |v: f64, v0: f64, h: f64, n: usize| (((v - v0) / h).floor().max(0.0) as usize).min(n - 1);
            let k = cell(y, g.y0, g.hy, g.ny) * g.nx + cell(x, g.x0, g.hx, g.nx);
            p.active[k] != 0 && p.stiff[k] != 0
        }
    }
}

/// The direction of the texture's edge at (x, y), radians from x: perpendicular to the level
/// set's gradient. None where the gradient vanishes or the valve zone is near.
fn edge_direction(p: &FacePattern, x: f64, y: f64) -> Option<f64> {
    let d = 0.25 * p.grid.hx.min(p.grid.hy);
    let gx = (level(p, x + d, y)? - level(p, x - d, y)?) / (2.0 * d);
    let gy = (level(p, x, y + d)? - level(p, x, y - d)?) / (2.0 * d);
    (gx.hypot(gy) > 1e-12).then(|| gy.atan2(gx) + std::f64::consts::FRAC_PI_2)
}

/// Sub-triangles per edge when a textured triangle is sampled.
pub const TEXTURE_SAMPLES_PER_EDGE: usize = 4;

/// The stiff share of a triangle of a textured face: the pattern sampled at the centroids of
/// the triangle's `n^2` equal sub-triangles (`n` = [`TEXTURE_SAMPLES_PER_EDGE`]).
pub fn texture_share(p: &FacePattern, corners: [[f64; 3]; 3]) -> f64 {
    let n = TEXTURE_SAMPLES_PER_EDGE;
    let at = |u: f64, v: f64| {
        let w = 1.0 - u - v;
        let c = |k: usize| w * corners[0][k] + u * corners[1][k] + v * corners[2][k];
        stiff_at(p, c(0), c(1))
    };
    let mut stiff = 0usize;
    for i in 0..n {
        for j in 0..n - i {
            let (fi, fj, nf) = (i as f64, j as f64, n as f64);
            stiff += usize::from(at((fi + 1.0 / 3.0) / nf, (fj + 1.0 / 3.0) / nf));
            if i + j + 1 < n {
                stiff += usize::from(at((fi + 2.0 / 3.0) / nf, (fj + 2.0 / 3.0) / nf));
            }
        }
    }
    stiff as f64 / (n * n) as f64
}

/// Every triangle's material, in mesh order. A textured triangle that the texture's edge crosses
/// is the laminate of the two phases with the edge's direction (its stiff share from
/// [`texture_share`], so that the stiff area converges with the mesh instead of jumping with the
/// centroid); where the edge's direction is undefined, the area-weighted mixture.
pub fn element_materials(
    mesh: &Mesh,
    spec: &PillowSpec,
    top: &FaceDesign,
    bottom: &FaceDesign,
) -> Vec<ElementMaterial> {
    let m = &spec.materials;
    mesh.tris
        .iter()
        .map(|tr| {
            let (x, y) = centroid(mesh, tr.n);
            let design = if tr.face == Face::Top { top } else { bottom };
            match design {
                FaceDesign::Texture(p) if tr.zone == Zone::Texture => {
                    let phi = texture_share(p, tr.n.map(|k| mesh.nodes[k]));
                    let (es, em) = (stiff_modulus(m), m.soft.youngs_modulus_mpa);
                    let (nus, num) = (m.stiff.poisson_ratio, m.soft.poisson_ratio);
                    if phi <= 0.0 || phi >= 1.0 {
                        return ElementMaterial::Isotropic {
                            e: if phi >= 1.0 { es } else { em },
                            nu: if phi >= 1.0 { nus } else { num },
                            phi: if phi >= 1.0 { 1.0 } else { 0.0 },
                        };
                    }
                    match edge_direction(p, x, y) {
                        Some(theta) => ElementMaterial::Laminate {
                            phi,
                            theta,
                            q: laminate_q(&isotropic_q(es, nus), &isotropic_q(em, num), phi, theta),
                        },
                        None => ElementMaterial::Isotropic {
                            e: phi * es + (1.0 - phi) * em,
                            nu: phi * nus + (1.0 - phi) * num,
                            phi,
                        },
                    }
                }
                _ => material_at(design, m, x, y, tr.zone),
            }
        })
        .collect()
}

/// Most refinement rounds [`pillow_mesh`] makes (each halves the marked triangles' area).
const MAX_REFINEMENT_ROUNDS: usize = 24;

/// The stiff share of every triangle as the design makes it: [`texture_share`] for textured
/// triangles, 0 for bare ones, NaN for a continuous design's (which has no interface).
pub fn phase_shares(mesh: &Mesh, top: &FaceDesign, bottom: &FaceDesign) -> Vec<f64> {
    mesh.tris
        .iter()
        .map(|tr| match (if tr.face == Face::Top { top } else { bottom }, tr.zone) {
            (_, Zone::Bare | Zone::Seal) | (FaceDesign::Bare, _) => 0.0,
            (FaceDesign::Texture(p), Zone::Texture) => texture_share(p, tr.n.map(|k| mesh.nodes[k])),
            (FaceDesign::Continuous { .. }, Zone::Texture) => f64::NAN,
        })
        .collect()
}

/// The pillow's mesh: the uniform union jack of `spec.mesh_size_mm`, then, with
/// `spec.texture_edge_mm`, graded toward the texture's edges. Each round marks every triangle
/// that touches a node where the phases meet (a node of a triangle the texture's edge crosses,
/// or shared by triangles of different phase) and is larger than the target, and bisects them
/// ([`Mesh::bisect`]); so the mesh is finest along every stiff/soft interface and coarsens away
/// from it by about a factor of two per band of triangles.
///
/// The refinement is there for the soft base's bending boundary layers at the patches' edges,
/// `sqrt(D / T)` wide (D the base's bending stiffness, T the membrane tension): a fraction of a
/// millimetre at the paper's pressures, much finer than a mesh that resolves the texture's
/// patches needs to be elsewhere.
pub fn pillow_mesh(spec: &PillowSpec, top: &FaceDesign, bottom: &FaceDesign) -> Result<Mesh, SolveError> {
    let mut mesh = spec.base_mesh()?;
    let Some(target) = spec.texture_edge_mm else { return Ok(mesh) };
    if ![top, bottom].iter().any(|d| matches!(d, FaceDesign::Texture(_))) {
        return Ok(mesh);
    }
    for _ in 0..MAX_REFINEMENT_ROUNDS {
        let share = phase_shares(&mesh, top, bottom);
        // per node and face: the range of the phases around it
        let mut range = vec![(f64::INFINITY, f64::NEG_INFINITY); 2 * mesh.nodes.len()];
        for (tr, &phi) in mesh.tris.iter().zip(&share) {
            if phi.is_nan() {
                continue;
            }
            let f = usize::from(tr.face == Face::Bottom);
            for &k in &tr.n {
                let r = &mut range[2 * k + f];
                *r = (r.0.min(phi), r.1.max(phi));
            }
        }
        let interface = |k: usize, f: usize| {
            let r = range[2 * k + f];
            r.0 < r.1 || (r.0 > 0.0 && r.0 < 1.0)
        };
        let marked: Vec<bool> = mesh
            .tris
            .iter()
            .map(|tr| {
                let f = usize::from(tr.face == Face::Bottom);
                mesh.shortest_edge(tr) > target * (1.0 + 1e-9) && tr.n.iter().any(|&k| interface(k, f))
            })
            .collect();
        if !marked.contains(&true) {
            break;
        }
        mesh = mesh.bisect(&marked);
        mesh.assign_zones_by(&|x, y| spec.zone_at(x, y));
    }
    Ok(mesh)
}

/// The supported nodes (all components) and single supported components of a boundary.
pub fn supports(mesh: &Mesh, boundary: Boundary) -> (Vec<usize>, Vec<(usize, usize)>) {
    match boundary {
        Boundary::Free => {
            let s = &mesh.sets;
            let (a, b, c) = (s.start_edge[0], s.end_edge[0], *s.start_edge.last().expect("non-empty edge"));
            (vec![a], vec![(b, 1), (b, 2), (c, 2)])
        }
        Boundary::ClampedStart { length_mm } => match mesh.sets.frame.clamp_edge {
            // an outline's valve edge: what lies within the length of it
            Some([a, b]) => {
                let (a, b) = (kurbo::Point::new(a[0], a[1]), kurbo::Point::new(b[0], b[1]));
                let near = |p: &[f64; 3]| {
                    let p = kurbo::Point::new(p[0], p[1]);
                    let t = ((p - a).dot(b - a) / (b - a).hypot2().max(1e-300)).clamp(0.0, 1.0);
                    p.distance(a + (b - a) * t) <= length_mm + 1e-9
                };
                ((0..mesh.nodes.len()).filter(|&k| near(&mesh.nodes[k])).collect(), vec![])
            }
            // a sheet of length and width: the strip across its start
            None => {
                let x0 = mesh.nodes.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
                ((0..mesh.nodes.len()).filter(|&k| mesh.nodes[k][0] <= x0 + length_mm + 1e-9).collect(), vec![])
            }
        },
    }
}

/// The section of a triangle of material `em`: its membrane stiffness and, by the model, its
/// bending stiffness (the plate's `t^3/12 Q` for `shell`, the fabrics' rigidities for `fabric`).
pub fn section_of(spec: &PillowSpec, em: &ElementMaterial) -> Section {
    let t = spec.materials.soft.thickness_mm;
    match spec.model {
        ShellModel::Shell => Section::plate(em.q(), t),
        ShellModel::Fabric => Section { q: em.q(), thickness: t, d: fabric_bending(&spec.materials, em.phase()) },
    }
}

/// The section of the welded seal band: the soft base twice, bonded (membrane `2 E t`; bending
/// of the bonded pair, [`crate::material::laminate_rigidity`], or the plate of thickness `2 t`).
pub fn seal_section(spec: &PillowSpec) -> Section {
    let m = &spec.materials.soft;
    let (q, t) = (isotropic_q(m.youngs_modulus_mpa, m.poisson_ratio), m.thickness_mm);
    match spec.model {
        ShellModel::Shell => Section::plate(q, 2.0 * t),
        ShellModel::Fabric => {
            Section { q, thickness: 2.0 * t, d: isotropic_bending(laminate_rigidity(m, m), m.poisson_ratio) }
        }
    }
}

/// Every triangle's section, in mesh order.
pub fn sections(mesh: &Mesh, spec: &PillowSpec, top: &FaceDesign, bottom: &FaceDesign) -> Vec<Section> {
    element_materials(mesh, spec, top, bottom)
        .iter()
        .zip(&mesh.tris)
        .map(|(m, t)| if t.zone == Zone::Seal { seal_section(spec) } else { section_of(spec, m) })
        .collect()
}

/// Builds the pillow model; returns it with its bumped start positions.
pub fn build(spec: &PillowSpec, top: &FaceDesign, bottom: &FaceDesign) -> Result<(Model, Vec<[f64; 3]>), SolveError> {
    let m = &spec.materials;
    if m.micromechanics == crate::material::Micromechanics::Texture && m.texture_law.is_none() {
        return Err(SolveError::Model(
            "`materials.micromechanics = \"texture\"` needs the texture law, which was not measured".into(),
        ));
    }
    let mesh = pillow_mesh(spec, top, bottom)?;
    let sections = sections(&mesh, spec, top, bottom);
    let (fixed_nodes, fixed_dofs) = supports(&mesh, spec.boundary);
    // which face each node bumps toward: +1 top interior, -1 bottom interior, 0 seam
    let sign: Vec<i8> = mesh
        .node_faces()
        .into_iter()
        .map(|f| match f {
            Some(Face::Top) => 1,
            Some(Face::Bottom) => -1,
            None => 0,
        })
        .collect();
    let nodal = spec.membrane() == Membrane::NodalFibres;
    let mut model = Model::with_membrane(mesh, &sections, &fixed_nodes, &fixed_dofs, spec.bending, nodal)?;
    model.set_relaxed(spec.model.relaxed());
    let start = model.bumped_start(0.1 * spec.width_mm.min(spec.length_mm), &sign);
    Ok((model, start))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::SolverSettings;
    use crate::fem::measures::measure;
    use crate::progress::Silent;

    fn spec(l: f64, w: f64, h: f64, boundary: Boundary) -> PillowSpec {
        PillowSpec::preset(l, w, h, 5.0, boundary, crate::scene::MaterialPreset::DyneemaTpu.materials())
    }

    #[test]
    fn a_bare_pillow_inflates_symmetrically() {
        let sp = spec(200.0, 40.0, 4.0, Boundary::Free);
        let (mut m, start) = build(&sp, &FaceDesign::Bare, &FaceDesign::Bare).unwrap();
        let t = std::time::Instant::now();
        let (eq, rep) = m.solve(&[5.0, 10.0], &SolverSettings::default(), &start, &Silent).map_err(|e| e.0).unwrap();
        assert!(rep.cutbacks == 0 && rep.newton_iterations < 200, "{rep:?}");
        let _ = t;
        let (m5, m10) = (measure(&m.mesh, &eq[0].x, 5.0, eq[0].volume), measure(&m.mesh, &eq[1].x, 10.0, eq[1].volume));
        // a bare pillow is symmetric: no twist, no bending, height near the inextensible 2 c / pi
        // of its chamber (the sheet inside the 5 mm welded seal band, c = 30 mm)
        for ms in [&m5, &m10] {
            assert!(ms.twist_deg.abs() < 1e-6, "{ms:?}");
            assert!(ms.end_tangent_turn_deg.abs() < 0.5, "{ms:?}");
        }
        assert!(
            m10.inflation_height_mm > 2.0 * 30.0 / std::f64::consts::PI * 0.9
                && m10.inflation_height_mm > m5.inflation_height_mm,
            "{m10:?}"
        );
    }

    fn solve(
        sp: &PillowSpec,
        top: &FaceDesign,
        bottom: &FaceDesign,
        p: &[f64],
    ) -> (Model, Vec<crate::fem::Equilibrium>) {
        let (mut m, start) = build(sp, top, bottom).unwrap();
        let (eq, _) = m.solve(p, &SolverSettings::default(), &start, &Silent).map_err(|e| e.0).unwrap();
        for e in &eq {
            assert!(e.x.iter().flatten().all(|v| v.is_finite()));
        }
        (m, eq)
    }

    /// The helix's fields: +-45 degree fibres at strength 0.9 twist the pillow.
    fn helix() -> [FaceField; 2] {
        [1.0, -1.0].map(|s| FaceField::Uniform(Tensor2::from_angle(s * std::f64::consts::FRAC_PI_4, 0.9)))
    }

    #[test]
    fn a_nested_solve_started_from_a_coarser_mesh_reaches_the_load_stepped_equilibrium() {
        let [ft, fb] = helix();
        let (top, bottom) =
            (FaceDesign::Continuous { field: &ft, vf: 0.5 }, FaceDesign::Continuous { field: &fb, vf: 0.5 });
        let clamp = Boundary::ClampedStart { length_mm: 5.0 };
        let p = [10.0, 20.0];
        let (coarse, ceq) = solve(&spec(120.0, 30.0, 6.0, clamp), &top, &bottom, &p);
        let sp = spec(120.0, 30.0, 3.0, clamp);
        let (mut stepped, start) = build(&sp, &top, &bottom).unwrap();
        // against the load path of small increments (direct steps are as cheap as a guess here)
        let (seq, srep) =
            stepped.solve(&p, &SolverSettings::default().stepped(), &start, &Silent).map_err(|e| e.0).unwrap();
        let (mut nested, start) = build(&sp, &top, &bottom).unwrap();
        let guesses: Vec<Vec<[f64; 3]>> =
            ceq.iter().map(|e| crate::fem::prolong::prolong(&coarse.mesh, &e.x, &nested.mesh)).collect();
        let (neq, nrep) = nested
            .solve_from(&p, Some(&guesses), &SolverSettings::default(), &start, &Silent)
            .map_err(|e| e.0)
            .unwrap();
        for (a, b) in seq.iter().zip(&neq) {
            let (ma, mb) =
                (measure(&stepped.mesh, &a.x, a.p_kpa, a.volume), measure(&nested.mesh, &b.x, b.p_kpa, b.volume));
            assert!((ma.twist_deg - mb.twist_deg).abs() < 1e-4 * ma.twist_deg.abs().max(1.0), "{ma:?} vs {mb:?}");
            assert!((ma.inflation_height_mm - mb.inflation_height_mm).abs() < 1e-5 * ma.inflation_height_mm);
            assert!(ma.twist_deg.abs() > 1.0, "the helix twists: {ma:?}");
        }
        // straight to each pressure from its guess, no load path
        assert!(
            nrep.newton_iterations < srep.newton_iterations,
            "{} vs {}",
            nrep.newton_iterations,
            srep.newton_iterations
        );
        assert_eq!(nrep.cutbacks, 0, "{nrep:?}");
    }

    #[test]
    fn direct_steps_reach_the_load_paths_equilibria_in_fewer_iterations() {
        // the helix of the nested test at 6 mm: each target in one increment against the load
        // path of 1 kPa increments (the same equilibria, BENCHMARKS.md "Direct steps")
        let [ft, fb] = helix();
        let (top, bottom) =
            (FaceDesign::Continuous { field: &ft, vf: 0.5 }, FaceDesign::Continuous { field: &fb, vf: 0.5 });
        let sp = spec(120.0, 30.0, 6.0, Boundary::ClampedStart { length_mm: 5.0 });
        let p = [10.0, 20.0];
        let run = |s: SolverSettings| {
            let (mut m, start) = build(&sp, &top, &bottom).unwrap();
            let (eq, rep) = m.solve(&p, &s, &start, &Silent).map_err(|e| e.0).unwrap();
            let ms: Vec<_> = eq.iter().map(|e| measure(&m.mesh, &e.x, e.p_kpa, e.volume)).collect();
            (ms, rep)
        };
        let (direct, drep) = run(SolverSettings::default());
        let (stepped, srep) = run(SolverSettings::default().stepped());
        for (a, b) in direct.iter().zip(&stepped) {
            assert!((a.twist_deg - b.twist_deg).abs() < 1e-5 * b.twist_deg.abs(), "{a:?} vs {b:?}");
            assert!((a.inflation_height_mm - b.inflation_height_mm).abs() < 1e-6 * b.inflation_height_mm);
            assert!(b.twist_deg.abs() > 1.0, "the helix twists: {b:?}");
        }
        // one converged increment per target, no cut-back
        assert_eq!(drep.steps.iter().filter(|s| s.converged).count(), p.len(), "{drep:?}");
        assert_eq!(drep.cutbacks, 0);
        assert!(
            2 * drep.newton_iterations < srep.newton_iterations,
            "{} vs {}",
            drep.newton_iterations,
            srep.newton_iterations
        );
    }

    #[test]
    fn a_long_pillow_inflates_to_the_circular_section() {
        // a flat tube of flat width w of (nearly) inextensible sheet inflates to R = w / pi; here
        // w is the chamber inside the welded seal band
        // a thin, stiff sheet: membrane stiffness 300 N/mm (hoop strain 2e-4), little bending
        let mut sp = spec(200.0, 40.0, 3.0, Boundary::Free);
        sp.materials.soft.youngs_modulus_mpa = 6000.0;
        sp.materials.soft.thickness_mm = 0.05;
        let (m, eq) = solve(&sp, &FaceDesign::Bare, &FaceDesign::Bare, &[5.0]);
        let x = &eq[0].x;
        // the cross-section at mid length: every chamber node of both faces at x = L/2
        let ring: Vec<[f64; 3]> = (0..m.mesh.nodes.len())
            .filter(|&k| {
                let n = m.mesh.nodes[k];
                (n[0] - 100.0).abs() < 1e-9 && n[1] > 5.0 - 1e-9 && n[1] < 35.0 + 1e-9
            })
            .map(|k| x[k])
            .collect();
        let c =
            ring.iter().fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]]).map(|v| v / ring.len() as f64);
        let radii: Vec<f64> = ring.iter().map(|p| ((p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt()).collect();
        let r_mean = radii.iter().sum::<f64>() / radii.len() as f64;
        let r = 30.0 / std::f64::consts::PI;
        assert!((r_mean / r - 1.0).abs() < 0.02, "mean radius {r_mean} vs {r}");
        assert!(radii.iter().all(|q| (q / r - 1.0).abs() < 0.06), "{radii:?}");
    }

    #[test]
    fn an_inextensible_hoop_without_bending_rigidity_inflates_to_w_over_pi() {
        // The fabric model's limit that the physics fixes: hoop fibres (composite at 90 degrees,
        // hoop strain about 2e-4 here) and rigidities of 1e-5 N mm, so that the only bending
        // left is the bonded layers' parallel-axis term (0.068 N mm, 0.034 in the composite):
        // p r^3 / D = 500. A long chamber of width W between its seams becomes a tube of
        // perimeter 2 W, one-face height W / pi at mid length, which an inextensible hoop cannot
        // pass. Measured: 9.493 and 9.521 mm at 3 and 2 mm; extrapolated from them at second
        // order 9.544 against W / pi = 9.549. (With the curvature from each fit's second
        // derivatives 9.470 and 9.504; with the mesh's diagonals run toward the centre as well,
        // the node there stood out of the face: 9.700, 9.635, 9.613 mm at 3, 2 and 1.5 mm, above
        // the limit.)
        // A patch that bends like a plate (15 N mm, p r^3 / D about 2) keeps the faces flatter:
        // 8.75 mm at 3 mm.
        let field = FaceField::Uniform(Tensor2::from_angle(std::f64::consts::FRAC_PI_2, 1.0));
        let face = FaceDesign::Continuous { field: &field, vf: 0.5 };
        let height = |h: f64, d_stiff: f64| {
            let mut sp = spec(240.0, 40.0, h, Boundary::Free);
            sp.materials.stiff.bending_rigidity_nmm = Some(d_stiff);
            sp.materials.soft.bending_rigidity_nmm = Some(1e-5);
            let (m, eq) = solve(&sp, &face, &face, &[20.0]);
            measure(&m.mesh, &eq[0].x, 20.0, eq[0].volume).inflation_height_mm / 2.0
        };
        let w_over_pi = 30.0 / std::f64::consts::PI;
        let z = [3.0, 2.0].map(|h| height(h, 1e-5));
        // from below, and never above the limit (the hoop strain of 2e-4 allows 0.02 %)
        assert!(z[0] < z[1] && z[1] < w_over_pi * 1.0005, "converging from below to W / pi = {w_over_pi}: {z:?}");
        // Richardson at second order
        let extrapolated = z[1] + (z[1] - z[0]) / (1.5f64.powi(2) - 1.0);
        assert!((z[1] / w_over_pi - 1.0).abs() < 0.012, "{z:?} against W / pi = {w_over_pi}");
        assert!((extrapolated / w_over_pi - 1.0).abs() < 0.006, "{extrapolated} against W / pi = {w_over_pi}");
        let plate = height(3.0, 15.0);
        assert!(plate < 0.95 * z[0], "a plate-like patch keeps the faces flatter: {plate} against {}", z[0]);
    }

    #[test]
    fn mirrored_helices_twist_in_opposite_directions() {
        let sp = spec(150.0, 30.0, 5.0, Boundary::ClampedStart { length_mm: 5.0 });
        let plus = FaceField::Uniform(Tensor2::from_angle(45f64.to_radians(), 1.0));
        let minus = FaceField::Uniform(Tensor2::from_angle(-45f64.to_radians(), 1.0));
        let twist = |t: &FaceField, b: &FaceField| {
            let (m, eq) = solve(
                &sp,
                &FaceDesign::Continuous { field: t, vf: 0.5 },
                &FaceDesign::Continuous { field: b, vf: 0.5 },
                &[20.0],
            );
            measure(&m.mesh, &eq[0].x, 20.0, eq[0].volume).twist_deg
        };
        let (a, b) = (twist(&plus, &minus), twist(&minus, &plus));
        assert!(a.abs() > 10.0, "a +-45 degree helix twists: {a}");
        assert!((a + b).abs() < 1e-3 * a.abs(), "mirror images twist opposite: {a} vs {b}");
        // same fibres on both faces (no helix, mirror-symmetric about the mid-plane): no twist
        let c = twist(&plus, &plus);
        assert!(c.abs() < 1e-6, "{c}");
    }

    #[test]
    fn transverse_fibres_on_one_face_bend_the_pillow_away_from_it() {
        // The hoop-stiff face cannot balloon and lengthens axially; the bare face, with Poisson's
        // ratio 0.49, barely lengthens: the fibre face ends up convex.
        let sp = spec(200.0, 30.0, 5.0, Boundary::Free);
        let f = FaceField::Uniform(Tensor2::from_angle(std::f64::consts::FRAC_PI_2, 1.0));
        let (m, eq) = solve(&sp, &FaceDesign::Continuous { field: &f, vf: 0.5 }, &FaceDesign::Bare, &[20.0]);
        let cl = crate::fem::measures::centreline(&m.mesh, &eq[0].x);
        let (z0, zm, z1) = (cl[0][2], cl[cl.len() / 2][2], cl[cl.len() - 1][2]);
        assert!(zm > z0 + 0.1 && zm > z1 + 0.1, "the ends drop below the middle: {z0} {zm} {z1}");
    }

    #[test]
    fn extreme_contrast_textures_converge_without_nan() {
        // Kevlar on spandex (7000:1) and 1e4:1, as a binary stripe texture
        use crate::pattern::PatternSettings;
        use crate::pattern::{FaceJob, TextureSource, generate};
        for contrast in [7000.0, 1e4] {
            let mut sp = spec(150.0, 30.0, 2.5, Boundary::Free);
            sp.materials.stiff.youngs_modulus_mpa = contrast * sp.materials.soft.youngs_modulus_mpa;
            sp.materials.stiff.thickness_mm = sp.materials.soft.thickness_mm;
            let settings = PatternSettings::default();
            let src =
                TextureSource::Stripes { angle: std::f64::consts::FRAC_PI_2, pitch_mm: 10.0, duty: 0.5, phase_mm: 0.0 };
            let job = FaceJob {
                face: crate::field::Face::Top,
                source: &src,
                zone: sp.zone,
                valve: None,
                mask: None,
                settings: &settings,
            };
            let pat = generate(&job, "k", &Silent).unwrap().0;
            let (m, eq) = solve(&sp, &FaceDesign::Texture(&pat), &FaceDesign::Bare, &[10.0, 20.0]);
            let ms = measure(&m.mesh, &eq[1].x, 20.0, eq[1].volume);
            assert!(ms.end_distance_mm.is_finite() && ms.inflation_height_mm > 10.0, "{contrast}: {ms:?}");
        }
    }

    #[test]
    fn a_pressure_past_the_model_fails_with_a_reason_or_reports_its_strain() {
        let sp = spec(100.0, 20.0, 5.0, Boundary::Free);
        let (mut m, start) = build(&sp, &FaceDesign::Bare, &FaceDesign::Bare).unwrap();
        let s = SolverSettings { max_iterations: 60, ..Default::default() };
        match m.solve(&[2000.0], &s, &start, &Silent) {
            Ok((eq, _)) => {
                let ms = measure(&m.mesh, &eq[0].x, 2000.0, eq[0].volume);
                assert!(ms.max_strain > 0.3, "2 MPa on 10 MPa TPU must strain it far: {ms:?}");
                assert!(eq[0].x.iter().flatten().all(|v| v.is_finite()));
            }
            Err((e, _)) => assert!(e.to_string().contains("did not converge") && e.to_string().contains("Fix"), "{e}"),
        }
    }
}

#[cfg(test)]
impl PillowSpec {
    /// A test pillow: `l` x `w` mm, mesh `h`, a welded seal band `seal` wide, the materials at a
    /// stiff fraction of 0.5, no valve, bending on, the fabric model, a uniform mesh.
    pub fn preset(
        l: f64,
        w: f64,
        h: f64,
        seal: f64,
        boundary: Boundary,
        (stiff, soft): (crate::material::Material, crate::material::Material),
    ) -> Self {
        PillowSpec {
            length_mm: l,
            width_mm: w,
            mesh_size_mm: h,
            zone: RectMm { x0: seal, y0: seal, x1: l - seal, y1: w - seal },
            valve: None,
            materials: MaterialPair {
                stiff,
                soft,
                stiff_fraction: 0.5,
                micromechanics: Default::default(),
                texture_law: None,
            },
            boundary,
            bending: true,
            model: ShellModel::Fabric,
            membrane: None,
            texture_edge_mm: None,
            outline: None,
            diagonals: Default::default(),
        }
    }
}
