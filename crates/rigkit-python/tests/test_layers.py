"""Pose blending from Python against a numpy nlerp/lerp reference."""

import numpy as np
import pytest

import rigkit


def random_pose(rng, n):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return rigkit.Pose(rng.normal(size=(n, 3)), q, rng.uniform(0.5, 2, size=(n, 3)))


def test_two_way_blend_equals_numpy_nlerp_and_lerp():
    rng = np.random.default_rng(3)
    a, b = random_pose(rng, 30), random_pose(rng, 30)
    rest = random_pose(rng, 30)
    out = rigkit.blend(rest, [a, b], [0.3, 0.7])
    np.testing.assert_allclose(out.translations, 0.3 * a.translations + 0.7 * b.translations, atol=1e-5)
    np.testing.assert_allclose(out.scales, 0.3 * a.scales + 0.7 * b.scales, atol=1e-5)
    qb = b.rotations * np.sign(np.sum(a.rotations * b.rotations, axis=1))[:, None]
    q = 0.3 * a.rotations + 0.7 * qb
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    # Same rotation up to sign.
    assert np.all(np.abs(np.sum(out.rotations * q, axis=1)) > 1 - 1e-5)


def test_zero_weights_are_refused_and_a_zero_mask_changes_nothing():
    rng = np.random.default_rng(4)
    a, rest = random_pose(rng, 10), random_pose(rng, 10)
    # All-zero weights used to give the rest pose silently; now they are refused (issue 27).
    with pytest.raises(rigkit.RigkitError, match="all zero"):
        rigkit.blend(rest, [a], [0.0])
    masked = rigkit.blend(rest, [a], [1.0], masks=[np.zeros(10)])
    np.testing.assert_allclose(masked.translations, rest.translations, atol=1e-6)
    identity = rigkit.Pose(np.zeros((10, 3)), np.tile([0, 0, 0, 1.0], (10, 1)), np.ones((10, 3)))
    same = rigkit.add_layer(a, identity, 0.8)
    np.testing.assert_allclose(same.translations, a.translations, atol=1e-6)
    with pytest.raises(ValueError, match="weights"):
        rigkit.blend(rest, [a], [0.5, 0.5])
    with pytest.raises(ValueError, match="mask"):
        rigkit.blend(rest, [a], [1.0], masks=[np.zeros(3)])
