"""Writes cylinder_twist.glb: the skinning test cylinder (numpy only, glTF written by hand).

    python3 make_cylinder.py [OUT.glb]

The cylinder: radius 0.1 m, length 1 m along +Y from the origin, open ends, 100 rings (y = k/99)
x 100 segments = 10,000 vertices, with radial normals. Three joints on the axis:
  root (y = 0) -> mid (y = 0.4) -> end (y = 0.7)
Weights are smooth: a = smoothstep over y in [0.2, 0.6] (root to mid), b = smoothstep over
y in [0.5, 0.9] (mid to end); w_root = 1 - a, w_mid = a (1 - b), w_end = a b. They sum to 1 and
overlap in y in (0.5, 0.6), so some vertices have three influences (the fourth slot has weight 0).
One animation, "bend_twist", LINEAR, keys at 0 s and 1 s: mid rotates from identity to 90 degrees
about +Z (the bend), end from identity to 180 degrees about +Y, its own bone axis (the twist).
"""

import json
import struct
import sys

import numpy as np

RINGS, SEGMENTS, RADIUS, LENGTH = 100, 100, 0.1, 1.0
JOINT_Y = [0.0, 0.4, 0.7]


def smoothstep(lo, hi, x):
    t = np.clip((x - lo) / (hi - lo), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def cylinder():
    y = np.repeat(np.linspace(0.0, LENGTH, RINGS), SEGMENTS)
    phi = np.tile(np.arange(SEGMENTS) * (2.0 * np.pi / SEGMENTS), RINGS)
    normals = np.stack([np.cos(phi), np.zeros_like(phi), np.sin(phi)], axis=1)
    positions = np.stack([RADIUS * np.cos(phi), y, RADIUS * np.sin(phi)], axis=1)
    # Two triangles per quad, counter-clockwise seen from outside.
    r, s = np.meshgrid(np.arange(RINGS - 1), np.arange(SEGMENTS), indexing="ij")
    a = r * SEGMENTS + s
    b = r * SEGMENTS + (s + 1) % SEGMENTS
    c, d = a + SEGMENTS, b + SEGMENTS
    indices = np.stack([a, c, b, b, c, d], axis=-1).reshape(-1)
    a_w = smoothstep(0.2, 0.6, y)
    b_w = smoothstep(0.5, 0.9, y)
    weights = np.stack([1.0 - a_w, a_w * (1.0 - b_w), a_w * b_w, np.zeros_like(y)], axis=1)
    weights = weights.astype(np.float32)
    weights /= weights.sum(axis=1, keepdims=True, dtype=np.float32)
    # Zero-weight slots name joint 0, as the glTF validator asks.
    joints = np.where(weights > 0, np.array([0, 1, 2, 0], dtype=np.uint8), 0).astype(np.uint8)
    return positions.astype(np.float32), normals.astype(np.float32), joints, weights, indices.astype(np.uint16)


def build():
    positions, normals, joints, weights, indices = cylinder()
    inverse_binds = np.stack([np.eye(4, dtype=np.float32)] * 3)
    for j, y in enumerate(JOINT_Y):
        inverse_binds[j][1, 3] = -y
    # glTF matrices are column-major: store the transposes' rows.
    inverse_binds = np.ascontiguousarray(inverse_binds.transpose(0, 2, 1))
    times = np.array([0.0, 1.0], dtype=np.float32)
    h = np.sqrt(0.5)
    bend = np.array([[0, 0, 0, 1], [0, 0, h, h]], dtype=np.float32)  # x, y, z, w
    twist = np.array([[0, 0, 0, 1], [0, 1, 0, 0]], dtype=np.float32)

    blob = bytearray()
    views, accessors = [], []

    def add(array, component, kind, target=None, minmax=False, normalized=False):
        while len(blob) % 4:
            blob.append(0)
        view = {"buffer": 0, "byteOffset": len(blob), "byteLength": array.nbytes}
        if target:
            view["target"] = target
        views.append(view)
        blob.extend(array.tobytes())
        count = array.shape[0] if kind != "SCALAR" else array.size
        acc = {"bufferView": len(views) - 1, "componentType": component, "count": count, "type": kind}
        if normalized:
            acc["normalized"] = True
        if minmax:
            flat = array.reshape(count, -1)
            acc["min"] = [float(v) for v in flat.min(axis=0)]
            acc["max"] = [float(v) for v in flat.max(axis=0)]
        accessors.append(acc)
        return len(accessors) - 1

    FLOAT, UBYTE, USHORT = 5126, 5121, 5123
    ARRAY, ELEMENTS = 34962, 34963
    pos = add(positions, FLOAT, "VEC3", ARRAY, minmax=True)
    nor = add(normals, FLOAT, "VEC3", ARRAY)
    jnt = add(joints, UBYTE, "VEC4", ARRAY)
    wgt = add(weights, FLOAT, "VEC4", ARRAY)
    idx = add(indices, USHORT, "SCALAR", ELEMENTS)
    ibm = add(inverse_binds.reshape(3, 16), FLOAT, "MAT4")
    t = add(times, FLOAT, "SCALAR", minmax=True)
    bend_acc = add(bend, FLOAT, "VEC4")
    twist_acc = add(twist, FLOAT, "VEC4")

    gltf = {
        "asset": {"version": "2.0", "generator": "rigkit reference/blender/make_cylinder.py"},
        "scene": 0,
        "scenes": [{"nodes": [0, 3]}],
        "nodes": [
            {"name": "root", "children": [1]},
            {"name": "mid", "translation": [0.0, JOINT_Y[1], 0.0], "children": [2]},
            {"name": "end", "translation": [0.0, JOINT_Y[2] - JOINT_Y[1], 0.0]},
            {"name": "cylinder", "mesh": 0, "skin": 0},
        ],
        "meshes": [
            {
                "name": "cylinder",
                "primitives": [
                    {"attributes": {"POSITION": pos, "NORMAL": nor, "JOINTS_0": jnt, "WEIGHTS_0": wgt}, "indices": idx}
                ],
            }
        ],
        "skins": [{"name": "cylinder_skin", "joints": [0, 1, 2], "inverseBindMatrices": ibm, "skeleton": 0}],
        "animations": [
            {
                "name": "bend_twist",
                "samplers": [
                    {"input": t, "output": bend_acc, "interpolation": "LINEAR"},
                    {"input": t, "output": twist_acc, "interpolation": "LINEAR"},
                ],
                "channels": [
                    {"sampler": 0, "target": {"node": 1, "path": "rotation"}},
                    {"sampler": 1, "target": {"node": 2, "path": "rotation"}},
                ],
            }
        ],
        "buffers": [{"byteLength": len(blob)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    while len(blob) % 4:
        blob.append(0)
    gltf["buffers"][0]["byteLength"] = len(blob)
    text = json.dumps(gltf, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    return (
        struct.pack("<4sII", b"glTF", 2, total)
        + struct.pack("<I4s", len(text), b"JSON")
        + text
        + struct.pack("<I4s", len(blob), b"BIN\0")
        + bytes(blob)
    )


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "cylinder_twist.glb"
    data = build()
    with open(out, "wb") as f:
        f.write(data)
    print(f"{out}: {RINGS * SEGMENTS} vertices, {len(data)} bytes")
