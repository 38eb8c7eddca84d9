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


def test_line_of_action_head_to_foot_through_the_hips(data):
    """A whole-body S on CesiumMan, neck to right foot: the two-branch line through the hips,
    measured again here by numpy FK against the drawn curve moved to the hips and scaled."""
    asset = rigkit.load(data / "gltf" / "CesiumMan.glb")
    sk = asset.skeleton
    rest = sk.fk(sk.rest_pose)[:, :3, 3]
    neck, foot = "Skeleton_neck_joint_2", "leg_joint_R_5"
    a, b = rest[sk.index(neck)][:2], rest[sk.index(foot)][:2]
    s = np.linspace(0, 1, 49)[:, None]
    d = b - a
    pts = a + s * d + 0.18 * np.sin(2 * np.pi * s) * np.array([-d[1], d[0]])
    pose, report = rigkit.expressive.line_of_action(sk, neck, foot, pts, view="front")
    chain = report["chain"]
    hips = "Skeleton_torso_joint_1"
    assert chain[0] == neck and chain[-1] == foot and hips in chain
    assert report["worst_limit_violation"] < 1e-4
    local = trs_matrices(pose.translations.astype(np.float64), pose.rotations.astype(np.float64),
                         pose.scales.astype(np.float64))
    world = fk(sk.parents, local)[:, :3, 3]
    line = world[[sk.index(n) for n in chain]][:, :2]
    # The placement: the curve scaled to the two branches' length, the point at the hips'
    # arc-length fraction on the hips (the pelvis takes no arc length).
    k = chain.index(hips)
    lengths = np.linalg.norm(np.diff(world[[sk.index(n) for n in chain]], axis=0), axis=1)
    upper, lower = lengths[:k].sum(), lengths[k + 1:].sum()
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    scale = (upper + lower) / arc[-1]
    at = arc[-1] * upper / (upper + lower)
    split = np.array([np.interp(at, arc, pts[:, 0]), np.interp(at, arc, pts[:, 1])])
    placed = line[k] + (pts - split) * scale

    def distance(p):
        seg_a, seg_d = placed[:-1], np.diff(placed, axis=0)
        t = np.clip(((p - seg_a) * seg_d).sum(1) / (seg_d * seg_d).sum(1), 0, 1)
        return np.min(np.linalg.norm(seg_a + seg_d * t[:, None] - p, axis=1))

    u = (np.arange(8) + 0.5) / 8
    along = np.mean([distance(p + (q - p) * w) for p, q in zip(line[:-1], line[1:]) for w in u])
    height = rest[:, 1].max() - rest[:, 1].min()
    assert along < 0.02 * height
    assert abs(along - report["mean_bone_distance"]) < 1e-4 * height
