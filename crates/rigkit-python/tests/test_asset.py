"""Loading, FK, sampling and mesh skinning, against numpy and the rigkit CLI on the shared models."""

import json
import subprocess

import numpy as np
import pytest

import rigkit
from reference import fk, trs_matrices

GLTF = ["CesiumMan.glb", "Fox.glb", "KayKit_Knight.glb", "RecursiveSkeletons.glb", "RiggedFigure.glb",
        "RiggedSimple.glb", "SimpleSkin.gltf"]


def numpy_fk(skeleton, pose):
    local = trs_matrices(pose.translations.astype(np.float64), pose.rotations.astype(np.float64),
                         pose.scales.astype(np.float64))
    return fk(skeleton.parents, local)


@pytest.mark.parametrize("name", GLTF)
def test_fk_equals_numpy_and_skin_equals_cli(name, data, rigkit_cli, tmp_path):
    asset = rigkit.load(data / "gltf" / name)
    sk = asset.skeleton
    assert len(sk.names) == len(sk) and asset.skeletons[0].names == sk.names
    parents = sk.parents
    assert parents.dtype == np.int32 and all(p < i for i, p in enumerate(parents))
    clip = asset.clips[0] if asset.clips else None
    t = clip.start + 0.37 * clip.duration if clip else 0.0
    pose = clip.sample(t) if clip else sk.rest_pose
    model = sk.fk(pose)
    assert model.shape == (len(sk), 4, 4) and model.dtype == np.float32
    ref = numpy_fk(sk, pose)
    scale = max(1.0, np.abs(ref[:, :3, 3]).max())
    np.testing.assert_allclose(model, ref, atol=2e-5 * scale)

    out = tmp_path / "skin.json"
    args = [str(rigkit_cli), "skin", str(data / "gltf" / name), "--method", "dqs", "--out", str(out)]
    if clip:
        # The CLI's --time counts from the clip's start.
        args += ["--clip", "0", "--time", repr(t - clip.start)]
    subprocess.run(args, check=True, capture_output=True)
    cli = json.loads(out.read_text())["meshes"]
    skinned = [m for m in asset.meshes if m.skin_joints is not None]
    assert len(cli) == len(skinned)
    for m, c in zip(skinned, cli):
        p, n = m.skin(model, method="dqs")
        assert (m.mesh, m.primitive) == (c["mesh"], c["primitive"])
        np.testing.assert_allclose(p, np.array(c["positions"]), atol=1e-5 * scale)


def test_clip_sampling_and_looping(data):
    asset = rigkit.load(data / "gltf" / "Fox.glb")
    walk = next(c for c in asset.clips if c.name == "Walk")
    assert walk.duration > 0 and walk.names == asset.skeleton.names and walk.channels > 0
    a = walk.sample(walk.start + 0.2)
    b = walk.sample(walk.start + 0.2 + 3 * walk.duration, loop=True)
    np.testing.assert_allclose(a.rotations, b.rotations, atol=1e-4)
    assert np.allclose(np.linalg.norm(a.rotations, axis=1), 1, atol=1e-5)


def test_bvh_loads_with_explicit_scale(data):
    path = data / "bvh" / "cmu_131_01_start_walk_stop.bvh"
    a = rigkit.load(path)
    b = rigkit.load(path, bvh_scale=0.056)
    assert len(a.clips) == 1 and a.meshes == []
    pa = a.skeleton.fk(a.clips[0].sample(1.0))
    pb = b.skeleton.fk(b.clips[0].sample(1.0))
    np.testing.assert_allclose(pb[:, :3, 3], 0.056 * pa[:, :3, 3], rtol=1e-4, atol=1e-5)


def test_pose_round_trip_and_errors():
    t = np.zeros((2, 3))
    q = np.array([[0, 0, 0, 2.0], [0, 0, 1, 0]])
    s = np.ones((2, 3))
    p = rigkit.Pose(t, q, s)
    np.testing.assert_allclose(p.rotations[0], [0, 0, 0, 1])
    with pytest.raises(ValueError, match="rotations: has shape"):
        rigkit.Pose(t, q[:, :3], s)
    with pytest.raises(ValueError, match="zero quaternion"):
        rigkit.Pose(t, np.zeros((2, 4)), s)


def test_missing_and_corrupt_files_raise(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.glb"):
        rigkit.load(tmp_path / "nope.glb")
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"glTF\x02\x00\x00\x00" + b"\x00" * 5)
    with pytest.raises(rigkit.FileFormatError, match="bad.glb"):
        rigkit.load(bad)
    bvh = tmp_path / "bad.bvh"
    bvh.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n}\n")
    with pytest.raises(rigkit.FileFormatError, match="MOTION"):
        rigkit.load(bvh)
    assert issubclass(rigkit.FileFormatError, rigkit.RigkitError)
    with pytest.raises(rigkit.FileFormatError):
        rigkit.load(tmp_path / "file.txt")


def test_fk_rejects_a_pose_of_the_wrong_size(data):
    asset = rigkit.load(data / "gltf" / "RiggedSimple.glb")
    pose = rigkit.Pose(np.zeros((1, 3)), np.array([[0, 0, 0, 1.0]]), np.ones((1, 3)))
    with pytest.raises(ValueError, match="local pose"):
        asset.skeleton.fk(pose)
    with pytest.raises(ValueError, match="model_matrices"):
        asset.meshes[0].skin(np.zeros((3, 4, 3)))
