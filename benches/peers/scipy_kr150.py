#!/usr/bin/env python3
"""The scipy peer of `bench calibrate` on the kr150 dataset (issue 14).

Fits the dataset's 27 identifiable parameters (modified DH with beta on joint
3, base Trans·Rz·Ry·Rx, tool point; the convention of
../shared/data/kr150_synthetic/six_axis_200.json) to the 200 identification
poses with `scipy.optimize.least_squares` and an analytic Jacobian, from the
nominal parameters, and prints the wall time of that call (what calbench's
`report.json` `timing.identify_ms` measures for its registration and
identification) and the verification RMS. Each run is a fresh process:

    python3 benches/peers/scipy_kr150.py [../shared/data/kr150_synthetic] [--method lm]

Needs numpy and scipy (`pip install numpy scipy`); not run by the tests.
"""
import csv
import json
import sys
import time

import numpy as np
from scipy.optimize import least_squares


def rot(axis, v):
    """Rotation matrices (n, 3, 3) about the unit axis 0/1/2 by angles v (n,)."""
    c, s = np.cos(v), np.sin(v)
    n = len(v)
    r = np.zeros((n, 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r[:, axis, axis] = 1.0
    r[:, i, i] = c
    r[:, j, j] = c
    r[:, i, j] = -s
    r[:, j, i] = s
    return r


def model(x, q):
    """Positions (n, 3) and the Jacobian (3n, 39) of all parameters."""
    n = q.shape[0]
    R = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    o = np.zeros((n, 3))
    # (kind, parameter index, axis in the world, origin before it) per
    # elementary; `o` is rebound, never changed in place.
    steps = []
    bx, by, bz, brx, bry, brz = x[30:36]
    for k, ax in enumerate((0, 1, 2)):
        steps.append(("t", 30 + k, R[:, :, ax].copy(), o))
        o = o + R[:, :, ax] * [bx, by, bz][k]
    for ax, idx, v in ((2, 35, brz), (1, 34, bry), (0, 33, brx)):
        steps.append(("r", idx, R[:, :, ax].copy(), o))
        R = R @ rot(ax, np.full(n, v))
    for j in range(6):
        al, a, be, th, d = x[5 * j:5 * j + 5]
        for kind, ax, idx, v in (
            ("r", 0, 5 * j, np.full(n, al)),
            ("t", 0, 5 * j + 1, a),
            ("r", 1, 5 * j + 2, np.full(n, be)),
            ("r", 2, 5 * j + 3, th + q[:, j]),
            ("t", 2, 5 * j + 4, d),
        ):
            steps.append((kind, idx, R[:, :, ax].copy(), o))
            if kind == "r":
                R = R @ rot(ax, v)
            else:
                o = o + R[:, :, ax] * v
    t = x[36:39]
    p = o + np.einsum("nij,j->ni", R, t)
    J = np.zeros((n, 3, 39))
    for kind, idx, u, ob in steps:
        J[:, :, idx] += np.cross(u, p - ob) if kind == "r" else u
    J[:, :, 36:39] = R
    return p, J.reshape(3 * n, 39)


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    method = "lm" if "--method" not in sys.argv else sys.argv[sys.argv.index("--method") + 1]
    if method in args:
        args.remove(method)
    d = args[0] if args else "../shared/data/kr150_synthetic"
    meta = json.load(open(f"{d}/six_axis_200.json"))
    rows = list(csv.DictReader(open(f"{d}/six_axis_200.csv")))
    q = {s: np.array([[float(r[f"q{i}"]) for i in range(1, 7)] for r in rows if r["split"] == s]) for s in ("ident", "verif")}
    m = {s: np.array([[float(r[c]) for c in "xyz"] for r in rows if r["split"] == s]) for s in ("ident", "verif")}
    names = meta["full_param_names"]
    free = [names.index(n) for n in meta["identifiable_param_names"]]
    x0 = np.array(meta["nominal"]["vector"], dtype=float)

    def full(z):
        x = x0.copy()
        x[free] = z
        return x

    cache = {}

    def evaluate(z):
        key = z.tobytes()
        if key not in cache:
            cache.clear()
            p, J = model(full(z), q["ident"])
            cache[key] = ((p - m["ident"]).ravel(), J[:, free])
        return cache[key]

    def fun(z):
        return evaluate(z)[0]

    def jac(z):
        return evaluate(z)[1]

    fun(x0[free]), jac(x0[free])  # numpy's first-call costs out of the timing
    cache.clear()
    t0 = time.perf_counter()
    sol = least_squares(fun, x0[free], jac=jac, method=method, xtol=1e-12, ftol=1e-12, gtol=1e-12)
    ms = (time.perf_counter() - t0) * 1e3
    e = np.linalg.norm(model(full(sol.x), q["verif"])[0] - m["verif"], axis=1) * 1e3
    print(f"scipy least_squares ({method}, analytic Jacobian): {ms:.2f} ms, {sol.nfev} evaluations, "
          f"{len(free)} parameters; verification RMS {np.sqrt((e ** 2).mean()):.4f} mm")


if __name__ == "__main__":
    main()
