//! End-to-end tests of the embroidery target (issue 4): the DST and EXP files read back by
//! pyembroidery against the plan, the inspector against pyembroidery on commercial files,
//! determinism, and bad input.

mod common;

use common::*;

fn run_sample(out: &std::path::Path) {
    ok(fspa(&["-q", "run", "samples/turning-embroidery.toml", "--out", out.to_str().unwrap()]));
}

#[test]
fn the_stitch_files_match_the_plan_in_pyembroidery() {
    let tmp = TempDir::new("emb");
    let out = tmp.path().join("out");
    run_sample(&out);
    let e = out.join("embroidery");
    let check: serde_json::Value = serde_json::from_str(&py(
        "check_stitches.py",
        &[
            e.join("turning-embroidery-stitches.csv").to_str().unwrap(),
            e.join("turning-embroidery.dst").to_str().unwrap(),
            e.join("turning-embroidery.exp").to_str().unwrap(),
            "12.1",
        ],
    ))
    .unwrap();
    assert!(check["max_deviation_mm"].as_f64().unwrap() <= 0.05 + 1e-9);
    let ws = json(&e.join("turning-embroidery-worksheet.json"));
    assert_eq!(ws["stitches"], check["stitches"]);
    assert_eq!(ws["trims"], check["trims_exp"]);
    assert!(ws["longest_stitch_mm"].as_f64().unwrap() <= 5.0 + 1e-9, "{ws}");
    assert!(ws["extents_mm"][0].as_f64().unwrap() <= ws["field_mm"][0].as_f64().unwrap());
    assert!(ws["run_time_min"].as_f64().unwrap() > 1.0 && ws["needle_thread_m"].as_f64().unwrap() > 1.0);
    // every region got rows (none needed the outline fallback on this texture)
    let ej = json(&e.join("embroidery.json"));
    for r in ej["regions"].as_array().unwrap() {
        assert!(r["rows"].as_u64().unwrap() > 0 && r["fallback"].is_null(), "{r}");
    }
    // fspa's own inspector agrees with pyembroidery on fspa's files
    for f in ["turning-embroidery.dst", "turning-embroidery.exp"] {
        let p = e.join(f);
        let ours: serde_json::Value =
            serde_json::from_str(&ok(fspa(&["-q", "--json", "inspect", p.to_str().unwrap()]))).unwrap();
        let theirs: serde_json::Value = serde_json::from_str(&py("read_stitches.py", &[p.to_str().unwrap()])).unwrap();
        assert_eq!(ours["stitches"], theirs["stitches"], "{f}");
        assert_eq!(ours["colour_changes"], theirs["colour_changes"], "{f}");
        assert!(ours["header_mismatches"].as_array().unwrap().is_empty(), "{ours}");
    }
}

