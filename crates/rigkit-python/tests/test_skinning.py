"""Low-level skinning against numpy references and libigl."""

import numpy as np
import pytest

import rigkit
from reference import dqs, lbs, random_rigid_palette, rigid
from rigkit.bench import twisted_cylinder

WIDTHS = [1, 3, 4, 5, 8, 12]


def random_case(rng, vertices=500, joints=20, width=4):
    palette = random_rigid_palette(rng, joints)
    idx = rng.integers(0, joints, size=(vertices, width))
    w = rng.random((vertices, width)).astype(np.float32) + 0.01
    pos = rng.normal(size=(vertices, 3)).astype(np.float32)
    nrm = rng.normal(size=(vertices, 3)).astype(np.float32)
    return palette, idx, w, pos, nrm


@pytest.mark.parametrize("width", WIDTHS)
def test_lbs_equals_numpy(width):
    palette, idx, w, pos, nrm = random_case(np.random.default_rng(width), width=width)
    p, n = rigkit.skin.lbs(palette, idx, w, pos, nrm)
    assert p.dtype == np.float32 and p.shape == pos.shape
    np.testing.assert_allclose(p, lbs(palette, idx, w, pos), atol=2e-5)
    assert n.shape == nrm.shape and np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-5)


@pytest.mark.parametrize("width", WIDTHS)
def test_dqs_equals_numpy(width):
    palette, idx, w, pos, _ = random_case(np.random.default_rng(100 + width), vertices=200, width=width)
    p, n = rigkit.skin.dqs(palette, idx, w, pos)
    assert n is None
    np.testing.assert_allclose(p, dqs(palette, idx, w, pos), atol=5e-5)


@pytest.mark.parametrize("width", WIDTHS)
def test_rigid_equals_numpy(width):
    palette, idx, w, pos, _ = random_case(np.random.default_rng(200 + width), width=width)
    p, _ = rigkit.skin.rigid(palette, idx, w, pos)
    np.testing.assert_allclose(p, rigid(palette, idx, w, pos), atol=2e-5)


def test_float64_and_fortran_order_give_the_same_result():
    palette, idx, w, pos, nrm = random_case(np.random.default_rng(7))
    a, _ = rigkit.skin.lbs(palette, idx, w, pos)
    b, _ = rigkit.skin.lbs(palette.astype(np.float64), np.asfortranarray(idx.astype(np.int32)),
                           np.asfortranarray(w.astype(np.float64)), np.asfortranarray(pos))
    np.testing.assert_array_equal(a, b)


def test_bad_input_raises_clear_errors():
    palette, idx, w, pos, nrm = random_case(np.random.default_rng(8))
    with pytest.raises(ValueError, match="positions.*expected"):
        rigkit.skin.lbs(palette, idx, w, pos[:, :2])
    with pytest.raises(ValueError, match="weights.*expected"):
        rigkit.skin.lbs(palette, idx, w[:10], pos)
    bad = idx.copy()
    bad[3, 1] = 99
    with pytest.raises(ValueError, match=r"joints\[3, 1\] = 99"):
        rigkit.skin.lbs(palette, bad, w, pos)
    with pytest.raises(ValueError, match="joints"):
        rigkit.skin.lbs(palette, idx.astype(np.float32), w, pos)
    nan = pos.copy()
    nan[5, 2] = np.nan
    with pytest.raises(ValueError, match="positions: element 17 is not finite"):
        rigkit.skin.dqs(palette, idx, w, nan)
    zero = w.copy()
    zero[4] = 0
    with pytest.raises(ValueError, match="vertex 4.*sum to zero"):
        rigkit.skin.lbs(palette, idx, zero, pos)
    with pytest.raises(ValueError, match="palette"):
        rigkit.skin.lbs(palette[:, :3], idx, w, pos)
    with pytest.raises(ValueError, match="method"):
        rigkit._rigkit.skin("blend", palette, idx, w, pos)
    with pytest.raises(ValueError, match="palette: expected a float array"):
        rigkit.skin.lbs("not an array", idx, w, pos)


def test_cylinder_against_libigl():
    """The 10,050-vertex, 3-bone cylinder bent 90° and twisted ~180°: same positions as libigl."""
    igl = pytest.importorskip("igl")
    pos, idx, w, palette = twisted_cylinder()
    assert len(pos) == 10050
    # libigl's LBS: M = lbs_matrix(V, W); U = M @ T with T the stacked transposed 3x4 transforms.
    T = np.concatenate([palette[j, :3, :].T for j in range(3)], 0).astype(np.float64)
    M = igl.lbs_matrix(pos.astype(np.float64), w.astype(np.float64))
    ref_lbs = M @ T
    ours, _ = rigkit.skin.lbs(palette, idx, w, pos)
    scale = np.abs(ref_lbs).max()
    assert np.abs(ours - ref_lbs).max() <= 1e-5 * scale
    # libigl's DQS takes rotations as (B,4) x, y, z, w quaternions (Eigen's coefficient order) and translations.
    from reference import matrix_to_quat

    q = matrix_to_quat(palette[:, :3, :3].astype(np.float64))
    for j in range(1, 3):  # igl.dqs does no hemisphere fix: give it quaternions in one hemisphere.
        if np.dot(q[j], q[j - 1]) < 0:
            q[j] = -q[j]
    vQ = np.ascontiguousarray(q)
    vT = palette[:, :3, 3].astype(np.float64)
    ref_dqs = igl.dqs(pos.astype(np.float64), w.astype(np.float64), vQ, vT)
    ours_dqs, _ = rigkit.skin.dqs(palette, idx, w, pos)
    assert np.abs(ours_dqs - ref_dqs).max() <= 1e-5 * np.abs(ref_dqs).max()


