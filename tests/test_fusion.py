"""Map fusion (SPEC 6.2) from Python: soundness, the LP optimum against scipy's linprog, one map,
inconsistency, input formats and hostile inputs."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import smest
from smest.fusion import map_bounds, quadratic_range_interval

scipy_optimize = pytest.importorskip("scipy.optimize")


def random_maps(rng: np.random.Generator, n: int, k: int, p_missing: float = 0.0):
    """k maps of n features, each containing the truth x translated; the truth often on an edge."""
    x = rng.uniform(0, 20, size=(n, 2))
    maps = np.empty((k, n, 2, 2))
    for i in range(k):
        t = rng.uniform(-50, 50, size=2)
        w = rng.choice([0.0, 0.5, 2.0, 5.0], size=(n, 2)) * rng.uniform(0, 1, size=(n, 2))
        f = rng.choice([0.0, 1.0, 0.3, 0.7], size=(n, 2))
        v = x + t
        maps[i, :, :, 0] = v - f * w
        maps[i, :, :, 1] = v + (1 - f) * w
        miss = rng.random(n) < p_missing
        maps[i, miss] = np.nan
    return x, maps


def closed_lower_bounds(maps: np.ndarray, axis: int) -> np.ndarray:
    """L[j, m] <= x_j - x_m: the pair bounds (5.5) of every map, closed under chaining
    (Floyd-Warshall on the upper bounds U = -L^T), every feature seen."""
    lo, hi = maps[:, :, axis, 0], maps[:, :, axis, 1]
    u = np.min(hi[:, :, None] - lo[:, None, :], axis=0)  # u[j, m] >= x_j - x_m
    np.fill_diagonal(u, 0.0)
    for mid in range(u.shape[0]):
        u = np.minimum(u, u[:, mid : mid + 1] + u[mid : mid + 1, :])
    return -u.T


def lp_optimum(maps: np.ndarray, axis: int, closed: bool = True) -> float:
    """The SPEC 6.2 LP (5.6)-(5.7) on one axis, solved by scipy (HiGHS), every feature seen;
    with ``closed``, on the chained pair bounds the library uses."""
    k, n = maps.shape[:2]
    lo, hi = maps[:, :, axis, 0], maps[:, :, axis, 1]
    lower = closed_lower_bounds(maps, axis) if closed else None
    rows, rhs = [], []
    for j in range(n):
        for m in range(n):
            if j == m:
                continue
            # m_j - M_m <= L_jm
            big_l = lower[j, m] if lower is not None else np.max(lo[:, j] - hi[:, m])
            r = np.zeros(2 * n)
            r[j], r[n + m] = 1.0, -1.0
            rows.append(r)
            rhs.append(big_l)
        r = np.zeros(2 * n)
        r[j], r[n + j] = 1.0, -1.0
        rows.append(r)
        rhs.append(0.0)
    a_eq = np.zeros((1, 2 * n))
    a_eq[0, 0] = 1.0
    c = np.concatenate([-np.ones(n), np.ones(n)])
    res = scipy_optimize.linprog(
        c, A_ub=np.array(rows), b_ub=np.array(rhs), A_eq=a_eq, b_eq=[0.0], bounds=(None, None)
    )
    assert res.status == 0, res.message
    return float(res.fun)


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 7), k=st.integers(1, 5))
def test_lp_optimum_matches_scipy(seed, n, k):
    rng = np.random.default_rng(seed)
    x, maps = random_maps(rng, n, k)
    r = smest.fuse_maps(maps)
    exact = smest.fuse_maps(maps, method="assignment")
    assert r.contains(x) and exact.contains(x)
    for axis in range(2):
        width = float(np.sum(r.upper[:, axis] - r.lower[:, axis]))
        ref = lp_optimum(maps, axis)
        assert float(np.sum(exact.upper[:, axis] - exact.lower[:, axis])) == pytest.approx(
            ref, rel=1e-9, abs=1e-9
        )
        assert width == pytest.approx(ref, rel=1e-6, abs=1e-6)
        # Chaining only relaxes the LP: never worse than the literal (5.5)-(5.7).
        assert width <= lp_optimum(maps, axis, closed=False) + 1e-6
        if k == 1:
            assert width == pytest.approx(lp_optimum(maps, axis, closed=False), abs=1e-6)


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 10), k=st.integers(1, 6))
def test_fused_map_contains_the_truth(seed, n, k):
    rng = np.random.default_rng(seed)
    x, maps = random_maps(rng, n, k, p_missing=0.25)
    r = smest.fuse_maps(maps)
    assert r.contains(x)
    assert smest.contains_up_to_translation(r.bounds, x)
    t = r.translation_to(x)
    assert t is not None
    known = r.known
    lo, hi = r.lower[known], r.upper[known]
    y = x[known] + t
    tol = 1e-9 * (1 + np.abs(y))
    assert np.all(lo - tol <= y) and np.all(y <= hi + tol)


def test_one_map_gives_its_relative_constraints():
    rng = np.random.default_rng(3)
    _, maps = random_maps(rng, 6, 1)
    r = smest.fuse_maps(maps)
    m = maps[0]
    for axis in range(2):
        assert np.sum(r.upper[:, axis] - r.lower[:, axis]) == pytest.approx(
            np.sum(m[:, axis, 1] - m[:, axis, 0]), rel=1e-7
        )
        for j in range(6):
            for k in range(6):
                if j != k:
                    assert (
                        r.lower[j, axis] - r.upper[k, axis] <= m[j, axis, 0] - m[k, axis, 1] + 1e-9
                    )
    assert r.input_uncertainty.shape == (1,)


def test_statistics():
    a = np.array([[[0, 0], [0, 0]], [[5, 6], [0, 1]]], float)
    b = np.array([[[0, 0], [0, 0]], [[5.5, 6.5], [0, 2]]], float)
    r = smest.fuse_maps([a, b])
    assert r.input_uncertainty.tolist() == pytest.approx([1.0, 2.0])
    assert r.average_input_uncertainty == pytest.approx(1.5)
    assert r.best_input_uncertainty == pytest.approx(1.0)
    assert r.fused_uncertainty == pytest.approx(float(np.sum(r.areas)))
    assert r.reduction_vs_average_pct == pytest.approx(
        100 * (1.5 - r.fused_uncertainty) / 1.5, rel=1e-9
    )
    assert r.reduction_vs_best_pct == pytest.approx(100 * (1 - r.fused_uncertainty), rel=1e-9)
    assert r.n_features == 2 and r.anchors == (0, 0)
    assert isinstance(r.feature(1), smest.Box) and "FusionResult" in repr(r)


def test_inconsistent_maps_name_the_pair():
    a = np.array([[[0, 0], [0, 0]], [[5, 6], [0, 1]], [[1, 2], [1, 2]]], float)
    b = a.copy()
    b[1, 0] = [7, 8]
    with pytest.raises(smest.MapInconsistencyError) as e:
        smest.fuse_maps([a, b])
    assert e.value.features == (0, 1) and e.value.axis == 0 and e.value.gap == pytest.approx(1.0)
    assert isinstance(e.value, smest.EmptySetError)
    assert "features 0 and 1" in str(e.value)
    again = pickle.loads(pickle.dumps(e.value))
    assert again.features == (0, 1) and again.gap == e.value.gap


def test_missing_features_and_formats():
    nan = np.nan
    a = [smest.Box([0, 0], [0, 0]), smest.Box([3, 3], [4, 4]), None]
    b = np.array([[[nan, nan], [nan, nan]], [[0, 0], [0, 0]], [[2, 2.5], [2, 2.5]]])
    r = smest.fuse_maps([a, b])
    assert r.known.all()
    # -inf/+inf also means "not seen"; a fused map and a TeamSlam are maps too.
    c = np.where(np.isnan(b), np.inf, b)
    c[0, :, 0] = -np.inf
    r2 = smest.fuse_maps([map_bounds(a), c])
    np.testing.assert_allclose(r2.bounds, r.bounds, atol=1e-7)
    r3 = smest.fuse_maps([r, smest.TeamSlam(2, 1)])
    assert r3.n_features == 3
    # A feature no map relates to the others stays unbounded (inf) and unknown.
    d = np.array([[[0, 0], [0, 0]], [[nan, nan], [nan, nan]]])
    r4 = smest.fuse_maps([d])
    assert r4.known.tolist() == [True, False] and np.isinf(r4.bounds[1]).all()
    assert r4.fused_uncertainty == np.inf and r4.feature(1) is None


@pytest.mark.parametrize(
    "bad, exc",
    [
        (np.zeros((2, 3, 2)), smest.ShapeError),
        (np.zeros((2, 3, 2, 3)), smest.ShapeError),
        ([], smest.ShapeError),
        ("maps", smest.ShapeError),
        (np.array([[[[1.0, 0.0], [0.0, 1.0]]]]), smest.NegativeBoundError),
        (np.array([[[[np.inf, np.inf], [0.0, 1.0]]]]), smest.InvalidInputError),
        ([np.zeros((2, 2, 2)), np.zeros((3, 2, 2))], smest.ShapeError),
        ([[smest.Box([0, 0, 0], [1, 1, 1])]], smest.ShapeError),
    ],
)
def test_hostile_inputs(bad, exc):
    with pytest.raises(exc):
        smest.fuse_maps(bad)


def test_unknown_method():
    with pytest.raises(smest.InvalidInputError):
        smest.fuse_maps(np.zeros((1, 2, 2, 2)), method="simplex")


def test_degenerate_inputs_flow_through():
    r = smest.fuse_maps(np.zeros((2, 0, 2, 2)))
    assert r.bounds.shape == (0, 2, 2) and r.fused_uncertainty == 0.0
    pts = np.zeros((3, 4, 2, 2))
    r = smest.fuse_maps(pts)
    assert r.fused_uncertainty == pytest.approx(0.0, abs=1e-9) and r.contains(np.zeros((4, 2)))
    with pytest.raises(smest.ShapeError):
        r.contains(np.zeros((3, 2)))
    with pytest.raises(smest.NonFiniteError):
        r.contains(np.full((4, 2), np.nan))


def test_quadratic_range_interval_is_sound():
    kappa = 0.002
    d = np.linspace(0.0, 80.0, 2001)
    for s in (-1.0, -0.5, 0.0, 0.5, 1.0):
        meas = d + s * kappa * d**2
        c, e = quadratic_range_interval(meas, kappa)
        assert np.all(np.abs(c - d) <= e * (1 + 1e-12) + 1e-12)
    with pytest.raises(ValueError):
        quadratic_range_interval([200.0], kappa)
