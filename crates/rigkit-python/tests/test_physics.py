"""rigkit.physics.track against `rigkit physics track` on the same input: the simulated local poses
(the CLI's glb clip, keyed at the recorded frames) and the report agree."""

import json
import subprocess

import numpy as np

import rigkit
from rigkit import physics

CMU = 0.056444
ARGS = dict(seconds=3.0, pushes=["350N@1.5s:front,0.2s"])


def test_track_matches_the_cli(data, rigkit_cli, tmp_path):
    bvh = data / "bvh" / "cmu_16_15_walk.bvh"
    out = physics.track(bvh, "0", bvh_scale=CMU, **ARGS)
    f, j = len(out["times"]), out["rotations"].shape[1]
    assert f == 88 and out["rotations"].shape == (f, j, 4)
    assert out["translations"].shape == (f, j, 3) and out["com"].shape == (f, 3)
    assert not out["rotations"].flags.writeable
    glb, report = tmp_path / "sim.glb", tmp_path / "sim.json"
    subprocess.run(
        [str(rigkit_cli), "physics", "track", str(bvh), "--bvh-scale", str(CMU), "--clip", "0",
         "--seconds", str(ARGS["seconds"]), "--push", ARGS["pushes"][0], "--out", str(glb),
         "--report", str(report)],
        check=True, capture_output=True)
    cli = json.loads(report.read_text())
    # The CLI's report goes through f64 JSON numbers, this one prints f32s: the same f32 values.
    for key in ("mean_error_deg", "max_error_deg", "max_speed", "steps"):
        assert np.float32(out["report"][key]) == np.float32(cli[key]), key
    assert out["report"]["fell_at"] is None and cli["fell_at"] is None
    clip = rigkit.load(glb).clips[0]
    times = out["times"] - out["times"][0]
    worst = 0.0
    for i, t in enumerate(times):
        pose = clip.sample(float(t))
        r = np.asarray(pose.rotations)
        q = out["rotations"][i]
        # The glb keeps consecutive keys in one hemisphere: q and -q are the same rotation.
        d = np.minimum(np.abs(r - q).max(1), np.abs(r + q).max(1)).max()
        worst = max(worst, d, np.abs(np.asarray(pose.translations) - out["translations"][i]).max())
    print(f"{f} frames of {j} joints: largest difference from the CLI's glb {worst:.2e}")
    assert worst <= 1e-6
