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
    let mut plan =
        pipeline::plan(scene, scene_path, &texts, machines, Limits { memory_bytes: files::available_memory() }, &list)?;
    plan.inputs.insert(0, pipeline::InputDigest::of(scene_path, text.as_bytes()));
    Ok((plan, out_dir))
}
