"""Code verification of `model = "shell"` against CalculiX (issue 11): the same equations solved
by two independent codes on half pillows.

usage: python3 benches/calculix.py [--cases bare,0,45,90] [--meshes 10,5] [--procedure quasi-static|static]
                                  [--length 300] [--width 40] [--pressure 20]
                                  [--boundary clamped-start|free] [--seal 0.1]
                                  [--diagonals union-jack|rising|falling|per-face] [--element s6|s8r]
                                  [--deck half|full]
                                  [--ccx ccx] [--threads N] [--keep DIR] [--json FILE]

Each case is a pillow of --length x --width mm (default 300 x 40), seal band --seal mm (default
0.1; a band below a quarter of the mesh size is not meshed: the faces meet at the outline), no valve,
start end clamped (or free on a 3-2-1 support), at --pressure kPa (default 20; a case written
`90@0.5` has its own pressure), both faces of one continuous material: bare TPU, or the
Dyneema/TPU composite of eq 7 at one fibre angle on both faces (mirror-symmetric about the
mid-plane), or `helix`: +45 degree fibres on the top face and -45 on the bottom (the twisting
pillow, symmetric under the half turn about the sheet's centre line), or `c-bend`: fibres along
the sheet on the top face and across it on the bottom (a pillow that bends and has neither
symmetry, so CalculiX always gets both faces), or `axial-bare`: fibres along the sheet on the top
face and a bare bottom (the classical C-bend's faces as continua; both faces in CalculiX too).
For each mesh size h:
  - fspa simulates the whole pillow (`fspa simulate`, model = "shell", mesh_size_mm = h);
  - `fspa export --format inp --half` writes the top face with the seam held at z = 0 (for the
    helix `--half-turn`: the top face with each seam node tied to its image across the centre
    line), or with `--deck full` both faces (each face its own seam nodes, tied in displacement),
    and CalculiX (Debian's calculix-ccx) solves it;
  - the same measures are taken from both results by this script (meshio reads fspa's VTK,
    the .frd parser below reads CalculiX's nodal displacements): one-face height at mid length
    (largest z of the top face within h/2 of x = L/2), free-end shortening (minus the x
    displacement of the free end's centre, the end seam at y = W/2, less that of the start's),
    tip sideways shift (its y displacement, less the start's) and twist (the turn about x of the
    free end's seam, in the y-z plane: of the chord between its corners, fspa's own measure,
    and of the chord between its quarter points, away from the corners' singular points; zero
    by symmetry but for the helix) and bend (fspa's bend angle: the turn toward +z between the
    centreline's chords over 0.1-0.3 L and 0.7-0.9 L, divided by 0.6, each chord between the
    seam nodes nearest its ends; and the same with the seams interpolated to the exact stations,
    which does not move with the mesh).
--diagonals sets fspa's `[simulation] diagonals` (the deck has fspa's mesh, so CalculiX's too):
`rising` runs every cell's diagonal along +45 degree fibres, `per-face` each face's along its own
(`["rising", "falling"]`, the helix's). --element s8r exports the deck with
`fspa export --element s8r`: the structured mesh's cells as CalculiX's quadratic S8R
quadrilaterals (each pair of triangles across a cell's diagonal), the same shell equations with
reduced integration, which converge on far coarser meshes than S6 (BENCHMARKS.md, "Code
verification at 45 degrees").
Prints a table (markdown) of every case and mesh with both codes' values, their differences and
run times. Needs `cargo build --release` first.
"""
import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import meshio
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
FSPA = ROOT / "target" / "release" / "fspa"
L, W, P = 300.0, 40.0, 20.0
SEAL = 0.1
BOUNDARY = "clamped-start"
PROCEDURE = "quasi-static"
DIAGONALS = "union-jack"
ELEMENT = "s6"
DECK = "half"


def name(case, h, p):
    return f"cx-{case}-{p:g}kpa-h{str(h)}".replace(".", "p")


def scene(case, h, p):
    bottom = 'kind = "same-as-top"'
    if case == "bare":
        top = 'kind = "bare"'
    elif case == "helix":
        top = 'kind = "uniform"\nangle_deg = 45'
        bottom = 'kind = "uniform"\nangle_deg = -45'
    elif case == "c-bend":
        top = 'kind = "uniform"\nangle_deg = 0'
        bottom = 'kind = "uniform"\nangle_deg = 90'
    elif case == "axial-bare":
        top = 'kind = "uniform"\nangle_deg = 0'
        bottom = 'kind = "bare"'
    else:
        top = f'kind = "uniform"\nangle_deg = {case}'
    diagonals = '["rising", "falling"]' if DIAGONALS == "per-face" else f'"{DIAGONALS}"'
    return f"""version = 1
name = "{name(case, h, p)}"
[sheet]
length_mm = {L}
width_mm = {W}
seal_band_mm = {SEAL}
[sheet.valve]
end = "none"
[orientation.top]
{top}
[orientation.bottom]
{bottom}
[simulation]
model = "shell"
mesh_size_mm = {h}
pressures_kpa = [{p:g}]
boundary = "{BOUNDARY}"
diagonals = {diagonals}
"""


