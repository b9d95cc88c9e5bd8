//! The outline pillow mesh's quality and cost (run: `cargo bench --bench outline_mesh`).
//!
//! Meshes samples/finger.svg and samples/trefoil.svg (4 mm seal bands) as pillows along their
//! actuator axes at cell sizes 5, 2 and 1 mm by `fspa::mesh::pillow_outline` and prints, per mesh, the nodes,
//! triangles, smallest angle, largest aspect ratio (longest edge over the height on it; 1.15 for
//! an equilateral triangle) and the time, the best of three.

use std::path::Path;
use std::time::Instant;

use fspa::geom::Polygon;
use fspa::mesh::outline::OutlineAxis;
use fspa::mesh::{Zone, pillow_outline};
use fspa::outline::{OutlineOptions, outline_from_file};
use kurbo::Point;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    println!("| outline | h mm | nodes | triangles | smallest angle deg | largest aspect | time ms |");
    println!("|---|---|---|---|---|---|---|");
    for name in ["finger", "trefoil"] {
        let path = root.join(format!("samples/{name}.svg"));
        let bytes = std::fs::read(&path).expect("sample outline");
        let o = outline_from_file(&bytes, &path, &OutlineOptions::default()).expect("outline");
        let chamber = fspa::offset::offset(&[Polygon { outer: o.ring.clone(), holes: vec![] }], -4.0, 0.04);
        // the actuator's axis: the finger's from its valve end to its tip, the trefoil's from
        // the valley along -x (its valve) to the lobe along +x
        let axis = if name == "finger" {
            OutlineAxis::along(Point::new(5.0, 25.0), Point::new(205.0, 25.0))
        } else {
            OutlineAxis::along(Point::new(55.0, 75.0), Point::new(145.0, 75.0))
        };
        for h in [5.0, 2.0, 1.0] {
            let mut best = f64::INFINITY;
            let mut mesh = None;
            for _ in 0..3 {
                let t = Instant::now();
                let m = pillow_outline(&o.ring, Some(&chamber[0].outer[..]), h, &|_, _| Zone::Texture, &axis)
                    .unwrap_or_else(|e| panic!("{}", e.0));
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
