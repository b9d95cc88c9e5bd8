//! Reading and checking everything a command needs before it computes anything: the scene, the
//! files it refers to, the machine profiles and the memory; the result is one checked
//! [`Plan`] and the output folder.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::machine::{self, MachineError, Machines, Profile};
use crate::pipeline::{self, Limits, Plan};
use crate::scene::{self, Scene, SceneError, Target};

use super::files;

/// Which targets a command runs, and a machine profile that overrides the scene's.
pub struct Targets {
    /// None: the scene's `fabrication.targets`.
    pub list: Option<Vec<Target>>,
    pub machine: Option<String>,
    pub simulate: SimMode,
    /// Whether the texture stage (and so every machine-file target) runs.
    pub patterns: bool,
    /// Whether the verification (texture against design and stripes) runs.
    pub verify: VerifyMode,
}

/// Whether a command verifies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VerifyMode {
    /// When the scene has a `[verify]` section (`fspa run`).
    Scene,
    /// Never.
    Skip,
    /// Always, with the defaults for what the scene leaves out (`fspa verify`).
    Always,
}

/// Whether a command simulates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SimMode {
    /// When the scene has a `[simulation]` section (`fspa run`).
    Scene,
    /// Never.
    Skip,
    /// Always, of the continuous field or (`texture`) the binarised texture.
    Force { texture: bool },
}

/// Resolves a profile name or path of the wanted kind.
fn load_profile(name: &str, field: &str, scene_path: &Path) -> Result<(Profile, String), MachineError> {
    let scene_dir = scene_path.parent().unwrap_or(Path::new(""));
    if machine::is_path(name) {
        let path = scene_dir.join(name);
        let text = files::read_text(&path)
            .map_err(|e| MachineError::Syntax { origin: path.display().to_string(), message: e.to_string() })?;
        Ok((machine::parse(&text, &path.display().to_string())?, path.display().to_string()))
    } else {
        let text = machine::builtin(name).ok_or_else(|| MachineError::Unknown {
            scene: scene_path.display().to_string(),
            name: name.into(),
            field: field.into(),
            known: machine::builtin_names(),
        })?;
        Ok((machine::parse(text, name)?, name.to_string()))
    }
}

fn load_machines(scene: &Scene, scene_path: &Path) -> Result<Machines> {
    let f = &scene.fabrication;
    macro_rules! get {
        ($name:expr, $field:expr, $variant:ident, $wanted:expr) => {{
            let (p, origin) = load_profile($name, $field, scene_path)?;
            machine::expect_kind(p, &origin, $field, $wanted, |p| match p {
                Profile::$variant(x) => Ok(x),
                other => Err(other),
            })?
        }};
    }
    Ok(Machines {
        laser: get!(&f.laser, "fabrication.laser", Laser, "laser"),
        heat_press: get!(&f.heat_press, "fabrication.heat_press", HeatPress, "heat-press"),
        sealer: get!(&f.sealer, "fabrication.sealer", Sealer, "sealer"),
        embroidery: get!(
            &f.embroidery_machine,
            "fabrication.embroidery_machine",
            EmbroideryMachine,
            "embroidery-machine"
        ),
        thread: get!(&f.thread, "fabrication.thread", Thread, "thread"),
    })
}

/// Removes `.` and resolvable `..` components without touching the file system
/// (`samples/../out/x` becomes `out/x`).
fn normalize(p: &Path) -> PathBuf {
    use std::path::Component;
    let mut out: Vec<Component> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.last(), Some(Component::Normal(_))) => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    if out.is_empty() { PathBuf::from(".") } else { out.iter().collect() }
}

