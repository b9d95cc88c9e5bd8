"""Compares fspa's traced rings with scikit-image's find_contours on the same field.

Usage: compare_contours.py FIELD.npy LEVEL RINGS.json
RINGS.json: {"x0": .., "y0": .., "hx": .., "hy": .., "rings": [[[x, y], ...], ...]} in mm, where
sample (i, j) of FIELD (row j, column i) is the centre of cell (i, j): x = x0 + (i + 0.5) hx.
Every fspa vertex must lie on a scikit-image vertex and vice versa (1e-9 in cell units), and the
ring counts must agree. Prints a JSON summary.
"""
import json
import sys

import numpy as np
from skimage import measure

field = np.load(sys.argv[1])
level = float(sys.argv[2])
doc = json.load(open(sys.argv[3]))
sk = measure.find_contours(field, level)
assert all(np.allclose(c[0], c[-1]) for c in sk), "the test field must give closed contours only"
sk_pts = np.concatenate([c[:-1] for c in sk])  # (row, col)
ours = []
for r in doc["rings"]:
    for x, y in r:
        ours.append(((y - doc["y0"]) / doc["hy"] - 0.5, (x - doc["x0"]) / doc["hx"] - 0.5))
ours = np.array(ours)


def max_nearest(a, b):
    worst = 0.0
    for p in a:
        d = np.min(np.hypot(b[:, 0] - p[0], b[:, 1] - p[1]))
        worst = max(worst, d)
    return worst


d1, d2 = max_nearest(ours, sk_pts), max_nearest(sk_pts, ours)
assert len(sk) == len(doc["rings"]), f"{len(sk)} contours in scikit-image, {len(doc['rings'])} rings in fspa"
assert d1 < 1e-9 and d2 < 1e-9, f"vertices differ: {d1}, {d2} cells"
print(json.dumps({"rings": len(sk), "vertices_skimage": int(len(sk_pts)), "vertices_fspa": int(len(ours)), "max_distance_cells": max(d1, d2)}))
