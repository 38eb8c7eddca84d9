"""Issue 27 point 5 and 6: what the Python API promises (report dicts, clip indices and names,
one exception class, refused blend weights, read-only arrays, documented formats, a palette to
skin with), each checked against what it did before."""

import json
import re

import numpy as np
import pytest

import rigkit

WALK = "cmu_16_15_walk.bvh"


def test_retarget_returns_a_dict_report_and_takes_a_dict_map(data, tmp_path):
    motion, onto = data / "bvh" / WALK, data / "gltf" / "CesiumMan.glb"
    report = rigkit.retarget(motion, onto, tmp_path / "a.glb")
    assert isinstance(report, dict), "retarget() returned JSON text, not a dict"
    assert report["upright"] is True and report["frames"] > 100 and report["scale"] > 0
    the_map = report["map"]
    assert isinstance(the_map, dict) and any(v is not None for v in the_map.values())
    # The map fed back as a dict gives the same motion; as JSON text too (older code).
    again = rigkit.retarget(motion, onto, tmp_path / "b.glb", joint_map=the_map)
    assert again["map"] == the_map
    text = rigkit.retarget(motion, onto, tmp_path / "c.glb", joint_map=json.dumps(the_map))
    assert text["map"] == the_map
    a, b = rigkit.load(tmp_path / "a.glb"), rigkit.load(tmp_path / "b.glb")
    t = a.clips[0].start + 0.5 * a.clips[0].duration
    np.testing.assert_array_equal(a.clips[0].sample(t).rotations, b.clips[0].sample(t).rotations)
    with pytest.raises(rigkit.RigkitError, match="joint_map"):
        rigkit.retarget(motion, onto, tmp_path / "d.glb", joint_map=[("a", "b")])
    with pytest.raises(rigkit.RigkitError, match="joint_map"):
        rigkit.retarget(motion, onto, tmp_path / "d.glb", joint_map={"Skeleton_neck_joint_1": 3})


def test_clips_by_index_and_by_name_in_any_case(data, tmp_path):
    knight = data / "gltf" / "KayKit_Knight.glb"
    names = [c.name for c in rigkit.load(knight).clips]
    i = names.index("Walking_A")
    by_index = rigkit.retarget(knight, data / "gltf" / "CesiumMan.glb", tmp_path / "i.glb", clip=i)
    by_name = rigkit.retarget(knight, data / "gltf" / "CesiumMan.glb", tmp_path / "n.glb", clip="walking_a")
    assert by_index["map"] == by_name["map"] and by_index["frames"] == by_name["frames"]
    a, b = rigkit.load(tmp_path / "i.glb"), rigkit.load(tmp_path / "n.glb")
    assert a.clips[0].duration == b.clips[0].duration
    with pytest.raises(rigkit.RigkitError, match=r"no such clip.*Walking_A"):
        rigkit.retarget(knight, data / "gltf" / "CesiumMan.glb", tmp_path / "x.glb", clip="Walking_Z")
    with pytest.raises(rigkit.RigkitError, match="index 0"):
        rigkit.retarget(knight, data / "gltf" / "CesiumMan.glb", tmp_path / "x.glb", clip=len(names))
    # convert takes an index too (BVH export of one clip), and a name in any case.
    rigkit.convert(knight, tmp_path / "k.bvh", clip=i)
    rigkit.convert(knight, tmp_path / "k2.bvh", clip="WALKING_A")
    assert (tmp_path / "k.bvh").read_bytes() == (tmp_path / "k2.bvh").read_bytes()


def test_every_rigkit_error_is_a_rigkit_error(data, tmp_path):
    motion = data / "bvh" / WALK
    # A biped onto the Fox: refused, naming the file.
    with pytest.raises(rigkit.RigkitError, match="Fox.glb"):
        rigkit.retarget(motion, data / "gltf" / "Fox.glb", tmp_path / "fox.glb")
    assert not (tmp_path / "fox.glb").exists()
    with pytest.raises(rigkit.RigkitError, match="root"):
        rigkit.retarget(motion, data / "gltf" / "CesiumMan.glb", tmp_path / "r.glb", root="sideways")
    with pytest.raises(rigkit.FileFormatError, match="glb"):
        rigkit.retarget(motion, data / "gltf" / "CesiumMan.glb", tmp_path / "r.txt")
    # Missing files: a RigkitError that is still a FileNotFoundError.
    with pytest.raises(rigkit.RigkitError) as e:
        rigkit.load(tmp_path / "missing.glb")
    assert isinstance(e.value, FileNotFoundError)
    # Argument errors and lookups: RigkitError, still ValueError / KeyError for old code.
    asset = rigkit.load(data / "gltf" / "CesiumMan.glb")
    with pytest.raises(rigkit.RigkitError) as e:
        asset.clips[0].sample(float("nan"))
    assert isinstance(e.value, ValueError)
    with pytest.raises(rigkit.RigkitError) as e:
        asset.skeleton.index("no such joint")
    assert isinstance(e.value, KeyError)
    assert issubclass(rigkit.FileFormatError, rigkit.RigkitError)


