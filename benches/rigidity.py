"""Sensitivity of the paper's measures, and of the texture's retention, to the patches' bending
rigidity (issue 11, item 4), in the default fabric model.

usage: python3 benches/rigidity.py [--rigidities 15,1.5,0.113,0.0113] [--cases twist,c-bend]
                                   [--edge 1] [--keep DIR] [--json FILE]
                                   [--verify [--texture-mesh MM --texture-edge MM]] [--fspa BINARY]

Two small pillows, 120 x 24 mm, seal band 4 mm, Dyneema patches on TPU (the preset), mesh 4 mm:
  - twist: +45 / -45 degree stripes (pitch 8 mm) on the two faces, start clamped, 20 and 30 kPa
    (samples/twist-stripes-small.toml); measure: twist at the free end;
  - c-bend: transverse stripes (pitch 8 mm, duty 0.5) on the top face, bare bottom face, free,
    20 and 30 kPa (the classical C-bend of the paper's Fig. 7a at this size); measures: the bend
    angle (`bend_angle_deg`, verify's C-bend measure: the chords over 0.1-0.3 L and 0.7-0.9 L)
    and, for comparison, the turn between the end tangents, which the end caps dominate.
For each value of `materials.stiff.bending_rigidity_nmm` (the Dyneema patch on its own; the
laminate of patch and base follows by the parallel-axis rule, simulation.json reports it), the
continuous (homogenised) design and the texture as cut (refined to `--edge` mm at every
stiff/soft interface) are simulated with `fspa simulate`; the retention is texture / continuous,
as `fspa verify` reports it, but from this one textured mesh rather than verify's three.
With `--verify` each case is run through `fspa verify` instead (its three nested texture meshes,
by default verify's own for the 8 mm pitch, 2 / 0.5, 4 / 1 and 8 / 2 mm, or `--texture-mesh` /
`--texture-edge` for the finest; pressures 20 and 30 kPa): verify's retention (texture on the
finest mesh / continuous) with its estimated mesh error.
Needs `cargo build --release` first (or `--fspa` naming another build).
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import time


ROOT = pathlib.Path(__file__).resolve().parent.parent
FSPA = ROOT / "target" / "release" / "fspa"
L, W, SEAL = 120.0, 24.0, 4.0


def scene(case, d_s, design, edge):
    if case == "twist":
        faces = 'kind = "stripes"\nangle_deg = 45\n[orientation.bottom]\nkind = "stripes"\nangle_deg = -45'
        boundary = "clamped-start"
    else:
        faces = ('kind = "stripes"\nangle_deg = 90\npitch_mm = 8\nduty = 0.5\n'
                 '[orientation.bottom]\nkind = "bare"')
        boundary = "free"
    tex = f'design = "texture"\ntexture_edge_mm = {edge}\n' if design == "texture" else ""
    return f"""version = 1
name = "rig-{case}-{design}"
[sheet]
length_mm = {L}
width_mm = {W}
seal_band_mm = {SEAL}
[sheet.valve]
end = "none"
[materials]
preset = "dyneema-tpu"
[materials.stiff]
name = "Dyneema"
youngs_modulus_mpa = 8000
thickness_mm = 0.25
bending_rigidity_nmm = {d_s}
[orientation.top]
{faces}
[pattern]
pitch_mm = 8
[simulation]
mesh_size_mm = 4
boundary = "{boundary}"
pressures_kpa = [20, 30]
{tex}"""


def run(case, d_s, design, edge, work):
    d = work / f"{case}-{design}-{d_s}"
    d.mkdir(parents=True, exist_ok=True)
    s = d / "scene.toml"
    s.write_text(scene(case, d_s, design, edge))
    t0 = time.time()
    r = subprocess.run([str(FSPA), "-q", "simulate", str(s), "--out", str(d / "out")], capture_output=True, text=True)
    secs = time.time() - t0
    if r.returncode != 0:
        return {"error": r.stderr.strip()[:300], "seconds": secs}
    sim = json.loads((d / "out" / "simulate" / "simulation.json").read_text())
    rows = sim["measures"]
    out = {"seconds": secs, "dofs": sim["solve"]["dofs"], "rigidities": sim["model"].get("bending_rigidity_nmm")}
    for row in rows:
        p = row["p_kpa"]
        out[p] = {
            "twist": row["twist_deg"],
            "end_turn": row["end_tangent_turn_deg"],
            "height": row["inflation_height_mm"],
            "shortening": row["axial_shortening_mm"],
            "bend": row["bend_angle_deg"],
        }
    return out


def save(path, results):
    """Every run's figures as JSON, where asked for."""
    if path:
        pathlib.Path(path).write_text(json.dumps(results, indent=1))


