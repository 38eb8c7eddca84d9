"""rigkit.usd: .usdc through usd-core. Runs where usd-core is installed (`pip install usd-core`);
elsewhere the usd-core tests print SKIP. reference/usd/validate_usd.py runs the validators and
UsdSkel skinning on the .usdc of every shared model (results committed, read by a Rust test)."""

import numpy as np
import pytest

import rigkit
import rigkit.usd


def test_refuses_other_extensions_before_importing_usd_core(data, tmp_path):
    with pytest.raises(ValueError, match="usdc"):
        rigkit.usd.save_usdc(data / "gltf" / "CesiumMan.glb", tmp_path / "x.usda")
    assert not (tmp_path / "x.usda").exists()


def test_cli_names_the_python_route(rigkit_cli, data, tmp_path):
    import subprocess

    r = subprocess.run([rigkit_cli, "convert", data / "gltf" / "CesiumMan.glb", tmp_path / "x.usdc"],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "python -m rigkit.usd" in r.stderr
    assert not (tmp_path / "x.usdc").exists()


def test_usdc_round_trip_keeps_the_skinned_points(data, tmp_path):
    try:
        from pxr import Usd, UsdSkel
    except ImportError:
        print("SKIP: usd-core not installed (pip install usd-core)")
        pytest.skip("usd-core not installed")
    out = tmp_path / "CesiumMan.usdc"
    rigkit.usd.save_usdc(data / "gltf" / "CesiumMan.glb", out)
    assert rigkit.usd.is_usdc(out)
    stage = Usd.Stage.Open(str(out))
    root = UsdSkel.Root(stage.GetPrimAtPath("/Root"))
    cache = UsdSkel.Cache()
    cache.Populate(root, Usd.TraverseInstanceProxies())
    bindings = cache.ComputeSkelBindings(root, Usd.TraverseInstanceProxies())
    assert len(bindings) == 1 and len(bindings[0].GetSkinningTargets()) == 1
    # UsdSkel's skinning at the first time sample equals rigkit's at the clip's start.
    skel = cache.GetSkelQuery(bindings[0].GetSkeleton())
    code = skel.GetAnimQuery().GetJointTransformTimeSamples()[0]
    target = bindings[0].GetSkinningTargets()[0]
    points = target.GetPrim().GetAttribute("points").Get(code)
    assert target.ComputeSkinnedPoints(skel.ComputeSkinningTransforms(code), points, code)
    asset = rigkit.load(data / "gltf" / "CesiumMan.glb")
    clip = asset.clips[0]
    ours = asset.meshes[0].skin(asset.skeleton.fk(clip.sample(clip.start)))[0]
    theirs = np.array(points, dtype=np.float64)
    diag = np.linalg.norm(ours.max(0) - ours.min(0))
    assert np.linalg.norm(ours - theirs, axis=1).max() <= 1e-5 * diag
