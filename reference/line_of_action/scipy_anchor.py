"""The anchor for `rigkit bench expressive`: the same line-of-action problem solved by a generic
optimiser, scipy.optimize.least_squares (trust-region reflective, 2-point Jacobian), timed here
and printed as JSON for rigkit to put beside its own time.

Problem (JSON on stdin): the chain's rest model-space joint positions `points` (root first), the
view (`front`: u = x, v = y; `side`: u = z, v = y) and the 2D `targets` of joints 1..n. Unknowns:
a rotation vector per bone, composed root to tip in model space; residuals: projected joint
minus target. No joint limits (rigkit's cones do not bind on the benchmark's curve).
"""
import json
import sys
import time

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation


def main():
    p = json.load(sys.stdin)
    pts = np.array(p["points"], dtype=float)
    targets = np.array(p["targets"], dtype=float)[1:]
    uv = [0, 1] if p["view"] == "front" else [2, 1]
    bones = pts[1:] - pts[:-1]
    n = len(bones)

    def residual(x):
        r = np.eye(3)
        pos = pts[0].copy()
        out = np.empty((n, 2))
        for i in range(n):
            r = r @ Rotation.from_rotvec(x[3 * i:3 * i + 3]).as_matrix()
            pos = pos + r @ bones[i]
            out[i] = pos[uv]
        return (out - targets).ravel()

    repeats = int(p.get("repeats", 50))
    times = []
    err = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        sol = least_squares(residual, np.zeros(3 * n), xtol=1e-10, ftol=1e-10, gtol=1e-10)
        times.append(time.perf_counter() - t0)
        err = float(np.mean(np.linalg.norm(sol.fun.reshape(-1, 2), axis=1)))
    times.sort()
    print(json.dumps({"median_us": times[len(times) // 2] * 1e6, "mean_error": err, "nfev": int(sol.nfev)}))


if __name__ == "__main__":
    main()
