//! The half decks of symmetric pillows: which symmetry, the material's mirror image, and the
//! check that a design has the symmetry asked for.

use std::collections::BTreeMap;

use super::InpModel;
use super::cards::material_card;
use crate::fem::pillow::ElementMaterial;
use crate::field::Face;
use crate::mesh::Mesh;

/// Which half of a symmetric pillow a half deck models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Half {
    /// The mirror image about the mid-plane: both faces of one material, the top face written,
    /// its seam held at z = 0.
    Mirror,
    /// The half turn about the sheet's centre line (y = the middle of the sheet, z = 0): the
    /// bottom face the top's image turned over that line, its fibres at minus the top's angle
    /// (the +-45 degree helix). The top face written, and each seam node tied to its image across
    /// the line by `u(image) = R u(node)`, R the half turn (`u_x` equal, `u_y` and `u_z` opposite).
    Turn,
}

impl Half {
    /// The option of `fspa export` that asks for it.
    pub fn flag(self) -> &'static str {
        match self {
            Half::Mirror => "--half",
            Half::Turn => "--half-turn",
        }
    }

    /// The deck's file-name suffix.
    pub fn suffix(self) -> &'static str {
        match self {
            Half::Mirror => "-half",
            Half::Turn => "-half-turn",
        }
    }
}

/// A material's mirror image across the x axis (fibres at minus their angle).
pub(super) fn reflected(m: &ElementMaterial) -> ElementMaterial {
    match m {
        ElementMaterial::Isotropic { .. } => m.clone(),
        ElementMaterial::Composite { law, a, vf } => ElementMaterial::Composite {
            law: law.clone(),
            a: crate::field::Tensor2 { a11: a.a11, a12: -a.a12, a22: a.a22 },
            vf: *vf,
        },
        ElementMaterial::Laminate { phi, theta, q } => {
            // the shear's couplings to the two stretches change sign
            let mut q = *q;
            for (i, j) in [(0, 2), (1, 2), (2, 0), (2, 1)] {
                q[i][j] = -q[i][j];
            }
            ElementMaterial::Laminate { phi: *phi, theta: -theta, q }
        }
    }
}

/// The sheet's centre line across which the half turn maps the faces: the middle of the nodes'
/// extent in y.
pub(super) fn centre_line_y(mesh: &Mesh) -> f64 {
    let (lo, hi) = mesh.nodes.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p[1]), h.max(p[1])));
    0.5 * (lo + hi)
}

/// A point's key for finding its image: micrometres.
pub(super) fn key(x: f64, y: f64) -> (i64, i64) {
    ((x * 1e6).round() as i64, (y * 1e6).round() as i64)
}

/// Whether the pillow is symmetric as `half` asks: every top chamber triangle has a bottom one
/// at its image, of the image's material. Says where it is not.
pub(super) fn check_symmetry(m: &InpModel, half: Half) -> Result<(), String> {
    let mesh = m.mesh;
    let centroid = |t: &crate::mesh::Tri| {
        let c = t.n.map(|k| mesh.nodes[k]);
        ((c[0][0] + c[1][0] + c[2][0]) / 3.0, (c[0][1] + c[1][1] + c[2][1]) / 3.0)
    };
    let chamber = |t: &crate::mesh::Tri, f: Face| t.face == f && t.zone != crate::mesh::Zone::Seal;
    let bottom: BTreeMap<(i64, i64), usize> = mesh
        .tris
        .iter()
        .enumerate()
        .filter(|(_, t)| chamber(t, Face::Bottom))
        .map(|(i, t)| {
            let (x, y) = centroid(t);
            (key(x, y), i)
        })
        .collect();
    let yc = centre_line_y(mesh);
    for (i, t) in mesh.tris.iter().enumerate().filter(|(_, t)| chamber(t, Face::Top)) {
        let (x, y) = centroid(t);
        let (image, want) = match half {
            Half::Mirror => ((x, y), material_card(&m.materials[i]).0),
            Half::Turn => ((x, 2.0 * yc - y), material_card(&reflected(&m.materials[i])).0),
        };
        let Some(&j) = bottom.get(&key(image.0, image.1)) else {
            return Err(format!(
                "the bottom face's mesh is not the top's image at ({x:.3}, {y:.3}) mm{}",
                if half == Half::Turn {
                    " (the half turn needs diagonals = \"union-jack\" or [\"rising\", \"falling\"])"
                } else {
                    ""
                }
            ));
        };
        let got = material_card(&m.materials[j]).0;
        if got != want {
            return Err(format!(
                "the top face's triangle at ({x:.3}, {y:.3}) mm is {} and its image on the bottom face {got}, not {want}",
                material_card(&m.materials[i]).0
            ));
        }
    }
    Ok(())
}
