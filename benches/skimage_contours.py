"""Times scikit-image's find_contours on a raster written by benches/cam.rs (same run).

Usage: skimage_contours.py FIELD.npy LEVEL  -> JSON {seconds, contours, vertices}
"""
import json
import sys
import time

import numpy as np
from skimage import measure

field = np.load(sys.argv[1])
level = float(sys.argv[2])
best = float("inf")
for _ in range(3):
    t = time.perf_counter()
    cs = measure.find_contours(field, level)
    best = min(best, time.perf_counter() - t)
# closed contours repeat their first vertex; count each vertex once, as fspa does
vertices = int(sum(len(c) - (1 if np.allclose(c[0], c[-1]) else 0) for c in cs))
print(json.dumps({"seconds": best, "contours": len(cs), "vertices": vertices}))
