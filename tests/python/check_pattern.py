"""Independent reader of fspa's pattern container (docs/formats.md), written from the format
description only: parses the header and arrays with numpy and checks them against each other.

Usage: check_pattern.py FILE.fspat [--expect-fraction F --tol T]
Prints a JSON summary; exits non-zero on any inconsistency.
"""
import json
import sys

import numpy as np


def read(path):
    with open(path, "rb") as f:
        data = f.read()
    magic = b"FSPA-PATTERN 1\n"
    assert data.startswith(magic), "bad magic"
    rest = data[len(magic):]
    nl = rest.index(b"\n")
    header = json.loads(rest[:nl])
    block = rest[nl + 1:]
    arrays = {}
    for a in header["arrays"]:
        buf = block[a["offset"]:a["offset"] + a["bytes"]]
        assert len(buf) == a["bytes"], f"array {a['name']} truncated"
        arrays[a["name"]] = np.frombuffer(buf, dtype=np.dtype(a["dtype"])).reshape(a["shape"])
    end = max(a["offset"] + a["bytes"] for a in header["arrays"])
    assert end == len(block), "trailing bytes after the arrays"
    return header, arrays


def main():
    path = sys.argv[1]
    header, arr = read(path)
    g = header["grid"]
    assert arr["u"].shape == (g["ny"], g["nx"])
    u, stiff, active = arr["u"], arr["stiff"], arr["active"]
    assert np.all(np.isfinite(u)), "non-finite u"
    thr = np.float32(header["threshold"])
    # the binary map is the level set of u, inside the texture only
    expect = ((u > thr) & (active != 0)).astype(np.uint8)
    if header["method"] == "stripes":
        # half-open rule at exact ties; allow only cells on an edge to differ
        diff = np.count_nonzero(expect != stiff)
        assert diff <= np.count_nonzero(np.abs(u - thr) < 1e-4), f"{diff} cells disagree with u"
    else:
        assert np.array_equal(expect, stiff), "stiff map is not u > threshold"
    assert not np.any(stiff[active == 0]), "stiff cells in the valve zone"
    frac = float(stiff[active != 0].mean()) if np.any(active) else 0.0
    assert abs(frac - header["metrics"]["stiff_fraction"]) < 1e-12, "stiff fraction differs from the header"
    a11, a12, a22 = arr["a11"], arr["a12"], arr["a22"]
    tr = a11 + a22
    det = a11 * a22 - a12 * a12
    assert np.all(tr <= 1 + 1e-9) and np.all(det >= -1e-9) and np.all(a11 >= -1e-9), "orientation tensor invalid"
    out = {"face": header["face"], "method": header["method"], "nx": g["nx"], "ny": g["ny"], "stiff_fraction": frac}
    if "--expect-fraction" in sys.argv:
        f = float(sys.argv[sys.argv.index("--expect-fraction") + 1])
        t = float(sys.argv[sys.argv.index("--tol") + 1])
        assert abs(frac - f) <= t, f"stiff fraction {frac} not within {t} of {f}"
    print(json.dumps(out))


if __name__ == "__main__":
    main()
