"""Skinning throughput of rigkit against numpy (einsum LBS) and libigl, measured in one run.

Like libigl's ``lbs_matrix`` (built once, then one matrix product a frame), rigkit's main rows bind
the influences once (``skin.Influences``) and time the per-frame skinning; "unbound" rows include
validating the joints and weights on every call.

    python -m rigkit.bench [--repeat N]

Every row computes positions only from the same weights. The rows of a case take turns sample
by sample (so on a shared machine they see the same load); prints vertices per second at the
median and the best sample, and the same-run ratios to the issue's targets. libigl is optional (PyPI
``libigl==2.5.1`` has both ``igl.lbs_matrix`` and ``igl.dqs``); without it its rows are skipped.
"""

import argparse
import os
import statistics
import time

import numpy as np

from . import skin


def _rot(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    r = np.eye(3)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def _affine(r, t):
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = r, t
    return m


def _fk(parents, local):
    model = np.zeros_like(local)
    for i, p in enumerate(parents):
        model[i] = local[i] if p < 0 else model[p] @ local[i]
    return model


def twisted_cylinder(rings=201, segments=50, radius=0.1, length=1.0, twist=np.pi * 0.999):
    """A 3-bone cylinder along +x (``rings * segments`` vertices; 10,050 by default) with smooth
    weights across the joints, and the palette that bends the middle joint 90° about z and twists
    the last bone by ``twist`` about x (just under 180°, where DQS's blend is unambiguous).

    Returns ``(positions (V,3), joints (V,3), weights (V,3), palette (3,4,4))``.
    """
    x = np.linspace(0, length, rings)
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    X, A = np.meshgrid(x, a, indexing="ij")
    pos = np.stack([X, radius * np.cos(A), radius * np.sin(A)], -1).reshape(-1, 3)
    joints_x = np.array([0.0, length / 3, 2 * length / 3])
    # Hat weights: 1 on a bone, falling to 0 over 0.05 m beyond its ends, normalised.
    wts = np.zeros((len(pos), 3))
    for b in range(3):
        lo, hi = joints_x[b], joints_x[b] + length / 3
        d = np.maximum(np.maximum(lo - pos[:, 0], pos[:, 0] - hi), 0)
        wts[:, b] = np.clip(1 - d / 0.05, 0, 1) + 1e-3
    wts /= wts.sum(1, keepdims=True)
    jts = np.tile(np.arange(3), (len(pos), 1))
    bone = [length / 3, 0, 0]
    rest_local = np.array([np.eye(4), _affine(np.eye(3), bone), _affine(np.eye(3), bone)])
    pose_local = np.array([np.eye(4), _affine(_rot(2, np.pi / 2), bone), _affine(_rot(0, twist), bone)])
    parents = [-1, 0, 1]
    palette = np.einsum("jab,jbc->jac", _fk(parents, pose_local), np.linalg.inv(_fk(parents, rest_local)))
    return pos.astype(np.float32), jts, wts.astype(np.float32), palette.astype(np.float32)


def large_mesh(vertices=65536, joints=64, width=4, seed=1):
    """Random 65,536-vertex / 64-joint / 4-influence data (the issue's benchmark shape)."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(joints, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    r = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)
    palette = np.zeros((joints, 4, 4))
    palette[:, :3, :3], palette[:, :3, 3], palette[:, 3, 3] = r, rng.normal(size=(joints, 3)), 1
    idx = rng.integers(0, joints, size=(vertices, width))
    wts = rng.random((vertices, width)) + 0.01
    wts /= wts.sum(1, keepdims=True)
    return rng.normal(size=(vertices, 3)).astype(np.float32), idx, wts.astype(np.float32), palette.astype(np.float32)


def einsum_lbs(palette, joints, weights, positions):
    """The usual numpy LBS: blend matrices per vertex, then transform."""
    blended = np.einsum("vk,vkij->vij", weights, palette[joints])
    return np.einsum("vij,vj->vi", blended[:, :3, :3], positions) + blended[:, :3, 3]


def _interleaved(fns, repeat, sample_seconds=0.002):
    """Times every function of ``fns`` ({name: fn}) in turns, ``repeat`` samples each of about
    ``sample_seconds``, so that on a shared machine all see the same load. Returns
    ``{name: (median seconds per call, best seconds per call)}``."""
    calls = {}
    for name, fn in fns.items():
        fn()
        t0, n = time.perf_counter(), 0
        while time.perf_counter() - t0 < sample_seconds / 4 or n == 0:
            fn()
            n += 1
        calls[name] = 4 * n
    times = {name: [] for name in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(calls[name]):
                fn()
            times[name].append((time.perf_counter() - t0) / calls[name])
    return {name: (statistics.median(t), min(t)) for name, t in times.items()}


def run(repeat=15):
    """Measures every row; returns ``{(case, name): (median, best) vertices per second}``."""
    try:
        import igl
    except ImportError:
        igl = None
    rows = {}
    for case, (pos, idx, w, pal) in {"cylinder 10,050 v / 3 bones": twisted_cylinder(),
                                     "mesh 65,536 v / 64 joints / 4 infl.": large_mesh()}.items():
        n = len(pos)
        bound = skin.Influences(idx, w)
        # Positions only everywhere, the same weights: the computation libigl's product does.
        fns = {
            "rigkit lbs": lambda: bound.skin(pal, pos, method="lbs"),
            "rigkit dqs": lambda: bound.skin(pal, pos, method="dqs"),
            "rigkit lbs, unbound": lambda: skin.lbs(pal, idx, w, pos),
            "numpy einsum lbs": lambda: einsum_lbs(pal, idx, w, pos),
        }
        if igl is not None:
            dense = np.zeros((n, len(pal)))
            np.put_along_axis(dense, idx, w, axis=1)
            v64 = pos.astype(np.float64)
            m = igl.lbs_matrix(v64, dense)
            t = np.concatenate([pal[j, :3, :].T for j in range(len(pal))], 0).astype(np.float64)
            fns["libigl lbs_matrix product"] = lambda: m @ t
            if hasattr(igl, "dqs") and w.shape[1] == len(pal):
                vq = np.ascontiguousarray(_quaternions_xyzw(pal))
                vt = pal[:, :3, 3].astype(np.float64)
                fns["libigl 2.5 dqs"] = lambda: igl.dqs(v64, dense, vq, vt)
        for name, (median, best) in _interleaved(fns, repeat).items():
            rows[(case, name)] = (n / median, n / best)
    return rows


# Issue 3's targets: rigkit LBS at least libigl's product and 10x numpy einsum, DQS 5x igl.dqs;
# igl.dqs ran at 20 M vertices/s on the cylinder when the issue was written (its anchor).
IGL_DQS_ANCHOR = 20e6
TARGETS = [("rigkit lbs", "libigl lbs_matrix product", 1.0), ("rigkit lbs", "numpy einsum lbs", 10.0),
           ("rigkit dqs", "libigl 2.5 dqs", 5.0)]


def _quaternions_xyzw(palette):
    """Rotation parts of a palette as x, y, z, w quaternions (Eigen's coefficient order, which
    igl.dqs takes) in one hemisphere (igl.dqs does no hemisphere fix of its own)."""
    q = []
    for m in palette[:, :3, :3].astype(np.float64):
        w = np.sqrt(max(0.0, 1 + np.trace(m))) / 2
        x = np.copysign(np.sqrt(max(0.0, 1 + m[0, 0] - m[1, 1] - m[2, 2])) / 2, m[2, 1] - m[1, 2])
        y = np.copysign(np.sqrt(max(0.0, 1 - m[0, 0] + m[1, 1] - m[2, 2])) / 2, m[0, 2] - m[2, 0])
        z = np.copysign(np.sqrt(max(0.0, 1 - m[0, 0] - m[1, 1] + m[2, 2])) / 2, m[1, 0] - m[0, 1])
        v = np.array([x, y, z, w])
        if q and np.dot(q[-1], v) < 0:
            v = -v
        q.append(v)
    return np.array(q)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=15, help="timed samples per row (median and best reported)")
    args = parser.parse_args(argv)
    try:
        with open("/proc/loadavg") as f:
            load = " ".join(f.read().split()[:3])
    except OSError:
        load = "unknown"
    print(f"rigkit.bench: {args.repeat} interleaved samples per row, positions only; load average {load}")
    blas = os.environ.get("OPENBLAS_NUM_THREADS", "default (one per core)")
    print(f"rigkit threads: the default (the caller alone below 16,384 vertices); OpenBLAS threads: {blas}")
    rows = run(args.repeat)
    for case in sorted({c for c, _ in rows}):
        base = rows[(case, "rigkit lbs")][0]
        print(f"\n{case}")
        print(f"  {'implementation':<28} {'M vertices/s median (best)':>27} {'rigkit lbs is':>14}")
        for (c, name), (median, best) in rows.items():
            if c == case:
                print(f"  {name:<28} {median / 1e6:15.1f} ({best / 1e6:6.1f}) {base / median:13.2f}x")
        for ours, theirs, target in TARGETS:
            if (case, theirs) in rows:
                (m, b), (tm, tb) = rows[(case, ours)], rows[(case, theirs)]
                verdict = "pass" if m / tm >= target else "FAIL"
                print(f"  {ours} / {theirs}: {m / tm:.2f}x median, {b / tb:.2f}x best (target >= {target:g}x): {verdict}")
        if (case, "libigl 2.5 dqs") in rows:
            m, b = rows[(case, "rigkit dqs")]
            print(f"  rigkit dqs / the issue's igl.dqs anchor ({IGL_DQS_ANCHOR / 1e6:g} M/s): {m / IGL_DQS_ANCHOR:.2f}x median")


if __name__ == "__main__":
    main()