def measures(ref, x, top_nodes, h):
    """The measures from reference and deformed positions (n x 3).

    Shortening and sideways shift are those of the free end's centre (the end seam at y = W/2)
    relative to the start's: the seam corners, where the side seams meet the end seams, are
    singular points of both codes' shells, and a mean over the end seam's nodes carried their
    slowly converging displacements into the measure (BENCHMARKS.md, "Code verification in
    bending"). Where the seal band is meshed (at least a quarter of the mesh size, as fspa
    meshes it), the ends are the chamber's end seams (x = SEAL and L - SEAL) and the twist's
    chord spans the chamber (y = SEAL to W - SEAL): the band outside the seam is a free flap,
    whose turn is not the chamber's."""
    band = SEAL if SEAL >= 0.25 * float(h) else 0.0
    quarter = (W - 2 * band) / 4
    # the chamber's nodes only (a twisting pillow's band edge stands above its chamber)
    top_nodes = top_nodes & np.all((ref[:, :2] >= np.array([band, band]) - 1e-6)
                                   & (ref[:, :2] <= np.array([L - band, W - band]) + 1e-6), axis=1)
    u = x - ref
    mid = np.abs(ref[:, 0] - L / 2) <= float(h) / 2 + 1e-9
    sel = mid & top_nodes

    def centre(x0):
        on = top_nodes & (np.abs(ref[:, 0] - x0) < 1e-6)
        ys, o = ref[on, 1], np.argsort(ref[on, 1])
        return [float(np.interp(W / 2, ys[o], u[on, c][o])) for c in (0, 1)]

    height = float(x[sel, 2].max())
    (ex, ey), (sx, sy) = centre(L - band), centre(band)

    def twist(a, b):
        on = top_nodes & (np.abs(ref[:, 0] - (L - band)) < 1e-6)
        ys, o = ref[on, 1], np.argsort(ref[on, 1], kind="stable")
        at = [np.array([float(np.interp(y, ys[o], x[on, c][o])) for c in (1, 2)]) for y in (a, b)]
        d = at[1] - at[0]
        return float(np.degrees(np.arctan2(d[1], d[0])))

    def chord_turn(c):
        # the turn toward +z from the chord c(0.1)-c(0.3) to the chord c(0.7)-c(0.9), over 0.6,
        # `c(share)` the centreline's (x, z) at that share of the length
        u, v = c(0.3) - c(0.1), c(0.9) - c(0.7)
        return float(np.degrees(np.arctan2(u[0] * v[1] - u[1] * v[0], u @ v)) / 0.6)

    def bend():
        # fspa's bend angle: the turn in the x-z plane, toward +z, from the centreline's chord over
        # 0.1-0.3 L to its chord over 0.7-0.9 L, divided by 0.6 (the centreline: the midpoints of
        # the long seams' nodes at the x nearest each share of the length)
        seam = top_nodes & (np.abs(ref[:, 1] - band) < 1e-6)
        xs = np.unique(ref[seam, 0])

        def c(share):
            x0 = xs[np.argmin(np.abs(xs - share * L))]
            at = top_nodes & (np.abs(ref[:, 0] - x0) < 1e-6)
            a, b = at & (np.abs(ref[:, 1] - band) < 1e-6), at & (np.abs(ref[:, 1] - (W - band)) < 1e-6)
            return 0.5 * (x[a].mean(axis=0) + x[b].mean(axis=0))[[0, 2]]

        return chord_turn(c)

    def bend_exact():
        # the same turn with the stations at exactly 0.1, 0.3, 0.7 and 0.9 L: each long seam's
        # deformed x and z interpolated linearly along it in the reference x, the centreline the
        # mean of the two seams (a measure that does not move with the mesh's nodes)
        def seam_at(y0, share):
            on = top_nodes & (np.abs(ref[:, 1] - y0) < 1e-6)
            xs, o = ref[on, 0], np.argsort(ref[on, 0], kind="stable")
            return np.array([float(np.interp(share * L, xs[o], x[on, c][o])) for c in (0, 2)])

        def c(share):
            return 0.5 * (seam_at(band, share) + seam_at(W - band, share))

        return chord_turn(c)

    return {"height": height, "shortening": sx - ex, "sideways": ey - sy,
            "twist": twist(band, W - band), "twist_quarter": twist(band + quarter, W - band - quarter),
            "bend": bend(), "bend_exact": bend_exact()}


