//! The `fspa` command line: the only module that touches the file system, and the one that
//! decides what an outcome means to the process (messages, exit codes).
//!
//! Every command has the same shape: read and check everything ([`load`]: scene, referenced
//! files, profiles, memory) into a checked plan, run the stages ([`crate::pipeline::run`]),
//! turn the outcomes into files ([`crate::export::outputs`]), print the summary ([`summary`]),
//! then write every output atomically ([`files`]). A failing check or stage therefore writes
//! nothing.
//!
//! Files: [`args`] (clap definitions), [`console`] (progress bars and messages), [`load`],
//! [`summary`], [`files`], [`inspect`] (`fspa inspect`).

pub mod args;
pub mod console;
pub mod files;
pub mod inspect;
pub mod load;
pub mod summary;

use std::path::Path;
use std::time::Instant;

use clap::{CommandFactory, Parser};
use serde::Serialize;
use serde_json::json;

use crate::error::{Error, Result};
use crate::pipeline::{self, NoCache, Request, Warning};
use crate::problem::Problem;
use crate::scene::{SceneError, SimDesign};

pub use args::{Cli, Command, ExportFormat, GlobalArgs, RunArgs, TargetArg};
use console::{Bars, Say, print_out};
use files::{DirCache, Writer};
use load::{SimMode, Targets, VerifyMode, load_plan};

/// The process exit status of an error:
///
/// | code | meaning |
/// |---|---|
/// | 0 | success |
/// | 1 | an input/output failure (a file could not be read or written) |
/// | 2 | bad input: a scene, an orientation file, a machine profile or the command line fails validation |
/// | 3 | a numerical stage could not produce a trustworthy result |
pub fn exit_code(e: &Error) -> i32 {
    use crate::error::{FieldError, SceneError};
    match e {
        Error::Io(_) => 1,
        Error::Scene(SceneError::Read { .. }) | Error::Field(FieldError::Read { .. }) => 1,
        Error::Scene(_) | Error::Machine(_) | Error::Field(_) => 2,
        Error::Pattern(e) if e.is_input_error() => 2,
        Error::Pattern(_) => 3,
        Error::Cam(_) => 2,
        Error::StitchFile(_) => 2,
        Error::Outline(_) => 2,
        Error::Simulation(_) | Error::Optimisation(_) | Error::Homogenise(_) => 3,
    }
}

/// Checks what clap cannot: `--machine` names the profile of exactly one `--target`. A mistake
/// is a usage error (printed with the usage, exit code 2).
fn check_usage(cli: &Cli) {
    if let Command::Cam { target, machine: Some(_), .. } = &cli.command
        && target.len() != 1
    {
        Cli::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                "--machine applies to exactly one --target: give one --target with --machine, or name the profiles in the scene's [fabrication]",
            )
            .exit();
    }
}

/// Parses the arguments, runs the command and returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    check_usage(&cli);
    let say = Say { quiet: cli.global.quiet, verbose: cli.global.verbose };
    match run(&cli, &say) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            if cli.global.json {
                print_out(json!({"error": e.to_string(), "exit_code": exit_code(&e)}));
            }
            exit_code(&e)
        }
    }
}

/// What each command runs.
fn targets_of(command: &Command) -> Targets {
    let only = |simulate: SimMode, patterns: bool, verify: VerifyMode| Targets {
        list: Some(vec![]),
        machine: None,
        simulate,
        patterns,
        verify,
    };
    match command {
        Command::Run(_) => {
            Targets { list: None, machine: None, simulate: SimMode::Scene, patterns: true, verify: VerifyMode::Scene }
        }
        Command::Check { .. } => {
            Targets { list: None, machine: None, simulate: SimMode::Scene, patterns: true, verify: VerifyMode::Skip }
        }
        Command::Pattern(_) => only(SimMode::Skip, true, VerifyMode::Skip),
        Command::Optimise(_) => only(SimMode::Skip, false, VerifyMode::Skip),
        Command::Verify(_) => only(SimMode::Skip, true, VerifyMode::Always),
        Command::Simulate { texture, .. } => only(SimMode::Force { texture: *texture }, true, VerifyMode::Skip),
        Command::Export { texture, .. } => only(SimMode::Skip, *texture, VerifyMode::Skip),
        Command::Cam { target, machine, .. } => Targets {
            list: Some(target.iter().map(|t| t.target()).collect()),
            machine: machine.clone(),
            simulate: SimMode::Skip,
            patterns: true,
            verify: VerifyMode::Skip,
        },
        Command::Inspect { .. } => only(SimMode::Skip, false, VerifyMode::Skip),
    }
}

