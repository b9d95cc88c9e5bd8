//! Named material pairs from the seed paper's Tables 1 and 2, and how a scene's `[materials]`
//! resolves into the pair the stages use (the preset, with explicit constituents overriding it).

use serde::{Deserialize, Serialize};

use crate::material::{Material, MaterialPair};

use super::Materials;

/// Named material pairs from the seed paper's Tables 1 and 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MaterialPreset {
    /// Heat-bonding method: Dyneema patches (8 GPa, 0.25 mm) on TPU film (10 MPa, 0.3 mm).
    DyneemaTpu,
    /// Embroidery method: Kevlar thread K-tech 75 Tex (70 GPa, 0.012 mm) on spandex (10 MPa, 0.2 mm).
    KevlarSpandex,
}

/// Bending rigidity of a fabric from Peirce's cantilever test (ASTM D1388): `G = w c^3`, with
/// `w` the weight per area (g/m^2, as a force per area) and `c` the bending length (mm); N mm.
pub fn cantilever_rigidity(grams_per_m2: f64, bending_length_mm: f64) -> f64 {
    // w in N/mm^2 (1 g/m^2 = 9.80665e-9 N/mm^2) times c^3 in mm^3
    grams_per_m2 * 9.806_65e-9 * bending_length_mm.powi(3)
}

impl MaterialPreset {
    /// The preset's (stiff, soft) materials. The bending rigidities (docs/scene.md gives each
    /// source):
    /// * Dyneema patch: a stiff technical fabric, `w c^3` with 180 g/m^2 and a 40 mm bending
    ///   length (0.11 N mm, the upper end of the 1e-3 to 1e-1 N mm of woven fabrics);
    /// * TPU film: a solid film, the plate value `E t^3 / (12 (1 - nu^2))` (0.030 N mm);
    /// * Kevlar tatami: the filaments of each thread bending on their own (about 460 filaments of
    ///   12 um at 70 GPa, 0.033 N mm^2 per thread), rows every 0.7 mm, averaged over the
    ///   directions of curvature (3/8 of the value along the rows): 0.018 N mm;
    /// * spandex knit: `w c^3` with 200 g/m^2 and a 10 mm bending length (0.002 N mm).
    pub fn materials(self) -> (Material, Material) {
        let film = |e: f64, nu: f64, t: f64| e * t.powi(3) / (12.0 * (1.0 - nu * nu));
        match self {
            MaterialPreset::DyneemaTpu => (
                Material {
                    name: "Dyneema".into(),
                    youngs_modulus_mpa: 8000.0,
                    poisson_ratio: 0.49,
                    thickness_mm: 0.25,
                    bending_rigidity_nmm: Some(cantilever_rigidity(180.0, 40.0)),
                },
                Material {
                    name: "TPU".into(),
                    youngs_modulus_mpa: 10.0,
                    poisson_ratio: 0.49,
                    thickness_mm: 0.3,
                    bending_rigidity_nmm: Some(film(10.0, 0.49, 0.3)),
                },
            ),
            MaterialPreset::KevlarSpandex => (
                Material {
                    name: "Kevlar K-tech 75 Tex".into(),
                    youngs_modulus_mpa: 70000.0,
                    poisson_ratio: 0.49,
                    thickness_mm: 0.012,
                    bending_rigidity_nmm: Some(kevlar_tatami_rigidity()),
                },
                Material {
                    name: "Spandex".into(),
                    youngs_modulus_mpa: 10.0,
                    poisson_ratio: 0.49,
                    thickness_mm: 0.2,
                    bending_rigidity_nmm: Some(cantilever_rigidity(200.0, 10.0)),
                },
            ),
        }
    }
}

/// The bending rigidity of a tatami fill of Kevlar K-tech 75 Tex, N mm: a thread of n filaments
/// of diameter d that bend on their own has `EI = n E pi d^4 / 64`; 75 tex of filaments of
/// 12 um (1.44 g/cm^3) is about 460 of them; rows 0.7 mm apart; a fill is stiff only along its
/// rows, and the isotropic value is the mean over the directions of curvature, 3/8 of the value
/// along them.
fn kevlar_tatami_rigidity() -> f64 {
    let (e, d, density, tex, rows) = (70_000.0, 0.012, 1.44e-3, 75.0, 0.7);
    // filament linear density, g/km (tex): density (g/mm^3) * area (mm^2) * 1e6 mm/km
    let filament_tex = density * std::f64::consts::PI * d * d / 4.0 * 1e6;
    let n = tex / filament_tex;
    let ei = n * e * std::f64::consts::PI * d.powi(4) / 64.0;
    3.0 / 8.0 * ei / rows
}

impl Materials {
    /// The pair after applying the preset and the overrides.
    pub fn resolve(&self) -> MaterialPair {
        let (ps, pm) = self.preset.unwrap_or(MaterialPreset::DyneemaTpu).materials();
        MaterialPair {
            stiff: self.stiff.clone().unwrap_or(ps),
            soft: self.soft.clone().unwrap_or(pm),
            stiff_fraction: self.stiff_fraction,
            micromechanics: self.micromechanics,
            texture_law: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::laminate_rigidity;

    fn close(got: f64, want: f64, rel: f64) -> bool {
        (got / want - 1.0).abs() <= rel
    }

    #[test]
    fn the_presets_bend_with_the_rigidities_docs_scene_md_gives() -> Result<(), String> {
        let (dyneema, tpu) = MaterialPreset::DyneemaTpu.materials();
        let (kevlar, spandex) = MaterialPreset::KevlarSpandex.materials();
        // docs/scene.md, "Bending rigidities", to the digits it prints
        for (name, m, want) in [
            ("Dyneema", &dyneema, 0.113),
            ("TPU", &tpu, 0.0296),
            ("Kevlar", &kevlar, 0.0176),
            ("spandex", &spandex, 0.00196),
        ] {
            let got = m.rigidity();
            if !close(got, want, 5e-3) {
                return Err(format!("{name}: {got} N mm, documented {want}"));
            }
        }
        // the patch on its base (0.369 N mm) and the welded seal band, two plies of the base
        // (0.194 N mm, 6.6 times the film)
        let (patch, seal) = (laminate_rigidity(&dyneema, &tpu), laminate_rigidity(&tpu, &tpu));
        if !close(patch, 0.3691, 1e-3) || !close(seal, 0.1942, 1e-3) || !close(seal / tpu.rigidity(), 6.56, 5e-3) {
            return Err(format!("laminate {patch}, seal band {seal} N mm"));
        }
        // the previous model's plate-like patch: 15 N mm on the base gives 15.26
        let plate = Material { bending_rigidity_nmm: Some(15.0), ..dyneema };
        let got = laminate_rigidity(&plate, &tpu);
        if !close(got, 15.256, 1e-3) {
            return Err(format!("plate patch laminate {got} N mm"));
        }
        Ok(())
    }

    #[test]
    fn two_bonded_plates_bend_as_one_plate_of_their_joint_thickness() -> Result<(), String> {
        // without Poisson's ratio the parallel-axis rule is exact: two layers of t bend as 2t
        let ply = Material {
            name: "ply".into(),
            youngs_modulus_mpa: 1000.0,
            poisson_ratio: 0.0,
            thickness_mm: 0.2,
            bending_rigidity_nmm: None,
        };
        let joint = Material { thickness_mm: 0.4, ..ply.clone() };
        let (got, want) = (laminate_rigidity(&ply, &ply), joint.plate_rigidity());
        if close(got, want, 1e-12) { Ok(()) } else { Err(format!("{got} against {want} N mm")) }
    }
}
