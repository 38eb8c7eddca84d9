"""Blender's Automatic Weights (bone heat) as a reference for `rigkit::skin::heat_weights`.

    /tmp/bpyenv/bin/python heat_weights.py OUT.json [MODEL.glb ...]
    /tmp/bpyenv/bin/python heat_weights.py --bench RUNS      # prints {"blender_heat_s": [...]}

For the 10,050-vertex cylinder (built here: 201 rings x 50 segments, radius 0.1, length 1 along
+X, open ends, three bones of 1/3 along the axis, as rigkit-python's bench.twisted_cylinder) and
each MODEL (glTF, imported with the default options, then vertices at the same position merged
(`bmesh.ops.remove_doubles`, distance 1e-6) so that Blender weights the welded surface rigkit
weights, not one piece per UV or normal seam as the import leaves it): removes the mesh's vertex groups, Armature
modifier and parent, then runs `bpy.ops.object.parent_set(type='ARMATURE_AUTO')` with the mesh
selected and the armature active, and records what it computed.

OUT.json: {"blender": VERSION, "cases": [{"name", "seconds" (the parent_set call),
  "positions": [[x, y, z]...] (the mesh's vertices in armature space),
  "triangles": [[a, b, c]...] (its loop triangles),
  "bones": [{"name", "head", "tail", "parent"}] (deform bones, armature space, parent an index or null),
  "weights": [[vertex, bone, w]...] (every vertex-group entry, unnormalised, as Blender stores them)}]}

The same positions, triangles and bone segments go into rigkit, so the comparison does not depend
on how the glTF importer orders or merges vertices or where it puts bone tails.
"""

import json
import statistics
import sys
import time

import bpy


def cylinder(rings=201, segments=50, radius=0.1, length=1.0):
    import math

    verts = []
    for r in range(rings):
        x = length * r / (rings - 1)
        for s in range(segments):
            a = 2 * math.pi * s / segments
            verts.append((x, radius * math.cos(a), radius * math.sin(a)))
    faces = []
    for r in range(rings - 1):
        for s in range(segments):
            a = r * segments + s
            b = r * segments + (s + 1) % segments
            faces.append((a, b, b + segments, a + segments))
    mesh = bpy.data.meshes.new("cylinder")
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    obj = bpy.data.objects.new("cylinder", mesh)
    bpy.context.collection.objects.link(obj)
    arm_data = bpy.data.armatures.new("rig")
    arm = bpy.data.objects.new("rig", arm_data)
    bpy.context.collection.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    parent = None
    for i in range(3):
        b = arm_data.edit_bones.new(f"bone{i}")
        b.head = (length * i / 3, 0, 0)
        b.tail = (length * (i + 1) / 3, 0, 0)
        if parent is not None:
            b.parent = parent
            b.use_connect = True
        parent = b
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj, arm


def import_model(path):
    bpy.ops.import_scene.gltf(filepath=path)
    for obj in bpy.context.scene.objects:
        if obj.type == "MESH" and any(m.type == "ARMATURE" for m in obj.modifiers):
            arm = next(m.object for m in obj.modifiers if m.type == "ARMATURE")
            weld(obj.data)
            return obj, arm
    sys.exit(f"{path}: no mesh with an Armature modifier")


def weld(me):
    """Merges the vertices at one position: the import keeps every UV and normal seam split
    (CesiumMan: 3,273 vertices on 2,338 positions; Fox: 576 loose triangles; RiggedFigure: 370 on
    130), and Blender's heat would then stop at every seam where rigkit's (which welds) crosses."""
    import bmesh

    bm = bmesh.new()
    bm.from_mesh(me)
    bmesh.ops.remove_doubles(bm, verts=bm.verts, dist=1e-6)
    bm.to_mesh(me)
    bm.free()
    me.update()


def auto_weights(obj, arm):
    """Strips obj's weights and binding, runs ARMATURE_AUTO, returns its wall time."""
    obj.vertex_groups.clear()
    for m in list(obj.modifiers):
        if m.type == "ARMATURE":
            obj.modifiers.remove(m)
    world = obj.matrix_world.copy()
    obj.parent = None
    obj.matrix_world = world
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    arm.select_set(True)
    bpy.context.view_layer.objects.active = arm
    start = time.perf_counter()
    bpy.ops.object.parent_set(type="ARMATURE_AUTO")
    return time.perf_counter() - start


def record(name, obj, arm, seconds):
    to_arm = arm.matrix_world.inverted() @ obj.matrix_world
    me = obj.data
    me.calc_loop_triangles()
    r = lambda v: [round(float(c), 7) for c in v]
    bones = [b for b in arm.data.bones if b.use_deform]
    index = {b.name: i for i, b in enumerate(bones)}
    group_bone = {g.index: index.get(g.name) for g in obj.vertex_groups}
    weights = []
    for v in me.vertices:
        for g in v.groups:
            b = group_bone.get(g.group)
            if b is not None and g.weight > 0:
                weights.append([v.index, b, round(float(g.weight), 7)])
    return {
        "name": name,
        "seconds": seconds,
        "positions": [r(to_arm @ v.co) for v in me.vertices],
        "triangles": [list(t.vertices) for t in me.loop_triangles],
        "bones": [
            {
                "name": b.name,
                "head": r(b.head_local),
                "tail": r(b.tail_local),
                "parent": index.get(b.parent.name) if b.parent else None,
            }
            for b in bones
        ],
        "weights": weights,
    }


def main():
    if sys.argv[1] == "--bench":
        runs = int(sys.argv[2])
        times = []
        for _ in range(runs):
            bpy.ops.wm.read_factory_settings(use_empty=True)
            obj, arm = cylinder()
            times.append(auto_weights(obj, arm))
        print(json.dumps({"blender_heat_s": times, "median": statistics.median(times)}))
        return
    out = sys.argv[1]
    cases = []
    bpy.ops.wm.read_factory_settings(use_empty=True)
    obj, arm = cylinder()
    cases.append(record("cylinder_10050", obj, arm, auto_weights(obj, arm)))
    for path in sys.argv[2:]:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        obj, arm = import_model(path)
        name = path.rsplit("/", 1)[-1].rsplit(".", 1)[0]
        cases.append(record(name, obj, arm, auto_weights(obj, arm)))
        print(f"{name}: {len(cases[-1]['positions'])} vertices, {cases[-1]['seconds']:.3f} s", file=sys.stderr)
    with open(out, "w") as f:
        json.dump({"blender": bpy.app.version_string, "cases": cases}, f, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()