fn run(cli: &Cli, say: &Say) -> Result<()> {
    let targets = targets_of(&cli.command);
    match &cli.command {
        Command::Check { scene } => check(scene, &targets, cli.global.json, say),
        Command::Inspect { file, trim_after, speed, tolerance_mm, assume_mm, seal_band_mm } => {
            let ext = file.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
            if ext == "svg" || ext == "dxf" {
                let opts = crate::outline::OutlineOptions { tolerance_mm: *tolerance_mm, assume_mm: *assume_mm };
                inspect::inspect_outline(file, &opts, *seal_band_mm, cli.global.json, say)
            } else {
                inspect::inspect(file, *trim_after, *speed, cli.global.json, say)
            }
        }
        Command::Export { run, format, half, half_turn, texture, procedure, element } => match format {
            ExportFormat::Inp => {
                use crate::export::inp::Half;
                let half = if *half_turn { Some(Half::Turn) } else { half.then_some(Half::Mirror) };
                export_inp(run, half, *texture, (*procedure, *element), &targets, &cli.global, say)
            }
        },
        Command::Run(args) => run_stages(args, &cli.global, say, "run", &targets),
        Command::Pattern(args) => run_stages(args, &cli.global, say, "pattern", &targets),
        Command::Optimise(args) => run_stages(args, &cli.global, say, "optimize", &targets),
        Command::Verify(args) => run_stages(args, &cli.global, say, "verify", &targets),
        Command::Simulate { run, .. } => run_stages(run, &cli.global, say, "simulate", &targets),
        Command::Cam { run, .. } => run_stages(run, &cli.global, say, "cam", &targets),
    }
}

/// `fspa check`: the scene and everything it refers to, without running it.
fn check(scene: &Path, targets: &Targets, json_out: bool, say: &Say) -> Result<()> {
    let (plan, _) = load_plan(scene, None, targets)?;
    say.info(format!("{}: valid scene `{}`", scene.display(), plan.name));
    for f in &plan.faces {
        say.info(format!("  {:6} {} ({})", f.face.name(), f.source.method(), f.origin));
    }
    summary::warnings(say, &plan.warnings);
    if json_out {
        let faces: Vec<_> = plan
            .faces
            .iter()
            .map(|f| json!({"face": f.face, "method": f.source.method(), "origin": f.origin, "key": f.key}))
            .collect();
        print_out(json!({"scene": plan.name, "valid": true, "faces": faces, "warnings": plan.warnings}));
    }
    Ok(())
}

/// The simulation a command runs, if any.
fn simulation_of(targets: &Targets, plan: &pipeline::Plan) -> Option<crate::scene::SimulationSettings> {
    match targets.simulate {
        SimMode::Skip => None,
        SimMode::Scene => plan.scene.simulation.clone(),
        SimMode::Force { texture } => {
            let mut s = plan.scene.simulation.clone().unwrap_or_default();
            if texture {
                s.design = SimDesign::Texture;
            }
            Some(s)
        }
    }
}

/// Runs the stages with the output folder as the cache, or with none (`--force`).
fn run_pipeline(
    plan: &mut pipeline::Plan,
    request: &Request,
    out: &Path,
    force: bool,
    bars: &Bars,
) -> Result<pipeline::Outcomes> {
    if force {
        pipeline::run(plan, request, &NoCache, bars)
    } else {
        pipeline::run(plan, request, &DirCache { out: out.to_path_buf() }, bars)
    }
}