/// The sheet's outline read from the file the scene names, if any: its digest and the sheet's
/// shape. An axis rectangle without a valve point or fold point is the sheet of its length and
/// width at the origin (shape None: the scene's rectangle); any other outline keeps its
/// drawing's frame and gives the scene its bounding box's length and width, and the shape.
fn resolve_outline(
    scene: &mut Scene,
    scene_path: &Path,
) -> Result<(Option<pipeline::InputDigest>, Option<crate::outline::SheetShape>)> {
    use crate::outline::{self, OutlineOptions};
    let Some(rel) = scene.sheet.outline.clone() else {
        return Ok((None, None));
    };
    let mut problems = crate::problem::Problems::default();
    if scene.sheet.length_mm.is_finite() || scene.sheet.width_mm.is_finite() {
        problems.push(
            "sheet.outline",
            "is given with sheet.length_mm or sheet.width_mm",
            "give either the outline or the length and width",
        );
    }
    let tol = scene.sheet.outline_tolerance_mm.unwrap_or(OutlineOptions::default().tolerance_mm);
    crate::problem::check_range(
        &mut problems,
        "sheet.outline_tolerance_mm",
        tol,
        0.001,
        5.0,
        " mm",
        "use about 0.05 mm",
    );
    let ext = rel.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext != "svg" && ext != "dxf" {
        problems.push(
            "sheet.outline",
            format!("is `{}`, not an .svg or .dxf file", rel.display()),
            "give an SVG or DXF file",
        );
    }
    for (field, p) in [
        ("sheet.valve.at_mm", scene.sheet.valve.at_mm),
        ("sheet.fold_at_mm", scene.sheet.fold_at_mm),
        ("sheet.tip_mm", scene.sheet.tip_mm),
    ] {
        if p.is_some_and(|p| p.iter().any(|v| !v.is_finite())) {
            problems.push(field, "is not a finite point", "give [x, y] in mm, the drawing's coordinates");
        }
    }
    if let Some(a) = scene.sheet.axis
        && !(a.iter().all(|v| v.is_finite()) && a[0].hypot(a[1]) > 1e-9)
    {
        problems.push("sheet.axis", "is not a direction", "give [dx, dy], not both zero, e.g. [1, 0] for +x");
    }
    if scene.sheet.axis.is_some() && scene.sheet.tip_mm.is_some() {
        problems.push(
            "sheet.axis",
            "is given with sheet.tip_mm, which sets the axis (from the valve to the tip)",
            "give one of them",
        );
    }
    if !problems.is_empty() {
        return Err(Error::Scene(SceneError::Invalid { path: scene_path.into(), problems }));
    }
    let path = scene_path.parent().map(Path::to_path_buf).unwrap_or_default().join(&rel);
    let bytes = std::fs::read(&path).map_err(|e| crate::io::IoError::new("read", &path, e))?;
    let opts =
        OutlineOptions { tolerance_mm: tol, assume_mm: scene.sheet.outline_units == Some(scene::OutlineUnits::Mm) };
    let o = outline::outline_from_file(&bytes, &path, &opts)?;
    let digest = pipeline::InputDigest::of(&path, &bytes);
    let sheet = &scene.sheet;
    if sheet.valve.at_mm.is_none()
        && sheet.fold_at_mm.is_none()
        && sheet.tip_mm.is_none()
        && sheet.axis.is_none()
        && let Some([x0, y0, x1, y1]) = outline::axis_rectangle(&o, tol)
    {
        scene.sheet.length_mm = x1 - x0;
        scene.sheet.width_mm = y1 - y0;
        return Ok((Some(digest), None));
    }
    let valve = match (sheet.valve.at_mm, sheet.valve.end) {
        (Some([x, y]), _) => Some(outline::ValveSpec {
            at: kurbo::Point::new(x, y),
            length_mm: sheet.valve.length_mm,
            width_mm: sheet.valve.width_mm,
        }),
        (None, scene::ValveEnd::None) => None,
        (None, _) => {
            let mut problems = crate::problem::Problems::default();
            problems.push(
                "sheet.valve.at_mm",
                format!("is missing: the outline {} is not a rectangle along x and y, so no end holds the valve", rel.display()),
                "give the point on the outline where the valve enters (sheet.valve.at_mm = [x, y], the drawing's mm), or sheet.valve.end = \"none\"",
            );
            return Err(Error::Scene(SceneError::Invalid { path: scene_path.into(), problems }));
        }
    };
    let spec = outline::ShapeSpec {
        seal_band_mm: sheet.seal_band_mm,
        valve,
        assembly: sheet.assembly,
        fold_at: sheet.fold_at_mm.map(|[x, y]| kurbo::Point::new(x, y)),
        axis: outline::AxisSpec {
            tip: sheet.tip_mm.map(|[x, y]| kurbo::Point::new(x, y)),
            dir: sheet.axis.map(|[x, y]| kurbo::Vec2::new(x, y)),
        },
    };
    let shape = outline::sheet_shape(&o, &spec, &path)?;
    scene.sheet.length_mm = shape.bounds().width();
    scene.sheet.width_mm = shape.bounds().height();
    Ok((Some(digest), Some(shape)))
}

/// Reads and checks the scene and everything it refers to; returns the plan and the output folder.
pub fn load_plan(scene_path: &Path, out: Option<&Path>, targets: &Targets) -> Result<(Plan, PathBuf)> {
    let text = files::read_text(scene_path).map_err(|source| SceneError::Read { path: scene_path.into(), source })?;
    let mut scene = scene::parse(&text, scene_path)?;
    let list = targets.list.clone().unwrap_or_else(|| scene.fabrication.targets.clone());
    if let Some(m) = &targets.machine {
        // the command line allows --machine with exactly one --target (checked when parsed)
        match list.as_slice() {
            [Target::Laser] => scene.fabrication.laser = m.clone(),
            [Target::Heatpress] => scene.fabrication.heat_press = m.clone(),
            [Target::Embroidery] => scene.fabrication.embroidery_machine = m.clone(),
            _ => {}
        }
    }
    let (outline_digest, shape) = resolve_outline(&mut scene, scene_path)?;
    let dir = scene_path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut texts = BTreeMap::new();
    // Values are validated before referenced files are read, so a bad path in a bad scene is
    // reported with the scene's other problems.
    let mut problems = scene.validate();
    if targets.verify == VerifyMode::Always && scene.verify.is_none() {
        // `fspa verify` runs the verification's defaults on a scene without a [verify] section
        scene.validate_verify_edges(&mut problems);
    }
    if !problems.is_empty() {
        return Err(Error::Scene(SceneError::Invalid { path: scene_path.into(), problems }));
    }
    for p in pipeline::referenced_files(&scene, &dir) {
        let t = files::read_text(&p).map_err(|source| crate::field::FieldError::Read { path: p.clone(), source })?;
        texts.insert(p, t);
    }
    let machines = load_machines(&scene, scene_path)?;
    let out_dir = normalize(&match (out, &scene.output) {
        (Some(o), _) => o.to_path_buf(),
        (None, Some(o)) => dir.join(o),
        (None, None) => dir.join("out").join(scene.display_name(scene_path)),
    });
    let mut plan = pipeline::plan(
        scene,
        shape,
        scene_path,
        &texts,
        machines,
        Limits { memory_bytes: files::available_memory() },
        &list,
    )?;
    plan.inputs.insert(0, pipeline::InputDigest::of(scene_path, text.as_bytes()));
    if let Some(d) = outline_digest {
        plan.inputs.insert(1, d);
    }
    Ok((plan, out_dir))
}
