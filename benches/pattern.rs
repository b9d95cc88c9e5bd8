//! Benchmarks of the Turing-pattern stage (run: `cargo bench --bench pattern`), printed as the
//! Markdown tables of BENCHMARKS.md:
//!
//! 1. the machine's memory bandwidth (STREAM-style copy and triad, 1 and 2 threads);
//! 2. stepper throughput (cell updates per second) on a cache-resident and on DRAM-sized grids,
//!    against the bandwidth bound `bandwidth / bytes per cell update`;
//! 3. run time against error as the grid spacing and the time step vary (the table a user picks
//!    `cells_per_pitch` and `cfl` from), for a uniform and a spatially varying field;
//! 4. the pitch calibration (settled period / requested pitch at several fibre angles);
//! 5. texture error against simulated time (justifies the settling defaults).
//!
//! Pass `quick` as an argument for a reduced sweep.

use std::time::Instant;

use fspa::field::{Face, FaceField, Tensor2};
use fspa::geom::RectMm;
use fspa::pattern::PatternSettings;
use fspa::pattern::Settle;
use fspa::pattern::stepper::Stepper;
use fspa::pattern::{FaceJob, KondoParams, TextureSource, generate};
use fspa::progress::Silent;
use rayon::prelude::*;

fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

fn best_of<F: FnMut() -> f64>(n: usize, mut f: F) -> f64 {
    (0..n).map(|_| f()).fold(f64::INFINITY, f64::min)
}

/// STREAM copy (b = a, 8 bytes per f32 element) and triad (a = b + s c, 12 bytes), GB/s.
fn bandwidth(threads: usize) -> (f64, f64) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let n = 64 << 20; // 256 MiB per array
        let a = vec![1.0f32; n];
        let mut b = vec![2.0f32; n];
        let mut c = vec![0.5f32; n];
        let chunk = n / (8 * threads);
        let copy = best_of(5, || {
            let t = Instant::now();
            b.par_chunks_mut(chunk).zip(a.par_chunks(chunk)).for_each(|(d, s)| d.copy_from_slice(s));
            t.elapsed().as_secs_f64()
        });
        let triad = best_of(5, || {
            let t = Instant::now();
            c.par_chunks_mut(chunk).zip(a.par_chunks(chunk).zip(b.par_chunks(chunk))).for_each(|(d, (x, y))| {
                for ((d, x), y) in d.iter_mut().zip(x).zip(y) {
                    *d = x + 0.5 * y;
                }
            });
            t.elapsed().as_secs_f64()
        });
        std::hint::black_box((&b, &c));
        ((8 * n) as f64 / copy / 1e9, (12 * n) as f64 / triad / 1e9)
    })
}

fn throughput(nx: usize, ny: usize, threads: usize) -> (f64, usize) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let p = KondoParams::default();
        let mut st = Stepper::new(
            nx,
            ny,
            1.0,
            1.0,
            |_, _| true,
            |i, j| Tensor2::from_angle(0.001 * (i + 2 * j) as f64, 1.0),
            p.diffusivities(1.2),
            p,
        );
        st.set_state(|i, j| (3.8 * (1.0 + 0.01 * (((i * 7 + j * 13) % 17) as f32 - 8.0) / 8.0), 2.875));
        st.set_dt(0.5 * st.stability_limit()).unwrap();
        let steps = ((2e8 / (nx * ny) as f64) as usize).clamp(3, 2000);
        st.run(2, true);
        let t = best_of(3, || {
            let t = Instant::now();
            st.run(steps, true);
            t.elapsed().as_secs_f64()
        });
        ((nx * ny * steps) as f64 / t, st.bytes_per_cell_update())
    })
}

fn zone() -> RectMm {
    // 300 x 80 mm sheet, 6 mm seal band
    RectMm { x0: 6.0, y0: 6.0, x1: 294.0, y1: 74.0 }
}

fn turning_field() -> FaceField {
    let mut values = Vec::new();
    let (nx, ny) = (61, 17);
    for _j in 0..ny {
        for i in 0..nx {
            values.push(Tensor2::from_angle((90.0 * (5.0 * i as f64) / 300.0f64).to_radians(), 1.0));
        }
    }
    FaceField::Grid(fspa::field::GridField { nx, ny, x0: 0.0, y0: 0.0, dx: 5.0, dy: 5.0, values })
}

struct Row {
    wall: f64,
    steps: u64,
    t: f64,
    settled: bool,
    frac: f64,
    period: f64,
    orient: f64,
}

