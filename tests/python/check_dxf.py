"""Independent check of a DXF fspa wrote, with ezdxf (strict read, audit, geometry).

Usage: check_dxf.py FILE.dxf --kind laser|layout
Prints a JSON summary; exits non-zero (with the reason) on any violation of what a laser cutter
or CAD program needs: R2000, mm units, closed LWPOLYLINEs without a repeated first vertex or
zero-length segments, no duplicate or crossing contours on the cut layers, explicit colours,
holes cut before their outlines, everything inside the page.
"""
import json
import math
import sys

import ezdxf
from ezdxf import recover  # noqa: F401  (strict readfile is used; recover only if asked)


def ring_area(pts):
    a = 0.0
    for i in range(len(pts)):
        x0, y0 = pts[i]
        x1, y1 = pts[(i + 1) % len(pts)]
        a += x0 * y1 - x1 * y0
    return 0.5 * a


def point_in_ring(p, r):
    x, y = p
    inside = False
    j = len(r) - 1
    for i in range(len(r)):
        xi, yi = r[i]
        xj, yj = r[j]
        if (yi > y) != (yj > y) and x < (xj - xi) * (y - yi) / (yj - yi) + xi:
            inside = not inside
        j = i
    return inside


def segments_cross(a, b, c, d):
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    return (o1 * o2 < -1e-12) and (o3 * o4 < -1e-12)


def bbox(r):
    xs = [p[0] for p in r]
    ys = [p[1] for p in r]
    return min(xs), min(ys), max(xs), max(ys)


def rings_cross(r1, r2):
    b1, b2 = bbox(r1), bbox(r2)
    if b1[2] < b2[0] or b2[2] < b1[0] or b1[3] < b2[1] or b2[3] < b1[1]:
        return False
    for i in range(len(r1)):
        a, b = r1[i], r1[(i + 1) % len(r1)]
        for j in range(len(r2)):
            if segments_cross(a, b, r2[j], r2[(j + 1) % len(r2)]):
                return True
    return False


def main():
    path = sys.argv[1]
    kind = sys.argv[sys.argv.index("--kind") + 1]
    doc = ezdxf.readfile(path)  # strict: raises on a malformed file
    auditor = doc.audit()
    assert not auditor.has_errors, f"audit errors: {[str(e.message) for e in auditor.errors]}"
    assert doc.dxfversion == "AC1015", f"version {doc.dxfversion}, want AC1015 (R2000)"
    assert doc.header.get("$INSUNITS") == 4, "units are not mm ($INSUNITS != 4)"
    assert doc.header.get("$MEASUREMENT") == 1, "$MEASUREMENT is not metric"
    extmin, extmax = doc.header.get("$EXTMIN"), doc.header.get("$EXTMAX")
    msp = doc.modelspace()
    layers = {l.dxf.name: l.dxf.color for l in doc.layers}
    rings = []
    texts = 0
    for e in msp:
        t = e.dxftype()
        if t == "TEXT":
            assert kind == "layout", "text in a laser cut file"
            texts += 1
            continue
        assert t == "LWPOLYLINE", f"entity {t} is not an LWPOLYLINE"
        assert e.dxf.color not in (0, 256), "entity colour is not explicit"
        assert e.dxf.color == layers[e.dxf.layer], "entity colour differs from its layer's"
        pts = [(p[0], p[1]) for p in e.get_points("xy")]
        layer = e.dxf.layer
        if e.closed:
            assert len(pts) >= 3, "closed polyline with < 3 vertices"
            assert pts[0] != pts[-1], "first vertex repeated"
            for i in range(len(pts)):
                q = pts[(i + 1) % len(pts)]
                assert math.dist(pts[i], q) > 1e-9, f"zero-length segment on {layer}"
        else:
            assert kind == "layout" and layer in ("FOLD", "SCALE"), f"open polyline on layer {layer}"
        for x, y in pts:
            assert extmin[0] - 1e-6 <= x <= extmax[0] + 1e-6 and extmin[1] - 1e-6 <= y <= extmax[1] + 1e-6, "vertex outside $EXTMIN/$EXTMAX"
        rings.append((layer, pts))
    out = {"entities": len(rings) + texts, "texts": texts, "audit_fixes": len(auditor.fixes), "layers": sorted(layers)}
    if kind == "laser":
        for name in ("CUT_INNER", "CUT_OUTER", "MARKS", "REFERENCE"):
            assert name in layers, f"layer {name} missing"
        assert layers["CUT_OUTER"] == 1 and layers["CUT_INNER"] == 5, "cut colours: outer red (1), inner blue (5)"
        cuts = [(i, l, r) for i, (l, r) in enumerate(rings) if l.startswith("CUT_")]
        seen = set()
        for _, _, r in cuts:
            key = tuple(sorted((round(x, 4), round(y, 4)) for x, y in r))
            assert key not in seen, "duplicate contour"
            seen.add(key)
        for a in range(len(cuts)):
            for b in range(a + 1, len(cuts)):
                assert not rings_cross(cuts[a][2], cuts[b][2]), "two cut contours cross"
        # every hole is cut before the outline that contains it
        for i, l, r in cuts:
            if l != "CUT_INNER":
                continue
            owners = [j for j, l2, r2 in cuts if l2 == "CUT_OUTER" and point_in_ring(r[0], r2)]
            assert owners, "a hole outside every outline"
            assert min(owners, key=lambda j: abs(ring_area(cuts[[c[0] for c in cuts].index(j)][2]))) > i, "a hole is cut after its outline"
        outer_area = sum(abs(ring_area(r)) for _, l, r in cuts if l == "CUT_OUTER")
        inner_area = sum(abs(ring_area(r)) for _, l, r in cuts if l == "CUT_INNER")
        out.update({"cuts": len(cuts), "outer": sum(1 for c in cuts if c[1] == "CUT_OUTER"), "inner": sum(1 for c in cuts if c[1] == "CUT_INNER"),
                    "cut_area_mm2": outer_area - inner_area,
                    "cut_length_mm": sum(sum(math.dist(r[k], r[(k + 1) % len(r)]) for k in range(len(r))) for _, _, r in cuts)})
    else:
        for name in ("SHEET", "FACES", "SEAL", "VALVE", "FOLD", "PATCHES", "PATCH_IDS", "MARKS", "SCALE", "NOTES"):
            assert name in layers, f"layer {name} missing"
        scale = [r for l, r in rings if l == "SCALE"]
        longest = max(math.dist(r[0], r[-1]) for r in scale)
        assert abs(longest - 50.0) < 1e-9, f"scale bar is {longest} mm"
        out["patch_rings"] = sum(1 for l, _ in rings if l == "PATCHES")
    out["marks"] = sorted([round(sum(p[0] for p in r) / len(r), 6), round(sum(p[1] for p in r) / len(r), 6)] for l, r in rings if l == "MARKS")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
