"""Independent check of an outline sheet's heat-press layout (and stitches) with ezdxf.

Usage: check_outline_layout.py LAYOUT.dxf [--stitches PLAN.csv]
Reads the FACES, FOLD, PATCHES and VALVE layers. Checks and reports:
- the two faces' outlines; with a fold line, how far the bottom face reflected across it lies from
  the top face (the fold maps one face onto the other);
- every patch ring inside one face, its clearance to that face's outline (the seal band), and any
  patch vertex inside a valve zone or inlet;
- with a stitch plan (fspa's CSV, layout frame mm): every needle point inside a face, and its
  clearance to the outline.
Prints a JSON summary.
"""
import json
import math
import sys

import ezdxf


def point_in_ring(p, r):
    x, y = p
    inside = False
    n = len(r)
    for i in range(n):
        (x1, y1), (x2, y2) = r[i], r[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def dist_to_ring(p, r):
    best = math.inf
    n = len(r)
    for i in range(n):
        (ax, ay), (bx, by) = r[i], r[(i + 1) % n]
        dx, dy = bx - ax, by - ay
        t = ((p[0] - ax) * dx + (p[1] - ay) * dy) / max(dx * dx + dy * dy, 1e-300)
        t = min(1.0, max(0.0, t))
        best = min(best, math.hypot(p[0] - ax - t * dx, p[1] - ay - t * dy))
    return best


def main():
    path = sys.argv[1]
    doc = ezdxf.readfile(path)
    rings = {}
    fold_y = None
    for e in doc.modelspace().query("LWPOLYLINE"):
        pts = [(p[0], p[1]) for p in e.get_points("xy")]
        layer = e.dxf.layer
        if layer == "FOLD" and not e.closed:
            ys = {round(y, 9) for _, y in pts}
            assert len(ys) == 1, f"the fold line is not level: {pts}"
            fold_y = pts[0][1]
        elif e.closed:
            rings.setdefault(layer, []).append(pts)
    faces = rings.get("FACES", [])
    assert len(faces) == 2, f"{len(faces)} face outlines, want 2"
    out = {"faces": 2, "fold_y_mm": fold_y, "face_area_mm2": []}
    for f in faces:
        a = 0.5 * sum(f[i][0] * f[(i + 1) % len(f)][1] - f[(i + 1) % len(f)][0] * f[i][1] for i in range(len(f)))
        out["face_area_mm2"].append(abs(a))
    if fold_y is not None:
        mirrored = [(x, 2.0 * fold_y - y) for x, y in faces[1]]
        out["fold_mismatch_mm"] = max(min(math.dist(p, q) for q in faces[0]) for p in mirrored)
    valves = rings.get("VALVE", [])
    clearance, outside, in_valve = math.inf, 0, 0
    patches = rings.get("PATCHES", [])
    for r in patches:
        owner = [f for f in faces if point_in_ring(r[0], f)]
        if not owner:
            outside += 1
            continue
        for p in r:
            clearance = min(clearance, dist_to_ring(p, owner[0]))
            if any(point_in_ring(p, v) and dist_to_ring(p, v) > 0.01 for v in valves):
                in_valve += 1
    out.update({"patch_rings": len(patches), "patches_outside": outside, "patch_clearance_mm": clearance,
                "patch_vertices_in_valve": in_valve})
    if "--stitches" in sys.argv:
        lines = open(sys.argv[sys.argv.index("--stitches") + 1]).read().splitlines()
        header = lines[1].split(",")
        col = {name: header.index(name) for name in ("command", "x_mm", "y_mm")}
        sc, so, n = math.inf, 0, 0
        for ln in lines[2:]:
            c = ln.split(",")
            if c[col["command"]] != "stitch":
                continue
            p = (float(c[col["x_mm"]]), float(c[col["y_mm"]]))
            n += 1
            owner = [f for f in faces if point_in_ring(p, f)]
            if not owner:
                so += 1
                continue
            sc = min(sc, dist_to_ring(p, owner[0]))
        out.update({"stitches": n, "stitches_outside": so, "stitch_clearance_mm": sc})
    print(json.dumps(out))


if __name__ == "__main__":
    main()
