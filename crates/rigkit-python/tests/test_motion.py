"""rigkit.motion: the database as numpy arrays (the native reader against a numpy-only reader of
the documented .rkm layout), features and search against a numpy brute force, a controlled run;
the motion graph: path synthesis equal to `rigkit motion graph` on the same clips and path (its
figures and the root of the .glb it wrote), the distance to the path by numpy, strongly connected."""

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


GRAPH_CLIPS = ["cmu_16_15_walk.bvh", "cmu_16_19_walk_90deg_right_turn.bvh", "cmu_35_01_walk.bvh"]


def curve():
    """12 m: 6 m straight ahead (+z), then a quarter circle of radius 4 m to the right (+x)."""
    a = np.arange(1, 9) / 8 * np.pi / 2
    pts = [[0.0, float(z)] for z in range(7)] + [[4 - 4 * np.cos(t), 6 + 4 * np.sin(t)] for t in a]
    return np.array(pts)


def distance_to_polyline(points, q):
    """Distance of each row of q (N, 2) to the polyline, by numpy alone."""
    a, b = points[:-1], points[1:]
    d = b - a
    t = np.clip(((q[:, None, :] - a) * d).sum(2) / (d * d).sum(1), 0, 1)
    return np.linalg.norm(q[:, None, :] - (a + t[..., None] * d), axis=2).min(1)


@pytest.fixture(scope="module")
def small():
    """Three CMU walks mirrored (1,244 frames at 60 Hz) and their graph: well under a second."""
    from conftest import data_dir

    clips = [str(data_dir() / "bvh" / c) for c in GRAPH_CLIPS]
    db = motion.Database.build(clips, scale=CMU, mirror=True)
    return clips, db, motion.Graph(db)


def test_graph_synthesize_path_equals_the_cli(small, tmp_path, rigkit_cli):
    import json
    import subprocess

    import rigkit

    clips, db, g = small
    pts = curve()
    path = tmp_path / "path.json"
    path.write_text(json.dumps({"points": pts.tolist(), "speed": 1.3}))
    out = tmp_path / "graph.glb"
    cli = subprocess.run([str(rigkit_cli), "motion", "graph", "--clips", *clips, "--scale", str(CMU), "--mirror",
                          "--path", str(path), "--out", str(out)], capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    cli = json.loads(cli.stdout)

    assert db.frames == cli["frames"] and g.candidates == cli["candidate_transitions"]
    assert len(g.transitions) == cli["kept_transitions"] and int(g.kept.sum()) == cli["frames_in_largest_scc"]
    run = g.synthesize_path(path.read_text())
    for k in ["transitions", "mean_distance_to_path", "reached", "path_length", "seconds"]:
        assert run[k] == pytest.approx(cli[k], rel=1e-6, abs=1e-9), k
    # The CLI's motion file: its simulation bone is the root Python played, frame by frame.
    asset = rigkit.load(out)
    clip, sim = asset.clips[0], asset.skeleton.index("Simulation")
    n = len(run["frames"])
    cli_root = np.array([clip.sample(clip.start + k / 60.0).translations[sim][[0, 2]] for k in range(n)])
    np.testing.assert_allclose(cli_root, run["root"], atol=2e-4)
    np.testing.assert_array_equal(run["translations"][:, 0, [0, 2]], run["root"])
    # Independent of both: the distance to the path by numpy, and every step an edge of the graph.
    mean = distance_to_polyline(pts.astype(np.float32), run["root"].astype(np.float64)).mean()
    assert mean == pytest.approx(run["mean_distance_to_path"], rel=1e-4)
    assert mean <= 0.3
    frames = run["frames"]
    for a, b in zip(frames[:-1], frames[1:]):
        assert b in g.successors(int(a))
    assert run["transition_frames"] == [i + 1 for i in range(n - 1) if frames[i + 1] != frames[i] + 1]


def test_graph_is_strongly_connected_and_plays_a_random_walk(small):
    import rigkit

    _, db, g = small
    kept = np.flatnonzero(g.kept)
    succ = {int(f): g.successors(int(f)) for f in kept}
    pred = {int(f): [] for f in kept}
    for f, s in succ.items():
        for h in s:
            assert g.kept[h]
            pred[h].append(f)
    for adj in [succ, pred]:
        seen, stack = {int(kept[0])}, [int(kept[0])]
        while stack:
            for w in adj[stack.pop()]:
                if w not in seen:
                    seen.add(w)
                    stack.append(w)
        assert len(seen) == len(kept)
    walk = g.random_walk(600, seed=5)
    assert len(walk) == 600 and np.all(g.kept[walk])
    poses = g.play(walk)
    assert poses["translations"].shape == (600, len(db.joint_names), 3)
    with pytest.raises(rigkit.RigkitError, match="frame"):
        g.successors(db.frames)
    with pytest.raises(rigkit.RigkitError, match="expected a path"):
        g.synthesize_path('{"dt": 0.1, "velocity": [[0, 1.3]]}')


def test_tags_restrict_matcher_and_graph(db):
    walks = [i for i, r in enumerate(db.ranges) if "walk" in r["tags"]]
    assert len(walks) == 12  # six walking clips by their file names, and their mirrors
    m = motion.Matcher(db, tags=["walk"])
    assert m.spans == [motion.Matcher(db).spans[i] for i in walks]
    out = m.run('{"dt": 0.1, "velocity": [[0, 1.3], [1.3, 0]]}', seconds=10)
    starts = np.array([r["start"] for r in db.ranges])
    played = np.searchsorted(starts, out["played"], side="right") - 1
    assert set(played.tolist()) <= set(walks) and out["mismatches"] == 0
    with pytest.raises(Exception, match="tags: no range is tagged 'dance'"):
        motion.Matcher(db, tags=["dance"])
    g = motion.Graph(db, tags=["walk"])
    kept = np.flatnonzero(g.kept)
    assert len(kept) > 0 and set((np.searchsorted(starts, kept, side="right") - 1).tolist()) <= set(walks)
    with pytest.raises(Exception, match="tags: no range is tagged 'dance'"):
        motion.Graph(db, tags=["dance"])


def test_user_tags_at_build_time():
    from conftest import data_dir

    clips = [str(data_dir() / "bvh" / c) for c in GRAPH_CLIPS]
    db = motion.Database.build(clips, scale=CMU, tag=["cmu_35_01_walk=slow"])
    assert [r["tags"] for r in db.ranges] == [["walk"], ["walk", "turn", "right"], ["walk", "slow"]]
    assert motion.Matcher(db, tags=["slow"]).spans[0][0] == db.ranges[2]["start"]
