"""Where Blender's joint positions lose precision on an FBX file: Blender's evaluated bone heads
(float32 all the way, as fbx_reference.py records them) against the same pose recomposed in
float64 from Blender's own stored data (the bones' rest matrices and the f-curve channels
location / rotation / scale at that frame, which Blender keeps in float32).

  evaluated  - Blender's depsgraph result: `armature.matrix_world @ pose_bone.head`
  recomposed - float64: world = armature @ parent_pose @ inv(parent_rest) @ rest @ T(loc) R(quat) S(scale)
               (no T(loc) for a connected bone, whose head stays on its parent's tail)

Their difference is the rounding of Blender's evaluation (float32 matrix products down the
chain); what the recomposed position still differs from an exact float64 evaluation of the file
(the Rust test `fbx_blender::blender_gap_is_blenders_against_an_f64_evaluation`, which
evaluates the file with ufbx in float64) is the rounding of the data Blender's importer
stored (float32 rest matrices and f-curve keys computed in float32 mathutils).

Writes `fbx_gap_trace_<stem>.json` beside this script: for each frame of fbx_<stem>.json's first
stack samples, every bone's evaluated and recomposed head (Blender world, Z up, metres).

Run:  /tmp/bpyenv/bin/python reference/blender/fbx_gap_trace.py [FBX_FILE]
      (default: the CMU 08_02 walk of $RIGKIT_DATA, else ../shared/data, the one file beyond 1e-5 of the height)
"""

import json
import os
import sys

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.environ.get("RIGKIT_DATA") or os.path.join(HERE, "..", "..", "..", "shared", "data")
DEFAULT = os.path.join(DATA, "fbx", "cmu_08_02_walk_isaacgymenvs_fbx7400_binary.fbx")


def m64(m):
    return np.array([list(row) for row in m], dtype=np.float64)


def basis64(pb):
    """T(location) R(rotation) S(scale) of a pose bone's channels, in float64; a connected bone
    (head on its parent's tail) ignores its location, as Blender's pose evaluation does."""
    t = np.eye(4)
    if not pb.bone.use_connect:
        t[:3, 3] = list(pb.location)
    if pb.rotation_mode == "QUATERNION":
        w, x, y, z = (float(c) for c in pb.rotation_quaternion)
        n = np.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / n, x / n, y / n, z / n
        r3 = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
    else:
        r3 = m64(pb.rotation_euler.to_matrix())  # not reached on the shared files
    r = np.eye(4)
    r[:3, :3] = r3
    s = np.diag([float(c) for c in pb.scale] + [1.0])
    return t @ r @ s


def recompose(arm):
    pose = {}
    for pb in arm.pose.bones:  # parents come before children
        b = pb.bone
        assert b.inherit_scale == "FULL" and b.use_inherit_rotation and b.use_local_location, b.name
        local = basis64(pb)
        if pb.parent is None:
            pose[pb.name] = m64(b.matrix_local) @ local
        else:
            rel = np.linalg.inv(m64(b.parent.matrix_local)) @ m64(b.matrix_local)
            pose[pb.name] = pose[pb.parent.name] @ rel @ local
    w = m64(arm.matrix_world)
    return {n: list((w @ m)[:3, 3]) for n, m in pose.items()}


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else DEFAULT
    stem = os.path.splitext(os.path.basename(path))[0]
    with open(os.path.join(HERE, f"fbx_{stem}.json")) as f:
        reference = json.load(f)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.fbx(filepath=path)
    scene = bpy.context.scene
    arm = next(o for o in scene.objects if o.type == "ARMATURE" and o.animation_data)
    out = {"file": os.path.basename(path), "blender": bpy.app.version_string, "samples": []}
    stack = reference["stacks"][0]
    for s in stack["samples"]:
        fr = s["frame"]
        whole = int(fr // 1)
        scene.frame_set(whole, subframe=fr - whole)
        bpy.context.evaluated_depsgraph_get().update()
        evaluated = {pb.name: list(arm.matrix_world @ pb.head) for pb in arm.pose.bones}
        assert all(evaluated[n] == s["bones"][n] for n in s["bones"]), "not fbx_reference.py's pose"
        out["samples"].append(
            {"action": stack["action"], "frame": fr, "evaluated": evaluated, "recomposed": recompose(arm)}
        )
    with open(os.path.join(HERE, f"fbx_gap_trace_{stem}.json"), "w") as f:
        json.dump(out, f, separators=(",", ":"))
    print("wrote", f"fbx_gap_trace_{stem}.json", len(out["samples"]), "samples")


main()
