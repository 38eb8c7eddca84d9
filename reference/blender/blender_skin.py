"""Blender's skinning of a glTF model, as a reference for rigkit's LBS and DQS.

    /tmp/bpyenv/bin/python blender_skin.py MODEL.glb OUT_PREFIX TIME [TIME ...]

Imports MODEL with Blender's glTF importer (default options), plays the animation the importer
makes active (the file's first), and at each TIME (seconds, on the file's key axis) evaluates the
Armature modifier twice: use_deform_preserve_volume False (linear blend skinning) and True (Blender's
dual quaternion skinning). Writes OUT_PREFIX_lbs.json and OUT_PREFIX_dqs.json:

    {"model": FILE, "blender": VERSION, "method": "lbs"|"dqs",
     "cases": [{"clip": NAME, "time": T,
                "meshes": [{"node": NAME, "mesh": I, "primitive": J, "positions": [[x, y, z], ...]}]}]}

Positions are in glTF world space, in glTF vertex order, rounded to 7 significant digits (float32).

Conversions, checked here rather than assumed:
- Axes: the importer turns glTF Y-up into Blender Z-up in the data, glTF (x, y, z) = Blender (x, z, -y).
- Space: the deformed vertices are in the mesh object's space; the object's world matrix takes them to
  Blender world space, then the axis swap to glTF world space.
- Vertex order: the importer keeps glTF vertex order for a single-primitive mesh whose vertices are all
  used; this script checks it by comparing the undeformed mesh with the file's POSITION accessor.
- Time: the importer puts a key at t seconds on frame t * fps. Blender interpolates rotation
  F-curves per component (not slerp, unlike glTF), so TIMEs should be key times of the file, where
  both give the key value.
Only GLB files whose skinned meshes have one primitive each and float POSITION accessors are handled.
"""

import json
import math
import struct
import sys
from pathlib import Path

import bpy
import numpy as np


def read_glb(path):
    data = Path(path).read_bytes()
    magic, _, _ = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF":
        sys.exit(f"{path}: not a GLB file")
    json_len, _ = struct.unpack_from("<I4s", data, 12)
    gltf = json.loads(data[20 : 20 + json_len])
    bin_len, _ = struct.unpack_from("<I4s", data, 20 + json_len)
    start = 28 + json_len
    return gltf, data[start : start + bin_len]


def positions_of(gltf, blob, accessor_index):
    acc = gltf["accessors"][accessor_index]
    view = gltf["bufferViews"][acc["bufferView"]]
    if acc["componentType"] != 5126 or acc["type"] != "VEC3" or "sparse" in acc:
        sys.exit(f"accessor {accessor_index}: only dense float VEC3 positions are handled")
    offset = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    stride = view.get("byteStride", 12)
    raw = np.frombuffer(blob, dtype=np.uint8, count=stride * (acc["count"] - 1) + 12, offset=offset)
    rows = np.lib.stride_tricks.as_strided(raw, shape=(acc["count"], 12), strides=(stride, 1))
    return np.ascontiguousarray(rows).view("<f4").reshape(-1, 3).astype(np.float64)


def skinned_nodes(gltf):
    """(node index, node) of skinned mesh nodes in depth-first pre-order of the default scene."""
    out = []

    def visit(i):
        node = gltf["nodes"][i]
        if "mesh" in node and "skin" in node:
            out.append((i, node))
        for c in node.get("children", []):
            visit(c)

    for root in gltf["scenes"][gltf.get("scene", 0)]["nodes"]:
        visit(root)
    return out


def to_gltf_axes(v):
    return np.stack([v[:, 0], v[:, 2], -v[:, 1]], axis=1)


def vertices(obj, depsgraph):
    mesh = obj.evaluated_get(depsgraph).data if depsgraph else obj.data
    co = np.zeros(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    # Times are float32 on the glTF key axis.
    model, prefix, times = sys.argv[1], sys.argv[2], [float(np.float32(t)) for t in sys.argv[3:]]
    gltf, blob = read_glb(model)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=str(Path(model).resolve()))
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base

    targets = []
    for index, node in skinned_nodes(gltf):
        mesh = gltf["meshes"][node["mesh"]]
        if len(mesh["primitives"]) != 1:
            sys.exit(f"{model}: mesh {node['mesh']} has several primitives (not handled)")
        name = node.get("name", mesh.get("name"))
        obj = bpy.data.objects.get(name)
        if obj is None or obj.type != "MESH":
            sys.exit(f"{model}: no Blender mesh object named '{name}' for node {index}")
        modifier = next((m for m in obj.modifiers if m.type == "ARMATURE"), None)
        if modifier is None:
            sys.exit(f"{model}: object '{name}' has no Armature modifier")
        rest = positions_of(gltf, blob, mesh["primitives"][0]["attributes"]["POSITION"])
        blender_rest = to_gltf_axes(vertices(obj, None))
        scale = np.abs(rest).max()
        if rest.shape != blender_rest.shape or np.abs(rest - blender_rest).max() > 1e-6 * scale:
            sys.exit(f"{model}: Blender's mesh '{name}' does not keep the glTF vertices in order")
        targets.append((obj, modifier, {"node": node.get("name", f"node{index}"), "mesh": node["mesh"], "primitive": 0}))

    clip = (gltf.get("animations") or [{}])[0].get("name")
    results = {"lbs": [], "dqs": []}
    for time in times:
        frame = time * fps
        whole = math.floor(frame)
        scene.frame_set(whole, subframe=frame - whole)
        for method, preserve_volume in (("lbs", False), ("dqs", True)):
            for _, modifier, _ in targets:
                modifier.use_deform_preserve_volume = preserve_volume
            depsgraph = bpy.context.evaluated_depsgraph_get()
            depsgraph.update()
            meshes = []
            for obj, _, ids in targets:
                world = np.array(obj.matrix_world)
                co = vertices(obj, depsgraph) @ world[:3, :3].T + world[:3, 3]
                positions = [[float(f"{c:.7g}") for c in p] for p in to_gltf_axes(co).astype(np.float32).tolist()]
                meshes.append({**ids, "positions": positions})
            results[method].append({"clip": clip, "time": time, "meshes": meshes})

    for method, cases in results.items():
        out = Path(f"{prefix}_{method}.json")
        doc = {"model": Path(model).name, "blender": bpy.app.version_string, "method": method, "cases": cases}
        out.write_text(json.dumps(doc, separators=(",", ":")) + "\n")
        print(f"{out}: {len(cases)} times, {sum(len(m['positions']) for c in cases for m in c['meshes'])} vertices")


if __name__ == "__main__":
    main()
