//! Planning: the scene, its referenced files and the machine profiles resolved into one checked
//! [`Plan`], and the cache keys of each face's design.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::json;
use sha2::{Digest, Sha256};

use crate::cam;
use crate::error::{Error, Result};
use crate::field::{self, Face, FaceField, Tensor2};
use crate::geom::RectMm;
use crate::machine::Machines;
use crate::outline::SheetShape;
use crate::pattern::{FaceJob, PATTERN_ALGORITHM, TextureSource};
use crate::problem::Problems;
use crate::scene::{FaceSource, Scene, SceneError, Target};

/// A warning that does not stop the run, with what to do about it.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Warning {
    pub message: String,
    pub remedy: String,
}

/// Limits of the machine fspa runs on.
#[derive(Debug, Clone, Copy, Default)]
pub struct Limits {
    /// Memory available to the run, bytes (None: unknown, not checked).
    pub memory_bytes: Option<u64>,
}

/// What the plan knows about one face.
#[derive(Debug, Clone)]
pub struct FacePlan {
    pub face: Face,
    pub source: TextureSource,
    /// Cache key of the face's texture (its field, the grid and the pattern settings).
    pub key: String,
    /// Key of the face's design alone (the field or stripes, without the pattern settings): what
    /// a continuous simulation depends on.
    pub field_key: String,
    /// Where the source came from, for reports ("uniform 45 deg", "file samples/x.csv", ...).
    pub origin: String,
    /// The face's field is the optimiser's (a placeholder until [`apply_optimised`]).
    pub optimised: bool,
}

/// A checked, ready-to-run job.
#[derive(Debug, Clone)]
pub struct Plan {
    pub scene: Scene,
    /// The scene file, for messages.
    pub scene_path: PathBuf,
    /// The machine-file targets this run produces.
    pub targets: Vec<Target>,
    pub name: String,
    /// The texture zone's bounding box and a rectangle's valve zone (the shell model's
    /// rectangles).
    pub zone: RectMm,
    pub valve: Option<RectMm>,
    /// The sheet's shape: outline, chamber, texture zone, valve and fold.
    pub shape: SheetShape,
    pub faces: Vec<FacePlan>,
    pub machines: Machines,
    pub warnings: Vec<Warning>,
    /// What the run's outputs were made from, by content: the scene file, every file it refers
    /// to and the resolved machine profiles (the job sheet's provenance).
    pub inputs: Vec<InputDigest>,
    /// The measured texture law, once [`super::run_homogenisation`] has run (scenes with
    /// `materials.micromechanics = "texture"`).
    pub texture_law: Option<std::sync::Arc<crate::material::TextureLaw>>,
}

impl Plan {
    /// The sheet as the cache keys of the models see it: the scene's `[sheet]`, and an outline
    /// sheet's rings (the file's content, which its name in `[sheet]` does not capture).
    pub fn sheet_key(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(&self.scene.sheet).unwrap_or_default();
        if self.shape.rect.is_none()
            && let Some(o) = v.as_object_mut()
        {
            let ring = |r: &[kurbo::Point]| r.iter().map(|q| [q.x, q.y]).collect::<Vec<_>>();
            o.insert("outline_ring".into(), json!(ring(&self.shape.outline)));
            o.insert("chamber_ring".into(), json!(ring(&self.shape.chamber.outer)));
        }
        v
    }

    /// The scene's resolved materials with the texture law where there is one: what every model
    /// and cache key of the later stages is made of.
    pub fn materials(&self) -> crate::material::MaterialPair {
        crate::material::MaterialPair { texture_law: self.texture_law.clone(), ..self.scene.materials.resolve() }
    }
}

/// One input of a run by name (a file name without its folder, so the digest list is the same
/// on every machine) and the SHA-256 of its content.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InputDigest {
    pub name: String,
    pub sha256: String,
}

impl InputDigest {
    /// The digest of `bytes`, named by the last component of `path`.
    pub fn of(path: &Path, bytes: &[u8]) -> Self {
        let name =
            path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| path.display().to_string());
        InputDigest { name, sha256: sha256_hex(bytes) }
    }
}

