//! The output folder's files of a run, as bytes: what each stage's outcome becomes on disk
//! (pure functions; the CLI writes them), and the summary of every stage for `report.json`.
//!
//! | folder | stage | files |
//! |---|---|---|
//! | `homogenise/` | [`homogenisation`] | the texture law (JSON, the cache) and its table (CSV) |
//! | `optimise/` | [`optimisation`] | state (the cache), field (JSON, PNG), history (CSV, SVG), shapes, report |
//! | `pattern/` | [`pattern`] | the lossless texture, previews, `pattern.json` |
//! | `laser/`, `heatpress/` | [`cam`] | cut DXF/SVG and `laser.json`; layout DXF/SVG and process record |
//! | `embroidery/` | [`embroidery`] | DST, EXP, stitch CSV, previews, worksheet, `embroidery.json` |
//! | `simulate/` | [`simulation`] | state (the cache), measures (CSV, SVG), shapes (VTK, OBJ, PNG), report |
//! | `verify/` | [`verification`] | `verification.json`, `.csv`, `.svg` |
//! | (the folder) | [`crate::export::jobsheet`] | `jobsheet.html`: every stage that ran, on one page |
//!
//! Every file but `report.json` is a function of the run's inputs alone (no wall times, no
//! paths of the machine), so identical inputs give byte-identical files.

pub mod cam;
pub mod embroidery;
pub mod homogenisation;
pub mod optimisation;
pub mod pattern;
pub mod simulation;
pub mod verification;

use serde_json::json;

use crate::pipeline::{Outcomes, Plan};

/// Files to write: each a path relative to the output folder and its bytes.
pub type Files = Vec<(String, Vec<u8>)>;

/// Every file of a run's outcomes, in stage order.
pub fn files(plan: &Plan, o: &Outcomes) -> Files {
    let mut out = Files::new();
    if let Some(h) = &o.homogenisation {
        out.extend(homogenisation::files(h));
    }
    if let Some(opt) = &o.optimisation {
        out.extend(optimisation::files(plan, opt));
    }
    out.extend(pattern::files(plan, &o.patterns));
    if let Some(c) = &o.cam {
        out.extend(cam::files(plan, c));
    }
    if let Some(e) = &o.embroidery {
        out.extend(embroidery::files(plan, e));
    }
    if let Some(s) = &o.simulation {
        out.extend(simulation::files(plan, s));
    }
    if let Some((v, _)) = &o.verification {
        out.extend(verification::files(plan, v));
    }
    if !o.patterns.is_empty() {
        let page = crate::export::jobsheet::page(plan, o, &crate::export::jobsheet::Written(&out));
        out.push(("jobsheet.html".into(), page));
    }
    out
}

/// The summary of every stage that ran, for `report.json` and `--json` (wall times included).
pub fn stages(plan: &Plan, o: &Outcomes) -> serde_json::Value {
    let mut s = json!({});
    if let Some(h) = &o.homogenisation {
        s["homogenise"] = homogenisation::stage(h);
    }
    if let Some(opt) = &o.optimisation {
        s["optimise"] = optimisation::stage(opt);
    }
    if !o.patterns.is_empty() {
        s["pattern"] = pattern::stage(&o.patterns);
    }
    if let Some(c) = &o.cam {
        s["cam"] = cam::stage(plan, c);
    }
    if let Some(e) = &o.embroidery {
        s["embroidery"] = embroidery::stage(e);
    }
    if let Some(sim) = &o.simulation {
        s["simulate"] = simulation::stage(sim);
    }
    if let Some((v, p)) = &o.verification {
        s["verify"] = verification::stage(v, *p);
    }
    s
}

/// A file name stem from a scene name: letters, digits, `-` and `_` only.
pub fn file_stem(name: &str) -> String {
    let s: String =
        name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '-' }).collect();
    if s.is_empty() { "scene".into() } else { s }
}

/// Pretty JSON of a value that always serialises (plain data, finite numbers).
pub(crate) fn pretty(v: &impl serde::Serialize) -> Vec<u8> {
    serde_json::to_string_pretty(v).expect("plain data serialises").into_bytes()
}
