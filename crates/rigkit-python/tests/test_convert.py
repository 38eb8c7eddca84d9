"""Conversion and retargeting from Python: outputs reload with the same skinned result / motion."""

import numpy as np
import pytest

import rigkit


def test_glb_round_trip_keeps_the_skinned_positions(data, tmp_path):
    src = data / "gltf" / "CesiumMan.glb"
    out = tmp_path / "copy.glb"
    rigkit.convert(src, out)
    a, b = rigkit.load(src), rigkit.load(out)
    t = a.clips[0].start + 0.5 * a.clips[0].duration
    pa = a.meshes[0].skin(a.skeleton.fk(a.clips[0].sample(t)))[0]
    pb = b.meshes[0].skin(b.skeleton.fk(b.clips[0].sample(t)))[0]
    diag = np.linalg.norm(pa.max(0) - pa.min(0))
    assert np.abs(pa - pb).max() <= 1e-6 * diag


def test_retarget_a_walk_onto_cesium_man(data, tmp_path):
    out = tmp_path / "walk.glb"
    report = rigkit.retarget(data / "bvh" / "cmu_16_15_walk.bvh", data / "gltf" / "CesiumMan.glb", out)
    assert report["mapped"] and report["upright"]
    asset = rigkit.load(out)
    assert len(asset.clips) == 1 and asset.clips[0].duration > 3.0
    with pytest.raises(ValueError, match="root"):
        rigkit.retarget(data / "bvh" / "cmu_16_15_walk.bvh", data / "gltf" / "CesiumMan.glb", out, root="sideways")
    with pytest.raises(rigkit.FileFormatError):
        rigkit.convert(data / "gltf" / "CesiumMan.glb", tmp_path / "x.txt")