/// Files a scene refers to (orientation files), resolved against the scene's folder.
pub fn referenced_files(scene: &Scene, scene_dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for src in [&scene.orientation.top, &scene.orientation.bottom] {
        if let FaceSource::File { path, .. } = src {
            let p = scene_dir.join(path);
            if !out.contains(&p) {
                out.push(p);
            }
        }
    }
    out
}

pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// The cache key of a JSON description.
pub fn key_of(value: &serde_json::Value) -> String {
    sha256_hex(serde_json::to_string(value).expect("json serialises").as_bytes())[..24].to_string()
}

fn invalid(path: &Path, problems: Problems) -> Error {
    Error::Scene(SceneError::Invalid { path: path.into(), problems })
}

/// The key description of the texture grid: a rectangle's zone and valve, an outline sheet's
/// texture zone polygons too.
fn grid_desc(scene: &Scene, shape: &SheetShape) -> serde_json::Value {
    let s = &scene.pattern;
    let h = s.pitch_mm / s.cells_per_pitch;
    match &shape.rect {
        Some(r) => json!({"zone": r.zone, "valve": r.valve, "h": h}),
        None => {
            let rings: Vec<Vec<[f64; 2]>> = shape
                .zone
                .iter()
                .flat_map(|p| std::iter::once(&p.outer).chain(&p.holes))
                .map(|r| r.iter().map(|q| [q.x, q.y]).collect())
                .collect();
            json!({"zone": shape.zone_box, "zone_rings": rings, "h": h})
        }
    }
}

/// The key description of a Turing texture grown along the field described by `field`.
pub(super) fn turing_desc(scene: &Scene, shape: &SheetShape, field: serde_json::Value) -> serde_json::Value {
    let s = &scene.pattern;
    let grid = grid_desc(scene, shape);
    json!({
        "stage": "pattern", "algorithm": PATTERN_ALGORITHM, "method": "turing", "field": field, "grid": grid,
        "pitch_mm": s.pitch_mm, "cfl": s.cfl, "seed": s.seed, "noise": s.noise, "settle": s.settle, "model": s.model,
    })
}

pub(super) fn field_key_of(desc: &serde_json::Value) -> String {
    key_of(&json!({"method": desc["method"], "field": desc.get("field"), "stripes": desc.get("stripes")}))
}

