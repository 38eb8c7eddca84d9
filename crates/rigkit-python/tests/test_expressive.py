"""rigkit.expressive from Python: the cartoon filter against the analytic step response (numpy),
and line-of-action posing checked by numpy FK."""

import numpy as np
import pytest

import rigkit
from reference import fk, trs_matrices


def test_cartoon_filter_step_matches_the_analytic_convolution():
    dt, sigma, a = 1e-3, 0.1, 1.0
    t = (np.arange(2001) - 1000) * dt
    t0 = -0.5 * dt
    x = (t > t0).astype(np.float64)
    y = rigkit.expressive.cartoon_filter(x, dt, sigma=sigma, amplitude=a)
    g = np.exp(-0.5 * ((t - t0) / sigma) ** 2) / (np.sqrt(2 * np.pi) * sigma)
    want = x - a * sigma**2 * (-(t - t0) / sigma**2) * g
    assert y.shape == x.shape and y.dtype == np.float64
    assert np.max(np.abs(y - want)) < 1e-4
    two = rigkit.expressive.cartoon_filter(np.stack([x, 2 * x], axis=1), dt, sigma=sigma)
    assert two.shape == (2001, 2) and np.allclose(two[:, 1], 2 * two[:, 0])
    with pytest.raises(ValueError):
        rigkit.expressive.cartoon_filter(x, 0.0)


def test_line_of_action_poses_the_knight_spine(data):
    asset = rigkit.load(data / "gltf" / "KayKit_Knight.glb")
    sk = asset.skeleton
    rest = sk.fk(sk.rest_pose)[:, :3, 3]
    hips, head = rest[sk.index("hips")], rest[sk.index("head")]
    s = np.linspace(0, 1, 40)[:, None]
    d = (head - hips)[:2]
    perp = np.array([-d[1], d[0]])
    pts = hips[:2] + s * d + 0.25 * np.sin(np.pi * s) * perp
    pose, report = rigkit.expressive.line_of_action(sk, "hips", "head", pts, view="front")
    assert report["chain"][0] == "hips" and report["chain"][-1] == "head"
    assert report["worst_limit_violation"] < 1e-4
    height = rest[:, 1].max() - rest[:, 1].min()
    assert report["mean_joint_distance"] < 0.02 * height
    # Independent check: numpy FK of the returned pose, the chest bent off the straight line.
    local = trs_matrices(pose.translations.astype(np.float64), pose.rotations.astype(np.float64),
                         pose.scales.astype(np.float64))
    world = fk(sk.parents, local)[:, :3, 3]
    chest = world[sk.index("chest")]
    assert abs(chest[0] - rest[sk.index("chest")][0]) > 0.01
    with pytest.raises(ValueError):
        rigkit.expressive.line_of_action(sk, "hips", "head", pts, view="top")
