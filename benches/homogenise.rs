//! The texture law against its cell: size (pitches), sampling and seed, and the law itself
//! beside the rule of mixtures. `cargo bench --bench homogenise` (`quick`: the default cell only).
//!
//! Prints, per configuration, the effective fibre-frame stiffness at each strength and the run
//! time; BENCHMARKS.md "The texture law" holds the figures.

use std::time::Instant;

use fspa::homogenise::{CellSettings, texture_law};
use fspa::pattern::PatternSettings;
use fspa::progress::Silent;
use fspa::scene::MaterialPreset;

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let (stiff, soft) = MaterialPreset::DyneemaTpu.materials();
    let materials = fspa::material::MaterialPair {
        stiff,
        soft,
        stiff_fraction: 0.5,
        micromechanics: Default::default(),
        texture_law: None,
    };
    // (periods, supersample, first seed, cells per pitch, seeds averaged)
    let mut configs: Vec<(f64, usize, u64, f64, usize)> = vec![(8.0, 2, 1, 10.0, 2)];
    if !quick {
        configs.extend([
            (8.0, 2, 3, 10.0, 2),
            (8.0, 2, 5, 10.0, 2),
            (6.0, 2, 1, 10.0, 2),
            (12.0, 2, 1, 10.0, 2),
            (8.0, 1, 1, 10.0, 2),
            (8.0, 3, 1, 10.0, 2),
            (8.0, 2, 1, 16.0, 2),
            (8.0, 2, 1, 10.0, 6),
        ]);
    }
    println!(
        "| cell (pitches grown) | samples per cell | seeds | cells per pitch | s | Q11 | Q22 | Q12 | Q66 | |Q16|/Q11 | stiff share | s (wall) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (periods, supersample, seed, cpp, seeds) in configs {
        let pattern = PatternSettings { pitch_mm: 10.0, cells_per_pitch: cpp, seed, ..Default::default() };
        let cell = CellSettings { periods, supersample, seeds, ..Default::default() };
        let t0 = Instant::now();
        let (_, report) = match texture_law(&pattern, &materials, &cell, &Silent) {
            Ok(r) => r,
            Err(e) => {
                println!("| {periods} | {supersample} | {seed}.. x{seeds} | {cpp} | failed: {e} |");
                continue;
            }
        };
        let dt = t0.elapsed().as_secs_f64();
        for r in &report.strengths {
            println!(
                "| {periods} | {supersample} | {seed}.. x{seeds} | {cpp} | {:.2} | {:.1} | {:.1} | {:.2} | {:.2} | {:.1e} | {:.3} | {:.1} |",
                r.strength, r.q[0][0], r.q[1][1], r.q[0][1], r.q[2][2], r.shear_coupling, r.stiff_share, dt
            );
        }
        println!(
            "rule of mixtures at s = 1: Q11 {:.1}, Q22 {:.1} MPa; cell {} mm, {} pixels",
            report.rule_of_mixtures[0], report.rule_of_mixtures[1], report.cell_mm, report.pixels
        );
    }
}
