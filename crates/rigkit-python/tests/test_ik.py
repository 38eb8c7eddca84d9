"""IK from Python: every solver reaches a reachable target on a real skeleton; checked by numpy FK."""

import numpy as np
import pytest

import rigkit
from reference import fk, trs_matrices


def end_position(skeleton, pose, joint):
    local = trs_matrices(pose.translations.astype(np.float64), pose.rotations.astype(np.float64),
                         pose.scales.astype(np.float64))
    return fk(skeleton.parents, local)[joint, :3, 3]


@pytest.mark.parametrize("solver", ["two-bone", "ccd", "fabrik", "jt", "pinv", "dls", "sdls"])
def test_solvers_reach_a_target_made_by_fk(solver, data):
    asset = rigkit.load(data / "bvh" / "cmu_131_01_start_walk_stop.bvh", bvh_scale=0.056444)
    sk = asset.skeleton
    pose = asset.clips[0].sample(2.0)
    root, end = sk.index("LeftUpLeg"), sk.index("LeftFoot")
    # A target the leg can reach: where the foot is in another frame, relative to the hip.
    other = asset.clips[0].sample(2.4)
    hip_now, hip_other = end_position(sk, pose, root), end_position(sk, other, root)
    target = end_position(sk, other, end) - hip_other + hip_now
    solved, report = rigkit.solve_ik(sk, "LeftUpLeg", "LeftFoot", target, pose=pose, solver=solver,
                                     max_iterations=200)
    reached = np.linalg.norm(end_position(sk, solved, end) - target)
    assert report["reached"] and reached <= 1.001e-3, (solver, report, reached)
    assert abs(report["error"] - reached) < 1e-4


def test_ik_bad_input(data):
    asset = rigkit.load(data / "gltf" / "CesiumMan.glb")
    sk = asset.skeleton
    with pytest.raises(ValueError, match="no joint"):
        rigkit.solve_ik(sk, "nope", 3, [0, 0, 0])
    with pytest.raises(ValueError, match="solver"):
        rigkit.solve_ik(sk, 0, 3, [0, 0, 0], solver="magic")
    with pytest.raises(ValueError, match="target"):
        rigkit.solve_ik(sk, 0, 3, [0, np.nan, 0])
    with pytest.raises(ValueError, match="target: has shape"):
        rigkit.solve_ik(sk, 0, 3, [0, 0])
