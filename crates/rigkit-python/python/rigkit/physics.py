"""Physics-based characters (rigkit.physics): a ragdoll fitted to a model tracks one of its clips
with stable-PD servos, balance help and pushes, as ``rigkit physics track`` does.

>>> out = rigkit.physics.track("cmu_16_15_walk.bvh", "0", bvh_scale=0.056444, seconds=4,
...                            pushes=["350N@2s:front,0.2s"])
>>> out["rotations"].shape            # (F, J, 4) float32 local rotations (x y z w), 30 per second
>>> out["report"]["mean_error_deg"]   # the run's report, as the CLI's --report writes it
"""

import json

from . import _rigkit

__all__ = ["track"]


def track(path, clip, bvh_scale=1.0, pushes=(), seconds=10.0, help=True, pd=False,
          limp_threshold=None, density=1000.0):
    """Tracks `clip` (name or index) of the model at `path` (or ``"procedural"``) for `seconds`.

    Returns a dict of read-only float32 arrays: ``times`` (F,), ``translations`` (F, J, 3),
    ``rotations`` (F, J, 4), ``scales`` (F, J, 3) (the simulated local poses), ``com`` (F, 3),
    and ``report`` (a dict: mean joint error, fall, limp, rest and recovery times, ...).
    """
    out = dict(_rigkit.physics_track(str(path), str(clip), bvh_scale=bvh_scale,
                                     pushes=[str(p) for p in pushes], seconds=seconds, help=help,
                                     pd=pd, limp_threshold=limp_threshold, density=density))
    out["report"] = json.loads(out["report"])
    return out
