//! What the solver benchmarks share: the faces' designs (bare, a uniform continuous field, or
//! stripes as cut), the stripes grown by the pattern stage, and the pillow of a rectangle with
//! its faces' fields and patterns.

// each bench compiles this module and uses part of it
#![allow(dead_code)]

use fspa::fem::pillow::{Boundary, FaceDesign, PillowSpec, ShellModel};
use fspa::field::{Face, FaceField, Tensor2};
use fspa::geom::RectMm;
use fspa::material::MaterialPair;
use fspa::pattern::{FaceJob, FacePattern, PatternSettings, TextureSource, generate};
use fspa::progress::Silent;

/// One face's design.
pub enum Design {
    Bare,
    /// A uniform continuous field at this angle (degrees), strength 1.
    Uniform(f64),
    /// Stripes as cut at this angle (degrees), half stiff.
    Stripes(f64),
}

/// Stripes at `angle` degrees and `pitch` mm over `zone`, grown by the pattern stage.
pub fn stripes(angle: f64, pitch: f64, zone: RectMm, face: Face) -> FacePattern {
    let settings = PatternSettings { pitch_mm: pitch, ..PatternSettings::default() };
    let source = TextureSource::Stripes { angle: angle.to_radians(), pitch_mm: pitch, duty: 0.5, phase_mm: 0.0 };
    let job = FaceJob { face, source: &source, zone, valve: None, mask: None, settings: &settings };
    generate(&job, "bench", &Silent).expect("stripes").0
}

/// The fabric-model pillow of an `l` x `w` mm sheet with a `seal` mm band, mesh `h` (refined to
/// `edge` at the patches), and its two faces' fields and patterns (`pitch` for stripes).
pub struct Faces {
    pub spec: PillowSpec,
    fields: [Option<FaceField>; 2],
    patterns: [Option<FacePattern>; 2],
}

impl Faces {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        l: f64,
        w: f64,
        seal: f64,
        h: f64,
        edge: Option<f64>,
        boundary: Boundary,
        materials: &MaterialPair,
        designs: [&Design; 2],
        pitch: f64,
    ) -> Faces {
        let zone = RectMm { x0: seal, y0: seal, x1: l - seal, y1: w - seal };
        let spec = PillowSpec {
            length_mm: l,
            width_mm: w,
            mesh_size_mm: h,
            zone,
            valve: None,
            materials: materials.clone(),
            boundary,
            bending: true,
            model: ShellModel::Fabric,
            membrane: None,
            texture_edge_mm: edge,
            outline: None,
            diagonals: Default::default(),
        };
        let fields = designs.map(|d| match d {
            Design::Uniform(a) => Some(FaceField::Uniform(Tensor2::from_angle(a.to_radians(), 1.0))),
            _ => None,
        });
        let patterns = [(designs[0], Face::Top), (designs[1], Face::Bottom)].map(|(d, f)| match d {
            Design::Stripes(a) => Some(stripes(*a, pitch, zone, f)),
            _ => None,
        });
        Faces { spec, fields, patterns }
    }

    /// Face `i`'s design (0 top, 1 bottom).
    pub fn design(&self, i: usize) -> FaceDesign<'_> {
        match (&self.fields[i], &self.patterns[i]) {
            (Some(f), _) => FaceDesign::Continuous { field: f, vf: 0.5 },
            (_, Some(p)) => FaceDesign::Texture(p),
            _ => FaceDesign::Bare,
        }
    }
}
