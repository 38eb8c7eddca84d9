"""Reference skinned positions for rigkit's Collada importer, from an independent reader.

pycollada reads the file (scene nodes and their composed local matrices, the skin controller's
bind shape matrix, inverse binds, joint names and weights, the geometry's positions, and the
animation sources); numpy does the rest: joint world matrices by walking the node tree with the
animated matrices substituted at key times, and linear blend skinning of every Collada position:

    v' = sum_j w_j * World_j * InvBind_j * BindShape * v       (weights normalised to 1)

Results are converted to Y-up metres (Z_UP: (x, y, z) -> (x, z, -y); times `<unit meter>`).
Only key times are used: between keys Collada interpolates matrices element-wise while rigkit
(like glTF) interpolates decomposed TRS, and the two legitimately differ there.

Usage: python make_reference.py DATA_DIR OUT_DIR     (writes one JSON per file)
"""

import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import collada
import numpy as np

NS = "{http://www.collada.org/2005/11/COLLADASchema}"

# (file, key indices to pose at, keep every n-th Collada position). A fractional index k + u is a
# time between keys, where matrices are interpolated element-wise, Collada's own LINEAR rule
# (written out for information: rigkit interpolates TRS there, see the test).
FILES = [
    ("collada/gz_walk_human.dae", [0, 50, 100, 75.5], 10),
    ("collada/gz_box_with_double_skeleton.dae", [0, 1], 1),
]


def up_axis_matrix(up):
    if up == "Z_UP":
        return np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], float)
    if up == "X_UP":
        return np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]], float)
    return np.eye(3)


def walk(nodes, parent_world, visit):
    for n in nodes:
        if not isinstance(n, collada.scene.Node):
            continue
        world = visit(n, parent_world)
        walk(n.children, world, visit)


def matrix_channels(dae):
    """{node id: (times, 4x4 matrices)} for channels that animate a node's whole <matrix>."""
    out = {}
    for anim in dae.animations:
        stack = [anim]
        while stack:
            a = stack.pop()
            stack.extend(a.children)
            for ch in a.xmlnode.findall(NS + "channel"):
                node_id, _, sid = ch.get("target").partition("/")
                sampler = a.xmlnode.find(f"{NS}sampler[@id='{ch.get('source')[1:]}']")
                inputs = {i.get("semantic"): i.get("source")[1:] for i in sampler.findall(NS + "input")}
                times = np.asarray(a.sourceById[inputs["INPUT"]].data, float).ravel()
                values = np.asarray(a.sourceById[inputs["OUTPUT"]].data, float)
                if values.size != 16 * times.size:
                    continue  # per-component channels (e.g. location.X): not used by these files' nodes
                out[node_id] = (sid, times, values.reshape(-1, 4, 4))
    return out


def reference(path, key_indices, every):
    dae = collada.Collada(str(path))
    conv = up_axis_matrix(dae.assetInfo.upaxis) * 1.0
    scale = float(dae.assetInfo.unitmeter or 1.0)
    K = np.eye(4)
    K[:3, :3] = conv * scale
    Kinv = np.linalg.inv(K)
    channels = matrix_channels(dae)
    times_all = next(iter(channels.values()))[1]

    def at(seq, k):
        i, u = int(k), k - int(k)
        return seq[i] if u == 0 else (1 - u) * seq[i] + u * seq[i + 1]

    times = [float(at(times_all, k)) for k in key_indices]

    # The skinned instance: the single instance_controller of these files, and its skeleton roots.
    ctrl_nodes = []
    walk(dae.scene.nodes, None, lambda n, w: ctrl_nodes.extend(
        c for c in n.children if isinstance(c, collada.scene.ControllerNode)) or None)
    (cnode,) = ctrl_nodes
    skin = cnode.controller
    roots = [s.text.strip()[1:] for s in cnode.xmlnode.findall(NS + "skeleton")]

    poses = []
    for k in key_indices:
        world_by_sid = {}
        world_by_id = {}

        def visit(n, parent_world, k=k):
            local = np.asarray(n.matrix, float)
            ch = channels.get(n.id)
            if ch is not None:
                # The channel's target element is the node's only transform (a <matrix>) here.
                assert len(n.transforms) == 1 and n.xmlnode.find(NS + "matrix").get("sid") == ch[0]
                local = at(ch[2], k)
            world = local if parent_world is None else parent_world @ local
            world_by_id[n.id] = world
            return world

        walk(dae.scene.nodes, None, visit)
        # Joints are named by sid under the skeleton roots.
        def collect(nodes, under):
            for n in nodes:
                if not isinstance(n, collada.scene.Node):
                    continue
                inside = under or n.id in roots
                sid = n.xmlnode.get("sid")
                if inside and sid is not None and sid not in world_by_sid:
                    world_by_sid[sid] = world_by_id[n.id]
                collect(n.children, inside)

        collect(dae.scene.nodes, False)
        poses.append(world_by_sid)

    names = [str(n[0]) if np.ndim(n) else str(n) for n in skin.weight_joints.data]
    bind_names = [str(n) for n in skin.joint_matrices.keys()]
    assert names == bind_names, "these files use the same joint source for weights and binds"
    inv_binds = [np.asarray(skin.joint_matrices[n], float) for n in bind_names]
    bsm = np.asarray(skin.bind_shape_matrix, float)
    positions = np.asarray(skin.geometry.primitives[0].vertex, float)
    weights = np.asarray(skin.weights.data, float).ravel()
    keep = list(range(0, len(positions), every))

    out_positions = {}
    for p in keep:
        pairs = np.asarray(skin.index[p]).reshape(-1, 2)
        ws = weights[pairs[:, 1]]
        ws = ws / ws.sum()
        v = bsm @ np.append(positions[p], 1.0)
        per_time = []
        for pose in poses:
            acc = np.zeros(4)
            for (j, _), w in zip(pairs, ws):
                acc += w * (pose[names[j]] @ inv_binds[j] @ v)
            per_time.append((K @ acc)[:3].tolist())
        out_positions[str(p)] = per_time

    joint_world = [[(K @ pose[n] @ Kinv).ravel().tolist() for pose in poses] for n in names]
    rest = (K[:3, :3] @ (bsm[:3, :3] @ positions.T + bsm[:3, 3:4])).T
    diagonal = float(np.linalg.norm(rest.max(0) - rest.min(0)))
    return {
        "source": str(path.name),
        "reader": f"pycollada {collada.__version__ if hasattr(collada, '__version__') else ''}".strip(),
        "times": times,
        "key_time": [float(k) == int(k) for k in key_indices],
        "bind_pose_bbox_diagonal": diagonal,
        "skin_joints": names,
        "joint_world_row_major": joint_world,
        "positions_by_collada_index": out_positions,
    }


def main():
    data, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    for rel, keys, every in FILES:
        ref = reference(data / rel, keys, every)
        dest = out / (Path(rel).stem + ".json")
        dest.write_text(json.dumps(ref, indent=None, separators=(",", ":")))
        print(f"{dest}: {len(ref['positions_by_collada_index'])} positions at {ref['times']}, "
              f"diagonal {ref['bind_pose_bbox_diagonal']:.4f} m")


if __name__ == "__main__":
    main()