fn run_case(field: &FaceField, settings: &PatternSettings) -> Row {
    let src = TextureSource::Turing(field.clone());
    let job = FaceJob { face: Face::Top, source: &src, zone: zone(), valve: None, mask: None, settings };
    let t0 = Instant::now();
    let (p, _) = generate(&job, "bench", &Silent).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let r = p.run.unwrap();
    Row {
        wall,
        steps: r.steps,
        t: r.simulated_time,
        settled: r.settled,
        frac: (p.metrics.stiff_fraction - 0.5).abs(),
        period: p.metrics.period_error.unwrap_or(f64::NAN),
        orient: p.metrics.orientation_error_deg.unwrap_or(f64::NAN),
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    println!(
        "machine: {} ({} threads available)\n",
        cpu_name(),
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
    );

    println!("### Memory bandwidth (STREAM-style, 256 MiB arrays, best of 5)\n");
    println!("| threads | copy GB/s | triad GB/s |\n|---|---|---|");
    let mut bw = [0.0; 3];
    for threads in [1, 2] {
        let (c, t) = bandwidth(threads);
        bw[threads] = c.max(t);
        println!("| {threads} | {c:.1} | {t:.1} |");
    }

    println!("\n### Stepper throughput (uniform-ish field, both species, cfl 0.5, best of 3)\n");
    println!(
        "| grid | state+coeff MiB | threads | Mcell-updates/s | bytes/update | bandwidth bound Mcell/s | share of bound |"
    );
    println!("|---|---|---|---|---|---|---|");
    let grids: &[(usize, usize)] =
        if quick { &[(288, 68), (1000, 1000)] } else { &[(288, 68), (1000, 1000), (5000, 5000)] };
    for &(nx, ny) in grids {
        for threads in [1, 2] {
            let (rate, bytes) = throughput(nx, ny, threads);
            let bound = bw[threads] * 1e9 / bytes as f64;
            let mib = ((nx + 2) * (ny + 2) * (bytes + 8)) as f64 / (1 << 20) as f64;
            println!(
                "| {nx} x {ny} | {mib:.1} | {threads} | {:.0} | {bytes} | {:.0} | {:.2} |",
                rate / 1e6,
                bound / 1e6,
                rate / bound
            );
        }
    }

    println!(
        "\n### Run time against error: 300 x 80 mm sheet, 10 mm pitch, default settling (flip rate < 1 % / 100 t, t >= 500, cap 3000)\n"
    );
    println!(
        "| field | cells/pitch | cfl | cells | wall s | steps | t settled | |fraction - 0.5| | period error | orientation error deg |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let uniform = FaceField::Uniform(Tensor2::from_angle(45f64.to_radians(), 1.0));
    let turning = turning_field();
    let cpps: &[f64] = if quick { &[6.0, 10.0] } else { &[5.0, 6.0, 8.0, 10.0, 12.0, 16.0] };
    let cfls: &[f64] = if quick { &[0.5] } else { &[0.25, 0.5, 0.9] };
    for (name, field) in [("uniform 45", &uniform), ("turning 0-90", &turning)] {
        for &cpp in cpps {
            for &cfl in cfls {
                let s = PatternSettings { cells_per_pitch: cpp, cfl, ..Default::default() };
                let cells = (288.0 * cpp / 10.0).round() * (68.0 * cpp / 10.0).round();
                let r = run_case(field, &s);
                println!(
                    "| {name} | {cpp} | {cfl} | {cells:.0} | {:.2} | {} | {:.0}{} | {:.4} | {:+.3} | {:.2} |",
                    r.wall,
                    r.steps,
                    r.t,
                    if r.settled { "" } else { " (cap)" },
                    r.frac,
                    r.period,
                    r.orient
                );
            }
        }
    }

    println!(
        "\n### Pitch calibration: settled period / requested pitch (16 cells per pitch, cfl 0.5, t = 3000, seeds 1-3)\n"
    );
    println!("| fibre angle deg | period / pitch (seed 1, 2, 3) |\n|---|---|");
    let angles: &[f64] = if quick { &[0.0] } else { &[0.0, 30.0, 45.0, 90.0] };
    for &deg in angles {
        let mut ratios = Vec::new();
        for seed in 1..=3u64 {
            let s = PatternSettings {
                cells_per_pitch: 16.0,
                seed,
                settle: Settle { flip_tolerance: 1e-6, min_time: 3000.0, max_time: 3000.0, ..Default::default() },
                ..Default::default()
            };
            let r = run_case(&FaceField::Uniform(Tensor2::from_angle(deg.to_radians(), 1.0)), &s);
            ratios.push(format!("{:.3}", 1.0 + r.period));
        }
        println!("| {deg} | {} |", ratios.join(", "));
    }

    println!("\n### Texture error against simulated time (uniform 45 and turning, 10 cells per pitch, cfl 0.5)\n");
    println!(
        "| field | t | wall s | |fraction - 0.5| | period error | orientation error deg |\n|---|---|---|---|---|---|"
    );
    let times: &[f64] = if quick { &[500.0, 1000.0] } else { &[250.0, 500.0, 1000.0, 2000.0, 4000.0] };
    for (name, field) in [("uniform 45", &uniform), ("turning 0-90", &turning)] {
        for &t in times {
            let s = PatternSettings {
                settle: Settle { flip_tolerance: 1e-9, min_time: t, max_time: t, ..Default::default() },
                ..Default::default()
            };
            let r = run_case(field, &s);
            println!("| {name} | {t:.0} | {:.2} | {:.4} | {:+.3} | {:.2} |", r.wall, r.frac, r.period, r.orient);
        }
    }
}
