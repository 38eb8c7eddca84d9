"""The anchor of `rigkit bench weights`: the bone-heat solve of rigkit::skin::heat_weights in scipy.

    PYTHON heat_solve.py RINGS SEGMENTS RUNS      # prints one JSON line

Builds the bench's open cylinder (RINGS x SEGMENTS vertices, radius 0.1, length 1 along +x, three
bones of 1/3 on the axis), then times, RUNS times, what rigkit times inside heat_weights after its
visibility tests: the cotangent Laplacian (1/4 sum of cotangents per edge, clamped at 0, mixed
Voronoi areas), the heat H = 1/d^2 of the nearest bone (every bone is visible from a cylinder's
surface), `scipy.sparse.linalg.splu` of L + diag(area H) and one solve per bone. Needs numpy and
scipy (any venv that has them, e.g. the Blender one of ORACLES.md).
"""

import json
import statistics
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def cylinder(rings, segments, radius=0.1, length=1.0):
    x = np.linspace(0, length, rings)
    a = np.arange(segments) * (2 * np.pi / segments)
    X, A = np.meshgrid(x, a, indexing="ij")
    v = np.stack([X, radius * np.cos(A), radius * np.sin(A)], -1).reshape(-1, 3)
    r, s = np.meshgrid(np.arange(rings - 1), np.arange(segments), indexing="ij")
    p = r * segments + s
    q = r * segments + (s + 1) % segments
    f = np.stack([np.stack([p, q, q + segments], -1), np.stack([p, q + segments, p + segments], -1)], 2)
    return v, f.reshape(-1, 3)


def solve(v, f, heads, tails):
    n = len(v)
    p = v[f]  # (F, 3, 3)
    cots = []
    for k in range(3):
        a = p[:, (k + 1) % 3] - p[:, k]
        b = p[:, (k + 2) % 3] - p[:, k]
        cross = np.linalg.norm(np.cross(a, b), axis=1)
        cots.append(np.einsum("ij,ij->i", a, b) / cross)
    cots = np.stack(cots, 1)
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    # Mixed Voronoi areas.
    varea = np.zeros(n)
    obtuse = cots < 0
    any_obtuse = obtuse.any(1)
    for k in range(3):
        b, c = (k + 1) % 3, (k + 2) % 3
        vor = 0.125 * (np.sum((p[:, k] - p[:, b]) ** 2, 1) * cots[:, c] + np.sum((p[:, k] - p[:, c]) ** 2, 1) * cots[:, b])
        share = np.where(any_obtuse, np.where(obtuse[:, k], 0.5 * area, 0.25 * area), vor)
        np.add.at(varea, f[:, k], share)
    i = np.concatenate([f[:, 1], f[:, 2], f[:, 0]])
    j = np.concatenate([f[:, 2], f[:, 0], f[:, 1]])
    w = 0.25 * np.concatenate([cots[:, 0], cots[:, 1], cots[:, 2]])
    W = sp.coo_matrix((w, (np.minimum(i, j), np.maximum(i, j))), shape=(n, n)).tocsr()
    W.data = np.maximum(W.data, 0)
    W = W + W.T
    # Heat of the nearest bone.
    d = []
    for h, t in zip(heads, tails):
        ab = t - h
        u = np.clip((v - h) @ ab / (ab @ ab), 0, 1)
        d.append(np.linalg.norm(v - (h + u[:, None] * ab), axis=1))
    d = np.stack(d, 1)
    nearest = d.argmin(1)
    H = 1.0 / np.maximum(d.min(1), 1e-4) ** 2
    A = sp.diags(np.asarray(W.sum(1)).ravel() + varea * H) - W
    lu = spla.splu(A.tocsc())
    rhs = np.zeros((n, len(heads)))
    rhs[np.arange(n), nearest] = varea * H
    return lu.solve(rhs)


def main():
    rings, segments, runs = map(int, sys.argv[1:4])
    v, f = cylinder(rings, segments)
    heads = np.array([[0, 0, 0], [1 / 3, 0, 0], [2 / 3, 0, 0]])
    tails = np.array([[1 / 3, 0, 0], [2 / 3, 0, 0], [1, 0, 0]])
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        w = solve(v, f, heads, tails)
        times.append(time.perf_counter() - start)
    print(json.dumps({"vertices": len(v), "seconds": times, "median": statistics.median(times),
                      "weight_sum_error": float(np.abs(w.sum(1) - 1).max())}))


if __name__ == "__main__":
    main()
