"""Blender's FBX importer (bpy 5.0.1, default options) as the reference for rigkit's FBX import.

For every binary FBX file in the shared data (Blender reads no ASCII FBX), writes
`fbx_<stem>.json` beside this script with, in Blender's world space (Z up, metres):
  - "rest": bone head world positions and skinned vertex positions with no animation
    (a second import with use_anim=False, so the pose is the file's default node transforms);
  - for every action (one per FBX animation stack), at its first, middle and last key frame:
    bone heads and skinned vertices.
Vertices are Blender's mesh vertices (FBX control points) in order; rigkit's test maps its
split vertices back to them through positions at rest.

Run:  python3.11 -m venv /tmp/bpy && /tmp/bpy/bin/pip install bpy==5.0.1
      /tmp/bpy/bin/python reference/blender/fbx_reference.py [DATA_DIR]
"""

import json
import os
import sys

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "..", "..", "shared", "data", "fbx")


def snapshot():
    dg = bpy.context.evaluated_depsgraph_get()
    dg.update()
    bones = {}
    verts = {}
    for o in bpy.context.scene.objects:
        if o.type == "ARMATURE":
            for pb in o.pose.bones:
                bones[pb.name] = list(o.matrix_world @ pb.head)
        if o.type == "MESH" and any(m.type == "ARMATURE" for m in o.modifiers):
            ev = o.evaluated_get(dg)
            me = ev.to_mesh()
            mw = o.matrix_world
            verts[o.name] = [list(mw @ v.co) for v in me.vertices]
            ev.to_mesh_clear()
    return {"bones": bones, "vertices": verts}


def key_frames(action):
    frames = set()
    for layer in action.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                for fc in bag.fcurves:
                    frames.update(round(k.co[0], 4) for k in fc.keyframe_points)
    return sorted(frames)


def work_around_light_bug():
    """Blender 5.0.1's importer sets `lamp.cycles.cast_shadow`, which Cycles no longer has, and
    fails on any file with a light (the assimp cube has one). Lights play no part here: ignore
    that one attribute."""
    import io_scene_fbx.import_fbx as imp

    original = imp.blen_read_light

    def read_light(fbx_tmpl, fbx_obj, settings):
        try:
            return original(fbx_tmpl, fbx_obj, settings)
        except AttributeError:
            return bpy.data.lights.new(name="light", type="POINT")

    imp.blen_read_light = read_light


def main():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    work_around_light_bug()
    for name in sorted(os.listdir(DATA)):
        if not name.endswith(".fbx"):
            continue
        path = os.path.join(DATA, name)
        with open(path, "rb") as f:
            if not f.read(20).startswith(b"Kaydara FBX Binary"):
                print("skip (ASCII; Blender reads binary FBX only):", name)
                continue
        bpy.ops.wm.read_factory_settings(use_empty=True)
        bpy.ops.import_scene.fbx(filepath=path, use_anim=False)
        out = {"file": name, "blender": bpy.app.version_string, "rest": snapshot(), "stacks": []}

        bpy.ops.wm.read_factory_settings(use_empty=True)
        bpy.ops.import_scene.fbx(filepath=path)
        scene = bpy.context.scene
        fps = scene.render.fps / scene.render.fps_base
        out["fps"] = fps
        arm = [o for o in scene.objects if o.type == "ARMATURE" and o.animation_data]
        for action in bpy.data.actions:
            frames = key_frames(action)
            slots = [s for s in action.slots if s.target_id_type == "OBJECT"]
            if not frames or not slots or not arm:
                continue
            for o in arm:
                o.animation_data.action = action
                o.animation_data.action_slot = slots[0]
            picks = sorted({frames[0], frames[len(frames) // 2], frames[-1]})
            samples = []
            for fr in picks:
                whole = int(fr // 1)
                scene.frame_set(whole, subframe=fr - whole)
                s = snapshot()
                s["frame"] = fr
                samples.append(s)
            out["stacks"].append(
                {"action": action.name, "first_key_frame": frames[0], "samples": samples}
            )
        stem = os.path.splitext(name)[0]
        with open(os.path.join(HERE, f"fbx_{stem}.json"), "w") as f:
            json.dump(out, f, separators=(",", ":"))
        print("wrote", stem, len(out["stacks"]), "stacks")


main()
