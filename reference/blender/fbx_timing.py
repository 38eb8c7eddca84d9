"""Times Blender's FBX importer (bpy, default options) on one file: `python fbx_timing.py FILE N`
prints `median_seconds S` over N imports into an empty scene (the scene reset is not timed).
Called by `rigkit bench fbx --blender PYTHON`, which times rigkit in the same run."""

import sys
import time

import bpy

path, n = sys.argv[1], int(sys.argv[2])
times = []
for _ in range(n):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    t = time.perf_counter()
    bpy.ops.import_scene.fbx(filepath=path)
    times.append(time.perf_counter() - t)
times.sort()
print("median_seconds", times[len(times) // 2])
