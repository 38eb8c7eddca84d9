"""Blender's Automatic Weights against the artists' weights, the Blender half of
`crates/rigkit/tests/heat_vs_artists.rs`.

    /tmp/bpyenv/bin/python heat_vs_artists.py OUT.json MODEL.glb ...

For each MODEL (glTF, imported with the default options) and each mesh with an Armature
modifier: a copy of the mesh whose weights are stripped and recomputed by
`parent_set(type='ARMATURE_AUTO')` (bones that none of the artists' weights use are not deform
bones while it runs, as `rigkit weights` leaves them out); then every action at 10 evenly spaced
frames over its range, both meshes evaluated (Armature modifier, LBS), and the distance between
the artist-weighted and the auto-weighted position of every vertex, over the bounding-box
diagonal of the artist-weighted meshes in the rest pose.

OUT.json: {"blender": VERSION, "models": [{"name", "vertices", "clips", "times",
  "mean_over_diagonal", "max_over_diagonal", "unweighted_vertices" (vertices of the copies that
  Automatic Weights left in no group), "seconds" (the parent_set calls)}]}
"""

import json
import sys
import time

import bpy
import numpy as np


def world_positions(obj):
    """Evaluated vertex positions of obj in world space, as an (n, 3) array."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(depsgraph)
    me = ev.to_mesh()
    co = np.empty(3 * len(me.vertices), dtype=np.float64)
    me.vertices.foreach_get("co", co)
    m = np.array(ev.matrix_world, dtype=np.float64)
    ev.to_mesh_clear()
    co = co.reshape(-1, 3)
    return co @ m[:3, :3].T + m[:3, 3]


def auto_copy(obj, arm):
    """A copy of obj (own mesh data) weighted by Automatic Weights; its parent_set seconds."""
    copy = obj.copy()
    copy.data = obj.data.copy()
    bpy.context.collection.objects.link(copy)
    copy.vertex_groups.clear()
    for m in list(copy.modifiers):
        if m.type == "ARMATURE":
            copy.modifiers.remove(m)
    world = copy.matrix_world.copy()
    copy.parent = None
    copy.matrix_world = world
    bpy.ops.object.select_all(action="DESELECT")
    copy.select_set(True)
    arm.select_set(True)
    bpy.context.view_layer.objects.active = arm
    start = time.perf_counter()
    bpy.ops.object.parent_set(type="ARMATURE_AUTO")
    return copy, time.perf_counter() - start


def model(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    meshes = [
        o
        for o in bpy.context.scene.objects
        if o.type == "MESH" and any(m.type == "ARMATURE" and m.object for m in o.modifiers)
    ]
    if not meshes:
        sys.exit(f"{path}: no mesh with an Armature modifier")
    arms = {next(m.object for m in o.modifiers if m.type == "ARMATURE") for o in meshes}
    # Bones some artist weight uses, per armature.
    used = set()
    for o in meshes:
        names = {g.index: g.name for g in o.vertex_groups}
        for v in o.data.vertices:
            for g in v.groups:
                if g.weight > 0 and g.group in names:
                    used.add(names[g.group])
    saved = {}
    for arm in arms:
        for b in arm.data.bones:
            saved[(arm.name, b.name)] = b.use_deform
            b.use_deform = b.name in used
    pairs, seconds, unweighted = [], 0.0, 0
    for o in meshes:
        arm = next(m.object for m in o.modifiers if m.type == "ARMATURE")
        copy, s = auto_copy(o, arm)
        seconds += s
        unweighted += sum(1 for v in copy.data.vertices if not any(g.weight > 0 for g in v.groups))
        pairs.append((o, copy))
    for arm in arms:
        for b in arm.data.bones:
            b.use_deform = saved[(arm.name, b.name)]
    for arm in arms:
        arm.data.pose_position = "REST"
    rest = np.concatenate([world_positions(o) for o, _ in pairs])
    diagonal = float(np.linalg.norm(rest.max(axis=0) - rest.min(axis=0)))
    for arm in arms:
        arm.data.pose_position = "POSE"
    actions = list(bpy.data.actions)
    scene = bpy.context.scene
    total, count, worst, times = 0.0, 0, 0.0, 0
    for act in actions:
        for arm in arms:
            ad = arm.animation_data or arm.animation_data_create()
            ad.action = act
            if getattr(ad, "action_slot", None) is None and len(getattr(act, "slots", [])) > 0:
                ad.action_slot = act.slots[0]
        start, end = act.frame_range
        for k in range(10):
            f = start + (end - start) * k / 9
            scene.frame_set(int(np.floor(f)), subframe=float(f - np.floor(f)))
            times += 1
            for o, c in pairs:
                d = np.linalg.norm(world_positions(o) - world_positions(c), axis=1)
                total += float(d.sum())
                count += len(d)
                worst = max(worst, float(d.max()))
    return {
        "name": path.rsplit("/", 1)[-1],
        "vertices": int(sum(len(o.data.vertices) for o, _ in pairs)),
        "clips": len(actions),
        "times": times,
        "mean_over_diagonal": total / max(count, 1) / diagonal,
        "max_over_diagonal": worst / diagonal,
        "unweighted_vertices": unweighted,
        "seconds": seconds,
    }


def main():
    out = sys.argv[1]
    models = []
    for path in sys.argv[2:]:
        r = model(path)
        print(
            f"{r['name']}: {r['vertices']} vertices, {r['clips']} clips, mean {100 * r['mean_over_diagonal']:.3f}% "
            f"max {100 * r['max_over_diagonal']:.2f}% of the diagonal, {r['unweighted_vertices']} unweighted",
            file=sys.stderr,
        )
        models.append(r)
    with open(out + ".tmp", "w") as f:
        json.dump({"blender": bpy.app.version_string, "models": models}, f, indent=1)
        f.write("\n")
    import os

    os.replace(out + ".tmp", out)


if __name__ == "__main__":
    main()
