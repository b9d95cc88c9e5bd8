"""Plots run time against error for every stage from the tables in BENCHMARKS.md.

Run: python3 benches/tradeoffs.py  (standard library only; writes docs/tradeoffs.svg).
Each panel is one accuracy knob of one stage; the default setting is drawn as a filled square.
"""

import math
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parent.parent


def tables(text):
    """{heading: [row dicts]} for every Markdown table under a ### heading."""
    out, heading, header = {}, None, None
    for line in text.splitlines():
        if line.startswith("### "):
            heading, header = line[4:].strip(), None
        elif line.startswith("|") and heading:
            # a header cell written as |x - y| (an absolute value) holds two pipes
            line = re.sub(r"\| \|([^|]+)\| \|", r"| abs(\1) |", line)
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if header is None:
                header = cells
            elif set(line) <= set("|-: "):
                continue
            else:
                out.setdefault(heading, []).append(dict(zip(header, cells)))
        elif not line.strip():
            header = None
    return out


def num(s):
    m = re.search(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?", s.replace(" ", ""))
    return float(m.group(0)) if m else float("nan")


def find(tabs, prefix):
    for k, v in tabs.items():
        if k.startswith(prefix):
            return v
    raise KeyError(prefix)


def panels(tabs):
    out = []
    rows = [r for r in find(tabs, "Run time against error: 300 x 80") if r["field"] == "turning 0-90" and r["cfl"] == "0.9"]
    out.append(("Pattern: grid (turning field, cfl 0.9)", "wall s", "orientation error, deg",
                [(num(r["wall s"]), num(r["orientation error deg"]), r["cells/pitch"] + "/pitch", r["cells/pitch"] == "10") for r in rows]))
    rows = find(tabs, "+-45 deg helix (twisting)")
    rows = [r for r in rows if "twist error" in r]
    out.append(("Simulator: mesh (helix, 48 kPa)", "total s", "|twist error|, %",
                [(num(r["total s"]), abs(num(r["twist error"])), r["mesh mm"] + " mm", r["mesh mm"] == "5") for r in rows]))
    rows = find(tabs, "Load stepping")
    out.append(("Simulator: increment and tolerance", "total s", "twist error, deg",
                [(num(r["total s"]), num(r["twist error deg"]), r["max increment kPa"].split(" ")[0] + " / " + r["tolerance"], "default" in r["max increment kPa"]) for r in rows]))
    rows = find(tabs, "Chord tolerance")
    out.append(("Polygonisation: chord tolerance", "cleanup ms", "vertices",
                [(num(r["cleanup ms"]), num(r["vertices"]), r["chord tolerance mm"].split(" ")[0] + " mm", "default" in r["chord tolerance mm"]) for r in rows]))
    rows = find(tabs, "Shortest stitch")
    out.append(("Embroidery: shortest stitch", "stitches", "mean gap to reference, mm",
                [(num(r["stitches"]), max(num(r["mean gap mm"]), 1e-4), r["min_stitch mm"].split(" ")[0] + " mm", "default" in r["min_stitch mm"]) for r in rows]))
    rows = find(tabs, "Mesh convergence of a textured pillow")
    col = "+ harmonic vertex D (fspa)"
    out.append(("Verify: textured twist at 30 kPa against dofs", "dofs", "twist, deg",
                [(num(r["dofs"]), num(r[col].split("/")[1]), r["mesh h mm"] + "/" + r["edge mm"] + " mm", False)
                 for r in rows if r[col].strip() not in ("", "-")]))
    rows = find(tabs, "Mesh convergence of a C-bend texture")
    out.append(("Verify: C-bend texture, bending at 20 kPa", "s per case", "bending, deg",
                [(num(r["s per case"]), num(r["bending 20 / 30 kPa"].split("/")[0]), r["mesh h mm"] + "/" + r["edge mm"] + " mm", False)
                 for r in rows]))
    rows = [r for r in find(tabs, "Direct steps to each target pressure") if "stepped: s, twist 20 / 30 kPa" in r
            and r["case"].startswith("texture")]
    pts = []
    for series, col in ((1, "stepped: s, twist 20 / 30 kPa"), (0, "default: s, twist 20 / 30 kPa")):
        for r in rows:
            t, twist = r[col].split(",", 1)
            lab = r["case"].replace("texture as fabricated, ", "").replace("texture, ", "").split(",")[0]
            pts.append((num(t), num(twist.split("/")[0]), lab, series == 0, series))
    out.append(("Verify: textured twist at 20 kPa, default / stepped solver", "s per case", "twist, deg", pts))
    return out


SERIES = ("#1f77b4", "#ff7f0e")


def svg(ps):
    pw, ph, cols = 420, 280, 2
    rows = math.ceil(len(ps) / cols)
    w, h = pw * cols, ph * rows + 40
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">',
             f'<rect width="{w}" height="{h}" fill="white"/>',
             f'<text x="{w / 2}" y="24" font-size="15" text-anchor="middle">fspa: run time against error for each accuracy knob (filled square: default)</text>']
    for k, (title, xl, yl, pts) in enumerate(ps):
        ox, oy = (k % cols) * pw, 40 + (k // cols) * ph
        l, r, t, b = ox + 60, ox + pw - 20, oy + 28, oy + ph - 45
        pts = [p for p in pts if p[0] > 0 and math.isfinite(p[1])]
        logy = all(p[1] > 0 for p in pts) and max(p[1] for p in pts) / min(p[1] for p in pts) > 50
        fx = [math.log10(p[0]) for p in pts]
        fy = [math.log10(p[1]) if logy else p[1] for p in pts]
        x0, x1 = min(fx), max(fx)
        y0, y1 = min(fy), max(fy)
        x0, x1 = (x0 - 0.1, x1 + 0.1) if x1 - x0 < 1e-9 else (x0 - 0.08 * (x1 - x0), x1 + 0.08 * (x1 - x0))
        y0, y1 = (y0 - 1, y1 + 1) if y1 - y0 < 1e-12 else (y0 - 0.1 * (y1 - y0), y1 + 0.1 * (y1 - y0))
        X = lambda v: l + (v - x0) / (x1 - x0) * (r - l)
        Y = lambda v: b - (v - y0) / (y1 - y0) * (b - t)
        parts.append(f'<text x="{(l + r) / 2}" y="{oy + 16}" font-size="13" text-anchor="middle">{title}</text>')
        parts.append(f'<rect x="{l}" y="{t}" width="{r - l}" height="{b - t}" fill="none" stroke="#888"/>')
        parts.append(f'<text x="{(l + r) / 2}" y="{b + 32}" font-size="11" text-anchor="middle">{xl} (log)</text>')
        parts.append(f'<text x="{ox + 14}" y="{(t + b) / 2}" font-size="11" text-anchor="middle" transform="rotate(-90 {ox + 14} {(t + b) / 2})">{yl}{" (log)" if logy else ""}</text>')
        for e in range(math.floor(x0), math.ceil(x1) + 1):
            if x0 <= e <= x1:
                parts.append(f'<line x1="{X(e)}" y1="{b}" x2="{X(e)}" y2="{b + 4}" stroke="#444"/><text x="{X(e)}" y="{b + 16}" font-size="10" text-anchor="middle">{10 ** e:g}</text>')
        for v in (y0 + 0.1 * (y1 - y0), (y0 + y1) / 2, y1 - 0.1 * (y1 - y0)):
            lab = f"{10 ** v:.2g}" if logy else f"{v:.3g}"
            parts.append(f'<line x1="{l - 4}" y1="{Y(v)}" x2="{l}" y2="{Y(v)}" stroke="#444"/><text x="{l - 6}" y="{Y(v) + 3}" font-size="10" text-anchor="end">{lab}</text>')
        # a point's fifth entry, when present, is its series (one line each: the default
        # solver's and the stepped one's)
        series = [p[4] if len(p) > 4 else 0 for p in pts]
        for sv in sorted(set(series)):
            order = sorted((i for i in range(len(pts)) if series[i] == sv), key=lambda i: fx[i])
            parts.append(f'<polyline fill="none" stroke="{SERIES[sv]}" stroke-width="1" points="' + " ".join(f"{X(fx[i]):.1f},{Y(fy[i]):.1f}" for i in order) + '"/>')
        if len(set(series)) > 1:
            for sv, name in ((0, "default"), (1, "stepped")):
                parts.append(f'<circle cx="{l + 12}" cy="{t + 12 + 14 * sv}" r="3.5" fill="{SERIES[sv]}"/><text x="{l + 20}" y="{t + 15 + 14 * sv}" font-size="10">{name}</text>')
        for i, p in enumerate(pts):
            lab, default = p[2], p[3]
            cx, cy = X(fx[i]), Y(fy[i])
            if default:
                parts.append(f'<rect x="{cx - 5}" y="{cy - 5}" width="10" height="10" fill="#d62728"/>')
            else:
                parts.append(f'<circle cx="{cx}" cy="{cy}" r="3.5" fill="{SERIES[series[i]]}"/>')
            parts.append(f'<text x="{cx + 6}" y="{cy - 6}" font-size="9">{lab}</text>')
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def main():
    tabs = tables((ROOT / "BENCHMARKS.md").read_text())
    (ROOT / "docs" / "tradeoffs.svg").write_text(svg(panels(tabs)))
    print("wrote docs/tradeoffs.svg")


if __name__ == "__main__":
    main()
