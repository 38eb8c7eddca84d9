"""rigkit.motion: the database as numpy arrays (the native reader against a numpy-only reader of
the documented .rkm layout), features and search against a numpy brute force, a controlled run."""

import numpy as np
import pytest

from rigkit import motion

CMU = 0.056444


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    from conftest import data_dir

    clips = sorted((data_dir() / "bvh").glob("*.bvh"))
    return motion.Database.build([str(p) for p in clips], scale=CMU, mirror=True)


def test_database_arrays_and_file(db, tmp_path):
    f, j = db.frames, len(db.joint_names)
    assert db.joint_names[0] == "Simulation" and db.parents[0] == -1
    assert db.positions.shape == (f, j, 3) and db.rotations.shape == (f, j, 4)
    assert db.contacts.shape == (f, 2) and db.contacts.dtype == bool
    assert len(db.ranges) == 20 and db.ranges[1]["mirrored"]
    # The simulation bone is on the ground.
    assert np.all(db.positions[:, 0, 1] == 0.0)
    path = tmp_path / "cmu.rkm"
    db.save(str(path))
    raw = motion.read_rkm(str(path))
    assert raw["frame_rate"] == 60.0
    np.testing.assert_array_equal(raw["positions"], db.positions)
    np.testing.assert_array_equal(raw["rotations"], db.rotations)
    np.testing.assert_array_equal(raw["contacts"], db.contacts)
    back = motion.Database.load(str(path))
    np.testing.assert_array_equal(back.velocities, db.velocities)


def test_search_equals_numpy_brute_force(db):
    m = motion.Matcher(db)
    feats = m.features
    assert feats.shape == (db.frames, 27)
    cand = np.concatenate([np.arange(s, e) for s, e in m.spans])
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = (feats[rng.integers(len(feats))] + 0.2 * rng.standard_normal(27)).astype(np.float32)
        frame, cost = m.search(q)
        assert (frame, cost) == m.search(q, brute_force=True)
        d = ((feats[cand] - q) ** 2).sum(1)
        assert d[np.argmin(d)] == pytest.approx(cost, rel=1e-5)
        assert cand[np.argmin(d)] == frame or d[cand == frame][0] == pytest.approx(d.min(), rel=1e-5)


def test_controlled_run_and_named_errors(db):
    m = motion.Matcher(db)
    out = m.run('{"dt": 0.1, "velocity": [[0, 1.3], [1.3, 0]]}', seconds=10)
    assert out["root"].shape == (600, 2) and out["mismatches"] == 0
    assert out["min_transition_interval"] >= 0.1 - 1e-4
    with pytest.raises(Exception, match="NaN"):
        m.run('{"dt": 0.1, "velocity": [[NaN, 1.3]]}')
    with pytest.raises(Exception, match="empty database"):
        motion.Database.build([])
