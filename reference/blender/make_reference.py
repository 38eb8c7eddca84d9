"""World positions of the shared BVH files' joints read with Blender's own BVH importer (bpy).

A second reader, independent of bvhio (reference/bvhio), for rigkit's BVH import + FK test
(crates/rigkit/tests/bvh_import.rs). Same frames and JSON layout as reference/bvhio/positions.json.

    python3.11 -m venv V && V/bin/pip install -r requirements.txt    # bpy is ~374 MB
    V/bin/python make_reference.py [DATA_DIR]   # default: $RIGKIT_DATA or ../../../shared/data

The importer is asked for no axis conversion (forward Y, up Z are Blender's own axes), scale 1,
native rotation order, and frame f of the file on scene frame f + 1. Joint positions are the pose
bones' heads in world space; End Sites are not bones in Blender and are left out.
"""
import json
import os
import sys
from pathlib import Path

import bpy

here = Path(__file__).resolve().parent
default = os.environ.get("RIGKIT_DATA", str(here / "../../../shared/data"))
data = Path(sys.argv[1] if len(sys.argv) > 1 else default) / "bvh"


def frame_count(path):
    for line in path.read_text().splitlines():
        if line.strip().startswith("Frames:"):
            return int(line.split()[1])
    raise ValueError(f"{path}: no Frames: line")


out = {"tool": f"Blender {bpy.app.version_string} import_anim.bvh", "files": {}}
# Not ../bvhio/synthetic.bvh: Blender 5.0's importer fails on its two-rotation-channel joint
# (KeyError in BVH_Node._eul_order_lookup).
for path in sorted(data.glob("*.bvh")):
    n = frame_count(path)
    frames = sorted({0, 1, n // 3, 2 * n // 3, n - 1})
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_anim.bvh(
        filepath=str(path.resolve()),
        target="ARMATURE",
        global_scale=1.0,
        frame_start=1,
        use_fps_scale=False,
        rotate_mode="NATIVE",
        axis_forward="Y",
        axis_up="Z",
    )
    arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    names = [b.name for b in arm.pose.bones]
    positions = {}
    for f in frames:
        bpy.context.scene.frame_set(f + 1)
        positions[str(f)] = [[round(c, 5) for c in arm.matrix_world @ b.head] for b in arm.pose.bones]
    out["files"][path.name] = {"frame_count": n, "frames": frames, "joints": names, "positions": positions}
    print(f"{path.name}: {len(names)} bones, frames {frames}")

target = here / "positions.json"
target.write_text(json.dumps(out, separators=(",", ":")) + "\n")
print(f"wrote {target} ({target.stat().st_size} bytes)")