#[test]
fn inspect_reads_commercial_files_as_pyembroidery_does() {
    for f in ["Hopea.DST", "Hopea.exp"] {
        let p = root().join("tests/data/embroidery").join(f);
        let ours: serde_json::Value =
            serde_json::from_str(&ok(fspa(&["-q", "--json", "inspect", p.to_str().unwrap()]))).unwrap();
        let theirs: serde_json::Value = serde_json::from_str(&py("read_stitches.py", &[p.to_str().unwrap()])).unwrap();
        assert_eq!(ours["stitches"], 4044, "{f}");
        assert_eq!(ours["stitches"], theirs["stitches"], "{f}");
        assert_eq!(ours["jumps"], theirs["jumps"], "{f}");
        assert_eq!(ours["colour_changes"], 1, "{f}");
        assert_eq!(ours["colour_changes"], theirs["colour_changes"], "{f}");
        assert_eq!(ours["bounds"], serde_json::json!([-599, 599, -246, 246]), "{f}");
        assert_eq!(ours["bounds"], theirs["bounds"], "{f}");
        if f.ends_with("DST") {
            assert_eq!(ours["has_end"], true);
            assert!(ours["header_mismatches"].as_array().unwrap().is_empty(), "{ours}");
        }
    }
    let tmp = TempDir::new("inspect-bad");
    let bad = tmp.path().join("bad.dst");
    std::fs::write(&bad, b"not a stitch file").unwrap();
    let o = fspa(&["inspect", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("512-byte"));
}

#[test]
fn embroidery_outputs_are_byte_identical_across_runs() {
    let tmp = TempDir::new("emb-det");
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_sample(&a);
    ok(fspa(&["-q", "run", "samples/turning-embroidery.toml", "--out", b.to_str().unwrap(), "--force"]));
    for f in files_below(&a.join("embroidery")) {
        let (x, y) = (
            std::fs::read(a.join("embroidery").join(&f)).unwrap(),
            std::fs::read(b.join("embroidery").join(&f)).unwrap(),
        );
        assert_eq!(x, y, "{} differs", f.display());
    }
}

#[test]
fn bad_embroidery_input_is_refused() {
    let tmp = TempDir::new("emb-bad");
    let out = tmp.path().join("out");
    // nothing to embroider
    let scene = write_scene(
        tmp.path(),
        "bare.toml",
        "version = 1\n[sheet]\nlength_mm = 200\nwidth_mm = 60\n[orientation.top]\nkind = \"bare\"\n[fabrication]\ntargets = [\"embroidery\"]\n",
    );
    let o = fspa(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("nothing to embroider"), "{}", stderr(&o));
    assert!(!out.exists());
    // a design bigger than the field
    let small = tmp.path().join("small-hoop.toml");
    std::fs::write(
        &small,
        "kind = \"embroidery-machine\"\nname = \"Small hoop\"\nfield_length_mm = 200\nfield_width_mm = 200\nmax_stitch_mm = 12.1\nmax_jump_mm = 12.1\ntrim_after_jumps = 3\nspeed_spm = 800\ntrim_seconds = 3\n",
    )
    .unwrap();
    let o = fspa(&[
        "cam",
        "--target",
        "embroidery",
        "samples/turning-embroidery.toml",
        "--machine",
        small.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("mm too long") && err.contains("Small hoop"), "{err}");
    assert!(!out.exists());
    // a machine profile past the DST record limit
    std::fs::write(
        &small,
        std::fs::read_to_string(&small).unwrap().replace("max_stitch_mm = 12.1", "max_stitch_mm = 15"),
    )
    .unwrap();
    let o = fspa(&[
        "cam",
        "--target",
        "embroidery",
        "samples/turning-embroidery.toml",
        "--machine",
        small.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("12.1"), "{}", stderr(&o));
    // a pitch too fine for two rows of the thread
    let text = std::fs::read_to_string(root().join("samples/turning-embroidery.toml"))
        .unwrap()
        .replace("pitch_mm = 10", "pitch_mm = 2.5");
    let text = text.replace("turning-field.csv", &root().join("samples/turning-field.csv").display().to_string());
    let fine = write_scene(tmp.path(), "fine.toml", &text);
    let o = fspa(&["run", fine.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("tatami rows"), "{}", stderr(&o));
}

#[test]
fn the_known_good_vector_reads_back_in_pyembroidery() {
    // The byte-exact vector is a unit test; here its files go through the independent reader.
    let tmp = TempDir::new("vector");
    let plan = tmp.path().join("v.csv");
    std::fs::write(&plan, "# fspa stitch plan of TEST; design origin (machine start) at x_mm = 0, y_mm = 0\ncommand,x_mm,y_mm\nstitch,0,0\nstitch,10,0\nstitch,10,10\nstitch,0,10\nstitch,0,0\ntrim,0,0\njump,20,0\nstitch,20,0\nstitch,20,5\nend,20,5\n").unwrap();
    let dst: Vec<u8> = {
        let mut h = String::from(
            "LA:TEST            \rST:     13\rCO:  0\r+X:  200\r-X:    0\r+Y:  100\r-Y:    0\rAX:+  200\rAY:+   50\rMX:+    0\rMY:+    0\rPD:******\r",
        );
        h.push('\u{1a}');
        let mut b = h.into_bytes();
        b.resize(512, b' ');
        for r in [
            "000003", "090407", "902023", "06080b", "601013", "428183", "424283", "428183", "090487", "090487",
            "000003", "405023", "0000f3",
        ] {
            for k in 0..3 {
                b.push(u8::from_str_radix(&r[2 * k..2 * k + 2], 16).unwrap());
            }
        }
        b
    };
    std::fs::write(tmp.path().join("v.dst"), &dst).unwrap();
    let exp = [
        0x00u8, 0x00, 0x64, 0x00, 0x00, 0x64, 0x9c, 0x00, 0x00, 0x9c, 0x80, 0x80, 0x07, 0x00, 0x80, 0x04, 0x64, 0x00,
        0x80, 0x04, 0x64, 0x00, 0x00, 0x00, 0x00, 0x32,
    ];
    std::fs::write(tmp.path().join("v.exp"), exp).unwrap();
    let d = tmp.path();
    py(
        "check_stitches.py",
        &[plan.to_str().unwrap(), d.join("v.dst").to_str().unwrap(), d.join("v.exp").to_str().unwrap(), "12.1"],
    );
}
