"""Writes sheet outlines with ezdxf (and a hand-written SVG) for fspa's outline readers, and
prints the exact geometry they describe.

Usage: write_outlines.py DIR
The finger: a taper from 40 mm wide at x = 0 to 20 mm at x = 180, closed by a half-circle tip of
radius 10 (to x = 190): area 180 * (40 + 20) / 2 + pi * 10^2 / 2. Written as an LWPOLYLINE with
a bulge in mm, the same in inches, without units, four times larger, as a 2D POLYLINE, as an SVG
path with an elliptical arc, and as broken files: open, self-crossing, two outlines, lines only.
"""
import json
import math
import os
import sys

import ezdxf

d = sys.argv[1]
os.makedirs(d, exist_ok=True)
finger = [(0.0, 0.0, 0.0), (180.0, 10.0, 1.0), (180.0, 30.0, 0.0), (0.0, 40.0, 0.0)]


def doc(units):
    dw = ezdxf.new("R2000")
    dw.header["$INSUNITS"] = units
    return dw


def lw(name, pts, units=4, closed=True, scale=1.0, extra=None):
    dw = doc(units)
    msp = dw.modelspace()
    msp.add_lwpolyline([(x * scale, y * scale, 0, 0, b) for x, y, b in pts], format="xyseb", close=closed)
    if extra:
        extra(msp)
    dw.saveas(os.path.join(d, name))


lw("finger-mm.dxf", finger)
lw("finger-in.dxf", finger, units=1, scale=1 / 25.4)
lw("finger-unitless.dxf", finger, units=0)
lw("finger-open.dxf", finger, closed=False)
lw("finger-big.dxf", finger, scale=4.0)
lw("crossing.dxf", [(0, 0, 0), (10, 10, 0), (10, 0, 0), (0, 10, 0)])
lw("two.dxf", finger, extra=lambda m: m.add_lwpolyline([(300, 0), (310, 0), (310, 10)], close=True))

dw = doc(4)
pl = dw.modelspace().add_polyline2d([(x, y) for x, y, _ in finger], close=True)
for v, (_, _, b) in zip(pl.vertices, finger):
    v.dxf.bulge = b
dw.saveas(os.path.join(d, "finger-polyline.dxf"))

# a 120 x 24 mm rectangle away from the origin, with an extra vertex on its bottom edge
lw("rect.dxf", [(50, 30, 0), (110, 30, 0), (170, 30, 0), (170, 54, 0), (50, 54, 0)])
# the same, 10 mm shorter (a changed file under the same name)
lw("rect-short.dxf", [(50, 30, 0), (110, 30, 0), (160, 30, 0), (160, 54, 0), (50, 54, 0)])

dw = doc(4)
msp = dw.modelspace()
for a, b in [((0, 0), (10, 0)), ((10, 0), (10, 10)), ((10, 10), (0, 0))]:
    msp.add_line(a, b)
dw.saveas(os.path.join(d, "lines.dxf"))

# the same finger in SVG: y down, the page 200 x 40 mm
with open(os.path.join(d, "finger.svg"), "w") as f:
    f.write(
        '<svg xmlns="http://www.w3.org/2000/svg" width="200mm" height="40mm" viewBox="0 0 200 40">'
        '<path d="M0,40 L180,30 A10,10 0 0 0 180,10 L0,0 Z" fill="none" stroke="black"/></svg>'
    )

arc = math.pi * 10.0
print(json.dumps({
    "area_mm2": 180.0 * 30.0 + math.pi * 100.0 / 2.0,
    "bounds_mm": [0.0, 0.0, 190.0, 40.0],
    "perimeter_mm": 2.0 * math.hypot(180.0, 10.0) + 40.0 + arc,
    "arc_length_mm": arc,
}))
