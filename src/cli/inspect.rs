//! `fspa inspect`: the statistics of any DST or EXP stitch file, and the check of an SVG or DXF
//! sheet outline.

use std::path::Path;

use crate::error::Result;
use crate::io::IoError;
use crate::stitchfile as stitches;

use super::console::{Say, print_out};

/// `fspa inspect`: statistics of a DST or EXP file.
pub fn inspect(file: &Path, trim_after: usize, speed: f64, json_out: bool, say: &Say) -> Result<()> {
    let bytes = std::fs::read(file).map_err(|e| IoError::new("read", file, e))?;
    let name = file.display().to_string();
    let ext = file.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let decoded = match ext.as_str() {
        "dst" => stitches::read_dst(&bytes, &name),
        "exp" => stitches::read_exp(&bytes, &name),
        _ => Err(stitches::StitchFileError { file: name.clone(), message: format!("unknown extension `.{ext}`") }),
    }?;
    let st = stitches::stats(&decoded, trim_after);
    let b = st.bounds;
    say.info(format!(
        "{name}: {} ({} records{})",
        st.format.to_uppercase(),
        st.records,
        if st.has_end { ", END" } else { "" }
    ));
    for (k, v) in &st.header {
        say.detail(format!("  header {k}: {v}"));
    }
    say.info(format!(
        "  stitches {}, jumps {}, trims {} (+ {} jump runs of {trim_after}+ that trim), colour changes {}",
        st.stitches, st.jumps, st.trims, st.jump_runs_that_trim, st.colour_changes
    ));
    say.info(format!(
        "  extents x {} .. {}, y {} .. {} (0.1 mm): {:.1} x {:.1} mm; end point ({}, {})",
        b[0],
        b[1],
        b[2],
        b[3],
        (b[1] - b[0]) as f64 / 10.0,
        (b[3] - b[2]) as f64 / 10.0,
        st.end_point[0],
        st.end_point[1]
    ));
    say.info(format!(
        "  sewn {:.0} mm, longest stitch {:.1} mm, largest record move {} (0.1 mm); {:.1} min at {speed} spm",
        st.sewn_length_mm,
        st.longest_stitch_mm,
        st.largest_record_move,
        st.stitches as f64 / speed
    ));
    for m in &st.header_mismatches {
        say.info(format!("  header mismatch: {m}"));
    }
    if json_out {
        print_out(serde_json::to_string_pretty(&st).expect("serialises"));
    }
    Ok(())
}

/// `fspa inspect` of an outline: its size, and whether it is a valid sheet (and, with a seal
/// band, whether it leaves a texture zone).
pub fn inspect_outline(
    file: &Path,
    opts: &crate::outline::OutlineOptions,
    seal_band_mm: Option<f64>,
    json_out: bool,
    say: &Say,
) -> Result<()> {
    use crate::outline;
    if !(opts.tolerance_mm > 0.0 && opts.tolerance_mm <= 5.0) {
        return Err(outline::OutlineError::Invalid {
            path: file.into(),
            what: format!("cannot be flattened to a tolerance of {} mm", opts.tolerance_mm),
            fix: "give --tolerance-mm between 0.001 and 5".into(),
        }
        .into());
    }
    let bytes = std::fs::read(file).map_err(|e| IoError::new("read", file, e))?;
    let o = outline::outline_from_file(&bytes, file, opts)?;
    let b = o.bounds();
    say.info(format!(
        "{}: one closed outline, {} vertices (units {}, tolerance {} mm)",
        file.display(),
        o.ring.len(),
        o.units,
        opts.tolerance_mm
    ));
    say.info(format!(
        "  extents x {:.3} .. {:.3}, y {:.3} .. {:.3} mm: {:.2} x {:.2} mm; area {:.2} mm^2, perimeter {:.2} mm",
        b[0],
        b[2],
        b[1],
        b[3],
        b[2] - b[0],
        b[3] - b[1],
        o.area(),
        o.perimeter()
    ));
    // the principal axis: the default direction of the actuator's axis (docs/scene.md)
    let (c, moments, axis) = outline::axis::principal_axis(&o.ring);
    let axis_deg = axis.map(|d| d.y.atan2(d.x).to_degrees());
    say.info(match axis_deg {
        Some(a) => format!(
            "  centroid ({:.3}, {:.3}) mm; principal axis at {a:.2} deg from x (moments {:.4e} / {:.4e} mm^4)",
            c.x, c.y, moments[0], moments[1]
        ),
        None => format!(
            "  centroid ({:.3}, {:.3}) mm; no principal axis (moments {:.4e} / {:.4e} mm^4, within 2 %): a sheet of it names sheet.tip_mm or sheet.axis",
            c.x, c.y, moments[0], moments[1]
        ),
    });
    let zone = match seal_band_mm {
        Some(band) if band > 0.0 && band.is_finite() => {
            let z = outline::texture_zone(&o, band, file)?;
            let a = crate::geom::signed_area(&z.outer);
            say.info(format!(
                "  seal band {band} mm: texture zone {a:.2} mm^2 ({:.1} % of the sheet)",
                100.0 * a / o.area()
            ));
            Some(a)
        }
        Some(band) => {
            return Err(outline::OutlineError::Invalid {
                path: file.into(),
                what: format!("cannot be checked against a seal band of {band} mm"),
                fix: "give --seal-band-mm above 0".into(),
            }
            .into());
        }
        None => None,
    };
    if json_out {
        let v = serde_json::json!({
            "units": o.units,
            "vertices": o.ring.len(),
            "bounds_mm": b,
            "area_mm2": o.area(),
            "perimeter_mm": o.perimeter(),
            "texture_zone_mm2": zone,
            "centroid_mm": [c.x, c.y],
            "principal_moments_mm4": moments,
            "principal_axis_deg": axis_deg,
            "ring_mm": o.ring.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
        });
        print_out(format!("{v:#}"));
    }
    Ok(())
}