/// Resolves one face's source into a texture source and its key description.
fn resolve_face(
    scene: &Scene,
    shape: &SheetShape,
    scene_path: &Path,
    face: Face,
    files: &BTreeMap<PathBuf, String>,
    warnings: &mut Vec<Warning>,
) -> Result<(TextureSource, serde_json::Value, String)> {
    // A bottom face that is `same-as-top` is resolved exactly as the top face (same records of a
    // file), so both get the same key and share one result.
    let (src, face) = match (face, &scene.orientation.bottom) {
        (Face::Bottom, FaceSource::SameAsTop) | (Face::Top, _) => (&scene.orientation.top, Face::Top),
        (Face::Bottom, b) => (b, Face::Bottom),
    };
    let s = &scene.pattern;
    let zone = shape.zone_box;
    let grid = grid_desc(scene, shape);
    let turing = |desc: serde_json::Value| turing_desc(scene, shape, desc);
    Ok(match src {
        FaceSource::Uniform { angle_deg, strength } => (
            TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(angle_deg.to_radians(), *strength))),
            turing(json!({"uniform": [angle_deg, strength]})),
            format!("uniform fibre angle {angle_deg} deg"),
        ),
        FaceSource::Stripes { angle_deg, pitch_mm, duty, phase_mm } => {
            let pitch = pitch_mm.unwrap_or(s.pitch_mm);
            (
                TextureSource::Stripes {
                    angle: angle_deg.to_radians(),
                    pitch_mm: pitch,
                    duty: *duty,
                    phase_mm: *phase_mm,
                },
                json!({"stage": "pattern", "algorithm": PATTERN_ALGORITHM, "method": "stripes", "grid": grid,
                       "stripes": [angle_deg, pitch, duty, phase_mm]}),
                format!("stripes at {angle_deg} deg, {pitch} mm"),
            )
        }
        FaceSource::Bare => (
            TextureSource::Bare,
            json!({"stage": "pattern", "algorithm": PATTERN_ALGORITHM, "method": "bare", "grid": grid}),
            "bare (no texture)".to_string(),
        ),
        // A placeholder until the optimiser's result is applied ([`apply_optimised`]).
        FaceSource::Optimise => (
            TextureSource::Turing(FaceField::Uniform(Tensor2::ZERO)),
            json!({"stage": "pattern", "pending": "optimise"}),
            "optimised orientation (pending)".to_string(),
        ),
        FaceSource::SameAsTop => unreachable!("validated: the top face has its own source"),
        FaceSource::File { path, face: which } => {
            let full = scene_path.parent().unwrap_or(Path::new(".")).join(path);
            let text = files.get(&full).ok_or_else(|| {
                invalid(
                    scene_path,
                    Problems(vec![crate::problem::Problem::new(
                        format!("orientation.{}.path", face.name()),
                        format!("the file {} was not read", full.display()),
                        "check the path (it is relative to the scene file)",
                    )]),
                )
            })?;
            let ext = full.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
            let parsed = match ext.as_str() {
                "csv" => field::parse_csv(text, &full)?,
                "json" => field::parse_json(text, &full)?,
                _ => {
                    return Err(invalid(
                        scene_path,
                        Problems(vec![crate::problem::Problem::new(
                            format!("orientation.{}.path", face.name()),
                            format!("`{}` is neither .csv nor .json", full.display()),
                            "give an orientation file in the CSV or JSON format of docs/formats.md",
                        )]),
                    ));
                }
            };
            let wanted = which.clone().unwrap_or_else(|| face.name().to_string());
            let selected = if parsed.contains_key(&wanted) { wanted.clone() } else { String::new() };
            let points = parsed.get(&selected).cloned().ok_or_else(|| {
                Error::Field(field::FieldError::Format {
                    path: full.clone(),
                    line: None,
                    message: format!(
                        "no records for face `{wanted}` (faces present: {:?})",
                        parsed.keys().collect::<Vec<_>>()
                    ),
                    fix: "add a `face` column with this face's name, or set `face` in the scene's orientation source"
                        .into(),
                })
            })?;
            let ff = points.into_field();
            if let Some((x0, y0, x1, y1)) = ff.extent() {
                let tol = 0.5 * s.pitch_mm;
                if x0 > zone.x0 + tol || y0 > zone.y0 + tol || x1 < zone.x1 - tol || y1 < zone.y1 - tol {
                    warnings.push(Warning {
                        message: format!(
                            "the orientation file {} covers x {x0:.1}..{x1:.1}, y {y0:.1}..{y1:.1} mm but the {} face's texture zone is \
                             x {:.1}..{:.1}, y {:.1}..{:.1} mm; values are extended from the nearest data",
                            full.display(),
                            face.name(),
                            zone.x0,
                            zone.x1,
                            zone.y0,
                            zone.y1
                        ),
                        remedy: "give the field over the whole sheet (coordinates in mm from the sheet corner)".into(),
                    });
                }
            }
            (
                TextureSource::Turing(ff),
                turing(json!({"file_sha256": sha256_hex(text.as_bytes()), "records": selected})),
                format!("file {} ({wanted})", path.display()),
            )
        }
    })
}