/// The run report (report.json and `--json`): what was done, reused, written, and how long it took.
#[derive(Serialize)]
struct RunReport<'a> {
    fspa_version: &'static str,
    command: &'a str,
    scene: &'a str,
    scene_file: String,
    output: String,
    stages: serde_json::Value,
    warnings: Vec<Warning>,
    files_written: Vec<String>,
    files_unchanged: Vec<String>,
    wall_seconds: f64,
}

fn run_stages(args: &RunArgs, global: &GlobalArgs, say: &Say, command: &str, targets: &Targets) -> Result<()> {
    let t0 = Instant::now();
    let (mut plan, out) = load_plan(&args.scene, args.out.as_deref(), targets)?;
    say.info(format!("fspa {command}: scene `{}` -> {}", plan.name, out.display()));
    summary::warnings(say, &plan.warnings);
    if !targets.patterns && !plan.faces.iter().any(|f| f.optimised) {
        return Err(Error::Scene(SceneError::Invalid {
            path: args.scene.clone(),
            problems: Problem::new(
                "orientation.top.kind",
                "is not `optimise` (nor is the bottom face's), so there is nothing to optimise",
                "set `kind = \"optimise\"` and add an [optimisation] section (see samples/c-bend.toml)",
            )
            .into(),
        }));
    }
    let bars = Bars::with_log(!global.quiet, global.verbose);
    let verify = match targets.verify {
        VerifyMode::Scene => plan.scene.verify.is_some(),
        VerifyMode::Skip => false,
        VerifyMode::Always => true,
    };
    let request = Request {
        patterns: targets.patterns,
        simulate: simulation_of(targets, &plan),
        verify,
        reuse: targets.patterns,
    };
    if plan.shape.rect.is_none() {
        let wants = [
            (request.simulate.is_some(), "simulate"),
            (request.verify, "verify"),
            (plan.faces.iter().any(|f| f.optimised), "optimise"),
        ];
        if let Some((_, what)) = wants.iter().find(|w| w.0)
            && let Err(why) = pipeline::outline_model_check(&plan.shape)
        {
            return Err(Error::Scene(SceneError::Invalid {
                path: args.scene.clone(),
                problems: Problem::new(
                    "sheet.outline",
                    format!("cannot be modelled by the shell model ({what}): {why}"),
                    "name the actuator's tip (sheet.tip_mm) or axis (sheet.axis) so that the straight line from the valve to the tip runs inside the chamber, or run `fspa cam` (texture, laser, heat press, embroidery) with a given field",
                )
                .into(),
            }));
        }
    }
    let outcomes = run_pipeline(&mut plan, &request, &out, args.force, &bars)?;
    summary::warnings(say, &outcomes.warnings);
    summary::outcomes(say, &plan, &outcomes);
    // Everything is computed; only now are files written.
    let mut wr = Writer::new(&out);
    for (rel, bytes) in crate::export::outputs::files(&plan, &outcomes) {
        wr.put(&rel, &bytes)?;
    }
    let mut warnings = plan.warnings.clone();
    warnings.extend(outcomes.warnings.iter().cloned());
    let report = RunReport {
        fspa_version: env!("CARGO_PKG_VERSION"),
        command,
        scene: &plan.name,
        scene_file: args.scene.display().to_string(),
        output: out.display().to_string(),
        stages: crate::export::outputs::stages(&plan, &outcomes),
        warnings,
        files_written: wr.written.clone(),
        files_unchanged: wr.unchanged.clone(),
        wall_seconds: t0.elapsed().as_secs_f64(),
    };
    let text = serde_json::to_string_pretty(&report).expect("plain data serialises");
    files::write_atomic(&out.join("report.json"), text.as_bytes())?;
    say.info(format!(
        "wrote {} file(s), {} unchanged, in {:.2} s; report: {}",
        wr.written.len(),
        wr.unchanged.len(),
        t0.elapsed().as_secs_f64(),
        out.join("report.json").display()
    ));
    if global.json {
        print_out(&text);
    }
    Ok(())
}