@pytest.mark.parametrize(
    "weights, message",
    [([], "nothing to blend"), ([-0.5, 1.5], r"weights\[0\]"), ([float("nan"), 1.0], r"weights\[0\]"),
     ([1.0, float("inf")], r"weights\[1\]"), ([0.0, 0.0], "all zero"), ([1.0], "1 weights for 2 poses")],
)
def test_blend_refuses_weights_it_cannot_mean(data, weights, message):
    asset = rigkit.load(data / "gltf" / "CesiumMan.glb")
    clip = asset.clips[0]
    a, b = clip.sample(clip.start), clip.sample(clip.start + 0.5)
    poses = [] if not weights else [a, b]
    with pytest.raises(rigkit.RigkitError, match=message):
        rigkit.blend(asset.skeleton.rest_pose, poses, weights)
    # Fine weights still blend (and need not sum to one).
    out = rigkit.blend(asset.skeleton.rest_pose, [a, b], [0.0, 2.0])
    np.testing.assert_allclose(out.rotations, b.rotations, atol=1e-6)


def test_arrays_read_from_objects_are_read_only(data):
    asset = rigkit.load(data / "gltf" / "CesiumMan.glb")
    mesh = asset.meshes[0]
    pose = asset.clips[0].sample(0.3)
    crowd = rigkit.Crowd("circle", 8)
    arrays = {
        "Pose.translations": pose.translations, "Pose.rotations": pose.rotations, "Pose.scales": pose.scales,
        "Skeleton.parents": asset.skeleton.parents, "SkinnedMesh.positions": mesh.positions,
        "SkinnedMesh.normals": mesh.normals, "SkinnedMesh.triangles": mesh.triangles,
        "SkinnedMesh.joints": mesh.joints, "SkinnedMesh.weights": mesh.weights,
        "SkinnedMesh.inverse_bind_matrices": mesh.inverse_bind_matrices,
        "Crowd.positions": crowd.positions, "Crowd.velocities": crowd.velocities,
        "Crowd.goals": crowd.goals, "Crowd.radii": crowd.radii,
    }
    for name, a in arrays.items():
        assert not a.flags.writeable, f"{name} is a writable copy: an edit to it would vanish"
        with pytest.raises(ValueError, match="read-only"):
            a.flat[0] = 1
    # A copy is the caller's to edit; results of calls are the caller's too.
    t = pose.translations.copy()
    t[0] = 1
    assert asset.skeleton.fk(pose).flags.writeable


def test_load_doc_lists_every_format_that_loads(data):
    doc = rigkit.load.__doc__
    files = {".gltf": data / "gltf" / "SimpleSkin.gltf", ".glb": data / "gltf" / "CesiumMan.glb",
             ".bvh": data / "bvh" / WALK, ".dae": data / "collada" / "gz_walk_human.dae",
             ".fbx": data / "fbx" / "quaternius_male_casual_11stacks_fbx7400_binary.fbx"}
    for ext, path in files.items():
        assert re.search(re.escape(ext) + r"\b", doc), f"load.__doc__ does not say {ext} loads"
        assert len(rigkit.load(path).skeleton) > 0
    with pytest.raises(rigkit.FileFormatError, match="unknown extension"):
        rigkit.load(data / "SOURCES.md")


def test_palette_is_model_times_inverse_bind_and_skins_like_the_mesh(data):
    asset = rigkit.load(data / "gltf" / "CesiumMan.glb")
    mesh = asset.meshes[0]
    clip = asset.clips[0]
    model = asset.skeleton.fk(clip.sample(clip.start + 0.4))
    palette = mesh.palette(model)
    ibm = mesh.inverse_bind_matrices
    assert palette.shape == ibm.shape == (len(mesh.skin_joints), 4, 4)
    expected = model[np.array(mesh.skin_joints)].astype(np.float64) @ ibm.astype(np.float64)
    np.testing.assert_allclose(palette, expected, atol=1e-5)
    mine, _ = rigkit.skin.lbs(palette, mesh.joints, mesh.weights, mesh.positions)
    theirs, _ = mesh.skin(model, method="lbs")
    np.testing.assert_allclose(mine, theirs, atol=1e-5)
