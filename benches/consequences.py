"""What the default fabric bending rigidity changes in the samples' results (issue 11, item 5).

usage: python3 benches/consequences.py [--fspa target/release/fspa] [--dir DIR]
                                       [--samples twist-stripes,c-bend,...] [--verify c-bend,twist]
                                       [--json FILE]

Each simulating sample is run twice with the same binary and settings: as shipped (the default
`simulation.model = "fabric"`, the Dyneema preset's patch at 0.113 N mm, the laminate 0.369 N mm)
and with the patch bending as a plate of the laminate's modulus, `[materials.stiff]
bending_rigidity_nmm = 15` (the laminate then 15.26 N mm: the previous model's value, as in
benches/rigidity.py). Everything else is the sample's own, so the difference between the two rows
is the rigidity's alone. Optimised samples are optimised anew in each model (the optimiser's
results are among what the default changes). `fspa simulate` gives each design's measures at the
sample's pressures; the samples named by `--verify` are also verified, on the texture meshes one
level coarser than the default (`[verify] texture_mesh_mm = 5`, `texture_edge_mm = 1.25`), for the
texture's retention and the classical stripes' baseline.
Needs `cargo build --release` first. Prints Markdown tables.
"""
import argparse
import json
import pathlib
import re
import shutil
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent

PLATE = """
[materials.stiff]
name = "Dyneema, bending as a plate"
youngs_modulus_mpa = 8000
poisson_ratio = 0.49
thickness_mm = 0.25
bending_rigidity_nmm = 15
"""

COARSER = """
[verify]
texture_mesh_mm = 5
texture_edge_mm = 1.25
"""

SAMPLES = "twist-stripes,twist-stripes-small,c-bend-stripes,twist-texture-law,s-bend,c-bend,twist,finger,trefoil"


def scene_text(name, model, verify):
    text = (ROOT / "samples" / f"{name}.toml").read_text()
    text = re.sub(r'(?m)^output = ".*"$', f'output = "out-{name}"', text)
    if verify:
        # verify's own meshes one level coarser; a sample's [verify] table keeps its other keys
        if re.search(r"(?m)^\[verify\]$", text):
            text = re.sub(r"(?m)^texture_(mesh|edge)_mm = .*\n", "", text)
            text = re.sub(r"(?m)^\[verify\]$", COARSER.strip(), text)
        else:
            text += COARSER
    if model == "plate":
        if "[materials]" not in text:
            text += '\n[materials]\npreset = "dyneema-tpu"\n'
        text += PLATE
    return text


def run(fspa, args, cwd):
    t0 = time.time()
    p = subprocess.run([str(fspa), "-q", *args], cwd=cwd, capture_output=True, text=True)
    return p.returncode, time.time() - t0, (p.stderr.strip().splitlines() or [""])[-1]


MEASURES = [("inflation_height_mm", "height mm"), ("axial_shortening_mm", "shortening mm"),
            ("bend_angle_deg", "bend deg"), ("twist_deg", "twist deg"),
            ("inflection_angle_deg", "inflection deg")]


def fmt(v, digits=2):
    return "-" if v is None else f"{v:.{digits}f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fspa", default=str(ROOT / "target" / "release" / "fspa"))
    ap.add_argument("--dir", default=str(ROOT / "target" / "consequences"))
    ap.add_argument("--samples", default=SAMPLES)
    ap.add_argument("--verify", default="c-bend,twist")
    ap.add_argument("--json")
    a = ap.parse_args()
    fspa = pathlib.Path(a.fspa).resolve()
    verify = set(filter(None, a.verify.split(",")))
    rows = []
    for name in filter(None, a.samples.split(",")):
        for model in ("fabric", "plate"):
            d = pathlib.Path(a.dir) / model
            d.mkdir(parents=True, exist_ok=True)
            for svg in (ROOT / "samples").glob("*.svg"):
                shutil.copy(svg, d / svg.name)
            (d / f"{name}.toml").write_text(scene_text(name, model, name in verify))
            row = {"sample": name, "model": model}
            rc, s, last = run(fspa, ["simulate", f"{name}.toml"], d)
            row["simulate_s"], row["simulate_ok"] = s, rc == 0
            if rc == 0:
                sim = json.loads((d / f"out-{name}" / "simulate" / "simulation.json").read_text())
                row["measures"] = sim["measures"]
                row["newton"] = sim["solve"]["newton_iterations"]
                opt = d / f"out-{name}" / "optimise" / "optimisation.json"
                if opt.exists():
                    rep = json.loads(opt.read_text())["report"]
                    row["optimiser"] = (rep["initial_objective"], rep["final_objective"], rep["iterations"])
            else:
                row["error"] = last
            if name in verify:
                rc, s, last = run(fspa, ["verify", f"{name}.toml"], d)
                row["verify_s"], row["verify_ok"] = s, rc == 0
                if rc == 0:
                    row["verify"] = json.loads((d / f"out-{name}" / "verify" / "verification.json").read_text())
                else:
                    row["verify_error"] = last
            rows.append(row)
            print(f"{name} {model}: simulate {row['simulate_s']:.0f} s" +
                  (f", verify {row.get('verify_s', 0):.0f} s" if name in verify else ""), file=sys.stderr)
            if a.json:
                pathlib.Path(a.json).write_text(json.dumps(rows, indent=1))
    print("| sample | patch D, N mm | p, kPa | " + " | ".join(h for _, h in MEASURES) + " | Newton its | s |")
    print("|---|---|---|" + "---|" * len(MEASURES) + "---|---|")
    for r in rows:
        d = "0.113 (preset)" if r["model"] == "fabric" else "15 (plate)"
        if not r["simulate_ok"]:
            print(f"| {r['sample']} | {d} | - | failed: {r['error']} |" + " |" * len(MEASURES))
            continue
        for i, m in enumerate(r["measures"]):
            vals = " | ".join(fmt(m.get(k)) for k, _ in MEASURES)
            tail = f"{r['newton']} | {r['simulate_s']:.1f}" if i == 0 else " | "
            if i == 0 and "optimiser" in r:
                tail += " | J {:.4g} -> {:.4g} in {} its".format(*r["optimiser"])
            print(f"| {r['sample'] if i == 0 else ''} | {d if i == 0 else ''} | {m['p_kpa']:g} | {vals} | {tail} |")
    print()
    for r in rows:
        if "verify" in r or "verify_error" in r:
            d = "0.113 (preset)" if r["model"] == "fabric" else "15 (plate)"
            if "verify_error" in r:
                print(f"- {r['sample']}, D {d}: verify failed: {r['verify_error']}")
            else:
                print(f"- {r['sample']}, D {d} ({r['verify_s']:.0f} s): {verify_line(r['verify'])}")


def verify_line(v):
    """Each case's performance at verify's pressures, the retention, the stripes' ratio and the
    estimated mesh error of a verification.json."""
    out = []
    for c in v["cases"]:
        perf = " / ".join(fmt(x) for x in c["performance"]) if c.get("performance") else f"failed: {c.get('failure')}"
        out.append(f"{c['label']} ({c['mesh_mm']:g} mm): {perf}")
    pct = lambda xs: " / ".join(f"{100 * x:.0f}" for x in xs) + " %"
    out.append("retention " + pct(v["retention"]))
    if v.get("baseline_ratio"):
        out.append("texture / stripes " + pct(v["baseline_ratio"]))
    out.append("mesh error " + pct([e["relative_error"] for e in v["mesh_error"]]))
    return "; ".join(out)


if __name__ == "__main__":
    main()
