//! The pillow model of a design: mesh, per-triangle material, boundary conditions and start.
//!
//! Materials (the [`crate::material`] law, the shell thickness being the soft base's `t_m`):
//! * the stiff phase is the laminate of patch and base, `E_s = (E_f t_f + E_m t_m) / t_m`, so
//!   that its membrane stiffness `E_s t_m` is the laminate's;
//! * a **continuous** face (the optimiser's view) is the homogenised composite of the stiff phase
//!   and the base at the texture's stiff fraction, rotated by the orientation tensor at each
//!   triangle's centroid (eq 7);
//! * a **texture** face (the design as fabricated) is stiff or soft per triangle, from the
//!   binarised pattern at the triangle's centroid;
//! * seal band, valve zone and bare faces are the soft base.

use crate::field::{Face, FaceField, Tensor2};
use crate::material::{Q3, composite, isotropic_q, q_of};
use crate::mesh::{Mesh, Zone};
use crate::pattern::FacePattern;
use crate::scene::{MaterialPair, RectMm};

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
    /// The end x = 0 clamped over `length_mm` (both faces).
    ClampedStart { length_mm: f64 },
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
}

/// The stiff phase's effective modulus in a shell of the base's thickness.
pub fn stiff_modulus(m: &MaterialPair) -> f64 {
    (m.stiff.youngs_modulus_mpa * m.stiff.thickness_mm + m.soft.youngs_modulus_mpa * m.soft.thickness_mm)
        / m.soft.thickness_mm
}

fn centroid(mesh: &Mesh, n: [usize; 3]) -> (f64, f64) {
    let c = n.map(|k| mesh.nodes[k]);
    ((c[0][0] + c[1][0] + c[2][0]) / 3.0, (c[0][1] + c[1][1] + c[2][1]) / 3.0)
}

/// Per-triangle stiffness of a face design at the sheet point (x, y).
fn q_at(design: &FaceDesign, m: &MaterialPair, x: f64, y: f64, zone: Zone) -> Q3 {
    let soft = isotropic_q(m.soft.youngs_modulus_mpa, m.soft.poisson_ratio);
    if zone == Zone::Bare {
        return soft;
    }
    let es = stiff_modulus(m);
    match design {
        FaceDesign::Bare => soft,
        FaceDesign::Continuous { field, vf } => {
            let b = composite(
                es,
                m.stiff.poisson_ratio,
                m.soft.youngs_modulus_mpa,
                m.soft.poisson_ratio,
                *vf,
                m.micromechanics,
            )
            .coefficients();
            let a: Tensor2 = field.at(x, y);
            q_of(&b, &a)
        }
        FaceDesign::Texture(p) => {
            let g = &p.grid;
            let i = (((x - g.x0) / g.hx).floor().max(0.0) as usize).min(g.nx - 1);
            let j = (((y - g.y0) / g.hy).floor().max(0.0) as usize).min(g.ny - 1);
            if p.stiff[j * g.nx + i] != 0 { isotropic_q(es, m.stiff.poisson_ratio) } else { soft }
        }
    }
}

/// Builds the pillow model; returns it with its bumped start positions.
pub fn build(spec: &PillowSpec, top: &FaceDesign, bottom: &FaceDesign) -> Result<(Model, Vec<[f64; 3]>), SolveError> {
    let mesh = Mesh::pillow(spec.length_mm, spec.width_mm, spec.mesh_size_mm, &spec.zone, spec.valve);
    let t = spec.materials.soft.thickness_mm;
    let sections: Vec<Section> = mesh
        .tris
        .iter()
        .map(|tr| {
            let (x, y) = centroid(&mesh, tr.n);
            let design = if tr.face == Face::Top { top } else { bottom };
            Section { q: q_at(design, &spec.materials, x, y, tr.zone), thickness: t }
        })
        .collect();
    let (fixed_nodes, fixed_dofs): (Vec<usize>, Vec<(usize, usize)>) = match spec.boundary {
        Boundary::Free => {
            let s = &mesh.sets;
            let (a, b, c) = (s.start_edge[0], s.end_edge[0], *s.start_edge.last().expect("non-empty edge"));
            (vec![a], vec![(b, 1), (b, 2), (c, 2)])
        }
        Boundary::ClampedStart { length_mm } => {
            let nodes = (0..mesh.nodes.len()).filter(|&k| mesh.nodes[k][0] <= length_mm + 1e-9).collect();
            (nodes, vec![])
        }
    };
    // which face each node bumps toward: +1 top interior, -1 bottom interior, 0 seam
    let (nx, ny) = mesh.cells;
    let ntop = (nx + 1) * (ny + 1);
    let sign: Vec<i8> = (0..mesh.nodes.len())
        .map(|k| {
            if k >= ntop {
                -1
            } else {
                let (i, j) = (k % (nx + 1), k / (nx + 1));
                if i == 0 || j == 0 || i == nx || j == ny { 0 } else { 1 }
            }
        })
        .collect();
    let model = Model::new(mesh, &sections, &fixed_nodes, &fixed_dofs, spec.bending)?;
    let start = model.bumped_start(0.1 * spec.width_mm.min(spec.length_mm), &sign);
    Ok((model, start))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::SolverSettings;
    use crate::fem::measures::measure;
    use crate::progress::Silent;
    use crate::scene::MaterialPreset;

    fn spec(l: f64, w: f64, h: f64, boundary: Boundary) -> PillowSpec {
        let (stiff, soft) = MaterialPreset::DyneemaTpu.materials();
        PillowSpec {
            length_mm: l,
            width_mm: w,
            mesh_size_mm: h,
            zone: RectMm { x0: 5.0, y0: 5.0, x1: l - 5.0, y1: w - 5.0 },
            valve: None,
            materials: MaterialPair { stiff, soft, stiff_fraction: 0.5, micromechanics: Default::default() },
            boundary,
            bending: true,
        }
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
        // a bare pillow is symmetric: no twist, no bending, height near the inextensible 2 w / pi
        for ms in [&m5, &m10] {
            assert!(ms.twist_deg.abs() < 1e-6, "{ms:?}");
            assert!(ms.end_tangent_turn_deg.abs() < 0.5, "{ms:?}");
        }
        assert!(
            m10.inflation_height_mm > 2.0 * 40.0 / std::f64::consts::PI * 0.9
                && m10.inflation_height_mm > m5.inflation_height_mm,
            "{m10:?}"
        );
    }
}
