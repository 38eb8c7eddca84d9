"""World positions of every joint of the shared BVH files at a few frames, read with bvhio.

An independent reference for rigkit's BVH import and forward kinematics
(crates/rigkit/tests/bvh_import.rs, crates/rigkit-cli/tests/fk_cli.rs).

    python3 -m venv V && V/bin/pip install -r requirements.txt
    V/bin/python make_reference.py [DATA_DIR]   # default: $RIGKIT_DATA or ../../../shared/data

bvhio reads one ROOT, excludes End Sites from `layout()` and keeps the file's units and axes.
Frames: 0, 1, n/3, 2n/3, n-1 (integer division). Also `synthetic.bvh` beside this script (every
frame): a root OFFSET that position channels replace, a partial position channel on a child, two
rotation channels, a joint with `CHANNELS 0`, angles through ±90° and beyond 180°.
"""
import json
from importlib.metadata import version
import os
import sys
from pathlib import Path

import bvhio

here = Path(__file__).resolve().parent
default = os.environ.get("RIGKIT_DATA", str(here / "../../../shared/data"))
data = Path(sys.argv[1] if len(sys.argv) > 1 else default) / "bvh"

out = {"tool": f"bvhio {version('bvhio')}", "files": {}}
for path in sorted(data.glob("*.bvh")) + [here / "synthetic.bvh"]:
    n = bvhio.readAsBvh(str(path), loadKeyFrames=False).FrameCount
    frames = list(range(n)) if path.parent == here else sorted({0, 1, n // 3, 2 * n // 3, n - 1})
    root = bvhio.readAsHierarchy(str(path))
    names = [j.Name for j, _, _ in root.layout()]
    positions = {}
    for f in frames:
        root.loadPose(f)
        positions[str(f)] = [[round(float(c), 5) for c in j.PositionWorld] for j, _, _ in root.layout()]
    out["files"][path.name] = {"frame_count": n, "frames": frames, "joints": names, "positions": positions}
    print(f"{path.name}: {len(names)} joints, frames {frames}")

target = here / "positions.json"
target.write_text(json.dumps(out, separators=(",", ":")) + "\n")
print(f"wrote {target} ({target.stat().st_size} bytes)")
