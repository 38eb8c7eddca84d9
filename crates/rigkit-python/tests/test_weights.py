"""Bone-heat weights and centre-of-rotation skinning from Python."""

import numpy as np
import pytest

import rigkit


def tube(rings=41, segments=16, radius=0.1, length=1.0):
    """An open tube along +x and its quads split into triangles."""
    x = np.linspace(0, length, rings)
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    X, A = np.meshgrid(x, a, indexing="ij")
    v = np.stack([X, radius * np.cos(A), radius * np.sin(A)], -1).reshape(-1, 3)
    f = []
    for r in range(rings - 1):
        for s in range(segments):
            p, q = r * segments + s, r * segments + (s + 1) % segments
            f += [[p, q, q + segments], [p, q + segments, p + segments]]
    return v, np.array(f)


def test_heat_weights_a_tube_and_say_how():
    v, f = tube()
    bones = np.array([[[0, 0, 0], [0.5, 0, 0]], [[0.5, 0, 0], [1, 0, 0]]])
    joints, weights, report = rigkit.weights.heat(v, f, bones, parents=[-1, 0])
    assert joints.shape == (len(v), 4) and weights.dtype == np.float32
    np.testing.assert_allclose(weights.sum(1), 1, atol=1e-6)
    assert report["heat_vertices"] == len(v) and report["fallback_vertices"] == 0
    # The first ring belongs to bone 0, the last to bone 1.
    assert np.all(joints[:16, 0] == 0) and np.all(weights[:16, 0] > 0.99)
    assert np.all(joints[-16:, 0] == 1) and np.all(weights[-16:, 0] > 0.99)
    j2, w2, _ = rigkit.weights.heat(v, f, bones, max_influences=2)
    assert j2.shape == (len(v), 2)


def test_heat_errors_name_the_problem():
    v, f = tube()
    bones = np.array([[[0, 0, 0], [1, 0, 0]]])
    with pytest.raises(ValueError, match="no triangles"):
        rigkit.weights.heat(v, np.zeros((0, 3), dtype=np.int64), bones)
    bad = v.copy()
    bad[3, 0] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        rigkit.weights.heat(bad, f, bones)


def test_cor_keeps_a_twisted_tube_round():
    v, f = tube(rings=81, segments=24)
    bones = np.array([[[0, 0, 0], [0.5, 0, 0]], [[0.5, 0, 0], [1, 0, 0]]])
    joints, weights, _ = rigkit.weights.heat(v, f, bones)
    # The second bone twisted 180 degrees about its own axis (x), about x = 0.5.
    twist = np.eye(4, dtype=np.float32)
    twist[1:3, 1:3] = [[-1, 0], [0, -1]]
    palette = np.stack([np.eye(4, dtype=np.float32), twist])
    ring = np.abs(v[:, 0] - 0.5) < 1e-6
    lbs, _ = rigkit.skin.lbs(palette, joints, weights, v)
    cor, _ = rigkit.skin.cor(palette, joints, weights, v, f)

    def radius(p):
        return np.linalg.norm(p[ring][:, 1:], axis=1).mean() / 0.1

    assert radius(lbs) < 0.2
    assert radius(cor) > 0.97
    one, _ = rigkit.skin.cor(palette, joints, weights, v, f, threads=1)
    assert np.array_equal(one, cor)