/// Checks the texture against what the fabrication targets can make.
fn check_process(scene: &Scene, machines: &Machines, targets: &[Target], faces: &[FacePlan], problems: &mut Problems) {
    for fp in faces {
        let (narrowest, field) = match &fp.source {
            TextureSource::Turing(_) => (0.5 * scene.pattern.pitch_mm, "pattern.pitch_mm".to_string()),
            TextureSource::Stripes { pitch_mm, duty, .. } => {
                (pitch_mm * duty.min(1.0 - duty), format!("orientation.{}.pitch_mm", fp.face.name()))
            }
            TextureSource::Bare => continue,
        };
        for t in targets {
            let (need, what) = match t {
                Target::Laser | Target::Heatpress => (
                    machines.laser.min_feature_mm,
                    format!("the laser profile's smallest feature ({} mm)", machines.laser.min_feature_mm),
                ),
                Target::Embroidery => (
                    2.0 * machines.thread.row_spacing_mm,
                    format!("two tatami rows of the thread profile ({} mm)", 2.0 * machines.thread.row_spacing_mm),
                ),
            };
            if narrowest < need && !problems.0.iter().any(|p| p.field == field) {
                problems.push(
                    field.clone(),
                    format!(
                        "makes stiff features about {narrowest:.2} mm wide on the {} face, narrower than {what} needed by the `{}` target",
                        fp.face.name(),
                        t.name()
                    ),
                    format!("use a pitch of at least {:.1} mm, or a machine profile that makes finer features", need * 2.0),
                );
            }
        }
    }
}

/// Checks that the layout of the targets to run fits the machines (known from the sheet size
/// alone, so it is checked before anything is computed).
fn check_machines(scene: &Scene, shape: &SheetShape, machines: &Machines, targets: &[Target]) -> Result<()> {
    // the layout without patches: the sheet, and where the chambers of both faces lie on it
    let layout = crate::layout::sheet_layout(shape, &[], &scene.cam);
    let sheet = layout.sheet;
    let chambers = crate::geom::bounds(
        Face::BOTH.iter().flat_map(|&f| layout.frame.place(f, &shape.chamber).outer).collect::<Vec<_>>().iter(),
    )
    .unwrap_or(kurbo::Rect::ZERO);
    for t in targets {
        match t {
            Target::Laser => {
                let p = &machines.laser;
                cam::check_fits(
                    "laser cut layout (both faces and the registration marks)",
                    "laser",
                    &p.name,
                    sheet,
                    p.bed_length_mm,
                    p.bed_width_mm,
                )?;
            }
            Target::Heatpress => {
                let p = &machines.heat_press;
                cam::check_fits(
                    "area to press (the patches of both faces)",
                    "heat press",
                    &p.name,
                    chambers,
                    p.platen_length_mm,
                    p.platen_width_mm,
                )?;
            }
            Target::Embroidery => {
                let pc = scene.embroidery.pull_compensation_mm;
                let design = chambers.inflate(pc, pc);
                let p = &machines.embroidery;
                cam::check_fits(
                    "embroidery design (the stiff regions of both faces)",
                    "embroidery machine",
                    &p.name,
                    design,
                    p.field_length_mm,
                    p.field_width_mm,
                )?;
            }
        }
    }
    Ok(())
}