def full(case):
    """Whether CalculiX gets both faces: asked for, or a design without a half's symmetry."""
    return DECK == "full" or case in ("c-bend", "axial-bare")


def fspa_case(case, h, p, work):
    d = work / f"{case}-{p:g}kPa-h{h}"
    d.mkdir(parents=True, exist_ok=True)
    s = d / "scene.toml"
    s.write_text(scene(case, h, p))
    t0 = time.time()
    r = subprocess.run([str(FSPA), "-q", "simulate", str(s), "--out", str(d / "out")], capture_output=True, text=True)
    t_fspa = time.time() - t0
    if r.returncode != 0:
        return None, f"fspa failed: {r.stderr.strip()[:300]}", d
    # the one pressure's shape (its file name carries the pressure as fspa prints it)
    m = meshio.read(next((d / "out" / "simulate").glob("shape-*kPa.vtk")))
    x = m.points
    ref = x - m.point_data["displacement"]
    face = np.asarray(m.cell_data["face"][0]).ravel()
    tris = m.cells_dict["triangle"]
    top = np.zeros(len(x), bool)
    top[tris[face == 0].ravel()] = True
    sim = json.loads((d / "out" / "simulate" / "simulation.json").read_text())
    res = measures(ref, x, top, h)
    res.update(seconds=t_fspa, dofs=sim["solve"]["dofs"], nodes=len(x))
    half = [] if full(case) else ["--half-turn" if case == "helix" else "--half"]
    r = subprocess.run([str(FSPA), "-q", "export", "--format", "inp", *half, "--procedure", PROCEDURE,
                        "--element", ELEMENT, str(s),
                        "--out", str(d / "out")],
                       capture_output=True, text=True)
    if r.returncode != 0:
        return res, f"export failed: {r.stderr.strip()[:300]}", d
    return res, None, d


def chamber_nodes(inp):
    """The ids of the nodes of a deck's chamber elements (not of the welded band's, `E_*_SEAL`):
    on a seam the band has its own copies, tied to the faces' in displacement, and CalculiX
    reports a copy's own mid-surface, which may stand off the faces' (BENCHMARKS.md, "Code
    verification of the twist")."""
    lines = open(inp, encoding="latin-1").read().split("\n")
    seal, elements, at = set(), {}, None
    for line in lines:
        if line.startswith("*"):
            at = ("elements" if line.upper().startswith("*ELEMENT")
                  else "seal" if line.upper().startswith("*ELSET") and line.rstrip().upper().endswith("_SEAL")
                  else None)
            continue
        if at == "elements" and line.strip():
            r = [int(v) for v in line.split(",")]
            elements[r[0]] = r[1:]
        elif at == "seal" and line.strip():
            seal.update(int(v) for v in line.split(",") if v.strip())
    return {n for e, ns in elements.items() if e not in seal for n in ns}


def read_frd(path, ids=False):
    """Node coordinates and the last displacement block of an ASCII .frd file (and the nodes'
    ids, in the arrays' order, with `ids`)."""
    want = ids
    coords, disp = {}, {}
    block = None
    for line in open(path, encoding="latin-1"):
        if line.startswith("    2C"):
            block = "nodes"
            continue
        if line.startswith(" -4  DISP"):
            block = "disp"
            disp = {}
            continue
        if line.startswith(" -3"):
            block = None
            continue
        if block and line.startswith(" -1"):
            nid = int(line[3:13])
            vals = [float(line[13 + 12 * k:25 + 12 * k]) for k in range(3)]
            (coords if block == "nodes" else disp)[nid] = vals
    ids = sorted(coords)
    ref = np.array([coords[i] for i in ids])
    u = np.array([disp.get(i, [np.nan] * 3) for i in ids])
    return (ref, ref + u, np.array(ids)) if want else (ref, ref + u)


