"""Motion matching and motion graphs: a database of clips (`Database`), Holden's features and
search (`Matcher`), a Kovar motion graph with path synthesis by A* (`Graph`).

>>> from rigkit import motion
>>> db = motion.Database.build(["walk.bvh", "run.bvh"], scale=0.056444, mirror=True)
>>> db.save("db.rkm"); db.positions.shape          # (F, J, 3), joint 0 the simulation bone
>>> m = motion.Matcher(db); frame, cost = m.search(m.features[100])
>>> out = m.run(open("stick.json").read(), seconds=60)   # root path, transitions, quality
>>> g = motion.Graph(db, threshold=0.06)                  # pruned to the largest SCC
>>> walk = g.synthesize_path(open("path.json").read())    # as `rigkit motion graph` follows it
>>> walk["root"].shape, walk["mean_distance_to_path"]

`read_rkm` reads the same file with numpy alone, by the layout documented in
crates/rigkit/src/motion/rkm.rs.
"""

import json

import numpy as np

from ._rigkit import Graph, Matcher, MotionDatabase as Database, RigkitError

__all__ = ["Database", "Graph", "Matcher", "read_rkm"]


def read_rkm(path):
    """A `.rkm` file as a dict of numpy arrays (and its JSON header), without the native module."""
    raw = open(path, "rb").read()
    if raw[:8] != b"RIGKITMD":
        raise RigkitError(f"{path}: header: not a rigkit motion database")
    version, frames, joints = np.frombuffer(raw, "<u4", 3, 8)
    rate = float(np.frombuffer(raw, "<f4", 1, 20)[0])
    json_len = int(np.frombuffer(raw, "<u4", 1, 24)[0])
    if version != 1:
        raise RigkitError(f"{path}: header: version {version}, this reader knows 1")
    header = json.loads(raw[32 : 32 + json_len].decode("utf-8"))
    o = 32 + (json_len + 15) // 16 * 16
    out = {"frame_rate": rate, "header": header}
    for name, width in [("translations", 3), ("rotations", 4), ("scales", 3), ("positions", 3), ("velocities", 3)]:
        count = int(frames) * int(joints) * width
        out[name] = np.frombuffer(raw, "<f4", count, o).reshape(int(frames), int(joints), width)
        o += count * 4
    out["contacts"] = np.frombuffer(raw, "u1", int(frames) * 2, o).reshape(int(frames), 2).astype(bool)
    return out