/// Checks everything and builds the plan. `files` holds the text of [`referenced_files`];
/// `targets` are the machine files this run produces; `shape` is an outline sheet's (None: the
/// scene's rectangle).
pub fn plan(
    scene: Scene,
    shape: Option<SheetShape>,
    scene_path: &Path,
    files: &BTreeMap<PathBuf, String>,
    machines: Machines,
    limits: Limits,
    targets: &[Target],
) -> Result<Plan> {
    let problems = scene.validate();
    if !problems.is_empty() {
        return Err(invalid(scene_path, problems));
    }
    let shape = shape.unwrap_or_else(|| scene.sheet.rect_shape());
    let mut warnings = Vec::new();
    let simulates = scene.simulation.is_some() || scene.optimisation.is_some() || scene.verify.is_some();
    let fabric =
        scene.simulation.as_ref().map(|s| s.model).unwrap_or_default() == crate::fem::pillow::ShellModel::Fabric;
    if simulates && fabric {
        let pair = scene.materials.resolve();
        for (which, m) in [("stiff", &pair.stiff), ("soft", &pair.soft)] {
            if m.bending_rigidity_nmm.is_none() {
                warnings.push(Warning {
                    message: format!(
                        "materials.{which} ({}) has no bending_rigidity_nmm: it bends as a plate of its modulus, {:.3} N mm, \
                         which can be 100 times a fabric's",
                        m.name,
                        m.plate_rigidity()
                    ),
                    remedy: format!(
                        "give `materials.{which}.bending_rigidity_nmm` (a cantilever or KES-FB2 measurement; docs/scene.md)"
                    ),
                });
            }
        }
    }
    let mut faces = Vec::new();
    for face in Face::BOTH {
        let (source, desc, origin) = resolve_face(&scene, &shape, scene_path, face, files, &mut warnings)?;
        let field_key = field_key_of(&desc);
        let optimised = desc.get("pending").is_some();
        faces.push(FacePlan { face, source, key: key_of(&desc), field_key, origin, optimised });
    }
    let mut problems = Problems::default();
    let mut all_targets = scene.fabrication.targets.clone();
    all_targets.extend_from_slice(targets);
    all_targets.sort();
    all_targets.dedup();
    check_process(&scene, &machines, &all_targets, &faces, &mut problems);
    if !problems.is_empty() {
        return Err(invalid(scene_path, problems));
    }
    let zone = shape.zone_box;
    let valve = shape.rect.and_then(|r| r.valve);
    if let Some(avail) = limits.memory_bytes {
        for fp in &faces {
            let job = FaceJob::on(&shape, fp.face, &fp.source, &scene.pattern);
            let need = job.memory_estimate();
            if need > avail {
                let g = job.grid();
                problems.push(
                    "pattern.cells_per_pitch",
                    format!(
                        "gives the {} face a grid of {} x {} cells, which needs about {} MiB; this machine has {} MiB available",
                        fp.face.name(),
                        g.nx,
                        g.ny,
                        need >> 20,
                        avail >> 20
                    ),
                    "lower `pattern.cells_per_pitch` or raise `pattern.pitch_mm`",
                );
                return Err(invalid(scene_path, problems));
            }
        }
    }
    if let (Some(avail), Some(sim)) = (limits.memory_bytes, &scene.simulation) {
        // the solver's peak by the measured memory model (fem::limits)
        let cells = (scene.sheet.length_mm / sim.mesh_size_mm) * (scene.sheet.width_mm / sim.mesh_size_mm);
        let need = crate::fem::limits::sim_bytes(cells);
        if need > avail as f64 {
            problems.push(
                "simulation.mesh_size_mm",
                format!(
                    "({} mm) gives about {cells:.0} cells per face, which need about {:.0} MiB to solve; this machine has {} MiB available",
                    sim.mesh_size_mm,
                    need / 1048576.0,
                    avail >> 20
                ),
                "use a coarser mesh",
            );
            return Err(invalid(scene_path, problems));
        }
    }
    check_machines(&scene, &shape, &machines, targets)?;
    let name = scene.display_name(scene_path);
    let mut targets = targets.to_vec();
    targets.sort();
    targets.dedup();
    let mut inputs: Vec<InputDigest> = files.iter().map(|(p, t)| InputDigest::of(p, t.as_bytes())).collect();
    // plain data always serialises; were it ever not to, the digest is of the error message
    let profiles = serde_json::to_string(&machines).unwrap_or_else(|e| e.to_string());
    inputs.push(InputDigest { name: "machine profiles (resolved)".into(), sha256: sha256_hex(profiles.as_bytes()) });
    Ok(Plan {
        scene,
        scene_path: scene_path.to_path_buf(),
        targets,
        name,
        zone,
        valve,
        shape,
        faces,
        machines,
        warnings,
        inputs,
        texture_law: None,
    })
}

/// Where a stage result came from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Provenance {
    /// Computed in this run, taking this many seconds.
    Computed { seconds: f64 },
    /// Reused from the output folder: its inputs did not change.
    Cached,
    /// Identical inputs to another face's pattern in this run.
    SharedWith { face: Face },
}

impl fmt::Display for Provenance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Provenance::Computed { seconds } => write!(f, "computed in {seconds:.2} s"),
            Provenance::Cached => write!(f, "reused (inputs unchanged)"),
            Provenance::SharedWith { face } => write!(f, "same as the {} face", face.name()),
        }
    }
}
