//! Benchmark of the embroidery planner (run: `cargo bench --bench embroidery`): planning time
//! against region count and stiff area, and the DST/EXP writers, printed as a Markdown table.

use std::time::Instant;

use fspa::cam::face_patches;
use fspa::export::stitches::{DstWriter, ExpWriter, StitchWriter};
use fspa::field::{Face, FaceField, Tensor2};
use fspa::layout::sheet_layout;
use fspa::pattern::PatternSettings;
use fspa::pattern::{FaceJob, TextureSource, generate};
use fspa::progress::Silent;
use fspa::scene::{CamSettings, Sheet};
use fspa::stitch::{FillSettings, Region, plan_design};

fn main() {
    let fill = FillSettings {
        row_spacing: 0.7,
        stitch_length: 5.0,
        staggers: 4,
        min_stitch: 0.5,
        max_stitch: 12.1,
        max_jump: 12.1,
        trim_after_jumps: 3,
        running_stitch: 2.5,
        underlay: false,
        underlay_spacing: 2.1,
        underlay_inset: 0.5,
        pull_compensation: 0.0,
        tie_stitches: 3,
        tie_length: 0.8,
        trim_distance: 10.0,
        travel_inset: 0.35,
        chord: 0.03,
    };
    println!(
        "### Embroidery planning against region count and area (uniform field at 28.6 deg, strength 0.7; both faces)\n"
    );
    println!(
        "| sheet mm | pitch mm | regions | stiff area mm^2 | stitches | trims | plan ms | us per stitch | DST + EXP ms |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let cases =
        [(150.0, 40.0, 10.0), (300.0, 80.0, 10.0), (300.0, 80.0, 6.0), (600.0, 160.0, 10.0), (300.0, 80.0, 16.0)];
    let mut sample = None;
    for (l, w, pitch) in cases {
        let sheet = Sheet::rectangle(l, w, 6.0);
        let settings = PatternSettings { pitch_mm: pitch, ..Default::default() };
        let src = TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(0.5, 0.7)));
        let job = FaceJob {
            face: Face::Top,
            source: &src,
            zone: sheet.texture_zone(),
            valve: sheet.valve_zone(),
            mask: None,
            settings: &settings,
        };
        let p = generate(&job, "bench", &Silent).expect("pattern").0;
        let mut b = p.clone();
        b.face = Face::Bottom;
        let cam = CamSettings::default();
        let faces = vec![
            face_patches(&p, &sheet.rect_shape().zone, 1.5, &cam),
            face_patches(&b, &sheet.rect_shape().zone, 1.5, &cam),
        ];
        let layout = sheet_layout(&sheet.rect_shape(), &faces, &cam);
        let regions: Vec<Region> = layout
            .patches
            .iter()
            .map(|pp| Region {
                id: pp.id.clone(),
                face: pp.face,
                shape: pp.shape.clone(),
                angle: if pp.face == Face::Top { 0.5 } else { -0.5 },
            })
            .collect();
        let area: f64 = regions.iter().map(|r| r.shape.area()).sum();
        let mut best = f64::INFINITY;
        let mut plan = None;
        for _ in 0..3 {
            let t = Instant::now();
            let pl = plan_design("bench", &regions, &fill);
            best = best.min(t.elapsed().as_secs_f64());
            plan = Some(pl);
        }
        let plan = plan.expect("planned");
        let t = Instant::now();
        let n = DstWriter { trim_after_jumps: 3 }.write(&plan).len() + ExpWriter.write(&plan).len();
        let tw = t.elapsed().as_secs_f64();
        std::hint::black_box(n);
        let stitches = plan.count(fspa::stitch::Command::Stitch);
        if (l, w, pitch) == (300.0, 80.0, 10.0) {
            sample = Some((regions.clone(), plan.clone()));
        }
        println!(
            "| {l} x {w} | {pitch} | {} | {area:.0} | {stitches} | {} | {:.0} | {:.1} | {:.1} |",
            regions.len(),
            plan.count(fspa::stitch::Command::Trim),
            1e3 * best,
            1e6 * best / stitches as f64,
            1e3 * tw
        );
    }
    let (regions, plan) = sample.expect("the 300 x 80 case ran");
    rounding(&plan);
    min_stitch(&regions, &fill);
}

/// Needle points of a plan, mm, relative to its origin.
fn needle_points(plan: &fspa::stitch::StitchPlan) -> Vec<(f64, f64)> {
    plan.commands
        .iter()
        .filter(|c| c.cmd == fspa::stitch::Command::Stitch)
        .map(|c| (c.at.x - plan.origin.x, c.at.y - plan.origin.y))
        .collect()
}

