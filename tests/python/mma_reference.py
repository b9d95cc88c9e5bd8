"""Runs the reference MMA implementation (PyPI mmapy 0.3.1) on Svanberg's toy problem 2 and the
1987 cantilever beam, printing every iterate as JSON, for comparison with fspa's MMA.

Usage: mma_reference.py toy2|beam ITERATIONS D
"""
import json
import sys

import numpy as np
from mmapy import mmasub


def toy2(x):
    f0 = float(np.sum(x ** 2))
    df0 = 2 * x
    c1, c2 = np.array([5.0, 2.0, 1.0]), np.array([3.0, 4.0, 3.0])
    f = np.array([np.sum((x - c1) ** 2) - 9.0, np.sum((x - c2) ** 2) - 9.0])
    df = np.vstack([2 * (x - c1), 2 * (x - c2)])
    return f0, df0, f, df


def beam(x):
    c = np.array([61.0, 37.0, 19.0, 7.0, 1.0])
    f0 = 0.0624 * float(np.sum(x))
    df0 = np.full(5, 0.0624)
    f = np.array([np.sum(c / x ** 3) - 1.0])
    df = (-3 * c / x ** 4).reshape(1, 5)
    return f0, df0, f, df


problem, iters, dval = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
if problem == "toy2":
    fn, x, lo, hi = toy2, np.array([4.0, 3.0, 2.0]), np.zeros(3), np.full(3, 5.0)
else:
    fn, x, lo, hi = beam, np.full(5, 5.0), np.ones(5), np.full(5, 10.0)
n = len(x)
f0, df0, f, df = fn(x)
m = len(f)
xold1, xold2 = x.copy(), x.copy()
low, upp = lo.copy(), hi.copy()
out = []
for k in range(1, iters + 1):
    xmma, *_rest, low, upp = mmasub(m, n, k, x.reshape(-1, 1), lo.reshape(-1, 1), hi.reshape(-1, 1), xold1.reshape(-1, 1), xold2.reshape(-1, 1),
                                    f0, df0.reshape(-1, 1), f.reshape(-1, 1), df, low, upp, 1.0, np.zeros((m, 1)),
                                    np.full((m, 1), 1000.0), np.full((m, 1), dval), move=1.0)
    xold2, xold1 = xold1.copy(), x.copy()
    x = xmma.flatten()
    f0, df0, f, df = fn(x)
    out.append([float(v) for v in x])
print(json.dumps(out))
