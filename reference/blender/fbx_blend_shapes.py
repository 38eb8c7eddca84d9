"""A tiny FBX with blend shapes, made by Blender (bpy 5.0.1), and Blender's shape key positions.

None of the shared FBX files has a blend shape (no `BlendShape` deformer in any of the six;
docs/bench/fbx.md), so this script makes one: a subdivided cube with two shape keys,
"Bulge" (the top vertices moved up and out) and "Lean" (every vertex moved along +X by its
height, value 0.25 in the file), skinned to a two-bone armature, exported with Blender's FBX
exporter (default options, binary 7.4). That file is then read back with Blender's FBX importer
(default options, into an empty scene), and the JSON holds what the importer made of it: each
shape key's value and vertex positions in Blender's world space (Z up, metres). That is the
reference for rigkit's import (`fbx_import::blend_shapes_match_blenders_shape_keys`); the shape
keys as made (before the export) are kept beside it as "made", to show the round trip is exact.

Writes fbx_blend_shapes.fbx and fbx_blend_shapes.json beside this script.
Run:  /tmp/bpyenv/bin/python reference/blender/fbx_blend_shapes.py
"""

import json
import os

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))


def shape_keys(obj):
    """Each shape key's value and vertex positions in world space."""
    mw = obj.matrix_world
    return {
        kb.name: {"value": kb.value, "positions": [list(mw @ d.co) for d in kb.data]}
        for kb in obj.data.shape_keys.key_blocks
    }


def main():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(0.0, 0.0, 0.5))
    cube = bpy.context.active_object
    cube.name = "Box"
    cube.data.name = "Box"
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.subdivide(number_cuts=1)
    bpy.ops.object.mode_set(mode="OBJECT")
    bpy.ops.object.transform_apply(location=True, rotation=True, scale=True)

    basis = cube.shape_key_add(name="Basis")
    bulge = cube.shape_key_add(name="Bulge", from_mix=False)
    for i, v in enumerate(basis.data):
        x, y, z = v.co
        if z > 0.99:
            bulge.data[i].co = (1.2 * x, 1.2 * y, z + 0.3)
    lean = cube.shape_key_add(name="Lean", from_mix=False)
    for i, v in enumerate(basis.data):
        x, y, z = v.co
        lean.data[i].co = (x + 0.5 * z, y, z)
    lean.value = 0.25

    bpy.ops.object.armature_add(location=(0.0, 0.0, 0.0))
    arm = bpy.context.active_object
    arm.name = "Rig"
    bpy.ops.object.mode_set(mode="EDIT")
    root = arm.data.edit_bones[0]
    root.name = "Root"
    root.head, root.tail = (0.0, 0.0, 0.0), (0.0, 0.0, 0.5)
    top = arm.data.edit_bones.new("Top")
    top.head, top.tail, top.parent = (0.0, 0.0, 0.5), (0.0, 0.0, 1.0), root
    bpy.ops.object.mode_set(mode="OBJECT")
    cube.parent = arm
    mod = cube.modifiers.new("Armature", "ARMATURE")
    mod.object = arm
    groups = {n: cube.vertex_groups.new(name=n) for n in ("Root", "Top")}
    for v in cube.data.vertices:
        w = min(max(v.co.z, 0.0), 1.0)
        groups["Top"].add([v.index], w, "REPLACE")
        groups["Root"].add([v.index], 1.0 - w, "REPLACE")

    fbx = os.path.join(HERE, "fbx_blend_shapes.fbx")
    bpy.ops.export_scene.fbx(filepath=fbx)
    made = shape_keys(cube)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.fbx(filepath=fbx)
    mesh = next(o for o in bpy.context.scene.objects if o.type == "MESH" and o.data.shape_keys)
    out = {
        "blender": bpy.app.version_string,
        "mesh": mesh.name,
        "shape_keys": shape_keys(mesh),
        "made": made,
    }
    keys = out["shape_keys"]
    with open(os.path.join(HERE, "fbx_blend_shapes.json"), "w") as f:
        json.dump(out, f, separators=(",", ":"))
    print("wrote fbx_blend_shapes.fbx and .json:", ", ".join(keys))


main()