/// Rounding to the formats' 0.1 mm grid: fspa rounds absolute positions (each needle point
/// within 0.05 mm per axis); the baseline rounds each move (the error accumulates). The DST file
/// read back must hold exactly the absolutely rounded points.
fn rounding(plan: &fspa::stitch::StitchPlan) {
    use fspa::stitchfile::{DecodedCmd, read_dst};
    println!(
        "\n### Stitch rounding to the 0.1 mm grid (300 x 80 sheet, 10 mm pitch; error of every needle point against the plan)\n"
    );
    println!("| rounding | needle points | max error mm | RMS error mm | error at the last point mm |");
    println!("|---|---|---|---|---|");
    let pts: Vec<(f64, f64)> = plan.commands.iter().map(|c| (c.at.x - plan.origin.x, c.at.y - plan.origin.y)).collect();
    let is_stitch: Vec<bool> = plan.commands.iter().map(|c| c.cmd == fspa::stitch::Command::Stitch).collect();
    let q = |v: f64| (v * 10.0).round() / 10.0;
    let report = |name: &str, pos: &[(f64, f64)]| {
        let errs: Vec<f64> = pos
            .iter()
            .zip(&pts)
            .zip(&is_stitch)
            .filter(|(_, s)| **s)
            .map(|((a, b), _)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt())
            .collect();
        let max = errs.iter().copied().fold(0.0, f64::max);
        let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
        println!("| {name} | {} | {max:.3} | {rms:.3} | {:.3} |", errs.len(), errs.last().copied().unwrap_or(0.0));
    };
    let absolute: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (q(x), q(y))).collect();
    report("absolute (fspa, default)", &absolute);
    let mut at = (0.0, 0.0);
    let mut prev = (0.0, 0.0);
    let relative: Vec<(f64, f64)> = pts
        .iter()
        .map(|&(x, y)| {
            at = (at.0 + q(x - prev.0), at.1 + q(y - prev.1));
            prev = (x, y);
            at
        })
        .collect();
    report("per move (baseline)", &relative);
    let dst = DstWriter { trim_after_jumps: 3 }.write(plan);
    let file = read_dst(&dst, "bench.dst").expect("own DST reads back");
    let read: Vec<(i32, i32)> =
        file.records.iter().filter(|r| r.cmd == DecodedCmd::Stitch).map(|r| (r.x, r.y)).collect();
    let want: Vec<(i32, i32)> =
        needle_points(plan).iter().map(|&(x, y)| ((x * 10.0).round() as i32, (y * 10.0).round() as i32)).collect();
    let same = read.len() == want.len() && read.iter().zip(&want).all(|(a, b)| a == b);
    println!(
        "\nDST read back: {} stitch records, {} needle points planned; {}.",
        read.len(),
        want.len(),
        if same { "every record is the absolutely rounded point" } else { "RECORDS DIFFER from the rounded points" }
    );
}

/// `min_stitch_mm` (needle points closer than this to the last are dropped) against the stitch
/// count and the largest distance from a needle point of the reference plan (0.1 mm) to the
/// nearest needle point of the plan.
fn min_stitch(regions: &[Region], fill: &FillSettings) {
    println!("\n### Shortest stitch against coverage (300 x 80 sheet, 10 mm pitch; reference min_stitch 0.1 mm)\n");
    println!("| min_stitch mm | stitches | plan ms | largest gap to the reference mm | mean gap mm |");
    println!("|---|---|---|---|---|");
    let plan_with = |m: f64| {
        let f = FillSettings { min_stitch: m, ..*fill };
        let t = Instant::now();
        let p = plan_design("bench", regions, &f);
        (p, t.elapsed().as_secs_f64())
    };
    let reference = needle_points(&plan_with(0.1).0);
    for m in [0.1, 0.3, 0.5, 1.0, 2.0] {
        let (p, secs) = plan_with(m);
        let pts = needle_points(&p);
        // bucket the plan's points on a 2 mm grid
        let cell = 2.0;
        let mut grid: std::collections::HashMap<(i64, i64), Vec<(f64, f64)>> = Default::default();
        for &(x, y) in &pts {
            grid.entry(((x / cell).floor() as i64, (y / cell).floor() as i64)).or_default().push((x, y));
        }
        let (mut worst, mut sum) = (0.0f64, 0.0);
        for &(x, y) in &reference {
            let (ci, cj) = ((x / cell).floor() as i64, (y / cell).floor() as i64);
            let mut best = f64::INFINITY;
            for r in 0..20 {
                for j in cj - r..=cj + r {
                    for i in ci - r..=ci + r {
                        if (i - ci).abs() != r && (j - cj).abs() != r {
                            continue;
                        }
                        for &(px, py) in grid.get(&(i, j)).map(Vec::as_slice).unwrap_or(&[]) {
                            best = best.min((px - x).hypot(py - y));
                        }
                    }
                }
                if best <= r as f64 * cell {
                    break;
                }
            }
            worst = worst.max(best);
            sum += best;
        }
        let mark = if m == 0.5 { " (default)" } else { "" };
        println!(
            "| {m}{mark} | {} | {:.0} | {worst:.2} | {:.3} |",
            p.count(fspa::stitch::Command::Stitch),
            1e3 * secs,
            sum / reference.len() as f64
        );
    }
}
