//! The outline pillow mesh's quality and cost (run: `cargo bench --bench outline_mesh`).
//!
//! Meshes samples/finger.svg (4 mm seal band) and samples/trefoil.svg's chamber ring alone at
//! cell sizes 5, 2 and 1 mm by `fspa::mesh::pillow_outline` and prints, per mesh, the nodes,
//! triangles, smallest angle, largest aspect ratio (longest edge over the height on it; 1.15 for
//! an equilateral triangle) and the time, the best of three.

use std::path::Path;
use std::time::Instant;

use fspa::geom::Polygon;
use fspa::mesh::{Zone, pillow_outline};
use fspa::outline::{OutlineOptions, outline_from_file};

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    println!("| outline | h mm | nodes | triangles | smallest angle deg | largest aspect | time ms |");
    println!("|---|---|---|---|---|---|---|");
    for name in ["finger", "trefoil"] {
        let path = root.join(format!("samples/{name}.svg"));
        let bytes = std::fs::read(&path).expect("sample outline");
        let o = outline_from_file(&bytes, &path, &OutlineOptions::default()).expect("outline");
        let chamber = fspa::offset::offset(&[Polygon { outer: o.ring.clone(), holes: vec![] }], -4.0, 0.04);
        for h in [5.0, 2.0, 1.0] {
            // the trefoil is not an outline the shell model takes (lines across x cross it four
            // times): its chamber alone is meshed, as one face without a band
            let (ring, band) =
                if name == "finger" { (&o.ring, Some(&chamber[0].outer[..])) } else { (&chamber[0].outer, None) };
            let mut best = f64::INFINITY;
            let mut mesh = None;
            for _ in 0..3 {
                let t = Instant::now();
                let m = match pillow_outline(ring, band, h, &|_, _| Zone::Texture) {
                    Ok(m) => m,
                    Err(e) if name == "trefoil" => {
                        println!("| {name} | {h} | refused: {} | | | | |", e.0);
                        break;
                    }
                    Err(e) => panic!("{}", e.0),
                };
                best = best.min(t.elapsed().as_secs_f64());
                mesh = Some(m);
            }
            let Some(m) = mesh else { break };
            let (angle, aspect) = m.quality();
            println!(
                "| {name} | {h} | {} | {} | {angle:.1} | {aspect:.2} | {:.1} |",
                m.nodes.len(),
                m.tris.len(),
                1e3 * best
            );
        }
    }
}