/// `fspa export --format inp`: the simulation model as a CalculiX/Abaqus deck.
fn export_inp(
    args: &RunArgs,
    half: Option<crate::export::inp::Half>,
    texture: bool,
    (procedure, element): (crate::export::inp::Procedure, crate::export::inp::Element),
    targets: &Targets,
    global: &GlobalArgs,
    say: &Say,
) -> Result<()> {
    use crate::fem::pillow::{Boundary, FaceDesign, element_materials, pillow_mesh, supports};
    let (mut plan, out) = load_plan(&args.scene, args.out.as_deref(), targets)?;
    let bars = Bars::with_log(!global.quiet, global.verbose);
    let mut sim = plan.scene.simulation.clone().unwrap_or_default();
    if texture {
        sim.design = SimDesign::Texture;
    }
    let textured = sim.design == SimDesign::Texture;
    let request = Request { patterns: textured, simulate: None, verify: false, reuse: false };
    let outcomes = run_pipeline(&mut plan, &request, &out, args.force, &bars)?;
    let spec = pipeline::pillow_spec(&plan, &sim);
    let designs = pipeline::face_designs(&plan, textured.then_some(outcomes.patterns.as_slice()), &sim);
    let designs: Vec<FaceDesign> = designs.iter().map(|d| d.as_design()).collect();
    let mesh = pillow_mesh(&spec, &designs[0], &designs[1])?;
    let mats = element_materials(&mesh, &spec, &designs[0], &designs[1]);
    let (fixed_nodes, fixed_dofs) = supports(&mesh, spec.boundary);
    let title = format!(
        "{} ({}, {})",
        plan.name,
        if textured { "texture" } else { "continuous" },
        match half {
            None => "both faces",
            Some(crate::export::inp::Half::Mirror) => "top face, seam at z = 0",
            Some(crate::export::inp::Half::Turn) => "top face, seam tied to its image across the centre line",
        }
    );
    let deck = crate::export::inp::write(&crate::export::inp::InpModel {
        title,
        mesh: &mesh,
        materials: &mats,
        thickness_mm: spec.materials.soft.thickness_mm,
        fixed_nodes: &fixed_nodes,
        fixed_dofs: &fixed_dofs,
        clamped: matches!(spec.boundary, Boundary::ClampedStart { .. }),
        pressures_kpa: &sim.pressures_kpa,
        half,
        procedure,
        element,
    })
    .map_err(|why| {
        crate::error::Error::Scene(crate::scene::SceneError::Invalid {
            path: args.scene.clone(),
            problems: crate::problem::Problems::from(crate::problem::Problem::new(why.option, why.why, why.fix)),
        })
    })?;
    // the deck is built before anything is written: a refused one leaves the folder as it was
    let mut wr = Writer::new(&out);
    if let Some(o) = &outcomes.optimisation {
        for (rel, bytes) in crate::export::outputs::optimisation::files(&plan, o) {
            wr.put(&rel, &bytes)?;
        }
    }
    let rel = format!(
        "export/{}{}.inp",
        crate::export::outputs::file_stem(&plan.name),
        half.map_or("", crate::export::inp::Half::suffix)
    );
    wr.put(&rel, &deck)?;
    say.info(format!(
        "export   {}: {} nodes, {} {} shells, pressures {:?} kPa",
        out.join(&rel).display(),
        mesh.nodes.len(),
        mesh.tris.len()
            / if half.is_some() { 2 } else { 1 }
            / if element == crate::export::inp::Element::S8r { 2 } else { 1 },
        if element == crate::export::inp::Element::S8r { "S8R" } else { "S6" },
        sim.pressures_kpa
    ));
    if global.json {
        print_out(json!({"file": out.join(&rel).display().to_string()}));
    }
    Ok(())
}
