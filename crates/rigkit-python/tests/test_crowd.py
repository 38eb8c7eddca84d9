"""Crowds from Python: agents move toward their goals and never overlap; bad arguments raise."""

import numpy as np
import pytest

import rigkit


def test_circle_agents_approach_their_goals_without_overlap():
    crowd = rigkit.Crowd("circle", 50, seed=1)
    start = crowd.positions.copy()
    goals, radii = crowd.goals, crowd.radii
    assert start.shape == (50, 2) and len(crowd) == 50
    crowd.step(40)
    assert crowd.steps == 40 and crowd.time > 0
    now = crowd.positions
    assert np.all(np.linalg.norm(now - goals, axis=1) < np.linalg.norm(start - goals, axis=1))
    d = np.linalg.norm(now[:, None] - now[None], axis=2) + np.eye(50) * 1e9
    assert np.all(d >= 0.95 * (radii[:, None] + radii[None]))


def test_same_seed_same_result_and_errors():
    a, b = rigkit.Crowd("corridor", 40, seed=3), rigkit.Crowd("corridor", 40, seed=3, threads=2)
    a.step(20)
    b.step(20)
    np.testing.assert_array_equal(a.positions, b.positions)
    with pytest.raises(ValueError):
        rigkit.Crowd("nowhere", 10)
    with pytest.raises(ValueError):
        rigkit.Crowd("circle", 10, model="telepathy")
