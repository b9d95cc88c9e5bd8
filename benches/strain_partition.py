"""The membrane strain of a pillow's stiff and soft triangles along and across its fibres
(BENCHMARKS.md "The fibre efficiency"): Green strain of every triangle of each face inside the
chamber (25 mm from the ends, 9 mm from the long edges of a 40 mm sheet), area-weighted means
per phase (stiff: stiffness along x above 1000 MPa, soft: below 30, mixed: the rest), in the
direction of the fibres (`theta` on the top face, `-theta` on the bottom), across them and in
shear.

usage: python3 benches/strain_partition.py SHAPE.vtk THETA_DEG
"""
import sys

import meshio
import numpy as np


def main():
    path, theta = sys.argv[1], float(sys.argv[2])
    m = meshio.read(path)
    x = m.points
    ref = x - m.point_data["displacement"]
    tris = m.cells_dict["triangle"]
    face = np.asarray(m.cell_data["face"][0]).ravel()
    kx = np.asarray(m.cell_data["stiffness_x_mpa"][0]).ravel()
    length = ref[:, 0].max()
    for f, a in ((0, theta), (1, -theta)):
        d = np.array([np.cos(np.radians(a)), np.sin(np.radians(a))])
        n = np.array([-d[1], d[0]])
        rows = {}
        for t, tf, k in zip(tris, face, kx):
            c = ref[t].mean(axis=0)
            if tf != f or not (25 < c[0] < length - 25 and 9 < c[1] < 31):
                continue
            r = np.array([ref[t[1]] - ref[t[0]], ref[t[2]] - ref[t[0]]])[:, :2].T
            xx = np.array([x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]]).T
            g = xx @ np.linalg.inv(r)
            e = 0.5 * (g.T @ g - np.eye(2))
            phase = "stiff" if k > 1000 else ("soft" if k < 30 else "mixed")
            rows.setdefault(phase, []).append((0.5 * abs(np.linalg.det(r)), d @ e @ d, n @ e @ n, d @ e @ n))
        for phase, v in sorted(rows.items()):
            v = np.array(v)
            w = v[:, 0]
            print(f"{path} face {f} {phase}: area {w.sum():.1f} mm2, along {np.average(v[:, 1], weights=w):+.4f}, "
                  f"across {np.average(v[:, 2], weights=w):+.4f}, shear {np.average(v[:, 3], weights=w):+.4f}")


if __name__ == "__main__":
    main()