def run_verify(case, d_s, work, mesh, edge):
    d = work / f"{case}-verify-{d_s}"
    d.mkdir(parents=True, exist_ok=True)
    s = d / "scene.toml"
    extra = "[verify]\npressures_kpa = [20, 30]\n"
    if mesh:
        extra += f"texture_mesh_mm = {mesh}\n"
    if edge:
        extra += f"texture_edge_mm = {edge}\n"
    s.write_text(scene(case, d_s, "continuous", 1.0) + extra)
    t0 = time.time()
    r = subprocess.run([str(FSPA), "-q", "verify", str(s), "--out", str(d / "out")], capture_output=True, text=True)
    secs = time.time() - t0
    if r.returncode != 0:
        return {"error": r.stderr.strip()[-300:], "seconds": secs}
    v = json.loads((d / "out" / "verify" / "verification.json").read_text())
    return {"seconds": secs, "verification": v}


def verify_table(a, work):
    results = []
    print("| case | D patch, N mm | measure | continuous 20 / 30 kPa | texture, finest mesh | check meshes | "
          "texture keeps | mesh error | dofs, finest | s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for case in a.cases.split(","):
        for d_s in [float(v) for v in a.rigidities.split(",")]:
            r = run_verify(case, d_s, work, a.texture_mesh, a.texture_edge)
            results.append({"case": case, "d_patch": d_s, **r})
            if "error" in r:
                print(f"| {case} | {d_s:g} | | failed: {r['error']} | | | | | | {r['seconds']:.0f} |")
                sys.stdout.flush()
                continue
            v = r["verification"]
            cs = v["cases"]
            two = lambda c: " / ".join(f"{x:+.2f}" for x in c["performance"]) if c.get("performance") else "failed"
            pct = lambda xs: " / ".join(f"{100 * x:.0f}" for x in xs) + " %"
            print(f"| {case} | {d_s:g} | {v['performance']} | {two(cs[0])} | {two(cs[1])} | {two(cs[2])} and {two(cs[3])} | "
                  f"{pct(v['retention'])} | {pct([e['relative_error'] for e in v['mesh_error']])} | {cs[1]['dofs']} | "
                  f"{r['seconds']:.0f} |")
            sys.stdout.flush()
    save(a.json, results)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rigidities", default="15,1.5,0.113,0.0113")
    ap.add_argument("--cases", default="c-bend,twist")
    ap.add_argument("--edge", type=float, default=1.0)
    ap.add_argument("--keep")
    ap.add_argument("--json")
    ap.add_argument("--fspa", help="the fspa binary (default: target/release/fspa)")
    ap.add_argument("--verify", action="store_true")
    ap.add_argument("--texture-mesh", type=float)
    ap.add_argument("--texture-edge", type=float)
    a = ap.parse_args()
    global FSPA
    if a.fspa:
        FSPA = pathlib.Path(a.fspa).resolve()
    work = pathlib.Path(a.keep) if a.keep else pathlib.Path(tempfile.mkdtemp(prefix="fspa-rigidity-"))
    if a.verify:
        verify_table(a, work)
        return
    results = []
    print("| case | D patch, N mm | D laminate, N mm | p, kPa | measure | continuous | texture | retention | height cont. / tex., mm | dofs tex. | s cont. / tex. |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for case in a.cases.split(","):
        for d_s in [float(v) for v in a.rigidities.split(",")]:
            c = run(case, d_s, "continuous", a.edge, work)
            t = run(case, d_s, "texture", a.edge, work)
            results.append({"case": case, "d_patch": d_s, "continuous": c, "texture": t})
            if "error" in c or "error" in t:
                print(f"| {case} | {d_s:g} | | | | {c.get('error', '')} | {t.get('error', '')} | | | | |")
                sys.stdout.flush()
                continue
            lam = (t.get("rigidities") or {}).get("patch_on_base", "")
            for p in (20, 30):
                for key in (["twist"] if case == "twist" else ["end_turn", "bend"]):
                    cv, tv = c[p][key], t[p][key]
                    ret = tv / cv if abs(cv) > 1e-9 else float("nan")
                    print(f"| {case} | {d_s:g} | {lam if isinstance(lam, str) else f'{lam:.3f}'} | {p} | {key} | "
                          f"{cv:+.2f} | {tv:+.2f} | {ret:.2f} | {c[p]['height']:.2f} / {t[p]['height']:.2f} | "
                          f"{t['dofs']} | {c['seconds']:.1f} / {t['seconds']:.1f} |")
            sys.stdout.flush()
    save(a.json, results)


if __name__ == "__main__":
    main()