def ccx_case(d, case, h, p, ccx, threads):
    name = globals()['name'](case, h, p) + ("" if full(case) else "-half-turn" if case == "helix" else "-half")
    exp = d / "out" / "export"
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), CCX_NPROC_EQUATION_SOLVER=str(threads))
    # under `cargo test` the library path points into target/ and the toolchain; CalculiX must
    # load the system's own libraries (BLAS, ARPACK, OpenMP)
    env.pop("LD_LIBRARY_PATH", None)
    t0 = time.time()
    r = subprocess.run([ccx, "-i", name], cwd=exp, capture_output=True, text=True, env=env)
    t = time.time() - t0
    log = r.stdout + r.stderr
    frd = exp / f"{name}.frd"
    if r.returncode != 0 or not frd.exists() or "Job finished" not in log:
        tail = [l for l in log.splitlines() if l.strip()][-3:]
        return None, f"ccx did not finish ({t:.0f} s): {' | '.join(tail)}"
    ref, x, ids = read_frd(frd, ids=True)
    if np.isnan(x).any():
        return None, "ccx wrote no displacement for some nodes"
    # every chamber node: a half deck's are the top face's; in a deck of both faces each face has
    # its own seam nodes, tied to the other's, so the end seam's are there twice at the same
    # places, and the largest z at mid length is the top face's
    top = np.isin(ids, sorted(chamber_nodes(exp / f"{name}.inp")))
    res = measures(ref, x, top, h)
    res.update(seconds=t, nodes=len(x))
    return res, None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="bare,0,45,90")
    ap.add_argument("--meshes", default="10,5")
    ap.add_argument("--ccx", default="ccx")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--keep")
    ap.add_argument("--json")
    ap.add_argument("--fspa", default=str(FSPA))
    ap.add_argument("--procedure", default=PROCEDURE, choices=["quasi-static", "static"])
    ap.add_argument("--length", type=float, default=L)
    ap.add_argument("--width", type=float, default=W)
    ap.add_argument("--pressure", type=float, default=P, help="kPa")
    ap.add_argument("--boundary", default=BOUNDARY, choices=["clamped-start", "free"])
    ap.add_argument("--seal", type=float, default=SEAL,
                    help="seal band, mm (below a quarter of the mesh size the faces meet at the outline)")
    ap.add_argument("--diagonals", default=DIAGONALS, choices=["union-jack", "rising", "falling", "per-face"])
    ap.add_argument("--deck", default=DECK, choices=["half", "full"],
                    help="CalculiX's model: half the pillow by its symmetry (default) or both faces")
    ap.add_argument("--element", default=ELEMENT, choices=["s6", "s8r"])
    a = ap.parse_args()
    globals().update(L=a.length, W=a.width, P=a.pressure, BOUNDARY=a.boundary, SEAL=a.seal)
    globals()["FSPA"] = pathlib.Path(a.fspa)
    globals()["PROCEDURE"] = a.procedure
    globals().update(DIAGONALS=a.diagonals, ELEMENT=a.element, DECK=a.deck)
    if shutil.which(a.ccx) is None:
        sys.exit(f"{a.ccx} not found: apt-get install calculix-ccx")
    work = pathlib.Path(a.keep) if a.keep else pathlib.Path(tempfile.mkdtemp(prefix="fspa-ccx-"))
    rows = []
    print("| case | kPa | h, mm | fspa dofs | height fspa / ccx, mm | shortening fspa / ccx, mm | sideways fspa / ccx, mm | "
          "twist fspa / ccx, deg | twist at the quarter points | bend fspa / ccx, deg | bend at exact stations | fspa s | ccx s | note |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for spec in a.cases.split(","):
        # "case" at --pressure, or "case@kPa"
        case, _, pk = spec.partition("@")
        p = float(pk) if pk else P
        for h in [float(v) for v in a.meshes.split(",")]:
            hs = f"{h:g}"
            f, err, d = fspa_case(case, hs, p, work)
            c, cerr = (None, err) if err else ccx_case(d, case, hs, p, a.ccx, a.threads)
            row = {"case": case, "kpa": p, "h": h, "fspa": f, "ccx": c, "note": cerr or ""}
            rows.append(row)

            def pair(k):
                fv = f"{f[k]:.4g}" if f else "-"
                cv = f"{c[k]:.4g}" if c else "-"
                return f"{fv} / {cv}"
            print(f"| {case} | {p:g} | {hs} | {f['dofs'] if f else '-'} | {pair('height')} | {pair('shortening')} | "
                  f"{pair('sideways')} | {pair('twist')} | {pair('twist_quarter')} | {pair('bend')} | {pair('bend_exact')} | "
                  f"{f['seconds'] if f else 0:.1f} | {c['seconds'] if c else 0:.0f} | {row['note']} |", flush=True)
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
