//! Benchmark of the embroidery planner (run: `cargo bench --bench embroidery`): planning time
//! against region count and stiff area, and the DST/EXP writers, printed as a Markdown table.

use std::time::Instant;

use fspa::cam::face_patches;
use fspa::export::stitches::{DstWriter, ExpWriter, StitchWriter};
use fspa::field::{Face, FaceField, Tensor2};
use fspa::layout::sheet_layout;
use fspa::pattern::{FaceJob, TextureSource, generate};
use fspa::progress::Silent;
use fspa::scene::{CamSettings, PatternSettings, Sheet};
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
    for (l, w, pitch) in cases {
        let sheet = Sheet { length_mm: l, width_mm: w, seal_band_mm: 6.0, valve: Default::default() };
        let settings = PatternSettings { pitch_mm: pitch, ..Default::default() };
        let src = TextureSource::Turing(FaceField::Uniform(Tensor2::from_angle(0.5, 0.7)));
        let job = FaceJob {
            face: Face::Top,
            source: &src,
            zone: sheet.texture_zone(),
            valve: sheet.valve_zone(),
            settings: &settings,
        };
        let p = generate(&job, "bench", &Silent).expect("pattern").0;
        let mut b = p.clone();
        b.face = Face::Bottom;
        let cam = CamSettings::default();
        let faces = vec![
            face_patches(&p, &sheet.texture_zone(), sheet.valve_zone(), 1.5, &cam),
            face_patches(&b, &sheet.texture_zone(), sheet.valve_zone(), 1.5, &cam),
        ];
        let layout = sheet_layout(&sheet, &faces, &cam);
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
        println!(
            "| {l} x {w} | {pitch} | {} | {area:.0} | {stitches} | {} | {:.0} | {:.1} | {:.1} |",
            regions.len(),
            plan.count(fspa::stitch::Command::Trim),
            1e3 * best,
            1e6 * best / stitches as f64,
            1e3 * tw
        );
    }
}