def test_bound_influences_equal_the_one_shot_functions():
    palette, idx, w, pos, nrm = random_case(np.random.default_rng(9), width=8)
    bound = rigkit.skin.Influences(idx.astype(np.uint16), w)
    assert (bound.width, bound.vertex_count) == (8, len(pos))
    for method, fn in [("lbs", rigkit.skin.lbs), ("dqs", rigkit.skin.dqs), ("rigid", rigkit.skin.rigid)]:
        a = bound.skin(palette, pos, nrm, method=method)
        b = fn(palette, idx, w, pos, nrm)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
    with pytest.raises(ValueError):
        bound.skin(palette[:3], pos)
    with pytest.raises(ValueError, match="positions"):
        bound.skin(palette, pos[:7])


# Outputs are allocated uninitialised and filled by the kernel: every size a block can end on, no
# vertex at all, sizes on both sides of the one-thread threshold (16,384), Fortran-
# ordered inputs, with and without normals, one thread and two; palettes small enough for DQS's
# register table (<= 8 joints) and larger ones.
@pytest.mark.parametrize("vertices, joints", [(v, j) for v in [0, 1, 3, 7, 9, 17, 2047, 2049] for j in [3, 8, 9]]
                         + [(4099, 9), (8199, 3), (16391, 8)])
def test_every_output_element_is_written(vertices, joints):
    rng = np.random.default_rng(vertices * 31 + joints)
    palette, idx, w, pos, nrm = random_case(rng, vertices=vertices, joints=joints, width=3)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    for method, ref, tol in [("lbs", lbs, 2e-5), ("dqs", dqs, 5e-5), ("rigid", rigid, 2e-5)]:
        expected = ref(palette, idx, w, pos)
        results = []
        for threads in [1, 2, None]:
            for args in [(pos, nrm), (np.asfortranarray(pos), np.asfortranarray(nrm))]:
                p, n = rigkit._rigkit.skin(method, palette, np.asfortranarray(idx), w, *args, threads)
                assert p.shape == (vertices, 3) and n.shape == (vertices, 3)
                np.testing.assert_allclose(p, expected, atol=tol)
                assert np.all(np.isfinite(n)) and np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-5)
                results.append((p, n))
            p, none = rigkit.skin.Influences(idx, w).skin(palette, pos, method=method, threads=threads)
            assert none is None
            np.testing.assert_array_equal(p, results[-1][0])
        for p, n in results[1:]:  # bit-identical whatever the thread count and memory order
            np.testing.assert_array_equal(p, results[0][0])
            np.testing.assert_array_equal(n, results[0][1])


def test_unbound_influences_are_checked_on_every_call():
    palette, idx, w, pos, _ = random_case(np.random.default_rng(10), joints=20, width=3)
    for dtype in [np.int64, np.int32, np.int16, np.uint16, np.uint32, np.uint64, np.uint8]:
        bad = idx.astype(dtype)
        bad[7, 2] = 20
        with pytest.raises(ValueError, match=r"joints\[7, 2\] = 20 is out of range for a palette of 20"):
            rigkit.skin.lbs(palette, bad, w, pos)
        with pytest.raises(ValueError, match=r"joints\[7, 2\] = 20"):
            rigkit.skin.lbs(palette, np.asfortranarray(bad), w, pos)
    negative = idx.copy()
    negative[2, 0] = -1
    with pytest.raises(ValueError, match=r"joints\[2, 0\] = -1"):
        rigkit.skin.dqs(palette, negative, w, pos)
    huge = idx.astype(np.uint64)
    huge[1, 1] = 2**63 + 5
    with pytest.raises(ValueError, match=r"joints\[1, 1\] = 9223372036854775813"):
        rigkit.skin.lbs(palette, huge, w, pos)
    for value, message in [(np.nan, "weights: element 14 is not finite"), (np.inf, "weights: element 14 is not finite"),
                           (-0.5, "vertex 4: weight -0.5 is not a finite non-negative number")]:
        bad = w.copy()
        bad[4, 2] = value
        with pytest.raises(ValueError, match=message):
            rigkit.skin.lbs(palette, idx, bad, pos)
        with pytest.raises(ValueError, match=message):
            rigkit.skin.Influences(idx, bad)
    # A zero weight may name any joint (files pad with junk): it is not an error, and is not read.
    padded = idx.copy()
    padded[0, 1] = 19
    zeroed = w.copy()
    zeroed[0, 1] = 0
    np.testing.assert_allclose(rigkit.skin.lbs(palette, padded, zeroed, pos)[0], lbs(palette, padded, zeroed, pos), atol=2e-5)
    with pytest.raises(ValueError, match="threads: must be at least 1"):
        rigkit.skin.lbs(palette, idx, w, pos, threads=0)
