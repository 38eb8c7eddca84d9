"""Skinning throughput of rigkit against numpy (einsum LBS) and libigl, measured in one run.

Like libigl's ``lbs_matrix`` (built once, then one matrix product a frame), rigkit's main rows bind
the influences once (``skin.Influences``) and time the per-frame skinning; "unbound" rows include
validating the joints and weights on every call.

    python -m rigkit.bench [--repeat N]

Prints vertices per second (median of N runs) and the ratios. libigl is optional (PyPI
``libigl==2.5.1`` has both ``igl.lbs_matrix`` and ``igl.dqs``); without it its rows are skipped.
"""

import argparse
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


def _median_rate(fn, vertices, repeat):
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return vertices / statistics.median(times)


def run(repeat=15):
    """Measures every row; returns ``{(case, name): vertices_per_second}``."""
    try:
        import igl
    except ImportError:
        igl = None
    rows = {}
    for case, (pos, idx, w, pal) in {"cylinder 10,050 v / 3 bones": twisted_cylinder(),
                                     "mesh 65,536 v / 64 joints / 4 infl.": large_mesh()}.items():
        n = len(pos)
        bound = skin.Influences(idx, w)
        rows[(case, "rigkit lbs")] = _median_rate(lambda: bound.skin(pal, pos, method="lbs"), n, repeat)
        rows[(case, "rigkit dqs")] = _median_rate(lambda: bound.skin(pal, pos, method="dqs"), n, repeat)
        rows[(case, "rigkit lbs, unbound")] = _median_rate(lambda: skin.lbs(pal, idx, w, pos), n, repeat)
        rows[(case, "numpy einsum lbs")] = _median_rate(lambda: einsum_lbs(pal, idx, w, pos), n, max(3, repeat // 3))
        if igl is not None:
            dense = np.zeros((n, len(pal)))
            np.put_along_axis(dense, idx, w, axis=1)
            v64 = pos.astype(np.float64)
            m = igl.lbs_matrix(v64, dense)
            t = np.concatenate([pal[j, :3, :].T for j in range(len(pal))], 0).astype(np.float64)
            rows[(case, "libigl lbs_matrix product")] = _median_rate(lambda: m @ t, n, repeat)
            if hasattr(igl, "dqs") and w.shape[1] == len(pal):
                vq = np.ascontiguousarray(_quaternions_xyzw(pal))
                vt = pal[:, :3, 3].astype(np.float64)
                rows[(case, "libigl 2.5 dqs")] = _median_rate(lambda: igl.dqs(v64, dense, vq, vt), n, max(3, repeat // 3))
    return rows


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
    parser.add_argument("--repeat", type=int, default=15, help="timed runs per row (median reported)")
    args = parser.parse_args(argv)
    rows = run(args.repeat)
    cases = sorted({c for c, _ in rows})
    for case in cases:
        base = rows.get((case, "rigkit lbs"))
        print(f"\n{case}")
        print(f"  {'implementation':<28} {'M vertices/s':>13} {'rigkit lbs is':>15}")
        for (c, name), rate in rows.items():
            if c == case:
                print(f"  {name:<28} {rate / 1e6:13.1f} {base / rate:14.2f}x")


if __name__ == "__main__":
    main()
